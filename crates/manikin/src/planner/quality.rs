//! Quality figures of a motion, measured as an animator or an ergonomist would: how far each
//! hand travels against the straight line, peak speeds, whether the motion starts and ends at
//! rest, whether the limbs move together, how long moving joints spend near their limits, the
//! smoothness of the whole-body joint speed (spectral arc length), and how far held objects tip.
//!
//! Entry point: [`quality`]. The figures go into `motion.json` (`quality`, and
//! `refinement.before` for the motion as played back), the report's summary page and
//! `bench/motion_quality.py`.
//!
//! Speeds are finite differences between consecutive frames over their time step. A limb is a
//! branch of the problem's grouping (torso, each arm, head, each leg for the human); it moves at
//! an instant when the norm of its joint speeds is over [`MOVING_FRACTION`] of that norm's peak.

use serde::Serialize;

use super::problem::Problem;
use super::result::Motion;
use crate::geometry::Vec3;
use crate::kinematics::{forward_kinematics, KinematicsData};

/// A limb or joint moves at an instant when its speed is over this fraction of its peak.
pub const MOVING_FRACTION: f64 = 0.05;
/// A joint is near its limit within this (rad; 5 degrees).
pub const NEAR_LIMIT_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// Whether `q` is within [`NEAR_LIMIT_RAD`] of an end of `dof`'s range that is not by its
/// neutral (0): a joint pressed to the end of its range, not a knee straight at full extension
/// or a clavicle resting 5 degrees above its depression limit, which is how a person stands (an
/// end within [`NEAR_LIMIT_RAD`] of neutral is the neutral region itself). A free root's
/// prismatic DOFs have no range of motion: never.
pub fn near_limit(dof: &crate::model::Dof, q: f64) -> bool {
    if dof.kind == crate::model::DofKind::Prismatic {
        return false;
    }
    let by_neutral = |limit: f64| limit.abs() <= NEAR_LIMIT_RAD + 1e-9;
    (q - dof.lower_rad < NEAR_LIMIT_RAD && !by_neutral(dof.lower_rad))
        || (dof.upper_rad - q < NEAR_LIMIT_RAD && !by_neutral(dof.upper_rad))
}
/// A limb counts as moving in the motion when one of its DOFs travels more than this (rad; 1
/// degree in all).
pub const LIMB_TRAVEL_RAD: f64 = std::f64::consts::PI / 180.0;
/// Spectral arc length: sampling rate of the speed profile (Hz), cut-off frequency (Hz) and
/// amplitude threshold, as Balasubramanian, Melendez-Calderon, Roby-Brami & Burdet (2015,
/// J NeuroEng Rehabil 12:112) recommend for movement speed profiles.
pub const SPARC_RATE_HZ: f64 = 100.0;
/// See [`SPARC_RATE_HZ`].
pub const SPARC_CUTOFF_HZ: f64 = 10.0;
/// See [`SPARC_RATE_HZ`].
pub const SPARC_THRESHOLD: f64 = 0.05;

/// One hand's path: its length and straight line in the world, or in the figure's root frame
/// when the root moves (the hand's own movement, not the walk's); its peak speed in the world.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HandQuality {
    /// The hand's link.
    pub link: String,
    /// Length of the path of the hand's tip (m).
    pub path_m: f64,
    /// Distance from its first to its last position (m).
    pub straight_m: f64,
    /// `path_m / straight_m` (`None` when the hand stays within a centimetre).
    pub path_ratio: Option<f64>,
    /// Peak speed of the hand's tip in the world (m/s).
    pub peak_speed_m_s: f64,
}

/// How far a held object tips.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeldTilt {
    /// The object.
    pub object: String,
    /// The largest angle between its start up direction and its up direction at a frame (deg).
    pub max_tilt_deg: f64,
    /// The hold's tolerance (`keep_upright_deg`), if it has one.
    pub tolerance_deg: Option<f64>,
}

/// The quality figures of one motion.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Quality {
    /// Duration (s).
    pub duration_s: f64,
    /// Each hand of the figure (links named `hand*`).
    pub hands: Vec<HandQuality>,
    /// Peak joint speed (deg/s) and its DOF.
    pub peak_joint_speed_deg_s: f64,
    /// The DOF of the peak joint speed.
    pub peak_joint_speed_dof: String,
    /// Peak speed of the root on the floor (m/s).
    pub peak_root_speed_m_s: f64,
    /// Whole-body joint speed (norm over the DOFs) over the first and the last frame step, as a
    /// fraction of its peak: 0 for a motion that starts and ends at rest.
    pub start_speed_fraction: f64,
    /// See `start_speed_fraction`.
    pub end_speed_fraction: f64,
    /// The limbs that move.
    pub moving_limbs: Vec<String>,
    /// Of the time any moving limb moves, the share during which two or more move at once
    /// (`None` when fewer than two limbs move).
    pub simultaneity: Option<f64>,
    /// The share of the time during which a moving joint is within 5 degrees of a limit.
    pub near_limit_fraction: f64,
    /// The DOFs that are, while moving, near a limit, with their share of the time.
    pub near_limit_dofs: Vec<(String, f64)>,
    /// The DOFs whose start or goal value is itself within 5 degrees of a limit: the task
    /// needs them there.
    pub limit_at_ends_dofs: Vec<String>,
    /// `near_limit_fraction` without those DOFs: the time the path itself spends near limits.
    pub near_limit_fraction_en_route: f64,
    /// Spectral arc length of the whole-body joint speed (Balasubramanian et al. 2015); a
    /// smooth single reach scores about -1.4 to -1.6, each extra speed peak lowers it.
    pub sparc: f64,
    /// Each held object's largest tilt.
    pub held: Vec<HeldTilt>,
}

/// The figure's hands: its links named `hand*`.
pub fn hand_links(fig: &crate::model::Figure) -> Vec<usize> {
    fig.links()
        .iter()
        .enumerate()
        .filter(|(_, l)| l.name.starts_with("hand"))
        .map(|(i, _)| i)
        .collect()
}

/// Whether the root moves over `frames` (1 cm or a degree and more from where it starts): then
/// hands are measured in the root's frame, their reach apart from the walk.
pub fn walks(frames: &[crate::cspace::Config]) -> bool {
    let Some(first) = frames.first() else {
        return false;
    };
    let r0 = &first.root;
    frames.iter().any(|c| {
        (c.root.x_m - r0.x_m).hypot(c.root.y_m - r0.y_m) > 0.01
            || crate::cspace::heading_diff(c.root.heading_rad, r0.heading_rad).abs() > 0.02
    })
}

/// The quality figures of `motion`, a motion of `problem`.
pub fn quality(problem: &Problem, motion: &Motion) -> Quality {
    let fig = &problem.figure;
    let frames = &motion.frames;
    let times = &motion.times_s;
    let n = frames.len();
    let dt: Vec<f64> = times.windows(2).map(|w| (w[1] - w[0]).max(1e-9)).collect();
    let duration = times.last().copied().unwrap_or(0.0);

    // Joint speeds per frame step (rad/s), and the whole-body norm.
    let speed: Vec<Vec<f64>> = frames
        .windows(2)
        .zip(&dt)
        .map(|(w, h)| {
            w[0].q
                .iter()
                .zip(&w[1].q)
                .map(|(a, b)| (b - a) / h)
                .collect()
        })
        .collect();
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let body: Vec<f64> = speed.iter().map(|v| norm(v)).collect();
    let body_peak = body.iter().copied().fold(0.0, f64::max);
    let (mut peak, mut peak_dof) = (0.0, 0);
    for v in &speed {
        for (d, x) in v.iter().enumerate() {
            if x.abs() > peak {
                (peak, peak_dof) = (x.abs(), d);
            }
        }
    }
    let root_peak = frames
        .windows(2)
        .zip(&dt)
        .map(|(w, h)| (w[1].root.x_m - w[0].root.x_m).hypot(w[1].root.y_m - w[0].root.y_m) / h)
        .fold(0.0, f64::max);
    let fraction = |x: Option<&f64>| match (x, body_peak > 0.0) {
        (Some(x), true) => x / body_peak,
        _ => 0.0,
    };

    // Limbs: the grouping's branches.
    let grouping = &problem.grouping;
    let limbs: Vec<(String, Vec<usize>)> = grouping
        .branches
        .iter()
        .map(|b| {
            let dofs = b
                .groups
                .iter()
                .flat_map(|g| grouping.group(*g).dofs.iter().map(|d| d.index()))
                .collect();
            (b.name.clone(), dofs)
        })
        .filter(|(_, dofs): &(String, Vec<usize>)| {
            dofs.iter().any(|&d| {
                frames
                    .windows(2)
                    .map(|w| (w[1].q[d] - w[0].q[d]).abs())
                    .sum::<f64>()
                    > LIMB_TRAVEL_RAD
            })
        })
        .collect();
    let limb_speed: Vec<Vec<f64>> = limbs
        .iter()
        .map(|(_, dofs)| {
            speed
                .iter()
                .map(|v| dofs.iter().map(|&d| v[d] * v[d]).sum::<f64>().sqrt())
                .collect()
        })
        .collect();
    let limb_moving: Vec<Vec<bool>> = limb_speed
        .iter()
        .map(|s| {
            let p = s.iter().copied().fold(0.0, f64::max);
            s.iter()
                .map(|x| p > 0.0 && *x > MOVING_FRACTION * p)
                .collect()
        })
        .collect();
    let simultaneity = (limbs.len() >= 2).then(|| {
        let (mut any, mut two) = (0.0, 0.0);
        for (k, h) in dt.iter().enumerate() {
            let moving = limb_moving.iter().filter(|m| m[k]).count();
            if moving >= 1 {
                any += h;
            }
            if moving >= 2 {
                two += h;
            }
        }
        if any > 0.0 {
            two / any
        } else {
            0.0
        }
    });

    // Near the limits while moving.
    let dof_peak: Vec<f64> = (0..fig.dof_count())
        .map(|d| speed.iter().map(|v| v[d].abs()).fold(0.0, f64::max))
        .collect();
    let near = |d: usize, q: f64| {
        !fig.is_root_dof(crate::ids::DofId::from_index(d)) && near_limit(&fig.dofs()[d], q)
    };
    let at_ends: Vec<bool> = (0..fig.dof_count())
        .map(|d| n > 0 && (near(d, frames[0].q[d]) || near(d, frames[n - 1].q[d])))
        .collect();
    let (mut near_any, mut near_route) = (0.0, 0.0);
    let mut near_dof = vec![0.0; fig.dof_count()];
    for (k, v) in speed.iter().enumerate() {
        let (mut hit, mut hit_route) = (false, false);
        for (d, x) in v.iter().enumerate() {
            let moving = dof_peak[d] > 0.0 && x.abs() > MOVING_FRACTION * dof_peak[d];
            if moving && (near(d, frames[k].q[d]) || near(d, frames[k + 1].q[d])) {
                near_dof[d] += dt[k];
                hit = true;
                hit_route |= !at_ends[d];
            }
        }
        if hit {
            near_any += dt[k];
        }
        if hit_route {
            near_route += dt[k];
        }
    }
    let share = |x: f64| if duration > 0.0 { x / duration } else { 0.0 };

    // Hands and held objects, from forward kinematics.
    let hands = hand_links(fig);
    // A walking figure's hands are measured in its root frame: their reach, not the walk.
    let walks = walks(frames);
    let mut data = KinematicsData::new(fig);
    let mut hand_pos: Vec<Vec<Vec3>> = vec![Vec::with_capacity(n); hands.len()];
    let mut hand_world: Vec<Vec<Vec3>> = vec![Vec::with_capacity(n); hands.len()];
    let mut tilt = vec![0.0f64; problem.holds.len()];
    let mut up0: Vec<Vec3> = Vec::new();
    for (k, c) in frames.iter().enumerate() {
        forward_kinematics(fig, &c.root.transform(), &c.q, &mut data);
        let frame = if walks {
            c.root.transform().inverse()
        } else {
            crate::geometry::Transform::IDENTITY
        };
        for (h, &l) in hands.iter().enumerate() {
            let p = data.world_from_link[l].transform_point(fig.links()[l].tip_m);
            hand_pos[h].push(frame.transform_point(p));
            hand_world[h].push(p);
        }
        for (i, hold) in problem.holds.iter().enumerate() {
            let pose = data.world_from_link[hold.link.index()] * hold.link_from_object;
            if k == 0 {
                // The object's own axis that points up at the start.
                up0.push(pose.rotation.inverse() * Vec3::Z);
            }
            let up = pose.rotation * up0[i];
            tilt[i] = tilt[i].max(up.dot(Vec3::Z).clamp(-1.0, 1.0).acos());
        }
    }
    let hands = hands
        .iter()
        .zip(hand_pos.iter().zip(&hand_world))
        .map(|(&l, (p, world))| {
            let path: f64 = p.windows(2).map(|w| (w[1] - w[0]).length()).sum();
            let straight = match (p.first(), p.last()) {
                (Some(a), Some(b)) => (*b - *a).length(),
                _ => 0.0,
            };
            let peak_speed = world
                .windows(2)
                .zip(&dt)
                .map(|(w, h)| (w[1] - w[0]).length() / h)
                .fold(0.0, f64::max);
            HandQuality {
                link: fig.links()[l].name.clone(),
                path_m: path,
                straight_m: straight,
                path_ratio: (straight > 0.01).then(|| path / straight),
                peak_speed_m_s: peak_speed,
            }
        })
        .collect();

    // The whole-body speed at each frame step's middle, for the spectral arc length.
    let mids: Vec<f64> = times.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    Quality {
        duration_s: duration,
        hands,
        peak_joint_speed_deg_s: peak.to_degrees(),
        peak_joint_speed_dof: fig
            .dofs()
            .get(peak_dof)
            .map_or(String::new(), |d| d.name.clone()),
        peak_root_speed_m_s: root_peak,
        start_speed_fraction: fraction(body.first()),
        end_speed_fraction: fraction(body.last()),
        moving_limbs: limbs.iter().map(|(n, _)| n.clone()).collect(),
        simultaneity,
        near_limit_fraction: share(near_any),
        near_limit_dofs: near_dof
            .iter()
            .enumerate()
            .filter(|(_, t)| **t > 0.0)
            .map(|(d, t)| (fig.dofs()[d].name.clone(), share(*t)))
            .collect(),
        limit_at_ends_dofs: at_ends
            .iter()
            .enumerate()
            .filter(|(d, e)| **e && near_dof[*d] > 0.0)
            .map(|(d, _)| fig.dofs()[d].name.clone())
            .collect(),
        near_limit_fraction_en_route: share(near_route),
        sparc: sparc(&mids, &body, duration),
        held: problem
            .holds
            .iter()
            .zip(&tilt)
            .map(|(h, t)| HeldTilt {
                object: problem.scene.object(h.object).name.clone(),
                max_tilt_deg: t.to_degrees(),
                tolerance_deg: h.upright.map(|(_, tol)| tol.to_degrees()),
            })
            .collect(),
    }
}

/// Spectral arc length of a speed profile given at times `at` (increasing) over `[0, duration]`
/// (Balasubramanian et al. 2015): the profile resampled at [`SPARC_RATE_HZ`] (zero at both ends
/// of the motion), its Fourier magnitude over a zero-padded window normalized to 1 at zero
/// frequency, cut where it last exceeds [`SPARC_THRESHOLD`] below [`SPARC_CUTOFF_HZ`], and minus
/// the arc length of that curve with frequency normalized by the cut. 0 for a motion that does
/// not move.
pub fn sparc(at: &[f64], speed: &[f64], duration: f64) -> f64 {
    if at.is_empty() || duration <= 0.0 || speed.iter().all(|v| *v <= 0.0) {
        return 0.0;
    }
    let m = (duration * SPARC_RATE_HZ).ceil() as usize + 1;
    let sample = |t: f64| {
        if t <= at[0] {
            return speed[0] * (t / at[0].max(1e-12)).clamp(0.0, 1.0);
        }
        if t >= at[at.len() - 1] {
            let last = at[at.len() - 1];
            let rest = (duration - last).max(1e-12);
            return speed[speed.len() - 1] * (1.0 - (t - last) / rest).clamp(0.0, 1.0);
        }
        let j = at.partition_point(|x| *x <= t).saturating_sub(1);
        let s = (t - at[j]) / (at[j + 1] - at[j]).max(1e-12);
        speed[j] + s * (speed[j + 1] - speed[j])
    };
    let v: Vec<f64> = (0..m)
        .map(|k| sample(duration * k as f64 / (m - 1) as f64))
        .collect();
    let padded = (m.next_power_of_two() * 16) as f64;
    let df = SPARC_RATE_HZ / padded;
    let bins = (SPARC_CUTOFF_HZ / df).floor() as usize + 1;
    let magnitude = |f: f64| {
        let w = -2.0 * std::f64::consts::PI * f / SPARC_RATE_HZ;
        let (mut re, mut im) = (0.0, 0.0);
        for (k, x) in v.iter().enumerate() {
            let (s, c) = (w * k as f64).sin_cos();
            re += x * c;
            im += x * s;
        }
        re.hypot(im)
    };
    let spectrum: Vec<f64> = (0..bins).map(|i| magnitude(i as f64 * df)).collect();
    let zero = spectrum[0].max(1e-300);
    let spectrum: Vec<f64> = spectrum.iter().map(|x| x / zero).collect();
    let cut = spectrum
        .iter()
        .rposition(|x| *x >= SPARC_THRESHOLD)
        .unwrap_or(0)
        .max(1);
    let fc = cut as f64 * df;
    -spectrum[..=cut]
        .windows(2)
        .map(|w| (df / fc).hypot(w[1] - w[0]))
        .sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn min_jerk_speed(tau: f64) -> f64 {
        30.0 * tau * tau * (1.0 - tau) * (1.0 - tau)
    }

    /// A minimum-jerk profile (one smooth peak) scores about -1.4 to -1.6 (Balasubramanian et
    /// al. 2015, Fig. 4); two peaks score lower; a constant speed that starts and stops at once
    /// lower still.
    #[test]
    fn spectral_arc_length_ranks_smooth_above_jerky() {
        let n = 400;
        let at: Vec<f64> = (0..n).map(|k| (k as f64 + 0.5) / n as f64).collect();
        let one: Vec<f64> = at.iter().map(|t| min_jerk_speed(*t)).collect();
        let two: Vec<f64> = at
            .iter()
            .map(|t| {
                if *t < 0.5 {
                    min_jerk_speed(2.0 * t)
                } else {
                    min_jerk_speed(2.0 * t - 1.0)
                }
            })
            .collect();
        let flat = vec![1.0; n];
        let (s1, s2, s3) = (
            sparc(&at, &one, 1.0),
            sparc(&at, &two, 1.0),
            sparc(&at, &flat, 1.0),
        );
        assert!((-1.7..=-1.35).contains(&s1), "one peak: {s1}");
        assert!(s2 < s1 - 0.3, "two peaks {s2} against one {s1}");
        assert!(s3 < s1, "constant {s3} against one peak {s1}");
        // The scale of time and speed does not matter.
        let slow: Vec<f64> = one.iter().map(|v| v * 0.25).collect();
        let at4: Vec<f64> = at.iter().map(|t| 4.0 * t).collect();
        let s4 = sparc(&at4, &slow, 4.0);
        assert!((s4 - s1).abs() < 0.05, "{s4} against {s1}");
    }
}
