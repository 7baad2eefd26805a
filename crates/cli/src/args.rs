//! The `plan` command line: its arguments and their checks, apart from the binary so that
//! they can be tested and fuzzed without planning.

use clap::Parser;
use pumaga_ga::planner::Method;
use std::path::PathBuf;

/// `--threads` may be at most this many times the available parallelism.
pub const THREADS_PER_CORE: usize = 4;

/// Plan a collision-free path (and its timing) for a scenario file.
#[derive(Parser, Debug, Clone)]
#[command(
    name = "plan",
    version,
    about,
    after_help = "Exit codes: 0 solved, 2 bad input, 3 no solution, 130 / 143 / 129 stopped by \
SIGINT / SIGTERM / SIGHUP (the best verified result so far is written, marked interrupted; \
a second signal ends the run at once). The output folder is locked while a plan writes it; \
the previous run's files are removed first and result.json is written last.

Several scenarios (more than one path, or a folder): each plans into <out>/<file stem>/ \
(a stem seen again gets -2, -3, ...: the first such name that is no other input's stem), \
--jobs at a time, and <out>/summary.jsonl gets one JSON line per scenario in input order \
(also after a signal, for the scenarios that finished; the rest are not started). A line \
holds scenario, out, method, seed, threads, solved, interrupted, reason, error, exit_code \
(the scenario's own), d_s, d_e, t_e, t_c. A scenario with bad input gets its line with the \
error and the others still run. Standard error gets one line per finished scenario (and the \
plan's own progress with --jobs 1). Exit code: a signal's code, else 2 if any scenario had \
bad input, else 3 if any found no solution, else 0."
)]
pub struct PlanArgs {
    /// Scenario files (TOML, see scenarios/README.md) or folders: a folder stands for every
    /// *.toml file directly in it (sub-folders are not searched), in name order.
    #[arg(required = true, value_name = "SCENARIO")]
    pub scenarios: Vec<PathBuf>,
    /// Planning method; default: the scenario's `method`.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(
        Method::ALL.iter().map(|m| m.name())))]
    pub method: Option<String>,
    /// Seed of every random stream; default: the scenario's `seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (rayon) of each scenario's plan; --threads × --jobs at most 4 × the
    /// available cores. Default: the cores divided among the scenarios running at once
    /// (at least 1 each). The result does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// How many scenarios are planned at once (at most 4 × the available cores).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Wall-clock budget of each scenario's plan, seconds: every phase stops at it and the
    /// best verified result so far is returned (results then depend on machine speed).
    #[arg(long)]
    pub time_budget: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// No progress output (with several scenarios: only the lines of those that failed).
    #[arg(long)]
    pub quiet: bool,
    /// Print result.json on standard output (with several scenarios: the summary lines).
    #[arg(long)]
    pub json: bool,
}

impl PlanArgs {
    /// The checks clap cannot make, done before anything is opened: `--jobs` at least 1 and
    /// at most the cap, `--threads` at least 1 and `--threads` × `--jobs` at most the cap
    /// ([`THREADS_PER_CORE`] × the available parallelism; an error, not clamped),
    /// `--time-budget` a positive finite number of seconds. The message names the option and
    /// the value.
    pub fn check(&self) -> Result<(), String> {
        let cores = available_cores();
        let cap = THREADS_PER_CORE * cores;
        if self.jobs == 0 {
            return Err("--jobs: 0 (must be at least 1)".into());
        }
        if self.jobs > cap {
            return Err(format!(
                "--jobs: {} (at most {THREADS_PER_CORE} × the {cores} available cores = {cap})",
                self.jobs
            ));
        }
        if let Some(n) = self.threads {
            if n == 0 {
                return Err("--threads: 0 (must be at least 1)".into());
            }
            if n > cap {
                return Err(format!(
                    "--threads: {n} (at most {THREADS_PER_CORE} × the {cores} available cores = {cap})"
                ));
            }
            if self.jobs > 1 && n * self.jobs > cap {
                return Err(format!(
                    "--threads: {n} per job × --jobs {} = {} threads (at most \
                     {THREADS_PER_CORE} × the {cores} available cores = {cap})",
                    self.jobs,
                    n * self.jobs
                ));
            }
        }
        if let Some(b) = self.time_budget {
            if !(b.is_finite() && b > 0.0) {
                return Err(format!(
                    "--time-budget: {b} (must be a positive number of seconds)"
                ));
            }
        }
        Ok(())
    }

    /// The rayon threads of each scenario's plan when `running` scenarios run at once:
    /// `--threads`, else the available cores divided by `running` (at least 1).
    pub fn threads_per_job(&self, running: usize) -> usize {
        self.threads
            .unwrap_or_else(|| (available_cores() / running.max(1)).max(1))
    }
}

/// The available parallelism (1 when unknown).
pub fn available_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
