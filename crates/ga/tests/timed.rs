//! The `timing` method end to end on the Tse & Wang data (thesis Tables 3.7, 3.8), and the
//! spline-motion collision check.

use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::nalgebra::Point3;
use pumaga_ga::scenario::load_scenario;
use pumaga_ga::timed::{time_configurations, verify_spline_motion};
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
    let r = time_configurations(&s.problem, &knots, &params, 0, None).unwrap();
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
