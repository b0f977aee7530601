//! Level-flight trim (paper section `strim`; MODEL.md 8): the full nonlinear model solved by
//! damped Newton-Raphson, not the paper's reduced small-angle equations.
//!
//! Straight and level at speed U through the water: p = q = r = 0, nu_r' = 0, z' = 0.
//! Unknowns alpha, beta, phi, theta, n, delta_s (= delta_s1 = delta_s2), delta_r
//! (= delta_r1 = delta_r2), with u_r = U cos(alpha) cos(beta), v_r = U sin(beta),
//! w_r = U sin(alpha) cos(beta): seven equations for seven unknowns.

use nalgebra::{SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::dynamics::{Controls, EulerState, Plant, State};
use crate::error::ModelError;
use crate::sim::InitialCondition;

type Unknowns = SVector<f64, 7>;

/// Residual norm (max of |accelerations| in m/s^2, rad/s^2 and |z'| in m/s) that counts as
/// an equilibrium: a few ulps of the largest force terms over the mass.
pub const TRIM_TOLERANCE: f64 = 1e-12;
const MAX_ITERATIONS: usize = 50;

/// A level-flight equilibrium.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Trim {
    /// Speed through water, m/s.
    pub speed: f64,
    /// Angle of attack, rad.
    pub alpha: f64,
    /// Side-slip angle, rad.
    pub beta: f64,
    /// Roll, rad.
    pub phi: f64,
    /// Pitch, rad.
    pub theta: f64,
    /// Propeller speed, rpm.
    pub n_rpm: f64,
    /// Each stern plane's deflection, rad.
    pub delta_s: f64,
    /// Each rudder's deflection, rad.
    pub delta_r: f64,
    /// Final residual (max norm), see [`TRIM_TOLERANCE`].
    pub residual: f64,
    /// Newton iterations used.
    pub iterations: usize,
}

impl Trim {
    /// Velocities relative to water [u_r, v_r, w_r], m/s.
    pub fn velocity(&self) -> Vector3<f64> {
        velocity(self.speed, self.alpha, self.beta)
    }

    /// The trim commands.
    pub fn controls(&self) -> Controls {
        Controls {
            n_rpm: self.n_rpm,
            delta_s1: self.delta_s,
            delta_s2: self.delta_s,
            delta_r1: self.delta_r,
            delta_r2: self.delta_r,
        }
    }

    /// Trim as an Euler state at the origin with heading `psi` (rad).
    pub fn euler_state(&self, psi: f64) -> EulerState {
        let v = self.velocity();
        let mut s = EulerState::zeros();
        s[3] = self.phi;
        s[4] = self.theta;
        s[5] = psi;
        s[6] = v[0];
        s[7] = v[1];
        s[8] = v[2];
        s
    }

    /// Trim as an initial condition at `position` (m) with heading `psi` (rad).
    pub fn initial_condition(&self, position: [f64; 3], psi: f64) -> InitialCondition {
        let v = self.velocity();
        InitialCondition {
            position,
            euler: [self.phi, self.theta, psi],
            nu_r: [v[0], v[1], v[2], 0.0, 0.0, 0.0],
        }
    }

    /// Trim as a simulation (quaternion) state.
    pub fn state(&self, position: [f64; 3], psi: f64) -> State {
        self.initial_condition(position, psi).to_state()
    }
}

fn velocity(speed: f64, alpha: f64, beta: f64) -> Vector3<f64> {
    Vector3::new(
        speed * alpha.cos() * beta.cos(),
        speed * beta.sin(),
        speed * alpha.sin() * beta.cos(),
    )
}

fn controls_of(x: &Unknowns) -> Controls {
    Controls {
        n_rpm: x[4] * 60.0,
        delta_s1: x[5],
        delta_s2: x[5],
        delta_r1: x[6],
        delta_r2: x[6],
    }
}

/// The seven trim equations: the six accelerations and the depth rate.
fn residual(plant: &Plant, speed: f64, x: &Unknowns) -> Unknowns {
    let v = velocity(speed, x[0], x[1]);
    let mut s = EulerState::zeros();
    s[3] = x[2];
    s[4] = x[3];
    s[6] = v[0];
    s[7] = v[1];
    s[8] = v[2];
    let d = plant
        .derivative_euler(&s, &controls_of(x), &Vector3::zeros())
        .unwrap_or_else(|| EulerState::repeat(f64::NAN));
    Unknowns::from([d[6], d[7], d[8], d[9], d[10], d[11], d[2]])
}

/// Solves the level-flight trim at `speed` m/s through still water.
pub fn trim(plant: &Plant, speed: f64) -> Result<Trim, ModelError> {
    if !(speed.is_finite() && speed > 0.0) {
        return Err(ModelError::Trim(format!(
            "speed must be finite and > 0 m/s, got {speed}"
        )));
    }
    let p = plant.params();
    // Start from the drag balance a1 n^2 = -X_uu U^2; the other unknowns start level.
    let drag = -p.X_uu * speed * speed;
    let n0 = if p.prop_model != 0.0 {
        // Open-water curves (MODEL.md 12): thrust grows with n at a fixed speed, so bisect
        // thrust(n, U) = drag on [0, rpm_limit] (the limit itself if even that is short).
        let (mut lo, mut hi) = (0.0, p.rpm_limit);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if plant.thrust(mid, speed) < drag {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        if plant.thrust(hi, speed) < drag {
            f64::INFINITY
        } else {
            hi / 60.0
        }
    } else if p.a1 > 0.0 {
        (drag / p.a1).max(0.0).sqrt()
    } else {
        0.0
    };
    if n0 * 60.0 > p.rpm_limit {
        return Err(ModelError::Trim(format!(
            "infeasible speed {speed} m/s: the drag balance alone needs n = {:.0} rpm beyond rpm_limit {} rpm",
            n0 * 60.0,
            p.rpm_limit
        )));
    }
    let mut x = Unknowns::from([0.0, 0.0, 0.0, 0.0, n0, 0.0, 0.0]);
    let mut f = residual(plant, speed, &x);
    let mut norm = f.amax();
    let mut iterations = 0;
    while norm > TRIM_TOLERANCE {
        if iterations == MAX_ITERATIONS {
            return Err(ModelError::Trim(format!(
                "no convergence at {speed} m/s after {MAX_ITERATIONS} Newton iterations (residual {norm:.3e})"
            )));
        }
        iterations += 1;
        let jac = jacobian(plant, speed, &x);
        let step = jac.lu().solve(&f).ok_or_else(|| {
            ModelError::Trim(format!(
                "singular trim Jacobian at {speed} m/s (iteration {iterations})"
            ))
        })?;
        // Damped Newton: halve the step until the residual falls.
        let mut lambda = 1.0;
        loop {
            let candidate = x - step * lambda;
            let fc = residual(plant, speed, &candidate);
            let nc = fc.amax();
            if nc.is_finite() && nc < norm {
                x = candidate;
                f = fc;
                norm = nc;
                break;
            }
            lambda *= 0.5;
            if lambda < 1e-6 {
                if norm < 1e3 * TRIM_TOLERANCE {
                    // Round-off floor reached just above the tolerance: accept it, reported.
                    return finish(plant, speed, &x, norm, iterations);
                }
                return Err(ModelError::Trim(format!(
                    "Newton stalled at {speed} m/s after {iterations} iterations (residual {norm:.3e})"
                )));
            }
        }
    }
    finish(plant, speed, &x, norm, iterations)
}

fn finish(
    plant: &Plant,
    speed: f64,
    x: &Unknowns,
    residual: f64,
    iterations: usize,
) -> Result<Trim, ModelError> {
    let p = plant.params();
    let t = Trim {
        speed,
        alpha: x[0],
        beta: x[1],
        phi: x[2],
        theta: x[3],
        n_rpm: x[4] * 60.0,
        delta_s: x[5],
        delta_r: x[6],
        residual,
        iterations,
    };
    if t.n_rpm.abs() > p.rpm_limit {
        return Err(ModelError::Trim(format!(
            "infeasible speed {speed} m/s: needs n = {:.1} rpm beyond rpm_limit {} rpm",
            t.n_rpm, p.rpm_limit
        )));
    }
    for (name, d) in [("delta_s", t.delta_s), ("delta_r", t.delta_r)] {
        if d.abs() > p.fin_limit {
            return Err(ModelError::Trim(format!(
                "infeasible speed {speed} m/s: needs {name} = {:.3} deg beyond fin_limit {:.3} deg",
                d.to_degrees(),
                p.fin_limit.to_degrees()
            )));
        }
    }
    if t.phi.abs() > std::f64::consts::FRAC_PI_4 || t.theta.abs() > std::f64::consts::FRAC_PI_4 {
        return Err(ModelError::Trim(format!(
            "no level flight at {speed} m/s: the equilibrium found has phi = {:.1} deg, theta = {:.1} deg",
            t.phi.to_degrees(),
            t.theta.to_degrees()
        )));
    }
    Ok(t)
}

/// Central-difference Jacobian of the residual.
fn jacobian(plant: &Plant, speed: f64, x: &Unknowns) -> SMatrix<f64, 7, 7> {
    let mut jac = SMatrix::<f64, 7, 7>::zeros();
    for j in 0..7 {
        let dx = 1e-6 * x[j].abs().max(1.0);
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += dx;
        xm[j] -= dx;
        let col = (residual(plant, speed, &xp) - residual(plant, speed, &xm)) / (2.0 * dx);
        jac.set_column(j, &col);
    }
    jac
}
