//! The plant's parameters as a master sets them: every vehicle parameter, the current model and
//! the integrator, under the value references of [`crate::table`] (AUVPlant declares
//! them there; AUVMission reuses the same variables).

use crate::error::AdapterError;
use crate::table::{plant_table, vr};
use auv_fmu::current::{CurrentParams, FIELDS as CURRENT_FIELDS};
use auv_fmu::params::FIELDS;
use auv_fmu::{Method, StepConfig, VehicleParams};
use fmi2::{check_integer, check_real, ModelError, Var};
use serde::{Deserialize, Serialize};

/// Vehicle, current and integrator parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantParameters {
    pub vehicle: VehicleParams,
    pub current: CurrentParams,
    pub step: StepConfig,
}

/// The start value of a Real variable of the plant table.
fn start(v: u32) -> f64 {
    plant_table().real_start(v)
}

/// The absolute tolerance that goes with a relative one (the FMUs expose rtol only).
fn atol_of(rtol: f64) -> f64 {
    rtol * 1e-3
}

impl Default for PlantParameters {
    fn default() -> Self {
        PlantParameters {
            vehicle: VehicleParams::default(),
            current: CurrentParams::default(),
            step: StepConfig {
                method: Method::Rk4,
                h: start(vr::H),
                rtol: start(vr::RTOL),
                atol: atol_of(start(vr::RTOL)),
            },
        }
    }
}

fn in_block(v: u32, first: u32, len: usize) -> Option<usize> {
    let i = v.checked_sub(first)? as usize;
    (i < len).then_some(i)
}

impl PlantParameters {
    /// The value of a Real plant parameter, `None` if `v` is not one.
    pub fn get_real(&self, v: u32) -> Option<f64> {
        if let Some(i) = in_block(v, vr::VEHICLE, FIELDS.len()) {
            return self.vehicle.get(FIELDS[i].name);
        }
        if let Some(i) = in_block(v, vr::CURRENT, CURRENT_FIELDS.len()) {
            return self.current.get(CURRENT_FIELDS[i].name);
        }
        match v {
            vr::H => Some(self.step.h),
            vr::RTOL => Some(self.step.rtol),
            _ => None,
        }
    }

    /// Sets a Real plant parameter (checked: finite, in range, and a vehicle that stays
    /// physical); `None` if `var` is not one. On an error nothing changes.
    pub fn set_real(&mut self, var: Var, value: f64) -> Option<Result<(), ModelError>> {
        let v = var.vr;
        let vehicle = in_block(v, vr::VEHICLE, FIELDS.len());
        let current = in_block(v, vr::CURRENT, CURRENT_FIELDS.len());
        if vehicle.is_none() && current.is_none() && v != vr::H && v != vr::RTOL {
            return None;
        }
        Some(check_real(var, value).and_then(|()| {
            if let Some(i) = vehicle {
                let mut candidate = self.vehicle.clone();
                *candidate
                    .get_mut(FIELDS[i].name)
                    .expect("FIELDS names are fields") = value;
                candidate.validate().map_err(AdapterError::from)?;
                self.vehicle = candidate;
            } else if let Some(i) = current {
                *self
                    .current
                    .get_mut(CURRENT_FIELDS[i].name)
                    .expect("FIELDS names are fields") = value;
            } else if v == vr::H {
                self.step.h = value;
            } else {
                self.step.rtol = value;
                self.step.atol = atol_of(value);
            }
            Ok(())
        }))
    }

    /// The value of an Integer plant parameter, `None` if `v` is not one.
    pub fn get_integer(&self, v: u32) -> Option<i32> {
        match v {
            vr::CURRENT_SEED => Some(self.current.seed as i32),
            vr::INTEGRATOR => Some(match self.step.method {
                Method::Rk4 => 1,
                Method::Dopri5 => 2,
            }),
            _ => None,
        }
    }

    /// Sets an Integer plant parameter; `None` if `var` is not one.
    pub fn set_integer(&mut self, var: Var, value: i32) -> Option<Result<(), ModelError>> {
        match var.vr {
            vr::CURRENT_SEED => {
                Some(check_integer(var, value).map(|()| self.current.seed = value as u64))
            }
            vr::INTEGRATOR => Some(match value {
                1 => {
                    self.step.method = Method::Rk4;
                    Ok(())
                }
                2 => {
                    self.step.method = Method::Dopri5;
                    Ok(())
                }
                other => Err(ModelError::error(format!(
                    "integrator = {other}: not an integrator code (1 rk4, 2 dopri5)"
                ))),
            }),
            _ => None,
        }
    }

    /// Checks a set that came from outside (a deserialised FMU state).
    pub fn validate(&self) -> Result<(), String> {
        self.vehicle
            .validate()
            .and(self.current.validate())
            .and(self.step.validate())
            .map_err(|e| e.to_string())?;
        if self.step.atol != atol_of(self.step.rtol) {
            return Err(format!(
                "atol {} does not go with rtol {}",
                self.step.atol, self.step.rtol
            ));
        }
        Ok(())
    }
}

/// A model whose settings hold the plant's parameters (AUVPlant, AUVMission).
pub trait SetsPlant {
    fn plant_parameters(&mut self) -> &mut PlantParameters;
    /// A parameter was set: what was built from the old settings is stale.
    fn parameters_changed(&mut self);
}

/// The accessor of a Real plant parameter (a block entry of the table).
pub fn get_real<M: SetsPlant>(m: &mut M, var: Var) -> Result<f64, ModelError> {
    m.plant_parameters()
        .get_real(var.vr)
        .ok_or_else(|| ModelError::no_real_value(var))
}

/// The setter of a Real plant parameter.
pub fn set_real<M: SetsPlant>(m: &mut M, var: Var, value: f64) -> Result<(), ModelError> {
    m.plant_parameters()
        .set_real(var, value)
        .unwrap_or_else(|| Err(ModelError::real_not_settable(var)))?;
    m.parameters_changed();
    Ok(())
}

/// The accessor of an Integer plant parameter.
pub fn get_integer<M: SetsPlant>(m: &mut M, var: Var) -> Result<i32, ModelError> {
    m.plant_parameters()
        .get_integer(var.vr)
        .ok_or_else(|| ModelError::no_integer_value(var))
}

/// The setter of an Integer plant parameter.
pub fn set_integer<M: SetsPlant>(m: &mut M, var: Var, value: i32) -> Result<(), ModelError> {
    m.plant_parameters()
        .set_integer(var, value)
        .unwrap_or_else(|| Err(ModelError::not_settable(var)))?;
    m.parameters_changed();
    Ok(())
}
