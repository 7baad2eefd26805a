//! Tests of the SQP solver of the §4.1 adjacency sub-problem (thesis §4.1.4).

use proptest::prelude::*;
use pumaga_core::collision;
use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Point3;
use pumaga_core::robots::puma560;
use pumaga_core::Model;
use pumaga_ga::grid::Node;
use pumaga_ga::grid::{increment_for, Grid};
use pumaga_ga::planner::{plan, Method};
use pumaga_ga::scenario::load_scenario;
use pumaga_ga::trajectory::sqp::objective_4_2;
use pumaga_ga::trajectory::{
    sqp_adjacent, AdjacencySolver, SqpOptions, SqpStart, TrajectoryAdjacency,
    TrajectoryAdjacencyParams,
};
use pumaga_ga::{Limits, PlanningProblem, RunControl};
use std::path::PathBuf;

mod common;
use common::{ex1_goal, ex1_start, peak_torque_ratio};

fn tool(model: &Model, q: &[f64]) -> Point3<f64> {
    let mut d = Data::new(model);
    kinematics::forward(model, &mut d, q).unwrap();
    Point3::from(d.tool.translation.vector)
}

fn problem(obstacles: Vec<Obstacle>) -> PlanningProblem {
    let model = puma560();
    let limits = Limits::from_model(&model);
    PlanningProblem::new(
        model,
        Scene::new(obstacles).unwrap(),
        ex1_start(),
        ex1_goal(),
        limits,
    )
    .unwrap()
}

fn grid(p: &PlanningProblem) -> Grid {
    let (a, b) = (tool(&p.model, &p.start), tool(&p.model, &p.goal));
    Grid::new(a, b, increment_for(&p.model, &p.scene, 0.9), 1, 1_000_000).unwrap()
}

fn sqp_params() -> TrajectoryAdjacencyParams {
    TrajectoryAdjacencyParams {
        solver: AdjacencySolver::Sqp,
        ..TrajectoryAdjacencyParams::default()
    }
}

/// Every constraint of the sub-problem checked independently of the solver: tool within the
/// tolerance by forward kinematics, joint limits and joint step, significant-point step,
/// clearance by the core distance and by parry-backed obstacles at C^k and along the motion
/// (dense samples), and torque feasibility at t_pk by full RNEA (the solver's sampling has 8
/// intervals; a dense check may exceed it slightly between samples, hence 2 %).
fn assert_feasible(adj: &TrajectoryAdjacency, prev: &Node, target: &Point3<f64>, q: &[f64]) {
    let p = adj.problem();
    let m = &p.model;
    let e = (tool(m, q) - target).norm();
    assert!(e <= adj.params().position_tolerance, "tool {e} m from g");
    assert!(m.within_limits(q), "outside joint limits: {q:?}");
    for (a, b) in q.iter().zip(&prev.q) {
        assert!((a - b).abs() <= adj.params().max_joint_step + 1e-12);
    }
    let mut d = Data::new(m);
    kinematics::forward(m, &mut d, q).unwrap();
    for (k, &i) in m.significant_points.iter().enumerate() {
        assert!((d.points[i] - prev.points[k]).norm() <= adj.base().max_point_step() + 1e-12);
    }
    for k in 0..=200 {
        let s = k as f64 / 200.0;
        let qs: Vec<f64> = prev.q.iter().zip(q).map(|(a, b)| a + s * (b - a)).collect();
        kinematics::forward(m, &mut d, &qs).unwrap();
        let c = collision::clearance(m, &d, &p.scene).distance;
        assert!(c > 0.0, "collision at s = {s}: clearance {c}");
        assert!(collision::self_clearance(m, &d).distance > 0.0);
    }
    let mut ws = adj.scratch();
    let t = adj.step_time(&mut ws, &prev.q, q);
    assert!(t.is_finite() && t > 0.0);
    let r = peak_torque_ratio(m, &prev.q, q, t, 400);
    assert!(r <= 1.02, "torque ratio {r} at t_pk = {t}");
    assert!(
        peak_torque_ratio(m, &prev.q, q, 0.9 * t, 400) > 1.0,
        "t_pk not minimal"
    );
}

#[test]
fn sqp_answers_satisfy_every_constraint_and_compare_with_the_ga() {
    for obstacles in [
        vec![],
        vec![Obstacle::sphere(Point3::new(-0.85, -0.40, 0.50), 0.15).unwrap()],
    ] {
        let p = problem(obstacles.clone());
        let g = grid(&p);
        let ga = TrajectoryAdjacency::new(&p, g.clone(), Default::default()).unwrap();
        let sqp = TrajectoryAdjacency::new(&p, g.clone(), sqp_params()).unwrap();
        let mut wg = ga.scratch();
        let mut ws = sqp.scratch();
        let start = sqp.base().start().clone();
        let mut nbrs = Vec::new();
        g.neighbours(g.start_id(), &mut nbrs);
        let (mut n_sqp, mut n_ga) = (0, 0);
        for &(c, goal_ward) in &nbrs {
            if !goal_ward {
                continue;
            }
            let target = g.position(c);
            let a = ga.solve(&mut wg, g.start_id(), &start, c);
            let o = sqp_adjacent(&sqp, &mut ws, &start, &target, &SqpOptions::default());
            eprintln!(
                "{} obstacles, cell {c}: sqp {:?} it {} t {:.4} f {:.5} viol {:.2e} accepted {}; ga {}",
                obstacles.len(),
                o.status,
                o.iterations,
                o.t_pk,
                o.objective,
                o.max_violation,
                o.node.is_some(),
                a.as_ref()
                    .map(|n| format!("f {:.5}", objective_4_2(&ga, &mut wg, &start, &n.q)))
                    .unwrap_or("-".into())
            );
            if let Some(node) = &o.node {
                n_sqp += 1;
                assert_feasible(&sqp, &start, &target, &node.q);
                // Through the adjacency hook: the same answer (cached).
                let h = sqp.solve(&mut ws, g.start_id(), &start, c).unwrap();
                assert_eq!(h.q, node.q);
            }
            if let Some(n) = &a {
                n_ga += 1;
                if obstacles.is_empty() {
                    let fg = objective_4_2(&ga, &mut wg, &start, &n.q);
                    let node = o.node.as_ref().expect("SQP converges without obstacles");
                    let fs = objective_4_2(&sqp, &mut ws, &start, &node.q);
                    assert!(fs <= 1.5 * fg, "SQP objective {fs} > 1.5 × GA {fg}");
                }
            }
        }
        // Example 1's start and goal tool points share their height: three goal-ward
        // neighbours (X, Y, XY) on the flat initial grid.
        assert!(n_ga >= 1 && n_sqp >= 1, "ga {n_ga}, sqp {n_sqp}");
        if obstacles.is_empty() {
            assert_eq!(
                n_sqp, n_ga,
                "without obstacles SQP solves what the GA solves"
            );
        }
    }
}

#[test]
fn sqp_from_the_previous_configuration_also_converges_without_obstacles() {
    let p = problem(vec![]);
    let g = grid(&p);
    let sqp = TrajectoryAdjacency::new(&p, g.clone(), sqp_params()).unwrap();
    let mut ws = sqp.scratch();
    let start = sqp.base().start().clone();
    let mut nbrs = Vec::new();
    g.neighbours(g.start_id(), &mut nbrs);
    let opts = SqpOptions {
        start: SqpStart::Previous,
        ..SqpOptions::default()
    };
    let mut ok = 0;
    for &(c, _) in nbrs.iter().filter(|n| n.1) {
        let target = g.position(c);
        let o = sqp_adjacent(&sqp, &mut ws, &start, &target, &opts);
        eprintln!(
            "from C^p: {:?} it {} accepted {}",
            o.status,
            o.iterations,
            o.node.is_some()
        );
        if let Some(n) = &o.node {
            assert_feasible(&sqp, &start, &target, &n.q);
            ok += 1;
        }
    }
    assert!(ok >= 1);
}

fn scenarios() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/thesis")
}

#[test]
fn solver_key_is_parsed_and_a_bad_value_names_the_key() {
    let base = std::fs::read_to_string(scenarios().join("example1_sphere1.toml")).unwrap();
    let with = |v: &str| {
        format!("{base}\n[planner.trajectory.adjacency]\nsolver = {v}\n")
            .replace("method = \"path\"", "method = \"trajectory\"")
    };
    let dir = scenarios();
    let s = pumaga_ga::scenario::parse_scenario(&with("\"sqp\""), "x.toml", &dir).unwrap();
    assert_eq!(
        s.planner_params().unwrap().trajectory.adjacency.solver,
        AdjacencySolver::Sqp
    );
    let s = pumaga_ga::scenario::parse_scenario(&with("\"ga\""), "x.toml", &dir).unwrap();
    assert_eq!(
        s.planner_params().unwrap().trajectory.adjacency.solver,
        AdjacencySolver::Ga
    );
    let s = pumaga_ga::scenario::parse_scenario(&base, "x.toml", &dir).unwrap();
    assert_eq!(
        s.planner_params().unwrap().trajectory.adjacency.solver,
        AdjacencySolver::Ga,
        "default"
    );
    let err = pumaga_ga::scenario::parse_scenario(&with("\"nlopt\""), "x.toml", &dir)
        .and_then(|s| s.planner_params())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("planner.trajectory.adjacency.solver") && err.contains("nlopt"),
        "{err}"
    );
    let err = pumaga_ga::scenario::parse_scenario(&with("3"), "x.toml", &dir)
        .and_then(|s| s.planner_params())
        .unwrap_err()
        .to_string();
    assert!(err.contains("x.toml"), "{err}");
}

#[test]
fn trajectory_method_with_sqp_on_example1_sphere1() {
    let s = load_scenario(scenarios().join("example1_sphere1.toml")).unwrap();
    let mut params = s.planner_params().unwrap();
    params.trajectory.adjacency.solver = AdjacencySolver::Sqp;
    // A smaller trajectory GA than the default (test time); the SQP answers every step.
    params.trajectory.ga.population_size = 12;
    params.trajectory.ga.islands = 2;
    params.trajectory.ga.max_generations = 15;
    params.trajectory.ga.stall_generations = Some(8);
    let r = plan(
        &s.problem,
        Method::Trajectory,
        &params,
        None,
        &RunControl::seed(0),
    )
    .unwrap();
    eprintln!(
        "sqp trajectory: solved {} t_e {:?} t_c {:.1} reason {:?}",
        r.solved, r.metrics.t_e, r.metrics.t_c, r.reason
    );
    assert!(r.solved, "{:?}", r.reason);
    assert!(r.verification.passed());
    let t = r.metrics.t_e.unwrap();
    assert!(t.is_finite() && t > 0.0);
}

fn node_at(adj: &TrajectoryAdjacency, q: &[f64]) -> Option<Node> {
    let p = adj.problem();
    let m = &p.model;
    if !m.within_limits(q) {
        return None;
    }
    let mut d = Data::new(m);
    kinematics::forward(m, &mut d, q).unwrap();
    let c = collision::clearance(m, &d, &p.scene).distance;
    (c > 0.0 && collision::self_clearance(m, &d).distance > 0.0).then(|| Node {
        q: q.to_vec(),
        points: m.significant_points.iter().map(|&i| d.points[i]).collect(),
        clearance: c,
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    /// Whatever C^p and grid point, an accepted SQP answer satisfies every constraint.
    #[test]
    fn sqp_never_returns_a_violating_configuration(
        dq in proptest::collection::vec(-0.4f64..0.4, 6),
        dir in proptest::collection::vec(-1.0f64..1.0, 3),
        dist in 0.02f64..0.09,
        previous in proptest::bool::ANY,
    ) {
        let p = problem(vec![
            Obstacle::sphere(Point3::new(-0.85, -0.40, 0.50), 0.15).unwrap(),
            Obstacle::capsule(Point3::new(-0.75, 0.0, 0.0), Point3::new(-0.75, 0.0, 2.0), 0.15)
                .unwrap(),
        ]);
        let g = grid(&p);
        let adj = TrajectoryAdjacency::new(&p, g, sqp_params()).unwrap();
        let q: Vec<f64> = p.start.iter().zip(&dq).map(|(a, b)| a + b).collect();
        let prev = node_at(&adj, &q);
        prop_assume!(prev.is_some());
        let prev = prev.unwrap();
        let v = pumaga_core::nalgebra::Vector3::new(dir[0], dir[1], dir[2]);
        prop_assume!(v.norm() > 0.1);
        let target = tool(&p.model, &prev.q) + v.normalize() * dist;
        let mut ws = adj.scratch();
        let opts = SqpOptions {
            start: if previous { SqpStart::Previous } else { SqpStart::PointIk },
            ..SqpOptions::default()
        };
        let o = sqp_adjacent(&adj, &mut ws, &prev, &target, &opts);
        if let Some(n) = &o.node {
            assert_feasible(&adj, &prev, &target, &n.q);
        }
    }
}
