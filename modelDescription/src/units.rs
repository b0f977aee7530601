//! Unit texts to FMI 2.0 unit definitions, written in the unit syntax of Modelica.
//!
//! The tables and the library write units as `kg.m^2/rad`, `m/s^2`, `kg/m/rad`, `rpm`: tokens
//! joined by '.', powers by '^k', every '/' dividing by what follows. FMI 2.0 leaves the unit
//! name free, but Modelica-based importers (OpenModelica, Dymola) turn it into a Modelica
//! `unit` attribute and parse it with the Modelica unit grammar (Modelica Language
//! Specification, chapter "Unit Expressions"): the exponent is an integer written directly
//! after the symbol (`m/s2`, `kg.m2`), and one '/' takes a single factor or a parenthesised
//! expression (`kg/(m.rad)`). OpenModelica's parser (`unitparser.cpp` of its compiler
//! runtime) reads `^` only in a scale `10^k`, so `m/s^2` fails there, and it knows `rev`,
//! `min` and `rpm`; the Modelica Standard Library writes rpm as `rev/min`. So the FMUs carry
//! [`modelica_unit`] of the table's text: same base units, same factor.
//!
//! Tokens: kg, m, s, rad, N, rev (one revolution, 2 pi rad), min (60 s), 1. FMI 2.0 section
//! 2.2.2: value in base units = factor * value + offset.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use crate::table::Unit;

/// The table's unit text in Modelica's unit syntax: `m/s^2` -> `m/s2`, `kg/m/rad` ->
/// `kg/(m.rad)`, `rpm` -> `rev/min`. A text already in that form is returned unchanged.
pub fn modelica_unit(text: &str) -> String {
    if text == "rpm" {
        return "rev/min".into();
    }
    let factor = |t: &str| t.replace('^', "");
    let plain = text.replace(['(', ')'], "");
    let mut parts = plain.split('/');
    let numerator: Vec<String> = parts.next().unwrap_or("").split('.').map(factor).collect();
    let denominator: Vec<String> = parts.flat_map(|p| p.split('.')).map(factor).collect();
    let mut out = numerator.join(".");
    match denominator.len() {
        0 => {}
        1 => out = format!("{out}/{}", denominator[0]),
        _ => out = format!("{out}/({})", denominator.join(".")),
    }
    out
}

/// The tables' unit texts whose Modelica form differs, with that form (checked against
/// [`modelica_unit`] by a test). Constants rather than strings built at run time: a library
/// that a master loads and unloads again and again must not leave one allocation per unit
/// behind on each load (a `&'static` made at run time can only be leaked).
const CONVERTED: &[(&str, &str)] = &[
    ("N.m.s^2/rev^2", "N.m.s2/rev2"),
    ("N.s^2/rev^2", "N.s2/rev2"),
    ("kg.m/rad^2", "kg.m/rad2"),
    ("kg.m^2", "kg.m2"),
    ("kg.m^2/rad", "kg.m2/rad"),
    ("kg.m^2/rad^2", "kg.m2/rad2"),
    ("kg.m^2/s^2", "kg.m2/s2"),
    ("kg.m^2/s^3", "kg.m2/s3"),
    ("kg/m/rad", "kg/(m.rad)"),
    ("kg/m^3", "kg/m3"),
    ("m/s^2", "m/s2"),
    ("rad/m/s", "rad/(m.s)"),
    ("rad/s^2", "rad/s2"),
    ("rev.s/min/m", "rev.s/(min.m)"),
    ("rev.s^2/min/m", "rev.s2/(min.m)"),
    ("rpm", "rev/min"),
];

/// [`modelica_unit`] as a `&'static str`, for the tables' `&'static` unit fields. Panics on a
/// text that needs converting but has no `CONVERTED` entry: tables are built from
/// constants, so that is a programming error the tables' tests catch.
pub fn modelica_unit_static(text: &'static str) -> &'static str {
    if let Some((_, to)) = CONVERTED.iter().find(|(from, _)| *from == text) {
        return to;
    }
    let converted = modelica_unit(text);
    assert!(
        converted == text,
        "unit text {text:?} (Modelica {converted:?}) needs an entry in units::CONVERTED"
    );
    text
}

/// A token `s2`, `rad-1` or `s^2` as (symbol, power).
fn factor_of(token: &str) -> Option<(&str, i32)> {
    if let Some((n, p)) = token.split_once('^') {
        return Some((n, p.parse().ok()?));
    }
    let split = token
        .find(|c: char| c.is_ascii_digit() || c == '-' || c == '+')
        .unwrap_or(token.len());
    let (name, power) = token.split_at(split);
    if name.is_empty() {
        // "1" (dimensionless)
        return Some((token, 1));
    }
    Some((
        name,
        if power.is_empty() {
            1
        } else {
            power.parse().ok()?
        },
    ))
}

/// Exponents in FMI's order kg, m, s, A, K, mol, cd, rad, and the factor to the base units,
/// of a unit text in the tables' form or in Modelica's.
pub fn unit_of(text: &str) -> Option<([i32; 8], f64)> {
    let text = modelica_unit(text);
    let (num, den) = match text.split_once('/') {
        Some((n, d)) => (n, Some(d.trim_start_matches('(').trim_end_matches(')'))),
        None => (text.as_str(), None),
    };
    let mut exps = [0i32; 8];
    let mut factor = 1.0;
    for (k, part) in std::iter::once(num).chain(den).enumerate() {
        let sign = if k == 0 { 1 } else { -1 };
        for token in part.split('.') {
            let (name, power) = factor_of(token)?;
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
    fn converted_units_are_what_the_converter_gives() {
        for (from, to) in CONVERTED {
            assert_eq!(modelica_unit(from), *to, "{from}");
            assert_ne!(from, to);
        }
    }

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

    #[test]
    fn modelica_form_has_the_same_base_units_and_factor() {
        for (table, modelica) in [
            ("m/s^2", "m/s2"),
            ("kg.m^2/rad^2", "kg.m2/rad2"),
            ("kg/m/rad", "kg/(m.rad)"),
            ("N.m.s^2/rev^2", "N.m.s2/rev2"),
            ("rev.s^2/min/m", "rev.s2/(min.m)"),
            ("rpm", "rev/min"),
            ("1/s", "1/s"),
            ("kg/m^3", "kg/m3"),
            ("m", "m"),
        ] {
            assert_eq!(modelica_unit(table), modelica);
            assert_eq!(modelica_unit(modelica), modelica, "idempotent");
            let (a, fa) = unit_of(table).unwrap();
            let (b, fb) = unit_of(modelica).unwrap();
            assert_eq!(a, b, "{table}");
            assert!((fa - fb).abs() <= 1e-15 * fa.abs(), "{table}");
        }
        assert_eq!(unit_of("kg/(m.rad)").unwrap().0, [1, -1, 0, 0, 0, 0, 0, -1]);
        assert_eq!(unit_of("m.s-2").unwrap().0, [0, 1, -2, 0, 0, 0, 0, 0]);
    }
}
