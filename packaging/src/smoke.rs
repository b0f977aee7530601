//! Smoke check and demo of a packaged FMU: load it, run its default experiment, say what the
//! run shows and plot it.
//!
//! The master is fmpy from the workspace's `.venv` (created from requirements-test.txt if
//! missing), which runs `demo/demo.py`: the run in words and a PNG per FMU in `dist/demo/`
//! (track, depth, attitude, fins). Without Python and fmpy the check is skipped and says why:
//! a master of our own here would need unsafe code outside the FMI layer (and could not
//! define the variadic C logger in stable Rust); `cargo xtask test` runs the FMUs in fmpy,
//! the `fmi` crate and a C master anyway.

use std::path::{Path, PathBuf};
use std::process::Command;

use model_description::ModelTable;

/// Runs the default experiment of `fmu` (built from `table`) and returns what it showed: a
/// paragraph and the path of its plot (fmpy), or a one-line summary (native master).
pub fn smoke_check(root: &Path, table: &ModelTable, fmu: &Path) -> Result<String, String> {
    match demo_python(root) {
        Some(python) => smoke_fmpy(&python, table, fmu),
        None => Ok(format!(
            "{}: not run (no Python with fmpy: `cargo xtask test` or `python3 -m venv .venv && \
             .venv/bin/pip install -r requirements-test.txt` sets it up)",
            table.model_identifier
        )),
    }
}

/// The venv's python with fmpy and matplotlib, setting the venv up once if needed.
fn demo_python(root: &Path) -> Option<PathBuf> {
    static PYTHON: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    PYTHON
        .get_or_init(|| {
            let python = root.join(".venv/bin/python");
            if python.exists() && fmpy_available(&python) {
                return Some(python);
            }
            println!("demo: setting up .venv (fmpy, matplotlib) from requirements-test.txt");
            match crate::venv::ensure_venv(root) {
                Ok(p) if fmpy_available(&p) => Some(p),
                Ok(_) | Err(_) => {
                    println!("demo: no fmpy, so no demo runs (the FMUs are built and checked)");
                    None
                }
            }
        })
        .clone()
}

fn fmpy_available(python: &Path) -> bool {
    Command::new(python)
        .args(["-c", "import fmpy, matplotlib"])
        .output()
        .is_ok_and(|o| o.status.success())
}

const DEMO_SCRIPT: &str = include_str!("demo/demo.py");

fn smoke_fmpy(python: &Path, table: &ModelTable, fmu: &Path) -> Result<String, String> {
    let dist = fmu.parent().unwrap_or(Path::new("."));
    let plots = dist.join("demo");
    std::fs::create_dir_all(&plots).map_err(|e| format!("creating {}: {e}", plots.display()))?;
    let png = plots.join(format!("{}.png", table.model_identifier));
    let out = Command::new(python)
        .arg("-c")
        .arg(DEMO_SCRIPT)
        .arg(fmu)
        .arg(&png)
        .arg(dist.join("AUVSystem.ssp"))
        .output()
        .map_err(|e| format!("running {}: {e}", python.display()))?;
    if !out.status.success() {
        return Err(format!(
            "fmpy demo of {} failed:\n{}{}",
            table.model_identifier,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let mut lines: Vec<&str> = text.trim().lines().collect();
    let path = lines.pop().unwrap_or_default();
    Ok(format!("{}\n  plot: {path}", lines.join(" ")))
}
