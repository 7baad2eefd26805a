//! Collision checks of the robot's capsule model against a [`Scene`] (thesis §2.5) and a
//! conservative check of joint-linear motions.
//!
//! The robot is the set of capsules [`Model::segments`] (the wired model of §2.1); after
//! [`crate::kinematics::forward`] their axes are the segments between the world positions of
//! their endpoints. Clearance = distance between axis and obstacle surface minus the capsule
//! radius (thesis: the link shrunk to its segment, the obstacle grown by the link radius).

use crate::error::{check_vector, Error, Result};
use crate::geometry::{closest_segment_segment, Scene};
use crate::kinematics::{forward_unchecked, Data};
use crate::model::{JointKind, Model};
use nalgebra::{Point3, Vector3};

/// The smallest clearance found, and where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Surface-to-surface distance, metres; negative = penetration; `+∞` when nothing was
    /// checked (empty scene or no self-collision pairs).
    pub distance: f64,
    /// Index of the robot segment ([`Model::segments`]); `usize::MAX` when nothing was checked.
    pub segment: usize,
    /// Index of the obstacle in [`Scene::obstacles`] (for [`self_clearance`]: the index of the
    /// other segment); `usize::MAX` when nothing was checked.
    pub obstacle: usize,
    /// Witness point on the robot segment's axis.
    pub on_robot: Point3<f64>,
    /// Witness point on the obstacle surface (for [`self_clearance`]: on the other axis).
    pub on_obstacle: Point3<f64>,
}

impl Clearance {
    fn none() -> Clearance {
        Clearance {
            distance: f64::INFINITY,
            segment: usize::MAX,
            obstacle: usize::MAX,
            on_robot: Point3::origin(),
            on_obstacle: Point3::origin(),
        }
    }
}

/// Minimum over (robot capsule, obstacle) of the proximity distance minus the capsule radius,
/// for the configuration last passed to `forward`. Allocation-free; far pairs are pruned by
/// bounding spheres ([`Scene::closest`]).
#[inline]
pub fn clearance(model: &Model, kdata: &Data, scene: &Scene) -> Clearance {
    let found = scene.closest_of_segments(model.segments.len(), |i| {
        let s = &model.segments[i];
        (kdata.points[s.a], kdata.points[s.b], s.radius)
    });
    match found {
        Some((i, k, p)) => Clearance {
            distance: p.distance - model.segments[i].radius,
            segment: i,
            obstacle: k,
            on_robot: p.on_segment,
            on_obstacle: p.on_obstacle,
        },
        None => Clearance::none(),
    }
}

/// Minimum over [`Model::self_collision_pairs`] of the axis–axis distance minus both radii
/// (`obstacle` is the second segment of the pair). Allocation-free.
#[inline]
pub fn self_clearance(model: &Model, kdata: &Data) -> Clearance {
    let mut best = Clearance::none();
    for &(i, j) in &model.self_collision_pairs {
        let (d, p1, p2) = pair_distance(model, kdata, i, j);
        if d < best.distance {
            best = Clearance {
                distance: d,
                segment: i,
                obstacle: j,
                on_robot: p1,
                on_obstacle: p2,
            };
        }
    }
    best
}

#[inline]
fn pair_distance(
    model: &Model,
    kdata: &Data,
    i: usize,
    j: usize,
) -> (f64, Point3<f64>, Point3<f64>) {
    let (s1, s2) = (&model.segments[i], &model.segments[j]);
    let (a1, b1) = (&kdata.points[s1.a], &kdata.points[s1.b]);
    let (a2, b2) = (&kdata.points[s2.a], &kdata.points[s2.b]);
    let (p1, p2) = if a1 == b1 && a2 == b2 {
        // Two spheres.
        (*a1, *a2)
    } else {
        let (_, _, p1, p2) = closest_segment_segment(a1, b1, a2, b2);
        (p1, p2)
    };
    ((p1 - p2).norm() - s1.radius - s2.radius, p1, p2)
}

/// Per-model bounds on how fast the capsule axes can move: `rate(s, j)` bounds the speed of
/// every point of segment s's axis per unit rate of joint j (m/rad for a revolute joint,
/// m/m for a prismatic one), valid in every configuration (prismatic joints: within their
/// position limits).
///
/// For a revolute joint j and an endpoint p in frame f > j, the speed is |z_j × (p − o_j)|
/// ≤ |p − o_j| ≤ |p_local| + Σ_{k=j+1}^{f−1} (|origin_k translation| + max |d_k| of a
/// prismatic joint k): a bound by the triangle inequality along the chain. A point of the axis is a
/// convex combination of the endpoints, so its speed is bounded by the larger endpoint bound.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionBound {
    dof: usize,
    /// rates[s * dof + j]
    rates: Vec<f64>,
    /// Lowest frame index among each segment's two endpoints.
    min_frame: Vec<usize>,
}

impl MotionBound {
    /// Computes the bounds for `model` (validated first).
    pub fn new(model: &Model) -> Result<MotionBound> {
        model.validate()?;
        let n = model.dof();
        // Reach of joint k's own fixed part: |origin translation| + prismatic extent.
        let link_reach: Vec<f64> = model
            .joints
            .iter()
            .map(|j| {
                let mut r = j.origin.translation.vector.norm();
                if j.kind == JointKind::Prismatic {
                    r += (j.limits.min + j.offset)
                        .abs()
                        .max((j.limits.max + j.offset).abs());
                }
                r
            })
            .collect();
        let point_rate = |point: usize, j: usize| -> f64 {
            let p = &model.points[point];
            if p.frame <= j {
                return 0.0; // joint j (0-based) moves frames j+1..=dof only
            }
            match model.joints[j].kind {
                JointKind::Prismatic => 1.0,
                JointKind::Revolute => {
                    // Frame j+1's origin lies on joint j's axis.
                    let chain: f64 = link_reach[j + 1..p.frame].iter().sum();
                    (chain + p.local.norm()) * (1.0 + 1e-12)
                }
            }
        };
        let mut rates = Vec::with_capacity(model.segments.len() * n);
        for s in &model.segments {
            for j in 0..n {
                rates.push(point_rate(s.a, j).max(point_rate(s.b, j)));
            }
        }
        let min_frame = model
            .segments
            .iter()
            .map(|s| model.points[s.a].frame.min(model.points[s.b].frame))
            .collect();
        Ok(MotionBound {
            dof: n,
            rates,
            min_frame,
        })
    }

    /// Bound on how fast the distance between segments `s1` and `s2` can change per unit of
    /// path parameter: Σ_j (rate(s1, j) + rate(s2, j)) |dq_j| over the joints j that do not
    /// move both segments rigidly together (a joint j below every endpoint's frame moves
    /// both alike and leaves their distance unchanged).
    #[inline]
    pub fn pair_speed(&self, s1: usize, s2: usize, dq: &[f64]) -> f64 {
        let j0 = self.min_frame[s1].min(self.min_frame[s2]).min(self.dof);
        let r1 = &self.rates[s1 * self.dof..(s1 + 1) * self.dof];
        let r2 = &self.rates[s2 * self.dof..(s2 + 1) * self.dof];
        (j0..self.dof).map(|j| (r1[j] + r2[j]) * dq[j].abs()).sum()
    }

    /// Bound on the speed of segment `s` per unit rate of joint `j`.
    pub fn rate(&self, s: usize, j: usize) -> f64 {
        self.rates[s * self.dof + j]
    }

    /// Bound on how far any point of segment `s` moves per unit of path parameter along the
    /// joint-linear motion with joint displacement `dq`: Σ_j rate(s, j) |dq_j|.
    #[inline]
    pub fn segment_speed(&self, s: usize, dq: &[f64]) -> f64 {
        self.rates[s * self.dof..(s + 1) * self.dof]
            .iter()
            .zip(dq)
            .map(|(r, d)| r * d.abs())
            .sum()
    }
}

/// A safe advance from a configuration where a segment (or a pair, through the segment of
/// the higher frame) is clear by `gap`: joint j moves the points of the segment at
/// `speeds[j]`·d_j, d_j their distance from the joint's axis — at most the larger of the
/// two `ends`' now (the distance to a line is convex) plus `reach` (points within `reach` of
/// the ends: a bounding sphere), and `rates[j]` always; d_j grows by at most
/// W_j = Σ_{k>j} `rates[k]`·`speeds[k]` per unit of path parameter (the joints beyond j move
/// the points relative to the axis, joint j turns them about it). Over an advance δ the
/// segment moves at most A δ + B δ² / 2 with A = Σ_j `speeds[j]`·min(d_j, `rates[j]`) and
/// B = Σ_j `speeds[j]`·W_j over the revolute joints in `joints` (a prismatic one adds
/// `rates[j]`·`speeds[j]` to A); the returned δ solves A δ + B δ² / 2 = `gap`. `axis(j)` is a
/// revolute joint's axis (a point of it and its unit direction), `None` for a prismatic one.
#[inline]
pub fn local_advance(
    gap: f64,
    ends: [&Vector3<f64>; 2],
    reach: f64,
    joints: std::ops::Range<usize>,
    rates: &[f64],
    speeds: &[f64],
    axis: impl Fn(usize) -> Option<(Vector3<f64>, Vector3<f64>)>,
) -> f64 {
    let (mut a, mut b, mut tail) = (0.0, 0.0, 0.0);
    for j in joints.rev() {
        let (r, v) = (rates[j], speeds[j].abs());
        match axis(j) {
            Some((o, z)) => {
                let perp = |p: &Vector3<f64>| {
                    let w = p - o;
                    let t = w.dot(&z);
                    (w.norm_squared() - t * t).max(0.0).sqrt()
                };
                a += v * (perp(ends[0]).max(perp(ends[1])) + reach).min(r);
                b += v * tail;
            }
            None => a += v * r,
        }
        tail += r * v;
    }
    let root = (a * a + 2.0 * b * gap).sqrt();
    if a + root > 0.0 {
        2.0 * gap / (a + root) * (1.0 - 1e-12)
    } else {
        f64::INFINITY
    }
}

/// Options of [`motion_is_free`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionOptions {
    /// A configuration with clearance ≤ `tolerance` (metres) blocks the motion.
    pub tolerance: f64,
    /// Also check [`Model::self_collision_pairs`].
    pub self_collision: bool,
    /// Give up (report not free) after this many evaluated configurations.
    pub max_steps: usize,
}

impl Default for MotionOptions {
    fn default() -> Self {
        MotionOptions {
            tolerance: 1e-6,
            self_collision: true,
            max_steps: 100_000,
        }
    }
}

/// Outcome of [`motion_is_free`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionCheck {
    /// True when the whole motion is guaranteed collision-free.
    pub free: bool,
    /// Number of configurations evaluated.
    pub steps: usize,
    /// Smallest clearance among the evaluated configurations (obstacles and, when enabled,
    /// self-collision pairs), metres.
    pub min_clearance: f64,
    /// Path parameter s ∈ [0, 1] where the check stopped when not free (a configuration
    /// with clearance ≤ tolerance, or the step limit).
    pub blocked_at: Option<f64>,
    /// True when the check gave up because of `max_steps`.
    pub step_limit: bool,
}

const STACK_DOF: usize = 32; // holds dq and q: dof ≤ 16 stays on the stack

/// Slack of the distance cutoff of [`motion_is_free`] (m, and relative): pruned obstacles lie
/// beyond the cutoff by more than rounding, so that they cannot change the result.
const CUTOFF_SLACK: f64 = 1e-12;
const CUTOFF_RELATIVE_SLACK: f64 = 1e-9;

/// Conservative check of the joint-linear motion q(s) = qa + s (qb − qa), s ∈ [0, 1]:
/// `free` guarantees that no capsule touches an obstacle (or, with `self_collision`, another
/// capsule of a listed pair) anywhere along the motion, not only at the evaluated samples.
///
/// Method (conservative advancement): at s the clearance c_i of each segment i is computed;
/// along the motion every point of segment i moves at most v_i Δs with
/// v_i = Σ_j r_ij |Δq_j| ([`MotionBound`]), and the clearance is 1-Lipschitz in the axis
/// displacement, so s can advance by Δs = min_i c_i / v_i (pairs: c_ij over
/// [`MotionBound::pair_speed`], the summed bounds of the joints that move them apart) without
/// contact; a segment fixed in one frame may advance farther, by [`local_advance`] (its
/// speed bound from its distances to the joint axes now). The check fails at the first
/// configuration with clearance ≤ `opts.tolerance`.
///
/// Only the two minima matter at each step (the least clearance, reported, and the least
/// c / v), so a segment or pair whose clearance cannot be below both is not evaluated: its
/// clearance at an earlier step minus v times the advance since bounds it from below, and
/// obstacles beyond that cutoff are pruned by their bounds. The result is that of every
/// distance computed. `kdata` is left at the last evaluated configuration and holds the
/// per-segment and per-pair bounds; allocation-free for dof ≤ 16 with a `Data` of `model`.
pub fn motion_is_free(
    model: &Model,
    kdata: &mut Data,
    scene: &Scene,
    bound: &MotionBound,
    qa: &[f64],
    qb: &[f64],
    opts: &MotionOptions,
) -> Result<MotionCheck> {
    let n = model.dof();
    check_vector("qa", qa, n)?;
    check_vector("qb", qb, n)?;
    check_bound_and_options(model, bound, opts)?;
    for (j, joint) in model.joints.iter().enumerate() {
        if joint.kind == JointKind::Prismatic {
            for (name, q) in [("qa", qa), ("qb", qb)] {
                if !joint.limits.contains(q[j]) {
                    return Err(Error::invalid(
                        format!("{name}[{j}]"),
                        q[j],
                        "a prismatic joint must lie within its limits for the motion bound",
                    ));
                }
            }
        }
    }
    let mut stack = [0.0f64; STACK_DOF];
    let mut heap = Vec::new();
    let (dq, q): (&mut [f64], &mut [f64]) = if 2 * n <= STACK_DOF {
        stack[..2 * n].split_at_mut(n)
    } else {
        heap.resize(2 * n, 0.0);
        heap.split_at_mut(n)
    };
    for j in 0..n {
        dq[j] = qb[j] - qa[j];
    }
    let dq = &*dq;
    // Finite by the checks above.
    let position = |s: f64, q: &mut [f64]| {
        for j in 0..n {
            q[j] = if s >= 1.0 { qb[j] } else { qa[j] + s * dq[j] };
        }
        true
    };
    Ok(advance(model, kdata, scene, bound, dq, position, q, opts))
}

/// Conservative check of a curved motion `q(s)`, s ∈ [0, 1], given by `position(s, q)`,
/// along which joint j moves at most `rate[j]` per unit of s (`|dq_j/ds| ≤ rate[j]`): the
/// conservative advancement of [`motion_is_free`] with the speed bounds of `rate` in place
/// of `|qb − qa|`, so that `free` guarantees that no configuration of the curve, not only
/// the evaluated ones, touches anything. The curve must stay within the joint limits of
/// prismatic joints (the motion bound assumes it); `position` must give finite values of
/// the right length. Used for spline motions (`rate[j] = h · max|q̇_j|` over a segment of
/// duration h). Allocation-free for dof ≤ 16 with a `Data` of `model`.
pub fn curve_is_free(
    model: &Model,
    kdata: &mut Data,
    scene: &Scene,
    bound: &MotionBound,
    rate: &[f64],
    mut position: impl FnMut(f64, &mut [f64]),
    opts: &MotionOptions,
) -> Result<MotionCheck> {
    let n = model.dof();
    check_vector("rate", rate, n)?;
    if rate.iter().any(|r| *r < 0.0) {
        return Err(Error::invalid(
            "rate",
            format!("{rate:?}"),
            "joint rates must be ≥ 0",
        ));
    }
    check_bound_and_options(model, bound, opts)?;
    let mut stack = [0.0f64; STACK_DOF];
    let mut heap = Vec::new();
    let q: &mut [f64] = if n <= STACK_DOF {
        &mut stack[..n]
    } else {
        heap.resize(n, 0.0);
        &mut heap
    };
    let finite_position = |s: f64, q: &mut [f64]| {
        position(s, q);
        q.iter().all(|v| v.is_finite())
    };
    Ok(advance(
        model,
        kdata,
        scene,
        bound,
        rate,
        finite_position,
        q,
        opts,
    ))
}

/// The checks of [`motion_is_free`] and [`curve_is_free`] on `bound` (built for `model`) and
/// `opts.tolerance` (finite, ≥ 0).
fn check_bound_and_options(model: &Model, bound: &MotionBound, opts: &MotionOptions) -> Result<()> {
    let n = model.dof();
    if bound.dof != n || bound.rates.len() != n * model.segments.len() {
        return Err(Error::invalid(
            "bound",
            format!("{} joints, {} rates", bound.dof, bound.rates.len()),
            format!(
                "built for another model ({} joints, {} segments)",
                n,
                model.segments.len()
            ),
        ));
    }
    if !(opts.tolerance.is_finite() && opts.tolerance >= 0.0) {
        return Err(Error::invalid(
            "opts.tolerance",
            opts.tolerance,
            "must be a finite number ≥ 0",
        ));
    }
    Ok(())
}

/// Whether a clearance known to be at least `lower` can lower `c_all` or `step` (a clearance
/// over speed `v`): when not, the segment or pair needs no evaluation, and the minima are
/// those with every distance computed.
#[inline]
fn relevant(lower: f64, v: f64, c_all: f64, step: f64) -> Option<f64> {
    let r = if v > 0.0 {
        (step * v).max(c_all)
    } else {
        c_all
    };
    let r = r + r.abs() * CUTOFF_RELATIVE_SLACK + CUTOFF_SLACK;
    // NaN (not evaluated yet) compares false: evaluated.
    (!(lower > r)).then_some(r)
}

/// The conservative advancement of [`motion_is_free`] from s = 0 along `position(s, q)` (which
/// returns whether q is finite; blocked where it is not), the joints moving at most
/// `speeds[j]` per unit of s.
#[allow(clippy::too_many_arguments)]
fn advance(
    model: &Model,
    kdata: &mut Data,
    scene: &Scene,
    bound: &MotionBound,
    speeds: &[f64],
    position: impl FnMut(f64, &mut [f64]) -> bool,
    q: &mut [f64],
    opts: &MotionOptions,
) -> MotionCheck {
    // Per segment and pair: its speed bound v and a lower bound b of its clearance, held as
    // b + v·s (valid at every later s, since the clearance changes by at most v per unit
    // of s); NaN: not evaluated yet.
    let ns = model.segments.len();
    let np = if opts.self_collision {
        model.self_collision_pairs.len()
    } else {
        0
    };
    let mut ws = std::mem::take(&mut kdata.motion);
    if ws.len() < 2 * (ns + np) {
        ws.resize(2 * (ns + np), 0.0);
    }
    let (seg_ws, pair_ws) = ws[..2 * (ns + np)].split_at_mut(2 * ns);
    for (i, w) in seg_ws.chunks_exact_mut(2).enumerate() {
        w[0] = bound.segment_speed(i, speeds);
        w[1] = f64::NAN;
    }
    for (w, &(i, j)) in pair_ws.chunks_exact_mut(2).zip(&model.self_collision_pairs) {
        w[0] = bound.pair_speed(i, j, speeds);
        w[1] = f64::NAN;
    }
    let check = advance_from(
        model, kdata, scene, bound, speeds, position, q, seg_ws, pair_ws, opts,
    );
    kdata.motion = ws;
    check
}

/// The advancement of [`advance`] with the speed bounds and clearance bounds of the segments
/// and pairs in `seg_ws` and `pair_ws` (pairs of values).
#[allow(clippy::too_many_arguments)]
fn advance_from(
    model: &Model,
    kdata: &mut Data,
    scene: &Scene,
    bound: &MotionBound,
    speeds: &[f64],
    mut position: impl FnMut(f64, &mut [f64]) -> bool,
    q: &mut [f64],
    seg_ws: &mut [f64],
    pair_ws: &mut [f64],
    opts: &MotionOptions,
) -> MotionCheck {
    let ns = model.segments.len();
    let mut s = 0.0f64;
    let mut steps = 0usize;
    let mut min_c = f64::INFINITY;
    let mut hint = (usize::MAX, usize::MAX);
    loop {
        if !position(s, q) {
            return MotionCheck {
                free: false,
                steps,
                min_clearance: min_c,
                blocked_at: Some(s),
                step_limit: false,
            };
        }
        forward_unchecked(model, kdata, q);
        let kdata = &*kdata;
        steps += 1;
        let mut c_all = f64::INFINITY;
        let mut step = f64::INFINITY;
        // The segments that set the least clearance and the advance at the last step first
        // (then the others), so that the cutoffs are tight early; minima do not depend on
        // the order.
        let (first, second) = hint;
        let order = [first, second]
            .into_iter()
            .filter(|&i| i < ns)
            .chain((0..ns).filter(|&i| i != first && i != second));
        for i in order {
            let (v, b) = (seg_ws[2 * i], seg_ws[2 * i + 1]);
            let Some(r) = relevant(b - v * s, v, c_all, step) else {
                continue;
            };
            let seg = &model.segments[i];
            // Obstacles farther than the relevant clearance are pruned too.
            let cutoff = r + seg.radius;
            let c = match scene.closest(&kdata.points[seg.a], &kdata.points[seg.b], cutoff) {
                Some((_, p)) => p.distance - seg.radius,
                None => f64::INFINITY,
            };
            // Without a closer obstacle the clearance is at least the cutoff's.
            seg_ws[2 * i + 1] = c.min(r) + v * s;
            if c < c_all {
                c_all = c;
                hint.0 = i;
            }
            if v > 0.0 && c / v < step {
                let t = segment_local_advance(model, kdata, bound, speeds, i, 0, c).max(c / v);
                if t < step {
                    step = t;
                    hint.1 = i;
                }
            }
        }
        for (w, &(i, j)) in pair_ws.chunks_exact_mut(2).zip(&model.self_collision_pairs) {
            let v = w[0];
            if relevant(w[1] - v * s, v, c_all, step).is_none() {
                continue;
            }
            let (c, _, _) = pair_distance(model, kdata, i, j);
            w[1] = c + v * s;
            c_all = c_all.min(c);
            if v > 0.0 && c / v < step {
                let local = pair_local_advance(model, kdata, bound, speeds, i, j, c);
                step = step.min(local.max(c / v));
            }
        }
        min_c = min_c.min(c_all);
        let check = |free, blocked_at, step_limit| MotionCheck {
            free,
            steps,
            min_clearance: min_c,
            blocked_at,
            step_limit,
        };
        if !(c_all > opts.tolerance) {
            return check(false, Some(s), false);
        }
        if s >= 1.0 || s + step > 1.0 {
            // The rest of the motion, qb included, lies within the safe advance.
            return check(true, None, false);
        }
        if steps >= opts.max_steps {
            return check(false, Some(s), true);
        }
        s = (s + step).min(1.0);
    }
}

/// Axis of joint `j` after [`forward_unchecked`] (a point of it and its direction), `None`
/// for a prismatic joint.
#[inline]
fn frame_axis(model: &Model, kdata: &Data, j: usize) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let f = &kdata.frames[j + 1];
    (model.joints[j].kind == JointKind::Revolute).then(|| {
        (
            f.translation.vector,
            f.rotation.matrix().column(2).into_owned(),
        )
    })
}

/// The frame segment `k` is fixed in, `None` when its ends lie in different frames.
fn single_frame(model: &Model, k: usize) -> Option<usize> {
    let s = &model.segments[k];
    let (fa, fb) = (model.points[s.a].frame, model.points[s.b].frame);
    (fa == fb).then_some(fa)
}

/// [`local_advance`] of segment `k` at clearance `c`, moved by the joints from `j0` up to
/// its frame; 0 when it spans frames.
fn segment_local_advance(
    model: &Model,
    kdata: &Data,
    bound: &MotionBound,
    speeds: &[f64],
    k: usize,
    j0: usize,
    c: f64,
) -> f64 {
    let Some(f) = single_frame(model, k) else {
        return 0.0;
    };
    let n = model.dof();
    let seg = &model.segments[k];
    let ends = [&kdata.points[seg.a].coords, &kdata.points[seg.b].coords];
    local_advance(
        c,
        ends,
        0.0,
        j0.min(n)..f.min(n),
        &bound.rates[k * n..(k + 1) * n],
        speeds,
        |j| frame_axis(model, kdata, j),
    )
}

/// [`local_advance`] of self-collision pair (`i`, `j`) at clearance `c`: the segment of the
/// higher frame moves relative to the other one's frame by the joints between the two; 0
/// when a segment spans frames.
fn pair_local_advance(
    model: &Model,
    kdata: &Data,
    bound: &MotionBound,
    speeds: &[f64],
    i: usize,
    j: usize,
    c: f64,
) -> f64 {
    match (single_frame(model, i), single_frame(model, j)) {
        (Some(fi), Some(fj)) if fi <= fj => {
            segment_local_advance(model, kdata, bound, speeds, j, fi, c)
        }
        (Some(_), Some(fj)) => segment_local_advance(model, kdata, bound, speeds, i, fj, c),
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robots::puma560;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Along the joint-linear motion, no end of a segment moves farther than `gap` within the
    /// advance `local_advance` returns, sampled densely; and the bound is not vacuous.
    #[test]
    fn local_advance_bounds_the_motion() {
        let m = puma560();
        let bound = MotionBound::new(&m).unwrap();
        let n = m.dof();
        let (mut d0, mut d) = (Data::new(&m), Data::new(&m));
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut longer = 0;
        let mut checked = 0;
        for _ in 0..300 {
            let qa: Vec<f64> = m
                .joints
                .iter()
                .map(|j| rng.random_range(j.limits.min..=j.limits.max))
                .collect();
            let dq: Vec<f64> = (0..n).map(|_| rng.random_range(-3.0..3.0)).collect();
            forward_unchecked(&m, &mut d0, &qa);
            for (i, seg) in m.segments.iter().enumerate() {
                let (fa, fb) = (m.points[seg.a].frame, m.points[seg.b].frame);
                if fa != fb || fa == 0 {
                    continue;
                }
                let gap = rng.random_range(0.001..1.5);
                let ends = [&d0.points[seg.a].coords, &d0.points[seg.b].coords];
                let rates = &bound.rates[i * n..(i + 1) * n];
                let delta = local_advance(gap, ends, 0.0, 0..fa.min(n), rates, &dq, |j| {
                    frame_axis(&m, &d0, j)
                });
                assert!(delta > 0.0);
                if delta > gap / bound.segment_speed(i, &dq) {
                    longer += 1;
                }
                let end = delta.min(4.0);
                let mut q = vec![0.0; n];
                for k in 1..=200 {
                    let s = end * k as f64 / 200.0;
                    for j in 0..n {
                        q[j] = qa[j] + s * dq[j];
                    }
                    forward_unchecked(&m, &mut d, &q);
                    for p in [seg.a, seg.b] {
                        let moved = (d.points[p] - d0.points[p]).norm();
                        assert!(
                            moved <= gap * (1.0 + 1e-9),
                            "{moved} > {gap} at {s}/{delta}"
                        );
                    }
                }
                checked += 1;
            }
        }
        // The local bound beats the global one on most segments.
        assert!(
            checked > 300 && longer * 2 > checked,
            "{longer} of {checked}"
        );
    }
}
