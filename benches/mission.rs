//! Native cost of the closed loop: one autopilot step and a whole survey mission in-process.
//!
//! `cargo bench --bench mission`. Three measurements in the same run:
//! - `baseline: plant rk4 step 0.01 s`: the plant RK4 step of `benches/plant.rs`, re-measured
//!   here so that every ratio below is against a number taken in the same run on the same load;
//! - `autopilot step`: one `Autopilot::step` (speed, depth-pitch, track-heading and roll loops,
//!   fin mixing) on a fixed measurement, the controller's cost per control period;
//! - `mission 3600 s`: `run_mission` of the standard survey geometry (legs of 200 m, 50 m apart,
//!   semicircular turns, 60 m, 4 kn) with 30 legs instead of 6, which takes longer than an hour
//!   (~4000 s), cut at `max_time = 3600 s`: 72 000 control steps of 0.05 s, each with five RK4
//!   plant steps of 0.01 s, path following and the metrics. Criterion runs it 10 times.
//!
//! The summary printed at the end divides the mission time by its control steps and by its
//! RK4 steps, to compare with the two per-step numbers.

use std::time::{Duration, Instant};

use auv_fmu::control::{Autopilot, ControllerKind, Gains};
use auv_fmu::integrate::rk4_step;
use auv_fmu::mission::run_mission;
use auv_fmu::{OceanCurrent, Simulator, State, StepConfig};
use criterion::{black_box, criterion_group, criterion_main, Criterion};

mod common;

/// Simulated length of the benchmark mission, s.
const MISSION_SECONDS: f64 = 3600.0;

fn bench(c: &mut Criterion) {
    let common::OperatingPoint {
        plant,
        speed,
        deep: x,
        controls,
        current,
        ..
    } = common::operating_point();

    // The same baseline as benches/plant.rs ("plant rk4 step 0.01 s").
    c.bench_function("baseline: plant rk4 step 0.01 s", |b| {
        b.iter(|| {
            rk4_step(
                |s: &State| plant.derivative(s, &controls, &current),
                black_box(&x),
                0.01,
            )
        })
    });

    // A measurement a little off the references, so every loop does real work.
    let sim = Simulator::new(
        plant.clone(),
        OceanCurrent::new(Default::default()).unwrap(),
        StepConfig::default(),
        x,
        0.0,
    )
    .unwrap();
    let y = sim.outputs();
    let refs = common::off_references(speed);
    for kind in [ControllerKind::Conventional, ControllerKind::Smc] {
        let mut ap = Autopilot::new(kind, Gains::default(), &plant, speed).unwrap();
        ap.reset_depth_reference(60.0);
        let name = format!("autopilot step ({kind:?})");
        c.bench_function(&name, |b| {
            b.iter(|| ap.step(black_box(&y), black_box(&refs), 0.05).unwrap())
        });
    }

    let cfg = common::long_survey(MISSION_SECONDS);
    let mut group = c.benchmark_group("mission");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(8));
    group.bench_function("lawnmower 3600 s (Conventional)", |b| {
        b.iter(|| run_mission(black_box(&cfg)).unwrap())
    });
    group.finish();

    // One timed run for the per-step breakdown (criterion's estimate above is the number to
    // quote; this only converts it into per-step terms).
    let start = Instant::now();
    let summary = run_mission(&cfg).unwrap();
    let wall = start.elapsed().as_secs_f64();
    let rk4_steps = summary.steps as f64 * cfg.control_dt / cfg.step.h;
    println!(
        "mission: {} control steps ({:.0} s simulated, completed: {}), {:.0} RK4 steps; one run {:.3} s wall = {:.0} ns per control step = {:.0} ns per RK4 step; {:.0}x faster than real time",
        summary.steps,
        summary.steps as f64 * cfg.control_dt,
        summary.time_to_complete.is_some(),
        rk4_steps,
        wall,
        wall / summary.steps as f64 * 1e9,
        wall / rk4_steps * 1e9,
        MISSION_SECONDS / wall,
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
