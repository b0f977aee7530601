//! Checks of a restored (deserialised) autopilot that the control laws' own `validate` does not
//! make, kept apart from the laws.

use super::{blocks, Autopilot};

impl Autopilot {
    /// The clamp limits a restored autopilot carries outside its gains must be in order:
    /// `f64::clamp` panics on lo > hi or NaN, which would turn the next step into fmi2Fatal.
    pub(crate) fn validate_limits(&self) -> Result<(), String> {
        let pd = |name: &str, p: &blocks::Pd| {
            if p.lo <= p.hi {
                Ok(())
            } else {
                Err(format!("{name}: limits [{}, {}] out of order", p.lo, p.hi))
            }
        };
        pd("speed loop", &self.speed.pd)
    }
}
