//! Helpers shared by the model tests.
#![allow(dead_code)]

use auv_fmu::current::{CurrentParams, OceanCurrent};
use auv_fmu::{Plant, Simulator, State, StepConfig, Trim, VehicleParams, KNOT_MPS};

/// A start depth in deep water, m: below 0.73 m no point of the hull can reach the free surface
/// (MODEL.md 12), so a run from here is the deep-water model of MODEL.md 1-8, and since z enters
/// the equations only through the surface and the seabed, the same run as from any other deep
/// depth, shifted in z.
pub const DEEP_M: f64 = 50.0;

pub fn default_plant() -> Plant {
    Plant::new(VehicleParams::default()).expect("defaults are valid")
}

pub fn trim_4kn(plant: &Plant) -> Trim {
    auv_fmu::trim(plant, 4.0 * KNOT_MPS).expect("4 kn trim exists")
}

pub fn still_water() -> OceanCurrent {
    OceanCurrent::new(CurrentParams::default()).unwrap()
}

pub fn rk4(h: f64) -> StepConfig {
    StepConfig {
        h,
        ..StepConfig::default()
    }
}

pub fn simulator(plant: Plant, config: StepConfig, initial: State) -> Simulator {
    Simulator::new(plant, still_water(), config, initial, 0.0).unwrap()
}
