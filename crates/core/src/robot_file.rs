//! Robot files: a serial-chain [`Model`] written as TOML or JSON.
//!
//! A robot file states its units explicitly (`units.angle = "deg" | "rad"`,
//! `units.length = "m" | "mm"`); nothing is guessed. Every table rejects unknown keys, and
//! every error names the file and the key (`joints[2] (joint3).limits.min`, ...). After
//! conversion to SI units and radians the model is checked with [`Model::validate`].
//!
//! # Units
//!
//! * `units.angle` applies to every angle: `mdh.alpha`, `mdh.theta`, `rpy`, the `offset`,
//!   `limits.min/max` of revolute joints and their `velocity` (angle/s), `acceleration`
//!   (angle/s²) and `jerk` (angle/s³) limits.
//! * `units.length` applies to every position and length: `mdh.a`, `mdh.d`, `xyz`, `com`,
//!   `local`, `radius`, the `offset` and `limits.min/max` of prismatic joints and their
//!   `velocity` (length/s), `acceleration` and `jerk` limits.
//! * Always SI whatever `units` says: `mass` (kg), `inertia` (kg·m², about the centre of
//!   mass, axes of the link frame), `limits.torque` (N·m; N for a prismatic joint),
//!   `limits.power` (W) and `gravity` (m/s², world frame).
//!
//! # Keys
//!
//! * `name` — the robot's name.
//! * `units = { angle, length }` — required, see above.
//! * `gravity = [gx, gy, gz]` — required, m/s² in the world frame.
//! * `significant_points = ["...", ...]` — required, at least one: names of the points γ
//!   whose motion the path metric d_s sums (thesis eq. 3.6); the last one is the
//!   end-effector point of d_e.
//! * `self_collision = [[i, j], ...]` — optional pairs of segment indices (0-based, in the
//!   order of `[[segments]]`) checked against each other for self-collision.
//! * `base = { xyz, rpy }` — optional pose world ← frame 0 (identity if absent).
//! * `tool = { xyz, rpy }` — optional pose frame n ← tool frame (identity if absent); the
//!   tool point is the tool frame's origin.
//! * `[[joints]]` — joints 1..=n in order: `name`, `type = "revolute" | "prismatic"`, and
//!   **either** `mdh = { alpha, a, d, theta }` — Craig's modified DH row
//!   `T(i-1 → i) = RotX(α[i-1]) · TransX(a[i-1]) · RotZ(θ[i]) · TransZ(d[i])` (DESIGN.md;
//!   the joint variable adds to θ or d) — **or** `origin = { xyz, rpy }` with an optional
//!   `offset`, giving `T(i-1 → i) = origin · Motion(q + offset)` where Motion rotates about
//!   or translates along the local z axis. `rpy` is URDF's roll-pitch-yaw,
//!   `R = RotZ(yaw) · RotY(pitch) · RotX(roll)`; `xyz` and `rpy` default to zeros.
//!   `limits = { min, max }` are required; `velocity`, `acceleration`, `jerk`, `torque` and
//!   `power` are optional (positive).
//! * `[[links]]` — one per joint, the body moved by that joint: `mass`, `com = [x, y, z]`
//!   in the link frame and `inertia` about the centre of mass, either a full matrix
//!   `[[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]` or a table
//!   `{ ixx, iyy, izz, ixy, ixz, iyz }` (`ixx`, `iyy`, `izz` required; the products of
//!   inertia default to 0). `links` must have as many entries as `joints`.
//! * `[[points]]` — named points `{ name, frame, local }`: `frame` 0 is the base frame,
//!   i = 1..=n the frame of link i; `local` is the position in that frame.
//! * `[[segments]]` — collision capsules `{ a, b, radius }` between two points named by
//!   `a` and `b` (the "wired model" of thesis §2.1; `a = b` makes a sphere), with an optional
//!   `link`: the name of the link the capsule belongs to (as in a URDF or SRDF), given for
//!   every segment or for none.
//!
//! # Example
//!
//! A two-joint planar arm (this text is parsed by the test suite):
//!
//! ```toml
//! name = "planar2"
//! units = { angle = "deg", length = "mm" }
//! gravity = [0.0, 0.0, -9.81]
//! significant_points = ["elbow", "tip"]
//! self_collision = []
//! base = { xyz = [0, 0, 500], rpy = [0, 0, 90] }
//! tool = { xyz = [300, 0, 0] }
//!
//! [[joints]]
//! name = "shoulder"
//! type = "revolute"
//! mdh = { alpha = 0, a = 0, d = 0, theta = 0 }
//! limits = { min = -170, max = 170, velocity = 180, acceleration = 720, torque = 50, power = 200 }
//!
//! [[joints]]
//! name = "elbow"
//! type = "revolute"
//! origin = { xyz = [400, 0, 0], rpy = [0, 0, 0] }
//! offset = 0
//! limits = { min = -150, max = 150, velocity = 180, jerk = 5000, torque = 20 }
//!
//! [[links]]
//! mass = 4.0
//! com = [200, 0, 0]
//! inertia = { ixx = 0.01, iyy = 0.06, izz = 0.06 }
//!
//! [[links]]
//! mass = 2.5
//! com = [150, 0, 0]
//! inertia = [[0.005, 0, 0], [0, 0.02, 0], [0, 0, 0.02]]
//!
//! [[points]]
//! name = "shoulder"
//! frame = 1
//! local = [0, 0, 0]
//!
//! [[points]]
//! name = "elbow"
//! frame = 2
//! local = [0, 0, 0]
//!
//! [[points]]
//! name = "tip"
//! frame = 2
//! local = [300, 0, 0]
//!
//! [[segments]]
//! a = "shoulder"
//! b = "elbow"
//! radius = 60
//!
//! [[segments]]
//! a = "elbow"
//! b = "tip"
//! radius = 40
//! ```
//!
//! The same structure in JSON uses the same keys (`{"name": "planar2", "units": {...},
//! "joints": [{...}], ...}`). [`to_robot_file`] writes a model back (in radians and metres);
//! `robots/puma560.toml` at the repository root reproduces [`crate::robots::puma560`].

use crate::error::{check_finite, Error, Result};
use crate::model::{Joint, JointKind, JointLimits, Link, Mdh, Model, NamedPoint, Pose, Segment};
use nalgebra::{Matrix3, Rotation3, Translation3, Vector3};
use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::Path;

/// The units a robot file states (strings are checked so that an error names the key).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// `"deg"` or `"rad"`.
    pub angle: String,
    /// `"m"` or `"mm"`.
    pub length: String,
}

/// A pose `{ xyz, rpy }` (lengths and angles in the file's units; rpy as in URDF).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    #[serde(default = "zeros3")]
    pub xyz: Vec<f64>,
    #[serde(default = "zeros3")]
    pub rpy: Vec<f64>,
}

fn zeros3() -> Vec<f64> {
    vec![0.0; 3]
}

/// A modified-DH row `{ alpha, a, d, theta }` (Craig; `α[i-1]`, `a[i-1]`, `d[i]`, `θ[i]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MdhSpec {
    pub alpha: f64,
    pub a: f64,
    pub d: f64,
    pub theta: f64,
}

/// Joint limits in the file's units (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    pub min: f64,
    pub max: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jerk: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power: Option<f64>,
}

/// One `[[joints]]` entry: either `mdh` or `origin` (+ optional `offset`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    pub name: String,
    /// `"revolute"` or `"prismatic"`.
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mdh: Option<MdhSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<PoseSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
    pub limits: LimitsSpec,
}

/// The six independent entries of a symmetric inertia tensor (products default to 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InertiaComponents {
    pub ixx: f64,
    pub iyy: f64,
    pub izz: f64,
    #[serde(default)]
    pub ixy: f64,
    #[serde(default)]
    pub ixz: f64,
    #[serde(default)]
    pub iyz: f64,
}

/// An inertia tensor about the centre of mass: a full 3×3 matrix (rows) or its components.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum InertiaSpec {
    Matrix(Vec<Vec<f64>>),
    Components(InertiaComponents),
}

impl<'de> Deserialize<'de> for InertiaSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = InertiaSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a 3×3 array of rows or a table { ixx, iyy, izz, ixy, ixz, iyz }")
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                seq: A,
            ) -> std::result::Result<Self::Value, A::Error> {
                Vec::<Vec<f64>>::deserialize(de::value::SeqAccessDeserializer::new(seq))
                    .map(InertiaSpec::Matrix)
            }
            fn visit_map<A: MapAccess<'de>>(
                self,
                map: A,
            ) -> std::result::Result<Self::Value, A::Error> {
                InertiaComponents::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(InertiaSpec::Components)
            }
        }
        d.deserialize_any(V)
    }
}

/// One `[[links]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// kg.
    pub mass: f64,
    /// Centre of mass in the link frame (file length unit).
    pub com: Vec<f64>,
    /// kg·m², about the centre of mass, link-frame axes.
    pub inertia: InertiaSpec,
}

/// One `[[points]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointSpec {
    pub name: String,
    pub frame: usize,
    pub local: Vec<f64>,
}

/// One `[[segments]]` entry: a capsule between two named points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentSpec {
    pub a: String,
    pub b: String,
    pub radius: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<String>,
}

/// The whole robot file as written (before unit conversion and validation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    pub name: String,
    pub units: Units,
    pub gravity: Vec<f64>,
    pub significant_points: Vec<String>,
    #[serde(default)]
    pub self_collision: Vec<Vec<usize>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<PoseSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tool: Option<PoseSpec>,
    pub joints: Vec<JointSpec>,
    pub links: Vec<LinkSpec>,
    #[serde(default)]
    pub points: Vec<PointSpec>,
    #[serde(default)]
    pub segments: Vec<SegmentSpec>,
}

/// Unit conversion factors of one file.
#[derive(Clone, Copy)]
struct Conv {
    deg: bool,
    mm: bool,
}

impl Conv {
    fn angle(self, v: f64) -> f64 {
        if self.deg {
            v * (std::f64::consts::PI / 180.0)
        } else {
            v
        }
    }
    fn length(self, v: f64) -> f64 {
        if self.mm {
            v / 1000.0
        } else {
            v
        }
    }
}

fn vec3(field: &str, v: &[f64]) -> Result<Vector3<f64>> {
    crate::error::check_vector(field, v, 3)?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// Roll-pitch-yaw as in URDF: `R = RotZ(yaw) · RotY(pitch) · RotX(roll)`.
pub fn rotation_from_rpy(rpy: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z)
}

/// The inverse of [`rotation_from_rpy`], accurate near pitch = ±90° (gimbal lock): the yaw
/// is taken first, and pitch and roll are read from `RotZ(yaw)ᵀ · R`, so that an imprecise
/// yaw is compensated by the roll.
pub fn rpy_from_rotation(r: &Rotation3<f64>) -> Vector3<f64> {
    let m = r.matrix();
    let yaw = m[(1, 0)].atan2(m[(0, 0)]);
    let mp = Rotation3::from_axis_angle(&Vector3::z_axis(), -yaw).matrix() * m;
    let pitch = (-mp[(2, 0)]).atan2(mp[(0, 0)]);
    let roll = (-mp[(1, 2)]).atan2(mp[(1, 1)]);
    Vector3::new(roll, pitch, yaw)
}

fn pose_from_spec(field: &str, p: &PoseSpec, c: Conv) -> Result<Pose> {
    let xyz = vec3(&format!("{field}.xyz"), &p.xyz)?.map(|v| c.length(v));
    let rpy = vec3(&format!("{field}.rpy"), &p.rpy)?.map(|v| c.angle(v));
    Ok(Pose::from_parts(
        Translation3::from(xyz),
        rotation_from_rpy(&rpy),
    ))
}

fn pose_to_spec(p: &Pose) -> PoseSpec {
    let t = p.translation.vector;
    let rpy = rpy_from_rotation(&p.rotation);
    PoseSpec {
        xyz: vec![t.x, t.y, t.z],
        rpy: vec![rpy.x, rpy.y, rpy.z],
    }
}

fn wrap(file: &str, e: Error) -> Error {
    match e {
        Error::Parse { .. } => e,
        other => Error::Parse {
            file: file.to_string(),
            message: other.to_string(),
        },
    }
}

impl RobotFile {
    /// Converts to SI units and radians, builds the [`Model`] and validates it. Errors are
    /// [`Error::Parse`] naming `file` and the key.
    pub fn to_model(&self, file: &str) -> Result<Model> {
        self.to_model_inner().map_err(|e| wrap(file, e))
    }

    fn to_model_inner(&self) -> Result<Model> {
        let deg = match self.units.angle.as_str() {
            "deg" => true,
            "rad" => false,
            other => {
                return Err(Error::invalid(
                    "units.angle",
                    format!("\"{other}\""),
                    "must be \"deg\" or \"rad\"",
                ))
            }
        };
        let mm = match self.units.length.as_str() {
            "mm" => true,
            "m" => false,
            other => {
                return Err(Error::invalid(
                    "units.length",
                    format!("\"{other}\""),
                    "must be \"m\" or \"mm\"",
                ))
            }
        };
        let c = Conv { deg, mm };
        if self.links.len() != self.joints.len() {
            return Err(Error::WrongLength {
                field: "links (one per joint)".into(),
                expected: self.joints.len(),
                got: self.links.len(),
            });
        }
        let mut joints = Vec::with_capacity(self.joints.len());
        for (i, j) in self.joints.iter().enumerate() {
            let f = |k: &str| format!("joints[{i}] ({}).{k}", j.name);
            let kind = match j.kind.as_str() {
                "revolute" => JointKind::Revolute,
                "prismatic" => JointKind::Prismatic,
                other => {
                    return Err(Error::invalid(
                        f("type"),
                        format!("\"{other}\""),
                        "must be \"revolute\" or \"prismatic\"",
                    ))
                }
            };
            // Joint-space quantities: angles for revolute joints, lengths for prismatic ones.
            let q = |v: f64| match kind {
                JointKind::Revolute => c.angle(v),
                JointKind::Prismatic => c.length(v),
            };
            let l = &j.limits;
            check_finite(&f("limits.min"), l.min)?;
            check_finite(&f("limits.max"), l.max)?;
            if l.min > l.max {
                return Err(Error::invalid(
                    f("limits"),
                    format!("min {} > max {}", l.min, l.max),
                    "min must not exceed max",
                ));
            }
            let opt = |k: &str, v: Option<f64>, conv: bool| -> Result<Option<f64>> {
                match v {
                    None => Ok(None),
                    Some(v) => {
                        check_finite(&f(&format!("limits.{k}")), v)?;
                        Ok(Some(if conv { q(v) } else { v }))
                    }
                }
            };
            let limits = JointLimits {
                min: q(l.min),
                max: q(l.max),
                velocity: opt("velocity", l.velocity, true)?,
                acceleration: opt("acceleration", l.acceleration, true)?,
                jerk: opt("jerk", l.jerk, true)?,
                torque: opt("torque", l.torque, false)?,
                power: opt("power", l.power, false)?,
            };
            let joint = match (&j.mdh, &j.origin) {
                (Some(m), None) => {
                    if j.offset.is_some() {
                        return Err(Error::invalid(
                            f("offset"),
                            j.offset.unwrap_or_default(),
                            "a joint given by `mdh` takes its offset from mdh.theta \
                             (revolute) or mdh.d (prismatic); remove `offset`",
                        ));
                    }
                    for (k, v) in [
                        ("alpha", m.alpha),
                        ("a", m.a),
                        ("d", m.d),
                        ("theta", m.theta),
                    ] {
                        check_finite(&f(&format!("mdh.{k}")), v)?;
                    }
                    Joint::from_mdh(
                        j.name.clone(),
                        kind,
                        Mdh {
                            alpha: c.angle(m.alpha),
                            a: c.length(m.a),
                            d: c.length(m.d),
                            theta: c.angle(m.theta),
                        },
                        limits,
                    )
                }
                (None, Some(o)) => {
                    let origin = pose_from_spec(&f("origin"), o, c)?;
                    let offset = check_finite(&f("offset"), j.offset.unwrap_or(0.0))?;
                    Joint {
                        name: j.name.clone(),
                        kind,
                        origin,
                        offset: q(offset),
                        mdh: None,
                        limits,
                    }
                }
                (Some(_), Some(_)) => {
                    return Err(Error::invalid(
                        f("mdh/origin"),
                        "both given",
                        "give either `mdh` or `origin`, not both",
                    ))
                }
                (None, None) => {
                    return Err(Error::invalid(
                        f("mdh/origin"),
                        "neither given",
                        "give either `mdh = {alpha, a, d, theta}` or `origin = {xyz, rpy}`",
                    ))
                }
            };
            joints.push(joint);
        }
        let mut links = Vec::with_capacity(self.links.len());
        for (i, l) in self.links.iter().enumerate() {
            let f = |k: &str| format!("links[{i}].{k}");
            check_finite(&f("mass"), l.mass)?;
            let com = vec3(&f("com"), &l.com)?.map(|v| c.length(v));
            let inertia = match &l.inertia {
                InertiaSpec::Matrix(rows) => {
                    if rows.len() != 3 {
                        return Err(Error::WrongLength {
                            field: f("inertia"),
                            expected: 3,
                            got: rows.len(),
                        });
                    }
                    let mut m = Matrix3::zeros();
                    for (r, row) in rows.iter().enumerate() {
                        let v = vec3(&f(&format!("inertia[{r}]")), row)?;
                        m.set_row(r, &v.transpose());
                    }
                    m
                }
                InertiaSpec::Components(k) => {
                    for (n, v) in [
                        ("ixx", k.ixx),
                        ("iyy", k.iyy),
                        ("izz", k.izz),
                        ("ixy", k.ixy),
                        ("ixz", k.ixz),
                        ("iyz", k.iyz),
                    ] {
                        check_finite(&f(&format!("inertia.{n}")), v)?;
                    }
                    Matrix3::new(
                        k.ixx, k.ixy, k.ixz, k.ixy, k.iyy, k.iyz, k.ixz, k.iyz, k.izz,
                    )
                }
            };
            links.push(Link {
                mass: l.mass,
                com,
                inertia,
            });
        }
        let mut points = Vec::with_capacity(self.points.len());
        for (i, p) in self.points.iter().enumerate() {
            let local =
                vec3(&format!("points[{i}] ({}).local", p.name), &p.local)?.map(|v| c.length(v));
            points.push(NamedPoint {
                name: p.name.clone(),
                frame: p.frame,
                local,
            });
        }
        let find = |field: String, name: &str| -> Result<usize> {
            points.iter().position(|p| p.name == name).ok_or_else(|| {
                Error::invalid(field, format!("\"{name}\""), "no point of that name")
            })
        };
        let mut segments = Vec::with_capacity(self.segments.len());
        for (i, s) in self.segments.iter().enumerate() {
            let a = find(format!("segments[{i}].a"), &s.a)?;
            let b = find(format!("segments[{i}].b"), &s.b)?;
            let radius = check_finite(&format!("segments[{i}].radius"), s.radius)?;
            if radius <= 0.0 {
                return Err(Error::invalid(
                    format!("segments[{i}].radius"),
                    radius,
                    "must be positive",
                ));
            }
            segments.push(Segment {
                a,
                b,
                radius: c.length(radius),
            });
        }
        let named = self.segments.iter().filter(|s| s.link.is_some()).count();
        let segment_links = if named == 0 {
            Vec::new()
        } else {
            let mut names = Vec::with_capacity(self.segments.len());
            for (i, s) in self.segments.iter().enumerate() {
                match &s.link {
                    Some(l) => names.push(l.clone()),
                    None => {
                        return Err(Error::invalid(
                            format!("segments[{i}].link"),
                            "(absent)",
                            format!(
                                "{named} of {} segments name their link: name it for every \
                                 segment or for none",
                                self.segments.len()
                            ),
                        ))
                    }
                }
            }
            names
        };
        let mut self_collision_pairs = Vec::with_capacity(self.self_collision.len());
        for (i, p) in self.self_collision.iter().enumerate() {
            if p.len() != 2 {
                return Err(Error::WrongLength {
                    field: format!("self_collision[{i}]"),
                    expected: 2,
                    got: p.len(),
                });
            }
            self_collision_pairs.push((p[0], p[1]));
        }
        if self.significant_points.is_empty() {
            return Err(Error::invalid(
                "significant_points",
                "[]",
                "name at least one point (the last is the end-effector)",
            ));
        }
        let significant_points = self
            .significant_points
            .iter()
            .enumerate()
            .map(|(i, n)| find(format!("significant_points[{i}]"), n))
            .collect::<Result<Vec<_>>>()?;
        let base = match &self.base {
            Some(p) => pose_from_spec("base", p, c)?,
            None => Pose::identity(),
        };
        let tool = match &self.tool {
            Some(p) => pose_from_spec("tool", p, c)?,
            None => Pose::identity(),
        };
        let gravity = vec3("gravity", &self.gravity)?;
        let model = Model {
            name: self.name.clone(),
            joints,
            links,
            points,
            segments,
            self_collision_pairs,
            segment_links,
            base,
            tool,
            gravity,
            significant_points,
        };
        model.validate()?;
        Ok(model)
    }
}

/// Writes a model as a robot file in radians and metres. Joints built from a modified-DH
/// row (whose origin still matches it) are written as `mdh`, others as `origin` + `offset`;
/// inertias as their six components. [`RobotFile::to_model`] of the result equals `model`
/// up to rounding (≈1e-15).
pub fn to_robot_file(model: &Model) -> RobotFile {
    let joints = model
        .joints
        .iter()
        .map(|j| {
            let l = &j.limits;
            let limits = LimitsSpec {
                min: l.min,
                max: l.max,
                velocity: l.velocity,
                acceleration: l.acceleration,
                jerk: l.jerk,
                torque: l.torque,
                power: l.power,
            };
            let kind = match j.kind {
                JointKind::Revolute => "revolute",
                JointKind::Prismatic => "prismatic",
            }
            .to_string();
            let mdh_ok = j.mdh.filter(|m| {
                let r = Joint::from_mdh(j.name.clone(), j.kind, *m, j.limits);
                (r.origin.to_homogeneous() - j.origin.to_homogeneous()).amax() <= 1e-14
                    && r.offset == j.offset
            });
            match mdh_ok {
                Some(m) => JointSpec {
                    name: j.name.clone(),
                    kind,
                    mdh: Some(MdhSpec {
                        alpha: m.alpha,
                        a: m.a,
                        d: m.d,
                        theta: m.theta,
                    }),
                    origin: None,
                    offset: None,
                    limits,
                },
                None => JointSpec {
                    name: j.name.clone(),
                    kind,
                    mdh: None,
                    origin: Some(pose_to_spec(&j.origin)),
                    offset: (j.offset != 0.0).then_some(j.offset),
                    limits,
                },
            }
        })
        .collect();
    let links = model
        .links
        .iter()
        .map(|l| {
            let i = &l.inertia;
            let symmetric =
                i[(0, 1)] == i[(1, 0)] && i[(0, 2)] == i[(2, 0)] && i[(1, 2)] == i[(2, 1)];
            let inertia = if symmetric {
                InertiaSpec::Components(InertiaComponents {
                    ixx: i[(0, 0)],
                    iyy: i[(1, 1)],
                    izz: i[(2, 2)],
                    ixy: i[(0, 1)],
                    ixz: i[(0, 2)],
                    iyz: i[(1, 2)],
                })
            } else {
                InertiaSpec::Matrix(
                    (0..3)
                        .map(|r| (0..3).map(|c| i[(r, c)]).collect())
                        .collect(),
                )
            };
            LinkSpec {
                mass: l.mass,
                com: l.com.iter().copied().collect(),
                inertia,
            }
        })
        .collect();
    let points = model
        .points
        .iter()
        .map(|p| PointSpec {
            name: p.name.clone(),
            frame: p.frame,
            local: p.local.iter().copied().collect(),
        })
        .collect();
    let pname = |i: usize| {
        model
            .points
            .get(i)
            .map(|p| p.name.clone())
            .unwrap_or_else(|| format!("#{i}"))
    };
    let segments = model
        .segments
        .iter()
        .enumerate()
        .map(|(i, s)| SegmentSpec {
            a: pname(s.a),
            b: pname(s.b),
            radius: s.radius,
            link: model.segment_link(i).map(str::to_string),
        })
        .collect();
    RobotFile {
        name: model.name.clone(),
        units: Units {
            angle: "rad".into(),
            length: "m".into(),
        },
        gravity: model.gravity.iter().copied().collect(),
        significant_points: model.significant_points.iter().map(|&i| pname(i)).collect(),
        self_collision: model
            .self_collision_pairs
            .iter()
            .map(|&(a, b)| vec![a, b])
            .collect(),
        base: (model.base != Pose::identity()).then(|| pose_to_spec(&model.base)),
        tool: (model.tool != Pose::identity()).then(|| pose_to_spec(&model.tool)),
        joints,
        links,
        points,
        segments,
    }
}

/// Parses a TOML robot file; `file` labels error messages (usually the path).
pub fn parse_robot_toml(text: &str, file: &str) -> Result<Model> {
    let rf: RobotFile = toml::from_str(text).map_err(|e| Error::Parse {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    rf.to_model(file)
}

/// Parses a JSON robot file; `file` labels error messages (usually the path).
pub fn parse_robot_json(text: &str, file: &str) -> Result<Model> {
    let rf: RobotFile = serde_json::from_str(text).map_err(|e| Error::Parse {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    rf.to_model(file)
}

#[derive(Clone, Copy)]
enum Format {
    Toml,
    Json,
}

fn format_of(path: &Path) -> Result<Format> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("toml") => Ok(Format::Toml),
        Some("json") => Ok(Format::Json),
        _ => Err(Error::invalid(
            "path",
            path.display(),
            "a robot file must end in .toml or .json",
        )),
    }
}

/// Loads a robot file, TOML or JSON by its extension (`.toml`, `.json`).
pub fn load_robot_file(path: impl AsRef<Path>) -> Result<Model> {
    let path = path.as_ref();
    let format = format_of(path)?;
    let text = crate::fsio::read_input(path)?;
    let label = path.display().to_string();
    match format {
        Format::Toml => parse_robot_toml(&text, &label),
        Format::Json => parse_robot_json(&text, &label),
    }
}

/// The model as TOML robot file text (radians and metres).
pub fn to_robot_toml(model: &Model) -> Result<String> {
    toml::to_string(&to_robot_file(model)).map_err(|e| Error::Parse {
        file: format!("<{} as TOML>", model.name),
        message: e.to_string(),
    })
}

/// The model as JSON robot file text (radians and metres).
pub fn to_robot_json(model: &Model) -> Result<String> {
    serde_json::to_string_pretty(&to_robot_file(model)).map_err(|e| Error::Parse {
        file: format!("<{} as JSON>", model.name),
        message: e.to_string(),
    })
}

/// Writes the model to `path`, TOML or JSON by its extension (atomically,
/// [`crate::fsio::write_atomic`]).
pub fn save_robot_file(model: &Model, path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    let text = match format_of(path)? {
        Format::Toml => to_robot_toml(model)?,
        Format::Json => to_robot_json(model)?,
    };
    crate::fsio::write_atomic_bytes(path, text.as_bytes())
}
