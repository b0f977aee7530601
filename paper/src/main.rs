//! `paper [OUT_DIR]`: runs the paper's experiments and writes OUT_DIR/paper.md and
//! OUT_DIR/data/*.csv (default `report`). `cargo xtask paper` runs this, then the figures.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

fn main() -> ExitCode {
    let mut args = std::env::args_os().skip(1);
    let out = args
        .next()
        .map_or_else(|| PathBuf::from("report"), PathBuf::from);
    if args.next().is_some() {
        eprintln!("usage: paper [OUT_DIR]");
        return ExitCode::FAILURE;
    }
    let start = Instant::now();
    let threads = paper::default_threads();
    match paper::generate(&out, threads, paper::Settings::default()) {
        Ok((tables, _)) => {
            let rows = tables.trim.len()
                + tables.transfer_functions.len()
                + tables.depth_step.len()
                + tables.ocean_current.len()
                + tables.lawnmower.len()
                + tables.rmse.len()
                + tables.chattering.len();
            println!(
                "wrote {} and {} ({rows} table rows) in {:.1} s on {threads} threads",
                out.join("paper.md").display(),
                out.join("data").display(),
                start.elapsed().as_secs_f64()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
