//! The submerged part of the hull near the free surface (MODEL.md 12).
//!
//! The hull is the Myring body of paper table `tpara` (Myring 1976, as used by Prestero 2001
//! for REMUS): an elliptic-power nose, a cylinder and a cubic tail, on the body x-axis with the
//! centre of buoyancy 0.611 m aft of the nose (paper section "Research Vehicle Profile"). Near
//! the surface the water plane z = 0 (NED) cuts every cross-section x = const in a straight
//! line; the submerged part of a circular section is a circular segment with a closed-form
//! area and centroid, and the submerged volume is a fixed quadrature of those areas over hull
//! stations (Cavalieri: exact for any pitch and roll up to the quadrature). No allocation.
//!
//! Fins and propeller lose their effect as they leave the water: an immersion factor in [0, 1]
//! each (MODEL.md 12).

use nalgebra::Vector3;

/// Myring hull of paper table `tpara`, m (n = 2, tail included angle 0.436 rad).
pub mod myring {
    /// Nose length a, m.
    pub const A: f64 = 0.191;
    /// Nose offset a_offset, m.
    pub const A_OFFSET: f64 = 0.0165;
    /// Mid-body length b, m.
    pub const B: f64 = 0.654;
    /// Tail length c, m.
    pub const C: f64 = 0.541;
    /// Tail offset c_offset, m.
    pub const C_OFFSET: f64 = 0.0368;
    /// Tail included angle theta, rad.
    pub const TAIL_ANGLE: f64 = 0.436;
    /// Maximum diameter d, m.
    pub const D: f64 = 0.191;
    /// Centre of buoyancy aft of the nose, m (paper section "Research Vehicle Profile").
    pub const CB_FROM_NOSE: f64 = 0.611;
    /// Length of the nose actually built, m (a - a_offset).
    pub const NOSE: f64 = A - A_OFFSET;
    /// Forward length l_f = a + b - a_offset, m (table: 0.828).
    pub const FORWARD: f64 = A + B - A_OFFSET;
    /// Overall length l = a + b + c - a_offset - c_offset, m (table: 1.33).
    pub const LENGTH: f64 = A + B + C - A_OFFSET - C_OFFSET;

    /// Hull radius at `s` m aft of the nose (0 outside the hull). Myring's profile with
    /// n = 2: nose r = d/2 [1 - ((s + a_off - a)/a)^2]^(1/2), tail
    /// r = d/2 - (3d/(2c^2) - tan(theta)/c) t^2 + (d/c^3 - tan(theta)/c^2) t^3, t = s - l_f.
    pub fn radius(s: f64) -> f64 {
        let half = D / 2.0;
        if !(0.0..=LENGTH).contains(&s) {
            0.0
        } else if s < NOSE {
            let e = (s + A_OFFSET - A) / A;
            half * (1.0 - e * e).max(0.0).sqrt()
        } else if s <= FORWARD {
            half
        } else {
            let t = s - FORWARD;
            let tan = TAIL_ANGLE.tan();
            half - (3.0 * D / (2.0 * C * C) - tan / C) * t * t
                + (D / (C * C * C) - tan / (C * C)) * t * t * t
        }
    }
}

/// Fin geometry (MODEL.md 12: roots at x = -0.638 m from the CB after Prestero, span about
/// 0.1 m; chord from Prestero's fin area 6.65e-3 m^2 over that span, about 0.07 m).
pub const FIN_X_M: f64 = -0.638;
pub const FIN_SPAN_M: f64 = 0.1;
pub const FIN_CHORD_M: f64 = 0.07;
/// Propeller disc radius, m (MODEL.md 12), centred on the axis at the tail end.
pub const PROPELLER_RADIUS_M: f64 = 0.07;

/// Stations per hull part (nose, cylinder, tail): midpoint rule on each.
const NOSE_STATIONS: usize = 16;
const MID_STATIONS: usize = 12;
const TAIL_STATIONS: usize = 28;
/// Number of hull stations of the quadrature.
pub const STATIONS: usize = NOSE_STATIONS + MID_STATIONS + TAIL_STATIONS;

/// How much of the vehicle is in the water, and where the buoyancy acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Immersion {
    /// V_sub / V_hull, 0..1.
    pub volume_fraction: f64,
    /// Centroid of the submerged volume minus that of the whole hull, body axes, m.
    pub cb_shift_m: Vector3<f64>,
    /// Immersion of the fins: port and starboard stern planes, upper and lower rudders.
    pub fins: [f64; 4],
    /// Immersion of the propeller disc (area fraction under water).
    pub propeller: f64,
}

impl Immersion {
    /// Everything under water.
    pub const FULL: Immersion = Immersion {
        volume_fraction: 1.0,
        cb_shift_m: Vector3::new(0.0, 0.0, 0.0),
        fins: [1.0; 4],
        propeller: 1.0,
    };

    /// True when nothing is out of the water (the deep-water model applies unchanged).
    pub fn is_full(&self) -> bool {
        self.volume_fraction == 1.0 && self.fins.iter().all(|&f| f == 1.0) && self.propeller == 1.0
    }
}

/// Submerged area of a circle of radius `r` whose centre lies `d` under the cutting line
/// (d >= r: all of it, d <= -r: none), and the first moment of that area about the centre
/// along the downward in-plane normal, m^3 (the segment's centroid times its area).
pub fn circle_segment(r: f64, d: f64) -> (f64, f64) {
    if d >= r {
        (std::f64::consts::PI * r * r, 0.0)
    } else if d <= -r {
        (0.0, 0.0)
    } else {
        cut_segment(r, d)
    }
}

/// [`circle_segment`] for a circle the line cuts (-r < d < r, or d NaN).
#[inline]
fn cut_segment(r: f64, d: f64) -> (f64, f64) {
    let h2 = (r * r - d * d).max(0.0);
    let h = h2.sqrt();
    let area = r * r * (-d / r).clamp(-1.0, 1.0).acos() + d * h;
    (area, 2.0 / 3.0 * h2 * h)
}

/// Depth of a section centre `h` m under the water plane over the in-section gradient `g` of
/// the depth: the centre's distance from the cutting line, m (+-inf for a level cut, g ~ 0).
#[inline]
fn over_gradient(h: f64, g: f64) -> f64 {
    if g > 1e-12 {
        h / g
    } else {
        h.signum() * f64::INFINITY
    }
}

/// C1 ramp from 0 (t <= 0) to 1 (t >= 1).
fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The hull as a fixed set of stations, built once per plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Hull {
    /// Body x of each station (from the CB, forward positive), m.
    x: [f64; STATIONS],
    /// Hull radius at each station, m.
    r: [f64; STATIONS],
    /// Station width (midpoint weights), m.
    w: [f64; STATIONS],
    /// Volume of each station under water, w pi r^2 (m^3), and its moment along x (m^4): the
    /// quadrature's terms of a wet station, worked out once (the same numbers as in the sum).
    wet_volume: [f64; STATIONS],
    wet_moment_x: [f64; STATIONS],
    volume: f64,
    /// First moment of the whole hull's volume along body x, m^4 (the sum of `wet_moment_x`).
    moment_x: f64,
    x_centroid: f64,
    /// Largest station radius, m.
    r_max: f64,
    /// Radius of the fin roots, m.
    fin_root: f64,
    /// Body x of the propeller disc, m.
    prop_x: f64,
    /// Below this CB depth no point of hull, fins or propeller can reach the surface, m.
    clear_depth: f64,
}

impl Default for Hull {
    fn default() -> Self {
        Hull::myring()
    }
}

impl Hull {
    /// The hull of paper table `tpara`.
    pub fn myring() -> Hull {
        let mut x = [0.0; STATIONS];
        let mut r = [0.0; STATIONS];
        let mut w = [0.0; STATIONS];
        let parts = [
            (0.0, myring::NOSE, NOSE_STATIONS),
            (myring::NOSE, myring::FORWARD, MID_STATIONS),
            (myring::FORWARD, myring::LENGTH, TAIL_STATIONS),
        ];
        let mut i = 0;
        for (start, end, n) in parts {
            let h = (end - start) / n as f64;
            for k in 0..n {
                let s = start + (k as f64 + 0.5) * h;
                x[i] = myring::CB_FROM_NOSE - s;
                r[i] = myring::radius(s);
                w[i] = h;
                i += 1;
            }
        }
        let mut wet_volume = [0.0; STATIONS];
        let mut wet_moment_x = [0.0; STATIONS];
        for i in 0..STATIONS {
            wet_volume[i] = w[i] * circle_segment(r[i], f64::INFINITY).0;
            wet_moment_x[i] = wet_volume[i] * x[i];
        }
        let mut hull = Hull {
            x,
            r,
            w,
            wet_volume,
            wet_moment_x,
            volume: 1.0,
            moment_x: 0.0,
            x_centroid: 0.0,
            r_max: r.iter().fold(0.0, |a, &b| a.max(b)),
            fin_root: myring::radius(myring::CB_FROM_NOSE - FIN_X_M),
            prop_x: myring::CB_FROM_NOSE - myring::LENGTH,
            clear_depth: 0.0,
        };
        // The station loop's sums with every station wet, term by term in its order (so that
        // a wet hull's shortcut in `moments` returns the loop's numbers bit for bit).
        let (mut v, mut mx) = (0.0, 0.0);
        for i in 0..STATIONS {
            v += hull.wet_volume[i];
            mx += hull.wet_moment_x[i];
        }
        hull.volume = v;
        hull.moment_x = mx;
        hull.x_centroid = mx / v;
        // The farthest point of the vehicle from the CB: hull ends, fin tips, disc rim.
        let nose = myring::CB_FROM_NOSE;
        let fin_tip = hull.fin_root + FIN_SPAN_M;
        let far = [
            nose.hypot(hull.r[0]),
            (FIN_X_M.abs() + FIN_CHORD_M).hypot(fin_tip),
            hull.prop_x.hypot(PROPELLER_RADIUS_M),
            (myring::LENGTH - nose).hypot(myring::D / 2.0),
        ];
        hull.clear_depth = far.iter().fold(0.0f64, |a, &b| a.max(b));
        hull
    }

    /// Hull volume by the station quadrature, m^3.
    pub fn volume(&self) -> f64 {
        self.volume
    }

    /// Centroid of the whole hull, m forward of the paper's CB (body x).
    pub fn x_centroid(&self) -> f64 {
        self.x_centroid
    }

    /// CB depth below which the vehicle is certainly under water, m.
    pub fn clear_depth(&self) -> f64 {
        self.clear_depth
    }

    /// Submerged volume (m^3), its first moment along body x (m^4) and along the in-section
    /// downward direction (m^4), for the CB at `depth_m`, the body-x component `down_x` of the
    /// NED down axis and its in-section length `g` (hypot of the other two).
    fn moments(&self, depth_m: f64, down_x: f64, g: f64) -> (f64, f64, f64) {
        // x falls strictly from nose to tail and each step of d = (depth + down_x x) / g is a
        // rounded monotone operation, so every station's d lies between the end stations'
        // (as the loop computes them): both ends at least the largest radius away on one side
        // and the whole hull is wet (or dry) without the loop. Only with g > 0 clearly, where
        // d has the sign of the numbers around it (no signed zeros or infinities).
        if g > 1e-12 {
            let nose = (depth_m + down_x * self.x[0]) / g;
            let tail = (depth_m + down_x * self.x[STATIONS - 1]) / g;
            if nose >= self.r_max && tail >= self.r_max {
                return (self.volume, self.moment_x, 0.0);
            }
            if nose <= -self.r_max && tail <= -self.r_max {
                return (0.0, 0.0, 0.0);
            }
        }
        self.station_sums(depth_m, down_x, g)
    }

    /// [`Hull::moments`] station by station.
    // `!(d <= -r)` rather than `d > -r || d.is_nan()`: the same test, which compiled to 240
    // more instructions per step at the float.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn station_sums(&self, depth_m: f64, down_x: f64, g: f64) -> (f64, f64, f64) {
        let (mut v, mut mx, mut ms) = (0.0, 0.0, 0.0);
        for i in 0..STATIONS {
            let d = over_gradient(depth_m + down_x * self.x[i], g);
            let r = self.r[i];
            // A wet station adds its fixed terms, a dry one zeros (the sums are never -0, so
            // leaving them out is the same sum bit for bit); only a cut one needs the segment.
            if d >= r {
                v += self.wet_volume[i];
                mx += self.wet_moment_x[i];
            } else if !(d <= -r) {
                // (NaN included: it stays in the sums as before.)
                let (a, m) = cut_segment(r, d);
                v += self.w[i] * a;
                mx += self.w[i] * a * self.x[i];
                ms += self.w[i] * m;
            }
        }
        (v, mx, ms)
    }

    /// Immersion of the propeller disc (area fraction under water), for the CB at `depth_m`,
    /// the body-x component `down_x` of the NED down axis and its in-section length `g`.
    #[inline]
    fn propeller(&self, depth_m: f64, down_x: f64, g: f64) -> f64 {
        let d = over_gradient(depth_m + down_x * self.prop_x, g);
        circle_segment(PROPELLER_RADIUS_M, d).0
            / (std::f64::consts::PI * PROPELLER_RADIUS_M * PROPELLER_RADIUS_M)
    }

    /// [`Immersion::propeller`] alone (what the shaft power needs), the same number as in
    /// [`Hull::immersion`] without the hull's stations.
    pub fn propeller_immersion(&self, depth_m: f64, down: &Vector3<f64>) -> f64 {
        self.propeller(depth_m, down[0], down[1].hypot(down[2]))
    }

    /// Immersion of hull, fins and propeller for the CB at `depth_m` (NED z, m) and the NED
    /// down axis in body axes `down` (unit vector).
    pub fn immersion(&self, depth_m: f64, down: &Vector3<f64>) -> Immersion {
        let g = down[1].hypot(down[2]);
        let (v, mx, ms) = self.moments(depth_m, down[0], g);
        let volume_fraction = (v / self.volume).clamp(0.0, 1.0);
        let cb_shift_m = if v > 0.0 && ms != 0.0 && g > 1e-12 {
            let s = ms / v;
            Vector3::new(mx / v - self.x_centroid, s * down[1] / g, s * down[2] / g)
        } else if v > 0.0 {
            Vector3::new(mx / v - self.x_centroid, 0.0, 0.0)
        } else {
            Vector3::zeros()
        };
        // Each fin as a plate spanning outward from its root along `dir`: its mid-span depth,
        // ramped over half its vertical extent (span and chord projected on the vertical,
        // never less than half the chord so that a level fin does not switch at once).
        let mid = self.fin_root + FIN_SPAN_M / 2.0;
        let dirs = [
            Vector3::new(0.0, -1.0, 0.0), // port stern plane
            Vector3::new(0.0, 1.0, 0.0),  // starboard stern plane
            Vector3::new(0.0, 0.0, -1.0), // upper rudder
            Vector3::new(0.0, 0.0, 1.0),  // lower rudder
        ];
        let mut fins = [1.0; 4];
        for (f, dir) in fins.iter_mut().zip(dirs.iter()) {
            let vertical = down.dot(dir);
            let h = depth_m + down[0] * FIN_X_M + vertical * mid;
            let half = (0.5 * (FIN_SPAN_M * vertical.abs() + FIN_CHORD_M * down[0].abs()))
                .max(FIN_CHORD_M / 2.0);
            *f = smoothstep((h + half) / (2.0 * half));
        }
        let propeller = self.propeller(depth_m, down[0], g);
        Immersion {
            volume_fraction,
            cb_shift_m,
            fins,
            propeller,
        }
    }
}

/// Seabed contact: stiffness (N/m) and damping (N s/m) of the whole hull, spread over its
/// length. About 20 kN/m keeps the give under a millimetre for 20 N of downforce; with the
/// heave mass (m - Z_wdot = 66 kg) it is a 17 rad/s mode, critically damped, well inside an
/// RK4 step of 0.01 s (omega h = 0.17).
pub const SEABED_STIFFNESS_N_PER_M: f64 = 2.0e4;
pub const SEABED_DAMPING_NS_PER_M: f64 = 2300.0;

impl Hull {
    /// Contact force and moment (body axes, N and N m, about the CB) of a flat seabed at
    /// `water_depth_m` on the hull's lowest points, for the CB at `depth_m`, the down axis in
    /// body axes and the body velocities `nu` (m/s, rad/s); `None` clear of the bottom.
    pub fn seabed_contact(
        &self,
        depth_m: f64,
        water_depth_m: f64,
        down: &Vector3<f64>,
        nu: &nalgebra::Vector6<f64>,
    ) -> Option<nalgebra::Vector6<f64>> {
        let g = down[1].hypot(down[2]);
        let (ey, ez) = if g > 1e-12 {
            (down[1] / g, down[2] / g)
        } else {
            (0.0, 0.0)
        };
        let k = SEABED_STIFFNESS_N_PER_M / myring::LENGTH;
        let c = SEABED_DAMPING_NS_PER_M / myring::LENGTH;
        let lin = Vector3::new(nu[0], nu[1], nu[2]);
        let omega = Vector3::new(nu[3], nu[4], nu[5]);
        let mut tau = nalgebra::Vector6::zeros();
        let mut touching = false;
        for i in 0..STATIONS {
            let point = Vector3::new(self.x[i], self.r[i] * ey, self.r[i] * ez);
            let pen = depth_m + down.dot(&point) - water_depth_m;
            if pen <= 0.0 {
                continue;
            }
            touching = true;
            let sink_rate = down.dot(&(lin + omega.cross(&point)));
            // A bottom pushes, never pulls.
            let push = (self.w[i] * (k * pen + c * sink_rate)).max(0.0);
            let force = -push * down;
            let moment = point.cross(&force);
            tau += nalgebra::Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
        }
        touching.then_some(tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_matches_table_lengths() {
        assert!((myring::FORWARD - 0.828).abs() < 1e-3);
        assert!((myring::LENGTH - 1.33).abs() < 5e-3);
        assert!((myring::radius(0.5) - 0.0955).abs() < 1e-12);
        // Continuous at the joints.
        assert!((myring::radius(myring::NOSE - 1e-9) - 0.0955).abs() < 1e-6);
        assert!((myring::radius(myring::FORWARD + 1e-9) - 0.0955).abs() < 1e-6);
    }

    /// The wet and dry shortcuts of `moments` rest on the stations' order and on r_max.
    #[test]
    fn stations_run_from_nose_to_tail_within_r_max() {
        let hull = Hull::myring();
        assert!(hull.x.windows(2).all(|p| p[0] > p[1]));
        assert!(hull.r.iter().all(|&r| r > 0.0 && r <= hull.r_max));
    }

    /// The shortcuts give the station loop's numbers bit for bit, on depths and pitches
    /// around the hull's wet and dry limits.
    #[test]
    fn wet_and_dry_shortcuts_match_the_station_loop() {
        let hull = Hull::myring();
        let r = hull.r_max;
        for depth in [
            -0.8,
            -r - 1e-3,
            -r,
            -r + 1e-9,
            0.0,
            r - 1e-9,
            r,
            r + 1e-3,
            0.8,
        ] {
            for theta in [-0.3f64, -1e-3, 0.0, 1e-3, 0.3] {
                let (down_x, g) = (-theta.sin(), theta.cos());
                let fast = hull.moments(depth, down_x, g);
                let slow = hull.station_sums(depth, down_x, g);
                let bits = |m: (f64, f64, f64)| (m.0.to_bits(), m.1.to_bits(), m.2.to_bits());
                assert_eq!(bits(fast), bits(slow), "depth {depth} m, pitch {theta} rad");
            }
        }
    }

    #[test]
    fn segment_limits() {
        let r = 0.1;
        let full = std::f64::consts::PI * r * r;
        assert_eq!(circle_segment(r, r).0, full);
        assert_eq!(circle_segment(r, -r).0, 0.0);
        assert!((circle_segment(r, 0.0).0 - full / 2.0).abs() < 1e-15);
        // Centroid of a half disc: 4 r / (3 pi).
        let (a, m) = circle_segment(r, 0.0);
        assert!((m / a - 4.0 * r / (3.0 * std::f64::consts::PI)).abs() < 1e-12);
    }
}
