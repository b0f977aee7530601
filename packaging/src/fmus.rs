//! The one list of FMU crates the packager knows. To add an FMU: a crate under `fmus/` with its
//! table beside its adapter and the feature `export`, a dependency in packaging/Cargo.toml and
//! one entry here (the packager links the crate without its C symbols to read the table).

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
pub const FMUS: &[FmuCrate] = &[
    FmuCrate {
        package: "auv-plant-fmu",
        lib_stem: "auv_plant_fmu",
        table: auv_plant_fmu::model_table,
    },
    FmuCrate {
        package: "trivial-fmu",
        lib_stem: "trivial_fmu",
        table: trivial_fmu::model_table,
    },
    FmuCrate {
        package: "auv-autopilot-fmu",
        lib_stem: "auv_autopilot_fmu",
        table: auv_autopilot_fmu::model_table,
    },
    FmuCrate {
        package: "auv-mission-fmu",
        lib_stem: "auv_mission_fmu",
        table: auv_mission_fmu::model_table,
    },
];
