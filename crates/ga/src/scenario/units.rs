//! The units a scenario states (`units = { angle = "deg" | "rad", length = "m" | "mm" }`,
//! never guessed) and the conversions of its values to radians and metres.

use super::schema::UnitsSpec;
use pumaga_core::error::check_vector;
use pumaga_core::nalgebra::Point3;
use pumaga_core::{Error, JointKind, Result};

/// Scale factors of the file's units.
#[derive(Debug, Clone, Copy)]
pub(super) struct Units {
    /// Radians per file angle unit.
    pub(super) angle: f64,
    /// Metres per file length unit.
    pub(super) length: f64,
    pub(super) angle_name: &'static str,
    pub(super) length_name: &'static str,
}

impl Units {
    pub(super) fn from_spec(u: &UnitsSpec) -> Result<Units> {
        let (angle, angle_name) = match u.angle.as_str() {
            "deg" => (std::f64::consts::PI / 180.0, "deg"),
            "rad" => (1.0, "rad"),
            other => {
                return Err(Error::invalid(
                    "units.angle",
                    format!("{other:?}"),
                    "expected \"deg\" or \"rad\"",
                ))
            }
        };
        let (length, length_name) = match u.length.as_str() {
            "m" => (1.0, "m"),
            "mm" => (1e-3, "mm"),
            other => {
                return Err(Error::invalid(
                    "units.length",
                    format!("{other:?}"),
                    "expected \"m\" or \"mm\"",
                ))
            }
        };
        Ok(Units {
            angle,
            length,
            angle_name,
            length_name,
        })
    }

    /// Scale of joint `j`'s position unit (angle for revolute, length for prismatic).
    pub(super) fn joint(&self, kind: JointKind) -> f64 {
        match kind {
            JointKind::Revolute => self.angle,
            JointKind::Prismatic => self.length,
        }
    }

    pub(super) fn joint_name(&self, kind: JointKind) -> &'static str {
        match kind {
            JointKind::Revolute => self.angle_name,
            JointKind::Prismatic => self.length_name,
        }
    }
}

pub(super) fn point(field: &str, v: &[f64], u: &Units) -> Result<Point3<f64>> {
    check_vector(field, v, 3)?;
    Ok(Point3::new(v[0], v[1], v[2]) * u.length)
}

/// A length that must be positive (radii, half thicknesses): the error names the file's key.
pub(super) fn positive_length(field: &str, v: f64, u: &Units) -> Result<f64> {
    if !(v.is_finite() && v > 0.0) {
        return Err(Error::invalid(
            field,
            format!("{v} {}", u.length_name),
            "must be a positive finite length",
        ));
    }
    Ok(v * u.length)
}

pub(super) fn points(field: &str, v: &[Vec<f64>], u: &Units) -> Result<Vec<Point3<f64>>> {
    v.iter()
        .enumerate()
        .map(|(i, p)| point(&format!("{field}[{i}]"), p, u))
        .collect()
}

pub(super) fn fmt_num(x: f64) -> String {
    let r = (x * 1e6).round() / 1e6;
    format!("{r}")
}
