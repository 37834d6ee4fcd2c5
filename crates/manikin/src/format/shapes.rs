//! Shapes as the output files describe them: the exact `extras.collision` entries of DESIGN 10
//! and triangle meshes for display.
//!
//! Entry points: [`collision_entries`], [`display_mesh`].
//!
//! A cylinder has no exact entry in DESIGN 10's list; it is written as the convex hull of a
//! prism circumscribed about it ([`crate::geometry::cylinder_prism`]), a shape that contains the cylinder,
//! so an independent check of the file is conservative (never misses a contact).

use parry3d_f64::shape::{Ball, Capsule, ConvexPolyhedron, Cuboid, Cylinder};
use serde_json::{json, Value};

use crate::geometry::{cylinder_prism, GeometryError, Shape, Vec3};

/// Vertices and counter-clockwise triangles.
pub type TriangleMesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// Subdivisions of sphere and capsule display meshes (around, along).
const ROUND_SUBDIV: (u32, u32) = (16, 8);

/// The `extras.collision` entries of a shape, in its owner's frame.
pub fn collision_entries(shape: &Shape) -> Vec<Value> {
    vec![match shape {
        Shape::Sphere { center, radius } => {
            json!({"type": "sphere", "center": center, "radius": radius})
        }
        Shape::Box {
            center,
            half_extents,
            rotation,
        } => {
            json!({"type": "box", "center": center, "half_extents": half_extents, "rotation": rotation})
        }
        Shape::Capsule { a, b, radius } => {
            json!({"type": "capsule", "a": a, "b": b, "radius": radius})
        }
        Shape::Cylinder {
            radius,
            half_height,
        } => json!({"type": "convex", "points": cylinder_prism(*radius, *half_height)}),
        Shape::Convex { points } => json!({"type": "convex", "points": points}),
        Shape::Mesh { .. } => json!({"type": "mesh"}),
    }]
}

/// A triangle mesh of the shape's surface in its owner's frame (exact for boxes, convex hulls and
/// meshes; subdivided for spheres, capsules and cylinders). Triangles wind counter-clockwise
/// seen from outside.
pub fn display_mesh(shape: &Shape) -> Result<TriangleMesh, GeometryError> {
    let c = shape.to_collider()?;
    let (su, sv) = ROUND_SUBDIV;
    let (pts, tris): (Vec<Vec3>, Vec<[u32; 3]>) = match shape {
        Shape::Sphere { radius, .. } => Ball::new(*radius).to_trimesh(su, sv),
        Shape::Box { half_extents, .. } => {
            Cuboid::new(Vec3::new(half_extents[0], half_extents[1], half_extents[2])).to_trimesh()
        }
        Shape::Capsule { a, b, radius } => Capsule::new(
            Vec3::new(a[0], a[1], a[2]),
            Vec3::new(b[0], b[1], b[2]),
            *radius,
        )
        .to_trimesh(su, sv),
        Shape::Cylinder {
            radius,
            half_height,
        } => Cylinder::new(*half_height, *radius).to_trimesh(su),
        Shape::Convex { points } => {
            let p: Vec<Vec3> = points.iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
            ConvexPolyhedron::from_convex_hull(&p)
                .ok_or(GeometryError::DegenerateHull { count: p.len() })?
                .to_trimesh()
        }
        Shape::Mesh {
            vertices,
            triangles,
        } => return Ok((vertices.clone(), triangles.clone())),
    };
    // Capsules and convex hulls are built in the owner's frame already; the others sit at the
    // collider's offset (a sphere's centre, a box's pose, a cylinder's Y-to-Z turn).
    let placed = match shape {
        Shape::Capsule { .. } | Shape::Convex { .. } => pts,
        _ => pts
            .into_iter()
            .map(|p| c.owner_from_shape.transform_point(p))
            .collect(),
    };
    Ok((placed.into_iter().map(|p| [p.x, p.y, p.z]).collect(), tris))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_meshes_lie_on_their_shapes() {
        let s = Shape::Sphere {
            center: [1.0, 2.0, 3.0],
            radius: 0.5,
        };
        let (v, t) = display_mesh(&s).expect("mesh");
        assert!(!t.is_empty());
        for p in v {
            let d = ((p[0] - 1.0).powi(2) + (p[1] - 2.0).powi(2) + (p[2] - 3.0).powi(2)).sqrt();
            assert!((d - 0.5).abs() < 1e-9, "{d}");
        }
        let c = Shape::Capsule {
            a: [0.0, 0.0, 0.0],
            b: [0.0, 0.0, -1.0],
            radius: 0.1,
        };
        let (v, _) = display_mesh(&c).expect("mesh");
        let zmin = v.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
        let zmax = v.iter().map(|p| p[2]).fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (zmin + 1.1).abs() < 1e-9 && (zmax - 0.1).abs() < 1e-9,
            "{zmin} {zmax}"
        );
    }
}
