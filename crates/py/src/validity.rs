//! `pumaga.ValidityChecker`: the boolean checks the planners search with (one configuration,
//! one joint-linear motion), for sampling planners driven from Python (OMPL's state validity
//! checker and motion validator).

use crate::convert::{guard, vec_n};
use pumaga_core::validity::{ValidityChecker as CoreChecker, ValidityData};
use pyo3::prelude::*;
use std::sync::Mutex;

/// Boolean validity checks of one planning problem's robot in its scene, exactly those the
/// planners search with: `is_valid(q)` (joint limits, every obstacle and self-collision pair
/// farther than `margin`) and `motion_is_valid(qa, qb)` (the joint-linear motion, certified
/// by conservative advancement: whatever it accepts, `Scene.motion_is_free` accepts). Made by
/// `PlanningProblem.validity_checker()`.
#[pyclass(module = "pumaga", frozen)]
pub struct ValidityChecker {
    checker: CoreChecker,
    data: Mutex<ValidityData>,
}

impl ValidityChecker {
    pub fn new(checker: CoreChecker) -> ValidityChecker {
        let data = Mutex::new(ValidityData::new(&checker));
        ValidityChecker { checker, data }
    }

    fn with_data<T>(&self, f: impl FnOnce(&mut ValidityData) -> T) -> T {
        // A panic cannot happen inside the checks; a poisoned lock still holds usable scratch.
        let mut d = self.data.lock().unwrap_or_else(|e| e.into_inner());
        f(&mut d)
    }
}

#[pymethods]
impl ValidityChecker {
    /// True when `q` ((dof,) array) is within the joint limits and clear of every obstacle
    /// and self-collision pair by more than `margin`. Raises ValueError for a wrong length.
    fn is_valid(&self, q: &Bound<'_, PyAny>) -> PyResult<bool> {
        guard(|| {
            let q = vec_n(q, "q", self.checker.dof())?;
            Ok(self.with_data(|d| self.checker.config_valid(d, &q)))
        })
    }

    /// True when every configuration of the joint-linear motion `qa` → `qb` is valid
    /// (certified, conservative: a motion it cannot certify within its evaluation cap is
    /// rejected).
    fn motion_is_valid(&self, qa: &Bound<'_, PyAny>, qb: &Bound<'_, PyAny>) -> PyResult<bool> {
        guard(|| {
            let n = self.checker.dof();
            let (qa, qb) = (vec_n(qa, "qa", n)?, vec_n(qb, "qb", n)?);
            Ok(self.with_data(|d| self.checker.motion_valid(d, &qa, &qb)))
        })
    }

    /// Clearance kept from obstacles and between self-collision pairs, m.
    #[getter]
    fn margin(&self) -> f64 {
        self.checker.margin()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.checker.dof()
    }

    fn __repr__(&self) -> String {
        format!(
            "ValidityChecker(dof={}, margin={:.3e})",
            self.checker.dof(),
            self.checker.margin()
        )
    }
}
