//! The figure: an immutable tree of links joined by revolute DOFs.
//!
//! Entry points: [`Figure`] (the model), [`FigureBuilder`] (how any figure is made),
//! [`human::build_human`] (the default anthropometric human), [`BodyParameters`].
//!
//! Conventions (DESIGN 4): links are stored parents first, so a link's parent always has a
//! smaller [`LinkId`]; every link but the root hangs from its parent by one [`Joint`]; a joint
//! has 1 to 3 revolute DOFs, applied in the order they are listed, each a rotation about a fixed
//! axis of the joint frame by the DOF's angle (intrinsic: the second axis is taken in the frame
//! already turned by the first). At q = 0 every joint frame is parallel to its parent link frame.
//! The root link carries the figure's pose in the world ([`RootPose`]).
//!
//! A figure may also have a *free root* ([`FigureBuilder::free_root`]): DOFs that move the root
//! link itself relative to the [`RootPose`] (the pelvis lowering, shifting and tilting over feet
//! held on the floor). They belong to the root joint, joint 0, whose parent and child are both
//! the root link ([`Joint::is_root`]); they come first in DOF order, so that every link's chain
//! starts with them, and may be prismatic ([`DofKind::Prismatic`], limits in metres). The free
//! root is a floating base in the sense of rigid-body libraries (Pinocchio's free flyer), here
//! with only the DOFs the figure declares.

pub mod anthropometry;
pub mod human;
pub mod rom;

use std::collections::HashMap;

use serde::Serialize;
use thiserror::Error;

use crate::geometry::{Shape, Transform, Vec3};
use crate::ids::{DofId, JointId, LinkId};

pub use human::{build_human, BodyParameters, Sex};

/// A rigid body segment.
#[derive(Clone, Debug)]
pub struct Link {
    /// Unique name (`upper_arm_l`).
    pub name: String,
    /// The parent link; `None` for the root.
    pub parent: Option<LinkId>,
    /// The joint that attaches this link to its parent; `None` for the root.
    pub joint: Option<JointId>,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass in the link frame (m).
    pub com_m: Vec3,
    /// The exact collision shapes, in the link frame.
    pub shapes: Vec<Shape>,
    /// The link's distal reference point (the report's reference vertex), in the link frame.
    pub tip_m: Vec3,
}

/// A joint: where a child link hangs from its parent, and the DOFs that turn it. The root joint
/// of a free root has the root link as parent and child ([`Joint::is_root`]).
#[derive(Clone, Debug)]
pub struct Joint {
    /// Unique name (`shoulder_l`).
    pub name: String,
    /// The parent link.
    pub parent: LinkId,
    /// The child link.
    pub child: LinkId,
    /// The joint centre in the parent link frame (m).
    pub origin_m: Vec3,
    /// The joint's DOFs, in the order their rotations are applied.
    pub dofs: Vec<DofId>,
}

impl Joint {
    /// Whether this is the root joint of a free root (it moves the root link itself).
    pub fn is_root(&self) -> bool {
        self.parent == self.child
    }
}

/// How a DOF moves its joint.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DofKind {
    /// A rotation about the axis by the DOF's angle (rad).
    #[default]
    Revolute,
    /// A translation along the axis by the DOF's value (m); only a free root has these.
    Prismatic,
}

/// One degree of freedom: revolute, or prismatic in a free root.
#[derive(Clone, Debug, Serialize)]
pub struct Dof {
    /// Unique name (`shoulder_l_flexion`).
    pub name: String,
    /// The joint it belongs to.
    #[serde(skip)]
    pub joint: JointId,
    /// Unit axis in the joint frame (after the joint's earlier DOFs have moved it).
    #[serde(skip)]
    pub axis: Vec3,
    /// Revolute or prismatic.
    #[serde(skip)]
    pub kind: DofKind,
    /// Lower limit (rad; m for a prismatic DOF).
    pub lower_rad: f64,
    /// Upper limit (rad; m for a prismatic DOF).
    pub upper_rad: f64,
}

impl Dof {
    /// Whether its limits leave it no range (a free root that nothing holds up).
    pub fn is_fixed(&self) -> bool {
        self.upper_rad <= self.lower_rad
    }

    /// The joint-frame motion of this DOF at value `q`.
    pub fn motion(&self, q: f64) -> Transform {
        match self.kind {
            DofKind::Revolute => {
                Transform::from_rotation(crate::geometry::Quat::from_axis_angle(self.axis, q))
            }
            DofKind::Prismatic => Transform::from_translation(self.axis * q),
        }
    }
}

/// A named set of joint angles.
#[derive(Clone, Debug)]
pub struct Posture {
    /// Its name (`rest`).
    pub name: String,
    /// One angle per DOF (rad), in DOF order.
    pub q: Vec<f64>,
}

/// The figure's placement in the world: the root link's frame.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RootPose {
    /// Position of the root frame on the floor plane (m).
    pub x_m: f64,
    /// Position of the root frame on the floor plane (m).
    pub y_m: f64,
    /// Rotation about the world Z axis (rad); 0 faces +X.
    pub heading_rad: f64,
    /// Height of the root frame above the world origin (m).
    pub z_m: f64,
}

impl RootPose {
    /// The world-from-root transform.
    pub fn transform(&self) -> Transform {
        Transform::from_parts(
            Vec3::new(self.x_m, self.y_m, self.z_m),
            crate::geometry::Quat::from_rotation_z(self.heading_rad),
        )
    }
}

/// Why a figure could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// Two links, joints, DOFs or postures share a name.
    #[error("the name `{0}` is used twice")]
    DuplicateName(String),
    /// A name that refers to no link.
    #[error("no link is named `{0}`")]
    UnknownLink(String),
    /// A name that refers to no DOF.
    #[error("no DOF is named `{0}`")]
    UnknownDof(String),
    /// A joint with no DOF or more than three.
    #[error("joint `{joint}` has {count} DOFs; a joint has 1 to 3")]
    DofCount {
        /// The joint.
        joint: String,
        /// How many it was given.
        count: usize,
    },
    /// A DOF axis that is not a finite non-zero vector.
    #[error("DOF `{0}` has a zero or non-finite axis")]
    BadAxis(String),
    /// Limits that are not finite or not ordered.
    #[error(
        "DOF `{dof}` has limits [{lower}, {upper}] rad; they must be finite with lower <= upper"
    )]
    BadLimits {
        /// The DOF.
        dof: String,
        /// Lower limit given.
        lower: f64,
        /// Upper limit given.
        upper: f64,
    },
    /// A shape with bad sizes.
    #[error("link `{link}`: {source}")]
    Shape {
        /// The link.
        link: String,
        /// What is wrong with the shape.
        source: crate::geometry::GeometryError,
    },
    /// A named posture that puts a DOF outside its limits.
    #[error("posture `{posture}` puts `{dof}` at {value_deg:.2} deg, outside [{lower_deg:.2}, {upper_deg:.2}] deg")]
    PostureOutOfLimits {
        /// The posture.
        posture: String,
        /// The DOF.
        dof: String,
        /// The value (deg).
        value_deg: f64,
        /// Lower limit (deg).
        lower_deg: f64,
        /// Upper limit (deg).
        upper_deg: f64,
    },
    /// A body parameter outside what the anthropometric tables describe.
    #[error("{parameter} = {value} is outside the {min} to {max} {unit} the anthropometric tables can be scaled to")]
    BadBody {
        /// The parameter (`stature_m`, `mass_kg`).
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// The smallest value the tables scale to.
        min: f64,
        /// The largest.
        max: f64,
        /// The unit of the three.
        unit: &'static str,
    },
    /// A figure with no links.
    #[error("a figure needs a root link")]
    NoRoot,
    /// A prismatic DOF on a joint between links.
    #[error("DOF `{0}` is prismatic; only a free root's DOFs may be (joints between links turn)")]
    PrismaticJoint(String),
}

/// The immutable figure model. Build one with [`FigureBuilder`] or [`build_human`].
#[derive(Clone, Debug)]
pub struct Figure {
    name: String,
    links: Vec<Link>,
    joints: Vec<Joint>,
    dofs: Vec<Dof>,
    postures: Vec<Posture>,
    /// For each link, the DOFs on the path from the root to it, proximal first.
    chain_dofs: Vec<Vec<DofId>>,
    /// `0..joints.len()` as ids.
    joint_ids: Vec<JointId>,
    link_index: HashMap<String, LinkId>,
    dof_index: HashMap<String, DofId>,
    /// Height of the root frame above the floor when standing in the rest posture (m).
    standing_height_m: f64,
    body: Option<BodyParameters>,
}

impl Figure {
    /// The figure's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// All links, parents first; index with [`LinkId::index`].
    pub fn links(&self) -> &[Link] {
        &self.links
    }
    /// One link.
    pub fn link(&self, id: LinkId) -> &Link {
        &self.links[id.index()]
    }
    /// All joints.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// One joint.
    pub fn joint(&self, id: JointId) -> &Joint {
        &self.joints[id.index()]
    }
    /// Every joint's id, in order (parents first).
    pub fn joint_ids(&self) -> &[JointId] {
        &self.joint_ids
    }
    /// All DOFs, in joint order; index with [`DofId::index`].
    pub fn dofs(&self) -> &[Dof] {
        &self.dofs
    }
    /// One DOF.
    pub fn dof(&self, id: DofId) -> &Dof {
        &self.dofs[id.index()]
    }
    /// Number of DOFs (the root pose not counted; a free root's DOFs counted).
    pub fn dof_count(&self) -> usize {
        self.dofs.len()
    }
    /// The free root's DOFs (empty for a figure without one); they come first in DOF order.
    pub fn root_dofs(&self) -> &[DofId] {
        &self.chain_dofs[0]
    }
    /// Whether `dof` is one of the free root's.
    pub fn is_root_dof(&self, dof: DofId) -> bool {
        dof.index() < self.chain_dofs[0].len()
    }
    /// The DOFs of the joints between links (every DOF but the free root's), in DOF order.
    pub fn joint_dof_ids(&self) -> impl Iterator<Item = DofId> + '_ {
        (self.chain_dofs[0].len()..self.dofs.len()).map(DofId::from_index)
    }
    /// The root link.
    pub fn root(&self) -> LinkId {
        LinkId(0)
    }
    /// The named postures.
    pub fn postures(&self) -> &[Posture] {
        &self.postures
    }
    /// The posture of that name.
    pub fn posture(&self, name: &str) -> Option<&Posture> {
        self.postures.iter().find(|p| p.name == name)
    }
    /// The link of that name.
    pub fn link_by_name(&self, name: &str) -> Option<LinkId> {
        self.link_index.get(name).copied()
    }
    /// The DOF of that name.
    pub fn dof_by_name(&self, name: &str) -> Option<DofId> {
        self.dof_index.get(name).copied()
    }
    /// The DOFs between the root and `link`, proximal first.
    pub fn chain_dofs(&self, link: LinkId) -> &[DofId] {
        &self.chain_dofs[link.index()]
    }
    /// Does `dof` move `link`?
    pub fn dof_moves_link(&self, dof: DofId, link: LinkId) -> bool {
        self.chain_dofs[link.index()].binary_search(&dof).is_ok()
    }
    /// Height of the root frame above the floor when standing (m).
    pub fn standing_height_m(&self) -> f64 {
        self.standing_height_m
    }
    /// The body parameters the figure was built from, if it is an anthropometric human.
    pub fn body(&self) -> Option<&BodyParameters> {
        self.body.as_ref()
    }
    /// Total mass (kg).
    pub fn mass_kg(&self) -> f64 {
        self.links.iter().map(|l| l.mass_kg).sum()
    }
    /// Clamps every angle into its DOF's limits.
    pub fn clamp_to_limits(&self, q: &mut [f64]) {
        for (x, d) in q.iter_mut().zip(&self.dofs) {
            *x = x.clamp(d.lower_rad, d.upper_rad);
        }
    }
    /// The DOFs outside their limits: (dof, value, by how much it is outside), radians.
    pub fn limit_violations(&self, q: &[f64]) -> Vec<(DofId, f64, f64)> {
        self.dofs
            .iter()
            .enumerate()
            .filter_map(|(i, d)| {
                let x = q[i];
                let over = if x < d.lower_rad {
                    d.lower_rad - x
                } else if x > d.upper_rad {
                    x - d.upper_rad
                } else {
                    return None;
                };
                Some((DofId::from_index(i), x, over))
            })
            .collect()
    }
    /// The same figure with `dofs` fixed at `value` (both limits set to it, clamped into the
    /// old limits): a free root that nothing holds up, say.
    pub fn with_dofs_fixed(&self, dofs: &[DofId], value: f64) -> Figure {
        let mut f = self.clone();
        for d in dofs {
            let dof = &mut f.dofs[d.index()];
            let v = value.clamp(dof.lower_rad, dof.upper_rad);
            dof.lower_rad = v;
            dof.upper_rad = v;
        }
        f
    }

    /// The same figure standing with its root frame `height_m` above the floor.
    pub fn with_standing_height(mut self, height_m: f64) -> Figure {
        self.standing_height_m = height_m;
        self
    }

    /// The root link's world pose: the root pose, then the free root's DOFs at `q`.
    pub fn world_from_root_link(&self, root: &RootPose, q: &[f64]) -> Transform {
        let mut t = root.transform();
        for d in self.root_dofs() {
            t *= self.dofs[d.index()].motion(q[d.index()]);
        }
        t
    }

    /// The root pose standing at (x, y) with that heading.
    pub fn standing_root(&self, x_m: f64, y_m: f64, heading_rad: f64) -> RootPose {
        RootPose {
            x_m,
            y_m,
            heading_rad,
            z_m: self.standing_height_m,
        }
    }
}

/// One DOF of a [`LinkSpec`].
#[derive(Clone, Debug)]
pub struct DofSpec {
    /// Unique name.
    pub name: String,
    /// Rotation axis in the joint frame.
    pub axis: Vec3,
    /// Lower limit (rad; m for a prismatic DOF).
    pub lower_rad: f64,
    /// Upper limit (rad; m for a prismatic DOF).
    pub upper_rad: f64,
    /// Revolute (every joint between links) or prismatic (a free root only).
    pub kind: DofKind,
}

/// A link to add with [`FigureBuilder::link`].
#[derive(Clone, Debug)]
pub struct LinkSpec {
    /// Unique link name.
    pub name: String,
    /// Name of the joint that attaches it.
    pub joint: String,
    /// The parent link's name.
    pub parent: String,
    /// Joint centre in the parent frame (m).
    pub origin_m: Vec3,
    /// The joint's DOFs in application order (1 to 3).
    pub dofs: Vec<DofSpec>,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass in the link frame (m).
    pub com_m: Vec3,
    /// Collision shapes in the link frame.
    pub shapes: Vec<Shape>,
    /// Distal reference point in the link frame.
    pub tip_m: Vec3,
}

/// Builds a [`Figure`] link by link (Model construction in the Pinocchio sense).
#[derive(Clone, Debug, Default)]
pub struct FigureBuilder {
    name: String,
    links: Vec<Link>,
    joints: Vec<Joint>,
    dofs: Vec<Dof>,
    postures: Vec<(String, Vec<(String, f64)>)>,
    standing_height_m: f64,
    body: Option<BodyParameters>,
}

impl FigureBuilder {
    /// A builder whose root link has these properties.
    pub fn new(
        name: &str,
        root: &str,
        mass_kg: f64,
        com_m: Vec3,
        shapes: Vec<Shape>,
        tip_m: Vec3,
    ) -> Self {
        FigureBuilder {
            name: name.to_string(),
            links: vec![Link {
                name: root.to_string(),
                parent: None,
                joint: None,
                mass_kg,
                com_m,
                shapes,
                tip_m,
            }],
            ..Default::default()
        }
    }

    /// Adds a link hanging from an existing one.
    pub fn link(&mut self, spec: LinkSpec) -> Result<LinkId, ModelError> {
        if self.links.iter().any(|l| l.name == spec.name) {
            return Err(ModelError::DuplicateName(spec.name));
        }
        if self.joints.iter().any(|j| j.name == spec.joint) {
            return Err(ModelError::DuplicateName(spec.joint));
        }
        let parent = self
            .links
            .iter()
            .position(|l| l.name == spec.parent)
            .map(LinkId::from_index)
            .ok_or_else(|| ModelError::UnknownLink(spec.parent.clone()))?;
        if spec.dofs.is_empty() || spec.dofs.len() > 3 {
            return Err(ModelError::DofCount {
                joint: spec.joint,
                count: spec.dofs.len(),
            });
        }
        if let Some(d) = spec.dofs.iter().find(|d| d.kind != DofKind::Revolute) {
            return Err(ModelError::PrismaticJoint(d.name.clone()));
        }
        let joint_id = JointId::from_index(self.joints.len());
        let link_id = LinkId::from_index(self.links.len());
        let dof_ids = self.push_dofs(joint_id, spec.dofs)?;
        self.joints.push(Joint {
            name: spec.joint,
            parent,
            child: link_id,
            origin_m: spec.origin_m,
            dofs: dof_ids,
        });
        self.links.push(Link {
            name: spec.name,
            parent: Some(parent),
            joint: Some(joint_id),
            mass_kg: spec.mass_kg,
            com_m: spec.com_m,
            shapes: spec.shapes,
            tip_m: spec.tip_m,
        });
        Ok(link_id)
    }

    /// Checks and adds the DOFs of joint `joint_id`; returns their ids.
    fn push_dofs(
        &mut self,
        joint_id: JointId,
        dofs: Vec<DofSpec>,
    ) -> Result<Vec<DofId>, ModelError> {
        let mut dof_ids = Vec::new();
        for d in dofs {
            if self.dofs.iter().any(|x| x.name == d.name) {
                return Err(ModelError::DuplicateName(d.name));
            }
            let len = d.axis.length();
            if !len.is_finite() || len < 1e-12 {
                return Err(ModelError::BadAxis(d.name));
            }
            if !(d.lower_rad.is_finite() && d.upper_rad.is_finite() && d.lower_rad <= d.upper_rad) {
                return Err(ModelError::BadLimits {
                    dof: d.name,
                    lower: d.lower_rad,
                    upper: d.upper_rad,
                });
            }
            dof_ids.push(DofId::from_index(self.dofs.len()));
            self.dofs.push(Dof {
                name: d.name,
                joint: joint_id,
                axis: d.axis / len,
                kind: d.kind,
                lower_rad: d.lower_rad,
                upper_rad: d.upper_rad,
            });
        }
        Ok(dof_ids)
    }

    /// Gives the root link DOFs of its own (the free root: see the module docs), applied in
    /// this order after the [`RootPose`]: the root joint, `joint`. Call it before any link is
    /// added, so that these DOFs come first; 1 to 6 DOFs, revolute or prismatic.
    pub fn free_root(&mut self, joint: &str, dofs: Vec<DofSpec>) -> Result<&mut Self, ModelError> {
        if !self.joints.is_empty() || dofs.is_empty() || dofs.len() > 6 {
            return Err(ModelError::DofCount {
                joint: joint.to_string(),
                count: dofs.len(),
            });
        }
        let dof_ids = self.push_dofs(JointId::from_index(0), dofs)?;
        self.joints.push(Joint {
            name: joint.to_string(),
            parent: LinkId(0),
            child: LinkId(0),
            origin_m: Vec3::ZERO,
            dofs: dof_ids,
        });
        Ok(self)
    }

    /// Adds a named posture: the listed DOFs at these angles (rad), the others at 0.
    pub fn posture(&mut self, name: &str, angles_rad: &[(&str, f64)]) -> &mut Self {
        self.postures.push((
            name.to_string(),
            angles_rad
                .iter()
                .map(|(n, a)| (n.to_string(), *a))
                .collect(),
        ));
        self
    }

    /// Height of the root frame above the floor when standing (m).
    pub fn standing_height(&mut self, h: f64) -> &mut Self {
        self.standing_height_m = h;
        self
    }

    /// Records the body parameters of an anthropometric figure.
    pub fn body(&mut self, body: BodyParameters) -> &mut Self {
        self.body = Some(body);
        self
    }

    /// Checks everything and returns the immutable figure.
    pub fn build(self) -> Result<Figure, ModelError> {
        if self.links.is_empty() {
            return Err(ModelError::NoRoot);
        }
        for l in &self.links {
            for s in &l.shapes {
                s.to_collider().map_err(|source| ModelError::Shape {
                    link: l.name.clone(),
                    source,
                })?;
            }
        }
        let n = self.links.len();
        let link_index: HashMap<String, LinkId> = self
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.clone(), LinkId::from_index(i)))
            .collect();
        let dof_index: HashMap<String, DofId> = self
            .dofs
            .iter()
            .enumerate()
            .map(|(i, d)| (d.name.clone(), DofId::from_index(i)))
            .collect();
        let mut chain_dofs: Vec<Vec<DofId>> = vec![Vec::new(); n];
        if let Some(j) = self.joints.first().filter(|j| j.is_root()) {
            chain_dofs[0] = j.dofs.clone();
        }
        for i in 1..n {
            let l = &self.links[i];
            let (Some(p), Some(j)) = (l.parent, l.joint) else {
                continue;
            };
            let mut c = chain_dofs[p.index()].clone();
            c.extend(self.joints[j.index()].dofs.iter().copied());
            chain_dofs[i] = c;
        }
        let mut postures = Vec::new();
        for (name, angles) in &self.postures {
            if postures.iter().any(|p: &Posture| &p.name == name) {
                return Err(ModelError::DuplicateName(name.clone()));
            }
            let mut q = vec![0.0; self.dofs.len()];
            for (dn, a) in angles {
                let d = dof_index
                    .get(dn)
                    .ok_or_else(|| ModelError::UnknownDof(dn.clone()))?;
                q[d.index()] = *a;
            }
            for (i, d) in self.dofs.iter().enumerate() {
                if q[i] < d.lower_rad - 1e-12 || q[i] > d.upper_rad + 1e-12 {
                    return Err(ModelError::PostureOutOfLimits {
                        posture: name.clone(),
                        dof: d.name.clone(),
                        value_deg: q[i].to_degrees(),
                        lower_deg: d.lower_rad.to_degrees(),
                        upper_deg: d.upper_rad.to_degrees(),
                    });
                }
            }
            postures.push(Posture {
                name: name.clone(),
                q,
            });
        }
        let joint_ids = (0..self.joints.len()).map(JointId::from_index).collect();
        let fig = Figure {
            name: self.name,
            links: self.links,
            joints: self.joints,
            dofs: self.dofs,
            postures,
            chain_dofs,
            joint_ids,
            link_index,
            dof_index,
            standing_height_m: self.standing_height_m,
            body: self.body,
        };
        Ok(fig)
    }
}
