//! Run control shared by every planner and every phase (as OMPL's
//! `PlannerTerminationCondition`): the seed, a cancel flag, one deadline and a progress sink.

use crate::engine::{GaParams, IslandGa, Problem, Progress};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Run-time control of a planner: seed, cancellation, time budget, progress reports.
#[derive(Clone, Default)]
pub struct RunControl {
    /// Seed of every random stream.
    pub seed: u64,
    /// Set to stop the run; the best verified result so far is returned, `interrupted`.
    pub cancel: Option<Arc<AtomicBool>>,
    /// Wall-clock budget of the whole plan in seconds, from the planner's start: every phase
    /// (GA epochs and initialisation, workspace extensions, refinement, time optimizer and
    /// its refinement, knot insertion, the trajectory GA's second stage, graph searches)
    /// stops when it is used up and the best verified result so far is returned (or an
    /// unsolved one, "time budget of X s exhausted"). The verification of the returned
    /// result runs after the deadline. Results then depend on the machine's speed.
    pub time_budget: Option<f64>,
    /// Called after the initial population and after every epoch.
    pub progress: Option<ProgressCallback>,
}

/// A progress callback shared with the planner (called on the thread that runs the planner:
/// a worker of the current rayon pool).
pub type ProgressCallback = Arc<dyn Fn(&Progress) + Send + Sync>;

impl RunControl {
    /// Control with `seed` and nothing else.
    pub fn seed(seed: u64) -> Self {
        RunControl {
            seed,
            ..RunControl::default()
        }
    }

    /// An island GA over `problem` with `params`, seeded, cancellable, reporting progress,
    /// its time budget cut to what is left of `time_budget` since `t0`.
    pub(crate) fn island_ga<'a, P: Problem>(
        &self,
        problem: &'a P,
        params: GaParams,
        t0: Instant,
    ) -> IslandGa<'a, P> {
        let mut ga = IslandGa::new(problem, params).seed(self.seed);
        if let Some(d) = self.deadline(t0) {
            ga = ga.deadline(d, true);
        }
        if let Some(c) = &self.cancel {
            ga = ga.cancel_flag(c.clone());
        }
        if let Some(f) = &self.progress {
            let f = f.clone();
            ga = ga.on_progress(move |p| f(p));
        }
        ga
    }

    /// The wall-clock deadline of a plan started at `t0` (`t0 + time_budget`; `None` without
    /// a budget or for a budget too large to represent).
    pub fn deadline(&self, t0: Instant) -> Option<Instant> {
        let b = self.time_budget?;
        let b = std::time::Duration::try_from_secs_f64(b.max(0.0)).ok()?;
        t0.checked_add(b)
    }

    /// True when the time budget of a plan started at `t0` is used up.
    pub fn expired(&self, t0: Instant) -> bool {
        self.deadline(t0).is_some_and(|d| Instant::now() >= d)
    }

    /// This control for a phase that starts now, within a plan started at `t0`: the time
    /// budget is what is left of it (0 when used up), so the phase keeps the plan's deadline.
    pub fn remaining(&self, t0: Instant) -> RunControl {
        let mut c = self.clone();
        if let Some(b) = self.time_budget {
            c.time_budget = Some((b - t0.elapsed().as_secs_f64()).max(0.0));
        }
        c
    }

    /// "time budget of X s exhausted" (the reason of an unsolved result).
    pub fn budget_reason(&self) -> String {
        format!(
            "time budget of {} s exhausted",
            self.time_budget.unwrap_or(f64::INFINITY)
        )
    }

    pub(crate) fn cancelled(&self) -> bool {
        self.cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
    }
}
