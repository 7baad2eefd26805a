//! Graph searches over the lattice of adjacent configurations: A*, uniform cost (Dijkstra)
//! and greedy best-first — the simultaneous procedures of Rubio et al. (2009a, b) that the
//! thesis compares its GA against (§3.5.1.1, Table 3.3; §4.3.1, Table 4.2; §4.1: "by
//! applying a search algorithm (such as A*) the pursued trajectory can be found").
//!
//! **The lattice.** A state is a grid point of the workspace ([`crate::grid::Grid`],
//! §2.4.1) together with its solved configuration. Its successors are the neighbouring grid
//! points (the 26-neighbourhood the path GA ramifies over, §3.2) at which an adjacent
//! configuration exists from the state's configuration, solved by the same
//! [`Adjacency`] solver and cache as the GA (§3.1: closed-form IK, numerical IK, fallback GA;
//! conditions 1–3 with the conservative motion check). The lattice is built lazily: a
//! state's successors are solved when it is expanded. Because C^k depends on C^p (the IK
//! branch, the numerical IK's starting point), a grid point may carry many configurations.
//! [`SearchParams::states`] chooses the state: `Configuration` keys it by (grid point,
//! configuration binned by `merge_tolerance`; 0 = bit-identical) — with tolerance 0 this is
//! the exact lattice, but it grows without bound (the numerical IK gives slightly different
//! configurations from slightly different predecessors: on Example 1, thousands per grid
//! point); `Cell` (the default) keys it by the grid point alone, whose configuration is that
//! of its cheapest predecessor found before its expansion — finite and fast, but the lattice
//! then depends on the order of expansion, so the guarantees below hold only on the exact
//! lattice (A* may even return a shorter path than uniform cost on the cell lattice, and
//! uniform cost may dead-end where A* does not: Example 3). The step into the goal grid point
//! lands on C^f exactly (as in the path GA), so the goal test is "the goal grid point".
//!
//! **Costs** (eq. 3.6): a step costs Σ_k |γ_k(C^k) − γ_k(C^p)| over the significant points
//! γ1..γ4, the GA's objective; a path's cost is its chord sum. The heuristic of A* is
//! h = Σ_k |γ_k(C) − γ_k(C^f)|: by the triangle inequality the chord sum of any path from C to
//! C^f is at least h, so h is admissible, and |h(a) − h(b)| ≤ cost(a, b) makes it consistent
//! — on the exact lattice A* with a closed set returns a cheapest lattice path, the same
//! cost as uniform cost search, expanding no more states. Weighted A* (f = g + w·h, w > 1) trades that guarantee for speed (cost ≤ w × the
//! optimum). Greedy best-first orders by h alone.
//!
//! **Budgets.** `max_nodes` expansions over the whole run, the time budget and the
//! cancellation flag of [`RunControl`]. When the open list empties without reaching the goal,
//! the grid is extended ([`Grid::extended`]) and the search starts again, as the path GA does.
//!
//! **Result.** The configuration sequence is verified with [`verify_path`] and measured on the
//! resampled path ([`path_lengths`]), like every pumaga result. By default the raw lattice
//! path is returned (a fair comparison with the GA's grid-restricted paths);
//! [`SearchParams::refine`] applies the GA's off-grid refinement ([`refine_path`]) first.
//! These are paths; timing by Σ t_pk (Rubio et al. 2009b) belongs to the direct planner.
//!
//! The search itself is single-threaded and deterministic (ties are broken by insertion
//! order); the successors of one expansion are solved in parallel with rayon, which changes
//! nothing because every adjacency is a pure function of its key.

use crate::control::RunControl;
use crate::grid::WorkspaceParams;
use crate::grid::{Adjacency, AdjacencyParams, AdjacencyScratch, Node};
use crate::method::Method;
use crate::path::{initial_grid, refine_path};
use crate::problem::PlanningProblem;
use crate::result::{verified_path_result, PlanResult};
use pumaga_core::nalgebra::Point3;
use pumaga_core::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering as CmpOrdering;
use std::collections::{BinaryHeap, HashMap};
use std::hash::{Hash, Hasher};
use std::sync::Mutex;
use std::time::Instant;

/// The order in which open states are expanded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SearchKind {
    /// A*: f = g + w·h (w = [`SearchParams::weight`], 1 = optimal).
    AStar,
    /// Uniform cost (Dijkstra): f = g.
    UniformCost,
    /// Greedy best-first: f = h.
    Greedy,
}

impl SearchKind {
    /// The method name ("astar", "uniform_cost", "greedy").
    /// The planning method that runs this search.
    pub fn method(self) -> Method {
        match self {
            SearchKind::AStar => Method::AStar,
            SearchKind::UniformCost => Method::UniformCost,
            SearchKind::Greedy => Method::Greedy,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            SearchKind::AStar => "astar",
            SearchKind::UniformCost => "uniform_cost",
            SearchKind::Greedy => "greedy",
        }
    }
}

/// Parameters of the graph searches (`[planner.search]`). The grid and the adjacency solver
/// are those of the path GA (`[planner.path.workspace]`, `[planner.path.adjacency]`), so that
/// both search the same lattice.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SearchParams {
    /// Largest number of state expansions over the whole run (all grid extensions).
    pub max_nodes: usize,
    /// Heuristic weight w ≥ 1 of A* (f = g + w·h); 1 keeps A* optimal on the lattice.
    pub weight: f64,
    /// What a state of the lattice is: a grid point (one configuration per grid point, that
    /// of its cheapest predecessor found before its expansion) or a grid point and a
    /// configuration (up to `merge_tolerance`).
    pub states: StateKey,
    /// With `states = "configuration"`: configurations at the same grid point whose joints
    /// all fall into the same bin of this size (rad; m for prismatic joints) are one state;
    /// 0 = only bit-identical configurations are (the exact lattice, which grows without
    /// bound: the numerical IK from slightly different predecessors gives slightly
    /// different configurations).
    pub merge_tolerance: f64,
    /// Apply the path GA's off-grid refinement ([`refine_path`]) to the lattice path.
    pub refine: bool,
    /// Relaxation sweeps of that refinement.
    pub refine_sweeps: usize,
}

impl Default for SearchParams {
    fn default() -> Self {
        SearchParams {
            max_nodes: 200_000,
            weight: 1.0,
            states: StateKey::Cell,
            merge_tolerance: 0.02,
            refine: false,
            refine_sweeps: 300,
        }
    }
}

impl SearchParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if self.max_nodes == 0 {
            return Err(Error::invalid("search.max_nodes", 0, "must be positive"));
        }
        if !(self.weight.is_finite() && self.weight >= 1.0) {
            return Err(Error::invalid(
                "search.weight",
                self.weight,
                "must be a finite number ≥ 1",
            ));
        }
        if !(self.merge_tolerance.is_finite() && self.merge_tolerance >= 0.0) {
            return Err(Error::invalid(
                "search.merge_tolerance",
                self.merge_tolerance,
                "must be a finite number ≥ 0",
            ));
        }
        Ok(())
    }

    /// The state key of configuration `q` at grid point `cell`.
    fn key(&self, cell: u32, q: &[f64]) -> (u32, u64) {
        if self.states == StateKey::Cell {
            return (cell, 0);
        }
        if self.merge_tolerance == 0.0 {
            return (cell, crate::grid::config_hash(q));
        }
        let mut h = std::collections::hash_map::DefaultHasher::new();
        for v in q {
            ((v / self.merge_tolerance).round() as i64).hash(&mut h);
        }
        (cell, h.finish())
    }
}

/// What a state of the lattice is ([`SearchParams::states`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StateKey {
    /// A grid point: one configuration per grid point.
    Cell,
    /// A grid point and its configuration (binned by `merge_tolerance`).
    Configuration,
}

/// What a search did.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SearchStats {
    /// States expanded (successors solved), all grid extensions together.
    pub expanded: usize,
    /// Successor states generated (adjacent configurations found), with repetitions.
    pub generated: usize,
    /// Distinct states reached.
    pub states: usize,
    /// Grid extensions made.
    pub extensions: usize,
    /// Lattice cost of the path found (eq. 3.6 chord sum), metres; +∞ when none.
    pub cost: f64,
}

/// One reached state of the lattice (its node borrowed from the adjacency cache).
struct State<'a> {
    cell: u32,
    node: &'a Node,
    g: f64,
    h: f64,
    parent: u32,
    closed: bool,
}

/// An open-list entry: smallest `f`, then smallest `h`, then first inserted.
#[derive(PartialEq)]
struct Open {
    f: f64,
    h: f64,
    seq: u64,
    state: u32,
    g: f64,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, o: &Self) -> CmpOrdering {
        // BinaryHeap is a max-heap: reverse everything.
        o.f.total_cmp(&self.f)
            .then_with(|| o.h.total_cmp(&self.h))
            .then_with(|| o.seq.cmp(&self.seq))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<CmpOrdering> {
        Some(self.cmp(o))
    }
}

/// Eq. 3.6 between two configurations' significant points (chord sum).
fn step_cost(a: &[Point3<f64>], b: &[Point3<f64>]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (q - p).norm()).sum()
}

enum Outcome {
    Found(Vec<Vec<f64>>, f64),
    Exhausted,
    Stopped(String),
}

/// Scratch memory of one search: a scratch per rayon thread (plus one for the caller).
struct Pool {
    ws: Vec<Mutex<AdjacencyScratch>>,
}

impl Pool {
    fn new(adj: &Adjacency) -> Pool {
        let n = rayon::current_num_threads() + 1;
        Pool {
            ws: (0..n).map(|_| Mutex::new(adj.scratch())).collect(),
        }
    }

    fn solve<'a>(
        &self,
        adj: &'a Adjacency,
        prev_cell: u32,
        prev: &Node,
        cell: u32,
    ) -> Option<&'a Node> {
        let i = rayon::current_thread_index()
            .unwrap_or(self.ws.len() - 1)
            .min(self.ws.len() - 1);
        let mut ws = self.ws[i].lock().unwrap_or_else(|e| e.into_inner());
        adj.solve(&mut ws, prev_cell, prev, cell)
    }
}

/// One best-first search on `adj`'s grid; `expanded` counts across calls.
fn search_grid(
    adj: &Adjacency,
    kind: SearchKind,
    params: &SearchParams,
    control: &RunControl,
    stats: &mut SearchStats,
) -> Outcome {
    let grid = adj.grid();
    let goal_cell = grid.goal_id();
    let goal_pts = adj.goal().points.clone();
    let h_of = |n: &Node| step_cost(&n.points, &goal_pts);
    let prio = |g: f64, h: f64| match kind {
        SearchKind::AStar => g + params.weight * h,
        SearchKind::UniformCost => g,
        SearchKind::Greedy => h,
    };
    let pool = Pool::new(adj);
    let mut states: Vec<State> = Vec::new();
    let mut index: HashMap<(u32, u64), u32> = HashMap::new();
    let mut open = BinaryHeap::new();
    let mut seq = 0u64;
    let start = adj.start();
    let h0 = h_of(start);
    index.insert(params.key(grid.start_id(), &start.q), 0);
    states.push(State {
        cell: grid.start_id(),
        node: start,
        g: 0.0,
        h: h0,
        parent: u32::MAX,
        closed: false,
    });
    open.push(Open {
        f: prio(0.0, h0),
        h: h0,
        seq,
        state: 0,
        g: 0.0,
    });
    let mut nbrs: Vec<(u32, bool)> = Vec::with_capacity(26);
    while let Some(top) = open.pop() {
        let s = top.state as usize;
        if states[s].closed || top.g > states[s].g {
            continue; // stale entry
        }
        if states[s].cell == goal_cell {
            let mut configs = Vec::new();
            let mut k = s as u32;
            while k != u32::MAX {
                configs.push(states[k as usize].node.q.clone());
                k = states[k as usize].parent;
            }
            configs.reverse();
            stats.states += states.len();
            return Outcome::Found(configs, states[s].g);
        }
        if control.cancelled() {
            return Outcome::Stopped("cancelled".into());
        }
        if control.expired() {
            return Outcome::Stopped(control.budget_reason());
        }
        if stats.expanded >= params.max_nodes {
            stats.states += states.len();
            return Outcome::Stopped(format!(
                "node budget of {} expansions exhausted",
                params.max_nodes
            ));
        }
        states[s].closed = true;
        stats.expanded += 1;
        let (cell, node, g) = (states[s].cell, states[s].node, states[s].g);
        nbrs.clear();
        grid.neighbours(cell, &mut nbrs);
        let succ: Vec<Option<&Node>> = nbrs
            .par_iter()
            .map(|&(c, _)| pool.solve(adj, cell, node, c))
            .collect();
        for (&(c, _), n) in nbrs.iter().zip(succ) {
            let Some(n) = n else { continue };
            stats.generated += 1;
            let g2 = g + step_cost(&node.points, &n.points);
            let key = params.key(c, &n.q);
            let id = match index.get(&key) {
                Some(&id) => {
                    let st = &mut states[id as usize];
                    if st.closed || g2 >= st.g {
                        continue;
                    }
                    // Not expanded yet: the cheaper predecessor and its configuration take
                    // the state over (its successors are solved from that one).
                    st.g = g2;
                    st.parent = s as u32;
                    if st.node.q != n.q {
                        st.h = h_of(n);
                        st.node = n;
                    }
                    id
                }
                None => {
                    let id = states.len() as u32;
                    let h = h_of(n);
                    states.push(State {
                        cell: c,
                        node: n,
                        g: g2,
                        h,
                        parent: s as u32,
                        closed: false,
                    });
                    index.insert(key, id);
                    id
                }
            };
            let h = states[id as usize].h;
            seq += 1;
            open.push(Open {
                f: prio(g2, h),
                h,
                seq,
                state: id,
                g: g2,
            });
        }
    }
    stats.states += states.len();
    Outcome::Exhausted
}

/// Plans a path with a graph search over the lattice of adjacent configurations (see the
/// module doc) on the grid `workspace` and with the adjacency solver `adjacency` (those of
/// the path GA). Returns the result (method = [`SearchKind::name`]) and the search
/// statistics.
///
/// Errors: invalid parameters, start or goal invalid. No path within the budgets and the
/// extension budget gives an unsolved result with the reason.
pub fn search_path(
    problem: &PlanningProblem,
    kind: SearchKind,
    params: &SearchParams,
    workspace: &WorkspaceParams,
    adjacency: &AdjacencyParams,
    control: &RunControl,
) -> Result<(PlanResult, SearchStats)> {
    let t0 = Instant::now();
    params.validate()?;
    workspace.validate()?;
    adjacency.validate()?;
    problem.check_configuration("start", &problem.start)?;
    problem.check_configuration("goal", &problem.goal)?;
    let mut result = PlanResult {
        method: kind.method(),
        seed: control.seed,
        threads: rayon::current_num_threads(),
        ..PlanResult::default()
    };
    let mut stats = SearchStats {
        cost: f64::INFINITY,
        ..SearchStats::default()
    };
    let mut grid = initial_grid(problem, workspace)?;
    let finish = |result: PlanResult, configs: Vec<Vec<f64>>| {
        verified_path_result(problem, result, configs, t0)
    };
    if grid.start_id() == grid.goal_id() {
        let adj = Adjacency::new(problem, grid, *adjacency)?;
        let mut ws = adj.scratch();
        if adj.motion_free(&mut ws, &problem.start, &problem.goal) {
            let r = finish(result, vec![problem.start.clone(), problem.goal.clone()])?;
            stats.cost = r.metrics.d_s;
            return Ok((r, stats));
        }
        result.reason =
            Some("start and goal share their tool point and the direct motion collides".into());
        result.metrics.t_c = t0.elapsed().as_secs_f64();
        return Ok((result, stats));
    }
    for ext in 0..=workspace.max_extensions {
        if ext > 0 {
            grid = grid.extended(workspace.extension_cells.max(1), workspace.max_points)?;
            stats.extensions = ext;
        }
        let adj = Adjacency::new(problem, grid.clone(), *adjacency)?;
        match search_grid(&adj, kind, params, control, &mut stats) {
            Outcome::Found(mut configs, cost) => {
                stats.cost = cost;
                let raw = configs.clone();
                if params.refine {
                    refine_path(&adj, &mut configs, params.refine_sweeps, control);
                    let out = finish(result.clone(), configs)?;
                    if out.solved {
                        return Ok((out, stats));
                    }
                }
                // Refinement must never cost a verified path.
                return Ok((finish(result, raw)?, stats));
            }
            Outcome::Stopped(why) => {
                result.interrupted = control.cancelled();
                result.reason = Some(format!(
                    "{why} before the goal was reached ({} states expanded)",
                    stats.expanded
                ));
                result.metrics.t_c = t0.elapsed().as_secs_f64();
                return Ok((result, stats));
            }
            Outcome::Exhausted => {}
        }
    }
    result.reason = Some(format!(
        "no path on the lattice of adjacent configurations: the open list emptied on a grid of \
         {:?} points after {} extension(s) of the workspace ({} states expanded)",
        grid.dims(),
        workspace.max_extensions,
        stats.expanded
    ));
    result.metrics.t_c = t0.elapsed().as_secs_f64();
    Ok((result, stats))
}

/// [`search_path`] without the statistics (the dispatch of [`crate::planner::plan`]).
pub fn plan_search(
    problem: &PlanningProblem,
    kind: SearchKind,
    params: &SearchParams,
    workspace: &WorkspaceParams,
    adjacency: &AdjacencyParams,
    control: &RunControl,
) -> Result<PlanResult> {
    search_path(problem, kind, params, workspace, adjacency, control).map(|r| r.0)
}
