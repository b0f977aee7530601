//! The command-line outputs keep their documented shape.

use auv_fmu::cli::{simulate, trim_json, OpenLoopRun, SpeedArg, CSV_HEADER};
use auv_fmu::{CurrentParams, VehicleParams};

#[test]
fn trim_json_has_exactly_the_documented_keys() {
    let text = trim_json(&VehicleParams::default(), SpeedArg::Knots(4.0)).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort();
    let mut expected = vec![
        "speed_mps",
        "u",
        "v",
        "w",
        "p",
        "q",
        "r",
        "phi_deg",
        "theta_deg",
        "psi_deg",
        "alpha_deg",
        "beta_deg",
        "n_rpm",
        "delta_s_deg",
        "delta_r_deg",
        "residual",
        "iterations",
    ];
    expected.sort();
    assert_eq!(keys, expected);
    assert!((v["speed_mps"].as_f64().unwrap() - 2.057_777_777_777_778).abs() < 1e-12);
}

#[test]
fn simulate_writes_a_header_with_units_and_one_row_per_sample() {
    let run = OpenLoopRun {
        from_trim: true,
        speed: SpeedArg::Knots(4.0),
        duration: 2.0,
        stern_deg: 0.0,
        rudder_deg: 5.0,
        diff_stern_deg: 0.0,
        rpm_step: 0.0,
        step_at: 1.0,
        current: CurrentParams::default(),
        output_dt: 0.5,
        h: 0.01,
        depth: None,
    };
    let csv = simulate(&VehicleParams::default(), &run).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], CSV_HEADER);
    assert!(CSV_HEADER
        .split(',')
        .all(|c| c.contains('[') && c.ends_with(']')));
    assert_eq!(lines.len(), 1 + 5);
    let last: Vec<f64> = lines[5].split(',').map(|x| x.parse().unwrap()).collect();
    assert_eq!(last[0], 2.0);
    // The rudder step applied from t = 1 s: delta_r1 is trim + 5 deg.
    assert!(last[19] > 4.9f64.to_radians());
}

#[test]
fn a_step_between_samples_starts_at_its_own_time() {
    let run = |step_at: f64, output_dt: f64| {
        let r = OpenLoopRun {
            from_trim: true,
            speed: SpeedArg::Knots(4.0),
            duration: 2.0,
            stern_deg: 0.0,
            rudder_deg: 5.0,
            diff_stern_deg: 0.0,
            rpm_step: 0.0,
            step_at,
            current: CurrentParams::default(),
            output_dt,
            h: 0.01,
            depth: None,
        };
        let csv = simulate(&VehicleParams::default(), &r).unwrap();
        let last: Vec<f64> = csv
            .lines()
            .last()
            .unwrap()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        last[6] // psi at t = 2 s
    };
    // Sampled every 0.5 s or every 0.05 s, a step at 0.75 s gives the same heading at 2 s.
    let coarse = run(0.75, 0.5);
    let fine = run(0.75, 0.05);
    assert!((coarse - fine).abs() < 1e-9, "{coarse} vs {fine}");
    assert!(
        (coarse - run(1.0, 0.5)).abs() > 1e-4,
        "the step time matters"
    );
}

#[test]
fn the_profile_flag_and_the_profile_file_give_the_same_vehicle() {
    // `auv-fmu --profile remus100` and `--params profiles/remus100.toml` (the binary, as a
    // user runs it): the same trim, and one that is not the paper's.
    let bin = env!("CARGO_BIN_EXE_auv-fmu");
    let run = |args: &[&str]| {
        let out = std::process::Command::new(bin).args(args).output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()["n_rpm"]
            .as_f64()
            .unwrap()
    };
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/profiles/remus100.toml");
    let named = run(&["--profile", "remus100", "trim", "--knots", "4", "--json"]);
    let from_file = run(&["--params", file, "trim", "--knots", "4", "--json"]);
    let paper = run(&["--profile", "paper", "trim", "--knots", "4", "--json"]);
    assert_eq!(named, from_file);
    assert!((paper - 1413.07).abs() < 0.01 && (named - paper).abs() > 300.0);
    let bad = std::process::Command::new(bin)
        .args(["--profile", "nope", "trim"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("known: paper, remus100"));
}

/// The issue's first observation: released at rest with no thrust, the positively buoyant
/// vehicle rose at 0.16 m/s and was 97 m above the sea after 600 s. With the free surface (on
/// by default) and the default start at rest (floating, MODEL.md 12), it stays afloat.
#[test]
fn released_at_rest_it_floats_instead_of_rising_out_of_the_sea() {
    let run = OpenLoopRun {
        from_trim: false,
        speed: SpeedArg::Knots(4.0),
        duration: 600.0,
        stern_deg: 0.0,
        rudder_deg: 0.0,
        diff_stern_deg: 0.0,
        rpm_step: 0.0,
        step_at: 0.0,
        current: CurrentParams::default(),
        output_dt: 1.0,
        h: 0.01,
        depth: None,
    };
    let csv = simulate(&VehicleParams::default(), &run).unwrap();
    let z: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .collect();
    assert_eq!(z.len(), 601);
    let (lo, hi) = z
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    // The float draft is 0.0872 m (tests/free_surface.rs); at rest there it does not move.
    assert!(lo > 0.087 && hi < 0.0875, "z between {lo} and {hi} m");
}
