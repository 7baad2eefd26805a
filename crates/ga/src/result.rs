//! The one result type every planner returns, its metrics (thesis §3.5.1, §4.3) and the
//! verification every returned path passes first.

use crate::method::Method;
use crate::problem::PlanningProblem;
use pumaga_core::collision::{self, MotionOptions};
use pumaga_core::kinematics::{self, Data};
use pumaga_core::{Model, Result};
use serde::{Deserialize, Serialize};

/// No significant point moves more than this between the samples on which d_s and d_e are
/// measured (DESIGN.md), metres.
pub const METRIC_RESOLUTION: f64 = 0.005;

/// JSON has no NaN or ∞: serde_json writes them as null, which reads back as NaN.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// A clearance written as null was +∞ (nothing to collide with).
fn inf_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// A check written as null was not made.
fn false_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<bool, D::Error> {
    Ok(Option::<bool>::deserialize(d)?.unwrap_or(false))
}

/// Figures of merit of a result.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Summed polyline length of the significant points γ1..γ4 (eq. 3.6 / 4.16), metres,
    /// measured on the path resampled to [`METRIC_RESOLUTION`].
    #[serde(deserialize_with = "nan_if_null")]
    pub d_s: f64,
    /// The same for the end-effector point alone, metres.
    #[serde(deserialize_with = "nan_if_null")]
    pub d_e: f64,
    /// Wall-clock compute time, seconds.
    #[serde(deserialize_with = "nan_if_null")]
    pub t_c: f64,
    /// Duration of the trajectory, seconds (`None` for an untimed path).
    pub t_e: Option<f64>,
    /// Minimum clearance between robot capsules and obstacles along the verified motion, m.
    #[serde(deserialize_with = "inf_if_null")]
    pub min_clearance: f64,
    /// Peak |τ_i| / τ_max,i per joint, when torques are limited and the result is timed.
    pub peak_torque_ratio: Option<Vec<f64>>,
    /// Time-optimal duration of the same geometric path (TOPP-RA), seconds.
    pub t_topp: Option<f64>,
    /// t_e / t_TOPP.
    pub te_over_ttopp: Option<f64>,
    /// Number of configurations in the returned sequence.
    pub n_configs: usize,
    /// Seconds from the start of the plan to its first feasible path (planners with a
    /// sampling front end).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t_first: Option<f64>,
}

/// What was checked before the result was returned.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Verification {
    /// Every consecutive pair passed the conservative motion check (and self-collision
    /// when the problem asks for it).
    #[serde(deserialize_with = "false_if_null")]
    pub collision_free: bool,
    /// Every configuration lies within the joint position limits.
    #[serde(deserialize_with = "false_if_null")]
    pub within_joint_limits: bool,
    /// The sequence starts at C^i and ends at C^f exactly.
    pub endpoints_match: bool,
    /// Configurations evaluated by the motion checks.
    pub motion_check_steps: usize,
    /// Each requested kinematic/dynamic limit and whether the timed result meets it
    /// (name → ok), checked on a dense time grid.
    pub limits: Vec<(String, bool)>,
}

impl Verification {
    /// The checks that failed, in words ("not collision-free, torque limit exceeded"); empty
    /// when every check passed.
    pub fn failures(&self) -> String {
        let mut f = Vec::new();
        if !self.collision_free {
            f.push("not collision-free (conservative motion check)".to_string());
        }
        if !self.within_joint_limits {
            f.push("outside the joint position limits".to_string());
        }
        if !self.endpoints_match {
            f.push("does not start at the start and end at the goal".to_string());
        }
        for (name, ok) in &self.limits {
            if !ok {
                f.push(format!("{name} limit exceeded"));
            }
        }
        f.join(", ")
    }

    /// True when every check passed.
    pub fn passed(&self) -> bool {
        self.collision_free
            && self.within_joint_limits
            && self.endpoints_match
            && self.limits.iter().all(|(_, ok)| *ok)
    }
}

/// How the trajectory of a timed result passes through its knots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// The clamped cubic spline of §3.4 (knot times `t`, end conditions `ends`).
    ClampedCubic,
    /// TOPP-RA along the spline path through the knots (the profile `topp`).
    Topp,
    /// Rest-to-rest cubics between consecutive configurations (§4.1.1).
    RestToRestCubic,
}

impl Interpolation {
    /// The name in `result.json`: "clamped_cubic", "topp" or "rest_to_rest_cubic".
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::ClampedCubic => "clamped_cubic",
            Interpolation::Topp => "topp",
            Interpolation::RestToRestCubic => "rest_to_rest_cubic",
        }
    }
}

impl From<crate::timing::Interpolation> for Interpolation {
    fn from(i: crate::timing::Interpolation) -> Self {
        match i {
            crate::timing::Interpolation::ClampedCubic | crate::timing::Interpolation::Auto => {
                Interpolation::ClampedCubic
            }
            crate::timing::Interpolation::Topp => Interpolation::Topp,
        }
    }
}

/// The result of any pumaga planner.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanResult {
    /// The method that produced the result.
    pub method: Method,
    pub seed: u64,
    /// Rayon threads used.
    pub threads: usize,
    /// True when a verified result is returned.
    pub solved: bool,
    /// True when the run was cancelled and the best verified result so far is returned.
    pub interrupted: bool,
    /// Why the planner failed, when it did.
    pub reason: Option<String>,
    pub metrics: Metrics,
    /// Configurations, radians (metres for prismatic joints), one row per configuration.
    pub q: Vec<Vec<f64>>,
    /// Knot times of a timed result, seconds.
    pub t: Option<Vec<f64>>,
    /// How a timed result is interpolated between its knots (`None` for a path).
    pub interpolation: Option<Interpolation>,
    pub verification: Verification,
    /// GA convergence: per generation, the best objective of each island (Graph 3.8).
    pub history: Vec<Vec<f64>>,
    /// For `interpolation = "topp"`: the TOPP profile (spline interval shape and the
    /// `(s, ṡ²)` grid) that, with `q`, rebuilds the trajectory at any time
    /// ([`crate::timing::ToppProfile::timing`], [`crate::planner::sample_result`]). Absent
    /// otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub topp: Option<crate::timing::ToppProfile>,
    /// End conditions of the spline of a timed `clamped_cubic` or `topp` result (so that
    /// [`crate::planner::sample_result`] rebuilds the same spline); `None` (absent in
    /// `result.json`) reads as zero velocity, the default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ends: Option<crate::timing::EndConditions>,
}

/// d_s and d_e (eq. 3.6) of the joint-linear path through `configs`, measured on samples
/// chosen by bisection so that no significant point moves more than `resolution` between
/// consecutive samples. Returns (d_s, d_e).
pub fn path_lengths(model: &Model, configs: &[Vec<f64>], resolution: f64) -> (f64, f64) {
    let sig = &model.significant_points;
    let Some(&tool) = sig.last() else {
        return (0.0, 0.0);
    };
    let n = model.dof();
    let mut da = Data::new(model);
    let mut db = Data::new(model);
    let mut q = vec![0.0; n];
    let (mut ds, mut de) = (0.0, 0.0);
    for w in configs.windows(2) {
        let (qa, qb) = (&w[0], &w[1]);
        kinematics::forward_unchecked(model, &mut da, qa);
        // Stack of parameter intervals still to measure, processed left to right.
        let mut stack = vec![(0.0f64, 1.0f64)];
        while let Some((s0, s1)) = stack.pop() {
            for k in 0..n {
                q[k] = qa[k] + s1 * (qb[k] - qa[k]);
            }
            kinematics::forward_unchecked(model, &mut db, &q);
            let longest = sig
                .iter()
                .map(|&p| (db.points[p] - da.points[p]).norm())
                .fold(0.0, f64::max);
            if longest > resolution && s1 - s0 > 1e-9 {
                let mid = 0.5 * (s0 + s1);
                stack.push((mid, s1));
                stack.push((s0, mid));
                continue;
            }
            ds += sig
                .iter()
                .map(|&p| (db.points[p] - da.points[p]).norm())
                .sum::<f64>();
            de += (db.points[tool] - da.points[tool]).norm();
            std::mem::swap(&mut da, &mut db);
        }
    }
    (ds, de)
}

/// Verifies a configuration sequence against the problem: joint limits, exact endpoints, and
/// the conservative motion check of every consecutive pair. Returns the verification and the
/// minimum clearance found.
pub fn verify_path(problem: &PlanningProblem, configs: &[Vec<f64>]) -> Result<(Verification, f64)> {
    let model = &problem.model;
    let mut v = Verification {
        within_joint_limits: configs.iter().all(|q| model.within_limits(q)),
        endpoints_match: configs.first() == Some(&problem.start)
            && configs.last() == Some(&problem.goal),
        collision_free: !configs.is_empty(),
        ..Verification::default()
    };
    let opts = MotionOptions {
        self_collision: problem.self_collision,
        ..MotionOptions::default()
    };
    let mut d = Data::new(model);
    let mut min_clearance = f64::INFINITY;
    if configs.len() == 1 {
        kinematics::forward(model, &mut d, &configs[0])?;
        min_clearance = collision::clearance(model, &d, &problem.scene).distance;
        v.collision_free = min_clearance > 0.0;
    }
    for w in configs.windows(2) {
        let c = collision::motion_is_free(
            model,
            &mut d,
            &problem.scene,
            &problem.motion_bound,
            &w[0],
            &w[1],
            &opts,
        )?;
        v.motion_check_steps += c.steps;
        min_clearance = min_clearance.min(c.min_clearance);
        if !c.free {
            v.collision_free = false;
        }
    }
    Ok((v, min_clearance))
}

/// Verifies a path ([`verify_path`]) and fills `result` with it: `solved`, the metrics d_s,
/// d_e (measured at [`METRIC_RESOLUTION`]), t_c since `t0`, minimum clearance, and the
/// configurations (a single configuration is doubled into a motion). Every path planner
/// returns through this.
pub fn verified_path_result(
    problem: &PlanningProblem,
    mut result: PlanResult,
    mut configs: Vec<Vec<f64>>,
    t0: std::time::Instant,
) -> Result<PlanResult> {
    if configs.len() == 1 {
        configs.push(configs[0].clone());
    }
    let (v, min_c) = verify_path(problem, &configs)?;
    let (ds, de) = path_lengths(&problem.model, &configs, METRIC_RESOLUTION);
    result.solved = v.passed();
    if !result.solved && result.reason.is_none() {
        result.reason = Some("the path failed verification".into());
    }
    result.metrics = Metrics {
        d_s: ds,
        d_e: de,
        t_c: t0.elapsed().as_secs_f64(),
        min_clearance: min_c,
        n_configs: configs.len(),
        ..Metrics::default()
    };
    result.verification = v;
    result.q = configs;
    Ok(result)
}
