//! The closed loop's actuator signals at the three instants where a user saw a transient
//! (issue 13's session 7): the first samples of a launch from rest, the launch's hand-over of
//! the propeller to the speed loop, and the first turn's entry. Each through `ClosedLoop`
//! (guidance + autopilot + plant), both couplings (in-process and a Jacobi master's one-sample
//! delay), at the designed and the largest sample time.

use auv_fmu::control::Gains;
use auv_fmu::mission::{start, ClosedLoop, Coupling, MissionConfig, Phase, Profile, LAUNCH_RAMP_S};
use auv_fmu::Controls;

const COUPLINGS: [Coupling; 2] = [Coupling::Direct, Coupling::Delayed];
const STEPS: [f64; 2] = [0.05, 0.1];

struct Row {
    t: f64,
    c: Controls,
    phase: Phase,
    segment: usize,
}

fn fly(profile: Profile, coupling: Coupling, dt: f64, until: f64) -> (ClosedLoop, Vec<Row>) {
    let cfg = MissionConfig {
        profile,
        coupling,
        control_dt: dt,
        ..MissionConfig::default()
    };
    let mut cl = start(&cfg, 0.0).unwrap();
    let mut rows = Vec::new();
    while cl.sim.time() < until {
        let t = cl.sim.time();
        let (_, s) = cl.sample().unwrap();
        rows.push(Row {
            t,
            c: s.commands,
            phase: cl.guided.phase,
            segment: cl.guided.follower.active_segment(),
        });
        cl.advance(dt).unwrap();
    }
    (cl, rows)
}

fn fins(c: &Controls) -> [f64; 4] {
    [c.delta_s1, c.delta_s2, c.delta_r1, c.delta_r2]
}

/// At rest the measurements barely change from sample to sample (the propeller's soft start
/// moves the attitude by < 1e-4 rad per sample), so through loop gains of order 1 rad/rad the
/// fins may move by about 1e-4 rad per sample: a reversal (consecutive changes of opposite
/// sign) larger than 2e-3 rad, twenty times that, is the controller's own dynamics, not the
/// vehicle's. Before the fix the stern planes reversed by 0.063 then 0.025 rad.
const REST_REVERSAL_RAD: f64 = 2e-3;

#[test]
fn fins_do_not_alternate_at_a_launch_from_rest() {
    for coupling in COUPLINGS {
        for dt in STEPS {
            let (_, rows) = fly(Profile::LaunchToRecovery, coupling, dt, 3.0);
            let mut largest: f64 = 0.0;
            for fin in 0..4 {
                let f: Vec<f64> = rows.iter().map(|r| fins(&r.c)[fin]).collect();
                for w in f.windows(3) {
                    let (d0, d1) = (w[1] - w[0], w[2] - w[1]);
                    if d0 * d1 < 0.0 {
                        largest = largest.max(d0.abs().min(d1.abs()));
                    }
                }
                for (k, w) in f.windows(3).enumerate() {
                    let (d0, d1) = (w[1] - w[0], w[2] - w[1]);
                    assert!(
                        d0 * d1 >= 0.0 || d0.abs().min(d1.abs()) <= REST_REVERSAL_RAD,
                        "{coupling:?} dt {dt}: fin {fin} reverses by {d0:+.4} then {d1:+.4} rad \
                         at t = {:.2} s",
                        rows[k + 1].t
                    );
                }
            }
            eprintln!("{coupling:?} dt {dt}: largest fin reversal at rest {largest:.2e} rad");
        }
    }
}

#[test]
fn the_propeller_hands_over_to_the_speed_loop_without_a_step() {
    for coupling in COUPLINGS {
        for dt in STEPS {
            let (mut cl, rows) = fly(Profile::LaunchToRecovery, coupling, dt, 45.0);
            let n_trim = cl.guided.ap.n_trim().unwrap();
            // The soft start moves n by n_trim dt / LAUNCH_RAMP_S per sample: the hand-over
            // must not move it faster (before the fix: +191 rpm in one sample, 27 times that).
            let ramp_step = n_trim * dt / LAUNCH_RAMP_S;
            let handover = rows
                .iter()
                .position(|r| r.phase == Phase::Survey)
                .expect("the launch ends");
            assert!(rows[handover].t > LAUNCH_RAMP_S, "{}", rows[handover].t);
            let mut largest: f64 = 0.0;
            for w in rows.windows(2) {
                largest = largest.max((w[1].c.n_rpm - w[0].c.n_rpm).abs());
            }
            let after = rows[handover - 1..]
                .windows(2)
                .map(|w| (w[1].c.n_rpm - w[0].c.n_rpm).abs())
                .fold(0.0f64, f64::max);
            eprintln!(
                "{coupling:?} dt {dt}: hand-over at {:.2} s, largest n step {largest:.2} rpm \
                 ({after:.2} from the hand-over on), ramp step {ramp_step:.2}",
                rows[handover].t
            );
            assert!(
                largest <= ramp_step * (1.0 + 1e-9),
                "{coupling:?} dt {dt}: n moves by {largest:.2} rpm in one sample, the ramp by \
                 {ramp_step:.2}"
            );
            // The speed loop has taken over: 20 s after the hand-over n is within 2 % of the
            // trim speed's rpm (it was at 1.15 n_trim at the hand-over's step).
            let late = rows.last().unwrap();
            assert!(late.t > rows[handover].t + 20.0);
            assert!(
                (late.c.n_rpm - n_trim).abs() < 0.02 * n_trim,
                "{coupling:?} dt {dt}: n {} at {} s, n_trim {n_trim}",
                late.c.n_rpm,
                late.t
            );
        }
    }
}

#[test]
fn rudders_enter_the_first_turn_without_a_kick() {
    let cfg = MissionConfig::default();
    let g = Gains::default();
    // The turn needs, in all, the rudder feed-forward K_rff V / R (docs/autopilot-design.md 4):
    // a rudder moving by more than that in one sample kicks (before the fix: 0.15 rad, six
    // times it, then alternating).
    let turn_step = g.k_rff * cfg.survey.speed / (cfg.survey.spacing / 2.0);
    for coupling in COUPLINGS {
        for dt in STEPS {
            let (_, rows) = fly(Profile::Survey, coupling, dt, 115.0);
            let entry = rows
                .iter()
                .position(|r| r.segment == 1)
                .expect("the first turn starts");
            let window = &rows[entry - 40..];
            assert!(window.last().unwrap().t > rows[entry].t + 10.0);
            let largest = window
                .windows(2)
                .flat_map(|w| (2..4).map(move |f| (fins(&w[1].c)[f] - fins(&w[0].c)[f]).abs()))
                .fold(0.0f64, f64::max);
            eprintln!(
                "{coupling:?} dt {dt}: turn entry at {:.2} s, largest rudder step {largest:.4} \
                 rad, bound {turn_step:.4}",
                rows[entry].t
            );
            for fin in 2..4 {
                for w in window.windows(2) {
                    let d = fins(&w[1].c)[fin] - fins(&w[0].c)[fin];
                    assert!(
                        d.abs() <= turn_step,
                        "{coupling:?} dt {dt}: rudder {} moves by {d:+.4} rad at t = {:.2} s \
                         (turn feed-forward {turn_step:.4})",
                        fin - 1,
                        w[1].t
                    );
                }
            }
        }
    }
}
