//! Criterion benchmarks of the pumaga-core kernels the planners call per configuration.
//! Run: `cargo bench -p pumaga-bench --bench core`.

use criterion::{criterion_group, criterion_main, Criterion};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Vector3;
use pumaga_core::robots::puma560;
use std::hint::black_box;

/// Example 1's start configuration (thesis Table 3.1) in radians.
const Q: [f64; 6] = [1.0313, -2.5374, 0.2274, 0.0197, 0.5529, 0.0];

fn kinematics_benches(c: &mut Criterion) {
    let m = puma560();
    let mut d = Data::new(&m);
    c.bench_function("fk_puma560_8_points", |b| {
        b.iter(|| kinematics::forward_unchecked(&m, &mut d, black_box(&Q)))
    });
    kinematics::forward_unchecked(&m, &mut d, &Q);
    let mut jac = [Vector3::zeros(); 6];
    c.bench_function("point_jacobians_puma560_8_points", |b| {
        b.iter(|| {
            for p in 0..m.points.len() {
                kinematics::point_jacobian(&m, &d, p, &mut jac);
                black_box(&jac);
            }
        })
    });
}

criterion_group!(benches, kinematics_benches);
criterion_main!(benches);
