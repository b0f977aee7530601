//! A test-only model driven through the generic functions of `fmi2::api` (not through
//! `export_fmi2!`, so its symbols cannot clash with other test binaries): panics, the Error
//! state, Discard, Integer/Boolean/String variables, unsupported capabilities.

// A test master of the FMI layer: it calls the exported C functions with raw pointers, so it
// needs unsafe code (denied in every other crate by the workspace lints).
#![allow(unsafe_code)]

mod common;

use std::ptr::{null, null_mut};
use std::sync::OnceLock;

use common::*;
use fmi2::api;
use fmi2::{InstanceInfo, Logger, Model, ModelError, ModelResult, Status, TypeCache, Var};
use model_description::*;

#[derive(Clone)]
struct Probe {
    u: f64,
    n: i32,
    flag: bool,
    text: String,
    mode: i32,
}

fn var(
    name: &'static str,
    vr: u32,
    causality: Causality,
    variability: Variability,
    kind: Kind,
    start: Start,
) -> Variable {
    Variable {
        name,
        vr,
        causality,
        variability,
        initial: None,
        kind,
        start,
        description: "".into(),
        source: "",
    }
}

fn real_kind() -> Kind {
    Kind::Real {
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        nominal: None,
        derivative_of: None,
    }
}

fn table() -> &'static ModelTable {
    static T: OnceLock<ModelTable> = OnceLock::new();
    T.get_or_init(|| ModelTable {
        model_name: "Probe",
        model_identifier: "Probe",
        description: "test model",
        version: "1",
        author: "",
        copyright: "",
        license: "",
        capabilities: Capabilities {
            co_simulation: true,
            model_exchange: false,
            can_handle_variable_communication_step_size: false,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: false,
            provides_directional_derivative: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            needs_execution_tool: false,
            completed_integrator_step_not_needed: true,
        },
        units: vec![],
        enumerations: vec![],
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            tolerance: 1e-6,
            step_size: 0.1,
        },
        variables: vec![
            var(
                "u",
                0,
                Causality::Input,
                Variability::Continuous,
                real_kind(),
                Start::Real(0.0),
            ),
            // mode: 1 = panic in do_step, 2 = Corrupted, 3 = Discard, 4 = silent Warning, 5 = Fatal
            var(
                "mode",
                0,
                Causality::Input,
                Variability::Discrete,
                Kind::Integer {
                    min: None,
                    max: None,
                },
                Start::Integer(0),
            ),
            var(
                "flag",
                0,
                Causality::Parameter,
                Variability::Fixed,
                Kind::Boolean,
                Start::Boolean(false),
            ),
            var(
                "text",
                0,
                Causality::Parameter,
                Variability::Tunable,
                Kind::String,
                Start::String(""),
            ),
            var(
                "n",
                1,
                Causality::Parameter,
                Variability::Fixed,
                Kind::Integer {
                    min: Some(0),
                    max: Some(9),
                },
                Start::Integer(0),
            ),
        ],
        outputs: vec![],
        derivatives: vec![],
        initial_unknowns: vec![],
    })
}

impl Model for Probe {
    fn table() -> &'static ModelTable {
        table()
    }
    fn new(info: &InstanceInfo) -> Result<Self, ModelError> {
        if info.instance_name == "panic" {
            panic!("panic in new");
        }
        if info.instance_name == "refuse" {
            return Err(ModelError::error("refusing to start"));
        }
        Ok(Probe {
            u: 0.0,
            n: 0,
            flag: false,
            text: String::new(),
            mode: 0,
        })
    }
    fn get_real(&mut self, _var: Var) -> Result<f64, ModelError> {
        if self.mode == 1 {
            panic!("panic in get_real");
        }
        Ok(self.u)
    }
    fn set_real(&mut self, var: Var, value: f64) -> Result<(), ModelError> {
        fmi2::check_real(var, value)?;
        self.u = value;
        Ok(())
    }
    fn get_integer(&mut self, var: Var) -> Result<i32, ModelError> {
        Ok(if var.vr == 0 { self.mode } else { self.n })
    }
    fn set_integer(&mut self, var: Var, value: i32) -> Result<(), ModelError> {
        fmi2::check_integer(var, value)?;
        if var.vr == 0 {
            self.mode = value;
        } else {
            self.n = value;
        }
        Ok(())
    }
    fn get_boolean(&mut self, _var: Var) -> Result<bool, ModelError> {
        Ok(self.flag)
    }
    fn set_boolean(&mut self, _var: Var, value: bool) -> Result<(), ModelError> {
        self.flag = value;
        Ok(())
    }
    fn get_string(&mut self, _var: Var) -> Result<String, ModelError> {
        Ok(self.text.clone())
    }
    fn set_string(&mut self, _var: Var, value: &str) -> Result<(), ModelError> {
        self.text = value.to_string();
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64, log: &Logger) -> ModelResult {
        match self.mode {
            1 => panic!("boom at u = {}", self.u),
            2 => Err(ModelError::corrupted("state is garbage now")),
            3 => Err(ModelError::discard("step too large for the model")),
            4 => Ok(Status::Warning),
            5 => Err(ModelError::fatal("unrecoverable")),
            6 => {
                log.warn("a warning of the model");
                Ok(Status::Warning)
            }
            _ => Ok(Status::Ok),
        }
    }
}

static CACHE: TypeCache = TypeCache::new();

struct Inst {
    c: fmi2Component,
    rec: Box<Recorder>,
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
        // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
        unsafe { api::free_instance::<Probe>(self.c) };
    }
}

fn instantiate(name: &str, rec: &Recorder) -> fmi2Component {
    let cb = rec.callbacks();
    let guid = cstr(&model_description::guid(table()));
    let name = cstr(name);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        api::instantiate::<Probe>(
            &CACHE,
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            null(),
            &cb,
            0,
            1,
        )
    }
}

fn ready() -> Inst {
    let rec = Box::new(Recorder::new());
    let c = instantiate("probe", &rec);
    assert!(!c.is_null(), "{:#?}", rec.take());
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(api::enter_initialization_mode::<Probe>(c), fmi2OK);
        assert_eq!(api::exit_initialization_mode::<Probe>(c), fmi2OK);
    }
    Inst { c, rec }
}

fn set_mode(i: &Inst, mode: i32) {
    assert_eq!(
        // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
        // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
        unsafe { api::set_integer::<Probe>(i.c, &0, 1, &mode) },
        fmi2OK
    );
}

#[test]
fn panic_in_do_step_is_fatal_and_terminal() {
    let i = ready();
    set_mode(&i, 1);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(api::do_step::<Probe>(i.c, 0.0, 0.1, 0), fmi2Fatal);
        expect_one(
            &i.rec,
            fmi2Fatal,
            "fmi2DoStep: panic in the model: boom at u = 0",
        );
        // Terminal: everything but FreeInstance is illegal, Reset included.
        assert_eq!(api::reset::<Probe>(i.c), fmi2Error);
        assert_eq!(
            i.rec.take()[0].message,
            "fmi2Reset: illegal call sequence in state Fatal"
        );
        let mut v = 0.0;
        assert_eq!(api::get_real::<Probe>(i.c, &0, 1, &mut v), fmi2Error);
        assert_eq!(
            i.rec.take()[0].message,
            "fmi2GetReal: illegal call sequence in state Fatal"
        );
    }
}

#[test]
fn panic_in_getter_and_in_new() {
    let i = ready();
    set_mode(&i, 1);
    let mut v = 0.0;
    assert_eq!(
        // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
        // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
        unsafe { api::get_real::<Probe>(i.c, &0, 1, &mut v) },
        fmi2Fatal
    );
    expect_one(
        &i.rec,
        fmi2Fatal,
        "fmi2GetReal: panic in the model: panic in get_real",
    );
    let rec = Recorder::new();
    assert!(instantiate("panic", &rec).is_null());
    let r = rec.take();
    assert_eq!(r.len(), 1);
    assert!(
        r[0].message
            .contains("fmi2Instantiate: panic in the model: panic in new"),
        "{r:?}"
    );
    assert!(instantiate("refuse", &rec).is_null());
    assert!(rec.take()[0].message.contains("refusing to start"));
}

#[test]
fn corrupted_moves_to_error_and_reset_recovers() {
    let i = ready();
    set_mode(&i, 2);
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        assert_eq!(api::do_step::<Probe>(i.c, 0.0, 0.1, 0), fmi2Error);
        expect_one(&i.rec, fmi2Error, "fmi2DoStep: state is garbage now");
        assert_eq!(api::do_step::<Probe>(i.c, 0.0, 0.1, 0), fmi2Error);
        assert_eq!(
            i.rec.take()[0].message,
            "fmi2DoStep: illegal call sequence in state Error"
        );
        // Getters still work for diagnosis.
        let mut m = 0;
        assert_eq!(api::get_integer::<Probe>(i.c, &0, 1, &mut m), fmi2OK);
        assert_eq!(m, 2);
        assert_eq!(api::reset::<Probe>(i.c), fmi2OK);
        assert_eq!(api::enter_initialization_mode::<Probe>(i.c), fmi2OK);
        assert_eq!(api::exit_initialization_mode::<Probe>(i.c), fmi2OK);
        assert_eq!(api::do_step::<Probe>(i.c, 0.0, 0.1, 0), fmi2OK);
    }
}

#[test]
fn fatal_error_and_discard_and_warnings() {
    let i = ready();
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        set_mode(&i, 4);
        assert_eq!(api::do_step::<Probe>(i.c, 0.0, 0.1, 0), fmi2Warning);
        expect_one(
            &i.rec,
            fmi2Warning,
            "fmi2DoStep: the model returned fmi2Warning",
        );
        set_mode(&i, 6);
        assert_eq!(api::do_step::<Probe>(i.c, 0.1, 0.1, 0), fmi2Warning);
        expect_one(&i.rec, fmi2Warning, "a warning of the model");
        // canHandleVariableCommunicationStepSize = false
        assert_eq!(api::do_step::<Probe>(i.c, 0.2, 0.2, 0), fmi2Error);
        expect_one(&i.rec, fmi2Error, "differs from the first step");
        set_mode(&i, 3);
        assert_eq!(api::do_step::<Probe>(i.c, 0.2, 0.1, 0), fmi2Discard);
        expect_one(&i.rec, fmi2Discard, "step too large");
        let mut t = -1.0;
        assert_eq!(
            api::get_real_status::<Probe>(i.c, fmi2LastSuccessfulTime, &mut t),
            fmi2OK
        );
        assert!((t - 0.2).abs() < 1e-12);
        let mut b = 0;
        assert_eq!(
            api::get_boolean_status::<Probe>(i.c, fmi2Terminated, &mut b),
            fmi2OK
        );
        assert_eq!(b, fmi2True);
        assert_eq!(api::do_step::<Probe>(i.c, 0.2, 0.1, 0), fmi2Error);
        assert_eq!(
            i.rec.take()[0].message,
            "fmi2DoStep: illegal call sequence in state StepFailed"
        );
        assert_eq!(api::terminate::<Probe>(i.c), fmi2OK);
        assert_eq!(api::reset::<Probe>(i.c), fmi2OK);
        assert_eq!(api::enter_initialization_mode::<Probe>(i.c), fmi2OK);
        assert_eq!(api::exit_initialization_mode::<Probe>(i.c), fmi2OK);
        set_mode(&i, 5);
        assert_eq!(api::do_step::<Probe>(i.c, 0.0, 0.1, 0), fmi2Fatal);
        expect_one(&i.rec, fmi2Fatal, "fmi2DoStep: unrecoverable");
    }
}

#[test]
fn integer_boolean_string() {
    let rec = Box::new(Recorder::new());
    let c = instantiate("probe", &rec);
    let i = Inst { c, rec };
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        // Fixed parameters: settable before ExitInitializationMode only.
        assert_eq!(api::set_integer::<Probe>(i.c, &1, 1, &5), fmi2OK);
        assert_eq!(api::set_integer::<Probe>(i.c, &1, 1, &10), fmi2Error);
        expect_one(&i.rec, fmi2Error, "n (vr 1) = 10 is outside [0, 9]");
        assert_eq!(api::set_boolean::<Probe>(i.c, &0, 1, &7), fmi2OK);
        let s = cstr("héllo");
        assert_eq!(api::set_string::<Probe>(i.c, &0, 1, &s.as_ptr()), fmi2OK);
        assert_eq!(api::enter_initialization_mode::<Probe>(i.c), fmi2OK);
        assert_eq!(api::exit_initialization_mode::<Probe>(i.c), fmi2OK);
        assert_eq!(api::set_integer::<Probe>(i.c, &1, 1, &6), fmi2Error);
        expect_one(&i.rec, fmi2Error, "variable n (vr 1, causality parameter, variability fixed) cannot be set in state StepComplete");
        assert_eq!(api::set_boolean::<Probe>(i.c, &0, 1, &0), fmi2Error);
        i.rec.take();
        let mut n = 0;
        assert_eq!(api::get_integer::<Probe>(i.c, &1, 1, &mut n), fmi2OK);
        assert_eq!(n, 5);
        let mut b = 0;
        assert_eq!(api::get_boolean::<Probe>(i.c, &0, 1, &mut b), fmi2OK);
        assert_eq!(b, fmi2True);
        let mut p: fmi2String = null();
        assert_eq!(api::get_string::<Probe>(i.c, &0, 1, &mut p), fmi2OK);
        assert_eq!(std::ffi::CStr::from_ptr(p).to_str().unwrap(), "héllo");
        // Tunable string: settable during the simulation.
        let s2 = cstr("bye");
        assert_eq!(api::set_string::<Probe>(i.c, &0, 1, &s2.as_ptr()), fmi2OK);
        assert_eq!(api::get_string::<Probe>(i.c, &0, 1, &mut p), fmi2OK);
        assert_eq!(std::ffi::CStr::from_ptr(p).to_str().unwrap(), "bye");
        assert_eq!(api::get_boolean::<Probe>(i.c, &3, 1, &mut b), fmi2Error);
        expect_one(
            &i.rec,
            fmi2Error,
            "unknown value reference 3 (no Boolean variable has it)",
        );
    }
}

#[test]
fn unsupported_capabilities_and_interfaces() {
    let i = ready();
    // SAFETY: test master keeping the FMI 2.0 contract of `fmi2::api`: instances made here,
    // pointers NULL or to locals that outlive the call (bad values are what the layer checks).
    unsafe {
        // ME is not in the table.
        let rec = Recorder::new();
        let cb = rec.callbacks();
        let guid = cstr(&model_description::guid(table()));
        let c = api::instantiate::<Probe>(
            &CACHE,
            cstr("me").as_ptr(),
            fmi2ModelExchange,
            guid.as_ptr(),
            null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(rec.take()[0]
            .message
            .contains("Probe does not support Model Exchange"));
        // ME function on a CS instance: illegal in StepComplete; in Instantiated (legal for
        // ME) it is refused because of the interface.
        let mut x = [0.0];
        assert_eq!(
            api::get_nominals_of_continuous_states::<Probe>(i.c, x.as_mut_ptr(), 0),
            fmi2Error
        );
        expect_one(
            &i.rec,
            fmi2Error,
            "illegal call sequence in state StepComplete",
        );
        let fresh = Inst {
            c: instantiate("probe", &rec),
            rec: Box::new(Recorder::new()),
        };
        assert_eq!(
            api::get_nominals_of_continuous_states::<Probe>(fresh.c, x.as_mut_ptr(), 0),
            fmi2Error
        );
        let r = rec.take();
        assert_eq!(
            r[0].message,
            "fmi2GetNominalsOfContinuousStates: not available for a Co-Simulation instance"
        );
        // canSerializeFMUstate = false, providesDirectionalDerivative = false.
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(api::get_fmu_state::<Probe>(i.c, &mut s), fmi2OK);
        let mut size = 0;
        assert_eq!(
            api::serialized_fmu_state_size::<Probe>(i.c, s, &mut size),
            fmi2Error
        );
        expect_one(&i.rec, fmi2Error, "canSerializeFMUstate = false");
        assert_eq!(api::free_fmu_state::<Probe>(i.c, &mut s), fmi2OK);
        assert_eq!(
            api::get_directional_derivative::<Probe>(i.c, null(), 0, null(), 0, null(), null_mut()),
            fmi2Error
        );
        expect_one(&i.rec, fmi2Error, "providesDirectionalDerivative = false");
    }
}
