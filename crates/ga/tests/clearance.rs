//! The clearance margin (`[limits] clearance`): every planner keeps it, checked
//! independently on the returned motion with the unpadded robot; start or goal closer than
//! the margin is an error naming the key.

use pumaga_core::collision::clearance;
use pumaga_core::kinematics::{forward, Data};
use pumaga_ga::planner::{plan, Method, PlannerParams};
use pumaga_ga::sampling::{uniform_times, Motion};
use pumaga_ga::scenario::{load_scenario, parse_scenario};
use pumaga_ga::{PlanResult, PlanningProblem, RunControl};
use std::path::{Path, PathBuf};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

/// The smallest obstacle clearance of the unpadded robot along the returned motion: the
/// joint-linear path densely sampled, or the timed motion.
fn sampled_clearance(p: &PlanningProblem, r: &PlanResult) -> f64 {
    let mut d = Data::new(&p.model);
    let mut least = f64::INFINITY;
    let mut at = |q: &[f64]| {
        forward(&p.model, &mut d, q).unwrap();
        least = least.min(clearance(&p.model, &d, &p.scene).distance);
    };
    match Motion::of_result(r, None).unwrap() {
        Some(mut m) => {
            let s = m.samples(None, &uniform_times(m.duration(), 4001)).unwrap();
            s.q.iter().for_each(|q| at(q));
        }
        None => {
            for w in r.q.windows(2) {
                for k in 0..=200 {
                    let u = k as f64 / 200.0;
                    let q: Vec<f64> = w[0]
                        .iter()
                        .zip(&w[1])
                        .map(|(a, b)| a + u * (b - a))
                        .collect();
                    at(&q);
                }
            }
        }
    }
    least
}

/// The largest margin start and goal allow: their obstacle clearance, half their
/// self-clearance.
fn room(p: &PlanningProblem) -> f64 {
    let mut d = Data::new(&p.model);
    let mut least = f64::INFINITY;
    for q in [&p.start, &p.goal] {
        forward(&p.model, &mut d, q).unwrap();
        least = least.min(clearance(&p.model, &d, &p.scene).distance);
        least = least.min(0.5 * pumaga_core::collision::self_clearance(&p.model, &d).distance);
    }
    least
}

#[test]
fn every_planner_keeps_the_margin() {
    // A scene where the plan without a margin passes closer than start and goal allow.
    let mut chosen = None;
    for f in [
        "example1_cyl3",
        "example1_plate3",
        "example1_sphere3",
        "example1_sphere1",
    ] {
        let s = load_scenario(repo(&format!("scenarios/thesis/{f}.toml"))).unwrap();
        let params = s.planner_params().unwrap();
        let free = plan(
            &s.problem,
            Method::RrtConnect,
            &params,
            None,
            &RunControl::seed(0),
        );
        let free_c = sampled_clearance(&s.problem, &free.unwrap());
        if free_c < 0.5 * room(&s.problem) {
            chosen = Some((s, params));
            break;
        }
    }
    let (s, mut params) = chosen.expect("a scene whose free plan passes close to an obstacle");
    params.path.ga.max_generations = 20;
    params.timing.ga.max_generations = 10;
    let room = room(&s.problem);
    for margin in [0.5 * room, 0.8 * room] {
        let mut p = s.problem.clone();
        p.limits.clearance = Some(margin);
        for method in [Method::RrtConnect, Method::Path, Method::Indirect] {
            let r = plan(&p, method, &params, None, &RunControl::seed(0)).unwrap();
            assert!(r.solved, "{method:?} {margin}: {:?}", r.reason);
            assert!(r.verification.collision_free);
            assert!(
                r.metrics.min_clearance >= margin,
                "{method:?}: {}",
                r.metrics.min_clearance
            );
            let c = sampled_clearance(&s.problem, &r);
            assert!(
                c >= margin - 1e-6,
                "{method:?} {margin}: sampled clearance {c}"
            );
            // The reported clearance is the robot's own (the verification's samples), not the
            // padded robot's (a margin less).
            let reported = r.metrics.min_clearance;
            assert!((reported - c).abs() < 0.1 * margin, "{reported} vs {c}");
        }
    }
}

#[test]
fn start_or_goal_inside_the_margin_is_refused_naming_the_key() {
    let text = std::fs::read_to_string(repo("scenarios/thesis/example1_sphere1.toml")).unwrap();
    let s = load_scenario(repo("scenarios/thesis/example1_sphere1.toml")).unwrap();
    let start_c = room(&s.problem);
    let with = |m: f64| {
        let t = text.replace("[start]", &format!("[limits]\nclearance = {m}\n[start]"));
        parse_scenario(&t, "margin.toml", &repo("scenarios/thesis"))
    };
    let ok = with(0.5 * start_c).unwrap();
    assert!((ok.problem.limits.clearance.unwrap() - 0.5 * start_c).abs() < 1e-12);
    let e = with(2.0 * start_c).unwrap_err().to_string();
    assert!(
        e.contains("margin.toml") && e.contains("limits.clearance") && e.contains("start"),
        "{e}"
    );
    let e = with(-1.0).unwrap_err().to_string();
    assert!(e.contains("limits.clearance"), "{e}");
    let mut p = s.problem.clone();
    p.limits.clearance = Some(2.0 * start_c);
    let e = plan(
        &p,
        Method::Path,
        &PlannerParams::default(),
        None,
        &RunControl::seed(0),
    );
    assert!(e.unwrap_err().to_string().contains("limits.clearance"));
}
