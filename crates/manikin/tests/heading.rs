//! The heading is periodic: paths across its wrap point turn the short way, and every planned
//! motion moves in frame steps no larger than the playback rule allows, heading included.
//!
//! Regression tests for the Planar path's resampling with raw heading differences, which gave a
//! path across the wrap point about 1.25 m of false length and turned the figure the long way
//! round (330 degrees to its left for a 30-degree right turn), and for the heading missing from
//! path validation and frame spacing.

use std::path::Path;

use manikin::cspace::{heading_diff, FRAME_STEP};
use manikin::planner::{plan, Motion, PlanStatus};
use manikin::task::Task;

/// A figure on an open floor turning from heading 0 to `goal_deg`, walking `dx_m` forward,
/// optionally with a wall `wall_behind_m` behind its start.
fn turn_task(goal_deg: f64, dx_m: f64, wall_behind_m: Option<f64>, search: &str) -> Task {
    let wall = wall_behind_m.map_or(String::new(), |d| {
        format!(
            "[[scene.obstacles]]\nname = \"wall\"\nshape = {{ type = \"box\", size_m = [0.1, 3.0, 2.0] }}\nposition_m = [{}, 0.0, 1.0]\n",
            -d - 0.05
        )
    });
    let text = format!(
        r#"
[task]
name = "turn"

[scene.floor]
height_m = 0.0

{wall}
[start]
posture = "rest"
root = {{ position_m = [0.0, 0.0], heading_deg = 0.0 }}

[goal]
posture = "rest"
root = {{ position_m = [{dx_m}, 0.0], heading_deg = {goal_deg} }}

[planner]
search = "{search}"
resolution_deg = 6.0
seed = 1

[planner.planar]
bounds_m = [-1.0, -1.5, 2.0, 1.5]
resolution_m = 0.05
heading_steps = 36
"#
    );
    Task::from_text(&text, Path::new("."), "turn.toml", "turn", &[]).expect("task")
}

/// Every consecutive pair of frames differs by at most one frame step (FRAME_STEP) in every DOF
/// and in heading, taken the short way, and moves the root at most its step.
fn assert_frame_steps(m: &Motion, what: &str) {
    for (k, w) in m.frames.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        let dh = heading_diff(a.root.heading_rad, b.root.heading_rad).abs();
        assert!(
            dh <= FRAME_STEP.joint_rad + 1e-9,
            "{what}: frames {k}-{}: heading turns {:.3} deg",
            k + 1,
            dh.to_degrees()
        );
        for (d, (x, y)) in a.q.iter().zip(&b.q).enumerate() {
            assert!(
                (x - y).abs() <= FRAME_STEP.joint_rad + 1e-9,
                "{what}: frames {k}-{}: DOF {d} moves {:.3} deg",
                k + 1,
                (x - y).abs().to_degrees()
            );
        }
        let dr = (a.root.x_m - b.root.x_m).hypot(a.root.y_m - b.root.y_m);
        assert!(
            dr <= FRAME_STEP.root_m + 1e-9,
            "{what}: frames {k}-{}: root moves {dr} m",
            k + 1
        );
    }
}

/// Total turning of the motion (rad), the short way between frames.
fn turning(m: &Motion) -> f64 {
    m.frames
        .windows(2)
        .map(|w| heading_diff(w[0].root.heading_rad, w[1].root.heading_rad).abs())
        .sum()
}

fn solved(task: &Task) -> Motion {
    let r = plan(&task.problem, &task.settings);
    assert_eq!(
        r.status,
        PlanStatus::Solved,
        "{}: {:?}",
        task.name,
        r.status
    );
    let m = r.motion.expect("motion");
    assert!(m.verified, "{:?}", m.first_contact);
    m
}

#[test]
fn planar_path_across_the_heading_wrap_turns_the_short_way() {
    // A right turn crosses the wrap point of the heading axis (which starts at the start heading);
    // a left turn does not. Both must turn 30 degrees, not 330.
    for goal_deg in [-30.0, 30.0] {
        let m = solved(&turn_task(goal_deg, 0.6, None, "regions"));
        let total = turning(&m).to_degrees();
        assert!(
            total < 60.0,
            "turn to {goal_deg} deg: turned {total:.1} deg in all"
        );
        let last = m.frames.last().expect("frames");
        let end = heading_diff(last.root.heading_rad, goal_deg.to_radians());
        assert!(end.abs() < 1e-6, "ends {end} rad off the goal heading");
        // The path's length is its travel, not a turn's worth more: 0.6 m forward, a little
        // more for going round nothing. A false 1.25 m would show here.
        let walk: f64 = m
            .frames
            .windows(2)
            .map(|w| (w[1].root.x_m - w[0].root.x_m).hypot(w[1].root.y_m - w[0].root.y_m))
            .sum();
        assert!(walk < 0.9, "walked {walk:.2} m for 0.6 m");
        assert_frame_steps(&m, &format!("turn to {goal_deg}"));
    }
}

#[test]
fn right_turn_with_a_wall_behind_plans_like_its_mirror_image() {
    // The long way round would swing the figure's arms through the wall behind it.
    for goal_deg in [-30.0, 30.0] {
        let m = solved(&turn_task(goal_deg, 0.3, Some(0.28), "regions"));
        let total = turning(&m).to_degrees();
        assert!(total < 60.0, "turn to {goal_deg}: turned {total:.1} deg");
        assert_frame_steps(&m, &format!("turn to {goal_deg} by the wall"));
    }
}

#[test]
fn grid_mode_plans_a_turn_across_the_wrap_end_to_end() {
    let m = solved(&turn_task(-30.0, 0.6, None, "grid"));
    assert!(turning(&m).to_degrees() < 60.0);
    assert_frame_steps(&m, "grid");
}

#[test]
fn walk_around_plans_in_grid_mode_and_every_example_moves_in_frame_steps() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/walk-around.toml");
    let set = vec![("planner.search".to_string(), "\"grid\"".to_string())];
    let t = Task::load(&p, &set).expect("example");
    let m = solved(&t);
    let total = turning(&m).to_degrees();
    assert!(
        total < 360.0,
        "walk-around in grid mode turned {total:.0} deg"
    );
    assert_frame_steps(&m, "walk-around (grid)");
    let t = Task::load(&p, &[]).expect("example");
    assert_frame_steps(&solved(&t), "walk-around");
}
