//! Obstacle geometry for the collision checks: the obstacle models of thesis §2.4.2 and §2.5
//! (spheres, cylispheres/capsules, quadrilateral plates; also exact cylinders, boxes, convex
//! hulls and meshes), the distance from a segment of the robot's wired model (§2.1: capsule
//! axes between its significant and interesting points) to each of them, and the [`Scene`]
//! that finds the closest obstacle, pruning far ones by cheap lower bounds.
//!
//! - [`shapes`]: the obstacle types and their validation;
//! - [`distance`]: segment–obstacle distances (eq. 2.42–2.84) and their gradient;
//! - [`scene`]: a set of obstacles and its closest-obstacle queries.

mod bounds;
pub mod distance;
mod lanes;
pub mod scene;
pub mod shapes;

pub use distance::{
    closest_on_segment, closest_segment_segment, distance_gradient, segment_box, segment_capsule,
    segment_convex_hull, segment_cylinder, segment_mesh, segment_plate, segment_sphere, Proximity,
};
pub use scene::Scene;
pub(crate) use scene::SegmentQuery;
pub use shapes::{
    BoundingSphere, BoxObstacle, Capsule, ConvexHull, Cylinder, Mesh, Obstacle, Plate, Sphere,
    PLATE_TOLERANCE,
};
