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
