//! The `[limits]` table of a scenario: kinematic and dynamic limits in the file's units.

use super::schema::LimitsSpec;
use super::units::Units;
use crate::problem::Limits;
use pumaga_core::error::check_vector;
use pumaga_core::{Model, Result};

/// A joint-rate limit vector (velocity, acceleration, jerk) in file units per second^k.
pub(super) fn rate_limit(
    field: &str,
    v: &Option<Vec<f64>>,
    model: &Model,
    u: &Units,
) -> Result<Option<Vec<f64>>> {
    match v {
        None => Ok(None),
        Some(v) => {
            check_vector(field, v, model.dof())?;
            Ok(Some(
                v.iter()
                    .zip(&model.joints)
                    .map(|(x, j)| x * u.joint(j.kind))
                    .collect(),
            ))
        }
    }
}

pub(super) fn limits(spec: &Option<LimitsSpec>, model: &Model, u: &Units) -> Result<Limits> {
    let Some(s) = spec else {
        return Ok(Limits::from_model(model));
    };
    let mut l = if s.use_model_limits.unwrap_or(true) {
        Limits::from_model(model)
    } else {
        Limits::default()
    };
    let n = model.dof();
    if let Some(v) = rate_limit("limits.velocity", &s.velocity, model, u)? {
        l.velocity = Some(v);
    }
    if let Some(v) = rate_limit("limits.acceleration", &s.acceleration, model, u)? {
        l.acceleration = Some(v);
    }
    if let Some(v) = rate_limit("limits.jerk", &s.jerk, model, u)? {
        l.jerk = Some(v);
    }
    if let Some(v) = &s.torque {
        check_vector("limits.torque", v, n)?;
        l.torque = Some(v.clone());
    }
    if let Some(v) = &s.power {
        check_vector("limits.power", v, n)?;
        l.power = Some(v.clone());
    }
    if let Some(e) = s.energy {
        l.energy = Some(e);
    }
    if let Some(c) = s.clearance {
        if !(c.is_finite() && c >= 0.0) {
            return Err(pumaga_core::Error::invalid(
                "limits.clearance",
                format!("{c} {}", u.length_name),
                "must be a finite length ≥ 0",
            ));
        }
        l.clearance = Some(c * u.length);
    }
    l.validate(n)?;
    Ok(l)
}
