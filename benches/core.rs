//! Criterion benchmarks of the pumaga-core kernels the planners call per configuration.
//! Run: `cargo bench -p pumaga-bench --bench core`.

use criterion::{criterion_group, criterion_main, Criterion};
use pumaga_bench::{example1_goal, example1_start, ten_primitives, three_spheres};
use pumaga_core::collision::{self, MotionBound, MotionOptions};
use pumaga_core::dynamics;
use pumaga_core::ik::PumaIk;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Vector3;
use pumaga_core::robots::puma560;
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

criterion_group!(
    benches,
    kinematics_benches,
    dynamics_benches,
    collision_benches
);
criterion_main!(benches);
