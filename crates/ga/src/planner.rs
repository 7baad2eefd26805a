//! One entry point for every planning method (OMPL style: a [`PlanningProblem`] apart from
//! the planner and its termination condition; every method returns the same [`PlanResult`]).
//! The `plan` binary and the Python module both dispatch through [`plan`].

use crate::control::RunControl;
use crate::indirect::{plan_indirect, time_planned_path};
use crate::path::{front_end, plan_path};
use crate::problem::PlanningProblem;
use crate::result::PlanResult;
use crate::sampling::{uniform_times, Motion, Samples};
use crate::search::{plan_search, SearchKind};
use crate::timing::time_path;
use crate::trajectory::plan_trajectory_within;
use pumaga_core::{Model, Result};
use std::time::Instant;

pub use crate::method::Method;

/// Parameters of every planning method, from a scenario's `[planner]` table: `[planner.path]`
/// ([`crate::path::PathParams`]), `[planner.timing]`
/// ([`crate::timing::TimeOptimizerParams`]), `[planner.trajectory]`
/// ([`crate::trajectory::TrajectoryParams`]) and `[planner.search]`
/// ([`crate::search::SearchParams`]; the graph searches also use `[planner.path]`'s
/// `workspace` and `adjacency`); each method reads the sections it uses, the rest keep their
/// defaults.
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    pub path: crate::path::PathParams,
    pub timing: crate::timing::TimeOptimizerParams,
    pub trajectory: crate::trajectory::TrajectoryParams,
    pub search: crate::search::SearchParams,
    pub rrt: crate::rrt::RrtParams,
}

/// Plans `problem` with `method`. `knots` is the configuration sequence the `timing` method
/// times (default: start and goal). `control`'s deadline is one wall-clock deadline for the
/// whole plan, honoured by every phase ([`RunControl::with_time_budget`]); the verification
/// of the returned result may run after it. Obstacles the robot cannot reach are left out
/// ([`PlanningProblem::reachable`]). With a clearance margin the padded problem is planned
/// ([`PlanningProblem::padded`]) and `min_clearance` is that of the padded robot plus the
/// margin (the obstacle clearance exactly, a lower bound of the self-clearance).
pub fn plan(
    problem: &PlanningProblem,
    method: Method,
    params: &PlannerParams,
    knots: Option<&[Vec<f64>]>,
    control: &RunControl,
) -> Result<PlanResult> {
    let padded = problem.padded()?;
    let problem = padded.as_ref().unwrap_or(problem);
    let reachable = problem.reachable();
    let problem = reachable.as_ref().unwrap_or(problem);
    let mut r = match method {
        Method::Path => plan_path(problem, &params.path, control),
        Method::Indirect => plan_indirect(problem, &params.path, &params.timing, control),
        Method::Trajectory => trajectory_with_front_end(problem, params, control),
        Method::Timing => {
            let default = [problem.start.clone(), problem.goal.clone()];
            let knots = knots.unwrap_or(&default);
            time_path(problem, knots, &params.timing, control)
        }
        Method::RrtConnect => crate::rrt::plan_rrt_connect(problem, &params.rrt, control),
        Method::AStar | Method::UniformCost | Method::Greedy => {
            let kind = match method {
                Method::AStar => SearchKind::AStar,
                Method::UniformCost => SearchKind::UniformCost,
                _ => SearchKind::Greedy,
            };
            plan_search(
                problem,
                kind,
                &params.search,
                &params.path.workspace,
                &params.path.adjacency,
                control,
            )
        }
    }?;
    if let Some(c) = problem.limits.clearance.filter(|c| *c > 0.0) {
        r.metrics.min_clearance += c;
    }
    Ok(r)
}

/// The direct method of chapter 4 behind the joint-space front end of the path planner
/// ([`PathParams::front_end`](crate::path::PathParams)): when the front end finds a path,
/// the trajectory GA gets [`PathParams::grid_creation_steps`](crate::path::PathParams) to
/// create its population on the grid. The front end's paths are timed as the indirect method
/// times its paths (first, so that the direct GA gets what is left of the time budget), and
/// that motion is returned (the result then says `indirect`) when the direct GA found none or
/// a slower one. With [`PathParams::grid`](crate::path::PathParams) (the thesis' methods) the
/// direct GA's trajectory is returned whenever it finds one, and the paths are timed only
/// when it does not.
fn trajectory_with_front_end(
    problem: &PlanningProblem,
    params: &PlannerParams,
    control: &RunControl,
) -> Result<PlanResult> {
    let t0 = Instant::now();
    let direct = |creation_steps| {
        plan_trajectory_within(
            problem,
            &params.trajectory,
            &params.timing,
            control,
            creation_steps,
        )
        .map(|r| r.result)
    };
    if !params.path.front_end {
        return direct(None);
    }
    problem.check_configuration("start", &problem.start)?;
    problem.check_configuration("goal", &problem.goal)?;
    let base = PlanResult {
        method: Method::Path,
        seed: control.seed,
        threads: rayon::current_num_threads(),
        ..PlanResult::default()
    };
    let Some(front) =
        front_end(problem, &params.path, control, base, t0, false)?.filter(|f| f.result.solved)
    else {
        return direct(None);
    };
    let steps = crate::path::creation_steps(&params.path, &problem.model, true);
    if params.path.grid {
        // The thesis' methods: the direct GA's trajectory whenever it finds one.
        if !control.should_stop() {
            let r = direct(Some(steps))?;
            if r.interrupted || r.solved {
                return Ok(r);
            }
        }
        return time_planned_path(problem, front.result, None, &params.timing, control, t0);
    }
    // The front end's paths are timed first, so that a deadline that cuts the direct GA
    // short still leaves the faster of the two motions to return.
    let indirect = time_planned_path(
        problem,
        front.result,
        front.shortest_seed,
        &params.timing,
        control,
        t0,
    )?;
    if control.should_stop() {
        return Ok(indirect);
    }
    let d = direct(Some(steps))?;
    let mut best = if d.solved && !(indirect.solved && indirect.metrics.t_e < d.metrics.t_e) {
        d
    } else {
        PlanResult {
            interrupted: indirect.interrupted || d.interrupted,
            ..indirect
        }
    };
    best.metrics.t_c = t0.elapsed().as_secs_f64();
    Ok(best)
}

/// Samples a timed result at `n ≥ 2` equally spaced times (t, q, q̇, q̈, τ, power); `None`
/// for an untimed result or one without a returned trajectory. The trajectory is rebuilt by
/// [`Motion::of_result`]: from the knots `q`, knot times `t` and end conditions `ends`, or
/// from `q` and the `topp` profile of a TOPP result.
pub fn sample_result(model: &Model, result: &PlanResult, n: usize) -> Result<Option<Samples>> {
    let Some(mut motion) = Motion::of_result(result, None)? else {
        return Ok(None);
    };
    let times = uniform_times(motion.duration(), n);
    motion.samples(Some(model), &times).map(Some)
}
