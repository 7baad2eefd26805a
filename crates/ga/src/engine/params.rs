//! Parameters of the genetic algorithm (thesis Table 3.9), readable from scenario files.

use pumaga_core::{Error, Result};
use serde::{Deserialize, Serialize};

/// How parents are chosen for crossover and mutation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Selection {
    /// Roulette wheel on scaled fitness (thesis §3.1.3, §3.2.1), see [`Scaling`].
    #[default]
    Roulette,
    /// Tournament of `tournament_size` individuals drawn uniformly with replacement; the one
    /// with the lowest objective wins.
    Tournament,
}

/// Fitness scaling that turns a MINIMISED objective into roulette-wheel weights.
///
/// Let `c = selection_pressure ≥ 1`, `f_best` / `f_worst` the lowest / highest finite
/// objective of the population. Infeasible individuals (objective `+∞`, or NaN which is
/// treated as `+∞`) get weight 0, unless the whole population is infeasible, in which case
/// every individual gets weight 1 (uniform choice).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scaling {
    /// Linear scaling of `(f_worst − f)`: `w = 1 + (c − 1)(f_worst − f)/(f_worst − f_best)`,
    /// so the worst feasible individual has weight 1 and the best weight `c`; all weights are
    /// 1 when every feasible objective is equal. The probability of being chosen is
    /// proportional to `w`.
    #[default]
    Linear,
    /// Linear ranking: with the `m` feasible individuals sorted best first (rank `r = 0..m`),
    /// `w = 1 + (c − 1)(m − 1 − r)/(m − 1)`. Insensitive to the spread of the objectives.
    Rank,
}

/// Parameters of the steady-state GA and of the island model. Defaults are the values of the
/// thesis' Table 3.9 (popsize 30, numpop 3, ngen 150, pcross 0.95, pmut 0.05, nmig 7,
/// nReplacement 5); a scenario file may set any subset of the fields (unknown fields are an
/// error).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaParams {
    /// Individuals per island (popsize).
    pub population_size: usize,
    /// Number of islands / populations (numpop); 1 gives a plain steady-state GA.
    pub islands: usize,
    /// Offspring created per generation (nReplacement); offspring join the population and
    /// then the worst `replacement` individuals of the enlarged population are removed.
    pub replacement: usize,
    /// Probability that a selected pair is recombined (pcross).
    pub crossover_probability: f64,
    /// Probability that a child is passed to `GaProblem::mutate` (pmut; per child, not per gene).
    pub mutation_probability: f64,
    /// Probability that a child is passed to `GaProblem::local_refine`.
    pub refine_probability: f64,
    /// Best individuals each island copies to its ring neighbour after each epoch (nmig).
    pub migration_count: usize,
    /// Generations per epoch, i.e. between two migrations.
    pub migration_interval: u64,
    /// Discard offspring (and immigrants, and initial individuals while attempts remain) that
    /// `GaProblem::same` reports equal to a member of the population.
    pub reject_duplicates: bool,
    /// Parent selection scheme.
    pub selection: Selection,
    /// Fitness scaling of the roulette wheel.
    pub scaling: Scaling,
    /// Ratio of the best to the worst feasible weight of the roulette wheel (≥ 1).
    pub selection_pressure: f64,
    /// Tournament size (≥ 1) for [`Selection::Tournament`].
    pub tournament_size: usize,
    /// Calls of `GaProblem::create` allowed per population slot during initialisation.
    pub create_attempts: usize,
    /// Maximum number of generations (ngen).
    pub max_generations: u64,
    /// Stop when the overall best has not improved for this many generations.
    pub stall_generations: Option<u64>,
    /// An improvement counts for the stall test only if it exceeds this amount.
    pub stall_tolerance: f64,
}

impl Default for GaParams {
    fn default() -> Self {
        GaParams {
            population_size: 30,
            islands: 3,
            replacement: 5,
            crossover_probability: 0.95,
            mutation_probability: 0.05,
            refine_probability: 0.0,
            migration_count: 7,
            migration_interval: 1,
            reject_duplicates: false,
            selection: Selection::Roulette,
            scaling: Scaling::Linear,
            selection_pressure: 2.0,
            tournament_size: 2,
            create_attempts: 10,
            max_generations: 150,
            stall_generations: None,
            stall_tolerance: 0.0,
        }
    }
}

/// Largest population over all islands (`population_size × islands`).
pub const MAX_INDIVIDUALS: usize = 1_000_000;
/// Largest number of islands.
pub const MAX_ISLANDS: usize = 1024;
/// Largest `max_generations` (the run keeps a best objective per island and generation).
pub const MAX_GENERATIONS: u64 = 1_000_000;
/// Largest `create_attempts` and `tournament_size`.
pub const MAX_ATTEMPTS: usize = 1000;

fn at_most(field: &str, v: u64, cap: u64) -> Result<()> {
    if v > cap {
        return Err(Error::invalid(field, v, format!("must be at most {cap}")));
    }
    Ok(())
}

fn probability(field: &str, p: f64) -> Result<()> {
    if (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(Error::invalid(field, p, "must be a probability in [0, 1]"))
    }
}

impl GaParams {
    /// Checks every field; the error names the offending field and value. Resource caps:
    /// `population_size × islands ≤` [`MAX_INDIVIDUALS`], `islands ≤` [`MAX_ISLANDS`],
    /// `max_generations ≤` [`MAX_GENERATIONS`], `create_attempts` and `tournament_size ≤`
    /// [`MAX_ATTEMPTS`].
    pub fn validate(&self) -> Result<()> {
        if self.population_size == 0 {
            return Err(Error::invalid("population_size", 0, "must be at least 1"));
        }
        if self.islands == 0 {
            return Err(Error::invalid("islands", 0, "must be at least 1"));
        }
        at_most("islands", self.islands as u64, MAX_ISLANDS as u64)?;
        if self.population_size > MAX_INDIVIDUALS / self.islands {
            return Err(Error::invalid(
                "population_size",
                self.population_size,
                format!(
                    "population_size × islands = {} × {} must be at most {MAX_INDIVIDUALS}",
                    self.population_size, self.islands
                ),
            ));
        }
        at_most("max_generations", self.max_generations, MAX_GENERATIONS)?;
        at_most(
            "create_attempts",
            self.create_attempts as u64,
            MAX_ATTEMPTS as u64,
        )?;
        at_most(
            "tournament_size",
            self.tournament_size as u64,
            MAX_ATTEMPTS as u64,
        )?;
        if self.replacement == 0 || self.replacement > self.population_size {
            return Err(Error::invalid(
                "replacement",
                self.replacement,
                format!(
                    "must be between 1 and population_size = {}",
                    self.population_size
                ),
            ));
        }
        probability("crossover_probability", self.crossover_probability)?;
        probability("mutation_probability", self.mutation_probability)?;
        probability("refine_probability", self.refine_probability)?;
        if self.islands > 1 && self.migration_count >= self.population_size {
            return Err(Error::invalid(
                "migration_count",
                self.migration_count,
                format!(
                    "must be less than population_size = {} so that an island keeps its best",
                    self.population_size
                ),
            ));
        }
        if self.migration_interval == 0 {
            return Err(Error::invalid(
                "migration_interval",
                0,
                "must be at least 1",
            ));
        }
        if !(self.selection_pressure >= 1.0 && self.selection_pressure.is_finite()) {
            return Err(Error::invalid(
                "selection_pressure",
                self.selection_pressure,
                "must be a finite number ≥ 1",
            ));
        }
        if self.tournament_size == 0 {
            return Err(Error::invalid("tournament_size", 0, "must be at least 1"));
        }
        if self.create_attempts == 0 {
            return Err(Error::invalid("create_attempts", 0, "must be at least 1"));
        }
        if self.stall_generations == Some(0) {
            return Err(Error::invalid("stall_generations", 0, "must be at least 1"));
        }
        if !(self.stall_tolerance >= 0.0 && self.stall_tolerance.is_finite()) {
            return Err(Error::invalid(
                "stall_tolerance",
                self.stall_tolerance,
                "must be a finite number ≥ 0",
            ));
        }
        Ok(())
    }
}
