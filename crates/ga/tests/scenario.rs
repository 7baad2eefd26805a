//! Scenario files: every file in `scenarios/` loads and matches the thesis tables; malformed
//! scenarios give errors naming the key and the value.
#![allow(clippy::needless_range_loop)] // element-wise comparisons of two vectors

use pumaga_core::collision;
use pumaga_core::geometry::Obstacle;
use pumaga_core::kinematics::{forward, Data};
use pumaga_core::nalgebra::{Point3, Vector3};
use pumaga_core::robot_file::rpy_from_rotation;
use pumaga_ga::scenario::{load_scenario, parse_scenario, Scenario};
use std::path::{Path, PathBuf};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            scenario_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "toml") {
            out.push(p);
        }
    }
}

fn thesis(name: &str) -> Scenario {
    load_scenario(root().join("scenarios/thesis").join(name)).unwrap()
}

/// World position of the point named `name` at configuration `q`.
fn point_at(s: &Scenario, q: &[f64], name: &str) -> Point3<f64> {
    let m = s.model();
    let mut d = Data::new(m);
    forward(m, &mut d, q).unwrap();
    let i = m.points.iter().position(|p| p.name == name).unwrap();
    d.points[i]
}

/// Independent check of a configuration: joint limits, and positive clearance to every
/// obstacle and between the self-collision pairs.
fn assert_valid(s: &Scenario, q: &[f64], what: &str) {
    let m = s.model();
    assert_eq!(q.len(), m.dof(), "{what}");
    for (j, v) in m.joints.iter().zip(q) {
        assert!(
            *v >= j.limits.min && *v <= j.limits.max,
            "{what}: {} = {v}",
            j.name
        );
    }
    let mut d = Data::new(m);
    forward(m, &mut d, q).unwrap();
    let c = collision::clearance(m, &d, &s.problem.scene);
    assert!(c.distance > 0.0, "{what}: clearance {}", c.distance);
    let sc = collision::self_clearance(m, &d);
    assert!(sc.distance > 0.0, "{what}: self clearance {}", sc.distance);
    if std::env::var_os("SHOW_ERRORS").is_some() {
        println!(
            "{what}: clearance {:.4} m, self {:.4} m",
            c.distance, sc.distance
        );
    }
}

#[test]
fn every_scenario_file_loads_with_valid_start_and_goal() {
    let mut files = Vec::new();
    scenario_files(&root().join("scenarios"), &mut files);
    assert!(files.len() >= 15, "{files:?}");
    for f in &files {
        let s = load_scenario(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert!(!s.name.is_empty());
        assert_eq!(s.path, *f);
        assert_valid(&s, &s.problem.start, &format!("{} start", f.display()));
        assert_valid(&s, &s.problem.goal, &format!("{} goal", f.display()));
        assert!(s.echo.contains_key("units"));
    }
}

#[test]
fn example1_files_match_tables_3_1_and_3_2() {
    let start = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0];
    let goal = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0];
    let mut n_obstacles = Vec::new();
    for kind in ["none", "sphere", "cyl", "plate"] {
        for k in 1..=3 {
            let name = if kind == "none" {
                if k > 1 {
                    continue;
                }
                "example1_none.toml".to_string()
            } else {
                format!("example1_{kind}{k}.toml")
            };
            let s = thesis(&name);
            assert_eq!(s.method, pumaga_ga::Method::Path);
            for i in 0..6 {
                assert!(
                    (s.problem.start[i] - start[i] * DEG).abs() < 1e-12,
                    "{name}"
                );
                assert!((s.problem.goal[i] - goal[i] * DEG).abs() < 1e-12, "{name}");
            }
            // DESIGN.md check value: γ4 at the start configuration.
            let g4 = point_at(&s, &s.problem.start, "g4");
            let want = Point3::new(-0.60450, -0.71402, -0.11004);
            assert!((g4 - want).norm() < 2e-5, "{name}: γ4 = {g4}");
            // Torque limits of §3.5.2.2 from the model.
            assert_eq!(
                s.limits().torque.as_deref(),
                Some(&[140.0, 180.0, 140.0, 80.0, 80.0, 40.0][..])
            );
            let obs = s.problem.scene.obstacles();
            n_obstacles.push(obs.len());
            for o in obs {
                match (kind, o) {
                    ("sphere", Obstacle::Sphere(x)) => assert_eq!(x.radius, 0.15),
                    ("cyl", Obstacle::Capsule(x)) => {
                        assert_eq!(x.radius, 0.15);
                        assert_eq!((x.b - x.a).norm(), 2.0);
                    }
                    ("plate", Obstacle::Plate(p)) => {
                        assert_eq!(p.half_thickness(), 0.01);
                        let c = p.corners();
                        // 0.8 m × 2 m plates in a plane y = const.
                        assert!(c.iter().all(|q| q.y == c[0].y));
                        assert!(((c[1] - c[0]).norm() - 2.0).abs() < 1e-12);
                        assert!(((c[3] - c[0]).norm() - 0.8).abs() < 1e-12);
                    }
                    _ => panic!("{name}: unexpected obstacle {o:?}"),
                }
            }
        }
    }
    assert_eq!(n_obstacles, vec![0, 1, 2, 3, 1, 2, 3, 1, 2, 3]);
    // Table 3.2 centres of the three spheres.
    let s = thesis("example1_sphere3.toml");
    let centres: Vec<_> = s
        .problem
        .scene
        .obstacles()
        .iter()
        .map(|o| match o {
            Obstacle::Sphere(x) => x.center,
            _ => unreachable!(),
        })
        .collect();
    assert_eq!(
        centres,
        vec![
            Point3::new(-0.85, -0.40, 0.50),
            Point3::new(-0.75, 0.00, 0.50),
            Point3::new(-0.60, 0.20, 0.30)
        ]
    );
}

/// The plates of a scenario, their corner bounding box, and a check that every plate lies in
/// one face of that box.
/// Rounds to 1e-9 m (the tables give centimetres; P4 = P2 + P3 − P1 carries round-off).
fn round(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

fn plate_box(s: &Scenario) -> ([f64; 3], [f64; 3], Vec<(usize, f64)>) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let plates: Vec<_> = s
        .problem
        .scene
        .obstacles()
        .iter()
        .filter_map(|o| match o {
            Obstacle::Plate(p) => Some(*p),
            _ => None,
        })
        .collect();
    assert_eq!(plates.len(), 4);
    for p in &plates {
        assert_eq!(p.half_thickness(), 0.01);
        for c in p.corners() {
            for k in 0..3 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
    }
    let mut faces = Vec::new();
    for p in &plates {
        let c = p.corners();
        let axis = (0..3)
            .find(|&k| c.iter().all(|q| (q[k] - c[0][k]).abs() < 1e-12))
            .expect("plate in an axis-aligned plane");
        let v = c[0][axis];
        assert!(
            (v - lo[axis]).abs() < 1e-12 || (v - hi[axis]).abs() < 1e-12,
            "plate not on a box face"
        );
        // The plate covers the whole face.
        for k in (0..3).filter(|&k| k != axis) {
            let (a, b) = c
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
                    (a.min(q[k]), b.max(q[k]))
                });
            assert!((a - lo[k]).abs() < 1e-12 && (b - hi[k]).abs() < 1e-12);
        }
        faces.push((axis, round(v)));
    }
    (lo.map(round), hi.map(round), faces)
}

#[test]
fn example3_plates_bound_the_box_of_design_md() {
    let s = thesis("example3.toml");
    let (lo, hi, faces) = plate_box(&s);
    assert_eq!(lo, [-0.03, 0.79, 0.97]);
    assert_eq!(hi, [0.31, 0.99, 1.42]);
    assert_eq!(faces, vec![(0, 0.31), (2, 1.42), (0, -0.03), (2, 0.97)]);
    // First plate in three-point form: P4 = P2 + P3 − P1 is Table 3.5's P14.
    if let Obstacle::Plate(p) = &s.problem.scene.obstacles()[4] {
        let p14 = Point3::new(0.31, 0.99, 0.97);
        assert!(p.corners().iter().any(|c| (c - p14).norm() < 1e-12));
    } else {
        panic!("obstacle 4 is not a plate");
    }
    let caps = s
        .problem
        .scene
        .obstacles()
        .iter()
        .filter(|o| matches!(o, Obstacle::Capsule(c) if c.radius == 0.15))
        .count();
    assert_eq!(caps, 4);
    let q = [-7.5, -174.8, 46.4, 4.3, 16.5, -6.5];
    for i in 0..6 {
        assert!((s.problem.start[i] - q[i] * DEG).abs() < 1e-12);
    }
}

#[test]
fn example4_plates_bound_the_box_and_the_chosen_goal_matches_table_4_7() {
    let s = thesis("example4.toml");
    let (lo, hi, faces) = plate_box(&s);
    assert_eq!(lo, [0.45, -0.04, 0.89]);
    assert_eq!(hi, [0.67, 0.34, 1.38]);
    assert_eq!(faces, vec![(2, 0.89), (2, 1.38), (1, -0.04), (1, 0.34)]);
    assert_eq!(s.method, pumaga_ga::Method::Trajectory);
    let free = thesis("example4_free.toml");
    assert!(free.problem.scene.is_empty());
    assert_eq!(free.problem.start, s.problem.start);
    assert_eq!(free.problem.goal, s.problem.goal);
    // Straight-line distance of γ4 between start and goal vs Table 4.7's d_e = 1.7106 m.
    let a = point_at(&s, &s.problem.start, "g4");
    let b = point_at(&s, &s.problem.goal, "g4");
    let chord = (b - a).norm();
    if std::env::var_os("SHOW_ERRORS").is_some() {
        println!("example 4 chord {chord:.5} m");
    }
    // No path is shorter than the chord; the thesis' nearly straight path is 0.4 mm longer.
    assert!(chord < 1.7106 && chord > 1.7096, "chord {chord}");
}

#[test]
fn tse_wang_has_ten_knots_and_table_3_8_limits() {
    let s = thesis("tse_wang.toml");
    assert_eq!(s.method, pumaga_ga::Method::Timing);
    let k = s.knots.as_ref().unwrap();
    assert_eq!(k.len(), 10);
    assert!(s.intervals.is_none());
    for (mid, (a, b)) in [(1, (0, 2)), (8, (7, 9))] {
        for j in 0..6 {
            assert!((k[mid][j] - 0.5 * (k[a][j] + k[b][j])).abs() < 1e-12);
        }
    }
    assert_eq!(s.problem.start, k[0]);
    assert_eq!(s.problem.goal, k[9]);
    assert!((k[3][2] - 200.0 * DEG).abs() < 1e-12);
    let l = s.limits();
    let v = l.velocity.as_ref().unwrap();
    let a = l.acceleration.as_ref().unwrap();
    let j = l.jerk.as_ref().unwrap();
    for (got, want) in [
        (v, [100.0, 95.0, 100.0, 150.0, 130.0, 110.0]),
        (a, [45.0, 40.0, 75.0, 70.0, 90.0, 80.0]),
        (j, [60.0, 60.0, 55.0, 70.0, 75.0, 70.0]),
    ] {
        for i in 0..6 {
            assert!((got[i] - want[i] * DEG).abs() < 1e-12);
        }
    }
    assert!(l.torque.is_none() && l.power.is_none() && l.energy.is_none());
    // The time optimizer's defaults apply (the planner table is empty).
    assert!(s.planner_params().is_ok());
}

#[test]
fn default_scenario_is_a_small_puma_run() {
    let s = load_scenario(root().join("scenarios/default.toml")).unwrap();
    assert_eq!(s.model().name, "puma560");
    assert_eq!(s.problem.scene.len(), 1);
    assert!(s.planner_params().is_ok());
}

const BASE: &str = r#"
name = "test"
method = "path"
seed = 7
units = { angle = "deg", length = "m" }

[robot]
builtin = "puma560"

[start]
q = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0]

[goal]
q = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]

[[obstacles]]
type = "sphere"
center = [-0.85, -0.40, 0.50]
radius = 0.15
"#;

fn parse(text: &str) -> pumaga_core::Result<Scenario> {
    parse_scenario(text, "test.toml", &root().join("scenarios"))
}

#[test]
fn units_are_converted_everywhere() {
    let a = parse(BASE).unwrap();
    assert_eq!(a.seed, 7);
    let q = |v: [f64; 6]| {
        format!(
            "[{}]",
            v.iter()
                .map(|x| format!("{:.17}", x * DEG))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let text = format!(
        r#"
name = "test"
method = "path"
seed = 7
units = {{ angle = "rad", length = "mm" }}
[robot]
builtin = "puma560"
[start]
q = {}
[goal]
q = {}
[[obstacles]]
type = "sphere"
center = [-850, -400, 500]
radius = 150
[limits]
velocity = [1, 1, 1, 1, 1, 1]
"#,
        q([59.09, -145.38, 13.03, 1.13, 31.68, 0.0]),
        q([-34.65, -169.14, 58.56, 0.0, 15.78, 0.0])
    );
    let b = parse(&text).unwrap();
    for i in 0..6 {
        assert!((a.problem.start[i] - b.problem.start[i]).abs() < 1e-14);
        assert!((a.problem.goal[i] - b.problem.goal[i]).abs() < 1e-14);
    }
    match (
        &a.problem.scene.obstacles()[0],
        &b.problem.scene.obstacles()[0],
    ) {
        (Obstacle::Sphere(x), Obstacle::Sphere(y)) => {
            assert!((x.center - y.center).norm() < 1e-15);
            assert!((x.radius - y.radius).abs() < 1e-15);
        }
        _ => panic!(),
    }
    assert_eq!(b.limits().velocity.as_deref(), Some(&[1.0; 6][..]));
    assert!(b.limits().torque.is_some(), "model limits kept by default");
    // Degrees for velocity limits.
    let c = parse(&format!(
        "{BASE}\n[limits]\nvelocity = [90, 90, 90, 90, 90, 90]\n"
    ))
    .unwrap();
    assert!((c.limits().velocity.as_ref().unwrap()[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
}

#[test]
fn tool_pose_start_is_solved_by_ik() {
    let base = parse(BASE).unwrap();
    let m = base.model();
    let mut d = Data::new(m);
    forward(m, &mut d, &base.problem.start).unwrap();
    let p = d.tool.translation.vector;
    let rpy = rpy_from_rotation(&d.tool.rotation) / DEG;
    let pose = |q_ref: &str| {
        BASE.replace(
            "[start]\nq = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0]",
            &format!(
                "[start]\nposition = [{:.17}, {:.17}, {:.17}]\nrpy = [{:.17}, {:.17}, {:.17}]\n{q_ref}",
                p.x, p.y, p.z, rpy.x, rpy.y, rpy.z
            ),
        )
    };
    // With the Table 3.1 start as reference, the closed form returns that very branch.
    let s = parse(&pose("q_ref = [59, -145, 13, 1, 31, 0]")).unwrap();
    for i in 0..6 {
        assert!(
            (s.problem.start[i] - base.problem.start[i]).abs() < 1e-9,
            "{:?}",
            s.problem.start
        );
    }
    // Without a reference: some branch, but the same tool pose (FK round trip).
    let s = parse(&pose("")).unwrap();
    let mut d2 = Data::new(s.model());
    forward(s.model(), &mut d2, &s.problem.start).unwrap();
    assert!((d2.tool.translation.vector - p).norm() < 1e-9);
    assert!((d2.tool.rotation.matrix() - d.tool.rotation.matrix()).norm() < 1e-9);
    // An unreachable pose names the key.
    let far = BASE.replace(
        "[start]\nq = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0]",
        "[start]\nposition = [3.0, 0.0, 0.0]\nrpy = [0, 0, 0]",
    );
    let e = parse(&far).unwrap_err().to_string();
    assert!(e.contains("start.position"), "{e}");
}

#[test]
fn robot_file_and_urdf_robots() {
    // The repository's Puma robot file reproduces the built-in robot.
    let text = BASE.replace("builtin = \"puma560\"", "file = \"../robots/puma560.toml\"");
    let s = parse(&text).unwrap();
    let b = parse(BASE).unwrap();
    assert_eq!(s.model().dof(), 6);
    for (x, y) in s.problem.start.iter().zip(&b.problem.start) {
        assert_eq!(x, y);
    }
    let g4 = point_at(&s, &s.problem.start, "g4");
    assert!((g4 - Point3::new(-0.60450, -0.71402, -0.11004)).norm() < 2e-5);
    // A URDF arm (not Puma-like): the goal is a tool pose solved numerically.
    let urdf = r#"
name = "ur5"
method = "path"
units = { angle = "rad", length = "m" }
[robot]
urdf = "ur5_primitives.urdf"
tip_link = "tool0"
# The default pairs' capsules of base and upper arm overlap at this start.
self_collision = false
[start]
q = [0.0, -1.57, 1.57, 0.0, 1.57, 0.0]
[goal]
position = [0.3, 0.3, 0.4]
rpy = [3.14159, 0.0, 0.0]
q_ref = [0.5, -1.2, 1.5, -1.8, -1.57, 0.0]
"#;
    let data = root().join("crates/core/tests/data");
    let s = parse_scenario(urdf, "ur5.toml", &data).unwrap();
    assert_eq!(s.model().dof(), 6);
    let m = s.model();
    let mut d = Data::new(m);
    forward(m, &mut d, &s.problem.goal).unwrap();
    assert!((d.tool.translation.vector - Vector3::new(0.3, 0.3, 0.4)).norm() < 1e-5);
}

/// Asserts that parsing `text` fails with a message containing every needle.
fn fails(text: &str, needles: &[&str]) {
    match parse(text) {
        Ok(_) => panic!("parsed, expected an error with {needles:?}"),
        Err(e) => {
            let m = e.to_string();
            if std::env::var_os("SHOW_ERRORS").is_some() {
                println!("---\n{m}");
            }
            assert!(m.contains("test.toml"), "{m}");
            for n in needles {
                assert!(m.contains(n), "`{n}` not in: {m}");
            }
        }
    }
}

#[test]
fn malformed_scenarios_name_the_key_and_value() {
    let start = "q = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0]";
    fails(&format!("colour = \"red\"\n{BASE}"), &["colour"]);
    fails(
        &BASE.replace("radius = 0.15", "radius = 0.15\ncolour = 1"),
        &["colour"],
    );
    fails(
        &BASE.replace("units = { angle = \"deg\", length = \"m\" }", ""),
        &["units"],
    );
    fails(
        &BASE.replace("\"deg\"", "\"grad\""),
        &["units.angle", "grad"],
    );
    fails(
        &BASE.replace("length = \"m\"", "length = \"inch\""),
        &["units.length", "inch"],
    );
    fails(
        &BASE.replace(start, "q = [59.09, -145.38, 13.03, 1.13, 31.68]"),
        &["start.q", "5 entries, expected 6"],
    );
    fails(
        &BASE.replace("radius = 0.15", "radius = nan"),
        &["obstacles[0]", "radius", "NaN"],
    );
    fails(
        &BASE.replace("radius = 0.15", "radius = -0.1"),
        &["obstacles[0]", "radius"],
    );
    fails(
        &format!(
            "{BASE}\n[[obstacles]]\ntype = \"plate\"\npoints = [[0, 0, 1], [1, 0, 1], [2, 0, 1]]\nhalf_thickness = 0.01\n"
        ),
        &["obstacles[1]", "plate"],
    );
    fails(
        &format!(
            "{BASE}\n[[obstacles]]\ntype = \"plate\"\ncorners = [[0, 0, 1], [1, 0, 1], [1, 1, 1]]\nhalf_thickness = 0.01\n"
        ),
        &["obstacles[1].corners", "3 entries, expected 4"],
    );
    fails(
        &format!("{BASE}\n[[obstacles]]\ntype = \"torus\"\ncenter = [0, 0, 0]\n"),
        &["obstacles[1]", "torus"],
    );
    fails(
        &format!("{BASE}\n[[obstacles]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\n"),
        &["obstacles[1]", "missing field `radius`"],
    );
    // Start inside the sphere: centred on the tool point γ4 of the start.
    fails(
        &format!(
            "{BASE}\n[[obstacles]]\ntype = \"sphere\"\ncenter = [-0.6045, -0.71402, -0.11004]\nradius = 0.05\n"
        ),
        &["start", "collision", "obstacle 1"],
    );
    fails(
        &BASE.replace(start, "q = [59.09, -145.38, 13.03, 1.13, 131.68, 0.0]"),
        &["start.q[4]", "131.68 deg", "outside the limits"],
    );
    fails(
        &BASE.replace("q = [-34.65", "q = [-234.65"),
        &["goal.q[0]", "-234.65", "outside the limits"],
    );
    fails(
        &BASE.replace("\"path\"", "\"teleport\""),
        &["method", "teleport"],
    );
    fails(
        &BASE.replace("\"puma560\"", "\"puma900\""),
        &["robot.builtin", "puma900"],
    );
    fails(
        &BASE.replace("builtin = \"puma560\"", "file = \"no_such_robot.toml\""),
        &["robot.file", "no_such_robot.toml"],
    );
    fails(
        &BASE.replace(
            "builtin = \"puma560\"",
            "builtin = \"puma560\"\nfile = \"x.toml\"",
        ),
        &["robot", "exactly one"],
    );
    fails(
        &BASE.replace(
            "builtin = \"puma560\"",
            "builtin = \"puma560\"\ntip_link = \"x\"",
        ),
        &["robot.tip_link"],
    );
    fails(
        &BASE.replace("[goal]\nq = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]", ""),
        &["goal"],
    );
    fails(
        &BASE.replace(start, &format!("{start}\nposition = [0, 0, 1]")),
        &["start", "exactly one"],
    );
    fails(
        &format!("{BASE}\n[limits]\nvelocity = [1, 2]\n"),
        &["limits.velocity", "2 entries"],
    );
    fails(
        &format!("{BASE}\n[limits]\ntorque = [1, 1, 1, 1, 1, -1]\n"),
        &["limits.torque[5]", "positive"],
    );
    fails(&format!("{BASE}\n[limits]\nspeed = [1]\n"), &["speed"]);
    fails(
        &format!("{BASE}\n[timing]\nknots = [[0, 0, 0, 0, 0, 0]]\n"),
        &["timing"],
    );
    fails(
        &BASE.replace("\"path\"", "\"timing\""),
        &["timing", "knots"],
    );
    fails(&BASE.replace("seed = 7", "seed = -1"), &["seed"]);
    fails("name = \"x\"\nmethod = [", &["test.toml"]);
}

#[test]
fn timing_scenario_validation() {
    let t = r#"
name = "t"
method = "timing"
units = { angle = "deg", length = "m" }
[robot]
builtin = "puma560"
[timing]
knots = [[10, 15, 45, 5, 10, 6], [60, 25, 180, 20, 30, 40], [-50, 10, 50, -30, 10, 20]]
intervals = [1.5, 2.0]
"#;
    let s = parse(t).unwrap();
    assert_eq!(s.intervals, Some(vec![1.5, 2.0]));
    assert_eq!(s.seed, 0);
    fails(
        &t.replace("[1.5, 2.0]", "[1.5]"),
        &["timing.intervals", "1 entries, expected 2"],
    );
    fails(
        &t.replace("[1.5, 2.0]", "[1.5, 0.0]"),
        &["timing.intervals[1]"],
    );
    fails(
        &t.replace("180, 20", "280, 20"),
        &["timing.knots[1][2]", "280 deg"],
    );
    fails(
        &t.replace("[10, 15, 45, 5, 10, 6]", "[10, 15, 45]"),
        &["timing.knots[0]", "3 entries"],
    );
}

#[test]
fn every_obstacle_type_parses() {
    let text = format!(
        r#"{BASE}
[[obstacles]]
type = "capsule"
a = [1, 1, 0]
b = [1, 1, 1]
radius = 0.1
[[obstacles]]
type = "box"
center = [1.5, 0, 0]
half_extents = [0.1, 0.2, 0.3]
rpy = [0, 0, 90]
[[obstacles]]
type = "convex_hull"
points = [[2, 0, 0], [2.2, 0, 0], [2, 0.2, 0], [2, 0, 0.2]]
[[obstacles]]
type = "mesh"
vertices = [[0, 2, 0], [1, 2, 0], [0, 2, 1]]
triangles = [[0, 1, 2]]
"#
    );
    let s = parse(&text).unwrap();
    let o = s.problem.scene.obstacles();
    assert_eq!(o.len(), 5);
    assert!(matches!(o[1], Obstacle::Capsule(_)));
    match &o[2] {
        Obstacle::Box(b) => {
            assert_eq!(b.half_extents, Vector3::new(0.1, 0.2, 0.3));
            // rpy in degrees: yaw 90° turns the box x axis onto the world y axis.
            let x = b.pose.rotation * Vector3::x();
            assert!((x - Vector3::y()).norm() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(o[3], Obstacle::ConvexHull(_)));
    assert!(matches!(o[4], Obstacle::Mesh(_)));
    fails(
        &text.replace(
            "half_extents = [0.1, 0.2, 0.3]",
            "half_extents = [0.1, 0.2]",
        ),
        &["obstacles[2].half_extents", "2 entries"],
    );
    fails(
        &text.replace("triangles = [[0, 1, 2]]", "triangles = [[0, 1, 7]]"),
        &["obstacles[4]", "mesh"],
    );
}

#[test]
fn readme_example_parses() {
    let readme = std::fs::read_to_string(root().join("scenarios/README.md")).unwrap();
    let start = readme.find("```toml\n").unwrap() + 8;
    let end = start + readme[start..].find("```").unwrap();
    let b = parse(BASE).unwrap();
    let m = b.model();
    let mut d = Data::new(m);
    forward(m, &mut d, &b.problem.goal).unwrap();
    if std::env::var_os("SHOW_ERRORS").is_some() {
        println!(
            "{:?} {:?}",
            d.tool.translation.vector,
            rpy_from_rotation(&d.tool.rotation) / DEG
        );
    }
    let s = parse(&readme[start..end]).unwrap();
    assert_eq!(
        s.planner["path"]["ga"]["population_size"].as_integer(),
        Some(30)
    );
    assert_eq!(s.planner_params().unwrap().path.ga.population_size, 30);
    let mut d2 = Data::new(m);
    forward(m, &mut d2, &s.problem.goal).unwrap();
    assert!((d2.tool.translation.vector - d.tool.translation.vector).norm() < 1e-4);
    // The branch nearest to q_ref is Table 3.1's final configuration.
    for (x, y) in s.problem.goal.iter().zip(&b.problem.goal) {
        assert!((x - y).abs() < 1e-3, "{:?}", s.problem.goal);
    }
}

#[test]
fn urdf_with_srdf_and_exact_cylinders() {
    let ur5 = |extra: &str| {
        parse(&format!(
            r#"
name = "ur5"
method = "path"
units = {{ angle = "deg", length = "m" }}
[robot]
urdf = "../robots/urdf/ur5_primitives.urdf"
base_link = "base_link"
tip_link = "tool0"
{extra}
[start]
q = [-45.0, -60.0, 100.0, -130.0, -90.0, 0.0]
[goal]
q = [45.0, -60.0, 100.0, -130.0, -90.0, 0.0]
[[obstacles]]
type = "cylinder"
a = [0.5, 0.0, -0.1]
b = [0.5, 0.0, 0.6]
radius = 0.05
"#
        ))
    };
    let s = ur5("srdf = \"../robots/urdf/ur5_primitives.srdf\"").unwrap();
    let m = &s.problem.model;
    assert!(s.self_collision_warning().is_none());
    // Without an SRDF: the default pairs (non-adjacent bodies apart at the zero
    // configuration), under which the capsules of base and upper arm touch at this start;
    // `self_collision = false`: no pairs, and no warning either.
    let e = ur5("").unwrap_err().to_string();
    assert!(e.contains("start") && e.contains("self-collision"), "{e}");
    let off = ur5("self_collision = false").unwrap();
    assert!(off.problem.model.self_collision_pairs.is_empty());
    assert!(off.self_collision_warning().is_none());
    let mut bare = off.clone();
    bare.echo.remove("robot");
    assert!(bare
        .self_collision_warning()
        .unwrap()
        .contains("no self-collision pairs"));
    assert!(!m.self_collision_pairs.is_empty());
    // No pair the SRDF disables is checked.
    for &(i, j) in &m.self_collision_pairs {
        let (a, b) = (&m.segment_links[i], &m.segment_links[j]);
        assert_ne!(a, b);
        let adjacent = [
            ("base_link", "shoulder_link"),
            ("shoulder_link", "upper_arm_link"),
            ("upper_arm_link", "forearm_link"),
            ("forearm_link", "wrist_1_link"),
            ("wrist_1_link", "wrist_2_link"),
            ("wrist_2_link", "wrist_3_link"),
        ];
        assert!(
            !adjacent.contains(&(a.as_str(), b.as_str()))
                && !adjacent.contains(&(b.as_str(), a.as_str())),
            "{a} {b}"
        );
    }
    match &s.problem.scene.obstacles()[0] {
        Obstacle::Cylinder(c) => {
            assert!((c.radius - 0.05).abs() < 1e-15);
            assert!((c.length - 0.7).abs() < 1e-12);
        }
        o => panic!("{o:?}"),
    }
    // A missing SRDF names the key and the file; an SRDF without a URDF is refused.
    let e = ur5("srdf = \"no_such.srdf\"").unwrap_err().to_string();
    assert!(e.contains("no_such.srdf"), "{e}");
    let e = parse(&BASE.replace(
        "builtin = \"puma560\"",
        "builtin = \"puma560\"\nsrdf = \"x.srdf\"",
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("robot.srdf"), "{e}");
    // A cylinder whose end faces coincide is an error naming the key.
    let e = parse(&format!(
        "{BASE}\n[[obstacles]]\ntype = \"cylinder\"\na = [0, 0, 1]\nb = [0, 0, 1]\nradius = 0.1\n"
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("obstacles[1].b"), "{e}");
}
