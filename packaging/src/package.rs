//! Writing `.fmu` archives: deterministic zips of the generated files and the cdylibs of every
//! platform built, and the glibc-2.17 build of the linux64 binaries.

use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

use model_description::{check_table, documentation_html, model_description_xml_dated, ModelTable};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// One FMI 2.0 platform an FMU carries a binary for (FMI 2.0 section 2.1: `binaries/<dir>/`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Platform {
    /// The directory under `binaries/`, as the FMI tools look it up.
    pub dir: &'static str,
    /// The file name cargo gives the cdylib of crate stem `s` is `{lib_prefix}{s}.{ext}`; in
    /// the FMU it is `<modelIdentifier>.{ext}`.
    pub lib_prefix: &'static str,
    pub ext: &'static str,
}

impl Platform {
    /// The file name of the cdylib cargo builds for the crate stem `stem`.
    pub fn cargo_lib(&self, stem: &str) -> String {
        format!("{}{stem}.{}", self.lib_prefix, self.ext)
    }

    /// The archive path of the binary of `model_identifier`.
    pub fn entry(&self, model_identifier: &str) -> String {
        format!("binaries/{}/{model_identifier}.{}", self.dir, self.ext)
    }
}

/// Linux x86_64 (glibc 2.17 and later).
pub const LINUX64: Platform = Platform {
    dir: "linux64",
    lib_prefix: "lib",
    ext: "so",
};
/// Windows x86_64.
pub const WIN64: Platform = Platform {
    dir: "win64",
    lib_prefix: "",
    ext: "dll",
};
/// macOS: one universal Mach-O (x86_64 and arm64) in the directory FMI 2.0 tools use on both.
pub const DARWIN64: Platform = Platform {
    dir: "darwin64",
    lib_prefix: "lib",
    ext: "dylib",
};
/// Every platform, in archive order.
pub const PLATFORMS: [Platform; 3] = [LINUX64, WIN64, DARWIN64];

/// Zips `entries` (archive path, contents) in the given order, with a fixed timestamp
/// (1980-01-01 00:00, the zip epoch), fixed permissions (0644) and fixed compression, so the
/// same entries always give the same bytes.
pub fn zip_entries(entries: &[(String, Vec<u8>)]) -> Result<Vec<u8>, String> {
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .compression_level(Some(6))
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644)
        .large_file(false);
    for (name, data) in entries {
        zip.start_file(name.as_str(), options)
            .map_err(|e| format!("zip: {name}: {e}"))?;
        zip.write_all(data)
            .map_err(|e| format!("zip: {name}: {e}"))?;
    }
    let cursor = zip.finish().map_err(|e| format!("zip: {e}"))?;
    Ok(cursor.into_inner())
}

/// The entries of the FMU of `table` with one shared library per platform (the built
/// cdylibs), in archive order: one `modelDescription.xml` serves every binary.
pub fn fmu_entries(table: &ModelTable, libs: Vec<(Platform, Vec<u8>)>) -> Vec<(String, Vec<u8>)> {
    // The commit's time, not the build's: two builds of one commit stay byte-identical.
    let date = model_description::generation::source_date(&crate::root());
    let mut entries = vec![(
        "modelDescription.xml".to_string(),
        model_description_xml_dated(table, date.as_deref()).into_bytes(),
    )];
    for (platform, bytes) in libs {
        entries.push((platform.entry(table.model_identifier), bytes));
    }
    entries.push((
        "documentation/index.html".to_string(),
        documentation_html(table, &pages::page(table.model_identifier)).into_bytes(),
    ));
    match crate::icon::model_png(table.model_identifier) {
        Ok(Some(png)) => entries.push(("model.png".to_string(), png)),
        Ok(None) => {}
        Err(e) => eprintln!("warning: no model.png: {e}"),
    }
    entries
}

/// Checks `table`, then writes `<dist>/<modelIdentifier>.fmu` from it and the cdylibs at
/// `libs` (platform, path). Returns the path written.
pub fn write_fmu(
    table: &ModelTable,
    libs: &[(Platform, PathBuf)],
    dist: &Path,
) -> Result<PathBuf, String> {
    check_table(table).map_err(|e| {
        format!(
            "the variable table of {} is invalid:\n{e}",
            table.model_identifier
        )
    })?;
    let mut binaries = Vec::new();
    for (platform, path) in libs {
        let bytes = std::fs::read(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
        if contains(&bytes, PROBE_MARKER) {
            return Err(format!(
                "{} is a panic-probe test build (feature panic-probe of trivial-fmu): not packaged",
                path.display()
            ));
        }
        binaries.push((*platform, bytes));
    }
    let bytes = zip_entries(&fmu_entries(table, binaries))?;
    std::fs::create_dir_all(dist).map_err(|e| format!("creating {}: {e}", dist.display()))?;
    let out = dist.join(format!("{}.fmu", table.model_identifier));
    std::fs::write(&out, bytes).map_err(|e| format!("writing {}: {e}", out.display()))?;
    Ok(out)
}

/// Text only a `panic-probe` test build of Trivial holds (its panic message).
const PROBE_MARKER: &[u8] = b"panic-probe test build";

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

/// The glibc baseline of the shipped binaries: they must load on glibc 2.17 and later.
pub const PORTABLE_TARGET: &str = "x86_64-unknown-linux-gnu.2.17";
/// The Rust target triple behind [`PORTABLE_TARGET`] (its output directory).
const TRIPLE: &str = "x86_64-unknown-linux-gnu";
/// Pinned PyPI packages that bring zig and cargo-zigbuild as binary wheels (as maturin does).
const ZIG_PACKAGES: [&str; 2] = ["ziglang==0.17.0", "cargo-zigbuild==0.24.0"];

/// Builds the release cdylibs of `packages` for [`PORTABLE_TARGET`] with cargo-zigbuild and
/// returns the directory that holds `lib<stem>.so`. Installs what it needs and says so: a
/// venv `target/zig-venv` with the pinned `ziglang` and `cargo-zigbuild` wheels (or, if the
/// cargo-zigbuild wheel cannot be had, `cargo install cargo-zigbuild --locked`).
///
/// If the portable build cannot be done, it says so loudly, builds for the host instead and
/// returns `<target>/release`: those binaries need this machine's glibc, and the portability
/// test (tests/python/test_hardening_portable.py) fails on them.
pub fn build_portable(
    root: &Path,
    target_dir: &Path,
    packages: &[&str],
) -> Result<PathBuf, String> {
    match zigbuild(root, target_dir, packages) {
        Ok(dir) => Ok(dir),
        Err(why) => {
            let bar = "!".repeat(78);
            eprintln!("\n{bar}\n!! PORTABLE BUILD FAILED: {why}");
            eprintln!("!! Falling back to a host build: these FMUs need this machine's glibc, not {PORTABLE_TARGET}.");
            eprintln!("!! The glibc-2.17 test will fail.\n{bar}\n");
            let release = target_dir.join("release");
            each_exported(
                packages,
                &release,
                &target_dir.join("fmu-libs"),
                LINUX64,
                |p| {
                    let mut build =
                        Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
                    build.current_dir(root).args(["build", "--release"]);
                    build.args(["-p", p, "--features", "export"]);
                    run_tool(&mut build, "cargo build --release")
                },
            )
        }
    }
}

/// Builds each FMU crate of `packages` on its own with its feature `export` (by `build`, into
/// `built`) and copies its library into `out` at once, returning `out`.
///
/// One build per crate, because cargo unifies features within a build: AUVMission links
/// AUVPlant's crate, which must stay without its C symbols there. The copy, because a later
/// build that links this crate again (without `export`) rewrites the library in cargo's
/// output directory.
pub fn each_exported(
    packages: &[&str],
    built: &Path,
    out: &Path,
    platform: Platform,
    mut build: impl FnMut(&str) -> Result<(), String>,
) -> Result<PathBuf, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    for p in packages {
        build(p)?;
        // The cdylib stem is the package name with `_` for `-` (as cargo names it).
        let name = platform.cargo_lib(&p.replace('-', "_"));
        std::fs::copy(built.join(&name), out.join(&name))
            .map_err(|e| format!("copying {}: {e}", built.join(&name).display()))?;
    }
    Ok(out.to_path_buf())
}

/// Makes sure `target/zig-venv` holds zig and cargo-zigbuild (pinned wheels, or cargo-zigbuild
/// built with `cargo install` if its wheel cannot be had); returns the venv's `bin`.
pub fn zig_tools(target_dir: &Path) -> Result<PathBuf, String> {
    let venv = target_dir.join("zig-venv");
    let bin = venv.join("bin");
    let python = bin.join("python");
    if !python.exists() {
        println!(
            "portable build: creating {} for zig and cargo-zigbuild",
            venv.display()
        );
        run_tool(
            Command::new("python3").args(["-m", "venv"]).arg(&venv),
            "python3 -m venv",
        )?;
    }
    let have = |pkg: &str| {
        Command::new(&python)
            .args(["-m", "pip", "show", "--quiet", pkg])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !(have("ziglang") && bin.join("cargo-zigbuild").exists()) {
        println!(
            "portable build: pip install {} into {}",
            ZIG_PACKAGES.join(" "),
            venv.display()
        );
        let mut pip = Command::new(&python);
        pip.args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
        ]);
        if run_tool(pip.args(ZIG_PACKAGES), "pip install ziglang cargo-zigbuild").is_err() {
            // The zig wheel is the part that cannot be replaced; cargo-zigbuild can be built.
            run_tool(
                Command::new(&python)
                    .args([
                        "-m",
                        "pip",
                        "install",
                        "--quiet",
                        "--disable-pip-version-check",
                    ])
                    .arg(ZIG_PACKAGES[0]),
                "pip install ziglang",
            )?;
        }
    }
    if !bin.join("cargo-zigbuild").exists() {
        println!("portable build: cargo install cargo-zigbuild --locked (no wheel)");
        run_tool(
            Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
                .args(["install", "cargo-zigbuild", "--locked", "--root"])
                .arg(&venv),
            "cargo install cargo-zigbuild",
        )?;
    }
    Ok(bin)
}

fn zigbuild(root: &Path, target_dir: &Path, packages: &[&str]) -> Result<PathBuf, String> {
    let bin = zig_tools(target_dir)?;
    let zigbuild = bin.join("cargo-zigbuild");
    // zig comes from the venv (`python -m ziglang`, which cargo-zigbuild finds through PATH).
    let path = std::env::join_paths(std::iter::once(bin.clone()).chain(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    )))
    .map_err(|e| format!("PATH: {e}"))?;
    println!(
        "portable build: cargo zigbuild --release --target {PORTABLE_TARGET} (glibc 2.17 baseline)"
    );
    let release = target_dir.join(TRIPLE).join("release");
    let out = target_dir.join(TRIPLE).join("fmu-libs");
    each_exported(packages, &release, &out, LINUX64, |p| {
        let mut build = Command::new(&zigbuild);
        build
            .current_dir(root)
            .env("PATH", &path)
            .env("CARGO_TARGET_DIR", target_dir)
            .args(["zigbuild", "--release", "--target", PORTABLE_TARGET])
            .args(["-p", p, "--features", "export"]);
        run_tool(&mut build, "cargo zigbuild")
    })
}

fn run_tool(cmd: &mut Command, what: &str) -> Result<(), String> {
    let status = cmd
        .status()
        .map_err(|e| format!("{what}: could not start: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn entries() -> Vec<(String, Vec<u8>)> {
        fmu_entries(
            &model_description::sample_table(),
            vec![
                (LINUX64, b"\x7fELF not really".to_vec()),
                (WIN64, b"MZ not really".to_vec()),
                (DARWIN64, b"\xca\xfe\xba\xbe not really".to_vec()),
            ],
        )
    }

    #[test]
    fn same_inputs_give_identical_bytes() {
        let a = zip_entries(&entries()).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1100));
        let b = zip_entries(&entries()).unwrap();
        assert_eq!(a, b);
        let mut other = entries();
        other[4].1.push(b' ');
        assert_ne!(a, zip_entries(&other).unwrap());
    }

    #[test]
    fn archive_holds_the_fmu_layout() {
        let bytes = zip_entries(&entries()).unwrap();
        let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
        let names: Vec<String> = zip.file_names().map(str::to_string).collect();
        assert_eq!(
            names,
            [
                "modelDescription.xml",
                "binaries/linux64/sample.so",
                "binaries/win64/sample.dll",
                "binaries/darwin64/sample.dylib",
                "documentation/index.html"
            ]
        );
        for i in 0..zip.len() {
            let mut f = zip.by_index(i).unwrap();
            assert_eq!(f.unix_mode(), Some(0o100644));
            let t = f.last_modified().unwrap();
            assert_eq!((t.year(), t.month(), t.day()), (1980, 1, 1));
            let mut data = Vec::new();
            f.read_to_end(&mut data).unwrap();
            assert_eq!(data, entries()[i].1);
        }
    }

    #[test]
    fn a_panic_probe_build_is_not_packaged() {
        let dir = std::env::temp_dir().join(format!("xtask-probe-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let dll = dir.join("trivial_fmu.dll");
        std::fs::write(&dll, b"MZ ... panic probe: (panic-probe test build) ...").unwrap();
        let table = model_description::sample_table();
        let err = write_fmu(&table, &[(WIN64, dll)], &dir).unwrap_err();
        assert!(err.contains("panic-probe test build"), "{err}");
        assert!(!dir.join("sample.fmu").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn invalid_table_is_not_packaged() {
        let mut table = model_description::sample_table();
        table.variables[2].start = model_description::Start::None;
        let dir = std::env::temp_dir().join(format!("xtask-test-{}", std::process::id()));
        let libs = [(LINUX64, PathBuf::from("/nonexistent.so"))];
        let err = write_fmu(&table, &libs, &dir).unwrap_err();
        assert!(err.contains("variable u: needs a start value"), "{err}");
        assert!(!dir.join("sample.fmu").exists());
    }
}
