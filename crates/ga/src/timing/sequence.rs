//! Timing of a configuration sequence of a planning problem (§3.4 applied to a path): the GA
//! time optimizer's clamped cubic spline, or TOPP-RA along the same spline path, then the
//! checks every timed trajectory passes (the spline motion's collision check, joint limits
//! along it, every requested limit on a dense time grid). When the spline motion collides,
//! knots are inserted (midpoints of the joint-linear chords of the colliding segments) and
//! the sequence is re-timed, a bounded number of rounds.

use super::verification::{spline_collisions, verify_spline_motion, SplineMotionCheck};
use crate::control::RunControl;
use crate::method::Method;
use crate::problem::PlanningProblem;
use crate::result::{path_lengths, PlanResult, Verification, METRIC_RESOLUTION};
use crate::sampling::Samples;
use crate::timing::{
    optimize_timing, topp_time, verify_topp, ClampedSpline, Interpolation, LimitCheck,
    TimeOptimizerParams, TimingResult, ToppOptions, ToppTiming,
};
use crate::Limits;
use pumaga_core::{Error, Result};
use std::time::Instant;

/// Dense verification samples per TOPP grid interval ([`verify_topp`]).
pub const TOPP_VERIFY_PER_INTERVAL: usize = 4;

/// A timed knot sequence before the collision check (one value per plan: its size does not
/// matter).
#[allow(clippy::large_enum_variant)]
enum Timed {
    Spline(TimingResult),
    Topp {
        timing: Box<ToppTiming>,
        checks: Vec<LimitCheck>,
    },
}

impl Timed {
    /// The spline whose geometric curve the motion follows.
    fn spline(&self) -> &ClampedSpline {
        match self {
            Timed::Spline(t) => &t.spline,
            Timed::Topp { timing, .. } => timing.path.spline(),
        }
    }
    fn interrupted(&self) -> bool {
        matches!(self, Timed::Spline(t) if t.interrupted)
    }
}

/// Interval shape of the `topp` interpolation's spline: the joint-space chord lengths (the
/// usual chord-length parameterisation; a zero-length chord gets 10⁻³ of the mean).
fn chord_intervals(knots: &[Vec<f64>]) -> Vec<f64> {
    let mut h: Vec<f64> = knots
        .windows(2)
        .map(|w| {
            w[1].iter()
                .zip(&w[0])
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let mean = h.iter().sum::<f64>() / h.len().max(1) as f64;
    let floor = if mean > 0.0 { 1e-3 * mean } else { 1.0 };
    for x in &mut h {
        *x = x.max(floor);
    }
    h
}

/// `limits` with velocity, acceleration and torque multiplied by `f`.
fn scaled_limits(limits: &Limits, f: f64) -> Limits {
    let sc = |v: &Option<Vec<f64>>| v.as_ref().map(|v| v.iter().map(|x| x * f).collect());
    Limits {
        velocity: sc(&limits.velocity),
        acceleration: sc(&limits.acceleration),
        torque: sc(&limits.torque),
        ..limits.clone()
    }
}

/// TOPP-RA timing of the chord-length spline path through `knots` under the problem's
/// velocity, acceleration and torque limits. TOPP-RA (first-order interpolation
/// discretisation) meets the limits at its grid points only; it is therefore solved with the
/// limits reduced by `topp_margin`, and the result is sampled densely
/// ([`verify_topp`], [`TOPP_VERIFY_PER_INTERVAL`] samples per grid interval, both one-sided
/// values at every grid point) against the true limits; while that fails the margin is
/// multiplied by 4 (at most 4 times). The last attempt is returned with its checks.
fn topp_knots(
    problem: &PlanningProblem,
    knots: &[Vec<f64>],
    params: &TimeOptimizerParams,
) -> Result<(ToppTiming, Vec<LimitCheck>)> {
    let limits = &problem.limits;
    let unsupported: Vec<&str> = [
        ("jerk", limits.jerk.is_some()),
        ("power", limits.power.is_some()),
        ("energy", limits.energy.is_some()),
    ]
    .iter()
    .filter(|(_, on)| *on)
    .map(|(n, _)| *n)
    .collect();
    if !unsupported.is_empty() {
        return Err(Error::invalid(
            "timing.interpolation",
            "topp",
            format!(
                "TOPP handles velocity, acceleration and torque limits only; this problem also \
                 limits {} (use interpolation = \"clamped_cubic\")",
                unsupported.join(", ")
            ),
        ));
    }
    let intervals = chord_intervals(knots);
    let opts = ToppOptions {
        grid_intervals: params.topp_grid_intervals,
        ends: params.ends.into(),
        verify_samples: 2,
        ..ToppOptions::default()
    };
    let mut margin = params.topp_margin;
    let mut attempt = 0;
    loop {
        let reduced = scaled_limits(limits, 1.0 - margin);
        let mut t = topp_time(knots, &intervals, Some(&problem.model), &reduced, &opts)?;
        let checks = verify_topp(
            &mut t,
            Some(&problem.model),
            limits,
            TOPP_VERIFY_PER_INTERVAL,
        )?;
        attempt += 1;
        if checks.iter().all(|c| c.ok) || attempt > 4 {
            t.limits.clone_from(&checks);
            return Ok((t, checks));
        }
        margin = (margin * 4.0).min(0.45);
    }
}

/// Errors when every knot of `knots` is the first one (there is no motion to time); the
/// error names `field`.
pub fn check_knots_move(field: &str, knots: &[Vec<f64>]) -> Result<()> {
    match knots.split_first() {
        Some((first, rest)) if !rest.is_empty() && rest.iter().all(|q| q == first) => {
            Err(Error::invalid(
                field,
                format!("{} equal configurations", knots.len()),
                "the knots must not all be the same configuration (there is no motion to time)",
            ))
        }
        _ => Ok(()),
    }
}

/// Times `knots` by the chosen interpolation (no collision check yet).
fn time_knots(
    problem: &PlanningProblem,
    knots: &[Vec<f64>],
    params: &TimeOptimizerParams,
    control: &RunControl,
) -> Result<Timed> {
    match params.interpolation.for_limits(&problem.limits) {
        Interpolation::ClampedCubic | Interpolation::Auto => optimize_timing(
            knots,
            Some(&problem.model),
            &problem.limits,
            params,
            control,
        )
        .map(Timed::Spline),
        Interpolation::Topp => {
            let t0 = std::time::Instant::now();
            let (t, checks) = topp_knots(problem, knots, params)?;
            // One report: TOPP-RA has no generations (its best is the trajectory time).
            control.report(&crate::control::Progress {
                phase: "topp",
                generation: 1,
                island_best: &[],
                best: t.duration,
                elapsed: t0.elapsed(),
                evaluations: 1,
            });
            Ok(Timed::Topp {
                timing: Box::new(t),
                checks,
            })
        }
    }
}

/// The segments of `spline` along which a joint leaves its position limits (a cubic through
/// knots at or near a limit can overshoot it).
fn outside_limits(problem: &PlanningProblem, spline: &ClampedSpline) -> Vec<usize> {
    let joints = &problem.model.joints;
    (0..spline.segments())
        .filter(|&j| {
            joints.iter().enumerate().any(|(i, joint)| {
                let (lo, hi) = spline.segment_range(j, i);
                lo < joint.limits.min || hi > joint.limits.max
            })
        })
        .collect()
}

/// Inserts the midpoint of the joint-linear chord of every segment in `segments` (indices
/// into `knots.windows(2)`).
fn insert_midpoints(knots: &[Vec<f64>], segments: &[usize]) -> Vec<Vec<f64>> {
    let mut out = Vec::with_capacity(knots.len() + segments.len());
    for (j, q) in knots.iter().enumerate() {
        out.push(q.clone());
        if j + 1 < knots.len() && segments.contains(&j) {
            out.push(
                q.iter()
                    .zip(&knots[j + 1])
                    .map(|(a, b)| 0.5 * (a + b))
                    .collect(),
            );
        }
    }
    out
}

/// Times the configuration sequence `configs` (knots, start to goal) under the problem's
/// limits and returns the verified result (`method = "timing"`; callers rename it).
///
/// * `params.interpolation`: `ClampedCubic` — the GA time optimizer of §3.4
///   ([`optimize_timing`]); `Topp` — TOPP-RA along the chord-length spline path through the
///   knots (velocity, acceleration and torque limits only; see [`TimeOptimizerParams`]).
/// * When the verified spline motion collides ([`spline_collisions`]) or leaves the joint
///   position limits, the midpoint of the joint-linear chord of each such segment is
///   inserted as a knot and the sequence is
///   re-timed, at most `params.knot_insertion_rounds` times and while the knots stay within
///   4 × `configs.len()` + 16 (the chords themselves should be
///   collision-free — true for a verified path and for [`decimate_path`]'s output — so the
///   spline converges to a free motion as knots are added). The returned `q` are the knots
///   actually timed.
/// * `control.seed` seeds the GA; its cancel flag stops it (the best timing so far is
///   verified and returned with `interrupted`, no further rounds); its deadline bounds the
///   GA, its refinement and the knot-insertion rounds: when it is reached the current
///   timing is verified and returned (unsolved, with reason
///   "time budget of X s exhausted", if it fails the check). The GA's initial population,
///   the final feasibility scaling and the verification always run, after the deadline if
///   need be, so the result is never unverified.
pub fn time_path(
    problem: &PlanningProblem,
    configs: &[Vec<f64>],
    params: &TimeOptimizerParams,
    control: &RunControl,
) -> Result<PlanResult> {
    let t0 = Instant::now();
    let params = params.resolved()?;
    if configs.len() < 2 {
        return Err(Error::invalid(
            "knots",
            configs.len(),
            "need at least 2 configurations",
        ));
    }
    for (i, q) in configs.iter().enumerate() {
        problem.check_configuration(&format!("knots[{i}]"), q)?;
    }
    check_knots_move("knots", configs)?;
    let mut knots = configs.to_vec();
    let mut round = 0;
    loop {
        let timed = time_knots(problem, &knots, &params, control)?;
        let (motion, mut colliding) = spline_collisions(problem, timed.spline())?;
        for j in outside_limits(problem, timed.spline()) {
            if !colliding.contains(&j) {
                colliding.push(j);
            }
        }
        // Knot-count cap: the GA's cost grows with the square of the number of knots.
        let capped = knots.len() + colliding.len() > 4 * configs.len() + 16;
        let expired = control.should_stop();
        if colliding.is_empty()
            || round >= params.knot_insertion_rounds
            || capped
            || timed.interrupted()
            || expired
        {
            let mut r = build_result(
                problem,
                Method::Timing,
                &knots,
                &timed,
                motion,
                control.seed,
            )?;
            if round > 0 {
                r.reason = r
                    .reason
                    .map(|s| format!("{s} (after {round} knot-insertion rounds)"));
            }
            if expired && !r.solved {
                r.reason = Some(format!(
                    "{}: {}",
                    control.budget_reason(),
                    r.reason.unwrap_or_default()
                ));
            }
            r.metrics.t_c = t0.elapsed().as_secs_f64();
            return Ok(r);
        }
        knots = insert_midpoints(&knots, &colliding);
        round += 1;
    }
}

/// Builds the [`PlanResult`] of a timed configuration sequence: metrics measured on the spline
/// motion (d_s, d_e on dense samples; t_e; peak torque ratio; t_e / t_TOPP) and the full
/// verification (collision of the spline motion, joint limits along it, every limit).
pub fn timed_result(
    problem: &PlanningProblem,
    method: Method,
    configs: &[Vec<f64>],
    timing: &TimingResult,
    seed: u64,
) -> Result<PlanResult> {
    let motion = verify_spline_motion(problem, &timing.spline)?;
    let timed = Timed::Spline(timing.clone());
    build_result(problem, method, configs, &timed, motion, seed)
}

fn build_result(
    problem: &PlanningProblem,
    method: Method,
    configs: &[Vec<f64>],
    timed: &Timed,
    motion: SplineMotionCheck,
    seed: u64,
) -> Result<PlanResult> {
    let model = &problem.model;
    let spline = timed.spline();
    // The knots the spline passes through (for Lin–Chang–Luh ends, knots 1 and n−1 are the
    // solved ones: the zero-velocity spline through them is the same spline).
    let q: Vec<Vec<f64>> = (0..=spline.segments())
        .map(|j| spline.knot(j).to_vec())
        .collect();
    let (samples, checks, t_e, t, t_topp, ratio, history, interrupted, topp) = match timed {
        Timed::Spline(tr) => (
            Samples::from_spline(model, spline, 2001)?,
            tr.limits.clone(),
            tr.total_time,
            tr.knot_times.clone(),
            tr.t_topp,
            tr.te_over_ttopp,
            tr.history.clone(),
            tr.interrupted,
            None,
        ),
        Timed::Topp { timing, checks } => {
            let mut tt = (**timing).clone();
            let d = tt.duration;
            let s = Samples::from_fn(model, d, 2001, |t, q, qd, qdd| {
                tt.joint_state(t, q, qd, qdd)
            })?;
            (
                s,
                checks.clone(),
                d,
                timing.knot_times(),
                Some(d),
                Some(1.0),
                Vec::new(),
                false,
                Some(timing.profile()),
            )
        }
    };
    let (d_s, d_e) = path_lengths(model, &samples.q, METRIC_RESOLUTION);
    let verification = Verification {
        collision_free: motion.free,
        within_joint_limits: samples.q.iter().all(|q| model.within_limits(q)),
        endpoints_match: configs.first() == Some(&problem.start)
            && configs.last() == Some(&problem.goal),
        motion_check_steps: motion.steps,
        limits: checks.iter().map(|c| (c.name.clone(), c.ok)).collect(),
    };
    let peak_torque_ratio = problem
        .limits
        .torque
        .as_ref()
        .and_then(|lim| samples.peak_torque_ratio(lim));
    let solved = verification.passed();
    let interpolation = match timed {
        Timed::Spline(_) => Interpolation::ClampedCubic,
        Timed::Topp { .. } => Interpolation::Topp,
    };
    Ok(PlanResult {
        method,
        seed,
        threads: rayon::current_num_threads(),
        solved,
        interrupted,
        reason: (!solved).then(|| format!("verification failed: {}", verification.failures())),
        metrics: crate::Metrics {
            d_s,
            d_e,
            t_c: 0.0,
            t_e: Some(t_e),
            min_clearance: motion.min_clearance,
            peak_torque_ratio,
            t_topp,
            te_over_ttopp: ratio,
            n_configs: q.len(),
            t_first: None,
        },
        q,
        t: Some(t),
        interpolation: Some(interpolation.into()),
        verification,
        history,
        topp,
        ends: Some(spline.ends().into()),
    })
}

/// The `timing` method without a robot: the GA time optimizer of §3.4 on the clamped spline
/// through `knots` under kinematic `limits` only (velocity, acceleration, jerk; torque, power
/// and energy need a robot). The result carries the knots, their times and the limit checks;
/// d_s, d_e and the clearance are NaN (no geometry), collisions and joint ranges are not
/// checked (`collision_free` and `within_joint_limits` are false), and it is solved when
/// every limit holds on the dense check.
pub fn time_kinematic(
    knots: &[Vec<f64>],
    limits: &Limits,
    params: &TimeOptimizerParams,
    control: &RunControl,
) -> Result<PlanResult> {
    let tr = optimize_timing(knots, None, limits, params, control)?;
    let verification = Verification {
        collision_free: false,
        within_joint_limits: false,
        endpoints_match: true,
        motion_check_steps: 0,
        limits: tr.limits.iter().map(|c| (c.name.clone(), c.ok)).collect(),
    };
    let solved = tr.verified();
    Ok(PlanResult {
        method: Method::Timing,
        seed: control.seed,
        threads: rayon::current_num_threads(),
        solved,
        interrupted: tr.interrupted,
        reason: (!solved).then(|| format!("limits not met: {:?}", verification.limits)),
        metrics: crate::result::Metrics {
            d_s: f64::NAN,
            d_e: f64::NAN,
            t_c: tr.t_c,
            t_e: Some(tr.total_time),
            min_clearance: f64::NAN,
            peak_torque_ratio: None,
            t_topp: tr.t_topp,
            te_over_ttopp: tr.te_over_ttopp,
            n_configs: knots.len(),
            t_first: None,
        },
        q: knots.to_vec(),
        t: Some(tr.knot_times.clone()),
        interpolation: Some(crate::result::Interpolation::ClampedCubic),
        verification,
        history: tr.history,
        topp: None,
        ends: Some(params.ends),
    })
}
