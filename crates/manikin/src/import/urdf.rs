//! URDF figures, read with `urdf-rs`.
//!
//! Entry point: [`figure_from_urdf`].
//!
//! - Joints: `revolute` and `continuous` (limits of one turn, -pi to pi) become DOFs; `fixed`
//!   merges the child into its parent; a `floating` joint from a root link without mass or
//!   geometry (a `world` link) makes its child the figure's root, as does a root with nothing
//!   else. `prismatic`, `planar`, `spherical`, and a `floating` joint elsewhere are refused:
//!   manikin's joints between links turn. `mimic` is refused (the DOF would not be free).
//! - Geometry: a link's `<collision>` elements; a link without any but with `<visual>` ones
//!   collides by those (a hand drawn but not given a collision shape would otherwise pass
//!   through walls). Meshes (STL, OBJ) become their convex hulls.
//! - `package://NAME/rest` is looked up in the folders above the URDF file: the first one named
//!   `NAME`, or holding a folder `NAME`. `file://` URIs and relative paths are taken as paths
//!   (relative to the URDF's folder).
//! - A root link without mass or geometry moved by prismatic or revolute joints at its origin
//!   (up to six, as `manikin urdf` writes the human's pelvis) gives the figure a free root.
//! - Masses and centres of mass from `<inertial>`; `<limit effort>` as the torque limit.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::{figure_of, hull_points, mesh_vertices, Body, Hinge, ImportError, Imported, UNLIMITED};
use crate::geometry::{pose_from_xyz_rpy, Shape, Transform, Vec3};
use crate::scene::SceneError;

/// Where the efforts of a URDF figure come from.
const SOURCE: &str = "URDF <limit effort>";

/// The figure of a URDF document; `path` is the file (for messages and relative meshes).
pub fn figure_from_urdf(text: &str, path: &Path) -> Result<Imported, ImportError> {
    let invalid = |reason: String| ImportError::Invalid {
        path: path.display().to_string(),
        reason,
    };
    let robot =
        urdf_rs::read_from_string(text).map_err(|e| invalid(format!("not a URDF robot: {e}")))?;
    let link_index: HashMap<&str, usize> = robot
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (j, joint) in robot.joints.iter().enumerate() {
        let find = |name: &str, role: &str| {
            link_index.get(name).copied().ok_or_else(|| {
                invalid(format!(
                    "joint `{}` names {role} link `{name}`, which is not in the file",
                    joint.name
                ))
            })
        };
        let parent = find(&joint.parent.link, "parent")?;
        let child = find(&joint.child.link, "child")?;
        if parent_joint[child].is_some() {
            return Err(invalid(format!(
                "link `{}` is the child of two joints; a figure is a tree",
                joint.child.link
            )));
        }
        parent_joint[child] = Some(j);
        children[parent].push(j);
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&i| parent_joint[i].is_none())
        .collect();
    let [mut root] = roots[..] else {
        let names: Vec<&str> = roots
            .iter()
            .map(|&i| robot.links[i].name.as_str())
            .collect();
        return Err(invalid(format!(
            "a figure has one root link; this file has {} ({})",
            roots.len(),
            names.join(", ")
        )));
    };
    // A world link without mass or geometry whose one joint is floating (or fixed): the figure's
    // root is below it.
    loop {
        let l = &robot.links[root];
        let empty = l.collision.is_empty() && l.visual.is_empty() && l.inertial.mass.value <= 0.0;
        match children[root][..] {
            [j] if empty
                && matches!(
                    robot.joints[j].joint_type,
                    urdf_rs::JointType::Floating | urdf_rs::JointType::Fixed
                ) =>
            {
                root = link_index[robot.joints[j].child.link.as_str()];
            }
            _ => break,
        }
    }
    // An empty root moved by joints at its own origin (a free root, as manikin writes its human's
    // pelvis): those joints are the figure's free root DOFs, on the first link with a body.
    let mut root_dofs = Vec::new();
    loop {
        let l = &robot.links[root];
        let empty = l.collision.is_empty() && l.visual.is_empty() && l.inertial.mass.value <= 1e-5;
        let [j] = children[root][..] else { break };
        let joint = &robot.joints[j];
        let at_origin = joint.origin.xyz.0 == [0.0; 3] && joint.origin.rpy.0 == [0.0; 3];
        let kind = match joint.joint_type {
            urdf_rs::JointType::Prismatic => crate::model::DofKind::Prismatic,
            urdf_rs::JointType::Revolute => crate::model::DofKind::Revolute,
            _ => break,
        };
        if !(empty && at_origin) || root_dofs.len() == 6 {
            break;
        }
        root_dofs.push(crate::model::DofSpec {
            name: joint.name.clone(),
            axis: Vec3::from_array(joint.axis.xyz.0),
            lower_rad: joint.limit.lower,
            upper_rad: joint.limit.upper,
            kind,
        });
        root = link_index[joint.child.link.as_str()];
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let mut bodies = Vec::new();
    let mut body_of: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut stack = vec![(root, None::<usize>, None::<usize>)];
    while let Some((li, parent_body, joint)) = stack.pop() {
        let link = &robot.links[li];
        let (parent_from_body, hinges) = match joint {
            None => (Transform::IDENTITY, Vec::new()),
            Some(j) => hinge_of(&robot.joints[j], path)?,
        };
        body_of[li] = Some(bodies.len());
        let geometry: Vec<(&urdf_rs::Pose, &urdf_rs::Geometry)> = if link.collision.is_empty() {
            link.visual
                .iter()
                .map(|v| (&v.origin, &v.geometry))
                .collect()
        } else {
            link.collision
                .iter()
                .map(|c| (&c.origin, &c.geometry))
                .collect()
        };
        let mut shapes = Vec::new();
        for (origin, g) in geometry {
            shapes.push(shape_of(g, &pose_of(origin), base, path, &link.name)?);
        }
        let inertial = &link.inertial;
        bodies.push(Body {
            name: link.name.clone(),
            parent: parent_body,
            parent_from_body,
            hinges,
            shapes,
            mass_kg: inertial.mass.value.max(0.0),
            com_m: pose_of(&inertial.origin).translation,
        });
        let me = bodies.len() - 1;
        for &j in children[li].iter().rev() {
            stack.push((
                link_index[robot.joints[j].child.link.as_str()],
                Some(me),
                Some(j),
            ));
        }
    }
    figure_of(&robot.name, &bodies, root_dofs, path, SOURCE)
}

/// The frame and hinges a URDF joint gives its child body.
fn hinge_of(j: &urdf_rs::Joint, path: &Path) -> Result<(Transform, Vec<Hinge>), ImportError> {
    let invalid = |reason: String| ImportError::Invalid {
        path: path.display().to_string(),
        reason,
    };
    let frame = pose_of(&j.origin);
    if j.mimic.is_some() {
        return Err(invalid(format!(
            "joint `{}` mimics `{}`; manikin plans every DOF freely and has no coupled joints",
            j.name,
            j.mimic.as_ref().map(|m| m.joint.as_str()).unwrap_or("")
        )));
    }
    let axis = Vec3::from_array(j.axis.xyz.0);
    let (lower, upper) = match j.joint_type {
        urdf_rs::JointType::Fixed => return Ok((frame, Vec::new())),
        urdf_rs::JointType::Revolute => (j.limit.lower, j.limit.upper),
        urdf_rs::JointType::Continuous => UNLIMITED,
        ref other => {
            return Err(invalid(format!(
                "joint `{}` is {other:?}; manikin's joints between links are revolute \
                 (revolute, continuous) or fixed",
                j.name
            )))
        }
    };
    if !(lower.is_finite() && upper.is_finite() && lower <= upper) {
        return Err(invalid(format!(
            "joint `{}` has limits [{lower}, {upper}]; they must be finite with lower <= upper",
            j.name
        )));
    }
    let effort = (j.limit.effort > 0.0).then_some(j.limit.effort);
    Ok((
        frame,
        vec![Hinge {
            name: j.name.clone(),
            axis,
            anchor: Vec3::ZERO,
            lower,
            upper,
            effort,
        }],
    ))
}

/// The transform of a URDF `<origin>`.
fn pose_of(p: &urdf_rs::Pose) -> Transform {
    pose_from_xyz_rpy(p.xyz.0, p.rpy.0)
}

/// A URDF geometry placed at `pose` in its link's frame.
fn shape_of(
    g: &urdf_rs::Geometry,
    pose: &Transform,
    base: &Path,
    path: &Path,
    link: &str,
) -> Result<Shape, ImportError> {
    use urdf_rs::Geometry as G;
    Ok(match g {
        G::Sphere { radius } => Shape::Sphere {
            center: pose.translation.to_array(),
            radius: *radius,
        },
        G::Box { size } => Shape::Box {
            center: pose.translation.to_array(),
            half_extents: [size.0[0] / 2.0, size.0[1] / 2.0, size.0[2] / 2.0],
            rotation: [
                pose.rotation.x,
                pose.rotation.y,
                pose.rotation.z,
                pose.rotation.w,
            ],
        },
        G::Cylinder { radius, length } => Shape::Cylinder {
            radius: *radius,
            half_height: length / 2.0,
        }
        .transformed(pose),
        G::Capsule { radius, length } => Shape::Capsule {
            a: pose
                .transform_point(Vec3::new(0.0, 0.0, -length / 2.0))
                .to_array(),
            b: pose
                .transform_point(Vec3::new(0.0, 0.0, length / 2.0))
                .to_array(),
            radius: *radius,
        },
        G::Mesh { filename, scale } => {
            let file = resolve(filename, base).ok_or_else(|| ImportError::Mesh {
                path: path.display().to_string(),
                source: SceneError::MissingAsset {
                    path: filename.clone(),
                    reason: format!(
                        "link `{link}`'s mesh is not found (a package:// URI is looked up in \
                         the folders above the URDF file)"
                    ),
                },
            })?;
            let s = scale.map(|s| s.0).unwrap_or([1.0; 3]);
            let verts: Vec<Vec3> = mesh_vertices(&file, s, path)?
                .into_iter()
                .map(|v| pose.transform_point(v))
                .collect();
            Shape::Convex {
                points: hull_points(&verts),
            }
        }
    })
}

/// The file a URDF mesh name refers to.
fn resolve(name: &str, base: &Path) -> Option<PathBuf> {
    if let Some(rest) = name.strip_prefix("package://") {
        let (package, inner) = rest.split_once('/')?;
        for dir in base.ancestors() {
            if dir.file_name().is_some_and(|n| n == package) {
                let p = dir.join(inner);
                if p.exists() {
                    return Some(p);
                }
            }
            let p = dir.join(package).join(inner);
            if p.exists() {
                return Some(p);
            }
        }
        return None;
    }
    let plain = name.strip_prefix("file://").unwrap_or(name);
    let p = Path::new(plain);
    let p = if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    };
    p.exists().then_some(p)
}
