//! Small helpers on the table types: FMI attribute spellings, base types, default `initial`.

use crate::table::{Causality, Initial, Kind, Start, Variability, Variable};

/// The four value-reference spaces of FMI 2.0: a value reference is unique within one of these
/// (Enumeration variables share the Integer space, since they are read with `fmi2GetInteger`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BaseType {
    Real,
    /// Integer and Enumeration variables.
    Integer,
    Boolean,
    String,
}

impl BaseType {
    /// "Real", "Integer", "Boolean" or "String".
    pub fn as_str(self) -> &'static str {
        match self {
            BaseType::Real => "Real",
            BaseType::Integer => "Integer",
            BaseType::Boolean => "Boolean",
            BaseType::String => "String",
        }
    }
}

impl Causality {
    /// The FMI 2.0 attribute value, e.g. "calculatedParameter".
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

impl Variability {
    /// The FMI 2.0 attribute value, e.g. "continuous".
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

impl Initial {
    /// The FMI 2.0 attribute value: "exact", "approx" or "calculated".
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }

    /// The `initial` an FMI 2.0 importer assumes when the attribute is absent (FMI 2.0.4
    /// section 2.2.7, table of causality x variability); `None` where no `initial` is allowed
    /// (independent) or the combination is illegal.
    pub fn default_for(causality: Causality, variability: Variability) -> Option<Initial> {
        use Causality as C;
        use Variability as V;
        match (variability, causality) {
            (V::Constant, C::Output | C::Local) => Some(Initial::Exact),
            (V::Fixed | V::Tunable, C::Parameter) => Some(Initial::Exact),
            (V::Fixed | V::Tunable, C::CalculatedParameter | C::Local) => Some(Initial::Calculated),
            (V::Discrete | V::Continuous, C::Input) => Some(Initial::Exact),
            (V::Discrete | V::Continuous, C::Output | C::Local) => Some(Initial::Calculated),
            _ => None,
        }
    }
}

impl Kind {
    /// The value-reference space of this kind.
    pub fn base_type(&self) -> BaseType {
        match self {
            Kind::Real { .. } => BaseType::Real,
            Kind::Integer { .. } | Kind::Enumeration { .. } => BaseType::Integer,
            Kind::Boolean => BaseType::Boolean,
            Kind::String => BaseType::String,
        }
    }

    /// The XML element name of this kind: "Real", "Integer", "Boolean", "Enumeration", "String".
    pub fn element_name(&self) -> &'static str {
        match self {
            Kind::Real { .. } => "Real",
            Kind::Integer { .. } => "Integer",
            Kind::Boolean => "Boolean",
            Kind::Enumeration { .. } => "Enumeration",
            Kind::String => "String",
        }
    }
}

impl Start {
    /// True for [`Start::None`].
    pub fn is_none(&self) -> bool {
        matches!(self, Start::None)
    }
}

impl Variable {
    /// The value-reference space of this variable.
    pub fn base_type(&self) -> BaseType {
        self.kind.base_type()
    }

    /// `initial` as written, or the FMI 2.0 default for its causality and variability.
    pub fn effective_initial(&self) -> Option<Initial> {
        self.initial
            .or_else(|| Initial::default_for(self.causality, self.variability))
    }

    /// For a state derivative: the value reference of its state.
    pub fn derivative_of(&self) -> Option<u32> {
        match self.kind {
            Kind::Real { derivative_of, .. } => derivative_of,
            _ => None,
        }
    }
}

/// Writes an f64 so that it parses as xs:double and round-trips to the same bits: Rust's
/// shortest round-trip representation (`1e-8`, `302.541166`, `1.0`), and `INF`, `-INF`, `NaN`.
pub fn format_f64(x: f64) -> String {
    if x.is_nan() {
        "NaN".to_string()
    } else if x == f64::INFINITY {
        "INF".to_string()
    } else if x == f64::NEG_INFINITY {
        "-INF".to_string()
    } else {
        format!("{x:?}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f64_round_trips_and_is_xsd_double() {
        for x in [
            1e-8,
            302.541166,
            1.0,
            -0.0,
            0.1 + 0.2,
            6.02214076e23,
            -1.5e-300,
            5e-324,
        ] {
            let s = format_f64(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
            assert!(
                s.chars().all(|c| c.is_ascii_digit() || "+-.eE".contains(c)),
                "{s}"
            );
        }
        assert_eq!(format_f64(1e-8), "1e-8");
        assert_eq!(format_f64(302.541166), "302.541166");
        assert_eq!(format_f64(f64::INFINITY), "INF");
        assert_eq!(format_f64(f64::NEG_INFINITY), "-INF");
    }

    #[test]
    fn default_initial_matches_fmi2_table() {
        assert_eq!(
            Initial::default_for(Causality::Parameter, Variability::Fixed),
            Some(Initial::Exact)
        );
        assert_eq!(
            Initial::default_for(Causality::Output, Variability::Continuous),
            Some(Initial::Calculated)
        );
        assert_eq!(
            Initial::default_for(Causality::Independent, Variability::Continuous),
            None
        );
        assert_eq!(
            Initial::default_for(Causality::Input, Variability::Fixed),
            None
        );
    }
}
