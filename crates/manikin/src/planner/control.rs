//! The Control algorithm, A1 (report section 6; DESIGN 7): the whole tree, depth first.
//!
//! 1. The Planar algorithm moves the whole figure on the floor (when its root moves); the path
//!    is `s_initial`.
//! 2. The Sequential algorithm plans branch b0's groups along `s_initial`.
//! 3. Each later branch b_i is planned with its first group's t indexing `s_{i-1}`: the last
//!    group's arc length for b0, FREEANGLES_{i-1} for the others. After b_i, its joint values
//!    along its last group's path are recorded in FREEANGLES_i at N_free points uniform in s_i
//!    (report step 6(c)-(e)), which the next branch then indexes.
//!
//! Deviation from the listing: the report's loops ("while i < n") skip the last group; we plan
//! every group (DESIGN 7).

use std::time::{Duration, Instant};

use super::basic::{Limits, Mode, SearchFailure, SearchStats};
use super::chain::{Chain, Config, Level};
use super::planar::plan_planar;
use super::playback;
use super::sequential::{plan_group, GroupFailure, GroupProblem};
use super::stage::{Stage, StageStrength};
use super::{PlanResult, PlanStats, PlanStatus, Progress, StageStats};
use crate::collision::CollisionWorld;
use crate::cspace::Branch;
use crate::ids::{GroupId, LinkId};
use crate::task::{SearchMode, Task};

/// The look-ahead weights a branch is tried with, in turn, when one of its groups finds no path:
/// first none (the report's rule: distal links ignored), then steering away from paths that leave
/// the later groups' links in the scene (see [`super::stage`]).
/// The last try also makes the next group's links a hard constraint (`true`).
pub const LOOKAHEAD_LADDER: [(f64, bool); 4] =
    [(0.0, false), (4.0, false), (20.0, false), (20.0, true)];

/// Fewest points of a FREEANGLES table.
pub const N_FREE: usize = 200;
/// Most points of a FREEANGLES table.
pub const N_FREE_MAX: usize = 50_000;
/// Largest change of a DOF between consecutive FREEANGLES points (rad).
pub const FREE_STEP_RAD: f64 = 0.25 * std::f64::consts::PI / 180.0;
/// Largest change of `t` between consecutive FREEANGLES points.
pub const FREE_STEP_T: f64 = 0.002;

fn stage_stats(
    name: &str,
    dofs: usize,
    s: &SearchStats,
    checks: u64,
    margin: f64,
    time_s: f64,
) -> StageStats {
    StageStats {
        name: name.to_string(),
        dofs,
        lattice_nodes: s.lattice_nodes,
        cells_evaluated: s.nodes_evaluated,
        cells_free: s.nodes_free,
        regions: s.regions,
        expansions: s.expansions,
        collision_checks: checks,
        margin_m: margin,
        time_s,
        ..Default::default()
    }
}

fn failure(
    group: &str,
    reason: SearchFailure,
    s: &SearchStats,
    mut stats: PlanStats,
    t0: Instant,
) -> PlanResult {
    let free_fraction = if s.nodes_evaluated > 0 {
        s.nodes_free as f64 / s.nodes_evaluated as f64
    } else {
        0.0
    };
    let why = match &reason {
        SearchFailure::StartBlocked => "its start is blocked".to_string(),
        SearchFailure::GoalBlocked => "its goal is blocked".to_string(),
        SearchFailure::Disconnected => {
            "its start and goal lie in disconnected parts of its free space".to_string()
        }
        SearchFailure::OutOfTime => "the time budget ran out".to_string(),
        SearchFailure::TooLarge { requested, cap } => {
            format!("its grid would have {requested} cells, more than the cap of {cap} (planner.max_grid_cells)")
        }
    };
    let message = format!(
        "no path for group `{group}`: {why}; {:.1} % of the {} cells evaluated were free",
        100.0 * free_fraction,
        s.nodes_evaluated
    );
    stats.compute_time_s = t0.elapsed().as_secs_f64();
    PlanResult {
        status: PlanStatus::NoPath {
            group: group.to_string(),
            reason,
            free_fraction,
            message,
        },
        motion: None,
        chain: None,
        stats,
    }
}

/// What failed in a branch: the group's name, the failure, the statistics of the groups tried,
/// and the DOF that strength enforcement rejected most cells for, if any.
type BranchFailure = Box<(
    String,
    GroupFailure,
    Vec<StageStats>,
    Option<crate::ids::DofId>,
)>;

/// Plans the groups of one branch in turn along level `below` of `chain` (the Sequential
/// algorithm), with look-ahead weight `weight`. Returns the new levels and their statistics.
#[allow(clippy::too_many_arguments)]
fn plan_branch(
    task: &Task,
    world: &CollisionWorld,
    chain: &Chain,
    branch: &Branch,
    order: &[GroupId],
    below: usize,
    weight: f64,
    strict: bool,
    mode: Mode,
    limits: Limits,
    attempt: usize,
    progress: &Progress,
) -> Result<(Vec<Level>, Vec<StageStats>), BranchFailure> {
    let fig = &task.figure;
    let opts = &task.options;
    let start = Config::from(&task.start);
    let goal = Config::from(&task.goal);
    let all_links: Vec<LinkId> = (0..fig.links().len()).map(LinkId::from_index).collect();
    let mut chain = chain.clone();
    let mut below = below;
    let mut levels = Vec::new();
    let mut stats = Vec::new();
    for (gi, g) in branch.groups.iter().enumerate() {
        let group = task.grouping.group(*g);
        let pos = order.iter().position(|x| x == g).unwrap_or(0);
        let known: Vec<LinkId> = all_links
            .iter()
            .copied()
            .filter(|l| match task.grouping.link_owner[l.index()] {
                None => true,
                Some(o) => order.iter().position(|x| *x == o).is_some_and(|p| p < pos),
            })
            .collect();
        // Links of this branch's later groups: the look-ahead.
        let later = &branch.groups[gi + 1..];
        let lookahead: Vec<LinkId> = all_links
            .iter()
            .copied()
            .filter(|l| task.grouping.link_owner[l.index()].is_some_and(|o| later.contains(&o)))
            .collect();
        let stage = Stage {
            figure: fig,
            world,
            moved: group.moved_links.clone(),
            known,
            self_collision: true,
            lookahead_strict: match (strict, later.first()) {
                (true, Some(next)) => task.grouping.group(*next).moved_links.clone(),
                _ => Vec::new(),
            },
            lookahead: if weight > 0.0 { lookahead } else { Vec::new() },
            lookahead_weight: weight,
            checks: Default::default(),
            strength: task.strength.active().then(|| {
                let mut dofs = crate::kinematics::dofs_moving(fig, &group.moved_links);
                for d in &group.dofs {
                    if !dofs.contains(d) {
                        dofs.push(*d);
                    }
                }
                dofs.sort();
                StageStrength::new(&task.strength, fig, dofs, group.dofs.clone())
            }),
        };
        let problem = GroupProblem {
            figure: fig,
            chain: &chain,
            below,
            dofs: &group.dofs,
            stage: &stage,
            start: &start,
            goal: &goal,
            resolution_rad: opts.resolution_rad,
            t_steps: opts.t_steps,
            margin_m: opts.clearance_m,
            mode,
            limits,
            projection: &task.strength.projection,
        };
        progress.start(&group.name, attempt);
        let outcome = plan_group(&problem);
        let (search, margin, time_s) = match &outcome {
            Ok(o) => (&o.stats, o.margin_m, o.time_s),
            Err(f) => (&f.stats, opts.clearance_m, f.time_s),
        };
        progress.finish(outcome.is_err(), search.nodes_evaluated);
        let mut st = stage_stats(
            &group.name,
            group.dofs.len(),
            search,
            stage.checks(),
            margin,
            time_s,
        );
        st.lookahead_weight = weight;
        st.failed = outcome.is_err();
        stats.push(st);
        match outcome {
            Ok(out) => {
                below = chain.push(out.level.clone());
                levels.push(out.level);
            }
            Err(f) => {
                let strength = stage.strength.as_ref().and_then(|s| {
                    let (d, n) = s
                        .rejected
                        .iter()
                        .enumerate()
                        .map(|(i, c)| (i, c.load(std::sync::atomic::Ordering::Relaxed)))
                        .max_by_key(|(i, c)| (*c, std::cmp::Reverse(*i)))?;
                    (n > 0).then_some(crate::ids::DofId::from_index(d))
                });
                return Err(Box::new((group.name.clone(), f, stats, strength)));
            }
        }
    }
    Ok((levels, stats))
}

/// FREEANGLES_i (report section 6, step 6(c)-(e)) of a branch whose groups are chain levels
/// `first..=last`: the branch's `dofs` at [`N_FREE`] points uniform in its parameter `s_i` (its
/// last group's arc length), each with `t_{i,1}`, the parameter of level `below` (the level the
/// branch's first group indexes) there. The next branch indexes this table by `s_i`: even when
/// this branch went back and forth in `t_{i,1}`, each `s_i` names one posture of it (report
/// Fig. 10).
pub fn freeangles(
    chain: &Chain,
    last: usize,
    first: usize,
    dofs: Vec<crate::ids::DofId>,
    below: usize,
    base: &Config,
) -> Level {
    // The table is read back by linear interpolation; it gets enough points that consecutive
    // ones differ by at most FREE_STEP_RAD in every DOF of the branch (and in t), so the
    // postures read back are the planned ones to well under a millimetre.
    let sample = |n: usize| {
        let mut cfg = base.clone();
        let mut values: Vec<Vec<f64>> = Vec::with_capacity(n);
        let mut t = Vec::with_capacity(n);
        for k in 0..n {
            let s = k as f64 / (n - 1) as f64;
            // A4b down the branch: from its last group to t_{i,1}.
            let t1 = playback::branch_parameter(chain, last, first, s, &mut cfg);
            values.push(dofs.iter().map(|d| cfg.q[d.index()]).collect());
            t.push(t1);
        }
        (values, t)
    };
    let mut n = N_FREE;
    let (mut values, mut t) = sample(n);
    loop {
        let worst = values
            .windows(2)
            .zip(t.windows(2))
            .map(|(v, tt)| {
                let dq = v[0]
                    .iter()
                    .zip(&v[1])
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                (dq / FREE_STEP_RAD).max((tt[0] - tt[1]).abs() / FREE_STEP_T)
            })
            .fold(0.0, f64::max);
        if worst <= 1.0 || n >= N_FREE_MAX {
            break;
        }
        n = ((n as f64 * worst * 1.05).ceil() as usize).min(N_FREE_MAX);
        (values, t) = sample(n);
    }
    Level::Branch {
        dofs,
        values,
        t,
        below,
    }
}

/// The loads of the task in words.
fn describe_loads(task: &Task) -> String {
    let mut parts: Vec<String> = task
        .holds
        .iter()
        .map(|h| {
            let o = &task.scene.objects[h.object.index()];
            format!(
                "`{}` ({} kg) in `{}`",
                o.name,
                o.mass_kg,
                task.figure.link(h.link).name
            )
        })
        .collect();
    let n_forces = task.strength.loads.len().saturating_sub(task.holds.len());
    if n_forces > 0 {
        parts.push(format!("{n_forces} external force(s)"));
    }
    if parts.is_empty() {
        "the figure's own weight".into()
    } else {
        parts.join(", ")
    }
}

/// The first DOF over its capacity in posture `c`: `(dof, required, capacity)`.
fn over_capacity_at(task: &Task, c: &Config) -> Option<(crate::ids::DofId, f64, f64)> {
    let fig = &task.figure;
    let mut data = crate::kinematics::KinematicsData::new(fig);
    crate::kinematics::forward_kinematics(fig, &c.root.transform(), &c.q, &mut data);
    let mut tau = vec![0.0; fig.dof_count()];
    crate::strength::required_torque(fig, &data, &task.strength.loads, &mut tau);
    let all: Vec<crate::ids::DofId> = (0..fig.dof_count())
        .map(crate::ids::DofId::from_index)
        .collect();
    task.strength.model.first_over(&all, &c.q, &tau)
}

/// The strength-infeasible result: DOF `dof` cannot hold the loads; `at` names the start or
/// goal posture where it is over, with its required torque and capacity, when that is where.
fn strength_failure(
    task: &Task,
    group: &str,
    dof: crate::ids::DofId,
    at: Option<(&str, f64, f64)>,
    mut stats: PlanStats,
    t0: Instant,
) -> PlanResult {
    let fig = &task.figure;
    let (required, capacity) = at.map_or((f64::NAN, f64::NAN), |(_, t, c)| (t, c));
    let name = fig.dof(dof).name.clone();
    let load = describe_loads(task);
    let message = match at {
        Some((which, _, _)) => format!(
            "no strength-feasible path: at the {which} posture `{name}` needs {:.1} N m but can give {:.1} N m, holding {load}",
            required.abs(),
            capacity
        ),
        None => format!(
            "no strength-feasible path for group `{group}`: `{name}` is over its capacity wherever the path could go, holding {load}"
        ),
    };
    stats.compute_time_s = t0.elapsed().as_secs_f64();
    PlanResult {
        status: PlanStatus::StrengthInfeasible {
            group: group.to_string(),
            dof: name,
            required_nm: required,
            capacity_nm: capacity,
            load,
            message,
        },
        motion: None,
        chain: None,
        stats,
    }
}

/// Plans the task: computation phase, then playback and verification.
pub fn plan(task: &Task) -> PlanResult {
    plan_with(task, &Progress::default())
}

/// [`plan`], reporting each stage to `progress` as it starts and ends.
pub fn plan_with(task: &Task, progress: &Progress) -> PlanResult {
    let t0 = Instant::now();
    let fig = &task.figure;
    let opts = &task.options;
    let world = task.collision_world();
    let deadline = t0 + Duration::from_secs_f64(opts.time_budget_s);
    let limits = Limits {
        deadline: Some(deadline),
        max_nodes: opts.max_grid_cells,
    };
    let mode = match opts.search {
        SearchMode::Regions => Mode::Regions,
        SearchMode::Grid => Mode::Grid,
    };
    let start = Config::from(&task.start);
    let goal = Config::from(&task.goal);
    let mut stats = PlanStats::default();
    let all_links: Vec<LinkId> = (0..fig.links().len()).map(LinkId::from_index).collect();

    // With strength enforced, the start and goal themselves must be within capacity.
    if task.strength.enforce {
        for (c, which) in [(&start, "start"), (&goal, "goal")] {
            if let Some((d, t, cap)) = over_capacity_at(task, c) {
                return strength_failure(task, which, d, Some((which, t, cap)), stats, t0);
            }
        }
    }

    // 1. Planar algorithm.
    let root_moves = (start.root.x_m - goal.root.x_m).hypot(start.root.y_m - goal.root.y_m) > 1e-9
        || (start.root.heading_rad - goal.root.heading_rad).abs() > 1e-9;
    let planar = if root_moves {
        let stage = Stage {
            figure: fig,
            world: &world,
            moved: all_links.clone(),
            known: Vec::new(),
            self_collision: false,
            lookahead: Vec::new(),
            lookahead_weight: 0.0,
            lookahead_strict: Vec::new(),
            checks: Default::default(),
            strength: None,
        };
        let bounds = opts.planar_bounds_m.unwrap_or([
            start.root.x_m.min(goal.root.x_m) - 1.0,
            start.root.y_m.min(goal.root.y_m) - 1.0,
            start.root.x_m.max(goal.root.x_m) + 1.0,
            start.root.y_m.max(goal.root.y_m) + 1.0,
        ]);
        progress.start("planar", 0);
        let planned = plan_planar(
            fig,
            &stage,
            &start,
            &goal,
            bounds,
            opts.planar_resolution_m,
            opts.planar_heading_steps,
            opts.clearance_m,
            mode,
            limits,
        );
        progress.finish(planned.is_err(), 0);
        match planned {
            Ok(p) => {
                stats.planar = Some(stage_stats(
                    "planar",
                    3,
                    &p.stats,
                    stage.checks(),
                    opts.clearance_m,
                    p.time_s,
                ));
                Some(p.samples)
            }
            Err((reason, s)) => return failure("planar", reason, &s, stats, t0),
        }
    } else {
        None
    };
    let mut chain = Chain::new(start.root, planar);

    // 2-3. Branches in order; groups in each by the Sequential algorithm.
    let order: Vec<GroupId> = task.grouping.planned_groups();
    let mut below = 0;
    for (bi, b) in task.grouping.order.iter().enumerate() {
        let branch = &task.grouping.branches[b.index()];
        let branch_below = below;
        // The branch, planned with the look-ahead weights of LOOKAHEAD_LADDER in turn until every
        // group finds a path (backtracking between groups, DESIGN 13): the report's rule first.
        let levels_before = chain.levels.len();
        let mut attempt = 0;
        loop {
            let (weight, strict) = LOOKAHEAD_LADDER[attempt];
            match plan_branch(
                task, &world, &chain, branch, &order, below, weight, strict, mode, limits, attempt,
                progress,
            ) {
                Ok((levels, mut st)) => {
                    st.iter_mut().for_each(|x| x.attempt = attempt);
                    stats.groups.extend(st);
                    for l in levels {
                        below = chain.push(l);
                    }
                    break;
                }
                Err(b) => {
                    let (name, f, mut st, strength_dof) = *b;
                    st.iter_mut().for_each(|x| x.attempt = attempt);
                    stats.groups.extend(st);
                    attempt += 1;
                    chain.levels.truncate(levels_before);
                    if attempt == LOOKAHEAD_LADDER.len() || Instant::now() > deadline {
                        if let (Some(d), false) =
                            (strength_dof, matches!(f.reason, SearchFailure::OutOfTime))
                        {
                            return strength_failure(task, &name, d, None, stats, t0);
                        }
                        return failure(&name, f.reason, &f.stats, stats, t0);
                    }
                }
            }
        }
        // FREEANGLES_i for every branch after b0 and before the last: its values along its
        // last group's path, uniform in s_i, with t_{i,1}.
        if bi > 0 && bi + 1 < task.grouping.order.len() {
            let dofs: Vec<_> = branch
                .groups
                .iter()
                .flat_map(|g| task.grouping.group(*g).dofs.clone())
                .collect();
            let first_level = below + 1 - branch.groups.len();
            let level = freeangles(&chain, below, first_level, dofs, branch_below, &start);
            below = chain.push(level);
        }
    }
    stats.compute_time_s = t0.elapsed().as_secs_f64();
    stats.cells_evaluated = stats
        .planar
        .iter()
        .chain(&stats.groups)
        .map(|s| s.cells_evaluated)
        .sum();
    stats.collision_checks = stats
        .planar
        .iter()
        .chain(&stats.groups)
        .map(|s| s.collision_checks)
        .sum();
    stats.dofs_moved = start
        .q
        .iter()
        .zip(&goal.q)
        .filter(|(a, b)| (*a - *b).abs() > 1e-9)
        .count()
        + if root_moves { 3 } else { 0 };

    // Playback.
    let t1 = Instant::now();
    progress.start("playback", 0);
    let motion = playback::play(
        task,
        &world,
        &chain,
        below,
        &start,
        opts.playback_frames,
        &mut stats,
    );
    stats.playback_time_s = t1.elapsed().as_secs_f64();
    progress.finish(!motion.verified, 0);
    PlanResult {
        status: PlanStatus::Solved,
        motion: Some(motion),
        chain: Some(chain),
        stats,
    }
}
