//! The AUVPlant table is consistent and covers what the FMU promises.

use auv_plant_fmu::table::{plant_table, vr, STATE_VRS};
use model_description::{check_table, guid, model_description_xml, Causality, Kind};

#[test]
fn plant_table_passes_the_checks() {
    check_table(plant_table()).unwrap();
}

#[test]
fn every_vehicle_parameter_is_a_parameter_with_its_library_default() {
    let defaults = auv_fmu::VehicleParams::default();
    for (i, f) in auv_fmu::params::FIELDS.iter().enumerate() {
        let v = plant_table()
            .real(vr::VEHICLE + i as u32)
            .expect("parameter present")
            .1;
        assert_eq!(v.name, f.name);
        assert_eq!(v.causality, Causality::Parameter);
        assert_eq!(
            v.start,
            model_description::Start::Real(defaults.get(f.name).unwrap())
        );
    }
}

#[test]
fn states_have_derivatives_in_order() {
    let t = plant_table();
    for (i, state) in STATE_VRS.iter().enumerate() {
        let d = t.real(vr::DER + i as u32).unwrap().1;
        match d.kind {
            Kind::Real { derivative_of, .. } => assert_eq!(derivative_of, Some(*state)),
            _ => panic!("derivative is Real"),
        }
    }
}

#[test]
fn xml_and_guid_are_reproducible() {
    let a = model_description_xml(plant_table());
    let b = model_description_xml(plant_table());
    assert_eq!(a, b);
    assert!(a.contains(&guid(plant_table())));
    // Units in Modelica syntax (see units.rs): rpm as rev/min, exponents without a caret.
    assert!(a.contains("name=\"rev/min\""));
    assert!(a.contains("name=\"m/s2\""));
    for u in &plant_table().units {
        assert!(!u.name.contains('^'), "{}", u.name);
    }
}

/// DNV's libcosim does not expose FMI Enumeration variables, so every choice (the plant's and
/// the mission's `integrator`, the autopilot's `controller`, `guidance`, `gains.heading_law`)
/// is a bounded Integer whose description lists its codes.
#[test]
fn choices_are_bounded_integers_not_enumerations() {
    use auv_autopilot_fmu::table as autopilot;
    use auv_mission_fmu::table as mission;
    use trivial_fmu::table as trivial;
    let tables = [
        plant_table(),
        autopilot::autopilot_table(),
        mission::mission_table(),
        trivial::trivial_table(),
    ];
    for t in tables {
        assert!(
            t.enumerations.is_empty(),
            "{} declares enumerations",
            t.model_name
        );
        for v in &t.variables {
            assert!(
                !matches!(v.kind, Kind::Enumeration { .. }),
                "{}.{} is an Enumeration",
                t.model_name,
                v.name
            );
        }
    }
    for (t, name, codes) in [
        (plant_table(), "integrator", ["1 rk4", "2 dopri5"]),
        (
            mission::mission_table(),
            "integrator",
            ["1 rk4", "2 dopri5"],
        ),
        (
            autopilot::autopilot_table(),
            "controller",
            ["1 conventional", "2 smc"],
        ),
    ] {
        let v = t.variables.iter().find(|v| v.name == name).unwrap();
        assert_eq!(
            v.kind,
            Kind::Integer {
                min: Some(1),
                max: Some(2)
            },
            "{}.{name}",
            t.model_name
        );
        for c in codes {
            assert!(
                v.description.contains(c),
                "{}.{name}: {}",
                t.model_name,
                v.description
            );
        }
    }
}

#[test]
fn profile_switches_describe_both_choices_and_declare_their_ranges() {
    // The description is cut from the library's doc; both choices of each switch must survive
    // (", 1 ..." once read as a unit and was dropped), and the bounds the library enforces
    // are declared for the master.
    let find = |name: &str| {
        plant_table()
            .variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{name}"))
    };
    for name in ["fin_pair_mean", "prop_model"] {
        let v = find(name);
        assert!(v.description.contains("0 the paper's"), "{}", v.description);
        assert!(v.description.contains("; 1 the"), "{}", v.description);
        assert!(!v.description.contains("crate::"), "{}", v.description);
        match &v.kind {
            Kind::Real { min, max, .. } => assert_eq!((*min, *max), (Some(0.0), Some(1.0))),
            other => panic!("{other:?}"),
        }
    }
    match &find("K_up").kind {
        Kind::Real { max, .. } => assert_eq!(*max, Some(0.0)),
        other => panic!("{other:?}"),
    }
    for name in ["shaft_power", "shaft_energy"] {
        assert_eq!(find(name).causality, Causality::Output);
    }
    assert_eq!(find("shaft_power").vr, vr::SHAFT_POWER);
}
