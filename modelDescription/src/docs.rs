//! The FMU's `documentation/index.html`: one standalone page a control engineer reads before
//! wiring the FMU, generated from the same table as modelDescription.xml plus the FMU's own
//! page text (a [`Page`], written by the FMU's crate). No external resources: the equations
//! are MathML, drawings inline SVG, so the page renders offline in any current browser.

use std::fmt::Write as _;

use crate::attrs::format_f64;
use crate::table::{Causality, Kind, ModelTable, Start, Variable};

/// A displayed equation: a caption (where it comes from) and the math in [`crate::mathml`]'s
/// notation.
pub struct Equation {
    pub caption: &'static str,
    pub math: &'static str,
}

/// A numbered modelling note (a decision where the source is silent or wrong); texts that say
/// "model note N" link to it.
pub struct Note {
    pub number: u32,
    pub title: &'static str,
    pub text: &'static str,
}

/// The hand-written parts of one FMU's page (HTML fragments unless noted).
pub struct Page {
    /// What the FMU is, for whom, in a paragraph or two.
    pub overview: &'static str,
    /// Equations with an HTML paragraph before them (None: no section).
    pub model: Option<(&'static str, &'static [Equation])>,
    /// The frames and sign-conventions section: a drawing and its text (None: no section).
    pub frames: Option<String>,
    /// Interfaces and step sizes.
    pub stepping: &'static str,
    /// Model Exchange solver advice (None when there is no Model Exchange).
    pub solver_advice: Option<&'static str>,
    /// The fmpy example (Python source, plain text).
    pub example: &'static str,
    /// Known limitations, one item each.
    pub limitations: &'static [&'static str],
    /// The paragraph before the notes (plain text).
    pub notes_intro: &'static str,
    /// The modelling notes the page carries, in order.
    pub notes: Vec<Note>,
    /// The references section (a list).
    pub references: String,
    /// The platforms the FMU carries binaries for, as the capabilities table states them.
    pub platforms: &'static str,
}

impl Page {
    /// The page of an FMU with nothing to say beyond its table.
    pub fn empty() -> Page {
        Page {
            overview: "",
            model: None,
            frames: None,
            stepping: "",
            solver_advice: None,
            example: "",
            limitations: &[],
            notes_intro: "",
            notes: vec![],
            references: String::new(),
            platforms: "",
        }
    }
}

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

const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:72em;padding:0 1em;\
line-height:1.45;color:#222}h1{margin-bottom:0.2em}p.lead{font-size:1.15em;color:#444}\
nav{background:#f4f6fa;padding:0.5em 1em;border-radius:6px}nav a{margin-right:1em}\
table{border-collapse:collapse;margin:1em 0}\
th,td{border:1px solid #bbb;padding:0.25em 0.5em;text-align:left;vertical-align:top}\
th{background:#eee}td.num{text-align:right;font-family:monospace;white-space:nowrap}\
code,pre{font-family:monospace}pre{background:#f6f6f6;padding:0.8em;overflow-x:auto;border:1px solid #ddd}\
.eq{margin:0.8em 0 1.2em 0}.eq p{margin:0.2em 0;color:#555;font-size:0.95em}\
math{font-size:1.15em}.bold{font-weight:bold}math .bold mi,math mi.bold{font-weight:bold;font-style:normal}math mi.dotted{font-style:italic}\
svg{max-width:100%;height:auto;border:1px solid #ddd}\
mtable.bmat{border-left:1.5px solid #222;border-right:1.5px solid #222;padding:0 0.15em;\
border-radius:3px}";

/// `text` with every "model note N" / "model notes N, M" / "model notes N-M" linked to the
/// page's note (the text is already HTML-escaped).
fn link_notes(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find("model note") {
        out.push_str(&rest[..i]);
        let after = &rest[i..];
        let prefix_len = if after.starts_with("model notes ") {
            "model notes ".len()
        } else if after.starts_with("model note ") {
            "model note ".len()
        } else {
            out.push_str("model note");
            rest = &after["model note".len()..];
            continue;
        };
        out.push_str(&after[..prefix_len]);
        let mut tail = &after[prefix_len..];
        loop {
            let digits: String = tail.chars().take_while(|c| c.is_ascii_digit()).collect();
            if digits.is_empty() {
                break;
            }
            let _ = write!(out, "<a href=\"#note-{digits}\">{digits}</a>");
            tail = &tail[digits.len()..];
            let sep = [", ", "-", " and "].into_iter().find(|s| {
                tail.starts_with(s) && tail[s.len()..].starts_with(|c: char| c.is_ascii_digit())
            });
            match sep {
                Some(sep) => {
                    out.push_str(sep);
                    tail = &tail[sep.len()..];
                }
                None => break,
            }
        }
        rest = tail;
    }
    out.push_str(rest);
    out
}

fn math(text: &str) -> String {
    crate::mathml::to_mathml(text).unwrap_or_else(|e| panic!("documentation equation: {e}"))
}

fn is_angle(v: &Variable) -> bool {
    matches!(
        &v.kind,
        Kind::Real {
            unit: Some("rad"),
            ..
        }
    )
}

/// A value with its degrees when the unit is rad.
fn value_text(table: &ModelTable, v: &Variable) -> String {
    let base = match v.start {
        Start::Real(x) => pretty(x),
        _ => start_text(table, v),
    };
    match (&v.start, is_angle(v)) {
        (Start::Real(x), true) if *x != 0.0 => format!(
            "{base} ({} deg)",
            format_f64((x.to_degrees() * 1e6).round() / 1e6)
        ),
        _ => base,
    }
}

fn plain_unit(v: &Variable) -> String {
    match &v.kind {
        Kind::Real { unit: Some(u), .. } => u.to_string(),
        Kind::Real { unit: None, .. } => "1".into(),
        _ => String::new(),
    }
}

/// `x` to 10 significant digits, shortest form (302.54116600000003 -> 302.541166).
fn pretty(x: f64) -> String {
    let rounded: f64 = format!("{x:.9e}").parse().unwrap_or(x);
    format_f64(rounded)
}

/// The values a variable accepts, in words a reader parses at a glance.
fn valid_range(v: &Variable) -> String {
    let bound = |x: f64| {
        if x == f64::MIN_POSITIVE {
            "0".to_string()
        } else {
            pretty(x)
        }
    };
    let (min, max) = match &v.kind {
        Kind::Real { min, max, .. } => (*min, *max),
        Kind::Integer { min, max } => (min.map(f64::from), max.map(f64::from)),
        Kind::Enumeration { .. } => return "an item below".into(),
        Kind::Boolean => return "true, false".into(),
        Kind::String => return String::new(),
    };
    let open = min == Some(f64::MIN_POSITIVE);
    match (min, max) {
        (None, None) if v.causality == Causality::Output => String::new(),
        (None, None) => "any finite value".into(),
        (Some(lo), None) => format!("{} {}", if open { ">" } else { "≥" }, bound(lo)),
        (None, Some(hi)) => format!("≤ {}", bound(hi)),
        (Some(lo), Some(hi)) => format!(
            "{}{}, {}]",
            if open { "(" } else { "[" },
            bound(lo),
            bound(hi)
        ),
    }
}

fn section(h: &mut String, id: &str, title: &str) {
    let _ = writeln!(h, "<h2 id=\"{id}\">{}</h2>", html_escape(title));
}

fn io_table(h: &mut String, table: &ModelTable) {
    let e = html_escape;
    h.push_str(
        "<table>\n<tr><th>Name</th><th>Direction</th><th>Unit</th><th>Valid range</th>\
        <th>Start</th><th>Description</th></tr>\n",
    );
    for v in table
        .variables
        .iter()
        .filter(|v| matches!(v.causality, Causality::Input | Causality::Output))
    {
        let _ =
            writeln!(
            h,
            "<tr><td><a href=\"#{id}\"><code>{name}</code></a></td><td>{dir}</td><td>{unit}</td>\
             <td class=\"num\">{range}</td><td class=\"num\">{start}</td><td>{desc}</td></tr>",
            id = e(v.name),
            name = e(v.name),
            dir = if v.causality == Causality::Input { "input" } else { "output" },
            unit = e(&plain_unit(v)),
            range = e(&valid_range(v)),
            start = e(&value_text(table, v)),
            desc = link_notes(&e(&v.description)),
        );
    }
    h.push_str("</table>\n");
}

fn parameter_table(h: &mut String, table: &ModelTable) {
    let e = html_escape;
    h.push_str(
        "<table>\n<tr><th>Name</th><th>Value</th><th>Unit</th><th>Valid range</th>\
        <th>Description</th><th>Source</th></tr>\n",
    );
    for v in table
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
    {
        let _ = writeln!(
            h,
            "<tr><td><a href=\"#{id}\"><code>{name}</code></a></td><td class=\"num\">{value}</td>\
             <td>{unit}</td><td class=\"num\">{range}</td><td>{desc}</td><td>{src}</td></tr>",
            id = e(v.name),
            name = e(v.name),
            value = e(&value_text(table, v)),
            unit = e(&plain_unit(v)),
            range = e(&valid_range(v)),
            desc = link_notes(&e(&v.description)),
            src = link_notes(&e(v.source)),
        );
    }
    h.push_str("</table>\n");
}

fn capabilities_list(h: &mut String, table: &ModelTable, platforms: &str) {
    let c = &table.capabilities;
    let yes = |b: bool| if b { "yes" } else { "no" };
    h.push_str("<table>\n");
    for (k, v) in [
        ("Co-Simulation", yes(c.co_simulation)),
        ("Model Exchange", yes(c.model_exchange)),
        (
            "Variable communication step size",
            yes(c.can_handle_variable_communication_step_size),
        ),
        ("Get and set FMU state", yes(c.can_get_and_set_fmu_state)),
        ("Serialize FMU state", yes(c.can_serialize_fmu_state)),
        (
            "Directional derivatives",
            yes(c.provides_directional_derivative),
        ),
        (
            "Several instances per process",
            yes(!c.can_be_instantiated_only_once_per_process),
        ),
        ("Platforms", platforms),
    ] {
        let _ = writeln!(h, "<tr><th>{}</th><td>{}</td></tr>", html_escape(k), v);
    }
    h.push_str("</table>\n");
    let d = &table.default_experiment;
    let _ = writeln!(
        h,
        "<p>Default experiment: from {} s to {} s, communication step {} s, tolerance {}.</p>",
        format_f64(d.start_time),
        format_f64(d.stop_time),
        format_f64(d.step_size),
        format_f64(d.tolerance)
    );
}

fn notes(h: &mut String, p: &Page) {
    let _ = writeln!(h, "<p>{}</p>", html_escape(p.notes_intro));
    for Note {
        number: n,
        title,
        text,
    } in &p.notes
    {
        let _ = writeln!(
            h,
            "<h3 id=\"note-{n}\">Model note {n}. {}</h3>\n<p>{}</p>",
            html_escape(title),
            link_notes(&html_escape(text))
        );
    }
}

fn about(h: &mut String, table: &ModelTable) {
    let e = html_escape;
    let guid = crate::guid::guid(table);
    h.push_str("<table>\n");
    for (k, v) in [
        ("Model identifier", table.model_identifier),
        ("Version", table.version),
        ("Author", table.author),
        ("Copyright", table.copyright),
        ("License", table.license),
        ("GUID", guid.as_str()),
        ("FMI version", "2.0"),
        ("Generated by", crate::xml::GENERATION_TOOL),
    ] {
        let _ = writeln!(h, "<tr><th>{}</th><td>{}</td></tr>", e(k), e(v));
    }
    h.push_str("</table>\n");
}

fn all_variables(h: &mut String, table: &ModelTable) {
    let e = html_escape;
    h.push_str(
        "<table>\n<tr><th>Name</th><th>Value reference</th><th>Causality</th><th>Variability</th>\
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
            desc = link_notes(&e(&v.description)),
            src = link_notes(&e(v.source)),
        );
    }
    h.push_str("</table>\n");
}

fn units_and_enumerations(h: &mut String, table: &ModelTable) {
    let e = html_escape;
    if !table.units.is_empty() {
        h.push_str("<h3>Units</h3>\n<table>\n<tr><th>Unit</th><th>In SI base units</th><th>Display units</th></tr>\n");
        for u in &table.units {
            let du: Vec<String> = u
                .display_units
                .iter()
                .map(|(n, f, o)| format!("{n} = {} · x + {}", format_f64(*f), format_f64(*o)))
                .collect();
            let names = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
            let base: Vec<String> = names
                .iter()
                .zip(u.base)
                .filter(|(_, p)| *p != 0)
                .map(|(n, p)| {
                    if p == 1 {
                        n.to_string()
                    } else {
                        format!("{n}^{p}")
                    }
                })
                .collect();
            let factor = if u.factor == 1.0 {
                String::new()
            } else {
                format!("{} ", format_f64(u.factor))
            };
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
                e(u.name),
                e(&format!(
                    "{factor}{}",
                    if base.is_empty() {
                        "1".into()
                    } else {
                        base.join("·")
                    }
                )),
                e(&du.join("; "))
            );
        }
        h.push_str("</table>\n");
    }
    for en in &table.enumerations {
        let _ = writeln!(
            h,
            "<h3>Enumeration {}</h3>\n<table>\n<tr><th>Item</th><th>Value</th><th>Description</th></tr>",
            e(en.name)
        );
        for (n, v, d) in &en.items {
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td class=\"num\">{v}</td><td>{}</td></tr>",
                e(n),
                link_notes(&e(d))
            );
        }
        h.push_str("</table>\n");
    }
}

/// The documentation page of `table`, with the FMU's own text `p`.
pub fn documentation_html(table: &ModelTable, p: &Page) -> String {
    let e = html_escape;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{name}: FMI 2.0 FMU</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{name}</h1>\n\
         <p class=\"lead\">{desc}</p>\n",
        name = e(table.model_name),
        desc = e(table.description),
    );
    let mut contents = vec![];
    if p.model.is_some() {
        contents.push(("model", "What it models"));
    }
    if p.frames.is_some() {
        contents.push(("frames", "Frames and signs"));
    }
    contents.extend([
        ("io", "Inputs and outputs"),
        ("parameters", "Parameters"),
        ("interfaces", "Interfaces and step sizes"),
    ]);
    if p.solver_advice.is_some() && table.capabilities.model_exchange {
        contents.push(("solver", "Solver advice"));
    }
    if !p.example.is_empty() {
        contents.push(("example", "Example"));
    }
    contents.push(("limitations", "Limitations"));
    if !p.notes.is_empty() {
        contents.push(("notes", "Model notes"));
    }
    if !p.references.is_empty() {
        contents.push(("references", "References"));
    }
    contents.extend([("variables", "All variables"), ("about", "About")]);
    h.push_str("<nav>");
    for (id, title) in &contents {
        let _ = write!(h, "<a href=\"#{id}\">{}</a>", e(title));
    }
    h.push_str("</nav>\n");
    h.push_str(&link_notes(p.overview));

    if let Some((text, equations)) = p.model {
        section(&mut h, "model", "What it models");
        h.push_str(&link_notes(text));
        for eq in equations {
            h.push_str("<div class=\"eq\">");
            if !eq.caption.is_empty() {
                let _ = write!(h, "<p>{}</p>", link_notes(&e(eq.caption)));
            }
            h.push_str(&math(eq.math));
            h.push_str("</div>\n");
        }
    }
    if let Some(frames) = &p.frames {
        section(&mut h, "frames", "Frames and sign conventions");
        h.push_str(frames);
    }
    section(&mut h, "io", "Inputs and outputs");
    io_table(&mut h, table);
    section(&mut h, "parameters", "Parameters");
    h.push_str(
        "<p>Every parameter with its default value, unit, the values it accepts (others \
        are refused with an error naming the parameter) and where the value comes from.</p>\n",
    );
    parameter_table(&mut h, table);
    section(&mut h, "interfaces", "Interfaces and step sizes");
    capabilities_list(&mut h, table, p.platforms);
    h.push_str(&link_notes(p.stepping));
    if let (Some(advice), true) = (p.solver_advice, table.capabilities.model_exchange) {
        section(&mut h, "solver", "Model Exchange solver advice");
        h.push_str(&link_notes(advice));
    }
    if !p.example.is_empty() {
        section(&mut h, "example", "Example with fmpy");
        let _ = writeln!(h, "<pre><code>{}</code></pre>", e(p.example));
    }
    section(&mut h, "limitations", "Known limitations");
    h.push_str("<ul>\n");
    for l in p.limitations.iter() {
        let _ = writeln!(h, "<li>{}</li>", link_notes(l));
    }
    h.push_str("</ul>\n");
    if !p.notes.is_empty() {
        section(&mut h, "notes", "Model notes");
        notes(&mut h, p);
    }
    if !p.references.is_empty() {
        section(&mut h, "references", "References");
        h.push_str(&p.references);
    }
    section(&mut h, "variables", "All variables");
    all_variables(&mut h, table);
    units_and_enumerations(&mut h, table);
    section(&mut h, "about", "About this FMU");
    about(&mut h, table);
    h.push_str("</body>\n</html>\n");
    h
}
