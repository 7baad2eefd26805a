//! Inverse kinematics: the closed-form Puma IK (thesis eq. 2.19–2.29, re-derived for the
//! table's α3 = +90°) checked by FK round trips on every branch, and the damped-least-squares
//! numerical IK checked by FK on random reachable poses.

use proptest::prelude::*;
use pumaga_core::ik::{
    puma_ik, puma_ik_branches, rotation_log, solve_point, solve_pose, IkScratch, NumIkOptions,
    PumaIk,
};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::{Point3, Rotation3, Translation3, Vector3};
use pumaga_core::robots::puma560;
use pumaga_core::{Error, Joint, JointKind, JointLimits, Link, Mdh, Model, Pose};
use std::f64::consts::{PI, TAU};

const DEG: f64 = PI / 180.0;

/// Example 1's start configuration (thesis Table 3.1), radians.
fn example1_start() -> [f64; 6] {
    [59.09, -145.38, 13.03, 1.13, 31.68, 0.0].map(|d| d * DEG)
}

fn fk(m: &Model, q: &[f64]) -> Pose {
    let mut d = Data::new(m);
    kinematics::forward(m, &mut d, q).unwrap();
    d.tool
}

/// Position error (m) plus Frobenius norm of the rotation difference.
fn pose_error(a: &Pose, b: &Pose) -> f64 {
    (a.translation.vector - b.translation.vector).norm()
        + (a.rotation.matrix() - b.rotation.matrix()).norm()
}

/// Largest joint difference modulo 2π.
fn angle_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            let d = (x - y).rem_euclid(TAU);
            d.min(TAU - d)
        })
        .fold(0.0, f64::max)
}

fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// A configuration inside the limits of `m` from unit-interval samples.
fn in_limits(m: &Model, u: [f64; 6]) -> [f64; 6] {
    let mut q = [0.0; 6];
    for i in 0..6 {
        let l = &m.joints[i].limits;
        q[i] = l.min + u[i] * (l.max - l.min);
    }
    q
}

/// The Puma with every joint limited to [−2π, 2π] (all eight branches then lie within).
fn wide_puma() -> Model {
    let mut m = puma560();
    for j in &mut m.joints {
        j.limits.min = -TAU;
        j.limits.max = TAU;
    }
    m
}

/// A Puma-like model built from MDH rows with a chosen α3 sign, a base height d1, a flange
/// offset d6, joint offsets θ, a rotated and shifted base and a rotated tool.
fn general_puma(sigma: f64) -> Model {
    let base = puma560();
    let rows = [
        (0.0, 0.0, 0.3, 0.1),
        (-90.0, 0.0, 0.0, -0.5),
        (0.0, 0.45, 0.12, 0.2),
        (sigma * 90.0, -0.03, 0.40, 0.0),
        (-sigma * 90.0, 0.0, 0.0, 0.3),
        (sigma * 90.0, 0.0, 0.07, -0.4),
    ];
    let mut m = base.clone();
    m.joints = rows
        .iter()
        .enumerate()
        .map(|(i, &(alpha, a, d, theta))| {
            Joint::from_mdh(
                format!("j{}", i + 1),
                JointKind::Revolute,
                Mdh {
                    alpha: alpha * DEG,
                    a,
                    d,
                    theta,
                },
                base.joints[i].limits,
            )
        })
        .collect();
    m.base = Pose::from_parts(
        Translation3::new(0.2, -0.1, 0.5),
        Rotation3::from_euler_angles(0.1, -0.2, 0.7),
    );
    m.tool = Pose::from_parts(
        Translation3::new(0.01, -0.02, 0.15),
        Rotation3::from_euler_angles(0.3, 0.2, -0.1),
    );
    m.validate().unwrap();
    m
}

/// Every branch (in limits or not) reproduces the target; the returned solutions are the
/// in-limit branches, within limits, sorted by distance to `q_ref`, and contain `q`.
fn check_round_trip(
    m: &Model,
    q: &[f64; 6],
    q_ref: &[f64; 6],
) -> std::result::Result<(), TestCaseError> {
    let target = fk(m, q);
    let all = puma_ik_branches(m, &target, q_ref).unwrap();
    for (k, b) in all.branches.iter().enumerate() {
        prop_assert_eq!(b.index as usize, k);
        prop_assert!(b.q.iter().all(|v| v.is_finite()));
        let e = pose_error(&fk(m, &b.q), &target);
        prop_assert!(e < 1e-9, "branch {} {:?}: pose error {:e}", k, b.q, e);
        prop_assert_eq!(b.within_limits, m.within_limits(&b.q));
    }
    let sols = puma_ik(m, &target, q_ref).unwrap();
    prop_assert_eq!(sols.len(), all.valid().count());
    for (s, &k) in sols.iter().zip(sols.branch_indices()) {
        prop_assert!(m.within_limits(s), "{:?} outside limits", s);
        prop_assert_eq!(s, &all.branches[k as usize].q);
        prop_assert!(pose_error(&fk(m, s), &target) < 1e-9);
    }
    for w in sols.windows(2) {
        prop_assert!(sq_dist(&w[0], q_ref) <= sq_dist(&w[1], q_ref));
    }
    let nearest = sols
        .iter()
        .map(|s| angle_distance(s, q))
        .fold(f64::INFINITY, f64::min);
    prop_assert!(
        nearest < 1e-6,
        "original {:?} not among {:?}",
        q,
        sols.as_slice()
    );
    Ok(())
}

#[test]
fn design_check_values_round_trip() {
    let m = puma560();
    let ik = PumaIk::new(&m).unwrap();
    for (q, wc, g4) in [
        (
            [0.0; 6],
            [0.41148, 0.14909, 0.43180],
            [0.41148, 0.14909, 0.69880],
        ),
        (
            example1_start(),
            [-0.46735, -0.49034, -0.06058],
            [-0.60450, -0.71402, -0.11004],
        ),
    ] {
        let target = fk(&m, &q);
        let c = ik.wrist_centre(&target);
        assert!((c.coords - Vector3::from(wc)).norm() < 1e-5, "{c:?}");
        assert!((target.translation.vector - Vector3::from(g4)).norm() < 1e-5);
        check_round_trip(&m, &q, &q).unwrap();
        // With q_ref = q the nearest solution is q itself.
        let sols = ik.solve(&target, &q).unwrap();
        assert!(
            sq_dist(sols.best(), &q) < 1e-18,
            "{:?} vs {q:?}",
            sols.best()
        );
    }
}

#[test]
fn general_puma_like_models_round_trip_both_alpha_signs() {
    // σ = +1 is Table A.1's sign; σ = −1 is Craig's (eq. 2.19–2.29 as printed).
    for sigma in [1.0, -1.0] {
        let m = general_puma(sigma);
        let ik = PumaIk::new(&m).unwrap();
        let mut hits = 0;
        for k in 0..40 {
            let u =
                [0.13, 0.71, 0.37, 0.52, 0.91, 0.27].map(|x: f64| (x + 0.173 * k as f64).fract());
            let q = in_limits(&m, u);
            if q[4].sin().abs() < 1e-3 {
                continue;
            }
            check_round_trip(&m, &q, &[0.0; 6]).unwrap();
            hits += ik.solve(&fk(&m, &q), &q).unwrap().len();
        }
        assert!(hits > 40);
    }
}

#[test]
fn eight_distinct_branches_with_wide_limits() {
    let m = wide_puma();
    let q = [0.4, -0.8, 0.6, 0.9, 0.7, -1.1];
    let target = fk(&m, &q);
    let sols = puma_ik(&m, &target, &q).unwrap();
    assert_eq!(sols.len(), 8);
    let mut idx: Vec<u8> = sols.branch_indices().to_vec();
    idx.sort();
    assert_eq!(idx, (0..8).collect::<Vec<u8>>());
    for i in 0..8 {
        assert!(pose_error(&fk(&m, &sols[i]), &target) < 1e-9);
        for j in 0..i {
            assert!(
                angle_distance(&sols[i], &sols[j]) > 1e-3,
                "{:?} and {:?} coincide",
                sols[i],
                sols[j]
            );
        }
    }
    assert!(sq_dist(sols.best(), &q) < 1e-18);
}

#[test]
fn unreachable_poses_are_reported() {
    let m = puma560();
    let mut far = fk(&m, &[0.0; 6]);
    far.translation.vector = Vector3::new(3.0, 0.0, 0.0);
    let e = puma_ik(&m, &far, &[0.0; 6]).unwrap_err();
    assert!(
        matches!(&e, Error::Unreachable { reason } if reason.contains("reaches")),
        "{e}"
    );
    // Wrist centre on the joint-1 axis: closer to it than the shoulder offset d3.
    let mut near = Pose::identity();
    near.translation.vector = Vector3::new(0.0, 0.0, 0.5 + 0.267);
    let e = puma_ik(&m, &near, &[0.0; 6]).unwrap_err();
    assert!(
        matches!(&e, Error::Unreachable { reason } if reason.contains("d3")),
        "{e}"
    );
}

#[test]
fn shoulder_singularity_takes_q1_from_q_ref() {
    // With d3 = 0 the wrist centre can lie on the joint-1 axis: q1 is then free.
    let mut m = puma560();
    let j = &m.joints[2];
    let mut row = j.mdh.unwrap();
    row.d = 0.0;
    m.joints[2] = Joint::from_mdh(j.name.clone(), j.kind, row, j.limits);
    let (a2, a3, d4): (f64, f64, f64) = (0.4318, -0.02032, 0.4318);
    // q3 = 0: X = (a2 + a3) c2 + d4 s2 = 0.
    let q = [0.2, (-(a2 + a3) / d4).atan(), 0.0, 0.3, 0.5, -0.4];
    let target = fk(&m, &q);
    let ik = PumaIk::new(&m).unwrap();
    let wc = ik.wrist_centre(&target);
    assert!(wc.x.hypot(wc.y) < 1e-12, "{wc:?}");
    let q_ref = [0.7, -0.8, 0.1, 0.0, 0.4, 0.0];
    let all = ik.branches(&target, &q_ref).unwrap();
    assert!(all.shoulder_singular);
    for b in &all.branches {
        assert!(b.q.iter().all(|x| x.is_finite()), "{:?}", b.q);
        assert!(pose_error(&fk(&m, &b.q), &target) < 1e-9);
    }
    let sols = ik.solve(&target, &q_ref).unwrap();
    assert!(sols.iter().any(|s| (s[0] - q_ref[0]).abs() < 1e-12));
}

#[test]
fn no_branch_within_limits_is_reported() {
    let mut m = puma560();
    m.joints[0].limits = JointLimits::position(-0.1, 0.1);
    let target = fk(&m, &[1.0, -0.5, 0.3, 0.2, 0.4, 0.1]);
    let e = puma_ik(&m, &target, &[0.0; 6]).unwrap_err();
    assert!(matches!(e, Error::OutsideLimits { .. }), "{e}");
    let all = puma_ik_branches(&m, &target, &[0.0; 6]).unwrap();
    assert_eq!(all.valid().count(), 0);
    for b in &all.branches {
        assert!(pose_error(&fk(&m, &b.q), &target) < 1e-9);
    }
}

#[test]
fn joint6_wraps_into_its_266_degree_range_towards_q_ref() {
    let m = puma560();
    let q = [0.3, -0.7, 0.5, 0.4, 0.6, 2.0];
    let target = fk(&m, &q);
    // q6 − 2π = −4.28 rad lies within ±266° (±4.64 rad): with q_ref there it is chosen.
    let q_ref = [0.3, -0.7, 0.5, 0.4, 0.6, -4.0];
    let sols = puma_ik(&m, &target, &q_ref).unwrap();
    assert!(
        (sols.best()[5] - (2.0 - TAU)).abs() < 1e-9,
        "{:?}",
        sols.best()
    );
    let sols = puma_ik(&m, &target, &q).unwrap();
    assert!((sols.best()[5] - 2.0).abs() < 1e-9);
}

#[test]
fn bad_inputs_are_rejected() {
    let m = puma560();
    let target = fk(&m, &[0.0; 6]);
    assert!(matches!(
        puma_ik(&m, &target, &[0.0; 5]),
        Err(Error::WrongLength { .. })
    ));
    assert!(matches!(
        puma_ik(&m, &target, &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]),
        Err(Error::InvalidInput { .. })
    ));
    let mut bad = target;
    bad.translation.vector.x = f64::INFINITY;
    assert!(matches!(
        puma_ik(&m, &bad, &[0.0; 6]),
        Err(Error::InvalidInput { .. })
    ));
}

#[test]
fn non_puma_models_are_rejected() {
    let expect = |m: &Model, needle: &str| {
        let e = PumaIk::new(m).unwrap_err();
        assert!(
            matches!(e, Error::InvalidInput { .. }) && e.to_string().contains(needle),
            "{e} (wanted {needle})"
        );
        let target = Pose::identity();
        assert!(puma_ik(m, &target, &[0.0; 6]).is_err());
    };
    let p = puma560();
    let rebuild = |i: usize, f: &dyn Fn(&mut Mdh)| {
        let mut m = p.clone();
        let j = &m.joints[i];
        let mut row = j.mdh.unwrap();
        f(&mut row);
        m.joints[i] = Joint::from_mdh(j.name.clone(), j.kind, row, j.limits);
        m
    };
    expect(
        &rebuild(3, &|r| r.alpha = 0.0),
        "joints[3] (joint4).mdh.alpha",
    );
    expect(
        &rebuild(5, &|r| r.alpha = -r.alpha),
        "joints[5] (joint6).mdh.alpha",
    );
    expect(&rebuild(4, &|r| r.a = 0.05), "joints[4] (joint5).mdh.a");
    expect(&rebuild(1, &|r| r.d = 0.05), "joints[1] (joint2).mdh.d");
    expect(&rebuild(2, &|r| r.a = 0.0), "joints[2] (joint3).mdh.a");
    let mut m = p.clone();
    m.joints[2].mdh = None;
    expect(&m, "joints[2] (joint3).mdh");
    let mut m = p.clone();
    m.joints[1].kind = JointKind::Prismatic;
    expect(&m, "joints[1] (joint2).kind");
    let mut m = p.clone();
    m.joints[0].origin.translation.vector.x = 0.1;
    expect(&m, "joints[0] (joint1).origin");
    let mut m = p.clone();
    m.joints.pop();
    m.links.pop();
    expect(&m, "joints");
}

#[test]
fn rotation_log_inverts_exp_up_to_pi() {
    let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
    for angle in [0.0, 1e-9, 1e-5, 0.3, 2.0, PI - 1e-3, PI - 1e-6, PI] {
        let r = Rotation3::new(axis * angle);
        let w = rotation_log(r.matrix());
        let back = Rotation3::new(w);
        assert!(
            (back.matrix() - r.matrix()).norm() < 1e-9,
            "angle {angle}: {w:?}"
        );
        assert!((w.norm() - angle).abs() < 1e-9, "angle {angle}: {w:?}");
    }
}

/// Puma with an extra seventh revolute joint after the wrist (a redundant arm). Its axis is
/// offset by a = 0.1 m so that it does not pass through the wrist centre (four wrist axes
/// through one point would add no dof).
fn seven_dof() -> Model {
    let mut m = puma560();
    let mut j = Joint::from_mdh(
        "joint7",
        JointKind::Revolute,
        Mdh {
            alpha: -90.0 * DEG,
            a: 0.1,
            d: 0.08,
            theta: 0.0,
        },
        JointLimits::position(-3.0, 3.0),
    );
    j.limits.torque = Some(10.0);
    m.joints.push(j);
    m.links.push(Link::massless());
    m.validate().unwrap();
    m
}

/// The closed-form branch index (shoulder, elbow, wrist bits) of a Puma configuration.
fn branch_of(m: &Model, q: &[f64]) -> u8 {
    let all = puma_ik_branches(&wide_puma(), &fk(m, q), q).unwrap();
    all.branches
        .iter()
        .min_by(|a, b| angle_distance(&a.q, q).total_cmp(&angle_distance(&b.q, q)))
        .unwrap()
        .index
}

fn unit6() -> impl Strategy<Value = [f64; 6]> {
    prop::array::uniform6(0.0f64..1.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn every_branch_round_trips(u in unit6(), v in unit6()) {
        let m = puma560();
        let q = in_limits(&m, u);
        let q_ref = in_limits(&m, v);
        // The original is recovered to 1e-6 away from the wrist singularity; at it θ4 is
        // free (tested separately).
        prop_assume!(q[4].sin().abs() > 1e-4);
        check_round_trip(&m, &q, &q_ref)?;
    }

    #[test]
    fn wide_limits_give_eight_branches(u in unit6()) {
        let m = wide_puma();
        let q = in_limits(&puma560(), u);
        prop_assume!(q[4].sin().abs() > 1e-4);
        let sols = puma_ik(&m, &fk(&m, &q), &q).unwrap();
        prop_assert_eq!(sols.len(), 8);
        check_round_trip(&m, &q, &q)?;
    }

    #[test]
    fn wrist_singularity_gives_finite_solutions(u in unit6(), v in unit6()) {
        let m = puma560();
        let mut q = in_limits(&m, u);
        q[4] = 0.0;
        let q_ref = in_limits(&m, v);
        let target = fk(&m, &q);
        let all = puma_ik_branches(&m, &target, &q_ref).unwrap();
        prop_assert!(all.wrist_singular);
        for b in &all.branches {
            prop_assert!(b.q.iter().all(|x| x.is_finite()), "{:?}", b.q);
            prop_assert!(pose_error(&fk(&m, &b.q), &target) < 1e-9);
        }
        let sols = puma_ik(&m, &target, &q_ref).unwrap();
        // The free joint 4 takes q_ref[3] in the non-flipped branches of the singular arm
        // configurations (the original shoulder/elbow branch at least).
        prop_assert!(all.branches.iter().filter(|b| b.wrist_singular).count() >= 2);
        for b in &all.branches {
            if b.wrist_singular && b.index & 1 == 0 {
                prop_assert!((b.q[3] - q_ref[3]).abs() < 1e-12, "{:?} vs {:?}", b.q, q_ref);
            }
        }
        for s in sols.iter() {
            prop_assert!(s.iter().all(|x| x.is_finite()));
        }
    }

    #[test]
    fn numerical_point_ik_converges_from_perturbed_start(u in unit6(), du in prop::array::uniform6(-0.3f64..0.3)) {
        let m = puma560();
        let q = in_limits(&m, u.map(|x| 0.05 + 0.9 * x));
        let target = Point3::from(fk(&m, &q).translation.vector);
        let start: Vec<f64> = q.iter().zip(du).map(|(a, d)| a + d).collect();
        let mut ws = IkScratch::new(&m);
        let sol = solve_point(&m, &mut ws, &target, &start, &NumIkOptions::default()).unwrap().to_vec();
        prop_assert!(m.within_limits(&sol));
        prop_assert!((fk(&m, &sol).translation.vector - target.coords).norm() < 1e-9);
    }
}

/// Fixed draws: `dof` unit values and perturbations in ±`du` per case.
fn draws(seed: u64, n: usize, dof: usize, du: f64) -> Vec<(Vec<f64>, Vec<f64>)> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let u = (0..dof).map(|_| rng.random_range(0.0..1.0)).collect();
            let d = (0..dof).map(|_| rng.random_range(-du..du)).collect();
            (u, d)
        })
        .collect()
}

/// Pose IK from `start` toward the pose of `q`: `None` when it converges to a solution within
/// the limits and 1e-9 of the pose, else the solver's outcome.
fn local_pose_ik_failure(
    m: &Model,
    ws: &mut IkScratch,
    q: &[f64],
    start: &[f64],
) -> Option<String> {
    let target = fk(m, q);
    match solve_pose(m, ws, &target, start, &NumIkOptions::default()) {
        Ok(sol) if m.within_limits(sol) && pose_error(&fk(m, sol), &target) < 1e-9 => None,
        Ok(sol) => Some(format!("bad solution {sol:?}")),
        Err(e) => Some(e.to_string()),
    }
}

/// Runs the pose IK on every (configuration, start) case; asserts that every failure is
/// reported as stuck, and at most `allowed` of them.
fn assert_rare_stuck_failures(
    m: &Model,
    cases: impl IntoIterator<Item = (Vec<f64>, Vec<f64>)>,
    allowed: usize,
) -> usize {
    let mut ws = IkScratch::new(m);
    let (mut tried, mut failed) = (0, Vec::new());
    for (q, start) in cases {
        tried += 1;
        if let Some(why) = local_pose_ik_failure(m, &mut ws, &q, &start) {
            assert!(why.contains("stuck"), "{why}");
            failed.push((q, start));
        }
    }
    assert!(
        failed.len() <= allowed,
        "{} of {tried} failed: {failed:?}",
        failed.len()
    );
    tried
}

/// A local solver converges within the basin of its start. From starts up to 0.2 rad per
/// joint away from a solution and in its closed-form branch (shoulder, elbow, wrist sign:
/// only a proxy of the basin), the Puma's pose IK converges in all but about 2 in 10⁴ cases
/// (the rest end at a local minimum on a joint limit, documented at `solve_pose`): fixed
/// draws (2 of 9150 fail), at most 5 failures allowed, each reported as stuck.
#[test]
fn numerical_pose_ik_converges_from_perturbed_starts() {
    let m = puma560();
    let cases = draws(1, 10_000, 6, 0.2).into_iter().filter_map(|(u, du)| {
        let q = in_limits(&m, std::array::from_fn(|i| 0.05 + 0.9 * u[i]));
        let start: Vec<f64> = q.iter().zip(&du).map(|(a, d)| a + d).collect();
        (branch_of(&m, &q) == branch_of(&m, &start)).then(|| (q.to_vec(), start))
    });
    let tried = assert_rare_stuck_failures(&m, cases, 5);
    assert!(tried > 8_000, "{tried}");
}

/// The same for a 7-joint arm (no closed form: starts 0.2 rad per joint away, the seventh
/// joint 0.1 rad): 1 of 10⁴ fixed draws fails, at most 5 allowed.
#[test]
fn numerical_ik_works_for_seven_joints() {
    let m = seven_dof();
    let cases = draws(2, 10_000, 7, 0.2).into_iter().map(|(u, du)| {
        let q6 = in_limits(&m, std::array::from_fn(|i| 0.05 + 0.9 * u[i]));
        let q: Vec<f64> = q6
            .iter()
            .copied()
            .chain([-3.0 + 6.0 * (0.1 + 0.8 * u[6])])
            .collect();
        let start = q
            .iter()
            .zip(du[..6].iter().chain(&[0.1]))
            .map(|(a, d)| a + d)
            .collect();
        (q, start)
    });
    assert_eq!(assert_rare_stuck_failures(&m, cases, 5), 10_000);
}

#[test]
fn numerical_ik_reports_no_convergence_for_unreachable_targets() {
    let m = puma560();
    let mut ws = IkScratch::new(&m);
    let opts = NumIkOptions::default();
    let mut far = fk(&m, &[0.0; 6]);
    far.translation.vector = Vector3::new(3.0, 0.0, 0.0);
    let e = solve_pose(&m, &mut ws, &far, &[0.0; 6], &opts).unwrap_err();
    assert!(matches!(e, Error::NoConvergence { .. }), "{e}");
    let e = solve_point(&m, &mut ws, &Point3::new(3.0, 0.0, 0.0), &[0.0; 6], &opts).unwrap_err();
    assert!(matches!(e, Error::NoConvergence { .. }), "{e}");
    // The arm still gets as close as it can: the largest distance of the tool point from the
    // shoulder is |wrist centre|max + 0.267 m = √(d3² + (a2 + √(a3² + d4²))²) + 0.267 m.
    let reach = (0.14909f64.powi(2)
        + (0.4318 + (0.02032f64.powi(2) + 0.4318f64.powi(2)).sqrt()).powi(2))
    .sqrt()
        + 0.267;
    let gap = ws.residual() - (3.0 - reach);
    assert!(
        (-1e-9..1e-3).contains(&gap),
        "residual {} reach {reach}",
        ws.residual()
    );
    // Scratch of another robot is refused.
    let mut small = IkScratch::new(&seven_dof());
    assert!(matches!(
        solve_pose(&m, &mut small, &far, &[0.0; 6], &opts),
        Err(Error::WrongLength { .. })
    ));
}

/// Counts heap allocations made by the current thread (the tests run in parallel threads).
struct CountingAlloc;

thread_local! {
    static ALLOCS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

unsafe impl std::alloc::GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

#[test]
fn solvers_do_not_allocate() {
    let m = puma560();
    let ik = PumaIk::new(&m).unwrap();
    let q = [0.3, -0.7, 0.5, 0.4, 0.6, 2.0];
    let target = fk(&m, &q);
    let point = Point3::from(target.translation.vector);
    let start = [0.35, -0.65, 0.45, 0.5, 0.55, 2.1];
    let mut ws = IkScratch::new(&m);
    let opts = NumIkOptions::default();
    let before = allocations();
    let sols = ik.solve(&target, &q).unwrap();
    let all = ik.branches(&target, &q).unwrap();
    let sols2 = puma_ik(&m, &target, &q).unwrap();
    let n_pose = solve_pose(&m, &mut ws, &target, &start, &opts).unwrap()[0];
    let n_point = solve_point(&m, &mut ws, &point, &start, &opts).unwrap()[0];
    let after = allocations();
    assert_eq!(after - before, 0, "the IK solvers allocated");
    // The counter does see allocations.
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > after && v.len() == 16);
    assert_eq!(sols, sols2);
    assert!(all.valid().count() == sols.len() && n_pose.is_finite() && n_point.is_finite());
}
