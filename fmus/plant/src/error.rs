//! The one conversion between the library's errors and the FMI layer's. `auv_fmu` (plain Rust,
//! no FFI) and `fmi2` (generic, no AUV) do not depend on each other, and the orphan rule allows
//! a `From` between their two `ModelError`s in neither an FMU crate nor anywhere else, so the
//! FMU adapters (AUVPlant, AUVAutopilot, AUVMission) build their models through
//! [`AdapterError`]: `?` turns an [`auv_fmu::ModelError`] or a message into one, and `?` turns
//! that into [`fmi2::ModelError::Error`] (the call rejected, the instance unchanged), the
//! message text kept as it is.

use std::fmt;

/// A failure of an FMU adapter's own work (building the model, stepping it), with the
/// message the master's logger will show.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdapterError(pub String);

impl From<auv_fmu::ModelError> for AdapterError {
    fn from(e: auv_fmu::ModelError) -> Self {
        AdapterError(e.to_string())
    }
}

impl From<String> for AdapterError {
    fn from(message: String) -> Self {
        AdapterError(message)
    }
}

impl From<AdapterError> for fmi2::ModelError {
    fn from(e: AdapterError) -> Self {
        fmi2::ModelError::Error(e.0)
    }
}

impl fmt::Display for AdapterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for AdapterError {}

#[cfg(test)]
mod tests {
    use super::*;

    /// The library's message reaches the FMI layer unchanged, as an `Error`.
    #[test]
    fn the_library_message_reaches_fmi2_as_an_error_unchanged() {
        let lib = auv_fmu::ModelError::InvalidInput {
            name: "h".into(),
            reason: "must be > 0".into(),
        };
        let text = lib.to_string();
        let fmi: fmi2::ModelError = AdapterError::from(lib).into();
        assert_eq!(fmi, fmi2::ModelError::Error(text));
    }
}
