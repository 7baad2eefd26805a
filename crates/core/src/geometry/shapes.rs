//! The obstacle types (thesis §2.4.2, §2.5) and their validation. Every obstacle is a *core*
//! grown by a radius:
//!
//! | obstacle | core | grown by |
//! |---|---|---|
//! | [`Sphere`] | centre point | `radius` |
//! | [`Capsule`] (the thesis' cylisphere) | segment [a, b] | `radius` |
//! | [`Cylinder`] (flat end caps) | the solid itself | 0 |
//! | [`Plate`] (quadrilateral plane, §2.5.3) | parallelogram P1 P2 P4 P3 | `half_thickness` e_p |
//! | [`BoxObstacle`], [`ConvexHull`] | the solid itself | 0 |
//! | [`Mesh`] | the triangle surface | 0 |
//!
//! A plate is therefore a *rounded* slab: the set of points within e_p of the parallelogram.
//! Its faces are the two planes at ±e_p, its rim is a half-cylinder of radius e_p along each
//! edge and a sphere cap at each corner.

use crate::error::{Error, Result};
use crate::model::Pose;
use nalgebra::{Point3, Vector3};
use parry3d_f64::shape::{ConvexPolyhedron, TriMesh};
use serde::{Deserialize, Serialize};

type P3 = Point3<f64>;
type V3 = Vector3<f64>;

/// A sphere obstacle (thesis §2.5.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sphere {
    pub center: P3,
    pub radius: f64,
}

/// A cylisphere obstacle (thesis §2.5.2): all points within `radius` of the segment [a, b].
/// Equal endpoints give a sphere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Capsule {
    pub a: P3,
    pub b: P3,
    pub radius: f64,
}

/// An exact cylinder obstacle with flat end caps: the points within `radius` of its axis
/// whose coordinate along the axis lies within ±`length`/2 of `center`. Its capsule
/// ([`Cylinder::capsule`]) is the cylisphere of §2.5.2 that contains it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cylinder {
    pub center: P3,
    /// Unit vector along the axis.
    pub axis: V3,
    pub radius: f64,
    /// Full length along the axis, metres.
    pub length: f64,
}

/// A quadrilateral plane obstacle (thesis §2.5.3): a parallelogram grown by its half thickness
/// e_p (a rounded slab, see the module docs). Built with [`Plate::from_three_points`] or
/// [`Plate::from_corners`]; the fields are private so that they stay consistent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Plate {
    corners: [P3; 4],
    pub(super) half_thickness: f64,
    /// Corner 0 and the two edge vectors (corner 1 − corner 0, corner 3 − corner 0).
    pub(super) origin: P3,
    pub(super) u: V3,
    pub(super) v: V3,
    /// Unit normal u × v / |u × v|.
    pub(super) normal: V3,
    /// Dual basis: for w in the plane, w = (w·du) u + (w·dv) v.
    pub(super) du: V3,
    pub(super) dv: V3,
    /// Bounding box of the slab (for pruning): centre, in-plane axes, half extents along
    /// (e1, e2) including the rim; the extent along the normal is `half_thickness`.
    pub(super) obb_center: P3,
    pub(super) e1: V3,
    pub(super) e2: V3,
    pub(super) obb_half: [f64; 2],
}

/// A box obstacle: a cuboid with half extents along the axes of `pose`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxObstacle {
    /// World pose of the box centre and axes.
    pub pose: Pose,
    /// Half side lengths along the box axes, metres (> 0).
    pub half_extents: V3,
}

/// The convex hull of a point set (a parry `ConvexPolyhedron`, world coordinates).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ConvexHull {
    pub(super) shape: ConvexPolyhedron,
}

/// A triangle mesh surface (a parry `TriMesh`, world coordinates), e.g. a scanned work cell.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Mesh {
    pub(super) shape: TriMesh,
}

/// Any obstacle of a [`Scene`](super::Scene).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Obstacle {
    Sphere(Sphere),
    Capsule(Capsule),
    Plate(Plate),
    Cylinder(Cylinder),
    Box(BoxObstacle),
    ConvexHull(ConvexHull),
    Mesh(Mesh),
}

/// A sphere containing a whole obstacle (or a robot segment), used to prune far pairs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundingSphere {
    pub center: P3,
    pub radius: f64,
}

fn check_point(field: &str, p: &P3) -> Result<()> {
    for k in 0..3 {
        if !p[k].is_finite() {
            return Err(Error::invalid(
                format!("{field}[{k}]"),
                p[k],
                "must be a finite number",
            ));
        }
    }
    Ok(())
}

fn check_positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(field, v, "must be a positive finite number"))
    }
}

fn fmt_p(p: &P3) -> String {
    format!("({}, {}, {})", p.x, p.y, p.z)
}

impl Sphere {
    /// A validated sphere (finite centre, radius > 0).
    pub fn new(center: P3, radius: f64) -> Result<Sphere> {
        let s = Sphere { center, radius };
        s.validate("sphere")?;
        Ok(s)
    }

    /// Checks the fields; errors name `field.center[k]` or `field.radius`.
    pub fn validate(&self, field: &str) -> Result<()> {
        check_point(&format!("{field}.center"), &self.center)?;
        check_positive(&format!("{field}.radius"), self.radius)
    }
}

impl Capsule {
    /// A validated cylisphere (finite endpoints, radius > 0; equal endpoints are a sphere).
    pub fn new(a: P3, b: P3, radius: f64) -> Result<Capsule> {
        let c = Capsule { a, b, radius };
        c.validate("capsule")?;
        Ok(c)
    }

    /// Checks the fields; errors name `field.a[k]`, `field.b[k]` or `field.radius`.
    pub fn validate(&self, field: &str) -> Result<()> {
        check_point(&format!("{field}.a"), &self.a)?;
        check_point(&format!("{field}.b"), &self.b)?;
        check_positive(&format!("{field}.radius"), self.radius)
    }
}

impl Cylinder {
    /// A validated cylinder: finite centre, `axis` a finite non-zero vector (normalised
    /// here), radius and length > 0.
    pub fn new(center: P3, axis: V3, radius: f64, length: f64) -> Result<Cylinder> {
        let n = axis.norm();
        if !(n.is_finite() && n > 0.0) {
            return Err(Error::invalid(
                "cylinder.axis",
                format!("({}, {}, {})", axis.x, axis.y, axis.z),
                "must be a finite non-zero vector",
            ));
        }
        let c = Cylinder {
            center,
            axis: axis / n,
            radius,
            length,
        };
        c.validate("cylinder")?;
        Ok(c)
    }

    /// The cylinder whose axis is the local z axis of `pose` (centred at its origin).
    pub fn from_pose(pose: &Pose, radius: f64, length: f64) -> Result<Cylinder> {
        Cylinder::new(
            P3::from(pose.translation.vector),
            pose.rotation * V3::z(),
            radius,
            length,
        )
    }

    /// Checks the fields; errors name `field.center[k]`, `field.axis` (a unit vector within
    /// 1e-9), `field.radius` or `field.length`.
    pub fn validate(&self, field: &str) -> Result<()> {
        check_point(&format!("{field}.center"), &self.center)?;
        let n = self.axis.norm();
        if !((n - 1.0).abs() <= 1e-9) {
            return Err(Error::invalid(
                format!("{field}.axis"),
                format!("({}, {}, {})", self.axis.x, self.axis.y, self.axis.z),
                "must be a unit vector",
            ));
        }
        check_positive(&format!("{field}.radius"), self.radius)?;
        check_positive(&format!("{field}.length"), self.length)
    }

    /// The two ends of the axis, `center ∓ axis · length / 2`.
    pub fn ends(&self) -> (P3, P3) {
        let h = self.axis * (0.5 * self.length);
        (self.center - h, self.center + h)
    }

    /// The smallest capsule containing the cylinder (its axis grown by its radius); VAMP and
    /// the thesis' cylisphere model cylinders that way.
    pub fn capsule(&self) -> Capsule {
        let (a, b) = self.ends();
        Capsule {
            a,
            b,
            radius: self.radius,
        }
    }
}

/// Relative tolerance of the plate validation (times the longest edge).
pub const PLATE_TOLERANCE: f64 = 1e-6;

impl Plate {
    /// Thesis form (§2.5.3): three corners P1, P2, P3 with P1 adjacent to P2 and P3, and
    /// P4 = P2 + P3 − P1. The corners in cyclic order are P1, P2, P4, P3.
    pub fn from_three_points(p1: P3, p2: P3, p3: P3, half_thickness: f64) -> Result<Plate> {
        for (k, p) in [("p1", &p1), ("p2", &p2), ("p3", &p3)] {
            check_point(&format!("plate.{k}"), p)?;
        }
        let p4 = P3::from(p2.coords + p3.coords - p1.coords);
        Plate::build([p1, p2, p4, p3], half_thickness, "plate.p2", "plate.p3")
    }

    /// Four corners in cyclic order around the plate (Tables 3.2, 3.5, 4.6), validated as a
    /// planar parallelogram within [`PLATE_TOLERANCE`] × the longest edge: a degenerate edge,
    /// collinear corners, a non-planar quadrilateral or a planar non-parallelogram is an error
    /// naming the offending corner and its value.
    pub fn from_corners(corners: [P3; 4], half_thickness: f64) -> Result<Plate> {
        for (k, p) in corners.iter().enumerate() {
            check_point(&format!("plate.corners[{k}]"), p)?;
        }
        let [c0, c1, c2, c3] = corners;
        let u = c1 - c0;
        let v = c3 - c0;
        let scale = u
            .norm()
            .max(v.norm())
            .max((c2 - c1).norm())
            .max((c3 - c2).norm());
        let tol = PLATE_TOLERANCE * scale;
        if scale > 0.0 && u.norm() > tol && v.norm() > tol {
            let n = u.cross(&v);
            if n.norm() > tol * scale {
                let n = n.normalize();
                let off = n.dot(&(c2 - c0));
                if off.abs() > tol {
                    return Err(Error::invalid(
                        "plate.corners[2]",
                        fmt_p(&c2),
                        format!(
                            "the four corners are not planar: {off:e} m off the plane of the other three"
                        ),
                    ));
                }
                let expected = P3::from(c1.coords + c3.coords - c0.coords);
                let gap = (c2 - expected).norm();
                if gap > tol {
                    return Err(Error::invalid(
                        "plate.corners[2]",
                        fmt_p(&c2),
                        format!(
                            "not a parallelogram in cyclic order: expected corners[1] + corners[3] − corners[0] = {} (off by {gap:e} m)",
                            fmt_p(&expected)
                        ),
                    ));
                }
            }
        }
        Plate::build(
            corners,
            half_thickness,
            "plate.corners[1]",
            "plate.corners[3]",
        )
    }

    fn build(corners: [P3; 4], half_thickness: f64, fu: &str, fv: &str) -> Result<Plate> {
        check_positive("plate.half_thickness", half_thickness)?;
        let origin = corners[0];
        let u = corners[1] - origin;
        let v = corners[3] - origin;
        let scale = u.norm().max(v.norm());
        if !(scale > 0.0) {
            return Err(Error::invalid(
                fu,
                fmt_p(&corners[1]),
                "degenerate plate: all corners coincide",
            ));
        }
        let tol = PLATE_TOLERANCE * scale;
        if u.norm() <= tol {
            return Err(Error::invalid(
                fu,
                fmt_p(&corners[1]),
                "degenerate plate: this corner coincides with the first one",
            ));
        }
        if v.norm() <= tol {
            return Err(Error::invalid(
                fv,
                fmt_p(&corners[3]),
                "degenerate plate: this corner coincides with the first one",
            ));
        }
        let n = u.cross(&v);
        if n.norm() <= tol * scale {
            return Err(Error::invalid(
                fv,
                fmt_p(&corners[3]),
                "degenerate plate: the corners are collinear",
            ));
        }
        let normal = n.normalize();
        let (uu, uv, vv) = (u.dot(&u), u.dot(&v), v.dot(&v));
        let det = uu * vv - uv * uv;
        let du = (u * vv - v * uv) / det;
        let dv = (v * uu - u * uv) / det;
        let obb_center = origin + (u + v) * 0.5;
        let e1 = u / u.norm();
        let e2 = normal.cross(&e1);
        let mut obb_half = [0.0f64; 2];
        for c in [origin, origin + u, origin + u + v, origin + v] {
            let w = c - obb_center;
            obb_half[0] = obb_half[0].max(w.dot(&e1).abs());
            obb_half[1] = obb_half[1].max(w.dot(&e2).abs());
        }
        // The rounded rim reaches e_p beyond the edges; plus a round-off margin: the box
        // must contain the whole slab.
        let margin = half_thickness + 1e-12 * scale;
        obb_half = obb_half.map(|x| x + margin);
        Ok(Plate {
            obb_center,
            e1,
            e2,
            obb_half,
            corners,
            half_thickness,
            origin,
            u,
            v,
            normal,
            du,
            dv,
        })
    }

    /// The corners in cyclic order (for the three-point form: P1, P2, P4, P3).
    pub fn corners(&self) -> [P3; 4] {
        self.corners
    }

    /// Half thickness e_p, metres.
    pub fn half_thickness(&self) -> f64 {
        self.half_thickness
    }

    /// Unit normal of the plate plane.
    pub fn normal(&self) -> V3 {
        self.normal
    }

    #[inline]
    pub(super) fn edges(&self) -> [(P3, P3); 4] {
        let [c0, c1, c2, c3] = self.corners_exact();
        [(c0, c1), (c1, c2), (c2, c3), (c3, c0)]
    }

    /// Corners of the exact parallelogram used by the distance (corner 2 = c1 + c3 − c0).
    #[inline]
    pub(super) fn corners_exact(&self) -> [P3; 4] {
        let o = self.origin;
        [o, o + self.u, o + self.u + self.v, o + self.v]
    }
}

impl BoxObstacle {
    /// A validated box (proper rotation, finite translation, half extents > 0).
    pub fn new(pose: Pose, half_extents: V3) -> Result<BoxObstacle> {
        let b = BoxObstacle { pose, half_extents };
        b.validate("box")?;
        Ok(b)
    }

    /// Checks the fields; errors name `field.pose...` or `field.half_extents[k]`.
    pub fn validate(&self, field: &str) -> Result<()> {
        check_point(
            &format!("{field}.pose.translation"),
            &P3::from(self.pose.translation.vector),
        )?;
        let m = self.pose.rotation.matrix();
        let err = (m.transpose() * m - nalgebra::Matrix3::identity()).norm();
        if !(err <= 1e-6 && (m.determinant() - 1.0).abs() <= 1e-6) {
            return Err(Error::invalid(
                format!("{field}.pose.rotation"),
                format!("{m:?}"),
                "must be a proper rotation",
            ));
        }
        for k in 0..3 {
            check_positive(&format!("{field}.half_extents[{k}]"), self.half_extents[k])?;
        }
        Ok(())
    }
}

impl ConvexHull {
    /// The convex hull of `points` (world coordinates). Needs at least four finite,
    /// non-coplanar points.
    pub fn from_points(points: &[P3]) -> Result<ConvexHull> {
        for (i, p) in points.iter().enumerate() {
            check_point(&format!("convex_hull.points[{i}]"), p)?;
        }
        if points.len() < 4 {
            return Err(Error::invalid(
                "convex_hull.points",
                format!("{} points", points.len()),
                "a convex hull needs at least 4 non-coplanar points",
            ));
        }
        let shape = ConvexPolyhedron::from_convex_hull(points).ok_or_else(|| {
            Error::invalid(
                "convex_hull.points",
                format!("{} points", points.len()),
                "degenerate: the points are coplanar or collinear",
            )
        })?;
        let aabb = shape.local_aabb();
        if !(aabb.extents().min() > 0.0) {
            return Err(Error::invalid(
                "convex_hull.points",
                format!("{} points", points.len()),
                "degenerate: the hull has no volume",
            ));
        }
        Ok(ConvexHull { shape })
    }

    /// The parry shape.
    pub fn shape(&self) -> &ConvexPolyhedron {
        &self.shape
    }
}

impl Mesh {
    /// A triangle mesh from world-coordinate vertices and triangles of vertex indices.
    pub fn new(vertices: Vec<P3>, triangles: Vec<[u32; 3]>) -> Result<Mesh> {
        for (i, p) in vertices.iter().enumerate() {
            check_point(&format!("mesh.vertices[{i}]"), p)?;
        }
        if triangles.is_empty() {
            return Err(Error::invalid(
                "mesh.triangles",
                0,
                "a mesh needs at least one triangle",
            ));
        }
        let n = vertices.len();
        for (i, t) in triangles.iter().enumerate() {
            for (k, &ix) in t.iter().enumerate() {
                if ix as usize >= n {
                    return Err(Error::invalid(
                        format!("mesh.triangles[{i}][{k}]"),
                        ix,
                        format!("there are {n} vertices"),
                    ));
                }
            }
            let [a, b, c] = t.map(|ix| vertices[ix as usize]);
            let area2 = (b - a).cross(&(c - a)).norm();
            let scale = (b - a).norm_squared().max((c - a).norm_squared());
            if !(area2 > 1e-12 * scale) || scale == 0.0 {
                return Err(Error::invalid(
                    format!("mesh.triangles[{i}]"),
                    format!("{t:?}"),
                    "degenerate triangle (zero area)",
                ));
            }
        }
        let shape = TriMesh::new(vertices, triangles)
            .map_err(|e| Error::invalid("mesh", format!("{e:?}"), "parry rejected the mesh"))?;
        Ok(Mesh { shape })
    }

    /// The parry shape.
    pub fn shape(&self) -> &TriMesh {
        &self.shape
    }
}

impl Obstacle {
    /// A validated sphere obstacle.
    pub fn sphere(center: P3, radius: f64) -> Result<Obstacle> {
        Sphere::new(center, radius).map(Obstacle::Sphere)
    }
    /// A validated cylisphere obstacle.
    pub fn capsule(a: P3, b: P3, radius: f64) -> Result<Obstacle> {
        Capsule::new(a, b, radius).map(Obstacle::Capsule)
    }
    /// A validated exact cylinder (flat caps): centre, axis direction (normalised), radius,
    /// full length.
    pub fn cylinder(center: P3, axis: V3, radius: f64, length: f64) -> Result<Obstacle> {
        Cylinder::new(center, axis, radius, length).map(Obstacle::Cylinder)
    }
    /// A plate from three points (P4 = P2 + P3 − P1).
    pub fn plate_from_three_points(
        p1: P3,
        p2: P3,
        p3: P3,
        half_thickness: f64,
    ) -> Result<Obstacle> {
        Plate::from_three_points(p1, p2, p3, half_thickness).map(Obstacle::Plate)
    }
    /// A plate from four corners in cyclic order.
    pub fn plate_from_corners(corners: [P3; 4], half_thickness: f64) -> Result<Obstacle> {
        Plate::from_corners(corners, half_thickness).map(Obstacle::Plate)
    }
    /// A validated box obstacle.
    pub fn cuboid(pose: Pose, half_extents: V3) -> Result<Obstacle> {
        BoxObstacle::new(pose, half_extents).map(Obstacle::Box)
    }
    /// A convex hull obstacle.
    pub fn convex_hull(points: &[P3]) -> Result<Obstacle> {
        ConvexHull::from_points(points).map(Obstacle::ConvexHull)
    }
    /// A triangle mesh obstacle.
    pub fn mesh(vertices: Vec<P3>, triangles: Vec<[u32; 3]>) -> Result<Obstacle> {
        Mesh::new(vertices, triangles).map(Obstacle::Mesh)
    }

    /// Checks an obstacle whose public fields may have been set directly; `field` prefixes
    /// the error's field name.
    pub fn validate(&self, field: &str) -> Result<()> {
        match self {
            Obstacle::Sphere(s) => s.validate(field),
            Obstacle::Capsule(c) => c.validate(field),
            Obstacle::Cylinder(c) => c.validate(field),
            Obstacle::Box(b) => b.validate(field),
            // Private fields: validated at construction.
            Obstacle::Plate(_) | Obstacle::ConvexHull(_) | Obstacle::Mesh(_) => Ok(()),
        }
    }

    /// A sphere that contains the obstacle (including its radius or thickness).
    pub fn bounding_sphere(&self) -> BoundingSphere {
        match self {
            Obstacle::Sphere(s) => BoundingSphere {
                center: s.center,
                radius: s.radius,
            },
            Obstacle::Capsule(c) => BoundingSphere {
                center: nalgebra::center(&c.a, &c.b),
                radius: 0.5 * (c.b - c.a).norm() + c.radius,
            },
            Obstacle::Cylinder(c) => BoundingSphere {
                center: c.center,
                radius: (0.5 * c.length).hypot(c.radius) * (1.0 + 1e-12),
            },
            Obstacle::Plate(p) => {
                let cs = p.corners_exact();
                let center = P3::from((cs[0].coords + cs[2].coords) * 0.5);
                let r = cs.iter().map(|c| (c - center).norm()).fold(0.0, f64::max);
                BoundingSphere {
                    center,
                    radius: r + p.half_thickness,
                }
            }
            Obstacle::Box(b) => BoundingSphere {
                center: P3::from(b.pose.translation.vector),
                radius: b.half_extents.norm(),
            },
            Obstacle::ConvexHull(h) => points_sphere(h.shape.points()),
            Obstacle::Mesh(m) => points_sphere(m.shape.vertices()),
        }
    }
}

fn points_sphere(points: &[P3]) -> BoundingSphere {
    let mut lo = V3::repeat(f64::INFINITY);
    let mut hi = V3::repeat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    let center = P3::from((lo + hi) * 0.5);
    let radius = points
        .iter()
        .map(|p| (p - center).norm())
        .fold(0.0, f64::max);
    // Round-off margin so the sphere surely contains every vertex.
    BoundingSphere {
        center,
        radius: radius * (1.0 + 1e-12) + 1e-12,
    }
}
