//! report/paper.md and report/data/*.csv from the [`Results`].

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use auv_fmu::cli::{linearize_report, SpeedArg, PAPER_TRIM_4KN};
use auv_fmu::control::ControllerKind::{self, Conventional, Smc};
use auv_fmu::linearize::{linearize, paper_formulas, paper_printed, TransferFunction};
use auv_fmu::mission::MissionSummary;
use auv_fmu::trim::{trim, Trim};
use auv_fmu::{CurrentParams, Plant, VehicleParams};

use crate::experiments::{fin_rate_rms, Results, StepSample, Variation, CONTROL_DT, U_REF, Z_REF};
use crate::paper_numbers as paper;

/// One row of a comparison table, as the test reads it back.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub label: String,
    /// (paper, ours) pairs; the paper's side is NaN where it gives no number.
    pub values: Vec<(f64, f64)>,
}

/// Every comparison table of the report, keyed by section.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tables {
    pub trim: Vec<Row>,
    pub transfer_functions: Vec<Row>,
    pub depth_step: Vec<Row>,
    pub ocean_current: Vec<Row>,
    pub lawnmower: Vec<Row>,
    pub rmse: Vec<Row>,
    pub chattering: Vec<Row>,
}

/// Window of the rudder-command figure, s: the entry into the first turn (~97 s).
pub const RUDDER_WINDOW: (f64, f64) = (90.0, 110.0);

/// Two results the report calls the same: equal to 1e-6 relative, far below the four printed
/// decimals (SMC inside its boundary layer is the linear law up to rounding).
fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs())
}

fn f4(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else {
        format!("{v:.4}")
    }
}

fn deg(v: f64) -> f64 {
    v.to_degrees()
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("writing {}: {e}", path.display()))
}

fn csv(header: &[&str], rows: impl Iterator<Item = Vec<f64>>) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        let line: Vec<String> = r.iter().map(|v| format!("{v:.6e}")).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

fn step_csv(samples: &[StepSample]) -> String {
    csv(
        &[
            "t [s]",
            "y [m]",
            "z [m]",
            "z_ref [m]",
            "phi [deg]",
            "theta [deg]",
            "theta_ref [deg]",
            "delta_s [deg]",
            "delta_r [deg]",
            "speed through water [m/s]",
            "ground speed [m/s]",
            "U_c [m/s]",
            "n [rpm]",
        ],
        samples.iter().map(|s| {
            vec![
                s.t,
                s.y,
                s.z,
                s.z_ref,
                deg(s.phi),
                deg(s.theta),
                deg(s.theta_ref),
                deg(s.delta_s),
                deg(s.delta_r),
                s.speed,
                s.ground_speed,
                s.current_speed,
                s.n_rpm,
            ]
        }),
    )
}

fn track_csv(s: &MissionSummary) -> String {
    // Every 0.2 s, whatever the recording rate.
    let stride = match s.trajectory.as_slice() {
        [a, b, ..] => ((0.2 / (b.t - a.t)).round() as usize).max(1),
        _ => 1,
    };
    csv(
        &["t [s]", "x [m]", "y [m]", "z [m]", "e_ct [m]"],
        s.trajectory
            .iter()
            .step_by(stride)
            .map(|p| vec![p.t, p.x, p.y, p.z, p.cross_track]),
    )
}

/// A markdown table: header, rows of cells.
fn md_table(out: &mut String, header: &[&str], rows: &[Vec<String>]) {
    let _ = writeln!(out, "| {} |", header.join(" | "));
    let _ = writeln!(
        out,
        "|{}|",
        header.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    for r in rows {
        let _ = writeln!(out, "| {} |", r.join(" | "));
    }
    out.push('\n');
}

fn tf_text(tf: &TransferFunction) -> String {
    tf.clone().monic().display()
}

fn settle_time(samples: &[StepSample], value: impl Fn(&StepSample) -> f64, band: f64) -> f64 {
    // Last time outside the band, s (0 if never outside).
    samples
        .iter()
        .rev()
        .find(|s| value(s).abs() > band)
        .map_or(0.0, |s| s.t)
}

fn mean_after(samples: &[StepSample], t0: f64, value: impl Fn(&StepSample) -> f64) -> f64 {
    let v: Vec<f64> = samples.iter().filter(|s| s.t >= t0).map(value).collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Depth-step metrics: (label, unit, value).
fn step_metrics(s: &[StepSample]) -> Vec<(&'static str, f64)> {
    let t90 = s
        .iter()
        .find(|p| p.z >= 0.9 * Z_REF)
        .map_or(f64::NAN, |p| p.t);
    let over = s
        .iter()
        .map(|p| p.z - Z_REF)
        .fold(f64::NEG_INFINITY, f64::max);
    let last = s.last().expect("samples");
    let tail = last.t - 50.0;
    let min_phi = s.iter().map(|p| deg(p.phi)).fold(f64::INFINITY, f64::min);
    let max_phi = s
        .iter()
        .map(|p| deg(p.phi))
        .fold(f64::NEG_INFINITY, f64::max);
    let max_stern = s.iter().map(|p| deg(p.delta_s).abs()).fold(0.0, f64::max);
    let max_pitch = s.iter().map(|p| deg(p.theta).abs()).fold(0.0, f64::max);
    vec![
        ("time to 90 % of 60 m (s)", t90),
        ("depth overshoot (m)", over.max(0.0)),
        ("|z - 60| at the end (m)", (last.z - Z_REF).abs()),
        ("largest |pitch| (deg)", max_pitch),
        (
            "pitch, mean of the last 50 s (deg)",
            mean_after(s, tail, |p| deg(p.theta)),
        ),
        ("largest |stern| (deg)", max_stern),
        (
            "stern, mean of the last 50 s (deg)",
            mean_after(s, tail, |p| deg(p.delta_s)),
        ),
        ("roll at start (deg)", deg(s[0].phi)),
        ("roll, lowest (deg)", min_phi),
        ("roll, highest after start (deg)", max_phi),
        (
            "roll settles within 0.1 deg after (s)",
            settle_time(s, |p| deg(p.phi), 0.1),
        ),
        (
            "|y| largest (m)",
            s.iter().map(|p| p.y.abs()).fold(0.0, f64::max),
        ),
    ]
}

/// Writes `out_dir/paper.md` and `out_dir/data/*.csv`; returns the tables and the markdown.
pub fn write_report(r: &Results, out_dir: &Path) -> Result<(Tables, String), String> {
    let data = out_dir.join("data");
    std::fs::create_dir_all(&data).map_err(|e| format!("creating {}: {e}", data.display()))?;
    let mut out = Out {
        md: String::new(),
        t: Tables::default(),
        data,
    };
    let _ = writeln!(
        out.md,
        "# The paper's experiments, reproduced\n\n\
         Makam, Mane, Sundaram and Sujit, *A Comprehensive Study on Modelling and Control of \
         Autonomous Underwater Vehicle*, recomputed with this library (`cargo xtask paper`: the \
         `paper` crate computes everything in-process and writes this file and `data/*.csv`; \
         `scripts/plot_paper.py` draws the figures). The paper's manoeuvres and gains are not \
         fully given (MODEL.md 9-11), so its numbers are a reference to compare with, not a \
         target that was fitted: each table puts the paper's number beside ours.\n"
    );

    let params = VehicleParams::default();
    let plant = Plant::new(params.clone()).map_err(|e| e.to_string())?;
    let tr = trim(&plant, U_REF).map_err(|e| e.to_string())?;
    trim_section(&mut out, &tr)?;
    transfer_function_section(&mut out, &params, &plant, &tr)?;
    depth_step_section(&mut out, r)?;
    ocean_current_section(&mut out, r)?;
    lawnmower_section(&mut out, r)?;
    rmse_section(&mut out, r)?;
    chattering_section(&mut out, r)?;
    coupled_section(&mut out.md);
    write(&out_dir.join("paper.md"), &out.md)?;
    Ok((out.t, out.md))
}

/// What the sections write to: the markdown, the tables returned with it and the folder of
/// the CSV files.
struct Out {
    md: String,
    t: Tables,
    data: PathBuf,
}

/// Section 1: the level-flight trim at 4 kn against the paper's table `ttrim`.
fn trim_section(out: &mut Out, tr: &Trim) -> Result<(), String> {
    let Out { md, t, data } = out;
    // ---- 1. trim ----
    let v = tr.velocity();
    let ours = [
        v[0],
        v[1],
        v[2],
        deg(tr.phi),
        deg(tr.theta),
        tr.n_rpm,
        deg(tr.alpha),
        deg(tr.beta),
        deg(tr.delta_s),
        deg(tr.delta_r),
        f64::NAN,
    ];
    let _ = writeln!(
        md,
        "## 1. Level flight at 4 kn (paper table `ttrim`)\n\n\
         Full nonlinear trim (MODEL.md 8): residual {:.1e}, {} Newton iterations. delta_s and \
         delta_r are each fin's deflection.\n",
        tr.residual, tr.iterations
    );
    // The paper's own consistency: w = U sin(alpha) cos(beta) and v = U sin(beta).
    let p_u = PAPER_TRIM_4KN[0].2;
    let p_alpha = PAPER_TRIM_4KN[6].2.to_radians();
    let paper_w_from_alpha = p_u * p_alpha.tan();
    let paper_beta_from_v = (PAPER_TRIM_4KN[1].2 / p_u).asin().to_degrees();
    let mut rows = Vec::new();
    let csv_rows: Vec<Vec<f64>> = PAPER_TRIM_4KN
        .iter()
        .zip(ours)
        .map(|(&(_, _, p), o)| vec![p, o])
        .collect();
    for (&(name, unit, p), o) in PAPER_TRIM_4KN.iter().zip(ours) {
        let table = match name {
            "delta_s" => format!("{} (text {p})", paper::TTRIM_TABLE_DELTA_S_DEG),
            "delta_r" => format!("{} (text {p})", paper::TTRIM_TABLE_DELTA_R_DEG),
            _ => format!("{p}"),
        };
        let comment = if o.is_nan() {
            "not modelled: the optional two-state thruster model is not built".to_string()
        } else {
            let d = o - p;
            let rel = d.abs() / p.abs().max(1e-12);
            match name {
                "w" => format!(
                    "ours is U sin(alpha); the paper's w does not follow from its own alpha \
                     (U tan(-0.72 deg) = {paper_w_from_alpha:.4})"
                ),
                "beta" => format!(
                    "opposite sign; the paper's v = +0.001 itself implies beta = \
                     {paper_beta_from_v:+.4} deg, ours is consistent with our v"
                ),
                "v" | "delta_r" => {
                    format!("a tiny value (difference {d:+.4}); same sign and order as the paper")
                }
                _ if rel < 0.005 => format!("agrees ({:.2} % off)", 100.0 * rel),
                _ => format!("{:.1} % off (difference {d:+.4})", 100.0 * rel),
            }
        };
        rows.push(vec![
            name.to_string(),
            unit.to_string(),
            f4(o),
            table,
            comment,
        ]);
        t.trim.push(Row {
            label: name.to_string(),
            values: vec![(p, o)],
        });
    }
    md_table(
        md,
        &["variable", "unit", "ours", "paper (table; text)", "comment"],
        &rows,
    );
    let rel = |i: usize| (ours[i] - PAPER_TRIM_4KN[i].2).abs() / PAPER_TRIM_4KN[i].2.abs();
    let worst_main = [0, 3, 5, 8].into_iter().map(rel).fold(0.0, f64::max);
    let _ = writeln!(
        md,
        "Trend: u, roll, n and the stern angle of the paper's text agree to {:.2} % or better; \
         pitch and alpha are {:.3} and {:.3} deg shallower than the paper's -0.72; the paper's \
         w and beta are inconsistent with its own alpha and v, ours are not.\n",
        100.0 * worst_main,
        ours[4] - PAPER_TRIM_4KN[4].2,
        ours[6] - PAPER_TRIM_4KN[6].2
    );
    write(
        &data.join("trim.csv"),
        &csv(&["paper", "ours"], csv_rows.into_iter()),
    )?;
    Ok(())
}

/// Section 2: the three linear subsystems against the paper's formulas and printed ones.
fn transfer_function_section(
    out: &mut Out,
    params: &VehicleParams,
    plant: &Plant,
    tr: &Trim,
) -> Result<(), String> {
    let Out { md, t, data } = out;
    // ---- 2. transfer functions ----
    let lin = linearize(plant, tr);
    let model = lin.subsystems();
    let formulas = paper_formulas(plant, tr);
    let printed = paper_printed();
    let max_eig = lin
        .eigenvalues()
        .iter()
        .map(|c| c.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let _ = writeln!(
        md,
        "## 2. The three subsystems (paper section \"Linear Controllers\")\n\n\
         Fin inputs are each fin's deflection with both fins of the pair moving (the paper's \
         delta_s = delta_s1 + delta_s2 is the sum: halve our fin gains to compare), rad; n in \
         rpm. \"formula\" is the paper's own reduced formula with our parameters.\n"
    );
    let mut rows = Vec::new();
    let names = ["G_z = z/delta_s", "G_psi = psi/delta_r", "G_u = u/n"];
    let pick = |s: &auv_fmu::linearize::Subsystems, i: usize| match i {
        0 => s.g_z.clone(),
        1 => s.g_psi.clone(),
        _ => s.g_u.clone(),
    };
    let mut tf_csv = String::from("subsystem,source,numerator (monic),denominator (monic)\n");
    for (i, name) in names.iter().enumerate() {
        let (m, f, p) = (
            pick(&model, i).monic(),
            pick(&formulas, i).monic(),
            pick(&printed, i).monic(),
        );
        // The damping term (the s^(n-1) coefficient) and the gain, the two numbers that differ.
        let damp = |tf: &TransferFunction| tf.den[1];
        let gain = |tf: &TransferFunction| tf.num[tf.num.len() - 1];
        let per_sum = if i < 2 { 0.5 } else { 1.0 };
        let comment = match i {
            0 => format!(
                "pitch damping {:.3} (model) / {:.3} (formula) against the printed {:.3}, which \
                 does not follow from the paper's own M_uq; gain per unit of the paper's summed \
                 delta_s {:.2} against {:.3}",
                damp(&m),
                damp(&f),
                damp(&p),
                gain(&m) * per_sum,
                gain(&p)
            ),
            1 => format!(
                "yaw damping {:.3} / {:.3} against the printed {:.3}; gain per summed delta_r \
                 {:.2} against {:.3}: same sign, ours ~{:.1}x",
                damp(&m),
                damp(&f),
                damp(&p),
                gain(&m) * per_sum,
                gain(&p),
                gain(&m) * per_sum / gain(&p)
            ),
            _ => format!(
                "pole {:.3} / {:.3} 1/s against the printed {:.4}: the printed 1.6 is -X_uu \
                 without the 2U of the linearised drag; gain {:.2e} against {:.2e} (unstated \
                 thrust slope)",
                damp(&m),
                damp(&f),
                damp(&p),
                gain(&m),
                gain(&p)
            ),
        };
        rows.push(vec![
            name.to_string(),
            tf_text(&m),
            tf_text(&f),
            tf_text(&p),
            comment,
        ]);
        for (src, tf) in [("model", &m), ("paper formula", &f), ("paper printed", &p)] {
            let j = |v: &[f64]| {
                v.iter()
                    .map(|c| format!("{c:.6e}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            let _ = writeln!(tf_csv, "{name},{src},{},{}", j(&tf.num), j(&tf.den));
        }
        t.transfer_functions.push(Row {
            label: name.to_string(),
            values: vec![(damp(&p), damp(&m)), (gain(&p), gain(&m) * per_sum)],
        });
    }
    md_table(
        md,
        &[
            "subsystem",
            "model (full Jacobian block)",
            "paper's formula, our parameters",
            "paper as printed",
            "comment",
        ],
        &rows,
    );
    let _ = writeln!(
        md,
        "Trend: the structure (a double integrator with a damped pair in depth, an integrator \
         with a lag in heading, a first-order speed loop) is the paper's; the coefficients are \
         not, and the printed ones do not follow from the paper's own table. None of the three \
         shows the instability: the full A has a real eigenvalue at {max_eig:+.3} 1/s (the Munk \
         moments act through w and v, which these blocks hold at trim; MODEL.md 8).\n"
    );
    if let Ok(text) = linearize_report(params, SpeedArg::Mps(U_REF), false) {
        if let Some(why) = text.split("\nWhy they differ:\n").nth(1) {
            let _ = writeln!(
                md,
                "Why they differ (from `auv-fmu linearize`):\n\n{}\n",
                why.trim_end()
            );
        }
    }
    write(&data.join("transfer_functions.csv"), &tf_csv)?;
    Ok(())
}

/// Section 3: the depth step with and without x_g = 8 mm.
fn depth_step_section(out: &mut Out, r: &Results) -> Result<(), String> {
    let Out { md, t, data } = out;
    // ---- 3. depth step with and without x_g ----
    write(
        &data.join("depth_step_nominal.csv"),
        &step_csv(&r.depth_nominal),
    )?;
    write(&data.join("depth_step_xg8mm.csv"), &step_csv(&r.depth_xg))?;
    let _ = writeln!(
        md,
        "## 3. Depth step to 60 m at 4 kn, with and without x_g = 8 mm (paper figure \
         `fig_xcg_var`)\n\n\
         Conventional autopilot, constant references z_ref = 60 m, u_ref = 4 kn, y_ref = 0 \
         (heading north), phi_ref = 0, from the vehicle's own level trim at the surface (roll \
         {:.2} deg); the autopilot's feed-forwards are the nominal vehicle's. The paper prints \
         no numbers for this run; its text is quoted.\n",
        deg(r.depth_nominal[0].phi)
    );
    let mn = step_metrics(&r.depth_nominal);
    let mx = step_metrics(&r.depth_xg);
    let paper_text = |label: &str| match label {
        "roll at start (deg)" => format!("{}", paper::ROLL_START_DEG),
        "roll, highest after start (deg)" => "\"a minor undershoot\", then 0".into(),
        "|z - 60| at the end (m)" => "depth reached in both cases".into(),
        "stern, mean of the last 50 s (deg)" => "\"slight alterations in trim values\"".into(),
        _ => "-".into(),
    };
    let mut rows = Vec::new();
    for ((label, a), (_, b)) in mn.iter().zip(&mx) {
        rows.push(vec![label.to_string(), f4(*a), f4(*b), paper_text(label)]);
        t.depth_step.push(Row {
            label: label.to_string(),
            values: vec![(f64::NAN, *a), (f64::NAN, *b)],
        });
    }
    md_table(md, &["", "x_g = 0", "x_g = 8 mm", "paper (text)"], &rows);
    let d_stern = mx[6].1 - mn[6].1;
    let d_pitch = mx[4].1 - mn[4].1;
    let reached = mn[2].1 < 0.5 && mx[2].1 < 0.5;
    let _ = writeln!(
        md,
        "![Depth step with and without x_g = 8 mm](depth_step.png)\n\n\
         Trend: {}; the roll is nulled from {:.2} deg within {:.1} s and overshoots to {:+.2} \
         deg (the paper's \"minor undershoot\"). The 8 mm CG shift moves the level-flight \
         stern by {d_stern:+.2} deg and the pitch by {d_pitch:+.2} deg (the paper's \"slight \
         alterations in trim values\"); the depth loop's integral action (gains.k_id, with \
         anti-windup) takes up the trim change, so the depth offset at the end is {:.3} m, at \
         the cost of a {:.2} m overshoot. The depth reference is rate-limited (0.25 m/s, the \
         autopilot's dive ramp), so the 60 m dive from the surface stays in the linear range: \
         the stern reaches {:.1} deg and the pitch {:.1} deg (the 15 deg fin limit and the 20 \
         deg limit of theta_ref are not reached).\n",
        if reached {
            "as in the paper, both runs reach 60 m"
        } else {
            "**unlike the paper, a run does not settle at 60 m**"
        },
        mn[7].1,
        mn[10].1,
        mn[9].1,
        mx[2].1,
        mx[1].1,
        mn[5].1.max(mx[5].1),
        mn[3].1.max(mx[3].1)
    );
    Ok(())
}

/// Section 4: the depth step in the paper's ocean current, beside still water.
fn ocean_current_section(out: &mut Out, r: &Results) -> Result<(), String> {
    let Out { md, t, data } = out;
    // ---- 4. ocean current ----
    write(&data.join("ocean_current.csv"), &step_csv(&r.current))?;
    let c = &r.current;
    let cp = CurrentParams::paper_scenario();
    let at = |t0: f64| {
        c.iter()
            .min_by(|a, b| (a.t - t0).abs().total_cmp(&(b.t - t0).abs()))
            .expect("samples")
    };
    let after_in = |c: &[StepSample], t0: f64, f: &dyn Fn(&StepSample) -> f64| {
        c.iter()
            .filter(|s| s.t >= t0)
            .map(f)
            .fold(0.0f64, |m, v| m.max(v.abs()))
    };
    let after = |t0: f64, f: &dyn Fn(&StepSample) -> f64| after_in(c, t0, f);
    let nc_ = &r.depth_nominal;
    let still = [
        0.0,
        0.0,
        0.0,
        after_in(nc_, 0.0, &|s| s.speed - U_REF),
        after_in(nc_, 10.0, &|s| s.speed - U_REF),
        nc_.last().expect("samples").ground_speed,
        (nc_.last().expect("samples").z - Z_REF).abs(),
        nc_.iter()
            .find(|p| p.z >= 0.9 * Z_REF)
            .map_or(f64::NAN, |p| p.t),
        nc_.iter().map(|p| p.y.abs()).fold(0.0, f64::max),
        nc_.last().expect("samples").y.abs(),
    ];
    let rows_c: Vec<(&str, String, f64)> = vec![
        (
            "U_c at t = 0 (m/s)",
            format!("{}", paper::CURRENT_START_MPS),
            at(0.0).current_speed,
        ),
        ("U_c at t = 5 s (m/s)", "-".into(), at(5.0).current_speed),
        (
            "U_c at the end (m/s)",
            format!("{} (steady)", paper::CURRENT_STEADY_MPS),
            c.last().expect("samples").current_speed,
        ),
        (
            "largest |U - U_ref|, through water (m/s)",
            "\"a minute difference\"".into(),
            after(0.0, &|s| s.speed - U_REF),
        ),
        (
            "largest |U - U_ref| after 10 s (m/s)",
            "\"persists for very few seconds\"".into(),
            after(10.0, &|s| s.speed - U_REF),
        ),
        (
            "ground speed at the end (m/s)",
            "-".into(),
            c.last().expect("samples").ground_speed,
        ),
        (
            "|z - 60| at the end (m)",
            "\"follows the desired depth\"".into(),
            (c.last().expect("samples").z - Z_REF).abs(),
        ),
        (
            "time to 90 % of 60 m (s)",
            "-".into(),
            c.iter()
                .find(|p| p.z >= 0.9 * Z_REF)
                .map_or(f64::NAN, |p| p.t),
        ),
        (
            "|y| largest (m)",
            "-".into(),
            c.iter().map(|p| p.y.abs()).fold(0.0, f64::max),
        ),
        (
            "|y| at the end (m)",
            "-".into(),
            c.last().expect("samples").y.abs(),
        ),
    ];
    let _ = writeln!(
        md,
        "## 4. Ocean current (paper figure `fig_oc`)\n\n\
         The run of section 3 (nominal vehicle) with CurrentParams::paper_scenario(): U_c from \
         {} m/s with zeta = {} 1/s to {} m/s, alpha_c = {} rad, beta_c = {} rad (MODEL.md 7: \
         fixed in NED), no noise. The speed loop controls the speed through water.\n",
        cp.U_c0,
        cp.zeta,
        cp.mu_mean / cp.zeta,
        cp.alpha_c,
        cp.beta_c
    );
    let mut rows = Vec::new();
    for ((label, p, o), s0) in rows_c.iter().zip(still) {
        let label = label.to_string();
        rows.push(vec![label.clone(), f4(*o), f4(s0), p.clone()]);
        t.ocean_current.push(Row {
            label,
            values: vec![(p.parse().unwrap_or(f64::NAN), *o), (f64::NAN, s0)],
        });
    }
    md_table(
        md,
        &[
            "",
            "ours, with current",
            "ours, still water (section 3)",
            "paper (text)",
        ],
        &rows,
    );
    let _ = writeln!(
        md,
        "![Speed, depth and U_c with the ocean current](ocean_current.png)\n\n\
         Trend: as in the paper, U_c decays from 0.5 to 0.25 m/s within a few seconds and the \
         depth is reached ({:.3} m off at the end). The speed through water is not held as \
         tightly as the paper's \"minute difference\": up to {:.3} m/s off at the current's \
         onset, then a deficit of {:.3} m/s through the dive, as large in still water ({:.3} \
         m/s): the speed loop is a PD (no integral action) and its feed-forward is the level \
         trim's n, so it is the dive, not the current. The mostly eastward current pushes the \
         vehicle up to {:.2} m off y = 0 during the dive; the integral cross-track law takes it \
         back to {:.2} m at the end (the paper does not show y).\n",
        rows_c[6].2, rows_c[3].2, rows_c[4].2, still[4], rows_c[8].2, rows_c[9].2
    );
    Ok(())
}

/// Section 5: the lawnmower survey with both controllers.
fn lawnmower_section(out: &mut Out, r: &Results) -> Result<(), String> {
    let Out { md, t, data } = out;
    // ---- 5. lawnmower ----
    let nom_c = r.mission(Variation::Nominal, Conventional);
    let nom_s = r.mission(Variation::Nominal, Smc);
    let comb_c = r.mission(Variation::Combined, Conventional);
    let comb_s = r.mission(Variation::Combined, Smc);
    write(&data.join("lawnmower_conventional.csv"), &track_csv(nom_c))?;
    write(&data.join("lawnmower_smc.csv"), &track_csv(nom_s))?;
    write(
        &data.join("lawnmower_combined_conventional.csv"),
        &track_csv(comb_c),
    )?;
    write(&data.join("lawnmower_combined_smc.csv"), &track_csv(comb_s))?;
    let path = auv_fmu::guidance::Lawnmower {
        legs: r.settings.legs,
        ..Default::default()
    }
    .path()
    .map_err(|e| e.to_string())?;
    let mut pts = Vec::new();
    for seg in path.segments() {
        let n = (seg.length() / 0.5).ceil() as usize;
        for k in 0..=n {
            let p = seg.point_at(seg.length() * k as f64 / n as f64);
            pts.push(vec![p[0], p[1]]);
        }
    }
    write(
        &data.join("lawnmower_path.csv"),
        &csv(&["x [m]", "y [m]"], pts.into_iter()),
    )?;
    let _ = writeln!(
        md,
        "## 5. Lawnmower survey, both controllers (paper figures `fig_smcpidlm`, `fig_smcpid`)\n\n\
         MODEL.md 10: from trim at 60 m heading north, {} legs of 200 m 50 m apart, semicircular \
         turns of 25 m, 4 kn, controller period 0.05 s; cross-track PI guidance (integral \
         cross-track law with anti-windup) with the arc's course rate as feed-forward, an \
         integral depth law; inner pitch and yaw loops linear (conventional) or sliding mode \
         (SMC), both from the discrete-time design for the controller period \
         (docs/autopilot-design.md). The SMC's boundary layer is part of that design \
         (Phi = gamma3 / K_d): inside it the law is the linear one, so while the sliding \
         variable stays within the layer SMC and conventional give the same commands.\n",
        r.settings.legs
    );
    let mut rows = Vec::new();
    for (label, a, b) in [
        (
            "cross-track RMSE (m)",
            nom_c.cross_track_rmse,
            nom_s.cross_track_rmse,
        ),
        (
            "largest |e_ct| (m)",
            nom_c.cross_track_max,
            nom_s.cross_track_max,
        ),
        (
            "time to complete (s)",
            nom_c.time_to_complete.unwrap_or(f64::NAN),
            nom_s.time_to_complete.unwrap_or(f64::NAN),
        ),
        (
            "largest |z - 60| after 60 s (m)",
            nom_c.depth_error_max_after_60s,
            nom_s.depth_error_max_after_60s,
        ),
        (
            "largest fin command (deg)",
            deg(nom_c.max_fin),
            deg(nom_s.max_fin),
        ),
        (
            "combined case: cross-track RMSE (m)",
            comb_c.cross_track_rmse,
            comb_s.cross_track_rmse,
        ),
    ] {
        rows.push(vec![label.to_string(), f4(a), f4(b)]);
        t.lawnmower.push(Row {
            label: label.to_string(),
            values: vec![(f64::NAN, a), (f64::NAN, b)],
        });
    }
    md_table(md, &["", "conventional", "SMC"], &rows);
    let _ = writeln!(
        md,
        "![Lawnmower in XY, both controllers](lawnmower.png)\n\n\
         ![Lawnmower in XY, combined case](lawnmower_combined.png)\n\n\
         Trend: as in the paper both controllers fly the survey. {}{}\n",
        if same(nom_c.cross_track_rmse, nom_s.cross_track_rmse)
            && same(comb_c.cross_track_rmse, comb_s.cross_track_rmse)
        {
            "Both controllers give the same numbers, nominal and combined (equal to 1e-6, far \
             below the printed digits): the errors stay inside SMC's boundary layer all survey \
             long, where SMC is the linear law up to rounding, so the two are one controller \
             here and the paper's conventional-against-SMC comparison cannot be made. "
        } else {
            ""
        },
        if comb_c.cross_track_rmse > 1.5 * comb_s.cross_track_rmse {
            "As in its figure `fig_smcpid`, the conventional controller drifts more in the \
             combined case."
        } else {
            "Unlike its figure `fig_smcpid`, the conventional controller does not drift more \
             than SMC in the combined case: both stay within centimetres of the path (section 6)."
        }
    );
    Ok(())
}

/// Section 6: the cross-track RMSE over the coefficient and buoyancy variations.
fn rmse_section(out: &mut Out, r: &Results) -> Result<(), String> {
    let Out { md, t, data } = out;
    // ---- 6. RMSE tables ----
    let nom_c = r.mission(Variation::Nominal, Conventional);
    let nom_s = r.mission(Variation::Nominal, Smc);
    let comb_c = r.mission(Variation::Combined, Conventional);
    let comb_s = r.mission(Variation::Combined, Smc);
    let _ = writeln!(
        md,
        "## 6. Robustness: cross-track RMSE (paper tables `coeff_var_lm`, `Buoyancy_var_lm`)\n\n\
         y RMSE of the paper = our cross-track RMSE over the whole survey, turns included \
         (MODEL.md 10), m. One parameter varied at a time in the simulated vehicle; the \
         autopilot keeps the nominal design. 340 g is the nominal vehicle (MODEL.md 2).\n"
    );
    let rm = |v: Variation, k: ControllerKind| r.mission(v, k).cross_track_rmse;
    let mut rows = Vec::new();
    let mut coeff_comments = Vec::new();
    // All single variations (coefficients and buoyancy), for the spreads.
    let mut ours_all: [Vec<f64>; 2] = [vec![], vec![]];
    let mut paper_all: [Vec<f64>; 2] = [vec![], vec![]];
    for (name, pc, ps) in paper::COEFF_VAR_LM {
        let mut ours = [[0.0; 3]; 2];
        for (j, f) in [0.75, 1.0, 1.25].into_iter().enumerate() {
            let v = if f == 1.0 {
                Variation::Nominal
            } else {
                Variation::Coefficient(name, f)
            };
            ours[0][j] = rm(v, Conventional);
            ours[1][j] = rm(v, Smc);
            let label = if f == 1.0 {
                format!("{name} 0 % (nominal)")
            } else {
                format!("{name} {:+.0} %", (f - 1.0) * 100.0)
            };
            rows.push(vec![
                label.clone(),
                format!("{:.3}", pc[j]),
                f4(ours[0][j]),
                format!("{:.3}", ps[j]),
                f4(ours[1][j]),
            ]);
            t.rmse.push(Row {
                label,
                values: vec![(pc[j], ours[0][j]), (ps[j], ours[1][j])],
            });
            for (i, (p, o)) in [(pc[j], ours[0][j]), (ps[j], ours[1][j])]
                .into_iter()
                .enumerate()
            {
                paper_all[i].push(p);
                ours_all[i].push(o);
            }
        }
        let dir = |a: f64, b: f64| {
            if (b - a).abs() < 5e-5 {
                "flat"
            } else if b > a {
                "up"
            } else {
                "down"
            }
        };
        coeff_comments.push(format!(
            "{name} -25 % -> +25 %: paper conventional {} ({:+.3}), SMC {} ({:+.3}); ours \
             conventional {} ({:+.4}), SMC {} ({:+.4})",
            dir(pc[0], pc[2]),
            pc[2] - pc[0],
            dir(ps[0], ps[2]),
            ps[2] - ps[0],
            dir(ours[0][0], ours[0][2]),
            ours[0][2] - ours[0][0],
            dir(ours[1][0], ours[1][2]),
            ours[1][2] - ours[1][0],
        ));
    }
    let header = [
        "experiment",
        "paper conventional",
        "ours conventional",
        "paper SMC",
        "ours SMC",
    ];
    md_table(md, &header, &rows);
    for c in &coeff_comments {
        let _ = writeln!(md, "- {c}");
    }
    md.push('\n');

    let mut rows = Vec::new();
    let mut b_ours = [vec![], vec![]];
    for (g, pc, ps) in paper::BUOYANCY_VAR_LM {
        let v = if g == 340.0 {
            Variation::Nominal
        } else {
            Variation::Buoyancy(g)
        };
        let (oc, os) = (rm(v, Conventional), rm(v, Smc));
        b_ours[0].push(oc);
        b_ours[1].push(os);
        let label = format!("(B - W)/g = {g:.0} g");
        rows.push(vec![
            label.clone(),
            format!("{pc:.3}"),
            f4(oc),
            format!("{ps:.3}"),
            f4(os),
        ]);
        t.rmse.push(Row {
            label,
            values: vec![(pc, oc), (ps, os)],
        });
        if g != 340.0 {
            paper_all[0].push(pc);
            paper_all[1].push(ps);
            ours_all[0].push(oc);
            ours_all[1].push(os);
        }
    }
    md_table(md, &header, &rows);
    let trend = |v: &[f64]| {
        if v.windows(2).all(|w| w[1] < w[0]) {
            "falls monotonically"
        } else if v.windows(2).all(|w| w[1] > w[0]) {
            "rises monotonically"
        } else {
            "is not monotone"
        }
    };
    let _ = writeln!(
        md,
        "- buoyancy 100 -> 1000 g: paper conventional falls monotonically ({:+.3}), SMC flat \
         ({:+.3}); ours conventional {} ({:+.4}), SMC {} ({:+.4})\n",
        paper::BUOYANCY_VAR_LM[3].1 - paper::BUOYANCY_VAR_LM[0].1,
        paper::BUOYANCY_VAR_LM[3].2 - paper::BUOYANCY_VAR_LM[0].2,
        trend(&b_ours[0]),
        b_ours[0][3] - b_ours[0][0],
        trend(&b_ours[1]),
        b_ours[1][3] - b_ours[1][0],
    );

    let (cc, cs) = (comb_c.cross_track_rmse, comb_s.cross_track_rmse);
    let (nc, ns) = (nom_c.cross_track_rmse, nom_s.cross_track_rmse);
    let spread = |v: &[f64]| {
        v.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
            - v.iter().fold(f64::INFINITY, |a, &b| a.min(b))
    };
    let rows = vec![
        vec![
            "combined (x_g 8 mm, X_uu +50 %, 0.1 m/s at beta_c 20 deg)".to_string(),
            format!("{:.3}", paper::COMBINED.0),
            f4(cc),
            format!("{:.3}", paper::COMBINED.1),
            f4(cs),
        ],
        vec![
            "combined / nominal".to_string(),
            format!("{:.2}", paper::COMBINED.0 / 0.504),
            format!("{:.2}", cc / nc),
            format!("{:.2}", paper::COMBINED.1 / 1.614),
            format!("{:.2}", cs / ns),
        ],
        vec![
            "spread (max - min) over the 10 single variations".to_string(),
            format!("{:.3}", spread(&paper_all[0])),
            f4(spread(&ours_all[0])),
            format!("{:.3}", spread(&paper_all[1])),
            f4(spread(&ours_all[1])),
        ],
        vec![
            "spread / nominal".to_string(),
            format!("{:.3}", spread(&paper_all[0]) / 0.504),
            format!("{:.3}", spread(&ours_all[0]) / nc),
            format!("{:.3}", spread(&paper_all[1]) / 1.614),
            format!("{:.3}", spread(&ours_all[1]) / ns),
        ],
    ];
    t.rmse.push(Row {
        label: "combined".into(),
        values: vec![(paper::COMBINED.0, cc), (paper::COMBINED.1, cs)],
    });
    t.rmse.push(Row {
        label: "spread".into(),
        values: vec![
            (spread(&paper_all[0]), spread(&ours_all[0])),
            (spread(&paper_all[1]), spread(&ours_all[1])),
        ],
    });
    md_table(md, &header, &rows);
    let same_spread = same(spread(&ours_all[1]), spread(&ours_all[0]));
    let smc_tighter = !same_spread && spread(&ours_all[1]) < spread(&ours_all[0]);
    let conv_degrades_more = cc / nc > 1.5 * (cs / ns);
    let _ = writeln!(
        md,
        "Trend, honestly: our RMSEs are {:.0}x (conventional) and {:.0}x (SMC) below the \
         paper's, because the feed-forwards (trim, turn rudder, course rate) and the integral \
         laws do most of the work and the paper's manoeuvre and gains are unknown; \
         SMC/conventional at nominal is {:.2} here against the paper's {:.2}.{} SMC's spread over \
         the variations is {} the conventional one's ({:.4} against {:.4} m; the paper: {:.3} \
         against {:.3}), {}. The paper's main claim, the conventional controller degrading much \
         more than SMC in the combined case ({:.1}x against {:.2}x), is {}: ours go {:.1}x and \
         {:.1}x. The combined case has a side current, whose cross-track component changes \
         sign with every leg: the integral cross-track law removes the \
         steady offset on each straight leg, but it has to rebuild after every turn, and the \
         RMSE is over the whole survey, turns included. That is the shared outer loop, which \
         SMC does not replace.\n",
        0.504 / nc,
        1.614 / ns,
        ns / nc,
        1.614 / 0.504,
        if ours_all[0]
            .iter()
            .zip(&ours_all[1])
            .all(|(a, b)| same(*a, *b))
            && same(cc, cs)
        {
            " Every row is the same for both controllers (equal to 1e-6): with the sampled \
             design, SMC's boundary layer makes it the linear law for errors as small as \
             these, and the errors never leave the layer, so the two columns are one \
             controller and the comparison with the paper's SMC column says nothing about \
             sliding mode."
        } else {
            ""
        },
        if smc_tighter {
            "smaller than"
        } else if same_spread {
            "equal to"
        } else {
            "not smaller than"
        },
        spread(&ours_all[1]),
        spread(&ours_all[0]),
        spread(&paper_all[1]),
        spread(&paper_all[0]),
        if smc_tighter {
            "the paper's trend, though both are millimetres"
        } else {
            "not the paper's trend"
        },
        paper::COMBINED.0 / 0.504,
        paper::COMBINED.1 / 1.614,
        if conv_degrades_more {
            "reproduced"
        } else {
            "**not** reproduced"
        },
        cc / nc,
        cs / ns,
    );
    let mut rmse_csv = String::from(
        "experiment,paper conventional [m],ours conventional [m],paper SMC [m],ours SMC [m]\n",
    );
    for row in &t.rmse {
        let _ = writeln!(
            rmse_csv,
            "{},{:.6e},{:.6e},{:.6e},{:.6e}",
            row.label, row.values[0].0, row.values[0].1, row.values[1].0, row.values[1].1
        );
    }
    write(&data.join("rmse.csv"), &rmse_csv)?;
    Ok(())
}

/// Section 7: SMC chattering, the boundary layer against the paper's sgn.
fn chattering_section(out: &mut Out, r: &Results) -> Result<(), String> {
    let Out { md, t, data } = out;
    // ---- 7. SMC chattering ----
    let nom_c = r.mission(Variation::Nominal, Conventional);
    let nom_s = r.mission(Variation::Nominal, Smc);
    let sgn = r.mission(Variation::SmcSign, Smc);
    let g = auv_fmu::control::Gains::default();
    let cases = [
        ("SMC, Phi = 0 (sgn)", sgn),
        ("SMC, designed boundary layer (default)", nom_s),
        ("conventional (reference)", nom_c),
    ];
    let mut rows = Vec::new();
    let mut chat_csv = String::from(
        "case,stern rate RMS [deg/s],rudder rate RMS [deg/s],all fins rate RMS [deg/s],cross-track RMSE [m],fin saturation fraction\n",
    );
    for (label, s) in cases {
        let (st, ru, all) = fin_rate_rms(s, CONTROL_DT);
        rows.push(vec![
            label.to_string(),
            format!("{st:.2}"),
            format!("{ru:.2}"),
            format!("{all:.2}"),
            f4(s.cross_track_rmse),
            format!("{:.3}", s.fin_saturation_fraction),
        ]);
        let _ = writeln!(
            chat_csv,
            "{label},{st:.6e},{ru:.6e},{all:.6e},{:.6e},{:.6e}",
            s.cross_track_rmse, s.fin_saturation_fraction
        );
        t.chattering.push(Row {
            label: label.to_string(),
            values: vec![
                (f64::NAN, st),
                (f64::NAN, ru),
                (f64::NAN, all),
                (f64::NAN, s.cross_track_rmse),
            ],
        });
    }
    write(&data.join("chattering.csv"), &chat_csv)?;
    let window = |s: &MissionSummary| -> Vec<(f64, f64)> {
        s.trajectory
            .iter()
            .filter(|p| p.t >= RUDDER_WINDOW.0 && p.t <= RUDDER_WINDOW.1 + 1e-9)
            .map(|p| (p.t, deg((p.delta_r1 + p.delta_r2) / 2.0)))
            .collect()
    };
    let (w0, w1, w2) = (window(sgn), window(nom_s), window(nom_c));
    let n = w0.len().min(w1.len()).min(w2.len());
    write(
        &data.join("rudder_window.csv"),
        &csv(
            &[
                "t [s]",
                "rudder SMC Phi=0 [deg]",
                "rudder SMC designed Phi [deg]",
                "rudder conventional [deg]",
            ],
            (0..n).map(|i| vec![w0[i].0, w0[i].1, w1[i].1, w2[i].1]),
        ),
    )?;
    let (_, _, a0) = fin_rate_rms(sgn, CONTROL_DT);
    let (_, _, a1) = fin_rate_rms(nom_s, CONTROL_DT);
    let _ = writeln!(
        md,
        "## 7. SMC chattering: boundary layer against the paper's sgn\n\n\
         RMS of d delta/dt of the commanded fins (backward differences at the 20 Hz controller \
         rate) over the whole nominal survey; gamma3 = {:.0} deg, the fin limit. The paper gives \
         no number (it names chattering as SMC's cost). The plant has no fin-rate limit, so \
         the sgn law's switching reaches the hydrodynamics unfiltered.\n",
        deg(g.smc_yaw.gamma3)
    );
    md_table(
        md,
        &[
            "",
            "stern rate RMS (deg/s)",
            "rudder rate RMS (deg/s)",
            "all fins (deg/s)",
            "cross-track RMSE (m)",
            "fin-saturated fraction",
        ],
        &rows,
    );
    let _ = writeln!(
        md,
        "![Rudder command over 20 s, sgn against boundary layer](smc_chattering.png)\n\n\
         Trend: the sgn law chatters, {:.0}x the fin rate of the boundary layer ({a0:.1} \
         against {a1:.1} deg/s, the fins at their limit {:.0} % of the time), as the paper's \
         remark on chattering expects; the designed boundary layer (Phi = gamma3 / K_d) \
         removes it. {} (cross-track RMSE {:.4} against {:.4} m). {}\n",
        a0 / a1.max(1e-12),
        100.0 * sgn.fin_saturation_fraction,
        if sgn.cross_track_rmse <= nom_s.cross_track_rmse {
            "The tracking does not suffer from the chattering: with no fin-rate limit or \
             actuator lag in the plant, the switching averages out like a very high gain; on \
             real fins it would cost wear and energy instead"
        } else {
            "The sgn law also tracks worse than the designed boundary layer"
        },
        sgn.cross_track_rmse,
        nom_s.cross_track_rmse,
        if same(
            fin_rate_rms(nom_s, CONTROL_DT).2,
            fin_rate_rms(nom_c, CONTROL_DT).2
        ) && same(nom_s.cross_track_rmse, nom_c.cross_track_rmse)
        {
            "With the boundary layer SMC's rows equal the conventional ones: the sliding \
             variable stays inside the layer, where the law is linear with the designed gains."
        } else {
            ""
        }
    );
    Ok(())
}

/// Section 8: the coupled system in an external master (text only; the figure is drawn from
/// the FMUs by scripts/plot_paper.py).
fn coupled_section(md: &mut String) {
    let _ = writeln!(
        md,
        "## 8. The coupled system in an external master\n\n\
         Not in the paper: the shipped `dist/AUVSystem.ssp` (AUVPlant and AUVAutopilot \
         connected port to port) run in fmpy's `simulate_ssp`, a Jacobi-type master (the plant \
         receives each command one communication step after the autopilot computed it), next \
         to AUVMission (plant, autopilot and guidance in one FMU) at the same control period, \
         both from their defaults (conventional controller; the SSP's vehicle is released at \
         the surface and dives on the depth-reference ramp, AUVMission starts at the trim at \
         60 m), at communication steps 0.02, 0.05 (the step the SSP is designed for) and 0.1 s \
         (the largest supported). Shown: roll, pitch and the mean stern and rudder commands \
         over the third leg (north along y = 100 m, 20 m clear of the turns), the first one \
         the SSP's vehicle flies level at depth, against the position along the leg so that \
         the two runs line up. Drawn by `scripts/plot_paper.py` from the FMUs in `dist/` (so `cargo \
         xtask dist` first); the legend gives each run's largest |roll| and fin-rate RMS on that \
         leg. The one-step delay of the Jacobi coupling shows only as a slightly different \
         transient out of the turn; neither run has a fin limit cycle. tests/python/test_ssp.py asserts issue 9's bounds (roll, fin rate, \
         track, depth) on the first 330 s of the same runs (the dive, two legs and two turns) \
         in fmpy, libcosim and Ecos, both controllers.\n\n\
         ![Roll, pitch and fins: AUVSystem.ssp in simulate_ssp against AUVMission](coupled_ssp.png)\n"
    );
}
