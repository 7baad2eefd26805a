//! Shared fixtures of the pumaga benchmarks: thesis Example 1 (Tables 3.1, 3.2).

use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::nalgebra::Point3;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Example 1's initial configuration (Table 3.1), radians.
pub fn example1_start() -> [f64; 6] {
    [59.09, -145.38, 13.03, 1.13, 31.68, 0.0].map(|d| d * DEG)
}

/// Example 1's final configuration (Table 3.1), radians.
pub fn example1_goal() -> [f64; 6] {
    [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0].map(|d| d * DEG)
}

fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
    Point3::new(x, y, z)
}

/// Ten primitives: the three spheres, three cylispheres and three plates of Table 3.2
/// (plates as four cyclic corners, e_p = 0.01 m) and a tenth sphere below the robot.
pub fn ten_primitives() -> Scene {
    let o = vec![
        Obstacle::sphere(p(-0.85, -0.40, 0.50), 0.15).unwrap(),
        Obstacle::sphere(p(-0.75, 0.00, 0.50), 0.15).unwrap(),
        Obstacle::sphere(p(-0.60, 0.20, 0.30), 0.15).unwrap(),
        Obstacle::capsule(p(-0.85, -0.5, 0.0), p(-0.85, -0.5, 2.0), 0.15).unwrap(),
        Obstacle::capsule(p(-0.75, 0.0, 0.0), p(-0.75, 0.0, 2.0), 0.15).unwrap(),
        Obstacle::capsule(p(-0.7, 0.2, 0.0), p(-0.7, 0.2, 2.0), 0.15).unwrap(),
        Obstacle::plate_from_corners(
            [
                p(-0.7, -0.35, 0.0),
                p(-0.7, -0.35, 2.0),
                p(-1.5, -0.35, 2.0),
                p(-1.5, -0.35, 0.0),
            ],
            0.01,
        )
        .unwrap(),
        Obstacle::plate_from_corners(
            [
                p(-0.5, 0.0, 0.0),
                p(-0.5, 0.0, 2.0),
                p(-1.3, 0.0, 2.0),
                p(-1.3, 0.0, 0.0),
            ],
            0.01,
        )
        .unwrap(),
        Obstacle::plate_from_corners(
            [
                p(-0.5, 0.3, 0.0),
                p(-0.5, 0.3, 2.0),
                p(-1.3, 0.3, 2.0),
                p(-1.3, 0.3, 0.0),
            ],
            0.01,
        )
        .unwrap(),
        Obstacle::sphere(p(0.3, 0.3, -0.9), 0.2).unwrap(),
    ];
    Scene::new(o).unwrap()
}

/// [`ten_primitives`] turned by `angle` about the world z axis (so that no cylisphere or plate
/// is axis-aligned any more); with the robot's base turned by the same angle the relative
/// geometry, and so the clearance, is that of the original.
pub fn ten_primitives_rotated(angle: f64) -> Scene {
    let r = pumaga_core::nalgebra::Rotation3::from_axis_angle(
        &pumaga_core::nalgebra::Vector3::z_axis(),
        angle,
    );
    let o = ten_primitives()
        .obstacles()
        .iter()
        .map(|o| match o {
            Obstacle::Sphere(s) => Obstacle::sphere(r * s.center, s.radius).unwrap(),
            Obstacle::Capsule(c) => Obstacle::capsule(r * c.a, r * c.b, c.radius).unwrap(),
            Obstacle::Plate(p) => {
                Obstacle::plate_from_corners(p.corners().map(|c| r * c), p.half_thickness())
                    .unwrap()
            }
            _ => unreachable!("the fixture has spheres, capsules and plates only"),
        })
        .collect();
    Scene::new(o).unwrap()
}

/// Example 1's three spheres.
pub fn three_spheres() -> Scene {
    Scene::new(vec![
        Obstacle::sphere(p(-0.85, -0.40, 0.50), 0.15).unwrap(),
        Obstacle::sphere(p(-0.75, 0.00, 0.50), 0.15).unwrap(),
        Obstacle::sphere(p(-0.60, 0.20, 0.30), 0.15).unwrap(),
    ])
    .unwrap()
}
