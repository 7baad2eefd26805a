//! Proves that the hot kernels allocate nothing: a counting global allocator records every
//! heap allocation made by the current thread while a kernel runs.

use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Vector3;
use pumaga_core::robots::puma560;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Number of heap allocations `f` makes on this thread.
fn allocations_of(mut f: impl FnMut()) -> usize {
    let before = ALLOCATIONS.with(|c| c.get());
    f();
    ALLOCATIONS.with(|c| c.get()) - before
}

const Q: [f64; 6] = [1.0313, -2.5374, 0.2274, 0.0197, 0.5529, 0.0];

#[test]
fn counting_allocator_sees_allocations() {
    // The instrument itself must be able to fail.
    assert!(allocations_of(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);
}

#[test]
fn forward_kinematics_allocates_nothing() {
    let m = puma560();
    let mut d = Data::new(&m);
    let n = allocations_of(|| {
        for _ in 0..100 {
            kinematics::forward(&m, &mut d, std::hint::black_box(&Q)).unwrap();
        }
    });
    assert_eq!(n, 0);
}

#[test]
fn point_jacobians_allocate_nothing() {
    let m = puma560();
    let mut d = Data::new(&m);
    kinematics::forward(&m, &mut d, &Q).unwrap();
    let mut jac = [Vector3::zeros(); 6];
    let n = allocations_of(|| {
        for p in 0..m.points.len() {
            kinematics::point_jacobian(&m, &d, p, &mut jac);
        }
    });
    assert_eq!(n, 0);
}

#[test]
fn rnea_and_mass_matrix_allocate_nothing() {
    use pumaga_core::dynamics;
    let m = puma560();
    let mut d = dynamics::Data::new(&m);
    let (qd, qdd) = (
        [0.3, -0.2, 0.5, 0.1, -0.4, 0.2],
        [1.0, 0.5, -0.7, 0.2, 0.3, -0.1],
    );
    let mut tau = [0.0; 6];
    let mut mm = [0.0; 36];
    let n = allocations_of(|| {
        for _ in 0..100 {
            dynamics::rnea(&m, &mut d, &Q, &qd, &qdd, &mut tau).unwrap();
            dynamics::mass_matrix_unchecked(&m, &mut d, &Q, &mut mm);
        }
    });
    assert_eq!(n, 0);
    assert!(tau.iter().any(|t| *t != 0.0));
}

#[test]
fn clearance_and_motion_check_allocate_nothing() {
    use pumaga_core::collision::{self, MotionBound, MotionOptions};
    let m = puma560();
    let scene = pumaga_bench::ten_primitives();
    let scene3 = pumaga_bench::three_spheres();
    let bound = MotionBound::new(&m).unwrap();
    let opts = MotionOptions::default();
    let mut d = Data::new(&m);
    let qa = pumaga_bench::example1_start();
    let qb = pumaga_bench::example1_goal();
    let mut total = 0.0;
    let n = allocations_of(|| {
        kinematics::forward_unchecked(&m, &mut d, &Q);
        total += collision::clearance(&m, &d, &scene).distance;
        let c = collision::motion_is_free(&m, &mut d, &scene3, &bound, &qa, &qb, &opts).unwrap();
        total += c.min_clearance;
    });
    assert_eq!(n, 0);
    assert!(total.is_finite());
}

#[test]
fn closed_form_ik_allocates_nothing() {
    use pumaga_core::ik::PumaIk;
    let m = puma560();
    let ik = PumaIk::new(&m).unwrap();
    let mut d = Data::new(&m);
    kinematics::forward_unchecked(&m, &mut d, &Q);
    let target = d.tool;
    let mut count = 0;
    let n = allocations_of(|| {
        count += ik.solve(&target, &Q).unwrap().len();
    });
    assert_eq!(n, 0);
    assert!(count >= 1);
}
