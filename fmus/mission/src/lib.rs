//! `AUVMission`: the closed loop of `auv_fmu::mission::run_mission` (plant, autopilot,
//! lawnmower guidance) as one FMI 2.0 Co-Simulation FMU.
//!
//! [`MissionRun`] is run_mission's loop cut into a stepper: the same start (the level trim of
//! the survey speed, at the origin, at the survey depth, heading north), the same control
//! instants t0 + k control_dt, the same order of guidance update, control step and metrics,
//! the same plant advance between instants. A communication step may be any length: control
//! instants inside it are taken as they come, commands are held in between. At every
//! communication point that is a control instant the outputs are the state there, the
//! command computed from it (held over the next control period) and the metrics including it.
//! After the end of the last leg the metrics are frozen and the vehicle keeps following the
//! last leg.

use auv_autopilot_fmu::table::{ControlReadout, RunsController, SetsController};
use auv_fmu::control::MAX_SAMPLE_TIME;
use auv_fmu::mission::{ClosedLoop, DepthErrorWindow, LoopCheckpoint, MissionConfig};
use auv_fmu::{Controls, Simulator, VehicleParams};
use auv_plant_fmu::error::AdapterError;
use auv_plant_fmu::outputs::ReadsPlant;
use auv_plant_fmu::parameters::SetsPlant;
use fmi2::{InstanceInfo, Logger, Model, ModelError, ModelResult, Status, Var};
use model_description::ModelTable;
use serde::{Deserialize, Serialize};
use table::{mission_declared, mission_table, vr};

pub mod table;

pub use auv_autopilot_fmu::ControllerSettings;
pub use auv_plant_fmu::PlantParameters;

/// The table accessor the packager reads.
pub fn model_table() -> &'static ModelTable {
    mission_table()
}

/// Everything a master sets before initialisation ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionSettings {
    /// Vehicle, current and integrator (the plant's parameter variables).
    pub plant: PlantParameters,
    pub controller: ControllerSettings,
    /// s
    pub control_dt: f64,
}

impl Default for MissionSettings {
    fn default() -> Self {
        MissionSettings {
            plant: PlantParameters::default(),
            controller: ControllerSettings::with_profile_code(
                mission_table().integer_start(vr::MISSION_PROFILE),
            ),
            control_dt: mission_table().real_start(vr::CONTROL_DT),
        }
    }
}

/// The mission in progress: run_mission's loop state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionRun {
    /// The library's closed-loop stepper (guidance -> autopilot -> plant), as run_mission.
    cl: ClosedLoop,
    vehicle: VehicleParams,
    t0: f64,
    /// Control instants taken (the last at t0 + (ticks - 1) dt).
    ticks: u64,
    /// Control steps counted in the metrics (run_mission's `steps`).
    pub steps: u64,
    sum_sq: f64,
    pub cross_track_max: f64,
    pub depth_error_max_after_60s: f64,
    depth_window: DepthErrorWindow,
    pub energy: f64,
    pub time_to_complete: Option<f64>,
    pub commands: Controls,
    pub theta_ref: f64,
    pub psi_cmd: f64,
    pub cross_track: f64,
}

/// A [`MissionRun`] at one instant without its fixed parts ([`MissionRun::checkpoint`]).
struct RunCheckpoint {
    cl: LoopCheckpoint,
    ticks: u64,
    steps: u64,
    sum_sq: f64,
    cross_track_max: f64,
    depth_error_max_after_60s: f64,
    depth_window: DepthErrorWindow,
    energy: f64,
    time_to_complete: Option<f64>,
    commands: Controls,
    theta_ref: f64,
    psi_cmd: f64,
    cross_track: f64,
}

impl MissionRun {
    /// Starts as run_mission does and takes the control instant at `t0`.
    pub fn new(s: &MissionSettings, t0: f64) -> Result<MissionRun, AdapterError> {
        if !(s.control_dt > 0.0 && s.control_dt.is_finite()) {
            return Err(format!("control_dt = {} must be finite and > 0", s.control_dt).into());
        }
        if s.control_dt > MAX_SAMPLE_TIME * (1.0 + 1e-9) {
            return Err(format!(
                "control_dt = {} s is above the largest sample time the autopilot is designed for, {MAX_SAMPLE_TIME} s",
                s.control_dt
            )
            .into());
        }
        let cfg = MissionConfig {
            vehicle: s.plant.vehicle.clone(),
            current: s.plant.current.clone(),
            controller: s.controller.kind,
            gains: s.controller.gains(),
            survey: s.controller.survey,
            control_dt: s.control_dt,
            step: s.plant.step,
            profile: s.controller.profile,
            ..MissionConfig::default()
        };
        let cl = auv_fmu::mission::start(&cfg, t0)?;
        let mut run = MissionRun {
            theta_ref: cl.guided.ap.theta_ref(),
            psi_cmd: cl.guided.ap.psi_ref(),
            cl,
            vehicle: s.plant.vehicle.clone(),
            t0,
            ticks: 0,
            steps: 0,
            sum_sq: 0.0,
            cross_track_max: 0.0,
            depth_error_max_after_60s: 0.0,
            depth_window: DepthErrorWindow::default(),
            energy: 0.0,
            time_to_complete: None,
            commands: Controls::default(),
            cross_track: 0.0,
        };
        run.tick()?;
        Ok(run)
    }

    pub fn simulator(&self) -> &Simulator {
        &self.cl.sim
    }

    pub fn is_complete(&self) -> bool {
        self.time_to_complete.is_some()
    }

    /// sqrt(mean(e_ct^2)) over the control steps counted so far, m.
    pub fn cross_track_rmse(&self) -> f64 {
        (self.sum_sq / self.steps.max(1) as f64).sqrt()
    }

    /// One control instant at the present time: run_mission's loop body up to the advance.
    fn tick(&mut self) -> Result<(), AdapterError> {
        let t = self.cl.sim.time();
        let (y, sample) = self.cl.sample()?;
        let c = sample.commands;
        if self.time_to_complete.is_none() && sample.complete {
            self.time_to_complete = Some(t - self.t0);
        }
        let fins = [c.delta_s1, c.delta_s2, c.delta_r1, c.delta_r2];
        if !(fins.iter().all(|f| f.is_finite()) && c.n_rpm.is_finite()) {
            return Err(format!("non-finite command at t = {t:.3} s").into());
        }
        let dt = self.cl.dt;
        let depth = self.cl.guided.depth;
        if self.time_to_complete.is_none() {
            let e = sample.track.cross_track;
            self.sum_sq += e * e;
            self.cross_track_max = self.cross_track_max.max(e.abs());
            if self
                .depth_window
                .counts(&self.cl.guided, t - self.t0, y.position[2])
            {
                self.depth_error_max_after_60s = self
                    .depth_error_max_after_60s
                    .max((y.position[2] - depth).abs());
            }
            // The plant's own propeller model (the paper's a1 n|n| + ... by default, the
            // open-water curves with prop_model = 1; MODEL.md 12).
            let thrust = self.cl.sim.plant().thrust(c.n_rpm, y.nu_r[0]);
            self.energy += (thrust * y.nu_r[0]).abs() * dt;
            self.steps += 1;
        }
        self.commands = c;
        self.theta_ref = self.cl.guided.ap.theta_ref();
        self.psi_cmd = self.cl.guided.ap.psi_ref();
        self.cross_track = sample.track.cross_track;
        self.ticks += 1;
        Ok(())
    }

    /// What [`MissionRun::advance`] changes, to undo it ([`MissionRun::restore`]).
    fn checkpoint(&self) -> RunCheckpoint {
        // Exhaustive: a field added to the run must be placed here or named as fixed.
        let MissionRun {
            cl,
            vehicle: _,
            t0: _,
            ticks,
            steps,
            sum_sq,
            cross_track_max,
            depth_error_max_after_60s,
            depth_window,
            energy,
            time_to_complete,
            commands,
            theta_ref,
            psi_cmd,
            cross_track,
        } = self;
        RunCheckpoint {
            cl: cl.checkpoint(),
            ticks: *ticks,
            steps: *steps,
            sum_sq: *sum_sq,
            cross_track_max: *cross_track_max,
            depth_error_max_after_60s: *depth_error_max_after_60s,
            depth_window: *depth_window,
            energy: *energy,
            time_to_complete: *time_to_complete,
            commands: *commands,
            theta_ref: *theta_ref,
            psi_cmd: *psi_cmd,
            cross_track: *cross_track,
        }
    }

    /// Back to a [`RunCheckpoint`] of this run.
    fn restore(&mut self, c: RunCheckpoint) {
        self.cl.restore(c.cl);
        self.ticks = c.ticks;
        self.steps = c.steps;
        self.sum_sq = c.sum_sq;
        self.cross_track_max = c.cross_track_max;
        self.depth_error_max_after_60s = c.depth_error_max_after_60s;
        self.depth_window = c.depth_window;
        self.energy = c.energy;
        self.time_to_complete = c.time_to_complete;
        self.commands = c.commands;
        self.theta_ref = c.theta_ref;
        self.psi_cmd = c.psi_cmd;
        self.cross_track = c.cross_track;
    }

    /// Checks a restored run: plant and autopilot state.
    pub fn validate(&self) -> Result<(), String> {
        self.cl.validate()
    }

    /// Advances by `h` > 0, taking every control instant on the way (one that coincides with
    /// the end, to a billionth of control_dt, included).
    pub fn advance(&mut self, h: f64) -> Result<(), AdapterError> {
        // The same bound as the plant's, on whichever is finer, the plant's steps or the
        // control instants: a step needing more would hang the master instead of failing.
        let limit = auv_fmu::sim::MAX_GRID_STEPS_PER_ADVANCE;
        let (plant_h, dt) = (self.cl.sim.config().h, self.cl.dt);
        let (steps, what, unit) = if dt < plant_h {
            (h / dt, "control instants of control_dt", dt)
        } else {
            (h / plant_h, "internal steps of h", plant_h)
        };
        if steps.is_nan() || steps > limit {
            return Err(format!(
                "communicationStepSize {h} s is {steps:.3e} {what} = {unit} s, more than the limit of {limit:e} per doStep: use shorter steps"
            )
            .into());
        }
        let t_end = self.cl.sim.time() + h;
        let snap = 1e-9 * self.cl.dt;
        loop {
            let next = self.t0 + self.ticks as f64 * self.cl.dt;
            if next <= t_end + snap {
                self.cl.sim.advance(next - self.cl.sim.time())?;
                self.tick()?;
            } else {
                self.cl.sim.advance(t_end - self.cl.sim.time())?;
                return Ok(());
            }
            if (t_end - self.cl.sim.time()).abs() <= snap {
                return Ok(());
            }
        }
    }
}

/// The FMU instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionModel {
    pub settings: MissionSettings,
    run: Option<MissionRun>,
    start_time: f64,
}

/// Bumped whenever the serialised layout of [`MissionModel`] changes (3: the shaft energy;
/// 4: the mission profile; 5: the autopilot's bumpless propeller transfer).
const STATE_FORMAT: u32 = 5;

impl MissionModel {
    /// An instance at its start values (what fmi2Instantiate makes).
    pub fn with_defaults() -> MissionModel {
        MissionModel {
            settings: MissionSettings::default(),
            run: None,
            start_time: 0.0,
        }
    }

    /// The mission, built from the settings on first use.
    pub fn run(&mut self) -> Result<&mut MissionRun, ModelError> {
        if self.run.is_none() {
            self.run = Some(MissionRun::new(&self.settings, self.start_time)?);
        }
        Ok(self.run.as_mut().expect("just built"))
    }

    /// fmi2DoStep's work: advance by `h`; on an error the instance stays where it was.
    pub fn communication_step(&mut self, h: f64) -> Result<(), ModelError> {
        let r = self.run()?;
        // A checkpoint, not a clone of the run: the clone copied the vehicle, the plant and
        // the autopilot's design model before every step (~1 k instructions of a 0.01 s step).
        let before = r.checkpoint();
        if let Err(e) = r.advance(h) {
            r.restore(before);
            return Err(e.into());
        }
        Ok(())
    }
}

impl Model for MissionModel {
    fn table() -> &'static ModelTable {
        mission_table()
    }

    fn new(_info: &InstanceInfo) -> Result<Self, ModelError> {
        Ok(MissionModel::with_defaults())
    }

    fn get_real(&mut self, var: Var) -> Result<f64, ModelError> {
        mission_declared().get_real(self, var, ModelError::no_real_value)
    }

    fn set_real(&mut self, var: Var, value: f64) -> Result<(), ModelError> {
        mission_declared().set_real(self, var, value, ModelError::real_not_settable)
    }

    fn get_integer(&mut self, var: Var) -> Result<i32, ModelError> {
        mission_declared().get_integer(self, var, ModelError::no_integer_value)
    }

    fn set_integer(&mut self, var: Var, value: i32) -> Result<(), ModelError> {
        mission_declared().set_integer(self, var, value, ModelError::not_settable)
    }

    fn get_boolean(&mut self, var: Var) -> Result<bool, ModelError> {
        mission_declared().get_boolean(self, var, ModelError::no_boolean_value)
    }

    fn setup_experiment(
        &mut self,
        _tolerance: Option<f64>,
        start_time: f64,
        _stop: Option<f64>,
    ) -> ModelResult {
        if start_time != self.start_time {
            self.start_time = start_time;
            self.run = None;
        }
        Ok(Status::Ok)
    }

    fn exit_initialization_mode(&mut self, _log: &Logger) -> ModelResult {
        self.run()?;
        Ok(Status::Ok)
    }

    fn do_step(&mut self, _t: f64, h: f64, _log: &Logger) -> ModelResult {
        self.communication_step(h)?;
        Ok(Status::Ok)
    }

    fn serialize(&self) -> Vec<u8> {
        fmi2::snapshot::encode(STATE_FORMAT, self)
    }

    fn deserialize(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let restored: MissionModel = fmi2::snapshot::decode(STATE_FORMAT, bytes, "AUVMission")?;
        let s = &restored.settings;
        let invalid =
            |e: String| ModelError::error(format!("serialized state holds invalid settings: {e}"));
        s.plant.validate().map_err(invalid)?;
        s.controller.validate().map_err(invalid)?;
        if !(s.control_dt.is_finite() && s.control_dt > 0.0) {
            return Err(invalid(format!("control_dt = {}", s.control_dt)));
        }
        if let Some(r) = &restored.run {
            r.validate()
                .map_err(|e| ModelError::error(format!("serialized state: {e}")))?;
        }
        *self = restored;
        Ok(())
    }

    fn check_restored(&mut self) -> Result<(), ModelError> {
        fmi2::snapshot::check_finite(self).map_err(ModelError::error)?;
        if let Some(r) = &self.run {
            r.check_restored(&self.settings)
                .map_err(ModelError::error)?;
        }
        Ok(())
    }
}

impl MissionRun {
    /// A restored run: built from these settings (control period, controller) and within the
    /// autopilot's and path follower's run-time limits.
    fn check_restored(&self, s: &MissionSettings) -> Result<(), String> {
        if self.cl.dt != s.control_dt {
            return Err(format!(
                "the run's control period {} s differs from control_dt = {} s",
                self.cl.dt, s.control_dt
            ));
        }
        s.controller.check_restored(&self.cl.guided)
    }
}

impl ReadsPlant for MissionModel {
    fn simulator(&mut self) -> Result<&Simulator, ModelError> {
        Ok(&self.run()?.cl.sim)
    }
}

impl RunsController for MissionModel {
    fn control_readout(&mut self) -> Result<ControlReadout, ModelError> {
        let r = self.run()?;
        Ok(ControlReadout {
            commands: r.commands,
            theta_ref: r.theta_ref,
            psi_cmd: r.psi_cmd,
            cross_track: r.cross_track,
        })
    }
}

impl SetsController for MissionModel {
    fn controller_settings(&mut self) -> &mut ControllerSettings {
        &mut self.settings.controller
    }

    fn controller_changed(&mut self) {
        self.run = None;
    }
}

impl SetsPlant for MissionModel {
    fn plant_parameters(&mut self) -> &mut PlantParameters {
        &mut self.settings.plant
    }

    fn parameters_changed(&mut self) {
        self.run = None;
    }
}

// The C symbols only in the packaged library (`cargo xtask dist` turns the feature on), so
// that the packager and tests can link this crate as a plain rlib.
#[cfg(any(feature = "export", feature = "rust-api"))]
fmi2::export_fmi2!(MissionModel);

#[cfg(test)]
mod tests {
    use super::*;

    /// The checkpoint a doStep rolls back to holds everything an advance changes: restored
    /// after an advance over several control instants, the run equals a copy taken before,
    /// and goes on exactly as the copy does.
    #[test]
    fn a_restored_checkpoint_is_the_run_before_the_advance() {
        let mut m = MissionModel::with_defaults();
        let run = m.run().unwrap();
        run.advance(20.0).unwrap();
        let copy = run.clone();
        let before = run.checkpoint();
        run.advance(3.37).unwrap();
        assert_ne!(*run, copy);
        run.restore(before);
        assert_eq!(*run, copy);
        let mut copy = copy;
        run.advance(1.3).unwrap();
        copy.advance(1.3).unwrap();
        assert_eq!(*run, copy);
        assert_eq!(
            run.simulator().outputs().euler,
            copy.simulator().outputs().euler
        );
    }

    /// A step the run refuses leaves the instance where it was.
    #[test]
    fn a_refused_step_leaves_the_run_unchanged() {
        let mut m = MissionModel::with_defaults();
        m.communication_step(2.0).unwrap();
        let copy = m.clone();
        assert!(m.communication_step(1e12).is_err());
        assert_eq!(m, copy);
    }

    #[test]
    fn a_state_of_the_previous_format_is_refused() {
        let m = MissionModel::with_defaults();
        let mut old = Model::serialize(&m);
        old[..4].copy_from_slice(&(STATE_FORMAT - 1).to_le_bytes());
        let mut other = MissionModel::with_defaults();
        let e = other.deserialize(&old).unwrap_err().to_string();
        assert!(e.contains(&format!("format {}", STATE_FORMAT - 1)), "{e}");
        other.deserialize(&Model::serialize(&m)).unwrap();
    }
}
