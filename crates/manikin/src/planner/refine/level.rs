//! Level loads: held objects tipped back towards the up direction they were picked up with.

use super::super::problem::Problem;
use crate::cspace::Config;
use crate::ids::DofId;
use crate::kinematics::{forward_kinematics, KinematicsData};

/// Levels held objects ("level loads"): tips each back towards the up direction it was picked
/// up with (its `keep_upright` axis, else the axis of the object that pointed up at the start),
/// turning the DOFs that turn it about the hand: the holder's joint and the last DOF of the
/// joint above (for the human, the wrist's flexion and deviation and the forearm's pronation).
/// A few Gauss-Newton steps on the tilt angle, within the joint limits.
pub(super) struct Leveller<'a> {
    problem: &'a Problem,
    /// Per hold: its index, its object's up axis (object frame), the DOFs that level it.
    holds: Vec<(usize, crate::geometry::Vec3, Vec<DofId>)>,
    data: std::cell::RefCell<KinematicsData>,
}

impl<'a> Leveller<'a> {
    pub(super) fn new(problem: &'a Problem) -> Self {
        let fig = &problem.figure;
        let mut data = KinematicsData::new(fig);
        let start = &problem.start;
        forward_kinematics(fig, &start.root.transform(), &start.q, &mut data);
        let holds = problem
            .holds
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let pose = problem.world().held_pose(h, &data);
                let axis = h
                    .upright
                    .map_or(pose.rotation.inverse() * crate::geometry::Vec3::Z, |u| u.0);
                let dofs = h.levelling_dofs(fig);
                (i, axis, dofs)
            })
            .filter(|(_, _, d)| !d.is_empty())
            .collect();
        Leveller {
            problem,
            holds,
            data: std::cell::RefCell::new(data),
        }
    }

    pub(super) fn active(&self) -> bool {
        !self.holds.is_empty()
    }

    fn tilt(&self, c: &Config, hold: usize, axis: crate::geometry::Vec3) -> f64 {
        let fig = &self.problem.figure;
        let mut data = self.data.borrow_mut();
        forward_kinematics(fig, &c.root.transform(), &c.q, &mut data);
        let pose = self
            .problem
            .world()
            .held_pose(&self.problem.holds[hold], &data);
        (pose.rotation * axis)
            .dot(crate::geometry::Vec3::Z)
            .clamp(-1.0, 1.0)
            .acos()
    }

    pub(super) fn level(&self, c: &mut Config) {
        let fig = &self.problem.figure;
        for (hold, axis, dofs) in &self.holds {
            for _ in 0..3 {
                let t0 = self.tilt(c, *hold, *axis);
                if t0 < 1e-3 {
                    break;
                }
                let h = 1e-5;
                let grad: Vec<f64> = dofs
                    .iter()
                    .map(|d| {
                        let mut e = c.clone();
                        e.q[d.index()] += h;
                        (self.tilt(&e, *hold, *axis) - t0) / h
                    })
                    .collect();
                let g2: f64 = grad.iter().map(|g| g * g).sum();
                if g2 < 1e-12 {
                    break;
                }
                for (d, g) in dofs.iter().zip(&grad) {
                    let dof = fig.dof(*d);
                    let step = (-t0 * g / g2).clamp(-0.2, 0.2);
                    let x = &mut c.q[d.index()];
                    *x = (*x + step).clamp(dof.lower_rad, dof.upper_rad);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::Held;
    use crate::geometry::Vec3;
    use crate::ids::ObjectId;
    use crate::model::{build_human, BodyParameters, Sex};
    use crate::planner::problem::Problem;
    use crate::scene::{Scene, SceneObject};

    /// A can held upright in the left hand, the wrist then flexed and deviated and the forearm
    /// turned: levelling brings it back upright by those DOFs alone.
    #[test]
    fn the_leveller_sets_a_tipped_can_upright_with_wrist_and_forearm() {
        let figure = build_human(&BodyParameters {
            stature_m: 1.75,
            mass_kg: 75.0,
            sex: Sex::Male,
        })
        .expect("the default human builds");
        let mut start = Config {
            root: figure.standing_root(0.0, 0.0, 0.0),
            q: figure.posture("arms_forward").expect("posture").q.clone(),
        };
        let dof = |n: &str| figure.dof_by_name(n).expect("dof");
        let elbow = dof("elbow_l_flexion");
        start.q[elbow.index()] = 1.2;
        let mut data = KinematicsData::new(&figure);
        forward_kinematics(&figure, &start.root.transform(), &start.q, &mut data);
        let hand = figure.link_by_name("hand_l").expect("hand");
        let at = data.world_from_link[hand.index()].transform_point(figure.link(hand).tip_m);
        let scene = Scene {
            objects: vec![SceneObject::test_box(
                "can",
                [0.03, 0.03, 0.06],
                at.to_array(),
                true,
                0.5,
            )],
            floor: None,
        };
        let holds = vec![Held {
            object: ObjectId::from_index(0),
            link: hand,
            link_from_object: data.world_from_link[hand.index()].inverse()
                * scene.objects[0].world_from_object,
            upright: None,
        }];
        let problem = Problem::new(
            "level",
            figure.clone(),
            scene,
            holds,
            start.clone(),
            start.clone(),
        )
        .expect("a valid problem");
        let leveller = Leveller::new(&problem);
        let axis = Vec3::Z;
        assert!(leveller.tilt(&start, 0, axis) < 1e-6);
        let mut tipped = start.clone();
        tipped.q[dof("wrist_l_flexion").index()] += 0.5;
        tipped.q[dof("wrist_l_deviation").index()] += 0.2;
        tipped.q[dof("forearm_l_pronation").index()] -= 0.3;
        let before = leveller.tilt(&tipped, 0, axis);
        assert!(before > 0.4, "{before}");
        let mut levelled = tipped.clone();
        leveller.level(&mut levelled);
        let after = leveller.tilt(&levelled, 0, axis);
        assert!(after < 0.02, "tilt {before} -> {after}");
        let turned = [
            "wrist_l_flexion",
            "wrist_l_deviation",
            "forearm_l_pronation",
        ]
        .map(dof);
        for (d, (a, b)) in tipped.q.iter().zip(&levelled.q).enumerate() {
            if !turned.iter().any(|t| t.index() == d) {
                assert_eq!(a, b, "DOF {} moved", figure.dofs()[d].name);
            }
        }
    }
}
