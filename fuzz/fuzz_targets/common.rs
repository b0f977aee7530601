#![allow(dead_code)]
//! Shared by the fuzz targets: both FMUs behind one interface of exported `fmi2*` functions,
//! a recording logger, and the checks every call must pass.

use std::ffi::{c_char, CString};

use fmi2::types::*;
use fmi2_testlog::Recorder;

/// The exported functions of one FMU crate (called in-process, as a master would via dlsym).
pub struct Api {
    pub guid: CString,
    pub instantiate: unsafe extern "C" fn(fmi2String, fmi2Type, fmi2String, fmi2String,
        *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> fmi2Component,
    pub free_instance: unsafe extern "C" fn(fmi2Component),
    pub setup: unsafe extern "C" fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status,
    pub enter_init: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub exit_init: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub reset: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub do_step: unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status,
    pub get_real: unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut f64) -> fmi2Status,
    pub set_real: unsafe extern "C" fn(fmi2Component, *const u32, usize, *const f64) -> fmi2Status,
    pub get_integer: unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut i32) -> fmi2Status,
    pub set_integer: unsafe extern "C" fn(fmi2Component, *const u32, usize, *const i32) -> fmi2Status,
    pub get_boolean: unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut i32) -> fmi2Status,
    pub set_boolean: unsafe extern "C" fn(fmi2Component, *const u32, usize, *const i32) -> fmi2Status,
    pub get_string: unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut fmi2String) -> fmi2Status,
    pub set_string: unsafe extern "C" fn(fmi2Component, *const u32, usize, *const fmi2String) -> fmi2Status,
    pub get_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub set_state: unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status,
    pub free_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub state_size: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status,
    pub serialize: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status,
    pub deserialize: unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status,
    pub get_derivatives: unsafe extern "C" fn(fmi2Component, *mut f64, usize) -> fmi2Status,
    pub enter_ct: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub n_states: usize,
    /// Real output value references.
    pub outputs: Vec<u32>,
    /// Highest value reference in use (any type).
    pub max_vr: u32,
}

macro_rules! api {
    ($krate:ident, $table:expr) => {{
        use $krate as k;
        let table = $table;
        let guid = model_description::guid(table);
        Api {
            guid: CString::new(guid).unwrap(),
            instantiate: k::fmi2Instantiate,
            free_instance: k::fmi2FreeInstance,
            setup: k::fmi2SetupExperiment,
            enter_init: k::fmi2EnterInitializationMode,
            exit_init: k::fmi2ExitInitializationMode,
            reset: k::fmi2Reset,
            do_step: k::fmi2DoStep,
            get_real: k::fmi2GetReal,
            set_real: k::fmi2SetReal,
            get_integer: k::fmi2GetInteger,
            set_integer: k::fmi2SetInteger,
            get_boolean: k::fmi2GetBoolean,
            set_boolean: k::fmi2SetBoolean,
            get_string: k::fmi2GetString,
            set_string: k::fmi2SetString,
            get_state: k::fmi2GetFMUstate,
            set_state: k::fmi2SetFMUstate,
            free_state: k::fmi2FreeFMUstate,
            state_size: k::fmi2SerializedFMUstateSize,
            serialize: k::fmi2SerializeFMUstate,
            deserialize: k::fmi2DeSerializeFMUstate,
            get_derivatives: k::fmi2GetDerivatives,
            enter_ct: k::fmi2EnterContinuousTimeMode,
            n_states: table.derivatives.len(),
            outputs: table
                .variables
                .iter()
                .filter(|v| v.causality == model_description::Causality::Output
                    && matches!(v.kind, model_description::Kind::Real { .. }))
                .map(|v| v.vr)
                .collect(),
            max_vr: table.variables.iter().map(|v| v.vr).max().unwrap_or(0),
        }
    }};
}

/// The FMU of this binary: each target is built once per FMU crate (the crates export the
/// same C symbols, so two cannot be linked into one program); the `FMU` module alias is set
/// by the target file.
pub fn api() -> &'static Api {
    static A: std::sync::OnceLock<Api> = std::sync::OnceLock::new();
    A.get_or_init(|| api!(FMU_CRATE, FMU_CRATE::model_table()))
}

use super::fmu as FMU_CRATE;

pub struct Session<'a> {
    pub api: &'a Api,
    pub c: fmi2Component,
    pub rec: Box<Recorder>,
    _cb: Box<fmi2CallbackFunctions>,
    pub fmu_type: fmi2Type,
}

impl<'a> Session<'a> {
    pub fn new(api: &'a Api, fmu_type: fmi2Type) -> Session<'a> {
        let rec = Box::new(Recorder::new());
        let cb = Box::new(rec.callbacks());
        let c = unsafe {
            (api.instantiate)(c"fuzz".as_ptr(), fmu_type, api.guid.as_ptr(), c"file:///tmp/".as_ptr(),
                &*cb, fmi2False, fmi2True)
        };
        assert!(!c.is_null(), "instantiate failed: {:?}", rec.take());
        Session { api, c, rec, _cb: cb, fmu_type }
    }

    /// Initialise and take `steps` steps of 0.01 s (CS) / enter continuous-time mode (ME).
    pub fn start(&self, steps: usize) {
        unsafe {
            self.ok((self.api.setup)(self.c, 0, 0.0, 0.0, 0, 0.0), "setup");
            self.ok((self.api.enter_init)(self.c), "enterInit");
            self.ok((self.api.exit_init)(self.c), "exitInit");
            if self.fmu_type == fmi2CoSimulation {
                for k in 0..steps {
                    self.ok((self.api.do_step)(self.c, k as f64 * 0.01, 0.01, 1), "doStep");
                }
            } else {
                self.ok((self.api.enter_ct)(self.c), "enterContinuousTimeMode");
            }
        }
    }

    fn ok(&self, s: fmi2Status, what: &str) {
        assert!(s as i32 <= 1, "{what} -> {s:?}: {:?}", self.rec.take());
    }

    /// The checks of every fuzzed call: never Fatal (a panic or internal failure); a non-OK
    /// status comes with a logged message of at least that status.
    pub fn check(&self, s: fmi2Status, what: &str) {
        let msgs = self.rec.take();
        assert!((s as i32) < 4, "{what} returned {s:?} (a panic?): {msgs:?}");
        if s as i32 >= 3 {
            assert!(msgs.iter().any(|m| m.status >= s as i32), "{what} returned {s:?} without a message: {msgs:?}");
        }
    }

    /// All Real outputs: no NaN when fmi2OK (an error, e.g. in a state where getting is not
    /// allowed, must come with its message).
    pub fn outputs_finite(&self, what: &str) {
        let mut y = vec![0.0; self.api.outputs.len()];
        let s = unsafe { (self.api.get_real)(self.c, self.api.outputs.as_ptr(), y.len(), y.as_mut_ptr()) };
        self.check(s, what);
        if s == fmi2Status::fmi2OK {
            assert!(y.iter().all(|v| !v.is_nan()), "{what}: NaN output {y:?}");
        }
    }

    pub fn serialize_current(&self) -> Vec<u8> {
        unsafe {
            let mut st: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!((self.api.get_state)(self.c, &mut st), fmi2Status::fmi2OK);
            let mut n = 0usize;
            assert_eq!((self.api.state_size)(self.c, st, &mut n), fmi2Status::fmi2OK);
            let mut buf = vec![0u8; n];
            assert_eq!((self.api.serialize)(self.c, st, buf.as_mut_ptr() as *mut c_char, n), fmi2Status::fmi2OK);
            assert_eq!((self.api.free_state)(self.c, &mut st), fmi2Status::fmi2OK);
            buf
        }
    }
}

impl Drop for Session<'_> {
    fn drop(&mut self) {
        unsafe { (self.api.free_instance)(self.c) }
    }
}

/// FNV-1a 64 (the checksum the layer appends to serialised states), so the fuzzer can also
/// reach the model's own decoder with edited bodies.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

pub fn fix_checksum(blob: &mut [u8]) {
    if blob.len() >= 8 {
        let n = blob.len() - 8;
        let sum = fnv1a(&blob[..n]);
        blob[n..].copy_from_slice(&sum.to_le_bytes());
    }
}

