//! The vehicle floating at rest at the free surface (MODEL.md 12): where a mission starts
//! and ends.
//!
//! At rest, with roll 0 (the hull is symmetric port-starboard and z_g > 0 keeps it upright),
//! two equations decide the float: the heave force (W - B V_sub/V_hull) cos(theta) = 0 and the
//! pitch moment of the buoyancy at the submerged centroid against the weight at the CG. The
//! unknowns are the CB depth z and the pitch theta; damped Newton with a central-difference
//! Jacobian, as [`crate::trim()`] does for level flight.

use nalgebra::{Matrix2, Vector2, Vector3, Vector6};

use crate::dynamics::{down_in_body, mass_matrix, Controls, Plant, State};
use crate::error::ModelError;
use crate::kinematics::rotation_zyx;
use crate::sim::InitialCondition;

/// Residual below which the float is accepted: N and N m, far below one gram's weight.
pub const FLOAT_TOLERANCE: f64 = 1e-9;
const MAX_ITERATIONS: usize = 60;

/// The float equilibrium at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Float {
    /// Depth of the CB (the body origin) below the surface, m (positive: the axis is under water).
    pub depth: f64,
    /// Pitch, rad (positive: nose up).
    pub theta: f64,
    /// Submerged fraction of the hull volume there, V_sub / V_hull (= W / B).
    pub immersed_fraction: f64,
    /// Final residual (max norm of heave force and pitch moment), N or N m.
    pub residual: f64,
}

impl Float {
    /// At rest, floating at `(north, east)` m with heading `psi` (rad).
    pub fn initial_condition(&self, north: f64, east: f64, psi: f64) -> InitialCondition {
        InitialCondition {
            position: [north, east, self.depth],
            euler: [0.0, self.theta, psi],
            nu_r: [0.0; 6],
        }
    }

    pub fn state(&self, north: f64, east: f64, psi: f64) -> State {
        self.initial_condition(north, east, psi).to_state()
    }
}

/// Heave force and pitch moment (N, N m) at rest at depth `z` and pitch `theta`: the
/// accelerations times the mass matrix, so only the hydrostatics are left.
fn residual(plant: &Plant, x: &Vector2<f64>) -> Vector2<f64> {
    let down: Vector3<f64> = down_in_body(&rotation_zyx(0.0, x[1], 0.0));
    let acc = plant.acceleration_at_depth(x[0], &Vector6::zeros(), &down, &Controls::default());
    let tau = mass_matrix(plant.params()) * acc;
    Vector2::new(tau[2], tau[4])
}

/// Solves the float at rest. Errors when the vehicle cannot float: the free surface off, or
/// B <= W (it sinks).
pub fn float_equilibrium(plant: &Plant) -> Result<Float, ModelError> {
    let p = plant.params();
    if p.free_surface == 0.0 {
        return Err(ModelError::Trim(
            "no float with free_surface = 0: the water has no top".into(),
        ));
    }
    let w = p.weight();
    if p.B <= w {
        return Err(ModelError::Trim(format!(
            "the vehicle does not float: B = {} N <= W = {w} N",
            p.B
        )));
    }
    // Level, axis in the water plane: the float is a few centimetres away.
    let mut x = Vector2::new(0.0, 0.0);
    let mut f = residual(plant, &x);
    let mut norm = f.amax();
    let mut iterations = 0;
    while norm > FLOAT_TOLERANCE {
        if iterations == MAX_ITERATIONS {
            return Err(ModelError::Trim(format!(
                "float: no convergence after {MAX_ITERATIONS} Newton iterations (residual {norm:.3e})"
            )));
        }
        iterations += 1;
        let mut jac = Matrix2::zeros();
        for j in 0..2 {
            let dx = 1e-7;
            let (mut xp, mut xm) = (x, x);
            xp[j] += dx;
            xm[j] -= dx;
            jac.set_column(
                j,
                &((residual(plant, &xp) - residual(plant, &xm)) / (2.0 * dx)),
            );
        }
        let step = jac.lu().solve(&f).ok_or_else(|| {
            ModelError::Trim(format!("float: singular Jacobian (iteration {iterations})"))
        })?;
        let mut lambda = 1.0;
        loop {
            let candidate = x - step * lambda;
            let fc = residual(plant, &candidate);
            if fc.amax().is_finite() && fc.amax() < norm {
                (x, f, norm) = (candidate, fc, fc.amax());
                break;
            }
            lambda *= 0.5;
            if lambda < 1e-6 {
                if norm < 1e3 * FLOAT_TOLERANCE {
                    break;
                }
                return Err(ModelError::Trim(format!(
                    "float: Newton stalled after {iterations} iterations (residual {norm:.3e})"
                )));
            }
        }
        if lambda < 1e-6 {
            break;
        }
    }
    let down = down_in_body(&rotation_zyx(0.0, x[1], 0.0));
    Ok(Float {
        depth: x[0],
        theta: x[1],
        immersed_fraction: plant.immersion(x[0], &down).volume_fraction,
        residual: norm,
    })
}
