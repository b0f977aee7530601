//! Ocean current (paper eqs. `eoceancurrent`, `eocv`; MODEL.md 7).
//!
//! The current is fixed in the Earth frame: V_c^n = U_c [cos(alpha_c) cos(beta_c), sin(beta_c),
//! sin(alpha_c) cos(beta_c)] (Fossen 2011 sec. 8.3). The paper calls the angles "relative to
//! the AUV", which would make the current turn with the vehicle; MODEL.md 7 fixes them in NED.
//! Its speed is a first-order Gauss-Markov process U_c' + zeta U_c = mu, advanced with the
//! exact discretisation; the noise comes from a seeded ChaCha stream, so a seed gives the same
//! sequence on every machine.
#![allow(non_snake_case)]

use std::cell::{Cell, OnceCell};

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::params::{ParamInfo, Range};

/// The current model's Real parameters (the seed aside), in the order the FMUs number them:
/// name, unit, what a user reads, allowed values. [`CurrentParams::validate`] and the FMUs'
/// variables come from this one sheet.
pub const FIELDS: [ParamInfo; 6] = [
    ParamInfo {
        name: "current.U_c0",
        unit: "m/s",
        doc: "Initial current speed U_c(0)",
        range: Range::ANY,
        source: "model note 7",
    },
    ParamInfo {
        name: "current.alpha_c",
        unit: "rad",
        doc: "Vertical direction of the current (positive: flowing down)",
        range: Range::ANY,
        source: "model note 7",
    },
    ParamInfo {
        name: "current.beta_c",
        unit: "rad",
        doc: "Horizontal direction of the current, from north towards east",
        range: Range::ANY,
        source: "model note 7",
    },
    ParamInfo {
        name: "current.zeta",
        unit: "1/s",
        doc: "Gauss-Markov rate zeta in U_c' + zeta U_c = mu (0: random walk)",
        // >= 0: a stable process.
        range: Range::ANY.min(0.0),
        source: "model note 7",
    },
    ParamInfo {
        name: "current.mu_mean",
        unit: "m/s^2",
        doc: "Mean forcing mu; the steady speed is mu_mean / zeta",
        range: Range::ANY,
        source: "model note 7",
    },
    ParamInfo {
        name: "current.sigma",
        // White noise of intensity sigma added to mu (m/s^2): sigma sqrt(h) is a speed
        // (MODEL.md 7's discretisation), so sigma is in m/s^(3/2).
        unit: "m/s^(3/2)",
        doc: "White-noise intensity of mu (Co-Simulation only; 0: deterministic)",
        range: Range::ANY.min(0.0),
        source: "model note 7",
    },
];

/// Parameters of the current model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentParams {
    /// Initial current speed U_c(0), m/s.
    pub U_c0: f64,
    /// Vertical direction alpha_c, rad (positive: current flowing downward).
    pub alpha_c: f64,
    /// Horizontal direction beta_c, rad, from north towards east.
    pub beta_c: f64,
    /// Time constant inverse zeta, 1/s (zeta >= 0; zeta = 0 is a random walk).
    pub zeta: f64,
    /// Mean forcing mu_mean, m/s^2: the steady speed is mu_mean / zeta.
    pub mu_mean: f64,
    /// Intensity of the white-noise forcing, m/s^(3/2) (0: deterministic).
    pub sigma: f64,
    /// Seed of the noise stream.
    pub seed: u64,
}

impl Default for CurrentParams {
    /// No current: the default plant is the paper's still-water vehicle.
    fn default() -> Self {
        CurrentParams {
            U_c0: 0.0,
            alpha_c: 0.0,
            beta_c: 0.0,
            zeta: 0.0,
            mu_mean: 0.0,
            sigma: 0.0,
            seed: 0,
        }
    }
}

impl CurrentParams {
    /// The paper's ocean-current scenario (MODEL.md 7): 0.5 m/s decaying to 0.25 m/s,
    /// alpha_c = 0.035 rad, beta_c = 1.221 rad.
    pub fn paper_scenario() -> Self {
        CurrentParams {
            U_c0: 0.5,
            alpha_c: 0.035,
            beta_c: 1.221,
            zeta: 1.0,
            mu_mean: 0.25,
            sigma: 0.0,
            seed: 0,
        }
    }

    pub fn validate(&self) -> Result<(), ModelError> {
        for f in &FIELDS {
            let value = self.get(f.name).expect("FIELDS names are fields");
            if !value.is_finite() {
                return Err(ModelError::invalid(
                    f.name,
                    format!("must be finite, got {value}"),
                ));
            }
            if let Some(why) = f.range.violation(value, f.unit) {
                return Err(ModelError::invalid(f.name, why));
            }
        }
        Ok(())
    }

    /// The parameter of [`FIELDS`] called `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match name {
            "current.U_c0" => self.U_c0,
            "current.alpha_c" => self.alpha_c,
            "current.beta_c" => self.beta_c,
            "current.zeta" => self.zeta,
            "current.mu_mean" => self.mu_mean,
            "current.sigma" => self.sigma,
            _ => return None,
        })
    }

    /// The parameter of [`FIELDS`] called `name`, for writing.
    pub fn get_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "current.U_c0" => &mut self.U_c0,
            "current.alpha_c" => &mut self.alpha_c,
            "current.beta_c" => &mut self.beta_c,
            "current.zeta" => &mut self.zeta,
            "current.mu_mean" => &mut self.mu_mean,
            "current.sigma" => &mut self.sigma,
            _ => return None,
        })
    }

    /// Unit direction of the current in NED.
    pub fn direction(&self) -> Vector3<f64> {
        let (sa, ca) = self.alpha_c.sin_cos();
        let (sb, cb) = self.beta_c.sin_cos();
        Vector3::new(ca * cb, sb, sa * cb)
    }

    /// U_c(t) of the deterministic process (sigma = 0), the exact solution of U' = mu - zeta U.
    pub fn mean_speed_at(&self, t: f64) -> f64 {
        if self.zeta == 0.0 {
            self.U_c0 + self.mu_mean * t
        } else {
            let steady = self.mu_mean / self.zeta;
            steady + (self.U_c0 - steady) * (-self.zeta * t).exp()
        }
    }
}

/// The current's state: its speed and the noise stream. Cloneable, so an FMU state snapshot
/// carries the stream position with it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OceanCurrent {
    params: CurrentParams,
    /// Current speed U_c, m/s.
    speed: f64,
    rng: ChaCha20Rng,
    /// [`CurrentParams::direction`], worked out on first use: the simulator asks for the
    /// current at every step and every output read, and the two sin_cos cost more than the
    /// rest of a deep-water step's bookkeeping.
    #[serde(skip)]
    direction: DirectionMemo,
    /// [`OceanCurrent::advance`]'s coefficients for the last step length: a simulator
    /// advances by its fixed h at every grid step, and the three exponentials of a decaying
    /// current cost more than the rest of the step's bookkeeping.
    #[serde(skip)]
    step: StepMemo,
}

/// The discretisation of one step length h, s: (h, decay, forced, spread) of
/// [`OceanCurrent::advance`]. A cache as [`DirectionMemo`].
#[derive(Debug, Clone, Default)]
struct StepMemo(Cell<Option<[f64; 4]>>);

impl PartialEq for StepMemo {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// A cache of the (fixed) direction, not part of the current's value: equal and serialised
/// the same whether or not it has been worked out.
#[derive(Debug, Clone, Default)]
struct DirectionMemo(OnceCell<Vector3<f64>>);

impl PartialEq for DirectionMemo {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl OceanCurrent {
    pub fn new(params: CurrentParams) -> Result<Self, ModelError> {
        params.validate()?;
        Ok(OceanCurrent {
            speed: params.U_c0,
            rng: ChaCha20Rng::seed_from_u64(params.seed),
            params,
            direction: DirectionMemo::default(),
            step: StepMemo::default(),
        })
    }

    pub fn params(&self) -> &CurrentParams {
        &self.params
    }

    /// Current speed U_c, m/s.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Overrides the speed, m/s (Model Exchange evaluates the mean process at its own time).
    pub fn set_speed(&mut self, speed: f64) {
        self.speed = speed;
    }

    /// The model's current in NED, m/s.
    pub fn velocity_ned(&self) -> Vector3<f64> {
        *self.direction.0.get_or_init(|| self.params.direction()) * self.speed
    }

    /// Advances U_c over `h` seconds with the exact discretisation of MODEL.md 7:
    /// U <- e^{-zeta h} U + (1 - e^{-zeta h}) mu/zeta + sigma sqrt((1 - e^{-2 zeta h})/(2 zeta)) N(0,1).
    pub fn advance(&mut self, h: f64) {
        let (decay, forced, spread) = match self.step.0.get() {
            Some([memo_h, decay, forced, spread]) if memo_h == h => (decay, forced, spread),
            _ => {
                let (decay, forced, spread) = self.params.discretisation(h);
                self.step.0.set(Some([h, decay, forced, spread]));
                (decay, forced, spread)
            }
        };
        let sigma = self.params.sigma;
        let noise = if sigma > 0.0 {
            sigma * spread * self.standard_normal()
        } else {
            0.0
        };
        self.speed = decay * self.speed + forced + noise;
    }

    /// The next N(0,1) draw of the stream. Out of line: the sampler's registers otherwise
    /// cost the deterministic current's step a dozen instructions of saves and restores.
    #[inline(never)]
    fn standard_normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }
}

impl CurrentParams {
    /// (decay, forced, spread) of [`OceanCurrent::advance`] over `h` s: e^{-zeta h},
    /// (1 - e^{-zeta h}) mu/zeta and sqrt((1 - e^{-2 zeta h})/(2 zeta)).
    fn discretisation(&self, h: f64) -> (f64, f64, f64) {
        let CurrentParams { zeta, mu_mean, .. } = *self;
        if zeta == 0.0 {
            (1.0, mu_mean * h, h.sqrt())
        } else {
            let decay = (-zeta * h).exp();
            // 1 - e^{-x} and 1 - e^{-2x} with exp_m1 keep their digits for small zeta h.
            let one_minus = -(-zeta * h).exp_m1();
            let one_minus_2 = -(-2.0 * zeta * h).exp_m1();
            (
                decay,
                one_minus * mu_mean / zeta,
                (one_minus_2 / (2.0 * zeta)).sqrt(),
            )
        }
    }
}
