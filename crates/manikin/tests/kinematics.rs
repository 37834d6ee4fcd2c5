//! Kinematics against finite differences, and inverse kinematics on random reachable targets.

use manikin::geometry::{Quat, Vec3};
use manikin::kinematics::ik::{solve, IkOptions, IkTarget};
use manikin::kinematics::{forward_kinematics, point_jacobian, rotation_jacobian, KinematicsData};
use manikin::model::{build_human, BodyParameters, Figure};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_q(fig: &Figure, rng: &mut ChaCha8Rng) -> Vec<f64> {
    fig.dofs()
        .iter()
        .map(|d| d.lower_rad + rng.random::<f64>() * (d.upper_rad - d.lower_rad))
        .collect()
}

#[test]
fn point_jacobians_match_finite_differences() {
    let fig = build_human(&BodyParameters::default()).expect("human");
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let root = fig.standing_root(0.3, -0.2, 0.7).transform();
    let mut data = KinematicsData::new(&fig);
    let mut plus = KinematicsData::new(&fig);
    let mut cols = vec![Vec3::ZERO; fig.dof_count()];
    let h = 1e-6;
    let mut worst = 0.0f64;
    for _ in 0..40 {
        let q = random_q(&fig, &mut rng);
        forward_kinematics(&fig, &root, &q, &mut data);
        for (li, link) in fig.links().iter().enumerate() {
            let l = manikin::ids::LinkId::from_index(li);
            let local = link.tip_m + Vec3::new(0.01, -0.02, 0.03);
            let p = data.world_point(l, local);
            point_jacobian(&fig, &data, l, p, &mut cols);
            for d in 0..fig.dof_count() {
                let mut qp = q.clone();
                qp[d] += h;
                forward_kinematics(&fig, &root, &qp, &mut plus);
                let fd = (plus.world_point(l, local) - p) / h;
                worst = worst.max((fd - cols[d]).length());
            }
        }
    }
    assert!(worst < 1e-5, "largest Jacobian column error {worst}");
}

#[test]
fn rotation_jacobians_match_finite_differences() {
    let fig = build_human(&BodyParameters::default()).expect("human");
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let root = fig.standing_root(0.0, 0.0, 0.0).transform();
    let mut data = KinematicsData::new(&fig);
    let mut plus = KinematicsData::new(&fig);
    let mut cols = vec![Vec3::ZERO; fig.dof_count()];
    let h = 1e-6;
    for _ in 0..20 {
        let q = random_q(&fig, &mut rng);
        forward_kinematics(&fig, &root, &q, &mut data);
        for li in 0..fig.links().len() {
            let l = manikin::ids::LinkId::from_index(li);
            rotation_jacobian(&fig, &data, l, &mut cols);
            let r0 = data.world_from_link[li].rotation;
            for d in 0..fig.dof_count() {
                let mut qp = q.clone();
                qp[d] += h;
                forward_kinematics(&fig, &root, &qp, &mut plus);
                let dr: Quat = plus.world_from_link[li].rotation * r0.inverse();
                let w = dr.to_scaled_axis() / h;
                assert!(
                    (w - cols[d]).length() < 1e-5,
                    "link {li} dof {d}: {w:?} vs {:?}",
                    cols[d]
                );
            }
        }
    }
}

#[test]
fn ik_reaches_random_reachable_targets_within_limits() {
    let fig = build_human(&BodyParameters::default()).expect("human");
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let root = fig.standing_root(0.0, 0.0, 0.0).transform();
    let rest = fig.posture("rest").expect("rest").q.clone();
    let hands = [
        fig.link_by_name("hand_l").expect("l"),
        fig.link_by_name("hand_r").expect("r"),
    ];
    let mut data = KinematicsData::new(&fig);
    let (mut reached, trials) = (0, 40);
    for trial in 0..trials {
        // A reachable target: where the hands are in a random posture.
        let q_star = random_q(&fig, &mut rng);
        forward_kinematics(&fig, &root, &q_star, &mut data);
        let with_orientation = trial % 2 == 0;
        let targets: Vec<IkTarget> = hands
            .iter()
            .map(|&l| IkTarget {
                link: l,
                point_local: fig.link(l).tip_m,
                position: data.world_point(l, fig.link(l).tip_m),
                orientation: with_orientation.then(|| data.world_from_link[l.index()].rotation),
            })
            .collect();
        let opts = IkOptions {
            seed: trial,
            attempts: 8,
            ..Default::default()
        };
        let r = solve(&fig, &root, &rest, &targets, &opts, &mut |_| true);
        assert!(
            fig.limit_violations(&r.q).is_empty(),
            "trial {trial}: limits violated"
        );
        // The reported residual is the true one.
        forward_kinematics(&fig, &root, &r.q, &mut data);
        let err = targets
            .iter()
            .map(|t| (data.world_point(t.link, t.point_local) - t.position).length())
            .fold(0.0, f64::max);
        assert!((err - r.position_error_m).abs() < 1e-9);
        if r.converged {
            assert!(err <= opts.tolerance_m);
            reached += 1;
        }
    }
    assert!(
        reached * 10 >= trials * 9,
        "reached {reached} of {trials} reachable targets"
    );
}

#[test]
fn ik_reports_the_residual_of_an_unreachable_target() {
    let fig = build_human(&BodyParameters::default()).expect("human");
    // The pelvis held where it stands (nothing holds the figure up).
    let fig = fig.with_dofs_fixed(fig.root_dofs(), 0.0);
    let root = fig.standing_root(0.0, 0.0, 0.0).transform();
    let rest = fig.posture("rest").expect("rest").q.clone();
    let hand = fig.link_by_name("hand_l").expect("hand");
    let far = Vec3::new(3.0, 0.0, 1.0);
    let t = IkTarget {
        link: hand,
        point_local: fig.link(hand).tip_m,
        position: far,
        orientation: None,
    };
    let opts = IkOptions {
        attempts: 3,
        ..Default::default()
    };
    let r = solve(&fig, &root, &rest, &[t], &opts, &mut |_| true);
    assert!(!r.converged);
    // The arm reaches about 0.9 to 1.1 m from the root at most (spine, clavicle, arm, hand).
    assert!(
        r.position_error_m > 1.8 && r.position_error_m < 2.6,
        "{}",
        r.position_error_m
    );
    assert!(fig.limit_violations(&r.q).is_empty());
}

/// With `comfort`, of the postures that reach the target the solver returns the one of least
/// discomfort (joints away from the ends of their ranges): on random reachable hand targets it
/// is never less comfortable than the first posture found, and on some clearly more.
#[test]
fn comfortable_ik_keeps_joints_away_from_their_limits() {
    use manikin::kinematics::ik::discomfort;
    let fig = build_human(&BodyParameters::default()).expect("human");
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let root = fig.standing_root(0.0, 0.0, 0.0).transform();
    let rest = fig.posture("rest").expect("rest").q.clone();
    let hand = fig.link_by_name("hand_r").expect("hand");
    let mut data = KinematicsData::new(&fig);
    let (mut better, mut compared) = (0, 0);
    for trial in 0..12 {
        let q_star = random_q(&fig, &mut rng);
        forward_kinematics(&fig, &root, &q_star, &mut data);
        let targets = [IkTarget {
            link: hand,
            point_local: fig.link(hand).tip_m,
            position: data.world_point(hand, fig.link(hand).tip_m),
            orientation: None,
        }];
        let solve_with = |comfort| {
            let opts = IkOptions {
                seed: trial,
                attempts: 8,
                comfort,
                ..Default::default()
            };
            solve(&fig, &root, &rest, &targets, &opts, &mut |_| true)
        };
        let (first, comfy) = (solve_with(false), solve_with(true));
        if !(first.accepted && comfy.accepted) {
            continue;
        }
        compared += 1;
        let (a, b) = (
            discomfort(&fig, &first.q, &rest),
            discomfort(&fig, &comfy.q, &rest),
        );
        assert!(b <= a + 1e-9, "trial {trial}: {b} against {a}");
        assert!(comfy.converged && fig.limit_violations(&comfy.q).is_empty());
        better += (b < 0.8 * a) as usize;
    }
    assert!(
        compared >= 8 && better >= 2,
        "{better} better of {compared}"
    );
}

/// `chain_reach` bounds how far every link's tip gets from the root in any posture, and is
/// nearly reached by some: no posture puts a hand beyond it, so a target beyond it is shown out
/// of reach.
#[test]
fn no_posture_reaches_past_the_chain_reach() {
    use manikin::kinematics::chain_reach;
    let fig = build_human(&BodyParameters::default()).expect("human");
    // The pelvis held where it stands (nothing holds the figure up).
    let fig = fig.with_dofs_fixed(fig.root_dofs(), 0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let root = fig.standing_root(0.0, 0.0, 0.0).transform();
    let mut data = KinematicsData::new(&fig);
    let hand = fig.link_by_name("hand_l").expect("hand");
    let reach = chain_reach(&fig, hand, fig.link(hand).tip_m);
    let mut farthest = 0.0f64;
    for _ in 0..2000 {
        let q = random_q(&fig, &mut rng);
        forward_kinematics(&fig, &root, &q, &mut data);
        for (li, link) in fig.links().iter().enumerate() {
            let l = manikin::ids::LinkId::from_index(li);
            let d = (data.world_point(l, link.tip_m) - root.translation).length();
            assert!(
                d <= chain_reach(&fig, l, link.tip_m) + 1e-9,
                "{}",
                link.name
            );
        }
        let d = (data.world_point(hand, fig.link(hand).tip_m) - root.translation).length();
        farthest = farthest.max(d);
    }
    // Random postures come within a fifth of it; the bound is not loose by a body length.
    assert!(farthest > 0.8 * reach, "{farthest} of {reach}");
}

/// A DOF's discomfort is the share of its range in use (squared, halved) plus its limit term,
/// and the slope it gives is its derivative: checked by finite differences at random angles of
/// every DOF of the human; a joint of small range costs as much at a share of it as a large one
/// at the same share (the lumbar spine's rotation at 5 degrees as the elbow at 75).
#[test]
fn discomfort_is_the_share_of_the_range_and_its_slope_its_derivative() {
    use manikin::kinematics::ik::dof_discomfort;
    let fig = build_human(&BodyParameters::default()).expect("human");
    let rest = fig.posture("rest").expect("rest").q.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for (i, dof) in fig.dofs().iter().enumerate() {
        for _ in 0..20 {
            let x = dof.lower_rad + rng.random::<f64>() * (dof.upper_rad - dof.lower_rad);
            let (c, slope) = dof_discomfort(dof, x, rest[i]);
            let h = 1e-6;
            let fd = (dof_discomfort(dof, x + h, rest[i]).0
                - dof_discomfort(dof, x - h, rest[i]).0)
                / (2.0 * h);
            assert!(c >= 0.0);
            assert!(
                (fd - slope).abs() <= 1e-4 * (1.0 + slope.abs()),
                "{}: slope {slope} against {fd} at {x}",
                dof.name
            );
        }
        // Zero at neutral, growing each way.
        let r = rest[i].clamp(dof.lower_rad, dof.upper_rad);
        let at = |x: f64| dof_discomfort(dof, x, r).0;
        if r - dof.lower_rad > 0.3 && dof.upper_rad - r > 0.3 {
            assert!(at(r) < 1e-12 || (r - dof.lower_rad).min(dof.upper_rad - r) < 0.2);
            assert!(
                at(r + 0.2) > at(r + 0.1) && at(r - 0.2) > at(r - 0.1),
                "{}",
                dof.name
            );
        }
    }
    let by = |n: &str| fig.dof(fig.dof_by_name(n).expect("dof")).clone();
    let (lumbar, elbow) = (by("lumbar_rotation"), by("elbow_r_flexion"));
    let a = dof_discomfort(&lumbar, 5f64.to_radians(), 0.0).0;
    let b = dof_discomfort(&elbow, 75f64.to_radians(), 0.0).0;
    assert!((a - b).abs() < 1e-9 && a > 0.1, "{a} against {b}");
}

/// With an effort term (the squared utilizations of the default human's strength, a 12 kg load
/// in the hand), the comfortable inverse kinematics holds the load with less effort than
/// without it, on each of several reachable hand positions in front of the body.
#[test]
fn the_effort_term_finds_postures_that_hold_a_load_more_easily() {
    use manikin::kinematics::ik::solve_with_effort;
    use manikin::model::Sex;
    use manikin::strength::{effort as strength_effort, Load, StrengthModel};
    let fig = build_human(&BodyParameters::default()).expect("human");
    let model = StrengthModel::default_human(&fig, Sex::Male, 73.0, 1.741, 50.0);
    let root = fig.standing_root(0.0, 0.0, 0.0).transform();
    let rest = fig.posture("rest").expect("rest").q.clone();
    let hand = fig.link_by_name("hand_r").expect("hand");
    let load = [Load {
        link: hand,
        point_m: fig.link(hand).tip_m,
        force_n: Vec3::new(0.0, 0.0, -12.0 * 9.81),
    }];
    let effort = |data: &KinematicsData, q: &[f64]| strength_effort(&fig, &model, data, q, &load);
    let mut data = KinematicsData::new(&fig);
    let mut lower = 0;
    let places = [
        Vec3::new(0.40, -0.20, 1.10),
        Vec3::new(0.45, -0.25, 1.25),
        Vec3::new(0.35, -0.15, 0.95),
        Vec3::new(0.50, -0.20, 1.35),
    ];
    for (k, p) in places.iter().enumerate() {
        let targets = [IkTarget {
            link: hand,
            point_local: fig.link(hand).tip_m,
            position: *p,
            orientation: None,
        }];
        let opts = IkOptions {
            seed: k as u64,
            attempts: 8,
            comfort: true,
            ..Default::default()
        };
        let plain = solve(&fig, &root, &rest, &targets, &opts, &mut |_| true);
        let eased = solve_with_effort(&fig, &root, &rest, &targets, &opts, &mut |_| true, &effort);
        assert!(plain.converged && eased.converged, "place {k}");
        let measure = |q: &[f64], data: &mut KinematicsData| {
            forward_kinematics(&fig, &root, q, data);
            effort(data, q)
        };
        let (a, b) = (measure(&plain.q, &mut data), measure(&eased.q, &mut data));
        assert!(b <= a + 1e-9, "place {k}: effort {b} against {a}");
        lower += (b < 0.9 * a) as usize;
    }
    assert!(lower >= 2, "{lower} of {} clearly easier", places.len());
}
