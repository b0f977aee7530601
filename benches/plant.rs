//! Native cost of the plant: one derivative evaluation and one RK4 step of 0.01 s.
//!
//! `cargo bench --bench plant`. The baseline in the same run is a bare 13-state RK4 step of a
//! linear system of the same size, so the ratio shows what the AUV physics costs on top of
//! the integrator's own arithmetic. `examples/step_cost.rs` runs the same steps for instruction
//! counts (`benchmarks/run_all.py` prints them beside these times).

use auv_fmu::integrate::rk4_step;
use auv_fmu::{Plant, State, VehicleParams};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::SMatrix;

mod common;

fn bench(c: &mut Criterion) {
    let common::OperatingPoint {
        plant,
        trim: t,
        deep: x,
        controls,
        current,
        ..
    } = common::operating_point();
    c.bench_function("plant derivative", |b| {
        b.iter(|| plant.derivative(black_box(&x), black_box(&controls), black_box(&current)))
    });
    // The free surface (MODEL.md 12): at 60 m only a depth comparison; awash the hull's
    // station quadrature runs.
    let surfaced = Plant::new(VehicleParams {
        free_surface: 1.0,
        ..VehicleParams::default()
    })
    .unwrap();
    c.bench_function("plant derivative, free surface on, 60 m", |b| {
        b.iter(|| surfaced.derivative(black_box(&x), black_box(&controls), black_box(&current)))
    });
    let awash = t.state([0.0, 0.0, 0.1], 0.3);
    c.bench_function(
        "plant derivative, free surface on, awash (z = 0.1 m)",
        |b| {
            b.iter(|| {
                surfaced.derivative(black_box(&awash), black_box(&controls), black_box(&current))
            })
        },
    );
    c.bench_function("plant rk4 step 0.01 s", |b| {
        b.iter(|| {
            rk4_step(
                |s: &State| plant.derivative(s, &controls, &current),
                black_box(&x),
                0.01,
            )
        })
    });
    // What Simulator does: the commands clamped once per step, not in every stage.
    let (within, _) = controls.clamped(plant.params());
    c.bench_function("plant rk4 step 0.01 s, commands clamped once", |b| {
        b.iter(|| {
            rk4_step(
                |s: &State| plant.derivative_within_limits(s, &within, &current),
                black_box(&x),
                0.01,
            )
        })
    });
    // What Simulator does since issue 13: the commands' fin and propeller sums worked out
    // once per step too (Plant::hold), deep and awash.
    for (name, start) in [
        ("plant rk4 step 0.01 s, commands held (Simulator), 60 m", x),
        (
            "plant rk4 step 0.01 s, commands held (Simulator), awash (z = 0.1 m)",
            awash,
        ),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| {
                let held = plant.hold(black_box(&within));
                rk4_step(
                    |s: &State| plant.derivative_held(s, &held, &current),
                    black_box(&start),
                    0.01,
                )
            })
        });
    }
    let a = SMatrix::<f64, 13, 13>::from_fn(|i, j| {
        if i == j {
            -1.0
        } else {
            0.01 * (i as f64 - j as f64)
        }
    });
    c.bench_function("baseline rk4 step, linear 13-state", |b| {
        b.iter(|| rk4_step(|s: &State| a * s, black_box(&x), 0.01))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
