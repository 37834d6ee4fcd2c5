//! How upright a held object can still be made: the least tilt its holder's not yet planned
//! DOFs can bring it to. A group planned before the wrist cannot level a load itself, but it
//! must not leave the wrist no way to: a stage checks a held object's `keep_upright` tolerance
//! against this least tilt while the levelling DOFs are still to be planned (and the object,
//! levelled so, against the scene), and against the tilt itself once they are.

use super::Held;
use crate::geometry::{Quat, Vec3};
use crate::ids::{DofId, JointId};
use crate::kinematics::KinematicsData;
use crate::model::Figure;

/// Gauss-Newton steps of [`Held::least_tilt`].
const STEPS: usize = 4;

impl Held {
    /// The DOFs that level this held object about its holder: the holder's own joint's and the
    /// last DOF of the joint above (for the human hand, the wrist's flexion and deviation and
    /// the forearm's pronation).
    pub fn levelling_dofs(&self, figure: &Figure) -> Vec<DofId> {
        let mut dofs = Vec::new();
        if let Some(j) = figure.link(self.link).joint {
            dofs.extend(figure.joint(j).dofs.iter().copied());
            let above = figure.joint(j).parent;
            if let Some(pj) = figure.link(above).joint {
                dofs.extend(figure.joint(pj).dofs.last().copied());
            }
        }
        dofs
    }

    /// The least tilt from vertical (rad) of this held object that turning `free` (DOFs on its
    /// holder's chain) within their limits reaches, from angles `q` with kinematics `data`: a
    /// few Gauss-Newton steps on the tilt, the rotations of the chain below the first free DOF's
    /// joint recomposed (no full forward kinematics). The tilt itself when `free` is empty or
    /// the hold keeps no axis upright.
    pub fn least_tilt(
        &self,
        figure: &Figure,
        data: &KinematicsData,
        q: &[f64],
        free: &[DofId],
    ) -> f64 {
        self.levelled(figure, data, q, free).0
    }

    /// Whether turning `free` can bring this held object within `tol` of upright:
    /// `least_tilt(..) <= tol`, the same answer, the descent stopped as soon as it gets there
    /// (it only goes down, so where it ends is no higher).
    pub fn can_level_within(
        &self,
        figure: &Figure,
        data: &KinematicsData,
        q: &[f64],
        free: &[DofId],
        tol: f64,
    ) -> bool {
        self.levelled_until(figure, data, q, free, tol).0 <= tol
    }

    /// [`Held::least_tilt`], and the holder's world rotation that reaches it.
    pub fn levelled(
        &self,
        figure: &Figure,
        data: &KinematicsData,
        q: &[f64],
        free: &[DofId],
    ) -> (f64, Quat) {
        self.levelled_until(figure, data, q, free, f64::NEG_INFINITY)
    }

    /// [`Held::levelled`], the descent stopped once the tilt is `enough` or less.
    fn levelled_until(
        &self,
        figure: &Figure,
        data: &KinematicsData,
        q: &[f64],
        free: &[DofId],
        enough: f64,
    ) -> (f64, Quat) {
        let now = data.world_from_link[self.link.index()].rotation;
        let Some((axis, _)) = self.upright else {
            return (0.0, now);
        };
        // The joints from the first one with a free DOF down to the holder.
        let mut joints: Vec<JointId> = Vec::new();
        let mut link = self.link;
        while let Some(j) = figure.link(link).joint {
            joints.push(j);
            if free.iter().any(|d| figure.dof(*d).joint == j) && {
                let first = figure.joint(j);
                !free
                    .iter()
                    .any(|d| is_above(figure, figure.dof(*d).joint, first.parent))
            } {
                break;
            }
            link = figure.joint(j).parent;
        }
        joints.reverse();
        let Some(&top) = joints.first() else {
            return (tilt_of(self, now, axis), now);
        };
        let base = data.world_from_link[figure.joint(top).parent.index()].rotation;
        let holder_at = |x: &[f64]| {
            let mut r = base;
            for &j in &joints {
                for &d in &figure.joint(j).dofs {
                    let angle = free
                        .iter()
                        .position(|f| *f == d)
                        .map_or(q[d.index()], |k| x[k]);
                    r *= Quat::from_axis_angle(figure.dof(d).axis, angle);
                }
            }
            r
        };
        let tilt_at = |x: &[f64]| tilt_of(self, holder_at(x), axis);
        let mut x: Vec<f64> = free.iter().map(|d| q[d.index()]).collect();
        let mut t = tilt_at(&x);
        for _ in 0..STEPS {
            if t < 1e-4 || t <= enough {
                break;
            }
            let h = 1e-5;
            let grad: Vec<f64> = (0..x.len())
                .map(|k| {
                    let mut e = x.clone();
                    e[k] += h;
                    (tilt_at(&e) - t) / h
                })
                .collect();
            let g2: f64 = grad.iter().map(|g| g * g).sum();
            if g2 < 1e-12 {
                break;
            }
            let mut next = x.clone();
            for (k, d) in free.iter().enumerate() {
                let dof = figure.dof(*d);
                let step = (-t * grad[k] / g2).clamp(-0.5, 0.5);
                next[k] = (x[k] + step).clamp(dof.lower_rad, dof.upper_rad);
            }
            let tn = tilt_at(&next);
            if tn >= t {
                break;
            }
            (x, t) = (next, tn);
        }
        (t, holder_at(&x))
    }
}

/// Whether joint `j` lies on the chain above `link` (between the root and it).
fn is_above(figure: &Figure, j: JointId, mut link: crate::ids::LinkId) -> bool {
    while let Some(k) = figure.link(link).joint {
        if k == j {
            return true;
        }
        link = figure.joint(k).parent;
    }
    false
}

/// The tilt of `held`'s up `axis` when its holder's world rotation is `holder`.
fn tilt_of(held: &Held, holder: Quat, axis: Vec3) -> f64 {
    (holder * held.link_from_object.rotation * axis)
        .dot(Vec3::Z)
        .clamp(-1.0, 1.0)
        .acos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{build_human, BodyParameters};
    use rand::{Rng, SeedableRng};

    /// The early-stopping question answers as the least tilt does, on both sides: a box held in
    /// the right hand, random arm postures and up axes, random subsets of the levelling DOFs,
    /// tolerances from 1 to 40 degrees.
    #[test]
    fn can_level_within_is_least_tilt_within() {
        let fig = build_human(&BodyParameters::default()).expect("human");
        let hand = fig.link_by_name("hand_r").expect("link");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut data = KinematicsData::new(&fig);
        let dofs: Vec<DofId> = [
            "wrist_r_flexion",
            "wrist_r_deviation",
            "forearm_r_pronation",
        ]
        .iter()
        .map(|n| fig.dof_by_name(n).expect("dof"))
        .collect();
        let (mut yes, mut no) = (0, 0);
        for trial in 0..400 {
            let q: Vec<f64> = fig
                .dofs()
                .iter()
                .map(|d| rng.random_range(d.lower_rad..=d.upper_rad))
                .collect();
            let root = fig.standing_root(0.0, 0.0, 0.0).transform();
            crate::kinematics::forward_kinematics(&fig, &root, &q, &mut data);
            let axis = Vec3::new(rng.random(), rng.random(), rng.random::<f64>()).normalize();
            let held = Held {
                object: crate::ids::ObjectId::from_index(0),
                link: hand,
                link_from_object: crate::geometry::Transform::IDENTITY,
                upright: Some((axis, 0.1)),
            };
            let mask = trial % 8;
            let free: Vec<DofId> = (0..3)
                .filter(|k| mask & (1 << k) != 0)
                .map(|k| dofs[k])
                .collect();
            let tol = rng.random_range(1.0f64..40.0).to_radians();
            let least = held.least_tilt(&fig, &data, &q, &free);
            let can = held.can_level_within(&fig, &data, &q, &free, tol);
            assert_eq!(can, least <= tol, "trial {trial}: least {least} tol {tol}");
            if can {
                yes += 1
            } else {
                no += 1
            }
        }
        assert!(yes > 50 && no > 50, "{yes} {no}");
    }
}
