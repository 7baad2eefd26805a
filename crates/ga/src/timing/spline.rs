//! Clamped cubic spline through a sequence of configurations (thesis §3.4.1, eq. 3.13–3.36).
//!
//! For every joint `i` the trajectory is the piecewise cubic of eq. 3.13/3.20,
//!
//! `q_i^j(t) = a_i^j + b_i^j (t − t_j) + c_i^j (t − t_j)² + d_i^j (t − t_j)³`, `t ∈ [t_j, t_{j+1}]`,
//!
//! through the knots `q^0 … q^n` at times `t_0 = 0 < t_1 < … < t_n` with intervals
//! `h_j = t_{j+1} − t_j` (eq. 3.23), and with position, velocity and acceleration continuous at
//! the interior knots (property 3 after eq. 3.13).
//!
//! Two sets of end conditions are implemented ([`SplineEnds`]):
//!
//! * [`SplineEnds::ZeroVelocity`] — the thesis' clamped spline, eq. 3.19 with
//!   `q̇(t_0) = q̇(t_n) = 0`. The unknowns are the knot accelerations `M_j = q̈(t_j) = 2 c_j`
//!   (eq. 3.26); the system is the tridiagonal `A x = b` of eq. 3.33–3.36 multiplied by 2, solved
//!   by the Thomas algorithm in O(n). The end accelerations are whatever the system gives.
//! * [`SplineEnds::ZeroVelocityAcceleration`] — the classic Lin–Chang–Luh variant: also
//!   `q̈(t_0) = q̈(t_n) = 0`, paid for by letting the positions of the second knot (`q^1`) and of
//!   the second-to-last knot (`q^{n−1}`) be unknowns. The values given for those two rows are
//!   ignored and replaced by the solved positions ([`ClampedSpline::knot`] returns them). The
//!   end conditions give `q^1 = q^0 + h_0² M_1 / 6` and `q^{n−1} = q^n + h_{n−1}² M_{n−1} / 6`;
//!   substituted into the velocity-continuity equations (eq. 3.33) they keep the system in
//!   `M_1 … M_{n−1}` tridiagonal, again solved in O(n). Needs at least 4 knots.
//!
//! The tridiagonal matrix depends on the intervals only, so it is factored once per
//! [`ClampedSpline::refit`] and applied to every joint's right-hand side. `refit` allocates
//! nothing: the GA time optimizer can call it for every individual.

use pumaga_core::{Error, Result};

/// End conditions of a [`ClampedSpline`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum SplineEnds {
    /// Zero velocity at both ends (thesis eq. 3.19, system eq. 3.34–3.36).
    #[default]
    ZeroVelocity,
    /// Zero velocity and zero acceleration at both ends (Lin–Chang–Luh); the positions of knots
    /// 1 and n−1 become unknowns.
    ZeroVelocityAcceleration,
}

/// Per-segment extreme values of one joint, from [`ClampedSpline::segment_maxima`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SegmentMaxima {
    /// max |q̇| over the segment (closed form: ends and the interior root of q̈).
    pub velocity: f64,
    /// max |q̈| over the segment (q̈ is linear per segment: the larger end value).
    pub acceleration: f64,
    /// |q⃛|, constant on the segment (`6 |d_j|`).
    pub jerk: f64,
}

/// A clamped cubic spline through `n + 1` configurations of `dof` joints (eq. 3.13–3.36).
#[derive(Debug, Clone)]
pub struct ClampedSpline {
    dof: usize,
    ends: SplineEnds,
    /// Knot positions, row-major (n+1)×dof.
    knots: Vec<f64>,
    /// Intervals h_j, length n.
    h: Vec<f64>,
    /// Knot times t_j (t_0 = 0), length n+1.
    t: Vec<f64>,
    /// Knot accelerations M_j = q̈(t_j), row-major (n+1)×dof.
    m: Vec<f64>,
    /// Polynomial coefficients (a, b, c, d) of eq. 3.20, row-major n×dof.
    coef: Vec<[f64; 4]>,
    // Thomas scratch (length n+1): sub, diag, super diagonals and modified super diagonal.
    sub: Vec<f64>,
    diag: Vec<f64>,
    sup: Vec<f64>,
    cp: Vec<f64>,
    denom: Vec<f64>,
    rhs: Vec<f64>,
}

fn check_intervals(intervals: &[f64], expected: usize) -> Result<()> {
    if intervals.len() != expected {
        return Err(Error::WrongLength {
            field: "intervals".into(),
            expected,
            got: intervals.len(),
        });
    }
    for (j, &h) in intervals.iter().enumerate() {
        if !h.is_finite() || h <= 0.0 {
            return Err(Error::invalid(
                format!("intervals[{j}]"),
                h,
                "time intervals must be finite and positive",
            ));
        }
    }
    Ok(())
}

impl ClampedSpline {
    /// Clamped spline with zero end velocities (thesis eq. 3.19) through `knots`
    /// (`n + 1` rows of equal length `dof`, e.g. `&[Vec<f64>]` or `&[[f64; 6]]`) with time
    /// intervals `intervals` (`h_0 … h_{n−1}`, eq. 3.23).
    pub fn new<R: AsRef<[f64]>>(knots: &[R], intervals: &[f64]) -> Result<Self> {
        Self::with_ends(knots, intervals, SplineEnds::ZeroVelocity)
    }

    /// As [`ClampedSpline::new`] with a choice of end conditions.
    pub fn with_ends<R: AsRef<[f64]>>(
        knots: &[R],
        intervals: &[f64],
        ends: SplineEnds,
    ) -> Result<Self> {
        if knots.is_empty() {
            return Err(Error::invalid("knots", 0, "need at least 2 knots"));
        }
        let dof = knots[0].as_ref().len();
        let mut flat = Vec::with_capacity(knots.len() * dof);
        for (j, row) in knots.iter().enumerate() {
            let row = row.as_ref();
            if row.len() != dof {
                return Err(Error::WrongLength {
                    field: format!("knots[{j}]"),
                    expected: dof,
                    got: row.len(),
                });
            }
            flat.extend_from_slice(row);
        }
        Self::from_flat(&flat, dof, intervals, ends)
    }

    /// Spline from a flat row-major `(n + 1) × dof` slice of knots.
    pub fn from_flat(
        knots: &[f64],
        dof: usize,
        intervals: &[f64],
        ends: SplineEnds,
    ) -> Result<Self> {
        if dof == 0 {
            return Err(Error::invalid("dof", 0, "need at least one joint"));
        }
        #[allow(clippy::manual_is_multiple_of)] // is_multiple_of needs Rust 1.87 (MSRV 1.80)
        if knots.len() % dof != 0 {
            return Err(Error::invalid(
                "knots",
                knots.len(),
                format!("flat knot slice length is not a multiple of dof = {dof}"),
            ));
        }
        let count = knots.len() / dof;
        let min = match ends {
            SplineEnds::ZeroVelocity => 2,
            SplineEnds::ZeroVelocityAcceleration => 4,
        };
        if count < min {
            return Err(Error::invalid(
                "knots",
                count,
                format!("need at least {min} knots for {ends:?}"),
            ));
        }
        for (k, &v) in knots.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::invalid(
                    format!("knots[{}][{}]", k / dof, k % dof),
                    v,
                    "must be a finite number",
                ));
            }
        }
        let n = count - 1;
        check_intervals(intervals, n)?;
        let mut s = ClampedSpline {
            dof,
            ends,
            knots: knots.to_vec(),
            h: vec![0.0; n],
            t: vec![0.0; n + 1],
            m: vec![0.0; (n + 1) * dof],
            coef: vec![[0.0; 4]; n * dof],
            sub: vec![0.0; n + 1],
            diag: vec![0.0; n + 1],
            sup: vec![0.0; n + 1],
            cp: vec![0.0; n + 1],
            denom: vec![0.0; n + 1],
            rhs: vec![0.0; n + 1],
        };
        s.refit_unchecked(intervals)?;
        Ok(s)
    }

    /// Re-solves the spline for new time intervals, reusing every buffer (no allocation).
    /// The knots stay as given at construction (for [`SplineEnds::ZeroVelocityAcceleration`]
    /// knots 1 and n−1 are recomputed).
    pub fn refit(&mut self, intervals: &[f64]) -> Result<()> {
        check_intervals(intervals, self.segments())?;
        self.refit_unchecked(intervals)
    }

    fn refit_unchecked(&mut self, intervals: &[f64]) -> Result<()> {
        let n = self.segments();
        self.h.copy_from_slice(intervals);
        self.t[0] = 0.0;
        for j in 0..n {
            self.t[j + 1] = self.t[j] + self.h[j];
        }
        match self.ends {
            SplineEnds::ZeroVelocity => self.solve_zero_velocity()?,
            SplineEnds::ZeroVelocityAcceleration => self.solve_lcl()?,
        }
        self.update_coefficients();
        Ok(())
    }

    /// Factors the tridiagonal system held in sub/diag/sup over indices `lo..=hi` (Thomas).
    fn factor(&mut self, lo: usize, hi: usize) -> Result<()> {
        for k in lo..=hi {
            let d = if k == lo {
                self.diag[k]
            } else {
                self.diag[k] - self.sub[k] * self.cp[k - 1]
            };
            let scale = self.diag[k].abs() + self.sub[k].abs() + self.sup[k].abs();
            if d.abs() <= 1e-14 * scale || !d.is_finite() {
                return Err(Error::Singular {
                    reason: format!("spline system has a zero pivot at knot {k}"),
                });
            }
            self.denom[k] = d;
            self.cp[k] = self.sup[k] / d;
        }
        Ok(())
    }

    /// Solves the factored system for `rhs[lo..=hi]` in place.
    fn substitute(&mut self, lo: usize, hi: usize) {
        for k in lo..=hi {
            let prev = if k == lo {
                0.0
            } else {
                self.sub[k] * self.rhs[k - 1]
            };
            self.rhs[k] = (self.rhs[k] - prev) / self.denom[k];
        }
        for k in (lo..hi).rev() {
            self.rhs[k] -= self.cp[k] * self.rhs[k + 1];
        }
    }

    /// Eq. 3.33–3.36 (times 2, unknowns M_j = 2 c_j), zero end velocities.
    fn solve_zero_velocity(&mut self) -> Result<()> {
        let n = self.segments();
        let dof = self.dof;
        let h = &self.h;
        self.sub[0] = 0.0;
        self.diag[0] = 2.0 * h[0];
        self.sup[0] = h[0];
        for j in 1..n {
            self.sub[j] = h[j - 1];
            self.diag[j] = 2.0 * (h[j - 1] + h[j]);
            self.sup[j] = h[j];
        }
        self.sub[n] = h[n - 1];
        self.diag[n] = 2.0 * h[n - 1];
        self.sup[n] = 0.0;
        self.factor(0, n)?;
        for i in 0..dof {
            let q = |j: usize| self.knots[j * dof + i];
            // Slopes (a^{j+1} − a^j)/h_j; end velocities are zero (eq. 3.36).
            self.rhs[0] = 6.0 * (q(1) - q(0)) / self.h[0];
            for j in 1..n {
                self.rhs[j] =
                    6.0 * ((q(j + 1) - q(j)) / self.h[j] - (q(j) - q(j - 1)) / self.h[j - 1]);
            }
            self.rhs[n] = -6.0 * (q(n) - q(n - 1)) / self.h[n - 1];
            self.substitute(0, n);
            for j in 0..=n {
                self.m[j * dof + i] = self.rhs[j];
            }
        }
        Ok(())
    }

    /// Lin–Chang–Luh: M_0 = M_n = 0, zero end velocities, q^1 and q^{n−1} free.
    fn solve_lcl(&mut self) -> Result<()> {
        let n = self.segments();
        let dof = self.dof;
        // Free knot k: q_k = p_k + g_k M_k, with p_1 = q_0, g_1 = h_0²/6,
        // p_{n−1} = q_n, g_{n−1} = h_{n−1}²/6.
        let g1 = self.h[0] * self.h[0] / 6.0;
        let gl = self.h[n - 1] * self.h[n - 1] / 6.0;
        let gamma = |k: usize| -> f64 {
            if k == 1 {
                g1
            } else if k == n - 1 {
                gl
            } else {
                0.0
            }
        };
        // Equation j (1..n−1): h_{j−1} M_{j−1} + 2(h_{j−1}+h_j) M_j + h_j M_{j+1}
        //   = w_{j,j−1} q_{j−1} + w_{j,j} q_j + w_{j,j+1} q_{j+1}.
        for j in 1..n {
            let (hm, hp) = (self.h[j - 1], self.h[j]);
            let w_prev = 6.0 / hm;
            let w_self = -6.0 / hp - 6.0 / hm;
            let w_next = 6.0 / hp;
            self.sub[j] = if j > 1 {
                hm - w_prev * gamma(j - 1)
            } else {
                0.0
            };
            self.diag[j] = 2.0 * (hm + hp) - w_self * gamma(j);
            self.sup[j] = if j + 1 < n {
                hp - w_next * gamma(j + 1)
            } else {
                0.0
            };
        }
        self.factor(1, n - 1)?;
        for i in 0..dof {
            // Fixed part of each knot position (free knots contribute their anchor p_k).
            let p = |k: usize| -> f64 {
                if k == 1 {
                    self.knots[i]
                } else if k == n - 1 {
                    self.knots[n * dof + i]
                } else {
                    self.knots[k * dof + i]
                }
            };
            for j in 1..n {
                let (hm, hp) = (self.h[j - 1], self.h[j]);
                self.rhs[j] =
                    6.0 / hm * p(j - 1) + (-6.0 / hp - 6.0 / hm) * p(j) + 6.0 / hp * p(j + 1);
            }
            self.substitute(1, n - 1);
            self.m[i] = 0.0;
            self.m[n * dof + i] = 0.0;
            for j in 1..n {
                self.m[j * dof + i] = self.rhs[j];
            }
            let m1 = self.m[dof + i];
            let ml = self.m[(n - 1) * dof + i];
            self.knots[dof + i] = self.knots[i] + g1 * m1;
            self.knots[(n - 1) * dof + i] = self.knots[n * dof + i] + gl * ml;
        }
        Ok(())
    }

    /// Coefficients of eq. 3.20 from knots and knot accelerations: a = q^j, c = M_j/2,
    /// d = (M_{j+1} − M_j)/(6 h_j) (eq. 3.27), b from eq. 3.31.
    fn update_coefficients(&mut self) {
        let dof = self.dof;
        for j in 0..self.segments() {
            let h = self.h[j];
            for i in 0..dof {
                let q0 = self.knots[j * dof + i];
                let q1 = self.knots[(j + 1) * dof + i];
                let m0 = self.m[j * dof + i];
                let m1 = self.m[(j + 1) * dof + i];
                let b = (q1 - q0) / h - h * (2.0 * m0 + m1) / 6.0;
                self.coef[j * dof + i] = [q0, b, 0.5 * m0, (m1 - m0) / (6.0 * h)];
            }
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of segments `n` (knots − 1).
    pub fn segments(&self) -> usize {
        self.h.len()
    }

    /// End conditions in use.
    pub fn ends(&self) -> SplineEnds {
        self.ends
    }

    /// Total duration `t_n = Σ h_j`.
    pub fn duration(&self) -> f64 {
        self.t[self.segments()]
    }

    /// Time intervals `h_j`.
    pub fn intervals(&self) -> &[f64] {
        &self.h
    }

    /// Knot times `t_0 = 0, …, t_n`.
    pub fn knot_times(&self) -> &[f64] {
        &self.t
    }

    /// Knot `j` (for [`SplineEnds::ZeroVelocityAcceleration`], knots 1 and n−1 are the solved
    /// positions).
    pub fn knot(&self, j: usize) -> &[f64] {
        &self.knots[j * self.dof..(j + 1) * self.dof]
    }

    /// Knot accelerations `q̈(t_j) = 2 c_j` (eq. 3.26) of knot `j`.
    pub fn knot_acceleration(&self, j: usize) -> &[f64] {
        &self.m[j * self.dof..(j + 1) * self.dof]
    }

    /// Coefficients `(a, b, c, d)` of eq. 3.20 for segment `j`, joint `i`.
    pub fn coefficients(&self, j: usize, i: usize) -> [f64; 4] {
        self.coef[j * self.dof + i]
    }

    /// Segment index containing `t` and the local time `t − t_j`; `t` is clamped to `[0, t_n]`.
    #[inline]
    pub fn locate(&self, t: f64) -> (usize, f64) {
        let n = self.segments();
        let t = t.clamp(0.0, self.t[n]);
        // Number of interior knots t_1..t_{n-1} that are <= t.
        let j = self.t[1..n].partition_point(|&tk| tk <= t);
        (j, t - self.t[j])
    }

    /// Position, velocity, acceleration and jerk at time `t` (clamped to `[0, t_n]`) into the
    /// caller's buffers (each of length `dof`). Allocation-free.
    #[inline]
    pub fn evaluate(
        &self,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
        jerk: &mut [f64],
    ) {
        let (j, tau) = self.locate(t);
        let row = &self.coef[j * self.dof..(j + 1) * self.dof];
        for (i, &[a, b, c, d]) in row.iter().enumerate() {
            q[i] = a + tau * (b + tau * (c + tau * d));
            qd[i] = b + tau * (2.0 * c + tau * 3.0 * d);
            qdd[i] = 2.0 * c + 6.0 * d * tau;
            jerk[i] = 6.0 * d;
        }
    }

    /// Position, velocity and acceleration at time `t` (clamped to `[0, t_n]`); buffers as in
    /// [`ClampedSpline::evaluate`].
    #[inline]
    pub fn evaluate_qva(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let (j, tau) = self.locate(t);
        let row = &self.coef[j * self.dof..(j + 1) * self.dof];
        for (i, &[a, b, c, d]) in row.iter().enumerate() {
            q[i] = a + tau * (b + tau * (c + tau * d));
            qd[i] = b + tau * (2.0 * c + tau * 3.0 * d);
            qdd[i] = 2.0 * c + 6.0 * d * tau;
        }
    }

    /// Speed |q̇(t)| (the Euclidean norm of the joint velocity) at time `t` (clamped to
    /// `[0, t_n]`).
    #[inline]
    pub fn speed(&self, t: f64) -> f64 {
        let (j, tau) = self.locate(t);
        self.coef[j * self.dof..(j + 1) * self.dof]
            .iter()
            .map(|&[_, b, c, d]| {
                let v = b + tau * (2.0 * c + tau * 3.0 * d);
                v * v
            })
            .sum::<f64>()
            .sqrt()
    }

    /// Position at time `t` (clamped to `[0, t_n]`).
    #[inline]
    pub fn position(&self, t: f64, q: &mut [f64]) {
        let (j, tau) = self.locate(t);
        let row = &self.coef[j * self.dof..(j + 1) * self.dof];
        for (i, &[a, b, c, d]) in row.iter().enumerate() {
            q[i] = a + tau * (b + tau * (c + tau * d));
        }
    }

    /// Batch sampler: for each `times[k]` writes row `k` of the flat row-major buffers
    /// `q`, `qd`, `qdd` (each `times.len() × dof`). Allocation-free.
    pub fn sample(
        &self,
        times: &[f64],
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) -> Result<()> {
        let need = times.len() * self.dof;
        for (name, len) in [("q", q.len()), ("qd", qd.len()), ("qdd", qdd.len())] {
            if len != need {
                return Err(Error::WrongLength {
                    field: name.into(),
                    expected: need,
                    got: len,
                });
            }
        }
        let d = self.dof;
        for (k, &t) in times.iter().enumerate() {
            let r = k * d..(k + 1) * d;
            self.evaluate_qva(t, &mut q[r.clone()], &mut qd[r.clone()], &mut qdd[r]);
        }
        Ok(())
    }

    /// Exact extreme values of joint `i` on segment `j`: max |q̇| (ends and the interior
    /// stationary point τ* = −c/(3d) where q̈ = 0), max |q̈| (end values, q̈ is linear) and the
    /// constant |q⃛| = 6|d|. Indices must be in range (`j < segments()`, `i < dof()`).
    #[inline]
    pub fn segment_maxima(&self, j: usize, i: usize) -> SegmentMaxima {
        let [_, b, c, d] = self.coef[j * self.dof + i];
        let h = self.h[j];
        let vel_at = |tau: f64| b + tau * (2.0 * c + tau * 3.0 * d);
        let mut v = vel_at(0.0).abs().max(vel_at(h).abs());
        if d != 0.0 {
            let tau = -c / (3.0 * d);
            if tau > 0.0 && tau < h {
                v = v.max(vel_at(tau).abs());
            }
        }
        let a0 = 2.0 * c;
        let a1 = 2.0 * c + 6.0 * d * h;
        SegmentMaxima {
            velocity: v,
            acceleration: a0.abs().max(a1.abs()),
            jerk: (6.0 * d).abs(),
        }
    }

    /// Least and greatest position of joint `i` on segment `j` (closed form: the ends and the
    /// interior roots of q̇).
    pub fn segment_range(&self, j: usize, i: usize) -> (f64, f64) {
        let [a, b, c, d] = self.coef[j * self.dof + i];
        let h = self.h[j];
        let pos = |tau: f64| a + tau * (b + tau * (c + tau * d));
        let (p0, p1) = (pos(0.0), pos(h));
        let (mut lo, mut hi) = (p0.min(p1), p0.max(p1));
        // q̇ = b + 2c τ + 3d τ².
        let mut roots = [f64::NAN; 2];
        if d != 0.0 {
            let disc = c * c - 3.0 * b * d;
            if disc >= 0.0 {
                let r = disc.sqrt();
                roots = [(-c + r) / (3.0 * d), (-c - r) / (3.0 * d)];
            }
        } else if c != 0.0 {
            roots[0] = -b / (2.0 * c);
        }
        for tau in roots {
            if tau > 0.0 && tau < h {
                let p = pos(tau);
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        (lo, hi)
    }

    /// Per-joint maxima over the whole spline into caller buffers (each length `dof`):
    /// max |q̇|, max |q̈|, max |q⃛| (unchecked lengths, as [`ClampedSpline::evaluate`]).
    /// Allocation-free.
    pub fn max_abs(&self, vel: &mut [f64], acc: &mut [f64], jerk: &mut [f64]) {
        for i in 0..self.dof {
            vel[i] = 0.0;
            acc[i] = 0.0;
            jerk[i] = 0.0;
        }
        for j in 0..self.segments() {
            for i in 0..self.dof {
                let m = self.segment_maxima(j, i);
                vel[i] = vel[i].max(m.velocity);
                acc[i] = acc[i].max(m.acceleration);
                jerk[i] = jerk[i].max(m.jerk);
            }
        }
    }
}
