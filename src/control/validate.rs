//! Checks of a restored (deserialised) autopilot, kept apart from the control laws.

use super::{blocks, Autopilot, Inner};

impl Autopilot {
    /// The relations a restored autopilot must satisfy for its steps to be defined: every
    /// output limit a non-negative number (f64::clamp panics on lo > hi or NaN). Finiteness of
    /// the numbers themselves is the caller's check (fmi2::snapshot::check_finite).
    pub fn validate(&self) -> Result<(), String> {
        let pd = |name: &str, p: &blocks::Pd| {
            if p.lo <= p.hi {
                Ok(())
            } else {
                Err(format!("{name}: limits [{}, {}] out of order", p.lo, p.hi))
            }
        };
        let inner = |name: &str, i: &Inner| match i {
            Inner::Pd(p) => pd(name, p),
            Inner::Smc(s) if s.limit >= 0.0 => Ok(()),
            Inner::Smc(s) => Err(format!("{name}: limit {} < 0", s.limit)),
        };
        pd("depth outer loop", &self.depth.outer)?;
        inner("pitch inner loop", &self.depth.inner)?;
        pd("heading outer loop", &self.heading.outer)?;
        inner("heading inner loop", &self.heading.inner)?;
        pd("speed loop", &self.speed.pd)?;
        pd("roll loop", &self.roll.pd)?;
        let intercept = self.heading.intercept_limit;
        if intercept.is_nan() || intercept < 0.0 {
            return Err(format!(
                "intercept limit {} < 0",
                self.heading.intercept_limit
            ));
        }
        let g = &self.gains;
        if [g.fin_limit, g.rpm_limit]
            .iter()
            .any(|l| l.is_nan() || *l < 0.0)
        {
            return Err(format!(
                "fin_limit {} or rpm_limit {} < 0",
                g.fin_limit, g.rpm_limit
            ));
        }
        Ok(())
    }
}
