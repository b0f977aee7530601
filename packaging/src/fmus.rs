//! The one list of FMU crates the packager knows. To add an FMU: add its crate as a
//! dependency in `packaging/Cargo.toml` and one line here.

use model_description::ModelTable;

/// One FMU crate of the workspace.
#[derive(Clone, Copy)]
pub struct FmuCrate {
    /// The Cargo package name, for `cargo build -p`.
    pub package: &'static str,
    /// The file stem of the built cdylib: `target/release/lib<stem>.so`.
    pub lib_stem: &'static str,
    /// The crate's `model_table()` accessor.
    pub table: fn() -> &'static ModelTable,
}

/// Every FMU packaged by `cargo xtask dist`, in packaging order.
pub const FMUS: &[FmuCrate] = &[FmuCrate {
    package: "trivial-fmu",
    lib_stem: "trivial_fmu",
    table: trivial_fmu::model_table,
}];
