//! Joint-space relaxation of the path length d_s (eq. 3.6) off the grid: pumaga's own
//! refinement of the thesis' grid path (§3.2), its last step after the shortcuts.
//!
//! The path is densified, then every intermediate configuration k moves between its two
//! neighbours, sweep after sweep, red–black: in sweep s first every odd configuration
//! moves, then every even one. A move reads only its neighbours, which are of the other
//! colour, so each half-sweep runs its moves in parallel (rayon) and the result does not
//! depend on the thread count. The sweeps stop after two quiet sweeps in a row (summed gain
//! below 1e-6) or when the caller's stop test, made after every sweep, says so.

use super::refine::MotionChecker;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Point3;
use rayon::prelude::*;
use std::sync::Mutex;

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

/// Buffers of the moves one thread runs.
struct RelaxWs<S> {
    d: Data,
    adj: S,
    qm: Vec<f64>,
    pm: Vec<Point3<f64>>,
    q: Vec<f64>,
    p: Vec<Point3<f64>>,
}

impl<S> RelaxWs<S> {
    fn new<M: MotionChecker<Scratch = S>>(adj: &M) -> Self {
        let model = &adj.problem().model;
        let (n, m) = (model.dof(), model.significant_points.len());
        RelaxWs {
            d: Data::new(model),
            adj: adj.scratch(),
            qm: vec![0.0; n],
            pm: vec![Point3::origin(); m],
            q: vec![0.0; n],
            p: vec![Point3::origin(); m],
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
    /// Gain of this configuration's move in the current sweep.
    gain: f64,
}

/// One move of configuration `c` between its neighbours `a` and `b` in sweep `sweep`
/// (descent, or smoothing when `smoothing`); returns the gain in local cost (0 when the
/// move is rejected or skipped). A move is accepted only if it stays within the joint
/// limits, keeps [`RELAX_CLEARANCE`] and both adjacent motions pass the conservative check.
#[allow(clippy::needless_range_loop)] // the joint index runs over q, g and the neighbours
fn relax_move<M: MotionChecker>(
    adj: &M,
    rw: &mut RelaxWs<M::Scratch>,
    sweep: usize,
    a: &Config,
    c: &mut Config,
    b: &Config,
) -> f64 {
    let smoothing = sweep % 2 == 1;
    let key = [a.version, c.version, b.version];
    if (!smoothing && c.h < 1e-5) || (smoothing && c.smoothing_failed == Some(key)) {
        return 0.0;
    }
    let problem = adj.problem();
    let model = &problem.model;
    let n = model.dof();
    let (an, bn) = ((&a.q[..], &a.p[..]), (&b.q[..], &b.p[..]));
    let mut q = std::mem::take(&mut rw.q);
    let mut p = std::mem::take(&mut rw.p);
    if c.memo_key != Some(key) {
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
            c.q.copy_from_slice(&q);
            c.p.copy_from_slice(&p);
            c.version = c.version.wrapping_add(1);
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
            q,
            p,
            h: 0.05,
            version: 0,
            memo_key: None,
            f0: 0.0,
            g: vec![0.0; model.dof()],
            smoothing_failed: None,
            gain: 0.0,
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
pub(super) fn relax<M: MotionChecker>(
    adj: &M,
    configs: &mut Vec<Vec<f64>>,
    sweeps: usize,
    stop: &dyn Fn() -> bool,
) -> usize {
    let model = &adj.problem().model;
    let mut d = Data::new(model);
    let dense = densify(model, configs);
    let kn = dense.len();
    if kn < 3 || sweeps == 0 {
        return 0;
    }
    // The configurations by the parity of k: `by_parity[0][i]` is k = 2i, `by_parity[1][i]`
    // is k = 2i + 1. The odd ones that move are `by_parity[1][..n_odd]`, between
    // `by_parity[0][i]` and `by_parity[0][i + 1]`; the even ones `by_parity[0][1..=n_even]`,
    // between `by_parity[1][i - 1]` and `by_parity[1][i]`.
    let mut by_parity: [Vec<Config>; 2] = [Vec::new(), Vec::new()];
    for (k, q) in dense.into_iter().enumerate() {
        by_parity[k % 2].push(Config::new(model, &mut d, q));
    }
    let (n_odd, n_even) = ((kn - 1) / 2, (kn - 2) / 2);
    // Scratch buffers, taken by the threads of each half-sweep and given back at its end.
    let scratch = Mutex::new(Vec::new());
    let take = || {
        let ws = scratch.lock().unwrap_or_else(|e| e.into_inner()).pop();
        Scratch {
            pool: &scratch,
            ws: Some(ws.unwrap_or_else(|| RelaxWs::new(adj))),
        }
    };
    let mut quiet = 0;
    let mut run = 0;
    while run < sweeps {
        let s = run;
        let [even, odd] = &mut by_parity;
        odd[..n_odd]
            .par_iter_mut()
            .enumerate()
            .for_each_init(take, |rw, (i, c)| {
                c.gain = relax_move(adj, rw.ws(), s, &even[i], c, &even[i + 1]);
            });
        even[1..=n_even]
            .par_iter_mut()
            .enumerate()
            .for_each_init(take, |rw, (i, c)| {
                c.gain = relax_move(adj, rw.ws(), s, &odd[i], c, &odd[i + 1]);
            });
        // Summed in the order of the red–black sweep: odd k, then even k.
        let gain = odd[..n_odd]
            .iter()
            .chain(&even[1..=n_even])
            .fold(0.0, |g, c| g + c.gain);
        run += 1;
        quiet = if gain < 1e-6 { quiet + 1 } else { 0 };
        if quiet >= 2 || stop() {
            break;
        }
    }
    let [even, odd] = by_parity;
    let mut odd = odd.into_iter();
    *configs = even
        .into_iter()
        .flat_map(|e| std::iter::once(e.q).chain(odd.next().map(|o| o.q)))
        .collect();
    run
}

/// A thread's [`RelaxWs`] during one half-sweep, returned to the pool when dropped.
struct Scratch<'a, S> {
    pool: &'a Mutex<Vec<RelaxWs<S>>>,
    ws: Option<RelaxWs<S>>,
}

impl<S> Scratch<'_, S> {
    fn ws(&mut self) -> &mut RelaxWs<S> {
        self.ws.as_mut().expect("held until dropped")
    }
}

impl<S> Drop for Scratch<'_, S> {
    fn drop(&mut self) {
        if let Some(ws) = self.ws.take() {
            self.pool.lock().unwrap_or_else(|e| e.into_inner()).push(ws);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::WorkspaceParams;
    use crate::grid::{Adjacency, AdjacencyParams};
    use crate::path::initial_grid;
    use crate::scenario::load_scenario;
    use crate::PlanningProblem;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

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
        let mut ws = adj.scratch();
        assert!(path
            .windows(2)
            .all(|w| adj.motion_free(&mut ws, &w[0], &w[1])));
        path
    }

    /// The red–black sweeps as plain serial loops (what the parallel half-sweeps must
    /// reproduce).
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
    fn parallel_sweeps_equal_the_serial_red_black_sweeps_for_any_thread_count() {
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
                let mut ws = adj.scratch();
                assert!(want
                    .windows(2)
                    .all(|w| adj.motion_free(&mut ws, &w[0], &w[1])));
                for threads in [1, 2, 3, 4] {
                    for _ in 0..2 {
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
    fn a_stop_keeps_the_sweeps_run_before_it() {
        let p = example1(true);
        let grid = initial_grid(&p, &WorkspaceParams::default()).unwrap();
        let adj = Adjacency::new(&p, grid, AdjacencyParams::default()).unwrap();
        let configs = path(&adj);
        // The stop test runs once per sweep, after it: true from its n-th call on stops the
        // sweeps after sweep n − 1.
        for n in [1, 2, 17] {
            let (want, _) = reference(&adj, &configs, n);
            if n == 17 {
                assert!(
                    reference(&adj, &configs, n + 1).0 != want,
                    "sweep {n} moves nothing"
                );
            }
            for threads in [1, 2, 3] {
                for _ in 0..2 {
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
