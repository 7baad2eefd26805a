//! Run control shared by every planner and every phase, as OMPL's
//! `PlannerTerminationCondition`: the seed, a cancel flag, one wall-clock deadline and a
//! progress sink. Every phase of a plan (GA initialisation and epochs, workspace extensions,
//! refinement, the time optimizer and its refinement, knot insertion, the trajectory GA,
//! graph searches) takes the same [`RunControl`] and stops at the same deadline.

use crate::engine::{self, GaParams, GaProblem, IslandGa};
use pumaga_core::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What a running planner reports: the phase, its generation count and best objective.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    /// The phase reporting ("path", "timing", "trajectory", ...).
    pub phase: &'static str,
    /// Generations (or iterations) the phase has completed.
    pub generation: u64,
    /// Best objective of each island of the phase's GA.
    pub island_best: &'a [f64],
    /// The phase's best objective so far (`+∞` while none is feasible).
    pub best: f64,
    /// Time since the phase started.
    pub elapsed: Duration,
    /// Objective evaluations so far.
    pub evaluations: u64,
}

/// A progress sink shared with the planner (called on the thread that runs the planner: a
/// worker of the current rayon pool).
pub type ProgressCallback = Arc<dyn Fn(&Progress) + Send + Sync>;

/// Run-time control of a plan: seed, cancellation, deadline, progress reports.
///
/// With a deadline, every phase stops when it is reached and the best verified result so
/// far is returned (or an unsolved one, "time budget of X s exhausted"); the verification
/// of the returned result runs after it. Results then depend on the machine's speed. A set
/// cancel flag stops the plan the same way, with the result marked `interrupted`.
#[derive(Clone, Default)]
pub struct RunControl {
    /// Seed of every random stream.
    pub seed: u64,
    /// Set to stop the run; the best verified result so far is returned, `interrupted`.
    pub cancel: Option<Arc<AtomicBool>>,
    /// The wall-clock deadline and the budget it was made from (seconds).
    deadline: Option<(Instant, f64)>,
    /// Called by the phases as they progress (the GAs after their initial population and
    /// after every epoch).
    pub progress: Option<ProgressCallback>,
}

impl RunControl {
    /// Control with `seed` and nothing else.
    pub fn seed(seed: u64) -> Self {
        RunControl {
            seed,
            ..RunControl::default()
        }
    }

    /// This control with a wall-clock budget of `seconds` from now (the plan's start).
    /// Errors: a budget that is not a positive number (the error names `time_budget`).
    pub fn with_time_budget(mut self, seconds: f64) -> Result<Self> {
        if !(seconds.is_finite() && seconds > 0.0) {
            return Err(Error::invalid(
                "time_budget",
                seconds,
                "must be a positive number of seconds",
            ));
        }
        let now = Instant::now();
        // A budget too large to represent is no budget.
        self.deadline = Duration::try_from_secs_f64(seconds)
            .ok()
            .and_then(|d| now.checked_add(d))
            .map(|at| (at, seconds));
        Ok(self)
    }

    /// This control with the cancel flag `flag`.
    pub fn with_cancel(mut self, flag: Arc<AtomicBool>) -> Self {
        self.cancel = Some(flag);
        self
    }

    /// This control with the progress sink `f`.
    pub fn with_progress(mut self, f: ProgressCallback) -> Self {
        self.progress = Some(f);
        self
    }

    /// The wall-clock deadline, if any.
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline.map(|(at, _)| at)
    }

    /// The time budget the deadline was made from (seconds), if any.
    pub fn time_budget(&self) -> Option<f64> {
        self.deadline.map(|(_, b)| b)
    }

    /// True when the deadline has passed.
    pub fn expired(&self) -> bool {
        self.deadline().is_some_and(|d| Instant::now() >= d)
    }

    /// True when the cancel flag is set.
    pub fn cancelled(&self) -> bool {
        self.cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// True when the run must stop: cancelled or past the deadline.
    pub fn should_stop(&self) -> bool {
        self.cancelled() || self.expired()
    }

    /// "time budget of X s exhausted" (the reason of an unsolved result).
    pub fn budget_reason(&self) -> String {
        format!(
            "time budget of {} s exhausted",
            self.time_budget().unwrap_or(f64::INFINITY)
        )
    }

    /// Why a run stopped early: "cancelled", or [`RunControl::budget_reason`].
    pub fn stop_reason(&self) -> String {
        if self.cancelled() {
            "cancelled".into()
        } else {
            self.budget_reason()
        }
    }

    /// Reports `p` to the progress sink, if any.
    pub fn report(&self, p: &Progress) {
        if let Some(f) = &self.progress {
            f(p);
        }
    }

    /// An island GA over `problem` with `params`, seeded, cancellable, reporting progress as
    /// `phase`, stopping at the deadline. `creation`: the deadline also stops the creation of
    /// the initial population (otherwise the initial population is always completed).
    pub(crate) fn island_ga<'a, P: GaProblem>(
        &'a self,
        problem: &'a P,
        params: GaParams,
        phase: &'static str,
        creation: bool,
    ) -> IslandGa<'a, P> {
        self.island_ga_seeded(problem, params, phase, creation, self.seed)
    }

    /// [`RunControl::island_ga`] with another seed than the control's.
    pub(crate) fn island_ga_seeded<'a, P: GaProblem>(
        &'a self,
        problem: &'a P,
        params: GaParams,
        phase: &'static str,
        creation: bool,
        seed: u64,
    ) -> IslandGa<'a, P> {
        let mut ga = IslandGa::new(problem, params).seed(seed);
        if let Some(d) = self.deadline() {
            ga = ga.deadline(d, creation);
        }
        if let Some(c) = &self.cancel {
            ga = ga.cancel_flag(c.clone());
        }
        if let Some(f) = &self.progress {
            ga = ga.on_progress(move |p: &engine::Progress| {
                f(&Progress {
                    phase,
                    generation: p.generation,
                    island_best: p.island_best,
                    best: p.best,
                    elapsed: p.elapsed,
                    evaluations: p.evaluations,
                })
            });
        }
        ga
    }
}
