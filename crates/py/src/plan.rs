//! `pumaga.plan` and `pumaga.time_optimal`: every method through the one dispatch
//! [`pumaga_ga::planner::plan`] (methods added in Rust appear here by name), run on a worker
//! thread with the GIL released while the calling thread watches for Ctrl-C.

use crate::args::{int_arg, knots_arg, limits_arg, threads_arg, time_budget_arg};
use crate::convert::{arg_err, f64_array, rename_field, to_py_err, type_err, vec_n};
use crate::params::{merge, params_table, planner_params};
use crate::problem::PlanningProblem as PyProblem;
use crate::result::PlanResultPy;
use crate::robot::Robot;
use crate::run::{finish, progress_arg, ProgressArg, Run};
use crate::scenario::Scenario;
use crate::scene::Scene;
use pumaga_core::geometry::Scene as CoreScene;
use pumaga_ga::planner::{self, Method, PlannerParams};
use pumaga_ga::timing::{time_kinematic, SplineEnds};
use pumaga_ga::{Limits, PlanningProblem};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

// ---------------------------------------------------------------------------------------
// pumaga.plan

/// What `plan` was given: the problem, the knots, the default method and seed, the
/// scenario's planner table and its JSON echo.
struct Target {
    problem: PlanningProblem,
    knots: Option<Vec<Vec<f64>>>,
    method: Method,
    seed: u64,
    planner: toml::Table,
    scenario: Option<serde_json::Value>,
}

fn scenario_json(s: &pumaga_ga::scenario::Scenario) -> serde_json::Value {
    serde_json::json!({
        "file": s.path.display().to_string(),
        "name": s.name,
        "echo": s.echo,
    })
}

/// Plans a motion and returns a `pumaga.Result`.
///
/// `plan(scenario)` plans a loaded scenario with its own method, seed and `[planner]` tables;
/// `plan(problem)` a `PlanningProblem`; `plan(robot, start, goal, scene=None)` builds the problem
/// (start and goal (dof,) radians; the robot's own limits unless `limits` is given).
///
/// - `method`: "path" (GA path, §3.2, untimed), "indirect" (path, then the GA time
///   optimizer, §3.3), "timing" (times `knots`, §3.4), or any method this build adds;
///   default: the scenario's, else "path".
/// - `limits`: dict with keys velocity, acceleration, jerk, torque, power ((dof,) SI),
///   energy (J) and clearance (m); absent or None = unlimited. Or a PlanningProblem / Scenario (its limits).
/// - `seed`: fixes the result (default: the scenario's, else 0). `threads`: size of the
///   worker pool (default: all cores); the result does not depend on it.
/// - `time_budget`: wall-clock seconds for the whole plan, every phase included (the result
///   then depends on the machine).
/// - `progress`: a callable(generation, best) is called after each GA's initial population
///   and after every epoch of every GA phase (the path GA: best d_s so far, m; the time
///   optimizer and the trajectory GA: best total time, s); an exception in it stops the run
///   and is raised. True prints those reports to stderr with their phase (the first at once,
///   then at most one a second). The callback runs on the planner's worker thread (holding
///   the GIL).
/// - `raise_on_failure`: raise `PlanningError` when no solution is found (default), else
///   return the unsolved result (`solved=False`, `reason`).
/// - `self_collision`: check the model's self-collision pairs (default True / the
///   problem's). `knots`: (k, dof) configurations for method "timing".
/// - `clearance`: a margin in metres (or `limits["clearance"]`): every robot capsule is
///   padded by it in search and verification, so `metrics["min_clearance"]` ≥ clearance
///   (links of a self-collision pair keep twice it). ValueError when start or goal is closer.
/// - `**params`: planner tables as dicts, as in a scenario's `[planner.*]` tables:
///   `path={...}`, `timing={...}`; merged over the scenario's. Unknown keys raise ValueError.
///
/// The GIL is released while planning; Ctrl-C stops the planner and raises
/// KeyboardInterrupt (its `result` attribute holds the best result so far). Bad input
/// raises ValueError naming the argument.
#[pyfunction]
#[pyo3(signature = (target, start=None, goal=None, scene=None, method=None, *, limits=None,
    seed=None, threads=None, time_budget=None, progress=None, raise_on_failure=true,
    self_collision=None, knots=None, clearance=None, **params))]
#[allow(clippy::too_many_arguments)]
pub fn plan(
    py: Python<'_>,
    target: &Bound<'_, PyAny>,
    start: Option<&Bound<'_, PyAny>>,
    goal: Option<&Bound<'_, PyAny>>,
    scene: Option<&Bound<'_, PyAny>>,
    method: Option<&Bound<'_, PyAny>>,
    limits: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    threads: Option<&Bound<'_, PyAny>>,
    time_budget: Option<&Bound<'_, PyAny>>,
    progress: Option<&Bound<'_, PyAny>>,
    raise_on_failure: bool,
    self_collision: Option<bool>,
    knots: Option<&Bound<'_, PyAny>>,
    clearance: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<PlanResultPy> {
    crate::convert::guard(|| {
        let none = |o: Option<&Bound<'_, PyAny>>| o.is_none_or(|x| x.is_none());
        let mut t = if let Ok(r) = target.cast::<Robot>() {
            let r = r.get();
            let n = r.model.dof();
            let start = start.ok_or_else(|| arg_err("start", "required with a Robot"))?;
            let goal = goal.ok_or_else(|| arg_err("goal", "required with a Robot"))?;
            let start = vec_n(start, "start", n)?;
            let goal = vec_n(goal, "goal", n)?;
            let scene = match scene.filter(|s| !s.is_none()) {
                None => CoreScene::empty(),
                Some(s) => s
                    .cast::<Scene>()
                    .map_err(|_| type_err("scene", format!("expected a pumaga.Scene, got {s}")))?
                    .get()
                    .scene
                    .clone(),
            };
            let limits = Limits::from_model(&r.model);
            let problem = PlanningProblem::with_self_collision(
                r.model.clone(),
                scene,
                start,
                goal,
                limits,
                self_collision.unwrap_or(true),
            )
            .map_err(to_py_err)?;
            Target {
                problem,
                knots: None,
                method: Method::Path,
                seed: 0,
                planner: toml::Table::new(),
                scenario: None,
            }
        } else {
            for (name, v) in [("start", start), ("goal", goal), ("scene", scene)] {
                if !none(v) {
                    return Err(arg_err(
                        name,
                        "give start, goal and scene only with a Robot (a Scenario or PlanningProblem has its own)",
                    ));
                }
            }
            if let Ok(s) = target.cast::<Scenario>() {
                let s = &s.get().inner;
                Target {
                    problem: s.problem.clone(),
                    knots: s.knots.clone(),
                    method: s.method,
                    seed: s.seed,
                    planner: s.planner.clone(),
                    scenario: Some(scenario_json(s)),
                }
            } else if let Ok(p) = target.cast::<PyProblem>() {
                Target {
                    problem: p.get().problem.clone(),
                    knots: None,
                    method: Method::Path,
                    seed: 0,
                    planner: toml::Table::new(),
                    scenario: None,
                }
            } else {
                return Err(type_err(
                    "target",
                    format!(
                        "expected a Robot, Scenario or PlanningProblem, got {}",
                        target.get_type().name()?
                    ),
                ));
            }
        };
        let n = t.problem.dof();
        // Overrides of a Scenario's / PlanningProblem's limits and self-collision: rebuilt and
        // validated like a new problem.
        let new_limits = match limits.filter(|l| !l.is_none()) {
            Some(l) => Some(limits_arg(l, n)?),
            None => None,
        };
        let clearance = match clearance.filter(|c| !c.is_none()) {
            Some(c) => Some(c.extract::<f64>().map_err(|_| {
                type_err("clearance", format!("expected a number of metres, got {c}"))
            })?),
            None => None,
        };
        // Errors about the margin name the argument it came from.
        let margin_err = |e| match clearance {
            Some(_) => to_py_err(rename_field(e, "limits.clearance", "clearance")),
            None => to_py_err(e),
        };
        let sc_changed = self_collision.is_some_and(|sc| sc != t.problem.self_collision);
        if new_limits.is_some() || sc_changed || clearance.is_some() {
            let p = t.problem;
            let mut l = new_limits.unwrap_or(p.limits);
            if clearance.is_some() {
                l.clearance = clearance;
            }
            t.problem = PlanningProblem::with_self_collision(
                p.model,
                p.scene,
                p.start,
                p.goal,
                l,
                self_collision.unwrap_or(p.self_collision),
            )
            .map_err(margin_err)?;
        }
        // Start and goal must keep the margin.
        t.problem.padded().map_err(margin_err)?;
        let method = match method.filter(|m| !m.is_none()) {
            Some(m) => {
                let name = m
                    .extract::<String>()
                    .map_err(|_| type_err("method", format!("expected a method name, got {m}")))?;
                Method::parse("method", &name).map_err(to_py_err)?
            }
            None => t.method,
        };
        if let Some(k) = knots.filter(|k| !k.is_none()) {
            t.knots = Some(knots_arg(k, "knots", n)?);
        }
        let seed = match seed.filter(|s| !s.is_none()) {
            Some(s) => int_arg(s, "seed", 0)?,
            None => t.seed,
        };
        let threads = threads_arg(threads)?;
        let time_budget = time_budget_arg(time_budget)?;
        let progress = progress_arg(progress)?;
        let mut table = t.planner.clone();
        merge(&mut table, params_table(params)?);
        let pp = planner_params(table)?;
        let run = Run::new();
        let control = run.control(seed, time_budget, progress)?;
        let problem = &t.problem;
        let knots = t.knots.as_deref();
        let r = run.execute(py, threads, || {
            planner::plan(problem, method, &pp, knots, &control)
        })?;
        drop(control);
        let result = PlanResultPy {
            r,
            model: Some(t.problem.model.clone()),
            ends: pp.timing.ends.into(),
            dof: n,
            scenario: t.scenario,
        };
        finish(py, &run, result, raise_on_failure)
    })
}

// ---------------------------------------------------------------------------------------
// pumaga.time_optimal

/// `method="topp"` is the timing table entry `interpolation = "topp"`.
fn topp_params(mut timing: toml::Table) -> PyResult<toml::Table> {
    timing.insert("interpolation".into(), toml::Value::String("topp".into()));
    let mut probe = toml::Table::new();
    probe.insert("timing".into(), toml::Value::Table(timing.clone()));
    match toml::Value::Table(probe).try_into::<PlannerParams>() {
        Ok(_) => Ok(timing),
        Err(e) if e.message().contains("interpolation") => Err(arg_err(
            "method",
            "'topp' (time-optimal path parameterization of the knot spline) is not available \
             in this build; use method=\"spline-ga\"",
        )),
        Err(e) => Err(PyValueError::new_err(format!(
            "invalid planner parameters: {}",
            e.message().trim()
        ))),
    }
}

/// Minimum-time timing of the clamped cubic spline through `q_knots` ((k, dof) radians, at
/// rest at both ends) under `limits` (dict as for `plan`; default: the robot's limits).
///
/// - `method="spline-ga"`: the GA time optimizer of thesis §3.4 (plus local refinement).
///   Kinematic limits (velocity, acceleration, jerk) work without a robot; torque, power and
///   energy need `robot`. With a robot the knots are checked (joint limits, self-collision)
///   and the result is fully verified (motion check of the spline, every limit).
/// - `method="topp"`: time-optimal path parameterization (TOPP-RA) of the knot spline under
///   the robot's velocity, acceleration and torque limits (needs `robot`; jerk, power and
///   energy limits are refused): minimum time, discontinuous acceleration.
/// - `seed`, `threads`, `time_budget`, `raise_on_failure`: as for `plan`;
///   `timing={...}`: the time optimizer's parameters (`[planner.timing]` of a scenario).
///
/// Returns a `pumaga.Result` (method "timing"); without a robot its d_s, d_e, clearance and
/// torques are None.
#[pyfunction]
#[pyo3(signature = (q_knots, limits=None, robot=None, method=None, seed=None, *,
    threads=None, time_budget=None, raise_on_failure=true, **params))]
#[allow(clippy::too_many_arguments)]
pub fn time_optimal(
    py: Python<'_>,
    q_knots: &Bound<'_, PyAny>,
    limits: Option<&Bound<'_, PyAny>>,
    robot: Option<&Bound<'_, PyAny>>,
    method: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    threads: Option<&Bound<'_, PyAny>>,
    time_budget: Option<&Bound<'_, PyAny>>,
    raise_on_failure: bool,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<PlanResultPy> {
    crate::convert::guard(|| {
        let method: String = match method.filter(|m| !m.is_none()) {
            Some(m) => m
                .extract()
                .map_err(|_| type_err("method", format!("expected a method name, got {m}")))?,
            None => "spline-ga".into(),
        };
        let robot = match robot.filter(|r| !r.is_none()) {
            Some(r) => Some(
                r.cast::<Robot>()
                    .map_err(|_| type_err("robot", format!("expected a pumaga.Robot, got {r}")))?
                    .clone(),
            ),
            None => None,
        };
        let dof = match &robot {
            Some(r) => r.get().model.dof(),
            None => {
                let (shape, _) = f64_array(q_knots, "q_knots")?;
                if shape.len() != 2 || shape[1] == 0 {
                    return Err(arg_err(
                        "q_knots",
                        format!("expected shape (k, dof), got {shape:?}"),
                    ));
                }
                shape[1]
            }
        };
        let knots = knots_arg(q_knots, "q_knots", dof)?;
        let limits = match (limits.filter(|l| !l.is_none()), &robot) {
            (Some(l), _) => limits_arg(l, dof)?,
            (None, Some(r)) => Limits::from_model(&r.get().model),
            (None, None) => {
                return Err(arg_err(
                    "limits",
                    "required without a robot (velocity, acceleration, jerk)",
                ))
            }
        };
        let seed = match seed.filter(|s| !s.is_none()) {
            Some(s) => int_arg(s, "seed", 0)?,
            None => 0,
        };
        let threads = threads_arg(threads)?;
        let time_budget = time_budget_arg(time_budget)?;
        let mut table = params_table(params)?;
        if let Some(k) = table.keys().find(|k| k.as_str() != "timing") {
            return Err(arg_err(
                k,
                "time_optimal takes only the timing={...} parameter table",
            ));
        }
        let mut timing = match table.remove("timing") {
            Some(toml::Value::Table(t)) => t,
            Some(_) => return Err(type_err("timing", "expected a dict")),
            None => toml::Table::new(),
        };
        match method.as_str() {
            "spline-ga" => {}
            // The switch to TOPP: one entry of the timing table.
            "topp" => timing = topp_params(timing)?,
            other => {
                return Err(arg_err(
                    "method",
                    format!("unknown method {other:?} (available: \"spline-ga\", \"topp\")"),
                ))
            }
        }
        table.insert("timing".into(), toml::Value::Table(timing));
        let pp = planner_params(table)?;
        let run = Run::new();
        let ends: SplineEnds = pp.timing.ends.into();
        let r = match &robot {
            Some(rb) => {
                let model = &rb.get().model;
                let problem = PlanningProblem::with_self_collision(
                    model.clone(),
                    CoreScene::empty(),
                    knots[0].clone(),
                    knots[knots.len() - 1].clone(),
                    limits,
                    true,
                )
                .map_err(|e| {
                    to_py_err(crate::convert::rename_field(
                        crate::convert::rename_field(e, "start", "q_knots[0]"),
                        "goal",
                        &format!("q_knots[{}]", knots.len() - 1),
                    ))
                })?;
                let control = run.control(seed, time_budget, ProgressArg::None)?;
                let k = &knots;
                let r = run.execute(py, threads, || {
                    planner::plan(&problem, Method::Timing, &pp, Some(k), &control)
                        .map_err(|e| crate::convert::rename_field(e, "knots", "q_knots"))
                })?;
                PlanResultPy {
                    r,
                    model: Some(model.clone()),
                    ends,
                    dof,
                    scenario: None,
                }
            }
            None if pp.timing.interpolation == pumaga_ga::timing::Interpolation::Topp => {
                return Err(arg_err(
                    "robot",
                    "method=\"topp\" needs a robot (TOPP-RA works on the robot's torque, \
                     velocity and acceleration limits)",
                ));
            }
            None => {
                let control = run.control(seed, time_budget, ProgressArg::None)?;
                let k = &knots;
                let l = &limits;
                let tp = &pp.timing;
                let r = run.execute(py, threads, move || {
                    time_kinematic(k, l, tp, &control).map_err(|e| {
                        let e = crate::convert::rename_field(e, "model", "robot");
                        crate::convert::rename_field(e, "knots", "q_knots")
                    })
                })?;
                PlanResultPy {
                    r,
                    model: None,
                    ends,
                    dof,
                    scenario: None,
                }
            }
        };
        finish(py, &run, r, raise_on_failure)
    })
}
