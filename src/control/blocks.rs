//! Discrete building blocks of the autopilot: a first-order low-pass, a first-order filtered
//! derivative, a PD(+I) law with output saturation and anti-windup, and the sliding-mode law.
//!
//! Every block owns its state and is advanced with `step(.., dt)`; none allocates. All are
//! discretised with backward Euler, which is unconditionally stable for any dt > 0.

use serde::{Deserialize, Serialize};

/// Wraps an angle to (-pi, pi].
pub fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let shifted = a + PI;
    // Within a turn either side of -pi (every call of a control step: a difference of two
    // wrapped angles), rem_euclid's software fmod (~70 instructions) is exact and returns
    // `shifted`, `shifted + TAU` or `shifted - TAU` (Sterbenz: exact), computed here directly.
    let r = if (0.0..TAU).contains(&shifted) {
        shifted - PI
    } else if shifted < 0.0 && shifted > -TAU {
        (shifted + TAU) - PI
    } else if (TAU..2.0 * TAU).contains(&shifted) {
        (shifted - TAU) - PI
    } else {
        shifted.rem_euclid(TAU) - PI
    };
    if r <= -PI {
        r + TAU
    } else {
        r
    }
}

/// First-order low-pass y' = (x - y) / tau (tau = 0: pass-through).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LowPass {
    pub tau: f64,
    y: Option<f64>,
}

impl LowPass {
    pub fn new(tau: f64) -> Self {
        LowPass { tau, y: None }
    }

    /// Starts the filter at `y` (no transient from the first sample).
    pub fn reset(&mut self, y: f64) {
        self.y = Some(y);
    }

    pub fn value(&self) -> Option<f64> {
        self.y
    }

    pub fn step(&mut self, x: f64, dt: f64) -> f64 {
        let y = match self.y {
            None => x,
            Some(_) if self.tau <= 0.0 => x,
            Some(y) => (self.tau * y + dt * x) / (self.tau + dt),
        };
        self.y = Some(y);
        y
    }
}

/// Filtered derivative: the output y approximates e' through T_f y' + y = e', i.e.
/// D(s) = s / (T_f s + 1). The first sample initialises the filter with zero output (no kick).
/// `angle = true` differences wrapped angles (an error crossing +-pi stays continuous).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FilteredDerivative {
    pub t_f: f64,
    pub angle: bool,
    prev: Option<f64>,
    y: f64,
}

impl FilteredDerivative {
    pub fn new(t_f: f64, angle: bool) -> Self {
        FilteredDerivative {
            t_f,
            angle,
            prev: None,
            y: 0.0,
        }
    }

    pub fn reset(&mut self) {
        self.prev = None;
        self.y = 0.0;
    }

    pub fn value(&self) -> f64 {
        self.y
    }

    pub fn step(&mut self, e: f64, dt: f64) -> f64 {
        if let Some(prev) = self.prev {
            let de = if self.angle {
                wrap_pi(e - prev)
            } else {
                e - prev
            };
            // Backward Euler of T_f y' + y = e': (T_f + dt) y_k = T_f y_(k-1) + de.
            self.y = (self.t_f * self.y + de) / (self.t_f + dt);
        }
        self.prev = Some(e);
        self.y
    }
}

/// u = sign * (K_p e + K_d e'_filtered + K_i int e) + u_ff, clamped to [lo, hi].
///
/// The integrator (if K_i != 0) uses conditional integration with back-calculation: while the
/// output is saturated and the error would drive it further into saturation, the integral is
/// not advanced (anti-windup).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pd {
    pub kp: f64,
    pub kd: f64,
    pub ki: f64,
    /// -1 for the laws written u = -(K_p e + K_d e') (paper eqs. `edcl`, `epcl`, `eycl`).
    pub sign: f64,
    pub lo: f64,
    pub hi: f64,
    deriv: FilteredDerivative,
    integral: f64,
    saturated: bool,
}

impl Pd {
    pub fn new(kp: f64, kd: f64, t_f: f64, sign: f64, limit: f64, angle: bool) -> Self {
        Pd {
            kp,
            kd,
            ki: 0.0,
            sign,
            lo: -limit,
            hi: limit,
            deriv: FilteredDerivative::new(t_f, angle),
            integral: 0.0,
            saturated: false,
        }
    }

    pub fn with_integral(mut self, ki: f64) -> Self {
        self.ki = ki;
        self
    }

    pub fn with_range(mut self, lo: f64, hi: f64) -> Self {
        self.lo = lo;
        self.hi = hi;
        self
    }

    pub fn reset(&mut self) {
        self.deriv.reset();
        self.integral = 0.0;
        self.saturated = false;
    }

    /// Whether the last output was clamped.
    pub fn saturated(&self) -> bool {
        self.saturated
    }

    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// One step with error `e` and feed-forward `u_ff` added before the clamp.
    pub fn step(&mut self, e: f64, u_ff: f64, dt: f64) -> f64 {
        let de = self.deriv.step(e, dt);
        let unsat = |i: f64| u_ff + self.sign * (self.kp * e + self.kd * de + self.ki * i);
        if self.ki != 0.0 {
            let trial = self.integral + e * dt;
            let u_trial = unsat(trial);
            // Integrate only if the output stays inside the limits, or the error unwinds it.
            let inside = u_trial > self.lo && u_trial < self.hi;
            let unwinding = (u_trial >= self.hi && self.sign * self.ki * e < 0.0)
                || (u_trial <= self.lo && self.sign * self.ki * e > 0.0);
            if inside || unwinding {
                self.integral = trial;
            }
        }
        let u = unsat(self.integral);
        let c = u.clamp(self.lo, self.hi);
        self.saturated = c != u;
        c
    }
}

/// Saturation function sat(x) = clamp(x, -1, 1); with a zero boundary layer, sign(x).
pub fn sat_phi(s: f64, phi: f64) -> f64 {
    if phi > 0.0 {
        (s / phi).clamp(-1.0, 1.0)
    } else if s > 0.0 {
        1.0
    } else if s < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Sliding-mode law (paper eqs. `eslidsurp`, `eslidup`): s = gamma1 e' + gamma2 e,
/// u = u_ff + sign * gamma3 sat(s / Phi), clamped to +-limit.
/// `sign = -1` for the fins, whose moment is negative (M_uuds, N_uudr < 0): MODEL.md 9's signs,
/// the same as the PD laws; the paper's "gamma3 sgn(s)" is this with gamma3 taken negative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlidingMode {
    pub gamma1: f64,
    pub gamma2: f64,
    pub gamma3: f64,
    pub phi: f64,
    pub sign: f64,
    pub limit: f64,
    deriv: FilteredDerivative,
    surface: f64,
}

impl SlidingMode {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gamma1: f64,
        gamma2: f64,
        gamma3: f64,
        phi: f64,
        t_f: f64,
        sign: f64,
        limit: f64,
        angle: bool,
    ) -> Self {
        SlidingMode {
            gamma1,
            gamma2,
            gamma3,
            phi,
            sign,
            limit,
            deriv: FilteredDerivative::new(t_f, angle),
            surface: 0.0,
        }
    }

    pub fn reset(&mut self) {
        self.deriv.reset();
        self.surface = 0.0;
    }

    /// The last sliding variable s.
    pub fn surface(&self) -> f64 {
        self.surface
    }

    pub fn step(&mut self, e: f64, u_ff: f64, dt: f64) -> f64 {
        let de = self.deriv.step(e, dt);
        self.surface = self.gamma1 * de + self.gamma2 * e;
        let u = u_ff + self.sign * self.gamma3 * sat_phi(self.surface, self.phi);
        u.clamp(-self.limit, self.limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_is_in_range() {
        for k in -20..20 {
            let a = f64::from(k) * 0.77;
            let w = wrap_pi(a);
            assert!(w > -std::f64::consts::PI - 1e-12 && w <= std::f64::consts::PI);
            assert!(
                ((a - w) / std::f64::consts::TAU).fract().abs() < 1e-9
                    || ((a - w) / std::f64::consts::TAU).fract().abs() > 1.0 - 1e-9
            );
        }
    }

    /// The short cut for angles within a turn of -pi gives what the general formula gives,
    /// bit for bit, at and around the ends of its range and across several turns.
    #[test]
    fn wrap_short_cut_is_the_general_formula() {
        use std::f64::consts::{PI, TAU};
        let general = |a: f64| {
            let r = (a + PI).rem_euclid(TAU) - PI;
            if r <= -PI {
                r + TAU
            } else {
                r
            }
        };
        let mut angles = vec![
            0.0,
            -0.0,
            PI,
            -PI,
            TAU,
            -TAU,
            3.0 * PI,
            f64::INFINITY,
            f64::NAN,
        ];
        for edge in [-PI, PI, 3.0 * PI, -3.0 * PI, 5.0 * PI, -5.0 * PI] {
            let mut up = edge;
            let mut down = edge;
            for _ in 0..8 {
                up = f64::from_bits(up.to_bits() + 1);
                down = f64::from_bits(down.to_bits() - 1);
                angles.extend([up, down]);
            }
        }
        for edge in [-TAU, 2.0 * TAU] {
            angles.extend([edge - PI, 2.0 * PI - edge, -edge - PI]);
        }
        angles.extend((-12000..12000).map(|k| f64::from(k) * 0.00317));
        for a in angles {
            let (w, g) = (wrap_pi(a), general(a));
            assert!(
                w.to_bits() == g.to_bits() || (w.is_nan() && g.is_nan()),
                "{a}: {w} vs {g}"
            );
        }
    }

    #[test]
    fn derivative_of_a_ramp_converges_to_its_slope() {
        let mut d = FilteredDerivative::new(0.05, false);
        let mut y = 0.0;
        for k in 0..200 {
            y = d.step(0.3 * f64::from(k) * 0.01, 0.01);
        }
        assert!((y - 0.3).abs() < 1e-9, "{y}");
    }

    #[test]
    fn pd_saturates_and_integral_does_not_wind_up() {
        let mut pd = Pd::new(1.0, 0.0, 0.05, 1.0, 0.5, false).with_integral(1.0);
        for _ in 0..1000 {
            let u = pd.step(2.0, 0.0, 0.01);
            assert!(u <= 0.5);
        }
        // The integral stopped growing once the output hit the limit.
        assert!(pd.integral() < 0.01, "{}", pd.integral());
        // A negative error unwinds immediately.
        let u = pd.step(-0.2, 0.0, 0.01);
        assert!(u < 0.0);
    }

    #[test]
    fn smc_is_a_clamped_high_gain_law() {
        let mut s = SlidingMode::new(1.0, 2.0, 0.2, 0.1, 0.05, -1.0, 0.26, false);
        assert_eq!(s.step(1.0, 0.0, 0.01), -0.2);
        s.reset();
        let u = s.step(0.01, 0.0, 0.01);
        assert!((u + 0.2 * 0.02 / 0.1).abs() < 1e-12);
        assert_eq!(sat_phi(-3.0, 0.0), -1.0);
    }
}
