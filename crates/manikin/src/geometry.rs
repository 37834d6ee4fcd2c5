//! Exact shapes shared by the figure and the scene, and their conversion to parry.
//!
//! Entry points: [`Shape`] (the description, in a local frame), [`Shape::to_collider`] (the
//! parry shape with the transform that puts it in that frame), [`Shape::transformed`],
//! [`pose_from_xyz_rpy`].
//!
//! Frames follow DESIGN 3: right-handed, Z up, metres. A cylinder's and a capsule's axis is the
//! local Z axis; parry's cylinder is built along Y, so the collider carries the rotation that
//! maps its Y onto our Z.

use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::shape::{SharedShape, TriMesh};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A rigid transform (rotation then translation), re-exported from parry.
pub type Transform = Pose;
/// A 3-vector, re-exported from parry.
pub type Vec3 = Vector;
/// A unit quaternion, re-exported from parry.
pub type Quat = Rotation;

/// An exact shape, described in its owner's local frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    /// A ball.
    Sphere {
        /// Centre (m).
        center: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// An oriented box.
    Box {
        /// Centre (m).
        center: [f64; 3],
        /// Half extents along the box's own axes (m).
        half_extents: [f64; 3],
        /// Orientation of the box's axes, quaternion `[x, y, z, w]`.
        rotation: [f64; 4],
    },
    /// A capsule: all points within `radius` of the segment `a`-`b`.
    Capsule {
        /// First end of the axis (m).
        a: [f64; 3],
        /// Second end of the axis (m).
        b: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// A solid cylinder along the local Z axis, centred on the origin.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half of its height (m).
        half_height: f64,
    },
    /// The convex hull of a point set.
    Convex {
        /// The points (m).
        points: Vec<[f64; 3]>,
    },
    /// A triangle mesh (surface only: a shape wholly inside a closed mesh does not touch it).
    Mesh {
        /// Vertices (m).
        vertices: Vec<[f64; 3]>,
        /// Triangles, as indices into `vertices`.
        triangles: Vec<[u32; 3]>,
    },
}

/// Why a shape could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum GeometryError {
    /// A size that must be positive is not.
    #[error("{what} must be a positive finite number, got {value}")]
    NonPositive {
        /// Which size.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// A coordinate is NaN or infinite.
    #[error("{what} must be finite, got {value}")]
    NotFinite {
        /// Which value.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// The convex hull could not be computed.
    #[error(
        "the convex hull of {count} points is degenerate (need at least 4 points not in one plane)"
    )]
    DegenerateHull {
        /// How many points were given.
        count: usize,
    },
    /// The mesh is unusable.
    #[error("the triangle mesh is unusable: {reason}")]
    BadMesh {
        /// What parry reported.
        reason: String,
    },
    /// Two shapes the collision library has no exact query for: refused when the collision
    /// world is built, never treated as "no contact".
    #[error("{0}")]
    UnsupportedPair(Box<UnsupportedPair>),
}

/// The bodies and shape kinds of a [`GeometryError::UnsupportedPair`].
#[derive(Debug, Clone, PartialEq)]
pub struct UnsupportedPair {
    /// The first body.
    pub a: String,
    /// Its shape kind.
    pub a_kind: String,
    /// The second body.
    pub b: String,
    /// Its shape kind.
    pub b_kind: String,
    /// The query that is missing (`intersection`, `distance`, `closest points`).
    pub query: &'static str,
}

impl std::fmt::Display for UnsupportedPair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "`{}` ({}) against `{}` ({}): the collision library has no exact {} query for this pair of shapes; use a convex hull or primitive for one of them",
            self.a, self.a_kind, self.b, self.b_kind, self.query
        )
    }
}

/// A parry shape placed in its owner's frame: `owner_from_shape` then the shape.
#[derive(Clone)]
pub struct Collider {
    /// Where the parry shape sits in the owner's frame.
    pub owner_from_shape: Transform,
    /// The parry shape.
    pub shape: SharedShape,
}

impl std::fmt::Debug for Collider {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Collider")
            .field("owner_from_shape", &self.owner_from_shape)
            .field("shape_type", &self.shape.shape_type())
            .finish()
    }
}

fn v(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

fn positive(what: &'static str, value: f64) -> Result<(), GeometryError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(GeometryError::NonPositive { what, value })
    }
}

fn finite(what: &'static str, values: &[f64]) -> Result<(), GeometryError> {
    match values.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(GeometryError::NotFinite { what, value }),
        None => Ok(()),
    }
}

impl Shape {
    /// A short name of the shape's kind, as written in task files and in `extras.collision`.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::Box { .. } => "box",
            Shape::Capsule { .. } => "capsule",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Convex { .. } => "convex",
            Shape::Mesh { .. } => "mesh",
        }
    }

    /// Checks the sizes and builds the parry collider.
    pub fn to_collider(&self) -> Result<Collider, GeometryError> {
        use parry3d_f64::shape::{Ball, Capsule, ConvexPolyhedron, Cuboid, Cylinder};
        let identity = Transform::IDENTITY;
        Ok(match self {
            Shape::Sphere { center, radius } => {
                finite("sphere centre", center)?;
                positive("sphere radius", *radius)?;
                Collider {
                    owner_from_shape: Transform::from_translation(v(*center)),
                    shape: SharedShape::new(Ball::new(*radius)),
                }
            }
            Shape::Box {
                center,
                half_extents,
                rotation,
            } => {
                finite("box centre", center)?;
                finite("box rotation", rotation)?;
                for h in half_extents {
                    positive("box size", *h)?;
                }
                let q = Quat::from_xyzw(rotation[0], rotation[1], rotation[2], rotation[3]);
                Collider {
                    owner_from_shape: Transform::from_parts(v(*center), q.normalize()),
                    shape: SharedShape::new(Cuboid::new(v(*half_extents))),
                }
            }
            Shape::Capsule { a, b, radius } => {
                finite("capsule end", a)?;
                finite("capsule end", b)?;
                positive("capsule radius", *radius)?;
                Collider {
                    owner_from_shape: identity,
                    shape: SharedShape::new(Capsule::new(v(*a), v(*b), *radius)),
                }
            }
            Shape::Cylinder {
                radius,
                half_height,
            } => {
                positive("cylinder radius", *radius)?;
                positive("cylinder height", *half_height)?;
                Collider {
                    // parry's cylinder axis is Y; a +90 deg turn about X takes Y onto Z.
                    owner_from_shape: Transform::from_rotation(Quat::from_rotation_x(
                        std::f64::consts::FRAC_PI_2,
                    )),
                    shape: SharedShape::new(Cylinder::new(*half_height, *radius)),
                }
            }
            Shape::Convex { points } => {
                for p in points {
                    finite("convex point", p)?;
                }
                let pts: Vec<Vec3> = points.iter().map(|p| v(*p)).collect();
                let hull = ConvexPolyhedron::from_convex_hull(&pts).ok_or(
                    GeometryError::DegenerateHull {
                        count: points.len(),
                    },
                )?;
                Collider {
                    owner_from_shape: identity,
                    shape: SharedShape::new(hull),
                }
            }
            Shape::Mesh {
                vertices,
                triangles,
            } => {
                for p in vertices {
                    finite("mesh vertex", p)?;
                }
                let n = vertices.len() as u32;
                if let Some(t) = triangles.iter().find(|t| t.iter().any(|&i| i >= n)) {
                    return Err(GeometryError::BadMesh {
                        reason: format!("triangle {t:?} refers past the {n} vertices"),
                    });
                }
                let mesh =
                    TriMesh::new(vertices.iter().map(|p| v(*p)).collect(), triangles.clone())
                        .map_err(|e| GeometryError::BadMesh {
                            reason: format!("{e:?}"),
                        })?;
                Collider {
                    owner_from_shape: identity,
                    shape: SharedShape::new(mesh),
                }
            }
        })
    }

    /// The shape moved by `t` (its description in the frame `t` maps from). A cylinder, which
    /// has no pose of its own, becomes its circumscribed prism ([`cylinder_prism`]), a convex
    /// hull that contains it.
    pub fn transformed(&self, t: &Transform) -> Shape {
        let p = |a: &[f64; 3]| t.transform_point(v(*a)).to_array();
        match self {
            Shape::Sphere { center, radius } => Shape::Sphere {
                center: p(center),
                radius: *radius,
            },
            Shape::Box {
                center,
                half_extents,
                rotation,
            } => {
                let q = t.rotation
                    * Quat::from_xyzw(rotation[0], rotation[1], rotation[2], rotation[3]);
                Shape::Box {
                    center: p(center),
                    half_extents: *half_extents,
                    rotation: [q.x, q.y, q.z, q.w],
                }
            }
            Shape::Capsule { a, b, radius } => Shape::Capsule {
                a: p(a),
                b: p(b),
                radius: *radius,
            },
            Shape::Cylinder {
                radius,
                half_height,
            } => Shape::Convex {
                points: cylinder_prism(*radius, *half_height)
                    .iter()
                    .map(p)
                    .collect(),
            },
            Shape::Convex { points } => Shape::Convex {
                points: points.iter().map(p).collect(),
            },
            Shape::Mesh {
                vertices,
                triangles,
            } => Shape::Mesh {
                vertices: vertices.iter().map(p).collect(),
                triangles: triangles.clone(),
            },
        }
    }

    /// The shape with every length multiplied by `s` (about the owner's origin).
    pub fn scaled(&self, s: f64) -> Shape {
        let m = |p: &[f64; 3]| [p[0] * s, p[1] * s, p[2] * s];
        match self {
            Shape::Sphere { center, radius } => Shape::Sphere {
                center: m(center),
                radius: radius * s,
            },
            Shape::Box {
                center,
                half_extents,
                rotation,
            } => Shape::Box {
                center: m(center),
                half_extents: m(half_extents),
                rotation: *rotation,
            },
            Shape::Capsule { a, b, radius } => Shape::Capsule {
                a: m(a),
                b: m(b),
                radius: radius * s,
            },
            Shape::Cylinder {
                radius,
                half_height,
            } => Shape::Cylinder {
                radius: radius * s,
                half_height: half_height * s,
            },
            Shape::Convex { points } => Shape::Convex {
                points: points.iter().map(m).collect(),
            },
            Shape::Mesh {
                vertices,
                triangles,
            } => Shape::Mesh {
                vertices: vertices.iter().map(m).collect(),
                triangles: triangles.clone(),
            },
        }
    }
}

/// Sides of the prism that stands for a cylinder where an exact one cannot (the output files'
/// `extras.collision`, a moved cylinder).
pub const CYLINDER_SIDES: usize = 32;

/// The points of the prism circumscribed about a cylinder (local Z axis, centred): it contains
/// the cylinder, so a check with it is conservative (never misses a contact).
pub fn cylinder_prism(radius: f64, half_height: f64) -> Vec<[f64; 3]> {
    let n = CYLINDER_SIDES;
    let r = radius / (std::f64::consts::PI / n as f64).cos();
    let mut pts = Vec::with_capacity(2 * n);
    for z in [-half_height, half_height] {
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            pts.push([r * a.cos(), r * a.sin(), z]);
        }
    }
    pts
}

/// The transform of a frame at `position` whose rotation is `rpy` = (roll, pitch, yaw) in
/// radians: rotations about the fixed X, then Y, then Z axes (R = Rz(yaw) Ry(pitch) Rx(roll)).
pub fn pose_from_xyz_rpy(position: [f64; 3], rpy: [f64; 3]) -> Transform {
    Transform::from_parts(v(position), quat_from_rpy(rpy))
}

/// The rotation R = Rz(yaw) Ry(pitch) Rx(roll) of `rpy` = (roll, pitch, yaw) in radians.
pub fn quat_from_rpy(rpy: [f64; 3]) -> Quat {
    Quat::from_rotation_z(rpy[2]) * Quat::from_rotation_y(rpy[1]) * Quat::from_rotation_x(rpy[0])
}

/// The `[yaw, pitch, roll]` (rad) of a rotation `Rz(yaw) Ry(pitch) Rx(roll)`: heading about Z,
/// then pitch about the turned Y, then roll about the turned X (the inverse of
/// [`quat_from_rpy`], in the other order of its result). Pitch is in `[-pi/2, pi/2]`.
pub fn yaw_pitch_roll(q: Quat) -> [f64; 3] {
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    [yaw, pitch, roll]
}

/// The transform as a row-major 4x4 homogeneous matrix.
pub fn to_matrix(t: &Transform) -> [[f64; 4]; 4] {
    let m = t.to_mat4();
    let c = m.to_cols_array_2d();
    let mut out = [[0.0; 4]; 4];
    for (r, row) in out.iter_mut().enumerate() {
        for (k, x) in row.iter_mut().enumerate() {
            *x = c[k][r];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cylinder_prism_contains_the_cylinder() {
        let pts = cylinder_prism(0.1, 0.2);
        // Every edge midpoint of the polygon lies on the circle (circumscribed).
        let m = [(pts[0][0] + pts[1][0]) / 2.0, (pts[0][1] + pts[1][1]) / 2.0];
        assert!((m[0].hypot(m[1]) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_moved_shape_keeps_its_form() {
        let t = Transform::from_parts(Vec3::new(1.0, 2.0, 3.0), Quat::from_rotation_x(0.7));
        let b = Shape::Box {
            center: [0.1, 0.0, 0.0],
            half_extents: [0.1, 0.2, 0.3],
            rotation: [0.0, 0.0, 0.0, 1.0],
        };
        let (c0, c1) = (
            b.to_collider().expect("box"),
            b.transformed(&t).to_collider().expect("moved box"),
        );
        let (a0, a1) = (
            c0.shape.compute_aabb(&(t * c0.owner_from_shape)),
            c1.shape.compute_aabb(&c1.owner_from_shape),
        );
        assert!((a0.mins - a1.mins).length() < 1e-12 && (a0.maxs - a1.maxs).length() < 1e-12);
        let Shape::Convex { points } = (Shape::Cylinder {
            radius: 0.1,
            half_height: 0.2,
        })
        .transformed(&t) else {
            panic!("a moved cylinder is a prism")
        };
        assert_eq!(points.len(), 2 * CYLINDER_SIDES);
        let centre = points.iter().fold(Vec3::ZERO, |s, p| s + v(*p)) / points.len() as f64;
        assert!((centre - t.translation).length() < 1e-12);
    }

    #[test]
    fn cylinder_axis_is_local_z() {
        let c = Shape::Cylinder {
            radius: 0.1,
            half_height: 1.0,
        }
        .to_collider()
        .expect("valid cylinder");
        let aabb = c.shape.compute_aabb(&c.owner_from_shape);
        assert!((aabb.maxs.z - 1.0).abs() < 1e-9, "{aabb:?}");
        assert!((aabb.maxs.y - 0.1).abs() < 1e-9, "{aabb:?}");
    }

    #[test]
    fn negative_sizes_are_refused() {
        let e = Shape::Sphere {
            center: [0.0; 3],
            radius: -1.0,
        }
        .to_collider()
        .expect_err("refused");
        assert!(matches!(e, GeometryError::NonPositive { .. }));
        let e = Shape::Sphere {
            center: [0.0; 3],
            radius: f64::NAN,
        }
        .to_collider()
        .expect_err("refused");
        assert!(matches!(e, GeometryError::NonPositive { .. }));
    }

    #[test]
    fn rpy_matches_fixed_axes_convention() {
        // yaw of 90 deg takes +X to +Y.
        let q = quat_from_rpy([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let x = q * Vec3::X;
        assert!((x - Vec3::Y).length() < 1e-12);
        // roll then yaw: +Y goes to +Z by roll, stays +Z under yaw.
        let q = quat_from_rpy([
            std::f64::consts::FRAC_PI_2,
            0.0,
            std::f64::consts::FRAC_PI_2,
        ]);
        assert!((q * Vec3::Y - Vec3::Z).length() < 1e-12);
    }
}
