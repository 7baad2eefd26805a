//! `plan`: plans a scenario file and writes `result.json` (and, for timed methods,
//! `trajectory.csv`) into the output directory.
//!
//! Usage: `cargo run --release --bin plan -- <scenario.toml> [--method M] [--seed N]
//! [--threads N] [--time-budget S] [--out DIR] [--quiet] [--json]`
//!
//! Exit codes: 0 solved, 2 bad input, 3 no solution, 130 interrupted.

use clap::Parser;
use pumaga_cli::plot;
use pumaga_ga::planner::{plan, sample_result, Method};
use pumaga_ga::sampling::Samples;
use pumaga_ga::scenario::{load_scenario, Scenario};
use pumaga_ga::{PlanResult, RunControl};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

const EXIT_BAD_INPUT: u8 = 2;
const EXIT_NO_SOLUTION: u8 = 3;
const EXIT_INTERRUPTED: u8 = 130;

/// Plan a collision-free path (and its timing) for a scenario file.
#[derive(Parser, Debug)]
#[command(name = "plan", version, about)]
struct Cli {
    /// Scenario file (TOML, see scenarios/README.md).
    scenario: PathBuf,
    /// Planning method; default: the scenario's `method`.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(
        Method::ALL.iter().map(|m| m.name())))]
    method: Option<String>,
    /// Seed of every random stream; default: the scenario's `seed`.
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (rayon); default: all cores. The result does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Wall-clock budget of the whole plan, seconds: every phase stops at it and the best
    /// verified result so far is returned (results then depend on machine speed).
    #[arg(long)]
    time_budget: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
    /// Print result.json on standard output.
    #[arg(long)]
    json: bool,
}

fn fail(code: u8, msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("plan: {msg}");
    ExitCode::from(code)
}

/// Progress output: a bar on a terminal, plain lines otherwise.
fn progress_reporter(
    quiet: bool,
    max_generations: u64,
) -> Option<pumaga_ga::control::ProgressCallback> {
    if quiet {
        return None;
    }
    if std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(max_generations);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} gen {pos}/{len} [{elapsed_precise} / ETA {eta}] {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(Arc::new(move |p: &pumaga_ga::control::Progress| {
            bar.set_position(p.generation);
            bar.set_message(format!("{}: best {:.5}", p.phase, p.best));
        }))
    } else {
        let last = Mutex::new(Instant::now() - std::time::Duration::from_secs(10));
        Some(Arc::new(move |p: &pumaga_ga::control::Progress| {
            let mut l = last.lock().unwrap_or_else(|e| e.into_inner());
            if l.elapsed().as_secs_f64() >= 1.0 {
                *l = Instant::now();
                eprintln!(
                    "{:<10} generation {:>5}  best {:.6}  elapsed {:.1} s",
                    p.phase,
                    p.generation,
                    p.best,
                    p.elapsed.as_secs_f64()
                );
            }
        }))
    }
}

fn run(
    cli: &Cli,
    scenario: &Scenario,
    cancel: Arc<AtomicBool>,
) -> Result<(PlanResult, Option<Samples>), (u8, String)> {
    let seed = cli.seed.unwrap_or(scenario.seed);
    let bad = |e: pumaga_core::Error| (EXIT_BAD_INPUT, e.to_string());
    let method = match &cli.method {
        Some(name) => Method::parse("--method", name)
            .map_err(|e| (EXIT_BAD_INPUT, format!("{}: {e}", scenario.path.display())))?,
        None => scenario.method,
    };
    let params = scenario.planner_params().map_err(bad)?;
    let mut control = RunControl::seed(seed).with_cancel(cancel.clone());
    if let Some(p) = progress_reporter(cli.quiet, params.path.ga.max_generations) {
        control = control.with_progress(p);
    }
    if let Some(b) = cli.time_budget {
        control = control.with_time_budget(b).map_err(|_| {
            (
                EXIT_BAD_INPUT,
                format!("--time-budget: {b} (must be a positive number of seconds)"),
            )
        })?;
    }
    let problem = &scenario.problem;
    let result = plan(
        problem,
        method,
        &params,
        scenario.knots.as_deref(),
        &control,
    )
    .map_err(bad)?;
    // Timed results: sample the trajectory again for trajectory.csv.
    let samples = sample_result(&problem.model, &result, 1001).map_err(bad)?;
    Ok((result, samples))
}

/// Plots of the result (a plot that cannot be drawn is a warning, not a failure). With more
/// than one thread they are drawn on two: on a sub-second plan the drawing would otherwise be
/// a large serial part of the run. The scene, the largest, is split: a second thread draws
/// its top view, then the two other plots, while this one draws the rest of the scene and
/// encodes it.
fn write_plots(
    cli: &Cli,
    scenario: &Scenario,
    result: &PlanResult,
    samples: Option<&Samples>,
) -> Vec<PathBuf> {
    let problem = &scenario.problem;
    if result.q.is_empty() {
        return Vec::new();
    }
    let scene_path = cli.out.join("scene.png");
    let profiles = || match samples {
        Some(s) => plot::plot_joint_profiles(s, &problem.limits, cli.out.join("profiles.png")),
        None => plot::plot_path_profile(&result.q, cli.out.join("profiles.png")),
    };
    let convergence = || {
        if result.history.is_empty() {
            return None;
        }
        let label = if matches!(result.method, Method::Timing | Method::Trajectory) {
            "best total time [s]"
        } else {
            "best d_s [m]"
        };
        Some(plot::plot_convergence(
            &result.history,
            cli.out.join("convergence.png"),
            label,
        ))
    };
    let scene = plot::ScenePlot::new(&problem.model, &problem.scene, &result.q)
        .and_then(|plot| plot.write_png(&scene_path, || plot.draw_top_view()));
    let (profiles, convergence) = (profiles(), convergence());
    let mut written = Vec::new();
    let drawn = [
        ("scene.png", Some(scene)),
        ("profiles.png", Some(profiles)),
        ("convergence.png", convergence),
    ];
    for (name, r) in drawn {
        match r {
            Some(Ok(())) => written.push(cli.out.join(name)),
            Some(Err(e)) => eprintln!("plan: warning: {name} not drawn: {e}"),
            None => {}
        }
    }
    written
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let scenario = match load_scenario(&cli.scenario) {
        Ok(s) => s,
        Err(e) => return fail(EXIT_BAD_INPUT, e),
    };
    if let Some(n) = cli.threads {
        if n == 0 {
            return fail(EXIT_BAD_INPUT, "--threads: 0 (must be at least 1)");
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            return fail(EXIT_BAD_INPUT, format!("--threads: {e}"));
        }
    }
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let cancel = cancel.clone();
        let _ = ctrlc::set_handler(move || {
            if cancel.swap(true, Ordering::SeqCst) {
                // Second Ctrl-C: stop at once.
                std::process::exit(EXIT_INTERRUPTED as i32);
            }
            eprintln!("\nplan: interrupted, finishing with the best verified result so far (Ctrl-C again to abort)");
        });
    }
    let (result, samples) = match run(&cli, &scenario, cancel) {
        Ok(r) => r,
        Err((code, msg)) => return fail(code, msg),
    };
    if let Err(e) = std::fs::create_dir_all(&cli.out) {
        return fail(EXIT_BAD_INPUT, format!("--out {}: {e}", cli.out.display()));
    }
    // result.json: the scenario first, then the result's own fields (README: "result.json").
    let mut json = serde_json::Map::new();
    json.insert(
        "scenario".into(),
        serde_json::json!({
            "file": scenario.path.display().to_string(),
            "name": scenario.name,
            "echo": scenario.echo,
        }),
    );
    if let Ok(serde_json::Value::Object(fields)) = serde_json::to_value(&result) {
        json.extend(fields);
    }
    let text = serde_json::to_string_pretty(&json).unwrap_or_default();
    let out_file = cli.out.join("result.json");
    if let Err(e) = std::fs::write(&out_file, &text) {
        return fail(EXIT_BAD_INPUT, format!("{}: {e}", out_file.display()));
    }
    if let Some(samples) = &samples {
        if let Err(e) = samples.write_csv(&cli.out.join("trajectory.csv")) {
            return fail(EXIT_BAD_INPUT, e);
        }
    }
    let plots = write_plots(&cli, &scenario, &result, samples.as_ref());
    if cli.json {
        println!("{text}");
    } else {
        let m = &result.metrics;
        println!("scenario   {} ({})", scenario.name, scenario.path.display());
        println!(
            "method     {}  seed {}  threads {}",
            result.method, result.seed, result.threads
        );
        println!(
            "solved     {}{}",
            result.solved,
            if result.interrupted {
                " (interrupted)"
            } else {
                ""
            }
        );
        println!("d_s        {:.4} m", m.d_s);
        println!("d_e        {:.4} m", m.d_e);
        if let Some(te) = m.t_e {
            println!("t_e        {te:.4} s");
        }
        println!("t_c        {:.3} s", m.t_c);
        println!(
            "clearance  {:.4} m (minimum along the verified motion)",
            m.min_clearance
        );
        println!("configs    {}", m.n_configs);
        println!("written    {}", out_file.display());
        if samples.is_some() {
            println!("           {}", cli.out.join("trajectory.csv").display());
        }
        for p in &plots {
            println!("           {}", p.display());
        }
    }
    if result.interrupted {
        ExitCode::from(EXIT_INTERRUPTED)
    } else if !result.solved {
        fail(
            EXIT_NO_SOLUTION,
            result.reason.as_deref().unwrap_or("no solution"),
        )
    } else {
        ExitCode::SUCCESS
    }
}
