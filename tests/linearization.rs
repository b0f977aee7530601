//! Linearisation: finite-difference Jacobians against analytic entries, the transfer-function
//! algebra against direct evaluation, and the subsystems against the paper's printed numbers.

mod common;

use auv_fmu::linearize::{linearize, paper_formulas, paper_printed, transfer_function};
use common::*;
use nalgebra::{Complex, Matrix3, Vector3};

#[test]
fn jacobian_matches_analytic_kinematic_entries() {
    let plant = default_plant();
    let t = trim_4kn(&plant);
    let lin = linearize(&plant, &t);
    let v = t.velocity();
    let (sphi, cphi) = t.phi.sin_cos();
    let (sth, cth) = t.theta.sin_cos();
    // z' = -sin(theta) u_r + cos(theta) sin(phi) v_r + cos(theta) cos(phi) w_r
    let dz_dtheta = -cth * v[0] - sth * sphi * v[1] - sth * cphi * v[2];
    assert!(
        (lin.a[(2, 4)] - dz_dtheta).abs() < 1e-8,
        "{} vs {dz_dtheta}",
        lin.a[(2, 4)]
    );
    assert!((lin.a[(2, 8)] - cth * cphi).abs() < 1e-8);
    // psi' = (sin(phi) q + cos(phi) r) / cos(theta)
    assert!((lin.a[(5, 11)] - cphi / cth).abs() < 1e-8);
    assert!((lin.a[(5, 10)] - sphi / cth).abs() < 1e-8);
    // Nothing depends on x, y or psi: a level trim is the same anywhere, in any heading but
    // for the position rates.
    for i in 3..12 {
        for j in [0, 1] {
            assert_eq!(lin.a[(i, j)], 0.0);
        }
    }
}

#[test]
fn transfer_function_equals_direct_evaluation() {
    let a = Matrix3::new(-0.5, 0.2, 0.0, 1.0, 0.0, 0.3, 0.0, -2.0, -0.1);
    let b = Vector3::new(1.5, -0.2, 0.4);
    let c = Vector3::new(0.0, 0.3, 1.0);
    let tf = transfer_function(&a, &b, &c);
    let s = Complex::new(0.3, 0.7);
    let eval = |p: &[f64]| p.iter().fold(Complex::new(0.0, 0.0), |acc, &k| acc * s + k);
    let ours = eval(&tf.num) / eval(&tf.den);
    let sia = Matrix3::<Complex<f64>>::identity() * s - a.map(|x| Complex::new(x, 0.0));
    let direct = (c.map(|x| Complex::new(x, 0.0)).transpose()
        * sia.try_inverse().unwrap()
        * b.map(|x| Complex::new(x, 0.0)))[0];
    assert!((ours - direct).norm() < 1e-12, "{ours} vs {direct}");
}

#[test]
fn subsystems_beside_the_paper() {
    let plant = default_plant();
    let t = trim_4kn(&plant);
    let p = plant.params();
    let formulas = paper_formulas(&plant, &t);
    let printed = paper_printed();
    // The pitch stiffness z_g W / (Iyy - M_qdot) is the one depth-plane coefficient the paper's
    // table reproduces: 0.6896 against its printed 0.6927 (within 1 %).
    let stiffness = p.z_g * p.weight() / (p.Iyy - p.M_qdot);
    assert!((formulas.g_z.den[2] - stiffness).abs() < 1e-12);
    assert!((stiffness - printed.g_z.den[2]).abs() / printed.g_z.den[2] < 0.01);
    // Its damping does not: M_uq U / (Iyy - M_qdot) = 0.494 against the printed 0.824.
    assert!((formulas.g_z.den[1] - 0.494).abs() < 1e-3);
    // Speed: the printed time constant 31.41 is m - X_udot (within 0.1 %).
    assert!((formulas.g_u.den[0] - printed.g_u.den[0]).abs() / printed.g_u.den[0] < 1e-3);

    // The full model's blocks: the speed pole agrees with the reduced formula within 1 %,
    // and the heading block has the integrator of psi' = r.
    let lin = linearize(&plant, &t);
    let ours = lin.subsystems();
    let pole = |tf: &auv_fmu::linearize::TransferFunction| tf.den[1] / tf.den[0];
    assert!((pole(&ours.g_u) - pole(&formulas.g_u)).abs() / pole(&formulas.g_u) < 0.01);
    assert!(ours.g_psi.den.last().unwrap().abs() < 1e-9);
    assert!(ours.g_z.den.last().unwrap().abs() < 1e-9);
}
