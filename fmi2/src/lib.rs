//! The one generic FMI 2.0 layer of auv-fmu, and the only place with `unsafe` in the project.
//!
//! A model crate implements the safe [`Model`] trait and invokes [`export_fmi2!`] once; the
//! result, built as a `cdylib`, exports every function of `fmi2Functions.h` and can be zipped
//! with its `modelDescription.xml` (generated from the same [`ModelTable`]) into an FMU that
//! any FMI 2.0 master loads (fmpy, OMSimulator, Dymola, ...).
//!
//! # What the layer does, so the model does not have to
//!
//! - **C types** ([`types`]): own `#[repr(C)]` declarations checked against the standard
//!   headers.
//! - **No unwinding across the C boundary**: every function body runs in `catch_unwind`; a
//!   panic becomes `fmi2Fatal`, the panic message is logged, and the instance goes to the
//!   terminal `Fatal` state (only `fmi2FreeInstance` remains).
//! - **Argument checks**: NULL component, NULL arrays with `n > 0` (NULL with `n = 0` is
//!   fine), wrong state-vector lengths, unknown value references, NULL strings. A bad argument
//!   returns fmi2Error with a message and **leaves the instance unchanged and usable**.
//! - **Call sequence** ([`state`]): an explicit state machine; an illegal call returns
//!   fmi2Error and logs exactly `"<functionName>: illegal call sequence in state <StateName>"`.
//! - **Settability**: which variable may be set in which state follows from its causality,
//!   variability and initial (FMI 2.0.4 section 2.2.7): e.g. fixed parameters only before
//!   `fmi2ExitInitializationMode`, tunable parameters and inputs also during the simulation,
//!   outputs, calculated parameters, independents and constants never.
//! - **Time**: the layer owns the simulation time; `fmi2DoStep` checks the communication point
//!   (relative tolerance 1e-9), `h > 0`, the stop time.
//! - **GUID**: `fmi2Instantiate` compares the master's GUID with
//!   `model_description::guid(Model::table())`.
//! - **Handles**: instances and FMU states are `#[repr(C)]` with a tag (what, which model type)
//!   at offset 0, read before anything else, so a foreign or freed handle is refused after 16
//!   bytes. Each instance keeps a registry of the states it allocated: a state is dereferenced
//!   only if it is in there (freeing one twice, or using another instance's, is an fmi2Error),
//!   and `fmi2FreeInstance` frees those the master did not.
//! - **FMU state**: `fmi2GetFMUstate` clones the model ([`Model`] is `Clone`); the
//!   serialised form is a versioned, checksummed header around [`Model::serialize`]'s bytes.
//!   A deserialised state is checked before it exists: the header's times and state,
//!   [`Model::check_restored`], then every settable variable as its setter would (finite,
//!   min/max, enumeration items) and every other Real for finiteness.
//! - **Outputs**: `fmi2GetReal` and `fmi2GetDerivatives` never return a non-finite value with
//!   fmi2OK (fmi2Error naming the variable instead).
//! - **Unload**: the per-type cache and the model tables are freed at `dlclose` (an
//!   `.fini_array` hook, when no instance is alive), so loading and unloading a binary in a
//!   loop does not grow the process.
//! - **Logging** ([`Logger`]): through the master's logger, formatted in Rust and passed with a
//!   `"%s"` format, filtered by `loggingOn` and `fmi2SetDebugLogging` categories
//!   (`logStatusWarning`, `logStatusError`, `logEvents`, `logAll`). Every non-OK status is
//!   logged with its reason. Error and Fatal messages are always passed on.
//! - **Memory**: Rust allocation only (tables must say
//!   `can_not_use_memory_management_functions: true`); no global mutable state but the
//!   once-built per-type cache and a count of live instances, so instances are independent
//!   and may live on different threads.
//!
//! # Errors
//!
//! A model returns [`ModelResult`] = `Result<Status, ModelError>`: success is
//! [`Status::Ok`]/[`Status::Warning`]; failures are [`ModelError::Discard`],
//! [`ModelError::Error`] (rejected, instance unchanged), [`ModelError::Corrupted`] (instance
//! moves to the `Error` state, from which `fmi2Reset` recovers) and [`ModelError::Fatal`].
//! They become C statuses once, at the boundary, with the message logged as
//! `"<fmi2Function>: <message>"`.
//!
//! # Example
//!
//! A first-order lag `x' = (u - x) / tau` with output `y = x`, for CS and ME:
//!
//! ```
//! use std::sync::OnceLock;
//! use fmi2::{Logger, Model, ModelError, ModelResult, InstanceInfo, Status, Var};
//! use model_description::*;
//!
//! #[derive(Clone)]
//! pub struct Lag { u: f64, x: f64, tau: f64 }
//!
//! const VR_U: u32 = 0;
//! const VR_X: u32 = 1;
//! const VR_DX: u32 = 2;
//! const VR_TAU: u32 = 3;
//!
//! fn real(name: &'static str, vr: u32, causality: Causality, variability: Variability,
//!         initial: Option<Initial>, start: Start, derivative_of: Option<u32>) -> Variable {
//!     Variable {
//!         name, vr, causality, variability, initial, start,
//!         kind: Kind::Real { unit: None, display_unit: None, min: None, max: None,
//!                            nominal: None, derivative_of },
//!         description: "".into(), source: "",
//!     }
//! }
//!
//! pub fn model_table() -> &'static ModelTable {
//!     static T: OnceLock<ModelTable> = OnceLock::new();
//!     T.get_or_init(|| ModelTable {
//!         model_name: "Lag", model_identifier: "Lag", description: "first-order lag",
//!         version: "1", author: "", copyright: "", license: "",
//!         capabilities: Capabilities {
//!             co_simulation: true, model_exchange: true,
//!             can_handle_variable_communication_step_size: true,
//!             can_get_and_set_fmu_state: true, can_serialize_fmu_state: true,
//!             provides_directional_derivative: false,
//!             can_be_instantiated_only_once_per_process: false,
//!             can_not_use_memory_management_functions: true,
//!             needs_execution_tool: false, completed_integrator_step_not_needed: true,
//!         },
//!         units: vec![], enumerations: vec![],
//!         default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0,
//!                                                 tolerance: 1e-6, step_size: 0.01 },
//!         variables: vec![
//!             real("u", VR_U, Causality::Input, Variability::Continuous, None, Start::Real(0.0), None),
//!             real("x", VR_X, Causality::Output, Variability::Continuous,
//!                  Some(Initial::Exact), Start::Real(0.0), None),
//!             real("der(x)", VR_DX, Causality::Local, Variability::Continuous, None,
//!                  Start::None, Some(VR_X)),
//!             real("tau", VR_TAU, Causality::Parameter, Variability::Fixed, None, Start::Real(1.0), None),
//!         ],
//!         outputs: vec![Dependency { vr: VR_X, depends_on: Some(vec![]) }],
//!         derivatives: vec![Dependency { vr: VR_DX, depends_on: Some(vec![VR_U, VR_X]) }],
//!         initial_unknowns: vec![],
//!     })
//! }
//!
//! impl Model for Lag {
//!     fn table() -> &'static ModelTable { model_table() }
//!     fn new(_info: &InstanceInfo) -> Result<Self, ModelError> {
//!         Ok(Lag { u: 0.0, x: 0.0, tau: 1.0 })
//!     }
//!     fn get_real(&mut self, var: Var) -> Result<f64, ModelError> {
//!         Ok(match var.vr {
//!             VR_U => self.u,
//!             VR_X => self.x,
//!             VR_DX => (self.u - self.x) / self.tau,
//!             _ => self.tau,
//!         })
//!     }
//!     fn set_real(&mut self, var: Var, value: f64) -> Result<(), ModelError> {
//!         fmi2::check_real(var, value)?; // rejects NaN/Inf and min/max violations
//!         match var.vr {
//!             VR_U => self.u = value,
//!             VR_X => self.x = value,
//!             VR_TAU if value > 0.0 => self.tau = value,
//!             VR_TAU => return Err(ModelError::error("tau must be > 0")),
//!             _ => unreachable!("the layer only passes settable variables"),
//!         }
//!         Ok(())
//!     }
//!     fn do_step(&mut self, _t: f64, h: f64, log: &Logger) -> ModelResult {
//!         self.x = self.u + (self.x - self.u) * (-h / self.tau).exp();
//!         if self.x.abs() > 1e6 {
//!             log.warn("x is very large");
//!             return Ok(Status::Warning);
//!         }
//!         Ok(Status::Ok)
//!     }
//!     fn n_states(&self) -> usize { 1 }
//!     fn get_states(&self, x: &mut [f64]) { x[0] = self.x; }
//!     fn set_states(&mut self, x: &[f64]) -> Result<(), ModelError> { self.x = x[0]; Ok(()) }
//!     fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), ModelError> {
//!         dx[0] = (self.u - self.x) / self.tau;
//!         Ok(())
//!     }
//!     fn serialize(&self) -> Vec<u8> {
//!         let mut w = fmi2::bytes::Writer::new();
//!         w.f64(self.u).f64(self.x).f64(self.tau);
//!         w.finish()
//!     }
//!     fn deserialize(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
//!         let mut r = fmi2::bytes::Reader::new(bytes);
//!         *self = Lag { u: r.f64()?, x: r.f64()?, tau: r.f64()? };
//!         r.finish()
//!     }
//! }
//!
//! // In the cdylib crate, once, at the top level:
//! fmi2::export_fmi2!(Lag);
//! # fn main() {}
//! ```
//!
//! The model crate's `Cargo.toml` needs `crate-type = ["cdylib", "rlib"]`, dependencies on
//! this crate and `auv-fmu-model-description`, and a feature `export` that the invocation of
//! `export_fmi2!` is behind (`#[cfg(feature = "export")]`): the packaging tool builds the cdylib
//! with it, and every other crate links the model crate as a plain rlib (no clashing C
//! symbols). It should export `pub fn model_table()` for the packaging tool.

// The C ABI of FMI 2.0 is raw pointers and callbacks: this crate is where the project allows
// unsafe code (denied in every other crate by the workspace lints).
#![allow(unsafe_code)]

pub mod api;
pub mod bytes;
mod declare;
mod instance;
mod logger;
mod macros;
mod model;
mod restore;
pub mod snapshot;
pub mod state;
mod table_cell;
mod typedata;
pub mod types;
pub mod uri;

pub use declare::{Access, Decl, Declared, Get, Set};
pub use logger::{LogCategory, Logger};
pub use model::{
    check_integer, check_real, EventUpdate, FmuType, InstanceInfo, Model, ModelError, ModelResult,
    Status, Var,
};
pub use model_description::ModelTable;
pub use state::State;
pub use table_cell::{release_tables, TableCell};
pub use typedata::{Base, TypeCache, TypeData};
