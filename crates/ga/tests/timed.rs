//! The `timing` method end to end on the Tse & Wang data (thesis Tables 3.7, 3.8), and the
//! spline-motion collision check.

use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::nalgebra::Point3;
use pumaga_ga::scenario::load_scenario;
use pumaga_ga::timing::{time_path, verify_spline_motion};
use pumaga_ga::timing::{ClampedSpline, TimeOptimizerParams};
use pumaga_ga::{Limits, PlanningProblem};

fn repo(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

#[test]
fn tse_wang_timing_is_verified_and_beats_the_thesis() {
    let s = load_scenario(repo("scenarios/thesis/tse_wang.toml")).unwrap();
    let params: TimeOptimizerParams = toml::Value::Table(s.planner.clone()).try_into().unwrap();
    let knots = s.knots.clone().unwrap();
    let r = time_path(&s.problem, &knots, &params, &RunControl::seed(0)).unwrap();
    assert!(r.solved, "{:?}", r.reason);
    assert!(r.verification.passed());
    let names: Vec<&str> = r
        .verification
        .limits
        .iter()
        .map(|(n, _)| n.as_str())
        .collect();
    for l in ["velocity", "acceleration", "jerk"] {
        assert!(names.contains(&l), "{names:?}");
    }
    let te = r.metrics.t_e.unwrap();
    assert!(te < 17.706, "t_e {te} not below the thesis' 17.706 s");
    let t = r.t.as_ref().unwrap();
    assert_eq!(t.len(), knots.len());
    assert!((t[t.len() - 1] - te).abs() < 1e-9);
    assert!(r.metrics.d_s > 0.0 && r.metrics.d_e > 0.0);
}

#[test]
fn spline_check_sees_a_collision_that_the_knot_chords_miss() {
    // Three knots; the spline through them bulges beyond the joint-linear chords. A sphere
    // placed on the bulge but off the chords must be found.
    let model = pumaga_core::robots::puma560();
    let deg = std::f64::consts::PI / 180.0;
    let a: Vec<f64> = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        .iter()
        .map(|v| v * deg)
        .collect();
    let b: Vec<f64> = [120.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        .iter()
        .map(|v| v * deg)
        .collect();
    // Joint 1 goes 0° → 120° → 120°: the spline leaves 60° with a positive velocity and
    // overshoots it on the second segment (by about 13°).
    let c: Vec<f64> = [120.0, 0.0, 0.0, 0.0, 10.0, 0.0]
        .iter()
        .map(|v| v * deg)
        .collect();
    let knots = vec![a.clone(), b.clone(), c.clone()];
    let spline = ClampedSpline::new(&knots, &[1.0, 1.0]).unwrap();
    // Find the tool point at the overshoot.
    let mut q = vec![0.0; 6];
    spline.position(1.0, &mut q);
    let (mut qmax, mut tmax) = (q[0], 1.0);
    for k in 0..=200 {
        let t = 1.0 + k as f64 / 200.0;
        spline.position(t, &mut q);
        if q[0] > qmax {
            qmax = q[0];
            tmax = t;
        }
    }
    assert!(qmax > b[0] + 1e-3, "no overshoot: {qmax} vs {}", b[0]);
    spline.position(tmax, &mut q);
    let mut d = pumaga_core::kinematics::Data::new(&model);
    pumaga_core::kinematics::forward(&model, &mut d, &q).unwrap();
    let tip = d.tool.translation.vector;
    let scene = Scene::new(vec![Obstacle::sphere(Point3::from(tip), 0.01).unwrap()]).unwrap();
    let problem =
        PlanningProblem::new(model, scene, a.clone(), c.clone(), Limits::default()).unwrap();
    // The chords through the knots stay clear …
    let (v, _) = pumaga_ga::result::verify_path(&problem, &knots).unwrap();
    assert!(v.collision_free, "test set-up: the chords must be free");
    // … the spline does not.
    let check = verify_spline_motion(&problem, &spline).unwrap();
    assert!(!check.free);
}

// ------------------------- TOPP as a timing method -------------------------

use pumaga_ga::indirect::decimate_path;
use pumaga_ga::planner::{plan, sample_result, Method, PlannerParams};
use pumaga_ga::timing::Interpolation;
use pumaga_ga::{PlanResult, RunControl};

fn topp_params() -> PlannerParams {
    let mut p = PlannerParams::default();
    p.timing.interpolation = Interpolation::Topp;
    p
}

#[test]
fn topp_result_resamples_within_limits_and_matches_t_e() {
    // Example 1's joint-space straight line under the Puma's torque limits (DESIGN.md: an
    // independent TOPP-RA implementation gives 0.868 s).
    let s = load_scenario(repo("scenarios/thesis/example1_none.toml")).unwrap();
    let pb = &s.problem;
    let r = plan(
        pb,
        Method::Timing,
        &topp_params(),
        None,
        &RunControl::seed(0),
    )
    .unwrap();
    assert!(r.solved, "{:?}", r.reason);
    assert_eq!(r.interpolation.map(|i| i.name()), Some("topp"));
    let te = r.metrics.t_e.unwrap();
    assert!((te - 0.868).abs() < 0.02 * 0.868, "t_e {te}");
    assert_eq!(r.metrics.t_topp, Some(te));
    let t = r.t.as_ref().unwrap();
    assert_eq!(t.len(), r.q.len());
    assert_eq!(t[0], 0.0);
    assert!((t[t.len() - 1] - te).abs() < 1e-12);
    assert!(r.topp.is_some());

    // Re-sampled from the result alone (after a JSON round trip): same duration, exact ends,
    // at rest at both ends, torques within the limits everywhere.
    let json = serde_json::to_string(&r).unwrap();
    let back: PlanResult = serde_json::from_str(&json).unwrap();
    let n = 3001;
    let a = sample_result(&pb.model, &r, n).unwrap().unwrap();
    let b = sample_result(&pb.model, &back, n).unwrap().unwrap();
    // (serde_json parses floats to within an ulp, not always exactly.)
    let close = |x: &[Vec<f64>], y: &[Vec<f64>], what: &str| {
        for (k, (rx, ry)) in x.iter().zip(y).enumerate() {
            for (u, v) in rx.iter().zip(ry) {
                assert!(
                    (u - v).abs() <= 1e-8 * (1.0 + u.abs()),
                    "{what}[{k}]: {u} vs {v}: a stored TOPP profile must rebuild the trajectory"
                );
            }
        }
    };
    assert!(a.t.iter().zip(&b.t).all(|(u, v)| (u - v).abs() <= 1e-12));
    close(&a.q, &b.q, "q");
    close(&a.qd, &b.qd, "qd");
    close(&a.qdd, &b.qdd, "qdd");
    close(&a.tau, &b.tau, "tau");
    assert!((a.t[n - 1] - te).abs() < 1e-12);
    for i in 0..6 {
        assert!((a.q[0][i] - pb.start[i]).abs() < 1e-9);
        assert!((a.q[n - 1][i] - pb.goal[i]).abs() < 1e-9);
        assert!(a.qd[0][i].abs() < 1e-9 && a.qd[n - 1][i].abs() < 1e-9);
    }
    let lim = pb.limits.torque.as_ref().unwrap();
    let peak = a.peak_torque_ratio(lim).unwrap();
    assert!(
        peak.iter().all(|&p| p <= 1.0 + 1e-6),
        "peak torque ratios {peak:?}"
    );
    // Time-optimal: some joint runs at its torque limit.
    assert!(peak.iter().any(|&p| p > 0.98), "{peak:?}");
    // Consistent derivatives: central differences of q give q̇ (ṡ is continuous).
    let dt = a.t[1] - a.t[0];
    for k in (10..n - 10).step_by(97) {
        for i in 0..6 {
            let fd = (a.q[k + 1][i] - a.q[k - 1][i]) / (2.0 * dt);
            let scale = a.qd[k][i].abs().max(1e-2);
            assert!(
                (fd - a.qd[k][i]).abs() < 2e-3 * scale + 1e-5,
                "k {k} joint {i}: fd {fd} vs q̇ {}",
                a.qd[k][i]
            );
        }
    }
    // The same line timed by the spline GA (through 11 evenly spread knots on it, so that
    // the spline can cruise) is slower, but within 1.25 × t_TOPP.
    let len = (0..6)
        .map(|i| (pb.goal[i] - pb.start[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    let line =
        pumaga_ga::indirect::subdivide_path(&[pb.start.clone(), pb.goal.clone()], len / 10.0)
            .unwrap();
    assert!(line.len() == 11 || line.len() == 12, "{}", line.len());
    let mut spline = PlannerParams::default();
    spline.timing.interpolation = Interpolation::ClampedCubic;
    let c = plan(
        pb,
        Method::Timing,
        &spline,
        Some(&line),
        &RunControl::seed(0),
    )
    .unwrap();
    assert!(c.solved);
    assert_eq!(c.interpolation.map(|i| i.name()), Some("clamped_cubic"));
    assert!(c.topp.is_none());
    let tc = c.metrics.t_e.unwrap();
    assert!(tc > te && tc < 1.25 * te, "spline {tc} vs TOPP {te}");
}

fn single_joint_problem(dq: f64, limits: Limits) -> PlanningProblem {
    let model = pumaga_core::robots::puma560();
    let start = vec![0.1, -1.0, 0.2, 0.0, 0.3, 0.0];
    let mut goal = start.clone();
    goal[0] += dq;
    PlanningProblem::new(model, Scene::empty(), start, goal, limits).unwrap()
}

#[test]
fn topp_single_joint_acceleration_limit_is_bang_bang() {
    // One joint moving Δq under |q̈| ≤ a: the time-optimal motion is bang-bang, 2√(Δq/a);
    // the two-knot clamped cubic (a smoothstep, peak |q̈| = 6Δq/T²) takes √(6Δq/a), i.e.
    // √6/2 ≈ 1.2247 times as long.
    let (dq, a) = (1.2, 3.0);
    let pb = single_joint_problem(
        dq,
        Limits {
            acceleration: Some(vec![a; 6]),
            ..Limits::default()
        },
    );
    let knots = [pb.start.clone(), pb.goal.clone()];
    let mut p = TimeOptimizerParams {
        interpolation: Interpolation::Topp,
        ..TimeOptimizerParams::default()
    };
    let r = time_path(&pb, &knots, &p, &RunControl::seed(0)).unwrap();
    assert!(r.solved, "{:?}", r.reason);
    let exact = 2.0 * (dq / a).sqrt();
    let te = r.metrics.t_e.unwrap();
    // Slower than exact by about the safety margin on the limits (t ∝ 1/√a).
    assert!(te >= exact * (1.0 - 1e-9), "{te} vs {exact}");
    assert!(te < exact * 1.002, "{te} vs {exact}");
    let smp = sample_result(&pb.model, &r, 2001).unwrap().unwrap();
    let peak = smp.qdd.iter().map(|r| r[0].abs()).fold(0.0, f64::max);
    assert!(peak <= a && peak > 0.99 * a, "peak q̈ {peak}");
    p.interpolation = Interpolation::ClampedCubic;
    let c = time_path(&pb, &knots, &p, &RunControl::seed(0)).unwrap();
    assert!(c.solved);
    let ratio = c.metrics.te_over_ttopp.unwrap();
    assert!((c.metrics.t_e.unwrap() - (6.0 * dq / a).sqrt()).abs() < 1e-9);
    assert!((ratio - 1.5f64.sqrt()).abs() < 0.005, "t_e/t_TOPP {ratio}");
}

#[test]
fn topp_rejects_limits_it_cannot_handle() {
    // Tse & Wang limit jerk: TOPP cannot (its jerk is unbounded); the error names the key.
    let s = load_scenario(repo("scenarios/thesis/tse_wang.toml")).unwrap();
    let knots = s.knots.clone().unwrap();
    let e = plan(
        &s.problem,
        Method::Timing,
        &topp_params(),
        Some(&knots),
        &RunControl::seed(0),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("timing.interpolation") && e.contains("jerk"),
        "{e}"
    );
    // The key parses from a scenario's [planner.timing] table; unknown values are errors.
    let ok: PlannerParams = toml::from_str("[timing]\ninterpolation = \"topp\"").unwrap();
    assert_eq!(ok.timing.interpolation, Interpolation::Topp);
    assert!(toml::from_str::<PlannerParams>("[timing]\ninterpolation = \"quintic\"").is_err());
}

/// Three knots with a corner (joint 1 0° → 120°, then joints 4 and 6 0° → 120°, which with
/// q5 = 0 leave the tool point where it is): the spline through them overshoots joint 1
/// beyond 120° on the second segment. Returns the problem with a small sphere on the
/// overshoot of the spline timed in free space by `interpolation` (kinematic limits).
fn corner_case(
    interpolation: Interpolation,
) -> (PlanningProblem, Vec<Vec<f64>>, TimeOptimizerParams) {
    let deg = std::f64::consts::PI / 180.0;
    let knots: Vec<Vec<f64>> = [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [120.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [120.0, 0.0, 0.0, 120.0, 0.0, 120.0],
    ]
    .iter()
    .map(|r| r.iter().map(|v| v * deg).collect())
    .collect();
    let model = pumaga_core::robots::puma560();
    let limits = Limits {
        velocity: Some(vec![1.0; 6]),
        acceleration: Some(vec![2.0; 6]),
        ..Limits::default()
    };
    let params = TimeOptimizerParams {
        interpolation,
        knot_insertion_rounds: 0,
        ..TimeOptimizerParams::default()
    };
    let free = PlanningProblem::new(
        model.clone(),
        Scene::empty(),
        knots[0].clone(),
        knots[2].clone(),
        limits.clone(),
    )
    .unwrap();
    let r = time_path(&free, &knots, &params, &RunControl::seed(0)).unwrap();
    assert!(r.solved, "{:?}", r.reason);
    // The geometric spline of that timing, and its joint-1 overshoot.
    let h: Vec<f64> = match &r.topp {
        Some(p) => p.intervals.clone(),
        None => {
            r.t.as_ref()
                .unwrap()
                .windows(2)
                .map(|w| w[1] - w[0])
                .collect()
        }
    };
    let spline = ClampedSpline::new(&knots, &h).unwrap();
    let mut q = vec![0.0; 6];
    let (mut best, mut qbest) = (f64::NEG_INFINITY, q.clone());
    let dur = spline.duration();
    for k in 0..=2000 {
        spline.position(dur * k as f64 / 2000.0, &mut q);
        if q[0] > best {
            best = q[0];
            qbest.clone_from(&q);
        }
    }
    assert!(
        best > knots[1][0] + 2.0 * deg,
        "test set-up: overshoot only {}",
        best - knots[1][0]
    );
    let mut d = pumaga_core::kinematics::Data::new(&model);
    pumaga_core::kinematics::forward(&model, &mut d, &qbest).unwrap();
    let tip = d.tool.translation.vector;
    let scene = Scene::new(vec![Obstacle::sphere(Point3::from(tip), 0.01).unwrap()]).unwrap();
    let pb =
        PlanningProblem::new(model, scene, knots[0].clone(), knots[2].clone(), limits).unwrap();
    let (v, _) = pumaga_ga::result::verify_path(&pb, &knots).unwrap();
    assert!(v.collision_free, "test set-up: the chords must be free");
    (pb, knots, params)
}

#[test]
fn knot_insertion_turns_a_colliding_spline_into_a_verified_one() {
    for interpolation in [Interpolation::Topp, Interpolation::ClampedCubic] {
        let (pb, knots, mut params) = corner_case(interpolation);
        let c = RunControl::seed(0);
        let bad = time_path(&pb, &knots, &params, &c).unwrap();
        assert!(
            !bad.solved && !bad.verification.collision_free,
            "{interpolation:?}: set-up"
        );
        params.knot_insertion_rounds = 8;
        let r = time_path(&pb, &knots, &params, &c).unwrap();
        assert!(r.solved, "{interpolation:?}: {:?}", r.reason);
        assert!(r.q.len() > knots.len());
        // The original knots are kept, in order; the motion is verified again independently.
        let mut it = r.q.iter();
        for k in &knots {
            assert!(it.any(|q| q == k), "{interpolation:?}: knot {k:?} lost");
        }
        let h: Vec<f64> = match &r.topp {
            Some(p) => p.intervals.clone(),
            None => {
                r.t.as_ref()
                    .unwrap()
                    .windows(2)
                    .map(|w| w[1] - w[0])
                    .collect()
            }
        };
        let spline = ClampedSpline::new(&r.q, &h).unwrap();
        assert!(verify_spline_motion(&pb, &spline).unwrap().free);
    }
}

#[test]
fn decimation_keeps_the_path_verified() {
    let s = load_scenario(repo("scenarios/thesis/example1_sphere3.toml")).unwrap();
    let pb = &s.problem;
    let params = s.planner_params().unwrap();
    let path = pumaga_ga::path::plan_path(pb, &params.path, &RunControl::seed(0)).unwrap();
    assert!(path.solved);
    let tol = 0.15;
    let dec = decimate_path(pb, &path.q, tol).unwrap();
    assert!(
        dec.len() >= 2 && dec.len() < path.q.len() / 2,
        "{} of {}",
        dec.len(),
        path.q.len()
    );
    assert_eq!(dec.first(), path.q.first());
    assert_eq!(dec.last(), path.q.last());
    // A subsequence, every dropped configuration within `tol` of the chord that replaced it,
    // every chord collision-free.
    let idx: Vec<usize> = dec
        .iter()
        .map(|q| path.q.iter().position(|p| p == q).unwrap())
        .collect();
    assert!(idx.windows(2).all(|w| w[0] < w[1]));
    for w in idx.windows(2) {
        let (a, b) = (&path.q[w[0]], &path.q[w[1]]);
        for p in &path.q[w[0] + 1..w[1]] {
            let dist = (0..=1000)
                .map(|k| {
                    let t = k as f64 / 1000.0;
                    (0..6)
                        .map(|i| (p[i] - a[i] - t * (b[i] - a[i])).powi(2))
                        .sum::<f64>()
                        .sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                dist <= tol + 1e-3,
                "dropped configuration {dist} from its chord"
            );
        }
    }
    let (v, _) = pumaga_ga::result::verify_path(pb, &dec).unwrap();
    assert!(v.passed(), "{v:?}");
    // Timed, the decimated path gives a verified motion (TOPP: fast), and 0 keeps all.
    let mut tp = params.timing.clone();
    tp.interpolation = Interpolation::Topp;
    let r = time_path(pb, &dec, &tp, &RunControl::seed(0)).unwrap();
    assert!(r.solved, "{:?}", r.reason);
    assert_eq!(decimate_path(pb, &path.q, 0.0).unwrap(), path.q);
    assert!(decimate_path(pb, &path.q, -1.0).is_err());
}

#[test]
fn spline_overshooting_a_joint_limit_gets_knots_until_it_stays_within() {
    // Joint 1 climbs to just below its upper limit at the middle knot and stays there while
    // joint 5 moves: the chord-length spline through the knots (TOPP's path) leaves the limit
    // on the second segment. Knots are inserted until it stays within, and the timing is
    // verified.
    let model = pumaga_core::robots::puma560();
    let hi = model.joints[0].limits.max;
    let knots_below = |gap: f64| {
        vec![
            vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            vec![hi - gap, 0.0, 0.0, 0.0, 0.0, 0.0],
            vec![hi - gap, 0.0, 0.0, 0.0, 1.0, 0.0],
        ]
    };
    let chord_spline = |k: &[Vec<f64>]| {
        let h: Vec<f64> = k
            .windows(2)
            .map(|w| {
                w[0].iter()
                    .zip(&w[1])
                    .map(|(x, y)| (x - y) * (x - y))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        ClampedSpline::new(k, &h).unwrap()
    };
    let at_limit = chord_spline(&knots_below(0.0));
    let (_, top) = at_limit.segment_range(1, 0);
    let gap = 0.25 * (top - hi);
    assert!(gap > 1e-4, "test set-up: no overshoot ({top} vs {hi})");
    let knots = knots_below(gap);
    let spline = chord_spline(&knots);
    let t1 = spline.knot_times()[1];
    let dur = spline.duration();
    let sampled = (0..=2000)
        .map(|k| {
            let mut q = [0.0; 6];
            spline.position(t1 + (dur - t1) * k as f64 / 2000.0, &mut q);
            q[0]
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let (lo_1, hi_1) = spline.segment_range(1, 0);
    assert!(
        sampled > hi,
        "test set-up: the spline stays within ({sampled} vs {hi})"
    );
    assert!(
        hi_1 >= sampled && hi_1 - sampled < 1e-6 && lo_1 >= hi - gap - 1e-12,
        "range {lo_1}..{hi_1}, sampled {sampled}, limit {hi}"
    );
    let (a, c) = (knots[0].clone(), knots[2].clone());
    let pb = PlanningProblem::new(
        model,
        Scene::empty(),
        a,
        c,
        Limits {
            velocity: Some(vec![2.0; 6]),
            acceleration: Some(vec![5.0; 6]),
            ..Limits::default()
        },
    )
    .unwrap();
    let p = TimeOptimizerParams {
        interpolation: Interpolation::Topp,
        ..TimeOptimizerParams::default()
    };
    let r = time_path(&pb, &knots, &p, &RunControl::seed(0)).unwrap();
    assert!(r.solved, "{:?}", r.reason);
    assert!(r.verification.within_joint_limits);
    assert!(r.q.len() > knots.len(), "no knot was inserted");
    let smp = sample_result(&pb.model, &r, 4001).unwrap().unwrap();
    let top = smp.q.iter().map(|q| q[0]).fold(f64::NEG_INFINITY, f64::max);
    assert!(top <= hi, "{top} > {hi}");
}
