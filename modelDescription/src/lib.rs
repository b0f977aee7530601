//! Variable tables of the auv-fmu FMUs and what is generated from them.
//!
//! - [`table`]: the types of a variable table (the single source of truth of an FMU).
//! - `xml`: `modelDescription.xml` (FMI 2.0) from a table.
//! - `docs`: the FMU's `documentation/index.html` from a table.
//! - `guid`: the GUID, a hash of the table's canonical text.

pub mod table;
pub use table::*;
