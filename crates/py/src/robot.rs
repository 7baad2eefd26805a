//! `pumaga.Robot`: kinematics, inverse kinematics and dynamics of a robot model.

use crate::convert::{
    arg_err, array1, array2, array2_rows, configs, detached, guard, pose_array, poses, poses_array,
    to_py_err, vec3, vec_n, Configs,
};
use numpy::{PyArray1, PyArray2, PyArray3};
use pumaga_core::collision::{self, MotionBound};
use pumaga_core::ik::{self, IkScratch, NumIkOptions, PumaIk};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::{DMatrix, Vector3, Vector6};
use pumaga_core::urdf::{self, UrdfOptions};
use pumaga_core::{dynamics, robot_file, Error, JointKind, Model, Pose};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList};
use std::path::PathBuf;

/// A robot model (immutable). Units: SI and radians.
#[pyclass(module = "pumaga", frozen)]
pub struct Robot {
    pub(crate) model: Model,
    /// Conservative-advancement bound for motion checks.
    pub(crate) bound: MotionBound,
    /// The closed-form IK when the model is Puma-like.
    pub(crate) puma_ik: Option<PumaIk>,
}

impl Robot {
    /// Wraps a model (validated).
    pub fn new(model: Model) -> Result<Robot, Error> {
        model.validate()?;
        let bound = MotionBound::new(&model)?;
        let puma_ik = PumaIk::new(&model).ok();
        Ok(Robot {
            model,
            bound,
            puma_ik,
        })
    }

    /// A checked configuration named `field`.
    pub fn config(&self, q: &Bound<'_, PyAny>, field: &str) -> PyResult<Vec<f64>> {
        vec_n(q, field, self.model.dof())
    }

    /// Forward kinematics at `q` (checked) into a fresh `Data`.
    pub fn forward(&self, q: &Bound<'_, PyAny>) -> PyResult<Data> {
        let q = self.config(q, "q")?;
        let mut data = Data::new(&self.model);
        kinematics::forward(&self.model, &mut data, &q).map_err(to_py_err)?;
        Ok(data)
    }

    fn point_index(&self, name: &str) -> PyResult<usize> {
        self.model.point_index(name).ok_or_else(|| {
            let names: Vec<&str> = self.model.points.iter().map(|p| p.name.as_str()).collect();
            PyValueError::new_err(format!(
                "`point`: unknown point name {name:?} (this robot has {names:?} and \"tool\")"
            ))
        })
    }

    /// Deterministic starting configurations of the numerical IK: `q_ref`, the middle of the
    /// limits, then points of a fixed low-discrepancy sequence inside the limits.
    fn ik_starts(&self, q_ref: &[f64], count: usize) -> Vec<Vec<f64>> {
        let n = self.model.dof();
        let (lo, hi) = self.model.position_limits();
        let span = |j: usize| {
            // Continuous joints may have huge ranges: sample within ±π around the middle.
            let (a, b) = (lo[j], hi[j]);
            if (b - a).is_finite() && b - a <= 2.0 * std::f64::consts::TAU {
                (a, b)
            } else {
                let m = if (a + b).is_finite() {
                    0.5 * (a + b)
                } else {
                    0.0
                };
                (m - std::f64::consts::PI, m + std::f64::consts::PI)
            }
        };
        let mut out = vec![q_ref.to_vec()];
        out.push((0..n).map(|j| 0.5 * (span(j).0 + span(j).1)).collect());
        // Additive recurrence with irrational steps (Kronecker sequence).
        let primes = [
            2.0f64, 3.0, 5.0, 7.0, 11.0, 13.0, 17.0, 19.0, 23.0, 29.0, 31.0, 37.0,
        ];
        for k in 1..count.saturating_sub(1) {
            out.push(
                (0..n)
                    .map(|j| {
                        let alpha = primes[j % primes.len()].sqrt().fract();
                        let u = (0.5 + k as f64 * alpha).fract();
                        let (a, b) = span(j);
                        a + u * (b - a)
                    })
                    .collect(),
            );
        }
        out
    }
}

fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[pymethods]
impl Robot {
    /// The Puma 560 of the thesis' Appendix A (Tables A.1–A.4), with the capsule model of
    /// DESIGN.md (radius 0.05 m) and its joint, velocity and torque limits.
    #[staticmethod]
    fn puma560() -> PyResult<Self> {
        guard(|| Robot::new(pumaga_core::robots::puma560()).map_err(to_py_err))
    }

    /// Imports the serial chain `base_link` → `tip_link` of a URDF file (defaults: the root
    /// link and the single leaf). Self-collision pairs: those of `srdf=` (a MoveIt SRDF whose
    /// `disable_collisions` decide), else the default pairs (links neither equal nor
    /// adjacent whose geometry does not overlap at the zero configuration);
    /// `self_collision=False` gives none. `skip_meshes=True` ignores mesh collision geometry.
    /// A UserWarning says when the robot ends up without pairs unasked.
    #[staticmethod]
    #[pyo3(signature = (path, base_link=None, tip_link=None, skip_meshes=false, srdf=None,
                        self_collision=true))]
    fn from_urdf(
        py: Python<'_>,
        path: PathBuf,
        base_link: Option<String>,
        tip_link: Option<String>,
        skip_meshes: bool,
        srdf: Option<PathBuf>,
        self_collision: bool,
    ) -> PyResult<Self> {
        guard(|| {
            let opts = UrdfOptions {
                skip_meshes,
                default_self_collision: self_collision,
                ..UrdfOptions::default()
            };
            let (base, tip) = (base_link.as_deref(), tip_link.as_deref());
            let mut m = match &srdf {
                None => urdf::load_urdf(&path, base, tip, &opts),
                Some(s) => urdf::load_urdf_with_srdf(&path, s, base, tip, &opts),
            }
            .map_err(to_py_err)?;
            if self_collision {
                warn_without_pairs(py, &m, &path)?;
            } else {
                m.self_collision_pairs.clear();
            }
            Robot::new(m).map_err(to_py_err)
        })
    }

    /// Loads a pumaga robot file (TOML or JSON, see robots/ in the repository). A UserWarning
    /// says when the robot has no self-collision pairs.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        guard(|| {
            let m = robot_file::load_robot_file(&path).map_err(to_py_err)?;
            warn_without_pairs(py, &m, &path)?;
            Robot::new(m).map_err(to_py_err)
        })
    }

    /// Saves the model as a pumaga robot file (`.toml` or `.json` by extension).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        guard(|| robot_file::save_robot_file(&self.model, &path).map_err(to_py_err))
    }

    /// Robot name.
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Joint position limits as a (dof, 2) array of (min, max), radians (metres for
    /// prismatic joints).
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let j = &self.model.joints;
        array2(py, j.len(), 2, |i, c| {
            if c == 0 {
                j[i].limits.min
            } else {
                j[i].limits.max
            }
        })
    }

    /// Per-joint limits from the model: dict with "velocity", "acceleration", "jerk",
    /// "torque", "power" → (dof,) array, or None when some joint has no such limit.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = pumaga_ga::Limits::from_model(&self.model);
        crate::scenario::limits_dict(py, &l)
    }

    /// Joint names, in order (the URDF's joint names; `joint1` … for the built-in Puma), as
    /// `JointTrajectory.joint_names` and `JointState.name` want them.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Joint kinds, "revolute" or "prismatic".
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        self.model
            .joints
            .iter()
            .map(|j| match j.kind {
                JointKind::Revolute => "revolute",
                JointKind::Prismatic => "prismatic",
            })
            .collect()
    }

    /// Names of the robot's points (significant points g*, interesting points l* for the
    /// Puma), in model order.
    #[getter]
    fn point_names(&self) -> Vec<String> {
        self.model.points.iter().map(|p| p.name.clone()).collect()
    }

    /// Names of the significant points whose motion the path length d_s sums (eq. 3.6); the
    /// last one is the end-effector point.
    #[getter]
    fn significant_points(&self) -> Vec<String> {
        self.model
            .significant_points
            .iter()
            .map(|&i| self.model.points[i].name.clone())
            .collect()
    }

    /// Collision capsules of the robot: list of (point a, point b, radius in m).
    #[getter]
    fn segments(&self) -> Vec<(String, String, f64)> {
        let p = &self.model.points;
        self.model
            .segments
            .iter()
            .map(|s| (p[s.a].name.clone(), p[s.b].name.clone(), s.radius))
            .collect()
    }

    /// Gravity acceleration in the world frame, m/s², shape (3,).
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.model.gravity.as_slice())
    }

    /// True when `ik` uses the closed form (a Puma-like model).
    #[getter]
    fn has_closed_form_ik(&self) -> bool {
        self.puma_ik.is_some()
    }

    /// Tool pose (4×4 homogeneous matrix, world frame) at configuration `q` (dof,); for a
    /// batch `q` (N, dof) the poses (N, 4, 4).
    fn fk<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let qs = configs(q, "q", self.model.dof())?;
            if !qs.batch {
                return Ok(pose_array(py, &self.forward(q)?.tool).into_any());
            }
            let tools = detached(py, || {
                let mut data = Data::new(&self.model);
                (0..qs.rows)
                    .map(|i| {
                        kinematics::forward(&self.model, &mut data, qs.row(i))?;
                        Ok(data.tool)
                    })
                    .collect::<Result<Vec<Pose>, Error>>()
            })?;
            Ok(poses_array(py, &tools).into_any())
        })
    }

    /// World frames of the base (frame 0) and every link, shape (dof + 1, 4, 4).
    fn frames<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        guard(|| Ok(poses_array(py, &self.forward(q)?.frames)))
    }

    /// World positions of the named points: dict name → (3,) array.
    fn points<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let d = self.forward(q)?;
            let out = PyDict::new(py);
            for (p, w) in self.model.points.iter().zip(&d.points) {
                out.set_item(&p.name, array1(py, w.coords.as_slice()))?;
            }
            Ok(out)
        })
    }

    /// Jacobian at `q`: for a named point the (3, dof) position Jacobian ∂p/∂q (eq. 2.5);
    /// for `point="tool"` the (6, dof) geometric Jacobian of the tool frame, rows (linear
    /// velocity; angular velocity), world frame.
    #[pyo3(signature = (q, point="tool"))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        point: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let n = self.model.dof();
            if point == "tool" {
                let d = self.forward(q)?;
                let mut cols = vec![Vector6::zeros(); n];
                kinematics::tool_jacobian(&self.model, &d, &mut cols);
                return Ok(array2(py, 6, n, |r, c| cols[c][r]));
            }
            let idx = self.point_index(point)?;
            let d = self.forward(q)?;
            let mut cols = vec![Vector3::zeros(); n];
            kinematics::point_jacobian(&self.model, &d, idx, &mut cols);
            Ok(array2(py, 3, n, |r, c| cols[c][r]))
        })
    }

    /// Inverse kinematics of the world tool pose `pose` (4×4): the solutions within the
    /// joint limits as a (k, dof) array, nearest to `q_ref` first (default: zeros). For a
    /// batch of poses (N, 4, 4) a list of N such arrays (`q_ref` (dof,) or (N, dof));
    /// an unreachable pose raises ValueError naming `pose[i]`.
    ///
    /// Puma-like models use the closed form (§2.2.3, eq. 2.19–2.29; up to 8 branches). Other
    /// models use damped least squares from several deterministic starts (q_ref first) and
    /// return the distinct converged solutions. Raises ValueError with the reason when the
    /// pose is unreachable, singular in a way the closed form cannot resolve, or has no
    /// solution within the limits. Releases the GIL.
    #[pyo3(signature = (pose, q_ref=None))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        q_ref: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let n = self.model.dof();
            let (targets, batch) = poses(pose, "pose")?;
            let refs = match q_ref {
                Some(q) if !q.is_none() => configs(q, "q_ref", n)?,
                _ => Configs {
                    data: vec![0.0; n],
                    rows: 1,
                    batch: false,
                },
            };
            if !batch {
                if refs.batch {
                    return Err(arg_err("q_ref", "a batch (N, dof) needs poses (N, 4, 4)"));
                }
                let sols = detached(py, || self.solve_ik(&targets[0], refs.row(0)))?;
                return Ok(array2_rows(py, &sols, n).into_any());
            }
            if refs.batch && refs.rows != targets.len() {
                return Err(arg_err(
                    "q_ref",
                    format!("{} rows for {} poses", refs.rows, targets.len()),
                ));
            }
            let all = py.detach(|| {
                targets
                    .iter()
                    .enumerate()
                    .map(|(i, t)| {
                        let r = refs.row(if refs.batch { i } else { 0 });
                        self.solve_ik(t, r).map_err(|e| (i, e))
                    })
                    .collect::<Result<Vec<_>, _>>()
            });
            let all = all.map_err(|(i, e)| arg_err(&format!("pose[{i}]"), e))?;
            let list = PyList::empty(py);
            for sols in &all {
                list.append(array2_rows(py, sols, n))?;
            }
            Ok(list.into_any())
        })
    }

    /// Inverse dynamics (Newton–Euler, eq. 2.30–2.38): joint torques (forces for prismatic
    /// joints) τ = M(q) q̈ + C(q, q̇) q̇ + g(q), shape (dof,). `gravity` is True (the model's
    /// gravity), False (none) or a world-frame acceleration (3,) in m/s². Batches: q, qd
    /// and qdd of shape (N, dof) give τ of shape (N, dof).
    #[pyo3(signature = (q, qd, qdd, gravity=None))]
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let n = self.model.dof();
            let q = configs(q, "q", n)?;
            let qd = configs(qd, "qd", n)?;
            let qdd = configs(qdd, "qdd", n)?;
            for (c, name) in [(&qd, "qd"), (&qdd, "qdd")] {
                if (c.batch, c.rows) != (q.batch, q.rows) {
                    return Err(arg_err(
                        name,
                        format!(
                            "must have the shape of `q`: {} rows{}, got {}{}",
                            q.rows,
                            if q.batch { " (a batch)" } else { "" },
                            c.rows,
                            if c.batch { " (a batch)" } else { "" }
                        ),
                    ));
                }
            }
            let g = match gravity {
                None => self.model.gravity,
                Some(g) if g.is_none() => self.model.gravity,
                Some(g) => match g.cast::<PyBool>() {
                    Ok(b) if b.is_true() => self.model.gravity,
                    Ok(_) => Vector3::zeros(),
                    Err(_) => vec3(g, "gravity")?,
                },
            };
            let tau = detached(py, || {
                let mut data = dynamics::Data::new(&self.model);
                let mut tau = vec![0.0; q.data.len()];
                for (i, t) in tau.chunks_mut(n.max(1)).enumerate() {
                    let (a, b, c) = (q.row(i), qd.row(i), qdd.row(i));
                    dynamics::rnea_with_gravity(&self.model, &mut data, a, b, c, &g, t)?;
                }
                Ok(tau)
            })?;
            if q.batch {
                return Ok(array2(py, q.rows, n, |r, c| tau[r * n + c]).into_any());
            }
            Ok(array1(py, &tau).into_any())
        })
    }

    /// Joint-space mass matrix M(q), shape (dof, dof), symmetric positive definite.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let q = self.config(q, "q")?;
            let n = self.model.dof();
            let mut data = dynamics::Data::new(&self.model);
            let mut m = DMatrix::zeros(n, n);
            dynamics::mass_matrix(&self.model, &mut data, &q, &mut m).map_err(to_py_err)?;
            Ok(array2(py, n, n, |r, c| m[(r, c)]))
        })
    }

    /// Gravity torques g(q) (the torques that hold the robot still at `q`), shape (dof,).
    fn gravity_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guard(|| {
            let q = self.config(q, "q")?;
            let mut data = dynamics::Data::new(&self.model);
            let mut tau = vec![0.0; self.model.dof()];
            dynamics::gravity_torques(&self.model, &mut data, &q, &mut tau).map_err(to_py_err)?;
            Ok(array1(py, &tau))
        })
    }

    /// Kinetic energy ½ q̇ᵀ M(q) q̇, joules.
    fn kinetic_energy(&self, q: &Bound<'_, PyAny>, qd: &Bound<'_, PyAny>) -> PyResult<f64> {
        guard(|| {
            let q = self.config(q, "q")?;
            let qd = self.config(qd, "qd")?;
            let mut data = dynamics::Data::new(&self.model);
            dynamics::kinetic_energy(&self.model, &mut data, &q, &qd).map_err(to_py_err)
        })
    }

    /// Potential energy in the model's gravity field, joules (zero at the world origin).
    fn potential_energy(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        guard(|| {
            let q = self.config(q, "q")?;
            let mut data = dynamics::Data::new(&self.model);
            dynamics::potential_energy(&self.model, &mut data, &q).map_err(to_py_err)
        })
    }

    /// Smallest clearance between the robot's own capsules over its self-collision pairs, m
    /// (negative = intersecting; inf when the model has no pairs).
    fn self_clearance(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        guard(|| {
            let d = self.forward(q)?;
            Ok(collision::self_clearance(&self.model, &d).distance)
        })
    }

    /// True when `q` lies within the joint position limits (checked shape and values).
    fn within_limits(&self, q: &Bound<'_, PyAny>) -> PyResult<bool> {
        guard(|| {
            let q = self.config(q, "q")?;
            Ok(self
                .model
                .joints
                .iter()
                .zip(&q)
                .all(|(j, &v)| j.limits.contains(v)))
        })
    }

    /// Pickle support (an exact binary state; see `pickle.rs`).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<crate::pickle::Reduced<'py>> {
        crate::pickle::reduce_robot(py, self)
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, dof={})",
            self.model.name,
            self.model.dof()
        )
    }
}

impl Robot {
    /// IK solutions (see [`Robot::ik`]); runs without the GIL.
    fn solve_ik(&self, target: &Pose, q_ref: &[f64]) -> Result<Vec<Vec<f64>>, Error> {
        if let Some(pik) = &self.puma_ik {
            let sols = pik.solve(target, q_ref)?;
            return Ok(sols.iter().map(|q| q.to_vec()).collect());
        }
        let opts = NumIkOptions::default();
        let mut ws = IkScratch::new(&self.model);
        let mut found: Vec<Vec<f64>> = Vec::new();
        let mut last_err = None;
        for start in self.ik_starts(q_ref, 24) {
            match ik::solve_pose(&self.model, &mut ws, target, &start, &opts) {
                Ok(q) => {
                    let within = self
                        .model
                        .joints
                        .iter()
                        .zip(q)
                        .all(|(j, &v)| j.limits.contains(v));
                    if within && !found.iter().any(|f| dist2(f, q) < 1e-12) {
                        found.push(q.to_vec());
                    }
                }
                Err(e @ Error::InvalidInput { .. }) => return Err(e),
                Err(e) => last_err = Some(e),
            }
        }
        if found.is_empty() {
            let why = match last_err {
                Some(e) => e.to_string(),
                None => "no start converged".into(),
            };
            return Err(Error::Unreachable {
                reason: format!(
                    "the numerical IK found no solution within the joint limits from 24 starts \
                     (last: {why})"
                ),
            });
        }
        found.sort_by(|a, b| dist2(a, q_ref).total_cmp(&dist2(b, q_ref)));
        Ok(found)
    }
}

/// A UserWarning when a robot of several capsules has no self-collision pairs.
fn warn_without_pairs(
    py: Python<'_>,
    m: &pumaga_core::Model,
    path: &std::path::Path,
) -> PyResult<()> {
    if m.self_collision_pairs.is_empty() && m.segments.len() > 1 {
        let msg = std::ffi::CString::new(format!(
            "{}: robot {:?} has no self-collision pairs: self-collisions are not checked",
            path.display(),
            m.name
        ))
        .unwrap_or_default();
        PyErr::warn(
            py,
            &py.get_type::<pyo3::exceptions::PyUserWarning>(),
            &msg,
            1,
        )?;
    }
    Ok(())
}
