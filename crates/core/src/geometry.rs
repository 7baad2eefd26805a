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
//! axis penetrates. For a box the negative value is the exact penetration depth (separating
//! axes); for a convex hull it is parry's EPA estimate (exact sign, approximate depth). A
//! [`Mesh`] is a surface: its distance is
//! unsigned outside and negative only while the axis crosses a triangle; an axis wholly
//! enclosed by a closed mesh is *not* reported as colliding.
//!
//! All distance functions are closed form (spheres, capsules, plates) or one parry query
//! (boxes, hulls, meshes) and allocate nothing.

use crate::error::{Error, Result};
use crate::model::Pose;
use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::query;
use parry3d_f64::shape::{ConvexPolyhedron, Shape, TriMesh};
use std::mem::MaybeUninit;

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

/// A set of obstacles with a bounding sphere and a cheap shape-specific lower bound per
/// obstacle (for pruning far pairs).
#[derive(Debug, Clone)]
pub struct Scene {
    obstacles: Vec<Obstacle>,
    bounds: Vec<BoundingSphere>,
    /// Per obstacle, the precomputed data of its distance lower bound.
    lower: Vec<LowerBound>,
}

type A3 = [f64; 3];

/// Segments are processed in groups of LANES (vectorised loops over one obstacle).
const LANES: usize = 4;

/// LANES values, one per segment of a group; the element-wise operations compile to SIMD
/// instructions.
#[derive(Debug, Clone, Copy, PartialEq)]
struct V([f64; LANES]);

impl V {
    #[inline(always)]
    fn splat(x: f64) -> V {
        V([x; LANES])
    }
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // one loop over the lanes of three arrays
    fn map2(self, o: V, f: impl Fn(f64, f64) -> f64) -> V {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = f(self.0[l], o.0[l]);
        }
        V(r)
    }
    /// Element-wise minimum (one instruction: the bounds never see NaN, see
    /// [`SegmentData::new`]).
    #[inline(always)]
    fn min(self, o: V) -> V {
        self.map2(o, |a, b| if a < b { a } else { b })
    }
    #[inline(always)]
    fn max(self, o: V) -> V {
        self.map2(o, |a, b| if a > b { a } else { b })
    }
    #[inline(always)]
    fn sqrt(self) -> V {
        V(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn unit_clamp(self) -> V {
        self.max(V::splat(0.0)).min(V::splat(1.0))
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl std::ops::$tr for V {
            type Output = V;
            #[inline(always)]
            fn $f(self, o: V) -> V {
                self.map2(o, |a, b| a $op b)
            }
        }
        impl std::ops::$tr<f64> for V {
            type Output = V;
            #[inline(always)]
            fn $f(self, o: f64) -> V {
                self.map2(V::splat(o), |a, b| a $op b)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

/// A 3-vector of lanes.
type V3L = [V; 3];

#[inline(always)]
fn dot_l(x: &V3L, y: &V3L) -> V {
    x[0] * y[0] + x[1] * y[1] + x[2] * y[2]
}

/// c · x for a constant vector c.
#[inline(always)]
fn dot_cl(c: &A3, x: &V3L) -> V {
    x[0] * c[0] + x[1] * c[1] + x[2] * c[2]
}

/// c − x for a constant vector c.
#[inline(always)]
fn csub_l(c: &A3, x: &V3L) -> V3L {
    [
        V::splat(c[0]) - x[0],
        V::splat(c[1]) - x[1],
        V::splat(c[2]) - x[2],
    ]
}

/// x − y s.
#[inline(always)]
fn sub_scaled_l(x: &V3L, y: &V3L, s: V) -> V3L {
    [x[0] - y[0] * s, x[1] - y[1] * s, x[2] - y[2] * s]
}

/// x − c s for a constant vector c.
#[inline(always)]
fn sub_cscaled_l(x: &V3L, c: &A3, s: V) -> V3L {
    [x[0] - s * c[0], x[1] - s * c[1], x[2] - s * c[2]]
}

#[inline(always)]
fn sub_l(x: &V3L, y: &V3L) -> V3L {
    [x[0] - y[0], x[1] - y[1], x[2] - y[2]]
}

/// LANES robot segments [a, b] with the quantities the lower bounds need, one lane each.
#[derive(Debug, Clone, Copy)]
struct SegmentLanes {
    a: V3L,
    b: V3L,
    /// b − a.
    d: V3L,
    /// 1 / max(|b − a|², 1e-200).
    inv_dd: V,
    /// Midpoint and half length.
    m: V3L,
    h: V,
    /// Per world coordinate, min and max of a and b (the segment's bounding box).
    lo: V3L,
    hi: V3L,
}

impl SegmentLanes {
    /// Lane `l` holds segment `ends[l]`; also returns per lane whether the bounds apply to it:
    /// false for non-finite or absurdly large coordinates (its pairs are then evaluated
    /// exactly). With |a|, |b| < 1e100 every bound is finite (no NaN), and its round-off
    /// stays far below [`PRUNE_SLACK`] for coordinates up to 1e5 m.
    #[inline(always)]
    fn of(ends: &[(P3, P3); LANES]) -> (SegmentLanes, [bool; LANES]) {
        let coord = |f: &dyn Fn(&(P3, P3)) -> f64| V(std::array::from_fn(|l| f(&ends[l])));
        let a: V3L = std::array::from_fn(|j| coord(&|e| e.0[j]));
        let b: V3L = std::array::from_fn(|j| coord(&|e| e.1[j]));
        let d = sub_l(&b, &a);
        let dd = dot_l(&d, &d);
        let m: V3L = std::array::from_fn(|j| (a[j] + b[j]) * 0.5);
        let lo: V3L = std::array::from_fn(|j| a[j].min(b[j]));
        let hi: V3L = std::array::from_fn(|j| a[j].max(b[j]));
        // A segment shorter than 1e-100 m is a point (t is then arbitrary in [0, 1]).
        let inv_dd = V::splat(1.0) / dd.max(V::splat(1e-200));
        let h = dd.sqrt() * 0.5;
        let (aa, bb) = (dot_l(&a, &a), dot_l(&b, &b));
        let bounded = std::array::from_fn(|l| aa.0[l] < 1e200 && bb.0[l] < 1e200);
        (
            SegmentLanes {
                a,
                b,
                d,
                inv_dd,
                m,
                h,
                lo,
                hi,
            },
            bounded,
        )
    }
}

/// Data of a cheap lower bound on [`Obstacle::proximity`]`(a, b).distance` (exact up to
/// round-off, which [`PRUNE_SLACK`] covers).
#[derive(Debug, Clone, Copy)]
enum LowerBound {
    /// Distance from the segment to the point `c`, minus `radius` (a sphere: exact; a very
    /// short capsule: its midpoint, radius grown by its half length).
    Point { c: A3, radius: f64 },
    /// A capsule whose core is {p0 + z u : z ∈ [z0, z1]} (u unit, p0 ⊥ u). For segment points
    /// s and core points c, |s − c|² = |s⊥ − p0|² + (u·s − z)², so the squared core distance is
    /// at least min |s⊥ − p0|² (the distance of p0 to the projected segment, a point–segment
    /// distance) plus the least squared gap between [u·a, u·b] and [z0, z1]; minus `radius`.
    Axis {
        u: A3,
        p0: A3,
        z0: f64,
        z1: f64,
        radius: f64,
    },
    /// A capsule whose axis is the world axis `k` (up to sign): core {c : c_k ∈ [z0, z1],
    /// (c_i, c_j) = p0} with (i, j) the other two axes. As `Axis` in world coordinates: the
    /// distance of p0 to the segment's projection on the (i, j) plane, combined with the gap
    /// between [min, max] of the segment's k coordinate and [z0, z1]; minus `radius`.
    AxisAligned {
        ijk: [usize; 3],
        p0: [f64; 2],
        z0: f64,
        z1: f64,
        radius: f64,
    },
    /// A plate whose parallelogram is an axis-aligned rectangle (edges along world axes): the
    /// box [lo, hi] (zero thickness along the normal) contains it; as `Flat` with the world
    /// axes (the projections are the coordinates, no products).
    Aabb { lo: A3, hi: A3, radius: f64 },
    /// A plate: its parallelogram lies in the flat oriented box (orthonormal `axes`, centre
    /// coordinates `offsets` = axis·centre, `half` extents, `half[2]` ≈ 0 along the normal).
    /// The squared distance of a segment to a box is at least the sum over the axes of the
    /// squared gap between the segment's and the box's projections; minus `radius` (e_p).
    Flat {
        axes: [A3; 3],
        offsets: A3,
        half: A3,
        radius: f64,
    },
    /// A box (its own axes, as `Flat`), whose distance is negative when overlapping: when no
    /// gap separates the projections, the bounding-sphere bound.
    Solid {
        axes: [A3; 3],
        offsets: A3,
        half: A3,
    },
    /// The bounding-sphere bound |m − c| − h − R (m, h: segment midpoint and half length).
    Ball,
    /// No bound (absurdly large coordinates): always evaluated exactly.
    None,
}

/// Σ_j gap_j² of the projections of the segments and of the box on the three axes.
#[inline(always)]
fn box_gaps2(s: &SegmentLanes, axes: &[A3; 3], offsets: &A3, half: &A3) -> V {
    let mut g2 = V::splat(0.0);
    for j in 0..3 {
        let sa = dot_cl(&axes[j], &s.a) - offsets[j];
        let sb = dot_cl(&axes[j], &s.b) - offsets[j];
        let g = (sa.min(sb) - half[j])
            .max(V::splat(-half[j]) - sa.max(sb))
            .max(V::splat(0.0));
        g2 = g2 + g * g;
    }
    g2
}

#[inline(always)]
fn ball_bound(s: &SegmentLanes, bs: &BoundingSphere) -> V {
    let w = csub_l(&bs.center.coords.into(), &s.m);
    dot_l(&w, &w).sqrt() - s.h - bs.radius
}

impl LowerBound {
    fn of(o: &Obstacle, bs: &BoundingSphere) -> LowerBound {
        if !(bs.center.coords.amax() < 1e100 && bs.radius < 1e100) {
            return LowerBound::None;
        }
        match o {
            Obstacle::Sphere(s) => LowerBound::Point {
                c: s.center.coords.into(),
                radius: s.radius,
            },
            Obstacle::Capsule(c) => {
                let w = c.b - c.a;
                let len = w.norm();
                // Exactly along a world axis: the other two coordinates of a and b agree.
                let along: Vec<usize> = (0..3).filter(|&j| w[j] != 0.0).collect();
                if along.len() == 1 {
                    let k = along[0];
                    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                    return LowerBound::AxisAligned {
                        ijk: [i, j, k],
                        p0: [c.a[i], c.a[j]],
                        z0: c.a[k].min(c.b[k]),
                        z1: c.a[k].max(c.b[k]),
                        radius: c.radius,
                    };
                }
                if len > 1e-100 {
                    let u = w / len;
                    let z0 = u.dot(&c.a.coords);
                    let z1 = u.dot(&c.b.coords);
                    LowerBound::Axis {
                        u: u.into(),
                        p0: (c.a.coords - u * z0).into(),
                        z0: z0.min(z1),
                        z1: z0.max(z1),
                        radius: c.radius,
                    }
                } else {
                    LowerBound::Point {
                        c: nalgebra::center(&c.a, &c.b).coords.into(),
                        radius: c.radius + 0.5 * len,
                    }
                }
            }
            Obstacle::Plate(p)
                if [p.u, p.v]
                    .iter()
                    .all(|e| e.iter().filter(|&&x| x != 0.0).count() == 1) =>
            {
                // Edges along world axes: the corners' bounding box is the flat box.
                let cs = p.corners_exact();
                let margin = 1e-12 * p.u.norm().max(p.v.norm());
                let lo = [0, 1, 2]
                    .map(|j| cs.iter().map(|c| c[j]).fold(f64::INFINITY, f64::min) - margin);
                let hi = [0, 1, 2]
                    .map(|j| cs.iter().map(|c| c[j]).fold(f64::NEG_INFINITY, f64::max) + margin);
                LowerBound::Aabb {
                    lo,
                    hi,
                    radius: p.half_thickness,
                }
            }
            Obstacle::Plate(p) => {
                let axes = [p.e1, p.e2, p.normal];
                let center = p.obb_center;
                let mut half = [0.0f64; 3];
                for c in p.corners_exact() {
                    let w = c - center;
                    for j in 0..3 {
                        half[j] = half[j].max(w.dot(&axes[j]).abs());
                    }
                }
                // Round-off margin: the box must contain the whole parallelogram.
                let margin = 1e-12 * p.u.norm().max(p.v.norm());
                LowerBound::Flat {
                    axes: axes.map(Into::into),
                    offsets: axes.map(|e| e.dot(&center.coords)),
                    half: half.map(|x| x + margin),
                    radius: p.half_thickness,
                }
            }
            Obstacle::Box(x) => {
                // In the box frame (where the distance is computed) the box coordinates of a
                // point p are Rᵀ (p − t), i.e. column_j · p − column_j · t.
                let r = x.pose.rotation.matrix();
                let axes = [0, 1, 2].map(|j| r.column(j).into_owned());
                let t = x.pose.translation.vector;
                let he = x.half_extents;
                LowerBound::Solid {
                    axes: axes.map(Into::into),
                    offsets: axes.map(|e| e.dot(&t)),
                    half: [0, 1, 2].map(|j| he[j] * (1.0 + 1e-12)),
                }
            }
            Obstacle::ConvexHull(_) | Obstacle::Mesh(_) => LowerBound::Ball,
        }
    }

    /// A finer bound than [`LowerBound::eval`] for one segment, for the flat boxes (plates):
    /// the least of the box-gap bounds of the segment's four quarters (every point of the
    /// segment lies in one of them; each quarter's projections are narrower, so its gaps are
    /// wider); −∞ for the other obstacles (NaN for non-finite segments: never prunes).
    #[inline]
    fn refined(&self, a: &P3, b: &P3) -> f64 {
        // Projections of a and b on the box axes and the box intervals.
        let (sa, sb, lo, hi, radius) = match self {
            LowerBound::Aabb { lo, hi, radius } => {
                (a.coords.into(), b.coords.into(), *lo, *hi, *radius)
            }
            LowerBound::Flat {
                axes,
                offsets,
                half,
                radius,
            } => {
                let pa: A3 = std::array::from_fn(|j| {
                    axes[j][0] * a[0] + axes[j][1] * a[1] + axes[j][2] * a[2] - offsets[j]
                });
                let pb: A3 = std::array::from_fn(|j| {
                    axes[j][0] * b[0] + axes[j][1] * b[1] + axes[j][2] * b[2] - offsets[j]
                });
                (pa, pb, half.map(|h| -h), *half, *radius)
            }
            _ => return f64::NEG_INFINITY,
        };
        let sa: A3 = sa;
        let sb: A3 = sb;
        const PIECES: usize = 4;
        let mut least = f64::INFINITY;
        for q in 0..PIECES {
            let (t0, t1) = (q as f64 / PIECES as f64, (q + 1) as f64 / PIECES as f64);
            let mut g2 = 0.0;
            for j in 0..3 {
                let w = sb[j] - sa[j];
                let (x0, x1) = (sa[j] + w * t0, sa[j] + w * t1);
                let g = (x0.min(x1) - hi[j]).max(lo[j] - x0.max(x1)).max(0.0);
                g2 += g * g;
            }
            least = least.min(g2);
        }
        least.sqrt() - radius
    }

    /// The lower bound for each lane's segment (`bs`: the obstacle's bounding sphere).
    #[inline(always)]
    fn eval(&self, s: &SegmentLanes, bs: &BoundingSphere) -> V {
        match self {
            LowerBound::Point { c, radius } => {
                let w = csub_l(c, &s.a);
                let t = (dot_l(&w, &s.d) * s.inv_dd).unit_clamp();
                let e = sub_scaled_l(&w, &s.d, t);
                dot_l(&e, &e).sqrt() - *radius
            }
            LowerBound::Axis {
                u,
                p0,
                z0,
                z1,
                radius,
            } => {
                let (za, zb) = (dot_cl(u, &s.a), dot_cl(u, &s.b));
                let gap = (za.min(zb) - *z1)
                    .max(V::splat(*z0) - za.max(zb))
                    .max(V::splat(0.0));
                let pa = sub_cscaled_l(&s.a, u, za);
                let dp = sub_l(&sub_cscaled_l(&s.b, u, zb), &pa);
                let w = csub_l(p0, &pa);
                // |dp| < 1e-100: the projected segment is a point (t arbitrary in [0, 1]).
                let t = (dot_l(&w, &dp) / dot_l(&dp, &dp).max(V::splat(1e-200))).unit_clamp();
                let e = sub_scaled_l(&w, &dp, t);
                (dot_l(&e, &e) + gap * gap).sqrt() - *radius
            }
            LowerBound::AxisAligned {
                ijk: [i, j, k],
                p0,
                z0,
                z1,
                radius,
            } => {
                let (i, j, k) = (*i, *j, *k);
                let gap = (s.lo[k] - *z1)
                    .max(V::splat(*z0) - s.hi[k])
                    .max(V::splat(0.0));
                let (wi, wj) = (V::splat(p0[0]) - s.a[i], V::splat(p0[1]) - s.a[j]);
                let (di, dj) = (s.d[i], s.d[j]);
                let t =
                    ((wi * di + wj * dj) / (di * di + dj * dj).max(V::splat(1e-200))).unit_clamp();
                let (ei, ej) = (wi - di * t, wj - dj * t);
                (ei * ei + ej * ej + gap * gap).sqrt() - *radius
            }
            LowerBound::Aabb { lo, hi, radius } => {
                let mut g2 = V::splat(0.0);
                for j in 0..3 {
                    let g = (s.lo[j] - hi[j])
                        .max(V::splat(lo[j]) - s.hi[j])
                        .max(V::splat(0.0));
                    g2 = g2 + g * g;
                }
                g2.sqrt() - *radius
            }
            LowerBound::Flat {
                axes,
                offsets,
                half,
                radius,
            } => box_gaps2(s, axes, offsets, half).sqrt() - *radius,
            LowerBound::Solid {
                axes,
                offsets,
                half,
            } => {
                let g2 = box_gaps2(s, axes, offsets, half);
                let ball = ball_bound(s, bs);
                let sep = g2.sqrt().max(ball);
                let mut r = ball;
                for l in 0..LANES {
                    if g2.0[l] > 0.0 {
                        r.0[l] = sep.0[l];
                    }
                }
                r
            }
            LowerBound::Ball => ball_bound(s, bs),
            LowerBound::None => V::splat(f64::NEG_INFINITY),
        }
    }
}

impl Scene {
    /// Validates every obstacle (errors name `obstacles[i]...`) and computes the bounding
    /// spheres and the lower-bound data.
    pub fn new(obstacles: Vec<Obstacle>) -> Result<Scene> {
        for (i, o) in obstacles.iter().enumerate() {
            o.validate(&format!("obstacles[{i}]"))?;
        }
        let bounds: Vec<BoundingSphere> = obstacles.iter().map(Obstacle::bounding_sphere).collect();
        let lower = obstacles
            .iter()
            .zip(&bounds)
            .map(|(o, bs)| LowerBound::of(o, bs))
            .collect();
        Ok(Scene {
            obstacles,
            bounds,
            lower,
        })
    }

    /// An empty scene.
    pub fn empty() -> Scene {
        Scene {
            obstacles: Vec::new(),
            bounds: Vec::new(),
            lower: Vec::new(),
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

    /// A lower bound on `obstacles()[k].proximity(a, b).distance`, valid to within 1e-9 m of
    /// round-off for coordinates up to 1e5 m (−∞ for non-finite or absurdly large ones): the
    /// point–segment distance for a sphere (exact), the distance to the capsule's axis line
    /// combined with the gap along the axis for a capsule, the per-axis projection gaps of
    /// the bounding box of a plate's parallelogram or of a box, the bounding sphere for hulls
    /// and meshes. Panics if `k` is out of range.
    pub fn lower_bound(&self, k: usize, a: &P3, b: &P3) -> f64 {
        let (s, bounded) = SegmentLanes::of(&[(*a, *b); LANES]);
        if !bounded[0] {
            return f64::NEG_INFINITY;
        }
        self.lower[k].eval(&s, &self.bounds[k]).0[0]
    }

    /// The obstacle closest to the segment [a, b], among those whose proximity distance is
    /// below `cutoff`; `None` if there is none. An obstacle is skipped without an exact query
    /// when its lower bound ([`Scene::lower_bound`]) is not below the best distance found so
    /// far (or `cutoff`); spheres are evaluated exactly at once. Allocation-free.
    #[inline]
    pub fn closest(&self, a: &P3, b: &P3, cutoff: f64) -> Option<(usize, Proximity)> {
        // The segment data, prepared at the first obstacle that is not a sphere.
        let mut lanes: Option<(SegmentLanes, bool)> = None;
        let mut best = cutoff;
        let mut found = None;
        for (i, ((o, lb), bs)) in self
            .obstacles
            .iter()
            .zip(&self.lower)
            .zip(&self.bounds)
            .enumerate()
        {
            if !matches!(lb, LowerBound::Point { .. }) {
                let (s, bounded) = lanes.get_or_insert_with(|| {
                    let (s, bounded) = SegmentLanes::of(&[(*a, *b); LANES]);
                    (s, bounded[0])
                });
                if *bounded && lb.eval(s, bs).0[0] >= best + PRUNE_SLACK {
                    continue;
                }
            }
            let p = o.proximity(a, b);
            if p.distance < best {
                best = p.distance;
                found = Some((i, p));
            }
        }
        found
    }
}

const MAX_STACK_SEGMENTS: usize = 16;
/// Rows (group of LANES segments, obstacle) kept on the stack.
const MAX_STACK_ROWS: usize = 64;

impl Scene {
    /// The pair (segment i, obstacle k) minimising `proximity.distance − radius_i` over `n`
    /// segments given by `segment(i) = (a, b, radius)` (robot capsules); `None` for an empty
    /// scene or no segments. The lower bound ([`Scene::lower_bound`]) of every pair first
    /// (kept on the stack, computed for LANES segments at once); then the pairs are
    /// evaluated exactly in increasing order of their bounds until the next bound reaches
    /// the best distance so far (a plate pair is first re-checked against the finer
    /// quarter-segment bound). Only the rows below the first exact distance are revisited.
    /// Same minimum as a brute-force loop over
    /// [`Obstacle::proximity`]. Allocation-free.
    #[inline]
    #[allow(clippy::needless_range_loop)] // row indices are also stored as values
    pub fn closest_of_segments<F>(&self, n: usize, segment: F) -> Option<(usize, usize, Proximity)>
    where
        F: Fn(usize) -> (P3, P3, f64),
    {
        let no = self.obstacles.len();
        if no == 0 || n == 0 {
            return None;
        }
        let groups = n.div_ceil(LANES);
        if n > MAX_STACK_SEGMENTS || groups * no > MAX_STACK_ROWS {
            let mut best: Option<(usize, usize, Proximity)> = None;
            let mut best_d = f64::INFINITY;
            for i in 0..n {
                let (a, b, r) = segment(i);
                if let Some((k, p)) = self.closest(&a, &b, best_d + r + PRUNE_SLACK) {
                    if p.distance - r < best_d {
                        best_d = p.distance - r;
                        best = Some((i, k, p));
                    }
                }
            }
            return best;
        }
        let rows = groups * no;
        // Lower bounds of `distance − r`: row g * no + k holds obstacle k against segments
        // g * LANES + l; padding lanes (segment index ≥ n) hold +∞, unbounded segments −∞.
        // Only rows[..rows] are written and read: no zeroing of the whole array.
        let mut lbs = [const { MaybeUninit::<V>::uninit() }; MAX_STACK_ROWS];
        let mut rowmin = [const { MaybeUninit::<f64>::uninit() }; MAX_STACK_ROWS];
        let min_lanes = |x: &V| {
            let x = &x.0;
            fmin(fmin(x[0], x[1]), fmin(x[2], x[3]))
        };
        for g in 0..groups {
            let real = (n - g * LANES).min(LANES);
            // Padding lanes repeat the group's last segment (their rows are set to +∞).
            let ends: [(P3, P3, f64); LANES] =
                std::array::from_fn(|l| segment(g * LANES + l.min(real - 1)));
            let (lanes, bounded) = SegmentLanes::of(&ends.map(|(a, b, _)| (a, b)));
            let radius = V(ends.map(|e| e.2));
            // Padding lanes become +∞ (max with `pad`), unbounded ones −∞ (min with `unb`);
            // NaN bounds of unbounded lanes are replaced too (`max`/`min` return the second
            // operand when the comparison fails).
            let pad = V(std::array::from_fn(|l| {
                if l >= real {
                    f64::INFINITY
                } else {
                    f64::NEG_INFINITY
                }
            }));
            let unb = V(std::array::from_fn(|l| {
                if l < real && !bounded[l] {
                    f64::NEG_INFINITY
                } else {
                    f64::INFINITY
                }
            }));
            let out = &mut lbs[g * no..(g + 1) * no];
            let outmin = &mut rowmin[g * no..(g + 1) * no];
            for (((row, m), lb), bs) in out
                .iter_mut()
                .zip(outmin.iter_mut())
                .zip(&self.lower)
                .zip(&self.bounds)
            {
                // One arm per variant: the match stays outside the vectorised code.
                let v = match lb {
                    LowerBound::Point { .. } => lb.eval(&lanes, bs),
                    LowerBound::Axis { .. } => lb.eval(&lanes, bs),
                    LowerBound::AxisAligned { .. } => lb.eval(&lanes, bs),
                    LowerBound::Aabb { .. } => lb.eval(&lanes, bs),
                    LowerBound::Flat { .. } => lb.eval(&lanes, bs),
                    LowerBound::Solid { .. } => lb.eval(&lanes, bs),
                    LowerBound::Ball => lb.eval(&lanes, bs),
                    LowerBound::None => V::splat(f64::NEG_INFINITY),
                } - radius;
                let v = v.max(pad).min(unb);
                row.write(v);
                m.write(min_lanes(&v));
            }
        }
        // SAFETY: every row g * no + k < rows was written above (g < groups, k < no).
        let lbs: &mut [V] =
            unsafe { &mut *(&mut lbs[..rows] as *mut [MaybeUninit<V>] as *mut [V]) };
        let rowmin: &mut [f64] =
            unsafe { &mut *(&mut rowmin[..rows] as *mut [MaybeUninit<f64>] as *mut [f64]) };
        // Exact evaluations in increasing order of the bounds (an evaluated pair's bound
        // becomes +∞); the first one is evaluated unconditionally.
        type Best = Option<(usize, usize, Proximity)>;
        let evaluate =
            |j: usize, lbs: &mut [V], rowmin: &mut [f64], best: &mut Best, best_d: &mut f64| {
                // The least lane (the first on ties; lane 0, always a real segment, unless
                // another is strictly less).
                let mut l = 0;
                for q in 1..LANES {
                    if lbs[j].0[q] < lbs[j].0[l] {
                        l = q;
                    }
                }
                lbs[j].0[l] = f64::INFINITY;
                rowmin[j] = min_lanes(&lbs[j]);
                let (g, k) = (j / no, j % no);
                let i = g * LANES + l;
                let (a, b, r) = segment(i);
                // A finer bound for the flat boxes, before the exact query.
                if best.is_some() && self.lower[k].refined(&a, &b) - r >= *best_d + PRUNE_SLACK {
                    return;
                }
                let p = self.obstacles[k].proximity(&a, &b);
                if best.is_none() || p.distance - r < *best_d {
                    *best_d = p.distance - r;
                    *best = Some((i, k, p));
                }
            };
        let mut best: Best = None;
        let mut best_d = f64::INFINITY;
        let mut j = 0;
        for q in 1..rows {
            if rowmin[q] < rowmin[j] {
                j = q;
            }
        }
        evaluate(j, lbs, rowmin, &mut best, &mut best_d);
        // Only the rows whose bound is below the first distance can hold the minimum (the
        // best distance only decreases).
        let mut cand = [0u8; MAX_STACK_ROWS];
        let mut nc = 0;
        for q in 0..rows {
            if rowmin[q] < best_d + PRUNE_SLACK {
                cand[nc] = q as u8;
                nc += 1;
            }
        }
        loop {
            let mut j = usize::MAX;
            let mut least = best_d + PRUNE_SLACK;
            for &q in &cand[..nc] {
                let q = q as usize;
                if rowmin[q] < least {
                    least = rowmin[q];
                    j = q;
                }
            }
            if j == usize::MAX {
                break;
            }
            evaluate(j, lbs, rowmin, &mut best, &mut best_d);
        }
        best
    }
}

#[inline(always)]
fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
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
    // An edge can hold the closest point only if some point of the segment lies beyond it
    // in plate coordinates (α, β) (the outward normal cone of an edge point; a corner is
    // covered by one of its two edges since du·dv < |du||dv|). α and β are linear along the
    // segment, so the endpoints decide.
    let (aa, ab) = (wa.dot(&p.du), wb.dot(&p.du));
    let (ba, bb) = (wa.dot(&p.dv), wb.dot(&p.dv));
    const EDGE_SLACK: f64 = 1e-9;
    let beyond = [
        ba.min(bb) <= EDGE_SLACK,       // edge (c0, c1): β = 0
        aa.max(ab) >= 1.0 - EDGE_SLACK, // edge (c1, c2): α = 1
        ba.max(bb) >= 1.0 - EDGE_SLACK, // edge (c2, c3): β = 1
        aa.min(ab) <= EDGE_SLACK,       // edge (c3, c0): α = 0
    ];
    for ((e0, e1), go) in p.edges().into_iter().zip(beyond) {
        if !go {
            continue;
        }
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
    let Some(c) = query::contact(&id, &seg, &id, shape, f64::MAX)
        .ok()
        .flatten()
    else {
        // parry answers every segment–convex and segment–mesh query; should it ever not,
        // report a collision (conservative) rather than panic.
        return Proximity {
            distance: f64::NEG_INFINITY,
            on_segment: *a,
            on_obstacle: *a,
            t: 0.0,
            normal: V3::zeros(),
        };
    };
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

/// Segment–box signed distance. Apart: parry's closest points (GJK) in the box frame.
/// Overlapping: minus the exact penetration depth by the separating-axis theorem, i.e. the
/// least translation that separates the segment from the box, min over the candidate axes
/// (the three box axes and the cross products of each with the segment direction) of
/// h_box(n) − min_{s ∈ segment} n·s. parry's EPA is not used for the depth: for a segment it
/// can be far off.
pub fn segment_box(a: &P3, b: &P3, x: &BoxObstacle) -> Proximity {
    let pa = x.pose.inverse_transform_point(a);
    let pb = x.pose.inverse_transform_point(b);
    let he = &x.half_extents;
    let d = pb - pa;
    let dn = d.norm();
    // (overlap, unit axis pointing from the box towards the segment's deepest point, t of it)
    let mut best = (f64::INFINITY, V3::zeros(), 0.0);
    let mut separated = false;
    let mut axis = |n: V3| {
        let hb = n.x.abs() * he.x + n.y.abs() * he.y + n.z.abs() * he.z;
        // Both orientations of the axis.
        for n in [n, -n] {
            let (sa, sb) = (n.dot(&pa.coords), n.dot(&pb.coords));
            let (smin, t) = if sa <= sb { (sa, 0.0) } else { (sb, 1.0) };
            // Moving the segment along +n by `overlap` separates it (its lowest point along n
            // clears the box's highest).
            let overlap = hb - smin;
            if overlap < 0.0 {
                separated = true;
            }
            if overlap < best.0 {
                best = (overlap, n, t);
            }
        }
    };
    let e = [V3::x(), V3::y(), V3::z()];
    for ek in e {
        axis(ek);
    }
    if dn > 0.0 {
        for ek in e {
            let c = ek.cross(&d);
            let cn = c.norm();
            if cn > 1e-9 * dn {
                axis(c / cn);
            }
        }
    }
    if separated {
        return segment_box_separated(a, b, &pa, &pb, x);
    }
    let (depth, n, t) = best;
    // The witness on the segment: its extreme point along −n (an endpoint; for an axis
    // orthogonal to the segment every point is extreme and t = 0 is used).
    let on_segment = a + (b - a) * t;
    let n_world = x.pose.rotation * n;
    Proximity {
        distance: -depth,
        on_segment,
        on_obstacle: on_segment + n_world * depth,
        t,
        normal: n_world,
    }
}

/// Exact distance between a segment and a box it does not intersect (box frame: `pa`, `pb`).
/// The closest pair has an endpoint of the segment or a point of a box edge among its two
/// points (a face-interior witness with an interior segment point means the segment is
/// parallel to that face, and sliding along it reaches an endpoint or an edge at the same
/// distance), so the minimum over the two endpoint–box distances and the twelve
/// segment–edge distances is exact.
fn segment_box_separated(a: &P3, b: &P3, pa: &P3, pb: &P3, x: &BoxObstacle) -> Proximity {
    let he = x.half_extents;
    let clamp = |p: &P3| {
        P3::new(
            p.x.clamp(-he.x, he.x),
            p.y.clamp(-he.y, he.y),
            p.z.clamp(-he.z, he.z),
        )
    };
    // (squared distance, t on the segment, point on the segment, point on the box), box frame.
    let mut best = (f64::INFINITY, 0.0, *pa, *pa);
    for (t, p) in [(0.0, pa), (1.0, pb)] {
        let c = clamp(p);
        let d2 = (p - c).norm_squared();
        if d2 < best.0 {
            best = (d2, t, *p, c);
        }
    }
    let corner = |i: usize, j: usize, k: usize| {
        P3::new(
            if i == 0 { -he.x } else { he.x },
            if j == 0 { -he.y } else { he.y },
            if k == 0 { -he.z } else { he.z },
        )
    };
    for u in 0..2 {
        for v in 0..2 {
            for (e0, e1) in [
                (corner(0, u, v), corner(1, u, v)),
                (corner(u, 0, v), corner(u, 1, v)),
                (corner(u, v, 0), corner(u, v, 1)),
            ] {
                let (t, _, c1, c2) = closest_segment_segment(pa, pb, &e0, &e1);
                let d2 = (c1 - c2).norm_squared();
                if d2 < best.0 {
                    best = (d2, t, c1, c2);
                }
            }
        }
    }
    let (d2, t, _, c) = best;
    let distance = d2.sqrt();
    let on_segment = a + (b - a) * t;
    let on_obstacle = x.pose * c;
    let normal = if distance > 0.0 {
        (on_segment - on_obstacle) / distance
    } else {
        V3::zeros()
    };
    Proximity {
        distance,
        on_segment,
        on_obstacle,
        t,
        normal,
    }
}

/// Segment–convex-hull signed distance (parry contact query; negative = parry's EPA
/// estimate of the depth, exact in sign only).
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
///
/// Limitation: for a segment that penetrates a box, hull or mesh, the depth comes from a
/// separating axis that may itself turn with the segment (an edge × segment axis); this formula
/// then ignores the axis' rotation and is only approximate. It is exact for separated boxes and
/// for spheres, cylispheres and plates, penetrating or not.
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_scene(rng: &mut impl Rng, n: usize) -> Vec<Obstacle> {
        let pt = |rng: &mut dyn rand::RngCore, s: f64| {
            P3::new(
                rng.random_range(-s..s),
                rng.random_range(-s..s),
                rng.random_range(-s..s),
            )
        };
        (0..n)
            .map(|_| match rng.random_range(0..8) {
                // Axis-aligned capsules and plates (their own lower bounds).
                6 => {
                    let a = pt(rng, 1.0);
                    let mut b = a;
                    b[rng.random_range(0..3)] += rng.random_range(-2.0..2.0);
                    Obstacle::capsule(a, b, rng.random_range(0.01..0.3)).unwrap()
                }
                7 => {
                    let c0 = pt(rng, 1.0);
                    let k = rng.random_range(0..3);
                    let (mut u, mut v) = (V3::zeros(), V3::zeros());
                    u[(k + 1) % 3] =
                        rng.random_range(0.05..1.5) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                    v[(k + 2) % 3] =
                        rng.random_range(0.05..1.5) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                    Obstacle::plate_from_corners(
                        [c0, c0 + u, c0 + u + v, c0 + v],
                        rng.random_range(0.001..0.05),
                    )
                    .unwrap()
                }
                0 => Obstacle::sphere(pt(rng, 1.0), rng.random_range(0.01..0.3)).unwrap(),
                1 => {
                    let a = pt(rng, 1.0);
                    // Long, short and zero-length capsules.
                    let b = match rng.random_range(0..3) {
                        0 => a,
                        1 => a + pt(rng, 1e-3).coords,
                        _ => pt(rng, 2.0),
                    };
                    Obstacle::capsule(a, b, rng.random_range(0.01..0.3)).unwrap()
                }
                2 | 3 => loop {
                    let (a, b, c) = (pt(rng, 1.0), pt(rng, 1.5), pt(rng, 1.5));
                    if (b - a).cross(&(c - a)).norm() > 1e-3 {
                        break Obstacle::plate_from_three_points(
                            a,
                            b,
                            c,
                            rng.random_range(0.001..0.05),
                        )
                        .unwrap();
                    }
                },
                4 => Obstacle::cuboid(
                    Pose::from_parts(
                        nalgebra::Translation3::from(pt(rng, 1.0).coords),
                        nalgebra::Rotation3::from_euler_angles(
                            rng.random_range(-3.0..3.0),
                            rng.random_range(-3.0..3.0),
                            rng.random_range(-3.0..3.0),
                        ),
                    ),
                    V3::new(
                        rng.random_range(0.02..0.4),
                        rng.random_range(0.02..0.4),
                        rng.random_range(0.02..0.4),
                    ),
                )
                .unwrap(),
                _ => {
                    let c = pt(rng, 1.0);
                    let ps: Vec<P3> = (0..6).map(|_| c + pt(rng, 0.3).coords).collect();
                    Obstacle::convex_hull(&ps).unwrap()
                }
            })
            .collect()
    }

    fn random_segment(rng: &mut impl Rng) -> (P3, P3) {
        let a = P3::new(
            rng.random_range(-1.5..1.5),
            rng.random_range(-1.5..1.5),
            rng.random_range(-1.5..1.5),
        );
        let b = match rng.random_range(0..4) {
            0 => a,
            1 => a + V3::new(1e-7, -2e-7, 0.0),
            _ => P3::new(
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
            ),
        };
        (a, b)
    }

    /// Every lower bound lies below the exact distance (within the pruning slack), and is
    /// tight for spheres.
    #[test]
    fn lower_bounds_are_lower_bounds() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..300 {
            let scene = Scene::new(random_scene(&mut rng, 8)).unwrap();
            for _ in 0..50 {
                let (a, b) = random_segment(&mut rng);
                for (k, o) in scene.obstacles().iter().enumerate() {
                    let d = o.proximity(&a, &b).distance;
                    let lb = scene.lower_bound(k, &a, &b);
                    assert!(lb <= d + 1e-12, "obstacle {o:?}: bound {lb} > distance {d}");
                    if let Obstacle::Sphere(_) = o {
                        assert!((lb - d).abs() < 1e-12);
                    }
                }
            }
        }
        // Non-finite segments: no bound.
        let scene = Scene::new(random_scene(&mut rng, 3)).unwrap();
        let nan = P3::new(f64::NAN, 0.0, 0.0);
        assert_eq!(scene.lower_bound(0, &nan, &P3::origin()), f64::NEG_INFINITY);
    }

    /// `closest_of_segments` and `closest` give the brute-force minimum (the same value and
    /// the same pair up to exact ties), for up to 20 segments (20 takes the per-segment path).
    #[test]
    fn closest_of_segments_equals_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for case in 0..400 {
            let scene = Scene::new(random_scene(&mut rng, 1 + case % 13)).unwrap();
            let n = 1 + case % 20;
            let segs: Vec<(P3, P3, f64)> = (0..n)
                .map(|_| {
                    let (a, b) = random_segment(&mut rng);
                    (a, b, rng.random_range(0.0..0.1))
                })
                .collect();
            let mut brute = (f64::INFINITY, usize::MAX, usize::MAX);
            for (i, (a, b, r)) in segs.iter().enumerate() {
                for (k, o) in scene.obstacles().iter().enumerate() {
                    let d = o.proximity(a, b).distance - r;
                    if d < brute.0 {
                        brute = (d, i, k);
                    }
                }
                let single = scene
                    .obstacles()
                    .iter()
                    .map(|o| o.proximity(a, b).distance)
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(
                    scene.closest(a, b, f64::INFINITY).unwrap().1.distance,
                    single
                );
            }
            let (i, k, p) = scene.closest_of_segments(n, |i| segs[i]).unwrap();
            assert_eq!(p.distance - segs[i].2, brute.0, "case {case}");
            assert!((i, k) == (brute.1, brute.2) || p.distance - segs[i].2 == brute.0);
            assert_eq!(p, scene.obstacles()[k].proximity(&segs[i].0, &segs[i].1));
        }
    }
}
