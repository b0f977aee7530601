//! The autopilot (paper section `ssim`; MODEL.md 9): depth-pitch and track-heading loops,
//! speed with trim feed-forward, roll nulling mixed into the four fins, and sliding-mode inner
//! loops as the alternative to the linear inner laws.
//!
//! Every fin loop is designed in discrete time for the sample time it runs at, with the
//! coupling's one-sample transport delay and the zero-order hold in the loop model
//! ([`sampled`], docs/autopilot-design.md): derivative action comes from the measured rates
//! p, q, r (no differencing), the outer loops have integral action with anti-windup, and each
//! loop feeds back its own previous command (the delay state of a Jacobi coupling).
//!
//! Signs (MODEL.md 9, all fins as the coefficient table defines them), deviations from trim:
//! - depth: e_z = z_ref,f - z, theta_ref = theta_trim - (K_pd e_z + K_id int e_z) (deeper
//!   needs nose down), clamped to theta_trim +- theta_ref_limit;
//! - pitch: delta_s = delta_s,trim + K_pp (theta - theta_ref) + K_dp q + K_w w_e + K_ms mu_s,
//!   w_e = w_r - w_r,trim the heave through the water (M_uuds < 0: a positive stern plane
//!   pitches nose down);
//! - track: psi_ref = chi_path - (K_py e_ct + K_iy int e_ct) with e_ct positive to starboard
//!   (paper eq. `eyacl` with its e_y read as the signed cross-track error), or LOS, clamped
//!   to the intercept limit;
//! - yaw: delta_r = delta_r,trim + K_rff r_ref + K_ppsi (psi - psi_ref) + K_dpsi (r - r_ref)
//!   + K_v v_e + K_mr mu_r, v_e = v_r - v_r,trim the sway through the water (N_uudr < 0);
//! - speed: n = n_trim(u_ref) + K_ps e_u + K_ds e_u', e_u = U_ref - U through water (after a
//!   given n, e.g. the launch's soft start, plus a decaying bias: bumpless transfer);
//! - roll: delta_a = delta_a,ff + K_pphi (phi_ref - phi) - K_dphi p + K_ma mu_a
//!   (K_uudroll > 0), mixed by kappa (paper eq. `erollcontrol`).
//!
//! Feed-forwards (trim, turn rudder, propeller-torque roll) come from the autopilot's *design*
//! model (by default the nominal vehicle), never from the simulated plant: in the robustness
//! experiments the controller does not know the variation.

pub mod blocks;
pub mod design;
mod design_cache;
pub mod sampled;
pub mod surface;
mod validate;

use serde::{Deserialize, Serialize};

use crate::dynamics::{Controls, Plant};
use crate::error::ModelError;
use crate::guidance::{los_heading, HeadingLaw, TrackReference};
use crate::linearize::linearize;
use crate::shared::Shared;
use crate::sim::{Measurement, Outputs};
use crate::trim::trim;
use blocks::{sat_phi, wrap_pi, LowPass, Pd};

/// Which inner pitch and yaw laws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControllerKind {
    /// Linear inner loops (the sampled design).
    Conventional,
    /// Sliding-mode inner loops (paper eqs. `eslidsurp`-`esliduy`), boundary layer Phi.
    Smc,
}

/// Sliding-mode gains of one inner loop: s = gamma1 e' + gamma2 e (e' from the measured rate),
/// delta = -gamma3 sat(s / Phi). Inside the layer the law is linear with K_p = gamma3 gamma2 /
/// Phi and K_d = gamma3 gamma1 / Phi; the sampled design chooses Phi (and gamma2) so that these
/// are the designed inner gains, which gives the layer the design's margins in the delayed loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SmcGains {
    /// Weight of e', s.
    pub gamma1: f64,
    /// Weight of e, 1 (the surface e' + (gamma2/gamma1) e = 0 decays at gamma2/gamma1 1/s).
    pub gamma2: f64,
    /// Switching amplitude, rad of fin.
    pub gamma3: f64,
    /// Boundary layer, rad/s (0: the paper's sign function).
    pub phi: f64,
}

/// The largest sample time (communication step) the design supports, s: above it the delayed
/// loops lose their margins (docs/autopilot-design.md).
pub const MAX_SAMPLE_TIME: f64 = 0.1;

/// The smallest sample time the design supports, s: below it the sampled loops are the
/// identity to within round-off and pole placement is singular (measured: no stable design
/// at 0.5 ms and below, margins of 57-81 deg at 1 ms).
pub const MIN_SAMPLE_TIME: f64 = 1e-3;

/// Band of the outer error outside which the integrators hold (anti-windup during captures):
/// depth m, cross-track m.
pub const INTEGRAL_BAND_Z: f64 = 2.0;
pub const INTEGRAL_BAND_Y: f64 = 5.0;

/// Distance of the filtered depth reference from the commanded one below which it counts as
/// settled (the depth integrator runs only then), m.
pub const REFERENCE_SETTLED_M: f64 = 0.05;

/// Below this u_r |u_r| (m^2/s^2, i.e. 0.5 m/s; the floor the feed-forwards divide by) the fins
/// have less than 6 % of their authority at 4 kn: the fin loops are open, and each loop's
/// previous-command term is held at its fixed point (see [`memory_fixed_point`]).
pub const FIN_FLOW_FLOOR: f64 = 0.25;

/// Time constant of the propeller's bumpless transfer from a given speed (the launch's soft
/// start) to the speed loop, s: the speed loop's designed closed-loop time constant (pole at
/// 0.5 1/s, docs/autopilot-design.md 5), so the transfer adds no mode faster than the loop's.
pub const SPEED_TRANSFER_TAU_S: f64 = 2.0;

/// The command v = clamp(c + k v, lo, hi) of a loop whose previous-command term k mu sees its
/// own output (mu = v): c / (1 - k), clamped; with k >= 1 there is none, and None.
///
/// With the loop open (no flow over the fins) the memory gain alone makes a controller pole
/// at z = k (designed negative: k_ms, k_mr about -0.4), which alternated the command sample by
/// sample after any step of c, the first sample's included (the stern planes at a launch from
/// rest went 0.137, 0.074, 0.099, 0.089 rad). Its fixed point is the command the recursion
/// settles to, reached at once; with flow the loop is closed and the designed recursion runs.
pub fn memory_fixed_point(c: f64, k: f64, lo: f64, hi: f64) -> Option<f64> {
    (k < 1.0).then(|| (c / (1.0 - k)).clamp(lo, hi))
}

/// Every gain and limit of the autopilot (SI units, rad). `Default` is the sampled design at
/// 0.05 s and 4 kn (docs/autopilot-design.md, checked by the unit tests below); with
/// `from_sample_time` (the default) the loop gains are recomputed for the sample time the
/// autopilot runs at.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Gains {
    /// Design the loop gains (k_pd .. k_ma, the SMC's gamma1, gamma2, phi) for the sample
    /// time; false: use them as given.
    pub from_sample_time: bool,
    /// Depth reference low-pass time constant, s.
    pub z_ref_tau: f64,
    /// Depth: theta_ref per m of depth error, rad/m; per m s of its integral, rad/(m s).
    pub k_pd: f64,
    pub k_id: f64,
    /// Limit of |theta_ref - theta_trim|, rad.
    pub theta_ref_limit: f64,
    /// Pitch: fin per rad of pitch error, per rad/s of q, per m/s of heave w_e, per rad of
    /// the previous command.
    pub k_pp: f64,
    pub k_dp: f64,
    pub k_w: f64,
    pub k_ms: f64,
    /// Cross-track: psi_ref per m, rad/m; per m s of its integral, rad/(m s).
    pub k_py: f64,
    pub k_iy: f64,
    /// Limit of |psi_ref - chi_path| (largest intercept angle), rad.
    pub intercept_limit: f64,
    /// Heading law: the cross-track PI or LOS.
    pub heading_law: HeadingLaw,
    /// Yaw: fin per rad of heading error, per rad/s of r, per m/s of sway v_e, per rad of the
    /// previous command.
    pub k_ppsi: f64,
    pub k_dpsi: f64,
    pub k_v: f64,
    pub k_mr: f64,
    /// Rudder per unit reference yaw rate (turn feed-forward), rad/(rad/s).
    pub k_rff: f64,
    /// Speed PD, rpm/(m/s), rpm/(m/s^2).
    pub k_ps: f64,
    pub k_ds: f64,
    /// Roll: fin per rad of roll error, per rad/s of p, per rad of the previous command.
    pub k_pphi: f64,
    pub k_dphi: f64,
    pub k_ma: f64,
    /// Share of the roll command given to the stern planes (paper eq. `erollcontrol`).
    pub kappa: f64,
    /// Sliding-mode inner loops.
    pub smc_pitch: SmcGains,
    pub smc_yaw: SmcGains,
    /// Derivative filter time constant of the speed loop, s.
    pub t_f: f64,
    /// Actuator limits the autopilot respects (MODEL.md 6): fin rad, propeller rpm.
    pub fin_limit: f64,
    pub rpm_limit: f64,
}

impl Default for Gains {
    fn default() -> Self {
        // The loop gains: sampled::design_gains at h = 0.05 s, 4 kn (a unit test checks them).
        Gains {
            from_sample_time: true,
            z_ref_tau: 5.0,
            k_pd: 0.18085,
            k_id: 0.012528,
            theta_ref_limit: 20f64.to_radians(),
            k_pp: 1.207564,
            k_dp: 1.001323,
            k_w: 2.156133,
            k_ms: -0.394158,
            k_py: 0.149651,
            k_iy: 0.010369,
            intercept_limit: 45f64.to_radians(),
            heading_law: HeadingLaw::CrossTrackPd,
            k_ppsi: 1.438752,
            k_dpsi: 1.017366,
            k_v: -2.13288,
            k_mr: -0.398877,
            // Steady rudder per yaw rate of the linear [v r] block at 4 kn.
            k_rff: 0.301390,
            // Speed pole at 0.5 1/s with K_ds = 50 (design::place_speed).
            k_ps: 946.25,
            k_ds: 50.0,
            k_pphi: -0.261372,
            k_dphi: 0.161086,
            k_ma: 0.056018,
            kappa: 0.5,
            smc_pitch: SmcGains {
                gamma1: 1.0,
                gamma2: 1.205968,
                gamma3: 15f64.to_radians(),
                phi: 0.261453,
            },
            smc_yaw: SmcGains {
                gamma1: 1.0,
                gamma2: 1.414193,
                gamma3: 15f64.to_radians(),
                phi: 0.257331,
            },
            t_f: 0.05,
            fin_limit: 15f64.to_radians(),
            rpm_limit: 2000.0,
        }
    }
}

impl Gains {
    /// Checks that every gain and limit is finite and every limit positive.
    pub fn validate(&self) -> Result<(), String> {
        let g = self;
        let all = [
            g.z_ref_tau,
            g.k_pd,
            g.k_id,
            g.theta_ref_limit,
            g.k_pp,
            g.k_dp,
            g.k_w,
            g.k_ms,
            g.k_py,
            g.k_iy,
            g.intercept_limit,
            g.k_ppsi,
            g.k_dpsi,
            g.k_v,
            g.k_mr,
            g.k_rff,
            g.k_ps,
            g.k_ds,
            g.k_pphi,
            g.k_dphi,
            g.k_ma,
            g.kappa,
            g.t_f,
            g.fin_limit,
            g.rpm_limit,
            g.smc_pitch.gamma1,
            g.smc_pitch.gamma2,
            g.smc_pitch.gamma3,
            g.smc_pitch.phi,
            g.smc_yaw.gamma1,
            g.smc_yaw.gamma2,
            g.smc_yaw.gamma3,
            g.smc_yaw.phi,
        ];
        if all.iter().any(|v| !v.is_finite()) {
            return Err("a gain is not finite".into());
        }
        if !(g.fin_limit > 0.0
            && g.rpm_limit > 0.0
            && g.theta_ref_limit > 0.0
            && g.intercept_limit > 0.0)
        {
            return Err("a limit is not positive".into());
        }
        Ok(())
    }
}

/// References for one autopilot step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct References {
    /// Depth, m (down positive).
    pub z: f64,
    /// Speed through water U, m/s (the trim's speed).
    pub u: f64,
    /// Roll, rad.
    pub phi: f64,
    /// Track to follow (cross-track error and its rate, path course, course rate).
    pub track: TrackReference,
}

/// The run-time state of the fin loops: integrators and each loop's previous command.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LoopState {
    /// int e_z dt, m s; int e_ct dt, m s.
    pub int_z: f64,
    pub int_y: f64,
    /// Previous command deviations of the pitch, yaw and roll loops, rad.
    pub mu_s: f64,
    pub mu_r: f64,
    pub mu_a: f64,
}

/// The whole autopilot: owns every loop's state; one `step` per control period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Autopilot {
    pub kind: ControllerKind,
    /// The gains in use (designed for `tuned_dt` when `from_sample_time`).
    pub gains: Gains,
    tuned_dt: Option<f64>,
    u_design: f64,
    theta_trim: f64,
    delta_s_trim: f64,
    delta_r_trim: f64,
    /// Sway and heave through the water of the design trim, m/s (the loops feed back the
    /// deviations from them).
    v_trim: f64,
    w_trim: f64,
    /// Steady sway per unit yaw rate of the design model, m/s per rad/s: the turn's
    /// side-slip, fed forward to the sway feedback and the heading reference.
    v_per_r: f64,
    z_filter: LowPass,
    speed: Speed,
    state: LoopState,
    /// Roll feed-forward coefficients of the design model: -K_prop(n) / (K_uudroll u|u|).
    b1: f64,
    b2: f64,
    b3: f64,
    k_roll: f64,
    theta_ref: f64,
    psi_ref: f64,
    /// Bumpless transfer of the propeller (rpm): the last command, whether it was given (an
    /// override) rather than the speed loop's, and the offset added to the loop's output,
    /// decaying with [`SPEED_TRANSFER_TAU_S`].
    n_last: f64,
    n_given: bool,
    n_offset: f64,
    /// Commands before the fin clamp of the last step (diagnostics).
    pub unclamped: [f64; 4],
    /// sin(theta_ref_limit / 2) for the depth reference's rate limit, kept while the limit
    /// stays (a libm sin of ~70 instructions every control step otherwise).
    #[serde(skip)]
    half_limit_sin: SinMemo,
}

/// sin(x) of the last x asked for; a cache, not part of the autopilot's value.
#[derive(Debug, Clone, Copy, Default)]
struct SinMemo(Option<(f64, f64)>);

impl SinMemo {
    fn sin(&mut self, x: f64) -> f64 {
        match self.0 {
            Some((at, sin)) if at.to_bits() == x.to_bits() => sin,
            _ => self.0.insert((x, x.sin())).1,
        }
    }
}

impl PartialEq for SinMemo {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Speed: trim feed-forward n_trim(u_ref), recomputed only when u_ref changes, plus PD.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Speed {
    pd: Pd,
    design: Shared<Plant>,
    cached: Option<(f64, f64)>,
}

impl Speed {
    pub fn new(g: &Gains, design: Plant) -> Self {
        Speed {
            pd: Pd::new(g.k_ps, g.k_ds, g.t_f, 1.0, g.rpm_limit, false),
            design: Shared::new(design),
            cached: None,
        }
    }

    /// n_trim(u_ref), rpm, from the trim solver of the design model (cached per u_ref).
    pub fn feed_forward(&mut self, u_ref: f64) -> Result<f64, ModelError> {
        match self.cached {
            Some((u, n)) if u == u_ref => Ok(n),
            _ => {
                let n = trim(&self.design, u_ref)?.n_rpm;
                self.cached = Some((u_ref, n));
                Ok(n)
            }
        }
    }

    pub fn step(&mut self, u_ref: f64, u: f64, dt: f64) -> Result<f64, ModelError> {
        let ff = self.feed_forward(u_ref)?;
        Ok(self.pd.step(u_ref - u, ff, dt))
    }
}

/// The paper's fin mixing (eq. `erollcontrol`), each fin clamped to +-fin_limit.
pub fn mix_fins(delta_s: f64, delta_r: f64, delta_a: f64, kappa: f64, fin_limit: f64) -> [f64; 4] {
    let c = |d: f64| d.clamp(-fin_limit, fin_limit);
    [
        c(delta_s + kappa * delta_a / 2.0),
        c(delta_s - kappa * delta_a / 2.0),
        c(delta_r + (1.0 - kappa) * delta_a / 2.0),
        c(delta_r - (1.0 - kappa) * delta_a / 2.0),
    ]
}

/// Conditional integration (anti-windup): integrate `e` only inside `band` and while the
/// reference it drives is not held at its limit in the direction the error pushes; the
/// integral term itself is held within `term_limit`.
fn integrate(
    int: f64,
    e: f64,
    dt: f64,
    band: f64,
    pushing_limit: bool,
    k: f64,
    term_limit: f64,
) -> f64 {
    if e.abs() > band || pushing_limit {
        return int;
    }
    let next = int + e * dt;
    if k != 0.0 && (k * next).abs() > term_limit {
        (term_limit / k.abs()).copysign(next)
    } else {
        next
    }
}

impl Autopilot {
    /// Builds the autopilot for `kind` with `gains`, its feed-forwards from the trim of the
    /// `design` model at `u_design` (m/s).
    pub fn new(
        kind: ControllerKind,
        gains: Gains,
        design: &Plant,
        u_design: f64,
    ) -> Result<Autopilot, ModelError> {
        let t = trim(design, u_design)?;
        let p = design.params();
        Ok(Autopilot {
            kind,
            gains,
            tuned_dt: None,
            u_design,
            theta_trim: t.theta,
            delta_s_trim: t.delta_s,
            delta_r_trim: t.delta_r,
            v_trim: t.velocity()[1],
            v_per_r: design::sway_per_yaw_rate(&linearize(design, &t)),
            w_trim: t.velocity()[2],
            z_filter: LowPass::new(gains.z_ref_tau),
            speed: Speed::new(&gains, design.clone()),
            state: LoopState::default(),
            b1: p.b1,
            b2: p.b2,
            b3: p.b3,
            k_roll: p.K_uudroll,
            theta_ref: t.theta,
            psi_ref: 0.0,
            n_last: 0.0,
            n_given: false,
            n_offset: 0.0,
            unclamped: [0.0; 4],
            half_limit_sin: SinMemo::default(),
        })
    }

    /// Starts the depth reference filter at the present depth.
    pub fn reset_depth_reference(&mut self, z: f64) {
        self.z_filter.reset(z);
    }

    /// Stern-plane deflection (each plane, rad) whose moment cancels the free surface's part of
    /// the hydrostatic pitch moment at the measured depth and roll and the pitch reference:
    /// the design model's moment at rest there minus its deep-water moment, over the planes'
    /// moment M_uuds u|u| per plane (u|u| no less than 0.25 m^2/s^2, as the roll feed-forward).
    fn surface_stern_feed_forward(&self, y: &Measurement, u: f64) -> f64 {
        let design = &self.speed.design;
        let rot = crate::kinematics::rotation_zyx(y.euler[0], self.theta_ref, 0.0);
        let down = crate::dynamics::down_in_body(&rot);
        let still = nalgebra::Vector6::zeros();
        let none = Controls::default();
        let mass = crate::dynamics::mass_matrix(design.params());
        let at = mass * design.acceleration_at_depth(y.position[2], &still, &down, &none);
        let deep = mass * design.acceleration_unclamped(&still, &down, &none);
        let excess = at[4] - deep[4];
        let per_plane = design.params().M_uuds * (u * u.abs()).max(0.25);
        if per_plane == 0.0 {
            return 0.0;
        }
        (-excess / (2.0 * per_plane)).clamp(-self.gains.fin_limit, self.gains.fin_limit)
    }

    /// The trim propeller speed of the design speed, rpm (the speed loop's feed-forward).
    pub fn n_trim(&mut self) -> Result<f64, ModelError> {
        self.speed.feed_forward(self.u_design)
    }

    pub fn theta_ref(&self) -> f64 {
        self.theta_ref
    }

    pub fn psi_ref(&self) -> f64 {
        self.psi_ref
    }

    pub fn z_ref_filtered(&self) -> Option<f64> {
        self.z_filter.value()
    }

    pub fn loop_state(&self) -> &LoopState {
        &self.state
    }

    /// The sample time the gains are designed for, s (None: not yet / fixed gains).
    pub fn tuned_dt(&self) -> Option<f64> {
        self.tuned_dt
    }

    /// Checks a restored autopilot: gains finite, integrator terms within their limits,
    /// previous commands within the fin range.
    pub fn validate(&self) -> Result<(), String> {
        self.gains.validate()?;
        self.validate_limits()?;
        let g = &self.gains;
        let s = &self.state;
        let finite = [
            s.int_z,
            s.int_y,
            s.mu_s,
            s.mu_r,
            s.mu_a,
            self.theta_ref,
            self.psi_ref,
            self.n_last,
            self.n_offset,
        ];
        if finite.iter().any(|v| !v.is_finite()) {
            return Err("autopilot state is not finite".into());
        }
        let tol = 1.0 + 1e-9;
        if (g.k_id * s.int_z).abs() > tol * g.theta_ref_limit / 2.0
            || (g.k_iy * s.int_y).abs() > tol * g.intercept_limit / 2.0
        {
            return Err("autopilot integrator beyond its anti-windup limit".into());
        }
        if [s.mu_s, s.mu_r]
            .iter()
            .any(|m| m.abs() > 2.0 * g.fin_limit * tol)
            || s.mu_a.abs() > 4.0 * g.fin_limit * tol
        {
            return Err("autopilot previous command beyond the fin range".into());
        }
        Ok(())
    }

    /// Designs the loop gains for sample time `dt` (s) if they follow the sample time.
    fn tune(&mut self, dt: f64) -> Result<(), ModelError> {
        // A master's t + h - t is h only to round-off: re-design only for a real change.
        let same = |t: f64| (t - dt).abs() <= 1e-9 * dt;
        if !self.gains.from_sample_time || self.tuned_dt.is_some_and(same) {
            return Ok(());
        }
        if dt.is_nan() || dt < MIN_SAMPLE_TIME * (1.0 - 1e-9) {
            return Err(ModelError::input(
                "sample time",
                format!(
                    "{dt} s is below the smallest sample time the loop design supports, \
                     {MIN_SAMPLE_TIME} s: step at {MIN_SAMPLE_TIME} s or more, or set the loop \
                     gains by hand"
                ),
            ));
        }
        // Every instance designs at its first step; the memo spares repeating the same design.
        // The design overwrites every loop gain and reads only the other fields of its base,
        // so those are the key: after a design at another step the base differs only in
        // loop gains, and the same design must be found again.
        let key = serde_json::to_string(&(
            &self.speed.design,
            sampled::unlooped(&self.gains),
            self.u_design,
        ))
        .ok()
        .map(|inputs| design_cache::DesignKey::new(&inputs, dt));
        self.gains = match key.as_ref().and_then(design_cache::lookup) {
            Some(Some(g)) => g,
            Some(None) => {
                return Err(ModelError::input(
                    "sample time",
                    format!("no stable design at {dt} s"),
                ))
            }
            None => {
                let t = trim(&self.speed.design, self.u_design)?;
                let lin = linearize(&self.speed.design, &t);
                let designed = sampled::design_gains(&self.gains, &lin, dt);
                if let Some(key) = key {
                    design_cache::remember(key, designed.as_ref().ok().map(|d| d.0));
                }
                designed?.0
            }
        };
        self.tuned_dt = Some(dt);
        Ok(())
    }

    /// One control period: measurements from `y`, references `r`, period `dt` (s).
    pub fn step(&mut self, y: &Outputs, r: &References, dt: f64) -> Result<Controls, ModelError> {
        self.step_with_propeller(&y.into(), r, dt, None)
    }

    /// [`Autopilot::step`] on the [`Measurement`] `y`, with the propeller speed `n_rpm` given
    /// instead of the speed loop's (a stopped propeller for an ascent on buoyancy; None: the
    /// loop's): the roll feed-forward then cancels the torque of that speed.
    pub fn step_with_propeller(
        &mut self,
        y: &Measurement,
        r: &References,
        dt: f64,
        n_rpm: Option<f64>,
    ) -> Result<Controls, ModelError> {
        self.tune(dt)?;
        let g = &self.gains;
        let (phi, theta, psi) = (y.euler[0], y.euler[1], y.euler[2]);
        let [p, q, rr] = [y.nu_r[3], y.nu_r[4], y.nu_r[5]];
        // Speed through water U = |v_r|, as the trim defines it (u_r = U cos alpha cos beta).
        let u = y.nu_r[0];
        let n_loop = self.speed.step(r.u, y.speed, dt)?;
        let n = match n_rpm {
            Some(n) => {
                self.n_given = true;
                n
            }
            None => {
                // Bumpless transfer (Astrom and Hagglund, PID Controllers, 1995, 3.5: a PD has
                // no integrator to initialise, so its bias starts at the given command's
                // distance from the loop's output and decays). MODEL.md 9's speed PD is kept;
                // handing over from the launch's soft start, at 0.9 of the speed, stepped n by
                // K_ps 0.1 U = +195 rpm in one sample.
                if std::mem::take(&mut self.n_given) {
                    self.n_offset = self.n_last - n_loop;
                }
                if self.n_offset != 0.0 {
                    self.n_offset *= (-dt / SPEED_TRANSFER_TAU_S).exp();
                    n_loop + self.n_offset
                } else {
                    n_loop
                }
            }
        };
        self.n_last = n.clamp(-g.rpm_limit, g.rpm_limit);
        // The fins without flow: their loops are open (memory_fixed_point).
        let no_flow = u * u.abs() < FIN_FLOW_FLOOR;
        let mut st = self.state;
        // Near the surface (None in deep water): no integration while any actuator or part of
        // the hull is in the air (its loop has no authority there), and no nose-down pitch
        // reference that would lift the propeller out of the water.
        let surface = surface::limits(y.position[2], phi, theta);
        let hold = surface.is_some_and(|s| s.hold_integrators);

        // Depth and pitch.
        // The depth reference is low-passed and rate-limited to a depth rate the vehicle
        // makes well inside its pitch limit (0.7 U sin(limit / 2)), so that a long dive (from
        // the surface) is a ramp the loop follows in its linear range; the integrator holds
        // while the reference moves, so the ramp's lag does not wind it up into an overshoot.
        let z_prev = self.z_filter.value();
        let mut zf = self.z_filter.step(r.z, dt);
        if let Some(z0) = z_prev {
            let max_rate = 0.7 * self.u_design * self.half_limit_sin.sin(g.theta_ref_limit / 2.0);
            zf = z0 + (zf - z0).clamp(-max_rate * dt, max_rate * dt);
            self.z_filter.reset(zf);
        }
        let ref_moving = (r.z - zf).abs() > REFERENCE_SETTLED_M;
        let e_z = zf - y.position[2];
        let w_e = y.nu_r[2] - self.w_trim;
        let outer_z = |int: f64| g.k_pd * e_z + g.k_id * int;
        let lim = g.theta_ref_limit;
        let floor = surface.map_or(f64::NEG_INFINITY, |s| s.theta_floor);
        let floor_binds = self.theta_trim - outer_z(st.int_z).clamp(-lim, lim) < floor;
        let pushing = ref_moving
            || hold
            || (floor_binds && e_z > 0.0)
            || (outer_z(st.int_z).abs() >= lim && outer_z(st.int_z) * e_z > 0.0);
        st.int_z = integrate(
            st.int_z,
            e_z,
            dt,
            INTEGRAL_BAND_Z,
            pushing,
            g.k_id,
            lim / 2.0,
        );
        self.theta_ref = (self.theta_trim - outer_z(st.int_z).clamp(-lim, lim)).max(floor);
        let e_theta = theta - self.theta_ref;
        // Near the surface the water plane's stiffness (about 375 N m/rad in pitch, model note
        // 12) holds the hull against any pitch the loop's design (deep water) asks: the stern
        // planes' feed-forward cancels the surface's part of the hydrostatic moment at the
        // pitch reference.
        let ds_surface = match surface {
            Some(s) if s.hold_integrators => self.surface_stern_feed_forward(y, u),
            _ => 0.0,
        };
        let ds_dev = ds_surface
            + g.k_w * w_e
            + g.k_ms * st.mu_s
            + match self.kind {
                ControllerKind::Conventional => g.k_pp * e_theta + g.k_dp * q,
                ControllerKind::Smc => {
                    let s = &g.smc_pitch;
                    let surface = s.gamma1 * q + s.gamma2 * e_theta;
                    s.gamma3 * sat_phi(surface, s.phi)
                }
            };
        let (lo, hi) = (
            -g.fin_limit - self.delta_s_trim,
            g.fin_limit - self.delta_s_trim,
        );
        let ds_dev = no_flow
            .then(|| memory_fixed_point(ds_dev - g.k_ms * st.mu_s, g.k_ms, lo, hi))
            .flatten()
            .unwrap_or_else(|| ds_dev.clamp(lo, hi));
        st.mu_s = ds_dev;
        let ds = self.delta_s_trim + ds_dev;

        // Track and heading.
        let tr = &r.track;
        let e_y = tr.cross_track;
        let ilim = g.intercept_limit;
        let outer_y = |int: f64| match g.heading_law {
            HeadingLaw::CrossTrackPd => g.k_py * e_y + g.k_iy * int,
            HeadingLaw::Los { lookahead } => -los_heading(0.0, e_y, lookahead) + g.k_iy * int,
        };
        let pushing = hold || (outer_y(st.int_y).abs() >= ilim && outer_y(st.int_y) * e_y > 0.0);
        st.int_y = integrate(
            st.int_y,
            e_y,
            dt,
            INTEGRAL_BAND_Y,
            pushing,
            g.k_iy,
            ilim / 2.0,
        );
        // In a steady turn the heading lies inside the course by the side-slip v / U.
        let v_ff = self.v_per_r * tr.course_rate;
        // On a straight leg v_ff is 0 and so is its atan (+-0 kept): libm's atan is ~45
        // instructions even there.
        let slip = v_ff / self.u_design;
        let slip_angle = if slip == 0.0 { slip } else { slip.atan() };
        self.psi_ref = wrap_pi(tr.course - outer_y(st.int_y).clamp(-ilim, ilim) - slip_angle);
        let e_psi = wrap_pi(psi - self.psi_ref);
        let v_e = y.nu_r[1] - self.v_trim - v_ff;
        let r_err = rr - tr.course_rate;
        let dr_dev = g.k_v * v_e
            + g.k_mr * st.mu_r
            + g.k_rff * tr.course_rate
            + match self.kind {
                ControllerKind::Conventional => g.k_ppsi * e_psi + g.k_dpsi * r_err,
                ControllerKind::Smc => {
                    let s = &g.smc_yaw;
                    let surface = s.gamma1 * r_err + s.gamma2 * e_psi;
                    s.gamma3 * sat_phi(surface, s.phi)
                }
            };
        let (lo, hi) = (
            -g.fin_limit - self.delta_r_trim,
            g.fin_limit - self.delta_r_trim,
        );
        // Without flow: the memory holds the command less the turn feed-forward.
        let ff = g.k_rff * tr.course_rate;
        let dr_dev = no_flow
            .then(|| memory_fixed_point(dr_dev - g.k_mr * st.mu_r - ff, g.k_mr, lo - ff, hi - ff))
            .flatten()
            .map_or_else(|| dr_dev.clamp(lo, hi), |m| m + ff);
        st.mu_r = dr_dev - g.k_rff * tr.course_rate;
        let dr = self.delta_r_trim + dr_dev;

        // Roll: the fin command that cancels the propeller torque at the commanded n, plus the
        // loop.
        let ns = n / 60.0;
        let k_prop = crate::params::propeller_polynomial([self.b1, self.b2, self.b3], ns);
        let uu = (u * u.abs()).max(0.25);
        let da_ff = -k_prop / (self.k_roll * uu);
        let da_lim = 2.0 * g.fin_limit;
        let da_law = g.k_pphi * wrap_pi(r.phi - phi) - g.k_dphi * p;
        let da_dev = no_flow
            .then(|| memory_fixed_point(da_law, g.k_ma, -da_lim, da_lim))
            .flatten()
            .unwrap_or_else(|| (da_law + g.k_ma * st.mu_a).clamp(-da_lim, da_lim));
        st.mu_a = da_dev;
        let da = (da_ff + da_dev).clamp(-2.0 * g.fin_limit, 2.0 * g.fin_limit);
        self.state = st;

        self.unclamped = mix_fins(ds, dr, da, g.kappa, f64::INFINITY);
        let f = mix_fins(ds, dr, da, g.kappa, g.fin_limit);
        Ok(Controls {
            n_rpm: n.clamp(-g.rpm_limit, g.rpm_limit),
            delta_s1: f[0],
            delta_s2: f[1],
            delta_r1: f[2],
            delta_r2: f[3],
        })
    }
}

#[cfg(test)]
mod tests {
    //! The sampled design of docs/autopilot-design.md, recomputed from the linearisation.
    use super::sampled::*;
    use super::*;
    use crate::linearize::Linearization;
    use crate::params::{VehicleParams, KNOT_MPS};

    fn lin_4kn() -> Linearization {
        let plant = Plant::new(VehicleParams::default()).unwrap();
        let t = trim(&plant, 4.0 * KNOT_MPS).unwrap();
        linearize(&plant, &t)
    }

    #[test]
    fn default_gains_are_the_design_at_50_ms() {
        let lin = lin_4kn();
        let (g, _) = design_gains(&Gains::default(), &lin, 0.05).unwrap();
        let d = Gains::default();
        let pairs = [
            ("k_pd", g.k_pd, d.k_pd),
            ("k_id", g.k_id, d.k_id),
            ("k_pp", g.k_pp, d.k_pp),
            ("k_dp", g.k_dp, d.k_dp),
            ("k_w", g.k_w, d.k_w),
            ("k_ms", g.k_ms, d.k_ms),
            ("k_py", g.k_py, d.k_py),
            ("k_iy", g.k_iy, d.k_iy),
            ("k_ppsi", g.k_ppsi, d.k_ppsi),
            ("k_dpsi", g.k_dpsi, d.k_dpsi),
            ("k_v", g.k_v, d.k_v),
            ("k_mr", g.k_mr, d.k_mr),
            ("k_pphi", g.k_pphi, d.k_pphi),
            ("k_dphi", g.k_dphi, d.k_dphi),
            ("k_ma", g.k_ma, d.k_ma),
            ("smc_pitch.gamma2", g.smc_pitch.gamma2, d.smc_pitch.gamma2),
            ("smc_pitch.phi", g.smc_pitch.phi, d.smc_pitch.phi),
            ("smc_yaw.gamma2", g.smc_yaw.gamma2, d.smc_yaw.gamma2),
            ("smc_yaw.phi", g.smc_yaw.phi, d.smc_yaw.phi),
        ];
        for (name, designed, _) in pairs {
            eprintln!("{name}: {designed:.6}");
        }
        for (name, designed, default) in pairs {
            assert!(
                (designed - default).abs() <= 2e-3 * designed.abs().max(1e-3),
                "{name}: designed {designed}, default {default}"
            );
        }
    }

    #[test]
    fn margins_hold_at_every_supported_sample_time_with_and_without_the_delay() {
        let lin = lin_4kn();
        for h in [0.01, 0.02, 0.05, 0.1] {
            let (g, _) = design_gains(&Gains::default(), &lin, h).unwrap();
            for which in LOOPS {
                let model = sampled_loop(&lin, which, g.kappa, h);
                let f = feedback_of(&g, which);
                for delay in [0, 1] {
                    let m = model.margins(&f, delay);
                    assert!(
                        m.stable && m.gain_db >= 6.0 && m.phase_deg >= 40.0 && m.delay_s > 0.0,
                        "h {h} {which:?} delay {delay}: {m:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn frequency_margins_agree_with_the_state_space_loop_and_its_eigenvalues() {
        let lin = lin_4kn();
        let h = 0.05;
        let (g, _) = design_gains(&Gains::default(), &lin, h).unwrap();
        for which in LOOPS {
            let model = sampled_loop(&lin, which, g.kappa, h);
            let f = feedback_of(&g, which);
            let m = model.margins(&f, 1);
            // The loop transfer from the state-space model has |L| = 1 at the crossover, with
            // the phase margin found from the polynomials.
            let l = model.loop_transfer(&f, 1, m.crossover);
            assert!((l.norm() - 1.0).abs() < 1e-4, "{which:?} {l}");
            assert!(((-l).arg().to_degrees().abs() - m.phase_deg).abs() < 1e-3);
            // Scaling the loop gain inside the gain margin keeps the closed loop stable (the
            // memory gain belongs to the controller and is not scaled); well past it, not.
            let k = 10f64.powf(m.gain_db / 20.0);
            for s in [k.powf(0.95), k.powf(-0.95)] {
                assert!(
                    spectral_radius(&model.closed_loop(&f, s, 1)) < 1.0,
                    "{which:?} {s}"
                );
            }
            let past = [k.powf(1.05), k.powf(-1.05)];
            assert!(
                past.iter()
                    .any(|&s| spectral_radius(&model.closed_loop(&f, s, 1)) > 1.0),
                "{which:?}: the gain margin {} dB is not where the loop goes unstable",
                m.gain_db
            );
        }
    }

    #[test]
    fn gains_follow_the_sample_time() {
        let lin = lin_4kn();
        let (a, _) = design_gains(&Gains::default(), &lin, 0.02).unwrap();
        let (b, _) = design_gains(&Gains::default(), &lin, 0.1).unwrap();
        assert!(a != b);
        assert!(design_gains(&Gains::default(), &lin, f64::NAN).is_err());
    }

    #[test]
    fn designs_at_degenerate_steps_end_with_an_error_instead_of_hanging() {
        // At 1e-12 s the sampled loop is the identity to round-off: nalgebra's unbounded
        // Schur iteration never returned here (crate::eigen bounds it).
        let lin = lin_4kn();
        for h in [1e-12, 1e-9, 1e-6] {
            assert!(design_gains(&Gains::default(), &lin, h).is_err(), "{h}");
        }
        let (g, loops) = design_gains(&Gains::default(), &lin, MIN_SAMPLE_TIME).unwrap();
        assert!(loops.iter().all(|d| d.delayed.stable && d.direct.stable));
        assert!(g.k_pp.is_finite());
    }

    #[test]
    fn designs_on_a_non_finite_or_huge_linearisation_fail_instead_of_hanging() {
        // A crafted restored design plant gave such a linearisation: nalgebra's matrix
        // exponential then squared u64::MAX times.
        for bad in [f64::INFINITY, f64::NAN, 1e300] {
            let mut lin = lin_4kn();
            lin.a[(9, 3)] = bad;
            lin.a[(10, 4)] = bad;
            lin.a[(11, 5)] = bad;
            assert!(
                design_gains(&Gains::default(), &lin, 0.05).is_err(),
                "{bad}"
            );
        }
    }

    #[test]
    fn steps_below_the_design_range_are_refused_naming_it() {
        let plant = Plant::new(VehicleParams::default()).unwrap();
        let t = trim(&plant, 4.0 * KNOT_MPS).unwrap();
        let mut ap = Autopilot::new(
            ControllerKind::Conventional,
            Gains::default(),
            &plant,
            t.speed,
        )
        .unwrap();
        let y = crate::sim::Outputs::of(&t.state([0.0, 0.0, 60.0], 0.0), &Default::default(), 0.0);
        let r = References {
            z: 60.0,
            u: t.speed,
            phi: t.phi,
            track: TrackReference::default(),
        };
        for h in [1e-12, 1e-4] {
            let e = ap.step(&y, &r, h).unwrap_err().to_string();
            assert!(e.contains("0.001 s"), "{e}");
        }
        ap.step(&y, &r, MIN_SAMPLE_TIME).unwrap();
    }

    #[test]
    fn fin_mixing_is_the_papers_and_clamps() {
        let f = mix_fins(0.1, -0.05, 0.04, 0.5, 0.2618);
        assert!((f[0] - 0.11).abs() < 1e-15 && (f[1] - 0.09).abs() < 1e-15);
        assert!((f[2] + 0.04).abs() < 1e-15 && (f[3] + 0.06).abs() < 1e-15);
        // delta_roll = (ds1 - ds2) + (dr1 - dr2) = delta_a (MODEL.md 6).
        assert!(((f[0] - f[1]) + (f[2] - f[3]) - 0.04).abs() < 1e-15);
        let f = mix_fins(1.0, -1.0, 0.0, 0.5, 0.2618);
        assert_eq!(f, [0.2618, 0.2618, -0.2618, -0.2618]);
    }

    #[test]
    fn autopilot_holds_trim_commands_at_trim() {
        let plant = Plant::new(VehicleParams::default()).unwrap();
        let t = trim(&plant, 4.0 * KNOT_MPS).unwrap();
        for kind in [ControllerKind::Conventional, ControllerKind::Smc] {
            let mut ap = Autopilot::new(kind, Gains::default(), &plant, t.speed).unwrap();
            let y =
                crate::sim::Outputs::of(&t.state([0.0, 0.0, 60.0], 0.0), &Default::default(), 0.0);
            ap.reset_depth_reference(60.0);
            let r = References {
                z: 60.0,
                u: t.speed,
                phi: t.phi,
                track: TrackReference {
                    cross_track_rate: (crate::kinematics::rotation_zyx(t.phi, t.theta, 0.0)
                        * y.velocity_ground)[1],
                    ..Default::default()
                },
            };
            let c = ap.step(&y, &r, 0.05).unwrap();
            assert!((c.n_rpm - t.n_rpm).abs() < 1e-6);
            assert!(((c.delta_s1 + c.delta_s2) / 2.0 - t.delta_s).abs() < 1e-6);
            assert!(((c.delta_r1 + c.delta_r2) / 2.0 - t.delta_r).abs() < 1e-6);
            ap.validate().unwrap();
        }
    }

    #[test]
    fn restored_state_is_validated() {
        let plant = Plant::new(VehicleParams::default()).unwrap();
        let mut ap =
            Autopilot::new(ControllerKind::Conventional, Gains::default(), &plant, 2.0).unwrap();
        ap.validate().unwrap();
        ap.state.int_z = f64::NAN;
        assert!(ap.validate().is_err());
        ap.state.int_z = 1e6;
        assert!(ap.validate().is_err());
        ap.state.int_z = 0.0;
        ap.state.mu_s = 2.0;
        assert!(ap.validate().is_err());
    }
}
