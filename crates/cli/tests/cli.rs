//! The `plan` command line end to end: exit codes, files written, result schema.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn plan(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_plan"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("plan runs")
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pumaga-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn path_plan_writes_result_and_plots_and_exits_0() {
    let out = tempdir("ok");
    let o = plan(&[
        "scenarios/default.toml",
        "--method",
        "path",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    for key in [
        "scenario",
        "method",
        "seed",
        "threads",
        "solved",
        "interrupted",
        "metrics",
        "q",
        "t",
        "verification",
        "history",
    ] {
        assert!(json.get(key).is_some(), "result.json lacks `{key}`");
    }
    assert_eq!(json["method"], "path");
    assert_eq!(json["solved"], true);
    assert_eq!(json["verification"]["collision_free"], true);
    for key in ["d_s", "d_e", "t_c", "t_e", "min_clearance", "n_configs"] {
        assert!(json["metrics"].get(key).is_some(), "metrics lack `{key}`");
    }
    assert!(json["metrics"]["d_s"].as_f64().unwrap() > 3.0);
    assert!(json["t"].is_null());
    for f in ["scene.png", "profiles.png", "convergence.png"] {
        assert!(
            std::fs::metadata(out.join(f))
                .map(|m| m.len() > 1000)
                .unwrap_or(false),
            "{f} missing"
        );
    }
}

#[test]
fn timing_method_writes_trajectory_csv() {
    let out = tempdir("timing");
    let o = plan(&[
        "scenarios/thesis/tse_wang.toml",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["method"], "timing");
    assert_eq!(json["interpolation"], "clamped_cubic");
    let te = json["metrics"]["t_e"].as_f64().unwrap();
    assert!(te > 10.0 && te < 17.706, "t_e {te}");
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("t,q1,") && header.contains("tau6") && header.ends_with("power6"),
        "{header}"
    );
    assert!(csv.lines().count() > 100);
    // trajectory.yaml: the same samples as a ROS JointTrajectory.
    let yaml = std::fs::read_to_string(out.join("trajectory.yaml")).unwrap();
    let mut lines = yaml.lines();
    assert_eq!(
        lines.next().unwrap(),
        "joint_names: [\"joint1\", \"joint2\", \"joint3\", \"joint4\", \"joint5\", \"joint6\"]"
    );
    assert_eq!(lines.next().unwrap(), "points:");
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let numbers = |line: &str, key: &str| -> Vec<f64> {
        let list = line.trim_start().trim_start_matches("- ");
        let list = list
            .strip_prefix(key)
            .unwrap_or_else(|| panic!("{key}: {line}"));
        list.trim_matches(|c| c == '[' || c == ']' || c == ' ')
            .split(", ")
            .map(|v| v.parse().unwrap())
            .collect()
    };
    let body: Vec<&str> = lines.collect();
    assert_eq!(body.len(), 5 * rows.len());
    for (k, row) in rows.iter().enumerate() {
        let p = &body[5 * k..5 * k + 5];
        for (j, key) in ["positions: ", "velocities: ", "accelerations: ", "effort: "]
            .into_iter()
            .enumerate()
        {
            let v = numbers(p[j], key);
            assert_eq!(v.as_slice(), &row[1 + 6 * j..7 + 6 * j], "point {k} {key}");
        }
        let tfs = p[4].trim().strip_prefix("time_from_start: {sec: ").unwrap();
        let (sec, ns) = tfs.trim_end_matches('}').split_once(", nanosec: ").unwrap();
        let t = sec.parse::<f64>().unwrap() + ns.parse::<f64>().unwrap() * 1e-9;
        assert!((t - row[0]).abs() <= 1e-9, "point {k}: {t} vs {}", row[0]);
    }
}

#[test]
fn bad_input_exits_2_naming_file_and_key() {
    let dir = tempdir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.toml");
    std::fs::write(
        &f,
        "name = \"x\"\nmethod = \"path\"\nunits = { angle = \"grad\", length = \"m\" }\n[robot]\nbuiltin = \"puma560\"\n",
    )
    .unwrap();
    let o = plan(&[f.to_str().unwrap(), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.toml") && err.contains("grad"), "{err}");
    let o = plan(&["no/such/file.toml", "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/file.toml"));
    let o = plan(&["scenarios/default.toml", "--method", "teleport", "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("teleport"));
}

/// The real-robot scenarios (UR5 and Panda from URDF): they load, start and goal are clear
/// of every obstacle, and the joint-space straight line between them is blocked (so the
/// planner has work to do).
#[test]
fn real_robot_scenarios_are_well_posed() {
    use pumaga_core::collision::clearance;
    use pumaga_core::kinematics::{forward, Data};
    for file in ["scenarios/ur5_table.toml", "scenarios/panda_shelf.toml"] {
        let s = pumaga_ga::scenario::load_scenario(repo().join(file)).unwrap();
        let p = &s.problem;
        assert!(p.scene.len() >= 4, "{file}");
        let mut d = Data::new(&p.model);
        let mut min = f64::INFINITY;
        for (name, q) in [("start", &p.start), ("goal", &p.goal)] {
            forward(&p.model, &mut d, q).unwrap();
            let c = clearance(&p.model, &d, &p.scene).distance;
            assert!(c > 0.005, "{file}: {name} clearance {c}");
        }
        for i in 0..=400 {
            let t = i as f64 / 400.0;
            let q: Vec<f64> = p
                .start
                .iter()
                .zip(&p.goal)
                .map(|(a, b)| a + t * (b - a))
                .collect();
            forward(&p.model, &mut d, &q).unwrap();
            min = min.min(clearance(&p.model, &d, &p.scene).distance);
        }
        assert!(
            min < -0.01,
            "{file}: the straight line is not blocked (clearance {min})"
        );
    }
}

/// `plan` solves the UR5 scenario with the path method.
#[test]
fn ur5_table_scenario_plans() {
    let out = tempdir("ur5");
    std::fs::create_dir_all(&out).unwrap();
    // A copy in a temporary directory: the URDF and SRDF paths made absolute.
    let src = std::fs::read_to_string(repo().join("scenarios/ur5_table.toml")).unwrap();
    let urdf = repo().join("robots/urdf/ur5_primitives.urdf");
    let urdf = urdf.canonicalize().unwrap();
    let src = src.replace(
        "\"../robots/urdf/ur5_primitives.urdf\"",
        &format!("{:?}", urdf.to_str().unwrap()),
    );
    assert!(src.contains(urdf.to_str().unwrap()));
    let srdf = repo().join("robots/urdf/ur5_primitives.srdf");
    let srdf = srdf.canonicalize().unwrap();
    let src = src.replace(
        "\"../robots/urdf/ur5_primitives.srdf\"",
        &format!("{:?}", srdf.to_str().unwrap()),
    );
    assert!(src.contains(srdf.to_str().unwrap()));
    let f = out.join("ur5.toml");
    std::fs::write(&f, src).unwrap();
    let o = plan(&[
        f.to_str().unwrap(),
        "--method",
        "path",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["solved"], true);
    assert_eq!(json["verification"]["collision_free"], true);
    let q = json["q"].as_array().unwrap();
    assert!(q.len() > 2 && q[0].as_array().unwrap().len() == 6);
    assert!(json["metrics"]["min_clearance"].as_f64().unwrap() > 0.0);
}
