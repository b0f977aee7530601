//! `cargo xtask`: packaging and the one test command of auv-fmu.
//!
//! - `cargo xtask dist`: build every FMU crate (see [`fmus::FMUS`]), write `dist/<id>.fmu`,
//!   then smoke-check each FMU by running its default experiment.
//! - `cargo xtask test`: `cargo test --workspace`, `dist`, the Python venv, pytest, then the
//!   `fmi`-crate import tests of `tests/fmi-import` (see [`fmi_import`]).

mod fmi_import;
mod fmus;
mod icon;
mod package;
mod paper;
mod smoke;
mod ssp;
mod venv;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "cargo xtask", about = "Packaging and tests of auv-fmu")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Build the FMUs and write dist/<modelIdentifier>.fmu, then smoke-check them.
    Dist {
        /// Skip the smoke check.
        #[arg(long)]
        no_smoke: bool,
    },
    /// Run every test: cargo test --workspace, dist, the Python tests in tests/python, then the
    /// fmi-crate import tests in tests/fmi-import (installs libclang-dev if missing).
    Test,
    /// Reproduce the paper's experiments: report/paper.md, report/data/*.csv, report/*.png.
    Paper,
}

/// The workspace root (the parent of this crate's directory).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("packaging/ has a parent")
        .to_path_buf()
}

fn target_dir(root: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) if !dir.is_empty() => {
            let dir = PathBuf::from(dir);
            if dir.is_absolute() {
                dir
            } else {
                root.join(dir)
            }
        }
        _ => root.join("target"),
    }
}

fn cargo() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

fn heading(text: &str) {
    println!("\n==== {text} ====");
}

/// Runs `cmd` in the workspace root with inherited stdio; fails on a non-zero exit.
fn run(mut cmd: Command, what: &str) -> Result<(), String> {
    let status = cmd
        .current_dir(root())
        .status()
        .map_err(|e| format!("{what}: could not start: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}

/// `cargo xtask dist`.
fn dist(smoke_check: bool) -> Result<Vec<PathBuf>, String> {
    let root = root();
    // cargo-zigbuild for glibc 2.17: the shipped binaries load on old Linux distributions.
    let packages: Vec<&str> = fmus::FMUS.iter().map(|f| f.package).collect();
    let release = package::build_portable(&root, &target_dir(&root), &packages)?;

    let dist = root.join("dist");
    remove_stale_fmus(&dist)?;
    let mut written = Vec::new();
    for f in fmus::FMUS {
        let table = (f.table)();
        let so = release.join(format!("lib{}.so", f.lib_stem));
        let fmu = package::write_fmu(table, &so, &dist)?;
        println!("wrote {}", fmu.display());
        written.push(fmu);
    }
    println!("wrote {}", ssp::write_ssp(&dist)?.display());
    if smoke_check {
        heading("demo: each FMU's default experiment, what it shows, and its plot");
        for (f, fmu) in fmus::FMUS.iter().zip(&written) {
            let table = (f.table)();
            let summary = smoke::smoke_check(&root, table, fmu)?;
            println!("\n{}: {summary}", table.model_identifier);
        }
    }
    Ok(written)
}

/// Removes every `.fmu` from `dist`, so the directory holds exactly the FMUs of this build.
fn remove_stale_fmus(dist: &Path) -> Result<(), String> {
    let Ok(entries) = std::fs::read_dir(dist) else {
        return Ok(()); // no dist directory yet
    };
    for e in entries.flatten() {
        let path = e.path();
        if path.extension().is_some_and(|x| x == "fmu") {
            std::fs::remove_file(&path)
                .map_err(|err| format!("removing {}: {err}", path.display()))?;
        }
    }
    Ok(())
}

fn has_python_tests(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries.flatten().any(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            (name.starts_with("test_") && name.ends_with(".py")) || name.ends_with("_test.py")
        })
    })
}

/// `cargo xtask test`.
fn test() -> Result<(), String> {
    let root = root();

    heading("1/5 cargo test --workspace");
    let mut t = cargo();
    t.args(["test", "--workspace"]);
    run(t, "cargo test --workspace")?;

    heading("2/5 cargo xtask dist");
    dist(true)?;

    heading("3/5 Python venv (.venv) and requirements-test.txt");
    let python = venv::ensure_venv(&root)?;

    heading("4/5 pytest tests/python");
    let tests = root.join("tests/python");
    let status = Command::new(&python)
        .args(["-m", "pytest"])
        .arg(&tests)
        .arg("-q")
        .env("AUV_FMU_DIST", root.join("dist"))
        .current_dir(&root)
        .status()
        .map_err(|e| format!("pytest: could not start: {e}"))?;
    match status.code() {
        Some(0) => {}
        // pytest's "no tests collected"
        Some(5) if !has_python_tests(&tests) => {
            println!("(no Python test files in tests/python)");
        }
        _ => return Err(format!("pytest failed ({status})")),
    }

    heading("5/5 fmi-crate import tests (tests/fmi-import)");
    fmi_import::run_tests(&root, &root.join("dist"))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Cmd::Dist { no_smoke } => dist(!no_smoke).map(|_| ()),
        Cmd::Test => test(),
        Cmd::Paper => paper::paper(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
