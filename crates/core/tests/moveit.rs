//! Robots as MoveIt users have them: VAMP's spherized Panda and UR5 (MotionBenchMaker data,
//! read in place, skipped when absent), SRDF self-collision pairs against VAMP's own pair
//! lists, the default pairs of a URDF without SRDF, and link names through robot files.

use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use pumaga_core::robot_file::{parse_robot_toml, to_robot_toml};
use pumaga_core::srdf::parse_srdf;
use pumaga_core::urdf::{
    default_self_collision_pairs, load_urdf, load_urdf_with_srdf, parse_urdf_with_srdf, UrdfOptions,
};
use pumaga_core::{Error, Model};
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

/// The MotionBenchMaker data directory ([`pumaga_core::mbm::data_dir`]); `None` (and a
/// message) when it is absent.
fn mbm_dir() -> Option<PathBuf> {
    let dir = pumaga_core::mbm::data_dir().filter(|d| d.join("robots").is_dir());
    if dir.is_none() {
        eprintln!("skipped: no MotionBenchMaker data (set PUMAGA_MBM_DIR)");
    }
    dir
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// World position at q = 0 of the sphere `<link>_c<k>` and its radius.
fn sphere_at_zero(m: &Model, link: &str, k: usize) -> (Point3<f64>, f64) {
    let mut d = Data::new(m);
    kinematics::forward(m, &mut d, &vec![0.0; m.dof()]).unwrap();
    let a = m.point_index(&format!("{link}_c{k}_a")).unwrap();
    let b = m.point_index(&format!("{link}_c{k}_b")).unwrap();
    let s = m.segments.iter().find(|s| s.a == a && s.b == b).unwrap();
    assert_eq!(d.points[a], d.points[b]);
    (d.points[a], s.radius)
}

fn link_pairs(m: &Model) -> BTreeSet<(String, String)> {
    m.self_collision_pairs
        .iter()
        .map(|&(i, j)| {
            let (a, b) = (m.segment_links[i].clone(), m.segment_links[j].clone());
            if a <= b {
                (a, b)
            } else {
                (b, a)
            }
        })
        .collect()
}

fn vamp_pairs(path: &Path) -> BTreeSet<(String, String)> {
    let v: Vec<(String, String)> =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v.into_iter()
        .map(|(a, b)| if a <= b { (a, b) } else { (b, a) })
        .collect()
}

fn check_spheres_only(m: &Model, count: usize) {
    assert_eq!(m.segments.len(), count);
    assert_eq!(m.segment_links.len(), count);
    for s in &m.segments {
        assert_eq!(m.points[s.a].local, m.points[s.b].local);
        assert_eq!(m.points[s.a].frame, m.points[s.b].frame);
    }
}

#[test]
fn spherized_panda() {
    let Some(dir) = mbm_dir() else { return };
    let m = load_urdf(
        dir.join("robots/panda_spherized.urdf"),
        None,
        None,
        &UrdfOptions::default(),
    )
    .unwrap();
    // Tip: panda_link7, the last moving joint's child; link8, hand, fingers and grasp target
    // are fixed below it and folded into frame 7.
    assert_eq!(m.dof(), 7);
    check_spheres_only(&m, 59);
    let last = &m.points[*m.significant_points.last().unwrap()];
    assert_eq!((last.name.as_str(), last.frame), ("panda_link7", 7));
    let per_link = |l: &str| m.segment_links.iter().filter(|x| *x == l).count();
    for (l, n) in [
        ("panda_link0", 1),
        ("panda_link1", 4),
        ("panda_link5", 12),
        ("panda_hand", 18),
        ("panda_leftfinger", 2),
        ("panda_rightfinger", 2),
    ] {
        assert_eq!(per_link(l), n, "{l}");
    }
    // Sphere centres at q = 0 from the URDF's origins composed here (its literals for π/2
    // and π/4).
    #[allow(clippy::approx_constant)]
    let (half_pi, quarter_pi) = (1.57079632679, 0.785398163397);
    let t01 = xyz_rpy([0.0, 0.0, 0.333], [0.0; 3]);
    let t12 = xyz_rpy([0.0; 3], [-half_pi, 0.0, 0.0]);
    let t23 = xyz_rpy([0.0, -0.316, 0.0], [half_pi, 0.0, 0.0]);
    let t34 = xyz_rpy([0.0825, 0.0, 0.0], [half_pi, 0.0, 0.0]);
    let t45 = xyz_rpy([-0.0825, 0.384, 0.0], [-half_pi, 0.0, 0.0]);
    let t56 = xyz_rpy([0.0; 3], [half_pi, 0.0, 0.0]);
    let t67 = xyz_rpy([0.088, 0.0, 0.0], [half_pi, 0.0, 0.0]);
    let t78 = xyz_rpy([0.0, 0.0, 0.107], [0.0; 3]);
    let t8h = xyz_rpy([0.0; 3], [0.0, 0.0, -quarter_pi]);
    let thl = xyz_rpy([0.0, 0.065, 0.0584], [0.0; 3]);
    let thr = xyz_rpy([0.0, -0.065, 0.0584], [0.0; 3]);
    let t5 = t01 * t12 * t23 * t34 * t45;
    let th = t5 * t56 * t67 * t78 * t8h;
    for (link, k, frame, local, radius) in [
        (
            "panda_link0",
            0,
            Isometry3::identity(),
            [0.0, 0.0, 0.05],
            0.08,
        ),
        ("panda_link1", 3, t01, [0.0, 0.0, -0.17], 0.06),
        ("panda_link5", 2, t5, [0.0, 0.0, -0.22], 0.06),
        ("panda_link5", 11, t5, [-0.01, 0.095, -0.05], 0.025),
        ("panda_hand", 0, th, [0.0, -0.075, 0.01], 0.028),
        ("panda_hand", 17, th, [0.0, 0.075, 0.05], 0.024),
        ("panda_leftfinger", 1, th * thl, [0.0, 0.008, 0.044], 0.012),
        (
            "panda_rightfinger",
            0,
            th * thr,
            [0.0, -0.015, 0.022],
            0.012,
        ),
    ] {
        let (p, r) = sphere_at_zero(&m, link, k);
        let expected = frame * Point3::new(local[0], local[1], local[2]);
        assert!(
            (p - expected).norm() < 1e-12,
            "{link} {k}: {p} vs {expected}"
        );
        assert_eq!(r, radius, "{link} {k}");
    }
}

#[test]
fn spherized_ur5() {
    let Some(dir) = mbm_dir() else { return };
    let m = load_urdf(
        dir.join("robots/ur5_spherized.urdf"),
        None,
        None,
        &UrdfOptions::default(),
    )
    .unwrap();
    assert_eq!(m.dof(), 6);
    check_spheres_only(&m, 40);
    let last = &m.points[*m.significant_points.last().unwrap()];
    assert_eq!((last.name.as_str(), last.frame), ("wrist_3_link", 6));
    // World = offset_link: base_link at z = 0.9144 with yaw 1.57 (the URDF's value).
    let base = xyz_rpy([0.0, 0.0, 0.9144], [0.0, 0.0, 1.57]);
    let (p, r) = sphere_at_zero(&m, "base_link", 0);
    assert!((p - base * Point3::origin()).norm() < 1e-12);
    assert_eq!(r, 0.08);
    // Shoulder, upper arm, forearm: composed from the joint origins.
    let t01 = xyz_rpy([0.0, 0.0, 0.089159], [0.0; 3]);
    let t12 = xyz_rpy([0.0, 0.13585, 0.0], [0.0, 1.570796325, 0.0]);
    let t23 = xyz_rpy([0.0, -0.1197, 0.425], [0.0; 3]);
    let (p, _) = sphere_at_zero(&m, "upper_arm_link", 3);
    let expected = base * t01 * t12 * Point3::new(0.0, 0.0, 0.42);
    assert!((p - expected).norm() < 1e-12, "{p} vs {expected}");
    let (p, _) = sphere_at_zero(&m, "forearm_link", 8);
    let expected = base * t01 * t12 * t23 * Point3::new(0.0, 0.0, 0.38000000000000006);
    assert!((p - expected).norm() < 1e-12, "{p} vs {expected}");
    // The gripper is folded into wrist_3_link but keeps its link names.
    assert!(m
        .segment_links
        .iter()
        .any(|l| l == "robotiq_85_left_finger_tip_link"));
}

/// SRDF pairs of the spherized Panda, compared with VAMP's list of link pairs.
#[test]
fn panda_srdf_pairs_match_vamp() {
    let Some(dir) = mbm_dir() else { return };
    let r = dir.join("robots");
    let m = load_urdf_with_srdf(
        r.join("panda_spherized.urdf"),
        r.join("panda.srdf"),
        None,
        None,
        &UrdfOptions::default(),
    )
    .unwrap();
    let ours = link_pairs(&m);
    let vamp = vamp_pairs(&r.join("selfpairs_panda.json"));
    let only_ours: Vec<_> = ours.difference(&vamp).collect();
    let only_vamp: Vec<_> = vamp.difference(&ours).collect();
    eprintln!(
        "panda: {} link pairs ({} segment pairs); only ours {only_ours:?}; only VAMP {only_vamp:?}",
        ours.len(),
        m.self_collision_pairs.len()
    );
    assert_eq!(ours, vamp);
    // Every segment pair of every listed link pair is there, in increasing order.
    let expected: usize = vamp
        .iter()
        .map(|(a, b)| {
            let n = |l: &String| m.segment_links.iter().filter(|x| *x == l).count();
            n(a) * n(b)
        })
        .sum();
    assert_eq!(m.self_collision_pairs.len(), expected);
    assert!(m.self_collision_pairs.windows(2).all(|w| w[0] < w[1]));
    assert!(m.self_collision_pairs.iter().all(|&(i, j)| i < j));
}

/// SRDF pairs of the spherized UR5 against VAMP's list (reported; VAMP's list was made for its
/// own UR5 model).
#[test]
fn ur5_srdf_pairs_against_vamp() {
    let Some(dir) = mbm_dir() else { return };
    let r = dir.join("robots");
    let m = load_urdf_with_srdf(
        r.join("ur5_spherized.urdf"),
        r.join("ur5.srdf"),
        None,
        None,
        &UrdfOptions::default(),
    )
    .unwrap();
    let ours = link_pairs(&m);
    let vamp = vamp_pairs(&r.join("selfpairs_ur5.json"));
    let only_ours: Vec<_> = ours.difference(&vamp).collect();
    let only_vamp: Vec<_> = vamp.difference(&ours).collect();
    eprintln!(
        "ur5: {} link pairs ({} segment pairs), VAMP {}; only ours {only_ours:?}; only VAMP {only_vamp:?}",
        ours.len(),
        m.self_collision_pairs.len(),
        vamp.len()
    );
    // VAMP's pairs all name links with spheres; ours never pair a link with itself.
    assert!(ours.iter().all(|(a, b)| a != b));
}

/// The benchmark robots as `mbm::robot_model` builds them: the UR5 checks exactly VAMP's
/// link pairs (those between links that have spheres), the Panda its SRDF's; an unknown robot
/// and a problem without a goal are errors that say so.
#[test]
fn mbm_robot_models() {
    use pumaga_core::mbm::{parse_mbm, robot_model};
    let Some(dir) = mbm_dir() else { return };
    let ur5 = robot_model(&dir, "ur5").unwrap();
    let vamp = vamp_pairs(&dir.join("robots/selfpairs_ur5.json"));
    let ours = link_pairs(&ur5);
    assert!(!ours.is_empty());
    assert!(ours.is_subset(&vamp), "{:?}", ours.difference(&vamp));
    let panda = robot_model(&dir, "panda").unwrap();
    let srdf = load_urdf_with_srdf(
        dir.join("robots/panda_spherized.urdf"),
        dir.join("robots/panda.srdf"),
        None,
        None,
        &UrdfOptions::default(),
    )
    .unwrap();
    assert_eq!(panda.self_collision_pairs, srdf.self_collision_pairs);
    let e = robot_model(&dir, "kuka").unwrap_err().to_string();
    assert!(
        e.contains("robot") && e.contains("kuka") && e.contains("panda, ur5"),
        "{e}"
    );
    let text = r#"{"format": "mbm-json/1", "robot": "panda", "joints": [], "problems": {"box": [
        {"index": 3, "start": [0, 0, 0, 0, 0, 0, 0], "goals": [], "obstacles": []}]}}"#;
    let e = parse_mbm(text, "x.json").unwrap_err().to_string();
    assert!(
        e.contains("x.json") && e.contains("problems.box[3].goals"),
        "{e}"
    );
}

const TWO_LINKS: &str = r#"<robot name="two">
  <link name="a"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="b"><collision><origin xyz="0 0 0.5"/><geometry><sphere radius="0.1"/></geometry></collision>
    <collision><origin xyz="0 0 0.8"/><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="c"><collision><origin xyz="0 0 0.3"/><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="d"><collision><origin xyz="0.2 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 0 1"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="f" type="fixed"><parent link="c"/><child link="d"/></joint>
</robot>"#;

#[test]
fn srdf_pairs_by_link_name() {
    let srdf = r#"<?xml version="1.0"?>
<robot name="two">
  <group name="arm"><chain base_link="a" tip_link="c"/></group>
  <disable_collisions link1="a" link2="b" reason="Adjacent"/>
  <disable_collisions link1="c" link2="b" reason="Adjacent"/>
</robot>"#;
    let m = parse_urdf_with_srdf(
        TWO_LINKS,
        srdf,
        "two.srdf",
        None,
        None,
        &UrdfOptions::default(),
    )
    .unwrap();
    // Segments: a (0), b (1, 2), c (3), d (4; folded into c's frame, keeps its name).
    assert_eq!(m.segment_links, ["a", "b", "b", "c", "d"]);
    // All pairs of different links minus (a, b) and (b, c): (a, c), (a, d), (b, d) ×2, (c, d).
    assert_eq!(
        m.self_collision_pairs,
        [(0, 3), (0, 4), (1, 4), (2, 4), (3, 4)]
    );
    let parsed = parse_srdf(srdf, "two.srdf").unwrap();
    assert_eq!(parsed.robot_name.as_deref(), Some("two"));
    assert_eq!(parsed.disabled.len(), 2);
    assert_eq!(parsed.disabled[1].line, 5);
    assert_eq!(parsed.disabled[1].reason.as_deref(), Some("Adjacent"));
}

#[test]
fn srdf_errors_name_file_element_and_link() {
    let err = |srdf: &str| {
        parse_urdf_with_srdf(
            TWO_LINKS,
            srdf,
            "my.srdf",
            None,
            None,
            &UrdfOptions::default(),
        )
        .unwrap_err()
    };
    let e = err(r#"<robot name="two">
  <disable_collisions link1="a" link2="b"/>
  <disable_collisions link1="a" link2="nope" reason="Never"/>
</robot>"#);
    match &e {
        Error::Parse { file, message } => {
            assert_eq!(file, "my.srdf");
            for s in ["<disable_collisions>", "line 3", "link2", "`nope`"] {
                assert!(message.contains(s), "{message}");
            }
        }
        other => panic!("{other}"),
    }
    let e = err(r#"<robot><disable_collisions link1="a"/></robot>"#).to_string();
    assert!(
        e.contains("my.srdf") && e.contains("`link2` is missing"),
        "{e}"
    );
    let e = err(r#"<robot><disable_collisions link1="a" link2="b"></robot>"#).to_string();
    assert!(e.contains("my.srdf") && e.contains("malformed XML"), "{e}");
    let e = err(r#"<launch/>"#).to_string();
    assert!(e.contains("my.srdf") && e.contains("<launch>"), "{e}");
    let e = err("").to_string();
    assert!(e.contains("no <robot> element"), "{e}");
    // Files: the path is named.
    let e = load_urdf_with_srdf(
        data("ur5_primitives.urdf"),
        data("no_such.srdf"),
        None,
        Some("tool0"),
        &UrdfOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("no_such.srdf"), "{e}");
    // A model that does not name its links cannot take an SRDF.
    let puma = pumaga_core::robots::puma560();
    let s = parse_srdf("<robot/>", "x.srdf").unwrap();
    assert!(s.self_collision_pairs(&puma, &[], "x.srdf").is_err());
}

/// Without an SRDF: the default pairs of the UR5 (primitives) are those of bodies neither
/// equal nor adjacent whose capsules do not overlap at the zero configuration.
#[test]
fn ur5_default_pairs() {
    let plain = load_urdf(
        data("ur5_primitives.urdf"),
        None,
        Some("tool0"),
        &UrdfOptions::default(),
    )
    .unwrap();
    assert!(plain.self_collision_pairs.is_empty(), "opt-in");
    let m = load_urdf(
        data("ur5_primitives.urdf"),
        None,
        Some("tool0"),
        &UrdfOptions {
            default_self_collision: true,
            ..UrdfOptions::default()
        },
    )
    .unwrap();
    assert_eq!(m.self_collision_pairs, default_self_collision_pairs(&plain));
    let body = |i: usize| m.points[m.segments[i].a].frame;
    let links: HashMap<usize, &str> = (0..m.segments.len())
        .map(|i| (i, m.segment_links[i].as_str()))
        .collect();
    let mut by_link = BTreeSet::new();
    for &(i, j) in &m.self_collision_pairs {
        assert!(body(i).abs_diff(body(j)) >= 2, "{i} {j}");
        by_link.insert((links[&i], links[&j]));
    }
    // Bodies: 0 base_link, 1 shoulder, 2 upper arm, 3 forearm, 4 wrist 1, 5 wrist 2,
    // 6 wrist 3 with ee_link. Of the 15 non-adjacent body pairs only forearm–wrist 2 is left
    // out: their cylinders overlap at zero.
    let bodies: BTreeSet<(usize, usize)> = m
        .self_collision_pairs
        .iter()
        .map(|&(i, j)| (body(i).min(body(j)), body(i).max(body(j))))
        .collect();
    let expected: BTreeSet<(usize, usize)> = (0..7)
        .flat_map(|f| (f + 2..7).map(move |g| (f, g)))
        .filter(|&p| p != (3, 5))
        .collect();
    assert_eq!(bodies, expected);
    let mut d = Data::new(&m);
    kinematics::forward(&m, &mut d, &[0.0; 6]).unwrap();
    let dist = |i: usize, j: usize| {
        let (s1, s2) = (&m.segments[i], &m.segments[j]);
        let (_, _, p1, p2) = pumaga_core::geometry::closest_segment_segment(
            &d.points[s1.a],
            &d.points[s1.b],
            &d.points[s2.a],
            &d.points[s2.b],
        );
        (p1 - p2).norm() - s1.radius - s2.radius
    };
    let n = m.segments.len();
    for i in 0..n {
        for j in i + 1..n {
            let listed = m.self_collision_pairs.contains(&(i, j));
            if body(i).abs_diff(body(j)) < 2 {
                assert!(!listed);
            } else if !listed {
                // Left out only because the two bodies overlap somewhere at zero.
                let overlapping = (0..n).any(|a| {
                    (0..n).any(|b| body(a) == body(i) && body(b) == body(j) && dist(a, b) <= 0.0)
                });
                assert!(overlapping, "{} {} left out", links[&i], links[&j]);
            } else {
                assert!(dist(i, j) > 0.0);
            }
        }
    }
    assert_eq!(by_link.len(), 19, "{by_link:?}");
}

#[test]
fn segment_links_through_robot_files() {
    let m = load_urdf(
        data("ur5_primitives.urdf"),
        None,
        Some("tool0"),
        &UrdfOptions::default(),
    )
    .unwrap();
    let text = to_robot_toml(&m).unwrap();
    assert!(text.contains("link = \"wrist_3_link\""));
    let back = parse_robot_toml(&text, "ur5.toml").unwrap();
    assert_eq!(back.segment_links, m.segment_links);
    // Naming some links but not all is an error naming the segment.
    let partial = text.replacen("link = \"base_link\"\n", "", 1);
    let e = parse_robot_toml(&partial, "ur5.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ur5.toml") && e.contains("segments[0].link"),
        "{e}"
    );
    // The Puma names none, and its file round trip is unchanged.
    let puma = pumaga_core::robots::puma560();
    assert!(puma.segment_links.is_empty());
    assert!(!to_robot_toml(&puma).unwrap().contains("link ="));
    // Model::validate keeps the names consistent.
    let mut bad = m.clone();
    bad.segment_links.pop();
    assert!(matches!(bad.validate(), Err(Error::WrongLength { .. })));
    let mut bad = m.clone();
    bad.segment_links[2] = String::new();
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("segment_links[2]"));
}
