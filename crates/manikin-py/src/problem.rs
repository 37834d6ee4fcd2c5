//! Planning problems built by hand, for Python (the core's `planner::problem` and
//! `planner::settings`): [`Scene`], [`Problem`], [`Settings`], [`plan_problem`].

use std::sync::Arc;

use manikin::cspace::Config;
use manikin::geometry::{pose_from_xyz_rpy, Shape};
use manikin::planner::{Problem as CoreProblem, SearchMode, Settings as CoreSettings};
use manikin::scene::{Floor, Scene as CoreScene, SceneObject};
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;

use crate::errors::bad_argument;
use crate::model::{q_of, root_of, Figure};
use crate::planner::{run, PlanProgress, PlanResult};

/// A scene built object by object: obstacles (and holdable objects) and an optional floor.
#[pyclass(module = "manikin._core")]
pub struct Scene {
    inner: CoreScene,
}

impl Scene {
    fn add(
        &mut self,
        name: &str,
        shape: Shape,
        position_m: [f64; 3],
        rotation_deg: [f64; 3],
    ) -> PyResult<()> {
        if name.trim().is_empty() {
            return Err(bad_argument("an object needs a non-empty name"));
        }
        if self.inner.object_by_name(name).is_some() {
            return Err(bad_argument(format!("the name `{name}` is used twice")));
        }
        if let Some(x) = position_m
            .iter()
            .chain(&rotation_deg)
            .find(|x| !x.is_finite())
        {
            return Err(bad_argument(format!(
                "`{name}`: {x} is not a finite number"
            )));
        }
        shape
            .to_collider()
            .map_err(|e| bad_argument(format!("`{name}`: {e}")))?;
        self.inner.objects.push(SceneObject {
            name: name.to_string(),
            shape,
            world_from_object: pose_from_xyz_rpy(position_m, rotation_deg.map(f64::to_radians)),
            holdable: false,
            mass_kg: 0.0,
            allowed_links: Vec::new(),
        });
        Ok(())
    }
}

#[pymethods]
impl Scene {
    /// An empty scene; with `floor_height_m`, a floor only the feet may touch.
    #[new]
    #[pyo3(signature = (floor_height_m = None))]
    fn new(floor_height_m: Option<f64>) -> PyResult<Self> {
        let floor = match floor_height_m {
            Some(h) if !h.is_finite() => {
                return Err(bad_argument(format!(
                    "floor height {h} is not a finite number"
                )))
            }
            Some(h) => Some(Floor {
                height_m: h,
                allowed_links: vec!["foot_l".into(), "foot_r".into()],
            }),
            None => None,
        };
        Ok(Scene {
            inner: CoreScene {
                objects: Vec::new(),
                floor,
            },
        })
    }

    /// Adds a box obstacle of full size `size_m` (m) centred at `position_m`, turned by
    /// `rotation_deg` (roll, pitch, yaw).
    #[pyo3(signature = (name, size_m, position_m, rotation_deg = [0.0, 0.0, 0.0]))]
    fn add_box(
        &mut self,
        name: &str,
        size_m: [f64; 3],
        position_m: [f64; 3],
        rotation_deg: [f64; 3],
    ) -> PyResult<()> {
        let shape = Shape::Box {
            center: [0.0; 3],
            half_extents: size_m.map(|x| 0.5 * x),
            rotation: [0.0, 0.0, 0.0, 1.0],
        };
        self.add(name, shape, position_m, rotation_deg)
    }

    /// Adds a sphere obstacle.
    fn add_sphere(&mut self, name: &str, radius_m: f64, position_m: [f64; 3]) -> PyResult<()> {
        let shape = Shape::Sphere {
            center: [0.0; 3],
            radius: radius_m,
        };
        self.add(name, shape, position_m, [0.0; 3])
    }

    /// Adds an upright cylinder obstacle.
    fn add_cylinder(
        &mut self,
        name: &str,
        radius_m: f64,
        height_m: f64,
        position_m: [f64; 3],
    ) -> PyResult<()> {
        let shape = Shape::Cylinder {
            radius: radius_m,
            half_height: 0.5 * height_m,
        };
        self.add(name, shape, position_m, [0.0; 3])
    }

    /// The objects' names, in order.
    #[getter]
    fn object_names(&self) -> Vec<String> {
        self.inner.objects.iter().map(|o| o.name.clone()).collect()
    }
}

/// Planner settings (the core's `Settings`; every value checked).
#[pyclass(module = "manikin._core", frozen)]
pub struct Settings {
    pub(crate) inner: Arc<CoreSettings>,
}

#[pymethods]
impl Settings {
    /// Settings: the defaults, with any of these changed.
    #[new]
    #[pyo3(signature = (*, search = "regions", resolution_deg = None, t_steps = None, clearance_m = None, time_budget_s = None, max_cells_evaluated = None, seed = None, playback_frames = None, refine = true, duration_s = None, speed_scale = 1.0, heuristic_weight = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        search: &str,
        resolution_deg: Option<f64>,
        t_steps: Option<usize>,
        clearance_m: Option<f64>,
        time_budget_s: Option<f64>,
        max_cells_evaluated: Option<u64>,
        seed: Option<u64>,
        playback_frames: Option<usize>,
        refine: bool,
        duration_s: Option<f64>,
        speed_scale: f64,
        heuristic_weight: Option<f64>,
    ) -> PyResult<Self> {
        let d = CoreSettings::default();
        let motion = manikin::planner::MotionSettings {
            refine,
            duration_s,
            speed_scale,
            ..d.motion.clone()
        };
        let s = CoreSettings {
            search: SearchMode::from_name(search).map_err(|e| bad_argument(e.to_string()))?,
            resolution_rad: resolution_deg.map_or(d.resolution_rad, f64::to_radians),
            t_steps: t_steps.unwrap_or(d.t_steps),
            clearance_m: clearance_m.unwrap_or(d.clearance_m),
            time_budget_s: time_budget_s.or(d.time_budget_s),
            max_cells_evaluated: max_cells_evaluated.unwrap_or(d.max_cells_evaluated),
            seed: seed.unwrap_or(d.seed),
            playback_frames: playback_frames.unwrap_or(d.playback_frames),
            heuristic_weight: heuristic_weight.unwrap_or(d.heuristic_weight),
            motion,
            ..d
        };
        s.validate().map_err(|e| bad_argument(e.to_string()))?;
        Ok(Settings { inner: Arc::new(s) })
    }

    /// Joint-axis resolution (deg).
    #[getter]
    fn resolution_deg(&self) -> f64 {
        self.inner.resolution_rad.to_degrees()
    }

    /// Whether the played-back motion is refined (report 11.4).
    #[getter]
    fn refine(&self) -> bool {
        self.inner.motion.refine
    }
}

/// A planning problem: figure, scene, start and goal (joint angles, and root poses on the floor
/// `(x_m, y_m, heading_rad)`), with the figure's default grouping.
#[pyclass(module = "manikin._core", frozen)]
pub struct Problem {
    pub(crate) inner: Arc<CoreProblem>,
}

#[pymethods]
impl Problem {
    /// The problem; raises `ManikinError` naming what is wrong.
    #[new]
    #[pyo3(signature = (figure, scene, start_q, goal_q, start_root = None, goal_root = None, name = "problem"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        figure: &Figure,
        scene: &Scene,
        start_q: PyReadonlyArray1<'_, f64>,
        goal_q: PyReadonlyArray1<'_, f64>,
        start_root: Option<(f64, f64, f64)>,
        goal_root: Option<(f64, f64, f64)>,
        name: &str,
    ) -> PyResult<Self> {
        let fig = &figure.inner;
        let start = Config {
            root: root_of(fig, start_root)?,
            q: q_of(fig, &start_q)?,
        };
        let goal = Config {
            root: root_of(fig, goal_root.or(start_root))?,
            q: q_of(fig, &goal_q)?,
        };
        let p = CoreProblem::new(
            name,
            fig.clone(),
            scene.inner.clone(),
            Vec::new(),
            start,
            goal,
        )
        .map_err(|e| bad_argument(e.to_string()))?;
        Ok(Problem { inner: Arc::new(p) })
    }

    /// The problem's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The planned branches, in order.
    #[getter]
    fn branches(&self) -> Vec<String> {
        let g = &self.inner.grouping;
        g.order
            .iter()
            .map(|b| g.branches[b.index()].name.clone())
            .collect()
    }
}

/// Plans `problem` with `settings` on `threads` workers (0: one per core), reporting to
/// `progress`. Releases the GIL while planning.
#[pyfunction]
#[pyo3(signature = (problem, settings, threads = 0, progress = None))]
pub fn plan_problem(
    py: Python<'_>,
    problem: &Problem,
    settings: &Settings,
    threads: usize,
    progress: Option<&PlanProgress>,
) -> PyResult<PlanResult> {
    run(
        py,
        problem.inner.clone(),
        settings.inner.clone(),
        threads,
        progress,
    )
}
