//! The paper's numbers this report compares with, copied here with their source (the paper is
//! Makam, Mane, Sundaram and Sujit, "A Comprehensive Study on Modelling and Control of
//! Autonomous Underwater Vehicle"; MODEL.md is the project's modelling notes). Never read at run
//! time from anywhere else.

/// Paper table `ttrim` as printed: delta_s and delta_r are -1.4 and -0.05 deg there; the text
/// after the table uses -1.2648 and -0.0561 deg (the rows of `auv_fmu::cli::PAPER_TRIM_4KN`).
pub const TTRIM_TABLE_DELTA_S_DEG: f64 = -1.4;
pub const TTRIM_TABLE_DELTA_R_DEG: f64 = -0.05;

/// Paper table `coeff_var_lm` (MODEL.md 11): y RMSE (m) at -25 %, 0 %, +25 % of each
/// coefficient, (conventional, SMC).
pub const COEFF_VAR_LM: [(&str, [f64; 3], [f64; 3]); 3] = [
    ("X_uu", [0.506, 0.504, 0.504], [1.600, 1.614, 1.623]),
    ("M_uw", [0.502, 0.504, 0.507], [1.613, 1.614, 1.611]),
    ("Z_uw", [0.503, 0.504, 0.507], [1.600, 1.614, 1.611]),
];

/// Paper table `Buoyancy_var_lm` (MODEL.md 11): (B - W)/g in g, y RMSE (m) conventional, SMC.
pub const BUOYANCY_VAR_LM: [(f64, f64, f64); 4] = [
    (100.0, 0.513, 1.613),
    (340.0, 0.505, 1.614),
    (650.0, 0.495, 1.612),
    (1000.0, 0.483, 1.613),
];

/// The combined case (paper text after figure `fig_smcpid`; MODEL.md 11): y RMSE (m),
/// conventional and SMC.
pub const COMBINED: (f64, f64) = (3.694, 1.632);

/// Paper text of figure `fig_xcg_var`: roll approaches zero "from its initial value of
/// -2.59 deg" with "a minor undershoot".
pub const ROLL_START_DEG: f64 = -2.59;

/// Paper text of figure `fig_oc` and eq. `eocv`: U_c from 0.5 m/s to a steady 0.25 m/s.
pub const CURRENT_START_MPS: f64 = 0.5;
pub const CURRENT_STEADY_MPS: f64 = 0.25;

/// Paper text of figure `fdpres` (linear depth loop): "the maximum required stern angle
/// remains around 5 degrees" (a small depth change of that section, not the 60 m step).
pub const LINEAR_DEPTH_MAX_STERN_DEG: f64 = 5.0;
