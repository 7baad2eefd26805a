//! Inverse dynamics by the recursive Newton–Euler algorithm (thesis §2.3.1, eq. 2.30–2.38,
//! after Craig 2005 eq. 6.45–6.53), the joint-space mass matrix, joint power and the
//! kinetic and potential energy of the arm.
//!
//! Every algorithm is a function of the immutable [`Model`], a reusable [`Data`] created
//! once per thread by [`Data::new`], and slices of inputs and outputs; none of them
//! allocates. Each one comes as a checked version returning [`Result`] (lengths and finite
//! values are validated, errors name the argument) and an `_unchecked` hot version.
//!
//! Frames: link i carries frame i; its motion relative to frame i-1 is
//! `T(i-1 → i) = origin · Motion(q + offset)` (see [`crate::model::Joint`]). Velocities,
//! accelerations, forces and moments of link i are expressed in frame i. Gravity is given in
//! the world frame ([`Model::gravity`]) and rotated into frame 0 with [`Model::base`].

use crate::error::{check_vector, Error, Result};
use crate::kinematics;
use crate::model::{JointKind, Model};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Per-thread dynamics data. Sized for one model by [`Data::new`]; the algorithms of
/// this module fill it and allocate nothing. All vectors of link i are in frame i.
#[derive(Debug, Clone)]
pub struct Data {
    /// Number of joints the data was sized for.
    dof: usize,
    /// `rot[i]` = rotation of frame i+1 in frame i (the `ⁱR_{i+1}` of eq. 2.36–2.37).
    pub rot: Vec<Matrix3<f64>>,
    /// `pos[i]` = origin of frame i+1 in frame i (the `ⁱP_{i+1}` of eq. 2.32, 2.37).
    pub pos: Vec<Vector3<f64>>,
    /// Angular velocity ω of each link (eq. 2.30).
    pub omega: Vec<Vector3<f64>>,
    /// Angular acceleration ω̇ of each link (eq. 2.31).
    pub omega_dot: Vec<Vector3<f64>>,
    /// Linear acceleration v̇ of each frame origin, gravity included (eq. 2.32).
    pub v_dot: Vec<Vector3<f64>>,
    /// Linear velocity of each frame origin (filled by [`kinetic_energy`]).
    pub v: Vec<Vector3<f64>>,
    /// Inertial force F = m v̇_C at the centre of mass (eq. 2.34).
    pub inertial_force: Vec<Vector3<f64>>,
    /// Inertial moment N = ᶜI ω̇ + ω × ᶜI ω (eq. 2.35).
    pub inertial_moment: Vec<Vector3<f64>>,
    /// Force f exerted on link i by link i-1 (eq. 2.36).
    pub f: Vec<Vector3<f64>>,
    /// Moment n exerted on link i by link i-1 (eq. 2.37).
    pub n: Vec<Vector3<f64>>,
    /// Kinematics data used for world centre-of-mass positions ([`potential_energy`]).
    pub kin: kinematics::Data,
}

impl Data {
    /// Allocates data sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        let z = vec![Vector3::zeros(); n];
        Data {
            dof: n,
            rot: vec![Matrix3::identity(); n],
            pos: z.clone(),
            omega: z.clone(),
            omega_dot: z.clone(),
            v_dot: z.clone(),
            v: z.clone(),
            inertial_force: z.clone(),
            inertial_moment: z.clone(),
            f: z.clone(),
            n: z,
            kin: kinematics::Data::new(model),
        }
    }

    /// Number of joints this data was sized for.
    pub fn dof(&self) -> usize {
        self.dof
    }
}

fn check_data(model: &Model, data: &Data) -> Result<()> {
    if data.dof != model.dof()
        || data.kin.frames.len() != model.dof() + 1
        || data.kin.points.len() != model.points.len()
    {
        return Err(Error::WrongLength {
            field: "data (dynamics workspace of another model)".into(),
            expected: model.dof(),
            got: data.dof,
        });
    }
    Ok(())
}

fn check_out(field: &str, out: &[f64], expected: usize) -> Result<()> {
    if out.len() != expected {
        return Err(Error::WrongLength {
            field: field.to_string(),
            expected,
            got: out.len(),
        });
    }
    Ok(())
}

fn check_gravity(g: &Vector3<f64>) -> Result<()> {
    check_vector("gravity", g.as_slice(), 3)
}

/// Fills `data.rot` / `data.pos` with the joint transforms `T(i-1 → i)` at `q`.
#[inline(always)]
fn update_transforms(model: &Model, data: &mut Data, q: &[f64]) {
    for (i, joint) in model.joints.iter().enumerate() {
        let v = q[i] + joint.offset;
        let ro = joint.origin.rotation.matrix();
        let po = joint.origin.translation.vector;
        match joint.kind {
            JointKind::Revolute => {
                // origin · RotZ(v): only the first two columns mix.
                let (s, c) = v.sin_cos();
                let c0 = ro.column(0).into_owned();
                let c1 = ro.column(1).into_owned();
                data.rot[i] = Matrix3::from_columns(&[
                    c0 * c + c1 * s,
                    c1 * c - c0 * s,
                    ro.column(2).into_owned(),
                ]);
                data.pos[i] = po;
            }
            JointKind::Prismatic => {
                data.rot[i] = *ro;
                data.pos[i] = po + ro.column(2) * v;
            }
        }
    }
}

/// The outward (eq. 2.30–2.35) and inward (eq. 2.36–2.38) recursions on the transforms
/// already in `data`. `a0` is the linear acceleration given to frame 0 (−g in frame 0).
#[inline(always)]
fn passes<Qd: Fn(usize) -> f64, Qdd: Fn(usize) -> f64>(
    model: &Model,
    data: &mut Data,
    qd: Qd,
    qdd: Qdd,
    a0: Vector3<f64>,
    tau: &mut [f64],
) {
    let n = model.dof();
    let ez = Vector3::z();
    let mut w_p = Vector3::zeros();
    let mut wd_p = Vector3::zeros();
    let mut vd_p = a0;
    for i in 0..n {
        let r = &data.rot[i];
        let p = &data.pos[i];
        let (qdi, qddi) = (qd(i), qdd(i));
        // Acceleration of the new origin, still in the parent frame (eq. 2.32).
        let a_parent = wd_p.cross(p) + w_p.cross(&w_p.cross(p)) + vd_p;
        let w_r = r.tr_mul(&w_p);
        let wd_r = r.tr_mul(&wd_p);
        let vd_r = r.tr_mul(&a_parent);
        let (w, wd, vd) = match model.joints[i].kind {
            // Eq. 2.30–2.32 (Craig 6.45–6.47).
            JointKind::Revolute => (
                w_r + ez * qdi,
                wd_r + w_r.cross(&(ez * qdi)) + ez * qddi,
                vd_r,
            ),
            // Craig 6.45, 6.46 and 6.48 with a prismatic joint: ω and ω̇ pass through, the
            // origin gains the Coriolis term 2 ω × ḋ ẑ and the joint acceleration d̈ ẑ.
            JointKind::Prismatic => {
                let w = w_r;
                (w, wd_r, vd_r + w.cross(&(ez * (2.0 * qdi))) + ez * qddi)
            }
        };
        let link = &model.links[i];
        // Eq. 2.33–2.35.
        let vdc = wd.cross(&link.com) + w.cross(&w.cross(&link.com)) + vd;
        data.inertial_force[i] = vdc * link.mass;
        data.inertial_moment[i] = link.inertia * wd + w.cross(&(link.inertia * w));
        data.omega[i] = w;
        data.omega_dot[i] = wd;
        data.v_dot[i] = vd;
        w_p = w;
        wd_p = wd;
        vd_p = vd;
    }
    // Inward recursion, eq. 2.36–2.38.
    let mut f_c = Vector3::zeros(); // ⁱR_{i+1} f_{i+1}
    let mut n_c = Vector3::zeros(); // ⁱR_{i+1} n_{i+1}
    let mut p_c = Vector3::zeros(); // ⁱP_{i+1}
    for i in (0..n).rev() {
        let ff = data.inertial_force[i];
        let f = f_c + ff;
        let m = data.inertial_moment[i] + n_c + model.links[i].com.cross(&ff) + p_c.cross(&f_c);
        data.f[i] = f;
        data.n[i] = m;
        tau[i] = match model.joints[i].kind {
            JointKind::Revolute => m.z,
            JointKind::Prismatic => f.z,
        };
        let r = &data.rot[i];
        f_c = r * f;
        n_c = r * m;
        p_c = data.pos[i];
    }
}

/// Gravity acceleration of the world (`g_world`) expressed in frame 0.
#[inline(always)]
fn gravity_in_base(model: &Model, g_world: &Vector3<f64>) -> Vector3<f64> {
    model.base.rotation.matrix().tr_mul(g_world)
}

/// Inverse dynamics with the model's gravity: joint torques (forces for prismatic joints)
/// τ = M(q) q̈ + C(q, q̇) q̇ + g(q) by the Newton–Euler recursions of eq. 2.30–2.38.
/// Checked: every slice must have dof finite entries.
pub fn rnea(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) -> Result<()> {
    rnea_with_gravity(model, data, q, qd, qdd, &model.gravity, tau)
}

/// [`rnea`] without checks. All slices must have dof entries.
#[inline]
pub fn rnea_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) {
    rnea_with_gravity_unchecked(model, data, q, qd, qdd, &model.gravity, tau)
}

/// Inverse dynamics (eq. 2.30–2.38) under the gravity acceleration `gravity`, given in the
/// world frame (pass zero to get M q̈ + C q̇ alone). Checked.
pub fn rnea_with_gravity(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) -> Result<()> {
    let n = model.dof();
    check_data(model, data)?;
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("qdd", qdd, n)?;
    check_gravity(gravity)?;
    check_out("tau", tau, n)?;
    rnea_with_gravity_unchecked(model, data, q, qd, qdd, gravity, tau);
    Ok(())
}

/// [`rnea_with_gravity`] without checks. All slices must have dof entries.
#[inline]
pub fn rnea_with_gravity_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) {
    let n = model.dof();
    debug_assert!(q.len() == n && qd.len() == n && qdd.len() == n && tau.len() == n);
    let g0 = gravity_in_base(model, gravity);
    update_transforms(model, data, q);
    passes(model, data, |i| qd[i], |i| qdd[i], -g0, tau);
}

/// Gravity torques g(q) = τ(q, 0, 0) under the model's gravity (eq. 2.30–2.38 at rest).
/// Checked.
pub fn gravity_torques(model: &Model, data: &mut Data, q: &[f64], tau: &mut [f64]) -> Result<()> {
    let n = model.dof();
    check_data(model, data)?;
    check_vector("q", q, n)?;
    check_out("tau", tau, n)?;
    gravity_torques_unchecked(model, data, q, tau);
    Ok(())
}

/// [`gravity_torques`] without checks.
#[inline]
pub fn gravity_torques_unchecked(model: &Model, data: &mut Data, q: &[f64], tau: &mut [f64]) {
    let g0 = gravity_in_base(model, &model.gravity);
    update_transforms(model, data, q);
    passes(model, data, |_| 0.0, |_| 0.0, -g0, tau);
}

/// Velocity-product torques C(q, q̇) q̇ = τ(q, q̇, 0) without gravity (Coriolis and
/// centrifugal terms). Checked.
pub fn coriolis_torques(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &mut [f64],
) -> Result<()> {
    let n = model.dof();
    check_data(model, data)?;
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_out("tau", tau, n)?;
    coriolis_torques_unchecked(model, data, q, qd, tau);
    Ok(())
}

/// [`coriolis_torques`] without checks.
#[inline]
pub fn coriolis_torques_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &mut [f64],
) {
    update_transforms(model, data, q);
    passes(model, data, |i| qd[i], |_| 0.0, Vector3::zeros(), tau);
}

/// Joint-space mass matrix M(q) (dof × dof): column j is the Newton–Euler torque
/// (eq. 2.30–2.38) for q̈ = e_j with q̇ = 0 and no gravity. Checked: `out` must be dof × dof.
pub fn mass_matrix(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    out: &mut DMatrix<f64>,
) -> Result<()> {
    let n = model.dof();
    check_data(model, data)?;
    check_vector("q", q, n)?;
    if out.nrows() != n || out.ncols() != n {
        return Err(Error::invalid(
            "out",
            format!("{}×{} matrix", out.nrows(), out.ncols()),
            format!("the mass matrix must be {n}×{n}"),
        ));
    }
    mass_matrix_unchecked(model, data, q, out.as_mut_slice());
    Ok(())
}

/// [`mass_matrix`] without checks, into a column-major dof × dof slice
/// (`out[i + j·dof] = M[i][j]`; a `DMatrix`'s `as_mut_slice()` has this layout).
#[inline]
pub fn mass_matrix_unchecked(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) {
    let n = model.dof();
    debug_assert_eq!(out.len(), n * n);
    update_transforms(model, data, q);
    for (j, col) in out.chunks_exact_mut(n).enumerate() {
        passes(
            model,
            data,
            |_| 0.0,
            |i| if i == j { 1.0 } else { 0.0 },
            Vector3::zeros(),
            col,
        );
    }
}

/// Mechanical power delivered by each actuator, P_i = τ_i q̇_i (W). Checked: all three
/// slices must have the same length.
pub fn joint_power(tau: &[f64], qd: &[f64], out: &mut [f64]) -> Result<()> {
    let n = tau.len();
    check_vector("tau", tau, n)?;
    check_vector("qd", qd, n)?;
    check_out("out", out, n)?;
    joint_power_unchecked(tau, qd, out);
    Ok(())
}

/// [`joint_power`] without checks.
#[inline]
pub fn joint_power_unchecked(tau: &[f64], qd: &[f64], out: &mut [f64]) {
    for ((o, t), v) in out.iter_mut().zip(tau).zip(qd) {
        *o = t * v;
    }
}

/// Kinetic energy of the arm, Σ ½ m_i |v_Ci|² + ½ ω_iᵀ ᶜI_i ω_i, from the link velocities
/// of the outward recursion (eq. 2.30 and the velocity form of eq. 2.32); independent of
/// the mass matrix. Leaves ω in `data.omega` and origin velocities in `data.v`. Checked.
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> Result<f64> {
    let n = model.dof();
    check_data(model, data)?;
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    Ok(kinetic_energy_unchecked(model, data, q, qd))
}

/// [`kinetic_energy`] without checks.
#[inline]
pub fn kinetic_energy_unchecked(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    update_transforms(model, data, q);
    let ez = Vector3::z();
    let mut w_p = Vector3::zeros();
    let mut v_p = Vector3::zeros();
    let mut e = 0.0;
    for (i, &qdi) in qd.iter().enumerate().take(model.dof()) {
        let r = &data.rot[i];
        let w_r = r.tr_mul(&w_p);
        let v_r = r.tr_mul(&(v_p + w_p.cross(&data.pos[i])));
        let (w, v) = match model.joints[i].kind {
            JointKind::Revolute => (w_r + ez * qdi, v_r),
            JointKind::Prismatic => (w_r, v_r + ez * qdi),
        };
        let link = &model.links[i];
        let vc = v + w.cross(&link.com);
        e += 0.5 * link.mass * vc.norm_squared() + 0.5 * w.dot(&(link.inertia * w));
        data.omega[i] = w;
        data.v[i] = v;
        w_p = w;
        v_p = v;
    }
    e
}

/// Potential energy of the arm in the model's gravity field, −Σ m_i gᵀ p_Ci, with the world
/// centre-of-mass positions p_Ci from forward kinematics ([`kinematics::forward_unchecked`],
/// into `data.kin`). Zero at the world origin. Checked.
pub fn potential_energy(model: &Model, data: &mut Data, q: &[f64]) -> Result<f64> {
    check_data(model, data)?;
    check_vector("q", q, model.dof())?;
    Ok(potential_energy_unchecked(model, data, q))
}

/// [`potential_energy`] without checks.
#[inline]
pub fn potential_energy_unchecked(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    kinematics::forward_unchecked(model, &mut data.kin, q);
    let g = model.gravity;
    model
        .links
        .iter()
        .enumerate()
        .map(|(i, link)| {
            let f = &data.kin.frames[i + 1];
            let pc = f.rotation * link.com + f.translation.vector;
            -link.mass * g.dot(&pc)
        })
        .sum()
}
