//! FMI 2.0 model descriptions in general: the types of a variable table and what is generated
//! from one. It knows nothing about the FMUs that use it; each FMU crate declares its own table
//! (`fmus/<name>/src/table.rs`) and its documentation text.
//!
//! - [`table`]: the types of a variable table (the single source of truth of an FMU).
//! - [`model_description_xml`]: `modelDescription.xml` (FMI 2.0) from a table.
//! - [`documentation_html`]: the FMU's `documentation/index.html` from a table.
//! - [`guid()`]: the GUID, a hash of the table's canonical text.
//! - [`check_table`]: consistency checks, run before anything is generated.
//! - [`VrIndex`] and the `ModelTable::real/integer/boolean/string` lookups for the FMI layer.

pub mod attrs;
pub mod check;
pub mod conventions;
pub mod docs;
pub mod generation;
pub mod guid;
pub mod lookup;
pub mod mathml;
pub mod sample;
pub mod structure;
pub mod table;
pub mod units;
pub mod xml;

pub use attrs::{format_f64, BaseType};
pub use check::{check_table, is_structured_name};
pub use conventions::real_variable;
pub use docs::{documentation_html, html_escape, Equation, Note, Page};
pub use guid::{canonical_text, guid};
pub use lookup::VrIndex;
pub use sample::sample_table;
pub use structure::ResolvedUnknown;
pub use table::*;
pub use xml::{model_description_xml, model_description_xml_dated, GENERATION_TOOL};

#[cfg(test)]
mod tests;
