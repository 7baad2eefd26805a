//! Inverse kinematics (thesis §2.2.3, eq. 2.19–2.29).
//!
//! Two solvers:
//!
//! - [`PumaIk`] / [`puma_ik`]: the closed form of Craig 2005 that the thesis quotes
//!   (eq. 2.19–2.29) for a Puma-like arm (six revolute modified-DH joints, parallel joint-2
//!   and joint-3 axes, a spherical wrist), returning all eight branches. Craig (and the
//!   thesis) write it for α3 = −90°, α4 = +90°, α5 = −90°; Table A.1 has α3 = +90°,
//!   α4 = −90°, α5 = +90°. Re-derived here for both signs `σ = sign(α3)`:
//!   - position (eq. 2.19–2.23), with (px, py, pz) the wrist centre in frame 0: frame 4's
//!     origin in frame 3 is `(a3, −σ·d4, 0)`, so Craig's formulas hold with his d4 replaced
//!     by `d4c = −σ·d4` (for the table: −d4):
//!     q1 = atan2(py, px) − atan2(d3, ±√(px² + py² − d3²)) (eq. 2.19),
//!     K = (px² + py² + pz² − a2² − a3² − d3² − d4c²) / (2 a2) (eq. 2.20),
//!     q3 = atan2(a3, d4c) − atan2(K, ±√(a3² + d4c² − K²)) (eq. 2.21),
//!     q23 = atan2(B·X − A·pz, A·X + B·pz) with X = c1 px + s1 py, A = a2 c3 + a3,
//!     B = a2 s3 − d4c (eq. 2.22; the thesis prints a minus sign before the A·X term of the
//!     second argument, which the derivation and the FK round trip do not support),
//!     q2 = q23 − q3 (eq. 2.23);
//!   - orientation (eq. 2.24–2.28): with M = ⁰R₃ᵀ · ⁰R₆ (so M₁₃ = c1 c23 r13 + s1 c23 r23 −
//!     s23 r33, M₂₃ = −c1 s23 r13 − s1 s23 r23 − c23 r33, M₃₃ = −s1 r13 + c1 r23), the third
//!     column of ³R₆ = RotX(σ90°) RotZ(q4) RotX(−σ90°) RotZ(q5) RotX(σ90°) RotZ(q6) is
//!     (σ c4 s5, −σ c5, s4 s5). Hence q4 = atan2(M₃₃, σ M₁₃) (eq. 2.24: for σ = +1 the second
//!     argument changes sign), c5 = −σ M₂₃ (eq. 2.25: likewise), s5 = √(M₁₃² + M₃₃²) ≥ 0,
//!     q5 = atan2(s5, c5) (eq. 2.26), and q6 = atan2(N₂₁, N₁₁) with
//!     N = (RotX(α3) RotZ(q4) RotX(α4) RotZ(q5) RotX(α5))ᵀ · M = RotZ(q6) (eq. 2.27–2.28);
//!   - the flipped wrist (q4 + π, −q5, q6 + π) (eq. 2.29).
//!
//!   A base height d1 and a flange offset d6 along z6 are accepted as well, and the joint
//!   offsets θ of the table are honoured. Every branch is verified by FK round trips in
//!   `tests/ik.rs`.
//!
//! - [`solve_pose`] / [`solve_point`]: damped least squares (Levenberg–Marquardt with
//!   adaptive damping and joint-limit clamping) for any serial robot, on the full tool pose
//!   (6D) or the tool point only (3D), with a reusable [`IkScratch`].

use crate::error::{check_vector, Error, Result};
use crate::kinematics::{forward_unchecked, tool_jacobian, Data};
use crate::model::{JointKind, Model, Pose};
use nalgebra::{Matrix3, Point3, SMatrix, SVector, Vector3, Vector6};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Tolerance on the Puma-like pattern of the MDH table (rad and m).
const PATTERN_TOL: f64 = 1e-9;
/// Below this |sin θ5| the wrist is treated as singular (θ4 is then free).
pub const WRIST_SINGULAR_EPS: f64 = 1e-10;
/// Below this distance (m) of the wrist centre from the joint-1 axis (with d3 = 0) θ1 is free.
pub const SHOULDER_SINGULAR_EPS: f64 = 1e-12;
/// Joint values this close outside a limit (rad) are clamped onto it.
const LIMIT_SLACK: f64 = 1e-12;

/// Rotation about x by `a` as a matrix.
#[inline]
fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about z by `a` as a matrix.
#[inline]
fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// One closed-form branch of [`PumaIk`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkBranch {
    /// Joint values (already wrapped by multiples of 2π towards the limits and `q_ref`).
    pub q: [f64; 6],
    /// True when every joint of `q` lies within its position limits.
    pub within_limits: bool,
    /// Branch index 0..8: bit 2 selects the second θ1 root (shoulder), bit 1 the second θ3
    /// root (elbow), bit 0 the flipped wrist (θ4 + π, −θ5, θ6 + π).
    pub index: u8,
    /// The wrist of this branch is singular (s5 ≈ 0): θ4 was set to `q_ref[3]` (`q_ref[3] + π`
    /// when flipped) and θ6 solved for it.
    pub wrist_singular: bool,
}

/// All eight closed-form branches, unfiltered (for diagnostics), see [`PumaIk::branches`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkBranches {
    /// Branch `k` has `branches[k].index == k`.
    pub branches: [IkBranch; 8],
    /// Some branch has a singular wrist (s5 ≈ 0, see [`IkBranch::wrist_singular`]).
    pub wrist_singular: bool,
    /// The wrist centre lay on the joint-1 axis (possible only with d3 = 0): θ1 was set to
    /// `q_ref[0]` (and `q_ref[0] + π` for the second shoulder root).
    pub shoulder_singular: bool,
}

impl IkBranches {
    /// Iterates over the branches that lie within the joint limits.
    pub fn valid(&self) -> impl Iterator<Item = &IkBranch> {
        self.branches.iter().filter(|b| b.within_limits)
    }
}

/// The closed-form solutions within the joint limits, sorted by increasing (Euclidean,
/// joint-space) distance to the reference configuration. Fixed capacity, no allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolutions {
    q: [[f64; 6]; 8],
    index: [u8; 8],
    len: usize,
    /// See [`IkBranches::wrist_singular`].
    pub wrist_singular: bool,
    /// See [`IkBranches::shoulder_singular`].
    pub shoulder_singular: bool,
}

impl IkSolutions {
    /// Number of solutions (1..=8).
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when there is no solution (never the case for a returned value).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The solutions, nearest to `q_ref` first.
    pub fn as_slice(&self) -> &[[f64; 6]] {
        &self.q[..self.len]
    }

    /// Branch indices (see [`IkBranch::index`]) of the solutions, same order.
    pub fn branch_indices(&self) -> &[u8] {
        &self.index[..self.len]
    }

    /// The solution nearest to `q_ref`.
    pub fn best(&self) -> &[f64; 6] {
        &self.q[0]
    }

    /// Iterates over the solutions, nearest to `q_ref` first.
    pub fn iter(&self) -> std::slice::Iter<'_, [f64; 6]> {
        self.as_slice().iter()
    }
}

impl std::ops::Deref for IkSolutions {
    type Target = [[f64; 6]];
    fn deref(&self) -> &[[f64; 6]] {
        self.as_slice()
    }
}

impl<'a> IntoIterator for &'a IkSolutions {
    type Item = &'a [f64; 6];
    type IntoIter = std::slice::Iter<'a, [f64; 6]>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// Closed-form inverse kinematics of a Puma-like robot (thesis §2.2.3, eq. 2.19–2.29),
/// built once from a model and reused (it holds no heap data).
///
/// The geometry is read from the MDH rows of the model: a2 = `joints[2].mdh.a`,
/// d3 = `joints[2].mdh.d`, a3 = `joints[3].mdh.a`, d4 = `joints[3].mdh.d`, plus d1 and d6
/// when non-zero; the joint offsets (`joint.offset`, θ of the table) are honoured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PumaIk {
    d1: f64,
    a2: f64,
    d3: f64,
    a3: f64,
    /// Craig's d4: −σ·d4 of the model.
    d4c: f64,
    d6: f64,
    alpha: [f64; 3],
    sigma: f64,
    offset: [f64; 6],
    min: [f64; 6],
    max: [f64; 6],
    base_inv: Pose,
    tool_inv: Pose,
}

impl PumaIk {
    /// Reads the Puma geometry from `model`. Errors ([`Error::InvalidInput`] naming the
    /// joint field) when the model is not Puma-like: it needs six revolute joints built from
    /// MDH rows with α = (0, −90°, 0, σ90°, −σ90°, σ90°) for σ = ±1, a0 = a1 = d2 = a4 = d5 =
    /// a5 = 0, a2 ≠ 0, and joint origins that match their MDH rows.
    pub fn new(model: &Model) -> Result<Self> {
        if model.dof() != 6 {
            return Err(Error::invalid(
                "joints",
                model.dof(),
                "the Puma closed-form IK needs exactly 6 joints",
            ));
        }
        let mut mdh = [crate::model::Mdh {
            alpha: 0.0,
            a: 0.0,
            d: 0.0,
            theta: 0.0,
        }; 6];
        let mut offset = [0.0; 6];
        let mut min = [0.0; 6];
        let mut max = [0.0; 6];
        for (i, j) in model.joints.iter().enumerate() {
            let field = |k: &str| format!("joints[{i}] ({}).{k}", j.name);
            if j.kind != JointKind::Revolute {
                return Err(Error::invalid(
                    field("kind"),
                    "prismatic",
                    "the Puma closed-form IK needs revolute joints",
                ));
            }
            let m = j.mdh.ok_or_else(|| {
                Error::invalid(
                    field("mdh"),
                    "none",
                    "the Puma closed-form IK needs joints built from modified-DH rows",
                )
            })?;
            // The FK uses `origin`: it must be the MDH row RotX(α)·TransX(a)·TransZ(d).
            let r = rot_x(m.alpha);
            let t = Vector3::new(m.a, 0.0, 0.0) + r * Vector3::new(0.0, 0.0, m.d);
            let err =
                (j.origin.rotation.matrix() - r).norm() + (j.origin.translation.vector - t).norm();
            if err.is_nan() || err > 1e-9 {
                return Err(Error::invalid(
                    field("origin"),
                    format!("{:?}", j.origin.translation.vector),
                    "does not match the joint's modified-DH row",
                ));
            }
            mdh[i] = m;
            offset[i] = j.offset;
            min[i] = j.limits.min;
            max[i] = j.limits.max;
        }
        let sigma = if mdh[3].alpha > 0.0 { 1.0 } else { -1.0 };
        let want = [
            0.0,
            -FRAC_PI_2,
            0.0,
            sigma * FRAC_PI_2,
            -sigma * FRAC_PI_2,
            sigma * FRAC_PI_2,
        ];
        for i in 0..6 {
            let dev = (mdh[i].alpha - want[i]).abs();
            if dev.is_nan() || dev > PATTERN_TOL {
                return Err(Error::invalid(
                    format!("joints[{i}] ({}).mdh.alpha", model.joints[i].name),
                    mdh[i].alpha,
                    format!(
                        "a Puma-like arm needs alpha = {} rad here (pattern 0, -90°, 0, ±90°, ∓90°, ±90°)",
                        want[i]
                    ),
                ));
            }
        }
        let zeros = [
            (0, "a", mdh[0].a),
            (1, "a", mdh[1].a),
            (1, "d", mdh[1].d),
            (4, "a", mdh[4].a),
            (4, "d", mdh[4].d),
            (5, "a", mdh[5].a),
        ];
        for (i, k, v) in zeros {
            if v.is_nan() || v.abs() > PATTERN_TOL {
                return Err(Error::invalid(
                    format!("joints[{i}] ({}).mdh.{k}", model.joints[i].name),
                    v,
                    "must be 0 for a Puma-like arm (intersecting shoulder axes, spherical wrist)",
                ));
            }
        }
        if mdh[2].a.is_nan() || mdh[2].a.abs() <= PATTERN_TOL {
            return Err(Error::invalid(
                format!("joints[2] ({}).mdh.a", model.joints[2].name),
                mdh[2].a,
                "the upper-arm length a2 must not be 0",
            ));
        }
        Ok(PumaIk {
            d1: mdh[0].d,
            a2: mdh[2].a,
            d3: mdh[2].d,
            a3: mdh[3].a,
            d4c: -sigma * mdh[3].d,
            d6: mdh[5].d,
            alpha: [mdh[3].alpha, mdh[4].alpha, mdh[5].alpha],
            sigma,
            offset,
            min,
            max,
            base_inv: model.base.inverse(),
            tool_inv: model.tool.inverse(),
        })
    }

    /// Pose of frame 6 in frame 0 for a world tool pose: base⁻¹ · target · tool⁻¹.
    pub fn flange_pose(&self, target: &Pose) -> Pose {
        self.base_inv * target * self.tool_inv
    }

    /// Wrist centre (origin of frames 4 and 5) in the world frame for a world tool pose.
    pub fn wrist_centre(&self, target: &Pose) -> Point3<f64> {
        let t = target * self.tool_inv;
        let z6 = t.rotation.matrix().column(2).into_owned();
        Point3::from(t.translation.vector - z6 * self.d6)
    }

    /// All eight branches for the world tool pose `target`, each flagged within limits or
    /// not; joint values are wrapped by multiples of 2π into the limits (nearest to `q_ref`)
    /// when that makes them valid.
    ///
    /// Singularities never produce NaN: at a wrist singularity (|s5| < [`WRIST_SINGULAR_EPS`])
    /// θ4 is free and set to `q_ref[3]` (θ6 solved accordingly); with d3 = 0 and the wrist
    /// centre on the joint-1 axis θ1 is free and set to `q_ref[0]`.
    /// Errors: [`Error::Unreachable`] (naming the violated reach condition),
    /// [`Error::InvalidInput`] / [`Error::WrongLength`] for a bad `target` or `q_ref`.
    pub fn branches(&self, target: &Pose, q_ref: &[f64]) -> Result<IkBranches> {
        check_vector("q_ref", q_ref, 6)?;
        check_target(target)?;
        let t = self.flange_pose(target);
        let r06 = *t.rotation.matrix();
        let z6 = r06.column(2).into_owned();
        let p = t.translation.vector - z6 * self.d6 - Vector3::new(0.0, 0.0, self.d1);
        let (px, py, pz) = (p.x, p.y, p.z);
        let (a2, a3, d3, d4) = (self.a2, self.a3, self.d3, self.d4c);

        // Eq. 2.19: shoulder.
        let rho2 = px * px + py * py;
        let arg1 = rho2 - d3 * d3;
        let tol1 = 1e-12 * (rho2 + d3 * d3).max(1e-6);
        if arg1 < -tol1 {
            return Err(Error::Unreachable {
                reason: format!(
                    "the wrist centre is {:.6} m from the joint-1 axis, less than the shoulder offset |d3| = {:.6} m",
                    rho2.sqrt(),
                    d3.abs()
                ),
            });
        }
        let root1 = arg1.max(0.0).sqrt();
        let shoulder_singular = rho2.sqrt() < SHOULDER_SINGULAR_EPS && d3.abs() < PATTERN_TOL;
        let theta1 = if shoulder_singular {
            let t1 = q_ref[0] + self.offset[0];
            [t1, t1 + PI]
        } else {
            let phi = py.atan2(px);
            [phi - d3.atan2(root1), phi - d3.atan2(-root1)]
        };

        // Eq. 2.20–2.21: elbow.
        let k = (rho2 + pz * pz - a2 * a2 - a3 * a3 - d3 * d3 - d4 * d4) / (2.0 * a2);
        let r2 = a3 * a3 + d4 * d4;
        let arg3 = r2 - k * k;
        let tol3 = 1e-12 * (r2 + k * k).max(1e-6);
        if arg3 < -tol3 {
            let dist = (rho2 + pz * pz).sqrt();
            let l_min = ((a2 * a2 + r2 + d3 * d3) - 2.0 * a2.abs() * r2.sqrt())
                .max(0.0)
                .sqrt();
            let l_max = ((a2 * a2 + r2 + d3 * d3) + 2.0 * a2.abs() * r2.sqrt()).sqrt();
            return Err(Error::Unreachable {
                reason: format!(
                    "the wrist centre is {dist:.6} m from the shoulder; the arm reaches {l_min:.6} m to {l_max:.6} m"
                ),
            });
        }
        let root3 = arg3.max(0.0).sqrt();
        let psi = a3.atan2(d4);
        let theta3 = [psi - k.atan2(root3), psi - k.atan2(-root3)];

        let mut branches = [IkBranch {
            q: [0.0; 6],
            within_limits: false,
            index: 0,
            wrist_singular: false,
        }; 8];
        let mut wrist_singular = false;
        for (i1, &t1) in theta1.iter().enumerate() {
            let (s1, c1) = t1.sin_cos();
            let x = c1 * px + s1 * py;
            for (i3, &t3) in theta3.iter().enumerate() {
                // Eq. 2.22–2.24.
                let (s3, c3) = t3.sin_cos();
                let a = a2 * c3 + a3;
                let b = a2 * s3 - d4;
                let t23 = (b * x - a * pz).atan2(a * x + b * pz);
                let t2 = t23 - t3;
                // Eq. 2.26–2.29: wrist, from M = ⁰R₃ᵀ ⁰R₆.
                let r03 = rot_z(t1) * rot_x(-FRAC_PI_2) * rot_z(t23);
                let m = r03.transpose() * r06;
                let (m13, m23, m33) = (m[(0, 2)], m[(1, 2)], m[(2, 2)]);
                let s5 = m13.hypot(m33);
                let c5 = -self.sigma * m23;
                let singular = s5 < WRIST_SINGULAR_EPS;
                wrist_singular |= singular;
                let (t4, t5) = if singular {
                    (q_ref[3] + self.offset[3], 0.0f64.atan2(c5))
                } else {
                    (m33.atan2(self.sigma * m13), s5.atan2(c5))
                };
                for flip in 0..2 {
                    let (t4, t5) = if flip == 0 { (t4, t5) } else { (t4 + PI, -t5) };
                    let r36 = rot_x(self.alpha[0])
                        * rot_z(t4)
                        * rot_x(self.alpha[1])
                        * rot_z(t5)
                        * rot_x(self.alpha[2]);
                    let n = r36.transpose() * m;
                    let t6 = n[(1, 0)].atan2(n[(0, 0)]);
                    let theta = [t1, t2, t3, t4, t5, t6];
                    let index = ((i1 << 2) | (i3 << 1) | flip) as u8;
                    let mut q = [0.0; 6];
                    let mut within = true;
                    for j in 0..6 {
                        let (v, ok) = wrap_into_limits(
                            theta[j] - self.offset[j],
                            self.min[j],
                            self.max[j],
                            q_ref[j],
                        );
                        q[j] = v;
                        within &= ok;
                    }
                    branches[index as usize] = IkBranch {
                        q,
                        within_limits: within,
                        index,
                        wrist_singular: singular,
                    };
                }
            }
        }
        Ok(IkBranches {
            branches,
            wrist_singular,
            shoulder_singular,
        })
    }

    /// The closed-form solutions within the joint limits for the world tool pose `target`,
    /// sorted by distance to `q_ref` (see [`PumaIk::branches`] for the singular cases).
    /// Errors: as [`PumaIk::branches`], plus [`Error::OutsideLimits`] when no branch lies
    /// within the limits.
    pub fn solve(&self, target: &Pose, q_ref: &[f64]) -> Result<IkSolutions> {
        let all = self.branches(target, q_ref)?;
        let mut out = IkSolutions {
            q: [[0.0; 6]; 8],
            index: [0; 8],
            len: 0,
            wrist_singular: all.wrist_singular,
            shoulder_singular: all.shoulder_singular,
        };
        let mut dist = [0.0; 8];
        for b in all.valid() {
            let d: f64 = b.q.iter().zip(q_ref).map(|(a, r)| (a - r) * (a - r)).sum();
            // Insertion sort by distance.
            let mut k = out.len;
            while k > 0 && dist[k - 1] > d {
                dist[k] = dist[k - 1];
                out.q[k] = out.q[k - 1];
                out.index[k] = out.index[k - 1];
                k -= 1;
            }
            dist[k] = d;
            out.q[k] = b.q;
            out.index[k] = b.index;
            out.len += 1;
        }
        if out.len == 0 {
            let mut reason = String::from("all 8 branches violate a joint limit:");
            for b in &all.branches {
                reason.push_str(&format!(" {:.4?}", b.q));
            }
            return Err(Error::OutsideLimits { reason });
        }
        Ok(out)
    }
}

/// Closed-form Puma IK in one call: [`PumaIk::new`] then [`PumaIk::solve`]. Planners that
/// call it often should build the [`PumaIk`] once.
pub fn puma_ik(model: &Model, target: &Pose, q_ref: &[f64]) -> Result<IkSolutions> {
    PumaIk::new(model)?.solve(target, q_ref)
}

/// All eight branches in one call: [`PumaIk::new`] then [`PumaIk::branches`].
pub fn puma_ik_branches(model: &Model, target: &Pose, q_ref: &[f64]) -> Result<IkBranches> {
    PumaIk::new(model)?.branches(target, q_ref)
}

/// Shifts the angle `v` by a multiple of 2π into `[min, max]`, choosing the shift that
/// lands nearest to `reference`; returns the value and whether it lies within the limits
/// (when none does, the shift nearest to `reference` is returned, flagged false).
fn wrap_into_limits(v: f64, min: f64, max: f64, reference: f64) -> (f64, bool) {
    let k_ref = ((reference - v) / TAU).round();
    let k_lo = ((min - LIMIT_SLACK - v) / TAU).ceil();
    let k_hi = ((max + LIMIT_SLACK - v) / TAU).floor();
    if k_lo <= k_hi {
        let k = k_ref.clamp(k_lo, k_hi);
        ((v + k * TAU).clamp(min, max), true)
    } else {
        (v + k_ref * TAU, false)
    }
}

fn check_target(target: &Pose) -> Result<()> {
    let m = target.rotation.matrix();
    let t = &target.translation.vector;
    if m.iter().chain(t.iter()).any(|v| !v.is_finite()) {
        return Err(Error::invalid(
            "target",
            format!("{target:?}"),
            "must be finite",
        ));
    }
    if (m.transpose() * m - Matrix3::identity()).norm() > 1e-6
        || (m.determinant() - 1.0).abs() > 1e-6
    {
        return Err(Error::invalid(
            "target.rotation",
            format!("{m:?}"),
            "must be a proper rotation",
        ));
    }
    Ok(())
}

/// Rotation vector (axis · angle, the logarithm of SO(3)) of a rotation matrix, robust
/// near angle π (where the skew part vanishes).
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let cos = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let w = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let angle = cos.acos();
    if angle < 1e-6 {
        // sin θ ≈ θ: ω ≈ vee(R − Rᵀ)/2 (first order, exact to O(θ³)).
        return w * 0.5 * (1.0 + angle * angle / 6.0);
    }
    if angle < PI - 1e-4 {
        return w * (angle / (2.0 * angle.sin()));
    }
    // Near π: axis from the symmetric part, R + Rᵀ = 2 cosθ I + 2 (1 − cosθ) n nᵀ.
    let s = (r + r.transpose()) * 0.5 - Matrix3::identity() * cos;
    let (mut k, mut best) = (0, s[(0, 0)]);
    for i in 1..3 {
        if s[(i, i)] > best {
            k = i;
            best = s[(i, i)];
        }
    }
    let mut n: Vector3<f64> = s.column(k).into_owned();
    let norm = n.norm();
    if norm > 0.0 {
        n /= norm;
    }
    // Choose the sign of n that agrees with the (small) skew part.
    if n.dot(&w) < 0.0 {
        n = -n;
    }
    n * angle
}

/// Options of the damped-least-squares IK ([`solve_pose`], [`solve_point`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NumIkOptions {
    /// Maximum number of iterations (trial steps).
    pub max_iterations: usize,
    /// Converged when the position error is at most this (m).
    pub position_tolerance: f64,
    /// Converged when the orientation error is at most this (rad); pose variant only.
    pub orientation_tolerance: f64,
    /// Initial damping λ (the system solved is (J Jᵀ + λ² I) y = e).
    pub initial_damping: f64,
    /// Lower bound of the adaptive damping.
    pub min_damping: f64,
    /// Fails with [`Error::NoConvergence`] once the damping exceeds this (no descent).
    pub max_damping: f64,
    /// Largest joint step per iteration (Euclidean norm, rad / m).
    pub max_step: f64,
}

impl Default for NumIkOptions {
    fn default() -> Self {
        NumIkOptions {
            max_iterations: 200,
            position_tolerance: 1e-10,
            orientation_tolerance: 1e-10,
            initial_damping: 1e-2,
            min_damping: 1e-8,
            max_damping: 1e4,
            max_step: 0.5,
        }
    }
}

/// Reusable per-thread data of the numerical IK: kinematics data, Jacobian, trial vectors. Create
/// once per robot and thread; the solvers then allocate nothing.
#[derive(Debug, Clone)]
pub struct IkScratch {
    data: Data,
    jac: Vec<Vector6<f64>>,
    q: Vec<f64>,
    q_trial: Vec<f64>,
    dq: Vec<f64>,
    locked: Vec<bool>,
    iterations: usize,
    residual: f64,
}

impl IkScratch {
    /// Data sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        IkScratch {
            data: Data::new(model),
            jac: vec![Vector6::zeros(); n],
            q: vec![0.0; n],
            q_trial: vec![0.0; n],
            dq: vec![0.0; n],
            locked: vec![false; n],
            iterations: 0,
            residual: f64::INFINITY,
        }
    }

    /// The last iterate (the solution after a successful solve).
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Iterations used by the last solve.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Norm of the task error at the last iterate.
    pub fn residual(&self) -> f64 {
        self.residual
    }
}

/// Numerical IK on the full world tool pose (6D error: position, and the rotation vector of
/// R_target · R_toolᵀ): damped least squares Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e with adaptive λ
/// (halved after a successful step, quadrupled after a failed one) and joint-limit clamping
/// (joints pushed against a limit are frozen for that step). Starts from `q_start` clamped
/// into the limits. Returns the solution (borrowed from `ws`; `.to_vec()` to keep it) or
/// [`Error::NoConvergence`]. A local method: on the Puma 560, from starts up to 0.2 rad per
/// joint away from a solution and in its closed-form branch, about 2 in 10⁴ end at a local
/// minimum on a joint limit instead (a smaller `max_step` does not change that rate).
pub fn solve_pose<'w>(
    model: &Model,
    ws: &'w mut IkScratch,
    target: &Pose,
    q_start: &[f64],
    opts: &NumIkOptions,
) -> Result<&'w [f64]> {
    check_target(target)?;
    let pt = target.translation.vector;
    let rt = *target.rotation.matrix();
    let (tp, to) = (opts.position_tolerance, opts.orientation_tolerance);
    lm::<6, _, _>(
        model,
        ws,
        q_start,
        opts,
        |d: &Data| {
            let ep = pt - d.tool.translation.vector;
            let eo = rotation_log(&(rt * d.tool.rotation.matrix().transpose()));
            SVector::<f64, 6>::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z)
        },
        move |e: &SVector<f64, 6>| {
            e.fixed_rows::<3>(0).norm() <= tp && e.fixed_rows::<3>(3).norm() <= to
        },
    )
}

/// Numerical IK on the world tool point only (3D error), otherwise as [`solve_pose`].
pub fn solve_point<'w>(
    model: &Model,
    ws: &'w mut IkScratch,
    target: &Point3<f64>,
    q_start: &[f64],
    opts: &NumIkOptions,
) -> Result<&'w [f64]> {
    if !target.iter().all(|v| v.is_finite()) {
        return Err(Error::invalid(
            "target",
            format!("{target:?}"),
            "must be finite",
        ));
    }
    let pt = target.coords;
    let tp = opts.position_tolerance;
    lm::<3, _, _>(
        model,
        ws,
        q_start,
        opts,
        |d: &Data| pt - d.tool.translation.vector,
        move |e: &SVector<f64, 3>| e.norm() <= tp,
    )
}

fn lm<'w, const N: usize, E, C>(
    model: &Model,
    ws: &'w mut IkScratch,
    q_start: &[f64],
    opts: &NumIkOptions,
    error: E,
    converged: C,
) -> Result<&'w [f64]>
where
    E: Fn(&Data) -> SVector<f64, N>,
    C: Fn(&SVector<f64, N>) -> bool,
{
    let n = model.dof();
    check_vector("q_start", q_start, n)?;
    if ws.q.len() != n || ws.data.frames.len() != n + 1 {
        return Err(Error::WrongLength {
            field: "scratch (IkScratch::new for this model)".into(),
            expected: n,
            got: ws.q.len(),
        });
    }
    check_options(opts)?;
    for (i, j) in model.joints.iter().enumerate() {
        ws.q[i] = q_start[i].clamp(j.limits.min, j.limits.max);
    }
    forward_unchecked(model, &mut ws.data, &ws.q);
    let mut e = error(&ws.data);
    let mut cost = e.norm_squared();
    let mut lambda = opts.initial_damping;
    ws.iterations = 0;
    ws.residual = cost.sqrt();
    while !converged(&e) {
        if ws.iterations >= opts.max_iterations {
            return Err(Error::NoConvergence {
                reason: format!(
                    "{} iterations, task error {:.3e} (position/orientation tolerances {:.1e}/{:.1e})",
                    ws.iterations, ws.residual, opts.position_tolerance, opts.orientation_tolerance
                ),
            });
        }
        if lambda > opts.max_damping {
            return Err(Error::NoConvergence {
                reason: format!(
                    "stuck after {} iterations at task error {:.3e} (damping exceeded {:.1e}): target unreachable or at a joint limit",
                    ws.iterations, ws.residual, opts.max_damping
                ),
            });
        }
        ws.iterations += 1;
        tool_jacobian(model, &ws.data, &mut ws.jac);
        ws.locked.iter_mut().for_each(|l| *l = false);
        // Damped step, freezing joints that the step pushes beyond a limit.
        for _ in 0..=n {
            let mut a = SMatrix::<f64, N, N>::identity() * (lambda * lambda);
            for (col, &locked) in ws.jac.iter().zip(&ws.locked) {
                if !locked {
                    let c = SVector::<f64, N>::from_fn(|r, _| col[r]);
                    a += c * c.transpose();
                }
            }
            let y = match a.cholesky() {
                Some(ch) => ch.solve(&e),
                None => SVector::<f64, N>::zeros(),
            };
            let mut newly_locked = false;
            for j in 0..n {
                if ws.locked[j] {
                    ws.dq[j] = 0.0;
                    continue;
                }
                let col = &ws.jac[j];
                let d: f64 = (0..N).map(|r| col[r] * y[r]).sum();
                ws.dq[j] = d;
                let lim = &model.joints[j].limits;
                if (ws.q[j] >= lim.max && d > 0.0) || (ws.q[j] <= lim.min && d < 0.0) {
                    ws.locked[j] = true;
                    newly_locked = true;
                }
            }
            if !newly_locked {
                break;
            }
        }
        let norm = ws.dq.iter().map(|d| d * d).sum::<f64>().sqrt();
        let scale = if norm > opts.max_step {
            opts.max_step / norm
        } else {
            1.0
        };
        for (j, joint) in model.joints.iter().enumerate() {
            ws.q_trial[j] = (ws.q[j] + scale * ws.dq[j]).clamp(joint.limits.min, joint.limits.max);
        }
        forward_unchecked(model, &mut ws.data, &ws.q_trial);
        let e_trial = error(&ws.data);
        let cost_trial = e_trial.norm_squared();
        if cost_trial < cost {
            std::mem::swap(&mut ws.q, &mut ws.q_trial);
            e = e_trial;
            cost = cost_trial;
            ws.residual = cost.sqrt();
            lambda = (lambda * 0.5).max(opts.min_damping);
        } else {
            lambda *= 4.0;
            // Restore the data of the current iterate for the next Jacobian.
            forward_unchecked(model, &mut ws.data, &ws.q);
        }
    }
    Ok(&ws.q)
}

fn check_options(o: &NumIkOptions) -> Result<()> {
    let pos = |field: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(Error::invalid(field, v, "must be a positive finite number"))
        }
    };
    pos("options.position_tolerance", o.position_tolerance)?;
    pos("options.orientation_tolerance", o.orientation_tolerance)?;
    pos("options.initial_damping", o.initial_damping)?;
    pos("options.min_damping", o.min_damping)?;
    pos("options.max_damping", o.max_damping)?;
    pos("options.max_step", o.max_step)?;
    Ok(())
}
