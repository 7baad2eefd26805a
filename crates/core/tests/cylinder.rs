//! The exact cylinder obstacle: segment distances against parry (a second opinion) and against
//! dense sampling of the segment, witnesses, gradients, validation, and its lower bounds in a
//! scene.

use parry3d_f64::query;
use parry3d_f64::shape::{Cylinder as PCylinder, Segment as PSegment};
use proptest::prelude::*;
use pumaga_core::geometry::*;
use pumaga_core::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use pumaga_core::{Error, Pose};

type P3 = Point3<f64>;
type V3 = Vector3<f64>;

fn pt() -> impl Strategy<Value = P3> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| P3::new(x, y, z))
}

fn axis() -> impl Strategy<Value = V3> {
    prop_oneof![
        // Along world axes (the axis-aligned lower bound) and arbitrary.
        (0usize..3, prop::bool::ANY).prop_map(|(k, neg)| {
            let mut v = V3::zeros();
            v[k] = if neg { -1.0 } else { 1.0 };
            v
        }),
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
            .prop_filter("non-zero", |(x, y, z)| x * x + y * y + z * z > 1e-4)
            .prop_map(|(x, y, z)| V3::new(x, y, z)),
    ]
}

/// parry's cylinder has its axis along local y.
fn parry_pose(c: &Cylinder) -> Isometry3<f64> {
    let rot = UnitQuaternion::rotation_between(&V3::y(), &c.axis)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&V3::x_axis(), std::f64::consts::PI));
    Isometry3::from_parts(Translation3::from(c.center.coords), rot)
}

/// Signed distance of a point, by an independent formula (in the cylinder's own coordinates).
fn point_sd(p: &P3, c: &Cylinder) -> f64 {
    let w = p - c.center;
    let z = w.dot(&c.axis);
    let rho = (w - c.axis * z).norm();
    let dr = rho - c.radius;
    let dz = z.abs() - 0.5 * c.length;
    if dr <= 0.0 && dz <= 0.0 {
        dr.max(dz)
    } else {
        dr.max(0.0).hypot(dz.max(0.0))
    }
}

/// Minimum of the signed distance over `n + 1` samples of the segment.
fn sampled(a: &P3, b: &P3, c: &Cylinder, n: usize) -> f64 {
    (0..=n)
        .map(|k| point_sd(&(a + (b - a) * (k as f64 / n as f64)), c))
        .fold(f64::INFINITY, f64::min)
}

fn check(a: &P3, b: &P3, c: &Cylinder) -> Result<(), TestCaseError> {
    let p = segment_cylinder(a, b, c);
    // Witness on the segment at t, and on the surface at the stated distance.
    prop_assert!((0.0..=1.0).contains(&p.t));
    prop_assert!((a + (b - a) * p.t - p.on_segment).norm() < 1e-12);
    prop_assert!((point_sd(&p.on_segment, c) - p.distance).abs() < 1e-12);
    prop_assert!(point_sd(&p.on_obstacle, c).abs() < 1e-12, "{p:?}");
    prop_assert!(((p.on_segment - p.on_obstacle).norm() - p.distance.abs()).abs() < 1e-9);
    // Exact: no sample of the segment is nearer, and the samples come within the
    // Lipschitz gap |b − a| / (2n) of the minimum.
    let n = 4000;
    let s = sampled(a, b, c, n);
    prop_assert!(p.distance <= s + 1e-12, "{} > sampled {s}", p.distance);
    prop_assert!(p.distance >= s - (b - a).norm() / (2.0 * n as f64) - 1e-12);
    // A local minimum along the segment (the signed distance is convex along it, so this
    // makes it the minimum).
    for delta in [1e-2, 1e-4, 1e-6, 1e-8] {
        for t in [p.t - delta, p.t + delta] {
            if (0.0..=1.0).contains(&t) {
                let near = point_sd(&(a + (b - a) * t), c);
                prop_assert!(near >= p.distance - 1e-12, "t {t}: {near} < {}", p.distance);
            }
        }
    }
    // parry: the same distance when apart, an intersection when not.
    let cyl = PCylinder::new(0.5 * c.length, c.radius);
    let seg = PSegment::new(*a, *b);
    let iso = parry_pose(c);
    let id = Isometry3::identity();
    let d = query::distance(&id, &seg, &iso, &cyl).unwrap();
    if p.distance > 1e-6 {
        // parry's GJK on the curved surface stops early: it may overestimate by ~1e-5 (our
        // witness above has the smaller distance).
        prop_assert!((p.distance - d).abs() < 1e-4, "{} vs parry {d}", p.distance);
    } else if p.distance < -1e-6 {
        prop_assert!(query::intersection_test(&id, &seg, &iso, &cyl).unwrap());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn segment_cylinder_is_exact(a in pt(), b in pt(), c in pt(), u in axis(),
                                 r in 0.02..0.5f64, l in 0.02..1.5f64) {
        let cyl = Cylinder::new(c, u, r, l).unwrap();
        check(&a, &b, &cyl)?;
        // A zero-length segment, and segments along and across the axis.
        check(&a, &a, &cyl)?;
        check(&a, &(a + cyl.axis * 0.7), &cyl)?;
        let across = cyl.axis.cross(&V3::new(0.3, -0.5, 0.8));
        if across.norm() > 1e-3 {
            check(&(c - across), &(c + across + cyl.axis * 0.01), &cyl)?;
        }
    }

    /// The cylinder lies inside its capsule, which lies inside the bounding sphere; the scene's
    /// lower bound never exceeds the distance.
    #[test]
    fn capsule_and_bounds_are_lower_bounds(a in pt(), b in pt(), c in pt(), u in axis(),
                                           r in 0.02..0.5f64, l in 0.02..1.5f64) {
        let cyl = Cylinder::new(c, u, r, l).unwrap();
        let d = segment_cylinder(&a, &b, &cyl).distance;
        prop_assert!(segment_capsule(&a, &b, &cyl.capsule()).distance <= d + 1e-12);
        let scene = Scene::new(vec![Obstacle::Cylinder(cyl)]).unwrap();
        prop_assert!(scene.lower_bound(0, &a, &b) <= d + 1e-12);
        let bs = scene.bounds()[0];
        let m = pumaga_core::nalgebra::center(&a, &b);
        prop_assert!((m - bs.center).norm() - 0.5 * (b - a).norm() - bs.radius <= d + 1e-12);
        prop_assert_eq!(scene.closest(&a, &b, f64::INFINITY).unwrap().1.distance, d);
        prop_assert_eq!(Obstacle::Cylinder(cyl).proximity_below(&a, &b, d + 1e-3).map(|p| p.distance), Some(d));
    }
}

/// The gradient of the distance along the segment's motion: moving the segment by ε along the
/// normal grows the distance by ε (outside).
#[test]
fn normal_is_the_distance_gradient() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut r = |s: f64| {
        P3::new(
            rng.random_range(-s..s),
            rng.random_range(-s..s),
            rng.random_range(-s..s),
        )
    };
    let mut checked = 0;
    for _ in 0..2000 {
        let cyl = Cylinder::new(r(0.5), r(1.0).coords, 0.2, 0.6).unwrap();
        let (a, b) = (r(1.0), r(1.0));
        let p = segment_cylinder(&a, &b, &cyl);
        if p.distance < 1e-3 {
            continue;
        }
        let e = 1e-6;
        let moved = segment_cylinder(&(a + p.normal * e), &(b + p.normal * e), &cyl);
        assert!(
            (moved.distance - p.distance - e).abs() < 1e-9,
            "{p:?} {moved:?}"
        );
        checked += 1;
    }
    assert!(checked > 500);
}

#[test]
fn cylinder_constructors_and_validation() {
    let o = P3::origin();
    let c = Cylinder::new(o, V3::new(0.0, 0.0, 2.0), 0.1, 0.4).unwrap();
    assert_eq!(c.axis, V3::z());
    assert_eq!(c.ends(), (P3::new(0.0, 0.0, -0.2), P3::new(0.0, 0.0, 0.2)));
    let from_pose = Cylinder::from_pose(
        &Pose::from_parts(
            Translation3::new(1.0, 2.0, 3.0),
            pumaga_core::nalgebra::Rotation3::from_axis_angle(
                &V3::x_axis(),
                std::f64::consts::FRAC_PI_2,
            ),
        ),
        0.1,
        0.4,
    )
    .unwrap();
    assert!((from_pose.axis - V3::new(0.0, -1.0, 0.0)).norm() < 1e-15);
    assert_eq!(from_pose.center, P3::new(1.0, 2.0, 3.0));
    for (r, e) in [
        (Cylinder::new(o, V3::zeros(), 0.1, 0.4), "cylinder.axis"),
        (
            Cylinder::new(o, V3::new(f64::NAN, 0.0, 1.0), 0.1, 0.4),
            "cylinder.axis",
        ),
        (Cylinder::new(o, V3::z(), 0.0, 0.4), "cylinder.radius"),
        (Cylinder::new(o, V3::z(), 0.1, -1.0), "cylinder.length"),
        (
            Cylinder::new(P3::new(0.0, f64::INFINITY, 0.0), V3::z(), 0.1, 1.0),
            "cylinder.center[1]",
        ),
    ] {
        match r.unwrap_err() {
            Error::InvalidInput { field, .. } => assert_eq!(field, e),
            other => panic!("{other}"),
        }
    }
    // Directly built, with a non-unit axis: Scene::new names it.
    let bad = Obstacle::Cylinder(Cylinder {
        axis: V3::new(0.0, 0.0, 2.0),
        ..c
    });
    match Scene::new(vec![bad]).unwrap_err() {
        Error::InvalidInput { field, .. } => assert_eq!(field, "obstacles[0].axis"),
        e => panic!("{e}"),
    }
    // Points on the axis inside, nearest to the side: the witness lies on the surface.
    let p = segment_cylinder(&o, &o, &Cylinder::new(o, V3::z(), 0.1, 1.0).unwrap());
    assert_eq!(p.distance, -0.1);
    assert!(((p.on_obstacle - o).norm() - 0.1).abs() < 1e-15);
}

/// In a scene with other obstacles, the pruned closest-pair search finds the brute-force
/// minimum.
#[test]
fn scene_with_cylinders_equals_brute_force() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    for case in 0..300 {
        let mut p = |s: f64| {
            P3::new(
                rng.random_range(-s..s),
                rng.random_range(-s..s),
                rng.random_range(-s..s),
            )
        };
        let mut obstacles = vec![
            Obstacle::sphere(p(1.0), 0.1).unwrap(),
            Obstacle::capsule(p(1.0), p(1.0), 0.05).unwrap(),
            Obstacle::cuboid(Pose::translation(0.3, -0.2, 0.1), V3::new(0.1, 0.2, 0.05)).unwrap(),
        ];
        for k in 0..1 + case % 4 {
            let u = if k % 2 == 0 { V3::z() } else { p(1.0).coords };
            obstacles.push(Obstacle::cylinder(p(1.0), u, 0.05 + 0.1 * (k as f64), 0.4).unwrap());
        }
        let scene = Scene::new(obstacles).unwrap();
        let segs: Vec<(P3, P3, f64)> = (0..1 + case % 9).map(|_| (p(1.5), p(1.5), 0.05)).collect();
        let (i, k, prox) = scene.closest_of_segments(segs.len(), |i| segs[i]).unwrap();
        let brute = segs
            .iter()
            .flat_map(|(a, b, r)| {
                scene
                    .obstacles()
                    .iter()
                    .map(move |o| o.proximity(a, b).distance - r)
            })
            .fold(f64::INFINITY, f64::min);
        assert_eq!(prox.distance - segs[i].2, brute, "case {case}");
        assert_eq!(prox, scene.obstacles()[k].proximity(&segs[i].0, &segs[i].1));
    }
}
