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
        pd("speed loop", &self.speed.pd)?;
        // The depth reference's ramp limit is made of restored numbers too (`step`): it
        // must be a positive rate for its clamp.
        let ramp = 0.7 * self.u_design * (self.gains.theta_ref_limit / 2.0).sin();
        if !(ramp > 0.0 && ramp.is_finite()) {
            return Err(format!(
                "design speed {} m/s and pitch limit {} rad give no positive depth rate",
                self.u_design, self.gains.theta_ref_limit
            ));
        }
        Ok(())
    }
}
