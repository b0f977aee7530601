//! The 6-DOF dynamics: M nu_r' = tau_rb + tau_hydro + tau_hs + tau_act (paper eq. `evectoc`).
//!
//! The state's velocities are relative to the water (MODEL.md 1). The order of the
//! computation follows the physics: relative velocity -> actuator saturation -> propeller ->
//! fins -> hydrodynamics (paper eqs. `force_equations`, `moment_equations`) -> hydrostatics
//! (MODEL.md 5) -> rigid-body terms (MODEL.md 4) -> solve with the constant mass matrix. In
//! production the sums and the solve are one product with M^-1 C, formed once per plant
//! (`regressor`); the term-by-term form above is kept as the tests' oracle.
//!
//! Two state layouts share that core:
//! - [`State`] (13): [x y z | q_w q_x q_y q_z | u_r v_r w_r p q r], attitude as a unit
//!   quaternion, used for simulation (no singularity at +-90 deg pitch);
//! - [`EulerState`] (12): [x y z | phi theta psi | u_r v_r w_r p q r], used for trim and
//!   linearisation, where the paper's subsystems are written in Euler angles.

use nalgebra::{Matrix3, Matrix6, SVector, Vector3, Vector4, Vector6};
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::hull::{Hull, Immersion};
use crate::kinematics::{
    euler_rate_matrix, quaternion_rate_split, rotation_from_quaternion, rotation_zyx,
};
use crate::params::VehicleParams;
use wide::f64x2;

use regressor::{hydrostatic_acceleration, pairs_of, Folded, Pairs, Regressor};

mod regressor;

/// Simulation state: position (m, NED), attitude quaternion (w, x, y, z), nu_r (m/s, rad/s).
pub type State = SVector<f64, 13>;
/// Trim/linearisation state: position (m), Euler angles (rad), nu_r (m/s, rad/s).
pub type EulerState = SVector<f64, 12>;

/// Index of u_r in both state layouts' velocity block start.
pub const NU_START_QUAT: usize = 7;
pub const NU_START_EULER: usize = 6;

/// Actuator commands: fins in rad (signs as the coefficients of table tfc define them),
/// propeller in rpm.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Controls {
    /// Propeller speed, rpm.
    pub n_rpm: f64,
    /// Port stern plane, rad.
    pub delta_s1: f64,
    /// Starboard stern plane, rad.
    pub delta_s2: f64,
    /// Upper rudder, rad.
    pub delta_r1: f64,
    /// Lower rudder, rad.
    pub delta_r2: f64,
}

/// Which commands a clamp changed (for a one-time warning in the FMU).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ClampReport {
    pub rpm: bool,
    pub fins: bool,
}

impl Controls {
    /// The commands limited to |delta| <= fin_limit and |n| <= rpm_limit (MODEL.md 6).
    pub fn clamped(&self, p: &VehicleParams) -> (Controls, ClampReport) {
        let c = self.within_limits(p);
        let report = ClampReport {
            rpm: c.n_rpm != self.n_rpm,
            fins: c.delta_s1 != self.delta_s1
                || c.delta_s2 != self.delta_s2
                || c.delta_r1 != self.delta_r1
                || c.delta_r2 != self.delta_r2,
        };
        (c, report)
    }

    /// [`Controls::clamped`] without the report: what a lone [`Plant::derivative`] needs,
    /// inlined there, so that it neither builds a report it drops nor goes through memory.
    #[inline(always)]
    fn within_limits(&self, p: &VehicleParams) -> Controls {
        // `f64::clamp`'s steps without its check that -limit <= limit (the parameters'
        // validation makes both limits positive): the same value for every x, NaN included.
        let clamp = |x: f64, limit: f64| {
            let x = if x < -limit { -limit } else { x };
            if x > limit {
                limit
            } else {
                x
            }
        };
        let fin = |d: f64| clamp(d, p.fin_limit);
        Controls {
            n_rpm: clamp(self.n_rpm, p.rpm_limit),
            delta_s1: fin(self.delta_s1),
            delta_s2: fin(self.delta_s2),
            delta_r1: fin(self.delta_r1),
            delta_r2: fin(self.delta_r2),
        }
    }

    /// The commands as a vector [n_rpm, ds1, ds2, dr1, dr2] (linearisation's input order).
    pub fn to_vector(&self) -> SVector<f64, 5> {
        SVector::<f64, 5>::new(
            self.n_rpm,
            self.delta_s1,
            self.delta_s2,
            self.delta_r1,
            self.delta_r2,
        )
    }

    pub fn from_vector(v: &SVector<f64, 5>) -> Controls {
        Controls {
            n_rpm: v[0],
            delta_s1: v[1],
            delta_s2: v[2],
            delta_r1: v[3],
            delta_r2: v[4],
        }
    }
}

/// Builds the constant 6x6 mass matrix M = M_RB + M_A (paper eq. `ematrix`, with y_g kept).
#[rustfmt::skip]
pub fn mass_matrix(p: &VehicleParams) -> Matrix6<f64> {
    let m = p.m;
    Matrix6::from_row_slice(&[
        m - p.X_udot, 0.0, 0.0, 0.0, m * p.z_g, -m * p.y_g,
        0.0, m - p.Y_vdot, 0.0, -m * p.z_g, 0.0, m * p.x_g - p.Y_rdot,
        0.0, 0.0, m - p.Z_wdot, m * p.y_g, -m * p.x_g - p.Z_qdot, 0.0,
        0.0, -m * p.z_g, m * p.y_g, p.Ixx - p.K_pdot, 0.0, 0.0,
        m * p.z_g, 0.0, -m * p.x_g - p.M_wdot, 0.0, p.Iyy - p.M_qdot, 0.0,
        -m * p.y_g, m * p.x_g - p.N_vdot, 0.0, 0.0, 0.0, p.Izz - p.N_rdot,
    ])
}

/// The vehicle: its parameters and the mass matrix, factored once per parameter set.
/// Serialised as its parameters; deserialising factors the matrix again.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "VehicleParams", into = "VehicleParams")]
pub struct Plant {
    params: VehicleParams,
    /// M^-1, from an LU factorisation at construction.
    mass_inverse: Matrix6<f64>,
    /// M^-1 times the coefficients of the force sums: a deep-water acceleration is the
    /// features and one dense product.
    regressor: Regressor,
    /// The hull's stations for the free surface (MODEL.md 12).
    hull: Hull,
    /// CB depth (m) below which nothing can be out of the water; -inf with the surface off.
    surface_clear_depth: f64,
    /// CB depth (m) above which the seabed cannot be touched; +inf without a seabed.
    seabed_clear_depth: f64,
}

/// Weight and buoyancy as the force sums use them: W - B (N) and the moment arms' weights
/// x_g W - x_b B, y_g W - y_b B, z_g W - z_b B (N m), for the buoyancy B at the CB given.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Hydrostatics {
    net_weight: f64,
    xw: f64,
    yw: f64,
    zw: f64,
}

impl Hydrostatics {
    fn of(p: &VehicleParams, b_n: f64, cb: [f64; 3]) -> Hydrostatics {
        let w_n = p.weight();
        Hydrostatics {
            net_weight: w_n - b_n,
            xw: p.x_g * w_n - cb[0] * b_n,
            yw: p.y_g * w_n - cb[1] * b_n,
            zw: p.z_g * w_n - cb[2] * b_n,
        }
    }

    /// The fully submerged hull's: buoyancy B at the CB of the parameters.
    fn deep(p: &VehicleParams) -> Hydrostatics {
        Hydrostatics::of(p, p.B, [p.x_b, p.y_b, p.z_b])
    }
}

/// The commands' share of the force sums that does not depend on the motion: the fin
/// deflections as the fin terms combine them (rad) and, for the paper's propeller, its thrust
/// (N) and torque (N m). Over the four stages of an RK4 step they stay the same.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Actuators {
    n_rpm: f64,
    /// The propeller's immersion (0..1).
    prop: f64,
    /// Thrust and torque when they depend on n alone (prop_model 0), already immersed.
    fixed_prop: Option<(f64, f64)>,
    delta_s: f64,
    delta_r: f64,
    delta_roll: f64,
    /// Mean immersion of the four fins.
    fin_wet: f64,
}

/// Commands inside the limits, with their deep-water forces worked out once
/// ([`Plant::hold`]): what an integrator passes to [`Plant::derivative_held`] in every stage
/// of a step, instead of working the propeller and fin sums out four times. The fin products
/// u|u| delta are folded into one per-step column of u|u|, a fixed propeller into a constant
/// acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldCommands {
    controls: Controls,
    deep: Actuators,
    /// `deep` folded into the regressor's columns.
    folded: Folded,
}

impl HeldCommands {
    /// The commands held.
    pub fn controls(&self) -> &Controls {
        &self.controls
    }
}

impl Plant {
    /// Validates the parameters and factors the mass matrix.
    pub fn new(params: VehicleParams) -> Result<Plant, ModelError> {
        params.validate()?;
        let mass = mass_matrix(&params);
        // Kinetic energy 1/2 nu^T M nu must be positive for every motion: the symmetric part
        // of M has to be positive definite, or the vehicle could accelerate for free.
        if ((mass + mass.transpose()) * 0.5).cholesky().is_none() {
            return Err(ModelError::invalid(
                "mass matrix",
                "not positive definite: check m, x_g, y_g, z_g, the inertias and the added masses",
            ));
        }
        let lu = mass.lu();
        let inverse = lu
            .try_inverse()
            .filter(|inv| inv.iter().all(|v| v.is_finite()))
            .ok_or_else(|| {
                ModelError::invalid(
                    "mass matrix",
                    "singular: check m, x_g, z_g and the added masses",
                )
            })?;
        // A nearly singular matrix passes try_inverse but makes every step meaningless.
        let condition = mass.norm() * inverse.norm();
        if condition > 1e12 {
            return Err(ModelError::invalid(
                "mass matrix",
                format!("nearly singular (condition number {condition:.3e})"),
            ));
        }
        let hull = Hull::myring();
        let surface_clear_depth = if params.free_surface != 0.0 {
            hull.clear_depth()
        } else {
            f64::NEG_INFINITY
        };
        // No point of the vehicle is farther than the clear depth from the CB.
        let seabed_clear_depth = if params.water_depth > 0.0 {
            params.water_depth - hull.clear_depth()
        } else {
            f64::INFINITY
        };
        let regressor = Regressor::new(&params, &inverse, &Hydrostatics::deep(&params));
        Ok(Plant {
            params,
            mass_inverse: inverse,
            regressor,
            hull,
            surface_clear_depth,
            seabed_clear_depth,
        })
    }

    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// nu_r' for relative velocities `nu_r` (m/s, rad/s), the gravity direction in body axes
    /// `down` (third row of R: [-sin theta, cos theta sin phi, cos theta cos phi]) and the
    /// commands (clamped here, so no caller can exceed the limits).
    pub fn acceleration(
        &self,
        nu_r: &Vector6<f64>,
        down: &Vector3<f64>,
        controls: &Controls,
    ) -> Vector6<f64> {
        let (c, _) = controls.clamped(&self.params);
        self.acceleration_unclamped(nu_r, down, &c)
    }

    /// [`Plant::acceleration`] without the actuator limits: trim and linearisation need the
    /// smooth model, and report infeasible commands themselves.
    pub fn acceleration_unclamped(
        &self,
        nu_r: &Vector6<f64>,
        down: &Vector3<f64>,
        c: &Controls,
    ) -> Vector6<f64> {
        // Deep water: the constant factors fold away, so this is the model of MODEL.md 1-8
        // operation for operation.
        let act = self.actuators(c, [1.0; 4], 1.0);
        let h = self.regressor.deep_hydrostatic_acceleration(down);
        self.acceleration_core(nu_r, &act, &h)
    }

    /// [`Plant::acceleration_unclamped`] with the vehicle partly out of the water
    /// (MODEL.md 12): buoyancy B V_sub/V_hull at the submerged centroid, each fin's and the
    /// propeller's force scaled by its immersion.
    pub fn acceleration_immersed(
        &self,
        nu_r: &Vector6<f64>,
        down: &Vector3<f64>,
        c: &Controls,
        wet: &Immersion,
    ) -> Vector6<f64> {
        let p = &self.params;
        let cb = [
            p.x_b + wet.cb_shift_m[0],
            p.y_b + wet.cb_shift_m[1],
            p.z_b + wet.cb_shift_m[2],
        ];
        let b_n = p.B * wet.volume_fraction;
        let act = self.actuators(c, wet.fins, wet.propeller);
        let hs = Hydrostatics::of(p, b_n, cb);
        // With the hull under water (only fins or propeller out), the deep columns: the same
        // bits as the deep-water model, so the hydrostatics do not step at the fins' waterline.
        let h = if hs == Hydrostatics::deep(p) {
            self.regressor.deep_hydrostatic_acceleration(down)
        } else {
            let h = hydrostatic_acceleration(&self.mass_inverse, &hs, down);
            pairs_of(&h)
        };
        self.acceleration_core(nu_r, &act, &h)
    }

    /// The commands' motion-independent share of the force sums with the fin immersions
    /// [s1, s2, r1, r2] and the propeller immersion `prop`.
    #[inline(always)]
    fn actuators(&self, c: &Controls, fins: [f64; 4], prop: f64) -> Actuators {
        let par = &self.params;
        let fixed_prop = (par.prop_model == 0.0).then(|| {
            let n = c.n_rpm / 60.0;
            (
                par.propeller_thrust(n) * prop,
                par.propeller_torque(n) * prop,
            )
        });
        // Fins: lift ~ u_r|u_r| (MODEL.md 6; the paper's u^2 would not reverse when
        // backing). The pair factor is 1 for the paper's sum and 1/2 for the mean (MODEL.md
        // 12); x * 1.0 is exact, so the paper's form is unchanged bit for bit.
        let pair = if par.fin_pair_mean != 0.0 { 0.5 } else { 1.0 };
        let (ds1, ds2) = (c.delta_s1 * fins[0], c.delta_s2 * fins[1]);
        let (dr1, dr2) = (c.delta_r1 * fins[2], c.delta_r2 * fins[3]);
        Actuators {
            n_rpm: c.n_rpm,
            prop,
            fixed_prop,
            delta_s: (ds1 + ds2) * pair,
            delta_r: (dr1 + dr2) * pair,
            delta_roll: ((ds1 - ds2) + (dr1 - dr2)) * pair,
            fin_wet: (fins[0] + fins[1] + fins[2] + fins[3]) * 0.25,
        }
    }

    /// Commands inside the limits held over a step, their deep-water forces worked out once.
    #[inline]
    pub fn hold(&self, within_limits: &Controls) -> HeldCommands {
        let deep = self.actuators(within_limits, [1.0; 4], 1.0);
        HeldCommands {
            controls: *within_limits,
            deep,
            folded: self.regressor.fold(&deep),
        }
    }

    /// The accelerations for the commands' share `act` and the hydrostatic accelerations `h`
    /// (M^-1 tau_hs): the force sums of [`Plant::acceleration_reference`] in regressor form.
    #[inline(always)]
    fn acceleration_core(&self, nu_r: &Vector6<f64>, act: &Actuators, h: &Pairs) -> Vector6<f64> {
        self.acceleration_folded(nu_r, act, &self.regressor.fold(act), h)
    }

    /// [`Plant::acceleration_core`] with the commands `act` already folded into `folded`.
    #[inline(always)]
    fn acceleration_folded(
        &self,
        nu_r: &Vector6<f64>,
        act: &Actuators,
        folded: &Folded,
        h: &Pairs,
    ) -> Vector6<f64> {
        // A fixed propeller is in `folded`; one that depends on the surge speed is not. Two
        // copies of the product: with one, the branch inside it cost the paper's plant ~30
        // instructions per call in spills.
        match act.fixed_prop {
            Some(_) => self.regressor.apply(folded, nu_r, act.fin_wet, None, h),
            None => {
                let (x_prop, k_prop) = self.propeller(act.n_rpm, nu_r[0]);
                let prop = (x_prop * act.prop, k_prop * act.prop);
                self.regressor
                    .apply(folded, nu_r, act.fin_wet, Some(prop), h)
            }
        }
    }

    /// Thrust (N) and torque (N m) of the propeller at surge speed `u` (m/s), immersed: the
    /// oracle's (the regressor form takes a fixed propeller from its folded columns).
    #[cfg(test)]
    fn propeller_share(&self, act: &Actuators, u: f64) -> (f64, f64) {
        match act.fixed_prop {
            Some(fixed) => fixed,
            None => {
                let (x_prop, k_prop) = self.propeller(act.n_rpm, u);
                (x_prop * act.prop, k_prop * act.prop)
            }
        }
    }

    /// The force sums with the commands' share `act` and the hydrostatic weights `hs`, term
    /// by term as the paper writes them, then M^-1: the tests' oracle for the regressor form.
    ///
    /// Named as in Fossen's book: relative velocities u, v, w and rates p, q, r (`par` the
    /// parameter set), the generalised forces X, Y, Z (N) and moments K, M, N (N m).
    #[cfg(test)]
    #[allow(non_snake_case)]
    fn acceleration_reference(
        &self,
        nu_r: &Vector6<f64>,
        down: &Vector3<f64>,
        act: &Actuators,
        hs: &Hydrostatics,
    ) -> Vector6<f64> {
        let par = &self.params;
        let (u, v, w, p, q, r) = (nu_r[0], nu_r[1], nu_r[2], nu_r[3], nu_r[4], nu_r[5]);
        let m = par.m;
        let (x_g, y_g, z_g) = (par.x_g, par.y_g, par.z_g);

        let (x_prop, k_prop) = self.propeller_share(act, u);

        let uu = u * u.abs();
        let (delta_s, delta_r, delta_roll) = (act.delta_s, act.delta_r, act.delta_roll);
        // Fin roll damping K_up u_r p (MODEL.md 12), lost with the fins' mean immersion.
        let k_fin_damping = par.K_up * u * p * act.fin_wet;

        // Hydrostatics (MODEL.md 5, derived from first principles; the paper's eq. ehs has
        // sign errors in K and N).
        let (s_th_neg, cth_sphi, cth_cphi) = (down[0], down[1], down[2]);
        let (xw, yw, zw) = (hs.xw, hs.yw, hs.zw);
        let x_hs = hs.net_weight * s_th_neg;
        let y_hs = hs.net_weight * cth_sphi;
        let z_hs = hs.net_weight * cth_cphi;
        let k_hs = yw * cth_cphi - zw * cth_sphi;
        let m_hs = zw * s_th_neg - xw * cth_cphi;
        let n_hs = xw * cth_sphi - yw * s_th_neg;

        // Hydrodynamic sums (paper eqs. force_equations, moment_equations; MODEL.md 3: odd
        // cross-flow terms x|x|, even X_qq q^2 and X_rr r^2), added-mass terms moved left.
        let X = x_hs
            + par.X_uu * uu
            + par.X_wq * w * q
            + par.X_qq * q * q
            + par.X_vr * v * r
            + par.X_rr * r * r
            + x_prop;
        let Y = y_hs
            + par.Y_vv * v * v.abs()
            + par.Y_rr * r * r.abs()
            + par.Y_ur * u * r
            + par.Y_wp * w * p
            + par.Y_pq * p * q
            + par.Y_uv * u * v
            + par.Y_uudr * uu * delta_r;
        let Z = z_hs
            + par.Z_ww * w * w.abs()
            + par.Z_qq * q * q.abs()
            + par.Z_uq * u * q
            + par.Z_vp * v * p
            + par.Z_rp * r * p
            + par.Z_uw * u * w
            + par.Z_uuds * uu * delta_s;
        // K_up is 0 in the paper: the added term is +-0 and leaves the sum's bits as they were.
        let K = k_hs
            + par.K_pp * p * p.abs()
            + k_prop
            + par.K_uudroll * uu * delta_roll
            + k_fin_damping;
        let M = m_hs
            + par.M_ww * w * w.abs()
            + par.M_qq * q * q.abs()
            + par.M_uq * u * q
            + par.M_vp * v * p
            + par.M_rp * r * p
            + par.M_uw * u * w
            + par.M_uuds * uu * delta_s;
        let N = n_hs
            + par.N_vv * v * v.abs()
            + par.N_rr * r * r.abs()
            + par.N_ur * u * r
            + par.N_wp * w * p
            + par.N_pq * p * q
            + par.N_uv * u * v
            + par.N_uudr * uu * delta_r;

        // Rigid-body velocity terms of MODEL.md 4 (standard Newton-Euler form; the paper's
        // eq. e6dof1 X line has typos), with the acceleration terms in the mass matrix.
        let (izz_iyy, ixx_izz, iyy_ixx) = (par.Izz - par.Iyy, par.Ixx - par.Izz, par.Iyy - par.Ixx);
        let rb = Vector6::new(
            m * (-v * r + w * q - x_g * (q * q + r * r) + y_g * p * q + z_g * p * r),
            m * (-w * p + u * r - y_g * (r * r + p * p) + z_g * q * r + x_g * q * p),
            m * (-u * q + v * p - z_g * (p * p + q * q) + x_g * r * p + y_g * r * q),
            izz_iyy * q * r + m * (y_g * (-u * q + v * p) - z_g * (-w * p + u * r)),
            ixx_izz * r * p + m * (z_g * (-v * r + w * q) - x_g * (-u * q + v * p)),
            iyy_ixx * p * q + m * (x_g * (-w * p + u * r) - y_g * (-v * r + w * q)),
        );
        self.mass_inverse * (Vector6::new(X, Y, Z, K, M, N) - rb)
    }

    /// Propeller thrust along body x (N, as the hull feels it) and torque on the vehicle about
    /// body x (N m) for `n_rpm` and the surge speed through the water `u_r` (m/s), fully
    /// submerged.
    ///
    /// - `prop_model` 0 (default): the paper's eqs. exprop, ekprop, T = a1 n|n| + a2 n + a3,
    ///   K = b1 n|n| + b2 n + b3 (MODEL.md 6: n|n| so reverse thrust is reverse).
    /// - `prop_model` 1 (MODEL.md 12): open-water curves, linear in the advance ratio
    ///   J = u_a / (n D), u_a = (1 - w) u_r (Fossen's remus100 after Allen et al. 2000):
    ///   T = rho n^2 D^4 (K_T0 + K_TJ J), Q = rho n^2 D^5 (K_Q0 + K_QJ J), written as
    ///   rho D^4 (K_T0 n^2 + K_TJ u_a n / D) so that n = 0 needs no division. The hull feels
    ///   (1 - t) T. u_a is taken >= 0 (the fit covers J in [0, 0.66]). Astern (n < 0) the
    ///   thrust is prop_reverse rho D^4 K_T0 n|n| and the torque rho D^5 K_Q0 n|n|. The torque
    ///   on the vehicle is -Q sign(n): the same hand as the paper's b1 < 0 (phi < 0 at trim).
    #[inline(always)]
    pub fn propeller(&self, n_rpm: f64, u_r: f64) -> (f64, f64) {
        let p = &self.params;
        let n = n_rpm / 60.0;
        if p.prop_model == 0.0 {
            return (p.propeller_thrust(n), p.propeller_torque(n));
        }
        let d = p.prop_D;
        let d4 = p.rho * d * d * d * d;
        let nn = n * n.abs();
        if n > 0.0 {
            let ua_over_d = (1.0 - p.prop_wake) * u_r.max(0.0) / d;
            let thrust = d4 * (p.K_T0 * nn + p.K_TJ * ua_over_d * n);
            let torque = d4 * d * (p.K_Q0 * nn + p.K_QJ * ua_over_d * n);
            ((1.0 - p.prop_thrust_deduction) * thrust, -torque)
        } else {
            let thrust = p.prop_reverse * d4 * p.K_T0 * nn;
            let torque = d4 * d * p.K_Q0 * nn;
            ((1.0 - p.prop_thrust_deduction) * thrust, -torque)
        }
    }

    /// Shaft power, W: 2 pi n Q with Q the shaft torque (the reaction of the torque on the
    /// vehicle, [`Plant::propeller`]), scaled by the propeller's immersion `prop` (0..1).
    /// Positive when the motor drives the propeller; negative if the flow drives it (J past
    /// the curve's zero of K_Q).
    pub fn shaft_power(&self, n_rpm: f64, u_r: f64, prop: f64) -> f64 {
        let (_, torque_on_vehicle) = self.propeller(n_rpm, u_r);
        -2.0 * std::f64::consts::PI * (n_rpm / 60.0) * torque_on_vehicle * prop
    }

    /// Propeller thrust as the hull feels it, N, fully submerged (tow power = thrust * u_r).
    pub fn thrust(&self, n_rpm: f64, u_r: f64) -> f64 {
        self.propeller(n_rpm, u_r).0
    }

    /// The accelerations with the CB at `depth_m` (NED z, m): deep-water model unless part
    /// of the vehicle can be out of the water (one comparison on the deep-water path).
    #[inline]
    pub fn acceleration_at_depth(
        &self,
        depth_m: f64,
        nu_r: &Vector6<f64>,
        down: &Vector3<f64>,
        c: &Controls,
    ) -> Vector6<f64> {
        self.acceleration_held(depth_m, nu_r, down, &self.hold(c))
    }

    /// [`Plant::acceleration_at_depth`] for commands held over a step.
    #[inline(always)]
    fn acceleration_held(
        &self,
        depth_m: f64,
        nu_r: &Vector6<f64>,
        down: &Vector3<f64>,
        held: &HeldCommands,
    ) -> Vector6<f64> {
        if self.is_deep(depth_m) {
            let h = self.regressor.deep_hydrostatic_acceleration(down);
            return self.acceleration_folded(nu_r, &held.deep, &held.folded, &h);
        }
        self.acceleration_near_boundary(depth_m, nu_r, down, held)
    }

    /// Whether neither the surface nor the seabed can be reached with the CB at `depth_m`
    /// (NED z, m): the deep-water model holds whatever the attitude.
    #[inline(always)]
    fn is_deep(&self, depth_m: f64) -> bool {
        depth_m > self.surface_clear_depth && depth_m < self.seabed_clear_depth
    }

    /// [`Plant::acceleration_near_boundary`] for the velocities and the depth of `state`,
    /// read here rather than by the caller: the call needs them in memory, and the copy made
    /// for it on the deep-water path read the state with 16-byte loads that straddle the
    /// integrator's 16-byte stores (see [`Plant::derivative_held`]).
    #[inline(never)]
    fn state_near_boundary(
        &self,
        state: &State,
        down: &Vector3<f64>,
        held: &HeldCommands,
    ) -> Vector6<f64> {
        let nu_r = state.fixed_rows::<6>(NU_START_QUAT).into_owned();
        self.acceleration_near_boundary(state[2], &nu_r, down, held)
    }

    /// [`Plant::acceleration_held`] where the surface or the seabed may be reached. Kept out
    /// of line: inlined, its live values crowd the registers of the deep-water path (the
    /// compiler spilled them there), and this path's station quadrature costs far more than
    /// a call anyway.
    #[inline(never)]
    fn acceleration_near_boundary(
        &self,
        depth_m: f64,
        nu_r: &Vector6<f64>,
        down: &Vector3<f64>,
        held: &HeldCommands,
    ) -> Vector6<f64> {
        let c = &held.controls;
        let wet = self.immersion(depth_m, down);
        let acc = if wet.is_full() {
            self.acceleration_unclamped(nu_r, down, c)
        } else {
            self.acceleration_immersed(nu_r, down, c, &wet)
        };
        if depth_m < self.seabed_clear_depth {
            return acc;
        }
        match self
            .hull
            .seabed_contact(depth_m, self.params.water_depth, down, nu_r)
        {
            Some(tau) => acc + self.mass_inverse * tau,
            None => acc,
        }
    }

    /// Whether the seabed is out of reach with the CB at `depth_m` (always true without a
    /// seabed): [`Plant::touches_seabed`] is then false whatever the attitude.
    #[inline]
    pub fn clear_of_seabed(&self, depth_m: f64) -> bool {
        depth_m < self.seabed_clear_depth
    }

    /// Whether the hull touches the seabed (MODEL.md 12) at CB depth `depth_m`.
    pub fn touches_seabed(&self, depth_m: f64, down: &Vector3<f64>) -> bool {
        depth_m >= self.seabed_clear_depth
            && self
                .hull
                .seabed_contact(depth_m, self.params.water_depth, down, &Vector6::zeros())
                .is_some()
    }

    /// Height of the hull's bottom above the seabed, m: water_depth - z - d/2 (MODEL.md 12);
    /// -1 when there is no seabed (water_depth = 0).
    pub fn altitude(&self, depth_m: f64) -> f64 {
        if self.params.water_depth > 0.0 {
            self.params.water_depth - depth_m - crate::hull::myring::D / 2.0
        } else {
            -1.0
        }
    }

    /// Immersion of hull, fins and propeller for the CB at `depth_m` (NED z, m) and the down
    /// axis in body axes (MODEL.md 12); [`Immersion::FULL`] with the free surface off.
    pub fn immersion(&self, depth_m: f64, down: &Vector3<f64>) -> Immersion {
        if depth_m > self.surface_clear_depth {
            Immersion::FULL
        } else {
            self.hull.immersion(depth_m, down)
        }
    }

    /// [`Immersion::propeller`] of [`Plant::immersion`] alone, without the hull's stations.
    pub fn propeller_immersion(&self, depth_m: f64, down: &Vector3<f64>) -> f64 {
        if depth_m > self.surface_clear_depth {
            1.0
        } else {
            self.hull.propeller_immersion(depth_m, down)
        }
    }

    /// Whether nothing of the vehicle can be out of the water with the CB at `depth_m` (always
    /// true with the free surface off): the immersion is then [`Immersion::FULL`] without
    /// looking at the attitude.
    #[inline]
    pub fn clear_of_surface(&self, depth_m: f64) -> bool {
        depth_m > self.surface_clear_depth
    }

    /// The hull's station model (MODEL.md 12).
    pub fn hull(&self) -> &Hull {
        &self.hull
    }

    /// Derivative of the quaternion state for commands and an NED current (m/s), constant
    /// over the step (MODEL.md 7).
    pub fn derivative(
        &self,
        state: &State,
        controls: &Controls,
        current_ned: &Vector3<f64>,
    ) -> State {
        // Clamp, hold and core in one body: through `clamped` and
        // `derivative_within_limits` the call paid two calls, the report and the commands'
        // copies on the stack.
        let within = controls.within_limits(&self.params);
        self.derivative_core(state, &self.hold(&within), current_ned)
    }

    /// [`Plant::derivative`] for commands already inside the limits: an integrator clamps
    /// once per step instead of once per stage.
    pub fn derivative_within_limits(
        &self,
        state: &State,
        controls: &Controls,
        current_ned: &Vector3<f64>,
    ) -> State {
        // The core inlined with the hold: the folded columns stay in registers instead of
        // going through a HeldCommands in memory.
        self.derivative_core(state, &self.hold(controls), current_ned)
    }

    /// [`Plant::derivative_within_limits`] for commands held over a step ([`Plant::hold`]):
    /// what an integrator calls in each stage. The same numbers bit for bit.
    ///
    /// The result is written as the pairs (0, 1), (2, 3), ... (10, 11) and entry 12, each
    /// with one store: the pairs the integrator's vector arithmetic reads it in. A 16-byte
    /// load that straddles two stores cannot take its data from the store buffer and waits
    /// for the stores to reach the cache (~12 cycles more), and the derivative's own pairs
    /// (the quaternion rate from entry 3, the accelerations from 7) straddled five of the
    /// integrator's seven loads, on the critical path of every stage.
    pub fn derivative_held(
        &self,
        state: &State,
        held: &HeldCommands,
        current_ned: &Vector3<f64>,
    ) -> State {
        self.derivative_core(state, held, current_ned)
    }

    #[inline(always)]
    fn derivative_core(
        &self,
        state: &State,
        held: &HeldCommands,
        current_ned: &Vector3<f64>,
    ) -> State {
        let z = state[2];
        let quat = Vector4::new(state[3], state[4], state[5], state[6]);
        let rot = rotation_from_quaternion(&quat);
        let nu_r = state.fixed_rows::<6>(NU_START_QUAT).into_owned();
        let pos_rate = rot * nu_r.fixed_rows::<3>(0);
        let omega = nu_r.fixed_rows::<3>(3).into_owned();
        let (quat_terms, quat_correction) = quaternion_rate_split(&quat, &omega);
        let down = down_in_body(&rot);
        let acc = if self.is_deep(z) {
            let h = self.regressor.deep_hydrostatic_acceleration(&down);
            self.acceleration_folded(&nu_r, &held.deep, &held.folded, &h)
        } else {
            self.state_near_boundary(state, &down, held)
        };
        // Stored as the pairs (0, 1), (2, 3), ... (10, 11) and entry 12 (see
        // [`Plant::derivative_held`]). The rates' own pairs start at odd entries (3 and 7):
        // the last additions of the position and quaternion rates are made in the stored
        // pairs, and entry 7 with a -0.0 beside the quaternion rate's last (x + -0.0 is x),
        // so that these pairs are sums, not lanes the compiler stores one by one.
        let ([wx, yz], [cwx, cyz]) = (quat_terms, quat_correction);
        let (wx, yz, cwx, cyz) = (wx.to_array(), yz.to_array(), cwx.to_array(), cyz.to_array());
        let pair = |a: f64, b: f64| f64x2::new([a, b]);
        let rates = [
            pair(pos_rate[0], pos_rate[1]) + pair(current_ned[0], current_ned[1]),
            pair(pos_rate[2], wx[0]) + pair(current_ned[2], cwx[0]),
            pair(wx[1], yz[0]) + pair(cwx[1], cyz[0]),
            pair(yz[1], acc[0]) + pair(cyz[1], -0.0),
            pair(acc[1], acc[2]),
            pair(acc[3], acc[4]),
        ];
        let mut d = State::zeros();
        let out = d.as_mut_slice();
        for (k, rate) in rates.iter().enumerate() {
            out[2 * k..2 * k + 2].copy_from_slice(&rate.to_array());
        }
        out[12] = acc[5];
        d
    }

    /// Derivative of the Euler state (for trim and linearisation) in deep water, commands
    /// used as given (unclamped). `None` at the Euler singularity theta = +-90 deg.
    pub fn derivative_euler(
        &self,
        state: &EulerState,
        controls: &Controls,
        current_ned: &Vector3<f64>,
    ) -> Option<EulerState> {
        let (phi, theta, psi) = (state[3], state[4], state[5]);
        let rot = rotation_zyx(phi, theta, psi);
        let t = euler_rate_matrix(phi, theta)?;
        let nu_r = state.fixed_rows::<6>(NU_START_EULER).into_owned();
        let pos_rate = rot * nu_r.fixed_rows::<3>(0) + current_ned;
        let euler_rate = t * nu_r.fixed_rows::<3>(3);
        // Trim and the linear subsystems are those of level flight in deep water (MODEL.md
        // 8): the free surface (MODEL.md 12) is left out here, at any z.
        let acc = self.acceleration_unclamped(&nu_r, &down_in_body(&rot), controls);
        let mut d = EulerState::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&pos_rate);
        d.fixed_rows_mut::<3>(3).copy_from(&euler_rate);
        d.fixed_rows_mut::<6>(NU_START_EULER).copy_from(&acc);
        Some(d)
    }
}

/// The NED down axis expressed in body axes: the third row of R (body -> NED).
pub fn down_in_body(rot: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(rot[(2, 0)], rot[(2, 1)], rot[(2, 2)])
}

impl TryFrom<VehicleParams> for Plant {
    type Error = ModelError;
    fn try_from(p: VehicleParams) -> Result<Self, Self::Error> {
        Plant::new(p)
    }
}

impl From<Plant> for VehicleParams {
    fn from(p: Plant) -> Self {
        p.params().clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::quaternion_rate;
    use crate::profile;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The plants the comparison covers: the paper's (decoupled, n-only propeller folded as a
    /// constant), remus100 (open-water propeller, which depends on the surge speed, fin pair
    /// mean, fin roll damping K_up) and coupled vehicles (y_g, y_b != 0) with remus100's
    /// choices and with the paper's.
    fn plants() -> Vec<Plant> {
        let remus = profile::named("remus100").unwrap();
        let coupled = |p: &VehicleParams| VehicleParams {
            y_g: 0.004,
            y_b: -0.002,
            ..p.clone()
        };
        let paper = VehicleParams::default();
        [
            paper.clone(),
            remus.clone(),
            coupled(&remus),
            coupled(&paper),
        ]
        .into_iter()
        .map(|p| Plant::new(p).unwrap())
        .collect()
    }

    /// Motion, attitude, commands and immersion of one random sample: surge both ways,
    /// commands of both signs up to past the limits (the smooth model is unclamped), and
    /// half of the samples partly out of the water.
    fn sample(rng: &mut ChaCha8Rng) -> (Vector6<f64>, Vector3<f64>, Controls, Immersion) {
        let nu = Vector6::from_fn(|i, _| {
            if i == 0 {
                rng.gen_range(-3.0..3.0)
            } else {
                rng.gen_range(-1.0..1.0)
            }
        });
        let (phi, theta): (f64, f64) = (rng.gen_range(-3.1..3.1), rng.gen_range(-1.5..1.5));
        let down = Vector3::new(
            -theta.sin(),
            theta.cos() * phi.sin(),
            theta.cos() * phi.cos(),
        );
        let fin = 0.4;
        let c = Controls {
            n_rpm: rng.gen_range(-2200.0..2200.0),
            delta_s1: rng.gen_range(-fin..fin),
            delta_s2: rng.gen_range(-fin..fin),
            delta_r1: rng.gen_range(-fin..fin),
            delta_r2: rng.gen_range(-fin..fin),
        };
        let wet = if rng.gen_range(0.0..1.0) < 0.5 {
            Immersion::FULL
        } else {
            Immersion {
                volume_fraction: rng.gen_range(0.0..1.0),
                cb_shift_m: Vector3::from_fn(|_, _| rng.gen_range(-0.05..0.05)),
                fins: [(); 4].map(|_| rng.gen_range(0.0..1.0)),
                propeller: rng.gen_range(0.0..1.0),
            }
        };
        (nu, down, c, wet)
    }

    /// The largest difference between the regressor form of `plant` (with the regressor
    /// `regressor` in place of its own) and the term-by-term reference over `n` samples,
    /// relative to the largest term of the sample's sum (the scale of its rounding).
    fn worst_relative_difference(plant: &Plant, regressor: &Regressor, n: usize) -> f64 {
        let mut rng = ChaCha8Rng::seed_from_u64(0x9E37_79B9_7F4A_7C15);
        let p = plant.params();
        let columns = regressor::times_inverse(&plant.mass_inverse, &regressor::coefficients(p));
        let mut worst: f64 = 0.0;
        for _ in 0..n {
            let (nu, down, c, wet) = sample(&mut rng);
            let cb = [
                p.x_b + wet.cb_shift_m[0],
                p.y_b + wet.cb_shift_m[1],
                p.z_b + wet.cb_shift_m[2],
            ];
            let hs = Hydrostatics::of(p, p.B * wet.volume_fraction, cb);
            let act = plant.actuators(&c, wet.fins, wet.propeller);
            let reference = plant.acceleration_reference(&nu, &down, &act, &hs);
            let h = hydrostatic_acceleration(&plant.mass_inverse, &hs, &down);
            let (x_prop, k_prop) = plant.propeller_share(&act, nu[0]);
            // The commands held as over a step: folded once, the motion's features per call.
            let folded = regressor.fold(&act);
            let prop = act.fixed_prop.is_none().then_some((x_prop, k_prop));
            let ours = regressor.apply(&folded, &nu, act.fin_wet, prop, &pairs_of(&h));
            let scale = columns
                .iter()
                .zip(&regressor::monomials(&nu, &act, x_prop, k_prop))
                .flat_map(|(col, f)| col.map(|a| (a * f).abs()))
                .chain(h.map(f64::abs))
                .fold(0.0, f64::max);
            worst = worst.max((ours - reference).amax() / scale);
        }
        worst
    }

    #[test]
    fn regressor_form_is_the_term_by_term_sums() {
        let plants = plants();
        assert!(plants[0].regressor.decoupled() && plants[1].regressor.decoupled());
        assert!(
            !plants[2].regressor.decoupled() && !plants[3].regressor.decoupled(),
            "y_g, y_b couple the motions"
        );
        assert!(plants[0].params().prop_model == 0.0 && plants[3].params().prop_model == 0.0);
        assert!(plants[1].params().prop_model != 0.0 && plants[2].params().prop_model != 0.0);
        for plant in plants {
            let worst = worst_relative_difference(&plant, &plant.regressor, 2000);
            assert!(worst < 1e-12, "{worst:e} for {:?}", plant.params());
        }
    }

    /// Each non-zero entry of the coefficient table matters: with it dropped, the comparison
    /// above fails on the plant where it is non-zero (so the test can fail on every term).
    #[test]
    fn dropping_any_term_of_the_table_is_caught() {
        for plant in plants() {
            let p = plant.params();
            let table = regressor::coefficients(p);
            for (k, row) in table.iter().enumerate() {
                for (j, &c) in row.iter().enumerate() {
                    if c == 0.0 {
                        continue;
                    }
                    let mut dropped = table;
                    dropped[k][j] = 0.0;
                    let mutant = Regressor::from_table(
                        &dropped,
                        &plant.mass_inverse,
                        &Hydrostatics::deep(p),
                    );
                    let worst = worst_relative_difference(&plant, &mutant, 200);
                    assert!(worst > 1e-6, "feature {k}, axis {j}: {worst:e}");
                }
            }
        }
    }

    /// The production paths (deep, immersed, Euler) are the regressor form.
    #[test]
    fn every_acceleration_goes_through_the_regressor() {
        let plant = &plants()[1];
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..100 {
            let (nu, down, c, wet) = sample(&mut rng);
            let act = plant.actuators(&c, [1.0; 4], 1.0);
            let deep = plant.acceleration_unclamped(&nu, &down, &c);
            let hs = Hydrostatics::deep(plant.params());
            let reference = plant.acceleration_reference(&nu, &down, &act, &hs);
            assert!((deep - reference).amax() <= 1e-9 * reference.amax().max(1.0));
            let immersed = plant.acceleration_immersed(&nu, &down, &c, &wet);
            let hs = Hydrostatics::of(
                plant.params(),
                plant.params().B * wet.volume_fraction,
                [
                    plant.params().x_b + wet.cb_shift_m[0],
                    plant.params().y_b + wet.cb_shift_m[1],
                    plant.params().z_b + wet.cb_shift_m[2],
                ],
            );
            let act = plant.actuators(&c, wet.fins, wet.propeller);
            let reference = plant.acceleration_reference(&nu, &down, &act, &hs);
            assert!((immersed - reference).amax() <= 1e-9 * reference.amax().max(1.0));
        }
    }

    /// The clamp is `f64::clamp` of each command to its limits, bit for bit, and reports what
    /// it changed: random commands inside and outside the limits, and NaN, +-inf, -0.0.
    #[test]
    fn clamp_is_f64_clamp_bit_for_bit() {
        let p = VehicleParams::default();
        let mut rng = ChaCha8Rng::seed_from_u64(37);
        let special = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0, 0.0];
        for k in 0..2000 {
            let mut x = |scale: f64| match k % 7 {
                0 => special[rng.gen_range(0..special.len())],
                _ => rng.gen_range(-scale..scale),
            };
            let c = Controls {
                n_rpm: x(3000.0),
                delta_s1: x(0.5),
                delta_s2: x(0.5),
                delta_r1: x(0.5),
                delta_r2: x(0.5),
            };
            let (within, report) = c.clamped(&p);
            let fin = |d: f64| d.clamp(-p.fin_limit, p.fin_limit);
            let expected = [
                c.n_rpm.clamp(-p.rpm_limit, p.rpm_limit),
                fin(c.delta_s1),
                fin(c.delta_s2),
                fin(c.delta_r1),
                fin(c.delta_r2),
            ];
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(within.to_vector().as_slice()),
                bits(&expected),
                "{c:?}"
            );
            let moved = |a: f64, b: f64| a != b;
            assert_eq!(report.rpm, moved(c.n_rpm, expected[0]), "{c:?}");
            let fins = (1..5).any(|i| moved(c.to_vector()[i], expected[i]));
            assert_eq!(report.fins, fins, "{c:?}");
        }
    }

    /// The derivative, whose last additions are made in the pairs of its stores, is its
    /// parts bit for bit: R nu + current, [`quaternion_rate`] and the accelerations of
    /// [`Plant::acceleration_at_depth`], on random states of every plant, deep and awash;
    /// [`Plant::derivative`] of the unclamped commands too.
    #[test]
    fn derivative_is_its_parts_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(29);
        let surfaced = Plant::new(VehicleParams {
            free_surface: 1.0,
            ..VehicleParams::default()
        })
        .unwrap();
        for plant in plants().iter().chain([&surfaced]) {
            for _ in 0..500 {
                let (nu, _, c, _) = sample(&mut rng);
                let (within, _) = c.clamped(plant.params());
                let quat = Vector4::from_fn(|_, _| rng.gen_range(-1.0..1.0));
                let depth = if rng.gen_range(0.0..1.0) < 0.5 {
                    60.0
                } else {
                    rng.gen_range(-0.3..0.3)
                };
                let current = Vector3::from_fn(|_, _| rng.gen_range(-1.0..1.0));
                let mut state = State::zeros();
                state[2] = depth;
                state.fixed_rows_mut::<4>(3).copy_from(&quat);
                state.fixed_rows_mut::<6>(NU_START_QUAT).copy_from(&nu);
                let d = plant.derivative_held(&state, &plant.hold(&within), &current);
                let rot = rotation_from_quaternion(&quat);
                let pos_rate = rot * nu.fixed_rows::<3>(0) + current;
                let omega = nu.fixed_rows::<3>(3).into_owned();
                let acc = plant.acceleration_at_depth(depth, &nu, &down_in_body(&rot), &within);
                let parts: Vec<u64> = pos_rate
                    .iter()
                    .chain(quaternion_rate(&quat, &omega).iter())
                    .chain(acc.iter())
                    .map(|v| v.to_bits())
                    .collect();
                let ours: Vec<u64> = d.iter().map(|v| v.to_bits()).collect();
                assert_eq!(ours, parts, "{state:?}");
                // The lone derivative (its own clamp, inlined with hold and core) is the held
                // one of the clamped commands: the samples reach past the fin and rpm limits.
                let lone: Vec<u64> = plant
                    .derivative(&state, &c, &current)
                    .iter()
                    .map(|v| v.to_bits())
                    .collect();
                assert_eq!(lone, parts, "{state:?} {c:?}");
            }
        }
    }
}
