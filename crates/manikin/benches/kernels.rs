//! Criterion benchmarks of the kernels every planner step pays for: forward kinematics of the
//! whole figure, and incrementally after one shoulder DOF changed; one link-against-scene query
//! on the two-aperture scene; the per-link-configuration check of a shoulder group's cell (the
//! upper arm against the scene and against every link whose pose is known, the pre-checks
//! deciding most pairs), and a whole cell (its posture set, the arm's kinematics, that check);
//! and the strength evaluation of one cell (required torques of every DOF with held loads, and
//! the capacity check of the DOFs a shoulder group checks).
//!
//! Run: `cargo bench -p manikin --bench kernels`.
#![allow(missing_docs)] // criterion_group! generates an undocumented function

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use manikin::kinematics::{forward_kinematics, KinematicsData};
use manikin::task::Task;

fn two_apertures() -> Task {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/two-apertures.toml");
    Task::load(&p, &[]).expect("example loads")
}

fn kernels(c: &mut Criterion) {
    let task = two_apertures();
    let fig = &task.problem.figure;
    let root = task.problem.goal.root.transform();
    let q = task.problem.goal.q.clone();
    let mut data = KinematicsData::new(fig);

    // Whole passes: the root alternates between two poses, so no joint's results can be kept.
    let roots = [
        root,
        manikin::geometry::Transform::from_translation(manikin::geometry::Vec3::new(
            0.0, 0.0, 1e-3,
        )) * root,
    ];
    let mut k = 0usize;
    c.bench_function("fk_whole_figure (18 links, 39 DOFs)", |b| {
        b.iter(|| {
            k += 1;
            forward_kinematics(fig, black_box(&roots[k % 2]), black_box(&q), &mut data)
        })
    });
    c.bench_function(
        "fk_unchanged (nothing to recompute: the comparisons alone)",
        |b| b.iter(|| forward_kinematics(fig, black_box(&root), black_box(&q), &mut data)),
    );

    // Incremental: only the left arm's subtree is recomputed after its shoulder flexion changes.
    let flexion = fig.dof_by_name("shoulder_l_flexion").expect("dof").index();
    let mut qi = q.clone();
    let mut k = 0u32;
    c.bench_function("fk_incremental (one shoulder DOF changed)", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            qi[flexion] = q[flexion] + 1e-3 * f64::from(k % 64);
            forward_kinematics(fig, black_box(&root), black_box(&qi), &mut data)
        })
    });

    let world = task.problem.world();
    forward_kinematics(fig, &root, &q, &mut data);
    // The left shoulder group's check at the goal (the arm through its opening): the upper arm
    // against the scene and against every known link (the trunk, the head, the other arm, the
    // legs), allowed pairs excepted.
    let arm: Vec<_> = ["upper_arm_l"]
        .iter()
        .map(|n| fig.link_by_name(n).expect("link"))
        .collect();
    let later = ["forearm_l", "hand_l"].map(|n| fig.link_by_name(n).expect("link"));
    let known: Vec<_> = (0..fig.links().len())
        .map(manikin::ids::LinkId::from_index)
        .filter(|l| !arm.contains(l) && !later.contains(l))
        .collect();
    let stage = manikin::planner::stage::Stage::new(fig, world, arm, known, true);
    let mut ws = manikin::planner::stage::Workspace::new(fig, &task.problem.goal);
    ws.update_kinematics(fig);
    assert!(stage.free(&ws, 0.01), "the goal is free");
    c.bench_function(
        "link configuration check (upper arm vs scene and 15 known links, margin 1 cm)",
        |b| b.iter(|| stage.free(black_box(&ws), 0.01)),
    );
    let mut k = 0u32;
    c.bench_function(
        "shoulder cell (posture, incremental kinematics, link configuration check)",
        |b| {
            b.iter(|| {
                k = k.wrapping_add(1);
                ws.cfg.q[flexion] = q[flexion] + 1e-3 * f64::from(k % 64);
                ws.update_kinematics(fig);
                stage.free(black_box(&ws), 0.01)
            })
        },
    );
    let forearm = fig.link_by_name("forearm_l").expect("link");
    let pose = data.world_from_link[forearm.index()];
    // The forearm at the goal passes through the left opening: near the wall, not touching.
    c.bench_function(
        "link_vs_scene two-apertures (forearm in the opening, margin 1 cm)",
        |b| b.iter(|| world.link_hits_scene(forearm, black_box(&pose), 0.01)),
    );
    let thigh = fig.link_by_name("thigh_l").expect("link");
    let far = data.world_from_link[thigh.index()];
    c.bench_function(
        "link_vs_scene two-apertures (thigh, culled by the BVH)",
        |b| b.iter(|| world.link_hits_scene(thigh, black_box(&far), 0.01)),
    );
    c.bench_function(
        "link_clearance two-apertures (forearm, exact distance)",
        |b| b.iter(|| world.link_clearance(forearm, black_box(&pose))),
    );

    // Strength per cell, on the shelf lift with a box in each hand.
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/shelf-lift.toml");
    let lift = Task::load(&p, &[]).expect("example loads");
    let lf = &lift.problem.figure;
    let lroot = lift.problem.goal.root.transform();
    let lq = lift.problem.goal.q.clone();
    let mut ldata = KinematicsData::new(lf);
    forward_kinematics(lf, &lroot, &lq, &mut ldata);
    let mut tau = vec![0.0; lf.dof_count()];
    c.bench_function("required_torque shelf-lift (39 DOFs, 2 held loads)", |b| {
        b.iter(|| {
            manikin::strength::required_torque(lf, black_box(&ldata), &lift.problem.loads, &mut tau)
        })
    });
    let ua = lf.link_by_name("upper_arm_r").expect("link");
    let checked = manikin::kinematics::dofs_moving(lf, &[ua]);
    c.bench_function(
        "strength cell check shelf-lift (torques + capacity of the shoulder group's DOFs)",
        |b| {
            b.iter(|| {
                manikin::strength::required_torque(
                    lf,
                    black_box(&ldata),
                    &lift.problem.loads,
                    &mut tau,
                );
                lift.problem
                    .strength
                    .first_over(&checked, &lq, &tau)
                    .is_some()
            })
        },
    );
}

criterion_group!(benches, kernels);
criterion_main!(benches);
