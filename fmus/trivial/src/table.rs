//! The variable table of `Trivial`: the benchmark-floor FMU (crate `fmus/trivial`). Each
//! variable is declared once, with its dependencies and its accessor; the table and the
//! adapter's dispatch follow from the list.

use fmi2::{Access, Decl, Declared};
use model_description::{
    Capabilities, Causality, DefaultExperiment, Header, Initial, Kind, ModelTable, Start,
    Variability, Variable,
};

use crate::TrivialModel;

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

/// Every variable of `Trivial`, in the order of modelDescription.xml.
fn declarations() -> Vec<Decl<TrivialModel>> {
    use Causality as C;
    use Variability as V;
    vec![
        Decl::new(
            real(
                "u",
                VR_U,
                C::Input,
                V::Continuous,
                Start::Real(0.0),
                "Input u",
            ),
            fmi2::settable_real!(|m, var| m.u),
        ),
        Decl::new(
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
            fmi2::settable_real!(|m, var| m.x),
        ),
        Decl::unknown(
            real(
                "y",
                VR_Y,
                C::Output,
                V::Continuous,
                Start::None,
                "Output y = x",
            ),
            vec![VR_X],
            Access::real(|m, _| Ok(m.x)),
        ),
        Decl::unknown(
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
            vec![VR_U, VR_X],
            Access::real(|m, _| Ok(m.der())),
        ),
        Decl::new(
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
            fmi2::settable_real!(|m, var| m.k),
        ),
    ]
}

/// The variable table of `Trivial` and the dispatch of its variables (built once).
pub fn trivial_declared() -> &'static Declared<TrivialModel> {
    static DECLARED: fmi2::TableCell<Declared<TrivialModel>> = fmi2::TableCell::new();
    DECLARED.get_or_init(|| {
        Declared::new(
            declarations(),
            Header {
                name: "Trivial",
                description: "Benchmark floor: one first-order state, x' = k (u - x), y = x",
                provenance: model_description::provenance!(),
                capabilities: Capabilities::FULL,
                default_experiment: DefaultExperiment {
                    start_time: 0.0,
                    stop_time: 10.0,
                    tolerance: 1e-6,
                    step_size: 0.01,
                },
                enumerations: vec![],
            },
        )
    })
}

/// The variable table of `Trivial`.
pub fn trivial_table() -> &'static ModelTable {
    &trivial_declared().table
}
