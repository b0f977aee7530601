//! The library's error type: every failure says what went wrong and, for parameters, which field.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A parameter value that physics or numerics forbids.
    #[error("invalid parameter {field}: {reason}")]
    InvalidParameter { field: String, reason: String },
    /// A parameter file that cannot be read.
    #[error("cannot parse parameters: {0}")]
    Parse(String),
    /// The trim solver found no equilibrium.
    #[error("trim failed: {0}")]
    Trim(String),
    /// The state left the range where the model means anything (NaN, Inf, absurd speeds).
    #[error("numerical blow-up: {0}")]
    BlowUp(String),
    /// An input or argument out of its domain.
    #[error("invalid input {name}: {reason}")]
    InvalidInput { name: String, reason: String },
}

impl ModelError {
    pub fn invalid(field: &str, reason: impl Into<String>) -> Self {
        ModelError::InvalidParameter {
            field: field.to_string(),
            reason: reason.into(),
        }
    }

    pub fn input(name: &str, reason: impl Into<String>) -> Self {
        ModelError::InvalidInput {
            name: name.to_string(),
            reason: reason.into(),
        }
    }
}
