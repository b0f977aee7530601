//! The experiments of the paper's section `ssim`, run with the library in-process (MODEL.md
//! 9-11): closed-loop depth steps from the surface, the ocean-current run, and the lawnmower
//! surveys with their variations.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use auv_fmu::control::{Autopilot, ControllerKind, Gains, References};
use auv_fmu::guidance::TrackReference;
use auv_fmu::mission::{run_mission, MissionConfig, MissionSummary};
use auv_fmu::trim::trim;
use auv_fmu::{CurrentParams, OceanCurrent, Plant, Simulator, StepConfig, VehicleParams, KNOT_MPS};

/// The paper's speed reference, m/s (4 kn).
pub const U_REF: f64 = 4.0 * KNOT_MPS;
/// The depth reference of the depth-step and current runs, m.
pub const Z_REF: f64 = 60.0;
/// Controller period, s (the mission runner's default, 20 Hz).
pub const CONTROL_DT: f64 = 0.05;
/// How long the runs are: [`Settings::default`] is the report's; [`Settings::quick`] keeps
/// every experiment and row but shortens the runs (for the debug-build test).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Legs of the lawnmower survey (MODEL.md 10: 6).
    pub legs: usize,
    /// Length of the depth-step and current runs, s.
    pub step_duration: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            legs: 6,
            // The autopilot ramps its depth reference at 0.25 m/s: 60 m take 240 s.
            step_duration: 360.0,
        }
    }
}

impl Settings {
    /// Two legs (one turn, ~250 s) and 260 s depth steps (long enough for the 240 s ramp).
    pub fn quick() -> Self {
        Settings {
            legs: 2,
            step_duration: 260.0,
        }
    }
}

/// One control-period sample of a depth-step run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepSample {
    pub t: f64,
    /// m
    pub y: f64,
    /// m
    pub z: f64,
    /// Filtered depth reference, m.
    pub z_ref: f64,
    /// rad
    pub phi: f64,
    pub theta: f64,
    pub theta_ref: f64,
    /// Mean stern-plane command (ds1 + ds2)/2, rad.
    pub delta_s: f64,
    /// Mean rudder command, rad.
    pub delta_r: f64,
    /// Speed through water, m/s.
    pub speed: f64,
    /// Speed over ground, m/s.
    pub ground_speed: f64,
    /// The model current's speed U_c, m/s.
    pub current_speed: f64,
    /// rpm
    pub n_rpm: f64,
}

/// The closed loop of paper figure `fig_xcg_var`: conventional autopilot, constant references
/// z_ref = 60 m, u_ref = 4 kn, y_ref = 0 (heading north), phi_ref = 0, from the vehicle's own
/// level trim at the surface (roll at the trim's -2.59 deg). The autopilot's feed-forwards come
/// from the nominal vehicle (it does not know the variation).
pub fn depth_step(
    vehicle: VehicleParams,
    current: CurrentParams,
    duration: f64,
) -> Result<Vec<StepSample>, String> {
    let e = |e: auv_fmu::ModelError| e.to_string();
    let design = Plant::new(VehicleParams::default()).map_err(e)?;
    let plant = Plant::new(vehicle).map_err(e)?;
    let start = trim(&plant, U_REF)
        .or_else(|_| trim(&design, U_REF))
        .map_err(e)?;
    let state = start.state([0.0, 0.0, 0.0], 0.0);
    let current = OceanCurrent::new(current).map_err(e)?;
    let mut sim = Simulator::new(plant, current, StepConfig::default(), state, 0.0).map_err(e)?;
    let mut ap = Autopilot::new(
        ControllerKind::Conventional,
        Gains::default(),
        &design,
        U_REF,
    )
    .map_err(e)?;
    // The 60 m command is a step at t = 0, smoothed by the autopilot's reference low-pass.
    ap.reset_depth_reference(0.0);
    let steps = (duration / CONTROL_DT).round() as usize;
    let mut out = Vec::with_capacity(steps + 1);
    for _ in 0..=steps {
        let y = sim.outputs();
        // Heading north, starboard is east: the signed cross-track error to y_ref = 0 is +y.
        let track = TrackReference {
            cross_track: y.position[1],
            cross_track_rate: {
                let rot = auv_fmu::kinematics::rotation_zyx(y.euler[0], y.euler[1], y.euler[2]);
                (rot * y.velocity_ground)[1]
            },
            course: 0.0,
            course_rate: 0.0,
        };
        let refs = References {
            z: Z_REF,
            u: U_REF,
            phi: 0.0,
            track,
        };
        let c = ap.step(&y, &refs, CONTROL_DT).map_err(e)?;
        out.push(StepSample {
            t: sim.time(),
            y: y.position[1],
            z: y.position[2],
            z_ref: ap.z_ref_filtered().unwrap_or(f64::NAN),
            phi: y.euler[0],
            theta: y.euler[1],
            theta_ref: ap.theta_ref(),
            delta_s: (c.delta_s1 + c.delta_s2) / 2.0,
            delta_r: (c.delta_r1 + c.delta_r2) / 2.0,
            speed: y.speed,
            ground_speed: y.velocity_ground.norm(),
            current_speed: y.model_current_speed,
            n_rpm: c.n_rpm,
        });
        sim.set_controls(c);
        sim.advance(CONTROL_DT).map_err(e)?;
    }
    Ok(out)
}

/// B for a given (B - W)/g in grams.
pub fn with_buoyancy(mut p: VehicleParams, grams: f64) -> VehicleParams {
    p.B = p.m * p.g + grams * 1e-3 * p.g;
    p
}

/// The combined case of MODEL.md 11: x_g = +8 mm, X_uu +50 %, a constant current of 0.1 m/s,
/// alpha_c = 0, beta_c = 20 deg.
pub fn combined(cfg: &mut MissionConfig) {
    cfg.vehicle.x_g = 0.008;
    cfg.vehicle.X_uu *= 1.5;
    cfg.current = CurrentParams {
        U_c0: 0.1,
        alpha_c: 0.0,
        beta_c: 20f64.to_radians(),
        zeta: 0.0,
        mu_mean: 0.0,
        sigma: 0.0,
        seed: 0,
    };
}

/// Which lawnmower run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Variation {
    Nominal,
    /// Coefficient name, factor.
    Coefficient(&'static str, f64),
    /// (B - W)/g, g.
    Buoyancy(f64),
    Combined,
    /// Nominal, SMC with the boundary layer Phi = 0 (the paper's sgn).
    SmcSign,
}

impl Variation {
    pub fn label(&self) -> String {
        match *self {
            Variation::Nominal => "nominal".into(),
            Variation::Coefficient(c, f) => format!("{c} {:+.0} %", (f - 1.0) * 100.0),
            Variation::Buoyancy(g) => format!("(B - W)/g = {g:.0} g"),
            Variation::Combined => "combined".into(),
            Variation::SmcSign => "SMC, Phi = 0".into(),
        }
    }

    pub fn config(&self, kind: ControllerKind, record_every: usize, legs: usize) -> MissionConfig {
        let mut cfg = MissionConfig {
            controller: kind,
            record_every,
            ..Default::default()
        };
        cfg.survey.legs = legs;
        match *self {
            Variation::Nominal => {}
            Variation::Coefficient(name, factor) => {
                let v = cfg
                    .vehicle
                    .get_mut(name)
                    .expect("a coefficient of the parameter sheet");
                *v *= factor;
            }
            Variation::Buoyancy(g) => cfg.vehicle = with_buoyancy(cfg.vehicle, g),
            Variation::Combined => combined(&mut cfg),
            Variation::SmcSign => {
                cfg.controller = ControllerKind::Smc;
                // The paper's sign function: no boundary layer, so not the sampled design's.
                cfg.gains.from_sample_time = false;
                cfg.gains.smc_pitch.phi = 0.0;
                cfg.gains.smc_yaw.phi = 0.0;
            }
        }
        cfg
    }
}

/// Every lawnmower run of the report: (variation, controller, record every n control steps).
pub fn lawnmower_jobs() -> Vec<(Variation, ControllerKind, usize)> {
    let mut jobs = Vec::new();
    for kind in [ControllerKind::Conventional, ControllerKind::Smc] {
        // Nominal and combined are plotted (and the nominal fins give the fin rates).
        jobs.push((Variation::Nominal, kind, 1));
        for c in ["X_uu", "M_uw", "Z_uw"] {
            for f in [0.75, 1.25] {
                jobs.push((Variation::Coefficient(c, f), kind, 0));
            }
        }
        for g in [100.0, 650.0, 1000.0] {
            jobs.push((Variation::Buoyancy(g), kind, 0));
        }
        jobs.push((Variation::Combined, kind, 4));
    }
    jobs.push((Variation::SmcSign, ControllerKind::Smc, 1));
    jobs
}

/// Everything the report needs.
pub struct Results {
    pub settings: Settings,
    pub depth_nominal: Vec<StepSample>,
    pub depth_xg: Vec<StepSample>,
    pub current: Vec<StepSample>,
    pub lawnmower: Vec<(Variation, ControllerKind, MissionSummary)>,
}

impl Results {
    pub fn mission(&self, v: Variation, kind: ControllerKind) -> &MissionSummary {
        self.lawnmower
            .iter()
            .find(|(vv, k, _)| *vv == v && *k == kind)
            .map(|(_, _, s)| s)
            .unwrap_or_else(|| panic!("run {v:?} {kind:?} missing"))
    }
}

enum Job {
    Depth(Box<(VehicleParams, CurrentParams)>),
    Lawn(Variation, ControllerKind, usize),
}

enum Done {
    Depth(Vec<StepSample>),
    Lawn(MissionSummary),
}

/// `f` over `items` on `threads` threads (std only), results in input order.
fn par_map<T: Sync, R: Send>(items: &[T], threads: usize, f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= items.len() {
                    break;
                }
                let r = f(&items[i]);
                out.lock().expect("no worker panicked")[i] = Some(r);
            });
        }
    });
    out.into_inner()
        .expect("no worker panicked")
        .into_iter()
        .map(|r| r.expect("every item ran"))
        .collect()
}

/// Runs every experiment, on `threads` threads.
pub fn run_all(threads: usize, settings: Settings) -> Result<Results, String> {
    let xg = VehicleParams {
        x_g: 0.008,
        ..Default::default()
    };
    let mut jobs = vec![
        Job::Depth(Box::new((
            VehicleParams::default(),
            CurrentParams::default(),
        ))),
        Job::Depth(Box::new((xg, CurrentParams::default()))),
        Job::Depth(Box::new((
            VehicleParams::default(),
            CurrentParams::paper_scenario(),
        ))),
    ];
    let lawn = lawnmower_jobs();
    jobs.extend(lawn.iter().map(|&(v, k, r)| Job::Lawn(v, k, r)));
    let done = par_map(&jobs, threads, |job| match job {
        Job::Depth(pc) => {
            let (p, c) = pc.as_ref();
            depth_step(p.clone(), c.clone(), settings.step_duration).map(Done::Depth)
        }
        Job::Lawn(v, k, r) => run_mission(&v.config(*k, *r, settings.legs))
            .map(Done::Lawn)
            .map_err(|e| format!("lawnmower {} {k:?}: {e}", v.label())),
    });
    let mut depth = Vec::new();
    let mut missions = Vec::new();
    for (d, job) in done.into_iter().zip(&jobs) {
        match (d?, job) {
            (Done::Depth(s), _) => depth.push(s),
            (Done::Lawn(s), Job::Lawn(v, k, _)) => missions.push((*v, *k, s)),
            _ => unreachable!("results follow their jobs"),
        }
    }
    let mut depth = depth.into_iter();
    Ok(Results {
        settings,
        depth_nominal: depth.next().expect("three depth runs"),
        depth_xg: depth.next().expect("three depth runs"),
        current: depth.next().expect("three depth runs"),
        lawnmower: missions,
    })
}

/// RMS of d delta/dt of the commanded fins over a full-rate trajectory, deg/s:
/// (stern planes, rudders, all four).
pub fn fin_rate_rms(s: &MissionSummary, dt: f64) -> (f64, f64, f64) {
    let tr = &s.trajectory;
    let (mut ss, mut rr) = (0.0, 0.0);
    let mut n = 0usize;
    for w in tr.windows(2) {
        let d = |a: f64, b: f64| ((b - a) / dt).to_degrees().powi(2);
        ss += d(w[0].delta_s1, w[1].delta_s1) + d(w[0].delta_s2, w[1].delta_s2);
        rr += d(w[0].delta_r1, w[1].delta_r1) + d(w[0].delta_r2, w[1].delta_r2);
        n += 1;
    }
    let n = (2 * n.max(1)) as f64;
    (
        (ss / n).sqrt(),
        (rr / n).sqrt(),
        ((ss + rr) / (2.0 * n)).sqrt(),
    )
}
