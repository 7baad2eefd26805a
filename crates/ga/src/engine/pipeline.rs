//! Pipelined execution of an island run ([`super::IslandGa::run`], thesis §3.2): one team
//! region in which every island advances as soon as its own inputs are ready, instead of one
//! region and one barrier per epoch. The result is bit-identical to the epoch loop of
//! [`super::IslandModel`] (evolve, migrate, the termination tests) for any thread count.
//!
//! Island i's work is a chain of actions: initialise; then for every epoch e = 1, 2, …: step
//! the epoch's generations and copy its best `migration_count` into its outbox of e (before
//! it receives, as `migrate` takes every migrant before any island receives), then receive
//! the outbox of e of island i − 1 (the ring). Island i has *completed boundary* e when it has
//! received e (with one island or no migrants: when it has stepped e). A member claims any
//! ready action, lowest epoch first; which member runs an island varies, each island's
//! sequence of operations does not.
//!
//! The termination tests (cancellation, `max_generations`, stall, deadline) are decided
//! boundary by boundary, in order, by the member that completes the last island of a
//! boundary. An island may step one epoch beyond the epoch that the last decided boundary
//! allows (speculation); when a boundary decides to stop, the speculative epochs are
//! discarded: each island keeps, per boundary, its best individual (copied when it changed),
//! its evaluation count and its history, so the result is the state at that boundary.
//! Outboxes are double-buffered by epoch parity: the gate keeps every island within two
//! epochs of the last boundary all completed, so a slot is rewritten only after it was read.
//!
//! Cancellation and the deadline stop new epochs from starting; the run then ends at the last
//! boundary that every island completed, or at the boundary just reported when the flag is
//! found set right after a progress report (as the epoch loop tests it after the report). The
//! progress callback runs on the calling thread only (member 0, between its actions), for
//! boundary 0 and every decided boundary in order.

use super::island::{fill_outbox, GaResult, Island, Progress, Termination};
use super::params::GaParams;
use super::profile;
use super::steady::Individual;
use super::team::{spin_until, OnUnwind, Team};
use super::Problem;
use pumaga_core::{Error, Result};
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::Instant;

/// Epochs an island may step beyond the one the last decided boundary allows.
const AHEAD: u64 = 1;

/// The progress callback of a run.
pub(super) type ProgressSink<'f> = Option<&'f mut dyn FnMut(&Progress)>;

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// What an island does next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Action {
    Init,
    /// Step epoch e and fill the outbox of e.
    Step(u64),
    /// Receive the outbox of e of the previous island.
    Receive(u64),
}

impl Action {
    /// Priority: lowest epoch first, a step before a receive of the same epoch.
    fn key(self) -> (u64, u8) {
        match self {
            Action::Init => (0, 0),
            Action::Step(e) => (e, 1),
            Action::Receive(e) => (e, 2),
        }
    }
}

enum Outcome {
    Done,
    /// Initialisation failed (the error is kept in the lane).
    Failed,
    /// An epoch stopped before its end: cancelled, past the deadline, or beyond a decided
    /// stop (`None`; speculative work thrown away).
    Interrupted(Option<Termination>),
}

/// One island with what it recorded at its boundaries.
struct Lane<P: Problem> {
    isl: Island<P>,
    /// (boundary, best individual after receiving) whenever the best changed; entries
    /// superseded at or before the last reported boundary are recycled into `free`.
    snaps: VecDeque<(u64, Individual<P::Genome>)>,
    free: Vec<Individual<P::Genome>>,
    /// `best_changes` at the last snapshot.
    seen: u64,
    /// Evaluations at the last recorded boundary.
    evals: u64,
    error: Option<Error>,
}

impl<P: Problem> Lane<P> {
    /// Records boundary `b`: a copy of the best if it changed; drops what no end boundary
    /// can need (the run never ends before `reported`).
    fn record(&mut self, b: u64, reported: u64) {
        let ga = &self.isl.ga;
        self.evals = ga.evaluations();
        if self.snaps.is_empty() || ga.best_changes() != self.seen {
            let best = &ga.population()[0];
            let ind = match self.free.pop() {
                Some(mut ind) => {
                    ind.clone_from(best);
                    ind
                }
                None => best.clone(),
            };
            self.snaps.push_back((b, ind));
            self.seen = ga.best_changes();
        }
        while self.snaps.len() >= 2 && self.snaps[1].0 <= reported {
            if let Some((_, ind)) = self.snaps.pop_front() {
                self.free.push(ind);
            }
        }
    }

    /// The best individual at boundary `b` (recorded, not pruned).
    fn best_at(&self, b: u64) -> &Individual<P::Genome> {
        let j = self.snaps.partition_point(|s| s.0 <= b);
        &self.snaps[j.checked_sub(1).expect("boundary recorded")].1
    }
}

/// The scheduler's view of an island.
#[derive(Debug, Clone, Copy, Default)]
struct LaneState {
    inited: bool,
    busy: bool,
    /// No further action (initialisation failed or an epoch was interrupted).
    dead: bool,
    /// Epochs stepped (the outbox of epoch `stepped` is filled).
    stepped: u64,
    /// Last boundary completed (valid once `inited`).
    complete: u64,
}

struct Sched {
    lanes: Vec<LaneState>,
    running: usize,
    /// Boundaries decided: `0..decided`, all to continue except a stop boundary.
    decided: u64,
    stop: Option<(u64, Termination)>,
    /// Cancellation or deadline seen before a generation: no epoch starts any more.
    halt: Option<Termination>,
    /// The progress callback of this boundary was followed by a set cancellation flag.
    cap: Option<u64>,
    /// An initialisation failed.
    failed: bool,
    finished: bool,
    /// The stall test's state after the last decided boundary.
    best_so_far: f64,
    last_improvement: u64,
    /// Per generation, the lowest best objective published so far by the islands.
    gen_min: Vec<f64>,
    /// `bnd_best[b·k + i]`: island i's best objective at boundary b (after receiving).
    bnd_best: Vec<f64>,
    /// Evaluations of all islands at boundary b.
    bnd_evals: Vec<u64>,
}

enum Claim {
    Task(usize, Action),
    Wait,
    Finished,
}

/// An island's best individuals of one epoch, waiting for the next island.
type Outbox<G> = Mutex<Vec<Individual<G>>>;

struct Pipeline<'r, P: Problem> {
    problem: &'r P,
    prm: GaParams,
    k: usize,
    /// Migrants are exchanged (at least 2 islands and `migration_count > 0`).
    migrate: bool,
    /// Epochs of a run to `max_generations`.
    epochs: u64,
    lanes: Vec<Mutex<Lane<P>>>,
    /// Per island, its outboxes of the even and the odd epochs.
    outbox: Vec<[Outbox<P::Genome>; 2]>,
    sched: Mutex<Sched>,
    /// Bumped after every change of `sched` that a waiting member may wait for.
    version: AtomicU64,
    /// `Sched::decided`, for member 0's reports without the lock.
    decided: AtomicU64,
    /// The last boundary reported (no end boundary lies before it).
    reported: AtomicU64,
    /// The decided stop boundary (`u64::MAX`: none): epochs beyond it are abandoned.
    stop_at: AtomicU64,
    /// A task panicked: every member leaves.
    abort: AtomicBool,
    cancel: Option<&'r AtomicBool>,
    deadline: Option<Instant>,
    prof: bool,
    times: Mutex<Vec<profile::TaskTime>>,
}

/// Member 0's progress reports.
struct Reporter<'f> {
    f: ProgressSink<'f>,
    next: u64,
    island_best: Vec<f64>,
    start: Instant,
}

impl<P: Problem> Pipeline<'_, P> {
    /// Last generation of epoch `e` (epoch 0: the initial population).
    fn end(&self, e: u64) -> u64 {
        e.saturating_mul(self.prm.migration_interval)
            .min(self.prm.max_generations)
    }

    fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }

    fn past_deadline(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    fn bump(&self) {
        self.version.fetch_add(1, Ordering::SeqCst);
    }

    /// Island `i`'s next action if it can start now.
    fn ready(&self, s: &Sched, i: usize) -> Option<Action> {
        let l = &s.lanes[i];
        if l.busy || l.dead {
            return None;
        }
        if !l.inited {
            return Some(Action::Init);
        }
        if s.failed {
            return None;
        }
        let within_stop = |e: u64| !matches!(s.stop, Some((g, _)) if e > g);
        if l.stepped > l.complete {
            let e = l.stepped;
            let prev = &s.lanes[(i + self.k - 1) % self.k];
            return (within_stop(e) && prev.inited && prev.stepped >= e)
                .then_some(Action::Receive(e));
        }
        let e = l.complete + 1;
        let next = &s.lanes[(i + 1) % self.k];
        let ok = s.halt.is_none()
            && e <= self.epochs
            && within_stop(e)
            && e <= s.decided + AHEAD
            // The outbox slot of e held e − 2: the next island must have received it.
            && (!self.migrate || e < 3 || (next.inited && next.complete >= e - 2));
        ok.then_some(Action::Step(e))
    }

    /// Claims the most urgent ready action (on ties island `prefer`'s, then the lowest
    /// island), or tells the member to wait, or ends the run when nothing is ready or running.
    fn claim(&self, s: &mut Sched, prefer: Option<usize>) -> Claim {
        if s.finished {
            return Claim::Finished;
        }
        let mut best: Option<(usize, Action)> = None;
        for i in 0..self.k {
            if let Some(a) = self.ready(s, i) {
                let better = match best {
                    None => true,
                    Some((j, b)) => {
                        a.key() < b.key() || (a.key() == b.key() && prefer == Some(i) && j != i)
                    }
                };
                if better {
                    best = Some((i, a));
                }
            }
        }
        match best {
            Some((i, a)) => {
                s.lanes[i].busy = true;
                s.running += 1;
                Claim::Task(i, a)
            }
            None if s.running == 0 => {
                debug_assert!(s.stop.is_some() || s.halt.is_some() || s.failed);
                s.finished = true;
                self.bump();
                Claim::Finished
            }
            None => Claim::Wait,
        }
    }

    /// Publishes island `i`'s boundary `b` to the scheduler.
    fn publish(&self, s: &mut Sched, i: usize, lane: &Lane<P>, b: u64) {
        let h = &lane.isl.history;
        let (g1, g2) = if b == 0 {
            (0, 0)
        } else {
            (self.end(b - 1) + 1, self.end(b))
        };
        let (g1, g2) = (g1 as usize, g2 as usize);
        if s.gen_min.len() <= g2 {
            s.gen_min.resize(g2 + 1, f64::INFINITY);
        }
        for (m, &x) in s.gen_min[g1..=g2].iter_mut().zip(&h[g1..=g2]) {
            *m = m.min(x);
        }
        let slot = b as usize * self.k + i;
        if s.bnd_best.len() <= slot {
            s.bnd_best.resize((b as usize + 1) * self.k, f64::INFINITY);
        }
        s.bnd_best[slot] = h[g2];
        if s.bnd_evals.len() <= b as usize {
            s.bnd_evals.resize(b as usize + 1, 0);
        }
        s.bnd_evals[b as usize] += lane.evals;
    }

    /// Decides every boundary that all islands completed, in order (the epoch loop's tests).
    fn decide(&self, s: &mut Sched) {
        while s.stop.is_none() && s.lanes.iter().all(|l| l.inited && l.complete >= s.decided) {
            let b = s.decided;
            let tol = self.prm.stall_tolerance;
            if b == 0 {
                s.best_so_far = s.bnd_best[..self.k]
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                s.last_improvement = 0;
            } else {
                for g in self.end(b - 1) + 1..=self.end(b) {
                    let m = s.gen_min[g as usize];
                    if m < s.best_so_far - tol {
                        s.best_so_far = m;
                        s.last_improvement = g;
                    }
                }
            }
            let g = self.end(b);
            let stop = if self.cancelled() {
                Some(Termination::Cancelled)
            } else if g >= self.prm.max_generations {
                Some(Termination::MaxGenerations)
            } else if self
                .prm
                .stall_generations
                .is_some_and(|st| g - s.last_improvement >= st)
            {
                Some(Termination::Stalled)
            } else if self.past_deadline() {
                Some(Termination::TimeBudget)
            } else {
                None
            };
            s.decided += 1;
            if let Some(t) = stop {
                s.stop = Some((b, t));
                self.stop_at.store(b, Ordering::SeqCst);
            }
        }
        self.decided.store(s.decided, Ordering::SeqCst);
    }

    /// Why island work must stop before a generation of epoch `e` (`Some(None)`: beyond a
    /// decided stop, or a member panicked).
    fn interrupted(&self, e: u64) -> Option<Option<Termination>> {
        if self.abort.load(Ordering::Relaxed) || e > self.stop_at.load(Ordering::Relaxed) {
            Some(None)
        } else if self.cancelled() {
            Some(Some(Termination::Cancelled))
        } else if self.past_deadline() {
            Some(Some(Termination::TimeBudget))
        } else {
            None
        }
    }

    fn run_action(&self, i: usize, lane: &mut Lane<P>, a: Action) -> Outcome {
        let reported = self.reported.load(Ordering::SeqCst);
        match a {
            Action::Init => {
                let isl = &mut lane.isl;
                match isl
                    .ga
                    .initialise(self.problem, &mut isl.ws, &self.prm, &mut isl.rng)
                {
                    Ok(()) => {
                        let best = isl.ga.best().map_or(f64::INFINITY, |b| b.objective);
                        isl.history.push(best);
                        lane.record(0, reported);
                        Outcome::Done
                    }
                    Err(e) => {
                        lane.error = Some(e);
                        Outcome::Failed
                    }
                }
            }
            Action::Step(e) => {
                let isl = &mut lane.isl;
                for _ in self.end(e - 1)..self.end(e) {
                    if let Some(why) = self.interrupted(e) {
                        return Outcome::Interrupted(why);
                    }
                    isl.ga.step(self.problem, &mut isl.ws, &mut isl.rng);
                    isl.history.push(isl.ga.population()[0].objective);
                }
                if self.migrate {
                    let mut out = lock(&self.outbox[i][(e % 2) as usize]);
                    fill_outbox(&mut out, isl.ga.population(), self.prm.migration_count);
                    lane.evals = isl.ga.evaluations();
                } else {
                    lane.record(e, reported);
                }
                Outcome::Done
            }
            Action::Receive(e) => {
                let from = (i + self.k - 1) % self.k;
                let isl = &mut lane.isl;
                isl.ga
                    .receive(self.problem, &lock(&self.outbox[from][(e % 2) as usize]));
                let best = isl.ga.population()[0].objective;
                if let Some(last) = isl.history.last_mut() {
                    *last = best;
                }
                lane.record(e, reported);
                Outcome::Done
            }
        }
    }

    /// Books the end of island `i`'s action `a` and claims the member's next action.
    fn complete(&self, i: usize, lane: &Lane<P>, a: Action, outcome: Outcome) -> Claim {
        let mut s = lock(&self.sched);
        s.running -= 1;
        s.lanes[i].busy = false;
        match (a, outcome) {
            (Action::Init, Outcome::Done) => {
                s.lanes[i].inited = true;
                self.publish(&mut s, i, lane, 0);
            }
            (Action::Step(e), Outcome::Done) => {
                s.lanes[i].stepped = e;
                if !self.migrate {
                    s.lanes[i].complete = e;
                    self.publish(&mut s, i, lane, e);
                }
            }
            (Action::Receive(e), Outcome::Done) => {
                s.lanes[i].complete = e;
                self.publish(&mut s, i, lane, e);
            }
            (_, Outcome::Failed) => {
                s.lanes[i].dead = true;
                s.failed = true;
            }
            (_, Outcome::Interrupted(why)) => {
                s.lanes[i].dead = true;
                if let Some(t) = why {
                    s.halt.get_or_insert(t);
                }
            }
        }
        self.decide(&mut s);
        let c = self.claim(&mut s, Some(i));
        drop(s);
        self.bump();
        c
    }

    /// A member's loop: claims and runs actions until the run is over; `idle` runs between
    /// actions and while waiting (member 0's reports).
    fn work(&self, member: usize, mut idle: impl FnMut(&Self)) {
        // A member that unwinds stops the others waiting for its island.
        let _guard = OnUnwind(|| {
            self.abort.store(true, Ordering::SeqCst);
            self.version.fetch_add(1, Ordering::SeqCst);
        });
        let mut times = Vec::new();
        let mut next = None;
        loop {
            idle(self);
            if self.abort.load(Ordering::SeqCst) {
                return;
            }
            // Read before a claim under the lock, so that no change after the claim is missed
            // (a `Wait` from `complete` is therefore claimed again).
            let seen = self.version.load(Ordering::SeqCst);
            let claim = match next.take() {
                Some(c @ (Claim::Task(..) | Claim::Finished)) => c,
                _ => self.claim(&mut lock(&self.sched), None),
            };
            match claim {
                Claim::Task(i, a) => {
                    let t = if self.prof {
                        profile::thread_cpu()
                    } else {
                        0.0
                    };
                    let mut lane = lock(&self.lanes[i]);
                    let outcome = self.run_action(i, &mut lane, a);
                    next = Some(self.complete(i, &lane, a, outcome));
                    drop(lane);
                    if self.prof {
                        times.push((member, profile::thread_cpu() - t));
                    }
                }
                Claim::Wait => spin_until(|| {
                    let changed = self.version.load(Ordering::SeqCst) != seen
                        || self.abort.load(Ordering::Relaxed);
                    if !changed {
                        idle(self);
                    }
                    changed
                }),
                Claim::Finished => break,
            }
        }
        idle(self);
        if self.prof {
            lock(&self.times).extend(times);
        }
    }
}

impl Reporter<'_> {
    /// Reports every decided boundary not reported yet, in order; a cancellation flag found
    /// set after a report ends the run at that boundary.
    fn report<P: Problem>(&mut self, pl: &Pipeline<P>) {
        let k = pl.k;
        while self.next < pl.decided.load(Ordering::SeqCst) {
            let b = self.next;
            let evaluations = {
                let s = lock(&pl.sched);
                if s.cap.is_some() {
                    return;
                }
                let at = b as usize * k;
                self.island_best.copy_from_slice(&s.bnd_best[at..at + k]);
                s.bnd_evals[b as usize]
            };
            self.next += 1;
            if let Some(f) = self.f.as_mut() {
                f(&Progress {
                    generation: pl.end(b),
                    island_best: &self.island_best,
                    best: self
                        .island_best
                        .iter()
                        .copied()
                        .fold(f64::INFINITY, f64::min),
                    elapsed: self.start.elapsed(),
                    evaluations,
                });
                pl.reported.store(b, Ordering::SeqCst);
                if pl.cancelled() {
                    let mut s = lock(&pl.sched);
                    s.cap = Some(b);
                    s.halt.get_or_insert(Termination::Cancelled);
                    drop(s);
                    pl.bump();
                    return;
                }
            } else {
                pl.reported.store(b, Ordering::SeqCst);
            }
        }
    }
}

/// Runs the island GA with `params` and `seed` on the members of `team` (the calling thread is
/// member 0 and the only one to call `progress`). `start` is the run's start; `deadline` the
/// earlier of the time budget's end and the caller's deadline.
#[allow(clippy::too_many_arguments)]
pub(super) fn run<P: Problem>(
    team: &Team,
    problem: &P,
    params: &GaParams,
    seed: u64,
    cancel: Option<&AtomicBool>,
    deadline: Option<Instant>,
    progress: ProgressSink<'_>,
    start: Instant,
) -> Result<GaResult<P::Genome>> {
    params.validate()?;
    let k = params.islands;
    let lanes = (0..k)
        .map(|i| {
            Mutex::new(Lane {
                isl: Island::new(problem, params, seed, i),
                snaps: VecDeque::with_capacity(4),
                free: Vec::new(),
                seen: 0,
                evals: 0,
                error: None,
            })
        })
        .collect();
    let bounds = params.max_generations.min(1 << 16) as usize + 1;
    let pl = Pipeline {
        problem,
        prm: *params,
        k,
        migrate: k >= 2 && params.migration_count > 0,
        epochs: params.max_generations.div_ceil(params.migration_interval),
        lanes,
        outbox: (0..k)
            .map(|_| [Mutex::new(Vec::new()), Mutex::new(Vec::new())])
            .collect(),
        sched: Mutex::new(Sched {
            lanes: vec![LaneState::default(); k],
            running: 0,
            decided: 0,
            stop: None,
            halt: None,
            cap: None,
            failed: false,
            finished: false,
            best_so_far: f64::INFINITY,
            last_improvement: 0,
            gen_min: Vec::with_capacity(bounds),
            bnd_best: Vec::with_capacity(bounds.min(1 << 10) * k),
            bnd_evals: Vec::with_capacity(bounds.min(1 << 10)),
        }),
        version: AtomicU64::new(0),
        decided: AtomicU64::new(0),
        reported: AtomicU64::new(0),
        stop_at: AtomicU64::new(u64::MAX),
        abort: AtomicBool::new(false),
        cancel,
        deadline,
        prof: profile::enabled(),
        times: Mutex::new(Vec::new()),
    };
    let mut reporter = Reporter {
        f: progress,
        next: 0,
        island_best: vec![f64::INFINITY; k],
        start,
    };
    let wall = Instant::now();
    let helpers = team.members() - 1;
    team.run_beside(helpers, &|_, member| pl.work(member, |_| {}), || {
        pl.work(0, |pl| reporter.report(pl))
    });
    if pl.prof {
        let times = std::mem::take(&mut *lock(&pl.times));
        profile::region("ga: islands", wall.elapsed().as_secs_f64(), &times);
    }
    let s = pl.sched.into_inner().unwrap_or_else(|e| e.into_inner());
    let mut lanes: Vec<Lane<P>> = pl
        .lanes
        .into_iter()
        .map(|l| l.into_inner().unwrap_or_else(|e| e.into_inner()))
        .collect();
    for (i, lane) in lanes.iter_mut().enumerate() {
        match lane.error.take() {
            None => {}
            Some(Error::NoConvergence { reason }) => {
                return Err(Error::NoConvergence {
                    reason: format!("island {i}: {reason}"),
                })
            }
            Some(e) => return Err(e),
        }
    }
    let (b, termination) = match (s.cap, s.stop) {
        (Some(c), _) => (c, Termination::Cancelled),
        (None, Some(stop)) => stop,
        (None, None) => (
            s.decided.checked_sub(1).expect("boundary 0 decided"),
            s.halt.unwrap_or(Termination::Cancelled),
        ),
    };
    let generations = b
        .saturating_mul(params.migration_interval)
        .min(params.max_generations);
    let history = (0..=generations as usize)
        .map(|g| lanes.iter().map(|l| l.isl.history[g]).collect())
        .collect();
    let island_best: Vec<Individual<P::Genome>> =
        lanes.iter().map(|l| l.best_at(b).clone()).collect();
    let mut best = 0;
    for (i, ind) in island_best.iter().enumerate() {
        if ind.objective < island_best[best].objective {
            best = i;
        }
    }
    Ok(GaResult {
        best: island_best[best].genome.clone(),
        best_objective: island_best[best].objective,
        best_island: best,
        island_best,
        history,
        generations,
        termination,
        evaluations: s.bnd_evals[b as usize],
        elapsed: start.elapsed(),
    })
}
