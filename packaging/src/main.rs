//! `cargo xtask`: packaging and the one test command of auv-fmu.
//!
//! - `cargo xtask dist`: build every FMU crate (see [`fmus::FMUS`]), write `dist/<id>.fmu`,
//!   then smoke-check each FMU by running its default experiment.
//! - `cargo xtask test`: `cargo test --workspace`, `dist`, the Python venv, pytest, then the
//!   `fmi`-crate import tests of `tests/fmi-import` (see [`fmi_import`]).

mod apt;
mod cross;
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
    /// Build the FMUs and write `dist/<modelIdentifier>.fmu`, then smoke-check them.
    Dist {
        /// Skip the smoke check.
        #[arg(long)]
        no_smoke: bool,
        /// The platforms to build, comma-separated (linux64 always): a platform left out here
        /// is reported as left out, like one whose toolchain cannot be installed.
        #[arg(long, value_delimiter = ',', default_value = "linux64,win64,darwin64")]
        platforms: Vec<String>,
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

/// The platforms named by `--platforms` (linux64 always).
fn wanted_platforms(names: &[String]) -> Result<Vec<package::Platform>, String> {
    let mut out = vec![package::LINUX64];
    for name in names {
        let p = package::PLATFORMS
            .into_iter()
            .find(|p| p.dir == name.trim())
            .ok_or_else(|| {
                format!("unknown platform {name:?} (known: linux64, win64, darwin64)")
            })?;
        if !out.contains(&p) {
            out.push(p);
        }
    }
    Ok(out)
}

/// `cargo xtask dist`.
fn dist(smoke_check: bool, platforms: &[String]) -> Result<Vec<PathBuf>, String> {
    let root = root();
    let wanted = wanted_platforms(platforms)?;
    let target = target_dir(&root);
    let packages: Vec<&str> = fmus::FMUS.iter().map(|f| f.package).collect();
    // cargo-zigbuild for glibc 2.17: the shipped binaries load on old Linux distributions.
    let start = std::time::Instant::now();
    let linux = package::build_portable(&root, &target, &packages)?;
    let mut built = vec![(package::LINUX64, linux)];
    let mut timings = vec![format!("linux64 {:.0} s", start.elapsed().as_secs_f64())];
    let mut left_out = Vec::new();
    for b in cross::build_all(&root, &target, fmus::FMUS, &wanted) {
        match b.result {
            Ok(dir) => {
                built.push((b.platform, dir));
                timings.push(format!("{} {:.0} s", b.platform.dir, b.seconds));
            }
            Err(why) => left_out.push(format!("{}: {why}", b.platform.dir)),
        }
    }
    for p in package::PLATFORMS {
        if !wanted.contains(&p) {
            left_out.push(format!("{}: not asked for (--platforms)", p.dir));
        }
    }

    let dist = root.join("dist");
    remove_stale_fmus(&dist)?;
    let mut written = Vec::new();
    for f in fmus::FMUS {
        let table = (f.table)();
        let libs: Vec<(package::Platform, PathBuf)> = built
            .iter()
            .map(|(p, dir)| (*p, dir.join(p.cargo_lib(f.lib_stem))))
            .collect();
        let fmu = package::write_fmu(table, &libs, &dist)?;
        println!("wrote {}", fmu.display());
        written.push(fmu);
    }
    println!("wrote {}", ssp::write_ssp(&dist)?.display());
    let dirs: Vec<&str> = built.iter().map(|(p, _)| p.dir).collect();
    println!(
        "platforms in every FMU: {} (build times: {})",
        dirs.join(", "),
        timings.join(", ")
    );
    if !left_out.is_empty() {
        let bar = "!".repeat(78);
        eprintln!(
            "\n{bar}\n!! THE FMUS IN dist/ LACK {} PLATFORM(S):",
            left_out.len()
        );
        for why in &left_out {
            eprintln!("!! - {why}");
        }
        eprintln!(
            "!! Users on those platforms cannot load them; the platform tests fail.\n{bar}\n"
        );
    }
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

fn all_platforms() -> Vec<String> {
    package::PLATFORMS
        .iter()
        .map(|p| p.dir.to_string())
        .collect()
}

/// `cargo xtask test`.
fn test() -> Result<(), String> {
    let root = root();

    // The habits every change keeps, checked first because they fail fastest.
    heading("1/7 cargo fmt --check, cargo clippy -D warnings, cargo doc -D warnings");
    let mut fmt = cargo();
    fmt.args(["fmt", "--all", "--check"]);
    run(fmt, "cargo fmt --all --check (run `cargo fmt --all`)")?;
    let mut clippy = cargo();
    clippy.args([
        "clippy",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ]);
    run(
        clippy,
        "cargo clippy --workspace --all-targets -- -D warnings",
    )?;
    let mut doc = cargo();
    doc.args(["doc", "--workspace", "--no-deps"])
        .env("RUSTDOCFLAGS", "-D warnings");
    run(
        doc,
        "cargo doc --workspace --no-deps (RUSTDOCFLAGS=-D warnings)",
    )?;

    heading("2/7 cargo test --workspace");
    let mut t = cargo();
    t.args(["test", "--workspace"]);
    run(t, "cargo test --workspace")?;

    heading("3/7 cargo xtask dist");
    dist(true, &all_platforms())?;

    heading("4/7 test-only win64 binaries of the platform tests (target/probes)");
    let probes = target_dir(&root).join("probes");
    cross::build_win64_probes(&root, &target_dir(&root), &probes)?;

    heading("5/7 Python venv (.venv) and requirements-test.txt");
    let python = venv::ensure_venv(&root)?;

    heading("6/7 pytest tests/python");
    let tests = root.join("tests/python");
    let status = Command::new(&python)
        .args(["-m", "pytest"])
        .arg(&tests)
        .arg("-q")
        .env("AUV_FMU_DIST", root.join("dist"))
        .env("AUV_FMU_PROBES", &probes)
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

    heading("7/7 fmi-crate import tests (tests/fmi-import)");
    fmi_import::run_tests(&root, &root.join("dist"))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Cmd::Dist {
            no_smoke,
            platforms,
        } => dist(!no_smoke, &platforms).map(|_| ()),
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
