//! Sampled trajectories: t, q, q̇, q̈, τ and joint power on a time grid, for
//! `trajectory.csv`, plots and peak-torque metrics.

use crate::timing::ClampedSpline;
use pumaga_core::dynamics;
use pumaga_core::{Error, Model, Result};
use std::io::Write;
use std::path::Path;

/// A trajectory sampled on a time grid (one row per sample, one column per joint).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Samples {
    pub t: Vec<f64>,
    pub q: Vec<Vec<f64>>,
    pub qd: Vec<Vec<f64>>,
    pub qdd: Vec<Vec<f64>>,
    /// Joint torques from the RNEA (empty without a model).
    pub tau: Vec<Vec<f64>>,
    /// Joint power τ_i q̇_i (empty without a model).
    pub power: Vec<Vec<f64>>,
}

impl Samples {
    /// Samples `spline` every `dt` seconds (and at its end), with torques and powers from the
    /// RNEA when a model is given.
    pub fn from_spline(spline: &ClampedSpline, model: Option<&Model>, dt: f64) -> Result<Samples> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid("dt", dt, "must be a positive finite number"));
        }
        let n = spline.dof();
        let duration = spline.duration();
        let count = ((duration / dt).ceil() as usize).max(1);
        let mut s = Samples::default();
        let mut dd = model.map(dynamics::Data::new);
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut tau = vec![0.0; n];
        for k in 0..=count {
            let t = (k as f64 * dt).min(duration);
            spline.evaluate_qva(t, &mut q, &mut qd, &mut qdd);
            s.t.push(t);
            s.q.push(q.clone());
            s.qd.push(qd.clone());
            s.qdd.push(qdd.clone());
            if let (Some(m), Some(d)) = (model, dd.as_mut()) {
                dynamics::rnea(m, d, &q, &qd, &qdd, &mut tau)?;
                s.power.push(tau.iter().zip(&qd).map(|(a, b)| a * b).collect());
                s.tau.push(tau.clone());
            }
        }
        Ok(s)
    }

    /// Peak |τ_i| / limit_i per joint, when torques were sampled.
    pub fn peak_torque_ratio(&self, torque_limits: &[f64]) -> Option<Vec<f64>> {
        if self.tau.is_empty() {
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

    /// Writes `t, q1.., qd1.., qdd1.., tau1.., power1..` as CSV (SI units, radians).
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let io = |e: std::io::Error| Error::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let n = self.q.first().map_or(0, Vec::len);
        let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
        let mut header = vec!["t".to_string()];
        for name in ["q", "qd", "qdd", "tau", "power"] {
            if (name == "tau" || name == "power") && self.tau.is_empty() {
                continue;
            }
            header.extend((1..=n).map(|i| format!("{name}{i}")));
        }
        writeln!(f, "{}", header.join(",")).map_err(io)?;
        for k in 0..self.t.len() {
            let mut row = vec![format!("{:.9}", self.t[k])];
            let mut cols: Vec<&Vec<f64>> = vec![&self.q[k], &self.qd[k], &self.qdd[k]];
            if !self.tau.is_empty() {
                cols.push(&self.tau[k]);
                cols.push(&self.power[k]);
            }
            for c in cols {
                row.extend(c.iter().map(|v| format!("{v:.9e}")));
            }
            writeln!(f, "{}", row.join(",")).map_err(io)?;
        }
        f.flush().map_err(io)
    }
}
