//! TOPP of a robot path: the time-optimal parameterisation (TOPP-RA, [`Topp`]) of the
//! geometric path of a clamped spline under the joint velocity, acceleration and torque
//! limits, with the torques from `pumaga_core::dynamics`.
//!
//! The path is the spline through the given configurations with the given interval shape
//! (the same geometric curve the time optimizer retimes), parameterised either by the
//! spline's own time ([`PathParameter::SplineTime`]) or by its joint-space arc length
//! ([`PathParameter::ArcLength`], the default). The arc-length parameter keeps `|q'| = 1`,
//! which avoids the vanishing `q'` of the spline-time parameter at the rest ends (where the
//! greedy forward pass of TOPP-RA needs its look-ahead, see [`super::topp`]).
//!
//! The result ([`ToppTiming`]) has discontinuous accelerations (bang–bang `s̈`); it serves as
//! the bound `t_TOPP` every timed result is compared with (`t_e / t_TOPP`), and as a timing
//! method of its own. Jerk, power and energy limits are not handled by TOPP here (they are
//! ignored; TOPP's jerk is unbounded). The returned parameterisation is verified by sampling
//! the joint velocities, accelerations and RNEA torques on a dense time grid.

use crate::problem::Limits;
use crate::timing::limits::{LimitCheck, LIMIT_TOL};
use crate::timing::EndConditions;
use crate::timing::{ClampedSpline, Discretization, Parameterization, PathGrid, SplineEnds, Topp};
use pumaga_core::dynamics::{self, Data};
use pumaga_core::nalgebra::Vector3;
use pumaga_core::{Error, Model, Result};
use serde::{Deserialize, Serialize};

/// Parameter of the geometric path given to TOPP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathParameter {
    /// The spline's own time (`q' = q̇`, `q'' = q̈`).
    SplineTime,
    /// Joint-space arc length `s = ∫ |q̇| dt` (`|q'| = 1`).
    #[default]
    ArcLength,
}

/// Options of [`topp_time`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToppOptions {
    /// Number of grid intervals over the whole path (uniform in the path parameter).
    pub grid_intervals: usize,
    /// Path parameter.
    pub parameter: PathParameter,
    /// Constraint discretisation of TOPP-RA (default: first-order interpolation, whose
    /// between-grid-point violations are second order in the step; on the Tse & Wang spline
    /// under velocity and acceleration limits the sampled peak ratio is ≈ 1.03 with
    /// collocation's ≈ 1.17 at 1000 intervals).
    pub discretization: Discretization,
    /// Number of time samples of the verification.
    pub verify_samples: usize,
    /// End conditions of the spline through the knots.
    pub ends: SplineEnds,
}

impl Default for ToppOptions {
    fn default() -> Self {
        ToppOptions {
            grid_intervals: 2000,
            parameter: PathParameter::ArcLength,
            discretization: Discretization::Interpolation,
            verify_samples: 4000,
            ends: SplineEnds::ZeroVelocity,
        }
    }
}

/// The geometric path of a spline under a chosen parameter (arc-length table included).
#[derive(Debug, Clone)]
pub struct SplinePath {
    spline: ClampedSpline,
    parameter: PathParameter,
    /// Arc-length table: times and cumulative lengths.
    tt: Vec<f64>,
    ll: Vec<f64>,
    /// Speed `|q̇|` at the table times (the slopes `dt/ds = 1/|q̇|` of the cubic Hermite guess).
    vv: Vec<f64>,
}

/// Arc-length table entries per spline segment (knot `j` is entry `j · ARC_PER_SEGMENT`).
const ARC_PER_SEGMENT: usize = 64;

const GAUSS: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

impl SplinePath {
    /// The path of `spline` parameterised by `parameter` (at most 64 joints).
    pub fn new(spline: ClampedSpline, parameter: PathParameter) -> Result<Self> {
        let dof = spline.dof();
        if dof > 64 {
            return Err(Error::invalid("dof", dof, "at most 64 joints"));
        }
        let mut p = SplinePath {
            spline,
            parameter,
            tt: Vec::new(),
            ll: Vec::new(),
            vv: Vec::new(),
        };
        if parameter == PathParameter::ArcLength {
            let per = ARC_PER_SEGMENT;
            let t = p.spline.knot_times().to_vec();
            p.tt.push(0.0);
            p.ll.push(0.0);
            for j in 0..p.spline.segments() {
                for k in 1..=per {
                    let tb = t[j] + (t[j + 1] - t[j]) * k as f64 / per as f64;
                    let ta = *p.tt.last().unwrap();
                    let l = p.length(ta, tb);
                    p.ll.push(p.ll.last().unwrap() + l);
                    p.tt.push(tb);
                }
            }
            let tt = std::mem::take(&mut p.tt);
            p.vv = tt.iter().map(|&t| p.speed(t)).collect();
            p.tt = tt;
        }
        Ok(p)
    }

    fn speed(&self, t: f64) -> f64 {
        self.spline.speed(t)
    }

    /// ∫_a^b |q̇| dt by 3-point Gauss–Legendre (a, b within one spline segment).
    fn length(&self, a: f64, b: f64) -> f64 {
        let (m, r) = (0.5 * (a + b), 0.5 * (b - a));
        GAUSS
            .iter()
            .map(|&(x, w)| w * self.speed(m + r * x))
            .sum::<f64>()
            * r
    }

    /// The spline whose geometric path this is.
    pub fn spline(&self) -> &ClampedSpline {
        &self.spline
    }

    /// The path parameter.
    pub fn parameter(&self) -> PathParameter {
        self.parameter
    }

    /// End of the path parameter (duration or arc length).
    pub fn end(&self) -> f64 {
        match self.parameter {
            PathParameter::SplineTime => self.spline.duration(),
            PathParameter::ArcLength => *self.ll.last().unwrap_or(&0.0),
        }
    }

    /// Spline time at path parameter `s`.
    pub fn time_at(&mut self, s: f64) -> f64 {
        match self.parameter {
            PathParameter::SplineTime => s,
            PathParameter::ArcLength => {
                let s = s.clamp(0.0, self.end());
                let m = self.ll[1..]
                    .partition_point(|&l| l < s)
                    .min(self.ll.len() - 2);
                let (t0, t1, l0, l1) = (self.tt[m], self.tt[m + 1], self.ll[m], self.ll[m + 1]);
                let (v0, v1) = (self.vv[m], self.vv[m + 1]);
                let h = l1 - l0;
                let mut t = if h <= 0.0 || h.is_nan() {
                    t0
                } else if v0 > 1e-9 && v1 > 1e-9 {
                    // Cubic Hermite in s through (l0, t0), (l1, t1) with slopes 1/|q̇|: close
                    // enough that Newton's first check usually passes.
                    let x = (s - l0) / h;
                    let (x2, x3) = (x * x, x * x * x);
                    let guess = (2.0 * x3 - 3.0 * x2 + 1.0) * t0
                        + (x3 - 2.0 * x2 + x) * h / v0
                        + (-2.0 * x3 + 3.0 * x2) * t1
                        + (x3 - x2) * h / v1;
                    guess.clamp(t0, t1)
                } else {
                    t0 + (t1 - t0) * (s - l0) / h
                };
                // Newton on the arc length, to round-off.
                let tol = 1e-14 * self.end().max(1.0);
                for _ in 0..6 {
                    let err = l0 + self.length(t0, t) - s;
                    if err.abs() <= tol {
                        break;
                    }
                    let v = self.speed(t);
                    if v <= 1e-12 {
                        break;
                    }
                    t = (t - err / v).clamp(t0, t1);
                }
                t
            }
        }
    }

    /// `q(s)`, `q'(s)`, `q''(s)` into the buffers (each of length `dof`). With the arc-length
    /// parameter `q' = q̇/|q̇|` and `q'' = (q̈ − (q̇·q̈/|q̇|²) q̇)/|q̇|²`; at the rest ends, where
    /// `|q̇| = 0`, the derivatives are taken `10⁻⁷ T` inside (the curvature of a general
    /// spline grows like `s^{-1/2}` there, but it enters TOPP multiplied by `ṡ² → 0`).
    pub fn eval(&mut self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        let t = self.time_at(s);
        match self.parameter {
            PathParameter::SplineTime => self.spline.evaluate_qva(t, q, dq, ddq),
            PathParameter::ArcLength => {
                self.spline.position(t, q);
                // At the rest ends |q̇| = 0: take the derivatives just inside.
                let tn = self.spline.duration();
                let te = t.clamp(1e-7 * tn, tn * (1.0 - 1e-7));
                let mut qq = [0.0; 64];
                let dof = q.len();
                self.spline.evaluate_qva(te, &mut qq[..dof], dq, ddq);
                let v2: f64 = dq.iter().map(|v| v * v).sum();
                if v2 <= 0.0 {
                    dq.fill(0.0);
                    ddq.fill(0.0);
                    return;
                }
                let proj: f64 = dq.iter().zip(ddq.iter()).map(|(a, b)| a * b).sum::<f64>() / v2;
                let v = v2.sqrt();
                for i in 0..dof {
                    let (d1, d2) = (dq[i], ddq[i]);
                    ddq[i] = (d2 - proj * d1) / v2;
                    dq[i] = d1 / v;
                }
            }
        }
    }
}

/// A TOPP timing of a robot path.
#[derive(Debug, Clone)]
pub struct ToppTiming {
    /// `t_TOPP`, seconds.
    pub duration: f64,
    /// `s(t)` on the grid.
    pub parameterization: Parameterization,
    /// The geometric path (to evaluate joint states with [`ToppTiming::joint_state`]).
    pub path: SplinePath,
    /// Velocity, acceleration and torque peak ratios of the timed motion, sampled on
    /// `verify_samples` equal time steps.
    pub limits: Vec<LimitCheck>,
}

/// A TOPP-timed trajectory in serialisable form (`result.json`'s `topp` field): with the
/// knots it rebuilds the trajectory exactly ([`ToppProfile::timing`]), so that it can be
/// evaluated at any time.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ToppProfile {
    /// Interval shape of the spline path through the knots, seconds of spline time (only the
    /// ratios matter: they fix the geometric curve).
    pub intervals: Vec<f64>,
    /// End conditions of that spline.
    pub ends: EndConditions,
    /// Path parameter of the grid.
    pub parameter: PathParameter,
    /// Grid `s_0 = 0 … s_N` of the path parameter.
    pub s: Vec<f64>,
    /// `x_i = ṡ_i²` at the grid points (0 at both ends); `s̈` is constant between them.
    pub x: Vec<f64>,
}

impl ToppProfile {
    /// Rebuilds the timed trajectory through `knots` (the result's configurations). The
    /// returned timing has no limit checks (`limits` is empty).
    pub fn timing(&self, knots: &[Vec<f64>]) -> Result<ToppTiming> {
        let spline = ClampedSpline::with_ends(knots, &self.intervals, self.ends.into())?;
        let path = SplinePath::new(spline, self.parameter)?;
        let parameterization = Parameterization::from_grid(&self.s, &self.x)?;
        let end = path.end();
        let last = *self.s.last().unwrap_or(&0.0);
        if (last - end).abs() > 1e-9 * end.max(1.0) {
            return Err(Error::invalid(
                "topp.s",
                last,
                format!("the grid must end at the path's end {end}"),
            ));
        }
        Ok(ToppTiming {
            duration: parameterization.duration(),
            parameterization,
            path,
            limits: Vec::new(),
        })
    }
}

impl ToppTiming {
    /// The serialisable profile of this timing.
    pub fn profile(&self) -> ToppProfile {
        let spline = self.path.spline();
        ToppProfile {
            intervals: spline.intervals().to_vec(),
            ends: spline.ends().into(),
            parameter: self.path.parameter(),
            s: self.parameterization.s().to_vec(),
            x: self.parameterization.x().to_vec(),
        }
    }

    /// Time at which the motion passes spline knot `j` (its path parameter on the grid).
    pub fn knot_times(&self) -> Vec<f64> {
        let spline_t = self.path.spline().knot_times().to_vec();
        let p = &self.parameterization;
        spline_t
            .iter()
            .enumerate()
            .map(|(j, &tk)| {
                let sk = match self.path.parameter {
                    PathParameter::SplineTime => tk,
                    PathParameter::ArcLength => self.path.ll[j * ARC_PER_SEGMENT],
                };
                time_of(p, sk)
            })
            .collect()
    }

    /// Joint position, velocity and acceleration at time `t`.
    pub fn joint_state(&mut self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let path = &mut self.path;
        self.parameterization
            .joint_state(t, |s, a, b, c| path.eval(s, a, b, c), q, qd, qdd);
    }
}

/// Time at which the parameterization reaches path parameter `s` (inverse of `s(t)` within
/// the grid interval: `s̈` constant there).
fn time_of(p: &Parameterization, s: f64) -> f64 {
    let grid = p.s();
    let n = grid.len() - 1;
    if s <= grid[0] {
        return 0.0;
    }
    if s >= grid[n] {
        return p.duration();
    }
    let i = grid[1..].partition_point(|&g| g <= s).min(n - 1);
    let (ds, sd, u) = (s - grid[i], p.sd()[i], p.sdd()[i]);
    // ds = sd τ + u τ²/2  ⇒  τ = 2 ds / (sd + sqrt(sd² + 2 u ds)) (stable form).
    let disc = (sd * sd + 2.0 * u * ds).max(0.0);
    let den = sd + disc.sqrt();
    let tau = if den > 0.0 { 2.0 * ds / den } else { 0.0 };
    (p.times()[i] + tau).min(p.times()[i + 1])
}

/// Dense verification of a TOPP timing against `limits` (velocity, acceleration and, with
/// `model`, RNEA torque): every grid interval is sampled at `per_interval + 1` equally spaced
/// times with that interval's own `s̈`, both ends included, so the one-sided values at the
/// grid points (where `s̈`, hence `q̈` and `τ`, jump) are both checked. `between_samples_bound`
/// is half the largest change of a ratio between consecutive samples of one interval (the
/// first-order bound of what the samples can miss; TOPP-RA's first-order interpolation
/// discretisation leaves only second-order violations between its grid points).
pub fn verify_topp(
    timing: &mut ToppTiming,
    model: Option<&Model>,
    limits: &Limits,
    per_interval: usize,
) -> Result<Vec<LimitCheck>> {
    let dof = timing.path.spline().dof();
    limits.validate(dof)?;
    let m = per_interval.max(1);
    let model = match (&limits.torque, model) {
        (Some(_), None) => {
            return Err(Error::invalid(
                "model",
                "None",
                "torque limits need a robot model",
            ))
        }
        (Some(_), Some(md)) => Some(md),
        _ => None,
    };
    let mut data = model.map(Data::new);
    let (mut q, mut dq, mut ddq, mut qd, mut qdd, mut tau) = (
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
    );
    // (peak, bound) for velocity, acceleration, torque; previous sample's ratios.
    let mut peak = [0.0f64; 3];
    let mut bound = [0.0f64; 3];
    let mut prev = vec![[0.0f64; 3]; dof];
    let p = &timing.parameterization;
    let times = p.times().to_vec();
    for i in 0..times.len() - 1 {
        let h = times[i + 1] - times[i];
        for k in 0..=m {
            let (s, sd, u) = p.eval_in(i, h * k as f64 / m as f64);
            timing.path.eval(s, &mut q, &mut dq, &mut ddq);
            for j in 0..dof {
                qd[j] = dq[j] * sd;
                qdd[j] = dq[j] * u + ddq[j] * sd * sd;
            }
            if let (Some(md), Some(d)) = (model, data.as_mut()) {
                dynamics::rnea_unchecked(md, d, &q, &qd, &qdd, &mut tau);
            }
            for j in 0..dof {
                let r = [
                    limits.velocity.as_ref().map_or(0.0, |v| qd[j] / v[j]),
                    limits.acceleration.as_ref().map_or(0.0, |a| qdd[j] / a[j]),
                    limits.torque.as_ref().map_or(0.0, |t| tau[j] / t[j]),
                ];
                for c in 0..3 {
                    peak[c] = peak[c].max(r[c].abs());
                    if k > 0 {
                        bound[c] = bound[c].max(0.5 * (r[c] - prev[j][c]).abs());
                    }
                }
                prev[j] = r;
            }
        }
    }
    let mut out = Vec::new();
    for (c, (name, present)) in [
        ("velocity", limits.velocity.is_some()),
        ("acceleration", limits.acceleration.is_some()),
        ("torque", limits.torque.is_some()),
    ]
    .into_iter()
    .enumerate()
    {
        if present {
            out.push(LimitCheck {
                name: name.into(),
                ok: peak[c] <= 1.0 + LIMIT_TOL,
                peak_ratio: peak[c],
                between_samples_bound: bound[c],
            });
        }
    }
    Ok(out)
}

/// Time-optimal parameterisation (TOPP-RA) of the geometric path of the clamped spline through
/// `knots` with interval shape `intervals`, under the velocity, acceleration and (with `model`)
/// torque limits of `limits` (symmetric, `|τ_i| ≤ τ_max,i`, torques from
/// `dynamics::rnea_with_gravity` with a per-call dynamics `Data`). Jerk, power and energy
/// limits are ignored (see the module docs). Fails when no limit TOPP handles is set, or when
/// the path cannot be followed (e.g. gravity exceeds a torque limit).
pub fn topp_time(
    knots: &[Vec<f64>],
    intervals: &[f64],
    model: Option<&Model>,
    limits: &Limits,
    opts: &ToppOptions,
) -> Result<ToppTiming> {
    let spline = ClampedSpline::with_ends(knots, intervals, opts.ends)?;
    let dof = spline.dof();
    limits.validate(dof)?;
    if limits.velocity.is_none() && limits.acceleration.is_none() && limits.torque.is_none() {
        return Err(Error::invalid(
            "limits",
            "none",
            "TOPP needs a velocity, acceleration or torque limit",
        ));
    }
    if opts.grid_intervals == 0 {
        return Err(Error::invalid("grid_intervals", 0, "must be at least 1"));
    }
    if dof > 64 {
        return Err(Error::invalid("dof", dof, "at most 64 joints"));
    }
    let torque = match (&limits.torque, model) {
        (Some(t), Some(m)) => {
            if m.dof() != dof {
                return Err(Error::WrongLength {
                    field: "model.joints".into(),
                    expected: dof,
                    got: m.dof(),
                });
            }
            Some((t.clone(), m))
        }
        (Some(_), None) => {
            return Err(Error::invalid(
                "model",
                "None",
                "torque limits need a robot model",
            ))
        }
        _ => None,
    };
    let mut path = SplinePath::new(spline, opts.parameter)?;
    let send = path.end();
    if send.is_nan() || send <= 0.0 {
        return Err(Error::invalid(
            "knots",
            "identical",
            "the path has zero length",
        ));
    }
    let grid = PathGrid::uniform(dof, send, opts.grid_intervals, |s, q, a, b| {
        path.eval(s, q, a, b)
    })?;
    let mut topp = Topp::new(grid);
    topp.set_discretization(opts.discretization);
    if let Some(v) = &limits.velocity {
        topp.add_velocity_limits(v)?;
    }
    if let Some(a) = &limits.acceleration {
        topp.add_acceleration_limits(a)?;
    }
    if let Some((tl, m)) = &torque {
        let mut data = Data::new(m);
        let zero = Vector3::zeros();
        let lo: Vec<f64> = tl.iter().map(|t| -t).collect();
        topp.add_torque_limits(&lo, tl, |q, qd, qdd, grav, out| {
            let g = if grav { &m.gravity } else { &zero };
            dynamics::rnea_with_gravity_unchecked(m, &mut data, q, qd, qdd, g, out)
        })?;
    }
    let p = topp.solve()?;
    let duration = p.duration();
    // Verification by sampling.
    let ns = opts.verify_samples.max(2);
    let (mut q, mut qd, mut qdd, mut tau) = (
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
    );
    let mut peaks = [0.0f64; 3];
    let mut data = torque.as_ref().map(|(_, m)| Data::new(m));
    for k in 0..=ns {
        let t = duration * k as f64 / ns as f64;
        p.joint_state(
            t,
            |s, a, b, c| path.eval(s, a, b, c),
            &mut q,
            &mut qd,
            &mut qdd,
        );
        for i in 0..dof {
            if let Some(v) = &limits.velocity {
                peaks[0] = peaks[0].max(qd[i].abs() / v[i]);
            }
            if let Some(a) = &limits.acceleration {
                peaks[1] = peaks[1].max(qdd[i].abs() / a[i]);
            }
        }
        if let (Some((tl, m)), Some(d)) = (&torque, data.as_mut()) {
            dynamics::rnea_unchecked(m, d, &q, &qd, &qdd, &mut tau);
            for i in 0..dof {
                peaks[2] = peaks[2].max(tau[i].abs() / tl[i]);
            }
        }
    }
    let mut checks = Vec::new();
    for (name, present, r) in [
        ("velocity", limits.velocity.is_some(), peaks[0]),
        ("acceleration", limits.acceleration.is_some(), peaks[1]),
        ("torque", torque.is_some(), peaks[2]),
    ] {
        if present {
            checks.push(LimitCheck {
                name: name.into(),
                ok: r <= 1.0 + LIMIT_TOL,
                peak_ratio: r,
                between_samples_bound: 0.0,
            });
        }
    }
    Ok(ToppTiming {
        duration,
        parameterization: p,
        path,
        limits: checks,
    })
}
