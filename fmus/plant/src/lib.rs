//! `AUVPlant`: the 6-DOF vehicle of the `auv_fmu` library as an FMI 2.0 FMU (Co-Simulation
//! and Model Exchange in one binary).
//!
//! The variables, their value references and their accessors are declared once, in
//! [`table`]; the accessors map them onto the library:
//! parameters into [`VehicleParams`](auv_fmu::VehicleParams), [`CurrentParams`](auv_fmu::current::CurrentParams) and the start settings, inputs into
//! the held [`Controls`] and the external current, outputs out of [`Simulator::outputs`].
//! Everything physical lives in the library, so the FMU and the library give the same numbers.

use auv_fmu::current::OceanCurrent;
use auv_fmu::dynamics::ClampReport;
use auv_fmu::{Controls, InitialCondition, Plant, Simulator, State, Trim};
use error::AdapterError;
use fmi2::{FmuType, InstanceInfo, Logger, Model, ModelError, ModelResult, Status, Var};
use model_description::ModelTable;
use outputs::ReadsPlant;
use parameters::SetsPlant;
use table::{plant_declared, plant_table, state_index, vr};

pub mod error;
pub mod outputs;
pub mod parameters;
pub mod table;

use nalgebra::Vector3;
pub use parameters::PlantParameters;
use serde::{Deserialize, Serialize};

/// The table accessor the packager reads.
pub fn model_table() -> &'static ModelTable {
    plant_table()
}

/// Everything a master sets before initialisation ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Settings {
    /// Vehicle, current and integrator.
    plant: PlantParameters,
    /// x0 y0 z0 (m), phi0 theta0 psi0 (rad), u0 v0 w0 (m/s), p0 q0 r0 (rad/s).
    initial: [f64; 12],
    start_at_trim: bool,
    /// start_floating as set by the master (None: not set).
    start_floating: Option<bool>,
    /// A start at depth was asked for: start_at_trim or an initial value other than x0, y0,
    /// psi0 was set (switches the floating start off unless start_floating is set).
    start_at_depth_set: bool,
    /// m/s
    trim_speed: f64,
}

impl Settings {
    /// Whether the vehicle starts floating at the surface (model note 12).
    fn floating(&self) -> bool {
        self.start_floating.unwrap_or(!self.start_at_depth_set)
    }
}

/// Initial values that apply to the floating start too: x0, y0, psi0.
const FLOATING_INITIALS: [usize; 3] = [0, 1, 5];

impl Default for Settings {
    fn default() -> Self {
        Settings {
            plant: PlantParameters::default(),
            initial: [0.0; 12],
            start_at_trim: true,
            start_floating: None,
            start_at_depth_set: false,
            trim_speed: plant_table().real_start(vr::TRIM_SPEED),
        }
    }
}

/// The running vehicle, built from the settings when they are complete.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Running {
    sim: Simulator,
    /// The trim at `trim_speed`, or why there is none.
    trim: Result<Trim, String>,
}

/// The FMU instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantModel {
    settings: Settings,
    controls: Controls,
    /// External current input, NED, m/s.
    current_input: [f64; 3],
    running: Option<Running>,
    /// Clamps already reported (each kind is reported once per instance).
    warned: ClampReport,
    /// depth_rating exceeded, seabed touched: reported once per instance.
    warned_depth: bool,
    warned_seabed: bool,
    model_exchange: bool,
    start_time: f64,
    /// What already follows the inputs as they are now.
    #[serde(skip)]
    synced: Synced,
}

/// What the last [`PlantModel::apply_inputs`] and [`PlantModel::report_clamps`] left up to
/// date, until an input or a setting is set again: a master reads a dozen outputs per step,
/// and each read passed the inputs to the simulator again, and each step clamped the
/// commands once more for the report. Not part of the instance's value: an instance compares
/// and serialises the same either way, and a restored one simply checks again.
#[derive(Debug, Clone, Copy, Default)]
struct Synced {
    /// The simulator holds `controls` and `current_input`.
    inputs: bool,
    /// `report_clamps` has seen `controls` against the present limits.
    clamps: bool,
}

impl PartialEq for Synced {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Bumped whenever the serialised layout of [`PlantModel`] changes (3: the simulator's shaft
/// energy; 4: `warned` is a ClampReport, rpm before fins; 5: the floating start setting).
const STATE_FORMAT: u32 = 5;

impl PlantModel {
    fn build(&self) -> Result<Running, AdapterError> {
        let s = &self.settings;
        let plant = Plant::new(s.plant.vehicle.clone())?;
        let current = OceanCurrent::new(s.plant.current.clone())?;
        let trim = auv_fmu::trim(&plant, s.trim_speed).map_err(|e| e.to_string());
        let i = &s.initial;
        let initial = if s.floating() {
            let f = auv_fmu::float::float_equilibrium(&plant).map_err(|e| {
                format!(
                    "start_floating: {e}; set start_floating = false for a start at depth \
                     (start_at_trim with z0, or x0 .. r0)"
                )
            })?;
            f.initial_condition(i[0], i[1], i[5])
        } else if s.start_at_trim {
            let t = trim.as_ref().map_err(|e| format!("start_at_trim: {e}"))?;
            t.initial_condition([i[0], i[1], i[2]], i[5])
        } else {
            InitialCondition {
                position: [i[0], i[1], i[2]],
                euler: [i[3], i[4], i[5]],
                nu_r: [i[6], i[7], i[8], i[9], i[10], i[11]],
            }
        };
        let sim = Simulator::new(
            plant,
            current,
            s.plant.step,
            initial.to_state(),
            self.start_time,
        )?;
        Ok(Running { sim, trim })
    }

    fn running(&mut self) -> Result<&mut Running, ModelError> {
        if self.running.is_none() {
            self.start()?;
        }
        Ok(self.running.as_mut().expect("just built"))
    }

    /// Out of line: inlined, the build's kilobytes of stack were reserved (and probed) in
    /// every output read and step.
    #[cold]
    #[inline(never)]
    fn start(&mut self) -> Result<(), ModelError> {
        self.running = Some(self.build()?);
        self.synced.inputs = false;
        Ok(())
    }

    /// Settings may change only before the vehicle is built; a set drops a stale build.
    fn settings_changed(&mut self) {
        self.running = None;
        self.synced = Synced::default();
    }

    /// An input was set: the simulator and the clamp report are to follow it.
    fn inputs_changed(&mut self) {
        self.synced = Synced::default();
    }

    fn apply_inputs(&mut self) -> Result<(), ModelError> {
        if self.synced.inputs && self.running.is_some() {
            return Ok(());
        }
        let controls = self.controls;
        let current = Vector3::from(self.current_input);
        let r = self.running()?;
        r.sim.set_controls(controls);
        r.sim.set_current_input(current);
        self.synced.inputs = true;
        Ok(())
    }

    /// Reports a clamped command once per kind; returns whether it warned now. Inline, with
    /// the clamping and the messages out of line: it runs before every step, and almost always
    /// has nothing to check.
    #[inline]
    fn report_clamps(&mut self, log: &Logger) -> bool {
        if (self.warned.fins && self.warned.rpm) || self.synced.clamps {
            return false;
        }
        self.report_new_clamps(log)
    }

    #[inline(never)]
    fn report_new_clamps(&mut self, log: &Logger) -> bool {
        self.synced.clamps = true;
        let (_, report): (Controls, ClampReport) =
            self.controls.clamped(&self.settings.plant.vehicle);
        let p = &self.settings.plant.vehicle;
        let mut warned = false;
        if report.fins && !self.warned.fins {
            let c = self.controls;
            log.warn(&format!(
                "fin command (delta_s1 {:.4}, delta_s2 {:.4}, delta_r1 {:.4}, delta_r2 {:.4} rad) beyond fin_limit {:.4} rad: clamped (reported once)",
                c.delta_s1, c.delta_s2, c.delta_r1, c.delta_r2, p.fin_limit
            ));
            self.warned.fins = true;
            warned = true;
        }
        if report.rpm && !self.warned.rpm {
            log.warn(&format!(
                "n_prop = {:.1} rpm beyond rpm_limit {:.1} rpm: clamped (reported once)",
                self.controls.n_rpm, p.rpm_limit
            ));
            self.warned.rpm = true;
            warned = true;
        }
        warned
    }

    /// Warns once when the depth passes depth_rating and once when the hull touches the
    /// seabed (MODEL.md 12); returns whether it warned now. Inline, with the messages out of
    /// line: it runs after every step.
    #[inline]
    fn report_depth(&mut self, log: &Logger) -> bool {
        let Some(r) = self.running.as_ref() else {
            return false;
        };
        let beyond = !self.warned_depth && r.sim.state()[2] > r.sim.plant().params().depth_rating;
        let touching = !self.warned_seabed && r.sim.touches_seabed();
        if beyond || touching {
            self.warn_depth(log, beyond, touching)
        } else {
            false
        }
    }

    #[cold]
    #[inline(never)]
    fn warn_depth(&mut self, log: &Logger, beyond: bool, touching: bool) -> bool {
        let Some(r) = self.running.as_ref() else {
            return false;
        };
        let z = r.sim.state()[2];
        let p = r.sim.plant().params();
        let (rating, water_depth) = (p.depth_rating, p.water_depth);
        let mut warned = false;
        if beyond {
            log.warn(&format!(
                "depth z = {z:.2} m beyond depth_rating {rating:.1} m (reported once)"
            ));
            self.warned_depth = true;
            warned = true;
        }
        if touching {
            log.warn(&format!(
                "the hull touches the seabed at water_depth {water_depth:.2} m (z = {z:.3} m): it rests on the bottom (reported once)"
            ));
            self.warned_seabed = true;
            warned = true;
        }
        warned
    }

    /// [`PlantModel::apply_inputs`] for [`ReadsPlant::simulator`], which keeps only its
    /// test inline.
    #[inline(never)]
    fn apply_inputs_out_of_line(&mut self) -> Result<(), ModelError> {
        self.apply_inputs()
    }

    fn derivative_vector(&mut self) -> Result<State, ModelError> {
        self.apply_inputs()?;
        let r = self.running()?;
        let d = r.sim.derivative();
        if let Some(i) = d.iter().position(|v| !v.is_finite()) {
            // Name the derivative and the wildest velocity or rate the solver set, and say
            // how to get back into range (documentation: Model Exchange solver advice).
            let x = r.sim.state();
            let (k, _) = (7..13).map(|k| (k, x[k].abs())).fold((7, -1.0), |a, b| {
                if b.1 > a.1 || b.1.is_nan() {
                    b
                } else {
                    a
                }
            });
            let unit = if k < 10 { "m/s" } else { "rad/s" };
            return Err(ModelError::error(format!(
                "der({}) = {} is not finite at the state the solver set (largest: {} = {:.4e} {unit}): \
                 the state left the model's range, usually because an explicit fixed-step solver's \
                 step is too long for the vehicle's fast modes; use a variable-step \
                 solver (CVODE, dopri5) or a fixed step of at most 0.01 s \
                 (see the documentation, Model Exchange solver advice)",
                auv_fmu::sim::STATE_NAMES[i],
                d[i],
                auv_fmu::sim::STATE_NAMES[k],
                x[k]
            )));
        }
        Ok(d)
    }

    fn trim_output(&mut self, pick: fn(&Trim) -> f64) -> Result<f64, ModelError> {
        // No trim at this speed: 0, and a warning at initialisation says why (never NaN).
        Ok(self.running()?.trim.as_ref().map(pick).unwrap_or(0.0))
    }

    fn set_state_component(&mut self, index: usize, value: f64) -> Result<(), ModelError> {
        let r = self.running()?;
        let mut s = *r.sim.state();
        s[index] = value;
        r.sim.set_state(s);
        Ok(())
    }

    fn set_known(&mut self, var: Var, value: f64) -> Result<(), ModelError> {
        if let Some(i) = state_index(var.vr) {
            return self.set_state_component(i, value);
        }
        match var.vr {
            vr::N_PROP..=vr::CURRENT_DOWN => self.set_real(var, value),
            _ => Err(ModelError::error(format!(
                "directional derivative with respect to {} is not provided (only states and inputs)",
                var.name()
            ))),
        }
    }
}

/// The error of a step that failed and was rolled back to `t` (s). Out of line: inlined, its
/// formatting made every step save and restore more registers.
#[cold]
#[inline(never)]
fn step_failed(e: auv_fmu::ModelError, t: f64) -> ModelError {
    ModelError::error(format!(
        "{e}: the instance stays at t = {t:.6} s, usable. A blow-up comes from \
         parameters or inputs far outside the vehicle's range (see the ranges and \
         sources on the documentation page): check them, or try a shorter h"
    ))
}

impl Model for PlantModel {
    fn table() -> &'static ModelTable {
        plant_table()
    }

    fn new(info: &InstanceInfo) -> Result<Self, ModelError> {
        Ok(PlantModel {
            settings: Settings::default(),
            controls: Controls::default(),
            current_input: [0.0; 3],
            running: None,
            warned: ClampReport::default(),
            warned_depth: false,
            warned_seabed: false,
            model_exchange: info.fmu_type == FmuType::ModelExchange,
            start_time: 0.0,
            synced: Synced::default(),
        })
    }

    fn get_real(&mut self, var: Var) -> Result<f64, ModelError> {
        plant_declared().get_real(self, var, ModelError::no_real_value)
    }

    fn set_real(&mut self, var: Var, value: f64) -> Result<(), ModelError> {
        plant_declared().set_real(self, var, value, ModelError::real_not_settable)
    }

    fn get_integer(&mut self, var: Var) -> Result<i32, ModelError> {
        plant_declared().get_integer(self, var, ModelError::no_integer_value)
    }

    fn set_integer(&mut self, var: Var, value: i32) -> Result<(), ModelError> {
        plant_declared().set_integer(self, var, value, ModelError::not_settable)
    }

    fn get_boolean(&mut self, var: Var) -> Result<bool, ModelError> {
        plant_declared().get_boolean(self, var, ModelError::no_boolean_value)
    }

    fn set_boolean(&mut self, var: Var, value: bool) -> Result<(), ModelError> {
        plant_declared().set_boolean(self, var, value, ModelError::not_settable)
    }

    fn setup_experiment(
        &mut self,
        _tolerance: Option<f64>,
        start_time: f64,
        _stop: Option<f64>,
    ) -> ModelResult {
        if start_time != self.start_time {
            self.start_time = start_time;
            self.settings_changed();
        }
        Ok(Status::Ok)
    }

    fn exit_initialization_mode(&mut self, log: &Logger) -> ModelResult {
        let model_exchange = self.model_exchange;
        let sigma = self.settings.plant.current.sigma;
        let r = self.running()?;
        let mut status = Status::Ok;
        if let Err(e) = &r.trim {
            log.warn(&format!("no trim at trim_speed, trim.* outputs are 0: {e}"));
            status = Status::Warning;
        }
        let wet = r.sim.immersion();
        let s = &self.settings;
        if s.start_floating == Some(true) && s.start_at_depth_set {
            log.warn(
                "start_floating = true: the vehicle starts floating at the surface at x0, y0, psi0; \
                 start_at_trim and z0, phi0, theta0, u0 .. r0 are not used",
            );
            status = Status::Warning;
        }
        if !s.floating() && !wet.is_full() {
            log.warn(&format!(
                "the start at z0 = {:.3} m breaks the free surface (immersed fraction {:.3}{}): \
                 the vehicle starts partly in the air; the level-flight trim and a start at rest \
                 mean deep water (z0 > 0.73 m), or start_floating for the surface",
                s.initial[2],
                wet.volume_fraction,
                if s.start_at_trim {
                    ", started at the trim"
                } else {
                    ""
                }
            ));
            status = Status::Warning;
        }
        if model_exchange && sigma > 0.0 {
            log.warn("current.sigma > 0 is ignored in Model Exchange: the current follows its mean U_c(t)");
            status = Status::Warning;
        }
        Ok(status)
    }

    fn do_step(&mut self, t: f64, h: f64, log: &Logger) -> ModelResult {
        let warned = self.report_clamps(log);
        self.apply_inputs()?;
        let r = self.running()?;
        let before = r.sim.checkpoint();
        if let Err(e) = r.sim.advance(h) {
            // Roll back: the instance stays at the communication point, usable.
            r.sim.restore(before);
            return Err(step_failed(e, t));
        }
        let deep = self.report_depth(log);
        Ok(if warned || deep {
            Status::Warning
        } else {
            Status::Ok
        })
    }

    fn n_states(&self) -> usize {
        13
    }

    fn set_time(&mut self, t: f64) {
        let start = self.start_time;
        let speed = self.settings.plant.current.mean_speed_at(t - start);
        if let Ok(r) = self.running() {
            r.sim.set_model_current_speed(speed);
        }
    }

    fn get_states(&self, x: &mut [f64]) {
        match &self.running {
            Some(r) => x.copy_from_slice(r.sim.state().as_slice()),
            None => match self.build() {
                Ok(r) => x.copy_from_slice(r.sim.state().as_slice()),
                Err(_) => x.fill(0.0),
            },
        }
    }

    fn set_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        let s = State::from_column_slice(x);
        // Only non-finite values are refused: an implicit solver's trial states may be wild,
        // and judging them is the integrator's business (the derivatives stay finite).
        if let Some(i) = s.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::error(format!(
                "continuous state {} = {} is not finite",
                auv_fmu::sim::STATE_NAMES[i],
                s[i]
            )));
        }
        let r = self.running()?;
        r.sim.set_state(s);
        Ok(())
    }

    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), ModelError> {
        dx.copy_from_slice(self.derivative_vector()?.as_slice());
        Ok(())
    }

    fn nominals(&self, x_nominal: &mut [f64]) {
        // Positions in metres over a survey, the rest of order one.
        for (i, n) in x_nominal.iter_mut().enumerate() {
            *n = if i < 3 { 10.0 } else { 1.0 };
        }
    }

    fn completed_integrator_step(&mut self, log: &Logger) -> ModelResult<(bool, bool)> {
        self.report_clamps(log);
        self.report_depth(log);
        Ok((false, false))
    }

    fn directional_derivative(
        &mut self,
        unknown: &[Var],
        known: &[Var],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), ModelError> {
        // Central difference along the seed direction: J dv in two evaluations, whatever the
        // number of knowns.
        let mut base = Vec::with_capacity(known.len());
        for &k in known {
            base.push(self.get_real(k)?);
        }
        let scale = base.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let norm = dv_known.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if norm == 0.0 {
            dv_unknown.fill(0.0);
            return Ok(());
        }
        let eps = 1e-6 * scale / norm;
        let evaluate = |sign: f64| -> Result<Vec<f64>, ModelError> {
            let mut probe = self.clone();
            for ((&k, b), dv) in known.iter().zip(&base).zip(dv_known) {
                probe.set_known(k, b + sign * eps * dv)?;
            }
            unknown.iter().map(|&u| probe.get_real(u)).collect()
        };
        let plus = evaluate(1.0)?;
        let minus = evaluate(-1.0)?;
        for ((out, p), m) in dv_unknown.iter_mut().zip(plus).zip(minus) {
            *out = (p - m) / (2.0 * eps);
        }
        Ok(())
    }

    fn serialize(&self) -> Vec<u8> {
        fmi2::snapshot::encode(STATE_FORMAT, self)
    }

    fn deserialize(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let restored: PlantModel = fmi2::snapshot::decode(STATE_FORMAT, bytes, "AUVPlant")?;
        // The bytes decoded, but they must also describe a vehicle that makes sense.
        restored.settings.plant.validate().map_err(|e| {
            ModelError::error(format!("serialized state holds invalid settings: {e}"))
        })?;
        if let Some(r) = &restored.running {
            r.sim
                .validate()
                .map_err(|e| ModelError::error(format!("serialized state: {e}")))?;
        }
        let c = &restored.controls;
        let inputs = [c.n_rpm, c.delta_s1, c.delta_s2, c.delta_r1, c.delta_r2];
        let numbers = inputs
            .iter()
            .chain(&restored.current_input)
            .chain([&restored.start_time]);
        if let Some(v) = numbers.into_iter().find(|v| !v.is_finite()) {
            return Err(ModelError::error(format!(
                "serialized state holds a non-finite input or time ({v})"
            )));
        }
        *self = restored;
        Ok(())
    }

    fn check_restored(&mut self) -> Result<(), ModelError> {
        // Every number of the state, the cached trim and the integrator's fields included.
        fmi2::snapshot::check_finite(self).map_err(ModelError::error)
    }
}

impl ReadsPlant for PlantModel {
    #[inline]
    fn simulator(&mut self) -> Result<&Simulator, ModelError> {
        // Every output read comes here: the usual case (built, inputs passed) inline, the
        // rest out of line.
        if !(self.synced.inputs && self.running.is_some()) {
            self.apply_inputs_out_of_line()?;
        }
        match &self.running {
            Some(r) => Ok(&r.sim),
            // apply_inputs builds the vehicle or fails.
            None => Err(ModelError::error("the vehicle is not built")),
        }
    }
}

impl SetsPlant for PlantModel {
    fn plant_parameters(&mut self) -> &mut PlantParameters {
        &mut self.settings.plant
    }

    fn parameters_changed(&mut self) {
        self.settings_changed();
    }
}

// The C symbols only in the packaged library (`cargo xtask dist` turns the feature on), so
// that other crates (AUVMission, the packager, tests) can link this one as a plain rlib.
#[cfg(any(feature = "export", feature = "rust-api"))]
fmi2::export_fmi2!(PlantModel);

#[cfg(test)]
mod tests {
    use super::*;

    fn var(name: &str) -> Var {
        let (index, def) = plant_table()
            .variables
            .iter()
            .enumerate()
            .find(|(_, v)| v.name == name)
            .unwrap_or_else(|| panic!("{name}"));
        Var {
            index,
            vr: def.vr,
            def,
        }
    }

    fn plant() -> PlantModel {
        PlantModel::new(&InstanceInfo {
            instance_name: "test".into(),
            fmu_type: FmuType::CoSimulation,
            resource_location: None,
            resource_dir: None,
            visible: false,
            logging_on: false,
        })
        .unwrap()
    }

    #[test]
    fn a_state_of_the_previous_format_is_refused_and_the_instance_kept() {
        let mut m = plant();
        m.set_real(var("z0"), 12.0).unwrap();
        let mut old = Model::serialize(&m);
        old[..4].copy_from_slice(&(STATE_FORMAT - 1).to_le_bytes());
        let mut other = plant();
        let e = other.deserialize(&old).unwrap_err().to_string();
        assert!(e.contains(&format!("format {}", STATE_FORMAT - 1)), "{e}");
        assert_eq!(other.get_real(var("z0")).unwrap(), 0.0);
        // Truncated bytes of this format: refused too; whole bytes restore.
        let good = Model::serialize(&m);
        assert!(other.deserialize(&good[..good.len() - 3]).is_err());
        other.deserialize(&good).unwrap();
        assert_eq!(other.get_real(var("z0")).unwrap(), 12.0);
    }

    /// Each state and derivative variable reads its own component of the state vector and of
    /// the derivative vector (the accessors' indices follow `table::STATES`).
    #[test]
    fn states_and_derivatives_read_their_own_components() {
        let mut m = plant();
        // Away from the origin and the trim, so that the components differ.
        m.set_real(var("x0"), 3.0).unwrap();
        m.set_real(var("y0"), -7.0).unwrap();
        m.set_real(var("n_prop"), 900.0).unwrap();
        m.set_real(var("delta_r1"), 0.1).unwrap();
        let mut x = [0.0; 13];
        m.get_states(&mut x);
        let mut dx = [0.0; 13];
        m.derivatives(&mut dx).unwrap();
        for (i, s) in table::STATES.iter().enumerate() {
            let name = auv_fmu::sim::STATE_NAMES[i];
            assert_eq!(
                m.get_real(var(name)).unwrap().to_bits(),
                x[i].to_bits(),
                "{name}"
            );
            let d = m.get_real(var(s.der_name)).unwrap();
            assert_eq!(d.to_bits(), dx[i].to_bits(), "{}", s.der_name);
        }
    }

    #[test]
    fn profile_parameters_are_settable_and_checked() {
        let mut m = plant();
        for (name, value) in [
            ("fin_pair_mean", 1.0),
            ("K_up", -0.19),
            ("prop_model", 1.0),
            ("prop_reverse", 0.6),
        ] {
            m.set_real(var(name), value).unwrap();
            assert_eq!(m.get_real(var(name)).unwrap(), value, "{name}");
        }
        for (name, value) in [
            ("K_up", f64::NAN),
            ("K_up", 0.5),
            ("fin_pair_mean", 0.5),
            ("prop_wake", 1.0),
            ("prop_D", -1.0),
        ] {
            let before = m.get_real(var(name)).unwrap();
            let e = m.set_real(var(name), value).unwrap_err().to_string();
            assert!(e.contains(name), "{name} = {value}: {e}");
            assert_eq!(m.get_real(var(name)).unwrap().to_bits(), before.to_bits());
        }
        // The curve propeller at its trim: shaft power from the outputs, no energy yet (the
        // stepping is tests/python/test_profile_fmu.py's, with a master's logger).
        let n = m.get_real(var("trim.n_prop")).unwrap();
        m.set_real(var("n_prop"), n).unwrap();
        let power = m.get_real(var("shaft_power")).unwrap();
        assert!(power > 0.0 && power < 200.0, "{power} W");
        assert_eq!(m.get_real(var("shaft_energy")).unwrap(), 0.0);
    }
}
