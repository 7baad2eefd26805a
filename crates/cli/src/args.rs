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
the previous run's files are removed first and result.json is written last."
)]
pub struct PlanArgs {
    /// Scenario file (TOML, see scenarios/README.md).
    pub scenario: PathBuf,
    /// Planning method; default: the scenario's `method`.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(
        Method::ALL.iter().map(|m| m.name())))]
    pub method: Option<String>,
    /// Seed of every random stream; default: the scenario's `seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (rayon), at most 4 × the available cores; default: all cores. The
    /// result does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Wall-clock budget of the whole plan, seconds: every phase stops at it and the best
    /// verified result so far is returned (results then depend on machine speed).
    #[arg(long)]
    pub time_budget: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Print result.json on standard output.
    #[arg(long)]
    pub json: bool,
}

impl PlanArgs {
    /// The checks clap cannot make, done before anything is opened: `--threads` at least 1
    /// and at most [`THREADS_PER_CORE`] × the available parallelism (an error, not clamped),
    /// `--time-budget` a positive finite number of seconds. The message names the option and
    /// the value.
    pub fn check(&self) -> Result<(), String> {
        if let Some(n) = self.threads {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let cap = THREADS_PER_CORE * cores;
            if n == 0 {
                return Err("--threads: 0 (must be at least 1)".into());
            }
            if n > cap {
                return Err(format!(
                    "--threads: {n} (at most {THREADS_PER_CORE} × the {cores} available cores = {cap})"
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
}
