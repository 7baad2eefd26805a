//! The `pumaga._native` extension module (see the `pumaga` Python package).

use numpy::{PyArray1, PyArray2, PyArray3, PyReadonlyArray1};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::{Error, Model};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn value_error(e: Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn pose_to_rows(p: &pumaga_core::Pose) -> Vec<Vec<f64>> {
    let m = p.to_homogeneous();
    (0..4)
        .map(|r| (0..4).map(|c| m[(r, c)]).collect())
        .collect()
}

/// A robot model (immutable). Units: SI and radians.
#[pyclass(module = "pumaga", frozen)]
struct Robot {
    model: Model,
}

impl Robot {
    fn forward(&self, q: PyReadonlyArray1<'_, f64>) -> PyResult<Data> {
        let q = q
            .as_slice()
            .map_err(|e| PyValueError::new_err(format!("q: {e}")))?;
        let mut data = Data::new(&self.model);
        kinematics::forward(&self.model, &mut data, q).map_err(value_error)?;
        Ok(data)
    }
}

#[pymethods]
impl Robot {
    /// The Puma 560 of the thesis' Appendix A.
    #[staticmethod]
    fn puma560() -> Self {
        Robot {
            model: pumaga_core::robots::puma560(),
        }
    }

    /// Robot name.
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Joint position limits as a (dof, 2) array of (min, max).
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self
            .model
            .joints
            .iter()
            .map(|j| vec![j.limits.min, j.limits.max])
            .collect();
        Ok(PyArray2::from_vec2(py, &rows)?)
    }

    /// Tool pose (4×4 homogeneous matrix) at configuration `q`.
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let d = self.forward(q)?;
        Ok(PyArray2::from_vec2(py, &pose_to_rows(&d.tool))?)
    }

    /// World frames of the base and every link, shape (dof + 1, 4, 4).
    fn frames<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let d = self.forward(q)?;
        let all: Vec<Vec<Vec<f64>>> = d.frames.iter().map(pose_to_rows).collect();
        Ok(PyArray3::from_vec3(py, &all)?)
    }

    /// World positions of the named points (significant points g*, interesting points l*).
    fn points<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = self.forward(q)?;
        let out = PyDict::new(py);
        for (p, w) in self.model.points.iter().zip(&d.points) {
            out.set_item(&p.name, PyArray1::from_slice(py, w.coords.as_slice()))?;
        }
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, dof={})",
            self.model.name,
            self.model.dof()
        )
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Robot>()?;
    Ok(())
}
