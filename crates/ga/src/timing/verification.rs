//! Conservative collision check of a spline motion (not of the joint-linear path through its
//! knots): the check every timed trajectory of §3.3/§3.4 passes before it is returned.

use crate::problem::PlanningProblem;
use crate::timing::ClampedSpline;
use pumaga_core::collision::{self, MotionOptions};
use pumaga_core::kinematics::Data;
use pumaga_core::model::JointKind;
use pumaga_core::Result;

/// Outcome of [`verify_spline_motion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplineMotionCheck {
    pub free: bool,
    pub min_clearance: f64,
    pub steps: usize,
}

/// Conservative collision check of the whole spline motion (not of the chords between its
/// knots): each spline segment of duration h is checked by [`collision::curve_is_free`],
/// the conservative advancement along the cubic itself with the joint rates
/// `h · max|q̇_j|` of that segment (closed form, [`ClampedSpline::segment_maxima`]) and the
/// default tolerance of [`MotionOptions`], so a pass guarantees that no configuration of
/// the spline touches anything. A segment along which a prismatic joint leaves its limits
/// is not certified (the motion bound assumes them). Stops at the first collision.
pub fn verify_spline_motion(
    problem: &PlanningProblem,
    spline: &ClampedSpline,
) -> Result<SplineMotionCheck> {
    spline_motion(problem, spline, true).map(|(c, _)| c)
}

/// As [`verify_spline_motion`], but checks every segment and also returns the indices of the
/// colliding spline segments (segment `j` runs from knot `j` to knot `j + 1`).
pub fn spline_collisions(
    problem: &PlanningProblem,
    spline: &ClampedSpline,
) -> Result<(SplineMotionCheck, Vec<usize>)> {
    spline_motion(problem, spline, false)
}

fn spline_motion(
    problem: &PlanningProblem,
    spline: &ClampedSpline,
    stop_at_first: bool,
) -> Result<(SplineMotionCheck, Vec<usize>)> {
    let model = &problem.model;
    let n = model.dof();
    let bound = &problem.motion_bound;
    let opts = MotionOptions {
        self_collision: problem.self_collision,
        ..MotionOptions::default()
    };
    let mut d = Data::new(model);
    let mut out = SplineMotionCheck {
        free: true,
        min_clearance: f64::INFINITY,
        steps: 0,
    };
    let mut colliding = Vec::new();
    let mut rate = vec![0.0; n];
    let times = spline.knot_times().to_vec();
    for (seg, &h) in spline.intervals().iter().enumerate() {
        for (j, r) in rate.iter_mut().enumerate() {
            *r = h * spline.segment_maxima(seg, j).velocity;
        }
        let prismatic_outside = model.joints.iter().enumerate().any(|(j, joint)| {
            let (lo, hi) = spline.segment_range(seg, j);
            joint.kind == JointKind::Prismatic && (lo < joint.limits.min || hi > joint.limits.max)
        });
        let (t0, t1) = (times[seg], times[seg + 1]);
        let free = !prismatic_outside && {
            let c = collision::curve_is_free(
                model,
                &mut d,
                &problem.scene,
                bound,
                &rate,
                |s, q| spline.position(if s >= 1.0 { t1 } else { t0 + s * h }, q),
                &opts,
            )?;
            out.steps += c.steps;
            out.min_clearance = out.min_clearance.min(c.min_clearance);
            c.free
        };
        if !free {
            out.free = false;
            colliding.push(seg);
            if stop_at_first {
                return Ok((out, colliding));
            }
        }
    }
    Ok((out, colliding))
}
