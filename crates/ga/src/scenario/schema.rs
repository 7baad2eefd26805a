//! The file structure of a scenario (serde; unknown keys are rejected everywhere).

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileSpec {
    pub(super) name: String,
    #[serde(default)]
    pub(super) description: String,
    pub(super) method: String,
    #[serde(default)]
    pub(super) seed: u64,
    pub(super) units: UnitsSpec,
    pub(super) robot: RobotSpec,
    pub(super) start: Option<ConfigSpec>,
    pub(super) goal: Option<ConfigSpec>,
    /// Deserialized one by one so that errors name `obstacles[i]`.
    #[serde(default)]
    pub(super) obstacles: Vec<toml::Value>,
    pub(super) limits: Option<LimitsSpec>,
    pub(super) planner: Option<toml::Table>,
    pub(super) timing: Option<TimingSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct UnitsSpec {
    pub(super) angle: String,
    pub(super) length: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RobotSpec {
    pub(super) builtin: Option<String>,
    pub(super) file: Option<String>,
    pub(super) urdf: Option<String>,
    pub(super) base_link: Option<String>,
    pub(super) tip_link: Option<String>,
    pub(super) srdf: Option<String>,
    pub(super) skip_meshes: Option<bool>,
    pub(super) self_collision: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ConfigSpec {
    pub(super) q: Option<Vec<f64>>,
    pub(super) position: Option<Vec<f64>>,
    pub(super) rpy: Option<Vec<f64>>,
    pub(super) q_ref: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum ObstacleSpec {
    Sphere {
        center: Vec<f64>,
        radius: f64,
    },
    /// An exact cylinder (flat caps) between the centres `a` and `b` of its end faces.
    Cylinder {
        a: Vec<f64>,
        b: Vec<f64>,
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
pub(super) struct LimitsSpec {
    pub(super) use_model_limits: Option<bool>,
    pub(super) velocity: Option<Vec<f64>>,
    pub(super) acceleration: Option<Vec<f64>>,
    pub(super) jerk: Option<Vec<f64>>,
    pub(super) torque: Option<Vec<f64>>,
    pub(super) power: Option<Vec<f64>>,
    pub(super) energy: Option<f64>,
    pub(super) clearance: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TimingSpec {
    pub(super) knots: Vec<Vec<f64>>,
    pub(super) intervals: Option<Vec<f64>>,
}
