//! Criterion benchmarks of the kernels every planner step pays for: forward kinematics of the
//! whole figure, one link-against-scene query on the two-aperture scene, and the strength
//! evaluation of one cell (required torques of every DOF with held loads, and the capacity check
//! of the DOFs a shoulder group checks).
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

    c.bench_function("fk_whole_figure (18 links, 39 DOFs)", |b| {
        b.iter(|| forward_kinematics(fig, black_box(&root), black_box(&q), &mut data))
    });

    let world = task.problem.world();
    forward_kinematics(fig, &root, &q, &mut data);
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
