//! pumaga-cli: the `plan` and `report` command lines of pumaga, their plots, and the thesis
//! experiments the report runs. Library users depend on pumaga-ga alone.
//!
//! - [`plot`]: PNG/SVG plots of results (joint profiles, convergence, the 3-D scene).
//! - [`args`]: the `plan` command line's arguments and their checks; [`batch`]: several
//!   scenarios in one run (inputs, result folders, summary lines).
//! - [`example2`]: generated problems in the manner of the thesis' Example 2 (§3.5.1.2).
//! - [`table41`]: the SQP-against-GA comparison of thesis Table 4.1 (§4.1.6).
//! - [`output`], [`signals`], [`stdio`]: the output folder as a transaction, the stop
//!   signals, standard output and error that never panic.

pub mod args;
pub mod batch;
pub mod example2;
pub mod output;
pub mod plot;
pub mod signals;
pub mod stdio;
pub mod table41;
