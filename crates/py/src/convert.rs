//! Conversions between Python objects and Rust values, error mapping and the panic guard
//! shared by every entry point of the extension module.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArrayDyn};
use pumaga_core::error::check_vector;
use pumaga_core::nalgebra::{Matrix3, Point3, Rotation3, Translation3, Vector3};
use pumaga_core::{Error, Pose};
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Maps a pumaga error to a Python exception: a missing file is `FileNotFoundError`,
/// everything else `ValueError` with the Rust message (which names the field and value).
pub fn to_py_err(e: Error) -> PyErr {
    match &e {
        Error::Io { message, .. }
            if message.contains("os error 2") || message.contains("No such file") =>
        {
            PyFileNotFoundError::new_err(e.to_string())
        }
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// `ValueError` whose message starts with the argument name.
pub fn arg_err(field: &str, msg: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("`{field}`: {msg}"))
}

/// A TypeError naming the argument: a value of the wrong type (a string for a number, a list
/// for a dict, ...), as Python's own functions raise.
pub fn type_err(field: &str, msg: impl std::fmt::Display) -> PyErr {
    PyTypeError::new_err(format!("`{field}`: {msg}"))
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

/// Error text of a caught Rust panic.
pub fn panic_err(p: Box<dyn std::any::Any + Send>) -> PyErr {
    PyRuntimeError::new_err(format!(
        "internal error in pumaga (Rust panic): {}",
        panic_message(p)
    ))
}

/// Runs `f`, turning a Rust panic into `RuntimeError` (pyo3 would raise `PanicException`, a
/// `BaseException` that `except Exception` does not catch).
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|p| Err(panic_err(p)))
}

/// Runs `f` with the GIL released, catching panics; core errors become Python errors.
pub fn detached<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, Error> + Send,
) -> PyResult<T> {
    let r = py.detach(move || catch_unwind(AssertUnwindSafe(f)));
    match r {
        Ok(v) => v.map_err(to_py_err),
        Err(p) => Err(panic_err(p)),
    }
}

/// An n-dimensional float array (shape, row-major data) from any array-like.
pub fn f64_array(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f64>>() {
        let v = a.as_array();
        return Ok((v.shape().to_vec(), v.iter().copied().collect()));
    }
    if obj.is_none() {
        return Err(arg_err(field, "expected an array of numbers, got None"));
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    let kw = PyDict::new(py);
    kw.set_item("dtype", np.getattr("float64")?)?;
    let arr = np
        .getattr("asarray")?
        .call((obj,), Some(&kw))
        .map_err(|e| {
            arg_err(
                field,
                format!("cannot be read as an array of numbers ({e})"),
            )
        })?;
    let a = arr.extract::<PyReadonlyArrayDyn<'_, f64>>().map_err(|e| {
        arg_err(
            field,
            format!("cannot be read as an array of numbers ({e})"),
        )
    })?;
    let v = a.as_array();
    Ok((v.shape().to_vec(), v.iter().copied().collect()))
}

fn shape_str(s: &[usize]) -> String {
    match s.len() {
        1 => format!("({},)", s[0]),
        _ => format!(
            "({})",
            s.iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A 1-D vector of `n` finite floats; errors name `field` (and `field[i]` for a bad entry).
pub fn vec_n(obj: &Bound<'_, PyAny>, field: &str, n: usize) -> PyResult<Vec<f64>> {
    let (shape, data) = f64_array(obj, field)?;
    if shape.len() != 1 {
        return Err(arg_err(
            field,
            format!("expected shape ({n},), got {}", shape_str(&shape)),
        ));
    }
    check_vector(field, &data, n).map_err(to_py_err)?;
    Ok(data)
}

/// A 3-vector of finite floats.
pub fn vec3(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vector3<f64>> {
    let v = vec_n(obj, field, 3)?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// A point of finite floats.
pub fn point3(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Point3<f64>> {
    Ok(Point3::from(vec3(obj, field)?))
}

/// An (rows, cols) matrix of finite floats; `rows = None` accepts any row count (an empty
/// list gives zero rows). Returned row-major.
pub fn matrix(
    obj: &Bound<'_, PyAny>,
    field: &str,
    rows: Option<usize>,
    cols: usize,
) -> PyResult<(usize, Vec<f64>)> {
    let (shape, data) = f64_array(obj, field)?;
    let want = match rows {
        Some(r) => format!("({r}, {cols})"),
        None => format!("(n, {cols})"),
    };
    if shape.len() == 1 && shape[0] == 0 && rows.is_none() {
        return Ok((0, data));
    }
    if shape.len() != 2 || shape[1] != cols || rows.is_some_and(|r| r != shape[0]) {
        return Err(arg_err(
            field,
            format!("expected shape {want}, got {}", shape_str(&shape)),
        ));
    }
    for (k, v) in data.iter().enumerate() {
        if !v.is_finite() {
            return Err(arg_err(
                &format!("{field}[{}][{}]", k / cols, k % cols),
                format!("{v} must be a finite number"),
            ));
        }
    }
    Ok((shape[0], data))
}

/// A homogeneous 4×4 pose: finite, last row (0, 0, 0, 1), proper orthonormal rotation
/// (within 1e-6).
pub fn pose(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Pose> {
    let (_, m) = matrix(obj, field, Some(4), 4)?;
    pose_from_rows(&m, field)
}

/// One pose (4, 4) or a batch (N, 4, 4), checked as [`pose`] (errors name `field[i]`);
/// the flag says whether `obj` was a batch.
pub fn poses(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<(Vec<Pose>, bool)> {
    let (shape, data) = f64_array(obj, field)?;
    match shape.as_slice() {
        [4, 4] => Ok((vec![pose(obj, field)?], false)),
        [_, 4, 4] => {
            let mut out = Vec::with_capacity(shape[0]);
            for (i, m) in data.chunks(16).enumerate() {
                let f = format!("{field}[{i}]");
                if let Some(k) = m.iter().position(|v| !v.is_finite()) {
                    return Err(arg_err(
                        &format!("{f}[{}][{}]", k / 4, k % 4),
                        format!("{} must be a finite number", m[k]),
                    ));
                }
                out.push(pose_from_rows(m, &f)?);
            }
            Ok((out, true))
        }
        _ => Err(arg_err(
            field,
            format!(
                "expected shape (4, 4) or (N, 4, 4), got {}",
                shape_str(&shape)
            ),
        )),
    }
}

/// Configurations: one (dof,) or a batch (N, dof), row-major.
pub struct Configs {
    pub data: Vec<f64>,
    pub rows: usize,
    /// True when the argument was 2-D.
    pub batch: bool,
}

impl Configs {
    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.data.len() / self.rows.max(1);
        &self.data[i * n..(i + 1) * n]
    }
}

/// One configuration (dof,) or a batch (N, dof) of finite floats; errors name `field`
/// (`field[i][j]` for a bad entry).
pub fn configs(obj: &Bound<'_, PyAny>, field: &str, dof: usize) -> PyResult<Configs> {
    let (shape, data) = f64_array(obj, field)?;
    if shape.len() == 1 {
        check_vector(field, &data, dof).map_err(to_py_err)?;
        return Ok(Configs {
            data,
            rows: 1,
            batch: false,
        });
    }
    if shape.len() != 2 || shape[1] != dof {
        return Err(arg_err(
            field,
            format!(
                "expected shape ({dof},) or (N, {dof}), got {}",
                shape_str(&shape)
            ),
        ));
    }
    let (_, data) = matrix(obj, field, None, dof)?;
    Ok(Configs {
        data,
        rows: shape[0],
        batch: true,
    })
}

/// The homogeneous pose of 16 row-major numbers, checked as [`pose`].
fn pose_from_rows(m: &[f64], field: &str) -> PyResult<Pose> {
    let last = [m[12], m[13], m[14], m[15]];
    if last != [0.0, 0.0, 0.0, 1.0] {
        return Err(arg_err(
            field,
            format!("last row {last:?} of a homogeneous pose must be [0, 0, 0, 1]"),
        ));
    }
    let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let err = (r.transpose() * r - Matrix3::identity()).norm();
    if !(err <= 1e-6 && (r.determinant() - 1.0).abs() <= 1e-6) {
        return Err(arg_err(
            field,
            "the upper-left 3×3 block must be a rotation matrix (orthonormal, det +1)",
        ));
    }
    Ok(Pose::from_parts(
        Translation3::new(m[3], m[7], m[11]),
        Rotation3::from_matrix(&r),
    ))
}

/// A 4×4 numpy array from a pose.
pub fn pose_array<'py>(py: Python<'py>, p: &Pose) -> Bound<'py, PyArray2<f64>> {
    let m = p.to_homogeneous();
    Array2::from_shape_fn((4, 4), |(r, c)| m[(r, c)]).into_pyarray(py)
}

/// A stack of 4×4 poses, shape (n, 4, 4).
pub fn poses_array<'py>(py: Python<'py>, ps: &[Pose]) -> Bound<'py, PyArray3<f64>> {
    let hs: Vec<_> = ps.iter().map(|p| p.to_homogeneous()).collect();
    Array3::from_shape_fn((ps.len(), 4, 4), |(i, r, c)| hs[i][(r, c)]).into_pyarray(py)
}

/// A 1-D numpy array.
pub fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    Array1::from(v.to_vec()).into_pyarray(py)
}

/// A 2-D numpy array from rows (all of the same length `cols`).
pub fn array2_rows<'py>(
    py: Python<'py>,
    rows: &[Vec<f64>],
    cols: usize,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((rows.len(), cols), |(i, j)| rows[i][j]).into_pyarray(py)
}

/// A 2-D numpy array from a row-major buffer.
pub fn array2<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    f: impl Fn(usize, usize) -> f64,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((rows, cols), |(i, j)| f(i, j)).into_pyarray(py)
}

/// Renames the field of an error: a `prefix`-led field becomes `replacement`-led
/// (`plate.corners[2]` → `plates[1].corners[2]`).
pub fn rename_field(e: Error, prefix: &str, replacement: &str) -> Error {
    e.map_field(|f| match f.strip_prefix(prefix) {
        Some(rest) => format!("{replacement}{rest}"),
        None => f,
    })
}

/// Items of a collection argument: a single dict, or a list/tuple (or any iterable) of
/// items. Returns `None` when the argument is a numeric array (not dicts).
pub fn dict_items<'py>(
    obj: &Bound<'py, PyAny>,
) -> Result<Option<Vec<Bound<'py, PyDict>>>, &'static str> {
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(Some(vec![d.clone()]));
    }
    let seq: Vec<Bound<'py, PyAny>> = if let Ok(l) = obj.cast::<PyList>() {
        l.iter().collect()
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        t.iter().collect()
    } else {
        return Ok(None);
    };
    if !seq.is_empty() && seq.iter().all(|x| x.cast::<PyDict>().is_ok()) {
        Ok(Some(
            seq.into_iter()
                .map(|x| x.cast_into::<PyDict>().expect("checked"))
                .collect(),
        ))
    } else if seq.iter().any(|x| x.cast::<PyDict>().is_ok()) {
        Err("mixes dicts and numbers: give either a list of dicts or a numeric array")
    } else {
        Ok(None)
    }
}

/// Reads the keys of an obstacle dict: errors name `field.key`; unknown keys are an error.
pub struct DictReader<'a, 'py> {
    pub dict: &'a Bound<'py, PyDict>,
    pub field: String,
}

impl<'py> DictReader<'_, 'py> {
    /// Rejects keys outside `allowed`.
    pub fn only(&self, allowed: &[&str]) -> PyResult<()> {
        for k in self.dict.keys() {
            let name: String = k
                .extract()
                .map_err(|_| arg_err(&self.field, format!("keys must be strings, got {k}")))?;
            if !allowed.contains(&name.as_str()) {
                return Err(arg_err(
                    &self.field,
                    format!("unknown key {name:?} (expected one of {allowed:?})"),
                ));
            }
        }
        Ok(())
    }

    pub fn get(&self, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.dict.get_item(key)
    }

    pub fn req(&self, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.get(key)?
            .ok_or_else(|| arg_err(&self.field, format!("missing key {key:?}")))
    }

    pub fn name(&self, key: &str) -> String {
        format!("{}.{key}", self.field)
    }

    pub fn f64(&self, key: &str, default: Option<f64>) -> PyResult<f64> {
        let field = self.name(key);
        match (self.get(key)?, default) {
            (Some(v), _) => {
                let x: f64 = v
                    .extract()
                    .map_err(|_| type_err(&field, format!("expected a number, got {v}")))?;
                if x.is_finite() {
                    Ok(x)
                } else {
                    Err(arg_err(&field, format!("{x} must be a finite number")))
                }
            }
            (None, Some(d)) => Ok(d),
            (None, None) => Err(arg_err(&self.field, format!("missing key {key:?}"))),
        }
    }
}
