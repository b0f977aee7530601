//! The GUID: SHA-256 of a canonical text of the whole table.
//!
//! The canonical text lists every field of every table type, destructured exhaustively, so a
//! field added to `table.rs` fails to compile here until it is hashed too. Strings are written
//! length-prefixed, floats as their IEEE-754 bit patterns, so the text (and hence the GUID)
//! is identical on every machine and any change of the table changes it.

use std::fmt::Write as _;

use sha2::{Digest, Sha256};

use crate::table::{
    Capabilities, DefaultExperiment, Dependency, Enumeration, Kind, ModelTable, Start, Unit,
    Variable,
};

struct Canon(String);

impl Canon {
    fn s(&mut self, tag: &str, v: &str) {
        let _ = writeln!(self.0, "{tag} s{}:{v}", v.len());
    }
    fn f(&mut self, tag: &str, v: f64) {
        let _ = writeln!(self.0, "{tag} f{:016x}", v.to_bits());
    }
    fn i(&mut self, tag: &str, v: i64) {
        let _ = writeln!(self.0, "{tag} i{v}");
    }
    fn b(&mut self, tag: &str, v: bool) {
        let _ = writeln!(self.0, "{tag} b{}", u8::from(v));
    }
    fn of(&mut self, tag: &str, v: Option<f64>) {
        match v {
            Some(v) => self.f(tag, v),
            None => self.s(tag, "-none-"),
        }
    }
    fn oi(&mut self, tag: &str, v: Option<i64>) {
        match v {
            Some(v) => self.i(tag, v),
            None => self.s(tag, "-none-"),
        }
    }
    fn os(&mut self, tag: &str, v: Option<&str>) {
        match v {
            Some(v) => self.s(tag, v),
            None => self.s(&format!("{tag}-none"), ""),
        }
    }
    fn dbg(&mut self, tag: &str, v: impl std::fmt::Debug) {
        let text = format!("{v:?}");
        self.s(tag, &text);
    }

    fn capabilities(&mut self, c: &Capabilities) {
        let Capabilities {
            co_simulation,
            model_exchange,
            can_handle_variable_communication_step_size,
            can_get_and_set_fmu_state,
            can_serialize_fmu_state,
            provides_directional_derivative,
            can_be_instantiated_only_once_per_process,
            can_not_use_memory_management_functions,
            needs_execution_tool,
            completed_integrator_step_not_needed,
        } = *c;
        self.b("cs", co_simulation);
        self.b("me", model_exchange);
        self.b("variableStep", can_handle_variable_communication_step_size);
        self.b("getSetState", can_get_and_set_fmu_state);
        self.b("serialize", can_serialize_fmu_state);
        self.b("dirDer", provides_directional_derivative);
        self.b("once", can_be_instantiated_only_once_per_process);
        self.b("noMem", can_not_use_memory_management_functions);
        self.b("tool", needs_execution_tool);
        self.b("noCompleted", completed_integrator_step_not_needed);
    }

    fn unit(&mut self, u: &Unit) {
        let Unit {
            name,
            base,
            factor,
            offset,
            display_units,
        } = u;
        self.s("unit", name);
        for (k, e) in base.iter().enumerate() {
            self.i(&format!("base{k}"), i64::from(*e));
        }
        self.f("factor", *factor);
        self.f("offset", *offset);
        self.i("displayUnits", display_units.len() as i64);
        for (n, f, o) in display_units {
            self.s("displayUnit", n);
            self.f("factor", *f);
            self.f("offset", *o);
        }
    }

    fn enumeration(&mut self, e: &Enumeration) {
        let Enumeration { name, items } = e;
        self.s("enumeration", name);
        self.i("items", items.len() as i64);
        for (n, v, d) in items {
            self.s("item", n);
            self.i("value", i64::from(*v));
            self.s("description", d);
        }
    }

    fn default_experiment(&mut self, d: &DefaultExperiment) {
        let DefaultExperiment {
            start_time,
            stop_time,
            tolerance,
            step_size,
        } = *d;
        self.f("startTime", start_time);
        self.f("stopTime", stop_time);
        self.f("tolerance", tolerance);
        self.f("stepSize", step_size);
    }

    fn variable(&mut self, v: &Variable) {
        let Variable {
            name,
            vr,
            causality,
            variability,
            initial,
            kind,
            start,
            description,
            source,
        } = v;
        self.s("variable", name);
        self.i("vr", i64::from(*vr));
        self.dbg("causality", causality);
        self.dbg("variability", variability);
        self.dbg("initial", initial);
        match kind {
            Kind::Real {
                unit,
                display_unit,
                min,
                max,
                nominal,
                derivative_of,
            } => {
                self.s("kind", "Real");
                self.os("unit", *unit);
                self.os("displayUnit", *display_unit);
                self.of("min", *min);
                self.of("max", *max);
                self.of("nominal", *nominal);
                self.oi("derivativeOf", derivative_of.map(i64::from));
            }
            Kind::Integer { min, max } => {
                self.s("kind", "Integer");
                self.oi("min", min.map(i64::from));
                self.oi("max", max.map(i64::from));
            }
            Kind::Boolean => self.s("kind", "Boolean"),
            Kind::Enumeration { type_name } => {
                self.s("kind", "Enumeration");
                self.s("declaredType", type_name);
            }
            Kind::String => self.s("kind", "String"),
        }
        match start {
            Start::None => self.s("start", "-none-"),
            Start::Real(x) => self.f("startReal", *x),
            Start::Integer(x) => self.i("startInteger", i64::from(*x)),
            Start::Boolean(x) => self.b("startBoolean", *x),
            Start::String(x) => self.s("startString", x),
        }
        self.s("description", description);
        self.s("source", source);
    }

    fn dependencies(&mut self, tag: &str, list: &[Dependency]) {
        self.i(tag, list.len() as i64);
        for d in list {
            let Dependency { vr, depends_on } = d;
            self.i("unknown", i64::from(*vr));
            match depends_on {
                None => self.s("dependsOn", "-all-"),
                Some(deps) => {
                    self.i("dependsOn", deps.len() as i64);
                    for vr in deps {
                        self.i("on", i64::from(*vr));
                    }
                }
            }
        }
    }
}

/// The canonical text the GUID is the hash of (exposed for debugging a GUID change).
pub fn canonical_text(table: &ModelTable) -> String {
    let ModelTable {
        model_name,
        model_identifier,
        description,
        version,
        author,
        copyright,
        license,
        capabilities,
        units,
        enumerations,
        default_experiment,
        variables,
        outputs,
        derivatives,
        initial_unknowns,
    } = table;
    let mut c = Canon(String::from("auv-fmu model table v1\n"));
    c.s("modelName", model_name);
    c.s("modelIdentifier", model_identifier);
    c.s("description", description);
    c.s("version", version);
    c.s("author", author);
    c.s("copyright", copyright);
    c.s("license", license);
    c.capabilities(capabilities);
    c.i("units", units.len() as i64);
    for u in units {
        c.unit(u);
    }
    c.i("enumerations", enumerations.len() as i64);
    for e in enumerations {
        c.enumeration(e);
    }
    c.default_experiment(default_experiment);
    c.i("variables", variables.len() as i64);
    for v in variables {
        c.variable(v);
    }
    c.dependencies("outputs", outputs);
    c.dependencies("derivatives", derivatives);
    c.dependencies("initialUnknowns", initial_unknowns);
    for (name, description) in crate::table::STANDARD_LOG_CATEGORIES {
        c.s("logCategory", name);
        c.s("description", description);
    }
    c.0
}

/// The FMU's GUID, `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`: the first 16 bytes of the SHA-256
/// of [`canonical_text`], in lowercase hex.
pub fn guid(table: &ModelTable) -> String {
    let digest = Sha256::digest(canonical_text(table).as_bytes());
    let h: String = digest[..16]
        .iter()
        .map(|byte| format!("{byte:02x}"))
        .collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}
