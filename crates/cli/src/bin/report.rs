//! `report`: regenerates `REPRODUCTION.md`, every thesis table beside pumaga's figures.
//!
//! Usage: `cargo run --release --bin report -- [--seeds N] [--problems N] [--out FILE]`
//!
//! Runs every thesis scenario (`scenarios/thesis/`) with every method that has a thesis
//! table, seeds `0..N` (default 5), and a generated set of Example 2 problems
//! ([`pumaga_cli::example2`]); writes medians and worst cases beside the thesis' figures,
//! compute times, the machine and the command. The file is never edited by hand.

use clap::Parser;
use pumaga_cli::errln;
use pumaga_cli::example2::example2;
use pumaga_ga::planner::{plan, Method, PlannerParams};
use pumaga_ga::scenario::load_scenario;
use pumaga_ga::{PlanResult, PlanningProblem, RunControl};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Time budget (s) of one Example 2 plan: a generated problem the planner cannot solve in
/// this time counts as a failure.
#[derive(Parser, Debug)]
#[command(name = "report", about = "Regenerate REPRODUCTION.md")]
struct Cli {
    /// Seeds 0..N per scenario and method.
    #[arg(long, default_value_t = 5)]
    seeds: u64,
    /// Number of generated Example 2 problems.
    #[arg(long, default_value_t = 50)]
    problems: usize,
    /// Output file.
    #[arg(long, default_value = "REPRODUCTION.md")]
    out: PathBuf,
    /// Time budget in seconds of each Example 2 plan (one deadline for the whole plan).
    #[arg(long, default_value_t = 10.0)]
    example2_budget: f64,
    /// Directory of the thesis scenarios.
    #[arg(long, default_value = "scenarios/thesis")]
    scenarios: PathBuf,
}

/// Figures of one run.
#[derive(Clone, Debug)]
struct Run {
    solved: bool,
    d_s: f64,
    d_e: f64,
    t_e: f64,
    ratio: f64,
    t_c: f64,
}

impl Run {
    fn of(r: &PlanResult) -> Run {
        let m = &r.metrics;
        Run {
            solved: r.solved,
            d_s: m.d_s,
            d_e: m.d_e,
            t_e: m.t_e.unwrap_or(f64::NAN),
            ratio: m.te_over_ttopp.unwrap_or(f64::NAN),
            t_c: m.t_c,
        }
    }
}

/// Runs of one (problem, method) over the seeds, or why there are none.
enum Runs {
    Done(Vec<Run>),
    Unavailable(String),
}

fn method(name: &str) -> Option<Method> {
    Method::parse("method", name).ok()
}

fn run_problem(
    problem: &PlanningProblem,
    name: &str,
    params: &PlannerParams,
    knots: Option<&[Vec<f64>]>,
    seeds: u64,
    label: &str,
    budget: Option<f64>,
) -> Runs {
    let Some(m) = method(name) else {
        return Runs::Unavailable(format!("method `{name}` is not available in this build"));
    };
    let mut runs = Vec::new();
    for seed in 0..seeds {
        let t0 = Instant::now();
        let control = match budget {
            Some(b) => match RunControl::seed(seed).with_time_budget(b) {
                Ok(c) => c,
                Err(e) => return Runs::Unavailable(format!("error: {e}")),
            },
            None => RunControl::seed(seed),
        };
        match plan(problem, m, params, knots, &control) {
            Ok(r) => {
                errln!(
                    "{label:<28} {name:<10} seed {seed}: solved {} d_s {:.4} t_e {} ({:.1} s)",
                    r.solved,
                    r.metrics.d_s,
                    r.metrics.t_e.map_or("-".into(), |t| format!("{t:.4}")),
                    t0.elapsed().as_secs_f64()
                );
                runs.push(Run::of(&r));
            }
            Err(e) => return Runs::Unavailable(format!("error: {e}")),
        }
    }
    Runs::Done(runs)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn quantile(mut v: Vec<f64>, q: f64) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let i = ((v.len() - 1) as f64 * q).round() as usize;
    v[i]
}

fn worst(v: &[f64]) -> f64 {
    v.iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::NAN, f64::max)
}

/// "median (worst)" of a field over the solved runs, with `digits` decimals.
fn cell(runs: &Runs, f: fn(&Run) -> f64, digits: usize) -> String {
    match runs {
        Runs::Unavailable(_) => "n/a".into(),
        Runs::Done(r) => {
            let v: Vec<f64> = r.iter().filter(|r| r.solved).map(f).collect();
            if v.is_empty() {
                return "unsolved".into();
            }
            let solved = v.len();
            let s = format!("{:.digits$} ({:.digits$})", median(v.clone()), worst(&v),);
            if solved < r.len() {
                format!("{s} [{solved}/{} solved]", r.len())
            } else {
                s
            }
        }
    }
}

struct Env {
    file: &'static str,
    label: &'static str,
    /// Table 3.3: d_s, t_c1, indirect t_e, t_c2.
    path: (f64, f64, f64, f64),
    /// Rubio et al. 2009a d_s: seq, A*, uniform cost, greedy.
    rubio: [f64; 4],
}

const EXAMPLE1: [Env; 10] = [
    Env {
        file: "example1_none",
        label: "0 obstacles",
        path: (3.7358, 5532.0, 2.00408, 7881.0),
        rubio: [4.07, 3.83, 3.83, 3.73],
    },
    Env {
        file: "example1_sphere1",
        label: "1 sphere",
        path: (3.8029, 10567.0, 2.11442, 9238.0),
        rubio: [4.01, 4.03, 4.03, 4.46],
    },
    Env {
        file: "example1_sphere2",
        label: "2 spheres",
        path: (4.0187, 3806.0, 2.37418, 12486.0),
        rubio: [5.18, 4.63, 4.63, 5.38],
    },
    Env {
        file: "example1_sphere3",
        label: "3 spheres",
        path: (4.1585, 4013.0, 3.36064, 17395.0),
        rubio: [5.19, 4.63, 4.63, 5.38],
    },
    Env {
        file: "example1_cyl1",
        label: "1 cylisphere",
        path: (3.7692, 3932.0, 2.24456, 6946.0),
        rubio: [4.68, 5.05, 5.05, 6.21],
    },
    Env {
        file: "example1_cyl2",
        label: "2 cylispheres",
        path: (4.1915, 8139.0, 2.62379, 14505.0),
        rubio: [5.56, 5.23, 5.23, 5.99],
    },
    Env {
        file: "example1_cyl3",
        label: "3 cylispheres",
        path: (4.3138, 8366.0, 3.15649, 18371.0),
        rubio: [5.95, 8.20, 8.20, 6.84],
    },
    Env {
        file: "example1_plate1",
        label: "1 plate",
        path: (3.9348, 10272.0, 3.03276, 14019.0),
        rubio: [4.37, 4.13, 4.13, 6.93],
    },
    Env {
        file: "example1_plate2",
        label: "2 plates",
        path: (4.5412, 19523.0, 3.29023, 20833.0),
        rubio: [5.60, 5.70, 5.70, 8.98],
    },
    Env {
        file: "example1_plate3",
        label: "3 plates",
        path: (4.9628, 24322.0, 4.19822, 25710.0),
        rubio: [7.42, 5.94, 5.94, 10.71],
    },
];

/// Table 4.2 (direct method, Example 1, 0–3 spheres): t_e, d_s, d_e, t_c.
const TABLE_4_2: [(f64, f64, f64, f64); 4] = [
    (1.552, 3.9446, 1.68652, 4876.0),
    (1.80759, 4.0642, 1.5925, 7321.0),
    (1.96055, 4.1335, 1.5666, 6749.0),
    (2.67079, 4.2554, 1.6133, 6799.0),
];

/// Table 3.10: Tse & Wang data, crossover 0.95, thesis' best time per mutation rate.
const TABLE_3_10: [(f64, f64); 7] = [
    (0.001, 20.156),
    (0.01, 19.091),
    (0.05, 17.880),
    (0.1, 18.211),
    (0.2, 18.226),
    (0.3, 18.929),
    (0.4, 18.957),
];

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!(
        "{cpu}, {cores} logical cores, {} rayon threads",
        rayon::current_num_threads()
    )
}

fn git_commit() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

/// A scenario's problem, planner parameters and its given path (if any).
type Loaded = (PlanningProblem, PlannerParams, Option<Vec<Vec<f64>>>);

fn load(dir: &Path, file: &str) -> Result<Loaded, String> {
    let path = dir.join(format!("{file}.toml"));
    let s = load_scenario(&path).map_err(|e| e.to_string())?;
    let p = s.planner_params().map_err(|e| e.to_string())?;
    Ok((s.problem, p, s.knots))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let t_all = Instant::now();
    let mut md = String::new();
    let seeds = cli.seeds.max(1);
    let cmd = format!(
        "cargo run --release --bin report -- --seeds {} --problems {}",
        seeds, cli.problems
    );
    let _ = writeln!(md, "# Reproduction report\n");
    let _ = writeln!(
        md,
        "Generated by `{cmd}` (commit {}); never edited by hand. Machine: {}. Every figure is \
         the median over seeds 0–{} with the worst in parentheses (\"[k/n solved]\" when some \
         seeds failed); t_c is wall-clock compute time in seconds on this machine. Thesis \
         figures: Abu-Dakka 2011 (Intel Xeon E5440 @ 2.83 GHz). Every pumaga result was \
         verified before it was counted (continuous collision check, joint limits, every \
         requested limit).\n",
        git_commit(),
        machine(),
        seeds - 1
    );
    let mut example1 = Vec::new();
    for env in &EXAMPLE1 {
        match load(&cli.scenarios, env.file) {
            Ok(x) => example1.push((env, x)),
            Err(e) => {
                errln!("{e}");
                return ExitCode::from(2);
            }
        }
    }

    // Table 3.3: path planning and the indirect method.
    let _ = writeln!(
        md,
        "## Table 3.3 — Example 1, path planning (§3.5.1.1) and indirect timing (§3.5.2.2)\n"
    );
    let _ = writeln!(md, "d_s in m; t_e in s (torque limits 140, 180, 140, 80, 80, 40 N·m). Thesis: \"GA\"; Rubio et al. 2009a: seq, A*, uniform cost (UC), greedy.\n");
    let _ = writeln!(md, "| environment | thesis d_s | Rubio seq / A* / UC / greedy d_s | pumaga path d_s | path t_c | thesis t_c1 | thesis indirect t_e | pumaga indirect t_e | t_e / t_TOPP | indirect t_c | thesis t_c2 |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    let mut indirect_spheres = Vec::new();
    let mut searches = Vec::new();
    for (env, (problem, params, _)) in &example1 {
        let path = run_problem(problem, "path", params, None, seeds, env.file, None);
        let ind = run_problem(problem, "indirect", params, None, seeds, env.file, None);
        let _ = writeln!(
            md,
            "| {} | {} | {} / {} / {} / {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            env.label,
            env.path.0,
            env.rubio[0],
            env.rubio[1],
            env.rubio[2],
            env.rubio[3],
            cell(&path, |r| r.d_s, 4),
            cell(&path, |r| r.t_c, 2),
            env.path.1,
            env.path.2,
            cell(&ind, |r| r.t_e, 3),
            cell(&ind, |r| r.ratio, 3),
            cell(&ind, |r| r.t_c, 1),
            env.path.3,
        );
        if env.file.starts_with("example1_none") || env.file.starts_with("example1_sphere") {
            indirect_spheres.push((env, ind));
        }
        let s: Vec<Runs> = ["astar", "uniform_cost", "greedy"]
            .iter()
            .map(|m| run_problem(problem, m, params, None, 1, env.file, None))
            .collect();
        searches.push((env, s));
    }
    let _ = writeln!(md);
    // Graph searches (the procedures Rubio et al. used), deterministic: one run each.
    let _ = writeln!(
        md,
        "### Graph searches over adjacent configurations (Rubio et al.'s procedures, §3.5.1.1)\n"
    );
    let _ = writeln!(md, "d_s in m (compute time in s). Thesis' figures of Rubio et al. 2009a beside pumaga's own A*, uniform cost and greedy best-first on the same lattice of adjacent configurations (deterministic; one run).\n");
    let _ = writeln!(
        md,
        "| environment | Rubio A* / UC / greedy | pumaga A* | pumaga UC | pumaga greedy |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|");
    for (env, s) in &searches {
        let c = |r: &Runs| match r {
            Runs::Done(v) if v.first().is_some_and(|r| r.solved) => {
                format!("{:.4} ({:.2} s)", v[0].d_s, v[0].t_c)
            }
            Runs::Done(_) => "unsolved".into(),
            Runs::Unavailable(_) => "n/a".into(),
        };
        let _ = writeln!(
            md,
            "| {} | {} / {} / {} | {} | {} | {} |",
            env.label,
            env.rubio[1],
            env.rubio[2],
            env.rubio[3],
            c(&s[0]),
            c(&s[1]),
            c(&s[2])
        );
    }
    let _ = writeln!(md);
    if let Some(Runs::Unavailable(why)) = searches.first().map(|s| &s.1[0]) {
        let _ = writeln!(md, "(Graph searches: {why}.)\n");
    }

    // Table 3.6: Example 3.
    let _ = writeln!(
        md,
        "## Table 3.6 — Example 3, industrial application (§3.5.1.3)\n"
    );
    let ex3 = load(&cli.scenarios, "example3");
    match &ex3 {
        Ok((problem, params, _)) => {
            let path = run_problem(problem, "path", params, None, seeds, "example3", None);
            let ind = run_problem(problem, "indirect", params, None, seeds, "example3", None);
            let _ = writeln!(
                md,
                "| | d_s (m) | d_e (m) | t_c (s) | t_e (s) | t_e / t_TOPP |"
            );
            let _ = writeln!(md, "|---|---|---|---|---|---|");
            let _ = writeln!(md, "| thesis | 4.3181 | 1.7858 | 17782 | 1.63415 | — |");
            let _ = writeln!(md, "| Rubio et al. A* / UC / greedy | 5.82 / 5.41 / 5.43 | — | 17049.94 / 16233.08 / 2674.69 | 35.61 / 29.23 / 45.70 | — |");
            let _ = writeln!(
                md,
                "| pumaga path | {} | {} | {} | — | — |",
                cell(&path, |r| r.d_s, 4),
                cell(&path, |r| r.d_e, 4),
                cell(&path, |r| r.t_c, 2)
            );
            let _ = writeln!(
                md,
                "| pumaga indirect | {} | {} | {} | {} | {} |\n",
                cell(&ind, |r| r.d_s, 4),
                cell(&ind, |r| r.d_e, 4),
                cell(&ind, |r| r.t_c, 1),
                cell(&ind, |r| r.t_e, 3),
                cell(&ind, |r| r.ratio, 3)
            );
        }
        Err(e) => {
            let _ = writeln!(md, "Not run: {e}\n");
        }
    }

    // Table 3.10: Tse & Wang.
    let _ = writeln!(
        md,
        "## Table 3.10 — time optimizer on the Tse & Wang data (§3.5.2.1)\n"
    );
    match load(&cli.scenarios, "tse_wang") {
        Ok((problem, params, knots)) => {
            let _ = writeln!(md, "Total time in s (velocity, acceleration and jerk limits of Table 3.8). \"thesis preset\": the plain GA of §3.4.2 with Table 3.9's parameters, crossover 0.95 and the mutation rate of the column; \"pumaga default\": the scenario's parameters (GA with feasibility scaling and local refinement). Tse & Wang 1998: 18.26–20.16 s; a multi-start gradient NLP: ≈ 17.23 s. Every result also keeps the Puma's joint position ranges (Table A.5) along the whole spline: knot 4 has joint 2 at 30° against a limit of 35°, and many interval shapes overshoot it between knots 4 and 5; the time optimizer rejects such shapes (objective +∞, since a time scaling cannot change the geometric path). Before it did, the plain GA returned overshooting timings (joint 2 up to 43°) that failed verification and were counted unsolved.\n");
            let _ = writeln!(
                md,
                "| mutation rate | thesis | pumaga, thesis preset | t_c |"
            );
            let _ = writeln!(md, "|---|---|---|---|");
            for (mu, th) in TABLE_3_10 {
                let mut p = params.clone();
                // The preset resolved once, then the mutation rate of the column (a preset
                // would be applied again and overwrite it).
                p.timing = pumaga_ga::timing::TimeOptimizerParams::thesis();
                p.timing.preset = None;
                p.timing.ga.crossover_probability = 0.95;
                p.timing.ga.mutation_probability = mu;
                let r = run_problem(
                    &problem,
                    "timing",
                    &p,
                    knots.as_deref(),
                    seeds,
                    "tse_wang",
                    None,
                );
                let _ = writeln!(
                    md,
                    "| {mu} | {th} | {} | {} |",
                    cell(&r, |r| r.t_e, 3),
                    cell(&r, |r| r.t_c, 2)
                );
            }
            let r = run_problem(
                &problem,
                "timing",
                &params,
                knots.as_deref(),
                seeds,
                "tse_wang",
                None,
            );
            let _ = writeln!(
                md,
                "| pumaga default | 17.706 (best) | {} | {} |\n",
                cell(&r, |r| r.t_e, 4),
                cell(&r, |r| r.t_c, 2)
            );
        }
        Err(e) => {
            let _ = writeln!(md, "Not run: {e}\n");
        }
    }

    // Table 4.1: SQP vs GA for trajectory adjacencies.
    let _ = writeln!(
        md,
        "## Table 4.1 — adjacent configurations for trajectories: SQP against GA (§4.1.6)\n"
    );
    let seed_list: Vec<u64> = (0..seeds).collect();
    let t41 = Instant::now();
    match pumaga_cli::table41::table_4_1(&cli.scenarios, &seed_list) {
        Ok(rows) => {
            let _ = writeln!(md, "The §4.1 sub-problem (given C^p and a goal-ward neighbouring grid point, find C^k minimising eq. 4.2 with the tool within 0.02 m, collision-free, torque-feasible) drawn along a seeded walk of the GA solver over Example 1's initial grid from C^i, 20 per seed, seeds 0..{seeds}, and solved by both solvers (`pumaga_cli::table41`). t_pk: average minimum rest-to-rest cubic time of the accepted configurations; t_calc: average wall-clock time per sub-problem (one thread; the thesis' in s, ours in ms); conv.: percentage of sub-problems with an accepted adjacent configuration. pumaga's GA solver tries the IK candidates first and runs the steady-state GA of §4.1.5 only when none is adjacent; its SQP starts from the point IK of the grid point and may leave the tool anywhere within the 0.02 m tolerance, which is why its t_pk is shorter (last column: its eq. 4.2 over the GA solver's, on the sub-problems both solved). The thesis' SQP t_pk of \"a sphere and a cylinder\" repeats its plate figure (1.3608 s) as printed. Whole table: {:.1} s.\n", t41.elapsed().as_secs_f64());
            md.push_str(&pumaga_cli::table41::table_4_1_markdown(&rows));
            let _ = writeln!(md);
        }
        Err(e) => {
            let _ = writeln!(md, "Not run: {e}\n");
        }
    }

    // Tables 4.2 and 4.3: direct method on Example 1 with 0–3 spheres.
    let _ = writeln!(md, "## Tables 4.2 and 4.3 — Example 1, direct trajectory planning (§4.3.1) against the indirect method\n");
    let _ = writeln!(md, "t_e in s under the torque limits; d_s, d_e in m.\n");
    let _ = writeln!(md, "| environment | thesis direct t_e | pumaga direct t_e | t_e / t_TOPP | thesis d_s / d_e | pumaga d_s | pumaga d_e | thesis t_c | pumaga t_c | thesis indirect t_e | pumaga indirect t_e |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    let mut direct_note = None;
    for (i, (env, ind)) in indirect_spheres.iter().enumerate() {
        let (problem, params, _) = &example1.iter().find(|(e, _)| e.file == env.file).unwrap().1;
        let dir = run_problem(problem, "trajectory", params, None, seeds, env.file, None);
        if let Runs::Unavailable(w) = &dir {
            direct_note = Some(w.clone());
        }
        let t = TABLE_4_2[i];
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} / {} | {} | {} | {} | {} | {} | {} |",
            env.label,
            t.0,
            cell(&dir, |r| r.t_e, 3),
            cell(&dir, |r| r.ratio, 3),
            t.1,
            t.2,
            cell(&dir, |r| r.d_s, 4),
            cell(&dir, |r| r.d_e, 4),
            t.3,
            cell(&dir, |r| r.t_c, 1),
            env.path.2,
            cell(ind, |r| r.t_e, 3)
        );
    }
    let _ = writeln!(md);
    if let Some(w) = &direct_note {
        let _ = writeln!(md, "(Direct method: {w}.)\n");
    }
    let _ = writeln!(md, "Other Example 1 environments, direct method:\n");
    let _ = writeln!(
        md,
        "| environment | pumaga direct t_e | t_e / t_TOPP | d_s | t_c |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|");
    for (env, (problem, params, _)) in example1
        .iter()
        .filter(|(e, _)| e.file.contains("cyl") || e.file.contains("plate"))
    {
        let dir = run_problem(problem, "trajectory", params, None, seeds, env.file, None);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            env.label,
            cell(&dir, |r| r.t_e, 3),
            cell(&dir, |r| r.ratio, 3),
            cell(&dir, |r| r.d_s, 4),
            cell(&dir, |r| r.t_c, 1)
        );
    }
    let _ = writeln!(md);

    // Table 4.4: Example 3 direct.
    let _ = writeln!(
        md,
        "## Table 4.4 — Example 3, direct trajectory planning (§4.3.3)\n"
    );
    let _ = writeln!(
        md,
        "| | t_e (s) | t_e / t_TOPP | d_s (m) | d_e (m) | t_c (s) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    let _ = writeln!(md, "| thesis | 1.42842 | — | 4.2556 | 1.7389 | — |");
    let _ = writeln!(md, "| Rubio et al. A* / UC / greedy | 35.61 / 29.23 / 45.70 | — | 5.82 / 5.41 / 5.43 | — | — |");
    if let Ok((problem, params, _)) = &ex3 {
        let dir = run_problem(problem, "trajectory", params, None, seeds, "example3", None);
        let _ = writeln!(
            md,
            "| pumaga direct | {} | {} | {} | {} | {} |",
            cell(&dir, |r| r.t_e, 3),
            cell(&dir, |r| r.ratio, 3),
            cell(&dir, |r| r.d_s, 4),
            cell(&dir, |r| r.d_e, 4),
            cell(&dir, |r| r.t_c, 1)
        );
    }
    let _ = writeln!(md);

    // Table 4.7: Example 4.
    let _ = writeln!(
        md,
        "## Table 4.7 — Example 4, with and without obstacles (§4.3.4)\n"
    );
    let _ = writeln!(md, "| case | thesis t_e | pumaga direct t_e | t_e / t_TOPP | thesis d_s / d_e | pumaga d_s | pumaga d_e | thesis t_c | pumaga t_c |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for (file, label, th) in [
        (
            "example4_free",
            "0 obstacles",
            (2.42217, 4.7870, 1.7106, 12915.0),
        ),
        (
            "example4",
            "with obstacles",
            (3.85854, 5.2227, 1.7802, 57080.0),
        ),
    ] {
        match load(&cli.scenarios, file) {
            Ok((problem, params, _)) => {
                let dir = run_problem(&problem, "trajectory", &params, None, seeds, file, None);
                let _ = writeln!(
                    md,
                    "| {label} | {} | {} | {} | {} / {} | {} | {} | {} | {} |",
                    th.0,
                    cell(&dir, |r| r.t_e, 3),
                    cell(&dir, |r| r.ratio, 3),
                    th.1,
                    th.2,
                    cell(&dir, |r| r.d_s, 4),
                    cell(&dir, |r| r.d_e, 4),
                    th.3,
                    cell(&dir, |r| r.t_c, 1)
                );
            }
            Err(e) => {
                let _ = writeln!(md, "| {label} | not run: {e} |");
            }
        }
    }
    let _ = writeln!(md);

    // Example 2: generated problems.
    if cli.problems > 0 {
        let _ = writeln!(
            md,
            "## Example 2 — {} generated problems (§3.5.1.2)\n",
            cli.problems
        );
        let _ = writeln!(md, "The thesis' fifty problems of Rubio et al. are not listed, so pumaga generates its own from a fixed seed (`pumaga_cli::example2::example2(2011, {})`): Puma 560, one to three obstacles (spheres, cylispheres, plates), start and goal at least 5 cm clear, a joint-space straight line between them that collides, and certified feasible (kept only once RRT-Connect, default parameters, seed 0, no time budget, has found a verified path). One run per problem (seed 0), default parameters, a time budget of {} s per plan: one wall-clock deadline for the whole plan, honoured by every phase (path GA and its workspace extensions, refinement, time optimizer, the trajectory GA's second stage); the returned result's verification runs after it, so t_c may exceed the budget by that and by the last generation or creation in progress.\n", cli.problems, cli.example2_budget);
        match example2(2011, cli.problems) {
            Ok(problems) => {
                let params = PlannerParams::default();
                let _ = writeln!(md, "| method | solved | d_s median / p90 / max (m) | t_e median / p90 / max (s) | t_e / t_TOPP median | t_c median / p90 / max (s) |");
                let _ = writeln!(md, "|---|---|---|---|---|---|");
                for name in ["path", "indirect", "trajectory", "astar"] {
                    let mut runs = Vec::new();
                    let mut unavailable = None;
                    for g in &problems {
                        match run_problem(
                            &g.problem,
                            name,
                            &params,
                            None,
                            1,
                            &g.name,
                            Some(cli.example2_budget),
                        ) {
                            Runs::Done(r) => runs.extend(r),
                            Runs::Unavailable(w) => {
                                unavailable = Some(w);
                                break;
                            }
                        }
                    }
                    if let Some(w) = unavailable {
                        let _ = writeln!(md, "| {name} | n/a ({w}) | | | | |");
                        continue;
                    }
                    let ok: Vec<&Run> = runs.iter().filter(|r| r.solved).collect();
                    let f = |g: fn(&Run) -> f64| -> Vec<f64> { ok.iter().map(|r| g(r)).collect() };
                    let tri = |v: Vec<f64>, d: usize| {
                        if v.iter().all(|x| !x.is_finite()) {
                            "—".to_string()
                        } else {
                            format!(
                                "{:.d$} / {:.d$} / {:.d$}",
                                median(v.clone()),
                                quantile(v.clone(), 0.9),
                                worst(&v)
                            )
                        }
                    };
                    let tc: Vec<f64> = runs.iter().map(|r| r.t_c).collect();
                    let _ = writeln!(
                        md,
                        "| {name} | {}/{} | {} | {} | {} | {} |",
                        ok.len(),
                        runs.len(),
                        tri(f(|r| r.d_s), 3),
                        tri(f(|r| r.t_e), 3),
                        if name == "path" || name == "astar" {
                            "—".into()
                        } else {
                            format!("{:.3}", median(f(|r| r.ratio)))
                        },
                        tri(tc, 2),
                    );
                }
                let _ = writeln!(md);
            }
            Err(e) => {
                let _ = writeln!(md, "Not run: {e}\n");
            }
        }
    }
    let _ = writeln!(
        md,
        "Total report time: {:.0} s.",
        t_all.elapsed().as_secs_f64()
    );
    if let Err(e) = pumaga_core::fsio::write_atomic_bytes(&cli.out, md.as_bytes()) {
        errln!("{e}");
        return ExitCode::from(2);
    }
    errln!("wrote {}", cli.out.display());
    ExitCode::SUCCESS
}
