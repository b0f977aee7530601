//! `dist/AUVSystem.ssp` (SSP 1.0): `AUVPlant` and `AUVAutopilot` connected port to port.
//!
//! The connections are derived from the two variable tables, not listed by hand: every
//! autopilot output that has a plant input of the same name drives it, and every plant
//! output that has an autopilot input of the same name feeds it. `SystemStructure.ssd` holds
//! the two components (the FMUs of this build under `resources/`), their connected connectors
//! (plus the autopilot's diagnostic outputs), the units and a default experiment. The archive
//! is written with the packager's deterministic zip, so a build writes the same bytes from the
//! same FMUs.

use std::path::{Path, PathBuf};

use auv_autopilot_fmu::table::autopilot_table;
use auv_plant_fmu::table::plant_table;
use model_description::{format_f64, html_escape, Causality, Kind, ModelTable, Variable};

use crate::package::zip_entries;

pub const SSP_FILE: &str = "AUVSystem.ssp";
const PLANT: &str = "plant";
const AUTOPILOT: &str = "autopilot";
/// Autopilot outputs shown as connectors although nothing reads them.
const DIAGNOSTICS: [&str; 4] = [
    "theta_ref",
    "psi_cmd",
    "cross_track_error",
    "mission_complete",
];

/// One connection: (start element, connector) to (end element, connector).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    pub from: (&'static str, &'static str),
    pub to: (&'static str, &'static str),
}

fn by_name<'t>(t: &'t ModelTable, name: &str) -> Option<&'t Variable> {
    t.variables.iter().find(|v| v.name == name)
}

/// Same-named output-to-input pairs from `a` (element `a_name`) to `b`, in `a`'s table order.
fn same_named(
    a: &'static ModelTable,
    a_name: &'static str,
    b: &'static ModelTable,
    b_name: &'static str,
) -> Vec<Connection> {
    a.variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .filter(|v| by_name(b, v.name).is_some_and(|w| w.causality == Causality::Input))
        .map(|v| Connection {
            from: (a_name, v.name),
            to: (b_name, v.name),
        })
        .collect()
}

/// Every connection of the system: commands first, then measurements.
pub fn connections() -> Vec<Connection> {
    let (plant, autopilot) = (plant_table(), autopilot_table());
    let mut c = same_named(autopilot, AUTOPILOT, plant, PLANT);
    c.extend(same_named(plant, PLANT, autopilot, AUTOPILOT));
    c
}

fn connector_xml(v: &Variable, out: &mut String) {
    let kind = match v.causality {
        Causality::Input => "input",
        _ => "output",
    };
    let ty = match &v.kind {
        Kind::Real { unit: Some(u), .. } => format!("<ssc:Real unit=\"{}\"/>", html_escape(u)),
        Kind::Real { .. } => "<ssc:Real/>".to_string(),
        Kind::Boolean => "<ssc:Boolean/>".to_string(),
        Kind::Integer { .. } => "<ssc:Integer/>".to_string(),
        Kind::Enumeration { .. } => "<ssc:Integer/>".to_string(),
        Kind::String => "<ssc:String/>".to_string(),
    };
    out.push_str(&format!(
        "        <ssd:Connector name=\"{}\" kind=\"{kind}\">{ty}</ssd:Connector>\n",
        html_escape(v.name)
    ));
}

fn component_xml(element: &str, table: &ModelTable, names: &[&str], out: &mut String) {
    out.push_str(&format!(
        "      <ssd:Component name=\"{element}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}.fmu\">\n        <ssd:Connectors>\n",
        table.model_identifier
    ));
    // Connectors in table order, each once.
    for v in table.variables.iter().filter(|v| names.contains(&v.name)) {
        connector_xml(v, out);
    }
    out.push_str("        </ssd:Connectors>\n      </ssd:Component>\n");
}

/// `SystemStructure.ssd`.
pub fn ssd_xml() -> String {
    let (plant, autopilot) = (plant_table(), autopilot_table());
    let experiment = &autopilot.default_experiment;
    let cons = connections();
    let ends = |element: &str| -> Vec<&str> {
        cons.iter()
            .flat_map(|c| [c.from, c.to])
            .filter(|e| e.0 == element)
            .map(|e| e.1)
            .collect()
    };
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(concat!(
        "<ssd:SystemStructureDescription xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" ",
        "xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" version=\"1.0\" name=\"AUVSystem\" ",
        "generationTool=\"auv-fmu cargo xtask dist\">\n",
        "  <ssd:System name=\"AUVSystem\" description=\"AUVPlant driven by AUVAutopilot, connected port to port ",
        "(the communication step is the controller's sample time)\">\n",
        "    <ssd:Elements>\n"
    ));
    component_xml(PLANT, plant, &ends(PLANT), &mut x);
    let mut ap_names = ends(AUTOPILOT);
    ap_names.extend(DIAGNOSTICS);
    component_xml(AUTOPILOT, autopilot, &ap_names, &mut x);
    x.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for c in &cons {
        x.push_str(&format!(
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>\n",
            c.from.0,
            html_escape(c.from.1),
            c.to.0,
            html_escape(c.to.1)
        ));
    }
    x.push_str("    </ssd:Connections>\n  </ssd:System>\n  <ssd:Units>\n");
    // The units of both tables, each once, in name order.
    let mut units: Vec<_> = plant.units.iter().chain(&autopilot.units).collect();
    units.sort_by_key(|u| u.name);
    units.dedup_by_key(|u| u.name);
    const BASE: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
    for u in units {
        let mut attrs = String::new();
        for (name, e) in BASE.iter().zip(u.base) {
            if e != 0 {
                attrs.push_str(&format!(" {name}=\"{e}\""));
            }
        }
        if u.factor != 1.0 {
            attrs.push_str(&format!(" factor=\"{}\"", format_f64(u.factor)));
        }
        if u.offset != 0.0 {
            attrs.push_str(&format!(" offset=\"{}\"", format_f64(u.offset)));
        }
        x.push_str(&format!(
            "    <ssc:Unit name=\"{}\"><ssc:BaseUnit{attrs}/></ssc:Unit>\n",
            html_escape(u.name)
        ));
    }
    // The default experiment is AUVAutopilot's (its modelDescription says the same), and the
    // communication step the system is designed for is stated in an annotation: SSP 1.0 has no
    // step-size attribute, and fmpy's simulate_ssp ignores the default experiment anyway.
    x.push_str(&format!(
        "  </ssd:Units>\n  <ssd:DefaultExperiment startTime=\"{}\" stopTime=\"{}\">\n",
        format_f64(experiment.start_time),
        format_f64(experiment.stop_time)
    ));
    x.push_str(&format!(
        "    <ssd:Annotations>\n      <ssc:Annotation type=\"org.auv-fmu.communication-step\">\n        <auv:CommunicationStep xmlns:auv=\"urn:auv-fmu\" designed=\"{}\" largest=\"{}\" unit=\"s\" plantStepSize=\"{}\" plantNote=\"{}\"/>\n      </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>\n",
        format_f64(experiment.step_size),
        format_f64(auv_autopilot_fmu::table::MAX_SAMPLE_TIME),
        format_f64(plant.default_experiment.step_size),
        html_escape(PLANT_STEP_NOTE)
    ));
    x.push_str("</ssd:SystemStructureDescription>\n");
    x
}

/// Why AUVPlant's own default experiment has another step than the system's: said in the
/// SSP's annotation (and the README) so that a user comparing the two is not left guessing.
const PLANT_STEP_NOTE: &str =
    "AUVPlant's own DefaultExperiment stepSize is its internal RK4 step h, \
    not the system's communication step: the plant integrates on a fixed grid of h whatever the \
    communication step (0.05 s gives the same trajectory), and 0.01 s is also the step a \
    fixed-step Model Exchange solver needs (explicit Euler is unstable on the roll mode above \
    1.5 ms, RK4 inaccurate above 0.01 s)";

/// The parameter sets shipped beside the system, under `resources/` (not bound by default:
/// the system runs the paper's vehicle; bind one to the `plant` component to use it).
pub const PARAMETER_SETS: [&str; 1] = ["remus100"];

/// The plant parameters of a named profile (`auv_fmu::profile`) that differ from the FMU's
/// start values, as (name, value), in the plant table's order.
pub fn profile_values(profile: &str) -> Result<Vec<(&'static str, f64)>, String> {
    let params = auv_fmu::profile::named(profile).map_err(|e| e.to_string())?;
    let defaults = auv_fmu::VehicleParams::default();
    Ok(auv_fmu::params::FIELDS
        .iter()
        .filter_map(|f| {
            let value = params.get(f.name)?;
            (value.to_bits() != defaults.get(f.name)?.to_bits()).then_some((f.name, value))
        })
        .collect())
}

/// `resources/<profile>.ssv` (SSP 1.0 parameter values): the profile's plant parameters,
/// named relative to the system (`plant.K_up`), so the set fits a ParameterBinding on the
/// system and fmpy's `simulate_ssp(..., parameter_set=read_ssv(ssp, "resources/remus100.ssv"))`.
pub fn ssv_xml(profile: &str) -> Result<String, String> {
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<ssv:ParameterSet xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" \
         name=\"{profile}\">\n  <ssv:Parameters>\n"
    ));
    for (name, value) in profile_values(profile)? {
        x.push_str(&format!(
            "    <ssv:Parameter name=\"{PLANT}.{}\"><ssv:Real value=\"{}\"/></ssv:Parameter>\n",
            html_escape(name),
            format_f64(value)
        ));
    }
    x.push_str("  </ssv:Parameters>\n</ssv:ParameterSet>\n");
    Ok(x)
}

/// Writes `<dist>/AUVSystem.ssp` from the FMUs already in `dist`.
pub fn write_ssp(dist: &Path) -> Result<PathBuf, String> {
    let mut entries = vec![("SystemStructure.ssd".to_string(), ssd_xml().into_bytes())];
    for profile in PARAMETER_SETS {
        entries.push((
            format!("resources/{profile}.ssv"),
            ssv_xml(profile)?.into_bytes(),
        ));
    }
    for t in [plant_table(), autopilot_table()] {
        let fmu = dist.join(format!("{}.fmu", t.model_identifier));
        let bytes = std::fs::read(&fmu)
            .map_err(|e| format!("{SSP_FILE}: reading {}: {e}", fmu.display()))?;
        entries.push((format!("resources/{}.fmu", t.model_identifier), bytes));
    }
    let out = dist.join(SSP_FILE);
    std::fs::write(&out, zip_entries(&entries)?)
        .map_err(|e| format!("writing {}: {e}", out.display()))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use auv_autopilot_fmu::table::MEASUREMENTS;

    #[test]
    fn every_command_and_needed_measurement_is_connected() {
        let cons = connections();
        let ap = autopilot_table();
        let plant = plant_table();
        for name in ["n_prop", "delta_s1", "delta_s2", "delta_r1", "delta_r2"] {
            assert!(
                cons.iter()
                    .any(|c| c.from == (AUTOPILOT, name) && c.to == (PLANT, name)),
                "{name}"
            );
        }
        // Every autopilot input named like a plant output is fed; the references stay open.
        for v in ap
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
        {
            let fed = cons.iter().any(|c| c.to == (AUTOPILOT, v.name));
            assert_eq!(fed, by_name(plant, v.name).is_some(), "{}", v.name);
        }
        for c in &cons {
            let (a, b) = if c.from.0 == PLANT {
                (plant, ap)
            } else {
                (ap, plant)
            };
            let (s, e) = (by_name(a, c.from.1).unwrap(), by_name(b, c.to.1).unwrap());
            assert_eq!(
                (s.causality, e.causality),
                (Causality::Output, Causality::Input)
            );
            assert_eq!(s.kind, e.kind, "{}: type and unit", s.name);
        }
        assert_eq!(cons.len(), 5 + MEASUREMENTS.len());
    }

    #[test]
    fn remus100_parameter_set_names_plant_parameters_with_the_profile_values() {
        let x = ssv_xml("remus100").unwrap();
        let profile = auv_fmu::profile::named("remus100").unwrap();
        let values = profile_values("remus100").unwrap();
        // The four choices of MODEL.md 12 are all in it, and nothing that is a default.
        for name in [
            "fin_pair_mean",
            "K_up",
            "X_qq",
            "prop_model",
            "prop_reverse",
        ] {
            assert!(values.iter().any(|(n, _)| *n == name), "{name}");
        }
        for (name, value) in &values {
            let v = by_name(plant_table(), name).expect("a plant variable");
            assert_eq!(v.causality, Causality::Parameter, "{name}");
            assert_eq!(Some(*value), profile.get(name));
            assert!(x.contains(&format!(
                "<ssv:Parameter name=\"{PLANT}.{name}\"><ssv:Real value=\"{}\"/></ssv:Parameter>",
                format_f64(*value)
            )));
            // The value written reads back exactly.
            assert_eq!(format_f64(*value).parse::<f64>().unwrap(), *value, "{name}");
        }
        assert!(ssv_xml("no-such-profile").is_err());
    }

    #[test]
    fn ssd_is_deterministic_and_names_the_resources() {
        let a = ssd_xml();
        assert_eq!(a, ssd_xml());
        assert!(a.contains("source=\"resources/AUVPlant.fmu\""));
        assert!(a.contains("source=\"resources/AUVAutopilot.fmu\""));
        assert!(a.contains(
            "<ssd:Connection startElement=\"autopilot\" startConnector=\"n_prop\" endElement=\"plant\" endConnector=\"n_prop\"/>"
        ));
    }
}
