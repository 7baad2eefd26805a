//! Scenario files (TOML): a robot, its obstacles, start and goal, limits, the method and its
//! planner parameters, and the seed, with every unit stated explicitly. The format is
//! documented key by key in `scenarios/README.md`; the thesis examples are in
//! `scenarios/thesis/`.
//!
//! [`load_scenario`] reads a file, [`parse_scenario`] parses text. Every angle and length is
//! converted here to radians and metres (`units = { angle = "deg" | "rad", length = "m" |
//! "mm" }` is required and never guessed). Every table rejects unknown keys; every error is an
//! [`Error::Parse`] naming the file and the key (`obstacles[2].radius`, `start.q`, ...) with
//! the offending value.
//!
//! ```
//! use pumaga_ga::scenario::parse_scenario;
//! let text = r#"
//! name = "one sphere"
//! method = "path"
//! units = { angle = "deg", length = "m" }
//! [robot]
//! builtin = "puma560"
//! [start]
//! q = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0]
//! [goal]
//! q = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]
//! [[obstacles]]
//! type = "sphere"
//! center = [-0.85, -0.40, 0.50]
//! radius = 0.15
//! "#;
//! let s = parse_scenario(text, "inline.toml", std::path::Path::new(".")).unwrap();
//! assert_eq!(s.problem.scene.len(), 1);
//! assert!((s.problem.start[0] - 59.09_f64.to_radians()).abs() < 1e-12);
//! ```

mod config;
mod limits;
mod obstacles;
mod robot;
mod schema;
mod units;

use crate::method::Method;
use crate::planner::PlannerParams;
use crate::problem::{Limits, PlanningProblem};
use config::{config, configuration};
use limits::limits;
use obstacles::obstacle;
use pumaga_core::error::check_vector;
use pumaga_core::geometry::Scene;
use pumaga_core::{Error, JointKind, Model, Result};
use robot::load_robot;
use schema::{FileSpec, ObstacleSpec};
use std::path::{Path, PathBuf};
use units::{fmt_num, Units};

/// Largest number of `[[obstacles]]` of a scenario.
pub const MAX_OBSTACLES: usize = 100_000;

/// A parsed and validated scenario, in SI units and radians.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// `name` of the file.
    pub name: String,
    /// `description` (empty when absent).
    pub description: String,
    /// The file the scenario was read from (the label given to [`parse_scenario`]).
    pub path: PathBuf,
    /// The planning method.
    pub method: Method,
    /// Random seed of the planner.
    pub seed: u64,
    /// Robot, scene, start, goal and limits (validated by [`PlanningProblem::new`]). For a
    /// `timing` scenario, start and goal are the first and last knots.
    pub problem: PlanningProblem,
    /// `timing.knots`: configurations (radians / metres) the time optimizer passes through.
    pub knots: Option<Vec<Vec<f64>>>,
    /// `timing.intervals`: initial time intervals between the knots, seconds.
    pub intervals: Option<Vec<f64>>,
    /// `[planner]`: raw parameters passed through to the planner (it validates them).
    pub planner: toml::Table,
    /// The parsed file as written (for echoing into result files).
    pub echo: toml::Table,
}

impl Scenario {
    /// The robot model.
    pub fn model(&self) -> &Model {
        &self.problem.model
    }

    /// The limits of the problem (SI units, radians).
    pub fn limits(&self) -> &Limits {
        &self.problem.limits
    }
}

/// Reads and parses the scenario file at `path`; relative paths inside it (robot files,
/// URDFs) are resolved against the file's directory.
pub fn load_scenario(path: impl AsRef<Path>) -> Result<Scenario> {
    let path = path.as_ref();
    let text = pumaga_core::fsio::read_input(path)?;
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    parse_scenario(&text, &path.display().to_string(), base)
}

/// Parses scenario text. `file` labels errors and becomes [`Scenario::path`]; `base_dir`
/// resolves relative paths inside the scenario.
pub fn parse_scenario(text: &str, file: &str, base_dir: &Path) -> Result<Scenario> {
    let wrap = |e: Error| match e {
        Error::Parse { file: f, message } if f.is_empty() => Error::Parse {
            file: file.to_string(),
            message,
        },
        Error::Parse { .. } => e,
        other => Error::Parse {
            file: file.to_string(),
            message: other.to_string(),
        },
    };
    let echo: toml::Table = toml::from_str(text).map_err(|e| Error::Parse {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    let spec: FileSpec = toml::from_str(text).map_err(|e| Error::Parse {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    build(spec, echo, file, base_dir).map_err(wrap)
}

fn build(spec: FileSpec, echo: toml::Table, file: &str, base_dir: &Path) -> Result<Scenario> {
    let method = Method::parse("method", &spec.method)?;
    let u = Units::from_spec(&spec.units)?;
    let model = load_robot(&spec.robot, base_dir)?;
    if spec.obstacles.len() > MAX_OBSTACLES {
        return Err(Error::invalid(
            "obstacles",
            format!("{} obstacles", spec.obstacles.len()),
            format!("a scenario may have at most {MAX_OBSTACLES} obstacles"),
        ));
    }
    let mut scene = Vec::with_capacity(spec.obstacles.len());
    for (i, v) in spec.obstacles.iter().enumerate() {
        let key = format!("obstacles[{i}]");
        let o: ObstacleSpec = v
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| Error::Parse {
                file: String::new(),
                message: format!("{key}: {}", e.message().trim_end()),
            })?;
        scene.push(obstacle(&key, &o, &u)?);
    }
    let scene = Scene::new(scene)?;
    let limits = limits(&spec.limits, &model, &u)?;
    let is_timing = method == Method::Timing;
    let (knots, intervals) = match (&spec.timing, is_timing) {
        (Some(_), false) => {
            return Err(Error::invalid(
                "timing",
                "given",
                "a [timing] table is only allowed with method = \"timing\"",
            ))
        }
        (None, true) => {
            return Err(Error::invalid(
                "timing",
                "missing",
                "method = \"timing\" needs a [timing] table with `knots`",
            ))
        }
        (None, false) => (None, None),
        (Some(t), true) => {
            if t.knots.len() < 2 {
                return Err(Error::WrongLength {
                    field: "timing.knots".into(),
                    expected: 2,
                    got: t.knots.len(),
                });
            }
            let knots = t
                .knots
                .iter()
                .enumerate()
                .map(|(i, q)| configuration(&format!("timing.knots[{i}]"), q, &model, &u))
                .collect::<Result<Vec<_>>>()?;
            crate::timing::check_knots_move("timing.knots", &knots)?;
            let intervals = match &t.intervals {
                None => None,
                Some(h) => {
                    check_vector("timing.intervals", h, knots.len() - 1)?;
                    if let Some((i, x)) = h.iter().enumerate().find(|(_, x)| **x <= 0.0) {
                        return Err(Error::invalid(
                            format!("timing.intervals[{i}]"),
                            x,
                            "must be a positive duration in seconds",
                        ));
                    }
                    Some(h.clone())
                }
            };
            (Some(knots), intervals)
        }
    };
    let start = match (&spec.start, &knots) {
        (Some(_), Some(_)) => return Err(not_with_knots("start")),
        (Some(c), None) => config("start", c, &model, &u)?,
        (None, Some(k)) => k[0].clone(),
        (None, None) => return Err(missing("start")),
    };
    let goal = match (&spec.goal, &knots) {
        (Some(_), Some(_)) => return Err(not_with_knots("goal")),
        (Some(c), None) => config("goal", c, &model, &u)?,
        (None, Some(k)) => k[k.len() - 1].clone(),
        (None, None) => return Err(missing("goal")),
    };
    // Start / goal errors of the problem's own checks (collision, self-collision) show the
    // configuration in the file's units, as written.
    let in_file_units = |q: &[f64]| -> String {
        let v: Vec<String> = q
            .iter()
            .zip(&model.joints)
            .map(|(x, j)| fmt_num(x / u.joint(j.kind)))
            .collect();
        let unit = match model.joints.first().map(|j| j.kind) {
            Some(JointKind::Prismatic) => u.length_name,
            _ => u.angle_name,
        };
        format!("q = [{}] {unit}", v.join(", "))
    };
    let file_values = [
        ("start", in_file_units(&start)),
        ("goal", in_file_units(&goal)),
    ];
    let problem = PlanningProblem::new(model, scene, start, goal, limits).map_err(|e| match e {
        Error::InvalidInput {
            field,
            value,
            reason,
        } => match file_values.iter().find(|(k, _)| *k == field) {
            Some((_, v)) => Error::InvalidInput {
                field,
                value: v.clone(),
                reason,
            },
            None => Error::InvalidInput {
                field,
                value,
                reason,
            },
        },
        other => other,
    })?;
    // Start and goal must keep the clearance margin too.
    problem.padded()?;
    Ok(Scenario {
        name: spec.name,
        description: spec.description,
        path: PathBuf::from(file),
        method,
        seed: spec.seed,
        problem,
        knots,
        intervals,
        planner: spec.planner.unwrap_or_default(),
        echo,
    })
}

fn not_with_knots(key: &str) -> Error {
    Error::invalid(
        key,
        "given",
        "a timing scenario starts and ends at its first and last `timing.knots`",
    )
}

fn missing(key: &str) -> Error {
    Error::invalid(
        key,
        "missing",
        format!("a [{key}] table with `q` or `position` + `rpy` is required"),
    )
}

impl Scenario {
    /// The `[planner]` table as [`PlannerParams`]; errors name the file and the key.
    pub fn planner_params(&self) -> Result<PlannerParams> {
        let p: PlannerParams = toml::Value::Table(self.planner.clone())
            .try_into()
            .map_err(|e: toml::de::Error| Error::Parse {
                file: self.path.display().to_string(),
                message: format!("[planner]: {}", e.message()),
            })?;
        // Validate the sub-tables one by one so that an error names the full key
        // (`planner.path.ga.population_size`, ...) and the file.
        let file = self.path.display().to_string();
        let at = |prefix: &'static str| {
            let file = file.clone();
            move |e: Error| Error::Parse {
                file: file.clone(),
                message: e.prefixed(prefix).to_string(),
            }
        };
        p.path.ga.validate().map_err(at("planner.path.ga."))?;
        p.path
            .adjacency
            .ga
            .validate()
            .map_err(at("planner.path.adjacency.ga."))?;
        p.path.validate().map_err(at("planner.path."))?;
        p.timing.ga.validate().map_err(at("planner.timing.ga."))?;
        p.trajectory
            .ga
            .validate()
            .map_err(at("planner.trajectory.ga."))?;
        // These name their fields `trajectory.*` and `search.*` themselves.
        p.trajectory.validate().map_err(at("planner."))?;
        p.search.validate().map_err(at("planner."))?;
        p.rrt.validate().map_err(at("planner.rrt."))?;
        Ok(p)
    }
}

impl Scenario {
    /// A warning when self-collisions go unchecked without the scenario saying so: the
    /// robot has no self-collision pairs (a robot file with `self_collision = []`, an SRDF
    /// that disables every pair) and `[robot] self_collision = false` is not set.
    pub fn self_collision_warning(&self) -> Option<String> {
        let off = self
            .echo
            .get("robot")
            .and_then(|r| r.get("self_collision"))
            .and_then(toml::Value::as_bool)
            == Some(false);
        let m = &self.problem.model;
        (!off && m.self_collision_pairs.is_empty() && m.segments.len() > 1).then(|| {
            format!(
                "{}: robot {:?} has no self-collision pairs: self-collisions are not checked \
                 (set [robot] self_collision = false to say so)",
                self.path.display(),
                m.name
            )
        })
    }

    /// An error of planning this scenario with `method` ([`crate::planner::plan`]), as an
    /// [`Error::Parse`] naming the file and the scenario key of the field the planner named
    /// (`workspace.max_points` → `planner.path.workspace.max_points`, `knots[2]` →
    /// `timing.knots[2]`, ...). Errors that already name a file are returned unchanged.
    pub fn locate(&self, method: Method, e: Error) -> Error {
        let section = match method {
            Method::Trajectory => "planner.trajectory.",
            _ => "planner.path.",
        };
        let key = |field: &str| -> String {
            let top = field.split(['.', '[']).next().unwrap_or_default();
            match top {
                "workspace" | "adjacency" => format!("{section}{field}"),
                "timing" | "trajectory" | "search" | "rrt" => format!("planner.{field}"),
                "knots" | "intervals" => format!("timing.{field}"),
                _ => field.to_string(),
            }
        };
        let message = match e {
            Error::Parse { .. } | Error::Io { .. } => return e,
            Error::InvalidInput {
                field,
                value,
                reason,
            } => Error::InvalidInput {
                field: key(&field),
                value,
                reason,
            }
            .to_string(),
            Error::WrongLength {
                field,
                expected,
                got,
            } => Error::WrongLength {
                field: key(&field),
                expected,
                got,
            }
            .to_string(),
            other => other.to_string(),
        };
        Error::Parse {
            file: self.path.display().to_string(),
            message,
        }
    }
}
