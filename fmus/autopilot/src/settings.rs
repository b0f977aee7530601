//! The controller parameters shared by `AUVAutopilot` and `AUVMission`: controller choice,
//! lawnmower geometry, heading law and every gain, read and written through the lists of
//! [`crate::table`] (so names, value references and fields cannot
//! drift).

use crate::table::{vr, DEFAULT_LOS_LOOKAHEAD, GAINS, LAWNMOWER};
use auv_fmu::control::{ControllerKind, Gains};
use auv_fmu::guidance::{HeadingLaw, Lawnmower};
use auv_fmu::mission::{GuidedAutopilot, Profile};
use fmi2::{check_integer, check_real, ModelError, Var};
use serde::{Deserialize, Serialize};

/// Controller, survey and gains as a master sets them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerSettings {
    pub kind: ControllerKind,
    /// Every gain; `heading_law` is kept as [`HeadingLaw::CrossTrackPd`] here and chosen by
    /// `los` / `lookahead` in [`ControllerSettings::gains`].
    gains: Gains,
    los: bool,
    /// m
    lookahead: f64,
    pub survey: Lawnmower,
    /// What the mission flies (`mission_profile`).
    pub profile: Profile,
}

impl Default for ControllerSettings {
    fn default() -> Self {
        ControllerSettings {
            kind: ControllerKind::Conventional,
            gains: Gains::default(),
            los: false,
            lookahead: DEFAULT_LOS_LOOKAHEAD,
            survey: Lawnmower::default(),
            profile: Profile::Survey,
        }
    }
}

/// The mission profile of a `mission_profile` code.
fn profile_of(code: i32) -> Option<Profile> {
    match code {
        1 => Some(Profile::Survey),
        2 => Some(Profile::LaunchToRecovery),
        _ => None,
    }
}

/// The declared [min, max] of `lawnmower.legs`.
fn legs_bounds() -> (usize, usize) {
    let table = crate::table::autopilot_table();
    let legs = table.variables.iter().find(|v| {
        v.vr == vr::LAWNMOWER_LEGS && matches!(v.kind, model_description::Kind::Integer { .. })
    });
    match legs.map(|v| &v.kind) {
        Some(model_description::Kind::Integer { min, max }) => (
            min.unwrap_or(1).max(0) as usize,
            max.unwrap_or(1000).max(0) as usize,
        ),
        _ => (1, 1000),
    }
}

/// The gains the autopilot designs for its sample time (`Gains::from_sample_time`); setting
/// one of them switches the design off for all.
pub const DESIGNED: [&str; 21] = [
    "gains.k_pd",
    "gains.k_id",
    "gains.k_pp",
    "gains.k_dp",
    "gains.k_w",
    "gains.k_ms",
    "gains.k_py",
    "gains.k_iy",
    "gains.k_ppsi",
    "gains.k_dpsi",
    "gains.k_v",
    "gains.k_mr",
    "gains.k_pphi",
    "gains.k_dphi",
    "gains.k_ma",
    "gains.smc_pitch.gamma1",
    "gains.smc_pitch.gamma2",
    "gains.smc_pitch.phi",
    "gains.smc_yaw.gamma1",
    "gains.smc_yaw.gamma2",
    "gains.smc_yaw.phi",
];

fn gain_index(v: u32) -> Option<usize> {
    let i = v.checked_sub(vr::GAINS)? as usize;
    (i < GAINS.len()).then_some(i)
}

fn lawnmower_index(v: u32) -> Option<usize> {
    let i = v.checked_sub(vr::LAWNMOWER)? as usize;
    (i < LAWNMOWER.len()).then_some(i)
}

impl ControllerSettings {
    /// The defaults with the `mission_profile` code `code` (an FMU's table start: 1 survey,
    /// 2 launch to recovery).
    pub fn with_profile_code(code: i32) -> Self {
        ControllerSettings {
            profile: profile_of(code).expect("a table start is a valid code"),
            ..ControllerSettings::default()
        }
    }

    /// A restored autopilot and path follower: built from these settings and within their
    /// own run-time limits. Gains designed for the sample time differ from the settings' by
    /// design, so they are held only to the autopilot's own checks.
    pub fn check_restored(&self, g: &GuidedAutopilot) -> Result<(), String> {
        let set = self.gains();
        if g.ap.kind != self.kind || (!set.from_sample_time && g.ap.gains != set) {
            return Err("the autopilot's gains differ from the controller settings".into());
        }
        g.ap.validate().map_err(|e| format!("autopilot: {e}"))?;
        g.follower
            .validate()
            .map_err(|e| format!("path follower: {e}"))
    }

    /// The gains the autopilot is built with (heading law included).
    pub fn gains(&self) -> Gains {
        let mut g = self.gains;
        g.heading_law = if self.los {
            HeadingLaw::Los {
                lookahead: self.lookahead,
            }
        } else {
            HeadingLaw::CrossTrackPd
        };
        g
    }

    /// The value of a controller Real parameter, or None if `vr` is not one.
    pub fn get_real(&self, v: u32) -> Option<f64> {
        if let Some(i) = gain_index(v) {
            return Some((GAINS[i].get)(&self.gains));
        }
        if let Some(i) = lawnmower_index(v) {
            return Some((LAWNMOWER[i].3)(&self.survey));
        }
        (v == vr::LOS_LOOKAHEAD).then_some(self.lookahead)
    }

    /// Sets a controller Real parameter; None if `var` is not one.
    pub fn set_real(&mut self, var: Var, value: f64) -> Option<Result<(), ModelError>> {
        let v = var.vr;
        let known =
            gain_index(v).is_some() || lawnmower_index(v).is_some() || v == vr::LOS_LOOKAHEAD;
        if !known {
            return None;
        }
        if let Err(e) = check_real(var, value) {
            return Some(Err(e));
        }
        if let Some(i) = gain_index(v) {
            (GAINS[i].set)(&mut self.gains, value);
            // A loop gain set by hand is used as given: no design for the sample time.
            if DESIGNED.contains(&GAINS[i].name) {
                self.gains.from_sample_time = false;
            }
        } else if let Some(i) = lawnmower_index(v) {
            let mut survey = self.survey;
            (LAWNMOWER[i].4)(&mut survey, value);
            if let Err(e) = survey.path() {
                return Some(Err(ModelError::error(format!("{}: {e}", var.name()))));
            }
            self.survey = survey;
        } else {
            self.lookahead = value;
        }
        Some(Ok(()))
    }

    /// The value of a controller Integer/Enumeration parameter, or None.
    pub fn get_integer(&self, v: u32) -> Option<i32> {
        match v {
            vr::CONTROLLER => Some(match self.kind {
                ControllerKind::Conventional => 1,
                ControllerKind::Smc => 2,
            }),
            vr::LAWNMOWER_LEGS => Some(self.survey.legs as i32),
            vr::HEADING_LAW => Some(if self.los { 2 } else { 1 }),
            vr::MISSION_PROFILE => Some(match self.profile {
                Profile::Survey => 1,
                Profile::LaunchToRecovery => 2,
            }),
            _ => None,
        }
    }

    /// Sets a controller Integer/Enumeration parameter; None if `var` is not one.
    pub fn set_integer(&mut self, var: Var, value: i32) -> Option<Result<(), ModelError>> {
        let bad = |what: &str| {
            Some(Err(ModelError::error(format!(
                "{} = {value}: not an item of {what}",
                var.name()
            ))))
        };
        match var.vr {
            vr::CONTROLLER => {
                self.kind = match value {
                    1 => ControllerKind::Conventional,
                    2 => ControllerKind::Smc,
                    _ => return bad("Controller (1 conventional, 2 smc)"),
                }
            }
            vr::HEADING_LAW => {
                self.los = match value {
                    1 => false,
                    2 => true,
                    _ => return bad("HeadingLaw (1 cross_track_pd, 2 los)"),
                }
            }
            vr::MISSION_PROFILE => match profile_of(value) {
                Some(p) => self.profile = p,
                None => return bad("mission profile (1 survey, 2 launch_to_recovery)"),
            },
            vr::LAWNMOWER_LEGS => {
                if let Err(e) = check_integer(var, value) {
                    return Some(Err(e));
                }
                self.survey.legs = value as usize;
            }
            _ => return None,
        }
        Some(Ok(()))
    }

    /// Checks restored (deserialised) settings: every gain finite and within its bounds, a
    /// lawnmower that makes a path.
    pub fn validate(&self) -> Result<(), String> {
        self.gains.validate()?;
        for g in &GAINS {
            let x = (g.get)(&self.gains);
            if !x.is_finite() || g.min.is_some_and(|m| x < m) {
                return Err(format!("{} = {x} is out of range", g.name));
            }
        }
        if !(self.lookahead.is_finite() && self.lookahead > 0.0) {
            return Err(format!("gains.los_lookahead = {}", self.lookahead));
        }
        if !(self.survey.speed.is_finite()
            && self.survey.speed > 0.0
            && self.survey.depth.is_finite())
        {
            return Err("lawnmower speed or depth out of range".into());
        }
        // The bounds setInteger applies, before the path (sized by legs) is built: restored
        // bytes must not size an allocation.
        let (lo, hi) = legs_bounds();
        if !(lo..=hi).contains(&self.survey.legs) {
            return Err(format!(
                "lawnmower.legs = {} is outside [{lo}, {hi}]",
                self.survey.legs
            ));
        }
        self.survey.path().map(|_| ()).map_err(|e| e.to_string())
    }
}
