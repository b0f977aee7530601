//! Time stepping: the plant, the current and an integrator advanced over any interval.
//!
//! Internal steps lie on a fixed grid t0 + k h, whatever intervals the caller asks for: an
//! interval that ends between grid points ends with a partial step, and the next interval
//! starts with the rest of that grid step. The current's speed changes only on the grid
//! (MODEL.md 7: held over each step), so the noise sequence, and with it the trajectory, does
//! not depend on how a master chops time into communication steps.

use std::cell::OnceCell;

use nalgebra::{Matrix3, Vector3, Vector4, Vector6};
use serde::{Deserialize, Serialize};

use crate::current::OceanCurrent;
use crate::dynamics::{Controls, HeldCommands, Plant, State, NU_START_QUAT};
use crate::error::ModelError;
use crate::integrate::{rk4_step, Dopri5, IntegrationError};
use crate::kinematics::{
    euler_and_rotation_from_quaternion, quaternion_from_euler, rotation_from_quaternion,
};

/// Integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// Classical RK4 with the fixed internal step h.
    Rk4,
    /// Dormand-Prince 5(4) with step control, steps no longer than h.
    Dopri5,
}

/// Integrator settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepConfig {
    pub method: Method,
    /// Internal step, s (RK4: the step; Dopri5: the longest step and the current's update).
    pub h: f64,
    /// Relative tolerance of Dopri5.
    pub rtol: f64,
    /// Absolute tolerance of Dopri5 (m, rad, m/s, rad/s alike).
    pub atol: f64,
}

impl Default for StepConfig {
    fn default() -> Self {
        StepConfig {
            method: Method::Rk4,
            h: 0.01,
            rtol: 1e-6,
            atol: 1e-9,
        }
    }
}

impl StepConfig {
    pub fn validate(&self) -> Result<(), ModelError> {
        if !(self.h.is_finite() && self.h > 0.0) {
            return Err(ModelError::invalid(
                "h",
                format!("must be finite and > 0 s, got {}", self.h),
            ));
        }
        if !(self.rtol.is_finite() && self.rtol > 0.0 && self.rtol < 1.0) {
            return Err(ModelError::invalid(
                "rtol",
                format!("must be in (0, 1), got {}", self.rtol),
            ));
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return Err(ModelError::invalid(
                "atol",
                format!("must be finite and > 0, got {}", self.atol),
            ));
        }
        Ok(())
    }
}

/// Most grid steps in one [`Simulator::advance`]: about 2.5 s of CPU with RK4.
pub const MAX_GRID_STEPS_PER_ADVANCE: f64 = 1e7;

/// Beyond these the model means nothing (a REMUS does 2.5 m/s): a state past them is a
/// numerical blow-up, reported instead of integrated on.
const MAX_SPEED_MPS: f64 = 100.0;
const MAX_RATE_RADPS: f64 = 100.0;

/// Names of the 13 simulation states, for messages.
pub const STATE_NAMES: [&str; 13] = [
    "x", "y", "z", "quat.w", "quat.x", "quat.y", "quat.z", "u_r", "v_r", "w_r", "p", "q", "r",
];

/// The initial condition in the terms a user thinks in: position (m), Euler angles (rad),
/// velocity relative to water (m/s) and body rates (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct InitialCondition {
    pub position: [f64; 3],
    pub euler: [f64; 3],
    pub nu_r: [f64; 6],
}

impl InitialCondition {
    pub fn to_state(&self) -> State {
        let q = quaternion_from_euler(self.euler[0], self.euler[1], self.euler[2]);
        let mut s = State::zeros();
        s.fixed_rows_mut::<3>(0).copy_from_slice(&self.position);
        s.fixed_rows_mut::<4>(3).copy_from(&q);
        s.fixed_rows_mut::<6>(NU_START_QUAT)
            .copy_from_slice(&self.nu_r);
        s
    }
}

/// Plant + current + integrator + held inputs: advances the vehicle through time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Simulator {
    plant: Plant,
    current: OceanCurrent,
    config: StepConfig,
    dopri: Dopri5,
    state: State,
    t0: f64,
    t: f64,
    /// Grid steps completed: the current was last updated at t0 + grid_index h.
    grid_index: u64,
    controls: Controls,
    /// Current added from outside (an ocean-model FMU), NED, m/s.
    current_input_ned: Vector3<f64>,
    /// Shaft energy since the start, J: the integral of [`Simulator::shaft_power`], by the
    /// trapezoidal rule over each internal step (exact for the paper's propeller, whose power
    /// depends on n only; second order in h for the open-water curves, MODEL.md 12).
    shaft_energy: f64,
    /// [`Simulator::outputs`] at the present state and current, worked out on the first read
    /// after a change: a master reads a dozen outputs after each step, and each of them
    /// needed the Euler angles or the rotation.
    #[serde(skip)]
    outputs_memo: OutputsMemo,
    /// The controls clamped and held ([`Plant::hold`]), worked out on the first step after
    /// they are set: a master sets them once per control sample (AUVMission: every fifth
    /// step), and the clamp and the fin and propeller sums cost ~100 instructions a step.
    #[serde(skip)]
    held_memo: HeldMemo,
}

/// A cache of the held commands, not part of the simulator's value (as [`OutputsMemo`]).
#[derive(Debug, Clone, Default)]
struct HeldMemo(OnceCell<Held>);

/// The controls as the steps use them.
#[derive(Debug, Clone, Copy)]
struct Held {
    commands: HeldCommands,
    /// The shaft power with the propeller submerged, W, if it depends on n only (the
    /// paper's propeller; None for the open-water curves, MODEL.md 12).
    submerged_power: Option<f64>,
}

impl PartialEq for HeldMemo {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// A cache of the outputs, not part of the simulator's value: two simulators are equal, and
/// serialise the same, whether or not one of them has read its outputs. The attitude apart:
/// a master that reads the states and angles needs neither the flow angles nor the speeds
/// (two atan2, an asin and three hypot).
#[derive(Debug, Clone, Default)]
struct OutputsMemo {
    attitude: OnceCell<Attitude>,
    all: OnceCell<Outputs>,
}

impl PartialEq for OutputsMemo {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// [`Simulator::held`] on the fields it needs.
fn held_of<'a>(memo: &'a HeldMemo, controls: &Controls, plant: &Plant) -> &'a Held {
    memo.0.get_or_init(|| {
        let (c, _) = controls.clamped(plant.params());
        Held {
            commands: plant.hold(&c),
            // u_r is not used by the paper's propeller.
            submerged_power: (plant.params().prop_model == 0.0)
                .then(|| plant.shaft_power(c.n_rpm, 0.0, 1.0)),
        }
    })
}

/// What [`Simulator::advance`] changes, to undo an advance that failed
/// ([`Simulator::checkpoint`], [`Simulator::restore`]) without copying the plant.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    state: State,
    t: f64,
    grid_index: u64,
    current_speed: f64,
    /// The whole current model only when it draws noise (sigma > 0): its random stream moves.
    current: Option<OceanCurrent>,
    dopri: Dopri5,
    shaft_energy: f64,
}

impl Simulator {
    pub fn new(
        plant: Plant,
        current: OceanCurrent,
        config: StepConfig,
        initial: State,
        t0: f64,
    ) -> Result<Simulator, ModelError> {
        config.validate()?;
        check_state(&initial)?;
        Ok(Simulator {
            plant,
            current,
            dopri: Dopri5::new(config.rtol, config.atol),
            config,
            state: initial,
            t0,
            t: t0,
            grid_index: 0,
            controls: Controls::default(),
            current_input_ned: Vector3::zeros(),
            shaft_energy: 0.0,
            outputs_memo: OutputsMemo::default(),
            held_memo: HeldMemo::default(),
        })
    }

    /// The part of the simulator an [`Simulator::advance`] changes. Inline: built in the
    /// caller's frame, not returned through a copy (an FMU takes one before every step).
    #[inline]
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            state: self.state,
            t: self.t,
            grid_index: self.grid_index,
            current_speed: self.current.speed(),
            current: (self.current.params().sigma > 0.0).then(|| self.current.clone()),
            dopri: self.dopri,
            shaft_energy: self.shaft_energy,
        }
    }

    /// Back to a [`Checkpoint`] of this simulator (the inputs stay as they are now).
    pub fn restore(&mut self, c: Checkpoint) {
        self.state = c.state;
        self.t = c.t;
        self.grid_index = c.grid_index;
        match c.current {
            Some(current) => self.current = current,
            None => self.current.set_speed(c.current_speed),
        }
        self.dopri = c.dopri;
        self.shaft_energy = c.shaft_energy;
        self.changed();
    }

    /// The state or the current changed: the outputs are to be worked out again.
    fn changed(&mut self) {
        self.outputs_memo = OutputsMemo::default();
    }

    /// Checks a simulator that came from outside (a deserialised FMU state): every number
    /// finite, settings valid, the grid consistent with the time. The error names the field.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.config.validate()?;
        self.current.params().validate()?;
        check_state(&self.state)?;
        let finite = [
            ("t0", self.t0),
            ("t", self.t),
            ("current speed", self.current.speed()),
            ("dopri5 last step", self.dopri.last_step),
            ("n_prop", self.controls.n_rpm),
            ("delta_s1", self.controls.delta_s1),
            ("delta_s2", self.controls.delta_s2),
            ("delta_r1", self.controls.delta_r1),
            ("delta_r2", self.controls.delta_r2),
            ("current_north", self.current_input_ned[0]),
            ("current_east", self.current_input_ned[1]),
            ("current_down", self.current_input_ned[2]),
            ("shaft_energy", self.shaft_energy),
        ];
        for (name, value) in finite {
            if !value.is_finite() {
                return Err(ModelError::input(name, format!("is {value}")));
            }
        }
        if self.dopri.rtol != self.config.rtol
            || self.dopri.atol != self.config.atol
            || self.dopri.last_step < 0.0
        {
            return Err(ModelError::input(
                "dopri5",
                "tolerances differ from the step settings",
            ));
        }
        // The time must lie in the grid step the index says (or end it).
        let grid = self.t0 + self.grid_index as f64 * self.config.h;
        if self.t < grid - 1e-9 * self.config.h || self.t > grid + self.config.h * (1.0 + 1e-9) {
            return Err(ModelError::input(
                "t",
                format!("{} s is off the grid step {}", self.t, self.grid_index),
            ));
        }
        Ok(())
    }

    pub fn plant(&self) -> &Plant {
        &self.plant
    }
    pub fn state(&self) -> &State {
        &self.state
    }
    pub fn time(&self) -> f64 {
        self.t
    }
    pub fn controls(&self) -> &Controls {
        &self.controls
    }
    pub fn current(&self) -> &OceanCurrent {
        &self.current
    }
    pub fn config(&self) -> &StepConfig {
        &self.config
    }

    /// Holds these commands from now on (clamped inside the dynamics).
    pub fn set_controls(&mut self, controls: Controls) {
        self.controls = controls;
        self.held_memo = HeldMemo::default();
    }

    /// The controls clamped to their limits and held, from the memo.
    fn held(&self) -> &Held {
        held_of(&self.held_memo, &self.controls, &self.plant)
    }

    /// Sets the externally supplied NED current, m/s (added to the model's own current).
    pub fn set_current_input(&mut self, ned: Vector3<f64>) {
        // The FMUs pass their inputs before every read: the same value keeps the outputs.
        if ned != self.current_input_ned {
            self.current_input_ned = ned;
            self.changed();
        }
    }

    /// Sets the model current's speed U_c, m/s (Model Exchange follows the deterministic
    /// mean U_c(t) instead of the sampled process).
    pub fn set_model_current_speed(&mut self, speed: f64) {
        self.current.set_speed(speed);
        self.changed();
    }

    /// Replaces the state (Model Exchange sets it from outside).
    pub fn set_state(&mut self, state: State) {
        self.state = state;
        self.changed();
    }

    /// Shaft power now, W (2 pi n Q, [`Plant::shaft_power`]), with the held command clamped to
    /// its limit and the propeller's immersion (MODEL.md 12).
    pub fn shaft_power(&self) -> f64 {
        self.shaft_power_at(&self.state)
    }

    /// Shaft energy since the start, J (the integral of the shaft power).
    pub fn shaft_energy(&self) -> f64 {
        self.shaft_energy
    }

    fn shaft_power_at(&self, state: &State) -> f64 {
        self.shaft_power_within_limits(state, self.held().commands.controls())
    }

    /// [`Simulator::shaft_power_at`] with the held commands already clamped. Always inline:
    /// it runs in every internal step, and the compiler's own choice flips with unrelated
    /// edits to this module (out of line: ~25 instructions more per deep-water step).
    #[inline(always)]
    fn shaft_power_within_limits(&self, state: &State, c: &Controls) -> f64 {
        let prop = if self.plant.clear_of_surface(state[2]) {
            1.0
        } else {
            let q = Vector4::new(state[3], state[4], state[5], state[6]);
            let down = crate::dynamics::down_in_body(&rotation_from_quaternion(&q));
            self.plant.propeller_immersion(state[2], &down)
        };
        self.plant.shaft_power(c.n_rpm, state[NU_START_QUAT], prop)
    }

    /// Immersion of hull, fins and propeller at the state (MODEL.md 12).
    pub fn immersion(&self) -> crate::hull::Immersion {
        let (depth, down) = self.depth_and_down();
        self.plant.immersion(depth, &down)
    }

    /// Whether the hull touches the seabed at the state (MODEL.md 12).
    pub fn touches_seabed(&self) -> bool {
        // The rotation only where the seabed is within reach: FMUs ask after every step.
        if self.plant.clear_of_seabed(self.state[2]) {
            return false;
        }
        let (depth, down) = self.depth_and_down();
        self.plant.touches_seabed(depth, &down)
    }

    /// Height of the hull bottom above the seabed, m; -1 without a seabed (MODEL.md 12).
    pub fn altitude(&self) -> f64 {
        self.plant.altitude(self.state[2])
    }

    fn depth_and_down(&self) -> (f64, Vector3<f64>) {
        let s = &self.state;
        let q = nalgebra::Vector4::new(s[3], s[4], s[5], s[6]);
        let rot = crate::kinematics::rotation_from_quaternion(&q);
        (s[2], crate::dynamics::down_in_body(&rot))
    }

    /// Total current acting now, NED, m/s.
    pub fn current_ned(&self) -> Vector3<f64> {
        self.current.velocity_ned() + self.current_input_ned
    }

    /// State derivative at the present state and inputs.
    pub fn derivative(&self) -> State {
        self.plant
            .derivative(&self.state, &self.controls, &self.current_ned())
    }

    /// Advances by `dt` seconds (>= 0). On an error the state stays at the last good step.
    pub fn advance(&mut self, dt: f64) -> Result<(), ModelError> {
        // Finite and >= 0 as two comparisons (NaN fails both): `is_finite` compiles to a
        // dozen integer instructions on the bits.
        if !(0.0..=f64::MAX).contains(&dt) {
            return Err(ModelError::input(
                "dt",
                format!("must be finite and >= 0 s, got {dt}"),
            ));
        }
        // Divided only near the limit, not in every step for a check that almost never fails
        // (a divide's latency, where a product is one cycle). Below half the limit times h,
        // dt / h rounds to less than the limit, so the answer is the division's every time
        // (h is finite and >= 1 us, validated).
        if dt > 0.5 * MAX_GRID_STEPS_PER_ADVANCE * self.config.h {
            too_many_steps(dt, self.config.h)?;
        }
        self.changed();
        let h = self.config.h;
        let t_end = self.t + dt;
        // Grid points closer than this to the end count as the end: masters add step sizes
        // and land a few ulps off the grid.
        let snap = 1e-9 * h;
        while self.t < t_end {
            let next_grid = self.t0 + (self.grid_index + 1) as f64 * h;
            if next_grid <= t_end + snap {
                self.integrate(next_grid - self.t)?;
                self.t = next_grid;
                self.grid_index += 1;
                self.current.advance(h);
            } else {
                self.integrate(t_end - self.t)?;
                self.t = t_end;
            }
            if (t_end - self.t).abs() <= snap {
                break;
            }
        }
        Ok(())
    }

    fn integrate(&mut self, dt: f64) -> Result<(), ModelError> {
        if dt <= 0.0 {
            return Ok(());
        }
        let current = self.current_ned();
        // Borrowed, not copied, field by field: the dopri5 arm borrows its own field mutably.
        let Held {
            commands: held,
            submerged_power,
        } = held_of(&self.held_memo, &self.controls, &self.plant);
        let controls = *held.controls();
        let submerged_power = *submerged_power;
        let plant = &self.plant;
        let f = |x: &State| plant.derivative_held(x, held, &current);
        let next = match self.config.method {
            Method::Rk4 => rk4_step(f, &self.state, dt),
            Method::Dopri5 => self
                .dopri
                .integrate(f, &self.state, dt)
                .map_err(|e| match e {
                    IntegrationError::StepTooSmall { t, h } => ModelError::BlowUp(format!(
                        "dopri5 step {h:.3e} s too small at t = {:.6} s: the solution diverges",
                        self.t + t
                    )),
                    IntegrationError::NonFinite { t } => ModelError::BlowUp(format!(
                        "non-finite derivative at t = {:.6} s",
                        self.t + t
                    )),
                    IntegrationError::TooManySteps { t } => ModelError::BlowUp(format!(
                        "dopri5 needed more than {} steps at t = {:.6} s: the solution diverges or is stiff",
                        crate::integrate::MAX_STEPS,
                        self.t + t
                    )),
                })?,
        };
        check_state(&next).map_err(|e| match e {
            ModelError::BlowUp(m) => ModelError::BlowUp(format!("{m} at t = {:.6} s", self.t + dt)),
            other => other,
        })?;
        // The paper's propeller submerged: the power depends on n only, worked out with the
        // held commands, and its product with dt is the exact integral.
        let constant_power = submerged_power
            .filter(|_| plant.clear_of_surface(self.state[2]) && plant.clear_of_surface(next[2]));
        self.shaft_energy += if let Some(power) = constant_power {
            power * dt
        } else {
            0.5 * (self.shaft_power_within_limits(&self.state, &controls)
                + self.shaft_power_within_limits(&next, &controls))
                * dt
        };
        self.state = next;
        Ok(())
    }

    /// The outputs a user reads (see [`Outputs`]).
    pub fn outputs(&self) -> Outputs {
        *self.outputs_ref()
    }

    /// [`Simulator::outputs`] without the copy: an FMU reads one number of them per value
    /// reference, and copying all 20 for each cost more than the read.
    pub fn outputs_ref(&self) -> &Outputs {
        self.outputs_memo.all.get_or_init(|| {
            Outputs::with_attitude(
                *self.attitude(),
                &self.state,
                &self.current_ned(),
                self.current.speed(),
            )
        })
    }

    /// What the autopilot and guidance read of [`Simulator::outputs`] ([`Measurement`]),
    /// without the flow angles and speeds they do not read (an atan2, an asin, two hypot).
    pub fn measurement(&self) -> Measurement {
        Measurement::of(self.attitude(), &self.state)
    }

    /// Velocity over ground in NED, m/s: the attitude's rotation of the body-axes velocity
    /// over ground (not R(euler) again: three sin-cos).
    pub fn ground_velocity_ned(&self) -> Vector3<f64> {
        let a = self.attitude();
        a.rotation * a.velocity_ground
    }

    /// The Euler angles and the velocity over ground of [`Simulator::outputs`], alone.
    pub fn attitude(&self) -> &Attitude {
        self.outputs_memo
            .attitude
            .get_or_init(|| Attitude::of(&self.state, &self.current_ned()))
    }
}

/// [`Simulator::advance`]'s refusal of an interval of more than
/// [`MAX_GRID_STEPS_PER_ADVANCE`] internal steps of `h` s.
#[cold]
#[inline(never)]
fn too_many_steps(dt: f64, h: f64) -> Result<(), ModelError> {
    let steps = dt / h;
    if steps > MAX_GRID_STEPS_PER_ADVANCE {
        return Err(ModelError::input(
            "dt",
            format!(
                "{dt} s is {steps:.3e} internal steps of h = {h} s, more than \
                 {MAX_GRID_STEPS_PER_ADVANCE:e} per call (a longer call would hang the caller): \
                 use shorter intervals or a larger h"
            ),
        ));
    }
    Ok(())
}

/// Rejects states that are not finite or beyond any physical meaning, naming the state.
/// Out of line: inlined into the simulator's step, it cost more there than the call.
#[inline(never)]
pub fn check_state(state: &State) -> Result<(), ModelError> {
    // Every step passes here: the good case in one pass without a branch per component
    // (the loops below then name the component that failed, or find none). The velocities'
    // range test fails for NaN and infinity as well; position and quaternion are finite if
    // their sum is (a sum of huge finite values that overflows only takes the slow path).
    // Written out over a plain array: nalgebra's generic sum and the fold cost ~60
    // instructions a step, these ~25 (the order of the sum does not matter: it only tells
    // whether a component is not finite, or sends a huge state to the naming loops below).
    let s: &[f64; 13] = state.as_ref();
    let finite = (((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + s[6])).is_finite();
    let speed_ok = (s[7].abs() <= MAX_SPEED_MPS)
        & (s[8].abs() <= MAX_SPEED_MPS)
        & (s[9].abs() <= MAX_SPEED_MPS);
    let rate_ok = (s[10].abs() <= MAX_RATE_RADPS)
        & (s[11].abs() <= MAX_RATE_RADPS)
        & (s[12].abs() <= MAX_RATE_RADPS);
    if finite & speed_ok & rate_ok {
        return Ok(());
    }
    name_bad_component(state)
}

// The indices above are the state's layout: position 0..3, quaternion 3..7, nu_r 7..13.
const _: () = assert!(NU_START_QUAT == 7);

/// [`check_state`]'s error: the first component not finite or out of range (Ok if none is,
/// for a huge finite state whose sum overflowed).
#[cold]
#[inline(never)]
fn name_bad_component(state: &State) -> Result<(), ModelError> {
    for (i, v) in state.iter().enumerate() {
        if !v.is_finite() {
            return Err(ModelError::BlowUp(format!(
                "state {} is {v}",
                STATE_NAMES[i]
            )));
        }
    }
    for i in 0..3 {
        let v = state[NU_START_QUAT + i];
        if v.abs() > MAX_SPEED_MPS {
            return Err(ModelError::BlowUp(format!(
                "state {} = {v:.3e} m/s exceeds {MAX_SPEED_MPS} m/s",
                STATE_NAMES[NU_START_QUAT + i]
            )));
        }
        let w = state[NU_START_QUAT + 3 + i];
        if w.abs() > MAX_RATE_RADPS {
            return Err(ModelError::BlowUp(format!(
                "state {} = {w:.3e} rad/s exceeds {MAX_RATE_RADPS} rad/s",
                STATE_NAMES[NU_START_QUAT + 3 + i]
            )));
        }
    }
    Ok(())
}

/// What a user of the plant reads at an instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// Position north, east, down, m.
    pub position: Vector3<f64>,
    /// Roll, pitch, yaw, rad.
    pub euler: Vector3<f64>,
    /// Velocity over ground in body axes, m/s (nu = nu_r + R^T V_c, MODEL.md 1).
    pub velocity_ground: Vector3<f64>,
    /// Velocity through water in body axes, m/s, and body rates, rad/s.
    pub nu_r: Vector6<f64>,
    /// Speed through water, m/s.
    pub speed: f64,
    /// Angle of attack atan2(w_r, u_r), rad.
    pub alpha: f64,
    /// Side-slip angle asin(v_r / U), rad (0 at rest).
    pub beta: f64,
    /// Magnitude of the total current, m/s.
    pub current_speed: f64,
    /// The model's own current speed U_c, m/s.
    pub model_current_speed: f64,
}

/// The part of [`Outputs`] that needs the attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// Roll, pitch, yaw, rad.
    pub euler: Vector3<f64>,
    /// Velocity over ground in body axes, m/s (nu = nu_r + R^T V_c, MODEL.md 1).
    pub velocity_ground: Vector3<f64>,
    /// The rotation body -> NED R of the normalised quaternion (the Euler angles' own to
    /// rounding).
    pub rotation: Matrix3<f64>,
}

impl Attitude {
    pub fn of(state: &State, current_ned: &Vector3<f64>) -> Attitude {
        let quat = Vector4::new(state[3], state[4], state[5], state[6]);
        let ((phi, theta, psi), rot) = euler_and_rotation_from_quaternion(&quat);
        let v_r = Vector3::new(
            state[NU_START_QUAT],
            state[NU_START_QUAT + 1],
            state[NU_START_QUAT + 2],
        );
        Attitude {
            euler: Vector3::new(phi, theta, psi),
            velocity_ground: v_r + rot.transpose() * current_ned,
            rotation: rot,
        }
    }
}

/// The outputs the autopilot reads at a control instant (the same values as [`Outputs`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Position north, east, down, m.
    pub position: Vector3<f64>,
    /// Roll, pitch, yaw, rad.
    pub euler: Vector3<f64>,
    /// Velocity through water in body axes, m/s, and body rates, rad/s.
    pub nu_r: Vector6<f64>,
    /// Speed through water, m/s.
    pub speed: f64,
}

impl Measurement {
    fn of(attitude: &Attitude, state: &State) -> Measurement {
        let nu_r: Vector6<f64> = state.fixed_rows::<6>(NU_START_QUAT).into_owned();
        Measurement {
            position: Vector3::new(state[0], state[1], state[2]),
            euler: attitude.euler,
            speed: norm3(&nu_r.fixed_rows::<3>(0).into_owned()),
            nu_r,
        }
    }
}

impl From<&Outputs> for Measurement {
    fn from(y: &Outputs) -> Measurement {
        Measurement {
            position: y.position,
            euler: y.euler,
            nu_r: y.nu_r,
            speed: y.speed,
        }
    }
}

impl Outputs {
    pub fn of(state: &State, current_ned: &Vector3<f64>, model_current_speed: f64) -> Outputs {
        let attitude = Attitude::of(state, current_ned);
        Outputs::with_attitude(attitude, state, current_ned, model_current_speed)
    }

    /// [`Outputs::of`] with its [`Attitude`] already worked out.
    fn with_attitude(
        attitude: Attitude,
        state: &State,
        current_ned: &Vector3<f64>,
        model_current_speed: f64,
    ) -> Outputs {
        let nu_r: Vector6<f64> = state.fixed_rows::<6>(NU_START_QUAT).into_owned();
        let v_r = nu_r.fixed_rows::<3>(0).into_owned();
        // Scaled norms: no overflow for components beyond 1e154 (a current input of 1e200 m/s
        // has a speed of 1e200, not inf).
        let speed = norm3(&v_r);
        let beta = if speed > 0.0 {
            (v_r[1] / speed).clamp(-1.0, 1.0).asin()
        } else {
            0.0
        };
        Outputs {
            position: Vector3::new(state[0], state[1], state[2]),
            euler: attitude.euler,
            velocity_ground: attitude.velocity_ground,
            nu_r,
            speed,
            alpha: v_r[2].atan2(v_r[0]),
            beta,
            current_speed: norm3(current_ned),
            model_current_speed,
        }
    }
}

/// |v| through hypot: finite for every finite v (a plain sqrt of the sum of squares
/// overflows once a component passes 1e154).
fn norm3(v: &Vector3<f64>) -> f64 {
    v[0].hypot(v[1]).hypot(v[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at_rest() -> State {
        InitialCondition::default().to_state()
    }

    #[test]
    fn the_step_count_is_divided_out_only_where_it_can_pass_the_limit() {
        for h in [1e-6, 1e-3, 0.01, 0.3, 1.0, 7.0, 1e6] {
            // The largest interval advance lets through without dividing is within the limit
            // by the division too: skipping it lets through nothing the division refuses.
            let skipped = 0.5 * MAX_GRID_STEPS_PER_ADVANCE * h;
            assert!(skipped / h <= MAX_GRID_STEPS_PER_ADVANCE, "h = {h}");
            assert!(too_many_steps(0.75 * MAX_GRID_STEPS_PER_ADVANCE * h, h).is_ok());
            let err = too_many_steps(2.0 * MAX_GRID_STEPS_PER_ADVANCE * h, h).unwrap_err();
            assert!(err.to_string().contains("2.000e7 internal steps"), "{err}");
        }
    }

    #[test]
    fn check_state_passes_huge_finite_positions_whose_sum_overflows() {
        let mut s = at_rest();
        s[0] = f64::MAX;
        s[1] = f64::MAX;
        assert!(check_state(&s).is_ok());
    }

    #[test]
    fn check_state_names_the_first_bad_component() {
        let message = |i: usize, v: f64| {
            let mut s = at_rest();
            s[i] = v;
            match check_state(&s) {
                Err(ModelError::BlowUp(m)) => m,
                other => panic!("state {i} = {v}: {other:?}"),
            }
        };
        assert_eq!(message(4, f64::NAN), "state quat.x is NaN");
        assert_eq!(message(2, f64::NEG_INFINITY), "state z is -inf");
        assert_eq!(message(8, f64::INFINITY), "state v_r is inf");
        assert!(message(12, -101.0).starts_with("state r = -1.010e2 rad/s exceeds"));
    }
}
