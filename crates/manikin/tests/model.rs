//! The default human: anthropometry, allowed pairs, rest posture free of self-collision.

use manikin::collision::{Body, CollisionWorld};
use manikin::ids::LinkId;
use manikin::kinematics::{forward_kinematics, KinematicsData};
use manikin::model::{build_human, BodyParameters, Figure, RootPose, Sex};
use manikin::scene::Scene;

/// The link pairs (not allowed to touch) in contact with the figure at `root`, `q`.
fn self_contacts(fig: &Figure, root: &RootPose, q: &[f64], margin: f64) -> Vec<(LinkId, LinkId)> {
    let world = CollisionWorld::new(fig, &Scene::default()).expect("world");
    let mut data = KinematicsData::new(fig);
    forward_kinematics(fig, &root.transform(), q, &mut data);
    world
        .contacts(fig, &data, margin)
        .into_iter()
        .filter_map(|c| match (c.a, c.b) {
            (Body::Link(a), Body::Link(b)) => Some((a, b)),
            _ => None,
        })
        .collect()
}

/// Bodies from a 5th-percentile woman to a 95th-percentile man and beyond (stature, mass).
fn bodies() -> Vec<BodyParameters> {
    let mut v = Vec::new();
    for (stature_m, mass_kg, sex) in [
        (1.52, 50.0, Sex::Female),
        (1.735, 61.9, Sex::Female),
        (1.75, 95.0, Sex::Female),
        (1.741, 73.0, Sex::Male),
        (1.64, 60.0, Sex::Male),
        (1.87, 98.0, Sex::Male),
    ] {
        v.push(BodyParameters {
            stature_m,
            mass_kg,
            sex,
        });
    }
    v
}

fn non_adjacent_allowed(fig: &manikin::model::Figure) -> Vec<(String, String)> {
    manikin::collision::AllowedPairs::for_figure(fig)
        .expect("pairs")
        .pairs()
        .into_iter()
        .filter(|(a, b)| fig.link(*a).parent != Some(*b) && fig.link(*b).parent != Some(*a))
        .map(|(a, b)| (fig.link(a).name.clone(), fig.link(b).name.clone()))
        .collect()
}

#[test]
fn human_has_the_segments_and_dofs_of_design_4() {
    let fig = build_human(&BodyParameters::default()).expect("human");
    assert_eq!(fig.links().len(), 18);
    // 39 joint DOFs, and the pelvis's 3 of its free root (forward, height, tilt)
    assert_eq!(fig.dof_count(), 42);
    assert_eq!(fig.joint_dof_ids().count(), 39);
    let root: Vec<&str> = fig
        .root_dofs()
        .iter()
        .map(|d| fig.dof(*d).name.as_str())
        .collect();
    assert_eq!(root, ["pelvis_forward", "pelvis_height", "pelvis_tilt"]);
    for name in [
        "pelvis",
        "abdomen",
        "thorax",
        "head",
        "clavicle_l",
        "upper_arm_l",
        "forearm_l",
        "hand_l",
        "thigh_r",
        "shank_r",
        "foot_r",
    ] {
        assert!(fig.link_by_name(name).is_some(), "{name}");
    }
    assert!(
        (fig.mass_kg() - 73.0).abs() < 0.02,
        "mass {}",
        fig.mass_kg()
    );
}

#[test]
fn allowed_pairs_are_only_adjacent_links_for_every_body() {
    // For the default body the rest posture touches nothing but its joints, so the rest-contact
    // rule of `AllowedPairs::for_figure` adds no pair: every allowed pair is a link and its
    // parent. A heavy body's thighs touch at rest (as they do in people): the one pair the rule
    // may add; an arm never gets a pass through the trunk, the head or the other arm.
    for body in bodies() {
        let fig = build_human(&body).expect("human");
        let extra = non_adjacent_allowed(&fig);
        if body == BodyParameters::default() {
            assert!(
                extra.is_empty(),
                "{body:?}: non-adjacent allowed pairs {extra:?}"
            );
            let pairs = manikin::collision::AllowedPairs::for_figure(&fig).expect("pairs");
            assert_eq!(pairs.pairs().len(), fig.links().len() - 1, "{body:?}");
        }
        for (a, b) in &extra {
            assert!(
                (a == "thigh_l" && b == "thigh_r") || (a == "thigh_r" && b == "thigh_l"),
                "{body:?}: {a}/{b} may touch"
            );
        }
    }
}

#[test]
fn a_forearm_folded_into_the_thorax_is_refused() {
    let fig = build_human(&BodyParameters::default()).expect("human");
    let root = fig.standing_root(0.0, 0.0, 0.0);
    let mut q = fig.posture("rest").expect("rest").q.clone();
    let set = |q: &mut Vec<f64>, name: &str, deg: f64| {
        q[fig.dof_by_name(name).expect("dof").index()] = deg.to_radians();
    };
    // Upper arm forward and across the body, elbow fully bent: the forearm lies in the chest.
    set(&mut q, "shoulder_l_flexion", 60.0);
    set(&mut q, "shoulder_l_rotation", 60.0);
    set(&mut q, "elbow_l_flexion", 145.0);
    let names: Vec<(String, String)> = self_contacts(&fig, &root, &q, 0.0)
        .into_iter()
        .map(|(a, b)| (fig.link(a).name.clone(), fig.link(b).name.clone()))
        .collect();
    assert!(
        names.iter().any(|(a, b)| {
            let arm = |n: &str| n == "forearm_l" || n == "hand_l";
            (arm(a) && b == "thorax") || (arm(b) && a == "thorax")
        }),
        "the left forearm or hand must be found in the thorax: {names:?}"
    );
}

#[test]
fn every_named_posture_is_within_limits_and_free_of_unallowed_contact() {
    let fig = build_human(&BodyParameters::default()).expect("human");
    for p in fig.postures() {
        assert!(fig.limit_violations(&p.q).is_empty(), "{}", p.name);
        let c = self_contacts(&fig, &fig.standing_root(0.0, 0.0, 0.0), &p.q, 0.0);
        let names: Vec<_> = c
            .iter()
            .map(|(a, b)| (fig.link(*a).name.clone(), fig.link(*b).name.clone()))
            .collect();
        if p.name != "zero" {
            assert!(c.is_empty(), "posture {}: {names:?}", p.name);
        }
    }
}
