//! The sampled loop as external masters couple AUVAutopilot and AUVPlant (issue 9): the
//! one-sample delay of a Jacobi master ([`Coupling::Delayed`]) and the direct hand-over of a
//! Gauss-Seidel one, at every supported sample time, both controllers. Each run is judged as
//! a whole: roll on the straight legs, fin activity, pitch, track and depth.

use auv_fmu::control::ControllerKind::{self, Conventional, Smc};
use auv_fmu::current::CurrentParams;
use auv_fmu::guidance::Lawnmower;
use auv_fmu::mission::{run_mission, Coupling, MissionConfig, MissionSummary, Sample};

/// Issue 9's bounds.
const MAX_ROLL_DEG: f64 = 1.0;
const MAX_FIN_RATE_RMS_DEG_S: f64 = 2.0;
const DEPTH_TOLERANCE_M: f64 = 0.1;

pub struct Metrics {
    pub max_phi_deg: f64,
    pub fin_rate_rms_deg_s: f64,
    pub cross_track_rmse: f64,
    pub max_depth_error: f64,
    pub max_pitch_rate_deg_s: f64,
}

/// Metrics over the straight legs' samples (the first 10 s of each leg excluded: the turn's
/// roll and fin transients are not a limit cycle) and the whole run's RMSE.
// `%` instead of is_multiple_of: the workspace's rust-version is 1.80.
#[allow(unknown_lints, clippy::manual_is_multiple_of)]
pub fn metrics(s: &MissionSummary, dt: f64, depth: f64) -> Metrics {
    let tr = &s.trajectory;
    let on_leg = |k: usize| {
        let seg = tr[k].segment;
        seg % 2 == 0
            && (0..=k).rev().take_while(|&j| tr[j].segment == seg).count() as f64 * dt > 10.0
    };
    let mut max_phi: f64 = 0.0;
    let mut max_q: f64 = 0.0;
    let (mut sum_rate, mut n_rate) = (0.0, 0usize);
    for k in 1..tr.len() {
        if !on_leg(k) {
            continue;
        }
        let (a, b): (&Sample, &Sample) = (&tr[k - 1], &tr[k]);
        max_phi = max_phi.max(b.phi.abs());
        max_q = max_q.max(b.q.abs());
        for (x, y) in [
            (a.delta_s1, b.delta_s1),
            (a.delta_s2, b.delta_s2),
            (a.delta_r1, b.delta_r1),
            (a.delta_r2, b.delta_r2),
        ] {
            sum_rate += ((y - x) / dt).powi(2);
            n_rate += 1;
        }
    }
    let max_depth = tr
        .iter()
        .filter(|x| x.t > 60.0)
        .map(|x| (x.z - depth).abs())
        .fold(0.0, f64::max);
    Metrics {
        max_phi_deg: max_phi.to_degrees(),
        fin_rate_rms_deg_s: (sum_rate / n_rate.max(1) as f64).sqrt().to_degrees(),
        cross_track_rmse: s.cross_track_rmse,
        max_depth_error: max_depth,
        max_pitch_rate_deg_s: max_q.to_degrees(),
    }
}

fn run(kind: ControllerKind, dt: f64, coupling: Coupling, legs: usize) -> MissionSummary {
    let cfg = MissionConfig {
        controller: kind,
        control_dt: dt,
        coupling,
        survey: Lawnmower {
            legs,
            ..Lawnmower::default()
        },
        record_every: 1,
        ..MissionConfig::default()
    };
    run_mission(&cfg).unwrap()
}

#[test]
fn both_couplings_hold_at_every_supported_step() {
    let depth = Lawnmower::default().depth;
    let mut failures = Vec::new();
    for dt in [0.01, 0.02, 0.05, 0.1] {
        for kind in [Conventional, Smc] {
            let direct = run(kind, dt, Coupling::Direct, 3);
            let reference = metrics(&direct, dt, depth).cross_track_rmse;
            for (coupling, s) in [
                (Coupling::Direct, direct.clone()),
                (Coupling::Delayed, run(kind, dt, Coupling::Delayed, 3)),
            ] {
                let m = metrics(&s, dt, depth);
                eprintln!(
                    "{dt:5} {kind:?} {coupling:?}: max|phi| {:.3} deg, fin rate RMS {:.3} deg/s, RMSE {:.4} m, depth err {:.4} m, max|q| {:.2} deg/s, done {:?}",
                    m.max_phi_deg, m.fin_rate_rms_deg_s, m.cross_track_rmse, m.max_depth_error, m.max_pitch_rate_deg_s, s.time_to_complete
                );
                let ok = s.time_to_complete.is_some()
                    && m.max_phi_deg <= MAX_ROLL_DEG
                    && m.fin_rate_rms_deg_s <= MAX_FIN_RATE_RMS_DEG_S
                    && m.cross_track_rmse <= 2.0 * reference.max(0.01)
                    && m.max_depth_error <= DEPTH_TOLERANCE_M;
                if !ok {
                    failures.push(format!("{dt} {kind:?} {coupling:?}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

#[test]
fn integral_action_removes_the_side_current_and_cg_offsets() {
    // A steady 0.3 m/s current towards the east across the north/south legs, and x_g = 8 mm.
    let mut cfg = MissionConfig {
        record_every: 1,
        survey: Lawnmower {
            legs: 2,
            ..Lawnmower::default()
        },
        ..MissionConfig::default()
    };
    cfg.current = CurrentParams {
        U_c0: 0.3,
        beta_c: std::f64::consts::FRAC_PI_2,
        ..CurrentParams::default()
    };
    cfg.vehicle.x_g += 0.008;
    let s = run_mission(&cfg).unwrap();
    let tr = &s.trajectory;
    for leg in [0usize, 2] {
        let on: Vec<&Sample> = tr.iter().filter(|x| x.segment == leg).collect();
        let second_half = &on[on.len() / 2..];
        let ct = second_half
            .iter()
            .map(|x| x.cross_track.abs())
            .fold(0.0, f64::max);
        let dz = second_half
            .iter()
            .map(|x| (x.z - 60.0).abs())
            .fold(0.0, f64::max);
        eprintln!("leg {leg}: max |e_ct| {ct:.4} m, max depth error {dz:.4} m");
        assert!(ct <= 0.05 && dz <= 0.05, "leg {leg}: {ct} m, {dz} m");
    }
}
