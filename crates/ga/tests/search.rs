//! Tests of the graph searches over the lattice of adjacent configurations (A*, uniform cost,
//! greedy best-first; Rubio et al., thesis §3.5.1.1, §4.3.1).

use pumaga_core::geometry::{Obstacle, Scene};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Point3;
use pumaga_core::robots::puma560;
use pumaga_ga::path::PathParams;
use pumaga_ga::planner::{plan, Method, PlannerParams};
use pumaga_ga::result::{path_lengths, METRIC_RESOLUTION};
use pumaga_ga::search::{search_path, SearchKind, SearchParams, SearchStats, StateKey};
use pumaga_ga::RunControl;
use pumaga_ga::{Limits, PlanResult, PlanningProblem};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

fn deg(v: [f64; 6]) -> Vec<f64> {
    v.iter().map(|x| x.to_radians()).collect()
}

/// Example 1 (Table 3.1) with the first sphere of Table 3.2; the goal moved to `frac` of the
/// way from C^i to C^f in joint space (a small lattice when `frac` is small).
fn example1(frac: f64) -> PlanningProblem {
    let start = deg([59.09, -145.38, 13.03, 1.13, 31.68, 0.0]);
    let goal: Vec<f64> = deg([-34.65, -169.14, 58.56, 0.0, 15.78, 0.0])
        .iter()
        .zip(&start)
        .map(|(g, s)| s + frac * (g - s))
        .collect();
    PlanningProblem::new(
        puma560(),
        Scene::new(vec![Obstacle::sphere(
            Point3::new(-0.85, -0.40, 0.50),
            0.15,
        )
        .unwrap()])
        .unwrap(),
        start,
        goal,
        Limits::default(),
    )
    .unwrap()
}

fn exact() -> SearchParams {
    SearchParams {
        states: StateKey::Configuration,
        merge_tolerance: 0.0,
        ..SearchParams::default()
    }
}

fn run(
    p: &PlanningProblem,
    kind: SearchKind,
    sp: &SearchParams,
    control: &RunControl,
) -> (PlanResult, SearchStats) {
    let pp = PathParams::default();
    search_path(p, kind, sp, &pp.workspace, &pp.adjacency, control).unwrap()
}

/// Eq. 3.6 chord sum of the significant points over the configurations, computed here.
fn chord_sum(p: &PlanningProblem, q: &[Vec<f64>]) -> f64 {
    let m = &p.model;
    let mut d = Data::new(m);
    let pts: Vec<Vec<Point3<f64>>> = q
        .iter()
        .map(|q| {
            kinematics::forward(m, &mut d, q).unwrap();
            m.significant_points.iter().map(|&i| d.points[i]).collect()
        })
        .collect();
    pts.windows(2)
        .map(|w| {
            w[0].iter()
                .zip(&w[1])
                .map(|(a, b)| (b - a).norm())
                .sum::<f64>()
        })
        .sum()
}

fn assert_verified(p: &PlanningProblem, r: &PlanResult, st: &SearchStats) {
    assert!(r.solved, "{:?}", r.reason);
    assert!(r.verification.passed());
    assert_eq!(r.q.first().unwrap(), &p.start);
    assert_eq!(r.q.last().unwrap(), &p.goal);
    assert!(r.metrics.min_clearance > 0.0);
    assert_eq!(r.metrics.n_configs, r.q.len());
    let (ds, de) = path_lengths(&p.model, &r.q, METRIC_RESOLUTION);
    assert_eq!((ds, de), (r.metrics.d_s, r.metrics.d_e));
    // The reported cost is the chord sum of the returned configurations (eq. 3.6), which
    // the resampled d_s can only exceed.
    let c = chord_sum(p, &r.q);
    assert!((c - st.cost).abs() < 1e-9, "chords {c} cost {}", st.cost);
    assert!(ds >= c - 1e-9);
}

#[test]
fn astar_and_uniform_cost_agree_on_the_exact_lattice() {
    let p = example1(0.3);
    let c = RunControl::seed(0);
    let (ra, sa) = run(&p, SearchKind::AStar, &exact(), &c);
    let (ru, su) = run(&p, SearchKind::UniformCost, &exact(), &c);
    let (rg, sg) = run(&p, SearchKind::Greedy, &exact(), &c);
    assert_eq!(ra.method, pumaga_ga::Method::AStar);
    assert_eq!(ru.method, pumaga_ga::Method::UniformCost);
    assert_eq!(rg.method, pumaga_ga::Method::Greedy);
    for (r, s) in [(&ra, &sa), (&ru, &su), (&rg, &sg)] {
        assert_verified(&p, r, s);
    }
    // Both optimal on the lattice: the same cost; A* expands no more states.
    assert!(
        (sa.cost - su.cost).abs() < 1e-9,
        "A* {} UC {}",
        sa.cost,
        su.cost
    );
    assert!(sa.expanded <= su.expanded, "{sa:?} {su:?}");
    assert!(sg.cost >= sa.cost - 1e-12);
    // The heuristic at the start is a lower bound of the optimum (admissibility).
    let h0 = chord_sum(&p, &[p.start.clone(), p.goal.clone()]);
    assert!(h0 <= sa.cost + 1e-12 && h0 > 0.0);
}

#[test]
fn weighted_astar_is_within_its_bound() {
    let p = example1(0.3);
    let c = RunControl::seed(0);
    let (_, opt) = run(&p, SearchKind::AStar, &exact(), &c);
    let w = SearchParams {
        weight: 2.0,
        ..exact()
    };
    let (r, s) = run(&p, SearchKind::AStar, &w, &c);
    assert_verified(&p, &r, &s);
    assert!(s.cost >= opt.cost - 1e-12 && s.cost <= 2.0 * opt.cost);
    assert!(s.expanded <= opt.expanded);
}

#[test]
fn default_cell_lattice_solves_example1_with_one_sphere() {
    let p = example1(1.0);
    let c = RunControl::seed(0);
    let (ra, sa) = run(&p, SearchKind::AStar, &SearchParams::default(), &c);
    assert_verified(&p, &ra, &sa);
    // Above the 3.6605 m optimum of a gradient NLP (DESIGN.md), and reasonable.
    assert!(
        ra.metrics.d_s > 3.66 && ra.metrics.d_s < 4.5,
        "{}",
        ra.metrics.d_s
    );
    let (rg, sg) = run(&p, SearchKind::Greedy, &SearchParams::default(), &c);
    assert_verified(&p, &rg, &sg);
    assert!(sg.expanded <= sa.expanded);
    // The optional off-grid refinement never lengthens the path and keeps it verified.
    let refine = SearchParams {
        refine: true,
        refine_sweeps: 40,
        ..SearchParams::default()
    };
    let (rr, _) = run(&p, SearchKind::AStar, &refine, &c);
    assert!(rr.solved && rr.verification.passed());
    assert!(rr.metrics.d_s <= ra.metrics.d_s + 1e-12);
}

#[test]
fn deterministic_across_runs_and_thread_counts() {
    let p = example1(1.0);
    let go = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                run(
                    &p,
                    SearchKind::AStar,
                    &SearchParams::default(),
                    &RunControl::seed(0),
                )
            })
    };
    let (a, sa) = go(1);
    let (b, sb) = go(2);
    let (c, sc) = go(2);
    assert!(a.solved);
    assert_eq!(a.q, b.q);
    assert_eq!(b.q, c.q);
    assert_eq!(sa.expanded, sb.expanded);
    assert_eq!(sb, sc);
}

#[test]
fn blocked_budgets_and_cancellation_give_unsolved_results_with_reasons() {
    // A wall across the whole prism (as in the path GA's test): no path on the lattice.
    let mut p = example1(1.0);
    let wall = Obstacle::plate_from_corners(
        [
            Point3::new(-2.0, 0.0, -1.0),
            Point3::new(-2.0, 0.0, 2.0),
            Point3::new(-0.45, 0.0, 2.0),
            Point3::new(-0.45, 0.0, -1.0),
        ],
        0.01,
    )
    .unwrap();
    p.scene = Scene::new(vec![wall]).unwrap();
    let mut pp = PathParams::default();
    pp.workspace.margin = 0;
    pp.workspace.max_extensions = 1;
    pp.workspace.extension_cells = 1;
    let sp = SearchParams::default();
    let c = RunControl::seed(0);
    let (r, s) = search_path(&p, SearchKind::AStar, &sp, &pp.workspace, &pp.adjacency, &c).unwrap();
    assert!(!r.solved && r.q.is_empty() && !r.interrupted);
    let why = r.reason.unwrap();
    assert!(why.contains("no path"), "{why}");
    assert_eq!(s.extensions, 1);
    assert!(s.expanded > 0 && s.cost.is_infinite());
    // Node budget.
    let p = example1(1.0);
    let tiny = SearchParams {
        max_nodes: 2,
        ..SearchParams::default()
    };
    let (r, s) = run(&p, SearchKind::UniformCost, &tiny, &c);
    assert!(!r.solved);
    assert!(r.reason.unwrap().contains("node budget"));
    assert_eq!(s.expanded, 2);
    // Cancellation before the start.
    let cancel = RunControl::seed(0).with_cancel(Arc::new(AtomicBool::new(true)));
    let (r, _) = run(&p, SearchKind::AStar, &SearchParams::default(), &cancel);
    assert!(!r.solved && r.interrupted);
    assert!(r.reason.unwrap().contains("cancelled"));
}

#[test]
fn dispatch_and_parameters() {
    for (name, m) in [
        ("astar", Method::AStar),
        ("uniform_cost", Method::UniformCost),
        ("greedy", Method::Greedy),
    ] {
        assert_eq!(Method::parse("method", name).unwrap(), m);
        assert_eq!(m.name(), name);
    }
    let p = example1(0.3);
    let mut params = PlannerParams::default();
    params.search.max_nodes = 50_000;
    let r = plan(&p, Method::Greedy, &params, None, &RunControl::seed(0)).unwrap();
    assert!(r.solved && r.method == Method::Greedy);
    // Bad parameters name the field.
    let bad = SearchParams {
        weight: 0.5,
        ..SearchParams::default()
    };
    let pp = PathParams::default();
    let e = search_path(
        &p,
        SearchKind::AStar,
        &bad,
        &pp.workspace,
        &pp.adjacency,
        &RunControl::seed(0),
    )
    .unwrap_err();
    assert!(e.to_string().contains("search.weight"), "{e}");
    // [planner.search] from a scenario table; unknown keys rejected.
    let t: PlannerParams = toml::from_str(
        "[search]\nmax_nodes = 10\nweight = 1.5\nstates = \"configuration\"\nrefine = true\n",
    )
    .unwrap();
    assert_eq!(t.search.max_nodes, 10);
    assert_eq!(t.search.states, StateKey::Configuration);
    assert!(t.search.refine);
    assert!(toml::from_str::<PlannerParams>("[search]\nbogus = 1\n").is_err());
}
