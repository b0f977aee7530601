//! The plant's states and outputs read from a running [`Simulator`]: what AUVPlant and
//! AUVMission (which reports the same outputs under the same value references) share. The
//! outputs themselves are declared once, in [`crate::table::plant_outputs`], each with its
//! reader, for any model that runs a simulator.

use auv_fmu::Simulator;
use fmi2::{ModelError, Var};

/// A model that runs the plant's simulator and can read its outputs.
pub trait ReadsPlant {
    /// The simulator at the model's present state and inputs (built first if need be).
    fn simulator(&mut self) -> Result<&Simulator, ModelError>;
}

/// Component `I` of the state vector (layout [`crate::table::STATES`]; the index comes from
/// [`crate::table::state_slot`], so it follows the layout).
pub fn read_state<M: ReadsPlant, const I: usize>(m: &mut M, _: Var) -> Result<f64, ModelError> {
    Ok(m.simulator()?.state()[I])
}
