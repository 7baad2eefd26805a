//! The trajectory GA of thesis §4.2 as an engine [`GaProblem`].
//!
//! - **Individual** (Figure 4.3): a sequence of genes (grid point, configuration C, time
//!   t_pk to reach C from the previous gene), C^i first, C^f last; variable length. The
//!   configurations are held in a [`PathGenome`]; each gene's t_pk is the minimum time of
//!   the rest-to-rest cubic from the previous configuration ([`super::cubic::min_time`]),
//!   a pure function of the two configurations, cached by the adjacency solver.
//! - **Creation**: ramification without repetition from C^i over the path GA's directions
//!   (the seven goal-ward directions X, Y, Z, XY, XZ, YZ, XYZ, and the others with a small
//!   weight), each step by the adjacent-configuration builder of §4.1; when no adjacent
//!   configuration exists (obstacles or dynamic incompatibility) the last configuration is
//!   dropped and the search continues from the previous one (the backtracking of
//!   §4.2.1.1); a creation that backtracks to C^i fails, and when no individual can be
//!   created the planner extends the workspace and starts again.
//! - **Objective** eq. 4.15: `t = Σ t_pk`.
//! - **Crossover** and **mutation**: those of the path GA (§3.2.1, Figure 3.3), with the
//!   trajectory adjacency (the junction configurations must be adjacent, dynamically
//!   included).
//! - Islands with stepping-stone migration ([`crate::engine::IslandGa`]).

use super::adjacency::{TrajectoryAdjacency, TrajectoryScratch};
use crate::control::RunControl;
use crate::engine::{GaProblem, GaRng, Offspring};
use crate::path::{GridOps, PathGenome, PathParams, PathScratch, StepSolver};

/// The trajectory GA of §4.2.
pub struct TrajectoryGaProblem<'a, 'p> {
    /// The adjacent-configuration solver of §4.1 (grid and caches).
    pub adj: &'a TrajectoryAdjacency<'p>,
    /// Ramification, crossover and mutation parameters (those of the path GA; only
    /// `other_direction_weight`, `max_create_steps` and `deletion_probability` are used).
    pub params: PathParams,
    /// The run's control: its cancel flag and deadline also stop a creation under way.
    pub control: Option<&'a RunControl>,
    /// Ramification steps each island's creations may take in all (`None`: unlimited), as
    /// [`PathGaProblem::creation_steps`](crate::path::PathGaProblem).
    pub creation_steps: Option<usize>,
}

impl<'a, 'p> TrajectoryGaProblem<'a, 'p> {
    fn ops(&self) -> GridOps<'a, '_, TrajectoryAdjacency<'p>> {
        GridOps {
            adj: self.adj,
            params: &self.params,
            control: self.control,
            creation_steps: self.creation_steps,
        }
    }

    /// The step times t_pk of `g` (one per motion).
    pub fn step_times(
        &self,
        ws: &mut PathScratch<'a, TrajectoryScratch>,
        g: &PathGenome<'a>,
    ) -> Vec<f64> {
        g.nodes
            .windows(2)
            .map(|w| self.adj.step_time(ws.solver(), &w[0].q, &w[1].q))
            .collect()
    }
}

impl<'a> GaProblem for TrajectoryGaProblem<'a, '_> {
    type Genome = PathGenome<'a>;
    type Scratch = PathScratch<'a, TrajectoryScratch>;

    fn scratch(&self) -> PathScratch<'a, TrajectoryScratch> {
        PathScratch::new(self.adj.grid().len(), self.adj.scratch())
    }

    /// Ramification without repetition with backtracking (§4.2.1.1).
    fn create(
        &self,
        ws: &mut PathScratch<'a, TrajectoryScratch>,
        rng: &mut GaRng,
    ) -> Option<PathGenome<'a>> {
        self.ops().create(ws, rng)
    }

    /// Eq. 4.15: Σ t_pk; +∞ for a sequence that does not reach C^f.
    fn evaluate(&self, ws: &mut PathScratch<'a, TrajectoryScratch>, g: &PathGenome<'a>) -> f64 {
        if g.len() < 2 || g.cells.last() != Some(&self.adj.grid().goal_id()) {
            return f64::INFINITY;
        }
        let mut t = 0.0;
        for w in g.nodes.windows(2) {
            t += self.adj.step_time(ws.solver(), &w[0].q, &w[1].q);
        }
        t
    }

    fn crossover(
        &self,
        ws: &mut PathScratch<'a, TrajectoryScratch>,
        mom: &PathGenome<'a>,
        dad: &PathGenome<'a>,
        kid1: &mut PathGenome<'a>,
        kid2: &mut PathGenome<'a>,
        rng: &mut GaRng,
    ) -> Offspring {
        self.ops().crossover(ws, mom, dad, kid1, kid2, rng)
    }

    fn mutate(
        &self,
        ws: &mut PathScratch<'a, TrajectoryScratch>,
        g: &mut PathGenome<'a>,
        rng: &mut GaRng,
    ) -> bool {
        self.ops().mutate(ws, g, rng)
    }

    fn same(&self, a: &PathGenome<'a>, b: &PathGenome<'a>) -> bool {
        a.cells == b.cells
            && a.nodes
                .iter()
                .zip(&b.nodes)
                .all(|(&x, &y)| std::ptr::eq(x, y) || x.q == y.q)
    }
}
