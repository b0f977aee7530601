//! The checks every restored FMU state passes before it exists (`fmi2DeSerializeFMUstate`):
//! the layer's own header fields, the model's [`Model::check_restored`] hook, and a sweep over
//! the variable table that applies what the setters apply (finite, `min`/`max`, enumeration
//! items) to every variable the master may set, and finiteness to every other Real a getter
//! would return in the restored state.
//!
//! A state handed to `fmi2SetFMUstate` is either a clone of a live instance
//! (`fmi2GetFMUstate`) or a state that passed these checks, so `fmi2SetFMUstate` needs none.

use std::panic::{catch_unwind, AssertUnwindSafe};

use model_description::Kind;

use crate::instance::LayerState;
use crate::model::{check_integer, check_real, FmuType, Model, ModelError, Var};
use crate::state::State;
use crate::typedata::{Base, TypeData};

/// Relative tolerance of the header's time relations (the communication-point tolerance).
const REL_TOL: f64 = crate::api::TIME_REL_TOL;

fn le(a: f64, b: f64) -> bool {
    a <= b + REL_TOL * a.abs().max(b.abs()).max(1.0)
}

/// The layer's fields: every time finite, (Co-Simulation) start <= last successful <= time <=
/// stop, tolerance and first step finite and > 0, a state that exists for this FMU type.
pub(crate) fn check_header(ls: &LayerState, fmu_type: FmuType) -> Result<(), String> {
    for (name, x) in [
        ("time", ls.time),
        ("startTime", ls.start_time),
        ("lastSuccessfulTime", ls.last_successful_time),
    ] {
        if !x.is_finite() {
            return Err(format!("{name} = {x} is not finite"));
        }
    }
    for (name, x) in [("tolerance", ls.tolerance), ("first step", ls.first_step)] {
        if let Some(x) = x {
            if !(x.is_finite() && x > 0.0) {
                return Err(format!("{name} = {x} must be finite and > 0"));
            }
        }
    }
    if let Some(stop) = ls.stop_time {
        if !(stop.is_finite() && stop >= ls.start_time) {
            return Err(format!(
                "stopTime = {stop} must be finite and >= startTime = {}",
                ls.start_time
            ));
        }
        if fmu_type == FmuType::CoSimulation && !le(ls.time, stop) {
            return Err(format!("time = {} is past stopTime = {stop}", ls.time));
        }
    }
    // Co-Simulation time only moves forward by fmi2DoStep; a Model Exchange master may set any
    // time (fmi2SetTime), so there only finiteness holds.
    let ordered =
        le(ls.start_time, ls.last_successful_time) && le(ls.last_successful_time, ls.time);
    if fmu_type == FmuType::CoSimulation && !ordered {
        return Err(format!(
            "times out of order: startTime {} <= lastSuccessfulTime {} <= time {} does not hold",
            ls.start_time, ls.last_successful_time, ls.time
        ));
    }
    let for_type = match ls.state {
        State::StepComplete | State::StepFailed => fmu_type == FmuType::CoSimulation,
        State::EventMode | State::ContinuousTimeMode => fmu_type == FmuType::ModelExchange,
        _ => true,
    };
    if !for_type || ls.state == State::Fatal {
        return Err(format!(
            "state {} cannot be restored into this instance",
            ls.state.name()
        ));
    }
    Ok(())
}

/// The model's hook, then the table sweep, on the restored (not yet adopted) model. A panic
/// in either is a refusal like any other: the model is a clone that is dropped.
pub(crate) fn check_model<M: Model>(
    data: &'static TypeData,
    state: State,
    model: &mut M,
) -> Result<(), String> {
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<(), String> {
        model
            .check_restored()
            .map_err(|e| e.message().to_string())?;
        sweep(data, state, model)
    }));
    match result {
        Ok(r) => r,
        Err(_) => Err("the model panicked while checking it".into()),
    }
}

fn sweep<M: Model>(data: &'static TypeData, state: State, model: &mut M) -> Result<(), String> {
    // In Instantiated nothing is computed yet (getters are not allowed there): only the values
    // the master may set are checked.
    let computed = state != State::Instantiated;
    for (index, def) in data.table.variables.iter().enumerate() {
        let var = Var {
            index,
            vr: def.vr,
            def,
        };
        let settable = data.set_mask(var) != 0;
        if !(settable || computed) {
            continue;
        }
        let named = |e: ModelError| format!("{}: {}", def.name, e.message());
        match Base::of(def) {
            Base::Real => {
                let x = model.get_real(var).map_err(named)?;
                if settable {
                    check_real(var, x).map_err(named)?;
                } else if !x.is_finite() {
                    return Err(format!("{} (vr {}) = {x} is not finite", def.name, def.vr));
                }
            }
            Base::Integer if settable => {
                let n = model.get_integer(var).map_err(named)?;
                check_integer(var, n).map_err(named)?;
                if let Kind::Enumeration { type_name } = &def.kind {
                    let items = data.table.enumeration(type_name);
                    if items.is_some_and(|e| !e.items.iter().any(|item| item.1 == n)) {
                        return Err(format!(
                            "{} (vr {}) = {n} is not an item of {type_name}",
                            def.name, def.vr
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}
