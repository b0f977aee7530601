//! Closed-loop missions in-process (MODEL.md 10-11): the plant [`Simulator`] (RK4, h = 0.01 s)
//! driven by the [`Autopilot`] and a [`PathFollower`] at the controller period (default
//! 0.05 s = 20 Hz, five RK4 steps per control step, commands held in between; 0.01 s gives the
//! same RMSE to 4 digits and costs ~20 % more), with the metrics of MODEL.md 10.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::control::{Autopilot, ControllerKind, Gains, References};
use crate::current::{CurrentParams, OceanCurrent};
use crate::dynamics::Controls;
use crate::dynamics::Plant;
use crate::error::ModelError;
use crate::guidance::TrackReference;
use crate::guidance::{Lawnmower, Path, PathFollower};
use crate::params::VehicleParams;
use crate::sim::Outputs;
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
    /// How the commands reach the plant (in-process: direct).
    #[serde(default)]
    pub coupling: Coupling,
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
            coupling: Coupling::Direct,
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
    /// Body rates, rad/s.
    pub p: f64,
    pub q: f64,
    pub r: f64,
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

/// How the commands reach the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Coupling {
    /// The command computed at t_k drives the plant over [t_k, t_k+1] (in-process, a
    /// Gauss-Seidel master).
    #[default]
    Direct,
    /// One sample later, over [t_k+1, t_k+2]: what a Jacobi master (values exchanged only at
    /// communication points) does to the separate autopilot and plant FMUs.
    Delayed,
}

/// Guidance and autopilot for one control sample: the lawnmower (or any path) follower turns
/// the measured position into a track reference, the autopilot turns it into commands. Used
/// by [`ClosedLoop`] (run_mission, AUVMission) and by the AUVAutopilot FMU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GuidedAutopilot {
    pub ap: Autopilot,
    pub follower: PathFollower,
    /// Survey depth, m, and speed, m/s.
    pub depth: f64,
    pub speed: f64,
}

/// What one control sample saw and commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlSample {
    pub track: TrackReference,
    pub commands: Controls,
    /// The path was completed at this sample.
    pub complete: bool,
}

impl GuidedAutopilot {
    pub fn new(ap: Autopilot, path: Path, depth: f64, speed: f64) -> Self {
        GuidedAutopilot {
            ap,
            follower: PathFollower::new(path),
            depth,
            speed,
        }
    }

    /// Guidance then autopilot on the measurements `y`, roll reference `phi_ref` (rad), for
    /// sample time `dt` (s).
    pub fn command(
        &mut self,
        y: &Outputs,
        phi_ref: f64,
        dt: f64,
    ) -> Result<ControlSample, ModelError> {
        let pos = Vector2::new(y.position[0], y.position[1]);
        // Ground velocity in NED for the course rate: R * nu (outputs give it in body axes).
        let rot = crate::kinematics::rotation_zyx(y.euler[0], y.euler[1], y.euler[2]);
        let v_ned = rot * y.velocity_ground;
        let track = self.follower.update(pos, Vector2::new(v_ned[0], v_ned[1]));
        let refs = References {
            z: self.depth,
            u: self.speed,
            phi: phi_ref,
            track,
        };
        let commands = self.ap.step(y, &refs, dt)?;
        Ok(ControlSample {
            track,
            commands,
            complete: self.follower.is_complete(),
        })
    }
}

/// The one closed-loop stepper: guidance -> autopilot -> plant for one control sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoop {
    pub sim: Simulator,
    pub guided: GuidedAutopilot,
    pub coupling: Coupling,
    /// Control period, s.
    pub dt: f64,
    /// The command waiting for the next sample ([`Coupling::Delayed`]).
    held: Option<Controls>,
}

impl ClosedLoop {
    pub fn new(sim: Simulator, guided: GuidedAutopilot, coupling: Coupling, dt: f64) -> Self {
        ClosedLoop {
            sim,
            guided,
            coupling,
            dt,
            held: None,
        }
    }

    /// Takes the control sample at the present instant: measures, commands, and sets the
    /// plant's input for the next period (the plant is advanced by [`ClosedLoop::advance`]).
    pub fn sample(&mut self) -> Result<(Outputs, ControlSample), ModelError> {
        let y = self.sim.outputs();
        let s = self.guided.command(&y, 0.0, self.dt)?;
        let applied = match self.coupling {
            Coupling::Direct => s.commands,
            Coupling::Delayed => {
                // Before the first exchange the plant holds its own (trim) input.
                let prev = self.held.unwrap_or(*self.sim.controls());
                self.held = Some(s.commands);
                prev
            }
        };
        self.sim.set_controls(applied);
        Ok((y, s))
    }

    /// Advances the plant by `h` s on the commands set at the last sample.
    pub fn advance(&mut self, h: f64) -> Result<(), ModelError> {
        self.sim.advance(h)
    }

    /// Checks a restored loop (plant state, autopilot state).
    pub fn validate(&self) -> Result<(), String> {
        self.sim.validate().map_err(|e| e.to_string())?;
        self.guided.ap.validate()
    }
}

/// The loop of `cfg` at its start (MODEL.md 10): the vehicle at its own trim, at the origin,
/// heading north, at the survey depth; if the variation has no level trim at this speed, at
/// the design trim. The plant starts on the trim commands.
pub fn start(cfg: &MissionConfig, t0: f64) -> Result<ClosedLoop, ModelError> {
    if !(cfg.control_dt > 0.0 && cfg.control_dt.is_finite()) {
        return Err(ModelError::input("control_dt", "must be finite and > 0"));
    }
    let plant = Plant::new(cfg.vehicle.clone())?;
    let design = Plant::new(cfg.design.clone())?;
    let speed = cfg.survey.speed;
    let depth = cfg.survey.depth;
    let start_trim = trim(&plant, speed).or_else(|_| trim(&design, speed))?;
    let state = start_trim.state([0.0, 0.0, depth], 0.0);
    let current = OceanCurrent::new(cfg.current.clone())?;
    let mut sim = Simulator::new(plant, current, cfg.step, state, t0)?;
    sim.set_controls(start_trim.controls());
    let mut ap = Autopilot::new(cfg.controller, cfg.gains, &design, speed)?;
    ap.reset_depth_reference(depth);
    let path = match &cfg.path {
        Some(p) => p.clone(),
        None => cfg.survey.path()?,
    };
    let guided = GuidedAutopilot::new(ap, path, depth, speed);
    Ok(ClosedLoop::new(sim, guided, cfg.coupling, cfg.control_dt))
}

/// Runs a mission to completion (or `max_time`).
// `%` instead of is_multiple_of: the workspace's rust-version is 1.80.
#[allow(unknown_lints, clippy::manual_is_multiple_of)]
pub fn run_mission(cfg: &MissionConfig) -> Result<MissionSummary, ModelError> {
    let mut cl = start(cfg, 0.0)?;
    let depth = cfg.survey.depth;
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
        let t = cl.sim.time();
        let (y, sample) = cl.sample()?;
        if sample.complete {
            time_to_complete = Some(t);
            break;
        }
        let c = sample.commands;
        let (phi, theta, psi) = (y.euler[0], y.euler[1], y.euler[2]);
        let e = sample.track.cross_track;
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
        let ap = &cl.guided.ap;
        let demand = ap.unclamped.iter().fold(0.0f64, |m, f| m.max(f.abs()));
        max_demand = max_demand.max(demand);
        if fins.iter().any(|f| f.abs() >= p.fin_limit * (1.0 - 1e-12)) {
            saturated_steps += 1;
        }
        max_rpm = max_rpm.max(c.n_rpm.abs());
        let ns = c.n_rpm / 60.0;
        let thrust = p.propeller_thrust(ns);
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
                p: y.nu_r[3],
                q: y.nu_r[4],
                r: y.nu_r[5],
                segment: cl.guided.follower.active_segment(),
            });
        }
        if !finite {
            break;
        }
        cl.advance(dt)?;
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
