//! RRT-Connect in joint space (Kuffner & LaValle 2000), the front end of pumaga's planners
//! for the problems the thesis' workspace grid cannot serve: start and goal anywhere, IK
//! branch changes, any robot.
//!
//! Two trees grow from C^i and C^f: each iteration samples a configuration uniformly within
//! the joint limits, extends one tree toward it by at most [`RrtParams::range`] (a step
//! accepted only if the whole joint-linear motion is certified free by
//! [`ValidityChecker::motion_valid`]), then greedily connects the other tree to the new
//! configuration; the trees swap roles every iteration. The path found is then shortened
//! ([`shorten`]): redundant waypoints are dropped and random shortcuts between points on the
//! path are taken while they are free and shorter in joint space.
//!
//! Every motion the search accepts clears the obstacles by more than the checker's margin,
//! which the final verification ([`crate::result::verify_path`], conservative motion
//! check) accepts by construction. Deterministic: each attempt draws from its own ChaCha8
//! stream seeded by (seed, attempt); [`RrtParams::attempts`] attempts run in parallel and
//! the shortest shortened path is kept, so the result does not depend on the thread count.

use crate::control::RunControl;
use crate::engine::GaRng;
use crate::method::Method;
use crate::problem::PlanningProblem;
use crate::result::{verified_path_result, PlanResult};
use pumaga_core::validity::{ValidityChecker, ValidityData};
use pumaga_core::{Error, Result};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Parameters of RRT-Connect and of the path shortening.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RrtParams {
    /// Longest extension step, radians (Euclidean in joint space); default 1 rad. `None`: a
    /// fifth of the diagonal of the joint-limit box (OMPL's default range, 2.6 rad on a
    /// Panda, 6.2 rad on a UR5: long steps that are mostly blocked in clutter).
    pub range: Option<f64>,
    /// Samples one attempt may draw before it gives up.
    pub max_samples: usize,
    /// Independent seeded attempts, run in parallel; the shortest shortened path is kept.
    pub attempts: usize,
    /// Random shortcut trials of the path shortening.
    pub shortcut_trials: usize,
    /// A shortcut is tried only if it would shorten the path by at least this fraction of
    /// its length: once the path is nearly taut, the motion checks of ever smaller gains
    /// would cost most of the shortening.
    pub shortcut_min_gain: f64,
}

impl Default for RrtParams {
    fn default() -> Self {
        RrtParams {
            range: Some(1.0),
            max_samples: 100_000,
            attempts: 2,
            shortcut_trials: 200,
            shortcut_min_gain: 1e-3,
        }
    }
}

impl RrtParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if let Some(r) = self.range {
            if !(r.is_finite() && r > 0.0) {
                return Err(Error::invalid(
                    "range",
                    r,
                    "must be a positive number of radians",
                ));
            }
        }
        if self.max_samples == 0 {
            return Err(Error::invalid("max_samples", 0, "must be positive"));
        }
        if self.attempts == 0 {
            return Err(Error::invalid("attempts", 0, "must be positive"));
        }
        let g = self.shortcut_min_gain;
        if !(g.is_finite() && (0.0..1.0).contains(&g)) {
            return Err(Error::invalid(
                "shortcut_min_gain",
                g,
                "must be a fraction of the path length in [0, 1)",
            ));
        }
        Ok(())
    }
}

/// A path found by one attempt, and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct RrtPath {
    /// Waypoints from C^i to C^f, every motion between them certified free.
    pub q: Vec<Vec<f64>>,
    /// The same path before shortening.
    pub raw: Vec<Vec<f64>>,
    /// Seconds from the start of the attempt to its first path.
    pub t_first: f64,
    /// Samples drawn.
    pub samples: usize,
}

/// What every attempt of a search did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RrtReport {
    /// The shortest shortened path of all attempts, if any found one.
    pub best: Option<RrtPath>,
    /// Seconds from the start of the search to the first path of any attempt.
    pub t_first: Option<f64>,
    /// Samples drawn by all attempts.
    pub samples: usize,
    /// Attempts that found a path.
    pub solved_attempts: usize,
    /// Attempts made.
    pub attempts: usize,
}

/// Euclidean joint-space length of a waypoint sequence, radians.
pub fn joint_length(q: &[Vec<f64>]) -> f64 {
    q.windows(2).map(|w| dist(&w[0], &w[1])).sum()
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// One tree: configurations stored row by row, and their parents.
struct Tree {
    dof: usize,
    q: Vec<f64>,
    parent: Vec<u32>,
}

impl Tree {
    fn new(root: &[f64]) -> Tree {
        Tree {
            dof: root.len(),
            q: root.to_vec(),
            parent: vec![u32::MAX],
        }
    }

    fn len(&self) -> usize {
        self.parent.len()
    }

    fn at(&self, i: usize) -> &[f64] {
        &self.q[i * self.dof..(i + 1) * self.dof]
    }

    fn push(&mut self, q: &[f64], parent: usize) -> usize {
        self.q.extend_from_slice(q);
        self.parent.push(parent as u32);
        self.len() - 1
    }

    /// Index of the configuration nearest to `q` (Euclidean; linear scan).
    fn nearest(&self, q: &[f64]) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, row) in self.q.chunks_exact(self.dof).enumerate() {
            let mut d = 0.0;
            for (a, b) in row.iter().zip(q) {
                d += (a - b) * (a - b);
            }
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// The configurations from the root to node `i`.
    fn branch(&self, mut i: usize) -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        loop {
            out.push(self.at(i).to_vec());
            let p = self.parent[i];
            if p == u32::MAX {
                break;
            }
            i = p as usize;
        }
        out.reverse();
        out
    }
}

/// Outcome of one extension.
enum Extend {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

/// Extends `tree` from its nearest node toward `target` by at most `range`.
fn extend(
    checker: &ValidityChecker,
    data: &mut ValidityData,
    tree: &mut Tree,
    target: &[f64],
    range: f64,
    q_new: &mut Vec<f64>,
) -> Extend {
    let near = tree.nearest(target);
    let from = tree.at(near);
    let d = dist(from, target);
    let reached = d <= range;
    q_new.clear();
    if reached {
        q_new.extend_from_slice(target);
    } else {
        let f = range / d;
        q_new.extend(from.iter().zip(target).map(|(a, b)| a + f * (b - a)));
    }
    if !checker.motion_valid(data, from, q_new) {
        return Extend::Trapped;
    }
    let i = tree.push(q_new, near);
    if reached {
        Extend::Reached(i)
    } else {
        Extend::Advanced(i)
    }
}

/// One RRT-Connect search from `start` to `goal`; `None` when `max_samples` are drawn or
/// `control` stops it first. Returns the raw path and the samples drawn.
#[allow(clippy::too_many_arguments)]
pub fn connect(
    checker: &ValidityChecker,
    data: &mut ValidityData,
    start: &[f64],
    goal: &[f64],
    limits: &[(f64, f64)],
    params: &RrtParams,
    rng: &mut GaRng,
    control: &RunControl,
) -> (Option<Vec<Vec<f64>>>, usize) {
    let range = params.range.unwrap_or_else(|| default_range(limits));
    if checker.motion_valid(data, start, goal) {
        return (Some(vec![start.to_vec(), goal.to_vec()]), 0);
    }
    let mut a = Tree::new(start);
    let mut b = Tree::new(goal);
    let mut a_is_start = true;
    let mut q_rand = vec![0.0; start.len()];
    let mut q_new = Vec::with_capacity(start.len());
    let mut q_conn = Vec::with_capacity(start.len());
    for sample in 1..=params.max_samples {
        // The clock is read every 64 samples: a sample costs microseconds.
        if sample % 64 == 0 && control.should_stop() {
            return (None, sample);
        }
        for (q, &(lo, hi)) in q_rand.iter_mut().zip(limits) {
            *q = if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            };
        }
        let new = match extend(checker, data, &mut a, &q_rand, range, &mut q_new) {
            Extend::Trapped => {
                std::mem::swap(&mut a, &mut b);
                a_is_start = !a_is_start;
                continue;
            }
            Extend::Advanced(i) | Extend::Reached(i) => i,
        };
        let target = a.at(new).to_vec();
        // Connect: extend the other tree toward the new node until it is reached or trapped.
        loop {
            match extend(checker, data, &mut b, &target, range, &mut q_conn) {
                Extend::Trapped => break,
                Extend::Advanced(_) => continue,
                Extend::Reached(j) => {
                    let mut pa = a.branch(new);
                    let mut pb = b.branch(j);
                    pb.pop(); // the meeting configuration is the last of pa
                    pb.reverse();
                    pa.extend(pb);
                    if !a_is_start {
                        pa.reverse();
                    }
                    return (Some(pa), sample);
                }
            }
        }
        std::mem::swap(&mut a, &mut b);
        a_is_start = !a_is_start;
    }
    (None, params.max_samples)
}

/// A fifth of the diagonal of the joint-limit box.
fn default_range(limits: &[(f64, f64)]) -> f64 {
    let d = limits
        .iter()
        .map(|&(lo, hi)| (hi - lo) * (hi - lo))
        .sum::<f64>()
        .sqrt();
    (0.2 * d).max(1e-3)
}

/// Shortens a free path in joint space: drops every waypoint whose neighbours see each other
/// (a free direct motion), then `trials` random shortcuts between two points on the path
/// (each on a segment, chosen uniformly by arc length), each taken when the direct motion is
/// free and shorter by at least `min_gain` times the path's length. Every motion of the
/// result is certified free.
pub fn shorten(
    checker: &ValidityChecker,
    data: &mut ValidityData,
    path: &mut Vec<Vec<f64>>,
    trials: usize,
    min_gain: f64,
    rng: &mut GaRng,
    control: &RunControl,
) {
    reduce_vertices(checker, data, path);
    let lerp = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect()
    };
    for trial in 0..trials {
        if path.len() < 3 && trial > 0 {
            break;
        }
        if trial % 16 == 0 && control.should_stop() {
            break;
        }
        let seg: Vec<f64> = path.windows(2).map(|w| dist(&w[0], &w[1])).collect();
        let total: f64 = seg.iter().sum();
        if total.is_nan() || total <= 0.0 {
            break;
        }
        let locate = |s: f64| -> (usize, f64) {
            let mut acc = 0.0;
            for (i, &l) in seg.iter().enumerate() {
                if s <= acc + l || i + 1 == seg.len() {
                    let t = if l > 0.0 {
                        ((s - acc) / l).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    return (i, t);
                }
                acc += l;
            }
            (seg.len() - 1, 1.0)
        };
        let (mut s1, mut s2) = (rng.random_range(0.0..total), rng.random_range(0.0..total));
        if s1 > s2 {
            std::mem::swap(&mut s1, &mut s2);
        }
        let (i, ti) = locate(s1);
        let (j, tj) = locate(s2);
        if j <= i {
            continue; // both on one segment: nothing to gain
        }
        let a = lerp(&path[i], &path[i + 1], ti);
        let b = lerp(&path[j], &path[j + 1], tj);
        // Length of the replaced stretch against the shortcut.
        let old = dist(&a, &path[i + 1]) + seg[i + 1..j].iter().sum::<f64>() + dist(&path[j], &b);
        if dist(&a, &b) >= old - (min_gain * total).max(1e-9) {
            continue;
        }
        if !checker.motion_valid(data, &a, &b) {
            continue;
        }
        // The pieces path[i] → a and b → path[j + 1] lie on free motions already.
        let mut out = Vec::with_capacity(path.len());
        out.extend_from_slice(&path[..=i]);
        if ti > 0.0 {
            out.push(a);
        }
        if tj < 1.0 {
            out.push(b);
        }
        out.extend_from_slice(&path[j + 1..]);
        out.dedup();
        *path = out;
    }
    reduce_vertices(checker, data, path);
}

/// Greedy vertex reduction: from each kept waypoint, the farthest later one it sees.
fn reduce_vertices(checker: &ValidityChecker, data: &mut ValidityData, path: &mut Vec<Vec<f64>>) {
    if path.len() < 3 {
        return;
    }
    let mut out = vec![path[0].clone()];
    let mut i = 0;
    while i + 1 < path.len() {
        let mut next = i + 1;
        for j in (i + 2..path.len()).rev() {
            if checker.motion_valid(data, &path[i], &path[j]) {
                next = j;
                break;
            }
        }
        out.push(path[next].clone());
        i = next;
    }
    *path = out;
}

/// The random stream of attempt `attempt` of a search seeded by `seed`.
fn attempt_rng(seed: u64, attempt: usize) -> GaRng {
    GaRng::seed_from_u64(seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(attempt as u64 + 1)))
}

/// Runs [`RrtParams::attempts`] seeded attempts of RRT-Connect and shortening on `checker`
/// (samples drawn within `limits`, one (min, max) per joint) in parallel and keeps the
/// shortest path (ties: the lowest attempt).
pub fn search(
    checker: &ValidityChecker,
    limits: &[(f64, f64)],
    start: &[f64],
    goal: &[f64],
    params: &RrtParams,
    control: &RunControl,
) -> Result<RrtReport> {
    params.validate()?;
    let t0 = Instant::now();
    let runs: Vec<(Option<RrtPath>, usize)> = (0..params.attempts)
        .into_par_iter()
        .map(|k| {
            let mut rng = attempt_rng(control.seed, k);
            let mut data = ValidityData::new(checker);
            let (found, samples) = connect(
                checker, &mut data, start, goal, limits, params, &mut rng, control,
            );
            let t_first = t0.elapsed().as_secs_f64();
            let path = found.map(|raw| {
                let mut q = raw.clone();
                shorten(
                    checker,
                    &mut data,
                    &mut q,
                    params.shortcut_trials,
                    params.shortcut_min_gain,
                    &mut rng,
                    control,
                );
                RrtPath {
                    q,
                    raw,
                    t_first,
                    samples,
                }
            });
            (path, samples)
        })
        .collect();
    let mut report = RrtReport {
        attempts: params.attempts,
        ..RrtReport::default()
    };
    for (path, samples) in runs {
        report.samples += samples;
        let Some(p) = path else { continue };
        report.solved_attempts += 1;
        report.t_first = Some(report.t_first.map_or(p.t_first, |t: f64| t.min(p.t_first)));
        let better = report
            .best
            .as_ref()
            .is_none_or(|b| joint_length(&p.q) < joint_length(&b.q));
        if better {
            report.best = Some(p);
        }
    }
    Ok(report)
}

/// The `rrt_connect` method: RRT-Connect and shortening on the problem, the shortest
/// attempt verified and returned (`metrics.t_first`: seconds to the first path).
pub fn plan_rrt_connect(
    problem: &PlanningProblem,
    params: &RrtParams,
    control: &RunControl,
) -> Result<PlanResult> {
    let t0 = Instant::now();
    let checker = problem.validity_checker()?;
    let limits = problem.joint_ranges();
    let report = search(
        &checker,
        &limits,
        &problem.start,
        &problem.goal,
        params,
        control,
    )?;
    let mut result = PlanResult {
        method: Method::RrtConnect,
        seed: control.seed,
        threads: rayon::current_num_threads(),
        ..PlanResult::default()
    };
    let Some(best) = report.best else {
        result.interrupted = control.cancelled();
        result.reason = Some(if control.expired() {
            format!(
                "{} after {} samples in {} attempts",
                control.budget_reason(),
                report.samples,
                report.attempts
            )
        } else if control.cancelled() {
            "cancelled".into()
        } else {
            format!(
                "no path found: {} attempts of RRT-Connect drew {} samples (max_samples {} \
                 each)",
                report.attempts, report.samples, params.max_samples
            )
        });
        result.metrics.t_c = t0.elapsed().as_secs_f64();
        return Ok(result);
    };
    let mut r = verified_path_result(problem, result, best.q, t0)?;
    r.metrics.t_first = report.t_first;
    Ok(r)
}
