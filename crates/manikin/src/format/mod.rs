//! The output files (DESIGN 10): `motion.json`, `motion.glb`, `motion.bvh` and `motion.csv`,
//! and how a result directory is written.
//!
//! Entry points: [`motion::motion_json`], [`glb::motion_glb`], [`bvh::motion_bvh`],
//! [`csv::motion_csv`], [`write_result`].
//!
//! [`write_result`] never overwrites a directory of other files: it refuses a directory that
//! holds anything but manikin's own outputs ([`OUTPUT_FILES`]).

pub mod bvh;
pub mod csv;
pub mod glb;
pub mod motion;
pub mod shapes;

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::geometry::{Quat, Vec3};
use crate::planner::PlanResult;
use crate::planner::{Problem, Settings};

/// The rotation `C` taking our Z-up world to the Y-up one of glTF and BVH: a quarter turn of
/// -90 degrees about X (world Z becomes Y, world Y becomes -Z).
pub(crate) fn y_up_rotation() -> Quat {
    Quat::from_rotation_x(-std::f64::consts::FRAC_PI_2)
}

/// `C v` ([`y_up_rotation`]) with exact components (no rounding of the quarter turn).
pub(crate) fn y_up(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.z, -v.y)
}

/// The files a result directory may hold (what manikin writes there).
pub const OUTPUT_FILES: [&str; 6] = [
    "motion.json",
    "motion.glb",
    "timing.json",
    "motion.bvh",
    "motion.csv",
    "report",
];

/// Why a result could not be written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum OutputError {
    /// The directory holds files manikin did not write.
    #[error("`{dir}` holds files that are not manikin outputs ({found}); choose an empty or new directory")]
    NotOurs {
        /// The directory.
        dir: PathBuf,
        /// Some of the foreign entries.
        found: String,
    },
    /// The path exists and is not a directory.
    #[error("`{0}` exists and is not a directory")]
    NotADirectory(PathBuf),
    /// The output path is empty.
    #[error("the output path is empty; name a directory (an unset variable in a script?)")]
    Empty,
    /// An output of an earlier plan is a symbolic link: writing would follow it out of the folder.
    #[error("`{0}` is a symbolic link; manikin does not write through links (remove it, or choose another directory)")]
    Link(PathBuf),
    /// Writing failed.
    #[error("cannot write `{path}`: {source}")]
    Io {
        /// What was being written.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
}

/// Whether `dir` may receive a result: absent, empty, or holding only manikin outputs.
pub fn check_output_dir(dir: &Path) -> Result<(), OutputError> {
    if dir.as_os_str().to_string_lossy().trim().is_empty() {
        return Err(OutputError::Empty);
    }
    if !dir.exists() {
        return writable(dir);
    }
    if !dir.is_dir() {
        return Err(OutputError::NotADirectory(dir.to_path_buf()));
    }
    let io = |e| OutputError::Io {
        path: dir.to_path_buf(),
        source: e,
    };
    let mut foreign: Vec<String> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !OUTPUT_FILES.contains(&n.as_str()))
        .collect();
    foreign.sort();
    if foreign.is_empty() {
        for name in OUTPUT_FILES {
            let p = dir.join(name);
            if p.symlink_metadata()
                .is_ok_and(|m| m.file_type().is_symlink())
            {
                return Err(OutputError::Link(p));
            }
        }
        writable(dir)
    } else {
        let more = if foreign.len() > 3 { ", ..." } else { "" };
        Err(OutputError::NotOurs {
            dir: dir.to_path_buf(),
            found: format!("{}{more}", foreign[..foreign.len().min(3)].join(", ")),
        })
    }
}

/// Whether a file can be made in `dir`, or (when it does not exist yet) in the nearest folder
/// above it that exists: found before planning, not after.
fn writable(dir: &Path) -> Result<(), OutputError> {
    let mut at = dir.to_path_buf();
    while !at.exists() {
        match at.parent() {
            Some(p) if !p.as_os_str().is_empty() => at = p.to_path_buf(),
            _ => {
                at = PathBuf::from(".");
                break;
            }
        }
    }
    if !at.is_dir() {
        return Err(OutputError::NotADirectory(at));
    }
    let probe = at.join(format!(".manikin-write-test-{}", std::process::id()));
    let made = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe);
    match made {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(source) => Err(OutputError::Io { path: at, source }),
    }
}

/// What [`write_result`] wrote.
#[derive(Clone, Debug, Default)]
pub struct Written {
    /// The files written, in order.
    pub paths: Vec<PathBuf>,
    /// Why an output was left out (`motion.bvh` of a figure BVH cannot describe).
    pub skipped: Vec<String>,
}

/// Writes `motion.json`, `motion.glb`, `motion.bvh`, `motion.csv` and `timing.json` of
/// `result` into `dir` (created if needed), after [`check_output_dir`]. `motion.bvh` is left
/// out, with the reason in [`Written::skipped`], when there is no motion or the figure has a
/// DOF BVH cannot describe ([`bvh::BvhError`]); an earlier plan's `motion.bvh` there is then
/// removed (and said so), since it would contradict the new `motion.json`.
pub fn write_result(
    problem: &Problem,
    settings: &Settings,
    result: &PlanResult,
    dir: &Path,
) -> Result<Written, OutputError> {
    check_output_dir(dir)?;
    std::fs::create_dir_all(dir).map_err(|e| OutputError::Io {
        path: dir.to_path_buf(),
        source: e,
    })?;
    let timing = serde_json::json!({
        "compute_time_s": result.stats.compute_time_s,
        "playback_time_s": result.stats.playback_time_s,
        "planar_time_s": result.stats.planar.as_ref().map(|p| p.time_s),
        "groups": result.stats.groups.iter().map(|g| serde_json::json!({"name": g.name, "attempt": g.attempt, "time_s": g.time_s})).collect::<Vec<_>>(),
    });
    let mut skipped = Vec::new();
    let bvh = match bvh::motion_bvh(problem, result) {
        Ok(Some(b)) => Some(b),
        Ok(None) => {
            skipped.push("motion.bvh not written: there is no motion".to_string());
            None
        }
        Err(e) => {
            skipped.push(format!("motion.bvh not written: {e}"));
            None
        }
    };
    // A BVH of an earlier plan in this directory would no longer match motion.json.
    let stale = dir.join("motion.bvh");
    if bvh.is_none() && stale.is_file() {
        std::fs::remove_file(&stale).map_err(|e| OutputError::Io {
            path: stale.clone(),
            source: e,
        })?;
        skipped.push("removed the earlier plan's motion.bvh".to_string());
    }
    let mut files: Vec<(&str, Vec<u8>)> = vec![
        (
            "motion.json",
            motion::motion_json(problem, settings, result).into_bytes(),
        ),
        ("motion.glb", glb::motion_glb(problem, result)),
        ("motion.csv", csv::motion_csv(problem, result).into_bytes()),
        ("timing.json", format!("{timing:#}\n").into_bytes()),
    ];
    if let Some(b) = bvh {
        files.insert(2, ("motion.bvh", b.into_bytes()));
    }
    let mut out = Vec::new();
    for (name, bytes) in files {
        let p = dir.join(name);
        std::fs::write(&p, bytes).map_err(|e| OutputError::Io {
            path: p.clone(),
            source: e,
        })?;
        out.push(p);
    }
    Ok(Written {
        paths: out,
        skipped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_exact_y_up_is_the_quarter_turn() {
        for v in [Vec3::X, Vec3::Y, Vec3::Z, Vec3::new(0.3, -1.2, 2.5)] {
            assert!((y_up(v) - y_up_rotation() * v).length() < 1e-12, "{v:?}");
        }
        assert_eq!(y_up(Vec3::Z), Vec3::Y);
        assert_eq!(y_up(Vec3::Y), -Vec3::Z);
    }
}
