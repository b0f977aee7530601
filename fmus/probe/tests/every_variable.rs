//! Every variable the table declares can be read in every state FMI 2.0 allows, and set to its
//! own value wherever FMI 2.0 allows setting it (`fmi2_testlog::every_variable`).

use fmi2::TypeCache;

#[test]
fn every_declared_variable_is_served_in_every_allowed_state() {
    static CACHE: TypeCache = TypeCache::new();
    let checked =
        fmi2_testlog::every_variable::check_every_variable::<probe_fmu::TrivialModel>(&CACHE)
            .unwrap_or_else(|problems| panic!("{}", problems.join("\n")));
    // At least one get per variable and state visited.
    assert!(
        checked > probe_fmu::model_table().variables.len(),
        "{checked}"
    );
}
