//! MotionBenchMaker problems (Chamzas et al., RA-L 2022) as VAMP ships them, in the
//! `mbm-json/1` export: per problem set, problems with a start, joint-space goals and
//! obstacles (boxes and cylinders) in the planning frame, the URDF's root link (Panda:
//! `panda_link0`; UR5: `offset_link`).
//!
//! The data is not part of pumaga: [`data_dir`] finds it (`PUMAGA_MBM_DIR`, or
//! `shared/external/mbm` one or two levels above the workspace root).

use crate::error::{Error, Result};
use crate::geometry::{Cylinder, Obstacle, Scene};
use crate::model::{Model, Pose};
use crate::urdf::{load_urdf, load_urdf_with_srdf, UrdfOptions};
use nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A whole `mbm_<robot>.json` file.
#[derive(Debug, Clone, Deserialize)]
pub struct MbmFile {
    /// `"mbm-json/1"`.
    pub format: String,
    /// `"panda"` or `"ur5"`.
    pub robot: String,
    /// Joint names, in the order of every configuration.
    pub joints: Vec<String>,
    /// Problem sets by name (`bookshelf_small`, `table_pick`, ...).
    pub problems: BTreeMap<String, Vec<MbmProblem>>,
}

/// One planning problem.
#[derive(Debug, Clone, Deserialize)]
pub struct MbmProblem {
    pub index: usize,
    /// Start configuration, rad.
    pub start: Vec<f64>,
    /// Goal configurations (any one of them), rad.
    pub goals: Vec<Vec<f64>>,
    pub obstacles: Vec<MbmObstacle>,
    /// Whether VAMP's own checker finds start and goal valid.
    #[serde(default)]
    pub vamp_valid: Option<bool>,
}

/// An obstacle of a problem: its pose is `position` and the unit quaternion `quat_xyzw`.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum MbmObstacle {
    Box {
        #[serde(default)]
        name: String,
        position: [f64; 3],
        quat_xyzw: [f64; 4],
        half_extents: [f64; 3],
    },
    /// Axis along the local z axis, `length` the full length.
    Cylinder {
        #[serde(default)]
        name: String,
        position: [f64; 3],
        quat_xyzw: [f64; 4],
        radius: f64,
        length: f64,
    },
}

/// How cylinders become pumaga obstacles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CylinderModel {
    /// The exact cylinder ([`Cylinder`], flat caps).
    #[default]
    Exact,
    /// The capsule around it, as VAMP checks them.
    Capsule,
}

impl MbmObstacle {
    /// The obstacle's name (may be empty).
    pub fn name(&self) -> &str {
        match self {
            MbmObstacle::Box { name, .. } | MbmObstacle::Cylinder { name, .. } => name,
        }
    }

    fn pose(&self, field: &str) -> Result<Pose> {
        let (p, q) = match self {
            MbmObstacle::Box {
                position,
                quat_xyzw,
                ..
            }
            | MbmObstacle::Cylinder {
                position,
                quat_xyzw,
                ..
            } => (position, quat_xyzw),
        };
        crate::error::check_vector(&format!("{field}.position"), p, 3)?;
        let quat = Quaternion::new(q[3], q[0], q[1], q[2]);
        let n = quat.norm();
        if !(n.is_finite() && (n - 1.0).abs() <= 1e-6) {
            return Err(Error::invalid(
                format!("{field}.quat_xyzw"),
                format!("{q:?}"),
                "must be a unit quaternion (x, y, z, w)",
            ));
        }
        let rot = UnitQuaternion::from_quaternion(quat).to_rotation_matrix();
        Ok(Pose::from_parts(Translation3::new(p[0], p[1], p[2]), rot))
    }

    /// The pumaga obstacle; errors name `field` (for example `obstacles[3] (Can1)`) and the
    /// key.
    pub fn to_obstacle(&self, cylinders: CylinderModel, field: &str) -> Result<Obstacle> {
        let pose = self.pose(field)?;
        let renamed = |e: Error| {
            e.map_field(|f| {
                let key = f.split_once('.').map_or(f.as_str(), |(_, k)| k);
                format!("{field}.{key}")
            })
        };
        match self {
            MbmObstacle::Box { half_extents, .. } => {
                Obstacle::cuboid(pose, Vector3::from(*half_extents)).map_err(renamed)
            }
            MbmObstacle::Cylinder { radius, length, .. } => {
                let c = Cylinder::from_pose(&pose, *radius, *length).map_err(renamed)?;
                Ok(match cylinders {
                    CylinderModel::Exact => Obstacle::Cylinder(c),
                    CylinderModel::Capsule => Obstacle::Capsule(c.capsule()),
                })
            }
        }
    }
}

impl MbmProblem {
    /// The problem's obstacles as a [`Scene`].
    pub fn scene(&self, cylinders: CylinderModel) -> Result<Scene> {
        let obstacles = self
            .obstacles
            .iter()
            .enumerate()
            .map(|(k, o)| o.to_obstacle(cylinders, &format!("obstacles[{k}] ({})", o.name())))
            .collect::<Result<Vec<_>>>()?;
        Scene::new(obstacles)
    }
}

/// Parses an `mbm-json/1` file's text (every problem with at least one goal); `file` labels
/// errors.
pub fn parse_mbm(text: &str, file: &str) -> Result<MbmFile> {
    let f: MbmFile = serde_json::from_str(text).map_err(|e| Error::Parse {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    if f.format != "mbm-json/1" {
        return Err(Error::Parse {
            file: file.to_string(),
            message: format!("format `{}`, expected `mbm-json/1`", f.format),
        });
    }
    for (set, problems) in &f.problems {
        if let Some(p) = problems.iter().find(|p| p.goals.is_empty()) {
            return Err(Error::Parse {
                file: file.to_string(),
                message: format!(
                    "problems.{set}[{}].goals: empty (needs a configuration)",
                    p.index
                ),
            });
        }
    }
    Ok(f)
}

/// Reads an `mbm-json/1` file ([`parse_mbm`]).
pub fn load_mbm(path: impl AsRef<Path>) -> Result<MbmFile> {
    let path = path.as_ref();
    let text = crate::fsio::read_input(path)?;
    parse_mbm(&text, &path.display().to_string())
}

/// The MotionBenchMaker data directory (holding `mbm_panda.json`, `mbm_ur5.json` and
/// `robots/`): `$PUMAGA_MBM_DIR` if set, else the first of `../shared/external/mbm` and
/// `../../shared/external/mbm` beside the workspace root (resolved when pumaga-core was
/// compiled) that exists; `None` when none does.
pub fn data_dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("PUMAGA_MBM_DIR") {
        let dir = PathBuf::from(d);
        return dir.is_dir().then_some(dir);
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    ["../shared/external/mbm", "../../shared/external/mbm"]
        .iter()
        .map(|rel| root.join(rel))
        .find(|dir| dir.is_dir())
}

/// The MotionBenchMaker robots of the data directory: `panda` and `ur5`.
pub const ROBOTS: [&str; 2] = ["panda", "ur5"];

/// Acceleration limits for timing the MotionBenchMaker robots, rad/s² (the URDFs give
/// velocity limits only): the Panda's from Franka's datasheet; none published for the UR5,
/// 5 rad/s² assumed. `None` for another robot.
pub fn acceleration_limits(robot: &str) -> Option<&'static [f64]> {
    match robot {
        "panda" => Some(&[15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]),
        "ur5" => Some(&[5.0; 6]),
        _ => None,
    }
}

/// The spherized robot `robot` (`panda` or `ur5`) of the data directory `dir`, with the
/// self-collision pairs VAMP checks: the Panda's SRDF `disable_collisions` removed; for the
/// UR5, VAMP's list `selfpairs_ur5.json` (`ur5.srdf` disables no pair of the force-torque
/// sensor link, which overlaps `wrist_2_link` in every configuration).
pub fn robot_model(dir: &Path, robot: &str) -> Result<Model> {
    let robots = dir.join("robots");
    let urdf = robots.join(format!("{robot}_spherized.urdf"));
    let options = UrdfOptions::default();
    match robot {
        "panda" => load_urdf_with_srdf(urdf, robots.join("panda.srdf"), None, None, &options),
        "ur5" => {
            let mut m = load_urdf(urdf, None, None, &options)?;
            let path = robots.join("selfpairs_ur5.json");
            let file = path.display().to_string();
            let text = std::fs::read_to_string(&path).map_err(|e| Error::Io {
                path: file.clone(),
                message: e.to_string(),
            })?;
            let pairs: Vec<(String, String)> =
                serde_json::from_str(&text).map_err(|e| Error::Parse {
                    file,
                    message: e.to_string(),
                })?;
            let checked = |a: &String, b: &String| {
                pairs
                    .iter()
                    .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
            };
            let links = &m.segment_links;
            let n = m.segments.len();
            m.self_collision_pairs = (0..n)
                .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
                .filter(|&(i, j)| checked(&links[i], &links[j]))
                .collect();
            Ok(m)
        }
        other => Err(Error::invalid(
            "robot",
            other,
            "must be one of the MotionBenchMaker robots: panda, ur5",
        )),
    }
}
