//! `#[repr(C)]` declarations of the FMI 2.0 C types.
//!
//! Checked by hand against the standard headers `fmi2TypesPlatform.h` (platform "default")
//! and `fmi2FunctionTypes.h` of the Modelica Association (modelica/fmi-standard, FMI 2.0.x):
//! the typedefs, the enum values, the field order of `fmi2CallbackFunctions` and
//! `fmi2EventInfo` (both under `#pragma pack(8)`, which equals natural alignment here), and
//! the variadic logger signature. The size assertions at the end of this file pin the layout.
//!
//! Enumerations that the FMU only *produces* (`fmi2Status`) are Rust `#[repr(C)]` enums.
//! Enumerations that the master *passes in* (`fmi2Type`, `fmi2StatusKind`) are plain
//! `c_int` with constants: a Rust enum receiving a value outside its variants would be
//! undefined behaviour, and a master may pass anything.

#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use std::ffi::{c_char, c_int, c_uint, c_void};

/// Opaque pointer to an FMU instance.
pub type fmi2Component = *mut c_void;
/// Opaque pointer to the master's environment, passed back to the callbacks.
pub type fmi2ComponentEnvironment = *mut c_void;
/// Opaque pointer to a saved FMU state.
pub type fmi2FMUstate = *mut c_void;
/// `unsigned int`.
pub type fmi2ValueReference = c_uint;
/// `double`.
pub type fmi2Real = f64;
/// `int`.
pub type fmi2Integer = c_int;
/// `int` (0 = false, anything else = true).
pub type fmi2Boolean = c_int;
/// `char`.
pub type fmi2Char = c_char;
/// `const fmi2Char*`, NUL-terminated UTF-8.
pub type fmi2String = *const fmi2Char;
/// `char`.
pub type fmi2Byte = c_char;

pub const fmi2True: fmi2Boolean = 1;
pub const fmi2False: fmi2Boolean = 0;

/// The value of `fmi2GetTypesPlatform()`.
pub const fmi2TypesPlatform: &std::ffi::CStr = c"default";
/// The value of `fmi2GetVersion()`.
pub const fmi2Version: &std::ffi::CStr = c"2.0";

/// `fmi2Status` (values 0..=5 as in the header).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum fmi2Status {
    fmi2OK = 0,
    fmi2Warning = 1,
    fmi2Discard = 2,
    fmi2Error = 3,
    fmi2Fatal = 4,
    fmi2Pending = 5,
}

impl fmi2Status {
    /// The C name, e.g. "fmi2Error".
    pub fn name(self) -> &'static str {
        match self {
            fmi2Status::fmi2OK => "fmi2OK",
            fmi2Status::fmi2Warning => "fmi2Warning",
            fmi2Status::fmi2Discard => "fmi2Discard",
            fmi2Status::fmi2Error => "fmi2Error",
            fmi2Status::fmi2Fatal => "fmi2Fatal",
            fmi2Status::fmi2Pending => "fmi2Pending",
        }
    }
}

/// `fmi2Type`, as passed in by the master.
pub type fmi2Type = c_int;
pub const fmi2ModelExchange: fmi2Type = 0;
pub const fmi2CoSimulation: fmi2Type = 1;

/// `fmi2StatusKind`, as passed in by the master.
pub type fmi2StatusKind = c_int;
pub const fmi2DoStepStatus: fmi2StatusKind = 0;
pub const fmi2PendingStatus: fmi2StatusKind = 1;
pub const fmi2LastSuccessfulTime: fmi2StatusKind = 2;
pub const fmi2Terminated: fmi2StatusKind = 3;

/// `fmi2CallbackLogger`: `void (*)(fmi2ComponentEnvironment, fmi2String instanceName,
/// fmi2Status, fmi2String category, fmi2String message, ...)`. `message` is a printf format;
/// this layer always passes `"%s"` and the text as the one variadic argument.
pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        componentEnvironment: fmi2ComponentEnvironment,
        instanceName: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    ),
>;
/// `fmi2CallbackAllocateMemory`: `void* (*)(size_t nobj, size_t size)` (unused by this layer).
pub type fmi2CallbackAllocateMemory =
    Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
/// `fmi2CallbackFreeMemory`: `void (*)(void* obj)` (unused by this layer).
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
/// `fmi2StepFinished`: `void (*)(fmi2ComponentEnvironment, fmi2Status)` (unused: no
/// asynchronous steps).
pub type fmi2StepFinished = Option<
    unsafe extern "C" fn(componentEnvironment: fmi2ComponentEnvironment, status: fmi2Status),
>;

/// `fmi2CallbackFunctions` (the fields are not `const` since FMI 2.0.1).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct fmi2CallbackFunctions {
    pub logger: fmi2CallbackLogger,
    pub allocateMemory: fmi2CallbackAllocateMemory,
    pub freeMemory: fmi2CallbackFreeMemory,
    pub stepFinished: fmi2StepFinished,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// `fmi2EventInfo`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct fmi2EventInfo {
    pub newDiscreteStatesNeeded: fmi2Boolean,
    pub terminateSimulation: fmi2Boolean,
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    pub nextEventTimeDefined: fmi2Boolean,
    pub nextEventTime: fmi2Real,
}

// Layout pins (64-bit targets: 5 pointers; 5 ints + padding + 1 double).
#[cfg(target_pointer_width = "64")]
const _: () = {
    assert!(std::mem::size_of::<fmi2CallbackFunctions>() == 40);
    assert!(std::mem::size_of::<fmi2EventInfo>() == 32);
    assert!(std::mem::offset_of!(fmi2EventInfo, nextEventTime) == 24);
    assert!(std::mem::size_of::<fmi2Status>() == std::mem::size_of::<c_int>());
};
