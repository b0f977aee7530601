//! The variable table of `AUVMission`: plant, autopilot and lawnmower guidance in one
//! Co-Simulation FMU, the closed loop of `auv_fmu::mission::run_mission` stepped at the
//! controller period `control_dt` whatever the communication step.
//!
//! The vehicle, current and integrator parameters are the `AUVPlant` table's own parameter
//! variables (same names, value references, units, bounds and documentation), so a robustness
//! variation is the same parameter set for both FMUs. Left out: the plant's initial state,
//! `start_at_trim`, `start_floating` and `trim_speed` (the mission starts as run_mission does:
//! at the level trim of the survey speed at the survey depth, or floating at the surface for
//! the whole profile; at the origin, heading north). The controller
//! parameters (controller, lawnmower geometry, gains) are those of `AUVAutopilot`.

use auv_autopilot_fmu::table::{
    controller_enumerations, controller_outputs, controller_parameters, mission_complete,
    mission_profile, real, with_min,
};
use auv_plant_fmu::table::{
    integrator_parameters, plant_table, vehicle_and_current_parameters, vr as plant_vr,
    INITIAL_PARAMS,
};
use fmi2::{Access, Decl, Declared, Get};
use model_description::*;

use crate::MissionModel;

/// Value references of the mission's own variables (Real unless noted); plant parameters and
/// outputs keep the plant's, controller variables the autopilot's ([`autopilot_vr`]).
pub mod vr {
    pub use auv_autopilot_fmu::table::vr::*;
    pub const CROSS_TRACK_RMSE: u32 = 303;
    pub const ENERGY: u32 = 304;
    pub const MAX_DEPTH_ERROR: u32 = 305;
    pub const CROSS_TRACK_MAX: u32 = 306;
    pub const CONTROL_DT: u32 = 315;
}

pub use auv_autopilot_fmu::table::vr as autopilot_vr;

/// Whether a plant parameter is a mission parameter (everything but the start settings).
pub fn is_mission_parameter(v: &Variable) -> bool {
    let initial = plant_vr::INITIAL..plant_vr::INITIAL + INITIAL_PARAMS.len() as u32;
    let real_start = matches!(v.kind, Kind::Real { .. })
        && (initial.contains(&v.vr) || v.vr == plant_vr::TRIM_SPEED);
    let bool_start = matches!(v.kind, Kind::Boolean)
        && (v.vr == plant_vr::START_AT_TRIM || v.vr == plant_vr::START_FLOATING);
    v.causality == Causality::Parameter && !real_start && !bool_start
}

/// The plant's parameters that the mission takes over, as the plant table declares them
/// (what the mission's own declarations must reproduce).
pub fn plant_parameters() -> impl Iterator<Item = &'static Variable> {
    plant_table()
        .variables
        .iter()
        .filter(|v| is_mission_parameter(v))
}

/// A Real output of the mission, read from the mission in progress; like every output of
/// this Co-Simulation FMU it depends on no input directly.
fn output(variable: Variable, get: Get<MissionModel, f64>) -> Decl<MissionModel> {
    Decl::unknown(variable, vec![], Access::real(get))
}

/// Every variable of AUVMission, in the order of modelDescription.xml.
fn declarations() -> Vec<Decl<MissionModel>> {
    use Causality::{Output, Parameter};
    // The plant's outputs without the trim (the mission has no trim_speed), read as AUVPlant
    // reads them; here they depend on nothing a master sets directly.
    let mut v: Vec<Decl<MissionModel>> = auv_plant_fmu::table::plant_outputs(vec![])
        .into_iter()
        .map(|d| d.depending_on(vec![]))
        .collect();
    v.extend(controller_outputs());
    v.push(output(
        real(
            "cross_track_rmse",
            vr::CROSS_TRACK_RMSE,
            Output,
            "m",
            Start::None,
            "Running RMSE of the cross-track error over the control steps so far (turns included; frozen at completion, as run_mission's)",
        ),
        |m, _| Ok(m.run()?.cross_track_rmse()),
    ));
    v.push(output(
        real(
            "cross_track_max",
            vr::CROSS_TRACK_MAX,
            Output,
            "m",
            Start::None,
            "Largest |cross_track_error| so far (frozen at completion)",
        ),
        |m, _| Ok(m.run()?.cross_track_max),
    ));
    v.push(output(
        real(
            "energy",
            vr::ENERGY,
            Output,
            "kg.m^2/s^2",
            Start::None,
            "Propulsion energy so far, J: sum of |thrust * u_r| * control_dt (frozen at completion)",
        ),
        |m, _| Ok(m.run()?.energy),
    ));
    v.push(output(
        real(
            "max_depth_error",
            vr::MAX_DEPTH_ERROR,
            Output,
            "m",
            Start::None,
            "Largest |z - lawnmower.depth| after the first 60 s of the mission (frozen at completion)",
        ),
        |m, _| Ok(m.run()?.depth_error_max_after_60s),
    ));
    v.push(Decl::unknown(
        mission_complete(
            "True once the mission is complete: mission_profile 1, the end of the last leg passed (the vehicle keeps following the last leg); 2, back at the surface (the hull breaks it; propeller stopped). The metrics are frozen from then on",
        ),
        vec![],
        Access::boolean(|m, _| Ok(m.run()?.is_complete())),
    ));
    v.extend(vehicle_and_current_parameters());
    v.extend(integrator_parameters());
    v.extend(controller_parameters());
    // The paper's survey by default (the report and the campaigns keep their numbers).
    v.push(mission_profile(1));
    let mut dt = with_min(
        real(
            "control_dt",
            vr::CONTROL_DT,
            Parameter,
            "s",
            Start::Real(0.05),
            "Controller period: the autopilot and guidance run at t0 + k control_dt, commands held in between; from 0.01 s to 0.1 s, the sample times the autopilot is designed for",
        ),
        // Below 0.01 s the sampled design finds no stable loop (measured: none at 1e-4 s).
        Some(0.01),
    );
    if let Kind::Real { max, .. } = &mut dt.kind {
        *max = Some(auv_fmu::control::MAX_SAMPLE_TIME);
    }
    v.push(Decl::new(
        dt,
        fmi2::settable_real!(|m, var| m.settings.control_dt; m.run = None),
    ));
    v
}

/// The table of `AUVMission` and the dispatch of its variables (built once).
pub fn mission_declared() -> &'static Declared<MissionModel> {
    static DECLARED: fmi2::TableCell<Declared<MissionModel>> = fmi2::TableCell::new();
    DECLARED.get_or_init(|| {
        let decls = declarations();
        // The plant's enumerations that the mission's variables use.
        let mut enumerations = controller_enumerations();
        enumerations.extend(
            plant_table()
                .enumerations
                .iter()
                .filter(|e| {
                    decls.iter().any(|d| {
                        matches!(d.variable.kind, Kind::Enumeration { type_name } if type_name == e.name)
                    })
                })
                .cloned(),
        );
        Declared::new(
            decls,
            Header {
                name: "AUVMission",
                description: "Closed-loop lawnmower survey of the REMUS-class AUV: plant, autopilot and guidance in one FMU, stepped internally at the controller period",
                provenance: model_description::provenance!(),
                capabilities: Capabilities {
                    model_exchange: false,
                    provides_directional_derivative: false,
                    ..Capabilities::FULL
                },
                default_experiment: DefaultExperiment {
                    start_time: 0.0,
                    stop_time: 800.0,
                    tolerance: 1e-6,
                    step_size: 0.1,
                },
                enumerations,
            },
        )
    })
}

/// The table of `AUVMission`.
pub fn mission_table() -> &'static ModelTable {
    &mission_declared().table
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::check_table;

    #[test]
    fn table_is_valid_and_reuses_the_plant_parameters() {
        let t = mission_table();
        check_table(t).unwrap();
        let n = plant_parameters().count();
        assert!(n > 70, "{n}");
        for p in plant_parameters() {
            let m = t.variables.iter().find(|v| v.name == p.name).unwrap();
            assert_eq!(m, p);
        }
        for name in ["x0", "z0", "start_at_trim", "start_floating", "trim_speed"] {
            assert!(t.variables.iter().all(|v| v.name != name), "{name}");
        }
    }
}
