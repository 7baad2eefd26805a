//! The indirect method of §3.3: the GA path of §3.2, its knots decimated (Douglas–Peucker
//! in joint space, every kept chord collision-free with a margin) and re-spread, then timed
//! under the robot's limits by the time optimizer of §3.4 ([`crate::timing::time_path`]).

use crate::control::RunControl;
use crate::method::Method;

use crate::problem::PlanningProblem;
use crate::result::PlanResult;
use crate::timing::{time_path, Interpolation, TimeOptimizerParams};
use pumaga_core::collision::{self, MotionOptions};
use pumaga_core::kinematics::Data;
use pumaga_core::{Error, Result};
use std::time::Instant;

/// Clearance (m) every chord that [`decimate_path`] introduces keeps from obstacles (and
/// between self-collision pairs), so that a spline through knots on such a chord, which
/// deviates from it a little between knots (less after knot insertion), passes the spline
/// check ([`crate::timing::verify_spline_motion`]).
pub const DECIMATION_CLEARANCE: f64 = 0.005;

/// Knot decimation of a collision-free configuration sequence (Douglas–Peucker in joint
/// space, with a collision check): the chord from configuration `i` to `j` replaces the
/// configurations between them when each lies within `tolerance` (radians, Euclidean
/// distance in joint space) of the chord and the chord passes the conservative motion check
/// ([`collision::motion_is_free`]) with clearance above [`DECIMATION_CLEARANCE`]; otherwise the range is
/// split at its farthest configuration. The first and last configurations are kept, every
/// kept chord is verified collision-free, and the result is a subsequence of `configs`.
/// Fewer, well-spread knots give the time optimizer fewer genes and a smoother spline.
pub fn decimate_path(
    problem: &PlanningProblem,
    configs: &[Vec<f64>],
    tolerance: f64,
) -> Result<Vec<Vec<f64>>> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(Error::invalid(
            "decimation_tolerance",
            tolerance,
            "must be a finite number >= 0 (radians)",
        ));
    }
    let n = configs.len();
    if n <= 2 || tolerance == 0.0 {
        return Ok(configs.to_vec());
    }
    let model = &problem.model;
    let opts = MotionOptions {
        tolerance: DECIMATION_CLEARANCE,
        self_collision: problem.self_collision,
        ..MotionOptions::default()
    };
    let mut d = Data::new(model);
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[n - 1] = true;
    let mut stack = vec![(0usize, n - 1)];
    while let Some((i, j)) = stack.pop() {
        if j <= i + 1 {
            continue;
        }
        let (a, b) = (&configs[i], &configs[j]);
        let ab: Vec<f64> = b.iter().zip(a).map(|(x, y)| x - y).collect();
        let len2: f64 = ab.iter().map(|v| v * v).sum();
        let (mut far, mut dev) = (i + 1, -1.0);
        for (k, p) in configs.iter().enumerate().take(j).skip(i + 1) {
            let t = if len2 > 0.0 {
                (p.iter()
                    .zip(a)
                    .zip(&ab)
                    .map(|((p, a), d)| (p - a) * d)
                    .sum::<f64>()
                    / len2)
                    .clamp(0.0, 1.0)
            } else {
                0.0
            };
            let e: f64 = p
                .iter()
                .zip(a)
                .zip(&ab)
                .map(|((p, a), d)| (p - a - t * d).powi(2))
                .sum::<f64>()
                .sqrt();
            if e > dev {
                dev = e;
                far = k;
            }
        }
        let free = dev <= tolerance
            && collision::motion_is_free(
                model,
                &mut d,
                &problem.scene,
                &problem.motion_bound,
                a,
                b,
                &opts,
            )?
            .free;
        if !free {
            keep[far] = true;
            stack.push((far, j));
            stack.push((i, far));
        }
    }
    Ok(configs
        .iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(q, _)| q.clone())
        .collect())
}

/// Splits every chord of `configs` longer than `spacing` (radians, Euclidean in joint space)
/// into `⌈length / spacing⌉` equal parts: the added configurations lie on the joint-linear
/// path, so a verified path stays verified. `spacing = 0` returns `configs` unchanged. After
/// [`decimate_path`] this spreads the knots evenly: the spline then has interior knots to
/// shape its velocity profile with, without the jitter of a dense grid path.
pub fn subdivide_path(configs: &[Vec<f64>], spacing: f64) -> Result<Vec<Vec<f64>>> {
    if !(spacing.is_finite() && spacing >= 0.0) {
        return Err(Error::invalid(
            "knot_spacing",
            spacing,
            "must be a finite number >= 0 (radians)",
        ));
    }
    if spacing == 0.0 || configs.len() < 2 {
        return Ok(configs.to_vec());
    }
    let mut out = vec![configs[0].clone()];
    for w in configs.windows(2) {
        let len = w[1]
            .iter()
            .zip(&w[0])
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        let parts = ((len / spacing).ceil() as usize).clamp(1, 10_000);
        for k in 1..parts {
            let t = k as f64 / parts as f64;
            out.push(
                w[0].iter()
                    .zip(&w[1])
                    .map(|(a, b)| a + t * (b - a))
                    .collect(),
            );
        }
        out.push(w[1].clone());
    }
    Ok(out)
}

/// The indirect method (§3.3): the GA path of [`crate::path::plan_path`], decimated
/// ([`decimate_path`] with `timing_params.decimation_tolerance`) and re-spread
/// ([`subdivide_path`] with `timing_params.knot_spacing`), then timed by [`time_path`].
/// If the decimated path cannot be timed into a verified motion, the full path is timed.
/// The result is the verified timed trajectory; its `history` is the path GA's.
pub fn plan_indirect(
    problem: &PlanningProblem,
    path_params: &crate::path::PathParams,
    timing_params: &TimeOptimizerParams,
    control: &RunControl,
) -> Result<PlanResult> {
    let t0 = Instant::now();
    let (path, seed) = crate::path::plan_path_and_seed(problem, path_params, control)?;
    // The thesis' method (`grid`): the path GA's path alone.
    let seed = seed.filter(|_| !path_params.grid);
    time_planned_path(problem, path, seed, timing_params, control, t0)
}

/// Knot spacing (radians, joint space) of the last timing attempt of a planned path.
const DENSE_KNOT_SPACING: f64 = 0.05;

/// Times `knots` ([`time_path`]); when no timing of them meets the limits, an unsolved
/// result that says why instead of an error.
fn try_timing(
    problem: &PlanningProblem,
    knots: &[Vec<f64>],
    params: &TimeOptimizerParams,
    control: &RunControl,
) -> Result<PlanResult> {
    let untimeable = |e: Error| Ok(no_timing(problem, knots, control, e));
    match time_path(problem, knots, params, control) {
        // The spline GA's limits unmet, or TOPP-RA's profile infeasible.
        Err(e @ (Error::OutsideLimits { .. } | Error::Unreachable { .. })) => untimeable(e),
        Err(e @ Error::InvalidInput { .. }) if e.to_string().contains("`limits`") => untimeable(e),
        other => other,
    }
}

fn no_timing(
    problem: &PlanningProblem,
    knots: &[Vec<f64>],
    control: &RunControl,
    e: Error,
) -> PlanResult {
    PlanResult {
        method: Method::Indirect,
        seed: control.seed,
        threads: rayon::current_num_threads(),
        reason: Some(format!(
            "the path could not be timed within the {} limits: {e}",
            problem.limits.names().join(", ")
        )),
        q: knots.to_vec(),
        ..PlanResult::default()
    }
}

/// The timing half of [`plan_indirect`]: `path` (a path result) decimated, re-spread and
/// timed; an unsolved path is returned as it is. `alternative` (the front end's shortest
/// path in joint space, certified free by the search checks) is timed too when there is time
/// left, and its trajectory returned when it is faster: the path planner minimises the
/// distance travelled (eq. 3.6), which under joint limits is not the time. `t_c` counts from
/// `t0`.
pub(crate) fn time_planned_path(
    problem: &PlanningProblem,
    path: PlanResult,
    alternative: Option<Vec<Vec<f64>>>,
    timing_params: &TimeOptimizerParams,
    control: &RunControl,
    t0: Instant,
) -> Result<PlanResult> {
    if !path.solved {
        return Ok(PlanResult {
            method: Method::Indirect,
            ..path
        });
    }
    let mut r = time_path_configs(problem, &path, timing_params, control)?;
    if let Some(alt) = alternative.filter(|a| *a != path.q && a.len() >= 2) {
        if !control.should_stop() {
            let alt_path = PlanResult {
                q: alt,
                ..path.clone()
            };
            let a = time_path_configs(problem, &alt_path, timing_params, control)?;
            let t_e = |x: &PlanResult| x.metrics.t_e.unwrap_or(f64::INFINITY);
            if a.solved && (!r.solved || t_e(&a) < t_e(&r)) {
                r = PlanResult {
                    interrupted: r.interrupted || a.interrupted,
                    ..a
                };
            }
        }
    }
    r.method = Method::Indirect;
    r.interrupted |= path.interrupted;
    // The convergence history of the path GA (the time optimizer's is in its own run).
    r.history = path.history;
    r.metrics.t_c = t0.elapsed().as_secs_f64();
    Ok(r)
}

/// Times the configurations of `path` (solved): decimated and re-spread, then, when no
/// timing of those meets the limits, every configuration, then the path densely subdivided,
/// then (when "auto" chose TOPP-RA) the spline GA on the configurations.
fn time_path_configs(
    problem: &PlanningProblem,
    path: &PlanResult,
    timing_params: &TimeOptimizerParams,
    control: &RunControl,
) -> Result<PlanResult> {
    let knots = subdivide_path(
        &decimate_path(problem, &path.q, timing_params.decimation_tolerance)?,
        timing_params.knot_spacing,
    )?;
    // One deadline for the plan: the timing gets what the path left (when nothing is left,
    // only its initial population, final scaling and verification run).
    let mut r = try_timing(problem, &knots, timing_params, control)?;
    // Fewer knots can leave no feasible spline (one that overshoots a joint's range, or
    // collides): then every configuration of the path, then the path densely subdivided (the
    // spline hugs the verified polyline).
    let mut fallbacks = Vec::new();
    if knots.len() < path.q.len() {
        fallbacks.push(path.q.clone());
    }
    fallbacks.push(subdivide_path(&path.q, DENSE_KNOT_SPACING)?);
    for alt in fallbacks {
        if r.solved || r.interrupted || control.should_stop() {
            break;
        }
        let a = try_timing(problem, &alt, timing_params, control)?;
        if a.solved {
            r = a;
        }
    }
    // "auto" chose TOPP-RA and no knot set verified: the spline GA, which inserts knots
    // where the motion collides, on the path's configurations.
    let auto_topp = timing_params.interpolation == Interpolation::Auto
        && timing_params.interpolation.for_limits(&problem.limits) == Interpolation::Topp;
    if auto_topp && !r.solved && !r.interrupted && !control.should_stop() {
        let spline = TimeOptimizerParams {
            interpolation: Interpolation::ClampedCubic,
            ..timing_params.clone()
        };
        let a = try_timing(problem, &path.q, &spline, control)?;
        if a.solved {
            r = a;
        }
    }
    Ok(r)
}
