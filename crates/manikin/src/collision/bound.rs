//! Cheap conservative pre-checks before parry's exact queries: what a pair of colliders' bounds
//! prove about their distance without running GJK.
//!
//! Every collider gets a [`Bound`] when the world is built: the box it fills in its owner's frame
//! (transformed per query into a world box that contains it: the culling box), and, for the
//! pairs the figure meets most, either its core (the segment and radius of a capsule, the centre
//! and radius of a ball) or its faces' planes (a convex hull's or a box's, `n . x <= d`).
//!
//! A capsule against a polytope is far apart when, for some face plane of the polytope, both
//! ends of the capsule's segment lie beyond it by more than the radius plus the margin: every
//! point of the segment is then beyond it (the signed distance to a plane is linear along a
//! segment), every point of the polytope is behind it, so the distance exceeds that amount. The
//! bound is exact where the nearest feature of the polytope is a face and a lower bound
//! everywhere. Where no face plane proves it (a segment passing a hull's edge, across two of
//! its faces), one more axis is tried: the direction from the polytope's centre to the nearest
//! point of the segment; the pair is apart when the segment's projection on it lies beyond the
//! polytope's (its farthest vertex along it) by more than the radius and the margin, which
//! bounds the distance from below for any direction. Where neither proves "apart" the exact
//! query decides, so the free-cell rule is the exact rule's (a test compares both on random
//! poses).

use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};

use crate::geometry::{Collider, Transform, Vec3};

/// Slack kept over the margin before a bound may call a pair apart (m): far above the rounding
/// of the few products that compute it.
const SLACK_M: f64 = 1e-9;

/// The cheap bounds of one collider, in its owner's frame.
#[derive(Clone, Debug)]
pub(super) struct Bound {
    /// The box the collider fills in its owner's frame.
    pub(super) local_box: Aabb,
    /// What the plane test can use.
    pub(super) kind: BoundKind,
}

/// What the plane test reads of a convex polytope (in its owner's frame).
#[derive(Clone, Debug)]
pub(super) struct Polytope {
    planes: Vec<(Vec3, f64)>,
    vertices: Vec<Vec3>,
    centre: Vec3,
}

impl Polytope {
    fn new(planes: Vec<(Vec3, f64)>, vertices: Vec<Vec3>) -> Polytope {
        let centre = vertices.iter().fold(Vec3::ZERO, |a, v| a + *v) / vertices.len().max(1) as f64;
        Polytope {
            planes,
            vertices,
            centre,
        }
    }
}

/// The part of a [`Bound`] the plane test reads.
#[derive(Clone, Debug)]
pub(super) enum BoundKind {
    /// A capsule's segment ends and radius (a ball: both ends at its centre).
    Core(Vec3, Vec3, f64),
    /// A convex polytope: its face planes (unit normal `n` and offset `d`, the shape being the
    /// points with `n . x <= d` for every plane), its vertices and their centre.
    Planes(Box<Polytope>),
    /// Nothing the plane test uses (cylinders, meshes, half-spaces).
    Other,
}

impl Bound {
    /// The bounds of `c`.
    pub(super) fn of(c: &Collider) -> Bound {
        let t = &c.owner_from_shape;
        let local_box = c.shape.compute_aabb(t);
        let kind = if let Some(cap) = c.shape.as_capsule() {
            BoundKind::Core(
                t.transform_point(cap.segment.a),
                t.transform_point(cap.segment.b),
                cap.radius,
            )
        } else if let Some(ball) = c.shape.as_ball() {
            let p = t.translation;
            BoundKind::Core(p, p, ball.radius)
        } else if let Some(poly) = c.shape.as_convex_polyhedron() {
            let points: Vec<Vec3> = poly
                .points()
                .iter()
                .map(|p| t.transform_point(*p))
                .collect();
            let planes = poly
                .faces()
                .iter()
                .map(|f| {
                    let n = (t.rotation * f.normal).normalize();
                    // the support in n: every point of the hull is behind the plane
                    let d = points.iter().map(|p| n.dot(*p)).fold(f64::MIN, f64::max);
                    (n, d)
                })
                .collect();
            BoundKind::Planes(Box::new(Polytope::new(planes, points)))
        } else if let Some(cuboid) = c.shape.as_cuboid() {
            let h = cuboid.half_extents;
            let planes = [
                (Vec3::X, h.x),
                (-Vec3::X, h.x),
                (Vec3::Y, h.y),
                (-Vec3::Y, h.y),
                (Vec3::Z, h.z),
                (-Vec3::Z, h.z),
            ]
            .into_iter()
            .map(|(n, d)| {
                let n = (t.rotation * n).normalize();
                (n, d + n.dot(t.translation))
            })
            .collect();
            let corners = (0..8)
                .map(|k| {
                    let s = |bit: usize, h: f64| if k & bit == 0 { -h } else { h };
                    t.transform_point(Vec3::new(s(1, h.x), s(2, h.y), s(4, h.z)))
                })
                .collect();
            BoundKind::Planes(Box::new(Polytope::new(planes, corners)))
        } else {
            BoundKind::Other
        };
        Bound { local_box, kind }
    }
}

/// The box containing every collider of `bounds` at owner pose `pose`: their owner-frame boxes
/// merged and carried into the world (looser than the shapes' own world boxes, and far
/// cheaper: one box transformed, not every hull vertex).
pub(super) fn culling_box(pose: &Transform, bounds: &[Bound]) -> Option<Aabb> {
    bounds
        .iter()
        .map(|b| b.local_box)
        .reduce(|a, b| a.merged(&b))
        .map(|b| b.transform_by(pose))
}

/// Whether the bounds prove colliders `a` at `pa` and `b` at `pb` farther apart than `margin`
/// (false: they may be nearer; the exact query decides).
pub(super) fn apart(pa: &Transform, a: &Bound, pb: &Transform, b: &Bound, margin: f64) -> bool {
    match (&a.kind, &b.kind) {
        (BoundKind::Core(s0, s1, r), BoundKind::Planes(poly)) => {
            core_beyond(pa, (*s0, *s1, *r), pb, poly, margin)
        }
        (BoundKind::Planes(poly), BoundKind::Core(s0, s1, r)) => {
            core_beyond(pb, (*s0, *s1, *r), pa, poly, margin)
        }
        _ => false,
    }
}

/// Whether the capsule `core` at `pc` lies beyond polytope `poly` at `pp` by more than its
/// radius and `margin` along one of its face normals, or along the axis from its centre to the
/// segment's nearest point.
fn core_beyond(
    pc: &Transform,
    (s0, s1, r): (Vec3, Vec3, f64),
    pp: &Transform,
    poly: &Polytope,
    margin: f64,
) -> bool {
    let rel = pp.inverse() * *pc;
    let (a, b) = (rel.transform_point(s0), rel.transform_point(s1));
    let need = r + margin.max(0.0) + SLACK_M;
    if poly
        .planes
        .iter()
        .any(|(n, d)| n.dot(a) - d > need && n.dot(b) - d > need)
    {
        return true;
    }
    // The segment's point nearest the centre, and the axis towards it.
    let ab = b - a;
    let len2 = ab.length_squared();
    let s = if len2 > 0.0 {
        ((poly.centre - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let axis = a + ab * s - poly.centre;
    let l = axis.length();
    if l <= need {
        return false;
    }
    let n = axis / l;
    let reach = poly
        .vertices
        .iter()
        .map(|v| n.dot(*v))
        .fold(f64::MIN, f64::max);
    n.dot(a).min(n.dot(b)) - reach > need
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::pair::hit;
    use crate::geometry::{Quat, Shape};
    use rand::{Rng, SeedableRng};

    fn random_pose(rng: &mut impl Rng, spread: f64) -> Transform {
        let axis = Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize();
        Transform::from_parts(
            Vec3::new(
                rng.random_range(-spread..spread),
                rng.random_range(-spread..spread),
                rng.random_range(-spread..spread),
            ),
            Quat::from_axis_angle(axis, rng.random_range(-3.0..3.0)),
        )
    }

    /// Wherever the bounds call a pair apart, the exact query finds it farther than the margin;
    /// and they do call many pairs apart (the pre-check does work). Capsules and balls against
    /// a trunk-like hull and a rotated box, at random poses, near and far.
    #[test]
    fn apart_only_where_the_exact_query_finds_no_hit() {
        let hull: Vec<[f64; 3]> = (0..32)
            .map(|k| {
                let a = (k % 16) as f64 * std::f64::consts::TAU / 16.0;
                let z = if k < 16 { 0.0 } else { 0.25 };
                [0.1 * a.cos(), 0.15 * a.sin(), z]
            })
            .collect();
        let polys = [
            Shape::Convex { points: hull },
            Shape::Box {
                center: [0.05, -0.02, 0.1],
                half_extents: [0.2, 0.05, 0.1],
                rotation: [0.1, 0.2, 0.3, 0.927],
            },
        ];
        let cores = [
            Shape::Capsule {
                a: [0.0, 0.0, 0.0],
                b: [0.0, 0.0, -0.3],
                radius: 0.04,
            },
            Shape::Sphere {
                center: [0.02, 0.0, 0.01],
                radius: 0.05,
            },
        ];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (mut proved, mut trials) = (0, 0);
        for p in &polys {
            let pc = p.to_collider().expect("polytope");
            let pbound = Bound::of(&pc);
            for c in &cores {
                let cc = c.to_collider().expect("core");
                let cbound = Bound::of(&cc);
                for k in 0..4000 {
                    let margin = [0.0, 0.01, 0.05][k % 3];
                    let (x, y) = (random_pose(&mut rng, 0.5), random_pose(&mut rng, 0.5));
                    trials += 1;
                    let exact = hit(&x, &cc, &y, &pc, margin);
                    for claim in [
                        apart(&x, &cbound, &y, &pbound, margin),
                        apart(&y, &pbound, &x, &cbound, margin),
                    ] {
                        if claim {
                            assert!(!exact, "called apart but hits: {x:?} {y:?} m {margin}");
                        }
                    }
                    proved += apart(&x, &cbound, &y, &pbound, margin) as usize;
                }
                // The world box of the owner-frame box holds the shape's own world box.
                let pose = random_pose(&mut rng, 1.0);
                let exact_box = cc.shape.compute_aabb(&(pose * cc.owner_from_shape));
                let culling = culling_box(&pose, std::slice::from_ref(&cbound)).expect("box");
                assert!(culling.contains(&exact_box));
            }
        }
        assert!(proved * 2 > trials, "proved apart {proved} of {trials}");
    }
}
