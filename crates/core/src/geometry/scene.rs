//! A set of obstacles and its queries: the obstacle closest to one segment, and the closest
//! (segment, obstacle) pair over the robot's capsules, both pruned by lower bounds.

use super::bounds::{LowerBound, PRUNE_SLACK};
use super::distance::{closest_on_segment, Proximity};
use super::lanes::{SegmentLanes, LANES, V};
use super::shapes::{BoundingSphere, Obstacle};
use crate::error::Result;
use nalgebra::Point3;
use std::mem::MaybeUninit;

type P3 = Point3<f64>;

/// A set of obstacles with a bounding sphere and a cheap shape-specific lower bound per
/// obstacle (for pruning far pairs).
#[derive(Debug, Clone)]
pub struct Scene {
    obstacles: Vec<Obstacle>,
    bounds: Vec<BoundingSphere>,
    /// Per obstacle, the precomputed data of its distance lower bound.
    lower: Vec<LowerBound>,
}

impl Scene {
    /// Validates every obstacle (errors name `obstacles[i]...`) and computes the bounding
    /// spheres and the lower-bound data.
    pub fn new(obstacles: Vec<Obstacle>) -> Result<Scene> {
        for (i, o) in obstacles.iter().enumerate() {
            o.validate(&format!("obstacles[{i}]"))?;
        }
        let bounds: Vec<BoundingSphere> = obstacles.iter().map(Obstacle::bounding_sphere).collect();
        let lower = obstacles
            .iter()
            .zip(&bounds)
            .map(|(o, bs)| LowerBound::of(o, bs))
            .collect();
        Ok(Scene {
            obstacles,
            bounds,
            lower,
        })
    }

    /// An empty scene.
    pub fn empty() -> Scene {
        Scene {
            obstacles: Vec::new(),
            bounds: Vec::new(),
            lower: Vec::new(),
        }
    }

    /// The obstacles whose bounding sphere reaches into the ball of `radius` around
    /// `center` (the others, in the order given, are dropped), and how many were dropped.
    pub fn within(&self, center: &P3, radius: f64) -> (Scene, usize) {
        let keep: Vec<usize> = (0..self.len())
            .filter(|&k| {
                let b = &self.bounds[k];
                // NaN-safe: an obstacle is dropped only when it is certainly out of the ball.
                !((b.center - center).norm() - b.radius > radius)
            })
            .collect();
        let dropped = self.len() - keep.len();
        let scene = Scene {
            obstacles: keep.iter().map(|&k| self.obstacles[k].clone()).collect(),
            bounds: keep.iter().map(|&k| self.bounds[k]).collect(),
            lower: keep.iter().map(|&k| self.lower[k]).collect(),
        };
        (scene, dropped)
    }

    /// The obstacles, in the order given.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The bounding sphere of each obstacle.
    pub fn bounds(&self) -> &[BoundingSphere] {
        &self.bounds
    }

    /// Number of obstacles.
    pub fn len(&self) -> usize {
        self.obstacles.len()
    }

    /// True when there are no obstacles.
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// A lower bound on `obstacles()[k].proximity(a, b).distance`, valid to within 1e-9 m of
    /// round-off for coordinates up to 1e5 m (−∞ for non-finite or absurdly large ones): the
    /// point–segment distance for a sphere (exact), the distance to the capsule's axis line
    /// combined with the gap along the axis for a capsule, the per-axis projection gaps of
    /// the bounding box of a plate's parallelogram or of a box, the bounding sphere for hulls
    /// and meshes. Panics if `k` is out of range.
    pub fn lower_bound(&self, k: usize, a: &P3, b: &P3) -> f64 {
        let (s, bounded) = SegmentLanes::of(&[(*a, *b); LANES]);
        if !bounded[0] {
            return f64::NEG_INFINITY;
        }
        self.lower[k].eval(&s, &self.bounds[k]).0[0]
    }

    /// The obstacle closest to the segment [a, b], among those whose proximity distance is
    /// below `cutoff`; `None` if there is none. An obstacle is skipped without an exact query
    /// when its lower bound ([`Scene::lower_bound`]) is not below the best distance found so
    /// far (or `cutoff`), or when its bounding sphere is not; spheres are evaluated exactly at
    /// once. Allocation-free.
    #[inline]
    pub fn closest(&self, a: &P3, b: &P3, cutoff: f64) -> Option<(usize, Proximity)> {
        // The segment data, prepared at the first obstacle that is not a sphere.
        let mut lanes: Option<(SegmentLanes, bool)> = None;
        let mut best = cutoff;
        let mut found = None;
        for (i, ((o, lb), bs)) in self
            .obstacles
            .iter()
            .zip(&self.lower)
            .zip(&self.bounds)
            .enumerate()
        {
            if !matches!(lb, LowerBound::Point { .. }) {
                // The bounding sphere first (one point–segment distance), then the obstacle's
                // own lower bound.
                let (_, c) = closest_on_segment(a, b, &bs.center);
                if (c - bs.center).norm() - bs.radius >= best + PRUNE_SLACK {
                    continue;
                }
                let (s, bounded) = lanes.get_or_insert_with(|| {
                    let (s, bounded) = SegmentLanes::of(&[(*a, *b); LANES]);
                    (s, bounded[0])
                });
                if *bounded && lb.eval(s, bs).0[0] >= best + PRUNE_SLACK {
                    continue;
                }
            }
            let p = o.proximity(a, b);
            if p.distance < best {
                best = p.distance;
                found = Some((i, p));
            }
        }
        found
    }
}

/// Up to [`SegmentQuery::LANES`] segments prepared for repeated lower-bound queries
/// ([`Scene::lower_bounds_of`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SegmentQuery {
    lanes: SegmentLanes,
    bounded: [bool; LANES],
}

impl SegmentQuery {
    pub(crate) const LANES: usize = LANES;

    /// The segments `ends` (repeat one to fill the lanes).
    #[inline]
    pub(crate) fn new(ends: &[(P3, P3); LANES]) -> SegmentQuery {
        let (lanes, bounded) = SegmentLanes::of(ends);
        SegmentQuery { lanes, bounded }
    }
}

impl Scene {
    /// [`Scene::lower_bound`] of obstacle `k` for each prepared segment.
    #[inline]
    pub(crate) fn lower_bounds_of(&self, k: usize, q: &SegmentQuery) -> [f64; LANES] {
        let v = self.lower[k].eval(&q.lanes, &self.bounds[k]).0;
        std::array::from_fn(|l| {
            if q.bounded[l] {
                v[l]
            } else {
                f64::NEG_INFINITY
            }
        })
    }
}

const MAX_STACK_SEGMENTS: usize = 16;
/// Rows (group of LANES segments, obstacle) kept on the stack.
const MAX_STACK_ROWS: usize = 64;

impl Scene {
    /// The pair (segment i, obstacle k) minimising `proximity.distance − radius_i` over `n`
    /// segments given by `segment(i) = (a, b, radius)` (robot capsules); `None` for an empty
    /// scene or no segments. The lower bound ([`Scene::lower_bound`]) of every pair first
    /// (kept on the stack, computed for LANES segments at once); then the pairs are
    /// evaluated exactly in increasing order of their bounds until the next bound reaches
    /// the best distance so far (a plate pair is first re-checked against the finer
    /// quarter-segment bound). Only the rows below the first exact distance are revisited.
    /// Same minimum as a brute-force loop over
    /// [`Obstacle::proximity`]. Allocation-free.
    #[inline]
    #[allow(clippy::needless_range_loop)] // row indices are also stored as values
    pub fn closest_of_segments<F>(&self, n: usize, segment: F) -> Option<(usize, usize, Proximity)>
    where
        F: Fn(usize) -> (P3, P3, f64),
    {
        let no = self.obstacles.len();
        if no == 0 || n == 0 {
            return None;
        }
        let groups = n.div_ceil(LANES);
        if n > MAX_STACK_SEGMENTS || groups * no > MAX_STACK_ROWS {
            let mut best: Option<(usize, usize, Proximity)> = None;
            let mut best_d = f64::INFINITY;
            for i in 0..n {
                let (a, b, r) = segment(i);
                if let Some((k, p)) = self.closest(&a, &b, best_d + r + PRUNE_SLACK) {
                    if p.distance - r < best_d {
                        best_d = p.distance - r;
                        best = Some((i, k, p));
                    }
                }
            }
            return best;
        }
        let rows = groups * no;
        // Lower bounds of `distance − r`: row g * no + k holds obstacle k against segments
        // g * LANES + l; padding lanes (segment index ≥ n) hold +∞, unbounded segments −∞.
        // Only rows[..rows] are written and read: no zeroing of the whole array.
        let mut lbs = [const { MaybeUninit::<V>::uninit() }; MAX_STACK_ROWS];
        let mut rowmin = [const { MaybeUninit::<f64>::uninit() }; MAX_STACK_ROWS];
        let min_lanes = |x: &V| {
            let x = &x.0;
            fmin(fmin(x[0], x[1]), fmin(x[2], x[3]))
        };
        for g in 0..groups {
            let real = (n - g * LANES).min(LANES);
            // Padding lanes repeat the group's last segment (their rows are set to +∞).
            let ends: [(P3, P3, f64); LANES] =
                std::array::from_fn(|l| segment(g * LANES + l.min(real - 1)));
            let (lanes, bounded) = SegmentLanes::of(&ends.map(|(a, b, _)| (a, b)));
            let radius = V(ends.map(|e| e.2));
            // Padding lanes become +∞ (max with `pad`), unbounded ones −∞ (min with `unb`);
            // NaN bounds of unbounded lanes are replaced too (`max`/`min` return the second
            // operand when the comparison fails).
            let pad = V(std::array::from_fn(|l| {
                if l >= real {
                    f64::INFINITY
                } else {
                    f64::NEG_INFINITY
                }
            }));
            let unb = V(std::array::from_fn(|l| {
                if l < real && !bounded[l] {
                    f64::NEG_INFINITY
                } else {
                    f64::INFINITY
                }
            }));
            let out = &mut lbs[g * no..(g + 1) * no];
            let outmin = &mut rowmin[g * no..(g + 1) * no];
            for (((row, m), lb), bs) in out
                .iter_mut()
                .zip(outmin.iter_mut())
                .zip(&self.lower)
                .zip(&self.bounds)
            {
                // One arm per variant: the match stays outside the vectorised code.
                let v = match lb {
                    LowerBound::Point { .. } => lb.eval(&lanes, bs),
                    LowerBound::Axis { .. } => lb.eval(&lanes, bs),
                    LowerBound::AxisAligned { .. } => lb.eval(&lanes, bs),
                    LowerBound::Aabb { .. } => lb.eval(&lanes, bs),
                    LowerBound::Flat { .. } => lb.eval(&lanes, bs),
                    LowerBound::Solid { .. } => lb.eval(&lanes, bs),
                    LowerBound::Ball => lb.eval(&lanes, bs),
                    LowerBound::None => V::splat(f64::NEG_INFINITY),
                } - radius;
                let v = v.max(pad).min(unb);
                row.write(v);
                m.write(min_lanes(&v));
            }
        }
        // SAFETY: every row g * no + k < rows was written above (g < groups, k < no).
        let lbs: &mut [V] =
            unsafe { &mut *(&mut lbs[..rows] as *mut [MaybeUninit<V>] as *mut [V]) };
        let rowmin: &mut [f64] =
            unsafe { &mut *(&mut rowmin[..rows] as *mut [MaybeUninit<f64>] as *mut [f64]) };
        // Exact evaluations in increasing order of the bounds (an evaluated pair's bound
        // becomes +∞); the first one is evaluated unconditionally.
        type Best = Option<(usize, usize, Proximity)>;
        let evaluate =
            |j: usize, lbs: &mut [V], rowmin: &mut [f64], best: &mut Best, best_d: &mut f64| {
                // The least lane (the first on ties; lane 0, always a real segment, unless
                // another is strictly less).
                let mut l = 0;
                for q in 1..LANES {
                    if lbs[j].0[q] < lbs[j].0[l] {
                        l = q;
                    }
                }
                lbs[j].0[l] = f64::INFINITY;
                rowmin[j] = min_lanes(&lbs[j]);
                let (g, k) = (j / no, j % no);
                let i = g * LANES + l;
                let (a, b, r) = segment(i);
                // A finer bound for the flat boxes, before the exact query.
                if best.is_some() && self.lower[k].refined(&a, &b) - r >= *best_d + PRUNE_SLACK {
                    return;
                }
                let p = self.obstacles[k].proximity(&a, &b);
                if best.is_none() || p.distance - r < *best_d {
                    *best_d = p.distance - r;
                    *best = Some((i, k, p));
                }
            };
        let mut best: Best = None;
        let mut best_d = f64::INFINITY;
        let mut j = 0;
        for q in 1..rows {
            if rowmin[q] < rowmin[j] {
                j = q;
            }
        }
        evaluate(j, lbs, rowmin, &mut best, &mut best_d);
        // Only the rows whose bound is below the first distance can hold the minimum (the
        // best distance only decreases).
        let mut cand = [0u8; MAX_STACK_ROWS];
        let mut nc = 0;
        for q in 0..rows {
            if rowmin[q] < best_d + PRUNE_SLACK {
                cand[nc] = q as u8;
                nc += 1;
            }
        }
        loop {
            let mut j = usize::MAX;
            let mut least = best_d + PRUNE_SLACK;
            for &q in &cand[..nc] {
                let q = q as usize;
                if rowmin[q] < least {
                    least = rowmin[q];
                    j = q;
                }
            }
            if j == usize::MAX {
                break;
            }
            evaluate(j, lbs, rowmin, &mut best, &mut best_d);
        }
        best
    }
}

#[inline(always)]
fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Pose;
    use nalgebra::Vector3;
    use rand::{Rng, SeedableRng};

    type V3 = Vector3<f64>;

    fn random_scene(rng: &mut impl Rng, n: usize) -> Vec<Obstacle> {
        let pt = |rng: &mut dyn rand::RngCore, s: f64| {
            P3::new(
                rng.random_range(-s..s),
                rng.random_range(-s..s),
                rng.random_range(-s..s),
            )
        };
        (0..n)
            .map(|_| match rng.random_range(0..8) {
                // Axis-aligned capsules and plates (their own lower bounds).
                6 => {
                    let a = pt(rng, 1.0);
                    let mut b = a;
                    b[rng.random_range(0..3)] += rng.random_range(-2.0..2.0);
                    Obstacle::capsule(a, b, rng.random_range(0.01..0.3)).unwrap()
                }
                7 => {
                    let c0 = pt(rng, 1.0);
                    let k = rng.random_range(0..3);
                    let (mut u, mut v) = (V3::zeros(), V3::zeros());
                    u[(k + 1) % 3] =
                        rng.random_range(0.05..1.5) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                    v[(k + 2) % 3] =
                        rng.random_range(0.05..1.5) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                    Obstacle::plate_from_corners(
                        [c0, c0 + u, c0 + u + v, c0 + v],
                        rng.random_range(0.001..0.05),
                    )
                    .unwrap()
                }
                0 => Obstacle::sphere(pt(rng, 1.0), rng.random_range(0.01..0.3)).unwrap(),
                1 => {
                    let a = pt(rng, 1.0);
                    // Long, short and zero-length capsules.
                    let b = match rng.random_range(0..3) {
                        0 => a,
                        1 => a + pt(rng, 1e-3).coords,
                        _ => pt(rng, 2.0),
                    };
                    Obstacle::capsule(a, b, rng.random_range(0.01..0.3)).unwrap()
                }
                2 | 3 => loop {
                    let (a, b, c) = (pt(rng, 1.0), pt(rng, 1.5), pt(rng, 1.5));
                    if (b - a).cross(&(c - a)).norm() > 1e-3 {
                        break Obstacle::plate_from_three_points(
                            a,
                            b,
                            c,
                            rng.random_range(0.001..0.05),
                        )
                        .unwrap();
                    }
                },
                4 => Obstacle::cuboid(
                    Pose::from_parts(
                        nalgebra::Translation3::from(pt(rng, 1.0).coords),
                        nalgebra::Rotation3::from_euler_angles(
                            rng.random_range(-3.0..3.0),
                            rng.random_range(-3.0..3.0),
                            rng.random_range(-3.0..3.0),
                        ),
                    ),
                    V3::new(
                        rng.random_range(0.02..0.4),
                        rng.random_range(0.02..0.4),
                        rng.random_range(0.02..0.4),
                    ),
                )
                .unwrap(),
                _ => {
                    let c = pt(rng, 1.0);
                    let ps: Vec<P3> = (0..6).map(|_| c + pt(rng, 0.3).coords).collect();
                    Obstacle::convex_hull(&ps).unwrap()
                }
            })
            .collect()
    }

    fn random_segment(rng: &mut impl Rng) -> (P3, P3) {
        let a = P3::new(
            rng.random_range(-1.5..1.5),
            rng.random_range(-1.5..1.5),
            rng.random_range(-1.5..1.5),
        );
        let b = match rng.random_range(0..4) {
            0 => a,
            1 => a + V3::new(1e-7, -2e-7, 0.0),
            _ => P3::new(
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
            ),
        };
        (a, b)
    }

    /// Every lower bound lies below the exact distance (within the pruning slack), and is
    /// tight for spheres.
    #[test]
    fn lower_bounds_are_lower_bounds() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..300 {
            let scene = Scene::new(random_scene(&mut rng, 8)).unwrap();
            for _ in 0..50 {
                let (a, b) = random_segment(&mut rng);
                for (k, o) in scene.obstacles().iter().enumerate() {
                    let d = o.proximity(&a, &b).distance;
                    let lb = scene.lower_bound(k, &a, &b);
                    assert!(lb <= d + 1e-12, "obstacle {o:?}: bound {lb} > distance {d}");
                    if let Obstacle::Sphere(_) = o {
                        assert!((lb - d).abs() < 1e-12);
                    }
                }
            }
        }
        // Non-finite segments: no bound.
        let scene = Scene::new(random_scene(&mut rng, 3)).unwrap();
        let nan = P3::new(f64::NAN, 0.0, 0.0);
        assert_eq!(scene.lower_bound(0, &nan, &P3::origin()), f64::NEG_INFINITY);
    }

    /// `closest_of_segments` and `closest` give the brute-force minimum (the same value and
    /// the same pair up to exact ties), for up to 20 segments (20 takes the per-segment path).
    #[test]
    fn closest_of_segments_equals_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for case in 0..400 {
            let scene = Scene::new(random_scene(&mut rng, 1 + case % 13)).unwrap();
            let n = 1 + case % 20;
            let segs: Vec<(P3, P3, f64)> = (0..n)
                .map(|_| {
                    let (a, b) = random_segment(&mut rng);
                    (a, b, rng.random_range(0.0..0.1))
                })
                .collect();
            let mut brute = (f64::INFINITY, usize::MAX, usize::MAX);
            for (i, (a, b, r)) in segs.iter().enumerate() {
                for (k, o) in scene.obstacles().iter().enumerate() {
                    let d = o.proximity(a, b).distance - r;
                    if d < brute.0 {
                        brute = (d, i, k);
                    }
                }
                let single = scene
                    .obstacles()
                    .iter()
                    .map(|o| o.proximity(a, b).distance)
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(
                    scene.closest(a, b, f64::INFINITY).unwrap().1.distance,
                    single
                );
            }
            let (i, k, p) = scene.closest_of_segments(n, |i| segs[i]).unwrap();
            assert_eq!(p.distance - segs[i].2, brute.0, "case {case}");
            assert!((i, k) == (brute.1, brute.2) || p.distance - segs[i].2 == brute.0);
            assert_eq!(p, scene.obstacles()[k].proximity(&segs[i].0, &segs[i].1));
        }
    }
}
