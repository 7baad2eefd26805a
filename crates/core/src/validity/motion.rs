//! The motion check of [`ValidityChecker`]: fast rejection, then conservative advancement per
//! link group and group pair (see the parent module's documentation).

use super::{ValidityChecker, ValidityData, MAX_MOTION_EVALUATIONS, SLACK};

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

    /// Unit `u` evaluated at `s` (frames computed there): its clearance bound and the end of
    /// the stretch it certifies; `None` when the bound violates the margin.
    #[inline]
    fn advance(&self, data: &mut ValidityData, u: usize, s: f64) -> Option<(f64, f64)> {
        let stop = self.margin + SLACK;
        let v = data.speed[u];
        // A bound of at least this keeps the unit clear for the rest of the motion.
        let need = stop + v * (1.0 - s);
        let b = self.eval_unit(data, u, need, stop) - SLACK;
        if !(b > self.margin) {
            return None;
        }
        let next = if v > 0.0 {
            s + (b - self.margin) / v
        } else {
            f64::INFINITY
        };
        Some((b, next))
    }
}
