//! Integrators for x' = f(x) over one interval with the inputs held: classical RK4 and the
//! embedded Dormand-Prince 5(4) pair with step-size control (Hairer, Norsett, Wanner,
//! "Solving ODEs I", sec. II.4 and II.5). Static sizes, no heap.

use nalgebra::SVector;

/// One classical RK4 step of length `h`.
pub fn rk4_step<const N: usize>(
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
    x: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    let k1 = f(x);
    let k2 = f(&(x + k1 * (0.5 * h)));
    let k3 = f(&(x + k2 * (0.5 * h)));
    let k4 = f(&(x + k3 * h));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

/// Tolerances and memory of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Dopri5 {
    pub rtol: f64,
    pub atol: f64,
    /// The step the last interval ended with, s; the next interval starts from it.
    pub last_step: f64,
}

/// Why the adaptive integrator gave up.
#[derive(Debug, Clone, PartialEq)]
pub enum IntegrationError {
    /// The step fell below the round-off limit: the solution is blowing up or is stiff.
    StepTooSmall { t: f64, h: f64 },
    /// A stage produced NaN or Inf.
    NonFinite { t: f64 },
    /// More than [`MAX_STEPS`] steps in one interval: the problem is stiff or blowing up,
    /// and going on would hang the caller.
    TooManySteps { t: f64 },
}

// Dormand-Prince 5(4) coefficients (Hairer-Norsett-Wanner table 5.2).
// The nodes c_i are not needed: over one interval the inputs are held, so f is autonomous.
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights: 5th-order minus embedded 4th-order solution.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Most steps (accepted or rejected) in one call of [`Dopri5::integrate`].
pub const MAX_STEPS: usize = 1_000_000;

const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;

impl Dopri5 {
    pub fn new(rtol: f64, atol: f64) -> Self {
        Dopri5 {
            rtol,
            atol,
            last_step: 0.0,
        }
    }

    /// Integrates x' = f(x) over `duration` seconds (> 0), landing exactly on its end.
    pub fn integrate<const N: usize>(
        &mut self,
        f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
        x0: &SVector<f64, N>,
        duration: f64,
    ) -> Result<SVector<f64, N>, IntegrationError> {
        let mut x = *x0;
        let mut t = 0.0;
        let mut h = if self.last_step > 0.0 {
            self.last_step.min(duration)
        } else {
            duration
        };
        let mut k1 = f(&x);
        let min_step = duration * 1e-14;
        let mut steps = 0;
        while t < duration {
            steps += 1;
            if steps > MAX_STEPS {
                return Err(IntegrationError::TooManySteps { t });
            }
            let last = t + h >= duration * (1.0 - 1e-15);
            if last {
                h = duration - t;
            }
            let k2 = f(&(x + k1 * (h * A21)));
            let k3 = f(&(x + (k1 * A31 + k2 * A32) * h));
            let k4 = f(&(x + (k1 * A41 + k2 * A42 + k3 * A43) * h));
            let k5 = f(&(x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h));
            let k6 = f(&(x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h));
            let x_new = x + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
            let k7 = f(&x_new);
            let err_vec = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
            let mut sum = 0.0;
            for i in 0..N {
                let scale = self.atol + self.rtol * x[i].abs().max(x_new[i].abs());
                let e = err_vec[i] / scale;
                sum += e * e;
            }
            let err = (sum / N as f64).sqrt();
            if !err.is_finite() {
                // A NaN stage: shrink hard; if that does not help the state itself is broken.
                if h <= min_step {
                    return Err(IntegrationError::NonFinite { t });
                }
                h *= MIN_FACTOR;
                continue;
            }
            let factor = if err == 0.0 {
                MAX_FACTOR
            } else {
                (SAFETY * err.powf(-0.2)).clamp(MIN_FACTOR, MAX_FACTOR)
            };
            if err <= 1.0 {
                t = if last { duration } else { t + h };
                x = x_new;
                k1 = k7;
                if !last {
                    self.last_step = h;
                }
                h *= factor;
            } else {
                h *= factor.min(1.0);
                if h < min_step {
                    return Err(IntegrationError::StepTooSmall { t, h });
                }
            }
        }
        Ok(x)
    }
}
