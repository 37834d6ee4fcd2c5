//! The figure, for Python: names, limits, masses, shapes, and forward kinematics.

use manikin::model::{build_human, BodyParameters, Figure as CoreFigure, RootPose, Sex};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::errors::bad_argument;

/// An immutable figure model.
#[pyclass(module = "manikin._core", frozen)]
pub struct Figure {
    pub(crate) inner: CoreFigure,
}

/// Whether a coordinate is one the kinematics can use: finite and at most 1e6 in size, as task
/// files' numbers are.
fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= 1e6
}

pub(crate) fn root_of(fig: &CoreFigure, root: Option<(f64, f64, f64)>) -> PyResult<RootPose> {
    let (x, y, h) = root.unwrap_or((0.0, 0.0, 0.0));
    if let Some(v) = [x, y, h].into_iter().find(|v| !usable(*v)) {
        return Err(bad_argument(format!(
            "root (x_m, y_m, heading_rad) holds {v}; every value must be finite and at most 1e6"
        )));
    }
    Ok(fig.standing_root(x, y, h))
}

pub(crate) fn q_of(fig: &CoreFigure, q: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    let v = q
        .as_slice()
        .map_err(|e| bad_argument(e.to_string()))?
        .to_vec();
    if v.len() != fig.dof_count() {
        return Err(bad_argument(format!(
            "q has {} angles; the figure has {} DOFs",
            v.len(),
            fig.dof_count()
        )));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(bad_argument(format!(
            "q holds {x}; every angle must be finite"
        )));
    }
    Ok(v)
}

/// An (n, 3) array of 3-vectors.
fn rows<'py>(py: Python<'py>, v: impl Iterator<Item = [f64; 3]>) -> Bound<'py, PyArray2<f64>> {
    let v: Vec<[f64; 3]> = v.collect();
    Array2::from_shape_fn((v.len(), 3), |(i, k)| v[i][k]).into_pyarray(py)
}

#[pymethods]
impl Figure {
    /// The default human for these body parameters.
    #[staticmethod]
    #[pyo3(signature = (stature_m = 1.741, mass_kg = 73.0, sex = "male"))]
    fn human(stature_m: f64, mass_kg: f64, sex: &str) -> PyResult<Self> {
        let sex = match sex {
            "male" => Sex::Male,
            "female" => Sex::Female,
            other => {
                return Err(bad_argument(format!(
                    "sex `{other}` is not \"male\" or \"female\""
                )))
            }
        };
        let inner = build_human(&BodyParameters {
            stature_m,
            mass_kg,
            sex,
        })
        .map_err(|e| bad_argument(e.to_string()))?;
        Ok(Figure { inner })
    }

    /// A figure read from a URDF (`format = "urdf"`) or MJCF (`"mjcf"`) file.
    #[staticmethod]
    fn from_file(path: std::path::PathBuf, format: &str) -> PyResult<Self> {
        let format = match format {
            "urdf" => manikin::import::Format::Urdf,
            "mjcf" => manikin::import::Format::Mjcf,
            other => {
                return Err(bad_argument(format!(
                    "format `{other}` is not \"urdf\" or \"mjcf\""
                )))
            }
        };
        let imported =
            manikin::import::load_figure(&path, format).map_err(crate::errors::import_error)?;
        Ok(Figure {
            inner: imported.figure,
        })
    }

    /// The figure as URDF text, and the mesh files it names (`mesh_dir/...`, STL bytes).
    fn urdf<'py>(
        &self,
        py: Python<'py>,
        mesh_dir: &str,
    ) -> (String, Vec<(String, Bound<'py, pyo3::types::PyBytes>)>) {
        let (text, files) = manikin::format::urdf::to_urdf(&self.inner, mesh_dir);
        let files = files
            .into_iter()
            .map(|(n, b)| (n, pyo3::types::PyBytes::new(py, &b)))
            .collect();
        (text, files)
    }

    /// Link names, parents first.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.inner.links().iter().map(|l| l.name.clone()).collect()
    }

    /// Index of each link's parent (-1 for the root).
    #[getter]
    fn parents(&self) -> Vec<i64> {
        self.inner
            .links()
            .iter()
            .map(|l| l.parent.map_or(-1, |p| p.index() as i64))
            .collect()
    }

    /// DOF names, in order.
    #[getter]
    fn dof_names(&self) -> Vec<String> {
        self.inner.dofs().iter().map(|d| d.name.clone()).collect()
    }

    /// Joint limits, shape (n_dofs, 2), radians.
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let d = self.inner.dofs();
        let mut a = Array2::zeros((d.len(), 2));
        for (i, x) in d.iter().enumerate() {
            a[(i, 0)] = x.lower_rad;
            a[(i, 1)] = x.upper_rad;
        }
        a.into_pyarray(py)
    }

    /// Link masses (kg).
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from_iter(self.inner.links().iter().map(|l| l.mass_kg)).into_pyarray(py)
    }

    /// Centres of mass in the link frames, shape (n_links, 3), metres.
    fn centers_of_mass<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, self.inner.links().iter().map(|l| l.com_m.to_array()))
    }

    /// The reference point of each link in its frame, shape (n_links, 3).
    fn tips<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, self.inner.links().iter().map(|l| l.tip_m.to_array()))
    }

    /// The names of the postures.
    #[getter]
    fn posture_names(&self) -> Vec<String> {
        self.inner
            .postures()
            .iter()
            .map(|p| p.name.clone())
            .collect()
    }

    /// The angles of a named posture (rad).
    fn posture<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = self
            .inner
            .posture(name)
            .ok_or_else(|| bad_argument(format!("no posture is named `{name}`")))?;
        Ok(PyArray1::from_slice(py, &p.q))
    }

    /// The link pairs allowed to touch.
    #[getter]
    fn allowed_pairs(&self) -> Vec<(String, String)> {
        let f = &self.inner;
        manikin::collision::AllowedPairs::for_figure(f)
            .map(|a| a.pairs())
            .unwrap_or_default()
            .into_iter()
            .map(|(a, b)| (f.link(a).name.clone(), f.link(b).name.clone()))
            .collect()
    }

    /// The exact collision shapes of a link, in its frame, as JSON (`extras.collision` form).
    fn link_shapes_json(&self, link: &str) -> PyResult<String> {
        let l = self
            .inner
            .link_by_name(link)
            .ok_or_else(|| bad_argument(format!("no link is named `{link}`")))?;
        serde_json::to_string(&self.inner.link(l).shapes).map_err(|e| bad_argument(e.to_string()))
    }

    /// Height of the root above the floor when standing (m).
    #[getter]
    fn standing_height_m(&self) -> f64 {
        self.inner.standing_height_m()
    }

    /// Total mass (kg).
    #[getter]
    fn mass_kg(&self) -> f64 {
        self.inner.mass_kg()
    }

    /// World-from-link transforms for angles `q` (rad) and root `(x, y, heading_rad)`:
    /// shape (n_links, 4, 4).
    #[pyo3(signature = (q, root = None))]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        root: Option<(f64, f64, f64)>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        crate::kinematics::forward(
            py,
            &self.inner,
            &q_of(&self.inner, &q)?,
            root_of(&self.inner, root)?,
        )
    }

    /// The translational Jacobian (3, n_dofs) of a point given in `link`'s frame.
    #[pyo3(signature = (q, link, point, root = None))]
    fn point_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        link: &str,
        point: (f64, f64, f64),
        root: Option<(f64, f64, f64)>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let l = self
            .inner
            .link_by_name(link)
            .ok_or_else(|| bad_argument(format!("no link is named `{link}`")))?;
        if let Some(v) = [point.0, point.1, point.2]
            .into_iter()
            .find(|v| !usable(*v))
        {
            return Err(bad_argument(format!(
                "point holds {v}; every coordinate must be finite and at most 1e6 m"
            )));
        }
        crate::kinematics::jacobian(
            py,
            &self.inner,
            &q_of(&self.inner, &q)?,
            root_of(&self.inner, root)?,
            l,
            point,
        )
    }
}
