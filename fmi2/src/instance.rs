//! The instance behind an `fmi2Component`, and the saved state behind an `fmi2FMUstate`.

use std::ffi::CString;

use crate::logger::LogSink;
use crate::model::{FmuType, InstanceInfo, Model};
use crate::state::State;
use crate::typedata::TypeData;

pub(crate) const INSTANCE_MAGIC: u64 = 0x4649_4d32_494e_5354; // "FIM2INST"
pub(crate) const SNAPSHOT_MAGIC: u64 = 0x4649_4d32_534e_4150; // "FIM2SNAP"

/// The layer's own part of an instance's state (saved with the model in FMU states).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LayerState {
    pub state: State,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub last_successful_time: f64,
    /// The first communication step size (for `canHandleVariableCommunicationStepSize=false`).
    pub first_step: Option<f64>,
}

impl LayerState {
    pub fn initial() -> LayerState {
        LayerState {
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            last_successful_time: 0.0,
            first_step: None,
        }
    }
}

/// One FMU instance; `fmi2Instantiate` returns `Box::into_raw` of this.
pub struct Instance<M: Model> {
    pub(crate) magic: u64,
    pub(crate) sink: LogSink,
    pub(crate) info: InstanceInfo,
    pub(crate) data: &'static TypeData,
    pub(crate) ls: LayerState,
    pub(crate) model: M,
    /// Backing store of the strings returned by the last `fmi2GetString`.
    pub(crate) strings: Vec<CString>,
}

impl<M: Model> Instance<M> {
    pub(crate) fn fmu_type(&self) -> FmuType {
        self.info.fmu_type
    }
}

/// A saved FMU state; `fmi2GetFMUstate` returns `Box::into_raw` of this.
pub(crate) struct Snapshot<M: Model> {
    pub magic: u64,
    pub ls: LayerState,
    pub fmu_type: FmuType,
    pub model: M,
}
