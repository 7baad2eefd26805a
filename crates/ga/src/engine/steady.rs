//! Steady-state GA with overlapping populations (GAlib `GASteadyStateGA`, thesis §3.1.3).

use super::params::GaParams;
use super::select::{sanitize, Selector};
use super::{GaProblem, GaRng, Offspring};
use pumaga_core::{Error, Result};
use rand::Rng;

/// A genome with its objective (minimised; `+∞` = infeasible).
#[derive(Debug, PartialEq)]
pub struct Individual<G> {
    /// The chromosome.
    pub genome: G,
    /// Its objective value.
    pub objective: f64,
}

impl<G: Clone> Clone for Individual<G> {
    fn clone(&self) -> Self {
        Individual {
            genome: self.genome.clone(),
            objective: self.objective,
        }
    }

    /// Reuses the genome's storage.
    fn clone_from(&mut self, source: &Self) {
        self.genome.clone_from(&source.genome);
        self.objective = source.objective;
    }
}

/// Inserts `ind` into the population sorted best first, before any individual with an equal
/// objective (so that on ties the newest survives and the oldest is removed); returns its
/// position.
fn insert_sorted<G>(pop: &mut Vec<Individual<G>>, ind: Individual<G>) -> usize {
    let pos = pop.partition_point(|x| x.objective < ind.objective);
    pop.insert(pos, ind);
    pos
}

/// A recycled genome buffer (arbitrary content), or a clone of `template` if none is left.
fn take_any<G: Clone>(spare: &mut Vec<G>, template: &G) -> G {
    spare.pop().unwrap_or_else(|| template.clone())
}

/// A copy of `template`, reusing a recycled genome's storage when there is one.
fn take_copy<G: Clone>(spare: &mut Vec<G>, template: &G) -> G {
    match spare.pop() {
        Some(mut g) => {
            g.clone_from(template);
            g
        }
        None => template.clone(),
    }
}

/// One population evolved by a steady-state GA with overlapping populations: each
/// generation creates `replacement` offspring from roulette-wheel (or tournament) parents,
/// adds them to the population and removes the worst individuals of the enlarged
/// population, so the best is never lost (elitism) and an offspring enters only if it beats
/// the worst. Storage (population, offspring, recycled genomes, selector) is reused: after
/// the first generations a step allocates nothing beyond what the problem's operators do.
pub struct SteadyState<G> {
    params: GaParams,
    pop: Vec<Individual<G>>,
    kids: Vec<Individual<G>>,
    spare: Vec<G>,
    selector: Selector,
    evaluations: u64,
    generation: u64,
    /// Insertions at the front (the best was replaced): see [`SteadyState::best_changes`].
    best_changes: u64,
}

impl<G: Clone> Default for SteadyState<G> {
    fn default() -> Self {
        Self::new()
    }
}

impl<G: Clone> SteadyState<G> {
    /// An empty population; call [`SteadyState::initialise`] before [`SteadyState::step`].
    pub fn new() -> Self {
        let params = GaParams::default();
        SteadyState {
            params,
            pop: Vec::new(),
            kids: Vec::new(),
            spare: Vec::new(),
            selector: Selector::new(&params),
            evaluations: 0,
            generation: 0,
            best_changes: 0,
        }
    }

    /// The parameters given to the last [`SteadyState::initialise`].
    pub fn params(&self) -> &GaParams {
        &self.params
    }

    /// The population, sorted best (lowest objective) first.
    pub fn population(&self) -> &[Individual<G>] {
        &self.pop
    }

    /// The best individual (`None` before initialisation).
    pub fn best(&self) -> Option<&Individual<G>> {
        self.pop.first()
    }

    /// Calls of `GaProblem::evaluate` since the last initialisation.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Generations since the last initialisation.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// A counter that changes whenever the best individual may have been replaced (never
    /// reset), so that a copy of the best is only refreshed when it changes.
    pub(crate) fn best_changes(&self) -> u64 {
        self.best_changes
    }

    /// Inserts `ind` in order and counts an insertion at the front.
    fn insert(&mut self, ind: Individual<G>) {
        if insert_sorted(&mut self.pop, ind) == 0 {
            self.best_changes += 1;
        }
    }

    fn is_duplicate<P: GaProblem<Genome = G>>(&self, problem: &P, g: &G) -> bool {
        self.pop.iter().any(|m| problem.same(&m.genome, g))
            || self.kids.iter().any(|m| problem.same(&m.genome, g))
    }

    fn evaluate<P: GaProblem<Genome = G>>(
        &mut self,
        problem: &P,
        ws: &mut P::Scratch,
        g: &G,
    ) -> f64 {
        self.evaluations += 1;
        sanitize(problem.evaluate(ws, g))
    }

    /// Validates `params` and fills a new population by calling `GaProblem::create` at most
    /// `population_size × create_attempts` times (with `reject_duplicates`, duplicates count
    /// as failed attempts). If fewer than `population_size` individuals could be created,
    /// the remaining slots are filled with copies of the created ones; if none could be
    /// created the error is [`Error::NoConvergence`].
    pub fn initialise<P: GaProblem<Genome = G>>(
        &mut self,
        problem: &P,
        ws: &mut P::Scratch,
        params: &GaParams,
        rng: &mut GaRng,
    ) -> Result<()> {
        self.initialise_until(problem, ws, params, rng, &|_| false)
    }

    /// As [`SteadyState::initialise`]; `stop(created)`, asked before every creation, ends
    /// the creations early: the population then keeps only the individuals created (no
    /// copies fill the remaining slots: a run that stops its initialisation ends there).
    /// Errors also: memory for the population cannot be allocated.
    pub fn initialise_until<P: GaProblem<Genome = G>>(
        &mut self,
        problem: &P,
        ws: &mut P::Scratch,
        params: &GaParams,
        rng: &mut GaRng,
        stop: &dyn Fn(usize) -> bool,
    ) -> Result<()> {
        params.validate()?;
        self.params = *params;
        self.selector = Selector::new(params);
        self.evaluations = 0;
        self.generation = 0;
        for ind in self.pop.drain(..) {
            self.spare.push(ind.genome);
        }
        self.kids.clear();
        let n = params.population_size;
        let no_memory = |e: std::collections::TryReserveError| {
            Error::invalid(
                "population_size",
                n,
                format!("memory for the population cannot be allocated: {e}"),
            )
        };
        self.pop
            .try_reserve(n + params.replacement + 2)
            .map_err(no_memory)?;
        self.kids
            .try_reserve(params.replacement + 1)
            .map_err(no_memory)?;
        // Appended in creation order, sorted once at the end (the order `insert` gives).
        let max_attempts = n.saturating_mul(params.create_attempts);
        let mut attempts = 0usize;
        let mut stopped = false;
        while self.pop.len() < n && attempts < max_attempts {
            if stop(self.pop.len()) {
                stopped = true;
                break;
            }
            attempts += 1;
            let Some(g) = problem.create(ws, rng) else {
                continue;
            };
            if params.reject_duplicates && self.is_duplicate(problem, &g) {
                self.spare.push(g);
                continue;
            }
            let objective = self.evaluate(problem, ws, &g);
            self.pop.push(Individual {
                genome: g,
                objective,
            });
        }
        let created = self.pop.len();
        if created == 0 {
            return Err(Error::NoConvergence {
                reason: format!(
                    "genetic algorithm: GaProblem::create produced no individual in {attempts} attempts"
                ),
            });
        }
        // `insert` puts an individual before the equal ones: the newest first on ties.
        self.pop.reverse();
        self.pop.sort_by(|a, b| {
            a.objective
                .partial_cmp(&b.objective)
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        // The missing slots: copies of the best, in front (where `insert` puts them).
        let missing = if stopped { 0 } else { n - created };
        let mut copies = Vec::new();
        copies.try_reserve(missing).map_err(no_memory)?;
        for _ in 0..missing {
            copies.push(Individual {
                genome: take_copy(&mut self.spare, &self.pop[0].genome),
                objective: self.pop[0].objective,
            });
        }
        self.pop.splice(0..0, copies);
        self.best_changes += 1;
        Ok(())
    }

    /// A population of the one individual `ind` (an island whose initialisation was stopped
    /// before it created any, given another island's best).
    pub(crate) fn adopt(&mut self, params: &GaParams, ind: Individual<G>) {
        self.params = *params;
        self.selector = Selector::new(params);
        self.evaluations = 0;
        self.generation = 0;
        for old in self.pop.drain(..) {
            self.spare.push(old.genome);
        }
        self.kids.clear();
        self.pop.push(ind);
        self.best_changes += 1;
    }

    /// Mutates (with probability pmut), evaluates if changed, refines (with probability
    /// `refine_probability`), rejects duplicates and stores one child.
    fn finish_child<P: GaProblem<Genome = G>>(
        &mut self,
        problem: &P,
        ws: &mut P::Scratch,
        rng: &mut GaRng,
        mut g: G,
        mut changed: bool,
        objective: f64,
    ) {
        let pm = self.params.mutation_probability;
        if pm > 0.0 && rng.random_bool(pm) {
            changed |= problem.mutate(ws, &mut g, rng);
        }
        let mut objective = if changed {
            self.evaluate(problem, ws, &g)
        } else {
            objective
        };
        let pr = self.params.refine_probability;
        if pr > 0.0 && rng.random_bool(pr) {
            objective = sanitize(problem.local_refine(ws, &mut g, objective, rng));
        }
        if self.params.reject_duplicates && self.is_duplicate(problem, &g) {
            self.spare.push(g);
            return;
        }
        self.kids.push(Individual {
            genome: g,
            objective,
        });
    }

    /// One generation (GAlib `GASteadyStateGA::step`): `replacement` children are bred —
    /// pairs of parents are selected, recombined with probability pcross (else, or if the
    /// crossover is cancelled, the children are copies of the parents), each child is mutated
    /// with probability pmut — then the children that are not rejected as duplicates join
    /// the population and as many of the worst individuals are removed. Does nothing before
    /// initialisation.
    pub fn step<P: GaProblem<Genome = G>>(
        &mut self,
        problem: &P,
        ws: &mut P::Scratch,
        rng: &mut GaRng,
    ) {
        let n = self.pop.len();
        if n == 0 {
            return;
        }
        self.selector.update(self.pop.iter().map(|m| m.objective));
        self.kids.clear();
        let need = self.params.replacement;
        let pc = self.params.crossover_probability;
        let mut produced = 0;
        while produced < need {
            let mi = self.selector.select(rng);
            let di = self.selector.select(rng);
            let (mom, dad) = (&self.pop[mi], &self.pop[di]);
            let mut k1 = take_any(&mut self.spare, &mom.genome);
            let mut k2 = take_any(&mut self.spare, &dad.genome);
            let mut offspring = Offspring::None;
            if pc > 0.0 && rng.random_bool(pc) {
                offspring = problem.crossover(ws, &mom.genome, &dad.genome, &mut k1, &mut k2, rng);
            }
            let (count, fresh, o1, o2) = match offspring {
                Offspring::None => {
                    k1.clone_from(&mom.genome);
                    k2.clone_from(&dad.genome);
                    (2, false, mom.objective, dad.objective)
                }
                Offspring::One => (1, true, f64::NAN, f64::NAN),
                Offspring::Two => (2, true, f64::NAN, f64::NAN),
            };
            let count = count.min(need - produced);
            produced += count;
            self.finish_child(problem, ws, rng, k1, fresh, o1);
            if count == 2 {
                self.finish_child(problem, ws, rng, k2, fresh, o2);
            } else {
                self.spare.push(k2);
            }
        }
        for kid in self.kids.drain(..) {
            if insert_sorted(&mut self.pop, kid) == 0 {
                self.best_changes += 1;
            }
        }
        while self.pop.len() > n {
            if let Some(w) = self.pop.pop() {
                self.spare.push(w.genome);
            }
        }
        self.generation += 1;
    }

    /// Stepping-stone immigration: copies of `migrants` replace the worst individuals (never
    /// the best, since fewer than `population_size` migrate). With `reject_duplicates`,
    /// migrants equal to a member, or to an earlier migrant, are skipped.
    pub(crate) fn receive<P: GaProblem<Genome = G>>(
        &mut self,
        problem: &P,
        migrants: &[Individual<G>],
    ) {
        let n = self.pop.len();
        if n == 0 {
            return;
        }
        let reject = self.params.reject_duplicates;
        let accepted = |s: &Self, i: usize| -> bool {
            !reject
                || !(s
                    .pop
                    .iter()
                    .any(|m| problem.same(&m.genome, &migrants[i].genome))
                    || migrants[..i]
                        .iter()
                        .any(|m| problem.same(&m.genome, &migrants[i].genome)))
        };
        let count = (0..migrants.len()).filter(|&i| accepted(self, i)).count();
        let count = count.min(n.saturating_sub(1));
        let mut removed = 0;
        while removed < count {
            if let Some(w) = self.pop.pop() {
                self.spare.push(w.genome);
            }
            removed += 1;
        }
        // After the removal the test can only accept more migrants (the population is a
        // subset of the one counted against), so exactly `count` are inserted below and the
        // population keeps its size.
        let mut inserted = 0;
        for (i, m) in migrants.iter().enumerate() {
            if inserted == count {
                break;
            }
            if !accepted(self, i) {
                continue;
            }
            let genome = take_copy(&mut self.spare, &m.genome);
            self.insert(Individual {
                genome,
                objective: m.objective,
            });
            inserted += 1;
        }
        debug_assert_eq!(self.pop.len(), n);
    }
}
