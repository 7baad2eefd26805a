//! Generated benchmark problems in the manner of the thesis' Example 2 (§3.5.1.2: fifty
//! problems with different start and goal configurations and obstacles, after Rubio et al.
//! 2009a). The thesis does not list its fifty problems, so they are generated here from a
//! fixed seed: for the built-in Puma 560, each problem has a start and a goal configuration
//! clear of its obstacles by at least [`MIN_END_CLEARANCE`], one to three obstacles (spheres,
//! cylispheres, plates) of which the first sits on the arm at the joint-space midpoint, and a
//! joint-space straight line from start to goal that collides (so that planning is needed),
//! and proved feasible: a problem is kept only once RRT-Connect ([`pumaga_ga::rrt`], default
//! parameters, seed 0, no time budget, so the proof does not depend on the machine) has found
//! a verified path.

use pumaga_core::collision::{self, MotionOptions};
use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::{Point3, Vector3};
use pumaga_core::robots::puma560;
use pumaga_core::Result;
use pumaga_ga::rrt::{plan_rrt_connect, RrtParams};
use pumaga_ga::{Limits, PlanningProblem, RunControl};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Clearance (m) of the start and goal configurations from every obstacle.
pub const MIN_END_CLEARANCE: f64 = 0.05;

/// Sampling ranges of the generated configurations, degrees (inside Table A.5's limits; the
/// wrist is kept within ±90° as in the thesis' examples).
const RANGES_DEG: [(f64, f64); 6] = [
    (-150.0, 150.0),
    (-200.0, -60.0),
    (-30.0, 200.0),
    (-90.0, 90.0),
    (-90.0, 90.0),
    (-90.0, 90.0),
];

/// One generated problem: its name, the problem and how many candidates were rejected
/// before it was accepted.
pub struct GeneratedProblem {
    pub name: String,
    pub problem: PlanningProblem,
    pub rejected: usize,
}

/// `count` problems generated from `seed` (deterministic). Limits: the Puma's own (torques
/// 140, 180, 140, 80, 80, 40 N·m).
pub fn example2(seed: u64, count: usize) -> Result<Vec<GeneratedProblem>> {
    let model = puma560();
    let bound = collision::MotionBound::new(&model)?;
    let mut d = Data::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let deg = std::f64::consts::PI / 180.0;
    let mut out = Vec::with_capacity(count);
    let opts = MotionOptions {
        self_collision: true,
        ..MotionOptions::default()
    };
    while out.len() < count {
        let mut rejected = 0;
        loop {
            let sample = |rng: &mut ChaCha8Rng| -> Vec<f64> {
                RANGES_DEG
                    .iter()
                    .map(|&(a, b)| rng.random_range(a..b) * deg)
                    .collect()
            };
            let start = sample(&mut rng);
            let goal = sample(&mut rng);
            // Non-trivial motions: the arm joints move at least 60° in all.
            let arm: f64 = (0..3)
                .map(|j| (goal[j] - start[j]).powi(2))
                .sum::<f64>()
                .sqrt();
            if arm < 60.0 * deg {
                rejected += 1;
                continue;
            }
            let mid: Vec<f64> = start
                .iter()
                .zip(&goal)
                .map(|(a, b)| 0.5 * (a + b))
                .collect();
            kinematics::forward_unchecked(&model, &mut d, &mid);
            let sig = &model.significant_points;
            // The first obstacle sits on one of γ2..γ4 at the midpoint; the others near it.
            let anchor = d.points[sig[rng.random_range(1..sig.len())]];
            let n_obstacles = rng.random_range(1..=3);
            let mut obstacles = Vec::with_capacity(n_obstacles);
            for k in 0..n_obstacles {
                let jitter = |rng: &mut ChaCha8Rng, s: f64| {
                    Vector3::new(
                        rng.random_range(-s..s),
                        rng.random_range(-s..s),
                        rng.random_range(-s..s),
                    )
                };
                let c: Point3<f64> = anchor + jitter(&mut rng, if k == 0 { 0.05 } else { 0.35 });
                let o = match rng.random_range(0..3) {
                    0 => Obstacle::sphere(c, rng.random_range(0.08..0.18))?,
                    1 => {
                        let half = rng.random_range(0.15..0.4);
                        let axis = if rng.random_bool(0.5) {
                            Vector3::z()
                        } else {
                            Vector3::new(
                                rng.random_range(-1.0..1.0),
                                rng.random_range(-1.0..1.0),
                                0.0,
                            )
                            .try_normalize(1e-9)
                            .unwrap_or_else(Vector3::x)
                        };
                        Obstacle::capsule(
                            c - axis * half,
                            c + axis * half,
                            rng.random_range(0.06..0.15),
                        )?
                    }
                    _ => {
                        let (a, b) = (rng.random_range(0.15..0.3), rng.random_range(0.15..0.3));
                        // A horizontal or a vertical plate through c.
                        let (u, v) = if rng.random_bool(0.5) {
                            (Vector3::x() * a, Vector3::y() * b)
                        } else {
                            (Vector3::x() * a, Vector3::z() * b)
                        };
                        Obstacle::plate_from_corners(
                            [c - u - v, c + u - v, c + u + v, c - u + v],
                            0.01,
                        )?
                    }
                };
                obstacles.push(o);
            }
            let scene = Scene::new(obstacles)?;
            let clear = |q: &[f64], d: &mut Data| {
                kinematics::forward_unchecked(&model, d, q);
                collision::clearance(&model, d, &scene).distance >= MIN_END_CLEARANCE
                    && collision::self_clearance(&model, d).distance > 0.0
            };
            if !clear(&start, &mut d) || !clear(&goal, &mut d) {
                rejected += 1;
                continue;
            }
            let line =
                collision::motion_is_free(&model, &mut d, &scene, &bound, &start, &goal, &opts)?;
            if line.free {
                rejected += 1;
                continue;
            }
            let limits = Limits::from_model(&model);
            match PlanningProblem::new(model.clone(), scene, start, goal, limits) {
                Ok(problem) if !feasible(&problem)? => rejected += 1,
                Ok(problem) => {
                    out.push(GeneratedProblem {
                        name: format!("example2_{:02}", out.len() + 1),
                        problem,
                        rejected,
                    });
                    break;
                }
                Err(_) => rejected += 1,
            }
        }
    }
    Ok(out)
}

/// True when RRT-Connect proves `problem` feasible (a verified path; see the module
/// documentation).
fn feasible(problem: &PlanningProblem) -> Result<bool> {
    let r = plan_rrt_connect(problem, &RrtParams::default(), &RunControl::seed(0))?;
    Ok(r.solved)
}
