//! The rest-to-rest cubic between adjacent configurations (thesis §4.1.2, eq. 4.3–4.8) and
//! its minimum time t_pk under the problem's limits.
//!
//! With `s = t / T ∈ [0, 1]` and `Δq = q^k − q^p`, eq. 4.8 gives
//! `q(s) = q^p + Δq (3s² − 2s³)`, `q̇ = Δq · 6s(1 − s) / T`, `q̈ = Δq · 6(1 − 2s) / T²`:
//! the geometric path is the joint-space segment (so the motion check of the segment is the
//! motion check of the cubic), and because q̇ ∝ 1/T and q̈ ∝ 1/T², the inverse dynamics
//! (eq. 2.30–2.38) split into
//!
//! `τ(s; T) = a(s) / T² + g(q(s))`, with `a(s) = τ(q(s), Δq·6s(1−s), Δq·6(1−2s))` **without
//! gravity** (inertial and velocity-product terms, both ∝ 1/T²) and `g` the gravity torques.
//!
//! So at each sample and joint the torque limit `|τ_i| ≤ τ_max,i` gives the minimal `T` in
//! closed form: `T² ≥ a_i / (τ_max,i − g_i)` when `a_i > 0`, `T² ≥ −a_i / (τ_max,i + g_i)`
//! when `a_i < 0` (infeasible when `|g_i| > τ_max,i`): **exact per sample, two RNEA calls per
//! sample**. Kinematic limits are closed form over the whole step: `max|q̇| = 1.5|Δq|/T`,
//! `max|q̈| = 6|Δq|/T²` (at both ends), `|q⃛| = 12|Δq|/T³`. Joint power
//! `τ_i q̇_i = (a_i/T² + g_i) v_i / T` (v = q̇ at T = 1) is not monotone in T: it is handled by
//! bisection above the torque/kinematic minimum.
//!
//! **Samples.** The planner uses [`MinTimeOptions::samples`] = 8 intervals (9 samples, both
//! ends included) per step during the GA: the ends carry the largest accelerations (`|q̈|` is
//! maximal at s = 0 and 1, where the velocity-product terms vanish) and for a one-increment
//! step M(q) and g(q) change little, so `a(s)` is close to `M Δq · 6(1 − 2s)` plus a
//! velocity-product bump at mid-step — a handful of samples locate its extremes. The returned
//! trajectory is re-timed with 64 intervals per step and a golden-section search of each
//! binding joint's required T² between samples ([`MinTimeOptions::refine`]), and then
//! verified on a dense grid ([`sequence_limit_checks`]). The energy limit is a whole-motion
//! constraint: it is not part of t_pk, only of the verification.

#![allow(clippy::needless_range_loop)] // index loops mirror the per-joint formulas

use crate::problem::Limits;
use crate::sampling::Samples;
use pumaga_core::dynamics::{self, Data};
use pumaga_core::nalgebra::Vector3;
use pumaga_core::{Error, Model, Result};

/// How [`min_time`] samples a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinTimeOptions {
    /// Sampling intervals per step (samples = intervals + 1, ends included).
    pub samples: usize,
    /// Refine each binding joint's torque maximum between samples (golden section).
    pub refine: bool,
}

impl Default for MinTimeOptions {
    fn default() -> Self {
        MinTimeOptions {
            samples: 8,
            refine: false,
        }
    }
}

/// Scratch memory of [`min_time`] (no allocation once sized).
#[derive(Debug, Clone)]
pub struct CubicScratch {
    data: Data,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
    grav: Vec<f64>,
    /// Per sample: a(s), g(q(s)), v(s) (row-major, samples × dof).
    sa: Vec<f64>,
    sg: Vec<f64>,
    sv: Vec<f64>,
}

impl CubicScratch {
    /// Scratch memory for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        CubicScratch {
            data: Data::new(model),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            tau: vec![0.0; n],
            grav: vec![0.0; n],
            sa: Vec::new(),
            sg: Vec::new(),
            sv: Vec::new(),
        }
    }
}

/// Shape functions of eq. 4.8 at `s`: (position fraction, q̇·T/Δq, q̈·T²/Δq).
#[inline]
pub fn shape(s: f64) -> (f64, f64, f64) {
    (
        s * s * (3.0 - 2.0 * s),
        6.0 * s * (1.0 - s),
        6.0 * (1.0 - 2.0 * s),
    )
}

/// Fills `ws.tau` with a(s) (no gravity, T = 1) and `ws.grav` with g(q(s)); `ws.qd` = v(s).
fn split_dynamics(model: &Model, ws: &mut CubicScratch, q0: &[f64], q1: &[f64], s: f64) {
    let (p, v, a) = shape(s);
    for i in 0..q0.len() {
        let d = q1[i] - q0[i];
        ws.q[i] = q0[i] + p * d;
        ws.qd[i] = v * d;
        ws.qdd[i] = a * d;
    }
    dynamics::rnea_with_gravity_unchecked(
        model,
        &mut ws.data,
        &ws.q,
        &ws.qd,
        &ws.qdd,
        &Vector3::zeros(),
        &mut ws.tau,
    );
    dynamics::gravity_torques_unchecked(model, &mut ws.data, &ws.q, &mut ws.grav);
}

/// Minimal T² that joint torque `a / T² + g` needs to stay within `±lim`; +∞ when gravity
/// alone exceeds the limit.
#[inline]
fn torque_t2(a: f64, g: f64, lim: f64) -> f64 {
    if g.abs() > lim {
        return f64::INFINITY;
    }
    let den = if a > 0.0 {
        lim - g
    } else if a < 0.0 {
        lim + g
    } else {
        return 0.0;
    };
    if den <= 0.0 {
        f64::INFINITY
    } else {
        a.abs() / den
    }
}

/// The minimum time t_pk of the rest-to-rest cubic `q0 → q1` (eq. 4.3–4.8) under the
/// velocity, acceleration, jerk, torque and power limits of `limits` (see the module doc);
/// `+∞` when no duration is feasible (gravity exceeds a torque limit on the segment), 0 when
/// `q0 == q1`. `model` is needed for torque and power limits. Allocation-free once `ws` is
/// sized.
pub fn min_time(
    model: &Model,
    limits: &Limits,
    ws: &mut CubicScratch,
    q0: &[f64],
    q1: &[f64],
    opts: &MinTimeOptions,
) -> f64 {
    let n = q0.len();
    let mut t = 0.0f64;
    let kin = |lim: &Option<Vec<f64>>, f: &dyn Fn(f64, f64) -> f64, t: &mut f64| {
        if let Some(l) = lim {
            for i in 0..n {
                let d = (q1[i] - q0[i]).abs();
                if d > 0.0 {
                    *t = t.max(f(d, l[i]));
                }
            }
        }
    };
    kin(&limits.velocity, &|d, l| 1.5 * d / l, &mut t);
    kin(&limits.acceleration, &|d, l| (6.0 * d / l).sqrt(), &mut t);
    kin(&limits.jerk, &|d, l| (12.0 * d / l).cbrt(), &mut t);
    if q0 == q1 {
        return 0.0;
    }
    if limits.torque.is_none() && limits.power.is_none() {
        return t;
    }
    let m = opts.samples.max(1);
    let count = m + 1;
    ws.sa.resize(count * n, 0.0);
    ws.sg.resize(count * n, 0.0);
    ws.sv.resize(count * n, 0.0);
    for k in 0..count {
        split_dynamics(model, ws, q0, q1, k as f64 / m as f64);
        let row = k * n..(k + 1) * n;
        ws.sa[row.clone()].copy_from_slice(&ws.tau);
        ws.sg[row.clone()].copy_from_slice(&ws.grav);
        ws.sv[row].copy_from_slice(&ws.qd);
    }
    if let Some(lim) = &limits.torque {
        let mut t2 = t * t;
        for i in 0..n {
            // This joint's largest requirement and where.
            let (mut best, mut at) = (0.0f64, 0usize);
            for k in 0..count {
                let r = torque_t2(ws.sa[k * n + i], ws.sg[k * n + i], lim[i]);
                if r > best {
                    best = r;
                    at = k;
                }
            }
            if !best.is_finite() {
                return f64::INFINITY;
            }
            if opts.refine && best > 0.0 {
                best = best.max(refine_joint(model, ws, q0, q1, i, lim[i], at, m));
            }
            t2 = t2.max(best);
        }
        t = t2.sqrt();
    }
    if let Some(plim) = &limits.power {
        if t <= 0.0 {
            t = 1e-6;
        }
        let ok = |t: f64, ws: &CubicScratch| -> bool {
            (0..count).all(|k| {
                (0..n).all(|i| {
                    let j = k * n + i;
                    ((ws.sa[j] / (t * t) + ws.sg[j]) * ws.sv[j] / t).abs() <= plim[i]
                })
            })
        };
        if !ok(t, ws) {
            let mut lo = t;
            let mut hi = 2.0 * t;
            let mut tries = 0;
            while !ok(hi, ws) {
                lo = hi;
                hi *= 2.0;
                tries += 1;
                if tries > 60 {
                    return f64::INFINITY;
                }
            }
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if ok(mid, ws) {
                    hi = mid;
                } else {
                    lo = mid;
                }
                if hi - lo <= 1e-12 * hi {
                    break;
                }
            }
            t = hi;
        }
    }
    t
}

/// Golden-section search of joint `i`'s required T² on the sample intervals around sample
/// `at` (of `m` intervals).
#[allow(clippy::too_many_arguments)]
fn refine_joint(
    model: &Model,
    ws: &mut CubicScratch,
    q0: &[f64],
    q1: &[f64],
    i: usize,
    lim: f64,
    at: usize,
    m: usize,
) -> f64 {
    let h = 1.0 / m as f64;
    let mut lo = (at as f64 * h - h).max(0.0);
    let mut hi = (at as f64 * h + h).min(1.0);
    let f = |s: f64, ws: &mut CubicScratch| {
        split_dynamics(model, ws, q0, q1, s);
        torque_t2(ws.tau[i], ws.grav[i], lim)
    };
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = hi - r * (hi - lo);
    let mut x2 = lo + r * (hi - lo);
    let mut f1 = f(x1, ws);
    let mut f2 = f(x2, ws);
    let mut best = f1.max(f2);
    for _ in 0..40 {
        if f1 > f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - r * (hi - lo);
            f1 = f(x1, ws);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + r * (hi - lo);
            f2 = f(x2, ws);
        }
        best = best.max(f1).max(f2);
        if hi - lo < 1e-10 {
            break;
        }
    }
    best
}

/// A sequence of rest-to-rest cubics through `knots` with step durations `durations`
/// (the first-stage trajectory of §4.2, duration eq. 4.15 = Σ t_pk).
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSequence {
    knots: Vec<Vec<f64>>,
    times: Vec<f64>,
}

impl CubicSequence {
    /// Checks lengths, finite values and positive durations (a zero duration is allowed
    /// only for a step that does not move).
    pub fn new(knots: &[Vec<f64>], durations: &[f64]) -> Result<Self> {
        if knots.len() < 2 {
            return Err(Error::invalid("knots", knots.len(), "need at least 2"));
        }
        if durations.len() + 1 != knots.len() {
            return Err(Error::WrongLength {
                field: "durations".into(),
                expected: knots.len() - 1,
                got: durations.len(),
            });
        }
        let n = knots[0].len();
        for (k, q) in knots.iter().enumerate() {
            pumaga_core::error::check_vector(&format!("knots[{k}]"), q, n)?;
        }
        let mut times = vec![0.0];
        for (k, &h) in durations.iter().enumerate() {
            let still = knots[k] == knots[k + 1];
            if !(h.is_finite() && (h > 0.0 || (h == 0.0 && still))) {
                return Err(Error::invalid(
                    format!("durations[{k}]"),
                    h,
                    "must be a positive finite number of seconds",
                ));
            }
            times.push(times[k] + h);
        }
        Ok(CubicSequence {
            knots: knots.to_vec(),
            times,
        })
    }

    /// From knot times `t_0 = 0 … t_n`.
    pub fn from_knot_times(knots: &[Vec<f64>], times: &[f64]) -> Result<Self> {
        let d: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        Self::new(knots, &d)
    }

    /// Total duration Σ t_pk (eq. 4.15).
    pub fn duration(&self) -> f64 {
        *self.times.last().expect("at least two knots")
    }

    /// Knot times.
    pub fn knot_times(&self) -> &[f64] {
        &self.times
    }

    /// The knots.
    pub fn knots(&self) -> &[Vec<f64>] {
        &self.knots
    }

    /// Position, velocity and acceleration at time `t` (clamped to the duration). At a knot
    /// the acceleration is that of the step starting there (it jumps at knots).
    pub fn evaluate_qva(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let (k, s) = self.locate(t);
        self.evaluate_step(k, s, q, qd, qdd);
    }

    /// Step index and fraction of time `t` (clamped to the duration).
    fn locate(&self, t: f64) -> (usize, f64) {
        let t = t.clamp(0.0, self.duration());
        let k = (self.times.partition_point(|&x| x <= t).max(1) - 1).min(self.knots.len() - 2);
        let h = self.times[k + 1] - self.times[k];
        let s = if h > 0.0 {
            ((t - self.times[k]) / h).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (k, s)
    }

    /// State at fraction `s ∈ [0, 1]` of step `k` (s = 1: the end of step k, with its own
    /// deceleration).
    pub fn evaluate_step(&self, k: usize, s: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let h = self.times[k + 1] - self.times[k];
        let (a, b) = (&self.knots[k], &self.knots[k + 1]);
        if h <= 0.0 {
            q.copy_from_slice(a);
            qd.iter_mut().for_each(|x| *x = 0.0);
            qdd.iter_mut().for_each(|x| *x = 0.0);
            return;
        }
        let (p, v, ac) = shape(s);
        for i in 0..a.len() {
            let d = b[i] - a[i];
            q[i] = a[i] + p * d;
            qd[i] = v * d / h;
            qdd[i] = ac * d / (h * h);
        }
    }

    /// Samples every step at `per_step` equal intervals, both ends of every step included
    /// (so a knot appears twice: as the end of one step and the start of the next, with
    /// their different accelerations), with RNEA torques and joint powers.
    pub fn samples(&self, model: &Model, per_step: usize) -> Result<Samples> {
        let per_step = per_step.max(1);
        let mut at = Vec::new();
        for k in 0..self.knots.len() - 1 {
            for j in 0..=per_step {
                at.push((k, j as f64 / per_step as f64));
            }
        }
        self.samples_at(model, &at)
    }

    /// Samples at `n ≥ 2` equally spaced times.
    pub fn samples_uniform(&self, model: &Model, n: usize) -> Result<Samples> {
        if n < 2 {
            return Err(Error::invalid("n", n, "need at least 2 samples"));
        }
        let d = self.duration();
        let at: Vec<(usize, f64)> = (0..n)
            .map(|k| self.locate(d * k as f64 / (n - 1) as f64))
            .collect();
        self.samples_at(model, &at)
    }

    fn samples_at(&self, model: &Model, at: &[(usize, f64)]) -> Result<Samples> {
        let dof = model.dof();
        if self.knots[0].len() != dof {
            return Err(Error::WrongLength {
                field: "knots dof".into(),
                expected: dof,
                got: self.knots[0].len(),
            });
        }
        let mut data = Data::new(model);
        let mut s = Samples::default();
        let (mut q, mut qd, mut qdd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        let (mut tau, mut p) = (vec![0.0; dof], vec![0.0; dof]);
        for &(k, u) in at {
            self.evaluate_step(k, u, &mut q, &mut qd, &mut qdd);
            let t = self.times[k] + u * (self.times[k + 1] - self.times[k]);
            dynamics::rnea(model, &mut data, &q, &qd, &qdd, &mut tau)?;
            dynamics::joint_power(&tau, &qd, &mut p)?;
            s.t.push(t);
            s.q.push(q.clone());
            s.qd.push(qd.clone());
            s.qdd.push(qdd.clone());
            s.tau.push(tau.clone());
            s.power.push(p.clone());
        }
        Ok(s)
    }
}

/// Checks every limit of `limits` on a cubic sequence: velocity, acceleration (exact, closed
/// form per step) and jerk (fails whenever jerk is limited and the acceleration jumps at an
/// intermediate knot, which rest-to-rest cubics do), torque and power on `samples` (see
/// [`CubicSequence::samples`]), energy by the trapezoid rule on them. Returns
/// (name, ok, peak ratio) per limit, tolerance [`crate::timing::limits::LIMIT_TOL`].
pub fn sequence_limit_checks(
    seq: &CubicSequence,
    limits: &Limits,
    samples: &Samples,
) -> Vec<(String, bool, f64)> {
    let tol = 1.0 + crate::timing::limits::LIMIT_TOL;
    let mut out = Vec::new();
    let steps = || {
        seq.knots
            .windows(2)
            .zip(seq.times.windows(2))
            .map(|(q, t)| {
                let h = t[1] - t[0];
                (&q[0], &q[1], h)
            })
    };
    let kin = |lim: &[f64], f: &dyn Fn(f64, f64) -> f64| -> f64 {
        let mut r = 0.0f64;
        for (a, b, h) in steps() {
            for i in 0..a.len() {
                let d = (b[i] - a[i]).abs();
                if d > 0.0 {
                    r = r.max(f(d, h) / lim[i]);
                }
            }
        }
        r
    };
    if let Some(l) = &limits.velocity {
        let r = kin(l, &|d, h| 1.5 * d / h);
        out.push(("velocity".into(), r <= tol, r));
    }
    if let Some(l) = &limits.acceleration {
        let r = kin(l, &|d, h| 6.0 * d / (h * h));
        out.push(("acceleration".into(), r <= tol, r));
    }
    if let Some(l) = &limits.jerk {
        let r = kin(l, &|d, h| 12.0 * d / (h * h * h));
        let jumps = seq.knots.len() > 2;
        out.push((
            "jerk".into(),
            r <= tol && !jumps,
            if jumps { f64::INFINITY } else { r },
        ));
    }
    let peak = |rows: &[Vec<f64>], lim: &[f64]| -> f64 {
        rows.iter()
            .flat_map(|r| r.iter().zip(lim).map(|(x, l)| x.abs() / l))
            .fold(0.0, f64::max)
    };
    if let Some(l) = &limits.torque {
        let r = peak(&samples.tau, l);
        out.push(("torque".into(), r <= tol, r));
    }
    if let Some(l) = &limits.power {
        let r = peak(&samples.power, l);
        out.push(("power".into(), r <= tol, r));
    }
    if let Some(e) = limits.energy {
        let mut w = 0.0;
        for k in 1..samples.t.len() {
            let p0: f64 = samples.power[k - 1].iter().map(|x| x.abs()).sum();
            let p1: f64 = samples.power[k].iter().map(|x| x.abs()).sum();
            w += 0.5 * (p0 + p1) * (samples.t[k] - samples.t[k - 1]);
        }
        out.push(("energy".into(), w / e <= tol, w / e));
    }
    out
}
