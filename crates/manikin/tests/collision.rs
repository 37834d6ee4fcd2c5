//! Collision queries: the BVH culling gives the brute-force answers; margins behave.

use std::path::Path;

use manikin::collision::Body;
use manikin::geometry::{Quat, Transform, Vec3};
use manikin::kinematics::{forward_kinematics, KinematicsData};
use manikin::task::Task;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn task() -> Task {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/two-apertures.toml");
    Task::load(&p, &[]).expect("example")
}

#[test]
fn culled_queries_match_brute_force() {
    let t = task();
    let world = t.problem.world();
    let fig = &t.problem.figure;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let forearm = fig.link_by_name("forearm_l").expect("link");
    let (mut hits, n) = (0, 3000);
    for _ in 0..n {
        let p = Vec3::new(
            rng.random_range(0.1..0.6),
            rng.random_range(-0.6..0.6),
            rng.random_range(0.6..1.6),
        );
        let axis = Vec3::new(
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
        )
        .normalize();
        let pose = Transform::from_parts(
            p,
            Quat::from_axis_angle(axis, rng.random_range(0.0..std::f64::consts::TAU)),
        );
        let culled = world.link_hits_scene(forearm, &pose, 0.01).is_some();
        let (d, _) = world.link_clearance(forearm, &pose);
        assert_eq!(
            culled,
            d < 0.01,
            "pose {pose:?}: culled {culled}, distance {d}"
        );
        hits += culled as usize;
    }
    assert!(
        hits > n / 10 && hits < n * 9 / 10,
        "{hits} of {n}: poses should straddle the wall"
    );
}

#[test]
fn feet_may_touch_the_floor_and_nothing_else_may() {
    let t = task();
    let world = t.problem.world();
    let fig = &t.problem.figure;
    let mut data = KinematicsData::new(fig);
    forward_kinematics(
        fig,
        &t.problem.start.root.transform(),
        &t.problem.start.q,
        &mut data,
    );
    let foot = fig.link_by_name("foot_l").expect("foot");
    assert_eq!(
        world.link_hits_scene(foot, &data.world_from_link[foot.index()], 0.01),
        None
    );
    let hand = fig.link_by_name("hand_l").expect("hand");
    let low = Transform::from_translation(Vec3::new(0.0, 0.5, 0.05));
    assert_eq!(world.link_hits_scene(hand, &low, 0.0), Some(Body::Floor));
}

/// A posture's validity check stops at its first contact and says what the full contact list
/// says; its clearance, from exact distances, agrees with the hit test on both sides of it:
/// on the shelf lift with a box held in each hand, at postures between start and goal with
/// random joint noise.
#[test]
fn posture_hits_and_clearance_agree_with_the_contacts() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/shelf-lift.toml");
    let t = Task::load(&p, &[]).expect("example");
    let (fig, world) = (&t.problem.figure, t.problem.world());
    assert!(!world.held().is_empty(), "the lift holds its boxes");
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut data = KinematicsData::new(fig);
    let (mut touching, mut clear) = (0, 0);
    for k in 0..300 {
        let mut c = t
            .problem
            .start
            .interpolate(&t.problem.goal, k as f64 / 299.0);
        for (q, d) in c.q.iter_mut().zip(fig.dofs()) {
            *q = (*q + rng.random_range(-0.08..0.08)).clamp(d.lower_rad, d.upper_rad);
        }
        forward_kinematics(fig, &c.root.transform(), &c.q, &mut data);
        for margin in [0.0, 0.01] {
            let hits = world.posture_hits(fig, &data, margin);
            assert_eq!(hits, !world.contacts(fig, &data, margin).is_empty(), "{k}");
        }
        let d = world.posture_clearance(fig, &data);
        if d > 1e-6 {
            clear += 1;
            assert!(
                !world.posture_hits(fig, &data, d * 0.999),
                "{k}: clearance {d}"
            );
            assert!(
                world.posture_hits(fig, &data, d * 1.001 + 1e-9),
                "{k}: clearance {d}"
            );
        } else {
            touching += 1;
            assert!(world.posture_hits(fig, &data, 1e-6), "{k}");
        }
    }
    assert!(
        touching > 20 && clear > 20,
        "{touching} touching, {clear} clear"
    );
}
