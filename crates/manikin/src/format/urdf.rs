//! URDF export of a figure (written with `urdf-rs`), so that Pinocchio, MoveIt and MuJoCo load
//! the same figure: the same links, joint centres, axes, limits and masses.
//!
//! Entry point: [`to_urdf`].
//!
//! - A manikin joint of k DOFs becomes k URDF revolute joints in a chain, joined by massless
//!   links named `JOINT__DOF` (URDF joints have one DOF each); the first sits at the joint
//!   centre, the others at the same point, each axis in the frame the earlier ones turned, as
//!   manikin applies them. A free root (the human's pelvis shifting and tilting) hangs from a
//!   link `ROOT__base`, the frame of the figure's root pose, by prismatic and revolute joints.
//! - Link frames are manikin's (parallel to the parent's at q = 0), so a URDF model at angles q
//!   puts every link where manikin does.
//! - Shapes: spheres and boxes as themselves; a capsule as a cylinder and two spheres (URDF has
//!   no capsule); convex hulls and meshes as binary STL files the URDF names by a path relative
//!   to itself (`MESHDIR/LINK_K.stl`).
//! - Inertia: manikin keeps each link's mass and centre of mass (de Leva 1996); the inertia
//!   tensor written is that of the link's collision shapes at uniform density, scaled to its
//!   mass. The chain links between DOFs carry 1e-6 kg (and 1e-12 kg m2) because simulators
//!   refuse moving bodies without mass.
//! - Limits: the DOFs' ranges; effort and velocity 0 (manikin's strength model is per
//!   direction and angle, which URDF cannot say).

use crate::geometry::{Quat, Shape, Vec3};
use crate::ids::LinkId;
use crate::model::{DofKind, Figure};

/// The mass of the links between a joint's DOFs (kg).
const CHAIN_MASS_KG: f64 = 1e-6;
/// Their principal moments (kg m2).
const CHAIN_INERTIA: f64 = 1e-12;

/// A figure as URDF: the document, and the mesh files it names (paths relative to the URDF
/// file, `mesh_dir/...`, with their binary STL bytes).
pub fn to_urdf(figure: &Figure, mesh_dir: &str) -> (String, Vec<(String, Vec<u8>)>) {
    let mut links = Vec::new();
    let mut joints = Vec::new();
    let mut meshes = Vec::new();
    let root_name = figure.link(figure.root()).name.clone();
    for (i, l) in figure.links().iter().enumerate() {
        let (collision, files) = shapes_of(&l.name, &l.shapes, mesh_dir);
        meshes.extend(files);
        links.push(urdf_rs::Link {
            name: l.name.clone(),
            inertial: inertial_of(figure, LinkId::from_index(i)),
            visual: collision
                .iter()
                .map(|c| urdf_rs::Visual {
                    name: None,
                    origin: c.origin.clone(),
                    geometry: c.geometry.clone(),
                    material: None,
                })
                .collect(),
            collision,
        });
    }
    for joint in figure.joints() {
        let (parent, child) = if joint.is_root() {
            let base = format!("{root_name}__base");
            links.push(chain_link(&base));
            (base, root_name.clone())
        } else {
            (
                figure.link(joint.parent).name.clone(),
                figure.link(joint.child).name.clone(),
            )
        };
        let n = joint.dofs.len();
        let mut from = parent;
        for (k, d) in joint.dofs.iter().enumerate() {
            let dof = figure.dof(*d);
            let to = if k + 1 == n {
                child.clone()
            } else {
                let name = format!("{}__{}", joint.name, dof.name);
                links.push(chain_link(&name));
                name
            };
            let origin = if k == 0 { joint.origin_m } else { Vec3::ZERO };
            joints.push(urdf_rs::Joint {
                name: dof.name.clone(),
                joint_type: match dof.kind {
                    DofKind::Revolute => urdf_rs::JointType::Revolute,
                    DofKind::Prismatic => urdf_rs::JointType::Prismatic,
                },
                origin: urdf_rs::Pose {
                    xyz: urdf_rs::Vec3(origin.to_array()),
                    rpy: urdf_rs::Vec3([0.0; 3]),
                },
                parent: urdf_rs::LinkName { link: from.clone() },
                child: urdf_rs::LinkName { link: to.clone() },
                axis: urdf_rs::Axis {
                    xyz: urdf_rs::Vec3(dof.axis.to_array()),
                },
                limit: urdf_rs::JointLimit {
                    lower: dof.lower_rad,
                    upper: dof.upper_rad,
                    effort: 0.0,
                    velocity: 0.0,
                },
                calibration: None,
                dynamics: None,
                mimic: None,
                safety_controller: None,
            });
            from = to;
        }
    }
    let robot = urdf_rs::Robot {
        name: figure.name().to_string(),
        links,
        joints,
        materials: Vec::new(),
    };
    let text = urdf_rs::write_to_string(&robot).unwrap_or_default();
    (text, meshes)
}

/// A massless link of a DOF chain.
fn chain_link(name: &str) -> urdf_rs::Link {
    urdf_rs::Link {
        name: name.to_string(),
        inertial: urdf_rs::Inertial {
            origin: urdf_rs::Pose::default(),
            mass: urdf_rs::Mass {
                value: CHAIN_MASS_KG,
            },
            inertia: urdf_rs::Inertia {
                ixx: CHAIN_INERTIA,
                iyy: CHAIN_INERTIA,
                izz: CHAIN_INERTIA,
                ..Default::default()
            },
        },
        visual: Vec::new(),
        collision: Vec::new(),
    }
}

/// A link's mass, centre of mass and inertia (its shapes' at uniform density, scaled to its
/// mass).
fn inertial_of(figure: &Figure, link: LinkId) -> urdf_rs::Inertial {
    let l = figure.link(link);
    let mut total: Option<parry3d_f64::mass_properties::MassProperties> = None;
    for s in &l.shapes {
        if let Ok(c) = s.to_collider() {
            let mp = c
                .shape
                .mass_properties(1.0)
                .transform_by(&c.owner_from_shape);
            total = Some(match total {
                Some(t) => t + mp,
                None => mp,
            });
        }
    }
    let inertia = match total {
        Some(mut mp) if mp.mass() > 0.0 && l.mass_kg > 0.0 => {
            mp.set_mass(l.mass_kg, true);
            let m = mp.reconstruct_inertia_matrix();
            urdf_rs::Inertia {
                ixx: m.x_axis.x,
                ixy: m.y_axis.x,
                ixz: m.z_axis.x,
                iyy: m.y_axis.y,
                iyz: m.z_axis.y,
                izz: m.z_axis.z,
            }
        }
        _ => urdf_rs::Inertia {
            ixx: CHAIN_INERTIA,
            iyy: CHAIN_INERTIA,
            izz: CHAIN_INERTIA,
            ..Default::default()
        },
    };
    urdf_rs::Inertial {
        origin: urdf_rs::Pose {
            xyz: urdf_rs::Vec3(l.com_m.to_array()),
            rpy: urdf_rs::Vec3([0.0; 3]),
        },
        mass: urdf_rs::Mass {
            value: l.mass_kg.max(CHAIN_MASS_KG),
        },
        inertia,
    }
}

/// The URDF `rpy` of a rotation (fixed X, then Y, then Z).
fn rpy_of(q: Quat) -> [f64; 3] {
    let [yaw, pitch, roll] = crate::geometry::yaw_pitch_roll(q);
    [roll, pitch, yaw]
}

/// A link's shapes as URDF collision elements, with the mesh files they name.
fn shapes_of(
    link: &str,
    shapes: &[Shape],
    mesh_dir: &str,
) -> (Vec<urdf_rs::Collision>, Vec<(String, Vec<u8>)>) {
    let mut out = Vec::new();
    let mut files = Vec::new();
    let at = |p: Vec3, q: Quat, geometry: urdf_rs::Geometry| urdf_rs::Collision {
        name: None,
        origin: urdf_rs::Pose {
            xyz: urdf_rs::Vec3(p.to_array()),
            rpy: urdf_rs::Vec3(rpy_of(q)),
        },
        geometry,
    };
    for (k, s) in shapes.iter().enumerate() {
        match s {
            Shape::Sphere { center, radius } => out.push(at(
                Vec3::from_array(*center),
                Quat::IDENTITY,
                urdf_rs::Geometry::Sphere { radius: *radius },
            )),
            Shape::Box {
                center,
                half_extents,
                rotation,
            } => out.push(at(
                Vec3::from_array(*center),
                Quat::from_xyzw(rotation[0], rotation[1], rotation[2], rotation[3]).normalize(),
                urdf_rs::Geometry::Box {
                    size: urdf_rs::Vec3(half_extents.map(|h| 2.0 * h)),
                },
            )),
            Shape::Capsule { a, b, radius } => {
                let (a, b) = (Vec3::from_array(*a), Vec3::from_array(*b));
                let d = b - a;
                if d.length() > 1e-12 {
                    out.push(at(
                        (a + b) * 0.5,
                        Quat::from_rotation_arc(Vec3::Z, d.normalize()),
                        urdf_rs::Geometry::Cylinder {
                            radius: *radius,
                            length: d.length(),
                        },
                    ));
                }
                for end in [a, b] {
                    out.push(at(
                        end,
                        Quat::IDENTITY,
                        urdf_rs::Geometry::Sphere { radius: *radius },
                    ));
                }
            }
            Shape::Cylinder {
                radius,
                half_height,
            } => out.push(at(
                Vec3::ZERO,
                Quat::IDENTITY,
                urdf_rs::Geometry::Cylinder {
                    radius: *radius,
                    length: 2.0 * half_height,
                },
            )),
            Shape::Convex { points } => {
                let pts: Vec<Vec3> = points.iter().map(|p| Vec3::from_array(*p)).collect();
                let (v, t) = parry3d_f64::transformation::convex_hull(&pts);
                let v: Vec<[f64; 3]> = v.iter().map(|p| p.to_array()).collect();
                let name = format!("{mesh_dir}/{link}_{k}.stl");
                files.push((name.clone(), stl_bytes(&v, &t)));
                out.push(mesh_at(&name));
            }
            Shape::Mesh {
                vertices,
                triangles,
            } => {
                let name = format!("{mesh_dir}/{link}_{k}.stl");
                files.push((name.clone(), stl_bytes(vertices, triangles)));
                out.push(mesh_at(&name));
            }
        }
    }
    (out, files)
}

/// A collision element naming a mesh file in the link frame.
fn mesh_at(name: &str) -> urdf_rs::Collision {
    urdf_rs::Collision {
        name: None,
        origin: urdf_rs::Pose::default(),
        geometry: urdf_rs::Geometry::Mesh {
            filename: name.to_string(),
            scale: None,
        },
    }
}

/// A binary STL of triangles.
fn stl_bytes(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<u8> {
    let v = |i: u32| {
        let p = vertices[i as usize];
        stl_io::Vertex::new([p[0] as f32, p[1] as f32, p[2] as f32])
    };
    let tris: Vec<stl_io::Triangle> = triangles
        .iter()
        .map(|t| {
            let (a, b, c) = (
                Vec3::from_array(vertices[t[0] as usize]),
                Vec3::from_array(vertices[t[1] as usize]),
                Vec3::from_array(vertices[t[2] as usize]),
            );
            let n = (b - a).cross(c - a).normalize_or_zero();
            stl_io::Triangle {
                normal: stl_io::Normal::new([n.x as f32, n.y as f32, n.z as f32]),
                vertices: [v(t[0]), v(t[1]), v(t[2])],
            }
        })
        .collect();
    let mut out = Vec::new();
    // Writing into memory cannot fail.
    let _ = stl_io::write_stl(&mut out, tris.iter());
    out
}

/// The transform of a URDF origin (for tests).
#[cfg(test)]
fn pose_of(p: &urdf_rs::Pose) -> crate::geometry::Transform {
    crate::geometry::pose_from_xyz_rpy(p.xyz.0, p.rpy.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{build_human, BodyParameters};

    #[test]
    fn the_human_exports_every_dof_as_a_urdf_joint_and_reads_back() {
        let fig = build_human(&BodyParameters::default()).expect("human");
        let (text, meshes) = to_urdf(&fig, "meshes");
        let robot = urdf_rs::read_from_string(&text).expect("a URDF that urdf-rs reads");
        let revolute: Vec<&str> = robot
            .joints
            .iter()
            .filter(|j| j.joint_type != urdf_rs::JointType::Fixed)
            .map(|j| j.name.as_str())
            .collect();
        let dofs: Vec<&str> = fig.dofs().iter().map(|d| d.name.as_str()).collect();
        assert_eq!(revolute.len(), dofs.len());
        for d in &dofs {
            assert!(revolute.contains(d), "{d} missing");
        }
        // the human's hulls are written as STL files, each read back as a mesh
        assert!(!meshes.is_empty());
        for (name, bytes) in &meshes {
            let mesh = stl_io::read_stl(&mut std::io::Cursor::new(bytes)).expect("STL");
            assert!(mesh.faces.len() >= 4, "{name}");
        }
        // a box's origin turns as it does
        let q = Quat::from_rotation_y(0.3);
        let (c, _) = shapes_of(
            "l",
            &[Shape::Box {
                center: [0.1, 0.0, 0.0],
                half_extents: [0.1, 0.2, 0.3],
                rotation: [q.x, q.y, q.z, q.w],
            }],
            "m",
        );
        let back = pose_of(&c[0].origin);
        assert!((back.rotation.dot(q)).abs() > 1.0 - 1e-12);
    }
}
