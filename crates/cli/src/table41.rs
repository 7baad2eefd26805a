//! The comparison of thesis Table 4.1 (§4.1.6): the adjacent-configuration sub-problem of
//! §4.1 solved by the GA solver and by the SQP ([`pumaga_ga::trajectory::sqp`]) on Example 1's environments.
//!
//! **Environments**: one sphere, one cylinder, one plate, two spheres, three spheres (the
//! Example 1 scenario files `example1_sphere1`, `_cyl1`, `_plate1`, `_sphere2`, `_sphere3`),
//! and "a sphere and a cylinder": the first sphere of Table 3.2 (`example1_sphere1`) with
//! the second cylisphere (`example1_cyl2`'s second obstacle, axis x = −0.75, y = 0; the
//! first cylisphere would enclose most of the sphere).
//!
//! **Sub-problems**: for each seed, seeded goal-ward random walks over the initial grid of
//! §4.1.3 from C^i, so that the sub-problems cross the prism and pass the obstacles: each
//! draw steps from the current configuration C^p to one of its grid point's goal-ward
//! neighbours g (the thesis' directions X, Y, Z, XY, XZ, YZ, XYZ; never the goal grid point
//! itself, whose configuration is C^f), each (C^p, g) at most once. Both solvers get the
//! same (C^p, g). The GA solver's answer, when there is one, becomes the next C^p; when it
//! fails, or the walk has no goal-ward neighbour left, the walk restarts from a random
//! configuration reached so far (C^i included). The walk is the GA's and does not depend on
//! the SQP.
//!
//! **Figures** per environment and solver: percentage of convergence (an adjacent
//! configuration accepted by the adjacency's test), the average t_pk of the accepted
//! configurations, the average eq. 4.2 objective of the pairs both solved (a like-for-like
//! comparison), and the average wall-clock time per sub-problem (all draws, single thread).

use pumaga_core::geometry::Scene;
use pumaga_core::Result;
use pumaga_ga::engine::GaRng;
use pumaga_ga::grid::WorkspaceParams;
use pumaga_ga::grid::{config_hash, Node};
use pumaga_ga::path::initial_grid;
use pumaga_ga::scenario::load_scenario;
use pumaga_ga::trajectory::sqp::{objective_4_2, AdjacencySolver};
use pumaga_ga::trajectory::{TrajectoryAdjacency, TrajectoryAdjacencyParams};
use pumaga_ga::PlanningProblem;
use rand::{Rng, SeedableRng};
use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Figures of one solver on one environment.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolverStats {
    /// Sub-problems solved (adjacent configuration accepted).
    pub converged: usize,
    /// Sub-problems attempted.
    pub attempts: usize,
    /// Average t_pk of the accepted configurations, s.
    pub mean_t_pk: f64,
    /// Average eq. 4.2 over the sub-problems both solvers solved.
    pub mean_objective_common: f64,
    /// Average wall-clock time per sub-problem, s.
    pub mean_time: f64,
}

impl SolverStats {
    /// Percentage of convergence.
    pub fn convergence(&self) -> f64 {
        if self.attempts == 0 {
            f64::NAN
        } else {
            100.0 * self.converged as f64 / self.attempts as f64
        }
    }
}

/// One environment of Table 4.1.
#[derive(Debug, Clone, PartialEq)]
pub struct Row41 {
    /// Environment label (as in the thesis).
    pub environment: String,
    /// Sub-problems drawn.
    pub problems: usize,
    /// Sub-problems both solvers solved.
    pub common: usize,
    /// The GA solver (`solver = "ga"`: IK candidates, then the steady-state GA of §4.1.5).
    pub ga: SolverStats,
    /// The SQP (`solver = "sqp"`).
    pub sqp: SolverStats,
}

/// Thesis Table 4.1: (environment, SQP t_motion, t_calc, convergence %, GA t_motion, t_calc,
/// convergence %).
pub const THESIS_TABLE_4_1: [(&str, f64, f64, f64, f64, f64, f64); 6] = [
    ("one sphere", 1.4491, 12.97, 78.6, 0.3581, 16.19, 79.4),
    ("one cylinder", 1.0244, 39.0, 58.6, 0.3478, 17.10, 78.0),
    ("one plate", 1.3608, 16.2, 81.6, 0.3461, 19.38, 78.0),
    ("two spheres", 1.4036, 14.9, 75.4, 0.3432, 10.4, 78.0),
    ("three spheres", 1.5220, 15.1, 79.7, 0.3436, 14.89, 84.0),
    (
        "a sphere and a cylinder",
        1.3608,
        7.8,
        61.1,
        0.3513,
        15.56,
        75.0,
    ),
];

/// The six environments of Table 4.1 built from the Example 1 scenario files in
/// `scenarios` (see the module doc).
pub fn environments(scenarios: &Path) -> Result<Vec<(String, PlanningProblem)>> {
    let load = |f: &str| load_scenario(scenarios.join(format!("{f}.toml"))).map(|s| s.problem);
    let mut out = Vec::new();
    for (label, file) in [
        ("one sphere", "example1_sphere1"),
        ("one cylinder", "example1_cyl1"),
        ("one plate", "example1_plate1"),
        ("two spheres", "example1_sphere2"),
        ("three spheres", "example1_sphere3"),
    ] {
        out.push((label.to_string(), load(file)?));
    }
    let sphere = load("example1_sphere1")?;
    let cyl = load("example1_cyl2")?;
    let scene = Scene::new(vec![
        sphere.scene.obstacles()[0].clone(),
        cyl.scene.obstacles()[1].clone(),
    ])?;
    let mixed = PlanningProblem::with_self_collision(
        sphere.model.clone(),
        scene,
        sphere.start.clone(),
        sphere.goal.clone(),
        sphere.limits.clone(),
        sphere.self_collision,
    )?;
    out.push(("a sphere and a cylinder".to_string(), mixed));
    Ok(out)
}

/// Table 4.1 on `envs` ([`environments`]): `per_seed` sub-problems per seed (see the module
/// doc), both solvers with `params` (its `solver` is overridden).
pub fn table_4_1_on(
    envs: &[(String, PlanningProblem)],
    seeds: &[u64],
    per_seed: usize,
    params: &TrajectoryAdjacencyParams,
) -> Result<Vec<Row41>> {
    let mut rows = Vec::new();
    for (label, problem) in envs {
        let grid = initial_grid(problem, &WorkspaceParams::default())?;
        let (mut ga, mut sqp) = (SolverStats::default(), SolverStats::default());
        let (mut common, mut fo_ga, mut fo_sqp) = (0usize, 0.0, 0.0);
        let (mut tg, mut ts) = (0.0, 0.0);
        for &seed in seeds {
            let ga_adj = TrajectoryAdjacency::new(
                problem,
                grid.clone(),
                TrajectoryAdjacencyParams {
                    solver: AdjacencySolver::Ga,
                    ..*params
                },
            )?;
            let sqp_adj = TrajectoryAdjacency::new(
                problem,
                grid.clone(),
                TrajectoryAdjacencyParams {
                    solver: AdjacencySolver::Sqp,
                    ..*params
                },
            )?;
            let mut wg = ga_adj.scratch();
            let mut ws = sqp_adj.scratch();
            let mut rng = GaRng::seed_from_u64(seed ^ 0x0074_6162_6c65_3431);
            let mut reached: Vec<(u32, &Node)> = vec![(grid.start_id(), ga_adj.base().start())];
            let mut drawn = HashSet::new();
            let mut nbrs = Vec::new();
            let mut count = 0;
            let mut tries = 0;
            let mut current = 0usize;
            while count < per_seed && tries < 50 * per_seed {
                tries += 1;
                let (cell, prev) = reached[current];
                nbrs.clear();
                grid.neighbours(cell, &mut nbrs);
                nbrs.retain(|&(c, gw)| gw && c != grid.goal_id());
                if nbrs.is_empty() {
                    current = rng.random_range(0..reached.len());
                    continue;
                }
                let next = nbrs[rng.random_range(0..nbrs.len())].0;
                if !drawn.insert((cell, config_hash(&prev.q), next)) {
                    current = rng.random_range(0..reached.len());
                    continue;
                }
                count += 1;
                let t0 = Instant::now();
                let a = ga_adj.solve(&mut wg, cell, prev, next);
                tg += t0.elapsed().as_secs_f64();
                let t0 = Instant::now();
                let b = sqp_adj.solve(&mut ws, cell, prev, next);
                ts += t0.elapsed().as_secs_f64();
                ga.attempts += 1;
                sqp.attempts += 1;
                if let Some(n) = &a {
                    ga.converged += 1;
                    ga.mean_t_pk += ga_adj.step_time(&mut wg, &prev.q, &n.q);
                }
                if let Some(n) = &b {
                    sqp.converged += 1;
                    sqp.mean_t_pk += sqp_adj.step_time(&mut ws, &prev.q, &n.q);
                }
                if let (Some(x), Some(y)) = (&a, &b) {
                    common += 1;
                    fo_ga += objective_4_2(&ga_adj, &mut wg, prev, &x.q);
                    fo_sqp += objective_4_2(&sqp_adj, &mut ws, prev, &y.q);
                }
                match a {
                    Some(n) => {
                        reached.push((next, n));
                        current = reached.len() - 1;
                    }
                    None => current = rng.random_range(0..reached.len()),
                }
            }
        }
        for (s, t, fo) in [(&mut ga, tg, fo_ga), (&mut sqp, ts, fo_sqp)] {
            s.mean_t_pk /= s.converged.max(1) as f64;
            s.mean_time = t / s.attempts.max(1) as f64;
            s.mean_objective_common = fo / common.max(1) as f64;
        }
        rows.push(Row41 {
            environment: label.clone(),
            problems: ga.attempts,
            common,
            ga,
            sqp,
        });
    }
    Ok(rows)
}

/// Table 4.1 with the default adjacency parameters, 20 sub-problems per seed, on the
/// environments of [`environments`] read from `scenarios`.
pub fn table_4_1(scenarios: &Path, seeds: &[u64]) -> Result<Vec<Row41>> {
    let envs = environments(scenarios)?;
    table_4_1_on(&envs, seeds, 20, &TrajectoryAdjacencyParams::default())
}

/// Markdown of `rows` with the thesis' figures beside ours.
pub fn table_4_1_markdown(rows: &[Row41]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "| environment | sub-problems | thesis SQP t_pk | pumaga SQP t_pk | thesis GA t_pk | pumaga GA t_pk | thesis SQP t_calc | pumaga SQP t_calc | thesis GA t_calc | pumaga GA t_calc | thesis SQP conv. | pumaga SQP conv. | thesis GA conv. | pumaga GA conv. | eq. 4.2 SQP / GA (both solved) |"
    );
    let _ = writeln!(
        md,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let th = THESIS_TABLE_4_1
            .iter()
            .find(|t| t.0 == r.environment)
            .copied();
        let f = |x: Option<f64>, d: usize| x.map_or("–".into(), |x| format!("{x:.d$}"));
        let ratio = if r.common > 0 && r.ga.mean_objective_common > 0.0 {
            format!(
                "{:.3} ({} pairs)",
                r.sqp.mean_objective_common / r.ga.mean_objective_common,
                r.common
            )
        } else {
            "–".into()
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.4} | {} | {:.4} | {} s | {:.2} ms | {} s | {:.2} ms | {} % | {:.1} % | {} % | {:.1} % | {} |",
            r.environment,
            r.problems,
            f(th.map(|t| t.1), 4),
            r.sqp.mean_t_pk,
            f(th.map(|t| t.4), 4),
            r.ga.mean_t_pk,
            f(th.map(|t| t.2), 2),
            1e3 * r.sqp.mean_time,
            f(th.map(|t| t.5), 2),
            1e3 * r.ga.mean_time,
            f(th.map(|t| t.3), 1),
            r.sqp.convergence(),
            f(th.map(|t| t.6), 1),
            r.ga.convergence(),
            ratio
        );
    }
    md
}
