//! Sampled trajectories: t, q, q̇, q̈, τ and joint power on a time grid, for
//! `trajectory.csv`, plots and peak-torque metrics.

use crate::timing::ClampedSpline;
use pumaga_core::dynamics;
use pumaga_core::{Error, Model, Result};
use std::io::Write;
use std::path::Path;

/// Time samples of a timed trajectory: `q[k][i]` etc. is joint `i` at time `t[k]` (SI units:
/// rad, rad/s, rad/s², N·m, W; metres for prismatic joints). Planners fill it from their
/// spline ([`Samples::from_spline`]) or TOPP profile.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Samples {
    pub t: Vec<f64>,
    pub q: Vec<Vec<f64>>,
    pub qd: Vec<Vec<f64>>,
    pub qdd: Vec<Vec<f64>>,
    /// Joint torques (inverse dynamics, eq. 2.30–2.38).
    pub tau: Vec<Vec<f64>>,
    /// Joint powers P_i = τ_i q̇_i.
    pub power: Vec<Vec<f64>>,
}

impl Samples {
    /// Samples a spline at `n ≥ 2` equally spaced times over `[0, duration]`, torques by RNEA
    /// with the model's gravity and powers τ_i q̇_i.
    pub fn from_spline(model: &Model, spline: &ClampedSpline, n: usize) -> Result<Samples> {
        if n < 2 {
            return Err(Error::invalid("n", n, "need at least 2 samples"));
        }
        let dof = spline.dof();
        if dof != model.dof() {
            return Err(Error::WrongLength {
                field: "spline dof".into(),
                expected: model.dof(),
                got: dof,
            });
        }
        let mut data = dynamics::Data::new(model);
        let mut s = Samples::default();
        let (mut q, mut qd, mut qdd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        let (mut tau, mut p) = (vec![0.0; dof], vec![0.0; dof]);
        let dur = spline.duration();
        for k in 0..n {
            let t = dur * k as f64 / (n - 1) as f64;
            spline.evaluate_qva(t, &mut q, &mut qd, &mut qdd);
            dynamics::rnea(model, &mut data, &q, &qd, &qdd, &mut tau)?;
            dynamics::joint_power(&tau, &qd, &mut p)?;
            s.t.push(t);
            s.q.push(q.clone());
            s.qd.push(qd.clone());
            s.qdd.push(qdd.clone());
            s.tau.push(tau.clone());
            s.power.push(p.clone());
        }
        Ok(s)
    }

    /// Samples any timed motion at `n ≥ 2` equally spaced times over `[0, duration]`:
    /// `state(t, q, q̇, q̈)` writes the joint state at `t`; torques by RNEA with the model's
    /// gravity and powers τ_i q̇_i (e.g. a TOPP trajectory, [`crate::timing::ToppTiming`]).
    pub fn from_fn<F>(model: &Model, duration: f64, n: usize, mut state: F) -> Result<Samples>
    where
        F: FnMut(f64, &mut [f64], &mut [f64], &mut [f64]),
    {
        if n < 2 {
            return Err(Error::invalid("n", n, "need at least 2 samples"));
        }
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(Error::invalid(
                "duration",
                duration,
                "must be finite and >= 0",
            ));
        }
        let dof = model.dof();
        let mut data = dynamics::Data::new(model);
        let mut s = Samples::default();
        let (mut q, mut qd, mut qdd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        let (mut tau, mut p) = (vec![0.0; dof], vec![0.0; dof]);
        for k in 0..n {
            let t = duration * k as f64 / (n - 1) as f64;
            state(t, &mut q, &mut qd, &mut qdd);
            dynamics::rnea(model, &mut data, &q, &qd, &qdd, &mut tau)?;
            dynamics::joint_power(&tau, &qd, &mut p)?;
            s.t.push(t);
            s.q.push(q.clone());
            s.qd.push(qd.clone());
            s.qdd.push(qdd.clone());
            s.tau.push(tau.clone());
            s.power.push(p.clone());
        }
        Ok(s)
    }

    /// Checks that there are at least 2 samples, that every series has one row per time and
    /// the same number of joints in every row, and that all values are finite. Returns the
    /// number of joints.
    pub fn validate(&self) -> Result<usize> {
        let n = self.t.len();
        if n < 2 {
            return Err(Error::invalid("samples.t", n, "need at least 2 samples"));
        }
        if let Some((k, t)) = self.t.iter().enumerate().find(|(_, t)| !t.is_finite()) {
            return Err(Error::invalid(
                format!("samples.t[{k}]"),
                t,
                "must be finite",
            ));
        }
        if self.t.windows(2).any(|w| w[1] < w[0]) {
            return Err(Error::invalid("samples.t", "", "times must not decrease"));
        }
        let dof = self.q.first().map_or(0, Vec::len);
        if dof == 0 {
            return Err(Error::invalid("samples.q", "", "need at least one joint"));
        }
        for (name, rows) in self.series() {
            if rows.len() != n {
                return Err(Error::WrongLength {
                    field: format!("samples.{name}"),
                    expected: n,
                    got: rows.len(),
                });
            }
            for (k, r) in rows.iter().enumerate() {
                pumaga_core::error::check_vector(&format!("samples.{name}[{k}]"), r, dof)?;
            }
        }
        Ok(dof)
    }

    fn series(&self) -> [(&'static str, &Vec<Vec<f64>>); 5] {
        [
            ("q", &self.q),
            ("qd", &self.qd),
            ("qdd", &self.qdd),
            ("tau", &self.tau),
            ("power", &self.power),
        ]
    }

    /// Peak |τ_i| / limit_i per joint, when torques were sampled.
    pub fn peak_torque_ratio(&self, torque_limits: &[f64]) -> Option<Vec<f64>> {
        if self.tau.is_empty() || torque_limits.len() != self.q.first().map_or(0, Vec::len) {
            return None;
        }
        Some(
            torque_limits
                .iter()
                .enumerate()
                .map(|(i, lim)| self.tau.iter().map(|row| row[i].abs()).fold(0.0, f64::max) / lim)
                .collect(),
        )
    }

    /// Writes `t, q1.., qd1.., qdd1.., tau1.., power1..` as CSV (SI units, radians),
    /// atomically ([`pumaga_core::fsio::write_atomic`]).
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        self.validate()?;
        let n = self.q.first().map_or(0, Vec::len);
        pumaga_core::fsio::write_atomic(path, |f| {
            let mut header = vec!["t".to_string()];
            for name in ["q", "qd", "qdd", "tau", "power"] {
                header.extend((1..=n).map(|i| format!("{name}{i}")));
            }
            writeln!(f, "{}", header.join(","))?;
            for k in 0..self.t.len() {
                let mut row = vec![format!("{:.9}", self.t[k])];
                for c in [
                    &self.q[k],
                    &self.qd[k],
                    &self.qdd[k],
                    &self.tau[k],
                    &self.power[k],
                ] {
                    row.extend(c.iter().map(|v| format!("{v:.9e}")));
                }
                writeln!(f, "{}", row.join(","))?;
            }
            Ok(())
        })
    }
}
