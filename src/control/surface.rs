//! What the autopilot knows of the free surface (MODEL.md 12), from its own measurements of
//! depth and attitude and the hull's geometry: near the surface the fins and the propeller
//! may be out of the water, so the integrators must hold, and a nose-down pitch lifts the
//! propeller out.

use std::sync::OnceLock;

use nalgebra::Vector3;

use crate::hull::{Hull, PROPELLER_RADIUS_M};
use crate::kinematics::rotation_zyx;

/// CB depth below which no point of the vehicle can reach the surface (the hull's clear depth
/// is 0.73 m; 0.1 m more for the measurement's step-to-step motion), m. Below it the autopilot
/// is the deep-water law, operation for operation.
pub const SURFACE_ZONE_M: f64 = 0.83;

/// Water kept over the top of the propeller disc in a dive from the surface, m: none, the
/// disc may reach the water plane but not leave it (with 1 cm the dive from the float at a
/// 0.1 s control period did not start: the floor, -0.7 deg, was below the trim pitch).
pub const PROPELLER_COVER_M: f64 = 0.0;

/// The autopilot's limits near the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceLimits {
    /// Part of the vehicle (hull, a fin, the propeller) is out of the water: no integration.
    pub hold_integrators: bool,
    /// Most nose-down pitch reference that keeps the propeller disc PROPELLER_COVER_M under
    /// water, rad: the disc centre lies |x_prop| sin(theta) above the CB.
    pub theta_floor: f64,
}

/// The hull's stations, built once: near the surface every control step asks for the
/// immersion, and building the 56 stations cost more than the immersion itself.
fn hull() -> &'static Hull {
    static HULL: OnceLock<Hull> = OnceLock::new();
    HULL.get_or_init(Hull::myring)
}

/// Distance of the propeller disc behind the CB, m (the hull's tail end).
fn propeller_arm_m() -> f64 {
    crate::hull::myring::LENGTH - crate::hull::myring::CB_FROM_NOSE
}

/// The limits at CB depth `z` (m), roll `phi` and pitch `theta` (rad); None in deep water.
pub fn limits(z: f64, phi: f64, theta: f64) -> Option<SurfaceLimits> {
    if z.is_nan() || z >= SURFACE_ZONE_M {
        return None;
    }
    let rot = rotation_zyx(phi, theta, 0.0);
    let down = Vector3::new(rot[(2, 0)], rot[(2, 1)], rot[(2, 2)]);
    let wet = hull().immersion(z, &down);
    let sin_floor = (PROPELLER_COVER_M + PROPELLER_RADIUS_M - z) / propeller_arm_m();
    Some(SurfaceLimits {
        hold_integrators: !wet.is_full(),
        theta_floor: sin_floor.clamp(-1.0, 1.0).asin(),
    })
}

/// Whether the hull is out of the water in part at `z`, `phi`, `theta` (the plant's `surfaced`,
/// from the measurements).
pub fn surfaced(z: f64, phi: f64, theta: f64) -> bool {
    if z.is_nan() || z >= SURFACE_ZONE_M {
        return false;
    }
    let rot = rotation_zyx(phi, theta, 0.0);
    let down = Vector3::new(rot[(2, 0)], rot[(2, 1)], rot[(2, 2)]);
    hull().immersion(z, &down).volume_fraction < 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deep_water_has_no_limits_and_the_floor_opens_with_depth() {
        assert!(limits(SURFACE_ZONE_M, 0.0, 0.0).is_none());
        let at_float = limits(0.0872, 0.0, -0.0043).unwrap();
        assert!(at_float.hold_integrators);
        // Disc top 1 cm under water at the floor pitch: z - arm sin|floor| - r = cover.
        let arm = propeller_arm_m();
        for z in [0.0872, 0.2, 0.5] {
            let f = limits(z, 0.0, 0.0).unwrap().theta_floor;
            let top = z + arm * f.sin() - PROPELLER_RADIUS_M;
            assert!((top - PROPELLER_COVER_M).abs() < 1e-12, "{z}: {top}");
        }
        assert!(limits(0.8, 0.0, 0.0).unwrap().theta_floor < -1.2);
        assert!(surfaced(0.0872, 0.0, 0.0) && !surfaced(0.9, 0.0, 0.0));
    }
}
