//! Helpers shared by the trajectory and SQP integration tests.
#![allow(dead_code)]

use pumaga_core::dynamics;
use pumaga_core::Model;
use pumaga_ga::trajectory::CubicSequence;

/// Degrees to radians.
pub fn deg(v: [f64; 6]) -> Vec<f64> {
    v.iter().map(|x| x.to_radians()).collect()
}

/// Thesis Example 1's start C^i (Table 3.1).
pub fn ex1_start() -> Vec<f64> {
    deg([59.09, -145.38, 13.03, 1.13, 31.68, 0.0])
}

/// Thesis Example 1's goal C^f (Table 3.1).
pub fn ex1_goal() -> Vec<f64> {
    deg([-34.65, -169.14, 58.56, 0.0, 15.78, 0.0])
}

/// Peak |τ_i| / τ_max,i of the rest-to-rest cubic q0 → q1 of duration `t`, by full RNEA (with
/// gravity) on `n` equal intervals — independent of the split used by `min_time`.
pub fn peak_torque_ratio(model: &Model, q0: &[f64], q1: &[f64], t: f64, n: usize) -> f64 {
    let lim = model
        .joints
        .iter()
        .map(|j| j.limits.torque.unwrap())
        .collect::<Vec<_>>();
    let seq = CubicSequence::new(&[q0.to_vec(), q1.to_vec()], &[t]).unwrap();
    let mut d = dynamics::Data::new(model);
    let dof = model.dof();
    let (mut q, mut qd, mut qdd, mut tau) = (
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
    );
    let mut peak = 0.0f64;
    for k in 0..=n {
        seq.evaluate_step(0, k as f64 / n as f64, &mut q, &mut qd, &mut qdd);
        dynamics::rnea(model, &mut d, &q, &qd, &qdd, &mut tau).unwrap();
        for i in 0..dof {
            peak = peak.max(tau[i].abs() / lim[i]);
        }
    }
    peak
}
