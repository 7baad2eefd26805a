//! `pumaga.PlanningProblem`: a validated planning problem (robot + scene + start + goal + limits,
//! OMPL style), the input the planners (`pumaga.plan`, `pumaga.time_optimal`) take.

use crate::convert::{arg_err, array1, guard, to_py_err, type_err, vec_n};
use crate::robot::Robot;
use crate::scenario::limits_dict;
use crate::scene::Scene;
use crate::validity::ValidityChecker;
use numpy::PyArray1;
use pumaga_core::geometry::Scene as CoreScene;
use pumaga_ga::{Limits, PlanningProblem as CoreProblem};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A planning problem (immutable), validated on construction.
#[pyclass(module = "pumaga", frozen)]
pub struct PlanningProblem {
    pub(crate) problem: CoreProblem,
    robot: Py<Robot>,
    scene: Py<Scene>,
}

impl PlanningProblem {
    /// Wraps an already validated problem (e.g. a scenario's).
    pub fn from_core(py: Python<'_>, problem: CoreProblem) -> PyResult<PlanningProblem> {
        let robot = Robot::new(problem.model.clone()).map_err(to_py_err)?;
        let scene = Scene {
            scene: problem.scene.clone(),
        };
        Ok(PlanningProblem {
            robot: Py::new(py, robot)?,
            scene: Py::new(py, scene)?,
            problem,
        })
    }
}

const LIMIT_KEYS: [&str; 7] = [
    "velocity",
    "acceleration",
    "jerk",
    "torque",
    "power",
    "energy",
    "clearance",
];

/// Limits from a dict with optional keys velocity, acceleration, jerk, torque, power ((dof,)
/// arrays), energy (float, J) and clearance (float, m: the margin kept from obstacles); None
/// values mean unlimited.
pub(crate) fn limits_from_dict(d: &Bound<'_, PyDict>, dof: usize) -> PyResult<Limits> {
    for k in d.keys() {
        let name: String = k
            .extract()
            .map_err(|_| arg_err("limits", format!("keys must be strings, got {k}")))?;
        if !LIMIT_KEYS.contains(&name.as_str()) {
            return Err(arg_err(
                "limits",
                format!("unknown key {name:?} (expected one of {LIMIT_KEYS:?})"),
            ));
        }
    }
    let vector = |key: &str| -> PyResult<Option<Vec<f64>>> {
        match d.get_item(key)? {
            Some(v) if !v.is_none() => Ok(Some(vec_n(&v, &format!("limits.{key}"), dof)?)),
            _ => Ok(None),
        }
    };
    let energy = match d.get_item("energy")? {
        Some(v) if !v.is_none() => Some(
            v.extract::<f64>()
                .map_err(|_| type_err("limits.energy", format!("expected a number, got {v}")))?,
        ),
        _ => None,
    };
    let clearance = match d.get_item("clearance")? {
        Some(v) if !v.is_none() => Some(v.extract::<f64>().map_err(|_| {
            type_err(
                "limits.clearance",
                format!("expected a number of metres, got {v}"),
            )
        })?),
        _ => None,
    };
    let l = Limits {
        clearance,
        velocity: vector("velocity")?,
        acceleration: vector("acceleration")?,
        jerk: vector("jerk")?,
        torque: vector("torque")?,
        power: vector("power")?,
        energy,
    };
    l.validate(dof).map_err(to_py_err)?;
    Ok(l)
}

#[pymethods]
impl PlanningProblem {
    /// A planning problem: `robot`, obstacles `scene` (default: none), `start` and `goal`
    /// configurations (dof,), `limits` (dict, see `Robot.limits`; default: the robot's own
    /// limits; keys absent or None are unlimited). Raises ValueError naming the argument when
    /// start or goal has the wrong length, lies outside the joint limits or is in collision
    /// (obstacles or the model's self-collision pairs). `self_collision=False` skips the
    /// self-collision pairs during planning.
    #[new]
    #[pyo3(signature = (robot, start, goal, scene=None, limits=None, self_collision=true))]
    fn py_new(
        py: Python<'_>,
        robot: &Bound<'_, Robot>,
        start: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
        scene: Option<&Bound<'_, Scene>>,
        limits: Option<&Bound<'_, PyDict>>,
        self_collision: bool,
    ) -> PyResult<Self> {
        guard(|| {
            let r = robot.get();
            let n = r.model.dof();
            let start = vec_n(start, "start", n)?;
            let goal = vec_n(goal, "goal", n)?;
            let limits = match limits {
                Some(d) => limits_from_dict(d, n)?,
                None => Limits::from_model(&r.model),
            };
            let core_scene = match scene {
                Some(s) => s.get().scene.clone(),
                None => CoreScene::empty(),
            };
            let p = CoreProblem::with_self_collision(
                r.model.clone(),
                core_scene,
                start,
                goal,
                limits,
                self_collision,
            )
            .map_err(to_py_err)?;
            let scene = match scene {
                Some(s) => s.clone().unbind(),
                None => Py::new(
                    py,
                    Scene {
                        scene: CoreScene::empty(),
                    },
                )?,
            };
            Ok(PlanningProblem {
                problem: p,
                robot: robot.clone().unbind(),
                scene,
            })
        })
    }

    /// The robot.
    #[getter]
    pub fn robot(&self, py: Python<'_>) -> Py<Robot> {
        self.robot.clone_ref(py)
    }

    /// The obstacles.
    #[getter]
    pub fn scene(&self, py: Python<'_>) -> Py<Scene> {
        self.scene.clone_ref(py)
    }

    /// Initial configuration (dof,).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.problem.start)
    }

    /// Final configuration (dof,).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.problem.goal)
    }

    /// Limits a timed result must satisfy (dict, SI units; None = unlimited).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        limits_dict(py, &self.problem.limits)
    }

    /// Whether the model's self-collision pairs are checked.
    #[getter]
    fn self_collision(&self) -> bool {
        self.problem.self_collision
    }

    /// Checks a configuration as the planners do: length, finite, within the joint limits,
    /// collision-free. Raises ValueError naming `q` otherwise.
    fn check_configuration(&self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        guard(|| {
            let q = vec_n(q, "q", self.problem.dof())?;
            self.problem.check_configuration("q", &q).map_err(to_py_err)
        })
    }

    /// The boolean checks the planners search with (`ValidityChecker`): configurations and
    /// joint-linear motions, with the planners' margin (half the start's or goal's clearance
    /// when that is smaller). Raises ValueError when the start or goal is within 2 µm of a
    /// collision.
    fn validity_checker(&self) -> PyResult<ValidityChecker> {
        guard(|| {
            let c = self.problem.validity_checker().map_err(to_py_err)?;
            Ok(ValidityChecker::new(c))
        })
    }

    /// Pickle support (an exact binary state; see `pickle.rs`).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<crate::pickle::Reduced<'py>> {
        crate::pickle::reduce_problem(py, &self.problem)
    }

    fn __repr__(&self) -> String {
        format!(
            "PlanningProblem(robot={:?}, obstacles={}, dof={})",
            self.problem.model.name,
            self.problem.scene.len(),
            self.problem.dof()
        )
    }
}
