//! A mission from launch to recovery (MODEL.md 12, issue 11) in the library's closed loop, at
//! two control periods: it starts floating at rest at the surface, dives, flies a short
//! survey, climbs and ends floating at rest where Archimedes puts it; never above the sea, the
//! propeller never out of the water, no fin limit cycle, and mission_complete only on
//! surfacing.

use auv_fmu::float::float_equilibrium;
use auv_fmu::hull::{myring, PROPELLER_RADIUS_M};
use auv_fmu::mission::{start, MissionConfig, Phase, Profile};
use auv_fmu::{Plant, VehicleParams};

/// Distance of the propeller disc behind the CB, m.
const PROP_ARM_M: f64 = myring::LENGTH - myring::CB_FROM_NOSE;

struct Record {
    t: f64,
    z: f64,
    theta: f64,
    phi: f64,
    w_r: f64,
    u_r: f64,
    yaw_rate: f64,
    immersed: f64,
    fins: [f64; 4],
    phase: Phase,
    complete: bool,
    /// The autopilot's depth and cross-track integrators after the sample, m s.
    integrators: [f64; 2],
}

fn fly(control_dt: f64) -> (Vec<Record>, f64) {
    let mut cfg = MissionConfig {
        profile: Profile::LaunchToRecovery,
        control_dt,
        ..MissionConfig::default()
    };
    cfg.survey.legs = 2;
    cfg.survey.leg_length = 100.0;
    cfg.survey.depth = 10.0;
    let mut cl = start(&cfg, 0.0).unwrap();
    let mut rows = Vec::new();
    let mut complete_at = None;
    while cl.sim.time() < 1000.0 {
        let (y, s) = cl.sample().unwrap();
        let c = s.commands;
        rows.push(Record {
            t: cl.sim.time(),
            z: y.position[2],
            theta: y.euler[1],
            phi: y.euler[0],
            w_r: y.nu_r[2],
            u_r: y.nu_r[0],
            yaw_rate: y.nu_r[5],
            immersed: cl.sim.immersion().volume_fraction,
            fins: [c.delta_s1, c.delta_s2, c.delta_r1, c.delta_r2],
            phase: cl.guided.phase,
            complete: s.complete,
            integrators: {
                let st = cl.guided.ap.loop_state();
                [st.int_z, st.int_y]
            },
        });
        if s.complete && complete_at.is_none() {
            complete_at = Some(cl.sim.time());
        }
        // Coast for 300 s after recovery: the vehicle must come to rest afloat.
        if complete_at.is_some_and(|t| cl.sim.time() >= t + 300.0) {
            break;
        }
        cl.advance(control_dt).unwrap();
    }
    (rows, complete_at.expect("the mission completes"))
}

#[test]
fn a_mission_from_the_surface_ends_floating_at_the_surface() {
    let float = float_equilibrium(&Plant::new(VehicleParams::default()).unwrap()).unwrap();
    let p = VehicleParams::default();
    for dt in [0.05, 0.1] {
        let (rows, complete_at) = fly(dt);
        let first = &rows[0];
        assert_eq!(first.phase, Phase::Launch);
        assert!(
            (first.z - float.depth).abs() < 1e-12,
            "starts at {}",
            first.z
        );
        // The mission passed through every phase, in order, and completed on surfacing.
        let phases: Vec<Phase> = rows.iter().fold(vec![], |mut v, r| {
            if v.last() != Some(&r.phase) {
                v.push(r.phase);
            }
            v
        });
        assert_eq!(
            phases,
            [Phase::Launch, Phase::Survey, Phase::Climb, Phase::Recovered],
            "dt {dt}"
        );
        // No wind-up while surfaced: the integrators do not move while any part of the
        // vehicle is out of the water (the whole launch, and after recovery).
        let mut surfaced = 0;
        for w in rows.windows(2) {
            if w[1].immersed < 1.0 {
                surfaced += 1;
                assert_eq!(w[1].integrators, w[0].integrators, "t {} dt {dt}", w[1].t);
            }
        }
        assert!(surfaced > 100, "{surfaced} surfaced samples");
        let k = rows.iter().position(|r| r.complete).unwrap();
        assert!(rows[..k].iter().all(|r| !r.complete));
        assert!(rows[k].immersed < 1.0 && rows[k - 1].phase == Phase::Climb);
        let deepest = rows.iter().fold(0.0f64, |m, r| m.max(r.z));
        assert!((deepest - 10.0).abs() < 0.2, "deepest {deepest}");
        // Never above the sea: the hull always mostly in the water (floating: W/B = 0.989),
        // and the propeller disc always covered (its top under the water plane).
        let min_immersed = rows.iter().fold(1.0f64, |m, r| m.min(r.immersed));
        let min_cover = rows
            .iter()
            .map(|r| r.z + PROP_ARM_M * r.theta.sin() - PROPELLER_RADIUS_M)
            .fold(f64::INFINITY, f64::min);
        // Roll, and fin activity on the straight at depth (no limit cycle): fin peak-to-peak
        // over the second leg once settled (at depth, not turning, 10 s after the turn).
        let max_phi = rows.iter().fold(0.0f64, |m, r| m.max(r.phi.abs()));
        let leg: Vec<&Record> = rows
            .iter()
            .filter(|r| r.phase == Phase::Survey && (r.z - 10.0).abs() < 0.02)
            .collect();
        let turn_end = leg
            .iter()
            .rev()
            .find(|r| r.yaw_rate.abs() > 0.01)
            .map(|r| r.t)
            .unwrap();
        let leg: Vec<&Record> = leg.into_iter().filter(|r| r.t > turn_end + 10.0).collect();
        let ptp = (0..4)
            .map(|i| {
                let (lo, hi) = leg
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
                        (a.min(r.fins[i]), b.max(r.fins[i]))
                    });
                hi - lo
            })
            .fold(0.0f64, f64::max);
        // At rest afloat at the end, where the float equilibrium is.
        let last = rows.last().unwrap();
        println!(
            "dt {dt} s: complete at {complete_at:.1} s; min immersed {min_immersed:.4}, min propeller cover {min_cover:.4} m, \
             max |phi| {:.2} deg, fin peak-to-peak on the leg {:.4} deg ({} samples); end z {:.5} m (float {:.5}), \
             theta {:.4} deg, u_r {:.3} m/s, w_r {:.2e} m/s",
            max_phi.to_degrees(),
            ptp.to_degrees(),
            leg.len(),
            last.z,
            float.depth,
            last.theta.to_degrees(),
            last.u_r,
            last.w_r
        );
        assert!(min_immersed > p.weight() / p.B - 0.01, "{min_immersed}");
        assert!(min_cover > 0.0, "propeller out of the water: {min_cover}");
        assert!(max_phi < 3f64.to_radians(), "roll {max_phi}");
        assert!(
            leg.len() > 100 && ptp < 0.05f64.to_radians(),
            "fins ptp {ptp}"
        );
        assert!((last.z - float.depth).abs() < 2e-3, "end depth {}", last.z);
        assert!((last.theta - float.theta).abs() < 1f64.to_radians());
        assert!(last.w_r.abs() < 1e-3 && last.u_r.abs() < 0.2);
    }
}
