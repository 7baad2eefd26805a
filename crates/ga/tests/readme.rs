//! The documentation's TOML examples are real scenarios, and the README stays a README.
//!
//! Convention for ```` ```toml ```` code blocks in `README.md` and `scenarios/README.md`:
//!
//! - a block tagged plainly ```` ```toml ```` is a complete scenario file: it must parse
//!   (`parse_scenario`, relative paths resolved from the repository root) and its
//!   `[planner]` table must give valid planner parameters;
//! - a block tagged ```` ```toml fragment ```` is an excerpt: it is merged into
//!   `scenarios/default.toml` (its keys replace the default's, tables merged key by key) and
//!   the result must parse and give valid planner parameters, so that its key names are
//!   checked too;
//! - any other tag after `toml` is an error here (so a typo cannot silently skip a block).
//!
//! The README is also held to its size limit and to paths that exist.

use pumaga_ga::scenario::parse_scenario;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// (tag after "toml", body, 1-based line of the opening fence) of every ```toml block.
fn toml_blocks(text: &str) -> Vec<(String, String, usize)> {
    let mut out = Vec::new();
    let mut lines = text.lines().enumerate();
    while let Some((i, line)) = lines.next() {
        let Some(tag) = line.trim_start().strip_prefix("```toml") else {
            continue;
        };
        let mut body = String::new();
        for (_, l) in lines.by_ref() {
            if l.trim_start().starts_with("```") {
                break;
            }
            body.push_str(l);
            body.push('\n');
        }
        out.push((tag.trim().to_string(), body, i + 1));
    }
    out
}

/// `base` with `over` merged in: tables merged key by key, any other value replaced.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Checks every ```toml block of `rel`; returns (complete scenarios, fragments) checked.
fn check_blocks(rel: &str) -> (usize, usize) {
    let text = read(rel);
    let default: toml::Table = toml::from_str(&read("scenarios/default.toml")).unwrap();
    let (mut complete, mut fragments) = (0, 0);
    for (tag, body, line) in toml_blocks(&text) {
        let label = format!("{rel}:{line}");
        let scenario_text = match tag.as_str() {
            "" => {
                complete += 1;
                body
            }
            "fragment" => {
                fragments += 1;
                let over: toml::Table =
                    toml::from_str(&body).unwrap_or_else(|e| panic!("{label}: not TOML: {e}"));
                let mut merged = default.clone();
                merge(&mut merged, over);
                toml::to_string(&merged).unwrap()
            }
            other => {
                panic!("{label}: unknown block tag `toml {other}` (use `toml` or `toml fragment`)")
            }
        };
        let s = parse_scenario(&scenario_text, &label, &root())
            .unwrap_or_else(|e| panic!("{label}: {e}\n{scenario_text}"));
        s.planner_params()
            .unwrap_or_else(|e| panic!("{label}: planner parameters: {e}"));
    }
    (complete, fragments)
}

#[test]
fn readme_toml_blocks_are_scenarios() {
    let (complete, _) = check_blocks("README.md");
    assert!(complete >= 1, "README.md has no complete scenario example");
}

#[test]
fn scenarios_readme_toml_blocks_are_scenarios() {
    let (complete, fragments) = check_blocks("scenarios/README.md");
    assert!(
        complete >= 1,
        "scenarios/README.md has no complete scenario example"
    );
    assert!(
        fragments >= 1,
        "scenarios/README.md has no fragment examples"
    );
}

#[test]
fn readme_is_short() {
    let n = read("README.md").len();
    assert!(n <= 15 * 1024, "README.md is {n} bytes (limit 15 KiB): move details to benches/README.md or scenarios/README.md");
}

/// Every repository path the README names (a word starting with a top-level folder, in code,
/// in prose or as a link target) exists.
#[test]
fn readme_paths_exist() {
    let text = read("README.md");
    const TOPS: [&str; 9] = [
        "crates/",
        "benches/",
        "scenarios/",
        "python/",
        "scripts/",
        "robots/",
        "tests/",
        "REPRODUCTION.md",
        "fuzz/",
    ];
    let mut checked = 0;
    for word in text.split_whitespace() {
        for part in word.split("](") {
            let p = part.trim_matches(|c: char| "[]()`,.;:*'\"".contains(c));
            let p = p.split('#').next().unwrap().trim_end_matches('/');
            if TOPS.iter().any(|t| p.starts_with(t)) && !p.contains('*') && !p.contains('{') {
                assert!(
                    root().join(p).exists(),
                    "README.md names `{p}`, which does not exist"
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 10, "only {checked} paths checked");
}

/// This file's own text: the README's Rust blocks must appear in it line by line.
const SELF: &str = include_str!("readme.rs");

/// The README's ```rust blocks are the code of `rust_quick_start_runs` (every non-empty line
/// of a block is a line of this file), so that they compile and run.
#[test]
fn readme_rust_blocks_are_tested() {
    let text = read("README.md");
    let mut blocks = 0;
    for block in text.split("```rust\n").skip(1) {
        blocks += 1;
        let body = block.split("```").next().unwrap();
        for line in body.lines().map(str::trim).filter(|l| !l.is_empty()) {
            assert!(
                SELF.lines().any(|l| l.trim() == line),
                "README.md's Rust line `{line}` is not in crates/ga/tests/readme.rs::rust_quick_start_runs"
            );
        }
    }
    assert!(blocks >= 2, "README.md has {blocks} Rust blocks");
}

/// The README's Rust quick start, verbatim (kept in step by `readme_rust_blocks_are_tested`;
/// not reformatted, so that its lines stay the README's).
#[rustfmt::skip]
fn core_quick_start() -> Result<(), Box<dyn std::error::Error>> {
    use pumaga_core::geometry::{Obstacle, Scene};
    use pumaga_core::nalgebra::Point3;
    use pumaga_core::{collision, dynamics, ik::PumaIk, kinematics, robots::puma560};

    let model = puma560(); // thesis Appendix A
    let q = [1.0313, -2.5374, 0.2274, 0.0197, 0.5529, 0.0]; // radians
    let mut kd = kinematics::Data::new(&model); // per-thread workspace, reused
    kinematics::forward(&model, &mut kd, &q)?; // frames, points g1..g4, l1..l4, tool
    let sols = PumaIk::new(&model)?.solve(&kd.tool, &q)?; // valid branches, nearest first
    let mut dd = dynamics::Data::new(&model);
    let mut tau = [0.0; 6];
    dynamics::rnea(&model, &mut dd, &q, &[0.0; 6], &[0.0; 6], &mut tau)?; // gravity torques
    let scene = Scene::new(vec![Obstacle::sphere(Point3::new(-0.85, -0.40, 0.50), 0.15)?])?;
    let c = collision::clearance(&model, &kd, &scene); // after kinematics::forward

    println!("{sols:?} {tau:?} {c:?}");
    Ok(())
}

/// The README's planning quick start, verbatim (see `core_quick_start`).
#[rustfmt::skip]
fn planning_quick_start() -> Result<(), Box<dyn std::error::Error>> {
    use pumaga_ga::{plan, scenario::load_scenario, RunControl};

    let s = load_scenario("scenarios/thesis/example1_sphere1.toml")?;
    let control = RunControl::seed(s.seed); // .with_time_budget(10.0)?, .with_cancel(flag)
    let r = plan(&s.problem, s.method, &s.planner_params()?, s.knots.as_deref(), &control)?;
    println!("d_s {:.4} m, verified {}", r.metrics.d_s, r.verification.passed());

    assert!(r.solved && r.verification.passed());
    Ok(())
}

#[test]
fn rust_quick_start_runs() -> Result<(), Box<dyn std::error::Error>> {
    // The README's paths are relative to the repository root.
    std::env::set_current_dir(root())?;
    core_quick_start()?;
    planning_quick_start()
}
