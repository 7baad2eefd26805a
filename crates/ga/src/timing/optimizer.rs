//! GA time optimizer of a clamped-spline trajectory (thesis §3.4.2, eq. 3.37–3.39, Table 3.9).
//!
//! Given the configurations `q^0 … q^n` of a path, find the time intervals `h_0 … h_{n−1}`
//! of the clamped cubic spline through them (eq. 3.13–3.36) minimising the total time
//! `T = Σ h_j` subject to the [`Limits`].
//!
//! # Method
//! * **Genes** are the time intervals (one real gene per segment, §3.4.2 "Chromosome").
//!   Because a uniform time scaling `h → λ h` keeps the path and scales the limits in closed
//!   form ([`super::limits`]), each chromosome is read as an interval *shape*: its objective is
//!   the scaled total time `λ*(h) · Σ h`, the shortest feasible timing with that shape. Every
//!   individual is therefore feasible after scaling, and the genomes are kept normalised to
//!   `Σ h = 1`.
//! * **Selection**: roulette wheel (the engine's default, §3.4.2 "Selection").
//! * **Crossover** (eq. 3.37–3.39): `arr_j = RV(0, c)·[RV(0, c) − RV(0, c)]` with
//!   `c = crossover_spread` (the thesis' `t_j,max`, dimensionless here because the genes are
//!   normalised; default 3, from a 10-seed comparison on the Tse & Wang data with the GA
//!   alone: mean 17.48 s with c = 3, 17.87 s with c = 2, 20.9 s with c = 1), `Bro_j = arr_j Dad_j + (1 − arr_j) Mom_j`, `Sis_j = arr_j Mom_j +
//!   (1 − arr_j) Dad_j`; genes are kept above `min_interval_fraction / n`.
//! * **Mutation** (§3.4.2): one random gene `j`,
//!   `gene_j += RV(0, m)·[RV(0, m) − RV(0, m)]`, with `m = mutation_spread · t_j,max` and
//!   `t_j,max` the creation bound of gene `j`.
//! * **Islands with migration**: the engine's [`IslandGa`] with [`GaParams`] (Table 3.9 by
//!   default: popsize 30, numpop 3, ngen 150, pcross 0.95, pmut 0.05, nmig 7,
//!   nReplacement 5).
//! * **Local refinement** of the GA's island bests (optional, on by default): BFGS on the
//!   log-intervals of a smoothed objective `log Σ h + μ log Σ_k exp(log λ_k / μ)` (log-sum-exp
//!   of the closed-form constraint terms of [`LimitEvaluator::log_scale_terms`], a smooth
//!   upper bound of `log T` within `μ log K`), with `μ` decreasing from 3·10⁻² to 10⁻⁵;
//!   gradients by central differences. Every candidate is scored by its exact scaled time
//!   and the best exact one is kept, so refinement never makes the GA's result worse.
//! * **Joint position range**: a chromosome whose spline leaves a joint's position range
//!   ([`spline_within_range`], closed form) is infeasible (objective `+∞`); uniform scaling
//!   keeps the geometric path, so no time scale can repair it.
//! * `t_TOPP` of the returned path is computed ([`topp_time`]) and reported with
//!   `t_e / t_TOPP`.
//! * The returned timing is scaled to feasibility on a grid `verify_factor` times finer than
//!   the optimisation grid and verified by dense sampling ([`verify_timing`]).
//!
//! Deterministic for a seed whatever the number of rayon threads (the engine is, and the
//! refinement is sequential).

use crate::control::RunControl;
use crate::engine::{GaParams, GaProblem, GaRng, Offspring};
use crate::problem::Limits;
use crate::timing::limits::{verify_timing, LimitCheck, LimitEvaluator, LimitScratch};
use crate::timing::robot::{topp_time, ToppOptions};
use crate::timing::{ClampedSpline, SplineEnds};
use pumaga_core::{Error, Model, Result};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// End conditions of the spline (scenario-file form of [`SplineEnds`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndConditions {
    /// Zero end velocities (thesis eq. 3.19).
    #[default]
    ZeroVelocity,
    /// Zero end velocities and accelerations; knots 1 and n−1 become free (Lin–Chang–Luh).
    ZeroVelocityAcceleration,
}

impl From<EndConditions> for SplineEnds {
    fn from(e: EndConditions) -> Self {
        match e {
            EndConditions::ZeroVelocity => SplineEnds::ZeroVelocity,
            EndConditions::ZeroVelocityAcceleration => SplineEnds::ZeroVelocityAcceleration,
        }
    }
}

impl From<SplineEnds> for EndConditions {
    fn from(e: SplineEnds) -> Self {
        match e {
            SplineEnds::ZeroVelocity => EndConditions::ZeroVelocity,
            SplineEnds::ZeroVelocityAcceleration => EndConditions::ZeroVelocityAcceleration,
        }
    }
}

/// How a timed configuration sequence is interpolated in time (`[planner.timing]
/// interpolation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// `Topp` when the problem limits only velocity, acceleration and torque (the shorter
    /// time, in a fraction of the GA's compute time), else `ClampedCubic`
    /// ([`Interpolation::for_limits`]).
    #[default]
    Auto,
    /// The clamped cubic spline timed by the GA time optimizer (§3.4): continuous
    /// acceleration, every limit (jerk, power, energy included).
    ClampedCubic,
    /// The time-optimal parameterisation (TOPP-RA) of the spline path through the same
    /// configurations: shortest time, discontinuous acceleration; velocity, acceleration and
    /// torque limits only.
    Topp,
}

impl Interpolation {
    /// The name in scenarios and `result.json`: "auto", "clamped_cubic" or "topp".
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Auto => "auto",
            Interpolation::ClampedCubic => "clamped_cubic",
            Interpolation::Topp => "topp",
        }
    }

    /// The interpolation used under `limits`: `Auto` resolved (TOPP-RA handles velocity,
    /// acceleration and torque limits, not jerk, power or energy), the others as they are.
    pub fn for_limits(self, limits: &crate::Limits) -> Interpolation {
        match self {
            Interpolation::Auto
                if limits.jerk.is_none() && limits.power.is_none() && limits.energy.is_none() =>
            {
                Interpolation::Topp
            }
            Interpolation::Auto => Interpolation::ClampedCubic,
            other => other,
        }
    }
}

/// Fraction by which the final feasibility scaling reduces the torque, power and energy
/// limits (see [`LimitEvaluator::with_dynamic_margin`]): the returned timing then also meets
/// the true limits between the grid's samples (e.g. on the 2001 samples of the metrics).
pub const DYNAMIC_LIMIT_MARGIN: f64 = 1e-3;

/// Parameters of the time optimizer. Every field has a default; unknown fields are an error.
/// `preset = "thesis"` replaces `ga` by the thesis' Table 3.9 values and turns the local
/// refinement off (the plain GA of §3.4.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeOptimizerParams {
    /// `None` or `"thesis"`.
    pub preset: Option<String>,
    /// GA parameters (defaults: Table 3.9).
    pub ga: GaParams,
    /// Spline end conditions.
    pub ends: EndConditions,
    /// `c` of eq. 3.37 (blend weights `arr ∈ [−c², c²]`).
    pub crossover_spread: f64,
    /// Mutation step relative to a gene's creation bound `t_j,max`.
    pub mutation_spread: f64,
    /// Smallest gene, as a fraction of the mean gene.
    pub min_interval_fraction: f64,
    /// Run the local refinement of the GA's island bests.
    pub refine: bool,
    /// How many distinct island bests are refined (best first).
    pub refine_starts: usize,
    /// Budget of objective evaluations per refined start.
    pub refine_evaluations: usize,
    /// Time-grid steps per segment for torque, power and energy during optimisation.
    pub samples_per_segment: usize,
    /// The final feasibility scaling and the verification use a grid this many times finer.
    pub verify_factor: usize,
    /// Also compute the TOPP bound `t_TOPP` of the returned path ([`topp_time`] under the
    /// velocity, acceleration and torque limits; jerk, power and energy only lengthen the
    /// optimum, so it stays a lower bound).
    pub topp_bound: bool,
    /// Grid intervals of that TOPP (and of the `topp` interpolation).
    pub topp_grid_intervals: usize,
    /// Timing of the configurations: the spline GA (`clamped_cubic`) or TOPP-RA (`topp`).
    pub interpolation: Interpolation,
    /// `topp` interpolation: relative safety margin on the limits given to TOPP-RA (which
    /// meets them exactly only at its grid points); the dense check is against the true
    /// limits, and the margin is multiplied by 4 (up to 4 times) while it fails.
    pub topp_margin: f64,
    /// Knot decimation of a planned path before timing (the `indirect` method; not applied
    /// to the knots of a `timing` scenario): a configuration is dropped when the joint-space
    /// chord that replaces it is collision-free and passes within this distance (radians,
    /// Euclidean in joint space) of it. 0 keeps every configuration.
    pub decimation_tolerance: f64,
    /// After decimation (same methods), chords longer than this (radians, Euclidean in joint
    /// space) are split into equal parts, so the spline has evenly spread interior knots.
    /// 0 splits nothing.
    pub knot_spacing: f64,
    /// Rounds of knot insertion when the spline motion collides (each round inserts the
    /// midpoint of the joint-linear chord of every colliding segment and re-times).
    pub knot_insertion_rounds: usize,
}

impl Default for TimeOptimizerParams {
    fn default() -> Self {
        TimeOptimizerParams {
            preset: None,
            ga: GaParams::default(),
            ends: EndConditions::ZeroVelocity,
            crossover_spread: 3.0,
            mutation_spread: 0.5,
            min_interval_fraction: 1e-3,
            refine: true,
            refine_starts: 3,
            refine_evaluations: 20_000,
            samples_per_segment: 16,
            verify_factor: 8,
            topp_bound: true,
            topp_grid_intervals: 2000,
            interpolation: Interpolation::Auto,
            topp_margin: 1e-3,
            decimation_tolerance: 0.02,
            knot_spacing: 0.0,
            knot_insertion_rounds: 8,
        }
    }
}

impl TimeOptimizerParams {
    /// The thesis' configuration: Table 3.9 GA, no refinement.
    pub fn thesis() -> Self {
        TimeOptimizerParams {
            preset: Some("thesis".into()),
            ..Default::default()
        }
        .resolved()
        .expect("thesis preset is valid")
    }

    /// Applies the preset and validates every field.
    pub fn resolved(&self) -> Result<Self> {
        let mut p = self.clone();
        match p.preset.as_deref() {
            None => {}
            Some("thesis") => {
                p.ga = GaParams::default();
                p.refine = false;
            }
            Some(other) => {
                return Err(Error::invalid(
                    "preset",
                    other,
                    "unknown preset (known: \"thesis\")",
                ))
            }
        }
        p.ga.validate()?;
        let positive = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(name, v, "must be a positive finite number"))
            }
        };
        positive("crossover_spread", p.crossover_spread)?;
        positive("mutation_spread", p.mutation_spread)?;
        positive("min_interval_fraction", p.min_interval_fraction)?;
        positive("topp_margin", p.topp_margin)?;
        if p.topp_margin >= 0.5 {
            return Err(Error::invalid(
                "topp_margin",
                p.topp_margin,
                "must be below 0.5",
            ));
        }
        for (name, v) in [
            ("decimation_tolerance", p.decimation_tolerance),
            ("knot_spacing", p.knot_spacing),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    name,
                    v,
                    "must be a finite number >= 0 (radians)",
                ));
            }
        }
        if p.min_interval_fraction >= 1.0 {
            return Err(Error::invalid(
                "min_interval_fraction",
                p.min_interval_fraction,
                "must be below 1",
            ));
        }
        for (name, v) in [
            ("samples_per_segment", p.samples_per_segment),
            ("verify_factor", p.verify_factor),
            ("topp_grid_intervals", p.topp_grid_intervals),
        ] {
            if v == 0 {
                return Err(Error::invalid(name, 0, "must be at least 1"));
            }
        }
        Ok(p)
    }
}

/// The result of [`optimize_timing`].
#[derive(Debug, Clone)]
pub struct TimingResult {
    /// Time intervals `h_j`, seconds (feasible: already scaled).
    pub intervals: Vec<f64>,
    /// Knot times `t_0 = 0 … t_n`, seconds.
    pub knot_times: Vec<f64>,
    /// Total time `t_e = Σ h_j`, seconds.
    pub total_time: f64,
    /// Best scaled total time of the GA alone (before refinement), seconds.
    pub ga_time: f64,
    /// The timed spline.
    pub spline: ClampedSpline,
    /// Dense-sampling verification of every limit.
    pub limits: Vec<LimitCheck>,
    /// TOPP bound of the same geometric path (`None` when not requested or when no
    /// velocity, acceleration or torque limit is set).
    pub t_topp: Option<f64>,
    /// `t_e / t_TOPP`.
    pub te_over_ttopp: Option<f64>,
    /// Per generation, each island's best scaled total time (Graph 3.8).
    pub history: Vec<Vec<f64>>,
    /// GA generations run.
    pub generations: u64,
    /// Objective evaluations (GA and refinement).
    pub evaluations: u64,
    /// True when the run was cancelled (the best timing so far is returned).
    pub interrupted: bool,
    /// Compute time, seconds.
    pub t_c: f64,
}

impl TimingResult {
    /// True when every limit passed the verification.
    pub fn verified(&self) -> bool {
        self.limits.iter().all(|c| c.ok)
    }
}

/// The time-optimisation problem as an engine [`GaProblem`] (genes = normalised intervals).
pub struct TimeOptimizer<'m> {
    knots: Vec<f64>,
    dof: usize,
    segments: usize,
    ends: SplineEnds,
    evaluator: LimitEvaluator<'m>,
    /// Creation bounds `t_j,max` of the normalised genes.
    tmax: Vec<f64>,
    /// Position range `(min, max)` of each joint (from the model): a spline that leaves it
    /// is infeasible at every time scale (scaling keeps the geometric path).
    range: Option<Vec<(f64, f64)>>,
    params: TimeOptimizerParams,
}

/// True when every joint of `spline` stays within `range` over the whole motion: each
/// segment's cubic is checked at its ends and at the interior roots of its derivative
/// (closed form, no sampling).
pub fn spline_within_range(spline: &ClampedSpline, range: &[(f64, f64)]) -> bool {
    let h = spline.intervals();
    for (j, &hj) in h.iter().enumerate() {
        for (i, &(lo, hi)) in range.iter().enumerate().take(spline.dof()) {
            let [a, b, c, d] = spline.coefficients(j, i);
            let at = |t: f64| a + t * (b + t * (c + t * d));
            let ok = |v: f64| v >= lo && v <= hi;
            if !ok(at(0.0)) || !ok(at(hj)) {
                return false;
            }
            // Roots of b + 2c t + 3d t² in (0, h_j).
            let (qa, qb, qc) = (3.0 * d, 2.0 * c, b);
            let mut roots = [f64::NAN; 2];
            if qa.abs() < 1e-300 {
                if qb.abs() > 1e-300 {
                    roots[0] = -qc / qb;
                }
            } else {
                let disc = qb * qb - 4.0 * qa * qc;
                if disc >= 0.0 {
                    let sq = disc.sqrt();
                    roots = [(-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa)];
                }
            }
            if roots.iter().any(|&t| t > 0.0 && t < hj && !ok(at(t))) {
                return false;
            }
        }
    }
    true
}

/// Per-island scratch of [`TimeOptimizer`].
pub struct TimeScratch {
    spline: ClampedSpline,
    limits: LimitScratch,
    buf: Vec<f64>,
    mom: Vec<f64>,
    dad: Vec<f64>,
}

impl<'m> TimeOptimizer<'m> {
    /// Builds the problem; checks knots, limits and parameters.
    pub fn new(
        knots: &[Vec<f64>],
        model: Option<&'m Model>,
        limits: &Limits,
        params: &TimeOptimizerParams,
    ) -> Result<Self> {
        let params = params.resolved()?;
        let ends: SplineEnds = params.ends.into();
        let n1 = knots.len();
        if n1 < 2 {
            return Err(Error::invalid(
                "knots",
                n1,
                "need at least 2 configurations",
            ));
        }
        let dof = knots[0].len();
        let mut flat = Vec::with_capacity(n1 * dof);
        for (j, k) in knots.iter().enumerate() {
            if k.len() != dof {
                return Err(Error::WrongLength {
                    field: format!("knots[{j}]"),
                    expected: dof,
                    got: k.len(),
                });
            }
            flat.extend_from_slice(k);
        }
        let segments = n1 - 1;
        // Validates knots (finite, enough for the end conditions).
        ClampedSpline::from_flat(&flat, dof, &vec![1.0; segments], ends)?;
        let evaluator = LimitEvaluator::new(model, limits, dof, params.samples_per_segment)?;
        // t_j,max: twice the normalised "distance" of segment j (largest joint displacement,
        // over the velocity limit when there is one).
        let mut d: Vec<f64> = (0..segments)
            .map(|j| {
                (0..dof)
                    .map(|i| {
                        let dq = (flat[(j + 1) * dof + i] - flat[j * dof + i]).abs();
                        match &limits.velocity {
                            Some(v) => dq / v[i],
                            None => dq,
                        }
                    })
                    .fold(0.0, f64::max)
            })
            .collect();
        let total: f64 = d.iter().sum();
        let floor = 0.05 / segments as f64;
        for x in &mut d {
            *x = if total > 0.0 {
                *x / total
            } else {
                1.0 / segments as f64
            }
            .max(floor)
                * 2.0;
        }
        let range = model.map(|m| {
            m.joints
                .iter()
                .map(|j| (j.limits.min, j.limits.max))
                .collect()
        });
        Ok(TimeOptimizer {
            knots: flat,
            dof,
            segments,
            ends,
            evaluator,
            tmax: d,
            range,
            params,
        })
    }

    /// Number of genes (segments).
    pub fn genes(&self) -> usize {
        self.segments
    }

    /// The limit evaluator.
    pub fn evaluator(&self) -> &LimitEvaluator<'m> {
        &self.evaluator
    }

    /// Minimal feasible scale `λ*` of the intervals `h` (`+∞` if infeasible at any scale,
    /// e.g. when the spline leaves a joint's position range).
    pub fn scale(&self, ws: &mut TimeScratch, h: &[f64]) -> f64 {
        if ws.spline.refit(h).is_err() {
            return f64::INFINITY;
        }
        if let Some(r) = &self.range {
            if !spline_within_range(&ws.spline, r) {
                return f64::INFINITY;
            }
        }
        self.evaluator.min_scale(&ws.spline, &mut ws.limits)
    }

    /// Scaled total time `λ*(h) Σ h`.
    pub fn scaled_time(&self, ws: &mut TimeScratch, h: &[f64]) -> f64 {
        let lam = self.scale(ws, h);
        let t = lam * h.iter().sum::<f64>();
        if t.is_finite() {
            t
        } else {
            f64::INFINITY
        }
    }

    fn clamp_normalise(&self, g: &mut [f64]) {
        let n = g.len() as f64;
        let floor = self.params.min_interval_fraction / n;
        let mut sum = 0.0;
        for x in g.iter_mut() {
            if !(x.is_finite() && *x >= floor) {
                *x = floor;
            }
            sum += *x;
        }
        for x in g.iter_mut() {
            *x /= sum;
        }
    }

    /// Smoothed log-objective for the refinement (module docs); `y` = log-intervals.
    fn smooth(&self, ws: &mut TimeScratch, y: &[f64], mu: f64) -> f64 {
        for (b, &v) in ws.buf.iter_mut().zip(y) {
            *b = v.exp();
        }
        if ws.spline.refit(&ws.buf).is_err() {
            return f64::INFINITY;
        }
        let sum: f64 = ws.buf.iter().sum();
        let m = self.evaluator.log_scale_terms(&ws.spline, &mut ws.limits);
        if !m.is_finite() {
            return f64::INFINITY;
        }
        let lse: f64 = ws.limits.terms.iter().map(|&t| ((t - m) / mu).exp()).sum();
        let mut f = m + mu * lse.ln();
        let lim = self.evaluator.limits();
        if lim.power.is_some() || lim.energy.is_some() {
            // Non-smooth part: the exact power/energy scale.
            let lam = self.evaluator.min_scale(&ws.spline, &mut ws.limits);
            f = f.max(lam.ln());
        }
        sum.ln() + f
    }

    /// BFGS on the smoothed objective from the normalised genome `h0`; returns the best exact
    /// scaled time found and writes its intervals into `best`.
    fn refine_from(
        &self,
        ws: &mut TimeScratch,
        h0: &[f64],
        best: &mut Vec<f64>,
        evals: &mut u64,
        control: &RunControl,
    ) -> f64 {
        let expired = || control.should_stop();
        let n = self.segments;
        let mut y: Vec<f64> = h0.iter().map(|h| h.ln()).collect();
        best.clear();
        best.extend_from_slice(h0);
        let mut best_t = self.scaled_time(ws, h0);
        *evals += 1;
        if n < 2 {
            return best_t;
        }
        let budget = self.params.refine_evaluations as u64;
        let start_evals = *evals;
        let mut g = vec![0.0; n];
        let mut g_new = vec![0.0; n];
        let mut y_new = vec![0.0; n];
        let mut p = vec![0.0; n];
        let mut hinv = vec![0.0; n * n];
        let (mut sv, mut dv, mut hd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut h = vec![0.0; n];
        let eps = 1e-7;
        let grad = |this: &Self, ws: &mut TimeScratch, y: &mut [f64], mu: f64, g: &mut [f64]| {
            for k in 0..n {
                let y0 = y[k];
                y[k] = y0 + eps;
                let fp = this.smooth(ws, y, mu);
                y[k] = y0 - eps;
                let fm = this.smooth(ws, y, mu);
                y[k] = y0;
                g[k] = (fp - fm) / (2.0 * eps);
            }
        };
        for &mu in &[3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5] {
            if *evals - start_evals >= budget || expired() {
                break;
            }
            let mut f = self.smooth(ws, &y, mu);
            if !f.is_finite() {
                break;
            }
            grad(self, ws, &mut y, mu, &mut g);
            *evals += 1 + 2 * n as u64;
            hinv.fill(0.0);
            for k in 0..n {
                hinv[k * n + k] = mu.max(1e-3);
            }
            for _iter in 0..500 {
                if *evals - start_evals >= budget || expired() {
                    break;
                }
                // p = −H g
                for r in 0..n {
                    p[r] = -(0..n).map(|c| hinv[r * n + c] * g[c]).sum::<f64>();
                }
                let mut slope: f64 = p.iter().zip(&g).map(|(a, b)| a * b).sum();
                if slope >= 0.0 {
                    hinv.fill(0.0);
                    for k in 0..n {
                        hinv[k * n + k] = mu.max(1e-3);
                        p[k] = -mu.max(1e-3) * g[k];
                    }
                    slope = p.iter().zip(&g).map(|(a, b)| a * b).sum();
                }
                if slope.abs() < 1e-16 {
                    break;
                }
                // Backtracking Armijo line search.
                let mut step = 1.0;
                let mut f_new = f64::INFINITY;
                for _ in 0..40 {
                    for k in 0..n {
                        y_new[k] = y[k] + step * p[k];
                    }
                    f_new = self.smooth(ws, &y_new, mu);
                    *evals += 1;
                    if f_new <= f + 1e-4 * step * slope {
                        break;
                    }
                    step *= 0.5;
                }
                if f_new.is_nan() || f_new > f + 1e-4 * step * slope {
                    break;
                }
                grad(self, ws, &mut y_new, mu, &mut g_new);
                *evals += 2 * n as u64;
                // BFGS update of the inverse Hessian.
                for k in 0..n {
                    sv[k] = y_new[k] - y[k];
                    dv[k] = g_new[k] - g[k];
                }
                let sd: f64 = sv.iter().zip(&dv).map(|(a, b)| a * b).sum();
                if sd > 1e-18 {
                    for r in 0..n {
                        hd[r] = (0..n).map(|c| hinv[r * n + c] * dv[c]).sum();
                    }
                    let dhd: f64 = dv.iter().zip(&hd).map(|(a, b)| a * b).sum();
                    let rho = 1.0 / sd;
                    for r in 0..n {
                        for c in 0..n {
                            hinv[r * n + c] += (1.0 + dhd * rho) * rho * sv[r] * sv[c]
                                - rho * (hd[r] * sv[c] + sv[r] * hd[c]);
                        }
                    }
                }
                let improvement = f - f_new;
                y.copy_from_slice(&y_new);
                g.copy_from_slice(&g_new);
                f = f_new;
                if improvement < 1e-13 {
                    break;
                }
            }
            // Exact score of this level's point, normalised and held above the GA's floor
            // `min_interval_fraction / n` (the log-space descent can otherwise drive an end
            // interval to ~1e-300, which Lin–Chang–Luh ends allow: the spline then cannot be
            // rebuilt from its knot times).
            for (b, &v) in h.iter_mut().zip(&y) {
                *b = v.exp();
            }
            let s: f64 = h.iter().sum();
            if s.is_finite() && s > 0.0 {
                for b in h.iter_mut() {
                    *b /= s;
                }
            }
            self.clamp_normalise(&mut h);
            let t = self.scaled_time(ws, &h);
            *evals += 1;
            if t < best_t {
                best_t = t;
                best.clear();
                best.extend_from_slice(&h);
            }
        }
        best_t
    }
}

impl GaProblem for TimeOptimizer<'_> {
    type Genome = Vec<f64>;
    type Scratch = TimeScratch;

    fn scratch(&self) -> TimeScratch {
        let spline =
            ClampedSpline::from_flat(&self.knots, self.dof, &vec![1.0; self.segments], self.ends)
                .expect("knots validated in TimeOptimizer::new");
        TimeScratch {
            spline,
            limits: self.evaluator.scratch(),
            buf: vec![0.0; self.segments],
            mom: vec![0.0; self.segments],
            dad: vec![0.0; self.segments],
        }
    }

    /// Genes drawn uniformly in `(0, t_j,max]` (§3.4.2 "Chromosome"), then normalised.
    fn create(&self, _ws: &mut TimeScratch, rng: &mut GaRng) -> Option<Vec<f64>> {
        let mut g: Vec<f64> = self
            .tmax
            .iter()
            .map(|&m| m * (1.0 - rng.random::<f64>()))
            .collect();
        self.clamp_normalise(&mut g);
        Some(g)
    }

    fn evaluate(&self, ws: &mut TimeScratch, genome: &Vec<f64>) -> f64 {
        self.scaled_time(ws, genome)
    }

    /// Eq. 3.37–3.39.
    fn crossover(
        &self,
        ws: &mut TimeScratch,
        mom: &Vec<f64>,
        dad: &Vec<f64>,
        kid1: &mut Vec<f64>,
        kid2: &mut Vec<f64>,
        rng: &mut GaRng,
    ) -> Offspring {
        let n = self.segments;
        ws.mom.copy_from_slice(mom);
        ws.dad.copy_from_slice(dad);
        self.clamp_normalise(&mut ws.mom);
        self.clamp_normalise(&mut ws.dad);
        kid1.clear();
        kid2.clear();
        let c = self.params.crossover_spread;
        for j in 0..n {
            let arr =
                rng.random_range(0.0..c) * (rng.random_range(0.0..c) - rng.random_range(0.0..c));
            kid1.push(arr * ws.dad[j] + (1.0 - arr) * ws.mom[j]);
            kid2.push(arr * ws.mom[j] + (1.0 - arr) * ws.dad[j]);
        }
        self.clamp_normalise(kid1);
        self.clamp_normalise(kid2);
        Offspring::Two
    }

    /// §3.4.2 mutation of one random gene.
    fn mutate(&self, _ws: &mut TimeScratch, genome: &mut Vec<f64>, rng: &mut GaRng) -> bool {
        let j = rng.random_range(0..genome.len());
        let m = self.params.mutation_spread * self.tmax[j];
        let step = rng.random_range(0.0..m) * (rng.random_range(0.0..m) - rng.random_range(0.0..m));
        genome[j] += step;
        self.clamp_normalise(genome);
        true
    }
}

/// Minimum-time timing of the clamped spline through `knots` under `limits` by the island GA
/// of §3.4.2 plus refinement (see the module docs). `model` is needed for torque, power and
/// energy limits. `control` seeds the GA and reports its progress (phase "timing"); its
/// cancel flag stops the GA between generations (the best timing so far is then scaled and
/// returned with `interrupted = true`) and stops the refinement; at its deadline the GA,
/// which always completes its initial population, starts no further generation and the
/// refinement keeps its best exact point so far. The final feasibility scaling and the
/// dense verification always run, so the returned timing is always verified.
pub fn optimize_timing(
    knots: &[Vec<f64>],
    model: Option<&Model>,
    limits: &Limits,
    params: &TimeOptimizerParams,
    control: &RunControl,
) -> Result<TimingResult> {
    let start = Instant::now();
    let problem = TimeOptimizer::new(knots, model, limits, params)?;
    let prm = &problem.params;
    let res = control.island_ga(&problem, prm.ga, "timing", false).run()?;
    let interrupted = res.termination == crate::engine::Termination::Cancelled;
    let mut ws = problem.scratch();
    let mut evaluations = res.evaluations;
    let mut best_h = res.best.clone();
    let mut best_t = res.best_objective;
    let ga_time = best_t;
    if prm.refine && !interrupted {
        // Distinct island bests, best first.
        let mut starts: Vec<&crate::engine::Individual<Vec<f64>>> =
            res.island_best.iter().collect();
        starts.sort_by(|a, b| a.objective.total_cmp(&b.objective));
        starts.dedup_by(|a, b| a.genome == b.genome);
        let mut cand = Vec::new();
        for s in starts.iter().take(prm.refine_starts.max(1)) {
            if control.should_stop() {
                break;
            }
            let t = problem.refine_from(&mut ws, &s.genome, &mut cand, &mut evaluations, control);
            if t < best_t {
                best_t = t;
                best_h.clone_from(&cand);
            }
        }
    }
    if !best_t.is_finite() {
        return Err(Error::invalid(
            "limits",
            limits.names().join(", "),
            "no timing of this path meets the limits (e.g. gravity alone exceeds a torque \
             limit, or every spline tried leaves a joint's position range)",
        ));
    }
    // Final feasibility scaling on the fine grid, with the dynamic limits reduced by
    // DYNAMIC_LIMIT_MARGIN for what the grid misses between samples, then dense verification
    // against the true limits.
    let fine = problem
        .evaluator
        .refined(prm.verify_factor)
        .with_dynamic_margin(DYNAMIC_LIMIT_MARGIN);
    let mut fws = fine.scratch();
    ws.spline.refit(&best_h)?;
    let lam = fine.min_scale(&ws.spline, &mut fws);
    if !lam.is_finite() || lam <= 0.0 {
        return Err(Error::invalid(
            "limits",
            lam,
            "the feasibility scale of the best timing is not finite",
        ));
    }
    let intervals: Vec<f64> = best_h.iter().map(|h| h * lam).collect();
    ws.spline.refit(&intervals)?;
    let checks = verify_timing(
        &ws.spline,
        model,
        limits,
        prm.samples_per_segment * prm.verify_factor,
    )?;
    if let Some(bad) = checks.iter().find(|c| !c.ok) {
        // Cannot happen by construction (the scale was computed on the verification grid);
        // never return an infeasible timing.
        return Err(Error::OutsideLimits {
            reason: format!(
                "best timing fails the {} limit on dense sampling (peak ratio {})",
                bad.name, bad.peak_ratio
            ),
        });
    }
    let t_topp = if prm.topp_bound
        && (limits.velocity.is_some() || limits.acceleration.is_some() || limits.torque.is_some())
    {
        let opts = ToppOptions {
            grid_intervals: prm.topp_grid_intervals,
            ends: prm.ends.into(),
            ..ToppOptions::default()
        };
        topp_time(knots, &intervals, model, limits, &opts)
            .ok()
            .map(|t| t.duration)
    } else {
        None
    };
    Ok(TimingResult {
        t_topp,
        te_over_ttopp: t_topp.map(|t| ws.spline.duration() / t),
        knot_times: ws.spline.knot_times().to_vec(),
        total_time: ws.spline.duration(),
        intervals,
        ga_time,
        spline: ws.spline.clone(),
        limits: checks,
        history: res.history,
        generations: res.generations,
        evaluations,
        interrupted,
        t_c: start.elapsed().as_secs_f64(),
    })
}
