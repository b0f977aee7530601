//! Level flight: the trim numbers, the equilibrium, and its open-loop instability.

mod common;

use auv_fmu::kinematics::{euler_from_quaternion, quaternion_from_euler};
use auv_fmu::linearize::linearize;
use auv_fmu::{EulerState, Plant, State, VehicleParams, KNOT_MPS};
use common::*;
use nalgebra::Vector4;

/// Quaternion simulation state -> Euler state, for comparing with the linearisation.
fn to_euler(s: &State) -> EulerState {
    let (phi, theta, psi) = euler_from_quaternion(&Vector4::new(s[3], s[4], s[5], s[6]));
    let mut e = EulerState::zeros();
    e.fixed_rows_mut::<3>(0).copy_from(&s.fixed_rows::<3>(0));
    e[3] = phi;
    e[4] = theta;
    e[5] = psi;
    e.fixed_rows_mut::<6>(6).copy_from(&s.fixed_rows::<6>(7));
    e
}

fn from_euler(e: &EulerState) -> State {
    let q = quaternion_from_euler(e[3], e[4], e[5]);
    let mut s = State::zeros();
    s.fixed_rows_mut::<3>(0).copy_from(&e.fixed_rows::<3>(0));
    s.fixed_rows_mut::<4>(3).copy_from(&q);
    s.fixed_rows_mut::<6>(7).copy_from(&e.fixed_rows::<6>(6));
    s
}

#[test]
fn trim_at_4_knots_matches_the_fitted_and_published_values() {
    let plant = default_plant();
    let t = trim_4kn(&plant);
    // MODEL.md 6: a1 and b1 were fitted to n = 1413 rpm and phi = -2.5941 deg.
    assert!((t.n_rpm - 1413.0).abs() <= 2.0, "n = {} rpm", t.n_rpm);
    assert!(
        (t.phi.to_degrees() + 2.594).abs() <= 0.01,
        "phi = {} deg",
        t.phi.to_degrees()
    );
    // Independent check of the whole pitch plane: the paper's delta_s = -1.2648 deg.
    assert!(
        (t.delta_s.to_degrees() + 1.2648).abs() <= 0.01,
        "delta_s = {} deg",
        t.delta_s.to_degrees()
    );
    assert!(t.residual <= auv_fmu::trim::TRIM_TOLERANCE * 1e3);
    assert!(t.iterations >= 1);
}

#[test]
fn trim_is_an_exact_equilibrium_for_five_seconds() {
    let plant = default_plant();
    let t = trim_4kn(&plant);
    let x0 = t.state([0.0, 0.0, 60.0], 0.0);
    let mut sim = simulator(plant, rk4(0.01), x0);
    sim.set_controls(t.controls());
    let v = t.velocity();
    for _ in 0..500 {
        sim.advance(0.01).unwrap();
        let o = sim.outputs();
        for (got, want) in o.nu_r.iter().zip([v[0], v[1], v[2], 0.0, 0.0, 0.0]) {
            assert!(
                (got - want).abs() <= 1e-8,
                "velocity drifted: {got} vs {want}"
            );
        }
        for (got, want) in o.euler.iter().zip([t.phi, t.theta, 0.0]) {
            assert!((got - want).abs() <= 1e-8, "angle drifted: {got} vs {want}");
        }
        assert!(
            (o.position[2] - 60.0).abs() <= 1e-8,
            "depth drifted: {}",
            o.position[2]
        );
    }
}

#[test]
fn perturbation_grows_at_the_linearisations_unstable_rate() {
    let plant = default_plant();
    let t = trim_4kn(&plant);
    let lin = linearize(&plant, &t);
    let (lambda, mode) = lin.most_unstable_real_mode().expect("a real unstable mode");
    assert!(
        lambda > 0.0,
        "MODEL.md 8: the trim is open-loop unstable, got {lambda}"
    );

    let mut base = t.euler_state(0.0);
    base[2] = DEEP_M;
    let eps = 1e-9;
    let run = |x0: EulerState, seconds: usize| -> Vec<EulerState> {
        let mut sim = simulator(plant.clone(), rk4(0.01), from_euler(&x0));
        sim.set_controls(t.controls());
        let mut out = vec![];
        for _ in 0..seconds {
            sim.advance(1.0).unwrap();
            out.push(to_euler(sim.state()));
        }
        out
    };
    let reference = run(base, 8);
    let perturbed = run(base + mode * eps, 8);
    let size = |k: usize| (perturbed[k] - reference[k]).norm();
    // Between 3 s and 8 s the mode has grown ~1000-fold yet stays ~1e-6: still linear.
    let (a, b) = (2, 7); // t = 3 s and t = 8 s
    let measured = (size(b) / size(a)).ln() / (b - a) as f64;
    let rel = (measured - lambda).abs() / lambda;
    assert!(
        rel <= 0.02,
        "growth {measured:.5} 1/s vs eigenvalue {lambda:.5} 1/s ({:.2} %)",
        rel * 100.0
    );
}

#[test]
fn infeasible_and_invalid_speeds_give_clear_errors() {
    let plant = default_plant();
    let err = auv_fmu::trim(&plant, 10.0).unwrap_err().to_string();
    assert!(err.contains("rpm_limit"), "{err}");
    let err = auv_fmu::trim(&plant, -1.0).unwrap_err().to_string();
    assert!(err.contains("speed"), "{err}");
    let err = auv_fmu::trim(&plant, f64::NAN).unwrap_err().to_string();
    assert!(err.contains("finite"), "{err}");
}

#[test]
fn trim_exists_over_the_operating_range() {
    let plant = default_plant();
    let mut last_rpm = 0.0;
    for knots in [1.0, 2.0, 3.0, 4.0, 5.0] {
        let t = auv_fmu::trim(&plant, knots * KNOT_MPS).unwrap();
        assert!(t.n_rpm > last_rpm, "rpm must grow with speed");
        last_rpm = t.n_rpm;
    }
}

#[test]
fn forward_cg_needs_more_nose_up_stern() {
    let nominal = trim_4kn(&default_plant());
    let forward = Plant::new(VehicleParams {
        x_g: 0.008,
        ..VehicleParams::default()
    })
    .unwrap();
    let t = trim_4kn(&forward);
    assert!(
        t.delta_s < nominal.delta_s,
        "x_g = +8 mm: delta_s {} deg should be below nominal {} deg",
        t.delta_s.to_degrees(),
        nominal.delta_s.to_degrees()
    );
}
