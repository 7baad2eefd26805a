//! `pumaga.plan` and `pumaga.time_optimal`: every method through the one dispatch
//! [`pumaga_ga::planner::plan`] (methods added in Rust appear here by name), run on a worker
//! thread with the GIL released while the calling thread watches for Ctrl-C.

use crate::convert::{arg_err, f64_array, matrix, panic_err, to_py_err, vec_n};
use crate::problem::{limits_from_dict, Problem};
use crate::result::PlanResultPy;
use crate::robot::Robot;
use crate::scenario::Scenario;
use crate::scene::Scene;
use crate::PlanningError;
use pumaga_core::geometry::Scene as CoreScene;
use pumaga_core::Error;
use pumaga_ga::control::{Progress, ProgressCallback};
use pumaga_ga::planner::{self, Method, PlannerParams};
use pumaga_ga::timing::{time_kinematic, SplineEnds};
use pumaga_ga::{Limits, PlanningProblem, RunControl};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How often the calling thread checks for signals (Ctrl-C) while a planner runs.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// `progress=True` prints at most one line per this interval (the first report at once).
const STDERR_INTERVAL: Duration = Duration::from_secs(1);

// ---------------------------------------------------------------------------------------
// Planner parameters: Python dicts → TOML values → PlannerParams (serde).

/// A Python value as TOML (dict → table, list/tuple/array → array, bool, int, float, str);
/// `None` means "absent" (the default). Errors name `field`.
fn py_to_toml(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Option<toml::Value>> {
    if obj.is_none() {
        return Ok(None);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Some(toml::Value::Boolean(b.is_true())));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Some(toml::Value::String(s.extract::<String>()?)));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(Some(toml::Value::Table(dict_to_table(d, field)?)));
    }
    if obj.is_instance_of::<PyInt>() {
        let i: i64 = obj
            .extract()
            .map_err(|_| arg_err(field, format!("integer {obj} out of range")))?;
        return Ok(Some(toml::Value::Integer(i)));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(Some(toml::Value::Float(obj.extract()?)));
    }
    if obj.cast::<PyList>().is_ok() || obj.cast::<PyTuple>().is_ok() {
        let mut a = Vec::new();
        for (i, x) in obj.try_iter()?.enumerate() {
            let f = format!("{field}[{i}]");
            match py_to_toml(&x?, &f)? {
                Some(v) => a.push(v),
                None => return Err(arg_err(&f, "None is not allowed in a list")),
            }
        }
        return Ok(Some(toml::Value::Array(a)));
    }
    // numpy scalars and arrays: their Python equivalents.
    if obj.hasattr("dtype")? && obj.hasattr("tolist")? {
        return py_to_toml(&obj.call_method0("tolist")?, field);
    }
    Err(arg_err(
        field,
        format!(
            "unsupported value {obj} of type {} (expected a dict, list, bool, int, float or str)",
            obj.get_type().name()?
        ),
    ))
}

/// A dict with string keys as a TOML table (None values are left out).
fn dict_to_table(d: &Bound<'_, PyDict>, field: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| arg_err(field, format!("keys must be strings, got {k}")))?;
        let f = if field.is_empty() {
            key.clone()
        } else {
            format!("{field}.{key}")
        };
        if let Some(v) = py_to_toml(&v, &f)? {
            t.insert(key, v);
        }
    }
    Ok(t)
}

/// `over` merged into `base`: tables recursively, other values replaced.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Deserializes planner tables.
fn parse_params(table: &toml::Table) -> Result<PlannerParams, toml::de::Error> {
    toml::Value::Table(table.clone()).try_into()
}

/// The table holding only `value` at `keys` (every other field takes its default).
fn nested(keys: &[String], value: &toml::Value) -> toml::Table {
    let mut v = value.clone();
    for k in keys.iter().rev() {
        let mut t = toml::Table::new();
        t.insert(k.clone(), v);
        v = toml::Value::Table(t);
    }
    match v {
        toml::Value::Table(t) => t,
        _ => toml::Table::new(),
    }
}

/// The dotted key (`path.ga.max_generations`) of the smallest part of `table` that does not
/// deserialize on its own, and its error (every field has a default, so any part can be
/// tried alone).
fn culprit(table: &toml::Table, err: toml::de::Error) -> (String, String) {
    let mut keys: Vec<String> = Vec::new();
    let mut err = err;
    let mut current = table.clone();
    'outer: loop {
        for (k, v) in &current {
            let mut path = keys.clone();
            path.push(k.clone());
            if let Err(e) = parse_params(&nested(&path, v)) {
                let unknown = e.message().contains(&format!("unknown field `{k}`"));
                keys = path;
                err = e;
                if unknown {
                    break 'outer;
                }
                match v {
                    toml::Value::Table(t) => {
                        current = t.clone();
                        continue 'outer;
                    }
                    _ => break 'outer,
                }
            }
        }
        break;
    }
    (keys.join("."), err.message().trim().to_string())
}

/// The planner tables (`path={...}`, `timing={...}`, ...) as [`PlannerParams`]; an unknown
/// key or a value of the wrong type is a ValueError naming the dotted key. Every table is
/// validated before anything runs.
fn planner_params(table: toml::Table) -> PyResult<PlannerParams> {
    let p = parse_params(&table).map_err(|e| {
        let (key, msg) = culprit(&table, e);
        let key = if key.is_empty() { "params".into() } else { key };
        arg_err(
            &key,
            format!(
                "{msg} (planner tables: path={{...}}, timing={{...}}; see scenarios/README.md)"
            ),
        )
    })?;
    let in_table = |table: &str, e: Error| {
        to_py_err(crate::convert::rename_field(e, "", &format!("{table}.")))
    };
    p.path.validate().map_err(|e| in_table("path", e))?;
    p.timing.resolved().map_err(|e| in_table("timing", e))?;
    Ok(p)
}

/// The `**params` keyword arguments as a TOML table.
fn params_table(params: Option<&Bound<'_, PyDict>>) -> PyResult<toml::Table> {
    match params {
        Some(d) => dict_to_table(d, ""),
        None => Ok(toml::Table::new()),
    }
}

// ---------------------------------------------------------------------------------------
// Argument conversion.

/// An integer ≥ `min` (ValueError naming `field` otherwise).
fn int_arg(obj: &Bound<'_, PyAny>, field: &str, min: u64) -> PyResult<u64> {
    if obj.cast::<PyBool>().is_ok() {
        return Err(arg_err(field, format!("expected an integer, got {obj}")));
    }
    let v: i128 = obj
        .extract()
        .map_err(|_| arg_err(field, format!("expected an integer, got {obj}")))?;
    if v < min as i128 || v > u64::MAX as i128 {
        return Err(arg_err(
            field,
            format!("{v} must be an integer in [{min}, {}]", u64::MAX),
        ));
    }
    Ok(v as u64)
}

/// `limits`: a dict (keys velocity, acceleration, jerk, torque, power → (dof,), energy →
/// float; absent or None = unlimited), or a Problem / Scenario (its limits).
fn limits_arg(obj: &Bound<'_, PyAny>, dof: usize) -> PyResult<Limits> {
    if let Ok(p) = obj.cast::<Problem>() {
        return Ok(p.get().problem.limits.clone());
    }
    if let Ok(s) = obj.cast::<Scenario>() {
        return Ok(s.get().inner.problem.limits.clone());
    }
    let d = obj.cast::<PyDict>().map_err(|_| {
        arg_err(
            "limits",
            format!(
                "expected a dict (velocity, acceleration, jerk, torque, power, energy), got {}",
                obj.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ),
        )
    })?;
    limits_from_dict(d, dof)
}

/// The knot sequence of the `timing` method, (k ≥ 2, dof).
/// `threads=`: a worker-pool size ≥ 1, or `None` (all cores).
fn threads_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    match obj.filter(|s| !s.is_none()) {
        Some(s) => Ok(Some(int_arg(s, "threads", 1)? as usize)),
        None => Ok(None),
    }
}

/// `time_budget=`: a positive, finite number of seconds, or `None` (no budget).
fn time_budget_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    let Some(b) = obj.filter(|s| !s.is_none()) else {
        return Ok(None);
    };
    let v: f64 = b
        .extract()
        .map_err(|_| arg_err("time_budget", format!("expected seconds, got {b}")))?;
    if !(v.is_finite() && v > 0.0) {
        return Err(arg_err(
            "time_budget",
            format!("{v} must be a positive number of seconds"),
        ));
    }
    Ok(Some(v))
}

fn knots_arg(obj: &Bound<'_, PyAny>, field: &str, dof: usize) -> PyResult<Vec<Vec<f64>>> {
    let (rows, data) = matrix(obj, field, None, dof)?;
    if rows < 2 {
        return Err(arg_err(
            field,
            format!("need at least 2 configurations, got {rows}"),
        ));
    }
    Ok(data.chunks(dof).map(|c| c.to_vec()).collect())
}

// ---------------------------------------------------------------------------------------
// Running a planner: worker thread, GIL released, Ctrl-C and progress callbacks.

/// Progress reporting requested by the `progress` argument.
enum ProgressArg {
    None,
    Stderr,
    Callable(Py<PyAny>),
}

fn progress_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<ProgressArg> {
    let Some(obj) = obj else {
        return Ok(ProgressArg::None);
    };
    if obj.is_none() {
        return Ok(ProgressArg::None);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(if b.is_true() {
            ProgressArg::Stderr
        } else {
            ProgressArg::None
        });
    }
    if obj.is_callable() {
        return Ok(ProgressArg::Callable(obj.clone().unbind()));
    }
    Err(arg_err(
        "progress",
        format!("expected True, False or a callable(generation, best), got {obj}"),
    ))
}

/// The run-time state shared with the worker: cancel flag and the first Python error raised
/// by a progress callback (or the signal handler).
struct Run {
    cancel: Arc<AtomicBool>,
    error: Arc<Mutex<Option<PyErr>>>,
}

impl Run {
    fn new() -> Self {
        Run {
            cancel: Arc::new(AtomicBool::new(false)),
            error: Arc::new(Mutex::new(None)),
        }
    }

    /// Records `e` (the first one wins) and cancels the run.
    fn fail(cancel: &AtomicBool, slot: &Mutex<Option<PyErr>>, e: PyErr) {
        let mut s = slot.lock().unwrap_or_else(|p| p.into_inner());
        if s.is_none() {
            *s = Some(e);
        }
        cancel.store(true, Ordering::SeqCst);
    }

    /// The run control of a plan: `seed`, this run's cancel flag, the progress sink of
    /// `progress` and, when given, a deadline `time_budget` seconds from now.
    fn control(
        &self,
        seed: u64,
        time_budget: Option<f64>,
        progress: ProgressArg,
    ) -> PyResult<RunControl> {
        let mut c = RunControl::seed(seed).with_cancel(self.cancel.clone());
        if let Some(p) = self.callback(progress) {
            c = c.with_progress(p);
        }
        if let Some(b) = time_budget {
            c = c.with_time_budget(b).map_err(to_py_err)?;
        }
        Ok(c)
    }

    fn take_error(&self) -> Option<PyErr> {
        self.error.lock().unwrap_or_else(|p| p.into_inner()).take()
    }

    /// The planner's progress callback for `arg`: calls Python with the GIL re-acquired; an
    /// exception cancels the run (and is raised by `plan` once the planner has stopped).
    fn callback(&self, arg: ProgressArg) -> Option<ProgressCallback> {
        let cancel = self.cancel.clone();
        let slot = self.error.clone();
        match arg {
            ProgressArg::None => None,
            ProgressArg::Stderr => {
                let last: Mutex<Option<Instant>> = Mutex::new(None);
                Some(Arc::new(move |p: &Progress| {
                    // The first report, then at most one line per STDERR_INTERVAL.
                    {
                        let mut l = last.lock().unwrap_or_else(|e| e.into_inner());
                        if l.is_some_and(|t| t.elapsed() < STDERR_INTERVAL) {
                            return;
                        }
                        *l = Some(Instant::now());
                    }
                    Python::attach(|py| {
                        let line = format!(
                            "pumaga: {:<10} generation {:>5}  best {:.6}  elapsed {:.1} s\n",
                            p.phase,
                            p.generation,
                            p.best,
                            p.elapsed.as_secs_f64()
                        );
                        let r = py
                            .import("sys")
                            .and_then(|s| s.getattr("stderr"))
                            .and_then(|e| e.call_method1("write", (line,)).map(|_| ()));
                        if let Err(e) = r {
                            Run::fail(&cancel, &slot, e);
                        }
                    })
                }))
            }
            ProgressArg::Callable(f) => Some(Arc::new(move |p: &Progress| {
                if cancel.load(Ordering::Relaxed) {
                    return;
                }
                Python::attach(|py| {
                    if let Err(e) = f.bind(py).call1((p.generation, p.best)) {
                        Run::fail(&cancel, &slot, e);
                    }
                })
            })),
        }
    }

    /// Runs `job` on a worker thread (inside a rayon pool of `threads` threads when given)
    /// with the GIL released. The calling thread polls for signals meanwhile: a pending
    /// KeyboardInterrupt (or any exception from a signal handler) sets the cancel flag, the
    /// planner stops at its next check and returns its best result so far; the exception
    /// is then available from [`Run::take_error`]. Panics become RuntimeError.
    fn execute<T: Send>(
        &self,
        py: Python<'_>,
        threads: Option<usize>,
        job: impl FnOnce() -> pumaga_core::Result<T> + Send,
    ) -> PyResult<T> {
        let pool = match threads {
            Some(n) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| arg_err("threads", e))?,
            ),
            None => None,
        };
        let (tx, rx) = mpsc::channel::<()>();
        let outcome = std::thread::scope(|s| {
            let worker = s.spawn(move || {
                let r = catch_unwind(AssertUnwindSafe(|| match &pool {
                    Some(p) => p.install(job),
                    None => job(),
                }));
                let _ = tx.send(());
                r
            });
            let mut rx = rx;
            loop {
                let (got, back) = py.detach(move || {
                    let got = rx.recv_timeout(SIGNAL_POLL);
                    (got, rx)
                });
                rx = back;
                if !matches!(got, Err(RecvTimeoutError::Timeout)) {
                    break;
                }
                if let Err(e) = py.check_signals() {
                    Run::fail(&self.cancel, &self.error, e);
                }
            }
            py.detach(|| worker.join())
        });
        match outcome {
            Ok(Ok(Ok(v))) => Ok(v),
            // A pending KeyboardInterrupt (or callback exception) takes precedence.
            Ok(Ok(Err(e))) => Err(self.take_error().unwrap_or_else(|| plan_err(e))),
            Ok(Err(p)) | Err(p) => Err(panic_err(p)),
        }
    }
}

/// A planner error as a Python exception: bad input → ValueError (naming the field), a
/// planner that cannot find a solution → PlanningError.
fn plan_err(e: Error) -> PyErr {
    match e {
        Error::Unreachable { .. }
        | Error::Singular { .. }
        | Error::OutsideLimits { .. }
        | Error::NoConvergence { .. } => PlanningError::new_err(e.to_string()),
        other => to_py_err(other),
    }
}

/// Wraps a planner's result: raises the pending exception of an interrupted run
/// (KeyboardInterrupt, or the progress callback's), PlanningError for an unsolved result
/// when `raise_on_failure`; the exception carries the result as its `result` attribute.
fn finish(
    py: Python<'_>,
    run: &Run,
    result: PlanResultPy,
    raise_on_failure: bool,
) -> PyResult<PlanResultPy> {
    if let Some(e) = run.take_error() {
        let _ = e.value(py).setattr("result", Py::new(py, result)?);
        return Err(e);
    }
    if raise_on_failure && !result.r.solved && !result.r.interrupted {
        let reason = result
            .r
            .reason
            .clone()
            .unwrap_or_else(|| "no solution".into());
        let e = PlanningError::new_err(format!("method {:?}: {reason}", result.r.method.name()));
        let _ = e.value(py).setattr("result", Py::new(py, result)?);
        return Err(e);
    }
    Ok(result)
}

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
/// `plan(problem)` a `Problem`; `plan(robot, start, goal, scene=None)` builds the problem
/// (start and goal (dof,) radians; the robot's own limits unless `limits` is given).
///
/// - `method`: "path" (GA path, §3.2, untimed), "indirect" (path, then the GA time
///   optimizer, §3.3), "timing" (times `knots`, §3.4), or any method this build adds;
///   default: the scenario's, else "path".
/// - `limits`: dict with keys velocity, acceleration, jerk, torque, power ((dof,) SI) and
///   energy (J); absent or None = unlimited. Or a Problem / Scenario (its limits).
/// - `seed`: fixes the result (default: the scenario's, else 0). `threads`: size of the
///   worker pool (default: all cores); the result does not depend on it.
/// - `time_budget`: wall-clock seconds for the whole plan, every phase included (the result
///   then depends on the machine).
/// - `progress`: a callable(generation, best) is called after the GA's initial population
///   and after every epoch of the path GA (best d_s so far, m); an exception in it stops the
///   run and is raised. True prints those reports to stderr (the first at once, then at most
///   one a second). The callback runs on the planner's worker thread (holding the GIL);
///   the time optimizer does not report progress.
/// - `raise_on_failure`: raise `PlanningError` when no solution is found (default), else
///   return the unsolved result (`solved=False`, `reason`).
/// - `self_collision`: check the model's self-collision pairs (default True / the
///   problem's). `knots`: (k, dof) configurations for method "timing".
/// - `**params`: planner tables as dicts, as in a scenario's `[planner.*]` tables:
///   `path={...}`, `timing={...}`; merged over the scenario's. Unknown keys raise ValueError.
///
/// The GIL is released while planning; Ctrl-C stops the planner and raises
/// KeyboardInterrupt (its `result` attribute holds the best result so far). Bad input
/// raises ValueError naming the argument.
#[pyfunction]
#[pyo3(signature = (target, start=None, goal=None, scene=None, method=None, *, limits=None,
    seed=None, threads=None, time_budget=None, progress=None, raise_on_failure=true,
    self_collision=None, knots=None, **params))]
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
                    .map_err(|_| arg_err("scene", format!("expected a pumaga.Scene, got {s}")))?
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
                        "give start, goal and scene only with a Robot (a Scenario or Problem has its own)",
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
            } else if let Ok(p) = target.cast::<Problem>() {
                Target {
                    problem: p.get().problem.clone(),
                    knots: None,
                    method: Method::Path,
                    seed: 0,
                    planner: toml::Table::new(),
                    scenario: None,
                }
            } else {
                return Err(arg_err(
                    "target",
                    format!(
                        "expected a Robot, Scenario or Problem, got {}",
                        target.get_type().name()?
                    ),
                ));
            }
        };
        let n = t.problem.dof();
        // Overrides of a Scenario's / Problem's limits and self-collision: rebuilt and
        // validated like a new problem.
        let new_limits = match limits.filter(|l| !l.is_none()) {
            Some(l) => Some(limits_arg(l, n)?),
            None => None,
        };
        let sc_changed = self_collision.is_some_and(|sc| sc != t.problem.self_collision);
        if new_limits.is_some() || sc_changed {
            let p = t.problem;
            t.problem = PlanningProblem::with_self_collision(
                p.model,
                p.scene,
                p.start,
                p.goal,
                new_limits.unwrap_or(p.limits),
                self_collision.unwrap_or(p.self_collision),
            )
            .map_err(to_py_err)?;
        }
        let method = match method.filter(|m| !m.is_none()) {
            Some(m) => {
                let name = m
                    .extract::<String>()
                    .map_err(|_| arg_err("method", format!("expected a method name, got {m}")))?;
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
                .map_err(|_| arg_err("method", format!("expected a method name, got {m}")))?,
            None => "spline-ga".into(),
        };
        let robot = match robot.filter(|r| !r.is_none()) {
            Some(r) => Some(
                r.cast::<Robot>()
                    .map_err(|_| arg_err("robot", format!("expected a pumaga.Robot, got {r}")))?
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
            Some(_) => return Err(arg_err("timing", "expected a dict")),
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
