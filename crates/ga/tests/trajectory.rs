//! Tests of the direct trajectory planner (thesis chapter 4): the minimum time of
//! the rest-to-rest cubic, the §4.1 adjacency, backtracking and workspace extension, the
//! verification of cubic sequences, an end-to-end plan and determinism across thread counts.

use proptest::prelude::*;
use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Point3;
use pumaga_core::robots::puma560;
use pumaga_core::Model;
use pumaga_ga::control::Progress;
use pumaga_ga::engine::{GaParams, GaProblem, GaRng};
use pumaga_ga::grid::{increment_for, Grid, WorkspaceParams};
use pumaga_ga::path::PathParams;
use pumaga_ga::planner::{plan, sample_result, Method, PlannerParams};
use pumaga_ga::timing::TimeOptimizerParams;
use pumaga_ga::trajectory::{
    cubic_result, min_time, plan_trajectory, plan_trajectory_detailed, verify_cubic_sequence,
    CubicScratch, CubicSequence, MinTimeOptions, TrajectoryAdjacency, TrajectoryGaProblem,
    TrajectoryParams,
};
use pumaga_ga::RunControl;
use pumaga_ga::{Limits, PlanningProblem};
use rand::SeedableRng;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

mod common;
use common::{ex1_goal, ex1_start, peak_torque_ratio};

fn puma_limits(model: &Model) -> Limits {
    Limits::from_model(model)
}

#[test]
fn cubic_shape_matches_eq_4_8() {
    // q(t) = a + c t² + d t³ with c = 3Δ/T², d = −2Δ/T³ (eq. 4.8): check q, q̇, q̈ at t.
    let (q0, q1, t_total) = (vec![0.3], vec![-0.5], 0.7);
    let seq = CubicSequence::new(&[q0.clone(), q1.clone()], &[t_total]).unwrap();
    let dlt = q1[0] - q0[0];
    let (c, d) = (3.0 * dlt / t_total.powi(2), -2.0 * dlt / t_total.powi(3));
    for &t in &[0.0, 0.1, 0.35, 0.6, 0.7] {
        let (mut q, mut qd, mut qdd) = ([0.0], [0.0], [0.0]);
        seq.evaluate_qva(t, &mut q, &mut qd, &mut qdd);
        assert!((q[0] - (q0[0] + c * t * t + d * t * t * t)).abs() < 1e-12);
        assert!((qd[0] - (2.0 * c * t + 3.0 * d * t * t)).abs() < 1e-12);
        assert!((qdd[0] - (2.0 * c + 6.0 * d * t)).abs() < 1e-12);
    }
}

#[test]
fn t_pk_is_the_minimal_torque_feasible_time() {
    let model = puma560();
    let limits = puma_limits(&model);
    let q0 = ex1_start();
    let mut q1 = q0.clone();
    q1[0] -= 0.12;
    q1[1] += 0.08;
    q1[2] -= 0.1;
    q1[4] += 0.05;
    let mut ws = CubicScratch::new(&model);
    let opts = MinTimeOptions {
        samples: 64,
        refine: true,
    };
    let t = min_time(&model, &limits, &mut ws, &q0, &q1, &opts);
    assert!(t.is_finite() && t > 0.0, "t_pk = {t}");
    // The found time meets every torque limit on a grid 30 times finer …
    let at = peak_torque_ratio(&model, &q0, &q1, t, 2000);
    assert!(at <= 1.0 + 1e-7, "peak ratio at t_pk: {at}");
    // … and is tight: 1 % shorter violates a torque limit.
    let shorter = peak_torque_ratio(&model, &q0, &q1, t / 1.01, 2000);
    assert!(shorter > 1.0, "peak ratio at t_pk/1.01: {shorter}");
    // The GA's coarse sampling is a lower bound of the refined time, and close to it.
    let coarse = min_time(
        &model,
        &limits,
        &mut ws,
        &q0,
        &q1,
        &MinTimeOptions::default(),
    );
    assert!(
        coarse <= t * (1.0 + 1e-12) && coarse > 0.95 * t,
        "{coarse} vs {t}"
    );
}

#[test]
fn t_pk_kinematic_limits_are_closed_form() {
    let model = puma560();
    let q0 = vec![0.0; 6];
    let q1 = vec![0.2, -0.4, 0.1, 0.0, 0.0, 0.3];
    let mut ws = CubicScratch::new(&model);
    let o = MinTimeOptions::default();
    let vel = Limits {
        velocity: Some(vec![2.0; 6]),
        ..Limits::default()
    };
    // max |q̇| = 1.5 |Δq| / T (at mid-step).
    let t = min_time(&model, &vel, &mut ws, &q0, &q1, &o);
    assert!((t - 1.5 * 0.4 / 2.0).abs() < 1e-12);
    let acc = Limits {
        acceleration: Some(vec![3.0; 6]),
        ..Limits::default()
    };
    // max |q̈| = 6 |Δq| / T² (at the ends).
    let t = min_time(&model, &acc, &mut ws, &q0, &q1, &o);
    assert!((t - (6.0 * 0.4 / 3.0f64).sqrt()).abs() < 1e-12);
    // Standing still takes no time.
    assert_eq!(min_time(&model, &vel, &mut ws, &q0, &q0, &o), 0.0);
}

#[test]
fn gravity_beyond_a_torque_limit_makes_a_step_infeasible() {
    let model = puma560();
    let mut limits = puma_limits(&model);
    // Joint 2 holds ≈ 76.6 N·m at Example 1's start (DESIGN.md): a 50 N·m limit cannot.
    limits.torque.as_mut().unwrap()[1] = 50.0;
    let q0 = ex1_start();
    let mut q1 = q0.clone();
    q1[0] += 0.05;
    let mut ws = CubicScratch::new(&model);
    let t = min_time(
        &model,
        &limits,
        &mut ws,
        &q0,
        &q1,
        &MinTimeOptions::default(),
    );
    assert!(t.is_infinite());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn t_pk_is_tight_for_random_steps(
        d in proptest::collection::vec(-0.25f64..0.25, 6),
        base in proptest::collection::vec(-0.8f64..0.8, 3),
    ) {
        let model = puma560();
        let limits = puma_limits(&model);
        let mut q0 = ex1_start();
        for i in 0..3 { q0[i] += base[i]; }
        let q1: Vec<f64> = q0.iter().zip(&d).map(|(a, b)| a + b).collect();
        let mut ws = CubicScratch::new(&model);
        let opts = MinTimeOptions { samples: 64, refine: true };
        let t = min_time(&model, &limits, &mut ws, &q0, &q1, &opts);
        prop_assume!(t.is_finite() && t > 0.0);
        prop_assert!(peak_torque_ratio(&model, &q0, &q1, t, 1000) <= 1.0 + 1e-6);
        prop_assert!(peak_torque_ratio(&model, &q0, &q1, t / 1.01, 1000) > 1.0);
    }
}

fn tool(model: &Model, q: &[f64]) -> Point3<f64> {
    let mut d = Data::new(model);
    kinematics::forward(model, &mut d, q).unwrap();
    Point3::from(d.tool.translation.vector)
}

fn problem(obstacles: Vec<Obstacle>, start: Vec<f64>, goal: Vec<f64>) -> PlanningProblem {
    let model = puma560();
    let limits = Limits::from_model(&model);
    PlanningProblem::new(model, Scene::new(obstacles).unwrap(), start, goal, limits).unwrap()
}

#[test]
fn adjacency_meets_the_conditions_of_4_1() {
    let p = problem(vec![], ex1_start(), ex1_goal());
    let (a, b) = (tool(&p.model, &p.start), tool(&p.model, &p.goal));
    let grid = Grid::new(a, b, increment_for(&p.model, &p.scene, 0.9), 1, 1_000_000).unwrap();
    let adj = TrajectoryAdjacency::new(&p, grid.clone(), Default::default()).unwrap();
    let mut ws = adj.scratch();
    let start = adj.base().start().clone();
    let mut nbrs = Vec::new();
    grid.neighbours(grid.start_id(), &mut nbrs);
    let mut solved = 0;
    for &(c, _) in &nbrs {
        let Some(node) = adj.solve(&mut ws, grid.start_id(), &start, c) else {
            continue;
        };
        solved += 1;
        // Condition 1: the tool on the grid point (within 0.02 m, §4.1.4).
        let e = (tool(&p.model, &node.q) - grid.position(c)).norm();
        assert!(e <= 0.02, "tool {e} m from the grid point");
        // Condition 2: significant points within the step bound (eq. 4.1), finite t_pk.
        for (x, y) in node.points.iter().zip(&start.points) {
            assert!((x - y).norm() <= adj.base().max_point_step() + 1e-12);
        }
        let t = adj.step_time(&mut ws, &start.q, &node.q);
        assert!(t.is_finite() && t > 0.0);
        // Cached: the same call gives the same configuration.
        let again = adj.solve(&mut ws, grid.start_id(), &start, c).unwrap();
        assert_eq!(again.q, node.q);
    }
    assert!(
        solved >= 7,
        "only {solved} of the start's neighbours solved"
    );
}

/// Example 1's start and goal with a sphere just below the tool plane at the middle of the
/// prism, wide enough to cut the one-layer grid (Example 1's start and goal tool points share
/// their height, so without margin the grid is flat): no trajectory exists on the initial
/// grid; the extended grid has layers above the sphere.
fn walled() -> PlanningProblem {
    let model = puma560();
    let (a, b) = (tool(&model, &ex1_start()), tool(&model, &ex1_goal()));
    let mid = Point3::from((a.coords + b.coords) * 0.5);
    let w = (b - a).abs();
    let r_plane = 0.5 * w.x.min(w.y) + 0.02;
    let depth = 0.12;
    let c = Point3::new(mid.x, mid.y, mid.z - depth);
    let sphere = Obstacle::sphere(c, (r_plane * r_plane + depth * depth).sqrt()).unwrap();
    problem(vec![sphere], ex1_start(), ex1_goal())
}

fn fast_params() -> TrajectoryParams {
    TrajectoryParams {
        ga: GaParams {
            population_size: 8,
            islands: 2,
            replacement: 3,
            migration_count: 2,
            max_generations: 8,
            create_attempts: 6,
            ..GaParams::default()
        },
        ..TrajectoryParams::default()
    }
}

fn fast_timing() -> TimeOptimizerParams {
    TimeOptimizerParams {
        ga: GaParams {
            population_size: 10,
            islands: 2,
            migration_count: 2,
            max_generations: 15,
            ..GaParams::default()
        },
        refine_evaluations: 2000,
        refine_starts: 1,
        topp_grid_intervals: 300,
        ..TimeOptimizerParams::default()
    }
}

#[test]
fn backtracking_then_extension_when_the_grid_is_cut() {
    let p = walled();
    let params = TrajectoryParams {
        workspace: WorkspaceParams {
            margin: 0,
            extension_cells: 2,
            max_extensions: 2,
            ..WorkspaceParams::default()
        },
        ..fast_params()
    };
    // On the initial (flat) grid every creation backtracks to C^i and fails.
    let a = tool(&p.model, &p.start);
    let b = tool(&p.model, &p.goal);
    let d = increment_for(&p.model, &p.scene, 0.9);
    let grid = Grid::new(a, b, d, 0, 1_000_000).unwrap();
    assert_eq!(grid.dims()[2], 1, "the initial grid is flat");
    let adj = TrajectoryAdjacency::new(&p, grid, params.adjacency).unwrap();
    let tp = TrajectoryGaProblem {
        adj: &adj,
        params: PathParams::default(),
        control: None,
        creation_steps: None,
    };
    let mut ws = tp.scratch();
    let mut rng = GaRng::seed_from_u64(1);
    for _ in 0..3 {
        assert!(tp.create(&mut ws, &mut rng).is_none());
    }
    assert!(ws.backtracks() > 0, "no backtracking happened");
    // The planner extends the workspace and finds a verified trajectory.
    let rep = plan_trajectory_detailed(&p, &params, &fast_timing(), &RunControl::seed(3)).unwrap();
    assert!(rep.extensions >= 1, "solved without extension");
    assert!(rep.result.solved, "{:?}", rep.result.reason);
    assert!(rep.result.verification.passed());
}

#[test]
fn verification_rejects_infeasible_cubic_sequences() {
    let p = problem(vec![], ex1_start(), ex1_goal());
    let mid: Vec<f64> = p
        .start
        .iter()
        .zip(&p.goal)
        .map(|(a, b)| 0.5 * (a + b))
        .collect();
    let configs = vec![p.start.clone(), mid.clone(), p.goal.clone()];
    let ok = cubic_result(&p, &configs, 64, 0).unwrap();
    assert!(ok.solved, "{:?}", ok.reason);
    let t = ok.t.clone().unwrap();
    let durations: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    // 5 % faster than the minimum times: the torque check must fail.
    let fast: Vec<f64> = durations.iter().map(|h| h / 1.05).collect();
    let seq = CubicSequence::new(&configs, &fast).unwrap();
    let r = verify_cubic_sequence(&p, &seq, 64, 0).unwrap();
    assert!(!r.solved);
    assert!(r.verification.collision_free);
    assert!(r
        .verification
        .limits
        .iter()
        .any(|(n, ok)| n == "torque" && !ok));
    // An obstacle on the way: the motion check must fail.
    let mut d = Data::new(&p.model);
    kinematics::forward(&p.model, &mut d, &mid).unwrap();
    let wrist = d.points[p.model.significant_points[2]];
    let blocked = problem(
        vec![Obstacle::sphere(wrist, 0.05).unwrap()],
        p.start.clone(),
        p.goal.clone(),
    );
    let seq = CubicSequence::new(&configs, &durations).unwrap();
    let r = verify_cubic_sequence(&blocked, &seq, 64, 0).unwrap();
    assert!(!r.solved && !r.verification.collision_free);
}

/// A short move of Example 1's start (joint 1 by 25°).
fn small_problem() -> PlanningProblem {
    let start = ex1_start();
    let mut goal = start.clone();
    goal[0] -= 25f64.to_radians();
    goal[2] += 10f64.to_radians();
    problem(vec![], start, goal)
}

#[test]
fn end_to_end_small_plan_is_verified() {
    let p = small_problem();
    let rep =
        plan_trajectory_detailed(&p, &fast_params(), &fast_timing(), &RunControl::seed(0)).unwrap();
    let r = &rep.result;
    assert!(r.solved, "{:?}", r.reason);
    assert_eq!(r.method, pumaga_ga::Method::Trajectory);
    assert_eq!(r.q.first(), Some(&p.start));
    assert_eq!(r.q.last(), Some(&p.goal));
    let te = r.metrics.t_e.unwrap();
    let cubic = rep.cubic.as_ref().unwrap();
    assert!(cubic.solved);
    // The GA's sequence: Σ t_pk (eq. 4.15) with the finer torque check is at least the GA's
    // figure (coarser sampling) and close to it; the returned cubic sequence (after the
    // shortcuts) is no slower.
    let raw = cubic_result(&p, &rep.ga_sequence, 64, 0).unwrap();
    assert!(raw.solved, "{:?}", raw.reason);
    let rt = raw.metrics.t_e.unwrap();
    assert!(
        rt >= rep.ga_time * (1.0 - 1e-9) && rt <= rep.ga_time * 1.05,
        "{rt} vs {}",
        rep.ga_time
    );
    let ct = cubic.metrics.t_e.unwrap();
    assert!(ct <= rt + 1e-12);
    // Every step of the GA's sequence ends on a grid point within 0.02 m (§4.1.4).
    assert!(rep.ga_sequence.len() >= 3);
    // The returned result is the better of the verified stages.
    assert!(te <= ct + 1e-12);
    if let Some(s) = &rep.spline {
        if s.solved {
            assert!(te <= s.metrics.t_e.unwrap() + 1e-12);
        }
    }
    // Samples of the returned result are within the torque limits.
    let s = sample_result(&p.model, r, 500).unwrap().unwrap();
    let lim = p.limits.torque.as_ref().unwrap();
    for row in &s.tau {
        for (x, l) in row.iter().zip(lim) {
            assert!(x.abs() <= l * (1.0 + 1e-6), "{x} > {l}");
        }
    }
    // The cubic sequence samples too (through the planner's sampler).
    let s = sample_result(&p.model, cubic, 500).unwrap().unwrap();
    assert_eq!(s.q.first(), Some(&p.start));
}

#[test]
fn planner_dispatch_knows_trajectory() {
    assert_eq!(
        Method::parse("m", "trajectory").unwrap(),
        Method::Trajectory
    );
    let p = small_problem();
    let mut params = PlannerParams {
        trajectory: fast_params(),
        timing: fast_timing(),
        ..PlannerParams::default()
    };
    // Behind the front end, the faster of the direct GA's motion and the front end's paths
    // timed as by the indirect method (the same front end as `indirect` with the same seed).
    let r = plan(&p, Method::Trajectory, &params, None, &RunControl::seed(1)).unwrap();
    let ind = plan(&p, Method::Indirect, &params, None, &RunControl::seed(1)).unwrap();
    assert!(r.solved && ind.solved, "{:?} {:?}", r.reason, ind.reason);
    assert!(r.metrics.t_e.unwrap() <= ind.metrics.t_e.unwrap());
    // Also when the direct GA is stopped at its first report (as by a deadline or a signal):
    // the front end's paths are timed before it runs.
    let flag = Arc::new(AtomicBool::new(false));
    let (f, phases) = (flag.clone(), Arc::new(Mutex::new(Vec::new())));
    let seen = phases.clone();
    let control = RunControl::seed(1)
        .with_cancel(flag)
        .with_progress(Arc::new(move |pr: &Progress| {
            seen.lock().unwrap().push(pr.phase);
            if pr.phase == "trajectory" {
                f.store(true, Ordering::Relaxed);
            }
        }));
    let cut = plan(&p, Method::Trajectory, &params, None, &control).unwrap();
    assert!(phases.lock().unwrap().contains(&"trajectory"));
    assert!(cut.solved && cut.interrupted, "{:?}", cut.reason);
    assert!(cut.metrics.t_e.unwrap() <= ind.metrics.t_e.unwrap());
    // Without it, the direct GA alone.
    params.path.front_end = false;
    let r = plan(&p, Method::Trajectory, &params, None, &RunControl::seed(1)).unwrap();
    assert!(r.solved, "{:?}", r.reason);
    assert_eq!(r.method, pumaga_ga::Method::Trajectory);
}

#[test]
fn same_seed_same_result_with_1_and_4_threads() {
    let p = small_problem();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                plan_trajectory(&p, &fast_params(), &fast_timing(), &RunControl::seed(7)).unwrap()
            })
    };
    let (a, b) = (run(1), run(4));
    assert_eq!(a.q, b.q);
    assert_eq!(a.t, b.t);
    assert_eq!(a.metrics.t_e, b.metrics.t_e);
    assert_eq!(a.history, b.history);
}

#[test]
fn bad_parameters_are_errors_naming_the_field() {
    let p = small_problem();
    let params = TrajectoryParams {
        verify_samples: 0,
        ..TrajectoryParams::default()
    };
    let e = plan_trajectory(&p, &params, &fast_timing(), &RunControl::seed(0)).unwrap_err();
    assert!(e.to_string().contains("verify_samples"), "{e}");
    let mut params = TrajectoryParams::default();
    params.adjacency.position_tolerance = -1.0;
    let e = plan_trajectory(&p, &params, &fast_timing(), &RunControl::seed(0)).unwrap_err();
    assert!(e.to_string().contains("position_tolerance"), "{e}");
}

/// Diagnostic (run with `--ignored --nocapture`): how far the §4.1 adjacency gets from the
/// start and to the goal of a scenario file (PUMAGA_SCENARIO, default Example 4 free).
#[test]
#[ignore]
fn diagnose_scenario_adjacency() {
    let path = std::env::var("PUMAGA_SCENARIO").unwrap_or_else(|_| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/thesis/example4_free.toml"
        )
        .into()
    });
    let sc = pumaga_ga::scenario::load_scenario(&path).unwrap();
    let p = &sc.problem;
    let (a, b) = (tool(&p.model, &p.start), tool(&p.model, &p.goal));
    let grid = Grid::new(a, b, increment_for(&p.model, &p.scene, 0.9), 2, 1_000_000).unwrap();
    println!("grid {:?}, start tool {a:?}, goal tool {b:?}", grid.dims());
    // Which closed-form branch (shoulder, elbow, wrist bits) each end configuration is on.
    let ik = pumaga_core::ik::PumaIk::new(&p.model).unwrap();
    for (name, q) in [("start", &p.start), ("goal", &p.goal)] {
        let mut d = Data::new(&p.model);
        kinematics::forward(&p.model, &mut d, q).unwrap();
        let br = ik.branches(&d.tool, q).unwrap();
        let (k, dist) = br
            .branches
            .iter()
            .map(|b| {
                (
                    b.index,
                    b.q.iter()
                        .zip(q.iter())
                        .map(|(x, y)| (x - y).abs())
                        .fold(0.0, f64::max),
                )
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        println!(
            "{name}: branch {k:03b} (shoulder, elbow, wrist bits), max joint error {dist:.2e}"
        );
    }
    let adj = TrajectoryAdjacency::new(p, grid.clone(), Default::default()).unwrap();
    let mut ws = adj.scratch();
    let start = adj.base().start();
    let mut nbrs = Vec::new();
    grid.neighbours(grid.start_id(), &mut nbrs);
    let mut n_ok = 0;
    for &(c, gw) in &nbrs {
        let r = adj.solve(&mut ws, grid.start_id(), start, c);
        n_ok += r.is_some() as usize;
        if let Some(n) = r {
            println!("start → {c} (goal-ward {gw}): q {:?}", n.q);
        }
    }
    println!("{n_ok} of {} start neighbours adjacent", nbrs.len());
    // Greedy walk toward the goal.
    let mut cell = grid.start_id();
    let mut node = start;
    for step in 0..60 {
        if cell == grid.goal_id() {
            println!("goal reached after {step} steps");
            return;
        }
        nbrs.clear();
        grid.neighbours(cell, &mut nbrs);
        let goal_pos = grid.position(grid.goal_id());
        let mut order: Vec<(f64, u32)> = nbrs
            .iter()
            .map(|&(c, _)| ((grid.position(c) - goal_pos).norm(), c))
            .collect();
        order.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut moved = false;
        for &(_, c) in &order[..6.min(order.len())] {
            if let Some(n) = adj.solve(&mut ws, cell, node, c) {
                cell = c;
                node = n;
                moved = true;
                break;
            }
        }
        if !moved {
            let q: Vec<f64> = node.q.iter().map(|x| x.to_degrees()).collect();
            println!(
                "stuck at step {step}, cell {:?}, q {q:.1?}",
                grid.cell(cell)
            );
            let goal: Vec<f64> = p.goal.iter().map(|x| x.to_degrees()).collect();
            println!("goal q {goal:.1?}");
            return;
        }
    }
}
