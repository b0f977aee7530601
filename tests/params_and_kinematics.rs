//! Parameter files and the rotation matrices.

use auv_fmu::kinematics::{quaternion_from_euler, rotation_from_quaternion, rotation_zyx};
use auv_fmu::params::FIELDS;
use auv_fmu::{Plant, VehicleParams};
use nalgebra::{Matrix3, Rotation3};
use proptest::prelude::*;

#[test]
fn toml_round_trip_keeps_every_value() {
    let p = VehicleParams {
        x_g: 0.008,
        X_uu: -1.62 * 1.25,
        ..VehicleParams::default()
    };
    let back = VehicleParams::from_toml(&p.to_toml()).unwrap();
    assert_eq!(p, back);
}

#[test]
fn a_partial_file_overrides_only_its_fields() {
    let p = VehicleParams::from_toml("m = 31\nB = 306.0\n").unwrap();
    assert_eq!(p.m, 31.0);
    assert_eq!(p.B, 306.0);
    assert_eq!(p.X_uu, VehicleParams::default().X_uu);
}

#[test]
fn field_list_matches_the_struct() {
    let text = VehicleParams::default().to_toml();
    let table: toml::Table = toml::from_str(&text).unwrap();
    let mut keys: Vec<&str> = table.keys().map(String::as_str).collect();
    let mut listed: Vec<&str> = FIELDS.iter().map(|f| f.name).collect();
    keys.sort();
    listed.sort();
    assert_eq!(keys, listed);
}

#[test]
fn invalid_sets_are_rejected_naming_the_field() {
    let cases = [
        ("m = 0.0", "m"),
        ("Iyy = -3.45", "Iyy"),
        ("Z_wdot = 40.0", "Z_wdot"),
        ("X_uu = nan", "X_uu"),
        ("fin_limit = 2.0", "fin_limit"),
        ("rpm_limit = inf", "rpm_limit"),
    ];
    for (text, field) in cases {
        let err = VehicleParams::from_toml(text).unwrap_err().to_string();
        assert!(
            err.contains(&format!("parameter {field}:")),
            "{text}: {err}"
        );
    }
    let err = VehicleParams::from_toml("not_a_parameter = 1.0")
        .unwrap_err()
        .to_string();
    assert!(err.contains("not_a_parameter"), "{err}");
}

#[test]
fn plant_rejects_a_singular_mass_matrix() {
    // m z_g couples surge and pitch: choose z_g so that the 2x2 minor is singular.
    let p = VehicleParams::default();
    let z_g = ((p.m - p.X_udot) * (p.Iyy - p.M_qdot)).sqrt() / p.m;
    let err = Plant::new(VehicleParams { z_g, ..p })
        .unwrap_err()
        .to_string();
    assert!(err.contains("mass matrix"), "{err}");
}

fn close(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64) -> bool {
    (a - b).amax() <= tol
}

proptest! {
    #[test]
    fn rotation_is_orthonormal(phi in -3.2f64..3.2, theta in -1.6f64..1.6, psi in -3.2f64..3.2) {
        let r = rotation_zyx(phi, theta, psi);
        prop_assert!(close(&(r.transpose() * r), &Matrix3::identity(), 1e-14));
        prop_assert!((r.determinant() - 1.0).abs() <= 1e-14);
    }

    #[test]
    fn rotation_equals_nalgebras_euler_rotation(phi in -3.2f64..3.2, theta in -1.6f64..1.6, psi in -3.2f64..3.2) {
        let ours = rotation_zyx(phi, theta, psi);
        let theirs = Rotation3::from_euler_angles(phi, theta, psi).into_inner();
        prop_assert!(close(&ours, &theirs, 1e-14));
        let via_quaternion = rotation_from_quaternion(&quaternion_from_euler(phi, theta, psi));
        prop_assert!(close(&ours, &via_quaternion, 1e-14));
    }
}

/// Every bound of the parameter sheets is enforced by validate, naming the parameter, and a
/// value on the bound's allowed side passes.
#[test]
fn validate_enforces_every_bound_of_the_sheets() {
    use auv_fmu::current::{CurrentParams, FIELDS as CURRENT_FIELDS};
    let mut bounded = 0;
    for f in FIELDS {
        let r = f.range;
        let outside = [r.above, r.min.map(|m| m - 1.0), r.max.map(|m| m + 1.0)];
        for bad in outside.into_iter().flatten() {
            let mut p = VehicleParams::default();
            *p.get_mut(f.name).unwrap() = bad;
            let err = p.validate().unwrap_err().to_string();
            assert!(err.contains(f.name), "{}: {err}", f.name);
            bounded += 1;
        }
    }
    for f in CURRENT_FIELDS {
        if let Some(m) = f.range.min {
            let mut c = CurrentParams::default();
            *c.get_mut(f.name).unwrap() = m - 1.0;
            let err = c.validate().unwrap_err().to_string();
            assert!(err.contains(f.name), "{}: {err}", f.name);
            *c.get_mut(f.name).unwrap() = m;
            c.validate().unwrap();
            bounded += 1;
        }
    }
    // At least m, rho, g, Ixx, Iyy, Izz, fin_limit (twice), rpm_limit, B, water_depth,
    // depth_rating, current.zeta, current.sigma: the loops did look at the bounds.
    assert!(bounded >= 14, "{bounded}");
}
