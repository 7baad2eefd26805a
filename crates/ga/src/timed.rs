//! Timed results: [`time_path`] times a configuration sequence — by the GA time optimizer of
//! §3.4 (clamped cubic spline) or by TOPP-RA along the spline path through the same
//! configurations (`[planner.timing] interpolation = "topp"`) — and runs the checks every
//! timed trajectory passes before it is returned: a conservative collision check of the
//! spline motion itself (not of the joint-linear path through its knots), joint limits along
//! it, and every requested kinematic and dynamic limit by dense sampling. When the spline
//! motion collides, knots are inserted (midpoints of the joint-linear chords of the colliding
//! segments) and the sequence is re-timed, a bounded number of rounds.
//!
//! The `timing` method ([`time_configurations`]) and the indirect method ([`plan_indirect`],
//! §3.3: the GA path, decimated by [`decimate_path`], then [`time_path`]) are built on it.

use crate::path::RunControl;
use crate::problem::PlanningProblem;
use crate::result::{path_lengths, PlanResult, Verification, METRIC_RESOLUTION};
use crate::sampling::Samples;
use crate::timing::optimizer::optimize_timing_until;
use crate::timing::{
    topp_time, verify_topp, ClampedSpline, Interpolation, LimitCheck, TimeOptimizerParams,
    TimingResult, ToppOptions, ToppTiming,
};
use crate::Limits;
use pumaga_core::collision::{self, MotionOptions};
use pumaga_core::kinematics::Data;
use pumaga_core::{Error, Result};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

/// Largest displacement (m) of any capsule axis point away from the chord between two
/// consecutive checked samples of a spline; chords are then checked with a clearance margin
/// of that size.
pub const SPLINE_CHORD_DEVIATION: f64 = 0.001;

/// Refinement levels of the spline check (deviation bound `SPLINE_CHORD_DEVIATION / 8^level`).
const SPLINE_CHECK_LEVELS: usize = 3;

/// Clearance (m) every chord that [`decimate_path`] introduces keeps from obstacles (and
/// between self-collision pairs): more than the spline check's tolerance
/// (2 · [`SPLINE_CHORD_DEVIATION`]), so that a spline through knots on such a chord, made to
/// follow it closely by knot insertion, passes the spline check.
pub const DECIMATION_CLEARANCE: f64 = 0.005;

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
/// pass guarantees the spline itself touches nothing. A segment that fails only by that
/// margin is re-checked with the deviation bound divided by 8 and then 64 (more, shorter
/// chords, smaller margin; the guarantee is the same). Stops at the first collision.
pub fn verify_spline_motion(
    problem: &PlanningProblem,
    spline: &ClampedSpline,
) -> Result<SplineMotionCheck> {
    spline_motion(problem, spline, true).map(|(c, _)| c)
}

/// As [`verify_spline_motion`], but checks every segment and also returns the indices of the
/// colliding spline segments (segment `j` runs from knot `j` to knot `j + 1`).
pub fn spline_collisions(
    problem: &PlanningProblem,
    spline: &ClampedSpline,
) -> Result<(SplineMotionCheck, Vec<usize>)> {
    spline_motion(problem, spline, false)
}

fn spline_motion(
    problem: &PlanningProblem,
    spline: &ClampedSpline,
    stop_at_first: bool,
) -> Result<(SplineMotionCheck, Vec<usize>)> {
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
    let mut d = Data::new(model);
    let mut out = SplineMotionCheck {
        free: true,
        min_clearance: f64::INFINITY,
        steps: 0,
    };
    let mut colliding = Vec::new();
    let (mut qa, mut qb) = (vec![0.0; n], vec![0.0; n]);
    let times = spline.knot_times().to_vec();
    for (seg, h) in spline.intervals().iter().enumerate() {
        // Σ_j r_j h²/(8 m²) max|q̈_j| ≤ deviation  ⇒  m ≥ h sqrt(Σ_j r_j max|q̈_j| / (8 dev)).
        let curvature: f64 = (0..n)
            .map(|j| rate[j] * spline.segment_maxima(seg, j).acceleration)
            .sum();
        let t0 = times[seg];
        // A segment that fails only because of the clearance margin (the spline passes closer
        // than 2·dev to something, but no checked configuration touches it) is re-checked with
        // finer chords and a proportionally smaller margin, down to dev/64.
        let mut free = false;
        let mut seg_min = f64::INFINITY;
        for level in 0..SPLINE_CHECK_LEVELS {
            let dev = SPLINE_CHORD_DEVIATION / 8f64.powi(level as i32);
            let opts = MotionOptions {
                tolerance: 2.0 * dev,
                self_collision: problem.self_collision,
                ..MotionOptions::default()
            };
            let m = ((h * (curvature / (8.0 * dev)).sqrt()).ceil() as usize).clamp(1, 1 << 20);
            spline.position(t0, &mut qa);
            free = true;
            seg_min = f64::INFINITY;
            for k in 1..=m {
                let t = if k == m {
                    times[seg + 1]
                } else {
                    t0 + h * k as f64 / m as f64
                };
                spline.position(t, &mut qb);
                let c = collision::motion_is_free(
                    model,
                    &mut d,
                    &problem.scene,
                    bound,
                    &qa,
                    &qb,
                    &opts,
                )?;
                out.steps += c.steps;
                seg_min = seg_min.min(c.min_clearance);
                if !c.free {
                    free = false;
                    break;
                }
                std::mem::swap(&mut qa, &mut qb);
            }
            // A touching configuration cannot be cured by finer chords.
            if free || seg_min <= 0.0 {
                break;
            }
        }
        out.min_clearance = out.min_clearance.min(seg_min);
        if !free {
            out.free = false;
            colliding.push(seg);
            if stop_at_first {
                return Ok((out, colliding));
            }
        }
    }
    Ok((out, colliding))
}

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

/// Times `knots` by the chosen interpolation (no collision check yet).
fn time_knots(
    problem: &PlanningProblem,
    knots: &[Vec<f64>],
    params: &TimeOptimizerParams,
    control: &RunControl,
    deadline: Option<Instant>,
) -> Result<Timed> {
    match params.interpolation {
        Interpolation::ClampedCubic => optimize_timing_until(
            knots,
            Some(&problem.model),
            &problem.limits,
            params,
            control.seed,
            control.cancel.clone(),
            deadline,
        )
        .map(Timed::Spline),
        Interpolation::Topp => topp_knots(problem, knots, params).map(|(t, checks)| Timed::Topp {
            timing: Box::new(t),
            checks,
        }),
    }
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
/// * When the verified spline motion collides ([`spline_collisions`]), the midpoint of the
///   joint-linear chord of each colliding segment is inserted as a knot and the sequence is
///   re-timed, at most `params.knot_insertion_rounds` times and while the knots stay within
///   4 × `configs.len()` + 16 (the chords themselves should be
///   collision-free — true for a verified path and for [`decimate_path`]'s output — so the
///   spline converges to a free motion as knots are added). The returned `q` are the knots
///   actually timed.
/// * `control.seed` seeds the GA; `control.cancel` stops it (the best timing so far is
///   verified and returned with `interrupted`, no further rounds); `control.time_budget`
///   (counted from this call) bounds the GA, its refinement and the knot-insertion rounds:
///   when it is used up the current timing is verified and returned (unsolved, with reason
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
    let mut knots = configs.to_vec();
    let mut round = 0;
    let deadline = control.deadline(t0);
    loop {
        let timed = time_knots(problem, &knots, &params, control, deadline)?;
        let (motion, colliding) = spline_collisions(problem, timed.spline())?;
        // Knot-count cap: the GA's cost grows with the square of the number of knots.
        let capped = knots.len() + colliding.len() > 4 * configs.len() + 16;
        let expired = control.expired(t0);
        if colliding.is_empty()
            || round >= params.knot_insertion_rounds
            || capped
            || timed.interrupted()
            || expired
        {
            let mut r = build_result(problem, "timing", &knots, &timed, motion, control.seed)?;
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
    method: &str,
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
    method: &str,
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
        method: method.to_string(),
        seed,
        threads: rayon::current_num_threads(),
        solved,
        interrupted,
        reason: (!solved).then(|| format!("verification failed: {verification:?}")),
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
        },
        q,
        t: Some(t),
        interpolation: Some(interpolation.name().into()),
        verification,
        history,
        topp,
        ends: Some(spline.ends().into()),
    })
}

/// The `timing` method: times the configuration sequence `configs` (knots) under the
/// problem's limits with [`time_path`] (GA time optimizer or TOPP, knot insertion when the
/// spline motion collides) and returns the verified result.
pub fn time_configurations(
    problem: &PlanningProblem,
    configs: &[Vec<f64>],
    params: &TimeOptimizerParams,
    seed: u64,
    cancel: Option<Arc<AtomicBool>>,
) -> Result<PlanResult> {
    let control = RunControl {
        seed,
        cancel,
        ..RunControl::default()
    };
    time_path(problem, configs, params, &control)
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
    let path = crate::path::plan_path(problem, path_params, control)?;
    if !path.solved {
        return Ok(PlanResult {
            method: "indirect".into(),
            ..path
        });
    }
    let knots = subdivide_path(
        &decimate_path(problem, &path.q, timing_params.decimation_tolerance)?,
        timing_params.knot_spacing,
    )?;
    // One deadline for the plan: the timing gets what the path left (when nothing is left,
    // only its initial population, final scaling and verification run).
    let mut r = time_path(problem, &knots, timing_params, &control.remaining(t0))?;
    if !r.solved && !r.interrupted && knots.len() < path.q.len() && !control.expired(t0) {
        let full = time_path(problem, &path.q, timing_params, &control.remaining(t0))?;
        if full.solved {
            r = full;
        }
    }
    r.method = "indirect".into();
    r.interrupted |= path.interrupted;
    // The convergence history of the path GA (the time optimizer's is in its own run).
    r.history = path.history;
    r.metrics.t_c = t0.elapsed().as_secs_f64();
    Ok(r)
}
