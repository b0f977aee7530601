//! The paper's profile beside the consistent `remus100` profile and Fossen's remus100 (issue
//! 11, MODEL.md 12): turning circles, straight-line stability, roll damping, trim rpm.
//!
//! `cargo run --release --example profile_report -- target/profile-turns > docs/remus100-profile-report.md`
//! prints the report (Markdown) and writes the turning runs as CSV into the directory given
//! (plot them with `scripts/plot_profile_turns.py`).

use std::fmt::Write as _;

use auv_fmu::current::{CurrentParams, OceanCurrent};
use auv_fmu::kinematics::euler_from_quaternion;
use auv_fmu::linearize::linearize;
use auv_fmu::profile;
use auv_fmu::{trim, Plant, Simulator, StepConfig, VehicleParams, KNOT_MPS};
use nalgebra::Vector4;

/// Turning-run speed, m/s: the speed of Fossen's turning circles (issue 11).
const TURN_SPEED: f64 = 2.0;
const TURN_SECONDS: f64 = 120.0;

struct Turn {
    radius: f64,
    speed_loss: f64,
    depth_change: f64,
    max_roll_deg: f64,
    max_pitch_deg: f64,
}

/// From the trim at 2 m/s at 60 m, trim rpm and sterns held, both rudders at `rudder_deg`;
/// the radius is the horizontal arc length over the heading change in the last 30 s.
fn turn(plant: &Plant, rudder_deg: f64, csv: &mut String) -> Result<Turn, String> {
    let t = trim(plant, TURN_SPEED).map_err(|e| e.to_string())?;
    let mut sim = Simulator::new(
        plant.clone(),
        OceanCurrent::new(CurrentParams::default()).unwrap(),
        StepConfig::default(),
        t.state([0.0, 0.0, 60.0], 0.0),
        0.0,
    )
    .map_err(|e| e.to_string())?;
    let mut c = t.controls();
    c.delta_r1 = rudder_deg.to_radians();
    c.delta_r2 = rudder_deg.to_radians();
    sim.set_controls(c);
    csv.push_str(
        "t_s,x_m,y_m,z_m,phi_deg,theta_deg,psi_deg,speed_mps,r_degps,n_rpm,shaft_power_W\n",
    );
    let dt = 0.1;
    let steps = (TURN_SECONDS / dt).round() as usize;
    let (mut arc, mut turned, mut speed_sum, mut n_window) = (0.0, 0.0, 0.0, 0usize);
    let (mut max_roll, mut max_pitch) = (0.0f64, 0.0f64);
    let mut prev: Option<(f64, f64, f64)> = None;
    for k in 0..=steps {
        let s = *sim.state();
        let (phi, theta, psi) = euler_from_quaternion(&Vector4::new(s[3], s[4], s[5], s[6]));
        let y = sim.outputs();
        let time = k as f64 * dt;
        let _ = writeln!(
            csv,
            "{time:.1},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.5},{:.4},{:.1},{:.3}",
            s[0],
            s[1],
            s[2],
            phi.to_degrees(),
            theta.to_degrees(),
            psi.to_degrees(),
            y.speed,
            s[12].to_degrees(),
            c.n_rpm,
            sim.shaft_power()
        );
        max_roll = max_roll.max(phi.abs().to_degrees());
        max_pitch = max_pitch.max(theta.abs().to_degrees());
        if let Some((px, py, ppsi)) = prev {
            if time > TURN_SECONDS - 30.0 {
                arc += (s[0] - px).hypot(s[1] - py);
                let mut d = psi - ppsi;
                if d > std::f64::consts::PI {
                    d -= 2.0 * std::f64::consts::PI;
                } else if d < -std::f64::consts::PI {
                    d += 2.0 * std::f64::consts::PI;
                }
                turned += d;
                speed_sum += y.speed;
                n_window += 1;
            }
        }
        prev = Some((s[0], s[1], psi));
        if k < steps {
            sim.advance(dt).map_err(|e| e.to_string())?;
        }
    }
    Ok(Turn {
        radius: arc / turned.abs(),
        speed_loss: 1.0 - speed_sum / n_window as f64 / TURN_SPEED,
        depth_change: sim.state()[2] - 60.0,
        max_roll_deg: max_roll,
        max_pitch_deg: max_pitch,
    })
}

/// Fossen's remus100 trim rpm, computed here from its published model (PythonVehicleSimulator
/// remus100.py): (1 - t) rho D^4 (K_T0 n^2 + K_TJ (0.944 U / D) n) equals the drag
/// 1/2 rho C_d pi b^2 U^2 plus (M_11 / T_surge) e^(-3U) U, straight and level (alpha = 0),
/// rho = 1026 kg/m^3, D = 0.14 m,
/// C_d = 0.42 (Allen et al. 2000), b = 0.095 m, a = 0.8 m, T_surge = 20 s, M_11 = m (1 + k_1)
/// with m the spheroid's displaced mass and k_1 Lamb's factor.
fn fossen_trim_rpm(speed: f64) -> f64 {
    let (rho, d, a, b): (f64, f64, f64, f64) = (1026.0, 0.14, 0.8, 0.095);
    let mass = 4.0 / 3.0 * std::f64::consts::PI * rho * a * b * b;
    let e = (1.0f64 - (b / a) * (b / a)).sqrt();
    let log = ((1.0 + e) / (1.0 - e)).ln();
    let alpha0 = 2.0 * (1.0 - e * e) / e.powi(3) * (0.5 * log - e);
    let k1 = alpha0 / (2.0 - alpha0);
    let drag = 0.5 * rho * 0.42 * std::f64::consts::PI * b * b * speed * speed
        + mass * (1.0 + k1) / 20.0 * (-3.0 * speed).exp() * speed;
    let (kt0, ktj) = (0.4566, (0.1798 - 0.4566) / 0.6632);
    let qa = 0.9 * rho * d.powi(4) * kt0;
    let qb = 0.9 * rho * d.powi(4) * ktj * 0.944 * speed / d;
    60.0 * (-qb + (qb * qb + 4.0 * qa * drag).sqrt()) / (2.0 * qa)
}

fn criterion(p: &VehicleParams) -> (f64, f64) {
    // Straight-line stability (MODEL.md 12): C_H = Y_uv N_ur - N_uv (Y_ur - m) and the
    // vertical analogue C_V = Z_uw M_uq - M_uw (Z_uq + m); positive is stable, per U^2.
    (
        p.Y_uv * p.N_ur - p.N_uv * (p.Y_ur - p.m),
        p.Z_uw * p.M_uq - p.M_uw * (p.Z_uq + p.m),
    )
}

fn main() {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "target/profile-turns".into());
    std::fs::create_dir_all(&dir).expect("output directory");
    let profiles = [
        ("paper", profile::named("paper").unwrap()),
        ("remus100", profile::named("remus100").unwrap()),
    ];
    let mut out = String::new();
    let o = &mut out;
    let _ = writeln!(o, "<!-- Generated by `cargo run --release --example profile_report -- target/profile-turns > docs/remus100-profile-report.md`; do not edit. -->");
    let _ = writeln!(
        o,
        "# The paper's profile, the consistent `remus100` profile and Fossen's remus100\n"
    );
    let _ = writeln!(o, "Every paper and remus100 number comes from this command (`examples/profile_report.rs`). \
        The `remus100` profile is `profiles/remus100.toml` (MODEL.md 12): mean fin pairs, fin roll damping K_up, \
        X_qq = -1.93, REMUS 100 open-water propeller curves. Fossen's rows and column are literature: \
        PythonVehicleSimulator `remus100.py` (T. I. Fossen, after Allen et al. 2000), a different model of the \
        same vehicle (its own hull drag, linear damping, and no Munk moments).\n");

    // Turning circles.
    let _ = writeln!(o, "## Turning at {TURN_SPEED} m/s, rudders held ({TURN_SECONDS:.0} s from the trim at 60 m, trim rpm and sterns held)\n");
    let _ = writeln!(o, "Radius: horizontal arc length over heading change in the last 30 s; speed loss: 1 - mean speed there / {TURN_SPEED} m/s.\n");
    let _ = writeln!(o, "| rudder | profile | radius (m) | speed loss | depth change (m) | max roll (deg) | max pitch (deg) |");
    let _ = writeln!(o, "|---|---|---|---|---|---|---|");
    for rudder in [0.0, 5.0, 15.0] {
        for (name, params) in &profiles {
            let plant = Plant::new(params.clone()).unwrap();
            let mut csv = String::new();
            match turn(&plant, rudder, &mut csv) {
                Ok(t) => {
                    let _ = writeln!(
                        o,
                        "| {rudder:.0} deg | {name} | {:.2} | {:.1} % | {:+.1} | {:.1} | {:.1} |",
                        t.radius,
                        100.0 * t.speed_loss,
                        t.depth_change,
                        t.max_roll_deg,
                        t.max_pitch_deg
                    );
                }
                Err(e) => {
                    let _ = writeln!(o, "| {rudder:.0} deg | {name} | run failed: {e} | | | | |");
                }
            }
            std::fs::write(format!("{dir}/turn_{name}_{rudder:.0}deg.csv"), csv).expect("csv");
        }
        let fossen = match rudder as i32 {
            5 => "~43 (issue 11, from PythonVehicleSimulator)",
            15 => "~19 (issue 11, from PythonVehicleSimulator)",
            _ => "straight (open-loop stable)",
        };
        let _ = writeln!(
            o,
            "| {rudder:.0} deg | Fossen remus100 | {fossen} | not quoted | | | |"
        );
    }

    // Stability and roll at 4 kn.
    let _ = writeln!(o, "\n## Straight-line stability and roll at 4 kn\n");
    let _ = writeln!(o, "| profile | C_H (kg^2/m^2) | C_V (kg^2/m^2) | roll pair (1/s) | roll damping ratio | real eigenvalues > 0 (1/s) |");
    let _ = writeln!(o, "|---|---|---|---|---|---|");
    let mut eig_lines = String::new();
    for (name, params) in &profiles {
        let plant = Plant::new(params.clone()).unwrap();
        let t = trim(&plant, 4.0 * KNOT_MPS).unwrap();
        let eig = linearize(&plant, &t).eigenvalues();
        let roll = eig
            .iter()
            .max_by(|a, b| a.im.total_cmp(&b.im))
            .copied()
            .unwrap();
        let unstable: Vec<String> = eig
            .iter()
            .filter(|l| l.re > 1e-6 && l.im.abs() < 1e-9)
            .map(|l| format!("{:.4}", l.re))
            .collect();
        let (ch, cv) = criterion(params);
        let _ = writeln!(
            o,
            "| {name} | {ch:.1} | {cv:.1} | {:.4} +- {:.4}i | {:.4} | {} |",
            roll.re,
            roll.im,
            -roll.re / roll.norm(),
            unstable.join(", ")
        );
        let mut sorted = eig.clone();
        sorted.sort_by(|a, b| b.re.total_cmp(&a.re));
        let list: Vec<String> = sorted
            .iter()
            .filter(|l| l.norm() > 1e-9 && l.im >= 0.0)
            .map(|l| {
                if l.im > 1e-9 {
                    format!("{:.4} +- {:.4}i", l.re, l.im)
                } else {
                    format!("{:.4}", l.re)
                }
            })
            .collect();
        let _ = writeln!(
            eig_lines,
            "- {name}: {} (and zeros: x, y, z, psi)",
            list.join(", ")
        );
    }
    let _ = writeln!(o, "| Fossen remus100 | n/a: no Munk moments (zeroed in its C_A), linear yaw damping | | given: zeta_roll = 0.3 in its code | 0.3 | none (stable open loop) |");
    let _ = writeln!(o, "\nEigenvalues of the full 12-state linearisation at the 4 kn trim (`auv-fmu [--profile remus100] linearize --knots 4`):\n");
    o.push_str(&eig_lines);

    // Trim rpm.
    let _ = writeln!(o, "\n## Trim propeller speed (rpm)\n");
    let _ = writeln!(o, "`auv-fmu [--profile remus100] trim --knots K`; Fossen's is computed here from its published surge model (see the code), which gives 2.5 m/s at {:.0} rpm (its docstring: 2.5 m/s at 1525 rpm).\n", fossen_trim_rpm(2.5));
    let _ = writeln!(o, "Shaft power 2 pi n Q at the trim (W) and tow power / shaft power (thrust felt by the hull times u_r, over the shaft power) beside it.\n");
    let _ = writeln!(o, "| speed | paper rpm | paper W (tow/shaft) | remus100 rpm | remus100 W (tow/shaft) | remus100 J | Fossen remus100 rpm |");
    let _ = writeln!(o, "|---|---|---|---|---|---|---|");
    let remus = Plant::new(profiles[1].1.clone()).unwrap();
    let paper = Plant::new(profiles[0].1.clone()).unwrap();
    for knots in [2.0, 3.0, 4.0, 5.0] {
        let u = knots * KNOT_MPS;
        let tp = trim(&paper, u).unwrap();
        let tr = trim(&remus, u).unwrap();
        let p = remus.params();
        let j = (1.0 - p.prop_wake) * tr.velocity()[0] / (tr.n_rpm / 60.0 * p.prop_D);
        let power = |pl: &Plant, t: &auv_fmu::Trim| {
            let ur = t.velocity()[0];
            let shaft = pl.shaft_power(t.n_rpm, ur, 1.0);
            (shaft, pl.thrust(t.n_rpm, ur) * ur / shaft)
        };
        let ((pp, ep), (pr, er)) = (power(&paper, &tp), power(&remus, &tr));
        let _ = writeln!(o, "| {knots:.0} kn ({u:.3} m/s) | {:.0} | {pp:.1} ({ep:.2}) | {:.0} | {pr:.1} ({er:.2}) | {j:.2} | {:.0} |",
            tp.n_rpm, tr.n_rpm, fossen_trim_rpm(u));
    }
    let _ = writeln!(
        o,
        "\n## The turning runs\n\n![Open-loop turns](figures/remus100-turns.png)\n"
    );
    let _ = writeln!(o, "Drawn by `.venv/bin/python scripts/plot_profile_turns.py target/profile-turns docs/figures/remus100-turns.png` \
        from the CSVs this command writes. What the numbers and the figure show: docs/remus100-profile.md.");
    print!("{out}");
}
