//! Clearing a posture that reaches its targets but touches something: the contacts' witness
//! points pushed apart along their normals in the null space of the targets (task-priority
//! inverse kinematics, Nakamura, Hanafusa & Yoshikawa 1987; the collision-avoidance use of it,
//! Maciejewski & Klein 1985, Int J Robot Res 4(3)). The DOFs that move the touching links join
//! the solve, so a head against a rail ducks with the neck and the trunk, and an elbow against a
//! slot's edge turns the shoulder.
//!
//! Entry point: [`clear_posture`].

use nalgebra::{DMatrix, DVector};
use parry3d_f64::query;

use super::pair::world;
use super::{CollisionWorld, Held};
use crate::geometry::{Transform, Vec3};
use crate::ids::{DofId, LinkId};
use crate::kinematics::ik::{residuals, rows, targets_jacobian, IkTarget};
use crate::kinematics::{dofs_moving, forward_kinematics, point_jacobian, KinematicsData};
use crate::model::Figure;

/// Steps of [`clear_posture`] at most.
const STEPS: usize = 80;
/// Largest change of a DOF in one step (rad).
const STEP_RAD: f64 = 0.05;
/// Deepest contacts used in one step.
const MOST_CONTACTS: usize = 8;

/// A contact to push apart: a point of `link` (world), the direction it must move, and how far.
#[derive(Clone, Debug)]
pub struct PushOut {
    /// The link to move.
    pub link: LinkId,
    /// The witness point on it (world, m).
    pub point: Vec3,
    /// Unit direction the point must move to separate.
    pub away: Vec3,
    /// How far (m): the margin less the signed distance.
    pub depth: f64,
}

impl CollisionWorld {
    /// Every contact of the posture in `data` closer than `margin`, as push-outs: links against
    /// the scene and the floor (where not allowed), links against links (both pushed, allowed
    /// pairs excepted), held objects against the scene (their holders pushed).
    pub fn push_outs(&self, figure: &Figure, data: &KinematicsData, margin: f64) -> Vec<PushOut> {
        let mut out = Vec::new();
        let mut add = |link: LinkId, c: &query::Contact, first: bool| {
            let (point, normal) = if first {
                (c.point1, c.normal1)
            } else {
                (c.point2, c.normal2)
            };
            out.push(PushOut {
                link,
                point,
                away: -normal,
                depth: margin - c.dist,
            });
        };
        let mut floor_out = Vec::new();
        let n = figure.links().len();
        for i in 0..n {
            let l = LinkId::from_index(i);
            let p = &data.world_from_link[i];
            for c in &self.links[i] {
                let wc = world(p, c);
                // The floor from the shape's bounds: its lowest point lifted straight up.
                if let Some((h, allowed, _)) = &self.floor {
                    if !allowed[i] {
                        if let Some(b) = super::pair::aabb_of(p, std::slice::from_ref(c)) {
                            if b.mins.z < h + margin {
                                floor_out.push(PushOut {
                                    link: l,
                                    point: Vec3::new(
                                        0.5 * (b.mins.x + b.maxs.x),
                                        0.5 * (b.mins.y + b.maxs.y),
                                        b.mins.z,
                                    ),
                                    away: Vec3::Z,
                                    depth: h + margin - b.mins.z,
                                });
                            }
                        }
                    }
                }
                for (j, o) in self.objects.iter().enumerate() {
                    if self.is_held(j) || o.allowed[i] {
                        continue;
                    }
                    let wo = world(&o.world_from_object, &o.collider);
                    if let Ok(Some(k)) =
                        query::contact(&wc, &*c.shape, &wo, &*o.collider.shape, margin)
                    {
                        add(l, &k, true);
                    }
                }
            }
            for j in i + 1..n {
                let m = LinkId::from_index(j);
                if self.allowed.allows(l, m) {
                    continue;
                }
                let q = &data.world_from_link[j];
                for a in &self.links[i] {
                    for b in &self.links[j] {
                        if let Ok(Some(k)) =
                            query::contact(&world(p, a), &*a.shape, &world(q, b), &*b.shape, margin)
                        {
                            add(l, &k, true);
                            add(m, &k, false);
                        }
                    }
                }
            }
        }
        for h in &self.held {
            self.held_push_outs(h, data, margin, &mut add);
        }
        out.extend(floor_out);
        out
    }

    fn held_push_outs(
        &self,
        h: &Held,
        data: &KinematicsData,
        margin: f64,
        add: &mut impl FnMut(LinkId, &query::Contact, bool),
    ) {
        let pose = self.held_pose(h, data);
        let o = &self.objects[h.object.index()];
        let wh = world(&pose, &o.collider);
        for (j, s) in self.objects.iter().enumerate() {
            if j == h.object.index() || self.is_held(j) {
                continue;
            }
            let ws = world(&s.world_from_object, &s.collider);
            if let Ok(Some(k)) =
                query::contact(&wh, &*o.collider.shape, &ws, &*s.collider.shape, margin)
            {
                add(h.link, &k, true);
            }
        }
    }
}

/// Moves `q` (a posture that reaches `targets` from root `root`) until nothing is closer than
/// `margin`, keeping the targets: each step solves the targets' residual first and, in the
/// null space of their Jacobian, the deepest contacts' push-outs; the DOFs that move the
/// targets' links and the touching links take part, within their limits. Returns the cleared
/// posture, or `None` when it stays in contact or loses its targets (`tolerance`: m, rad). With
/// `only`, no DOF outside it moves (the pelvis kept where it stands, say).
#[allow(clippy::too_many_arguments)]
pub fn clear_posture(
    world: &CollisionWorld,
    figure: &Figure,
    root: &Transform,
    q: &[f64],
    targets: &[IkTarget],
    margin: f64,
    tolerance: (f64, f64),
    only: Option<&[DofId]>,
) -> Option<Vec<f64>> {
    let mut q = q.to_vec();
    let mut data = KinematicsData::new(figure);
    let mut col = vec![Vec3::ZERO; figure.dof_count()];
    let links: Vec<LinkId> = targets.iter().map(|t| t.link).collect();
    let mut dofs: Vec<DofId> = dofs_moving(figure, &links);
    for _ in 0..STEPS {
        forward_kinematics(figure, root, &q, &mut data);
        let (e, pos, ori) = residual(targets, &data);
        let mut pushes = world.push_outs(figure, &data, margin);
        if pushes.is_empty() && pos <= tolerance.0 && ori <= tolerance.1 {
            return world.contacts(figure, &data, 0.0).is_empty().then_some(q);
        }
        for p in &pushes {
            for d in figure.chain_dofs(p.link) {
                if !dofs.contains(d) {
                    dofs.push(*d);
                }
            }
        }
        dofs.sort();
        // (a DOF fixed by its limits, a free root nothing holds up, cannot take part)
        dofs.retain(|d| !figure.dof(*d).is_fixed() && only.is_none_or(|o| o.contains(d)));
        pushes.sort_by(|a, b| b.depth.total_cmp(&a.depth));
        pushes.truncate(MOST_CONTACTS);
        let n = dofs.len();
        let rows = e.len();
        let mut jt = DMatrix::zeros(rows, n);
        targets_jacobian(figure, &data, targets, &dofs, &mut jt, &mut col);
        let mut jc = DMatrix::zeros(pushes.len(), n);
        let mut dc = DVector::zeros(pushes.len());
        for (r, p) in pushes.iter().enumerate() {
            point_jacobian(figure, &data, p.link, p.point, &mut col);
            for (k, d) in dofs.iter().enumerate() {
                jc[(r, k)] = p.away.dot(col[d.index()]);
            }
            dc[r] = p.depth.min(0.02);
        }
        let lambda = 1e-2;
        let jjt = &jt * jt.transpose() + DMatrix::identity(rows, rows) * lambda * lambda;
        let chol = jjt.cholesky()?;
        let dq1 = jt.transpose() * chol.solve(&e);
        // The null space projector of the targets, applied to the contacts' rows.
        let proj = DMatrix::identity(n, n) - jt.transpose() * chol.solve(&jt);
        let jcn = &jc * &proj;
        let m = pushes.len();
        let cc = &jcn * jcn.transpose() + DMatrix::identity(m, m) * lambda * lambda;
        let dq2 = match cc.cholesky() {
            Some(c) => jcn.transpose() * c.solve(&(dc - &jc * &dq1)),
            None => DVector::zeros(n),
        };
        let mut dq = dq1 + proj * dq2;
        let largest = dq.amax();
        if largest > STEP_RAD {
            dq *= STEP_RAD / largest;
        }
        for (k, d) in dofs.iter().enumerate() {
            let dof = figure.dof(*d);
            let x = &mut q[d.index()];
            *x = (*x + dq[k]).clamp(dof.lower_rad, dof.upper_rad);
        }
    }
    None
}

/// The targets' weighted residual (the goal IK's), and the largest position and orientation
/// errors.
fn residual(targets: &[IkTarget], data: &KinematicsData) -> (DVector<f64>, f64, f64) {
    let mut e = DVector::zeros(rows(targets));
    let (pos, ori) = residuals(data, targets, &mut e);
    (e, pos, ori)
}
