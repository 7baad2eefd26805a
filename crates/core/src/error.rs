//! The one error type of pumaga-core.
//!
//! Every error that user input can cause names the field (or file and key) and the
//! offending value, so that a message can be shown to a person as it is.

use thiserror::Error;

/// Errors raised by pumaga-core. No function of this crate panics on user input.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum Error {
    /// A value given by the user is invalid: `field` names it, `value` shows it.
    #[error("invalid value for `{field}`: {value} ({reason})")]
    InvalidInput {
        field: String,
        value: String,
        reason: String,
    },
    /// A vector has the wrong number of entries (for example a configuration with the
    /// wrong joint count).
    #[error("`{field}` has {got} entries, expected {expected}")]
    WrongLength {
        field: String,
        expected: usize,
        got: usize,
    },
    /// A file could not be read or parsed.
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    /// A URDF that cannot be turned into a serial chain (names the element).
    #[error("URDF {element}: {message}")]
    Urdf { element: String, message: String },
    /// The pose is outside the reachable workspace of the robot.
    #[error("pose unreachable: {reason}")]
    Unreachable { reason: String },
    /// The pose lies on a kinematic singularity where the closed form is undefined.
    #[error("singular pose: {reason}")]
    Singular { reason: String },
    /// No inverse-kinematics branch lies within the joint limits.
    #[error("no inverse-kinematics solution within the joint limits: {reason}")]
    OutsideLimits { reason: String },
    /// A numerical method did not converge.
    #[error("did not converge: {reason}")]
    NoConvergence { reason: String },
    /// An I/O error (file not found, ...), with the path.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
}

/// Result alias of pumaga-core.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Shorthand for [`Error::InvalidInput`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Error::InvalidInput {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// The error with `prefix` put before the field it names (`ga.` + `population_size`),
    /// for a validation nested in a larger table; errors naming no field are unchanged.
    pub fn prefixed(self, prefix: &str) -> Self {
        self.map_field(|field| format!("{prefix}{field}"))
    }

    /// The error with the field it names replaced by `f(field)`; errors naming no field are
    /// unchanged.
    pub fn map_field(self, f: impl FnOnce(String) -> String) -> Self {
        match self {
            Error::InvalidInput {
                field,
                value,
                reason,
            } => Error::InvalidInput {
                field: f(field),
                value,
                reason,
            },
            Error::WrongLength {
                field,
                expected,
                got,
            } => Error::WrongLength {
                field: f(field),
                expected,
                got,
            },
            other => other,
        }
    }
}

/// Checks that `v` is finite; the error names `field`.
pub fn check_finite(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::invalid(field, v, "must be a finite number"))
    }
}

/// Checks that every entry of `v` is finite and that it has `expected` entries.
pub fn check_vector(field: &str, v: &[f64], expected: usize) -> Result<()> {
    if v.len() != expected {
        return Err(Error::WrongLength {
            field: field.to_string(),
            expected,
            got: v.len(),
        });
    }
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(Error::invalid(
                format!("{field}[{i}]"),
                x,
                "must be a finite number",
            ));
        }
    }
    Ok(())
}
