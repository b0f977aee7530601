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

/// What the table of parameters says of one field: its name, unit and documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParamInfo {
    pub name: &'static str,
    /// Unit as text: units joined by '.', powers by '^', every '/' divides (kg/m/rad = kg/(m rad)).
    pub unit: &'static str,
    /// The doc comment: meaning and source.
    pub doc: &'static str,
}

/// Declares the parameter struct, its defaults and its field table from one list, so that
/// names, units, defaults and documentation cannot drift apart.
macro_rules! parameter_sheet {
    ($( $(#[doc = $doc:literal])* $name:ident : $unit:literal = $default:expr ; )*) => {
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
            $( ParamInfo { name: stringify!($name), unit: $unit, doc: concat!($($doc),*) }, )*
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
    m: "kg" = 30.5;
    /// Sea-water density, kg/m^3 (paper table tmodpara). Documented only: B is given directly.
    rho: "kg/m^3" = 1030.0;
    /// Gravitational acceleration, m/s^2 (MODEL.md 2).
    g: "m/s^2" = 9.81;
    /// Buoyancy force, N. MODEL.md 2: W + 0.75 lbf (340 g light); the paper's table says 306 N.
    B: "N" = 30.5 * 9.81 + 3.336166;
    /// Roll moment of inertia about the CB, kg m^2 (paper table tmodpara).
    Ixx: "kg.m^2" = 0.177;
    /// Pitch moment of inertia, kg m^2. Not in the paper; Prestero's value (MODEL.md 2).
    Iyy: "kg.m^2" = 3.45;
    /// Yaw moment of inertia, kg m^2 (paper table tmodpara).
    Izz: "kg.m^2" = 3.45;
    /// Centre of gravity relative to the CB, m (paper table tmodpara, rows labelled "CB").
    x_g: "m" = 0.0;
    /// Centre of gravity, y, m.
    y_g: "m" = 0.0;
    /// Centre of gravity, z (down), m.
    z_g: "m" = 0.0192;
    /// Centre of buoyancy, m: zero, as it is the origin (MODEL.md 2).
    x_b: "m" = 0.0;
    /// Centre of buoyancy, y, m.
    y_b: "m" = 0.0;
    /// Centre of buoyancy, z, m.
    z_b: "m" = 0.0;

    // --- Surge coefficients (paper table tfc) ---
    /// Axial drag X_{u|u|}, kg/m.
    X_uu: "kg/m" = -1.62;
    /// Added mass X_{u dot}, kg.
    X_udot: "kg" = -0.93;
    /// Added-mass cross term X_{wq}, kg/rad.
    X_wq: "kg/rad" = -35.5;
    /// X_{qq} (even in q, MODEL.md 3), kg m/rad. Printed +1.93 in the paper; Prestero has -1.93.
    X_qq: "kg.m/rad" = 1.93;
    /// Added-mass cross term X_{vr}, kg/rad.
    X_vr: "kg/rad" = 35.5;
    /// X_{rr} (even in r, MODEL.md 3), kg m/rad.
    X_rr: "kg.m/rad" = -1.93;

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
    K_uudroll: "kg/rad" = 1.30;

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
    a1: "N.s^2/rev^2" = 0.012438;
    /// Thrust a2 n, N/(rev/s).
    a2: "N.s/rev" = 0.0;
    /// Thrust a3, N.
    a3: "N" = 0.0;
    /// Torque b1 n|n|, N m/(rev/s)^2 (MODEL.md 6: fitted to phi = -2.5941 deg at 4 kn).
    b1: "N.m.s^2/rev^2" = -4.6878e-4;
    /// Torque b2 n, N m/(rev/s).
    b2: "N.m.s/rev" = 0.0;
    /// Torque b3, N m.
    b3: "N.m" = 0.0;

    // --- Actuator limits (MODEL.md 6) ---
    /// Maximum deflection of every fin, rad (15 deg).
    fin_limit: "rad" = 15f64.to_radians();
    /// Maximum propeller speed magnitude, rpm.
    rpm_limit: "rpm" = 2000.0;

    // --- Free surface (MODEL.md 12) ---
    /// Free surface at z = 0: 1 on (buoyancy from the submerged hull, fins and propeller
    /// lose effect out of the water), 0 off (the water has no top). No effect while the hull
    /// is more than 0.73 m deep (the deep-water model bit for bit).
    free_surface: "1" = 1.0;
    /// Depth of a flat seabed, m (MODEL.md 12); 0: no seabed. The hull rests on it through a
    /// stiff spring-damper at its lowest points (a few mm of give, never through).
    water_depth: "m" = 0.0;
    /// Depth rating, m (REMUS 100: 100 m). Deeper is a warning through the FMI logger, once.
    depth_rating: "m" = 100.0;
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
        let positive = [
            ("m", self.m),
            ("g", self.g),
            ("rho", self.rho),
            ("Ixx", self.Ixx),
            ("Iyy", self.Iyy),
            ("Izz", self.Izz),
            ("fin_limit", self.fin_limit),
            ("rpm_limit", self.rpm_limit),
        ];
        for (name, value) in positive {
            if value <= 0.0 {
                return Err(ModelError::invalid(
                    name,
                    format!("must be > 0, got {value}"),
                ));
            }
        }
        if self.B < 0.0 {
            return Err(ModelError::invalid(
                "B",
                format!("must be >= 0 N, got {}", self.B),
            ));
        }
        if self.free_surface != 0.0 && self.free_surface != 1.0 {
            return Err(ModelError::invalid(
                "free_surface",
                format!("must be 0 (off) or 1 (on), got {}", self.free_surface),
            ));
        }
        for (name, value) in [
            ("water_depth", self.water_depth),
            ("depth_rating", self.depth_rating),
        ] {
            if value < 0.0 {
                return Err(ModelError::invalid(
                    name,
                    format!("must be >= 0 m, got {value}"),
                ));
            }
        }
        if self.fin_limit > std::f64::consts::FRAC_PI_2 {
            return Err(ModelError::invalid(
                "fin_limit",
                format!("must be <= pi/2 rad, got {}", self.fin_limit),
            ));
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

    /// Writes the whole set as TOML (every field), so that a user can edit a copy.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a struct of f64 serialises to TOML")
    }
}
