//! Obstacle geometry and closed-form segment distances (thesis §2.4.2, §2.5, eq. 2.42–2.84).
//!
//! The robot is shrunk to the axes of its capsules (thesis §2.5: a link becomes the segment
//! [A, B] between two of its significant or interesting points) and each obstacle is grown by
//! its radius. Every obstacle is modelled as a *core* (a point, a segment, a parallelogram, or a
//! solid shape) grown by a radius:
//!
//! | obstacle | core | grown by |
//! |---|---|---|
//! | [`Sphere`] | centre point | `radius` |
//! | [`Capsule`] (the thesis' cylisphere) | segment [a, b] | `radius` |
//! | [`Plate`] (quadrilateral plane, §2.5.3) | parallelogram P1 P2 P4 P3 | `half_thickness` e_p |
//! | [`BoxObstacle`], [`ConvexHull`] | the solid itself | 0 |
//! | [`Mesh`] | the triangle surface | 0 |
//!
//! A plate is therefore a *rounded* slab: the set of points within e_p of the parallelogram.
//! Its faces are the two planes at ±e_p, its rim is a half-cylinder of radius e_p along each
//! edge and a sphere cap at each corner. (The thesis' eq. 2.60–2.84 have sign and index slips;
//! the logic below is derived afresh: the minimum over the segment of the distance to the
//! parallelogram is either zero where the segment crosses the interior, the distance of an
//! endpoint whose projection falls inside, or the distance between the segment and one of
//! the four edges.)
//!
//! [`Proximity::distance`] is the distance from the segment to the core minus the obstacle's
//! radius: the clearance between the robot *axis* and the obstacle surface, negative when the
//! axis penetrates. For boxes and convex hulls parry's contact query gives the signed
//! distance (negative = penetration depth). A [`Mesh`] is a surface: its distance is
//! unsigned outside and negative only while the axis crosses a triangle; an axis wholly
//! enclosed by a closed mesh is *not* reported as colliding.
//!
//! All distance functions are closed form (spheres, capsules, plates) or one parry query
//! (boxes, hulls, meshes) and allocate nothing.

use crate::error::{Error, Result};
use crate::model::Pose;
use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::query;
use parry3d_f64::shape::{ConvexPolyhedron, Cuboid, Shape, TriMesh};

type P3 = Point3<f64>;
type V3 = Vector3<f64>;

/// Closest approach between a segment [A, B] (a robot capsule axis) and an obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proximity {
    /// Distance from the segment to the obstacle's surface: distance to the core minus the
    /// obstacle radius (see the module docs); negative means the segment penetrates.
    pub distance: f64,
    /// Witness point on the segment, `A + t (B − A)`.
    pub on_segment: P3,
    /// Witness point on the obstacle surface (on the core when the segment touches the core).
    pub on_obstacle: P3,
    /// Parameter of `on_segment` on [A, B], in [0, 1].
    pub t: f64,
    /// Unit vector along which `distance` grows when `on_segment` moves (from the obstacle
    /// towards the segment); zero when undefined (the segment touches the core).
    pub normal: V3,
}

/// A sphere obstacle (thesis §2.5.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub center: P3,
    pub radius: f64,
}

/// A cylisphere obstacle (thesis §2.5.2): all points within `radius` of the segment [a, b].
/// Equal endpoints give a sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub a: P3,
    pub b: P3,
    pub radius: f64,
}

/// A quadrilateral plane obstacle (thesis §2.5.3): a parallelogram grown by its half thickness
/// e_p (a rounded slab, see the module docs). Built with [`Plate::from_three_points`] or
/// [`Plate::from_corners`]; the fields are private so that they stay consistent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plate {
    corners: [P3; 4],
    half_thickness: f64,
    /// Corner 0 and the two edge vectors (corner 1 − corner 0, corner 3 − corner 0).
    origin: P3,
    u: V3,
    v: V3,
    /// Unit normal u × v / |u × v|.
    normal: V3,
    /// Dual basis: for w in the plane, w = (w·du) u + (w·dv) v.
    du: V3,
    dv: V3,
    /// Bounding box of the slab (for pruning): centre, in-plane axes, half extents along
    /// (e1, e2) including the rim; the extent along the normal is `half_thickness`.
    obb_center: P3,
    e1: V3,
    e2: V3,
    obb_half: [f64; 2],
}

/// A box obstacle: a cuboid with half extents along the axes of `pose`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxObstacle {
    /// World pose of the box centre and axes.
    pub pose: Pose,
    /// Half side lengths along the box axes, metres (> 0).
    pub half_extents: V3,
}

/// The convex hull of a point set (a parry `ConvexPolyhedron`, world coordinates).
#[derive(Debug, Clone)]
pub struct ConvexHull {
    shape: ConvexPolyhedron,
}

/// A triangle mesh surface (a parry `TriMesh`, world coordinates), e.g. a scanned work cell.
#[derive(Debug, Clone)]
pub struct Mesh {
    shape: TriMesh,
}

/// Any obstacle of a [`Scene`].
#[derive(Debug, Clone)]
pub enum Obstacle {
    Sphere(Sphere),
    Capsule(Capsule),
    Plate(Plate),
    Box(BoxObstacle),
    ConvexHull(ConvexHull),
    Mesh(Mesh),
}

/// Slack (metres) added to every pruning lower bound so that round-off never prunes the
/// true minimiser: pruning gives the same minimum as a brute-force loop.
const PRUNE_SLACK: f64 = 1e-9;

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

    /// Closest point of the parallelogram (the core, without thickness) to `p`.
    pub fn closest_core_point(&self, p: &P3) -> P3 {
        let w = p - self.origin;
        let (al, be) = (w.dot(&self.du), w.dot(&self.dv));
        if (0.0..=1.0).contains(&al) && (0.0..=1.0).contains(&be) {
            return self.origin + self.u * al + self.v * be;
        }
        let mut best = (f64::INFINITY, *p);
        for (a, b) in self.edges() {
            let (_, q) = closest_on_segment(&a, &b, p);
            let d = (q - p).norm_squared();
            if d < best.0 {
                best = (d, q);
            }
        }
        best.1
    }

    #[inline]
    fn edges(&self) -> [(P3, P3); 4] {
        let [c0, c1, c2, c3] = self.corners_exact();
        [(c0, c1), (c1, c2), (c2, c3), (c3, c0)]
    }

    /// Corners of the exact parallelogram used by the distance (corner 2 = c1 + c3 − c0).
    #[inline]
    fn corners_exact(&self) -> [P3; 4] {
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

    /// [`Obstacle::proximity`] if its distance is below `cutoff`, else `None`; a plate is
    /// first rejected by its plane-distance lower bound (distance to the plane ≤ distance to
    /// the parallelogram) without the edge tests.
    #[inline]
    pub fn proximity_below(&self, a: &P3, b: &P3, cutoff: f64) -> Option<Proximity> {
        let m = nalgebra::center(a, b);
        let h = 0.5 * (b - a).norm();
        self.proximity_below_mh(a, b, &m, h, cutoff)
    }

    /// As [`Obstacle::proximity_below`] with the segment's midpoint `m` and half length `h`
    /// precomputed; cheap shape-specific lower bounds reject far obstacles first: the
    /// midpoint-to-axis distance minus h for a capsule, the midpoint-to-bounding-box distance
    /// minus h and the plane distance of the endpoints for a plate.
    #[inline]
    fn proximity_below_mh(&self, a: &P3, b: &P3, m: &P3, h: f64, cutoff: f64) -> Option<Proximity> {
        match self {
            Obstacle::Plate(p) => {
                let w = m - p.obb_center;
                let ex = (w.dot(&p.e1).abs() - p.obb_half[0]).max(0.0);
                let ey = (w.dot(&p.e2).abs() - p.obb_half[1]).max(0.0);
                let ez = (w.dot(&p.normal).abs() - p.half_thickness).max(0.0);
                let lb = (ex * ex + ey * ey + ez * ez).sqrt() - h;
                if lb >= cutoff + PRUNE_SLACK {
                    return None;
                }
                let da = p.normal.dot(&(a - p.origin));
                let db = p.normal.dot(&(b - p.origin));
                if da * db > 0.0
                    && da.abs().min(db.abs()) - p.half_thickness >= cutoff + PRUNE_SLACK
                {
                    return None;
                }
            }
            Obstacle::Capsule(c) => {
                let (_, q) = closest_on_segment(&c.a, &c.b, m);
                if (q - m).norm() - h - c.radius >= cutoff + PRUNE_SLACK {
                    return None;
                }
            }
            _ => {}
        }
        let prox = self.proximity(a, b);
        (prox.distance < cutoff).then_some(prox)
    }

    /// Closest approach between the segment [a, b] and this obstacle.
    #[inline]
    pub fn proximity(&self, a: &P3, b: &P3) -> Proximity {
        match self {
            Obstacle::Sphere(s) => segment_sphere(a, b, s),
            Obstacle::Capsule(c) => segment_capsule(a, b, c),
            Obstacle::Plate(p) => segment_plate(a, b, p),
            Obstacle::Box(x) => segment_box(a, b, x),
            Obstacle::ConvexHull(h) => segment_convex_hull(a, b, h),
            Obstacle::Mesh(m) => segment_mesh(a, b, m),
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

/// A set of obstacles with a bounding sphere per obstacle (for pruning far pairs).
#[derive(Debug, Clone)]
pub struct Scene {
    obstacles: Vec<Obstacle>,
    bounds: Vec<BoundingSphere>,
}

impl Scene {
    /// Validates every obstacle (errors name `obstacles[i]...`) and computes the bounding spheres.
    pub fn new(obstacles: Vec<Obstacle>) -> Result<Scene> {
        for (i, o) in obstacles.iter().enumerate() {
            o.validate(&format!("obstacles[{i}]"))?;
        }
        let bounds = obstacles.iter().map(Obstacle::bounding_sphere).collect();
        Ok(Scene { obstacles, bounds })
    }

    /// An empty scene.
    pub fn empty() -> Scene {
        Scene {
            obstacles: Vec::new(),
            bounds: Vec::new(),
        }
    }

    /// The obstacles, in the order given.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The bounding sphere of each obstacle.
    pub fn bounds(&self) -> &[BoundingSphere] {
        &self.bounds
    }

    /// Number of obstacles.
    pub fn len(&self) -> usize {
        self.obstacles.len()
    }

    /// True when there are no obstacles.
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// The obstacle closest to the segment [a, b], among those whose proximity distance is
    /// below `cutoff`; `None` if there is none. An obstacle is skipped without an exact query
    /// when the bounding-sphere lower bound |m − c| − h − R (m, h: segment midpoint and half
    /// length; c, R: obstacle bounding sphere) is not below the best distance found so far
    /// (or `cutoff`). Allocation-free.
    #[inline]
    pub fn closest(&self, a: &P3, b: &P3, cutoff: f64) -> Option<(usize, Proximity)> {
        let m = nalgebra::center(a, b);
        let h = 0.5 * (b - a).norm();
        let mut best = cutoff;
        let mut found = None;
        for (i, (o, bs)) in self.obstacles.iter().zip(&self.bounds).enumerate() {
            let reach = best + h + bs.radius + PRUNE_SLACK;
            if reach <= 0.0 || (m - bs.center).norm_squared() >= reach * reach {
                continue;
            }
            if let Some(p) = o.proximity_below_mh(a, b, &m, h, best) {
                best = p.distance;
                found = Some((i, p));
            }
        }
        found
    }
}

/// Parameter and point of the closest point of segment [a, b] to `p` (t = 0 when a = b).
#[inline]
pub fn closest_on_segment(a: &P3, b: &P3, p: &P3) -> (f64, P3) {
    let d = b - a;
    let dd = d.norm_squared();
    let t = if dd > 0.0 {
        ((p - a).dot(&d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (t, a + d * t)
}

/// Closest points of two segments [p1, q1] and [p2, q2] (Ericson 2005, §5.1.9), robust for
/// parallel and degenerate (zero-length) segments: returns (s, t, c1, c2) with
/// c1 = p1 + s (q1 − p1) and c2 = p2 + t (q2 − p2).
#[inline]
pub fn closest_segment_segment(p1: &P3, q1: &P3, p2: &P3, q2: &P3) -> (f64, f64, P3, P3) {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    let (s, t);
    if a <= 0.0 && e <= 0.0 {
        s = 0.0;
        t = 0.0;
    } else if a <= 0.0 {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= 0.0 {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut ss = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut tt = (b * ss + f) / e;
            if tt < 0.0 {
                tt = 0.0;
                ss = (-c / a).clamp(0.0, 1.0);
            } else if tt > 1.0 {
                tt = 1.0;
                ss = ((b - c) / a).clamp(0.0, 1.0);
            }
            if denom <= 1e-10 * a * e {
                // Nearly parallel: the line–line solution is ill-conditioned; the minimum is
                // also attained at (or within round-off of) an endpoint projection.
                let mut best = ((p1 + d1 * ss) - (p2 + d2 * tt)).norm_squared();
                let cands = [
                    (0.0, (f / e).clamp(0.0, 1.0)),
                    (1.0, ((f + b) / e).clamp(0.0, 1.0)),
                    ((-c / a).clamp(0.0, 1.0), 0.0),
                    (((b - c) / a).clamp(0.0, 1.0), 1.0),
                ];
                for (cs, ct) in cands {
                    let d = ((p1 + d1 * cs) - (p2 + d2 * ct)).norm_squared();
                    if d < best {
                        best = d;
                        ss = cs;
                        tt = ct;
                    }
                }
            }
            s = ss;
            t = tt;
        }
    }
    (s, t, p1 + d1 * s, p2 + d2 * t)
}

/// Builds a proximity from a witness on the segment and one on the core, growing the core
/// by `radius`.
#[inline]
fn grown(on_segment: P3, t: f64, core: P3, radius: f64) -> Proximity {
    let w = on_segment - core;
    let d = w.norm();
    if d > 0.0 {
        let n = w / d;
        Proximity {
            distance: d - radius,
            on_segment,
            on_obstacle: core + n * radius,
            t,
            normal: n,
        }
    } else {
        Proximity {
            distance: -radius,
            on_segment,
            on_obstacle: core,
            t,
            normal: V3::zeros(),
        }
    }
}

/// Segment–sphere distance (thesis eq. 2.42 flow: project the centre on the segment, clamp
/// to [A, B], subtract the radius).
#[inline]
pub fn segment_sphere(a: &P3, b: &P3, s: &Sphere) -> Proximity {
    let (t, p) = closest_on_segment(a, b, &s.center);
    grown(p, t, s.center, s.radius)
}

/// Segment–cylisphere distance (thesis §2.5.2): the segment–segment distance minus the
/// radius. A zero-length capsule is a sphere.
#[inline]
pub fn segment_capsule(a: &P3, b: &P3, c: &Capsule) -> Proximity {
    let (t, _, p, q) = closest_segment_segment(a, b, &c.a, &c.b);
    grown(p, t, q, c.radius)
}

/// Segment–plate distance (thesis §2.5.3, eq. 2.60–2.84 re-derived): zero to the
/// parallelogram if the segment crosses its interior, otherwise the least of the endpoints'
/// distances (when their projections fall inside) and the four segment–edge distances;
/// minus the half thickness e_p.
#[inline]
pub fn segment_plate(a: &P3, b: &P3, p: &Plate) -> Proximity {
    let n = &p.normal;
    let wa = a - p.origin;
    let wb = b - p.origin;
    let da = n.dot(&wa);
    let db = n.dot(&wb);
    let inside = |w: &V3| {
        let al = w.dot(&p.du);
        let be = w.dot(&p.dv);
        (0.0..=1.0).contains(&al) && (0.0..=1.0).contains(&be)
    };
    if da * db <= 0.0 && da != db {
        // Crosses (or touches) the plane at a single point.
        let t = (da / (da - db)).clamp(0.0, 1.0);
        let x = a + (b - a) * t;
        if inside(&(x - p.origin)) {
            return Proximity {
                distance: -p.half_thickness,
                on_segment: x,
                on_obstacle: x,
                t,
                normal: V3::zeros(),
            };
        }
    }
    // (squared distance, t, point on segment, point on core)
    let mut best = (f64::INFINITY, 0.0, *a, *a);
    let (ia, ib) = (inside(&wa), inside(&wb));
    if ia {
        best = (da * da, 0.0, *a, a - n * da);
    }
    if ib && db * db < best.0 {
        best = (db * db, 1.0, *b, b - n * db);
    }
    if ia && ib && da * db > 0.0 {
        // The whole segment projects inside (convexity) on one side of the plane: the
        // distance to the parallelogram is the plane distance, least at an endpoint.
        return grown(best.2, best.1, best.3, p.half_thickness);
    }
    for (e0, e1) in p.edges() {
        let (t, _, c1, c2) = closest_segment_segment(a, b, &e0, &e1);
        let d = (c1 - c2).norm_squared();
        if d < best.0 {
            best = (d, t, c1, c2);
        }
    }
    grown(best.2, best.1, best.3, p.half_thickness)
}

fn parry_proximity(
    a: &P3,
    b: &P3,
    pa: &P3,
    pb: &P3,
    shape: &dyn Shape,
    to_world: Option<&Pose>,
) -> Proximity {
    let seg = parry3d_f64::shape::Segment::new(*pa, *pb);
    let id = Isometry3::identity();
    let c = query::contact(&id, &seg, &id, shape, f64::MAX)
        .ok()
        .flatten()
        .expect("parry contact between a segment and a convex shape or mesh");
    let (p1, p2, n) = match to_world {
        Some(pose) => (
            pose * c.point1,
            pose * c.point2,
            pose.rotation * (-c.normal1.into_inner()),
        ),
        None => (c.point1, c.point2, -c.normal1.into_inner()),
    };
    let (t, on_segment) = closest_on_segment(a, b, &p1);
    Proximity {
        distance: c.dist,
        on_segment,
        on_obstacle: p2,
        t,
        normal: n,
    }
}

/// Segment–box signed distance (parry contact query in the box frame; negative = depth).
pub fn segment_box(a: &P3, b: &P3, x: &BoxObstacle) -> Proximity {
    let pa = x.pose.inverse_transform_point(a);
    let pb = x.pose.inverse_transform_point(b);
    let cub = Cuboid::new(x.half_extents);
    parry_proximity(a, b, &pa, &pb, &cub, Some(&x.pose))
}

/// Segment–convex-hull signed distance (parry contact query; negative = depth).
pub fn segment_convex_hull(a: &P3, b: &P3, h: &ConvexHull) -> Proximity {
    parry_proximity(a, b, a, b, &h.shape, None)
}

/// Segment–mesh distance (parry contact query against the triangle surface; negative only
/// while the segment crosses a triangle).
pub fn segment_mesh(a: &P3, b: &P3, m: &Mesh) -> Proximity {
    parry_proximity(a, b, a, b, &m.shape, None)
}

/// Gradient of [`Proximity::distance`] with respect to the joint variables, given the point
/// Jacobians `ja`, `jb` of the segment endpoints A and B (from
/// [`crate::kinematics::point_jacobian`]): ∂d/∂q_k = n · ((1 − t) J_A[k] + t J_B[k]). By the
/// envelope theorem this holds whatever the obstacle witness does as t varies, provided the
/// minimising pair is unique. Writes zeros and returns `false` when the normal is undefined
/// (the segment touches the obstacle core).
#[inline]
pub fn distance_gradient(prox: &Proximity, ja: &[V3], jb: &[V3], out: &mut [f64]) -> bool {
    debug_assert!(ja.len() == out.len() && jb.len() == out.len());
    let n = prox.normal;
    let t = prox.t;
    for ((o, a), b) in out.iter_mut().zip(ja).zip(jb) {
        *o = n.dot(&(a * (1.0 - t) + b * t));
    }
    n != V3::zeros()
}
