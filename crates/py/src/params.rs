//! Planner parameters from Python: the `**params` dicts (`path={...}`, `timing={...}`) as
//! the TOML tables of a scenario's `[planner]`, then [`PlannerParams`] (serde), with errors
//! naming the dotted key.

use crate::convert::{arg_err, to_py_err, type_err};
use pumaga_core::Error;
use pumaga_ga::planner::PlannerParams;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A Python value as TOML (dict → table, list/tuple/array → array, bool, int, float, str);
/// `None` means "absent" (the default). Errors name `field`.
pub(crate) fn py_to_toml(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Option<toml::Value>> {
    if obj.is_none() {
        return Ok(None);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Some(toml::Value::Boolean(b.is_true())));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Some(toml::Value::String(s.extract::<String>()?)));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(Some(toml::Value::Table(dict_to_table(d, field)?)));
    }
    if obj.is_instance_of::<PyInt>() {
        let i: i64 = obj
            .extract()
            .map_err(|_| arg_err(field, format!("integer {obj} out of range")))?;
        return Ok(Some(toml::Value::Integer(i)));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(Some(toml::Value::Float(obj.extract()?)));
    }
    if obj.cast::<PyList>().is_ok() || obj.cast::<PyTuple>().is_ok() {
        let mut a = Vec::new();
        for (i, x) in obj.try_iter()?.enumerate() {
            let f = format!("{field}[{i}]");
            match py_to_toml(&x?, &f)? {
                Some(v) => a.push(v),
                None => return Err(arg_err(&f, "None is not allowed in a list")),
            }
        }
        return Ok(Some(toml::Value::Array(a)));
    }
    // numpy scalars and arrays: their Python equivalents.
    if obj.hasattr("dtype")? && obj.hasattr("tolist")? {
        return py_to_toml(&obj.call_method0("tolist")?, field);
    }
    Err(type_err(
        field,
        format!(
            "unsupported value {obj} of type {} (expected a dict, list, bool, int, float or str)",
            obj.get_type().name()?
        ),
    ))
}

/// A dict with string keys as a TOML table (None values are left out).
pub(crate) fn dict_to_table(d: &Bound<'_, PyDict>, field: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| arg_err(field, format!("keys must be strings, got {k}")))?;
        let f = if field.is_empty() {
            key.clone()
        } else {
            format!("{field}.{key}")
        };
        if let Some(v) = py_to_toml(&v, &f)? {
            t.insert(key, v);
        }
    }
    Ok(t)
}

/// `over` merged into `base`: tables recursively, other values replaced.
pub(crate) fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Deserializes planner tables.
pub(crate) fn parse_params(table: &toml::Table) -> Result<PlannerParams, toml::de::Error> {
    toml::Value::Table(table.clone()).try_into()
}

/// The table holding only `value` at `keys` (every other field takes its default).
pub(crate) fn nested(keys: &[String], value: &toml::Value) -> toml::Table {
    let mut v = value.clone();
    for k in keys.iter().rev() {
        let mut t = toml::Table::new();
        t.insert(k.clone(), v);
        v = toml::Value::Table(t);
    }
    match v {
        toml::Value::Table(t) => t,
        _ => toml::Table::new(),
    }
}

/// The dotted key (`path.ga.max_generations`) of the smallest part of `table` that does not
/// deserialize on its own, and its error (every field has a default, so any part can be
/// tried alone).
pub(crate) fn culprit(table: &toml::Table, err: toml::de::Error) -> (String, String) {
    let mut keys: Vec<String> = Vec::new();
    let mut err = err;
    let mut current = table.clone();
    'outer: loop {
        for (k, v) in &current {
            let mut path = keys.clone();
            path.push(k.clone());
            if let Err(e) = parse_params(&nested(&path, v)) {
                let unknown = e.message().contains(&format!("unknown field `{k}`"));
                keys = path;
                err = e;
                if unknown {
                    break 'outer;
                }
                match v {
                    toml::Value::Table(t) => {
                        current = t.clone();
                        continue 'outer;
                    }
                    _ => break 'outer,
                }
            }
        }
        break;
    }
    (keys.join("."), err.message().trim().to_string())
}

/// The planner tables (`path={...}`, `timing={...}`, ...) as [`PlannerParams`]; an unknown
/// key or a value of the wrong type is a ValueError naming the dotted key. Every table is
/// validated before anything runs.
pub(crate) fn planner_params(table: toml::Table) -> PyResult<PlannerParams> {
    let p = parse_params(&table).map_err(|e| {
        let (key, msg) = culprit(&table, e);
        let key = if key.is_empty() { "params".into() } else { key };
        arg_err(
            &key,
            format!(
                "{msg} (planner tables: path={{...}}, timing={{...}}; see scenarios/README.md)"
            ),
        )
    })?;
    let in_table = |table: &str, e: Error| {
        to_py_err(crate::convert::rename_field(e, "", &format!("{table}.")))
    };
    p.path.validate().map_err(|e| in_table("path", e))?;
    p.timing.resolved().map_err(|e| in_table("timing", e))?;
    p.rrt.validate().map_err(|e| in_table("rrt", e))?;
    Ok(p)
}

/// The `**params` keyword arguments as a TOML table.
pub(crate) fn params_table(params: Option<&Bound<'_, PyDict>>) -> PyResult<toml::Table> {
    match params {
        Some(d) => dict_to_table(d, ""),
        None => Ok(toml::Table::new()),
    }
}
