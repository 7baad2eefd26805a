//! Time-optimal path parameterization by reachability analysis (TOPP-RA; Pham & Pham 2018,
//! "A new approach to time-optimal path parameterization based on reachability analysis",
//! IEEE T-RO 34(3)).
//!
//! A geometric path `q(s)`, `s ∈ [0, S]`, is sampled on a grid `s_0 = 0 < s_1 < … < s_N = S`
//! ([`PathGrid`]: `q(s_i)`, `q'(s_i)`, `q''(s_i)`). With `x = ṡ²` and `u = s̈` the joint motion
//! along the path is `q̇ = q' ṡ`, `q̈ = q' u + q'' x`, and between grid points `x` evolves as
//! `x_{i+1} = x_i + 2 Δ_i u_i` (`Δ_i = s_{i+1} − s_i`, constant `u` on each interval).
//!
//! Constraints at each grid point:
//! * first order: `0 ≤ x_i ≤ x̄_i` (joint velocity limits give `x̄ = min_j (v_j / |q'_j|)²`);
//! * second order, rows `a u + b x + c ∈ [lo, hi]` ([`Row`]): joint accelerations
//!   (`a = q'_j, b = q''_j, c = 0`), joint torques (`τ = a u + b x + c` with
//!   `a = RNEA_nograv(q, 0, q')`, `b = RNEA_nograv(q, q', q'')`, `c = g(q)`) or any rows from a
//!   closure.
//!
//! Algorithm: the backward pass computes the controllable sets
//! `K_i = {x_i : ∃ u_i feasible at i with x_i + 2Δ_i u_i ∈ K_{i+1}}`, `K_N = {0}` (rest at the
//! end). Each `K_i = [min x, max x]` over a polygon in the (u, x) plane: it is the projection of
//! that polygon on the x axis, which this module computes exactly by Fourier–Motzkin
//! elimination of `u` (every pair of half-planes with opposite `u` coefficients gives one bound
//! on `x`) — an exact 2-variable LP without an LP dependency. The forward pass starts at
//! `x_0 = 0` (rest) and takes the greedy maximal `u_i` keeping `x_{i+1} ∈ K_{i+1}`. Time stamps
//! are `t_{i+1} = t_i + 2 Δ_i / (ṡ_i + ṡ_{i+1})`.
//!
//! # Optimality of the greedy pass
//! Let `M_i(x_i)` be the largest `x_{i+1}` reachable from `x_i` (concave in `x_i`). Where every
//! `M_i` is nondecreasing — when `2Δ_i β ≤ α` for each binding half-plane `α u + β x ≤ γ`
//! with `α > 0`, i.e. on fine enough grids away from zero-inertia points — the greedy sequence
//! is pointwise maximal and so time-optimal for the discretised problem. Near points where a
//! row's `u` coefficient vanishes while its `x` coefficient does not (a torque's `a_j`
//! crossing zero, or `q'_j → 0` with `q''_j ≠ 0` as for a spline parameterised by its own time
//! at its rest ends) an `M_i` can decrease above a peak: a larger `x_i` then forces a smaller
//! `x_{i+1}`, and the plain greedy choice is feasible but not optimal. There this
//! implementation picks `x_{i+1}` between the peak and the greedy value by a one-step
//! look-ahead (minimising the time of the next two intervals, a convex 1-D problem); the
//! result stays feasible, equals the greedy one wherever the maps are monotone, and the
//! remaining sub-optimality shrinks with grid refinement (tested on the spline path).
//!
//! # What the grid can miss
//! With [`Discretization::Collocation`] (the default) the constraints are enforced only at the
//! grid points `(u_i, x_i)`. Between grid points the motion is the constant-`u` profile
//! (`s(t)` quadratic, `x` linear in `s`), and a constraint value
//! `g(s) = a(s) u_i + b(s) x(s) + c(s)` varies with `s`: it is within its bounds at `s_i`, so
//! on `[s_i, s_{i+1}]` it can leave them by at most `Δ_i · max |g'|` — first order in the grid
//! step; the minimum time converges as `O(Δ)` (the refinement study in `tests/timing.rs`
//! shows the error halving with the step).
//! [`Discretization::Interpolation`] (Pham & Pham's first-order interpolation) also enforces
//! the constraints of grid point `i+1` on `(u_i, x_i + 2Δ_i u_i)`, i.e. `g(s_{i+1})` with the
//! same `u_i`: `g` is then within bounds at both ends of each interval and in between can
//! leave them by at most the linear-interpolation error `Δ_i² / 8 · max |g''|` — second order,
//! at the price of a slightly longer time. Constraints are never checked off the grid: for a
//! guarantee, verify the sampled trajectory ([`Parameterization::joint_state`]) or refine.

use pumaga_core::{Error, Result};

/// A second-order constraint row at one grid point: `a u + b x + c ∈ [lo, hi]` with `u = s̈`,
/// `x = ṡ²`. `lo` may be `−∞`, `hi` may be `+∞`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Coefficient of `u = s̈`.
    pub a: f64,
    /// Coefficient of `x = ṡ²`.
    pub b: f64,
    /// Constant term.
    pub c: f64,
    /// Lower bound (may be −∞).
    pub lo: f64,
    /// Upper bound (may be +∞).
    pub hi: f64,
}

/// How the continuous constraints are discretised (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Discretization {
    /// Constraints of grid point `i` on `(u_i, x_i)` only.
    #[default]
    Collocation,
    /// Also the constraints of grid point `i+1` on `(u_i, x_i + 2Δ_i u_i)`.
    Interpolation,
}

/// TOPP found no feasible rest-to-rest parameterization; `index` is the grid point where the
/// controllable set became empty (or, at index 0, does not contain rest).
#[derive(Debug, Clone, PartialEq)]
pub struct Infeasible {
    /// Grid index of the failure.
    pub index: usize,
    /// Path parameter `s` at that index.
    pub s: f64,
    /// What failed.
    pub reason: &'static str,
}

impl std::fmt::Display for Infeasible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "TOPP infeasible at grid index {} (s = {}): {}",
            self.index, self.s, self.reason
        )
    }
}

impl std::error::Error for Infeasible {}

impl From<Infeasible> for Error {
    fn from(e: Infeasible) -> Self {
        Error::Unreachable {
            reason: e.to_string(),
        }
    }
}

/// A path sampled on a grid: `s_i`, `q(s_i)`, `q'(s_i)`, `q''(s_i)` (row-major (N+1)×dof).
#[derive(Debug, Clone)]
pub struct PathGrid {
    dof: usize,
    s: Vec<f64>,
    q: Vec<f64>,
    dq: Vec<f64>,
    ddq: Vec<f64>,
}

impl PathGrid {
    /// Grid on the given strictly increasing, finite parameters `s` (at least 2), filled by
    /// `path(s, q, q', q'')` which writes the three vectors (each length `dof`).
    pub fn new<F>(dof: usize, s: &[f64], path: F) -> Result<Self>
    where
        F: FnMut(f64, &mut [f64], &mut [f64], &mut [f64]),
    {
        if dof == 0 {
            return Err(Error::invalid("dof", 0, "need at least one joint"));
        }
        if s.len() < 2 {
            return Err(Error::invalid("s", s.len(), "need at least 2 grid points"));
        }
        for (i, &v) in s.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::invalid(
                    format!("s[{i}]"),
                    v,
                    "must be a finite number",
                ));
            }
            if i > 0 && v <= s[i - 1] {
                return Err(Error::invalid(
                    format!("s[{i}]"),
                    v,
                    "grid must be strictly increasing",
                ));
            }
        }
        let len = s.len() * dof;
        let mut g = PathGrid {
            dof,
            s: s.to_vec(),
            q: vec![0.0; len],
            dq: vec![0.0; len],
            ddq: vec![0.0; len],
        };
        g.fill(path)?;
        Ok(g)
    }

    /// Uniform grid of `segments` intervals on `[0, s_end]`.
    pub fn uniform<F>(dof: usize, s_end: f64, segments: usize, path: F) -> Result<Self>
    where
        F: FnMut(f64, &mut [f64], &mut [f64], &mut [f64]),
    {
        if !s_end.is_finite() || s_end <= 0.0 {
            return Err(Error::invalid(
                "s_end",
                s_end,
                "must be finite and positive",
            ));
        }
        if segments == 0 {
            return Err(Error::invalid("segments", 0, "need at least one interval"));
        }
        let s: Vec<f64> = (0..=segments)
            .map(|k| s_end * k as f64 / segments as f64)
            .collect();
        Self::new(dof, &s, path)
    }

    /// Adapter for a path given as `Fn(s) -> (q, q', q'')` (allocating closure, convenience).
    pub fn from_fn<F>(dof: usize, s: &[f64], path: F) -> Result<Self>
    where
        F: Fn(f64) -> (Vec<f64>, Vec<f64>, Vec<f64>),
    {
        let mut bad: Option<Error> = None;
        let g = Self::new(dof, s, |sv, q, dq, ddq| {
            let (a, b, c) = path(sv);
            for (name, src, dst) in [("q", &a, q), ("dq", &b, dq), ("ddq", &c, ddq)] {
                if src.len() != dst.len() {
                    bad.get_or_insert(Error::WrongLength {
                        field: format!("path({sv}).{name}"),
                        expected: dst.len(),
                        got: src.len(),
                    });
                    dst.fill(f64::NAN);
                } else {
                    dst.copy_from_slice(src);
                }
            }
        });
        match bad {
            Some(e) => Err(e),
            None => g,
        }
    }

    /// The spline as a path with `s` = spline time (`q' = q̇`, `q'' = q̈`), each spline
    /// interval split into `per_segment` equal grid intervals (the knots are grid points).
    pub fn from_spline(spline: &super::ClampedSpline, per_segment: usize) -> Result<Self> {
        if per_segment == 0 {
            return Err(Error::invalid(
                "per_segment",
                0,
                "need at least one grid interval per segment",
            ));
        }
        let t = spline.knot_times();
        let mut s = Vec::with_capacity(spline.segments() * per_segment + 1);
        for j in 0..spline.segments() {
            for k in 0..per_segment {
                s.push(t[j] + (t[j + 1] - t[j]) * k as f64 / per_segment as f64);
            }
        }
        s.push(spline.duration());
        Self::new(spline.dof(), &s, |sv, q, dq, ddq| {
            spline.evaluate_qva(sv, q, dq, ddq)
        })
    }

    /// Re-fills `q, q', q''` on the same grid (no allocation); values must be finite.
    pub fn fill<F>(&mut self, mut path: F) -> Result<()>
    where
        F: FnMut(f64, &mut [f64], &mut [f64], &mut [f64]),
    {
        let d = self.dof;
        for i in 0..self.s.len() {
            let r = i * d..(i + 1) * d;
            path(
                self.s[i],
                &mut self.q[r.clone()],
                &mut self.dq[r.clone()],
                &mut self.ddq[r],
            );
        }
        for (name, v) in [("q", &self.q), ("dq", &self.dq), ("ddq", &self.ddq)] {
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(Error::invalid(
                    format!("path.{name}[{}][{}]", k / d, k % d),
                    v[k],
                    "path samples must be finite",
                ));
            }
        }
        Ok(())
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }
    /// Number of grid intervals `N` (points − 1).
    pub fn intervals(&self) -> usize {
        self.s.len() - 1
    }
    /// Grid parameters `s_0 … s_N`.
    pub fn s(&self) -> &[f64] {
        &self.s
    }
    /// `q(s_i)`.
    pub fn q(&self, i: usize) -> &[f64] {
        &self.q[i * self.dof..(i + 1) * self.dof]
    }
    /// `q'(s_i)`.
    pub fn dq(&self, i: usize) -> &[f64] {
        &self.dq[i * self.dof..(i + 1) * self.dof]
    }
    /// `q''(s_i)`.
    pub fn ddq(&self, i: usize) -> &[f64] {
        &self.ddq[i * self.dof..(i + 1) * self.dof]
    }
}

/// The result of TOPP: grid values of `s`, `x = ṡ²`, `ṡ`, the per-interval `u = s̈` and the
/// time stamps. Between grid points `u` is constant (`s(t)` quadratic).
#[derive(Debug, Clone, Default)]
pub struct Parameterization {
    s: Vec<f64>,
    x: Vec<f64>,
    sd: Vec<f64>,
    u: Vec<f64>,
    t: Vec<f64>,
}

impl Parameterization {
    /// Total time `t_N`.
    pub fn duration(&self) -> f64 {
        *self.t.last().unwrap_or(&0.0)
    }
    /// Time stamps `t_i` at the grid points (`t_0 = 0`).
    pub fn times(&self) -> &[f64] {
        &self.t
    }
    /// Grid parameters `s_i`.
    pub fn s(&self) -> &[f64] {
        &self.s
    }
    /// `x_i = ṡ_i²` at the grid points.
    pub fn x(&self) -> &[f64] {
        &self.x
    }
    /// `ṡ_i` at the grid points (zero at both ends).
    pub fn sd(&self) -> &[f64] {
        &self.sd
    }
    /// `u_i = s̈` on interval `[s_i, s_{i+1}]` (length N).
    pub fn sdd(&self) -> &[f64] {
        &self.u
    }

    /// Rebuilds a parameterization from its grid `s_i` and `x_i = ṡ_i²` (as returned by
    /// [`Parameterization::s`] and [`Parameterization::x`], e.g. after a round trip through
    /// JSON): `u_i = (x_{i+1} − x_i) / (2Δ_i)` and the time stamps are computed exactly as the
    /// solver computes them, so the result evaluates bit for bit like the original.
    pub fn from_grid(s: &[f64], x: &[f64]) -> Result<Self> {
        if s.len() < 2 {
            return Err(Error::invalid("s", s.len(), "need at least 2 grid points"));
        }
        if x.len() != s.len() {
            return Err(Error::WrongLength {
                field: "x".into(),
                expected: s.len(),
                got: x.len(),
            });
        }
        for (i, &v) in s.iter().enumerate() {
            if !v.is_finite() || (i > 0 && v <= s[i - 1]) {
                return Err(Error::invalid(
                    format!("s[{i}]"),
                    v,
                    "grid must be finite and strictly increasing",
                ));
            }
        }
        for (i, &v) in x.iter().enumerate() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    format!("x[{i}]"),
                    v,
                    "path velocities squared must be finite and >= 0",
                ));
            }
        }
        let n = s.len() - 1;
        let mut p = Parameterization {
            s: s.to_vec(),
            x: x.to_vec(),
            sd: x.iter().map(|v| v.sqrt()).collect(),
            u: Vec::with_capacity(n),
            t: Vec::with_capacity(n + 1),
        };
        p.t.push(0.0);
        let mut t = 0.0;
        for i in 0..n {
            let two_d = 2.0 * (s[i + 1] - s[i]);
            p.u.push((x[i + 1] - x[i]) / two_d);
            let den = p.sd[i] + p.sd[i + 1];
            if den <= 0.0 {
                return Err(Error::invalid(
                    format!("x[{i}]"),
                    0.0,
                    "path velocity vanishes on a whole interval",
                ));
            }
            t += 2.0 * (s[i + 1] - s[i]) / den;
            p.t.push(t);
        }
        Ok(p)
    }

    /// `(s, ṡ)` at local time `tau ∈ [0, t_{i+1} − t_i]` of grid interval `i`, with that
    /// interval's constant `s̈ = u_i` (at `tau = t_{i+1} − t_i` this is the left limit at
    /// grid point `i+1`, which [`Parameterization::eval`] does not return).
    pub fn eval_in(&self, i: usize, tau: f64) -> (f64, f64, f64) {
        let u = self.u[i];
        let sd = (self.sd[i] + u * tau).max(0.0);
        let s =
            (self.s[i] + self.sd[i] * tau + 0.5 * u * tau * tau).clamp(self.s[i], self.s[i + 1]);
        (s, sd, u)
    }

    /// `(s, ṡ, s̈)` at time `t` (clamped to `[0, duration]`).
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let n = self.u.len();
        if n == 0 {
            return (0.0, 0.0, 0.0);
        }
        let t = t.clamp(0.0, self.duration());
        let i = self.t[1..n].partition_point(|&tk| tk <= t);
        let tau = t - self.t[i];
        let u = self.u[i];
        let sd = (self.sd[i] + u * tau).max(0.0);
        let s =
            (self.s[i] + self.sd[i] * tau + 0.5 * u * tau * tau).clamp(self.s[i], self.s[i + 1]);
        (s, sd, u)
    }

    /// Joint state at time `t`: `path(s, q, q', q'')` writes the path at `s` into the three
    /// buffers, which are then turned into `q`, `q̇ = q' ṡ`, `q̈ = q' s̈ + q'' ṡ²` in place.
    pub fn joint_state<F>(
        &self,
        t: f64,
        mut path: F,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) where
        F: FnMut(f64, &mut [f64], &mut [f64], &mut [f64]),
    {
        let (s, sd, u) = self.eval(t);
        path(s, q, qd, qdd);
        for k in 0..qd.len() {
            let (d1, d2) = (qd[k], qdd[k]);
            qd[k] = d1 * sd;
            qdd[k] = d1 * u + d2 * sd * sd;
        }
    }
}

/// Tolerance on normalised half-planes.
const TOL: f64 = 1e-9;
/// A normalised `u` coefficient below this is treated as zero.
const EPS_A: f64 = 1e-12;

/// TOPP-RA problem and scratch: a [`PathGrid`] plus constraints; [`Topp::solve_into`]
/// reuses all buffers.
#[derive(Debug, Clone)]
pub struct Topp {
    grid: PathGrid,
    discretization: Discretization,
    look_ahead: bool,
    /// First-order bound x̄_i on x = ṡ² (+∞ if none).
    xmax: Vec<f64>,
    rows: Vec<Vec<Row>>,
    k_lo: Vec<f64>,
    k_hi: Vec<f64>,
    /// Largest x_i at which max x_{i+1} over stage i is attained (see `peak_of`).
    peak: Vec<f64>,
    planes: Vec<[f64; 3]>,
    planes_xy: Vec<[f64; 3]>,
}

/// Adds the normalised half-plane `α u + β x ≤ γ`.
#[inline]
fn push_plane(out: &mut Vec<[f64; 3]>, alpha: f64, beta: f64, gamma: f64) {
    let n = alpha.hypot(beta);
    if n > 0.0 {
        out.push([alpha / n, beta / n, gamma / n]);
    } else {
        out.push([0.0, 0.0, gamma]);
    }
}

#[inline]
fn push_row(out: &mut Vec<[f64; 3]>, a: f64, b: f64, c: f64, lo: f64, hi: f64) {
    if hi < f64::INFINITY {
        push_plane(out, a, b, hi - c);
    }
    if lo > f64::NEG_INFINITY {
        push_plane(out, -a, -b, c - lo);
    }
}

/// Applies `k x ≤ r` to the interval `[xl, xh]`; `false` if the constraint cannot hold.
#[inline]
fn apply_bound(k: f64, r: f64, xl: &mut f64, xh: &mut f64) -> bool {
    if k > EPS_A {
        *xh = xh.min(r / k);
    } else if k < -EPS_A {
        *xl = xl.max(r / k);
    } else if r < -TOL {
        return false;
    }
    true
}

/// Exact projection on the x axis of `{(u, x) : planes} ∩ {xl ≤ x ≤ xh}` (Fourier–Motzkin
/// elimination of u).
fn project(planes: &[[f64; 3]], mut xl: f64, mut xh: f64) -> Option<(f64, f64)> {
    for p in planes {
        if p[0].abs() <= EPS_A && !apply_bound(p[1], p[2], &mut xl, &mut xh) {
            return None;
        }
    }
    for p in planes.iter().filter(|p| p[0] > EPS_A) {
        for m in planes.iter().filter(|m| m[0] < -EPS_A) {
            let k = -m[0] * p[1] + p[0] * m[1];
            let r = -m[0] * p[2] + p[0] * m[2];
            if !apply_bound(k, r, &mut xl, &mut xh) {
                return None;
            }
        }
    }
    let tol = TOL * xl.abs().max(xh.abs()).max(1.0);
    if xl > xh + tol {
        None
    } else {
        Some((xl, xl.max(xh)))
    }
}

/// Stage `i` maps `x_i` to the largest reachable `x_{i+1}`, `M(x_i) = max {x_i + 2Δu}`; over
/// the polygon `planes` (in (u, x), including the `K_{i+1}` rows) `M` is concave. Returns the
/// largest `x_i ∈ [k_lo, k_hi]` at which `M` attains its maximum (`k_hi` when `M` is
/// nondecreasing, the usual case), computed by eliminating `x` from the half-planes written in
/// `(x, y = x + 2Δu)`.
fn peak_of(planes: &[[f64; 3]], two_d: f64, k_lo: f64, k_hi: f64, xy: &mut Vec<[f64; 3]>) -> f64 {
    xy.clear();
    for p in planes {
        let ey = p[0] / two_d;
        push_plane(xy, p[1] - ey, ey, p[2]);
    }
    push_plane(xy, -1.0, 0.0, -k_lo);
    push_plane(xy, 1.0, 0.0, k_hi);
    let y_hi = match project(xy, f64::NEG_INFINITY, f64::INFINITY) {
        Some((_, y)) if y.is_finite() => y,
        _ => return k_hi,
    };
    let mut xb = k_hi;
    for p in xy.iter() {
        if p[0] > EPS_A {
            xb = xb.min((p[2] - p[1] * y_hi) / p[0]);
        }
    }
    if xb.is_finite() {
        xb.clamp(k_lo, k_hi)
    } else {
        k_hi
    }
}

impl Topp {
    /// A problem on `grid` with no constraints yet.
    pub fn new(grid: PathGrid) -> Self {
        let n = grid.s.len();
        Topp {
            grid,
            discretization: Discretization::Collocation,
            look_ahead: true,
            xmax: vec![f64::INFINITY; n],
            rows: vec![Vec::new(); n],
            k_lo: vec![0.0; n],
            k_hi: vec![0.0; n],
            peak: vec![0.0; n],
            planes: Vec::new(),
            planes_xy: Vec::new(),
        }
    }

    /// The path grid.
    pub fn grid(&self) -> &PathGrid {
        &self.grid
    }

    /// The second-order rows at grid point `i` (in the order they were added).
    pub fn rows(&self, i: usize) -> &[Row] {
        &self.rows[i]
    }

    /// The first-order bound `x̄_i` on `x = ṡ²` at grid point `i` (+∞ if none).
    pub fn path_velocity_bound(&self, i: usize) -> f64 {
        self.xmax[i]
    }

    /// Sets the discretisation scheme (default [`Discretization::Collocation`]).
    pub fn set_discretization(&mut self, d: Discretization) {
        self.discretization = d;
    }

    /// Enables (default) or disables the look-ahead of the forward pass where a stage map is
    /// non-monotone (module docs, "Optimality"); disabled, the forward pass is the plain
    /// greedy TOPP-RA of Pham & Pham.
    pub fn set_look_ahead(&mut self, on: bool) {
        self.look_ahead = on;
    }

    /// Removes all constraints (keeps buffers).
    pub fn clear_constraints(&mut self) {
        self.xmax.fill(f64::INFINITY);
        for r in &mut self.rows {
            r.clear();
        }
    }

    /// Re-fills the path on the same grid and removes all constraints (no allocation).
    pub fn set_path<F>(&mut self, path: F) -> Result<()>
    where
        F: FnMut(f64, &mut [f64], &mut [f64], &mut [f64]),
    {
        self.clear_constraints();
        self.grid.fill(path)
    }

    fn check_limits(field: &str, v: &[f64], dof: usize) -> Result<()> {
        if v.len() != dof {
            return Err(Error::WrongLength {
                field: field.into(),
                expected: dof,
                got: v.len(),
            });
        }
        for (j, &x) in v.iter().enumerate() {
            if x.is_nan() || x <= 0.0 {
                return Err(Error::invalid(
                    format!("{field}[{j}]"),
                    x,
                    "limits must be positive (+inf for none)",
                ));
            }
        }
        Ok(())
    }

    /// Joint velocity limits `|q̇_j| ≤ vmax_j`, i.e. `x ≤ (vmax_j / |q'_j|)²`.
    pub fn add_velocity_limits(&mut self, vmax: &[f64]) -> Result<()> {
        Self::check_limits("vmax", vmax, self.grid.dof)?;
        for i in 0..self.grid.s.len() {
            for (j, &d) in self.grid.dq(i).iter().enumerate() {
                if d != 0.0 {
                    let r = vmax[j] / d.abs();
                    self.xmax[i] = self.xmax[i].min(r * r);
                }
            }
        }
        Ok(())
    }

    /// Joint acceleration limits `|q̈_j| = |q'_j u + q''_j x| ≤ amax_j`.
    pub fn add_acceleration_limits(&mut self, amax: &[f64]) -> Result<()> {
        Self::check_limits("amax", amax, self.grid.dof)?;
        for i in 0..self.grid.s.len() {
            for (j, &lim) in amax.iter().enumerate() {
                if lim.is_finite() {
                    let (a, b) = (self.grid.dq(i)[j], self.grid.ddq(i)[j]);
                    self.rows[i].push(Row {
                        a,
                        b,
                        c: 0.0,
                        lo: -lim,
                        hi: lim,
                    });
                }
            }
        }
        Ok(())
    }

    /// Joint torque limits `tau_min ≤ τ ≤ tau_max` with `τ = a u + b x + c` built from the
    /// inverse dynamics `dynamics(q, q̇, q̈, gravity, tau_out)` (RNEA):
    /// `a = dynamics(q, 0, q', false)`, `b = dynamics(q, q', q'', false)`,
    /// `c = dynamics(q, 0, 0, true)`. The dynamics must be rigid-body (quadratic in q̇):
    /// terms linear in q̇ (viscous friction) would not factor this way.
    pub fn add_torque_limits<F>(
        &mut self,
        tau_min: &[f64],
        tau_max: &[f64],
        mut dynamics: F,
    ) -> Result<()>
    where
        F: FnMut(&[f64], &[f64], &[f64], bool, &mut [f64]),
    {
        let dof = self.grid.dof;
        for (name, v) in [("tau_min", tau_min), ("tau_max", tau_max)] {
            if v.len() != dof {
                return Err(Error::WrongLength {
                    field: name.into(),
                    expected: dof,
                    got: v.len(),
                });
            }
        }
        for j in 0..dof {
            if tau_min[j].is_nan() || tau_max[j].is_nan() || tau_min[j] >= tau_max[j] {
                return Err(Error::invalid(
                    format!("tau_min[{j}]"),
                    tau_min[j],
                    format!("must be below tau_max[{j}] = {}", tau_max[j]),
                ));
            }
        }
        let zero = vec![0.0; dof];
        let (mut ta, mut tb, mut tc) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        for i in 0..self.grid.s.len() {
            let (q, dq, ddq) = (self.grid.q(i), self.grid.dq(i), self.grid.ddq(i));
            dynamics(q, &zero, dq, false, &mut ta);
            dynamics(q, dq, ddq, false, &mut tb);
            dynamics(q, &zero, &zero, true, &mut tc);
            for j in 0..dof {
                let row = Row {
                    a: ta[j],
                    b: tb[j],
                    c: tc[j],
                    lo: tau_min[j],
                    hi: tau_max[j],
                };
                Self::check_row(i, j, &row)?;
                self.rows[i].push(row);
            }
        }
        Ok(())
    }

    fn check_row(i: usize, k: usize, r: &Row) -> Result<()> {
        let field = || format!("rows[{i}][{k}]");
        for v in [r.a, r.b, r.c] {
            if !v.is_finite() {
                return Err(Error::invalid(field(), v, "a, b, c must be finite"));
            }
        }
        if r.lo.is_nan() || r.hi.is_nan() || r.lo > r.hi {
            return Err(Error::invalid(
                field(),
                format!("[{}, {}]", r.lo, r.hi),
                "bounds must satisfy lo <= hi",
            ));
        }
        Ok(())
    }

    /// Generic second-order constraints: `rows(i, q, q', q'', out)` fills `count` rows
    /// `a u + b x + c ∈ [lo, hi]` for grid point `i`.
    pub fn add_second_order<F>(&mut self, count: usize, mut rows: F) -> Result<()>
    where
        F: FnMut(usize, &[f64], &[f64], &[f64], &mut [Row]),
    {
        let blank = Row {
            a: 0.0,
            b: 0.0,
            c: 0.0,
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
        };
        let mut buf = vec![blank; count];
        for i in 0..self.grid.s.len() {
            buf.fill(blank);
            rows(
                i,
                self.grid.q(i),
                self.grid.dq(i),
                self.grid.ddq(i),
                &mut buf,
            );
            for (k, r) in buf.iter().enumerate() {
                Self::check_row(i, k, r)?;
            }
            self.rows[i].extend_from_slice(&buf);
        }
        Ok(())
    }

    /// An extra first-order bound `x_i ≤ xmax` (`ṡ_i² ≤ xmax`) at grid point `i`.
    pub fn add_path_velocity_bound(&mut self, i: usize, xmax: f64) -> Result<()> {
        if i >= self.xmax.len() {
            return Err(Error::invalid("i", i, "grid index out of range"));
        }
        if xmax.is_nan() || xmax < 0.0 {
            return Err(Error::invalid("xmax", xmax, "must be non-negative"));
        }
        self.xmax[i] = self.xmax[i].min(xmax);
        Ok(())
    }

    /// Half-planes of stage `i` (without the K_{i+1} rows) into `out`.
    fn stage_planes(&self, i: usize, out: &mut Vec<[f64; 3]>) {
        out.clear();
        for r in &self.rows[i] {
            push_row(out, r.a, r.b, r.c, r.lo, r.hi);
        }
        let n = self.grid.s.len() - 1;
        if self.discretization == Discretization::Interpolation && i < n {
            let two_d = 2.0 * (self.grid.s[i + 1] - self.grid.s[i]);
            for r in &self.rows[i + 1] {
                push_row(out, r.a + two_d * r.b, r.b, r.c, r.lo, r.hi);
            }
        }
    }

    /// Controllable sets `K_i = [lo, hi]` after a successful [`Topp::solve_into`].
    pub fn controllable_sets(&self) -> (&[f64], &[f64]) {
        (&self.k_lo, &self.k_hi)
    }

    /// Solves and returns a new [`Parameterization`].
    pub fn solve(&mut self) -> std::result::Result<Parameterization, Infeasible> {
        let mut p = Parameterization::default();
        self.solve_into(&mut p)?;
        Ok(p)
    }

    /// Solves rest-to-rest TOPP-RA into `out`, reusing its buffers (allocation-free once the
    /// buffers have grown to the grid size).
    pub fn solve_into(
        &mut self,
        out: &mut Parameterization,
    ) -> std::result::Result<(), Infeasible> {
        let n = self.grid.s.len() - 1;
        let mut planes = std::mem::take(&mut self.planes);
        let res = self.run(n, &mut planes, out);
        self.planes = planes;
        res
    }

    /// Largest `x_{i+2}` reachable from `x_{i+1} = y` (stage i+1 half-planes in `planes`).
    fn next_max(&self, i1: usize, y: f64, planes: &[[f64; 3]]) -> f64 {
        let two_d = 2.0 * (self.grid.s[i1 + 1] - self.grid.s[i1]);
        let mut u_hi = f64::INFINITY;
        for p in planes {
            if p[0] > EPS_A {
                u_hi = u_hi.min((p[2] - p[1] * y) / p[0]);
            }
        }
        (y + two_d * u_hi).clamp(self.k_lo[i1 + 1], self.k_hi[i1 + 1])
    }

    /// One-step look-ahead for `x_{i+1} ∈ [from, to]` (both reachable from `x_i = x`): minimises
    /// the time of intervals i and i+1, `f(x, y) + f(y, M_{i+1}(y))` with
    /// `f(a, b) = 2Δ/(√a + √b)`, convex in `y` since `f` is convex and decreasing in each
    /// argument and `M_{i+1}` is concave; golden-section search. Reuses `planes` as scratch.
    fn look_ahead(&self, i: usize, x: f64, from: f64, to: f64, planes: &mut Vec<[f64; 3]>) -> f64 {
        let i1 = i + 1;
        let d0 = self.grid.s[i1] - self.grid.s[i];
        let d1 = self.grid.s[i1 + 1] - self.grid.s[i1];
        let two_d1 = 2.0 * d1;
        self.stage_planes(i1, planes);
        push_plane(planes, two_d1, 1.0, self.k_hi[i1 + 1]);
        push_plane(planes, -two_d1, -1.0, -self.k_lo[i1 + 1]);
        let f = |a: f64, b: f64, d: f64| {
            let den = a.max(0.0).sqrt() + b.max(0.0).sqrt();
            if den > 0.0 {
                2.0 * d / den
            } else {
                f64::INFINITY
            }
        };
        let cost = |y: f64| f(x, y, d0) + f(y, self.next_max(i1, y, planes), d1);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut a, mut b) = (from, to);
        let mut c = b - g * (b - a);
        let mut d = a + g * (b - a);
        let (mut fc, mut fd) = (cost(c), cost(d));
        for _ in 0..60 {
            if b - a <= 1e-12 * b.abs().max(1e-300) {
                break;
            }
            if fc < fd {
                b = d;
                d = c;
                fd = fc;
                c = b - g * (b - a);
                fc = cost(c);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + g * (b - a);
                fd = cost(d);
            }
        }
        // Keep the greedy end when it is no worse (exactly greedy where M is flat).
        let best = 0.5 * (a + b);
        if cost(to) <= cost(best) {
            to
        } else {
            best
        }
    }

    fn infeasible(&self, index: usize, reason: &'static str) -> Infeasible {
        Infeasible {
            index,
            s: self.grid.s[index],
            reason,
        }
    }

    fn run(
        &mut self,
        n: usize,
        planes: &mut Vec<[f64; 3]>,
        out: &mut Parameterization,
    ) -> std::result::Result<(), Infeasible> {
        // K_N: rest, if some u is admissible at s_N with x = 0.
        self.stage_planes(n, planes);
        if project(planes, 0.0, 0.0).is_none() {
            return Err(self.infeasible(n, "no admissible s̈ at rest at the end of the path"));
        }
        self.k_lo[n] = 0.0;
        self.k_hi[n] = 0.0;
        self.peak[n] = 0.0;
        let mut xy = std::mem::take(&mut self.planes_xy);
        // Backward pass.
        for i in (0..n).rev() {
            let two_d = 2.0 * (self.grid.s[i + 1] - self.grid.s[i]);
            self.stage_planes(i, planes);
            push_plane(planes, two_d, 1.0, self.k_hi[i + 1]);
            push_plane(planes, -two_d, -1.0, -self.k_lo[i + 1]);
            match project(planes, 0.0, self.xmax[i]) {
                Some((lo, hi)) => {
                    self.k_lo[i] = lo;
                    self.k_hi[i] = hi;
                    self.peak[i] = peak_of(planes, two_d, lo, hi, &mut xy);
                }
                None => {
                    self.planes_xy = xy;
                    return Err(self.infeasible(i, "empty controllable set"));
                }
            }
        }
        self.planes_xy = xy;
        if self.k_lo[0] > TOL * self.k_hi[0].max(1.0) {
            return Err(self.infeasible(0, "the controllable set at s = 0 excludes rest"));
        }
        // Forward pass: greedy maximal u. Where the next stage's map M_{i+1} decreases above
        // its peak (a larger x_{i+1} lowers the reachable x_{i+2}), x_{i+1} is chosen in
        // [peak, greedy] by a one-step look-ahead (see `Topp::look_ahead`).
        for v in [&mut out.s, &mut out.x, &mut out.sd, &mut out.u, &mut out.t] {
            v.clear();
        }
        out.s.extend_from_slice(&self.grid.s);
        out.x.push(0.0);
        let mut x = 0.0;
        for i in 0..n {
            let delta = self.grid.s[i + 1] - self.grid.s[i];
            let two_d = 2.0 * delta;
            self.stage_planes(i, planes);
            push_plane(planes, two_d, 1.0, self.k_hi[i + 1]);
            push_plane(planes, -two_d, -1.0, -self.k_lo[i + 1]);
            let (mut u_lo, mut u_hi) = (f64::NEG_INFINITY, f64::INFINITY);
            for p in planes.iter() {
                if p[0] > EPS_A {
                    u_hi = u_hi.min((p[2] - p[1] * x) / p[0]);
                } else if p[0] < -EPS_A {
                    u_lo = u_lo.max((p[2] - p[1] * x) / p[0]);
                }
            }
            let scale = u_lo.abs().max(u_hi.abs()).max(1.0);
            let u = if u_hi >= u_lo {
                u_hi
            } else if u_lo - u_hi <= 1e-6 * scale {
                0.5 * (u_lo + u_hi)
            } else {
                return Err(self.infeasible(i, "no admissible s̈ in the forward pass"));
            };
            let (k_lo, k_hi) = (self.k_lo[i + 1], self.k_hi[i + 1]);
            let mut target = (x + two_d * u).clamp(k_lo, k_hi);
            if self.look_ahead && i + 1 < n && u_lo.is_finite() && self.peak[i + 1] < target {
                let lowest = (x + two_d * u_lo.min(u)).clamp(k_lo, k_hi);
                let from = self.peak[i + 1].max(lowest);
                target = self.look_ahead(i, x, from, target, planes);
            }
            let x_next = target.clamp(k_lo, k_hi).max(0.0);
            // Store the u consistent with the clamped x so that x_{i+1} = x_i + 2Δu holds.
            out.u.push((x_next - x) / two_d);
            out.x.push(x_next);
            x = x_next;
        }
        out.t.push(0.0);
        let mut t = 0.0;
        for i in 0..=n {
            out.sd.push(out.x[i].sqrt());
        }
        for i in 0..n {
            let den = out.sd[i] + out.sd[i + 1];
            if den <= 0.0 {
                return Err(self.infeasible(i, "path velocity vanishes on a whole interval"));
            }
            t += 2.0 * (self.grid.s[i + 1] - self.grid.s[i]) / den;
            out.t.push(t);
        }
        Ok(())
    }
}
