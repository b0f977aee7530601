//! Runs near the free surface (MODEL.md 12) as CSV on stdout, for plotting:
//! `cargo run --release --example surface_run -- ascent|awash > run.csv`.
//! ascent: at rest from 60 m, no thrust, 900 s; awash: the 4 kn trim started at z = 0.15 m
//! with the trim commands held, 120 s.

use auv_fmu::current::{CurrentParams, OceanCurrent};
use auv_fmu::dynamics::down_in_body;
use auv_fmu::kinematics::{euler_from_quaternion, rotation_from_quaternion};
use auv_fmu::{InitialCondition, Plant, Simulator, StepConfig, VehicleParams, KNOT_MPS};
use nalgebra::Vector4;

fn main() {
    let case = std::env::args().nth(1).unwrap_or_else(|| "ascent".into());
    let plant = Plant::new(VehicleParams {
        free_surface: 1.0,
        ..VehicleParams::default()
    })
    .expect("valid");
    let trim = auv_fmu::trim(&plant, 4.0 * KNOT_MPS).expect("trim");
    let (start, controls, duration) = match case.as_str() {
        "awash" => (trim.state([0.0, 0.0, 0.15], 0.0), trim.controls(), 120.0),
        _ => (
            InitialCondition {
                position: [0.0, 0.0, 60.0],
                ..InitialCondition::default()
            }
            .to_state(),
            Default::default(),
            900.0,
        ),
    };
    let current = OceanCurrent::new(CurrentParams::default()).expect("still water");
    let mut sim =
        Simulator::new(plant.clone(), current, StepConfig::default(), start, 0.0).expect("sim");
    sim.set_controls(controls);
    let p = plant.params().clone();
    println!(
        "t,z,theta,phi,r,u_r,w_r,immersed,fin_s1,fin_s2,fin_r1,fin_r2,prop,z_fin,y_fin,thrust"
    );
    let steps = (duration / 0.1) as usize;
    for k in 0..=steps {
        let s = *sim.state();
        let q = Vector4::new(s[3], s[4], s[5], s[6]);
        let (phi, theta, _) = euler_from_quaternion(&q);
        let down = down_in_body(&rotation_from_quaternion(&q));
        let wet = plant.immersion(s[2], &down);
        let (c, _) = sim.controls().clamped(&p);
        let uu = s[7] * s[7].abs();
        let z_fin = p.Z_uuds * uu * (wet.fins[0] * c.delta_s1 + wet.fins[1] * c.delta_s2);
        let y_fin = p.Y_uudr * uu * (wet.fins[2] * c.delta_r1 + wet.fins[3] * c.delta_r2);
        let n = c.n_rpm / 60.0;
        let thrust = (p.a1 * n * n.abs() + p.a2 * n + p.a3) * wet.propeller;
        println!(
            "{:.1},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            k as f64 * 0.1,
            s[2],
            theta,
            phi,
            s[12],
            s[7],
            s[9],
            wet.volume_fraction,
            wet.fins[0],
            wet.fins[1],
            wet.fins[2],
            wet.fins[3],
            wet.propeller,
            z_fin,
            y_fin,
            thrust
        );
        if k < steps {
            sim.advance(0.1).expect("step");
        }
    }
}
