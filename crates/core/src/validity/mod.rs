//! Fast validity checks for sampling planners (RRT-Connect and the like): is a configuration
//! clear of the obstacles (thesis §2.5) and of itself by more than a margin, and is a whole
//! joint-linear motion so?
//!
//! [`ValidityChecker`] is built once from a [`Model`], a [`Scene`] and a margin, and is
//! immutable (`Sync`: share it between threads); each thread owns a [`ValidityData`]. No query
//! allocates.
//!
//! # Broad phase
//!
//! The segments (capsules of the wired model, §2.1) are grouped by the link they belong to
//! ([`Model::segment_links`]; by frame when the model does not name links), within the frame
//! they are fixed in, with a bounding sphere per link and per frame in the frame's
//! coordinates. A segment whose ends lie in different frames (the built-in Puma's) is a group
//! of its own, bounded by the sphere around its axis. A frame, then a link, is compared with
//! an obstacle through the exact distance from its sphere's centre to the obstacle minus the
//! radius, so a far link skips the obstacle after one point distance; only near links are
//! checked segment by segment, spheres (zero-length segments, VAMP's spherized robots) by a
//! point distance, capsules by the scene's lower bound
//! ([`Scene::lower_bound`]) and then [`Obstacle::proximity`]. Self-collision pairs are grouped
//! by their two links the same way. Geometry fixed to the base, and pairs fixed to one frame,
//! never change: they are checked once, when the checker is built.
//!
//! # Motions
//!
//! [`ValidityChecker::motion_valid`] certifies the joint-linear motion by conservative
//! advancement as [`crate::collision::motion_is_free`] does, with the same speed bounds
//! ([`MotionBound`]) but per group: each link group, and each pair of link groups, advances
//! on its own, recomputed only when the motion reaches it, so far links are looked at once
//! or twice per motion. A unit's advance is the least of its members' (segments, segment
//! pairs), each clearance over that member's own speed bound, or the group's
//! [`crate::collision::local_advance`] through its bounding sphere when longer; the kinematics computed for one
//! unit serve every other unit due before that unit's new frontier. Before advancing, a few
//! configurations along a long motion are checked in bisection order, which rejects most
//! colliding motions at once. Conservative advancement slows down geometrically as a link
//! approaches an obstacle; when a group's clearance shrinks, the check probes the
//! configuration where the observed approach rate predicts contact (times 1.5) and rejects at
//! once if that configuration violates the margin.
//!
//! **Contract.** For a margin above [`MotionOptions::default`]'s tolerance (1e-6 m), every
//! motion `motion_valid` accepts, `motion_is_free` with default options (self-collision on)
//! accepts too. (i) The clearances along the whole motion exceed the margin, so every
//! configuration `motion_is_free` evaluates passes its tolerance. (ii) Its steps are no
//! longer than ours: each of our step functions lies below its step function of each of
//! the unit's segments and pairs, `s ↦ s + max(c(s) / v_i, local_i(s))` (our clearances
//! are lower, our speed bounds and the group's local bound higher), and those are
//! non-decreasing in s (c is v_i-Lipschitz; the local bound's speed grows by at most its
//! B per unit of s), so its advancement, driven by their minimum,
//! passes one of our evaluation points with each step (a unit evaluated before its frontier
//! keeps the farther of the two frontiers, which only adds points): it needs at most as many
//! steps as we made evaluations. `motion_valid` gives up (rejects) after
//! [`MAX_MOTION_EVALUATIONS`], half of `motion_is_free`'s default step limit.
//!
//! [`MotionOptions::default`]: crate::collision::MotionOptions

use crate::collision::MotionBound;
use crate::error::{Error, Result};
use crate::geometry::distance::point_cylinder_distance;
use crate::geometry::{
    closest_on_segment, closest_segment_segment, Cylinder, Obstacle, Scene, SegmentQuery,
};
use crate::kinematics::joint_step;
use crate::model::{JointKind, Model};
use nalgebra::{Matrix3, Point3, Vector3};

mod motion;

type P3 = Point3<f64>;
type V3 = Vector3<f64>;

/// Default margin, metres: 0.1 mm, a hundred times `motion_is_free`'s default tolerance, far
/// below the sphere radii of a spherized robot (1–8 cm) and the accuracy of any robot model.
pub const DEFAULT_MARGIN: f64 = 1e-4;

/// At most this many group evaluations per motion (half of `motion_is_free`'s default step
/// limit, see the module documentation); a motion that needs more is rejected.
pub const MAX_MOTION_EVALUATIONS: usize = 50_000;

/// Round-off allowance (metres) subtracted from every clearance bound of the motion check.
const SLACK: f64 = 1e-9;

#[derive(Debug, Clone)]
struct FkJoint {
    rot: Matrix3<f64>,
    trans: V3,
    kind: JointKind,
    offset: f64,
}

/// A robot segment in checker order.
#[derive(Debug, Clone, Copy)]
struct Seg {
    a: V3,
    b: V3,
    fa: usize,
    fb: usize,
    radius: f64,
    /// Zero-length and fixed in one frame: one point.
    sphere: bool,
}

/// The segments of one link in one frame, or one segment spanning frames.
#[derive(Debug, Clone)]
struct Group {
    /// The frame all its segments are fixed in; `None` for one segment spanning frames.
    frame: Option<usize>,
    /// Bounding sphere in the frame (rigid groups).
    center: V3,
    radius: f64,
    /// Range of its segments in `ValidityChecker::segs`.
    first: usize,
    end: usize,
    /// Lowest frame of its segments' endpoints.
    min_frame: usize,
    /// Whether any of its segments is a sphere.
    spheres: bool,
    /// Largest distance from `center` to a point of its segments' axes (rigid groups).
    axis_radius: f64,
}

impl Group {
    fn is_static(&self) -> bool {
        self.frame == Some(0)
    }
}

/// The groups of one frame with their common bounding sphere (a group spanning frames is a
/// frame group of its own).
#[derive(Debug, Clone)]
struct FrameGroup {
    frame: Option<usize>,
    center: V3,
    radius: f64,
    first: usize,
    end: usize,
}

/// Self-collision pairs between two groups.
#[derive(Debug, Clone)]
struct PairUnit {
    ga: usize,
    gb: usize,
    first: usize,
    end: usize,
    /// Joints below this one move both groups alike.
    j0: usize,
}

/// Obstacle data for point distances.
#[derive(Debug, Clone)]
enum PointShape {
    Sphere {
        c: P3,
        r: f64,
    },
    Capsule {
        a: P3,
        b: P3,
        r: f64,
    },
    Cylinder(Cylinder),
    /// Box: world → box coordinates `rt (p − t)`, half extents.
    Box {
        rt: Matrix3<f64>,
        t: V3,
        he: V3,
    },
    /// Plates: exact through the obstacle; convex hulls and meshes: the bounding sphere as
    /// the cheap bound, the obstacle for the exact value.
    Exact {
        ball: Option<(P3, f64)>,
    },
}

/// Immutable validity checker of one robot in one scene (see the module documentation).
#[derive(Debug, Clone)]
pub struct ValidityChecker {
    dof: usize,
    margin: f64,
    limits: Vec<(f64, f64)>,
    base_rot: Matrix3<f64>,
    base_pos: V3,
    joints: Vec<FkJoint>,
    segs: Vec<Seg>,
    groups: Vec<Group>,
    frames: Vec<FrameGroup>,
    /// Per group, the largest speed bound of its segments per joint: `rates[g * dof + j]`.
    rates: Vec<f64>,
    /// Per segment (checker order), its speed bound per joint: `seg_rates[k * dof + j]`.
    seg_rates: Vec<f64>,
    units: Vec<PairUnit>,
    /// Pairs of checker segment indices, grouped by unit.
    pairs: Vec<(usize, usize)>,
    scene: Scene,
    shapes: Vec<PointShape>,
    /// Least clearance of what never moves (base geometry against the obstacles, pairs fixed
    /// to one frame); `+∞` if nothing.
    static_clearance: f64,
    /// Groups that move (the obstacle units of the motion check), and frame groups that move
    /// and hold spheres.
    moving: Vec<usize>,
    moving_frames: Vec<usize>,
    /// Moving segments that are not spheres (checked in lanes by configuration checks), and
    /// the group of every segment.
    capsules: Vec<usize>,
    seg_group: Vec<usize>,
}

/// Per-thread scratch memory of a [`ValidityChecker`].
#[derive(Debug, Clone)]
pub struct ValidityData {
    rot: Vec<Matrix3<f64>>,
    pos: Vec<V3>,
    /// World endpoints of the segments (and the capsules' lower-bound data), valid for
    /// groups stamped with `stamp`.
    world: Vec<(P3, P3)>,
    query: Vec<SegmentQuery>,
    seg_stamp: Vec<u64>,
    /// World bounding sphere of each group, valid when stamped.
    center: Vec<(P3, f64)>,
    center_stamp: Vec<u64>,
    stamp: u64,
    q: Vec<f64>,
    dq: Vec<f64>,
    /// Per motion unit: certified up to, speed bound, last evaluation (s, bound), bound
    /// minus margin at the last probe.
    frontier: Vec<f64>,
    speed: Vec<f64>,
    /// Per segment, its speed bound along the motion from each joint on:
    /// `seg_tail[k * (dof + 1) + j]` (joints j.. only).
    seg_tail: Vec<f64>,
    last: Vec<(f64, f64)>,
    probed: Vec<f64>,
    /// Per motion unit of a moving group: the obstacle nearest at its last evaluation.
    nearest: Vec<usize>,
    /// Group evaluations (probes included) of the last motion check.
    pub evaluations: usize,
}

impl ValidityData {
    /// Scratch memory sized for `checker`.
    pub fn new(checker: &ValidityChecker) -> ValidityData {
        let n = checker.dof;
        let ng = checker.groups.len();
        let nu = checker.moving.len() + checker.units.len();
        ValidityData {
            rot: vec![checker.base_rot; n + 1],
            pos: vec![checker.base_pos; n + 1],
            world: vec![(P3::origin(), P3::origin()); checker.segs.len()],
            query: vec![
                SegmentQuery::new(&[(P3::origin(), P3::origin()); SegmentQuery::LANES]);
                checker.segs.len()
            ],
            seg_stamp: vec![0; ng],
            center: vec![(P3::origin(), 0.0); ng],
            center_stamp: vec![0; ng],
            stamp: 1,
            q: vec![0.0; n],
            dq: vec![0.0; n],
            frontier: vec![0.0; nu],
            speed: vec![0.0; nu],
            seg_tail: vec![0.0; checker.segs.len() * (n + 1)],
            last: vec![(f64::NAN, f64::NAN); nu],
            probed: vec![f64::INFINITY; nu],
            nearest: vec![0; nu],
            evaluations: 0,
        }
    }
}

/// The `i`-th obstacle in the order that puts obstacle `first` first, the others in index
/// order after it.
#[inline(always)]
fn nearest_first(first: usize, i: usize) -> usize {
    if i == 0 {
        first
    } else if i <= first {
        i - 1
    } else {
        i
    }
}

/// Signed distance from a point to a box (box frame coordinates `p`, half extents `he`).
#[inline(always)]
fn point_box(p: &V3, he: &V3) -> f64 {
    let qx = p.x.abs() - he.x;
    let qy = p.y.abs() - he.y;
    let qz = p.z.abs() - he.z;
    let (ox, oy, oz) = (qx.max(0.0), qy.max(0.0), qz.max(0.0));
    let outside = (ox * ox + oy * oy + oz * oz).sqrt();
    outside + qx.max(qy).max(qz).min(0.0)
}

/// Bounding sphere (centre, radius) of capsules given as (a, b, radius), with a round-off
/// margin.
fn bounding_sphere(caps: impl Iterator<Item = (V3, V3, f64)> + Clone) -> (V3, f64) {
    let mut lo = V3::repeat(f64::INFINITY);
    let mut hi = V3::repeat(f64::NEG_INFINITY);
    for (a, b, r) in caps.clone() {
        for p in [a, b] {
            lo = lo.inf(&(p - V3::repeat(r)));
            hi = hi.sup(&(p + V3::repeat(r)));
        }
    }
    let center = (lo + hi) * 0.5;
    let radius = caps
        .map(|(a, b, r)| (a - center).norm().max((b - center).norm()) + r)
        .fold(0.0, f64::max);
    (center, radius * (1.0 + 1e-12) + 1e-12)
}

impl ValidityChecker {
    /// Builds the checker for `model` (validated) among the obstacles of `scene`, with
    /// `margin` ≥ 0 metres ([`DEFAULT_MARGIN`] is a good choice).
    pub fn new(model: &Model, scene: &Scene, margin: f64) -> Result<ValidityChecker> {
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(Error::invalid(
                "margin",
                margin,
                "must be a finite number ≥ 0",
            ));
        }
        let bound = MotionBound::new(model)?;
        let n = model.dof();
        let ns = model.segments.len();
        let joints = model
            .joints
            .iter()
            .map(|j| FkJoint {
                rot: *j.origin.rotation.matrix(),
                trans: j.origin.translation.vector,
                kind: j.kind,
                offset: j.offset,
            })
            .collect();
        let seg_of = |i: usize| {
            let s = &model.segments[i];
            let (pa, pb) = (&model.points[s.a], &model.points[s.b]);
            Seg {
                a: pa.local,
                b: pb.local,
                fa: pa.frame,
                fb: pb.frame,
                radius: s.radius,
                sphere: pa.frame == pb.frame && pa.local == pb.local,
            }
        };
        // Groups: per frame (in frame order) the segments fixed in it, split by link name in
        // order of first appearance; then the segments spanning frames, one each.
        let mut groups: Vec<Group> = Vec::new();
        let mut frames: Vec<FrameGroup> = Vec::new();
        let mut segs = Vec::with_capacity(ns);
        let mut seg_index = Vec::with_capacity(ns);
        let mut checker_of = vec![0usize; ns];
        let mut group_of = vec![0usize; ns];
        let link = |i: usize| model.segment_link(i).unwrap_or("");
        for f in 0..=n {
            let members: Vec<usize> = (0..ns)
                .filter(|&i| {
                    let s = seg_of(i);
                    s.fa == f && s.fb == f
                })
                .collect();
            if members.is_empty() {
                continue;
            }
            let mut names: Vec<&str> = Vec::new();
            for &i in &members {
                if !names.contains(&link(i)) {
                    names.push(link(i));
                }
            }
            let first_group = groups.len();
            let first_seg = segs.len();
            for name in names {
                let first = segs.len();
                for &i in members.iter().filter(|&&i| link(i) == name) {
                    checker_of[i] = segs.len();
                    group_of[i] = groups.len();
                    segs.push(seg_of(i));
                    seg_index.push(i);
                }
                let (center, radius) =
                    bounding_sphere(segs[first..].iter().map(|s| (s.a, s.b, s.radius)));
                let axis_radius = segs[first..]
                    .iter()
                    .map(|s| (s.a - center).norm().max((s.b - center).norm()))
                    .fold(0.0, f64::max)
                    * (1.0 + 1e-12)
                    + 1e-12;
                groups.push(Group {
                    frame: Some(f),
                    center,
                    radius,
                    first,
                    end: segs.len(),
                    min_frame: f,
                    spheres: segs[first..].iter().any(|s| s.sphere),
                    axis_radius,
                });
            }
            let (center, radius) =
                bounding_sphere(segs[first_seg..].iter().map(|s| (s.a, s.b, s.radius)));
            frames.push(FrameGroup {
                frame: Some(f),
                center,
                radius,
                first: first_group,
                end: groups.len(),
            });
        }
        for i in 0..ns {
            let s = seg_of(i);
            if s.fa == s.fb {
                continue;
            }
            checker_of[i] = segs.len();
            group_of[i] = groups.len();
            frames.push(FrameGroup {
                frame: None,
                center: V3::zeros(),
                radius: 0.0,
                first: groups.len(),
                end: groups.len() + 1,
            });
            groups.push(Group {
                frame: None,
                center: V3::zeros(),
                radius: 0.0,
                first: segs.len(),
                end: segs.len() + 1,
                min_frame: s.fa.min(s.fb),
                spheres: false,
                axis_radius: 0.0,
            });
            segs.push(s);
            seg_index.push(i);
        }
        let mut rates = vec![0.0; groups.len() * n];
        for (g, gr) in groups.iter().enumerate() {
            for &i in &seg_index[gr.first..gr.end] {
                for j in 0..n {
                    let r = bound.rate(i, j);
                    if r > rates[g * n + j] {
                        rates[g * n + j] = r;
                    }
                }
            }
        }
        let seg_rates = seg_index
            .iter()
            .flat_map(|&i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| bound.rate(i, j))
            .collect();
        // Pair units, keyed by (group, group); pairs fixed to one frame are constant.
        let mut keyed: Vec<((usize, usize), (usize, usize))> = model
            .self_collision_pairs
            .iter()
            .map(|&(i, j)| {
                let (ci, cj) = (checker_of[i], checker_of[j]);
                let (gi, gj) = (group_of[i], group_of[j]);
                if gi <= gj {
                    ((gi, gj), (ci, cj))
                } else {
                    ((gj, gi), (cj, ci))
                }
            })
            .collect();
        keyed.sort_unstable();
        keyed.dedup();
        let shapes = scene
            .obstacles()
            .iter()
            .zip(scene.bounds())
            .map(|(o, bs)| match o {
                Obstacle::Sphere(s) => PointShape::Sphere {
                    c: s.center,
                    r: s.radius,
                },
                Obstacle::Capsule(c) => PointShape::Capsule {
                    a: c.a,
                    b: c.b,
                    r: c.radius,
                },
                Obstacle::Cylinder(c) => PointShape::Cylinder(*c),
                Obstacle::Box(b) => PointShape::Box {
                    rt: b.pose.rotation.matrix().transpose(),
                    t: b.pose.translation.vector,
                    he: b.half_extents,
                },
                Obstacle::Plate(_) => PointShape::Exact { ball: None },
                Obstacle::ConvexHull(_) | Obstacle::Mesh(_) => PointShape::Exact {
                    ball: Some((bs.center, bs.radius)),
                },
            })
            .collect();
        let mut checker = ValidityChecker {
            dof: n,
            margin,
            limits: model
                .joints
                .iter()
                .map(|j| (j.limits.min, j.limits.max))
                .collect(),
            base_rot: *model.base.rotation.matrix(),
            base_pos: model.base.translation.vector,
            joints,
            segs,
            groups,
            frames,
            rates,
            seg_rates,
            units: Vec::new(),
            pairs: Vec::new(),
            scene: scene.clone(),
            shapes,
            static_clearance: f64::INFINITY,
            moving: Vec::new(),
            moving_frames: Vec::new(),
            capsules: Vec::new(),
            seg_group: Vec::new(),
        };
        for (g, gr) in checker.groups.iter().enumerate() {
            for k in gr.first..gr.end {
                checker.seg_group.push(g);
                if !gr.is_static() && !checker.segs[k].sphere {
                    checker.capsules.push(k);
                }
            }
        }
        // What never moves, at any configuration (here: the limits' midpoints).
        let mut data = ValidityData::new(&checker);
        let q: Vec<f64> = checker
            .limits
            .iter()
            .map(|&(lo, hi)| 0.5 * (lo + hi))
            .collect();
        checker.forward(&mut data, &q);
        let mut fixed = f64::INFINITY;
        for g in 0..checker.groups.len() {
            if checker.groups[g].is_static() {
                for o in 0..checker.shapes.len() {
                    let d = checker.group_obstacle(
                        &mut data,
                        g,
                        o,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        true,
                    );
                    fixed = fixed.min(d);
                }
            }
        }
        let mut k = 0;
        while k < keyed.len() {
            let key = keyed[k].0;
            let first = checker.pairs.len();
            while k < keyed.len() && keyed[k].0 == key {
                checker.pairs.push(keyed[k].1);
                k += 1;
            }
            let (ga, gb) = key;
            let (a, b) = (&checker.groups[ga], &checker.groups[gb]);
            if a.frame.is_some() && a.frame == b.frame {
                checker.segments(&mut data, ga);
                checker.segments(&mut data, gb);
                for p in first..checker.pairs.len() {
                    let (i, j) = checker.pairs[p];
                    fixed = fixed.min(checker.pair_distance(&data, i, j));
                }
                checker.pairs.truncate(first);
            } else {
                checker.units.push(PairUnit {
                    ga,
                    gb,
                    first,
                    end: checker.pairs.len(),
                    j0: a.min_frame.min(b.min_frame).min(n),
                });
            }
        }
        checker.static_clearance = fixed;
        checker.moving = (0..checker.groups.len())
            .filter(|&g| !checker.groups[g].is_static())
            .collect();
        checker.moving_frames = (0..checker.frames.len())
            .filter(|&f| {
                let fg = &checker.frames[f];
                fg.frame != Some(0) && checker.groups[fg.first..fg.end].iter().any(|g| g.spheres)
            })
            .collect();
        Ok(checker)
    }

    /// The margin, metres.
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of moving link groups (the broad phase's bodies) and of self-collision group
    /// pairs that can change.
    pub fn group_counts(&self) -> (usize, usize) {
        (self.moving.len(), self.units.len())
    }

    /// True when `q` lies within the joint limits and every capsule of the robot is farther
    /// than the margin from every obstacle and from the other capsule of every listed
    /// self-collision pair: `collision::clearance > margin && collision::self_clearance >
    /// margin && model.within_limits(q)`. Stops at the first violation; false for a `q` of
    /// the wrong length or with non-finite values.
    #[inline]
    pub fn config_valid(&self, data: &mut ValidityData, q: &[f64]) -> bool {
        self.config_clear_by(data, q, self.margin)
    }

    /// As [`ValidityChecker::config_valid`] with another threshold: true when `q` is within
    /// the limits and every clearance exceeds `threshold` (metres; NaN: false).
    pub fn config_clear_by(&self, data: &mut ValidityData, q: &[f64], threshold: f64) -> bool {
        if !self.within_limits(q) || !(self.static_clearance > threshold) {
            return false;
        }
        self.forward(data, q);
        let t = threshold;
        // Spheres, frame by frame and link by link.
        for &f in &self.moving_frames {
            let fg = &self.frames[f];
            if fg.end - fg.first == 1 {
                for o in 0..self.shapes.len() {
                    if !(self.group_obstacle(data, fg.first, o, t, t, false) > t) {
                        return false;
                    }
                }
                continue;
            }
            let (c, r) = self.frame_center(data, f);
            for o in 0..self.shapes.len() {
                if self.point_lower(o, &c) - r > t {
                    continue;
                }
                for g in fg.first..fg.end {
                    if !self.groups[g].spheres {
                        continue;
                    }
                    if !(self.group_obstacle(data, g, o, t, t, false) > t) {
                        return false;
                    }
                }
            }
        }
        // Capsules, LANES at a time: the scene's lower bounds, then exact distances.
        const L: usize = SegmentQuery::LANES;
        for chunk in self.capsules.chunks(L) {
            for &k in chunk {
                self.segments(data, self.seg_group[k]);
            }
            let ends: [(P3, P3); L] =
                std::array::from_fn(|l| data.world[chunk[l.min(chunk.len() - 1)]]);
            let query = SegmentQuery::new(&ends);
            for o in 0..self.shapes.len() {
                let lbs = self.scene.lower_bounds_of(o, &query);
                for (l, &k) in chunk.iter().enumerate() {
                    let r = self.segs[k].radius;
                    if lbs[l] - r - SLACK > t {
                        continue;
                    }
                    let (a, b) = ends[l];
                    if !(self.scene.obstacles()[o].proximity(&a, &b).distance - r > t) {
                        return false;
                    }
                }
            }
        }
        for u in 0..self.units.len() {
            if !(self.unit_bound(data, u, t, t) > t) {
                return false;
            }
        }
        true
    }

    #[inline]
    fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.dof
            && q.iter()
                .zip(&self.limits)
                .all(|(&v, &(lo, hi))| v >= lo && v <= hi)
    }

    /// Frames at `qa + s (qb − qa)` (`data.dq` holds qb − qa).
    #[inline]
    fn forward_at(&self, data: &mut ValidityData, qa: &[f64], s: f64) {
        for ((q, a), d) in data.q.iter_mut().zip(qa).zip(&data.dq) {
            *q = a + s * d;
        }
        let q = std::mem::take(&mut data.q);
        self.forward(data, &q);
        data.q = q;
    }

    /// World frames ([`crate::kinematics::joint_step`], as `forward_unchecked`).
    #[inline]
    fn forward(&self, data: &mut ValidityData, q: &[f64]) {
        let mut rot = self.base_rot;
        let mut pos = self.base_pos;
        for (i, joint) in self.joints.iter().enumerate() {
            joint_step(
                &mut rot,
                &mut pos,
                &joint.rot,
                &joint.trans,
                joint.kind,
                q[i] + joint.offset,
            );
            data.rot[i + 1] = rot;
            data.pos[i + 1] = pos;
        }
        data.stamp += 1;
    }

    #[inline(always)]
    fn world_point(data: &ValidityData, frame: usize, local: &V3) -> P3 {
        P3::from(data.rot[frame] * local + data.pos[frame])
    }

    /// World bounding sphere of group `g`.
    #[inline]
    fn center(&self, data: &mut ValidityData, g: usize) -> (P3, f64) {
        if data.center_stamp[g] == data.stamp {
            return data.center[g];
        }
        let gr = &self.groups[g];
        let c = match gr.frame {
            Some(f) => (Self::world_point(data, f, &gr.center), gr.radius),
            None => {
                self.segments(data, g);
                let (a, b) = data.world[gr.first];
                (
                    nalgebra::center(&a, &b),
                    0.5 * (b - a).norm() * (1.0 + 1e-12) + self.segs[gr.first].radius,
                )
            }
        };
        data.center[g] = c;
        data.center_stamp[g] = data.stamp;
        c
    }

    /// World bounding sphere of frame group `f`.
    #[inline]
    fn frame_center(&self, data: &mut ValidityData, f: usize) -> (P3, f64) {
        let fg = &self.frames[f];
        match fg.frame {
            Some(k) => (Self::world_point(data, k, &fg.center), fg.radius),
            None => self.center(data, fg.first),
        }
    }

    /// World endpoints of group `g`'s segments.
    #[inline]
    fn segments(&self, data: &mut ValidityData, g: usize) {
        if data.seg_stamp[g] == data.stamp {
            return;
        }
        let gr = &self.groups[g];
        for k in gr.first..gr.end {
            let s = &self.segs[k];
            let a = Self::world_point(data, s.fa, &s.a);
            let b = if s.sphere {
                a
            } else {
                let b = Self::world_point(data, s.fb, &s.b);
                data.query[k] = SegmentQuery::new(&[(a, b); SegmentQuery::LANES]);
                b
            };
            data.world[k] = (a, b);
        }
        data.seg_stamp[g] = data.stamp;
    }

    /// Cheap lower bound on the signed distance from `p` to obstacle `k` (exact for the
    /// primitives).
    #[inline]
    fn point_lower(&self, k: usize, p: &P3) -> f64 {
        match &self.shapes[k] {
            PointShape::Exact { ball: Some((c, r)) } => (p - c).norm() - r,
            _ => self.point_exact(k, p),
        }
    }

    /// Signed distance from `p` to obstacle `k`.
    #[inline]
    fn point_exact(&self, k: usize, p: &P3) -> f64 {
        match &self.shapes[k] {
            PointShape::Sphere { c, r } => (p - c).norm() - r,
            PointShape::Capsule { a, b, r } => (closest_on_segment(a, b, p).1 - p).norm() - r,
            PointShape::Cylinder(c) => point_cylinder_distance(p, c),
            PointShape::Box { rt, t, he } => point_box(&(rt * (p.coords - t)), he),
            PointShape::Exact { .. } => self.scene.obstacles()[k].proximity(p, p).distance,
        }
    }

    /// A lower bound on the clearance of group `g` to obstacle `o`: the bounding-sphere bound
    /// (groups of several segments) when it exceeds `enough`, else per segment the exact
    /// clearance, for a capsule unless the scene's lower bound exceeds `enough`; returns at
    /// once an exact clearance ≤ `stop`.
    /// Capsules are left out unless `capsules`.
    #[inline]
    fn group_obstacle(
        &self,
        data: &mut ValidityData,
        g: usize,
        o: usize,
        enough: f64,
        stop: f64,
        capsules: bool,
    ) -> f64 {
        let gr = &self.groups[g];
        if gr.end - gr.first > 1 {
            let (c, r) = self.center(data, g);
            let coarse = self.point_lower(o, &c) - r;
            if coarse > enough {
                return coarse;
            }
        }
        self.segments(data, g);
        let mut least = f64::INFINITY;
        for k in gr.first..gr.end {
            let s = &self.segs[k];
            let (a, b) = data.world[k];
            let d = if s.sphere {
                self.point_exact(o, &a) - s.radius
            } else if !capsules {
                continue;
            } else {
                let lb = self.scene.lower_bounds_of(o, &data.query[k])[0] - s.radius;
                if lb - SLACK > enough {
                    lb
                } else {
                    self.scene.obstacles()[o].proximity(&a, &b).distance - s.radius
                }
            };
            if !(d > stop) {
                return d;
            }
            least = least.min(d);
        }
        least
    }

    /// Motion unit `u`: a moving group against the obstacles, or a pair unit.
    #[inline]
    fn eval_unit(&self, data: &mut ValidityData, u: usize, enough: f64, stop: f64) -> f64 {
        let nm = self.moving.len();
        if u < nm {
            // Branch and bound: the obstacle nearest at the unit's last evaluation first, then
            // an obstacle whose lower bound exceeds the least clearance so far is skipped.
            let g = self.moving[u];
            let no = self.shapes.len();
            let first = data.nearest[u];
            let mut least = f64::INFINITY;
            let mut arg = first;
            for i in 0..no {
                let o = nearest_first(first, i);
                let d = self.group_obstacle(data, g, o, enough.min(least), stop, true);
                if !(d > stop) {
                    data.nearest[u] = o;
                    return d;
                }
                if d < least {
                    least = d;
                    arg = o;
                }
            }
            data.nearest[u] = arg;
            least
        } else {
            self.unit_bound(data, u - nm, enough, stop)
        }
    }

    /// Distance between checker segments `i` and `j` minus both radii (their groups'
    /// world endpoints computed).
    #[inline]
    fn pair_distance(&self, data: &ValidityData, i: usize, j: usize) -> f64 {
        let (s1, s2) = (&self.segs[i], &self.segs[j]);
        let (a1, b1) = data.world[i];
        let (a2, b2) = data.world[j];
        let d = if s1.sphere && s2.sphere {
            (a1 - a2).norm()
        } else {
            let (_, _, p1, p2) = closest_segment_segment(&a1, &b1, &a2, &b2);
            (p1 - p2).norm()
        };
        d - s1.radius - s2.radius
    }

    /// The pairs of `p` in runs with the same first segment: (that segment, the run's range in
    /// `pairs`).
    fn pair_runs<'a>(
        &'a self,
        p: &'a PairUnit,
    ) -> impl Iterator<Item = (usize, std::ops::Range<usize>)> + 'a {
        let mut k = p.first;
        std::iter::from_fn(move || {
            if k >= p.end {
                return None;
            }
            let i = self.pairs[k].0;
            let start = k;
            while k < p.end && self.pairs[k].0 == i {
                k += 1;
            }
            Some((i, start..k))
        })
    }

    /// Distance from checker segment `i` (world endpoints computed) to the sphere (`c`, `r`),
    /// minus its radius: a lower bound on its clearance to anything within the sphere.
    #[inline]
    fn segment_sphere(&self, data: &ValidityData, i: usize, c: &P3, r: f64) -> f64 {
        let (a, b) = data.world[i];
        (closest_on_segment(&a, &b, c).1 - c).norm() - self.segs[i].radius - r
    }

    /// As [`ValidityChecker::group_obstacle`] for the pairs of unit `u`.
    #[inline]
    fn unit_bound(&self, data: &mut ValidityData, u: usize, enough: f64, stop: f64) -> f64 {
        let p = &self.units[u];
        let (ca, ra) = self.center(data, p.ga);
        let (cb, rb) = self.center(data, p.gb);
        let coarse = (ca - cb).norm() - ra - rb;
        if coarse > enough {
            return coarse;
        }
        self.segments(data, p.ga);
        self.segments(data, p.gb);
        let mut least = f64::INFINITY;
        // Pairs sorted by their first segment: a segment far from the other group's sphere
        // skips all its pairs.
        for (i, run) in self.pair_runs(p) {
            if run.len() > 1 {
                let far = self.segment_sphere(data, i, &cb, rb);
                if far > enough.min(least) {
                    least = least.min(far);
                    continue;
                }
            }
            for kk in run {
                let d = self.pair_distance(data, i, self.pairs[kk].1);
                if !(d > stop) {
                    return d;
                }
                least = least.min(d);
            }
        }
        least
    }
}
