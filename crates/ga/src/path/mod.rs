//! The GA path planner of thesis §3.2.
//!
//! A chromosome is a variable-length sequence of grid points ([`crate::grid::Grid`]) and
//! their adjacent configurations ([`crate::grid::adjacency`]) from C^i to C^f (Figure 3.4).
//!
//! - **Creation**: random ramification without repetition from the start grid point: the next
//!   grid point is drawn among the unvisited neighbours, the thesis' seven goal-ward directions
//!   (X, Y, Z, XY, XZ, YZ, XYZ) with weight 1 and the other neighbours with weight
//!   [`PathParams::other_direction_weight`] (so that detours around obstacles exist), until a
//!   neighbour with an adjacent configuration is found; a dead end is backtracked (the grid
//!   point is marked dead for this creation).
//! - **Objective** eq. 3.6: the summed chord lengths of the significant points between
//!   consecutive configurations (cheap; steps are one increment long). The reported d_s is
//!   measured on the resampled path ([`crate::result::path_lengths`]).
//! - **Crossover** at intersection configurations (eq. 3.7–3.12): pairs (C^i_Dad, C^j_Mom)
//!   where Mom's grid point j equals or neighbours Dad's grid point i; the child is Dad up to i
//!   followed by Mom from j (or j + 1 for a common grid point), Mom's configurations being
//!   re-solved from the junction until they coincide with Mom's again. The two children are
//!   built independently (Dad∩Mom and Mom∩Dad differ), so there may be one, two or none
//!   (crossover cancelled).
//! - **Mutation** §3.2.1 (Figure 3.6): one intermediate grid point is moved so that the path
//!   stays incremental and quantum (every coordinate stays within one increment of the
//!   previous and next grid points); its configuration and the following ones are re-solved.
//!   With [`PathParams::deletion_probability`] the intermediate point is instead removed when
//!   its neighbours are themselves neighbours.
//! - Islands with stepping-stone migration ([`crate::engine::IslandGa`]).
//!
//! After the GA, the best path is optionally refined off the grid (shortcuts between
//! configurations and a joint-space relaxation, every change accepted only if the motion check
//! passes and the measured length decreases), then verified with [`crate::result::verify_path`].
//! When no path can be built the grid is extended ([`crate::grid::Grid::extended`]) and
//! the GA starts again, up to `workspace.max_extensions` times.

mod genome;
pub mod joint;
mod operators;
mod refine;
mod relax;

pub use genome::{chord_length, PathGenome, PathScratch};
pub use operators::PathGaProblem;
pub(crate) use operators::{GridOps, StepSolver};
pub use refine::{refine_path, MotionChecker, SearchChecks};

use crate::control::RunControl;
use crate::engine::{GaParams, Termination};
use crate::grid::{increment_for, Adjacency, AdjacencyParams, Grid, WorkspaceParams};
use crate::method::Method;
use crate::problem::PlanningProblem;
use crate::result::{verified_path_result, PlanResult};
use joint::JointPath;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Point3;
use pumaga_core::{Error, Result};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Parameters of the path planner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathParams {
    /// The island GA (Table 3.9 values except 4 islands × 24 individuals, stall 60).
    pub ga: GaParams,
    /// Workspace discretisation.
    pub workspace: WorkspaceParams,
    /// Adjacent configurations.
    pub adjacency: AdjacencyParams,
    /// Weight of a non-goal-ward neighbour in the ramification (goal-ward ones weigh 1).
    pub other_direction_weight: f64,
    /// Grid points a creation may try (steps and backtracks) before it gives up.
    pub max_create_steps: usize,
    /// Probability that a mutation deletes an intermediate point instead of moving it.
    pub deletion_probability: f64,
    /// Refine the best path off the grid before verification.
    pub refine: bool,
    /// Sweeps of the joint-space relaxation of the refinement.
    pub refine_sweeps: usize,
    /// Run the joint-space front end ([`joint`]: RRT-Connect seeds, joint-space GA, then the
    /// off-grid refinement); false: the thesis' grid GA alone.
    pub front_end: bool,
    /// After the front end, also run the grid GA of §3.2 (the thesis' method) and return the
    /// shorter verified path of the two: shorter paths on problems the grid serves, at the
    /// cost of its creations and generations (seconds rather than tens of milliseconds).
    /// The thesis' methods throughout: `indirect` then times the path alone (not also the
    /// front end's shortest path in joint space), and `trajectory` returns the direct GA's
    /// motion whenever it finds one.
    pub grid: bool,
    /// The front end's parameters.
    pub joint: joint::JointParams,
    /// Ramification steps (moves to an adjacent grid point) each island of the grid GA may
    /// take to create its initial population, per workspace extension, once the front end
    /// has found a path: a grid that cannot serve the problem then gives up quickly. A count,
    /// not a time, so that the same seed gives the same result on any machine; the plan's
    /// time budget bounds the rest. `None`: [`default_creation_steps`] of the robot.
    pub grid_creation_steps: Option<usize>,
}

impl Default for PathParams {
    fn default() -> Self {
        PathParams {
            // Four islands of 24 (96 individuals, the thesis' 3 × 30 = 90 regrouped) so that
            // two threads share the islands evenly.
            ga: GaParams {
                population_size: 24,
                islands: 4,
                migration_count: 6,
                stall_generations: Some(60),
                stall_tolerance: 1e-6,
                ..GaParams::default()
            },
            workspace: WorkspaceParams::default(),
            adjacency: AdjacencyParams::default(),
            other_direction_weight: 0.05,
            max_create_steps: 200,
            deletion_probability: 0.2,
            refine: true,
            refine_sweeps: 300,
            front_end: true,
            grid: false,
            joint: joint::JointParams::default(),
            grid_creation_steps: None,
        }
    }
}

impl PathParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        self.ga.validate()?;
        self.workspace.validate()?;
        self.adjacency.validate()?;
        if !(self.other_direction_weight >= 0.0 && self.other_direction_weight.is_finite()) {
            return Err(Error::invalid(
                "other_direction_weight",
                self.other_direction_weight,
                "must be a finite number ≥ 0",
            ));
        }
        if !(0.0..=1.0).contains(&self.deletion_probability) {
            return Err(Error::invalid(
                "deletion_probability",
                self.deletion_probability,
                "must be a probability",
            ));
        }
        if self.max_create_steps == 0 {
            return Err(Error::invalid("max_create_steps", 0, "must be positive"));
        }
        if self.grid_creation_steps == Some(0) {
            return Err(Error::invalid(
                "grid_creation_steps",
                0,
                "must be at least 1",
            ));
        }
        self.joint.validate().map_err(|e| e.prefixed("joint."))
    }
}

/// Tool point of `q`.
pub(crate) fn tool_point(problem: &PlanningProblem, q: &[f64]) -> Result<Point3<f64>> {
    let mut d = Data::new(&problem.model);
    kinematics::forward(&problem.model, &mut d, q)?;
    Ok(Point3::from(d.tool.translation.vector))
}

/// The grid of §2.4.1 between the start and goal tool points (before any extension).
pub fn initial_grid(problem: &PlanningProblem, ws: &WorkspaceParams) -> Result<Grid> {
    let p_start = tool_point(problem, &problem.start)?;
    let p_goal = tool_point(problem, &problem.goal)?;
    let d = ws
        .increment
        .unwrap_or_else(|| increment_for(&problem.model, &problem.scene, ws.increment_factor));
    Grid::new(p_start, p_goal, d, ws.margin, ws.max_points)
}

/// Plans a collision-free path from C^i to C^f with the GA of §3.2 (see the module doc).
///
/// Errors: invalid parameters. A problem without a path within the extension budget gives an
/// unsolved [`PlanResult`] with the reason; a cancelled run returns the best path so far
/// (verified), flagged `interrupted`.
pub fn plan_path(
    problem: &PlanningProblem,
    params: &PathParams,
    control: &RunControl,
) -> Result<PlanResult> {
    plan_path_and_seed(problem, params, control).map(|(r, _)| r)
}

/// [`plan_path`], with the front end's shortest path in joint space ([`FrontEnd`]).
pub(crate) fn plan_path_and_seed(
    problem: &PlanningProblem,
    params: &PathParams,
    control: &RunControl,
) -> Result<(PlanResult, Option<JointPath>)> {
    let t0 = Instant::now();
    // The whole run on a worker of the current rayon pool: its parallel loops (islands,
    // relaxation sweeps) are then forked from a worker, not handed over from the calling
    // thread and back each time (with one thread nothing is handed over at all).
    rayon::scope(|_| plan_path_inner(problem, params, control, t0))
}

fn plan_path_inner(
    problem: &PlanningProblem,
    params: &PathParams,
    control: &RunControl,
    t0: Instant,
) -> Result<(PlanResult, Option<JointPath>)> {
    params.validate()?;
    problem.check_configuration("start", &problem.start)?;
    problem.check_configuration("goal", &problem.goal)?;
    let result = PlanResult {
        method: Method::Path,
        seed: control.seed,
        threads: rayon::current_num_threads(),
        ..PlanResult::default()
    };
    let front = if params.front_end {
        front_end(problem, params, control, result.clone(), t0, !params.grid)?
    } else {
        None
    };
    let Some(FrontEnd {
        result: front,
        shortest_seed,
    }) = front.filter(|f| f.result.solved || f.result.interrupted)
    else {
        return Ok((plan_grid(problem, params, control, None, result, t0)?, None));
    };
    if !params.grid || front.interrupted || control.should_stop() {
        return Ok((front, shortest_seed));
    }
    let steps = creation_steps(params, &problem.model, false);
    let grid = plan_grid(problem, params, control, Some(steps), result, t0)?;
    // A stop during the grid GA interrupts the plan, whichever path is returned.
    let interrupted = grid.interrupted || control.cancelled();
    let mut best = if grid.solved && grid.metrics.d_s <= front.metrics.d_s {
        grid
    } else {
        front.clone()
    };
    best.interrupted |= interrupted;
    best.metrics.t_first = front.metrics.t_first;
    best.metrics.t_c = t0.elapsed().as_secs_f64();
    Ok((best, shortest_seed))
}

/// The grid GA's creation steps per island when the front end has a path and
/// [`PathParams::grid_creation_steps`] is not set. With the closed-form IK: 10000 for the
/// path GA (more than the thesis examples' creations take; a step costs microseconds) and
/// 4000 for the direct trajectory GA (`direct`; each of its steps also solves the §4.1 step
/// problem, several times the cost). With the numerical IK: 200 (a step solves several
/// adjacencies iteratively, about 100 times the cost: a 7-joint arm would spend half a minute
/// on 4000).
pub fn default_creation_steps(model: &pumaga_core::Model, direct: bool) -> usize {
    match (pumaga_core::ik::PumaIk::new(model).is_ok(), direct) {
        (true, false) => 10000,
        (true, true) => 4000,
        (false, _) => 200,
    }
}

/// [`PathParams::grid_creation_steps`], or its default for `model` (`direct`: for the direct
/// trajectory GA).
pub(crate) fn creation_steps(
    params: &PathParams,
    model: &pumaga_core::Model,
    direct: bool,
) -> usize {
    params
        .grid_creation_steps
        .unwrap_or_else(|| default_creation_steps(model, direct))
}

/// The joint-space front end: the GA of [`joint`] on RRT-Connect seeds, its best path
/// refined off the grid ([`PathParams::refine`]; kept only if it stays verified) and
/// verified; `None` when it found no path. `report`: its GA reports progress (when no GA
/// phase follows).
pub(crate) fn front_end(
    problem: &PlanningProblem,
    params: &PathParams,
    control: &RunControl,
    mut result: PlanResult,
    t0: Instant,
    report: bool,
) -> Result<Option<FrontEnd>> {
    let checker = problem.validity_checker()?;
    // A stream of its own: the grid GA's draws stay those of the seed.
    let seed = control.seed ^ 0x6A09_E667_F3BC_C908;
    let Some(out) = joint::plan_joint(problem, &checker, &params.joint, control, seed, t0, report)?
    else {
        return Ok(None);
    };
    result.history = out.history;
    result.interrupted = out.interrupted;
    let mut r = None;
    if params.refine && !result.interrupted {
        // The refinement's motion checks are the search checks.
        let checks = refine::SearchChecks {
            problem,
            checker: &checker,
        };
        let mut path = out.path.clone();
        refine_path(&checks, &mut path, params.refine_sweeps, control);
        r = Some(verified_path_result(problem, result.clone(), path, t0)?).filter(|r| r.solved);
    }
    let mut r = match r {
        Some(r) => r,
        None => verified_path_result(problem, result, out.path, t0)?,
    };
    r.metrics.t_first = out.t_first;
    Ok(Some(FrontEnd {
        result: r,
        shortest_seed: out.shortest_seed,
    }))
}

/// What the joint-space front end found: its verified (refined) path, and its shortest path
/// in joint space, another candidate for a minimum-time timing.
pub(crate) struct FrontEnd {
    pub result: PlanResult,
    pub shortest_seed: Option<JointPath>,
}

/// The grid GA of §3.2 with its workspace extensions, the best path refined and verified;
/// with `creation_steps`, each island's creations take at most that many ramification steps
/// per extension.
fn plan_grid(
    problem: &PlanningProblem,
    params: &PathParams,
    control: &RunControl,
    creation_steps: Option<usize>,
    mut result: PlanResult,
    t0: Instant,
) -> Result<PlanResult> {
    let mut grid = initial_grid(problem, &params.workspace)?;
    let finish = |result: PlanResult, configs: Vec<Vec<f64>>| {
        verified_path_result(problem, result, configs, t0)
    };
    if grid.start_id() == grid.goal_id() {
        // Start and goal tool points coincide: the direct motion, if free.
        let adj = Adjacency::new(problem, grid, params.adjacency)?;
        let mut ws = adj.scratch();
        if adj.motion_free(&mut ws, &problem.start, &problem.goal) {
            return finish(result, vec![problem.start.clone(), problem.goal.clone()]);
        }
        result.reason =
            Some("start and goal share their tool point and the direct motion collides".into());
        result.metrics.t_c = t0.elapsed().as_secs_f64();
        return Ok(result);
    }
    let mut last_reason = String::new();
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
        let adj = Adjacency::new(problem, grid.clone(), params.adjacency)?;
        let pp = PathGaProblem {
            adj: &adj,
            params: *params,
            control: Some(control),
            creation_steps,
        };
        let ga = control.island_ga(&pp, params.ga, "path", true);
        match ga.run() {
            Ok(r) if r.is_feasible() => {
                result.history = r.history.clone();
                result.interrupted = r.termination == Termination::Cancelled;
                let mut configs = r.best.configs();
                let before = configs.clone();
                if params.refine && !result.interrupted {
                    refine_path(&adj, &mut configs, params.refine_sweeps, control);
                }
                let out = finish(result.clone(), configs)?;
                if out.solved || !params.refine {
                    return Ok(out);
                }
                // Refinement must never cost a verified path.
                return finish(result, before);
            }
            Ok(_) => {
                last_reason = "the GA produced no feasible path".into();
            }
            Err(Error::NoConvergence { .. }) if control.should_stop() => {
                last_reason = control.stop_reason();
                break;
            }
            Err(Error::NoConvergence { .. }) => {
                last_reason = format!(
                    "no path could be built on a grid of {:?} points (margin {:?})",
                    grid.dims(),
                    grid.margin()
                );
            }
            Err(e) => return Err(e),
        }
        if control.cancelled() {
            result.interrupted = true;
            break;
        }
    }
    result.interrupted |= control.cancelled();
    result.reason = Some(if control.should_stop() {
        control.stop_reason()
    } else {
        format!(
            "{last_reason} after {} extension(s) of the workspace",
            params.workspace.max_extensions
        )
    });
    result.metrics.t_c = t0.elapsed().as_secs_f64();
    Ok(result)
}
