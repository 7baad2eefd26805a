//! `plan` with several scenarios: folders expanded, one result folder per scenario,
//! summary.jsonl, `--jobs`, results identical to single runs, bad inputs among good ones,
//! duplicate stems, exit codes and signals.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pumaga-cli-batch-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

mod common;
use common::{example1_scenario as scenario, ENDLESS};

/// Unsolvable: the grid GA alone, one creation step allowed.
const NO_SOLUTION: &str =
    "[planner.path]\nfront_end = false\nmax_create_steps = 1\n[planner.path.ga]\nmax_generations = 3\n";

fn plan(args: &[&Path], opts: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_plan"))
        .args(args)
        .args(opts)
        .output()
        .expect("plan runs")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn read_json(f: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
    serde_json::from_str(&text).unwrap()
}

fn summary(out: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(out.join("summary.jsonl")).expect("summary.jsonl");
    assert!(text.ends_with('\n'), "{text}");
    text.lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect()
}

/// result.json without the fields that depend on the clock (and the scenario's own
/// echo, which is the same file anyway).
fn untimed(mut v: serde_json::Value) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                for k in ["t_c", "t_first", "timings", "elapsed"] {
                    m.remove(k);
                }
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    strip(&mut v);
    v
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Three scenarios (two path plans, one timed) run two at a time write the same results,
/// trajectories included, as each run alone with the same seed and thread count; the summary
/// has one line per scenario in input order.
#[test]
fn a_batch_gives_the_results_of_single_runs() {
    let dir = tempdir("same");
    let files = [
        scenario(&dir, "b", 0, "path", ""),
        scenario(&dir, "a", 5, "path", ""),
        scenario(&dir, "c", 1, "indirect", ""),
    ];
    let out = dir.join("out");
    let args: Vec<&Path> = files.iter().map(|f| f.as_path()).collect();
    let o = plan(
        &args,
        &["--jobs", "2", "--threads", "1", "--quiet", "--out", s(&out)],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let lines = summary(&out);
    assert_eq!(lines.len(), 3, "{lines:?}");
    for (f, line) in files.iter().zip(&lines) {
        let stem = f.file_stem().unwrap().to_str().unwrap();
        let alone = dir.join(format!("alone-{stem}"));
        let o = plan(&[f], &["--threads", "1", "--quiet", "--out", s(&alone)]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let sub = out.join(stem);
        assert_eq!(names(&sub), names(&alone), "{stem}");
        let (got, want) = (
            read_json(&sub.join("result.json")),
            read_json(&alone.join("result.json")),
        );
        assert_eq!(untimed(got.clone()), untimed(want.clone()), "{stem}");
        if stem == "c" {
            assert_eq!(
                std::fs::read(sub.join("trajectory.csv")).unwrap(),
                std::fs::read(alone.join("trajectory.csv")).unwrap()
            );
        }
        // The summary line.
        assert_eq!(line["scenario"], s(f), "{line}");
        assert_eq!(line["out"], s(&sub), "{line}");
        assert_eq!(line["method"], want["method"], "{line}");
        assert_eq!(line["seed"], want["seed"], "{line}");
        assert_eq!(line["threads"], 1, "{line}");
        assert_eq!(line["solved"], true, "{line}");
        assert_eq!(line["interrupted"], false, "{line}");
        assert_eq!(line["exit_code"], 0, "{line}");
        assert!(line["error"].is_null(), "{line}");
        assert_eq!(line["d_s"], got["metrics"]["d_s"], "{line}");
        assert_eq!(line["t_e"], got["metrics"]["t_e"], "{line}");
        assert_eq!(line["t_c"], got["metrics"]["t_c"], "{line}");
        assert!(line.get("reason").is_some(), "{line}");
    }
    assert!(lines[2]["t_e"].as_f64().is_some_and(|t| t > 0.0));
    assert!(lines[0]["t_e"].is_null());
    // Nothing else at the top of --out: no result.json, no lock.
    assert_eq!(names(&out), ["a", "b", "c", "summary.jsonl"]);
}

/// A folder stands for its *.toml files in name order (not those of sub-folders); without
/// --threads the cores are shared among the jobs; --json prints the summary lines; a stem
/// seen again gets -2, -3, ..., never another input's stem.
#[test]
fn folders_and_duplicate_stems() {
    let dir = tempdir("folder");
    let d1 = dir.join("d1");
    scenario(&d1, "b", 0, "path", "");
    scenario(&d1, "a", 0, "path", "");
    scenario(&d1, "a-2", 1, "path", "");
    scenario(&d1.join("sub"), "deep", 0, "path", "");
    std::fs::write(d1.join("notes.txt"), "not a scenario").unwrap();
    let other = scenario(&dir.join("d2"), "a", 2, "path", "");
    let out = dir.join("out");
    let o = plan(
        &[&d1, &other],
        &["--jobs", "2", "--quiet", "--json", "--out", s(&out)],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let lines = summary(&out);
    let printed: Vec<serde_json::Value> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(printed, lines);
    let got: Vec<(String, String)> = lines
        .iter()
        .map(|l| {
            let f = PathBuf::from(l["scenario"].as_str().unwrap());
            let o = PathBuf::from(l["out"].as_str().unwrap());
            (
                f.strip_prefix(&dir).unwrap().display().to_string(),
                o.strip_prefix(&out).unwrap().display().to_string(),
            )
        })
        .collect();
    let want = [
        ("d1/a-2.toml", "a-2"),
        ("d1/a.toml", "a"),
        ("d1/b.toml", "b"),
        ("d2/a.toml", "a-3"),
    ];
    let want: Vec<(String, String)> = want
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    assert_eq!(got, want);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for l in &lines {
        assert_eq!(l["threads"], (cores / 2).max(1), "{l}");
        let r = read_json(&PathBuf::from(l["out"].as_str().unwrap()).join("result.json"));
        assert_eq!(r["scenario"]["file"], l["scenario"]);
        assert_eq!(r["seed"], l["seed"]);
    }
    assert_eq!(lines[3]["seed"], 2);
    assert!(!out.join("deep").exists());
    // One folder alone is a batch too.
    let out1 = dir.join("out1");
    let o = plan(&[&dir.join("d2")], &["--out", s(&out1)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(names(&out1), ["a", "summary.jsonl"]);
    assert!(out1.join("a/result.json").exists());
    // Its line on stderr, and the plan's progress (one job).
    let err = stderr(&o);
    assert!(err.contains("[1/1]") && err.contains("solved"), "{err}");
    assert!(err.contains("generation"), "{err}");
}

/// Bad input in one scenario is that scenario's line (and message); the others are planned
/// and written; exit 2 beats exit 3.
#[test]
fn bad_scenarios_among_good_ones() {
    let dir = tempdir("bad");
    let good = scenario(&dir, "good", 0, "path", "");
    let bad = scenario(
        &dir,
        "bad",
        0,
        "path",
        "[planner.path.ga]\npopulation_size = 0\n",
    );
    let missing = dir.join("missing.toml");
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let nosol = scenario(&dir, "nosol", 0, "path", NO_SOLUTION);
    let out = dir.join("out");
    std::fs::create_dir_all(out.join("bad")).unwrap();
    std::fs::write(out.join("bad/result.json"), "{\"solved\": true}").unwrap();
    let o = plan(
        &[&bad, &good, &missing, &empty, &nosol],
        &["--jobs", "2", "--quiet", "--out", s(&out)],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let lines = summary(&out);
    assert_eq!(lines.len(), 5, "{lines:?}");
    let codes: Vec<i64> = lines
        .iter()
        .map(|l| l["exit_code"].as_i64().unwrap())
        .collect();
    assert_eq!(codes, [2, 0, 2, 2, 3]);
    assert!(lines[0]["error"]
        .as_str()
        .unwrap()
        .contains("population_size"));
    assert!(lines[2]["error"].as_str().unwrap().contains("missing.toml"));
    assert!(lines[3]["error"].as_str().unwrap().contains("no *.toml"));
    assert!(lines[3]["out"].is_null());
    assert_eq!(lines[4]["solved"], false);
    assert!(lines[4]["reason"].is_string());
    for l in &lines {
        assert_eq!(l["solved"], l["exit_code"] == 0, "{l}");
    }
    for needle in [
        "bad.toml",
        "population_size",
        "missing.toml",
        "empty",
        "nosol.toml",
    ] {
        assert!(err.contains(needle), "{needle}: {err}");
    }
    assert!(!err.contains("good.toml"), "--quiet: only failures: {err}");
    assert_eq!(read_json(&out.join("good/result.json"))["solved"], true);
    assert_eq!(read_json(&out.join("nosol/result.json"))["solved"], false);
    // The earlier run's result is removed, not left looking current.
    assert!(!out.join("bad/result.json").exists());
    // Without bad input: 3.
    let o = plan(&[&good, &nosol], &["--quiet", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert_eq!(summary(&out).len(), 2);
}

/// --jobs and --threads are checked at once (exit 2, naming the flag and the value).
#[test]
fn jobs_and_threads_are_checked() {
    let dir = tempdir("jobs");
    let f = scenario(&dir, "long", 0, "path", ENDLESS);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cap = (4 * cores).to_string();
    let over = (4 * cores + 1).to_string();
    let cases: [(&[&str], &str); 5] = [
        (&["--jobs", "0"], "--jobs: 0"),
        (&["--jobs", &over], &format!("--jobs: {over}")),
        (&["--jobs=-1"], "--jobs"),
        (
            &["--jobs", "2", "--threads", &cap],
            &format!("--threads: {cap}"),
        ),
        (&["--jobs", "2", "--threads", "0"], "--threads: 0"),
    ];
    for (opts, needle) in cases {
        let t0 = Instant::now();
        let out = dir.join("out");
        let o = plan(&[&f, &f], &[opts, &["--quiet", "--out", s(&out)]].concat());
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{opts:?}: {err}");
        assert!(err.contains(needle), "{opts:?}: {err}");
        assert!(t0.elapsed() < Duration::from_secs(10));
        assert!(!out.join("summary.jsonl").exists());
    }
}

/// A signal stops the running scenario promptly; the summary holds the finished ones (here
/// the interrupted first), the rest are not started; exit 128 + the signal.
#[cfg(unix)]
#[test]
fn a_signal_stops_the_batch_with_a_summary() {
    let dir = tempdir("signal");
    let files = [
        scenario(&dir, "long1", 0, "path", ENDLESS),
        scenario(&dir, "long2", 0, "path", ENDLESS),
    ];
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_plan"))
        .args(&files)
        .args(["--quiet", "--out", s(&out)])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "ended early");
    let sent = Instant::now();
    assert!(Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap()
        .success());
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if sent.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("still running");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let took = sent.elapsed();
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(143), "{err}");
    assert!(took < Duration::from_secs(3), "{took:?} to stop");
    let lines = summary(&out);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert_eq!(lines[0]["interrupted"], true);
    assert_eq!(lines[0]["exit_code"], 143);
    assert_eq!(
        read_json(&out.join("long1/result.json"))["interrupted"],
        true
    );
    assert!(!out.join("long2").exists());
}
