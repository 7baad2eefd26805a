//! Timed results: the `timing` method (a given configuration sequence timed by the GA time
//! optimizer of §3.4) and the checks every timed trajectory passes before it is returned —
//! a conservative collision check of the spline motion itself (not of the joint-linear path
//! through its knots), joint limits along it, and every requested kinematic and dynamic limit
//! by dense sampling.

use crate::problem::PlanningProblem;
use crate::result::{path_lengths, PlanResult, Verification, METRIC_RESOLUTION};
use crate::sampling::Samples;
use crate::timing::{optimize_timing, ClampedSpline, TimeOptimizerParams, TimingResult};
use pumaga_core::collision::{self, MotionOptions};
use pumaga_core::kinematics::Data;
use pumaga_core::Result;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

/// Largest displacement (m) of any capsule axis point away from the chord between two
/// consecutive checked samples of a spline; chords are then checked with a clearance margin
/// of that size.
pub const SPLINE_CHORD_DEVIATION: f64 = 0.001;

/// Outcome of [`verify_spline_motion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplineMotionCheck {
    pub free: bool,
    pub min_clearance: f64,
    pub steps: usize,
}

/// Conservative collision check of the whole spline motion. Each spline segment is cut into
/// sub-intervals short enough that the spline stays within δ_j = Δt²/8 · max|q̈_j| of its
/// chord in every joint, and every point of every capsule axis within
/// Σ_j r_j δ_j ≤ [`SPLINE_CHORD_DEVIATION`] of where the chord puts it (r_j: the model's
/// motion bound per joint). The chords are then checked by [`collision::motion_is_free`]
/// with that deviation (twice it, for self-collision pairs) as the clearance tolerance, so a
/// pass guarantees the spline itself touches nothing.
pub fn verify_spline_motion(
    problem: &PlanningProblem,
    spline: &ClampedSpline,
) -> Result<SplineMotionCheck> {
    let model = &problem.model;
    let n = model.dof();
    let bound = &problem.motion_bound;
    let rate: Vec<f64> = (0..n)
        .map(|j| {
            (0..model.segments.len())
                .map(|s| bound.rate(s, j))
                .fold(0.0, f64::max)
        })
        .collect();
    let opts = MotionOptions {
        tolerance: 2.0 * SPLINE_CHORD_DEVIATION,
        self_collision: problem.self_collision,
        ..MotionOptions::default()
    };
    let mut d = Data::new(model);
    let mut out = SplineMotionCheck {
        free: true,
        min_clearance: f64::INFINITY,
        steps: 0,
    };
    let (mut qa, mut qb) = (vec![0.0; n], vec![0.0; n]);
    let times = spline.knot_times().to_vec();
    for (seg, h) in spline.intervals().iter().enumerate() {
        // Σ_j r_j h²/(8 m²) max|q̈_j| ≤ deviation  ⇒  m ≥ h sqrt(Σ_j r_j max|q̈_j| / (8 dev)).
        let curvature: f64 = (0..n)
            .map(|j| rate[j] * spline.segment_maxima(seg, j).acceleration)
            .sum();
        let m = ((h * (curvature / (8.0 * SPLINE_CHORD_DEVIATION)).sqrt()).ceil() as usize).max(1);
        let t0 = times[seg];
        spline.position(t0, &mut qa);
        for k in 1..=m {
            let t = if k == m {
                times[seg + 1]
            } else {
                t0 + h * k as f64 / m as f64
            };
            spline.position(t, &mut qb);
            let c =
                collision::motion_is_free(model, &mut d, &problem.scene, bound, &qa, &qb, &opts)?;
            out.steps += c.steps;
            out.min_clearance = out.min_clearance.min(c.min_clearance);
            if !c.free {
                out.free = false;
                return Ok(out);
            }
            std::mem::swap(&mut qa, &mut qb);
        }
    }
    Ok(out)
}

/// Builds the [`PlanResult`] of a timed configuration sequence: metrics measured on the spline
/// motion (d_s, d_e on dense samples; t_e; peak torque ratio; t_e / t_TOPP) and the full
/// verification (collision of the spline motion, joint limits along it, every limit).
pub fn timed_result(
    problem: &PlanningProblem,
    method: &str,
    configs: &[Vec<f64>],
    timing: &TimingResult,
    seed: u64,
) -> Result<PlanResult> {
    let model = &problem.model;
    let spline = &timing.spline;
    let samples = Samples::from_spline(model, spline, 2001)?;
    let (d_s, d_e) = path_lengths(model, &samples.q, METRIC_RESOLUTION);
    let motion = verify_spline_motion(problem, spline)?;
    let verification = Verification {
        collision_free: motion.free,
        within_joint_limits: samples.q.iter().all(|q| model.within_limits(q)),
        endpoints_match: configs.first() == Some(&problem.start)
            && configs.last() == Some(&problem.goal),
        motion_check_steps: motion.steps,
        limits: timing
            .limits
            .iter()
            .map(|c| (c.name.clone(), c.ok))
            .collect(),
    };
    let peak_torque_ratio = problem
        .limits
        .torque
        .as_ref()
        .and_then(|lim| samples.peak_torque_ratio(lim));
    let solved = verification.passed();
    Ok(PlanResult {
        method: method.to_string(),
        seed,
        threads: rayon::current_num_threads(),
        solved,
        interrupted: timing.interrupted,
        reason: (!solved).then(|| format!("verification failed: {verification:?}")),
        metrics: crate::Metrics {
            d_s,
            d_e,
            t_c: timing.t_c,
            t_e: Some(timing.total_time),
            min_clearance: motion.min_clearance,
            peak_torque_ratio,
            t_topp: timing.t_topp,
            te_over_ttopp: timing.te_over_ttopp,
            n_configs: configs.len(),
        },
        q: configs.to_vec(),
        t: Some(timing.knot_times.clone()),
        interpolation: Some("clamped_cubic".into()),
        verification,
        history: timing.history.clone(),
    })
}

/// The `timing` method: times the configuration sequence `configs` (knots) with the GA time
/// optimizer under the problem's limits and returns the verified result.
pub fn time_configurations(
    problem: &PlanningProblem,
    configs: &[Vec<f64>],
    params: &TimeOptimizerParams,
    seed: u64,
    cancel: Option<Arc<AtomicBool>>,
) -> Result<PlanResult> {
    let t0 = Instant::now();
    for (i, q) in configs.iter().enumerate() {
        problem.check_configuration(&format!("knots[{i}]"), q)?;
    }
    let timing = optimize_timing(
        configs,
        Some(&problem.model),
        &problem.limits,
        params,
        seed,
        cancel,
    )?;
    let mut r = timed_result(problem, "timing", configs, &timing, seed)?;
    r.metrics.t_c = t0.elapsed().as_secs_f64();
    Ok(r)
}

/// The indirect method (§3.3): the GA path of [`crate::path::plan_path`], then the GA time
/// optimizer over its configurations; the result is the verified timed trajectory.
pub fn plan_indirect(
    problem: &PlanningProblem,
    path_params: &crate::path::PathParams,
    timing_params: &TimeOptimizerParams,
    control: &crate::path::RunControl,
) -> Result<PlanResult> {
    let t0 = Instant::now();
    let path = crate::path::plan_path(problem, path_params, control)?;
    if !path.solved {
        return Ok(PlanResult {
            method: "indirect".into(),
            ..path
        });
    }
    let timing = optimize_timing(
        &path.q,
        Some(&problem.model),
        &problem.limits,
        timing_params,
        control.seed,
        control.cancel.clone(),
    )?;
    let mut r = timed_result(problem, "indirect", &path.q, &timing, control.seed)?;
    r.interrupted |= path.interrupted;
    // The convergence history of the path GA (the time optimizer's is in its own run).
    r.history = path.history;
    r.metrics.t_c = t0.elapsed().as_secs_f64();
    Ok(r)
}
