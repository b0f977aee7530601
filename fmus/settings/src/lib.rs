//! Parameter sets that more than one FMU exposes, each read and written by the value
//! references of its table (so names, value references and fields cannot drift):
//! - [`plant`]: the vehicle, current and integrator parameters (AUVPlant, AUVMission);
//! - [`controller`]: controller choice, survey and gains (AUVAutopilot, AUVMission).
//!
//! A plain library of its own, because the FMU cdylibs cannot link each other.

pub mod controller;
pub mod plant;

pub use controller::ControllerSettings;
pub use plant::PlantParameters;
