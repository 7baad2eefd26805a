//! Closed-form segment distances against parry, witness points, plate validation and
//! distance gradients against finite differences on the Puma 560.

use parry3d_f64::query;
use parry3d_f64::shape::{Ball, Segment as PSegment, Triangle};
use proptest::prelude::*;
use pumaga_core::geometry::*;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use pumaga_core::robots::puma560;
use pumaga_core::{Error, Pose};

type P3 = Point3<f64>;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn pt() -> impl Strategy<Value = P3> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| P3::new(x, y, z))
}

fn id() -> Isometry3<f64> {
    Isometry3::identity()
}

/// parry's segment–segment distance (its closed form for two segments).
fn parry_seg_seg(a: &P3, b: &P3, c: &P3, d: &P3) -> f64 {
    query::distance(&id(), &PSegment::new(*a, *b), &id(), &PSegment::new(*c, *d)).unwrap()
}

/// Distance to the parallelogram as two parry triangles.
fn parry_seg_parallelogram(a: &P3, b: &P3, c: [P3; 4]) -> f64 {
    let s = PSegment::new(*a, *b);
    let t1 = Triangle::new(c[0], c[1], c[2]);
    let t2 = Triangle::new(c[0], c[2], c[3]);
    let d1 = query::distance(&id(), &s, &id(), &t1).unwrap();
    let d2 = query::distance(&id(), &s, &id(), &t2).unwrap();
    d1.min(d2)
}

fn check_witness(p: &Proximity, a: &P3, b: &P3) {
    assert!((0.0..=1.0).contains(&p.t), "t = {}", p.t);
    let on = a + (b - a) * p.t;
    assert!((on - p.on_segment).norm() < 1e-12, "{p:?}");
    if p.distance >= 0.0 {
        let d = (p.on_segment - p.on_obstacle).norm();
        assert!((d - p.distance).abs() < 1e-9, "{d} vs {p:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn sphere_matches_parry(a in pt(), b in pt(), c in pt(), r in 0.01..0.5f64) {
        let s = Sphere::new(c, r).unwrap();
        let p = segment_sphere(&a, &b, &s);
        let seg = PSegment::new(a, b);
        let ball = Ball::new(r);
        let iso = Isometry3::from_parts(Translation3::from(c.coords), UnitQuaternion::identity());
        let reference = if p.distance > 0.0 {
            query::distance(&id(), &seg, &iso, &ball).unwrap()
        } else {
            query::contact(&id(), &seg, &iso, &ball, 0.0).unwrap().unwrap().dist
        };
        prop_assert!((p.distance - reference).abs() < 1e-9, "{} vs {}", p.distance, reference);
        check_witness(&p, &a, &b);
        prop_assert!(((p.on_obstacle - c).norm() - r).abs() < 1e-12);
    }

    #[test]
    fn capsule_matches_parry(a in pt(), b in pt(), c in pt(), d in pt(), r in 0.01..0.5f64) {
        let cap = Capsule::new(c, d, r).unwrap();
        let p = segment_capsule(&a, &b, &cap);
        let reference = parry_seg_seg(&a, &b, &c, &d) - r;
        prop_assert!((p.distance - reference).abs() < 1e-9, "{} vs {}", p.distance, reference);
        check_witness(&p, &a, &b);
        // The obstacle witness lies on the capsule surface.
        let (_, q) = closest_on_segment(&c, &d, &p.on_obstacle);
        prop_assert!(((q - p.on_obstacle).norm() - r).abs() < 1e-9);
    }

    /// Parallel, anti-parallel, collinear and zero-length segments.
    #[test]
    fn segment_segment_degenerate(a in pt(), b in pt(), c in pt(), k in -2.0..2.0f64,
                                  kind in 0usize..5, off in pt()) {
        let d = match kind {
            0 => c + (b - a) * k,                 // parallel (or anti-parallel)
            1 => c,                               // zero-length second segment
            2 => a + (b - a) * k,                 // collinear-ish: c arbitrary, d on line AB
            3 => c + (b - a) * 1e-9 + off.coords * 1e-12, // nearly zero length
            _ => c + (b - a) * k + off.coords * 1e-9,     // nearly parallel
        };
        let (s, t, p1, p2) = closest_segment_segment(&a, &b, &c, &d);
        prop_assert!((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t));
        prop_assert!((p1 - (a + (b - a) * s)).norm() < 1e-12);
        prop_assert!((p2 - (c + (d - c) * t)).norm() < 1e-12);
        let reference = parry_seg_seg(&a, &b, &c, &d);
        let ours = (p1 - p2).norm();
        if kind >= 3 {
            // parry snaps a segment of length ~1e-9 to a point and treats nearly parallel
            // segments (1e-9 off) as parallel, so it can be off by about 1e-9; ours is a
            // genuine pair of points, hence never below the true minimum, and the KKT check
            // below certifies it as the minimum.
            prop_assert!(ours <= reference + 1e-12, "{} vs {}", ours, reference);
        } else {
            prop_assert!((ours - reference).abs() < 1e-9, "{} vs {}", ours, reference);
        }
        // First-order optimality (KKT) of the convex problem: a global minimum.
        let w = p1 - p2;
        let (gs, gt) = (w.dot(&(b - a)), -w.dot(&(d - c)));
        let tol = 1e-9;
        for (x, g) in [(s, gs), (t, gt)] {
            if x <= 0.0 {
                prop_assert!(g >= -tol, "s {s} t {t} g {g}");
            } else if x >= 1.0 {
                prop_assert!(g <= tol, "s {s} t {t} g {g}");
            } else {
                prop_assert!(g.abs() <= tol, "s {s} t {t} g {g}");
            }
        }
        // Both segments degenerate.
        let (_, _, q1, q2) = closest_segment_segment(&a, &a, &c, &c);
        prop_assert!(((q1 - q2).norm() - (a - c).norm()).abs() < 1e-15);
    }

    #[test]
    fn zero_length_capsule_is_a_sphere(a in pt(), b in pt(), c in pt(), r in 0.01..0.5f64) {
        let p1 = segment_capsule(&a, &b, &Capsule::new(c, c, r).unwrap());
        let p2 = segment_sphere(&a, &b, &Sphere::new(c, r).unwrap());
        prop_assert!((p1.distance - p2.distance).abs() < 1e-12);
        prop_assert!((p1.on_segment - p2.on_segment).norm() < 1e-9);
    }

    #[test]
    fn plate_matches_parry(a in pt(), b in pt(), o in pt(), u in pt(), v in pt(),
                           e in 0.001..0.05f64, near in proptest::bool::ANY) {
        prop_assume!(u.coords.cross(&v.coords).norm() > 0.05);
        let p2 = o + u.coords;
        let p3 = o + v.coords;
        let plate = Plate::from_three_points(o, p2, p3, e).unwrap();
        // Half of the cases: a segment close to the plate plane (parallel-ish and crossing).
        let (a, b) = if near {
            let n = plate.normal();
            (a - n * (n.dot(&(a - o)) * 0.99), b - n * (n.dot(&(b - o)) * 1.01))
        } else {
            (a, b)
        };
        let p = segment_plate(&a, &b, &plate);
        let reference = parry_seg_parallelogram(&a, &b, plate.corners()) - e;
        prop_assert!((p.distance - reference).abs() < 1e-9, "{} vs {}", p.distance, reference);
        check_witness(&p, &a, &b);
        let core = plate.closest_core_point(&p.on_obstacle);
        prop_assert!(((core - p.on_obstacle).norm() - e).abs() < 1e-9 || p.distance == -e);
    }

    #[test]
    fn plate_corner_forms_agree(o in pt(), u in pt(), v in pt(), a in pt(), b in pt()) {
        prop_assume!(u.coords.cross(&v.coords).norm() > 0.05);
        let p1 = Plate::from_three_points(o, o + u.coords, o + v.coords, 0.01).unwrap();
        let c = p1.corners();
        let p2 = Plate::from_corners(c, 0.01).unwrap();
        prop_assert!((segment_plate(&a, &b, &p1).distance - segment_plate(&a, &b, &p2).distance).abs() < 1e-12);
        // P4 = P2 + P3 − P1 is the corner opposite P1.
        prop_assert!((c[2] - (o + u.coords + v.coords)).norm() < 1e-12);
    }

    /// Box, hull and mesh go through parry; check them against each other and against the
    /// closed-form distances on a cube: the box, the hull of its corners and its surface mesh
    /// agree outside, and a point at the centre is inside the box by its half side.
    #[test]
    fn box_hull_mesh_agree(a in pt(), b in pt(), c in pt(), h in 0.05..0.3f64) {
        let pose = Pose::translation(c.x, c.y, c.z);
        let bx = BoxObstacle::new(pose, Vector3::repeat(h)).unwrap();
        let corners: Vec<P3> = (0..8).map(|i| c + Vector3::new(
            if i & 1 == 0 { -h } else { h }, if i & 2 == 0 { -h } else { h }, if i & 4 == 0 { -h } else { h })).collect();
        let hull = ConvexHull::from_points(&corners).unwrap();
        let pb = segment_box(&a, &b, &bx);
        let ph = segment_convex_hull(&a, &b, &hull);
        check_witness(&pb, &a, &b);
        if pb.distance > 1e-6 {
            prop_assert!((pb.distance - ph.distance).abs() < 1e-6, "{} vs {}", pb.distance, ph.distance);
        } else {
            prop_assert!(ph.distance <= 1e-6, "{} vs {}", pb.distance, ph.distance);
            check_box_depth(&a, &b, c, h, &pb);
        }
        if pb.distance > 1e-3 {
            let faces: Vec<[u32; 3]> = vec![
                [0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]];
            let mesh = Mesh::new(corners.clone(), faces).unwrap();
            let pm = segment_mesh(&a, &b, &mesh);
            prop_assert!((pb.distance - pm.distance).abs() < 1e-6, "{} vs {}", pb.distance, pm.distance);
        }
        // Degenerate segment at the centre: depth h.
        let pc = segment_box(&c, &c, &bx);
        prop_assert!((pc.distance + h).abs() < 1e-6, "{}", pc.distance);
    }

    /// A point (a sphere's centre, a zero-length segment) against a rotated box: parry's
    /// point query gives the distance outside, the closed-form depth inside, and the witness
    /// on the box is the closest point.
    #[test]
    fn point_box_matches_parry(p in pt(), c in pt(), axis in pt(), angle in -3.0..3.0f64,
                               hx in 0.02..0.4f64, hy in 0.02..0.4f64, hz in 0.02..0.4f64) {
        let rot = UnitQuaternion::from_scaled_axis(
            axis.coords.try_normalize(1e-9).unwrap_or(Vector3::z()) * angle);
        let iso = Isometry3::from_parts(Translation3::from(c.coords), rot);
        let pose = Pose::from_parts(Translation3::from(c.coords), rot.to_rotation_matrix());
        let he = Vector3::new(hx, hy, hz);
        let bx = BoxObstacle::new(pose, he).unwrap();
        let prox = segment_box(&p, &p, &bx);
        let cub = parry3d_f64::shape::Cuboid::new(he);
        let pq = parry3d_f64::query::PointQuery::project_point(&cub, &iso, &p, true);
        if pq.is_inside {
            let local = pose.inverse_transform_point(&p);
            let depth = (he - local.coords.abs()).min();
            prop_assert!((prox.distance + depth).abs() < 1e-9, "{} vs −{}", prox.distance, depth);
        } else {
            let d = (p - pq.point).norm();
            prop_assert!((prox.distance - d).abs() < 1e-9, "{} vs {}", prox.distance, d);
            prop_assert!((prox.on_obstacle - pq.point).norm() < 1e-9);
        }
    }
}

/// The SAT depth of an axis-aligned cube at `c` with half side `h` is the least separating
/// translation: moving the segment along `normal` by slightly more separates it (parry GJK
/// distance > 0), by slightly less does not, and no sampled direction separates it with a
/// shorter move (overlap along n = h_box(n) − min over the segment of n·s).
fn check_box_depth(a: &P3, b: &P3, c: P3, h: f64, p: &Proximity) {
    use rand::{Rng, SeedableRng};
    let depth = -p.distance;
    let n = p.normal;
    assert!((n.norm() - 1.0).abs() < 1e-12);
    let cub = parry3d_f64::shape::Cuboid::new(Vector3::repeat(h));
    let iso = Isometry3::translation(c.x, c.y, c.z);
    let dist_moved = |delta: f64| {
        let s = PSegment::new(a + n * delta, b + n * delta);
        query::distance(&id(), &s, &iso, &cub).unwrap()
    };
    assert!(
        dist_moved(depth + 1e-6) > 0.0,
        "depth {depth} does not separate"
    );
    if depth > 2e-6 {
        assert!(
            dist_moved(depth - 1e-6) == 0.0,
            "depth {depth} is not minimal along n"
        );
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for _ in 0..3000 {
        let m: Vector3<f64> = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if m.norm() < 1e-3 {
            continue;
        }
        let m = m.normalize();
        let hb = h * (m.x.abs() + m.y.abs() + m.z.abs()) + m.dot(&c.coords);
        let smin = m.dot(&a.coords).min(m.dot(&b.coords));
        assert!(
            hb - smin >= depth - 1e-9,
            "direction {m:?} separates with {} < {depth}",
            hb - smin
        );
    }
}

#[test]
fn table_3_2_second_plate() {
    let p = [
        P3::new(-0.5, 0.0, 0.0),
        P3::new(-0.5, 0.0, 2.0),
        P3::new(-1.3, 0.0, 2.0),
        P3::new(-1.3, 0.0, 0.0),
    ];
    let corners = Plate::from_corners(p, 0.01).unwrap();
    assert_eq!(corners.corners(), p);
    let three = Plate::from_three_points(p[0], p[1], p[2], 0.01).unwrap();
    // P4 = P2 + P3 − P1 = (−1.3, 0, 4) ≠ the table's P4.
    assert!((three.corners()[2] - P3::new(-1.3, 0.0, 4.0)).norm() < 1e-12);
    // A point above the table's plate but outside the three-point one tells them apart.
    let a = P3::new(-0.9, 0.5, 1.0);
    assert!((segment_plate(&a, &a, &corners).distance - 0.49).abs() < 1e-12);
    let q = P3::new(-0.9, 0.0, 0.3);
    // Inside the table's plate; outside the three-point plate (which is a different slab).
    assert!(segment_plate(&q, &q, &corners).distance < 0.0);
    assert!(segment_plate(&q, &q, &three).distance > 0.0);
}

#[test]
fn thesis_plates_are_accepted() {
    let q = P3::new;
    // Table 3.2 (all cyclic), Table 3.5 plates 2–4 and Table 4.6 (cyclic).
    let cyclic = [
        [
            q(-0.7, -0.35, 0.0),
            q(-0.7, -0.35, 2.0),
            q(-1.5, -0.35, 2.0),
            q(-1.5, -0.35, 0.0),
        ],
        [
            q(-0.5, 0.3, 0.0),
            q(-0.5, 0.3, 2.0),
            q(-1.3, 0.3, 2.0),
            q(-1.3, 0.3, 0.0),
        ],
        [
            q(0.31, 0.79, 1.42),
            q(0.31, 0.99, 1.42),
            q(-0.03, 0.99, 1.42),
            q(-0.03, 0.79, 1.42),
        ],
        [
            q(-0.03, 0.79, 1.42),
            q(-0.03, 0.99, 1.42),
            q(-0.03, 0.99, 0.97),
            q(-0.03, 0.79, 0.97),
        ],
        [
            q(-0.03, 0.79, 0.97),
            q(-0.03, 0.99, 0.97),
            q(0.31, 0.99, 0.97),
            q(0.31, 0.79, 0.97),
        ],
        [
            q(0.45, 0.34, 0.89),
            q(0.45, -0.04, 0.89),
            q(0.67, -0.04, 0.89),
            q(0.67, 0.34, 0.89),
        ],
        [
            q(0.45, 0.34, 1.38),
            q(0.45, -0.04, 1.38),
            q(0.67, -0.04, 1.38),
            q(0.67, 0.34, 1.38),
        ],
        [
            q(0.45, -0.04, 0.89),
            q(0.67, -0.04, 0.89),
            q(0.67, -0.04, 1.38),
            q(0.45, -0.04, 1.38),
        ],
        [
            q(0.45, 0.34, 0.89),
            q(0.45, 0.34, 1.38),
            q(0.67, 0.34, 1.38),
            q(0.67, 0.34, 0.89),
        ],
    ];
    for c in cyclic {
        Plate::from_corners(c, 0.01).unwrap();
    }
    // Table 3.5's first plate is the three-point form; as cyclic corners it is rejected.
    let t35 = [
        q(0.31, 0.79, 1.42),
        q(0.31, 0.99, 1.42),
        q(0.31, 0.79, 0.97),
        q(0.31, 0.99, 0.97),
    ];
    let p = Plate::from_three_points(t35[0], t35[1], t35[2], 0.01).unwrap();
    assert!((p.corners()[2] - t35[3]).norm() < 1e-12);
    let err = Plate::from_corners(t35, 0.01).unwrap_err();
    assert!(
        matches!(&err, Error::InvalidInput { field, .. } if field == "plate.corners[2]"),
        "{err}"
    );
}

#[test]
fn plate_validation_errors() {
    let q = P3::new;
    let field_of = |e: Error| match e {
        Error::InvalidInput { field, reason, .. } => (field, reason),
        other => panic!("unexpected {other}"),
    };
    let sq = [q(0., 0., 0.), q(1., 0., 0.), q(1., 1., 0.), q(0., 1., 0.)];
    // Non-planar.
    let mut c = sq;
    c[2].z = 0.1;
    let (f, r) = field_of(Plate::from_corners(c, 0.01).unwrap_err());
    assert_eq!(f, "plate.corners[2]");
    assert!(r.contains("planar"), "{r}");
    // Planar, not a parallelogram.
    let mut c = sq;
    c[2].x = 1.5;
    let (f, r) = field_of(Plate::from_corners(c, 0.01).unwrap_err());
    assert_eq!(f, "plate.corners[2]");
    assert!(r.contains("parallelogram"), "{r}");
    // Collinear.
    let c = [q(0., 0., 0.), q(1., 0., 0.), q(3., 0., 0.), q(2., 0., 0.)];
    let (_, r) = field_of(Plate::from_corners(c, 0.01).unwrap_err());
    assert!(
        r.contains("collinear") || r.contains("parallelogram"),
        "{r}"
    );
    let (f, r) = field_of(
        Plate::from_three_points(q(0., 0., 0.), q(1., 1., 1.), q(2., 2., 2.), 0.01).unwrap_err(),
    );
    assert_eq!(f, "plate.p3");
    assert!(r.contains("collinear"), "{r}");
    // Degenerate: repeated corner.
    let (f, _) = field_of(
        Plate::from_three_points(q(0., 0., 0.), q(0., 0., 0.), q(0., 1., 0.), 0.01).unwrap_err(),
    );
    assert_eq!(f, "plate.p2");
    // NaN and thickness.
    let (f, _) = field_of(
        Plate::from_three_points(q(0., f64::NAN, 0.), q(1., 0., 0.), q(0., 1., 0.), 0.01)
            .unwrap_err(),
    );
    assert_eq!(f, "plate.p1[1]");
    for e in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        let (f, _) = field_of(Plate::from_corners(sq, e).unwrap_err());
        assert_eq!(f, "plate.half_thickness");
    }
}

#[test]
fn obstacle_validation_errors() {
    let o = P3::origin();
    assert!(Sphere::new(o, 0.0).is_err());
    assert!(Sphere::new(o, -1.0).is_err());
    assert!(Sphere::new(P3::new(f64::NAN, 0.0, 0.0), 1.0).is_err());
    assert!(Capsule::new(o, o, 0.1).is_ok());
    assert!(Capsule::new(o, P3::new(0.0, 0.0, f64::INFINITY), 0.1).is_err());
    assert!(BoxObstacle::new(Pose::identity(), Vector3::new(1.0, 0.0, 1.0)).is_err());
    assert!(ConvexHull::from_points(&[
        o,
        P3::new(1.0, 0.0, 0.0),
        P3::new(0.0, 1.0, 0.0),
        P3::new(1.0, 1.0, 0.0)
    ])
    .is_err());
    assert!(Mesh::new(vec![o, P3::new(1.0, 0.0, 0.0)], vec![[0, 1, 2]]).is_err());
    // Scene::new checks directly built obstacles and names them.
    let bad = Obstacle::Sphere(Sphere {
        center: o,
        radius: -0.1,
    });
    match Scene::new(vec![Obstacle::sphere(o, 0.1).unwrap(), bad]).unwrap_err() {
        Error::InvalidInput { field, .. } => assert_eq!(field, "obstacles[1].radius"),
        e => panic!("{e}"),
    }
}

/// Every obstacle's bounding sphere contains the obstacle: a segment's proximity distance is
/// never below the bounding-sphere lower bound.
#[test]
fn bounding_spheres_are_lower_bounds() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut r = || {
        P3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
    };
    let obstacles = vec![
        Obstacle::sphere(r(), 0.1).unwrap(),
        Obstacle::capsule(r(), r(), 0.1).unwrap(),
        Obstacle::plate_from_three_points(r(), r(), r(), 0.02).unwrap(),
        Obstacle::cuboid(
            Pose::from_parts(
                Translation3::new(0.2, 0.1, 0.0),
                pumaga_core::nalgebra::Rotation3::from_euler_angles(0.3, 0.2, 0.1),
            ),
            Vector3::new(0.1, 0.2, 0.3),
        )
        .unwrap(),
        Obstacle::convex_hull(&[r(), r(), r(), r(), r()]).unwrap(),
    ];
    let scene = Scene::new(obstacles).unwrap();
    for _ in 0..2000 {
        let (a, b) = (r(), r());
        let m = pumaga_core::nalgebra::center(&a, &b);
        let h = 0.5 * (b - a).norm();
        for (o, bs) in scene.obstacles().iter().zip(scene.bounds()) {
            let lb = (m - bs.center).norm() - h - bs.radius;
            assert!(o.proximity(&a, &b).distance >= lb - 1e-12);
        }
        // And `closest` returns the true minimum.
        let brute = scene
            .obstacles()
            .iter()
            .map(|o| o.proximity(&a, &b).distance)
            .fold(f64::INFINITY, f64::min);
        let (_, p) = scene.closest(&a, &b, f64::INFINITY).unwrap();
        assert_eq!(p.distance, brute);
    }
}

// ---------- gradients on the Puma ----------

fn q_strategy() -> impl Strategy<Value = [f64; 6]> {
    proptest::array::uniform6(-170.0..170.0f64).prop_map(|a| a.map(|d| d * DEG))
}

fn obstacle_strategy() -> impl Strategy<Value = Obstacle> {
    let c = || (-0.8..0.8f64, -0.8..0.8f64, -0.5..1.0f64).prop_map(|(x, y, z)| P3::new(x, y, z));
    prop_oneof![
        (c(), 0.05..0.2f64).prop_map(|(p, r)| Obstacle::sphere(p, r).unwrap()),
        (c(), c(), 0.05..0.2f64).prop_map(|(a, b, r)| Obstacle::capsule(a, b, r).unwrap()),
        (c(), c(), c())
            .prop_filter("non-degenerate", |(a, b, d)| (b - a).cross(&(d - a)).norm()
                > 0.05)
            .prop_map(|(a, b, d)| Obstacle::plate_from_three_points(a, b, d, 0.01).unwrap()),
        (c(), 0.05..0.3f64).prop_map(|(p, h)| Obstacle::cuboid(
            Pose::from_parts(
                Translation3::from(p.coords),
                pumaga_core::nalgebra::Rotation3::from_euler_angles(0.4, -0.3, 0.2)
            ),
            Vector3::new(h, 0.5 * h, 0.8 * h)
        )
        .unwrap()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn gradient_matches_finite_differences(q in q_strategy(), obs in obstacle_strategy(), seg in 0usize..7) {
        let m = puma560();
        let mut d = Data::new(&m);
        let s = m.segments[seg];
        let dist = |d: &mut Data, q: &[f64]| {
            kinematics::forward(&m, d, q).unwrap();
            obs.proximity(&d.points[s.a], &d.points[s.b]).distance
        };
        let d0 = dist(&mut d, &q);
        let prox = obs.proximity(&d.points[s.a], &d.points[s.b]);
        // Stay away from the non-smooth set where the axis touches the core. A box's
        // penetration depth comes from a separating axis that may turn with the segment, where
        // `distance_gradient` is documented as approximate: boxes are checked while separated.
        let penetration_ok = !matches!(obs, Obstacle::Box(_));
        prop_assume!(prox.normal.norm() > 0.5 && d0 > if penetration_ok { -0.005 } else { 1e-4 });
        let mut ja = [Vector3::zeros(); 6];
        let mut jb = [Vector3::zeros(); 6];
        kinematics::point_jacobian(&m, &d, s.a, &mut ja);
        kinematics::point_jacobian(&m, &d, s.b, &mut jb);
        let mut g = [0.0; 6];
        prop_assert!(distance_gradient(&prox, &ja, &jb, &mut g));
        let h = 1e-6;
        for k in 0..6 {
            let mut qp = q;
            let mut qm = q;
            qp[k] += h;
            qm[k] -= h;
            let (fp, fm) = (dist(&mut d, &qp), dist(&mut d, &qm));
            // Skip kinks (a switch of the minimising feature): one-sided slopes differ.
            let (sp, sm) = ((fp - d0) / h, (d0 - fm) / h);
            prop_assume!((sp - sm).abs() < 1e-3);
            let fd = (fp - fm) / (2.0 * h);
            prop_assert!((fd - g[k]).abs() < 1e-6 * (1.0 + fd.abs()), "joint {k}: fd {fd} vs {}", g[k]);
        }
    }
}
