//! Timing kernels, robot-agnostic (thesis §3.4): the clamped cubic spline of the time
//! optimizer (eq. 3.13–3.36) and a time-optimal path parameterization by reachability
//! analysis (TOPP-RA, Pham & Pham 2018) used as a reference for what the actuators allow.
//!
//! Neither kernel knows about robots: TOPP takes the robot dynamics as a closure.

pub mod spline;
pub mod topp;

pub use spline::{ClampedSpline, SegmentMaxima, SplineEnds};
pub use topp::{Discretization, Infeasible, Parameterization, PathGrid, Row, Topp};
