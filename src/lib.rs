//! auv-fmu: the 6-DOF model of a REMUS-class AUV and the tools around it.
//!
//! The vehicle is the research vehicle of Makam, Mane, Sundaram and Sujit, "A Comprehensive
//! Study on Modelling and Control of Autonomous Underwater Vehicle" (after Prestero 2001);
//! the project's modelling decisions where the paper is silent or wrong are cited in place as
//! "MODEL.md N" (the section of the project's modelling notes, summarised in README.md).
//!
//! - [`params`]: the parameter sheet (paper tables `tmodpara`, `tfc`).
//! - [`kinematics`], [`dynamics`]: the equations of motion.
//! - [`current`]: the ocean current.
//! - [`hull`]: the submerged part of the hull near the free surface (MODEL.md 12).
//! - [`integrate`], [`sim`]: RK4 and Dormand-Prince stepping on a fixed grid.
//! - [`trim`](mod@trim), [`linearize`]: level flight and the linear subsystems; [`float`]: at
//!   rest at the surface.
//! - [`profile`]: named parameter sets (the paper's, and the consistent `remus100`).

pub mod cli;
pub mod control;
pub mod current;
pub mod dynamics;
pub mod eigen;
pub mod error;
pub mod float;
pub mod guidance;
pub mod hull;
pub mod integrate;
pub mod kinematics;
pub mod linearize;
pub mod mission;
pub mod params;
pub mod profile;
pub mod shared;
pub mod sim;
pub mod trim;

pub use current::{CurrentParams, OceanCurrent};
pub use dynamics::{Controls, EulerState, Plant, State};
pub use error::ModelError;
pub use params::{VehicleParams, KNOT_MPS};
pub use sim::{InitialCondition, Method, Outputs, Simulator, StepConfig};
pub use trim::{trim, Trim};
