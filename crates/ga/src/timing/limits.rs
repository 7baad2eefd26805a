//! Limit evaluation and feasibility scaling of a timed clamped spline.
//!
//! # Limits and how they are measured
//! * Joint velocity, acceleration and jerk: **exact**, from the per-segment maxima of
//!   [`ClampedSpline::segment_maxima`] (closed form, nothing can be missed).
//! * Joint torque `|τ_i| ≤ τ_max,i`, joint power `|τ_i q̇_i| ≤ P_max,i` and energy
//!   `E = ∫₀ᵀ Σ_i |τ_i q̇_i| dt ≤ E_max` (the mechanical work the actuators deliver, counting
//!   braking as spent energy): from the inverse dynamics (RNEA, eq. 2.30–2.38) on a **time
//!   grid** of `samples_per_segment` equal steps per spline segment, knots included; the
//!   energy integral is the trapezoid rule on that grid.
//!
//! # What the grid can miss
//! Between two samples `δ` apart a torque can exceed the larger sampled value by at most
//! `δ/2 · max|τ̇|` (the Lipschitz bound of a C¹ function between two points where it is
//! known). [`verify_timing`] reports, for each dynamic limit, the estimate
//! `bound = δ/2 · max_k |τ_{k+1} − τ_k| / δ` (the largest sampled slope, relative to the limit)
//! next to the peak ratio, so that `peak_ratio + bound` bounds the ratio between samples to
//! first order. The optimizer enforces the dynamic limits on its grid, then re-checks on a
//! grid `verify_factor` times finer and, if that finer grid shows a violation, re-scales with
//! the finer samples (so the returned timing meets every limit on the fine grid exactly).
//!
//! # Feasibility scaling (uniform time scaling)
//! Multiplying every interval by `λ` keeps the geometric path and gives `q̇ → q̇/λ`,
//! `q̈ → q̈/λ²`, `q⃛ → q⃛/λ³` at corresponding points. So for kinematic limits the minimal
//! feasible scale is exact and closed form: `λ* = max(ρ_v, ρ_a^{1/2}, ρ_j^{1/3})` with `ρ` the
//! peak/limit ratios at `λ = 1`. For torques, `τ(λ) = (τ(1) − g(q))/λ² + g(q)` at each sample,
//! so each sample and joint gives its own closed-form minimal scale (`+∞` when gravity alone
//! exceeds the limit); the torque `λ*` is their maximum. Power and energy are not monotone in
//! `λ` in general; they are handled by a bisection on `λ` (assuming feasibility persists for
//! larger `λ`, which the final verification checks).

#![allow(clippy::needless_range_loop)] // index loops mirror the per-joint formulas

use crate::problem::Limits;
use crate::timing::ClampedSpline;
use pumaga_core::dynamics::{self, Data};
use pumaga_core::{Error, Model, Result};
use serde::{Deserialize, Serialize};

/// Relative tolerance with which a limit counts as met (`peak ≤ (1 + LIMIT_TOL) · limit`).
pub const LIMIT_TOL: f64 = 1e-9;

/// The outcome of checking one limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LimitCheck {
    /// "velocity", "acceleration", "jerk", "torque", "power" or "energy".
    pub name: String,
    /// `peak_ratio ≤ 1 + LIMIT_TOL`.
    pub ok: bool,
    /// Largest `|value| / limit` over joints and time (for energy: `E / E_max`).
    pub peak_ratio: f64,
    /// For sampled limits: first-order bound on how much the ratio can exceed `peak_ratio`
    /// between samples (see the module docs); 0 for the exact kinematic limits.
    pub between_samples_bound: f64,
}

/// Evaluates limits on a [`ClampedSpline`] and computes its minimal feasible time scale.
/// Immutable and shareable; scratch memory lives in a [`LimitScratch`].
#[derive(Debug, Clone)]
pub struct LimitEvaluator<'m> {
    model: Option<&'m Model>,
    limits: Limits,
    dof: usize,
    samples_per_segment: usize,
}

/// Scratch memory of a [`LimitEvaluator`]: dynamics `Data` and the per-sample inertial
/// torques `τ(1) − g`, gravity torques `g` and velocities `q̇(1)`. Buffers grow on first use
/// and are then reused (no allocation for splines of the same size).
#[derive(Debug, Clone)]
pub struct LimitScratch {
    data: Option<Data>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
    grav: Vec<f64>,
    /// Sample times (λ = 1).
    st: Vec<f64>,
    sqd: Vec<f64>,
    sa: Vec<f64>,
    sg: Vec<f64>,
    /// Scale terms `log λ_k` (see [`LimitEvaluator::log_scale_terms`]).
    pub terms: Vec<f64>,
}

impl<'m> LimitEvaluator<'m> {
    /// An evaluator for `dof` joints. `model` is required when torque, power or energy are
    /// limited; `samples_per_segment` (≥ 1) sets the time grid of the dynamic limits.
    pub fn new(
        model: Option<&'m Model>,
        limits: &Limits,
        dof: usize,
        samples_per_segment: usize,
    ) -> Result<Self> {
        limits.validate(dof)?;
        let dynamic = limits.torque.is_some() || limits.power.is_some() || limits.energy.is_some();
        if dynamic {
            match model {
                None => {
                    return Err(Error::invalid(
                        "model",
                        "None",
                        "torque, power and energy limits need a robot model",
                    ))
                }
                Some(m) if m.dof() != dof => {
                    return Err(Error::WrongLength {
                        field: "model.joints".into(),
                        expected: dof,
                        got: m.dof(),
                    })
                }
                _ => {}
            }
        }
        if samples_per_segment == 0 {
            return Err(Error::invalid(
                "samples_per_segment",
                0,
                "must be at least 1",
            ));
        }
        if limits.is_empty() {
            return Err(Error::invalid(
                "limits",
                "none",
                "a minimum-time problem needs at least one limit",
            ));
        }
        Ok(LimitEvaluator {
            model: if dynamic { model } else { None },
            limits: limits.clone(),
            dof,
            samples_per_segment,
        })
    }

    /// The limits.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// True when torque, power or energy are limited (RNEA sampling needed).
    pub fn has_dynamic(&self) -> bool {
        self.model.is_some()
    }

    /// Time-grid steps per segment of the dynamic limits.
    pub fn samples_per_segment(&self) -> usize {
        self.samples_per_segment
    }

    /// The same evaluator on a grid `factor` times finer.
    pub fn refined(&self, factor: usize) -> Self {
        let mut e = self.clone();
        e.samples_per_segment = self.samples_per_segment * factor.max(1);
        e
    }

    /// The same evaluator with the dynamic limits (torque, power, energy) reduced by the
    /// fraction `margin`: a timing scaled to meet them on the grid keeps that margin for what
    /// the grid misses between its samples (τ is smooth in time: between samples Δt apart it
    /// exceeds the larger neighbouring sample by at most Δt²/8 · max|τ̈|). The kinematic
    /// limits are evaluated exactly and keep their values.
    pub fn with_dynamic_margin(&self, margin: f64) -> Self {
        let mut e = self.clone();
        let f = 1.0 - margin.clamp(0.0, 0.5);
        let shrink = |v: &mut Option<Vec<f64>>| {
            if let Some(v) = v {
                v.iter_mut().for_each(|x| *x *= f);
            }
        };
        shrink(&mut e.limits.torque);
        shrink(&mut e.limits.power);
        if let Some(x) = &mut e.limits.energy {
            *x *= f;
        }
        e
    }

    /// Scratch memory for this evaluator.
    pub fn scratch(&self) -> LimitScratch {
        let n = self.dof;
        LimitScratch {
            data: self.model.map(Data::new),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            tau: vec![0.0; n],
            grav: vec![0.0; n],
            st: Vec::new(),
            sqd: Vec::new(),
            sa: Vec::new(),
            sg: Vec::new(),
            terms: Vec::new(),
        }
    }

    /// Samples the inverse dynamics of `spline` on the time grid into `ws` (2 RNEA calls per
    /// sample: full torque and gravity torque).
    fn sample_dynamics(&self, spline: &ClampedSpline, ws: &mut LimitScratch) {
        let Some(model) = self.model else { return };
        let dof = self.dof;
        let s = self.samples_per_segment;
        let count = spline.segments() * s + 1;
        ws.st.resize(count, 0.0);
        ws.sqd.resize(count * dof, 0.0);
        ws.sa.resize(count * dof, 0.0);
        ws.sg.resize(count * dof, 0.0);
        let t = spline.knot_times();
        let data = ws
            .data
            .as_mut()
            .expect("dynamic evaluator has dynamics data");
        for k in 0..count {
            let (j, r) = (k / s, k % s);
            let tk = if j == spline.segments() {
                spline.duration()
            } else {
                t[j] + (t[j + 1] - t[j]) * r as f64 / s as f64
            };
            ws.st[k] = tk;
            spline.evaluate_qva(tk, &mut ws.q, &mut ws.qd, &mut ws.qdd);
            dynamics::rnea_unchecked(model, data, &ws.q, &ws.qd, &ws.qdd, &mut ws.tau);
            dynamics::gravity_torques_unchecked(model, data, &ws.q, &mut ws.grav);
            let row = k * dof..(k + 1) * dof;
            ws.sqd[row.clone()].copy_from_slice(&ws.qd);
            for i in 0..dof {
                ws.sa[k * dof + i] = ws.tau[i] - ws.grav[i];
            }
            ws.sg[row].copy_from_slice(&ws.grav);
        }
    }

    /// Fills `ws.terms` with `log λ_k` for every closed-form constraint term `k` (velocity,
    /// acceleration, jerk per segment and joint; torque per sample and joint): the timing
    /// scaled by `λ` meets term `k` iff `λ ≥ λ_k`. Returns `log λ*` over those terms
    /// (`+∞` if some term can never be met, `−∞` if there is no term). Power and energy are
    /// not included (see [`LimitEvaluator::min_scale`]).
    pub fn log_scale_terms(&self, spline: &ClampedSpline, ws: &mut LimitScratch) -> f64 {
        let dof = self.dof;
        ws.terms.clear();
        let lim = &self.limits;
        for j in 0..spline.segments() {
            for i in 0..dof {
                let m = spline.segment_maxima(j, i);
                if let Some(v) = &lim.velocity {
                    ws.terms.push((m.velocity / v[i]).ln());
                }
                if let Some(a) = &lim.acceleration {
                    ws.terms.push(0.5 * (m.acceleration / a[i]).ln());
                }
                if let Some(jl) = &lim.jerk {
                    ws.terms.push((m.jerk / jl[i]).ln() / 3.0);
                }
            }
        }
        if self.model.is_some() {
            self.sample_dynamics(spline, ws);
            if let Some(tl) = &lim.torque {
                let count = ws.st.len();
                for k in 0..count {
                    for i in 0..dof {
                        let a = ws.sa[k * dof + i];
                        let g = ws.sg[k * dof + i];
                        ws.terms.push(torque_log_scale(a, g, tl[i]));
                    }
                }
            }
        }
        ws.terms.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// Minimal uniform time scale `λ*` such that the spline with intervals `λ h` meets every
    /// limit (on the grid, for the dynamic ones). Closed form for velocity, acceleration,
    /// jerk and torque; bisection for power and energy. `+∞` when no scale is feasible
    /// (e.g. gravity alone exceeds a torque limit).
    pub fn min_scale(&self, spline: &ClampedSpline, ws: &mut LimitScratch) -> f64 {
        let lt = self.log_scale_terms(spline, ws);
        let mut lam = lt.exp();
        if !lam.is_finite() && lt > 0.0 {
            return f64::INFINITY;
        }
        if self.limits.power.is_some() || self.limits.energy.is_some() {
            lam = self.power_energy_scale(spline, ws, lam);
        }
        lam
    }

    /// Power and energy at scale `lam` from the samples in `ws` (returns the largest ratio).
    fn power_energy_ratio(&self, ws: &LimitScratch, lam: f64) -> f64 {
        let dof = self.dof;
        let w = 1.0 / (lam * lam);
        let mut ratio: f64 = 0.0;
        let mut energy = 0.0;
        let mut prev = 0.0;
        for k in 0..ws.st.len() {
            let mut sum = 0.0;
            for i in 0..dof {
                let tau = ws.sa[k * dof + i] * w + ws.sg[k * dof + i];
                // |τ(λ) q̇(λ)| with q̇(λ) = q̇(1)/λ.
                let p = (tau * ws.sqd[k * dof + i]).abs();
                if let Some(pl) = &self.limits.power {
                    ratio = ratio.max(p / lam / pl[i]);
                }
                sum += p;
            }
            // E(λ) = ∫ Σ|τ(λ) q̇(1)/λ| λ dt₁ = ∫ Σ|τ(λ) q̇(1)| dt₁ (trapezoid on the grid).
            if k > 0 {
                energy += 0.5 * (sum + prev) * (ws.st[k] - ws.st[k - 1]);
            }
            prev = sum;
        }
        if let Some(e) = self.limits.energy {
            ratio = ratio.max(energy / e);
        }
        ratio
    }

    /// Smallest `λ ≥ lo` meeting the power and energy limits (bisection, assumes that
    /// feasibility persists for larger λ). `ws` must hold the samples of `spline`.
    fn power_energy_scale(&self, spline: &ClampedSpline, ws: &mut LimitScratch, lo: f64) -> f64 {
        if self.model.is_none() {
            return lo;
        }
        if ws.st.is_empty() {
            self.sample_dynamics(spline, ws);
        }
        let mut lo = if lo > 0.0 && lo.is_finite() { lo } else { 1e-6 };
        if self.power_energy_ratio(ws, lo) <= 1.0 {
            return lo;
        }
        let mut hi = lo * 2.0;
        let mut tries = 0;
        while self.power_energy_ratio(ws, hi) > 1.0 {
            lo = hi;
            hi *= 2.0;
            tries += 1;
            if tries > 60 {
                return f64::INFINITY;
            }
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if self.power_energy_ratio(ws, mid) > 1.0 {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-13 * hi {
                break;
            }
        }
        hi
    }

    /// Peak ratios of every limit for the spline as timed (λ = 1): exact for the kinematic
    /// limits, on this evaluator's grid for the dynamic ones.
    pub fn check(&self, spline: &ClampedSpline, ws: &mut LimitScratch) -> Vec<LimitCheck> {
        let mut out = Vec::new();
        let dof = self.dof;
        let lim = &self.limits;
        let (mut v, mut a, mut j) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        spline.max_abs(&mut v, &mut a, &mut j);
        for (name, peaks, l) in [
            ("velocity", &v, &lim.velocity),
            ("acceleration", &a, &lim.acceleration),
            ("jerk", &j, &lim.jerk),
        ] {
            if let Some(l) = l {
                let r = peaks.iter().zip(l).map(|(p, l)| p / l).fold(0.0, f64::max);
                out.push(check(name, r, 0.0));
            }
        }
        if self.model.is_some() {
            self.sample_dynamics(spline, ws);
            out.extend(dynamic_checks(lim, dof, &ws.st, &ws.sqd, &ws.sa, &ws.sg));
        }
        out
    }
}

fn check(name: &str, r: f64, bound: f64) -> LimitCheck {
    LimitCheck {
        name: name.into(),
        ok: r <= 1.0 + LIMIT_TOL,
        peak_ratio: r,
        between_samples_bound: bound,
    }
}

/// Torque, power and energy checks at λ = 1 from samples (inertial part `sa`, gravity `sg`).
fn dynamic_checks(
    lim: &Limits,
    dof: usize,
    st: &[f64],
    sqd: &[f64],
    sa: &[f64],
    sg: &[f64],
) -> Vec<LimitCheck> {
    let mut out = Vec::new();
    let count = st.len();
    let tau = |k: usize, i: usize| sa[k * dof + i] + sg[k * dof + i];
    if let Some(tl) = &lim.torque {
        let (mut r, mut slope): (f64, f64) = (0.0, 0.0);
        for k in 0..count {
            for i in 0..dof {
                r = r.max(tau(k, i).abs() / tl[i]);
                if k > 0 {
                    slope = slope.max((tau(k, i) - tau(k - 1, i)).abs() / tl[i] * 0.5);
                }
            }
        }
        out.push(check("torque", r, slope));
    }
    if let Some(pl) = &lim.power {
        let (mut r, mut slope): (f64, f64) = (0.0, 0.0);
        for k in 0..count {
            for i in 0..dof {
                let p = tau(k, i) * sqd[k * dof + i];
                r = r.max(p.abs() / pl[i]);
                if k > 0 {
                    let pp = tau(k - 1, i) * sqd[(k - 1) * dof + i];
                    slope = slope.max((p - pp).abs() / pl[i] * 0.5);
                }
            }
        }
        out.push(check("power", r, slope));
    }
    if let Some(el) = lim.energy {
        let mut e = 0.0;
        let mut prev = 0.0;
        for k in 0..count {
            let sum: f64 = (0..dof).map(|i| (tau(k, i) * sqd[k * dof + i]).abs()).sum();
            if k > 0 {
                e += 0.5 * (sum + prev) * (st[k] - st[k - 1]);
            }
            prev = sum;
        }
        out.push(check("energy", e / el, 0.0));
    }
    out
}

/// `log λ_k` of one torque sample: the smallest scale with `|a/λ² + g| ≤ L`.
#[inline]
fn torque_log_scale(a: f64, g: f64, l: f64) -> f64 {
    if g.abs() > l {
        return f64::INFINITY;
    }
    if a == 0.0 {
        return f64::NEG_INFINITY;
    }
    let den = l - g * a.signum();
    if den <= 0.0 {
        return f64::INFINITY;
    }
    0.5 * (a.abs() / den).ln()
}

/// Verifies a timed spline against `limits` by dense sampling, independently of the closed
/// forms: `samples_per_segment` equal steps per segment (knots and segment interiors), where
/// the velocity, acceleration, jerk and (with `model`) RNEA torque, power and energy are
/// evaluated. Kinematic peaks found this way are ≤ the exact per-segment maxima.
pub fn verify_timing(
    spline: &ClampedSpline,
    model: Option<&Model>,
    limits: &Limits,
    samples_per_segment: usize,
) -> Result<Vec<LimitCheck>> {
    let dof = spline.dof();
    limits.validate(dof)?;
    let s = samples_per_segment.max(1);
    let count = spline.segments() * s + 1;
    let t = spline.knot_times();
    let (mut q, mut qd, mut qdd, mut jk) = (
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
    );
    let (mut vp, mut ap, mut jp) = (vec![0.0f64; dof], vec![0.0f64; dof], vec![0.0f64; dof]);
    let dynamic = limits.torque.is_some() || limits.power.is_some() || limits.energy.is_some();
    let model = if dynamic {
        Some(model.ok_or_else(|| {
            Error::invalid(
                "model",
                "None",
                "torque, power and energy limits need a model",
            )
        })?)
    } else {
        None
    };
    let mut data = model.map(Data::new);
    let (mut st, mut sqd, mut sa, mut sg) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut tau, mut grav) = (vec![0.0; dof], vec![0.0; dof]);
    for k in 0..count {
        let (j, r) = (k / s, k % s);
        let tk = if j == spline.segments() {
            spline.duration()
        } else {
            t[j] + (t[j + 1] - t[j]) * r as f64 / s as f64
        };
        spline.evaluate(tk, &mut q, &mut qd, &mut qdd, &mut jk);
        for i in 0..dof {
            vp[i] = vp[i].max(qd[i].abs());
            ap[i] = ap[i].max(qdd[i].abs());
            jp[i] = jp[i].max(jk[i].abs());
        }
        // Jerk is constant per segment: also sample just before each knot so the last
        // segment's jerk is seen.
        if r == 0 && j > 0 {
            let tm = t[j] - 1e-9 * (t[j] - t[j - 1]);
            spline.evaluate(tm, &mut q, &mut qd, &mut qdd, &mut jk);
            for i in 0..dof {
                jp[i] = jp[i].max(jk[i].abs());
            }
            spline.evaluate(tk, &mut q, &mut qd, &mut qdd, &mut jk);
        }
        if let (Some(m), Some(d)) = (model, data.as_mut()) {
            dynamics::rnea(m, d, &q, &qd, &qdd, &mut tau)?;
            dynamics::gravity_torques(m, d, &q, &mut grav)?;
            st.push(tk);
            sqd.extend_from_slice(&qd);
            sa.extend(tau.iter().zip(&grav).map(|(t, g)| t - g));
            sg.extend_from_slice(&grav);
        }
    }
    let mut out = Vec::new();
    for (name, peaks, l) in [
        ("velocity", &vp, &limits.velocity),
        ("acceleration", &ap, &limits.acceleration),
        ("jerk", &jp, &limits.jerk),
    ] {
        if let Some(l) = l {
            let r = peaks.iter().zip(l).map(|(p, l)| p / l).fold(0.0, f64::max);
            out.push(check(name, r, 0.0));
        }
    }
    if dynamic {
        out.extend(dynamic_checks(limits, dof, &st, &sqd, &sa, &sg));
    }
    Ok(out)
}
