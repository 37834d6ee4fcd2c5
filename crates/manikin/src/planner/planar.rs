//! The Planar algorithm, ASUB1 (report section 7; DESIGN 8): the whole figure moves on the
//! floor in (heading, x, y), held in its start posture, around the obstacles. Its path becomes
//! `s_initial`, the parameter of the first group's t.
//!
//! Entry point: [`plan_planar`]. The Basic algorithm's search runs over a lattice of heading
//! (periodic), x and y (regions along y); the path is validated by the rule every stage shares
//! ([`super::stage::first_blocked`]) and resampled uniformly in arc length with the space's
//! wrap-aware metric (heading weighted by [`HEADING_WEIGHT_M`]), so a path across the heading's
//! wrap point is neither longer nor turned the long way round.

use std::time::Instant;

use super::search::{self, Axis, Limits, SearchFailure, SearchStats};
use super::settings::Settings;
use super::stage::{first_blocked, usable_margin, Stage, Workspace};
use crate::cspace::{resample_by_arc_length, AxisKind, Config};
use crate::model::Figure;

/// Metres of path one radian of turning counts as (about the figure's half shoulder width).
pub const HEADING_WEIGHT_M: f64 = 0.2;
/// Samples of the resampled planar path.
pub const PLANAR_SAMPLES: usize = 400;

/// The planar path and what finding it took.
pub struct PlanarOutcome {
    /// `(x, y, heading)` uniform in arc length; the heading continuous along the path.
    pub samples: Vec<[f64; 3]>,
    /// Search statistics.
    pub stats: SearchStats,
    /// The margin used (m).
    pub margin_m: f64,
    /// Time (s).
    pub time_s: f64,
}

/// What the planar stage needs besides the stage's collision rule.
pub struct PlanarProblem<'a> {
    /// The figure.
    pub figure: &'a Figure,
    /// Start (its posture is held all the way).
    pub start: &'a Config,
    /// Goal (its root pose is the goal of this stage).
    pub goal: &'a Config,
    /// `[x_min, y_min, x_max, y_max]` (m).
    pub bounds: [f64; 4],
    /// The settings: planar resolution and heading steps, margin, search mode.
    pub settings: &'a Settings,
    /// Limits.
    pub limits: Limits<'a>,
}

/// Sets `cfg` to the start posture at planar point `p` (heading, x, y).
fn set_point(pb: &PlanarProblem, p: &[f64], cfg: &mut Config) {
    cfg.q.copy_from_slice(&pb.start.q);
    cfg.root = pb.start.root;
    cfg.root.heading_rad = p[0];
    cfg.root.x_m = p[1];
    cfg.root.y_m = p[2];
}

/// Plans the root's path from `start.root` to `goal.root` with the figure in `start`'s posture.
pub fn plan_planar(
    pb: &PlanarProblem,
    stage: &Stage,
) -> Result<PlanarOutcome, (SearchFailure, SearchStats)> {
    let t0 = Instant::now();
    let (start, goal) = (pb.start, pb.goal);
    let (resolution_m, heading_steps) = (
        pb.settings.planar_resolution_m,
        pb.settings.planar_heading_steps,
    );
    let axes = vec![
        Axis::turn(start.root.heading_rad, heading_steps, HEADING_WEIGHT_M),
        Axis::through(
            AxisKind::Length,
            pb.bounds[0],
            pb.bounds[2],
            start.root.x_m,
            goal.root.x_m,
            resolution_m,
            1.0,
        ),
        Axis::through(
            AxisKind::Length,
            pb.bounds[1],
            pb.bounds[3],
            start.root.y_m,
            goal.root.y_m,
            resolution_m,
            1.0,
        ),
    ];
    let s = [start.root.heading_rad, start.root.x_m, start.root.y_m];
    let g = [goal.root.heading_rad, goal.root.x_m, goal.root.y_m];
    let test = |ws: &mut Workspace, p: &[f64], margin: f64| {
        set_point(pb, p, &mut ws.cfg);
        ws.update_kinematics(pb.figure);
        stage.free(ws, margin)
    };
    let mut ws = Workspace::new(pb.figure, start);
    let margin = usable_margin(pb.settings.clearance_m, |m| {
        test(&mut ws, &s, m) && test(&mut ws, &g, m)
    });
    let max_step = [
        0.5 * std::f64::consts::TAU / heading_steps as f64,
        0.3 * resolution_m,
        0.3 * resolution_m,
    ];
    let (result, stats) = {
        let free = |w: &mut Workspace, p: &[f64]| test(w, p, margin);
        let make = || Workspace::new(pb.figure, start);
        let mut repair = |w: &[Vec<f64>]| {
            let dense = search::densify(&axes, w, &max_step);
            let mut cfg = start.clone();
            first_blocked(
                &dense,
                &mut |p| {
                    set_point(pb, p, &mut cfg);
                    cfg.clone()
                },
                &mut |p| !test(&mut ws, p, 0.5 * margin),
            )
        };
        search::search(
            &axes,
            &s,
            &g,
            pb.settings.search,
            &free,
            &make,
            &mut |_| 0.0,
            &mut repair,
            pb.limits,
        )
    };
    let waypoints = result.map_err(|e| (e, stats.clone()))?;
    let dense = search::densify(&axes, &waypoints, &max_step);
    let metric: Vec<(AxisKind, f64)> = axes.iter().map(|a| (a.kind, a.weight)).collect();
    let samples = resample_by_arc_length(&metric, &dense, PLANAR_SAMPLES)
        .into_iter()
        .map(|p| [p[1], p[2], p[0]])
        .collect();
    Ok(PlanarOutcome {
        samples,
        stats,
        margin_m: margin,
        time_s: t0.elapsed().as_secs_f64(),
    })
}
