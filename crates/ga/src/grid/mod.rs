//! The thesis' discretised workspace and the adjacent configurations that move the tool
//! through it (§2.4.1, §3.1): the Cartesian grid between the start and goal tool points
//! ([`Grid`], eq. 2.39–2.41) and the solver of the adjacent configuration C^k of a
//! configuration C^p at a neighbouring grid point ([`Adjacency`], eq. 3.1–3.5).

pub mod adjacency;
pub mod workspace;

pub use adjacency::{config_hash, Adjacency, AdjacencyParams, AdjacencyScratch, Node};
pub use workspace::{increment_for, obstacle_size, Grid, WorkspaceParams};

/// Why the workspace must not be extended again, if so: `control` stops the run.
pub(crate) fn extension_refused(control: &crate::control::RunControl) -> Option<String> {
    control.should_stop().then(|| control.stop_reason())
}
