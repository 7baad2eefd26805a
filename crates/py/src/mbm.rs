//! `pumaga.mbm_problems`: MotionBenchMaker problems (VAMP's export) as planning problems, for
//! benchmarks against other planners on the same robot model and scenes.

use crate::convert::{arg_err, guard, to_py_err};
use crate::problem::PlanningProblem;
use pumaga_core::mbm::{self, CylinderModel};
use pumaga_ga::{Limits, PlanningProblem as CoreProblem};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// The MotionBenchMaker problems of `robot` (`"panda"` or `"ur5"`, the spherized robots with
/// the self-collision pairs VAMP checks) as a list of dicts: `set`, `index`, `vamp_valid`
/// (start and goal valid for VAMP) and `problem` (a `PlanningProblem`: velocity limits of the
/// URDF, the stated acceleration limits; None when the start or goal is unusable, then
/// `error` says why). `sets`: names to keep (default all); `per_set`: the first N problems
/// of each set whose start and goal VAMP accepts (default all, invalid ones included);
/// `cylinders`: `"exact"` (MotionBenchMaker's geometry) or `"capsule"` (VAMP's); `data_dir`:
/// the directory of `mbm_<robot>.json` and `robots/` (default `$PUMAGA_MBM_DIR` or
/// `shared/external/mbm` beside the source tree).
#[pyfunction]
#[pyo3(signature = (robot, *, sets=None, per_set=None, cylinders="exact", data_dir=None))]
pub fn mbm_problems<'py>(
    py: Python<'py>,
    robot: &str,
    sets: Option<Vec<String>>,
    per_set: Option<usize>,
    cylinders: &str,
    data_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyList>> {
    let cylinders = match cylinders {
        "exact" => CylinderModel::Exact,
        "capsule" => CylinderModel::Capsule,
        v => {
            return Err(arg_err(
                "cylinders",
                format!("`{v}` is not exact or capsule"),
            ))
        }
    };
    let dir = match data_dir.or_else(mbm::data_dir) {
        Some(d) => d,
        None => {
            return Err(arg_err(
                "data_dir",
                "no MotionBenchMaker data found: give data_dir or set PUMAGA_MBM_DIR",
            ))
        }
    };
    let (model, file) = guard(|| {
        let model = mbm::robot_model(&dir, robot).map_err(to_py_err)?;
        let file = mbm::load_mbm(dir.join(format!("mbm_{robot}.json"))).map_err(to_py_err)?;
        Ok((model, file))
    })?;
    let limits = Limits {
        velocity: Limits::from_model(&model).velocity,
        acceleration: mbm::acceleration_limits(robot).map(<[f64]>::to_vec),
        ..Limits::default()
    };
    let out = PyList::empty(py);
    for (set, problems) in &file.problems {
        if sets.as_ref().is_some_and(|s| !s.contains(set)) {
            continue;
        }
        let chosen: Vec<_> = match per_set {
            Some(n) => problems
                .iter()
                .filter(|p| p.vamp_valid != Some(false))
                .take(n)
                .collect(),
            None => problems.iter().collect(),
        };
        for p in chosen {
            let d = PyDict::new(py);
            d.set_item("set", set)?;
            d.set_item("index", p.index)?;
            d.set_item("vamp_valid", p.vamp_valid)?;
            let built = p.scene(cylinders).and_then(|scene| {
                CoreProblem::new(
                    model.clone(),
                    scene,
                    p.start.clone(),
                    p.goals[0].clone(),
                    limits.clone(),
                )
            });
            match built {
                Ok(problem) => {
                    d.set_item("problem", PlanningProblem::from_core(py, problem)?)?;
                    d.set_item("error", py.None())?;
                }
                Err(e) => {
                    d.set_item("problem", py.None())?;
                    d.set_item("error", e.to_string())?;
                }
            }
            out.append(d)?;
        }
    }
    Ok(out)
}
