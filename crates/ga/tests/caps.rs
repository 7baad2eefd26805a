//! Resource caps, unreachable obstacles, and stops: parameters that would exhaust memory or
//! never end are refused at validation naming the key and the cap; obstacles out of the
//! robot's reach cost nothing; cancellation and the deadline are honoured in every phase,
//! also for huge populations.

use pumaga_core::Error;
use pumaga_ga::planner::{plan, Method};
use pumaga_ga::scenario::{parse_scenario, Scenario};
use pumaga_ga::RunControl;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Thesis Example 1 without obstacles, plus `extra`.
fn example1(extra: &str) -> String {
    format!(
        "name = \"caps\"\nmethod = \"path\"\nseed = 0\n\
         units = {{ angle = \"deg\", length = \"m\" }}\n\
         [robot]\nbuiltin = \"puma560\"\n\
         [start]\nq = [59.09, -145.38, 13.03, 1.13, 31.68, 0.0]\n\
         [goal]\nq = [-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]\n{extra}"
    )
}

fn parse(text: &str) -> pumaga_core::Result<Scenario> {
    parse_scenario(text, "caps.toml", Path::new("."))
}

fn message(e: Error) -> String {
    e.to_string()
}

/// Each cap: the error names the file, the full key, the value and the cap.
#[test]
fn ga_parameters_above_their_caps_are_refused_naming_key_and_cap() {
    let cases = [
        (
            "[planner.path.ga]\npopulation_size = 100000000000\n",
            "planner.path.ga.population_size",
            "1000000",
        ),
        (
            "[planner.path.ga]\nislands = 100000000\n",
            "planner.path.ga.islands",
            "1024",
        ),
        (
            "[planner.path.ga]\npopulation_size = 2000\nislands = 1000\n",
            "planner.path.ga.population_size",
            "1000000",
        ),
        (
            "[planner.timing.ga]\nmax_generations = 1000000000000\n",
            "planner.timing.ga.max_generations",
            "1000000",
        ),
        (
            "[planner.trajectory.ga]\ncreate_attempts = 1000000\n",
            "planner.trajectory.ga.create_attempts",
            "1000",
        ),
        (
            "[planner.path.ga]\nselection = \"tournament\"\ntournament_size = 100000\n",
            "planner.path.ga.tournament_size",
            "1000",
        ),
        (
            "[planner.path.joint.ga]\npopulation_size = 100000000000\n",
            "planner.path.joint.ga.population_size",
            "1000000",
        ),
        (
            "[planner.path.joint]\nseeds_per_island = 0\n",
            "planner.path.joint.seeds_per_island",
            "0",
        ),
        (
            "[planner.path.joint.rrt]\nattempts = 0\n",
            "planner.path.joint.rrt.attempts",
            "0",
        ),
    ];
    for (extra, key, cap) in cases {
        let s = parse(&example1(extra)).unwrap();
        let e = message(s.planner_params().unwrap_err());
        assert!(
            e.contains("caps.toml") && e.contains(key) && e.contains(cap),
            "{extra}: {e}"
        );
    }
    // At the cap: accepted.
    let s = parse(&example1(
        "[planner.path.ga]\npopulation_size = 1000\nislands = 1000\nmigration_count = 7\n",
    ))
    .unwrap();
    assert!(s.planner_params().is_ok());
}

/// More than `MAX_OBSTACLES` obstacles: refused, naming `obstacles`, the count and the cap.
#[test]
fn too_many_obstacles_are_refused() {
    let n = pumaga_ga::scenario::MAX_OBSTACLES + 1;
    let one = "[[obstacles]]\ntype = \"sphere\"\ncenter = [30, 0, 0]\nradius = 0.1\n";
    let e = message(parse(&example1(&one.repeat(n))).unwrap_err());
    assert!(
        e.contains("caps.toml") && e.contains("obstacles") && e.contains(&format!("{n}")),
        "{e}"
    );
    assert!(e.contains("100000"), "{e}");
}

/// A cylisphere whose axis ends coincide is rejected (a ball is a `sphere`).
#[test]
fn a_cylisphere_with_equal_ends_is_rejected() {
    let text = example1(
        "[[obstacles]]\ntype = \"cylisphere\"\na = [1, 1, 1]\nb = [1, 1, 1]\nradius = 0.1\n",
    );
    let e = message(parse(&text).unwrap_err());
    assert!(
        e.contains("caps.toml") && e.contains("obstacles[0].b") && e.contains("sphere"),
        "{e}"
    );
    // Distinct ends: accepted.
    let ok = example1(
        "[[obstacles]]\ntype = \"capsule\"\na = [1, 1, 1]\nb = [1, 1, 1.5]\nradius = 0.1\n",
    );
    assert!(parse(&ok).is_ok());
}

/// Errors of the planner name the scenario key: the workspace grid's `max_points`, and
/// timing knots that are all the same configuration (at load, as `timing.knots`, not
/// `limits`).
#[test]
fn planning_errors_name_the_file_and_the_scenario_key() {
    let s = parse(&example1(
        "[planner.path]\ngrid = true\n[planner.path.workspace]\nmax_points = 10\n",
    ))
    .unwrap();
    for method in [Method::Path, Method::Indirect] {
        let e = plan(
            &s.problem,
            method,
            &s.planner_params().unwrap(),
            None,
            &RunControl::seed(0),
        )
        .unwrap_err();
        let e = message(s.locate(method, e));
        assert!(
            e.contains("caps.toml") && e.contains("`planner.path.workspace.max_points`"),
            "{e}"
        );
    }
    let text = "name = \"k\"\nmethod = \"timing\"\n\
                units = { angle = \"deg\", length = \"m\" }\n\
                [robot]\nbuiltin = \"puma560\"\n\
                [limits]\nvelocity = [100, 95, 100, 150, 130, 110]\n\
                [timing]\nknots = [[10, 15, 45, 5, 10, 6], [10, 15, 45, 5, 10, 6]]\n";
    let e = message(parse(text).unwrap_err());
    assert!(
        e.contains("caps.toml") && e.contains("`timing.knots`") && !e.contains("`limits`"),
        "{e}"
    );
}

/// Obstacles the robot cannot reach are dropped: a 1 mm sphere 8 m away, or 20 000 tiny
/// spheres 20 m away, leave the free-space plan exactly as it is without them.
#[test]
fn unreachable_obstacles_change_nothing() {
    let free = parse(&example1("")).unwrap();
    let params = free.planner_params().unwrap();
    let reference = plan(
        &free.problem,
        Method::Path,
        &params,
        None,
        &RunControl::seed(0),
    )
    .unwrap();
    assert!(reference.solved);
    let mut ring = String::new();
    for i in 0..20_000 {
        let a = std::f64::consts::TAU * i as f64 / 20_000.0;
        ring += &format!(
            "[[obstacles]]\ntype = \"sphere\"\ncenter = [{}, {}, 0]\nradius = 0.001\n",
            20.0 * a.cos(),
            20.0 * a.sin()
        );
    }
    let tiny = "[[obstacles]]\ntype = \"sphere\"\ncenter = [5, 5, 5]\nradius = 0.001\n";
    for obstacles in [tiny.to_string(), ring] {
        let s = parse(&example1(&obstacles)).unwrap();
        assert!(!s.problem.scene.is_empty());
        assert!(s.problem.reachable().unwrap().scene.is_empty());
        let t0 = Instant::now();
        let r = plan(
            &s.problem,
            Method::Path,
            &params,
            None,
            &RunControl::seed(0),
        )
        .unwrap();
        assert!(r.solved, "{:?}", r.reason);
        assert_eq!(r.q, reference.q);
        assert!(t0.elapsed() < Duration::from_secs(30), "{:?}", t0.elapsed());
    }
    // An obstacle within reach stays.
    let near = "[[obstacles]]\ntype = \"sphere\"\ncenter = [-0.85, -0.4, 0.5]\nradius = 0.15\n";
    let s = parse(&example1(&format!("{tiny}{near}"))).unwrap();
    assert_eq!(s.problem.reachable().unwrap().scene.len(), 1);
    assert!(parse(&example1(near))
        .unwrap()
        .problem
        .reachable()
        .is_none());
}

/// A huge population with a budget: the plan returns soon after the deadline (the initial
/// creations stop at it), and a cancel flag set during the creations stops them too.
#[test]
fn huge_populations_hold_the_budget_and_honour_cancellation() {
    let s = parse(&example1(
        "[planner.path]\ngrid = true\n[planner.path.ga]\npopulation_size = 1000000\nislands = 1\n",
    ))
    .unwrap();
    let params = s.planner_params().unwrap();
    let budget = 1.0;
    let control = RunControl::seed(0).with_time_budget(budget).unwrap();
    let t0 = Instant::now();
    let r = plan(&s.problem, Method::Path, &params, None, &control).unwrap();
    let wall = t0.elapsed().as_secs_f64();
    // The verification of the returned path runs after the deadline.
    assert!(wall < budget + 1.5, "{wall} s for a {budget} s budget");
    assert!(r.solved || r.reason.as_deref().unwrap_or("").contains("budget"));

    let (control, setter) = cancel_after(Duration::from_millis(500));
    let r = plan(&s.problem, Method::Path, &params, None, &control).unwrap();
    let after = setter.join().unwrap().elapsed();
    assert!(r.interrupted);
    assert!(after < Duration::from_secs(2), "{after:?} after the cancel");
}

/// Cancellation during the trajectory planner's initial creations (each a long random walk
/// of SQP steps) ends the plan within a second.
#[test]
fn cancellation_stops_trajectory_creation() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let s = pumaga_ga::scenario::load_scenario(root.join("scenarios/thesis/example1_plate3.toml"))
        .unwrap();
    let params = s.planner_params().unwrap();
    let (control, setter) = cancel_after(Duration::from_millis(500));
    let r = plan(&s.problem, Method::Trajectory, &params, None, &control).unwrap();
    let after = setter.join().unwrap().elapsed();
    assert!(r.interrupted);
    assert!(after < Duration::from_secs(2), "{after:?} after the cancel");
}

/// A control whose cancel flag a thread sets after `delay`; the thread returns when it did.
fn cancel_after(delay: Duration) -> (RunControl, std::thread::JoinHandle<Instant>) {
    let flag = Arc::new(AtomicBool::new(false));
    let control = RunControl::seed(0).with_cancel(flag.clone());
    let setter = std::thread::spawn(move || {
        std::thread::sleep(delay);
        flag.store(true, Ordering::SeqCst);
        Instant::now()
    });
    (control, setter)
}
