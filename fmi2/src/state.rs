//! The FMI 2.0 call-sequence state machine (FMI 2.0.4 sections 3.2.3 and 4.2.4).
//!
//! Every instance is in exactly one [`State`]; every function has a bit mask ([`mask`]) of the
//! states where it may be called. A call outside its mask returns fmi2Error, logs
//! `"<functionName>: illegal call sequence in state <StateName>"`, and changes nothing.
//!
//! ```text
//!   Instantiated --EnterInitializationMode--> InitializationMode --ExitInitializationMode-->
//!      CS: StepComplete <--DoStep ok--+        (DoStep Discard --> StepFailed)
//!      ME: EventMode <--EnterEventMode-- ContinuousTimeMode <--EnterContinuousTimeMode-- EventMode
//!   StepComplete | StepFailed | EventMode | ContinuousTimeMode --Terminate--> Terminated
//!   any state but Fatal --Reset--> Instantiated
//!   ModelError::Corrupted --> Error (getters, Reset, FreeInstance, FMU state)
//!   ModelError::Fatal or a panic --> Fatal (only FreeInstance)
//! ```
//! Bad arguments (unknown value reference, NULL array, wrong length, non-settable variable,
//! out-of-sequence call, NaN rejected by the model) never change the state.

/// The states. `StepComplete`/`StepFailed` only occur for Co-Simulation instances,
/// `EventMode`/`ContinuousTimeMode` only for Model Exchange instances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum State {
    Instantiated = 0,
    InitializationMode = 1,
    StepComplete = 2,
    StepFailed = 3,
    EventMode = 4,
    ContinuousTimeMode = 5,
    Terminated = 6,
    Error = 7,
    Fatal = 8,
}

impl State {
    pub const fn bit(self) -> u16 {
        1 << (self as u16)
    }

    pub fn name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete",
            State::StepFailed => "StepFailed",
            State::EventMode => "EventMode",
            State::ContinuousTimeMode => "ContinuousTimeMode",
            State::Terminated => "Terminated",
            State::Error => "Error",
            State::Fatal => "Fatal",
        }
    }

    pub(crate) fn from_u8(v: u8) -> Option<State> {
        Some(match v {
            0 => State::Instantiated,
            1 => State::InitializationMode,
            2 => State::StepComplete,
            3 => State::StepFailed,
            4 => State::EventMode,
            5 => State::ContinuousTimeMode,
            6 => State::Terminated,
            7 => State::Error,
            8 => State::Fatal,
            _ => return None,
        })
    }
}

/// Allowed-state masks per function.
pub mod mask {
    use super::State as S;

    pub const INSTANTIATED: u16 = S::Instantiated.bit();
    pub const INIT: u16 = S::InitializationMode.bit();
    pub const STEP_COMPLETE: u16 = S::StepComplete.bit();
    pub const STEP_FAILED: u16 = S::StepFailed.bit();
    pub const EVENT: u16 = S::EventMode.bit();
    pub const CONT: u16 = S::ContinuousTimeMode.bit();
    pub const TERMINATED: u16 = S::Terminated.bit();
    pub const ERROR: u16 = S::Error.bit();

    /// Every state but Fatal.
    pub const NOT_FATAL: u16 =
        INSTANTIATED | INIT | STEP_COMPLETE | STEP_FAILED | EVENT | CONT | TERMINATED | ERROR;

    pub const SET_DEBUG_LOGGING: u16 = NOT_FATAL;
    pub const SETUP_EXPERIMENT: u16 = INSTANTIATED;
    pub const ENTER_INITIALIZATION_MODE: u16 = INSTANTIATED;
    pub const EXIT_INITIALIZATION_MODE: u16 = INIT;
    pub const TERMINATE: u16 = STEP_COMPLETE | STEP_FAILED | EVENT | CONT;
    pub const RESET: u16 = NOT_FATAL;
    /// fmi2GetReal/Integer/Boolean/String (in Error: for diagnosis).
    pub const GET: u16 = INIT | STEP_COMPLETE | STEP_FAILED | EVENT | CONT | TERMINATED | ERROR;
    /// fmi2SetReal (further restricted per variable, see [`crate::TypeData`]).
    pub const SET_REAL: u16 = INSTANTIATED | INIT | STEP_COMPLETE | EVENT | CONT;
    /// fmi2SetInteger/Boolean/String (discrete: not in ContinuousTimeMode).
    pub const SET_DISCRETE: u16 = INSTANTIATED | INIT | STEP_COMPLETE | EVENT;
    /// fmi2Get/Set/FreeFMUstate and the serialisation functions.
    pub const FMU_STATE: u16 = NOT_FATAL;
    pub const DIRECTIONAL_DERIVATIVE: u16 =
        INIT | STEP_COMPLETE | STEP_FAILED | EVENT | CONT | TERMINATED | ERROR;

    // Model Exchange
    pub const ENTER_EVENT_MODE: u16 = EVENT | CONT;
    pub const NEW_DISCRETE_STATES: u16 = EVENT;
    pub const ENTER_CONTINUOUS_TIME_MODE: u16 = EVENT;
    pub const COMPLETED_INTEGRATOR_STEP: u16 = CONT;
    pub const SET_TIME: u16 = EVENT | CONT;
    pub const SET_CONTINUOUS_STATES: u16 = CONT;
    pub const GET_DERIVATIVES: u16 = INIT | EVENT | CONT | TERMINATED | ERROR;
    pub const GET_EVENT_INDICATORS: u16 = INIT | EVENT | CONT | TERMINATED | ERROR;
    pub const GET_CONTINUOUS_STATES: u16 = INIT | EVENT | CONT | TERMINATED | ERROR;
    pub const GET_NOMINALS: u16 = INSTANTIATED | INIT | EVENT | CONT | TERMINATED | ERROR;

    // Co-Simulation
    pub const SET_REAL_INPUT_DERIVATIVES: u16 = INSTANTIATED | INIT | STEP_COMPLETE;
    pub const GET_REAL_OUTPUT_DERIVATIVES: u16 = STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR;
    pub const DO_STEP: u16 = STEP_COMPLETE;
    /// No asynchronous steps, so there is never a step in progress to cancel.
    pub const CANCEL_STEP: u16 = 0;
    pub const GET_STATUS: u16 = STEP_COMPLETE | STEP_FAILED | TERMINATED;
}
