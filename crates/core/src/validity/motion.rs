//! The motion check of [`ValidityChecker`]: fast rejection, then conservative advancement per
//! link group and group pair (see the parent module's documentation).

use super::{nearest_first, ValidityChecker, ValidityData, MAX_MOTION_EVALUATIONS, SLACK};
use crate::collision::local_advance;
use crate::model::JointKind;

/// Joint-space length (radians) per bisection level of the fast rejection of
/// [`ValidityChecker::motion_valid`], and the configurations it tries (fractions of the
/// motion).
const PROBE_SPACING: f64 = 0.5;
const PROBES: [f64; 7] = [0.5, 0.25, 0.75, 0.125, 0.375, 0.625, 0.875];

/// How far beyond the predicted contact a probe looks (see [`ValidityChecker::motion_valid`]).
const PROBE_FACTOR: f64 = 1.5;

impl ValidityChecker {
    /// Validity of the joint-linear motion from `qa` to `qb`: both ends within the limits
    /// and every configuration of the motion clear by more than the margin, certified by
    /// conservative advancement (see the module documentation for the method and for the
    /// guarantee relative to [`crate::collision::motion_is_free`]). The end configuration is
    /// checked first, then configurations along the motion (its midpoint from 0.5 rad of
    /// joint-space length on, the quarter points from 1 rad, the eighths from 2 rad), which
    /// rejects most colliding motions at once. Rejects after [`MAX_MOTION_EVALUATIONS`];
    /// false for configurations of the wrong length or with non-finite values. Leaves the
    /// number of group evaluations in [`ValidityData::evaluations`].
    pub fn motion_valid(&self, data: &mut ValidityData, qa: &[f64], qb: &[f64]) -> bool {
        data.evaluations = 0;
        if !self.within_limits(qa) || !self.config_valid(data, qb) {
            return false;
        }
        let n = self.dof;
        for j in 0..n {
            data.dq[j] = qb[j] - qa[j];
        }
        // Fast rejection: configurations along the motion in bisection order, one level per
        // doubling of its length beyond PROBE_SPACING.
        let len = data.dq.iter().map(|d| d * d).sum::<f64>().sqrt();
        for (k, &sp) in PROBES.iter().enumerate() {
            let level = if k == 0 {
                1.0
            } else if k < 3 {
                2.0
            } else {
                4.0
            };
            if !(len >= PROBE_SPACING * level) {
                break;
            }
            for ((q, a), d) in data.q.iter_mut().zip(qa).zip(&data.dq) {
                *q = a + sp * d;
            }
            let q = std::mem::take(&mut data.q);
            let ok = self.config_valid(data, &q);
            data.q = q;
            if !ok {
                return false;
            }
        }
        let nm = self.moving.len();
        let nu = nm + self.units.len();
        for (k, tail) in data.seg_tail.chunks_exact_mut(n + 1).enumerate() {
            let r = &self.seg_rates[k * n..(k + 1) * n];
            tail[n] = 0.0;
            for j in (0..n).rev() {
                tail[j] = tail[j + 1] + r[j] * data.dq[j].abs();
            }
        }
        for u in 0..nu {
            let v = if u < nm {
                let g = self.moving[u];
                let r = &self.rates[g * n..(g + 1) * n];
                r.iter()
                    .zip(&data.dq)
                    .map(|(r, d)| r * d.abs())
                    .sum::<f64>()
            } else {
                let p = &self.units[u - nm];
                let ra = &self.rates[p.ga * n..(p.ga + 1) * n];
                let rb = &self.rates[p.gb * n..(p.gb + 1) * n];
                (p.j0..n)
                    .map(|j| (ra[j] + rb[j]) * data.dq[j].abs())
                    .sum::<f64>()
            };
            data.speed[u] = v;
            data.frontier[u] = 0.0;
            data.last[u] = (f64::NAN, f64::NAN);
            data.probed[u] = f64::INFINITY;
        }
        let mut s_fk = f64::NAN;
        loop {
            // The unit whose certified stretch ends first.
            let mut u = usize::MAX;
            let mut s = f64::INFINITY;
            for (k, &f) in data.frontier[..nu].iter().enumerate() {
                if f < s {
                    s = f;
                    u = k;
                }
            }
            if u == usize::MAX {
                return true;
            }
            data.evaluations += 1;
            if data.evaluations > MAX_MOTION_EVALUATIONS {
                return false;
            }
            if s != s_fk {
                self.forward_at(data, qa, s);
                s_fk = s;
            }
            let Some((b, next)) = self.advance(data, u, s) else {
                return false;
            };
            // The frames at s are computed: every other unit due before u's new frontier is
            // evaluated here too, which spares the kinematics of its own frontier.
            let horizon = next.min(1.0);
            for k in 0..nu {
                if k == u || !(data.frontier[k] < horizon) {
                    continue;
                }
                data.evaluations += 1;
                let Some((_, nk)) = self.advance(data, k, s) else {
                    return false;
                };
                if nk >= 1.0 {
                    data.frontier[k] = f64::INFINITY;
                } else if nk > data.frontier[k] {
                    data.frontier[k] = nk;
                }
            }
            if next >= 1.0 {
                data.frontier[u] = f64::INFINITY;
                continue;
            } else if next > s {
                data.frontier[u] = next;
            } else {
                // No progress in floating point: give up.
                return false;
            }
            // Approaching: each time the gap has halved, probe where the observed approach
            // rate predicts contact.
            let (s0, b0) = data.last[u];
            data.last[u] = (s, b);
            let gap = b - self.margin;
            if b < b0 && gap <= 0.5 * data.probed[u] {
                let rate = (b0 - b) / (s - s0);
                let sp = s + PROBE_FACTOR * gap / rate;
                if sp > next && sp < 1.0 {
                    data.probed[u] = gap;
                    data.evaluations += 1;
                    self.forward_at(data, qa, sp);
                    s_fk = sp;
                    let m = self.margin;
                    if !(self.eval_unit(data, u, m, m) > m) {
                        return false;
                    }
                }
            }
        }
    }

    /// Unit `u` evaluated at `s` (frames computed there): the least clearance it found and
    /// the end of the stretch it certifies; `None` when a clearance violates the margin.
    ///
    /// The stretch is the least safe advance of its members (segments against obstacles, or
    /// segment pairs), each by its own speed bound: a member at clearance c with speed bound
    /// v is clear for (c − margin) / v. A member is evaluated only if a lower bound on its
    /// clearance (the group's bounding sphere, the scene's bound of a capsule, a segment
    /// against the other group's sphere) over the unit's speed bound, an upper bound of its
    /// own, could shorten the stretch.
    #[inline]
    fn advance(&self, data: &mut ValidityData, u: usize, s: f64) -> Option<(f64, f64)> {
        let rest = 1.0 - s;
        let (least, pruned, mut step) = if u < self.moving.len() {
            self.group_advance(data, u, rest)?
        } else {
            self.pair_advance(data, u, rest)?
        };
        if step < rest {
            step = step.max(self.group_local_advance(data, u, least.min(pruned)));
        }
        let next = if step >= rest {
            f64::INFINITY
        } else {
            s + step
        };
        Some((if least.is_finite() { least } else { pruned }, next))
    }

    /// Speed bound of checker segment `k` along the motion (joints from `j0` on).
    #[inline]
    fn seg_speed(&self, data: &ValidityData, k: usize, j0: usize) -> f64 {
        data.seg_tail[k * (self.dof + 1) + j0]
    }

    /// [`local_advance`] of unit `u` at clearance bound `d`, for the group that moves (a
    /// moving group from the base on, or a pair's group of the higher frame relative to the
    /// other's) through its bounding sphere; 0 for groups spanning frames.
    #[inline]
    fn group_local_advance(&self, data: &mut ValidityData, u: usize, d: f64) -> f64 {
        let nm = self.moving.len();
        let (g, j0) = if u < nm {
            (self.moving[u], 0)
        } else {
            let p = &self.units[u - nm];
            match (self.groups[p.ga].frame, self.groups[p.gb].frame) {
                (Some(fa), Some(fb)) if fa <= fb => (p.gb, fa),
                (Some(_), Some(fb)) => (p.ga, fb),
                _ => return 0.0,
            }
        };
        let gr = &self.groups[g];
        let Some(f) = gr.frame else { return 0.0 };
        let n = self.dof;
        let c = Self::world_point(data, f, &gr.center).coords;
        local_advance(
            d - self.margin,
            [&c, &c],
            gr.axis_radius,
            j0.min(n)..f.min(n),
            &self.rates[g * n..(g + 1) * n],
            &data.dq,
            |j| {
                (self.joints[j].kind == JointKind::Revolute)
                    .then(|| (data.pos[j + 1], data.rot[j + 1].column(2).into_owned()))
            },
        )
    }

    /// The least safe advance `d − margin` over `v`, ∞ for a member that does not move.
    #[inline(always)]
    fn clear_for(&self, d: f64, v: f64) -> f64 {
        if v > 0.0 {
            (d - self.margin) / v
        } else {
            f64::INFINITY
        }
    }

    /// [`Self::advance`] of moving group unit `u`, at most `rest`: branch and bound over the
    /// obstacles, the one that set the stretch at the unit's last evaluation first.
    fn group_advance(
        &self,
        data: &mut ValidityData,
        u: usize,
        rest: f64,
    ) -> Option<(f64, f64, f64)> {
        let g = self.moving[u];
        let gr = &self.groups[g];
        let vg = data.speed[u];
        let m = self.margin;
        let no = self.shapes.len();
        let first = data.nearest[u];
        let mut best = rest;
        // Least clearance computed, and least bound of what was pruned.
        let (mut least, mut pruned) = (f64::INFINITY, f64::INFINITY);
        let multi = gr.end - gr.first > 1;
        for i in 0..no {
            let o = nearest_first(first, i);
            // A lower bound on every member's clearance to o.
            let mut coarse = f64::NEG_INFINITY;
            if multi {
                let (c, r) = self.center(data, g);
                coarse = self.point_lower(o, &c) - r - SLACK;
                if coarse > m && self.clear_for(coarse, vg) >= best {
                    pruned = pruned.min(coarse);
                    continue;
                }
            }
            self.segments(data, g);
            for k in gr.first..gr.end {
                let seg = &self.segs[k];
                let v = self.seg_speed(data, k, 0);
                if coarse > m && self.clear_for(coarse, v) >= best {
                    pruned = pruned.min(coarse);
                    continue;
                }
                let (a, b) = data.world[k];
                let d = if seg.sphere {
                    self.point_exact(o, &a) - seg.radius - SLACK
                } else {
                    let lb = self.scene.lower_bounds_of(o, &data.query[k])[0] - seg.radius - SLACK;
                    if lb > m && self.clear_for(lb, v) >= best {
                        pruned = pruned.min(lb);
                        continue;
                    }
                    self.scene.obstacles()[o].proximity(&a, &b).distance - seg.radius - SLACK
                };
                if !(d > m) {
                    data.nearest[u] = o;
                    return None;
                }
                least = least.min(d);
                let t = self.clear_for(d, v);
                if t < best {
                    best = t;
                    data.nearest[u] = o;
                }
            }
        }
        Some((least, pruned, best))
    }

    /// [`Self::advance`] of pair unit `u`, at most `rest`.
    fn pair_advance(
        &self,
        data: &mut ValidityData,
        u: usize,
        rest: f64,
    ) -> Option<(f64, f64, f64)> {
        let p = &self.units[u - self.moving.len()];
        let vu = data.speed[u];
        let m = self.margin;
        let (ca, ra) = self.center(data, p.ga);
        let (cb, rb) = self.center(data, p.gb);
        let coarse = (ca - cb).norm() - ra - rb - SLACK;
        if coarse > m && self.clear_for(coarse, vu) >= rest {
            return Some((f64::INFINITY, coarse, rest));
        }
        self.segments(data, p.ga);
        self.segments(data, p.gb);
        let n = self.dof;
        // Group b's speed bound from j0 on, an upper bound of each of its segments'.
        let rb_rates = &self.rates[p.gb * n + p.j0..(p.gb + 1) * n];
        let vb: f64 = rb_rates
            .iter()
            .zip(&data.dq[p.j0..])
            .map(|(r, d)| r * d.abs())
            .sum();
        let mut best = rest;
        let (mut least, mut pruned) = (f64::INFINITY, f64::INFINITY);
        // Pairs sorted by their first segment: a segment far from the other group's sphere
        // skips all its pairs.
        for (i, run) in self.pair_runs(p) {
            let vi = self.seg_speed(data, i, p.j0);
            if run.len() > 1 {
                let far = self.segment_sphere(data, i, &cb, rb) - SLACK;
                if far > m && self.clear_for(far, vi + vb) >= best {
                    pruned = pruned.min(far);
                    continue;
                }
            }
            for kk in run {
                let j = self.pairs[kk].1;
                let d = self.pair_distance(data, i, j) - SLACK;
                if !(d > m) {
                    return None;
                }
                least = least.min(d);
                best = best.min(self.clear_for(d, vi + self.seg_speed(data, j, p.j0)));
            }
        }
        Some((least, pruned, best))
    }
}
