//! `modelDescription.xml` (FMI 2.0) from a table, written with quick-xml.

use std::borrow::Cow;

use quick_xml::events::attributes::Attribute;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::name::QName;
use quick_xml::Writer;

use crate::attrs::format_f64;
use crate::structure::{self, ResolvedUnknown};
use crate::table::{Causality, Kind, ModelTable, Start, STANDARD_LOG_CATEGORIES};

/// Escapes an attribute value; also `\t`, `\n` and `\r`, which attribute-value normalisation
/// would otherwise turn into spaces.
fn escape_attr(value: &str) -> Vec<u8> {
    let mut out = String::with_capacity(value.len());
    for c in value.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            c => out.push(c),
        }
    }
    out.into_bytes()
}

fn b(x: bool) -> String {
    if x { "true" } else { "false" }.to_string()
}

type Attrs<'a> = Vec<(&'a str, String)>;

/// The capability attributes that `<ModelExchange>` and `<CoSimulation>` both carry, in the
/// schema's order (they close both elements).
fn shared_capabilities(c: &crate::table::Capabilities) -> Attrs<'static> {
    vec![
        (
            "canBeInstantiatedOnlyOncePerProcess",
            b(c.can_be_instantiated_only_once_per_process),
        ),
        (
            "canNotUseMemoryManagementFunctions",
            b(c.can_not_use_memory_management_functions),
        ),
        ("canGetAndSetFMUstate", b(c.can_get_and_set_fmu_state)),
        ("canSerializeFMUstate", b(c.can_serialize_fmu_state)),
        (
            "providesDirectionalDerivative",
            b(c.provides_directional_derivative),
        ),
    ]
}

struct Xml {
    w: Writer<Vec<u8>>,
}

impl Xml {
    fn element<'a>(name: &'a str, attrs: &Attrs<'_>) -> BytesStart<'a> {
        let mut e = BytesStart::new(name);
        for (k, v) in attrs {
            e.push_attribute(Attribute {
                key: QName(k.as_bytes()),
                value: Cow::Owned(escape_attr(v)),
            });
        }
        e
    }
    fn write(&mut self, ev: Event<'_>) {
        // Writing into a Vec cannot fail.
        self.w.write_event(ev).expect("writing XML into memory");
    }
    fn start(&mut self, name: &str, attrs: Attrs<'_>) {
        let e = Self::element(name, &attrs);
        self.write(Event::Start(e));
    }
    fn empty(&mut self, name: &str, attrs: Attrs<'_>) {
        let e = Self::element(name, &attrs);
        self.write(Event::Empty(e));
    }
    fn end(&mut self, name: &str) {
        self.write(Event::End(BytesEnd::new(name)));
    }
}

fn unknowns(x: &mut Xml, name: &str, list: &[ResolvedUnknown]) {
    if list.is_empty() {
        return; // the schema requires at least one <Unknown> in each list
    }
    x.start(name, vec![]);
    for u in list {
        let mut attrs: Attrs = vec![("index", (u.index + 1).to_string())];
        if let Some(deps) = &u.dependencies {
            let text: Vec<String> = deps.iter().map(|i| (i + 1).to_string()).collect();
            attrs.push(("dependencies", text.join(" ")));
        }
        x.empty("Unknown", attrs);
    }
    x.end(name);
}

/// The `generationTool` attribute: the project and the version of the generator.
pub const GENERATION_TOOL: &str = concat!("auv-fmu ", env!("CARGO_PKG_VERSION"));

/// Generates the FMI 2.0 `modelDescription.xml` of `table`, without `generationDateAndTime`.
///
/// The table should pass [`crate::check_table`] first: references that do not resolve (an
/// unknown output vr, a missing state) are left out here rather than reported.
pub fn model_description_xml(table: &ModelTable) -> String {
    model_description_xml_dated(table, None)
}

/// [`model_description_xml`] with `generationDateAndTime` = `generated` (xs:dateTime, e.g.
/// "2026-01-02T03:04:05Z"). The packager passes the commit's time (see
/// [`crate::generation::source_date`]), so two builds of one commit give the same bytes.
/// The date is not part of the table, so it does not change the GUID.
pub fn model_description_xml_dated(table: &ModelTable, generated: Option<&str>) -> String {
    let mut x = Xml {
        w: Writer::new_with_indent(Vec::new(), b' ', 2),
    };
    x.write(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));

    x.start(
        "fmiModelDescription",
        vec![
            ("fmiVersion", "2.0".into()),
            ("modelName", table.model_name.into()),
            ("guid", crate::guid::guid(table)),
            ("description", table.description.into()),
            ("author", table.author.into()),
            ("version", table.version.into()),
            ("copyright", table.copyright.into()),
            ("license", table.license.into()),
            ("generationTool", GENERATION_TOOL.into()),
        ]
        .into_iter()
        .chain(generated.map(|d| ("generationDateAndTime", d.to_string())))
        .chain([
            ("variableNamingConvention", "structured".into()),
            ("numberOfEventIndicators", "0".into()),
        ])
        .collect(),
    );

    let c = &table.capabilities;
    if c.model_exchange {
        x.empty(
            "ModelExchange",
            vec![
                ("modelIdentifier", table.model_identifier.into()),
                ("needsExecutionTool", b(c.needs_execution_tool)),
                (
                    "completedIntegratorStepNotNeeded",
                    b(c.completed_integrator_step_not_needed),
                ),
            ]
            .into_iter()
            .chain(shared_capabilities(c))
            .collect(),
        );
    }
    if c.co_simulation {
        x.empty(
            "CoSimulation",
            vec![
                ("modelIdentifier", table.model_identifier.into()),
                ("needsExecutionTool", b(c.needs_execution_tool)),
                (
                    "canHandleVariableCommunicationStepSize",
                    b(c.can_handle_variable_communication_step_size),
                ),
                ("canInterpolateInputs", b(false)),
                ("maxOutputDerivativeOrder", "0".into()),
                ("canRunAsynchronuously", b(false)),
            ]
            .into_iter()
            .chain(shared_capabilities(c))
            .collect(),
        );
    }

    if !table.units.is_empty() {
        x.start("UnitDefinitions", vec![]);
        const BASE: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
        for u in &table.units {
            x.start("Unit", vec![("name", u.name.into())]);
            let mut attrs: Attrs = BASE
                .iter()
                .zip(u.base)
                .filter(|(_, e)| *e != 0)
                .map(|(n, e)| (*n, e.to_string()))
                .collect();
            if u.factor != 1.0 {
                attrs.push(("factor", format_f64(u.factor)));
            }
            if u.offset != 0.0 {
                attrs.push(("offset", format_f64(u.offset)));
            }
            x.empty("BaseUnit", attrs);
            for (name, factor, offset) in &u.display_units {
                let mut attrs: Attrs = vec![("name", (*name).into())];
                if *factor != 1.0 {
                    attrs.push(("factor", format_f64(*factor)));
                }
                if *offset != 0.0 {
                    attrs.push(("offset", format_f64(*offset)));
                }
                x.empty("DisplayUnit", attrs);
            }
            x.end("Unit");
        }
        x.end("UnitDefinitions");
    }

    if !table.enumerations.is_empty() {
        x.start("TypeDefinitions", vec![]);
        for e in &table.enumerations {
            x.start("SimpleType", vec![("name", e.name.into())]);
            x.start("Enumeration", vec![]);
            for (name, value, description) in &e.items {
                let mut attrs: Attrs = vec![("name", (*name).into()), ("value", value.to_string())];
                if !description.is_empty() {
                    attrs.push(("description", (*description).into()));
                }
                x.empty("Item", attrs);
            }
            x.end("Enumeration");
            x.end("SimpleType");
        }
        x.end("TypeDefinitions");
    }

    x.start("LogCategories", vec![]);
    for (name, description) in STANDARD_LOG_CATEGORIES {
        x.empty(
            "Category",
            vec![("name", name.into()), ("description", description.into())],
        );
    }
    x.end("LogCategories");

    let d = &table.default_experiment;
    x.empty(
        "DefaultExperiment",
        vec![
            ("startTime", format_f64(d.start_time)),
            ("stopTime", format_f64(d.stop_time)),
            ("tolerance", format_f64(d.tolerance)),
            ("stepSize", format_f64(d.step_size)),
        ],
    );

    x.start("ModelVariables", vec![]);
    for (i, v) in table.variables.iter().enumerate() {
        x.write(Event::Comment(quick_xml::events::BytesText::new(&format!(
            " index {} ",
            i + 1
        ))));
        let mut attrs: Attrs = vec![
            ("name", v.name.into()),
            ("valueReference", v.vr.to_string()),
        ];
        if !v.description.is_empty() {
            attrs.push(("description", v.description.to_string()));
        }
        attrs.push(("causality", v.causality.as_str().into()));
        attrs.push(("variability", v.variability.as_str().into()));
        if let Some(init) = v.initial {
            if v.causality != Causality::Independent {
                attrs.push(("initial", init.as_str().into()));
            }
        }
        x.start("ScalarVariable", attrs);

        let mut a: Attrs = Vec::new();
        match &v.kind {
            Kind::Real {
                unit,
                display_unit,
                min,
                max,
                nominal,
                derivative_of,
            } => {
                if let Some(u) = unit {
                    a.push(("unit", (*u).into()));
                }
                if let Some(du) = display_unit {
                    a.push(("displayUnit", (*du).into()));
                }
                if let Some(m) = min {
                    a.push(("min", format_f64(*m)));
                }
                if let Some(m) = max {
                    a.push(("max", format_f64(*m)));
                }
                if let Some(n) = nominal {
                    a.push(("nominal", format_f64(*n)));
                }
                if let Some((state, _)) = derivative_of.and_then(|vr| table.real(vr)) {
                    a.push(("derivative", (state + 1).to_string()));
                }
            }
            Kind::Integer { min, max } => {
                if let Some(m) = min {
                    a.push(("min", m.to_string()));
                }
                if let Some(m) = max {
                    a.push(("max", m.to_string()));
                }
            }
            Kind::Enumeration { type_name } => a.push(("declaredType", (*type_name).into())),
            Kind::Boolean | Kind::String => {}
        }
        match v.start {
            Start::None => {}
            Start::Real(s) => a.push(("start", format_f64(s))),
            Start::Integer(s) => a.push(("start", s.to_string())),
            Start::Boolean(s) => a.push(("start", b(s))),
            Start::String(s) => a.push(("start", s.into())),
        }
        x.empty(v.kind.element_name(), a);
        x.end("ScalarVariable");
    }
    x.end("ModelVariables");

    x.start("ModelStructure", vec![]);
    unknowns(&mut x, "Outputs", &structure::outputs(table));
    unknowns(&mut x, "Derivatives", &structure::derivatives(table));
    unknowns(
        &mut x,
        "InitialUnknowns",
        &structure::initial_unknowns(table),
    );
    x.end("ModelStructure");

    x.end("fmiModelDescription");
    let mut out = String::from_utf8(x.w.into_inner()).expect("XML is UTF-8");
    out.push('\n');
    out
}
