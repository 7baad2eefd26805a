//! Forward kinematics of the built-in Puma 560 against DESIGN.md's check values, and point
//! and tool Jacobians against central finite differences.

use proptest::prelude::*;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::{Vector3, Vector6};
use pumaga_core::robots::puma560;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Example 1's start configuration (thesis Table 3.1), radians.
fn example1_start() -> [f64; 6] {
    [59.09, -145.38, 13.03, 1.13, 31.68, 0.0].map(|d| d * DEG)
}

fn assert_close(a: Vector3<f64>, b: [f64; 3], tol: f64) {
    for k in 0..3 {
        assert!((a[k] - b[k]).abs() < tol, "{a:?} vs {b:?}");
    }
}

#[test]
fn puma_fk_matches_design_check_values() {
    let m = puma560();
    m.validate().unwrap();
    let mut d = Data::new(&m);
    kinematics::forward(&m, &mut d, &[0.0; 6]).unwrap();
    assert_close(
        d.frames[4].translation.vector,
        [0.41148, 0.14909, 0.43180],
        1e-5,
    );
    assert_close(
        d.points[m.point_index("g4").unwrap()].coords,
        [0.41148, 0.14909, 0.69880],
        1e-5,
    );
    assert_close(
        kinematics::tool_point(&d).coords,
        [0.41148, 0.14909, 0.69880],
        1e-5,
    );

    kinematics::forward(&m, &mut d, &example1_start()).unwrap();
    assert_close(
        d.frames[4].translation.vector,
        [-0.46735, -0.49034, -0.06058],
        1e-5,
    );
    assert_close(
        d.points[m.point_index("g4").unwrap()].coords,
        [-0.60450, -0.71402, -0.11004],
        1e-5,
    );
    // λ4 is the wrist centre.
    assert_close(
        d.points[m.point_index("l4").unwrap()].coords,
        [-0.46735, -0.49034, -0.06058],
        1e-5,
    );
}

#[test]
fn forward_rejects_bad_input() {
    let m = puma560();
    let mut d = Data::new(&m);
    let e = kinematics::forward(&m, &mut d, &[0.0; 5]).unwrap_err();
    assert!(
        e.to_string().contains("`q` has 5 entries, expected 6"),
        "{e}"
    );
    let e = kinematics::forward(&m, &mut d, &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]).unwrap_err();
    assert!(e.to_string().contains("q[1]"), "{e}");
}

proptest! {
    #[test]
    fn point_jacobians_match_finite_differences(q in prop::array::uniform6(-3.0f64..3.0)) {
        let m = puma560();
        let mut d = Data::new(&m);
        let h = 1e-6;
        kinematics::forward(&m, &mut d, &q).unwrap();
        let mut jac = vec![Vector3::zeros(); 6];
        for p in 0..m.points.len() {
            kinematics::point_jacobian(&m, &d, p, &mut jac);
            for j in 0..6 {
                let mut qp = q; qp[j] += h;
                let mut qm = q; qm[j] -= h;
                let mut dp = Data::new(&m);
                let mut dm = Data::new(&m);
                kinematics::forward(&m, &mut dp, &qp).unwrap();
                kinematics::forward(&m, &mut dm, &qm).unwrap();
                let fd = (dp.points[p] - dm.points[p]) / (2.0 * h);
                prop_assert!((fd - jac[j]).norm() < 1e-7, "point {p} joint {j}: {fd:?} vs {:?}", jac[j]);
            }
        }
    }

    #[test]
    fn tool_jacobian_matches_finite_differences(q in prop::array::uniform6(-3.0f64..3.0)) {
        let m = puma560();
        let mut d = Data::new(&m);
        let h = 1e-6;
        kinematics::forward(&m, &mut d, &q).unwrap();
        let mut jac = vec![Vector6::zeros(); 6];
        kinematics::tool_jacobian(&m, &d, &mut jac);
        let r0 = *d.tool.rotation.matrix();
        for j in 0..6 {
            let mut qp = q; qp[j] += h;
            let mut qm = q; qm[j] -= h;
            let mut dp = Data::new(&m);
            let mut dm = Data::new(&m);
            kinematics::forward(&m, &mut dp, &qp).unwrap();
            kinematics::forward(&m, &mut dm, &qm).unwrap();
            let v = (dp.tool.translation.vector - dm.tool.translation.vector) / (2.0 * h);
            // Angular velocity from the skew part of Ṙ Rᵀ.
            let rdot = (dp.tool.rotation.matrix() - dm.tool.rotation.matrix()) / (2.0 * h);
            let w = rdot * r0.transpose();
            let w = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
            prop_assert!((v - jac[j].fixed_rows::<3>(0)).norm() < 1e-7);
            prop_assert!((w - jac[j].fixed_rows::<3>(3)).norm() < 1e-7);
        }
    }
}

proptest! {
    /// `Model::reach` bounds the distance from the base of every capsule, in any
    /// configuration within the limits, and is not loose by more than the capsule radius
    /// plus the arm's folding.
    #[test]
    fn reach_bounds_every_capsule(u in proptest::collection::vec(0.0f64..1.0, 6)) {
        let m = puma560();
        let q: Vec<f64> = m
            .joints
            .iter()
            .zip(&u)
            .map(|(j, s)| j.limits.min + s * (j.limits.max - j.limits.min))
            .collect();
        let mut d = Data::new(&m);
        kinematics::forward(&m, &mut d, &q).unwrap();
        let base = d.frames[0].translation.vector;
        let reach = m.reach();
        for s in &m.segments {
            for p in [s.a, s.b] {
                let r = (d.points[p].coords - base).norm() + s.radius;
                prop_assert!(r <= reach + 1e-9, "{r} > reach {reach}");
            }
        }
        prop_assert!(reach < 2.0, "{reach}");
    }
}
