//! Built-in robot models.

use crate::model::{Joint, JointKind, JointLimits, Link, Mdh, Model, NamedPoint, Pose, Segment};
use nalgebra::{Matrix3, Translation3, Vector3};

/// Capsule radius of every segment of the built-in Puma 560 (DESIGN.md: the thesis gives none).
pub const PUMA560_LINK_RADIUS: f64 = 0.05;

/// Torque limits of the Puma 560 used by the thesis (§3.5.2.2), N·m.
pub const PUMA560_TORQUE_LIMITS: [f64; 6] = [140.0, 180.0, 140.0, 80.0, 80.0, 40.0];

/// The Puma 560 of thesis Appendix A: modified-DH parameters (Table A.1), centres of mass
/// and masses (Table A.2), inertia tensors about the centres of mass in the link frames
/// (Table A.3), significant and interesting points (Table A.4), joint ranges (Table A.5),
/// torque limits of §3.5.2.2, and the collision chain λ1–γ1–γ2–λ2–γ3–λ3–λ4–γ4 of DESIGN.md
/// with radius 0.05 m. The tool point is γ4 (frame 6, (0, 0, 0.267) m); gravity is 9.81 m/s²
/// along −z0.
pub fn puma560() -> Model {
    let deg = std::f64::consts::PI / 180.0;
    // Table A.1 rows: (α[i-1] deg, a[i-1] mm, d[i] mm).
    let dh = [
        (0.0, 0.0, 0.0),
        (-90.0, 0.0, 0.0),
        (0.0, 431.8, 149.09),
        (90.0, -20.32, 431.8),
        (-90.0, 0.0, 0.0),
        (90.0, 0.0, 0.0),
    ];
    // Table A.5, degrees.
    let range = [
        (-160.0, 160.0),
        (-215.0, 35.0),
        (-45.0, 225.0),
        (-140.0, 140.0),
        (-100.0, 100.0),
        (-266.0, 266.0),
    ];
    let joints = (0..6)
        .map(|i| {
            let (alpha, a, d) = dh[i];
            let mut limits = JointLimits::position(range[i].0 * deg, range[i].1 * deg);
            limits.torque = Some(PUMA560_TORQUE_LIMITS[i]);
            Joint::from_mdh(
                format!("joint{}", i + 1),
                JointKind::Revolute,
                Mdh {
                    alpha: alpha * deg,
                    a: a / 1000.0,
                    d: d / 1000.0,
                    theta: 0.0,
                },
                limits,
            )
        })
        .collect();
    // Tables A.2 (centre of mass, m; mass, kg) and A.3 (Ixx, Iyy, Izz; products are zero).
    let mass = [
        ((0.0, -0.054, 0.0), 10.521, (1.6120, 0.5091, 1.6120)),
        ((0.1398, 0.0, 0.14909), 15.781, (0.4898, 8.0783, 8.2672)),
        ((-0.00032, -0.197, 0.0), 8.767, (3.3768, 0.3009, 3.3768)),
        ((0.0, 0.0, -0.057), 1.052, (0.1810, 0.1810, 0.1273)),
        ((0.0, -0.007, 0.0), 1.052, (0.0735, 0.0735, 0.1273)),
        ((0.0, 0.0, 0.03725), 0.351, (0.0071, 0.0071, 0.0141)),
    ];
    let links = mass
        .iter()
        .map(|&((x, y, z), m, (ixx, iyy, izz))| Link {
            mass: m,
            com: Vector3::new(x, y, z),
            inertia: Matrix3::from_diagonal(&Vector3::new(ixx, iyy, izz)),
        })
        .collect();
    // Table A.4.
    let pts = [
        ("g1", 2, (0.0, 0.0, 0.255)),
        ("g2", 3, (0.0, 0.0, 0.105)),
        ("g3", 3, (0.0, -0.351, 0.0)),
        ("g4", 6, (0.0, 0.0, 0.267)),
        ("l1", 2, (-0.229, 0.0, 0.255)),
        ("l2", 3, (0.0, 0.1, 0.0)),
        ("l3", 4, (0.0, 0.0, -0.081)),
        ("l4", 5, (0.0, 0.0, 0.0)),
    ];
    let points: Vec<NamedPoint> = pts
        .iter()
        .map(|&(name, frame, (x, y, z))| NamedPoint {
            name: name.to_string(),
            frame,
            local: Vector3::new(x, y, z),
        })
        .collect();
    let idx = |n: &str| {
        points
            .iter()
            .position(|p| p.name == n)
            .expect("built-in point")
    };
    // DESIGN.md collision chain λ1–γ1–γ2–λ2–γ3–λ3–λ4–γ4.
    let chain = ["l1", "g1", "g2", "l2", "g3", "l3", "l4", "g4"];
    let segments: Vec<Segment> = chain
        .windows(2)
        .map(|w| Segment {
            a: idx(w[0]),
            b: idx(w[1]),
            radius: PUMA560_LINK_RADIUS,
        })
        .collect();
    // Self-collision: the tool against the shoulder counterweight and the upper arm, the only
    // non-adjacent pairs that come close within the joint limits (minimum clearances over
    // 20 000 random in-limit configurations: 3.6 mm and 4.8 mm). Pairs such as (3, 5) overlap
    // by construction and (1, 3) stays 5 mm apart everywhere, so they are not listed.
    let self_collision_pairs = vec![(0, 6), (1, 6)];
    let significant_points = vec![idx("g1"), idx("g2"), idx("g3"), idx("g4")];
    Model {
        name: "puma560".to_string(),
        joints,
        links,
        points,
        segments,
        self_collision_pairs,
        segment_links: Vec::new(),
        base: Pose::identity(),
        tool: Pose::from_parts(
            Translation3::new(0.0, 0.0, 0.267),
            nalgebra::Rotation3::identity(),
        ),
        gravity: Vector3::new(0.0, 0.0, -9.81),
        significant_points,
    }
}

/// Looks up a built-in robot by name (`"puma560"`).
pub fn builtin(name: &str) -> Option<Model> {
    match name {
        "puma560" | "puma_560" | "puma" => Some(puma560()),
        _ => None,
    }
}
