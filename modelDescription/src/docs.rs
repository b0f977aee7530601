//! The FMU's `documentation/index.html`: one standalone page, no external resources.

use std::fmt::Write as _;

use crate::attrs::format_f64;
use crate::table::{Kind, ModelTable, Start, Variable};

/// Escapes text for HTML element content and attribute values.
pub fn html_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

fn type_text(v: &Variable) -> String {
    match &v.kind {
        Kind::Enumeration { type_name } => format!("Enumeration ({type_name})"),
        k => k.element_name().to_string(),
    }
}

fn unit_text(v: &Variable) -> String {
    match &v.kind {
        Kind::Real {
            unit: Some(u),
            display_unit: Some(d),
            ..
        } => format!("{u} ({d})"),
        Kind::Real { unit: Some(u), .. } => u.to_string(),
        _ => String::new(),
    }
}

fn start_text(table: &ModelTable, v: &Variable) -> String {
    match (&v.start, &v.kind) {
        (Start::None, _) => String::new(),
        (Start::Real(x), _) => format_f64(*x),
        (Start::Integer(x), Kind::Enumeration { type_name }) => {
            let item = table
                .enumeration(type_name)
                .and_then(|e| e.items.iter().find(|(_, value, _)| value == x))
                .map(|(name, _, _)| format!(" ({name})"))
                .unwrap_or_default();
            format!("{x}{item}")
        }
        (Start::Integer(x), _) => x.to_string(),
        (Start::Boolean(x), _) => x.to_string(),
        (Start::String(s), _) => format!("\"{s}\""),
    }
}

fn range_text(v: &Variable) -> String {
    let (min, max) = match &v.kind {
        Kind::Real { min, max, .. } => (min.map(format_f64), max.map(format_f64)),
        Kind::Integer { min, max } => (min.map(|m| m.to_string()), max.map(|m| m.to_string())),
        _ => (None, None),
    };
    match (min, max) {
        (None, None) => String::new(),
        (min, max) => format!(
            "[{}, {}]",
            min.unwrap_or_else(|| "-∞".into()),
            max.unwrap_or_else(|| "∞".into())
        ),
    }
}

const STYLE: &str = "body{font-family:sans-serif;margin:2em;max-width:80em}\
table{border-collapse:collapse;margin:1em 0}\
th,td{border:1px solid #bbb;padding:0.25em 0.5em;text-align:left;vertical-align:top}\
th{background:#eee}td.num{text-align:right;font-family:monospace}\
code{font-family:monospace}";

/// The documentation page of `table`.
pub fn documentation_html(table: &ModelTable) -> String {
    let e = html_escape;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{name}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{name}</h1>\n\
         <p>{desc}</p>\n",
        name = e(table.model_name),
        desc = e(table.description),
    );

    h.push_str("<h2>About</h2>\n<table>\n");
    let guid = crate::guid::guid(table);
    for (k, v) in [
        ("Model identifier", table.model_identifier),
        ("Version", table.version),
        ("Author", table.author),
        ("Copyright", table.copyright),
        ("License", table.license),
        ("GUID", guid.as_str()),
        ("FMI version", "2.0"),
    ] {
        let _ = writeln!(h, "<tr><th>{}</th><td>{}</td></tr>", e(k), e(v));
    }
    h.push_str("</table>\n");

    let c = &table.capabilities;
    h.push_str("<h2>Capabilities</h2>\n<table>\n");
    for (k, v) in [
        ("Co-Simulation", c.co_simulation),
        ("Model Exchange", c.model_exchange),
        (
            "Variable communication step size",
            c.can_handle_variable_communication_step_size,
        ),
        ("Get and set FMU state", c.can_get_and_set_fmu_state),
        ("Serialize FMU state", c.can_serialize_fmu_state),
        ("Directional derivatives", c.provides_directional_derivative),
        (
            "Only one instance per process",
            c.can_be_instantiated_only_once_per_process,
        ),
        (
            "Cannot use memory management functions",
            c.can_not_use_memory_management_functions,
        ),
        ("Needs execution tool", c.needs_execution_tool),
        (
            "completedIntegratorStep not needed",
            c.completed_integrator_step_not_needed,
        ),
    ] {
        let _ = writeln!(
            h,
            "<tr><th>{}</th><td>{}</td></tr>",
            e(k),
            if v { "yes" } else { "no" }
        );
    }
    h.push_str("</table>\n");

    let d = &table.default_experiment;
    h.push_str("<h2>Default experiment</h2>\n<table>\n");
    for (k, v) in [
        ("Start time [s]", d.start_time),
        ("Stop time [s]", d.stop_time),
        ("Tolerance", d.tolerance),
        ("Step size [s]", d.step_size),
    ] {
        let _ = writeln!(
            h,
            "<tr><th>{}</th><td class=\"num\">{}</td></tr>",
            e(k),
            e(&format_f64(v))
        );
    }
    h.push_str("</table>\n");

    let _ = writeln!(h, "<h2>Variables ({})</h2>\n<table>", table.variables.len());
    h.push_str(
        "<tr><th>Name</th><th>Value reference</th><th>Causality</th><th>Variability</th>\
         <th>Type</th><th>Unit (display unit)</th><th>Start</th><th>Min/max</th>\
         <th>Description</th><th>Source</th></tr>\n",
    );
    for v in &table.variables {
        let initial = v
            .initial
            .map(|i| format!(", initial {}", i.as_str()))
            .unwrap_or_default();
        let _ = writeln!(
            h,
            "<tr id=\"{id}\"><td><code>{name}</code></td><td class=\"num\">{vr}</td><td>{caus}</td>\
             <td>{var}{initial}</td><td>{ty}</td><td>{unit}</td><td class=\"num\">{start}</td>\
             <td class=\"num\">{range}</td><td>{desc}</td><td>{src}</td></tr>",
            id = e(v.name),
            name = e(v.name),
            vr = v.vr,
            caus = v.causality.as_str(),
            var = v.variability.as_str(),
            initial = e(&initial),
            ty = e(&type_text(v)),
            unit = e(&unit_text(v)),
            start = e(&start_text(table, v)),
            range = e(&range_text(v)),
            desc = e(v.description),
            src = e(v.source),
        );
    }
    h.push_str("</table>\n");

    if !table.units.is_empty() {
        h.push_str("<h2>Units</h2>\n<table>\n<tr><th>Unit</th><th>Display units</th></tr>\n");
        for u in &table.units {
            let du: Vec<String> = u
                .display_units
                .iter()
                .map(|(n, f, o)| format!("{n} = {} · x + {}", format_f64(*f), format_f64(*o)))
                .collect();
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td></tr>",
                e(u.name),
                e(&du.join("; "))
            );
        }
        h.push_str("</table>\n");
    }
    if !table.enumerations.is_empty() {
        h.push_str("<h2>Enumerations</h2>\n");
        for en in &table.enumerations {
            let _ = writeln!(
                h,
                "<h3>{}</h3>\n<table>\n<tr><th>Item</th><th>Value</th><th>Description</th></tr>",
                e(en.name)
            );
            for (n, v, d) in &en.items {
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td class=\"num\">{v}</td><td>{}</td></tr>",
                    e(n),
                    e(d)
                );
            }
            h.push_str("</table>\n");
        }
    }
    h.push_str("<p>Generated by auv-fmu from the FMU's variable table.</p>\n</body>\n</html>\n");
    h
}
