//! Targets for the time optimizer (run with `--release`):
//!
//! 1. Tse & Wang data (thesis Tables 3.7, 3.8): the clamped spline (zero end velocities)
//!    through all ten rows of Table 3.7 under the velocity, acceleration and jerk limits of
//!    Table 3.8; seeds 0–9; prints t_e, compute time and the verification.
//! 2. The joint-space straight line of Example 1 (Table 3.1) under the torque limits of
//!    §3.5.2.2: t_TOPP (TOPP-RA of the line), the spline GA's t_e on knots placed along the
//!    line, and t_e / t_TOPP.
//!
//! `RAYON_NUM_THREADS=1` and `=2` must print identical times.

use pumaga_ga::timing::{optimize_timing, topp_time, TimeOptimizerParams, ToppOptions};
use pumaga_ga::Limits;
use pumaga_ga::RunControl;
use std::time::Instant;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Thesis Table 3.7 (degrees): the ten configurations; rows 2 and 9 are the midpoints of
/// rows 1/3 and 8/10 (DESIGN.md). All ten are knots.
const TABLE_3_7: [[f64; 6]; 10] = [
    [10., 15., 45., 5., 10., 6.],
    [35., 20., 112.5, 12.5, 20., 23.],
    [60., 25., 180., 20., 30., 40.],
    [75., 30., 200., 60., -40., 80.],
    [130., -45., 120., 110., -60., 70.],
    [110., -55., 15., 20., 10., -10.],
    [100., -70., -10., 60., 50., 10.],
    [-10., -10., 100., -100., -40., 30.],
    [-30., 0., 75., -65., -15., 25.],
    [-50., 10., 50., -30., 10., 20.],
];

/// Thesis Table 3.8: velocity (deg/s), acceleration (deg/s²), jerk (deg/s³) limits.
const TABLE_3_8: [[f64; 6]; 3] = [
    [100., 95., 100., 150., 130., 110.],
    [45., 40., 75., 70., 90., 80.],
    [60., 60., 55., 70., 75., 70.],
];

fn main() {
    let threads = rayon::current_num_threads();
    println!("rayon threads: {threads}");
    let knots: Vec<Vec<f64>> = TABLE_3_7
        .iter()
        .map(|r| r.iter().map(|v| v * DEG).collect())
        .collect();
    let lim = |k: usize| Some(TABLE_3_8[k].iter().map(|v| v * DEG).collect::<Vec<_>>());
    let limits = Limits {
        velocity: lim(0),
        acceleration: lim(1),
        jerk: lim(2),
        ..Limits::default()
    };
    let params = TimeOptimizerParams::default();
    println!("== Tse & Wang (Tables 3.7, 3.8), default params (Table 3.9 GA + refinement)");
    let mut times = Vec::new();
    for seed in 0..10 {
        let r = optimize_timing(&knots, None, &limits, &params, &RunControl::seed(seed)).unwrap();
        let ok = r.verified();
        println!(
            "seed {seed}: t_e = {:.6} s (GA alone {:.4} s), t_e/t_TOPP(v,a) = {:.4}, t_c = {:.3} s, \
             limits ok = {ok} {:?}",
            r.total_time,
            r.ga_time,
            r.te_over_ttopp.unwrap_or(f64::NAN),
            r.t_c,
            r.limits
                .iter()
                .map(|c| format!("{} {:.9}", c.name, c.peak_ratio))
                .collect::<Vec<_>>()
        );
        times.push(r.total_time);
    }
    let (mn, mx) = times
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &t| (a.min(t), b.max(t)));
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    println!("spread over 10 seeds: min {mn:.6}  mean {mean:.6}  max {mx:.6}");
    let thesis = TimeOptimizerParams::thesis();
    let mut ga_only = Vec::new();
    for seed in 0..10 {
        let r = optimize_timing(&knots, None, &limits, &thesis, &RunControl::seed(seed)).unwrap();
        assert!(r.verified());
        ga_only.push(r.total_time);
    }
    println!(
        "thesis preset (Table 3.9 GA alone, no refinement), seeds 0-9: {:?}, mean {:.4}",
        ga_only
            .iter()
            .map(|t| format!("{t:.4}"))
            .collect::<Vec<_>>(),
        ga_only.iter().sum::<f64>() / 10.0
    );

    println!("== Example 1 straight line, torque limits (140, 180, 140, 80, 80, 40) N·m");
    let model = pumaga_core::robots::puma560();
    let start = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0];
    let goal = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0];
    let torque = Limits {
        torque: Some(vec![140., 180., 140., 80., 80., 40.]),
        ..Limits::default()
    };
    let line: Vec<Vec<f64>> = vec![
        start.iter().map(|v| v * DEG).collect(),
        goal.iter().map(|v| v * DEG).collect(),
    ];
    let t0 = Instant::now();
    let topp = topp_time(
        &line,
        &[1.0],
        Some(&model),
        &torque,
        &ToppOptions::default(),
    )
    .unwrap();
    println!(
        "t_TOPP = {:.4} s (reference: independent TOPP-RA 0.868 s, ratio {:.4}), \
         sampled torque peak ratio {:.4}, {:.3} s",
        topp.duration,
        topp.duration / 0.868,
        topp.limits[0].peak_ratio,
        t0.elapsed().as_secs_f64()
    );
    for segments in [1usize, 4, 8] {
        let knots: Vec<Vec<f64>> = (0..=segments)
            .map(|k| {
                let s = k as f64 / segments as f64;
                (0..6)
                    .map(|i| (start[i] + s * (goal[i] - start[i])) * DEG)
                    .collect()
            })
            .collect();
        let r =
            optimize_timing(&knots, Some(&model), &torque, &params, &RunControl::seed(0)).unwrap();
        println!(
            "spline GA, {segments} segments along the line: t_e = {:.4} s, t_e/t_TOPP(line) = {:.4} \
             (own path TOPP {:.4}), t_c = {:.3} s, ok = {} (torque peak {:.6}, \
             between-samples bound {:.2e})",
            r.total_time,
            r.total_time / topp.duration,
            r.te_over_ttopp.unwrap_or(f64::NAN),
            r.t_c,
            r.verified(),
            r.limits[0].peak_ratio,
            r.limits[0].between_samples_bound
        );
    }
}
