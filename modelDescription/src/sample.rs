//! A small, complete example table (every kind, a state, units, an enumeration), for tests of
//! this crate and of the tools built on it.

use crate::table::*;

const NO_DEPS: Option<Vec<u32>> = None;

fn real(
    name: &'static str,
    vr: u32,
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
    unit: Option<&'static str>,
    start: Start,
) -> Variable {
    Variable {
        name,
        vr,
        causality,
        variability,
        initial,
        kind: Kind::Real {
            unit,
            display_unit: None,
            min: None,
            max: None,
            nominal: None,
            derivative_of: None,
        },
        start,
        description: "".into(),
        source: "sample table",
    }
}

/// A first-order lag `der(x) = k * (u - x)` with a few extra variables of every kind.
///
/// Real vrs: time 0, k 1, u 2, x 3, der(x) 4, y 5, k2 6, T 7; Integer vrs: count 0, mode 1;
/// Boolean vr: enabled 0; String vr: label 0.
pub fn sample_table() -> ModelTable {
    use Causality as C;
    use Variability as V;
    let mut vars = vec![
        real(
            "time",
            0,
            C::Independent,
            V::Continuous,
            None,
            Some("s"),
            Start::None,
        ),
        real(
            "k",
            1,
            C::Parameter,
            V::Fixed,
            Some(Initial::Exact),
            Some("1/s"),
            Start::Real(1e-8),
        ),
        real(
            "u",
            2,
            C::Input,
            V::Continuous,
            None,
            Some("m"),
            Start::Real(0.0),
        ),
        real(
            "x",
            3,
            C::Local,
            V::Continuous,
            Some(Initial::Exact),
            Some("m"),
            Start::Real(1.0),
        ),
        real(
            "der(x)",
            4,
            C::Local,
            V::Continuous,
            None,
            Some("m/s"),
            Start::None,
        ),
        real(
            "y",
            5,
            C::Output,
            V::Continuous,
            None,
            Some("m"),
            Start::None,
        ),
        real(
            "k2",
            6,
            C::CalculatedParameter,
            V::Fixed,
            None,
            Some("1/s"),
            Start::None,
        ),
        real(
            "T",
            7,
            C::Parameter,
            V::Tunable,
            None,
            Some("K"),
            Start::Real(302.541166),
        ),
    ];
    if let Kind::Real { derivative_of, .. } = &mut vars[4].kind {
        *derivative_of = Some(3);
    }
    if let Kind::Real {
        display_unit,
        min,
        max,
        nominal,
        ..
    } = &mut vars[3].kind
    {
        *display_unit = Some("cm");
        *min = Some(-10.0);
        *max = Some(10.0);
        *nominal = Some(0.5);
    }
    if let Kind::Real { display_unit, .. } = &mut vars[7].kind {
        *display_unit = Some("degC");
    }
    vars[1].description = "Gain <of the lag> & \"rate\"".into();
    vars.extend([
        Variable {
            name: "count",
            vr: 0,
            causality: C::Output,
            variability: V::Discrete,
            initial: None,
            kind: Kind::Integer {
                min: Some(0),
                max: None,
            },
            start: Start::None,
            description: "Number of steps taken".into(),
            source: "sample table",
        },
        Variable {
            name: "mode",
            vr: 1,
            causality: C::Parameter,
            variability: V::Fixed,
            initial: Some(Initial::Exact),
            kind: Kind::Enumeration { type_name: "Mode" },
            start: Start::Integer(2),
            description: "Operating mode".into(),
            source: "sample table",
        },
        Variable {
            name: "enabled",
            vr: 0,
            causality: C::Parameter,
            variability: V::Fixed,
            initial: None,
            kind: Kind::Boolean,
            start: Start::Boolean(true),
            description: "".into(),
            source: "sample table",
        },
        Variable {
            name: "label",
            vr: 0,
            causality: C::Parameter,
            variability: V::Fixed,
            initial: None,
            kind: Kind::String,
            start: Start::String("lag & <co>"),
            description: "".into(),
            source: "sample table",
        },
    ]);
    ModelTable {
        model_name: "Sample",
        model_identifier: "sample",
        description: "A first-order lag used to test the generators",
        version: "0.1.0",
        author: "auv-fmu",
        copyright: "auv-fmu authors",
        license: "MIT OR Apache-2.0",
        capabilities: Capabilities {
            co_simulation: true,
            model_exchange: true,
            can_handle_variable_communication_step_size: true,
            can_get_and_set_fmu_state: false,
            can_serialize_fmu_state: false,
            provides_directional_derivative: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            needs_execution_tool: false,
            completed_integrator_step_not_needed: true,
        },
        units: vec![
            Unit {
                name: "s",
                base: [0, 0, 1, 0, 0, 0, 0, 0],
                factor: 1.0,
                offset: 0.0,
                display_units: vec![],
            },
            Unit {
                name: "1/s",
                base: [0, 0, -1, 0, 0, 0, 0, 0],
                factor: 1.0,
                offset: 0.0,
                display_units: vec![],
            },
            Unit {
                name: "m",
                base: [0, 1, 0, 0, 0, 0, 0, 0],
                factor: 1.0,
                offset: 0.0,
                display_units: vec![("cm", 100.0, 0.0)],
            },
            Unit {
                name: "m/s",
                base: [0, 1, -1, 0, 0, 0, 0, 0],
                factor: 1.0,
                offset: 0.0,
                display_units: vec![],
            },
            Unit {
                name: "K",
                base: [0, 0, 0, 0, 1, 0, 0, 0],
                factor: 1.0,
                offset: 0.0,
                display_units: vec![("degC", 1.0, -273.15)],
            },
        ],
        enumerations: vec![Enumeration {
            name: "Mode",
            items: vec![("off", 1, "Nothing moves"), ("on", 2, "Normal operation")],
        }],
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            tolerance: 1e-6,
            step_size: 0.01,
        },
        variables: vars,
        outputs: vec![
            Dependency {
                vr: 5,
                depends_on: Some(vec![3]),
            },
            Dependency {
                vr: 0,
                depends_on: NO_DEPS,
            },
        ],
        derivatives: vec![Dependency {
            vr: 4,
            depends_on: Some(vec![3, 2]),
        }],
        initial_unknowns: vec![],
    }
}
