//! The ergonomics of a planned motion, as an analyst reads it: joint angles against their range
//! of motion and a comfort range, torques against the population's strength (the share able to
//! produce them), low-back compression against the NIOSH limits, RULA and REBA scores, and
//! static balance, frame by frame and summed up.
//!
//! Entry point: [`ergonomics`] (written into `motion.json` as `ergonomics`).
//!
//! Sources: RULA (McAtamney & Corlett 1993) in [`rula`], REBA (Hignett & McAtamney 2000) in
//! [`reba`], low-back compression (Chaffin et al. 1999; NIOSH limits, Waters et al. 1993) in
//! [`crate::strength::spine`], balance in [`balance`], the posture's reading in [`posture`]. The
//! comfort ranges ([`COMFORT_DEG`]) are the bands the two observation methods score lowest.

pub mod balance;
pub mod posture;
pub mod reba;
pub mod rula;

use serde::Serialize;

use crate::holds::{Hold, Holds};
use crate::ids::DofId;
use crate::kinematics::{forward_kinematics, KinematicsData};
use crate::model::Figure;
use crate::planner::{Motion, Problem};
use crate::strength::{spine, with_supports, LowBack, StrengthModel, GRAVITY_M_S2};

/// Comfort ranges (deg) by DOF name pattern (`{s}`: either side): the band each observation
/// method scores lowest. Upper arm within 20 degrees of the trunk (RULA upper arm score 1,
/// McAtamney & Corlett 1993, Fig. 1); elbow flexion 60 to 100 (RULA and REBA lower arm score
/// 1); wrist within 15 degrees of neutral (REBA wrist score 1, Hignett & McAtamney 2000); neck
/// flexion 0 to 20 (REBA neck score 1); knee flexion below 30 (REBA adds nothing for the legs).
pub const COMFORT_DEG: [(&str, f64, f64, &str); 5] = [
    (
        "shoulder_{s}_flexion",
        -20.0,
        20.0,
        "RULA upper arm score 1 (McAtamney & Corlett 1993)",
    ),
    (
        "elbow_{s}_flexion",
        60.0,
        100.0,
        "RULA/REBA lower arm score 1 (McAtamney & Corlett 1993)",
    ),
    (
        "wrist_{s}_flexion",
        -15.0,
        15.0,
        "REBA wrist score 1 (Hignett & McAtamney 2000)",
    ),
    (
        "neck_flexion",
        0.0,
        20.0,
        "REBA neck score 1 (Hignett & McAtamney 2000)",
    ),
    (
        "knee_{s}_flexion",
        0.0,
        30.0,
        "REBA legs: no addition below 30 deg (Hignett & McAtamney 2000)",
    ),
];

/// One DOF's angles over the motion.
#[derive(Clone, Debug, Serialize)]
pub struct JointEntry {
    /// The DOF.
    pub dof: String,
    /// The smallest and largest angle over the frames (deg).
    pub min_deg: f64,
    /// See `min_deg`.
    pub max_deg: f64,
    /// The range of motion (deg).
    pub range_deg: [f64; 2],
    /// The largest share of the range used on either side of neutral (0 to 1): the peak angle
    /// over the range's end on its side.
    pub range_used: f64,
    /// The comfort range (deg) and its source, where one is known.
    pub comfort_deg: Option<[f64; 2]>,
    /// See `comfort_deg`.
    pub comfort_source: Option<&'static str>,
    /// The share of the motion's time outside the comfort range.
    pub outside_comfort: Option<f64>,
}

/// One DOF's torque over the motion against the population's strength.
#[derive(Clone, Debug, Serialize)]
pub struct StrengthEntry {
    /// The DOF.
    pub dof: String,
    /// The largest required torque's magnitude (N m) and its frame.
    pub peak_torque_nm: f64,
    /// See `peak_torque_nm`.
    pub peak_frame: usize,
    /// The share of the population (of the figure's sex and size, 0 to 100 %) able to produce
    /// the torque of the motion's hardest frame for this DOF, and that frame; `null` where the
    /// capacity is not from the population model (none, or the task's own).
    pub percent_capable: Option<f64>,
    /// See `percent_capable`.
    pub hardest_frame: Option<usize>,
}

/// The per-frame series.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Series {
    /// RULA grand score per frame (1-7).
    pub rula: Vec<u8>,
    /// REBA score per frame (1-15).
    pub reba: Vec<u8>,
    /// Low-back compression per frame (N).
    pub low_back_compression_n: Vec<f64>,
    /// The centre of mass's ground point per frame (m).
    pub centre_of_mass_m: Vec<[f64; 2]>,
    /// Balance margin per frame (m, positive inside the support; `null`: no foot on the floor).
    pub balance_margin_m: Vec<Option<f64>>,
    /// The share of the population able to produce every modelled torque of the frame (%).
    pub percent_capable: Vec<Option<f64>>,
}

/// A score's peak over the motion.
#[derive(Clone, Debug, Serialize)]
pub struct ScorePeak {
    /// The largest score.
    pub score: u8,
    /// Its first frame.
    pub frame: usize,
    /// Its action (RULA, 1-4) or risk (REBA, 0-4) level.
    pub level: u8,
    /// What the level means.
    pub meaning: &'static str,
    /// The body-part scores at that frame, by name.
    pub parts: Vec<(&'static str, u8)>,
}

/// Low-back compression over the motion.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct LowBackSummary {
    /// Peak compression (N) and its frame.
    pub peak_n: f64,
    /// See `peak_n`.
    pub frame: usize,
    /// The NIOSH action limit (N).
    pub action_limit_n: f64,
    /// The NIOSH maximum permissible limit (N).
    pub max_limit_n: f64,
    /// Frames over the action limit.
    pub frames_over_action_limit: usize,
    /// Frames over the maximum permissible limit.
    pub frames_over_max_limit: usize,
    /// The model, with its source.
    pub model: &'static str,
}

/// Balance over the motion.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct BalanceSummary {
    /// The smallest margin (m) and its frame (`null`: no foot ever on the floor).
    pub min_margin_m: Option<f64>,
    /// See `min_margin_m`.
    pub frame: Option<usize>,
    /// Frames whose centre of mass is outside the support of the feet.
    pub frames_off_balance: usize,
    /// Whether hands held in the world help carry the figure (the feet's polygon is then not
    /// the whole support, and off-balance frames are expected).
    pub hands_hold: bool,
}

/// The whole ergonomics report of a motion.
#[derive(Clone, Debug, Serialize)]
pub struct Ergonomics {
    /// Per DOF: angles against range and comfort.
    pub joints: Vec<JointEntry>,
    /// Per DOF with torque: peak torque and the share of the population able to produce it.
    pub strength: Vec<StrengthEntry>,
    /// The share of the population (%) able to produce every modelled torque of every frame
    /// (the hardest frame's), and that frame.
    pub percent_capable: Option<f64>,
    /// See `percent_capable`.
    pub hardest_frame: Option<usize>,
    /// RULA's peak.
    pub rula: Option<ScorePeak>,
    /// REBA's peak.
    pub reba: Option<ScorePeak>,
    /// Low-back compression.
    pub low_back: Option<LowBackSummary>,
    /// Balance.
    pub balance: BalanceSummary,
    /// The readings of the methods' qualitative rules, and the thresholds used.
    pub assumptions: Vec<&'static str>,
    /// Per frame.
    pub frames: Series,
}

/// The standard normal distribution's upper tail `P(Z > z)`.
fn upper_tail(z: f64) -> f64 {
    0.5 * libm::erfc(z / std::f64::consts::SQRT_2)
}

/// The population model's capacities at the median and one standard deviation above it, for
/// the share of the population able to produce a torque: each curve is linear in the normal
/// deviate, so `z* = (tau - C50) / (C84 - C50)` and the share is `P(Z > z*)`.
struct Population {
    median: StrengthModel,
    plus_one_sd: StrengthModel,
}

impl Population {
    fn of(figure: &Figure) -> Option<Population> {
        let body = figure.body()?;
        let at = |p: f64| {
            StrengthModel::default_human(figure, body.sex, body.mass_kg, body.stature_m, p)
        };
        Some(Population {
            median: at(50.0),
            plus_one_sd: at(100.0 * (1.0 - upper_tail(1.0))),
        })
    }

    /// The share (%) able to produce `tau` at DOF `d` and angle `q`, where the task's model
    /// for it is the population's.
    fn capable(&self, task: &StrengthModel, d: DofId, q: f64, tau: f64) -> Option<f64> {
        let same_source = task.curve(d, tau)?.source == self.median.curve(d, tau)?.source;
        if !same_source {
            return None;
        }
        let c50 = self.median.capacity(d, q, tau)?;
        let c84 = self.plus_one_sd.capacity(d, q, tau)?;
        let sd = c84 - c50;
        if sd <= 1e-12 {
            return None;
        }
        Some(100.0 * upper_tail((tau.abs() - c50) / sd))
    }
}

/// The first largest (`most`) or smallest of `values` with its index.
fn first_extreme<T: PartialOrd + Copy>(
    values: impl IntoIterator<Item = (usize, T)>,
    most: bool,
) -> Option<(T, usize)> {
    let mut best: Option<(T, usize)> = None;
    for (k, v) in values {
        let better = best.is_none_or(|(b, _)| if most { v > b } else { v < b });
        if better {
            best = Some((v, k));
        }
    }
    best
}

/// The holds at frame `k` (their spans over the frames).
fn holds_at(spans: &[crate::format::HoldSpan], k: usize) -> Vec<Hold> {
    spans
        .iter()
        .filter(|s| s.frames[0] <= k && k <= s.frames[1])
        .map(|s| s.hold.clone())
        .collect()
}

/// The ergonomics of `motion`, a plan of `problem`.
pub fn ergonomics(problem: &Problem, motion: &Motion) -> Ergonomics {
    let fig = &problem.figure;
    let n = motion.frames.len();
    let joints0 = fig.root_dofs().len();
    let spans = crate::format::hold_spans(problem, Some(motion));
    let hands_hold = spans.iter().any(|s| {
        let name = &fig.link(s.hold.link).name;
        name.starts_with("hand")
    });
    let floor_m = problem.scene.floor.as_ref().map_or(0.0, |f| f.height_m);
    let back = LowBack::of(fig);
    let population = Population::of(fig);
    let hand_link = |s: &str| fig.link_by_name(&format!("hand_{s}"));
    let hand_loads: [f64; 2] = ["l", "r"].map(|s| {
        problem
            .loads
            .iter()
            .filter(|l| Some(l.link) == hand_link(s))
            .map(|l| (-l.force_n.z / GRAVITY_M_S2).max(0.0))
            .sum()
    });
    let static_posture = false;
    let mut series = Series::default();
    let mut data = KinematicsData::new(fig);
    let mut frame_capable: Vec<Option<f64>> = Vec::with_capacity(n);
    let mut rula_parts: Vec<rula::Rula> = Vec::with_capacity(n);
    let mut reba_parts: Vec<reba::Reba> = Vec::with_capacity(n);
    let mut dof_capable: Vec<Option<(f64, usize)>> = vec![None; fig.dof_count()];
    for (k, c) in motion.frames.iter().enumerate() {
        forward_kinematics(fig, &c.root.transform(), &c.q, &mut data);
        let holds = Holds::new(fig, holds_at(&spans, k)).unwrap_or_else(|_| Holds::none(fig));
        let loads = with_supports(fig, &data, &problem.loads, &holds);
        let (polygon, bearing) = balance::support_polygon(fig, &data, floor_m);
        let (com, _) = balance::centre_of_mass(fig, &data, &problem.loads);
        let margin = balance::margin_m(&polygon, [com.x, com.y]);
        let both_feet = bearing == [true, true];
        let p = posture::Posture::of(fig, &c.q, &data, hand_loads, both_feet);
        let r = rula::score(&p, static_posture);
        let e = reba::score(&p, 0, static_posture);
        series.rula.push(r.score);
        series.reba.push(e.score);
        rula_parts.push(r);
        reba_parts.push(e);
        if let Some(b) = &back {
            series
                .low_back_compression_n
                .push(b.compression_n(fig, &data, &loads));
        }
        series.centre_of_mass_m.push([com.x, com.y]);
        series.balance_margin_m.push(margin);
        let tau = motion.torque_nm.get(k);
        let mut worst: Option<f64> = None;
        if let (Some(pop), Some(tau)) = (&population, tau) {
            for d in joints0..fig.dof_count() {
                let dof = DofId::from_index(d);
                if let Some(share) = pop.capable(&problem.strength, dof, c.q[d], tau[d]) {
                    worst = Some(worst.map_or(share, |w: f64| w.min(share)));
                    if dof_capable[d].is_none_or(|(s, _)| share < s) {
                        dof_capable[d] = Some((share, k));
                    }
                }
            }
        }
        frame_capable.push(worst);
    }
    series.percent_capable = frame_capable;
    let joints = joint_entries(problem, motion);
    let strength = (joints0..fig.dof_count())
        .filter_map(|d| {
            let (peak, frame) = first_extreme(
                motion.torque_nm.iter().map(|t| t[d].abs()).enumerate(),
                true,
            )
            .unwrap_or((0.0, 0));
            (peak > 1e-9).then(|| StrengthEntry {
                dof: fig.dofs()[d].name.clone(),
                peak_torque_nm: peak,
                peak_frame: frame,
                percent_capable: dof_capable[d].map(|x| x.0),
                hardest_frame: dof_capable[d].map(|x| x.1),
            })
        })
        .collect();
    let present = |v: &[Option<f64>]| {
        v.iter()
            .enumerate()
            .filter_map(|(k, x)| x.map(|x| (k, x)))
            .collect::<Vec<_>>()
    };
    let hardest = first_extreme(present(&series.percent_capable), false);
    let peak = |v: &[u8]| first_extreme(v.iter().copied().enumerate(), true);
    let score_peak = |v: &[u8], level: fn(u8) -> u8, meaning: fn(u8) -> &'static str| {
        peak(v).map(|(score, frame)| {
            let level = level(score);
            ScorePeak {
                score,
                frame,
                level,
                meaning: meaning(level),
                parts: Vec::new(),
            }
        })
    };
    let rula_peak =
        score_peak(&series.rula, rula::action_level, rula::action_meaning).map(|p| ScorePeak {
            parts: rula_parts[p.frame].named_parts(),
            ..p
        });
    let reba_peak =
        score_peak(&series.reba, reba::risk_level, reba::risk_meaning).map(|p| ScorePeak {
            parts: reba_parts[p.frame].named_parts(),
            ..p
        });
    let over = |limit: f64| {
        series
            .low_back_compression_n
            .iter()
            .filter(|f| **f > limit)
            .count()
    };
    let compression = series.low_back_compression_n.iter().copied().enumerate();
    let low_back =
        back.and(
            first_extreme(compression, true).map(|(peak_n, frame)| LowBackSummary {
                peak_n,
                frame,
                action_limit_n: spine::NIOSH_ACTION_LIMIT_N,
                max_limit_n: spine::NIOSH_MAX_LIMIT_N,
                frames_over_action_limit: over(spine::NIOSH_ACTION_LIMIT_N),
                frames_over_max_limit: over(spine::NIOSH_MAX_LIMIT_N),
                model: "static sagittal model at the lumbar joint, one extensor at 5 cm (Chaffin, \
                    Andersson & Martin 1999); limits NIOSH 1981 / Waters et al. 1993",
            }),
        );
    let lowest = first_extreme(present(&series.balance_margin_m), false);
    Ergonomics {
        joints,
        strength,
        percent_capable: hardest.map(|h| h.0),
        hardest_frame: hardest.map(|h| h.1),
        rula: rula_peak,
        reba: reba_peak,
        low_back,
        balance: BalanceSummary {
            min_margin_m: lowest.map(|l| l.0),
            frame: lowest.map(|l| l.1),
            frames_off_balance: series
                .balance_margin_m
                .iter()
                .filter(|m| m.is_some_and(|m| m < 0.0))
                .count(),
            hands_hold,
        },
        assumptions: vec![
            "RULA: standing (the trunk upright scores 2), arms unsupported, legs supported and balanced where both feet bear; no muscle-use score (one motion, not a posture held over a minute); loads held intermittently",
            "REBA: coupling good (0), no activity score, no shock loads",
            "twisted or side-bent beyond 10 deg; shoulder raised beyond 15 deg of clavicle elevation; upper arm abducted beyond 20 deg out of the trunk's sagittal plane, rotated beyond 45 deg; wrist neutral within 5 deg; forearm twist near its end beyond half its range; the hand out to the side where the forearm points more than 30 deg out of the sagittal plane, across the midline where the hand is past it",
            "percent capable: of the population of the figure's sex and size, from the strength model's normal spread, per DOF and direction at the frame's angle; DOFs without population data are left out",
            "balance: static, the centre of mass (with held loads) over the hull of the soles of the feet within 2 cm of the floor",
        ],
        frames: series,
    }
}

/// The DOFs' angles against range and comfort.
fn joint_entries(problem: &Problem, motion: &Motion) -> Vec<JointEntry> {
    let fig = &problem.figure;
    let joints0 = fig.root_dofs().len();
    let times = &motion.times_s;
    let duration = times.last().copied().unwrap_or(0.0);
    (joints0..fig.dof_count())
        .map(|d| {
            let dof = &fig.dofs()[d];
            let angles: Vec<f64> = motion.frames.iter().map(|c| c.q[d].to_degrees()).collect();
            let min = angles.iter().copied().fold(f64::INFINITY, f64::min);
            let max = angles.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let (lo, hi) = (dof.lower_rad.to_degrees(), dof.upper_rad.to_degrees());
            let used = |x: f64| {
                if x >= 0.0 && hi > 0.0 {
                    x / hi
                } else if x < 0.0 && lo < 0.0 {
                    x / lo
                } else {
                    0.0
                }
            };
            let comfort = COMFORT_DEG.iter().find(|(pattern, ..)| {
                ["l", "r"]
                    .iter()
                    .any(|s| pattern.replace("{s}", s) == dof.name)
            });
            // The share of the time outside: each frame stands for half the time to each
            // neighbour.
            let outside = comfort.map(|(_, a, b, _)| {
                if duration <= 0.0 {
                    let out = angles.iter().filter(|x| **x < *a || **x > *b).count();
                    return out as f64 / angles.len().max(1) as f64;
                }
                let mut t = 0.0;
                for (k, x) in angles.iter().enumerate() {
                    let before = if k > 0 { times[k] - times[k - 1] } else { 0.0 };
                    let after = if k + 1 < times.len() {
                        times[k + 1] - times[k]
                    } else {
                        0.0
                    };
                    if *x < *a || *x > *b {
                        t += 0.5 * (before + after);
                    }
                }
                t / duration
            });
            JointEntry {
                dof: dof.name.clone(),
                min_deg: min,
                max_deg: max,
                range_deg: [lo, hi],
                range_used: used(min).max(used(max)),
                comfort_deg: comfort.map(|(_, a, b, _)| [*a, *b]),
                comfort_source: comfort.map(|c| c.3),
                outside_comfort: outside,
            }
        })
        .collect()
}
