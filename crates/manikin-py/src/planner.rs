//! Planning a task, for Python: [`plan`], [`PlanResult`], [`PlanProgress`].

use std::path::PathBuf;
use std::sync::Arc;

use manikin::format::{write_result, OutputError};
use manikin::planner::{plan_with, PlanResult as CoreResult, PlanStatus, Progress};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::errors::{bad_argument, OutputDirError};
use crate::task::Task;

/// Rows of `cols` numbers as a 2-D array (shape `(0, cols)` when there are none).
fn matrix(py: Python<'_>, rows: Vec<Vec<f64>>, cols: usize) -> PyResult<Bound<'_, PyArray2<f64>>> {
    if rows.is_empty() {
        return Ok(PyArray2::zeros(py, [0, cols], false));
    }
    PyArray2::from_vec2(py, &rows).map_err(|e| bad_argument(e.to_string()))
}

/// The planner's progress, readable while [`plan`] runs in another thread.
#[pyclass(module = "manikin._core", frozen)]
#[derive(Default)]
pub struct PlanProgress {
    inner: Arc<Progress>,
}

#[pymethods]
impl PlanProgress {
    #[new]
    fn new() -> Self {
        Self::default()
    }

    /// Asks the plan to stop (Ctrl-C): it ends within a batch of cells with the status
    /// `"cancelled"`.
    fn cancel(&self) {
        self.inner.cancel();
    }

    /// The stages so far: `(name, attempt, done, failed, cells_evaluated)` each.
    fn snapshot(&self) -> Vec<(String, usize, bool, bool, u64)> {
        self.inner
            .snapshot()
            .into_iter()
            .map(|e| (e.name, e.attempt, e.done, e.failed, e.cells))
            .collect()
    }
}

/// A plan: status, frames, statistics.
#[pyclass(module = "manikin._core", frozen)]
pub struct PlanResult {
    problem: Arc<manikin::planner::Problem>,
    settings: Arc<manikin::planner::Settings>,
    inner: CoreResult,
}

#[pymethods]
impl PlanResult {
    /// `"solved"`, `"no_path"`, `"budget_exhausted"`, `"cancelled"` or `"strength_infeasible"`.
    #[getter]
    fn status(&self) -> &'static str {
        self.inner.status.name()
    }

    /// The DOF strength enforcement found over capacity (`None` unless strength-infeasible).
    #[getter]
    fn infeasible_dof(&self) -> Option<String> {
        match &self.inner.status {
            PlanStatus::StrengthInfeasible { dof, .. } => Some(dof.clone()),
            _ => None,
        }
    }

    /// Why there is no path (`None` when solved).
    #[getter]
    fn message(&self) -> Option<String> {
        self.inner.status.message().map(str::to_string)
    }

    /// The group that found no path, or the hold that broke (`None` when solved).
    #[getter]
    fn failed_group(&self) -> Option<String> {
        match &self.inner.status {
            PlanStatus::Solved => None,
            PlanStatus::NoPath { group, .. }
            | PlanStatus::BudgetExhausted { group, .. }
            | PlanStatus::Cancelled { group, .. }
            | PlanStatus::StrengthInfeasible { group, .. } => Some(group.clone()),
            PlanStatus::HoldNotKept { hold, .. } => Some(hold.clone()),
        }
    }

    /// Whether every frame, and three points between frames, passed the exact check.
    #[getter]
    fn verified(&self) -> bool {
        self.inner.motion.as_ref().is_some_and(|m| m.verified)
    }

    /// Where the first contact was found when not verified: `(frame position, description)`.
    #[getter]
    fn first_contact(&self) -> Option<(f64, String)> {
        self.inner
            .motion
            .as_ref()
            .and_then(|m| m.first_contact.clone())
    }

    /// Seconds between frames.
    #[getter]
    fn frame_time_s(&self) -> f64 {
        self.inner.motion.as_ref().map_or(0.0, |m| m.frame_time_s)
    }

    /// Time of each frame (s).
    fn times_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = self
            .inner
            .motion
            .as_ref()
            .map(|m| m.times_s.clone())
            .unwrap_or_default();
        PyArray1::from_vec(py, v)
    }

    /// Joint angles per frame (rad), frames x DOFs (empty when there is no motion).
    fn frames_q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self
            .inner
            .motion
            .as_ref()
            .map(|m| m.frames.iter().map(|c| c.q.clone()).collect())
            .unwrap_or_default();
        matrix(py, rows, self.problem.figure.dofs().len())
    }

    /// Root pose per frame: `(x_m, y_m, z_m, heading_rad)`, frames x 4.
    fn frames_root<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self
            .inner
            .motion
            .as_ref()
            .map(|m| {
                m.frames
                    .iter()
                    .map(|c| vec![c.root.x_m, c.root.y_m, c.root.z_m, c.root.heading_rad])
                    .collect()
            })
            .unwrap_or_default();
        matrix(py, rows, 4)
    }

    /// Smallest clearance per frame (m).
    fn clearance_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = self
            .inner
            .motion
            .as_ref()
            .map(|m| m.clearance_m.clone())
            .unwrap_or_default();
        PyArray1::from_vec(py, v)
    }

    /// Required static torque per frame and DOF (N m), frames x DOFs.
    fn torque_nm<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self
            .inner
            .motion
            .as_ref()
            .map(|m| m.torque_nm.clone())
            .unwrap_or_default();
        matrix(py, rows, self.problem.figure.dofs().len())
    }

    /// Utilization (required torque / capacity) per frame and DOF; NaN where a DOF has no
    /// strength data.
    fn utilization<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self
            .inner
            .motion
            .as_ref()
            .map(|m| {
                m.utilization
                    .iter()
                    .map(|r| r.iter().map(|u| u.unwrap_or(f64::NAN)).collect())
                    .collect()
            })
            .unwrap_or_default();
        matrix(py, rows, self.problem.figure.dofs().len())
    }

    /// The largest utilization: `(value, frame, DOF name)`, or `None`.
    fn peak_utilization(&self) -> Option<(f64, usize, String)> {
        let m = self.inner.motion.as_ref()?;
        let (u, k, d) = m.peak_utilization()?;
        Some((u, k, self.problem.figure.dofs()[d].name.clone()))
    }

    /// The frames where some DOF is over its capacity.
    fn frames_over_capacity(&self) -> Vec<usize> {
        self.inner
            .motion
            .as_ref()
            .map(|m| m.frames_over_capacity())
            .unwrap_or_default()
    }

    /// The plan's statistics as JSON (as in `motion.json`).
    fn stats_json(&self) -> String {
        serde_json::to_string(&self.inner.stats).unwrap_or_default()
    }

    /// Wall times (s): `(compute, playback, [(stage, attempt, seconds), ...])`.
    fn timing(&self) -> (f64, f64, Vec<(String, usize, f64)>) {
        let s = &self.inner.stats;
        (
            s.compute_time_s,
            s.playback_time_s,
            s.planar
                .iter()
                .chain(&s.groups)
                .map(|g| (g.name.clone(), g.attempt, g.time_s))
                .collect(),
        )
    }

    /// The `motion.json` text.
    fn motion_json(&self) -> String {
        manikin::format::motion::motion_json(&self.problem, &self.settings, &self.inner)
    }

    /// Writes `motion.json`, `motion.glb`, `motion.bvh`, `motion.csv` and `timing.json` into
    /// `dir`; refuses a directory that holds anything else. An earlier report's files named in
    /// `report_outputs` are not carried over (the user's own files there are). Returns the
    /// paths written and why any output was left out.
    #[pyo3(signature = (dir, report_outputs = Vec::new()))]
    fn save(
        &self,
        dir: PathBuf,
        report_outputs: Vec<String>,
    ) -> PyResult<(Vec<PathBuf>, Vec<String>)> {
        let w = write_result(
            &self.problem,
            &self.settings,
            &self.inner,
            &dir,
            &report_outputs,
        )
        .map_err(output_error)?;
        Ok((w.paths, w.skipped))
    }
}

/// An output error as Python sees it: the folder refused (`OutputDirError`), or the system's
/// error writing (`OSError`).
fn output_error(e: OutputError) -> PyErr {
    match e {
        OutputError::Io { .. } => pyo3::exceptions::PyOSError::new_err(e.to_string()),
        other => OutputDirError::new_err(other.to_string()),
    }
}

/// Checks that `dir` may receive a result (absent, empty, or only manikin outputs, none of them
/// a link) and that it can be written.
#[pyfunction]
pub fn check_output_dir(dir: PathBuf) -> PyResult<()> {
    manikin::format::check_output_dir(&dir).map_err(output_error)
}

/// Plans `task` with `threads` worker threads (0: one per core), reporting to `progress`.
/// Releases the GIL while planning.
#[pyfunction]
#[pyo3(signature = (task, threads = 0, progress = None))]
pub fn plan(
    py: Python<'_>,
    task: &Task,
    threads: usize,
    progress: Option<&PlanProgress>,
) -> PyResult<PlanResult> {
    let problem = Arc::new(task.inner.problem.clone());
    let settings = Arc::new(task.inner.settings.clone());
    if task.inner.moves.is_empty() {
        return run(py, problem, settings, threads, progress);
    }
    // A sequence of moves: each planned in turn ([`manikin::planner::moves`]); the result's
    // problem is the first move's (the figure and scene are every move's).
    let moves: Vec<manikin::planner::moves::Move> =
        task.inner.moves.iter().map(|m| m.planned.clone()).collect();
    let prog = progress.map(|p| p.inner.clone()).unwrap_or_default();
    let pool = shared_pool(threads)?;
    let s = settings.clone();
    let inner =
        py.detach(move || pool.install(|| manikin::planner::moves::plan_moves(&moves, &s, &prog)));
    Ok(PlanResult {
        problem,
        settings,
        inner,
    })
}

/// The worker pool of `threads` threads (0, or more than the machine has cores: one per core),
/// made once and shared by every plan that asks for that many, whichever Python thread calls:
/// concurrent calls queue their work on the same workers instead of each starting its own (at
/// most one pool per thread count, so no more threads in all than a few times the cores).
pub(crate) fn shared_pool(threads: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = if threads == 0 {
        cores
    } else {
        threads.min(cores)
    };
    let mut pools = POOLS
        .get_or_init(|| Mutex::new(HashMap::new()))
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if let Some(p) = pools.get(&threads) {
        return Ok(p.clone());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("manikin-worker-{i}"))
        .build()
        .map_err(|e| bad_argument(format!("cannot start {threads} threads: {e}")))?;
    let pool = Arc::new(pool);
    pools.insert(threads, pool.clone());
    Ok(pool)
}

/// Panics with `message` on a worker of the planner's shared two-thread pool, the GIL released,
/// as a planner bug would. It exists so that a test can show that a Rust panic reaches Python as
/// an exception (`pyo3_runtime.PanicException`) and the interpreter, and the next plan, carry on.
#[pyfunction]
pub fn _panic_for_tests(py: Python<'_>, message: String) -> PyResult<()> {
    let pool = shared_pool(2)?;
    py.detach(move || {
        pool.install(|| {
            rayon::join(|| (), || -> () { panic!("{message}") });
        })
    });
    Ok(())
}

/// Plans `problem` with `settings` on `threads` workers, the GIL released.
pub(crate) fn run(
    py: Python<'_>,
    problem: Arc<manikin::planner::Problem>,
    settings: Arc<manikin::planner::Settings>,
    threads: usize,
    progress: Option<&PlanProgress>,
) -> PyResult<PlanResult> {
    let prog = progress.map(|p| p.inner.clone()).unwrap_or_default();
    let pool = shared_pool(threads)?;
    let (p, s) = (problem.clone(), settings.clone());
    let inner = py.detach(move || pool.install(|| plan_with(&p, &s, &prog)));
    Ok(PlanResult {
        problem,
        settings,
        inner,
    })
}
