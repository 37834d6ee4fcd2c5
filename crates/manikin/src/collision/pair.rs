//! The narrow phase: exact queries between two colliders (parry3d), the bounds used to cull
//! them, and the probe that finds a pair of shape kinds parry has no query for.

use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::query::{self, ClosestPoints};
use parry3d_f64::shape::Segment;

use crate::geometry::{Collider, GeometryError, Shape, Transform, Vec3};

/// A sphere holding every collider (centre in the owner's frame, radius).
pub(super) fn bounding_sphere(colliders: &[Collider]) -> (Vec3, f64) {
    match aabb_of(&Transform::IDENTITY, colliders) {
        Some(b) => {
            let c = (b.mins + b.maxs) * 0.5;
            (c, (b.maxs - c).length())
        }
        None => (Vec3::ZERO, 0.0),
    }
}

pub(super) fn world(t: &Transform, c: &Collider) -> Transform {
    *t * c.owner_from_shape
}

/// Distance-aware overlap test of two colliders at world poses: true when closer than `margin`.
pub(super) fn hit(pa: &Transform, a: &Collider, pb: &Transform, b: &Collider, margin: f64) -> bool {
    let (wa, wb) = (world(pa, a), world(pb, b));
    // Capsule against capsule (most figure pairs): the segments' closest points, exactly, with
    // parry's segment routine instead of the general GJK.
    if let (Some(ca), Some(cb)) = (a.shape.as_capsule(), b.shape.as_capsule()) {
        let (a0, a1) = (
            wa.transform_point(ca.segment.a),
            wa.transform_point(ca.segment.b),
        );
        let (b0, b1) = (
            wb.transform_point(cb.segment.a),
            wb.transform_point(cb.segment.b),
        );
        let (la, lb) = query::details::closest_points_segment_segment_with_locations_nD(
            (&a0, &a1),
            (&b0, &b1),
        );
        let pa = Segment::new(a0, a1).point_at(&la);
        let pb = Segment::new(b0, b1).point_at(&lb);
        let reach = ca.radius + cb.radius + margin.max(0.0);
        return (pa - pb).length_squared() <= reach * reach;
    }
    // Every pair that can meet was found answerable when the world was built
    // (`CollisionWorld::check_pairs`); were one not, it would count as a contact, never as none.
    if margin <= 0.0 {
        return query::intersection_test(&wa, &*a.shape, &wb, &*b.shape)
            .map(|r| r.intersecting)
            .unwrap_or(true);
    }
    match query::closest_points(&wa, &*a.shape, &wb, &*b.shape, margin) {
        Ok(ClosestPoints::Intersecting) | Ok(ClosestPoints::WithinMargin(..)) | Err(_) => true,
        Ok(ClosestPoints::Disjoint) => false,
    }
}

pub(super) fn dist(pa: &Transform, a: &Collider, pb: &Transform, b: &Collider) -> f64 {
    // Answerable by construction (see `hit`); 0, a contact, were it not.
    query::distance(&world(pa, a), &*a.shape, &world(pb, b), &*b.shape)
        .map(|d| d.distance)
        .unwrap_or(0.0)
}

/// Which exact query, if any, parry lacks for this pair of shapes.
pub(super) fn missing_query(a: &Collider, b: &Collider) -> Option<&'static str> {
    let (pa, pb) = (
        Transform::IDENTITY,
        Transform::from_translation(Vec3::new(0.0, 0.0, 10.0)),
    );
    let (wa, wb) = (world(&pa, a), world(&pb, b));
    if query::intersection_test(&wa, &*a.shape, &wb, &*b.shape).is_err() {
        return Some("intersection");
    }
    if query::distance(&wa, &*a.shape, &wb, &*b.shape).is_err() {
        return Some("distance");
    }
    if query::closest_points(&wa, &*a.shape, &wb, &*b.shape, 0.01).is_err() {
        return Some("closest points");
    }
    None
}

pub(super) fn aabb_of(t: &Transform, colliders: &[Collider]) -> Option<Aabb> {
    colliders
        .iter()
        .map(|c| c.shape.compute_aabb(&world(t, c)))
        .reduce(|a, b| a.merged(&b))
}

pub(super) fn shape_kind(c: &Collider) -> String {
    format!("{:?}", c.shape.shape_type()).to_lowercase()
}

/// One exact query between two shapes at world poses: (do they intersect, their distance).
/// The distance is 0 when they intersect.
pub fn shape_query(
    a: &Shape,
    pa: &Transform,
    b: &Shape,
    pb: &Transform,
) -> Result<(bool, f64), GeometryError> {
    let (ca, cb) = (a.to_collider()?, b.to_collider()?);
    let inter = query::intersection_test(&world(pa, &ca), &*ca.shape, &world(pb, &cb), &*cb.shape)
        .map(|r| r.intersecting)
        .map_err(|_| GeometryError::BadMesh {
            reason: format!(
                "parry has no intersection test for {} against {}",
                a.kind(),
                b.kind()
            ),
        })?;
    let d = query::distance(&world(pa, &ca), &*ca.shape, &world(pb, &cb), &*cb.shape)
        .map(|r| r.distance)
        .map_err(|_| GeometryError::BadMesh {
            reason: format!(
                "parry has no distance query for {} against {}",
                a.kind(),
                b.kind()
            ),
        })?;
    Ok((inter, if inter { 0.0 } else { d }))
}
