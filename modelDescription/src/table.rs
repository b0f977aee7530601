//! The variable table: one per FMU, the single source of truth.
//!
//! Every FMU of auv-fmu declares exactly one [`ModelTable`]. From it the project generates
//! `modelDescription.xml`, the FMU's `documentation/index.html`, the GUID (a hash of the
//! table's canonical text), and the value-reference dispatch of the FMI layer. Value
//! references are explicit (never the position in the list), so reordering the table does
//! not renumber anything.

use std::borrow::Cow;

/// FMI 2.0 causality (FMI 2.0.4 section 2.2.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// FMI 2.0 variability (FMI 2.0.4 section 2.2.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// FMI 2.0 `initial` attribute; `None` in [`Variable::initial`] means "not written".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// The scalar type of a variable and its type-specific attributes.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    Real {
        /// Name of a unit in [`ModelTable::units`] (e.g. "m/s", "rad"), if any.
        unit: Option<&'static str>,
        /// Display unit of that unit (e.g. "deg" for "rad"), if any.
        display_unit: Option<&'static str>,
        min: Option<f64>,
        max: Option<f64>,
        nominal: Option<f64>,
        /// For a state derivative: the value reference of the state it is the derivative of.
        derivative_of: Option<u32>,
    },
    Integer {
        min: Option<i32>,
        max: Option<i32>,
    },
    Boolean,
    /// An FMI Enumeration; `type_name` names an entry of [`ModelTable::enumerations`].
    Enumeration {
        type_name: &'static str,
    },
    String,
}

/// A start value of the matching kind.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    None,
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'static str),
}

/// One scalar variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    /// Explicit value reference, unique within its base type (Real, Integer/Enumeration, Boolean, String).
    pub vr: u32,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub kind: Kind,
    pub start: Start,
    /// Owned when built from other text (a library parameter's doc), so that the table, and
    /// the text with it, is freed when the FMU is unloaded.
    pub description: Cow<'static, str>,
    /// Where the value or definition comes from (e.g. "paper table tfc", "MODEL.md 6").
    pub source: &'static str,
}

/// A unit definition: the SI base-unit exponents of FMI 2.0 `<BaseUnit>` plus display units.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    /// Exponents in the order kg, m, s, A, K, mol, cd, rad.
    pub base: [i32; 8],
    pub factor: f64,
    pub offset: f64,
    /// (name, factor, offset): value_in_display = factor * value + offset.
    pub display_units: Vec<(&'static str, f64, f64)>,
}

/// An enumeration type: (item name, value, description) triples.
#[derive(Debug, Clone, PartialEq)]
pub struct Enumeration {
    pub name: &'static str,
    pub items: Vec<(&'static str, i32, &'static str)>,
}

/// FMI 2.0 `<DefaultExperiment>`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub tolerance: f64,
    pub step_size: f64,
}

/// The capability flags written to `<CoSimulation>` and `<ModelExchange>`; the FMI layer reads
/// the same flags, so the XML and the behaviour cannot disagree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capabilities {
    pub co_simulation: bool,
    pub model_exchange: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub needs_execution_tool: bool,
    pub completed_integrator_step_not_needed: bool,
}

impl Capabilities {
    /// Everything the project's FMI layer implements: both interfaces, variable communication
    /// steps, FMU state with serialisation, directional derivatives, any number of instances,
    /// Rust's own allocator.
    pub const FULL: Capabilities = Capabilities {
        co_simulation: true,
        model_exchange: true,
        can_handle_variable_communication_step_size: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: true,
        can_be_instantiated_only_once_per_process: false,
        can_not_use_memory_management_functions: true,
        needs_execution_tool: false,
        completed_integrator_step_not_needed: true,
    };
}

/// The log categories of FMI 2.0 `<LogCategories>`: (name, description).
pub const STANDARD_LOG_CATEGORIES: [(&str, &str); 4] = [
    ("logStatusWarning", "Messages with status fmi2Warning"),
    (
        "logStatusError",
        "Messages with status fmi2Error or fmi2Fatal",
    ),
    ("logEvents", "Initialisation, steps and state changes"),
    ("logAll", "Every message"),
];

/// An output or derivative and the variables it depends on (value references of Real inputs or
/// states); `None` means "depends on everything" (no `dependencies` attribute).
#[derive(Debug, Clone, PartialEq)]
pub struct Dependency {
    pub vr: u32,
    pub depends_on: Option<Vec<u32>>,
}

/// The whole description of one FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelTable {
    pub model_name: &'static str,
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    pub author: &'static str,
    pub copyright: &'static str,
    pub license: &'static str,
    pub capabilities: Capabilities,
    pub units: Vec<Unit>,
    pub enumerations: Vec<Enumeration>,
    pub default_experiment: DefaultExperiment,
    pub variables: Vec<Variable>,
    /// Outputs with their dependencies (Real/Integer/Boolean outputs, in ModelStructure order).
    pub outputs: Vec<Dependency>,
    /// Derivatives (value references of the derivative variables), for Model Exchange.
    pub derivatives: Vec<Dependency>,
    /// Initial unknowns; empty means "generated from outputs, derivatives and calculated parameters".
    pub initial_unknowns: Vec<Dependency>,
}

/// Who makes the FMU, at which version and under which terms: the same for every FMU of a
/// project, so written once, in its Cargo manifest ([`provenance!`](crate::provenance)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Provenance {
    pub version: &'static str,
    pub author: &'static str,
    pub copyright: &'static str,
    pub license: &'static str,
}

/// The provenance of the FMU crate that expands it, from its Cargo manifest: `version`,
/// `authors` (the author; the copyright holders are its contributors) and `license`.
#[macro_export]
macro_rules! provenance {
    () => {
        $crate::Provenance {
            version: env!("CARGO_PKG_VERSION"),
            author: env!("CARGO_PKG_AUTHORS"),
            copyright: concat!(env!("CARGO_PKG_AUTHORS"), " contributors"),
            license: env!("CARGO_PKG_LICENSE"),
        }
    };
}

/// What a table says of the FMU as a whole, besides its variables.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// The model name, also its model identifier (the FMU's file and library name).
    pub name: &'static str,
    pub description: &'static str,
    pub provenance: Provenance,
    pub capabilities: Capabilities,
    pub default_experiment: DefaultExperiment,
    pub enumerations: Vec<Enumeration>,
}

impl ModelTable {
    /// The table of `header` and these variables, with the units the variables name and the
    /// initial unknowns generated.
    pub fn new(
        header: Header,
        variables: Vec<Variable>,
        outputs: Vec<Dependency>,
        derivatives: Vec<Dependency>,
    ) -> ModelTable {
        let mut units = crate::units::UnitSet::default();
        for v in &variables {
            if let Kind::Real { unit: Some(u), .. } = &v.kind {
                units.add(u);
            }
        }
        let p = header.provenance;
        ModelTable {
            model_name: header.name,
            model_identifier: header.name,
            description: header.description,
            version: p.version,
            author: p.author,
            copyright: p.copyright,
            license: p.license,
            capabilities: header.capabilities,
            units: units.into_units(),
            enumerations: header.enumerations,
            default_experiment: header.default_experiment,
            variables,
            outputs,
            derivatives,
            initial_unknowns: vec![],
        }
    }
}
