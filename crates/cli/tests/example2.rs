//! The generated Example 2 problems: deterministic, start and goal clear, straight line
//! blocked, certified feasible.
// Index loops over joints and segment pairs, as the math writes them.
#![allow(clippy::needless_range_loop)]

use pumaga_cli::example2::{example2, MIN_END_CLEARANCE};
use pumaga_core::collision::{self, MotionOptions};
use pumaga_core::kinematics::{self, Data};

#[test]
fn generated_problems_are_deterministic_clear_at_the_ends_and_blocked_in_between() {
    let a = example2(2011, 6).unwrap();
    let b = example2(2011, 6).unwrap();
    assert_eq!(a.len(), 6);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.problem.start, y.problem.start);
        assert_eq!(x.problem.goal, y.problem.goal);
        assert_eq!(
            x.problem.scene.obstacles().len(),
            y.problem.scene.obstacles().len()
        );
    }
    let c = example2(7, 6).unwrap();
    assert_ne!(a[0].problem.start, c[0].problem.start, "the seed matters");
    for g in &a {
        let p = &g.problem;
        let mut d = Data::new(&p.model);
        for q in [&p.start, &p.goal] {
            kinematics::forward(&p.model, &mut d, q).unwrap();
            let c = collision::clearance(&p.model, &d, &p.scene).distance;
            assert!(c >= MIN_END_CLEARANCE, "{}: end clearance {c}", g.name);
        }
        let line = collision::motion_is_free(
            &p.model,
            &mut d,
            &p.scene,
            &p.motion_bound,
            &p.start,
            &p.goal,
            &MotionOptions {
                self_collision: true,
                ..MotionOptions::default()
            },
        )
        .unwrap();
        assert!(!line.free, "{}: the straight line must collide", g.name);
        // Densely sampled, the straight line indeed meets an obstacle (the conservative check
        // could also fail on a near miss; check a real contact exists or the clearance is tiny).
        let mut min_c = f64::INFINITY;
        let mut q = vec![0.0; p.dof()];
        for k in 0..=2000 {
            let s = k as f64 / 2000.0;
            for j in 0..q.len() {
                q[j] = p.start[j] + s * (p.goal[j] - p.start[j]);
            }
            kinematics::forward(&p.model, &mut d, &q).unwrap();
            min_c = min_c
                .min(collision::clearance(&p.model, &d, &p.scene).distance)
                .min(collision::self_clearance(&p.model, &d).distance);
        }
        assert!(min_c < 0.01, "{}: straight line clearance {min_c}", g.name);
        // Certified feasible: RRT-Connect's proof is reproduced here.
        let r = pumaga_ga::plan(
            p,
            pumaga_ga::Method::RrtConnect,
            &pumaga_ga::PlannerParams::default(),
            None,
            &pumaga_ga::RunControl::seed(0),
        )
        .unwrap();
        assert!(
            r.solved && r.verification.passed(),
            "{}: not certified",
            g.name
        );
    }
}
