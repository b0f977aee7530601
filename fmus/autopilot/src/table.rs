//! The variable table of `AUVAutopilot`: the library's autopilot (`auv_fmu::control`) and,
//! optionally, its lawnmower guidance, as a Co-Simulation FMU that drives `AUVPlant`.
//!
//! Names are chosen for port-to-port coupling: every measurement input has the name, unit and
//! value reference of the `AUVPlant` output it reads (built from the plant table, so they
//! cannot drift), and every command output the name, unit and value reference of the plant
//! input it drives. The heading reference *input* is `psi_ref`; the heading reference the
//! autopilot actually steers to (path course plus the cross-track correction) is the output
//! `psi_cmd` (an output cannot share the input's name).
//!
//! Timing (the communication step is the controller's sample time): `fmi2DoStep(t, h)` runs
//! the control law once, on the inputs set before the call (the measurements at t), with
//! sample time h; the commands it computes are the outputs from then on, meant for the
//! interval [t, t + h]. Outputs therefore never depend on inputs of the same instant (no
//! direct feedthrough; `dependencies=""`). A master that steps the autopilot first and then
//! hands its outputs to the plant before stepping the plant over the same interval
//! (Gauss-Seidel) reproduces the library's sampled loop (`auv_fmu::mission::run_mission`)
//! exactly; a master that exchanges values only at communication points (Jacobi) holds each
//! command one communication step longer. Before the first step the outputs are the design
//! model's trim commands at the design speed.
//!
//! The shared pieces (the gain list [`GAINS`], the lawnmower parameters, the enumerations)
//! are used by the `AUVMission` table too.

use auv_fmu::control::Gains;
pub use auv_fmu::control::MAX_SAMPLE_TIME;
use auv_fmu::guidance::Lawnmower;
use auv_fmu::KNOT_MPS;

use auv_fmu::Controls;
use auv_plant_fmu::table::{plant_table, vr as plant_vr};
use fmi2::{Access, Decl, Declared, Get, ModelError};
use model_description::*;

use crate::{AutopilotModel, ControllerSettings, Guidance};

/// Value references of the autopilot's variables (Real unless noted). Measurements and
/// commands reuse the plant's value references ([`plant_vr`]).
pub mod vr {
    use super::plant_vr;
    // Command outputs: the plant's command inputs.
    pub const N_PROP: u32 = plant_vr::N_PROP;
    pub const DELTA_S1: u32 = plant_vr::DELTA_S1;
    pub const DELTA_S2: u32 = plant_vr::DELTA_S2;
    pub const DELTA_R1: u32 = plant_vr::DELTA_R1;
    pub const DELTA_R2: u32 = plant_vr::DELTA_R2;
    // Reference inputs.
    pub const U_REF: u32 = 40;
    pub const Z_REF: u32 = 41;
    pub const PSI_REF: u32 = 42;
    pub const PHI_REF: u32 = 43;
    // Outputs (shared with AUVMission).
    pub const THETA_REF: u32 = 300;
    pub const PSI_CMD: u32 = 301;
    pub const CROSS_TRACK_ERROR: u32 = 302;
    /// Lawnmower geometry: leg_length, spacing, depth, speed (Real), from LAWNMOWER.
    pub const LAWNMOWER: u32 = 310;
    pub const LOS_LOOKAHEAD: u32 = 314;
    /// AUVAutopilot only: speed of the design trim in `references` guidance.
    pub const DESIGN_SPEED: u32 = 316;
    /// The gains: `GAINS[i]` has vr `GAINS + i`.
    pub const GAINS: u32 = 400;
    // Integer / Enumeration.
    pub const CONTROLLER: u32 = 10;
    pub const GUIDANCE: u32 = 11;
    pub const LAWNMOWER_LEGS: u32 = 12;
    pub const HEADING_LAW: u32 = 13;
    /// 1 survey at depth, 2 launch to recovery (AUVAutopilot's default 2, AUVMission's 1).
    pub const MISSION_PROFILE: u32 = 20;
    // Boolean (a vr no Real output has, so ModelStructure is unambiguous).
    pub const MISSION_COMPLETE: u32 = 90;
}

/// The plant outputs the autopilot reads, by their plant names: position and attitude
/// (control and guidance), ground velocity (the path's course rate), velocity through the
/// water u_r, v_r, w_r (speed loop, roll feed-forward, the heave and sway feedback), rates
/// p, q, r (the loops' derivative action) and speed.
pub const MEASUREMENTS: [&str; 16] = [
    "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "u_r", "v_r", "w_r", "p", "q", "r",
    "speed",
];

/// The plant inputs the autopilot drives, in `Controls` order.
pub const COMMANDS: [&str; 5] = ["n_prop", "delta_s1", "delta_s2", "delta_r1", "delta_r2"];

/// One flattened gain of [`Gains`]: its FMU name (`gains.` + the serde path), unit, text and
/// accessors. The FMU crates get and set gains only through this list, so the table and the
/// code cannot disagree; a test of the autopilot FMU checks the list against `Gains`'s serde
/// form (every field, exactly once).
#[derive(Clone, Copy)]
pub struct GainParam {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    /// Lower bound the FMU enforces (None: any finite value).
    pub min: Option<f64>,
    pub get: fn(&Gains) -> f64,
    pub set: fn(&mut Gains, f64),
}

macro_rules! gain {
    ($name:literal, $unit:literal, $min:expr, $desc:literal, $($field:ident).+) => {
        GainParam {
            name: concat!("gains.", $name),
            unit: $unit,
            description: $desc,
            min: $min,
            get: |g| g.$($field).+,
            set: |g, v| g.$($field).+ = v,
        }
    };
}

const NONNEG: Option<f64> = Some(0.0);
const POS: Option<f64> = Some(f64::MIN_POSITIVE);

/// Every Real field of [`Gains`] (the heading law is the Enumeration `gains.heading_law` with
/// the Real `gains.los_lookahead`).
pub const GAINS: [GainParam; 33] = [
    gain!(
        "z_ref_tau",
        "s",
        NONNEG,
        "Depth reference low-pass time constant",
        z_ref_tau
    ),
    gain!(
        "k_pd",
        "rad/m",
        None,
        "Depth: theta_ref per m of depth error",
        k_pd
    ),
    gain!(
        "k_id",
        "rad/m/s",
        None,
        "Depth integral: theta_ref per m s of depth error (anti-windup: inside 2 m, term within theta_ref_limit / 2)",
        k_id
    ),
    gain!(
        "theta_ref_limit",
        "rad",
        POS,
        "Limit of |theta_ref - theta_trim|",
        theta_ref_limit
    ),
    gain!(
        "k_pp",
        "",
        None,
        "Pitch loop: stern plane per rad of pitch error (rad/rad)",
        k_pp
    ),
    gain!(
        "k_dp",
        "s",
        None,
        "Pitch loop: stern plane per rad/s of measured q (rad s/rad)",
        k_dp
    ),
    gain!(
        "k_py",
        "rad/m",
        None,
        "Cross-track: psi_ref per m of cross-track error",
        k_py
    ),
    gain!(
        "k_iy",
        "rad/m/s",
        None,
        "Cross-track integral: psi_ref per m s of cross-track error (anti-windup: inside 5 m, term within intercept_limit / 2)",
        k_iy
    ),
    gain!(
        "intercept_limit",
        "rad",
        POS,
        "Limit of |psi_ref - chi_path| (largest intercept angle)",
        intercept_limit
    ),
    gain!(
        "k_ppsi",
        "",
        None,
        "Yaw loop: rudder per rad of heading error (rad/rad)",
        k_ppsi
    ),
    gain!(
        "k_dpsi",
        "s",
        None,
        "Yaw loop: rudder per rad/s of measured r - r_ref (rad s/rad)",
        k_dpsi
    ),
    gain!(
        "k_rff",
        "s",
        None,
        "Rudder per unit reference yaw rate (turn feed-forward), rad/(rad/s)",
        k_rff
    ),
    gain!(
        "k_ps",
        "rev.s/min/m",
        None,
        "Speed PD: proportional gain, rpm/(m/s)",
        k_ps
    ),
    gain!(
        "k_ds",
        "rev.s^2/min/m",
        None,
        "Speed PD: derivative gain, rpm/(m/s^2)",
        k_ds
    ),
    gain!(
        "k_pphi",
        "",
        None,
        "Roll loop: fin per rad of roll error (rad/rad)",
        k_pphi
    ),
    gain!(
        "k_dphi",
        "s",
        None,
        "Roll loop: fin per rad/s of measured p, subtracted (rad s/rad)",
        k_dphi
    ),
    gain!(
        "kappa",
        "",
        NONNEG,
        "Share of the roll command given to the stern planes (paper eq. (71))",
        kappa
    ),
    gain!(
        "smc_pitch.gamma1",
        "",
        None,
        "Pitch sliding mode: weight of e' in s = gamma1 e' + gamma2 e",
        smc_pitch.gamma1
    ),
    gain!(
        "smc_pitch.gamma2",
        "1/s",
        None,
        "Pitch sliding mode: weight of e in s",
        smc_pitch.gamma2
    ),
    gain!(
        "smc_pitch.gamma3",
        "rad",
        NONNEG,
        "Pitch sliding mode: switching amplitude (fin)",
        smc_pitch.gamma3
    ),
    gain!(
        "smc_pitch.phi",
        "rad/s",
        NONNEG,
        "Pitch sliding mode: boundary layer (0: sign function)",
        smc_pitch.phi
    ),
    gain!(
        "smc_yaw.gamma1",
        "",
        None,
        "Yaw sliding mode: weight of e' in s = gamma1 e' + gamma2 e",
        smc_yaw.gamma1
    ),
    gain!(
        "smc_yaw.gamma2",
        "1/s",
        None,
        "Yaw sliding mode: weight of e in s",
        smc_yaw.gamma2
    ),
    gain!(
        "smc_yaw.gamma3",
        "rad",
        NONNEG,
        "Yaw sliding mode: switching amplitude (fin)",
        smc_yaw.gamma3
    ),
    gain!(
        "smc_yaw.phi",
        "rad/s",
        NONNEG,
        "Yaw sliding mode: boundary layer (0: sign function)",
        smc_yaw.phi
    ),
    gain!(
        "t_f",
        "s",
        NONNEG,
        "Derivative filter time constant of the speed loop",
        t_f
    ),
    gain!(
        "k_w",
        "s/m",
        None,
        "Pitch loop: stern plane per m/s of heave w_r (rad s/m)",
        k_w
    ),
    gain!(
        "fin_limit",
        "rad",
        POS,
        "Fin limit the autopilot respects",
        fin_limit
    ),
    gain!(
        "rpm_limit",
        "rpm",
        POS,
        "Propeller limit the autopilot respects",
        rpm_limit
    ),
    gain!(
        "k_ms",
        "",
        None,
        "Pitch loop: gain on its own previous command (the coupling delay state)",
        k_ms
    ),
    gain!(
        "k_v",
        "s/m",
        None,
        "Yaw loop: rudder per m/s of sway v_r (rad s/m)",
        k_v
    ),
    gain!(
        "k_mr",
        "",
        None,
        "Yaw loop: gain on its own previous command (the coupling delay state)",
        k_mr
    ),
    gain!(
        "k_ma",
        "",
        None,
        "Roll loop: gain on its own previous command (the coupling delay state)",
        k_ma
    ),
];

/// Default lookahead of the LOS law, m (docs/autopilot-design.md uses 10 m).
pub const DEFAULT_LOS_LOOKAHEAD: f64 = 10.0;

/// The Real lawnmower parameters, in vr order from [`vr::LAWNMOWER`]: name, unit, text, get,
/// set.
pub type LawnmowerField = (
    &'static str,
    &'static str,
    &'static str,
    fn(&Lawnmower) -> f64,
    fn(&mut Lawnmower, f64),
);
pub const LAWNMOWER: [LawnmowerField; 4] = [
    (
        "lawnmower.leg_length",
        "m",
        "Length of each survey leg (north/south)",
        |l| l.leg_length,
        |l, v| l.leg_length = v,
    ),
    (
        "lawnmower.spacing",
        "m",
        "Distance between legs (stepping east); turns of radius spacing / 2",
        |l| l.spacing,
        |l, v| l.spacing = v,
    ),
    (
        "lawnmower.depth",
        "m",
        "Survey depth (the depth reference)",
        |l| l.depth,
        |l, v| l.depth = v,
    ),
    (
        "lawnmower.speed",
        "m/s",
        "Survey speed through water (the speed reference)",
        |l| l.speed,
        |l, v| l.speed = v,
    ),
];

const SOURCE: &str = "model notes 9, 10";

pub fn real(
    name: &'static str,
    vr: u32,
    causality: Causality,
    unit: &'static str,
    start: Start,
    description: &'static str,
) -> Variable {
    Variable {
        source: SOURCE,
        ..model_description::real_variable(
            name,
            vr,
            causality,
            Variability::Discrete,
            unit,
            start,
            description,
        )
    }
}

pub fn with_min(mut v: Variable, lo: Option<f64>) -> Variable {
    if let Kind::Real { min, .. } = &mut v.kind {
        *min = lo;
    }
    v
}

fn discrete(
    name: &'static str,
    vr: u32,
    kind: Kind,
    start: Start,
    description: &'static str,
) -> Variable {
    Variable {
        name,
        vr,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        kind,
        start,
        description: description.into(),
        source: SOURCE,
    }
}

/// The plant variable called `name` (the table is built from constants: a missing name is a
/// programming error, caught by the tests).
pub fn plant_variable(name: &str) -> &'static Variable {
    plant_table()
        .variables
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("AUVPlant has no variable {name}"))
}

/// A plant output as an autopilot input: same name, value reference, unit and description.
fn measurement(name: &str) -> Variable {
    let p = plant_variable(name);
    Variable {
        causality: Causality::Input,
        variability: Variability::Continuous,
        initial: None,
        start: Start::Real(0.0),
        source: "AUVPlant output of the same name",
        ..p.clone()
    }
}

/// A plant input as an output of the controller: same name, value reference and unit.
pub fn command(name: &str) -> Variable {
    let p = plant_variable(name);
    Variable {
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: Some(Initial::Calculated),
        start: Start::None,
        source: "AUVPlant input of the same name",
        ..p.clone()
    }
}

/// What a model running the controller reports after its last control step (AUVAutopilot,
/// AUVMission).
#[derive(Debug, Clone, Copy)]
pub struct ControlReadout {
    pub commands: Controls,
    pub theta_ref: f64,
    pub psi_cmd: f64,
    pub cross_track: f64,
}

/// A model that runs the controller and can report its outputs.
pub trait RunsController {
    /// The outputs of the last control step (the controller built first if need be).
    fn control_readout(&mut self) -> Result<ControlReadout, ModelError>;
}

/// A model whose settings hold the controller's parameters (AUVAutopilot, AUVMission).
pub trait SetsController {
    fn controller_settings(&mut self) -> &mut ControllerSettings;
    /// A controller parameter was set: what was built from the old settings is stale.
    fn controller_changed(&mut self);
}

/// A controller output: computed in doStep from the inputs before the step, so no direct
/// feedthrough (no dependencies).
fn controller_output<M>(variable: Variable, get: Get<M, f64>) -> Decl<M> {
    Decl::unknown(variable, vec![], Access::real(get))
}

/// Commands, theta_ref, psi_cmd and cross_track_error (shared with AUVMission).
pub fn controller_outputs<M: RunsController>() -> Vec<Decl<M>> {
    use Causality::Output;
    // In COMMANDS order (`Controls` order).
    let commands: [Get<M, f64>; 5] = [
        |m, _| Ok(m.control_readout()?.commands.n_rpm),
        |m, _| Ok(m.control_readout()?.commands.delta_s1),
        |m, _| Ok(m.control_readout()?.commands.delta_s2),
        |m, _| Ok(m.control_readout()?.commands.delta_r1),
        |m, _| Ok(m.control_readout()?.commands.delta_r2),
    ];
    let mut v: Vec<Decl<M>> = COMMANDS
        .iter()
        .zip(commands)
        .map(|(n, get)| controller_output(command(n), get))
        .collect();
    v.push(controller_output(
        real(
            "theta_ref",
            vr::THETA_REF,
            Output,
            "rad",
            Start::None,
            "Pitch reference of the depth loop (last control step)",
        ),
        |m: &mut M, _| Ok(m.control_readout()?.theta_ref),
    ));
    v.push(controller_output(
        real(
            "psi_cmd",
            vr::PSI_CMD,
            Output,
            "rad",
            Start::None,
            "Heading the autopilot steers to: path course plus cross-track correction (lawnmower), or the psi_ref input (references)",
        ),
        |m: &mut M, _| Ok(m.control_readout()?.psi_cmd),
    ));
    v.push(controller_output(
        real(
            "cross_track_error",
            vr::CROSS_TRACK_ERROR,
            Output,
            "m",
            Start::None,
            "Signed cross-track error to the active path segment, positive to starboard (0 in references guidance)",
        ),
        |m: &mut M, _| Ok(m.control_readout()?.cross_track),
    ));
    v
}

/// A controller parameter (Real or Integer), read from and written to the controller settings.
fn controller_parameter<M: SetsController>(v: Variable) -> Decl<M> {
    let access = match v.kind {
        Kind::Real { .. } => Access::real_settable(
            |m: &mut M, var| {
                let value = m.controller_settings().get_real(var.vr);
                value.ok_or_else(|| ModelError::no_real_value(var))
            },
            |m, var, x| {
                let set = m.controller_settings().set_real(var, x);
                set.unwrap_or_else(|| Err(ModelError::real_not_settable(var)))?;
                m.controller_changed();
                Ok(())
            },
        ),
        _ => Access::integer_settable(
            |m: &mut M, var| {
                let value = m.controller_settings().get_integer(var.vr);
                value.ok_or_else(|| ModelError::no_integer_value(var))
            },
            |m, var, x| {
                let set = m.controller_settings().set_integer(var, x);
                set.unwrap_or_else(|| Err(ModelError::not_settable(var)))?;
                m.controller_changed();
                Ok(())
            },
        ),
    };
    Decl::new(v, access)
}

/// The controller choice, lawnmower geometry, heading law and every gain (shared with
/// AUVMission).
pub fn controller_parameters<M: SetsController>() -> Vec<Decl<M>> {
    use Causality::Parameter;
    let survey = Lawnmower::default();
    let gains = Gains::default();
    let mut v = vec![discrete(
        "controller",
        vr::CONTROLLER,
        CHOICE,
        Start::Integer(1),
        "Inner pitch and yaw laws: 1 conventional (linear, the sampled design), 2 smc (sliding mode)",
    )];
    v.push(discrete(
        "lawnmower.legs",
        vr::LAWNMOWER_LEGS,
        Kind::Integer {
            min: Some(1),
            max: Some(1000),
        },
        Start::Integer(survey.legs as i32),
        "Number of survey legs",
    ));
    for (i, (name, unit, desc, get, _)) in LAWNMOWER.into_iter().enumerate() {
        let p = real(
            name,
            vr::LAWNMOWER + i as u32,
            Parameter,
            unit,
            Start::Real(get(&survey)),
            desc,
        );
        // Depth may be 0 (the surface); lengths and speed must be positive.
        v.push(with_min(
            p,
            Some(if name == "lawnmower.depth" {
                0.0
            } else {
                f64::MIN_POSITIVE
            }),
        ));
    }
    v.push(discrete(
        "gains.heading_law",
        vr::HEADING_LAW,
        CHOICE,
        Start::Integer(1),
        "Outer heading law: 1 cross_track_pd (cross-track PI, paper eq. (67) plus integral), 2 los (line of sight, lookahead gains.los_lookahead)",
    ));
    v.push(with_min(
        real(
            "gains.los_lookahead",
            vr::LOS_LOOKAHEAD,
            Parameter,
            "m",
            Start::Real(DEFAULT_LOS_LOOKAHEAD),
            "Lookahead Delta of the line-of-sight law (used when gains.heading_law = los)",
        ),
        Some(f64::MIN_POSITIVE),
    ));
    for (i, g) in GAINS.iter().enumerate() {
        v.push(with_min(
            real(
                g.name,
                vr::GAINS + i as u32,
                Parameter,
                g.unit,
                Start::Real((g.get)(&gains)),
                g.description,
            ),
            g.min,
        ));
    }
    v.into_iter().map(controller_parameter).collect()
}

/// The choices (controller, heading law, guidance) are Integer parameters with their codes in
/// the description, not FMI Enumerations: DNV's libcosim does not expose Enumeration
/// variables at all (its users could not choose the controller), while every master sets an
/// Integer. The codes are the former enumeration items.
const CHOICE: Kind = Kind::Integer {
    min: Some(1),
    max: Some(2),
};

/// The enumerations of the controller parameters: none (the choices are bounded Integers, 1 or 2).
pub fn controller_enumerations() -> Vec<Enumeration> {
    vec![]
}

/// The `mission_profile` parameter with its default `start` (1 or 2).
pub fn mission_profile<M: SetsController>(start: i32) -> Decl<M> {
    controller_parameter(discrete(
        "mission_profile",
        vr::MISSION_PROFILE,
        CHOICE,
        Start::Integer(start),
        "What the lawnmower mission flies: 1 survey (the paper's: starts trimmed at lawnmower.depth, complete at the end of the last leg), 2 launch_to_recovery (starts floating at rest at the surface, soft-starts the propeller, dives to lawnmower.depth, flies the survey, climbs to the surface; mission_complete when the hull breaks the surface, then propeller stopped)",
    ))
}

/// The mission-complete flag.
pub fn mission_complete(description: &'static str) -> Variable {
    Variable {
        name: "mission_complete",
        vr: vr::MISSION_COMPLETE,
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: Some(Initial::Calculated),
        kind: Kind::Boolean,
        start: Start::None,
        description: description.into(),
        source: "model note 10",
    }
}

/// An input of the autopilot, read and written in the model's input arrays (no rebuild).
fn input(variable: Variable, access: Access<AutopilotModel>) -> Decl<AutopilotModel> {
    Decl::new(variable, access)
}

/// A measurement: the measurements are declared first, so a measurement's position in the
/// table is its index in `AutopilotModel::measurements` (MEASUREMENTS order).
const MEASUREMENT_ACCESS: Access<AutopilotModel> =
    fmi2::settable_real!(|m, var| m.measurements[var.index]);

/// A reference input: u_ref, z_ref, psi_ref, phi_ref from `vr::U_REF` on.
const REFERENCE_ACCESS: Access<AutopilotModel> =
    fmi2::settable_real!(|m, var| m.references[(var.vr - vr::U_REF) as usize]);

/// Every variable of AUVAutopilot, in the order of modelDescription.xml.
fn declarations() -> Vec<Decl<AutopilotModel>> {
    use Causality::{Input, Parameter};
    let survey = Lawnmower::default();
    let mut v: Vec<Decl<AutopilotModel>> = MEASUREMENTS
        .iter()
        .map(|n| input(measurement(n), MEASUREMENT_ACCESS))
        .collect();
    v.push(input(
        with_min(
            real(
                "u_ref",
                vr::U_REF,
                Input,
                "m/s",
                Start::Real(survey.speed),
                "Speed reference through water (references guidance); needs a level trim of the design model",
            ),
            Some(0.1),
        ),
        REFERENCE_ACCESS,
    ));
    v.push(input(
        real(
            "z_ref",
            vr::Z_REF,
            Input,
            "m",
            Start::Real(survey.depth),
            "Depth reference, positive down (references guidance)",
        ),
        REFERENCE_ACCESS,
    ));
    v.push(input(
        real(
            "psi_ref",
            vr::PSI_REF,
            Input,
            "rad",
            Start::Real(0.0),
            "Heading reference (references guidance)",
        ),
        REFERENCE_ACCESS,
    ));
    v.push(input(
        real(
            "phi_ref",
            vr::PHI_REF,
            Input,
            "rad",
            Start::Real(0.0),
            "Roll reference (both guidance modes)",
        ),
        REFERENCE_ACCESS,
    ));
    v.extend(controller_outputs());
    v.push(Decl::unknown(
        mission_complete(
            "True once the mission is complete (lawnmower guidance): mission_profile 1, the end of the last leg passed (control goes on along the last leg); 2, back at the surface (the hull breaks it; propeller stopped from then on)",
        ),
        vec![],
        Access::boolean(|m, _| Ok(m.running()?.complete)),
    ));
    v.extend(controller_parameters());
    // The SSP system (this autopilot and AUVPlant, which starts floating) flies the whole
    // mission by default.
    v.push(mission_profile(2));
    v.push(Decl::new(
        discrete(
            "guidance",
            vr::GUIDANCE,
            CHOICE,
            Start::Integer(2),
            "Where the references come from: 1 references (the u_ref, z_ref, psi_ref inputs), 2 lawnmower (the built-in survey from the origin heading north, lawnmower.*)",
        ),
        Access::integer_settable(
            |m, _| {
                Ok(match m.settings.guidance {
                    Guidance::References => 1,
                    Guidance::Lawnmower => 2,
                })
            },
            |m, _, value| {
                m.settings.guidance = match value {
                    1 => Guidance::References,
                    2 => Guidance::Lawnmower,
                    other => {
                        return Err(ModelError::error(format!(
                            "guidance = {other}: not an item of Guidance (1 references, 2 lawnmower)"
                        )))
                    }
                };
                m.running = None;
                Ok(())
            },
        ),
    ));
    v.push(Decl::new(
        with_min(
            real(
                "design_speed",
                vr::DESIGN_SPEED,
                Parameter,
                "m/s",
                Start::Real(4.0 * KNOT_MPS),
                "Speed of the design trim (pitch, stern and rudder feed-forwards) in references guidance; lawnmower guidance uses lawnmower.speed",
            ),
            Some(f64::MIN_POSITIVE),
        ),
        fmi2::settable_real!(|m, var| m.settings.design_speed; m.running = None),
    ));
    v
}

/// The table of `AUVAutopilot` and the dispatch of its variables (built once).
pub fn autopilot_declared() -> &'static Declared<AutopilotModel> {
    static DECLARED: fmi2::TableCell<Declared<AutopilotModel>> = fmi2::TableCell::new();
    DECLARED.get_or_init(|| {
        Declared::new(
            declarations(),
            Header {
                name: "AUVAutopilot",
                description: "Autopilot of the REMUS-class AUV (depth-pitch and track-heading loops with integral action, speed, roll; linear or sliding-mode inner loops, designed in discrete time for the communication step with a Jacobi master's one-step delay) with optional lawnmower guidance; one control step per communication step, steps up to 0.1 s",
                provenance: model_description::provenance!(),
                capabilities: Capabilities {
                    model_exchange: false,
                    // A sampled controller: no Jacobian to offer.
                    provides_directional_derivative: false,
                    ..Capabilities::FULL
                },
                // The whole default mission from launch to recovery (complete at ~1044 s) at
                // the step the defaults are designed for; the same as AUVSystem.ssp's default
                // experiment.
                default_experiment: DefaultExperiment {
                    start_time: 0.0,
                    stop_time: 1200.0,
                    tolerance: 1e-6,
                    step_size: 0.05,
                },
                enumerations: controller_enumerations(),
            },
        )
    })
}

/// The table of `AUVAutopilot`.
pub fn autopilot_table() -> &'static ModelTable {
    &autopilot_declared().table
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::check_table;

    /// The measurement accessors rely on it (`MEASUREMENT_ACCESS`).
    #[test]
    fn a_measurement_is_at_its_index_in_the_table() {
        let t = autopilot_table();
        for (i, name) in MEASUREMENTS.iter().enumerate() {
            assert_eq!(t.variables[i].name, *name);
            assert_eq!(t.variables[i].causality, Causality::Input, "{name}");
        }
    }

    #[test]
    fn table_is_valid_and_matches_the_plant() {
        let t = autopilot_table();
        check_table(t).unwrap();
        let plant = plant_table();
        for name in MEASUREMENTS {
            let a = t.variables.iter().find(|v| v.name == name).unwrap();
            let p = plant.variables.iter().find(|v| v.name == name).unwrap();
            assert_eq!(p.causality, Causality::Output);
            assert_eq!(
                (a.causality, a.vr, &a.kind),
                (Causality::Input, p.vr, &p.kind)
            );
        }
        for name in COMMANDS {
            let a = t.variables.iter().find(|v| v.name == name).unwrap();
            let p = plant.variables.iter().find(|v| v.name == name).unwrap();
            assert_eq!(p.causality, Causality::Input);
            assert_eq!(
                (a.causality, a.vr, &a.kind),
                (Causality::Output, p.vr, &p.kind)
            );
        }
    }
}
