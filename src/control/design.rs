//! Gain design from the linearised vehicle (MODEL.md 9: "derive them from the linear models").
//!
//! The paper's reduced subsystems ([q theta z], [r psi]) leave out the heave and sway
//! velocities, and with them the Munk moments M_uw w and N_uv v that make this vehicle open-loop
//! unstable (MODEL.md 8; at 4 kn the pitch block [w q theta] has poles +0.99 and +0.23 1/s, the
//! yaw block [v r psi] +1.31 1/s). A design on G_theta(s) of the
//! reduced block would place poles of a plant that does not exist. The inner loops are therefore
//! placed on the 3-state blocks of the full Jacobian that keep the body velocity:
//! pitch x = [w q theta] from delta_s, yaw x = [v r psi] from delta_r (each fin of the pair
//! deflected by delta). With the ideal PD u = -(K_p e + K_d e'), e = -angle, the closed-loop
//! characteristic polynomial is a(s) - (K_p + K_d s) N(s), affine in (K_p, K_d). Asking for
//! (s + p3)(s^2 + 2 zeta omega s + omega^2) gives three equations linear in (K_p, K_d, p3):
//! the dominant pair lands exactly where chosen, the third pole p3 is whatever remains (and must
//! come out positive). The outer loops are checked on the whole linear cascade with the
//! derivative filters, see [`cascade_poles`].
//!
//! The design numbers and their derivation are written down in docs/autopilot-design.md.

use nalgebra::{Complex, DMatrix, Matrix3, SMatrix, SVector, Vector3};

use crate::linearize::{transfer_function, Linearization};

/// Euler-state indices (linearize::STATE_LABELS).
const IX_Y: usize = 1;
const IX_Z: usize = 2;
const IX_THETA: usize = 4;
const IX_PSI: usize = 5;
const IX_V: usize = 7;
const IX_W: usize = 8;
const IX_Q: usize = 10;
const IX_R: usize = 11;

/// Which inner loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    /// Pitch: x = [w q theta], input delta_s (each stern plane), outer state z.
    Vertical,
    /// Yaw: x = [v r psi], input delta_r (each rudder), outer state y (cross-track on a north leg).
    Horizontal,
}

impl Plane {
    fn inner_idx(self) -> [usize; 3] {
        match self {
            Plane::Vertical => [IX_W, IX_Q, IX_THETA],
            Plane::Horizontal => [IX_V, IX_R, IX_PSI],
        }
    }
    fn outer_idx(self) -> usize {
        match self {
            Plane::Vertical => IX_Z,
            Plane::Horizontal => IX_Y,
        }
    }
    fn input_cols(self) -> [usize; 2] {
        match self {
            Plane::Vertical => [1, 2],
            Plane::Horizontal => [3, 4],
        }
    }
}

/// The inner block (A 3x3, b 3) of `plane`; the controlled angle is state 2.
pub fn inner_block(lin: &Linearization, plane: Plane) -> (Matrix3<f64>, Vector3<f64>) {
    let idx = plane.inner_idx();
    let [c1, c2] = plane.input_cols();
    let a = Matrix3::from_fn(|i, j| lin.a[(idx[i], idx[j])]);
    let b = Vector3::from_fn(|i, _| lin.b[(idx[i], c1)] + lin.b[(idx[i], c2)]);
    (a, b)
}

/// The 4-state block [inner..., outer] (A 4x4, b 4).
pub fn plane_block(lin: &Linearization, plane: Plane) -> (SMatrix<f64, 4, 4>, SVector<f64, 4>) {
    let i3 = plane.inner_idx();
    let idx = [i3[0], i3[1], i3[2], plane.outer_idx()];
    let [c1, c2] = plane.input_cols();
    let a = SMatrix::<f64, 4, 4>::from_fn(|i, j| lin.a[(idx[i], idx[j])]);
    let b = SVector::<f64, 4>::from_fn(|i, _| lin.b[(idx[i], c1)] + lin.b[(idx[i], c2)]);
    (a, b)
}

/// Result of the inner-loop pole placement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InnerDesign {
    pub kp: f64,
    pub kd: f64,
    /// The real pole left over, 1/s (closed-loop pole at -third_pole).
    pub third_pole: f64,
}

/// Places the dominant pair of the inner PD loop at omega (rad/s), zeta.
pub fn place_inner(lin: &Linearization, plane: Plane, omega: f64, zeta: f64) -> InnerDesign {
    let (a, b) = inner_block(lin, plane);
    let (n_ang, n_rate, den) = inner_polynomials(&a, &b);
    // Closed loop: s^3 + (a1 - Kp na0 - Kd nr0) s^2 + (a2 - Kp na1 - Kd nr1) s + (a3 - Kp na2 - Kd nr2)
    // = s^3 + (p + 2 zeta omega) s^2 + (2 zeta omega p + omega^2) s + p omega^2.
    let m = Matrix3::new(
        n_ang[0],
        n_rate[0],
        1.0, //
        n_ang[1],
        n_rate[1],
        2.0 * zeta * omega, //
        n_ang[2],
        n_rate[2],
        omega * omega,
    );
    let rhs = Vector3::new(den[1] - 2.0 * zeta * omega, den[2] - omega * omega, den[3]);
    let x = m.lu().solve(&rhs).expect("the inner loop is controllable");
    InnerDesign {
        kp: x[0],
        kd: x[1],
        third_pole: x[2],
    }
}

/// Numerators of angle/delta and angle'/delta and the open-loop denominator (monic, s^3 first).
fn inner_polynomials(a: &Matrix3<f64>, b: &Vector3<f64>) -> ([f64; 3], [f64; 3], [f64; 4]) {
    let c_ang = Vector3::new(0.0, 0.0, 1.0);
    // The angle's rate is a row of A (theta' = cos(phi) q, psi' = cos(phi)/cos(theta) r, ...).
    let c_rate: Vector3<f64> = a.row(2).transpose();
    let tf_a = transfer_function(a, b, &c_ang);
    let tf_r = transfer_function(a, b, &c_rate);
    let arr = |v: &[f64]| [v[0], v[1], v[2]];
    (
        arr(&tf_a.num),
        arr(&tf_r.num),
        [tf_a.den[0], tf_a.den[1], tf_a.den[2], tf_a.den[3]],
    )
}

/// Closed-loop poles of the inner block under the ideal PD u = -(K_p e + K_d e'), e = -angle.
pub fn inner_poles(lin: &Linearization, plane: Plane, kp: f64, kd: f64) -> Vec<Complex<f64>> {
    let (a, b) = inner_block(lin, plane);
    let rate_row = a.row(2).into_owned();
    let mut k = rate_row * kd;
    k[2] += kp;
    // u = Kp angle + Kd angle' = k x.
    let acl = a + b * k;
    crate::eigen::eigenvalues_or_nan(&DMatrix::from_column_slice(3, 3, acl.as_slice()))
}

/// The outer law of a cascade, linearised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OuterLaw {
    /// angle_ref = -(K_p e + K_d e'_filtered), e = outer error (z_ref - z, or the cross-track
    /// error e_ct = y on a north leg).
    Pd { kp: f64, kd: f64 },
    /// Line of sight, linearised: psi_ref = -e_ct / Delta.
    Los { delta: f64 },
}

/// Poles of the whole linear cascade of `plane` at trim: plant block [inner, outer state], the
/// outer law, the inner PD (gains kp, kd), both derivatives through the first-order filter
/// s / (t_f s + 1) (outer: t_f_outer). Twelve-state couplings outside the block (roll, surge) are left out.
pub fn cascade_poles(
    lin: &Linearization,
    plane: Plane,
    outer: OuterLaw,
    kp: f64,
    kd: f64,
    t_f_outer: f64,
    t_f: f64,
) -> Vec<Complex<f64>> {
    let (a4, b4) = plane_block(lin, plane);
    // States: [x1 x2 angle outer | xf_outer xf_inner]; filter y = (e - xf)/t_f, xf' = y.
    const N: usize = 6;
    type Row = SMatrix<f64, 1, N>;
    let unit = |i: usize| {
        let mut r = Row::zeros();
        r[i] = 1.0;
        r
    };
    // Outer error: z_ref - z = -z for depth (z_ref = 0); e_ct = +y on a north leg. Both
    // enter the laws with the minus sign of MODEL.md 9: depth theta_ref = -(K e_z ...),
    // track psi_ref = -(K e_ct ...).
    let e_outer = match plane {
        Plane::Vertical => -unit(3),
        Plane::Horizontal => unit(3),
    };
    let y_outer = (e_outer - unit(4)) / t_f_outer;
    let angle_ref = match outer {
        OuterLaw::Pd { kp, kd } => -(e_outer * kp + y_outer * kd),
        OuterLaw::Los { delta } => -e_outer / delta,
    };
    let e_inner = angle_ref - unit(2);
    let y_inner = (e_inner - unit(5)) / t_f;
    let u = -(e_inner * kp + y_inner * kd);
    let mut acl = SMatrix::<f64, N, N>::zeros();
    for i in 0..4 {
        for j in 0..4 {
            acl[(i, j)] = a4[(i, j)];
        }
        let row = acl.row(i).into_owned() + u * b4[i];
        acl.set_row(i, &row);
    }
    let uses_outer_filter = matches!(outer, OuterLaw::Pd { .. });
    if uses_outer_filter {
        acl.set_row(4, &y_outer);
    } else {
        // No filter state: a pole at -1/t_f that belongs to nothing; keep it decoupled.
        acl.set_row(4, &(-unit(4) / t_f_outer));
    }
    acl.set_row(5, &y_inner);
    crate::eigen::eigenvalues_or_nan(&DMatrix::from_column_slice(N, N, acl.as_slice()))
}

/// Damping ratio of a pole (1 for a real stable pole, negative if unstable).
pub fn damping(p: &Complex<f64>) -> f64 {
    let m = p.norm();
    if m == 0.0 {
        1.0
    } else {
        -p.re / m
    }
}

/// Steady rudder per unit yaw rate, rad/(rad/s), of the linear [v r] dynamics (each rudder):
/// with v' = r' = 0, delta = -(a_rv (a_vr/a_vv) - a_rr)... solved from the 2x2 block. Used as
/// the turn feed-forward of the yaw loop.
pub fn rudder_per_yaw_rate(lin: &Linearization) -> f64 {
    let (a, b) = inner_block(lin, Plane::Horizontal);
    // 0 = a_vv v + a_vr r + b_v d ; 0 = a_rv v + a_rr r + b_r d  ->  solve [v d] for r = 1.
    let m = nalgebra::Matrix2::new(a[(0, 0)], b[0], a[(1, 0)], b[1]);
    let rhs = nalgebra::Vector2::new(-a[(0, 1)], -a[(1, 1)]);
    m.lu().solve(&rhs).expect("regular")[1]
}

/// Steady stern per unit pitch rate is not needed (level flight); for completeness the steady
/// sideslip per unit yaw rate v/r of the same solution, m/s per rad/s.
pub fn sway_per_yaw_rate(lin: &Linearization) -> f64 {
    let (a, b) = inner_block(lin, Plane::Horizontal);
    let m = nalgebra::Matrix2::new(a[(0, 0)], b[0], a[(1, 0)], b[1]);
    let rhs = nalgebra::Vector2::new(-a[(0, 1)], -a[(1, 1)]);
    m.lu().solve(&rhs).expect("regular")[0]
}

/// Roll: the [phi p] block with delta_a mixed by kappa (eq. `erollcontrol`): input column
/// kappa (B_s1 - B_s2)/2 + (1 - kappa)(B_r1 - B_r2)/2. Returns (A 2x2, b 2).
pub fn roll_block(
    lin: &Linearization,
    kappa: f64,
) -> (nalgebra::Matrix2<f64>, nalgebra::Vector2<f64>) {
    const IX_PHI: usize = 3;
    const IX_P: usize = 9;
    let idx = [IX_PHI, IX_P];
    let a = nalgebra::Matrix2::from_fn(|i, j| lin.a[(idx[i], idx[j])]);
    let b = nalgebra::Vector2::from_fn(|i, _| {
        let r = idx[i];
        kappa * (lin.b[(r, 1)] - lin.b[(r, 2)]) / 2.0
            + (1.0 - kappa) * (lin.b[(r, 3)] - lin.b[(r, 4)]) / 2.0
    });
    (a, b)
}

/// Roll PD delta_a = K_p e + K_d e' (e = -phi): for a chosen K_p, the K_d that gives damping
/// `zeta`, and the resulting natural frequency (rad/s):
/// s^2 + (b K_d - a_pp) s + (b K_p - a_pphi) (with phi' = p at trim).
pub fn place_roll(lin: &Linearization, kappa: f64, kp: f64, zeta: f64) -> (f64, f64) {
    let (a, b) = roll_block(lin, kappa);
    let bp = b[1];
    let omega2 = bp * kp * a[(0, 1)] - a[(1, 0)];
    let omega = omega2.sqrt();
    let kd = (2.0 * zeta * omega + a[(1, 1)]) / (bp * a[(0, 1)]);
    (kd, omega)
}

/// Poles of the roll block under delta_a = -(K_p phi + K_d phi').
pub fn roll_poles(lin: &Linearization, kappa: f64, kp: f64, kd: f64) -> Vec<Complex<f64>> {
    let (a, b) = roll_block(lin, kappa);
    let k = a.row(0) * kd + nalgebra::RowVector2::new(kp, 0.0);
    let acl = a - b * k;
    crate::eigen::eigenvalues_or_nan(&DMatrix::from_column_slice(2, 2, acl.as_slice()))
}

/// Closed-loop pole of the speed loop u' = a u + b n, n = n_ff + K_p e_u + K_d e_u':
/// s = -(b K_p - a) / (1 + b K_d), 1/s (returned as the positive rate).
pub fn speed_pole(lin: &Linearization, kp: f64, kd: f64) -> f64 {
    const IX_U: usize = 6;
    let a = lin.a[(IX_U, IX_U)];
    let b = lin.b[(IX_U, 0)];
    (b * kp - a) / (1.0 + b * kd)
}

/// The K_p that puts the speed pole at `rate` (1/s) for a given K_d.
pub fn place_speed(lin: &Linearization, rate: f64, kd: f64) -> f64 {
    const IX_U: usize = 6;
    let a = lin.a[(IX_U, IX_U)];
    let b = lin.b[(IX_U, 0)];
    (rate * (1.0 + b * kd) + a) / b
}
