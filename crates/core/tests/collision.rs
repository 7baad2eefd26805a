//! Clearance against a brute-force minimum, self-collision pairs of the built-in Puma, and the
//! conservative motion check against dense sampling.
// Index loops over joints and segment pairs, as the math writes them.
#![allow(clippy::needless_range_loop)]

use proptest::prelude::*;
use pumaga_core::collision::*;
use pumaga_core::geometry::*;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::model::JointKind;
use pumaga_core::nalgebra::{Point3, Rotation3, Translation3, Vector3};
use pumaga_core::robots::puma560;
use pumaga_core::{Model, Pose};

type P3 = Point3<f64>;
const DEG: f64 = std::f64::consts::PI / 180.0;

fn example1_start() -> [f64; 6] {
    [59.09, -145.38, 13.03, 1.13, 31.68, 0.0].map(|d| d * DEG)
}

fn brute_clearance(m: &Model, d: &Data, scene: &Scene) -> (f64, usize, usize) {
    let mut best = (f64::INFINITY, usize::MAX, usize::MAX);
    for (i, s) in m.segments.iter().enumerate() {
        for (k, o) in scene.obstacles().iter().enumerate() {
            let c = o.proximity(&d.points[s.a], &d.points[s.b]).distance - s.radius;
            if c < best.0 {
                best = (c, i, k);
            }
        }
    }
    best
}

fn brute_self(m: &Model, d: &Data) -> f64 {
    m.self_collision_pairs
        .iter()
        .map(|&(i, j)| {
            let (s1, s2) = (m.segments[i], m.segments[j]);
            let (_, _, p1, p2) = closest_segment_segment(
                &d.points[s1.a],
                &d.points[s1.b],
                &d.points[s2.a],
                &d.points[s2.b],
            );
            (p1 - p2).norm() - s1.radius - s2.radius
        })
        .fold(f64::INFINITY, f64::min)
}

fn pt() -> impl Strategy<Value = P3> {
    (-0.9..0.9f64, -0.9..0.9f64, -0.6..1.2f64).prop_map(|(x, y, z)| P3::new(x, y, z))
}

fn primitive() -> impl Strategy<Value = Obstacle> {
    prop_oneof![
        (pt(), 0.03..0.15f64).prop_map(|(c, r)| Obstacle::sphere(c, r).unwrap()),
        (pt(), pt(), 0.03..0.15f64).prop_map(|(a, b, r)| Obstacle::capsule(a, b, r).unwrap()),
        (pt(), pt(), pt())
            .prop_filter("non-degenerate", |(a, b, c)| (b - a).cross(&(c - a)).norm()
                > 0.02)
            .prop_map(|(a, b, c)| Obstacle::plate_from_three_points(a, b, c, 0.01).unwrap()),
        (pt(), 0.03..0.2f64).prop_map(|(c, h)| Obstacle::cuboid(
            Pose::from_parts(
                Translation3::from(c.coords),
                Rotation3::from_euler_angles(0.1, 0.7, -0.4)
            ),
            Vector3::new(h, h * 0.6, h * 1.3)
        )
        .unwrap()),
    ]
}

fn q_strategy() -> impl Strategy<Value = [f64; 6]> {
    proptest::array::uniform6(-160.0..160.0f64).prop_map(|a| a.map(|d| d * DEG))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn clearance_equals_brute_force(q in q_strategy(), obs in proptest::collection::vec(primitive(), 0..12)) {
        let m = puma560();
        let mut d = Data::new(&m);
        kinematics::forward(&m, &mut d, &q).unwrap();
        let scene = Scene::new(obs).unwrap();
        let c = clearance(&m, &d, &scene);
        let (bd, bi, bk) = brute_clearance(&m, &d, &scene);
        prop_assert_eq!(c.distance, bd);
        if scene.is_empty() {
            prop_assert_eq!(c.segment, usize::MAX);
        } else {
            // Same value; the pair may differ only on an exact tie.
            let s = m.segments[c.segment];
            let p = scene.obstacles()[c.obstacle].proximity(&d.points[s.a], &d.points[s.b]);
            prop_assert_eq!(p.distance - s.radius, bd);
            prop_assert!(c.segment == bi && c.obstacle == bk || p.distance - s.radius == bd);
            prop_assert_eq!(p.on_segment, c.on_robot);
        }
        prop_assert_eq!(self_clearance(&m, &d).distance, brute_self(&m, &d));
    }
}

/// Distances of every non-adjacent pair of Puma capsules at q = 0, at Example 1's start, and
/// the minimum over random configurations: the built-in pairs must be apart at both reference
/// configurations. Run with `--nocapture` to see the table.
#[test]
fn puma_self_collision_pairs() {
    use rand::{Rng, SeedableRng};
    let m = puma560();
    let mut d = Data::new(&m);
    let n = m.segments.len();
    let pair = |d: &Data, i: usize, j: usize| {
        let (s1, s2) = (m.segments[i], m.segments[j]);
        let (_, _, p1, p2) = closest_segment_segment(
            &d.points[s1.a],
            &d.points[s1.b],
            &d.points[s2.a],
            &d.points[s2.b],
        );
        (p1 - p2).norm() - s1.radius - s2.radius
    };
    let mut at0 = vec![vec![0.0; n]; n];
    let mut at1 = vec![vec![0.0; n]; n];
    kinematics::forward(&m, &mut d, &[0.0; 6]).unwrap();
    for i in 0..n {
        for j in i + 2..n {
            at0[i][j] = pair(&d, i, j);
        }
    }
    kinematics::forward(&m, &mut d, &example1_start()).unwrap();
    for i in 0..n {
        for j in i + 2..n {
            at1[i][j] = pair(&d, i, j);
        }
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let (lo, hi) = m.position_limits();
    let mut minr = vec![vec![f64::INFINITY; n]; n];
    let mut q = [0.0; 6];
    for _ in 0..20000 {
        for k in 0..6 {
            q[k] = rng.random_range(lo[k]..hi[k]);
        }
        kinematics::forward(&m, &mut d, &q).unwrap();
        for i in 0..n {
            for j in i + 2..n {
                minr[i][j] = minr[i][j].min(pair(&d, i, j));
            }
        }
    }
    for i in 0..n {
        for j in i + 2..n {
            println!(
                "pair ({i},{j}): q=0 {:+.4}  example1 {:+.4}  min over limits {:+.4}{}",
                at0[i][j],
                at1[i][j],
                minr[i][j],
                if m.self_collision_pairs.contains(&(i, j)) {
                    "  [built-in]"
                } else {
                    ""
                }
            );
        }
    }
    for &(i, j) in &m.self_collision_pairs {
        assert!(j > i + 1, "adjacent pair ({i},{j})");
        assert!(at0[i][j] > 0.0 && at1[i][j] > 0.0, "pair ({i},{j}) touches");
    }
}

fn sphere_scene(c: P3, r: f64) -> Scene {
    Scene::new(vec![Obstacle::sphere(c, r).unwrap()]).unwrap()
}

/// A sphere straddling the straight-line path of the tool: both ends are free, the motion is
/// not. A far sphere: free.
#[test]
fn motion_through_a_sphere_is_rejected() {
    let m = puma560();
    let bound = MotionBound::new(&m).unwrap();
    let mut d = Data::new(&m);
    let qa = example1_start();
    let qb = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0].map(|x| x * DEG);
    // Put a small sphere on the tool point at the middle of the motion.
    let mid: Vec<f64> = (0..6).map(|k| 0.5 * (qa[k] + qb[k])).collect();
    kinematics::forward(&m, &mut d, &mid).unwrap();
    let g4 = d.points[m.point_index("g4").unwrap()];
    let scene = sphere_scene(g4, 0.03);
    for q in [&qa[..], &qb[..]] {
        kinematics::forward(&m, &mut d, q).unwrap();
        assert!(
            clearance(&m, &d, &scene).distance > 0.05,
            "ends must be free"
        );
    }
    let opts = MotionOptions::default();
    let r = motion_is_free(&m, &mut d, &scene, &bound, &qa, &qb, &opts).unwrap();
    assert!(!r.free, "{r:?}");
    assert!(!r.step_limit);
    assert!(r.min_clearance <= opts.tolerance);
    let s = r.blocked_at.unwrap();
    assert!(s > 0.0 && s < 0.5 + 1e-9, "{s}");
    // The configuration where it stopped does touch (within tolerance).
    assert!(clearance(&m, &d, &scene).distance <= opts.tolerance);

    // Far away: free, with a handful of steps.
    let far = sphere_scene(P3::new(3.0, 3.0, 3.0), 0.2);
    let r = motion_is_free(&m, &mut d, &far, &bound, &qa, &qb, &opts).unwrap();
    assert!(r.free, "{r:?}");
    assert!(r.steps >= 1 && r.steps < 100, "{r:?}");
    // Same ends: one evaluation.
    let r = motion_is_free(&m, &mut d, &far, &bound, &qa, &qa, &opts).unwrap();
    assert!(r.free && r.steps == 1, "{r:?}");
    // A start in collision is rejected at s = 0.
    kinematics::forward(&m, &mut d, &qa).unwrap();
    let at_start = sphere_scene(d.points[m.point_index("g2").unwrap()], 0.1);
    let r = motion_is_free(&m, &mut d, &at_start, &bound, &qa, &qb, &opts).unwrap();
    assert!(!r.free && r.blocked_at == Some(0.0));
    // Bad input.
    assert!(motion_is_free(&m, &mut d, &far, &bound, &qa[..5], &qb, &opts).is_err());
    let mut nan = qb;
    nan[2] = f64::NAN;
    assert!(motion_is_free(&m, &mut d, &far, &bound, &qa, &nan, &opts).is_err());
}

/// The motion bound really bounds the endpoint speeds: |J_p · dq| ≤ Σ r_j |dq_j|.
#[test]
fn motion_bound_bounds_point_speeds() {
    use rand::{Rng, SeedableRng};
    let m = puma560();
    let bound = MotionBound::new(&m).unwrap();
    let mut d = Data::new(&m);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut ja = [Vector3::zeros(); 6];
    let mut q = [0.0; 6];
    for _ in 0..2000 {
        for k in 0..6 {
            q[k] = rng.random_range(-3.0..3.0);
        }
        kinematics::forward(&m, &mut d, &q).unwrap();
        for (i, s) in m.segments.iter().enumerate() {
            for p in [s.a, s.b] {
                kinematics::point_jacobian(&m, &d, p, &mut ja);
                for j in 0..6 {
                    assert!(
                        ja[j].norm() <= bound.rate(i, j) + 1e-12,
                        "segment {i} joint {j}"
                    );
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(60))]

    /// If the conservative check says free, 1000 samples along the motion find no contact
    /// (obstacles and self-collision pairs). The curve check of the same line, with the
    /// rates of the line, is the motion check, to the step.
    #[test]
    fn free_motion_has_no_sampled_contact(qa in q_strategy(), qb in q_strategy(),
                                          obs in proptest::collection::vec(primitive(), 1..6)) {
        let m = puma560();
        let bound = MotionBound::new(&m).unwrap();
        let mut d = Data::new(&m);
        let scene = Scene::new(obs).unwrap();
        let opts = MotionOptions::default();
        let r = motion_is_free(&m, &mut d, &scene, &bound, &qa, &qb, &opts).unwrap();
        let (line, rate) = arc(&qa, &qb, &[0.0; 6]);
        let curve = curve_is_free(&m, &mut d, &scene, &bound, &rate, line, &opts).unwrap();
        prop_assert_eq!(r, curve);
        let min_sampled = min_sampled_clearance(&m, &mut d, &scene, line);
        if r.free {
            prop_assert!(min_sampled >= 0.0, "free but sampled clearance {min_sampled}");
            prop_assert!(r.min_clearance >= min_sampled - 1e-12 || r.min_clearance > 0.0);
        }
        // And if sampling finds a real contact, the check must not say free.
        if min_sampled < 0.0 {
            prop_assert!(!r.free);
        }
    }
}

/// Timing of `clearance` (Puma's 7 capsules, 10 primitives); printed, not asserted (the
/// machine is shared). Run with `--nocapture`.
#[test]
fn clearance_timing() {
    use rand::{Rng, SeedableRng};
    let m = puma560();
    let mut d = Data::new(&m);
    let q = example1_start();
    let pl = |y: f64| {
        Obstacle::plate_from_corners(
            [
                P3::new(-0.5, y, 0.0),
                P3::new(-0.5, y, 2.0),
                P3::new(-1.3, y, 2.0),
                P3::new(-1.3, y, 0.0),
            ],
            0.01,
        )
        .unwrap()
    };
    let scene = Scene::new(vec![
        Obstacle::sphere(P3::new(-0.85, -0.40, 0.50), 0.15).unwrap(),
        Obstacle::sphere(P3::new(-0.75, 0.00, 0.50), 0.15).unwrap(),
        Obstacle::sphere(P3::new(-0.60, 0.20, 0.30), 0.15).unwrap(),
        Obstacle::capsule(P3::new(-0.85, -0.5, 0.0), P3::new(-0.85, -0.5, 2.0), 0.15).unwrap(),
        Obstacle::capsule(P3::new(-0.75, 0.0, 0.0), P3::new(-0.75, 0.0, 2.0), 0.15).unwrap(),
        Obstacle::capsule(P3::new(-0.7, 0.2, 0.0), P3::new(-0.7, 0.2, 2.0), 0.15).unwrap(),
        pl(-0.35),
        pl(0.0),
        pl(0.3),
        Obstacle::sphere(P3::new(0.5, 0.5, 0.5), 0.1).unwrap(),
    ])
    .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let configs: Vec<[f64; 6]> = (0..64)
        .map(|_| std::array::from_fn(|k| q[k] + rng.random_range(-0.5..0.5)))
        .collect();
    let mut datas: Vec<Data> = configs
        .iter()
        .map(|c| {
            let mut dd = Data::new(&m);
            kinematics::forward(&m, &mut dd, c).unwrap();
            dd
        })
        .collect();
    kinematics::forward(&m, &mut d, &q).unwrap();
    let iters = 20000;
    let t0 = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 0..iters {
        acc += clearance(&m, &datas[k % datas.len()], &scene).distance;
    }
    let dt = t0.elapsed().as_secs_f64() / iters as f64;
    datas.clear();
    println!("clearance: {:.3} µs per call (checksum {acc:.3})", dt * 1e6);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Along a joint-linear motion, the distance between any two capsule axes changes no
    /// faster than `pair_speed`, and a segment's clearance to a fixed obstacle no faster than
    /// `segment_speed` (finite differences in the path parameter).
    #[test]
    fn speed_bounds_hold(qa in q_strategy(), qb in q_strategy(), s in 0.0..0.999f64,
                         obs in primitive()) {
        let m = puma560();
        let bound = MotionBound::new(&m).unwrap();
        let mut d = Data::new(&m);
        let dq: Vec<f64> = (0..6).map(|j| qb[j] - qa[j]).collect();
        let at = |d: &mut Data, s: f64| {
            let q: Vec<f64> = (0..6).map(|j| qa[j] + s * dq[j]).collect();
            kinematics::forward(&m, d, &q).unwrap();
        };
        let ds = 1e-6;
        let n = m.segments.len();
        let pair = |d: &Data, i: usize, j: usize| {
            let (s1, s2) = (m.segments[i], m.segments[j]);
            let (_, _, p1, p2) = closest_segment_segment(
                &d.points[s1.a], &d.points[s1.b], &d.points[s2.a], &d.points[s2.b]);
            (p1 - p2).norm()
        };
        at(&mut d, s);
        let d0: Vec<f64> = (0..n * n).map(|k| pair(&d, k / n, k % n)).collect();
        let o0: Vec<f64> = m.segments.iter().map(|sg| obs.proximity(&d.points[sg.a], &d.points[sg.b]).distance).collect();
        at(&mut d, s + ds);
        for i in 0..n {
            for j in 0..n {
                if i == j { continue; }
                let rate = (pair(&d, i, j) - d0[i * n + j]).abs() / ds;
                prop_assert!(rate <= bound.pair_speed(i, j, &dq) * (1.0 + 1e-6) + 1e-6,
                    "pair ({i},{j}): {rate} > {}", bound.pair_speed(i, j, &dq));
            }
            let sg = m.segments[i];
            let rate = (obs.proximity(&d.points[sg.a], &d.points[sg.b]).distance - o0[i]).abs() / ds;
            prop_assert!(rate <= bound.segment_speed(i, &dq) * (1.0 + 1e-6) + 1e-6,
                "segment {i}: {rate} > {}", bound.segment_speed(i, &dq));
        }
    }
}

/// Conservative advancement computed the plain way (every segment against every obstacle and
/// every self-collision pair at each step, public API only): what `motion_is_free` must
/// return exactly, its pruning (distance cutoffs, clearance bounds carried between steps,
/// bounding spheres) notwithstanding.
fn plain_motion_check(
    m: &Model,
    scene: &Scene,
    bound: &MotionBound,
    qa: &[f64],
    qb: &[f64],
    opts: &MotionOptions,
) -> MotionCheck {
    let mut d = Data::new(m);
    let dq: Vec<f64> = qb.iter().zip(qa).map(|(b, a)| b - a).collect();
    let (mut s, mut steps, mut min_c) = (0.0f64, 0usize, f64::INFINITY);
    loop {
        let q: Vec<f64> = (0..qa.len())
            .map(|j| if s >= 1.0 { qb[j] } else { qa[j] + s * dq[j] })
            .collect();
        kinematics::forward(m, &mut d, &q).unwrap();
        steps += 1;
        let n = m.dof();
        let axis = |j: usize| {
            (m.joints[j].kind == JointKind::Revolute).then(|| {
                let f = &d.frames[j + 1];
                (
                    f.translation.vector,
                    f.rotation.matrix().column(2).into_owned(),
                )
            })
        };
        let rates = |k: usize| (0..n).map(|j| bound.rate(k, j)).collect::<Vec<f64>>();
        // The local advance of segment k at clearance c, moved by the joints from j0 up to
        // its frame (0 when it spans frames).
        let local = |k: usize, j0: usize, c: f64| {
            let sg = &m.segments[k];
            let f = m.points[sg.a].frame;
            if f != m.points[sg.b].frame {
                return 0.0;
            }
            let ends = [&d.points[sg.a].coords, &d.points[sg.b].coords];
            local_advance(c, ends, 0.0, j0.min(n)..f.min(n), &rates(k), &dq, axis)
        };
        let (mut c_all, mut step) = (f64::INFINITY, f64::INFINITY);
        for (i, seg) in m.segments.iter().enumerate() {
            let c = scene
                .closest(&d.points[seg.a], &d.points[seg.b], f64::INFINITY)
                .map_or(f64::INFINITY, |(_, p)| p.distance - seg.radius);
            c_all = c_all.min(c);
            let v = bound.segment_speed(i, &dq);
            if v > 0.0 {
                step = step.min((c / v).max(local(i, 0, c)));
            }
        }
        if opts.self_collision {
            for &(i, j) in &m.self_collision_pairs {
                let (s1, s2) = (&m.segments[i], &m.segments[j]);
                let (_, _, p1, p2) = closest_segment_segment(
                    &d.points[s1.a],
                    &d.points[s1.b],
                    &d.points[s2.a],
                    &d.points[s2.b],
                );
                let c = (p1 - p2).norm() - s1.radius - s2.radius;
                c_all = c_all.min(c);
                let v = bound.pair_speed(i, j, &dq);
                if v > 0.0 {
                    let (fi, fj) = (m.points[s1.a].frame, m.points[s2.a].frame);
                    let spans = fi != m.points[s1.b].frame || fj != m.points[s2.b].frame;
                    let l = if spans {
                        0.0
                    } else if fi <= fj {
                        local(j, fi, c)
                    } else {
                        local(i, fj, c)
                    };
                    step = step.min((c / v).max(l));
                }
            }
        }
        min_c = min_c.min(c_all);
        let out = |free, blocked_at, step_limit| MotionCheck {
            free,
            steps,
            min_clearance: min_c,
            blocked_at,
            step_limit,
        };
        if c_all <= opts.tolerance || c_all.is_nan() {
            return out(false, Some(s), false);
        }
        if s >= 1.0 || s + step > 1.0 {
            return out(true, None, false);
        }
        if steps >= opts.max_steps {
            return out(false, Some(s), true);
        }
        s = (s + step).min(1.0);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// `motion_is_free` returns exactly the plain conservative advancement (same steps, same
    /// least clearance, same verdict), with and without self-collision pairs.
    #[test]
    fn motion_check_is_the_plain_advancement(qa in q_strategy(), qb in q_strategy(),
                                             obs in proptest::collection::vec(primitive(), 0..6),
                                             self_collision in any::<bool>()) {
        let m = puma560();
        let bound = MotionBound::new(&m).unwrap();
        let mut d = Data::new(&m);
        let scene = Scene::new(obs).unwrap();
        let opts = MotionOptions { self_collision, ..MotionOptions::default() };
        let r = motion_is_free(&m, &mut d, &scene, &bound, &qa, &qb, &opts).unwrap();
        prop_assert_eq!(r, plain_motion_check(&m, &scene, &bound, &qa, &qb, &opts));
    }
}

/// The same on the spherized Panda and UR5 in MotionBenchMaker scenes (boxes and exact
/// cylinders; 59 and 40 spheres, 690 and 383 self-collision pairs), when the data is there.
#[test]
fn motion_check_is_the_plain_advancement_on_mbm_robots() {
    use pumaga_core::mbm::{data_dir, load_mbm, robot_model, CylinderModel};
    let Some(dir) = data_dir() else {
        eprintln!("skipped: no MotionBenchMaker data (set PUMAGA_MBM_DIR)");
        return;
    };
    for robot in ["panda", "ur5"] {
        let m = robot_model(&dir, robot).unwrap();
        let file = load_mbm(dir.join(format!("mbm_{robot}.json"))).unwrap();
        let bound = MotionBound::new(&m).unwrap();
        let mut d = Data::new(&m);
        let mut x = 0.377f64;
        let mut next = || {
            x = (x * 7.919 + 0.173).fract();
            x
        };
        let (mut free, mut total) = (0, 0);
        for problems in file.problems.values() {
            for p in problems.iter().take(3) {
                let scene = p.scene(CylinderModel::Exact).unwrap();
                for k in 0..12 {
                    let qa: Vec<f64> = m
                        .joints
                        .iter()
                        .map(|j| j.limits.min + next() * (j.limits.max - j.limits.min))
                        .collect();
                    let qb: Vec<f64> = qa
                        .iter()
                        .zip(&m.joints)
                        .map(|(q, j)| (q + (next() - 0.5) * 1.2).clamp(j.limits.min, j.limits.max))
                        .collect();
                    let opts = MotionOptions {
                        self_collision: k % 2 == 0,
                        ..MotionOptions::default()
                    };
                    let r = motion_is_free(&m, &mut d, &scene, &bound, &qa, &qb, &opts).unwrap();
                    assert_eq!(r, plain_motion_check(&m, &scene, &bound, &qa, &qb, &opts));
                    free += r.free as usize;
                    total += 1;
                }
            }
        }
        // Both verdicts were exercised.
        assert!(free > 0 && free < total, "{robot}: {free} of {total} free");
    }
}

/// The least clearance (obstacles and self-collision pairs) of 1001 configurations equally
/// spaced in s along `position(s, q)`, s ∈ [0, 1].
fn min_sampled_clearance(
    m: &Model,
    d: &mut Data,
    scene: &Scene,
    position: impl Fn(f64, &mut [f64]),
) -> f64 {
    let mut q = [0.0; 6];
    let mut min_sampled = f64::INFINITY;
    for k in 0..=1000 {
        position(k as f64 / 1000.0, &mut q);
        kinematics::forward(m, d, &q).unwrap();
        let c = clearance(m, d, scene)
            .distance
            .min(self_clearance(m, d).distance);
        min_sampled = min_sampled.min(c);
    }
    min_sampled
}

/// A joint-space arc: the chord from `qa` to `qb` bent by `w` (`sin(π s) · w` at s), and
/// a bound on its joint rates `|dq_j/ds| ≤ |qb_j − qa_j| + π |w_j|`.
fn arc(qa: &[f64; 6], qb: &[f64; 6], w: &[f64; 6]) -> (impl Fn(f64, &mut [f64]) + Copy, [f64; 6]) {
    let (qa, qb, w) = (*qa, *qb, *w);
    let position = move |s: f64, q: &mut [f64]| {
        let bend = (std::f64::consts::PI * s).sin();
        for j in 0..6 {
            q[j] = qa[j] + s * (qb[j] - qa[j]) + bend * w[j];
        }
    };
    let rate = std::array::from_fn(|j| (qb[j] - qa[j]).abs() + std::f64::consts::PI * w[j].abs());
    (position, rate)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(60))]

    /// If the curve check says free, 1000 samples along a bent motion find no contact; if
    /// the samples find one, it does not say free.
    #[test]
    fn free_curve_has_no_sampled_contact(qa in q_strategy(), qb in q_strategy(),
                                         w in prop::array::uniform6(-0.5f64..0.5),
                                         obs in proptest::collection::vec(primitive(), 1..6)) {
        let m = puma560();
        let bound = MotionBound::new(&m).unwrap();
        let mut d = Data::new(&m);
        let scene = Scene::new(obs).unwrap();
        let opts = MotionOptions::default();
        let (position, rate) = arc(&qa, &qb, &w);
        let r = curve_is_free(&m, &mut d, &scene, &bound, &rate, position, &opts).unwrap();
        let min_sampled = min_sampled_clearance(&m, &mut d, &scene, position);
        if r.free {
            prop_assert!(min_sampled >= 0.0, "free but sampled clearance {min_sampled}");
        }
        if min_sampled < 0.0 {
            prop_assert!(!r.free);
        }
    }
}

/// The curve is checked, not its chord: a sphere on the tool point at the middle of a bent
/// motion blocks the curve while the chord between the same ends is free; bad rates are
/// errors.
#[test]
fn curve_check_follows_the_curve() {
    let m = puma560();
    let bound = MotionBound::new(&m).unwrap();
    let mut d = Data::new(&m);
    let qa = example1_start();
    let qb = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0].map(|x| x * DEG);
    let w = [0.6, 0.0, -0.4, 0.0, 0.0, 0.0];
    let (position, rate) = arc(&qa, &qb, &w);
    let mut mid = [0.0; 6];
    position(0.5, &mut mid);
    kinematics::forward(&m, &mut d, &mid).unwrap();
    let scene = sphere_scene(d.points[m.point_index("g4").unwrap()], 0.03);
    let opts = MotionOptions::default();
    let chord = motion_is_free(&m, &mut d, &scene, &bound, &qa, &qb, &opts).unwrap();
    assert!(chord.free, "{chord:?}");
    let r = curve_is_free(&m, &mut d, &scene, &bound, &rate, position, &opts).unwrap();
    assert!(!r.free && !r.step_limit, "{r:?}");
    let s = r.blocked_at.unwrap();
    assert!(s > 0.0 && s < 0.5 + 1e-9, "{s}");
    assert!(clearance(&m, &d, &scene).distance <= opts.tolerance);
    let far = sphere_scene(P3::new(3.0, 3.0, 3.0), 0.2);
    assert!(
        curve_is_free(&m, &mut d, &far, &bound, &rate, position, &opts)
            .unwrap()
            .free
    );
    let mut negative = rate;
    negative[1] = -1.0;
    assert!(curve_is_free(&m, &mut d, &far, &bound, &negative, position, &opts).is_err());
    assert!(curve_is_free(&m, &mut d, &far, &bound, &rate[..5], position, &opts).is_err());
    let nan = |_: f64, q: &mut [f64]| q.fill(f64::NAN);
    assert!(
        !curve_is_free(&m, &mut d, &far, &bound, &rate, nan, &opts)
            .unwrap()
            .free
    );
}
