//! Drives the `#[no_mangle]` functions that `export_fmi2!` generated in the `trivial_fmu`
//! crate, called directly as Rust functions, with a recording C logger.

// A test master of the FMI layer: it calls the exported C functions with raw pointers, so it
// needs unsafe code (denied in every other crate by the workspace lints).
#![allow(unsafe_code)]

mod common;

use std::ptr::{null, null_mut};

use common::*;
use trivial_fmu::*;

struct Fmu {
    c: fmi2Component,
    rec: Box<Recorder>,
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
        // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
        unsafe { fmi2FreeInstance(self.c) };
    }
}

fn guid() -> String {
    model_description::guid(model_table())
}

fn instantiate_with(
    ty: fmi2Type,
    guid: &str,
    resource: Option<&str>,
    rec: &Recorder,
    logging_on: bool,
) -> fmi2Component {
    let cb = rec.callbacks();
    let name = cstr("inst");
    let guid = cstr(guid);
    let res = resource.map(cstr);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            ty,
            guid.as_ptr(),
            res.as_ref().map_or(null(), |r| r.as_ptr()),
            &cb,
            fmi2False,
            fmi2Boolean::from(logging_on),
        )
    }
}

fn new(ty: fmi2Type) -> Fmu {
    let rec = Box::new(Recorder::new());
    let c = instantiate_with(ty, &guid(), Some("file:///tmp/resources"), &rec, true);
    assert!(!c.is_null(), "{:#?}", rec.take());
    Fmu { c, rec }
}

/// A CS instance in StepComplete at t = 0.
fn cs() -> Fmu {
    let f = new(fmi2CoSimulation);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(f.c, fmi2False, 0.0, 0.0, fmi2True, 10.0),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
    assert!(problems(&f.rec.take()).is_empty());
    f
}

fn get(f: &Fmu, vr: u32) -> f64 {
    let mut v = f64::NAN;
    assert_eq!(
        // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
        // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
        unsafe { fmi2GetReal(f.c, &vr, 1, &mut v) },
        fmi2OK,
        "{:#?}",
        f.rec.take()
    );
    v
}

fn set(f: &Fmu, vr: u32, v: f64) -> fmi2Status {
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe { fmi2SetReal(f.c, &vr, 1, &v) }
}

#[test]
fn version_and_platform() {
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(
            std::ffi::CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(),
            "2.0"
        );
        assert_eq!(
            std::ffi::CStr::from_ptr(fmi2GetTypesPlatform())
                .to_str()
                .unwrap(),
            "default"
        );
    }
}

#[test]
fn cs_matches_exact_solution() {
    let f = cs();
    assert_eq!(set(&f, VR_U, 1.0), fmi2OK);
    let h = 0.01;
    for i in 0..100 {
        assert_eq!(
            // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
            // pointers NULL or to locals that outlive the call (bad values are what the layer
            // checks).
            unsafe { fmi2DoStep(f.c, f64::from(i) * h, h, fmi2True) },
            fmi2OK
        );
    }
    let x = get(&f, VR_Y);
    assert!((x - (1.0 - (-1.0f64).exp())).abs() < 1e-12, "{x}");
    assert!((get(&f, VR_DER_X) - (1.0 - x)).abs() < 1e-15);
    let mut t = 0.0;
    assert_eq!(
        // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
        // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
        unsafe { fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut t) },
        fmi2OK
    );
    assert!((t - 1.0).abs() < 1e-12);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe { assert_eq!(fmi2Terminate(f.c), fmi2OK) };
    assert!(f.rec.take().is_empty());
}

#[test]
fn illegal_call_sequence_is_logged_and_harmless() {
    let f = new(fmi2CoSimulation);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    assert_eq!(unsafe { fmi2DoStep(f.c, 0.0, 0.1, fmi2True) }, fmi2Error);
    let r = expect_one(&f.rec, fmi2Error, "");
    assert_eq!(
        r.message,
        "fmi2DoStep: illegal call sequence in state Instantiated"
    );
    assert_eq!(r.instance, "inst");
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, fmi2Error);
    assert_eq!(
        f.rec.take()[0].message,
        "fmi2ExitInitializationMode: illegal call sequence in state Instantiated"
    );
    // The instance still works.
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2DoStep(f.c, 0.0, 0.1, fmi2True), fmi2OK);
        // No asynchronous steps: CancelStep is never legal.
        assert_eq!(fmi2CancelStep(f.c), fmi2Error);
    }
    assert_eq!(
        f.rec.take()[0].message,
        "fmi2CancelStep: illegal call sequence in state StepComplete"
    );
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(fmi2Terminate(f.c), fmi2OK);
        assert_eq!(fmi2DoStep(f.c, 0.1, 0.1, fmi2True), fmi2Error);
    }
    assert_eq!(
        f.rec.take()[0].message,
        "fmi2DoStep: illegal call sequence in state Terminated"
    );
}

#[test]
fn unknown_vr_is_an_error_and_the_instance_stays_usable() {
    let f = cs();
    let vrs = [VR_U, 99];
    let mut v = [0.0; 2];
    assert_eq!(
        // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
        // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
        unsafe { fmi2GetReal(f.c, vrs.as_ptr(), 2, v.as_mut_ptr()) },
        fmi2Error
    );
    expect_one(&f.rec, fmi2Error, "fmi2GetReal: unknown value reference 99");
    // A set with one bad vr changes nothing, not even the good one before it.
    let vals = [5.0, 6.0];
    assert_eq!(
        // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
        // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
        unsafe { fmi2SetReal(f.c, vrs.as_ptr(), 2, vals.as_ptr()) },
        fmi2Error
    );
    expect_one(&f.rec, fmi2Error, "unknown value reference 99");
    assert_eq!(get(&f, VR_U), 0.0);
    // A Real vr is not an Integer/Boolean/String vr.
    let mut i = 0;
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    assert_eq!(unsafe { fmi2GetInteger(f.c, &VR_U, 1, &mut i) }, fmi2Error);
    expect_one(&f.rec, fmi2Error, "no Integer variable");
    let mut s: fmi2String = null();
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    assert_eq!(unsafe { fmi2GetString(f.c, &VR_U, 1, &mut s) }, fmi2Error);
    expect_one(&f.rec, fmi2Error, "no String variable");
    assert_eq!(set(&f, VR_U, 2.0), fmi2OK);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    assert_eq!(unsafe { fmi2DoStep(f.c, 0.0, 0.5, fmi2True) }, fmi2OK);
    assert!(get(&f, VR_Y) > 0.0);
}

#[test]
fn null_arrays() {
    let f = cs();
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(fmi2GetReal(f.c, null(), 0, null_mut()), fmi2OK);
        assert_eq!(fmi2SetReal(f.c, null(), 0, null()), fmi2OK);
        assert_eq!(fmi2GetBoolean(f.c, null(), 0, null_mut()), fmi2OK);
        assert_eq!(fmi2SetString(f.c, null(), 0, null()), fmi2OK);
        assert_eq!(fmi2SetDebugLogging(f.c, fmi2True, 0, null()), fmi2OK);
        assert_eq!(
            fmi2GetDirectionalDerivative(f.c, null(), 0, null(), 0, null(), null_mut()),
            fmi2OK
        );
    }
    assert!(f.rec.take().is_empty());
    let mut v = 0.0;
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(fmi2GetReal(f.c, null(), 1, &mut v), fmi2Error);
        expect_one(
            &f.rec,
            fmi2Error,
            "fmi2GetReal: argument vr is NULL but its length is 1",
        );
        assert_eq!(fmi2GetReal(f.c, &VR_U, 1, null_mut()), fmi2Error);
        expect_one(&f.rec, fmi2Error, "argument value is NULL");
        assert_eq!(fmi2SetReal(f.c, &VR_U, 1, null()), fmi2Error);
        expect_one(&f.rec, fmi2Error, "argument value is NULL");
        let p: fmi2String = null();
        assert_eq!(fmi2SetString(f.c, &VR_U, 1, &p), fmi2Error);
        expect_one(&f.rec, fmi2Error, "value[0] is NULL");
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, null_mut()),
            fmi2Error
        );
        expect_one(&f.rec, fmi2Error, "argument value is NULL");
        // NULL component: an error, nothing to log through.
        assert_eq!(fmi2DoStep(null_mut(), 0.0, 1.0, fmi2True), fmi2Error);
        fmi2FreeInstance(null_mut());
    }
    assert_eq!(get(&f, VR_U), 0.0);
}

#[test]
fn instantiate_rejects_bad_arguments() {
    let rec = Recorder::new();
    // Wrong GUID: NULL and a message with both GUIDs.
    let c = instantiate_with(
        fmi2CoSimulation,
        "{00000000-0000-0000-0000-000000000000}",
        None,
        &rec,
        false,
    );
    assert!(c.is_null());
    let r = rec.take();
    assert_eq!(r.len(), 1);
    assert!(
        r[0].message
            .contains("{00000000-0000-0000-0000-000000000000}"),
        "{}",
        r[0].message
    );
    assert!(r[0].message.contains(&guid()), "{}", r[0].message);
    assert!(r[0].message.starts_with("fmi2Instantiate: GUID mismatch"));
    // Invalid fmuType.
    assert!(instantiate_with(7, &guid(), None, &rec, false).is_null());
    assert!(rec.take()[0].message.contains("invalid fmuType 7"));
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        let cb = rec.callbacks();
        let g = cstr(&guid());
        // NULL functions, NULL logger: NULL, nothing logged.
        assert!(fmi2Instantiate(
            cstr("a").as_ptr(),
            fmi2CoSimulation,
            g.as_ptr(),
            null(),
            null(),
            0,
            0
        )
        .is_null());
        let mut no_logger = cb;
        no_logger.logger = None;
        assert!(fmi2Instantiate(
            cstr("a").as_ptr(),
            fmi2CoSimulation,
            g.as_ptr(),
            null(),
            &no_logger,
            0,
            0
        )
        .is_null());
        assert!(rec.take().is_empty());
        // NULL name, NULL GUID.
        assert!(fmi2Instantiate(null(), fmi2CoSimulation, g.as_ptr(), null(), &cb, 0, 0).is_null());
        assert!(rec.take()[0].message.contains("instanceName is NULL"));
        assert!(fmi2Instantiate(
            cstr("a").as_ptr(),
            fmi2CoSimulation,
            null(),
            null(),
            &cb,
            0,
            0
        )
        .is_null());
        assert!(rec.take()[0].message.contains("fmuGUID is NULL"));
    }
}

#[test]
fn any_resource_location_is_accepted() {
    let rec = Recorder::new();
    for loc in [
        None,
        Some(""),
        Some("file:///tmp/with space/resources"),
        Some("file:/tmp/x%20y/r%C3%A9s%"),
        Some("file://localhost/tmp"),
        Some("file://remote/share"),
        Some("http://example.invalid/x"),
        Some("%%%"),
        Some("file:"),
    ] {
        let c = instantiate_with(fmi2ModelExchange, &guid(), loc, &rec, true);
        assert!(!c.is_null(), "{loc:?}: {:#?}", rec.take());
        // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
        // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
        unsafe { fmi2FreeInstance(c) };
    }
    assert!(rec.take().is_empty());
}

#[test]
fn settability_follows_causality_and_state() {
    let f = new(fmi2CoSimulation);
    // Instantiated: x (initial exact) and k settable, y (output) never.
    assert_eq!(set(&f, VR_X, 0.5), fmi2OK);
    assert_eq!(set(&f, VR_K, 2.0), fmi2OK);
    assert_eq!(set(&f, VR_Y, 1.0), fmi2Error);
    expect_one(&f.rec, fmi2Error, "fmi2SetReal: variable y (vr 2, causality output, variability continuous) cannot be set in state Instantiated");
    assert_eq!(set(&f, VR_DER_X, 1.0), fmi2Error);
    f.rec.take();
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
    // StepComplete: the state x no longer, the tunable k and the input u yes.
    assert_eq!(set(&f, VR_X, 0.0), fmi2Error);
    expect_one(&f.rec, fmi2Error, "cannot be set in state StepComplete");
    assert_eq!(set(&f, VR_K, 3.0), fmi2OK);
    assert_eq!(set(&f, VR_U, 1.0), fmi2OK);
    assert_eq!(get(&f, VR_X), 0.5);
    assert_eq!(get(&f, VR_K), 3.0);
    // NaN/Inf and min violations are rejected by the model; the value is unchanged.
    assert_eq!(set(&f, VR_U, f64::NAN), fmi2Error);
    expect_one(&f.rec, fmi2Error, "not a finite number");
    assert_eq!(set(&f, VR_U, f64::INFINITY), fmi2Error);
    f.rec.take();
    assert_eq!(set(&f, VR_K, -1.0), fmi2Error);
    expect_one(&f.rec, fmi2Error, "below its minimum 0");
    assert_eq!(get(&f, VR_U), 1.0);
    assert_eq!(get(&f, VR_K), 3.0);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    assert_eq!(unsafe { fmi2DoStep(f.c, 0.0, 0.1, fmi2True) }, fmi2OK);
}

#[test]
fn do_step_checks_time() {
    let f = cs();
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(fmi2DoStep(f.c, 0.5, 0.1, fmi2True), fmi2Error);
        expect_one(
            &f.rec,
            fmi2Error,
            "currentCommunicationPoint = 0.5 does not match the FMU's time 0",
        );
        assert_eq!(fmi2DoStep(f.c, 0.0, 0.0, fmi2True), fmi2Error);
        expect_one(
            &f.rec,
            fmi2Error,
            "communicationStepSize = 0 must be finite and > 0",
        );
        assert_eq!(fmi2DoStep(f.c, 0.0, -1.0, fmi2True), fmi2Error);
        f.rec.take();
        assert_eq!(fmi2DoStep(f.c, 0.0, f64::NAN, fmi2True), fmi2Error);
        f.rec.take();
        assert_eq!(fmi2DoStep(f.c, 0.0, 11.0, fmi2True), fmi2Error);
        expect_one(&f.rec, fmi2Error, "passes the stop time 10");
        // Rounding noise in the communication point is accepted.
        let mut t = 0.0;
        for _ in 0..1000 {
            assert_eq!(fmi2DoStep(f.c, t, 0.01, fmi2True), fmi2OK);
            t += 0.01;
        }
        assert!(f.rec.take().is_empty());
        let mut last = 0.0;
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut last),
            fmi2OK
        );
        assert_eq!(last, 10.0, "snapped to the stop time");
        assert_eq!(fmi2DoStep(f.c, 10.0, 0.01, fmi2True), fmi2Error);
        expect_one(&f.rec, fmi2Error, "passes the stop time");
        let mut b = 7;
        assert_eq!(fmi2GetBooleanStatus(f.c, fmi2Terminated, &mut b), fmi2OK);
        assert_eq!(b, fmi2False);
        let mut s = fmi2OK;
        assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut s), fmi2Discard);
        expect_one(
            &f.rec,
            fmi2Discard,
            "fmi2GetStatus: fmi2DoStepStatus is not available",
        );
    }
}

#[test]
fn fmu_state_get_set_and_serialize_round_trip() {
    let f = cs();
    assert_eq!(set(&f, VR_U, 1.0), fmi2OK);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(fmi2DoStep(f.c, 0.0, 0.5, fmi2True), fmi2OK);
        let x_half = get(&f, VR_X);
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(f.c, &mut s), fmi2OK);
        assert!(!s.is_null());
        let mut size = 0usize;
        assert_eq!(fmi2SerializedFMUstateSize(f.c, s, &mut size), fmi2OK);
        let mut buf = vec![0 as fmi2Byte; size];
        assert_eq!(
            fmi2SerializeFMUstate(f.c, s, buf.as_mut_ptr(), size - 1),
            fmi2Error
        );
        expect_one(&f.rec, fmi2Error, "too small");
        assert_eq!(
            fmi2SerializeFMUstate(f.c, s, buf.as_mut_ptr(), size),
            fmi2OK
        );
        assert_eq!(fmi2FreeFMUstate(f.c, &mut s), fmi2OK);
        assert!(s.is_null());

        // Go on, then come back through the bytes.
        assert_eq!(fmi2DoStep(f.c, 0.5, 0.5, fmi2True), fmi2OK);
        assert_ne!(get(&f, VR_X), x_half);
        let mut s2: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(f.c, buf.as_ptr(), size, &mut s2),
            fmi2OK
        );
        assert_eq!(fmi2SetFMUstate(f.c, s2), fmi2OK);
        assert_eq!(get(&f, VR_X), x_half);
        // The layer's time came back too: the next step starts at 0.5 again.
        assert_eq!(fmi2DoStep(f.c, 1.0, 0.5, fmi2True), fmi2Error);
        f.rec.take();
        assert_eq!(fmi2DoStep(f.c, 0.5, 0.5, fmi2True), fmi2OK);
        // GetFMUstate into an existing state overwrites it.
        assert_eq!(fmi2GetFMUstate(f.c, &mut s2), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(f.c, &mut s2), fmi2OK);
        assert!(f.rec.take().is_empty());

        // Garbage, truncated, modified, empty: rejected, instance unchanged.
        let x_now = get(&f, VR_X);
        let mut out: fmi2FMUstate = null_mut();
        let garbage = vec![0x55 as fmi2Byte; size];
        assert_eq!(
            fmi2DeSerializeFMUstate(f.c, garbage.as_ptr(), size, &mut out),
            fmi2Error
        );
        expect_one(&f.rec, fmi2Error, "bad magic");
        assert_eq!(
            fmi2DeSerializeFMUstate(f.c, buf.as_ptr(), size - 3, &mut out),
            fmi2Error
        );
        expect_one(&f.rec, fmi2Error, "serialized FMU state rejected");
        for i in [8, 12, 20, 30, size - 12, size - 1] {
            let mut bad = buf.clone();
            bad[i] ^= 0x10;
            assert_eq!(
                fmi2DeSerializeFMUstate(f.c, bad.as_ptr(), size, &mut out),
                fmi2Error,
                "byte {i}"
            );
            expect_one(&f.rec, fmi2Error, "rejected");
        }
        assert_eq!(fmi2DeSerializeFMUstate(f.c, null(), 0, &mut out), fmi2Error);
        f.rec.take();
        assert_eq!(
            fmi2DeSerializeFMUstate(f.c, buf.as_ptr(), size, null_mut()),
            fmi2Error
        );
        f.rec.take();
        assert!(out.is_null());
        assert_eq!(get(&f, VR_X), x_now);
        // A state of a CS instance does not load into an ME instance.
        let me = new(fmi2ModelExchange);
        assert_eq!(
            fmi2DeSerializeFMUstate(me.c, buf.as_ptr(), size, &mut out),
            fmi2Error
        );
        expect_one(&me.rec, fmi2Error, "other FMU type");
        // A NULL / foreign pointer as a state is rejected.
        assert_eq!(fmi2SetFMUstate(f.c, null_mut()), fmi2Error);
        expect_one(&f.rec, fmi2Error, "FMUstate is NULL");
        let mut fake = [0u64; 16];
        assert_eq!(
            fmi2SetFMUstate(f.c, fake.as_mut_ptr() as fmi2FMUstate),
            fmi2Error
        );
        expect_one(&f.rec, fmi2Error, "not a state of this instance");
    }
}

#[test]
fn instances_are_independent_and_thread_safe() {
    let a = cs();
    let b = cs();
    assert_eq!(set(&a, VR_U, 1.0), fmi2OK);
    assert_eq!(set(&b, VR_U, -1.0), fmi2OK);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    assert_eq!(unsafe { fmi2DoStep(a.c, 0.0, 1.0, fmi2True) }, fmi2OK);
    assert_eq!(get(&b, VR_X), 0.0);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    assert_eq!(unsafe { fmi2DoStep(b.c, 0.0, 2.0, fmi2True) }, fmi2OK);
    assert!(get(&a, VR_X) > 0.0 && get(&b, VR_X) < 0.0);
    // An error in one does not affect the other.
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    assert_eq!(unsafe { fmi2DoStep(a.c, 5.0, 1.0, fmi2True) }, fmi2Error);
    assert!(b.rec.take().is_empty());
    assert_eq!(a.rec.take().len(), 1);

    // Parallel threads, one instance each.
    let results: Vec<f64> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..4)
            .map(|i| {
                s.spawn(move || {
                    let f = cs();
                    assert_eq!(set(&f, VR_U, f64::from(i)), fmi2OK);
                    for n in 0..1000 {
                        assert_eq!(
                            // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`:
                            // instances made here,
                            // pointers NULL or to locals that outlive the call (bad values are what
                            // the layer checks).
                            unsafe { fmi2DoStep(f.c, f64::from(n) * 0.01, 0.01, fmi2True) },
                            fmi2OK
                        );
                    }
                    get(&f, VR_Y)
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (i, y) in results.iter().enumerate() {
        let exact = i as f64 * (1.0 - (-10.0f64).exp());
        assert!((y - exact).abs() < 1e-9, "{i}: {y}");
    }
}

#[test]
fn model_exchange_sequence() {
    let f = new(fmi2ModelExchange);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(f.c, fmi2True, 1e-6, 0.0, fmi2False, 0.0),
            fmi2OK
        );
        let mut nom = [0.0];
        assert_eq!(
            fmi2GetNominalsOfContinuousStates(f.c, nom.as_mut_ptr(), 1),
            fmi2OK
        );
        assert_eq!(nom[0], 1.0);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(set(&f, VR_U, 2.0), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
        let mut ei = fmi2EventInfo {
            newDiscreteStatesNeeded: 1,
            nextEventTimeDefined: 1,
            ..Default::default()
        };
        assert_eq!(fmi2NewDiscreteStates(f.c, &mut ei), fmi2OK);
        assert_eq!(ei, fmi2EventInfo::default());
        assert_eq!(fmi2NewDiscreteStates(f.c, null_mut()), fmi2Error);
        expect_one(&f.rec, fmi2Error, "eventInfo is NULL");
        assert_eq!(fmi2EnterContinuousTimeMode(f.c), fmi2OK);
        // CS functions are not for ME instances.
        assert_eq!(fmi2DoStep(f.c, 0.0, 0.1, fmi2True), fmi2Error);
        expect_one(
            &f.rec,
            fmi2Error,
            "fmi2DoStep: illegal call sequence in state ContinuousTimeMode",
        );
        // Explicit Euler with the FMU's derivatives.
        let (mut t, h) = (0.0, 1e-3);
        let mut x = [0.0];
        let mut dx = [0.0];
        assert_eq!(fmi2GetContinuousStates(f.c, x.as_mut_ptr(), 1), fmi2OK);
        for _ in 0..1000 {
            assert_eq!(fmi2GetDerivatives(f.c, dx.as_mut_ptr(), 1), fmi2OK);
            t += h;
            x[0] += h * dx[0];
            assert_eq!(fmi2SetTime(f.c, t), fmi2OK);
            assert_eq!(fmi2SetContinuousStates(f.c, x.as_ptr(), 1), fmi2OK);
            let (mut ev, mut term) = (1, 1);
            assert_eq!(
                fmi2CompletedIntegratorStep(f.c, fmi2True, &mut ev, &mut term),
                fmi2OK
            );
            assert_eq!((ev, term), (0, 0));
        }
        assert!((get(&f, VR_Y) - 2.0 * (1.0 - (-1.0f64).exp())).abs() < 2e-3);
        assert_eq!(fmi2GetEventIndicators(f.c, null_mut(), 0), fmi2OK);
        assert!(f.rec.take().is_empty());
        // Wrong lengths, NaN states.
        assert_eq!(fmi2GetDerivatives(f.c, dx.as_mut_ptr(), 2), fmi2Error);
        expect_one(
            &f.rec,
            fmi2Error,
            "fmi2GetDerivatives: nx = 2, but the model has 1",
        );
        assert_eq!(
            fmi2SetContinuousStates(f.c, [f64::NAN].as_ptr(), 1),
            fmi2Error
        );
        expect_one(&f.rec, fmi2Error, "not finite");
        assert_eq!(fmi2SetContinuousStates(f.c, null(), 1), fmi2Error);
        expect_one(&f.rec, fmi2Error, "argument x is NULL");
        assert_eq!(fmi2SetTime(f.c, f64::INFINITY), fmi2Error);
        f.rec.take();
        // Setting k (tunable) is not allowed in ContinuousTimeMode, u (continuous input) is.
        assert_eq!(set(&f, VR_K, 1.0), fmi2Error);
        expect_one(
            &f.rec,
            fmi2Error,
            "cannot be set in state ContinuousTimeMode",
        );
        assert_eq!(set(&f, VR_U, 1.0), fmi2OK);
        assert_eq!(fmi2EnterEventMode(f.c), fmi2OK);
        assert_eq!(set(&f, VR_K, 1.0), fmi2OK);
        assert_eq!(fmi2Terminate(f.c), fmi2OK);
        assert_eq!(fmi2GetContinuousStates(f.c, x.as_mut_ptr(), 1), fmi2OK);
        // Reset: back to Instantiated with start values.
        assert_eq!(fmi2Reset(f.c), fmi2OK);
        assert_eq!(fmi2GetReal(f.c, &VR_X, 1, x.as_mut_ptr()), fmi2Error);
        expect_one(
            &f.rec,
            fmi2Error,
            "illegal call sequence in state Instantiated",
        );
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(get(&f, VR_X), 0.0);
        assert_eq!(get(&f, VR_U), 0.0);
    }
}

#[test]
fn directional_derivative() {
    let f = cs();
    assert_eq!(set(&f, VR_K, 2.0), fmi2OK);
    let unknown = [VR_DER_X, VR_Y];
    let known = [VR_U, VR_X];
    let dv = [1.0, 10.0];
    let mut out = [0.0; 2];
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(
            fmi2GetDirectionalDerivative(
                f.c,
                unknown.as_ptr(),
                2,
                known.as_ptr(),
                2,
                dv.as_ptr(),
                out.as_mut_ptr()
            ),
            fmi2OK
        );
        assert_eq!(out, [2.0 - 20.0, 10.0]);
        assert_eq!(
            fmi2GetDirectionalDerivative(
                f.c,
                [42].as_ptr(),
                1,
                known.as_ptr(),
                2,
                dv.as_ptr(),
                out.as_mut_ptr()
            ),
            fmi2Error
        );
        expect_one(&f.rec, fmi2Error, "unknown value reference 42");
        assert_eq!(
            fmi2SetRealInputDerivatives(f.c, known.as_ptr(), 1, [1].as_ptr(), dv.as_ptr()),
            fmi2Error
        );
        expect_one(&f.rec, fmi2Error, "canInterpolateInputs = false");
        assert_eq!(
            fmi2GetRealOutputDerivatives(f.c, unknown.as_ptr(), 1, [1].as_ptr(), out.as_mut_ptr()),
            fmi2Error
        );
        expect_one(&f.rec, fmi2Error, "maxOutputDerivativeOrder = 0");
    }
}

#[test]
fn debug_logging_categories() {
    let rec = Recorder::new();
    let c = instantiate_with(fmi2CoSimulation, &guid(), None, &rec, false);
    let f = Fmu {
        c,
        rec: Box::new(Recorder::new()),
    };
    // (the instance logs to `rec`, not f.rec)
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        // Unknown category: error, logged even with loggingOn = false.
        let cats = [cstr("logEvents"), cstr("noSuchCategory")];
        let ptrs: Vec<fmi2String> = cats.iter().map(|c| c.as_ptr()).collect();
        assert_eq!(
            fmi2SetDebugLogging(f.c, fmi2True, 2, ptrs.as_ptr()),
            fmi2Error
        );
        let r = rec.take();
        assert_eq!(r.len(), 1);
        assert!(
            r[0].message.contains("\"noSuchCategory\""),
            "{}",
            r[0].message
        );
        assert_eq!(fmi2SetDebugLogging(f.c, fmi2True, 1, ptrs.as_ptr()), fmi2OK);
        assert_eq!(fmi2SetDebugLogging(f.c, fmi2False, 0, null()), fmi2OK);
        // Discard (a warning-class status) is filtered while logging is off ...
        let mut s = fmi2OK;
        assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut s), fmi2Error); // not initialised yet
        assert_eq!(rec.take().len(), 1, "errors are always logged");
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut s), fmi2Discard);
        assert!(rec.take().is_empty());
        // ... and passed once logStatusWarning is on.
        let w = [cstr("logStatusWarning")];
        assert_eq!(
            fmi2SetDebugLogging(f.c, fmi2True, 1, [w[0].as_ptr()].as_ptr()),
            fmi2OK
        );
        assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut s), fmi2Discard);
        assert_eq!(rec.take().len(), 1);
        let all = [cstr("logStatusWarning")];
        assert_eq!(
            fmi2SetDebugLogging(f.c, fmi2False, 1, [all[0].as_ptr()].as_ptr()),
            fmi2OK
        );
        assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut s), fmi2Discard);
        assert!(rec.take().is_empty());
    }
}
