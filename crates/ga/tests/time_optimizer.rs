//! Tests of the GA time optimizer (thesis §3.4.2), the limit evaluator / feasibility scaling
//! and the robot TOPP bound.
#![allow(clippy::needless_range_loop)]

use proptest::prelude::*;
use pumaga_core::dynamics::{self, Data};
use pumaga_core::robots::puma560;
use pumaga_ga::engine::GaParams;
use pumaga_ga::timing::optimizer::DYNAMIC_LIMIT_MARGIN;
use pumaga_ga::timing::{
    optimize_timing, topp_time, verify_timing, ClampedSpline, LimitEvaluator, PathParameter,
    SplinePath, TimeOptimizerParams, ToppOptions,
};
use pumaga_ga::Limits;
use pumaga_ga::RunControl;

// Counts heap allocations per thread (allocation-free hot path check).
struct Counting;
thread_local!(static ALLOCS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) });
unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: std::alloc::Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        std::alloc::System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: std::alloc::Layout) {
        std::alloc::System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: std::alloc::Layout, n: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        std::alloc::System.realloc(p, l, n)
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;
fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Thesis Table 3.7 (degrees → radians); all ten rows are knots (DESIGN.md).
fn table_3_7() -> Vec<Vec<f64>> {
    [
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
    ]
    .iter()
    .map(|r| r.iter().map(|v| v * DEG).collect())
    .collect()
}

/// Thesis Table 3.8: velocity, acceleration, jerk limits (deg/s^k → rad/s^k).
fn table_3_8() -> Limits {
    let l = |v: [f64; 6]| Some(v.iter().map(|x| x * DEG).collect());
    Limits {
        velocity: l([100., 95., 100., 150., 130., 110.]),
        acceleration: l([45., 40., 75., 70., 90., 80.]),
        jerk: l([60., 60., 55., 70., 75., 70.]),
        ..Limits::default()
    }
}

fn torque_limits() -> Limits {
    Limits {
        torque: Some(vec![140., 180., 140., 80., 80., 40.]),
        ..Limits::default()
    }
}

/// Example 1 (Table 3.1), radians.
fn example1() -> (Vec<f64>, Vec<f64>) {
    let s = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0];
    let g = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0];
    (
        s.iter().map(|v| v * DEG).collect(),
        g.iter().map(|v| v * DEG).collect(),
    )
}

fn line_knots(segments: usize) -> Vec<Vec<f64>> {
    let (a, b) = example1();
    (0..=segments)
        .map(|k| {
            let s = k as f64 / segments as f64;
            (0..6).map(|i| a[i] + s * (b[i] - a[i])).collect()
        })
        .collect()
}

/// Small, fast GA parameters for tests.
fn quick() -> TimeOptimizerParams {
    TimeOptimizerParams {
        ga: GaParams {
            population_size: 12,
            islands: 2,
            migration_count: 2,
            max_generations: 20,
            ..GaParams::default()
        },
        refine_evaluations: 600,
        samples_per_segment: 8,
        verify_factor: 4,
        ..TimeOptimizerParams::default()
    }
}

fn max_ratio(checks: &[pumaga_ga::timing::LimitCheck]) -> f64 {
    checks.iter().map(|c| c.peak_ratio).fold(0.0, f64::max)
}

#[test]
fn known_answers_two_knot_cubic() {
    // q(t) = Δq (3τ² − 2τ³): max |q̇| = 1.5 Δq / T, max |q̈| = 6 Δq / T².
    let knots = vec![vec![0.2], vec![1.4]];
    let dq = 1.2;
    let v = Limits {
        velocity: Some(vec![0.7]),
        ..Limits::default()
    };
    let r = optimize_timing(&knots, None, &v, &quick(), &RunControl::seed(1)).unwrap();
    assert!(
        (r.total_time - 1.5 * dq / 0.7).abs() < 1e-12,
        "{}",
        r.total_time
    );
    let a = Limits {
        acceleration: Some(vec![2.5]),
        ..Limits::default()
    };
    let r = optimize_timing(&knots, None, &a, &quick(), &RunControl::seed(1)).unwrap();
    assert!((r.total_time - (6.0 * dq / 2.5f64).sqrt()).abs() < 1e-12);
    // Both: the larger of the two.
    let both = Limits {
        velocity: Some(vec![0.7]),
        acceleration: Some(vec![2.5]),
        ..Limits::default()
    };
    let r = optimize_timing(&knots, None, &both, &quick(), &RunControl::seed(1)).unwrap();
    let expect = (1.5 * dq / 0.7f64).max((6.0 * dq / 2.5f64).sqrt());
    assert!((r.total_time - expect).abs() < 1e-12);
    assert!(r.verified());
}

#[test]
fn scaling_restores_feasibility_exactly_kinematic() {
    let knots = table_3_7();
    let limits = table_3_8();
    let ev = LimitEvaluator::new(None, &limits, 6, 4).unwrap();
    let mut ws = ev.scratch();
    let mut rng = 12345u64;
    for _ in 0..50 {
        let h: Vec<f64> = (0..9)
            .map(|_| {
                rng = rng
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                0.1 + 5.0 * ((rng >> 11) as f64 / (1u64 << 53) as f64)
            })
            .collect();
        let mut s = ClampedSpline::new(&knots, &h).unwrap();
        let lam = ev.min_scale(&s, &mut ws);
        let scaled: Vec<f64> = h.iter().map(|x| x * lam).collect();
        s.refit(&scaled).unwrap();
        let checks = ev.check(&s, &mut ws);
        let m = max_ratio(&checks);
        assert!((m - 1.0).abs() < 1e-9, "active limit ratio {m}");
        assert!(checks.iter().all(|c| c.ok));
        // Slightly faster is infeasible.
        let faster: Vec<f64> = scaled.iter().map(|x| x * (1.0 - 1e-6)).collect();
        s.refit(&faster).unwrap();
        assert!(max_ratio(&ev.check(&s, &mut ws)) > 1.0);
    }
}

#[test]
fn scaling_restores_feasibility_exactly_torque() {
    let model = puma560();
    let knots = vec![
        vec![0.0, -1.2, 0.3, 0.0, 0.4, 0.0],
        vec![0.6, -0.8, 0.1, 0.5, 0.1, 0.3],
        vec![1.0, -1.0, 0.6, -0.2, 0.3, 0.5],
    ];
    let mut limits = torque_limits();
    limits.velocity = Some(vec![3.0; 6]);
    let ev = LimitEvaluator::new(Some(&model), &limits, 6, 10).unwrap();
    let mut ws = ev.scratch();
    for h in [[1.0, 1.0], [0.3, 0.9], [2.0, 0.4]] {
        let mut s = ClampedSpline::new(&knots, &h).unwrap();
        let lam = ev.min_scale(&s, &mut ws);
        s.refit(&[h[0] * lam, h[1] * lam]).unwrap();
        let m = max_ratio(&ev.check(&s, &mut ws));
        assert!((m - 1.0).abs() < 1e-9, "{m}");
        // The torques on the grid, computed independently by RNEA, meet the limits.
        let mut d = Data::new(&model);
        let (mut q, mut qd, mut qdd, mut jk, mut tau) =
            ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
        let mut peak: f64 = 0.0;
        for j in 0..2 {
            for k in 0..=10 {
                let t = s.knot_times()[j] + s.intervals()[j] * k as f64 / 10.0;
                s.evaluate(t, &mut q, &mut qd, &mut qdd, &mut jk);
                dynamics::rnea(&model, &mut d, &q, &qd, &qdd, &mut tau).unwrap();
                for i in 0..6 {
                    peak = peak.max(tau[i].abs() / limits.torque.as_ref().unwrap()[i]);
                }
            }
        }
        let torque = ev.check(&s, &mut ws)[1].clone();
        assert_eq!(torque.name, "torque");
        assert!(peak <= 1.0 + 1e-9, "{peak}");
        assert!((peak - torque.peak_ratio).abs() < 1e-9, "{peak} {torque:?}");
    }
}

#[test]
fn dense_sampling_agrees_with_exact_maxima() {
    let knots = table_3_7();
    let limits = table_3_8();
    let ev = LimitEvaluator::new(None, &limits, 6, 4).unwrap();
    let mut ws = ev.scratch();
    let s = ClampedSpline::new(&knots, &[1.2, 2.5, 1.9, 3.1, 2.2, 1.7, 2.8, 1.4, 1.1]).unwrap();
    let exact = ev.check(&s, &mut ws);
    let dense = verify_timing(&s, None, &limits, 4000).unwrap();
    for (e, d) in exact.iter().zip(&dense) {
        assert_eq!(e.name, d.name);
        assert!(d.peak_ratio <= e.peak_ratio * (1.0 + 1e-12), "{e:?} {d:?}");
        assert!(d.peak_ratio >= e.peak_ratio * (1.0 - 1e-6), "{e:?} {d:?}");
    }
}

#[test]
fn min_scale_allocates_nothing() {
    let model = puma560();
    let knots = line_knots(4);
    let mut limits = torque_limits();
    limits.power = Some(vec![275., 350., 275., 200., 200., 200.]);
    limits.acceleration = Some(vec![20.0; 6]);
    let ev = LimitEvaluator::new(Some(&model), &limits, 6, 8).unwrap();
    let mut ws = ev.scratch();
    let mut s = ClampedSpline::new(&knots, &[1.0; 4]).unwrap();
    ev.min_scale(&s, &mut ws); // warm-up sizes the buffers
    let before = allocations();
    s.refit(&[0.5, 1.0, 1.2, 0.7]).unwrap();
    let lam = ev.min_scale(&s, &mut ws);
    assert_eq!(allocations(), before);
    assert!(lam.is_finite() && lam > 0.0);
}

#[test]
fn power_and_energy_scaling() {
    let model = puma560();
    let knots = line_knots(3);
    let e_unlimited = {
        let limits = torque_limits();
        let r = optimize_timing(
            &knots,
            Some(&model),
            &limits,
            &quick(),
            &RunControl::seed(0),
        )
        .unwrap();
        let with_energy = Limits {
            energy: Some(1e9),
            ..limits.clone()
        };
        let c = verify_timing(&r.spline, Some(&model), &with_energy, 64).unwrap();
        c.iter().find(|c| c.name == "energy").unwrap().peak_ratio * 1e9
    };
    let limits = Limits {
        power: Some(vec![275., 350., 275., 100., 100., 100.]),
        energy: Some(0.9 * e_unlimited),
        ..torque_limits()
    };
    let r = optimize_timing(
        &knots,
        Some(&model),
        &limits,
        &quick(),
        &RunControl::seed(0),
    )
    .unwrap();
    assert!(r.verified(), "{:?}", r.limits);
    // Active at the final scaling's margin for what the grid misses between samples.
    assert!(
        max_ratio(&r.limits) > 1.0 - DYNAMIC_LIMIT_MARGIN - 1e-9,
        "some limit is active: {:?}",
        r.limits
    );
}

#[test]
fn tse_wang_reaches_target_and_is_feasible() {
    let r = optimize_timing(
        &table_3_7(),
        None,
        &table_3_8(),
        &TimeOptimizerParams::default(),
        &RunControl::seed(3),
    )
    .unwrap();
    assert!(r.verified(), "{:?}", r.limits);
    assert!(r.total_time <= 17.31, "t_e = {}", r.total_time);
    // The 17.23 s NLP optimum is a lower bound up to its rounding.
    assert!(r.total_time >= 17.2, "t_e = {}", r.total_time);
    assert!(r.total_time <= r.ga_time + 1e-12);
    // Exact kinematic check of the returned spline: the active limit is at 1.
    let ev = LimitEvaluator::new(None, &table_3_8(), 6, 4).unwrap();
    let m = max_ratio(&ev.check(&r.spline, &mut ev.scratch()));
    assert!((m - 1.0).abs() < 1e-9, "{m}");
    assert_eq!(r.history.len() as u64, r.generations + 1);
    // The thesis preset (GA alone) is feasible too and no better than the refined result.
    let t = optimize_timing(
        &table_3_7(),
        None,
        &table_3_8(),
        &TimeOptimizerParams::thesis(),
        &RunControl::seed(3),
    )
    .unwrap();
    assert!(t.verified());
    assert!(t.total_time >= r.total_time - 1e-9);
}

fn run_in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn deterministic_on_one_and_two_threads() {
    let go = || {
        optimize_timing(
            &table_3_7(),
            None,
            &table_3_8(),
            &TimeOptimizerParams::default(),
            &RunControl::seed(7),
        )
        .unwrap()
    };
    let a = run_in_pool(1, go);
    let b = run_in_pool(2, go);
    assert_eq!(a.intervals, b.intervals);
    assert_eq!(a.history, b.history);
    let model = puma560();
    let go = || {
        optimize_timing(
            &line_knots(3),
            Some(&model),
            &torque_limits(),
            &quick(),
            &RunControl::seed(5),
        )
        .unwrap()
        .intervals
    };
    assert_eq!(run_in_pool(1, go), run_in_pool(2, go));
}

#[test]
fn torque_limited_timing_passes_dense_torque_checks() {
    let model = puma560();
    let knots = vec![
        vec![0.0, -1.2, 0.3, 0.0, 0.4, 0.0],
        vec![0.6, -0.8, 0.1, 0.5, 0.1, 0.3],
        vec![1.0, -1.0, 0.6, -0.2, 0.3, 0.5],
        vec![0.4, -1.4, 0.9, 0.2, -0.3, 0.1],
    ];
    let limits = torque_limits();
    let r = optimize_timing(
        &knots,
        Some(&model),
        &limits,
        &quick(),
        &RunControl::seed(2),
    )
    .unwrap();
    assert!(r.verified(), "{:?}", r.limits);
    let reported = r
        .limits
        .iter()
        .find(|c| c.name == "torque")
        .unwrap()
        .clone();
    assert!(
        (reported.peak_ratio - (1.0 - DYNAMIC_LIMIT_MARGIN)).abs() < 1e-6,
        "{reported:?}"
    );
    // Independent check far denser than the optimizer's grid: any excess stays within the
    // documented between-samples bound.
    let dense = verify_timing(&r.spline, Some(&model), &limits, 2000).unwrap();
    let t = &dense[0];
    assert_eq!(t.name, "torque");
    assert!(
        t.peak_ratio <= 1.0 + reported.between_samples_bound,
        "{t:?} vs {reported:?}"
    );
}

#[test]
fn spline_time_is_not_below_topp_on_the_same_path() {
    let model = puma560();
    let knots = line_knots(4);
    let limits = torque_limits();
    let r = optimize_timing(
        &knots,
        Some(&model),
        &limits,
        &quick(),
        &RunControl::seed(0),
    )
    .unwrap();
    let topp = topp_time(
        &knots,
        &r.intervals,
        Some(&model),
        &limits,
        &ToppOptions::default(),
    )
    .unwrap();
    // TOPP (collocation on 1000 intervals) is time-optimal up to O(grid) error.
    assert!(
        r.total_time >= topp.duration * (1.0 - 5e-3),
        "t_e {} < t_TOPP {}",
        r.total_time,
        topp.duration
    );
    assert!(r.total_time <= 1.25 * topp.duration);
}

#[test]
fn topp_of_the_straight_line_matches_reference() {
    let model = puma560();
    let (a, b) = example1();
    let limits = torque_limits();
    let arc = topp_time(
        &[a.clone(), b.clone()],
        &[1.0],
        Some(&model),
        &limits,
        &ToppOptions::default(),
    )
    .unwrap();
    // Independent TOPP-RA implementation: 0.868 s (DESIGN.md).
    assert!(
        (arc.duration / 0.868 - 1.0).abs() < 0.02,
        "{}",
        arc.duration
    );
    // Sampled torques: within the collocation error (first order in the grid step).
    assert!(arc.limits[0].peak_ratio < 1.01, "{:?}", arc.limits);
    // The spline-time parameter describes the same geometric path.
    let st = topp_time(
        &[a, b],
        &[1.0],
        Some(&model),
        &limits,
        &ToppOptions {
            parameter: PathParameter::SplineTime,
            ..ToppOptions::default()
        },
    )
    .unwrap();
    assert!(
        (st.duration / arc.duration - 1.0).abs() < 0.02,
        "{} {}",
        st.duration,
        arc.duration
    );
}

#[test]
fn topp_kinematic_bound_below_spline_optimum() {
    // Velocity + acceleration only (TOPP ignores jerk): t_TOPP ≤ t_e on the same path.
    let mut limits = table_3_8();
    limits.jerk = None;
    let r = optimize_timing(&table_3_7(), None, &limits, &quick(), &RunControl::seed(0)).unwrap();
    let topp = topp_time(
        &table_3_7(),
        &r.intervals,
        None,
        &limits,
        &ToppOptions::default(),
    )
    .unwrap();
    assert!(
        topp.duration <= r.total_time * (1.0 + 5e-3),
        "{} {}",
        topp.duration,
        r.total_time
    );
    // Interpolation discretisation on 2000 intervals: small second-order excess only.
    assert!(
        topp.limits.iter().all(|c| c.peak_ratio < 1.02),
        "{:?}",
        topp.limits
    );
    // The optimizer reports the same bound.
    let reported = r.t_topp.unwrap();
    assert!((reported / topp.duration - 1.0).abs() < 1e-9);
    assert!((r.te_over_ttopp.unwrap() - r.total_time / reported).abs() < 1e-12);
}

#[test]
fn params_serde_and_errors() {
    let p: TimeOptimizerParams =
        serde_json::from_str(r#"{"preset": "thesis", "samples_per_segment": 4}"#).unwrap();
    let r = p.resolved().unwrap();
    assert!(!r.refine);
    assert_eq!(r.ga, GaParams::default());
    assert!(serde_json::from_str::<TimeOptimizerParams>(r#"{"bogus": 1}"#).is_err());
    let bad = TimeOptimizerParams {
        preset: Some("fast".into()),
        ..TimeOptimizerParams::default()
    };
    assert!(bad.resolved().is_err());
    // Torque limits without a model.
    let e = optimize_timing(
        &line_knots(2),
        None,
        &torque_limits(),
        &quick(),
        &RunControl::seed(0),
    );
    assert!(e.is_err());
    // Gravity alone exceeds a tiny torque limit: no timing exists.
    let model = puma560();
    let tiny = Limits {
        torque: Some(vec![1.0; 6]),
        ..Limits::default()
    };
    let e = optimize_timing(
        &line_knots(2),
        Some(&model),
        &tiny,
        &quick(),
        &RunControl::seed(0),
    );
    assert!(e.is_err());
    // No limit at all.
    assert!(optimize_timing(
        &line_knots(2),
        None,
        &Limits::default(),
        &quick(),
        &RunControl::seed(0)
    )
    .is_err());
    // Mismatched knot length.
    let bad_knots = vec![vec![0.0; 6], vec![0.0; 5]];
    assert!(optimize_timing(
        &bad_knots,
        None,
        &table_3_8(),
        &quick(),
        &RunControl::seed(0)
    )
    .is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]
    /// The optimizer never returns an infeasible timing, and some limit is active.
    #[test]
    fn optimizer_result_is_always_feasible(
        rows in proptest::collection::vec(proptest::collection::vec(-2.0f64..2.0, 3), 2..6),
        v in 0.5f64..3.0, a in 0.5f64..5.0, j in 1.0f64..20.0, seed in 0u64..100,
    ) {
        let limits = Limits {
            velocity: Some(vec![v; 3]),
            acceleration: Some(vec![a, 2.0 * a, a]),
            jerk: Some(vec![j; 3]),
            ..Limits::default()
        };
        let r = optimize_timing(&rows, None, &limits, &quick(), &RunControl::seed(seed));
        match r {
            Ok(r) => {
                prop_assert!(r.verified(), "{:?}", r.limits);
                let ev = LimitEvaluator::new(None, &limits, 3, 4).unwrap();
                let m = max_ratio(&ev.check(&r.spline, &mut ev.scratch()));
                prop_assert!((m - 1.0).abs() < 1e-9, "{}", m);
            }
            // Only a degenerate input (e.g. repeated knots making the path still) may fail.
            Err(_) => prop_assert!(rows.windows(2).any(|w| w[0] == w[1])),
        }
    }
}

#[test]
fn cancelled_run_returns_a_feasible_timing() {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    let flag = Arc::new(AtomicBool::new(true));
    let r = optimize_timing(
        &table_3_7(),
        None,
        &table_3_8(),
        &TimeOptimizerParams::default(),
        &RunControl::seed(0).with_cancel(flag),
    )
    .unwrap();
    assert!(r.interrupted);
    assert_eq!(r.generations, 0);
    assert!(r.verified(), "{:?}", r.limits);
    assert!((r.total_time - r.ga_time).abs() < 1e-9 * r.total_time);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The arc-length parameterisation of a spline path: the parameter is the arc length
    /// measured independently (a fine chord sum), `q(s)` is the spline where it has run that
    /// length, at unit joint-space speed (`|q'| = 1`), and `q'`, `q''` are the finite
    /// differences of `q(s)`.
    #[test]
    fn arc_length_parameter_is_the_arc_length(
        dir in prop::array::uniform3(0.3f64..1.0),
        wiggle in prop::collection::vec(prop::array::uniform3(-0.2f64..0.2), 3..7),
        stretch in prop::collection::vec(0.8f64..1.25, 6),
        u in 0.2f64..0.8,
    ) {
        // Knots along a wiggly line, intervals near the chord lengths: no near stops inside
        // (where |q̇| has a kink that the quadrature of the arc-length table resolves to
        // ~1e-6 only).
        let knots: Vec<Vec<f64>> = wiggle
            .iter()
            .enumerate()
            .map(|(i, w)| (0..3).map(|j| i as f64 * dir[j] + w[j]).collect())
            .collect();
        let intervals: Vec<f64> = knots
            .windows(2)
            .zip(&stretch)
            .map(|(w, f)| f * w[0].iter().zip(&w[1]).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt())
            .collect();
        let spline = ClampedSpline::new(&knots, &intervals).unwrap();
        // Chord sums up to the end and up to t* = u T.
        let n = 20_000;
        let k_star = (u * n as f64).round() as usize;
        let (mut qa, mut qb, mut q_star) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
        let (mut chords, mut s) = (0.0, 0.0);
        spline.position(0.0, &mut qa);
        for k in 1..=n {
            spline.position(spline.duration() * k as f64 / n as f64, &mut qb);
            chords += qa.iter().zip(&qb).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
            if k == k_star {
                s = chords;
                q_star.clone_from(&qb);
            }
            std::mem::swap(&mut qa, &mut qb);
        }
        let mut path = SplinePath::new(spline, PathParameter::ArcLength).unwrap();
        let end = path.end();
        prop_assert!((end - chords).abs() < 1e-6 * end, "{} vs {}", end, chords);
        let (mut q, mut d1, mut d2) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
        path.eval(s, &mut q, &mut d1, &mut d2);
        for j in 0..3 {
            prop_assert!((q[j] - q_star[j]).abs() < 1e-6, "q[{}] {} vs {}", j, q[j], q_star[j]);
        }
        let speed = d1.iter().map(|v| v * v).sum::<f64>().sqrt();
        prop_assert!((speed - 1.0).abs() < 1e-9, "|q'| = {}", speed);
        let h = 2e-5 * end;
        let (mut qp, mut qm) = (vec![0.0; 3], vec![0.0; 3]);
        let (mut e1, mut e2) = (vec![0.0; 3], vec![0.0; 3]);
        path.eval(s + h, &mut qp, &mut e1, &mut e2);
        path.eval(s - h, &mut qm, &mut e1, &mut e2);
        for j in 0..3 {
            let fd1 = (qp[j] - qm[j]) / (2.0 * h);
            let fd2 = (qp[j] - 2.0 * q[j] + qm[j]) / (h * h);
            prop_assert!((fd1 - d1[j]).abs() < 1e-6, "q'[{}] {} vs {}", j, d1[j], fd1);
            prop_assert!((fd2 - d2[j]).abs() < 1e-3 * (1.0 + d2[j].abs()), "q''[{}] {} vs {}", j, d2[j], fd2);
        }
    }
}
