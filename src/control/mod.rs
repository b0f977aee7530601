//! The autopilot (paper section `ssim`; MODEL.md 9): cascaded depth-pitch and track-heading
//! loops, speed with trim feed-forward, roll nulling mixed into the four fins, and sliding-mode
//! inner loops as the alternative to the PD inner loops.
//!
//! Signs (MODEL.md 9, all fins as the coefficient table defines them):
//! - depth: e_z = z_ref - z, theta_ref = theta_trim - (K_pd e_z + K_dd e_z') (deeper needs nose down);
//! - pitch: e_theta = theta_ref - theta, delta_s = delta_s,trim - (K_pp e_theta + K_dp e_theta')
//!   (M_uuds < 0: a positive stern plane pitches nose down);
//! - track: psi_ref = chi_path - (K_py e_ct + K_dy e_ct') with e_ct positive to starboard
//!   (paper eq. `eyacl` with its e_y read as the signed cross-track error), or LOS;
//! - yaw: e_psi = psi_ref - psi, delta_r = delta_r,trim + K_rff r_ref - (K_ppsi e_psi + K_dpsi e_psi')
//!   (N_uudr < 0);
//! - speed: n = n_trim(u_ref) + K_ps e_u + K_ds e_u', e_u = U_ref - U through water (a pure PD cannot hold speed against drag);
//! - roll: delta_a = delta_a,ff + K_pphi e_phi + K_dphi e_phi' (K_uudroll > 0), mixed by kappa
//!   (paper eq. `erollcontrol`).
//!
//! Feed-forwards (trim, turn rudder, propeller-torque roll) come from the autopilot's *design*
//! model (by default the nominal vehicle), never from the simulated plant: in the robustness
//! experiments the controller does not know the variation.

pub mod blocks;
pub mod design;
mod validate;

use serde::{Deserialize, Serialize};

use crate::dynamics::{Controls, Plant};
use crate::error::ModelError;
use crate::guidance::{los_heading, HeadingLaw, TrackReference};
use crate::sim::Outputs;
use crate::trim::{trim, Trim};
use blocks::{wrap_pi, LowPass, Pd, SlidingMode};

/// Which inner pitch and yaw laws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControllerKind {
    /// PD inner loops (paper eqs. `epcl`, `eycl`).
    Conventional,
    /// Sliding-mode inner loops (paper eqs. `eslidsurp`-`esliduy`), boundary layer Phi.
    Smc,
}

/// Sliding-mode gains of one inner loop: s = gamma1 e' + gamma2 e, delta = -gamma3 sat(s / Phi).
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

/// Every gain and limit of the autopilot (SI units, rad). `Default` is the project's design at
/// 4 kn, derived in docs/autopilot-design.md and checked by the unit tests below.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Gains {
    /// Depth reference low-pass time constant, s.
    pub z_ref_tau: f64,
    /// Outer depth PD, rad/m and rad s/m.
    pub k_pd: f64,
    pub k_dd: f64,
    /// Limit of |theta_ref - theta_trim|, rad.
    pub theta_ref_limit: f64,
    /// Inner pitch PD, rad/rad and rad s/rad.
    pub k_pp: f64,
    pub k_dp: f64,
    /// Outer cross-track PD, rad/m and rad s/m.
    pub k_py: f64,
    pub k_dy: f64,
    /// Limit of |psi_ref - chi_path| (largest intercept angle), rad.
    pub intercept_limit: f64,
    /// Heading law: the paper's cross-track PD or LOS.
    pub heading_law: HeadingLaw,
    /// Inner yaw PD, rad/rad and rad s/rad.
    pub k_ppsi: f64,
    pub k_dpsi: f64,
    /// Rudder per unit reference yaw rate (turn feed-forward), rad/(rad/s).
    pub k_rff: f64,
    /// Speed PD, rpm/(m/s), rpm/(m/s^2).
    pub k_ps: f64,
    pub k_ds: f64,
    /// Roll PD, rad/rad and rad s/rad.
    pub k_pphi: f64,
    pub k_dphi: f64,
    /// Share of the roll command given to the stern planes (paper eq. `erollcontrol`).
    pub kappa: f64,
    /// Sliding-mode inner loops.
    pub smc_pitch: SmcGains,
    pub smc_yaw: SmcGains,
    /// Derivative filter time constants, s: inner (pitch, yaw, roll, speed) and outer (depth,
    /// cross-track) loops.
    pub t_f: f64,
    pub t_f_outer: f64,
    /// Actuator limits the autopilot respects (MODEL.md 6): fin rad, propeller rpm.
    pub fin_limit: f64,
    pub rpm_limit: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Gains {
            z_ref_tau: 5.0,
            k_pd: 0.3,
            k_dd: 0.2,
            theta_ref_limit: 20f64.to_radians(),
            // Pole placement on [w q theta] at 4 kn: omega 2.5 rad/s, zeta 0.8 (third pole 5.10).
            k_pp: 2.285954,
            k_dp: 1.205830,
            k_py: 0.3,
            k_dy: 0.2,
            intercept_limit: 45f64.to_radians(),
            heading_law: HeadingLaw::CrossTrackPd,
            // Pole placement on [v r psi] at 4 kn: omega 2.5 rad/s, zeta 0.8 (third pole 5.16).
            k_ppsi: 2.412975,
            k_dpsi: 1.232148,
            // Steady rudder per yaw rate of the linear [v r] block at 4 kn.
            k_rff: 0.301390,
            // Speed pole at 0.5 1/s with K_ds = 50 (design::place_speed).
            k_ps: 946.25,
            k_ds: 50.0,
            // Roll: K_pphi chosen, K_dphi for zeta 0.7 on [phi p] (omega 6.77 rad/s).
            k_pphi: 0.5,
            k_dphi: 0.320008,
            kappa: 0.5,
            smc_pitch: SmcGains {
                gamma1: 1.0,
                gamma2: 2.0,
                gamma3: 15f64.to_radians(),
                phi: 0.1,
            },
            smc_yaw: SmcGains {
                gamma1: 1.0,
                gamma2: 2.0,
                gamma3: 15f64.to_radians(),
                phi: 0.1,
            },
            t_f: 0.05,
            t_f_outer: 1.0,
            fin_limit: 15f64.to_radians(),
            rpm_limit: 2000.0,
        }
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
    /// Track to follow (cross-track error, path course, course rate).
    pub track: TrackReference,
}

/// The inner law of a cascade.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
enum Inner {
    Pd(Pd),
    Smc(SlidingMode),
}

impl Inner {
    fn new(kind: ControllerKind, kp: f64, kd: f64, smc: &SmcGains, g: &Gains, angle: bool) -> Self {
        match kind {
            ControllerKind::Conventional => {
                Inner::Pd(Pd::new(kp, kd, g.t_f, -1.0, g.fin_limit, angle))
            }
            ControllerKind::Smc => Inner::Smc(SlidingMode::new(
                smc.gamma1,
                smc.gamma2,
                smc.gamma3,
                smc.phi,
                g.t_f,
                -1.0,
                g.fin_limit,
                angle,
            )),
        }
    }

    fn step(&mut self, e: f64, ff: f64, dt: f64) -> f64 {
        match self {
            Inner::Pd(pd) => pd.step(e, ff, dt),
            Inner::Smc(s) => s.step(e, ff, dt),
        }
    }
}

/// Depth-pitch cascade: z_ref low-pass -> outer PD -> theta_ref -> inner PD/SMC -> delta_s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepthPitch {
    z_filter: LowPass,
    outer: Pd,
    inner: Inner,
    theta_trim: f64,
    delta_trim: f64,
    /// Last pitch reference, rad.
    pub theta_ref: f64,
}

impl DepthPitch {
    pub fn new(kind: ControllerKind, g: &Gains, trim: &Trim) -> Self {
        DepthPitch {
            z_filter: LowPass::new(g.z_ref_tau),
            outer: Pd::new(g.k_pd, g.k_dd, g.t_f_outer, -1.0, g.theta_ref_limit, false),
            inner: Inner::new(kind, g.k_pp, g.k_dp, &g.smc_pitch, g, false),
            theta_trim: trim.theta,
            delta_trim: trim.delta_s,
            theta_ref: trim.theta,
        }
    }

    /// Starts the reference filter at the present depth (no step at switch-on).
    pub fn reset_reference(&mut self, z: f64) {
        self.z_filter.reset(z);
    }

    /// The filtered depth reference, m.
    pub fn z_ref_filtered(&self) -> Option<f64> {
        self.z_filter.value()
    }

    /// Stern-plane command (each plane), rad.
    pub fn step(&mut self, z_ref: f64, z: f64, theta: f64, dt: f64) -> f64 {
        let zf = self.z_filter.step(z_ref, dt);
        self.theta_ref = self.outer.step(zf - z, self.theta_trim, dt);
        self.inner.step(self.theta_ref - theta, self.delta_trim, dt)
    }
}

/// Track-heading cascade: cross-track error -> psi_ref (PD or LOS) -> inner PD/SMC -> delta_r.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Heading {
    law: HeadingLaw,
    outer: Pd,
    inner: Inner,
    k_rff: f64,
    intercept_limit: f64,
    delta_trim: f64,
    /// Last heading reference, rad.
    pub psi_ref: f64,
}

impl Heading {
    pub fn new(kind: ControllerKind, g: &Gains, trim: &Trim) -> Self {
        Heading {
            law: g.heading_law,
            outer: Pd::new(g.k_py, g.k_dy, g.t_f_outer, -1.0, g.intercept_limit, false),
            inner: Inner::new(kind, g.k_ppsi, g.k_dpsi, &g.smc_yaw, g, true),
            k_rff: g.k_rff,
            intercept_limit: g.intercept_limit,
            delta_trim: trim.delta_r,
            psi_ref: 0.0,
        }
    }

    /// Rudder command (each rudder), rad.
    pub fn step(&mut self, track: &TrackReference, psi: f64, dt: f64) -> f64 {
        let offset = match self.law {
            HeadingLaw::CrossTrackPd => self.outer.step(track.cross_track, 0.0, dt),
            HeadingLaw::Los { lookahead } => {
                wrap_pi(los_heading(0.0, track.cross_track, lookahead))
                    .clamp(-self.intercept_limit, self.intercept_limit)
            }
        };
        self.psi_ref = wrap_pi(track.course + offset);
        let ff = self.delta_trim + self.k_rff * track.course_rate;
        self.inner.step(wrap_pi(self.psi_ref - psi), ff, dt)
    }
}

/// Speed: trim feed-forward n_trim(u_ref), recomputed only when u_ref changes, plus PD.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Speed {
    pd: Pd,
    design: Plant,
    cached: Option<(f64, f64)>,
}

impl Speed {
    pub fn new(g: &Gains, design: Plant) -> Self {
        Speed {
            pd: Pd::new(g.k_ps, g.k_ds, g.t_f, 1.0, g.rpm_limit, false),
            design,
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

/// Roll: PD on e_phi plus the fin command that cancels the propeller torque of the design model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Roll {
    pd: Pd,
}

impl Roll {
    pub fn new(g: &Gains) -> Self {
        Roll {
            pd: Pd::new(g.k_pphi, g.k_dphi, g.t_f, 1.0, 2.0 * g.fin_limit, true),
        }
    }

    pub fn step(&mut self, phi_ref: f64, phi: f64, feed_forward: f64, dt: f64) -> f64 {
        self.pd.step(wrap_pi(phi_ref - phi), feed_forward, dt)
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

/// The whole autopilot: owns every loop's state; one `step` per control period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Autopilot {
    pub kind: ControllerKind,
    pub gains: Gains,
    depth: DepthPitch,
    heading: Heading,
    speed: Speed,
    roll: Roll,
    /// Roll feed-forward coefficients of the design model: -K_prop(n) / (K_uudroll u|u|).
    b1: f64,
    b2: f64,
    b3: f64,
    k_roll: f64,
    /// Commands before the fin clamp of the last step (diagnostics).
    pub unclamped: [f64; 4],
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
            depth: DepthPitch::new(kind, &gains, &t),
            heading: Heading::new(kind, &gains, &t),
            speed: Speed::new(&gains, design.clone()),
            roll: Roll::new(&gains),
            b1: p.b1,
            b2: p.b2,
            b3: p.b3,
            k_roll: p.K_uudroll,
            unclamped: [0.0; 4],
        })
    }

    /// Starts the depth reference filter at the present depth.
    pub fn reset_depth_reference(&mut self, z: f64) {
        self.depth.reset_reference(z);
    }

    pub fn theta_ref(&self) -> f64 {
        self.depth.theta_ref
    }

    pub fn psi_ref(&self) -> f64 {
        self.heading.psi_ref
    }

    pub fn z_ref_filtered(&self) -> Option<f64> {
        self.depth.z_ref_filtered()
    }

    /// One control period: measurements from `y`, references `r`, period `dt` (s).
    pub fn step(&mut self, y: &Outputs, r: &References, dt: f64) -> Result<Controls, ModelError> {
        let (phi, theta, psi) = (y.euler[0], y.euler[1], y.euler[2]);
        // Speed through water U = |v_r|, as the trim defines it (u_r = U cos alpha cos beta).
        let u = y.nu_r[0];
        let n = self.speed.step(r.u, y.speed, dt)?;
        let ds = self.depth.step(r.z, y.position[2], theta, dt);
        let dr = self.heading.step(&r.track, psi, dt);
        // Fin roll command that cancels the propeller torque at the commanded n.
        let ns = n / 60.0;
        let k_prop = self.b1 * ns * ns.abs() + self.b2 * ns + self.b3;
        let uu = (u * u.abs()).max(0.25);
        let da_ff = -k_prop / (self.k_roll * uu);
        let da = self.roll.step(r.phi, phi, da_ff, dt);
        let g = &self.gains;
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
    //! The design of docs/autopilot-design.md, recomputed from the linearisation.
    use super::design::*;
    use super::*;
    use crate::linearize::{linearize, Linearization};
    use crate::params::{VehicleParams, KNOT_MPS};

    fn lin_4kn() -> Linearization {
        let plant = Plant::new(VehicleParams::default()).unwrap();
        let t = trim(&plant, 4.0 * KNOT_MPS).unwrap();
        linearize(&plant, &t)
    }

    /// The dominant complex pair and the remaining real pole.
    fn split(poles: &[nalgebra::Complex<f64>]) -> (nalgebra::Complex<f64>, f64) {
        let pair = *poles.iter().find(|p| p.im > 1e-9).expect("a complex pair");
        let real = poles
            .iter()
            .find(|p| p.im.abs() <= 1e-9)
            .expect("a real pole")
            .re;
        (pair, real)
    }

    #[test]
    fn the_open_loop_is_unstable_so_the_design_keeps_w_and_v() {
        let lin = lin_4kn();
        for plane in [Plane::Vertical, Plane::Horizontal] {
            let (a, _) = inner_block(&lin, plane);
            let ev = nalgebra::DMatrix::from_column_slice(3, 3, a.as_slice()).complex_eigenvalues();
            assert!(ev.iter().any(|p| p.re > 0.9), "{plane:?}: {ev:?}");
        }
    }

    #[test]
    fn inner_pd_gains_are_the_pole_placement() {
        let lin = lin_4kn();
        let g = Gains::default();
        for (plane, kp, kd) in [
            (Plane::Vertical, g.k_pp, g.k_dp),
            (Plane::Horizontal, g.k_ppsi, g.k_dpsi),
        ] {
            let d = place_inner(&lin, plane, 2.5, 0.8);
            assert!((d.kp - kp).abs() < 1e-4 * kp, "{plane:?} {d:?}");
            assert!((d.kd - kd).abs() < 1e-4 * kd, "{plane:?} {d:?}");
            let (pair, real) = split(&inner_poles(&lin, plane, kp, kd));
            assert!(
                (pair.norm() - 2.5).abs() < 1e-3,
                "{plane:?} omega {}",
                pair.norm()
            );
            assert!(
                (damping(&pair) - 0.8).abs() < 1e-3,
                "{plane:?} zeta {}",
                damping(&pair)
            );
            assert!(
                (real + d.third_pole).abs() < 1e-3 && real < -4.0,
                "{plane:?} {real}"
            );
        }
    }

    #[test]
    fn cascades_are_stable_and_damped() {
        let lin = lin_4kn();
        let g = Gains::default();
        let smc = |s: &SmcGains| (s.gamma3 * s.gamma2 / s.phi, s.gamma3 * s.gamma1 / s.phi);
        let (sp, sd) = smc(&g.smc_pitch);
        let (yp, yd) = smc(&g.smc_yaw);
        let cases = [
            (
                Plane::Vertical,
                OuterLaw::Pd {
                    kp: g.k_pd,
                    kd: g.k_dd,
                },
                g.k_pp,
                g.k_dp,
            ),
            (
                Plane::Vertical,
                OuterLaw::Pd {
                    kp: g.k_pd,
                    kd: g.k_dd,
                },
                sp,
                sd,
            ),
            (
                Plane::Horizontal,
                OuterLaw::Pd {
                    kp: g.k_py,
                    kd: g.k_dy,
                },
                g.k_ppsi,
                g.k_dpsi,
            ),
            (
                Plane::Horizontal,
                OuterLaw::Pd {
                    kp: g.k_py,
                    kd: g.k_dy,
                },
                yp,
                yd,
            ),
            (
                Plane::Horizontal,
                OuterLaw::Los { delta: 10.0 },
                g.k_ppsi,
                g.k_dpsi,
            ),
            (Plane::Horizontal, OuterLaw::Los { delta: 10.0 }, yp, yd),
        ];
        for (plane, outer, kp, kd) in cases {
            let poles = cascade_poles(&lin, plane, outer, kp, kd, g.t_f_outer, g.t_f);
            let zmin = poles.iter().map(damping).fold(f64::INFINITY, f64::min);
            let slowest = poles.iter().map(|p| -p.re).fold(f64::INFINITY, f64::min);
            assert!(zmin >= 0.5, "{plane:?} {outer:?} damping {zmin}: {poles:?}");
            assert!(slowest > 0.19, "{plane:?} {outer:?} slowest {slowest}");
        }
    }

    #[test]
    fn smc_boundary_layer_is_a_stable_high_gain_loop() {
        let lin = lin_4kn();
        let g = Gains::default();
        for (plane, s, kd_pd) in [
            (Plane::Vertical, g.smc_pitch, g.k_dp),
            (Plane::Horizontal, g.smc_yaw, g.k_dpsi),
        ] {
            let (kp, kd) = (s.gamma3 * s.gamma2 / s.phi, s.gamma3 * s.gamma1 / s.phi);
            assert!(
                kd > 2.0 * kd_pd,
                "the layer is at least twice as stiff as the PD"
            );
            let poles = inner_poles(&lin, plane, kp, kd);
            assert!(poles.iter().all(|p| p.re < -1.5), "{plane:?} {poles:?}");
            assert!(s.gamma3 <= g.fin_limit + 1e-15);
        }
    }

    #[test]
    fn feed_forwards_and_slow_loops() {
        let lin = lin_4kn();
        let g = Gains::default();
        assert!((rudder_per_yaw_rate(&lin) - g.k_rff).abs() < 1e-5);
        assert!((speed_pole(&lin, g.k_ps, g.k_ds) - 0.5).abs() < 1e-3);
        let (kd, omega) = place_roll(&lin, g.kappa, g.k_pphi, 0.7);
        assert!((kd - g.k_dphi).abs() < 1e-5, "{kd}");
        let poles = roll_poles(&lin, g.kappa, g.k_pphi, g.k_dphi);
        for p in &poles {
            assert!(
                (p.norm() - omega).abs() < 1e-3 && (damping(p) - 0.7).abs() < 1e-3,
                "{p}"
            );
        }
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
        let mut ap = Autopilot::new(
            ControllerKind::Conventional,
            Gains::default(),
            &plant,
            t.speed,
        )
        .unwrap();
        let mut y =
            crate::sim::Outputs::of(&t.state([0.0, 0.0, 60.0], 0.0), &Default::default(), 0.0);
        y.euler[0] = 0.0; // roll already nulled
        ap.reset_depth_reference(60.0);
        let r = References {
            z: 60.0,
            u: t.speed,
            phi: 0.0,
            track: TrackReference::default(),
        };
        let c = ap.step(&y, &r, 0.01).unwrap();
        assert!((c.n_rpm - t.n_rpm).abs() < 1e-6);
        assert!(((c.delta_s1 + c.delta_s2) / 2.0 - t.delta_s).abs() < 1e-9);
        assert!(((c.delta_r1 + c.delta_r2) / 2.0 - t.delta_r).abs() < 1e-9);
    }
}
