//! Tests of the GA path planner (thesis §2.4.1, §3.1, §3.2): workspace grid, adjacent
//! configurations, path operators, end-to-end planning, determinism, cancellation, errors.

use pumaga_core::collision::{self, MotionOptions};
use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Point3;
use pumaga_core::robots::puma560;
use pumaga_ga::engine::{GaParams, GaProblem, GaRng, Offspring};
use pumaga_ga::grid::{increment_for, Grid};
use pumaga_ga::grid::{Adjacency, AdjacencyParams, Node};
use pumaga_ga::path::{plan_path, PathGaProblem, PathGenome, PathParams};
use pumaga_ga::result::{path_lengths, verify_path, METRIC_RESOLUTION};
use pumaga_ga::RunControl;
use pumaga_ga::{Limits, PlanningProblem};
use rand::SeedableRng;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

fn deg(v: [f64; 6]) -> Vec<f64> {
    v.iter().map(|x| x.to_radians()).collect()
}

/// Example 1 (Table 3.1) with the first sphere of Table 3.2 when `sphere`.
fn example1(sphere: bool) -> PlanningProblem {
    let obs = if sphere {
        vec![Obstacle::sphere(Point3::new(-0.85, -0.40, 0.50), 0.15).unwrap()]
    } else {
        vec![]
    };
    PlanningProblem::new(
        puma560(),
        Scene::new(obs).unwrap(),
        deg([59.09, -145.38, 13.03, 1.13, 31.68, 0.0]),
        deg([-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]),
        Limits::default(),
    )
    .unwrap()
}

fn tool(problem: &PlanningProblem, q: &[f64]) -> Point3<f64> {
    let mut d = Data::new(&problem.model);
    kinematics::forward(&problem.model, &mut d, q).unwrap();
    Point3::from(d.tool.translation.vector)
}

fn grid_for(problem: &PlanningProblem) -> Grid {
    let d = increment_for(&problem.model, &problem.scene, 0.9);
    Grid::new(
        tool(problem, &problem.start),
        tool(problem, &problem.goal),
        d,
        2,
        1_000_000,
    )
    .unwrap()
}

fn small_params() -> PathParams {
    PathParams {
        ga: GaParams {
            population_size: 10,
            islands: 2,
            replacement: 3,
            migration_count: 2,
            max_generations: 15,
            stall_generations: None,
            ..GaParams::default()
        },
        refine_sweeps: 40,
        // The grid GA of the thesis alone (the joint-space front end has tests of its own).
        front_end: false,
        ..PathParams::default()
    }
}

#[test]
fn grid_counts_follow_eq_2_39_to_2_41() {
    let s = Point3::new(0.0, 0.0, 0.0);
    let g = Point3::new(0.25, -0.5, 0.3);
    let grid = Grid::new(s, g, 0.1, 1, 10_000).unwrap();
    // Pts = 1 + ceil(|Δ| / D): 1 + 3, 1 + 5, 1 + 3.
    assert_eq!(grid.prism_points(), [4, 6, 4]);
    let dl = grid.delta();
    assert!((dl[0] - 0.25 / 3.0).abs() < 1e-12);
    assert!((dl[1] + 0.1).abs() < 1e-12);
    assert!((dl[2] - 0.1).abs() < 1e-12);
    assert_eq!(grid.dims(), [6, 8, 6]);
    assert_eq!(grid.len(), 6 * 8 * 6);
    assert!((grid.position(grid.start_id()) - s).norm() < 1e-12);
    assert!((grid.position(grid.goal_id()) - g).norm() < 1e-12);
    for id in 0..grid.len() as u32 {
        assert_eq!(grid.id(grid.cell(id)), Some(id));
    }
    assert_eq!(grid.id([-2, 0, 0]), None);
    // Start: 7 goal-ward directions (X, Y, Z, XY, XZ, YZ, XYZ) among its 26 neighbours.
    let mut nb = Vec::new();
    grid.neighbours(grid.start_id(), &mut nb);
    assert_eq!(nb.len(), 26);
    assert_eq!(nb.iter().filter(|n| n.1).count(), 7);
    for &(n, gw) in &nb {
        assert!(grid.adjacent(grid.start_id(), n));
        if gw {
            // A goal-ward step never increases any coordinate's distance to the goal.
            let (c, gc) = (grid.cell(n), grid.goal_cell());
            assert!((0..3).all(|a| (gc[a] - c[a]).abs() <= gc[a].abs()));
        }
    }
    // Extension adds k cells per side.
    let e = grid.extended(2, 10_000).unwrap();
    assert_eq!(e.dims(), [10, 12, 10]);
    assert_eq!(e.position(e.goal_id()), grid.position(grid.goal_id()));
    // Too many points is an error naming the workspace.
    assert!(Grid::new(s, g, 1e-4, 1, 10_000).is_err());
    assert!(Grid::new(s, g, -0.1, 1, 10_000).is_err());
}

#[test]
fn flat_prism_has_one_layer_and_margin_cells() {
    let p = example1(false);
    let grid = grid_for(&p);
    // Example 1: the tool points lie at the same height (1.75 mm apart).
    let pts = grid.prism_points();
    assert_eq!(pts[2], 1);
    assert!(pts[0] > 1 && pts[1] > 1);
    assert_eq!(grid.dims()[2], 5);
    assert!((grid.delta()[2] - grid.increment()).abs() < 1e-15);
    // Only X, Y, XY are goal-ward from the start; the layers above and below are reachable.
    let mut nb = Vec::new();
    grid.neighbours(grid.start_id(), &mut nb);
    assert_eq!(nb.iter().filter(|n| n.1).count(), 3);
    assert!(nb.iter().any(|&(n, _)| grid.cell(n)[2] == 1));
    // The goal grid point is within D/4 of the goal tool point.
    let gt = tool(&p, &p.goal);
    assert!((grid.position(grid.goal_id()) - gt).norm() < 0.25 * grid.increment());
    // D = 0.9 × link diameter 0.1 m (the sphere is larger).
    assert!((grid.increment() - 0.09).abs() < 1e-12);
}

fn check_node(p: &PlanningProblem, adj: &Adjacency, prev: &Node, node: &Node, cell: u32) {
    let model = &p.model;
    assert!(model.within_limits(&node.q));
    let mut d = Data::new(model);
    kinematics::forward(model, &mut d, &node.q).unwrap();
    let c = collision::clearance(model, &d, &p.scene).distance;
    assert!(c > 0.0, "clearance {c}");
    let goal = adj.grid().goal_id();
    if cell != goal {
        let e = (d.tool.translation.vector - adj.grid().position(cell).coords).norm();
        assert!(e < 1e-5, "tool {e} m from its grid point");
    } else {
        assert_eq!(node.q, p.goal);
    }
    for (k, &i) in model.significant_points.iter().enumerate() {
        assert!((d.points[i] - prev.points[k]).norm() <= adj.max_point_step() + 1e-12);
        assert!((d.points[i] - node.points[k]).norm() < 1e-12);
    }
    let mut d2 = Data::new(model);
    let m = collision::motion_is_free(
        model,
        &mut d2,
        &p.scene,
        &p.motion_bound,
        &prev.q,
        &node.q,
        &MotionOptions::default(),
    )
    .unwrap();
    assert!(m.free);
    assert!(node
        .q
        .iter()
        .zip(&prev.q)
        .all(|(a, b)| (a - b).abs() <= AdjacencyParams::default().max_joint_step));
}

#[test]
fn adjacent_configurations_meet_the_conditions() {
    let p = example1(true);
    let grid = grid_for(&p);
    for ik_first in [true, false] {
        let params = AdjacencyParams {
            ik_first,
            ..AdjacencyParams::default()
        };
        let adj = Adjacency::new(&p, grid.clone(), params).unwrap();
        let mut ws = adj.scratch();
        let start = adj.start().clone();
        let mut nb = Vec::new();
        grid.neighbours(grid.start_id(), &mut nb);
        let mut found = 0;
        for &(c, _) in &nb {
            if let Some(n) = adj.solve(&mut ws, grid.start_id(), &start, c) {
                check_node(&p, &adj, &start, n, c);
                found += 1;
                // Cached: the same key gives the same value; a fresh solver computes it again
                // identically (a pure function of the key).
                let again = adj.solve(&mut ws, grid.start_id(), &start, c).unwrap();
                assert_eq!(again.q, n.q);
                let fresh = Adjacency::new(&p, grid.clone(), params).unwrap();
                let mut ws2 = fresh.scratch();
                let other = fresh.solve(&mut ws2, grid.start_id(), &start, c).unwrap();
                assert_eq!(other.q, n.q);
            }
        }
        assert!(found >= 3, "ik_first {ik_first}: only {found} adjacent");
    }
}

fn assert_valid_path(p: &PlanningProblem, pp: &PathGaProblem, g: &PathGenome) {
    let grid = pp.adj.grid();
    assert_eq!(g.cells.first(), Some(&grid.start_id()));
    assert_eq!(g.cells.last(), Some(&grid.goal_id()));
    assert_eq!(g.nodes.first().unwrap().q, p.start);
    assert_eq!(g.nodes.last().unwrap().q, p.goal);
    let mut seen = std::collections::HashSet::new();
    for w in g.cells.windows(2) {
        assert!(grid.adjacent(w[0], w[1]));
    }
    for c in &g.cells {
        assert!(seen.insert(*c), "grid point {c} repeated");
    }
    for (k, w) in g.nodes.windows(2).enumerate() {
        check_node(p, pp.adj, w[0], w[1], g.cells[k + 1]);
    }
    let (v, _) = verify_path(p, &g.configs()).unwrap();
    assert!(v.passed());
}

#[test]
fn crossover_and_mutation_keep_paths_valid() {
    let p = example1(true);
    let grid = grid_for(&p);
    let adj = Adjacency::new(&p, grid, AdjacencyParams::default()).unwrap();
    let pp = PathGaProblem {
        adj: &adj,
        params: PathParams::default(),
        control: None,
        creation_steps: None,
    };
    let mut ws = pp.scratch();
    let mut rng = GaRng::seed_from_u64(7);
    let mut pop: Vec<PathGenome> = (0..8)
        .filter_map(|_| pp.create(&mut ws, &mut rng))
        .collect();
    assert!(pop.len() >= 6);
    for g in &pop {
        assert_valid_path(&p, &pp, g);
        assert!(pp.evaluate(&mut ws, g).is_finite());
    }
    let (mut crossed, mut mutated) = (0, 0);
    let mut k1 = PathGenome::default();
    let mut k2 = PathGenome::default();
    for round in 0..40 {
        let (a, b) = (round % pop.len(), (round * 3 + 1) % pop.len());
        match pp.crossover(&mut ws, &pop[a], &pop[b], &mut k1, &mut k2, &mut rng) {
            Offspring::None => {}
            Offspring::One => {
                assert_valid_path(&p, &pp, &k1);
                crossed += 1;
            }
            Offspring::Two => {
                assert_valid_path(&p, &pp, &k1);
                assert_valid_path(&p, &pp, &k2);
                crossed += 2;
            }
        }
        let mut g = pop[a].clone();
        let before = g.clone();
        if pp.mutate(&mut ws, &mut g, &mut rng) {
            assert_ne!(g, before);
            assert_valid_path(&p, &pp, &g);
            mutated += 1;
            pop[a] = g;
        } else {
            assert_eq!(g, before);
        }
    }
    assert!(
        crossed > 0 && mutated > 0,
        "crossed {crossed} mutated {mutated}"
    );
}

#[test]
fn plans_example1_with_one_sphere() {
    let p = example1(true);
    let r = plan_path(&p, &small_params(), &RunControl::seed(1)).unwrap();
    assert!(r.solved, "{:?}", r.reason);
    assert_eq!(r.method, pumaga_ga::Method::Path);
    assert!(r.verification.passed());
    assert!(r.verification.collision_free && r.verification.endpoints_match);
    assert_eq!(r.q.first().unwrap(), &p.start);
    assert_eq!(r.q.last().unwrap(), &p.goal);
    assert!(r.metrics.min_clearance > 0.0);
    assert_eq!(r.metrics.n_configs, r.q.len());
    let (ds, de) = path_lengths(&p.model, &r.q, METRIC_RESOLUTION);
    assert_eq!((ds, de), (r.metrics.d_s, r.metrics.d_e));
    // Above the 3.6605 m optimum of a gradient NLP (DESIGN.md), and reasonable.
    assert!(ds > 3.6 && ds < 4.3, "d_s {ds}");
    assert!(de > 1.4 && de < ds);
    assert_eq!(r.history.len(), 16);
    assert!(r.history.iter().all(|h| h.len() == 2));
    // The GA history never worsens (elitism).
    let best: Vec<f64> = r
        .history
        .iter()
        .map(|h| h.iter().cloned().fold(f64::INFINITY, f64::min))
        .collect();
    assert!(best.windows(2).all(|w| w[1] <= w[0]));
}

#[test]
fn same_result_with_one_and_two_threads() {
    let p = example1(true);
    let params = small_params();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| plan_path(&p, &params, &RunControl::seed(3)).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert!(a.solved && b.solved);
    assert_eq!(a.q, b.q);
    assert_eq!(a.metrics.d_s, b.metrics.d_s);
    assert_eq!(a.history, b.history);
}

#[test]
fn cancelled_run_returns_best_so_far() {
    let p = example1(false);
    // Cancelled once the initial population exists (at its progress report): its best path.
    let flag = Arc::new(AtomicBool::new(false));
    let calls = Arc::new(AtomicUsize::new(0));
    let (c2, f2) = (calls.clone(), flag.clone());
    let control = RunControl::seed(0)
        .with_cancel(flag)
        .with_progress(Arc::new(move |_| {
            c2.fetch_add(1, Ordering::Relaxed);
            f2.store(true, Ordering::Relaxed);
        }));
    let r = plan_path(&p, &small_params(), &control).unwrap();
    assert!(r.interrupted);
    assert!(r.solved, "{:?}", r.reason);
    assert!(r.verification.passed());
    assert_eq!(r.history.len(), 1);
    assert_eq!(calls.load(Ordering::Relaxed), 1);
    // Cancelled before the start: the creations stop too; nothing to return.
    let control = RunControl::seed(0).with_cancel(Arc::new(AtomicBool::new(true)));
    let r = plan_path(&p, &small_params(), &control).unwrap();
    assert!(r.interrupted && !r.solved);
    assert_eq!(r.reason.as_deref(), Some("cancelled"));
}

#[test]
fn errors_and_unsolved_results() {
    // Start in collision: a clear error naming the start.
    let mut p = example1(false);
    let t = tool(&p, &p.start);
    p.scene = Scene::new(vec![Obstacle::sphere(t, 0.05).unwrap()]).unwrap();
    let e = plan_path(&p, &small_params(), &RunControl::seed(0)).unwrap_err();
    assert!(e.to_string().contains("start"), "{e}");
    // Start outside the joint limits.
    let mut p = example1(false);
    p.start[1] = 10.0;
    assert!(plan_path(&p, &small_params(), &RunControl::seed(0)).is_err());
    // Bad parameters name the field.
    let mut prm = small_params();
    prm.deletion_probability = 2.0;
    let e = plan_path(&example1(false), &prm, &RunControl::seed(0)).unwrap_err();
    assert!(e.to_string().contains("deletion_probability"));
    // A wall across the whole prism: no path within the extension budget.
    let mut p = example1(false);
    let wall = Obstacle::plate_from_corners(
        [
            Point3::new(-2.0, 0.0, -1.0),
            Point3::new(-2.0, 0.0, 2.0),
            Point3::new(-0.45, 0.0, 2.0),
            Point3::new(-0.45, 0.0, -1.0),
        ],
        0.01,
    )
    .unwrap();
    p.scene = Scene::new(vec![wall]).unwrap();
    p.check_configuration("start", &p.start.clone()).unwrap();
    p.check_configuration("goal", &p.goal.clone()).unwrap();
    let mut prm = small_params();
    prm.workspace.margin = 0;
    prm.workspace.max_extensions = 0;
    let r = plan_path(&p, &prm, &RunControl::seed(0)).unwrap();
    assert!(!r.solved);
    assert!(r.q.is_empty());
    assert!(
        r.reason.as_deref().unwrap_or("").contains("no path"),
        "{:?}",
        r.reason
    );
}

#[test]
fn params_read_from_json_with_unknown_fields_rejected() {
    let p: PathParams =
        serde_json::from_str(r#"{"ga": {"population_size": 12}, "workspace": {"margin": 3}}"#)
            .unwrap();
    assert_eq!(p.ga.population_size, 12);
    assert_eq!(p.workspace.margin, 3);
    assert!(serde_json::from_str::<PathParams>(r#"{"bogus": 1}"#).is_err());
}

#[test]
fn urdf_robot_uses_the_numerical_ik() {
    let model = pumaga_core::urdf::load_urdf(
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../core/tests/data/ur5_primitives.urdf"),
        None,
        Some("tool0"),
        &pumaga_core::urdf::UrdfOptions::default(),
    )
    .unwrap();
    assert!(pumaga_core::ik::PumaIk::new(&model).is_err());
    let p = PlanningProblem::new(
        model,
        Scene::empty(),
        vec![0.0, -1.2, 1.2, -1.5, -1.5, 0.0],
        vec![0.8, -1.0, 1.0, -1.5, -1.5, 0.3],
        Limits::default(),
    )
    .unwrap();
    let grid = grid_for(&p);
    let adj = Adjacency::new(&p, grid.clone(), AdjacencyParams::default()).unwrap();
    let mut ws = adj.scratch();
    let start = adj.start().clone();
    let mut nb = Vec::new();
    grid.neighbours(grid.start_id(), &mut nb);
    let mut found = 0;
    for &(c, gw) in &nb {
        if let Some(n) = adj.solve(&mut ws, grid.start_id(), &start, c) {
            check_node(&p, &adj, &start, n, c);
            found += gw as usize;
        }
    }
    assert!(found >= 3, "{found} goal-ward neighbours adjacent");
    let r = plan_path(&p, &small_params(), &RunControl::seed(0)).unwrap();
    assert!(r.solved, "{:?}", r.reason);
    assert!(r.metrics.d_e > 0.0);
}

/// The default path (front end and refinement) repeats no configuration, and TOPP-RA times
/// it under velocity and acceleration limits (the README's quick start).
#[test]
fn default_path_has_no_repeated_configuration_and_times_by_topp() {
    let p = example1(true);
    let r = plan_path(&p, &PathParams::default(), &RunControl::seed(0)).unwrap();
    assert!(r.solved, "{:?}", r.reason);
    for (k, w) in r.q.windows(2).enumerate() {
        assert!(
            w[0] != w[1],
            "configurations {k} and {} are the same",
            k + 1
        );
    }
    let mut timed = p.clone();
    timed.limits = Limits {
        velocity: Some(deg([100.0, 95.0, 100.0, 150.0, 130.0, 110.0])),
        acceleration: Some(deg([45.0, 40.0, 75.0, 70.0, 90.0, 80.0])),
        ..Limits::default()
    };
    let params = pumaga_ga::timing::TimeOptimizerParams {
        interpolation: pumaga_ga::timing::Interpolation::Topp,
        ..Default::default()
    };
    let t = pumaga_ga::timing::time_path(&timed, &r.q, &params, &RunControl::seed(0)).unwrap();
    assert!(t.solved, "{:?}", t.reason);
}
