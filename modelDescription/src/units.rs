//! Unit texts ("kg.m^2/rad", "rpm") to FMI 2.0 unit definitions.
//!
//! A unit text is a product of tokens joined by '.', each with an optional power '^k'; every
//! '/' divides by what follows (so "kg/m/rad" is kg/(m rad)). Tokens: kg, m, s, rad, N, rev
//! (one revolution, 2 pi rad), min (60 s), 1; "rpm" is rev/min. FMI 2.0 section 2.2.2:
//! value in base units = factor * value + offset.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use crate::table::Unit;

/// Exponents in FMI's order kg, m, s, A, K, mol, cd, rad, and the factor to the base units.
pub fn unit_of(text: &str) -> Option<([i32; 8], f64)> {
    if text == "rpm" {
        return unit_of("rev/min");
    }
    let mut exps = [0i32; 8];
    let mut factor = 1.0;
    for (k, part) in text.split('/').enumerate() {
        let sign = if k == 0 { 1 } else { -1 };
        for token in part.split('.') {
            let (name, power) = match token.split_once('^') {
                Some((n, p)) => (n, p.parse::<i32>().ok()?),
                None => (token, 1),
            };
            let power = sign * power;
            let (base, f): ([i32; 8], f64) = match name {
                "1" => ([0; 8], 1.0),
                "kg" => ([1, 0, 0, 0, 0, 0, 0, 0], 1.0),
                "m" => ([0, 1, 0, 0, 0, 0, 0, 0], 1.0),
                "s" => ([0, 0, 1, 0, 0, 0, 0, 0], 1.0),
                "rad" => ([0, 0, 0, 0, 0, 0, 0, 1], 1.0),
                "N" => ([1, 1, -2, 0, 0, 0, 0, 0], 1.0),
                "rev" => ([0, 0, 0, 0, 0, 0, 0, 1], 2.0 * PI),
                "min" => ([0, 0, 1, 0, 0, 0, 0, 0], 60.0),
                _ => return None,
            };
            for i in 0..8 {
                exps[i] += base[i] * power;
            }
            factor *= integer_power(f, power);
        }
    }
    Some((exps, factor))
}

/// `base^power` by repeated squaring, then one division for a negative power: only IEEE-754
/// multiplications and divisions, each correctly rounded, so the factor (and with it the
/// GUID) is the same bits on every platform. (`f64::powi` is documented as of unspecified
/// precision, free to differ between platforms.) The operation order is that of the usual
/// `__powidf2`, so the factors are the ones `powi` gave on linux64.
fn integer_power(base: f64, power: i32) -> f64 {
    let mut result = 1.0;
    let mut square = base;
    let mut n = power.unsigned_abs();
    loop {
        if n & 1 == 1 {
            result *= square;
        }
        n >>= 1;
        if n == 0 {
            break;
        }
        square *= square;
    }
    if power < 0 {
        1.0 / result
    } else {
        result
    }
}

/// The display unit of a unit text: angles and angular rates are shown in degrees.
pub fn display_unit_of(text: &str) -> Option<&'static str> {
    match text {
        "rad" => Some("deg"),
        "rad/s" => Some("deg/s"),
        _ => None,
    }
}

/// The units a table uses, collected once each, in name order.
#[derive(Debug, Default)]
pub struct UnitSet {
    units: BTreeMap<&'static str, Unit>,
}

impl UnitSet {
    /// Adds a unit text. Panics on a text [`unit_of`] cannot read: tables are built from
    /// constants, so that is a programming error caught by the table's tests.
    pub fn add(&mut self, text: &'static str) {
        if self.units.contains_key(text) {
            return;
        }
        let (base, factor) = unit_of(text).unwrap_or_else(|| panic!("unknown unit text {text:?}"));
        let display_units = display_unit_of(text)
            .map(|d| vec![(d, 180.0 / PI, 0.0)])
            .unwrap_or_default();
        self.units.insert(
            text,
            Unit {
                name: text,
                base,
                factor,
                offset: 0.0,
                display_units,
            },
        );
    }

    pub fn into_units(self) -> Vec<Unit> {
        self.units.into_values().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_compound_units() {
        assert_eq!(unit_of("kg/m/rad"), Some(([1, -1, 0, 0, 0, 0, 0, -1], 1.0)));
        assert_eq!(
            unit_of("kg.m^2/rad^2").unwrap().0,
            [1, 2, 0, 0, 0, 0, 0, -2]
        );
        assert_eq!(unit_of("N.m").unwrap().0, [1, 2, -2, 0, 0, 0, 0, 0]);
        let (rpm, f) = unit_of("rpm").unwrap();
        assert_eq!(rpm, [0, 0, -1, 0, 0, 0, 0, 1]);
        assert!((f - 2.0 * PI / 60.0).abs() < 1e-15);
        for (base, power) in [(60.0, -1), (60.0, -2), (2.0 * PI, 3), (1.5, 7), (10.0, 0)] {
            assert_eq!(
                integer_power(base, power),
                base.powi(power),
                "{base}^{power}"
            );
        }
        assert_eq!(unit_of("1/s").unwrap().0, [0, 0, -1, 0, 0, 0, 0, 0]);
        assert_eq!(unit_of("furlong"), None);
    }
}
