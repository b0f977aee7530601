//! The dynamics against analytic physics: drift in a current, the roll pendulum, the
//! hydrostatic moment of a shifted CG, the Euler singularity.

mod common;

use auv_fmu::current::{CurrentParams, OceanCurrent};
use auv_fmu::dynamics::{down_in_body, mass_matrix};
use auv_fmu::kinematics::rotation_zyx;
use auv_fmu::{Controls, InitialCondition, Plant, Simulator, VehicleParams};
use common::*;
use nalgebra::Vector6;

fn neutral() -> VehicleParams {
    let p = VehicleParams::default();
    VehicleParams { B: p.weight(), ..p }
}

#[test]
fn vehicle_at_rest_is_carried_along_by_the_current_by_the_quadratic_drag_law() {
    let p = neutral();
    let k = -p.X_uu / (p.m - p.X_udot);
    let plant = Plant::new(p).unwrap();
    let current = OceanCurrent::new(CurrentParams {
        U_c0: 0.5,
        ..CurrentParams::default()
    })
    .unwrap();
    // At rest over ground, heading north: the water passes at -0.5 m/s in body x.
    let u_r0 = -0.5;
    let initial = InitialCondition {
        nu_r: [u_r0, 0.0, 0.0, 0.0, 0.0, 0.0],
        position: [0.0, 0.0, DEEP_M],
        ..InitialCondition::default()
    };
    let mut sim = Simulator::new(plant, current, rk4(0.01), initial.to_state(), 0.0).unwrap();
    for second in 1..=2000 {
        sim.advance(1.0).unwrap();
        let t = f64::from(second);
        let ground = sim.outputs().velocity_ground[0];
        if second <= 100 {
            let u_r = u_r0 / (1.0 + k * u_r0.abs() * t);
            let expected = 0.5 + u_r;
            assert!(
                (ground - expected).abs() <= 0.1 * expected,
                "t = {t} s: ground speed {ground} vs analytic {expected}"
            );
        }
    }
    let ground = sim.outputs().velocity_ground[0];
    assert!(
        (ground - 0.5).abs() <= 0.01,
        "after 2000 s: {ground} m/s vs current 0.5 m/s"
    );
}

/// Complete elliptic integral of the first kind K(k) by the arithmetic-geometric mean.
fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k * k).sqrt());
    while (a - b).abs() > 1e-15 {
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    std::f64::consts::PI / (2.0 * a)
}

/// Times at which phi crosses zero going down, by linear interpolation.
fn roll_run(p: VehicleParams, seconds: f64) -> (Vec<f64>, Vec<f64>) {
    let initial = InitialCondition {
        euler: [20f64.to_radians(), 0.0, 0.0],
        position: [0.0, 0.0, DEEP_M],
        ..InitialCondition::default()
    };
    let mut sim = simulator(Plant::new(p).unwrap(), rk4(0.001), initial.to_state());
    let (mut crossings, mut phis) = (vec![], vec![]);
    let mut prev = (0.0, sim.outputs().euler[0]);
    while sim.time() < seconds {
        sim.advance(0.001).unwrap();
        let phi = sim.outputs().euler[0];
        phis.push(phi);
        if prev.1 > 0.0 && phi <= 0.0 {
            crossings.push(prev.0 + 0.001 * prev.1 / (prev.1 - phi));
        }
        prev = (sim.time(), phi);
    }
    (crossings, phis)
}

#[test]
fn roll_released_from_20_degrees_swings_with_the_pendulum_period_and_decays() {
    let p = neutral();
    // Small-motion roll inertia: the K row couples to sway through m z_g (mass matrix), and
    // with no sway force v' = m z_g p' / (m - Y_vdot), so I_eff = Ixx - K_pdot - (m z_g)^2/(m - Y_vdot).
    let i_eff = p.Ixx - p.K_pdot - (p.m * p.z_g).powi(2) / (p.m - p.Y_vdot);
    let stiffness = p.z_g * p.weight();
    let small = 2.0 * std::f64::consts::PI * (i_eff / stiffness).sqrt();
    // 20 deg is not small: the pendulum's exact period is 4 sqrt(I/k) K(sin(phi0/2)).
    let exact = 4.0 * (i_eff / stiffness).sqrt() * elliptic_k((10f64).to_radians().sin());
    let (crossings, phis) = roll_run(p, 12.0);
    assert!(
        crossings.len() >= 8,
        "no oscillation: {} crossings",
        crossings.len()
    );
    let periods = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let rel = (periods - exact).abs() / exact;
    assert!(
        rel <= 0.02,
        "period {periods:.4} s vs {exact:.4} s (small-angle {small:.4} s)"
    );
    let first_peak = phis[..1500].iter().cloned().fold(f64::MIN, f64::max);
    let last_peak = phis[phis.len() - 1500..]
        .iter()
        .cloned()
        .fold(f64::MIN, f64::max);
    assert!(
        last_peak < first_peak,
        "roll amplitude must decay: {first_peak} -> {last_peak}"
    );
}

#[test]
fn roll_with_the_cg_above_the_cb_capsizes() {
    let p = VehicleParams {
        z_g: -0.0192,
        ..neutral()
    };
    let (_, phis) = roll_run(p, 10.0);
    let max = phis.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        max > 90f64.to_radians(),
        "z_g < 0 must capsize, max |phi| = {max}"
    );
}

#[test]
fn forward_cg_gives_the_nose_down_moment_minus_x_g_w() {
    let p = VehicleParams {
        x_g: 0.008,
        ..neutral()
    };
    let plant = Plant::new(p.clone()).unwrap();
    let down = down_in_body(&rotation_zyx(0.0, 0.0, 0.0));
    let acc = plant.acceleration(&Vector6::zeros(), &down, &Controls::default());
    // At rest every velocity term vanishes: M nu' is the hydrostatic vector alone.
    let tau = mass_matrix(&p) * acc;
    let expected = -p.x_g * p.weight();
    assert!(
        (tau[4] - expected).abs() <= 1e-12,
        "M_HS = {} vs {expected}",
        tau[4]
    );
    for i in [0, 1, 2, 3, 5] {
        assert!(tau[i].abs() <= 1e-12, "component {i}: {}", tau[i]);
    }
}

#[test]
fn pitching_through_ninety_degrees_stays_finite() {
    let plant = default_plant();
    let initial = InitialCondition {
        euler: [0.0, 89.9f64.to_radians(), 0.3],
        nu_r: [1.0, 0.0, 0.0, 0.0, 0.5, 0.0],
        position: [0.0, 0.0, DEEP_M],
    };
    let mut sim = simulator(plant, rk4(0.01), initial.to_state());
    sim.set_controls(Controls {
        n_rpm: 1000.0,
        ..Controls::default()
    });
    for _ in 0..200 {
        sim.advance(0.01).unwrap();
        let o = sim.outputs();
        assert!(
            o.euler.iter().all(|v| v.is_finite()),
            "Euler angles at {}",
            sim.time()
        );
        assert!(o.nu_r.iter().all(|v| v.is_finite()));
    }
}
