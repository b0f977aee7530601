//! The vehicle's outline: the Myring hull of the paper's Table 6 (after Prestero 2001) and its
//! four tail fins. Used only for drawings (the documentation's frames figure and `model.png`);
//! the dynamics do not depend on it (model note 2).

/// Myring hull parameters, paper Table 6 (m, except `n` and `theta`).
#[derive(Debug, Clone, Copy)]
pub struct Myring {
    /// Nose length a.
    pub a: f64,
    /// Nose offset a_offset (the part of the ideal nose the vehicle lacks).
    pub a_offset: f64,
    /// Mid-section length b.
    pub b: f64,
    /// Tail length c.
    pub c: f64,
    /// Tail offset c_offset (the cut-off tip of the tail).
    pub c_offset: f64,
    /// Exponential coefficient n of the nose.
    pub n: f64,
    /// Half the included angle at the tail, rad.
    pub theta: f64,
    /// Maximum diameter d.
    pub d: f64,
}

/// The research vehicle's hull (paper Table 6).
pub const REMUS: Myring = Myring {
    a: 0.191,
    a_offset: 0.0165,
    b: 0.654,
    c: 0.541,
    c_offset: 0.0368,
    n: 2.0,
    theta: 0.436,
    d: 0.191,
};

/// Distance of the centre of buoyancy (the body origin) aft of the nose, m (paper Section 2.1).
pub const CB_FROM_NOSE: f64 = 0.611;

/// Fin position aft of the centre of buoyancy, m (Prestero 2001: x_fin = -0.638 m).
pub const FIN_X_FROM_CB: f64 = -0.638;

impl Myring {
    /// Forward body length l_f = a + b - a_offset.
    pub fn forward_length(&self) -> f64 {
        self.a + self.b - self.a_offset
    }

    /// Vehicle length l = l_f + c - c_offset.
    pub fn length(&self) -> f64 {
        self.forward_length() + self.c - self.c_offset
    }

    /// Hull radius at `xi` metres aft of the nose (0 outside the hull).
    ///
    /// Nose: r = d/2 [1 - ((xi + a_offset - a)/a)^2]^(1/n); tail (xi > l_f), Prestero's form
    /// with (xi - l_f) in both terms (the paper prints (xi - l) in the square, a typo: with it
    /// the tail would not meet the mid-section).
    pub fn radius(&self, xi: f64) -> f64 {
        let lf = self.forward_length();
        let d = self.d;
        if !(0.0..=self.length()).contains(&xi) {
            0.0
        } else if xi < self.a - self.a_offset {
            let t = (xi + self.a_offset - self.a) / self.a;
            0.5 * d * (1.0 - t * t).max(0.0).powf(1.0 / self.n)
        } else if xi <= lf {
            0.5 * d
        } else {
            let s = xi - lf;
            let (c, tan) = (self.c, self.theta.tan());
            0.5 * d - (3.0 * d / (2.0 * c * c) - tan / c) * s * s
                + (d / c.powi(3) - tan / (c * c)) * s.powi(3)
        }
    }

    /// The upper outline (xi, r) from nose to tail in `n` steps.
    pub fn outline(&self, n: usize) -> Vec<(f64, f64)> {
        let l = self.length();
        (0..=n)
            .map(|k| {
                let xi = l * k as f64 / n as f64;
                (xi, self.radius(xi))
            })
            .collect()
    }
}

/// A schematic fin in the side view: (xi, r) corners of one fin outboard of the hull, drawn at
/// Prestero's fin position with a chord of 0.08 m and a span of 0.09 m (an indicative shape:
/// the fin's planform is not in the paper).
pub fn fin_outline(h: &Myring) -> [(f64, f64); 4] {
    let xi = CB_FROM_NOSE - FIN_X_FROM_CB;
    let (chord, span) = (0.08, 0.09);
    let r = h.radius(xi);
    [
        (xi - chord / 2.0, r),
        (xi - chord / 4.0, r + span),
        (xi + chord / 2.0, r + span),
        (xi + chord / 2.0, h.radius(xi + chord / 2.0)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_six_lengths_and_a_closed_smooth_outline() {
        // Paper Table 6 prints l_f = 0.828 m and l = 1.33 m.
        assert!((REMUS.forward_length() - 0.828).abs() < 1e-3);
        assert!((REMUS.length() - 1.33).abs() < 3e-3);
        // The nose meets the mid-section at full radius; the tail starts there too.
        let lf = REMUS.forward_length();
        assert!((REMUS.radius(REMUS.a - REMUS.a_offset) - 0.0955).abs() < 1e-3);
        assert!((REMUS.radius(lf + 1e-9) - 0.0955).abs() < 1e-6);
        // The tail's slope at its start is zero and the radius decreases to the cut-off tip.
        let tip = REMUS.radius(REMUS.length());
        assert!(tip > 0.0 && tip < 0.03, "tail tip radius {tip}");
        let o = REMUS.outline(200);
        assert!(o.windows(2).skip(120).all(|w| w[1].1 <= w[0].1 + 1e-12));
    }
}
