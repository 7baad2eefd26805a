//! Timed results as functions of time (`sampling::Motion`): the state at any time agrees with
//! the uniform samples and with finite differences of itself; exact controller periods
//! (`step_times`); the ROS JointTrajectory export; results read back from JSON, non-finite
//! metrics included.

use pumaga_ga::planner::{plan, sample_result, Method, PlannerParams};
use pumaga_ga::sampling::{step_times, uniform_times, Motion, RosDuration};
use pumaga_ga::scenario::load_scenario;
use pumaga_ga::timing::Interpolation;
use pumaga_ga::{PlanResult, RunControl};
use std::path::{Path, PathBuf};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

/// Example 1's joint-space straight line timed under the Puma's limits, by the spline GA
/// and by TOPP-RA.
fn timed_results() -> (pumaga_ga::scenario::Scenario, Vec<PlanResult>) {
    let s = load_scenario(repo("scenarios/thesis/example1_none.toml")).unwrap();
    let mut out = Vec::new();
    for interpolation in [Interpolation::ClampedCubic, Interpolation::Topp] {
        let mut p = PlannerParams::default();
        p.timing.interpolation = interpolation;
        p.timing.ga.max_generations = 30;
        let r = plan(&s.problem, Method::Timing, &p, None, &RunControl::seed(0)).unwrap();
        assert!(r.solved, "{:?}", r.reason);
        out.push(r);
    }
    (s, out)
}

#[test]
fn step_times_are_exact_periods_ending_at_the_duration() {
    let t = step_times(1.0, 0.3).unwrap();
    assert_eq!(t.len(), 5);
    for (k, v) in t[..4].iter().enumerate() {
        assert_eq!(*v, k as f64 * 0.3);
    }
    assert_eq!(t[4], 1.0);
    // A multiple of dt: no duplicate last sample, however the division rounds.
    for (d, dt) in [(0.8, 0.008), (1.0, 0.01), (0.3, 0.1), (2.5, 0.5)] {
        let t = step_times(d, dt).unwrap();
        assert_eq!(*t.last().unwrap(), d);
        for w in t.windows(2) {
            let h = w[1] - w[0];
            assert!(h > 0.5 * dt && h <= dt * (1.0 + 1e-9), "{d}/{dt}: step {h}");
        }
        assert_eq!(t.len(), (d / dt).round() as usize + 1, "{d}/{dt}");
    }
    assert_eq!(step_times(0.0, 0.01).unwrap(), vec![0.0]);
    for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(step_times(1.0, dt).is_err(), "{dt}");
    }
    assert!(step_times(1e6, 1e-9)
        .unwrap_err()
        .to_string()
        .contains("dt"));
    let u = uniform_times(2.0, 5);
    assert_eq!(u, vec![0.0, 0.5, 1.0, 1.5, 2.0]);
}

#[test]
fn ros_durations_round_to_the_nanosecond() {
    let d = RosDuration::from_secs(1.5);
    assert_eq!((d.sec, d.nanosec), (1, 500_000_000));
    let d = RosDuration::from_secs(0.008 * 3.0);
    assert_eq!((d.sec, d.nanosec), (0, 24_000_000));
    let d = RosDuration::from_secs(2.999_999_999_9);
    assert_eq!((d.sec, d.nanosec), (3, 0));
    assert!((RosDuration::from_secs(12.345_678_9).as_secs() - 12.345_678_9).abs() < 1e-9);
}

#[test]
fn motion_agrees_with_the_samples_and_with_its_own_derivatives() {
    let (s, results) = timed_results();
    let model = &s.problem.model;
    for r in &results {
        let mut m = Motion::of_result(r, None).unwrap().unwrap();
        let te = r.metrics.t_e.unwrap();
        assert!((m.duration() - te).abs() < 1e-12);
        let a = sample_result(model, r, 201).unwrap().unwrap();
        let b = m.samples(Some(model), &uniform_times(te, 201)).unwrap();
        assert_eq!(a, b);
        // Endpoints: the result's first and last configurations, at rest.
        assert_eq!(b.q[0], r.q[0]);
        for (u, v) in b.q[200].iter().zip(r.q.last().unwrap()) {
            assert!((u - v).abs() < 1e-9, "{u} vs {v}");
        }
        // Central differences of q and q̇ give q̇ and q̈ inside the motion.
        let h = 1e-6;
        let dof = m.dof();
        let (mut q, mut q0, mut q1) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        let (mut v, mut acc) = (vec![0.0; dof], vec![0.0; dof]);
        let (mut v0, mut v1, mut scratch) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        for k in 1..20 {
            let t = te * (k as f64 + 0.37) / 20.0;
            m.state(t, &mut q, &mut v, &mut acc);
            m.state(t - h, &mut q0, &mut v0, &mut scratch);
            m.state(t + h, &mut q1, &mut v1, &mut scratch);
            for i in 0..dof {
                let fd_v = (q1[i] - q0[i]) / (2.0 * h);
                let fd_a = (v1[i] - v0[i]) / (2.0 * h);
                assert!(
                    (fd_v - v[i]).abs() < 1e-5 * (1.0 + v[i].abs()),
                    "qd {t} {i}"
                );
                assert!(
                    (fd_a - acc[i]).abs() < 1e-3 * (1.0 + acc[i].abs()),
                    "qdd {t} {i}"
                );
            }
        }
        // Without a model: the kinematic part alone.
        let k = m.samples(None, &[0.0, te / 2.0, te]).unwrap();
        assert!(k.tau.is_empty() && k.power.is_empty());
        assert_eq!(k.q.len(), 3);
        // Times outside the motion are refused, naming the entry.
        let e = m.samples(Some(model), &[0.0, te * 1.01]).unwrap_err();
        assert!(e.to_string().contains("times[1]"), "{e}");
    }
}

#[test]
fn joint_trajectories_carry_the_samples_and_the_joint_names() {
    let (s, results) = timed_results();
    let model = &s.problem.model;
    let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
    let r = &results[1];
    let mut m = Motion::of_result(r, None).unwrap().unwrap();
    let times = step_times(m.duration(), 0.008).unwrap();
    let smp = m.samples(Some(model), &times).unwrap();
    let jt = smp.joint_trajectory(&names).unwrap();
    assert_eq!(jt.joint_names, names);
    assert_eq!(jt.points.len(), times.len());
    for (k, p) in jt.points.iter().enumerate() {
        assert_eq!(p.positions, smp.q[k]);
        assert_eq!(p.velocities, smp.qd[k]);
        assert_eq!(p.accelerations, smp.qdd[k]);
        assert_eq!(p.effort, smp.tau[k]);
        assert!((p.time_from_start.as_secs() - times[k]).abs() <= 5e-10);
    }
    assert!(smp.joint_trajectory(&names[..3]).is_err());
    let dir = std::env::temp_dir().join(format!("pumaga-motion-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("trajectory.yaml");
    jt.write_yaml(&f).unwrap();
    let text = std::fs::read_to_string(&f).unwrap();
    assert!(text.starts_with("joint_names: [\"joint1\", "), "{text}");
    assert_eq!(text.lines().count(), 2 + 5 * times.len());
    assert!(text.contains("time_from_start: {sec: 0, nanosec: 8000000}"));
}

#[test]
fn results_read_back_from_json_give_the_same_motion() {
    let (s, results) = timed_results();
    let model = &s.problem.model;
    for r in &results {
        let back: PlanResult = serde_json::from_str(&serde_json::to_string(r).unwrap()).unwrap();
        let a = sample_result(model, r, 101).unwrap().unwrap();
        let b = sample_result(model, &back, 101).unwrap().unwrap();
        for (x, y) in a.q.iter().flatten().zip(b.q.iter().flatten()) {
            assert!((x - y).abs() <= 1e-9, "{x} vs {y}");
        }
    }
    // NaN and ∞ are written as null and read back as NaN and ∞; unchecked flags as false.
    let mut r = results[0].clone();
    r.metrics.d_s = f64::NAN;
    r.metrics.min_clearance = f64::INFINITY;
    let mut v = serde_json::to_value(&r).unwrap();
    assert!(v["metrics"]["d_s"].is_null() && v["metrics"]["min_clearance"].is_null());
    v["verification"]["collision_free"] = serde_json::Value::Null;
    let back: PlanResult = serde_json::from_value(v).unwrap();
    assert!(back.metrics.d_s.is_nan());
    assert_eq!(back.metrics.min_clearance, f64::INFINITY);
    assert!(!back.verification.collision_free);
}
