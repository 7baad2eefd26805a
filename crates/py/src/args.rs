//! Conversion of `plan`'s and `time_optimal`'s scalar and array arguments (errors name the
//! argument).

use crate::convert::{arg_err, matrix, type_err};
use crate::problem::{limits_from_dict, PlanningProblem};
use crate::scenario::Scenario;
use pumaga_ga::Limits;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};

/// An integer ≥ `min` (ValueError naming `field` otherwise).
pub(crate) fn int_arg(obj: &Bound<'_, PyAny>, field: &str, min: u64) -> PyResult<u64> {
    if obj.cast::<PyBool>().is_ok() {
        return Err(type_err(field, format!("expected an integer, got {obj}")));
    }
    let v: i128 = obj
        .extract()
        .map_err(|_| type_err(field, format!("expected an integer, got {obj}")))?;
    if v < min as i128 || v > u64::MAX as i128 {
        return Err(arg_err(
            field,
            format!("{v} must be an integer in [{min}, {}]", u64::MAX),
        ));
    }
    Ok(v as u64)
}

/// `limits`: a dict (keys velocity, acceleration, jerk, torque, power → (dof,), energy →
/// float; absent or None = unlimited), or a PlanningProblem / Scenario (its limits).
pub(crate) fn limits_arg(obj: &Bound<'_, PyAny>, dof: usize) -> PyResult<Limits> {
    if let Ok(p) = obj.cast::<PlanningProblem>() {
        return Ok(p.get().problem.limits.clone());
    }
    if let Ok(s) = obj.cast::<Scenario>() {
        return Ok(s.get().inner.problem.limits.clone());
    }
    let d = obj.cast::<PyDict>().map_err(|_| {
        type_err(
            "limits",
            format!(
                "expected a dict (velocity, acceleration, jerk, torque, power, energy), got {}",
                obj.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ),
        )
    })?;
    limits_from_dict(d, dof)
}

/// The knot sequence of the `timing` method, (k ≥ 2, dof).
/// `threads=`: a worker-pool size ≥ 1, or `None` (all cores).
pub(crate) fn threads_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    match obj.filter(|s| !s.is_none()) {
        Some(s) => Ok(Some(int_arg(s, "threads", 1)? as usize)),
        None => Ok(None),
    }
}

/// `time_budget=`: a positive, finite number of seconds, or `None` (no budget).
pub(crate) fn time_budget_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    let Some(b) = obj.filter(|s| !s.is_none()) else {
        return Ok(None);
    };
    let v: f64 = b
        .extract()
        .map_err(|_| type_err("time_budget", format!("expected seconds, got {b}")))?;
    if !(v.is_finite() && v > 0.0) {
        return Err(arg_err(
            "time_budget",
            format!("{v} must be a positive number of seconds"),
        ));
    }
    Ok(Some(v))
}

pub(crate) fn knots_arg(
    obj: &Bound<'_, PyAny>,
    field: &str,
    dof: usize,
) -> PyResult<Vec<Vec<f64>>> {
    let (rows, data) = matrix(obj, field, None, dof)?;
    if rows < 2 {
        return Err(arg_err(
            field,
            format!("need at least 2 configurations, got {rows}"),
        ));
    }
    Ok(data.chunks(dof).map(|c| c.to_vec()).collect())
}
