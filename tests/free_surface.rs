//! The free surface (MODEL.md 12) against first principles: the float equilibrium from
//! Archimedes, the deep-water terminal ascent speed, continuity of the buoyancy across the
//! surface, the immersion factors at their ends, and the deep-water model unchanged bit for bit.

mod common;

use std::f64::consts::PI;

use auv_fmu::dynamics::down_in_body;
use auv_fmu::hull::myring;
use auv_fmu::kinematics::{euler_from_quaternion, rotation_from_quaternion, rotation_zyx};
use auv_fmu::{Controls, InitialCondition, Plant, State, VehicleParams};
use common::*;
use nalgebra::{Vector3, Vector4, Vector6};

fn surface_on() -> Plant {
    Plant::new(VehicleParams {
        free_surface: 1.0,
        ..VehicleParams::default()
    })
    .unwrap()
}

fn surface_off() -> Plant {
    Plant::new(VehicleParams {
        free_surface: 0.0,
        ..VehicleParams::default()
    })
    .unwrap()
}

/// Submerged area of a disc of radius r whose centre is `d` under the cut (written here
/// independently of the library: A = r^2 acos(-d/r) + d sqrt(r^2 - d^2)).
fn segment(r: f64, d: f64) -> f64 {
    if d >= r {
        PI * r * r
    } else if d <= -r {
        0.0
    } else {
        r * r * (-d / r).acos() + d * (r * r - d * d).sqrt()
    }
}

/// Submerged volume (m^3) and its x moment (m^4, about the paper's CB) of the Myring hull at
/// CB depth z (m) and pitch theta (rad), roll 0, by a fine midpoint rule (independent of the
/// library's 56 stations).
fn submerged(z: f64, theta: f64) -> (f64, f64) {
    let n = 40_000;
    let h = myring::LENGTH / f64::from(n);
    let (mut v, mut mx) = (0.0, 0.0);
    for k in 0..n {
        let s = (f64::from(k) + 0.5) * h;
        let x = myring::CB_FROM_NOSE - s;
        // Depth of the section centre: z - x sin(theta); in-section gradient cos(theta).
        let d = (z - x * theta.sin()) / theta.cos();
        let a = segment(myring::radius(s), d) * h;
        v += a;
        mx += a * x;
    }
    (v, mx)
}

/// The level float depth from Archimedes: V_sub(z) / V_hull = W / B, by bisection.
fn level_float_depth() -> f64 {
    let p = VehicleParams::default();
    let target = p.weight() / p.B;
    let full = submerged(1.0, 0.0).0;
    let (mut lo, mut hi) = (-0.1, 0.1);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if submerged(mid, 0.0).0 / full < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn at_rest(z: f64) -> State {
    InitialCondition {
        position: [0.0, 0.0, z],
        ..InitialCondition::default()
    }
    .to_state()
}

fn euler(s: &State) -> (f64, f64, f64) {
    euler_from_quaternion(&Vector4::new(s[3], s[4], s[5], s[6]))
}

#[test]
fn hull_volume_is_the_myring_integral() {
    let plant = surface_on();
    let fine = submerged(1.0, 0.0).0;
    let hull = plant.hull().volume();
    println!(
        "hull volume: fine {fine:.6} m^3, 56 stations {hull:.6} m^3, centroid {:.5} m forward of the CB",
        plant.hull().x_centroid()
    );
    // MODEL.md 12: ~0.0316 m^3 (rho g V ~ 320 N).
    assert!((fine - 0.0316).abs() < 2e-4, "fine volume {fine} m^3");
    assert!(
        (hull - fine).abs() < 1e-3 * fine,
        "station volume {hull} vs fine {fine}"
    );
}

#[test]
fn level_float_depth_from_archimedes() {
    let z = level_float_depth();
    // MODEL.md 12: centreline ~0.087 m deep, ~8 mm of hull above water.
    let freeboard = myring::D / 2.0 - z;
    println!("level float depth {z:.5} m, freeboard {freeboard:.5} m");
    assert!((z - 0.087).abs() < 1.5e-3, "float depth {z}");
    assert!((freeboard - 0.008).abs() < 1.5e-3, "freeboard {freeboard}");
    // A plain cylinder of the same radius floats at 0.089 m (MODEL.md 12): the tapered ends
    // float the Myring hull a little higher.
    let p = VehicleParams::default();
    let r = myring::D / 2.0;
    let (mut lo, mut hi) = (-r, r);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if segment(r, mid) / (PI * r * r) < p.weight() / p.B {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    println!("cylinder float depth {lo:.5} m");
    assert!((lo - 0.089).abs() < 1e-3 && lo > z);
}

/// Released at rest at the surface with no thrust, the vehicle settles where Archimedes puts
/// it: weight = B V_sub / V_hull and the submerged centroid under the CG.
#[test]
fn released_at_the_surface_it_floats_at_the_archimedes_draft() {
    let plant = surface_on();
    let p = plant.params().clone();
    let mut sim = simulator(plant, rk4(0.01), at_rest(0.0));
    sim.advance(600.0).unwrap();
    // Only quadratic drag damps the float (no wave radiation, MODEL.md 12): the last small
    // oscillation is averaged out over the next 100 s.
    let (mut z, mut theta, mut phi_max, mut speed_max) = (0.0, 0.0, 0.0f64, 0.0f64);
    let n = 10_000;
    for _ in 0..n {
        sim.advance(0.01).unwrap();
        let s = *sim.state();
        let (phi, th, _) = euler(&s);
        z += s[2] / f64::from(n);
        theta += th / f64::from(n);
        phi_max = phi_max.max(phi.abs());
        speed_max = speed_max.max(s.fixed_rows::<6>(7).norm());
    }
    println!(
        "float: z {z:.5} m, theta {theta:.5} rad, |phi| <= {phi_max:.2e}, |nu| <= {speed_max:.2e}"
    );
    assert!(speed_max < 0.05, "still moving: {speed_max}");
    assert!(phi_max < 1e-9, "rolled: {phi_max}");
    // Vertical balance at the simulated pose, from the independent integral.
    let (v, mx) = submerged(z, theta);
    let full = submerged(1.0, 0.0).0;
    let frac = v / full;
    assert!(
        (frac - p.weight() / p.B).abs() < 2e-3,
        "V_sub/V_hull {frac} vs W/B {}",
        p.weight() / p.B
    );
    // Pitch balance: the submerged centroid lies on the vertical through the CG.
    let x_c_full = submerged(1.0, 0.0).1 / full;
    let x_c = mx / v - x_c_full;
    // Horizontal lever of the buoyancy vs that of the weight (CG at z_g below the CB).
    let lever_b = x_c * theta.cos();
    let lever_w = -p.z_g * theta.sin();
    assert!(
        (lever_b - lever_w).abs() < 2e-3,
        "buoyancy lever {lever_b} vs weight lever {lever_w}"
    );
    // And near the level draft: the pitch is small.
    assert!(theta.abs() < 0.05, "pitch {theta}");
    assert!((z - level_float_depth()).abs() < 0.01, "depth {z}");
}

/// From 60 m at rest with no thrust: the deep-water terminal speed is sqrt((B - W)/|Z_ww|)
/// (heave drag balancing the net buoyancy), and the ascent ends floating, never leaving the
/// water beyond the overshoot the kinetic energy allows.
#[test]
fn ascent_from_60_m_ends_floating_without_jumping_out() {
    let plant = surface_on();
    let p = plant.params().clone();
    let terminal = ((p.B - p.weight()) / p.Z_ww.abs()).sqrt();
    let mut sim = simulator(plant, rk4(0.01), at_rest(60.0));
    let r = myring::D / 2.0;
    let mut top_min = f64::INFINITY;
    let mut speed_at_30 = None;
    for _ in 0..90_000 {
        sim.advance(0.01).unwrap();
        let s = sim.state();
        let (_, theta, _) = euler(s);
        let rot = rotation_zyx(0.0, theta, 0.0);
        let z_rate = (rot * s.fixed_rows::<3>(7)).z;
        if speed_at_30.is_none() && s[2] < 30.0 {
            speed_at_30 = Some(-z_rate);
        }
        top_min = top_min.min(s[2] - r);
    }
    let w30 = speed_at_30.expect("passed 30 m");
    println!("terminal ascent {w30:.5} m/s vs sqrt((B-W)/|Z_ww|) = {terminal:.5} m/s");
    assert!((w30 - terminal).abs() < 0.01 * terminal);
    let s = *sim.state();
    let z_float = level_float_depth();
    let freeboard = r - z_float;
    println!(
        "after 900 s: z {:.5} m (float {z_float:.5}); highest hull top {:.4} m above water",
        s[2], -top_min
    );
    assert!((s[2] - z_float).abs() < 0.01, "ends at z = {}", s[2]);
    // Overshoot bound from energy: drag only takes energy away, and the vehicle reaches the
    // float depth at most at the terminal speed, so the work of the lost buoyancy above the
    // float depth, integral of (W - B V_sub(z)/V_hull) dz (level hull), cannot exceed the
    // heave kinetic energy 1/2 (m - Z_wdot) w^2.
    let energy = 0.5 * (p.m - p.Z_wdot) * terminal * terminal;
    let full = submerged(1.0, 0.0).0;
    let (mut work, mut z, dz) = (0.0, z_float, 1e-5);
    while work < energy {
        work += (p.weight() - p.B * submerged(z - 0.5 * dz, 0.0).0 / full) * dz;
        z -= dz;
    }
    let bound = r - z;
    println!("energy bound on the hull top: {bound:.4} m above water (freeboard {freeboard:.4})");
    assert!(
        -top_min < bound,
        "hull top {} m above water, bound {bound}",
        -top_min
    );
    assert!(-top_min < myring::D, "the hull left the water");
}

/// Heave force as a function of depth across the surface: continuous (no jump), and equal
/// bit for bit to the deep-water model wherever the vehicle is submerged.
#[test]
fn buoyancy_is_continuous_across_the_surface() {
    let plant = surface_on();
    let off = surface_off();
    for theta in [0.0f64, 0.2, -0.4] {
        for phi in [0.0f64, 0.5] {
            let down = down_in_body(&rotation_zyx(phi, theta, 0.0));
            let nu = Vector6::zeros();
            let c = Controls::default();
            let mut prev: Option<f64> = None;
            let mut z = 1.0;
            while z > -0.3 {
                let frac = plant.immersion(z, &down).volume_fraction;
                if let Some(prev) = prev {
                    // |dV/dz| <= the largest waterplane, d L: 1e-4 m moves at most d L 1e-4.
                    let bound =
                        myring::D * myring::LENGTH / plant.hull().volume() * 1e-4 / theta.cos();
                    assert!(
                        (frac - prev).abs() <= bound * 1.01,
                        "jump {} at z {z} theta {theta} phi {phi}",
                        frac - prev
                    );
                }
                prev = Some(frac);
                let a = plant.acceleration_at_depth(z, &nu, &down, &c);
                let a_off = off.acceleration_at_depth(z, &nu, &down, &c);
                if frac == 1.0 {
                    assert_eq!(a, a_off, "submerged at z {z} but the model differs");
                }
                z -= 1e-4;
            }
            assert_eq!(prev, Some(0.0), "out of the water at z = -0.3 m");
        }
    }
}

#[test]
fn immersion_factors_are_zero_in_the_air_and_one_under_water() {
    let plant = surface_on();
    let level = Vector3::new(0.0, 0.0, 1.0);
    let deep = plant.hull().immersion(0.8, &level);
    assert_eq!(deep.volume_fraction, 1.0);
    assert_eq!(deep.fins, [1.0; 4]);
    assert_eq!(deep.propeller, 1.0);
    assert_eq!(deep.cb_shift_m, Vector3::zeros());
    let air = plant.hull().immersion(-0.8, &level);
    assert_eq!(air.volume_fraction, 0.0);
    assert_eq!(air.fins, [0.0; 4]);
    assert_eq!(air.propeller, 0.0);
    // Axis on the surface: half the hull and half the disc, level stern planes half in (by
    // symmetry of the ramp), the upper rudder out, the lower one in.
    let half = plant.hull().immersion(0.0, &level);
    assert!((half.volume_fraction - 0.5).abs() < 1e-12);
    assert!((half.propeller - 0.5).abs() < 1e-12);
    assert!((half.fins[0] - 0.5).abs() < 1e-12 && (half.fins[1] - 0.5).abs() < 1e-12);
    assert_eq!(half.fins[2], 0.0);
    assert_eq!(half.fins[3], 1.0);
    // Buoyancy acts at the centroid of the lower half: 4 r / (3 pi) below the axis for a
    // cylinder; the tapered ends move it a little less far.
    let r = myring::D / 2.0;
    let z_cyl = 4.0 * r / (3.0 * PI);
    assert!(half.cb_shift_m.z > 0.8 * z_cyl && half.cb_shift_m.z <= z_cyl);
}

/// A deep-water run (4 kn trim at 20 m, a rudder and stern-plane step) is the same with the
/// free surface on and off, bit for bit.
#[test]
fn deep_water_runs_are_bit_identical_with_the_surface_on() {
    let on = surface_on();
    let off = surface_off();
    let trim = trim_4kn(&on);
    assert_eq!(trim, trim_4kn(&off));
    for depth in [20.0, 0.5] {
        let start = trim.state([0.0, 0.0, depth], 0.0);
        let mut a = simulator(on.clone(), rk4(0.01), start);
        let mut b = simulator(off.clone(), rk4(0.01), start);
        let mut c = trim.controls();
        c.delta_r1 += 0.05;
        c.delta_r2 += 0.05;
        c.delta_s1 += 0.01;
        a.set_controls(c);
        b.set_controls(c);
        let mut steps = 0;
        for _ in 0..3000 {
            steps += 1;
            a.advance(0.01).unwrap();
            b.advance(0.01).unwrap();
            let (sa, sb) = (a.state(), b.state());
            for i in 0..13 {
                assert_eq!(sa[i].to_bits(), sb[i].to_bits(), "state {i} at {depth} m");
            }
            let down = down_in_body(&rotation_from_quaternion(&Vector4::new(
                sa[3], sa[4], sa[5], sa[6],
            )));
            // 3 cm of margin for the step's stages (|z'| < 3 m/s).
            if !on.immersion(sa[2] - 0.03, &down).is_full() {
                assert!(depth < 1.0, "broke the surface from 20 m");
                break;
            }
        }
        // Near the surface the run went through the hull's immersion test for a while.
        assert!(steps > 200, "{steps} steps at {depth} m");
    }
}

/// A vehicle 20 N heavy sinks onto a seabed at 30 m and rests there: the spring gives
/// (W - B) / k under the hull, never more, and the altitude output reads that give.
#[test]
fn a_heavy_vehicle_rests_on_the_seabed_without_going_through() {
    let p = VehicleParams::default();
    let heavy = VehicleParams {
        B: p.weight() - 20.0,
        water_depth: 30.0,
        ..p
    };
    let plant = Plant::new(heavy).unwrap();
    let mut sim = simulator(plant.clone(), rk4(0.01), at_rest(25.0));
    let r = myring::D / 2.0;
    let mut deepest: f64 = 0.0;
    let (mut z_lo, mut z_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..30_000 {
        sim.advance(0.01).unwrap();
        let z = sim.state()[2];
        deepest = deepest.max(z + r);
        if k >= 29_000 {
            (z_lo, z_hi) = (z_lo.min(z), z_hi.max(z));
        }
    }
    let s = *sim.state();
    // The spring is spread over the length; the cylinder (b of table tpara) carries the load.
    let k_cyl = auv_fmu::hull::SEABED_STIFFNESS_N_PER_M * myring::B / myring::LENGTH;
    let give = 20.0 / k_cyl;
    let (_, theta, _) = euler(&s);
    println!(
        "resting: z {:.5} m, theta {theta:.2e}, altitude {:.5} m, deepest bottom {deepest:.5} m, give {give:.5}",
        s[2],
        plant.altitude(s[2])
    );
    // At rest vertically (the bottom has no friction: the slight pitch of the resting hull
    // lets it slide slowly forward or aft, which is not asserted here).
    println!(
        "z over the last 10 s within {:.2e} m, u_r {:.3} m/s",
        z_hi - z_lo,
        s[7]
    );
    assert!(z_hi - z_lo < 1e-4, "still bouncing");
    // The level hull's bottom at 30 m + give (cylinder part carries the load).
    assert!(
        (plant.altitude(s[2]) + give).abs() < 0.3 * give,
        "altitude {}",
        plant.altitude(s[2])
    );
    // The landing at the sinking speed gives a few mm more, once.
    assert!(
        deepest - 30.0 < 0.01,
        "went {} m into the seabed",
        deepest - 30.0
    );
    let down = down_in_body(&rotation_from_quaternion(&Vector4::new(
        s[3], s[4], s[5], s[6],
    )));
    assert!(plant.touches_seabed(s[2], &down));
    assert!(!plant.touches_seabed(20.0, &down));
}

/// The tests that start deep (tests/common::DEEP_M) stand for the runs that started at z = 0
/// before the surface was on by default: z enters the model only through the surface and the
/// seabed, so a surface-off run from 0 m and a surface-on run from 50 m are the same run,
/// every state but z bit for bit and z shifted by 50 m to round-off.
#[test]
fn a_deep_start_is_the_old_surface_free_run_shifted_in_depth() {
    let on = surface_on();
    let off = surface_off();
    let trim = trim_4kn(&on);
    let mut a = simulator(on, rk4(0.01), trim.state([0.0, 0.0, DEEP_M], 0.0));
    let mut b = simulator(off, rk4(0.01), trim.state([0.0; 3], 0.0));
    let mut c = trim.controls();
    c.delta_r1 += 10f64.to_radians();
    c.delta_r2 += 10f64.to_radians();
    c.delta_s1 += 5f64.to_radians();
    c.n_rpm = 1800.0;
    a.set_controls(c);
    b.set_controls(c);
    let mut dz_max: f64 = 0.0;
    for _ in 0..2000 {
        a.advance(0.01).unwrap();
        b.advance(0.01).unwrap();
        let (sa, sb) = (a.state(), b.state());
        for i in (0..13).filter(|&i| i != 2) {
            assert_eq!(sa[i].to_bits(), sb[i].to_bits(), "state {i}");
        }
        dz_max = dz_max.max((sa[2] - DEEP_M - sb[2]).abs());
    }
    println!("z - 50 m vs the surface-free run from 0 m: max difference {dz_max:.2e} m");
    assert!(dz_max <= 1e-12, "{dz_max}");
}

/// Submerged volume (m^3) and the submerged centroid in body axes (x from the hull's centroid,
/// z from the axis), from the fine midpoint rule of [`submerged`] with each segment's first
/// moment (2/3 h^3 about the centre, h the half chord at the cut).
fn submerged_centroid(z: f64, theta: f64) -> (f64, f64, f64) {
    let n = 8_000;
    let h = myring::LENGTH / f64::from(n);
    let full = submerged(1.0, 0.0);
    let x_full = full.1 / full.0;
    let (mut v, mut mx, mut mz) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let s = (f64::from(k) + 0.5) * h;
        let x = myring::CB_FROM_NOSE - s;
        let r = myring::radius(s);
        let d = (z - x * theta.sin()) / theta.cos();
        let a = segment(r, d) * h;
        let half_chord = if d.abs() < r {
            (r * r - d * d).sqrt()
        } else {
            0.0
        };
        v += a;
        mx += a * x;
        mz += 2.0 / 3.0 * half_chord.powi(3) * h;
    }
    (v / full.0, mx / v - x_full, mz / v)
}

/// The float at rest from first principles, independently of the library: the depth where
/// V_sub / V_hull = W / B at each pitch (bisection), and the pitch where the submerged
/// centroid lies on the vertical through the CG (bisection on the horizontal lever).
fn analytic_float() -> (f64, f64) {
    let p = VehicleParams::default();
    let target = p.weight() / p.B;
    let depth_at = |theta: f64| {
        let (mut lo, mut hi) = (-0.1, 0.2);
        for _ in 0..45 {
            let mid = 0.5 * (lo + hi);
            if submerged_centroid(mid, theta).0 < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    // Buoyancy lever minus weight lever, north of the CB (NED x), at the float depth.
    let lever = |theta: f64| {
        let (_, xc, zc) = submerged_centroid(depth_at(theta), theta);
        (xc * theta.cos() + zc * theta.sin()) - (p.x_g * theta.cos() + p.z_g * theta.sin())
    };
    let (mut lo, mut hi) = (-0.1f64, 0.1f64);
    let f_lo = lever(lo);
    assert!(f_lo * lever(hi) < 0.0, "pitch not bracketed");
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if lever(mid) * f_lo > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let theta = 0.5 * (lo + hi);
    (depth_at(theta), theta)
}

/// The library's float (where missions start and end) against the analytic float; released
/// there at rest, the vehicle stays put: no transient.
#[test]
fn the_float_equilibrium_is_archimedes_and_a_release_there_stays_put() {
    let plant = surface_on();
    let f = auv_fmu::float::float_equilibrium(&plant).unwrap();
    let (z, theta) = analytic_float();
    println!(
        "float: library z {:.5} m theta {:.5} rad (residual {:.1e}); analytic z {z:.5} m theta {theta:.5} rad",
        f.depth, f.theta, f.residual
    );
    // 56 stations against the fine integral: the volume agrees to 6e-5 (hull test), i.e.
    // well under a millimetre of draft; the pitch to a milliradian.
    assert!((f.depth - z).abs() < 5e-4, "depth {} vs {z}", f.depth);
    assert!(
        (f.theta - theta).abs() < 1e-3,
        "pitch {} vs {theta}",
        f.theta
    );
    let p = plant.params().clone();
    assert!((f.immersed_fraction - p.weight() / p.B).abs() < 1e-9);
    let mut sim = simulator(plant, rk4(0.01), f.state(0.0, 0.0, 0.0));
    let mut drift: f64 = 0.0;
    for _ in 0..600 {
        sim.advance(0.1).unwrap();
        let s = sim.state();
        let (_, th, _) = euler(s);
        drift = drift.max((s[2] - f.depth).abs()).max((th - f.theta).abs());
    }
    println!("released at the float: largest drift over 60 s {drift:.2e} (m, rad)");
    assert!(drift < 1e-6, "drifted {drift}");
    // A vehicle that sinks or a sea without a top has no float.
    let heavy = Plant::new(VehicleParams {
        B: p.weight() - 1.0,
        ..p.clone()
    })
    .unwrap();
    assert!(auv_fmu::float::float_equilibrium(&heavy).is_err());
    assert!(auv_fmu::float::float_equilibrium(&surface_off()).is_err());
}
