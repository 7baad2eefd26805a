//! Measures the GA path planner on the thesis' Example 1 (Tables 3.1, 3.2) and Example 3
//! (Tables 3.4, 3.5): d_s, d_e and wall time per seed.
//!
//! `cargo run --release -p pumaga-ga --example path_example1 -- [env ...] [--seeds N]`
//! with env among none, sph1..sph3, cyl1..cyl3, pla1..pla3, ex3 (default: none sph1 cyl3).
//! Experiment switches (environment variables): GENS (max generations), CREATE_STEPS,
//! OTHER_W (weight of the detour directions), NOGAFALLBACK, NOREFINE; RAYON_NUM_THREADS sets
//! the thread count. Build the problems in code from the thesis tables (plates: four corners
//! in cyclic order, Table 3.5's first plate from three points, e_p = 0.01 m).

use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::nalgebra::Point3;
use pumaga_core::robots::puma560;
use pumaga_ga::path::{plan_path, PathParams, RunControl};
use pumaga_ga::{Limits, PlanningProblem};
use std::time::Instant;

fn deg(v: [f64; 6]) -> Vec<f64> {
    v.iter().map(|x| x.to_radians()).collect()
}

fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
    Point3::new(x, y, z)
}

fn scene(env: &str) -> Vec<Obstacle> {
    let n: usize = env[3..].parse().unwrap_or(0);
    let spheres = [
        p(-0.85, -0.40, 0.50),
        p(-0.75, 0.0, 0.50),
        p(-0.60, 0.20, 0.30),
    ];
    let cyl = [
        (p(-0.85, -0.5, 0.0), p(-0.85, -0.5, 2.0)),
        (p(-0.75, 0.0, 0.0), p(-0.75, 0.0, 2.0)),
        (p(-0.7, 0.2, 0.0), p(-0.7, 0.2, 2.0)),
    ];
    let plates = [
        [
            p(-0.7, -0.35, 0.0),
            p(-0.7, -0.35, 2.0),
            p(-1.5, -0.35, 2.0),
            p(-1.5, -0.35, 0.0),
        ],
        [
            p(-0.5, 0.0, 0.0),
            p(-0.5, 0.0, 2.0),
            p(-1.3, 0.0, 2.0),
            p(-1.3, 0.0, 0.0),
        ],
        [
            p(-0.5, 0.3, 0.0),
            p(-0.5, 0.3, 2.0),
            p(-1.3, 0.3, 2.0),
            p(-1.3, 0.3, 0.0),
        ],
    ];
    match &env[..3] {
        "sph" => spheres[..n]
            .iter()
            .map(|c| Obstacle::sphere(*c, 0.15).unwrap())
            .collect(),
        "cyl" => cyl[..n]
            .iter()
            .map(|(a, b)| Obstacle::capsule(*a, *b, 0.15).unwrap())
            .collect(),
        "pla" => plates[..n]
            .iter()
            .map(|c| Obstacle::plate_from_corners(*c, 0.01).unwrap())
            .collect(),
        _ => vec![],
    }
}

fn problem(env: &str) -> PlanningProblem {
    if env == "ex3" {
        let mut obs: Vec<Obstacle> = [
            (p(-0.7, 0.5, 0.0), p(-0.7, 0.5, 0.8)),
            (p(-0.7, 0.0, 0.0), p(-0.7, 0.0, 0.8)),
            (p(-0.7, -0.15, 0.7), p(-0.7, 0.65, 0.7)),
            (p(-0.7, -0.15, 0.15), p(-0.7, 0.65, 0.15)),
        ]
        .iter()
        .map(|(a, b)| Obstacle::capsule(*a, *b, 0.15).unwrap())
        .collect();
        obs.push(
            Obstacle::plate_from_three_points(
                p(0.31, 0.79, 1.42),
                p(0.31, 0.99, 1.42),
                p(0.31, 0.79, 0.97),
                0.01,
            )
            .unwrap(),
        );
        for c in [
            [
                p(0.31, 0.79, 1.42),
                p(0.31, 0.99, 1.42),
                p(-0.03, 0.99, 1.42),
                p(-0.03, 0.79, 1.42),
            ],
            [
                p(-0.03, 0.79, 1.42),
                p(-0.03, 0.99, 1.42),
                p(-0.03, 0.99, 0.97),
                p(-0.03, 0.79, 0.97),
            ],
            [
                p(-0.03, 0.79, 0.97),
                p(-0.03, 0.99, 0.97),
                p(0.31, 0.99, 0.97),
                p(0.31, 0.79, 0.97),
            ],
        ] {
            obs.push(Obstacle::plate_from_corners(c, 0.01).unwrap());
        }
        return PlanningProblem::new(
            puma560(),
            Scene::new(obs).unwrap(),
            deg([-7.5, -174.8, 46.4, 4.3, 16.5, -6.5]),
            deg([-95.1, -101.2, 15.59, 0.0, 0.0, 0.0]),
            Limits::default(),
        )
        .unwrap();
    }
    PlanningProblem::new(
        puma560(),
        Scene::new(scene(env)).unwrap(),
        deg([59.09, -145.38, 13.03, 1.13, 31.68, 0.0]),
        deg([-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]),
        Limits::default(),
    )
    .unwrap()
}

fn main() {
    let mut envs: Vec<String> = Vec::new();
    let mut seeds = 5u64;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--seeds" {
            seeds = args.next().and_then(|s| s.parse().ok()).unwrap_or(5);
        } else {
            envs.push(a);
        }
    }
    if envs.is_empty() {
        envs = vec!["none".into(), "sph1".into(), "cyl3".into()];
    }
    let mut params = PathParams::default();
    if let Ok(g) = std::env::var("GENS") {
        params.ga.max_generations = g.parse().unwrap();
    }
    if let Ok(g) = std::env::var("CREATE_STEPS") {
        params.max_create_steps = g.parse().unwrap();
    }
    if let Ok(g) = std::env::var("OTHER_W") {
        params.other_direction_weight = g.parse().unwrap();
    }
    if std::env::var_os("NOGAFALLBACK").is_some() {
        params.adjacency.ga_fallback = false;
    }
    if std::env::var_os("NOREFINE").is_some() {
        params.refine = false;
    }
    println!("threads {}", rayon::current_num_threads());
    for env in &envs {
        let pb = problem(env);
        let mut ds = Vec::new();
        for seed in 0..seeds {
            let t = Instant::now();
            let r = plan_path(&pb, &params, &RunControl::seed(seed)).unwrap();
            let wall = t.elapsed().as_secs_f64();
            println!(
                "{env} seed {seed}: solved {} d_s {:.4} d_e {:.4} wall {:.3} s n {} gens {} min_clear {:.4} {}",
                r.solved,
                r.metrics.d_s,
                r.metrics.d_e,
                wall,
                r.metrics.n_configs,
                r.history.len().saturating_sub(1),
                r.metrics.min_clearance,
                r.reason.unwrap_or_default()
            );
            ds.push(r.metrics.d_s);
        }
        ds.sort_by(f64::total_cmp);
        println!("{env}: median d_s {:.4}", ds[ds.len() / 2]);
    }
}
