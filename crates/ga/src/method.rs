//! The planning methods: one list of names, used by scenario files, the command line, the
//! Python module and `result.json`.

use pumaga_core::{Error, Result};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// A planning method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Method {
    /// Shortest collision-free path by the path GA (§3.2); untimed.
    #[default]
    Path,
    /// Path GA, then the spline GA time optimizer over its configurations (§3.3).
    Indirect,
    /// Times a given configuration sequence (the problem's knots) with the time optimizer (§3.4).
    Timing,
    /// The direct method of chapter 4: the trajectory GA over rest-to-rest cubics between
    /// adjacent configurations (§4.1–4.2), then the spline time optimizer over its
    /// configurations.
    Trajectory,
    /// A* over the lattice of adjacent configurations (Rubio et al.; [`crate::search`]).
    AStar,
    /// Uniform cost search over the same lattice.
    UniformCost,
    /// Greedy best-first search over the same lattice.
    Greedy,
    /// RRT-Connect in joint space with path shortening ([`crate::rrt`]); untimed.
    RrtConnect,
}

impl Method {
    /// Every method this build offers, in the order the CLI lists them.
    pub const ALL: &'static [Method] = &[
        Method::Path,
        Method::Indirect,
        Method::Timing,
        Method::Trajectory,
        Method::AStar,
        Method::UniformCost,
        Method::Greedy,
        Method::RrtConnect,
    ];

    /// The name used in scenarios, on the command line and in `result.json`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Path => "path",
            Method::Indirect => "indirect",
            Method::Timing => "timing",
            Method::Trajectory => "trajectory",
            Method::AStar => "astar",
            Method::UniformCost => "uniform_cost",
            Method::Greedy => "greedy",
            Method::RrtConnect => "rrt_connect",
        }
    }

    /// The names of [`Method::ALL`], comma separated (for error messages).
    pub fn available() -> String {
        Method::ALL
            .iter()
            .map(|m| m.name())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Parses a method name; the error names `field` and the value.
    pub fn parse(field: &str, name: &str) -> Result<Method> {
        Method::ALL
            .iter()
            .copied()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                Error::invalid(
                    field,
                    format!("{name:?}"),
                    format!("unknown method (available: {})", Method::available()),
                )
            })
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Method> {
        Method::parse("method", s)
    }
}

impl Serialize for Method {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Method {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Method, D::Error> {
        let name = String::deserialize(d)?;
        Method::parse("method", &name).map_err(serde::de::Error::custom)
    }
}
