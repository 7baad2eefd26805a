//! Adjacent configurations for path planning (thesis §3.1).
//!
//! A configuration C^k is adjacent to C^p when (§3.1.1):
//! 1. its tool point lies on a grid point one increment away from C^p's (the caller picks the
//!    grid point; the tool is placed on it within [`AdjacencyParams::position_tolerance`]);
//! 2. the motion C^p → C^k is free of obstacles — checked with the conservative motion check
//!    [`collision::motion_is_free`] — and every significant point moves at most
//!    `max_point_step` (eq. 3.1: 2·min r_j of the obstacles); pumaga also bounds the largest
//!    joint step (`max_joint_step`) so that an IK branch change cannot pass for a neighbour;
//! 3. C^k minimises eq. 3.2 (significant-point displacement from C^p, plus attraction to C^f).
//!
//! How C^k is obtained (§3.1.3): first the closed-form IK ([`PumaIk`]) of the pose made of the
//! grid point and a tool orientation slerped from C^i's toward C^f's by the grid point's
//! progress along the prism diagonal ([`Grid::progress`]; 1 at the goal, so the last step lands
//! on C^f's orientation), taking the valid branch nearest to C^p that meets the conditions;
//! the goal grid point is always C^f itself. If no branch does, the numerical point IK from
//! C^p (free tool orientation — the orientation is a convenience of the closed form, not a
//! condition of §3.1.1) is tried, and then a small steady-state GA
//! (six genes drawn in the narrowed interval C^p ± Δq of Figure 3.2, single-point crossover,
//! mutation eq. 3.5, objective eq. 3.2 plus a penalty on the tool's distance to the grid
//! point) searches near C^p, and its best is polished onto the grid point with the numerical
//! point IK (by default only for the thesis' goal-ward steps; the detour directions pumaga
//! adds are served by the IK alone, which keeps path creation cheap among obstacles). A grid
//! point closer to an obstacle than the tool capsule's radius is rejected at once. Robots
//! that are not Puma-like use the numerical pose IK ([`ik::solve_pose`]) from
//! C^p in place of the closed form.
//!
//! **Caching and determinism.** The thesis' C^k depends on its predecessor C^p. The cache key
//! is therefore (predecessor grid point, grid point, 64-bit hash of the predecessor
//! configuration's bits), and the value — C^k or "not adjacent" — is a pure function of the
//! key: the closed form is deterministic, and the fallback GA draws its random numbers from a
//! stream seeded by the key. Islands running on different threads may solve the same key
//! concurrently; they compute the same value, so the result never depends on which island
//! came first. Because the IK solution at a grid point depends on C^p only through the branch
//! choice, paths that pass through the same grid point on the same branch carry the very same
//! configuration there: crossover at common grid points and re-solving after a mutation stop
//! as soon as the configurations coincide again, or as soon as the other path's own
//! configuration is adjacent to the new predecessor (an intersection configuration, checked
//! with [`Adjacency::check`], itself a pure function). Two predecessor configurations sharing
//! the 64-bit hash (probability ~2⁻⁶⁴ per pair) would share a cache entry; the final
//! verification of the returned path would catch the consequence.

use crate::grid::Grid;
use crate::problem::PlanningProblem;
use elsa::sync::FrozenMap;
use pumaga_core::collision::{self, MotionOptions};
use pumaga_core::ik::{self, IkScratch, NumIkOptions, PumaIk};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::{Point3, Translation3, UnitQuaternion};
use pumaga_core::{Error, Pose, Result};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::hash::{Hash, Hasher};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

use crate::engine::{GaParams, GaProblem, GaRng, Offspring, SteadyState};

/// Parameters of the adjacent-configuration search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdjacencyParams {
    /// Largest displacement of any significant point between adjacent configurations
    /// (eq. 3.1), metres; `None`: 2·min obstacle radius (half the size of
    /// [`crate::grid::obstacle_size`]), but at least 3 D and at most 6 D.
    pub max_point_step: Option<f64>,
    /// Largest change of any joint between adjacent configurations, rad (m).
    pub max_joint_step: f64,
    /// Tool distance to the grid point accepted, metres.
    pub position_tolerance: f64,
    /// Use the closed-form / numerical IK first (§3.1.3); false = GA only.
    pub ik_first: bool,
    /// Try the numerical point IK from C^p (free tool orientation) when the pose IK gives
    /// no adjacent configuration, before the GA.
    pub point_ik: bool,
    /// Use the steady-state GA when the IK gives no adjacent configuration.
    pub ga_fallback: bool,
    /// Use the GA only for the thesis' goal-ward steps (X, Y, Z, XY, XZ, YZ, XYZ), not for the
    /// detour directions pumaga adds (which the IK alone serves): keeps creation cheap
    /// among obstacles.
    pub ga_goal_ward_only: bool,
    /// Half width Δq of the narrowed gene interval around C^p (Figure 3.2), rad.
    pub delta_q: f64,
    /// Coefficient A of eq. 3.2 (significant-point displacement).
    pub weight_a: f64,
    /// Coefficient B of eq. 3.2 (attraction to C^f).
    pub weight_b: f64,
    /// Parameters of the fallback steady-state GA.
    pub ga: GaParams,
}

impl Default for AdjacencyParams {
    fn default() -> Self {
        AdjacencyParams {
            max_point_step: None,
            max_joint_step: 0.6,
            position_tolerance: 1e-6,
            ik_first: true,
            point_ik: true,
            ga_fallback: true,
            ga_goal_ward_only: true,
            delta_q: 0.3,
            weight_a: 1.0,
            weight_b: 0.01,
            ga: GaParams {
                population_size: 12,
                islands: 1,
                replacement: 4,
                crossover_probability: 0.9,
                mutation_probability: 0.3,
                migration_count: 0,
                max_generations: 10,
                create_attempts: 4,
                ..GaParams::default()
            },
        }
    }
}

impl AdjacencyParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        let pos = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(name, v, "must be positive"))
            }
        };
        if let Some(s) = self.max_point_step {
            pos("adjacency.max_point_step", s)?;
        }
        pos("adjacency.max_joint_step", self.max_joint_step)?;
        pos("adjacency.position_tolerance", self.position_tolerance)?;
        pos("adjacency.delta_q", self.delta_q)?;
        if !(self.weight_a >= 0.0 && self.weight_b >= 0.0) {
            return Err(Error::invalid(
                "adjacency.weight_a/weight_b",
                format!("{} {}", self.weight_a, self.weight_b),
                "must be ≥ 0",
            ));
        }
        self.ga.validate()
    }
}

/// A configuration at a grid point with its significant points (world) and clearance.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Joint values.
    pub q: Vec<f64>,
    /// Significant points γ (model.significant_points order), world.
    pub points: Vec<Point3<f64>>,
    /// Obstacle clearance at `q`, metres.
    pub clearance: f64,
}

/// Per-thread scratch memory of the adjacency solver.
pub struct AdjacencyScratch {
    data: Data,
    data2: Data,
    ik: IkScratch,
    ssga: SteadyState<Vec<f64>>,
    q: Vec<f64>,
}

/// Cache key of an adjacency: (predecessor grid point, grid point, hash of the predecessor
/// configuration).
pub(crate) type Key = (u32, u32, u64);

/// Shards of the solvers' concurrent caches.
pub(crate) const SHARDS: usize = 64;

/// The shard of a cache entry whose key hashes to `h`.
pub(crate) fn shard(h: u64) -> usize {
    (h.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 58) as usize % SHARDS
}

/// Thread-safe, append-only cache of solved adjacencies. Each node is stored once and lent
/// out for the cache's lifetime, so path chromosomes hold plain references: no reference
/// counts that the threads would write to. Sharded by key hash to keep lock contention
/// between islands low; each entry is a once-cell, so a thread that asks for an adjacency
/// another thread is solving waits for it instead of solving it twice.
pub(crate) struct NodeCache {
    shards: Vec<FrozenMap<Key, Box<OnceLock<Option<Node>>>>>,
    solved: AtomicUsize,
}

impl NodeCache {
    pub(crate) fn new() -> Self {
        NodeCache {
            shards: (0..SHARDS).map(|_| FrozenMap::new()).collect(),
            solved: AtomicUsize::new(0),
        }
    }

    /// The cached value of `key`, solved by `solve` on the first request.
    pub(crate) fn get_or_solve(
        &self,
        key: Key,
        solve: impl FnOnce() -> Option<Node>,
    ) -> Option<&Node> {
        let h = key.2 ^ (key.1 as u64).rotate_left(32) ^ key.0 as u64;
        let shard = &self.shards[shard(h)];
        let cell = match shard.get(&key) {
            Some(c) => c,
            None => shard.insert(key, Box::default()),
        };
        cell.get_or_init(|| {
            let v = solve();
            self.solved.fetch_add(1, Ordering::Relaxed);
            v
        })
        .as_ref()
    }

    /// Number of solved adjacencies (adjacent or not).
    pub(crate) fn len(&self) -> usize {
        self.solved.load(Ordering::Relaxed)
    }
}

/// Solver of adjacent configurations on a grid, with a thread-safe cache.
pub struct Adjacency<'p> {
    problem: &'p PlanningProblem,
    grid: Grid,
    params: AdjacencyParams,
    puma: Option<PumaIk>,
    rot_start: UnitQuaternion<f64>,
    rot_goal: UnitQuaternion<f64>,
    max_point_step: f64,
    start: Node,
    goal: Node,
    cache: NodeCache,
    opts: MotionOptions,
    /// Smallest radius of the capsules ending at the tool point: a grid point closer than
    /// this to an obstacle admits no configuration.
    tool_radius: f64,
}

/// 64-bit hash of the bit patterns of `q` (deterministic across runs and threads).
pub fn config_hash(q: &[f64]) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for v in q {
        v.to_bits().hash(&mut h);
    }
    h.finish()
}

impl<'p> Adjacency<'p> {
    /// A solver for `problem` on `grid`.
    pub fn new(problem: &'p PlanningProblem, grid: Grid, params: AdjacencyParams) -> Result<Self> {
        params.validate()?;
        let model = &problem.model;
        let mut d = Data::new(model);
        let node = |q: &[f64], d: &mut Data| -> Result<Node> {
            kinematics::forward(model, d, q)?;
            Ok(Node {
                q: q.to_vec(),
                points: model
                    .significant_points
                    .iter()
                    .map(|&i| d.points[i])
                    .collect(),
                clearance: collision::clearance(model, d, &problem.scene).distance,
            })
        };
        let start = node(&problem.start, &mut d)?;
        let rot_start = UnitQuaternion::from_rotation_matrix(&d.tool.rotation);
        let goal = node(&problem.goal, &mut d)?;
        let rot_goal = UnitQuaternion::from_rotation_matrix(&d.tool.rotation);
        let d_inc = grid.increment();
        let max_point_step = params.max_point_step.unwrap_or_else(|| {
            let r = problem
                .scene
                .obstacles()
                .iter()
                .map(|o| 0.5 * crate::grid::obstacle_size(o))
                .fold(f64::INFINITY, f64::min);
            (2.0 * r).clamp(3.0 * d_inc, 6.0 * d_inc)
        });
        let tool_pt = model.significant_points.last().copied();
        let tool_radius = model
            .segments
            .iter()
            .filter(|sg| Some(sg.a) == tool_pt || Some(sg.b) == tool_pt)
            .map(|sg| sg.radius)
            .fold(f64::INFINITY, f64::min);
        let tool_radius = if tool_radius.is_finite() {
            tool_radius
        } else {
            0.0
        };
        Ok(Adjacency {
            tool_radius,
            problem,
            grid,
            params,
            puma: PumaIk::new(model).ok(),
            rot_start,
            rot_goal,
            max_point_step,
            start,
            goal,
            cache: NodeCache::new(),
            opts: MotionOptions {
                self_collision: problem.self_collision,
                ..MotionOptions::default()
            },
        })
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The problem.
    pub fn problem(&self) -> &PlanningProblem {
        self.problem
    }

    /// The node of C^i (at the start grid point).
    pub fn start(&self) -> &Node {
        &self.start
    }

    /// The node of C^f (at the goal grid point).
    pub fn goal(&self) -> &Node {
        &self.goal
    }

    /// Smallest radius of the capsules ending at the tool point (a grid point closer than
    /// this to an obstacle admits no configuration), metres.
    pub(crate) fn tool_radius(&self) -> f64 {
        self.tool_radius
    }

    /// The significant-point step bound of eq. 3.1 in use, metres.
    pub fn max_point_step(&self) -> f64 {
        self.max_point_step
    }

    /// Number of cached adjacencies.
    pub fn cache_len(&self) -> usize {
        self.cache.len()
    }

    /// Scratch memory for [`Adjacency::solve`].
    pub fn scratch(&self) -> AdjacencyScratch {
        let m = &self.problem.model;
        AdjacencyScratch {
            data: Data::new(m),
            data2: Data::new(m),
            ik: IkScratch::new(m),
            ssga: SteadyState::new(),
            q: vec![0.0; m.dof()],
        }
    }

    /// World tool pose sought at grid point `cell`: its position and the orientation slerped
    /// from C^i's to C^f's by the grid point's progress.
    pub fn target_pose(&self, cell: u32) -> Pose {
        let c = self.grid.cell(cell);
        let s = self.grid.progress(c);
        let r = self.rot_start.slerp(&self.rot_goal, s);
        let p = self.grid.position_of_cell(c);
        Pose::from_parts(Translation3::from(p.coords), r.to_rotation_matrix())
    }

    /// C^k adjacent to `prev` (at grid point `prev_cell`) with its tool at grid point `cell`,
    /// or `None` (cached; see the module doc).
    pub fn solve(
        &self,
        ws: &mut AdjacencyScratch,
        prev_cell: u32,
        prev: &Node,
        cell: u32,
    ) -> Option<&Node> {
        let key = (prev_cell, cell, config_hash(&prev.q));
        self.cache.get_or_solve(key, || {
            let ga = self.params.ga_fallback
                && (!self.params.ga_goal_ward_only || self.grid.is_goal_ward(prev_cell, cell));
            self.solve_uncached(ws, prev, cell, key, ga)
        })
    }

    /// Conditions 2 (and limits) for the candidate `q` after `prev`: joint limits, joint step,
    /// significant-point step (eq. 3.1), clearance > 0 and the conservative motion check.
    /// Returns the node when adjacent. `q` must already put the tool on the grid point.
    pub fn check(&self, ws: &mut AdjacencyScratch, prev: &Node, q: &[f64]) -> Option<Node> {
        let model = &self.problem.model;
        if !model.within_limits(q) {
            return None;
        }
        if q.iter()
            .zip(&prev.q)
            .any(|(a, b)| (a - b).abs() > self.params.max_joint_step)
        {
            return None;
        }
        kinematics::forward_unchecked(model, &mut ws.data, q);
        for (k, &i) in model.significant_points.iter().enumerate() {
            if (ws.data.points[i] - prev.points[k]).norm() > self.max_point_step {
                return None;
            }
        }
        let c = collision::clearance(model, &ws.data, &self.problem.scene).distance;
        if c <= self.opts.tolerance {
            return None;
        }
        let points = model
            .significant_points
            .iter()
            .map(|&i| ws.data.points[i])
            .collect();
        let m = collision::motion_is_free(
            model,
            &mut ws.data2,
            &self.problem.scene,
            &self.problem.motion_bound,
            &prev.q,
            q,
            &self.opts,
        )
        .ok()?;
        if !m.free {
            return None;
        }
        Some(Node {
            q: q.to_vec(),
            points,
            clearance: c,
        })
    }

    /// True when the joint-linear motion a → b is collision-free (conservative check).
    pub fn motion_free(&self, ws: &mut AdjacencyScratch, a: &[f64], b: &[f64]) -> bool {
        collision::motion_is_free(
            &self.problem.model,
            &mut ws.data2,
            &self.problem.scene,
            &self.problem.motion_bound,
            a,
            b,
            &self.opts,
        )
        .map(|m| m.free)
        .unwrap_or(false)
    }

    fn solve_uncached(
        &self,
        ws: &mut AdjacencyScratch,
        prev: &Node,
        cell: u32,
        key: Key,
        ga: bool,
    ) -> Option<Node> {
        if cell == self.grid.goal_id() {
            // The last step lands exactly on C^f.
            return self.check(ws, prev, &self.goal.q.clone());
        }
        let target = self.target_pose(cell);
        let model = &self.problem.model;
        let tp = Point3::from(target.translation.vector);
        if self.tool_radius > 0.0
            && self
                .problem
                .scene
                .closest(&tp, &tp, self.tool_radius)
                .is_some()
        {
            return None; // the tool capsule cannot reach this grid point
        }
        if self.params.ik_first {
            if let Some(puma) = &self.puma {
                if let Ok(sols) = puma.solve(&target, &prev.q) {
                    for q in sols.iter() {
                        if let Some(n) = self.check(ws, prev, q) {
                            return Some(n);
                        }
                    }
                }
            } else {
                let opts = NumIkOptions {
                    max_iterations: 60,
                    position_tolerance: 1e-7,
                    orientation_tolerance: 1e-6,
                    ..NumIkOptions::default()
                };
                if let Ok(q) = ik::solve_pose(model, &mut ws.ik, &target, &prev.q, &opts) {
                    ws.q.copy_from_slice(q);
                    let q = ws.q.clone();
                    if let Some(n) = self.check(ws, prev, &q) {
                        return Some(n);
                    }
                }
                let p = Point3::from(target.translation.vector);
                if let Ok(q) = ik::solve_point(model, &mut ws.ik, &p, &prev.q, &opts) {
                    ws.q.copy_from_slice(q);
                    let q = ws.q.clone();
                    if let Some(n) = self.check(ws, prev, &q) {
                        return Some(n);
                    }
                }
            }
        }
        // The tool orientation is a convenience of the closed form, not a condition of §3.1.1:
        // before the GA, the numerical point IK from C^p (the nearest configuration that puts
        // the tool on the grid point, free orientation).
        if self.params.point_ik {
            let opts = NumIkOptions {
                max_iterations: 30,
                position_tolerance: 1e-7,
                ..NumIkOptions::default()
            };
            if let Ok(q) = ik::solve_point(model, &mut ws.ik, &tp, &prev.q, &opts) {
                ws.q.copy_from_slice(q);
                let q = ws.q.clone();
                if let Some(n) = self.check(ws, prev, &q) {
                    return Some(n);
                }
            }
        }
        if ga {
            return self.solve_ga(ws, prev, &target, key);
        }
        None
    }

    /// The steady-state GA of §3.1.3, then the numerical point IK onto the grid point.
    fn solve_ga(
        &self,
        ws: &mut AdjacencyScratch,
        prev: &Node,
        target: &Pose,
        key: Key,
    ) -> Option<Node> {
        let model = &self.problem.model;
        let n = model.dof();
        let (lo, hi): (Vec<f64>, Vec<f64>) = model
            .joints
            .iter()
            .zip(&prev.q)
            .map(|(j, &q)| {
                (
                    (q - self.params.delta_q).max(j.limits.min),
                    (q + self.params.delta_q).min(j.limits.max),
                )
            })
            .unzip();
        let p = AdjGa {
            adj: self,
            prev,
            target: Point3::from(target.translation.vector),
            lo,
            hi,
        };
        let mut h = std::collections::hash_map::DefaultHasher::new();
        key.hash(&mut h);
        let mut rng = GaRng::seed_from_u64(h.finish());
        let mut data = Data::new(model);
        if ws
            .ssga
            .initialise(&p, &mut data, &self.params.ga, &mut rng)
            .is_err()
        {
            return None;
        }
        for _ in 0..self.params.ga.max_generations {
            ws.ssga.step(&p, &mut data, &mut rng);
        }
        // Candidates best first; polish each onto the grid point.
        let opts = NumIkOptions {
            max_iterations: 60,
            position_tolerance: 1e-7,
            ..NumIkOptions::default()
        };
        let cands: Vec<Vec<f64>> = ws
            .ssga
            .population()
            .iter()
            .filter(|i| i.objective.is_finite())
            .take(2)
            .map(|i| i.genome.clone())
            .collect();
        for c in cands {
            if let Ok(q) = ik::solve_point(model, &mut ws.ik, &p.target, &c, &opts) {
                let q = q.to_vec();
                debug_assert_eq!(q.len(), n);
                if let Some(node) = self.check(ws, prev, &q) {
                    return Some(node);
                }
            }
        }
        None
    }
}

/// The fallback GA problem: six genes in the narrowed interval around C^p.
struct AdjGa<'a, 'p> {
    adj: &'a Adjacency<'p>,
    prev: &'a Node,
    target: Point3<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl GaProblem for AdjGa<'_, '_> {
    type Genome = Vec<f64>;
    type Scratch = Data;

    fn scratch(&self) -> Data {
        Data::new(&self.adj.problem.model)
    }

    /// Genes drawn in the narrowed interval (eq. 3.4).
    fn create(&self, _ws: &mut Data, rng: &mut GaRng) -> Option<Vec<f64>> {
        Some(genes_in_interval(&self.lo, &self.hi, rng))
    }

    /// Eq. 3.2 plus a penalty on the tool's distance to the grid point; +∞ in collision or
    /// beyond the point step of eq. 3.1.
    fn evaluate(&self, d: &mut Data, g: &Vec<f64>) -> f64 {
        let a = self.adj;
        let model = &a.problem.model;
        kinematics::forward_unchecked(model, d, g);
        let mut f = 0.0;
        for (k, &i) in model.significant_points.iter().enumerate() {
            let s = (d.points[i] - self.prev.points[k]).norm();
            if s > a.max_point_step {
                return f64::INFINITY;
            }
            f += a.params.weight_a * s * s;
        }
        f += a.params.weight_b
            * g.iter()
                .zip(&a.goal.q)
                .map(|(x, y)| (x - y) * (x - y))
                .sum::<f64>();
        let e = (d.tool.translation.vector - self.target.coords).norm();
        f += 100.0 * e * e + 10.0 * e;
        if collision::clearance(model, d, &a.problem.scene).distance <= 0.0 {
            return f64::INFINITY;
        }
        f
    }

    /// Single-point crossover (Figure 3.3).
    fn crossover(
        &self,
        _ws: &mut Data,
        mom: &Vec<f64>,
        dad: &Vec<f64>,
        kid1: &mut Vec<f64>,
        kid2: &mut Vec<f64>,
        rng: &mut GaRng,
    ) -> Offspring {
        single_point_crossover(mom, dad, kid1, kid2, rng)
    }

    /// Eq. 3.5 on one random gene: gene += u·(RV − RV), with u ∈ [0, 1] and the RVs drawn in
    /// the narrowed interval, clamped into it.
    fn mutate(&self, _ws: &mut Data, g: &mut Vec<f64>, rng: &mut GaRng) -> bool {
        mutate_gene(g, &self.lo, &self.hi, rng)
    }
}

/// Genes drawn uniformly in the narrowed interval `[lo, hi]` (eq. 3.4).
pub(crate) fn genes_in_interval(lo: &[f64], hi: &[f64], rng: &mut GaRng) -> Vec<f64> {
    lo.iter()
        .zip(hi)
        .map(|(&l, &h)| if h > l { rng.random_range(l..=h) } else { l })
        .collect()
}

/// Single-point crossover of two real chromosomes (Figure 3.3).
pub(crate) fn single_point_crossover(
    mom: &[f64],
    dad: &[f64],
    kid1: &mut Vec<f64>,
    kid2: &mut Vec<f64>,
    rng: &mut GaRng,
) -> Offspring {
    let n = mom.len();
    if n < 2 {
        return Offspring::None;
    }
    let c = rng.random_range(1..n);
    kid1.clear();
    kid1.extend_from_slice(&mom[..c]);
    kid1.extend_from_slice(&dad[c..]);
    kid2.clear();
    kid2.extend_from_slice(&dad[..c]);
    kid2.extend_from_slice(&mom[c..]);
    Offspring::Two
}

/// Eq. 3.5 on one random gene: gene += u·(RV − RV), with u ∈ [0, 1] and the RVs drawn in
/// `[lo, hi]`, clamped into it. False when that gene's interval is empty.
pub(crate) fn mutate_gene(g: &mut [f64], lo: &[f64], hi: &[f64], rng: &mut GaRng) -> bool {
    let i = rng.random_range(0..g.len());
    let (l, h) = (lo[i], hi[i]);
    if h <= l {
        return false;
    }
    let u: f64 = rng.random_range(0.0..=1.0);
    let a = rng.random_range(l..=h);
    let b = rng.random_range(l..=h);
    g[i] = (g[i] + u * (a - b)).clamp(l, h);
    true
}
