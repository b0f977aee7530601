//! `AUVAutopilot`: the autopilot of the `auv_fmu` library (`auv_fmu::control::Autopilot`) with
//! the lawnmower guidance (`auv_fmu::guidance::PathFollower`) as an FMI 2.0 Co-Simulation FMU.
//!
//! The variables are the table [`table`]. Timing: one control
//! step per `fmi2DoStep(t, h)`, on the inputs set before the call, with sample time h; its
//! commands are the outputs after the call, meant for [t, t + h] (see the table's module
//! documentation for what that means for Gauss-Seidel and Jacobi masters). Everything about
//! the control law lives in the library, so the FMU and `run_mission` compute the same
//! commands from the same measurements.

use auv_fmu::control::{Autopilot, References, MAX_SAMPLE_TIME};
use auv_fmu::guidance::TrackReference;
use auv_fmu::kinematics::rotation_zyx;
use auv_fmu::mission::{GuidedAutopilot, Profile};
use auv_fmu::{Controls, Outputs, Plant, VehicleParams};
use auv_plant_fmu::error::AdapterError;
use fmi2::{InstanceInfo, Logger, Model, ModelError, ModelResult, Status, Var};
use model_description::ModelTable;
use nalgebra::{Vector2, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use table::{
    autopilot_declared, autopilot_table, vr, ControlReadout, RunsController, SetsController,
    MEASUREMENTS,
};

pub mod settings;
pub mod table;

pub use settings::ControllerSettings;

/// The table accessor the packager reads.
pub fn model_table() -> &'static ModelTable {
    autopilot_table()
}

/// Where the references come from (the `guidance` Enumeration).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Guidance {
    /// u_ref, z_ref, psi_ref (and phi_ref) inputs.
    References,
    /// The built-in lawnmower (phi_ref still from its input).
    Lawnmower,
}

/// Everything a master sets before initialisation ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Settings {
    controller: ControllerSettings,
    guidance: Guidance,
    /// m/s
    design_speed: f64,
}

/// The running controller, built from the settings when they are complete.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Running {
    /// The library's guidance + autopilot for one control sample (as run_mission uses it).
    guided: GuidedAutopilot,
    /// Whether the depth reference filter was started (at the first measured depth).
    started: bool,
    commands: Controls,
    theta_ref: f64,
    psi_cmd: f64,
    cross_track: f64,
    complete: bool,
}

/// The FMU instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AutopilotModel {
    settings: Settings,
    /// The measurement inputs, in [`MEASUREMENTS`] order.
    measurements: [f64; MEASUREMENTS.len()],
    /// u_ref, z_ref, psi_ref, phi_ref.
    references: [f64; 4],
    running: Option<Running>,
}

/// Bumped whenever the serialised layout of [`AutopilotModel`] changes.
const STATE_FORMAT: u32 = 4;

const REFERENCE_VRS: [u32; 4] = [vr::U_REF, vr::Z_REF, vr::PSI_REF, vr::PHI_REF];

fn start_of(v: u32) -> f64 {
    autopilot_table().real_start(v)
}

/// The plant outputs the autopilot reads, as the library's record of them. Fields the
/// autopilot does not use (alpha, beta, current speeds) are 0.
pub fn outputs_from(m: &[f64; MEASUREMENTS.len()]) -> Outputs {
    let at = |name: &str| {
        m[MEASUREMENTS
            .iter()
            .position(|n| *n == name)
            .expect("a measurement")]
    };
    Outputs {
        position: Vector3::new(at("x"), at("y"), at("z")),
        euler: Vector3::new(at("phi"), at("theta"), at("psi")),
        velocity_ground: Vector3::new(at("u"), at("v"), at("w")),
        nu_r: Vector6::new(at("u_r"), at("v_r"), at("w_r"), at("p"), at("q"), at("r")),
        speed: at("speed"),
        alpha: 0.0,
        beta: 0.0,
        current_speed: 0.0,
        model_current_speed: 0.0,
    }
}

/// Horizontal position and NED ground velocity, as run_mission hands them to the follower.
pub fn horizontal(y: &Outputs) -> (Vector2<f64>, Vector2<f64>) {
    let rot = rotation_zyx(y.euler[0], y.euler[1], y.euler[2]);
    let v = rot * y.velocity_ground;
    (
        Vector2::new(y.position[0], y.position[1]),
        Vector2::new(v[0], v[1]),
    )
}

impl AutopilotModel {
    fn build(&self) -> Result<Running, AdapterError> {
        let s = &self.settings;
        let c = &s.controller;
        // The feed-forwards come from the nominal vehicle (the controller does not know the
        // plant's variations), as in run_mission.
        let design = Plant::new(VehicleParams::default())?;
        let u_design = match s.guidance {
            Guidance::Lawnmower => c.survey.speed,
            Guidance::References => s.design_speed,
        };
        let trim = auv_fmu::trim(&design, u_design)
            .map_err(|e| format!("no design trim at {u_design} m/s: {e}"))?;
        let ap = Autopilot::new(c.kind, c.gains(), &design, u_design)?;
        let path = c.survey.path()?;
        Ok(Running {
            theta_ref: ap.theta_ref(),
            psi_cmd: ap.psi_ref(),
            guided: GuidedAutopilot::with_profile(
                ap,
                path,
                c.survey.depth,
                c.survey.speed,
                c.profile,
            ),
            started: false,
            // Launched floating at rest, the propeller starts stopped (the mission's soft start).
            commands: match (s.guidance, c.profile) {
                (Guidance::Lawnmower, Profile::LaunchToRecovery) => Controls::default(),
                _ => Controls {
                    n_rpm: trim.n_rpm,
                    delta_s1: trim.delta_s,
                    delta_s2: trim.delta_s,
                    delta_r1: trim.delta_r,
                    delta_r2: trim.delta_r,
                },
            },
            cross_track: 0.0,
            complete: false,
        })
    }

    fn running(&mut self) -> Result<&mut Running, ModelError> {
        if self.running.is_none() {
            self.running = Some(self.build()?);
        }
        Ok(self.running.as_mut().expect("just built"))
    }

    /// One control step over [t, t + h] on the present inputs.
    fn control_step(&mut self, h: f64) -> Result<(), ModelError> {
        if h > MAX_SAMPLE_TIME * (1.0 + 1e-9) {
            return Err(ModelError::error(format!(
                "communicationStepSize {h} s is above the largest sample time the autopilot is designed for, {MAX_SAMPLE_TIME} s: use steps of at most {MAX_SAMPLE_TIME} s"
            )));
        }
        let y = outputs_from(&self.measurements);
        let [u_ref, z_ref, psi_ref, phi_ref] = self.references;
        let guidance = self.settings.guidance;
        let r = self.running()?;
        // An error leaves the instance at the communication point: the step works in place
        // and puts this copy back if it fails (a copy to work on, moved in on success, cost
        // a second copy of the whole controller per step).
        let before = r.clone();
        let result = step_in_place(r, &y, [u_ref, z_ref, psi_ref, phi_ref], guidance, h);
        if result.is_err() {
            *r = before;
        }
        result
    }
}

/// [`AutopilotModel::control_step`] on the running controller `next`, which an error leaves
/// part-way (the caller restores it).
fn step_in_place(
    next: &mut Running,
    y: &Outputs,
    [u_ref, z_ref, psi_ref, phi_ref]: [f64; 4],
    guidance: Guidance,
    h: f64,
) -> Result<(), ModelError> {
    if !next.started {
        next.guided.ap.reset_depth_reference(y.position[2]);
        next.started = true;
    }
    let (c, track) = match guidance {
        Guidance::References => {
            let (_, vel) = horizontal(y);
            let refs = References {
                z: z_ref,
                u: u_ref,
                phi: phi_ref,
                track: TrackReference {
                    cross_track: 0.0,
                    // The ground velocity across the commanded heading.
                    cross_track_rate: -psi_ref.sin() * vel[0] + psi_ref.cos() * vel[1],
                    course: psi_ref,
                    course_rate: 0.0,
                },
            };
            let c = next.guided.ap.step(y, &refs, h);
            (c, refs.track)
        }
        Guidance::Lawnmower => match next.guided.command(y, phi_ref, h) {
            Ok(s) => {
                next.complete = s.complete;
                (Ok(s.commands), s.track)
            }
            Err(e) => (Err(e), TrackReference::default()),
        },
    };
    let c = c.map_err(|e| ModelError::error(format!("control step: {e}")))?;
    let all = [c.n_rpm, c.delta_s1, c.delta_s2, c.delta_r1, c.delta_r2];
    if all.iter().any(|v| !v.is_finite()) {
        return Err(ModelError::error(
            "the control law gave a non-finite command: the measurements are outside its range",
        ));
    }
    next.commands = c;
    next.theta_ref = next.guided.ap.theta_ref();
    next.psi_cmd = next.guided.ap.psi_ref();
    next.cross_track = track.cross_track;
    Ok(())
}

impl Model for AutopilotModel {
    fn table() -> &'static ModelTable {
        autopilot_table()
    }

    fn new(_info: &InstanceInfo) -> Result<Self, ModelError> {
        Ok(AutopilotModel {
            settings: Settings {
                controller: ControllerSettings::with_profile_code(
                    autopilot_table().integer_start(vr::MISSION_PROFILE),
                ),
                guidance: Guidance::Lawnmower,
                design_speed: start_of(vr::DESIGN_SPEED),
            },
            measurements: [0.0; MEASUREMENTS.len()],
            references: REFERENCE_VRS.map(start_of),
            running: None,
        })
    }

    fn get_real(&mut self, var: Var) -> Result<f64, ModelError> {
        autopilot_declared().get_real(self, var, ModelError::no_real_value)
    }

    fn set_real(&mut self, var: Var, value: f64) -> Result<(), ModelError> {
        autopilot_declared().set_real(self, var, value, ModelError::real_not_settable)
    }

    fn get_integer(&mut self, var: Var) -> Result<i32, ModelError> {
        autopilot_declared().get_integer(self, var, ModelError::no_integer_value)
    }

    fn set_integer(&mut self, var: Var, value: i32) -> Result<(), ModelError> {
        autopilot_declared().set_integer(self, var, value, ModelError::not_settable)
    }

    fn get_boolean(&mut self, var: Var) -> Result<bool, ModelError> {
        autopilot_declared().get_boolean(self, var, ModelError::no_boolean_value)
    }

    fn exit_initialization_mode(&mut self, _log: &Logger) -> ModelResult {
        // Build now, so that settings without a design trim fail here, with the reason.
        self.running()?;
        Ok(Status::Ok)
    }

    fn do_step(&mut self, _t: f64, h: f64, _log: &Logger) -> ModelResult {
        self.control_step(h)?;
        Ok(Status::Ok)
    }

    fn serialize(&self) -> Vec<u8> {
        fmi2::snapshot::encode(STATE_FORMAT, self)
    }

    fn deserialize(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let restored: AutopilotModel = fmi2::snapshot::decode(STATE_FORMAT, bytes, "AUVAutopilot")?;
        let invalid =
            |e: String| ModelError::error(format!("serialized state holds invalid settings: {e}"));
        restored.settings.controller.validate().map_err(invalid)?;
        let s = restored.settings.design_speed;
        if !(s.is_finite() && s > 0.0) {
            return Err(invalid(format!("design_speed = {s}")));
        }
        let values = restored.measurements.iter().chain(&restored.references);
        if values.clone().any(|v| !v.is_finite()) {
            return Err(invalid("a non-finite input".into()));
        }
        if let Some(r) = &restored.running {
            r.guided
                .ap
                .validate()
                .map_err(|e| ModelError::error(format!("serialized state: {e}")))?;
        }
        *self = restored;
        Ok(())
    }

    fn check_restored(&mut self) -> Result<(), ModelError> {
        fmi2::snapshot::check_finite(self).map_err(ModelError::error)?;
        if let Some(r) = &self.running {
            self.settings
                .controller
                .check_restored(&r.guided)
                .map_err(ModelError::error)?;
        }
        Ok(())
    }
}

impl RunsController for AutopilotModel {
    fn control_readout(&mut self) -> Result<ControlReadout, ModelError> {
        let r = self.running()?;
        Ok(ControlReadout {
            commands: r.commands,
            theta_ref: r.theta_ref,
            psi_cmd: r.psi_cmd,
            cross_track: r.cross_track,
        })
    }
}

impl SetsController for AutopilotModel {
    fn controller_settings(&mut self) -> &mut ControllerSettings {
        &mut self.settings.controller
    }

    fn controller_changed(&mut self) {
        self.running = None;
    }
}

// The C symbols only in the packaged library (`cargo xtask dist` turns the feature on), so
// that other crates (AUVMission, the packager) can link this one as a plain rlib.
#[cfg(any(feature = "export", feature = "rust-api"))]
fmi2::export_fmi2!(AutopilotModel);

#[cfg(test)]
mod tests {
    use crate::table::GAINS;

    /// Leaf paths of a serde_json value, "a.b.c".
    fn leaves(v: &serde_json::Value, prefix: &str, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    leaves(x, &p, out);
                }
            }
            _ => out.push(prefix.to_string()),
        }
    }

    #[test]
    fn gain_list_is_every_field_of_gains_exactly_once() {
        let g = auv_fmu::control::Gains::default();
        let json = serde_json::to_value(g).unwrap();
        let mut fields = Vec::new();
        leaves(&json, "", &mut fields);
        // The heading law is the Enumeration gains.heading_law (+ gains.los_lookahead).
        // from_sample_time is switched off by setting a designed gain (settings::DESIGNED).
        fields.retain(|f| f != "heading_law" && f != "from_sample_time");
        let mut listed: Vec<String> = GAINS
            .iter()
            .map(|p| p.name.strip_prefix("gains.").unwrap().to_string())
            .collect();
        fields.sort();
        listed.sort();
        assert_eq!(fields, listed);
        // Each accessor reads and writes its own field (and no other).
        for (i, p) in GAINS.iter().enumerate() {
            let mut h = g;
            let marker = 1000.0 + i as f64;
            (p.set)(&mut h, marker);
            assert_eq!((p.get)(&h), marker);
            let mut changed = Vec::new();
            let (a, b) = (
                serde_json::to_value(g).unwrap(),
                serde_json::to_value(h).unwrap(),
            );
            for f in &fields {
                let ptr = format!("/{}", f.replace('.', "/"));
                if a.pointer(&ptr) != b.pointer(&ptr) {
                    changed.push(f.clone());
                }
            }
            assert_eq!(
                changed,
                [p.name.strip_prefix("gains.").unwrap()],
                "{}",
                p.name
            );
            assert_eq!(
                b.pointer(&format!("/{}", changed[0].replace('.', "/")))
                    .unwrap(),
                marker
            );
        }
    }
}
