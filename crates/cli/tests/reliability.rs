//! `plan` under hostile conditions: closed standard streams, reused, shared or unusable
//! output folders, stop signals, inputs that are not regular files, and caps that must fail
//! at once instead of after (or instead of) the plan.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pumaga-cli-rel-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Thesis Example 1 without obstacles (a plan of well under a second), with `extra` tables.
mod common;
use common::ENDLESS;

/// Example 1 without obstacles, method `path`, seed 0, with `extra` tables.
fn scenario(dir: &Path, name: &str, extra: &str) -> PathBuf {
    common::example1_scenario(dir, name, 0, "path", extra)
}

fn plan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_plan"))
}

/// Waits for `child` at most `limit`; kills it and panics after that.
fn wait_at_most(child: &mut Child, limit: Duration, what: &str) -> ExitStatus {
    let t0 = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn result_json(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("result.json")).expect("result.json written");
    serde_json::from_str(&text).expect("result.json parses")
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// `plan --json | head -c10`: standard output closed before anything is printed. The plan,
/// its files and its exit code are unaffected.
#[test]
fn closed_stdout_ends_output_quietly() {
    let dir = tempdir("stdout");
    let f = scenario(&dir, "free", "");
    let out = dir.join("out");
    let mut child = plan()
        .arg(&f)
        .args(["--json", "--quiet", "--out", out.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let status = wait_at_most(&mut child, Duration::from_secs(60), "plan");
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(result_json(&out)["solved"], true);
}

/// `plan ... 2>&1 | head -1`: standard error closed after the first progress line, and
/// closed from the start. Progress never aborts the plan.
#[test]
fn closed_stderr_never_aborts_the_plan() {
    let dir = tempdir("stderr");
    // About two seconds of progress lines (one a second), then the best path so far.
    let f = scenario(&dir, "long", ENDLESS);
    for read_first_line in [true, false] {
        let out = dir.join(format!("out-{read_first_line}"));
        let mut child = plan()
            .arg(&f)
            .args(["--time-budget", "2.5", "--out", out.to_str().unwrap()])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let err = child.stderr.take().unwrap();
        if read_first_line {
            let mut line = String::new();
            BufReader::new(err).read_line(&mut line).unwrap();
            assert!(line.contains("generation"), "{line}");
        } else {
            drop(err);
        }
        let status = wait_at_most(&mut child, Duration::from_secs(60), "plan");
        assert_eq!(status.code(), Some(0), "read first line: {read_first_line}");
        let json = result_json(&out);
        assert_eq!(json["solved"], true);
        assert_eq!(names(&out).len(), 4, "{:?}", names(&out));
    }
}

/// An unusable `--out` (an existing file) is reported before planning, not after.
#[test]
fn unusable_out_fails_before_planning() {
    let dir = tempdir("outfile");
    let f = scenario(&dir, "long", ENDLESS);
    let file = dir.join("a-file");
    std::fs::write(&file, "keep").unwrap();
    let t0 = Instant::now();
    let o = plan()
        .arg(&f)
        .args(["--quiet", "--out", file.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--out") && err.contains("not a folder"),
        "{err}"
    );
    assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
}

/// A reused folder holds this run's files only: an earlier run's files that this run does
/// not write are removed, other files are kept, no temporary or lock file is left.
#[test]
fn reused_out_holds_only_this_runs_files() {
    let dir = tempdir("reuse");
    let f = scenario(&dir, "free", "");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    for stale in ["result.json", "trajectory.csv", "convergence.png"] {
        std::fs::write(out.join(stale), "stale").unwrap();
    }
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let o = plan()
        .arg(&f)
        .args(["--quiet", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    // A path result: no trajectory.csv; convergence.png is this run's.
    assert_eq!(
        names(&out),
        [
            "convergence.png",
            "notes.txt",
            "profiles.png",
            "result.json",
            "scene.png"
        ]
    );
    assert_ne!(
        std::fs::read(out.join("convergence.png")).unwrap(),
        b"stale"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(result_json(&out)["scenario"]["file"]
        .as_str()
        .unwrap()
        .ends_with("free.toml"));
}

/// A failed run leaves no earlier result.json looking current: bad input (exit 2) removes
/// it, no solution (exit 3) writes its own unsolved result.
#[test]
fn failed_runs_leave_no_earlier_result() {
    let dir = tempdir("failed");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("result.json"), "{\"solved\": true}").unwrap();
    let bad = scenario(&dir, "bad", "[planner.path.ga]\npopulation_size = 0\n");
    let o = plan()
        .arg(&bad)
        .args(["--quiet", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.join("result.json").exists());
    // Unsolvable (the grid GA alone, one creation step allowed: it cannot build a path).
    std::fs::write(out.join("result.json"), "{\"solved\": true}").unwrap();
    let nosol = scenario(
        &dir,
        "nosol",
        "[planner.path]\nfront_end = false\nmax_create_steps = 1\n[planner.path.ga]\nmax_generations = 3\n",
    );
    let o = plan()
        .arg(&nosol)
        .args(["--quiet", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3));
    let json = result_json(&out);
    assert_eq!(json["solved"], false);
    assert!(json["scenario"]["file"]
        .as_str()
        .unwrap()
        .ends_with("nosol.toml"));
}

/// An output that cannot be written (here trajectory.csv is a folder) fails the run before
/// planning (exit 2) and leaves no result.json claiming a solution.
#[test]
fn an_unwritable_output_leaves_no_result() {
    let dir = tempdir("unwritable");
    let f = scenario(&dir, "free", "");
    let out = dir.join("out");
    std::fs::create_dir_all(out.join("trajectory.csv")).unwrap();
    std::fs::write(out.join("result.json"), "{\"solved\": true}").unwrap();
    let o = plan()
        .arg(&f)
        .args([
            "--method",
            "indirect",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("trajectory.csv"), "{err}");
    assert!(!out.join("result.json").exists());
}

/// A result.json that is a symlink is replaced by the new file; its target is untouched.
#[cfg(unix)]
#[test]
fn result_symlink_is_replaced_not_followed() {
    let dir = tempdir("symlink");
    let f = scenario(&dir, "free", "");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let target = dir.join("precious.txt");
    std::fs::write(&target, "precious").unwrap();
    std::os::unix::fs::symlink(&target, out.join("result.json")).unwrap();
    std::os::unix::fs::symlink(&target, out.join("scene.png")).unwrap();
    let o = plan()
        .arg(&f)
        .args(["--quiet", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious");
    for name in ["result.json", "scene.png"] {
        let meta = std::fs::symlink_metadata(out.join(name)).unwrap();
        assert!(meta.file_type().is_file(), "{name} is a regular file");
    }
    assert_eq!(result_json(&out)["solved"], true);
}

/// A folder another plan is writing (its lock held) is refused at once with a clear message;
/// once the lock is released the next plan runs.
#[test]
fn a_locked_out_folder_is_refused() {
    let dir = tempdir("lock");
    let f = scenario(&dir, "free", "");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(out.join(".pumaga.lock"))
        .unwrap();
    lock.try_lock().unwrap();
    std::fs::write(out.join("result.json"), "theirs").unwrap();
    let o = plan()
        .arg(&f)
        .args(["--quiet", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("another plan"), "{err}");
    assert_eq!(
        std::fs::read_to_string(out.join("result.json")).unwrap(),
        "theirs",
        "the other run's files are not touched"
    );
    drop(lock);
    let o = plan()
        .arg(&f)
        .args(["--quiet", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(result_json(&out)["solved"], true);
}

/// Two plans started together on one folder: one writes a complete set, the other is
/// refused; the folder never holds a mixture.
#[test]
fn concurrent_plans_on_one_folder_do_not_mix() {
    let dir = tempdir("concurrent");
    let a = scenario(&dir, "a", "");
    let b = scenario(&dir, "b", "");
    let out = dir.join("out");
    let spawn = |f: &Path| {
        plan()
            .arg(f)
            .args([
                "--method",
                "indirect",
                "--quiet",
                "--out",
                out.to_str().unwrap(),
            ])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (mut ca, mut cb) = (spawn(&a), spawn(&b));
    let sa = wait_at_most(&mut ca, Duration::from_secs(120), "plan a");
    let sb = wait_at_most(&mut cb, Duration::from_secs(120), "plan b");
    let codes = [sa.code(), sb.code()];
    assert!(codes.contains(&Some(0)), "{codes:?}");
    let json = result_json(&out);
    let file = json["scenario"]["file"].as_str().unwrap().to_string();
    // The CSV is the result's own: its last time is the result's duration.
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let last: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let te = json["metrics"]["t_e"].as_f64().unwrap();
    assert!(
        (last - te).abs() < 1e-6,
        "csv ends at {last}, t_e {te} ({file})"
    );
    if codes == [Some(0), Some(0)] {
        // One ran after the other (the first had finished before the second started).
        return;
    }
    assert!(codes.contains(&Some(2)), "{codes:?}");
}

/// SIGINT, SIGTERM and SIGHUP each stop a long run within a second (plus the verification)
/// with the best result so far marked interrupted and exit code 128 + the signal.
#[cfg(unix)]
#[test]
fn every_stop_signal_ends_the_run_promptly() {
    let dir = tempdir("signals");
    let plate3 = repo("scenarios/thesis/example1_plate3.toml");
    let path = scenario(&dir, "long", ENDLESS);
    let cases = [
        ("INT", 130, &path, "path"),
        ("TERM", 143, &plate3, "trajectory"),
        ("HUP", 129, &plate3, "trajectory"),
        ("INT", 130, &plate3, "trajectory"),
    ];
    for (sig, code, f, method) in cases {
        let out = dir.join(format!("out-{sig}-{method}"));
        let mut child = plan()
            .arg(f)
            .args([
                "--method",
                method,
                "--quiet",
                "--out",
                out.to_str().unwrap(),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(1500));
        assert!(child.try_wait().unwrap().is_none(), "{sig}: ended early");
        let sent = Instant::now();
        let k = Command::new("kill")
            .args([format!("-{sig}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(k.success());
        let status = wait_at_most(&mut child, Duration::from_secs(60), sig);
        let took = sent.elapsed();
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        assert_eq!(status.code(), Some(code), "SIG{sig} {method}: {err}");
        assert!(err.contains(&format!("SIG{sig}")), "{err}");
        assert!(
            took < Duration::from_secs(3),
            "SIG{sig} {method}: {took:?} to stop"
        );
        let json = result_json(&out);
        assert_eq!(json["interrupted"], true, "SIG{sig} {method}");
    }
}

/// A signal after the path search, while `indirect` times the path: the run stops within a
/// second or two with the complete path, timed as far as the optimizer got, marked
/// interrupted, with every file written.
#[cfg(unix)]
#[test]
fn a_signal_after_the_search_keeps_the_path() {
    let dir = tempdir("after-search");
    let f = scenario(
        &dir,
        "timing",
        "[planner.timing]\ninterpolation = \"clamped_cubic\"\n\
         [planner.timing.ga]\nmax_generations = 1000000\nstall_generations = 1000000\n",
    );
    let out = dir.join("out");
    let mut child = plan()
        .arg(&f)
        .args(["--method", "indirect", "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut seen = String::new();
    loop {
        let mut line = String::new();
        if err.read_line(&mut line).unwrap() == 0 {
            panic!("the run ended before timing: {seen}");
        }
        seen.push_str(&line);
        if line.starts_with("timing") {
            break;
        }
    }
    let sent = Instant::now();
    assert!(Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap()
        .success());
    let status = wait_at_most(&mut child, Duration::from_secs(60), "SIGINT in timing");
    let took = sent.elapsed();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    assert_eq!(status.code(), Some(130), "{seen}{rest}");
    assert!(took < Duration::from_secs(3), "{took:?} to stop");
    let json = result_json(&out);
    assert_eq!(json["interrupted"], true);
    assert_eq!(json["method"], "indirect");
    assert!(json["q"].as_array().is_some_and(|q| q.len() >= 2), "{json}");
    assert!(
        json["metrics"]["t_e"].as_f64().is_some_and(|t| t > 0.0),
        "{json}"
    );
    assert!(names(&out).contains(&"trajectory.csv".to_string()));
}

/// Inputs that are not regular files, and `--threads` above the cap, fail at once (exit 2).
#[cfg(unix)]
#[test]
fn unreadable_inputs_and_thread_counts_fail_at_once() {
    let dir = tempdir("inputs");
    let fifo = dir.join("fifo.toml");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let text = std::fs::read_to_string(scenario(&dir, "puma", ""))
        .unwrap()
        .replace("builtin = \"puma560\"", "urdf = \"/dev/zero\"");
    let urdf_zero = dir.join("urdf_zero.toml");
    std::fs::write(&urdf_zero, text).unwrap();
    let urdf_zero = urdf_zero.to_str().unwrap();
    let free = scenario(&dir, "free", "");
    let free = free.to_str().unwrap();
    let cases: [(Vec<&str>, &str); 7] = [
        (vec!["/dev/zero"], "a device"),
        (vec![fifo.to_str().unwrap()], "a FIFO"),
        (vec![urdf_zero], "robot.urdf"),
        (vec![free, "--threads", "100000000"], "--threads"),
        (vec![free, "--threads", "1000"], "at most"),
        (vec![free, "--time-budget", "nan"], "--time-budget: NaN"),
        (vec![free, "--time-budget", "0"], "--time-budget: 0"),
    ];
    for (args, needle) in cases {
        let out = dir.join("out");
        let mut child = plan()
            .args(&args)
            .args(["--quiet", "--out", out.to_str().unwrap()])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let status = wait_at_most(&mut child, Duration::from_secs(10), needle);
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        assert_eq!(status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
