//! Loading and checking a task, for Python.

use std::path::PathBuf;

use manikin::check::check;
use manikin::task::Task as CoreTask;
use numpy::{PyArray1, PyArray3};
use pyo3::prelude::*;

use crate::errors::task_error;
use crate::model::Figure;

/// A validated task.
#[pyclass(module = "manikin._core", frozen)]
pub struct Task {
    pub(crate) inner: CoreTask,
}

#[pymethods]
impl Task {
    /// Reads and validates a task file; `overrides` are `(dotted.key, value)` pairs applied first.
    #[staticmethod]
    #[pyo3(signature = (path, overrides = Vec::new()))]
    fn load(path: PathBuf, overrides: Vec<(String, String)>) -> PyResult<Self> {
        CoreTask::load(&path, &overrides)
            .map(|inner| Task { inner })
            .map_err(task_error)
    }

    /// The task's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The task's description.
    #[getter]
    fn description(&self) -> String {
        self.inner.description.clone()
    }

    /// The figure.
    #[getter]
    fn figure(&self) -> Figure {
        Figure {
            inner: self.inner.problem.figure.clone(),
        }
    }

    /// Start angles (rad).
    fn start_q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.problem.start.q)
    }

    /// Goal angles (rad), after inverse kinematics.
    fn goal_q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.problem.goal.q)
    }

    /// Start root `(x, y, heading_rad)`.
    #[getter]
    fn start_root(&self) -> (f64, f64, f64) {
        let r = self.inner.problem.start.root;
        (r.x_m, r.y_m, r.heading_rad)
    }

    /// Goal root `(x, y, heading_rad)`.
    #[getter]
    fn goal_root(&self) -> (f64, f64, f64) {
        let r = self.inner.problem.goal.root;
        (r.x_m, r.y_m, r.heading_rad)
    }

    /// World-from-link transforms at the start, (n_links, 4, 4).
    fn start_poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        crate::kinematics::forward(
            py,
            &self.inner.problem.figure,
            &self.inner.problem.start.q,
            self.inner.problem.start.root,
        )
    }

    /// World-from-link transforms at the goal, (n_links, 4, 4).
    fn goal_poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        crate::kinematics::forward(
            py,
            &self.inner.problem.figure,
            &self.inner.problem.goal.q,
            self.inner.problem.goal.root,
        )
    }

    /// The check report as a JSON string.
    fn check_json(&self) -> PyResult<String> {
        serde_json::to_string(&check(&self.inner))
            .map_err(|e| crate::errors::bad_argument(e.to_string()))
    }

    /// The scene's objects as JSON: name, shape (in the object frame), 4x4 world pose, holdable.
    fn scene_json(&self) -> PyResult<String> {
        let objs: Vec<serde_json::Value> = self
            .inner
            .problem
            .scene
            .objects
            .iter()
            .map(|o| {
                serde_json::json!({
                    "name": o.name,
                    "shape": o.shape,
                    "pose": manikin::geometry::to_matrix(&o.world_from_object),
                    "holdable": o.holdable,
                    "mass_kg": o.mass_kg,
                })
            })
            .collect();
        let floor = self.inner.problem.scene.floor.as_ref().map(|f| f.height_m);
        serde_json::to_string(&serde_json::json!({"objects": objs, "floor_m": floor}))
            .map_err(|e| crate::errors::bad_argument(e.to_string()))
    }
}
