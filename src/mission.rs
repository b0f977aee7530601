//! Closed-loop missions in-process (MODEL.md 10-11): the plant [`Simulator`] (RK4, h = 0.01 s)
//! driven by the [`Autopilot`] and a [`PathFollower`] at the controller period (default
//! 0.05 s = 20 Hz, five RK4 steps per control step, commands held in between; 0.01 s gives the
//! same RMSE to 4 digits and costs ~20 % more), with the metrics of MODEL.md 10.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::control::{Autopilot, ControllerKind, Gains, References};
use crate::current::{CurrentParams, OceanCurrent};
use crate::dynamics::Plant;
use crate::error::ModelError;
use crate::guidance::{Lawnmower, Path, PathFollower};
use crate::params::VehicleParams;
use crate::sim::{Simulator, StepConfig};
use crate::trim::trim;

/// A mission scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionConfig {
    /// The simulated vehicle (variations go here).
    pub vehicle: VehicleParams,
    /// The vehicle the autopilot's feed-forwards are computed from (default: nominal).
    pub design: VehicleParams,
    pub current: CurrentParams,
    pub controller: ControllerKind,
    pub gains: Gains,
    pub survey: Lawnmower,
    /// A path to follow instead of the survey's (same depth and speed); must start at the
    /// origin heading north, where the vehicle starts.
    pub path: Option<Path>,
    /// Controller period, s (default 0.05; the metrics are sampled at this rate).
    pub control_dt: f64,
    pub step: StepConfig,
    /// Give up after this long, s (the nominal survey takes ~780 s).
    pub max_time: f64,
    /// Record a trajectory sample every this many control steps (0: none).
    pub record_every: usize,
}

impl Default for MissionConfig {
    fn default() -> Self {
        MissionConfig {
            vehicle: VehicleParams::default(),
            design: VehicleParams::default(),
            current: CurrentParams::default(),
            controller: ControllerKind::Conventional,
            gains: Gains::default(),
            survey: Lawnmower::default(),
            path: None,
            control_dt: 0.05,
            step: StepConfig::default(),
            max_time: 2000.0,
            record_every: 0,
        }
    }
}

/// One recorded instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub phi: f64,
    pub theta: f64,
    pub psi: f64,
    pub u: f64,
    pub cross_track: f64,
    pub psi_ref: f64,
    pub theta_ref: f64,
    pub n_rpm: f64,
    pub delta_s1: f64,
    pub delta_s2: f64,
    pub delta_r1: f64,
    pub delta_r2: f64,
    pub segment: usize,
}

/// What a mission produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionSummary {
    /// sqrt(mean(e_ct^2)) over every control step of the run, turns included, m.
    pub cross_track_rmse: f64,
    /// max |e_ct|, m.
    pub cross_track_max: f64,
    /// max |z - z_ref| after the first 60 s, m.
    pub depth_error_max_after_60s: f64,
    /// Mission time when the end of the last leg was passed, s (None: not completed).
    pub time_to_complete: Option<f64>,
    /// Integral of |thrust * u_r| dt, J.
    pub energy: f64,
    /// Largest fin command sent to the plant, rad.
    pub max_fin: f64,
    /// Largest fin demand before the clamp, rad.
    pub max_fin_demand: f64,
    /// Fraction of control steps with some fin at its limit.
    pub fin_saturation_fraction: f64,
    /// Largest |n| command, rpm.
    pub max_rpm: f64,
    /// Whether any state, output or command was not finite.
    pub any_nan: bool,
    /// Control steps taken.
    pub steps: usize,
    pub trajectory: Vec<Sample>,
}

/// Runs a mission to completion (or `max_time`).
// `%` instead of is_multiple_of: the workspace's rust-version is 1.80.
#[allow(unknown_lints, clippy::manual_is_multiple_of)]
pub fn run_mission(cfg: &MissionConfig) -> Result<MissionSummary, ModelError> {
    if !(cfg.control_dt > 0.0 && cfg.control_dt.is_finite()) {
        return Err(ModelError::input("control_dt", "must be finite and > 0"));
    }
    let plant = Plant::new(cfg.vehicle.clone())?;
    let design = Plant::new(cfg.design.clone())?;
    let speed = cfg.survey.speed;
    let depth = cfg.survey.depth;
    // The vehicle starts at its own trim (MODEL.md 10), at the origin, heading north; if the
    // variation has no level trim at this speed, at the design trim.
    let start_trim = trim(&plant, speed).or_else(|_| trim(&design, speed))?;
    let state = start_trim.state([0.0, 0.0, depth], 0.0);
    let current = OceanCurrent::new(cfg.current.clone())?;
    let mut sim = Simulator::new(plant, current, cfg.step, state, 0.0)?;
    let mut ap = Autopilot::new(cfg.controller, cfg.gains, &design, speed)?;
    ap.reset_depth_reference(depth);
    let path = match &cfg.path {
        Some(p) => p.clone(),
        None => cfg.survey.path()?,
    };
    let mut follower = PathFollower::new(path);

    let p = cfg.vehicle.clone();
    let dt = cfg.control_dt;
    let mut sum_sq = 0.0;
    let mut ct_max: f64 = 0.0;
    let mut depth_max: f64 = 0.0;
    let mut energy = 0.0;
    let mut max_fin: f64 = 0.0;
    let mut max_demand: f64 = 0.0;
    let mut saturated_steps = 0usize;
    let mut max_rpm: f64 = 0.0;
    let mut any_nan = false;
    let mut steps = 0usize;
    let mut time_to_complete = None;
    let mut trajectory = Vec::new();
    let max_steps = (cfg.max_time / dt).ceil() as usize;

    while steps < max_steps {
        let t = sim.time();
        let y = sim.outputs();
        let pos = Vector2::new(y.position[0], y.position[1]);
        // Ground velocity in NED for the course rate: R * nu (outputs give it in body axes).
        let (phi, theta, psi) = (y.euler[0], y.euler[1], y.euler[2]);
        let rot = crate::kinematics::rotation_zyx(phi, theta, psi);
        let v_ned = rot * y.velocity_ground;
        let track = follower.update(pos, Vector2::new(v_ned[0], v_ned[1]));
        if follower.is_complete() {
            time_to_complete = Some(t);
            break;
        }
        let refs = References {
            z: depth,
            u: speed,
            phi: 0.0,
            track,
        };
        let c = ap.step(&y, &refs, dt)?;
        let e = track.cross_track;
        sum_sq += e * e;
        ct_max = ct_max.max(e.abs());
        if t >= 60.0 {
            depth_max = depth_max.max((y.position[2] - depth).abs());
        }
        let fins = [c.delta_s1, c.delta_s2, c.delta_r1, c.delta_r2];
        let finite = fins.iter().all(|f| f.is_finite())
            && c.n_rpm.is_finite()
            && y.position
                .iter()
                .chain(y.euler.iter())
                .all(|v| v.is_finite());
        any_nan |= !finite;
        for f in fins {
            max_fin = max_fin.max(f.abs());
        }
        let demand = ap.unclamped.iter().fold(0.0f64, |m, f| m.max(f.abs()));
        max_demand = max_demand.max(demand);
        if fins.iter().any(|f| f.abs() >= p.fin_limit * (1.0 - 1e-12)) {
            saturated_steps += 1;
        }
        max_rpm = max_rpm.max(c.n_rpm.abs());
        let ns = c.n_rpm / 60.0;
        let thrust = p.a1 * ns * ns.abs() + p.a2 * ns + p.a3;
        energy += (thrust * y.nu_r[0]).abs() * dt;
        if cfg.record_every > 0 && steps % cfg.record_every == 0 {
            trajectory.push(Sample {
                t,
                x: y.position[0],
                y: y.position[1],
                z: y.position[2],
                phi,
                theta,
                psi,
                u: y.nu_r[0],
                cross_track: e,
                psi_ref: ap.psi_ref(),
                theta_ref: ap.theta_ref(),
                n_rpm: c.n_rpm,
                delta_s1: c.delta_s1,
                delta_s2: c.delta_s2,
                delta_r1: c.delta_r1,
                delta_r2: c.delta_r2,
                segment: follower.active_segment(),
            });
        }
        if !finite {
            break;
        }
        sim.set_controls(c);
        sim.advance(dt)?;
        steps += 1;
    }
    let n = steps.max(1) as f64;
    Ok(MissionSummary {
        cross_track_rmse: (sum_sq / n).sqrt(),
        cross_track_max: ct_max,
        depth_error_max_after_60s: depth_max,
        time_to_complete,
        energy,
        max_fin,
        max_fin_demand: max_demand,
        fin_saturation_fraction: saturated_steps as f64 / n,
        max_rpm,
        any_nan,
        steps,
        trajectory,
    })
}
