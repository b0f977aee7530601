//! The generic implementations behind every exported `fmi2*` function.
//!
//! Each function here has the C signature of its `fmi2*` counterpart plus a type parameter
//! `M: Model`; [`export_fmi2!`](crate::export_fmi2) only forwards to them. They are public so
//! that tests (or unusual exporters) can call them directly for any model type.
//!
//! # Safety
//!
//! All functions are `unsafe`: the caller (the master) guarantees what FMI 2.0 requires of
//! it: `c` is NULL or a pointer returned by [`instantiate`] for the same `M` and not yet
//! freed; array pointers are NULL or valid for the given number of elements; strings are NULL
//! or NUL-terminated; no two calls run concurrently on the same instance. Everything else
//! (NULLs, wrong lengths, unknown value references, call sequence, panics) is checked here.

#![allow(non_upper_case_globals)]
// the C constant names (fmi2CoSimulation, ...) in patterns
// One contract for all functions, stated in the module's `# Safety` section above.
#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::bytes::{fnv1a, Reader, Writer};
use crate::instance::{Instance, LayerState, Snapshot, Tag};
use crate::logger::{to_cstring, LogCategory, LogSink, Logger};
use crate::model::{FmuType, InstanceInfo, Model, ModelError, ModelResult, Status, Var};
use crate::restore;
use crate::state::{mask, State};
use crate::typedata::{causality_name, variability_name, Base, TypeCache};
use crate::types::*;
use crate::uri;

use fmi2Status::*;

// ---------------------------------------------------------------------------------------------
// plumbing

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".to_string()
    }
}

/// The instance behind `c`, or `None` for NULL or a pointer that is not a live instance of
/// this model type: only the 16-byte [`Tag`] at offset 0 is read to decide (a foreign or freed
/// handle is refused without reading past it; best effort, since any pointer may be passed).
///
/// # Safety
/// `c` is NULL or a pointer to at least 16 readable bytes (the master's contract).
unsafe fn instance_ptr<M: Model>(c: fmi2Component) -> Option<*mut Instance<M>> {
    if c.is_null() || !(c as usize).is_multiple_of(std::mem::align_of::<Instance<M>>()) {
        return None;
    }
    let p = c as *mut Instance<M>;
    // SAFETY: a non-NULL, aligned component is at least a Tag's size of readable memory by
    // the master's contract (any FMU's instance is larger than 16 bytes).
    let tag = unsafe { std::ptr::read_volatile(std::ptr::addr_of!((*p).tag)) };
    if tag != Tag::instance::<M>() {
        return None;
    }
    Some(p)
}

fn error_category(s: fmi2Status) -> LogCategory {
    if s >= fmi2Error {
        LogCategory::StatusError
    } else {
        LogCategory::StatusWarning
    }
}

/// Runs `body` on the instance behind `c` with every check of the layer: NULL component,
/// call sequence (`allowed` mask), interface (`only`), panic catching, status conversion and
/// logging, and the state change of `Corrupted`/`Fatal` errors.
///
/// # Safety
/// `c` is NULL or an instance from [`instantiate`] for `M`, not yet freed, with no other call
/// running on it (the module's contract).
unsafe fn guarded<M: Model>(
    c: fmi2Component,
    func: &'static str,
    allowed: u16,
    only: Option<FmuType>,
    body: impl FnOnce(&mut Instance<M>) -> ModelResult,
) -> fmi2Status {
    // SAFETY: `c` is NULL or an instance of `M` by this function's contract (module `# Safety`).
    let Some(p) = (unsafe { instance_ptr::<M>(c) }) else {
        // Nothing to log through: the logger lives in the instance.
        return fmi2Error;
    };
    {
        // SAFETY: `instance_ptr` found the instance tag of `M` at `p`, so `p` is a live
        // `Instance<M>` from `instantiate`; no other call runs on it (FMI 2.0: one thread per
        // instance), so this is the only reference.
        let inst = unsafe { &mut *p };
        let state = inst.ls.state;
        if allowed & state.bit() == 0 {
            let msg = format!("{func}: illegal call sequence in state {}", state.name());
            inst.sink.log(fmi2Error, LogCategory::StatusError, &msg);
            return fmi2Error;
        }
        if let Some(t) = only {
            if inst.fmu_type() != t {
                let msg = format!(
                    "{func}: not available for a {} instance",
                    match inst.fmu_type() {
                        FmuType::CoSimulation => "Co-Simulation",
                        FmuType::ModelExchange => "Model Exchange",
                    }
                );
                inst.sink.log(fmi2Error, LogCategory::StatusError, &msg);
                return fmi2Error;
            }
        }
    }
    // SAFETY: as above; the reference of the checks has ended.
    let warnings_before = unsafe { (*p).sink.warnings() };
    // SAFETY: as above; `body` gets the only reference for its duration.
    let result = catch_unwind(AssertUnwindSafe(|| body(unsafe { &mut *p })));
    // SAFETY: as above; the reference `body` had has ended (a panic in it was caught).
    let inst = unsafe { &mut *p };
    match result {
        Ok(Ok(Status::Ok)) => fmi2OK,
        Ok(Ok(Status::Warning)) => {
            if inst.sink.warnings() == warnings_before {
                inst.sink.log(
                    fmi2Warning,
                    LogCategory::StatusWarning,
                    &format!("{func}: the model returned fmi2Warning"),
                );
            }
            fmi2Warning
        }
        Ok(Err(e)) => {
            let status = e.status();
            match e {
                ModelError::Corrupted(_) => inst.ls.state = State::Error,
                ModelError::Fatal(_) => inst.ls.state = State::Fatal,
                ModelError::Discard(_) | ModelError::Error(_) => {}
            }
            inst.sink.log(
                status,
                error_category(status),
                &format!("{func}: {}", e.message()),
            );
            status
        }
        Err(payload) => {
            inst.ls.state = State::Fatal;
            let msg = format!("{func}: panic in the model: {}", panic_message(&*payload));
            // The logger itself is the master's C code and cannot unwind.
            inst.sink.log(fmi2Fatal, LogCategory::StatusError, &msg);
            fmi2Fatal
        }
    }
}

// The array checks run in every get and set: inline, with their messages out of line (the
// size is a constant there, so the length check folds to one comparison).
#[inline]
fn check_len(n: usize, size: usize, what: &str) -> Result<(), ModelError> {
    if n.checked_mul(size.max(1))
        .is_none_or(|b| b > isize::MAX as usize)
    {
        return Err(bad_array(what, n, ArrayFault::TooLong));
    }
    Ok(())
}

/// What is wrong with an array argument.
#[derive(Clone, Copy)]
enum ArrayFault {
    TooLong,
    Null,
    Misaligned,
}

#[cold]
#[inline(never)]
fn bad_array(what: &str, n: usize, fault: ArrayFault) -> ModelError {
    ModelError::error(match fault {
        ArrayFault::TooLong => format!("argument {what}: length {n} is too large"),
        ArrayFault::Null => format!("argument {what} is NULL but its length is {n}"),
        ArrayFault::Misaligned => format!("argument {what} is misaligned"),
    })
}

/// `p[0..n]`; NULL is fine when `n == 0`.
///
/// # Safety
/// `p` is NULL or valid for reading `n` elements while the result lives.
#[inline]
unsafe fn in_slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], ModelError> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(bad_array(what, n, ArrayFault::Null));
    }
    if !(p as usize).is_multiple_of(std::mem::align_of::<T>()) {
        return Err(bad_array(what, n, ArrayFault::Misaligned));
    }
    check_len(n, std::mem::size_of::<T>(), what)?;
    // SAFETY: non-NULL, aligned and at most isize::MAX bytes (checked above); valid for
    // reading `n` elements by this function's contract (the master's, FMI 2.0).
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// `p[0..n]` for writing; NULL is fine when `n == 0`.
///
/// # Safety
/// `p` is NULL or valid for writing `n` elements, unaliased, while the result lives.
#[inline]
unsafe fn out_slice<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], ModelError> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(bad_array(what, n, ArrayFault::Null));
    }
    if !(p as usize).is_multiple_of(std::mem::align_of::<T>()) {
        return Err(bad_array(what, n, ArrayFault::Misaligned));
    }
    check_len(n, std::mem::size_of::<T>(), what)?;
    // SAFETY: non-NULL, aligned and at most isize::MAX bytes (checked above); valid for
    // writing `n` elements and not aliased by this function's contract (the master's, FMI 2.0).
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A single out-parameter.
///
/// # Safety
/// `p` is NULL or points to a writable, unaliased `T` while the result lives.
unsafe fn out_ref<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T, ModelError> {
    if p.is_null() {
        return Err(ModelError::error(format!("argument {what} is NULL")));
    }
    if !(p as usize).is_multiple_of(std::mem::align_of::<T>()) {
        return Err(ModelError::error(format!("argument {what} is misaligned")));
    }
    // SAFETY: non-NULL and aligned (checked above); points to a writable, unaliased `T` by
    // this function's contract (the master's, FMI 2.0).
    Ok(unsafe { &mut *p })
}

/// `p` as an owned string, invalid UTF-8 replaced; `None` for NULL.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string.
unsafe fn c_str_lossy(p: fmi2String) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-NULL (checked above) and NUL-terminated by this function's contract.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// Inline with the message out of line: it runs on every doStep's communication point.
#[inline]
fn check_finite(x: f64, what: &str) -> Result<(), ModelError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(not_finite(x, what))
    }
}

#[cold]
#[inline(never)]
fn not_finite(x: f64, what: &str) -> ModelError {
    ModelError::error(format!("{what} = {x} is not finite"))
}

// ---------------------------------------------------------------------------------------------
// inquiry, logging, creation

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    fmi2TypesPlatform.as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    fmi2Version.as_ptr()
}

/// `fmi2SetDebugLogging`. An unknown category name is an error (the known ones in the same
/// call are still applied).
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        // SAFETY: by the caller's FMI 2.0 contract `categories` is NULL or valid for reading
        // `n_categories` elements; `in_slice` refuses NULL and misalignment before reading.
        let names = unsafe { in_slice(categories, n_categories, "categories") }?;
        let mut cats = Vec::with_capacity(names.len());
        let mut unknown = Vec::new();
        for (i, &p) in names.iter().enumerate() {
            // SAFETY: by the caller's FMI 2.0 contract `p` is NULL or a NUL-terminated string.
            match unsafe { c_str_lossy(p) } {
                None => unknown.push(format!("categories[{i}] = NULL")),
                Some(s) => match LogCategory::from_name(&s) {
                    Some(cat) => cats.push(cat),
                    None => unknown.push(format!("\"{s}\"")),
                },
            }
        }
        if names.is_empty() || !cats.is_empty() {
            inst.sink.set_debug_logging(logging_on != fmi2False, &cats);
        }
        if unknown.is_empty() {
            Ok(Status::Ok)
        } else {
            Err(ModelError::error(format!(
                "unknown log categories {} (known: logStatusWarning, logStatusError, logEvents, logAll)",
                unknown.join(", ")
            )))
        }
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2SetDebugLogging",
            mask::SET_DEBUG_LOGGING,
            None,
            body,
        )
    }
}

/// `fmi2Instantiate`. Returns NULL (after logging the reason, if there is a logger) on: NULL
/// `functions` or logger, NULL instance name or GUID, GUID mismatch, an fmuType the table
/// does not support, a broken table, or [`Model::new`] failing or panicking.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    cache: &'static TypeCache,
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null()
        || !(functions as usize).is_multiple_of(std::mem::align_of::<fmi2CallbackFunctions>())
    {
        return std::ptr::null_mut();
    }
    // SAFETY: non-NULL and aligned (checked above); points to the master's callback struct by
    // this function's contract (FMI 2.0 fmi2Instantiate).
    let cb = unsafe { *functions };
    if cb.logger.is_none() {
        return std::ptr::null_mut();
    }
    // SAFETY: by the caller's FMI 2.0 contract `instance_name` is NULL or a NUL-terminated string.
    let name = unsafe { c_str_lossy(instance_name) };
    let sink = LogSink::new(
        cb.logger,
        cb.componentEnvironment,
        name.as_deref().unwrap_or(""),
        logging_on != fmi2False,
    );
    let fail = |msg: String| {
        sink.log(
            fmi2Error,
            LogCategory::StatusError,
            &format!("fmi2Instantiate: {msg}"),
        );
        std::ptr::null_mut()
    };
    let Some(name) = name else {
        return fail("instanceName is NULL".into());
    };
    // SAFETY: by the caller's FMI 2.0 contract `fmu_guid` is NULL or a NUL-terminated string.
    let Some(guid) = (unsafe { c_str_lossy(fmu_guid) }) else {
        return fail("fmuGUID is NULL".into());
    };
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<Box<Instance<M>>, String> {
        let data = cache.get(M::table)?;
        if guid != data.guid {
            return Err(format!(
                "GUID mismatch: the master passed {guid}, this binary of {} has {} \
                 (modelDescription.xml and binary are from different builds)",
                data.table.model_identifier, data.guid
            ));
        }
        let caps = &data.table.capabilities;
        let ty = match fmu_type {
            fmi2ModelExchange if caps.model_exchange => FmuType::ModelExchange,
            fmi2CoSimulation if caps.co_simulation => FmuType::CoSimulation,
            fmi2ModelExchange | fmi2CoSimulation => {
                return Err(format!(
                    "{} does not support {}",
                    data.table.model_identifier,
                    if fmu_type == fmi2ModelExchange {
                        "Model Exchange"
                    } else {
                        "Co-Simulation"
                    }
                ))
            }
            other => return Err(format!("invalid fmuType {other}")),
        };
        // SAFETY: by the caller's FMI 2.0 contract `fmu_resource_location` is NULL or a
        // NUL-terminated string.
        let resource_location = unsafe { c_str_lossy(fmu_resource_location) };
        let info = InstanceInfo {
            instance_name: name.clone(),
            fmu_type: ty,
            resource_dir: resource_location.as_deref().and_then(uri::resource_dir),
            resource_location,
            visible: visible != fmi2False,
            logging_on: logging_on != fmi2False,
        };
        let model = M::new(&info).map_err(|e| e.message().to_string())?;
        Ok(Box::new(Instance {
            tag: Tag::instance::<M>(),
            sink: LogSink::new(
                cb.logger,
                cb.componentEnvironment,
                &name,
                logging_on != fmi2False,
            ),
            info,
            data,
            ls: LayerState::initial(),
            model,
            strings: Vec::new(),
            states: Default::default(),
        }))
    }));
    match result {
        Ok(Ok(inst)) => {
            LIVE_INSTANCES.fetch_add(1, Ordering::AcqRel);
            Box::into_raw(inst) as fmi2Component
        }
        Ok(Err(msg)) => fail(msg),
        Err(payload) => fail(format!("panic in the model: {}", panic_message(&*payload))),
    }
}

/// `fmi2FreeInstance`: allowed in every state, NULL is ignored. Frees the FMU states of this
/// instance that the master did not free (FMI 2.0.4 section 2.1.5: all memory the FMU
/// allocated); a stale handle to one of them is then as invalid as the instance handle.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    // SAFETY: `c` is NULL or an instance of `M` by this function's contract (module `# Safety`).
    let Some(p) = (unsafe { instance_ptr::<M>(c) }) else {
        return;
    };
    // SAFETY: `instance_ptr` found the instance tag of `M` at `p`: a live `Instance<M>`.
    unsafe { Tag::clear(std::ptr::addr_of_mut!((*p).tag)) };
    LIVE_INSTANCES.fetch_sub(1, Ordering::AcqRel);
    // SAFETY: `p` came from `Box::into_raw` in `instantiate` and is freed only here (FMI 2.0:
    // no call on the instance after fmi2FreeInstance; its tag is now cleared).
    let boxed = unsafe { Box::from_raw(p) };
    // A panicking Drop of the model must not unwind into the master; the memory of whatever
    // was being dropped then leaks, which is the best we can do.
    let _ = catch_unwind(AssertUnwindSafe(move || {
        let mut inst = boxed;
        for addr in std::mem::take(&mut inst.states) {
            // SAFETY: the registry holds exactly the live states this instance allocated;
            // `take` removed them, so each is freed once.
            unsafe { drop_snapshot::<M>(addr as *mut Snapshot<M>) };
        }
        drop(inst);
    }));
}

/// Instances of this library not yet freed (all model types of the library together).
static LIVE_INSTANCES: AtomicUsize = AtomicUsize::new(0);

/// The library's unload hook ([`export_fmi2!`](crate::export_fmi2) registers it in
/// `.fini_array` on Linux and as a TLS callback on Windows, so it runs at `dlclose` /
/// `FreeLibrary` and at process exit; macOS has no such hook here yet): frees the per-type cache and
/// the model tables, which every load would otherwise leave behind (the heap outlives the
/// unmapped library). Skipped while an instance is alive: a master that unloads a library
/// with live instances, or exits while a thread still steps one, keeps its tables.
///
/// # Safety
/// Only from the unload hook: no call into this library may run or follow.
pub unsafe fn unload(cache: &'static TypeCache) {
    if LIVE_INSTANCES.load(Ordering::Acquire) == 0 {
        // SAFETY: no instance is alive and, by this function's contract, no call runs or
        // follows, so no reference into the cache or the tables is used again.
        unsafe {
            cache.release();
            crate::release_tables();
        }
    }
}

// ---------------------------------------------------------------------------------------------
// life cycle

/// `fmi2SetupExperiment`.
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        check_finite(start_time, "startTime")?;
        let tol = if tolerance_defined != fmi2False {
            if !(tolerance.is_finite() && tolerance > 0.0) {
                return Err(ModelError::error(format!(
                    "tolerance = {tolerance} must be finite and > 0"
                )));
            }
            Some(tolerance)
        } else {
            None
        };
        let stop = if stop_time_defined != fmi2False {
            check_finite(stop_time, "stopTime")?;
            if stop_time < start_time {
                return Err(ModelError::error(format!(
                    "stopTime = {stop_time} < startTime = {start_time}"
                )));
            }
            Some(stop_time)
        } else {
            None
        };
        let s = inst.model.setup_experiment(tol, start_time, stop)?;
        inst.ls.tolerance = tol;
        inst.ls.start_time = start_time;
        inst.ls.stop_time = stop;
        inst.ls.time = start_time;
        inst.ls.last_successful_time = start_time;
        inst.model.set_time(start_time);
        Ok(s)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2SetupExperiment", mask::SETUP_EXPERIMENT, None, body) }
}

/// `fmi2EnterInitializationMode`.
pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        let s = inst
            .model
            .enter_initialization_mode(&Logger::new(&inst.sink))?;
        inst.ls.state = State::InitializationMode;
        Ok(s)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2EnterInitializationMode",
            mask::ENTER_INITIALIZATION_MODE,
            None,
            body,
        )
    }
}

/// `fmi2ExitInitializationMode`: to StepComplete (CS) or EventMode (ME).
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        let s = inst
            .model
            .exit_initialization_mode(&Logger::new(&inst.sink))?;
        inst.ls.state = match inst.fmu_type() {
            FmuType::CoSimulation => State::StepComplete,
            FmuType::ModelExchange => State::EventMode,
        };
        inst.ls.last_successful_time = inst.ls.time;
        Ok(s)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2ExitInitializationMode",
            mask::EXIT_INITIALIZATION_MODE,
            None,
            body,
        )
    }
}

/// `fmi2Terminate`.
pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        let s = inst.model.terminate(&Logger::new(&inst.sink))?;
        inst.ls.state = State::Terminated;
        Ok(s)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2Terminate", mask::TERMINATE, None, body) }
}

/// `fmi2Reset`: back to Instantiated with the start values (also from the Error state).
pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        let info = inst.info.clone();
        inst.model.reset(&info)?;
        inst.ls = LayerState::initial();
        inst.strings.clear();
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2Reset", mask::RESET, None, body) }
}

// ---------------------------------------------------------------------------------------------
// getters and setters

/// The layer's guarantee that fmi2OK never comes with a non-finite Real: a model that computed
/// one (an overflow the model did not foresee) gets an fmi2Error naming the variable instead.
/// Inline with the message out of line: it runs on every value a master reads.
#[inline]
fn finite_output(var: Var, x: f64) -> Result<f64, ModelError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(not_finite_output(var, x))
    }
}

#[cold]
#[inline(never)]
fn not_finite_output(var: Var, x: f64) -> ModelError {
    ModelError::error(format!(
        "{} (vr {}) evaluates to {x}: the model left its finite range (an input or state too large?)",
        var.name(),
        var.vr
    ))
}

/// Reads `nvr` values by value reference into `value`, each through `get`.
///
/// # Safety
/// The module's contract for `c`, `vr` and `value` (each array valid for `nvr` elements).
unsafe fn get_values<M: Model, T>(
    c: fmi2Component,
    func: &'static str,
    base: Base,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    mut get: impl FnMut(&mut Instance<M>, Var) -> Result<T, ModelError>,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        // SAFETY: by the caller's FMI 2.0 contract `vr` is NULL or valid for reading `nvr`
        // elements; `in_slice` refuses NULL and misalignment before reading.
        let vrs = unsafe { in_slice(vr, nvr, "vr") }?;
        // SAFETY: by the caller's FMI 2.0 contract `value` is NULL or valid for writing `nvr`
        // elements; `out_slice` refuses NULL and misalignment before writing.
        let out = unsafe { out_slice(value, nvr, "value") }?;
        for (v, o) in vrs.iter().zip(out.iter_mut()) {
            let var = inst.data.lookup(base, *v)?;
            *o = get(inst, var)?;
        }
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, func, mask::GET, None, body) }
}

/// Resolves and checks all value references first (so an unknown or non-settable one changes
/// nothing), then sets them in order. A value the model rejects stops there: the earlier
/// elements of the same call stay set.
///
/// # Safety
/// The module's contract for `c`, `vr` and `value` (each array valid for `nvr` elements).
#[allow(clippy::too_many_arguments)]
unsafe fn set_values<M: Model, T: Copy>(
    c: fmi2Component,
    func: &'static str,
    allowed: u16,
    base: Base,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    mut set: impl FnMut(&mut M, Var, T) -> Result<(), ModelError>,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        // SAFETY: by the caller's FMI 2.0 contract `vr` is NULL or valid for reading `nvr`
        // elements; `in_slice` refuses NULL and misalignment before reading.
        let vrs = unsafe { in_slice(vr, nvr, "vr") }?;
        // SAFETY: by the caller's FMI 2.0 contract `value` is NULL or valid for reading `nvr`
        // elements; `in_slice` refuses NULL and misalignment before reading.
        let vals = unsafe { in_slice(value, nvr, "value") }?;
        let state = inst.ls.state;
        let mut vars = Vec::with_capacity(vrs.len());
        for v in vrs {
            let var = inst.data.lookup(base, *v)?;
            if inst.data.set_mask(var) & state.bit() == 0 {
                return Err(ModelError::error(format!(
                    "variable {} (vr {}, causality {}, variability {}) cannot be set in state {}",
                    var.name(),
                    var.vr,
                    causality_name(var.def.causality),
                    variability_name(var.def.variability),
                    state.name()
                )));
            }
            vars.push(var);
        }
        for (var, val) in vars.into_iter().zip(vals.iter()) {
            set(&mut inst.model, var, *val)?;
        }
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, func, allowed, None, body) }
}

/// `fmi2GetReal`.
pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: the caller's FMI 2.0 contract (module `# Safety`) is passed on unchanged:
    // `c` is NULL or an instance of `M`, `vr` and `value` NULL or valid for `nvr` elements.
    unsafe {
        get_values::<M, f64>(c, "fmi2GetReal", Base::Real, vr, nvr, value, |i, v| {
            finite_output(v, i.model.get_real(v)?)
        })
    }
}

/// `fmi2GetInteger` (Integer and Enumeration variables).
pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: the caller's FMI 2.0 contract (module `# Safety`) is passed on unchanged:
    // `c` is NULL or an instance of `M`, `vr` and `value` NULL or valid for `nvr` elements.
    unsafe {
        get_values::<M, i32>(
            c,
            "fmi2GetInteger",
            Base::Integer,
            vr,
            nvr,
            value,
            |i, v| i.model.get_integer(v),
        )
    }
}

/// `fmi2GetBoolean`.
pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: the caller's FMI 2.0 contract (module `# Safety`) is passed on unchanged:
    // `c` is NULL or an instance of `M`, `vr` and `value` NULL or valid for `nvr` elements.
    unsafe {
        get_values::<M, fmi2Boolean>(
            c,
            "fmi2GetBoolean",
            Base::Boolean,
            vr,
            nvr,
            value,
            |i, v| {
                i.model
                    .get_boolean(v)
                    .map(|b| if b { fmi2True } else { fmi2False })
            },
        )
    }
}

/// `fmi2GetString`: the returned pointers stay valid until the next `fmi2GetString`,
/// `fmi2Reset` or `fmi2FreeInstance` on this instance.
pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        // SAFETY: by the caller's FMI 2.0 contract `vr` is NULL or valid for reading `nvr`
        // elements; `in_slice` refuses NULL and misalignment before reading.
        let vrs = unsafe { in_slice(vr, nvr, "vr") }?;
        // SAFETY: by the caller's FMI 2.0 contract `value` is NULL or valid for writing `nvr`
        // elements; `out_slice` refuses NULL and misalignment before writing.
        let out = unsafe { out_slice(value, nvr, "value") }?;
        let mut strings = Vec::with_capacity(vrs.len());
        for v in vrs {
            let var = inst.data.lookup(Base::String, *v)?;
            strings.push(to_cstring(&inst.model.get_string(var)?));
        }
        for (o, s) in out.iter_mut().zip(strings.iter()) {
            *o = s.as_ptr();
        }
        inst.strings = strings;
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2GetString", mask::GET, None, body) }
}

/// `fmi2SetReal`.
pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: the caller's FMI 2.0 contract (module `# Safety`) is passed on unchanged:
    // `c` is NULL or an instance of `M`, `vr` and `value` NULL or valid for `nvr` elements.
    unsafe {
        set_values::<M, f64>(
            c,
            "fmi2SetReal",
            mask::SET_REAL,
            Base::Real,
            vr,
            nvr,
            value,
            M::set_real,
        )
    }
}

/// `fmi2SetInteger`.
pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: the caller's FMI 2.0 contract (module `# Safety`) is passed on unchanged:
    // `c` is NULL or an instance of `M`, `vr` and `value` NULL or valid for `nvr` elements.
    unsafe {
        set_values::<M, i32>(
            c,
            "fmi2SetInteger",
            mask::SET_DISCRETE,
            Base::Integer,
            vr,
            nvr,
            value,
            M::set_integer,
        )
    }
}

/// `fmi2SetBoolean` (any non-zero value is true).
pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: the caller's FMI 2.0 contract (module `# Safety`) is passed on unchanged:
    // `c` is NULL or an instance of `M`, `vr` and `value` NULL or valid for `nvr` elements.
    unsafe {
        set_values::<M, fmi2Boolean>(
            c,
            "fmi2SetBoolean",
            mask::SET_DISCRETE,
            Base::Boolean,
            vr,
            nvr,
            value,
            |m, var, x| m.set_boolean(var, x != fmi2False),
        )
    }
}

/// `fmi2SetString` (a NULL string is an error; invalid UTF-8 is decoded lossily).
pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: by the caller's FMI 2.0 contract `value` is NULL or valid for reading `nvr` elements;
    // `in_slice` refuses NULL and misalignment before reading.
    if let Ok(vals) = unsafe { in_slice(value, nvr, "value") } {
        if let Some(i) = vals.iter().position(|p| p.is_null()) {
            let body = |_: &mut Instance<M>| -> ModelResult {
                Err(ModelError::error(format!("value[{i}] is NULL")))
            };
            // SAFETY: `c` is NULL or an instance of `M` by the caller's contract (module
            // `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
            return unsafe { guarded::<M>(c, "fmi2SetString", mask::SET_DISCRETE, None, body) };
        }
    }
    let set = |m: &mut M, var: Var, p: fmi2String| {
        // SAFETY: checked non-NULL above; the master guarantees NUL termination.
        let s = unsafe { CStr::from_ptr(p) }.to_string_lossy();
        m.set_string(var, &s)
    };
    // SAFETY: the caller's FMI 2.0 contract (module `# Safety`) is passed on unchanged:
    // `c` is NULL or an instance of `M`, `vr` and `value` NULL or valid for `nvr` elements.
    unsafe {
        set_values::<M, fmi2String>(
            c,
            "fmi2SetString",
            mask::SET_DISCRETE,
            Base::String,
            vr,
            nvr,
            value,
            set,
        )
    }
}

// ---------------------------------------------------------------------------------------------
// FMU state

fn check_state_caps<M: Model>(inst: &Instance<M>, serialize: bool) -> Result<(), ModelError> {
    let caps = &inst.data.table.capabilities;
    if !caps.can_get_and_set_fmu_state {
        return Err(ModelError::error(
            "not supported (canGetAndSetFMUstate = false)",
        ));
    }
    if serialize && !caps.can_serialize_fmu_state {
        return Err(ModelError::error(
            "not supported (canSerializeFMUstate = false)",
        ));
    }
    Ok(())
}

/// The state behind `s` if it is one this instance allocated and nobody freed: decided by the
/// instance's registry before the memory is touched, so a freed, foreign or made-up handle
/// is refused without being read; the tag is checked as well.
///
/// # Safety
/// The result must not outlive the FMI call nor alias another reference to the same state.
unsafe fn snapshot_ref<'a, M: Model>(
    inst: &Instance<M>,
    s: fmi2FMUstate,
) -> Result<&'a mut Snapshot<M>, ModelError> {
    if s.is_null() {
        return Err(ModelError::error("FMUstate is NULL"));
    }
    let p = s as *mut Snapshot<M>;
    // SAFETY: `||` reads the tag only of a pointer in the registry: a live `Snapshot<M>`
    // this instance allocated (`store_snapshot`) and nobody freed.
    if !inst.states.contains(&(p as usize)) || unsafe { (*p).tag } != Tag::snapshot::<M>() {
        return Err(ModelError::error(
            "FMUstate is not a state of this instance (or already freed)",
        ));
    }
    // SAFETY: a live state of this instance (checked above); the `'a` borrow ends within the
    // FMI call that made it, during which the master makes no other call on the instance.
    Ok(unsafe { &mut *p })
}

/// Frees a state taken out of the registry.
///
/// # Safety
/// `p` is a live state of `M` from `store_snapshot`, already removed from the registry.
unsafe fn drop_snapshot<M: Model>(p: *mut Snapshot<M>) {
    // SAFETY: by this function's contract `p` is a live state from `Box::into_raw` in
    // `store_snapshot`, already taken out of the registry, so it is freed once.
    unsafe {
        Tag::clear(std::ptr::addr_of_mut!((*p).tag));
        drop(Box::from_raw(p));
    }
}

/// Stores `snap` in `*slot`: overwrites the state `*slot` points to, or allocates a new one
/// (registered with the instance).
///
/// # Safety
/// As for [`snapshot_ref`]: `*slot` is NULL or checked against the registry before use.
unsafe fn store_snapshot<M: Model>(
    inst: &mut Instance<M>,
    slot: &mut fmi2FMUstate,
    snap: Snapshot<M>,
) -> Result<(), ModelError> {
    if slot.is_null() {
        let p = Box::into_raw(Box::new(snap));
        inst.states.insert(p as usize);
        *slot = p as fmi2FMUstate;
    } else {
        // SAFETY: `snapshot_ref` dereferences `*slot` only after finding it in this instance's
        // registry of live states.
        *unsafe { snapshot_ref::<M>(inst, *slot) }? = snap;
    }
    Ok(())
}

/// `fmi2GetFMUstate`: a boxed clone of the model plus the layer's time and state. If
/// `*FMUstate` is not NULL it must be an earlier state of this FMU, which is overwritten.
pub unsafe fn get_fmu_state<M: Model>(
    c: fmi2Component,
    fmu_state: *mut fmi2FMUstate,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        check_state_caps(inst, false)?;
        // SAFETY: by the caller's FMI 2.0 contract `fmu_state` is NULL or points to a writable
        // value; `out_ref` refuses NULL and misalignment.
        let slot = unsafe { out_ref(fmu_state, "FMUstate") }?;
        let snap = Snapshot {
            tag: Tag::snapshot::<M>(),
            ls: inst.ls,
            fmu_type: inst.fmu_type(),
            model: inst.model.clone(),
        };
        // SAFETY: `store_snapshot` dereferences a non-NULL `*slot` only through `snapshot_ref`'s
        // registry check.
        unsafe { store_snapshot(inst, slot, snap) }?;
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2GetFMUstate", mask::FMU_STATE, None, body) }
}

/// `fmi2SetFMUstate`.
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, fmu_state: fmi2FMUstate) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        check_state_caps(inst, false)?;
        // SAFETY: `snapshot_ref` dereferences `fmu_state` only after finding it in this instance's
        // registry of live states.
        let snap = unsafe { snapshot_ref::<M>(inst, fmu_state) }?;
        if snap.fmu_type != inst.fmu_type() {
            return Err(ModelError::error(
                "FMUstate was taken from an instance of the other FMU type",
            ));
        }
        inst.model = snap.model.clone();
        inst.ls = snap.ls;
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2SetFMUstate", mask::FMU_STATE, None, body) }
}

/// `fmi2FreeFMUstate`: frees `*FMUstate` and sets it to NULL (NULL is ignored).
pub unsafe fn free_fmu_state<M: Model>(
    c: fmi2Component,
    fmu_state: *mut fmi2FMUstate,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        // SAFETY: `||` reads `*fmu_state` only when `fmu_state` is non-NULL; the master passes
        // a valid `fmi2FMUstate*` (FMI 2.0 fmi2FreeFMUstate).
        if fmu_state.is_null() || unsafe { (*fmu_state).is_null() } {
            return Ok(Status::Ok);
        }
        // SAFETY: `fmu_state` is non-NULL and valid (above); `snapshot_ref` dereferences
        // `*fmu_state` only after finding it in this instance's registry of live states.
        let p = unsafe { snapshot_ref::<M>(inst, *fmu_state) }? as *mut Snapshot<M>;
        inst.states.remove(&(p as usize));
        // SAFETY: `p` is a live state of this instance (`snapshot_ref`), just removed from
        // the registry, so it is freed once.
        unsafe { drop_snapshot(p) };
        // SAFETY: `fmu_state` is non-NULL and valid for writing (above).
        unsafe { *fmu_state = std::ptr::null_mut() };
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2FreeFMUstate", mask::FMU_STATE, None, body) }
}

const SER_MAGIC: &[u8; 8] = b"AUVFMI2S";
const SER_VERSION: u32 = 1;

fn fmu_type_byte(t: FmuType) -> u8 {
    match t {
        FmuType::ModelExchange => 0,
        FmuType::CoSimulation => 1,
    }
}

fn opt(w: &mut Writer, v: Option<f64>) {
    w.bool(v.is_some()).f64(v.unwrap_or(0.0));
}

/// The serialised form: magic, format version, GUID hash, FMU type, layer state, model bytes
/// (length-prefixed), FNV-1a checksum of everything before it. All little-endian.
fn serialize_snapshot<M: Model>(guid_hash: u64, snap: &Snapshot<M>) -> Vec<u8> {
    let mut w = Writer::new();
    w.buf.extend_from_slice(SER_MAGIC);
    w.u32(SER_VERSION)
        .u64(guid_hash)
        .u8(fmu_type_byte(snap.fmu_type))
        .u8(snap.ls.state as u8);
    w.f64(snap.ls.time)
        .f64(snap.ls.start_time)
        .f64(snap.ls.last_successful_time);
    opt(&mut w, snap.ls.stop_time);
    opt(&mut w, snap.ls.tolerance);
    opt(&mut w, snap.ls.first_step);
    w.bytes(&snap.model.serialize());
    let sum = fnv1a(&w.buf);
    w.u64(sum);
    w.finish()
}

fn deserialize_snapshot<M: Model>(
    inst: &Instance<M>,
    bytes: &[u8],
) -> Result<Snapshot<M>, ModelError> {
    let corrupt = |what: &str| ModelError::error(format!("serialized FMU state rejected: {what}"));
    if bytes.len() < SER_MAGIC.len() + 4 + 8 || &bytes[..8] != SER_MAGIC {
        return Err(corrupt(
            "not an auv-fmu FMI 2.0 state (bad magic or too short)",
        ));
    }
    let (body, sum) = bytes.split_at(bytes.len().saturating_sub(8));
    let mut r = Reader::new(&bytes[8..]);
    let version = r.u32()?;
    if version != SER_VERSION {
        return Err(corrupt(&format!(
            "format version {version}, this binary reads {SER_VERSION}"
        )));
    }
    if r.u64()? != inst.data.guid_hash {
        return Err(corrupt(
            "it was saved by a different FMU (GUID hash differs)",
        ));
    }
    if sum.len() != 8 || u64::from_le_bytes(sum.try_into().unwrap_or([0; 8])) != fnv1a(body) {
        return Err(corrupt("checksum mismatch (truncated or modified)"));
    }
    let ty = match r.u8()? {
        0 => FmuType::ModelExchange,
        1 => FmuType::CoSimulation,
        b => return Err(corrupt(&format!("FMU type byte {b}"))),
    };
    if ty != inst.fmu_type() {
        return Err(corrupt("it was saved by an instance of the other FMU type"));
    }
    let state = State::from_u8(r.u8()?).ok_or_else(|| corrupt("invalid state"))?;
    if state == State::Fatal {
        return Err(corrupt("a Fatal state cannot be restored"));
    }
    let time = r.f64()?;
    let start_time = r.f64()?;
    let last_successful_time = r.f64()?;
    let ropt = |r: &mut Reader| -> Result<Option<f64>, ModelError> {
        let defined = r.bool()?;
        let v = r.f64()?;
        Ok(defined.then_some(v))
    };
    let stop_time = ropt(&mut r)?;
    let tolerance = ropt(&mut r)?;
    let first_step = ropt(&mut r)?;
    let model_bytes = r.bytes()?;
    if r.remaining() != 8 {
        return Err(corrupt("length fields inconsistent"));
    }
    let ls = LayerState {
        state,
        time,
        start_time,
        stop_time,
        tolerance,
        last_successful_time,
        first_step,
    };
    restore::check_header(&ls, ty).map_err(|e| corrupt(&e))?;
    let mut model = inst.model.clone();
    model
        .deserialize(model_bytes)
        .map_err(|e| corrupt(e.message()))?;
    restore::check_model(inst.data, state, &mut model).map_err(|e| corrupt(&e))?;
    Ok(Snapshot {
        tag: Tag::snapshot::<M>(),
        ls,
        fmu_type: ty,
        model,
    })
}

/// `fmi2SerializedFMUstateSize`.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    fmu_state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        check_state_caps(inst, true)?;
        // SAFETY: `snapshot_ref` dereferences `fmu_state` only after finding it in this instance's
        // registry of live states.
        let snap = unsafe { snapshot_ref::<M>(inst, fmu_state) }?;
        // SAFETY: by the caller's FMI 2.0 contract `size` is NULL or points to a writable value;
        // `out_ref` refuses NULL and misalignment.
        let out = unsafe { out_ref(size, "size") }?;
        *out = serialize_snapshot(inst.data.guid_hash, snap).len();
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2SerializedFMUstateSize", mask::FMU_STATE, None, body) }
}

/// `fmi2SerializeFMUstate`: `size` must be at least `fmi2SerializedFMUstateSize`.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    fmu_state: fmi2FMUstate,
    serialized_state: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        check_state_caps(inst, true)?;
        // SAFETY: `snapshot_ref` dereferences `fmu_state` only after finding it in this instance's
        // registry of live states.
        let snap = unsafe { snapshot_ref::<M>(inst, fmu_state) }?;
        let bytes = serialize_snapshot(inst.data.guid_hash, snap);
        if size < bytes.len() {
            return Err(ModelError::error(format!(
                "buffer of {size} bytes is too small, {} needed",
                bytes.len()
            )));
        }
        // SAFETY: by the caller's FMI 2.0 contract `serialized_state` is NULL or valid for
        // writing `size` bytes, and `size >= bytes.len()` was checked above; `out_slice`
        // refuses NULL and misalignment.
        let out =
            unsafe { out_slice(serialized_state as *mut u8, bytes.len(), "serializedState") }?;
        out.copy_from_slice(&bytes);
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2SerializeFMUstate", mask::FMU_STATE, None, body) }
}

/// `fmi2DeSerializeFMUstate`: corrupt, truncated or foreign bytes are an fmi2Error and change
/// nothing (neither the instance nor `*FMUstate`).
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    serialized_state: *const fmi2Byte,
    size: usize,
    fmu_state: *mut fmi2FMUstate,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        check_state_caps(inst, true)?;
        // SAFETY: by the caller's FMI 2.0 contract `serialized_state as *const u8` is NULL or valid
        // for reading `size` elements; `in_slice` refuses NULL and misalignment before reading.
        let bytes = unsafe { in_slice(serialized_state as *const u8, size, "serializedState") }?;
        // SAFETY: by the caller's FMI 2.0 contract `fmu_state` is NULL or points to a writable
        // value; `out_ref` refuses NULL and misalignment.
        let slot = unsafe { out_ref(fmu_state, "FMUstate") }?;
        if !slot.is_null() {
            // SAFETY: `snapshot_ref` dereferences `*slot` only after finding it in this instance's
            // registry of live states.
            unsafe { snapshot_ref::<M>(inst, *slot) }?;
        }
        let snap = deserialize_snapshot(inst, bytes)?;
        // SAFETY: `store_snapshot` dereferences a non-NULL `*slot` only through `snapshot_ref`'s
        // registry check.
        unsafe { store_snapshot(inst, slot, snap) }?;
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2DeSerializeFMUstate", mask::FMU_STATE, None, body) }
}

/// `fmi2GetDirectionalDerivative` (Real value references only; requires
/// `providesDirectionalDerivative`).
pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    v_unknown_ref: *const fmi2ValueReference,
    n_unknown: usize,
    v_known_ref: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        if !inst.data.table.capabilities.provides_directional_derivative {
            return Err(ModelError::error(
                "not supported (providesDirectionalDerivative = false)",
            ));
        }
        // SAFETY: by the caller's FMI 2.0 contract `v_unknown_ref` is NULL or valid for reading
        // `n_unknown` elements; `in_slice` refuses NULL and misalignment before reading.
        let u = unsafe { in_slice(v_unknown_ref, n_unknown, "vUnknown_ref") }?;
        // SAFETY: by the caller's FMI 2.0 contract `v_known_ref` is NULL or valid for reading
        // `n_known` elements; `in_slice` refuses NULL and misalignment before reading.
        let k = unsafe { in_slice(v_known_ref, n_known, "vKnown_ref") }?;
        // SAFETY: by the caller's FMI 2.0 contract `dv_known` is NULL or valid for reading
        // `n_known` elements; `in_slice` refuses NULL and misalignment before reading.
        let dk = unsafe { in_slice(dv_known, n_known, "dvKnown") }?;
        // SAFETY: by the caller's FMI 2.0 contract `dv_unknown` is NULL or valid for writing
        // `n_unknown` elements; `out_slice` refuses NULL and misalignment before writing.
        let du = unsafe { out_slice(dv_unknown, n_unknown, "dvUnknown") }?;
        let uv = u
            .iter()
            .map(|v| inst.data.lookup(Base::Real, *v))
            .collect::<Result<Vec<_>, _>>()?;
        let kv = k
            .iter()
            .map(|v| inst.data.lookup(Base::Real, *v))
            .collect::<Result<Vec<_>, _>>()?;
        inst.model.directional_derivative(&uv, &kv, dk, du)?;
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2GetDirectionalDerivative",
            mask::DIRECTIONAL_DERIVATIVE,
            None,
            body,
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Model Exchange

const ME: Option<FmuType> = Some(FmuType::ModelExchange);
const CS: Option<FmuType> = Some(FmuType::CoSimulation);

/// `fmi2EnterEventMode`.
pub unsafe fn enter_event_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        let s = inst.model.enter_event_mode(&Logger::new(&inst.sink))?;
        inst.ls.state = State::EventMode;
        Ok(s)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2EnterEventMode", mask::ENTER_EVENT_MODE, ME, body) }
}

/// `fmi2NewDiscreteStates`.
pub unsafe fn new_discrete_states<M: Model>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        // SAFETY: by the caller's FMI 2.0 contract `event_info` is NULL or points to a writable
        // value; `out_ref` refuses NULL and misalignment.
        let out = unsafe { out_ref(event_info, "eventInfo") }?;
        let e = inst
            .model
            .update_discrete_states(&Logger::new(&inst.sink))?;
        let b = |x: bool| if x { fmi2True } else { fmi2False };
        *out = fmi2EventInfo {
            newDiscreteStatesNeeded: b(e.new_discrete_states_needed),
            terminateSimulation: b(e.terminate_simulation),
            nominalsOfContinuousStatesChanged: b(e.nominals_of_continuous_states_changed),
            valuesOfContinuousStatesChanged: b(e.values_of_continuous_states_changed),
            nextEventTimeDefined: b(e.next_event_time.is_some()),
            nextEventTime: e.next_event_time.unwrap_or(0.0),
        };
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2NewDiscreteStates",
            mask::NEW_DISCRETE_STATES,
            ME,
            body,
        )
    }
}

/// `fmi2EnterContinuousTimeMode`.
pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        inst.ls.state = State::ContinuousTimeMode;
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2EnterContinuousTimeMode",
            mask::ENTER_CONTINUOUS_TIME_MODE,
            ME,
            body,
        )
    }
}

/// `fmi2CompletedIntegratorStep`.
pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi2Component,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        // SAFETY: by the caller's FMI 2.0 contract `enter_event_mode` is NULL or points to a
        // writable value; `out_ref` refuses NULL and misalignment.
        let ev = unsafe { out_ref(enter_event_mode, "enterEventMode") }?;
        // SAFETY: by the caller's FMI 2.0 contract `terminate_simulation` is NULL or points to a
        // writable value; `out_ref` refuses NULL and misalignment.
        let term = unsafe { out_ref(terminate_simulation, "terminateSimulation") }?;
        let (e, t) = inst
            .model
            .completed_integrator_step(&Logger::new(&inst.sink))?;
        *ev = fmi2Boolean::from(e);
        *term = fmi2Boolean::from(t);
        inst.ls.last_successful_time = inst.ls.time;
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2CompletedIntegratorStep",
            mask::COMPLETED_INTEGRATOR_STEP,
            ME,
            body,
        )
    }
}

/// `fmi2SetTime`.
pub unsafe fn set_time<M: Model>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        check_finite(time, "time")?;
        inst.model.set_time(time);
        inst.ls.time = time;
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2SetTime", mask::SET_TIME, ME, body) }
}

fn check_n(n: usize, expected: usize, what: &str) -> Result<(), ModelError> {
    if n != expected {
        return Err(ModelError::error(format!(
            "{what} = {n}, but the model has {expected}"
        )));
    }
    Ok(())
}

/// `fmi2SetContinuousStates` (`nx` must equal the number of states).
pub unsafe fn set_continuous_states<M: Model>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        check_n(nx, inst.model.n_states(), "nx")?;
        // SAFETY: by the caller's FMI 2.0 contract `x` is NULL or valid for reading `nx` elements;
        // `in_slice` refuses NULL and misalignment before reading.
        let x = unsafe { in_slice(x, nx, "x") }?;
        inst.model.set_states(x)?;
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2SetContinuousStates",
            mask::SET_CONTINUOUS_STATES,
            ME,
            body,
        )
    }
}

/// `fmi2GetDerivatives`.
pub unsafe fn get_derivatives<M: Model>(
    c: fmi2Component,
    derivatives: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        check_n(nx, inst.model.n_states(), "nx")?;
        // SAFETY: by the caller's FMI 2.0 contract `derivatives` is NULL or valid for writing `nx`
        // elements; `out_slice` refuses NULL and misalignment before writing.
        let dx = unsafe { out_slice(derivatives, nx, "derivatives") }?;
        inst.model.derivatives(dx)?;
        if let Some(i) = dx.iter().position(|d| !d.is_finite()) {
            return Err(ModelError::error(format!(
                "derivative {i} evaluates to {}: the state is outside the model's range",
                dx[i]
            )));
        }
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2GetDerivatives", mask::GET_DERIVATIVES, ME, body) }
}

/// `fmi2GetEventIndicators`.
pub unsafe fn get_event_indicators<M: Model>(
    c: fmi2Component,
    event_indicators: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        check_n(ni, inst.model.n_event_indicators(), "ni")?;
        // SAFETY: by the caller's FMI 2.0 contract `event_indicators` is NULL or valid for writing
        // `ni` elements; `out_slice` refuses NULL and misalignment before writing.
        let z = unsafe { out_slice(event_indicators, ni, "eventIndicators") }?;
        inst.model.event_indicators(z)?;
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2GetEventIndicators",
            mask::GET_EVENT_INDICATORS,
            ME,
            body,
        )
    }
}

/// `fmi2GetContinuousStates`.
pub unsafe fn get_continuous_states<M: Model>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        check_n(nx, inst.model.n_states(), "nx")?;
        // SAFETY: by the caller's FMI 2.0 contract `x` is NULL or valid for writing `nx` elements;
        // `out_slice` refuses NULL and misalignment before writing.
        let x = unsafe { out_slice(x, nx, "x") }?;
        inst.model.get_states(x);
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2GetContinuousStates",
            mask::GET_CONTINUOUS_STATES,
            ME,
            body,
        )
    }
}

/// `fmi2GetNominalsOfContinuousStates`.
pub unsafe fn get_nominals_of_continuous_states<M: Model>(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        check_n(nx, inst.model.n_states(), "nx")?;
        // SAFETY: by the caller's FMI 2.0 contract `x_nominal` is NULL or valid for writing `nx`
        // elements; `out_slice` refuses NULL and misalignment before writing.
        let x = unsafe { out_slice(x_nominal, nx, "x_nominal") }?;
        inst.model.nominals(x);
        Ok(Status::Ok)
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2GetNominalsOfContinuousStates",
            mask::GET_NOMINALS,
            ME,
            body,
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Co-Simulation

/// `fmi2SetRealInputDerivatives`: not supported (canInterpolateInputs = false); `nvr = 0`
/// is accepted as a no-op.
pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    let body = |_: &mut Instance<M>| -> ModelResult {
        if nvr == 0 {
            return Ok(Status::Ok);
        }
        Err(ModelError::error(
            "not supported (canInterpolateInputs = false)",
        ))
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2SetRealInputDerivatives",
            mask::SET_REAL_INPUT_DERIVATIVES,
            CS,
            body,
        )
    }
}

/// `fmi2GetRealOutputDerivatives`: not supported (maxOutputDerivativeOrder = 0); `nvr = 0`
/// is accepted as a no-op.
pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    let body = |_: &mut Instance<M>| -> ModelResult {
        if nvr == 0 {
            return Ok(Status::Ok);
        }
        Err(ModelError::error(
            "not supported (maxOutputDerivativeOrder = 0)",
        ))
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe {
        guarded::<M>(
            c,
            "fmi2GetRealOutputDerivatives",
            mask::GET_REAL_OUTPUT_DERIVATIVES,
            CS,
            body,
        )
    }
}

/// Relative tolerance of the communication-point check.
pub const TIME_REL_TOL: f64 = 1e-9;

fn close(a: f64, b: f64) -> bool {
    // The larger magnitude by one comparison, not `f64::max`, whose NaN handling cost five
    // instructions a step: with a NaN, `a - b` is NaN and the answer false either way.
    let (ma, mb) = (a.abs(), b.abs());
    let larger = if ma > mb { ma } else { mb };
    (a - b).abs() <= TIME_REL_TOL * larger.max(1.0)
}

#[cold]
#[inline(never)]
fn bad_step_size(h: f64) -> ModelError {
    ModelError::error(format!(
        "communicationStepSize = {h} must be finite and > 0"
    ))
}

/// `fmi2DoStep`: checks the communication point against the FMU's time (relative tolerance
/// [`TIME_REL_TOL`] of max(1, |t|)), `h > 0` finite, the stop time, and a constant step if
/// the table says `canHandleVariableCommunicationStepSize = false`; then calls
/// [`Model::do_step`]. On success the time becomes `t + h` (snapped to the stop time when
/// within tolerance).
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        let t = current_communication_point;
        let h = communication_step_size;
        check_finite(t, "currentCommunicationPoint")?;
        // Finite and > 0 as two comparisons (NaN fails both): `is_finite` compiles to a
        // dozen integer instructions on the bits.
        if !(h > 0.0 && h <= f64::MAX) {
            return Err(bad_step_size(h));
        }
        if !close(t, inst.ls.time) {
            return Err(ModelError::error(format!(
                "currentCommunicationPoint = {t} does not match the FMU's time {}",
                inst.ls.time
            )));
        }
        let mut end = t + h;
        if let Some(stop) = inst.ls.stop_time {
            if end > stop && !close(end, stop) {
                return Err(ModelError::error(format!(
                    "step to {end} passes the stop time {stop}"
                )));
            }
            if close(end, stop) {
                end = stop;
            }
        }
        if !inst
            .data
            .table
            .capabilities
            .can_handle_variable_communication_step_size
        {
            match inst.ls.first_step {
                Some(h0) if !close(h, h0) => {
                    return Err(ModelError::error(format!(
                        "communicationStepSize = {h} differs from the first step {h0} \
                         (canHandleVariableCommunicationStepSize = false)"
                    )))
                }
                Some(_) => {}
                None => inst.ls.first_step = Some(h),
            }
        }
        match inst
            .model
            .do_step(inst.ls.time, end - inst.ls.time, &Logger::new(&inst.sink))
        {
            Ok(s) => {
                inst.ls.time = end;
                inst.ls.last_successful_time = end;
                Ok(s)
            }
            Err(ModelError::Discard(m)) => {
                inst.ls.state = State::StepFailed;
                inst.ls.last_successful_time = inst.ls.time;
                Err(ModelError::Discard(m))
            }
            Err(e) => Err(e),
        }
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2DoStep", mask::DO_STEP, CS, body) }
}

/// `fmi2CancelStep`: steps are never asynchronous, so this is always an illegal call.
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    let body = |_: &mut Instance<M>| -> ModelResult { Ok(Status::Ok) };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2CancelStep", mask::CANCEL_STEP, CS, body) }
}

fn kind_name(s: fmi2StatusKind) -> String {
    match s {
        fmi2DoStepStatus => "fmi2DoStepStatus".into(),
        fmi2PendingStatus => "fmi2PendingStatus".into(),
        fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime".into(),
        fmi2Terminated => "fmi2Terminated".into(),
        other => format!("invalid fmi2StatusKind {other}"),
    }
}

/// `fmi2GetStatus`: only `fmi2DoStepStatus` after an asynchronous step is defined, which
/// never happens here, so every kind is fmi2Discard.
pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    let body = |_: &mut Instance<M>| -> ModelResult {
        // SAFETY: by the caller's FMI 2.0 contract `value` is NULL or points to a writable value;
        // `out_ref` refuses NULL and misalignment.
        unsafe { out_ref(value, "value") }?;
        Err(ModelError::discard(format!(
            "{} is not available (no asynchronous steps)",
            kind_name(s)
        )))
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2GetStatus", mask::GET_STATUS, CS, body) }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is supported.
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        // SAFETY: by the caller's FMI 2.0 contract `value` is NULL or points to a writable value;
        // `out_ref` refuses NULL and misalignment.
        let out = unsafe { out_ref(value, "value") }?;
        if s == fmi2LastSuccessfulTime {
            *out = inst.ls.last_successful_time;
            Ok(Status::Ok)
        } else {
            Err(ModelError::discard(format!(
                "{} is not a Real status",
                kind_name(s)
            )))
        }
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2GetRealStatus", mask::GET_STATUS, CS, body) }
}

/// `fmi2GetIntegerStatus`: no Integer status kinds exist.
pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let body = |_: &mut Instance<M>| -> ModelResult {
        // SAFETY: by the caller's FMI 2.0 contract `value` is NULL or points to a writable value;
        // `out_ref` refuses NULL and misalignment.
        unsafe { out_ref(value, "value") }?;
        Err(ModelError::discard(format!(
            "{} is not an Integer status",
            kind_name(s)
        )))
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2GetIntegerStatus", mask::GET_STATUS, CS, body) }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` is supported (true after a failed step, i.e. in
/// StepFailed or Terminated).
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| -> ModelResult {
        // SAFETY: by the caller's FMI 2.0 contract `value` is NULL or points to a writable value;
        // `out_ref` refuses NULL and misalignment.
        let out = unsafe { out_ref(value, "value") }?;
        if s == fmi2Terminated {
            *out = fmi2Boolean::from(matches!(
                inst.ls.state,
                State::StepFailed | State::Terminated
            ));
            Ok(Status::Ok)
        } else {
            Err(ModelError::discard(format!(
                "{} is not a Boolean status",
                kind_name(s)
            )))
        }
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2GetBooleanStatus", mask::GET_STATUS, CS, body) }
}

/// `fmi2GetStringStatus`: `fmi2PendingStatus` would be the only one; never available.
pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    let body = |_: &mut Instance<M>| -> ModelResult {
        // SAFETY: by the caller's FMI 2.0 contract `value` is NULL or points to a writable value;
        // `out_ref` refuses NULL and misalignment.
        unsafe { out_ref(value, "value") }?;
        Err(ModelError::discard(format!(
            "{} is not available (no asynchronous steps)",
            kind_name(s)
        )))
    };
    // SAFETY: `c` is NULL or an instance of `M` from `instantiate` by the master's contract
    // (module `# Safety`); `guarded` checks NULL, tag and call sequence before `body` runs.
    unsafe { guarded::<M>(c, "fmi2GetStringStatus", mask::GET_STATUS, CS, body) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_is_the_f64_max_form_for_every_kind_of_value() {
        let reference =
            |a: f64, b: f64| (a - b).abs() <= TIME_REL_TOL * a.abs().max(b.abs()).max(1.0);
        let values = [
            0.0,
            -0.0,
            1e-300,
            0.5,
            1.0,
            -1.0,
            0.01,
            0.01 + 1e-12,
            0.3,
            0.1 + 0.2,
            1e9,
            1e9 + 0.5,
            1e9 + 1.0,
            1.0 + 1e-9,
            1.0 + 2e-9,
            -7.25,
            f64::MAX,
            -f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &a in &values {
            for &b in &values {
                assert_eq!(close(a, b), reference(a, b), "close({a}, {b})");
            }
        }
    }
}
