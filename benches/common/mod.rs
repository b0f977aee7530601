//! The operating point the native benchmarks and `examples/step_cost.rs` share, so that a
//! criterion time and an instruction count are of the same step: the default vehicle trimmed
//! at 4 kn, 60 m deep, rudders at 0.05 rad, in a current of (0.1, 0.05, 0) m/s.
//!
//! Included by path (`mod common;`, `#[path]` from the example): a folder, so that cargo
//! does not take it for a benchmark of its own.

// Each program uses a part of it.
#![allow(dead_code)]

use auv_fmu::control::References;
use auv_fmu::guidance::{Lawnmower, TrackReference};
use auv_fmu::mission::MissionConfig;
use auv_fmu::{trim, Controls, Plant, State, Trim, VehicleParams, KNOT_MPS};
use nalgebra::Vector3;

/// The default plant at its trim and the commands and current the steps are taken with.
pub struct OperatingPoint {
    pub plant: Plant,
    /// Trim speed, m/s (4 kn).
    pub speed: f64,
    pub trim: Trim,
    /// The trimmed state at 60 m depth, heading 0.3 rad.
    pub deep: State,
    /// The trim's commands with both rudders at 0.05 rad.
    pub controls: Controls,
    /// Current in the world frame, m/s.
    pub current: Vector3<f64>,
}

pub fn operating_point() -> OperatingPoint {
    let plant = Plant::new(VehicleParams::default()).expect("default plant");
    let speed = 4.0 * KNOT_MPS;
    let trim = trim(&plant, speed).expect("trim");
    let deep = trim.state([0.0, 0.0, 60.0], 0.3);
    let controls = Controls {
        delta_r1: 0.05,
        delta_r2: 0.05,
        ..trim.controls()
    };
    OperatingPoint {
        plant,
        speed,
        trim,
        deep,
        controls,
        current: Vector3::new(0.1, 0.05, 0.0),
    }
}

/// References a little off a measurement at the operating point (1 m deeper, 1.5 m
/// cross-track), so that every loop of the autopilot does real work.
pub fn off_references(speed: f64) -> References {
    References {
        z: 61.0,
        u: speed,
        phi: 0.0,
        track: TrackReference {
            cross_track: 1.5,
            cross_track_rate: 0.0,
            course: 0.0,
            course_rate: 0.0,
        },
    }
}

/// The standard survey geometry with 30 legs instead of 6 (longer than an hour), cut at
/// `max_time` s: every control step up to it is a real one.
pub fn long_survey(max_time: f64) -> MissionConfig {
    MissionConfig {
        survey: Lawnmower {
            legs: 30,
            ..Lawnmower::default()
        },
        max_time,
        ..MissionConfig::default()
    }
}
