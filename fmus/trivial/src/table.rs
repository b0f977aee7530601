//! The variable table of `Trivial`: the benchmark-floor FMU (crate `fmus/trivial`).

use model_description::{
    Capabilities, Causality, DefaultExperiment, Dependency, Initial, Kind, ModelTable, Start,
    Variability, Variable,
};

pub const VR_U: u32 = 0;
pub const VR_X: u32 = 1;
pub const VR_Y: u32 = 2;
pub const VR_DER_X: u32 = 3;
pub const VR_K: u32 = 4;

/// A Real variable without unit, min, max or derivative; the entries that need them
/// override `kind` or `initial` with struct-update syntax.
fn real(
    name: &'static str,
    vr: u32,
    causality: Causality,
    variability: Variability,
    start: Start,
    description: &'static str,
) -> Variable {
    Variable {
        name,
        vr,
        causality,
        variability,
        initial: None,
        kind: real_kind(None, None),
        start,
        description: description.into(),
        source: "benchmark floor (no physical model)",
    }
}

fn real_kind(min: Option<f64>, derivative_of: Option<u32>) -> Kind {
    Kind::Real {
        unit: None,
        display_unit: None,
        min,
        max: None,
        nominal: None,
        derivative_of,
    }
}

/// The variable table of `Trivial` (built once).
pub fn trivial_table() -> &'static ModelTable {
    static TABLE: fmi2::TableCell = fmi2::TableCell::new();
    TABLE.get_or_init(|| {
        use Causality as C;
        use Variability as V;
        ModelTable {
            model_name: "Trivial",
            model_identifier: "Trivial",
            description: "Benchmark floor: one first-order state, x' = k (u - x), y = x",
            version: env!("CARGO_PKG_VERSION"),
            author: "auv-fmu",
            copyright: "auv-fmu contributors",
            license: "MIT OR Apache-2.0",
            capabilities: Capabilities::FULL,
            units: {
                let mut units = model_description::units::UnitSet::default();
                units.add("1/s");
                units.into_units()
            },
            enumerations: vec![],
            default_experiment: DefaultExperiment {
                start_time: 0.0,
                stop_time: 10.0,
                tolerance: 1e-6,
                step_size: 0.01,
            },
            variables: vec![
                real(
                    "u",
                    VR_U,
                    C::Input,
                    V::Continuous,
                    Start::Real(0.0),
                    "Input u",
                ),
                Variable {
                    initial: Some(Initial::Exact),
                    ..real(
                        "x",
                        VR_X,
                        C::Local,
                        V::Continuous,
                        Start::Real(0.0),
                        "State x",
                    )
                },
                real(
                    "y",
                    VR_Y,
                    C::Output,
                    V::Continuous,
                    Start::None,
                    "Output y = x",
                ),
                Variable {
                    kind: real_kind(None, Some(VR_X)),
                    ..real(
                        "der(x)",
                        VR_DER_X,
                        C::Local,
                        V::Continuous,
                        Start::None,
                        "Derivative of x: k (u - x)",
                    )
                },
                Variable {
                    kind: Kind::Real {
                        unit: Some("1/s"),
                        display_unit: None,
                        min: Some(0.0),
                        max: None,
                        nominal: None,
                        derivative_of: None,
                    },
                    ..real(
                        "k",
                        VR_K,
                        C::Parameter,
                        V::Tunable,
                        Start::Real(1.0),
                        "Rate k of x' = k (u - x)",
                    )
                },
            ],
            outputs: vec![Dependency {
                vr: VR_Y,
                depends_on: Some(vec![VR_X]),
            }],
            derivatives: vec![Dependency {
                vr: VR_DER_X,
                depends_on: Some(vec![VR_U, VR_X]),
            }],
            initial_unknowns: vec![],
        }
    })
}
