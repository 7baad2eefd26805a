//! Closest approach between a segment [A, B] (a robot capsule axis, thesis §2.5) and an
//! obstacle: closed form for spheres, cylispheres and plates (eq. 2.42–2.84), closed form or
//! a bisection to round-off for exact cylinders, the separating-axis depth and an edge search
//! for boxes, one parry query for convex hulls and meshes; none of them allocates.
//!
//! [`Proximity::distance`] is the distance from the segment to the core minus the obstacle's
//! radius: the clearance between the robot *axis* and the obstacle surface, negative when the
//! axis penetrates. For a box the negative value is the exact penetration depth (separating
//! axes); for a convex hull it is parry's EPA estimate (exact sign, approximate depth). A
//! [`Mesh`] is a surface: its distance is unsigned outside and negative only while the axis
//! crosses a triangle; an axis wholly enclosed by a closed mesh is *not* reported as colliding.
//!
//! The thesis' plate equations (eq. 2.60–2.84) have sign and index slips; [`segment_plate`] is
//! derived afresh: the minimum over the segment of the distance to the parallelogram is either
//! zero where the segment crosses the interior, the distance of an endpoint whose projection
//! falls inside, or the distance between the segment and one of the four edges.

use super::bounds::PRUNE_SLACK;
use super::shapes::{BoxObstacle, Capsule, ConvexHull, Cylinder, Mesh, Obstacle, Plate, Sphere};
use crate::model::Pose;
use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::query;
use parry3d_f64::shape::Shape;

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

impl Plate {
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
}

impl Obstacle {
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
            Obstacle::Cylinder(c) => {
                // The cylinder lies inside its capsule.
                let (ea, eb) = c.ends();
                let (_, q) = closest_on_segment(&ea, &eb, m);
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
            Obstacle::Cylinder(c) => segment_cylinder(a, b, c),
            Obstacle::Box(x) => segment_box(a, b, x),
            Obstacle::ConvexHull(h) => segment_convex_hull(a, b, h),
            Obstacle::Mesh(m) => segment_mesh(a, b, m),
        }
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

/// Which part of a cylinder's surface is nearest to a point.
#[derive(Clone, Copy, PartialEq, Eq)]
enum CylinderPart {
    /// The lateral surface: the signed distance is the radial gap ρ − r.
    Side,
    /// A cap plane: the signed distance is the axial gap |z| − L/2.
    Cap,
    /// A rim circle (outside only).
    Rim,
}

/// Signed distance from `p` to the solid cylinder, its unit gradient (the outward normal at
/// the nearest surface point; zero on the axis when the lateral surface is nearest), the
/// nearest surface point and which part of the surface it lies on.
#[inline]
fn point_cylinder(p: &P3, c: &Cylinder) -> (f64, V3, P3, CylinderPart) {
    let u = c.axis;
    let w = p - c.center;
    let z = w.dot(&u);
    let rv = w - u * z;
    // Once more orthogonal to the axis: near the axis round-off dominates rv.
    let rv = rv - u * rv.dot(&u);
    let rho = rv.norm();
    let dr = rho - c.radius;
    let dz = z.abs() - 0.5 * c.length;
    let er = if rho > 0.0 { rv / rho } else { V3::zeros() };
    let uz = if z >= 0.0 { u } else { -u };
    let (d, n, part) = if dr <= 0.0 && dz <= 0.0 {
        // Inside: the nearer of the lateral surface and the cap plane.
        if dr >= dz {
            (dr, er, CylinderPart::Side)
        } else {
            (dz, uz, CylinderPart::Cap)
        }
    } else if dz <= 0.0 {
        (dr, er, CylinderPart::Side)
    } else if dr <= 0.0 {
        (dz, uz, CylinderPart::Cap)
    } else {
        let d = (dr * dr + dz * dz).sqrt();
        (d, (er * dr + uz * dz) / d, CylinderPart::Rim)
    };
    let q = if part == CylinderPart::Side && !(rho > 0.0) {
        // On the axis, nearest to the lateral surface: any radial direction.
        let any = if u.x.abs() < 0.9 { V3::x() } else { V3::y() };
        let e = (any - u * any.dot(&u)).normalize();
        p + e * c.radius
    } else {
        p - n * d
    };
    (d, n, q, part)
}

/// Signed distance from the point `p` to the cylinder (as [`segment_cylinder`] of a
/// zero-length segment).
#[inline]
pub(crate) fn point_cylinder_distance(p: &P3, c: &Cylinder) -> f64 {
    // The distance of `point_cylinder`, computed the same way, without normal and point.
    let u = c.axis;
    let w = p - c.center;
    let z = w.dot(&u);
    let rv = w - u * z;
    let rv = rv - u * rv.dot(&u);
    let dr = rv.norm() - c.radius;
    let dz = z.abs() - 0.5 * c.length;
    if dr <= 0.0 && dz <= 0.0 {
        if dr >= dz {
            dr
        } else {
            dz
        }
    } else if dz <= 0.0 {
        dr
    } else if dr <= 0.0 {
        dz
    } else {
        (dr * dr + dz * dz).sqrt()
    }
}

/// Segment–cylinder signed distance (exact cylinder, flat caps). The signed distance to a
/// convex solid is convex along the segment, bounded below by the radial gap ρ − r and by the
/// axial gap |z| − L/2: where the least radial gap (a quadratic in t) or the least axial gap
/// (at an endpoint or where the segment crosses the mid-plane) is attained with the distance
/// equal to that gap, it is the minimum (closed form). Otherwise (the rim is nearest, or
/// inside where both gaps matter) the minimum is found by bisection on the sign of a
/// subgradient to the resolution of f64 (at most 64 halvings).
pub fn segment_cylinder(a: &P3, b: &P3, c: &Cylinder) -> Proximity {
    let d = b - a;
    let at = |t: f64| if t >= 1.0 { *b } else { a + d * t };
    let prox = |t: f64| {
        let p = at(t);
        let (dist, n, q, part) = point_cylinder(&p, c);
        (
            Proximity {
                distance: dist,
                on_segment: p,
                on_obstacle: q,
                t,
                normal: n,
            },
            part,
        )
    };
    let dd = d.norm_squared();
    if !(dd > 0.0) {
        return prox(0.0).0;
    }
    let u = c.axis;
    let wa = a - c.center;
    let (za, dz) = (wa.dot(&u), d.dot(&u));
    let ra = wa - u * za;
    let rd = d - u * dz;
    // Least radial gap: the minimiser of |ra + t rd|².
    let rr = rd.norm_squared();
    let tr = if rr > 0.0 {
        (-ra.dot(&rd) / rr).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (p, part) = prox(tr);
    if part == CylinderPart::Side {
        return p;
    }
    // Least axial gap.
    let zb = za + dz;
    let tz = if za * zb <= 0.0 && dz != 0.0 {
        (-za / dz).clamp(0.0, 1.0)
    } else if za.abs() <= zb.abs() {
        0.0
    } else {
        1.0
    };
    let (q, part) = prox(tz);
    if part == CylinderPart::Cap {
        return q;
    }
    // Bisection on the sign of the directional subgradient n · d.
    let slope = |t: f64| point_cylinder(&at(t), c).1.dot(&d);
    if slope(0.0) >= 0.0 {
        return prox(0.0).0;
    }
    if slope(1.0) <= 0.0 {
        return prox(1.0).0;
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if !(mid > lo && mid < hi) {
            break;
        }
        let s = slope(mid);
        if s > 0.0 {
            hi = mid;
        } else if s < 0.0 {
            lo = mid;
        } else {
            return prox(mid).0;
        }
    }
    let (pl, ph) = (prox(lo).0, prox(hi).0);
    let best = if pl.distance <= ph.distance { pl } else { ph };
    // The closed-form candidates are points of the segment too.
    [p, q]
        .into_iter()
        .fold(best, |x, y| if y.distance < x.distance { y } else { x })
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
    // A point (a sphere's centre): its clamp is the closest point of the box.
    let edges = if pa == pb { 0 } else { 2 };
    let corner = |i: usize, j: usize, k: usize| {
        P3::new(
            if i == 0 { -he.x } else { he.x },
            if j == 0 { -he.y } else { he.y },
            if k == 0 { -he.z } else { he.z },
        )
    };
    for u in 0..edges {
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

    /// The distance-only point–cylinder query is bit for bit that of the full one.
    #[test]
    fn point_cylinder_distance_is_point_cylinder() {
        let c = Cylinder {
            center: P3::new(0.1, -0.2, 0.3),
            axis: V3::new(1.0, 2.0, -0.5).normalize(),
            radius: 0.07,
            length: 0.3,
        };
        let mut x = 0.123_456_789f64;
        for _ in 0..20_000 {
            let mut r = || {
                x = (x * 3.987_654_321 + 0.1).fract();
                (x - 0.5) * 0.8
            };
            let p = c.center + V3::new(r(), r(), r());
            assert_eq!(
                point_cylinder_distance(&p, &c).to_bits(),
                point_cylinder(&p, &c).0.to_bits()
            );
        }
        // On the axis and on the surface.
        for p in [c.center, c.center + c.axis * 0.15, c.center + c.axis * 0.4] {
            assert_eq!(
                point_cylinder_distance(&p, &c).to_bits(),
                point_cylinder(&p, &c).0.to_bits()
            );
        }
    }
}
