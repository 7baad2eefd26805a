//! Cheap per-obstacle lower bounds on the segment distance, evaluated for four segments at
//! once, that let [`Scene`](super::Scene) skip far obstacles without changing its minimum.

use super::lanes::{
    csub_l, dot_cl, dot_l, sub_cscaled_l, sub_l, sub_scaled_l, SegmentLanes, A3, LANES, V,
};
use super::shapes::{BoundingSphere, Capsule, Obstacle};
use nalgebra::Point3;

type P3 = Point3<f64>;

/// Slack (metres) added to every pruning lower bound so that round-off never prunes the
/// true minimiser: pruning gives the same minimum as a brute-force loop.
pub(super) const PRUNE_SLACK: f64 = 1e-9;

/// Data of a cheap lower bound on [`Obstacle::proximity`]`(a, b).distance` (exact up to
/// round-off, which [`PRUNE_SLACK`] covers).
#[derive(Debug, Clone, Copy)]
pub(super) enum LowerBound {
    /// Distance from the segment to the point `c`, minus `radius` (a sphere: exact; a very
    /// short capsule: its midpoint, radius grown by its half length).
    Point { c: A3, radius: f64 },
    /// A capsule whose core is {p0 + z u : z ∈ [z0, z1]} (u unit, p0 ⊥ u). For segment points
    /// s and core points c, |s − c|² = |s⊥ − p0|² + (u·s − z)², so the squared core distance is
    /// at least min |s⊥ − p0|² (the distance of p0 to the projected segment, a point–segment
    /// distance) plus the least squared gap between [u·a, u·b] and [z0, z1]; minus `radius`.
    Axis {
        u: A3,
        p0: A3,
        z0: f64,
        z1: f64,
        radius: f64,
    },
    /// A capsule whose axis is the world axis `k` (up to sign): core {c : c_k ∈ [z0, z1],
    /// (c_i, c_j) = p0} with (i, j) the other two axes. As `Axis` in world coordinates: the
    /// distance of p0 to the segment's projection on the (i, j) plane, combined with the gap
    /// between [min, max] of the segment's k coordinate and [z0, z1]; minus `radius`.
    AxisAligned {
        ijk: [usize; 3],
        p0: [f64; 2],
        z0: f64,
        z1: f64,
        radius: f64,
    },
    /// A plate whose parallelogram is an axis-aligned rectangle (edges along world axes): the
    /// box [lo, hi] (zero thickness along the normal) contains it; as `Flat` with the world
    /// axes (the projections are the coordinates, no products).
    Aabb { lo: A3, hi: A3, radius: f64 },
    /// A plate: its parallelogram lies in the flat oriented box (orthonormal `axes`, centre
    /// coordinates `offsets` = axis·centre, `half` extents, `half[2]` ≈ 0 along the normal).
    /// The squared distance of a segment to a box is at least the sum over the axes of the
    /// squared gap between the segment's and the box's projections; minus `radius` (e_p).
    Flat {
        axes: [A3; 3],
        offsets: A3,
        half: A3,
        radius: f64,
    },
    /// A box (its own axes, as `Flat`), whose distance is negative when overlapping: when no
    /// gap separates the projections, the bounding-sphere bound.
    Solid {
        axes: [A3; 3],
        offsets: A3,
        half: A3,
    },
    /// The bounding-sphere bound |m − c| − h − R (m, h: segment midpoint and half length).
    Ball,
    /// No bound (absurdly large coordinates): always evaluated exactly.
    None,
}

/// Σ_j gap_j² of the projections of the segments and of the box on the three axes.
#[inline(always)]
fn box_gaps2(s: &SegmentLanes, axes: &[A3; 3], offsets: &A3, half: &A3) -> V {
    let mut g2 = V::splat(0.0);
    for j in 0..3 {
        let sa = dot_cl(&axes[j], &s.a) - offsets[j];
        let sb = dot_cl(&axes[j], &s.b) - offsets[j];
        let g = (sa.min(sb) - half[j])
            .max(V::splat(-half[j]) - sa.max(sb))
            .max(V::splat(0.0));
        g2 = g2 + g * g;
    }
    g2
}

#[inline(always)]
fn ball_bound(s: &SegmentLanes, bs: &BoundingSphere) -> V {
    let w = csub_l(&bs.center.coords.into(), &s.m);
    dot_l(&w, &w).sqrt() - s.h - bs.radius
}

/// The capsule bounds (`Axis`, `AxisAligned` or `Point`) of the core segment [a, b] grown by
/// `radius`.
fn capsule_bound(c: &Capsule) -> LowerBound {
    let w = c.b - c.a;
    let len = w.norm();
    // Exactly along a world axis: the other two coordinates of a and b agree.
    let along: Vec<usize> = (0..3).filter(|&j| w[j] != 0.0).collect();
    if along.len() == 1 {
        let k = along[0];
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        return LowerBound::AxisAligned {
            ijk: [i, j, k],
            p0: [c.a[i], c.a[j]],
            z0: c.a[k].min(c.b[k]),
            z1: c.a[k].max(c.b[k]),
            radius: c.radius,
        };
    }
    if len > 1e-100 {
        let u = w / len;
        let z0 = u.dot(&c.a.coords);
        let z1 = u.dot(&c.b.coords);
        LowerBound::Axis {
            u: u.into(),
            p0: (c.a.coords - u * z0).into(),
            z0: z0.min(z1),
            z1: z0.max(z1),
            radius: c.radius,
        }
    } else {
        LowerBound::Point {
            c: nalgebra::center(&c.a, &c.b).coords.into(),
            radius: c.radius + 0.5 * len,
        }
    }
}

impl LowerBound {
    pub(super) fn of(o: &Obstacle, bs: &BoundingSphere) -> LowerBound {
        if !(bs.center.coords.amax() < 1e100 && bs.radius < 1e100) {
            return LowerBound::None;
        }
        match o {
            Obstacle::Sphere(s) => LowerBound::Point {
                c: s.center.coords.into(),
                radius: s.radius,
            },
            Obstacle::Capsule(c) => capsule_bound(c),
            // The cylinder lies inside its capsule.
            Obstacle::Cylinder(c) => capsule_bound(&c.capsule()),
            Obstacle::Plate(p)
                if [p.u, p.v]
                    .iter()
                    .all(|e| e.iter().filter(|&&x| x != 0.0).count() == 1) =>
            {
                // Edges along world axes: the corners' bounding box is the flat box.
                let cs = p.corners_exact();
                let margin = 1e-12 * p.u.norm().max(p.v.norm());
                let lo = [0, 1, 2]
                    .map(|j| cs.iter().map(|c| c[j]).fold(f64::INFINITY, f64::min) - margin);
                let hi = [0, 1, 2]
                    .map(|j| cs.iter().map(|c| c[j]).fold(f64::NEG_INFINITY, f64::max) + margin);
                LowerBound::Aabb {
                    lo,
                    hi,
                    radius: p.half_thickness,
                }
            }
            Obstacle::Plate(p) => {
                let axes = [p.e1, p.e2, p.normal];
                let center = p.obb_center;
                let mut half = [0.0f64; 3];
                for c in p.corners_exact() {
                    let w = c - center;
                    for j in 0..3 {
                        half[j] = half[j].max(w.dot(&axes[j]).abs());
                    }
                }
                // Round-off margin: the box must contain the whole parallelogram.
                let margin = 1e-12 * p.u.norm().max(p.v.norm());
                LowerBound::Flat {
                    axes: axes.map(Into::into),
                    offsets: axes.map(|e| e.dot(&center.coords)),
                    half: half.map(|x| x + margin),
                    radius: p.half_thickness,
                }
            }
            Obstacle::Box(x) => {
                // In the box frame (where the distance is computed) the box coordinates of a
                // point p are Rᵀ (p − t), i.e. column_j · p − column_j · t.
                let r = x.pose.rotation.matrix();
                let axes = [0, 1, 2].map(|j| r.column(j).into_owned());
                let t = x.pose.translation.vector;
                let he = x.half_extents;
                LowerBound::Solid {
                    axes: axes.map(Into::into),
                    offsets: axes.map(|e| e.dot(&t)),
                    half: [0, 1, 2].map(|j| he[j] * (1.0 + 1e-12)),
                }
            }
            Obstacle::ConvexHull(_) | Obstacle::Mesh(_) => LowerBound::Ball,
        }
    }

    /// A finer bound than [`LowerBound::eval`] for one segment, for the flat boxes (plates):
    /// the least of the box-gap bounds of the segment's four quarters (every point of the
    /// segment lies in one of them; each quarter's projections are narrower, so its gaps are
    /// wider); −∞ for the other obstacles (NaN for non-finite segments: never prunes).
    #[inline]
    pub(super) fn refined(&self, a: &P3, b: &P3) -> f64 {
        // Projections of a and b on the box axes and the box intervals.
        let (sa, sb, lo, hi, radius) = match self {
            LowerBound::Aabb { lo, hi, radius } => {
                (a.coords.into(), b.coords.into(), *lo, *hi, *radius)
            }
            LowerBound::Flat {
                axes,
                offsets,
                half,
                radius,
            } => {
                let pa: A3 = std::array::from_fn(|j| {
                    axes[j][0] * a[0] + axes[j][1] * a[1] + axes[j][2] * a[2] - offsets[j]
                });
                let pb: A3 = std::array::from_fn(|j| {
                    axes[j][0] * b[0] + axes[j][1] * b[1] + axes[j][2] * b[2] - offsets[j]
                });
                (pa, pb, half.map(|h| -h), *half, *radius)
            }
            _ => return f64::NEG_INFINITY,
        };
        let sa: A3 = sa;
        let sb: A3 = sb;
        const PIECES: usize = 4;
        let mut least = f64::INFINITY;
        for q in 0..PIECES {
            let (t0, t1) = (q as f64 / PIECES as f64, (q + 1) as f64 / PIECES as f64);
            let mut g2 = 0.0;
            for j in 0..3 {
                let w = sb[j] - sa[j];
                let (x0, x1) = (sa[j] + w * t0, sa[j] + w * t1);
                let g = (x0.min(x1) - hi[j]).max(lo[j] - x0.max(x1)).max(0.0);
                g2 += g * g;
            }
            least = least.min(g2);
        }
        least.sqrt() - radius
    }

    /// The lower bound for each lane's segment (`bs`: the obstacle's bounding sphere).
    #[inline(always)]
    pub(super) fn eval(&self, s: &SegmentLanes, bs: &BoundingSphere) -> V {
        match self {
            LowerBound::Point { c, radius } => {
                let w = csub_l(c, &s.a);
                let t = (dot_l(&w, &s.d) * s.inv_dd).unit_clamp();
                let e = sub_scaled_l(&w, &s.d, t);
                dot_l(&e, &e).sqrt() - *radius
            }
            LowerBound::Axis {
                u,
                p0,
                z0,
                z1,
                radius,
            } => {
                let (za, zb) = (dot_cl(u, &s.a), dot_cl(u, &s.b));
                let gap = (za.min(zb) - *z1)
                    .max(V::splat(*z0) - za.max(zb))
                    .max(V::splat(0.0));
                let pa = sub_cscaled_l(&s.a, u, za);
                let dp = sub_l(&sub_cscaled_l(&s.b, u, zb), &pa);
                let w = csub_l(p0, &pa);
                // |dp| < 1e-100: the projected segment is a point (t arbitrary in [0, 1]).
                let t = (dot_l(&w, &dp) / dot_l(&dp, &dp).max(V::splat(1e-200))).unit_clamp();
                let e = sub_scaled_l(&w, &dp, t);
                (dot_l(&e, &e) + gap * gap).sqrt() - *radius
            }
            LowerBound::AxisAligned {
                ijk: [i, j, k],
                p0,
                z0,
                z1,
                radius,
            } => {
                let (i, j, k) = (*i, *j, *k);
                let gap = (s.lo[k] - *z1)
                    .max(V::splat(*z0) - s.hi[k])
                    .max(V::splat(0.0));
                let (wi, wj) = (V::splat(p0[0]) - s.a[i], V::splat(p0[1]) - s.a[j]);
                let (di, dj) = (s.d[i], s.d[j]);
                let t =
                    ((wi * di + wj * dj) / (di * di + dj * dj).max(V::splat(1e-200))).unit_clamp();
                let (ei, ej) = (wi - di * t, wj - dj * t);
                (ei * ei + ej * ej + gap * gap).sqrt() - *radius
            }
            LowerBound::Aabb { lo, hi, radius } => {
                let mut g2 = V::splat(0.0);
                for j in 0..3 {
                    let g = (s.lo[j] - hi[j])
                        .max(V::splat(lo[j]) - s.hi[j])
                        .max(V::splat(0.0));
                    g2 = g2 + g * g;
                }
                g2.sqrt() - *radius
            }
            LowerBound::Flat {
                axes,
                offsets,
                half,
                radius,
            } => box_gaps2(s, axes, offsets, half).sqrt() - *radius,
            LowerBound::Solid {
                axes,
                offsets,
                half,
            } => {
                let g2 = box_gaps2(s, axes, offsets, half);
                let ball = ball_bound(s, bs);
                let sep = g2.sqrt().max(ball);
                let mut r = ball;
                for l in 0..LANES {
                    if g2.0[l] > 0.0 {
                        r.0[l] = sep.0[l];
                    }
                }
                r
            }
            LowerBound::Ball => ball_bound(s, bs),
            LowerBound::None => V::splat(f64::NEG_INFINITY),
        }
    }
}
