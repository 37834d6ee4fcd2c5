//! `motion.json` (DESIGN 10): the played-back motion and its plan, versioned.
//!
//! Entry point: [`motion_json`]. The file holds the DOF names, limits and units, the frames
//! (time, root pose, every joint angle), per-frame clearance, the verification result, and the
//! plan's status and statistics. Wall-clock times are left out so that the same task and seed
//! give the same bytes (they are printed by `manikin plan` and written to `timing.json`).

use serde::Serialize;

use crate::planner::quality::{quality, Quality};
use crate::planner::refine::Refinement;
use crate::planner::{PlanResult, PlanStats, PlanStatus};
use crate::planner::{Problem, Settings};

/// The format's name and version, first in the file.
pub const FORMAT: &str = "manikin.motion";
/// Bumped on any incompatible change.
pub const VERSION: u32 = 2;

#[derive(Serialize)]
struct Units {
    angles: &'static str,
    lengths: &'static str,
    time: &'static str,
    root: &'static str,
}

#[derive(Serialize)]
struct DofEntry<'a> {
    name: &'a str,
    /// The joint the DOF belongs to.
    joint: &'a str,
    /// The link it turns (the joint's child): the player colours it by utilization.
    link: &'a str,
    lower_deg: f64,
    upper_deg: f64,
}

#[derive(Serialize)]
struct HoldEntry<'a> {
    /// The held link.
    link: &'a str,
    /// Where its held point is kept (world, m).
    at_m: [f64; 3],
    /// The held point in the link's frame (m).
    point_m: [f64; 3],
    /// Whether its orientation is kept too.
    orientation: bool,
    /// The first and last frames it holds (inclusive): every frame, but in a sequence of moves
    /// (where a limb lets go of one hold for the next).
    frames: [usize; 2],
    /// Their times (s).
    times_s: [f64; 2],
    /// The largest distance of the held point from its place over those frames (m).
    max_drift_m: Option<f64>,
}

#[derive(Serialize)]
struct Frame {
    time_s: f64,
    /// `[x_m, y_m, z_m, heading_deg, pitch_deg, roll_deg]`: the root link's world pose.
    root: [f64; 6],
    q_deg: Vec<f64>,
    clearance_m: f64,
    /// Clearance to the scene's objects (m; `null` without any).
    obstacle_clearance_m: Option<f64>,
    /// Height above the floor of the lowest link that may not touch it (m; `null` without a
    /// floor).
    floor_clearance_m: Option<f64>,
    /// Required static torque per DOF (N m).
    torque_nm: Vec<f64>,
    /// Required torque over capacity per DOF (`null`: no strength data for that DOF).
    utilization: Vec<Option<f64>>,
}

#[derive(Serialize)]
struct StrengthSummary<'a> {
    percentile: Option<f64>,
    enforced: bool,
    weights: [f64; 3],
    /// `{dof, frame, utilization}` of the largest utilization.
    peak: Option<Peak<'a>>,
    frames_over_capacity: usize,
    dofs_without_data: Vec<&'a str>,
}

#[derive(Serialize)]
struct Peak<'a> {
    dof: &'a str,
    frame: usize,
    utilization: f64,
}

#[derive(Serialize)]
struct Verification<'a> {
    verified: bool,
    method: &'static str,
    first_contact: Option<&'a (f64, String)>,
}

#[derive(Serialize)]
struct FigureEntry<'a> {
    name: &'a str,
    /// The body the figure was built from (`null` for a figure not built from one).
    body: Option<&'a crate::model::BodyParameters>,
    links: usize,
    dofs: usize,
    mass_kg: f64,
}

#[derive(Serialize)]
struct MotionFile<'a> {
    format: &'static str,
    version: u32,
    task: &'a str,
    seed: u64,
    figure: FigureEntry<'a>,
    units: Units,
    #[serde(flatten)]
    status: &'a PlanStatus,
    /// The hands and feet held in the world (standing is the two feet), each over the frames it
    /// holds.
    holds: Vec<HoldEntry<'a>>,
    /// The moves of a sequence (`[[moves]]`), in order: each one's name, limb, frames, times.
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    moves: &'a [crate::planner::moves::MoveSpan],
    dofs: Vec<DofEntry<'a>>,
    frame_time_s: Option<f64>,
    frames: Vec<Frame>,
    verification: Option<Verification<'a>>,
    strength: StrengthSummary<'a>,
    /// The motion's quality figures (hand paths, speeds, simultaneity, joint limits, smoothness,
    /// held-object tilt).
    quality: Option<Quality>,
    /// What the refinement did, and the played motion's quality figures before it.
    refinement: Option<&'a Refinement>,
    /// The motion's ergonomics: joint angles against range and comfort, torques against the
    /// population's strength, low-back compression, RULA and REBA, balance
    /// ([`crate::ergonomics`]).
    ergonomics: Option<crate::ergonomics::Ergonomics>,
    /// What the gait did, where the figure walks.
    #[serde(skip_serializing_if = "Option::is_none")]
    gait: Option<&'a crate::planner::gait::GaitReport>,
    statistics: &'a PlanStats,
}

/// `motion.json` for a plan of `task`, pretty-printed, ending in a newline.
pub fn motion_json(problem: &Problem, settings: &Settings, result: &PlanResult) -> String {
    let fig = &problem.figure;
    // The free root's DOFs come first; the file gives the root link's pose instead.
    let joints = fig.root_dofs().len();
    let frames = result
        .motion
        .as_ref()
        .map(|m| {
            m.frames
                .iter()
                .zip(&m.clearance_m)
                .zip(m.torque_nm.iter().zip(&m.utilization))
                .enumerate()
                .map(|(k, ((c, cl), (tau, util)))| Frame {
                    time_s: m.times_s[k],
                    root: {
                        let r = super::root_link_pose(fig, c);
                        [
                            r[0],
                            r[1],
                            r[2],
                            r[3].to_degrees(),
                            r[4].to_degrees(),
                            r[5].to_degrees(),
                        ]
                    },
                    q_deg: c.q[joints..].iter().map(|x| x.to_degrees()).collect(),
                    clearance_m: *cl,
                    obstacle_clearance_m: m
                        .obstacle_clearance_m
                        .get(k)
                        .copied()
                        .filter(|x| x.is_finite()),
                    floor_clearance_m: m
                        .floor_clearance_m
                        .get(k)
                        .copied()
                        .filter(|x| x.is_finite()),
                    torque_nm: tau[joints..].to_vec(),
                    utilization: util[joints..].to_vec(),
                })
                .collect()
        })
        .unwrap_or_default();
    let file = MotionFile {
        format: FORMAT,
        version: VERSION,
        task: &problem.name,
        seed: settings.seed,
        figure: FigureEntry {
            name: fig.name(),
            body: fig.body(),
            links: fig.links().len(),
            dofs: fig.dof_count(),
            mass_kg: fig.mass_kg(),
        },
        units: Units {
            angles: "deg",
            lengths: "m",
            time: "s",
            root: "[x_m, y_m, z_m, heading_deg, pitch_deg, roll_deg]: the pelvis frame's world pose, turned Rz(heading) Ry(pitch) Rx(roll)",
        },
        status: &result.status,
        holds: holds_of(problem, result),
        moves: result.motion.as_ref().map_or(&[][..], |m| &m.moves[..]),
        dofs: fig.dofs()[joints..]
            .iter()
            .map(|d| DofEntry {
                name: &d.name,
                joint: &fig.joint(d.joint).name,
                link: &fig.link(fig.joint(d.joint).child).name,
                lower_deg: d.lower_rad.to_degrees(),
                upper_deg: d.upper_rad.to_degrees(),
            })
            .collect(),
        frame_time_s: result.motion.as_ref().map(|m| m.frame_time_s),
        frames,
        verification: result.motion.as_ref().map(|m| Verification {
            verified: m.verified,
            method: "exact (parry3d) at every frame and, between frames, at evenly spaced points no more than a quarter degree of summed joint and heading change or 5 mm of root travel apart, margin 0",
            first_contact: m.first_contact.as_ref(),
        }),
        strength: StrengthSummary {
            percentile: problem.strength.percentile,
            enforced: settings.strength.enforce,
            weights: [
                settings.strength.work_weight,
                settings.strength.comfort_weight,
                settings.strength.fatigue_weight,
            ],
            peak: result.motion.as_ref().and_then(|m| m.peak_utilization()).map(|(u, k, d)| Peak {
                dof: &fig.dofs()[d].name,
                frame: k,
                utilization: u,
            }),
            frames_over_capacity: result.motion.as_ref().map_or(0, |m| m.frames_over_capacity().len()),
            dofs_without_data: fig
                .dofs()
                .iter()
                .enumerate()
                .skip(joints)
                .filter(|(d, _)| {
                    !problem
                        .strength
                        .has_data(crate::ids::DofId::from_index(*d))
                })
                .map(|(_, x)| x.name.as_str())
                .collect(),
        },
        quality: result.motion.as_ref().map(|m| quality(problem, m)),
        refinement: result.motion.as_ref().and_then(|m| m.refinement.as_deref()),
        ergonomics: result
            .motion
            .as_ref()
            // (RULA, REBA, the low back and population strength score the human's body; a
            // figure from a file has none)
            .filter(|m| !m.frames.is_empty() && problem.figure.body().is_some())
            .map(|m| crate::ergonomics::ergonomics(problem, m)),
        gait: result.motion.as_ref().and_then(|m| m.gait.as_deref()),
        statistics: &result.stats,
    };
    let mut s =
        serde_json::to_string_pretty(&file).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    s.push('\n');
    s
}

/// The holds of `problem` (of each move, in a sequence), each with its drift over the frames
/// where it holds.
fn holds_of<'a>(problem: &'a Problem, result: &'a PlanResult) -> Vec<HoldEntry<'a>> {
    let fig = &problem.figure;
    let motion = result.motion.as_ref();
    super::hold_spans(problem, motion)
        .into_iter()
        .map(|s| {
            let h = s.hold;
            let drift = motion.map(|m| {
                let mut data = crate::kinematics::KinematicsData::new(fig);

                m.frames
                    .get(s.frames[0]..=s.frames[1])
                    .unwrap_or(&[])
                    .iter()
                    .map(|c| {
                        crate::kinematics::forward_kinematics(
                            fig,
                            &c.root.transform(),
                            &c.q,
                            &mut data,
                        );
                        crate::holds::residual(h, &data).0
                    })
                    .fold(0.0f64, f64::max)
            });
            HoldEntry {
                link: &fig.link(h.link).name,
                at_m: h.at.to_array(),
                point_m: h.point_local.to_array(),
                orientation: h.rotation.is_some(),
                frames: s.frames,
                times_s: s.times_s,
                max_drift_m: drift,
            }
        })
        .collect()
}
