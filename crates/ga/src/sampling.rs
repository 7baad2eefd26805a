//! Timed results as functions of time ([`Motion`]) and their samples: t, q, q̇, q̈, τ and
//! joint power at chosen times, for `trajectory.csv`, `trajectory.yaml` (the fields of ROS
//! `trajectory_msgs/JointTrajectory`), plots and peak-torque metrics.

use crate::result::Interpolation;
use crate::timing::{ClampedSpline, SplineEnds, ToppTiming};
use crate::trajectory::CubicSequence;
use crate::PlanResult;
use pumaga_core::dynamics;
use pumaga_core::{Error, Model, Result};
use std::io::Write;
use std::path::Path;

/// Most samples one call evaluates (guards against a tiny time step).
pub const MAX_SAMPLES: usize = 10_000_000;

/// A timed result as a function of time: its knots re-splined with its end conditions
/// (§3.4), its TOPP profile replayed along that spline, or its rest-to-rest cubics (§4.1.1).
/// The joint state at any time of `[0, duration]`.
#[derive(Debug, Clone)]
pub enum Motion {
    /// The clamped cubic spline through the knots at their times.
    Spline(Box<ClampedSpline>),
    /// TOPP-RA along the spline path through the knots.
    Topp(Box<ToppTiming>),
    /// Rest-to-rest cubics between consecutive configurations.
    Cubic(CubicSequence),
}

impl Motion {
    /// The motion of a timed result; `None` for a path, an unsolved result or one without
    /// knot times. `ends` overrides the result's own spline end conditions.
    pub fn of_result(result: &PlanResult, ends: Option<SplineEnds>) -> Result<Option<Motion>> {
        let Some(t) = &result.t else { return Ok(None) };
        if !(result.solved || result.interrupted) || result.q.len() != t.len() || t.len() < 2 {
            return Ok(None);
        }
        if result.interpolation == Some(Interpolation::RestToRestCubic) {
            return CubicSequence::from_knot_times(&result.q, t).map(|c| Some(Motion::Cubic(c)));
        }
        if let Some(profile) = &result.topp {
            return Ok(Some(Motion::Topp(Box::new(profile.timing(&result.q)?))));
        }
        let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let ends = ends.unwrap_or_else(|| result.ends.unwrap_or_default().into());
        ClampedSpline::with_ends(&result.q, &h, ends).map(|s| Some(Motion::Spline(Box::new(s))))
    }

    /// Duration t_e, seconds.
    pub fn duration(&self) -> f64 {
        match self {
            Motion::Spline(s) => s.duration(),
            Motion::Topp(t) => t.duration,
            Motion::Cubic(c) => c.duration(),
        }
    }

    /// Joints.
    pub fn dof(&self) -> usize {
        match self {
            Motion::Spline(s) => s.dof(),
            Motion::Topp(t) => t.path.spline().dof(),
            Motion::Cubic(c) => c.knots()[0].len(),
        }
    }

    /// Joint position, velocity and acceleration at time `t` (clamped to `[0, duration]`).
    pub fn state(&mut self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let t = t.clamp(0.0, self.duration());
        match self {
            Motion::Spline(s) => s.evaluate_qva(t, q, qd, qdd),
            Motion::Topp(p) => p.joint_state(t, q, qd, qdd),
            Motion::Cubic(c) => c.evaluate_qva(t, q, qd, qdd),
        }
    }

    /// Samples at `times` (each in `[0, duration]`, an error naming `times[k]` otherwise).
    /// With a model, torques by RNEA with its gravity (eq. 2.30–2.38) and powers τ_i q̇_i;
    /// without one, `tau` and `power` stay empty.
    pub fn samples(&mut self, model: Option<&Model>, times: &[f64]) -> Result<Samples> {
        let (dof, dur) = (self.dof(), self.duration());
        if let Some(m) = model {
            if m.dof() != dof {
                return Err(Error::WrongLength {
                    field: "motion dof".into(),
                    expected: m.dof(),
                    got: dof,
                });
            }
        }
        if times.len() > MAX_SAMPLES {
            return Err(Error::invalid(
                "times",
                times.len(),
                format!("at most {MAX_SAMPLES} samples"),
            ));
        }
        if let Some((k, t)) = times
            .iter()
            .enumerate()
            .find(|(_, t)| !(0.0..=dur).contains(*t))
        {
            return Err(Error::invalid(
                format!("times[{k}]"),
                t,
                format!("must lie in [0, {dur}] s, the duration of the motion"),
            ));
        }
        let mut data = model.map(dynamics::Data::new);
        let mut s = Samples::default();
        let (mut q, mut qd, mut qdd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        let (mut tau, mut p) = (vec![0.0; dof], vec![0.0; dof]);
        for &t in times {
            self.state(t, &mut q, &mut qd, &mut qdd);
            if let (Some(m), Some(d)) = (model, data.as_mut()) {
                dynamics::rnea(m, d, &q, &qd, &qdd, &mut tau)?;
                dynamics::joint_power(&tau, &qd, &mut p)?;
                s.tau.push(tau.clone());
                s.power.push(p.clone());
            }
            s.t.push(t);
            s.q.push(q.clone());
            s.qd.push(qd.clone());
            s.qdd.push(qdd.clone());
        }
        Ok(s)
    }
}

/// `n ≥ 2` equally spaced times over `[0, duration]`.
pub fn uniform_times(duration: f64, n: usize) -> Vec<f64> {
    let n = n.max(2);
    (0..n)
        .map(|k| {
            if k + 1 == n {
                duration
            } else {
                duration * k as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// Times `0, dt, 2 dt, …` up to `duration`, then `duration` itself: every step is exactly
/// `dt` but the last, which is at most `dt` (a controller's period). A step of less than
/// 1e-9 dt before `duration` is merged into it (a motion of no duration gives `[0]`).
/// Errors name `dt` when it is not a positive
/// number or gives more than [`MAX_SAMPLES`] samples.
pub fn step_times(duration: f64, dt: f64) -> Result<Vec<f64>> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid(
            "dt",
            dt,
            "must be a positive number of seconds",
        ));
    }
    let steps = (duration / dt).floor();
    if !(steps.is_finite() && steps < MAX_SAMPLES as f64) {
        return Err(Error::invalid(
            "dt",
            dt,
            format!("gives more than {MAX_SAMPLES} samples of a {duration} s motion"),
        ));
    }
    let mut t: Vec<f64> = (0..=steps as usize).map(|k| k as f64 * dt).collect();
    while t.len() > 1 && t[t.len() - 1] > duration - 1e-9 * dt {
        t.pop();
    }
    if t[t.len() - 1] < duration {
        t.push(duration);
    }
    Ok(t)
}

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
    /// the same number of joints in every row, and that all values are finite (`tau` and
    /// `power` may both be empty: a kinematic motion). Returns the number of joints.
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
        let dynamics_sampled = !(self.tau.is_empty() && self.power.is_empty());
        for (name, rows) in self.series() {
            if !dynamics_sampled && matches!(name, "tau" | "power") {
                continue;
            }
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

    /// Writes `t, q1.., qd1.., qdd1.., tau1.., power1..` as CSV (SI units, radians; no tau
    /// and power columns for a kinematic motion), atomically
    /// ([`pumaga_core::fsio::write_atomic`]).
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        self.validate()?;
        let n = self.q.first().map_or(0, Vec::len);
        let series: Vec<_> = self
            .series()
            .into_iter()
            .filter(|(_, rows)| !rows.is_empty())
            .collect();
        pumaga_core::fsio::write_atomic(path, |f| {
            let mut header = vec!["t".to_string()];
            for (name, _) in &series {
                header.extend((1..=n).map(|i| format!("{name}{i}")));
            }
            writeln!(f, "{}", header.join(","))?;
            for k in 0..self.t.len() {
                let mut row = vec![format!("{:.9}", self.t[k])];
                for (_, rows) in &series {
                    row.extend(rows[k].iter().map(|v| format!("{v:.9e}")));
                }
                writeln!(f, "{}", row.join(","))?;
            }
            Ok(())
        })
    }

    /// The samples as a ROS `trajectory_msgs/JointTrajectory`: one point per sample with
    /// positions, velocities, accelerations, effort (the torques; empty for a kinematic
    /// motion) and `time_from_start`.
    pub fn joint_trajectory(&self, joint_names: &[String]) -> Result<JointTrajectory> {
        let dof = self.validate()?;
        if joint_names.len() != dof {
            return Err(Error::WrongLength {
                field: "joint_names".into(),
                expected: dof,
                got: joint_names.len(),
            });
        }
        let points = (0..self.t.len())
            .map(|k| JointTrajectoryPoint {
                positions: self.q[k].clone(),
                velocities: self.qd[k].clone(),
                accelerations: self.qdd[k].clone(),
                effort: self.tau.get(k).cloned().unwrap_or_default(),
                time_from_start: RosDuration::from_secs(self.t[k]),
            })
            .collect();
        Ok(JointTrajectory {
            joint_names: joint_names.to_vec(),
            points,
        })
    }
}

/// A ROS `builtin_interfaces/Duration`: whole seconds and nanoseconds (`0 ≤ nanosec < 1e9`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct RosDuration {
    pub sec: i64,
    pub nanosec: u32,
}

impl RosDuration {
    /// `t ≥ 0` seconds, rounded to the nearest nanosecond.
    pub fn from_secs(t: f64) -> RosDuration {
        let ns = (t.max(0.0) * 1e9).round() as u128;
        RosDuration {
            sec: (ns / 1_000_000_000) as i64,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Seconds.
    pub fn as_secs(self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

/// A point of a ROS `trajectory_msgs/JointTrajectory` (SI units, radians).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointTrajectoryPoint {
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub accelerations: Vec<f64>,
    pub effort: Vec<f64>,
    pub time_from_start: RosDuration,
}

/// The fields of a ROS `trajectory_msgs/JointTrajectory` (without its header).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointTrajectory {
    pub joint_names: Vec<String>,
    pub points: Vec<JointTrajectoryPoint>,
}

impl JointTrajectory {
    /// The message as YAML, in the layout `ros2 topic echo` prints (block mappings, flow
    /// sequences of numbers), written atomically ([`pumaga_core::fsio::write_atomic`]).
    pub fn write_yaml(&self, path: &Path) -> Result<()> {
        let list = |v: &[f64]| {
            let items: Vec<String> = v.iter().map(|x| format!("{x:.9e}")).collect();
            format!("[{}]", items.join(", "))
        };
        pumaga_core::fsio::write_atomic(path, |f| {
            // Names as JSON strings: valid YAML double-quoted scalars.
            let names: Vec<String> = self
                .joint_names
                .iter()
                .map(|n| serde_json::to_string(n).unwrap_or_default())
                .collect();
            writeln!(f, "joint_names: [{}]", names.join(", "))?;
            writeln!(f, "points:")?;
            for p in &self.points {
                writeln!(f, "  - positions: {}", list(&p.positions))?;
                writeln!(f, "    velocities: {}", list(&p.velocities))?;
                writeln!(f, "    accelerations: {}", list(&p.accelerations))?;
                writeln!(f, "    effort: {}", list(&p.effort))?;
                writeln!(
                    f,
                    "    time_from_start: {{sec: {}, nanosec: {}}}",
                    p.time_from_start.sec, p.time_from_start.nanosec
                )?;
            }
            Ok(())
        })
    }
}
