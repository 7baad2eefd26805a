//! The validity checker against `collision::clearance` / `self_clearance` on random states,
//! and its motion check against `collision::motion_is_free` (whatever it accepts,
//! `motion_is_free` accepts) and against dense sampling, on the Puma 560 among random
//! primitives and on VAMP's spherized Panda in MotionBenchMaker scenes (skipped without the
//! data).
// Index loops over joints, as the math writes them.
#![allow(clippy::needless_range_loop)]

use pumaga_core::collision::{
    clearance, motion_is_free, self_clearance, MotionBound, MotionOptions,
};
use pumaga_core::geometry::*;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::mbm::{self, CylinderModel};
use pumaga_core::nalgebra::{Point3, Rotation3, Translation3, Vector3};
use pumaga_core::robots::puma560;
use pumaga_core::urdf::{load_urdf_with_srdf, parse_urdf_with_srdf, UrdfOptions};
use pumaga_core::validity::{ValidityChecker, ValidityData, DEFAULT_MARGIN};
use pumaga_core::{Model, Pose};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

type P3 = Point3<f64>;

/// The reference answer: within the limits, and every clearance above the margin.
fn reference(m: &Model, d: &mut Data, scene: &Scene, q: &[f64], margin: f64) -> bool {
    kinematics::forward(m, d, q).unwrap();
    m.within_limits(q)
        && clearance(m, d, scene).distance > margin
        && self_clearance(m, d).distance > margin
}

fn random_primitive(rng: &mut ChaCha8Rng) -> Obstacle {
    let pt = |rng: &mut ChaCha8Rng| {
        P3::new(
            rng.random_range(-0.9..0.9),
            rng.random_range(-0.9..0.9),
            rng.random_range(-0.6..1.2),
        )
    };
    match rng.random_range(0..6) {
        0 => Obstacle::sphere(pt(rng), rng.random_range(0.03..0.15)).unwrap(),
        1 => {
            let (a, b) = (pt(rng), pt(rng));
            Obstacle::capsule(a, b, rng.random_range(0.03..0.15)).unwrap()
        }
        2 => loop {
            let (a, b, c) = (pt(rng), pt(rng), pt(rng));
            if (b - a).cross(&(c - a)).norm() > 0.02 {
                break Obstacle::plate_from_three_points(a, b, c, 0.01).unwrap();
            }
        },
        3 => {
            let c = pt(rng);
            let h = rng.random_range(0.03..0.2);
            Obstacle::cuboid(
                Pose::from_parts(
                    Translation3::from(c.coords),
                    Rotation3::from_euler_angles(
                        rng.random_range(-3.0..3.0),
                        rng.random_range(-3.0..3.0),
                        rng.random_range(-3.0..3.0),
                    ),
                ),
                Vector3::new(h, h * 0.6, h * 1.3),
            )
            .unwrap()
        }
        4 => {
            let c = pt(rng);
            let u = pt(rng).coords + Vector3::new(0.0, 0.0, 0.01);
            Obstacle::cylinder(
                c,
                u,
                rng.random_range(0.03..0.15),
                rng.random_range(0.05..0.8),
            )
            .unwrap()
        }
        _ => {
            let c = pt(rng);
            let ps: Vec<P3> = (0..6)
                .map(|_| {
                    c + Vector3::new(
                        rng.random_range(-0.15..0.15),
                        rng.random_range(-0.15..0.15),
                        rng.random_range(-0.15..0.15),
                    )
                })
                .collect();
            Obstacle::convex_hull(&ps).unwrap()
        }
    }
}

/// A configuration within the limits widened by 5 % of the range on each side (so that some
/// lie outside).
fn random_q(rng: &mut ChaCha8Rng, m: &Model) -> Vec<f64> {
    m.joints
        .iter()
        .map(|j| {
            let w = 0.05 * (j.limits.max - j.limits.min);
            rng.random_range(j.limits.min - w..j.limits.max + w)
        })
        .collect()
}

fn random_in_limits(rng: &mut ChaCha8Rng, m: &Model) -> Vec<f64> {
    m.joints
        .iter()
        .map(|j| rng.random_range(j.limits.min..=j.limits.max))
        .collect()
}

#[test]
fn puma_config_valid_equals_clearance() {
    let m = puma560();
    let mut d = Data::new(&m);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (mut yes, mut no, mut limits) = (0, 0, 0);
    for case in 0..400 {
        let n = case % 12;
        let scene = Scene::new((0..n).map(|_| random_primitive(&mut rng)).collect()).unwrap();
        for margin in [0.0, DEFAULT_MARGIN, 0.02] {
            let checker = ValidityChecker::new(&m, &scene, margin).unwrap();
            let mut vd = ValidityData::new(&checker);
            for _ in 0..20 {
                let q = random_q(&mut rng, &m);
                let expected = reference(&m, &mut d, &scene, &q, margin);
                assert_eq!(
                    checker.config_valid(&mut vd, &q),
                    expected,
                    "case {case}, q {q:?}"
                );
                for t in [0.0, 0.05] {
                    assert_eq!(
                        checker.config_clear_by(&mut vd, &q, t),
                        reference(&m, &mut d, &scene, &q, t)
                    );
                }
                if expected {
                    yes += 1;
                } else {
                    no += 1;
                }
                limits += usize::from(!m.within_limits(&q));
            }
        }
    }
    eprintln!("puma: {yes} valid, {no} invalid ({limits} outside the limits)");
    assert!(yes > 3000 && no > 3000 && limits > 1000);
}

/// A robot whose base geometry and whose rigidly attached links are checked once, when the
/// checker is built: a base in an obstacle, or two overlapping links in one frame listed as a
/// pair, make every configuration invalid, as the clearances say.
#[test]
fn fixed_geometry_is_checked_once() {
    let urdf = r#"<robot name="t">
  <link name="a"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="b"><collision><origin xyz="0 0 0.5"/><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="c"><collision><origin xyz="0 0 0.3"/><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="d"><collision><origin xyz="0 0 OFFSET"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 0 1"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="f" type="fixed"><parent link="c"/><child link="d"/></joint>
</robot>"#;
    let srdf = r#"<robot name="t"><disable_collisions link1="a" link2="b"/>
      <disable_collisions link1="b" link2="c"/><disable_collisions link1="b" link2="d"/></robot>"#;
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for (offset, obstacle_at_base, all_invalid) in [
        ("0.5", false, false),
        ("0.38", false, true),
        ("0.5", true, true),
    ] {
        let m = parse_urdf_with_srdf(
            &urdf.replace("OFFSET", offset),
            srdf,
            "t.srdf",
            None,
            None,
            &UrdfOptions::default(),
        )
        .unwrap();
        // Pairs (a, c), (a, d), (c, d); (c, d) is fixed in frame 2.
        assert_eq!(m.self_collision_pairs, [(0, 2), (0, 3), (2, 3)]);
        let c = if obstacle_at_base { 0.15 } else { 3.0 };
        let scene = Scene::new(vec![Obstacle::sphere(P3::new(c, 0.0, 0.0), 0.1).unwrap()]).unwrap();
        let checker = ValidityChecker::new(&m, &scene, DEFAULT_MARGIN).unwrap();
        let mut vd = ValidityData::new(&checker);
        let mut d = Data::new(&m);
        let mut valid = 0;
        for _ in 0..200 {
            let q = random_in_limits(&mut rng, &m);
            let v = checker.config_valid(&mut vd, &q);
            assert_eq!(v, reference(&m, &mut d, &scene, &q, DEFAULT_MARGIN));
            valid += usize::from(v);
        }
        assert_eq!(valid == 0, all_invalid, "offset {offset}");
    }
}

#[test]
fn bad_input() {
    let m = puma560();
    let scene = Scene::new(vec![Obstacle::sphere(P3::new(2.0, 0.0, 0.0), 0.1).unwrap()]).unwrap();
    for margin in [-1e-3, f64::NAN, f64::INFINITY] {
        assert!(ValidityChecker::new(&m, &scene, margin).is_err());
    }
    let mut bad = puma560();
    bad.segments[0].a = 99;
    assert!(ValidityChecker::new(&bad, &scene, DEFAULT_MARGIN).is_err());
    let checker = ValidityChecker::new(&m, &scene, DEFAULT_MARGIN).unwrap();
    let mut vd = ValidityData::new(&checker);
    let q = [0.1, -1.0, 0.5, 0.0, 0.3, 0.0];
    assert!(checker.config_valid(&mut vd, &q));
    assert!(!checker.config_valid(&mut vd, &q[..5]));
    let mut nan = q;
    nan[3] = f64::NAN;
    assert!(!checker.config_valid(&mut vd, &nan));
    assert!(!checker.config_clear_by(&mut vd, &q, f64::NAN));
    assert!(!checker.motion_valid(&mut vd, &q, &nan));
    assert!(!checker.motion_valid(&mut vd, &nan, &q));
    assert!(!checker.motion_valid(&mut vd, &q[..5], &q));
    assert!(checker.motion_valid(&mut vd, &q, &q));
    let mut out = q;
    out[0] = 3.0; // beyond ±160°
    assert!(!checker.motion_valid(&mut vd, &q, &out));
    assert!(!checker.motion_valid(&mut vd, &out, &q));
}

#[test]
fn checker_is_shared_by_threads() {
    fn sync_send<T: Sync + Send>() {}
    sync_send::<ValidityChecker>();
    sync_send::<ValidityData>();
    let m = puma560();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let scene = Scene::new((0..8).map(|_| random_primitive(&mut rng)).collect()).unwrap();
    let checker = ValidityChecker::new(&m, &scene, DEFAULT_MARGIN).unwrap();
    let qs: Vec<Vec<f64>> = (0..400).map(|_| random_in_limits(&mut rng, &m)).collect();
    let mut vd = ValidityData::new(&checker);
    let serial: Vec<bool> = qs
        .iter()
        .map(|q| checker.config_valid(&mut vd, q))
        .collect();
    let parallel: Vec<bool> = std::thread::scope(|s| {
        let handles: Vec<_> = qs
            .chunks(100)
            .map(|chunk| {
                let checker = &checker;
                s.spawn(move || {
                    let mut vd = ValidityData::new(checker);
                    chunk
                        .iter()
                        .map(|q| checker.config_valid(&mut vd, q))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    assert_eq!(serial, parallel);
}

/// Least clearance (obstacles and pairs) over `n + 1` samples of the motion.
fn sampled_clearance(
    m: &Model,
    d: &mut Data,
    scene: &Scene,
    qa: &[f64],
    qb: &[f64],
    n: usize,
) -> f64 {
    let mut q = vec![0.0; qa.len()];
    let mut least = f64::INFINITY;
    for k in 0..=n {
        let s = k as f64 / n as f64;
        for j in 0..q.len() {
            q[j] = qa[j] + s * (qb[j] - qa[j]);
        }
        kinematics::forward(m, d, &q).unwrap();
        least = least
            .min(clearance(m, d, scene).distance)
            .min(self_clearance(m, d).distance);
    }
    least
}

/// Counts of (accepted, rejected, rejected although motion_is_free accepts).
#[derive(Debug, Default)]
struct Tally {
    accepted: usize,
    rejected: usize,
    stricter: usize,
}

/// The contract on one motion: accepted ⇒ motion_is_free (default options) free, and no
/// sample within the margin; a sample within the margin ⇒ rejected.
#[allow(clippy::too_many_arguments)]
fn check_motion(
    m: &Model,
    d: &mut Data,
    scene: &Scene,
    bound: &MotionBound,
    checker: &ValidityChecker,
    vd: &mut ValidityData,
    qa: &[f64],
    qb: &[f64],
    samples: usize,
    tally: &mut Tally,
) {
    let ours = checker.motion_valid(vd, qa, qb);
    let theirs = motion_is_free(m, d, scene, bound, qa, qb, &MotionOptions::default()).unwrap();
    let sampled = sampled_clearance(m, d, scene, qa, qb, samples);
    if ours {
        assert!(
            theirs.free,
            "accepted, motion_is_free rejects: {theirs:?}, {qa:?} → {qb:?}"
        );
        assert!(
            sampled > checker.margin(),
            "accepted, sampled clearance {sampled}"
        );
        tally.accepted += 1;
    } else {
        tally.rejected += 1;
        tally.stricter += usize::from(theirs.free);
    }
    if sampled.is_nan() || sampled <= checker.margin() {
        assert!(!ours);
    }
}

#[test]
fn puma_motions_satisfy_the_contract() {
    let m = puma560();
    let bound = MotionBound::new(&m).unwrap();
    let mut d = Data::new(&m);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut tally = Tally::default();
    for case in 0..300 {
        let scene = Scene::new(
            (0..1 + case % 8)
                .map(|_| random_primitive(&mut rng))
                .collect(),
        )
        .unwrap();
        let margin = if case % 3 == 0 { 1e-5 } else { DEFAULT_MARGIN };
        let checker = ValidityChecker::new(&m, &scene, margin).unwrap();
        let mut vd = ValidityData::new(&checker);
        for _ in 0..4 {
            let qa = random_in_limits(&mut rng, &m);
            // Long motions and short ones (planner steps).
            let qb: Vec<f64> = if rng.random_bool(0.5) {
                random_in_limits(&mut rng, &m)
            } else {
                qa.iter()
                    .zip(&m.joints)
                    .map(|(v, j)| {
                        (v + rng.random_range(-0.3..0.3)).clamp(j.limits.min, j.limits.max)
                    })
                    .collect()
            };
            check_motion(
                &m, &mut d, &scene, &bound, &checker, &mut vd, &qa, &qb, 300, &mut tally,
            );
        }
    }
    eprintln!("puma motions: {tally:?}");
    assert!(tally.accepted > 150 && tally.rejected > 150, "{tally:?}");
}

/// A motion whose ends are clear but whose middle passes through a sphere is rejected; with
/// the sphere moved away it is accepted.
#[test]
fn colliding_motions_are_rejected() {
    let m = puma560();
    let deg = std::f64::consts::PI / 180.0;
    let qa = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0].map(|x| x * deg);
    let qb = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0].map(|x| x * deg);
    let mut d = Data::new(&m);
    let mid: Vec<f64> = (0..6).map(|k| 0.5 * (qa[k] + qb[k])).collect();
    kinematics::forward(&m, &mut d, &mid).unwrap();
    let g4 = d.points[m.point_index("g4").unwrap()];
    let scene = Scene::new(vec![Obstacle::sphere(g4, 0.03).unwrap()]).unwrap();
    let checker = ValidityChecker::new(&m, &scene, DEFAULT_MARGIN).unwrap();
    let mut vd = ValidityData::new(&checker);
    assert!(checker.config_valid(&mut vd, &qa) && checker.config_valid(&mut vd, &qb));
    assert!(!checker.motion_valid(&mut vd, &qa, &qb));
    assert!(!checker.motion_valid(&mut vd, &qb, &qa));
    let far = Scene::new(vec![Obstacle::sphere(P3::new(3.0, 3.0, 3.0), 0.2).unwrap()]).unwrap();
    let checker = ValidityChecker::new(&m, &far, DEFAULT_MARGIN).unwrap();
    let mut vd = ValidityData::new(&checker);
    assert!(checker.motion_valid(&mut vd, &qa, &qb));
    assert!(vd.evaluations < 200, "{}", vd.evaluations);
}

struct Panda {
    model: Model,
    problems: mbm::MbmFile,
}

fn panda() -> Option<Panda> {
    let Some(dir) = mbm::data_dir() else {
        eprintln!("skipped: no MotionBenchMaker data (set PUMAGA_MBM_DIR)");
        return None;
    };
    let r = dir.join("robots");
    let model = load_urdf_with_srdf(
        r.join("panda_spherized.urdf"),
        r.join("panda.srdf"),
        None,
        None,
        &UrdfOptions::default(),
    )
    .unwrap();
    let problems = mbm::load_mbm(dir.join("mbm_panda.json")).unwrap();
    Some(Panda { model, problems })
}

#[test]
fn panda_config_valid_equals_clearance() {
    let Some(p) = panda() else { return };
    let m = &p.model;
    let mut d = Data::new(m);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut yes, mut no) = (0, 0);
    let mut self_hits = 0;
    for (set, problems) in &p.problems.problems {
        for problem in problems.iter().step_by(10) {
            for cyl in [CylinderModel::Exact, CylinderModel::Capsule] {
                let scene = problem.scene(cyl).unwrap();
                let checker = ValidityChecker::new(m, &scene, DEFAULT_MARGIN).unwrap();
                let mut vd = ValidityData::new(&checker);
                let mut qs: Vec<Vec<f64>> = (0..60).map(|_| random_q(&mut rng, m)).collect();
                qs.push(problem.start.clone());
                qs.extend(problem.goals.iter().cloned());
                for q in &qs {
                    let expected = reference(m, &mut d, &scene, q, DEFAULT_MARGIN);
                    assert_eq!(
                        checker.config_valid(&mut vd, q),
                        expected,
                        "{set} {}",
                        problem.index
                    );
                    if expected {
                        yes += 1;
                    } else {
                        no += 1;
                        self_hits += usize::from(self_clearance(m, &d).distance <= DEFAULT_MARGIN);
                    }
                }
            }
        }
    }
    eprintln!("panda: {yes} valid, {no} invalid ({self_hits} in self-collision)");
    assert!(yes > 500 && no > 500 && self_hits > 50);
}

/// VAMP's start and goal configurations are valid for our model too (exact cylinders, which
/// lie inside VAMP's capsules), except where VAMP itself says not.
#[test]
fn panda_problem_ends_are_valid() {
    let Some(p) = panda() else { return };
    let m = &p.model;
    let mut bad = Vec::new();
    let mut least = f64::INFINITY;
    let mut d = Data::new(m);
    for (set, problems) in &p.problems.problems {
        for problem in problems {
            let scene = problem.scene(CylinderModel::Exact).unwrap();
            let checker = ValidityChecker::new(m, &scene, DEFAULT_MARGIN).unwrap();
            let mut vd = ValidityData::new(&checker);
            for q in std::iter::once(&problem.start).chain(&problem.goals) {
                kinematics::forward(m, &mut d, q).unwrap();
                least = least.min(clearance(m, &d, &scene).distance);
                if !checker.config_valid(&mut vd, q) && problem.vamp_valid != Some(false) {
                    bad.push(format!("{set} {}", problem.index));
                }
            }
        }
    }
    eprintln!("panda problem ends: least obstacle clearance {least} m; invalid: {bad:?}");
    assert!(bad.is_empty(), "{bad:?}");
}

#[test]
fn panda_motions_satisfy_the_contract() {
    let Some(p) = panda() else { return };
    let tally = mbm_motions_tally(&p.model, &p.problems, 6);
    eprintln!("panda motions: {tally:?}");
    assert!(tally.accepted > 30 && tally.rejected > 30, "{tally:?}");
}

/// The contract on the spherized UR5 (with VAMP's self-collision pairs, many of them between
/// links that stay close) in MotionBenchMaker scenes.
#[test]
fn ur5_motions_satisfy_the_contract() {
    let Some((_, ur5, problems)) = ur5() else {
        return;
    };
    let tally = mbm_motions_tally(&ur5, &problems, 7);
    eprintln!("ur5 motions: {tally:?}");
    assert!(tally.accepted > 30 && tally.rejected > 30, "{tally:?}");
}

/// The contract on self-collision alone: the spherized Panda and UR5 without obstacles, on
/// long motions (many pass close to a self-collision) and short ones.
#[test]
fn self_collision_motions_satisfy_the_contract() {
    let (Some(p), Some((_, ur5, _))) = (panda(), ur5()) else {
        return;
    };
    let scene = Scene::new(Vec::new()).unwrap();
    for (name, m) in [("panda", &p.model), ("ur5", &ur5)] {
        let bound = MotionBound::new(m).unwrap();
        let mut d = Data::new(m);
        let checker = ValidityChecker::new(m, &scene, DEFAULT_MARGIN).unwrap();
        let mut vd = ValidityData::new(&checker);
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let mut tally = Tally::default();
        for k in 0..400 {
            let qa = loop {
                let q = random_in_limits(&mut rng, m);
                if checker.config_valid(&mut vd, &q) {
                    break q;
                }
            };
            let step = [0.3, 1.0, 3.0, 10.0][k % 4];
            let qb: Vec<f64> = qa
                .iter()
                .zip(&m.joints)
                .map(|(v, j)| (v + rng.random_range(-step..step)).clamp(j.limits.min, j.limits.max))
                .collect();
            check_motion(
                m, &mut d, &scene, &bound, &checker, &mut vd, &qa, &qb, 300, &mut tally,
            );
        }
        eprintln!("{name} self-collision motions: {tally:?}");
        assert!(
            tally.accepted > 50 && tally.rejected > 50,
            "{name}: {tally:?}"
        );
    }
}

/// [`check_motion`] on motions in four MotionBenchMaker sets: from the start or a random
/// valid configuration, by a planner-sized step or to anywhere.
fn mbm_motions_tally(m: &Model, problems: &mbm::MbmFile, seed: u64) -> Tally {
    let bound = MotionBound::new(m).unwrap();
    let mut d = Data::new(m);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut tally = Tally::default();
    for set in ["table_pick", "bookshelf_small", "cage", "box"] {
        for problem in problems.problems[set].iter().step_by(20) {
            let scene = problem.scene(CylinderModel::Exact).unwrap();
            let checker = ValidityChecker::new(m, &scene, DEFAULT_MARGIN).unwrap();
            let mut vd = ValidityData::new(&checker);
            for k in 0..12 {
                let qa = if k % 3 == 0 {
                    problem.start.clone()
                } else {
                    loop {
                        let q = random_in_limits(&mut rng, m);
                        if checker.config_valid(&mut vd, &q) {
                            break q;
                        }
                    }
                };
                let step = [0.2, 0.6, 1.5][k % 3];
                let qb: Vec<f64> = if k % 4 == 3 {
                    random_in_limits(&mut rng, m)
                } else {
                    qa.iter()
                        .zip(&m.joints)
                        .map(|(v, j)| {
                            (v + rng.random_range(-step..step)).clamp(j.limits.min, j.limits.max)
                        })
                        .collect()
                };
                check_motion(
                    m, &mut d, &scene, &bound, &checker, &mut vd, &qa, &qb, 100, &mut tally,
                );
            }
        }
    }
    tally
}

/// VAMP's spherized UR5 with the SRDF's self-collision pairs, and with those of them VAMP
/// checks (`selfpairs_ur5.json`): the SRDF was written for the arm without the force-torque
/// sensor and leaves `fts_robotside` paired with the links around it, `wrist_2_link`
/// included, which it always overlaps.
fn ur5() -> Option<(Model, Model, mbm::MbmFile)> {
    let dir = mbm::data_dir()?;
    let r = dir.join("robots");
    let model = load_urdf_with_srdf(
        r.join("ur5_spherized.urdf"),
        r.join("ur5.srdf"),
        None,
        None,
        &UrdfOptions::default(),
    )
    .unwrap();
    let text = std::fs::read_to_string(r.join("selfpairs_ur5.json")).unwrap();
    let vamp: Vec<(String, String)> = serde_json::from_str(&text).unwrap();
    let mut vamp_pairs = model.clone();
    vamp_pairs.self_collision_pairs.retain(|&(i, j)| {
        let (a, b) = (&model.segment_links[i], &model.segment_links[j]);
        vamp.iter()
            .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
    });
    let problems = mbm::load_mbm(dir.join("mbm_ur5.json")).unwrap();
    Some((model, vamp_pairs, problems))
}

/// Signed distance from `x` to an MBM obstacle, from the file's numbers (independent of
/// pumaga's geometry).
fn mbm_distance(o: &mbm::MbmObstacle, x: &P3) -> f64 {
    use pumaga_core::nalgebra::{Quaternion, UnitQuaternion};
    let (pos, q) = match o {
        mbm::MbmObstacle::Box {
            position,
            quat_xyzw,
            ..
        }
        | mbm::MbmObstacle::Cylinder {
            position,
            quat_xyzw,
            ..
        } => (position, quat_xyzw),
    };
    let rot = UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]));
    let p = rot.inverse() * (x - P3::from(*pos));
    let outside_inside = |qs: &[f64]| {
        let out: f64 = qs.iter().map(|v| v.max(0.0).powi(2)).sum::<f64>().sqrt();
        out + qs
            .iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max)
            .min(0.0)
    };
    match o {
        mbm::MbmObstacle::Box {
            half_extents: h, ..
        } => outside_inside(&[p.x.abs() - h[0], p.y.abs() - h[1], p.z.abs() - h[2]]),
        mbm::MbmObstacle::Cylinder { radius, length, .. } => {
            outside_inside(&[p.x.hypot(p.y) - radius, p.z.abs() - 0.5 * length])
        }
    }
}

/// Brute force for a robot of spheres: every sphere against every obstacle, every listed
/// pair, from the world sphere centres (None when some value lies within 1e-9 of `margin`).
fn brute_valid(
    m: &Model,
    d: &mut Data,
    obstacles: &[mbm::MbmObstacle],
    q: &[f64],
    margin: f64,
) -> Option<bool> {
    kinematics::forward(m, d, q).unwrap();
    let mut least = f64::INFINITY;
    for s in &m.segments {
        assert_eq!(d.points[s.a], d.points[s.b], "a robot of spheres");
        for o in obstacles {
            least = least.min(mbm_distance(o, &d.points[s.a]) - s.radius);
        }
    }
    for &(i, j) in &m.self_collision_pairs {
        let (a, b) = (&m.segments[i], &m.segments[j]);
        least = least.min((d.points[a.a] - d.points[b.a]).norm() - a.radius - b.radius);
    }
    if (least - margin).abs() < 1e-9 {
        return None;
    }
    Some(m.within_limits(q) && least > margin)
}

/// `config_valid` against the brute force above, on the spherized Panda and UR5 in every
/// MBM problem set, exact cylinders.
#[test]
fn config_valid_equals_brute_force() {
    let Some(p) = panda() else { return };
    let Some((_, ur5, ur5_problems)) = ur5() else {
        return;
    };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (m, file) in [(&p.model, &p.problems), (&ur5, &ur5_problems)] {
        let mut d = Data::new(m);
        let (mut yes, mut no) = (0, 0);
        for problems in file.problems.values() {
            for problem in problems.iter().step_by(7) {
                let scene = problem.scene(CylinderModel::Exact).unwrap();
                for margin in [DEFAULT_MARGIN, 0.01] {
                    let checker = ValidityChecker::new(m, &scene, margin).unwrap();
                    let mut vd = ValidityData::new(&checker);
                    for _ in 0..40 {
                        let q = random_q(&mut rng, m);
                        let Some(expected) = brute_valid(m, &mut d, &problem.obstacles, &q, margin)
                        else {
                            continue;
                        };
                        assert_eq!(checker.config_valid(&mut vd, &q), expected, "{q:?}");
                        if expected {
                            yes += 1;
                        } else {
                            no += 1;
                        }
                    }
                }
            }
        }
        eprintln!("{}: {yes} valid, {no} invalid", file.robot);
        assert!(yes > 300 && no > 300);
    }
}

/// Pairs the SRDF disables are not checked: the spherized Panda with every pair of
/// different links is in self-collision everywhere (adjacent links overlap), with the SRDF's
/// pairs it is valid somewhere; and a two-link robot whose links overlap is valid exactly
/// when the SRDF disables that pair.
#[test]
fn srdf_disabled_pairs_are_honoured() {
    let urdf = r#"<robot name="t">
  <link name="a"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="b"><collision><origin xyz="0 0 0.15"/><geometry><sphere radius="0.1"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;
    let scene = Scene::new(vec![]).unwrap();
    for (srdf, valid) in [
        (
            r#"<robot name="t"><disable_collisions link1="a" link2="b"/></robot>"#,
            true,
        ),
        (r#"<robot name="t"></robot>"#, false),
    ] {
        let m = parse_urdf_with_srdf(urdf, srdf, "t.srdf", None, None, &UrdfOptions::default())
            .unwrap();
        let checker = ValidityChecker::new(&m, &scene, DEFAULT_MARGIN).unwrap();
        let mut vd = ValidityData::new(&checker);
        for q in [-0.5, 0.0, 0.7] {
            assert_eq!(checker.config_valid(&mut vd, &[q]), valid, "{srdf}");
            assert_eq!(checker.motion_valid(&mut vd, &[q], &[0.9]), valid, "{srdf}");
        }
    }
    let Some(p) = panda() else { return };
    let m = &p.model;
    let mut all = m.clone();
    all.self_collision_pairs = (0..m.segments.len())
        .flat_map(|i| (i + 1..m.segments.len()).map(move |j| (i, j)))
        .filter(|&(i, j)| m.segment_links[i] != m.segment_links[j])
        .collect();
    assert!(all.self_collision_pairs.len() > m.self_collision_pairs.len());
    let ours = ValidityChecker::new(m, &scene, DEFAULT_MARGIN).unwrap();
    let everything = ValidityChecker::new(&all, &scene, DEFAULT_MARGIN).unwrap();
    let (mut vd, mut vd_all) = (ValidityData::new(&ours), ValidityData::new(&everything));
    let mut d = Data::new(m);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut valid = 0;
    for _ in 0..300 {
        let q = random_in_limits(&mut rng, m);
        let v = ours.config_valid(&mut vd, &q);
        assert_eq!(v, reference(m, &mut d, &scene, &q, DEFAULT_MARGIN));
        assert!(!everything.config_valid(&mut vd_all, &q));
        valid += usize::from(v);
    }
    eprintln!("panda in free space: {valid} of 300 valid with the SRDF's pairs");
    assert!(valid > 100);
}

/// The MBM files: 7 sets of 100 problems each for both robots, VAMP's own validity flags
/// (Panda 699 of 700 valid, UR5 689), and the starts and goals of VAMP-valid problems under
/// our checker (exact cylinders; reported, and required in the great majority).
#[test]
fn mbm_files_and_problem_ends() {
    let Some(p) = panda() else { return };
    let Some((ur5_srdf, ur5, ur5_problems)) = ur5() else {
        return;
    };
    for (m, file, vamp_count, required) in [
        (&p.model, &p.problems, 699, 1.0),
        (&ur5, &ur5_problems, 689, 0.9),
        (&ur5_srdf, &ur5_problems, 689, 0.0),
    ] {
        assert_eq!(file.problems.len(), 7);
        assert!(file.problems.values().all(|v| v.len() == 100));
        assert_eq!(file.joints.len(), m.dof());
        let flagged = file
            .problems
            .values()
            .flatten()
            .filter(|p| p.vamp_valid == Some(true))
            .count();
        assert_eq!(flagged, vamp_count, "{}", file.robot);
        let mut d = Data::new(m);
        let (mut ends, mut valid, mut invalid) = (0, 0, Vec::new());
        for (set, problems) in &file.problems {
            for problem in problems.iter().filter(|p| p.vamp_valid == Some(true)) {
                let scene = problem.scene(CylinderModel::Exact).unwrap();
                let checker = ValidityChecker::new(m, &scene, DEFAULT_MARGIN).unwrap();
                let mut vd = ValidityData::new(&checker);
                for (k, q) in std::iter::once(&problem.start)
                    .chain(&problem.goals)
                    .enumerate()
                {
                    ends += 1;
                    if checker.config_valid(&mut vd, q) {
                        valid += 1;
                    } else {
                        kinematics::forward(m, &mut d, q).unwrap();
                        let c = clearance(m, &d, &scene);
                        let s = self_clearance(m, &d);
                        invalid.push(format!(
                            "{set} {} {}: obstacle {:.4} m ({} vs {}), self {:.4} m ({} vs {}), \
                             within limits {}",
                            problem.index,
                            if k == 0 { "start" } else { "goal" },
                            c.distance,
                            m.segment_links[c.segment],
                            problem.obstacles[c.obstacle].name(),
                            s.distance,
                            m.segment_links[s.segment],
                            m.segment_links[s.obstacle],
                            m.within_limits(q)
                        ));
                    }
                }
            }
        }
        let mut flagged_invalid = Vec::new();
        for problem in file.problems.values().flatten() {
            if problem.vamp_valid == Some(false) {
                let scene = problem.scene(CylinderModel::Exact).unwrap();
                let checker = ValidityChecker::new(m, &scene, DEFAULT_MARGIN).unwrap();
                let mut vd = ValidityData::new(&checker);
                flagged_invalid.push((
                    problem.index,
                    checker.config_valid(&mut vd, &problem.start),
                    problem
                        .goals
                        .iter()
                        .all(|q| checker.config_valid(&mut vd, q)),
                ));
            }
        }
        eprintln!(
            "{}: problems VAMP flags invalid, (index, start valid, goals valid) for us: \
             {flagged_invalid:?}",
            file.robot
        );
        eprintln!(
            "{} ({} pairs): {valid} of {ends} starts and goals of VAMP-valid problems valid; \
             invalid: {:#?}",
            file.robot,
            m.self_collision_pairs.len(),
            &invalid[..invalid.len().min(12)]
        );
        assert!(valid as f64 >= required * ends as f64, "{}", file.robot);
    }
}
