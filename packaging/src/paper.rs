//! `cargo xtask paper`: the one command that reproduces the paper's experiments. Builds and
//! runs the `paper` binary (release), which computes everything with the library in-process
//! and writes `report/data/*.csv` and `report/paper.md`, then draws the figures into
//! `report/*.png` with `scripts/plot_paper.py` in the project's venv (`.venv`, created and
//! filled from requirements-test.txt if needed, as `cargo xtask test` does).

use std::process::Command;
use std::time::Instant;

use super::{cargo, heading, root, run};

/// `cargo xtask paper`.
pub fn paper() -> Result<(), String> {
    let start = Instant::now();
    let root = root();
    let report = root.join("report");

    heading("1/3 the paper's experiments (cargo run --release -p paper)");
    let mut r = cargo();
    r.args(["run", "--quiet", "--release", "-p", "paper", "--"])
        .arg(&report);
    run(r, "the paper binary")?;

    heading("2/3 Python venv (.venv) and requirements-test.txt");
    let python = crate::venv::ensure_venv(&root)?;

    heading("3/3 figures (scripts/plot_paper.py)");
    let mut plot = Command::new(&python);
    plot.arg(root.join("scripts/plot_paper.py")).arg(&report);
    run(plot, "scripts/plot_paper.py")?;

    println!(
        "\nreport: {} ({:.1} s)",
        report.join("paper.md").display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
