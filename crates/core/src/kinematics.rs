//! Forward kinematics, named points and Jacobians (thesis §2.2.2, eq. 2.1–2.5).
//!
//! All functions take the immutable [`Model`] and a reusable per-thread [`Data`] and
//! allocate nothing.

use crate::error::{check_vector, Result};
use crate::model::{JointKind, Model, Pose};
use nalgebra::{Matrix3, Point3, Vector3, Vector6};

/// Per-thread kinematics data: the world frames of all links and the world
/// positions of all named points, filled by [`forward`].
#[derive(Debug, Clone)]
pub struct Data {
    /// World frames: `frames[0]` is the base frame 0, `frames[i]` the frame of link i.
    pub frames: Vec<Pose>,
    /// World positions of [`Model::points`], same order.
    pub points: Vec<Point3<f64>>,
    /// World pose of the tool frame.
    pub tool: Pose,
    /// Workspace of [`crate::collision::motion_is_free`] (speed and clearance bounds per
    /// segment and self-collision pair).
    pub(crate) motion: Vec<f64>,
}

impl Data {
    /// Allocates data sized for `model`.
    pub fn new(model: &Model) -> Self {
        Data {
            frames: vec![Pose::identity(); model.dof() + 1],
            points: vec![Point3::origin(); model.points.len()],
            tool: Pose::identity(),
            motion: vec![0.0; 2 * (model.segments.len() + model.self_collision_pairs.len())],
        }
    }
}

/// Checked forward kinematics: validates `q` (length, finite values), then calls
/// [`forward_unchecked`].
pub fn forward(model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
    check_vector("q", q, model.dof())?;
    forward_unchecked(model, data, q);
    Ok(())
}

/// One joint of the chain (eq. 2.1 of the Modified-DH convention, general origins): the frame
/// `(rot, pos)` of the previous link moves to the next one, through the joint's fixed origin
/// `(o_rot, o_trans)` and its value `v` (a rotation about, or a translation along, local z).
#[inline(always)]
pub(crate) fn joint_step(
    rot: &mut Matrix3<f64>,
    pos: &mut Vector3<f64>,
    o_rot: &Matrix3<f64>,
    o_trans: &Vector3<f64>,
    kind: JointKind,
    v: f64,
) {
    *pos += *rot * o_trans;
    let r = *rot * o_rot;
    match kind {
        JointKind::Revolute => {
            // r · RotZ(v): only the first two columns mix.
            let (s, c) = v.sin_cos();
            let c0 = r.column(0).into_owned();
            let c1 = r.column(1).into_owned();
            *rot = Matrix3::from_columns(&[
                c0 * c + c1 * s,
                c1 * c - c0 * s,
                r.column(2).into_owned(),
            ]);
        }
        JointKind::Prismatic => {
            *rot = r;
            *pos += rot.column(2) * v;
        }
    }
}

/// Forward kinematics: world frames of every link (the product of the eq. 2.1 transforms),
/// every named point (eq. 2.4) and the tool pose. `q.len()` must equal the model's dof.
#[inline]
pub fn forward_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    debug_assert_eq!(q.len(), model.dof());
    let mut rot: Matrix3<f64> = *model.base.rotation.matrix();
    let mut pos: Vector3<f64> = model.base.translation.vector;
    data.frames[0] = model.base;
    for (i, joint) in model.joints.iter().enumerate() {
        joint_step(
            &mut rot,
            &mut pos,
            joint.origin.rotation.matrix(),
            &joint.origin.translation.vector,
            joint.kind,
            q[i] + joint.offset,
        );
        data.frames[i + 1] =
            Pose::from_parts(pos.into(), nalgebra::Rotation3::from_matrix_unchecked(rot));
    }
    for (k, p) in model.points.iter().enumerate() {
        let f = &data.frames[p.frame];
        data.points[k] = Point3::from(f.rotation * p.local + f.translation.vector);
    }
    data.tool = data.frames[model.dof()] * model.tool;
}

/// World position of the tool point (origin of the tool frame) after [`forward`].
#[inline]
pub fn tool_point(data: &Data) -> Point3<f64> {
    Point3::from(data.tool.translation.vector)
}

/// Jacobian ∂p/∂q of a world point `p` rigidly attached to frame `frame`, after [`forward`]
/// (eq. 2.5: column j is z_j × (p − o_j) for a revolute joint j ≤ frame, z_j for a
/// prismatic one, zero for joints beyond the point's frame). `out` has dof entries.
#[inline]
pub fn jacobian_of_point(
    model: &Model,
    data: &Data,
    frame: usize,
    p: &Point3<f64>,
    out: &mut [Vector3<f64>],
) {
    debug_assert_eq!(out.len(), model.dof());
    for (j, col) in out.iter_mut().enumerate() {
        if j < frame {
            let f = &data.frames[j + 1];
            let z = f.rotation.matrix().column(2).into_owned();
            *col = match model.joints[j].kind {
                JointKind::Revolute => z.cross(&(p.coords - f.translation.vector)),
                JointKind::Prismatic => z,
            };
        } else {
            *col = Vector3::zeros();
        }
    }
}

/// Jacobian ∂p/∂q of the named point `point` (index into [`Model::points`]), eq. 2.5.
#[inline]
pub fn point_jacobian(model: &Model, data: &Data, point: usize, out: &mut [Vector3<f64>]) {
    let frame = model.points[point].frame;
    let p = data.points[point];
    jacobian_of_point(model, data, frame, &p, out);
}

/// Geometric Jacobian of the tool frame: column j is (linear velocity; angular velocity)
/// of the tool for a unit rate of joint j, in world coordinates.
#[inline]
pub fn tool_jacobian(model: &Model, data: &Data, out: &mut [Vector6<f64>]) {
    debug_assert_eq!(out.len(), model.dof());
    let p = data.tool.translation.vector;
    for (j, col) in out.iter_mut().enumerate() {
        let f = &data.frames[j + 1];
        let z = f.rotation.matrix().column(2).into_owned();
        let (lin, ang) = match model.joints[j].kind {
            JointKind::Revolute => (z.cross(&(p - f.translation.vector)), z),
            JointKind::Prismatic => (z, Vector3::zeros()),
        };
        *col = Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z);
    }
}
