//! The conventions an FMU's variable table may follow, so that tables written in different
//! crates agree (each FMU crate declares its own table beside its adapter).

use crate::table::{Causality, Initial, Kind, Start, Variability, Variable};
use crate::units::{display_unit_of, modelica_unit_static};

/// A Real variable by the tables' conventions: parameters fixed with initial exact, inputs
/// continuous with no `initial`, everything else calculated with the variability `computed`
/// (continuous for a plant, discrete for a sampled controller); angles displayed in degrees.
/// The caller sets `source`.
pub fn real_variable(
    name: &'static str,
    vr: u32,
    causality: Causality,
    computed: Variability,
    unit: &'static str,
    start: Start,
    description: impl Into<std::borrow::Cow<'static, str>>,
) -> Variable {
    let (variability, initial) = match causality {
        Causality::Parameter => (Variability::Fixed, Some(Initial::Exact)),
        Causality::Input => (Variability::Continuous, None),
        _ => (computed, Some(Initial::Calculated)),
    };
    Variable {
        name,
        vr,
        causality,
        variability,
        initial,
        kind: Kind::Real {
            // Modelica's unit syntax (m/s2, kg/(m.rad)): what Modelica-based importers parse.
            unit: (!unit.is_empty()).then(|| modelica_unit_static(unit)),
            display_unit: display_unit_of(unit),
            min: None,
            max: None,
            nominal: None,
            derivative_of: None,
        },
        start,
        description: description.into(),
        source: "",
    }
}
