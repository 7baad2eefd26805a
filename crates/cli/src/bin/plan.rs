//! `plan`: plans a scenario file and writes `result.json` (and, for timed methods,
//! `trajectory.csv` and `trajectory.yaml`, the ROS `JointTrajectory` of the same samples)
//! into the output directory.
//!
//! Usage: `cargo run --release --bin plan -- <scenario.toml> [--method M] [--seed N]
//! [--threads N] [--time-budget S] [--out DIR] [--quiet] [--json]`
//!
//! Exit codes: 0 solved, 2 bad input, 3 no solution, 128 + the signal's number when stopped
//! by a signal (130 SIGINT, 143 SIGTERM, 129 SIGHUP).
//!
//! The output folder is a transaction ([`pumaga_cli::output`]): opened and locked before
//! planning, the previous run's files removed, `result.json` written last.

use clap::Parser;
use pumaga_cli::args::PlanArgs;
use pumaga_cli::output::{OutDir, RESULT};
use pumaga_cli::signals::{self, Stop};
use pumaga_cli::{errln, outln, plot};
use pumaga_ga::planner::{plan, sample_result, Method};
use pumaga_ga::sampling::Samples;
use pumaga_ga::scenario::{load_scenario, Scenario};
use pumaga_ga::{PlanResult, RunControl};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::Instant;

const EXIT_BAD_INPUT: u8 = 2;
const EXIT_NO_SOLUTION: u8 = 3;

fn fail(code: u8, msg: impl std::fmt::Display) -> ExitCode {
    errln!("plan: {msg}");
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
                errln!(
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
    cli: &PlanArgs,
    scenario: &Scenario,
    cancel: Arc<AtomicBool>,
) -> Result<(PlanResult, Option<Samples>), (u8, String)> {
    let seed = cli.seed.unwrap_or(scenario.seed);
    let method = match &cli.method {
        Some(name) => Method::parse("--method", name)
            .map_err(|e| (EXIT_BAD_INPUT, format!("{}: {e}", scenario.path.display())))?,
        None => scenario.method,
    };
    if method == Method::Timing && scenario.knots.is_none() {
        return Err((
            EXIT_BAD_INPUT,
            format!(
                "--method timing: {} has no [timing] table with `knots` (a timing scenario \
                 says method = \"timing\")",
                scenario.path.display()
            ),
        ));
    }
    let bad = |e: pumaga_core::Error| (EXIT_BAD_INPUT, scenario.locate(method, e).to_string());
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
    out: &OutDir,
    scenario: &Scenario,
    result: &PlanResult,
    samples: Option<&Samples>,
) -> Vec<PathBuf> {
    let problem = &scenario.problem;
    if result.q.is_empty() {
        return Vec::new();
    }
    let scene_path = out.path("scene.png");
    let profiles = || match samples {
        Some(s) => plot::plot_joint_profiles(s, &problem.limits, out.path("profiles.png")),
        None => plot::plot_path_profile(&result.q, out.path("profiles.png")),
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
            out.path("convergence.png"),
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
            Some(Ok(())) => written.push(out.path(name)),
            Some(Err(e)) => {
                errln!("plan: warning: {name} not drawn: {e}");
            }
            None => {}
        }
    }
    written
}

/// The result file's text: the scenario first, then the result's own fields (README:
/// "result.json").
fn result_json(scenario: &Scenario, result: &PlanResult) -> String {
    let mut json = serde_json::Map::new();
    json.insert(
        "scenario".into(),
        serde_json::json!({
            "file": scenario.path.display().to_string(),
            "name": scenario.name,
            "echo": scenario.echo,
        }),
    );
    if let Ok(serde_json::Value::Object(fields)) = serde_json::to_value(result) {
        json.extend(fields);
    }
    serde_json::to_string_pretty(&json).unwrap_or_default()
}

/// The summary printed on standard output without `--json`.
fn print_summary(
    out: &OutDir,
    scenario: &Scenario,
    result: &PlanResult,
    timed: bool,
    plots: &[PathBuf],
) {
    let m = &result.metrics;
    outln!("scenario   {} ({})", scenario.name, scenario.path.display());
    outln!(
        "method     {}  seed {}  threads {}",
        result.method,
        result.seed,
        result.threads
    );
    let note = if result.interrupted {
        " (interrupted)"
    } else {
        ""
    };
    outln!("solved     {}{note}", result.solved);
    outln!("d_s        {:.4} m", m.d_s);
    outln!("d_e        {:.4} m", m.d_e);
    if let Some(te) = m.t_e {
        outln!("t_e        {te:.4} s");
    }
    outln!("t_c        {:.3} s", m.t_c);
    outln!(
        "clearance  {:.4} m (minimum along the verified motion)",
        m.min_clearance
    );
    outln!("configs    {}", m.n_configs);
    outln!("written    {}", out.path(RESULT).display());
    if timed {
        outln!("           {}", out.path("trajectory.csv").display());
        outln!("           {}", out.path("trajectory.yaml").display());
    }
    for p in plots {
        outln!("           {}", p.display());
    }
}

fn main() -> ExitCode {
    let cli = PlanArgs::parse();
    if let Err(e) = cli.check() {
        return fail(EXIT_BAD_INPUT, e);
    }
    let out = match OutDir::open(&cli.out) {
        Ok(o) => o,
        Err(e) => return fail(EXIT_BAD_INPUT, e),
    };
    let stop = match Stop::install(|sig| {
        errln!(
            "\nplan: {}: interrupted, finishing with the best verified result so far (again to abort)",
            signals::name(sig)
        );
    }) {
        Ok(s) => s,
        Err(e) => return fail(EXIT_BAD_INPUT, format!("signal handlers: {e}")),
    };
    let scenario = match load_scenario(&cli.scenario) {
        Ok(s) => s,
        Err(e) => return fail(EXIT_BAD_INPUT, e),
    };
    if let Some(w) = scenario.self_collision_warning() {
        errln!("plan: warning: {w}");
    }
    if let Some(n) = cli.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            return fail(EXIT_BAD_INPUT, format!("--threads: {e}"));
        }
    }
    let (mut result, samples) = match run(&cli, &scenario, stop.cancel.clone()) {
        Ok(r) => r,
        Err((code, msg)) => return fail(code, msg),
    };
    // A signal that arrived after the search still cut the plan short (its later phases).
    stop.notify();
    result.interrupted |= stop.signal().is_some();
    let text = result_json(&scenario, &result);
    // Every other file first, result.json last: its presence marks a complete set.
    if let Some(samples) = &samples {
        if let Err(e) = samples.write_csv(&out.path("trajectory.csv")) {
            return fail(EXIT_BAD_INPUT, e);
        }
        let names: Vec<String> = (scenario.problem.model.joints.iter())
            .map(|j| j.name.clone())
            .collect();
        if let Err(e) = samples
            .joint_trajectory(&names)
            .and_then(|jt| jt.write_yaml(&out.path("trajectory.yaml")))
        {
            return fail(EXIT_BAD_INPUT, e);
        }
    }
    let plots = write_plots(&out, &scenario, &result, samples.as_ref());
    if let Err(e) = out.write(RESULT, text.as_bytes()) {
        return fail(EXIT_BAD_INPUT, e);
    }
    if cli.json {
        outln!("{text}");
    } else {
        print_summary(&out, &scenario, &result, samples.is_some(), &plots);
    }
    if result.interrupted {
        ExitCode::from(stop.exit_code())
    } else if !result.solved {
        fail(
            EXIT_NO_SOLUTION,
            result.reason.as_deref().unwrap_or("no solution"),
        )
    } else {
        ExitCode::SUCCESS
    }
}
