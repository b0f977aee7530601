//! AUVMission stepped through its Model implementation gives run_mission's numbers.

use auv_fmu::control::ControllerKind;
use auv_fmu::mission::{run_mission, MissionConfig, MissionSummary};
use auv_mission_fmu::table::mission_table;
use auv_mission_fmu::MissionModel;
use fmi2::{Model, Var};

fn var(name: &str) -> Var {
    let t = mission_table();
    let (index, def) = t
        .variables
        .iter()
        .enumerate()
        .find(|(_, v)| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"));
    Var {
        index,
        vr: def.vr,
        def,
    }
}

/// Runs the FMU model with `comm` communication steps until mission_complete (or 900 s).
fn fmu_run(model: &mut MissionModel, comm: &[f64]) -> (f64, f64) {
    let mut t = 0.0;
    let mut k = 0;
    while !model.get_boolean(var("mission_complete")).unwrap() && t < 900.0 {
        let h = comm[k % comm.len()];
        model.communication_step(h).unwrap();
        t += h;
        k += 1;
    }
    (t, model.get_real(var("cross_track_rmse")).unwrap())
}

fn compare(model: &mut MissionModel, lib: &MissionSummary, tol: f64) {
    let get = |m: &mut MissionModel, n: &str| m.get_real(var(n)).unwrap();
    let rmse = get(model, "cross_track_rmse");
    assert!(
        (rmse - lib.cross_track_rmse).abs() <= tol,
        "FMU {rmse} vs run_mission {}",
        lib.cross_track_rmse
    );
    let run = model.run().unwrap();
    assert_eq!(run.steps as usize, lib.steps);
    let t = run.time_to_complete.expect("completed");
    assert!((t - lib.time_to_complete.unwrap()).abs() < 1e-9, "{t}");
    let rel = |a: f64, b: f64| (a - b).abs() <= tol.max(1e-12) * b.abs().max(1.0);
    assert!(rel(get(model, "energy"), lib.energy));
    assert!(rel(
        get(model, "max_depth_error"),
        lib.depth_error_max_after_60s
    ));
    assert!(rel(get(model, "cross_track_max"), lib.cross_track_max));
}

#[test]
fn nominal_lawnmower_gives_run_missions_rmse() {
    let lib = run_mission(&MissionConfig::default()).unwrap();
    let mut m = MissionModel::with_defaults();
    let (t, rmse) = fmu_run(&mut m, &[0.1]);
    eprintln!(
        "nominal conventional: FMU rmse {rmse:.12} m at t = {t:.2} s, run_mission {:.12} m",
        lib.cross_track_rmse
    );
    compare(&mut m, &lib, 1e-9);
    assert!(rmse <= 0.504, "the paper's bound");
}

#[test]
fn combined_case_smc_with_irregular_steps_gives_run_missions_rmse() {
    let mut cfg = MissionConfig {
        controller: ControllerKind::Smc,
        ..Default::default()
    };
    cfg.vehicle.x_g = 0.008;
    cfg.vehicle.X_uu *= 1.5;
    cfg.current.U_c0 = 0.1;
    cfg.current.beta_c = 20f64.to_radians();
    let lib = run_mission(&cfg).unwrap();

    let mut m = MissionModel::with_defaults();
    let x_uu = m.get_real(var("X_uu")).unwrap();
    for (name, value) in [
        ("x_g", 0.008),
        ("X_uu", x_uu * 1.5),
        ("current.U_c0", 0.1),
        ("current.beta_c", 20f64.to_radians()),
    ] {
        m.set_real(var(name), value).unwrap();
    }
    m.set_integer(var("controller"), 2).unwrap();
    assert_eq!(m.settings.plant.vehicle, cfg.vehicle);
    assert_eq!(m.settings.plant.current, cfg.current);
    // Communication steps that are not multiples of control_dt: the control instants and the
    // plant's grid do not move, so only round-off separates the runs.
    let (t, rmse) = fmu_run(&mut m, &[0.37, 1.0, 0.05, 2.3]);
    eprintln!(
        "combined smc: FMU rmse {rmse:.12} m at t = {t:.2} s, run_mission {:.12} m",
        lib.cross_track_rmse
    );
    compare(&mut m, &lib, 1e-9);
    assert!(rmse <= 1.632, "the paper's bound");
}
