//! The consistent `remus100` profile (MODEL.md 12, issue 11) against independent expectations,
//! and the paper's profile (the defaults) unchanged by the new parameters.

mod common;

use auv_fmu::dynamics::{mass_matrix, Controls, Plant};
use auv_fmu::linearize::linearize;
use auv_fmu::mission::{run_mission, MissionConfig};
use auv_fmu::profile::{self, fin_roll_damping, fin_root_radius, remus100_fin_roll_damping};
use auv_fmu::{trim, Trim, VehicleParams, KNOT_MPS};
use common::{rk4, simulator, still_water};
use nalgebra::{Vector3, Vector6};

fn remus100() -> Plant {
    Plant::new(profile::named("remus100").unwrap()).unwrap()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

fn assert_all_close(name: &str, ours: &[f64], before: &[f64], tol: f64) {
    assert_eq!(ours.len(), before.len());
    for (i, (a, b)) in ours.iter().zip(before).enumerate() {
        assert!(close(*a, *b, tol), "{name}[{i}]: {a:?} now, {b:?} before");
    }
}

fn run(plant: &Plant, t: &Trim, c: Controls, secs: f64) -> Vec<f64> {
    let mut sim = simulator(plant.clone(), rk4(0.01), t.state([0.0, 0.0, 60.0], 0.0));
    sim.set_controls(c);
    sim.advance(secs).unwrap();
    sim.state().iter().copied().collect()
}

/// Deep-water results of main 6ad7542 (before the profile parameters existed), printed with
/// `{:?}` by the same calls: the trim, a 30 s 5 deg rudder step, a 10 s mixed stern/astern
/// run and the first 120 s of the lawnmower. The defaults must reproduce them to 1e-12
/// (relative to max(|x|, 1)), the lawnmower's to 1e-9.
///
/// Why 1e-9 there: the regressor form of the derivative (issue 13) rounds differently from
/// the term-by-term sums these numbers came from. Measured (session 6), as max |a - b| /
/// max(|b|, 1): the regressor form moved the lawnmower's three numbers by at most 2.9e-11
/// (cross-track RMSE), and main's own code with every derivative multiplied by (1 + 2^-52)
/// moved them by 8.8e-11: the closed loop amplifies any rounding to ~1e-10, so that is the
/// noise floor, not an error (RK4 at h = 0.005 instead of 0.01: 3.8e-12 there, 2.3e-6 in the
/// open-loop runs). The open-loop runs and the trim moved by at most 8.3e-16 (noise floor
/// 2.5e-15) and keep 1e-12. A change of one parameter by a relative 1e-6 (X_uu) moves the
/// lawnmower by 3.9e-7 and the open-loop runs by 3.4e-6: orders above both tolerances, so
/// the test still guards the defaults.
#[test]
fn paper_profile_is_unchanged() {
    let p = common::default_plant();
    let t = common::trim_4kn(&p);
    assert_all_close(
        "trim",
        &[
            t.alpha, t.beta, t.phi, t.theta, t.n_rpm, t.delta_s, t.delta_r,
        ],
        &[
            -0.011976298621430547,
            0.0005379469620454923,
            -0.04527960758674422,
            -0.011988372691465764,
            1413.0686697868541,
            -0.02208413769783458,
            -0.0010498028192279308,
        ],
        1e-12,
    );
    let mut c = t.controls();
    c.delta_r1 += 5f64.to_radians();
    c.delta_r2 += 5f64.to_radians();
    assert_all_close(
        "rudder 5 deg, 30 s",
        &run(&p, &t, c, 30.0),
        &[
            4.6479181004993775,
            -2.0321687104782034,
            59.20444374426789,
            0.24296956214371826,
            -0.08775162597822865,
            0.009777891893021836,
            -0.9660071618718776,
            0.49011937675926154,
            0.1817315364771941,
            -0.0714749405278655,
            -0.08808095723328752,
            0.10392894583050323,
            -0.46782845305493376,
        ],
        1e-12,
    );
    let mut c = t.controls();
    c.delta_s1 += 3f64.to_radians();
    c.delta_s2 -= 2f64.to_radians();
    c.n_rpm = -900.0;
    assert_all_close(
        "mixed, 10 s",
        &run(&p, &t, c, 10.0),
        &[
            7.319176600041259,
            0.8747372178827054,
            61.12215822650379,
            0.33227847703142915,
            -0.07617913675565835,
            0.10109886287531625,
            0.9346479404936863,
            -0.23825054266159434,
            -0.07675518790837192,
            -0.11912589884690643,
            0.061455185702105404,
            -0.15745651816228193,
            0.14385657849726996,
        ],
        1e-12,
    );
    let cfg = MissionConfig {
        max_time: 120.0,
        ..MissionConfig::default()
    };
    let s = run_mission(&cfg).unwrap();
    // Re-baselined for the course-rate blend through the joins (guidance
    // COURSE_RATE_BLEND_S; the first turn starts at 97 s): before 0.008265788662745351 m,
    // 1706.551170923277 J, 0.01078498161523811 m, largest fin 0.165 rad (the turn-entry kick);
    // after 0.0086654 m, 1706.538 J, 0.0108689 m, largest fin 0.045 rad. The whole survey's
    // RMSE moved from 0.0105 to 0.0106 m (tests/closed_loop.rs; the paper's is 0.504).
    assert_all_close(
        "lawnmower 120 s",
        &[s.cross_track_rmse, s.energy, s.depth_error_max_after_60s],
        &[
            0.008665438326712117,
            1706.5381556448372,
            0.010868908884788198,
        ],
        1e-9,
    );
}

#[test]
fn profile_file_sets_the_four_consistent_choices() {
    let p = profile::named("remus100").unwrap();
    let d = VehicleParams::default();
    assert_eq!(p.fin_pair_mean, 1.0);
    assert_eq!(p.X_qq, -1.93);
    assert_eq!(p.X_qq, d.Z_qdot, "X_qq = Z_qdot (added-mass theory)");
    assert_eq!(p.prop_model, 1.0);
    assert_eq!(p.prop_reverse, 0.6);
    // The file's K_up is the strip-theory value of the paper's fins.
    assert!((p.K_up - remus100_fin_roll_damping(&p)).abs() < 1e-15);
    // Everything else is the paper's.
    for f in auv_fmu::params::FIELDS {
        if ![
            "fin_pair_mean",
            "K_up",
            "X_qq",
            "prop_model",
            "prop_reverse",
        ]
        .contains(&f.name)
        {
            assert_eq!(p.get(f.name), d.get(f.name), "{}", f.name);
        }
    }
    assert_eq!(profile::named("paper").unwrap(), d);
    let e = profile::named("remus").unwrap_err().to_string();
    assert!(e.contains("remus100") && e.contains("paper"), "{e}");
}

#[test]
fn fin_roll_damping_follows_strip_theory() {
    // One strip at radius r of a fin of lift slope L (kg/(m rad)) spread over span b gives
    // -(L/b) u p r^2 dr: a midpoint sum over the span must approach the closed form.
    let (l, r0, b) = (4.82, fin_root_radius(), 0.1);
    let n = 100_000;
    let sum: f64 = (0..n)
        .map(|k| {
            let r = r0 + (f64::from(k) + 0.5) * b / f64::from(n);
            -4.0 * (l / b) * r * r * (b / f64::from(n))
        })
        .sum();
    assert!((fin_roll_damping(l, r0, b) - sum).abs() < 1e-9);
    // The root is the Myring tail's radius at x_fin = -0.638 m: between the tail end and d/2.
    assert!(r0 > 0.03 && r0 < 0.0955, "root radius {r0}");
    let k = remus100_fin_roll_damping(&VehicleParams::default());
    assert!((-0.21..=-0.18).contains(&k), "K_up {k}");
}

/// Real part and damping ratio of the roll pair (the eigenvalue pair of largest frequency).
fn roll_mode(plant: &Plant) -> (f64, f64, Trim) {
    let t = trim(plant, 4.0 * KNOT_MPS).unwrap();
    let lam = linearize(plant, &t)
        .eigenvalues()
        .into_iter()
        .max_by(|a, b| a.im.total_cmp(&b.im))
        .unwrap();
    (lam.re, -lam.re / lam.norm(), t)
}

#[test]
fn roll_damping_ratio_matches_the_analytic_one_degree_of_freedom_value() {
    let (re_paper, zeta_paper, _) = roll_mode(&common::default_plant());
    let plant = remus100();
    let (re, zeta, t) = roll_mode(&plant);
    let p = plant.params();
    // One degree of freedom: I p' = K_up u p - z_g W phi, with I the roll inertia as the
    // coupled mass matrix leaves it (1 / (M^-1)_44: the sway coupling m z_g lowers it).
    let inertia = 1.0 / mass_matrix(p).try_inverse().unwrap()[(3, 3)];
    let u = t.velocity()[0];
    let stiffness = p.z_g * p.weight() * t.theta.cos() * t.phi.cos();
    let sigma_fin = p.K_up * u / (2.0 * inertia);
    let zeta_fin = -p.K_up * u / (2.0 * (stiffness * inertia).sqrt());
    // The paper's roll pair is almost undamped (issue 11: 0.004); the fins add the rest.
    assert!(zeta_paper < 0.01, "paper zeta {zeta_paper}");
    assert!(
        (re - (re_paper + sigma_fin)).abs() < 0.03 * sigma_fin.abs(),
        "real part {re} vs {re_paper} + {sigma_fin}"
    );
    assert!(
        (zeta - (zeta_paper + zeta_fin)).abs() < 0.05 * zeta_fin,
        "zeta {zeta} vs {zeta_paper} + {zeta_fin}"
    );
    assert!((0.15..0.25).contains(&zeta), "zeta {zeta}");
}

#[test]
fn the_mean_form_halves_every_fin_force_and_moment() {
    let paper = common::default_plant();
    let mean = Plant::new(VehicleParams {
        fin_pair_mean: 1.0,
        ..VehicleParams::default()
    })
    .unwrap();
    let nu = Vector6::new(2.0, 0.05, -0.03, 0.1, 0.02, -0.04);
    let down = Vector3::new(-0.01, 0.02, 0.9997);
    let fins = Controls {
        n_rpm: 1000.0,
        delta_s1: 0.1,
        delta_s2: -0.04,
        delta_r1: 0.07,
        delta_r2: 0.02,
    };
    let bare = Controls {
        n_rpm: 1000.0,
        ..Controls::default()
    };
    let effect = |pl: &Plant| {
        pl.acceleration_unclamped(&nu, &down, &fins) - pl.acceleration_unclamped(&nu, &down, &bare)
    };
    let (a, b) = (effect(&paper), effect(&mean));
    for i in 0..6 {
        assert!(
            (b[i] - 0.5 * a[i]).abs() < 1e-12 * a[i].abs().max(1e-9),
            "dof {i}"
        );
    }
    // And the trim needs twice the paper's stern angle for the same moment.
    let (tp, tm) = (common::trim_4kn(&paper), common::trim_4kn(&mean));
    assert!((tm.delta_s / tp.delta_s - 2.0).abs() < 1e-6);
}

#[test]
fn propeller_curve_passes_through_fossens_points() {
    let plant = remus100();
    let p = plant.params().clone();
    let n_rpm = 1200.0;
    let n = n_rpm / 60.0;
    let rho_d4 = p.rho * p.prop_D.powi(4);
    let hull = 1.0 - p.prop_thrust_deduction;
    // J = 0 (at rest): K_T = 0.4566, K_Q = 0.0700.
    let (t0, k0) = plant.propeller(n_rpm, 0.0);
    assert!(close(t0, hull * rho_d4 * n * n * 0.4566, 1e-12));
    assert!(close(k0, -rho_d4 * p.prop_D * n * n * 0.0700, 1e-12));
    // J = 0.6632: K_T = 0.1798, K_Q = 0.0312 (Fossen's remus100 after Allen et al. 2000).
    let u = 0.6632 * n * p.prop_D / (1.0 - p.prop_wake);
    let (t1, k1) = plant.propeller(n_rpm, u);
    assert!(close(t1, hull * rho_d4 * n * n * 0.1798, 1e-12));
    assert!(close(k1, -rho_d4 * p.prop_D * n * n * 0.0312, 1e-12));
    // Astern: 0.6 of the ahead bollard thrust, reversed.
    let (tr, _) = plant.propeller(-n_rpm, 0.0);
    assert!(close(tr, -0.6 * t0, 1e-12));
    // Shaft power 2 pi n Q, positive when the motor drives; zero at rest.
    let power = plant.shaft_power(n_rpm, u, 1.0);
    assert!(close(power, 2.0 * std::f64::consts::PI * n * -k1, 1e-12));
    assert!(plant.shaft_power(-n_rpm, 0.0, 1.0) > 0.0);
    assert_eq!(plant.propeller(0.0, 2.0), (0.0, 0.0));
    // Open-water efficiency J K_T / (2 pi K_Q) at J = 0.6632: Fossen's curve gives ~0.61.
    let eta = (t1 / hull) * u * (1.0 - p.prop_wake) / power;
    assert!((eta - 0.6632 * 0.1798 / (2.0 * std::f64::consts::PI * 0.0312)).abs() < 1e-12);
}

#[test]
fn trim_rpm_balances_thrust_and_drag() {
    // Straight and level the thrust the hull feels balances the axial drag: to first order in
    // alpha, (1 - t) rho D^4 (K_T0 n^2 + K_TJ (1 - w) U n / D) = -X_uu U^2, a quadratic in n.
    let plant = remus100();
    let p = plant.params().clone();
    for knots in [2.0, 3.0, 4.0, 5.0] {
        let speed = knots * KNOT_MPS;
        let t = trim(&plant, speed).unwrap();
        let a = (1.0 - p.prop_thrust_deduction) * p.rho * p.prop_D.powi(4);
        let (qa, qb, qc) = (
            a * p.K_T0,
            a * p.K_TJ * (1.0 - p.prop_wake) * speed / p.prop_D,
            p.X_uu * speed * speed,
        );
        let n = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        assert!(
            (t.n_rpm - 60.0 * n).abs() < 0.02 * 60.0 * n,
            "{knots} kn: trim {} rpm, surge balance {} rpm",
            t.n_rpm,
            60.0 * n
        );
    }
}

#[test]
fn shaft_energy_integrates_shaft_power() {
    // The paper's propeller: the power depends on n only, so the energy is P t exactly.
    let plant = common::default_plant();
    let t = common::trim_4kn(&plant);
    let mut sim = simulator(plant.clone(), rk4(0.01), t.state([0.0, 0.0, 60.0], 0.0));
    sim.set_controls(t.controls());
    let power = sim.shaft_power();
    sim.advance(3.0).unwrap();
    assert!(close(sim.shaft_energy(), power * 3.0, 1e-12));
    let n = t.n_rpm / 60.0;
    let q = -plant.params().b1 * n * n;
    assert!(close(power, 2.0 * std::f64::consts::PI * n * q, 1e-12));
    // The curves at their trim: power steady over a short window, energy ~ P t.
    let plant = remus100();
    let t = common::trim_4kn(&plant);
    let mut sim = auv_fmu::Simulator::new(
        plant,
        still_water(),
        rk4(0.01),
        t.state([0.0, 0.0, 60.0], 0.0),
        0.0,
    )
    .unwrap();
    sim.set_controls(t.controls());
    let power = sim.shaft_power();
    assert!(power > 0.0);
    sim.advance(2.0).unwrap();
    assert!(close(sim.shaft_energy(), power * 2.0, 1e-6));
    // Tow power below shaft power: the propeller's efficiency is below one.
    let tow = sim.plant().thrust(t.n_rpm, t.velocity()[0]) * t.velocity()[0];
    assert!(tow > 0.0 && tow < power, "tow {tow} W, shaft {power} W");
}

#[test]
fn invalid_profile_parameters_are_refused_naming_the_field() {
    let cases: [(&str, f64); 8] = [
        ("fin_pair_mean", 0.5),
        ("prop_model", 2.0),
        ("K_up", 0.1),
        ("prop_D", 0.0),
        ("K_T0", -0.1),
        ("prop_wake", 1.0),
        ("prop_reverse", 1.5),
        ("K_TJ", f64::NAN),
    ];
    for (name, value) in cases {
        let mut p = VehicleParams::default();
        *p.get_mut(name).unwrap() = value;
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains(name), "{name} = {value}: {e}");
    }
    let text = "prop_model = 1\nprop_reverse = -1\n";
    let e = VehicleParams::from_toml(text).unwrap_err().to_string();
    assert!(e.contains("prop_reverse"), "{e}");
}

#[test]
fn documented_start_values_are_the_profile() {
    // docs/remus100-profile.md lists the FMU start values by hand: every field the profile
    // changes must be there with its exact value, and nothing else.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/docs/remus100-profile.md"
    ))
    .unwrap();
    let d = VehicleParams::default();
    let p = profile::named("remus100").unwrap();
    for f in auv_fmu::params::FIELDS {
        let row = format!("| `{}` | {:?} |", f.name, p.get(f.name).unwrap());
        let changed = p.get(f.name) != d.get(f.name);
        assert_eq!(text.contains(&row), changed, "{row}");
    }
}
