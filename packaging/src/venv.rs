//! The Python venv of the tests and the report (`.venv`, pinned by requirements-test.txt).

use std::path::Path;
use std::process::Command;

use crate::run;

/// Creates `.venv` if missing and installs requirements-test.txt into it; returns its python.
pub fn ensure_venv(root: &Path) -> Result<std::path::PathBuf, String> {
    let venv = root.join(".venv");
    let python = venv.join("bin/python");
    if !python.exists() {
        let mut v = Command::new("python3");
        v.args(["-m", "venv"]).arg(&venv);
        run(v, "python3 -m venv .venv")?;
    }
    let mut pip = Command::new(&python);
    pip.args([
        "-m",
        "pip",
        "install",
        "--quiet",
        "--disable-pip-version-check",
        "-r",
    ])
    .arg(root.join("requirements-test.txt"));
    run(pip, "pip install -r requirements-test.txt")?;
    Ok(python)
}
