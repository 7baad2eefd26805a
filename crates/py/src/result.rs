//! `pumaga.Result`: what `pumaga.plan` and `pumaga.time_optimal` return — the one
//! [`PlanResult`] of every planner (configurations, knot times, metrics of thesis §3.5.1 /
//! §4.3, verification, GA convergence) with numpy accessors, sampling and JSON.

use crate::convert::{arg_err, array1, array2_rows, f64_array, guard, to_py_err, type_err};
use numpy::{PyArray1, PyArray2};
use pumaga_core::{Error, Model};
use pumaga_ga::sampling::{step_times, Motion, Samples};
use pumaga_ga::timing::SplineEnds;
use pumaga_ga::PlanResult;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// Time step of the exports when none is given: 10 ms (a 100 Hz controller).
const DEFAULT_DT: f64 = 0.01;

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

    /// The result's trajectory as a function of time; `None` for a path or an unsolved result.
    /// The end conditions are the result's own unless a kinematic `time_optimal` set others.
    fn motion(&self) -> pumaga_core::Result<Option<Motion>> {
        let ends =
            (self.model.is_none() || self.ends != SplineEnds::ZeroVelocity).then_some(self.ends);
        Motion::of_result(&self.r, ends)
    }

    /// The motion, or a ValueError naming `what` for an untimed or unsolved result.
    fn timed(&self, what: &str) -> PyResult<Motion> {
        if self.r.t.is_none() || self.r.metrics.t_e.is_none() {
            return Err(PyValueError::new_err(format!(
                "{what}: the result of method {:?} is untimed (no trajectory)",
                self.r.method.name()
            )));
        }
        self.motion().map_err(to_py_err)?.ok_or_else(|| {
            PyValueError::new_err(format!(
                "{what}: no trajectory ({})",
                self.r.reason.as_deref().unwrap_or("not solved")
            ))
        })
    }

    /// Samples as a dict of arrays (the first row alone, as (dof,) arrays, when `scalar`).
    fn samples_dict<'py>(
        &self,
        py: Python<'py>,
        s: &Samples,
        scalar: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dof = self.dof;
        let d = PyDict::new(py);
        let rows = |v: &Vec<Vec<f64>>| -> Bound<'py, PyAny> {
            if scalar {
                array1(py, &v[0]).into_any()
            } else {
                array2_rows(py, v, dof).into_any()
            }
        };
        if scalar {
            d.set_item("t", s.t[0])?;
        } else {
            d.set_item("t", array1(py, &s.t))?;
        }
        d.set_item("q", rows(&s.q))?;
        d.set_item("qd", rows(&s.qd))?;
        d.set_item("qdd", rows(&s.qdd))?;
        if self.kinematic_only() {
            d.set_item("tau", py.None())?;
            d.set_item("power", py.None())?;
        } else {
            d.set_item("tau", rows(&s.tau))?;
            d.set_item("power", rows(&s.power))?;
        }
        Ok(d)
    }

    /// Joint names: the robot's, or `joint1` … without one.
    fn names(&self) -> Vec<String> {
        match &self.model {
            Some(m) => m.joints.iter().map(|j| j.name.clone()).collect(),
            None => (1..=self.dof).map(|i| format!("joint{i}")).collect(),
        }
    }

    /// Samples every `dt` seconds exactly, the last at t_e ([`step_times`]).
    fn step_samples(&self, dt: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Samples> {
        let dt: f64 = match dt {
            None => DEFAULT_DT,
            Some(dt) => dt
                .extract()
                .map_err(|_| type_err("dt", format!("expected a number of seconds, got {dt}")))?,
        };
        let mut motion = self.timed(what)?;
        let times = step_times(motion.duration(), dt)
            .map_err(|e| arg_err("dt", e.to_string().replace("invalid value for `dt`: ", "")))?;
        motion
            .samples(self.model.as_ref(), &times)
            .map_err(to_py_err)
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

    /// Samples a timed result every `dt` seconds exactly: t = 0, dt, 2 dt, … and t_e last (the
    /// last step is at most dt; one shorter than 1e-9 dt is merged into it). Returns a dict
    /// of arrays: t (n,), q, qd, qdd, tau, power (n, dof), SI units; torques by inverse
    /// dynamics (eq. 2.30–2.38) with the robot's gravity, power τ_i q̇_i. tau and power are
    /// None for a result without a robot. Raises ValueError for an untimed result or a `dt`
    /// that is not a positive number.
    fn sample<'py>(&self, py: Python<'py>, dt: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let s = self.step_samples(Some(dt), "sample()")?;
            self.samples_dict(py, &s, false)
        })
    }

    /// The joint state at time(s) `t` (a number or an array of seconds within [0, t_e]): a
    /// dict t, q, qd, qdd, tau, power — (dof,) arrays for a number, (n, dof) for n times.
    /// ValueError for an untimed result or a time outside [0, t_e].
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let (shape, times) = f64_array(t, "t")?;
            if shape.len() > 1 {
                return Err(arg_err(
                    "t",
                    format!("expected a number or a 1-D array of times, got shape {shape:?}"),
                ));
            }
            let mut motion = self.timed("evaluate()")?;
            let te = motion.duration();
            if let Some((k, v)) = times
                .iter()
                .enumerate()
                .find(|(_, v)| !(0.0..=te).contains(*v))
            {
                let at = if shape.is_empty() {
                    String::new()
                } else {
                    format!("[{k}]")
                };
                return Err(arg_err(
                    &format!("t{at}"),
                    format!("{v} s lies outside [0, {te}] s, the duration of the trajectory"),
                ));
            }
            let s = motion
                .samples(self.model.as_ref(), &times)
                .map_err(to_py_err)?;
            self.samples_dict(py, &s, shape.is_empty())
        })
    }

    /// Joint names of the result's robot (`joint1` … for a result without one).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.names()
    }

    /// The trajectory as the fields of a ROS `trajectory_msgs/JointTrajectory`, sampled every
    /// `dt` seconds exactly (default 0.01) with the last point at t_e: {"joint_names": [...], "points":
    /// [{"positions", "velocities", "accelerations", "effort" (the torques; [] without a
    /// robot), "time_from_start": {"sec", "nanosec"}}, ...]}. Plain lists and ints, ready for
    /// rclpy messages, JSON or YAML. `joint_names` overrides the robot's names.
    #[pyo3(signature = (dt=None, joint_names=None))]
    fn to_joint_trajectory<'py>(
        &self,
        py: Python<'py>,
        dt: Option<&Bound<'py, PyAny>>,
        joint_names: Option<Vec<String>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let s = self.step_samples(dt, "to_joint_trajectory()")?;
            let names = joint_names.unwrap_or_else(|| self.names());
            let jt = s
                .joint_trajectory(&names)
                .map_err(|e| arg_err("joint_names", e.to_string()))?;
            let d = PyDict::new(py);
            d.set_item("joint_names", &jt.joint_names)?;
            let points = PyList::empty(py);
            for p in &jt.points {
                let pt = PyDict::new(py);
                pt.set_item("positions", &p.positions)?;
                pt.set_item("velocities", &p.velocities)?;
                pt.set_item("accelerations", &p.accelerations)?;
                pt.set_item("effort", &p.effort)?;
                let tfs = PyDict::new(py);
                tfs.set_item("sec", p.time_from_start.sec)?;
                tfs.set_item("nanosec", p.time_from_start.nanosec)?;
                pt.set_item("time_from_start", tfs)?;
                points.append(pt)?;
            }
            d.set_item("points", points)?;
            Ok(d)
        })
    }

    /// Writes the trajectory sampled every `dt` seconds (default 0.01; as [`sample`]) to `path` as CSV, the
    /// columns of the CLI's trajectory.csv (t, q1.., qd1.., qdd1.., tau1.., power1..; no tau
    /// and power without a robot), atomically.
    #[pyo3(signature = (path, dt=None))]
    fn to_csv(&self, path: PathBuf, dt: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        guard(|| {
            let s = self.step_samples(dt, "to_csv()")?;
            s.write_csv(&path).map_err(to_py_err)
        })
    }

    /// Writes the JointTrajectory of [`to_joint_trajectory`] to `path` as YAML, the layout of
    /// the CLI's trajectory.yaml, atomically.
    #[pyo3(signature = (path, dt=None))]
    fn to_yaml(&self, path: PathBuf, dt: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        guard(|| {
            let s = self.step_samples(dt, "to_yaml()")?;
            s.joint_trajectory(&self.names())
                .and_then(|jt| jt.write_yaml(&path))
                .map_err(to_py_err)
        })
    }

    /// Rebuilds a result from its JSON (`to_json()` or the CLI's result.json): the knots,
    /// times, TOPP profile and end conditions, so that `sample`, `evaluate` and the exports
    /// give the same trajectory. With `robot` (the one planned with), torques are evaluated
    /// too; without, the result is kinematic (tau None, d_s and clearance None). ValueError
    /// for malformed JSON or a robot with another number of joints.
    #[staticmethod]
    #[pyo3(signature = (text, robot=None))]
    fn from_json(text: &str, robot: Option<PyRef<'_, crate::robot::Robot>>) -> PyResult<Self> {
        guard(|| result_from_json(text, robot.map(|r| r.model.clone()), "text"))
    }

    /// The result as JSON, the schema of the CLI's result.json: "scenario" (when planned
    /// from one), method, seed, threads, solved, interrupted, reason, metrics, q, t,
    /// interpolation, verification, history. Non-finite numbers are written as null.
    #[pyo3(signature = (indent=Some(2)), text_signature = "(self, /, indent=2)")]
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

    /// Pickle support (an exact binary state; see `pickle.rs`).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<crate::pickle::Reduced<'py>> {
        crate::pickle::reduce_result(py, self)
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

/// A result from JSON text; `source` names the text in errors (an argument or a file).
fn result_from_json(text: &str, model: Option<Model>, source: &str) -> PyResult<PlanResultPy> {
    let mut v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| arg_err(source, format!("not JSON: {e}")))?;
    let scenario = v.as_object_mut().and_then(|m| m.remove("scenario"));
    let r: PlanResult = serde_json::from_value(v)
        .map_err(|e| arg_err(source, format!("not a pumaga result: {e}")))?;
    let dof =
        r.q.first()
            .map(Vec::len)
            .unwrap_or_else(|| model.as_ref().map_or(0, Model::dof));
    if let Some(k) = r.q.iter().position(|row| row.len() != dof) {
        return Err(arg_err(
            source,
            format!("q[{k}] has {} joints, q[0] {dof}", r.q[k].len()),
        ));
    }
    if let Some(m) = &model {
        if m.dof() != dof {
            return Err(arg_err(
                "robot",
                format!("has {} joints, the result in {source} {dof}", m.dof()),
            ));
        }
    }
    Ok(PlanResultPy {
        ends: r.ends.unwrap_or_default().into(),
        r,
        model,
        dof,
        scenario,
    })
}

/// Reads a result file (the CLI's result.json, or `Result.to_json()` saved), as
/// `Result.from_json`. FileNotFoundError for a missing file; ValueError naming the file for
/// anything else.
#[pyfunction]
#[pyo3(signature = (path, robot=None))]
pub fn load_result(
    path: PathBuf,
    robot: Option<PyRef<'_, crate::robot::Robot>>,
) -> PyResult<PlanResultPy> {
    guard(|| {
        let text = pumaga_core::fsio::read_input(&path).map_err(to_py_err)?;
        result_from_json(
            &text,
            robot.map(|r| r.model.clone()),
            &path.display().to_string(),
        )
    })
}
