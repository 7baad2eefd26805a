//! `pumaga.Result`: what `pumaga.plan` and `pumaga.time_optimal` return — the one
//! [`PlanResult`] of every planner (configurations, knot times, metrics of thesis §3.5.1 /
//! §4.3, verification, GA convergence) with numpy accessors, sampling and JSON.

use crate::convert::{arg_err, array1, array2_rows, guard, to_py_err};
use numpy::{PyArray1, PyArray2};
use pumaga_core::{Error, Model};
use pumaga_ga::planner::sample_result;
use pumaga_ga::sampling::Samples;
use pumaga_ga::timing::{ClampedSpline, SplineEnds};
use pumaga_ga::PlanResult;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Most samples [`PlanResultPy::sample`] returns (guards against a tiny `dt`).
const MAX_SAMPLES: usize = 10_000_000;

/// The result of a planner (immutable).
#[pyclass(module = "pumaga", name = "Result", frozen)]
pub struct PlanResultPy {
    pub(crate) r: PlanResult,
    /// The robot, for sampling torques (None for a kinematic-only `time_optimal`).
    pub(crate) model: Option<Model>,
    /// Spline end conditions of a timed result (the knots are re-splined for sampling).
    pub(crate) ends: SplineEnds,
    /// Joints (for the shape of an empty `q`).
    pub(crate) dof: usize,
    /// The scenario a plan came from: {"file", "name", "echo"} as in the CLI's result.json.
    pub(crate) scenario: Option<serde_json::Value>,
}

/// A float that is None when not finite (a quantity not defined for this result).
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl PlanResultPy {
    /// True for a `time_optimal` result computed without a robot: no d_s, d_e, clearance,
    /// collision or joint-limit check, no torques.
    fn kinematic_only(&self) -> bool {
        self.model.is_none()
    }

    /// Sampled trajectory at `n` equal time steps; `None` when there is nothing to sample.
    fn samples(&self, n: usize) -> pumaga_core::Result<Option<Samples>> {
        let r = &self.r;
        if let (Some(m), SplineEnds::ZeroVelocity) = (&self.model, self.ends) {
            return sample_result(m, r, n);
        }
        // Other end conditions (and no robot): re-spline the knots with the right ends.
        let Some(t) = &r.t else { return Ok(None) };
        if !(r.solved || r.interrupted) || r.q.len() != t.len() || t.len() < 2 {
            return Ok(None);
        }
        let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let spline = ClampedSpline::with_ends(&r.q, &h, self.ends)?;
        if let Some(m) = &self.model {
            return Samples::from_spline(m, &spline, n).map(Some);
        }
        let dof = spline.dof();
        let mut s = Samples::default();
        let (mut q, mut qd, mut qdd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        let dur = spline.duration();
        for k in 0..n {
            let t = dur * k as f64 / (n - 1) as f64;
            spline.evaluate_qva(t, &mut q, &mut qd, &mut qdd);
            s.t.push(t);
            s.q.push(q.clone());
            s.qd.push(qd.clone());
            s.qdd.push(qdd.clone());
        }
        Ok(Some(s))
    }

    /// The result as the CLI's result.json: the scenario (when planned from one) first, then
    /// the fields of [`PlanResult`].
    fn json_value(&self) -> serde_json::Value {
        let mut map = serde_json::Map::new();
        if let Some(s) = &self.scenario {
            map.insert("scenario".into(), s.clone());
        }
        if let Ok(serde_json::Value::Object(fields)) = serde_json::to_value(&self.r) {
            map.extend(fields);
        }
        if self.kinematic_only() {
            // Not checked without a robot: null rather than false.
            if let Some(serde_json::Value::Object(v)) = map.get_mut("verification") {
                v.insert("collision_free".into(), serde_json::Value::Null);
                v.insert("within_joint_limits".into(), serde_json::Value::Null);
            }
        }
        serde_json::Value::Object(map)
    }
}

#[pymethods]
impl PlanResultPy {
    /// Configurations, (N, dof) radians (metres for prismatic joints); (0, dof) when no
    /// path was found.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array2_rows(py, &self.r.q, self.dof)
    }

    /// Knot times (N,) in seconds of a timed result, None for a path.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.r.t.as_ref().map(|t| array1(py, t))
    }

    /// True when a verified result is returned.
    #[getter]
    fn solved(&self) -> bool {
        self.r.solved
    }

    /// True when the run was cancelled and the best verified result so far is returned.
    #[getter]
    fn interrupted(&self) -> bool {
        self.r.interrupted
    }

    /// Why the planner failed, or None.
    #[getter]
    fn reason(&self) -> Option<&str> {
        self.r.reason.as_deref()
    }

    /// The planning method ("path", "indirect", "timing", ...).
    #[getter]
    fn method(&self) -> &'static str {
        self.r.method.name()
    }

    /// The seed of every random stream.
    #[getter]
    fn seed(&self) -> u64 {
        self.r.seed
    }

    /// Worker threads the planner ran on (the result does not depend on it).
    #[getter]
    fn threads(&self) -> usize {
        self.r.threads
    }

    /// "clamped_cubic" (or "topp") for a timed result, None for a path.
    #[getter]
    fn interpolation(&self) -> Option<&'static str> {
        self.r.interpolation.map(|i| i.name())
    }

    /// Duration t_e of a timed result in seconds, None for a path.
    #[getter]
    fn duration(&self) -> Option<f64> {
        self.r.metrics.t_e
    }

    /// Figures of merit (thesis §3.5.1, §4.3): d_s (eq. 3.6, m, summed length of the
    /// significant points' paths), d_e (end effector, m), t_c (compute time, s), t_e
    /// (duration, s, or None), min_clearance (m), peak_torque_ratio ((dof,) peak |τ|/τ_max or
    /// None), t_topp (TOPP-RA duration of the same path, s, or None), te_over_ttopp,
    /// n_configs. d_s, d_e and min_clearance are None for a `time_optimal` result without a
    /// robot.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = &self.r.metrics;
        let d = PyDict::new(py);
        let ko = self.kinematic_only();
        d.set_item("d_s", if ko { None } else { finite(m.d_s) })?;
        d.set_item("d_e", if ko { None } else { finite(m.d_e) })?;
        d.set_item("t_c", m.t_c)?;
        d.set_item("t_first", m.t_first)?;
        d.set_item("t_e", m.t_e)?;
        d.set_item(
            "min_clearance",
            if ko { None } else { Some(m.min_clearance) },
        )?;
        d.set_item(
            "peak_torque_ratio",
            m.peak_torque_ratio.as_ref().map(|v| array1(py, v)),
        )?;
        d.set_item("t_topp", m.t_topp)?;
        d.set_item("te_over_ttopp", m.te_over_ttopp)?;
        d.set_item("n_configs", m.n_configs)?;
        Ok(d)
    }

    /// What was checked before the result was returned: collision_free (the conservative
    /// motion check of the returned motion), within_joint_limits, endpoints_match,
    /// motion_check_steps, limits ({name: ok} on a dense time grid) and passed (all of them).
    /// collision_free and within_joint_limits are None without a robot.
    #[getter]
    fn verification<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let v = &self.r.verification;
        let d = PyDict::new(py);
        let ko = self.kinematic_only();
        d.set_item(
            "collision_free",
            if ko { None } else { Some(v.collision_free) },
        )?;
        d.set_item(
            "within_joint_limits",
            if ko {
                None
            } else {
                Some(v.within_joint_limits)
            },
        )?;
        d.set_item("endpoints_match", v.endpoints_match)?;
        d.set_item("motion_check_steps", v.motion_check_steps)?;
        let limits = PyDict::new(py);
        for (name, ok) in &v.limits {
            limits.set_item(name, ok)?;
        }
        d.set_item("limits", limits)?;
        let passed = if ko {
            v.endpoints_match && v.limits.iter().all(|(_, ok)| *ok)
        } else {
            v.passed()
        };
        d.set_item("passed", passed)?;
        Ok(d)
    }

    /// GA convergence (the thesis' Graph 3.8): one (islands,) array per generation with the
    /// best objective of each island (d_s in m for path methods, total time in s for timing).
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for row in &self.r.history {
            l.append(array1(py, row))?;
        }
        Ok(l)
    }

    /// Samples a timed result every `dt` seconds or less: n = ceil(t_e / dt) + 1 equally
    /// spaced times from 0 to t_e. Returns a dict of arrays: t (n,), q, qd, qdd, tau, power
    /// (n, dof), SI units; torques by inverse dynamics (eq. 2.30–2.38) with the robot's
    /// gravity, power τ_i q̇_i. tau and power are None for a result without a robot.
    /// Raises ValueError for an untimed result or a `dt` that is not a positive number.
    fn sample<'py>(&self, py: Python<'py>, dt: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let dt: f64 = dt
                .extract()
                .map_err(|_| arg_err("dt", format!("expected a number of seconds, got {dt}")))?;
            if !(dt.is_finite() && dt > 0.0) {
                return Err(arg_err(
                    "dt",
                    format!("{dt} must be a positive number of seconds"),
                ));
            }
            let Some(te) = self.r.metrics.t_e.filter(|_| self.r.t.is_some()) else {
                return Err(PyValueError::new_err(format!(
                    "sample(): the result of method {:?} is untimed (no trajectory to sample)",
                    self.r.method.name()
                )));
            };
            let steps = (te / dt).ceil();
            if steps.is_nan() || steps >= MAX_SAMPLES as f64 {
                return Err(arg_err(
                    "dt",
                    format!("{dt} s gives more than {MAX_SAMPLES} samples of a {te} s trajectory"),
                ));
            }
            let n = (steps as usize).max(1) + 1;
            let s = self.samples(n).map_err(to_py_err)?.ok_or_else(|| {
                PyValueError::new_err(format!(
                    "sample(): no trajectory to sample ({})",
                    self.r.reason.as_deref().unwrap_or("not solved")
                ))
            })?;
            let dof = self.dof;
            let d = PyDict::new(py);
            d.set_item("t", array1(py, &s.t))?;
            d.set_item("q", array2_rows(py, &s.q, dof))?;
            d.set_item("qd", array2_rows(py, &s.qd, dof))?;
            d.set_item("qdd", array2_rows(py, &s.qdd, dof))?;
            if self.kinematic_only() {
                d.set_item("tau", py.None())?;
                d.set_item("power", py.None())?;
            } else {
                d.set_item("tau", array2_rows(py, &s.tau, dof))?;
                d.set_item("power", array2_rows(py, &s.power, dof))?;
            }
            Ok(d)
        })
    }

    /// The result as JSON, the schema of the CLI's result.json: "scenario" (when planned
    /// from one), method, seed, threads, solved, interrupted, reason, metrics, q, t,
    /// interpolation, verification, history. Non-finite numbers are written as null.
    #[pyo3(signature = (indent=Some(2)))]
    fn to_json(&self, indent: Option<usize>) -> PyResult<String> {
        let v = self.json_value();
        let text = match indent {
            None => serde_json::to_string(&v),
            Some(n) => {
                let ind = vec![b' '; n];
                let fmt = serde_json::ser::PrettyFormatter::with_indent(&ind);
                let mut buf = Vec::new();
                let mut ser = serde_json::Serializer::with_formatter(&mut buf, fmt);
                serde::Serialize::serialize(&v, &mut ser)
                    .map(|_| String::from_utf8(buf).unwrap_or_default())
            }
        };
        text.map_err(|e| to_py_err(Error::invalid("result", "", e.to_string())))
    }

    fn __repr__(&self) -> String {
        let r = &self.r;
        let m = &r.metrics;
        let status = if r.interrupted {
            "interrupted"
        } else if r.solved {
            "solved"
        } else {
            "unsolved"
        };
        let mut s = format!(
            "Result(method={:?}, {status}, n_configs={}",
            r.method.name(),
            m.n_configs
        );
        if !self.kinematic_only() && m.n_configs > 0 {
            s += &format!(", d_s={:.4} m", m.d_s);
        }
        if let Some(te) = m.t_e {
            s += &format!(", t_e={te:.4} s");
        }
        s += &format!(", t_c={:.3} s, seed={}", m.t_c, r.seed);
        if let Some(reason) = &r.reason {
            s += &format!(", reason={reason:?}");
        }
        s + ")"
    }
}
