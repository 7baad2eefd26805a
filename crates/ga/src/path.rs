//! The GA path planner of thesis §3.2.
//!
//! A chromosome is a variable-length sequence of grid points ([`crate::workspace::Grid`]) and
//! their adjacent configurations ([`crate::adjacency`]) from C^i to C^f (Figure 3.4).
//!
//! - **Creation**: random ramification without repetition from the start grid point: the next
//!   grid point is drawn among the unvisited neighbours, the thesis' seven goal-ward directions
//!   (X, Y, Z, XY, XZ, YZ, XYZ) with weight 1 and the other neighbours with weight
//!   [`PathParams::other_direction_weight`] (so that detours around obstacles exist), until a
//!   neighbour with an adjacent configuration is found; a dead end is backtracked (the grid
//!   point is marked dead for this creation).
//! - **Objective** eq. 3.6: the summed chord lengths of the significant points between
//!   consecutive configurations (cheap; steps are one increment long). The reported d_s is
//!   measured on the resampled path ([`crate::result::path_lengths`]).
//! - **Crossover** at intersection configurations (eq. 3.7–3.12): pairs (C^i_Dad, C^j_Mom)
//!   where Mom's grid point j equals or neighbours Dad's grid point i; the child is Dad up to i
//!   followed by Mom from j (or j + 1 for a common grid point), Mom's configurations being
//!   re-solved from the junction until they coincide with Mom's again. The two children are
//!   built independently (Dad∩Mom and Mom∩Dad differ), so there may be one, two or none
//!   (crossover cancelled).
//! - **Mutation** §3.2.1 (Figure 3.6): one intermediate grid point is moved so that the path
//!   stays incremental and quantum (every coordinate stays within one increment of the
//!   previous and next grid points); its configuration and the following ones are re-solved.
//!   With [`PathParams::deletion_probability`] the intermediate point is instead removed when
//!   its neighbours are themselves neighbours.
//! - Islands with stepping-stone migration ([`crate::engine::IslandGa`]).
//!
//! After the GA, the best path is optionally refined off the grid (shortcuts between
//! configurations and a joint-space relaxation, every change accepted only if the motion check
//! passes and the measured length decreases), then verified with [`crate::result::verify_path`].
//! When no path can be built the grid is extended ([`crate::workspace::Grid::extended`]) and
//! the GA starts again, up to `workspace.max_extensions` times.

mod relax;

use crate::adjacency::{AdjWorkspace, Adjacency, AdjacencyParams, Node};
use crate::engine::{
    profile, GaParams, GaRng, IslandGa, Offspring, Problem, Progress, Termination,
};
use crate::problem::PlanningProblem;
use crate::result::{path_lengths, verified_path_result, PlanResult, METRIC_RESOLUTION};
use crate::workspace::{increment_for, Grid, WorkspaceParams};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Point3;
use pumaga_core::{Error, Result};
use rand::Rng;
use serde::{Deserialize, Serialize};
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

/// Parameters of the path planner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathParams {
    /// The island GA (Table 3.9 values except 4 islands × 24 individuals, stall 60).
    pub ga: GaParams,
    /// Workspace discretisation.
    pub workspace: WorkspaceParams,
    /// Adjacent configurations.
    pub adjacency: AdjacencyParams,
    /// Weight of a non-goal-ward neighbour in the ramification (goal-ward ones weigh 1).
    pub other_direction_weight: f64,
    /// Grid points a creation may try (steps and backtracks) before it gives up.
    pub max_create_steps: usize,
    /// Probability that a mutation deletes an intermediate point instead of moving it.
    pub deletion_probability: f64,
    /// Refine the best path off the grid before verification.
    pub refine: bool,
    /// Sweeps of the joint-space relaxation of the refinement.
    pub refine_sweeps: usize,
}

impl Default for PathParams {
    fn default() -> Self {
        PathParams {
            // Four islands of 24 (96 individuals, the thesis' 3 × 30 = 90 regrouped) so that
            // two threads share the islands evenly.
            ga: GaParams {
                population_size: 24,
                islands: 4,
                migration_count: 6,
                stall_generations: Some(60),
                stall_tolerance: 1e-6,
                ..GaParams::default()
            },
            workspace: WorkspaceParams::default(),
            adjacency: AdjacencyParams::default(),
            other_direction_weight: 0.05,
            max_create_steps: 200,
            deletion_probability: 0.2,
            refine: true,
            refine_sweeps: 300,
        }
    }
}

impl PathParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        self.ga.validate()?;
        self.workspace.validate()?;
        self.adjacency.validate()?;
        if !(self.other_direction_weight >= 0.0 && self.other_direction_weight.is_finite()) {
            return Err(Error::invalid(
                "other_direction_weight",
                self.other_direction_weight,
                "must be a finite number ≥ 0",
            ));
        }
        if !(0.0..=1.0).contains(&self.deletion_probability) {
            return Err(Error::invalid(
                "deletion_probability",
                self.deletion_probability,
                "must be a probability",
            ));
        }
        if self.max_create_steps == 0 {
            return Err(Error::invalid("max_create_steps", 0, "must be positive"));
        }
        Ok(())
    }
}

/// A path chromosome: grid points and their configurations, C^i first, C^f last. The
/// configurations are borrowed from the adjacency solver's cache (`'a`).
#[derive(Debug, Clone, Default)]
pub struct PathGenome<'a> {
    /// Grid point ids.
    pub cells: Vec<u32>,
    /// Configuration at each grid point.
    pub nodes: Vec<&'a Node>,
}

/// Same grid points and equal configurations. Paths mostly share their nodes (the adjacency
/// cache lends one node per solved adjacency), so a shared node is equal without reading it.
impl PartialEq for PathGenome<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.cells == other.cells
            && self
                .nodes
                .iter()
                .zip(&other.nodes)
                .all(|(&a, &b)| std::ptr::eq(a, b) || a == b)
    }
}

impl<'a> PathGenome<'a> {
    /// Number of configurations.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The configurations.
    pub fn configs(&self) -> Vec<Vec<f64>> {
        self.nodes.iter().map(|n| n.q.clone()).collect()
    }

    fn clear(&mut self) {
        self.cells.clear();
        self.nodes.clear();
    }

    fn push(&mut self, cell: u32, node: &'a Node) {
        self.cells.push(cell);
        self.nodes.push(node);
    }
}

/// Eq. 3.6 on the configurations' significant points (chord sums).
pub fn chord_length(g: &PathGenome) -> f64 {
    g.nodes
        .windows(2)
        .map(|w| {
            w[0].points
                .iter()
                .zip(&w[1].points)
                .map(|(a, b)| (b - a).norm())
                .sum::<f64>()
        })
        .sum()
}

/// Per-island scratch memory of the path GA (`W`: the adjacency solver's own workspace; `'a`:
/// the solver whose nodes the scratch chromosome borrows).
pub struct PathWorkspace<'a, W = AdjWorkspace> {
    adj: W,
    nbrs: Vec<(u32, bool)>,
    weights: Vec<f64>,
    /// `mark[c] == stamp`: grid point c is on the path being built.
    mark: Vec<u32>,
    /// `dead[c] == stamp`: grid point c is a dead end for the current creation.
    dead: Vec<u32>,
    /// Index + 1 of grid point c in a parent, when `pos_stamp[c] == stamp`.
    pos: Vec<u32>,
    pos_stamp: Vec<u32>,
    /// Times each grid point was a dead end in this island's creations: its weight in the
    /// ramification is halved each time (island-local, so deterministic).
    dead_count: Vec<u8>,
    stamp: u32,
    cands: Vec<(usize, usize)>,
    tmp: PathGenome<'a>,
    backtracks: u64,
}

impl<W> PathWorkspace<'_, W> {
    /// A workspace for a grid of `n` points around the solver workspace `adj`.
    pub(crate) fn new(n: usize, adj: W) -> Self {
        PathWorkspace {
            adj,
            nbrs: Vec::with_capacity(26),
            weights: Vec::with_capacity(26),
            mark: vec![0; n],
            dead: vec![0; n],
            pos: vec![0; n],
            pos_stamp: vec![0; n],
            dead_count: vec![0; n],
            stamp: 0,
            cands: Vec::new(),
            tmp: PathGenome::default(),
            backtracks: 0,
        }
    }

    /// The adjacency solver's workspace.
    pub(crate) fn solver(&mut self) -> &mut W {
        &mut self.adj
    }

    /// Dead ends backtracked by the creations run with this workspace (§4.2.1.1).
    pub fn backtracks(&self) -> u64 {
        self.backtracks
    }

    fn next_stamp(&mut self) -> u32 {
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.dead.iter_mut().for_each(|m| *m = 0);
            self.pos_stamp.iter_mut().for_each(|m| *m = 0);
            self.stamp = 1;
        }
        self.stamp
    }
}

/// The path GA as an engine [`Problem`].
pub struct PathProblem<'a, 'p> {
    /// Adjacent-configuration solver (owns the grid and the cache).
    pub adj: &'a Adjacency<'p>,
    /// Parameters.
    pub params: PathParams,
}

/// What the grid-chromosome operators (ramification, crossover at intersection
/// configurations, incremental-and-quantum mutation) need from an adjacent-configuration
/// solver: the path's [`Adjacency`] (§3.1) or the trajectory's (§4.1).
pub(crate) trait StepSolver: Sync {
    /// The solver's per-island workspace.
    type Ws: Send;
    /// The grid.
    fn grid(&self) -> &Grid;
    /// The node of C^i.
    fn start_node(&self) -> &Node;
    /// C^k adjacent to `prev` (at `prev_cell`) with its tool at `cell`, or `None`.
    fn solve_step(
        &self,
        ws: &mut Self::Ws,
        prev_cell: u32,
        prev: &Node,
        cell: u32,
    ) -> Option<&Node>;
    /// True when the existing configuration `q` is adjacent to `prev` (an intersection
    /// configuration joins two chromosomes).
    fn joins(&self, ws: &mut Self::Ws, prev: &Node, q: &[f64]) -> bool;
}

impl StepSolver for Adjacency<'_> {
    type Ws = AdjWorkspace;
    fn grid(&self) -> &Grid {
        Adjacency::grid(self)
    }
    fn start_node(&self) -> &Node {
        self.start()
    }
    fn solve_step(
        &self,
        ws: &mut AdjWorkspace,
        prev_cell: u32,
        prev: &Node,
        cell: u32,
    ) -> Option<&Node> {
        self.solve(ws, prev_cell, prev, cell)
    }
    fn joins(&self, ws: &mut AdjWorkspace, prev: &Node, q: &[f64]) -> bool {
        self.check(ws, prev, q).is_some()
    }
}

/// The operators of the grid chromosome over any [`StepSolver`] (shared by the path GA and
/// the trajectory GA of §4.2); the chromosomes borrow the solver's nodes (`'a`).
pub(crate) struct GridOps<'a, 'o, S> {
    pub(crate) adj: &'a S,
    pub(crate) params: &'o PathParams,
}

impl<'a, 'p> PathProblem<'a, 'p> {
    fn ops(&self) -> GridOps<'a, '_, Adjacency<'p>> {
        GridOps {
            adj: self.adj,
            params: &self.params,
        }
    }
}

impl<'a, S: StepSolver> GridOps<'a, '_, S> {
    fn grid(&self) -> &Grid {
        self.adj.grid()
    }

    /// Appends `src[from..]` to `out` (whose last node is the junction), re-solving the
    /// configurations from the junction until they coincide with `src`'s (or `src`'s own
    /// configuration is adjacent to the new predecessor); fails on a repeated
    /// grid point, a non-neighbour step or a missing adjacency. `ws.mark == stamp` must flag
    /// the grid points already in `out`.
    fn resolve_tail(
        &self,
        ws: &mut PathWorkspace<'a, S::Ws>,
        out: &mut PathGenome<'a>,
        src: &PathGenome<'a>,
        from: usize,
        stamp: u32,
    ) -> bool {
        let mut synced = false;
        for k in from..src.len() {
            let cell = src.cells[k];
            if ws.mark[cell as usize] == stamp {
                return false;
            }
            if synced {
                out.push(cell, src.nodes[k]);
            } else {
                let last_cell = *out.cells.last().expect("junction");
                if !self.grid().adjacent(last_cell, cell) {
                    return false;
                }
                let prev = *out.nodes.last().expect("junction");
                // Intersection configuration: src's own configuration, if adjacent to the
                // new predecessor, joins the paths at once.
                if self.adj.joins(&mut ws.adj, prev, &src.nodes[k].q) {
                    synced = true;
                    out.push(cell, src.nodes[k]);
                    ws.mark[cell as usize] = stamp;
                    continue;
                }
                let Some(node) = self.adj.solve_step(&mut ws.adj, last_cell, prev, cell) else {
                    return false;
                };
                if node.q == src.nodes[k].q {
                    synced = true;
                    out.push(cell, src.nodes[k]);
                } else {
                    out.push(cell, node);
                }
            }
            ws.mark[cell as usize] = stamp;
        }
        out.cells.last() == Some(&self.grid().goal_id())
    }

    /// Child = `a[..=i]` + `b[j..]` re-solved; into `kid`.
    fn splice(
        &self,
        ws: &mut PathWorkspace<'a, S::Ws>,
        a: &PathGenome<'a>,
        i: usize,
        b: &PathGenome<'a>,
        j: usize,
        kid: &mut PathGenome<'a>,
    ) -> bool {
        let stamp = ws.next_stamp();
        kid.clear();
        for k in 0..=i {
            kid.push(a.cells[k], a.nodes[k]);
            ws.mark[a.cells[k] as usize] = stamp;
        }
        self.resolve_tail(ws, kid, b, j, stamp)
    }

    /// Intersections of `a` with `b` (eq. 3.9): (i, j) with b's grid point j equal to
    /// (junction continues at j + 1) or neighbouring (continues at j) a's grid point i.
    fn intersections(
        &self,
        ws: &mut PathWorkspace<'a, S::Ws>,
        a: &PathGenome<'a>,
        b: &PathGenome<'a>,
    ) {
        ws.cands.clear();
        let stamp = ws.next_stamp();
        for (i, &c) in a.cells.iter().enumerate() {
            ws.pos[c as usize] = i as u32 + 1;
            ws.pos_stamp[c as usize] = stamp;
        }
        let grid = self.grid();
        for j in 1..b.len() {
            let c = b.cells[j];
            // Common grid point with the same configuration: continue after it.
            if ws.pos_stamp[c as usize] == stamp {
                let i = (ws.pos[c as usize] - 1) as usize;
                if i >= 1 && i + 1 < a.len() && j + 1 < b.len() && a.nodes[i].q == b.nodes[j].q {
                    ws.cands.push((i, j + 1));
                }
            }
            // Neighbouring grid points: a_i → b_j is re-solved.
            ws.nbrs.clear();
            grid.neighbours(c, &mut ws.nbrs);
            for k in 0..ws.nbrs.len() {
                let n = ws.nbrs[k].0 as usize;
                if ws.pos_stamp[n] == stamp {
                    let i = (ws.pos[n] - 1) as usize;
                    if i >= 1 && i + 1 < a.len() {
                        ws.cands.push((i, j));
                    }
                }
            }
        }
    }

    fn cross_one(
        &self,
        ws: &mut PathWorkspace<'a, S::Ws>,
        a: &PathGenome<'a>,
        b: &PathGenome<'a>,
        kid: &mut PathGenome<'a>,
        rng: &mut GaRng,
    ) -> bool {
        self.intersections(ws, a, b);
        for _ in 0..3 {
            if ws.cands.is_empty() {
                return false;
            }
            let k = rng.random_range(0..ws.cands.len());
            let (i, j) = ws.cands.swap_remove(k);
            if self.splice(ws, a, i, b, j, kid) && kid != a && kid != b {
                return true;
            }
        }
        false
    }
}

impl<'a, S: StepSolver> GridOps<'a, '_, S> {
    /// Random ramification without repetition, biased toward the goal, with backtracking.
    pub(crate) fn create(
        &self,
        ws: &mut PathWorkspace<'a, S::Ws>,
        rng: &mut GaRng,
    ) -> Option<PathGenome<'a>> {
        let grid = self.grid();
        let goal = grid.goal_id();
        let stamp = ws.next_stamp();
        let mut g = PathGenome::default();
        g.push(grid.start_id(), self.adj.start_node());
        ws.mark[grid.start_id() as usize] = stamp;
        let mut steps = 0;
        while *g.cells.last().unwrap() != goal {
            steps += 1;
            if steps > self.params.max_create_steps {
                return None;
            }
            let last = *g.cells.last().unwrap();
            ws.nbrs.clear();
            grid.neighbours(last, &mut ws.nbrs);
            ws.weights.clear();
            for &(c, gw) in &ws.nbrs {
                let free = ws.mark[c as usize] != stamp && ws.dead[c as usize] != stamp;
                let w = if !free {
                    0.0
                } else if gw {
                    1.0
                } else {
                    self.params.other_direction_weight
                };
                ws.weights
                    .push(w * 0.5f64.powi(ws.dead_count[c as usize] as i32));
            }
            let mut found = false;
            loop {
                let total: f64 = ws.weights.iter().sum();
                if total <= 0.0 {
                    break;
                }
                let mut r = rng.random_range(0.0..total);
                let mut k = 0;
                while k + 1 < ws.weights.len() && (ws.weights[k] <= 0.0 || r >= ws.weights[k]) {
                    r -= ws.weights[k];
                    k += 1;
                }
                ws.weights[k] = 0.0;
                let c = ws.nbrs[k].0;
                let prev = *g.nodes.last().unwrap();
                if let Some(node) = self.adj.solve_step(&mut ws.adj, last, prev, c) {
                    g.push(c, node);
                    ws.mark[c as usize] = stamp;
                    found = true;
                    break;
                }
            }
            if !found {
                // Dead end: backtrack.
                if g.len() == 1 {
                    return None;
                }
                ws.backtracks += 1;
                ws.dead[last as usize] = stamp;
                ws.dead_count[last as usize] =
                    ws.dead_count[last as usize].saturating_add(1).min(20);
                ws.mark[last as usize] = 0;
                g.cells.pop();
                g.nodes.pop();
            }
        }
        Some(g)
    }

    /// Crossover at intersection configurations (eq. 3.7–3.12).
    pub(crate) fn crossover(
        &self,
        ws: &mut PathWorkspace<'a, S::Ws>,
        mom: &PathGenome<'a>,
        dad: &PathGenome<'a>,
        kid1: &mut PathGenome<'a>,
        kid2: &mut PathGenome<'a>,
        rng: &mut GaRng,
    ) -> Offspring {
        // Offspring 1 (sis, eq. 3.11): Dad's head, Mom's tail; offspring 2 (bro, eq. 3.12).
        let one = self.cross_one(ws, dad, mom, kid1, rng);
        let mut tmp = std::mem::take(&mut ws.tmp);
        let two = self.cross_one(ws, mom, dad, &mut tmp, rng);
        let r = match (one, two) {
            (true, true) => {
                kid2.clone_from(&tmp);
                Offspring::Two
            }
            (true, false) => Offspring::One,
            (false, true) => {
                kid1.clone_from(&tmp);
                Offspring::One
            }
            (false, false) => Offspring::None,
        };
        ws.tmp = tmp;
        r
    }

    /// §3.2.1 mutation (incremental and quantum), or deletion of an intermediate point.
    pub(crate) fn mutate(
        &self,
        ws: &mut PathWorkspace<'a, S::Ws>,
        g: &mut PathGenome<'a>,
        rng: &mut GaRng,
    ) -> bool {
        let n = g.len();
        if n < 3 {
            return false;
        }
        let grid = self.grid();
        let i = rng.random_range(1..n - 1);
        let (a, b, c) = (g.cells[i - 1], g.cells[i], g.cells[i + 1]);
        let mut tmp = std::mem::take(&mut ws.tmp);
        let mut ok = false;
        if grid.adjacent(a, c) && rng.random_bool(self.params.deletion_probability) {
            // Delete b.
            let stamp = ws.next_stamp();
            tmp.clear();
            for k in 0..i {
                tmp.push(g.cells[k], g.nodes[k]);
                ws.mark[g.cells[k] as usize] = stamp;
            }
            ok = self.resolve_tail(ws, &mut tmp, g, i + 1, stamp);
        } else {
            let (ca, cc) = (grid.cell(a), grid.cell(c));
            let cb = grid.cell(b);
            // Candidate moves of b keeping every coordinate within one increment of a and c.
            let mut moves: [[i32; 3]; 27] = [[0; 3]; 27];
            let mut m = 0;
            let range = |k: usize| (ca[k].max(cc[k]) - 1)..=(ca[k].min(cc[k]) + 1);
            for x in range(0) {
                for y in range(1) {
                    for z in range(2) {
                        let nb = [x, y, z];
                        if nb != cb && nb != ca && nb != cc {
                            moves[m] = nb;
                            m += 1;
                        }
                    }
                }
            }
            // Grid points on the path (other than b) must not be repeated.
            let mut on_path = ws.next_stamp();
            for &cell in &g.cells {
                ws.mark[cell as usize] = on_path;
            }
            let mut tries = 0;
            while m > 0 && tries < 3 {
                tries += 1;
                let k = rng.random_range(0..m);
                let nb = moves[k];
                moves[k] = moves[m - 1];
                m -= 1;
                let Some(id) = grid.id(nb) else { continue };
                if ws.mark[id as usize] == on_path {
                    continue;
                }
                let Some(node) = self.adj.solve_step(&mut ws.adj, a, g.nodes[i - 1], id) else {
                    continue;
                };
                let stamp = ws.next_stamp();
                tmp.clear();
                for k in 0..i {
                    tmp.push(g.cells[k], g.nodes[k]);
                    ws.mark[g.cells[k] as usize] = stamp;
                }
                tmp.push(id, node);
                ws.mark[id as usize] = stamp;
                if self.resolve_tail(ws, &mut tmp, g, i + 1, stamp) {
                    ok = true;
                    break;
                }
                // Mark the original path again for the next try.
                on_path = ws.next_stamp();
                for &cell in &g.cells {
                    ws.mark[cell as usize] = on_path;
                }
            }
        }
        self.finish_mutation(ws, g, tmp, ok)
    }
}

impl<'a, S: StepSolver> GridOps<'a, '_, S> {
    fn finish_mutation(
        &self,
        ws: &mut PathWorkspace<'a, S::Ws>,
        g: &mut PathGenome<'a>,
        mut tmp: PathGenome<'a>,
        ok: bool,
    ) -> bool {
        if ok {
            std::mem::swap(g, &mut tmp);
        }
        ws.tmp = tmp;
        ok
    }
}

impl<'a> Problem for PathProblem<'a, '_> {
    type Genome = PathGenome<'a>;
    type Workspace = PathWorkspace<'a>;

    fn workspace(&self) -> PathWorkspace<'a> {
        PathWorkspace::new(self.adj.grid().len(), self.adj.workspace())
    }

    /// Random ramification without repetition, biased toward the goal, with backtracking.
    fn create(&self, ws: &mut PathWorkspace<'a>, rng: &mut GaRng) -> Option<PathGenome<'a>> {
        self.ops().create(ws, rng)
    }

    fn evaluate(&self, _ws: &mut PathWorkspace<'a>, g: &PathGenome<'a>) -> f64 {
        if g.len() < 2 || g.cells.last() != Some(&self.adj.grid().goal_id()) {
            return f64::INFINITY;
        }
        chord_length(g)
    }

    fn crossover(
        &self,
        ws: &mut PathWorkspace<'a>,
        mom: &PathGenome<'a>,
        dad: &PathGenome<'a>,
        kid1: &mut PathGenome<'a>,
        kid2: &mut PathGenome<'a>,
        rng: &mut GaRng,
    ) -> Offspring {
        self.ops().crossover(ws, mom, dad, kid1, kid2, rng)
    }

    /// §3.2.1 mutation (incremental and quantum), or deletion of an intermediate point.
    fn mutate(&self, ws: &mut PathWorkspace<'a>, g: &mut PathGenome<'a>, rng: &mut GaRng) -> bool {
        self.ops().mutate(ws, g, rng)
    }

    fn same(&self, a: &PathGenome<'a>, b: &PathGenome<'a>) -> bool {
        a.cells == b.cells
    }
}

/// Off-grid refinement of a verified configuration sequence: shortcuts (replace a chain of up
/// to 8 motions by the direct joint-linear motion when that is shorter, measured on the
/// resampled path) and then a relaxation of the densified path (sweeps alternating
/// finite-difference descent steps on eq. 3.6 and smoothing steps toward the joint-space
/// midpoint of the neighbours). Every change is accepted only if the motions stay free
/// (conservative check); the relaxed path is kept only if its measured d_s is smaller.
pub fn refine_path(
    adj: &Adjacency,
    configs: &mut Vec<Vec<f64>>,
    sweeps: usize,
    cancel: Option<&AtomicBool>,
) {
    refine_path_until(adj, configs, sweeps, cancel, None);
}

/// [`refine_path`] that also stops (keeping what it has, every accepted change verified) at
/// `deadline`: checked before every shortcut and after every relaxation sweep.
pub fn refine_path_until(
    adj: &Adjacency,
    configs: &mut Vec<Vec<f64>>,
    sweeps: usize,
    cancel: Option<&AtomicBool>,
    deadline: Option<Instant>,
) {
    let problem = adj.problem();
    let model = &problem.model;
    let mut ws = adj.workspace();
    let len = |c: &[Vec<f64>]| path_lengths(model, c, METRIC_RESOLUTION).0;
    let stop = || {
        cancel.is_some_and(|c| c.load(Ordering::Relaxed))
            || deadline.is_some_and(|d| Instant::now() >= d)
    };
    // Shortcuts.
    let span = profile::span("refine: shortcuts");
    let mut i = 0;
    while i + 2 < configs.len() && !stop() {
        let mut best_j = None;
        let max_j = (i + 8).min(configs.len() - 1);
        for j in (i + 2..=max_j).rev() {
            let chain = len(&configs[i..=j]);
            let direct = len(&[configs[i].clone(), configs[j].clone()]);
            if direct < chain - 1e-9 && adj.motion_free(&mut ws, &configs[i], &configs[j]) {
                best_j = Some(j);
                break;
            }
        }
        if let Some(j) = best_j {
            configs.drain(i + 1..j);
        }
        i += 1;
    }
    drop(span);
    if stop() || sweeps == 0 {
        return;
    }
    let span = profile::span("refine: lengths");
    let before = len(configs);
    drop(span);
    let mut relaxed = configs.clone();
    relax::relax(adj, &mut relaxed, sweeps, &stop);
    let _span = profile::span("refine: lengths");
    if len(&relaxed) < before {
        *configs = relaxed;
    }
}

/// Tool point of `q`.
pub(crate) fn tool_point(problem: &PlanningProblem, q: &[f64]) -> Result<Point3<f64>> {
    let mut d = Data::new(&problem.model);
    kinematics::forward(&problem.model, &mut d, q)?;
    Ok(Point3::from(d.tool.translation.vector))
}

/// The grid of §2.4.1 between the start and goal tool points (before any extension).
pub(crate) fn initial_grid(problem: &PlanningProblem, ws: &WorkspaceParams) -> Result<Grid> {
    let p_start = tool_point(problem, &problem.start)?;
    let p_goal = tool_point(problem, &problem.goal)?;
    let d = ws
        .increment
        .unwrap_or_else(|| increment_for(&problem.model, &problem.scene, ws.increment_factor));
    Grid::new(p_start, p_goal, d, ws.margin, ws.max_points)
}

/// Plans a collision-free path from C^i to C^f with the GA of §3.2 (see the module doc).
///
/// Errors: invalid parameters. A problem without a path within the extension budget gives an
/// unsolved [`PlanResult`] with the reason; a cancelled run returns the best path so far
/// (verified), flagged `interrupted`.
pub fn plan_path(
    problem: &PlanningProblem,
    params: &PathParams,
    control: &RunControl,
) -> Result<PlanResult> {
    let t0 = Instant::now();
    let cpu0 = if profile::enabled() {
        profile::process_cpu()
    } else {
        0.0
    };
    // The whole run on a worker of the current rayon pool: its parallel regions (islands,
    // relaxation sweeps) are then forked from a worker, not handed over from the calling
    // thread and back each time (with one thread nothing is handed over at all).
    let out = rayon::scope(|_| plan_path_inner(problem, params, control, t0));
    profile::report("plan_path", cpu0);
    out
}

fn plan_path_inner(
    problem: &PlanningProblem,
    params: &PathParams,
    control: &RunControl,
    t0: Instant,
) -> Result<PlanResult> {
    let span = profile::span("setup: grid");
    params.validate()?;
    problem.check_configuration("start", &problem.start)?;
    problem.check_configuration("goal", &problem.goal)?;
    let mut result = PlanResult {
        method: "path".into(),
        seed: control.seed,
        threads: rayon::current_num_threads(),
        ..PlanResult::default()
    };
    let mut grid = initial_grid(problem, &params.workspace)?;
    drop(span);
    let finish = |result: PlanResult, configs: Vec<Vec<f64>>| {
        verified_path_result(problem, result, configs, t0)
    };
    if grid.start_id() == grid.goal_id() {
        // Start and goal tool points coincide: the direct motion, if free.
        let adj = Adjacency::new(problem, grid, params.adjacency)?;
        let mut ws = adj.workspace();
        if adj.motion_free(&mut ws, &problem.start, &problem.goal) {
            return finish(result, vec![problem.start.clone(), problem.goal.clone()]);
        }
        result.reason =
            Some("start and goal share their tool point and the direct motion collides".into());
        result.metrics.t_c = t0.elapsed().as_secs_f64();
        return Ok(result);
    }
    let mut last_reason = String::new();
    for ext in 0..=params.workspace.max_extensions {
        if ext > 0 {
            if control.expired(t0) {
                last_reason = control.budget_reason();
                break;
            }
            grid = grid.extended(
                params.workspace.extension_cells.max(1),
                params.workspace.max_points,
            )?;
        }
        let span = profile::span("setup: adjacency");
        let adj = Adjacency::new(problem, grid.clone(), params.adjacency)?;
        drop(span);
        let pp = PathProblem {
            adj: &adj,
            params: *params,
        };
        match control.island_ga(&pp, params.ga, t0).run() {
            Ok(r) if r.is_feasible() => {
                result.history = r.history.clone();
                result.interrupted = r.termination == Termination::Cancelled;
                let mut configs = r.best.configs();
                let before = configs.clone();
                if params.refine && !result.interrupted {
                    refine_path_until(
                        &adj,
                        &mut configs,
                        params.refine_sweeps,
                        control.cancel.as_deref(),
                        control.deadline(t0),
                    );
                }
                let out = finish(result.clone(), configs)?;
                if out.solved || !params.refine {
                    return Ok(out);
                }
                // Refinement must never cost a verified path.
                return finish(result, before);
            }
            Ok(_) => {
                last_reason = "the GA produced no feasible path".into();
            }
            Err(Error::NoConvergence { .. }) if control.expired(t0) => {
                last_reason = control.budget_reason();
                break;
            }
            Err(Error::NoConvergence { .. }) => {
                last_reason = format!(
                    "no path could be built on a grid of {:?} points (margin {:?})",
                    grid.dims(),
                    grid.margin()
                );
            }
            Err(e) => return Err(e),
        }
        if control.cancelled() {
            result.interrupted = true;
            break;
        }
    }
    result.reason = Some(if control.expired(t0) {
        control.budget_reason()
    } else {
        format!(
            "{last_reason} after {} extension(s) of the workspace",
            params.workspace.max_extensions
        )
    });
    result.metrics.t_c = t0.elapsed().as_secs_f64();
    Ok(result)
}
