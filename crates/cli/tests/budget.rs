//! One wall-clock deadline for the whole plan (`RunControl::time_budget`), and the end
//! conditions a timed result carries for its re-sampling (`planner::sample_result`).

use pumaga_cli::example2::example2;
use pumaga_ga::planner::{plan, sample_result, Method, PlannerParams};
use pumaga_ga::scenario::load_scenario;
use pumaga_ga::timing::{optimize_timing, ClampedSpline, EndConditions, Interpolation, SplineEnds};
use pumaga_ga::{PlanResult, RunControl};
use std::time::Instant;

fn repo(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

/// A tiny budget on the hardest generated Example 2 problems: each method returns soon after
/// the deadline (the bound allows for the verification that runs after it, on a loaded
/// machine), and what it returns is either verified or unsolved with the budget as reason.
#[test]
fn tiny_budget_returns_quickly_verified_or_unsolved() {
    let budget = 0.05;
    let problems = example2(2011, 10).unwrap();
    // Problems 2 and 3 (0-based 1, 2): the path GA without a budget needs several workspace
    // extensions (tens of seconds) on them.
    for g in &problems[1..3] {
        for method in [Method::Path, Method::Indirect, Method::Trajectory] {
            let control = RunControl::seed(0).with_time_budget(budget).unwrap();
            let t0 = Instant::now();
            let r = plan(
                &g.problem,
                method,
                &PlannerParams::default(),
                None,
                &control,
            )
            .unwrap();
            let wall = t0.elapsed().as_secs_f64();
            assert!(
                wall < 3.0,
                "{} {method}: {wall:.2} s with a budget of {budget} s",
                g.name
            );
            if r.solved {
                assert!(r.verification.passed(), "{} {method}: unverified", g.name);
                assert_eq!(r.q.first(), Some(&g.problem.start));
                assert_eq!(r.q.last(), Some(&g.problem.goal));
            } else {
                let why = r.reason.clone().unwrap_or_default();
                assert!(
                    why.contains("time budget of 0.05 s exhausted"),
                    "{} {method}: reason {why:?}",
                    g.name
                );
            }
        }
    }
}

/// Without a budget nothing changes; with a generous one the result is the same as without
/// (the deadline is never reached on Example 1 with one sphere).
#[test]
fn generous_budget_changes_nothing() {
    let s = load_scenario(repo("scenarios/thesis/example1_sphere1.toml")).unwrap();
    let params = PlannerParams::default();
    let a = plan(
        &s.problem,
        Method::Path,
        &params,
        None,
        &RunControl::seed(3),
    )
    .unwrap();
    let control = RunControl::seed(3).with_time_budget(1e4).unwrap();
    let b = plan(&s.problem, Method::Path, &params, None, &control).unwrap();
    assert!(a.solved);
    assert_eq!(a.q, b.q);
    assert_eq!(a.history, b.history);
}

/// Knots of Example 1's joint-space straight line (start, three interior, goal).
fn line_knots(start: &[f64], goal: &[f64], n: usize) -> Vec<Vec<f64>> {
    (0..=n)
        .map(|k| {
            let u = k as f64 / n as f64;
            start
                .iter()
                .zip(goal)
                .map(|(a, b)| a + u * (b - a) + 0.05 * (std::f64::consts::PI * u).sin())
                .collect()
        })
        .enumerate()
        .map(|(k, q)| if k == n { goal.to_vec() } else { q })
        .collect()
}

/// A `timing` result with Lin–Chang–Luh ends (zero velocity and acceleration) carries its end
/// conditions; `sample_result` (what `trajectory.csv` is written from) then follows the
/// planner's own spline — the time optimizer's, rebuilt here independently — in position,
/// velocity and acceleration, with zero velocity and acceleration at both ends, also after a
/// JSON round trip.
#[test]
fn sample_result_follows_zero_velocity_acceleration_ends() {
    let s = load_scenario(repo("scenarios/thesis/example1_none.toml")).unwrap();
    let pb = &s.problem;
    let knots = line_knots(&pb.start, &pb.goal, 4);
    let mut params = PlannerParams::default();
    params.timing.ends = EndConditions::ZeroVelocityAcceleration;
    params.timing.interpolation = Interpolation::ClampedCubic;
    let r = plan(
        pb,
        Method::Timing,
        &params,
        Some(&knots),
        &RunControl::seed(0),
    )
    .unwrap();
    assert!(r.solved, "{:?}", r.reason);
    assert_eq!(r.ends, Some(EndConditions::ZeroVelocityAcceleration));
    // The planner's own spline: the time optimizer with the same knots, parameters and seed
    // (no knot insertion happens on this free motion: same knot count).
    let tr = optimize_timing(
        &knots,
        Some(&pb.model),
        &pb.limits,
        &params.timing,
        &RunControl::seed(0),
    )
    .unwrap();
    assert_eq!(tr.spline.ends(), SplineEnds::ZeroVelocityAcceleration);
    assert_eq!(r.q.len(), tr.spline.segments() + 1);
    let json = serde_json::to_string(&r).unwrap();
    let back: PlanResult = serde_json::from_str(&json).unwrap();
    assert_eq!(back.ends, r.ends);
    let n = 501;
    let dof = pb.dof();
    let (mut q, mut qd, mut qdd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    for res in [&r, &back] {
        let smp = sample_result(&pb.model, res, n).unwrap().unwrap();
        assert!((smp.t[n - 1] - tr.spline.duration()).abs() < 1e-9);
        for k in 0..n {
            tr.spline.evaluate_qva(smp.t[k], &mut q, &mut qd, &mut qdd);
            for j in 0..dof {
                assert!((smp.q[k][j] - q[j]).abs() < 1e-7, "q[{k}][{j}]");
                assert!((smp.qd[k][j] - qd[j]).abs() < 1e-6, "qd[{k}][{j}]");
                assert!((smp.qdd[k][j] - qdd[j]).abs() < 1e-4, "qdd[{k}][{j}]");
            }
        }
        for k in [0, n - 1] {
            for j in 0..dof {
                assert!(smp.qd[k][j].abs() < 1e-9, "end velocity {}", smp.qd[k][j]);
                assert!(
                    smp.qdd[k][j].abs() < 1e-9,
                    "end acceleration {}",
                    smp.qdd[k][j]
                );
            }
        }
    }
    // A zero-velocity spline over the same knots and times is the same curve (it is the
    // unique C² interpolant with zero end velocities), but its end accelerations come out of
    // a different linear system: they vanish only to round-off.
    let h: Vec<f64> =
        r.t.as_ref()
            .unwrap()
            .windows(2)
            .map(|w| w[1] - w[0])
            .collect();
    let zv = ClampedSpline::new(&r.q, &h).unwrap();
    zv.evaluate_qva(0.0, &mut q, &mut qd, &mut qdd);
    assert!(qdd.iter().all(|a| a.abs() < 1e-6), "{qdd:?}");
}

/// Table 3.10's thesis preset (plain GA of Table 3.9, crossover 0.95) at the mutation rates
/// where it used to fail: every seed now returns a verified timing inside the Puma's joint
/// ranges (joint 2 used to overshoot its 35° limit between knots 4 and 5).
#[test]
fn thesis_preset_timings_keep_the_joint_ranges() {
    let s = load_scenario(repo("scenarios/thesis/tse_wang.toml")).unwrap();
    let knots = s.knots.clone().unwrap();
    for mu in [0.001, 0.4] {
        for seed in 0..2 {
            let mut p = PlannerParams {
                timing: pumaga_ga::timing::TimeOptimizerParams::thesis(),
                ..PlannerParams::default()
            };
            p.timing.preset = None;
            p.timing.ga.crossover_probability = 0.95;
            p.timing.ga.mutation_probability = mu;
            let r = plan(
                &s.problem,
                Method::Timing,
                &p,
                Some(&knots),
                &RunControl::seed(seed),
            )
            .unwrap();
            assert!(r.solved, "mutation {mu} seed {seed}: {:?}", r.reason);
            assert!(r.verification.within_joint_limits);
            let te = r.metrics.t_e.unwrap();
            assert!(te < 21.0, "mutation {mu} seed {seed}: t_e {te}");
        }
    }
}

/// The closed-form range test of the time optimizer against dense sampling, on random
/// interval shapes of the Tse & Wang knots (many of which overshoot joint 2's range).
#[test]
fn spline_range_test_agrees_with_dense_sampling() {
    use pumaga_ga::timing::optimizer::spline_within_range;
    use rand::{Rng, SeedableRng};
    let s = load_scenario(repo("scenarios/thesis/tse_wang.toml")).unwrap();
    let knots = s.knots.clone().unwrap();
    let range: Vec<(f64, f64)> = s
        .problem
        .model
        .joints
        .iter()
        .map(|j| (j.limits.min, j.limits.max))
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let (mut inside, mut outside) = (0, 0);
    let mut q = vec![0.0; 6];
    for _ in 0..200 {
        let h: Vec<f64> = (0..knots.len() - 1)
            .map(|_| rng.random_range(0.2..3.0))
            .collect();
        let sp = ClampedSpline::new(&knots, &h).unwrap();
        let closed = spline_within_range(&sp, &range);
        let t_end = sp.duration();
        let mut sampled = true;
        let mut worst: f64 = 0.0;
        for k in 0..=20_000 {
            sp.position(t_end * k as f64 / 20_000.0, &mut q);
            for (v, &(lo, hi)) in q.iter().zip(&range) {
                worst = worst.max(lo - v).max(v - hi);
                sampled &= *v >= lo && *v <= hi;
            }
        }
        if closed {
            assert!(
                sampled,
                "closed form says inside, sampling finds {worst} rad outside"
            );
            inside += 1;
        } else {
            // Sampling may miss an overshoot of less than its resolution.
            assert!(
                !sampled || worst > -1e-6,
                "closed form says outside, worst {worst}"
            );
            outside += 1;
        }
    }
    assert!(
        inside > 10 && outside > 10,
        "inside {inside}, outside {outside}"
    );
}

/// The refinement keeps every interval above the GA's floor (`min_interval_fraction` of the
/// mean): with Lin–Chang–Luh ends it used to collapse the end intervals to ~1e-300 s.
#[test]
fn refined_intervals_stay_above_the_floor() {
    let s = load_scenario(repo("scenarios/thesis/example1_none.toml")).unwrap();
    let pb = &s.problem;
    let knots = line_knots(&pb.start, &pb.goal, 4);
    let mut params = PlannerParams::default().timing;
    params.ends = EndConditions::ZeroVelocityAcceleration;
    let tr = optimize_timing(
        &knots,
        Some(&pb.model),
        &pb.limits,
        &params,
        &RunControl::seed(0),
    )
    .unwrap();
    let mean = tr.total_time / tr.intervals.len() as f64;
    for (j, h) in tr.intervals.iter().enumerate() {
        assert!(
            *h >= 0.999 * params.min_interval_fraction * mean,
            "interval {j}: {h} s (mean {mean} s)"
        );
    }
}
