//! The direct trajectory planner of thesis chapter 4 (issue #5).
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
//! under the same limits and verified ([`crate::timed::timed_result`]: conservative collision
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

pub use adjacency::{TrajWorkspace, TrajectoryAdjacency, TrajectoryAdjacencyParams};
pub use cubic::{min_time, CubicSequence, CubicWorkspace, MinTimeOptions};
pub use ga::TrajectoryProblem;

use crate::engine::{GaParams, Termination};
use crate::path::{initial_grid, PathParams, RunControl};
use crate::problem::PlanningProblem;
use crate::result::{path_lengths, verify_path, Metrics, PlanResult, METRIC_RESOLUTION};
use crate::timed::timed_result;
use crate::timing::{optimize_timing, TimeOptimizerParams};
use crate::workspace::WorkspaceParams;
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
        }
    }
}

impl TrajectoryParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        self.ga.validate()?;
        self.adjacency.validate()?;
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
    let t0 = Instant::now();
    params.validate()?;
    let timing = timing.resolved()?;
    problem.check_configuration("start", &problem.start)?;
    problem.check_configuration("goal", &problem.goal)?;
    let base = PlanResult {
        method: "trajectory".into(),
        seed: control.seed,
        threads: rayon::current_num_threads(),
        ..PlanResult::default()
    };
    let mut report = TrajectoryReport::default();
    let mut grid = initial_grid(problem, &params.workspace)?;
    let pp = params.path_params();
    let mut found: Option<(Vec<Vec<f64>>, Vec<Vec<f64>>, bool)> = None;
    let mut last_reason = String::new();
    if grid.start_id() == grid.goal_id() {
        let adj = TrajectoryAdjacency::new(problem, grid.clone(), params.adjacency)?;
        let mut ws = adj.workspace();
        let free =
            adj.base()
                .motion_free(&mut adj.base().workspace(), &problem.start, &problem.goal);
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
                grid = grid.extended(
                    params.workspace.extension_cells.max(1),
                    params.workspace.max_points,
                )?;
            }
            let adj = TrajectoryAdjacency::new(problem, grid.clone(), params.adjacency)?;
            let tp = TrajectoryProblem {
                adj: &adj,
                params: pp,
            };
            match control.island_ga(&tp, params.ga, t0).run() {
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
        r.reason = Some(format!(
            "{last_reason} after {} extension(s) of the workspace",
            params.workspace.max_extensions
        ));
        r.metrics.t_c = t0.elapsed().as_secs_f64();
        report.result = r;
        return Ok(report);
    };
    // First stage's own trajectory: the rest-to-rest cubics, re-timed and verified.
    let mut cubic = cubic_result(problem, &configs, params.verify_samples, control.seed)?;
    cubic.history = history.clone();
    cubic.interrupted = interrupted;
    // Second stage: the clamped spline through the configurations, time-optimised.
    let spline = if params.spline && !control.cancelled() {
        match optimize_timing(
            &configs,
            Some(&problem.model),
            &problem.limits,
            &timing,
            control.seed,
            control.cancel.clone(),
        ) {
            Ok(t) => {
                let mut r = timed_result(problem, "trajectory", &configs, &t, control.seed)?;
                r.history = history.clone();
                r.interrupted |= interrupted;
                Some(r)
            }
            Err(e) => {
                report.spline_error = Some(e.to_string());
                None
            }
        }
    } else {
        None
    };
    let te = |r: &PlanResult| r.metrics.t_e.unwrap_or(f64::INFINITY);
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

/// The verified [`PlanResult`] of the rest-to-rest cubic sequence through `configs`: each
/// step's t_pk computed with `samples` intervals and golden-section refinement, the motion
/// checked on the joint-space polyline (the cubics' geometric path), every limit checked on
/// the steps sampled at `samples` intervals. `interpolation = "rest_to_rest_cubic"`.
pub fn cubic_result(
    problem: &PlanningProblem,
    configs: &[Vec<f64>],
    samples: usize,
    seed: u64,
) -> Result<PlanResult> {
    let t0 = Instant::now();
    let model = &problem.model;
    let mut ws = CubicWorkspace::new(model);
    let opts = MinTimeOptions {
        samples,
        refine: true,
    };
    let durations: Vec<f64> = configs
        .windows(2)
        .map(|w| min_time(model, &problem.limits, &mut ws, &w[0], &w[1], &opts))
        .collect();
    let (mut v, min_c) = verify_path(problem, configs)?;
    let (d_s, d_e) = path_lengths(model, configs, METRIC_RESOLUTION);
    let mut r = PlanResult {
        method: "trajectory".into(),
        seed,
        threads: rayon::current_num_threads(),
        q: configs.to_vec(),
        interpolation: Some("rest_to_rest_cubic".into()),
        ..PlanResult::default()
    };
    r.metrics = Metrics {
        d_s,
        d_e,
        min_clearance: min_c,
        n_configs: configs.len(),
        ..Metrics::default()
    };
    if let Some(k) = durations.iter().position(|t| !t.is_finite()) {
        r.verification = v;
        r.reason = Some(format!(
            "step {k} of the cubic sequence has no dynamically feasible duration"
        ));
        r.metrics.t_c = t0.elapsed().as_secs_f64();
        return Ok(r);
    }
    let seq = CubicSequence::new(configs, &durations)?;
    let s = seq.samples(model, samples)?;
    let checks = cubic::sequence_limit_checks(&seq, &problem.limits, &s);
    v.limits = checks.iter().map(|(n, ok, _)| (n.clone(), *ok)).collect();
    r.metrics.t_e = Some(seq.duration());
    r.metrics.peak_torque_ratio = problem
        .limits
        .torque
        .as_ref()
        .and_then(|l| s.peak_torque_ratio(l));
    r.t = Some(seq.knot_times().to_vec());
    r.solved = v.passed();
    if !r.solved {
        r.reason = Some(format!("verification failed: {v:?}"));
    }
    r.verification = v;
    r.metrics.t_c = t0.elapsed().as_secs_f64();
    Ok(r)
}
