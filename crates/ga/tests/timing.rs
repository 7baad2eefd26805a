//! Tests of the timing kernels: clamped cubic spline (thesis eq. 3.13–3.36) and TOPP-RA.
#![allow(clippy::needless_range_loop)] // index loops mirror the equations

use proptest::prelude::*;
use pumaga_core::Error;
use pumaga_ga::timing::{
    ClampedSpline, Discretization, Parameterization, PathGrid, Row, SplineEnds, Topp,
};

// Counts heap allocations per thread, to check that the hot functions allocate nothing.
struct Counting;
thread_local!(static ALLOCS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) });
unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: std::alloc::Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        std::alloc::System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: std::alloc::Layout) {
        std::alloc::System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: std::alloc::Layout, n: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        std::alloc::System.realloc(p, l, n)
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Table 3.7 (Lin–Chang–Luh / Tse & Wang), degrees → radians.
fn table_3_7() -> Vec<[f64; 6]> {
    let d = [
        [10., 15., 45., 5., 10., 6.],
        [35., 20., 112.5, 12.5, 20., 23.],
        [60., 25., 180., 20., 30., 40.],
        [75., 30., 200., 60., -40., 80.],
        [130., -45., 120., 110., -60., 70.],
        [110., -55., 15., 20., 10., -10.],
        [100., -70., -10., 60., 50., 10.],
        [-10., -10., 100., -100., -40., 30.],
        [-30., 0., 75., -65., -15., 25.],
        [-50., 10., 50., -30., 10., 20.],
    ];
    d.iter().map(|r| r.map(|v| v * DEG)).collect()
}

const H_3_7: [f64; 9] = [1.2, 2.5, 1.9, 3.1, 2.2, 1.7, 2.8, 1.4, 1.1];

// ---------- independent dense solve of the spline conditions ----------

/// Solves the 4n×4n system of spline conditions for one joint by Gaussian elimination with
/// partial pivoting; returns (a, b, c, d) per segment.
fn dense_spline(q: &[f64], h: &[f64], ends: SplineEnds) -> Vec<[f64; 4]> {
    let n = h.len();
    let m = 4 * n;
    let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
    let var = |j: usize, k: usize| 4 * j + k;
    let eq = |coeffs: &[(usize, f64)], rhs: f64| {
        let mut r = vec![0.0; m];
        for &(i, c) in coeffs {
            r[i] += c;
        }
        (r, rhs)
    };
    let lcl = ends == SplineEnds::ZeroVelocityAcceleration;
    let free = |j: usize| lcl && (j == 1 || j == n - 1);
    rows.push(eq(&[(var(0, 0), 1.0)], q[0]));
    for j in 1..n {
        let hh = h[j - 1];
        let p = j - 1;
        rows.push(eq(
            &[
                (var(p, 0), 1.0),
                (var(p, 1), hh),
                (var(p, 2), hh * hh),
                (var(p, 3), hh * hh * hh),
                (var(j, 0), -1.0),
            ],
            0.0,
        ));
        rows.push(eq(
            &[
                (var(p, 1), 1.0),
                (var(p, 2), 2.0 * hh),
                (var(p, 3), 3.0 * hh * hh),
                (var(j, 1), -1.0),
            ],
            0.0,
        ));
        rows.push(eq(
            &[(var(p, 2), 2.0), (var(p, 3), 6.0 * hh), (var(j, 2), -2.0)],
            0.0,
        ));
        if !free(j) {
            rows.push(eq(&[(var(j, 0), 1.0)], q[j]));
        }
    }
    let hl = h[n - 1];
    let l = n - 1;
    rows.push(eq(
        &[
            (var(l, 0), 1.0),
            (var(l, 1), hl),
            (var(l, 2), hl * hl),
            (var(l, 3), hl * hl * hl),
        ],
        q[n],
    ));
    rows.push(eq(&[(var(0, 1), 1.0)], 0.0));
    rows.push(eq(
        &[
            (var(l, 1), 1.0),
            (var(l, 2), 2.0 * hl),
            (var(l, 3), 3.0 * hl * hl),
        ],
        0.0,
    ));
    if lcl {
        rows.push(eq(&[(var(0, 2), 1.0)], 0.0));
        rows.push(eq(&[(var(l, 2), 2.0), (var(l, 3), 6.0 * hl)], 0.0));
    }
    assert_eq!(rows.len(), m);
    // Gaussian elimination.
    for col in 0..m {
        let piv = (col..m)
            .max_by(|&a, &b| rows[a].0[col].abs().total_cmp(&rows[b].0[col].abs()))
            .unwrap();
        rows.swap(col, piv);
        let (pr, pb) = rows[col].clone();
        for r in (col + 1)..m {
            let f = rows[r].0[col] / pr[col];
            if f != 0.0 {
                for k in col..m {
                    rows[r].0[k] -= f * pr[k];
                }
                rows[r].1 -= f * pb;
            }
        }
    }
    let mut x = vec![0.0; m];
    for r in (0..m).rev() {
        let s: f64 = ((r + 1)..m).map(|k| rows[r].0[k] * x[k]).sum();
        x[r] = (rows[r].1 - s) / rows[r].0[r];
    }
    (0..n)
        .map(|j| [x[4 * j], x[4 * j + 1], x[4 * j + 2], x[4 * j + 3]])
        .collect()
}

fn eval_all(s: &ClampedSpline, t: f64) -> [Vec<f64>; 4] {
    let d = s.dof();
    let (mut q, mut qd, mut qdd, mut j) = (vec![0.0; d], vec![0.0; d], vec![0.0; d], vec![0.0; d]);
    s.evaluate(t, &mut q, &mut qd, &mut qdd, &mut j);
    [q, qd, qdd, j]
}

/// Left and right limits of (q, q̇, q̈) at interior knot j from the segment polynomials.
fn one_sided(s: &ClampedSpline, j: usize, i: usize) -> ([f64; 3], [f64; 3]) {
    let h = s.intervals()[j - 1];
    let [a, b, c, d] = s.coefficients(j - 1, i);
    let left = [
        a + b * h + c * h * h + d * h * h * h,
        b + 2.0 * c * h + 3.0 * d * h * h,
        2.0 * c + 6.0 * d * h,
    ];
    let [a, b, c, _] = s.coefficients(j, i);
    (left, [a, b, 2.0 * c])
}

#[test]
fn spline_matches_dense_solve_and_interpolates() {
    let knots = table_3_7();
    for ends in [
        SplineEnds::ZeroVelocity,
        SplineEnds::ZeroVelocityAcceleration,
    ] {
        let s = ClampedSpline::with_ends(&knots, &H_3_7, ends).unwrap();
        let n = H_3_7.len();
        for i in 0..6 {
            let col: Vec<f64> = knots.iter().map(|r| r[i]).collect();
            let dense = dense_spline(&col, &H_3_7, ends);
            for j in 0..n {
                let c = s.coefficients(j, i);
                for k in 0..4 {
                    assert!(
                        (c[k] - dense[j][k]).abs() < 1e-9 * (1.0 + dense[j][k].abs()),
                        "{ends:?} seg {j} joint {i} coef {k}: {} vs {}",
                        c[k],
                        dense[j][k]
                    );
                }
            }
            // Passes through the knots (all of them, except the free ones of LCL).
            for j in 0..=n {
                let free = ends == SplineEnds::ZeroVelocityAcceleration && (j == 1 || j == n - 1);
                let [q, ..] = eval_all(&s, s.knot_times()[j]);
                if !free {
                    assert!((q[i] - knots[j][i]).abs() < 1e-12, "knot {j} joint {i}");
                }
                assert!((q[i] - s.knot(j)[i]).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn two_knot_spline_is_the_cubic_smoothstep() {
    let s = ClampedSpline::new(&[vec![0.3], vec![1.3]], &[2.0]).unwrap();
    for k in 0..=20 {
        let t = 2.0 * k as f64 / 20.0;
        let sig = t / 2.0;
        let [q, qd, qdd, j] = eval_all(&s, t);
        assert!((q[0] - (0.3 + 3.0 * sig * sig - 2.0 * sig.powi(3))).abs() < 1e-13);
        assert!((qd[0] - (6.0 * sig - 6.0 * sig * sig) / 2.0).abs() < 1e-13);
        assert!((qdd[0] - (6.0 - 12.0 * sig) / 4.0).abs() < 1e-13);
        assert!((j[0] + 12.0 / 8.0).abs() < 1e-13);
    }
}

#[test]
fn spline_continuity_end_conditions_and_derivatives() {
    let knots = table_3_7();
    for ends in [
        SplineEnds::ZeroVelocity,
        SplineEnds::ZeroVelocityAcceleration,
    ] {
        let s = ClampedSpline::with_ends(&knots, &H_3_7, ends).unwrap();
        let n = s.segments();
        for i in 0..6 {
            for j in 1..n {
                let (l, r) = one_sided(&s, j, i);
                for k in 0..3 {
                    assert!(
                        (l[k] - r[k]).abs() < 1e-10 * (1.0 + l[k].abs()),
                        "{ends:?} knot {j} joint {i} derivative {k}: {} vs {}",
                        l[k],
                        r[k]
                    );
                }
            }
        }
        let [_, v0, a0, _] = eval_all(&s, 0.0);
        let [_, vn, an, _] = eval_all(&s, s.duration());
        for i in 0..6 {
            assert!(
                v0[i].abs() < 1e-12 && vn[i].abs() < 1e-12,
                "end velocity joint {i}"
            );
            if ends == SplineEnds::ZeroVelocityAcceleration {
                assert!(
                    a0[i].abs() < 1e-12 && an[i].abs() < 1e-12,
                    "end accel joint {i}"
                );
            }
        }
        // q̇, q̈, jerk against central finite differences inside segments.
        let e = 1e-5;
        for k in 0..97 {
            let t = s.duration() * (k as f64 + 0.5) / 97.0;
            let [_, qd, qdd, jk] = eval_all(&s, t);
            let [qp, qdp, qddp, _] = eval_all(&s, t + e);
            let [qm, qdm, qddm, _] = eval_all(&s, t - e);
            for i in 0..6 {
                assert!(((qp[i] - qm[i]) / (2.0 * e) - qd[i]).abs() < 1e-6);
                assert!(((qdp[i] - qdm[i]) / (2.0 * e) - qdd[i]).abs() < 1e-6);
                // Skip jerk where t ± e straddles a knot.
                let (j0, _) = s.locate(t - e);
                let (j1, _) = s.locate(t + e);
                if j0 == j1 {
                    assert!(((qddp[i] - qddm[i]) / (2.0 * e) - jk[i]).abs() < 1e-5);
                }
            }
        }
    }
}

#[test]
fn segment_maxima_match_brute_force() {
    let knots = table_3_7();
    for ends in [
        SplineEnds::ZeroVelocity,
        SplineEnds::ZeroVelocityAcceleration,
    ] {
        let s = ClampedSpline::with_ends(&knots, &H_3_7, ends).unwrap();
        let t = s.knot_times().to_vec();
        let samples = 10_000;
        let (mut q, mut qd, mut qdd, mut jk) = ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
        for j in 0..s.segments() {
            let mut bv = [0.0f64; 6];
            let mut ba = [0.0f64; 6];
            let mut bj = [0.0f64; 6];
            for k in 0..=samples {
                // Stay inside segment j (the right end is evaluated on segment j's polynomial).
                let tau = (t[j + 1] - t[j]) * k as f64 / samples as f64;
                for i in 0..6 {
                    let [_, b, c, d] = s.coefficients(j, i);
                    qd[i] = b + 2.0 * c * tau + 3.0 * d * tau * tau;
                    qdd[i] = 2.0 * c + 6.0 * d * tau;
                    jk[i] = 6.0 * d;
                    bv[i] = bv[i].max(qd[i].abs());
                    ba[i] = ba[i].max(qdd[i].abs());
                    bj[i] = bj[i].max(jk[i].abs());
                }
                // Also cross-check the public evaluator away from the knots.
                if k > 0 && k < samples && k % 1000 == 0 {
                    s.evaluate(t[j] + tau, &mut q, &mut qd, &mut qdd, &mut jk);
                    for i in 0..6 {
                        let [_, b, c, d] = s.coefficients(j, i);
                        assert!((qd[i] - (b + 2.0 * c * tau + 3.0 * d * tau * tau)).abs() < 1e-12);
                    }
                }
            }
            for i in 0..6 {
                let m = s.segment_maxima(j, i);
                // Exact maximum is at least the sampled one and at most slightly above it
                // (sampling resolution: |q̈| max · step²-order near a smooth extremum).
                assert!(m.velocity >= bv[i] - 1e-12, "seg {j} joint {i}");
                assert!(
                    m.velocity - bv[i] < 1e-6 * (1.0 + bv[i]),
                    "seg {j} joint {i}: {} vs {}",
                    m.velocity,
                    bv[i]
                );
                assert!((m.acceleration - ba[i]).abs() < 1e-12 * (1.0 + ba[i]));
                assert!((m.jerk - bj[i]).abs() < 1e-12 * (1.0 + bj[i]));
            }
        }
        let (mut v, mut a, mut jj) = ([0.0; 6], [0.0; 6], [0.0; 6]);
        s.max_abs(&mut v, &mut a, &mut jj);
        for i in 0..6 {
            let mv = (0..s.segments())
                .map(|j| s.segment_maxima(j, i).velocity)
                .fold(0.0, f64::max);
            assert_eq!(v[i], mv);
        }
    }
}

#[test]
fn interior_velocity_extremum_is_found() {
    // One segment: the smoothstep has its velocity peak in the interior (t = h/2),
    // where neither end (zero velocity) shows it.
    let s = ClampedSpline::new(&[vec![0.0], vec![2.0]], &[4.0]).unwrap();
    let m = s.segment_maxima(0, 0);
    assert!((m.velocity - 1.5 * 2.0 / 4.0).abs() < 1e-14);
}

#[test]
fn refit_reuses_buffers_and_matches_fresh_spline() {
    let knots = table_3_7();
    for ends in [
        SplineEnds::ZeroVelocity,
        SplineEnds::ZeroVelocityAcceleration,
    ] {
        let mut s = ClampedSpline::with_ends(&knots, &H_3_7, ends).unwrap();
        let p_t = s.knot_times().as_ptr();
        let p_m = s.knot_acceleration(0).as_ptr();
        let p_k = s.knot(0).as_ptr();
        let h2: Vec<f64> = H_3_7.iter().map(|h| 0.5 + 0.7 * h).collect();
        s.refit(&h2).unwrap();
        assert_eq!(s.knot_times().as_ptr(), p_t);
        assert_eq!(s.knot_acceleration(0).as_ptr(), p_m);
        assert_eq!(s.knot(0).as_ptr(), p_k);
        let fresh = ClampedSpline::with_ends(&knots, &h2, ends).unwrap();
        for j in 0..s.segments() {
            for i in 0..6 {
                assert_eq!(s.coefficients(j, i), fresh.coefficients(j, i));
            }
        }
        assert!((s.duration() - h2.iter().sum::<f64>()).abs() < 1e-12);
        // A failed refit reports the field.
        let mut bad = h2.clone();
        bad[3] = -1.0;
        match s.refit(&bad) {
            Err(Error::InvalidInput { field, .. }) => assert_eq!(field, "intervals[3]"),
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn spline_input_validation_names_the_field() {
    let k = vec![vec![0.0, 1.0], vec![1.0, 2.0], vec![2.0, 0.0]];
    let field = |e: Error| match e {
        Error::InvalidInput { field, .. } | Error::WrongLength { field, .. } => field,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        field(ClampedSpline::new(&k, &[1.0, f64::NAN]).unwrap_err()),
        "intervals[1]"
    );
    assert_eq!(
        field(ClampedSpline::new(&k, &[1.0, 0.0]).unwrap_err()),
        "intervals[1]"
    );
    assert_eq!(
        field(ClampedSpline::new(&k, &[1.0]).unwrap_err()),
        "intervals"
    );
    assert_eq!(
        field(ClampedSpline::new(&k[..1], &[]).unwrap_err()),
        "knots"
    );
    let empty: Vec<Vec<f64>> = vec![];
    assert_eq!(field(ClampedSpline::new(&empty, &[]).unwrap_err()), "knots");
    let ragged = vec![vec![0.0, 1.0], vec![1.0], vec![2.0, 0.0]];
    assert_eq!(
        field(ClampedSpline::new(&ragged, &[1.0, 1.0]).unwrap_err()),
        "knots[1]"
    );
    let mut nan = k.clone();
    nan[2][1] = f64::NAN;
    assert_eq!(
        field(ClampedSpline::new(&nan, &[1.0, 1.0]).unwrap_err()),
        "knots[2][1]"
    );
    // LCL needs 4 knots.
    assert_eq!(
        field(
            ClampedSpline::with_ends(&k, &[1.0, 1.0], SplineEnds::ZeroVelocityAcceleration)
                .unwrap_err()
        ),
        "knots"
    );
    assert!(
        ClampedSpline::from_flat(&[0.0, 1.0, 2.0], 2, &[1.0], SplineEnds::ZeroVelocity).is_err()
    );
}

#[test]
fn batch_sampler_matches_pointwise() {
    let s = ClampedSpline::new(&table_3_7(), &H_3_7).unwrap();
    let times: Vec<f64> = (0..50).map(|k| s.duration() * k as f64 / 49.0).collect();
    let (mut q, mut qd, mut qdd) = (vec![0.0; 300], vec![0.0; 300], vec![0.0; 300]);
    s.sample(&times, &mut q, &mut qd, &mut qdd).unwrap();
    for (k, &t) in times.iter().enumerate() {
        let [a, b, c, _] = eval_all(&s, t);
        assert_eq!(&q[6 * k..6 * k + 6], &a[..]);
        assert_eq!(&qd[6 * k..6 * k + 6], &b[..]);
        assert_eq!(&qdd[6 * k..6 * k + 6], &c[..]);
    }
    assert!(s.sample(&times, &mut q[..10], &mut qd, &mut qdd).is_err());
}

proptest! {
    #[test]
    fn spline_properties_random(
        vals in prop::collection::vec(-3.0f64..3.0, 4..12),
        hs in prop::collection::vec(0.05f64..5.0, 11),
        lcl in any::<bool>(),
    ) {
        let n = vals.len() - 1;
        let knots: Vec<Vec<f64>> = vals.iter().map(|&v| vec![v, -0.5 * v]).collect();
        let h = &hs[..n];
        let ends = if lcl { SplineEnds::ZeroVelocityAcceleration } else { SplineEnds::ZeroVelocity };
        let s = ClampedSpline::with_ends(&knots, h, ends).unwrap();
        for i in 0..2 {
            for j in 1..n {
                let (l, r) = one_sided(&s, j, i);
                for k in 0..3 {
                    prop_assert!((l[k] - r[k]).abs() < 1e-8 * (1.0 + l[k].abs()));
                }
                let free = lcl && (j == 1 || j == n - 1);
                if !free {
                    prop_assert!((r[0] - knots[j][i]).abs() < 1e-12);
                }
            }
            let [_, v0, a0, _] = eval_all(&s, 0.0);
            let [qn, vn, an, _] = eval_all(&s, s.duration());
            prop_assert!(v0[i].abs() < 1e-9 && vn[i].abs() < 1e-9);
            prop_assert!((qn[i] - knots[n][i]).abs() < 1e-9);
            if lcl {
                prop_assert!(a0[i].abs() < 1e-7 * (1.0 + s.knot_acceleration(1)[i].abs()));
                prop_assert!(an[i].abs() < 1e-7 * (1.0 + s.knot_acceleration(n - 1)[i].abs()));
            }
        }
    }
}

// ---------------------------------- TOPP ----------------------------------

/// Straight single-joint path q(s) = q0 + s, s ∈ [0, dq].
fn line_grid(q0: f64, dq: f64, segments: usize) -> PathGrid {
    PathGrid::uniform(1, dq, segments, |s, q, d, dd| {
        q[0] = q0 + s;
        d[0] = 1.0;
        dd[0] = 0.0;
    })
    .unwrap()
}

#[test]
fn topp_bang_bang_acceleration_limit() {
    let (dq, a) = (1.3, 2.0);
    for disc in [Discretization::Collocation, Discretization::Interpolation] {
        let mut topp = Topp::new(line_grid(0.2, dq, 200));
        topp.set_discretization(disc);
        topp.add_acceleration_limits(&[a]).unwrap();
        let p = topp.solve().unwrap();
        let exact = 2.0 * (dq / a).sqrt();
        assert!(
            (p.duration() - exact).abs() < 0.01 * exact,
            "{disc:?}: {} vs {exact}",
            p.duration()
        );
        assert_eq!(p.sd()[0], 0.0);
        assert_eq!(*p.sd().last().unwrap(), 0.0);
        for &u in p.sdd() {
            assert!(u.abs() <= a * (1.0 + 1e-9));
        }
    }
}

#[test]
fn topp_trapezoid_velocity_and_acceleration_limits() {
    let (dq, v, a) = (2.0, 0.8, 1.5);
    let mut topp = Topp::new(line_grid(0.0, dq, 400));
    topp.add_velocity_limits(&[v]).unwrap();
    topp.add_acceleration_limits(&[a]).unwrap();
    let p = topp.solve().unwrap();
    let exact = dq / v + v / a;
    assert!(
        (p.duration() - exact).abs() < 0.01 * exact,
        "{} vs {exact}",
        p.duration()
    );
    for &sd in p.sd() {
        assert!(sd <= v * (1.0 + 1e-9));
    }
}

#[test]
fn topp_first_order_and_generic_rows_agree() {
    // The acceleration limit given as generic rows gives the same result.
    let mut t1 = Topp::new(line_grid(0.0, 1.0, 100));
    t1.add_acceleration_limits(&[3.0]).unwrap();
    let mut t2 = Topp::new(line_grid(0.0, 1.0, 100));
    t2.add_second_order(1, |_, _, d, dd, rows: &mut [Row]| {
        rows[0] = Row {
            a: d[0],
            b: dd[0],
            c: 0.0,
            lo: -3.0,
            hi: 3.0,
        };
    })
    .unwrap();
    let (p1, p2) = (t1.solve().unwrap(), t2.solve().unwrap());
    assert!((p1.duration() - p2.duration()).abs() < 1e-12);
}

// Pendulum-like toy: τ = I q̈ + m g l cos q.
const INERTIA: f64 = 0.5;
const MGL: f64 = 1.0 * 9.81 * 0.2;

fn pendulum(q: &[f64], _qd: &[f64], qdd: &[f64], gravity: bool, tau: &mut [f64]) {
    tau[0] = INERTIA * qdd[0] + if gravity { MGL * q[0].cos() } else { 0.0 };
}

/// Time-optimal duration of the 1-DOF straight path under |τ| ≤ τmax by the classic
/// switching construction: x(s) = min(x_fwd(s), x_bwd(s)) with maximal acceleration from the
/// start and maximal deceleration into the end, T = ∫ ds / √x, integrated on s = S w²(3 − 2w).
fn pendulum_exact_time(q0: f64, dq: f64, tau_max: f64) -> f64 {
    let x = |s: f64| {
        let fwd = 2.0 / INERTIA * (tau_max * s - MGL * ((q0 + s).sin() - q0.sin()));
        let bwd = 2.0 / INERTIA * (tau_max * (dq - s) + MGL * ((q0 + dq).sin() - (q0 + s).sin()));
        fwd.min(bwd)
    };
    let n = 200_000;
    let mut t = 0.0;
    for k in 0..n {
        let w = (k as f64 + 0.5) / n as f64;
        let s = dq * w * w * (3.0 - 2.0 * w);
        let ds = dq * 6.0 * w * (1.0 - w);
        t += ds / x(s).sqrt() / n as f64;
    }
    t
}

#[test]
fn topp_pendulum_torque_limit() {
    let (q0, dq, tau_max) = (-0.3, 2.0, 3.0);
    let n = 800;
    let mut topp = Topp::new(line_grid(q0, dq, n));
    topp.add_torque_limits(&[-tau_max], &[tau_max], pendulum)
        .unwrap();
    let p = topp.solve().unwrap();
    // Constraint at every grid point: τ = I (q' u + q'' x) + mgl cos q.
    for i in 0..n {
        let q = q0 + p.s()[i];
        let tau = INERTIA * p.sdd()[i] + MGL * q.cos();
        assert!(tau.abs() <= tau_max * (1.0 + 1e-9), "grid {i}: tau = {tau}");
        // The interval's u also meets the constraint at its right end (x enters with b = 0).
        let q1 = q0 + p.s()[i + 1];
        let tau1 = INERTIA * p.sdd()[i] + MGL * q1.cos();
        assert!(tau1.abs() <= tau_max * 1.01, "grid {}: tau = {tau1}", i + 1);
    }
    // Against the independent switching-curve optimum.
    let exact = pendulum_exact_time(q0, dq, tau_max);
    assert!(
        (p.duration() - exact).abs() < 0.01 * exact,
        "{} vs {exact}",
        p.duration()
    );

    // Faster than the best uniformly scaled smoothstep (the 2-knot clamped spline).
    let feasible = |t_total: f64| {
        let s = ClampedSpline::new(&[vec![q0], vec![q0 + dq]], &[t_total]).unwrap();
        (0..=5000).all(|k| {
            let (mut q, mut qd, mut qdd) = ([0.0], [0.0], [0.0]);
            s.evaluate_qva(t_total * k as f64 / 5000.0, &mut q, &mut qd, &mut qdd);
            (INERTIA * qdd[0] + MGL * q[0].cos()).abs() <= tau_max
        })
    };
    let (mut lo, mut hi) = (0.01, 100.0);
    assert!(feasible(hi) && !feasible(lo));
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if feasible(mid) {
            hi = mid
        } else {
            lo = mid
        }
    }
    assert!(
        p.duration() < hi,
        "TOPP {} vs scaled smoothstep {hi}",
        p.duration()
    );

    // Densely sampled joint trajectory: torque within 1 % of the limit between grid points.
    let path = |s: f64, q: &mut [f64], d: &mut [f64], dd: &mut [f64]| {
        q[0] = q0 + s;
        d[0] = 1.0;
        dd[0] = 0.0;
    };
    let mut worst: f64 = 0.0;
    for k in 0..=10_000 {
        let t = p.duration() * k as f64 / 10_000.0;
        let (mut q, mut qd, mut qdd) = ([0.0], [0.0], [0.0]);
        p.joint_state(t, path, &mut q, &mut qd, &mut qdd);
        worst = worst.max((INERTIA * qdd[0] + MGL * q[0].cos()).abs());
        assert!(qd[0] >= 0.0);
    }
    assert!(worst <= tau_max * 1.01, "worst sampled torque {worst}");
    let (s_end, sd_end, _) = p.eval(p.duration());
    assert!((s_end - dq).abs() < 1e-12 && sd_end.abs() < 1e-12);
}

#[test]
fn topp_grid_refinement_converges() {
    let (q0, dq, tau_max) = (-0.3, 2.0, 3.0);
    let exact = pendulum_exact_time(q0, dq, tau_max);
    let mut errs = Vec::new();
    for n in [25, 50, 100, 200, 400] {
        let mut topp = Topp::new(line_grid(q0, dq, n));
        topp.add_torque_limits(&[-tau_max], &[tau_max], pendulum)
            .unwrap();
        let t = topp.solve().unwrap().duration();
        errs.push((n, (t - exact).abs()));
    }
    for w in errs.windows(2) {
        assert!(w[1].1 < w[0].1, "error did not shrink: {errs:?}");
    }
    assert!(errs.last().unwrap().1 < 0.005 * exact);
}

#[test]
fn topp_interpolation_is_not_faster_than_collocation() {
    let (q0, dq, tau_max) = (-0.3, 2.0, 3.0);
    let time = |disc| {
        let mut topp = Topp::new(line_grid(q0, dq, 100));
        topp.set_discretization(disc);
        topp.add_torque_limits(&[-tau_max], &[tau_max], pendulum)
            .unwrap();
        topp.solve().unwrap().duration()
    };
    assert!(time(Discretization::Interpolation) >= time(Discretization::Collocation) - 1e-12);
}

#[test]
fn topp_on_spline_path_beats_uniform_scaling() {
    // The Table 3.7 spline as a geometric path (s = spline time), Table 3.8 limits.
    let s = ClampedSpline::new(&table_3_7(), &H_3_7).unwrap();
    let vmax: Vec<f64> = [100., 95., 100., 150., 130., 110.]
        .iter()
        .map(|v| v * DEG)
        .collect();
    let amax: Vec<f64> = [45., 40., 75., 70., 90., 80.]
        .iter()
        .map(|v| v * DEG)
        .collect();
    let grid = PathGrid::from_spline(&s, 40).unwrap();
    let mut topp = Topp::new(grid);
    topp.add_velocity_limits(&vmax).unwrap();
    topp.add_acceleration_limits(&amax).unwrap();
    let p = topp.solve().unwrap();
    // Constraints at grid points.
    let g = topp.grid();
    for i in 0..=g.intervals() {
        let u = if i < g.intervals() {
            p.sdd()[i]
        } else {
            p.sdd()[i - 1]
        };
        for j in 0..6 {
            let qd = g.dq(i)[j] * p.sd()[i];
            assert!(qd.abs() <= vmax[j] * (1.0 + 1e-9), "vel grid {i} joint {j}");
            if i < g.intervals() {
                let qdd = g.dq(i)[j] * u + g.ddq(i)[j] * p.x()[i];
                assert!(
                    qdd.abs() <= amax[j] * (1.0 + 1e-7),
                    "acc grid {i} joint {j}: {qdd}"
                );
            }
        }
    }
    // Uniform time scaling t → k t of the spline: q̇/k, q̈/k².
    let (mut v, mut a, mut jk) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    s.max_abs(&mut v, &mut a, &mut jk);
    let k = (0..6)
        .map(|j| (v[j] / vmax[j]).max((a[j] / amax[j]).sqrt()))
        .fold(0.0, f64::max);
    let scaled = k * s.duration();
    assert!(
        p.duration() < scaled,
        "TOPP {} vs scaled {}",
        p.duration(),
        scaled
    );
    // Time stamps increase, s(t) is monotone.
    assert!(p.times().windows(2).all(|w| w[1] > w[0]));
    let mut last = -1.0;
    for kk in 0..=1000 {
        let (sv, _, _) = p.eval(p.duration() * kk as f64 / 1000.0);
        assert!(sv >= last);
        last = sv;
    }
}

#[test]
fn topp_solve_into_reuses_buffers() {
    let mut topp = Topp::new(line_grid(0.0, 1.0, 100));
    topp.add_acceleration_limits(&[1.0]).unwrap();
    let mut p = Parameterization::default();
    topp.solve_into(&mut p).unwrap();
    let ptr = p.times().as_ptr();
    let d1 = p.duration();
    topp.set_path(|s, q, d, dd| {
        q[0] = 2.0 * s;
        d[0] = 2.0;
        dd[0] = 0.0;
    })
    .unwrap();
    topp.add_acceleration_limits(&[1.0]).unwrap();
    topp.solve_into(&mut p).unwrap();
    assert_eq!(p.times().as_ptr(), ptr);
    // Twice the joint distance: √2 times the bang-bang time.
    assert!((p.duration() - d1 * 2f64.sqrt()).abs() < 1e-9);
}

#[test]
fn topp_reports_infeasibility_with_grid_index() {
    // Cannot start at rest: gravity torque at q = 0 (1.962 N·m) exceeds the limit, and holding
    // the start point needs a backward acceleration.
    let mut topp = Topp::new(line_grid(0.0, 1.0, 50));
    topp.add_torque_limits(&[-1.5], &[1.5], pendulum).unwrap();
    let e = topp.solve().unwrap_err();
    assert_eq!(e.index, 0);
    let core: Error = e.into();
    assert!(matches!(core, Error::Unreachable { .. }));

    // An impossible row at grid point 30 empties K_30.
    let mut topp = Topp::new(line_grid(0.0, 1.0, 50));
    topp.add_acceleration_limits(&[1.0]).unwrap();
    topp.add_second_order(1, |i, _, _, _, rows: &mut [Row]| {
        if i == 30 {
            rows[0] = Row {
                a: 0.0,
                b: 0.0,
                c: 2.0,
                lo: -1.0,
                hi: 1.0,
            };
        }
    })
    .unwrap();
    let e = topp.solve().unwrap_err();
    assert_eq!(e.index, 30);
    assert!((e.s - 0.6).abs() < 1e-12);
}

#[test]
fn topp_input_validation() {
    let mut topp = Topp::new(line_grid(0.0, 1.0, 10));
    assert!(
        matches!(topp.add_velocity_limits(&[0.0]), Err(Error::InvalidInput { field, .. }) if field == "vmax[0]")
    );
    assert!(
        matches!(topp.add_acceleration_limits(&[f64::NAN]), Err(Error::InvalidInput { field, .. }) if field == "amax[0]")
    );
    assert!(matches!(
        topp.add_acceleration_limits(&[1.0, 2.0]),
        Err(Error::WrongLength { .. })
    ));
    assert!(topp.add_torque_limits(&[1.0], &[-1.0], pendulum).is_err());
    let bad = PathGrid::new(1, &[0.0, 0.5, 0.5], |_, q, d, dd| {
        q[0] = 0.0;
        d[0] = 0.0;
        dd[0] = 0.0;
    });
    assert!(matches!(bad, Err(Error::InvalidInput { field, .. }) if field == "s[2]"));
    let nan = PathGrid::new(1, &[0.0, 1.0], |s, q, d, dd| {
        q[0] = if s > 0.5 { f64::NAN } else { 0.0 };
        d[0] = 1.0;
        dd[0] = 0.0;
    });
    assert!(matches!(nan, Err(Error::InvalidInput { field, .. }) if field == "path.q[1][0]"));
    // Adapter with an allocating closure.
    let g = PathGrid::from_fn(2, &[0.0, 1.0], |s| {
        (vec![s, -s], vec![1.0, -1.0], vec![0.0, 0.0])
    })
    .unwrap();
    assert_eq!(g.dq(1), &[1.0, -1.0]);
    assert!(PathGrid::from_fn(2, &[0.0, 1.0], |s| (
        vec![s],
        vec![1.0, -1.0],
        vec![0.0, 0.0]
    ))
    .is_err());
}

#[test]
fn hot_functions_do_not_allocate() {
    // The counter sees allocations at all.
    let c0 = allocations();
    let probe = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > c0 && probe.len() == 16);
    let knots = table_3_7();
    let mut s =
        ClampedSpline::with_ends(&knots, &H_3_7, SplineEnds::ZeroVelocityAcceleration).unwrap();
    let h2: Vec<f64> = H_3_7.iter().map(|h| 1.1 * h).collect();
    let times: Vec<f64> = (0..20).map(|k| k as f64).collect();
    let (mut q, mut qd, mut qdd) = (vec![0.0; 120], vec![0.0; 120], vec![0.0; 120]);
    let (mut v, mut a, mut j) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    let before = allocations();
    s.refit(&h2).unwrap();
    s.refit(&H_3_7).unwrap();
    s.sample(&times, &mut q, &mut qd, &mut qdd).unwrap();
    s.max_abs(&mut v, &mut a, &mut j);
    let m = s.segment_maxima(3, 2);
    assert_eq!(allocations(), before, "spline hot path allocated");
    assert!(m.velocity > 0.0);

    let mut topp = Topp::new(line_grid(0.0, 1.0, 100));
    topp.add_velocity_limits(&[0.9]).unwrap();
    topp.add_acceleration_limits(&[1.0]).unwrap();
    let mut p = Parameterization::default();
    topp.solve_into(&mut p).unwrap();
    let before = allocations();
    topp.set_path(|s, q, d, dd| {
        q[0] = s * s;
        d[0] = 2.0 * s;
        dd[0] = 2.0;
    })
    .unwrap();
    topp.add_velocity_limits(&[0.9]).unwrap();
    topp.add_acceleration_limits(&[1.0]).unwrap();
    topp.solve_into(&mut p).unwrap();
    let _ = p.eval(0.3);
    assert_eq!(allocations(), before, "TOPP re-solve allocated");
}

/// Two-link planar arm in a vertical plane (standard closed form, gravity along −y):
/// τ = M(q) q̈ + C(q, q̇) q̇ + g(q).
fn planar_arm(q: &[f64], qd: &[f64], qdd: &[f64], gravity: bool, tau: &mut [f64]) {
    let (m1, m2, l1, lc1, lc2, i1, i2, g) = (3.0, 2.0, 0.6, 0.3, 0.25, 0.09, 0.04, 9.81);
    let c2 = q[1].cos();
    let m11 = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i2;
    let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
    let m22 = m2 * lc2 * lc2 + i2;
    let h = m2 * l1 * lc2 * q[1].sin();
    tau[0] = m11 * qdd[0] + m12 * qdd[1] - h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]);
    tau[1] = m12 * qdd[0] + m22 * qdd[1] + h * qd[0] * qd[0];
    if gravity {
        tau[0] += (m1 * lc1 + m2 * l1) * g * q[0].cos() + m2 * lc2 * g * (q[0] + q[1]).cos();
        tau[1] += m2 * lc2 * g * (q[0] + q[1]).cos();
    }
}

fn arm_path(s: f64, q: &mut [f64], d: &mut [f64], dd: &mut [f64]) {
    q[0] = 0.3 + s;
    q[1] = -0.5 + 0.8 * (1.5 * s).sin();
    d[0] = 1.0;
    d[1] = 1.2 * (1.5 * s).cos();
    dd[0] = 0.0;
    dd[1] = -1.8 * (1.5 * s).sin();
}

#[test]
fn topp_two_link_arm_torque_limits() {
    let tau_max = [40.0, 12.0];
    let tau_min = [-40.0, -12.0];
    let n = 400;
    let grid = PathGrid::uniform(2, 2.0, n, arm_path).unwrap();
    let mut topp = Topp::new(grid);
    topp.add_torque_limits(&tau_min, &tau_max, planar_arm)
        .unwrap();
    // The rows factor the dynamics: τ(q, q' ṡ, q' u + q'' x) = a u + b x + c for any (u, x).
    for i in [0, 77, 200, 399] {
        let g = topp.grid();
        for &(u, x) in &[(1.3, 0.7), (-2.0, 4.0), (0.0, 0.0), (5.0, 0.01)] {
            let sd = f64::sqrt(x);
            let qd: Vec<f64> = g.dq(i).iter().map(|d| d * sd).collect();
            let qdd: Vec<f64> = (0..2).map(|j| g.dq(i)[j] * u + g.ddq(i)[j] * x).collect();
            let mut tau = [0.0; 2];
            planar_arm(g.q(i), &qd, &qdd, true, &mut tau);
            for (j, r) in topp.rows(i).iter().enumerate() {
                let lin = r.a * u + r.b * x + r.c;
                assert!(
                    (lin - tau[j]).abs() < 1e-10 * (1.0 + tau[j].abs()),
                    "grid {i} joint {j}"
                );
            }
        }
    }
    let p = topp.solve().unwrap();
    // Torques at the grid points, from the dynamics closure itself.
    let g = topp.grid();
    let (_, k_hi) = topp.controllable_sets();
    for i in 0..n {
        let (u, x, sd) = (p.sdd()[i], p.x()[i], p.sd()[i]);
        let qd: Vec<f64> = g.dq(i).iter().map(|d| d * sd).collect();
        let qdd: Vec<f64> = (0..2).map(|j| g.dq(i)[j] * u + g.ddq(i)[j] * x).collect();
        let mut tau = [0.0; 2];
        planar_arm(g.q(i), &qd, &qdd, true, &mut tau);
        let mut active = false;
        for j in 0..2 {
            assert!(tau[j] <= tau_max[j] * (1.0 + 1e-8) && tau[j] >= tau_min[j] * (1.0 + 1e-8));
            active |= (tau[j].abs() - tau_max[j]).abs() < 1e-6 * tau_max[j];
        }
        // Greedy optimality: u_i is stopped either by a torque limit or by the controllable
        // set K_{i+1} (at the switches to braking).
        let k_active = (p.x()[i + 1] - k_hi[i + 1]).abs() <= 1e-9 * (1.0 + k_hi[i + 1]);
        assert!(active || k_active, "grid {i}: nothing limits u");
    }
    // Dense sampling between grid points stays within 2 % of the limits.
    for k in 0..=4000 {
        let t = p.duration() * k as f64 / 4000.0;
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        p.joint_state(t, arm_path, &mut q, &mut qd, &mut qdd);
        let mut tau = [0.0; 2];
        planar_arm(&q, &qd, &qdd, true, &mut tau);
        for j in 0..2 {
            assert!(
                tau[j].abs() <= tau_max[j] * 1.02,
                "t = {t}: tau[{j}] = {}",
                tau[j]
            );
        }
    }
    // Faster than the best uniformly scaled smoothstep timing s(t) = S σ(t/T).
    let feasible = |tt: f64| {
        let sp = ClampedSpline::new(&[vec![0.0], vec![2.0]], &[tt]).unwrap();
        (0..=4000).all(|k| {
            let (mut s, mut sd, mut sdd) = ([0.0], [0.0], [0.0]);
            sp.evaluate_qva(tt * k as f64 / 4000.0, &mut s, &mut sd, &mut sdd);
            let (mut q, mut d, mut dd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
            arm_path(s[0], &mut q, &mut d, &mut dd);
            let qd = [d[0] * sd[0], d[1] * sd[0]];
            let qdd = [
                d[0] * sdd[0] + dd[0] * sd[0] * sd[0],
                d[1] * sdd[0] + dd[1] * sd[0] * sd[0],
            ];
            let mut tau = [0.0; 2];
            planar_arm(&q, &qd, &qdd, true, &mut tau);
            (0..2).all(|j| tau[j] <= tau_max[j] && tau[j] >= tau_min[j])
        })
    };
    let (mut lo, mut hi) = (0.01, 100.0);
    assert!(feasible(hi) && !feasible(lo));
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if feasible(mid) {
            hi = mid
        } else {
            lo = mid
        }
    }
    assert!(p.duration() < hi, "TOPP {} vs scaled {hi}", p.duration());
}

#[test]
fn topp_interpolation_enforces_both_interval_ends() {
    let s = ClampedSpline::new(&table_3_7(), &H_3_7).unwrap();
    let amax: Vec<f64> = [45., 40., 75., 70., 90., 80.]
        .iter()
        .map(|v| v * DEG)
        .collect();
    let mut topp = Topp::new(PathGrid::from_spline(&s, 10).unwrap());
    topp.set_discretization(Discretization::Interpolation);
    topp.add_acceleration_limits(&amax).unwrap();
    let p = topp.solve().unwrap();
    let g = topp.grid();
    let mut worst_collocation_end: f64 = 0.0;
    for i in 0..g.intervals() {
        let u = p.sdd()[i];
        for k in [i, i + 1] {
            for j in 0..6 {
                let qdd = g.dq(k)[j] * u + g.ddq(k)[j] * p.x()[k];
                assert!(
                    qdd.abs() <= amax[j] * (1.0 + 1e-7),
                    "interval {i} end {k} joint {j}"
                );
            }
        }
    }
    // Collocation alone leaves the right ends unchecked: there the limit is exceeded.
    let mut col = Topp::new(PathGrid::from_spline(&s, 10).unwrap());
    col.add_acceleration_limits(&amax).unwrap();
    let pc = col.solve().unwrap();
    for i in 0..g.intervals() {
        for j in 0..6 {
            let qdd = g.dq(i + 1)[j] * pc.sdd()[i] + g.ddq(i + 1)[j] * pc.x()[i + 1];
            worst_collocation_end = worst_collocation_end.max(qdd.abs() / amax[j]);
        }
    }
    assert!(worst_collocation_end > 1.0 + 1e-6);
}

#[test]
fn topp_schemes_converge_together_on_spline_path() {
    // The spline-time parameterisation is singular at the ends (q' = 0, q'' != 0), where the
    // greedy pass is not exactly optimal on coarse grids; refinement closes the gap.
    let s = ClampedSpline::new(&table_3_7(), &H_3_7).unwrap();
    let amax: Vec<f64> = [45., 40., 75., 70., 90., 80.]
        .iter()
        .map(|v| v * DEG)
        .collect();
    let mut gaps = Vec::new();
    for per in [20, 80, 320] {
        let mut t = [0.0; 2];
        for (k, d) in [Discretization::Collocation, Discretization::Interpolation]
            .into_iter()
            .enumerate()
        {
            let mut topp = Topp::new(PathGrid::from_spline(&s, per).unwrap());
            topp.set_discretization(d);
            topp.add_acceleration_limits(&amax).unwrap();
            t[k] = topp.solve().unwrap().duration();
        }
        gaps.push((t[0] - t[1]).abs() / t[1]);
    }
    assert!(gaps[2] < gaps[0] && gaps[2] < 2e-3, "{gaps:?}");
}

#[test]
fn topp_look_ahead_only_acts_where_greedy_is_suboptimal() {
    let time = |grid: PathGrid, la: bool, acc: &[f64]| {
        let mut topp = Topp::new(grid);
        topp.set_look_ahead(la);
        topp.add_acceleration_limits(acc).unwrap();
        topp.solve().unwrap().duration()
    };
    // Regular path: identical results.
    let a = time(line_grid(0.0, 1.0, 100), true, &[2.0]);
    let b = time(line_grid(0.0, 1.0, 100), false, &[2.0]);
    assert_eq!(a, b);
    let mut t1 = Topp::new(line_grid(-0.3, 2.0, 200));
    t1.add_torque_limits(&[-3.0], &[3.0], pendulum).unwrap();
    let mut t2 = t1.clone();
    t2.set_look_ahead(false);
    assert_eq!(
        t1.solve().unwrap().duration(),
        t2.solve().unwrap().duration()
    );
    // Spline-time path (singular rest ends): the look-ahead is faster than plain greedy.
    let s = ClampedSpline::new(&table_3_7(), &H_3_7).unwrap();
    let amax: Vec<f64> = [45., 40., 75., 70., 90., 80.]
        .iter()
        .map(|v| v * DEG)
        .collect();
    let with = time(PathGrid::from_spline(&s, 10).unwrap(), true, &amax);
    let without = time(PathGrid::from_spline(&s, 10).unwrap(), false, &amax);
    assert!(with < without, "{with} vs {without}");
}
