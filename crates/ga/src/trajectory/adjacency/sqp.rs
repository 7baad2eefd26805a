//! SQP solver of the adjacent-configuration sub-problem of trajectory planning (thesis
//! §4.1.4), the alternative to the GA of §4.1.5 (`solver = "sqp"` in
//! `[planner.trajectory.adjacency]`).
//!
//! Given C^p, the grid point g and C^f, find q = C^k minimising eq. 4.2
//!
//! `f(q) = A·t_pk(q)² + B·Σ_i (q_i^f − q_i)² + C·Σ_j |γ_j(q) − γ_j^p|²`
//!
//! subject to (all as `c(q) ≥ 0`, in metres):
//! - the tool within the position tolerance of g (§4.1.4 constraint 3):
//!   `(ρ² − |γ4(q) − g|²) / 2ρ`, ρ = [`SqpOptions::tolerance_fraction`] × the tolerance;
//! - each significant point within the step bound D of eq. 4.1 / constraint 2:
//!   `(D² − |γ_j(q) − γ_j^p|²) / 2D` (gradient eq. 4.12);
//! - obstacle avoidance (constraint 4): for every (robot capsule, obstacle) pair, the
//!   clearance minus [`SqpOptions::clearance_margin`], at C^k and at the midpoint of the
//!   joint segment C^p → C^k (the cubic's geometric path); likewise the model's
//!   self-collision pairs;
//! - joint limits and the joint step bound of the adjacency as simple bounds;
//! - the torque limits (constraint 1) through t_pk: `t_pk(q)` is the minimal rest-to-rest
//!   cubic time under the limits ([`super::cubic::min_time`], the same sampling as the GA),
//!   so every q with finite t_pk is torque-feasible at t_pk; the seventh variable of the
//!   thesis is eliminated.
//!
//! **Gradients.** Tool point and significant points: analytic, from the point Jacobians
//! (eq. 2.5, [`kinematics::point_jacobian`] / [`kinematics::tool_jacobian`]). Clearance:
//! analytic, witness points and point Jacobians ([`distance_gradient`]; segment–segment
//! pairs likewise). The B and C terms of eq. 4.2: analytic (eq. 4.13). `t_pk(q)²`: forward
//! finite differences (t_pk is a maximum over samples and joints of closed-form
//! requirements, piecewise smooth; its analytic gradient would need RNEA derivatives).
//!
//! **Method.** SQP with a damped-BFGS Hessian of the Lagrangian (Powell's damping; initial
//! Hessian the Gauss–Newton matrix of the C term plus a small multiple of the identity), the
//! QP sub-problem solved by a dual active-set method (Goldfarb–Idnani, dense, at most six
//! active constraints, fixed-size matrices), an ℓ1 merit function with Armijo backtracking,
//! and a relaxation of the linearised constraints when the QP is inconsistent.
//!
//! **Start.** [`SqpStart::PointIk`] (default): the numerical point IK from C^p onto g (the
//! continuous branch through C^p, as the GA path's candidates); [`SqpStart::Previous`]: C^p
//! itself, as the thesis' SQP (t_pk is 0 there and not differentiable, so this start is
//! slower and converges less often).
//!
//! **Acceptance.** The final iterate is accepted only by the very test the GA's candidates
//! pass: the tool within the tolerance of g by forward kinematics, and
//! [`TrajectoryAdjacency::check`] (joint limits, joint step, significant-point step,
//! clearance, conservative motion check of C^p → C^k, finite t_pk). So an SQP answer is
//! never one the GA solver would reject.
//!
//! **Cost.** A solve takes a few milliseconds (up to [`SqpOptions::max_iterations`]
//! iterations, each 7 evaluations of t_pk for the objective and its gradient plus the line
//! search), tens of times as long as the closed-form IK candidates of the GA solver, which answer
//! most sub-problems without the GA: `solver = "sqp"` makes the trajectory planner much
//! slower (Table 4.1 of the report). t_pk is a maximum over joints and samples, so at the
//! optimum several pieces are often active and the SQP, which treats it as smooth, often
//! ends on [`SqpStatus::LineSearchFailed`] or [`SqpStatus::MaxIterations`] at a feasible
//! point; the acceptance test decides.

#![allow(clippy::needless_range_loop)] // index loops mirror the per-joint formulas

use super::{TrajectoryAdjacency, TrajectoryScratch};
use crate::grid::Node;
use crate::trajectory::cubic::{min_time, CubicScratch, MinTimeOptions};
use pumaga_core::geometry::{closest_segment_segment, distance_gradient};
use pumaga_core::ik::{self, IkScratch, NumIkOptions};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::{Matrix6, Point3, Vector3, Vector6};
use pumaga_core::{Error, Model, Result};
use serde::{Deserialize, Deserializer, Serialize};

/// Largest number of joints the SQP handles (fixed-size QP).
pub const MAX_DOF: usize = 6;

type V6 = Vector6<f64>;
type M6 = Matrix6<f64>;
/// Point Jacobians at C^k and at the midpoint, and the gradients written.
type CollisionGrads<'a> = (&'a [Vector3<f64>], &'a [Vector3<f64>], &'a mut Vec<V6>);

/// Which solver builds the adjacent configurations of §4.1 (`[planner.trajectory.adjacency]
/// solver = "ga" | "sqp"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum AdjacencySolver {
    /// IK candidates, then the steady-state GA of §4.1.5 (default).
    #[default]
    Ga,
    /// The SQP of §4.1.4 ([`sqp_adjacent`]).
    Sqp,
}

impl AdjacencySolver {
    /// Parses `"ga"` or `"sqp"`; errors name `field` and the value.
    pub fn parse(field: &str, s: &str) -> Result<Self> {
        match s {
            "ga" => Ok(AdjacencySolver::Ga),
            "sqp" => Ok(AdjacencySolver::Sqp),
            _ => Err(Error::invalid(field, s, "must be \"ga\" or \"sqp\"")),
        }
    }

    /// `"ga"` or `"sqp"`.
    pub fn name(self) -> &'static str {
        match self {
            AdjacencySolver::Ga => "ga",
            AdjacencySolver::Sqp => "sqp",
        }
    }
}

impl<'de> Deserialize<'de> for AdjacencySolver {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        AdjacencySolver::parse("planner.trajectory.adjacency.solver", &s)
            .map_err(serde::de::Error::custom)
    }
}

/// Start point of the SQP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SqpStart {
    /// The numerical point IK from C^p onto the grid point (C^p when it fails).
    #[default]
    PointIk,
    /// C^p itself (the thesis' SQP).
    Previous,
}

/// Options of [`sqp_adjacent`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqpOptions {
    /// Largest number of SQP iterations.
    pub max_iterations: usize,
    /// Converged when the step's largest joint change is below this (rad) and the
    /// constraints hold.
    pub step_tolerance: f64,
    /// Clearance kept from obstacles (and between self-collision pairs) at C^k and at the
    /// midpoint of the motion, metres (the acceptance test needs > 1e-6 m along the motion).
    pub clearance_margin: f64,
    /// The tool is constrained within this fraction of the position tolerance (a margin for
    /// the acceptance test's forward kinematics).
    pub tolerance_fraction: f64,
    /// Step of the forward differences of t_pk², rad.
    pub fd_step: f64,
    /// Start point.
    pub start: SqpStart,
}

impl Default for SqpOptions {
    fn default() -> Self {
        SqpOptions {
            max_iterations: 30,
            step_tolerance: 1e-6,
            clearance_margin: 1e-3,
            tolerance_fraction: 0.98,
            fd_step: 1e-6,
            start: SqpStart::PointIk,
        }
    }
}

/// How an SQP run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SqpStatus {
    /// KKT point found (step below the tolerance, constraints satisfied).
    Converged,
    /// Iteration limit reached.
    MaxIterations,
    /// The line search found no decrease of the merit function.
    LineSearchFailed,
    /// The QP sub-problem had no solution even relaxed.
    QpInfeasible,
    /// The start point has no finite t_pk (gravity beyond a torque limit) or the robot has
    /// more than [`MAX_DOF`] joints.
    BadStart,
}

/// Result of [`sqp_adjacent`].
#[derive(Debug, Clone, PartialEq)]
pub struct SqpOutcome {
    /// The final iterate.
    pub q: Vec<f64>,
    /// Eq. 4.2 at `q` (t_pk from the SQP's own sampling), +∞ when t_pk is infinite.
    pub objective: f64,
    /// t_pk at `q`, seconds.
    pub t_pk: f64,
    /// SQP iterations done.
    pub iterations: usize,
    /// How the iteration ended.
    pub status: SqpStatus,
    /// Largest violation of the nonlinear constraints at `q` (metres, as formulated).
    pub max_violation: f64,
    /// The adjacent configuration, when `q` passes the GA's acceptance test.
    pub node: Option<Node>,
}

/// Scratch memory of the SQP (sized once; no allocation per iteration).
pub struct SqpScratch {
    data: Data,
    mid: Data,
    cubic: CubicScratch,
    ik: IkScratch,
    /// Point Jacobians at C^k and at the midpoint (points × dof, row-major).
    jac: Vec<Vector3<f64>>,
    jac_mid: Vec<Vector3<f64>>,
    tool_jac: Vec<Vector6<f64>>,
    /// Constraint values and gradients (current iterate), values (trial point).
    cv: Vec<f64>,
    cg: Vec<V6>,
    tv: Vec<f64>,
    q: Vec<f64>,
    qt: Vec<f64>,
    qm: Vec<f64>,
    qfd: Vec<f64>,
    lambda: Vec<f64>,
    qp_a: Vec<V6>,
    qp_b: Vec<f64>,
    active: Vec<usize>,
    u: Vec<f64>,
}

impl SqpScratch {
    /// Scratch memory for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        let np = model.points.len();
        SqpScratch {
            data: Data::new(model),
            mid: Data::new(model),
            cubic: CubicScratch::new(model),
            ik: IkScratch::new(model),
            jac: vec![Vector3::zeros(); np * n],
            jac_mid: vec![Vector3::zeros(); np * n],
            tool_jac: vec![Vector6::zeros(); n],
            cv: Vec::with_capacity(64),
            cg: Vec::with_capacity(64),
            tv: Vec::with_capacity(64),
            q: vec![0.0; n],
            qt: vec![0.0; n],
            qm: vec![0.0; n],
            qfd: vec![0.0; n],
            lambda: Vec::with_capacity(96),
            qp_a: Vec::with_capacity(96),
            qp_b: Vec::with_capacity(96),
            active: Vec::with_capacity(MAX_DOF + 1),
            u: Vec::with_capacity(MAX_DOF + 1),
        }
    }
}

/// The fixed data of one sub-problem.
struct Ctx<'a> {
    model: &'a Model,
    adj: &'a TrajectoryAdjacency<'a>,
    prev: &'a Node,
    goal: &'a [f64],
    target: Point3<f64>,
    rho: f64,
    step: f64,
    margin: f64,
    weights: (f64, f64, f64),
    mt: MinTimeOptions,
    lo: V6,
    hi: V6,
    n: usize,
    fd: f64,
}

impl Ctx<'_> {
    fn t2(&self, ws: &mut SqpScratch, q: &[f64]) -> f64 {
        let p = self.adj.problem();
        let t = min_time(
            &p.model,
            &p.limits,
            &mut ws.cubic,
            &self.prev.q,
            q,
            &self.mt,
        );
        t * t
    }

    /// Objective and constraint values at `ws.qt` into `ws.tv`; returns (f, t_pk²).
    fn values(&self, ws: &mut SqpScratch) -> (f64, f64) {
        let (a, b, c) = self.weights;
        let qt = std::mem::take(&mut ws.qt);
        let t2 = self.t2(ws, &qt);
        ws.qt = qt;
        kinematics::forward_unchecked(self.model, &mut ws.data, &ws.qt);
        for i in 0..self.n {
            ws.qm[i] = 0.5 * (self.prev.q[i] + ws.qt[i]);
        }
        kinematics::forward_unchecked(self.model, &mut ws.mid, &ws.qm);
        let mut f = a * t2;
        f += b * ws
            .qt
            .iter()
            .zip(self.goal)
            .map(|(x, y)| (y - x) * (y - x))
            .sum::<f64>();
        let mut tv = std::mem::take(&mut ws.tv);
        tv.clear();
        let e = kinematics::tool_point(&ws.data) - self.target;
        tv.push((self.rho * self.rho - e.norm_squared()) / (2.0 * self.rho));
        for (k, &i) in self.model.significant_points.iter().enumerate() {
            let d = ws.data.points[i] - self.prev.points[k];
            f += c * d.norm_squared();
            tv.push((self.step * self.step - d.norm_squared()) / (2.0 * self.step));
        }
        self.collisions(&ws.data, &ws.mid, &mut tv, None);
        ws.tv = tv;
        (f, t2)
    }

    /// Clearance constraints at C^k (`d`) and the midpoint (`m`); with gradients when
    /// `grads = Some((jac, jac_mid, out))`.
    fn collisions(
        &self,
        d: &Data,
        m: &Data,
        vals: &mut Vec<f64>,
        mut grads: Option<CollisionGrads<'_>>,
    ) {
        let model = self.model;
        let n = self.n;
        let scene = &self.adj.problem().scene;
        let mut g = [0.0; MAX_DOF];
        for (data, scale, which) in [(d, 1.0, 0usize), (m, 0.5, 1usize)] {
            for sg in &model.segments {
                let (pa, pb) = (data.points[sg.a], data.points[sg.b]);
                for o in scene.obstacles() {
                    let prox = o.proximity(&pa, &pb);
                    vals.push(prox.distance - sg.radius - self.margin);
                    if let Some((j, jm, out)) = grads.as_mut() {
                        let jj = if which == 0 { *j } else { *jm };
                        distance_gradient(
                            &prox,
                            &jj[sg.a * n..(sg.a + 1) * n],
                            &jj[sg.b * n..(sg.b + 1) * n],
                            &mut g[..n],
                        );
                        out.push(pad(&g[..n], scale));
                    }
                }
            }
            if self.adj.problem().self_collision {
                for &(i, k) in &model.self_collision_pairs {
                    let (s1, s2) = (&model.segments[i], &model.segments[k]);
                    let (s, t, c1, c2) = closest_segment_segment(
                        &data.points[s1.a],
                        &data.points[s1.b],
                        &data.points[s2.a],
                        &data.points[s2.b],
                    );
                    let v = c1 - c2;
                    let dist = v.norm();
                    vals.push(dist - s1.radius - s2.radius - self.margin);
                    if let Some((j, jm, out)) = grads.as_mut() {
                        let jj = if which == 0 { *j } else { *jm };
                        let nrm = if dist > 0.0 {
                            v / dist
                        } else {
                            Vector3::zeros()
                        };
                        let mut gg = V6::zeros();
                        for c in 0..n {
                            let d1 = jj[s1.a * n + c] * (1.0 - s) + jj[s1.b * n + c] * s;
                            let d2 = jj[s2.a * n + c] * (1.0 - t) + jj[s2.b * n + c] * t;
                            gg[c] = scale * nrm.dot(&(d1 - d2));
                        }
                        out.push(gg);
                    }
                }
            }
        }
    }

    /// Objective, its gradient, constraint values and gradients at `ws.q` (into `ws.cv`,
    /// `ws.cg`); returns (f, ∇f, t_pk).
    fn full(&self, ws: &mut SqpScratch) -> (f64, V6, f64) {
        let model = self.model;
        let n = self.n;
        let (a, b, c) = self.weights;
        ws.qt.copy_from_slice(&ws.q);
        let (f, t2) = self.values(ws);
        std::mem::swap(&mut ws.cv, &mut ws.tv);
        let q = std::mem::take(&mut ws.q);
        // Gradient of t_pk² by forward differences (backward where the forward point has
        // no finite t_pk).
        let mut g = V6::zeros();
        let mut qfd = std::mem::take(&mut ws.qfd);
        for i in 0..n {
            qfd.copy_from_slice(&q);
            let h = self.fd;
            qfd[i] = q[i] + h;
            let fp = self.t2(ws, &qfd);
            let d = if fp.is_finite() {
                (fp - t2) / h
            } else {
                qfd[i] = q[i] - h;
                let fm = self.t2(ws, &qfd);
                if fm.is_finite() {
                    (t2 - fm) / h
                } else {
                    0.0
                }
            };
            g[i] = a * d;
        }
        ws.qfd = qfd;
        for i in 0..n {
            g[i] -= 2.0 * b * (self.goal[i] - q[i]);
        }
        ws.q = q;
        // Jacobians (ws.data / ws.mid hold C^k and the midpoint after `values`).
        for p in 0..model.points.len() {
            kinematics::point_jacobian(model, &ws.data, p, &mut ws.jac[p * n..(p + 1) * n]);
            kinematics::point_jacobian(model, &ws.mid, p, &mut ws.jac_mid[p * n..(p + 1) * n]);
        }
        kinematics::tool_jacobian(model, &ws.data, &mut ws.tool_jac);
        ws.cg.clear();
        let e = kinematics::tool_point(&ws.data) - self.target;
        let mut gt = V6::zeros();
        for j in 0..n {
            gt[j] = -e.dot(&ws.tool_jac[j].fixed_rows::<3>(0).into_owned()) / self.rho;
        }
        ws.cg.push(gt);
        for (k, &i) in model.significant_points.iter().enumerate() {
            let d = ws.data.points[i] - self.prev.points[k];
            let mut gs = V6::zeros();
            for j in 0..n {
                let dj = d.dot(&ws.jac[i * n + j]);
                g[j] += 2.0 * c * dj;
                gs[j] = -dj / self.step;
            }
            ws.cg.push(gs);
        }
        let mut scratch = std::mem::take(&mut ws.tv);
        scratch.clear();
        let mut cg = std::mem::take(&mut ws.cg);
        self.collisions(
            &ws.data,
            &ws.mid,
            &mut scratch,
            Some((&ws.jac, &ws.jac_mid, &mut cg)),
        );
        ws.cg = cg;
        ws.tv = scratch;
        debug_assert_eq!(ws.cg.len(), ws.cv.len());
        (f, g, t2.sqrt())
    }
}

fn pad(g: &[f64], scale: f64) -> V6 {
    let mut v = V6::zeros();
    for (i, x) in g.iter().enumerate() {
        v[i] = scale * x;
    }
    v
}

fn violation(c: &[f64]) -> f64 {
    c.iter().map(|&x| (-x).max(0.0)).sum()
}

/// Eq. 4.2 for `q` after `prev`, with t_pk from [`TrajectoryAdjacency::step_time`] (the
/// value the GA solver minimises); +∞ when t_pk is infinite.
pub fn objective_4_2(
    adj: &TrajectoryAdjacency,
    ws: &mut TrajectoryScratch,
    prev: &Node,
    q: &[f64],
) -> f64 {
    let p = adj.params();
    let model = &adj.problem().model;
    let t = adj.step_time(ws, &prev.q, q);
    let sq = &mut ws.sqp;
    kinematics::forward_unchecked(model, &mut sq.data, q);
    let dq: f64 = q
        .iter()
        .zip(&adj.base().goal().q)
        .map(|(a, b)| (b - a) * (b - a))
        .sum();
    let dg: f64 = model
        .significant_points
        .iter()
        .zip(&prev.points)
        .map(|(&i, g)| (sq.data.points[i] - g).norm_squared())
        .sum();
    p.weight_a * t * t + p.weight_b * dq + p.weight_c * dg
}

/// Solves the §4.1 sub-problem (C^p = `prev`, grid point `target`) by SQP (see the module
/// doc). `ws` is the adjacency's scratch (the SQP uses its own part of it).
pub fn sqp_adjacent(
    adj: &TrajectoryAdjacency,
    ws: &mut TrajectoryScratch,
    prev: &Node,
    target: &Point3<f64>,
    opts: &SqpOptions,
) -> SqpOutcome {
    let problem = adj.problem();
    let model = &problem.model;
    let n = model.dof();
    let params = adj.params();
    let mut out = SqpOutcome {
        q: prev.q.clone(),
        objective: f64::INFINITY,
        t_pk: f64::INFINITY,
        iterations: 0,
        status: SqpStatus::BadStart,
        max_violation: f64::INFINITY,
        node: None,
    };
    if n > MAX_DOF || n == 0 {
        return out;
    }
    let mjs = params.max_joint_step * (1.0 - 1e-6);
    let (mut lo, mut hi) = (V6::zeros(), V6::zeros());
    for (i, j) in model.joints.iter().enumerate() {
        lo[i] = (prev.q[i] - mjs).max(j.limits.min);
        hi[i] = (prev.q[i] + mjs).min(j.limits.max);
    }
    let ctx = Ctx {
        model,
        adj,
        prev,
        goal: &adj.base().goal().q,
        target: *target,
        rho: params.position_tolerance * opts.tolerance_fraction,
        step: adj.base().max_point_step() * (1.0 - 1e-6),
        margin: opts.clearance_margin,
        weights: (params.weight_a, params.weight_b, params.weight_c),
        mt: MinTimeOptions {
            samples: params.samples,
            refine: false,
        },
        lo,
        hi,
        n,
        fd: opts.fd_step,
    };
    let sq = &mut ws.sqp;
    // Start point.
    sq.q.copy_from_slice(&prev.q);
    if opts.start == SqpStart::PointIk {
        let ik_opts = NumIkOptions {
            max_iterations: 30,
            position_tolerance: 1e-7,
            ..NumIkOptions::default()
        };
        if let Ok(q) = ik::solve_point(model, &mut sq.ik, target, &prev.q, &ik_opts) {
            sq.q.copy_from_slice(q);
        }
    }
    for i in 0..n {
        sq.q[i] = sq.q[i].clamp(ctx.lo[i], ctx.hi[i]);
    }
    let (mut f, mut gf, mut t) = ctx.full(sq);
    if !f.is_finite() {
        out.q = sq.q.clone();
        return out;
    }
    // Initial Hessian: Gauss–Newton of the C term + regularisation.
    let mut h = M6::identity() * (2.0 * params.weight_b + 0.05);
    for &i in &model.significant_points {
        for r in 0..n {
            for c in 0..n {
                h[(r, c)] += 2.0 * params.weight_c * sq.jac[i * n + r].dot(&sq.jac[i * n + c]);
            }
        }
    }
    for i in n..MAX_DOF {
        h[(i, i)] = 1.0;
    }
    let mut mu = 1.0f64;
    let mut status = SqpStatus::MaxIterations;
    let mut iterations = 0;
    for it in 0..opts.max_iterations {
        iterations = it + 1;
        // QP: min ½ dᵀHd + ∇fᵀd, bounds lo ≤ q + d ≤ hi, ∇c_jᵀ d ≥ −c_j·θ.
        let Some(h_inv) = h.cholesky().map(|c| c.inverse()) else {
            h = M6::identity();
            continue;
        };
        let mut d = V6::zeros();
        let mut solved = false;
        for theta in [1.0, 0.5, 0.1, 0.0] {
            sq.qp_a.clear();
            sq.qp_b.clear();
            for i in 0..n {
                let mut e = V6::zeros();
                e[i] = 1.0;
                sq.qp_a.push(e);
                sq.qp_b.push(ctx.lo[i] - sq.q[i]);
                sq.qp_a.push(-e);
                sq.qp_b.push(sq.q[i] - ctx.hi[i]);
            }
            for (c, g) in sq.cv.iter().zip(&sq.cg) {
                sq.qp_a.push(*g);
                sq.qp_b.push(if *c < 0.0 { -c * theta } else { -c });
            }
            sq.lambda.resize(sq.qp_a.len(), 0.0);
            if solve_qp(
                &h_inv,
                &gf,
                &sq.qp_a,
                &sq.qp_b,
                &mut d,
                &mut sq.lambda,
                &mut sq.active,
                &mut sq.u,
            ) {
                solved = true;
                break;
            }
        }
        if !solved {
            status = SqpStatus::QpInfeasible;
            break;
        }
        let viol0 = violation(&sq.cv);
        if d.amax() <= opts.step_tolerance && viol0 <= 1e-9 {
            status = SqpStatus::Converged;
            break;
        }
        let lmax = sq.lambda[2 * n..].iter().fold(0.0f64, |m, &l| m.max(l));
        mu = mu.max(1.5 * lmax + 1e-3);
        let phi0 = f + mu * viol0;
        let dphi = gf.dot(&d) - mu * viol0;
        // Line search on the ℓ1 merit function.
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..20 {
            for i in 0..n {
                sq.qt[i] = (sq.q[i] + alpha * d[i]).clamp(ctx.lo[i], ctx.hi[i]);
            }
            let (ft, _) = ctx.values(sq);
            if ft.is_finite() {
                let phi = ft + mu * violation(&sq.tv);
                if phi <= phi0 + 1e-4 * alpha * dphi.min(0.0) {
                    accepted = true;
                    break;
                }
            }
            alpha *= 0.5;
        }
        if !accepted {
            status = SqpStatus::LineSearchFailed;
            break;
        }
        // ∇L at the old point with the QP multipliers (bounds are linear: they cancel).
        let mut gl_old = gf;
        for (l, g) in sq.lambda[2 * n..].iter().zip(&sq.cg) {
            gl_old -= g * *l;
        }
        let mut s = V6::zeros();
        for i in 0..n {
            s[i] = sq.qt[i] - sq.q[i];
        }
        sq.q.copy_from_slice(&sq.qt);
        let (f1, g1, t1) = ctx.full(sq);
        let mut gl_new = g1;
        for (l, g) in sq.lambda[2 * n..].iter().zip(&sq.cg) {
            gl_new -= g * *l;
        }
        f = f1;
        gf = g1;
        t = t1;
        // Damped BFGS (Powell).
        let y = gl_new - gl_old;
        let hs = h * s;
        let shs = s.dot(&hs);
        if shs > 1e-300 {
            let sy = s.dot(&y);
            let theta = if sy >= 0.2 * shs {
                1.0
            } else {
                0.8 * shs / (shs - sy)
            };
            let r = y * theta + hs * (1.0 - theta);
            let sr = s.dot(&r);
            if sr > 1e-300 {
                h += r * r.transpose() / sr - hs * hs.transpose() / shs;
                h = (h + h.transpose()) * 0.5;
            }
        }
        if s.amax() <= opts.step_tolerance && violation(&sq.cv) <= 1e-9 {
            status = SqpStatus::Converged;
            break;
        }
    }
    out.iterations = iterations;
    out.status = status;
    out.q = sq.q.clone();
    out.objective = f;
    out.t_pk = t;
    out.max_violation = sq.cv.iter().fold(0.0f64, |m, &c| m.max(-c));
    // Acceptance: exactly the GA candidates' test.
    kinematics::forward_unchecked(model, &mut ws.sqp.data, &out.q);
    let e = (kinematics::tool_point(&ws.sqp.data) - target).norm();
    if e <= params.position_tolerance {
        out.node = adj.check(ws, prev, &out.q).map(|(node, _)| node);
    }
    out
}

/// The `solver = "sqp"` branch of [`TrajectoryAdjacency::solve`]: the goal grid point is
/// C^f itself (as for the GA solver), a grid point closer to an obstacle than the tool
/// capsule's radius admits nothing, otherwise [`sqp_adjacent`] with default options.
pub(crate) fn solve_step(
    adj: &TrajectoryAdjacency,
    ws: &mut TrajectoryScratch,
    prev: &Node,
    cell: u32,
) -> Option<Node> {
    let base = adj.base();
    if cell == base.grid().goal_id() {
        let goal = base.goal().q.clone();
        return adj.check(ws, prev, &goal).map(|(n, _)| n);
    }
    let tp = Point3::from(base.target_pose(cell).translation.vector);
    let r = base.tool_radius();
    if r > 0.0 && adj.problem().scene.closest(&tp, &tp, r).is_some() {
        return None;
    }
    sqp_adjacent(adj, ws, prev, &tp, &SqpOptions::default()).node
}

/// Dense dual active-set QP (Goldfarb & Idnani 1983): minimises ½ dᵀHd + gᵀd subject to
/// `a_jᵀ d ≥ b_j`, given H⁻¹ (symmetric positive definite). On success writes d and the
/// multipliers (`lambda[j]`, 0 for inactive rows) and returns true; false when infeasible.
#[allow(clippy::too_many_arguments)]
fn solve_qp(
    h_inv: &M6,
    g: &V6,
    a: &[V6],
    b: &[f64],
    d: &mut V6,
    lambda: &mut [f64],
    active: &mut Vec<usize>,
    u: &mut Vec<f64>,
) -> bool {
    let m = a.len();
    *d = -(h_inv * g);
    active.clear();
    u.clear();
    lambda.iter_mut().for_each(|l| *l = 0.0);
    let scale = h_inv.norm().max(1e-300);
    for _ in 0..(4 * m + 20) {
        // Most violated inactive constraint.
        let mut p = usize::MAX;
        let mut worst = -1e-12;
        for j in 0..m {
            if active.contains(&j) {
                continue;
            }
            let s = a[j].dot(d) - b[j];
            if s < worst {
                worst = s;
                p = j;
            }
        }
        if p == usize::MAX {
            for (&j, &l) in active.iter().zip(u.iter()) {
                lambda[j] = l;
            }
            return true;
        }
        let np = a[p];
        let mut up = 0.0;
        let mut added = false;
        for _ in 0..(m + MAX_DOF + 2) {
            let Some((z, r)) = directions(h_inv, a, active, &np) else {
                return false;
            };
            let q = active.len();
            let (mut t1, mut k) = (f64::INFINITY, usize::MAX);
            for idx in 0..q {
                if r[idx] > 1e-12 {
                    let v = u[idx] / r[idx];
                    if v < t1 {
                        t1 = v;
                        k = idx;
                    }
                }
            }
            let zn = z.dot(&np);
            let s = np.dot(d) - b[p];
            let t2 = if q < MAX_DOF && zn > 1e-12 * np.norm_squared() * scale {
                -s / zn
            } else {
                f64::INFINITY
            };
            let t = t1.min(t2);
            if !t.is_finite() {
                return false;
            }
            for idx in 0..q {
                u[idx] -= t * r[idx];
            }
            up += t;
            if t2.is_finite() {
                *d += z * t;
            }
            if t2 <= t1 {
                active.push(p);
                u.push(up);
                added = true;
                break;
            }
            active.remove(k);
            u.remove(k);
        }
        if !added {
            return false;
        }
    }
    false
}

/// Primal step direction z = H⁻¹(I − N N*) n and dual direction r = N* n for the active
/// normals N (N* = (Nᵀ H⁻¹ N)⁻¹ Nᵀ H⁻¹); unused rows of r are zero.
fn directions(h_inv: &M6, a: &[V6], active: &[usize], np: &V6) -> Option<(V6, V6)> {
    let q = active.len();
    let hn = h_inv * np;
    if q == 0 {
        return Some((hn, V6::zeros()));
    }
    let mut nm = M6::zeros();
    for (c, &j) in active.iter().enumerate() {
        nm.set_column(c, &a[j]);
    }
    let hm = h_inv * nm;
    let mut gram = nm.transpose() * hm;
    for c in q..MAX_DOF {
        gram[(c, c)] = 1.0;
    }
    let ginv = gram.cholesky()?.inverse();
    let r = ginv * (hm.transpose() * np);
    let z = hn - hm * r;
    Some((z, r))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The QP solution satisfies the KKT conditions (checked independently).
    #[test]
    fn qp_meets_kkt() {
        let mut h = M6::identity();
        h[(0, 1)] = 0.3;
        h[(1, 0)] = 0.3;
        h[(2, 2)] = 2.0;
        let h_inv = h.try_inverse().unwrap();
        let g = V6::new(-1.0, -2.0, 0.5, 0.0, 1.0, -0.3);
        // d0 + d1 ≥ 1, d0 ≤ 0.2 (−d0 ≥ −0.2), d2 ≥ 0.1, d0 + d1 + d2 ≥ 1.5 (redundant-ish).
        let rows = [
            V6::new(1.0, 1.0, 0.0, 0.0, 0.0, 0.0),
            V6::new(-1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            V6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
            V6::new(1.0, 1.0, 1.0, 0.0, 0.0, 0.0),
            V6::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0),
        ];
        let b = [1.0, -0.2, 0.1, 1.5, 0.0];
        let (mut d, mut lam) = (V6::zeros(), vec![0.0; rows.len()]);
        let (mut act, mut u) = (Vec::new(), Vec::new());
        assert!(solve_qp(
            &h_inv, &g, &rows, &b, &mut d, &mut lam, &mut act, &mut u
        ));
        // Primal feasibility, dual feasibility, complementarity, stationarity.
        let mut grad = h * d + g;
        for (j, r) in rows.iter().enumerate() {
            let s = r.dot(&d) - b[j];
            assert!(s >= -1e-10, "row {j} violated by {s}");
            assert!(lam[j] >= -1e-12);
            assert!((lam[j] * s).abs() < 1e-10);
            grad -= r * lam[j];
        }
        assert!(grad.amax() < 1e-10, "stationarity {grad}");
    }

    #[test]
    fn qp_detects_infeasibility() {
        let h_inv = M6::identity();
        let g = V6::zeros();
        let rows = [
            V6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            V6::new(-1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        ];
        let b = [1.0, 0.0]; // d0 ≥ 1 and d0 ≤ 0
        let (mut d, mut lam) = (V6::zeros(), vec![0.0; 2]);
        let (mut act, mut u) = (Vec::new(), Vec::new());
        assert!(!solve_qp(
            &h_inv, &g, &rows, &b, &mut d, &mut lam, &mut act, &mut u
        ));
    }

    #[test]
    fn solver_key_parses() {
        assert_eq!(
            AdjacencySolver::parse("k", "sqp").unwrap(),
            AdjacencySolver::Sqp
        );
        let e = AdjacencySolver::parse("k", "nlp").unwrap_err().to_string();
        assert!(e.contains('k') && e.contains("nlp"), "{e}");
    }
}
