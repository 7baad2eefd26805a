//! Conservative collision check of a spline motion (not of the joint-linear path through its
//! knots): the check every timed trajectory of §3.3/§3.4 passes before it is returned.

use crate::problem::PlanningProblem;
use crate::timing::ClampedSpline;
use pumaga_core::collision::{self, MotionOptions};
use pumaga_core::kinematics::Data;
use pumaga_core::Result;

/// Largest displacement (m) of any capsule axis point away from the chord between two
/// consecutive checked samples of a spline; chords are then checked with a clearance margin
/// of that size.
pub const SPLINE_CHORD_DEVIATION: f64 = 0.001;

/// Refinement levels of the spline check (deviation bound `SPLINE_CHORD_DEVIATION / 8^level`).
const SPLINE_CHECK_LEVELS: usize = 3;

/// Outcome of [`verify_spline_motion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplineMotionCheck {
    pub free: bool,
    pub min_clearance: f64,
    pub steps: usize,
}

/// Conservative collision check of the whole spline motion. Each spline segment is cut into
/// sub-intervals short enough that the spline stays within δ_j = Δt²/8 · max|q̈_j| of its
/// chord in every joint, and every point of every capsule axis within
/// Σ_j r_j δ_j ≤ [`SPLINE_CHORD_DEVIATION`] of where the chord puts it (r_j: the model's
/// motion bound per joint). The chords are then checked by [`collision::motion_is_free`]
/// with that deviation (twice it, for self-collision pairs) as the clearance tolerance, so a
/// pass guarantees the spline itself touches nothing. A segment that fails only by that
/// margin is re-checked with the deviation bound divided by 8 and then 64 (more, shorter
/// chords, smaller margin; the guarantee is the same). Stops at the first collision.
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
    let rate: Vec<f64> = (0..n)
        .map(|j| {
            (0..model.segments.len())
                .map(|s| bound.rate(s, j))
                .fold(0.0, f64::max)
        })
        .collect();
    let mut d = Data::new(model);
    let mut out = SplineMotionCheck {
        free: true,
        min_clearance: f64::INFINITY,
        steps: 0,
    };
    let mut colliding = Vec::new();
    let (mut qa, mut qb) = (vec![0.0; n], vec![0.0; n]);
    let times = spline.knot_times().to_vec();
    for (seg, h) in spline.intervals().iter().enumerate() {
        // Σ_j r_j h²/(8 m²) max|q̈_j| ≤ deviation  ⇒  m ≥ h sqrt(Σ_j r_j max|q̈_j| / (8 dev)).
        let curvature: f64 = (0..n)
            .map(|j| rate[j] * spline.segment_maxima(seg, j).acceleration)
            .sum();
        let t0 = times[seg];
        // A segment that fails only because of the clearance margin (the spline passes closer
        // than 2·dev to something, but no checked configuration touches it) is re-checked with
        // finer chords and a proportionally smaller margin, down to dev/64.
        let mut free = false;
        let mut seg_min = f64::INFINITY;
        for level in 0..SPLINE_CHECK_LEVELS {
            let dev = SPLINE_CHORD_DEVIATION / 8f64.powi(level as i32);
            let opts = MotionOptions {
                tolerance: 2.0 * dev,
                self_collision: problem.self_collision,
                ..MotionOptions::default()
            };
            let m = ((h * (curvature / (8.0 * dev)).sqrt()).ceil() as usize).clamp(1, 1 << 20);
            spline.position(t0, &mut qa);
            free = true;
            seg_min = f64::INFINITY;
            for k in 1..=m {
                let t = if k == m {
                    times[seg + 1]
                } else {
                    t0 + h * k as f64 / m as f64
                };
                spline.position(t, &mut qb);
                let c = collision::motion_is_free(
                    model,
                    &mut d,
                    &problem.scene,
                    bound,
                    &qa,
                    &qb,
                    &opts,
                )?;
                out.steps += c.steps;
                seg_min = seg_min.min(c.min_clearance);
                if !c.free {
                    free = false;
                    break;
                }
                std::mem::swap(&mut qa, &mut qb);
            }
            // A touching configuration cannot be cured by finer chords.
            if free || seg_min <= 0.0 {
                break;
            }
        }
        out.min_clearance = out.min_clearance.min(seg_min);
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
