//! The shortcuts of the hot path (issue 13) change no number: the outputs a simulator keeps
//! between changes and the checkpoint that undoes an advance, each checked against the same
//! quantity computed from scratch or kept by a full copy.

use auv_fmu::current::CurrentParams;
use auv_fmu::{
    trim, Controls, OceanCurrent, Outputs, Plant, Simulator, State, StepConfig, VehicleParams,
    KNOT_MPS,
};
use nalgebra::Vector3;

fn simulator(current: CurrentParams, z: f64) -> (Simulator, Controls) {
    let plant = Plant::new(VehicleParams::default()).unwrap();
    let t = trim(&plant, 4.0 * KNOT_MPS).unwrap();
    let start = t.state([0.0, 0.0, z], 0.3);
    let sim = Simulator::new(
        plant,
        OceanCurrent::new(current).unwrap(),
        StepConfig::default(),
        start,
        0.0,
    )
    .unwrap();
    let controls = Controls {
        delta_r1: 0.1,
        delta_r2: 0.1,
        ..t.controls()
    };
    (sim, controls)
}

/// What the outputs are, from the state and the current alone.
fn fresh(sim: &Simulator) -> Outputs {
    Outputs::of(sim.state(), &sim.current_ned(), sim.current().speed())
}

#[test]
fn outputs_follow_every_change_of_state_and_current() {
    let (mut sim, controls) = simulator(CurrentParams::paper_scenario(), 30.0);
    sim.set_controls(controls);
    assert_eq!(sim.outputs(), fresh(&sim));
    sim.advance(0.37).unwrap();
    assert_eq!(sim.outputs(), fresh(&sim));
    // Read twice: the second read is the kept one, and still right.
    assert_eq!(sim.outputs(), fresh(&sim));
    sim.set_current_input(Vector3::new(0.4, -0.2, 0.05));
    assert_eq!(sim.outputs(), fresh(&sim));
    // The same input again (the FMUs pass their inputs before every read).
    sim.set_current_input(Vector3::new(0.4, -0.2, 0.05));
    assert_eq!(sim.outputs(), fresh(&sim));
    sim.set_model_current_speed(0.9);
    assert_eq!(sim.outputs(), fresh(&sim));
    let mut s: State = *sim.state();
    s[9] += 0.3;
    s[12] -= 0.1;
    sim.set_state(s);
    assert_eq!(sim.outputs(), fresh(&sim));
    assert_eq!(sim.outputs().nu_r[2], s[9]);
}

#[test]
fn a_checkpoint_undoes_an_advance_also_with_a_noisy_current() {
    for sigma in [0.0, 0.05] {
        let (mut sim, controls) = simulator(
            CurrentParams {
                sigma,
                seed: 7,
                ..CurrentParams::paper_scenario()
            },
            30.0,
        );
        sim.set_controls(controls);
        sim.advance(1.005).unwrap();
        let copy = sim.clone();
        let before = copy.outputs();
        let cp = sim.checkpoint();
        sim.advance(2.5).unwrap();
        assert_ne!(sim.state(), copy.state());
        // Outputs read after the advance must not survive the restore.
        assert_ne!(sim.outputs(), before);
        sim.restore(cp);
        assert_eq!(sim, copy, "sigma {sigma}");
        assert_eq!(sim.outputs(), before);
        // The noise stream is back where it was too: both go on the same way.
        let mut again = copy.clone();
        sim.advance(2.5).unwrap();
        again.advance(2.5).unwrap();
        assert_eq!(sim.state(), again.state(), "sigma {sigma}");
        assert_eq!(sim.current().speed(), again.current().speed());
    }
}
