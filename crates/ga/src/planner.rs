//! One entry point for every planning method (OMPL style: a [`PlanningProblem`] apart from
//! the planner and its termination condition; every method returns the same [`PlanResult`]).
//! The `plan` binary and the Python module both dispatch through [`plan`].

use crate::control::RunControl;
use crate::indirect::plan_indirect;
use crate::path::plan_path;
use crate::problem::PlanningProblem;
use crate::result::PlanResult;
use crate::sampling::Samples;
pub use crate::scenario::PlannerParams;
use crate::search::{plan_search, SearchKind};
use crate::timing::time_path;
use crate::timing::ClampedSpline;
use crate::trajectory::{plan_trajectory, CubicSequence};
use pumaga_core::{Error, Model, Result};
use std::fmt;
use std::str::FromStr;

/// A planning method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Shortest collision-free path by the path GA (§3.2); untimed.
    Path,
    /// Path GA, then the spline GA time optimizer over its configurations (§3.3).
    Indirect,
    /// Times a given configuration sequence (the problem's knots) with the time optimizer (§3.4).
    Timing,
    /// The direct method of chapter 4: the trajectory GA over rest-to-rest cubics between
    /// adjacent configurations (§4.1–4.2), then the spline time optimizer over its
    /// configurations.
    Trajectory,
    /// A* over the lattice of adjacent configurations (Rubio et al.; [`crate::search`]).
    AStar,
    /// Uniform cost search over the same lattice.
    UniformCost,
    /// Greedy best-first search over the same lattice.
    Greedy,
}

impl Method {
    /// Every method this build offers, in the order the CLI lists them.
    pub const ALL: &'static [Method] = &[
        Method::Path,
        Method::Indirect,
        Method::Timing,
        Method::Trajectory,
        Method::AStar,
        Method::UniformCost,
        Method::Greedy,
    ];

    /// The name used in scenarios, on the command line and in `result.json`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Path => "path",
            Method::Indirect => "indirect",
            Method::Timing => "timing",
            Method::Trajectory => "trajectory",
            Method::AStar => "astar",
            Method::UniformCost => "uniform_cost",
            Method::Greedy => "greedy",
        }
    }

    /// The names of [`Method::ALL`], comma separated (for error messages).
    pub fn available() -> String {
        Method::ALL
            .iter()
            .map(|m| m.name())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Parses a method name; the error names `field` and the value.
    pub fn parse(field: &str, name: &str) -> Result<Method> {
        Method::ALL
            .iter()
            .copied()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                Error::invalid(
                    field,
                    name,
                    format!("unknown method (available: {})", Method::available()),
                )
            })
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Method> {
        Method::parse("method", s)
    }
}

/// Plans `problem` with `method`. `knots` is the configuration sequence the `timing` method
/// times (default: start and goal). `control`'s deadline is one wall-clock deadline for the
/// whole plan, honoured by every phase ([`RunControl::with_time_budget`]); the verification
/// of the returned result may run after it.
pub fn plan(
    problem: &PlanningProblem,
    method: Method,
    params: &PlannerParams,
    knots: Option<&[Vec<f64>]>,
    control: &RunControl,
) -> Result<PlanResult> {
    match method {
        Method::Path => plan_path(problem, &params.path, control),
        Method::Indirect => plan_indirect(problem, &params.path, &params.timing, control),
        Method::Trajectory => plan_trajectory(problem, &params.trajectory, &params.timing, control),
        Method::Timing => {
            let default = [problem.start.clone(), problem.goal.clone()];
            let knots = knots.unwrap_or(&default);
            time_path(problem, knots, &params.timing, control)
        }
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
    }
}

/// Samples a timed result at `n ≥ 2` equally spaced times (t, q, q̇, q̈, τ, power); `None`
/// for an untimed result or one without a returned trajectory. A clamped-cubic result is
/// rebuilt from its knots `q`, knot times `t` and end conditions `ends`; a TOPP result (`interpolation = "topp"`)
/// from `q` and its `topp` profile.
pub fn sample_result(model: &Model, result: &PlanResult, n: usize) -> Result<Option<Samples>> {
    let Some(t) = &result.t else { return Ok(None) };
    if !(result.solved || result.interrupted) || result.q.len() != t.len() || t.len() < 2 {
        return Ok(None);
    }
    if result.interpolation.as_deref() == Some("rest_to_rest_cubic") {
        let seq = CubicSequence::from_knot_times(&result.q, t)?;
        return seq.samples_uniform(model, n).map(Some);
    }
    if let Some(profile) = &result.topp {
        let mut timing = profile.timing(&result.q)?;
        let duration = timing.duration;
        return Samples::from_fn(model, duration, n, |t, q, qd, qdd| {
            timing.joint_state(t, q, qd, qdd)
        })
        .map(Some);
    }
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let ends = result.ends.unwrap_or_default().into();
    let spline = ClampedSpline::with_ends(&result.q, &h, ends)?;
    Samples::from_spline(model, &spline, n).map(Some)
}
