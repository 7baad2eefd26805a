//! Start, goal and knot configurations of a scenario: joint values in the file's units, or
//! a tool pose solved by inverse kinematics (closed form for the Puma 560, numerical
//! otherwise), checked against the joint limits.

use super::schema::ConfigSpec;
use super::units::{fmt_num, point, Units};
use pumaga_core::error::check_vector;
use pumaga_core::ik::{self, IkScratch, NumIkOptions, PumaIk};
use pumaga_core::nalgebra::{Translation3, Vector3};
use pumaga_core::robot_file::rotation_from_rpy;
use pumaga_core::{Error, Model, Pose, Result};

/// A configuration in file units → radians / metres, checked against the joint limits.
pub(super) fn configuration(field: &str, q: &[f64], model: &Model, u: &Units) -> Result<Vec<f64>> {
    check_vector(field, q, model.dof())?;
    let mut out = Vec::with_capacity(q.len());
    for (i, (j, &v)) in model.joints.iter().zip(q).enumerate() {
        let s = u.joint(j.kind);
        let x = v * s;
        if !j.limits.contains(x) {
            return Err(Error::invalid(
                format!("{field}[{i}]"),
                format!("{v} {}", u.joint_name(j.kind)),
                format!(
                    "outside the limits [{}, {}] {} of joint {}",
                    fmt_num(j.limits.min / s),
                    fmt_num(j.limits.max / s),
                    u.joint_name(j.kind),
                    j.name
                ),
            ));
        }
        out.push(x);
    }
    Ok(out)
}

/// A configuration given as joint values or as a tool pose (solved by IK).
pub(super) fn config(key: &str, c: &ConfigSpec, model: &Model, u: &Units) -> Result<Vec<f64>> {
    match (&c.q, &c.position) {
        (Some(q), None) => {
            for (k, present) in [("rpy", c.rpy.is_some()), ("q_ref", c.q_ref.is_some())] {
                if present {
                    return Err(Error::invalid(
                        format!("{key}.{k}"),
                        "given",
                        "only allowed with a tool pose (`position`, `rpy`), not with `q`",
                    ));
                }
            }
            configuration(&format!("{key}.q"), q, model, u)
        }
        (None, Some(p)) => {
            let pos = point(&format!("{key}.position"), p, u)?;
            let Some(r) = &c.rpy else {
                return Err(Error::invalid(
                    format!("{key}.rpy"),
                    "missing",
                    "a tool pose needs both `position` and `rpy`",
                ));
            };
            check_vector(&format!("{key}.rpy"), r, 3)?;
            let rot = rotation_from_rpy(&(Vector3::new(r[0], r[1], r[2]) * u.angle));
            let target = Pose::from_parts(Translation3::from(pos.coords), rot);
            let q_ref = match &c.q_ref {
                Some(q) => configuration(&format!("{key}.q_ref"), q, model, u)?,
                None => model
                    .joints
                    .iter()
                    .map(|j| 0.0_f64.clamp(j.limits.min, j.limits.max))
                    .collect(),
            };
            let solved = if let Ok(pik) = PumaIk::new(model) {
                pik.solve(&target, &q_ref).map(|s| s.best().to_vec())
            } else {
                let mut ws = IkScratch::new(model);
                ik::solve_pose(model, &mut ws, &target, &q_ref, &NumIkOptions::default())
                    .map(|q| q.to_vec())
            };
            solved.map_err(|e| Error::Parse {
                file: String::new(),
                message: format!(
                    "{key}.position = {p:?}, {key}.rpy = {r:?}: inverse kinematics failed: {e}"
                ),
            })
        }
        (q, p) => Err(Error::invalid(
            key,
            if q.is_some() && p.is_some() {
                "both `q` and `position`"
            } else {
                "neither `q` nor `position`"
            },
            "give exactly one of `q` (joint values) or `position` + `rpy` (tool pose)",
        )),
    }
}
