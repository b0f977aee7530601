//! `dist/AUVPlant.fmu` through a third-party importer, the `fmi` crate's `Fmi2Import`: the
//! model description it parses, Co-Simulation against the `auv_fmu` library run in-process
//! (same code on both sides, so they agree to round-off), Model Exchange, and two instances
//! of one loaded library stepping independently.
//!
//! The FMU is `$AUV_FMU_DIST/AUVPlant.fmu` (set by `cargo xtask test`), else `../../dist`
//! relative to this package: run `cargo xtask dist` first.

use std::path::{Path, PathBuf};

use auv_fmu::{
    CurrentParams, OceanCurrent, Plant, Simulator, State, StepConfig, Trim, VehicleParams, KNOT_MPS,
};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS, InstanceME, ModelExchange};
use fmi::fmi2::schema::{Causality, Fmi2ModelDescription};
use fmi::traits::FmiImport;
use fmi::EventFlags;

/// Communication step, s.
const DT: f64 = 0.1;
/// Communication steps to t = 20 s.
const STEPS: usize = 200;
/// The rudder step starts with the step that begins at t = 5 s.
const RUDDER_STEP_AT: usize = 50;
/// The rudder step, on both rudders, rad.
const RUDDER_STEP: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// FMU and library run the same code: they must agree to round-off.
const TOLERANCE: f64 = 1e-12;

fn fmu_path() -> PathBuf {
    let dist = std::env::var_os("AUV_FMU_DIST")
        .filter(|d| !d.is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../dist"));
    let fmu = dist.join("AUVPlant.fmu");
    assert!(
        fmu.is_file(),
        "{} not found: run `cargo xtask dist` first",
        fmu.display()
    );
    fmu
}

fn import() -> Fmi2Import {
    let path = fmu_path();
    fmi::import::from_path::<Fmi2Import>(&path)
        .unwrap_or_else(|e| panic!("fmi could not import {}: {e}", path.display()))
}

/// The value references the tests use, looked up by name in the parsed model description.
struct Vrs {
    commands: [u32; 5], // n_prop, delta_s1, delta_s2, delta_r1, delta_r2
    track: [u32; 4],    // x, y, z, psi
    trim: [u32; 3],     // trim.n_prop, trim.delta_s, trim.delta_r
    trim_speed: u32,
}

fn vr(md: &Fmi2ModelDescription, name: &str) -> u32 {
    md.model_variable_by_name(name)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .value_reference
}

impl Vrs {
    fn of(md: &Fmi2ModelDescription) -> Vrs {
        let names = |n: &[&str]| n.iter().map(|n| vr(md, n)).collect::<Vec<_>>();
        Vrs {
            commands: names(&["n_prop", "delta_s1", "delta_s2", "delta_r1", "delta_r2"])
                .try_into()
                .unwrap(),
            track: names(&["x", "y", "z", "psi"]).try_into().unwrap(),
            trim: names(&["trim.n_prop", "trim.delta_s", "trim.delta_r"])
                .try_into()
                .unwrap(),
            trim_speed: vr(md, "trim_speed"),
        }
    }
}

/// The commands held over communication step `k`: the trim, plus the rudder step from
/// t = 5 s on if `rudder_step`. Both the FMU master and the library run use this.
fn commands(trim: [f64; 3], k: usize, rudder_step: bool) -> [f64; 5] {
    let [n, ds, dr] = trim;
    let dr = if rudder_step && k >= RUDDER_STEP_AT {
        dr + RUDDER_STEP
    } else {
        dr
    };
    [n, ds, ds, dr, dr]
}

fn controls(c: [f64; 5]) -> auv_fmu::Controls {
    auv_fmu::Controls {
        n_rpm: c[0],
        delta_s1: c[1],
        delta_s2: c[2],
        delta_r1: c[3],
        delta_r2: c[4],
    }
}

/// Start depth of the trimmed runs, m: deep water (the free surface, on by default, acts only
/// above 0.73 m; model note 12). Setting z0 switches the FMU's floating start off.
const DEPTH_M: f64 = 50.0;

/// The FMU's default vehicle, trimmed at the default trim_speed (4 kn), in the library.
fn library_trim() -> (Plant, Trim) {
    let plant = Plant::new(VehicleParams::default()).expect("default vehicle");
    let trim = auv_fmu::trim(&plant, 4.0 * KNOT_MPS).expect("trim at 4 kn");
    (plant, trim)
}

/// The same experiment in-process: start at trim at the origin heading north, RK4 h = 0.01.
fn library_simulator() -> (Simulator, Trim) {
    let (plant, trim) = library_trim();
    let current = OceanCurrent::new(CurrentParams::default()).expect("no current");
    let sim = Simulator::new(
        plant,
        current,
        StepConfig::default(),
        trim.state([0.0, 0.0, DEPTH_M], 0.0),
        0.0,
    )
    .expect("simulator");
    (sim, trim)
}

fn library_track(sim: &Simulator) -> [f64; 4] {
    let o = sim.outputs();
    [o.position[0], o.position[1], o.position[2], o.euler[2]]
}

/// x, y, z, psi of the library run after each communication step.
fn library_run(rudder_step: bool) -> Vec<[f64; 4]> {
    let (mut sim, trim) = library_simulator();
    let trim = [trim.n_rpm, trim.delta_s, trim.delta_r];
    (0..STEPS)
        .map(|k| {
            sim.set_controls(controls(commands(trim, k, rudder_step)));
            sim.advance(DT).expect("library step");
            library_track(&sim)
        })
        .collect()
}

/// A Co-Simulation instance initialised at t = 0 at z0 = DEPTH_M (start_at_trim, its default).
struct CsRun {
    inst: InstanceCS,
    vrs: Vrs,
    trim: [f64; 3],
}

impl CsRun {
    fn new(import: &Fmi2Import, name: &str) -> CsRun {
        let vrs = Vrs::of(import.model_description());
        let mut inst = import
            .instantiate_cs(name, false, false)
            .expect("instantiate Co-Simulation");
        inst.setup_experiment(None, 0.0, Some(STEPS as f64 * DT))
            .expect("setup experiment");
        inst.enter_initialization_mode().expect("enter init");
        inst.set_real(&[vr(import.model_description(), "z0")], &[DEPTH_M])
            .expect("set z0");
        inst.exit_initialization_mode().expect("exit init");
        let mut trim = [0.0; 3];
        inst.get_real(&vrs.trim, &mut trim).expect("get trim.*");
        CsRun { inst, vrs, trim }
    }

    fn get(&mut self, vrs: &[u32]) -> Vec<f64> {
        let mut v = vec![0.0; vrs.len()];
        self.inst.get_real(vrs, &mut v).expect("get real");
        v
    }

    fn track(&mut self) -> [f64; 4] {
        let vrs = self.vrs.track;
        self.get(&vrs).try_into().unwrap()
    }

    /// Communication step `k` (from t = k DT): set the inputs, doStep, read x y z psi.
    fn step(&mut self, k: usize, rudder_step: bool) -> [f64; 4] {
        let c = commands(self.trim, k, rudder_step);
        self.inst
            .set_real(&self.vrs.commands, &c)
            .expect("set commands");
        self.inst
            .do_step(k as f64 * DT, DT, true)
            .unwrap_or_else(|e| panic!("doStep at t = {}: {e:?}", k as f64 * DT));
        self.track()
    }
}

/// Max |a - b| over the run, with the step and variable where it is largest.
fn max_deviation(a: &[[f64; 4]], b: &[[f64; 4]]) -> (f64, usize, usize) {
    assert_eq!(a.len(), b.len());
    let mut worst = (0.0, 0, 0);
    for (k, (ra, rb)) in a.iter().zip(b).enumerate() {
        for i in 0..4 {
            let mut d = (ra[i] - rb[i]).abs();
            if i == 3 {
                // psi is wrapped to (-pi, pi]: the turn crosses +-pi at t ~ 9 s.
                d = d.min(std::f64::consts::TAU - d);
            }
            assert!(d.is_finite(), "step {k} var {i}: {} vs {}", ra[i], rb[i]);
            if d > worst.0 {
                worst = (d, k, i);
            }
        }
    }
    worst
}

/// Max |value| of variable `i` (x, y, z, psi) over a run.
fn largest(run: &[[f64; 4]], i: usize) -> f64 {
    run.iter().fold(0.0f64, |m, r| m.max(r[i].abs()))
}

fn assert_agree(what: &str, fmu: &[[f64; 4]], library: &[[f64; 4]]) {
    const NAMES: [&str; 4] = ["x", "y", "z", "psi"];
    let (d, k, i) = max_deviation(fmu, library);
    println!(
        "{what}: max |FMU - library| = {d:.3e} ({} at t = {:.1} s)",
        NAMES[i],
        (k + 1) as f64 * DT
    );
    assert!(
        d <= TOLERANCE,
        "{what}: {} at t = {:.1} s: FMU {} vs library {} (|diff| {d:.3e} > {TOLERANCE:e})",
        NAMES[i],
        (k + 1) as f64 * DT,
        fmu[k][i],
        library[k][i]
    );
}

#[test]
fn model_description_parses() {
    let import = import();
    let md = import.model_description();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "AUVPlant");
    let cs = md.co_simulation.as_ref().expect("a CoSimulation element");
    let me = md.model_exchange.as_ref().expect("a ModelExchange element");
    assert_eq!(cs.model_identifier, "AUVPlant");
    assert_eq!(me.model_identifier, "AUVPlant");
    assert_eq!(md.num_states(), 13, "13 derivatives in ModelStructure");
    let causality = |name: &str| {
        md.model_variable_by_name(name)
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .causality
            .clone()
    };
    for name in ["n_prop", "delta_s1", "delta_s2", "delta_r1", "delta_r2"] {
        assert_eq!(causality(name), Causality::Input, "{name}");
    }
    for name in [
        "x",
        "y",
        "z",
        "phi",
        "theta",
        "psi",
        "u",
        "trim.n_prop",
        "trim.delta_s",
        "trim.delta_r",
    ] {
        assert_eq!(causality(name), Causality::Output, "{name}");
    }
    for name in ["start_at_trim", "trim_speed"] {
        assert_eq!(causality(name), Causality::Parameter, "{name}");
    }
    assert!(md.model_variable_by_name("no_such_variable").is_err());
}

#[test]
fn co_simulation_rudder_step_matches_library() {
    let import = import();
    let mut fmu = CsRun::new(&import, "cs");

    let (sim0, trim) = library_simulator();
    let speed = fmu.get(&[fmu.vrs.trim_speed])[0];
    assert_eq!(speed, 4.0 * KNOT_MPS, "default trim_speed is 4 kn");
    assert_eq!(
        fmu.trim,
        [trim.n_rpm, trim.delta_s, trim.delta_r],
        "trim.* of the FMU vs auv_fmu::trim"
    );
    assert_eq!(fmu.track(), library_track(&sim0), "initial x y z psi");

    let fmu_run: Vec<[f64; 4]> = (0..STEPS).map(|k| fmu.step(k, true)).collect();
    let library = library_run(true);
    assert_agree("rudder step", &fmu_run, &library);

    // Not vacuous: (nearly) straight and level at trim speed before the step, turning after
    // it. The trim is not held exactly (it drifts by ~1e-4 over 20 s from round-off).
    let before = fmu_run[RUDDER_STEP_AT - 1];
    assert!(
        (before[0] - 5.0 * trim.speed).abs() < 1e-6
            && before[1].abs() < 1e-3
            && (before[2] - DEPTH_M).abs() < 1e-3
            && before[3].abs() < 1e-3,
        "at t = 5 s the vehicle should still be on trim: {before:?}"
    );
    let (y, psi) = (largest(&fmu_run, 1), largest(&fmu_run, 3));
    assert!(
        y > 1.0 && psi > 1.0,
        "a 5 deg rudder step should turn the vehicle: max |y| = {y} m, max |psi| = {psi} rad"
    );
    fmu.inst.terminate().expect("terminate");
}

#[test]
fn two_instances_step_independently() {
    let import = import();
    // Both instances come from one import, so they share the one loaded library.
    let mut turning = CsRun::new(&import, "turning");
    let mut straight = CsRun::new(&import, "straight");
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for k in 0..STEPS {
        a.push(turning.step(k, true));
        b.push(straight.step(k, false));
    }
    assert_agree("interleaved, rudder step", &a, &library_run(true));
    assert_agree("interleaved, trim only", &b, &library_run(false));
    let (psi_a, psi_b) = (largest(&a, 3), largest(&b, 3));
    assert!(
        psi_a > 1.0 && psi_b < 1e-3,
        "the instances did not follow their own commands: max |psi| = {psi_a} rad (rudder step), {psi_b} rad (trim only)"
    );
}

#[test]
fn model_exchange_states_and_derivatives() {
    let import = import();
    let md = import.model_description();
    let vrs = Vrs::of(md);
    let nx = md.num_states();
    let mut inst: InstanceME = import
        .instantiate_me("me", false, false)
        .expect("instantiate Model Exchange");
    inst.setup_experiment(None, 0.0, None)
        .expect("setup experiment");
    inst.enter_initialization_mode().expect("enter init");
    inst.set_real(&[vr(md, "z0")], &[DEPTH_M]).expect("set z0");
    inst.exit_initialization_mode().expect("exit init");
    for i in 0.. {
        assert!(i < 10, "event iteration does not converge");
        let mut flags = EventFlags::default();
        inst.new_discrete_states(&mut flags)
            .expect("new discrete states");
        assert!(!flags.terminate_simulation);
        if !flags.discrete_states_need_update {
            break;
        }
    }
    inst.enter_continuous_time_mode()
        .expect("enter continuous time");

    let mut trim = [0.0; 3];
    inst.get_real(&vrs.trim, &mut trim).expect("get trim.*");
    let (_, lib_trim) = library_trim();
    assert_eq!(trim, [lib_trim.n_rpm, lib_trim.delta_s, lib_trim.delta_r]);

    let mut x = vec![0.0; nx];
    inst.get_continuous_states(&mut x).expect("get states");
    assert_eq!(x.len(), 13);
    assert_eq!(
        x,
        lib_trim.state([0.0, 0.0, DEPTH_M], 0.0).as_slice(),
        "states at start are the trim"
    );

    // At trim with the trim commands, the accelerations vanish.
    let c = commands(trim, 0, false);
    inst.set_real(&vrs.commands, &c).expect("set commands");
    let mut dx = vec![0.0; nx];
    inst.get_derivatives(&mut dx).expect("get derivatives");
    assert!(dx.iter().all(|d| d.is_finite()), "{dx:?}");
    let accel = dx[7..].iter().fold(0.0f64, |m, d| m.max(d.abs()));
    assert!(accel < 1e-9, "accelerations at trim: {:?}", &dx[7..]);
    assert!(
        (dx[0] - lib_trim.speed).abs() < 1e-6,
        "x' = {} at trim (level flight at {} m/s)",
        dx[0],
        lib_trim.speed
    );

    // Explicit Euler with the rudder step held, against the library's derivative.
    let (mut sim, _) = library_simulator();
    let c = commands(trim, RUDDER_STEP_AT, true);
    inst.set_real(&vrs.commands, &c).expect("set commands");
    sim.set_controls(controls(c));
    let h = 0.01;
    for i in 1..=100 {
        inst.get_derivatives(&mut dx).expect("get derivatives");
        sim.set_state(State::from_column_slice(&x));
        let lib_dx = sim.derivative();
        for (j, (d, l)) in dx.iter().zip(lib_dx.iter()).enumerate() {
            assert!(
                (d - l).abs() <= TOLERANCE * (1.0 + l.abs()),
                "step {i}: der state {j}: FMU {d} vs library {l}"
            );
        }
        for (xi, di) in x.iter_mut().zip(&dx) {
            *xi += h * di;
        }
        inst.set_time(i as f64 * h).expect("set time");
        inst.set_continuous_states(&x).expect("set states");
        let (mut event, mut stop) = (false, false);
        inst.completed_integrator_step(true, &mut event, &mut stop)
            .expect("completed integrator step");
        assert!(!event && !stop);
    }
    assert!(
        x[12].abs() > 1e-3,
        "the rudder should have built up a yaw rate: r = {}",
        x[12]
    );
    inst.terminate().expect("terminate");
}
