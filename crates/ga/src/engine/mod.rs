//! Robot-agnostic genetic-algorithm engine (thesis §3.1.3, §3.2, §3.4.2).
//!
//! Styled after GAlib (steady-state GA with overlapping populations, deme GA with
//! stepping-stone migration) and DEAP's toolbox: a [`GaProblem`] supplies creation, evaluation,
//! crossover and mutation of its genomes; the engine supplies selection, replacement,
//! migration and termination. The engine knows nothing about robots.
//!
//! * [`SteadyState`] — one population (GAlib `GASteadyStateGA`), usable on its own, e.g. for
//!   the many small searches of §3.1.3; its storage is reused from run to run.
//! * [`IslandModel`] — several steady-state populations evolved in parallel with rayon,
//!   migrating their best individuals around a ring after every epoch (§3.2).
//! * [`IslandGa`] / [`run`] — the driver: termination, cancellation, progress reports and
//!   the [`GaResult`].
//!
//! Objectives are MINIMISED; `f64::INFINITY` marks an infeasible individual (NaN is treated
//! as `+∞`). For a given seed the result is bit-identical whatever the number of rayon
//! threads, as long as the run ends by generation count, stall or cancellation set in the
//! progress callback (a time budget, or a cancellation from another thread, makes the result
//! depend on timing).

mod island;
mod params;
mod select;
mod steady;

pub use island::{run, GaResult, IslandGa, IslandModel, Progress, Termination};
pub use params::{
    GaParams, Scaling, Selection, MAX_ATTEMPTS, MAX_GENERATIONS, MAX_INDIVIDUALS, MAX_ISLANDS,
};
pub use select::Selector;
pub use steady::{Individual, SteadyState};

/// Random number generator of the engine: each island owns one ChaCha8 stream derived from
/// (seed, island index).
pub type GaRng = rand_chacha::ChaCha8Rng;

/// What a crossover produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Offspring {
    /// Crossover cancelled (e.g. the parents have no crossing point): the children are then
    /// copies of the parents, as when crossover is not applied.
    None,
    /// Only the first child buffer holds a child.
    One,
    /// Both child buffers hold children.
    Two,
}

/// An optimisation problem solved by the engine (the planner side of the problem/planner
/// split). Methods take `&self` because the problem is shared by all islands; per-island
/// scratch memory lives in [`GaProblem::Scratch`], created once per island and passed `&mut`
/// to every operator, so that operators need not allocate.
pub trait GaProblem: Sync {
    /// The chromosome: fixed or variable length (`Vec<f64>`, a path of grid points, ...).
    type Genome: Clone + Send + Sync;
    /// Per-island scratch memory (kinematics data, buffers, ...).
    type Scratch: Send;

    /// Creates a scratch. Called once per island, in island order, on the calling thread.
    fn scratch(&self) -> Self::Scratch;

    /// Creates a random individual, or `None` when this attempt failed (the engine retries up
    /// to `create_attempts` times per population slot).
    fn create(&self, ws: &mut Self::Scratch, rng: &mut GaRng) -> Option<Self::Genome>;

    /// The objective to MINIMISE; `f64::INFINITY` for an infeasible genome (NaN counts as
    /// `+∞`).
    fn evaluate(&self, ws: &mut Self::Scratch, genome: &Self::Genome) -> f64;

    /// Recombines `mom` and `dad` into `kid1` (and `kid2`). The kid buffers hold arbitrary
    /// recycled genomes of this problem: overwrite them (`clone_from`, `clear` + `extend`, ...
    /// reuse their capacity). Return which buffers hold children; [`Offspring::None`] cancels
    /// the crossover.
    fn crossover(
        &self,
        ws: &mut Self::Scratch,
        mom: &Self::Genome,
        dad: &Self::Genome,
        kid1: &mut Self::Genome,
        kid2: &mut Self::Genome,
        rng: &mut GaRng,
    ) -> Offspring;

    /// Mutates `genome` in place; returns `false` if it was left unchanged (then it is not
    /// re-evaluated).
    fn mutate(&self, ws: &mut Self::Scratch, genome: &mut Self::Genome, rng: &mut GaRng) -> bool;

    /// Equality for duplicate rejection (`reject_duplicates`). Default: never equal.
    fn same(&self, _a: &Self::Genome, _b: &Self::Genome) -> bool {
        false
    }

    /// Optional local improvement of a child whose objective is `objective`, applied with
    /// probability `refine_probability`; returns the new objective. Evaluations made inside
    /// are not counted by the engine. Default: no change.
    fn local_refine(
        &self,
        _ws: &mut Self::Scratch,
        _genome: &mut Self::Genome,
        objective: f64,
        _rng: &mut GaRng,
    ) -> f64 {
        objective
    }
}
