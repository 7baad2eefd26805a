//! RRT-Connect in joint space (`rrt_connect`): every returned path passes the conservative
//! verification, the same seed gives the same path on any number of threads, it solves
//! random Puma problems whose joint-space straight line is blocked, and MotionBenchMaker
//! problems on the spherized Panda (data read in place, skipped when absent).

use pumaga_core::collision::{self, MotionOptions};
use pumaga_core::geometry::{Obstacle, Scene, Sphere};
use pumaga_core::kinematics::Data;
use pumaga_core::mbm::{data_dir, load_mbm, CylinderModel};
use pumaga_core::nalgebra::Point3;
use pumaga_core::validity::ValidityData;
use pumaga_ga::control::RunControl;
use pumaga_ga::rrt::{joint_length, search, RrtParams};
use pumaga_ga::scenario::load_scenario;
use pumaga_ga::{plan, Limits, Method, PlanResult, PlannerParams, PlanningProblem};
use rand::{Rng, SeedableRng};

fn repo(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn rrt(problem: &PlanningProblem, seed: u64) -> PlanResult {
    plan(
        problem,
        Method::RrtConnect,
        &PlannerParams::default(),
        None,
        &RunControl::seed(seed),
    )
    .unwrap()
}

/// The conservative motion check of the final verification, called directly.
fn free(problem: &PlanningProblem, a: &[f64], b: &[f64]) -> bool {
    let opts = MotionOptions {
        self_collision: problem.self_collision,
        ..MotionOptions::default()
    };
    let mut d = Data::new(&problem.model);
    collision::motion_is_free(
        &problem.model,
        &mut d,
        &problem.scene,
        &problem.motion_bound,
        a,
        b,
        &opts,
    )
    .unwrap()
    .free
}

/// The checks every returned path must pass, made here again from the problem alone.
fn assert_valid(problem: &PlanningProblem, r: &PlanResult) {
    assert!(r.solved, "{:?}", r.reason);
    assert!(r.verification.passed(), "{:?}", r.verification);
    assert_eq!(r.q.first().unwrap(), &problem.start);
    assert_eq!(r.q.last().unwrap(), &problem.goal);
    for w in r.q.windows(2) {
        assert!(free(problem, &w[0], &w[1]));
    }
    for q in &r.q {
        for (x, j) in q.iter().zip(&problem.model.joints) {
            assert!(*x >= j.limits.min && *x <= j.limits.max);
        }
    }
    let t_first = r.metrics.t_first.expect("t_first");
    assert!(t_first >= 0.0 && t_first <= r.metrics.t_c);
}

#[test]
fn thesis_example1_is_solved_and_verified() {
    for name in ["example1_cyl3", "example1_plate3", "example3"] {
        let s = load_scenario(repo(&format!("scenarios/thesis/{name}.toml"))).unwrap();
        let r = rrt(&s.problem, 0);
        assert_valid(&s.problem, &r);
        assert_eq!(r.method, Method::RrtConnect);
        // The straight line in joint space is the lower bound of the joint length.
        let direct = joint_length(&[s.problem.start.clone(), s.problem.goal.clone()]);
        assert!(joint_length(&r.q) >= direct - 1e-12);
    }
}

#[test]
fn same_seed_same_path_on_any_thread_count() {
    let s = load_scenario(repo("scenarios/thesis/example1_plate3.toml")).unwrap();
    let on = |threads: usize, seed: u64| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| rrt(&s.problem, seed))
    };
    let a = on(1, 7);
    for t in [2, 4] {
        let b = on(t, 7);
        assert_eq!(a.q, b.q, "{t} threads");
        assert_eq!(a.metrics.d_s, b.metrics.d_s);
    }
    // Another seed is another search (the attempts draw from the seed's streams).
    let c = on(2, 8);
    assert_valid(&s.problem, &c);
}

/// A random Puma 560 problem: start and goal anywhere in the joint ranges, 1–3 spheres
/// placed on the joint-space straight line between them (so that it is blocked), none
/// touching the start or the goal.
fn random_puma_problem(rng: &mut rand_chacha::ChaCha8Rng) -> Option<PlanningProblem> {
    let model = pumaga_core::robots::puma560();
    let ranges: Vec<(f64, f64)> = model
        .joints
        .iter()
        .map(|j| (j.limits.min, j.limits.max))
        .collect();
    let draw = |rng: &mut rand_chacha::ChaCha8Rng| -> Vec<f64> {
        ranges
            .iter()
            .map(|&(lo, hi)| rng.random_range(lo..=hi))
            .collect()
    };
    let start = draw(rng);
    let goal = draw(rng);
    let mut d = Data::new(&model);
    let mut obstacles = Vec::new();
    for _ in 0..rng.random_range(1..=3usize) {
        let t = rng.random_range(0.3..0.7);
        let q: Vec<f64> = start
            .iter()
            .zip(&goal)
            .map(|(a, b)| a + t * (b - a))
            .collect();
        pumaga_core::kinematics::forward(&model, &mut d, &q).unwrap();
        let p = d.tool.translation.vector;
        obstacles.push(Obstacle::Sphere(Sphere {
            center: Point3::new(p.x, p.y, p.z),
            radius: rng.random_range(0.05..0.15),
        }));
    }
    let scene = Scene::new(obstacles).ok()?;
    let problem = PlanningProblem::new(model, scene, start, goal, Limits::default()).ok()?;
    // Only problems the straight line does not solve.
    (!free(&problem, &problem.start, &problem.goal)).then_some(problem)
}

#[test]
fn random_puma_problems_with_a_blocked_straight_line() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut tried = 0;
    while tried < 10 {
        let Some(problem) = random_puma_problem(&mut rng) else {
            continue;
        };
        tried += 1;
        let r = rrt(&problem, tried as u64);
        assert_valid(&problem, &r);
        assert!(r.q.len() >= 3, "a blocked line needs a waypoint");
    }
}

#[test]
fn a_spent_budget_returns_unsolved_with_a_reason() {
    let s = load_scenario(repo("scenarios/thesis/example1_plate3.toml")).unwrap();
    let params = PlannerParams {
        rrt: RrtParams {
            max_samples: 1,
            ..RrtParams::default()
        },
        ..PlannerParams::default()
    };
    let r = plan(
        &s.problem,
        Method::RrtConnect,
        &params,
        None,
        &RunControl::seed(0),
    )
    .unwrap();
    if !r.solved {
        assert!(r.reason.unwrap().contains("max_samples"));
        assert!(r.q.is_empty());
    }
    let bad = PlannerParams {
        rrt: RrtParams {
            attempts: 0,
            ..RrtParams::default()
        },
        ..PlannerParams::default()
    };
    let e = plan(
        &s.problem,
        Method::RrtConnect,
        &bad,
        None,
        &RunControl::seed(0),
    )
    .unwrap_err();
    assert!(e.to_string().contains("attempts"), "{e}");
}

#[test]
fn motionbenchmaker_panda_problems() {
    motionbenchmaker_problems("panda", 3);
}

/// The UR5, whose self-collision pairs include links that stay close: 20 problems per set,
/// enough that a motion check which over-steps a grazing pair returns a motion the final
/// check rejects.
#[test]
fn motionbenchmaker_ur5_problems() {
    motionbenchmaker_problems("ur5", 20);
}

/// The first `per_set` valid problems of every set of `robot`: all solved, and every motion
/// returned accepted by the checker and by the final conservative check.
fn motionbenchmaker_problems(robot: &str, per_set: usize) {
    let Some(dir) = data_dir() else {
        eprintln!("skipped: no MotionBenchMaker data (set PUMAGA_MBM_DIR)");
        return;
    };
    let model = pumaga_core::mbm::robot_model(&dir, robot).unwrap();
    let file = load_mbm(dir.join(format!("mbm_{robot}.json"))).unwrap();
    let mut solved = 0;
    let mut total = 0;
    for (set, problems) in &file.problems {
        for p in problems
            .iter()
            .filter(|p| p.vamp_valid != Some(false))
            .take(per_set)
        {
            let scene = p.scene(CylinderModel::Capsule).unwrap();
            let Ok(problem) = PlanningProblem::new(
                model.clone(),
                scene,
                p.start.clone(),
                p.goals[0].clone(),
                Limits::default(),
            ) else {
                continue; // start or goal invalid for our (exact) model
            };
            total += 1;
            let checker = problem.validity_checker().unwrap();
            let report = search(
                &checker,
                &problem.joint_ranges(),
                &problem.start,
                &problem.goal,
                &RrtParams::default(),
                &RunControl::seed(0).with_time_budget(10.0).unwrap(),
            )
            .unwrap();
            let Some(best) = report.best else {
                eprintln!("{set} {}: not solved", p.index);
                continue;
            };
            // Every motion the search returns is accepted by the checker and the final
            // conservative check.
            let mut data = ValidityData::new(&checker);
            for w in best.q.windows(2) {
                assert!(checker.motion_valid(&mut data, &w[0], &w[1]));
                assert!(free(&problem, &w[0], &w[1]), "{set} {}", p.index);
            }
            solved += 1;
        }
    }
    eprintln!("MotionBenchMaker {robot}: {solved}/{total} solved");
    assert!(total >= 15, "{total} problems usable");
    assert_eq!(solved, total);
}

/// The `path` method with its joint-space front end on the problems the thesis' grid
/// cannot serve: solved and verified, and never longer than the front end alone (the grid
/// GA's path is kept only when shorter).
#[test]
fn path_method_solves_random_puma_problems_through_its_front_end() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let with = |creation: usize| PlannerParams {
        path: pumaga_ga::path::PathParams {
            grid_creation_steps: Some(creation),
            ..Default::default()
        },
        ..PlannerParams::default()
    };
    let mut tried = 0;
    while tried < 4 {
        let Some(problem) = random_puma_problem(&mut rng) else {
            continue;
        };
        tried += 1;
        let run = |params: &PlannerParams| {
            plan(&problem, Method::Path, params, None, &RunControl::seed(1)).unwrap()
        };
        let front_only = run(&with(1));
        assert_valid(&problem, &front_only);
        let both = run(&with(10000));
        assert_valid(&problem, &both);
        assert_eq!(both.method, Method::Path);
        assert!(both.metrics.d_s <= front_only.metrics.d_s + 1e-12);
        // Indirect times the same kind of path, and the direct method falls back to it when
        // its grid cannot serve the problem.
        let mut timed = problem.clone();
        timed.limits = Limits::from_model(&timed.model);
        for method in [Method::Indirect, Method::Trajectory] {
            let r = plan(&timed, method, &with(1), None, &RunControl::seed(1)).unwrap();
            assert!(r.solved, "{method}: {:?}", r.reason);
            assert!(r.verification.passed(), "{method}");
            assert!(r.metrics.t_e.is_some_and(|t| t > 0.0), "{method}");
            assert_eq!(r.q.first(), Some(&timed.start));
            assert_eq!(r.q.last(), Some(&timed.goal));
        }
    }
}

/// Runs `f` in a rayon pool of `threads` threads.
fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn path_front_end_same_result_on_any_thread_count() {
    let s = load_scenario(repo("scenarios/thesis/example1_plate3.toml")).unwrap();
    // The default parameters: the grid GA's creation budget is a count, so the result depends
    // on the seed only.
    let params = PlannerParams::default();
    let on = |threads: usize| {
        in_pool(threads, || {
            plan(
                &s.problem,
                Method::Path,
                &params,
                None,
                &RunControl::seed(2),
            )
        })
        .unwrap()
    };
    let a = on(1);
    assert_valid(&s.problem, &a);
    for t in [2, 4] {
        let b = on(t);
        assert_eq!(a.q, b.q, "{t} threads");
        assert_eq!(a.history, b.history);
    }
}

#[test]
fn trajectory_front_end_same_result_on_any_thread_count() {
    // The direct method behind the front end: its grid GA's creations are bounded by a step
    // count too, so machine speed and thread count change nothing.
    let s = load_scenario(repo("scenarios/thesis/example1_sphere1.toml")).unwrap();
    let mut problem = s.problem.clone();
    problem.limits = Limits::from_model(&problem.model);
    let params = PlannerParams::default();
    let on = |threads: usize| {
        in_pool(threads, || {
            plan(
                &problem,
                Method::Trajectory,
                &params,
                None,
                &RunControl::seed(4),
            )
        })
        .unwrap()
    };
    let a = on(1);
    assert!(a.solved && a.verification.passed(), "{:?}", a.reason);
    let b = on(2);
    assert_eq!((a.method, &a.q, &a.t), (b.method, &b.q, &b.t));
    assert_eq!(a.history, b.history);
}
