//! The force sums in regressor form: M^-1 tau = A phi, with phi the monomials of the motion,
//! the attitude and the commands that the sums of [`super`] are linear combinations of, and
//! A = M^-1 C worked out once per plant. A derivative is then the features and one dense
//! 6 x K product, instead of the term-by-term sums followed by the 6 x 6 solve.
//!
//! The rounding differs from the term-by-term form (the products of M^-1 with the
//! coefficients are formed once, and the sums are added in another order); the unit tests of
//! [`super`] compare the two on random states.

use nalgebra::{Matrix6, Vector3, Vector6};
use wide::f64x2;

use super::{Actuators, Hydrostatics};
use crate::params::VehicleParams;

/// Number of rows of the coefficient table: the monomials whose coefficients depend on the
/// parameters only.
pub(super) const MOTION_FEATURES: usize = 26;

/// Number of features of [`features`]: the monomials of the motion alone (the rows of the
/// table but u|u|, the three u|u| fin products and the propeller's thrust and torque, which
/// the held commands fold into per-step columns, [`Regressor::fold`]).
pub(super) const FREE_FEATURES: usize = 20;

/// The rows of the coefficient table that [`features`] multiply, in its order: 11
/// longitudinal, then 9 lateral ones, the lateral feature c beside the longitudinal feature c
/// so that the two come as one pair ([`apply_decoupled`]).
const FREE_ROWS: [usize; FREE_FEATURES] = [
    1, 2, 4, 3, 7, 5, 6, 8, 9, 10, 11, 14, 15, 17, 18, 19, 16, 20, 21, 24,
];
/// The rows of u|u|, u|u| delta_s, the thrust, u|u| delta_r, u|u| delta_roll, the torque.
const UU: usize = 0;
const UU_DS: usize = 12;
const THRUST: usize = 13;
const UU_DR: usize = 22;
const UU_DROLL: usize = 23;
const TORQUE: usize = 25;

/// Six accelerations (u', v'), (w', p'), (q', r') as three SSE2 pairs.
pub(super) type Pairs = [f64x2; 3];

/// The six entries of `a` as three pairs.
#[inline(always)]
pub(super) fn pairs_of(a: &[f64; 6]) -> Pairs {
    [
        f64x2::new([a[0], a[1]]),
        f64x2::new([a[2], a[3]]),
        f64x2::new([a[4], a[5]]),
    ]
}

/// The hydrostatic columns M^-1 C_hs for the three components of `down` in deep water, as
/// pairs. Near the surface, where buoyancy and its centre vary, M^-1 tau_hs is
/// formed per call instead ([`hydrostatic_acceleration`]: one 6x6 product, not three).
type HydrostaticColumns = [Pairs; 3];

/// A = M^-1 C, one column (6 accelerations) per feature.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Regressor {
    /// The columns of [`features`].
    motion: Columns,
    /// The columns the commands fold into.
    commands: CommandColumns,
    /// The hydrostatic columns of the fully submerged hull.
    deep_hydrostatics: HydrostaticColumns,
    /// The motion columns paired for a decoupled plant (see [`Couples`]); `None` if any
    /// longitudinal feature drives a lateral acceleration or the other way round.
    couples: Option<Couples>,
    /// The command columns paired for a decoupled plant (`Some` with `couples`).
    command_couples: Option<CommandCouples>,
}

/// The non-zero halves of the command columns of a decoupled plant as the pairs of
/// [`Folded`], entries (0, 1), (2, 3), (4, 5): the longitudinal entry i from u|u|, u|u|
/// delta_s, the thrust, the lateral entry i + 1 from u|u| delta_r, u|u| delta_roll, the
/// torque. Paired once per plant, the fold is a few pair products instead of gathering
/// halves from six columns in every hold.
#[derive(Debug, Clone, PartialEq)]
struct CommandCouples {
    /// [A_uuds_i, A_uudr_i+1], times [delta_s, delta_r].
    ds_dr: Pairs,
    /// [A_uu_i, A_uudroll_i+1], times [1, delta_roll] (x * 1.0 is exact).
    uu_droll: Pairs,
    /// [A_X_i, A_K_i+1], times the fixed propeller's [X_prop, K_prop].
    thrust_torque: Pairs,
}

impl CommandCouples {
    fn of(c: &CommandColumns) -> CommandCouples {
        let pairs = |l: &[f64; 6], t: &[f64; 6]| {
            std::array::from_fn(|k| f64x2::new([l[2 * k], t[2 * k + 1]]))
        };
        CommandCouples {
            ds_dr: pairs(&c.uu_ds, &c.uu_dr),
            uu_droll: pairs(&c.uu, &c.uu_droll),
            thrust_torque: pairs(&c.thrust, &c.torque),
        }
    }
}

/// The columns of the command monomials: u|u| and its fin products, thrust and torque.
#[derive(Debug, Clone, PartialEq)]
struct CommandColumns {
    uu: [f64; 6],
    uu_ds: [f64; 6],
    uu_dr: [f64; 6],
    uu_droll: [f64; 6],
    thrust: [f64; 6],
    torque: [f64; 6],
}

/// The commands' share of the product, fixed over a step: the column of u|u| with the fin
/// deflections folded in (A_uu + delta_s A_uuds + delta_r A_uudr + delta_roll A_uudroll) and
/// the fixed propeller's constant acceleration (X_prop A_X + K_prop A_K; 0 for a propeller
/// whose forces depend on the motion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Folded {
    uu: Pairs,
    start: Pairs,
}

/// The number of free features (the first of [`features`]) that drive only u', w', q' when
/// the plant is decoupled (y_g = y_b = 0, the paper's vehicle: M^-1 and C keep surge, heave
/// and pitch apart from sway, roll and yaw); the others drive only v', p', r'.
const LONGITUDINAL: usize = 11;
const LATERAL: usize = FREE_FEATURES - LONGITUDINAL;

/// The non-zero entries of the motion columns of a decoupled plant, one longitudinal feature
/// l and one lateral feature t per entry, as SSE2 pairs: [A_ul, A_vt], [A_wl, A_pt],
/// [A_ql, A_rt] (the last two entries without a lateral partner have t's entries 0). Times
/// the feature pair [l, t] they add to (u', v'), (w', p'), (q', r') with no shuffle: 3 pairs
/// per two features instead of 6 per feature, skipping the exact zeros; a product with an
/// exact 0 adds +-0, so the sums are the dense product's but for the order of addition.
#[derive(Debug, Clone, PartialEq)]
struct Couples([[f64x2; 3]; LONGITUDINAL]);

impl Couples {
    fn of(a: &[[f64; 6]; FREE_FEATURES]) -> Option<Couples> {
        let only = |columns: &[[f64; 6]], zero_rows: [usize; 3]| {
            columns
                .iter()
                .all(|col| zero_rows.iter().all(|&i| col[i] == 0.0))
        };
        let (longitudinal, lateral) = a.split_at(LONGITUDINAL);
        if !(only(longitudinal, [1, 3, 5]) && only(lateral, [0, 2, 4])) {
            return None;
        }
        Some(Couples(std::array::from_fn(|c| {
            let l = &longitudinal[c];
            let t = lateral.get(c).copied().unwrap_or([0.0; 6]);
            [
                f64x2::new([l[0], t[1]]),
                f64x2::new([l[2], t[3]]),
                f64x2::new([l[4], t[5]]),
            ]
        })))
    }
}

/// The columns of A, 16-byte aligned so that SSE2 multiplies take them from memory in pairs.
#[derive(Debug, Clone, PartialEq)]
#[repr(C, align(16))]
struct Columns([[f64; 6]; FREE_FEATURES]);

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
        // Longitudinal features: with y_g = y_b = 0 they drive X, Z, M only.
        // u|u|
        [p.X_uu,                0.0,                 0.0,                 0.0,              0.0,                   0.0],
        // w|w|
        [0.0,                   0.0,                 p.Z_ww,              0.0,              p.M_ww,                0.0],
        // q|q|
        [0.0,                   0.0,                 p.Z_qq,              0.0,              p.M_qq,                0.0],
        // u w
        [0.0,                   0.0,                 p.Z_uw,              0.0,              p.M_uw,                0.0],
        // u q
        [0.0,                   0.0,                 p.Z_uq + m,          m * y_g,          p.M_uq - m * x_g,      0.0],
        // v p
        [0.0,                   0.0,                 p.Z_vp - m,          -m * y_g,         p.M_vp + m * x_g,      0.0],
        // v r
        [p.X_vr + m,            0.0,                 0.0,                 0.0,              m * z_g,               -m * y_g],
        // w q
        [p.X_wq - m,            0.0,                 0.0,                 0.0,              -m * z_g,              m * y_g],
        // p r
        [-m * z_g,              0.0,                 p.Z_rp - m * x_g,    0.0,              p.M_rp - ixx_izz,      0.0],
        // p^2
        [0.0,                   m * y_g,             m * z_g,             0.0,              0.0,                   0.0],
        // q^2
        [p.X_qq + m * x_g,      0.0,                 m * z_g,             0.0,              0.0,                   0.0],
        // r^2
        [p.X_rr + m * x_g,      m * y_g,             0.0,                 0.0,              0.0,                   0.0],
        // u|u| delta_s (fins: lift ~ u_r|u_r|, MODEL.md 6)
        [0.0,                   0.0,                 p.Z_uuds,            0.0,              p.M_uuds,              0.0],
        // propeller thrust X_prop (N)
        [1.0,                   0.0,                 0.0,                 0.0,              0.0,                   0.0],
        // Lateral features: with y_g = y_b = 0 they drive Y, K, N only.
        // v|v|
        [0.0,                   p.Y_vv,              0.0,                 0.0,              0.0,                   p.N_vv],
        // p|p|
        [0.0,                   0.0,                 0.0,                 p.K_pp,           0.0,                   0.0],
        // r|r|
        [0.0,                   p.Y_rr,              0.0,                 0.0,              0.0,                   p.N_rr],
        // u v
        [0.0,                   p.Y_uv,              0.0,                 0.0,              0.0,                   p.N_uv],
        // u r
        [0.0,                   p.Y_ur - m,          0.0,                 m * z_g,          0.0,                   p.N_ur - m * x_g],
        // w p
        [0.0,                   p.Y_wp + m,          0.0,                 -m * z_g,         0.0,                   p.N_wp + m * x_g],
        // p q
        [-m * y_g,              p.Y_pq - m * x_g,    0.0,                 0.0,              0.0,                   p.N_pq - iyy_ixx],
        // q r
        [0.0,                   -m * z_g,            -m * y_g,            -izz_iyy,         0.0,                   0.0],
        // u|u| delta_r
        [0.0,                   p.Y_uudr,            0.0,                 0.0,              0.0,                   p.N_uudr],
        // u|u| delta_roll
        [0.0,                   0.0,                 0.0,                 p.K_uudroll,      0.0,                   0.0],
        // u p fin_wet: fin roll damping K_up u_r p, lost with the fins' mean immersion
        // (MODEL.md 12; K_up is 0 in the paper)
        [0.0,                   0.0,                 0.0,                 p.K_up,           0.0,                   0.0],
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

pub(super) fn times_inverse<const K: usize>(
    m_inv: &Matrix6<f64>,
    c: &[[f64; 6]; K],
) -> [[f64; 6]; K] {
    c.map(|row| (m_inv * Vector6::from(row)).into())
}

/// sum_j c_j down_j for three rows `c` of C or A.
#[inline(always)]
fn combine(c: &[[f64; 6]; 3], down: &Vector3<f64>) -> [f64; 6] {
    let mut h = scaled(&c[0], down[0]);
    add_scaled(&mut h, &c[1], down[1]);
    add_scaled(&mut h, &c[2], down[2]);
    h
}

/// M^-1 tau_hs for the hydrostatic weights `hs` and the down axis `down` (body axes).
pub(super) fn hydrostatic_acceleration(
    m_inv: &Matrix6<f64>,
    hs: &Hydrostatics,
    down: &Vector3<f64>,
) -> [f64; 6] {
    let tau = combine(&hydrostatic_coefficients(hs), down);
    (m_inv * Vector6::from(tau)).into()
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
        let a = times_inverse(m_inv, table);
        let motion = FREE_ROWS.map(|k| a[k]);
        let drives_only =
            |k: usize, zero_rows: [usize; 3]| zero_rows.iter().all(|&i| a[k][i] == 0.0);
        let commands_decoupled = [UU, UU_DS, THRUST]
            .iter()
            .all(|&k| drives_only(k, [1, 3, 5]))
            && [UU_DR, UU_DROLL, TORQUE]
                .iter()
                .all(|&k| drives_only(k, [0, 2, 4]));
        let couples = Couples::of(&motion).filter(|_| commands_decoupled);
        let column = |k: usize| a[k];
        let hydrostatics = times_inverse(m_inv, &hydrostatic_coefficients(deep));
        let commands = CommandColumns {
            uu: column(UU),
            uu_ds: column(UU_DS),
            uu_dr: column(UU_DR),
            uu_droll: column(UU_DROLL),
            thrust: column(THRUST),
            torque: column(TORQUE),
        };
        Regressor {
            command_couples: couples.as_ref().map(|_| CommandCouples::of(&commands)),
            couples,
            motion: Columns(motion),
            commands,
            deep_hydrostatics: hydrostatics.map(|col| pairs_of(&col)),
        }
    }

    /// M^-1 tau_hs of the fully submerged hull for the down axis `down` (body axes).
    #[inline(always)]
    pub(super) fn deep_hydrostatic_acceleration(&self, down: &Vector3<f64>) -> Pairs {
        let [c0, c1, c2] = &self.deep_hydrostatics;
        std::array::from_fn(|k| c0[k] * down[0] + c1[k] * down[1] + c2[k] * down[2])
    }

    /// Whether the product takes the decoupled path.
    #[cfg(test)]
    pub(super) fn decoupled(&self) -> bool {
        self.couples.is_some()
    }

    /// The commands' share `act` folded into the columns of u|u| and a constant, once per
    /// step: a handful of column scalings (for a decoupled plant only the halves that are not
    /// exactly 0).
    #[inline(always)]
    pub(super) fn fold(&self, act: &Actuators) -> Folded {
        let c = &self.commands;
        let (ds, dr, droll) = (act.delta_s, act.delta_r, act.delta_roll);
        if let Some(cc) = &self.command_couples {
            // u|u|, u|u| delta_s and the thrust drive u', w', q' (entries 0, 2, 4), the others
            // v', p', r' (1, 3, 5); the zeros left out would add +-0. Entry i is
            // A_uu + delta_s A_uuds, entry i + 1 delta_r A_uudr + delta_roll A_uudroll: each
            // one product and one sum, as the unpaired fold.
            let (ds_dr, one_droll) = (f64x2::new([ds, dr]), f64x2::new([1.0, droll]));
            let uu = std::array::from_fn(|k| cc.uu_droll[k] * one_droll + cc.ds_dr[k] * ds_dr);
            let start = match act.fixed_prop {
                Some((x, k)) => {
                    let xk = f64x2::new([x, k]);
                    cc.thrust_torque.map(|col| col * xk)
                }
                None => [f64x2::ZERO; 3],
            };
            return Folded { uu, start };
        }
        let mut uu = c.uu;
        add_scaled(&mut uu, &c.uu_ds, ds);
        add_scaled(&mut uu, &c.uu_dr, dr);
        add_scaled(&mut uu, &c.uu_droll, droll);
        let start = match act.fixed_prop {
            Some((x_prop, k_prop)) => {
                let mut start = scaled(&c.thrust, x_prop);
                add_scaled(&mut start, &c.torque, k_prop);
                start
            }
            None => [0.0; 6],
        };
        Folded {
            uu: pairs_of(&uu),
            start: pairs_of(&start),
        }
    }

    /// nu_r' = A phi + h for the relative velocities `nu_r` (m/s, rad/s) and the fins' mean
    /// immersion `fin_wet` (the features of [`features`]) with the commands `folded`, the
    /// thrust and torque `prop` (N, N m) of a propeller that depends on the motion (`None` if
    /// [`Regressor::fold`] took it as a constant) and the hydrostatic accelerations `h`.
    #[inline(always)]
    pub(super) fn apply(
        &self,
        folded: &Folded,
        nu_r: &Vector6<f64>,
        fin_wet: f64,
        prop: Option<(f64, f64)>,
        h: &Pairs,
    ) -> Vector6<f64> {
        let uu = nu_r[0] * nu_r[0].abs();
        // The commands' share first: it does not wait for the state.
        let mut a: Pairs = std::array::from_fn(|k| folded.start[k] + folded.uu[k] * uu);
        if let Some((x_prop, k_prop)) = prop {
            let (thrust, torque) = (
                pairs_of(&self.commands.thrust),
                pairs_of(&self.commands.torque),
            );
            for k in 0..3 {
                a[k] += thrust[k] * x_prop;
                a[k] += torque[k] * k_prop;
            }
        }
        if let Some(couples) = &self.couples {
            return apply_decoupled(couples, a, nu_r, fin_wet, h);
        }
        let phi = features(nu_r, fin_wet);
        let unpair = |p: &Pairs| {
            let [a0, a1, a2] = p.map(f64x2::to_array);
            [a0[0], a0[1], a1[0], a1[1], a2[0], a2[1]]
        };
        let (mut a, h) = (unpair(&a), unpair(h));
        // Three independent partial sums: one chain of 22 dependent additions would set the
        // latency of every RK4 stage.
        let m = &self.motion.0;
        let mut b = scaled(&m[0], phi[0]);
        let mut c = scaled(&m[1], phi[1]);
        for k in (2..FREE_FEATURES).step_by(3) {
            add_scaled(&mut a, &m[k], phi[k]);
            add_scaled(&mut b, &m[k + 1], phi[k + 1]);
            add_scaled(&mut c, &m[k + 2], phi[k + 2]);
        }
        Vector6::from_fn(|i, _| ((a[i] + b[i]) + c[i]) + h[i])
    }
}

/// [`Regressor::apply`] for a decoupled plant: `a` the commands' share, then the features
/// as pairs (longitudinal c, lateral c), each adding to the pairs (u', v'), (w', p') and
/// (q', r') with no shuffle; the hydrostatic terms `h` last, as they wait for the rotation.
/// The pairs' products are [`features`]' bit for bit.
#[inline(always)]
fn apply_decoupled(
    couples: &Couples,
    mut acc: Pairs,
    nu_r: &Vector6<f64>,
    fin_wet: f64,
    h: &Pairs,
) -> Vector6<f64> {
    let (u, v, w, p, q, r) = (nu_r[0], nu_r[1], nu_r[2], nu_r[3], nu_r[4], nu_r[5]);
    let pair = |x: f64, y: f64| f64x2::new([x, y]);
    let (wv, qp) = (pair(w, v), pair(q, p));
    let paired: [f64x2; LATERAL] = [
        wv * wv.abs(),
        qp * qp.abs(),
        pair(q, v) * u,
        pair(w, r) * u,
        pair(q, p) * w,
        pair(v, r) * pair(p, r.abs()),
        pair(v, p) * pair(r, q),
        pair(p, q) * r,
        pair(p, u * fin_wet) * p,
    ];
    for (col, &f) in couples.0.iter().zip(&paired) {
        for (s, c) in acc.iter_mut().zip(col) {
            *s += *c * f;
        }
    }
    // The longitudinal features without a lateral partner: the columns' lateral entries are 0.
    for (col, fl) in couples.0[LATERAL..].iter().zip([q * q, r * r]) {
        for (s, c) in acc.iter_mut().zip(col) {
            *s += *c * fl;
        }
    }
    let [uv, wp, qr] = [acc[0] + h[0], acc[1] + h[1], acc[2] + h[2]].map(f64x2::to_array);
    Vector6::new(uv[0], uv[1], wp[0], wp[1], qr[0], qr[1])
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

/// The free features for the relative velocities `nu_r` (m/s, rad/s) and the fins' mean
/// immersion `fin_wet`: the monomials of the rows [`FREE_ROWS`] of [`coefficients`], written
/// as [`apply_decoupled`]'s pairs compute them.
#[inline(always)]
pub(super) fn features(nu_r: &Vector6<f64>, fin_wet: f64) -> [f64; FREE_FEATURES] {
    let (u, v, w, p, q, r) = (nu_r[0], nu_r[1], nu_r[2], nu_r[3], nu_r[4], nu_r[5]);
    [
        w * w.abs(),
        q * q.abs(),
        q * u,
        w * u,
        q * w,
        v * p,
        v * r,
        p * r,
        p * p,
        q * q,
        r * r,
        v * v.abs(),
        p * p.abs(),
        v * u,
        r * u,
        p * w,
        r * r.abs(),
        p * q,
        q * r,
        (u * fin_wet) * p,
    ]
}

/// All the monomials of the rows of [`coefficients`], commands included, for the relative
/// velocities `nu_r`, the commands' share `act` and the propeller's thrust and torque (N,
/// N m): the tests' scale of the rounding.
#[cfg(test)]
pub(super) fn monomials(
    nu_r: &Vector6<f64>,
    act: &Actuators,
    x_prop: f64,
    k_prop: f64,
) -> [f64; MOTION_FEATURES] {
    let phi = features(nu_r, act.fin_wet);
    let uu = nu_r[0] * nu_r[0].abs();
    let mut all = [0.0; MOTION_FEATURES];
    for (&k, &f) in FREE_ROWS.iter().zip(&phi) {
        all[k] = f;
    }
    all[UU] = uu;
    all[UU_DS] = uu * act.delta_s;
    all[THRUST] = x_prop;
    all[UU_DR] = uu * act.delta_r;
    all[UU_DROLL] = uu * act.delta_roll;
    all[TORQUE] = k_prop;
    all
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::dynamics::Plant;

    /// The paired fold of a decoupled plant is the entry-by-entry fold, bit for bit: entry i
    /// (0, 2, 4) A_uu + delta_s A_uuds, entry i + 1 delta_r A_uudr + delta_roll A_uudroll, the
    /// start X_prop A_X (i) and K_prop A_K (i + 1), on random commands.
    #[test]
    fn paired_fold_is_the_entry_by_entry_fold_bit_for_bit() {
        let plant = Plant::new(VehicleParams::default()).unwrap();
        let reg = &plant.regressor;
        assert!(
            reg.command_couples.is_some(),
            "the default plant is decoupled"
        );
        let c = &reg.commands;
        let mut rng = ChaCha8Rng::seed_from_u64(31);
        for k in 0..1000 {
            let mut f = || rng.gen_range(-1.0..1.0);
            let act = Actuators {
                n_rpm: 0.0,
                prop: 1.0,
                fixed_prop: (k % 2 == 0).then(|| (100.0 * f(), f())),
                delta_s: f(),
                delta_r: f(),
                delta_roll: f(),
                fin_wet: 1.0,
            };
            let (ds, dr, droll) = (act.delta_s, act.delta_r, act.delta_roll);
            let mut uu = [0.0; 6];
            let mut start = [0.0; 6];
            for i in (0..6).step_by(2) {
                uu[i] = c.uu[i] + ds * c.uu_ds[i];
                uu[i + 1] = dr * c.uu_dr[i + 1] + droll * c.uu_droll[i + 1];
                if let Some((x, q)) = act.fixed_prop {
                    start[i] = x * c.thrust[i];
                    start[i + 1] = q * c.torque[i + 1];
                }
            }
            let bits = |p: &Pairs| p.map(|x| x.to_array().map(f64::to_bits));
            let folded = reg.fold(&act);
            assert_eq!(bits(&folded.uu), bits(&pairs_of(&uu)), "{act:?}");
            assert_eq!(bits(&folded.start), bits(&pairs_of(&start)), "{act:?}");
        }
    }
}
