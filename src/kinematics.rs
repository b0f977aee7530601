//! Kinematics: rotation between body and NED frames, Euler-angle rates, quaternion rates.
//!
//! Paper eq. `ekin`: [x y z]' = R(Theta) nu_1, [phi theta psi]' = T(Theta) nu_2, with R the
//! zyx rotation (the paper's T_B^G) and T the Euler-rate matrix (the paper's A_B^G).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3, Vector4};
use wide::f64x2;

/// Fossen's Rzyx(phi, theta, psi): body to NED (paper's T_B^G). Angles in rad.
pub fn rotation_zyx(phi: f64, theta: f64, psi: f64) -> Matrix3<f64> {
    let (sphi, cphi) = phi.sin_cos();
    let (sth, cth) = theta.sin_cos();
    let (spsi, cpsi) = psi.sin_cos();
    Matrix3::new(
        cpsi * cth,
        -spsi * cphi + cpsi * sth * sphi,
        spsi * sphi + cpsi * cphi * sth,
        spsi * cth,
        cpsi * cphi + sphi * sth * spsi,
        -cpsi * sphi + sth * spsi * cphi,
        -sth,
        cth * sphi,
        cth * cphi,
    )
}

/// Smallest |cos(theta)| at which the Euler-rate matrix is still formed; closer to +-90 deg
/// pitch the Euler representation is singular and the caller must use quaternions.
pub const EULER_SINGULARITY_COS: f64 = 1e-9;

/// Euler-angle rate matrix T(phi, theta) (paper's A_B^G): [phi theta psi]' = T [p q r].
/// `None` at the pitch singularity (|cos theta| < [`EULER_SINGULARITY_COS`]).
pub fn euler_rate_matrix(phi: f64, theta: f64) -> Option<Matrix3<f64>> {
    let (sphi, cphi) = phi.sin_cos();
    let cth = theta.cos();
    if cth.abs() < EULER_SINGULARITY_COS {
        return None;
    }
    let tth = theta.tan();
    Some(Matrix3::new(
        1.0,
        sphi * tth,
        cphi * tth,
        0.0,
        cphi,
        -sphi,
        0.0,
        sphi / cth,
        cphi / cth,
    ))
}

/// Unit quaternion (w, x, y, z) of the zyx Euler angles, rad.
pub fn quaternion_from_euler(phi: f64, theta: f64, psi: f64) -> Vector4<f64> {
    let q = UnitQuaternion::from_euler_angles(phi, theta, psi);
    Vector4::new(q.w, q.i, q.j, q.k)
}

/// Euler angles (phi, theta, psi) in rad of a quaternion (w, x, y, z), normalised first.
/// At +-90 deg pitch this stays finite (nalgebra picks a roll/yaw split).
pub fn euler_from_quaternion(q: &Vector4<f64>) -> (f64, f64, f64) {
    unit(q).euler_angles()
}

/// Rotation body -> NED of a quaternion (w, x, y, z) of any non-zero norm: the rotation of
/// q / |q|, as R = I + s [..] with s = 2 / |q|^2. Normalising first would cost a square root
/// and four divisions in every derivative; this costs one division.
pub fn rotation_from_quaternion(q: &Vector4<f64>) -> Matrix3<f64> {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    let s = 2.0 / q.norm_squared();
    let (xs, ys, zs) = (x * s, y * s, z * s);
    let (wx, wy, wz) = (w * xs, w * ys, w * zs);
    let (xx, xy, xz) = (x * xs, x * ys, x * zs);
    let (yy, yz, zz) = (y * ys, y * zs, z * zs);
    Matrix3::new(
        1.0 - (yy + zz),
        xy - wz,
        xz + wy,
        xy + wz,
        1.0 - (xx + zz),
        yz - wx,
        xz - wy,
        yz + wx,
        1.0 - (xx + yy),
    )
}

/// Euler angles (phi, theta, psi, rad) and the rotation body -> NED of q / |q| from one
/// normalisation, for readers that need both (the simulator's outputs). The angles are
/// [`euler_from_quaternion`]'s bit for bit; the rotation is that of the normalised q, which can
/// differ from [`rotation_from_quaternion`]'s (no normalisation) in the last bits.
#[inline]
pub fn euler_and_rotation_from_quaternion(q: &Vector4<f64>) -> ((f64, f64, f64), Matrix3<f64>) {
    let rotation = unit(q).to_rotation_matrix();
    (rotation.euler_angles(), rotation.into_inner())
}

fn unit(q: &Vector4<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// Gain of the constraint term that pulls |q| back to 1, 1/s. Integrators then need no
/// renormalisation step, so CS and ME integrate the same ODE.
pub const QUATERNION_NORM_GAIN: f64 = 1.0;

/// q' = 1/2 q (x) (0, omega) + k (1 - |q|^2) q, omega = body rates [p q r] in rad/s.
///
/// Worked out as two pairs, (w', x') and (y', z'), with the halved rates: halving is exact,
/// and each lane adds its three products in the order of the written-out sums, so the result
/// is theirs bit for bit (the tests compare) in 14 pair operations instead of 32 scalar ones.
#[inline]
pub fn quaternion_rate(q: &Vector4<f64>, omega: &Vector3<f64>) -> Vector4<f64> {
    let (terms, correction) = quaternion_rate_split(q, omega);
    let [dw, dx] = (terms[0] + correction[0]).to_array();
    let [dy, dz] = (terms[1] + correction[1]).to_array();
    Vector4::new(dw, dx, dy, dz)
}

/// [`quaternion_rate`] short of its last addition: the rotation's terms and the norm
/// correction as the pairs (w', x'), (y', z'), whose lane-wise sums are the rate. A caller
/// that stores the rate in other pairs adds them in those.
#[inline(always)]
pub fn quaternion_rate_split(q: &Vector4<f64>, omega: &Vector3<f64>) -> ([f64x2; 2], [f64x2; 2]) {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    let pair = |a: f64, b: f64| f64x2::new([a, b]);
    // p, q halved as a pair: read as the pair (10, 11) of a state, where an integrator's
    // stores put them (see `Plant::derivative_held`); q, r as a pair straddled two stores.
    let [p, qr] = (pair(omega[0], omega[1]) * 0.5).to_array();
    let r = 0.5 * omega[2];
    let correction = QUATERNION_NORM_GAIN * (1.0 - q.norm_squared());
    // w' = -x p - y q - z r, x' = w p + y r - z q (halved rates), then + k (1 - |q|^2) q.
    let wx = pair(x, w) * pair(-p, p) + pair(y, y) * pair(-qr, r) + pair(z, z) * pair(-r, -qr);
    // y' = w q + z p - x r, z' = w r + x q - y p.
    let yz = pair(w, w) * pair(qr, r) + pair(z, x) * pair(p, qr) + pair(x, y) * pair(-r, -p);
    ([wx, yz], [pair(w, x) * correction, pair(y, z) * correction])
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The written-out sums of q' = 1/2 q (x) (0, omega) + k (1 - |q|^2) q.
    fn quaternion_rate_written_out(q: &Vector4<f64>, omega: &Vector3<f64>) -> Vector4<f64> {
        let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
        let (p, qr, r) = (omega[0], omega[1], omega[2]);
        let correction = QUATERNION_NORM_GAIN * (1.0 - q.norm_squared());
        Vector4::new(
            0.5 * (-x * p - y * qr - z * r) + correction * w,
            0.5 * (w * p + y * r - z * qr) + correction * x,
            0.5 * (w * qr + z * p - x * r) + correction * y,
            0.5 * (w * r + x * qr - y * p) + correction * z,
        )
    }

    #[test]
    fn paired_quaternion_rate_is_the_written_out_sums_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        for _ in 0..10_000 {
            let q = Vector4::from_fn(|_, _| rng.gen_range(-1.2..1.2));
            let omega = Vector3::from_fn(|_, _| rng.gen_range(-3.0..3.0));
            let ours = quaternion_rate(&q, &omega);
            let written = quaternion_rate_written_out(&q, &omega);
            assert_eq!(
                ours.map(f64::to_bits),
                written.map(f64::to_bits),
                "{q:?} {omega:?}"
            );
        }
    }
}
