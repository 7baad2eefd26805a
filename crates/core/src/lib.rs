//! pumaga-core: robot models, kinematics, dynamics, obstacle geometry and collision checks
//! for the GA planners of pumaga (Abu-Dakka 2011, chapter 2).
//!
//! The layout follows Pinocchio: an immutable [`model::Model`] and reusable per-thread
//! data (`kinematics::Data`, `dynamics::Data`); algorithms are functions of
//! (model, data, inputs) and allocate nothing.

// Tests written `!(x > y)` are deliberate: they are also true for NaN, so a NaN input is
// rejected (clippy would have `partial_cmp`, which says the same less plainly).
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod collision;
pub mod dynamics;
pub mod error;
pub mod fsio;
pub mod geometry;
pub mod ik;
pub mod kinematics;
pub mod mbm;
pub mod model;
pub mod robot_file;
pub mod robots;
pub mod srdf;
pub mod urdf;
pub mod validity;

pub use error::{Error, Result};
pub use model::{Joint, JointKind, JointLimits, Link, Mdh, Model, NamedPoint, Pose, Segment};
pub use nalgebra;
