//! Linearisation at a trim point (paper section `slin`; MODEL.md 8).
//!
//! A and B are central-difference Jacobians of the full nonlinear Euler-state model
//! x = [x y z phi theta psi u_r v_r w_r p q r], u = [n_rpm ds1 ds2 dr1 dr2]. The paper's three
//! subsystems are then given twice: extracted from A and B (what this model really does), and
//! by the paper's own reduced formulas evaluated with this parameter set, so that the
//! difference to the numbers printed in the paper can be traced term by term.

use nalgebra::{Complex, DMatrix, DVector, SMatrix, SVector, Vector3};
use serde::Serialize;

use crate::dynamics::{Controls, EulerState, Plant};
use crate::trim::Trim;

pub type AMatrix = SMatrix<f64, 12, 12>;
pub type BMatrix = SMatrix<f64, 12, 5>;

/// Names of the Euler states and of the inputs, in matrix order.
pub const STATE_LABELS: [&str; 12] = [
    "x", "y", "z", "phi", "theta", "psi", "u_r", "v_r", "w_r", "p", "q", "r",
];
pub const INPUT_LABELS: [&str; 5] = ["n_rpm", "delta_s1", "delta_s2", "delta_r1", "delta_r2"];

/// Jacobians of the full model at a trim point.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearization {
    pub trim: Trim,
    /// d x' / d x, 1/s (units of row over column).
    pub a: AMatrix,
    /// d x' / d u (per rpm for the propeller, per rad for the fins).
    pub b: BMatrix,
}

/// A rational transfer function num(s)/den(s), coefficients highest power first.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransferFunction {
    pub num: Vec<f64>,
    pub den: Vec<f64>,
}

impl TransferFunction {
    /// Normalised so that the highest power of the denominator has coefficient 1.
    pub fn monic(mut self) -> TransferFunction {
        let lead = self.den[0];
        self.num.iter_mut().for_each(|c| *c /= lead);
        self.den.iter_mut().for_each(|c| *c /= lead);
        self
    }

    /// Drops leading numerator coefficients that are round-off next to the largest one.
    pub fn trimmed(mut self) -> TransferFunction {
        let scale = self.num.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        while self.num.len() > 1 && self.num[0].abs() <= 1e-9 * scale {
            self.num.remove(0);
        }
        self
    }

    /// Human-readable form, e.g. "6.43 / (s^3 + 0.494 s^2 + 0.690 s)".
    pub fn display(&self) -> String {
        format!("({}) / ({})", poly_text(&self.num), poly_text(&self.den))
    }
}

fn poly_text(c: &[f64]) -> String {
    let n = c.len();
    let terms: Vec<String> = c
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(i, v)| match n - 1 - i {
            0 => format!("{v:.5}"),
            1 => format!("{v:.5} s"),
            k => format!("{v:.5} s^{k}"),
        })
        .collect();
    if terms.is_empty() {
        "0".into()
    } else {
        terms.join(" + ").replace("+ -", "- ")
    }
}

/// Linearises the plant at `trim` (heading 0).
pub fn linearize(plant: &Plant, trim: &Trim) -> Linearization {
    let x0 = trim.euler_state(0.0);
    let u0 = trim.controls().to_vector();
    let f = |x: &EulerState, u: &SVector<f64, 5>| {
        plant
            .derivative_euler(x, &Controls::from_vector(u), &Vector3::zeros())
            .expect("a level trim is far from the Euler singularity")
    };
    let mut a = AMatrix::zeros();
    for j in 0..12 {
        let dx = 1e-6 * x0[j].abs().max(1.0);
        let (mut xp, mut xm) = (x0, x0);
        xp[j] += dx;
        xm[j] -= dx;
        a.set_column(j, &((f(&xp, &u0) - f(&xm, &u0)) / (2.0 * dx)));
    }
    let mut b = BMatrix::zeros();
    for j in 0..5 {
        let du = 1e-6 * u0[j].abs().max(1.0);
        let (mut up, mut um) = (u0, u0);
        up[j] += du;
        um[j] -= du;
        b.set_column(j, &((f(&x0, &up) - f(&x0, &um)) / (2.0 * du)));
    }
    Linearization { trim: *trim, a, b }
}

/// The three subsystems of the paper, in the paper's inputs: the stern and rudder inputs are
/// each fin's deflection (both fins of a pair move together), the speed input is rpm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Subsystems {
    /// z(s) / delta_s(s), m/rad, from the [q theta z] block of A.
    pub g_z: TransferFunction,
    /// psi(s) / delta_r(s), rad/rad, from the [r psi] block of A.
    pub g_psi: TransferFunction,
    /// u(s) / n(s), (m/s)/rpm, from the u block of A.
    pub g_u: TransferFunction,
}

impl Linearization {
    /// Eigenvalues of A, 1/s.
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        crate::eigen::eigenvalues_or_nan(&DMatrix::from_column_slice(12, 12, self.a.as_slice()))
    }

    /// The eigenvalue with the largest real part, if it is real, and its unit eigenvector.
    pub fn most_unstable_real_mode(&self) -> Option<(f64, SVector<f64, 12>)> {
        let lambda = self
            .eigenvalues()
            .into_iter()
            .max_by(|a, b| a.re.total_cmp(&b.re))?;
        if lambda.im.abs() > 1e-9 * lambda.re.abs().max(1e-12) {
            return None;
        }
        // The eigenvector spans the null space of A - lambda I: the right singular vector
        // of its smallest singular value.
        let shifted = DMatrix::from_column_slice(12, 12, self.a.as_slice())
            - DMatrix::<f64>::identity(12, 12) * lambda.re;
        let svd = shifted.svd(false, true);
        let v_t = svd.v_t?;
        let (i_min, _) = svd
            .singular_values
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))?;
        let v: DVector<f64> = v_t.row(i_min).transpose();
        Some((
            lambda.re,
            SVector::<f64, 12>::from_iterator(v.iter().copied()),
        ))
    }

    /// The paper's subsystems extracted from the full Jacobians.
    pub fn subsystems(&self) -> Subsystems {
        let b_stern = self.b.column(1) + self.b.column(2);
        let b_rudder = self.b.column(3) + self.b.column(4);
        Subsystems {
            g_z: self.block_tf::<3>([10, 4, 2], &b_stern.into_owned(), 2),
            g_psi: self.block_tf::<2>([11, 5], &b_rudder.into_owned(), 1),
            g_u: self.block_tf::<1>([6], &self.b.column(0).into_owned(), 0),
        }
    }

    /// c^T (sI - A_sub)^-1 b_sub for the states `idx`, output the state at position `out`.
    fn block_tf<const N: usize>(
        &self,
        idx: [usize; N],
        b: &SVector<f64, 12>,
        out: usize,
    ) -> TransferFunction {
        let a_sub = SMatrix::<f64, N, N>::from_fn(|i, j| self.a[(idx[i], idx[j])]);
        let b_sub = SVector::<f64, N>::from_fn(|i, _| b[idx[i]]);
        let mut c = SVector::<f64, N>::zeros();
        c[out] = 1.0;
        transfer_function(&a_sub, &b_sub, &c).trimmed()
    }
}

/// Transfer function c^T (sI - A)^-1 b by the Faddeev-LeVerrier recursion:
/// adj(sI - A) = sum_k N_k s^(n-1-k), N_0 = I, N_k = A N_(k-1) + c_k I, c_k = -tr(A N_(k-1))/k.
pub fn transfer_function<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    c: &SVector<f64, N>,
) -> TransferFunction {
    let mut den = vec![1.0];
    let mut num = Vec::with_capacity(N);
    let mut nk = SMatrix::<f64, N, N>::identity();
    for k in 1..=N {
        num.push((c.transpose() * nk * b)[0]);
        let an = a * nk;
        let ck = -an.trace() / k as f64;
        den.push(ck);
        nk = an + SMatrix::<f64, N, N>::identity() * ck;
    }
    TransferFunction { num, den }
}

/// The paper's reduced subsystem formulas (eqs. `etfdp`, heading and `eq_lin_speed`)
/// evaluated with this parameter set at the trim speed; fin inputs per fin, n in rpm.
pub fn paper_formulas(plant: &Plant, trim: &Trim) -> Subsystems {
    let p = plant.params();
    let u = trim.speed;
    // Depth-pitch: I' = Iyy - M_qdot, M_q = M_uq U, M_theta = -z_g W, M_delta = M_uuds U^2 per
    // fin (two fins: 2 M_uuds U^2 per deflection delta_s of each).
    let iy = p.Iyy - p.M_qdot;
    let mq = p.M_uq * u;
    let m_theta = -p.z_g * p.weight();
    let m_delta = 2.0 * p.M_uuds * u * u;
    // Eq. etfdp prints "- M_theta/I'" in the denominator; with M_theta = -z_g W that is the
    // restoring stiffness + z_g W / I' (a stable pendulum), as the paper's 0.6927 shows.
    let g_z = TransferFunction {
        num: vec![-u * m_delta / iy],
        den: vec![1.0, -mq / iy, -m_theta / iy, 0.0],
    };
    // Heading: I'' = Izz - N_rdot, N_r = N_ur U, N_delta = 2 N_uudr U^2.
    let iz = p.Izz - p.N_rdot;
    let g_psi = TransferFunction {
        num: vec![2.0 * p.N_uudr * u * u / iz],
        den: vec![1.0, -p.N_ur * u / iz, 0.0],
    };
    // Speed: (m - X_udot) u' = X_u u + a1 m_n n with X_u = 2 X_uu U (slope of X_uu u|u|) and
    // m_n = 2 n0 (slope of n^2), n0 in rev/s; per rpm divide by 60.
    let n0 = trim.n_rpm / 60.0;
    let g_u = TransferFunction {
        num: vec![p.a1 * 2.0 * n0 / 60.0],
        den: vec![p.m - p.X_udot, -2.0 * p.X_uu * u],
    };
    Subsystems { g_z, g_psi, g_u }
}

/// The subsystems exactly as the paper prints them (sec. "Linear Controllers"), for tables.
pub fn paper_printed() -> Subsystems {
    Subsystems {
        g_z: TransferFunction {
            num: vec![4.154],
            den: vec![1.0, 0.824, 0.6927, 0.0],
        },
        g_psi: TransferFunction {
            num: vec![-4.223],
            den: vec![1.0, 0.579, 0.0],
        },
        g_u: TransferFunction {
            num: vec![0.038],
            den: vec![31.41, 1.6],
        },
    }
}
