//! Robot files: `robots/puma560.toml` against the built-in Puma 560, the documented example,
//! TOML ↔ JSON round trips, and error messages that name the key and the file.

use proptest::prelude::*;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::{Rotation3, Vector3};
use pumaga_core::robot_file::{
    load_robot_file, parse_robot_json, parse_robot_toml, rotation_from_rpy, rpy_from_rotation,
    save_robot_file, to_robot_json, to_robot_toml,
};
use pumaga_core::robots::puma560;
use pumaga_core::urdf::{load_urdf, UrdfOptions};
use pumaga_core::{Model, Pose};
use std::path::PathBuf;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn pose_diff(a: &Pose, b: &Pose) -> f64 {
    (a.to_homogeneous() - b.to_homogeneous()).amax()
}

/// Asserts that two models agree in every field to `tol`.
fn assert_models_close(a: &Model, b: &Model, tol: f64) {
    assert_eq!(a.name, b.name);
    assert_eq!(a.dof(), b.dof());
    for (i, (ja, jb)) in a.joints.iter().zip(&b.joints).enumerate() {
        assert_eq!(ja.name, jb.name, "joint {i}");
        assert_eq!(ja.kind, jb.kind, "joint {i}");
        assert!(pose_diff(&ja.origin, &jb.origin) <= tol, "joint {i} origin");
        assert!((ja.offset - jb.offset).abs() <= tol, "joint {i} offset");
        assert_eq!(ja.mdh.is_some(), jb.mdh.is_some(), "joint {i} mdh");
        if let (Some(ma), Some(mb)) = (ja.mdh, jb.mdh) {
            for (x, y) in [
                (ma.alpha, mb.alpha),
                (ma.a, mb.a),
                (ma.d, mb.d),
                (ma.theta, mb.theta),
            ] {
                assert!((x - y).abs() <= tol, "joint {i} mdh {ma:?} vs {mb:?}");
            }
        }
        let (la, lb) = (ja.limits, jb.limits);
        assert!((la.min - lb.min).abs() <= tol && (la.max - lb.max).abs() <= tol);
        for (x, y) in [
            (la.velocity, lb.velocity),
            (la.acceleration, lb.acceleration),
            (la.jerk, lb.jerk),
            (la.torque, lb.torque),
            (la.power, lb.power),
        ] {
            match (x, y) {
                (None, None) => {}
                (Some(x), Some(y)) => assert!((x - y).abs() <= tol * x.abs().max(1.0)),
                _ => panic!("joint {i} limits {la:?} vs {lb:?}"),
            }
        }
    }
    for (i, (la, lb)) in a.links.iter().zip(&b.links).enumerate() {
        assert!((la.mass - lb.mass).abs() <= tol, "link {i} mass");
        assert!((la.com - lb.com).amax() <= tol, "link {i} com");
        assert!((la.inertia - lb.inertia).amax() <= tol, "link {i} inertia");
    }
    assert_eq!(a.points.len(), b.points.len());
    for (pa, pb) in a.points.iter().zip(&b.points) {
        assert_eq!(pa.name, pb.name);
        assert_eq!(pa.frame, pb.frame);
        assert!((pa.local - pb.local).amax() <= tol, "point {}", pa.name);
    }
    assert_eq!(a.segments.len(), b.segments.len());
    for (sa, sb) in a.segments.iter().zip(&b.segments) {
        assert_eq!((sa.a, sa.b), (sb.a, sb.b));
        assert!((sa.radius - sb.radius).abs() <= tol);
    }
    assert_eq!(a.self_collision_pairs, b.self_collision_pairs);
    assert_eq!(a.significant_points, b.significant_points);
    assert!(pose_diff(&a.base, &b.base) <= tol, "base");
    assert!(pose_diff(&a.tool, &b.tool) <= tol, "tool");
    assert!((a.gravity - b.gravity).amax() <= tol);
}

#[test]
fn puma560_toml_equals_builtin() {
    let m = load_robot_file(repo_root().join("robots/puma560.toml")).unwrap();
    let b = puma560();
    assert_models_close(&m, &b, 1e-12);
    // And the same forward kinematics at Example 1's start (DESIGN.md check value).
    let q = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0].map(|d| d * DEG);
    let mut d = Data::new(&m);
    kinematics::forward(&m, &mut d, &q).unwrap();
    let g4 = kinematics::tool_point(&d).coords;
    assert!((g4 - Vector3::new(-0.60450, -0.71402, -0.11004)).amax() < 1e-5);
}

#[test]
fn every_file_in_robots_loads() {
    let mut n = 0;
    for entry in std::fs::read_dir(repo_root().join("robots")).unwrap() {
        let path = entry.unwrap().path();
        if matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("toml" | "json")
        ) {
            let m = load_robot_file(&path).unwrap_or_else(|e| panic!("{e}"));
            toml_json_round_trip(&m);
            n += 1;
        }
    }
    assert!(n >= 1);
}

/// The first ```toml block of the module documentation of `robot_file.rs`.
fn doc_example() -> String {
    let src = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src/robot_file.rs"),
    )
    .unwrap();
    let mut out = String::new();
    let mut inside = false;
    for line in src.lines() {
        let Some(doc) = line.strip_prefix("//!") else {
            continue;
        };
        let doc = doc.strip_prefix(' ').unwrap_or(doc);
        if !inside && doc.trim() == "```toml" {
            inside = true;
        } else if inside && doc.trim() == "```" {
            return out;
        } else if inside {
            out.push_str(doc);
            out.push('\n');
        }
    }
    panic!("no ```toml block in the module documentation");
}

#[test]
fn documented_example_parses_with_its_units() {
    let m = parse_robot_toml(&doc_example(), "doc-example.toml").unwrap();
    assert_eq!(m.name, "planar2");
    assert_eq!(m.dof(), 2);
    // Degrees and millimetres converted.
    assert!((m.joints[0].limits.min + 170.0 * DEG).abs() < 1e-15);
    assert!((m.joints[0].limits.velocity.unwrap() - std::f64::consts::PI).abs() < 1e-15);
    assert!((m.joints[0].limits.acceleration.unwrap() - 4.0 * std::f64::consts::PI).abs() < 1e-14);
    assert_eq!(m.joints[0].limits.torque, Some(50.0));
    assert_eq!(m.joints[0].limits.power, Some(200.0));
    assert!((m.joints[1].limits.jerk.unwrap() - 5000.0 * DEG).abs() < 1e-12);
    assert!((m.links[0].com - Vector3::new(0.2, 0.0, 0.0)).amax() < 1e-15);
    assert_eq!(m.links[1].inertia[(1, 1)], 0.02);
    assert!((m.segments[0].radius - 0.06).abs() < 1e-15);
    assert_eq!(m.significant_points, vec![1, 2]);
    // FK by hand: base at z = 0.5 turned 90° about z; links 0.4 m and 0.3 m (tool) long.
    let mut d = Data::new(&m);
    let (q1, q2) = (0.3, -0.7);
    kinematics::forward(&m, &mut d, &[q1, q2]).unwrap();
    let (x, y) = (
        0.4 * f64::cos(q1) + 0.3 * f64::cos(q1 + q2),
        0.4 * f64::sin(q1) + 0.3 * f64::sin(q1 + q2),
    );
    let expected = Vector3::new(-y, x, 0.5);
    assert!((kinematics::tool_point(&d).coords - expected).amax() < 1e-12);
    assert!((d.points[2].coords - expected).amax() < 1e-12);
}

fn toml_json_round_trip(m: &Model) {
    let t = to_robot_toml(m).unwrap();
    let from_toml = parse_robot_toml(&t, "round-trip.toml").unwrap();
    assert_models_close(&from_toml, m, 1e-12);
    let j = to_robot_json(&from_toml).unwrap();
    let from_json = parse_robot_json(&j, "round-trip.json").unwrap();
    assert_models_close(&from_json, m, 1e-12);
    // And back to TOML once more: the text is stable.
    let t2 = to_robot_toml(&from_json).unwrap();
    let again = parse_robot_toml(&t2, "round-trip-2.toml").unwrap();
    assert_models_close(&again, m, 1e-12);
}

#[test]
fn round_trips_toml_and_json() {
    toml_json_round_trip(&puma560());
    toml_json_round_trip(&parse_robot_toml(&doc_example(), "doc.toml").unwrap());
    // URDF imports: general origins with rotations at pitch ±90°, tools, many points.
    let opt = UrdfOptions::default();
    toml_json_round_trip(
        &load_urdf(data("ur5_primitives.urdf"), None, Some("tool0"), &opt).unwrap(),
    );
    toml_json_round_trip(
        &load_urdf(
            data("panda_collision.urdf"),
            None,
            Some("panda_hand_tcp"),
            &opt,
        )
        .unwrap(),
    );
}

#[test]
fn load_and_save_by_extension() {
    let dir = std::env::temp_dir().join(format!("pumaga-robot-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let m = puma560();
    for ext in ["toml", "json", "TOML"] {
        let p = dir.join(format!("puma.{ext}"));
        save_robot_file(&m, &p).unwrap();
        let back = load_robot_file(&p).unwrap();
        assert_models_close(&back, &m, 1e-12);
    }
    // JSON text is not TOML: the extension decides.
    let json = to_robot_json(&m).unwrap();
    let wrong = dir.join("puma_is_json.toml");
    std::fs::write(&wrong, json).unwrap();
    let e = load_robot_file(&wrong).unwrap_err().to_string();
    assert!(e.contains("puma_is_json.toml"), "{e}");
    let e = load_robot_file(dir.join("puma.yaml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("puma.yaml") && e.contains(".toml or .json"),
        "{e}"
    );
    let e = load_robot_file(dir.join("missing.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.toml"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A small valid robot file; tests break it in one place each.
const BASE: &str = r#"
name = "one"
units = { angle = "deg", length = "m" }
gravity = [0, 0, -9.81]
significant_points = ["tip"]

[[joints]]
name = "j1"
type = "revolute"
mdh = { alpha = 0, a = 0, d = 0, theta = 0 }
limits = { min = -90, max = 90 }

[[links]]
mass = 1.0
com = [0.1, 0, 0]
inertia = { ixx = 0.001, iyy = 0.01, izz = 0.01 }

[[points]]
name = "tip"
frame = 1
local = [0.2, 0, 0]

[[segments]]
a = "tip"
b = "tip"
radius = 0.05
"#;

fn toml_error(text: &str) -> String {
    parse_robot_toml(text, "bad-robot.toml")
        .unwrap_err()
        .to_string()
}

fn assert_names(msg: &str, keys: &[&str]) {
    assert!(msg.contains("bad-robot"), "file not named: {msg}");
    for k in keys {
        assert!(msg.contains(k), "`{k}` not named: {msg}");
    }
}

#[test]
fn base_file_is_valid() {
    let m = parse_robot_toml(BASE, "base.toml").unwrap();
    assert_eq!(m.dof(), 1);
    assert!((m.joints[0].limits.max - 90.0 * DEG).abs() < 1e-15);
}

#[test]
fn unknown_keys_are_errors_naming_them() {
    let e = toml_error(&BASE.replace("mass = 1.0", "mass = 1.0\nmas = 2.0"));
    assert_names(&e, &["unknown field", "mas"]);
    let e = toml_error(&format!("colour = \"red\"\n{BASE}"));
    assert_names(&e, &["unknown field", "colour"]);
    let e = toml_error(&BASE.replace("min = -90,", "min = -90, speed = 3,"));
    assert_names(&e, &["unknown field", "speed"]);
    let e = toml_error(&BASE.replace("iyy = 0.01,", "iyy = 0.01, iqq = 0,"));
    assert_names(&e, &["unknown field", "iqq"]);
    let e = toml_error(&BASE.replace("length = \"m\"", "length = \"m\", time = \"s\""));
    assert_names(&e, &["unknown field", "time"]);
    // JSON too.
    let m = parse_robot_toml(BASE, "base.toml").unwrap();
    let j = to_robot_json(&m)
        .unwrap()
        .replacen("\"mass\"", "\"weight\": 3, \"mass\"", 1);
    let e = parse_robot_json(&j, "bad-robot.json")
        .unwrap_err()
        .to_string();
    assert_names(&e, &["unknown field", "weight"]);
}

#[test]
fn missing_fields_are_errors_naming_them() {
    assert_names(
        &toml_error(&BASE.replace("mass = 1.0\n", "")),
        &["missing field", "mass"],
    );
    assert_names(
        &toml_error(&BASE.replace("units = { angle = \"deg\", length = \"m\" }\n", "")),
        &["missing field", "units"],
    );
    assert_names(
        &toml_error(&BASE.replace("angle = \"deg\", ", "")),
        &["missing field", "angle"],
    );
    assert_names(
        &toml_error(&BASE.replace("gravity = [0, 0, -9.81]\n", "")),
        &["missing field", "gravity"],
    );
    assert_names(
        &toml_error(&BASE.replace(
            "mdh = { alpha = 0, a = 0, d = 0, theta = 0 }",
            "mdh = { alpha = 0, a = 0, d = 0 }",
        )),
        &["missing field", "theta"],
    );
    assert_names(
        &toml_error(&BASE.replace("mdh = { alpha = 0, a = 0, d = 0, theta = 0 }\n", "")),
        &["joints[0] (j1).mdh/origin"],
    );
    assert_names(
        &toml_error(&BASE.replace("[[links]]\nmass = 1.0\ncom = [0.1, 0, 0]\ninertia = { ixx = 0.001, iyy = 0.01, izz = 0.01 }\n", "")),
        &["missing field", "links"],
    );
}

#[test]
fn bad_values_are_errors_naming_the_key() {
    assert_names(
        &toml_error(&BASE.replace("min = -90, max = 90", "min = 90, max = -90")),
        &["joints[0] (j1).limits", "min"],
    );
    assert_names(
        &toml_error(&BASE.replace("max = 90", "max = nan")),
        &["joints[0] (j1).limits.max", "NaN"],
    );
    assert_names(
        &toml_error(&BASE.replace("mass = 1.0", "mass = nan")),
        &["links[0].mass"],
    );
    assert_names(
        &toml_error(&BASE.replace("mass = 1.0", "mass = -1.0")),
        &["links[0].mass"],
    );
    assert_names(
        &toml_error(&BASE.replace("ixx = 0.001", "ixx = inf")),
        &["links[0].inertia.ixx"],
    );
    assert_names(
        &toml_error(&BASE.replace("radius = 0.05", "radius = -0.05")),
        &["segments[0].radius"],
    );
    assert_names(
        &toml_error(&BASE.replace("radius = 0.05", "radius = nan")),
        &["segments[0].radius"],
    );
    assert_names(
        &toml_error(&BASE.replace("length = \"m\"", "length = \"inch\"")),
        &["units.length", "inch"],
    );
    assert_names(
        &toml_error(&BASE.replace("angle = \"deg\"", "angle = \"grad\"")),
        &["units.angle", "grad"],
    );
    assert_names(
        &toml_error(&BASE.replace("type = \"revolute\"", "type = \"spherical\"")),
        &["joints[0] (j1).type", "spherical"],
    );
    assert_names(
        &toml_error(&BASE.replace("com = [0.1, 0, 0]", "com = [0.1, 0]")),
        &["links[0].com", "2 entries, expected 3"],
    );
    assert_names(
        &toml_error(&BASE.replace("local = [0.2, 0, 0]", "local = [0.2, 0, 0, 1]")),
        &["points[0] (tip).local"],
    );
    assert_names(
        &toml_error(&BASE.replace("a = \"tip\"", "a = \"elbow\"")),
        &["segments[0].a", "elbow"],
    );
    assert_names(
        &toml_error(&BASE.replace(
            "significant_points = [\"tip\"]",
            "significant_points = [\"toe\"]",
        )),
        &["significant_points[0]", "toe"],
    );
    assert_names(
        &toml_error(&BASE.replace("frame = 1", "frame = 2")),
        &["points[0] (tip).frame"],
    );
    assert_names(
        &toml_error(&BASE.replace(
            "mdh = { alpha = 0, a = 0, d = 0, theta = 0 }",
            "mdh = { alpha = 0, a = 0, d = 0, theta = 0 }\norigin = { xyz = [0, 0, 0] }",
        )),
        &["joints[0] (j1).mdh/origin", "not both"],
    );
    assert_names(
        &toml_error(&BASE.replace(
            "inertia = { ixx = 0.001, iyy = 0.01, izz = 0.01 }",
            "inertia = [[1, 0, 0], [0, 1, 0]]",
        )),
        &["links[0].inertia"],
    );
    // Not a valid inertia tensor (triangle inequality).
    assert_names(
        &toml_error(&BASE.replace("ixx = 0.001", "ixx = 0.05")),
        &["links[0].inertia", "triangle"],
    );
    assert_names(
        &toml_error(&BASE.replace(
            "significant_points = [\"tip\"]",
            "significant_points = [\"tip\"]\nself_collision = [[0, 0]]",
        )),
        &["self_collision_pairs[0]"],
    );
}

#[test]
fn full_matrix_inertia_and_origin_joints() {
    let text = BASE
        .replace(
            "inertia = { ixx = 0.001, iyy = 0.01, izz = 0.01 }",
            "inertia = [[0.002, 0.0001, 0], [0.0001, 0.01, 0], [0, 0, 0.011]]",
        )
        .replace(
            "mdh = { alpha = 0, a = 0, d = 0, theta = 0 }",
            "origin = { xyz = [0, 0, 0.3], rpy = [90, 0, 0] }\noffset = 10",
        )
        .replace(
            "units = { angle = \"deg\", length = \"m\" }",
            "units = { angle = \"deg\", length = \"mm\" }",
        )
        .replace("com = [0.1, 0, 0]", "com = [100, 0, 0]")
        .replace("local = [0.2, 0, 0]", "local = [200, 0, 0]")
        .replace("radius = 0.05", "radius = 50");
    let m = parse_robot_toml(&text, "x.toml").unwrap();
    assert_eq!(m.links[0].inertia[(0, 1)], 0.0001);
    assert_eq!(m.links[0].inertia[(1, 0)], 0.0001);
    assert!((m.joints[0].offset - 10.0 * DEG).abs() < 1e-15);
    assert!((m.joints[0].origin.translation.vector.z - 0.3e-3).abs() < 1e-15);
    // Roll 90°: the joint's z axis is world −y.
    let z = m.joints[0].origin.rotation * Vector3::z();
    assert!((z - Vector3::new(0.0, -1.0, 0.0)).amax() < 1e-15);
    toml_json_round_trip(&m);
}

proptest! {
    /// rpy_from_rotation inverts rotation_from_rpy to rounding, also at and near pitch ±90°.
    #[test]
    fn rpy_round_trip(
        roll in -3.1f64..3.1, yaw in -3.1f64..3.1,
        pitch in prop_oneof![-1.5f64..1.5, Just(std::f64::consts::FRAC_PI_2), Just(-std::f64::consts::FRAC_PI_2),
                             (1.0f64..1.0e6).prop_map(|k| std::f64::consts::FRAC_PI_2 - 1.0 / k)],
    ) {
        let r = rotation_from_rpy(&Vector3::new(roll, pitch, yaw));
        let back = rotation_from_rpy(&rpy_from_rotation(&r));
        prop_assert!((r.matrix() - back.matrix()).amax() < 1e-14);
        let r2: Rotation3<f64> = r;
        prop_assert!((r2.matrix() - back.matrix()).amax() < 1e-14);
    }
}
