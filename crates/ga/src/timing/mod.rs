//! Timing of a path (thesis §3.4): the clamped cubic spline of the time optimizer
//! (eq. 3.13–3.36) and a time-optimal path parameterization by reachability analysis
//! (TOPP-RA, Pham & Pham 2018). The two kernels, [`spline`] and [`topp`], know nothing of
//! robots (TOPP takes the dynamics as a closure). On top of them:
//! * [`limits`]: exact kinematic and RNEA-sampled dynamic limit checks of a timed spline and
//!   its minimal feasible uniform time scale;
//! * [`optimizer`]: the GA time optimizer of §3.4.2 ([`optimize_timing`]);
//! * [`robot`]: TOPP of a robot path under velocity, acceleration and torque limits
//!   ([`topp_time`]), the `t_TOPP` bound of every timed result;
//! * [`verification`]: the conservative collision check of a spline motion;
//! * [`sequence`]: the timing of a problem's configuration sequence ([`time_path`]), with
//!   knot insertion where the spline leaves free space, and its verified result.
//!
//! ```
//! use pumaga_ga::timing::{ClampedSpline, PathGrid, Topp};
//! // Three configurations of a 2-joint arm, 1 s apart, at rest at both ends (eq. 3.19).
//! let knots = [[0.0, 0.5], [0.4, 0.2], [1.0, -0.3]];
//! let mut spline = ClampedSpline::new(&knots, &[1.0, 1.0]).unwrap();
//! spline.refit(&[0.8, 1.3]).unwrap(); // new intervals, no allocation
//! let (mut v, mut a, mut j) = ([0.0; 2], [0.0; 2], [0.0; 2]);
//! spline.max_abs(&mut v, &mut a, &mut j); // exact max |q̇|, |q̈|, |q⃛| per joint
//!
//! // Time-optimal retiming of the same geometric path under joint limits.
//! let mut topp = Topp::new(PathGrid::from_spline(&spline, 50).unwrap());
//! topp.add_velocity_limits(&[1.0, 1.0]).unwrap();
//! topp.add_acceleration_limits(&[2.0, 2.0]).unwrap();
//! let p = topp.solve().unwrap();
//! assert!(p.duration() > 0.0);
//! let (s, sd, sdd) = p.eval(0.5 * p.duration()); // path parameter, its rate and acceleration
//! # let _ = (s, sd, sdd);
//! ```

pub mod limits;
pub mod optimizer;
pub mod robot;
pub mod sequence;
pub mod spline;
pub mod topp;
pub mod verification;

pub use limits::{verify_timing, LimitCheck, LimitEvaluator, LimitScratch};
pub use optimizer::{
    optimize_timing, EndConditions, Interpolation, TimeOptimizer, TimeOptimizerParams, TimeScratch,
    TimingResult,
};
pub use robot::{
    topp_time, verify_topp, PathParameter, SplinePath, ToppOptions, ToppProfile, ToppTiming,
};
pub use sequence::{
    check_knots_move, time_kinematic, time_path, timed_result, TOPP_VERIFY_PER_INTERVAL,
};
pub use spline::{ClampedSpline, SegmentMaxima, SplineEnds};
pub use topp::{Discretization, Infeasible, Parameterization, PathGrid, Row, Topp};
pub use verification::{spline_collisions, verify_spline_motion, SplineMotionCheck};
