//! Closed-loop regression (MODEL.md 10-11): the standard lawnmower with both controllers, the
//! paper's variations (tables `coeff_var_lm`, `Buoyancy_var_lm`) and its combined case.
//!
//! The bounds are the paper's RMSEs (MODEL.md 11) taken as upper bounds; this project's numbers
//! are far below them (see docs/autopilot-design.md), so each test also pins a tighter
//! regression bound a few times above what the design achieves, to catch a degraded design.

use std::sync::OnceLock;
use std::time::Instant;

use auv_fmu::control::ControllerKind::{self, Conventional, Smc};
use auv_fmu::mission::{run_mission, MissionConfig, MissionSummary};
use auv_fmu::VehicleParams;

/// MODEL.md 11 (paper tables `coeff_var_lm`, `Buoyancy_var_lm` and its combined case), m.
const PAPER_NOMINAL_CONVENTIONAL: f64 = 0.504;
const PAPER_NOMINAL_SMC: f64 = 1.614;
const PAPER_COMBINED_CONVENTIONAL: f64 = 3.694;
const PAPER_COMBINED_SMC: f64 = 1.632;
/// Regression bounds of this design (achieved ~0.0106 m nominal, ~0.092 m combined).
const DESIGN_NOMINAL_BOUND: f64 = 0.06;
const DESIGN_COMBINED_BOUND: f64 = 0.2;
/// MODEL.md 10: the survey takes 6 x 200 m + 5 semicircles of 25 m at 4 kn, ~774 s.
const NOMINAL_DURATION: f64 =
    (6.0 * 200.0 + 5.0 * std::f64::consts::PI * 25.0) / (4.0 * 1852.0 / 3600.0);

type Variation = (&'static str, fn(&mut MissionConfig));

fn mission(kind: ControllerKind, vary: fn(&mut MissionConfig)) -> MissionSummary {
    let mut cfg = MissionConfig {
        controller: kind,
        ..Default::default()
    };
    vary(&mut cfg);
    run_mission(&cfg).expect("mission runs")
}

fn buoyancy(cfg: &mut MissionConfig, grams: f64) {
    let p = &mut cfg.vehicle;
    p.B = p.m * p.g + grams * 1e-3 * p.g;
}

/// Paper tables 5 and 6 (MODEL.md 11): one parameter at a time; 340 g is the nominal vehicle
/// (MODEL.md 2: B = W + 0.75 lbf), so the nominal run is the 340 g column and the 0 % columns.
const VARIATIONS: [Variation; 10] = [
    ("nominal (340 g)", |_| {}),
    ("X_uu -25 %", |c| c.vehicle.X_uu *= 0.75),
    ("X_uu +25 %", |c| c.vehicle.X_uu *= 1.25),
    ("M_uw -25 %", |c| c.vehicle.M_uw *= 0.75),
    ("M_uw +25 %", |c| c.vehicle.M_uw *= 1.25),
    ("Z_uw -25 %", |c| c.vehicle.Z_uw *= 0.75),
    ("Z_uw +25 %", |c| c.vehicle.Z_uw *= 1.25),
    ("B - W = 100 g", |c| buoyancy(c, 100.0)),
    ("B - W = 650 g", |c| buoyancy(c, 650.0)),
    ("B - W = 1000 g", |c| buoyancy(c, 1000.0)),
];

/// MODEL.md 11 combined case: x_g = +8 mm, X_uu +50 %, constant current 0.1 m/s, alpha_c = 0,
/// beta_c = 20 deg.
fn combined(cfg: &mut MissionConfig) {
    cfg.vehicle.x_g = 0.008;
    cfg.vehicle.X_uu *= 1.5;
    cfg.current.U_c0 = 0.1;
    cfg.current.alpha_c = 0.0;
    cfg.current.beta_c = 20f64.to_radians();
    cfg.current.zeta = 0.0;
    cfg.current.mu_mean = 0.0;
    cfg.current.sigma = 0.0;
}

/// Every mission of this file, run once (on two threads: debug builds take ~3 s a mission)
/// and shared by the tests: index i < 10 is VARIATIONS[i], 10 is the combined case.
struct Runs {
    conventional: Vec<MissionSummary>,
    smc: Vec<MissionSummary>,
}

impl Runs {
    fn of(&self, kind: ControllerKind) -> &[MissionSummary] {
        match kind {
            Conventional => &self.conventional,
            Smc => &self.smc,
        }
    }
}

fn runs() -> &'static Runs {
    static RUNS: OnceLock<Runs> = OnceLock::new();
    RUNS.get_or_init(|| {
        let t0 = Instant::now();
        let cases: Vec<fn(&mut MissionConfig)> = VARIATIONS
            .iter()
            .map(|v| v.1)
            .chain(std::iter::once(combined as fn(&mut MissionConfig)))
            .collect();
        let jobs: Vec<(ControllerKind, usize)> = [Conventional, Smc]
            .into_iter()
            .flat_map(|k| (0..cases.len()).map(move |i| (k, i)))
            .collect();
        // Interleave the jobs over two workers.
        let mut out: Vec<(ControllerKind, usize, MissionSummary)> = std::thread::scope(|scope| {
            let workers: Vec<_> = (0..2)
                .map(|w| {
                    let jobs = &jobs;
                    let cases = &cases;
                    scope.spawn(move || {
                        jobs.iter()
                            .skip(w)
                            .step_by(2)
                            .map(|&(k, i)| (k, i, mission(k, cases[i])))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            workers
                .into_iter()
                .flat_map(|h| h.join().unwrap())
                .collect()
        });
        out.sort_by_key(|r| (r.0 == Smc, r.1));
        let (c, s): (Vec<_>, Vec<_>) = out.into_iter().partition(|r| r.0 == Conventional);
        eprintln!("{} missions in {:.1?}", jobs.len(), t0.elapsed());
        Runs {
            conventional: c.into_iter().map(|r| r.2).collect(),
            smc: s.into_iter().map(|r| r.2).collect(),
        }
    })
}

const COMBINED: usize = VARIATIONS.len();

fn check_sane(name: &str, s: &MissionSummary) {
    let fin_limit = VehicleParams::default().fin_limit;
    assert!(!s.any_nan, "{name}: NaN");
    assert!(
        s.max_fin <= fin_limit,
        "{name}: fin {} beyond {fin_limit}",
        s.max_fin
    );
    assert!(
        s.max_rpm <= VehicleParams::default().rpm_limit,
        "{name}: rpm {}",
        s.max_rpm
    );
    let t = s
        .time_to_complete
        .unwrap_or_else(|| panic!("{name}: survey not completed"));
    assert!(
        t > 0.8 * NOMINAL_DURATION && t < 1.3 * NOMINAL_DURATION,
        "{name}: {t} s"
    );
}

#[test]
fn nominal_lawnmower_meets_the_papers_rmse_and_holds_depth() {
    for (kind, paper) in [
        (Conventional, PAPER_NOMINAL_CONVENTIONAL),
        (Smc, PAPER_NOMINAL_SMC),
    ] {
        let s = &runs().of(kind)[0];
        let name = format!("nominal {kind:?}");
        eprintln!(
            "{name}: RMSE {:.4} m (paper {paper}), max |e_ct| {:.3} m, max |z - 60| after 60 s {:.4} m, \
             {:.1} s, energy {:.0} J, max fin {:.2} deg",
            s.cross_track_rmse,
            s.cross_track_max,
            s.depth_error_max_after_60s,
            s.time_to_complete.unwrap_or(f64::NAN),
            s.energy,
            s.max_fin.to_degrees(),
        );
        check_sane(&name, s);
        assert!(
            s.cross_track_rmse <= paper,
            "{name}: {}",
            s.cross_track_rmse
        );
        assert!(
            s.cross_track_rmse <= DESIGN_NOMINAL_BOUND,
            "{name}: {}",
            s.cross_track_rmse
        );
        assert!(
            s.depth_error_max_after_60s <= 0.5,
            "{name}: {}",
            s.depth_error_max_after_60s
        );
    }
}

#[test]
fn combined_case_meets_the_papers_rmse() {
    for (kind, paper) in [
        (Conventional, PAPER_COMBINED_CONVENTIONAL),
        (Smc, PAPER_COMBINED_SMC),
    ] {
        let s = &runs().of(kind)[COMBINED];
        let name = format!("combined {kind:?}");
        eprintln!(
            "{name}: RMSE {:.4} m (paper {paper}), max |e_ct| {:.3} m, depth {:.3} m, {:.1} s",
            s.cross_track_rmse,
            s.cross_track_max,
            s.depth_error_max_after_60s,
            s.time_to_complete.unwrap_or(f64::NAN)
        );
        check_sane(&name, s);
        assert!(
            s.cross_track_rmse <= paper,
            "{name}: {}",
            s.cross_track_rmse
        );
        assert!(
            s.cross_track_rmse <= DESIGN_COMBINED_BOUND,
            "{name}: {}",
            s.cross_track_rmse
        );
        assert!(
            s.depth_error_max_after_60s <= 0.5,
            "{name}: {}",
            s.depth_error_max_after_60s
        );
    }
}

#[test]
fn smc_spread_over_the_variations_is_no_larger_than_the_conventional() {
    let mut spread = Vec::new();
    for kind in [Conventional, Smc] {
        let rmse: Vec<f64> = runs().of(kind)[..VARIATIONS.len()]
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let name = format!("{} {kind:?}", VARIATIONS[i].0);
                check_sane(&name, s);
                assert!(s.depth_error_max_after_60s <= 0.5, "{name}");
                eprintln!(
                    "{name}: RMSE {:.5} m, depth {:.4} m",
                    s.cross_track_rmse, s.depth_error_max_after_60s
                );
                s.cross_track_rmse
            })
            .collect();
        let max = rmse.iter().cloned().fold(f64::MIN, f64::max);
        let min = rmse.iter().cloned().fold(f64::MAX, f64::min);
        let paper = match kind {
            Conventional => PAPER_NOMINAL_CONVENTIONAL,
            Smc => PAPER_NOMINAL_SMC,
        };
        assert!(max <= paper, "{kind:?}: worst variation {max}");
        eprintln!(
            "{kind:?}: spread {:.5} m (min {min:.5}, max {max:.5})",
            max - min
        );
        spread.push(max - min);
    }
    // The two spreads agree to ~1e-15 m (the controllers differ in depth, the cross-track
    // RMSE is the lateral loop's), so rounding decides a plain <=: the regressor form of the
    // derivative (issue 13) made SMC's 4e-16 m larger. 1e-9 m is ten times the rounding noise
    // of one run's RMSE (main with every derivative times 1 + 2^-52 moved the 120 s
    // lawnmower's by 6e-11 m) and 2e-6 of the spread itself (2.06e-3 m).
    assert!(
        spread[1] <= spread[0] + 1e-9,
        "SMC spread {} > conventional {}",
        spread[1],
        spread[0]
    );
}
