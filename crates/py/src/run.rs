//! A plan on a worker thread with the GIL released: the run control (cancel flag, deadline,
//! progress sink calling Python), Ctrl-C watched on the calling thread, and the result or
//! the pending exception.

use crate::convert::{arg_err, panic_err, to_py_err, type_err};
use crate::result::PlanResultPy;
use crate::PlanningError;
use pumaga_core::Error;
use pumaga_ga::control::{Progress, ProgressCallback};
use pumaga_ga::RunControl;
use pyo3::prelude::*;
use pyo3::types::PyBool;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How often the calling thread checks for signals (Ctrl-C) while a planner runs.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// `progress=True` prints at most one line per this interval (the first report at once).
const STDERR_INTERVAL: Duration = Duration::from_secs(1);

/// Progress reporting requested by the `progress` argument.
pub(crate) enum ProgressArg {
    None,
    Stderr,
    Callable(Py<PyAny>),
}

pub(crate) fn progress_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<ProgressArg> {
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
    Err(type_err(
        "progress",
        format!("expected True, False or a callable(generation, best), got {obj}"),
    ))
}

/// The run-time state shared with the worker: cancel flag and the first Python error raised
/// by a progress callback (or the signal handler).
pub(crate) struct Run {
    pub(crate) cancel: Arc<AtomicBool>,
    error: Arc<Mutex<Option<PyErr>>>,
}

impl Run {
    pub(crate) fn new() -> Self {
        Run {
            cancel: Arc::new(AtomicBool::new(false)),
            error: Arc::new(Mutex::new(None)),
        }
    }

    /// Records `e` (the first one wins) and cancels the run.
    pub(crate) fn fail(cancel: &AtomicBool, slot: &Mutex<Option<PyErr>>, e: PyErr) {
        let mut s = slot.lock().unwrap_or_else(|p| p.into_inner());
        if s.is_none() {
            *s = Some(e);
        }
        cancel.store(true, Ordering::SeqCst);
    }

    /// The run control of a plan: `seed`, this run's cancel flag, the progress sink of
    /// `progress` and, when given, a deadline `time_budget` seconds from now.
    pub(crate) fn control(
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

    pub(crate) fn take_error(&self) -> Option<PyErr> {
        self.error.lock().unwrap_or_else(|p| p.into_inner()).take()
    }

    /// The planner's progress callback for `arg`: calls Python with the GIL re-acquired; an
    /// exception cancels the run (and is raised by `plan` once the planner has stopped).
    pub(crate) fn callback(&self, arg: ProgressArg) -> Option<ProgressCallback> {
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
    pub(crate) fn execute<T: Send>(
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
pub(crate) fn plan_err(e: Error) -> PyErr {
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
pub(crate) fn finish(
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
