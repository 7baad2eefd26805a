//! MotionBenchMaker problems (VAMP's export, read in place from the data directory of
//! `pumaga_core::mbm::data_dir`) planned with RRT-Connect on the spherized robot: one JSON
//! line per problem on stdout (solved, seconds to the first path, to the shortened path and
//! for the final verification, joint-space length before and after shortening; the
//! minimum-time trajectory along the shortened path: TOPP-RA through the library's timing,
//! verified, its t_e and the seconds it took), read by `benches/mbm.py`.
//!
//! Timing limits: the URDF's velocity limits and `pumaga_core::mbm::acceleration_limits`
//! (Panda: Franka's datasheet; UR5: none published, 5 rad/s² assumed).
//!
//! Usage: cargo run --release -p pumaga-bench --bin mbm -- ROBOT [--budget S] [--threads N]
//!        [--seed K] [--per-set N] [--sets a,b] [--attempts N] [--shortcut-trials N]
//!        [--range RAD] [--topp-grid N] [--cylinders capsule|exact]
//! ROBOT is `panda` or `ur5`. Problems whose start or goal VAMP itself finds invalid are
//! skipped, as in VAMP's own benchmark. Cylinders are exact, as MotionBenchMaker and MoveIt
//! define them (`--cylinders capsule`: the capsules around them, as VAMP checks them).

use pumaga_core::mbm::{acceleration_limits, data_dir, load_mbm, robot_model, CylinderModel};
use pumaga_ga::control::RunControl;
use pumaga_ga::indirect::subdivide_path;
use pumaga_ga::result::verify_path;
use pumaga_ga::rrt::{joint_length, search, RrtParams};
use pumaga_ga::timing::{time_path, Interpolation, TimeOptimizerParams};
use pumaga_ga::{Limits, PlanningProblem};
use std::process::ExitCode;
use std::time::Instant;

struct Args {
    robot: String,
    budget: f64,
    threads: usize,
    seed: u64,
    per_set: usize,
    sets: Option<Vec<String>>,
    cylinders: CylinderModel,
    rrt: RrtParams,
    topp_grid: Option<usize>,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        robot: String::new(),
        budget: 1.0,
        threads: 1,
        seed: 0,
        per_set: usize::MAX,
        sets: None,
        cylinders: CylinderModel::Exact,
        rrt: RrtParams::default(),
        topp_grid: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match arg.as_str() {
            "--budget" => {
                a.budget = value("--budget")?
                    .parse()
                    .map_err(|e| format!("--budget: {e}"))?
            }
            "--threads" => {
                a.threads = value("--threads")?
                    .parse()
                    .map_err(|e| format!("--threads: {e}"))?
            }
            "--seed" => {
                a.seed = value("--seed")?
                    .parse()
                    .map_err(|e| format!("--seed: {e}"))?
            }
            "--per-set" => {
                a.per_set = value("--per-set")?
                    .parse()
                    .map_err(|e| format!("--per-set: {e}"))?
            }
            "--attempts" => {
                a.rrt.attempts = value("--attempts")?
                    .parse()
                    .map_err(|e| format!("--attempts: {e}"))?
            }
            "--shortcut-trials" => {
                a.rrt.shortcut_trials = value("--shortcut-trials")?
                    .parse()
                    .map_err(|e| format!("--shortcut-trials: {e}"))?
            }
            "--range" => {
                a.rrt.range = Some(
                    value("--range")?
                        .parse()
                        .map_err(|e| format!("--range: {e}"))?,
                )
            }
            "--topp-grid" => {
                a.topp_grid = Some(
                    value("--topp-grid")?
                        .parse()
                        .map_err(|e| format!("--topp-grid: {e}"))?,
                )
            }
            "--cylinders" => {
                a.cylinders = match value("--cylinders")?.as_str() {
                    "capsule" => CylinderModel::Capsule,
                    "exact" => CylinderModel::Exact,
                    v => return Err(format!("--cylinders: `{v}` is not capsule or exact")),
                }
            }
            "--sets" => a.sets = Some(value("--sets")?.split(',').map(String::from).collect()),
            r if !r.starts_with('-') && a.robot.is_empty() => a.robot = r.to_string(),
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    if a.robot != "panda" && a.robot != "ur5" {
        return Err("give the robot: panda or ur5".into());
    }
    Ok(a)
}

fn run(a: &Args) -> Result<(), String> {
    let dir = data_dir().ok_or("no MotionBenchMaker data: set PUMAGA_MBM_DIR")?;
    let model = robot_model(&dir, &a.robot).map_err(|e| e.to_string())?;
    let limits = Limits {
        velocity: Limits::from_model(&model).velocity,
        acceleration: acceleration_limits(&a.robot).map(<[f64]>::to_vec),
        ..Limits::default()
    };
    let defaults = TimeOptimizerParams::default();
    let timing = TimeOptimizerParams {
        interpolation: Interpolation::Topp,
        topp_grid_intervals: a.topp_grid.unwrap_or(defaults.topp_grid_intervals),
        ..defaults
    };
    let file = load_mbm(dir.join(format!("mbm_{}.json", a.robot))).map_err(|e| e.to_string())?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()
        .map_err(|e| e.to_string())?;
    let params = a.rrt;
    for (set, problems) in &file.problems {
        if a.sets.as_ref().is_some_and(|s| !s.contains(set)) {
            continue;
        }
        for p in problems
            .iter()
            .filter(|p| p.vamp_valid != Some(false))
            .take(a.per_set)
        {
            let scene = p.scene(a.cylinders).map_err(|e| e.to_string())?;
            let line = match PlanningProblem::new(
                model.clone(),
                scene,
                p.start.clone(),
                p.goals[0].clone(),
                limits.clone(),
            ) {
                Err(e) => format!(
                    r#"{{"set":"{set}","index":{},"usable":false,"reason":{:?}}}"#,
                    p.index,
                    e.to_string()
                ),
                Ok(problem) => pool.install(|| {
                    let t0 = Instant::now();
                    let control = RunControl::seed(a.seed)
                        .with_time_budget(a.budget)
                        .expect("positive budget");
                    let checker = match problem.validity_checker() {
                        Ok(c) => c,
                        Err(e) => {
                            return format!(
                                r#"{{"set":"{set}","index":{},"usable":false,"reason":{:?}}}"#,
                                p.index,
                                e.to_string()
                            )
                        }
                    };
                    let report = search(
                        &checker,
                        &problem.joint_ranges(),
                        &problem.start,
                        &problem.goal,
                        &params,
                        &control,
                    );
                    let t_plan = t0.elapsed().as_secs_f64();
                    match report {
                        Ok(r) if r.best.is_some() => {
                            let best = r.best.unwrap();
                            let t1 = Instant::now();
                            let ok = verify_path(&problem, &best.q)
                                .map(|(v, _)| v.passed())
                                .unwrap_or(false);
                            let t_verify = t1.elapsed().as_secs_f64();
                            let t2 = Instant::now();
                            let timed = subdivide_path(&best.q, timing.knot_spacing)
                                .and_then(|k| time_path(&problem, &k, &timing, &control));
                            let t_time = t2.elapsed().as_secs_f64();
                            let (timed_ok, t_e) = match &timed {
                                Ok(r) if r.solved => (true, r.metrics.t_e.unwrap_or(f64::NAN)),
                                _ => (false, f64::NAN),
                            };
                            let why = match &timed {
                                Ok(r) if r.solved => String::new(),
                                Ok(r) => format!(
                                    r#","timing_reason":{:?}"#,
                                    r.reason.clone().unwrap_or_default()
                                ),
                                Err(e) => format!(r#","timing_reason":{:?}"#, e.to_string()),
                            };
                            let t_e = if t_e.is_finite() { t_e.to_string() } else { "null".into() };
                            format!(
                                r#"{{"set":"{set}","index":{},"usable":true,"solved":{ok},"t_first":{},"t_plan":{t_plan},"t_verify":{t_verify},"timed":{timed_ok},"t_e":{t_e},"t_time":{t_time},"raw_length":{},"length":{},"waypoints":{},"samples":{}{why}}}"#,
                                p.index,
                                r.t_first.unwrap_or(t_plan),
                                joint_length(&best.raw),
                                joint_length(&best.q),
                                best.q.len(),
                                r.samples
                            )
                        }
                        _ => format!(
                            r#"{{"set":"{set}","index":{},"usable":true,"solved":false,"t_plan":{t_plan}}}"#,
                            p.index
                        ),
                    }
                }),
            };
            println!("{line}");
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match parse_args().and_then(|a| run(&a)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mbm: {e}");
            ExitCode::from(2)
        }
    }
}
