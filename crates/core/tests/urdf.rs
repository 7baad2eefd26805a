//! URDF import against an independent implementation: every URDF link frame is computed
//! here by composing the URDF's own `<origin>` and `<axis>` transforms with nalgebra
//! quaternions (no code shared with `pumaga_core::urdf`), and compared with
//! `kinematics::forward` on the imported model: tool pose, link origins, collision
//! capsules (which must contain their primitives) and whole-robot mass properties.

use proptest::prelude::*;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::{
    Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3,
};
use pumaga_core::urdf::{load_urdf, parse_urdf, UrdfOptions};
use pumaga_core::{JointKind, Model};
use std::collections::HashMap;
use std::f64::consts::{FRAC_PI_2, PI};
use std::path::PathBuf;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn read(name: &str) -> urdf_rs::Robot {
    urdf_rs::read_file(data(name)).unwrap()
}

fn iso(p: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

/// World frames of every URDF link for joint values `q` (by joint name; absent = 0),
/// roots at the identity.
fn urdf_frames(
    robot: &urdf_rs::Robot,
    q: &HashMap<String, f64>,
) -> HashMap<String, Isometry3<f64>> {
    let mut frames = HashMap::new();
    for l in &robot.links {
        if !robot.joints.iter().any(|j| j.child.link == l.name) {
            frames.insert(l.name.clone(), Isometry3::identity());
        }
    }
    loop {
        let mut changed = false;
        for j in &robot.joints {
            if frames.contains_key(&j.child.link) {
                continue;
            }
            let Some(parent) = frames.get(&j.parent.link).copied() else {
                continue;
            };
            let v = q.get(&j.name).copied().unwrap_or(0.0);
            let axis =
                Unit::new_normalize(Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]));
            let motion = match j.joint_type {
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    Isometry3::from_parts(
                        Translation3::identity(),
                        UnitQuaternion::from_axis_angle(&axis, v),
                    )
                }
                urdf_rs::JointType::Prismatic => Isometry3::from_parts(
                    Translation3::from(axis.into_inner() * v),
                    UnitQuaternion::identity(),
                ),
                _ => Isometry3::identity(),
            };
            frames.insert(j.child.link.clone(), parent * iso(&j.origin) * motion);
            changed = true;
        }
        if !changed {
            return frames;
        }
    }
}

fn q_map(m: &Model, q: &[f64]) -> HashMap<String, f64> {
    m.joints
        .iter()
        .zip(q)
        .map(|(j, &v)| (j.name.clone(), v))
        .collect()
}

fn iso_diff(a: &pumaga_core::Pose, b: &Isometry3<f64>) -> f64 {
    (a.to_homogeneous() - b.to_homogeneous()).amax()
}

/// Mass, first moment and inertia about the world origin of a set of bodies.
fn mass_properties(
    bodies: impl Iterator<Item = (f64, Vector3<f64>, Matrix3<f64>)>,
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let mut out = (0.0, Vector3::zeros(), Matrix3::zeros());
    for (m, c, i) in bodies {
        out.0 += m;
        out.1 += c * m;
        out.2 += i + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
    }
    out
}

/// Mass properties of the named URDF links in the world at `frames`.
fn urdf_mass_properties(
    robot: &urdf_rs::Robot,
    frames: &HashMap<String, Isometry3<f64>>,
    links: &[&str],
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    mass_properties(links.iter().map(|name| {
        let l = robot.links.iter().find(|l| l.name == *name).unwrap();
        let f = frames[*name] * iso(&l.inertial.origin);
        let t = &l.inertial.inertia;
        let i = Matrix3::new(
            t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
        );
        let r = f.rotation.to_rotation_matrix();
        (
            l.inertial.mass.value,
            f.translation.vector,
            r.matrix() * i * r.matrix().transpose(),
        )
    }))
}

fn model_mass_properties(m: &Model, d: &Data) -> (f64, Vector3<f64>, Matrix3<f64>) {
    mass_properties(m.links.iter().enumerate().map(|(i, l)| {
        let f = &d.frames[i + 1];
        let r = f.rotation.matrix();
        (
            l.mass,
            (f * Point3::from(l.com)).coords,
            r * l.inertia * r.transpose(),
        )
    }))
}

/// Checks the imported model against the independent URDF kinematics at `q`: the tool pose
/// is the tip link frame, each moving link's origin point is its URDF link origin, each
/// joint's z axis is the URDF axis, every collision capsule contains its primitive, and the
/// mass properties of `bodies` are those of the model's links.
fn check_against_urdf(m: &Model, robot: &urdf_rs::Robot, tip: &str, bodies: &[&str], q: &[f64]) {
    let mut d = Data::new(m);
    kinematics::forward(m, &mut d, q).unwrap();
    let frames = urdf_frames(robot, &q_map(m, q));
    let diff = iso_diff(&d.tool, &frames[tip]);
    assert!(diff < 1e-12, "tool pose differs by {diff} at {q:?}");
    // Joint axes and link origins.
    for (i, j) in m.joints.iter().enumerate() {
        let uj = robot.joints.iter().find(|u| u.name == j.name).unwrap();
        let child = &frames[&uj.child.link];
        let axis = child.rotation
            * Vector3::new(uj.axis.xyz[0], uj.axis.xyz[1], uj.axis.xyz[2]).normalize();
        let z = d.frames[i + 1].rotation * Vector3::z();
        assert!((axis - z).amax() < 1e-12, "joint {} axis", j.name);
        let p = m.point_index(&uj.child.link).unwrap();
        assert!((d.points[p].coords - child.translation.vector).amax() < 1e-12);
    }
    // Collision capsules contain their primitives.
    let mut seen = 0;
    for l in &robot.links {
        for (k, c) in l.collision.iter().enumerate() {
            let (Some(a), Some(b)) = (
                m.point_index(&format!("{}_c{k}_a", l.name)),
                m.point_index(&format!("{}_c{k}_b", l.name)),
            ) else {
                continue;
            };
            seen += 1;
            let seg = m.segments.iter().find(|s| s.a == a && s.b == b).unwrap();
            let (pa, pb) = (d.points[a], d.points[b]);
            let f = frames[&l.name] * iso(&c.origin);
            let inside = |p: Point3<f64>, what: &str| {
                let w = f * p;
                let ab = pb - pa;
                let t = if ab.norm_squared() > 0.0 {
                    ((w - pa).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let dist = (w - (pa + ab * t)).norm();
                assert!(
                    dist <= seg.radius + 1e-12,
                    "{} collision[{k}] {what} {p:?} at {dist} > {}",
                    l.name,
                    seg.radius
                );
            };
            match &c.geometry {
                urdf_rs::Geometry::Sphere { radius } => {
                    assert!((pa - pb).norm() < 1e-15 && (seg.radius - radius).abs() < 1e-15);
                    assert!((pa.coords - f.translation.vector).amax() < 1e-12);
                }
                urdf_rs::Geometry::Cylinder { radius, length } => {
                    assert_eq!(seg.radius, *radius);
                    assert!(((pb - pa).norm() - length).abs() < 1e-12);
                    for s in 0..16 {
                        let ang = s as f64 * PI / 8.0;
                        for z in [-0.5, 0.0, 0.5] {
                            inside(
                                Point3::new(radius * ang.cos(), radius * ang.sin(), z * length),
                                "rim",
                            );
                        }
                    }
                }
                urdf_rs::Geometry::Box { size } => {
                    for cx in [-0.5, 0.5] {
                        for cy in [-0.5, 0.5] {
                            for cz in [-0.5, 0.5] {
                                inside(
                                    Point3::new(cx * size[0], cy * size[1], cz * size[2]),
                                    "corner",
                                );
                            }
                        }
                    }
                }
                _ => {}
            }
        }
    }
    assert_eq!(
        seen,
        m.segments.len(),
        "every segment comes from a URDF collision element"
    );
    // Mass properties in the world.
    let (mu, cu, iu) = urdf_mass_properties(robot, &frames, bodies);
    let (mm, cm, im) = model_mass_properties(m, &d);
    assert!((mu - mm).abs() < 1e-12, "mass {mu} vs {mm}");
    assert!((cu - cm).amax() < 1e-12, "first moment {cu:?} vs {cm:?}");
    assert!((iu - im).amax() < 1e-12, "inertia {iu:?} vs {im:?}");
}

const UR5_BODIES: [&str; 8] = [
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
    "ee_link",
    "tool0",
];

fn ur5() -> Model {
    load_urdf(
        data("ur5_primitives.urdf"),
        None,
        Some("tool0"),
        &UrdfOptions::default(),
    )
    .unwrap()
}

#[test]
#[allow(clippy::approx_constant)] // the URDF's own literals for ±π and ±2π
fn ur5_dof_limits_masses() {
    let m = ur5();
    assert_eq!(m.name, "ur5");
    assert_eq!(m.dof(), 6);
    let names: Vec<&str> = m.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    for (i, j) in m.joints.iter().enumerate() {
        assert_eq!(j.kind, JointKind::Revolute);
        let lim = if i == 2 { 3.14159265359 } else { 6.28318530718 };
        assert_eq!((j.limits.min, j.limits.max), (-lim, lim));
        let (v, t) = if i < 3 { (3.15, 150.0) } else { (3.2, 28.0) };
        assert_eq!(j.limits.velocity, Some(v));
        assert_eq!(j.limits.torque, Some(t));
        assert_eq!(j.limits.acceleration, None);
        assert_eq!(j.limits.power, None);
    }
    let masses: Vec<f64> = m.links.iter().map(|l| l.mass).collect();
    assert_eq!(masses, [3.7, 8.393, 2.275, 1.219, 1.219, 0.1879]);
    // upper_arm_link: COM 0.28 m along the URDF link's z, which is the aligned frame's −y
    // (R_align = RotX(−90°) maps z onto the URDF axis y).
    assert!((m.links[1].com - Vector3::new(0.0, -0.28, 0.0)).amax() < 1e-12);
    assert!((m.links[1].inertia[(1, 1)] - 0.0151074).abs() < 1e-12);
    // Points: 6 link origins, tool0, and 2 per collision element (7 replaced meshes + the
    // ee_link box, a side branch rigidly attached to wrist_3_link).
    assert_eq!(m.segments.len(), 8);
    assert_eq!(m.points.len(), 6 + 1 + 16);
    let sig: Vec<&str> = m
        .significant_points
        .iter()
        .map(|&i| m.points[i].name.as_str())
        .collect();
    assert_eq!(
        sig,
        [
            "shoulder_link",
            "upper_arm_link",
            "forearm_link",
            "wrist_1_link",
            "wrist_2_link",
            "wrist_3_link",
            "tool0"
        ]
    );
    // The base cylinder is on frame 0.
    let p = m.point_index("base_link_c0_a").unwrap();
    assert_eq!(m.points[p].frame, 0);
    assert!(m.self_collision_pairs.is_empty());
    assert_eq!(m.gravity, Vector3::new(0.0, 0.0, -9.81));
}

#[test]
fn ur5_fk_matches_urdf() {
    let m = ur5();
    let robot = read("ur5_primitives.urdf");
    for q in [
        [0.0; 6],
        [0.3, -1.2, 1.9, -0.4, 1.1, 2.5],
        [-2.0, 0.5, -2.9, 3.0, -1.5, -6.0],
        [
            FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2,
        ],
    ] {
        check_against_urdf(&m, &robot, "tool0", &UR5_BODIES, &q);
    }
    // Published UR5 geometry (DH: d1 0.089159, a2 −0.425, a3 −0.39225, d4 0.10915,
    // d5 0.09465, d6 0.0823): at q = 0 the flange is at (a2 + a3, −(d4 + d6), d1 − d5) in
    // the controller's base frame, which is base_link turned by 180° about z.
    let mut d = Data::new(&m);
    kinematics::forward(&m, &mut d, &[0.0; 6]).unwrap();
    let p = kinematics::tool_point(&d).coords;
    assert!(
        (p - Vector3::new(0.81725, 0.19145, 0.089159 - 0.09465)).amax() < 1e-9,
        "{p:?}"
    );
}

const PANDA_BODIES: [&str; 10] = [
    "panda_link1",
    "panda_link2",
    "panda_link3",
    "panda_link4",
    "panda_link5",
    "panda_link6",
    "panda_link7",
    "panda_link8",
    "panda_hand",
    "panda_hand_tcp",
];

fn panda() -> Model {
    load_urdf(
        data("panda_collision.urdf"),
        None,
        Some("panda_hand_tcp"),
        &UrdfOptions::default(),
    )
    .unwrap()
}

#[test]
fn panda_dof_limits_masses() {
    let m = panda();
    assert_eq!(m.dof(), 7);
    let lower = [
        -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
    ];
    let upper = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
    for (i, j) in m.joints.iter().enumerate() {
        assert_eq!(j.name, format!("panda_joint{}", i + 1));
        assert_eq!((j.limits.min, j.limits.max), (lower[i], upper[i]));
        let (t, v) = if i < 4 { (87.0, 2.175) } else { (12.0, 2.61) };
        assert_eq!((j.limits.torque, j.limits.velocity), (Some(t), Some(v)));
    }
    let masses: Vec<f64> = m.links.iter().map(|l| l.mass).collect();
    // The hand (0.73 kg, fixed to link 7 through link 8) is folded into link 7; the fingers
    // hang off prismatic joints that are not on the chain and are left out.
    let expect = [
        4.970684,
        0.646926,
        3.228604,
        3.587895,
        1.225946,
        1.666555,
        0.735522 + 0.73,
    ];
    for (a, b) in masses.iter().zip(expect) {
        assert!((a - b).abs() < 1e-12, "{masses:?}");
    }
    assert!(m.point_index("panda_leftfinger_c0_a").is_none());
    // Tool: 0.107 m (link 8) + 0.1034 m (TCP) along link 7's z, turned −45° about it.
    assert!((m.tool.translation.vector - Vector3::new(0.0, 0.0, 0.2104)).amax() < 1e-12);
    let last = *m.significant_points.last().unwrap();
    assert_eq!(m.points[last].name, "panda_hand_tcp");
}

#[test]
fn panda_fk_matches_urdf() {
    let m = panda();
    let robot = read("panda_collision.urdf");
    for q in [
        [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.785],
        [0.5, -0.7, 1.2, -2.2, -1.0, 2.0, -2.5],
        [-2.8, 1.7, -2.8, -0.1, 2.8, 3.7, 2.8],
    ] {
        check_against_urdf(&m, &robot, "panda_hand_tcp", &PANDA_BODIES, &q);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]
    #[test]
    fn random_configurations_match_urdf(q in proptest::collection::vec(-3.0f64..3.0, 7)) {
        check_against_urdf(&ur5(), &read("ur5_primitives.urdf"), "tool0", &UR5_BODIES, &q[..6]);
        check_against_urdf(&panda(), &read("panda_collision.urdf"), "panda_hand_tcp", &PANDA_BODIES, &q);
    }
}

/// Several leaves without a tip: when the moving joints form one chain (the UR5's `base`,
/// `ee_link` and `tool0` hang off by fixed joints), the tip is the last moving joint's child
/// and the rest is folded into it; when they branch (the Panda's prismatic fingers), an error
/// naming the leaves.
#[test]
fn several_leaves_without_tip() {
    let m = load_urdf(
        data("ur5_primitives.urdf"),
        None,
        None,
        &UrdfOptions::default(),
    )
    .unwrap();
    assert_eq!(m.dof(), 6);
    // The tool frame is the wrist_3_link frame (pumaga's frame 6 is turned to its y axis).
    assert_eq!(m.tool.translation.vector.norm(), 0.0);
    let last = &m.points[*m.significant_points.last().unwrap()];
    assert_eq!((last.name.as_str(), last.frame), ("wrist_3_link", 6));
    // The same capsules as with tip tool0 (ee_link is folded into wrist_3_link either way).
    let with_tip = ur5();
    assert_eq!(m.segments.len(), with_tip.segments.len());
    assert_eq!(m.segment_links, with_tip.segment_links);
    let e = load_urdf(
        data("panda_collision.urdf"),
        None,
        None,
        &UrdfOptions::default(),
    )
    .unwrap_err()
    .to_string();
    for leaf in [
        "`panda_hand_tcp`",
        "`panda_leftfinger`",
        "`panda_rightfinger`",
        "give the tip link",
        "panda_collision.urdf",
    ] {
        assert!(e.contains(leaf), "{e}");
    }
}

#[test]
fn unknown_links_are_errors_naming_them() {
    let opt = UrdfOptions::default();
    let e = load_urdf(data("ur5_primitives.urdf"), None, Some("gripper_tip"), &opt)
        .unwrap_err()
        .to_string();
    assert!(e.contains("gripper_tip") && e.contains("tip link"), "{e}");
    let e = load_urdf(
        data("ur5_primitives.urdf"),
        Some("pedestal"),
        Some("tool0"),
        &opt,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("pedestal") && e.contains("base link"), "{e}");
    let e = load_urdf(
        data("ur5_primitives.urdf"),
        Some("tool0"),
        Some("base_link"),
        &opt,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("base_link") && e.contains("not below"), "{e}");
    let e = load_urdf(data("no_such_robot.urdf"), None, None, &opt)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no_such_robot.urdf"), "{e}");
}

#[test]
fn base_link_other_than_root() {
    // From base_link instead of world: same model (world_joint is the identity).
    let opt = UrdfOptions::default();
    let a = ur5();
    let b = load_urdf(
        data("ur5_primitives.urdf"),
        Some("base_link"),
        Some("tool0"),
        &opt,
    )
    .unwrap();
    assert_eq!(a, b);
    // From shoulder_link: five joints, the first origin is the shoulder's.
    let c = load_urdf(
        data("ur5_primitives.urdf"),
        Some("shoulder_link"),
        Some("tool0"),
        &opt,
    )
    .unwrap();
    assert_eq!(c.dof(), 5);
    assert_eq!(c.joints[0].name, "shoulder_lift_joint");
}

#[test]
fn meshes_are_an_error_unless_skipped() {
    for (file, link, tip) in [
        ("ur5_robot.urdf", "base_link", "tool0"),
        ("panda.urdf", "panda_link0", "panda_hand_tcp"),
    ] {
        let e = load_urdf(data(file), None, Some(tip), &UrdfOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("link `{link}` collision[0]"))
                && e.contains("mesh")
                && e.contains("skip_meshes"),
            "{e}"
        );
        let opt = UrdfOptions {
            skip_meshes: true,
            ..UrdfOptions::default()
        };
        let m = load_urdf(data(file), None, Some(tip), &opt).unwrap();
        // Kinematics and inertia as with primitive collision geometry.
        let reference = if file == "panda.urdf" { panda() } else { ur5() };
        assert_eq!(m.joints, reference.joints);
        assert_eq!(m.links, reference.links);
        assert_eq!(m.tool, reference.tool);
        let robot = read(file);
        let bodies: &[&str] = if file == "panda.urdf" {
            &PANDA_BODIES
        } else {
            &UR5_BODIES
        };
        check_against_urdf(&m, &robot, tip, bodies, &[0.2; 7][..m.dof()]);
    }
    // The UR5 keeps only its ee_link box; the Panda's finger boxes are off the chain.
    let opt = UrdfOptions {
        skip_meshes: true,
        ..UrdfOptions::default()
    };
    assert_eq!(
        load_urdf(data("ur5_robot.urdf"), None, Some("tool0"), &opt)
            .unwrap()
            .segments
            .len(),
        1
    );
    assert_eq!(
        load_urdf(data("panda.urdf"), None, Some("panda_hand_tcp"), &opt)
            .unwrap()
            .segments
            .len(),
        0
    );
}

/// A chain with fixed joints in every position (before the first moving joint, between two,
/// after the last, and a rigidly attached side branch), a negative and a skewed axis, a
/// continuous and a prismatic joint, rotated inertials and all primitive kinds.
const FOLDED: &str = r#"
<robot name="folded">
  <link name="ground"/>
  <joint name="mount_joint" type="fixed">
    <parent link="ground"/><child link="mount"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.1 0.2 0.3"/>
  </joint>
  <link name="mount">
    <inertial><mass value="5"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <collision><origin xyz="0 0 0.05"/><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="mount"/><child link="l1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.4"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="2.0" effort="40" velocity="2"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.05 0.01 0.2" rpy="0.3 -0.2 0.5"/>
      <mass value="2"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0005" izz="0.015"/>
    </inertial>
    <collision><origin xyz="0 0 0.2" rpy="0.1 0 0"/><geometry><cylinder radius="0.05" length="0.4"/></geometry></collision>
  </link>
  <joint name="l1_extension" type="fixed">
    <parent link="l1"/><child link="l1b"/>
    <origin xyz="0.02 0 0.4" rpy="0.5 0.1 -0.3"/>
  </joint>
  <link name="l1b">
    <inertial>
      <origin xyz="0.0 0.03 0.05" rpy="-0.4 0.6 0.2"/>
      <mass value="0.5"/>
      <inertia ixx="0.004" ixy="0" ixz="0.0003" iyy="0.003" iyz="0" izz="0.002"/>
    </inertial>
    <collision><origin xyz="0.01 0.02 0.03" rpy="0.2 0.3 0.4"/><geometry><box size="0.05 0.2 0.08"/></geometry></collision>
  </link>
  <joint name="side_fixed" type="fixed">
    <parent link="l1"/><child link="l1side"/>
    <origin xyz="-0.05 0.05 0.1" rpy="0 1 0"/>
  </joint>
  <link name="l1side">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <collision><geometry><box size="0.1 0.02 0.03"/></geometry></collision>
  </link>
  <joint name="side_moving" type="revolute">
    <parent link="l1side"/><child link="finger"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="finger">
    <inertial><mass value="0.1"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1b"/><child link="l2"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.1" upper="0.3" effort="200" velocity="0.5"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0 0 -0.1"/>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.002"/>
    </inertial>
    <collision><origin xyz="0 0 -0.1"/><geometry><capsule radius="0.03" length="0.2"/></geometry></collision>
  </link>
  <joint name="j3" type="continuous">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0 0 -0.2" rpy="0.7 0 0"/>
    <axis xyz="1 1 0"/>
    <limit effort="10" velocity="4"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0.03 0.03 0.01" rpy="0 0.4 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.0035"/>
    </inertial>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="l3"/><child link="flange"/>
    <origin xyz="0.1 0 0" rpy="0 -1.2 0"/>
  </joint>
  <link name="flange">
    <inertial>
      <origin xyz="0 0 0.01"/>
      <mass value="0.2"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0003"/>
    </inertial>
    <collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.04" length="0.04"/></geometry></collision>
  </link>
  <joint name="tcp_joint" type="fixed">
    <parent link="flange"/><child link="tcp"/>
    <origin xyz="0 0.01 0.12" rpy="0 0 0.3"/>
  </joint>
  <link name="tcp"/>
</robot>
"#;

const FOLDED_BODIES: [&str; 7] = ["l1", "l1b", "l1side", "l2", "l3", "flange", "tcp"];

#[test]
fn fixed_joints_fold_keeping_mass_and_fk() {
    let opt = UrdfOptions::default();
    let m = parse_urdf(FOLDED, None, Some("tcp"), &opt).unwrap();
    assert_eq!(m.dof(), 3);
    assert_eq!(
        m.joints.iter().map(|j| j.kind).collect::<Vec<_>>(),
        [
            JointKind::Revolute,
            JointKind::Prismatic,
            JointKind::Revolute
        ]
    );
    // Total mass of the moving bodies: the base's 5 kg and the finger behind the off-chain
    // moving joint are left out.
    let total: f64 = m.links.iter().map(|l| l.mass).sum();
    assert!((total - (2.0 + 0.5 + 0.3 + 1.0 + 0.7 + 0.2)).abs() < 1e-12);
    assert!((m.links[0].mass - 2.8).abs() < 1e-12 && (m.links[2].mass - 0.9).abs() < 1e-12);
    // Limits: revolute and prismatic as given; continuous ±2π by default.
    assert_eq!(
        (m.joints[0].limits.min, m.joints[0].limits.max),
        (-1.5, 2.0)
    );
    assert_eq!(
        (m.joints[0].limits.torque, m.joints[0].limits.velocity),
        (Some(40.0), Some(2.0))
    );
    assert_eq!(
        (m.joints[1].limits.min, m.joints[1].limits.max),
        (-0.1, 0.3)
    );
    assert_eq!(m.joints[1].limits.torque, Some(200.0));
    assert_eq!(
        (m.joints[2].limits.min, m.joints[2].limits.max),
        (-2.0 * PI, 2.0 * PI)
    );
    assert_eq!(m.joints[2].limits.velocity, Some(4.0));
    let narrow = UrdfOptions {
        continuous_range: PI,
        ..opt
    };
    let m2 = parse_urdf(FOLDED, None, Some("tcp"), &narrow).unwrap();
    assert_eq!(
        (m2.joints[2].limits.min, m2.joints[2].limits.max),
        (-PI, PI)
    );
    // The mount sphere sits on frame 0; the l1side box on frame 1; the finger is absent.
    assert_eq!(m.points[m.point_index("mount_c0_a").unwrap()].frame, 0);
    assert_eq!(m.points[m.point_index("l1side_c0_a").unwrap()].frame, 1);
    assert!(m.point_index("finger_c0_a").is_none());
    let robot = urdf_rs::read_from_string(FOLDED).unwrap();
    for q in [
        [0.0, 0.0, 0.0],
        [0.7, 0.25, -2.0],
        [-1.4, -0.1, 5.5],
        [1.9, 0.1, 1.0],
    ] {
        check_against_urdf(&m, &robot, "tcp", &FOLDED_BODIES, &q);
    }
    // Chains ending on a moving joint: the tool is the rotation back to the URDF frame.
    let to_l3 = parse_urdf(FOLDED, None, Some("l3"), &opt).unwrap();
    assert_eq!(to_l3.tool.translation.vector, Vector3::zeros());
    // flange and tcp, rigidly attached to l3 off the chain, still add their mass.
    check_against_urdf(&to_l3, &robot, "l3", &FOLDED_BODIES, &[0.3, 0.2, 0.1]);
    let last = *to_l3.significant_points.last().unwrap();
    assert_eq!(to_l3.points[last].name, "l3");
    assert_eq!(to_l3.significant_points.len(), 3);
}

#[test]
fn unsupported_joints_and_bad_limits_are_errors_naming_the_joint() {
    let opt = UrdfOptions::default();
    let floating = FOLDED.replace(
        r#"<joint name="j2" type="prismatic">"#,
        r#"<joint name="j2" type="floating">"#,
    );
    let e = parse_urdf(&floating, None, Some("tcp"), &opt)
        .unwrap_err()
        .to_string();
    assert!(e.contains("joint `j2`") && e.contains("Floating"), "{e}");
    let swapped = FOLDED.replace(r#"lower="-1.5" upper="2.0""#, r#"lower="2.0" upper="-1.5""#);
    let e = parse_urdf(&swapped, None, Some("tcp"), &opt)
        .unwrap_err()
        .to_string();
    assert!(e.contains("joint `j1`") && e.contains("lower"), "{e}");
    // URDF 1.2: omitted limits are infinite; a prismatic joint needs finite ones.
    let v12 = FOLDED
        .replace(
            r#"<robot name="folded">"#,
            r#"<robot name="folded" version="1.2">"#,
        )
        .replace(r#"lower="-0.1" upper="0.3" "#, "");
    let e = parse_urdf(&v12, None, Some("tcp"), &opt)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joint `j2`") && e.contains("finite limits"),
        "{e}"
    );
    // ... and a revolute joint without them gets the continuous range.
    let v12r = FOLDED
        .replace(
            r#"<robot name="folded">"#,
            r#"<robot name="folded" version="1.2">"#,
        )
        .replace(r#"lower="-1.5" upper="2.0" "#, r#"lower="-1.5" "#);
    let m = parse_urdf(&v12r, None, Some("tcp"), &opt).unwrap();
    assert_eq!(
        (m.joints[0].limits.min, m.joints[0].limits.max),
        (-1.5, 2.0 * PI)
    );
    // A revolute joint without <limit> is an error (not the range [0, 0]); in a file, the
    // error names the file too.
    let no_limit = FOLDED.replace(
        r#"<limit lower="-1.5" upper="2.0" effort="40" velocity="2"/>"#,
        "",
    );
    assert_ne!(no_limit, FOLDED);
    let e = parse_urdf(&no_limit, None, Some("tcp"), &opt)
        .unwrap_err()
        .to_string();
    assert!(e.contains("joint `j1`") && e.contains("<limit>"), "{e}");
    let dir = std::env::temp_dir().join(format!("pumaga-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("no_limit.urdf");
    std::fs::write(&file, &no_limit).unwrap();
    let e = pumaga_core::urdf::load_urdf(&file, None, Some("tcp"), &opt)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no_limit.urdf") && e.contains("joint `j1`"),
        "{e}"
    );
    let zero_axis = FOLDED.replace(r#"<axis xyz="1 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#);
    let e = parse_urdf(&zero_axis, None, Some("tcp"), &opt)
        .unwrap_err()
        .to_string();
    assert!(e.contains("joint `j3`") && e.contains("axis"), "{e}");
    let e = parse_urdf("<robot name='x'><link name='a'/></robot>", None, None, &opt)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no revolute"), "{e}");
    let e = parse_urdf("<robot name='x'><link", None, None, &opt)
        .unwrap_err()
        .to_string();
    assert!(e.contains("URDF"), "{e}");
}
