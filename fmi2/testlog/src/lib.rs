//! Test-only: a recording `fmi2CallbackLogger`.
//!
//! Why C: `fmi2CallbackLogger` is variadic, and stable Rust cannot *define* a variadic
//! function. Declaring a non-variadic Rust `extern "C" fn` and casting it to the variadic
//! pointer type happens to work on x86_64 SysV (variadic and fixed arguments use the same
//! registers; the callee ignores `%al`), but calling a function through a pointer of a
//! different type is undefined behaviour in Rust and breaks on other ABIs (e.g. Apple arm64,
//! where variadic arguments go on the stack). So the logger is 30 lines of C, compiled with
//! the `cc` crate, which formats the message with `vsnprintf` exactly as a real master would
//! and passes the result to a fixed-signature Rust sink.

// A test master of the FMI layer: it calls the C functions and provides the C callbacks, so
// it needs unsafe code like the layer itself (denied in every other crate by the workspace lints).
#![allow(unsafe_code)]

pub mod every_variable;

use std::ffi::{c_char, c_int, c_void, CStr};
use std::sync::Mutex;

use fmi2::types::{fmi2CallbackFunctions, fmi2CallbackLogger, fmi2Status};

/// One logged message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Record {
    pub instance: String,
    /// The raw status value (0 = fmi2OK ... 4 = fmi2Fatal).
    pub status: i32,
    pub category: String,
    pub message: String,
}

type Sink = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

#[repr(C)]
struct Env {
    sink: Sink,
    user: *mut c_void,
}

extern "C" {
    fn fmi2_testlog_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: fmi2Status,
        category: *const c_char,
        format: *const c_char,
        ...
    );
}

/// `p` as an owned string, `<NULL>` for NULL.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string.
unsafe fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        // SAFETY: non-NULL (checked above); the C logger passes NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

unsafe extern "C" fn sink(
    user: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: `user` is the `records` box of the `Recorder` whose `Env` the C logger was given
    // (`Recorder::new`), alive as long as instances use its callbacks.
    let records = unsafe { &*(user as *const Mutex<Vec<Record>>) };
    // SAFETY: the C logger passes its instance name, category and formatted message: each
    // NULL or NUL-terminated, valid for this call.
    let r = unsafe {
        Record {
            instance: lossy(instance),
            status,
            category: lossy(category),
            message: lossy(message),
        }
    };
    if let Ok(mut v) = records.lock() {
        v.push(r);
    }
}

/// Records every message passed to its logger. Keep it alive (and unmoved contents are boxed,
/// so moving the `Recorder` itself is fine) as long as instances use its callbacks.
pub struct Recorder {
    env: Box<Env>,
    records: Box<Mutex<Vec<Record>>>,
}

// SAFETY: the raw pointer in `env` points into `records`, a Mutex.
unsafe impl Send for Recorder {}
// SAFETY: as for `Send`: all shared access goes through the Mutex.
unsafe impl Sync for Recorder {}

impl Default for Recorder {
    fn default() -> Self {
        Recorder::new()
    }
}

impl Recorder {
    pub fn new() -> Recorder {
        let records: Box<Mutex<Vec<Record>>> = Box::default();
        let env = Box::new(Env {
            sink,
            user: &*records as *const Mutex<Vec<Record>> as *mut c_void,
        });
        Recorder { env, records }
    }

    /// The C logger, typed as `fmi2CallbackLogger`.
    pub fn logger() -> fmi2CallbackLogger {
        Some(fmi2_testlog_logger)
    }

    /// Callback functions with this recorder's logger and environment (no memory functions).
    pub fn callbacks(&self) -> fmi2CallbackFunctions {
        fmi2CallbackFunctions {
            logger: Recorder::logger(),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: &*self.env as *const Env as *mut c_void,
        }
    }

    /// Removes and returns the messages recorded so far.
    pub fn take(&self) -> Vec<Record> {
        std::mem::take(&mut *self.records.lock().unwrap())
    }

    /// A copy of the messages recorded so far.
    pub fn records(&self) -> Vec<Record> {
        self.records.lock().unwrap().clone()
    }
}
