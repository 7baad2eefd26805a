//! Joint-space relaxation of eq. 3.6 off the grid (the last step of the path refinement).
//!
//! The path is densified, then every intermediate configuration k moves between its two
//! neighbours, sweep after sweep, red–black: in sweep s first every odd configuration
//! moves, then every even one. The move of k in half-sweep τ depends only on k − 1, k, k + 1
//! as they are after half-sweep τ − 1, so the sweeps run as a dataflow on one team region:
//! each member is a worker that runs the half-sweeps in order and claims, in each, blocks of
//! [`BLOCK`] same-colour configurations, from the left end of the path or from the right
//! end (two workers meet in the middle: a worker then mostly reads configurations it moved
//! itself, and the threads share one claim word per block and the configurations where
//! they meet). A move waits only for the two neighbour moves it reads, not for the whole
//! half-sweep. The threads thus work on consecutive half-sweeps at the same time without a
//! barrier between them, and the result is the one the barrier-separated sweeps give, for
//! any number of threads.
//!
//! The sweeps stop after two quiet sweeps in a row (summed gain below 1e-6) or when the
//! caller's stop test says so. That decision for sweep s is made once sweep s is complete;
//! the moves of sweep s + 1 may already have run then (at most one sweep ahead: sweep
//! s + 2 waits for it), and are undone if the sweeps stop at s.

use crate::engine::profile;
use crate::engine::team::{spin_until, with_team, OnUnwind};
use crate::grid::{AdjWorkspace, Adjacency};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Point3;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, RwLock};
use std::time::Instant;

/// Significant points of `q` into `out`.
fn sig_points(model: &pumaga_core::Model, d: &mut Data, q: &[f64], out: &mut [Point3<f64>]) {
    kinematics::forward_unchecked(model, d, q);
    for (o, &i) in out.iter_mut().zip(&model.significant_points) {
        *o = d.points[i];
    }
}

/// Largest joint-space move of one densified step, measured on the significant points (m).
const RELAX_STEP: f64 = 0.03;
/// Clearance a moved configuration keeps (m).
const RELAX_CLEARANCE: f64 = 0.002;
/// Finite-difference step of the gradient (rad).
const EPS: f64 = 1e-7;

/// Per-member buffers.
struct RelaxWs {
    d: Data,
    adj: AdjWorkspace,
    qm: Vec<f64>,
    pm: Vec<Point3<f64>>,
    q: Vec<f64>,
    p: Vec<Point3<f64>>,
    /// Profiling: (member, CPU seconds) of every move this member ran.
    times: Vec<profile::TaskTime>,
}

impl RelaxWs {
    fn new(adj: &Adjacency) -> Self {
        let model = &adj.problem().model;
        let (n, m) = (model.dof(), model.significant_points.len());
        RelaxWs {
            d: Data::new(model),
            adj: adj.workspace(),
            qm: vec![0.0; n],
            pm: vec![Point3::origin(); m],
            q: vec![0.0; n],
            p: vec![Point3::origin(); m],
            times: Vec::new(),
        }
    }

    /// Local cost of a configuration `qk` (points `pk`) between `a` and `b`: the chords of
    /// its two motions, each through its joint-space midpoint (so that curved point motions
    /// are not cut short).
    fn local(
        &mut self,
        model: &pumaga_core::Model,
        a: (&[f64], &[Point3<f64>]),
        qk: &[f64],
        pk: &[Point3<f64>],
        b: (&[f64], &[Point3<f64>]),
    ) -> f64 {
        let mut f = 0.0;
        for (qo, po) in [a, b] {
            for (j, m) in self.qm.iter_mut().enumerate() {
                *m = 0.5 * (qo[j] + qk[j]);
            }
            sig_points(model, &mut self.d, &self.qm, &mut self.pm);
            for j in 0..po.len() {
                f += (self.pm[j] - po[j]).norm() + (pk[j] - self.pm[j]).norm();
            }
        }
        f
    }
}

/// What the moves of one configuration did (profile counters).
#[derive(Clone, Copy, Default)]
struct Counts {
    fresh: u64,
    memo: u64,
    skip_smooth: u64,
    skip_h: u64,
    accepted: u64,
}

impl Counts {
    fn add(&mut self, o: &Counts, sign: i64) {
        let f = |a: &mut u64, b: u64| *a = (*a as i64 + sign * b as i64) as u64;
        f(&mut self.fresh, o.fresh);
        f(&mut self.memo, o.memo);
        f(&mut self.skip_smooth, o.skip_smooth);
        f(&mut self.skip_h, o.skip_h);
        f(&mut self.accepted, o.accepted);
    }
}

/// One configuration of the densified path and what its moves remember.
struct Config {
    q: Vec<f64>,
    p: Vec<Point3<f64>>,
    /// Adaptive descent step.
    h: f64,
    /// Accepted moves so far: the memo and the rejected smoothing below are valid while the
    /// versions of k − 1, k, k + 1 are the ones they were computed with.
    version: u32,
    /// Local cost and finite-difference gradient of this neighbourhood (a pure function of
    /// the three configurations, so reused while none of them changes).
    memo_key: Option<[u32; 3]>,
    f0: f64,
    g: Vec<f64>,
    /// A smoothing move that was rejected (it would be rejected again while none of the
    /// three changes).
    smoothing_failed: Option<[u32; 3]>,
    /// `q` before the last accepted move, and the sweep of that move (to undo a sweep run
    /// ahead of the stop decision).
    q_before: Vec<f64>,
    moved_in: Option<usize>,
    /// Counters of all moves, and of the last one with its sweep.
    counts: Counts,
    last: (usize, Counts),
}

/// One move of configuration `c` between its neighbours `a` and `b` in sweep `sweep`
/// (descent, or smoothing when `smoothing`); returns the gain in local cost (0 when the
/// move is rejected or skipped). A move is accepted only if it stays within the joint
/// limits, keeps [`RELAX_CLEARANCE`] and both adjacent motions pass the conservative check.
#[allow(clippy::needless_range_loop)] // the joint index runs over q, g and the neighbours
fn relax_move(
    adj: &Adjacency,
    rw: &mut RelaxWs,
    sweep: usize,
    a: &Config,
    c: &mut Config,
    b: &Config,
) -> f64 {
    let smoothing = sweep % 2 == 1;
    let key = [a.version, c.version, b.version];
    let mut counts = Counts::default();
    let gain = 'mv: {
        if !smoothing && c.h < 1e-5 {
            counts.skip_h = 1;
            break 'mv 0.0;
        }
        if smoothing && c.smoothing_failed == Some(key) {
            counts.skip_smooth = 1;
            break 'mv 0.0;
        }
        let problem = adj.problem();
        let model = &problem.model;
        let n = model.dof();
        let (an, bn) = ((&a.q[..], &a.p[..]), (&b.q[..], &b.p[..]));
        let mut q = std::mem::take(&mut rw.q);
        let mut p = std::mem::take(&mut rw.p);
        if c.memo_key == Some(key) {
            counts.memo = 1;
        } else {
            counts.fresh = 1;
            let f0 = rw.local(model, an, &c.q, &c.p, bn);
            q.copy_from_slice(&c.q);
            for j in 0..n {
                q[j] += EPS;
                sig_points(model, &mut rw.d, &q, &mut p);
                c.g[j] = (rw.local(model, an, &q, &p, bn) - f0) / EPS;
                q[j] -= EPS;
            }
            c.f0 = f0;
            c.memo_key = Some(key);
        }
        let f0 = c.f0;
        let gn = c.g.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut gain = 0.0;
        if gn < 1e-12 {
            c.h = 0.0;
            if smoothing {
                c.smoothing_failed = Some(key);
            }
        } else {
            // Alternate sweeps: descent step, or a smoothing step toward the joint-space
            // midpoint of the neighbours (escapes the wrist's shallow valleys).
            for j in 0..n {
                q[j] = if smoothing {
                    c.q[j] + 0.5 * (0.5 * (a.q[j] + b.q[j]) - c.q[j])
                } else {
                    c.q[j] - c.h * c.g[j] / gn
                };
            }
            let mut ok = model.within_limits(&q);
            let mut f1 = f0;
            if ok {
                sig_points(model, &mut rw.d, &q, &mut p);
                f1 = rw.local(model, an, &q, &p, bn);
                ok = f1 < f0 - 1e-12;
            }
            if ok {
                kinematics::forward_unchecked(model, &mut rw.d, &q);
                ok = pumaga_core::collision::clearance(model, &rw.d, &problem.scene).distance
                    >= RELAX_CLEARANCE
                    && adj.motion_free(&mut rw.adj, &a.q, &q)
                    && adj.motion_free(&mut rw.adj, &q, &b.q);
            }
            if ok {
                c.h = (c.h * 1.5).min(0.2);
                c.q_before.copy_from_slice(&c.q);
                c.q.copy_from_slice(&q);
                c.p.copy_from_slice(&p);
                c.version = c.version.wrapping_add(1);
                c.moved_in = Some(sweep);
                counts.accepted = 1;
                gain = f0 - f1;
            } else if smoothing {
                c.smoothing_failed = Some(key);
            } else {
                c.h *= 0.5;
            }
        }
        rw.q = q;
        rw.p = p;
        gain
    };
    c.counts.add(&counts, 1);
    c.last = (sweep, counts);
    gain
}

/// The sweep decisions, made in sweep order by whichever member completes a sweep.
struct Decider {
    /// Next sweep to decide.
    next: usize,
    /// Quiet sweeps in a row.
    quiet: u32,
}

/// Same-colour configurations a worker claims at a time: a claim is one shared atomic
/// operation, so per block instead of per move.
const BLOCK: usize = 4;

/// The blocks `0..n` of one half-sweep still to claim, taken from both ends (a worker from
/// the left end and one from the right end of the path meet in its middle): the next from
/// the left in the low 32 bits, one past the next from the right in the high 32 bits.
struct Claims(AtomicU64);

impl Claims {
    fn new(n: usize) -> Self {
        Claims(AtomicU64::new((n as u64) << 32))
    }

    /// Claims the next block from the right end or the left end, if one is left.
    fn claim(&self, from_right: bool) -> Option<usize> {
        let ends = |w: u64| (w & 0xffff_ffff, w >> 32);
        let before = self
            .0
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |w| {
                let (lo, hi) = ends(w);
                (lo < hi).then(|| {
                    if from_right {
                        lo | ((hi - 1) << 32)
                    } else {
                        w + 1
                    }
                })
            })
            .ok()?;
        let (lo, hi) = ends(before);
        Some(if from_right { hi - 1 } else { lo } as usize)
    }
}

/// The path with joint-linear interpolants inserted so that no significant point moves more
/// than [`RELAX_STEP`] between consecutive configurations.
fn densify(model: &pumaga_core::Model, configs: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let m = model.significant_points.len();
    let mut d = Data::new(model);
    let mut pa = vec![Point3::origin(); m];
    let mut pb = vec![Point3::origin(); m];
    let mut dense: Vec<Vec<f64>> = configs.first().cloned().into_iter().collect();
    for w in configs.windows(2) {
        sig_points(model, &mut d, &w[0], &mut pa);
        sig_points(model, &mut d, &w[1], &mut pb);
        let longest = pa
            .iter()
            .zip(&pb)
            .map(|(a, b)| (b - a).norm())
            .fold(0.0, f64::max);
        let k = ((longest / RELAX_STEP).ceil() as usize).max(1);
        for s in 1..=k {
            let t = s as f64 / k as f64;
            if s == k {
                dense.push(w[1].clone());
            } else {
                dense.push(
                    w[0].iter()
                        .zip(&w[1])
                        .map(|(a, b)| a + t * (b - a))
                        .collect(),
                );
            }
        }
    }
    dense
}

impl Config {
    fn new(model: &pumaga_core::Model, d: &mut Data, q: Vec<f64>) -> Self {
        let mut p = vec![Point3::origin(); model.significant_points.len()];
        sig_points(model, d, &q, &mut p);
        Config {
            q_before: q.clone(),
            q,
            p,
            h: 0.05,
            version: 0,
            memo_key: None,
            f0: 0.0,
            g: vec![0.0; model.dof()],
            smoothing_failed: None,
            moved_in: None,
            counts: Counts::default(),
            last: (0, Counts::default()),
        }
    }
}

/// Joint-space relaxation of eq. 3.6 off the grid: the path is first densified (joint-linear
/// interpolants so that no significant point moves more than [`RELAX_STEP`] between
/// consecutive configurations), then each intermediate configuration takes normalised
/// finite-difference descent steps on its two chords, each through its joint-space midpoint
/// (adaptive step per configuration), alternating with smoothing steps halfway toward the
/// midpoint of its neighbours, for at most `sweeps` red–black sweeps (module doc). `stop`
/// is tested after every sweep. Returns the number of sweeps run.
pub(super) fn relax(
    adj: &Adjacency,
    configs: &mut Vec<Vec<f64>>,
    sweeps: usize,
    stop: &(dyn Fn() -> bool + Sync),
) -> usize {
    let model = &adj.problem().model;
    let span = profile::span("refine: relax densify");
    let mut d = Data::new(model);
    let cfg: Vec<RwLock<Config>> = densify(model, configs)
        .into_iter()
        .map(|q| RwLock::new(Config::new(model, &mut d, q)))
        .collect();
    let kn = cfg.len();
    if kn < 3 || sweeps == 0 {
        return 0;
    }
    drop(span);
    let prof = profile::enabled();
    let wall = Instant::now();
    // Configurations of colour 0 (odd k = 1, 3, …) and colour 1 (even k = 2, 4, …); the
    // i-th of colour c is k = 2i + 1 + c.
    let n_colour = [(kn - 1) / 2, (kn - 2) / 2];
    let n_blocks = n_colour.map(|n| n.div_ceil(BLOCK));
    let blocks_per_sweep = n_blocks[0] + n_blocks[1];
    // `done[k]`: half-sweeps configuration k has completed (k moves in half-sweeps of its
    // colour's parity: odd k in 0, 2, 4, …, even k in 1, 3, …).
    let done: Vec<AtomicU32> = (0..kn).map(|_| AtomicU32::new(0)).collect();
    // Gain of k's move in sweep s (f64 bits), by the parity of s.
    let gains: Vec<[AtomicU64; 2]> = (0..kn)
        .map(|_| [AtomicU64::new(0), AtomicU64::new(0)])
        .collect();
    // Blocks of sweep s completed, by the parity of s.
    let completed = [AtomicUsize::new(0), AtomicUsize::new(0)];
    // The blocks of every half-sweep τ still to claim.
    let claims: Vec<Claims> = (0..2 * sweeps)
        .map(|tau| Claims::new(n_blocks[tau % 2]))
        .collect();
    // Sweeps decided, and the number of sweeps kept once the sweeps stop.
    let decided = AtomicUsize::new(0);
    let kept = AtomicUsize::new(sweeps);
    let aborted = AtomicBool::new(false);
    let decider = Mutex::new(Decider { next: 0, quiet: 0 });
    let decide = || {
        let mut st = decider.lock().unwrap_or_else(|e| e.into_inner());
        while st.next < kept.load(Ordering::SeqCst)
            && completed[st.next % 2].load(Ordering::SeqCst) == blocks_per_sweep
        {
            let s = st.next;
            // Summed in the order of the red–black sweep: odd k, then even k.
            let mut gain = 0.0;
            for k in (1..kn - 1).step_by(2).chain((2..kn - 1).step_by(2)) {
                gain += f64::from_bits(gains[k][s % 2].load(Ordering::SeqCst));
            }
            completed[s % 2].store(0, Ordering::SeqCst);
            st.quiet = if gain < 1e-6 { st.quiet + 1 } else { 0 };
            if st.quiet >= 2 || stop() {
                kept.store(s + 1, Ordering::SeqCst);
            }
            st.next = s + 1;
            decided.store(s + 1, Ordering::SeqCst);
        }
    };
    let gone = |s: usize| aborted.load(Ordering::SeqCst) || s >= kept.load(Ordering::SeqCst);
    // The move of configuration k in half-sweep τ, once the moves it reads are done; false
    // when the sweeps stopped before it.
    let move_k = |k: usize, tau: u32, member: usize, rw: &mut RelaxWs| -> bool {
        let s = tau as usize / 2;
        // (k's own previous move is implied by its neighbours', except when both are the
        // fixed ends.)
        let ready = |j: usize, t: u32| j == 0 || j == kn - 1 || done[j].load(Ordering::SeqCst) >= t;
        spin_until(|| {
            gone(s) || (ready(k - 1, tau) && ready(k + 1, tau) && ready(k, tau.saturating_sub(1)))
        });
        if gone(s) {
            return false;
        }
        let _abort = OnUnwind(|| aborted.store(true, Ordering::SeqCst));
        let t = if prof { profile::thread_cpu() } else { 0.0 };
        let gain = {
            let a = cfg[k - 1].read().unwrap_or_else(|e| e.into_inner());
            let mut c = cfg[k].write().unwrap_or_else(|e| e.into_inner());
            let b = cfg[k + 1].read().unwrap_or_else(|e| e.into_inner());
            relax_move(adj, rw, s, &a, &mut c, &b)
        };
        if prof {
            rw.times.push((member, profile::thread_cpu() - t));
        }
        gains[k][s % 2].store(gain.to_bits(), Ordering::SeqCst);
        done[k].store(tau + 1, Ordering::SeqCst);
        true
    };
    // A worker runs the half-sweeps in order, each as the blocks it claims from its end of
    // the path (one worker alone claims them all).
    let worker = |from_right: bool, member: usize, rw: &mut RelaxWs| {
        for (tau, claims) in claims.iter().enumerate() {
            let (s, colour) = (tau / 2, tau % 2);
            // At most one sweep ahead of the decisions.
            spin_until(|| gone(s) || s < 2 || decided.load(Ordering::SeqCst) + 1 >= s);
            if gone(s) {
                return;
            }
            while let Some(b) = claims.claim(from_right) {
                let block = BLOCK * b..(BLOCK * (b + 1)).min(n_colour[colour]);
                let mut all = true;
                let mut run = |i: usize| {
                    all = all && move_k(2 * i + 1 + colour, tau as u32, member, rw);
                };
                if from_right {
                    block.rev().for_each(&mut run);
                } else {
                    block.for_each(&mut run);
                }
                if !all {
                    return;
                }
                if completed[s % 2].fetch_add(1, Ordering::SeqCst) + 1 == blocks_per_sweep {
                    decide();
                }
            }
        }
    };
    with_team(|team| {
        let workspaces: Vec<Mutex<RelaxWs>> = (0..team.members())
            .map(|_| Mutex::new(RelaxWs::new(adj)))
            .collect();
        team.run(team.members(), &|i, member| {
            let mut rw = workspaces[member].lock().unwrap_or_else(|e| e.into_inner());
            worker(i % 2 == 1, member, &mut rw);
        });
        if prof {
            let times: Vec<profile::TaskTime> = workspaces
                .into_iter()
                .flat_map(|w| w.into_inner().unwrap_or_else(|e| e.into_inner()).times)
                .collect();
            profile::region("refine: relax sweeps", wall.elapsed().as_secs_f64(), &times);
        }
    });
    // Undo the moves of a sweep run ahead of the decision to stop before it.
    let kept = kept.into_inner();
    let mut total = Counts::default();
    *configs = cfg
        .into_iter()
        .map(|c| {
            let c = c.into_inner().unwrap_or_else(|e| e.into_inner());
            total.add(&c.counts, 1);
            if c.last.0 >= kept {
                total.add(&c.last.1, -1);
            }
            if c.moved_in.is_some_and(|s| s >= kept) {
                c.q_before
            } else {
                c.q
            }
        })
        .collect();
    profile::count("relax: configurations", kn as u64);
    profile::count("relax: gradients computed", total.fresh);
    profile::count("relax: gradients from memo", total.memo);
    profile::count(
        "relax: smoothing skipped (rejected before)",
        total.skip_smooth,
    );
    profile::count("relax: descent skipped (h < 1e-5)", total.skip_h);
    profile::count("relax: moves accepted", total.accepted);
    profile::count("relax: sweeps", kept as u64);
    kept
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::team::tests::pool;
    use crate::grid::AdjacencyParams;
    use crate::grid::WorkspaceParams;
    use crate::path::initial_grid;
    use crate::scenario::load_scenario;
    use crate::PlanningProblem;

    fn deg(v: [f64; 6]) -> Vec<f64> {
        v.iter().map(|x| x.to_radians()).collect()
    }

    /// Example 1 (Table 3.1) with the first sphere of Table 3.2 when `sphere`, from its
    /// scenario file.
    fn example1(sphere: bool) -> PlanningProblem {
        let name = if sphere {
            "example1_sphere1"
        } else {
            "example1_none"
        };
        let file = format!(
            "{}/../../scenarios/thesis/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        load_scenario(file).unwrap().problem
    }

    /// A collision-free path of Example 1 through a waypoint above the sphere.
    fn path(adj: &Adjacency) -> Vec<Vec<f64>> {
        let p = adj.problem();
        let mid = deg([10.0, -120.0, 20.0, 0.0, 30.0, 0.0]);
        let path = vec![p.start.clone(), mid, p.goal.clone()];
        let mut ws = adj.workspace();
        assert!(path
            .windows(2)
            .all(|w| adj.motion_free(&mut ws, &w[0], &w[1])));
        path
    }

    /// The red–black sweeps as plain serial loops (what the dataflow must reproduce).
    fn reference(adj: &Adjacency, configs: &[Vec<f64>], sweeps: usize) -> (Vec<Vec<f64>>, usize) {
        let model = &adj.problem().model;
        let mut d = Data::new(model);
        let mut cfg: Vec<Config> = densify(model, configs)
            .into_iter()
            .map(|q| Config::new(model, &mut d, q))
            .collect();
        let kn = cfg.len();
        let mut rw = RelaxWs::new(adj);
        let (mut quiet, mut run) = (0, 0);
        for s in 0..sweeps {
            let mut gain = 0.0;
            for k in (1..kn - 1).step_by(2).chain((2..kn - 1).step_by(2)) {
                let (left, right) = cfg.split_at_mut(k);
                let (c, rest) = right.split_first_mut().unwrap();
                gain += relax_move(adj, &mut rw, s, &left[k - 1], c, &rest[0]);
            }
            run = s + 1;
            quiet = if gain < 1e-6 { quiet + 1 } else { 0 };
            if quiet >= 2 {
                break;
            }
        }
        (cfg.into_iter().map(|c| c.q).collect(), run)
    }

    #[test]
    fn dataflow_sweeps_equal_the_serial_red_black_sweeps_for_any_thread_count() {
        for sphere in [false, true] {
            let p = example1(sphere);
            let grid = initial_grid(&p, &WorkspaceParams::default()).unwrap();
            let adj = Adjacency::new(&p, grid, AdjacencyParams::default()).unwrap();
            let configs = path(&adj);
            for sweeps in [1, 2, 3, 40] {
                let (want, want_run) = reference(&adj, &configs, sweeps);
                assert!(want.len() > 20, "{} configurations", want.len());
                assert_eq!(want_run, sweeps);
                if sweeps == 40 {
                    assert!(
                        want != densify(&adj.problem().model, &configs),
                        "nothing moved"
                    );
                }
                let mut ws = adj.workspace();
                assert!(want
                    .windows(2)
                    .all(|w| adj.motion_free(&mut ws, &w[0], &w[1])));
                for threads in [1, 2, 3, 4] {
                    for _ in 0..3 {
                        let mut got = configs.clone();
                        let run =
                            pool(threads).install(|| relax(&adj, &mut got, sweeps, &|| false));
                        assert_eq!(run, want_run, "sphere {sphere}, {threads} threads");
                        assert!(
                            got == want,
                            "sphere {sphere}, {sweeps} sweeps, {threads} threads"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn a_stop_keeps_the_sweeps_decided_before_it_and_undoes_the_one_run_ahead() {
        let p = example1(true);
        let grid = initial_grid(&p, &WorkspaceParams::default()).unwrap();
        let adj = Adjacency::new(&p, grid, AdjacencyParams::default()).unwrap();
        let configs = path(&adj);
        // The stop test runs once per sweep, in sweep order: true from its n-th call on
        // stops the sweeps after sweep n − 1, while the threads may be in sweep n already.
        for n in [1, 2, 17] {
            let (want, _) = reference(&adj, &configs, n);
            if n == 17 {
                assert!(
                    reference(&adj, &configs, n + 1).0 != want,
                    "sweep {n} moves nothing"
                );
            }
            for threads in [1, 2, 3] {
                for _ in 0..5 {
                    let calls = AtomicUsize::new(0);
                    let stop = || calls.fetch_add(1, Ordering::SeqCst) + 1 >= n;
                    let mut got = configs.clone();
                    let run = pool(threads).install(|| relax(&adj, &mut got, 300, &stop));
                    assert_eq!(run, n);
                    assert!(got == want, "stop after {n} sweeps, {threads} threads");
                }
            }
        }
    }

    #[test]
    fn a_path_too_short_to_move_is_left_as_it_is() {
        let p = example1(false);
        let grid = initial_grid(&p, &WorkspaceParams::default()).unwrap();
        let adj = Adjacency::new(&p, grid, AdjacencyParams::default()).unwrap();
        let mut q = vec![p.start.clone(), p.start.clone()];
        assert_eq!(relax(&adj, &mut q, 10, &|| false), 0);
        assert_eq!(q, vec![p.start.clone(), p.start.clone()]);
    }
}
