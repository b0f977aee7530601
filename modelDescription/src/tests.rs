//! Unit tests of the generators and the checker, on [`crate::sample_table`].

use quick_xml::events::Event;
use quick_xml::Reader;

use crate::*;

/// A minimal DOM, parsed back from the generated XML with quick-xml.
#[derive(Debug)]
struct Node {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Node>,
}

impl Node {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
    fn child(&self, name: &str) -> &Node {
        self.children
            .iter()
            .find(|c| c.name == name)
            .unwrap_or_else(|| panic!("no <{name}> in <{}>", self.name))
    }
    fn child_names(&self) -> Vec<&str> {
        self.children.iter().map(|c| c.name.as_str()).collect()
    }
}

fn node(e: &quick_xml::events::BytesStart<'_>) -> Node {
    Node {
        name: String::from_utf8(e.name().as_ref().to_vec()).unwrap(),
        attrs: e
            .attributes()
            .map(|a| {
                let a = a.expect("well-formed attribute");
                (
                    String::from_utf8(a.key.as_ref().to_vec()).unwrap(),
                    a.unescape_value().expect("valid escapes").into_owned(),
                )
            })
            .collect(),
        children: vec![],
    }
}

/// Parses `xml`, failing on anything that is not well-formed; returns the root element.
fn parse(xml: &str) -> Node {
    let mut reader = Reader::from_str(xml);
    reader.config_mut().check_end_names = true;
    let mut stack: Vec<Node> = vec![Node {
        name: "#document".into(),
        attrs: vec![],
        children: vec![],
    }];
    let mut saw_decl = false;
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Decl(_) => saw_decl = true,
            Event::Start(e) => stack.push(node(&e)),
            Event::Empty(e) => stack.last_mut().unwrap().children.push(node(&e)),
            Event::End(_) => {
                let n = stack.pop().unwrap();
                stack.last_mut().unwrap().children.push(n);
            }
            Event::Text(t) => assert!(t.unescape().unwrap().trim().is_empty(), "stray text"),
            Event::Eof => break,
            _ => {}
        }
    }
    assert!(saw_decl, "no XML declaration");
    let mut doc = stack.pop().unwrap();
    assert!(stack.is_empty(), "unclosed elements");
    assert_eq!(doc.children.len(), 1, "one root element");
    doc.children.pop().unwrap()
}

fn var_index(table: &ModelTable, name: &str) -> usize {
    table.by_name(name).unwrap().0 + 1
}

#[test]
fn sample_table_passes_check() {
    check_table(&sample_table()).unwrap();
}

#[test]
fn xml_is_well_formed_and_in_schema_order() {
    let table = sample_table();
    let xml = model_description_xml(&table);
    let root = parse(&xml);
    assert_eq!(root.name, "fmiModelDescription");
    assert_eq!(root.attr("fmiVersion"), Some("2.0"));
    assert_eq!(root.attr("guid"), Some(guid(&table).as_str()));
    assert_eq!(root.attr("variableNamingConvention"), Some("structured"));
    assert_eq!(root.attr("numberOfEventIndicators"), Some("0"));
    assert_eq!(
        root.attr("generationTool"),
        Some(concat!("auv-fmu ", env!("CARGO_PKG_VERSION")))
    );
    assert_eq!(root.attr("generationDateAndTime"), None);
    let dated = parse(&crate::model_description_xml_dated(
        &table,
        Some("2026-01-02T03:04:05Z"),
    ));
    assert_eq!(
        dated.attr("generationDateAndTime"),
        Some("2026-01-02T03:04:05Z")
    );
    assert_eq!(
        root.child_names(),
        [
            "ModelExchange",
            "CoSimulation",
            "UnitDefinitions",
            "TypeDefinitions",
            "LogCategories",
            "DefaultExperiment",
            "ModelVariables",
            "ModelStructure"
        ]
    );
    let cs = root.child("CoSimulation");
    assert_eq!(cs.attr("modelIdentifier"), Some("sample"));
    assert_eq!(
        cs.attr("canHandleVariableCommunicationStepSize"),
        Some("true")
    );
    assert_eq!(cs.attr("canRunAsynchronuously"), Some("false"));
    assert_eq!(
        root.child("LogCategories").children.len(),
        STANDARD_LOG_CATEGORIES.len()
    );

    let units = root.child("UnitDefinitions");
    let m_s = units
        .children
        .iter()
        .find(|u| u.attr("name") == Some("m/s"))
        .unwrap();
    let base = m_s.child("BaseUnit");
    assert_eq!(
        base.attrs,
        [
            ("m".to_string(), "1".to_string()),
            ("s".to_string(), "-1".to_string())
        ]
    );
    let k = units
        .children
        .iter()
        .find(|u| u.attr("name") == Some("K"))
        .unwrap();
    assert_eq!(k.child_names(), ["BaseUnit", "DisplayUnit"]);
    assert_eq!(k.child("DisplayUnit").attr("offset"), Some("-273.15"));

    let items = &root
        .child("TypeDefinitions")
        .child("SimpleType")
        .child("Enumeration")
        .children;
    assert_eq!(items.len(), 2);
    assert_eq!(items[1].attr("value"), Some("2"));

    let vars = &root.child("ModelVariables").children;
    assert_eq!(vars.len(), table.variables.len());
    for (sv, v) in vars.iter().zip(&table.variables) {
        assert_eq!(sv.name, "ScalarVariable");
        assert_eq!(sv.attr("name"), Some(v.name));
        assert_eq!(sv.attr("valueReference"), Some(v.vr.to_string().as_str()));
        assert_eq!(sv.attr("causality"), Some(v.causality.as_str()));
        assert_eq!(sv.children.len(), 1);
        assert_eq!(sv.children[0].name, v.kind.element_name());
    }
    let by_name = |n: &str| vars.iter().find(|sv| sv.attr("name") == Some(n)).unwrap();
    // derivative is the 1-based index of the state
    let x_index = var_index(&table, "x").to_string();
    assert_eq!(
        by_name("der(x)").child("Real").attr("derivative"),
        Some(x_index.as_str())
    );
    assert_eq!(by_name("k").child("Real").attr("start"), Some("1e-8"));
    assert_eq!(by_name("T").child("Real").attr("start"), Some("302.541166"));
    assert_eq!(
        by_name("k").attr("description"),
        Some("Gain <of the lag> & \"rate\"")
    );
    assert_eq!(
        by_name("label").child("String").attr("start"),
        Some("lag & <co>")
    );
    assert_eq!(
        by_name("mode").child("Enumeration").attr("declaredType"),
        Some("Mode")
    );
    assert_eq!(
        by_name("enabled").child("Boolean").attr("start"),
        Some("true")
    );
    assert_eq!(by_name("time").attr("initial"), None);
    assert_eq!(by_name("time").child("Real").attr("start"), None);
    assert!(xml.contains("valueReference=\"0\""));

    let ms = root.child("ModelStructure");
    assert_eq!(
        ms.child_names(),
        ["Outputs", "Derivatives", "InitialUnknowns"]
    );
    let outputs = &ms.child("Outputs").children;
    assert_eq!(
        outputs[0].attr("index"),
        Some(var_index(&table, "y").to_string().as_str())
    );
    assert_eq!(outputs[0].attr("dependencies"), Some(x_index.as_str()));
    assert_eq!(
        outputs[1].attr("index"),
        Some(var_index(&table, "count").to_string().as_str())
    );
    assert_eq!(outputs[1].attr("dependencies"), None);
    let der = &ms.child("Derivatives").children[0];
    assert_eq!(
        der.attr("index"),
        Some(var_index(&table, "der(x)").to_string().as_str())
    );
    // dependencies are sorted indices: u (3) before x (4)
    let deps = format!("{} {}", var_index(&table, "u"), var_index(&table, "x"));
    assert_eq!(der.attr("dependencies"), Some(deps.as_str()));
    // generated InitialUnknowns: outputs calculated, calculated parameter, der(x); sorted
    let iu: Vec<usize> = ms
        .child("InitialUnknowns")
        .children
        .iter()
        .map(|u| u.attr("index").unwrap().parse().unwrap())
        .collect();
    let mut expected: Vec<usize> = ["der(x)", "y", "k2", "count"]
        .iter()
        .map(|n| var_index(&table, n))
        .collect();
    expected.sort_unstable();
    assert_eq!(iu, expected);
}

#[test]
fn xml_omits_absent_interfaces_and_empty_lists() {
    let mut table = sample_table();
    table.capabilities.model_exchange = false;
    table.units.clear();
    table.enumerations.clear();
    table
        .variables
        .retain(|v| v.name == "time" || v.name == "k");
    if let Kind::Real { unit, .. } = &mut table.variables[0].kind {
        *unit = None;
    }
    if let Kind::Real { unit, .. } = &mut table.variables[1].kind {
        *unit = None;
    }
    table.outputs.clear();
    table.derivatives.clear();
    check_table(&table).unwrap();
    let root = parse(&model_description_xml(&table));
    assert_eq!(
        root.child_names(),
        [
            "CoSimulation",
            "LogCategories",
            "DefaultExperiment",
            "ModelVariables",
            "ModelStructure"
        ]
    );
    assert!(root.child("ModelStructure").children.is_empty());
}

#[test]
fn explicit_initial_unknowns_are_sorted_and_checked() {
    let mut table = sample_table();
    table.initial_unknowns = vec![
        Dependency {
            vr: 5,
            depends_on: Some(vec![3]),
        },
        Dependency {
            vr: 4,
            depends_on: Some(vec![3, 2]),
        },
        Dependency {
            vr: 6,
            depends_on: Some(vec![1]),
        },
        Dependency {
            vr: 0,
            depends_on: None,
        },
    ];
    check_table(&table).unwrap();
    let root = parse(&model_description_xml(&table));
    let iu = &root
        .child("ModelStructure")
        .child("InitialUnknowns")
        .children;
    let idx: Vec<usize> = iu
        .iter()
        .map(|u| u.attr("index").unwrap().parse().unwrap())
        .collect();
    let mut sorted = idx.clone();
    sorted.sort_unstable();
    assert_eq!(idx, sorted);
    assert_eq!(idx.len(), 4);

    table.initial_unknowns.pop(); // count is required
    let err = check_table(&table).unwrap_err();
    assert!(err.contains("requires count"), "{err}");
}

#[test]
fn guid_is_stable_and_formatted() {
    let a = guid(&sample_table());
    assert_eq!(a, guid(&sample_table()));
    assert_eq!(a.len(), 38);
    let bytes = a.as_bytes();
    assert_eq!((bytes[0], bytes[37]), (b'{', b'}'));
    for (i, c) in a[1..37].char_indices() {
        if [8, 13, 18, 23].contains(&i) {
            assert_eq!(c, '-');
        } else {
            assert!(c.is_ascii_hexdigit() && !c.is_ascii_uppercase(), "{a}");
        }
    }
    assert_eq!(a, guid(&sample_table().clone()));
}

#[test]
fn guid_changes_with_any_field() {
    let base = guid(&sample_table());
    type Change = Box<dyn Fn(&mut ModelTable)>;
    let mut changes: Vec<Change> = vec![
        Box::new(|t| t.model_name = "Other"),
        Box::new(|t| t.version = "0.1.1"),
        Box::new(|t| t.capabilities.can_get_and_set_fmu_state = true),
        Box::new(|t| t.default_experiment.step_size = f64::from_bits(0.01f64.to_bits() + 1)),
        Box::new(|t| t.units[2].display_units[0].1 = 10.0),
        Box::new(|t| t.enumerations[0].items[0].2 = "changed"),
        Box::new(|t| t.variables[1].description = "changed".into()),
        Box::new(|t| t.variables[1].source = "changed"),
        Box::new(|t| t.variables[2].start = Start::Real(-0.0)),
        Box::new(|t| t.variables[3].initial = Some(Initial::Approx)),
        Box::new(|t| t.variables.swap(1, 2)),
        Box::new(|t| t.outputs[1].depends_on = Some(vec![])),
        Box::new(|t| t.derivatives[0].depends_on = None),
        Box::new(|t| {
            t.initial_unknowns.push(Dependency {
                vr: 5,
                depends_on: None,
            })
        }),
    ];
    // string boundaries matter: moving a character from one field to the next changes it too
    changes.push(Box::new(|t| {
        t.author = "auv-fm";
        t.copyright = "uauv-fmu authors";
    }));
    let mut seen = std::collections::HashSet::new();
    seen.insert(base.clone());
    for (i, change) in changes.iter().enumerate() {
        let mut t = sample_table();
        change(&mut t);
        let g = guid(&t);
        assert!(seen.insert(g), "change {i} did not give a new GUID");
    }
}

#[test]
fn lookups_by_value_reference() {
    let table = sample_table();
    let index = VrIndex::new(&table);
    assert_eq!(index.real(3).unwrap().1.name, "x");
    assert_eq!(index.integer(0).unwrap().1.name, "count");
    assert_eq!(index.integer(1).unwrap().1.name, "mode"); // enumerations share the Integer space
    assert_eq!(index.boolean(0).unwrap().1.name, "enabled");
    assert_eq!(index.string(0).unwrap().1.name, "label");
    assert!(index.real(99).is_none());
    assert!(index.boolean(1).is_none());
    for (i, v) in table.variables.iter().enumerate() {
        assert_eq!(index.get(v.base_type(), v.vr).unwrap().0, i);
        assert_eq!(table.find(v.base_type(), v.vr).unwrap().0, i);
    }
    assert_eq!(table.real(5), index.real(5));
    let x = table.by_name("x").unwrap().0;
    let dx = table.by_name("der(x)").unwrap().0;
    assert_eq!(table.states(), vec![(x, dx)]);
}

fn rejected(change: impl Fn(&mut ModelTable), expected: &str) {
    let mut t = sample_table();
    change(&mut t);
    let err = check_table(&t).expect_err(expected);
    assert!(err.contains(expected), "expected {expected:?} in:\n{err}");
}

fn var<'a>(t: &'a mut ModelTable, name: &str) -> &'a mut Variable {
    t.variables.iter_mut().find(|v| v.name == name).unwrap()
}

#[test]
fn check_rejects_bad_tables() {
    rejected(|t| var(t, "u").name = "x", "variable x: name is not unique");
    rejected(
        |t| var(t, "u").vr = 3,
        "vr 3 is already used by u (Real value references must be unique)",
    );
    rejected(
        |t| var(t, "mode").vr = 0,
        "Integer value references must be unique",
    );
    rejected(
        |t| var(t, "k").start = Start::Integer(1),
        "does not match its type Real",
    );
    rejected(
        |t| var(t, "enabled").start = Start::Real(1.0),
        "does not match its type Boolean",
    );
    rejected(
        |t| var(t, "u").start = Start::None,
        "variable u: needs a start value",
    );
    rejected(
        |t| var(t, "k").start = Start::None,
        "variable k: needs a start value",
    );
    rejected(
        |t| var(t, "y").start = Start::Real(1.0),
        "initial calculated must not have a start value",
    );
    rejected(
        |t| var(t, "time").start = Start::Real(0.0),
        "independent variable must not have a start value",
    );
    rejected(
        |t| var(t, "k").variability = Variability::Continuous,
        "a parameter must have variability fixed or tunable",
    );
    rejected(
        |t| var(t, "k").initial = Some(Initial::Approx),
        "a parameter must have variability fixed or tunable and initial exact",
    );
    rejected(
        |t| var(t, "count").variability = Variability::Continuous,
        "only Real variables can be continuous",
    );
    rejected(
        |t| {
            if let Kind::Real { unit, .. } = &mut var(t, "u").kind {
                *unit = Some("furlong");
            }
        },
        "unit furlong is not defined",
    );
    rejected(
        |t| {
            if let Kind::Real { display_unit, .. } = &mut var(t, "u").kind {
                *display_unit = Some("degC");
            }
        },
        "display unit degC is not a display unit of m",
    );
    rejected(
        |t| var(t, "mode").kind = Kind::Enumeration { type_name: "Gear" },
        "enumeration Gear is not defined",
    );
    rejected(
        |t| var(t, "mode").start = Start::Integer(7),
        "start 7 is not an item of enumeration Mode",
    );
    rejected(
        |t| {
            if let Kind::Real { derivative_of, .. } = &mut var(t, "der(x)").kind {
                *derivative_of = Some(42);
            }
        },
        "derivative_of 42 is not the vr of a Real variable",
    );
    rejected(
        |t| t.outputs[0].depends_on = Some(vec![77]),
        "dependency 77 is not the vr of a Real input, state",
    );
    rejected(
        |t| t.outputs[0].depends_on = Some(vec![1]),
        "dependency 1 is not the vr of a Real input, state",
    );
    rejected(
        |t| t.derivatives[0].depends_on = Some(vec![77]),
        "dependency 77",
    );
    rejected(
        |t| {
            t.outputs.remove(1);
        },
        "output variable count (vr 0) is not listed",
    );
    rejected(
        |t| {
            t.outputs.push(Dependency {
                vr: 2,
                depends_on: None,
            })
        },
        "vr 2 is not the vr of an output variable",
    );
    rejected(
        |t| t.derivatives[0].vr = 3,
        "derivatives: vr 3 is not the vr of a Real variable with derivative_of",
    );
    rejected(
        |t| var(t, "u").name = "2u",
        "not a legal structured FMI name",
    );
    rejected(|t| t.model_identifier = "my fmu", "not a C identifier");
    rejected(
        |t| {
            t.capabilities = Capabilities {
                co_simulation: false,
                model_exchange: false,
                ..t.capabilities
            }
        },
        "neither co_simulation nor model_exchange",
    );
    rejected(
        |t| t.default_experiment.stop_time = -1.0,
        "stop_time -1 <= start_time 0",
    );
    rejected(
        |t| t.units.push(t.units[0].clone()),
        "unit name \"s\" is empty or not unique",
    );
    rejected(
        |t| t.enumerations[0].items[1].1 = 1,
        "value 1 is not unique",
    );
    rejected(
        |t| {
            if let Kind::Real { min, .. } = &mut var(t, "x").kind {
                *min = Some(2.0);
            }
        },
        "start 1 is outside [min, max]",
    );
    // all problems are reported, one per line
    let mut t = sample_table();
    var(&mut t, "u").start = Start::None;
    t.model_identifier = "";
    assert_eq!(check_table(&t).unwrap_err().lines().count(), 2);
}

#[test]
fn structured_names() {
    for ok in [
        "x",
        "der(x)",
        "der(a.b[1],2)",
        "a.b[1,2].c",
        "_x1",
        "'quoted name'",
        "nu.u_r",
    ] {
        assert!(is_structured_name(ok), "{ok}");
    }
    for bad in ["", "1x", "a..b", "a.", "a[]", "der(x", "a b", "x[1", "''"] {
        assert!(!is_structured_name(bad), "{bad}");
    }
}

#[test]
fn documentation_lists_every_variable_escaped() {
    let table = sample_table();
    let html = documentation_html(&table, &crate::Page::empty());
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(!html.contains("http://") && !html.contains("https://") && !html.contains("src="));
    for v in &table.variables {
        assert!(
            html.contains(&format!("<code>{}</code>", html_escape(v.name))),
            "{}",
            v.name
        );
    }
    assert!(html.contains("Gain &lt;of the lag&gt; &amp; &quot;rate&quot;"));
    assert!(!html.contains("<of the lag>"));
    assert!(html.contains("m (cm)"));
    assert!(html.contains("2 (on)"));
    assert!(html.contains(&guid(&table)));
    assert!(html.contains("302.541166"));
}
