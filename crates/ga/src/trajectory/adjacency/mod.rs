//! Adjacent configurations for trajectory planning (thesis §4.1).
//!
//! C^k is adjacent to C^p (§4.1.1) when both are feasible and
//! 1. C^k's tool point γ4 lies on a grid point one increment from C^p's (within
//!    [`TrajectoryAdjacencyParams::position_tolerance`], 0.02 m as in §4.1.4);
//! 2. the motion C^p → C^k is free of obstacles and no significant point moves more than
//!    2·min r_j (eq. 4.1) — the geometric conditions are those of the path planner,
//!    [`Adjacency::check`] (conservative motion check of the joint segment, which is exactly
//!    the geometric path of the rest-to-rest cubic, joint limits, joint step bound) — and the
//!    rest-to-rest cubic C^p → C^k has a finite minimum time t_pk under the problem's
//!    limits ([`super::cubic::min_time`]: torques by RNEA, closed form per sample);
//! 3. C^k minimises eq. 4.2: `A·t_pk² + B·Σ_i (q_i^f − q_i^k)² + C·Σ_j |γ_j^k − γ_j^p|²`.
//!
//! Candidates, all scored by eq. 4.2 and the best kept: every closed-form IK branch (Puma-like
//! robots) and the numerical pose IK from C^p of the pose made of the grid point and the tool
//! orientation slerped from C^i's to C^f's ([`Adjacency::target_pose`]), and the
//! numerical point IK from C^p (free orientation: the thesis constrains only γ4). When none
//! is adjacent, the steady-state GA of §4.1.5 without duplicates (six joint genes in
//! C^p ± Δq; the seventh gene of the thesis, t_pk, is not searched: for given joints its
//! optimum is the minimum time computed exactly by [`super::cubic::min_time`], so the
//! objective is eq. 4.2 at that time plus a penalty on the tool's distance to the grid point
//! beyond the tolerance). The goal grid point is always C^f itself.
//!
//! Solved adjacencies are cached by (predecessor grid point, grid point, hash of C^p) with
//! a value that is a pure function of the key (the GA is seeded by the key), and the step
//! times t_pk by the pair of configuration hashes: results do not depend on which island
//! asked first (see [`crate::grid::adjacency`]).

pub mod sqp;

use super::cubic::{min_time, CubicScratch, MinTimeOptions};
use crate::engine::{GaParams, GaProblem, GaRng, Offspring, SteadyState};
use crate::grid::adjacency::{
    config_hash, genes_in_interval, mutate_gene, shard, single_point_crossover, Adjacency,
    AdjacencyParams, AdjacencyScratch, Key, Node, NodeCache, SHARDS,
};
use crate::grid::Grid;
use crate::path::StepSolver;
use crate::problem::PlanningProblem;
use pumaga_core::collision;
use pumaga_core::ik::{self, IkScratch, NumIkOptions, PumaIk};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Point3;
use pumaga_core::{Error, Result};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use sqp::{AdjacencySolver, SqpScratch};
use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::RwLock;

/// Parameters of the trajectory adjacency (§4.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrajectoryAdjacencyParams {
    /// Largest significant-point displacement between adjacent configurations (eq. 4.1),
    /// metres; `None`: 2·min obstacle radius, clamped to [3 D, 6 D] (as the path planner).
    pub max_point_step: Option<f64>,
    /// Largest change of any joint between adjacent configurations, rad (m).
    pub max_joint_step: f64,
    /// Tool distance to the grid point accepted (§4.1.4: 0.02 m), metres.
    pub position_tolerance: f64,
    /// Also try the numerical point IK from C^p (free tool orientation).
    pub point_ik: bool,
    /// Use the steady-state GA of §4.1.5 when no IK candidate is adjacent.
    pub ga_fallback: bool,
    /// Use the GA only for goal-ward steps (X, Y, Z, XY, XZ, YZ, XYZ).
    pub ga_goal_ward_only: bool,
    /// Half width Δq of the GA's gene interval around C^p, rad.
    pub delta_q: f64,
    /// A of eq. 4.2 (t_pk², s⁻²).
    pub weight_a: f64,
    /// B of eq. 4.2 (attraction to C^f, rad⁻²).
    pub weight_b: f64,
    /// C of eq. 4.2 (significant-point displacement, m⁻²).
    pub weight_c: f64,
    /// Sampling intervals per step of the torque check of t_pk.
    pub samples: usize,
    /// The steady-state GA of §4.1.5 (duplicates rejected).
    pub ga: GaParams,
    /// Solver of the sub-problem: `"ga"` (IK candidates, then the GA of §4.1.5) or `"sqp"`
    /// (the SQP of §4.1.4, [`super::sqp`]).
    pub solver: AdjacencySolver,
}

impl Default for TrajectoryAdjacencyParams {
    fn default() -> Self {
        TrajectoryAdjacencyParams {
            max_point_step: None,
            max_joint_step: 0.6,
            position_tolerance: 0.02,
            point_ik: true,
            ga_fallback: true,
            ga_goal_ward_only: true,
            delta_q: 0.3,
            weight_a: 1.0,
            weight_b: 1e-3,
            weight_c: 1.0,
            samples: 8,
            ga: GaParams {
                population_size: 12,
                islands: 1,
                replacement: 4,
                crossover_probability: 0.9,
                mutation_probability: 0.3,
                migration_count: 0,
                max_generations: 10,
                create_attempts: 4,
                reject_duplicates: true,
                ..GaParams::default()
            },
            solver: AdjacencySolver::Ga,
        }
    }
}

impl TrajectoryAdjacencyParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        let pos = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(name, v, "must be positive"))
            }
        };
        pos(
            "trajectory.adjacency.position_tolerance",
            self.position_tolerance,
        )?;
        for (name, v) in [
            ("trajectory.adjacency.weight_a", self.weight_a),
            ("trajectory.adjacency.weight_b", self.weight_b),
            ("trajectory.adjacency.weight_c", self.weight_c),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(name, v, "must be a finite number ≥ 0"));
            }
        }
        if self.samples == 0 {
            return Err(Error::invalid(
                "trajectory.adjacency.samples",
                0,
                "must be at least 1",
            ));
        }
        self.base().validate()
    }

    /// The geometric part, as the path planner's parameters.
    fn base(&self) -> AdjacencyParams {
        AdjacencyParams {
            max_point_step: self.max_point_step,
            max_joint_step: self.max_joint_step,
            delta_q: self.delta_q,
            ga: self.ga,
            ..AdjacencyParams::default()
        }
    }
}

/// Per-island scratch memory of [`TrajectoryAdjacency`].
pub struct TrajectoryScratch {
    adj: AdjacencyScratch,
    ik: IkScratch,
    ga: StepGaScratch,
    ssga: SteadyState<Vec<f64>>,
    q: Vec<f64>,
    pub(crate) sqp: SqpScratch,
}

/// Workspace of the fallback GA's evaluation.
pub struct StepGaScratch {
    data: Data,
    cubic: CubicScratch,
}

/// Solver of adjacent configurations for trajectory planning on a grid (§4.1), with
/// thread-safe caches of the adjacencies and of the step times t_pk.
pub struct TrajectoryAdjacency<'p> {
    base: Adjacency<'p>,
    params: TrajectoryAdjacencyParams,
    opts: MinTimeOptions,
    puma: Option<PumaIk>,
    cache: NodeCache,
    times: Vec<RwLock<HashMap<(u64, u64), f64>>>,
}

impl<'p> TrajectoryAdjacency<'p> {
    /// A solver for `problem` on `grid`.
    pub fn new(
        problem: &'p PlanningProblem,
        grid: Grid,
        params: TrajectoryAdjacencyParams,
    ) -> Result<Self> {
        params.validate()?;
        let base = Adjacency::new(problem, grid, params.base())?;
        Ok(TrajectoryAdjacency {
            base,
            params,
            opts: MinTimeOptions {
                samples: params.samples,
                refine: false,
            },
            puma: PumaIk::new(&problem.model).ok(),
            cache: NodeCache::new(),
            times: (0..SHARDS).map(|_| RwLock::new(HashMap::new())).collect(),
        })
    }

    /// The geometric solver (grid, start and goal nodes, motion checks).
    pub fn base(&self) -> &Adjacency<'p> {
        &self.base
    }

    /// The problem.
    pub fn problem(&self) -> &PlanningProblem {
        self.base.problem()
    }

    /// The parameters.
    pub fn params(&self) -> &TrajectoryAdjacencyParams {
        &self.params
    }

    /// Number of cached adjacencies.
    pub fn cache_len(&self) -> usize {
        self.cache.len()
    }

    /// Scratch memory for [`TrajectoryAdjacency::solve`].
    pub fn scratch(&self) -> TrajectoryScratch {
        let m = &self.problem().model;
        TrajectoryScratch {
            adj: self.base.scratch(),
            ik: IkScratch::new(m),
            ga: StepGaScratch {
                data: Data::new(m),
                cubic: CubicScratch::new(m),
            },
            ssga: SteadyState::new(),
            q: vec![0.0; m.dof()],
            sqp: SqpScratch::new(m),
        }
    }

    /// t_pk of the rest-to-rest cubic `a → b` (cached; +∞ when infeasible).
    pub fn step_time(&self, ws: &mut TrajectoryScratch, a: &[f64], b: &[f64]) -> f64 {
        let key = (config_hash(a), config_hash(b));
        let sh = &self.times[shard(key.0 ^ key.1.rotate_left(17))];
        if let Some(t) = sh.read().ok().and_then(|c| c.get(&key).copied()) {
            return t;
        }
        let p = self.problem();
        let t = min_time(&p.model, &p.limits, &mut ws.ga.cubic, a, b, &self.opts);
        if let Ok(mut c) = sh.write() {
            c.insert(key, t);
        }
        t
    }

    /// Eq. 4.2 of the candidate `node` after `prev` with step time `t`.
    fn cost(&self, prev: &Node, node: &Node, t: f64) -> f64 {
        let goal = &self.base.goal().q;
        let p = &self.params;
        let dq: f64 = node
            .q
            .iter()
            .zip(goal)
            .map(|(a, b)| (b - a) * (b - a))
            .sum();
        let dg: f64 = node
            .points
            .iter()
            .zip(&prev.points)
            .map(|(a, b)| (a - b).norm_squared())
            .sum();
        p.weight_a * t * t + p.weight_b * dq + p.weight_c * dg
    }

    /// Conditions 2 (geometric and dynamic) for `q` after `prev`: the node and its t_pk.
    pub fn check(&self, ws: &mut TrajectoryScratch, prev: &Node, q: &[f64]) -> Option<(Node, f64)> {
        let node = self.base.check(&mut ws.adj, prev, q)?;
        let t = self.step_time(ws, &prev.q, q);
        t.is_finite().then_some((node, t))
    }

    /// C^k adjacent to `prev` (at `prev_cell`) with its tool at `cell`, minimising eq. 4.2,
    /// or `None` (cached).
    pub fn solve(
        &self,
        ws: &mut TrajectoryScratch,
        prev_cell: u32,
        prev: &Node,
        cell: u32,
    ) -> Option<&Node> {
        let key = (prev_cell, cell, config_hash(&prev.q));
        self.cache.get_or_solve(key, || {
            let grid = self.base.grid();
            let ga = self.params.ga_fallback
                && (!self.params.ga_goal_ward_only || grid.is_goal_ward(prev_cell, cell));
            match self.params.solver {
                AdjacencySolver::Sqp => sqp::solve_step(self, ws, prev, cell),
                AdjacencySolver::Ga => self.solve_uncached(ws, prev, cell, key, ga),
            }
        })
    }

    fn consider(
        &self,
        ws: &mut TrajectoryScratch,
        prev: &Node,
        q: &[f64],
        best: &mut Option<(f64, Node)>,
    ) {
        if let Some((node, t)) = self.check(ws, prev, q) {
            let c = self.cost(prev, &node, t);
            if best.as_ref().is_none_or(|(b, _)| c < *b) {
                *best = Some((c, node));
            }
        }
    }

    fn solve_uncached(
        &self,
        ws: &mut TrajectoryScratch,
        prev: &Node,
        cell: u32,
        key: Key,
        ga: bool,
    ) -> Option<Node> {
        let problem = self.problem();
        let model = &problem.model;
        if cell == self.base.grid().goal_id() {
            let goal = self.base.goal().q.clone();
            return self.check(ws, prev, &goal).map(|(n, _)| n);
        }
        let target = self.base.target_pose(cell);
        let tp = Point3::from(target.translation.vector);
        let r = self.base.tool_radius();
        if r > 0.0 && problem.scene.closest(&tp, &tp, r).is_some() {
            return None;
        }
        let mut best: Option<(f64, Node)> = None;
        if let Some(puma) = &self.puma {
            if let Ok(sols) = puma.solve(&target, &prev.q) {
                for q in sols.iter() {
                    self.consider(ws, prev, q, &mut best);
                }
            }
        }
        // The numerical pose IK from C^p follows C^p's branch continuously (also where the
        // closed form's angle ranges differ from the joint's, e.g. a joint beyond ±180°).
        {
            let opts = NumIkOptions {
                max_iterations: 60,
                position_tolerance: 1e-7,
                orientation_tolerance: 1e-6,
                ..NumIkOptions::default()
            };
            if let Ok(q) = ik::solve_pose(model, &mut ws.ik, &target, &prev.q, &opts) {
                ws.q.copy_from_slice(q);
                let q = ws.q.clone();
                self.consider(ws, prev, &q, &mut best);
            }
        }
        if self.params.point_ik {
            let opts = NumIkOptions {
                max_iterations: 30,
                position_tolerance: 1e-7,
                ..NumIkOptions::default()
            };
            if let Ok(q) = ik::solve_point(model, &mut ws.ik, &tp, &prev.q, &opts) {
                ws.q.copy_from_slice(q);
                let q = ws.q.clone();
                self.consider(ws, prev, &q, &mut best);
            }
        }
        if best.is_none() && ga {
            return self.solve_ga(ws, prev, tp, key);
        }
        best.map(|(_, n)| n)
    }

    /// The steady-state GA of §4.1.5 (no duplicates), then the best candidates: accepted
    /// as they are when within the tolerance, else polished onto the grid point by the
    /// numerical point IK.
    fn solve_ga(
        &self,
        ws: &mut TrajectoryScratch,
        prev: &Node,
        target: Point3<f64>,
        key: Key,
    ) -> Option<Node> {
        let model = &self.problem().model;
        let dq = self.params.delta_q;
        let (lo, hi): (Vec<f64>, Vec<f64>) = model
            .joints
            .iter()
            .zip(&prev.q)
            .map(|(j, &q)| ((q - dq).max(j.limits.min), (q + dq).min(j.limits.max)))
            .unzip();
        let p = StepGa {
            adj: self,
            prev,
            target,
            lo,
            hi,
        };
        let mut h = std::collections::hash_map::DefaultHasher::new();
        key.hash(&mut h);
        let mut rng = GaRng::seed_from_u64(h.finish() ^ 0x7472_616a);
        if ws
            .ssga
            .initialise(&p, &mut ws.ga, &self.params.ga, &mut rng)
            .is_err()
        {
            return None;
        }
        for _ in 0..self.params.ga.max_generations {
            ws.ssga.step(&p, &mut ws.ga, &mut rng);
        }
        let cands: Vec<Vec<f64>> = ws
            .ssga
            .population()
            .iter()
            .filter(|i| i.objective.is_finite())
            .take(2)
            .map(|i| i.genome.clone())
            .collect();
        let opts = NumIkOptions {
            max_iterations: 60,
            position_tolerance: 1e-7,
            ..NumIkOptions::default()
        };
        let mut best: Option<(f64, Node)> = None;
        for c in cands {
            kinematics::forward_unchecked(model, &mut ws.ga.data, &c);
            let e = (ws.ga.data.tool.translation.vector - target.coords).norm();
            if e <= self.params.position_tolerance {
                self.consider(ws, prev, &c, &mut best);
            } else if let Ok(q) = ik::solve_point(model, &mut ws.ik, &target, &c, &opts) {
                ws.q.copy_from_slice(q);
                let q = ws.q.clone();
                self.consider(ws, prev, &q, &mut best);
            }
        }
        best.map(|(_, n)| n)
    }
}

impl StepSolver for TrajectoryAdjacency<'_> {
    type Ws = TrajectoryScratch;
    fn grid(&self) -> &Grid {
        self.base.grid()
    }
    fn start_node(&self) -> &Node {
        self.base.start()
    }
    fn solve_step(
        &self,
        ws: &mut TrajectoryScratch,
        prev_cell: u32,
        prev: &Node,
        cell: u32,
    ) -> Option<&Node> {
        self.solve(ws, prev_cell, prev, cell)
    }
    fn joins(&self, ws: &mut TrajectoryScratch, prev: &Node, q: &[f64]) -> bool {
        self.check(ws, prev, q).is_some()
    }
}

/// The fallback GA of §4.1.5: six joint genes in C^p ± Δq.
struct StepGa<'a, 'p> {
    adj: &'a TrajectoryAdjacency<'p>,
    prev: &'a Node,
    target: Point3<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl GaProblem for StepGa<'_, '_> {
    type Genome = Vec<f64>;
    type Scratch = StepGaScratch;

    fn scratch(&self) -> StepGaScratch {
        let m = &self.adj.problem().model;
        StepGaScratch {
            data: Data::new(m),
            cubic: CubicScratch::new(m),
        }
    }

    fn create(&self, _ws: &mut StepGaScratch, rng: &mut GaRng) -> Option<Vec<f64>> {
        Some(genes_in_interval(&self.lo, &self.hi, rng))
    }

    /// Eq. 4.2 at the minimum time t_pk, plus a penalty on the tool's distance to the grid
    /// point beyond the tolerance; +∞ in collision, beyond eq. 4.1's point step or when no
    /// duration is dynamically feasible.
    fn evaluate(&self, ws: &mut StepGaScratch, g: &Vec<f64>) -> f64 {
        let a = self.adj;
        let problem = a.problem();
        let model = &problem.model;
        kinematics::forward_unchecked(model, &mut ws.data, g);
        let step = a.base.max_point_step();
        let mut dg = 0.0;
        for (k, &i) in model.significant_points.iter().enumerate() {
            let s = (ws.data.points[i] - self.prev.points[k]).norm();
            if s > step {
                return f64::INFINITY;
            }
            dg += s * s;
        }
        if collision::clearance(model, &ws.data, &problem.scene).distance <= 0.0 {
            return f64::INFINITY;
        }
        let e = (ws.data.tool.translation.vector - self.target.coords).norm();
        let t = min_time(
            model,
            &problem.limits,
            &mut ws.cubic,
            &self.prev.q,
            g,
            &a.opts,
        );
        if !t.is_finite() {
            return f64::INFINITY;
        }
        let p = &a.params;
        let dq: f64 = g
            .iter()
            .zip(&a.base.goal().q)
            .map(|(x, y)| (x - y) * (x - y))
            .sum();
        let excess = (e - p.position_tolerance).max(0.0);
        p.weight_a * t * t
            + p.weight_b * dq
            + p.weight_c * dg
            + 100.0 * excess * excess
            + 10.0 * excess
    }

    fn crossover(
        &self,
        _ws: &mut StepGaScratch,
        mom: &Vec<f64>,
        dad: &Vec<f64>,
        kid1: &mut Vec<f64>,
        kid2: &mut Vec<f64>,
        rng: &mut GaRng,
    ) -> Offspring {
        single_point_crossover(mom, dad, kid1, kid2, rng)
    }

    fn mutate(&self, _ws: &mut StepGaScratch, g: &mut Vec<f64>, rng: &mut GaRng) -> bool {
        mutate_gene(g, &self.lo, &self.hi, rng)
    }

    fn same(&self, a: &Vec<f64>, b: &Vec<f64>) -> bool {
        a == b
    }
}
