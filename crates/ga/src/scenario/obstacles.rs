//! The `[[obstacles]]` of a scenario as pumaga obstacles (thesis §2.5: spheres,
//! cylispheres, plates; also boxes, convex hulls and meshes), with errors naming the file's
//! keys.

use super::schema::ObstacleSpec;
use super::units::{point, points, positive_length, Units};
use pumaga_core::error::check_vector;
use pumaga_core::geometry::Obstacle;
use pumaga_core::nalgebra::{Translation3, Vector3};
use pumaga_core::robot_file::rotation_from_rpy;
use pumaga_core::{Error, Pose, Result};

pub(super) fn obstacle(key: &str, o: &ObstacleSpec, u: &Units) -> Result<Obstacle> {
    let k = |s: &str| format!("{key}.{s}");
    match o {
        ObstacleSpec::Sphere { center, radius } => Obstacle::sphere(
            point(&k("center"), center, u)?,
            positive_length(&k("radius"), *radius, u)?,
        ),
        ObstacleSpec::Cylinder { a, b, radius } => {
            let (a, b) = (point(&k("a"), a, u)?, point(&k("b"), b, u)?);
            let axis = b - a;
            let length = axis.norm();
            if length.is_nan() || length <= 0.0 {
                return Err(Error::Parse {
                    file: String::new(),
                    message: format!(
                        "{key} (cylinder): {} = {} equals {}: the end faces must differ",
                        k("b"),
                        fmt_point(&b),
                        k("a")
                    ),
                });
            }
            Obstacle::cylinder(
                pumaga_core::nalgebra::center(&a, &b),
                axis / length,
                positive_length(&k("radius"), *radius, u)?,
                length,
            )
        }
        ObstacleSpec::Cylisphere { a, b, radius } => {
            let (a, b) = (point(&k("a"), a, u)?, point(&k("b"), b, u)?);
            if a == b {
                return Err(Error::Parse {
                    file: String::new(),
                    message: format!(
                        "{key} (cylisphere): {} = {} equals {}: a cylisphere needs two \
                         different axis ends (for a ball use type = \"sphere\")",
                        k("b"),
                        fmt_point(&b),
                        k("a")
                    ),
                });
            }
            Obstacle::capsule(a, b, positive_length(&k("radius"), *radius, u)?)
        }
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

fn fmt_point(p: &pumaga_core::nalgebra::Point3<f64>) -> String {
    format!("[{}, {}, {}]", p.x, p.y, p.z)
}

/// The scenario key of a field named by the geometry constructors (`plate.p2`,
/// `plate.corners[1]`, `capsule.radius`, ...): `obstacles[i].points[1]`,
/// `obstacles[i].corners[1]`, ...
pub(super) fn file_key(key: &str, field: &str) -> String {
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
            ObstacleSpec::Cylinder { .. } => "cylinder",
            ObstacleSpec::Cylisphere { .. } => "cylisphere",
            ObstacleSpec::Plate { .. } => "plate",
            ObstacleSpec::Box { .. } => "box",
            ObstacleSpec::ConvexHull { .. } => "convex_hull",
            ObstacleSpec::Mesh { .. } => "mesh",
        }
    }
}
