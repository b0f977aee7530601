//! A whole mission from launch to recovery (MODEL.md 12), recorded every control step and
//! continued past recovery, as CSV on standard output:
//! `cargo run --release --example launch_to_recovery -- [legs] [leg_length_m] [depth_m] [control_dt_s]`.

use auv_fmu::mission::{start, MissionConfig, Phase, Profile};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let mut cfg = MissionConfig {
        profile: Profile::LaunchToRecovery,
        ..MissionConfig::default()
    };
    if let Some(&legs) = args.first() {
        cfg.survey.legs = legs as usize;
    }
    if let Some(&l) = args.get(1) {
        cfg.survey.leg_length = l;
    }
    if let Some(&d) = args.get(2) {
        cfg.survey.depth = d;
    }
    if let Some(&dt) = args.get(3) {
        cfg.control_dt = dt;
    }
    let mut cl = start(&cfg, 0.0)?;
    println!(
        "t,x,y,z,phi,theta,psi,u_r,w_r,p,q,r,n,ds1,ds2,dr1,dr2,theta_ref,immersed,phase,complete"
    );
    let mut after = None;
    while cl.sim.time() < 4000.0 {
        let (y, s) = cl.sample()?;
        let c = s.commands;
        let wet = cl.sim.immersion().volume_fraction;
        println!(
            "{:.3},{:.4},{:.4},{:.5},{:.6},{:.6},{:.6},{:.5},{:.5},{:.6},{:.6},{:.6},{:.2},{:.6},{:.6},{:.6},{:.6},{:.6},{:.5},{},{}",
            cl.sim.time(), y.position[0], y.position[1], y.position[2], y.euler[0], y.euler[1],
            y.euler[2], y.nu_r[0], y.nu_r[2], y.nu_r[3], y.nu_r[4], y.nu_r[5], c.n_rpm,
            c.delta_s1, c.delta_s2, c.delta_r1, c.delta_r2, cl.guided.ap.theta_ref(), wet,
            cl.guided.phase as u8, u8::from(s.complete)
        );
        if s.complete && after.is_none() {
            after = Some(cl.sim.time());
        }
        if after.is_some_and(|t| cl.sim.time() > t + 120.0) {
            break;
        }
        if cl.guided.phase == Phase::Recovered && after.is_none() {
            unreachable!("complete is set on recovery");
        }
        cl.advance(cfg.control_dt)?;
    }
    Ok(())
}
