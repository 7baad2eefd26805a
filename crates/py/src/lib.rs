//! The `pumaga._native` extension module (see the `pumaga` Python package).
//!
//! Layout: `convert` (array conversion, error mapping, panic guard), `robot`
//! (`Robot`), `scene` (`Scene`), `scenario` (`Scenario`, `load_scenario`), `problem`
//! (`PlanningProblem`), `plan` (`plan`, `time_optimal`: every method through
//! `pumaga_ga::planner::plan`), `result` (`Result`). Planners raise [`PlanningError`] when
//! no plan is found.

mod args;
mod convert;
mod mbm;
mod params;
mod pickle;
mod plan;
mod problem;
mod result;
mod robot;
mod run;
mod scenario;
mod scene;
mod validity;

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

pub use problem::PlanningProblem;
pub use result::PlanResultPy;
pub use robot::Robot;
pub use scenario::Scenario;
pub use scene::Scene;

create_exception!(
    pumaga,
    PlanningError,
    PyException,
    "A planner found no valid plan (no collision-free path, limits not met, ...)."
);

/// Raises a Rust panic inside the panic guard (tests check that it surfaces as
/// RuntimeError, not as pyo3's PanicException).
#[pyfunction]
fn _test_panic() -> PyResult<()> {
    convert::guard(|| panic!("test panic"))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Robot>()?;
    m.add_class::<Scene>()?;
    m.add_class::<Scenario>()?;
    m.add_class::<PlanningProblem>()?;
    m.add_class::<PlanResultPy>()?;
    m.add_class::<validity::ValidityChecker>()?;
    m.add_function(wrap_pyfunction!(scenario::load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(result::load_result, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(mbm::mbm_problems, m)?)?;
    m.add_function(wrap_pyfunction!(plan::time_optimal, m)?)?;
    m.add_function(wrap_pyfunction!(_test_panic, m)?)?;
    m.add_function(wrap_pyfunction!(pickle::_unpickle, m)?)?;
    m.add("PlanningError", m.py().get_type::<PlanningError>())?;
    Ok(())
}
