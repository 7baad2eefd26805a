//! The `plan` command line on malformed scenarios: every case must exit with code 2 (bad
//! input) or 3 (no solution) and a message on standard error naming the file, the key and
//! the offending value. Also: Ctrl-C (SIGINT) stops a long run cleanly with exit code 130
//! and an `interrupted` result.json.

use pumaga_core::kinematics::{forward, Data};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pumaga-cli-err-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A valid scenario (thesis Example 1, one sphere, path method) with `header` lines put at
/// the top level and the tables given by `sections`; `None` drops a default section.
struct Spec {
    header: String,
    robot: Option<String>,
    start: Option<String>,
    goal: Option<String>,
    obstacles: String,
    extra: String,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            header: "name = \"malformed\"\nmethod = \"path\"\nseed = 0\n\
                     units = { angle = \"deg\", length = \"m\" }\n"
                .into(),
            robot: Some("builtin = \"puma560\"".into()),
            start: Some("q = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0]".into()),
            goal: Some("q = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]".into()),
            obstacles: SPHERE.into(),
            extra: String::new(),
        }
    }
}

const SPHERE: &str =
    "[[obstacles]]\ntype = \"sphere\"\ncenter = [-0.85, -0.40, 0.50]\nradius = 0.15\n";

impl Spec {
    fn text(&self) -> String {
        let mut t = self.header.clone();
        if let Some(r) = &self.robot {
            t += &format!("[robot]\n{r}\n");
        }
        if let Some(s) = &self.start {
            t += &format!("[start]\n{s}\n");
        }
        if let Some(g) = &self.goal {
            t += &format!("[goal]\n{g}\n");
        }
        t += &self.obstacles;
        t += &self.extra;
        t
    }
}

struct Outcome {
    code: Option<i32>,
    stderr: String,
}

fn run(dir: &Path, file: &str, text: &str, args: &[&str]) -> Outcome {
    let f = dir.join(file);
    std::fs::write(&f, text).unwrap();
    let out = dir.join(format!("{file}.out"));
    let o = Command::new(env!("CARGO_BIN_EXE_plan"))
        .arg(&f)
        .args(["--quiet", "--threads", "1", "--out", out.to_str().unwrap()])
        .args(args)
        .output()
        .expect("plan runs");
    Outcome {
        code: o.status.code(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

/// Runs one case and checks the exit code and that every `needles` substring (and the file
/// name) is in the message.
fn check(dir: &Path, case: &str, text: &str, args: &[&str], code: i32, needles: &[&str]) {
    let file = format!("{case}.toml");
    let o = run(dir, &file, text, args);
    assert_eq!(
        o.code,
        Some(code),
        "case {case}: exit code; stderr:\n{}\nscenario:\n{text}",
        o.stderr
    );
    // A bad command-line option is named by the option itself, not by the file.
    let option_case = args.iter().any(|a| a.starts_with("--"));
    assert!(
        option_case || o.stderr.contains(&file),
        "case {case}: message does not name the file {file}: {}",
        o.stderr
    );
    for n in needles {
        assert!(
            o.stderr.contains(n),
            "case {case}: message lacks {n:?}: {}",
            o.stderr
        );
    }
    // One message, not a panic or a backtrace.
    assert!(!o.stderr.contains("panicked"), "case {case}: {}", o.stderr);
}

/// Every bad-input case exits 2 with a message naming the file, the key and the value.
#[test]
fn malformed_scenarios_exit_2_naming_file_key_and_value() {
    let dir = tempdir("bad");
    let d = Spec::default;
    let urdf = repo().join("crates/core/tests/data/ur5_primitives.urdf");
    let urdf = urdf.canonicalize().unwrap();
    let urdf = urdf.to_str().unwrap();
    // Goal in collision: a sphere around the Puma's tool point γ4 at the goal.
    let puma = pumaga_core::robots::puma560();
    let goal_deg = [-34.65_f64, -169.14, 58.56, 0.0, 15.78, 0.0];
    let goal: Vec<f64> = goal_deg.iter().map(|x| x.to_radians()).collect();
    let mut data = Data::new(&puma);
    forward(&puma, &mut data, &goal).unwrap();
    let tool = data.tool.translation.vector;
    let at_goal = format!(
        "[[obstacles]]\ntype = \"sphere\"\ncenter = [{}, {}, {}]\nradius = 0.05\n",
        tool.x, tool.y, tool.z
    );

    type Case<'a> = (&'a str, String, Vec<&'a str>, Vec<&'a str>);
    let cases: Vec<Case> = vec![
        (
            "unknown_key",
            Spec {
                header: d().header + "colour = \"red\"\n",
                ..d()
            }
            .text(),
            vec![],
            vec!["unknown field", "colour"],
        ),
        (
            "unknown_obstacle_key",
            Spec {
                obstacles: SPHERE.to_string() + "colour = \"red\"\n",
                ..d()
            }
            .text(),
            vec![],
            vec!["obstacles[0]", "colour"],
        ),
        (
            "missing_start",
            Spec { start: None, ..d() }.text(),
            vec![],
            vec!["`start`", "missing"],
        ),
        (
            "wrong_joint_count",
            Spec {
                start: Some("q = [59.09, -145.38, 13.03, 1.13, 31.68]".into()),
                ..d()
            }
            .text(),
            vec![],
            vec!["start.q", "5 entries", "expected 6"],
        ),
        (
            "nan_joint_value",
            Spec {
                goal: Some("q = [-34.65, nan, 58.56, 0.0, 15.78, 0.0]".into()),
                ..d()
            }
            .text(),
            vec![],
            vec!["goal.q[1]", "NaN"],
        ),
        (
            "inf_center",
            Spec {
                obstacles: SPHERE.replace("[-0.85, -0.40, 0.50]", "[-0.85, inf, 0.50]"),
                ..d()
            }
            .text(),
            vec![],
            vec!["obstacles[0].center[1]", "inf"],
        ),
        (
            "wrong_angle_unit",
            Spec {
                header: d().header.replace("\"deg\"", "\"grad\""),
                ..d()
            }
            .text(),
            vec![],
            vec!["units.angle", "\"grad\""],
        ),
        (
            "wrong_length_unit",
            Spec {
                header: d().header.replace("length = \"m\"", "length = \"cm\""),
                ..d()
            }
            .text(),
            vec![],
            vec!["units.length", "\"cm\""],
        ),
        (
            "negative_radius",
            Spec {
                obstacles: SPHERE.replace("radius = 0.15", "radius = -0.15"),
                ..d()
            }
            .text(),
            vec![],
            vec!["obstacles[0].radius", "-0.15 m"],
        ),
        (
            "degenerate_plate",
            Spec {
                obstacles: "[[obstacles]]\ntype = \"plate\"\n\
                            points = [[0.5, 0.5, 0.5], [0.6, 0.6, 0.6], [0.7, 0.7, 0.7]]\n\
                            half_thickness = 0.01\n"
                    .into(),
                ..d()
            }
            .text(),
            vec![],
            vec!["obstacles[0].points[2]", "plate", "collinear", "0.7"],
        ),
        (
            "degenerate_cylisphere",
            Spec {
                obstacles: "[[obstacles]]\ntype = \"cylisphere\"\n\
                            a = [0.5, 0.5, 0.5]\nb = [0.5, 0.5, 0.9]\nradius = 0.0\n"
                    .into(),
                ..d()
            }
            .text(),
            vec![],
            vec!["obstacles[0].radius", "0 m", "positive"],
        ),
        (
            "negative_box_extent",
            Spec {
                obstacles: "[[obstacles]]\ntype = \"box\"\n\
                            center = [0.5, 0.5, 0.5]\nhalf_extents = [0.1, -0.2, 0.1]\n"
                    .into(),
                ..d()
            }
            .text(),
            vec![],
            vec!["obstacles[0].half_extents[1]", "-0.2 m"],
        ),
        (
            "unknown_obstacle_type",
            Spec {
                obstacles: SPHERE.replace("\"sphere\"", "\"torus\""),
                ..d()
            }
            .text(),
            vec![],
            vec!["obstacles[0]", "torus"],
        ),
        (
            "unknown_robot",
            Spec {
                robot: Some("builtin = \"kuka_kr16\"".into()),
                ..d()
            }
            .text(),
            vec![],
            vec!["robot.builtin", "\"kuka_kr16\""],
        ),
        (
            "missing_robot_file",
            Spec {
                robot: Some("file = \"no_such_robot.toml\"".into()),
                ..d()
            }
            .text(),
            vec![],
            vec!["robot.file", "no_such_robot.toml", "No such file"],
        ),
        (
            "two_robot_sources",
            Spec {
                robot: Some("builtin = \"puma560\"\nfile = \"x.toml\"".into()),
                ..d()
            }
            .text(),
            vec![],
            vec!["robot", "2 sources"],
        ),
        (
            "bad_urdf_tip_link",
            Spec {
                robot: Some(format!(
                    "urdf = {urdf:?}\nbase_link = \"base_link\"\ntip_link = \"no_such_link\""
                )),
                ..d()
            }
            .text(),
            vec![],
            vec!["robot.urdf", "no_such_link"],
        ),
        (
            "bad_urdf_base_link",
            Spec {
                robot: Some(format!(
                    "urdf = {urdf:?}\nbase_link = \"pedestal\"\ntip_link = \"tool0\""
                )),
                ..d()
            }
            .text(),
            vec![],
            vec!["robot.urdf", "pedestal"],
        ),
        (
            "goal_in_collision",
            Spec {
                obstacles: at_goal,
                ..d()
            }
            .text(),
            vec![],
            vec!["`goal`", "in collision", "-34.65"],
        ),
        (
            "start_outside_limits",
            Spec {
                start: Some("q = [59.09, -145.38, 13.03, 1.13, 131.68, 0.0]".into()),
                ..d()
            }
            .text(),
            vec![],
            vec!["start.q[4]", "131.68 deg", "outside the limits"],
        ),
        (
            "unknown_method",
            Spec {
                header: d().header.replace("\"path\"", "\"teleport\""),
                ..d()
            }
            .text(),
            vec![],
            vec!["`method`", "\"teleport\""],
        ),
        (
            "unknown_method_option",
            d().text(),
            vec!["--method", "warp"],
            vec!["--method", "warp"],
        ),
        (
            "bad_planner_parameter",
            Spec {
                extra: "[planner.path.ga]\npopulation_size = 0\n".into(),
                ..d()
            }
            .text(),
            vec![],
            vec!["planner.path.ga.population_size", ": 0"],
        ),
        (
            "bad_planner_probability",
            Spec {
                extra: "[planner.path]\ndeletion_probability = 1.5\n".into(),
                ..d()
            }
            .text(),
            vec![],
            vec!["planner.path.deletion_probability", "1.5"],
        ),
        (
            "unknown_planner_key",
            Spec {
                extra: "[planner.path]\nmutation_strength = 2\n".into(),
                ..d()
            }
            .text(),
            vec![],
            vec!["[planner]", "mutation_strength"],
        ),
        (
            "ga_time_budget_is_unknown",
            Spec {
                extra: "[planner.path.ga]\ntime_budget = 1.0\n".into(),
                ..d()
            }
            .text(),
            vec![],
            vec!["[planner]", "time_budget"],
        ),
        (
            "zero_time_budget_option",
            d().text(),
            vec!["--time-budget", "0"],
            vec!["--time-budget", "0", "positive"],
        ),
        (
            "timing_without_knots",
            Spec {
                header: d().header.replace("\"path\"", "\"timing\""),
                ..d()
            }
            .text(),
            vec![],
            vec!["`timing`", "missing"],
        ),
        (
            "syntax_error",
            d().text()
                .replace("name = \"malformed\"", "name = \"malformed"),
            vec![],
            vec!["line 1", "name"],
        ),
    ];
    assert!(cases.len() >= 15);
    for (case, text, args, needles) in &cases {
        check(&dir, case, text, args, 2, needles);
    }
}

/// A problem the planner cannot solve (the grid GA alone, which cannot create a single path:
/// one creation step allowed) exits 3 with the reason, and still writes result.json
/// (solved = false).
#[test]
fn unsolvable_scenario_exits_3_with_reason() {
    let dir = tempdir("nosol");
    let text = Spec {
        extra: "[planner.path]\nfront_end = false\nmax_create_steps = 1\n[planner.path.ga]\nmax_generations = 3\n"
            .into(),
        ..Spec::default()
    }
    .text();
    let o = run(&dir, "nosol.toml", &text, &[]);
    assert_eq!(o.code, Some(3), "{}", o.stderr);
    assert!(
        o.stderr.starts_with("plan: no path could be built"),
        "{}",
        o.stderr
    );
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("nosol.toml.out/result.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json["solved"], false);
    assert_eq!(json["interrupted"], false);
}

/// SIGINT during a long run: exit code 130 within a few seconds, result.json written with
/// `interrupted: true`.
#[test]
fn sigint_stops_a_long_run_with_exit_130_and_an_interrupted_result() {
    let dir = tempdir("sigint");
    let src = std::fs::read_to_string(repo().join("scenarios/thesis/example3.toml")).unwrap();
    // A run that would take far longer than the test: many generations, no stall stop.
    let mut t: toml::Table = toml::from_str(&src).unwrap();
    let planner = t
        .entry("planner")
        .or_insert(toml::Value::Table(Default::default()))
        .as_table_mut()
        .unwrap();
    let path = planner
        .entry("path")
        .or_insert(toml::Value::Table(Default::default()))
        .as_table_mut()
        .unwrap();
    let ga = path
        .entry("ga")
        .or_insert(toml::Value::Table(Default::default()))
        .as_table_mut()
        .unwrap();
    ga.insert("max_generations".into(), toml::Value::Integer(1_000_000));
    ga.remove("stall_generations");
    t.insert("method".into(), toml::Value::String("path".into()));
    let f = dir.join("long.toml");
    std::fs::write(&f, toml::to_string(&t).unwrap()).unwrap();
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_plan"))
        .arg(&f)
        .args(["--threads", "1", "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("plan starts");
    std::thread::sleep(Duration::from_millis(1500));
    assert!(
        child.try_wait().unwrap().is_none(),
        "plan ended before the signal"
    );
    let sent = Instant::now();
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if sent.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("plan did not stop within 30 s of SIGINT");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let took = sent.elapsed();
    let mut stderr = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(
        took < Duration::from_secs(5),
        "plan took {took:?} to stop after SIGINT"
    );
    assert!(stderr.contains("interrupted"), "{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(json["interrupted"], true);
    assert_eq!(json["method"], "path");
}
