//! # manikin
//!
//! Collision-free, strength-aware motion planning for anthropometric figures: an open
//! implementation of Ching & Badler, "Collision-Free Path and Motion Planning for
//! Anthropometric Figures" (UPenn MS-CIS-92-09, 1992).
//!
//! Data flow (DESIGN 2, 13): a [`task::Task`] file names a figure ([`model`]), a scene
//! ([`scene`]), start and goal, a grouping of the DOFs into branches and Cspace groups
//! ([`cspace`]) and planner options; it resolves to a [`planner::Problem`] and
//! [`planner::Settings`] (which callers can also build by hand), which [`planner::plan`] turns
//! into a [`planner::PlanResult`] that [`format`](mod@format) writes. [`check`] validates a
//! task's start and goal with [`kinematics`] and [`collision`]. Imports go one way, and nothing
//! below the planner knows the task file.
//!
//! A task from its text, planned and checked (the figure reaches over a bar placed relative
//! to its own shoulders):
//!
//! ```
//! use std::path::Path;
//! use manikin::task::Task;
//!
//! let text = r#"
//! [figure]
//! stature_m = 1.62
//! sex = "female"
//!
//! [[scene.obstacles]]
//! name = "bar"
//! shape = { type = "box", size_m = [0.05, 1.0, 0.05] }
//! relative_to = "shoulders"
//! offset_m = [0.35, 0.0, -0.25]
//!
//! [[goal.targets]]
//! link = "hand_r"
//! relative_to = "shoulder_r"
//! offset_reach = [0.8, 0.0, -0.1]
//!
//! [grouping]
//! order = ["torso", "arm_r"]
//! "#;
//! let task = Task::from_text(text, Path::new("."), "reach.toml", "reach", &[]).unwrap();
//! let result = manikin::planner::plan(&task.problem, &task.settings);
//! assert_eq!(result.status, manikin::planner::PlanStatus::Solved);
//! let motion = result.motion.as_ref().unwrap();
//! assert!(motion.verified);
//! let json = manikin::format::motion::motion_json(&task.problem, &task.settings, &result);
//! assert!(json.contains("\"ergonomics\""));
//! ```
//!
//! Modules, each one concept:
//! * [`ids`]: typed indices.
//! * [`geometry`]: exact shapes and transforms.
//! * [`model`]: the figure (links, joints, DOFs, postures) and the default human.
//! * [`kinematics`]: forward kinematics, Jacobians, inverse kinematics.
//! * [`scene`]: obstacles, holdable objects, floor, mesh files.
//! * [`collision`]: figure-against-scene and self-collision queries (parry3d), allowed pairs.
//! * [`cspace`]: the configuration space: configurations, the wrap-aware metric, step rules,
//!   resampling; branches and Cspace groups (report sections 3 and 5).
//! * [`task`]: the TOML task file: strict parsing, overrides, validation.
//! * [`check`]: is a task's start and goal valid, and why not.
//! * [`planner`]: the problem and settings; the Basic, Sequential, Control, Planar and
//!   Playback algorithms.
//! * [`format`](mod@format): the output files (`motion.json`, `motion.glb`, `motion.csv`).
//! * [`holds`]: hold constraints: held hands and feet, solved by inverse kinematics; standing.
//! * [`strength`]: required joint torques and torque capacities (report section 11).
//! * [`ergonomics`]: a motion's RULA, REBA, low-back compression, balance, comfort and the
//!   share of the population strong enough.
//! * [`defaults`]: the defaults a user can change, and the inverse-kinematics constants.

pub mod check;
pub mod collision;
pub mod cspace;

pub mod defaults;
pub mod ergonomics;
pub mod format;
pub mod geometry;
pub mod holds;
pub mod ids;
pub mod import;
pub mod kinematics;
pub mod model;
pub mod planner;
pub mod scene;
pub mod strength;
pub mod task;
