//! The vehicle's parameter sheet: every number of the model, under the paper's names.
//!
//! Sources: the paper (Makam, Mane, Sundaram, Sujit, "A Comprehensive Study on Modelling and
//! Control of Autonomous Underwater Vehicle"), tables `tmodpara` (mass properties) and `tfc`
//! (hydrodynamic coefficients), which are Prestero (2001)'s REMUS values, and the project's
//! modelling decisions (MODEL.md sections 2-7) where the paper is silent. Coefficient names
//! follow the paper: `X_uu` is X_{u|u|}, `Y_uudr` is Y_{uu delta_r}, `X_udot` is X_{u dot}.
//!
//! A parameter set is plain data (serde): `auv-fmu params --dump > remus.toml` writes the
//! defaults, `--params remus.toml` reads a set back, so another vehicle is one file away.
#![allow(non_snake_case)]

use serde::{Deserialize, Serialize};

use crate::error::ModelError;

/// One knot in m/s (exact by definition: 1852 m per hour).
pub const KNOT_MPS: f64 = 1852.0 / 3600.0;

/// What the table of parameters says of one field: its name, unit, documentation and the
/// values physics allows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamInfo {
    pub name: &'static str,
    /// Unit as text: units joined by '.', powers by '^', every '/' divides (kg/m/rad = kg/(m rad)).
    pub unit: &'static str,
    /// The doc comment: meaning and source.
    pub doc: &'static str,
    /// The values a parameter set may hold (checked by [`VehicleParams::validate`], declared as
    /// min/max by the FMUs).
    pub range: Range,
    /// Where the value comes from, as a reference a user can follow (the printed paper's
    /// numbers, Prestero 2001, the model notes of the FMUs' documentation).
    pub source: &'static str,
}

/// The source of most of the sheet: the hydrodynamic coefficients.
pub const DEFAULT_SOURCE: &str = "paper Table 7 (Prestero 2001)";

impl ParamInfo {
    /// A parameter with any finite value and [`DEFAULT_SOURCE`].
    pub const fn new(name: &'static str, unit: &'static str, doc: &'static str) -> ParamInfo {
        ParamInfo {
            name,
            unit,
            doc,
            range: Range::ANY,
            source: DEFAULT_SOURCE,
        }
    }

    pub const fn above(self, x: f64) -> ParamInfo {
        ParamInfo {
            range: self.range.above(x),
            ..self
        }
    }

    pub const fn min(self, x: f64) -> ParamInfo {
        ParamInfo {
            range: self.range.min(x),
            ..self
        }
    }

    pub const fn max(self, x: f64) -> ParamInfo {
        ParamInfo {
            range: self.range.max(x),
            ..self
        }
    }

    pub const fn source(self, source: &'static str) -> ParamInfo {
        ParamInfo { source, ..self }
    }
}

/// The values a parameter may take, besides being finite: every bound optional.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Exclusive lower bound (a value must be > it).
    pub above: Option<f64>,
    /// Inclusive lower bound.
    pub min: Option<f64>,
    /// Inclusive upper bound.
    pub max: Option<f64>,
}

impl Range {
    /// Any finite value.
    pub const ANY: Range = Range {
        above: None,
        min: None,
        max: None,
    };

    pub const fn above(self, x: f64) -> Range {
        Range {
            above: Some(x),
            ..self
        }
    }

    pub const fn min(self, x: f64) -> Range {
        Range {
            min: Some(x),
            ..self
        }
    }

    pub const fn max(self, x: f64) -> Range {
        Range {
            max: Some(x),
            ..self
        }
    }

    /// Why `value` (of unit `unit`) is outside the range, or `None` if it is inside.
    pub fn violation(&self, value: f64, unit: &str) -> Option<String> {
        let unit = if unit.is_empty() || unit == "1" {
            String::new()
        } else {
            format!(" {unit}")
        };
        if let Some(a) = self.above.filter(|&a| value <= a) {
            return Some(format!("must be > {a}{unit}, got {value}"));
        }
        if let Some(m) = self.min.filter(|&m| value < m) {
            return Some(format!("must be >= {m}{unit}, got {value}"));
        }
        if let Some(m) = self.max.filter(|&m| value > m) {
            return Some(format!("must be <= {m}{unit}, got {value}"));
        }
        None
    }
}

/// Declares the parameter struct, its defaults and its field table from one list, so that
/// names, units, defaults, documentation, allowed values and sources cannot drift apart. An
/// entry is `name: "unit" = default;`, optionally with bounds and a source:
/// `name: "unit" = default, above(0.0), source("paper Table 2");` (also `min(x)`, `max(x)`;
/// without `source`, [`DEFAULT_SOURCE`]).
macro_rules! parameter_sheet {
    ($( $(#[doc = $doc:literal])* $name:ident : $unit:literal = $default:expr
        $(, $bound:ident ( $bval:expr ))* ; )*) => {
        /// Rigid-body, hydrostatic, hydrodynamic and actuator parameters of the vehicle.
        ///
        /// Body frame SNAME (x forward, y starboard, z down) with its origin at the centre of
        /// buoyancy, 0.611 m aft of the nose (paper section "Research Vehicle Profile").
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct VehicleParams {
            $( $(#[doc = $doc])* pub $name: f64, )*
        }

        impl Default for VehicleParams {
            fn default() -> Self {
                VehicleParams { $( $name: $default, )* }
            }
        }

        /// Every parameter, in declaration order.
        pub const FIELDS: &[ParamInfo] = &[
            $( ParamInfo::new(stringify!($name), $unit, concat!($($doc),*)) $( .$bound($bval) )*, )*
        ];

        impl VehicleParams {
            /// The value of the field called `name`.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $( stringify!($name) => Some(self.$name), )*
                    _ => None,
                }
            }

            /// The field called `name`, for writing.
            pub fn get_mut(&mut self, name: &str) -> Option<&mut f64> {
                match name {
                    $( stringify!($name) => Some(&mut self.$name), )*
                    _ => None,
                }
            }
        }
    };
}

parameter_sheet! {

    // --- Mass properties (paper table tmodpara; MODEL.md 2) ---
    /// Vehicle mass, kg (paper table tmodpara).
    m: "kg" = 30.5, above(0.0), source("paper Table 2");
    /// Sea-water density, kg/m^3 (paper table tmodpara). Documented only: B is given directly.
    rho: "kg/m^3" = 1030.0, above(0.0), source("paper Table 2");
    /// Gravitational acceleration, m/s^2 (MODEL.md 2).
    g: "m/s^2" = 9.81, above(0.0), source("model note 2");
    /// Buoyancy force, N. MODEL.md 2: W + 0.75 lbf (340 g light); the paper's table says 306 N.
    B: "N" = 30.5 * 9.81 + 3.336166, min(0.0), source("model note 2 (paper Table 2 prints 306 N)");
    /// Roll moment of inertia about the CB, kg m^2 (paper table tmodpara).
    Ixx: "kg.m^2" = 0.177, above(0.0), source("paper Table 2");
    /// Pitch moment of inertia, kg m^2. Not in the paper; Prestero's value (MODEL.md 2).
    Iyy: "kg.m^2" = 3.45, above(0.0), source("Prestero 2001 (model note 2)");
    /// Yaw moment of inertia, kg m^2 (paper table tmodpara).
    Izz: "kg.m^2" = 3.45, above(0.0), source("paper Table 2");
    /// Centre of gravity relative to the CB, m (paper table tmodpara, rows labelled "CB").
    x_g: "m" = 0.0, source("paper Table 2");
    /// Centre of gravity, y, m.
    y_g: "m" = 0.0, source("paper Table 2");
    /// Centre of gravity, z (down), m.
    z_g: "m" = 0.0192, source("paper Table 2");
    /// Centre of buoyancy, m: zero, as it is the origin (MODEL.md 2).
    x_b: "m" = 0.0, source("model note 2");
    /// Centre of buoyancy, y, m.
    y_b: "m" = 0.0, source("model note 2");
    /// Centre of buoyancy, z, m.
    z_b: "m" = 0.0, source("model note 2");

    // --- Surge coefficients (paper table tfc) ---
    /// Axial drag X_{u|u|}, kg/m.
    X_uu: "kg/m" = -1.62;
    /// Added mass X_{u dot}, kg.
    X_udot: "kg" = -0.93;
    /// Added-mass cross term X_{wq}, kg/rad.
    X_wq: "kg/rad" = -35.5;
    /// X_{qq} (even in q, MODEL.md 3), kg m/rad. Printed +1.93 in the paper; Prestero has -1.93.
    X_qq: "kg.m/rad" = 1.93, source("paper Table 7; model note 3");
    /// Added-mass cross term X_{vr}, kg/rad.
    X_vr: "kg/rad" = 35.5;
    /// X_{rr} (even in r, MODEL.md 3), kg m/rad.
    X_rr: "kg.m/rad" = -1.93, source("paper Table 7; model note 3");

    // --- Sway coefficients (paper table tfc) ---
    /// Cross-flow drag Y_{v|v|}, kg/m.
    Y_vv: "kg/m" = -131.0;
    /// Cross-flow drag Y_{r|r|}, kg m/rad^2.
    Y_rr: "kg.m/rad^2" = 0.632;
    /// Body lift and Munk force Y_{uv}, kg/m.
    Y_uv: "kg/m" = -28.6;
    /// Added mass Y_{v dot}, kg.
    Y_vdot: "kg" = -35.5;
    /// Added mass Y_{r dot}, kg m/rad.
    Y_rdot: "kg.m/rad" = 1.93;
    /// Added mass cross term and fin lift Y_{ur}, kg/rad.
    Y_ur: "kg/rad" = 5.22;
    /// Added-mass cross term Y_{wp}, kg/rad.
    Y_wp: "kg/rad" = 35.5;
    /// Added-mass cross term Y_{pq}, kg m/rad.
    Y_pq: "kg.m/rad" = 1.93;
    /// Rudder lift Y_{uu delta_r}, kg/(m rad), per fin.
    Y_uudr: "kg/m/rad" = 9.64;

    // --- Heave coefficients (paper table tfc) ---
    /// Cross-flow drag Z_{w|w|}, kg/m.
    Z_ww: "kg/m" = -131.0;
    /// Cross-flow drag Z_{q|q|}, kg m/rad^2.
    Z_qq: "kg.m/rad^2" = -0.632;
    /// Body lift and Munk force Z_{uw}, kg/m.
    Z_uw: "kg/m" = -28.6;
    /// Added mass Z_{w dot}, kg.
    Z_wdot: "kg" = -35.5;
    /// Added mass Z_{q dot}, kg m/rad.
    Z_qdot: "kg.m/rad" = -1.93;
    /// Added mass cross term and fin lift Z_{uq}, kg/rad.
    Z_uq: "kg/rad" = -5.22;
    /// Added-mass cross term Z_{vp}, kg/rad.
    Z_vp: "kg/rad" = -35.5;
    /// Added-mass cross term Z_{rp}, kg/rad.
    Z_rp: "kg/rad" = 1.93;
    /// Stern-plane lift Z_{uu delta_s}, kg/(m rad), per fin.
    Z_uuds: "kg/m/rad" = -9.64;

    // --- Roll coefficients (paper table tfc; MODEL.md 6) ---
    /// Rolling resistance K_{p|p|}, kg m^2/rad^2.
    K_pp: "kg.m^2/rad^2" = -0.001;
    /// Added mass K_{p dot}, kg m^2/rad.
    K_pdot: "kg.m^2/rad" = -0.014;
    /// Roll moment of differential fin deflection K_{uu delta_roll}, kg/rad (MODEL.md 6:
    /// per-fin lift slope 9.64 kg/(m rad) times a roll arm of 0.135 m).
    K_uudroll: "kg/rad" = 1.30, source("model note 6");

    // --- Pitch coefficients (paper table tfc) ---
    /// Cross-flow drag M_{w|w|}, kg.
    M_ww: "kg" = 3.18;
    /// Cross-flow drag M_{q|q|}, kg m^2/rad^2.
    M_qq: "kg.m^2/rad^2" = -9.4;
    /// Added mass M_{w dot}, kg m.
    M_wdot: "kg.m" = -1.93;
    /// Body and fin lift and Munk moment M_{uw}, kg.
    M_uw: "kg" = 24.0;
    /// Added mass M_{q dot}, kg m^2/rad.
    M_qdot: "kg.m^2/rad" = -4.88;
    /// Added mass cross term and fin lift M_{uq}, kg m/rad.
    M_uq: "kg.m/rad" = -2.0;
    /// Added-mass cross term M_{vp}, kg m/rad.
    M_vp: "kg.m/rad" = -1.93;
    /// Added-mass cross term M_{rp}, kg m^2/rad^2.
    M_rp: "kg.m^2/rad^2" = 4.86;
    /// Stern-plane moment M_{uu delta_s}, kg/rad, per fin.
    M_uuds: "kg/rad" = -6.15;

    // --- Yaw coefficients (paper table tfc) ---
    /// Cross-flow drag N_{v|v|}, kg.
    N_vv: "kg" = -3.18;
    /// Cross-flow drag N_{r|r|}, kg m^2/rad^2.
    N_rr: "kg.m^2/rad^2" = -9.4;
    /// Body and fin lift and Munk moment N_{uv}, kg.
    N_uv: "kg" = -24.0;
    /// Added mass N_{v dot}, kg m.
    N_vdot: "kg.m" = 1.93;
    /// Added mass N_{r dot}, kg m^2/rad.
    N_rdot: "kg.m^2/rad" = -4.88;
    /// Added mass cross term and fin lift N_{ur}, kg m/rad.
    N_ur: "kg.m/rad" = -2.0;
    /// Added-mass cross term N_{wp}, kg m/rad.
    N_wp: "kg.m/rad" = -1.93;
    /// Added-mass cross term N_{pq}, kg m^2/rad^2.
    N_pq: "kg.m^2/rad^2" = -4.86;
    /// Rudder moment N_{uu delta_r}, kg/rad, per fin.
    N_uudr: "kg/rad" = -6.15;

    // --- Propeller (paper eqs. exprop, ekprop; coefficients MODEL.md 6), n in rev/s ---
    /// Thrust a1 n|n|, N/(rev/s)^2 (MODEL.md 6: fitted to n = 1413 rpm at 4 kn).
    a1: "N.s^2/rev^2" = 0.012438, source("paper eq. (30); model note 6");
    /// Thrust a2 n, N/(rev/s).
    a2: "N.s/rev" = 0.0, source("paper eq. (30); model note 6");
    /// Thrust a3, N.
    a3: "N" = 0.0, source("paper eq. (30); model note 6");
    /// Torque b1 n|n|, N m/(rev/s)^2 (MODEL.md 6: fitted to phi = -2.5941 deg at 4 kn).
    b1: "N.m.s^2/rev^2" = -4.6878e-4, source("paper eq. (31); model note 6");
    /// Torque b2 n, N m/(rev/s).
    b2: "N.m.s/rev" = 0.0, source("paper eq. (31); model note 6");
    /// Torque b3, N m.
    b3: "N.m" = 0.0, source("paper eq. (31); model note 6");

    // --- Actuator limits (MODEL.md 6) ---
    /// Maximum deflection of every fin, rad (15 deg).
    fin_limit: "rad" = 15f64.to_radians(), above(0.0), max(std::f64::consts::FRAC_PI_2), source("model note 6");
    /// Maximum propeller speed magnitude, rpm.
    rpm_limit: "rpm" = 2000.0, above(0.0), source("model note 6");

    // --- Free surface (MODEL.md 12) ---
    /// Free surface at z = 0: 1 on (buoyancy from the submerged hull, fins and propeller
    /// lose effect out of the water), 0 off (the water has no top). No effect while the hull
    /// is more than 0.73 m deep (the deep-water model bit for bit).
    free_surface: "1" = 1.0, min(0.0), max(1.0), source("model note 12");
    /// Depth of a flat seabed, m (MODEL.md 12); 0: no seabed. The hull rests on it through a
    /// stiff spring-damper at its lowest points (a few mm of give, never through).
    water_depth: "m" = 0.0, min(0.0), source("model note 12");
    /// Depth rating, m (REMUS 100: 100 m). Deeper is a warning through the FMI logger, once.
    depth_rating: "m" = 100.0, min(0.0), source("model note 12");

    // --- Physically consistent alternatives (MODEL.md 12; issue 11). Every default is the
    // paper's choice, so the default model is unchanged bit for bit; the `remus100` profile
    // (profiles/remus100.toml, crate::profile) sets them all. ---
    /// Fin-pair form: 0 the paper's sum Y_uudr u|u| (delta_r1 + delta_r2) (its trim table
    /// needs it); 1 the mean (delta_r1 + delta_r2)/2, with K_uudroll on delta_roll/2 (MODEL.md
    /// 12: Prestero's Y_uudr, Z_uuds, M_uuds, N_uudr are the pair's derivative for one angle).
    fin_pair_mean: "1" = 0.0, min(0.0), max(1.0), source("model note 12 (0: the paper's form)");
    /// Roll damping of the fins K_{up} (roll moment K_up u_r p), kg m/rad. 0 in the paper;
    /// the remus100 profile derives it from the fins' lift slope and span (MODEL.md 12).
    K_up: "kg.m/rad" = 0.0, max(0.0), source("model note 12 (remus100 profile: fin strip theory)");
    /// Propeller model: 0 the paper's a1 n|n| + a2 n + a3 (torque b1..b3); 1 the open-water
    /// curves T = rho n^2 D^4 K_T(J), Q = rho n^2 D^5 K_Q(J) of REMUS 100 (MODEL.md 12).
    prop_model: "1" = 0.0, min(0.0), max(1.0), source("model note 12 (0: the paper's form)");
    /// Propeller diameter D, m (REMUS 100: 5.5 in; Allen et al. 2000 after Fossen's remus100).
    prop_D: "m" = 0.14, above(0.0), max(1.0), source("Fossen's remus100 after Allen et al. 2000 (model note 12)");
    /// Thrust coefficient K_T at J = 0 (Wageningen B3-71.8 fit of Allen et al. 2000, Fossen).
    K_T0: "1" = 0.4566, min(0.0), max(2.0), source("Fossen's remus100 after Allen et al. 2000 (model note 12)");
    /// Slope dK_T/dJ (linear from K_T = 0.4566 at J = 0 to 0.1798 at J = 0.6632, Fossen).
    K_TJ: "1" = (0.1798 - 0.4566) / 0.6632, source("Fossen's remus100 after Allen et al. 2000 (model note 12)");
    /// Torque coefficient K_Q at J = 0 (Fossen's remus100 after Allen et al. 2000).
    K_Q0: "1" = 0.0700, min(0.0), max(2.0), source("Fossen's remus100 after Allen et al. 2000 (model note 12)");
    /// Slope dK_Q/dJ (linear from K_Q = 0.0700 at J = 0 to 0.0312 at J = 0.6632, Fossen).
    K_QJ: "1" = (0.0312 - 0.0700) / 0.6632, source("Fossen's remus100 after Allen et al. 2000 (model note 12)");
    /// Wake fraction w: advance speed u_a = (1 - w) u_r (Fossen's remus100: 0.056).
    prop_wake: "1" = 0.056, min(0.0), max(0.999), source("Fossen's remus100 after Allen et al. 2000 (model note 12)");
    /// Thrust deduction t: the hull feels (1 - t) T (Fossen's remus100: 0.1).
    prop_thrust_deduction: "1" = 0.1, min(0.0), max(0.999), source("Fossen's remus100 after Allen et al. 2000 (model note 12)");
    /// Astern thrust as a fraction of the J = 0 ahead thrust at the same |n|, for n < 0: a
    /// propeller shaped for ahead thrust is weaker astern (remus100 profile: 0.6, an
    /// assumption; no REMUS astern measurement is published that we know of).
    prop_reverse: "1" = 1.0, min(0.0), max(1.0), source("model note 12 (remus100 profile: 0.6, an assumption)");
}

impl VehicleParams {
    /// Weight W = m g, N.
    pub fn weight(&self) -> f64 {
        self.m * self.g
    }

    /// Every field with its name, in declaration order.
    pub fn named_values(&self) -> Vec<(&'static str, f64)> {
        FIELDS
            .iter()
            .map(|f| (f.name, self.get(f.name).unwrap_or(f64::NAN)))
            .collect()
    }
    /// Checks what physics requires of a parameter set; the error names the offending field.
    pub fn validate(&self) -> Result<(), ModelError> {
        for (name, value) in self.named_values() {
            if !value.is_finite() {
                return Err(ModelError::invalid(
                    name,
                    format!("must be finite, got {value}"),
                ));
            }
        }
        // The bounds of the sheet (generated from `parameter_sheet!`).
        for f in FIELDS {
            let value = self.get(f.name).expect("FIELDS names are fields");
            if let Some(why) = f.range.violation(value, f.unit) {
                return Err(ModelError::invalid(f.name, why));
            }
        }
        if self.free_surface != 0.0 && self.free_surface != 1.0 {
            return Err(ModelError::invalid(
                "free_surface",
                format!("must be 0 (off) or 1 (on), got {}", self.free_surface),
            ));
        }
        // What the sheet's bounds cannot say: switches are 0 or 1.
        for (name, value) in [
            ("fin_pair_mean", self.fin_pair_mean),
            ("prop_model", self.prop_model),
        ] {
            if value != 0.0 && value != 1.0 {
                return Err(ModelError::invalid(
                    name,
                    format!("must be 0 (the paper's form) or 1, got {value}"),
                ));
            }
        }
        // The added mass must not cancel the rigid-body inertia: the diagonal of the mass
        // matrix (paper eq. ematrix) has to stay positive for the vehicle to have inertia.
        let diagonal = [
            ("X_udot", self.m - self.X_udot),
            ("Y_vdot", self.m - self.Y_vdot),
            ("Z_wdot", self.m - self.Z_wdot),
            ("K_pdot", self.Ixx - self.K_pdot),
            ("M_qdot", self.Iyy - self.M_qdot),
            ("N_rdot", self.Izz - self.N_rdot),
        ];
        for (name, value) in diagonal {
            if value <= 0.0 {
                return Err(ModelError::invalid(
                    name,
                    format!("makes a mass-matrix diagonal entry {value} <= 0"),
                ));
            }
        }
        Ok(())
    }

    /// Reads a parameter set from TOML text; missing fields take their defaults.
    pub fn from_toml(text: &str) -> Result<Self, ModelError> {
        let partial: toml::Table =
            toml::from_str(text).map_err(|e| ModelError::Parse(e.to_string()))?;
        let mut merged = toml::Value::try_from(VehicleParams::default())
            .expect("defaults serialise")
            .as_table()
            .cloned()
            .expect("a table");
        for (key, value) in partial {
            let value = match value {
                toml::Value::Integer(i) => toml::Value::Float(i as f64),
                other => other,
            };
            merged.insert(key, value);
        }
        let params: VehicleParams = toml::Value::Table(merged)
            .try_into()
            .map_err(|e: toml::de::Error| ModelError::Parse(e.to_string()))?;
        params.validate()?;
        Ok(params)
    }

    /// Propeller thrust X_prop, N, at `n_rps` rev/s (paper eq. (30)).
    pub fn propeller_thrust(&self, n_rps: f64) -> f64 {
        propeller_polynomial([self.a1, self.a2, self.a3], n_rps)
    }

    /// Propeller torque K_prop, N m, at `n_rps` rev/s (paper eq. (31)).
    pub fn propeller_torque(&self, n_rps: f64) -> f64 {
        propeller_polynomial([self.b1, self.b2, self.b3], n_rps)
    }

    /// Writes the whole set as TOML (every field), so that a user can edit a copy.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a struct of f64 serialises to TOML")
    }
}

/// The propeller's thrust or torque polynomial c1 n|n| + c2 n + c3 at `n_rps` rev/s (paper eqs.
/// (30), (31); n|n| rather than n^2 so that reverse thrust is reverse: MODEL.md 6).
pub fn propeller_polynomial(c: [f64; 3], n_rps: f64) -> f64 {
    c[0] * n_rps * n_rps.abs() + c[1] * n_rps + c[2]
}
