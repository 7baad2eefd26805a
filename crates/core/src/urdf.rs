//! URDF import: the serial chain from a base link to a tip link of a URDF robot as a
//! pumaga [`Model`] (general joint origins, thesis §2.2 kinematics; §2.1 capsule model).
//!
//! # What is imported
//!
//! * **Chain.** `base_link` defaults to the URDF's root link; `tip_link` defaults to the
//!   unique leaf below the base. When there are several leaves but the moving (non-fixed)
//!   joints below the base form one chain (fingers and tools attached by fixed joints, as in
//!   VAMP's spherized Panda and UR5), the tip defaults to the child link of the last moving
//!   joint, and everything fixed below it is folded into that link. Otherwise several leaves
//!   and no tip given is an error that names the leaves; an unknown link name is an error
//!   naming it.
//! * **Joints.** `revolute`, `continuous` and `prismatic` joints become pumaga joints;
//!   `floating`, `planar` and `spherical` joints on the chain are errors. pumaga joints move
//!   about (along) their local z axis, so a URDF joint with origin `O` and unit axis `u`
//!   becomes `origin = A · O · R_align`, where `R_align` is the smallest rotation taking z
//!   onto `u` (a half turn about x for `u = −z`) and `A` collects the fixed transforms since
//!   the previous moving joint. Model frame i is then the URDF child link frame times
//!   `R_align`, and that link's inertial and collision data are expressed in it.
//! * **Fixed joints** are folded into their neighbours: into the next moving joint's origin,
//!   or into [`Model::tool`] after the last moving joint. A link attached by fixed joints
//!   (on the chain, or a side branch hanging off a chain link by fixed joints only) adds its
//!   inertial to the moving link it is rigidly attached to (parallel-axis theorem) and its
//!   collision primitives to that link's frame. Links rigidly attached to the base (before
//!   the first moving joint) add collision primitives to frame 0; their mass is dropped (the
//!   base does not move). Side branches behind a moving joint that is not on the chain (for
//!   example the Panda's fingers) are ignored, mass and geometry.
//! * **Inertials** (mass, origin xyz/rpy, tensor in the rotated inertial frame) become
//!   [`Link`]s: centre of mass in the link frame, inertia about the centre of mass rotated
//!   into the link frame axes.
//! * **Limits.** `lower`/`upper` become the position limits (rad or m), `effort` the torque
//!   limit (force for a prismatic joint), `velocity` the velocity limit, and URDF 1.2's
//!   `acceleration` and `jerk` the matching limits; zero or absent effort, velocity,
//!   acceleration and jerk mean "no limit". A `continuous` joint, and a URDF 1.2 revolute
//!   joint whose lower or upper limit is absent, gets ±[`UrdfOptions::continuous_range`]
//!   (default 2π: two full turns of travel, so any orientation can be reached from any
//!   other in either direction). A prismatic joint without finite limits, and a revolute or
//!   prismatic joint without a `<limit>` element, are errors.
//! * **Collision** elements become the capsules of the robot model, each a [`Segment`]
//!   between two [`NamedPoint`]s `<link>_c<k>_a` and `<link>_c<k>_b` (k = index of the
//!   `<collision>` element in its URDF link), fixed to the link's model frame. Every capsule
//!   contains its primitive:
//!   - sphere of radius r → a zero-length capsule (two equal points) of radius r;
//!   - cylinder (axis its local z, length L, radius r) → the capsule of radius r whose
//!     segment is the cylinder's axis from −L/2 to +L/2 (it adds two half-spheres);
//!   - capsule (URDF 1.2; `length` is the cylindrical part) → the same capsule;
//!   - box with sides (sx, sy, sz) → a capsule along the box's longest axis spanning its full
//!     length, with radius = half the diagonal of the cross-section perpendicular to it;
//!   - mesh → an [`Error::Urdf`] naming the link and the element, unless
//!     [`UrdfOptions::skip_meshes`] is set, in which case meshes are ignored.
//! * **Points.** The origin of every moving link's model frame is a point named after the
//!   URDF child link. The tool point is the tip link's origin ([`Model::tool`] = the folded
//!   fixed transforms after the last moving joint); when it does not coincide with the last
//!   moving link's origin it is a point named after the tip link. The significant points
//!   (those the path metric d_s sums, eq. 3.6) are these link origins followed by the tool
//!   point, which is last (the end-effector of d_e).
//! * **Links.** [`Model::segment_links`] names, per segment, the URDF link of its
//!   `<collision>` element (a link folded into another keeps its own name).
//! * **Self-collision pairs.** With an SRDF ([`load_urdf_with_srdf`]): every pair of
//!   segments of different links, minus the link pairs its `<disable_collisions>` elements
//!   name (by link name, as MoveIt does). Without one: none, unless
//!   [`UrdfOptions::default_self_collision`] is set; then the segment pairs of bodies (model
//!   frames, after folding) that are neither the same nor parent and child, and of which no
//!   two segments overlap at the zero configuration clamped into the joint ranges.
//! * **Other data.** Gravity (0, 0, −9.81) m/s² in the world frame,
//!   which is the base link's frame (`Model::base` = identity); the model is named after the
//!   URDF robot. The model is checked with [`Model::validate`].

use crate::error::{Error, Result};
use crate::model::{Joint, JointKind, JointLimits, Link, Model, NamedPoint, Pose, Segment};
use nalgebra::{Matrix3, Point3, Rotation3, Translation3, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// Options of the URDF import.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UrdfOptions {
    /// Ignore `<collision>` elements whose geometry is a mesh (default false: a mesh is an
    /// error, so that a robot is never silently left without collision geometry).
    pub skip_meshes: bool,
    /// Position range ±`continuous_range` (rad) given to continuous joints and to revolute
    /// joints without a finite limit (default 2π).
    pub continuous_range: f64,
    /// Without an SRDF, give the model the default self-collision pairs (non-adjacent bodies
    /// that do not overlap at the zero configuration, see the module documentation); default
    /// false: no pairs, as before. An SRDF, when given, decides alone.
    pub default_self_collision: bool,
}

impl Default for UrdfOptions {
    fn default() -> Self {
        UrdfOptions {
            skip_meshes: false,
            continuous_range: 2.0 * std::f64::consts::PI,
            default_self_collision: false,
        }
    }
}

fn urdf_err(element: impl Into<String>, message: impl Into<String>) -> Error {
    Error::Urdf {
        element: element.into(),
        message: message.into(),
    }
}

/// Loads the chain `base_link` → `tip_link` of the URDF file at `path` (see the module
/// documentation for defaults and conversions).
pub fn load_urdf(
    path: impl AsRef<Path>,
    base_link: Option<&str>,
    tip_link: Option<&str>,
    options: &UrdfOptions,
) -> Result<Model> {
    let path = path.as_ref();
    let text = crate::fsio::read_input(path)?;
    parse_urdf(&text, base_link, tip_link, options).map_err(|e| match e {
        Error::Urdf { element, message } => Error::Urdf {
            element: format!("{}: {element}", path.display()),
            message,
        },
        other => other,
    })
}

/// Loads the chain `base_link` → `tip_link` of the URDF at `urdf` with the self-collision
/// pairs of the SRDF at `srdf` ([`crate::srdf::Srdf::self_collision_pairs`]; the SRDF decides
/// alone, [`UrdfOptions::default_self_collision`] is not used). An SRDF naming a link that
/// the URDF does not define is an error naming the SRDF file, the element and the link.
pub fn load_urdf_with_srdf(
    urdf: impl AsRef<Path>,
    srdf: impl AsRef<Path>,
    base_link: Option<&str>,
    tip_link: Option<&str>,
    options: &UrdfOptions,
) -> Result<Model> {
    let path = urdf.as_ref();
    let text = crate::fsio::read_input(path)?;
    let srdf_path = srdf.as_ref();
    let srdf_text = crate::fsio::read_input(srdf_path)?;
    parse_urdf_with_srdf(
        &text,
        &srdf_text,
        &srdf_path.display().to_string(),
        base_link,
        tip_link,
        options,
    )
    .map_err(|e| match e {
        Error::Urdf { element, message } => Error::Urdf {
            element: format!("{}: {element}", path.display()),
            message,
        },
        other => other,
    })
}

/// As [`load_urdf_with_srdf`] from URDF and SRDF text; `srdf_file` labels SRDF errors.
pub fn parse_urdf_with_srdf(
    urdf: &str,
    srdf: &str,
    srdf_file: &str,
    base_link: Option<&str>,
    tip_link: Option<&str>,
    options: &UrdfOptions,
) -> Result<Model> {
    check_nesting(urdf)?;
    let robot = urdf_rs::read_from_string(urdf).map_err(|e| urdf_err("robot", e.to_string()))?;
    let srdf = crate::srdf::parse_srdf(srdf, srdf_file)?;
    let plain = UrdfOptions {
        default_self_collision: false,
        ..*options
    };
    let mut model = from_urdf_robot(&robot, base_link, tip_link, &plain)?;
    let known: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    model.self_collision_pairs = srdf.self_collision_pairs(&model, &known, srdf_file)?;
    Ok(model)
}

/// Parses URDF text and imports the chain `base_link` → `tip_link`.
pub fn parse_urdf(
    text: &str,
    base_link: Option<&str>,
    tip_link: Option<&str>,
    options: &UrdfOptions,
) -> Result<Model> {
    check_nesting(text)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| urdf_err("robot", e.to_string()))?;
    from_urdf_robot(&robot, base_link, tip_link, options)
}

/// Deepest XML element nesting a URDF may have. Real URDFs nest 4–6 deep; the XML
/// deserializer recurses once per level, so unbounded nesting would overflow the stack.
pub const MAX_URDF_NESTING: usize = 64;

/// Rejects XML nested deeper than [`MAX_URDF_NESTING`] before it reaches the recursive
/// deserializer (a cheap scan of the tags: comments, processing instructions, declarations
/// and CDATA are skipped; quoted attribute values may contain `>`).
fn check_nesting(text: &str) -> Result<()> {
    let b = text.as_bytes();
    let (mut i, mut depth) = (0usize, 0usize);
    let skip_to = |from: usize, pat: &[u8]| -> usize {
        b[from..]
            .windows(pat.len())
            .position(|w| w == pat)
            .map_or(b.len(), |k| from + k + pat.len())
    };
    while i < b.len() {
        match b[i] {
            b'<' => {
                let rest = &b[i + 1..];
                if rest.starts_with(b"!--") {
                    i = skip_to(i + 4, b"-->");
                } else if rest.starts_with(b"![CDATA[") {
                    i = skip_to(i + 9, b"]]>");
                } else if rest.starts_with(b"?") {
                    i = skip_to(i + 2, b"?>");
                } else if rest.starts_with(b"!") {
                    i = skip_to(i + 2, b">");
                } else if rest.starts_with(b"/") {
                    depth = depth.saturating_sub(1);
                    i = skip_to(i + 2, b">");
                } else {
                    // An opening or empty-element tag: find its end outside quotes.
                    let mut j = i + 1;
                    let mut quote = None;
                    while j < b.len() {
                        match (quote, b[j]) {
                            (None, b'"' | b'\'') => quote = Some(b[j]),
                            (Some(q), c) if c == q => quote = None,
                            (None, b'>') => break,
                            _ => {}
                        }
                        j += 1;
                    }
                    if !(j > i + 1 && b[j - 1] == b'/') {
                        depth += 1;
                        if depth > MAX_URDF_NESTING {
                            let line = 1 + b[..i].iter().filter(|&&c| c == b'\n').count();
                            return Err(urdf_err(
                                "robot",
                                format!(
                                    "XML elements nested more than {MAX_URDF_NESTING} deep \
                                     (line {line})"
                                ),
                            ));
                        }
                    }
                    i = j + 1;
                }
            }
            _ => i += 1,
        }
    }
    Ok(())
}

fn pose_of(p: &urdf_rs::Pose) -> Pose {
    Pose::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

fn check_pose(element: &str, p: &urdf_rs::Pose) -> Result<()> {
    if p.xyz.iter().chain(p.rpy.iter()).any(|v| !v.is_finite()) {
        return Err(urdf_err(
            element,
            format!("origin xyz {:?} rpy {:?} must be finite", p.xyz.0, p.rpy.0),
        ));
    }
    Ok(())
}

/// The smallest rotation taking the z axis onto the unit vector `u` (a half turn about x
/// when `u = −z`).
fn align_z_to(u: &Vector3<f64>) -> Rotation3<f64> {
    let z = Vector3::z();
    Rotation3::rotation_between(&z, u)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

/// Adds the body (mass m, COM c, inertia i about c) to `link`, all in the same frame
/// (parallel-axis theorem).
fn merge_inertia(link: &mut Link, m: f64, c: Vector3<f64>, i: Matrix3<f64>) {
    let total = link.mass + m;
    if total <= 0.0 {
        link.inertia += i;
        return;
    }
    let com = (link.com * link.mass + c * m) / total;
    let shift = |d: Vector3<f64>| Matrix3::identity() * d.norm_squared() - d * d.transpose();
    link.inertia = link.inertia + shift(link.com - com) * link.mass + i + shift(c - com) * m;
    link.com = com;
    link.mass = total;
}

struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    options: &'a UrdfOptions,
    /// Joints (indices) whose parent is each link.
    children: Vec<Vec<usize>>,
    link_index: HashMap<&'a str, usize>,
    on_chain: Vec<bool>,
    links: Vec<Link>,
    points: Vec<NamedPoint>,
    segments: Vec<Segment>,
    segment_links: Vec<String>,
}

impl Builder<'_> {
    /// Adds the inertial and collision data of URDF link `li` (whose frame has pose `acc` in
    /// model frame `frame`), then of the links rigidly attached to it off the chain.
    fn attach(&mut self, li: usize, acc: &Pose, frame: usize) -> Result<()> {
        let link = &self.robot.links[li];
        let name = link.name.as_str();
        let inertial = &link.inertial;
        check_pose(&format!("link `{name}` inertial"), &inertial.origin)?;
        let m = inertial.mass.value;
        if !(m.is_finite() && m >= 0.0) {
            return Err(urdf_err(
                format!("link `{name}` inertial mass"),
                format!("{m} must be a finite number ≥ 0"),
            ));
        }
        let t = &inertial.inertia;
        let i_local = Matrix3::new(
            t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
        );
        if i_local.iter().any(|v| !v.is_finite()) {
            return Err(urdf_err(
                format!("link `{name}` inertial inertia"),
                "must be finite",
            ));
        }
        if frame > 0 && (m > 0.0 || i_local.norm() > 0.0) {
            let p = acc * pose_of(&inertial.origin);
            let r = p.rotation.matrix();
            merge_inertia(
                &mut self.links[frame - 1],
                m,
                p.translation.vector,
                r * i_local * r.transpose(),
            );
        }
        for (k, col) in link.collision.iter().enumerate() {
            let element = format!("link `{name}` collision[{k}]");
            check_pose(&element, &col.origin)?;
            let p = acc * pose_of(&col.origin);
            let positive = |what: &str, v: f64| -> Result<f64> {
                if v.is_finite() && v > 0.0 {
                    Ok(v)
                } else {
                    Err(urdf_err(
                        &element,
                        format!("{what} {v} must be a positive finite number"),
                    ))
                }
            };
            let along_z = |half: f64| (Vector3::new(0.0, 0.0, -half), Vector3::new(0.0, 0.0, half));
            let (a, b, radius) = match &col.geometry {
                urdf_rs::Geometry::Sphere { radius } => (
                    Vector3::zeros(),
                    Vector3::zeros(),
                    positive("sphere radius", *radius)?,
                ),
                urdf_rs::Geometry::Cylinder { radius, length }
                | urdf_rs::Geometry::Capsule { radius, length } => {
                    let r = positive("radius", *radius)?;
                    let l = positive("length", *length)?;
                    let (a, b) = along_z(l / 2.0);
                    (a, b, r)
                }
                urdf_rs::Geometry::Box { size } => {
                    let s = [
                        positive("box size x", size[0])?,
                        positive("box size y", size[1])?,
                        positive("box size z", size[2])?,
                    ];
                    let m = (0..3).max_by(|&i, &j| s[i].total_cmp(&s[j])).unwrap_or(2);
                    let (o1, o2) = ((m + 1) % 3, (m + 2) % 3);
                    let r = (0.5 * s[o1]).hypot(0.5 * s[o2]);
                    let mut b = Vector3::zeros();
                    b[m] = 0.5 * s[m];
                    (-b, b, r)
                }
                urdf_rs::Geometry::Mesh { filename, .. } => {
                    if self.options.skip_meshes {
                        continue;
                    }
                    return Err(urdf_err(
                        element,
                        format!(
                            "mesh collision geometry `{filename}` is not supported: replace it \
                             by spheres, cylinders, capsules or boxes, or set \
                             UrdfOptions::skip_meshes to ignore meshes"
                        ),
                    ));
                }
            };
            let ia = self.points.len();
            for (suffix, v) in [("a", a), ("b", b)] {
                self.points.push(NamedPoint {
                    name: format!("{name}_c{k}_{suffix}"),
                    frame,
                    local: (p * Point3::from(v)).coords,
                });
            }
            self.segments.push(Segment {
                a: ia,
                b: ia + 1,
                radius,
            });
            self.segment_links.push(name.to_string());
        }
        // Side branches rigidly attached to this link.
        for &ji in &self.children[li].clone() {
            let j = &self.robot.joints[ji];
            let ci = self.link_index[j.child.link.as_str()];
            if self.on_chain[ci] || j.joint_type != urdf_rs::JointType::Fixed {
                continue;
            }
            check_pose(&format!("joint `{}`", j.name), &j.origin)?;
            let child_acc = acc * pose_of(&j.origin);
            self.attach(ci, &child_acc, frame)?;
        }
        Ok(())
    }
}

/// The child link of the deepest moving (non-fixed) joint below `base`, if the moving joints
/// below `base` all lie on the path from `base` to it (they form one chain); `None` if there
/// are no moving joints or they branch.
fn last_moving_link(
    robot: &urdf_rs::Robot,
    children: &[Vec<usize>],
    link_index: &HashMap<&str, usize>,
    base: usize,
) -> Option<usize> {
    // Depth-first over the tree, counting moving joints on the path from the base.
    let mut total = 0usize;
    let mut deepest: Option<(usize, usize)> = None; // (moving joints on the path, link)
    let mut stack = vec![(base, 0usize)];
    let mut seen = vec![false; robot.links.len()];
    while let Some((l, depth)) = stack.pop() {
        if std::mem::replace(&mut seen[l], true) {
            continue;
        }
        for &ji in &children[l] {
            let j = &robot.joints[ji];
            let c = link_index[j.child.link.as_str()];
            let moving = j.joint_type != urdf_rs::JointType::Fixed;
            let d = depth + usize::from(moving);
            if moving {
                total += 1;
                match deepest {
                    Some((best, _)) if best >= d => {}
                    _ => deepest = Some((d, c)),
                }
            }
            stack.push((c, d));
        }
    }
    match deepest {
        Some((d, link)) if d == total => Some(link),
        _ => None,
    }
}

/// Imports the chain `base_link` → `tip_link` of an already parsed URDF robot.
pub fn from_urdf_robot(
    robot: &urdf_rs::Robot,
    base_link: Option<&str>,
    tip_link: Option<&str>,
    options: &UrdfOptions,
) -> Result<Model> {
    if !(options.continuous_range.is_finite() && options.continuous_range > 0.0) {
        return Err(Error::invalid(
            "UrdfOptions::continuous_range",
            options.continuous_range,
            "must be a positive finite number",
        ));
    }
    let n = robot.links.len();
    let mut link_index = HashMap::with_capacity(n);
    for (i, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(urdf_err(format!("link `{}`", l.name), "defined twice"));
        }
    }
    let mut parent_joint: Vec<Option<usize>> = vec![None; n];
    let mut children = vec![Vec::new(); n];
    for (ji, j) in robot.joints.iter().enumerate() {
        let find = |role: &str, name: &str| {
            link_index.get(name).copied().ok_or_else(|| {
                urdf_err(
                    format!("joint `{}`", j.name),
                    format!("{role} link `{name}` is not defined"),
                )
            })
        };
        let p = find("parent", &j.parent.link)?;
        let c = find("child", &j.child.link)?;
        if let Some(other) = parent_joint[c] {
            return Err(urdf_err(
                format!("link `{}`", j.child.link),
                format!(
                    "is the child of two joints (`{}` and `{}`): not a tree",
                    robot.joints[other].name, j.name
                ),
            ));
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    let lookup = |role: &str, name: &str| {
        link_index.get(name).copied().ok_or_else(|| {
            urdf_err(
                format!("link `{name}`"),
                format!("{role} link not found in the URDF"),
            )
        })
    };
    let base = match base_link {
        Some(name) => lookup("base", name)?,
        None => {
            let roots: Vec<usize> = (0..n).filter(|&i| parent_joint[i].is_none()).collect();
            match roots.as_slice() {
                [r] => *r,
                [] => return Err(urdf_err("robot", "no root link (the joints form a cycle)")),
                many => {
                    let names: Vec<String> = many
                        .iter()
                        .map(|&i| format!("`{}`", robot.links[i].name))
                        .collect();
                    return Err(urdf_err(
                        "robot",
                        format!(
                            "several root links ({}): give the base link",
                            names.join(", ")
                        ),
                    ));
                }
            }
        }
    };
    let tip = match tip_link {
        Some(name) => lookup("tip", name)?,
        None => {
            let mut leaves = Vec::new();
            let mut stack = vec![base];
            let mut seen = vec![false; n];
            while let Some(l) = stack.pop() {
                if std::mem::replace(&mut seen[l], true) {
                    continue;
                }
                if children[l].is_empty() {
                    leaves.push(l);
                }
                for &ji in &children[l] {
                    stack.push(link_index[robot.joints[ji].child.link.as_str()]);
                }
            }
            if leaves.len() == 1 {
                leaves[0]
            } else if let Some(l) = last_moving_link(robot, &children, &link_index, base) {
                l
            } else {
                let mut names: Vec<String> = leaves
                    .iter()
                    .map(|&i| format!("`{}`", robot.links[i].name))
                    .collect();
                names.sort();
                return Err(urdf_err(
                    format!("link `{}`", robot.links[base].name),
                    format!(
                        "the tree below the base has {} leaves ({}): give the tip link (`tip_link`)",
                        leaves.len(),
                        names.join(", ")
                    ),
                ));
            }
        }
    };
    // Walk up from the tip to the base.
    let mut chain = Vec::new();
    let mut on_chain = vec![false; n];
    let mut l = tip;
    on_chain[l] = true;
    while l != base {
        let Some(ji) = parent_joint[l] else {
            return Err(urdf_err(
                format!("link `{}`", robot.links[tip].name),
                format!(
                    "the tip link is not below the base link `{}`",
                    robot.links[base].name
                ),
            ));
        };
        if chain.len() > n {
            return Err(urdf_err("robot", "the joints form a cycle"));
        }
        chain.push(ji);
        l = link_index[robot.joints[ji].parent.link.as_str()];
        on_chain[l] = true;
    }
    chain.reverse();

    let mut b = Builder {
        robot,
        options,
        children,
        link_index,
        on_chain,
        links: Vec::new(),
        points: Vec::new(),
        segments: Vec::new(),
        segment_links: Vec::new(),
    };
    let mut joints = Vec::new();
    let mut significant = Vec::new();
    let mut acc = Pose::identity();
    let mut frame = 0;
    b.attach(base, &acc, frame)?;
    let mut last_fixed = false;
    for &ji in &chain {
        let j = &robot.joints[ji];
        let element = format!("joint `{}`", j.name);
        check_pose(&element, &j.origin)?;
        let o = pose_of(&j.origin);
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => None,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                Some(JointKind::Revolute)
            }
            urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
            ref other => {
                return Err(urdf_err(
                    element,
                    format!("{other:?} joints are not supported (serial chains of revolute, continuous, prismatic and fixed joints only)"),
                ))
            }
        };
        let ci = b.link_index[j.child.link.as_str()];
        match kind {
            None => {
                acc *= o;
                last_fixed = true;
            }
            Some(kind) => {
                let axis = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
                let norm = axis.norm();
                if !(norm.is_finite() && norm > 1e-12) {
                    return Err(urdf_err(
                        element,
                        format!("axis {:?} must be a finite non-zero vector", j.axis.xyz.0),
                    ));
                }
                let ra = align_z_to(&(axis / norm));
                let origin = acc * o * Pose::from_parts(Translation3::identity(), ra);
                let lim = &j.limit;
                let limited = !matches!(j.joint_type, urdf_rs::JointType::Continuous);
                if limited && *lim == urdf_rs::JointLimit::default() {
                    return Err(urdf_err(
                        element,
                        format!(
                            "a {} joint needs a <limit> element (lower, upper, effort, \
                             velocity); a joint without limits is type=\"continuous\"",
                            if kind == JointKind::Revolute {
                                "revolute"
                            } else {
                                "prismatic"
                            }
                        ),
                    ));
                }
                let range = options.continuous_range;
                let (min, max) = match (j.joint_type.clone(), kind) {
                    (urdf_rs::JointType::Continuous, _) => (-range, range),
                    (_, JointKind::Revolute) => (
                        if lim.lower.is_finite() {
                            lim.lower
                        } else {
                            -range
                        },
                        if lim.upper.is_finite() {
                            lim.upper
                        } else {
                            range
                        },
                    ),
                    (_, JointKind::Prismatic) => {
                        if !(lim.lower.is_finite() && lim.upper.is_finite()) {
                            return Err(urdf_err(
                                element,
                                format!(
                                    "a prismatic joint needs finite limits (lower {}, upper {})",
                                    lim.lower, lim.upper
                                ),
                            ));
                        }
                        (lim.lower, lim.upper)
                    }
                };
                if min > max {
                    return Err(urdf_err(
                        element,
                        format!("limit lower {min} > upper {max}"),
                    ));
                }
                let positive = |v: f64| (v.is_finite() && v > 0.0).then_some(v);
                let limits = JointLimits {
                    min,
                    max,
                    velocity: positive(lim.velocity),
                    acceleration: positive(lim.acceleration),
                    jerk: positive(lim.jerk),
                    torque: positive(lim.effort),
                    power: None,
                };
                joints.push(Joint {
                    name: j.name.clone(),
                    kind,
                    origin,
                    offset: 0.0,
                    mdh: None,
                    limits,
                });
                frame += 1;
                b.links.push(Link::massless());
                acc = Pose::from_parts(Translation3::identity(), ra.inverse());
                significant.push(b.points.len());
                b.points.push(NamedPoint {
                    name: robot.links[ci].name.clone(),
                    frame,
                    local: Vector3::zeros(),
                });
                last_fixed = false;
            }
        }
        b.attach(ci, &acc, frame)?;
    }
    if joints.is_empty() {
        return Err(urdf_err(
            format!(
                "links `{}` → `{}`",
                robot.links[base].name, robot.links[tip].name
            ),
            "the chain has no revolute, continuous or prismatic joint",
        ));
    }
    if last_fixed && acc.translation.vector.norm() > 1e-12 {
        significant.push(b.points.len());
        b.points.push(NamedPoint {
            name: robot.links[tip].name.clone(),
            frame,
            local: acc.translation.vector,
        });
    }
    let mut model = Model {
        name: robot.name.clone(),
        joints,
        links: b.links,
        points: b.points,
        segments: b.segments,
        self_collision_pairs: Vec::new(),
        segment_links: b.segment_links,
        base: Pose::identity(),
        tool: acc,
        gravity: Vector3::new(0.0, 0.0, -9.81),
        significant_points: significant,
    };
    model.validate()?;
    if options.default_self_collision {
        model.self_collision_pairs = default_self_collision_pairs(&model);
    }
    Ok(model)
}

/// The default self-collision pairs of a model (the URDF import without an SRDF, see the
/// module documentation): segment pairs (i < j) of bodies f, g (the frames of their endpoints)
/// with |f − g| ≥ 2, unless some segment pair of those two bodies overlaps (distance ≤ 0) at
/// the zero configuration clamped into the joint ranges. Segments whose endpoints lie in
/// different frames take the lower one.
pub fn default_self_collision_pairs(model: &Model) -> Vec<(usize, usize)> {
    let q: Vec<f64> = model
        .joints
        .iter()
        .map(|j| 0.0f64.clamp(j.limits.min, j.limits.max))
        .collect();
    let mut kd = crate::kinematics::Data::new(model);
    crate::kinematics::forward_unchecked(model, &mut kd, &q);
    let body = |i: usize| {
        let s = &model.segments[i];
        model.points[s.a].frame.min(model.points[s.b].frame)
    };
    let n = model.dof() + 1;
    let mut overlap = vec![false; n * n];
    let ns = model.segments.len();
    for i in 0..ns {
        for j in i + 1..ns {
            let (f, g) = (body(i), body(j));
            if f.abs_diff(g) < 2 {
                continue;
            }
            let (s1, s2) = (&model.segments[i], &model.segments[j]);
            let (_, _, p1, p2) = crate::geometry::closest_segment_segment(
                &kd.points[s1.a],
                &kd.points[s1.b],
                &kd.points[s2.a],
                &kd.points[s2.b],
            );
            if !((p1 - p2).norm() - s1.radius - s2.radius > 0.0) {
                overlap[f * n + g] = true;
                overlap[g * n + f] = true;
            }
        }
    }
    let mut pairs = Vec::new();
    for i in 0..ns {
        for j in i + 1..ns {
            let (f, g) = (body(i), body(j));
            if f.abs_diff(g) >= 2 && !overlap[f * n + g] {
                pairs.push((i, j));
            }
        }
    }
    pairs
}
