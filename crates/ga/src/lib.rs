//! pumaga-ga: the island-model genetic algorithm engine and the planners built on it
//! (Abu-Dakka 2011, chapters 3 and 4). One module per thesis section:
//!
//! - [`engine`]: the robot-agnostic GA (steady-state GA, island model; §3.1.3, §3.2).
//! - [`grid`]: the workspace grid and the adjacent configurations (§2.4.1, §3.1).
//! - [`path`]: the GA path planner (§3.2).
//! - [`indirect`]: the indirect method, path then time optimizer (§3.3).
//! - [`timing`]: clamped cubic splines, the GA time optimizer, TOPP-RA and the verification
//!   of timed motions (§3.4).
//! - [`trajectory`]: the direct trajectory planner (chapter 4).
//! - [`rrt`]: RRT-Connect in joint space, the front end for problems the grid cannot serve.
//! - [`search`]: A*, uniform-cost and greedy searches over adjacent configurations (the
//!   comparison procedures of Rubio et al. in §3.5.1).
//! - [`problem`], [`control`], [`method`], [`planner`], [`result`], [`sampling`]: the
//!   planning problem, the run control, the method names, the one entry point for every
//!   method, and the verified result.
//! - [`scenario`]: scenario files (TOML).

pub mod control;
pub mod engine;
pub mod grid;
pub mod indirect;
pub mod method;
pub mod path;
pub mod planner;
pub mod problem;
pub mod result;
pub mod rrt;
pub mod sampling;
pub mod scenario;
pub mod search;
pub mod timing;
pub mod trajectory;

pub use control::RunControl;
pub use planner::{plan, Method, PlannerParams};
pub use problem::{Limits, PlanningProblem};
pub use result::{Metrics, PlanResult, Verification};
