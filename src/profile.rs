//! Named parameter profiles: the paper's vehicle and the physically consistent `remus100`
//! (MODEL.md 12, issue 11).
//!
//! `paper` is [`VehicleParams::default`]: the paper's table and choices (section 6's summed
//! fin pairs, no fin roll damping, X_qq = +1.93 as printed, the fitted a1 n|n| propeller).
//! `remus100` keeps the same hull and coefficients and replaces those four choices by the
//! physically consistent ones; its single source is `profiles/remus100.toml` (shipped with the
//! CLI, written into AUVSystem.ssp as an SSV parameter set, documented as FMU start values).

use crate::error::ModelError;
use crate::hull::{myring, FIN_SPAN_M, FIN_X_M};
use crate::params::VehicleParams;

/// The `remus100` profile's parameter file (TOML; fields not named keep the paper's value).
pub const REMUS100_TOML: &str = include_str!("../profiles/remus100.toml");

/// The names [`named`] knows.
pub const NAMES: [&str; 2] = ["paper", "remus100"];

/// The parameter set of a named profile.
pub fn named(name: &str) -> Result<VehicleParams, ModelError> {
    match name {
        "paper" => Ok(VehicleParams::default()),
        "remus100" => VehicleParams::from_toml(REMUS100_TOML),
        other => Err(ModelError::invalid(
            "profile",
            format!("unknown profile '{other}' (known: {})", NAMES.join(", ")),
        )),
    }
}

/// Roll damping coefficient K_up (kg m/rad; roll moment K_up u_r p) of four rectangular fins
/// by strip theory. A roll rate p (rad/s) gives a fin strip at radius r the local angle of
/// attack p r / u_r; with the fin's lift slope `lift_slope` = 1/2 rho C_L_alpha S_fin
/// (kg/(m rad)) spread evenly over the span, the strip's lift (lift_slope / b) u_r p r dr acts
/// at arm r against the roll, so one fin gives -lift_slope u_r p ((r0 + b)^3 - r0^3) / (3 b),
/// with root radius `root_m` = r0 and span `span_m` = b. Hull interference and the fins' own
/// added mass are left out (documented).
pub fn fin_roll_damping(lift_slope: f64, root_m: f64, span_m: f64) -> f64 {
    let tip = root_m + span_m;
    -4.0 * lift_slope * (tip.powi(3) - root_m.powi(3)) / (3.0 * span_m)
}

/// The fins' root radius, m: the Myring hull's radius at x_fin (MODEL.md 12).
pub fn fin_root_radius() -> f64 {
    myring::radius(myring::CB_FROM_NOSE - FIN_X_M)
}

/// K_up of the paper's fins, kg m/rad: each fin's lift slope is half the pair's Y_uudr
/// (Prestero: Y_uudr = rho C_L_alpha S_fin for the pair), root at the hull radius at x_fin,
/// span 0.1 m (MODEL.md 12). About -0.194 kg m/rad.
pub fn remus100_fin_roll_damping(params: &VehicleParams) -> f64 {
    fin_roll_damping(params.Y_uudr / 2.0, fin_root_radius(), FIN_SPAN_M)
}
