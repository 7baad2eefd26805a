//! Four robot segments at a time: a 4-lane f64 type whose element-wise operations compile to
//! SIMD instructions, and the per-segment quantities the pruning lower bounds need.

use nalgebra::Point3;

type P3 = Point3<f64>;

pub(super) type A3 = [f64; 3];

/// Segments are processed in groups of LANES (vectorised loops over one obstacle).
pub(super) const LANES: usize = 4;

/// LANES values, one per segment of a group; the element-wise operations compile to SIMD
/// instructions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct V(pub(super) [f64; LANES]);

impl V {
    #[inline(always)]
    pub(super) fn splat(x: f64) -> V {
        V([x; LANES])
    }
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // one loop over the lanes of three arrays
    fn map2(self, o: V, f: impl Fn(f64, f64) -> f64) -> V {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = f(self.0[l], o.0[l]);
        }
        V(r)
    }
    /// Element-wise minimum (one instruction: the bounds never see NaN, see
    /// [`SegmentLanes::of`]).
    #[inline(always)]
    pub(super) fn min(self, o: V) -> V {
        self.map2(o, |a, b| if a < b { a } else { b })
    }
    #[inline(always)]
    pub(super) fn max(self, o: V) -> V {
        self.map2(o, |a, b| if a > b { a } else { b })
    }
    #[inline(always)]
    pub(super) fn sqrt(self) -> V {
        V(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    pub(super) fn unit_clamp(self) -> V {
        self.max(V::splat(0.0)).min(V::splat(1.0))
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl std::ops::$tr for V {
            type Output = V;
            #[inline(always)]
            fn $f(self, o: V) -> V {
                self.map2(o, |a, b| a $op b)
            }
        }
        impl std::ops::$tr<f64> for V {
            type Output = V;
            #[inline(always)]
            fn $f(self, o: f64) -> V {
                self.map2(V::splat(o), |a, b| a $op b)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

/// A 3-vector of lanes.
pub(super) type V3L = [V; 3];

#[inline(always)]
pub(super) fn dot_l(x: &V3L, y: &V3L) -> V {
    x[0] * y[0] + x[1] * y[1] + x[2] * y[2]
}

/// c · x for a constant vector c.
#[inline(always)]
pub(super) fn dot_cl(c: &A3, x: &V3L) -> V {
    x[0] * c[0] + x[1] * c[1] + x[2] * c[2]
}

/// c − x for a constant vector c.
#[inline(always)]
pub(super) fn csub_l(c: &A3, x: &V3L) -> V3L {
    [
        V::splat(c[0]) - x[0],
        V::splat(c[1]) - x[1],
        V::splat(c[2]) - x[2],
    ]
}

/// x − y s.
#[inline(always)]
pub(super) fn sub_scaled_l(x: &V3L, y: &V3L, s: V) -> V3L {
    [x[0] - y[0] * s, x[1] - y[1] * s, x[2] - y[2] * s]
}

/// x − c s for a constant vector c.
#[inline(always)]
pub(super) fn sub_cscaled_l(x: &V3L, c: &A3, s: V) -> V3L {
    [x[0] - s * c[0], x[1] - s * c[1], x[2] - s * c[2]]
}

#[inline(always)]
pub(super) fn sub_l(x: &V3L, y: &V3L) -> V3L {
    [x[0] - y[0], x[1] - y[1], x[2] - y[2]]
}

/// LANES robot segments [a, b] with the quantities the lower bounds need, one lane each.
#[derive(Debug, Clone, Copy)]
pub(super) struct SegmentLanes {
    pub(super) a: V3L,
    pub(super) b: V3L,
    /// b − a.
    pub(super) d: V3L,
    /// 1 / max(|b − a|², 1e-200).
    pub(super) inv_dd: V,
    /// Midpoint and half length.
    pub(super) m: V3L,
    pub(super) h: V,
    /// Per world coordinate, min and max of a and b (the segment's bounding box).
    pub(super) lo: V3L,
    pub(super) hi: V3L,
}

impl SegmentLanes {
    /// Lane `l` holds segment `ends[l]`; also returns per lane whether the bounds apply to it:
    /// false for non-finite or absurdly large coordinates (its pairs are then evaluated
    /// exactly). With |a|, |b| < 1e100 every bound is finite (no NaN), and its round-off
    /// stays far below [`PRUNE_SLACK`](super::bounds::PRUNE_SLACK) for coordinates up to
    /// 1e5 m.
    #[inline(always)]
    pub(super) fn of(ends: &[(P3, P3); LANES]) -> (SegmentLanes, [bool; LANES]) {
        let coord = |f: &dyn Fn(&(P3, P3)) -> f64| V(std::array::from_fn(|l| f(&ends[l])));
        let a: V3L = std::array::from_fn(|j| coord(&|e| e.0[j]));
        let b: V3L = std::array::from_fn(|j| coord(&|e| e.1[j]));
        let d = sub_l(&b, &a);
        let dd = dot_l(&d, &d);
        let m: V3L = std::array::from_fn(|j| (a[j] + b[j]) * 0.5);
        let lo: V3L = std::array::from_fn(|j| a[j].min(b[j]));
        let hi: V3L = std::array::from_fn(|j| a[j].max(b[j]));
        // A segment shorter than 1e-100 m is a point (t is then arbitrary in [0, 1]).
        let inv_dd = V::splat(1.0) / dd.max(V::splat(1e-200));
        let h = dd.sqrt() * 0.5;
        let (aa, bb) = (dot_l(&a, &a), dot_l(&b, &b));
        let bounded = std::array::from_fn(|l| aa.0[l] < 1e200 && bb.0[l] < 1e200);
        (
            SegmentLanes {
                a,
                b,
                d,
                inv_dd,
                m,
                h,
                lo,
                hi,
            },
            bounded,
        )
    }
}
