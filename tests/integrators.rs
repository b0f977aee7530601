//! RK4's order of convergence and the adaptive integrator's tolerance, on the full model.

mod common;

use auv_fmu::{Controls, Method, Plant, State, StepConfig};
use common::*;

/// A brisk manoeuvre from trim: rudder and stern steps with a propeller surge, 10 s.
fn manoeuvre(plant: &Plant, config: StepConfig) -> State {
    let t = trim_4kn(plant);
    let mut sim = simulator(plant.clone(), config, t.state([0.0, 0.0, DEEP_M], 0.0));
    sim.set_controls(Controls {
        n_rpm: 1800.0,
        delta_s1: 5f64.to_radians(),
        delta_s2: 3f64.to_radians(),
        delta_r1: 10f64.to_radians(),
        delta_r2: 10f64.to_radians(),
    });
    sim.advance(10.0).unwrap();
    *sim.state()
}

#[test]
fn rk4_converges_at_fourth_order() {
    let plant = default_plant();
    let reference = manoeuvre(&plant, rk4(1e-4));
    let error = |h: f64| (manoeuvre(&plant, rk4(h)) - reference).norm();
    let (e1, e2, e3) = (error(0.04), error(0.02), error(0.01));
    for (coarse, fine) in [(e1, e2), (e2, e3)] {
        let ratio = coarse / fine;
        assert!(
            (13.0..=19.0).contains(&ratio),
            "halving h cut the error {ratio:.2}x (errors {e1:.2e} {e2:.2e} {e3:.2e})"
        );
    }
}

#[test]
fn dopri5_meets_its_tolerance() {
    let plant = default_plant();
    let reference = manoeuvre(&plant, rk4(1e-4));
    let weighted_error = |rtol: f64| {
        let config = StepConfig {
            method: Method::Dopri5,
            h: 1.0,
            rtol,
            atol: rtol * 1e-2,
        };
        let got = manoeuvre(&plant, config);
        let sum: f64 = (0..13)
            .map(|i| ((got[i] - reference[i]) / (config.atol + rtol * reference[i].abs())).powi(2))
            .sum();
        ((sum / 13.0).sqrt(), (got - reference).norm())
    };
    let (w6, e6) = weighted_error(1e-6);
    let (w8, e8) = weighted_error(1e-8);
    // The controller holds each step's local error below 1 in the same weighted RMS norm;
    // over a 10 s run (hundreds of steps, an unstable mode) the global error stays within a
    // small multiple of it, and falls in proportion with the tolerance.
    for (rtol, w) in [(1e-6, w6), (1e-8, w8)] {
        assert!(w <= 20.0, "rtol {rtol}: weighted global error {w:.2}");
    }
    assert!(
        e6 / e8 >= 30.0,
        "100x tighter tolerance cut the error only {:.1}x",
        e6 / e8
    );
}

#[test]
fn an_interval_that_is_not_a_multiple_of_h_lands_exactly_and_stays_on_the_grid() {
    let plant = default_plant();
    let t = trim_4kn(&plant);
    let x0 = t.state([0.0, 0.0, DEEP_M], 0.0);
    let controls = Controls {
        delta_r1: 5f64.to_radians(),
        delta_r2: 5f64.to_radians(),
        ..t.controls()
    };
    let run_whole = |h: f64| {
        let mut sim = simulator(plant.clone(), rk4(h), x0);
        sim.set_controls(controls);
        sim.advance(1.0).unwrap();
        *sim.state()
    };
    let whole = run_whole(0.01);
    let rk4_error = (whole - run_whole(1e-4)).norm();
    let mut pieces = simulator(plant, rk4(0.01), x0);
    pieces.set_controls(controls);
    for dt in [0.013, 0.3, 0.0005, 0.25, 0.4365] {
        pieces.advance(dt).unwrap();
    }
    assert!(
        (pieces.time() - 1.0).abs() < 1e-12,
        "time {}",
        pieces.time()
    );
    // Splitting a grid step changes the result only by RK4's local error, O(h^5): well
    // inside the method's own global error at this h.
    let diff = (pieces.state() - whole).norm();
    assert!(
        diff <= 0.1 * rk4_error,
        "split run differs by {diff:.3e}, RK4 error {rk4_error:.3e}"
    );
}

#[test]
fn an_interval_needing_absurd_step_counts_is_refused_not_run() {
    let plant = default_plant();
    let t = trim_4kn(&plant);
    let mut sim = simulator(plant, rk4(0.01), t.state([0.0, 0.0, DEEP_M], 0.0));
    let before = *sim.state();
    let err = sim.advance(1e300).unwrap_err().to_string();
    assert!(err.contains("internal steps"), "{err}");
    assert_eq!(*sim.state(), before);
    sim.advance(0.5).unwrap();
}
