//! A planning problem (OMPL style): robot + scene + start + goal + limits, apart from the
//! planner that solves it and its termination condition.

use pumaga_core::collision::{self, MotionBound, MotionOptions};
use pumaga_core::error::check_vector;
use pumaga_core::geometry::Scene;
use pumaga_core::kinematics::{self, Data};
use pumaga_core::nalgebra::Point3;
use pumaga_core::validity::{ValidityChecker, ValidityData, DEFAULT_MARGIN};
use pumaga_core::{Error, Model, Result};
use serde::{Deserialize, Serialize};

/// Kinematic and dynamic limits a timed result must satisfy (SI units, per joint).
/// `None` = not limited. Defaults come from the robot model ([`Limits::from_model`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    pub velocity: Option<Vec<f64>>,
    pub acceleration: Option<Vec<f64>>,
    pub jerk: Option<Vec<f64>>,
    pub torque: Option<Vec<f64>>,
    pub power: Option<Vec<f64>>,
    /// Energy limit, J: ∫ Σ_i |τ_i q̇_i| dt over the whole motion.
    pub energy: Option<f64>,
    /// Clearance margin, metres: every robot capsule is padded by it (as MoveIt pads links)
    /// in search and verification, so that every result keeps at least this distance from
    /// every obstacle (and twice it between the links of a self-collision pair).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance: Option<f64>,
}

impl Limits {
    /// The limits stored in the robot model's joints (a vector is present only when every
    /// joint has that limit).
    pub fn from_model(model: &Model) -> Limits {
        let all = |f: fn(&pumaga_core::JointLimits) -> Option<f64>| -> Option<Vec<f64>> {
            model.joints.iter().map(|j| f(&j.limits)).collect()
        };
        Limits {
            velocity: all(|l| l.velocity),
            acceleration: all(|l| l.acceleration),
            jerk: all(|l| l.jerk),
            torque: all(|l| l.torque),
            power: all(|l| l.power),
            energy: None,
            clearance: None,
        }
    }

    /// The names of the limits set ("velocity", "torque", …; "clearance" included).
    pub fn names(&self) -> Vec<&'static str> {
        [
            ("velocity", self.velocity.is_some()),
            ("acceleration", self.acceleration.is_some()),
            ("jerk", self.jerk.is_some()),
            ("torque", self.torque.is_some()),
            ("power", self.power.is_some()),
            ("energy", self.energy.is_some()),
            ("clearance", self.clearance.is_some()),
        ]
        .into_iter()
        .filter_map(|(n, set)| set.then_some(n))
        .collect()
    }

    /// True when no kinematic or dynamic limit is set (the clearance margin aside).
    pub fn is_empty(&self) -> bool {
        self.velocity.is_none()
            && self.acceleration.is_none()
            && self.jerk.is_none()
            && self.torque.is_none()
            && self.power.is_none()
            && self.energy.is_none()
    }

    /// Checks lengths and that every limit is positive and finite.
    pub fn validate(&self, dof: usize) -> Result<()> {
        for (name, v) in [
            ("limits.velocity", &self.velocity),
            ("limits.acceleration", &self.acceleration),
            ("limits.jerk", &self.jerk),
            ("limits.torque", &self.torque),
            ("limits.power", &self.power),
        ] {
            if let Some(v) = v {
                check_vector(name, v, dof)?;
                if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| **x <= 0.0) {
                    return Err(Error::invalid(
                        format!("{name}[{i}]"),
                        x,
                        "must be positive",
                    ));
                }
            }
        }
        if let Some(e) = self.energy {
            if !(e.is_finite() && e > 0.0) {
                return Err(Error::invalid(
                    "limits.energy",
                    e,
                    "must be a positive finite number",
                ));
            }
        }
        if let Some(c) = self.clearance {
            if !(c.is_finite() && c >= 0.0) {
                return Err(Error::invalid(
                    "limits.clearance",
                    c,
                    "must be a finite length ≥ 0 (metres)",
                ));
            }
        }
        Ok(())
    }
}

/// Obstacles farther than this beyond the robot's reach ([`Model::reach`]) are dropped from
/// a problem's scene (metres).
pub const REACH_MARGIN: f64 = 0.5;

/// Robot, scene, start and goal configurations and limits. Built by [`PlanningProblem::new`],
/// which validates everything: lengths, finite values, joint limits, and that start and goal
/// are collision-free.
#[derive(Debug, Clone)]
pub struct PlanningProblem {
    pub model: Model,
    pub scene: Scene,
    /// Initial configuration C^i, radians (metres for prismatic joints).
    pub start: Vec<f64>,
    /// Final configuration C^f.
    pub goal: Vec<f64>,
    pub limits: Limits,
    /// Check the model's self-collision pairs too.
    pub self_collision: bool,
    /// Conservative-advancement bound of the model (precomputed once).
    pub motion_bound: MotionBound,
}

impl PlanningProblem {
    /// Validates and assembles a problem that checks the model's self-collision pairs.
    pub fn new(
        model: Model,
        scene: Scene,
        start: Vec<f64>,
        goal: Vec<f64>,
        limits: Limits,
    ) -> Result<PlanningProblem> {
        Self::with_self_collision(model, scene, start, goal, limits, true)
    }

    /// As [`PlanningProblem::new`]; `self_collision = false` ignores the model's
    /// self-collision pairs everywhere (validation of start and goal included).
    pub fn with_self_collision(
        model: Model,
        scene: Scene,
        start: Vec<f64>,
        goal: Vec<f64>,
        limits: Limits,
        self_collision: bool,
    ) -> Result<PlanningProblem> {
        model.validate()?;
        let n = model.dof();
        limits.validate(n)?;
        let motion_bound = MotionBound::new(&model)?;
        let self_collision = self_collision && !model.self_collision_pairs.is_empty();
        let p = PlanningProblem {
            model,
            scene,
            start,
            goal,
            limits,
            self_collision,
            motion_bound,
        };
        p.check_configuration("start", &p.start.clone())?;
        p.check_configuration("goal", &p.goal.clone())?;
        Ok(p)
    }

    /// This problem without the obstacles the robot cannot reach (more than [`REACH_MARGIN`]
    /// beyond [`Model::reach`] from its base), or `None` when it can reach them all. The
    /// planners ([`crate::planner::plan`]) plan this one: far obstacles cost neither collision
    /// checks nor a finer workspace grid.
    pub fn reachable(&self) -> Option<PlanningProblem> {
        let base = Point3::from(self.model.base.translation.vector);
        let (scene, dropped) = self.scene.within(&base, self.model.reach() + REACH_MARGIN);
        (dropped > 0).then(|| PlanningProblem {
            scene,
            ..self.clone()
        })
    }

    /// This problem with every robot capsule padded by the clearance margin
    /// ([`Limits::clearance`]), or `None` without a margin. The planners
    /// ([`crate::planner::plan`]) plan this one, so that search and verification keep the
    /// margin. Errors name `limits.clearance`: a start or goal closer than the margin to an
    /// obstacle (or than twice it between self-collision links).
    pub fn padded(&self) -> Result<Option<PlanningProblem>> {
        let Some(c) = self.limits.clearance.filter(|c| *c > 0.0) else {
            return Ok(None);
        };
        let mut d = Data::new(&self.model);
        for (name, q) in [("start", &self.start), ("goal", &self.goal)] {
            kinematics::forward_unchecked(&self.model, &mut d, q);
            let o = collision::clearance(&self.model, &d, &self.scene);
            let s = if self.self_collision {
                collision::self_clearance(&self.model, &d).distance
            } else {
                f64::INFINITY
            };
            if o.distance <= c || s <= 2.0 * c {
                let what = if o.distance <= c {
                    format!(
                        "{:.4} m from obstacle {} (segment {})",
                        o.distance, o.obstacle, o.segment
                    )
                } else {
                    format!("{s:.4} m from itself (less than twice the margin)")
                };
                return Err(Error::invalid(
                    "limits.clearance",
                    format!("{c} m"),
                    format!("the {name} configuration is only {what}"),
                ));
            }
        }
        let mut model = self.model.clone();
        for seg in &mut model.segments {
            seg.radius += c;
        }
        let motion_bound = MotionBound::new(&model)?;
        Ok(Some(PlanningProblem {
            model,
            motion_bound,
            ..self.clone()
        }))
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Segment `i` in messages: its index, and its link's name when the model names links
    /// (`3 (forearm_link)`).
    fn segment_name(&self, i: usize) -> String {
        match self.model.segment_link(i).filter(|l| !l.is_empty()) {
            Some(link) => format!("{i} ({link})"),
            None => i.to_string(),
        }
    }

    /// The joint position ranges, (min, max) per joint.
    pub fn joint_ranges(&self) -> Vec<(f64, f64)> {
        self.model
            .joints
            .iter()
            .map(|j| (j.limits.min, j.limits.max))
            .collect()
    }

    /// The fast validity checker of this problem for search ([`ValidityChecker`]): the
    /// robot among the obstacles, its self-collision pairs when the problem checks them,
    /// with [`DEFAULT_MARGIN`]; when the start or the goal is closer than that to an
    /// obstacle, half their clearance (the checker must accept both). Errors: start or goal
    /// within 2 µm of a collision (too close for a margin above the verification's
    /// tolerance).
    pub fn validity_checker(&self) -> Result<ValidityChecker> {
        let stripped;
        let model = if self.self_collision {
            &self.model
        } else {
            let mut m = self.model.clone();
            m.self_collision_pairs.clear();
            stripped = m;
            &stripped
        };
        let checker = ValidityChecker::new(model, &self.scene, DEFAULT_MARGIN)?;
        let mut data = ValidityData::new(&checker);
        if checker.config_valid(&mut data, &self.start)
            && checker.config_valid(&mut data, &self.goal)
        {
            return Ok(checker);
        }
        let mut d = Data::new(&self.model);
        let mut least = f64::INFINITY;
        for q in [&self.start, &self.goal] {
            kinematics::forward_unchecked(&self.model, &mut d, q);
            least = least.min(collision::clearance(&self.model, &d, &self.scene).distance);
            if self.self_collision {
                least = least.min(collision::self_clearance(&self.model, &d).distance);
            }
        }
        let margin = 0.5 * least;
        if margin.is_nan() || margin <= 2.0 * MotionOptions::default().tolerance {
            return Err(Error::invalid(
                "start",
                format!("clearance {least:.2e} m"),
                "start or goal is too close to a collision to search from",
            ));
        }
        ValidityChecker::new(model, &self.scene, margin)
    }

    /// Checks that `q` (named `field` in errors) has the right length, finite values, lies
    /// within the joint limits and is collision-free.
    pub fn check_configuration(&self, field: &str, q: &[f64]) -> Result<()> {
        let n = self.dof();
        check_vector(field, q, n)?;
        for (i, (j, &v)) in self.model.joints.iter().zip(q).enumerate() {
            if !j.limits.contains(v) {
                return Err(Error::invalid(
                    format!("{field}[{i}]"),
                    v,
                    format!(
                        "outside the limits [{}, {}] of joint {}",
                        j.limits.min, j.limits.max, j.name
                    ),
                ));
            }
        }
        let mut d = Data::new(&self.model);
        kinematics::forward_unchecked(&self.model, &mut d, q);
        let c = collision::clearance(&self.model, &d, &self.scene);
        if c.distance <= 0.0 {
            return Err(Error::invalid(
                field,
                format!("{q:?}"),
                format!(
                    "in collision: segment {} meets obstacle {} (clearance {:.4} m)",
                    self.segment_name(c.segment),
                    c.obstacle,
                    c.distance
                ),
            ));
        }
        if self.self_collision {
            let s = collision::self_clearance(&self.model, &d);
            if s.distance <= 0.0 {
                return Err(Error::invalid(
                    field,
                    format!("{q:?}"),
                    format!(
                        "in self-collision: segments {} and {} (clearance {:.4} m)",
                        self.segment_name(s.segment),
                        self.segment_name(s.obstacle),
                        s.distance
                    ),
                ));
            }
        }
        Ok(())
    }
}
