//! The direct trajectory planner of thesis chapter 4.
//!
//! **First stage** (§4.1–§4.2): a trajectory is a sequence of adjacent configurations on the
//! discretised workspace, each reached from the previous one by a rest-to-rest cubic
//! (eq. 4.3–4.8) in its minimum time t_pk under the problem's limits ([`cubic`]); adjacent
//! configurations minimise eq. 4.2 ([`adjacency`]); the island GA of §4.2 ([`ga`]) minimises
//! eq. 4.15, `t = Σ t_pk`, over such sequences (ramification with backtracking, crossover
//! and mutation of the path GA, workspace extension when no sequence can be built).
//!
//! **Second stage** (§4.2): the clamped cubic spline through the GA's best configuration
//! sequence is timed by the GA time optimizer of §3.4 ([`crate::timing::optimize_timing`])
//! under the same limits and verified ([`crate::timing::timed_result`]: conservative collision
//! check of the spline motion itself, joint limits, every limit on a dense grid).
//!
//! The first stage's own trajectory — the rest-to-rest cubics, re-timed with a finer torque
//! check ([`cubic::MinTimeOptions::refine`]) — is a valid trajectory too: its geometric path
//! is the joint-space polyline, verified by the conservative motion check, and its limits are
//! verified on a dense grid ([`cubic::sequence_limit_checks`]). [`plan_trajectory`] returns
//! the better (shorter t_e) of the two verified results; when the spline through the
//! configurations collides, the cubic sequence is what remains.

pub mod adjacency;
pub mod cubic;
pub mod ga;

pub use adjacency::sqp;

pub use adjacency::{TrajectoryAdjacency, TrajectoryAdjacencyParams, TrajectoryScratch};
pub use cubic::{min_time, CubicScratch, CubicSequence, MinTimeOptions};
pub use ga::TrajectoryGaProblem;
pub use sqp::{sqp_adjacent, AdjacencySolver, SqpOptions, SqpOutcome, SqpStart, SqpStatus};

use crate::control::RunControl;
use crate::engine::{GaParams, Termination};
use crate::grid::WorkspaceParams;
use crate::method::Method;
use crate::path::{initial_grid, PathParams};
use crate::problem::PlanningProblem;
use crate::result::{path_lengths, verify_path, Metrics, PlanResult, METRIC_RESOLUTION};
use crate::timing::time_path;
use crate::timing::TimeOptimizerParams;
use pumaga_core::{Error, Result};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Parameters of the direct trajectory planner (`[planner.trajectory]`).
///
/// Chapter 4 of the thesis gives no parameter table of its own for the trajectory GA; the
/// defaults follow the path GA's (Table 3.9 regrouped into 4 islands × 24 so that two
/// threads share them evenly, stepping-stone migration of 6), with a stall test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrajectoryParams {
    /// The island GA of §4.2.
    pub ga: GaParams,
    /// Workspace discretisation and extension.
    pub workspace: WorkspaceParams,
    /// Adjacent configurations of §4.1.
    pub adjacency: TrajectoryAdjacencyParams,
    /// Weight of a non-goal-ward neighbour in the ramification (goal-ward ones weigh 1).
    pub other_direction_weight: f64,
    /// Grid points a creation may try (steps and backtracks) before it gives up.
    pub max_create_steps: usize,
    /// Probability that a mutation deletes an intermediate point instead of moving it.
    pub deletion_probability: f64,
    /// Sampling intervals per step when the returned cubic sequence is re-timed and
    /// verified (with golden-section refinement of the binding torques).
    pub verify_samples: usize,
    /// Run the second stage (clamped spline + time optimizer).
    pub spline: bool,
    /// Off-grid shortcuts of the GA's best under its own objective eq. 4.15 before the
    /// second stage: a chain of rest-to-rest steps is replaced by the direct one when that
    /// motion is collision-free and takes less time (fewer stops). Both the raw and the
    /// shortcut sequences are verified; the better result is returned.
    pub shortcut: bool,
    /// Largest joint displacement between consecutive spline knots, rad: longer steps of the
    /// sequence are split joint-linearly before the time optimizer (the spline through
    /// collinear knots stays on their line; more knots give the timing more freedom).
    pub knot_spacing: f64,
}

impl Default for TrajectoryParams {
    fn default() -> Self {
        TrajectoryParams {
            ga: GaParams {
                population_size: 24,
                islands: 4,
                migration_count: 6,
                max_generations: 150,
                stall_generations: Some(40),
                stall_tolerance: 1e-6,
                ..GaParams::default()
            },
            workspace: WorkspaceParams::default(),
            adjacency: TrajectoryAdjacencyParams::default(),
            other_direction_weight: 0.05,
            max_create_steps: 200,
            deletion_probability: 0.2,
            verify_samples: 64,
            spline: true,
            shortcut: true,
            knot_spacing: 0.25,
        }
    }
}

impl TrajectoryParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        self.ga.validate()?;
        self.adjacency.validate()?;
        if !(self.knot_spacing.is_finite() && self.knot_spacing > 0.0) {
            return Err(Error::invalid(
                "trajectory.knot_spacing",
                self.knot_spacing,
                "must be a positive number of radians",
            ));
        }
        if self.verify_samples == 0 {
            return Err(Error::invalid(
                "trajectory.verify_samples",
                0,
                "must be at least 1",
            ));
        }
        self.path_params().validate()
    }

    /// The ramification, crossover and mutation parameters in the path GA's form.
    fn path_params(&self) -> PathParams {
        PathParams {
            ga: self.ga,
            workspace: self.workspace,
            other_direction_weight: self.other_direction_weight,
            max_create_steps: self.max_create_steps,
            deletion_probability: self.deletion_probability,
            ..PathParams::default()
        }
    }
}

/// Everything [`plan_trajectory_detailed`] found.
#[derive(Debug, Clone, Default)]
pub struct TrajectoryReport {
    /// The returned result (the better verified of `cubic` and `spline`).
    pub result: PlanResult,
    /// The first stage's rest-to-rest cubic sequence, verified.
    pub cubic: Option<PlanResult>,
    /// The second stage's time-optimised spline, verified (or why it is missing).
    pub spline: Option<PlanResult>,
    /// Why the second stage produced nothing, when it did not.
    pub spline_error: Option<String>,
    /// Σ t_pk of the GA's best (eq. 4.15, GA sampling), seconds.
    pub ga_time: f64,
    /// Workspace extensions needed (0: the initial grid sufficed).
    pub extensions: usize,
    /// Grid dimensions of the successful GA run.
    pub grid_dims: [usize; 3],
    /// Adjacencies solved (cache size) in the successful run.
    pub adjacencies: usize,
    /// The GA's best configuration sequence (on the grid, before shortcuts).
    pub ga_sequence: Vec<Vec<f64>>,
}

/// Plans a minimum-time trajectory from C^i to C^f with the direct method of chapter 4
/// (see the module doc). `timing` parameterises the second stage.
///
/// Errors: invalid parameters. No trajectory within the extension budget gives an unsolved
/// [`PlanResult`] with the reason.
pub fn plan_trajectory(
    problem: &PlanningProblem,
    params: &TrajectoryParams,
    timing: &TimeOptimizerParams,
    control: &RunControl,
) -> Result<PlanResult> {
    plan_trajectory_detailed(problem, params, timing, control).map(|r| r.result)
}

/// [`plan_trajectory`] with both stages' results and the search statistics.
pub fn plan_trajectory_detailed(
    problem: &PlanningProblem,
    params: &TrajectoryParams,
    timing: &TimeOptimizerParams,
    control: &RunControl,
) -> Result<TrajectoryReport> {
    plan_trajectory_within(problem, params, timing, control, None)
}

/// [`plan_trajectory_detailed`]; with `creation_steps`, each island's creations take at most
/// that many ramification steps per extension, so that a grid that cannot serve the problem
/// gives up.
pub(crate) fn plan_trajectory_within(
    problem: &PlanningProblem,
    params: &TrajectoryParams,
    timing: &TimeOptimizerParams,
    control: &RunControl,
    creation_steps: Option<usize>,
) -> Result<TrajectoryReport> {
    let t0 = Instant::now();
    params.validate()?;
    let timing = timing.resolved()?;
    problem.check_configuration("start", &problem.start)?;
    problem.check_configuration("goal", &problem.goal)?;
    let base = PlanResult {
        method: Method::Trajectory,
        seed: control.seed,
        threads: rayon::current_num_threads(),
        ..PlanResult::default()
    };
    let mut report = TrajectoryReport::default();
    let mut grid = initial_grid(problem, &params.workspace)?;
    let pp = params.path_params();
    // (GA best configurations, GA history, cancelled).
    type Found = (Vec<Vec<f64>>, Vec<Vec<f64>>, bool);
    let mut found: Option<Found> = None;
    let mut last_reason = String::new();
    if grid.start_id() == grid.goal_id() {
        let adj = TrajectoryAdjacency::new(problem, grid.clone(), params.adjacency)?;
        let mut ws = adj.scratch();
        let free = adj
            .base()
            .motion_free(&mut adj.base().scratch(), &problem.start, &problem.goal);
        if free
            && adj
                .step_time(&mut ws, &problem.start, &problem.goal)
                .is_finite()
        {
            found = Some((
                vec![problem.start.clone(), problem.goal.clone()],
                Vec::new(),
                false,
            ));
        } else {
            last_reason =
                "start and goal share their tool point and the direct motion collides".into();
        }
    } else {
        for ext in 0..=params.workspace.max_extensions {
            if ext > 0 {
                if let Some(why) = crate::grid::extension_refused(control) {
                    last_reason = why;
                    break;
                }
                grid = grid.extended(
                    params.workspace.extension_cells.max(1),
                    params.workspace.max_points,
                )?;
            }
            let adj = TrajectoryAdjacency::new(problem, grid.clone(), params.adjacency)?;
            let tp = TrajectoryGaProblem {
                adj: &adj,
                params: pp,
                control: Some(control),
                creation_steps,
            };
            let ga = control.island_ga(&tp, params.ga, "trajectory", true);
            match ga.run() {
                Ok(r) if r.is_feasible() => {
                    report.ga_time = r.best_objective;
                    report.extensions = ext;
                    report.grid_dims = grid.dims();
                    report.adjacencies = adj.cache_len();
                    found = Some((
                        r.best.configs(),
                        r.history.clone(),
                        r.termination == Termination::Cancelled,
                    ));
                    break;
                }
                Ok(_) => last_reason = "the GA produced no feasible trajectory".into(),
                Err(Error::NoConvergence { .. }) if control.should_stop() => {
                    last_reason = control.stop_reason();
                    break;
                }
                Err(Error::NoConvergence { .. }) => {
                    last_reason = format!(
                        "no trajectory could be built on a grid of {:?} points (margin {:?})",
                        grid.dims(),
                        grid.margin()
                    )
                }
                Err(e) => return Err(e),
            }
            if control.cancelled() {
                break;
            }
        }
    }
    let Some((configs, history, interrupted)) = found else {
        let mut r = base;
        r.interrupted = control.cancelled();
        r.reason = Some(if control.should_stop() {
            control.stop_reason()
        } else {
            format!(
                "{last_reason} after {} extension(s) of the workspace",
                params.workspace.max_extensions
            )
        });
        r.metrics.t_c = t0.elapsed().as_secs_f64();
        report.result = r;
        return Ok(report);
    };
    let te = |r: &PlanResult| {
        if r.solved {
            r.metrics.t_e.unwrap_or(f64::INFINITY)
        } else {
            f64::INFINITY
        }
    };
    // First stage's own trajectory: the rest-to-rest cubics, re-timed and verified; and the
    // same after the off-grid shortcuts under eq. 4.15.
    report.ga_sequence = configs.clone();
    let adj = TrajectoryAdjacency::new(problem, grid.clone(), params.adjacency)?;
    let mut cubic = cubic_result(problem, &configs, params.verify_samples, control.seed)?;
    let short = if params.shortcut && !control.should_stop() {
        shortcut(&adj, &configs, control)
    } else {
        configs.clone()
    };
    if short != configs {
        let c = cubic_result(problem, &short, params.verify_samples, control.seed)?;
        if te(&c) < te(&cubic) {
            cubic = c;
        }
    }
    cubic.history = history.clone();
    cubic.interrupted = interrupted;
    // Second stage: the clamped spline through the configurations (the shortcut sequence
    // first; the raw GA sequence, which hugs a collision-free polyline more closely, if the
    // first spline fails verification), time-optimised and verified.
    let mut spline: Option<PlanResult> = None;
    if params.spline {
        let mut tries = vec![short.clone()];
        if short != configs {
            tries.push(configs.clone());
        }
        for (k, seq) in tries.into_iter().enumerate() {
            // The budget: the first spline is always timed (initial population, scaling and
            // verification at least); a second try only while time is left.
            if control.cancelled() || (k > 0 && control.expired()) {
                break;
            }
            let knots = densify(&seq, params.knot_spacing);
            // Timed with knot insertion where the spline leaves free space (`time_path`).
            match time_path(problem, &knots, &timing, control) {
                Ok(mut r) => {
                    r.method = Method::Trajectory;
                    r.history = history.clone();
                    r.interrupted |= interrupted;
                    let done = r.solved;
                    if spline.as_ref().is_none_or(|s| te(&r) < te(s)) {
                        spline = Some(r);
                    }
                    if done {
                        break;
                    }
                }
                Err(e) => report.spline_error = Some(e.to_string()),
            }
        }
    }
    let mut best = match &spline {
        Some(s) if s.solved && (!cubic.solved || te(s) <= te(&cubic)) => s.clone(),
        Some(s) if !cubic.solved => {
            let mut c = cubic.clone();
            c.reason = Some(format!(
                "the cubic sequence failed verification ({:?}) and so did the spline ({:?})",
                cubic.reason, s.reason
            ));
            c
        }
        _ => cubic.clone(),
    };
    best.metrics.t_c = t0.elapsed().as_secs_f64();
    report.result = best;
    report.cubic = Some(cubic);
    report.spline = spline;
    Ok(report)
}

/// Off-grid shortcuts under eq. 4.15: from each configuration, the farthest later one whose
/// direct rest-to-rest step is collision-free (conservative motion check) and faster than
/// the chain of steps it replaces. Stops when `control` says so (checked before each
/// configuration): the rest of the sequence is then kept as it is.
pub fn shortcut(
    adj: &TrajectoryAdjacency,
    configs: &[Vec<f64>],
    control: &RunControl,
) -> Vec<Vec<f64>> {
    let mut ws = adj.scratch();
    let mut mws = adj.base().scratch();
    let n = configs.len();
    let step: Vec<f64> = configs
        .windows(2)
        .map(|w| adj.step_time(&mut ws, &w[0], &w[1]))
        .collect();
    let mut out = vec![configs[0].clone()];
    let mut i = 0;
    while i + 1 < n {
        if control.should_stop() {
            out.extend_from_slice(&configs[i + 1..]);
            break;
        }
        let mut next = i + 1;
        let mut chain: f64 = step[i..].iter().sum();
        for j in (i + 2..n).rev() {
            let t = adj.step_time(&mut ws, &configs[i], &configs[j]);
            if t < chain && adj.base().motion_free(&mut mws, &configs[i], &configs[j]) {
                next = j;
                break;
            }
            chain -= step[j - 1];
        }
        out.push(configs[next].clone());
        i = next;
    }
    out
}

/// Splits every step of `configs` joint-linearly so that no joint moves more than
/// `spacing` between consecutive knots.
pub fn densify(configs: &[Vec<f64>], spacing: f64) -> Vec<Vec<f64>> {
    let mut out = vec![configs[0].clone()];
    for w in configs.windows(2) {
        let longest = w[0]
            .iter()
            .zip(&w[1])
            .map(|(a, b)| (b - a).abs())
            .fold(0.0, f64::max);
        let k = ((longest / spacing).ceil() as usize).max(1);
        for s in 1..k {
            let u = s as f64 / k as f64;
            out.push(
                w[0].iter()
                    .zip(&w[1])
                    .map(|(a, b)| a + u * (b - a))
                    .collect(),
            );
        }
        out.push(w[1].clone());
    }
    out
}

/// The verified [`PlanResult`] of the rest-to-rest cubic sequence through `configs`: each
/// step's t_pk computed with `samples` intervals and golden-section refinement
/// ([`min_time`]), then [`verify_cubic_sequence`].
pub fn cubic_result(
    problem: &PlanningProblem,
    configs: &[Vec<f64>],
    samples: usize,
    seed: u64,
) -> Result<PlanResult> {
    let t0 = Instant::now();
    let model = &problem.model;
    let mut ws = CubicScratch::new(model);
    let opts = MinTimeOptions {
        samples,
        refine: true,
    };
    let durations: Vec<f64> = configs
        .windows(2)
        .map(|w| min_time(model, &problem.limits, &mut ws, &w[0], &w[1], &opts))
        .collect();
    let mut r = if let Some(k) = durations.iter().position(|t| !t.is_finite()) {
        let (v, min_c) = verify_path(problem, configs)?;
        let mut r = untimed(problem, configs, seed);
        r.verification = v;
        r.metrics.min_clearance = min_c;
        r.reason = Some(format!(
            "step {k} of the cubic sequence has no dynamically feasible duration"
        ));
        r
    } else {
        verify_cubic_sequence(
            problem,
            &CubicSequence::new(configs, &durations)?,
            samples,
            seed,
        )?
    };
    r.metrics.t_c = t0.elapsed().as_secs_f64();
    Ok(r)
}

fn untimed(problem: &PlanningProblem, configs: &[Vec<f64>], seed: u64) -> PlanResult {
    let (d_s, d_e) = path_lengths(&problem.model, configs, METRIC_RESOLUTION);
    PlanResult {
        method: Method::Trajectory,
        seed,
        threads: rayon::current_num_threads(),
        q: configs.to_vec(),
        interpolation: Some(crate::result::Interpolation::RestToRestCubic),
        metrics: Metrics {
            d_s,
            d_e,
            n_configs: configs.len(),
            ..Metrics::default()
        },
        ..PlanResult::default()
    }
}

/// Verifies a rest-to-rest cubic sequence against `problem`: the conservative motion check
/// of the joint-space polyline through its knots (the cubics' geometric path), joint limits,
/// exact endpoints, and every limit ([`cubic::sequence_limit_checks`] on the steps sampled at
/// `samples` intervals, both ends of each step included). Returns the timed [`PlanResult`]
/// (`interpolation = "rest_to_rest_cubic"`, `t` = knot times), `solved` when every check
/// passed.
pub fn verify_cubic_sequence(
    problem: &PlanningProblem,
    seq: &CubicSequence,
    samples: usize,
    seed: u64,
) -> Result<PlanResult> {
    let t0 = Instant::now();
    let model = &problem.model;
    let configs = seq.knots();
    let (mut v, min_c) = verify_path(problem, configs)?;
    let s = seq.samples(model, samples)?;
    let checks = cubic::sequence_limit_checks(seq, &problem.limits, &s);
    v.limits = checks.iter().map(|(n, ok, _)| (n.clone(), *ok)).collect();
    let mut r = untimed(problem, configs, seed);
    r.metrics.min_clearance = min_c;
    r.metrics.t_e = Some(seq.duration());
    r.metrics.peak_torque_ratio = problem
        .limits
        .torque
        .as_ref()
        .and_then(|l| s.peak_torque_ratio(l));
    r.t = Some(seq.knot_times().to_vec());
    r.solved = v.passed();
    if !r.solved {
        r.reason = Some(format!("verification failed: {}", v.failures()));
    }
    r.verification = v;
    r.metrics.t_c = t0.elapsed().as_secs_f64();
    Ok(r)
}
