//! Pickling: every class reduces to `_native._unpickle(kind, state)`, where `state` is an
//! exact CBOR encoding of the Rust values (every bit of every number, non-finite ones
//! included), so that an object planned with in another process gives the same results.

use crate::convert::{arg_err, guard, to_py_err};
use crate::problem::PlanningProblem;
use crate::result::PlanResultPy;
use crate::robot::Robot;
use crate::scenario::Scenario;
use crate::scene::Scene;
use pumaga_core::geometry::{Obstacle, Scene as CoreScene};
use pumaga_core::{Error, Model};
use pumaga_ga::method::Method;
use pumaga_ga::scenario::Scenario as CoreScenario;
use pumaga_ga::timing::SplineEnds;
use pumaga_ga::{Limits, PlanResult, PlanningProblem as CoreProblem};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::path::PathBuf;

/// What `__reduce__` returns: the rebuilding function and its arguments (kind, state).
pub(crate) type Reduced<'py> = (Bound<'py, PyAny>, (&'static str, Bound<'py, PyBytes>));

#[derive(Serialize, Deserialize)]
struct ProblemState {
    model: Model,
    obstacles: Vec<Obstacle>,
    start: Vec<f64>,
    goal: Vec<f64>,
    limits: Limits,
    self_collision: bool,
}

impl ProblemState {
    fn of(p: &CoreProblem) -> ProblemState {
        ProblemState {
            model: p.model.clone(),
            obstacles: p.scene.obstacles().to_vec(),
            start: p.start.clone(),
            goal: p.goal.clone(),
            limits: p.limits.clone(),
            self_collision: p.self_collision,
        }
    }

    fn build(self) -> Result<CoreProblem, Error> {
        CoreProblem::with_self_collision(
            self.model,
            CoreScene::new(self.obstacles)?,
            self.start,
            self.goal,
            self.limits,
            self.self_collision,
        )
    }
}

#[derive(Serialize, Deserialize)]
struct ScenarioState {
    name: String,
    description: String,
    path: PathBuf,
    method: Method,
    seed: u64,
    problem: ProblemState,
    knots: Option<Vec<Vec<f64>>>,
    intervals: Option<Vec<f64>>,
    planner: toml::Table,
    echo: toml::Table,
}

#[derive(Serialize, Deserialize)]
struct ResultState {
    r: PlanResult,
    model: Option<Model>,
    ends: SplineEnds,
    dof: usize,
    scenario: Option<serde_json::Value>,
}

fn encode<T: Serialize>(value: &T) -> PyResult<Vec<u8>> {
    let mut out = Vec::new();
    ciborium::into_writer(value, &mut out)
        .map_err(|e| to_py_err(Error::invalid("pickle", "", e.to_string())))?;
    Ok(out)
}

fn decode<T: DeserializeOwned>(kind: &str, state: &[u8]) -> PyResult<T> {
    ciborium::from_reader(state).map_err(|e| {
        arg_err(
            "state",
            format!("not the pickled state of a pumaga.{kind}: {e}"),
        )
    })
}

/// The `__reduce__` value of an object of class `kind` whose state is `state`.
fn reduce<'py, T: Serialize>(
    py: Python<'py>,
    kind: &'static str,
    state: &T,
) -> PyResult<Reduced<'py>> {
    let f = py.import("pumaga._native")?.getattr("_unpickle")?;
    Ok((f, (kind, PyBytes::new(py, &encode(state)?))))
}

/// The reduced form of a robot.
pub(crate) fn reduce_robot<'py>(py: Python<'py>, r: &Robot) -> PyResult<Reduced<'py>> {
    reduce(py, "Robot", &r.model)
}

/// The reduced form of a scene.
pub(crate) fn reduce_scene<'py>(py: Python<'py>, s: &Scene) -> PyResult<Reduced<'py>> {
    reduce(py, "Scene", &s.scene.obstacles())
}

/// The reduced form of a planning problem.
pub(crate) fn reduce_problem<'py>(py: Python<'py>, p: &CoreProblem) -> PyResult<Reduced<'py>> {
    reduce(py, "PlanningProblem", &ProblemState::of(p))
}

/// The reduced form of a scenario.
pub(crate) fn reduce_scenario<'py>(py: Python<'py>, s: &CoreScenario) -> PyResult<Reduced<'py>> {
    let state = ScenarioState {
        name: s.name.clone(),
        description: s.description.clone(),
        path: s.path.clone(),
        method: s.method,
        seed: s.seed,
        problem: ProblemState::of(&s.problem),
        knots: s.knots.clone(),
        intervals: s.intervals.clone(),
        planner: s.planner.clone(),
        echo: s.echo.clone(),
    };
    reduce(py, "Scenario", &state)
}

/// The reduced form of a result.
pub(crate) fn reduce_result<'py>(py: Python<'py>, r: &PlanResultPy) -> PyResult<Reduced<'py>> {
    let state = ResultState {
        r: r.r.clone(),
        model: r.model.clone(),
        ends: r.ends,
        dof: r.dof,
        scenario: r.scenario.clone(),
    };
    reduce(py, "Result", &state)
}

/// Rebuilds a pickled pumaga object (`kind` is its class name).
#[pyfunction]
pub fn _unpickle(py: Python<'_>, kind: &str, state: &[u8]) -> PyResult<Py<PyAny>> {
    guard(|| match kind {
        "Robot" => {
            let model: Model = decode(kind, state)?;
            Ok(Py::new(py, Robot::new(model).map_err(to_py_err)?)?.into_any())
        }
        "Scene" => {
            let obstacles: Vec<Obstacle> = decode(kind, state)?;
            let scene = CoreScene::new(obstacles).map_err(to_py_err)?;
            Ok(Py::new(py, Scene { scene })?.into_any())
        }
        "PlanningProblem" => {
            let s: ProblemState = decode(kind, state)?;
            let p = s.build().map_err(to_py_err)?;
            Ok(Py::new(py, PlanningProblem::from_core(py, p)?)?.into_any())
        }
        "Scenario" => {
            let s: ScenarioState = decode(kind, state)?;
            let inner = CoreScenario {
                name: s.name,
                description: s.description,
                path: s.path,
                method: s.method,
                seed: s.seed,
                problem: s.problem.build().map_err(to_py_err)?,
                knots: s.knots,
                intervals: s.intervals,
                planner: s.planner,
                echo: s.echo,
            };
            Ok(Py::new(py, Scenario::from_core(py, inner)?)?.into_any())
        }
        "Result" => {
            let s: ResultState = decode(kind, state)?;
            let r = PlanResultPy {
                r: s.r,
                model: s.model,
                ends: s.ends,
                dof: s.dof,
                scenario: s.scenario,
            };
            Ok(Py::new(py, r)?.into_any())
        }
        _ => Err(arg_err(
            "kind",
            format!("{kind:?} is not a pumaga class that pickles"),
        )),
    })
}
