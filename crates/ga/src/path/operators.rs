//! The operators of the grid chromosome (§3.2, §3.2.1): random ramification without
//! repetition, crossover at intersection configurations (eq. 3.7–3.12) and the incremental
//! and quantum mutation (Figure 3.6), over any adjacent-configuration solver ([`StepSolver`]:
//! the path's of §3.1 or the trajectory's of §4.1).

use super::genome::{chord_length, PathGenome, PathScratch};
use super::PathParams;
use crate::control::RunControl;
use crate::engine::{GaProblem, GaRng, Offspring};
use crate::grid::{Adjacency, AdjacencyScratch, Grid, Node};
use rand::Rng;

/// The path GA as an engine [`GaProblem`].
pub struct PathGaProblem<'a, 'p> {
    /// Adjacent-configuration solver (owns the grid and the cache).
    pub adj: &'a Adjacency<'p>,
    /// Parameters.
    pub params: PathParams,
    /// The run's control: its cancel flag and deadline also stop a creation under way.
    pub control: Option<&'a RunControl>,
    /// Ramification steps each island's creations may take in all (`None`: unlimited); past
    /// them a creation fails at once. A count, not a time, so that the population is the
    /// same on any machine.
    pub creation_steps: Option<usize>,
}

/// What the grid-chromosome operators (ramification, crossover at intersection
/// configurations, incremental-and-quantum mutation) need from an adjacent-configuration
/// solver: the path's [`Adjacency`] (§3.1) or the trajectory's (§4.1).
pub(crate) trait StepSolver: Sync {
    /// The solver's per-island scratch.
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
    type Ws = AdjacencyScratch;
    fn grid(&self) -> &Grid {
        Adjacency::grid(self)
    }
    fn start_node(&self) -> &Node {
        self.start()
    }
    fn solve_step(
        &self,
        ws: &mut AdjacencyScratch,
        prev_cell: u32,
        prev: &Node,
        cell: u32,
    ) -> Option<&Node> {
        self.solve(ws, prev_cell, prev, cell)
    }
    fn joins(&self, ws: &mut AdjacencyScratch, prev: &Node, q: &[f64]) -> bool {
        self.check(ws, prev, q).is_some()
    }
}

/// The operators of the grid chromosome over any [`StepSolver`] (shared by the path GA and
/// the trajectory GA of §4.2); the chromosomes borrow the solver's nodes (`'a`).
pub(crate) struct GridOps<'a, 'o, S> {
    pub(crate) adj: &'a S,
    pub(crate) params: &'o PathParams,
    pub(crate) control: Option<&'a RunControl>,
    pub(crate) creation_steps: Option<usize>,
}

impl<'a, 'p> PathGaProblem<'a, 'p> {
    fn ops(&self) -> GridOps<'a, '_, Adjacency<'p>> {
        GridOps {
            adj: self.adj,
            params: &self.params,
            control: self.control,
            creation_steps: self.creation_steps,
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
        ws: &mut PathScratch<'a, S::Ws>,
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
        ws: &mut PathScratch<'a, S::Ws>,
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
        ws: &mut PathScratch<'a, S::Ws>,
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
        ws: &mut PathScratch<'a, S::Ws>,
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
        ws: &mut PathScratch<'a, S::Ws>,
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
            if steps > self.params.max_create_steps
                || self
                    .creation_steps
                    .is_some_and(|cap| ws.create_steps >= cap)
                || self.control.is_some_and(RunControl::should_stop)
            {
                return None;
            }
            ws.create_steps += 1;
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
        ws: &mut PathScratch<'a, S::Ws>,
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
        ws: &mut PathScratch<'a, S::Ws>,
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
        ws: &mut PathScratch<'a, S::Ws>,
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

impl<'a> GaProblem for PathGaProblem<'a, '_> {
    type Genome = PathGenome<'a>;
    type Scratch = PathScratch<'a>;

    fn scratch(&self) -> PathScratch<'a> {
        PathScratch::new(self.adj.grid().len(), self.adj.scratch())
    }

    /// Random ramification without repetition, biased toward the goal, with backtracking.
    fn create(&self, ws: &mut PathScratch<'a>, rng: &mut GaRng) -> Option<PathGenome<'a>> {
        self.ops().create(ws, rng)
    }

    fn evaluate(&self, _ws: &mut PathScratch<'a>, g: &PathGenome<'a>) -> f64 {
        if g.len() < 2 || g.cells.last() != Some(&self.adj.grid().goal_id()) {
            return f64::INFINITY;
        }
        chord_length(g)
    }

    fn crossover(
        &self,
        ws: &mut PathScratch<'a>,
        mom: &PathGenome<'a>,
        dad: &PathGenome<'a>,
        kid1: &mut PathGenome<'a>,
        kid2: &mut PathGenome<'a>,
        rng: &mut GaRng,
    ) -> Offspring {
        self.ops().crossover(ws, mom, dad, kid1, kid2, rng)
    }

    /// §3.2.1 mutation (incremental and quantum), or deletion of an intermediate point.
    fn mutate(&self, ws: &mut PathScratch<'a>, g: &mut PathGenome<'a>, rng: &mut GaRng) -> bool {
        self.ops().mutate(ws, g, rng)
    }

    fn same(&self, a: &PathGenome<'a>, b: &PathGenome<'a>) -> bool {
        a.cells == b.cells
    }
}
