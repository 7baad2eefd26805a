//! `plan`: plans a scenario file and writes `result.json` (and, for timed methods,
//! `trajectory.csv` and `trajectory.yaml`, the ROS `JointTrajectory` of the same samples)
//! into the output directory.
//!
//! Usage: `cargo run --release --bin plan -- <scenario.toml|folder>... [--method M]
//! [--seed N] [--threads N] [--jobs N] [--time-budget S] [--out DIR] [--quiet] [--json]`
//!
//! Exit codes: 0 solved, 2 bad input, 3 no solution, 128 + the signal's number when stopped
//! by a signal (130 SIGINT, 143 SIGTERM, 129 SIGHUP).
//!
//! The output folder is a transaction ([`pumaga_cli::output`]): opened and locked before
//! planning, the previous run's files removed, `result.json` written last.
//!
//! Several scenarios (more than one path, or a folder, which stands for the `*.toml` files
//! directly in it in name order): each is planned as alone into `<out>/<file stem>/`, `--jobs`
//! at a time, each on its own rayon pool of [`PlanArgs::threads_per_job`] threads, and
//! `<out>/summary.jsonl` gets one line per scenario in input order, written last.

use clap::Parser;
use pumaga_cli::args::PlanArgs;
use pumaga_cli::batch::{expand, Input, Line};
use pumaga_cli::output::{OutDir, RESULT, SUMMARY};
use pumaga_cli::signals::{self, Stop};
use pumaga_cli::{errln, outln, plot};
use pumaga_ga::planner::{plan, sample_result, Method};
use pumaga_ga::sampling::Samples;
use pumaga_ga::scenario::{load_scenario, Scenario};
use pumaga_ga::{PlanResult, RunControl};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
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
    progress: bool,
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
    if let Some(p) = progress_reporter(!progress, params.path.ga.max_generations) {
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

/// One scenario planned and its files written.
struct Planned {
    scenario: Scenario,
    result: PlanResult,
    /// The text of result.json.
    text: String,
    /// trajectory.csv and trajectory.yaml were written.
    timed: bool,
    plots: Vec<PathBuf>,
}

/// Loads the scenario at `path`, plans it and writes its files into `out` (result.json
/// last). Errors: the exit code and the message.
fn plan_into(
    cli: &PlanArgs,
    path: &Path,
    out: &OutDir,
    stop: &Stop,
    progress: bool,
) -> Result<Planned, (u8, String)> {
    let scenario = load_scenario(path).map_err(|e| (EXIT_BAD_INPUT, e.to_string()))?;
    if let Some(w) = scenario.self_collision_warning() {
        errln!("plan: warning: {w}");
    }
    let (mut result, samples) = run(cli, &scenario, stop.cancel.clone(), progress)?;
    // A signal that arrived after the search still cut the plan short (its later phases).
    stop.notify();
    result.interrupted |= stop.signal().is_some();
    let text = result_json(&scenario, &result);
    // Every other file first, result.json last: its presence marks a complete set.
    if let Some(samples) = &samples {
        let bad = |e: String| (EXIT_BAD_INPUT, e);
        samples
            .write_csv(&out.path("trajectory.csv"))
            .map_err(|e| bad(e.to_string()))?;
        let names: Vec<String> = (scenario.problem.model.joints.iter())
            .map(|j| j.name.clone())
            .collect();
        samples
            .joint_trajectory(&names)
            .and_then(|jt| jt.write_yaml(&out.path("trajectory.yaml")))
            .map_err(|e| bad(e.to_string()))?;
    }
    let plots = write_plots(out, &scenario, &result, samples.as_ref());
    out.write(RESULT, text.as_bytes())
        .map_err(|e| (EXIT_BAD_INPUT, e))?;
    Ok(Planned {
        scenario,
        result,
        text,
        timed: samples.is_some(),
        plots,
    })
}

/// The exit code of a planned scenario: the signal's, 3 unsolved, 0 solved.
fn exit_code(stop: &Stop, result: &PlanResult) -> u8 {
    if result.interrupted {
        stop.exit_code()
    } else if !result.solved {
        EXIT_NO_SOLUTION
    } else {
        0
    }
}

fn main() -> ExitCode {
    let cli = PlanArgs::parse();
    if let Err(e) = cli.check() {
        return fail(EXIT_BAD_INPUT, e);
    }
    // One scenario file: planned into --out itself, as it always was.
    let path = match cli.scenarios.as_slice() {
        [one] if !one.is_dir() => one.clone(),
        _ => return batch(&cli),
    };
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
    if let Some(n) = cli.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            return fail(EXIT_BAD_INPUT, format!("--threads: {e}"));
        }
    }
    let planned = match plan_into(&cli, &path, &out, &stop, !cli.quiet) {
        Ok(p) => p,
        Err((code, msg)) => return fail(code, msg),
    };
    let result = &planned.result;
    if cli.json {
        outln!("{}", planned.text);
    } else {
        print_summary(
            &out,
            &planned.scenario,
            result,
            planned.timed,
            &planned.plots,
        );
    }
    match exit_code(&stop, result) {
        0 => ExitCode::SUCCESS,
        EXIT_NO_SOLUTION => fail(
            EXIT_NO_SOLUTION,
            result.reason.as_deref().unwrap_or("no solution"),
        ),
        code => ExitCode::from(code),
    }
}

/// Plans one scenario of a batch into `<out>/<dir>/`.
fn batch_one(cli: &PlanArgs, path: &Path, dir: &Path, stop: &Stop, progress: bool) -> Line {
    let out = match OutDir::open(dir) {
        Ok(o) => o,
        Err(e) => return Line::error(cli, path, Some(dir), EXIT_BAD_INPUT, &e),
    };
    match plan_into(cli, path, &out, stop, progress) {
        Ok(p) => Line::planned(path, dir, &p.result, exit_code(stop, &p.result)),
        Err((code, msg)) => Line::error(cli, path, Some(dir), code, &msg),
    }
}

/// Several scenarios: see the module documentation and `plan --help`.
fn batch(cli: &PlanArgs) -> ExitCode {
    let out = match OutDir::open(&cli.out) {
        Ok(o) => o,
        Err(e) => return fail(EXIT_BAD_INPUT, e),
    };
    let stop = match Stop::install(|sig| {
        errln!(
            "\nplan: {}: interrupted, finishing the running scenarios with their best verified \
             results so far, the others are not started (again to abort)",
            signals::name(sig)
        );
    }) {
        Ok(s) => s,
        Err(e) => return fail(EXIT_BAD_INPUT, format!("signal handlers: {e}")),
    };
    let inputs = expand(&cli.scenarios);
    let total = inputs.len();
    let lines: Mutex<Vec<Option<Line>>> = Mutex::new((0..total).map(|_| None).collect());
    let finished = AtomicUsize::new(0);
    let report = |line: &Line, path: &Path| {
        let k = finished.fetch_add(1, Ordering::SeqCst) + 1;
        if !cli.quiet || line.code != 0 {
            errln!(
                "plan: [{k}/{total}] {}: {}",
                path.display(),
                line.describe()
            );
        }
    };
    let mut work = Vec::new();
    for (i, input) in inputs.iter().enumerate() {
        match input {
            Input::File { path, dir } => work.push((i, path.as_path(), out.path(dir))),
            Input::Bad { path, error } => {
                let msg = format!("{}: {error}", path.display());
                let line = Line::error(cli, path, None, EXIT_BAD_INPUT, &msg);
                report(&line, path);
                lines.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(line);
            }
        }
    }
    let jobs = cli.jobs.min(work.len()).max(1);
    let threads = cli.threads_per_job(jobs);
    // Progress bars of one plan at a time only.
    let progress = jobs == 1 && !cli.quiet;
    let pools: Result<Vec<rayon::ThreadPool>, _> = (0..jobs)
        .map(|j| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                // A plan runs on the pool, as it runs on the main thread alone.
                .stack_size(8 << 20)
                .thread_name(move |t| format!("plan-job{j}-{t}"))
                .build()
        })
        .collect();
    let pools = match pools {
        Ok(p) => p,
        Err(e) => return fail(EXIT_BAD_INPUT, format!("--threads: {e}")),
    };
    let next = AtomicUsize::new(0);
    let (work, next, lines_ref, report, stop_ref) = (&work, &next, &lines, &report, &stop);
    std::thread::scope(|s| {
        for pool in &pools {
            s.spawn(move || loop {
                if stop_ref.cancel.load(Ordering::SeqCst) {
                    break;
                }
                let Some((i, path, dir)) = work.get(next.fetch_add(1, Ordering::SeqCst)) else {
                    break;
                };
                let line = pool.install(|| batch_one(cli, path, dir, stop_ref, progress));
                report(&line, path);
                lines_ref.lock().unwrap_or_else(|e| e.into_inner())[*i] = Some(line);
            });
        }
    });
    let lines: Vec<Line> = lines
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .flatten()
        .collect();
    let mut text = String::new();
    for l in &lines {
        text += &serde_json::to_string(&l.json).unwrap_or_default();
        text.push('\n');
    }
    if let Err(e) = out.write(SUMMARY, text.as_bytes()) {
        return fail(EXIT_BAD_INPUT, e);
    }
    if cli.json {
        for l in &lines {
            outln!("{}", serde_json::to_string(&l.json).unwrap_or_default());
        }
    } else {
        for l in &lines {
            outln!(
                "{}  {}  -> {}",
                l.json["scenario"].as_str().unwrap_or("-"),
                l.describe(),
                l.json["out"].as_str().unwrap_or("-")
            );
        }
        outln!("written    {}", out.path(SUMMARY).display());
    }
    stop.notify();
    if stop.signal().is_some() {
        ExitCode::from(stop.exit_code())
    } else if lines.iter().any(|l| l.code == EXIT_BAD_INPUT) {
        ExitCode::from(EXIT_BAD_INPUT)
    } else if lines.iter().any(|l| l.code == EXIT_NO_SOLUTION) {
        ExitCode::from(EXIT_NO_SOLUTION)
    } else {
        ExitCode::SUCCESS
    }
}
