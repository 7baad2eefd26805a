//! Criterion benchmarks of the pumaga-core kernels the planners call per configuration.
//! Run: `cargo bench -p pumaga-bench --bench core`; the validity checks alone:
//! `cargo bench -p pumaga-bench --bench core -- validity` (the MotionBenchMaker Panda needs
//! the data, see `pumaga_core::mbm::data_dir`; without it those are skipped).

use criterion::{criterion_group, criterion_main, Criterion};
use pumaga_bench::{example1_goal, example1_start, ten_primitives, three_spheres};
use pumaga_core::collision::{self, MotionBound, MotionOptions};
use pumaga_core::dynamics;
use pumaga_core::geometry::Scene;
use pumaga_core::ik::PumaIk;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Vector3;
use pumaga_core::robots::puma560;
use pumaga_core::validity::{ValidityChecker, ValidityData, DEFAULT_MARGIN};
use pumaga_core::Model;
use rand::{Rng, SeedableRng};
use std::hint::black_box;

fn kinematics_benches(c: &mut Criterion) {
    let m = puma560();
    let q = example1_start();
    let mut d = Data::new(&m);
    c.bench_function("fk_puma560_8_points", |b| {
        b.iter(|| kinematics::forward_unchecked(&m, &mut d, black_box(&q)))
    });
    kinematics::forward_unchecked(&m, &mut d, &q);
    let mut jac = [Vector3::zeros(); 6];
    c.bench_function("point_jacobians_puma560_8_points", |b| {
        b.iter(|| {
            for p in 0..m.points.len() {
                kinematics::point_jacobian(&m, &d, p, &mut jac);
                black_box(&jac);
            }
        })
    });
    let ik = PumaIk::new(&m).unwrap();
    let target = d.tool;
    c.bench_function("ik_puma560_closed_form_8_branches", |b| {
        b.iter(|| black_box(ik.solve(black_box(&target), &q).unwrap()))
    });
}

fn dynamics_benches(c: &mut Criterion) {
    let m = puma560();
    let mut d = dynamics::Data::new(&m);
    let q = example1_start();
    let qd = [0.3, -0.2, 0.5, 0.1, -0.4, 0.2];
    let qdd = [1.0, 0.5, -0.7, 0.2, 0.3, -0.1];
    let mut tau = [0.0; 6];
    c.bench_function("rnea_puma560", |b| {
        b.iter(|| {
            dynamics::rnea_unchecked(
                &m,
                &mut d,
                black_box(&q),
                black_box(&qd),
                black_box(&qdd),
                &mut tau,
            )
        })
    });
    let mut mm = [0.0; 36];
    c.bench_function("mass_matrix_puma560", |b| {
        b.iter(|| dynamics::mass_matrix_unchecked(&m, &mut d, black_box(&q), &mut mm))
    });
}

fn collision_benches(c: &mut Criterion) {
    let m = puma560();
    let scene = ten_primitives();
    let q = example1_start();
    let mut d = Data::new(&m);
    kinematics::forward_unchecked(&m, &mut d, &q);
    c.bench_function("clearance_puma560_10_primitives", |b| {
        b.iter(|| black_box(collision::clearance(&m, black_box(&d), &scene)))
    });
    // The same relative geometry with nothing axis-aligned: scene and robot base turned 30°.
    let angle = 30f64.to_radians();
    let scene_r = pumaga_bench::ten_primitives_rotated(angle);
    let mut mr = puma560();
    mr.base = pumaga_core::Pose::from_parts(
        pumaga_core::nalgebra::Translation3::identity(),
        pumaga_core::nalgebra::Rotation3::from_axis_angle(
            &pumaga_core::nalgebra::Vector3::z_axis(),
            angle,
        ),
    );
    let mut dr = Data::new(&mr);
    kinematics::forward_unchecked(&mr, &mut dr, &q);
    let (c0, c1) = (
        collision::clearance(&m, &d, &scene),
        collision::clearance(&mr, &dr, &scene_r),
    );
    assert!(
        (c0.distance - c1.distance).abs() < 1e-9,
        "{} vs {}",
        c0.distance,
        c1.distance
    );
    c.bench_function("clearance_puma560_10_primitives_rotated", |b| {
        b.iter(|| black_box(collision::clearance(&mr, black_box(&dr), &scene_r)))
    });
    c.bench_function("fk_and_clearance_puma560_10_primitives", |b| {
        b.iter(|| {
            kinematics::forward_unchecked(&m, &mut d, black_box(&q));
            black_box(collision::clearance(&m, &d, &scene))
        })
    });
    // One adjacent-configuration-sized motion (a few degrees per joint) and the whole
    // Example 1 start→goal motion among the three spheres.
    let scene3 = three_spheres();
    let bound = MotionBound::new(&m).unwrap();
    let opts = MotionOptions::default();
    let qa = example1_start();
    let mut qb = qa;
    for (k, v) in qb.iter_mut().enumerate() {
        *v += 0.03 * (k as f64 + 1.0) / 6.0;
    }
    c.bench_function("motion_check_puma560_small_step_3_spheres", |b| {
        b.iter(|| {
            black_box(
                collision::motion_is_free(&m, &mut d, &scene3, &bound, &qa, black_box(&qb), &opts)
                    .unwrap(),
            )
        })
    });
    let goal = example1_goal();
    c.bench_function("motion_check_puma560_start_to_goal_3_spheres", |b| {
        b.iter(|| {
            black_box(
                collision::motion_is_free(
                    &m,
                    &mut d,
                    &scene3,
                    &bound,
                    &qa,
                    black_box(&goal),
                    &opts,
                )
                .unwrap(),
            )
        })
    });
}

/// Configurations and motions for the validity benchmarks, each pool cycled through one per
/// iteration.
struct Pools {
    valid: Vec<Vec<f64>>,
    invalid: Vec<Vec<f64>>,
    free: Vec<(Vec<f64>, Vec<f64>)>,
    colliding: Vec<(Vec<f64>, Vec<f64>)>,
}

/// Random configurations within the limits split by validity, and motions of random length up
/// to `step` (rad per joint) from valid configurations, split into free (accepted by the
/// checker) and colliding (valid ends, rejected, and `motion_is_free` rejects too).
fn pools(
    m: &Model,
    scene: &Scene,
    checker: &ValidityChecker,
    step: f64,
    seed: u64,
    n: usize,
) -> Pools {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut vd = ValidityData::new(checker);
    let mut kd = Data::new(m);
    let bound = MotionBound::new(m).unwrap();
    let mut p = Pools {
        valid: Vec::new(),
        invalid: Vec::new(),
        free: Vec::new(),
        colliding: Vec::new(),
    };
    let random = |rng: &mut rand_chacha::ChaCha8Rng| -> Vec<f64> {
        m.joints
            .iter()
            .map(|j| rng.random_range(j.limits.min..=j.limits.max))
            .collect()
    };
    let mut tries = 0;
    while (p.valid.len() < n || p.invalid.len() < n) && tries < 1_000_000 {
        tries += 1;
        let q = random(&mut rng);
        if checker.config_valid(&mut vd, &q) {
            if p.valid.len() < n {
                p.valid.push(q);
            }
        } else if p.invalid.len() < n {
            p.invalid.push(q);
        }
    }
    let mut k = 0;
    while (p.free.len() < n || p.colliding.len() < n) && k < 100 * n {
        let qa = &p.valid[k % p.valid.len()];
        k += 1;
        let qb: Vec<f64> = qa
            .iter()
            .zip(&m.joints)
            .map(|(v, j)| (v + rng.random_range(-step..step)).clamp(j.limits.min, j.limits.max))
            .collect();
        if !checker.config_valid(&mut vd, &qb) {
            continue;
        }
        if checker.motion_valid(&mut vd, qa, &qb) {
            if p.free.len() < n {
                p.free.push((qa.clone(), qb));
            }
        } else if p.colliding.len() < n
            && !collision::motion_is_free(
                m,
                &mut kd,
                scene,
                &bound,
                qa,
                &qb,
                &MotionOptions::default(),
            )
            .unwrap()
            .free
        {
            p.colliding.push((qa.clone(), qb));
        }
    }
    p
}

/// Config and motion checks per second on one robot and scene, beside `clearance` (with FK
/// and self-clearance) per configuration and `motion_is_free` per motion.
fn validity_group(c: &mut Criterion, name: &str, m: &Model, scene: &Scene, step: f64) {
    let checker = ValidityChecker::new(m, scene, DEFAULT_MARGIN).unwrap();
    let p = pools(m, scene, &checker, step, 7, 256);
    let mut vd = ValidityData::new(&checker);
    let mut kd = Data::new(m);
    let bound = MotionBound::new(m).unwrap();
    let evals: usize = p
        .free
        .iter()
        .map(|(a, b)| {
            checker.motion_valid(&mut vd, a, b);
            vd.evaluations
        })
        .sum();
    let evals_colliding: usize = p
        .colliding
        .iter()
        .map(|(a, b)| {
            checker.motion_valid(&mut vd, a, b);
            vd.evaluations
        })
        .sum();
    let mif_steps: usize = p
        .free
        .iter()
        .map(|(a, b)| {
            collision::motion_is_free(m, &mut kd, scene, &bound, a, b, &MotionOptions::default())
                .unwrap()
                .steps
        })
        .sum();
    eprintln!(
        "{name}: {} segments, {} pairs, {} obstacles; groups {:?}; pools: {} valid, {} invalid, \
         {} free, {} colliding motions; mean group evaluations per free motion {:.1} \
         (motion_is_free steps {:.1}), per colliding motion {:.1}",
        m.segments.len(),
        m.self_collision_pairs.len(),
        scene.len(),
        checker.group_counts(),
        p.valid.len(),
        p.invalid.len(),
        p.free.len(),
        p.colliding.len(),
        evals as f64 / p.free.len().max(1) as f64,
        mif_steps as f64 / p.free.len().max(1) as f64,
        evals_colliding as f64 / p.colliding.len().max(1) as f64,
    );
    let mut g = c.benchmark_group(format!("validity/{name}"));
    let cycle = |len: usize, i: &mut usize| {
        *i = (*i + 1) % len;
        *i
    };
    for (label, pool) in [("config_valid", &p.valid), ("config_invalid", &p.invalid)] {
        if pool.is_empty() {
            continue;
        }
        let mut i = 0;
        g.bench_function(label, |b| {
            b.iter(|| {
                black_box(
                    checker.config_valid(&mut vd, black_box(&pool[cycle(pool.len(), &mut i)])),
                )
            })
        });
        let mut i = 0;
        g.bench_function(format!("{label}_by_clearance"), |b| {
            b.iter(|| {
                let q = &pool[cycle(pool.len(), &mut i)];
                kinematics::forward_unchecked(m, &mut kd, black_box(q));
                black_box((
                    collision::clearance(m, &kd, scene).distance,
                    collision::self_clearance(m, &kd).distance,
                ))
            })
        });
    }
    for (label, pool) in [("motion_free", &p.free), ("motion_colliding", &p.colliding)] {
        if pool.is_empty() {
            continue;
        }
        let mut i = 0;
        g.bench_function(label, |b| {
            b.iter(|| {
                let (qa, qb) = &pool[cycle(pool.len(), &mut i)];
                black_box(checker.motion_valid(&mut vd, black_box(qa), black_box(qb)))
            })
        });
        let mut i = 0;
        g.bench_function(format!("{label}_by_motion_is_free"), |b| {
            b.iter(|| {
                let (qa, qb) = &pool[cycle(pool.len(), &mut i)];
                black_box(
                    collision::motion_is_free(
                        m,
                        &mut kd,
                        scene,
                        &bound,
                        qa,
                        qb,
                        &MotionOptions::default(),
                    )
                    .unwrap()
                    .free,
                )
            })
        });
    }
    g.finish();
}

fn validity_benches(c: &mut Criterion) {
    let m = puma560();
    validity_group(c, "puma560_3_spheres", &m, &three_spheres(), 0.3);
    validity_group(c, "puma560_10_primitives", &m, &ten_primitives(), 0.3);
    match pumaga_core::mbm::data_dir() {
        Some(dir) => {
            let panda = pumaga_core::mbm::robot_model(&dir, "panda").unwrap();
            let set = pumaga_core::mbm::load_mbm(dir.join("mbm_panda.json")).unwrap();
            let problem = &set.problems["table_pick"][0];
            let scene = problem
                .scene(pumaga_core::mbm::CylinderModel::Exact)
                .unwrap();
            validity_group(c, "panda_table_pick", &panda, &scene, 0.5);
        }
        None => eprintln!(
            "validity/panda_table_pick skipped: no MotionBenchMaker data (set PUMAGA_MBM_DIR)"
        ),
    }
}

criterion_group!(
    benches,
    kinematics_benches,
    dynamics_benches,
    collision_benches,
    validity_benches
);
criterion_main!(benches);
