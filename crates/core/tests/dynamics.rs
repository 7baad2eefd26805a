//! Newton–Euler dynamics against independent facts: DESIGN.md's check torques for the Puma
//! 560, gravity torques as the gradient of the potential energy (central differences), a
//! symmetric positive-definite mass matrix with τ − g = M q̈, the power balance
//! q̇ᵀτ = d(T + V)/dt along smooth motions, closed-form dynamics of small prismatic robots,
//! errors that name the bad argument, and no allocation in the hot functions.

use proptest::prelude::*;
use pumaga_core::dynamics::{self, Data};
use pumaga_core::nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Translation3, Unit, Vector3};
use pumaga_core::robots::puma560;
use pumaga_core::{Error, Joint, JointKind, JointLimits, Link, Model, Pose};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

// ---------------------------------------------------------------------------------------
// Allocation counter (per thread, so concurrent tests do not disturb each other).

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

// ---------------------------------------------------------------------------------------
// Helpers.

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Example 1's start configuration (thesis Table 3.1), radians.
fn example1_start() -> [f64; 6] {
    [59.09, -145.38, 13.03, 1.13, 31.68, 0.0].map(|d| d * DEG)
}

fn pose(axis: [f64; 3], angle: f64, t: [f64; 3]) -> Pose {
    Pose::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::from(axis)), angle),
    )
}

/// A full inertia tensor R diag(a, b, c) Rᵀ (a, b, c satisfy the triangle inequality).
fn inertia(a: f64, b: f64, c: f64, axis: [f64; 3], angle: f64) -> Matrix3<f64> {
    let r = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::from(axis)), angle);
    r.matrix() * Matrix3::from_diagonal(&Vector3::new(a, b, c)) * r.matrix().transpose()
}

fn joint(name: &str, kind: JointKind, origin: Pose, offset: f64) -> Joint {
    Joint {
        name: name.into(),
        kind,
        origin,
        offset,
        mdh: None,
        limits: JointLimits::position(-10.0, 10.0),
    }
}

fn link(mass: f64, com: [f64; 3], inertia: Matrix3<f64>) -> Link {
    Link {
        mass,
        com: Vector3::from(com),
        inertia,
    }
}

fn bare_model(name: &str, joints: Vec<Joint>, links: Vec<Link>, base: Pose) -> Model {
    Model {
        name: name.into(),
        joints,
        links,
        points: vec![],
        segments: vec![],
        self_collision_pairs: vec![],
        segment_links: vec![],
        base,
        tool: Pose::identity(),
        gravity: Vector3::new(0.0, 0.0, -9.81),
        significant_points: vec![],
    }
}

/// A 4-joint toy robot with two prismatic joints, general (non-DH) joint origins, full
/// inertia tensors, centres of mass off the joint axes and a tilted, shifted base.
fn toy_prismatic() -> Model {
    let joints = vec![
        joint(
            "j1",
            JointKind::Revolute,
            pose([0.0, 0.0, 1.0], 0.0, [0.0, 0.0, 0.3]),
            0.1,
        ),
        joint(
            "j2",
            JointKind::Prismatic,
            pose([1.0, 0.3, -0.2], 1.1, [0.1, 0.05, 0.2]),
            0.25,
        ),
        joint(
            "j3",
            JointKind::Revolute,
            pose([0.2, 1.0, 0.4], -0.7, [0.0, 0.15, 0.1]),
            -0.3,
        ),
        joint(
            "j4",
            JointKind::Prismatic,
            pose([-0.5, 0.1, 1.0], 0.9, [0.2, -0.1, 0.05]),
            0.0,
        ),
    ];
    let links = vec![
        link(
            4.0,
            [0.02, -0.03, 0.1],
            inertia(0.05, 0.06, 0.04, [1.0, 2.0, 3.0], 0.4),
        ),
        link(
            2.5,
            [0.1, 0.02, -0.05],
            inertia(0.02, 0.03, 0.04, [0.0, 1.0, 1.0], 1.2),
        ),
        link(
            1.5,
            [-0.04, 0.08, 0.03],
            inertia(0.01, 0.015, 0.012, [1.0, 0.0, 0.5], -0.6),
        ),
        link(
            0.8,
            [0.03, 0.01, 0.12],
            inertia(0.004, 0.005, 0.003, [0.3, 0.3, 1.0], 0.8),
        ),
    ];
    let base = pose([0.3, -1.0, 0.2], 0.5, [0.4, -0.2, 0.1]);
    let m = bare_model("toy", joints, links, base);
    m.validate().unwrap();
    m
}

/// The Puma 560 standing on a tilted base, so that gravity is not along −z0.
fn tilted_puma() -> Model {
    let mut m = puma560();
    m.base = pose([1.0, 0.5, 0.0], 0.6, [0.2, 0.1, 0.5]);
    m
}

/// A smooth motion q(t) = a + Σ_k b_k sin(w_k t + φ_k) with its first two derivatives.
#[derive(Debug, Clone)]
struct Motion {
    a: Vec<f64>,
    terms: Vec<[(f64, f64, f64); 2]>,
}

impl Motion {
    fn eval(&self, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = self.a.len();
        let (mut q, mut qd, mut qdd) = (self.a.clone(), vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            for &(b, w, ph) in &self.terms[i] {
                let (s, c) = (w * t + ph).sin_cos();
                q[i] += b * s;
                qd[i] += b * w * c;
                qdd[i] -= b * w * w * s;
            }
        }
        (q, qd, qdd)
    }
}

fn motion_strategy(n: usize) -> impl Strategy<Value = Motion> {
    let term = (-0.8..0.8f64, 0.3..4.0f64, -3.2..3.2f64);
    (
        proptest::collection::vec(-2.0..2.0f64, n),
        proptest::collection::vec([term.clone(), term], n),
    )
        .prop_map(|(a, terms)| Motion { a, terms })
}

fn total_energy(m: &Model, d: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    dynamics::kinetic_energy(m, d, q, qd).unwrap() + dynamics::potential_energy(m, d, q).unwrap()
}

/// q̇ᵀτ (τ from the Newton–Euler recursion) equals dE/dt by central differences in t.
fn check_power_balance(
    m: &Model,
    motion: &Motion,
    t: f64,
) -> std::result::Result<(), TestCaseError> {
    let n = m.dof();
    let mut d = Data::new(m);
    let (q, qd, qdd) = motion.eval(t);
    let mut tau = vec![0.0; n];
    dynamics::rnea(m, &mut d, &q, &qd, &qdd, &mut tau).unwrap();
    let mut p = vec![0.0; n];
    dynamics::joint_power(&tau, &qd, &mut p).unwrap();
    let power: f64 = p.iter().sum();
    let scale: f64 = p.iter().map(|x| x.abs()).sum::<f64>() + 1.0;
    let h = 1e-5;
    let (qa, qda, _) = motion.eval(t + h);
    let (qb, qdb, _) = motion.eval(t - h);
    let de = (total_energy(m, &mut d, &qa, &qda) - total_energy(m, &mut d, &qb, &qdb)) / (2.0 * h);
    prop_assert!(
        (power - de).abs() < 1e-6 * scale,
        "q̇ᵀτ = {power}, dE/dt = {de}"
    );
    Ok(())
}

/// g(q) = ∂V/∂q by central differences.
fn check_gravity_gradient(m: &Model, q: &[f64]) -> std::result::Result<(), TestCaseError> {
    let n = m.dof();
    let mut d = Data::new(m);
    let mut g = vec![0.0; n];
    dynamics::gravity_torques(m, &mut d, q, &mut g).unwrap();
    // rnea at rest gives the same torques.
    let mut tau = vec![0.0; n];
    let zero = vec![0.0; n];
    dynamics::rnea(m, &mut d, q, &zero, &zero, &mut tau).unwrap();
    let h = 1e-5;
    for i in 0..n {
        let (mut qa, mut qb) = (q.to_vec(), q.to_vec());
        qa[i] += h;
        qb[i] -= h;
        let dv = (dynamics::potential_energy(m, &mut d, &qa).unwrap()
            - dynamics::potential_energy(m, &mut d, &qb).unwrap())
            / (2.0 * h);
        prop_assert!(
            (g[i] - dv).abs() < 1e-6 * (1.0 + dv.abs()),
            "joint {i}: g = {}, dV/dq = {dv}",
            g[i]
        );
        prop_assert!((tau[i] - g[i]).abs() < 1e-12 * (1.0 + g[i].abs()));
    }
    Ok(())
}

/// M symmetric positive definite; τ(q, 0, q̈) − g(q) = M q̈; C q̇ = τ(q, q̇, 0) − g(q);
/// T = ½ q̇ᵀ M q̇ (T from link velocities, independent of M).
fn check_mass_matrix(
    m: &Model,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> std::result::Result<(), TestCaseError> {
    let n = m.dof();
    let mut d = Data::new(m);
    let mut mm = DMatrix::zeros(n, n);
    dynamics::mass_matrix(m, &mut d, q, &mut mm).unwrap();
    let scale = mm.norm();
    prop_assert!(
        (&mm - mm.transpose()).norm() < 1e-12 * scale,
        "M not symmetric: {mm}"
    );
    let sym = (&mm + mm.transpose()) * 0.5;
    let eig = sym.clone().symmetric_eigenvalues();
    prop_assert!(
        eig.min() > 1e-9 * scale,
        "M not positive definite: eigenvalues {eig}"
    );
    prop_assert!(sym.cholesky().is_some());

    let zero = vec![0.0; n];
    let mut g = vec![0.0; n];
    dynamics::gravity_torques(m, &mut d, q, &mut g).unwrap();
    let mut tau = vec![0.0; n];
    dynamics::rnea(m, &mut d, q, &zero, qdd, &mut tau).unwrap();
    let mq = &mm * DVector::from_column_slice(qdd);
    for i in 0..n {
        let lhs = tau[i] - g[i];
        prop_assert!(
            (lhs - mq[i]).abs() < 1e-9 * (1.0 + mq[i].abs()),
            "τ−g = {lhs}, Mq̈ = {}",
            mq[i]
        );
    }
    // Without gravity, rnea gives M q̈ + C q̇; with it, M q̈ + C q̇ + g.
    let mut c = vec![0.0; n];
    dynamics::coriolis_torques(m, &mut d, q, qd, &mut c).unwrap();
    let mut full = vec![0.0; n];
    dynamics::rnea(m, &mut d, q, qd, qdd, &mut full).unwrap();
    let mut nog = vec![0.0; n];
    dynamics::rnea_with_gravity(m, &mut d, q, qd, qdd, &Vector3::zeros(), &mut nog).unwrap();
    for i in 0..n {
        let expect = mq[i] + c[i] + g[i];
        prop_assert!((full[i] - expect).abs() < 1e-9 * (1.0 + expect.abs()));
        prop_assert!((nog[i] - mq[i] - c[i]).abs() < 1e-9 * (1.0 + expect.abs()));
    }
    let qdv = DVector::from_column_slice(qd);
    let t_m = 0.5 * qdv.dot(&(&mm * &qdv));
    let t = dynamics::kinetic_energy(m, &mut d, q, qd).unwrap();
    prop_assert!(
        (t - t_m).abs() < 1e-10 * (1.0 + t.abs()),
        "T = {t}, ½q̇ᵀMq̇ = {t_m}"
    );
    Ok(())
}

fn vec_in(n: usize, r: f64) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-r..r, n)
}

// ---------------------------------------------------------------------------------------
// Puma 560.

#[test]
fn puma_torques_match_design_check_value() {
    let m = puma560();
    let mut d = Data::new(&m);
    let mut tau = [0.0; 6];
    dynamics::rnea(
        &m,
        &mut d,
        &example1_start(),
        &[0.0; 6],
        &[0.0; 6],
        &mut tau,
    )
    .unwrap();
    let expect: [f64; 6] = [0.0, 76.551, 19.621, -0.00153, 0.19701, 0.0];
    for i in 0..6 {
        let tol = 1e-4 + 1e-3 * expect[i].abs();
        assert!(
            (tau[i] - expect[i]).abs() < tol,
            "joint {}: {} vs {} (all {tau:?})",
            i + 1,
            tau[i],
            expect[i]
        );
    }
    // Same through gravity_torques.
    let mut g = [0.0; 6];
    dynamics::gravity_torques(&m, &mut d, &example1_start(), &mut g).unwrap();
    for i in 0..6 {
        assert!((g[i] - tau[i]).abs() < 1e-12);
    }
}

#[test]
fn reversed_gravity_reverses_torques() {
    let m = puma560();
    let mut d = Data::new(&m);
    let q = example1_start();
    let (mut a, mut b) = ([0.0; 6], [0.0; 6]);
    dynamics::rnea(&m, &mut d, &q, &[0.0; 6], &[0.0; 6], &mut a).unwrap();
    dynamics::rnea_with_gravity(&m, &mut d, &q, &[0.0; 6], &[0.0; 6], &-m.gravity, &mut b).unwrap();
    for i in 0..6 {
        assert!((a[i] + b[i]).abs() < 1e-12 * (1.0 + a[i].abs()));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn puma_gravity_is_potential_gradient(q in vec_in(6, 3.2)) {
        check_gravity_gradient(&puma560(), &q)?;
        check_gravity_gradient(&tilted_puma(), &q)?;
    }

    #[test]
    fn puma_mass_matrix_spd_and_consistent(
        q in vec_in(6, 3.2), qd in vec_in(6, 3.0), qdd in vec_in(6, 10.0)
    ) {
        check_mass_matrix(&puma560(), &q, &qd, &qdd)?;
        check_mass_matrix(&tilted_puma(), &q, &qd, &qdd)?;
    }

    #[test]
    fn puma_power_balance(motion in motion_strategy(6), t in 0.0..3.0f64) {
        check_power_balance(&puma560(), &motion, t)?;
        check_power_balance(&tilted_puma(), &motion, t)?;
    }

    // -----------------------------------------------------------------------------------
    // Toy robot with prismatic joints.

    #[test]
    fn toy_gravity_is_potential_gradient(q in vec_in(4, 2.0)) {
        check_gravity_gradient(&toy_prismatic(), &q)?;
    }

    #[test]
    fn toy_mass_matrix_spd_and_consistent(
        q in vec_in(4, 2.0), qd in vec_in(4, 3.0), qdd in vec_in(4, 10.0)
    ) {
        check_mass_matrix(&toy_prismatic(), &q, &qd, &qdd)?;
    }

    #[test]
    fn toy_power_balance(motion in motion_strategy(4), t in 0.0..3.0f64) {
        check_power_balance(&toy_prismatic(), &motion, t)?;
    }

    /// A vertical rotary joint carrying a horizontal prismatic slider with a point mass
    /// at its origin: τ1 = (Izz + m r²) θ̈ + 2 m r ṙ θ̇, f2 = m (r̈ − r θ̇²) (polar
    /// coordinates), independent of gravity.
    #[test]
    fn rotating_slider_closed_form(
        th in -3.0..3.0f64, r in -1.0..1.0f64,
        thd in -3.0..3.0f64, rd in -2.0..2.0f64,
        thdd in -5.0..5.0f64, rdd in -5.0..5.0f64,
    ) {
        let izz = 0.3;
        let m1 = 2.0;
        let m = bare_model(
            "slider",
            vec![
                joint("spin", JointKind::Revolute, Pose::identity(), 0.0),
                // Slider axis along x1: rotate z onto x by +90° about y.
                joint("slide", JointKind::Prismatic, pose([0.0, 1.0, 0.0], 90.0 * DEG, [0.0; 3]), 0.0),
            ],
            vec![
                link(5.0, [0.0; 3], Matrix3::from_diagonal(&Vector3::new(0.2, 0.2, izz))),
                link(m1, [0.0; 3], Matrix3::zeros()),
            ],
            Pose::identity(),
        );
        m.validate().unwrap();
        let mut d = Data::new(&m);
        let mut tau = [0.0; 2];
        dynamics::rnea(&m, &mut d, &[th, r], &[thd, rd], &[thdd, rdd], &mut tau).unwrap();
        let t1 = (izz + m1 * r * r) * thdd + 2.0 * m1 * r * rd * thd;
        let f2 = m1 * (rdd - r * thd * thd);
        prop_assert!((tau[0] - t1).abs() < 1e-10 * (1.0 + t1.abs()), "{} vs {t1}", tau[0]);
        prop_assert!((tau[1] - f2).abs() < 1e-10 * (1.0 + f2.abs()), "{} vs {f2}", tau[1]);
    }
}

/// A single vertical prismatic joint lifting a mass: f = m (d̈ + 9.81); along a base tilted
/// by β the gravity component is 9.81 cos β.
#[test]
fn vertical_slider_closed_form() {
    for beta in [0.0, 0.4, 1.2] {
        let m = bare_model(
            "lift",
            vec![joint("lift", JointKind::Prismatic, Pose::identity(), 0.3)],
            vec![link(
                3.0,
                [0.1, -0.2, 0.05],
                inertia(0.1, 0.2, 0.15, [1.0, 1.0, 0.0], 0.3),
            )],
            pose([1.0, 0.0, 0.0], beta, [0.0, 0.0, 1.0]),
        );
        m.validate().unwrap();
        let mut d = Data::new(&m);
        let mut f = [0.0];
        dynamics::rnea(&m, &mut d, &[0.2], &[0.7], &[1.5], &mut f).unwrap();
        let expect = 3.0 * (1.5 + 9.81 * beta.cos());
        assert!((f[0] - expect).abs() < 1e-12, "{} vs {expect}", f[0]);
        let mut mm = DMatrix::zeros(1, 1);
        dynamics::mass_matrix(&m, &mut d, &[0.2], &mut mm).unwrap();
        assert!((mm[(0, 0)] - 3.0).abs() < 1e-12);
        // T = ½ m ḋ², V = m g · height of the COM.
        let t = dynamics::kinetic_energy(&m, &mut d, &[0.2], &[0.7]).unwrap();
        assert!((t - 0.5 * 3.0 * 0.49).abs() < 1e-12);
    }
}

/// A pendulum: one horizontal revolute axis, a point mass at distance l along x1:
/// τ = m l² θ̈ + m g l cos θ.
#[test]
fn pendulum_closed_form() {
    let (mass, l) = (2.0, 0.7);
    let m = bare_model(
        "pendulum",
        vec![joint(
            "swing",
            JointKind::Revolute,
            pose([1.0, 0.0, 0.0], 90.0 * DEG, [0.0; 3]),
            0.0,
        )],
        vec![link(mass, [l, 0.0, 0.0], Matrix3::zeros())],
        Pose::identity(),
    );
    m.validate().unwrap();
    let mut d = Data::new(&m);
    for (th, thd, thdd) in [(0.0, 0.0, 0.0), (0.5, 1.0, -2.0), (2.0, -3.0, 4.0)] {
        let mut tau = [0.0];
        dynamics::rnea(&m, &mut d, &[th], &[thd], &[thdd], &mut tau).unwrap();
        // Frame 1 = RotX(90°)·RotZ(θ): x1 = (cos θ, 0, sin θ) in world, COM height l sin θ.
        let expect = mass * l * l * thdd + mass * 9.81 * l * th.cos();
        assert!((tau[0] - expect).abs() < 1e-12, "{} vs {expect}", tau[0]);
        let v = dynamics::potential_energy(&m, &mut d, &[th]).unwrap();
        assert!((v - mass * 9.81 * l * th.sin()).abs() < 1e-12);
    }
}

// ---------------------------------------------------------------------------------------
// Bad input and allocation.

fn field_of(e: &Error) -> &str {
    match e {
        Error::InvalidInput { field, .. } | Error::WrongLength { field, .. } => field,
        other => panic!("unexpected error {other:?}"),
    }
}

#[test]
fn bad_input_names_the_argument() {
    let m = puma560();
    let mut d = Data::new(&m);
    let ok = [0.1; 6];
    let mut tau = [0.0; 6];
    let nan = [0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0];

    let e = dynamics::rnea(&m, &mut d, &[0.0; 5], &ok, &ok, &mut tau).unwrap_err();
    assert_eq!(
        e,
        Error::WrongLength {
            field: "q".into(),
            expected: 6,
            got: 5
        }
    );
    let e = dynamics::rnea(&m, &mut d, &ok, &nan, &ok, &mut tau).unwrap_err();
    assert_eq!(field_of(&e), "qd[2]");
    assert!(e.to_string().contains("NaN"), "{e}");
    let e = dynamics::rnea(
        &m,
        &mut d,
        &ok,
        &ok,
        &[0.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0],
        &mut tau,
    )
    .unwrap_err();
    assert_eq!(field_of(&e), "qdd[1]");
    let e = dynamics::rnea(&m, &mut d, &ok, &ok, &ok, &mut [0.0; 7]).unwrap_err();
    assert_eq!(field_of(&e), "tau");
    let e = dynamics::rnea_with_gravity(
        &m,
        &mut d,
        &ok,
        &ok,
        &ok,
        &Vector3::new(0.0, f64::NAN, 0.0),
        &mut tau,
    )
    .unwrap_err();
    assert_eq!(field_of(&e), "gravity[1]");
    let e = dynamics::gravity_torques(&m, &mut d, &nan, &mut tau).unwrap_err();
    assert_eq!(field_of(&e), "q[2]");
    let e = dynamics::coriolis_torques(&m, &mut d, &ok, &[0.0; 3], &mut tau).unwrap_err();
    assert_eq!(field_of(&e), "qd");
    let e = dynamics::mass_matrix(&m, &mut d, &ok, &mut DMatrix::zeros(6, 5)).unwrap_err();
    assert_eq!(field_of(&e), "out");
    assert!(e.to_string().contains("6×5"), "{e}");
    let e = dynamics::mass_matrix(&m, &mut d, &nan, &mut DMatrix::zeros(6, 6)).unwrap_err();
    assert_eq!(field_of(&e), "q[2]");
    let e = dynamics::kinetic_energy(&m, &mut d, &ok, &nan).unwrap_err();
    assert_eq!(field_of(&e), "qd[2]");
    let e = dynamics::potential_energy(&m, &mut d, &[0.0; 7]).unwrap_err();
    assert_eq!(field_of(&e), "q");
    let e = dynamics::joint_power(&ok, &[0.0; 5], &mut tau).unwrap_err();
    assert_eq!(field_of(&e), "qd");
    let e = dynamics::joint_power(&nan, &ok, &mut tau).unwrap_err();
    assert_eq!(field_of(&e), "tau[2]");
    let e = dynamics::joint_power(&ok, &ok, &mut [0.0; 2]).unwrap_err();
    assert_eq!(field_of(&e), "out");

    // Data sized for another model is refused, not indexed out of bounds.
    let toy = toy_prismatic();
    let e =
        dynamics::rnea(&toy, &mut d, &[0.0; 4], &[0.0; 4], &[0.0; 4], &mut [0.0; 4]).unwrap_err();
    assert!(field_of(&e).starts_with("data"), "{e}");
    let e = dynamics::potential_energy(&toy, &mut d, &[0.0; 4]).unwrap_err();
    assert!(field_of(&e).starts_with("data"), "{e}");
}

#[test]
fn hot_functions_allocate_nothing() {
    let m = puma560();
    let mut d = Data::new(&m);
    let q = example1_start();
    let qd = [0.3, -0.2, 0.5, 1.0, -0.7, 0.4];
    let qdd = [1.0, 2.0, -1.0, 0.5, 0.2, -3.0];
    let mut tau = [0.0; 6];
    let mut mm = DMatrix::zeros(6, 6);
    let mut p = [0.0; 6];
    let before = allocations();
    let mut e = 0.0;
    for _ in 0..10 {
        dynamics::rnea(&m, &mut d, &q, &qd, &qdd, &mut tau).unwrap();
        dynamics::rnea_unchecked(&m, &mut d, &q, &qd, &qdd, &mut tau);
        dynamics::rnea_with_gravity_unchecked(
            &m,
            &mut d,
            &q,
            &qd,
            &qdd,
            &Vector3::zeros(),
            &mut tau,
        );
        dynamics::gravity_torques(&m, &mut d, &q, &mut tau).unwrap();
        dynamics::coriolis_torques(&m, &mut d, &q, &qd, &mut tau).unwrap();
        dynamics::mass_matrix(&m, &mut d, &q, &mut mm).unwrap();
        dynamics::joint_power(&tau, &qd, &mut p).unwrap();
        e += dynamics::kinetic_energy(&m, &mut d, &q, &qd).unwrap();
        e += dynamics::potential_energy(&m, &mut d, &q).unwrap();
    }
    assert_eq!(allocations(), before, "a dynamics function allocated");
    assert!(e.is_finite());
}

/// Rough timing of the hot inverse dynamics: the best of 200 batches of 5000 calls, so that
/// a loaded machine's preemptions do not count (run with
/// `cargo test --release -p pumaga-core --test dynamics -- --ignored --nocapture`).
#[test]
#[ignore]
fn rnea_timing() {
    let m = puma560();
    let mut d = Data::new(&m);
    let mut q = example1_start();
    let qd = [0.3, -0.2, 0.5, 1.0, -0.7, 0.4];
    let qdd = [1.0, 2.0, -1.0, 0.5, 0.2, -3.0];
    let mut tau = [0.0; 6];
    let n = 5000;
    let mut acc = 0.0;
    let mut best = f64::INFINITY;
    for _ in 0..200 {
        let start = std::time::Instant::now();
        for k in 0..n {
            q[0] = (k as f64) * 1e-6;
            dynamics::rnea_unchecked(&m, &mut d, std::hint::black_box(&q), &qd, &qdd, &mut tau);
            acc += tau[1];
        }
        best = best.min(start.elapsed().as_secs_f64() / n as f64);
    }
    println!("rnea_unchecked: {:.3} µs per call ({acc})", best * 1e6);
}
