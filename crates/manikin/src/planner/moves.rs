//! A sequence of moves (report section 12, Fig. 18): one hand or foot at a time lets go of its
//! hold and goes to a new one while the other limbs hold, or the torso shifts with every limb
//! holding; each move is a planning problem of its own, planned in turn from where the last
//! ended, and the motions are joined into one.
//!
//! Entry points: [`Move`] (one move's problem), [`plan_moves`], [`MoveSpan`] (where a move is in
//! the joined motion, and what held it).
//!
//! The report plans one limb while the other three are held by a hold constraint, the positions
//! of the grasps and footholds given by the user; its planner cannot handle the closed loops
//! themselves. Here each move's held limbs are solved by inverse kinematics at every cell and
//! frame ([`crate::holds`]), so a move plans the free limb together with the torso and pelvis
//! that carry it, and a torso move plans the pelvis with all four limbs following.
//!
//! Each move keeps its own timing (rest to rest, human speeds): a climber moves one limb, settles,
//! then the next. The joined motion's frames are evenly timed within each move; where moves meet,
//! the last frame of one is the first of the next (it is kept once).

use std::sync::Arc;

use serde::Serialize;

use super::control::plan_with;
use super::problem::Problem;
use super::result::{Motion, PlanResult, PlanStats, PlanStatus, Progress};
use super::settings::Settings;
use crate::cspace::Config;
use crate::holds::{Hold, Holds};
use crate::model::Figure;

/// One move of a sequence: its name, the limb it moves (`None`: the torso, every limb holding),
/// and its problem (start where the previous move ended, its holds the limbs that hold during
/// it).
#[derive(Clone, Debug)]
pub struct Move {
    /// A name for messages and outputs (`right hand to jug 3`).
    pub name: String,
    /// The hand or foot that moves to a new hold, by link name; `None` for a torso move.
    pub limb: Option<String>,
    /// What to plan.
    pub problem: Problem,
    /// The hold the limb lets go of (it held there until the move began), for a limb move.
    pub leaves: Option<Hold>,
    /// The hold it arrives at (it holds there from the move's end), for a limb move.
    pub arrives: Option<Hold>,
}

/// Where a move is in a joined motion ([`Motion::moves`]), and what held the figure during it.
#[derive(Clone, Debug, Serialize)]
pub struct MoveSpan {
    /// The move's name.
    pub name: String,
    /// The limb it moved (`null`: the torso).
    pub limb: Option<String>,
    /// Its first and last frames (inclusive; the last is the next move's first).
    pub frames: [usize; 2],
    /// Its start and end times (s).
    pub times_s: [f64; 2],
    /// Cells its plan evaluated.
    pub cells_evaluated: u64,
    /// The limbs held during it.
    #[serde(skip)]
    pub holds: Arc<Holds>,
    /// See [`Move::leaves`].
    #[serde(skip)]
    pub leaves: Option<Hold>,
    /// See [`Move::arrives`].
    #[serde(skip)]
    pub arrives: Option<Hold>,
}

/// Plans `moves` in turn with `settings`, reporting each stage to `progress`, and joins their
/// motions. The first move that does not solve ends the plan with its status, its message
/// naming the move; the statistics are every planned move's, its groups' names prefixed with
/// the move's number (`3:leg_r.1`).
pub fn plan_moves(moves: &[Move], settings: &Settings, progress: &Progress) -> PlanResult {
    let mut stats = PlanStats::default();
    let mut joined: Option<Motion> = None;
    // A wall-clock limit is the whole sequence's: each move gets what the ones before it left.
    let t0 = std::time::Instant::now();
    for (k, m) in moves.iter().enumerate() {
        let mut settings = settings.clone();
        if let Some(limit) = settings.time_budget_s {
            let left = limit - t0.elapsed().as_secs_f64();
            if left <= 0.0 {
                let status = PlanStatus::BudgetExhausted {
                    group: format!("{k}"),
                    budget: "time".into(),
                    message: format!(
                        "the wall-clock limit (planner.time_budget_s, {limit} s) ran out before \
                         the move began"
                    ),
                };
                return failed(status, k, m, stats);
            }
            settings.time_budget_s = Some(left);
        }
        let r = plan_with(&m.problem, &settings, progress);
        let cells = r.stats.stage_sum(|s| s.cells_evaluated);
        add_stats(&mut stats, k, r.stats);
        let motion = match r.motion {
            Some(motion) if r.status == PlanStatus::Solved => motion,
            _ => return failed(r.status, k, m, stats),
        };
        let span = MoveSpan {
            name: m.name.clone(),
            limb: m.limb.clone(),
            frames: [0, 0],
            times_s: [0.0, 0.0],
            cells_evaluated: cells,
            holds: m.problem.limb_holds.clone(),
            leaves: m.leaves.clone(),
            arrives: m.arrives.clone(),
        };
        joined = Some(match joined {
            None => {
                let mut motion = motion;
                let n = motion.frames.len();
                let end = motion.times_s.last().copied().unwrap_or(0.0);
                motion.moves = vec![MoveSpan {
                    frames: [0, n.saturating_sub(1)],
                    times_s: [0.0, end],
                    ..span
                }];
                motion
            }
            Some(before) => join(&m.problem.figure, before, motion, span),
        });
    }
    stats.cells_evaluated = stats.stage_sum(|s| s.cells_evaluated);
    let Some(motion) = joined else {
        return PlanResult {
            status: PlanStatus::NoPath {
                group: "moves".into(),
                reason: super::SearchFailure::StartBlocked,
                free_fraction: 0.0,
                message: "a sequence of no moves has nothing to plan".into(),
            },
            motion: None,
            chain: None,
            stats,
        };
    };
    PlanResult {
        status: PlanStatus::Solved,
        motion: Some(motion),
        chain: None,
        stats,
    }
}

/// `next` appended to `before`, its first frame (the last of `before`) kept once and its times
/// after `before`'s.
fn join(figure: &Figure, mut before: Motion, mut next: Motion, span: MoveSpan) -> Motion {
    // Every frame in the first move's root frame: a move's root is raised above the pelvis and
    // the pelvis's height DOF lowered as much ([`crate::task::moves`]); joined, the height is
    // the pelvis's above the first root again (past its planning bound where the figure has
    // climbed above it), so that the frames' values run on from move to move.
    if let (Some(z0), Some(h)) = (
        before.frames.first().map(|c| c.root.z_m),
        figure.dof_by_name("pelvis_height"),
    ) {
        for c in &mut next.frames {
            c.q[h.index()] += c.root.z_m - z0;
            c.root.z_m = z0;
        }
    }
    // The moves meet where one ends and the next starts: that frame is kept once. (Were they
    // to differ, both are kept, a frame time apart, rather than hide the step between them.)
    let meets = matches!(
        (before.frames.last(), next.frames.first()),
        (Some(a), Some(b)) if same_pose(figure, a, b)
    );
    let skip = usize::from(meets);
    let first = before.frames.len() - usize::from(meets);
    let offset =
        before.times_s.last().copied().unwrap_or(0.0) + if meets { 0.0 } else { next.frame_time_s };
    let n = next.frames.len();
    fn append<T>(to: &mut Vec<T>, from: Vec<T>, skip: usize) {
        to.extend(from.into_iter().skip(skip));
    }
    append(&mut before.frames, next.frames, skip);
    let times = next.times_s.iter().map(|t| t + offset).collect();
    append(&mut before.times_s, times, skip);
    append(&mut before.clearance_m, next.clearance_m, skip);
    append(
        &mut before.obstacle_clearance_m,
        next.obstacle_clearance_m,
        skip,
    );
    append(&mut before.floor_clearance_m, next.floor_clearance_m, skip);
    append(&mut before.torque_nm, next.torque_nm, skip);
    append(&mut before.utilization, next.utilization, skip);
    if before.first_contact.is_none() {
        before.first_contact = next
            .first_contact
            .map(|(at, what)| (at + first as f64, what));
    }
    before.verified &= next.verified;
    if !meets && before.first_contact.is_none() {
        // (a move's end is made the next one's start: they always meet; were they not to,
        // the step between them is unchecked, and the motion is not called verified)
        before.verified = false;
        before.first_contact = Some((
            first as f64 - 1.0,
            format!(
                "move `{}` does not start where the one before it ends",
                span.name
            ),
        ));
    }
    let end = before.times_s.last().copied().unwrap_or(0.0);
    before.frame_time_s = end / (before.frames.len().max(2) - 1) as f64;
    before.moves.push(MoveSpan {
        frames: [first, first + n.saturating_sub(1)],
        times_s: [offset, end],
        ..span
    });
    before
}

/// Whether `a` and `b` put every link in the same place: the same joint angles and the same
/// pose of the root link (a move's root frame is raised above the pelvis, its height DOF
/// lowered as much: [`crate::task::moves`]), to a nanometre.
fn same_pose(figure: &Figure, a: &Config, b: &Config) -> bool {
    let roots = figure.root_dofs().len();
    let (ta, tb) = (
        figure.world_from_root_link(&a.root, &a.q),
        figure.world_from_root_link(&b.root, &b.q),
    );
    a.q[roots..] == b.q[roots..]
        && (ta.translation - tb.translation).length() < 1e-9
        && ta.rotation.dot(tb.rotation).abs() > 1.0 - 1e-12
}

/// `stats` with move `k`'s added: its stages (named `k:group`), schemes and totals.
fn add_stats(stats: &mut PlanStats, k: usize, mut s: PlanStats) {
    let tag = |x: &mut super::StageStats| x.name = format!("{k}:{}", x.name);
    if let Some(p) = s.planar.as_mut() {
        tag(p);
    }
    s.groups.iter_mut().for_each(tag);
    stats.groups.extend(s.planar);
    stats.groups.extend(s.groups);
    stats.schemes.extend(s.schemes);
    stats.dofs_moved = stats.dofs_moved.max(s.dofs_moved);
    stats.collision_checks += s.collision_checks;
    stats.compute_time_s += s.compute_time_s;
    stats.playback_time_s += s.playback_time_s;
}

/// The plan ended by move `k`'s `status`, its message naming the move.
fn failed(mut status: PlanStatus, k: usize, m: &Move, mut stats: PlanStats) -> PlanResult {
    let prefix = format!("move {} of the sequence (`{}`): ", k + 1, m.name);
    match &mut status {
        PlanStatus::Solved => {}
        PlanStatus::NoPath { message, .. }
        | PlanStatus::BudgetExhausted { message, .. }
        | PlanStatus::Cancelled { message, .. }
        | PlanStatus::StrengthInfeasible { message, .. }
        | PlanStatus::HoldNotKept { message, .. } => message.insert_str(0, &prefix),
    }
    stats.cells_evaluated = stats.stage_sum(|s| s.cells_evaluated);
    PlanResult {
        status,
        motion: None,
        chain: None,
        stats,
    }
}
