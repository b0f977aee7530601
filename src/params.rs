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

/// Rigid-body, hydrostatic, hydrodynamic and actuator parameters of the vehicle.
///
/// Body frame SNAME (x forward, y starboard, z down) with its origin at the centre of
/// buoyancy, 0.611 m aft of the nose (paper section "Research Vehicle Profile").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    // --- Mass properties (paper table tmodpara; MODEL.md 2) ---
    /// Vehicle mass, kg (paper table tmodpara).
    pub m: f64,
    /// Sea-water density, kg/m^3 (paper table tmodpara). Documented only: B is given directly.
    pub rho: f64,
    /// Gravitational acceleration, m/s^2 (MODEL.md 2).
    pub g: f64,
    /// Buoyancy force, N. MODEL.md 2: W + 0.75 lbf (340 g light); the paper's table says 306 N.
    pub B: f64,
    /// Roll moment of inertia about the CB, kg m^2 (paper table tmodpara).
    pub Ixx: f64,
    /// Pitch moment of inertia, kg m^2. Not in the paper; Prestero's value (MODEL.md 2).
    pub Iyy: f64,
    /// Yaw moment of inertia, kg m^2 (paper table tmodpara).
    pub Izz: f64,
    /// Centre of gravity relative to the CB, m (paper table tmodpara, rows labelled "CB").
    pub x_g: f64,
    /// Centre of gravity, y, m.
    pub y_g: f64,
    /// Centre of gravity, z (down), m.
    pub z_g: f64,
    /// Centre of buoyancy, m: zero, as it is the origin (MODEL.md 2).
    pub x_b: f64,
    /// Centre of buoyancy, y, m.
    pub y_b: f64,
    /// Centre of buoyancy, z, m.
    pub z_b: f64,

    // --- Surge coefficients (paper table tfc) ---
    /// Axial drag X_{u|u|}, kg/m.
    pub X_uu: f64,
    /// Added mass X_{u dot}, kg.
    pub X_udot: f64,
    /// Added-mass cross term X_{wq}, kg/rad.
    pub X_wq: f64,
    /// X_{qq} (even in q, MODEL.md 3), kg m/rad. Printed +1.93 in the paper; Prestero has -1.93.
    pub X_qq: f64,
    /// Added-mass cross term X_{vr}, kg/rad.
    pub X_vr: f64,
    /// X_{rr} (even in r, MODEL.md 3), kg m/rad.
    pub X_rr: f64,

    // --- Sway coefficients (paper table tfc) ---
    /// Cross-flow drag Y_{v|v|}, kg/m.
    pub Y_vv: f64,
    /// Cross-flow drag Y_{r|r|}, kg m/rad^2.
    pub Y_rr: f64,
    /// Body lift and Munk force Y_{uv}, kg/m.
    pub Y_uv: f64,
    /// Added mass Y_{v dot}, kg.
    pub Y_vdot: f64,
    /// Added mass Y_{r dot}, kg m/rad.
    pub Y_rdot: f64,
    /// Added mass cross term and fin lift Y_{ur}, kg/rad.
    pub Y_ur: f64,
    /// Added-mass cross term Y_{wp}, kg/rad.
    pub Y_wp: f64,
    /// Added-mass cross term Y_{pq}, kg m/rad.
    pub Y_pq: f64,
    /// Rudder lift Y_{uu delta_r}, kg/(m rad), per fin.
    pub Y_uudr: f64,

    // --- Heave coefficients (paper table tfc) ---
    /// Cross-flow drag Z_{w|w|}, kg/m.
    pub Z_ww: f64,
    /// Cross-flow drag Z_{q|q|}, kg m/rad^2.
    pub Z_qq: f64,
    /// Body lift and Munk force Z_{uw}, kg/m.
    pub Z_uw: f64,
    /// Added mass Z_{w dot}, kg.
    pub Z_wdot: f64,
    /// Added mass Z_{q dot}, kg m/rad.
    pub Z_qdot: f64,
    /// Added mass cross term and fin lift Z_{uq}, kg/rad.
    pub Z_uq: f64,
    /// Added-mass cross term Z_{vp}, kg/rad.
    pub Z_vp: f64,
    /// Added-mass cross term Z_{rp}, kg/rad.
    pub Z_rp: f64,
    /// Stern-plane lift Z_{uu delta_s}, kg/(m rad), per fin.
    pub Z_uuds: f64,

    // --- Roll coefficients (paper table tfc; MODEL.md 6) ---
    /// Rolling resistance K_{p|p|}, kg m^2/rad^2.
    pub K_pp: f64,
    /// Added mass K_{p dot}, kg m^2/rad.
    pub K_pdot: f64,
    /// Roll moment of differential fin deflection K_{uu delta_roll}, kg/rad (MODEL.md 6:
    /// per-fin lift slope 9.64 kg/(m rad) times a roll arm of 0.135 m).
    pub K_uudroll: f64,

    // --- Pitch coefficients (paper table tfc) ---
    /// Cross-flow drag M_{w|w|}, kg.
    pub M_ww: f64,
    /// Cross-flow drag M_{q|q|}, kg m^2/rad^2.
    pub M_qq: f64,
    /// Added mass M_{w dot}, kg m.
    pub M_wdot: f64,
    /// Body and fin lift and Munk moment M_{uw}, kg.
    pub M_uw: f64,
    /// Added mass M_{q dot}, kg m^2/rad.
    pub M_qdot: f64,
    /// Added mass cross term and fin lift M_{uq}, kg m/rad.
    pub M_uq: f64,
    /// Added-mass cross term M_{vp}, kg m/rad.
    pub M_vp: f64,
    /// Added-mass cross term M_{rp}, kg m^2/rad^2.
    pub M_rp: f64,
    /// Stern-plane moment M_{uu delta_s}, kg/rad, per fin.
    pub M_uuds: f64,

    // --- Yaw coefficients (paper table tfc) ---
    /// Cross-flow drag N_{v|v|}, kg.
    pub N_vv: f64,
    /// Cross-flow drag N_{r|r|}, kg m^2/rad^2.
    pub N_rr: f64,
    /// Body and fin lift and Munk moment N_{uv}, kg.
    pub N_uv: f64,
    /// Added mass N_{v dot}, kg m.
    pub N_vdot: f64,
    /// Added mass N_{r dot}, kg m^2/rad.
    pub N_rdot: f64,
    /// Added mass cross term and fin lift N_{ur}, kg m/rad.
    pub N_ur: f64,
    /// Added-mass cross term N_{wp}, kg m/rad.
    pub N_wp: f64,
    /// Added-mass cross term N_{pq}, kg m^2/rad^2.
    pub N_pq: f64,
    /// Rudder moment N_{uu delta_r}, kg/rad, per fin.
    pub N_uudr: f64,

    // --- Propeller (paper eqs. exprop, ekprop; coefficients MODEL.md 6), n in rev/s ---
    /// Thrust a1 n|n|, N/(rev/s)^2 (MODEL.md 6: fitted to n = 1413 rpm at 4 kn).
    pub a1: f64,
    /// Thrust a2 n, N/(rev/s).
    pub a2: f64,
    /// Thrust a3, N.
    pub a3: f64,
    /// Torque b1 n|n|, N m/(rev/s)^2 (MODEL.md 6: fitted to phi = -2.5941 deg at 4 kn).
    pub b1: f64,
    /// Torque b2 n, N m/(rev/s).
    pub b2: f64,
    /// Torque b3, N m.
    pub b3: f64,

    // --- Actuator limits (MODEL.md 6) ---
    /// Maximum deflection of every fin, rad (15 deg).
    pub fin_limit: f64,
    /// Maximum propeller speed magnitude, rpm.
    pub rpm_limit: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        let m = 30.5;
        let g = 9.81;
        VehicleParams {
            m,
            rho: 1030.0,
            g,
            // MODEL.md 2: W + 0.75 lbf = W + 3.336166 N; W = m g = 299.205 N.
            B: m * g + 3.336166,
            Ixx: 0.177,
            Iyy: 3.45,
            Izz: 3.45,
            x_g: 0.0,
            y_g: 0.0,
            z_g: 0.0192,
            x_b: 0.0,
            y_b: 0.0,
            z_b: 0.0,
            X_uu: -1.62,
            X_udot: -0.93,
            X_wq: -35.5,
            X_qq: 1.93,
            X_vr: 35.5,
            X_rr: -1.93,
            Y_vv: -131.0,
            Y_rr: 0.632,
            Y_uv: -28.6,
            Y_vdot: -35.5,
            Y_rdot: 1.93,
            Y_ur: 5.22,
            Y_wp: 35.5,
            Y_pq: 1.93,
            Y_uudr: 9.64,
            Z_ww: -131.0,
            Z_qq: -0.632,
            Z_uw: -28.6,
            Z_wdot: -35.5,
            Z_qdot: -1.93,
            Z_uq: -5.22,
            Z_vp: -35.5,
            Z_rp: 1.93,
            Z_uuds: -9.64,
            K_pp: -0.001,
            K_pdot: -0.014,
            K_uudroll: 1.30,
            M_ww: 3.18,
            M_qq: -9.4,
            M_wdot: -1.93,
            M_uw: 24.0,
            M_qdot: -4.88,
            M_uq: -2.0,
            M_vp: -1.93,
            M_rp: 4.86,
            M_uuds: -6.15,
            N_vv: -3.18,
            N_rr: -9.4,
            N_uv: -24.0,
            N_vdot: 1.93,
            N_rdot: -4.88,
            N_ur: -2.0,
            N_wp: -1.93,
            N_pq: -4.86,
            N_uudr: -6.15,
            a1: 0.012438,
            a2: 0.0,
            a3: 0.0,
            b1: -4.6878e-4,
            b2: 0.0,
            b3: 0.0,
            fin_limit: 15f64.to_radians(),
            rpm_limit: 2000.0,
        }
    }
}

impl VehicleParams {
    /// Weight W = m g, N.
    pub fn weight(&self) -> f64 {
        self.m * self.g
    }

    /// Every field with its name, in declaration order (for validation messages and tables).
    pub fn named_values(&self) -> Vec<(&'static str, f64)> {
        // serde already knows every field's name: going through it keeps this list from
        // drifting out of step with the struct.
        let value = toml::Value::try_from(self).expect("a struct of f64 serialises");
        let table = value.as_table().expect("a struct serialises to a table");
        FIELD_ORDER
            .iter()
            .map(|&name| {
                let v = table
                    .get(name)
                    .and_then(toml::Value::as_float)
                    .unwrap_or(f64::NAN);
                (name, v)
            })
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

/// Field names in declaration order; a unit test checks it against serde's view.
pub const FIELD_ORDER: [&str; 66] = [
    "m",
    "rho",
    "g",
    "B",
    "Ixx",
    "Iyy",
    "Izz",
    "x_g",
    "y_g",
    "z_g",
    "x_b",
    "y_b",
    "z_b",
    "X_uu",
    "X_udot",
    "X_wq",
    "X_qq",
    "X_vr",
    "X_rr",
    "Y_vv",
    "Y_rr",
    "Y_uv",
    "Y_vdot",
    "Y_rdot",
    "Y_ur",
    "Y_wp",
    "Y_pq",
    "Y_uudr",
    "Z_ww",
    "Z_qq",
    "Z_uw",
    "Z_wdot",
    "Z_qdot",
    "Z_uq",
    "Z_vp",
    "Z_rp",
    "Z_uuds",
    "K_pp",
    "K_pdot",
    "K_uudroll",
    "M_ww",
    "M_qq",
    "M_wdot",
    "M_uw",
    "M_qdot",
    "M_uq",
    "M_vp",
    "M_rp",
    "M_uuds",
    "N_vv",
    "N_rr",
    "N_uv",
    "N_vdot",
    "N_rdot",
    "N_ur",
    "N_wp",
    "N_pq",
    "N_uudr",
    "a1",
    "a2",
    "a3",
    "b1",
    "b2",
    "b3",
    "fin_limit",
    "rpm_limit",
];
