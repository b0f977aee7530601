//! The force sums in regressor form: M^-1 tau = A phi, with phi the monomials of the motion,
//! the attitude and the commands that the sums of [`super`] are linear combinations of, and
//! A = M^-1 C worked out once per plant. A derivative is then the features and one dense
//! 6 x K product, instead of the term-by-term sums followed by the 6 x 6 solve.
//!
//! The rounding differs from the term-by-term form (the products of M^-1 with the
//! coefficients are formed once, and the sums are added in another order); the unit tests of
//! [`super`] compare the two on random states.

use nalgebra::{Matrix6, Vector3, Vector6};

use super::{Actuators, Hydrostatics};
use crate::params::VehicleParams;

/// Number of features whose coefficients depend on the parameters only.
pub(super) const MOTION_FEATURES: usize = 26;

/// The hydrostatic columns M^-1 C_hs for the three components of `down`: constant in deep
/// water, worked out per call near the surface, where buoyancy and its centre vary.
pub(super) type HydrostaticColumns = [[f64; 6]; 3];

/// A = M^-1 C for the motion and command features, one column (6 accelerations) per feature.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Regressor {
    motion: Columns,
    /// The hydrostatic columns of the fully submerged hull.
    deep_hydrostatics: HydrostaticColumns,
}

/// The columns of A, 16-byte aligned so that SSE2 multiplies take them from memory in pairs.
#[derive(Debug, Clone, PartialEq)]
#[repr(C, align(16))]
struct Columns([[f64; 6]; MOTION_FEATURES]);

/// C: one row per feature of phi (in the order of [`features`]), the coefficient of that
/// feature in each of the generalised forces X, Y, Z (N) and moments K, M, N (N m).
///
/// Hydrodynamics: paper eqs. force_equations, moment_equations (MODEL.md 3: odd cross-flow
/// terms x|x|, even X_qq q^2 and X_rr r^2), added-mass terms moved left into M. Rigid-body
/// velocity terms: MODEL.md 4 (standard Newton-Euler form; the paper's eq. e6dof1 X line has
/// typos), moved to the right-hand side, hence their signs: tau = F - C_RB(nu) nu.
#[rustfmt::skip]
#[allow(non_snake_case)]
pub(super) fn coefficients(par: &VehicleParams) -> [[f64; 6]; MOTION_FEATURES] {
    let m = par.m;
    let (x_g, y_g, z_g) = (par.x_g, par.y_g, par.z_g);
    let (izz_iyy, ixx_izz, iyy_ixx) = (par.Izz - par.Iyy, par.Ixx - par.Izz, par.Iyy - par.Ixx);
    let p = par;
    [
        //  X                    Y                    Z                    K                 M                      N
        // u|u|
        [p.X_uu,                0.0,                 0.0,                 0.0,              0.0,                   0.0],
        // v|v|
        [0.0,                   p.Y_vv,              0.0,                 0.0,              0.0,                   p.N_vv],
        // w|w|
        [0.0,                   0.0,                 p.Z_ww,              0.0,              p.M_ww,                0.0],
        // p|p|
        [0.0,                   0.0,                 0.0,                 p.K_pp,           0.0,                   0.0],
        // q|q|
        [0.0,                   0.0,                 p.Z_qq,              0.0,              p.M_qq,                0.0],
        // r|r|
        [0.0,                   p.Y_rr,              0.0,                 0.0,              0.0,                   p.N_rr],
        // u v
        [0.0,                   p.Y_uv,              0.0,                 0.0,              0.0,                   p.N_uv],
        // u w
        [0.0,                   0.0,                 p.Z_uw,              0.0,              p.M_uw,                0.0],
        // u q
        [0.0,                   0.0,                 p.Z_uq + m,          m * y_g,          p.M_uq - m * x_g,      0.0],
        // u r
        [0.0,                   p.Y_ur - m,          0.0,                 m * z_g,          0.0,                   p.N_ur - m * x_g],
        // v p
        [0.0,                   0.0,                 p.Z_vp - m,          -m * y_g,         p.M_vp + m * x_g,      0.0],
        // v r
        [p.X_vr + m,            0.0,                 0.0,                 0.0,              m * z_g,               -m * y_g],
        // w p
        [0.0,                   p.Y_wp + m,          0.0,                 -m * z_g,         0.0,                   p.N_wp + m * x_g],
        // w q
        [p.X_wq - m,            0.0,                 0.0,                 0.0,              -m * z_g,              m * y_g],
        // p q
        [-m * y_g,              p.Y_pq - m * x_g,    0.0,                 0.0,              0.0,                   p.N_pq - iyy_ixx],
        // p r
        [-m * z_g,              0.0,                 p.Z_rp - m * x_g,    0.0,              p.M_rp - ixx_izz,      0.0],
        // q r
        [0.0,                   -m * z_g,            -m * y_g,            -izz_iyy,         0.0,                   0.0],
        // p^2
        [0.0,                   m * y_g,             m * z_g,             0.0,              0.0,                   0.0],
        // q^2
        [p.X_qq + m * x_g,      0.0,                 m * z_g,             0.0,              0.0,                   0.0],
        // r^2
        [p.X_rr + m * x_g,      m * y_g,             0.0,                 0.0,              0.0,                   0.0],
        // u|u| delta_s (fins: lift ~ u_r|u_r|, MODEL.md 6)
        [0.0,                   0.0,                 p.Z_uuds,            0.0,              p.M_uuds,              0.0],
        // u|u| delta_r
        [0.0,                   p.Y_uudr,            0.0,                 0.0,              0.0,                   p.N_uudr],
        // u|u| delta_roll
        [0.0,                   0.0,                 0.0,                 p.K_uudroll,      0.0,                   0.0],
        // u p fin_wet: fin roll damping K_up u_r p, lost with the fins' mean immersion
        // (MODEL.md 12; K_up is 0 in the paper)
        [0.0,                   0.0,                 0.0,                 p.K_up,           0.0,                   0.0],
        // propeller thrust X_prop (N)
        [1.0,                   0.0,                 0.0,                 0.0,              0.0,                   0.0],
        // propeller torque K_prop (N m)
        [0.0,                   0.0,                 0.0,                 1.0,              0.0,                   0.0],
    ]
}

/// The hydrostatic rows of C (MODEL.md 5, derived from first principles; the paper's eq. ehs
/// has sign errors in K and N) for the components of `down`, [-sin theta, cos theta sin phi,
/// cos theta cos phi], with W - B and the moment arms' weights of `hs`.
#[rustfmt::skip]
fn hydrostatic_coefficients(hs: &Hydrostatics) -> [[f64; 6]; 3] {
    let (nw, xw, yw, zw) = (hs.net_weight, hs.xw, hs.yw, hs.zw);
    [
        //  X    Y    Z    K    M    N
        // -sin theta
        [nw,  0.0, 0.0, 0.0, zw,  -yw],
        // cos theta sin phi
        [0.0, nw,  0.0, -zw, 0.0, xw],
        // cos theta cos phi
        [0.0, 0.0, nw,  yw,  -xw, 0.0],
    ]
}

fn times_inverse<const K: usize>(m_inv: &Matrix6<f64>, c: &[[f64; 6]; K]) -> [[f64; 6]; K] {
    c.map(|row| (m_inv * Vector6::from(row)).into())
}

/// M^-1 C_hs for the hydrostatic weights `hs`.
pub(super) fn hydrostatic_columns(m_inv: &Matrix6<f64>, hs: &Hydrostatics) -> HydrostaticColumns {
    times_inverse(m_inv, &hydrostatic_coefficients(hs))
}

impl Regressor {
    pub(super) fn new(par: &VehicleParams, m_inv: &Matrix6<f64>, deep: &Hydrostatics) -> Self {
        Regressor::from_table(&coefficients(par), m_inv, deep)
    }

    /// The regressor of a coefficient table (the tests drop terms from it).
    pub(super) fn from_table(
        table: &[[f64; 6]; MOTION_FEATURES],
        m_inv: &Matrix6<f64>,
        deep: &Hydrostatics,
    ) -> Self {
        Regressor {
            motion: Columns(times_inverse(m_inv, table)),
            deep_hydrostatics: hydrostatic_columns(m_inv, deep),
        }
    }

    pub(super) fn deep_hydrostatics(&self) -> &HydrostaticColumns {
        &self.deep_hydrostatics
    }

    /// The columns of A, motion features first, for the tests.
    #[cfg(test)]
    pub(super) fn columns<'a>(
        &'a self,
        hs: &'a HydrostaticColumns,
    ) -> impl Iterator<Item = &'a [f64; 6]> {
        self.motion.0.iter().chain(hs.iter())
    }

    /// nu_r' = A phi for the motion features `phi` and the hydrostatic columns `hs`.
    #[inline(always)]
    pub(super) fn apply(
        &self,
        phi: &[f64; MOTION_FEATURES],
        down: &Vector3<f64>,
        hs: &HydrostaticColumns,
    ) -> Vector6<f64> {
        // Three independent partial sums: one chain of 29 dependent additions would set the
        // latency of every RK4 stage. The hydrostatic terms start the chains.
        let m = &self.motion.0;
        let mut a = scaled(&hs[0], down[0]);
        let mut b = scaled(&hs[1], down[1]);
        let mut c = scaled(&hs[2], down[2]);
        for k in (0..MOTION_FEATURES - 2).step_by(3) {
            add_scaled(&mut a, &m[k], phi[k]);
            add_scaled(&mut b, &m[k + 1], phi[k + 1]);
            add_scaled(&mut c, &m[k + 2], phi[k + 2]);
        }
        add_scaled(&mut a, &m[MOTION_FEATURES - 2], phi[MOTION_FEATURES - 2]);
        add_scaled(&mut b, &m[MOTION_FEATURES - 1], phi[MOTION_FEATURES - 1]);
        Vector6::from_fn(|i, _| (a[i] + b[i]) + c[i])
    }
}

#[inline(always)]
fn scaled(col: &[f64; 6], f: f64) -> [f64; 6] {
    col.map(|a| a * f)
}

#[inline(always)]
fn add_scaled(acc: &mut [f64; 6], col: &[f64; 6], f: f64) {
    for (s, a) in acc.iter_mut().zip(col) {
        *s += a * f;
    }
}

/// phi: the motion and command monomials of the rows of [`coefficients`], for the relative
/// velocities `nu_r` (m/s, rad/s), the commands' share `act` and the propeller's thrust and
/// torque (N, N m).
#[inline(always)]
pub(super) fn features(
    nu_r: &Vector6<f64>,
    act: &Actuators,
    x_prop: f64,
    k_prop: f64,
) -> [f64; MOTION_FEATURES] {
    let (u, v, w, p, q, r) = (nu_r[0], nu_r[1], nu_r[2], nu_r[3], nu_r[4], nu_r[5]);
    let uu = u * u.abs();
    [
        uu,
        v * v.abs(),
        w * w.abs(),
        p * p.abs(),
        q * q.abs(),
        r * r.abs(),
        u * v,
        u * w,
        u * q,
        u * r,
        v * p,
        v * r,
        w * p,
        w * q,
        p * q,
        p * r,
        q * r,
        p * p,
        q * q,
        r * r,
        uu * act.delta_s,
        uu * act.delta_r,
        uu * act.delta_roll,
        u * p * act.fin_wet,
        x_prop,
        k_prop,
    ]
}
