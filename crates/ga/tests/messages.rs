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
