//! Runs N steps of one hot loop, for instruction counts under callgrind:
//! `valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/step_cost
//! <case> <n>`. `benchmarks/run_all.py` runs each case at two N and divides the difference of
//! the two totals by the difference of the N, so the set-up (trim, FMU-free construction, the
//! process itself) cancels and the number is the cost of one step. Instruction counts do not
//! move with the machine's load, so a regression shows where a timing would drown in noise.
//!
//! Cases (the same states and commands as `benches/plant.rs` and `benches/mission.rs`):
//! - `rk4`: one bare RK4 step of 0.01 s of the plant, deep (60 m), commands clamped once;
//! - `rk4-held`: the same with the commands' forces worked out once per step
//!   ([`Plant::hold`], what `Simulator` does);
//! - `derivative`: one [`Plant::derivative`] at 60 m (clamp, hold and the derivative: the
//!   criterion `plant derivative`);
//! - `derivative-held`: one [`Plant::derivative_held`] at 60 m, the commands held once
//!   outside the loop (one RK4 stage);
//! - `baseline`: the bare linear 13-state RK4 step of the plant benchmark;
//! - `advance-deep`: `Simulator::advance(0.01)` at 60 m (the FMU's do_step physics);
//! - `advance-surface`: `Simulator::advance(0.01)` from rest with the CB at z = 0 (awash, no
//!   thrust: the hull's station quadrature in every stage);
//! - `advance-float`: the same at rest at the float equilibrium (the CLI's and AUVPlant's
//!   default start: about 30 of the 56 hull stations cut by the water plane);
//! - `autopilot`: one `Autopilot::step` (conventional) on a fixed measurement;
//! - `mission`: one AUVMission control step of 0.05 s (N control steps of the standard survey).

use std::hint::black_box;

use auv_fmu::control::{Autopilot, ControllerKind, Gains};
use auv_fmu::float::float_equilibrium;
use auv_fmu::integrate::rk4_step;
use auv_fmu::mission::{run_mission, MissionConfig};
use auv_fmu::{Controls, InitialCondition, OceanCurrent, Simulator, State, StepConfig};
use nalgebra::SMatrix;

#[path = "../benches/common/mod.rs"]
mod common;

fn main() {
    let mut args = std::env::args().skip(1);
    let case = args.next().unwrap_or_default();
    let n: usize = args
        .next()
        .and_then(|s| s.parse().ok())
        .expect("usage: step_cost <case> <n>");
    let common::OperatingPoint {
        plant,
        speed,
        trim: t,
        deep,
        controls,
        current,
    } = common::operating_point();
    let simulator = |start: State, controls: Controls| {
        let mut sim = Simulator::new(
            plant.clone(),
            OceanCurrent::new(Default::default()).expect("still water"),
            StepConfig::default(),
            start,
            0.0,
        )
        .expect("simulator");
        sim.set_controls(controls);
        sim
    };
    match case.as_str() {
        "rk4" => {
            let (within, _) = controls.clamped(plant.params());
            let mut x = deep;
            for _ in 0..n {
                // The same start every step, as in the criterion benchmark; black_box keeps
                // the loop from being folded.
                x = black_box(rk4_step(
                    |s: &State| plant.derivative_within_limits(s, &within, &current),
                    black_box(&deep),
                    0.01,
                ));
            }
            black_box(x);
        }
        "rk4-held" => {
            let (within, _) = controls.clamped(plant.params());
            let mut x = deep;
            for _ in 0..n {
                let held = plant.hold(black_box(&within));
                x = black_box(rk4_step(
                    |s: &State| plant.derivative_held(s, &held, &current),
                    black_box(&deep),
                    0.01,
                ));
            }
            black_box(x);
        }
        "derivative" => {
            for _ in 0..n {
                black_box(plant.derivative(
                    black_box(&deep),
                    black_box(&controls),
                    black_box(&current),
                ));
            }
        }
        "derivative-held" => {
            let (within, _) = controls.clamped(plant.params());
            let held = plant.hold(&within);
            for _ in 0..n {
                black_box(plant.derivative_held(
                    black_box(&deep),
                    black_box(&held),
                    black_box(&current),
                ));
            }
        }
        "baseline" => {
            let a = SMatrix::<f64, 13, 13>::from_fn(|i, j| {
                if i == j {
                    -1.0
                } else {
                    0.01 * (i as f64 - j as f64)
                }
            });
            let mut x = deep;
            for _ in 0..n {
                x = black_box(rk4_step(|s: &State| a * s, black_box(&deep), 0.01));
            }
            black_box(x);
        }
        "advance-deep" => {
            let mut sim = simulator(deep, t.controls());
            for _ in 0..n {
                sim.advance(0.01).expect("deep step");
            }
            black_box(sim.state());
        }
        "advance-surface" => {
            // At rest with the CB at the surface: the vehicle bobs up to its float.
            let start = InitialCondition::default().to_state();
            let mut sim = simulator(start, Controls::default());
            for _ in 0..n {
                sim.advance(0.01).expect("surface step");
            }
            black_box(sim.state());
        }
        "advance-float" => {
            let start = float_equilibrium(&plant)
                .expect("float")
                .state(0.0, 0.0, 0.0);
            let mut sim = simulator(start, Controls::default());
            for _ in 0..n {
                sim.advance(0.01).expect("float step");
            }
            black_box(sim.state());
        }
        "autopilot" => {
            let y = simulator(deep, controls).outputs();
            let refs = common::off_references(speed);
            let mut ap = Autopilot::new(
                ControllerKind::Conventional,
                Gains::default(),
                &plant,
                speed,
            )
            .expect("autopilot");
            ap.reset_depth_reference(60.0);
            for _ in 0..n {
                black_box(
                    ap.step(black_box(&y), black_box(&refs), 0.05)
                        .expect("step"),
                );
            }
        }
        "mission" => {
            let cfg = common::long_survey(n as f64 * MissionConfig::default().control_dt);
            let summary = run_mission(&cfg).expect("mission");
            assert_eq!(summary.steps, n, "control steps");
        }
        other => panic!("unknown case {other:?}"),
    }
}
