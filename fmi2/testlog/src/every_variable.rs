//! Test-only: drives a [`Model`] through the generic functions of `fmi2::api` (as
//! `export_fmi2!` would) and reads every declared variable in every state where FMI 2.0 allows
//! `fmi2Get*`, and sets every variable to its own value in every state where FMI 2.0 allows
//! setting it (`TypeData::set_mask`: FMI 2.0.4 section 2.2.7). A value reference declared in
//! the table that the adapter does not serve is an fmi2Error there: this finds it in
//! `cargo test`, before a master does.
//!
//! States visited: Co-Simulation Instantiated (set only), InitializationMode, StepComplete
//! (after one doStep of the default experiment's step), Terminated; Model Exchange
//! Instantiated (set only), InitializationMode, EventMode, ContinuousTimeMode (after setTime and
//! setContinuousStates), EventMode again, Terminated. Not visited: StepFailed and Error, which
//! only a failing model call reaches.

use std::ffi::{CStr, CString};
use std::ptr::null;

use fmi2::api;
use fmi2::state::State;
use fmi2::types::*;
use fmi2::{Base, Model, TypeCache, TypeData};
use model_description::{Kind, Start, Variable};

use crate::Recorder;

/// One value of any base type, as read or as a start value.
enum Value {
    Real(f64),
    Integer(i32),
    Boolean(fmi2Boolean),
    String(CString),
}

struct Driver<'a, M: Model> {
    c: fmi2Component,
    rec: &'a Recorder,
    td: TypeData,
    problems: Vec<String>,
    checked: usize,
    _model: std::marker::PhantomData<M>,
}

fn ok(s: fmi2Status) -> bool {
    matches!(s, fmi2Status::fmi2OK | fmi2Status::fmi2Warning)
}

impl<M: Model> Driver<'_, M> {
    fn messages(&self) -> String {
        let r = self.rec.take();
        r.iter()
            .map(|r| r.message.as_str())
            .collect::<Vec<_>>()
            .join(" | ")
    }

    /// `call` must succeed; a failure is recorded with what the FMU logged.
    fn expect(&mut self, what: &str, status: fmi2Status) {
        if !ok(status) {
            let log = self.messages();
            self.problems.push(format!("{what}: {status:?} ({log})"));
        }
    }

    fn get(&mut self, v: &Variable) -> Option<Value> {
        let vr = v.vr;
        // SAFETY: `c` is a live instance; every pointer is to one local element.
        let (status, value) = unsafe {
            match Base::of(v) {
                Base::Real => {
                    let mut x = 0.0;
                    (api::get_real::<M>(self.c, &vr, 1, &mut x), Value::Real(x))
                }
                Base::Integer => {
                    let mut x = 0;
                    (
                        api::get_integer::<M>(self.c, &vr, 1, &mut x),
                        Value::Integer(x),
                    )
                }
                Base::Boolean => {
                    let mut x = 0;
                    (
                        api::get_boolean::<M>(self.c, &vr, 1, &mut x),
                        Value::Boolean(x),
                    )
                }
                Base::String => {
                    let mut p: fmi2String = null();
                    let s = api::get_string::<M>(self.c, &vr, 1, &mut p);
                    let text = if p.is_null() {
                        CString::default()
                    } else {
                        CStr::from_ptr(p).to_owned()
                    };
                    (s, Value::String(text))
                }
            }
        };
        self.checked += 1;
        if ok(status) {
            Some(value)
        } else {
            let log = self.messages();
            self.problems
                .push(format!("get {} (vr {vr}): {status:?} ({log})", v.name));
            None
        }
    }

    fn set(&mut self, v: &Variable, value: &Value) {
        let vr = v.vr;
        // SAFETY: as in `get`.
        let status = unsafe {
            match value {
                Value::Real(x) => api::set_real::<M>(self.c, &vr, 1, x),
                Value::Integer(x) => api::set_integer::<M>(self.c, &vr, 1, x),
                Value::Boolean(x) => api::set_boolean::<M>(self.c, &vr, 1, x),
                Value::String(x) => api::set_string::<M>(self.c, &vr, 1, &x.as_ptr()),
            }
        };
        self.checked += 1;
        if !ok(status) {
            let log = self.messages();
            self.problems
                .push(format!("set {} (vr {vr}): {status:?} ({log})", v.name));
        }
    }

    fn settable(&self, v: &Variable, state: State) -> bool {
        let var = self
            .td
            .lookup(Base::of(v), v.vr)
            .expect("a declared variable");
        self.td.set_mask(var) & state.bit() != 0
    }

    /// Reads every variable, then sets every variable settable in `state` to the value read.
    fn visit(&mut self, state: State) {
        let table = M::table();
        for v in &table.variables {
            if let Some(value) = self.get(v) {
                if self.settable(v, state) {
                    self.set(v, &value);
                }
            }
        }
    }

    /// In Instantiated nothing may be read: sets every settable variable to its start value.
    fn set_starts(&mut self) {
        for v in &M::table().variables {
            if !self.settable(v, State::Instantiated) {
                continue;
            }
            let value = match (&v.start, &v.kind) {
                (Start::Real(x), _) => Value::Real(*x),
                (Start::Integer(x), _) => Value::Integer(*x),
                (Start::Boolean(x), _) => Value::Boolean(fmi2Boolean::from(*x)),
                (Start::String(x), _) => Value::String(CString::new(*x).expect("no NUL")),
                (Start::None, Kind::Real { .. }) => Value::Real(0.0),
                (Start::None, _) => continue,
            };
            self.set(v, &value);
        }
    }
}

/// Runs the check on model `M` (`cache` is a `TypeCache` of the test's own); returns how many
/// get and set calls were made, or every failure.
pub fn check_every_variable<M: Model>(cache: &'static TypeCache) -> Result<usize, Vec<String>> {
    let table = M::table();
    let rec = Recorder::new();
    let cb = rec.callbacks();
    let guid = CString::new(model_description::guid(table)).expect("no NUL");
    let name = CString::new("every_variable").expect("no NUL");
    let td = TypeData::new(table).map_err(|e| vec![e])?;
    let mut problems = Vec::new();
    let mut checked = 0;
    let caps = table.capabilities;
    let kinds = [
        (caps.co_simulation, fmi2CoSimulation),
        (caps.model_exchange, fmi2ModelExchange),
    ];
    for (_, kind) in kinds.into_iter().filter(|(on, _)| *on) {
        // SAFETY: valid C strings and callbacks that outlive the instance.
        let c = unsafe {
            api::instantiate::<M>(cache, name.as_ptr(), kind, guid.as_ptr(), null(), &cb, 0, 0)
        };
        if c.is_null() {
            problems.push(format!("fmi2Instantiate (type {kind}) failed: {}", {
                let r = rec.take();
                r.iter()
                    .map(|r| r.message.clone())
                    .collect::<Vec<_>>()
                    .join(" | ")
            }));
            continue;
        }
        let mut d = Driver::<M> {
            c,
            rec: &rec,
            td: TypeData::new(table).map_err(|e| vec![e])?,
            problems: vec![],
            checked: 0,
            _model: std::marker::PhantomData,
        };
        let h = table.default_experiment.step_size;
        let t0 = table.default_experiment.start_time;
        d.set_starts();
        // SAFETY: `c` is the live instance made above.
        let s = unsafe { api::setup_experiment::<M>(c, 0, 0.0, t0, 0, 0.0) };
        d.expect("fmi2SetupExperiment", s);
        // SAFETY: `c` is the live instance made above.
        let s = unsafe { api::enter_initialization_mode::<M>(c) };
        d.expect("fmi2EnterInitializationMode", s);
        d.visit(State::InitializationMode);
        // SAFETY: `c` is the live instance made above.
        let s = unsafe { api::exit_initialization_mode::<M>(c) };
        d.expect("fmi2ExitInitializationMode", s);
        if kind == fmi2CoSimulation {
            // SAFETY: `c` is the live instance made above.
            let s = unsafe { api::do_step::<M>(c, t0, h, 1) };
            d.expect("fmi2DoStep", s);
            d.visit(State::StepComplete);
        } else {
            d.visit(State::EventMode);
            let mut info = fmi2EventInfo::default();
            // SAFETY: `c` is the live instance made above; `info` is a local out-parameter.
            let s = unsafe { api::new_discrete_states::<M>(c, &mut info) };
            d.expect("fmi2NewDiscreteStates", s);
            // SAFETY: `c` is the live instance made above.
            let s = unsafe { api::enter_continuous_time_mode::<M>(c) };
            d.expect("fmi2EnterContinuousTimeMode", s);
            // One continuous state per declared derivative.
            let n = table.derivatives.len();
            let mut x = vec![0.0; n];
            // SAFETY: `c` is the live instance made above; `x` holds `n` elements.
            let s = unsafe { api::get_continuous_states::<M>(c, x.as_mut_ptr(), n) };
            d.expect("fmi2GetContinuousStates", s);
            // SAFETY: `c` is the live instance made above.
            let s = unsafe { api::set_time::<M>(c, t0 + h) };
            d.expect("fmi2SetTime", s);
            // SAFETY: `c` is the live instance made above; `x` holds `n` elements.
            let s = unsafe { api::set_continuous_states::<M>(c, x.as_ptr(), n) };
            d.expect("fmi2SetContinuousStates", s);
            d.visit(State::ContinuousTimeMode);
            let (mut enter, mut stop) = (0, 0);
            // SAFETY: `c` is the live instance made above; both out-parameters are locals.
            let s = unsafe { api::completed_integrator_step::<M>(c, 1, &mut enter, &mut stop) };
            d.expect("fmi2CompletedIntegratorStep", s);
            // SAFETY: `c` is the live instance made above.
            let s = unsafe { api::enter_event_mode::<M>(c) };
            d.expect("fmi2EnterEventMode", s);
            d.visit(State::EventMode);
        }
        // SAFETY: `c` is the live instance made above.
        let s = unsafe { api::terminate::<M>(c) };
        d.expect("fmi2Terminate", s);
        d.visit(State::Terminated);
        // SAFETY: `c` is the live instance made above, and is not used after this call.
        unsafe { api::free_instance::<M>(c) };
        let label = if kind == fmi2CoSimulation { "CS" } else { "ME" };
        problems.extend(d.problems.into_iter().map(|p| format!("{label}: {p}")));
        checked += d.checked;
    }
    drop(td);
    if problems.is_empty() {
        Ok(checked)
    } else {
        Err(problems)
    }
}
