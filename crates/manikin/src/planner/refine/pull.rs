//! The relaxation's pull in the hands' space: a relaxed posture moves its hands towards the
//! middle of where its neighbours hold them, so that the hands' paths, not only the joints',
//! are pulled taut. A person moving a load between two places moves it nearly in a straight
//! line (hand paths of point-to-point reaches are roughly straight, Morasso 1981, Exp Brain Res
//! 42:223-227; Flash & Hogan 1985); a straight line in joint space bows the hand outwards.

use nalgebra::{DMatrix, DVector};

use super::super::problem::Problem;
use super::super::quality::hand_links;
use crate::cspace::Config;
use crate::geometry::{Transform, Vec3};
use crate::ids::{DofId, LinkId};
use crate::kinematics::{forward_kinematics, point_jacobian, KinematicsData};

/// Damping of the least-squares step that places the hands (m).
const DAMPING_M: f64 = 0.01;

/// The hands' pull of a path: the hand links, the DOFs that move them, and scratch space.
pub(super) struct HandPull<'a> {
    problem: &'a Problem,
    hands: Vec<LinkId>,
    dofs: Vec<DofId>,
    /// Hands measured in the root's frame (the figure walks), else in the world.
    in_root: bool,
    data: std::cell::RefCell<KinematicsData>,
}

impl<'a> HandPull<'a> {
    /// The pull for `problem`'s figure; `in_root` when the path walks.
    pub(super) fn new(problem: &'a Problem, in_root: bool) -> Self {
        let fig = &problem.figure;
        let hands: Vec<LinkId> = hand_links(fig)
            .into_iter()
            .map(LinkId::from_index)
            .collect();
        // (the upper body's DOFs: the pelvis, a free root, and held limbs stay as they are)
        let dofs = crate::kinematics::dofs_moving(fig, &hands)
            .into_iter()
            .filter(|d| !fig.is_root_dof(*d) && !problem.limb_holds.is_held(*d))
            .collect();
        HandPull {
            problem,
            hands,
            dofs,
            in_root,
            data: std::cell::RefCell::new(KinematicsData::new(fig)),
        }
    }

    /// Whether there are hands to pull.
    pub(super) fn active(&self) -> bool {
        !self.hands.is_empty() && !self.dofs.is_empty()
    }

    fn frame(&self, c: &Config) -> Transform {
        if self.in_root {
            c.root.transform().inverse()
        } else {
            Transform::IDENTITY
        }
    }

    /// The hand tips of `c`, in the pull's frame.
    pub(super) fn tips(&self, c: &Config) -> Vec<Vec3> {
        let fig = &self.problem.figure;
        let mut data = self.data.borrow_mut();
        forward_kinematics(fig, &c.root.transform(), &c.q, &mut data);
        let frame = self.frame(c);
        self.hands
            .iter()
            .map(|&l| frame.transform_point(data.world_point(l, fig.link(l).tip_m)))
            .collect()
    }

    /// The posture nearest `joint_step` (the relaxation's move of `c` in joint space) that puts
    /// the hands at `targets` (in the pull's frame): `c + s + J⁺ (δx − J s)` with `s` the joint
    /// step and `J` the hands' Jacobian over the DOFs that move them, damped, within limits.
    pub(super) fn towards(&self, c: &Config, joint_step: &Config, targets: &[Vec3]) -> Config {
        let fig = &self.problem.figure;
        let mut data = self.data.borrow_mut();
        forward_kinematics(fig, &c.root.transform(), &c.q, &mut data);
        let frame = self.frame(c);
        let n = self.dofs.len();
        let rows = 3 * self.hands.len();
        let mut jac = DMatrix::zeros(rows, n);
        let mut e = DVector::zeros(rows);
        let mut col = vec![Vec3::ZERO; fig.dof_count()];
        for (h, &l) in self.hands.iter().enumerate() {
            let p = data.world_point(l, fig.link(l).tip_m);
            let d = targets[h] - frame.transform_point(p);
            (e[3 * h], e[3 * h + 1], e[3 * h + 2]) = (d.x, d.y, d.z);
            point_jacobian(fig, &data, l, p, &mut col);
            for (k, dof) in self.dofs.iter().enumerate() {
                let v = frame.rotation * col[dof.index()];
                (jac[(3 * h, k)], jac[(3 * h + 1, k)], jac[(3 * h + 2, k)]) = (v.x, v.y, v.z);
            }
        }
        let s = DVector::from_iterator(
            n,
            self.dofs
                .iter()
                .map(|d| joint_step.q[d.index()] - c.q[d.index()]),
        );
        let jjt = &jac * jac.transpose() + DMatrix::identity(rows, rows) * DAMPING_M.powi(2);
        let mut out = joint_step.clone();
        let Some(chol) = jjt.cholesky() else {
            return out;
        };
        let fix = jac.transpose() * chol.solve(&(e - &jac * &s));
        for (k, d) in self.dofs.iter().enumerate() {
            let dof = fig.dof(*d);
            let x = c.q[d.index()] + s[k] + fix[k];
            out.q[d.index()] = x.clamp(dof.lower_rad, dof.upper_rad);
        }
        out
    }
}
