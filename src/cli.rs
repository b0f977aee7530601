//! What the `auv-fmu` command prints, as library functions (so tests can read them).

use std::fmt::Write as _;

use serde_json::json;

use crate::current::{CurrentParams, OceanCurrent};
use crate::dynamics::{Controls, Plant, State};
use crate::error::ModelError;
use crate::float::float_equilibrium;
use crate::linearize::{
    linearize, paper_formulas, paper_printed, Subsystems, INPUT_LABELS, STATE_LABELS,
};
use crate::params::{VehicleParams, KNOT_MPS};
use crate::sim::{InitialCondition, Simulator, StepConfig};
use crate::trim::{trim, Trim};

/// A speed given in knots or m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpeedArg {
    Knots(f64),
    Mps(f64),
}

impl SpeedArg {
    pub fn mps(self) -> f64 {
        match self {
            SpeedArg::Knots(k) => k * KNOT_MPS,
            SpeedArg::Mps(v) => v,
        }
    }
}

/// The paper's table `ttrim` at 4 kn: (row, unit, value). delta_s and delta_r are printed as
/// -1.4 and -0.05 deg in the table; the text later uses -1.2648 and -0.0561 deg.
pub const PAPER_TRIM_4KN: [(&str, &str, f64); 11] = [
    ("u", "m/s", 2.0577),
    ("v", "m/s", 0.001),
    ("w", "m/s", -0.011),
    ("phi", "deg", -2.5941),
    ("theta", "deg", -0.72),
    ("n", "rpm", 1413.0),
    ("alpha", "deg", -0.72),
    ("beta", "deg", -0.0276),
    ("delta_s", "deg", -1.2648),
    ("delta_r", "deg", -0.0561),
    ("u_p", "m/s", 1.2936),
];

fn solve(params: &VehicleParams, speed: SpeedArg) -> Result<(Plant, Trim), ModelError> {
    let plant = Plant::new(params.clone())?;
    let t = trim(&plant, speed.mps())?;
    Ok((plant, t))
}

/// The trim as a table beside the paper's 4 kn values.
pub fn trim_report(params: &VehicleParams, speed: SpeedArg) -> Result<String, ModelError> {
    let (_, t) = solve(params, speed)?;
    let v = t.velocity();
    let ours = [
        v[0],
        v[1],
        v[2],
        t.phi.to_degrees(),
        t.theta.to_degrees(),
        t.n_rpm,
        t.alpha.to_degrees(),
        t.beta.to_degrees(),
        t.delta_s.to_degrees(),
        t.delta_r.to_degrees(),
        f64::NAN,
    ];
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Level-flight trim at {:.4} m/s ({:.3} kn): residual {:.2e}, {} Newton iterations",
        t.speed,
        t.speed / KNOT_MPS,
        t.residual,
        t.iterations
    );
    let _ = writeln!(
        s,
        "{:<10} {:<6} {:>14} {:>14}",
        "variable", "unit", "this model", "paper (4 kn)"
    );
    for ((name, unit, paper), value) in PAPER_TRIM_4KN.iter().zip(ours) {
        let ours = if value.is_nan() {
            "not modelled".to_string()
        } else {
            format!("{value:.4}")
        };
        let _ = writeln!(s, "{name:<10} {unit:<6} {ours:>14} {paper:>14}");
    }
    let _ = write!(
        s,
        "delta_s and delta_r are each fin's deflection (delta_s1 = delta_s2, delta_r1 = delta_r2);\n\
         the paper's table prints -1.4 and -0.05 deg, its text -1.2648 and -0.0561 deg (shown).\n\
         u_p (propeller inflow) belongs to the optional two-state thruster model, not built."
    );
    Ok(s)
}

/// The trim as one JSON object with the documented keys.
pub fn trim_json(params: &VehicleParams, speed: SpeedArg) -> Result<String, ModelError> {
    let (_, t) = solve(params, speed)?;
    let v = t.velocity();
    let obj = json!({
        "speed_mps": t.speed,
        "u": v[0], "v": v[1], "w": v[2],
        "p": 0.0, "q": 0.0, "r": 0.0,
        "phi_deg": t.phi.to_degrees(),
        "theta_deg": t.theta.to_degrees(),
        "psi_deg": 0.0,
        "alpha_deg": t.alpha.to_degrees(),
        "beta_deg": t.beta.to_degrees(),
        "n_rpm": t.n_rpm,
        "delta_s_deg": t.delta_s.to_degrees(),
        "delta_r_deg": t.delta_r.to_degrees(),
        "residual": t.residual,
        "iterations": t.iterations,
    });
    Ok(obj.to_string())
}

/// The explanation printed under the transfer functions of `auv-fmu linearize`.
const WHY_THEY_DIFFER: &str = "
Why they differ:
- model vs paper's formula: the full Jacobian block keeps the coupling through the mass
  matrix (m z_g, Z_qdot, M_wdot, Y_rdot, N_vdot) and the heave/sway force rows that act
  through it; the paper's reduced formulas keep only the pitch (yaw) moment row. The states
  outside a block (w, v) are held at trim, so the Munk moments M_uw and N_uv show only in the
  eigenvalues of the full A (its two positive real eigenvalues: open-loop unstable, MODEL.md 8).
- paper's formula vs printed: the printed damping does not follow from the paper's own table:
  M_q/(Iyy - M_qdot) = M_uq U/(Iyy - M_qdot) = -0.49 1/s at 4 kn, printed 0.824; N_r likewise
  -0.49 against 0.579.
- fin gains: the paper's delta_s is the sum delta_s1 + delta_s2; here the input is each fin's
  deflection with both moving, a factor 2 on the gain.
- G_u: the printed 1.6 is -X_uu without the factor 2U of the linearised drag, and its
  numerator uses an unstated thrust slope; here X_u = 2 X_uu U and m_n = 2 n0 with a1.";

/// A, B and the subsystem transfer functions beside the paper's.
pub fn linearize_report(
    params: &VehicleParams,
    speed: SpeedArg,
    as_json: bool,
) -> Result<String, ModelError> {
    let (plant, t) = solve(params, speed)?;
    let lin = linearize(&plant, &t);
    let ours = lin.subsystems();
    let formulas = paper_formulas(&plant, &t);
    let printed = paper_printed();
    let eig: Vec<[f64; 2]> = lin.eigenvalues().iter().map(|c| [c.re, c.im]).collect();
    if as_json {
        let rows = |m: &dyn Fn(usize, usize) -> f64, cols: usize| -> Vec<Vec<f64>> {
            (0..12)
                .map(|i| (0..cols).map(|j| m(i, j)).collect())
                .collect()
        };
        let obj = json!({
            "speed_mps": t.speed,
            "states": STATE_LABELS,
            "inputs": INPUT_LABELS,
            "A": rows(&|i, j| lin.a[(i, j)], 12),
            "B": rows(&|i, j| lin.b[(i, j)], 5),
            "eigenvalues": eig,
            "subsystems": { "model": ours, "paper_formulas": formulas, "paper_printed": printed },
        });
        return Ok(obj.to_string());
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Linearisation at the level-flight trim, {:.4} m/s",
        t.speed
    );
    let _ = writeln!(s, "\nA = d x'/d x  (x = [{}])", STATE_LABELS.join(" "));
    for (i, label) in STATE_LABELS.iter().enumerate() {
        let row: Vec<String> = (0..12)
            .map(|j| format!("{:>10.4}", lin.a[(i, j)]))
            .collect();
        let _ = writeln!(s, "{label:>6} {}", row.join(""));
    }
    let _ = writeln!(
        s,
        "\nB = d x'/d u  (u = [{}]; fins per rad, propeller per rpm)",
        INPUT_LABELS.join(" ")
    );
    for (i, label) in STATE_LABELS.iter().enumerate() {
        let row: Vec<String> = (0..5)
            .map(|j| format!("{:>12.4e}", lin.b[(i, j)]))
            .collect();
        let _ = writeln!(s, "{label:>6} {}", row.join(""));
    }
    let _ = writeln!(s, "\neigenvalues of A (1/s):");
    for [re, im] in &eig {
        let _ = writeln!(s, "  {re:>10.5} {im:+.5}i");
    }
    let _ = writeln!(
        s,
        "\nSubsystem transfer functions (fin inputs: each fin of the pair, rad; n in rpm)"
    );
    let names = ["G_z = z/delta_s", "G_psi = psi/delta_r", "G_u = u/n"];
    let pick = |sub: &Subsystems, i: usize| match i {
        0 => sub.g_z.clone(),
        1 => sub.g_psi.clone(),
        _ => sub.g_u.clone(),
    };
    for (i, name) in names.iter().enumerate() {
        let _ = writeln!(s, "{name}");
        let _ = writeln!(
            s,
            "  model (full Jacobian block): {}",
            pick(&ours, i).monic().display()
        );
        let _ = writeln!(
            s,
            "  paper's formula, these params: {}",
            pick(&formulas, i).monic().display()
        );
        let _ = writeln!(
            s,
            "  paper as printed:             {}",
            pick(&printed, i).monic().display()
        );
    }
    let _ = write!(s, "{}", WHY_THEY_DIFFER);
    Ok(s)
}

/// An open-loop run from trim (or rest) with step inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenLoopRun {
    pub from_trim: bool,
    pub speed: SpeedArg,
    /// s
    pub duration: f64,
    pub stern_deg: f64,
    pub rudder_deg: f64,
    pub diff_stern_deg: f64,
    pub rpm_step: f64,
    /// s
    pub step_at: f64,
    pub current: CurrentParams,
    /// s
    pub output_dt: f64,
    /// s
    pub h: f64,
    /// Start depth of the CB, m; None: [`TRIM_START_DEPTH_M`] from trim, floating at the
    /// surface (the float equilibrium, MODEL.md 12) from rest.
    pub depth: Option<f64>,
}

/// Depth of a trimmed start when none is given, m: deep water (nothing of the free surface
/// acts below 0.73 m), so the run is the deep-water model of MODEL.md 1-8.
pub const TRIM_START_DEPTH_M: f64 = 50.0;

/// CSV header of [`simulate`]: each column's name and unit.
pub const CSV_HEADER: &str = "t [s],x [m],y [m],z [m],phi [rad],theta [rad],psi [rad],u [m/s],v [m/s],w [m/s],\
u_r [m/s],v_r [m/s],w_r [m/s],p [rad/s],q [rad/s],r [rad/s],n_prop [rpm],delta_s1 [rad],delta_s2 [rad],\
delta_r1 [rad],delta_r2 [rad],current_speed [m/s]";

/// Runs an open-loop experiment and returns the CSV text.
pub fn simulate(params: &VehicleParams, run: &OpenLoopRun) -> Result<String, ModelError> {
    if !(run.duration.is_finite() && run.duration >= 0.0) {
        return Err(ModelError::input("duration", "must be finite and >= 0 s"));
    }
    if !(run.output_dt.is_finite() && run.output_dt > 0.0) {
        return Err(ModelError::input("dt", "must be finite and > 0 s"));
    }
    let plant = Plant::new(params.clone())?;
    let (initial, base): (State, Controls) = match (run.from_trim, run.depth) {
        (true, depth) => {
            let t = trim(&plant, run.speed.mps())?;
            let z = depth.unwrap_or(TRIM_START_DEPTH_M);
            (t.state([0.0, 0.0, z], 0.0), t.controls())
        }
        (false, Some(z)) => {
            let at_rest = InitialCondition {
                position: [0.0, 0.0, z],
                ..InitialCondition::default()
            };
            (at_rest.to_state(), Controls::default())
        }
        (false, None) => {
            let f = float_equilibrium(&plant)?;
            (f.state(0.0, 0.0, 0.0), Controls::default())
        }
    };
    let stepped = Controls {
        n_rpm: base.n_rpm + run.rpm_step,
        delta_s1: base.delta_s1 + (run.stern_deg + run.diff_stern_deg).to_radians(),
        delta_s2: base.delta_s2 + (run.stern_deg - run.diff_stern_deg).to_radians(),
        delta_r1: base.delta_r1 + run.rudder_deg.to_radians(),
        delta_r2: base.delta_r2 + run.rudder_deg.to_radians(),
    };
    let config = StepConfig {
        h: run.h,
        ..StepConfig::default()
    };
    let mut sim = Simulator::new(
        plant,
        OceanCurrent::new(run.current.clone())?,
        config,
        initial,
        0.0,
    )?;
    let mut csv = String::from(CSV_HEADER);
    csv.push('\n');
    let samples = (run.duration / run.output_dt).round() as usize;
    for k in 0..=samples {
        let t = k as f64 * run.output_dt;
        if k > 0 {
            // A step between two samples starts at its own time, not at the next sample.
            if sim.time() < run.step_at && run.step_at < t {
                sim.advance(run.step_at - sim.time())?;
                sim.set_controls(stepped);
            }
            sim.advance(t - sim.time())?;
        }
        let c = if t >= run.step_at { stepped } else { base };
        sim.set_controls(c);
        write_row(&mut csv, &sim, t);
    }
    Ok(csv)
}

fn write_row(csv: &mut String, sim: &Simulator, t: f64) {
    let o = sim.outputs();
    let c = sim.controls();
    let vals: [f64; 22] = [
        t,
        o.position[0],
        o.position[1],
        o.position[2],
        o.euler[0],
        o.euler[1],
        o.euler[2],
        o.velocity_ground[0],
        o.velocity_ground[1],
        o.velocity_ground[2],
        o.nu_r[0],
        o.nu_r[1],
        o.nu_r[2],
        o.nu_r[3],
        o.nu_r[4],
        o.nu_r[5],
        c.n_rpm,
        c.delta_s1,
        c.delta_s2,
        c.delta_r1,
        c.delta_r2,
        o.current_speed,
    ];
    // Shortest text that reads back to the same f64: CSV runs compare bit for bit.
    let line: Vec<String> = vals.iter().map(|v| format!("{v:e}")).collect();
    csv.push_str(&line.join(","));
    csv.push('\n');
}
