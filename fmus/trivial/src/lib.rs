//! `Trivial`: the cheapest possible FMU built on the [`fmi2`] layer, the benchmark floor
//! ("what the master costs with a model that does nothing").
//!
//! One Real input `u`, one continuous state `x` with `der(x) = k (u - x)`, output `y = x`,
//! a tunable parameter `k` (default 1, so by default `x' = u - x`). Co-Simulation steps use
//! the exact solution for an input held constant over the step,
//! `x(t + h) = u + (x(t) - u) e^(-k h)`.
//!
//! | name | vr | causality | variability | start |
//! |---|---|---|---|---|
//! | `u` | 0 | input | continuous | 0 |
//! | `x` | 1 | local (state) | continuous | 0 (initial exact) |
//! | `y` | 2 | output | continuous | calculated |
//! | `der(x)` | 3 | local | continuous | calculated |
//! | `k` | 4 | parameter | tunable | 1 (min 0) |

use fmi2::bytes::{Reader, Writer};
use fmi2::{InstanceInfo, Logger, Model, ModelError, ModelResult, Status, Var};
use model_description::ModelTable;
use table::{trivial_declared, trivial_table};
pub use table::{VR_DER_X, VR_K, VR_U, VR_X, VR_Y};

pub mod table;

/// The input that makes `doStep` panic in a build with the `panic-probe` feature (a test
/// build; the shipped FMU has no such input).
pub const PANIC_PROBE_U: f64 = -12345.0;

/// The table accessor (the table itself is [`table`]).
pub fn model_table() -> &'static ModelTable {
    trivial_table()
}

/// The model state: three numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct TrivialModel {
    pub u: f64,
    pub x: f64,
    pub k: f64,
}

impl TrivialModel {
    #[inline]
    fn der(&self) -> f64 {
        self.k * (self.u - self.x)
    }
}

impl Model for TrivialModel {
    fn table() -> &'static ModelTable {
        model_table()
    }

    fn new(_info: &InstanceInfo) -> Result<Self, ModelError> {
        Ok(TrivialModel {
            u: 0.0,
            x: 0.0,
            k: 1.0,
        })
    }

    #[inline]
    fn get_real(&mut self, var: Var) -> Result<f64, ModelError> {
        trivial_declared().get_real(self, var, ModelError::no_real_value)
    }

    #[inline]
    fn set_real(&mut self, var: Var, value: f64) -> Result<(), ModelError> {
        trivial_declared().set_real(self, var, value, ModelError::not_settable)
    }

    #[inline]
    fn do_step(&mut self, _t: f64, h: f64, _log: &Logger) -> ModelResult {
        #[cfg(feature = "panic-probe")]
        if self.u == PANIC_PROBE_U {
            panic!("panic probe: doStep with u = {PANIC_PROBE_U} (panic-probe test build)");
        }
        self.x = self.u + (self.x - self.u) * (-self.k * h).exp();
        Ok(Status::Ok)
    }

    fn n_states(&self) -> usize {
        1
    }

    fn get_states(&self, x: &mut [f64]) {
        x[0] = self.x;
    }

    fn set_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        if !x[0].is_finite() {
            return Err(ModelError::error(format!(
                "state x = {} is not finite",
                x[0]
            )));
        }
        self.x = x[0];
        Ok(())
    }

    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), ModelError> {
        dx[0] = self.der();
        Ok(())
    }

    /// d der(x)/du = k, d der(x)/dx = -k, dy/dx = 1; everything else 0.
    fn directional_derivative(
        &mut self,
        unknown: &[Var],
        known: &[Var],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), ModelError> {
        for (u, out) in unknown.iter().zip(dv_unknown.iter_mut()) {
            *out = known
                .iter()
                .zip(dv_known)
                .map(|(k, dv)| {
                    let j = match (u.vr, k.vr) {
                        (VR_DER_X, VR_U) => self.k,
                        (VR_DER_X, VR_X) => -self.k,
                        (VR_Y | VR_X, VR_X) => 1.0,
                        (VR_U, VR_U) | (VR_K, VR_K) => 1.0,
                        _ => 0.0,
                    };
                    j * dv
                })
                .sum();
        }
        Ok(())
    }

    fn serialize(&self) -> Vec<u8> {
        let mut w = Writer::new();
        w.f64(self.u).f64(self.x).f64(self.k);
        w.finish()
    }

    fn deserialize(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let mut r = Reader::new(bytes);
        let m = TrivialModel {
            u: r.f64()?,
            x: r.f64()?,
            k: r.f64()?,
        };
        r.finish()?;
        if !(m.u.is_finite() && m.x.is_finite() && m.k.is_finite() && m.k >= 0.0) {
            return Err(ModelError::error(format!(
                "serialized state holds invalid values (u {}, x {}, k {})",
                m.u, m.x, m.k
            )));
        }
        *self = m;
        Ok(())
    }
}

// The C symbols only in the packaged library and the FMI layer's tests (feature `export`), so
// that the packager can link this crate as a plain rlib.
#[cfg(any(feature = "export", feature = "rust-api"))]
fmi2::export_fmi2!(TrivialModel);
