//! The immutable robot model: a serial chain of joints in Craig's modified
//! Denavit–Hartenberg convention (thesis §2.2.1), link inertias, and the wired collision
//! model of significant and interesting points joined by capsules (thesis §2.1).
//!
//! A model never changes once built; per-thread scratch memory lives in the `Data` types
//! of [`crate::kinematics`] and [`crate::dynamics`] (Pinocchio's model/data split).

use crate::error::{check_finite, Error, Result};
use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

/// Homogeneous rigid transform used throughout pumaga (rotation stored as a matrix).
pub type Pose = IsometryMatrix3<f64>;

/// What a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// Rotation about the joint frame's z axis by `q + offset` (θ in DH terms).
    Revolute,
    /// Translation along the joint frame's z axis by `q + offset` (d in DH terms).
    Prismatic,
}

/// One row of a modified-DH table (Craig 2005; thesis Table A.1):
/// `T(i-1 → i) = RotX(alpha) · TransX(a) · RotZ(theta) · TransZ(d)`, where `alpha` and `a`
/// are α[i-1] and a[i-1] and the joint variable adds to `theta` (revolute) or `d` (prismatic).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Mdh {
    /// α[i-1] in radians.
    pub alpha: f64,
    /// a[i-1] in metres.
    pub a: f64,
    /// d[i] in metres (the offset of a prismatic joint).
    pub d: f64,
    /// θ[i] in radians (the offset of a revolute joint).
    pub theta: f64,
}

/// Position limits and the optional kinematic and dynamic limits of a joint (SI units:
/// rad or m, per second, per second², per second³, N·m or N, W).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    pub min: f64,
    pub max: f64,
    pub velocity: Option<f64>,
    pub acceleration: Option<f64>,
    pub jerk: Option<f64>,
    pub torque: Option<f64>,
    pub power: Option<f64>,
}

impl JointLimits {
    /// Position limits only.
    pub fn position(min: f64, max: f64) -> Self {
        JointLimits {
            min,
            max,
            velocity: None,
            acceleration: None,
            jerk: None,
            torque: None,
            power: None,
        }
    }

    /// True when `q` lies within `[min, max]`.
    pub fn contains(&self, q: f64) -> bool {
        q >= self.min && q <= self.max
    }
}

/// A joint: a fixed transform from the previous frame followed by the joint motion.
///
/// `T(i-1 → i) = origin · Motion(q + offset)`, with `Motion` a rotation about (revolute) or
/// a translation along (prismatic) the local z axis. A modified-DH row is the special case
/// built by [`Joint::from_mdh`]; URDF joints use a general `origin`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Fixed transform from frame i-1 to the joint frame before its motion.
    pub origin: Pose,
    /// Constant added to the joint variable (θ for revolute, d for prismatic joints).
    pub offset: f64,
    /// The modified-DH row this joint was built from, if any (used by the closed-form IK).
    pub mdh: Option<Mdh>,
    pub limits: JointLimits,
}

impl Joint {
    /// Builds a joint from a modified-DH row (Craig's convention, DESIGN.md).
    pub fn from_mdh(
        name: impl Into<String>,
        kind: JointKind,
        mdh: Mdh,
        limits: JointLimits,
    ) -> Self {
        let rot = |axis: nalgebra::Unit<Vector3<f64>>, angle: f64| {
            Pose::from_parts(
                Translation3::identity(),
                Rotation3::from_axis_angle(&axis, angle),
            )
        };
        let trans =
            |x: f64, z: f64| Pose::from_parts(Translation3::new(x, 0.0, z), Rotation3::identity());
        let (origin, offset) = match kind {
            // RotZ(θ) and TransZ(d) commute, so d moves into the fixed part.
            JointKind::Revolute => (
                rot(Vector3::x_axis(), mdh.alpha) * trans(mdh.a, 0.0) * trans(0.0, mdh.d),
                mdh.theta,
            ),
            JointKind::Prismatic => (
                rot(Vector3::x_axis(), mdh.alpha)
                    * trans(mdh.a, 0.0)
                    * rot(Vector3::z_axis(), mdh.theta),
                mdh.d,
            ),
        };
        Joint {
            name: name.into(),
            kind,
            origin,
            offset,
            mdh: Some(mdh),
            limits,
        }
    }

    /// The transform `T(i-1 → i)` at joint value `q`.
    pub fn transform(&self, q: f64) -> Pose {
        let v = q + self.offset;
        match self.kind {
            JointKind::Revolute => {
                self.origin
                    * Pose::from_parts(
                        Translation3::identity(),
                        Rotation3::from_axis_angle(&Vector3::z_axis(), v),
                    )
            }
            JointKind::Prismatic => {
                self.origin
                    * Pose::from_parts(Translation3::new(0.0, 0.0, v), Rotation3::identity())
            }
        }
    }
}

/// Mass properties of a link, expressed in the link's own frame i (thesis Tables A.2, A.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in frame i, metres.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, axes of frame i, kg·m².
    pub inertia: Matrix3<f64>,
}

impl Link {
    /// A massless link.
    pub fn massless() -> Self {
        Link {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }
}

/// A named point fixed to a frame: a significant point γ or an interesting point λ
/// (thesis §2.1, Table A.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NamedPoint {
    pub name: String,
    /// Frame index: 0 is the base frame, i = 1..=dof the frame of link i.
    pub frame: usize,
    /// Position in that frame, metres.
    pub local: Vector3<f64>,
}

/// A collision capsule of the robot: the segment between two named points, grown by
/// `radius` (the "wired model" of thesis §2.1). Equal endpoints make a sphere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Index into [`Model::points`] of the first endpoint.
    pub a: usize,
    /// Index into [`Model::points`] of the second endpoint.
    pub b: usize,
    /// Capsule radius, metres (> 0).
    pub radius: f64,
}

/// An immutable serial-chain robot model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Model {
    pub name: String,
    /// Joints 1..=dof (index 0 is joint 1).
    pub joints: Vec<Joint>,
    /// Links 1..=dof, same indexing as `joints`.
    pub links: Vec<Link>,
    /// Significant and interesting points.
    pub points: Vec<NamedPoint>,
    /// Collision capsules between points.
    pub segments: Vec<Segment>,
    /// Pairs of segment indices checked for self-collision (non-adjacent segments).
    pub self_collision_pairs: Vec<(usize, usize)>,
    /// Per segment, the name of the link (URDF link, SRDF name) whose collision geometry it
    /// models; empty when the model does not say (the built-in Puma). A link folded into
    /// another by a fixed joint keeps its own name.
    pub segment_links: Vec<String>,
    /// World ← frame 0.
    pub base: Pose,
    /// Frame dof ← tool frame. The tool point is the origin of the tool frame.
    pub tool: Pose,
    /// Gravity acceleration in the world frame, m/s².
    pub gravity: Vector3<f64>,
    /// Indices of the significant points γ whose motion the path metric d_s sums (eq. 3.6);
    /// the last one is the end-effector point of d_e.
    pub significant_points: Vec<usize>,
}

impl Model {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The link name of segment `i` ([`Model::segment_links`]), if the model names links.
    pub fn segment_link(&self, i: usize) -> Option<&str> {
        self.segment_links.get(i).map(String::as_str)
    }

    /// Index of the point called `name`.
    pub fn point_index(&self, name: &str) -> Option<usize> {
        self.points.iter().position(|p| p.name == name)
    }

    /// Lower and upper position limits as two vectors.
    pub fn position_limits(&self) -> (Vec<f64>, Vec<f64>) {
        (
            self.joints.iter().map(|j| j.limits.min).collect(),
            self.joints.iter().map(|j| j.limits.max).collect(),
        )
    }

    /// True when every joint value lies within its position limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.dof()
            && self
                .joints
                .iter()
                .zip(q)
                .all(|(j, &v)| j.limits.contains(v))
    }

    /// An upper bound on the distance from the base frame's origin of any point of the
    /// robot's capsules in any configuration within the joint limits: the lengths of the
    /// joint offsets summed along the chain (a prismatic joint adds its largest travel), plus
    /// the point's offset in its frame and the capsule's radius. 0 without capsules.
    pub fn reach(&self) -> f64 {
        let mut to_frame = Vec::with_capacity(self.joints.len() + 1);
        to_frame.push(0.0);
        let mut sum = 0.0;
        for j in &self.joints {
            sum += j.origin.translation.vector.norm();
            if j.kind == JointKind::Prismatic {
                sum += (j.limits.min + j.offset)
                    .abs()
                    .max((j.limits.max + j.offset).abs());
            }
            to_frame.push(sum);
        }
        let point = |i: usize| {
            self.points.get(i).map_or(f64::INFINITY, |p| {
                to_frame.get(p.frame).copied().unwrap_or(f64::INFINITY) + p.local.norm()
            })
        };
        self.segments
            .iter()
            .map(|s| point(s.a).max(point(s.b)) + s.radius)
            .fold(0.0, f64::max)
    }

    /// Checks every field; the error names the offending field and value.
    pub fn validate(&self) -> Result<()> {
        let n = self.dof();
        if n == 0 {
            return Err(Error::invalid(
                "joints",
                0,
                "a robot needs at least one joint",
            ));
        }
        if self.links.len() != n {
            return Err(Error::WrongLength {
                field: "links".into(),
                expected: n,
                got: self.links.len(),
            });
        }
        for (i, j) in self.joints.iter().enumerate() {
            let f = |k: &str| format!("joints[{i}] ({}).{k}", j.name);
            check_pose(&f("origin"), &j.origin)?;
            check_finite(&f("offset"), j.offset)?;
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
            for (k, v) in [
                ("velocity", l.velocity),
                ("acceleration", l.acceleration),
                ("jerk", l.jerk),
                ("torque", l.torque),
                ("power", l.power),
            ] {
                if let Some(v) = v {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(Error::invalid(
                            f(&format!("limits.{k}")),
                            v,
                            "must be a positive finite number",
                        ));
                    }
                }
            }
        }
        for (i, l) in self.links.iter().enumerate() {
            let f = |k: &str| format!("links[{i}].{k}");
            if !(l.mass.is_finite() && l.mass >= 0.0) {
                return Err(Error::invalid(
                    f("mass"),
                    l.mass,
                    "must be a finite number ≥ 0",
                ));
            }
            for k in 0..3 {
                check_finite(&f(&format!("com[{k}]")), l.com[k])?;
            }
            check_inertia(&f("inertia"), &l.inertia)?;
        }
        for (i, p) in self.points.iter().enumerate() {
            if p.frame > n {
                return Err(Error::invalid(
                    format!("points[{i}] ({}).frame", p.name),
                    p.frame,
                    format!("frames are 0..={n}"),
                ));
            }
            for k in 0..3 {
                check_finite(&format!("points[{i}] ({}).local[{k}]", p.name), p.local[k])?;
            }
            if self.points[..i].iter().any(|q| q.name == p.name) {
                return Err(Error::invalid(
                    format!("points[{i}].name"),
                    &p.name,
                    "duplicate point name",
                ));
            }
        }
        let np = self.points.len();
        for (i, s) in self.segments.iter().enumerate() {
            for (k, idx) in [("a", s.a), ("b", s.b)] {
                if idx >= np {
                    return Err(Error::invalid(
                        format!("segments[{i}].{k}"),
                        idx,
                        format!("there are {np} points"),
                    ));
                }
            }
            if !(s.radius.is_finite() && s.radius > 0.0) {
                return Err(Error::invalid(
                    format!("segments[{i}].radius"),
                    s.radius,
                    "must be a positive finite number",
                ));
            }
        }
        let ns = self.segments.len();
        if !self.segment_links.is_empty() {
            if self.segment_links.len() != ns {
                return Err(Error::WrongLength {
                    field: "segment_links (one per segment, or none)".into(),
                    expected: ns,
                    got: self.segment_links.len(),
                });
            }
            if let Some(i) = self.segment_links.iter().position(|l| l.is_empty()) {
                return Err(Error::invalid(
                    format!("segment_links[{i}]"),
                    "\"\"",
                    "a link name must not be empty",
                ));
            }
        }
        for (i, &(a, b)) in self.self_collision_pairs.iter().enumerate() {
            if a >= ns || b >= ns || a == b {
                return Err(Error::invalid(
                    format!("self_collision_pairs[{i}]"),
                    format!("({a}, {b})"),
                    format!("needs two different segments of 0..{ns}"),
                ));
            }
        }
        for (i, &p) in self.significant_points.iter().enumerate() {
            if p >= np {
                return Err(Error::invalid(
                    format!("significant_points[{i}]"),
                    p,
                    format!("there are {np} points"),
                ));
            }
        }
        check_pose("base", &self.base)?;
        check_pose("tool", &self.tool)?;
        for k in 0..3 {
            check_finite(&format!("gravity[{k}]"), self.gravity[k])?;
        }
        Ok(())
    }
}

fn check_pose(field: &str, p: &Pose) -> Result<()> {
    for k in 0..3 {
        check_finite(
            &format!("{field}.translation[{k}]"),
            p.translation.vector[k],
        )?;
    }
    let m = p.rotation.matrix();
    if m.iter().any(|v| !v.is_finite()) {
        return Err(Error::invalid(
            format!("{field}.rotation"),
            "non-finite",
            "must be finite",
        ));
    }
    let err = (m.transpose() * m - Matrix3::identity()).norm();
    if err > 1e-6 || (m.determinant() - 1.0).abs() > 1e-6 {
        return Err(Error::invalid(
            format!("{field}.rotation"),
            format!("{m:?}"),
            "must be a proper rotation",
        ));
    }
    Ok(())
}

/// An inertia tensor about the centre of mass must be symmetric, positive semi-definite and
/// satisfy the triangle inequalities of its principal moments.
fn check_inertia(field: &str, i: &Matrix3<f64>) -> Result<()> {
    if i.iter().any(|v| !v.is_finite()) {
        return Err(Error::invalid(field, format!("{i:?}"), "must be finite"));
    }
    let scale = i.norm().max(1e-12);
    if (i - i.transpose()).norm() > 1e-9 * scale {
        return Err(Error::invalid(field, format!("{i:?}"), "must be symmetric"));
    }
    let eig = i.symmetric_eigenvalues();
    let tol = 1e-9 * scale;
    if eig.iter().any(|&e| e < -tol) {
        return Err(Error::invalid(
            field,
            format!("{i:?}"),
            "must be positive semi-definite",
        ));
    }
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    if a + b < c - tol || a + c < b - tol || b + c < a - tol {
        return Err(Error::invalid(
            field,
            format!("{i:?}"),
            "principal moments violate the triangle inequality",
        ));
    }
    Ok(())
}
