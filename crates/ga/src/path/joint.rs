//! The path GA of §3.2 on joint-space chromosomes, for the problems the workspace grid
//! cannot serve (start and goal on different IK branches, far outside the prism, robots
//! without a closed-form IK).
//!
//! A chromosome is a sequence of configurations from C^i to C^f whose joint-linear motions
//! are all certified free ([`ValidityChecker::motion_valid`]). The initial population comes
//! from the RRT-Connect front end ([`crate::rrt`]): each island runs its own seeded
//! attempts, shortens them, and fills the rest of its population with mutants of them. The
//! operators keep every motion free:
//! - **crossover** at intersection configurations, in the manner of eq. 3.7–3.12: a
//!   configuration of Dad and one of Mom that see each other (free direct motion) join Dad's
//!   head to Mom's tail;
//! - **mutation** (§3.2.1 in joint space): an intermediate configuration moves by a random
//!   step, is deleted when its neighbours see each other, or a random shortcut between two
//!   points of the path is taken;
//! - the objective is eq. 3.6, the summed chord lengths of the significant points, on the
//!   path subdivided so that no joint moves more than [`OBJECTIVE_STEP`] between samples.

use crate::control::RunControl;
use crate::engine::{GaParams, GaProblem, GaRng, Offspring, Termination};
use crate::problem::PlanningProblem;
use crate::rrt::{self, RrtParams};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Point3;
use pumaga_core::validity::{ValidityChecker, ValidityData};
use pumaga_core::{Error, Result};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Largest joint step (radians) between the samples on which the objective is measured.
pub const OBJECTIVE_STEP: f64 = 0.05;

/// Parameters of the joint-space path GA.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JointParams {
    /// The island GA.
    pub ga: GaParams,
    /// RRT-Connect paths each island starts from (the rest of its population are mutants).
    pub seeds_per_island: usize,
    /// The front end's parameters (its `attempts` is not used here: see `seeds_per_island`).
    pub rrt: RrtParams,
    /// Standard deviation of a mutation step, radians.
    pub mutation_sigma: f64,
    /// Probability that a mutation deletes a configuration (when its neighbours see each
    /// other) instead of moving it.
    pub deletion_probability: f64,
    /// Probability that a mutation tries a random shortcut instead of moving a
    /// configuration.
    pub shortcut_probability: f64,
}

impl Default for JointParams {
    fn default() -> Self {
        JointParams {
            ga: GaParams {
                population_size: 8,
                islands: 4,
                migration_count: 2,
                max_generations: 60,
                stall_generations: Some(15),
                stall_tolerance: 1e-6,
                ..GaParams::default()
            },
            seeds_per_island: 2,
            rrt: RrtParams {
                shortcut_trials: 60,
                ..RrtParams::default()
            },
            mutation_sigma: 0.1,
            deletion_probability: 0.2,
            shortcut_probability: 0.3,
        }
    }
}

impl JointParams {
    /// Checks every field; errors name them within this table (`ga.islands`, `rrt.range`).
    pub fn validate(&self) -> Result<()> {
        self.ga.validate().map_err(|e| e.prefixed("ga."))?;
        self.rrt.validate().map_err(|e| e.prefixed("rrt."))?;
        if self.seeds_per_island == 0 {
            return Err(Error::invalid("seeds_per_island", 0, "must be positive"));
        }
        if !(self.mutation_sigma.is_finite() && self.mutation_sigma > 0.0) {
            return Err(Error::invalid(
                "mutation_sigma",
                self.mutation_sigma,
                "must be a positive number of radians",
            ));
        }
        for (name, p) in [
            ("deletion_probability", self.deletion_probability),
            ("shortcut_probability", self.shortcut_probability),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return Err(Error::invalid(name, p, "must be a probability"));
            }
        }
        Ok(())
    }
}

/// A joint-space path chromosome: configurations from C^i to C^f.
pub type JointPath = Vec<Vec<f64>>;

/// A total order of paths (lexicographic on their configurations' values).
fn cmp_paths(a: &JointPath, b: &JointPath) -> std::cmp::Ordering {
    let flat = |p: &JointPath| p.iter().flatten().copied().collect::<Vec<f64>>();
    let (fa, fb) = (flat(a), flat(b));
    fa.iter()
        .zip(&fb)
        .map(|(x, y)| x.total_cmp(y))
        .find(|o| o.is_ne())
        .unwrap_or_else(|| fa.len().cmp(&fb.len()))
}

/// Per-island scratch of the joint-space GA.
pub struct JointScratch {
    data: ValidityData,
    kin: Data,
    /// The island's front-end paths (mutated to fill the population).
    pool: Vec<JointPath>,
    created: usize,
    q: Vec<f64>,
    prev: Vec<Point3<f64>>,
}

/// The joint-space path GA as an engine [`GaProblem`].
pub struct JointPathProblem<'a> {
    pub problem: &'a PlanningProblem,
    pub checker: &'a ValidityChecker,
    pub limits: Vec<(f64, f64)>,
    pub params: JointParams,
    pub control: &'a RunControl,
    /// Start of the plan, and the earliest time (ns after it) a front-end path was found.
    pub t0: Instant,
    pub first_path_ns: AtomicU64,
    /// The front-end path of least joint-space length so far, with that length.
    shortest_seed: Mutex<Option<(f64, JointPath)>>,
}

impl<'a> JointPathProblem<'a> {
    /// The problem's GA over `checker`, started at `t0`.
    pub fn new(
        problem: &'a PlanningProblem,
        checker: &'a ValidityChecker,
        params: JointParams,
        control: &'a RunControl,
        t0: Instant,
    ) -> Self {
        JointPathProblem {
            problem,
            checker,
            limits: problem.joint_ranges(),
            params,
            control,
            t0,
            first_path_ns: AtomicU64::new(u64::MAX),
            shortest_seed: Mutex::new(None),
        }
    }

    /// Keeps `q` if it is the shortest front-end path in joint space so far (ties broken by
    /// the configurations, so that the choice does not depend on the islands' order).
    fn offer_seed(&self, q: &JointPath) {
        let len = rrt::joint_length(q);
        let mut best = self.shortest_seed.lock().unwrap_or_else(|e| e.into_inner());
        let better = match &*best {
            None => true,
            Some((l, p)) => len.total_cmp(l).then_with(|| cmp_paths(q, p)).is_lt(),
        };
        if better {
            *best = Some((len, q.clone()));
        }
    }

    /// Seconds from the plan's start to its first front-end path.
    pub fn t_first(&self) -> Option<f64> {
        let ns = self.first_path_ns.load(Ordering::Relaxed);
        (ns != u64::MAX).then_some(ns as f64 * 1e-9)
    }

    fn valid(&self, ws: &mut JointScratch, a: &[f64], b: &[f64]) -> bool {
        self.checker.motion_valid(&mut ws.data, a, b)
    }

    /// Eq. 3.6 on the subdivided path.
    fn length(&self, ws: &mut JointScratch, g: &JointPath) -> f64 {
        let model = &self.problem.model;
        let sig = &model.significant_points;
        let mut total = 0.0;
        kinematics::forward_unchecked(model, &mut ws.kin, &g[0]);
        ws.prev.clear();
        ws.prev.extend(sig.iter().map(|&i| ws.kin.points[i]));
        for w in g.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            let span = a
                .iter()
                .zip(b)
                .map(|(x, y)| (y - x).abs())
                .fold(0.0, f64::max);
            let n = ((span / OBJECTIVE_STEP).ceil() as usize).clamp(1, 10_000);
            for k in 1..=n {
                let t = k as f64 / n as f64;
                ws.q.clear();
                ws.q.extend(a.iter().zip(b).map(|(x, y)| x + t * (y - x)));
                kinematics::forward_unchecked(model, &mut ws.kin, &ws.q);
                for (p, &i) in ws.prev.iter_mut().zip(sig) {
                    let c = ws.kin.points[i];
                    total += (c - *p).norm();
                    *p = c;
                }
            }
        }
        total
    }

    /// One front-end path for this island, shortened; `None` if the attempt failed.
    fn front_end(&self, ws: &mut JointScratch, rng: &mut GaRng) -> Option<JointPath> {
        let p = &self.params.rrt;
        let (found, _) = rrt::connect(
            self.checker,
            &mut ws.data,
            &self.problem.start,
            &self.problem.goal,
            &self.limits,
            p,
            rng,
            self.control,
        );
        let mut q = found?;
        let ns = self.t0.elapsed().as_nanos().min(u64::MAX as u128 - 1) as u64;
        self.first_path_ns.fetch_min(ns, Ordering::Relaxed);
        rrt::shorten(
            self.checker,
            &mut ws.data,
            &mut q,
            p.shortcut_trials,
            p.shortcut_min_gain,
            rng,
            self.control,
        );
        self.offer_seed(&q);
        Some(q)
    }

    /// Moves configuration `k` of `g` by a random step if both its motions stay free.
    fn perturb(&self, ws: &mut JointScratch, g: &mut JointPath, k: usize, rng: &mut GaRng) -> bool {
        let sigma = self.params.mutation_sigma;
        let mut q = g[k].clone();
        for (v, &(lo, hi)) in q.iter_mut().zip(&self.limits) {
            // A symmetric triangular step of standard deviation sigma.
            let u: f64 = rng.random_range(-1.0..1.0) + rng.random_range(-1.0..1.0);
            *v = (*v + u * sigma * 1.224_744_871_391_589).clamp(lo, hi);
        }
        if self.valid(ws, &g[k - 1], &q) && self.valid(ws, &q, &g[k + 1]) {
            g[k] = q;
            true
        } else {
            false
        }
    }

    /// A random shortcut between two points of `g`, taken when free and shorter.
    fn shortcut(&self, ws: &mut JointScratch, g: &mut JointPath, rng: &mut GaRng) -> bool {
        let n = g.len();
        if n < 3 {
            return false;
        }
        let i = rng.random_range(0..n - 2);
        let j = rng.random_range(i + 2..n);
        let ti: f64 = rng.random_range(0.0..1.0);
        let tj: f64 = rng.random_range(0.0..1.0);
        let lerp = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
            a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect()
        };
        let a = lerp(&g[i], &g[i + 1], ti);
        let b = lerp(&g[j - 1], &g[j], tj);
        if !self.valid(ws, &a, &b) {
            return false;
        }
        let mut out = Vec::with_capacity(n);
        out.extend_from_slice(&g[..=i]);
        out.push(a);
        out.push(b);
        out.extend_from_slice(&g[j..]);
        out.dedup();
        *g = out;
        true
    }
}

impl GaProblem for JointPathProblem<'_> {
    type Genome = JointPath;
    type Scratch = JointScratch;

    fn scratch(&self) -> JointScratch {
        JointScratch {
            data: ValidityData::new(self.checker),
            kin: Data::new(&self.problem.model),
            pool: Vec::new(),
            created: 0,
            q: Vec::with_capacity(self.problem.dof()),
            prev: Vec::new(),
        }
    }

    /// The island's first `seeds_per_island` creations are front-end paths; the others
    /// mutate one of them a few times.
    fn create(&self, ws: &mut JointScratch, rng: &mut GaRng) -> Option<JointPath> {
        ws.created += 1;
        if ws.pool.len() < self.params.seeds_per_island {
            let p = self.front_end(ws, rng)?;
            ws.pool.push(p.clone());
            return Some(p);
        }
        let mut g = ws.pool[rng.random_range(0..ws.pool.len())].clone();
        for _ in 0..3 {
            self.mutate(ws, &mut g, rng);
        }
        Some(g)
    }

    fn evaluate(&self, ws: &mut JointScratch, g: &JointPath) -> f64 {
        if g.len() < 2 {
            return f64::INFINITY;
        }
        self.length(ws, g)
    }

    /// Dad's head up to a configuration that sees one of Mom's, then Mom's tail (and the
    /// other way round for the second child).
    fn crossover(
        &self,
        ws: &mut JointScratch,
        mom: &JointPath,
        dad: &JointPath,
        kid1: &mut JointPath,
        kid2: &mut JointPath,
        rng: &mut GaRng,
    ) -> Offspring {
        let one = self.splice(ws, dad, mom, kid1, rng);
        let two = self.splice(ws, mom, dad, kid2, rng);
        match (one, two) {
            (true, true) => Offspring::Two,
            (true, false) => Offspring::One,
            (false, true) => {
                std::mem::swap(kid1, kid2);
                Offspring::One
            }
            (false, false) => Offspring::None,
        }
    }

    fn mutate(&self, ws: &mut JointScratch, g: &mut JointPath, rng: &mut GaRng) -> bool {
        let n = g.len();
        if n < 3 {
            return self.shortcut(ws, g, rng) || self.insert(ws, g, rng);
        }
        let r: f64 = rng.random_range(0.0..1.0);
        if r < self.params.shortcut_probability {
            return self.shortcut(ws, g, rng);
        }
        let k = rng.random_range(1..n - 1);
        if r < self.params.shortcut_probability + self.params.deletion_probability
            && self.valid(ws, &g[k - 1], &g[k + 1])
        {
            g.remove(k);
            // A path that went out and back: its two ends now meet.
            if g.len() > 2 && g[k - 1] == g[k] {
                g.remove(k);
            }
            return true;
        }
        self.perturb(ws, g, k, rng)
    }

    fn same(&self, a: &JointPath, b: &JointPath) -> bool {
        a == b
    }
}

impl JointPathProblem<'_> {
    /// `a`'s head to configuration i, then `b`'s tail from configuration j, for a random
    /// pair (i, j) whose direct motion is free; up to three pairs are tried, nearest first.
    fn splice(
        &self,
        ws: &mut JointScratch,
        a: &JointPath,
        b: &JointPath,
        kid: &mut JointPath,
        rng: &mut GaRng,
    ) -> bool {
        if a.len() < 2 || b.len() < 2 {
            return false;
        }
        // Candidate junctions: (distance, i, j) with i an intermediate of a or its start,
        // j an intermediate of b or its goal, not both ends.
        let mut cands: Vec<(f64, usize, usize)> = Vec::new();
        for (i, qa) in a[..a.len() - 1].iter().enumerate() {
            for (j, qb) in b.iter().enumerate().skip(1) {
                if i == 0 && j == b.len() - 1 {
                    continue;
                }
                let d: f64 = qa
                    .iter()
                    .zip(qb)
                    .map(|(x, y)| (x - y) * (x - y))
                    .sum::<f64>()
                    .sqrt();
                cands.push((d, i, j));
            }
        }
        if cands.is_empty() {
            return false;
        }
        cands.sort_by(|x, y| x.0.total_cmp(&y.0));
        let keep = cands.len().min(6);
        for _ in 0..3 {
            let (_, i, j) = cands[rng.random_range(0..keep)];
            if self.valid(ws, &a[i], &b[j]) {
                kid.clear();
                kid.extend_from_slice(&a[..=i]);
                kid.extend_from_slice(&b[j..]);
                kid.dedup();
                if kid != a && kid != b {
                    return true;
                }
            }
        }
        false
    }

    /// Inserts a moved midpoint into the first or only motion of a two-configuration path.
    fn insert(&self, ws: &mut JointScratch, g: &mut JointPath, rng: &mut GaRng) -> bool {
        let k = rng.random_range(0..g.len() - 1);
        let mid: Vec<f64> = g[k]
            .iter()
            .zip(&g[k + 1])
            .map(|(a, b)| 0.5 * (a + b))
            .collect();
        g.insert(k + 1, mid);
        if self.perturb(ws, g, k + 1, rng) {
            true
        } else {
            g.remove(k + 1);
            false
        }
    }
}

/// What the joint-space GA found.
#[derive(Debug, Clone, PartialEq)]
pub struct JointOutcome {
    /// The best path, every motion certified free by the checker.
    pub path: JointPath,
    /// Its objective (eq. 3.6 on the subdivided path), metres.
    pub objective: f64,
    /// Seconds from `t0` to the first front-end path.
    pub t_first: Option<f64>,
    /// The shortest front-end path in joint space (RRT-Connect, shortened): the time-optimal
    /// timing of a path favours joint-space length, which the GA's objective does not see.
    pub shortest_seed: Option<JointPath>,
    /// Best objective per island and generation.
    pub history: Vec<Vec<f64>>,
    /// The run was cancelled.
    pub interrupted: bool,
}

/// Runs the joint-space path GA on `problem` (its checker `checker`), seeded by `seed`;
/// `None` when no island could build a front-end path before `control` stopped it or the
/// creation attempts ran out.
pub fn plan_joint(
    problem: &PlanningProblem,
    checker: &ValidityChecker,
    params: &JointParams,
    control: &RunControl,
    seed: u64,
    t0: Instant,
    report: bool,
) -> Result<Option<JointOutcome>> {
    params.validate()?;
    // Unless `report`, progress is left to the GA phase that follows (the grid GA or the
    // trajectory GA).
    let mut quiet = control.clone();
    if !report {
        quiet.progress = None;
    }
    let jp = JointPathProblem::new(problem, checker, *params, &quiet, t0);
    let run = quiet
        .island_ga_seeded(&jp, params.ga, "path (joint space)", true, seed)
        .run();
    match run {
        Ok(r) if r.is_feasible() => Ok(Some(JointOutcome {
            objective: r.best_objective,
            path: r.best,
            t_first: jp.t_first(),
            shortest_seed: jp
                .shortest_seed
                .into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .map(|(_, p)| p),
            history: r.history,
            interrupted: r.termination == Termination::Cancelled,
        })),
        Ok(_) | Err(Error::NoConvergence { .. }) => Ok(None),
        Err(e) => Err(e),
    }
}
