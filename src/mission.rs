//! Closed-loop missions in-process (MODEL.md 10-11): the plant [`Simulator`] (RK4, h = 0.01 s)
//! driven by the [`Autopilot`] and a [`PathFollower`] at the controller period (default
//! 0.05 s = 20 Hz, five RK4 steps per control step, commands held in between; 0.01 s gives the
//! same RMSE to 4 digits and costs ~20 % more), with the metrics of MODEL.md 10.

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::control::surface::surfaced;
use crate::control::{Autopilot, ControllerKind, Gains, References};
use crate::current::{CurrentParams, OceanCurrent};
use crate::dynamics::Controls;
use crate::dynamics::Plant;
use crate::error::ModelError;
use crate::float::float_equilibrium;
use crate::guidance::TrackReference;
use crate::guidance::{Lawnmower, Path, PathFollower};
use crate::params::VehicleParams;
use crate::sim::{Checkpoint, Simulator, StepConfig};
use crate::sim::{Measurement, Outputs};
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
    /// The survey at depth (the paper's) or the whole mission from launch to recovery.
    #[serde(default)]
    pub profile: Profile,
}

/// What a mission flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Profile {
    /// The paper's: starts trimmed at the survey depth, complete at the end of the last leg.
    #[default]
    Survey,
    /// Launch to recovery: starts floating at rest at the surface, gains speed there, dives
    /// to the survey depth, flies the survey, climbs back to the surface along the last
    /// leg's line; complete when the hull breaks the surface, where the propeller stops and
    /// the vehicle coasts to rest, floating.
    LaunchToRecovery,
}

/// Where a launch-to-recovery mission is (a survey-profile mission is always in `Survey`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Phase {
    /// At the surface, gaining speed on the first leg's course at the present depth.
    Launch,
    /// Dive to the survey depth and the survey itself.
    #[default]
    Survey,
    /// After the last leg: up to the surface along the last leg's line (the depth
    /// reference ramps to z = 0, so the vehicle arrives at the ramp's rate or slower).
    Climb,
    /// The hull broke the surface: propeller stopped, the fin loops on down to
    /// [`RECOVERY_NEUTRAL_SPEED_MPS`], then fins neutral; the vehicle coasts to rest, floating.
    Recovered,
}

/// Launch: the dive starts at this fraction of the survey speed (the fins need the flow).
pub const LAUNCH_SPEED_FRACTION: f64 = 0.9;
/// Recovered: below this speed through the water the fins go neutral, m/s.
pub const RECOVERY_NEUTRAL_SPEED_MPS: f64 = 0.6;
/// Launch: the propeller ramps to the trim speed over this time, s (about ten roll periods).
pub const LAUNCH_RAMP_S: f64 = 10.0;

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
            profile: Profile::Survey,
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
    pub phase: Phase,
}

/// What a mission produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionSummary {
    /// sqrt(mean(e_ct^2)) over every control step of the run, turns included, m.
    pub cross_track_rmse: f64,
    /// max |e_ct|, m.
    pub cross_track_max: f64,
    /// max |z - z_ref| after the first 60 s (launch to recovery: from 60 s after the survey
    /// depth is reached, during the survey), m.
    pub depth_error_max_after_60s: f64,
    /// Mission time when the end of the last leg was passed, s (None: not completed).
    pub time_to_complete: Option<f64>,
    /// Integral of |thrust * u_r| dt, J (tow energy).
    pub energy: f64,
    /// Shaft energy, the integral of 2 pi n Q dt, J (what the motor delivers; MODEL.md 12).
    pub shaft_energy: f64,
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
    pub profile: Profile,
    pub phase: Phase,
    /// Time spent in the launch, s (the propeller's soft start).
    #[serde(default)]
    pub launch_time: f64,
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
    /// The survey profile (the paper's).
    pub fn new(ap: Autopilot, path: Path, depth: f64, speed: f64) -> Self {
        Self::with_profile(ap, path, depth, speed, Profile::Survey)
    }

    pub fn with_profile(
        ap: Autopilot,
        path: Path,
        depth: f64,
        speed: f64,
        profile: Profile,
    ) -> Self {
        GuidedAutopilot {
            ap,
            follower: PathFollower::new(path),
            depth,
            speed,
            profile,
            phase: match profile {
                Profile::Survey => Phase::Survey,
                Profile::LaunchToRecovery => Phase::Launch,
            },
            launch_time: 0.0,
        }
    }

    /// Whether the mission is complete: the end of the last leg (survey profile), or back
    /// at the surface (launch to recovery).
    pub fn is_complete(&self) -> bool {
        match self.profile {
            Profile::Survey => self.follower.is_complete(),
            Profile::LaunchToRecovery => self.phase == Phase::Recovered,
        }
    }

    /// The next phase of a launch-to-recovery mission, from the measurements.
    fn next_phase(&self, y: &Measurement) -> Phase {
        let z = y.position[2];
        match self.phase {
            Phase::Launch if y.speed >= LAUNCH_SPEED_FRACTION * self.speed => Phase::Survey,
            Phase::Survey if self.follower.is_complete() => Phase::Climb,
            Phase::Climb if surfaced(z, y.euler[0], y.euler[1]) => Phase::Recovered,
            same => same,
        }
    }

    /// Guidance then autopilot on the outputs `y`, roll reference `phi_ref` (rad), for
    /// sample time `dt` (s).
    pub fn command(
        &mut self,
        y: &Outputs,
        phi_ref: f64,
        dt: f64,
    ) -> Result<ControlSample, ModelError> {
        // Ground velocity in NED for the course rate: R * nu (outputs give it in body axes).
        let rot = crate::kinematics::rotation_zyx(y.euler[0], y.euler[1], y.euler[2]);
        self.command_measured(&y.into(), &(rot * y.velocity_ground), phi_ref, dt)
    }

    /// [`GuidedAutopilot::command`] on the [`Measurement`] `y` and the velocity over ground
    /// in NED `v_ned` (m/s).
    pub fn command_measured(
        &mut self,
        y: &Measurement,
        v_ned: &Vector3<f64>,
        phi_ref: f64,
        dt: f64,
    ) -> Result<ControlSample, ModelError> {
        let pos = Vector2::new(y.position[0], y.position[1]);
        let track = self.follower.update(pos, Vector2::new(v_ned[0], v_ned[1]));
        if self.profile == Profile::LaunchToRecovery {
            self.phase = self.next_phase(y);
        }
        let z_ref = match self.phase {
            Phase::Survey => self.depth,
            // The CB at the surface: the hull breaks it before the CB gets there.
            Phase::Climb => 0.0,
            // No depth error: the depth loop keeps the pitch at trim on the surface, and the
            // dive's reference ramp starts from the present depth.
            Phase::Launch | Phase::Recovered => {
                self.ap.reset_depth_reference(y.position[2]);
                y.position[2]
            }
        };
        let refs = References {
            z: z_ref,
            u: self.speed,
            phi: phi_ref,
            track,
        };
        let commands = match self.phase {
            Phase::Launch => {
                // Soft start: the propeller torque, stepped onto the vehicle at rest, would
                // ring the almost undamped roll mode (the fins have no flow yet to hold it).
                self.launch_time += dt;
                let ramp = (self.launch_time / LAUNCH_RAMP_S).min(1.0);
                let n = ramp * self.ap.n_trim()?;
                self.ap.step_with_propeller(y, &refs, dt, Some(n))?
            }
            // Recovered: propeller stopped. The fin loops hold pitch and heading while the
            // flow gives them authority (with the fins neutral at 2 m/s the unstable hull
            // pitched 65 deg down and dived again), then the fins go neutral (kept on, the
            // rudders ran into their limits as the vehicle coasted to rest).
            Phase::Recovered if y.speed > RECOVERY_NEUTRAL_SPEED_MPS => {
                self.ap.step_with_propeller(y, &refs, dt, Some(0.0))?
            }
            Phase::Recovered => Controls::default(),
            _ => self.ap.step_with_propeller(y, &refs, dt, None)?,
        };
        Ok(ControlSample {
            track,
            commands,
            complete: self.is_complete(),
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
    #[inline]
    pub fn sample(&mut self) -> Result<(Measurement, ControlSample), ModelError> {
        let y = self.sim.measurement();
        let v_ned = self.sim.ground_velocity_ned();
        let s = self.guided.command_measured(&y, &v_ned, 0.0, self.dt)?;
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

    /// What samples and advances change, to undo them ([`ClosedLoop::restore`]): the
    /// simulator's [`Checkpoint`] and held commands, the guidance and autopilot state (their
    /// design model and path are [`Shared`](crate::shared::Shared), not copied).
    pub fn checkpoint(&self) -> LoopCheckpoint {
        // Exhaustive: a field added to the loop must be placed here or named as fixed.
        let ClosedLoop {
            sim,
            guided,
            coupling: _,
            dt: _,
            held,
        } = self;
        LoopCheckpoint {
            sim: sim.checkpoint(),
            controls: *sim.controls(),
            guided: guided.clone(),
            held: *held,
        }
    }

    /// Back to a [`LoopCheckpoint`] of this loop.
    pub fn restore(&mut self, c: LoopCheckpoint) {
        self.sim.restore(c.sim);
        self.sim.set_controls(c.controls);
        self.guided = c.guided;
        self.held = c.held;
    }
}

/// A [`ClosedLoop`] at one instant, without its fixed parts (the plant).
#[derive(Debug, Clone)]
pub struct LoopCheckpoint {
    sim: Checkpoint,
    controls: Controls,
    guided: GuidedAutopilot,
    held: Option<Controls>,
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
    let (state, controls) = match cfg.profile {
        Profile::Survey => {
            let start_trim = trim(&plant, speed).or_else(|_| trim(&design, speed))?;
            (
                start_trim.state([0.0, 0.0, depth], 0.0),
                start_trim.controls(),
            )
        }
        // Launched: at rest, floating, propeller stopped.
        Profile::LaunchToRecovery => (
            float_equilibrium(&plant)?.state(0.0, 0.0, 0.0),
            Controls::default(),
        ),
    };
    let start_depth = state[2];
    let current = OceanCurrent::new(cfg.current.clone())?;
    let mut sim = Simulator::new(plant, current, cfg.step, state, t0)?;
    sim.set_controls(controls);
    let mut ap = Autopilot::new(cfg.controller, cfg.gains, &design, speed)?;
    ap.reset_depth_reference(start_depth);
    let path = match &cfg.path {
        Some(p) => p.clone(),
        None => cfg.survey.path()?,
    };
    let guided = GuidedAutopilot::with_profile(ap, path, depth, speed, cfg.profile);
    Ok(ClosedLoop::new(sim, guided, cfg.coupling, cfg.control_dt))
}

/// When the depth error counts in the metrics (MODEL.md 10: max |z - z_ref| after the first
/// 60 s): from 60 s after the survey depth is first reached, during the survey. The survey
/// profile starts there, so its window opens at 60 s mission time as before.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DepthErrorWindow {
    /// Mission time the survey depth was first reached within 0.1 m, s.
    reached_at: Option<f64>,
}

impl DepthErrorWindow {
    /// Whether the depth error at mission time `t` (s, from the start) and depth `z` (m)
    /// counts.
    pub fn counts(&mut self, g: &GuidedAutopilot, t: f64, z: f64) -> bool {
        match g.profile {
            Profile::Survey => t >= 60.0,
            Profile::LaunchToRecovery => {
                let surveying = g.phase == Phase::Survey;
                if self.reached_at.is_none() && surveying && (z - g.depth).abs() < 0.1 {
                    self.reached_at = Some(t);
                }
                surveying && self.reached_at.is_some_and(|t0| t >= t0 + 60.0)
            }
        }
    }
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
    let mut depth_window = DepthErrorWindow::default();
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
        if depth_window.counts(&cl.guided, t, y.position[2]) {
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
        // The plant's propeller model (paper: a1 n|n| + a2 n + a3; MODEL.md 12 curves).
        let thrust = cl.sim.plant().thrust(c.n_rpm, y.nu_r[0]);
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
                phase: cl.guided.phase,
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
        shaft_energy: cl.sim.shaft_energy(),
        max_fin,
        max_fin_demand: max_demand,
        fin_saturation_fraction: saturated_steps as f64 / n,
        max_rpm,
        any_nan,
        steps,
        trajectory,
    })
}
