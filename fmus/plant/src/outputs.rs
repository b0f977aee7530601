//! The plant's states and outputs by value reference, read from a running [`Simulator`]: the one
//! reader that AUVPlant and AUVMission (which reports the same outputs under the same value
//! references) share, so an output declared in the table and missing here fails the crates'
//! tests (`every_plant_output_has_a_reading`), not a master at run time.

use auv_fmu::Simulator;

use crate::table::{vr, STATES, STATE_VRS};

/// How one plant output (or state) is computed from the simulator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reading {
    /// Component `i` of the state vector (layout [`crate::table::STATES`]).
    State(usize),
    /// zyx Euler angle `i` (phi, theta, psi).
    Euler(usize),
    /// Velocity over ground, body axes, component `i` (u, v, w).
    VelocityGround(usize),
    Speed,
    Alpha,
    Beta,
    CurrentSpeed,
    ImmersedFraction,
    Altitude,
    /// Shaft power at the held commands, W.
    ShaftPower,
    /// Shaft energy since the start, J.
    ShaftEnergy,
}

impl Reading {
    /// The reading of the Real variable `v`, `None` if `v` is not a state or an output the
    /// simulator alone gives (the trim outputs need the trim: AUVPlant's own).
    pub fn of(v: u32) -> Option<Reading> {
        if let Some(i) = STATE_VRS.iter().position(|&s| s == v) {
            return Some(Reading::State(i));
        }
        Some(match v {
            vr::PHI..=vr::PSI => Reading::Euler((v - vr::PHI) as usize),
            vr::U..=vr::W => Reading::VelocityGround((v - vr::U) as usize),
            vr::SPEED => Reading::Speed,
            vr::ALPHA => Reading::Alpha,
            vr::BETA => Reading::Beta,
            vr::CURRENT_SPEED => Reading::CurrentSpeed,
            vr::IMMERSED_FRACTION => Reading::ImmersedFraction,
            vr::ALTITUDE => Reading::Altitude,
            vr::SHAFT_POWER => Reading::ShaftPower,
            vr::SHAFT_ENERGY => Reading::ShaftEnergy,
            _ => return None,
        })
    }

    /// The reading of `v` if it is an output of the plant (a state that is a local, the
    /// quaternion, is not): what a model reporting the plant's outputs may read.
    pub fn of_output(v: u32) -> Option<Reading> {
        match Reading::of(v)? {
            Reading::State(i) if !STATES[i].output => None,
            r => Some(r),
        }
    }

    /// The value at the simulator's present state and inputs.
    pub fn read(self, sim: &Simulator) -> f64 {
        match self {
            Reading::State(i) => sim.state()[i],
            Reading::Euler(i) => sim.outputs().euler[i],
            Reading::VelocityGround(i) => sim.outputs().velocity_ground[i],
            Reading::Speed => sim.outputs().speed,
            Reading::Alpha => sim.outputs().alpha,
            Reading::Beta => sim.outputs().beta,
            Reading::CurrentSpeed => sim.outputs().current_speed,
            Reading::ImmersedFraction => sim.immersion().volume_fraction,
            Reading::Altitude => sim.altitude(),
            Reading::ShaftPower => sim.shaft_power(),
            Reading::ShaftEnergy => sim.shaft_energy(),
        }
    }
}

/// The Boolean output `v` at the simulator's present state, `None` if `v` is not one.
pub fn boolean(sim: &Simulator, v: u32) -> Option<bool> {
    (v == vr::SURFACED).then(|| sim.immersion().volume_fraction < 1.0)
}

/// Whether `v` is a Boolean output of the plant.
pub fn is_boolean(v: u32) -> bool {
    v == vr::SURFACED
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::plant_table;
    use model_description::{Causality, Kind};

    /// Every Real output and state of the table has a reading (trim.* are AUVPlant's own),
    /// and every Boolean output is read here.
    #[test]
    fn every_plant_output_has_a_reading() {
        for v in &plant_table().variables {
            let state = STATE_VRS.contains(&v.vr) && matches!(v.kind, Kind::Real { .. });
            if v.causality != Causality::Output && !state {
                continue;
            }
            let output = v.causality == Causality::Output;
            match v.kind {
                Kind::Real { .. } if v.name.starts_with("trim.") => {}
                Kind::Real { .. } => {
                    assert!(Reading::of(v.vr).is_some(), "{}", v.name);
                    assert_eq!(Reading::of_output(v.vr).is_some(), output, "{}", v.name);
                }
                Kind::Boolean => assert!(is_boolean(v.vr), "{}", v.name),
                _ => panic!("{}: an output of a kind nobody reads", v.name),
            }
        }
    }
}
