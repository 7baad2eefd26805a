//! Messages a user reads: failed verifications in words, collisions naming links.

use pumaga_ga::scenario::parse_scenario;
use pumaga_ga::Verification;
use std::path::Path;

#[test]
fn failed_verifications_are_described_in_words() {
    let ok = Verification {
        collision_free: true,
        within_joint_limits: true,
        endpoints_match: true,
        motion_check_steps: 10,
        limits: vec![("torque".into(), true)],
    };
    assert!(ok.passed() && ok.failures().is_empty());
    let bad = Verification {
        collision_free: false,
        limits: vec![("velocity".into(), true), ("torque".into(), false)],
        ..ok
    };
    let f = bad.failures();
    assert_eq!(
        f,
        "not collision-free (conservative motion check), torque limit exceeded"
    );
    assert!(!f.contains("Verification {"), "{f}");
}

#[test]
fn a_start_in_collision_names_the_link() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = r#"
name = "ur5"
method = "path"
units = { angle = "deg", length = "m" }
[robot]
urdf = "robots/urdf/ur5_primitives.urdf"
srdf = "robots/urdf/ur5_primitives.srdf"
base_link = "base_link"
tip_link = "tool0"
[start]
q = [0.0, -90.0, 0.0, -90.0, 0.0, 0.0]
[goal]
q = [45.0, -60.0, 100.0, -130.0, -90.0, 0.0]
[[obstacles]]
type = "sphere"
center = [0.0, 0.0, 0.3]
radius = 0.1
"#;
    let e = parse_scenario(text, "ur5.toml", &root)
        .unwrap_err()
        .to_string();
    assert!(e.contains("start") && e.contains("in collision"), "{e}");
    assert!(e.contains("_link)"), "the link is named: {e}");
}

/// A path that no timing can make meet the limits (gravity alone exceeds these torques) is an
/// unsolved `indirect` result that says why, not an error; the message names the limits set.
#[test]
fn an_untimeable_path_is_an_unsolved_result_with_a_reason() {
    use pumaga_ga::planner::{plan, Method, PlannerParams};
    use pumaga_ga::RunControl;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let s = pumaga_ga::scenario::load_scenario(root.join("scenarios/thesis/example1_none.toml"))
        .unwrap();
    let mut p = s.problem.clone();
    p.limits.torque = Some(vec![1e-3; 6]);
    let mut params = PlannerParams::default();
    params.path.ga.max_generations = 5;
    params.timing.ga.max_generations = 5;
    let r = plan(&p, Method::Indirect, &params, None, &RunControl::seed(0)).unwrap();
    assert!(!r.solved);
    let reason = r.reason.unwrap();
    assert!(
        reason.contains("could not be timed") && reason.contains("torque"),
        "{reason}"
    );
    assert!(!reason.contains("Limits {"), "{reason}");
}
