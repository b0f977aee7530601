//! The safe side: the [`Model`] trait and the types a model sees.

use std::fmt;
use std::path::PathBuf;

use model_description::{Causality, Kind, ModelTable, Variability, Variable};

use crate::logger::Logger;

/// Which FMI interface an instance was created for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FmuType {
    ModelExchange,
    CoSimulation,
}

/// What `fmi2Instantiate` was told, handed to [`Model::new`] and [`Model::reset`].
#[derive(Debug, Clone, PartialEq)]
pub struct InstanceInfo {
    /// `instanceName` (lossily decoded as UTF-8).
    pub instance_name: String,
    pub fmu_type: FmuType,
    /// `fmuResourceLocation` as passed (lossily decoded), `None` if NULL.
    pub resource_location: Option<String>,
    /// The local directory of `fmuResourceLocation` if it is a `file:` URI (percent-decoded);
    /// `None` for NULL, empty or non-file locations. Not checked for existence.
    pub resource_dir: Option<PathBuf>,
    pub visible: bool,
    pub logging_on: bool,
}

/// Success of a model call: `fmi2OK` or `fmi2Warning`. A model returning `Warning` should
/// have said why with [`Logger::warn`]; if it did not, the layer logs a generic message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Status {
    #[default]
    Ok,
    Warning,
}

impl Status {
    /// The worse of two statuses.
    pub fn max(self, other: Status) -> Status {
        if self == Status::Warning || other == Status::Warning {
            Status::Warning
        } else {
            Status::Ok
        }
    }
}

/// A failed call. Converted to the C status once, at the boundary, and always logged there
/// (category `logStatusWarning` for `Discard`, `logStatusError` otherwise) as
/// `"<fmi2Function>: <message>"`.
///
/// The variant also says what happens to the instance:
///
/// | variant | C status | instance afterwards |
/// |---|---|---|
/// | `Discard` | `fmi2Discard` | unchanged (CS `fmi2DoStep`: state `StepFailed`) |
/// | `Error` | `fmi2Error` | unchanged and usable: the call was rejected (bad argument, bad value) and the model promises it changed nothing, or nothing that matters |
/// | `Corrupted` | `fmi2Error` | state `Error`: the model's state is no longer consistent; only getters (for diagnosis), `fmi2Reset` and `fmi2FreeInstance` are allowed |
/// | `Fatal` | `fmi2Fatal` | state `Fatal`: only `fmi2FreeInstance` is allowed |
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum ModelError {
    Discard(String),
    Error(String),
    Corrupted(String),
    Fatal(String),
}

impl ModelError {
    pub fn discard(msg: impl Into<String>) -> Self {
        ModelError::Discard(msg.into())
    }
    pub fn error(msg: impl Into<String>) -> Self {
        ModelError::Error(msg.into())
    }
    pub fn corrupted(msg: impl Into<String>) -> Self {
        ModelError::Corrupted(msg.into())
    }
    pub fn fatal(msg: impl Into<String>) -> Self {
        ModelError::Fatal(msg.into())
    }
    /// "Not supported by this model" (an `Error`, instance unchanged).
    pub fn unsupported(what: &str) -> Self {
        ModelError::Error(format!("{what} is not supported by this model"))
    }

    // The refusals of a variable without an accessor of the kind asked, worded once for every
    // model (the `missing` of the `Declared` getters and setters, and the block accessors that
    // find no entry for a value reference). The Real ones name the value reference too.
    // Inlined as the closures they replace were: called out of line, they cost Trivial's
    // fmi2GetReal of 12 values 4 instructions more (callgrind, benchmarks/fmi_step_cost.c).

    /// A Real variable without a value (an `Error`).
    #[inline(always)]
    pub fn no_real_value(var: Var) -> Self {
        ModelError::Error(format!("{} (vr {}) has no value", var.name(), var.vr))
    }
    /// A Real variable that cannot be set (an `Error`).
    #[inline(always)]
    pub fn real_not_settable(var: Var) -> Self {
        ModelError::Error(format!("{} (vr {}) cannot be set", var.name(), var.vr))
    }
    /// A variable without an Integer value (an `Error`).
    #[inline(always)]
    pub fn no_integer_value(var: Var) -> Self {
        ModelError::Error(format!("{} has no Integer value", var.name()))
    }
    /// A variable without a Boolean value (an `Error`).
    #[inline(always)]
    pub fn no_boolean_value(var: Var) -> Self {
        ModelError::Error(format!("{} has no Boolean value", var.name()))
    }
    /// A variable that cannot be set, named without its value reference (an `Error`).
    #[inline(always)]
    pub fn not_settable(var: Var) -> Self {
        ModelError::Error(format!("{} cannot be set", var.name()))
    }

    /// The message.
    pub fn message(&self) -> &str {
        match self {
            ModelError::Discard(m)
            | ModelError::Error(m)
            | ModelError::Corrupted(m)
            | ModelError::Fatal(m) => m,
        }
    }

    /// The C status this error is returned as.
    pub fn status(&self) -> crate::types::fmi2Status {
        use crate::types::fmi2Status as S;
        match self {
            ModelError::Discard(_) => S::fmi2Discard,
            ModelError::Error(_) | ModelError::Corrupted(_) => S::fmi2Error,
            ModelError::Fatal(_) => S::fmi2Fatal,
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for ModelError {}

/// The result of most model calls.
pub type ModelResult<T = Status> = Result<T, ModelError>;

/// A variable as the layer resolved it from a value reference: its position in
/// `Model::table().variables`, its value reference and its table entry.
#[derive(Debug, Clone, Copy)]
pub struct Var {
    /// Position in [`ModelTable::variables`] (0-based).
    pub index: usize,
    pub vr: u32,
    pub def: &'static Variable,
}

impl Var {
    /// The variable's name.
    pub fn name(&self) -> &'static str {
        self.def.name
    }
}

/// What `fmi2NewDiscreteStates` reports (Model Exchange). The default is "nothing happened".
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventUpdate {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    pub next_event_time: Option<f64>,
}

/// Checks a Real value about to be set: finite, and within the variable's `min`/`max` if the
/// table declares them. Returns an [`ModelError::Error`] naming the variable otherwise. A model
/// that wants to accept NaN (e.g. "no measurement") simply does not call this.
pub fn check_real(var: Var, value: f64) -> Result<(), ModelError> {
    if !value.is_finite() {
        return Err(ModelError::Error(format!(
            "{} (vr {}) = {value} is not a finite number",
            var.name(),
            var.vr
        )));
    }
    if let Kind::Real { min, max, .. } = &var.def.kind {
        if let Some(min) = min {
            if value < *min {
                return Err(ModelError::Error(format!(
                    "{} (vr {}) = {value} is below its minimum {}",
                    var.name(),
                    var.vr,
                    model_description::format_f64(*min)
                )));
            }
        }
        if let Some(max) = max {
            if value > *max {
                return Err(ModelError::Error(format!(
                    "{} (vr {}) = {value} is above its maximum {}",
                    var.name(),
                    var.vr,
                    model_description::format_f64(*max)
                )));
            }
        }
    }
    Ok(())
}

/// Checks an Integer value against the variable's `min`/`max` (Integer kind only).
pub fn check_integer(var: Var, value: i32) -> Result<(), ModelError> {
    if let Kind::Integer { min, max } = &var.def.kind {
        if min.is_some_and(|m| value < m) || max.is_some_and(|m| value > m) {
            return Err(ModelError::Error(format!(
                "{} (vr {}) = {value} is outside [{}, {}]",
                var.name(),
                var.vr,
                min.map_or("-inf".to_string(), |m| m.to_string()),
                max.map_or("inf".to_string(), |m| m.to_string()),
            )));
        }
    }
    Ok(())
}

/// A model behind the FMI 2.0 layer. Implement this and invoke
/// [`export_fmi2!`](crate::export_fmi2) once in the cdylib crate.
///
/// The layer has already done, before any of these methods is called: the NULL checks, the
/// call-sequence check, the value-reference lookup (so `var` is always a variable of the right
/// base type from [`Model::table`]), the causality/variability check of setters against the
/// current state, and the array-length checks of the Model Exchange functions. The model
/// checks *values* (see [`check_real`]).
///
/// Every method runs inside `catch_unwind`: a panic becomes `fmi2Fatal` with the panic message
/// logged, never an unwind into the master. Still, return errors rather than panic.
///
/// Methods with a default implementation are optional; the defaults either do nothing or
/// return an "unsupported" [`ModelError::Error`].
pub trait Model: Sized + Send + Clone + 'static {
    /// The variable table (build it once, e.g. in a `OnceLock`). The GUID, the value-reference
    /// index and the capability flags the layer enforces all come from it.
    fn table() -> &'static ModelTable;

    /// Creates an instance with all variables at their start values (`fmi2Instantiate`).
    fn new(info: &InstanceInfo) -> Result<Self, ModelError>;

    /// Back to the state right after [`Model::new`] (`fmi2Reset`). Default: `*self = Self::new(info)?`.
    fn reset(&mut self, info: &InstanceInfo) -> Result<(), ModelError> {
        *self = Self::new(info)?;
        Ok(())
    }

    // ----- variable access, by resolved variable -----

    /// Value of a Real variable.
    fn get_real(&mut self, var: Var) -> Result<f64, ModelError>;
    /// Sets a Real variable (settability already checked; the value is not).
    fn set_real(&mut self, var: Var, value: f64) -> Result<(), ModelError>;
    /// Value of an Integer or Enumeration variable.
    fn get_integer(&mut self, var: Var) -> Result<i32, ModelError> {
        Err(ModelError::error(format!(
            "{}: no Integer variables",
            var.name()
        )))
    }
    fn set_integer(&mut self, var: Var, _value: i32) -> Result<(), ModelError> {
        Err(ModelError::error(format!(
            "{}: no Integer variables",
            var.name()
        )))
    }
    fn get_boolean(&mut self, var: Var) -> Result<bool, ModelError> {
        Err(ModelError::error(format!(
            "{}: no Boolean variables",
            var.name()
        )))
    }
    fn set_boolean(&mut self, var: Var, _value: bool) -> Result<(), ModelError> {
        Err(ModelError::error(format!(
            "{}: no Boolean variables",
            var.name()
        )))
    }
    fn get_string(&mut self, var: Var) -> Result<String, ModelError> {
        Err(ModelError::error(format!(
            "{}: no String variables",
            var.name()
        )))
    }
    fn set_string(&mut self, var: Var, _value: &str) -> Result<(), ModelError> {
        Err(ModelError::error(format!(
            "{}: no String variables",
            var.name()
        )))
    }

    // ----- life cycle -----

    /// `fmi2SetupExperiment`. The layer keeps the time itself; this is informational.
    fn setup_experiment(
        &mut self,
        _tolerance: Option<f64>,
        _start_time: f64,
        _stop_time: Option<f64>,
    ) -> ModelResult {
        Ok(Status::Ok)
    }
    /// `fmi2EnterInitializationMode`.
    fn enter_initialization_mode(&mut self, _log: &Logger) -> ModelResult {
        Ok(Status::Ok)
    }
    /// `fmi2ExitInitializationMode`: compute everything that depends on the parameters and
    /// initial values set during initialisation.
    fn exit_initialization_mode(&mut self, _log: &Logger) -> ModelResult {
        Ok(Status::Ok)
    }
    /// `fmi2Terminate`.
    fn terminate(&mut self, _log: &Logger) -> ModelResult {
        Ok(Status::Ok)
    }

    // ----- Co-Simulation -----

    /// `fmi2DoStep` from `t` to `t + h`. The layer has checked that `t` is the current time,
    /// that `h > 0` is finite and that `t + h` does not pass the stop time.
    /// `Err(Discard)` moves the instance to `StepFailed` (last successful time = `t`).
    fn do_step(&mut self, _t: f64, _h: f64, _log: &Logger) -> ModelResult {
        Err(ModelError::unsupported("Co-Simulation (fmi2DoStep)"))
    }

    // ----- Model Exchange -----

    /// Number of continuous states (length of the ME state vector). Constant per instance.
    fn n_states(&self) -> usize {
        0
    }
    /// Number of event indicators. Constant per instance.
    fn n_event_indicators(&self) -> usize {
        0
    }
    /// `fmi2SetTime`.
    fn set_time(&mut self, _t: f64) {}
    /// `fmi2GetContinuousStates`; `x.len() == n_states()`.
    fn get_states(&self, _x: &mut [f64]) {}
    /// `fmi2SetContinuousStates`; `x.len() == n_states()`.
    fn set_states(&mut self, _x: &[f64]) -> Result<(), ModelError> {
        Ok(())
    }
    /// `fmi2GetDerivatives`; `dx.len() == n_states()`.
    fn derivatives(&mut self, _dx: &mut [f64]) -> Result<(), ModelError> {
        Ok(())
    }
    /// `fmi2GetNominalsOfContinuousStates`; default all 1.
    fn nominals(&self, x_nominal: &mut [f64]) {
        x_nominal.fill(1.0);
    }
    /// `fmi2GetEventIndicators`; `z.len() == n_event_indicators()`.
    fn event_indicators(&mut self, _z: &mut [f64]) -> Result<(), ModelError> {
        Ok(())
    }
    /// `fmi2EnterEventMode`.
    fn enter_event_mode(&mut self, _log: &Logger) -> ModelResult {
        Ok(Status::Ok)
    }
    /// `fmi2NewDiscreteStates`.
    fn update_discrete_states(&mut self, _log: &Logger) -> ModelResult<EventUpdate> {
        Ok(EventUpdate::default())
    }
    /// `fmi2CompletedIntegratorStep`: returns `(enter_event_mode, terminate_simulation)`.
    fn completed_integrator_step(&mut self, _log: &Logger) -> ModelResult<(bool, bool)> {
        Ok((false, false))
    }

    // ----- optional features (gated by the capability flags of the table) -----

    /// `fmi2GetDirectionalDerivative`: `dv_unknown = J[unknown, known] * dv_known` (all Real
    /// variables, lengths already checked). Only called if `providesDirectionalDerivative`.
    fn directional_derivative(
        &mut self,
        _unknown: &[Var],
        _known: &[Var],
        _dv_known: &[f64],
        _dv_unknown: &mut [f64],
    ) -> Result<(), ModelError> {
        Err(ModelError::unsupported("fmi2GetDirectionalDerivative"))
    }

    /// The model's state as bytes (`fmi2SerializeFMUstate`); the layer wraps it in a header
    /// with a magic, a format version, a GUID hash, the layer's own fields and a checksum.
    /// Only called if `canSerializeFMUstate`. See [`crate::bytes`] for helpers.
    fn serialize(&self) -> Vec<u8> {
        Vec::new()
    }
    /// Restores what [`Model::serialize`] wrote. Called on a *clone* of the instance's model,
    /// so an error leaves the instance unchanged. The bytes passed the layer's checksum, but
    /// check lengths anyway ([`crate::bytes::Reader`] does).
    fn deserialize(&mut self, _bytes: &[u8]) -> Result<(), ModelError> {
        Err(ModelError::unsupported("fmi2DeSerializeFMUstate"))
    }
    /// Checks a model that [`Model::deserialize`] just restored (still a clone) for what the
    /// variable table cannot say: cross-field rules and run-time fields (indices, limits,
    /// counters, caches), and every bound that keeps later calls finite and short. An error
    /// refuses the state. Afterwards the layer itself checks every settable variable the way
    /// [`check_real`]/[`check_integer`] do and every other Real for finiteness (through the
    /// getters, so they must not trust the fields this hook did not check).
    fn check_restored(&mut self) -> Result<(), ModelError> {
        Ok(())
    }
}

/// True if the variable may be set at all by the master (not constant, independent, output
/// or calculated parameter).
pub(crate) fn ever_settable(v: &Variable) -> bool {
    !matches!(v.variability, Variability::Constant)
        && !matches!(
            v.causality,
            Causality::Independent | Causality::Output | Causality::CalculatedParameter
        )
}
