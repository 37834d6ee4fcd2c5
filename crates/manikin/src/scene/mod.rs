//! The scene: obstacles, objects a hand can hold, and an optional floor.
//!
//! Entry points: [`Scene`], [`SceneObject`], [`Floor`], [`mesh::load_mesh`].
//!
//! Each object is one exact [`Shape`] in its own frame, placed in the world by
//! `world_from_object`. Objects marked `holdable` can be held by a hand: while held they move
//! with it (the planner issue), and they are collision-checked against everything else.

pub mod mesh;

use serde::Serialize;
use thiserror::Error;

use crate::geometry::{Shape, Transform};
use crate::ids::ObjectId;

/// An obstacle or a holdable object.
#[derive(Clone, Debug)]
pub struct SceneObject {
    /// Unique name.
    pub name: String,
    /// Its shape, in the object frame.
    pub shape: Shape,
    /// Where the object frame is in the world.
    pub world_from_object: Transform,
    /// Whether a hand may hold it.
    pub holdable: bool,
    /// Its mass (kg), for the strength model when held.
    pub mass_kg: f64,
    /// Links allowed to touch it (the floor and the feet, say), by name.
    pub allowed_links: Vec<String>,
}

/// The floor plane z = `height_m`, with the links that stand on it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Floor {
    /// Height of the floor (m).
    pub height_m: f64,
    /// Links allowed to touch the floor (the feet).
    pub allowed_links: Vec<String>,
}

/// Everything the figure must not hit.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Obstacles and holdable objects.
    pub objects: Vec<SceneObject>,
    /// The floor, if any.
    pub floor: Option<Floor>,
}

#[cfg(test)]
impl SceneObject {
    /// For tests: an axis-aligned box with these half extents centred at `at`, with no links
    /// allowed to touch it.
    pub(crate) fn test_box(
        name: &str,
        half_extents: [f64; 3],
        at: [f64; 3],
        holdable: bool,
        mass_kg: f64,
    ) -> SceneObject {
        SceneObject {
            name: name.into(),
            shape: Shape::Box {
                center: [0.0; 3],
                half_extents,
                rotation: [0.0, 0.0, 0.0, 1.0],
            },
            world_from_object: Transform::from_translation(crate::geometry::Vec3::from_array(at)),
            holdable,
            mass_kg,
            allowed_links: Vec::new(),
        }
    }
}

impl Scene {
    /// The object of that name.
    pub fn object_by_name(&self, name: &str) -> Option<ObjectId> {
        self.objects
            .iter()
            .position(|o| o.name == name)
            .map(ObjectId::from_index)
    }
    /// One object.
    pub fn object(&self, id: ObjectId) -> &SceneObject {
        &self.objects[id.index()]
    }
}

/// Why a scene asset could not be read.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SceneError {
    /// The file does not exist or cannot be opened.
    #[error("cannot open mesh file `{path}`: {reason}")]
    MissingAsset {
        /// The path as resolved.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// The file exists but is not a usable mesh.
    #[error("mesh file `{path}` is not a usable mesh: {reason}")]
    BrokenAsset {
        /// The path as resolved.
        path: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A figure file (URDF, MJCF) that is missing, unreadable, or describes no usable figure.
    #[error("{0}")]
    Figure(Box<crate::import::ImportError>),
}
