//! The paper's experiments (Makam et al., section `ssim`; MODEL.md 8-11) computed with the
//! auv-fmu library in-process: [`generate`] runs them all and writes `paper.md` and
//! `data/*.csv` into a directory (`cargo xtask paper` uses `report/`, then draws the figures
//! with `scripts/plot_paper.py`).

pub mod experiments;
pub mod paper_numbers;
pub mod report;

use std::path::Path;

pub use experiments::Settings;
pub use report::{Row, Tables};

/// Runs every experiment on `threads` threads and writes the report into `out_dir`.
pub fn generate(
    out_dir: &Path,
    threads: usize,
    settings: Settings,
) -> Result<(Tables, String), String> {
    let results = experiments::run_all(threads, settings)?;
    report::write_report(&results, out_dir)
}

/// The number of worker threads to use: the machine's parallelism.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(2, std::num::NonZero::get)
}
