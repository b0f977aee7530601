//! The variable table of `AUVPlant`: the 6-DOF vehicle as an FMU.
//!
//! Value references are fixed here and nowhere else. Each variable is declared once, in
//! `declarations`, with its attributes, its dependencies (outputs and derivatives) and its
//! accessor; the table, its `ModelStructure` and the adapter's dispatch all follow from that
//! list ([`plant_declared`]). Vehicle parameters come from
//! `auv_fmu::params::FIELDS` (names, units and documentation of MODEL.md 2-6), so a parameter
//! added to the library appears in the FMU with the next build.

use auv_fmu::current::{CurrentParams, FIELDS as CURRENT_FIELDS};
use auv_fmu::params::{ParamInfo, FIELDS};
use auv_fmu::{VehicleParams, KNOT_MPS};

use fmi2::{check_real, Access, Decl, Declared, Get, ModelError, Set, Var};
use model_description::units;
use model_description::*;

use crate::outputs::{read_state, ReadsPlant};
use crate::parameters::{self, SetsPlant};
use crate::{PlantModel, FLOATING_INITIALS};

/// Value references of the plant's variables (Real unless noted).
pub mod vr {
    // Inputs.
    pub const N_PROP: u32 = 0;
    pub const DELTA_S1: u32 = 1;
    pub const DELTA_S2: u32 = 2;
    pub const DELTA_R1: u32 = 3;
    pub const DELTA_R2: u32 = 4;
    pub const CURRENT_NORTH: u32 = 5;
    pub const CURRENT_EAST: u32 = 6;
    pub const CURRENT_DOWN: u32 = 7;
    // Outputs.
    pub const X: u32 = 10;
    pub const Y: u32 = 11;
    pub const Z: u32 = 12;
    pub const PHI: u32 = 13;
    pub const THETA: u32 = 14;
    pub const PSI: u32 = 15;
    pub const U: u32 = 16;
    pub const V: u32 = 17;
    pub const W: u32 = 18;
    pub const U_R: u32 = 19;
    pub const V_R: u32 = 20;
    pub const W_R: u32 = 21;
    pub const P: u32 = 22;
    pub const Q: u32 = 23;
    pub const R: u32 = 24;
    pub const SPEED: u32 = 25;
    pub const ALPHA: u32 = 26;
    pub const BETA: u32 = 27;
    pub const CURRENT_SPEED: u32 = 28;
    pub const TRIM_N_PROP: u32 = 29;
    pub const TRIM_DELTA_S: u32 = 30;
    pub const TRIM_DELTA_R: u32 = 31;
    /// Free surface and seabed (MODEL.md 12).
    pub const IMMERSED_FRACTION: u32 = 32;
    pub const ALTITUDE: u32 = 33;
    /// Propeller shaft power and energy (MODEL.md 12).
    pub const SHAFT_POWER: u32 = 36;
    pub const SHAFT_ENERGY: u32 = 37;
    /// The quaternion states quat.w, quat.x, quat.y, quat.z (locals).
    pub const QUAT: u32 = 40;
    /// The 13 derivatives der(x) .. der(r), in state order.
    pub const DER: u32 = 50;
    /// The vehicle parameters: `FIELDS[i]` has vr `VEHICLE + i`.
    pub const VEHICLE: u32 = 100;
    /// Current model: U_c0, alpha_c, beta_c, zeta, mu_mean, sigma.
    pub const CURRENT: u32 = 200;
    /// Initial state: x0 y0 z0 phi0 theta0 psi0 u0 v0 w0 p0 q0 r0.
    pub const INITIAL: u32 = 220;
    pub const TRIM_SPEED: u32 = 240;
    pub const H: u32 = 241;
    pub const RTOL: u32 = 242;
    // Integer.
    pub const CURRENT_SEED: u32 = 0;
    pub const INTEGRATOR: u32 = 1;
    // Boolean.
    pub const START_AT_TRIM: u32 = 0;
    pub const START_FLOATING: u32 = 2;
    /// Output; a vr no Real output has, so ModelStructure stays unambiguous.
    pub const SURFACED: u32 = 35;
}

/// One continuous state: its value reference, whether it is an output (else a local), and the
/// name, value reference and unit of its derivative.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateVar {
    pub vr: u32,
    pub output: bool,
    pub der_name: &'static str,
    pub der_vr: u32,
    pub der_unit: &'static str,
}

const fn state(vr: u32, i: u32, der_name: &'static str, der_unit: &'static str) -> StateVar {
    StateVar {
        vr,
        // The quaternion is the only state that is not an output (users read phi, theta, psi).
        output: !(vr >= vr::QUAT && vr < vr::QUAT + 4),
        der_name,
        der_vr: vr::DER + i,
        der_unit,
    }
}

/// The 13 continuous states in ME order, the library's state layout
/// (`auv_fmu::sim::STATE_NAMES`: x y z, quaternion, nu_r): the one declaration the value
/// references, the derivatives and the adapters' state indices come from.
pub const STATES: [StateVar; 13] = [
    state(vr::X, 0, "der(x)", "m/s"),
    state(vr::Y, 1, "der(y)", "m/s"),
    state(vr::Z, 2, "der(z)", "m/s"),
    state(vr::QUAT, 3, "der(quat.w)", "1/s"),
    state(vr::QUAT + 1, 4, "der(quat.x)", "1/s"),
    state(vr::QUAT + 2, 5, "der(quat.y)", "1/s"),
    state(vr::QUAT + 3, 6, "der(quat.z)", "1/s"),
    state(vr::U_R, 7, "der(u_r)", "m/s^2"),
    state(vr::V_R, 8, "der(v_r)", "m/s^2"),
    state(vr::W_R, 9, "der(w_r)", "m/s^2"),
    state(vr::P, 10, "der(p)", "rad/s^2"),
    state(vr::Q, 11, "der(q)", "rad/s^2"),
    state(vr::R, 12, "der(r)", "rad/s^2"),
];

/// The value references of [`STATES`], in state order.
pub const STATE_VRS: [u32; 13] = {
    let mut out = [0; 13];
    let mut i = 0;
    while i < 13 {
        out[i] = STATES[i].vr;
        i += 1;
    }
    out
};

/// The index in the state vector of the state with value reference `v`, at compile time;
/// a value reference that is no state fails the build.
pub const fn state_slot(v: u32) -> usize {
    let mut i = 0;
    while i < STATES.len() {
        if STATES[i].vr == v {
            return i;
        }
        i += 1;
    }
    panic!("not a state's value reference")
}

/// The index in the state vector of the state with value reference `v`.
pub fn state_index(v: u32) -> Option<usize> {
    STATE_VRS.iter().position(|&s| s == v)
}

/// Initial-state parameters, in vr order from [`vr::INITIAL`].
pub const INITIAL_PARAMS: [(&str, &str, &str); 12] = [
    ("x0", "m", "Initial north position"),
    ("y0", "m", "Initial east position"),
    ("z0", "m", "Initial depth"),
    ("phi0", "rad", "Initial roll"),
    ("theta0", "rad", "Initial pitch"),
    ("psi0", "rad", "Initial heading (kept when start_at_trim)"),
    ("u0", "m/s", "Initial surge velocity relative to the water"),
    ("v0", "m/s", "Initial sway velocity relative to the water"),
    ("w0", "m/s", "Initial heave velocity relative to the water"),
    ("p0", "rad/s", "Initial roll rate"),
    ("q0", "rad/s", "Initial pitch rate"),
    ("r0", "rad/s", "Initial yaw rate"),
];

const SOURCE_MODEL: &str = "model note 1";

fn real(
    name: &'static str,
    vr: u32,
    c: Causality,
    unit: &'static str,
    start: Start,
    desc: impl Into<std::borrow::Cow<'static, str>>,
) -> Variable {
    Variable {
        source: SOURCE_MODEL,
        ..model_description::real_variable(name, vr, c, Variability::Continuous, unit, start, desc)
    }
}

fn with_min(mut v: Variable, lo: f64) -> Variable {
    if let Kind::Real { min, .. } = &mut v.kind {
        *min = Some(lo);
    }
    v
}

fn with_range(mut v: Variable, lo: f64, hi: f64) -> Variable {
    if let Kind::Real { min, max, .. } = &mut v.kind {
        *min = Some(lo);
        *max = Some(hi);
    }
    v
}

/// The integrator settings: documented on the page, not in the model notes.
fn sourced_step(v: Variable) -> Variable {
    sourced(v, "see Interfaces and step sizes")
}

fn sourced(mut v: Variable, source: &'static str) -> Variable {
    v.source = source;
    v
}

/// The user-facing text of a library parameter's documentation: its first sentence, with the
/// internal citations rewritten ([`pages::refs::readable`]); owned by the table (freed at unload).
fn vehicle_description(info: &ParamInfo) -> String {
    let mut text = pages::refs::readable(info.doc.trim());
    // The unit is the variable's own attribute and the table reference its source: drop
    // them from the text ("Vehicle mass, kg (paper Table 2)." -> "Vehicle mass").
    for cite in [" (paper Table 2)", " (paper Table 7)", " (model note 2)"] {
        text = text.replace(cite, "");
    }
    let spoken = info.unit.replace('.', " ");
    for unit in [format!(", {}", info.unit), format!(", {spoken}")] {
        if let Some(i) = text.find(&unit) {
            let end = i + unit.len();
            if text[end..].is_empty() || text[end..].starts_with(['.', ',', ' ', ';', '(']) {
                text.replace_range(i..end, "");
            }
        }
    }
    text.trim_end_matches('.').trim().to_string()
}

fn vehicle_parameter(i: usize, info: &'static ParamInfo, defaults: &VehicleParams) -> Variable {
    let default = defaults.get(info.name).expect("FIELDS names are fields");
    let v = real(
        info.name,
        vr::VEHICLE + i as u32,
        Causality::Parameter,
        info.unit,
        Start::Real(default),
        vehicle_description(info),
    );
    let mut v = sourced(v, info.source);
    // The sheet's bounds (the library validates the same). FMI 2.0 has only inclusive bounds:
    // > 0 is declared as min = the smallest positive normal number (no other exclusive bound
    // is in the sheet; one would fail here, at the first build of the table, in every test).
    if let Kind::Real { min, max, .. } = &mut v.kind {
        let r = info.range;
        let above = r.above.map(|a| {
            assert_eq!(a, 0.0, "{}: only above(0.0) maps to an FMI min", info.name);
            f64::MIN_POSITIVE
        });
        *min = r.min.or(above);
        *max = r.max;
    }
    v
}

/// The value references each unknown depends on, by group.
const QUAT: [u32; 4] = [vr::QUAT, vr::QUAT + 1, vr::QUAT + 2, vr::QUAT + 3];
const LIN: [u32; 3] = [vr::U_R, vr::V_R, vr::W_R];
const RATES: [u32; 3] = [vr::P, vr::Q, vr::R];
const CURRENT_IN: [u32; 3] = [vr::CURRENT_NORTH, vr::CURRENT_EAST, vr::CURRENT_DOWN];
const COMMANDS: [u32; 5] = [
    vr::N_PROP,
    vr::DELTA_S1,
    vr::DELTA_S2,
    vr::DELTA_R1,
    vr::DELTA_R2,
];

fn join(parts: &[&[u32]]) -> Vec<u32> {
    parts.concat()
}

/// A Real output read by `get`, depending on `depends_on`.
fn output<M>(variable: Variable, depends_on: Vec<u32>, get: Get<M, f64>) -> Decl<M> {
    Decl::unknown(variable, depends_on, Access::real(get))
}

/// The plant's outputs, read from the simulator of any model that runs one (AUVPlant, and
/// AUVMission which reports them under the same value references), with `trim` (AUVPlant's
/// trim outputs, which need the trim) in their place among them.
pub fn plant_outputs<M: ReadsPlant>(trim: Vec<Decl<M>>) -> Vec<Decl<M>> {
    use Causality::Output;
    let mut v = vec![
        output(
            real(
                "x",
                vr::X,
                Output,
                "m",
                Start::None,
                "North position (state)",
            ),
            join(&[&[vr::X]]),
            read_state::<M, { state_slot(vr::X) }>,
        ),
        output(
            real(
                "y",
                vr::Y,
                Output,
                "m",
                Start::None,
                "East position (state)",
            ),
            join(&[&[vr::Y]]),
            read_state::<M, { state_slot(vr::Y) }>,
        ),
        output(
            real(
                "z",
                vr::Z,
                Output,
                "m",
                Start::None,
                "Depth, positive down (state)",
            ),
            join(&[&[vr::Z]]),
            read_state::<M, { state_slot(vr::Z) }>,
        ),
        output(
            real(
                "phi",
                vr::PHI,
                Output,
                "rad",
                Start::None,
                "Roll angle (zyx Euler)",
            ),
            join(&[&QUAT]),
            |m: &mut M, _| Ok(m.simulator()?.attitude().euler[0]),
        ),
        output(
            real(
                "theta",
                vr::THETA,
                Output,
                "rad",
                Start::None,
                "Pitch angle (zyx Euler)",
            ),
            join(&[&QUAT]),
            |m: &mut M, _| Ok(m.simulator()?.attitude().euler[1]),
        ),
        output(
            real(
                "psi",
                vr::PSI,
                Output,
                "rad",
                Start::None,
                "Heading (zyx Euler), in (-pi, pi]",
            ),
            join(&[&QUAT]),
            |m: &mut M, _| Ok(m.simulator()?.attitude().euler[2]),
        ),
        output(
            real(
                "u",
                vr::U,
                Output,
                "m/s",
                Start::None,
                "Surge velocity over ground, body axes",
            ),
            join(&[&QUAT, &LIN, &CURRENT_IN]),
            |m: &mut M, _| Ok(m.simulator()?.attitude().velocity_ground[0]),
        ),
        output(
            real(
                "v",
                vr::V,
                Output,
                "m/s",
                Start::None,
                "Sway velocity over ground, body axes",
            ),
            join(&[&QUAT, &LIN, &CURRENT_IN]),
            |m: &mut M, _| Ok(m.simulator()?.attitude().velocity_ground[1]),
        ),
        output(
            real(
                "w",
                vr::W,
                Output,
                "m/s",
                Start::None,
                "Heave velocity over ground, body axes",
            ),
            join(&[&QUAT, &LIN, &CURRENT_IN]),
            |m: &mut M, _| Ok(m.simulator()?.attitude().velocity_ground[2]),
        ),
        output(
            real(
                "u_r",
                vr::U_R,
                Output,
                "m/s",
                Start::None,
                "Surge velocity relative to the water (state)",
            ),
            join(&[&[vr::U_R]]),
            read_state::<M, { state_slot(vr::U_R) }>,
        ),
        output(
            real(
                "v_r",
                vr::V_R,
                Output,
                "m/s",
                Start::None,
                "Sway velocity relative to the water (state)",
            ),
            join(&[&[vr::V_R]]),
            read_state::<M, { state_slot(vr::V_R) }>,
        ),
        output(
            real(
                "w_r",
                vr::W_R,
                Output,
                "m/s",
                Start::None,
                "Heave velocity relative to the water (state)",
            ),
            join(&[&[vr::W_R]]),
            read_state::<M, { state_slot(vr::W_R) }>,
        ),
        output(
            real(
                "p",
                vr::P,
                Output,
                "rad/s",
                Start::None,
                "Roll rate (state)",
            ),
            join(&[&[vr::P]]),
            read_state::<M, { state_slot(vr::P) }>,
        ),
        output(
            real(
                "q",
                vr::Q,
                Output,
                "rad/s",
                Start::None,
                "Pitch rate (state)",
            ),
            join(&[&[vr::Q]]),
            read_state::<M, { state_slot(vr::Q) }>,
        ),
        output(
            real("r", vr::R, Output, "rad/s", Start::None, "Yaw rate (state)"),
            join(&[&[vr::R]]),
            read_state::<M, { state_slot(vr::R) }>,
        ),
        output(
            real(
                "speed",
                vr::SPEED,
                Output,
                "m/s",
                Start::None,
                "Speed through water",
            ),
            join(&[&LIN]),
            |m: &mut M, _| Ok(m.simulator()?.outputs_ref().speed),
        ),
        output(
            real(
                "alpha",
                vr::ALPHA,
                Output,
                "rad",
                Start::None,
                "Angle of attack atan2(w_r, u_r)",
            ),
            join(&[&LIN]),
            |m: &mut M, _| Ok(m.simulator()?.outputs_ref().alpha),
        ),
        output(
            real(
                "beta",
                vr::BETA,
                Output,
                "rad",
                Start::None,
                "Side-slip angle asin(v_r / speed)",
            ),
            join(&[&LIN]),
            |m: &mut M, _| Ok(m.simulator()?.outputs_ref().beta),
        ),
        output(
            real(
                "current_speed",
                vr::CURRENT_SPEED,
                Output,
                "m/s",
                Start::None,
                "Magnitude of the total current",
            ),
            join(&[&CURRENT_IN]),
            |m: &mut M, _| Ok(m.simulator()?.outputs_ref().current_speed),
        ),
    ];
    v.extend(trim);
    v.extend([
        output(
            sourced(
                real(
                    "immersed_fraction",
                    vr::IMMERSED_FRACTION,
                    Output,
                    "",
                    Start::None,
                    "Submerged fraction of the hull volume V_sub / V_hull (1 when submerged or with free_surface = 0)",
                ),
                "model note 12",
            ),
            join(&[&[vr::Z], &QUAT]),
            |m: &mut M, _| Ok(m.simulator()?.immersion().volume_fraction),
        ),
        output(
            sourced(
                real(
                    "altitude",
                    vr::ALTITUDE,
                    Output,
                    "m",
                    Start::None,
                    "Height of the hull bottom above the seabed, water_depth - z - d/2; -1 without a seabed (water_depth = 0)",
                ),
                "model note 12",
            ),
            join(&[&[vr::Z]]),
            |m: &mut M, _| Ok(m.simulator()?.altitude()),
        ),
        output(
            sourced(
                real(
                    "shaft_power",
                    vr::SHAFT_POWER,
                    Output,
                    "kg.m^2/s^3",
                    Start::None,
                    "Propeller shaft power, W: 2 pi n Q (Q the shaft torque of the propeller model, scaled by its immersion)",
                ),
                "model note 12",
            ),
            join(&[&[vr::Z], &QUAT, &[vr::U_R, vr::N_PROP]]),
            |m: &mut M, _| Ok(m.simulator()?.shaft_power()),
        ),
        output(
            sourced(
                real(
                    "shaft_energy",
                    vr::SHAFT_ENERGY,
                    Output,
                    "kg.m^2/s^2",
                    Start::None,
                    "Shaft energy since the start, J: the integral of shaft_power (Co-Simulation; stays 0 in Model Exchange: integrate shaft_power in the master)",
                ),
                "model note 12",
            ),
            // Accumulated over the steps: no direct dependence on the present states or inputs.
            vec![],
            |m: &mut M, _| Ok(m.simulator()?.shaft_energy()),
        ),
        Decl::unknown(
            Variable {
                name: "surfaced",
                vr: vr::SURFACED,
                causality: Causality::Output,
                variability: Variability::Discrete,
                initial: Some(Initial::Calculated),
                kind: Kind::Boolean,
                start: Start::None,
                // Boolean, so discrete in FMI 2: in Model Exchange it is read at the points the
                // master asks (no event indicator locates its switching).
                description: "True while part of the hull is out of the water (immersed_fraction < 1; always false with free_surface = 0)"
                    .into(),
                source: "model note 12",
            },
            join(&[&[vr::Z], &QUAT]),
            Access::boolean(|m: &mut M, _| Ok(m.simulator()?.immersion().volume_fraction < 1.0)),
        ),
    ]);
    v
}

/// The vehicle and current-model parameters (blocks from [`vr::VEHICLE`] and
/// [`vr::CURRENT`]), as AUVPlant declares them and AUVMission takes them over.
pub fn vehicle_and_current_parameters<M: SetsPlant>() -> Vec<Decl<M>> {
    let access = || Access::real_settable(parameters::get_real::<M>, parameters::set_real::<M>);
    let mut v = vec![];
    let defaults = VehicleParams::default();
    for (i, info) in FIELDS.iter().enumerate() {
        v.push(Decl::new(vehicle_parameter(i, info, &defaults), access()));
    }
    let still = CurrentParams::default();
    for (i, info) in CURRENT_FIELDS.iter().enumerate() {
        let start = still.get(info.name).expect("FIELDS names are fields");
        // FMI 2.0's base units have integer exponents: a unit such as m/s^(3/2) is stated in
        // the description instead of declared.
        let (unit, desc) = match units::unit_of(info.unit) {
            Some(_) => (info.unit, info.doc.to_string()),
            None => ("", format!("{}, in {}", info.doc, info.unit)),
        };
        let mut p = sourced(
            real(
                info.name,
                vr::CURRENT + i as u32,
                Causality::Parameter,
                unit,
                Start::Real(start),
                desc,
            ),
            info.source,
        );
        if let Kind::Real { min, max, .. } = &mut p.kind {
            (*min, *max) = (info.range.min, info.range.max);
        }
        v.push(Decl::new(p, access()));
    }
    v
}

/// The integrator's parameters (h, rtol, integrator) and the current's seed, as AUVPlant
/// declares them and AUVMission takes them over.
pub fn integrator_parameters<M: SetsPlant>() -> Vec<Decl<M>> {
    let real_access =
        || Access::real_settable(parameters::get_real::<M>, parameters::set_real::<M>);
    let integer_access =
        || Access::integer_settable(parameters::get_integer::<M>, parameters::set_integer::<M>);
    vec![
        Decl::new(
            with_min(
                sourced_step(real("h", vr::H, Causality::Parameter, "s", Start::Real(0.01), "Internal step: RK4 step, or longest Dormand-Prince step; the current updates on this grid")),
                // Below a microsecond a step is round-off, and a doStep would need absurd step
                // counts.
                1e-6,
            ),
            real_access(),
        ),
        Decl::new(
            with_range(
                sourced_step(real(
                    "rtol",
                    vr::RTOL,
                    Causality::Parameter,
                    "",
                    Start::Real(1e-6),
                    "Relative tolerance of dopri5 (absolute tolerance rtol * 1e-3)",
                )),
                f64::MIN_POSITIVE,
                0.5,
            ),
            real_access(),
        ),
        Decl::new(
            Variable {
                name: "current.seed",
                vr: vr::CURRENT_SEED,
                causality: Causality::Parameter,
                variability: Variability::Fixed,
                initial: Some(Initial::Exact),
                kind: Kind::Integer {
                    min: Some(0),
                    max: None,
                },
                start: Start::Integer(0),
                description:
                    "Seed of the current's noise stream (same seed, same run, on every machine)"
                        .into(),
                source: "model note 7",
            },
            integer_access(),
        ),
        Decl::new(
            Variable {
                name: "integrator",
                vr: vr::INTEGRATOR,
                causality: Causality::Parameter,
                variability: Variability::Fixed,
                initial: Some(Initial::Exact),
                // An Integer with its codes in the description, not an FMI Enumeration: DNV's
                // libcosim does not expose Enumeration variables (the autopilot's choices are
                // Integers for the same reason, auv_autopilot_fmu::table).
                kind: Kind::Integer {
                    min: Some(1),
                    max: Some(2),
                },
                start: Start::Integer(1),
                description: "Co-Simulation integrator: 1 rk4 (classical Runge-Kutta, fixed step h), 2 dopri5 (Dormand-Prince 5(4), adaptive with rtol, steps <= h)".into(),
                source: "see Interfaces and step sizes",
            },
            integer_access(),
        ),
    ]
}

/// An input of AUVPlant, held by the adapter until the next evaluation or step.
fn input(
    name: &'static str,
    vr: u32,
    unit: &'static str,
    desc: &'static str,
    source: &'static str,
    (get, set): (Get<PlantModel, f64>, Set<PlantModel, f64>),
) -> Decl<PlantModel> {
    let v = real(name, vr, Causality::Input, unit, Start::Real(0.0), desc);
    Decl::new(sourced(v, source), Access::real_settable(get, set))
}

/// The value if the master may give it (finite, within the variable's bounds).
fn checked(var: Var, value: f64) -> Result<f64, ModelError> {
    check_real(var, value).map(|()| value)
}

/// A component of the external current input (north, east, down from `CURRENT_NORTH`).
fn current_input(var: Var) -> usize {
    (var.vr - vr::CURRENT_NORTH) as usize
}

type RealAccess = (Get<PlantModel, f64>, Set<PlantModel, f64>);

const CURRENT_ACCESS: RealAccess = (
    |m, var| Ok(m.current_input[current_input(var)]),
    |m, var, x| {
        m.current_input[current_input(var)] = checked(var, x)?;
        m.inputs_changed();
        Ok(())
    },
);

/// A setting of AUVPlant (read from, and written to, the settings; a set drops a stale build).
fn setting(variable: Variable, (get, set): RealAccess) -> Decl<PlantModel> {
    Decl::new(variable, Access::real_settable(get, set))
}

/// The initial value `var` of [`INITIAL_PARAMS`].
fn initial_index(var: Var) -> usize {
    (var.vr - vr::INITIAL) as usize
}

/// Every variable of AUVPlant, in the order of modelDescription.xml.
fn declarations() -> Vec<Decl<PlantModel>> {
    use Causality::{Local, Parameter};
    let mut v = vec![
        input(
            "n_prop",
            vr::N_PROP,
            "rpm",
            "Propeller speed command (clamped to rpm_limit)",
            "model note 6",
            (
                |m, _| Ok(m.controls.n_rpm),
                |m, var, x| {
                    m.controls.n_rpm = checked(var, x)?;
                    m.inputs_changed();
                    Ok(())
                },
            ),
        ),
        input(
            "delta_s1",
            vr::DELTA_S1,
            "rad",
            "Port stern plane (clamped to fin_limit)",
            "model note 6",
            (
                |m, _| Ok(m.controls.delta_s1),
                |m, var, x| {
                    m.controls.delta_s1 = checked(var, x)?;
                    m.inputs_changed();
                    Ok(())
                },
            ),
        ),
        input(
            "delta_s2",
            vr::DELTA_S2,
            "rad",
            "Starboard stern plane (clamped to fin_limit)",
            "model note 6",
            (
                |m, _| Ok(m.controls.delta_s2),
                |m, var, x| {
                    m.controls.delta_s2 = checked(var, x)?;
                    m.inputs_changed();
                    Ok(())
                },
            ),
        ),
        input(
            "delta_r1",
            vr::DELTA_R1,
            "rad",
            "Upper rudder (clamped to fin_limit)",
            "model note 6",
            (
                |m, _| Ok(m.controls.delta_r1),
                |m, var, x| {
                    m.controls.delta_r1 = checked(var, x)?;
                    m.inputs_changed();
                    Ok(())
                },
            ),
        ),
        input(
            "delta_r2",
            vr::DELTA_R2,
            "rad",
            "Lower rudder (clamped to fin_limit)",
            "model note 6",
            (
                |m, _| Ok(m.controls.delta_r2),
                |m, var, x| {
                    m.controls.delta_r2 = checked(var, x)?;
                    m.inputs_changed();
                    Ok(())
                },
            ),
        ),
        input(
            "current_north",
            vr::CURRENT_NORTH,
            "m/s",
            "Current north, added to the internal current model",
            "model note 7",
            CURRENT_ACCESS,
        ),
        input(
            "current_east",
            vr::CURRENT_EAST,
            "m/s",
            "Current east, added to the internal current model",
            "model note 7",
            CURRENT_ACCESS,
        ),
        input(
            "current_down",
            vr::CURRENT_DOWN,
            "m/s",
            "Current down, added to the internal current model",
            "model note 7",
            CURRENT_ACCESS,
        ),
    ];
    let trim = vec![
        output(
            sourced(
                real(
                    "trim.n_prop",
                    vr::TRIM_N_PROP,
                    Causality::Output,
                    "rpm",
                    Start::None,
                    "Level-flight propeller speed at trim_speed",
                ),
                "model note 8",
            ),
            vec![],
            |m: &mut PlantModel, _| m.trim_output(|t| t.n_rpm),
        ),
        output(
            sourced(
                real(
                    "trim.delta_s",
                    vr::TRIM_DELTA_S,
                    Causality::Output,
                    "rad",
                    Start::None,
                    "Level-flight stern angle (each plane) at trim_speed",
                ),
                "model note 8",
            ),
            vec![],
            |m: &mut PlantModel, _| m.trim_output(|t| t.delta_s),
        ),
        output(
            sourced(
                real(
                    "trim.delta_r",
                    vr::TRIM_DELTA_R,
                    Causality::Output,
                    "rad",
                    Start::None,
                    "Level-flight rudder angle (each rudder) at trim_speed",
                ),
                "model note 8",
            ),
            vec![],
            |m: &mut PlantModel, _| m.trim_output(|t| t.delta_r),
        ),
    ];
    v.extend(plant_outputs(trim));
    let quaternion: [Get<PlantModel, f64>; 4] = [
        read_state::<PlantModel, { state_slot(vr::QUAT) }>,
        read_state::<PlantModel, { state_slot(vr::QUAT + 1) }>,
        read_state::<PlantModel, { state_slot(vr::QUAT + 2) }>,
        read_state::<PlantModel, { state_slot(vr::QUAT + 3) }>,
    ];
    for (i, (name, get)) in ["quat.w", "quat.x", "quat.y", "quat.z"]
        .into_iter()
        .zip(quaternion)
        .enumerate()
    {
        v.push(Decl::new(
            real(
                name,
                vr::QUAT + i as u32,
                Local,
                "",
                Start::None,
                "Attitude quaternion component (state)",
            ),
            Access::real(get),
        ));
    }
    for (i, s) in STATES.iter().enumerate() {
        let mut d = real(
            s.der_name,
            s.der_vr,
            Local,
            s.der_unit,
            Start::None,
            "State derivative",
        );
        if let Kind::Real {
            derivative_of,
            display_unit,
            ..
        } = &mut d.kind
        {
            *derivative_of = Some(s.vr);
            *display_unit = None;
        }
        let depends_on = match i {
            0..3 => join(&[&QUAT, &LIN, &CURRENT_IN]),
            3..7 => join(&[&QUAT, &RATES]),
            // z: buoyancy, fin and propeller immersion near the surface, seabed contact
            // (MODEL.md 12).
            _ => join(&[&[vr::Z], &QUAT, &LIN, &RATES, &COMMANDS]),
        };
        // der_vr is DER + the state's index (`state`).
        let get: Get<PlantModel, f64> =
            |m, var| Ok(m.derivative_vector()?[(var.vr - vr::DER) as usize]);
        v.push(Decl::unknown(d, depends_on, Access::real(get)));
    }
    v.extend(vehicle_and_current_parameters());
    for (i, (name, unit, desc)) in INITIAL_PARAMS.into_iter().enumerate() {
        v.push(setting(
            real(
                name,
                vr::INITIAL + i as u32,
                Parameter,
                unit,
                Start::Real(0.0),
                desc,
            ),
            (
                |m, var| Ok(m.settings.initial[initial_index(var)]),
                |m, var, x| {
                    let i = initial_index(var);
                    m.settings.initial[i] = checked(var, x)?;
                    m.settings.start_at_depth_set |= !FLOATING_INITIALS.contains(&i);
                    m.settings_changed();
                    Ok(())
                },
            ),
        ));
    }
    v.push(setting(
        sourced(
            with_min(
                real(
                    "trim_speed",
                    vr::TRIM_SPEED,
                    Parameter,
                    "m/s",
                    Start::Real(4.0 * KNOT_MPS),
                    "Speed through water of the trim (4 kn); used for trim.* and by start_at_trim",
                ),
                f64::MIN_POSITIVE,
            ),
            "model note 8",
        ),
        (
            |m, _| Ok(m.settings.trim_speed),
            |m, var, x| {
                m.settings.trim_speed = checked(var, x)?;
                m.settings_changed();
                Ok(())
            },
        ),
    ));
    v.extend(integrator_parameters());
    v.push(Decl::new(
        Variable {
            name: "start_at_trim",
            vr: vr::START_AT_TRIM,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            kind: Kind::Boolean,
            start: Start::Boolean(true),
            description: "Start at the level-flight trim of trim_speed (attitude and velocities; position and psi from x0, y0, z0, psi0); used when start_floating is false".into(),
            source: "model note 8",
        },
        Access::boolean_settable(
            |m, _| Ok(m.settings.start_at_trim),
            |m, _, b| {
                m.settings.start_at_trim = b;
                m.settings.start_at_depth_set = true;
                m.settings_changed();
                Ok(())
            },
        ),
    ));
    v.push(Decl::new(
        Variable {
            name: "start_floating",
            vr: vr::START_FLOATING,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            kind: Kind::Boolean,
            start: Start::Boolean(true),
            description: START_FLOATING_DOC.into(),
            source: "model note 12",
        },
        Access::boolean_settable(
            |m, _| Ok(m.settings.floating()),
            |m, _, b| {
                m.settings.start_floating = Some(b);
                m.settings_changed();
                Ok(())
            },
        ),
    ));
    v
}

/// What `start_floating` does, and when it switches itself off.
pub const START_FLOATING_DOC: &str = "Start at rest floating at the free surface (the float \
    equilibrium: depth and pitch where B V_sub/V_hull = W and the submerged centroid lies under \
    the CG) at x0, y0, psi0. Unless set itself, it is switched off by setting start_at_trim or \
    any of z0, phi0, theta0, u0, v0, w0, p0, q0, r0 (a start at depth, as before)";

/// The table of `AUVPlant` and the dispatch of its variables (built once).
pub fn plant_declared() -> &'static Declared<PlantModel> {
    static DECLARED: fmi2::TableCell<Declared<PlantModel>> = fmi2::TableCell::new();
    DECLARED.get_or_init(|| {
        Declared::new(
            declarations(),
            Header {
                name: "AUVPlant",
                description: "6-DOF REMUS-class AUV (Makam et al. after Prestero 2001) with ocean current; velocities relative to water, quaternion attitude",
                provenance: model_description::provenance!(),
                capabilities: Capabilities::FULL,
                // 10 s: long enough to show what the uncontrolled vehicle does from the trim
                // with its inputs at their start values (it departs: model note 8; the page
                // says so), short enough to stay meaningful open loop.
                default_experiment: DefaultExperiment {
                    start_time: 0.0,
                    stop_time: 10.0,
                    tolerance: 1e-6,
                    step_size: 0.01,
                },
                enumerations: vec![],
            },
        )
    })
}

/// The table of `AUVPlant`.
pub fn plant_table() -> &'static ModelTable {
    &plant_declared().table
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table's states are the library's state vector, element by element, and each
    /// derivative is named after its state.
    #[test]
    fn the_states_are_the_library_state_layout() {
        let t = plant_table();
        for (s, name) in STATES.iter().zip(auv_fmu::sim::STATE_NAMES) {
            let (_, var) = t.real(s.vr).expect("state declared");
            assert_eq!(var.name, name);
            assert_eq!(s.output, var.causality == Causality::Output, "{name}");
            assert_eq!(s.der_name, format!("der({name})"));
            let (_, der) = t.real(s.der_vr).expect("derivative declared");
            assert!(
                matches!(der.kind, Kind::Real { derivative_of: Some(of), .. } if of == s.vr),
                "{}",
                s.der_name
            );
        }
    }
}
