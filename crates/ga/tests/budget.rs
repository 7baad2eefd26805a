//! One wall-clock deadline for the whole plan (`RunControl::time_budget`), and the end
//! conditions a timed result carries for its re-sampling (`planner::sample_result`).

use pumaga_ga::example2::example2;
use pumaga_ga::planner::{plan, sample_result, Method, PlannerParams};
use pumaga_ga::scenario::load_scenario;
use pumaga_ga::timing::{optimize_timing, ClampedSpline, EndConditions, SplineEnds};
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
            let control = RunControl {
                time_budget: Some(budget),
                ..RunControl::seed(0)
            };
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
    let control = RunControl {
        time_budget: Some(1e4),
        ..RunControl::seed(3)
    };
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
    let tr = optimize_timing(&knots, Some(&pb.model), &pb.limits, &params.timing, 0, None).unwrap();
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
