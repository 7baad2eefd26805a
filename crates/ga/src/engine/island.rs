//! Island model with stepping-stone migration (GAlib `GADemeGA`, thesis §3.2, §3.4.2) and the
//! run driver (termination, cancellation, progress): epochs in which all islands step in
//! parallel (rayon), then migration and the termination tests on the calling thread.

use super::params::GaParams;
use super::steady::{Individual, SteadyState};
use super::{GaProblem, GaRng};
use pumaga_core::{Error, Result};
use rand::SeedableRng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

struct Island<P: GaProblem> {
    ga: SteadyState<P::Genome>,
    ws: P::Scratch,
    rng: GaRng,
    /// Best objective after initialisation (entry 0) and after each generation.
    history: Vec<f64>,
}

impl<P: GaProblem> Island<P> {
    /// Island `i` of a run with `seed`: its scratch and its random stream
    /// `ChaCha8Rng::seed_from_u64(seed)` with `set_stream(i)`.
    fn new(problem: &P, params: &GaParams, seed: u64, i: usize) -> Self {
        let mut rng = GaRng::seed_from_u64(seed);
        rng.set_stream(i as u64);
        Island {
            ga: SteadyState::new(),
            ws: problem.scratch(),
            rng,
            history: Vec::with_capacity(params.max_generations.min(1 << 16) as usize + 1),
        }
    }
}

/// Copies the best `n` of `pop` into `out`, reusing its individuals' storage.
fn fill_outbox<G: Clone>(out: &mut Vec<Individual<G>>, pop: &[Individual<G>], n: usize) {
    let n = n.min(pop.len());
    out.truncate(n);
    for (j, m) in pop[..n].iter().enumerate() {
        if j < out.len() {
            out[j].clone_from(m);
        } else {
            out.push(m.clone());
        }
    }
}

/// Several steady-state populations ("islands", GAlib demes) of one problem. Each island has
/// its own scratch and its own random stream `ChaCha8Rng::seed_from_u64(seed)` with
/// `set_stream(island index)`, so islands evolve independently and in parallel (rayon) and
/// the result does not depend on the thread count. [`IslandModel::migrate`] then copies each
/// island's best `migration_count` individuals over the worst of the next island in the ring
/// (island i receives from island i − 1, island 0 from the last), in a fixed order.
pub struct IslandModel<'p, P: GaProblem> {
    problem: &'p P,
    params: GaParams,
    islands: Vec<Island<P>>,
    outbox: Vec<Vec<Individual<P::Genome>>>,
    generation: u64,
}

impl<'p, P: GaProblem> IslandModel<'p, P> {
    /// Validates `params`, creates one scratch per island (in island order) and initialises
    /// the populations in parallel. Fails if an island cannot create any individual.
    pub fn new(problem: &'p P, params: &GaParams, seed: u64) -> Result<Self> {
        Self::new_until(problem, params, seed, &|_| false)
    }

    /// As [`IslandModel::new`]; `stop(created)` ends an island's creations early
    /// ([`SteadyState::initialise_until`]); an island stopped before its first individual
    /// starts from the best individual of the others. Errors also: memory for the islands
    /// cannot be allocated.
    pub fn new_until(
        problem: &'p P,
        params: &GaParams,
        seed: u64,
        stop: &(dyn Fn(usize) -> bool + Sync),
    ) -> Result<Self> {
        params.validate()?;
        let mut islands: Vec<Island<P>> = Vec::new();
        islands.try_reserve(params.islands).map_err(|e| {
            Error::invalid(
                "islands",
                params.islands,
                format!("memory for the islands cannot be allocated: {e}"),
            )
        })?;
        islands.extend((0..params.islands).map(|i| Island::new(problem, params, seed, i)));
        let outcomes: Vec<Result<()>> = islands
            .par_iter_mut()
            .map(|isl| {
                isl.ga
                    .initialise_until(problem, &mut isl.ws, params, &mut isl.rng, stop)
            })
            .collect();
        // Islands stopped before they created anything (they started after the others had
        // used the time) take the best of the others, when there is one.
        let donor = islands
            .iter()
            .filter_map(|isl| isl.ga.best())
            .reduce(|a, b| if b.objective < a.objective { b } else { a })
            .cloned();
        let stopped = stop(0);
        for (i, outcome) in outcomes.into_iter().enumerate() {
            match (outcome, &donor) {
                (Ok(()), _) => {}
                (Err(Error::NoConvergence { .. }), Some(best)) if stopped => {
                    islands[i].ga.adopt(params, best.clone());
                }
                (Err(Error::NoConvergence { reason }), _) => {
                    return Err(Error::NoConvergence {
                        reason: format!("island {i}: {reason}"),
                    })
                }
                (Err(e), _) => return Err(e),
            }
        }
        for isl in &mut islands {
            let best = isl.ga.best().map_or(f64::INFINITY, |b| b.objective);
            isl.history.push(best);
        }
        Ok(IslandModel {
            problem,
            params: *params,
            outbox: (0..params.islands).map(|_| Vec::new()).collect(),
            islands,
            generation: 0,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &GaParams {
        &self.params
    }

    /// Number of islands.
    pub fn num_islands(&self) -> usize {
        self.islands.len()
    }

    /// Island `i`'s population (panics if `i` is out of range).
    pub fn island(&self, i: usize) -> &SteadyState<P::Genome> {
        &self.islands[i].ga
    }

    /// Generations completed by every island.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Calls of `GaProblem::evaluate` over all islands.
    pub fn evaluations(&self) -> u64 {
        self.islands.iter().map(|i| i.ga.evaluations()).sum()
    }

    /// The master record: the overall best individual and its island (lowest index on ties).
    pub fn best(&self) -> (usize, &Individual<P::Genome>) {
        let mut best = 0;
        for (i, isl) in self.islands.iter().enumerate() {
            if isl.ga.population()[0].objective < self.islands[best].ga.population()[0].objective {
                best = i;
            }
        }
        (best, &self.islands[best].ga.population()[0])
    }

    /// Best objective of island `i` after initialisation (entry 0) and after every completed
    /// generation (after migration at the end of an epoch).
    pub fn island_history(&self, i: usize) -> &[f64] {
        let h = &self.islands[i].history;
        &h[..(self.generation as usize + 1).min(h.len())]
    }

    /// Evolves every island `generations` generations in parallel. `cancel` is checked before
    /// each generation; returns the number of generations completed by every island.
    pub fn evolve(&mut self, generations: u64, cancel: Option<&AtomicBool>) -> u64 {
        self.evolve_until(generations, cancel, None)
    }

    /// As [`IslandModel::evolve`], and no island starts a generation after `deadline`.
    pub fn evolve_until(
        &mut self,
        generations: u64,
        cancel: Option<&AtomicBool>,
        deadline: Option<Instant>,
    ) -> u64 {
        let problem = self.problem;
        self.islands.par_iter_mut().for_each(|isl| {
            for _ in 0..generations {
                if cancel.is_some_and(|c| c.load(Ordering::Relaxed))
                    || deadline.is_some_and(|d| Instant::now() >= d)
                {
                    break;
                }
                isl.ga.step(problem, &mut isl.ws, &mut isl.rng);
                isl.history.push(isl.ga.population()[0].objective);
            }
        });
        let done = self
            .islands
            .iter()
            .map(|i| i.ga.generation())
            .min()
            .unwrap_or(0)
            - self.generation;
        self.generation += done;
        done
    }

    /// Stepping-stone migration: every island sends copies of its best `migration_count`
    /// individuals to the next island of the ring, where they replace the worst. All
    /// migrants are taken before any island receives. Nothing happens with one island.
    pub fn migrate(&mut self) {
        let k = self.islands.len();
        let n = self.params.migration_count;
        if k < 2 || n == 0 {
            return;
        }
        for (isl, out) in self.islands.iter().zip(self.outbox.iter_mut()) {
            fill_outbox(out, isl.ga.population(), n);
        }
        for i in 0..k {
            let from = (i + k - 1) % k;
            let isl = &mut self.islands[i];
            isl.ga.receive(self.problem, &self.outbox[from]);
            let best = isl.ga.population()[0].objective;
            if let Some(last) = isl.history.last_mut() {
                *last = best;
            }
        }
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// `max_generations` were run.
    MaxGenerations,
    /// The overall best did not improve for `stall_generations` generations.
    Stalled,
    /// The deadline passed.
    TimeBudget,
    /// The cancellation flag was set.
    Cancelled,
}

/// State reported to the progress callback after initialisation and after every epoch.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    /// Generations completed.
    pub generation: u64,
    /// Best objective of each island.
    pub island_best: &'a [f64],
    /// Overall best objective.
    pub best: f64,
    /// Time since the run started.
    pub elapsed: Duration,
    /// Calls of `GaProblem::evaluate` so far.
    pub evaluations: u64,
}

/// Result of a GA run.
#[derive(Debug, Clone, PartialEq)]
pub struct GaResult<G> {
    /// Best genome found (the master record's overall best).
    pub best: G,
    /// Its objective (`+∞` if no feasible individual was found).
    pub best_objective: f64,
    /// Island holding the best.
    pub best_island: usize,
    /// Best individual of each island.
    pub island_best: Vec<Individual<G>>,
    /// `history[g][i]`: best objective of island i after generation g (g = 0: initial
    /// population); convergence plots as the thesis' Graph 3.8.
    pub history: Vec<Vec<f64>>,
    /// Generations run.
    pub generations: u64,
    /// Why the run ended.
    pub termination: Termination,
    /// Calls of `GaProblem::evaluate`.
    pub evaluations: u64,
    /// Wall-clock time of the run.
    pub elapsed: Duration,
}

impl<G> GaResult<G> {
    /// True when the best individual is feasible (finite objective).
    pub fn is_feasible(&self) -> bool {
        self.best_objective.is_finite()
    }
}

/// Runs the island GA with `params` and `seed` (no cancellation, no progress reports).
pub fn run<P: GaProblem>(problem: &P, params: &GaParams, seed: u64) -> Result<GaResult<P::Genome>> {
    IslandGa::new(problem, *params).seed(seed).run()
}

type ProgressFn<'a> = Box<dyn FnMut(&Progress) + 'a>;

/// Driver of an island-model run (§3.2): epochs of `migration_interval` generations on an
/// [`IslandModel`] (all islands in parallel), then migration, then the termination tests (in
/// this order: cancellation, `max_generations`, stall, time budget) and the progress
/// callback, on the calling thread. An epoch cut short by cancellation or the deadline is
/// discarded: the run ends at the last epoch boundary every island completed.
pub struct IslandGa<'a, P: GaProblem> {
    problem: &'a P,
    params: GaParams,
    seed: u64,
    cancel: Option<Arc<AtomicBool>>,
    progress: Option<ProgressFn<'a>>,
    deadline: Option<Instant>,
    creation_deadline: bool,
    creation_until: Option<Instant>,
}

impl<'a, P: GaProblem> IslandGa<'a, P> {
    /// A run of `problem` with `params` and seed 0.
    pub fn new(problem: &'a P, params: GaParams) -> Self {
        IslandGa {
            problem,
            params,
            seed: 0,
            cancel: None,
            progress: None,
            deadline: None,
            creation_deadline: false,
            creation_until: None,
        }
    }

    /// A wall-clock deadline: no generation starts after it and the run ends with
    /// [`Termination::TimeBudget`] at the last epoch boundary that every island completed.
    /// The initial population's creations also stop at the deadline (the empty slots are
    /// filled with copies): with `creation = true` at once (a run that then has no individual
    /// fails with [`Error::NoConvergence`], as when no individual can be created), with
    /// `false` once every island has one individual (cheap problems whose initial best is a
    /// usable answer).
    pub fn deadline(mut self, at: Instant, creation: bool) -> Self {
        self.deadline = Some(at);
        self.creation_deadline = creation;
        self
    }

    /// A deadline for the creations of the initial population only (the earlier one holds
    /// when set twice): past it, creations stop at once, and a run with no individual fails
    /// with [`Error::NoConvergence`].
    pub fn creation_deadline(mut self, at: Instant) -> Self {
        self.creation_until = Some(self.creation_until.map_or(at, |d| d.min(at)));
        self
    }

    /// Sets the seed from which every island's random stream is derived.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// A flag that stops the run when set (checked before every creation of the initial
    /// population, as the deadline is, before every generation of every island, at every
    /// epoch boundary and after every progress report). The run then ends at the last
    /// epoch boundary every island completed, or at the boundary just reported.
    pub fn cancel_flag(mut self, flag: Arc<AtomicBool>) -> Self {
        self.cancel = Some(flag);
        self
    }

    /// A callback run on the calling thread after initialisation and after every epoch.
    pub fn on_progress(mut self, f: impl FnMut(&Progress) + 'a) -> Self {
        self.progress = Some(Box::new(f));
        self
    }

    /// Runs to termination. Errors: invalid parameters, or an island that cannot create any
    /// individual (also when cancellation, or a creation deadline, stops the creations before
    /// any).
    pub fn run(mut self) -> Result<GaResult<P::Genome>> {
        self.run_inner()
    }

    fn run_inner(&mut self) -> Result<GaResult<P::Genome>> {
        let start = Instant::now();
        let prm = self.params;
        let deadline = self.deadline;
        let cancel = self.cancel.clone();
        let cancelled = || cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));
        // Cancellation and the deadline stop the creations; without a creation deadline an
        // island keeps at least one individual.
        let keep = usize::from(!self.creation_deadline);
        let until = self.creation_until;
        let stop = |created: usize| {
            let now = Instant::now;
            (created >= keep && (cancelled() || deadline.is_some_and(|d| now() >= d)))
                || until.is_some_and(|u| now() >= u)
        };
        let mut model = IslandModel::new_until(self.problem, &prm, self.seed, &stop)?;
        let k = model.num_islands();
        let mut boundary = Boundary::new(&model);
        let mut island_best = vec![f64::INFINITY; k];
        let mut best_so_far = model.best().1.objective;
        let mut last_improvement = 0u64;
        let mut report = |model: &IslandModel<P>, island_best: &mut Vec<f64>| {
            if let Some(f) = self.progress.as_mut() {
                for (i, b) in island_best.iter_mut().enumerate() {
                    *b = model.island(i).population()[0].objective;
                }
                f(&Progress {
                    generation: model.generation(),
                    island_best,
                    best: model.best().1.objective,
                    elapsed: start.elapsed(),
                    evaluations: model.evaluations(),
                });
            }
        };
        report(&model, &mut island_best);
        let termination = loop {
            let g = model.generation();
            if cancelled() {
                break Termination::Cancelled;
            }
            if g >= prm.max_generations {
                break Termination::MaxGenerations;
            }
            if prm
                .stall_generations
                .is_some_and(|s| g - last_improvement >= s)
            {
                break Termination::Stalled;
            }
            if deadline.is_some_and(|d| Instant::now() >= d) {
                break Termination::TimeBudget;
            }
            let epoch = prm.migration_interval.min(prm.max_generations - g);
            if model.evolve_until(epoch, cancel.as_deref(), deadline) < epoch {
                break if cancelled() {
                    Termination::Cancelled
                } else {
                    Termination::TimeBudget
                };
            }
            model.migrate();
            boundary.record(&model);
            for gen in g + 1..=model.generation() {
                let b = (0..k)
                    .map(|i| model.island_history(i)[gen as usize])
                    .fold(f64::INFINITY, f64::min);
                if b < best_so_far - prm.stall_tolerance {
                    best_so_far = b;
                    last_improvement = gen;
                }
            }
            report(&model, &mut island_best);
        };
        let generations = boundary.generation;
        let history = (0..=generations as usize)
            .map(|g| (0..k).map(|i| model.island_history(i)[g]).collect())
            .collect();
        let island_best: Vec<Individual<P::Genome>> =
            boundary.best.into_iter().map(|(_, b)| b).collect();
        let mut best = 0;
        for (i, b) in island_best.iter().enumerate() {
            if b.objective < island_best[best].objective {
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
            evaluations: boundary.evaluations,
            elapsed: start.elapsed(),
        })
    }
}

/// Each island's best individual and the evaluations at the last epoch boundary: the result
/// of the run, also when the epoch after it is cut short.
struct Boundary<G> {
    generation: u64,
    /// Per island, `best_changes` when its best was copied, and the copy.
    best: Vec<(u64, Individual<G>)>,
    evaluations: u64,
}

impl<G: Clone> Boundary<G> {
    fn new<P: GaProblem<Genome = G>>(model: &IslandModel<P>) -> Self {
        let best = model
            .islands
            .iter()
            .map(|isl| (isl.ga.best_changes(), isl.ga.population()[0].clone()))
            .collect();
        Boundary {
            generation: model.generation(),
            best,
            evaluations: model.evaluations(),
        }
    }

    /// The model's state now (a best is copied only when it may have changed).
    fn record<P: GaProblem<Genome = G>>(&mut self, model: &IslandModel<P>) {
        for ((seen, best), isl) in self.best.iter_mut().zip(&model.islands) {
            if isl.ga.best_changes() != *seen {
                *seen = isl.ga.best_changes();
                best.clone_from(&isl.ga.population()[0]);
            }
        }
        self.generation = model.generation();
        self.evaluations = model.evaluations();
    }
}
