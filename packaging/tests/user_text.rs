//! What a user of the FMUs reads (descriptions, sources, enumeration items, the model
//! description) carries no internal label: no LaTeX label of the paper, no repository path,
//! no LaTeX markup.

use auv_autopilot_fmu::table as autopilot;
use auv_mission_fmu::table as mission;
use auv_plant_fmu::table as plant;
use model_description::ModelTable;
use pages::refs::PAPER_LABELS;
use trivial_fmu::table as trivial;

fn tables() -> [&'static ModelTable; 4] {
    [
        plant::plant_table(),
        autopilot::autopilot_table(),
        mission::mission_table(),
        trivial::trivial_table(),
    ]
}

/// Every text of `table` a tool shows to a user, with where it stands.
fn texts(table: &ModelTable) -> Vec<(String, &str)> {
    let mut out = vec![("model description".to_string(), table.description)];
    for v in &table.variables {
        out.push((format!("{} description", v.name), &v.description));
        out.push((format!("{} source", v.name), v.source));
    }
    for e in &table.enumerations {
        for (item, _, d) in &e.items {
            out.push((format!("{}.{item}", e.name), *d));
        }
    }
    out
}

fn internal_label(text: &str) -> Option<String> {
    let words: Vec<&str> = text
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .collect();
    for (label, _) in PAPER_LABELS {
        if words.contains(&label) {
            return Some(format!("paper label {label}"));
        }
    }
    for bad in [
        "MODEL.md", "docs/", "fmus/", "src/", ".rs", "{", "}", "\\", "$",
    ] {
        if text.contains(bad) {
            return Some(format!("{bad:?}"));
        }
    }
    None
}

#[test]
fn no_internal_labels_reach_the_user() {
    let mut found = vec![];
    for t in tables() {
        for (what, text) in texts(t) {
            if let Some(why) = internal_label(text) {
                found.push(format!("{}: {what}: {why}: {text}", t.model_name));
            }
        }
    }
    assert!(
        found.is_empty(),
        "{} texts:\n{}",
        found.len(),
        found.join("\n")
    );
}

#[test]
fn every_parameter_has_a_description_and_a_source() {
    for t in tables() {
        for v in &t.variables {
            assert!(
                !v.description.trim().is_empty(),
                "{}: {}",
                t.model_name,
                v.name
            );
            if v.causality == model_description::Causality::Parameter {
                assert!(
                    !v.source.trim().is_empty(),
                    "{}: {} has no source",
                    t.model_name,
                    v.name
                );
            }
        }
    }
}

#[test]
fn the_detector_finds_what_it_must() {
    assert!(internal_label("PD (paper eq. eyacl)").is_some());
    assert!(internal_label("see docs/autopilot-design.md").is_some());
    assert!(internal_label("X_{u|u|}").is_some());
    assert!(internal_label("PD (paper eq. (67))").is_none());
}
