//! pumaga-ga: the island-model genetic algorithm engine and the planners built on it
//! (Abu-Dakka 2011, chapters 3 and 4).
//!
//! - [`engine`]: the robot-agnostic GA (steady-state GA, island model).
//! - [`problem`]: a planning problem (robot, scene, start, goal, limits).
//! - [`result`]: the result type every planner returns, its metrics and verification.
//! - [`scenario`]: scenario files (TOML): robot, obstacles, start, goal, limits, method.
//! - [`timing`]: clamped cubic splines and time-optimal path parameterisation.
//! - [`trajectory`]: the direct trajectory planner of chapter 4.

pub mod adjacency;
pub mod engine;
pub mod example2;
pub mod path;
pub mod planner;
#[cfg(feature = "plot")]
pub mod plot;
pub mod problem;
pub mod result;
pub mod sampling;
pub mod scenario;
pub mod search;
pub mod timed;
pub mod timing;
pub mod trajectory;
pub mod workspace;

pub use path::RunControl;
pub use planner::{plan, Method, PlannerParams};
pub use problem::{Limits, PlanningProblem};
pub use result::{Metrics, PlanResult, Verification};
