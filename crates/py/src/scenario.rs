//! `pumaga.load_scenario` and `pumaga.Scenario`: a scenario file (scenarios/README.md) as
//! Python objects. The planners take a `Scenario` (or robot, scene, start, goal, limits).

use crate::convert::{array1, array2_rows, guard, to_py_err};
use crate::problem::PlanningProblem;
use crate::robot::Robot;
use crate::scene::Scene;
use numpy::{PyArray1, PyArray2};
use pumaga_ga::scenario::{self, Scenario as CoreScenario};
use pumaga_ga::Limits;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// A loaded scenario (immutable): robot, scene, start and goal, limits, planner parameters.
#[pyclass(module = "pumaga", frozen)]
pub struct Scenario {
    pub(crate) inner: CoreScenario,
    problem: Py<PlanningProblem>,
    robot: Py<Robot>,
    scene: Py<Scene>,
}

/// Limits as a dict: "velocity", "acceleration", "jerk", "torque", "power" → (dof,) arrays
/// (SI units) or None; "energy" → float (J) or None; "clearance" → the margin (m) or None.
pub fn limits_dict<'py>(py: Python<'py>, l: &Limits) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in [
        ("velocity", &l.velocity),
        ("acceleration", &l.acceleration),
        ("jerk", &l.jerk),
        ("torque", &l.torque),
        ("power", &l.power),
    ] {
        match v {
            Some(v) => d.set_item(k, array1(py, v))?,
            None => d.set_item(k, py.None())?,
        }
    }
    d.set_item("energy", l.energy)?;
    d.set_item("clearance", l.clearance)?;
    Ok(d)
}

/// A TOML value as a Python object (tables → dict, arrays → list, datetimes → str).
pub fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(toml_to_py(py, x)?)?;
            }
            l.into_any()
        }
        toml::Value::Table(t) => table_to_py(py, t)?.into_any(),
    })
}

/// A TOML table as a dict.
pub fn table_to_py<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in t {
        d.set_item(k, toml_to_py(py, v)?)?;
    }
    Ok(d)
}

/// Reads and validates a scenario file (TOML, scenarios/README.md): units converted to SI
/// and radians, start and goal checked (limits, collision-free). Raises FileNotFoundError
/// for a missing file and ValueError (the message names the file and key) otherwise.
#[pyfunction]
pub fn load_scenario(py: Python<'_>, path: PathBuf) -> PyResult<Scenario> {
    guard(|| {
        let inner = scenario::load_scenario(&path).map_err(to_py_err)?;
        Scenario::from_core(py, inner)
    })
}

impl Scenario {
    /// Wraps a parsed scenario.
    pub(crate) fn from_core(py: Python<'_>, inner: CoreScenario) -> PyResult<Scenario> {
        let problem = PlanningProblem::from_core(py, inner.problem.clone())?;
        let robot = problem.robot(py);
        let scene = problem.scene(py);
        Ok(Scenario {
            problem: Py::new(py, problem)?,
            robot,
            scene,
            inner,
        })
    }
}

#[pymethods]
impl Scenario {
    /// `name` of the file.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// `description` (empty when absent).
    #[getter]
    fn description(&self) -> &str {
        &self.inner.description
    }

    /// The file it was read from.
    #[getter]
    fn path(&self) -> PathBuf {
        self.inner.path.clone()
    }

    /// Planning method: "path", "indirect", "trajectory", "timing", "astar",
    /// "uniform_cost" or "greedy".
    #[getter]
    fn method(&self) -> &'static str {
        self.inner.method.name()
    }

    /// Random seed of the planner.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    /// The planning problem (a `PlanningProblem`: robot, scene, start, goal, limits).
    #[getter]
    fn problem(&self, py: Python<'_>) -> Py<PlanningProblem> {
        self.problem.clone_ref(py)
    }

    /// The robot (a `Robot`).
    #[getter]
    fn robot(&self, py: Python<'_>) -> Py<Robot> {
        self.robot.clone_ref(py)
    }

    /// The obstacles (a `Scene`).
    #[getter]
    fn scene(&self, py: Python<'_>) -> Py<Scene> {
        self.scene.clone_ref(py)
    }

    /// Initial configuration, radians (dof,).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.problem.start)
    }

    /// Final configuration, radians (dof,).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.problem.goal)
    }

    /// Limits the timed result must satisfy (see `Robot.limits` for the keys), SI units.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        limits_dict(py, &self.inner.problem.limits)
    }

    /// Whether the model's self-collision pairs are checked.
    #[getter]
    fn self_collision(&self) -> bool {
        self.inner.problem.self_collision
    }

    /// Knots of a `timing` scenario, (k, dof) radians, or None.
    #[getter]
    fn knots<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        let n = self.inner.problem.model.dof();
        self.inner.knots.as_ref().map(|k| array2_rows(py, k, n))
    }

    /// Initial time intervals between the knots (seconds), or None.
    #[getter]
    fn intervals<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.intervals.as_ref().map(|v| array1(py, v))
    }

    /// The `[planner]` table as written (the planner validates it).
    #[getter]
    fn planner<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        table_to_py(py, &self.inner.planner)
    }

    /// Pickle support (an exact binary state; see `pickle.rs`).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<crate::pickle::Reduced<'py>> {
        crate::pickle::reduce_scenario(py, &self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, method={:?}, robot={:?}, obstacles={})",
            self.inner.name,
            self.inner.method.name(),
            self.inner.problem.model.name,
            self.inner.problem.scene.len()
        )
    }
}
