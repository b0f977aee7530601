//! docs/autopilot-design.md's margin table, recomputed from `linearize` and the designed gains
//! at every supported sample time: the test fails if the document and the code disagree, and
//! if any loop misses the targets (gain >= 6 dB, phase >= 40 deg) with or without the
//! coupling's one-sample delay.

use auv_fmu::control::sampled::{design_gains, feedback_of, sampled_loop, Loop, LOOPS};
use auv_fmu::control::Gains;
use auv_fmu::linearize::linearize;
use auv_fmu::params::{VehicleParams, KNOT_MPS};
use auv_fmu::trim::trim;
use auv_fmu::Plant;

const SAMPLE_TIMES: [f64; 4] = [0.01, 0.02, 0.05, 0.1];

fn name(l: Loop) -> &'static str {
    match l {
        Loop::Roll => "roll",
        Loop::Depth => "depth-pitch",
        Loop::Track => "track-yaw",
    }
}

/// The table as the document holds it.
fn margin_table() -> String {
    let plant = Plant::new(VehicleParams::default()).unwrap();
    let t = trim(&plant, 4.0 * KNOT_MPS).unwrap();
    let lin = linearize(&plant, &t);
    let mut out = String::from(
        "| h, s | loop | GM, dB (delay / none) | PM, deg (delay / none) | delay margin, s (delay / none) | crossover, rad/s |\n|---|---|---|---|---|---|\n",
    );
    for h in SAMPLE_TIMES {
        let (g, _) = design_gains(&Gains::default(), &lin, h).unwrap();
        for which in LOOPS {
            let model = sampled_loop(&lin, which, g.kappa, h);
            let f = feedback_of(&g, which);
            let (d, n) = (model.margins(&f, 1), model.margins(&f, 0));
            for m in [&d, &n] {
                assert!(
                    m.stable && m.gain_db >= 6.0 && m.phase_deg >= 40.0,
                    "h {h} {which:?}: {m:?}"
                );
            }
            out.push_str(&format!(
                "| {h} | {} | {:.1} / {:.1} | {:.1} / {:.1} | {:.3} / {:.3} | {:.2} |\n",
                name(which),
                d.gain_db,
                n.gain_db,
                d.phase_deg,
                n.phase_deg,
                d.delay_s,
                n.delay_s,
                d.crossover
            ));
        }
    }
    out
}

#[test]
fn the_documented_margins_are_the_codes() {
    let table = margin_table();
    let doc = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/docs/autopilot-design.md"
    ))
    .unwrap();
    assert!(
        doc.contains(&table),
        "docs/autopilot-design.md does not hold the margin table the code gives; it should read:\n{table}"
    );
}
