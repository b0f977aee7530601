//! The table of `Trivial` is valid and its modelDescription.xml can be generated.

#[test]
fn table_is_consistent() {
    let t = probe_fmu::model_table();
    model_description::check_table(t).unwrap();
    let xml = model_description::model_description_xml(t);
    assert!(xml.contains("modelIdentifier=\"Probe\""), "{xml}");
    assert!(xml.contains(&model_description::guid(t)));
    assert!(t.capabilities.can_not_use_memory_management_functions);
}
