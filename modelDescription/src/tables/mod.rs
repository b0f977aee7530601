//! The variable tables of the project's FMUs, one module each.

pub mod autopilot;
pub mod mission;
pub mod plant;
pub mod trivial;
