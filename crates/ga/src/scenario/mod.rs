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

use crate::problem::{Limits, PlanningProblem};
use pumaga_core::error::check_vector;
use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::ik::{self, IkWorkspace, NumIkOptions, PumaIk};
use pumaga_core::nalgebra::{Point3, Translation3, Vector3};
use pumaga_core::robot_file::rotation_from_rpy;
use pumaga_core::urdf::UrdfOptions;
use pumaga_core::{Error, JointKind, Model, Pose, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The methods a scenario may name (`method = "..."`): the GA path planner (chapter 3),
/// path + time optimizer (`indirect`, §3.4), direct trajectory planning (chapter 4), the time
/// optimizer alone on given knots (`timing`), and the search-based comparison planners of
/// Rubio et al. (`astar`, `uniform_cost`, `greedy`).
pub const METHODS: &[&str] = &[
    "path",
    "indirect",
    "trajectory",
    "timing",
    "astar",
    "uniform_cost",
    "greedy",
];

/// A parsed and validated scenario, in SI units and radians.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// `name` of the file.
    pub name: String,
    /// `description` (empty when absent).
    pub description: String,
    /// The file the scenario was read from (the label given to [`parse_scenario`]).
    pub path: PathBuf,
    /// One of [`METHODS`].
    pub method: String,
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
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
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

// ---------------------------------------------------------------------------------------
// File structure (serde, unknown keys rejected everywhere).

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSpec {
    name: String,
    #[serde(default)]
    description: String,
    method: String,
    #[serde(default)]
    seed: u64,
    units: UnitsSpec,
    robot: RobotSpec,
    start: Option<ConfigSpec>,
    goal: Option<ConfigSpec>,
    /// Deserialized one by one so that errors name `obstacles[i]`.
    #[serde(default)]
    obstacles: Vec<toml::Value>,
    limits: Option<LimitsSpec>,
    planner: Option<toml::Table>,
    timing: Option<TimingSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct UnitsSpec {
    angle: String,
    length: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotSpec {
    builtin: Option<String>,
    file: Option<String>,
    urdf: Option<String>,
    base_link: Option<String>,
    tip_link: Option<String>,
    skip_meshes: Option<bool>,
    self_collision: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConfigSpec {
    q: Option<Vec<f64>>,
    position: Option<Vec<f64>>,
    rpy: Option<Vec<f64>>,
    q_ref: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum ObstacleSpec {
    Sphere {
        center: Vec<f64>,
        radius: f64,
    },
    #[serde(alias = "capsule")]
    Cylisphere {
        a: Vec<f64>,
        b: Vec<f64>,
        radius: f64,
    },
    Plate {
        points: Option<Vec<Vec<f64>>>,
        corners: Option<Vec<Vec<f64>>>,
        half_thickness: f64,
    },
    Box {
        center: Vec<f64>,
        half_extents: Vec<f64>,
        rpy: Option<Vec<f64>>,
    },
    ConvexHull {
        points: Vec<Vec<f64>>,
    },
    Mesh {
        vertices: Vec<Vec<f64>>,
        triangles: Vec<[u32; 3]>,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsSpec {
    use_model_limits: Option<bool>,
    velocity: Option<Vec<f64>>,
    acceleration: Option<Vec<f64>>,
    jerk: Option<Vec<f64>>,
    torque: Option<Vec<f64>>,
    power: Option<Vec<f64>>,
    energy: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TimingSpec {
    knots: Vec<Vec<f64>>,
    intervals: Option<Vec<f64>>,
}

// ---------------------------------------------------------------------------------------
// Conversion and validation.

/// Scale factors of the file's units.
#[derive(Debug, Clone, Copy)]
struct Units {
    /// Radians per file angle unit.
    angle: f64,
    /// Metres per file length unit.
    length: f64,
    angle_name: &'static str,
    length_name: &'static str,
}

impl Units {
    fn from_spec(u: &UnitsSpec) -> Result<Units> {
        let (angle, angle_name) = match u.angle.as_str() {
            "deg" => (std::f64::consts::PI / 180.0, "deg"),
            "rad" => (1.0, "rad"),
            other => {
                return Err(Error::invalid(
                    "units.angle",
                    format!("{other:?}"),
                    "expected \"deg\" or \"rad\"",
                ))
            }
        };
        let (length, length_name) = match u.length.as_str() {
            "m" => (1.0, "m"),
            "mm" => (1e-3, "mm"),
            other => {
                return Err(Error::invalid(
                    "units.length",
                    format!("{other:?}"),
                    "expected \"m\" or \"mm\"",
                ))
            }
        };
        Ok(Units {
            angle,
            length,
            angle_name,
            length_name,
        })
    }

    /// Scale of joint `j`'s position unit (angle for revolute, length for prismatic).
    fn joint(&self, kind: JointKind) -> f64 {
        match kind {
            JointKind::Revolute => self.angle,
            JointKind::Prismatic => self.length,
        }
    }

    fn joint_name(&self, kind: JointKind) -> &'static str {
        match kind {
            JointKind::Revolute => self.angle_name,
            JointKind::Prismatic => self.length_name,
        }
    }
}

fn point(field: &str, v: &[f64], u: &Units) -> Result<Point3<f64>> {
    check_vector(field, v, 3)?;
    Ok(Point3::new(v[0], v[1], v[2]) * u.length)
}

/// A length that must be positive (radii, half thicknesses): the error names the file's key.
fn positive_length(field: &str, v: f64, u: &Units) -> Result<f64> {
    if !(v.is_finite() && v > 0.0) {
        return Err(Error::invalid(
            field,
            format!("{v} {}", u.length_name),
            "must be a positive finite length",
        ));
    }
    Ok(v * u.length)
}

fn points(field: &str, v: &[Vec<f64>], u: &Units) -> Result<Vec<Point3<f64>>> {
    v.iter()
        .enumerate()
        .map(|(i, p)| point(&format!("{field}[{i}]"), p, u))
        .collect()
}

/// A configuration in file units → radians / metres, checked against the joint limits.
fn configuration(field: &str, q: &[f64], model: &Model, u: &Units) -> Result<Vec<f64>> {
    check_vector(field, q, model.dof())?;
    let mut out = Vec::with_capacity(q.len());
    for (i, (j, &v)) in model.joints.iter().zip(q).enumerate() {
        let s = u.joint(j.kind);
        let x = v * s;
        if !j.limits.contains(x) {
            return Err(Error::invalid(
                format!("{field}[{i}]"),
                format!("{v} {}", u.joint_name(j.kind)),
                format!(
                    "outside the limits [{}, {}] {} of joint {}",
                    fmt_num(j.limits.min / s),
                    fmt_num(j.limits.max / s),
                    u.joint_name(j.kind),
                    j.name
                ),
            ));
        }
        out.push(x);
    }
    Ok(out)
}

fn fmt_num(x: f64) -> String {
    let r = (x * 1e6).round() / 1e6;
    format!("{r}")
}

fn load_robot(r: &RobotSpec, base_dir: &Path) -> Result<Model> {
    let n = [r.builtin.is_some(), r.file.is_some(), r.urdf.is_some()]
        .iter()
        .filter(|x| **x)
        .count();
    if n != 1 {
        return Err(Error::invalid(
            "robot",
            format!("{n} sources"),
            "give exactly one of `builtin`, `file` or `urdf`",
        ));
    }
    if r.urdf.is_none() {
        for (k, present) in [
            ("robot.base_link", r.base_link.is_some()),
            ("robot.tip_link", r.tip_link.is_some()),
            ("robot.skip_meshes", r.skip_meshes.is_some()),
        ] {
            if present {
                return Err(Error::invalid(k, "given", "only allowed with `robot.urdf`"));
            }
        }
    }
    let resolve = |p: &str| -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            base_dir.join(p)
        }
    };
    let model = if let Some(name) = &r.builtin {
        pumaga_core::robots::builtin(name).ok_or_else(|| {
            Error::invalid(
                "robot.builtin",
                format!("{name:?}"),
                "unknown built-in robot (known: \"puma560\")",
            )
        })?
    } else if let Some(f) = &r.file {
        let p = resolve(f);
        pumaga_core::robot_file::load_robot_file(&p).map_err(|e| Error::Parse {
            file: String::new(),
            message: format!("robot.file = {f:?}: {e}"),
        })?
    } else {
        let f = r.urdf.as_deref().unwrap_or_default();
        let p = resolve(f);
        let opts = UrdfOptions {
            skip_meshes: r.skip_meshes.unwrap_or(false),
            ..UrdfOptions::default()
        };
        pumaga_core::urdf::load_urdf(&p, r.base_link.as_deref(), r.tip_link.as_deref(), &opts)
            .map_err(|e| Error::Parse {
                file: String::new(),
                message: format!("robot.urdf = {f:?}: {e}"),
            })?
    };
    let mut model = model;
    if r.self_collision == Some(false) {
        model.self_collision_pairs.clear();
    }
    Ok(model)
}

fn obstacle(key: &str, o: &ObstacleSpec, u: &Units) -> Result<Obstacle> {
    let k = |s: &str| format!("{key}.{s}");
    match o {
        ObstacleSpec::Sphere { center, radius } => Obstacle::sphere(
            point(&k("center"), center, u)?,
            positive_length(&k("radius"), *radius, u)?,
        ),
        ObstacleSpec::Cylisphere { a, b, radius } => Obstacle::capsule(
            point(&k("a"), a, u)?,
            point(&k("b"), b, u)?,
            positive_length(&k("radius"), *radius, u)?,
        ),
        ObstacleSpec::Plate {
            points: p3,
            corners,
            half_thickness,
        } => {
            let e = positive_length(&k("half_thickness"), *half_thickness, u)?;
            match (p3, corners) {
                (Some(p), None) => {
                    if p.len() != 3 {
                        return Err(Error::WrongLength {
                            field: k("points"),
                            expected: 3,
                            got: p.len(),
                        });
                    }
                    let p = points(&k("points"), p, u)?;
                    Obstacle::plate_from_three_points(p[0], p[1], p[2], e)
                }
                (None, Some(c)) => {
                    if c.len() != 4 {
                        return Err(Error::WrongLength {
                            field: k("corners"),
                            expected: 4,
                            got: c.len(),
                        });
                    }
                    let c = points(&k("corners"), c, u)?;
                    Obstacle::plate_from_corners([c[0], c[1], c[2], c[3]], e)
                }
                _ => Err(Error::invalid(
                    key,
                    "plate",
                    "give exactly one of `points` (P1, P2, P3; P4 = P2 + P3 − P1) or \
                     `corners` (four corners in cyclic order)",
                )),
            }
        }
        ObstacleSpec::Box {
            center,
            half_extents,
            rpy,
        } => {
            let c = point(&k("center"), center, u)?;
            let h = point(&k("half_extents"), half_extents, u)?;
            for (i, &x) in half_extents.iter().enumerate() {
                positive_length(&format!("{}[{i}]", k("half_extents")), x, u)?;
            }
            let r = match rpy {
                Some(r) => {
                    check_vector(&k("rpy"), r, 3)?;
                    rotation_from_rpy(&(Vector3::new(r[0], r[1], r[2]) * u.angle))
                }
                None => pumaga_core::nalgebra::Rotation3::identity(),
            };
            Obstacle::cuboid(Pose::from_parts(Translation3::from(c.coords), r), h.coords)
        }
        ObstacleSpec::ConvexHull { points: p } => {
            Obstacle::convex_hull(&points(&k("points"), p, u)?)
        }
        ObstacleSpec::Mesh {
            vertices,
            triangles,
        } => Obstacle::mesh(points(&k("vertices"), vertices, u)?, triangles.clone()),
    }
    .map_err(|e| match e {
        Error::InvalidInput {
            field,
            value,
            reason,
        } => Error::Parse {
            file: String::new(),
            message: format!(
                "{key} ({}): {}",
                o.kind(),
                Error::InvalidInput {
                    field: file_key(key, &field),
                    value,
                    reason
                }
            ),
        },
        Error::WrongLength { .. } => Error::Parse {
            file: String::new(),
            message: format!("{key} ({}): {e}", o.kind()),
        },
        other => other,
    })
}

/// The scenario key of a field named by the geometry constructors (`plate.p2`,
/// `plate.corners[1]`, `capsule.radius`, ...): `obstacles[i].points[1]`,
/// `obstacles[i].corners[1]`, ...
fn file_key(key: &str, field: &str) -> String {
    let rest = field.split_once('.').map_or(field, |(_, r)| r);
    let rest = match rest {
        "p1" => "points[0]",
        "p2" => "points[1]",
        "p3" => "points[2]",
        r => r,
    };
    format!("{key}.{rest}")
}

impl ObstacleSpec {
    fn kind(&self) -> &'static str {
        match self {
            ObstacleSpec::Sphere { .. } => "sphere",
            ObstacleSpec::Cylisphere { .. } => "cylisphere",
            ObstacleSpec::Plate { .. } => "plate",
            ObstacleSpec::Box { .. } => "box",
            ObstacleSpec::ConvexHull { .. } => "convex_hull",
            ObstacleSpec::Mesh { .. } => "mesh",
        }
    }
}

/// A joint-rate limit vector (velocity, acceleration, jerk) in file units per second^k.
fn rate_limit(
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

fn limits(spec: &Option<LimitsSpec>, model: &Model, u: &Units) -> Result<Limits> {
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
    l.validate(n)?;
    Ok(l)
}

/// A configuration given as joint values or as a tool pose (solved by IK).
fn config(key: &str, c: &ConfigSpec, model: &Model, u: &Units) -> Result<Vec<f64>> {
    match (&c.q, &c.position) {
        (Some(q), None) => {
            for (k, present) in [("rpy", c.rpy.is_some()), ("q_ref", c.q_ref.is_some())] {
                if present {
                    return Err(Error::invalid(
                        format!("{key}.{k}"),
                        "given",
                        "only allowed with a tool pose (`position`, `rpy`), not with `q`",
                    ));
                }
            }
            configuration(&format!("{key}.q"), q, model, u)
        }
        (None, Some(p)) => {
            let pos = point(&format!("{key}.position"), p, u)?;
            let Some(r) = &c.rpy else {
                return Err(Error::invalid(
                    format!("{key}.rpy"),
                    "missing",
                    "a tool pose needs both `position` and `rpy`",
                ));
            };
            check_vector(&format!("{key}.rpy"), r, 3)?;
            let rot = rotation_from_rpy(&(Vector3::new(r[0], r[1], r[2]) * u.angle));
            let target = Pose::from_parts(Translation3::from(pos.coords), rot);
            let q_ref = match &c.q_ref {
                Some(q) => configuration(&format!("{key}.q_ref"), q, model, u)?,
                None => model
                    .joints
                    .iter()
                    .map(|j| 0.0_f64.clamp(j.limits.min, j.limits.max))
                    .collect(),
            };
            let solved = if let Ok(pik) = PumaIk::new(model) {
                pik.solve(&target, &q_ref).map(|s| s.best().to_vec())
            } else {
                let mut ws = IkWorkspace::new(model);
                ik::solve_pose(model, &mut ws, &target, &q_ref, &NumIkOptions::default())
                    .map(|q| q.to_vec())
            };
            solved.map_err(|e| Error::Parse {
                file: String::new(),
                message: format!(
                    "{key}.position = {p:?}, {key}.rpy = {r:?}: inverse kinematics failed: {e}"
                ),
            })
        }
        (q, p) => Err(Error::invalid(
            key,
            if q.is_some() && p.is_some() {
                "both `q` and `position`"
            } else {
                "neither `q` nor `position`"
            },
            "give exactly one of `q` (joint values) or `position` + `rpy` (tool pose)",
        )),
    }
}

fn build(spec: FileSpec, echo: toml::Table, file: &str, base_dir: &Path) -> Result<Scenario> {
    if !METHODS.contains(&spec.method.as_str()) {
        return Err(Error::invalid(
            "method",
            format!("{:?}", spec.method),
            format!("unknown method (known: {})", METHODS.join(", ")),
        ));
    }
    let u = Units::from_spec(&spec.units)?;
    let model = load_robot(&spec.robot, base_dir)?;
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
    let is_timing = spec.method == "timing";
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
    Ok(Scenario {
        name: spec.name,
        description: spec.description,
        path: PathBuf::from(file),
        method: spec.method,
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

/// Parameters of every planning method, from a scenario's `[planner]` table: `[planner.path]`
/// ([`crate::path::PathParams`]), `[planner.timing]`
/// ([`crate::timing::TimeOptimizerParams`]), `[planner.trajectory]`
/// ([`crate::trajectory::TrajectoryParams`]) and `[planner.search]`
/// ([`crate::search::SearchParams`]; the graph searches also use `[planner.path]`'s
/// `workspace` and `adjacency`); each method reads the sections it uses, the rest keep their
/// defaults.
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    pub path: crate::path::PathParams,
    pub timing: crate::timing::TimeOptimizerParams,
    pub trajectory: crate::trajectory::TrajectoryParams,
    pub search: crate::search::SearchParams,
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
                message: prefixed(e, prefix).to_string(),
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
        Ok(p)
    }
}

/// `e` with `prefix` put before the field it names.
fn prefixed(e: Error, prefix: &str) -> Error {
    match e {
        Error::InvalidInput {
            field,
            value,
            reason,
        } => Error::InvalidInput {
            field: format!("{prefix}{field}"),
            value,
            reason,
        },
        Error::WrongLength {
            field,
            expected,
            got,
        } => Error::WrongLength {
            field: format!("{prefix}{field}"),
            expected,
            got,
        },
        other => other,
    }
}
