//! The AUV-specific text and drawings of the auv-fmu FMUs' documentation, shared by the FMU
//! crates (the generic page generator is `model_description::docs`):
//! - [`pages`]: each FMU's page text, keyed by model identifier;
//! - [`refs`]: the paper's printed numbers and the project's model notes;
//! - [`figures`], [`hull`], [`icon`]: the vehicle drawn from its own hull geometry.
//!
//! One crate rather than a file beside each table, because the notes, references and the hull
//! drawing are shared by all three vehicle FMUs and by the packager's icons.

pub mod figures;
pub mod hull;
pub mod icon;
pub mod pages;
pub mod refs;

pub use pages::page;
