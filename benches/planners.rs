//! Criterion benchmarks of the planners: one adjacent-configuration solve
//! (path adjacency, §3.1), the path GA on thesis Example 1 with three cylispheres (§3.2,
//! `scenarios/thesis/example1_cyl3.toml`), and the GA time optimizer on the Tse & Wang knots
//! (§3.4, `scenarios/thesis/tse_wang.toml`), and the direct trajectory planner on Example 1
//! with one sphere (§4.1–4.2 and its spline second stage, `example1_sphere1.toml` with
//! `method = "trajectory"`). Samples are few (10) so that the whole bench takes a few minutes.
//! Run: `cargo bench -p pumaga-bench --bench planners` (smoke test: `... -- --test`).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Point3;
use pumaga_ga::grid::{increment_for, Grid};
use pumaga_ga::grid::{Adjacency, AdjacencyParams};
use pumaga_ga::planner::{plan, Method};
use pumaga_ga::scenario::{load_scenario, Scenario};
use pumaga_ga::RunControl;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn scenario(rel: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    load_scenario(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn tool(s: &Scenario, q: &[f64]) -> Point3<f64> {
    let m = s.model();
    let mut d = Data::new(m);
    kinematics::forward(m, &mut d, q).expect("valid configuration");
    Point3::from(d.tool.translation.vector)
}

/// One uncached adjacent-configuration solve from Example 1's start C^i (one sphere) toward
/// the first goal-ward grid neighbour that has one (closed-form IK first, then the motion
/// checks of §3.1). The solver caches by key, so every iteration gets a fresh [`Adjacency`]
/// (built outside the timed part).
fn adjacency_bench(c: &mut Criterion) {
    let s = scenario("scenarios/thesis/example1_sphere1.toml");
    let p = &s.problem;
    let d = increment_for(&p.model, &p.scene, 0.9);
    let grid = Grid::new(tool(&s, &p.start), tool(&s, &p.goal), d, 2, 1_000_000).unwrap();
    let params = AdjacencyParams::default();
    let mut nb = Vec::new();
    grid.neighbours(grid.start_id(), &mut nb);
    let cell = {
        let adj = Adjacency::new(p, grid.clone(), params).unwrap();
        let mut ws = adj.scratch();
        nb.iter()
            .filter(|(_, goal_ward)| *goal_ward)
            .map(|&(c, _)| c)
            .find(|&c| {
                adj.solve(&mut ws, grid.start_id(), adj.start(), c)
                    .is_some()
            })
            .expect("a goal-ward neighbour of C^i has an adjacent configuration")
    };
    let mut g = c.benchmark_group("planners");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(5));
    g.bench_function("adjacent_configuration_example1_sphere1", |b| {
        b.iter_batched(
            || {
                let adj = Adjacency::new(p, grid.clone(), params).unwrap();
                let ws = adj.scratch();
                (adj, ws)
            },
            |(adj, mut ws)| {
                black_box(adj.solve(&mut ws, grid.start_id(), adj.start(), black_box(cell)));
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

/// The path GA (island model, the scenario's parameters, seed 0) on Example 1 with three
/// cylispheres, one thread per rayon default.
fn path_ga_bench(c: &mut Criterion) {
    let s = scenario("scenarios/thesis/example1_cyl3.toml");
    let params = s.planner_params().unwrap();
    let control = RunControl::seed(0);
    let mut g = c.benchmark_group("planners");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(60));
    g.bench_function("path_ga_example1_cyl3", |b| {
        b.iter(|| {
            let r = plan(&s.problem, Method::Path, &params, None, &control).unwrap();
            assert!(r.solved, "{:?}", r.reason);
            black_box(r.metrics.d_s)
        })
    });
    g.finish();
}

/// The GA time optimizer (§3.4) on the ten Tse & Wang knots of Table 3.7 under the limits of
/// Table 3.8 (the scenario's parameters, seed 0).
fn time_optimizer_bench(c: &mut Criterion) {
    let s = scenario("scenarios/thesis/tse_wang.toml");
    let params = s.planner_params().unwrap();
    let control = RunControl::seed(0);
    let mut g = c.benchmark_group("planners");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(30));
    g.bench_function("time_optimizer_tse_wang", |b| {
        b.iter(|| {
            let r = plan(
                &s.problem,
                Method::Timing,
                &params,
                s.knots.as_deref(),
                &control,
            )
            .unwrap();
            assert!(r.solved, "{:?}", r.reason);
            black_box(r.metrics.t_e)
        })
    });
    g.finish();
}

/// The direct trajectory planner (§4.1–4.2, then the clamped-spline time optimizer over its
/// best sequence) on Example 1 with one sphere under the torque limits of Table 4.2, seed 0.
fn trajectory_bench(c: &mut Criterion) {
    let s = scenario("scenarios/thesis/example1_sphere1.toml");
    let params = s.planner_params().unwrap();
    let control = RunControl::seed(0);
    let mut g = c.benchmark_group("planners");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(60));
    g.bench_function("trajectory_example1_sphere1", |b| {
        b.iter(|| {
            let r = plan(&s.problem, Method::Trajectory, &params, None, &control).unwrap();
            assert!(r.solved, "{:?}", r.reason);
            black_box(r.metrics.t_e)
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    adjacency_bench,
    path_ga_bench,
    time_optimizer_bench,
    trajectory_bench
);
criterion_main!(benches);
