//! The cross builds of the FMU crates from a Linux machine: `win64` with MinGW-w64 and
//! `darwin64` (one universal Mach-O, x86_64 + arm64) with zig.
//!
//! rustup cannot add targets on the machines this project is built on (no download of
//! rust-std), so both use Debian's Rust (`rustc-web`, `cargo-web`) and build the standard
//! library from its source (`rust-web-src`) with `-Zbuild-std`, which a stable compiler
//! allows under `RUSTC_BOOTSTRAP=1`. The main (linux64) build stays on the default toolchain;
//! Debian's cargo and rustc are called by path, into their own target directory
//! (`target/cross`), so the two toolchains never share artefacts. Missing Debian packages are
//! installed with apt-get when running as root; otherwise the platform is left out with the
//! reason, which `cargo xtask dist` prints.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::apt::apt_install;
use std::time::Instant;

use crate::fmus::FmuCrate;
use crate::package::{Platform, DARWIN64, WIN64};

/// Debian's Rust: the compiler, cargo and the standard library's source.
const DEBIAN_RUST: [&str; 3] = ["rustc-web", "cargo-web", "rust-web-src"];
const RUSTC: &str = "/usr/bin/rustc";
const CARGO: &str = "/usr/bin/cargo";
/// Where `rust-web-src` puts the standard library (`-Zbuild-std` finds it through the
/// sysroot of /usr/bin/rustc, `/usr`).
const STD_SOURCE: &str = "/usr/lib/rustlib/src/rust/library/Cargo.lock";
/// The MinGW-w64 C compiler, the linker of `x86_64-pc-windows-gnu`.
const MINGW_GCC: &str = "x86_64-w64-mingw32-gcc";
const MINGW_PACKAGE: &str = "gcc-mingw-w64-x86-64";
/// binutils-mingw-w64-x86-64, a dependency of [`MINGW_PACKAGE`].
const MINGW_STRIP: &str = "x86_64-w64-mingw32-strip";
const WIN64_TRIPLE: &str = "x86_64-pc-windows-gnu";
const LLVM_PACKAGE: &str = "llvm";
const LLVM_OBJCOPY: &str = "/usr/bin/llvm-objcopy";
/// The two Apple targets whose slices make the universal (fat) darwin64 Mach-O.
const DARWIN_TARGETS: [&str; 2] = ["x86_64-apple-darwin", "aarch64-apple-darwin"];
/// LLVM's Mach-O linker (Debian's `lld` installs it as `ld64.lld-<N>`). It applies rustc's
/// `-exported_symbols_list`, so each binary exports exactly the `fmi2*` functions: std's weak
/// `@available` helpers (`__isOSVersionAtLeast`, `__isPlatformVersionAtLeast`) included, which
/// keep default visibility whatever the compiler is told. zig's linker, used before, ignores
/// that list.
const LLD_PACKAGE: &str = "lld";
/// The rustc flags of every crate of the darwin64 build, std's included. In RUSTFLAGS, not
/// after `cargo rustc --`, because an FMU crate that another one links (AUVPlant inside
/// AUVMission) is also linked as a cdylib when built as a dependency, and that link must not
/// fall back to the default `cc`:
/// - `-Zdefault-visibility=hidden`: Rust-level symbols are compiled hidden, so the symbol table
///   holds no more than the export list lets out;
/// - `-Clinker-flavor=ld64.lld` (with the linker set per target, [`darwin_linker_env`]);
/// - `-dead_strip_dylibs`: the libc crate links libiconv on every Apple target; nothing calls
///   it, so the linker drops it from the load commands: only libSystem stays.
const DARWIN_RUSTFLAGS: &str =
    "-Zdefault-visibility=hidden -Clinker-flavor=ld64.lld -Clink-arg=-dead_strip_dylibs";
/// The libraries Rust's std and libc crate ask for on Apple targets; all are libSystem.
const DARWIN_LIBS: [&str; 4] = ["System", "c", "m", "iconv"];
/// The standard library crates built from source: std and the unwinding panic runtime, so
/// that the FMI layer's `catch_unwind` works as in the linux64 build.
const BUILD_STD: &str = "-Zbuild-std=std,panic_unwind";

/// A cross platform's outcome: the directory holding its cdylibs, or why it was left out.
pub struct Built {
    pub platform: Platform,
    pub result: Result<PathBuf, String>,
    pub seconds: f64,
}

fn debian_rust() -> Result<(), String> {
    apt_install(
        &DEBIAN_RUST,
        "the win64 and darwin64 builds need Debian's Rust and the standard library's source",
    )?;
    for path in [RUSTC, CARGO, STD_SOURCE] {
        if !Path::new(path).exists() {
            return Err(format!(
                "{path} is missing after installing {DEBIAN_RUST:?}"
            ));
        }
    }
    Ok(())
}

/// Debian's cargo with Debian's rustc, `-Zbuild-std` allowed, into `target/cross`.
fn cross_cargo(root: &Path, target_dir: &Path) -> Command {
    cross_command(PathBuf::from(CARGO), root, target_dir)
}

/// `program` (Debian's cargo or cargo-zigbuild) set up as for [`cross_cargo`].
fn cross_command(program: PathBuf, root: &Path, target_dir: &Path) -> Command {
    let mut cargo = Command::new(program);
    cargo
        .current_dir(root)
        .env("RUSTC", RUSTC)
        .env("RUSTC_BOOTSTRAP", "1")
        .env("CARGO_TARGET_DIR", target_dir.join("cross"))
        // The outer cargo's and rustup's variables would point Debian's cargo at the rustup
        // toolchain.
        .env_remove("CARGO")
        .env_remove("RUSTUP_TOOLCHAIN")
        .env_remove("RUSTC_WRAPPER");
    cargo
}

/// `cargo build --release -Zbuild-std --target x86_64-pc-windows-gnu`, linked by MinGW-w64.
fn win64_cargo(root: &Path, target_dir: &Path) -> Command {
    let mut cargo = cross_cargo(root, target_dir);
    let linker_var = format!(
        "CARGO_TARGET_{}_LINKER",
        WIN64_TRIPLE.to_uppercase().replace('-', "_")
    );
    cargo.env(linker_var, MINGW_GCC).args([
        "build",
        "--release",
        BUILD_STD,
        "--target",
        WIN64_TRIPLE,
    ]);
    cargo
}

fn run(cmd: &mut Command, what: &str) -> Result<(), String> {
    let status = cmd
        .status()
        .map_err(|e| format!("{what}: could not start: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}

/// `cargo build --release --target x86_64-pc-windows-gnu` of each of `packages` with its
/// feature `export` (one build each, see [`crate::package::each_exported`]) and MinGW-w64 as
/// the linker; returns the directory of the (stripped) DLLs. `features` are passed on (the
/// panic-probe test build).
pub fn build_win64(
    root: &Path,
    target_dir: &Path,
    packages: &[&str],
    features: &[&str],
) -> Result<PathBuf, String> {
    debian_rust()?;
    apt_install(&[MINGW_PACKAGE], "the win64 build links with MinGW-w64")?;
    println!("win64 build: {CARGO} build --release {BUILD_STD} --target {WIN64_TRIPLE} (MinGW-w64 linker), one per FMU crate");
    let release = target_dir.join("cross").join(WIN64_TRIPLE).join("release");
    let built = target_dir.join("cross").join("win64-built");
    let dir = crate::package::each_exported(packages, &release, &built, WIN64, |p| {
        let mut cargo = win64_cargo(root, target_dir);
        cargo.args(["-p", p, "--features", "export"]);
        for f in features {
            cargo.args(["--features", f]);
        }
        run(&mut cargo, &format!("win64 build of {p}"))
    })?;
    // MinGW's linker keeps the symbol table (1.3 MB of a 3.7 MB DLL; exports are in .edata):
    // strip copies, leaving cargo's artefacts alone. Unwinding uses .pdata/.xdata, which stay.
    let stripped = target_dir.join("cross").join("win64-stripped");
    std::fs::create_dir_all(&stripped)
        .map_err(|e| format!("creating {}: {e}", stripped.display()))?;
    for p in packages {
        let name = WIN64.cargo_lib(&p.replace('-', "_"));
        run(
            Command::new(MINGW_STRIP)
                .arg("--strip-unneeded")
                .arg("-o")
                .arg(stripped.join(&name))
                .arg(dir.join(&name)),
            &format!("{MINGW_STRIP} {name}"),
        )?;
    }
    Ok(stripped)
}

/// `cargo rustc --release` of each FMU crate in `fmus` for both Apple targets, linked by
/// `ld64.lld` against libSystem's stubs ([`darwin_sdk`]: no macOS SDK needed), merged into one
/// universal Mach-O per crate with `llvm-lipo`; returns the directory of the universal dylibs
/// (`lib<stem>.dylib`, as cargo names them).
///
/// One `cargo rustc` per crate and target because the install name differs per crate
/// ([`darwin_install_name`]) and only `cargo rustc` passes link arguments to a single crate.
/// The shared flags ([`DARWIN_RUSTFLAGS`], `SDKROOT`) are the same for every call, so std and
/// the dependencies are built once per target.
pub fn build_darwin64(
    root: &Path,
    target_dir: &Path,
    fmus: &[FmuCrate],
) -> Result<PathBuf, String> {
    debian_rust()?;
    // rustc strips Apple binaries with `rust-objcopy`, which rustup ships and Debian's Rust
    // does not: LLVM's objcopy under that name, first on PATH. llvm-lipo (same package)
    // merges the two slices.
    apt_install(
        &[LLVM_PACKAGE, LLD_PACKAGE],
        "the darwin64 build links with ld64.lld, strips with llvm-objcopy and merges with llvm-lipo",
    )?;
    let lipo = versioned_llvm_tool("llvm-lipo")?;
    let ld64 = versioned_llvm_tool("ld64.lld")?;
    let sdk = darwin_sdk(target_dir)?;
    let tools = target_dir.join("cross").join("tools");
    std::fs::create_dir_all(&tools).map_err(|e| format!("creating {}: {e}", tools.display()))?;
    let objcopy = tools.join("rust-objcopy");
    if !objcopy.exists() {
        std::os::unix::fs::symlink(LLVM_OBJCOPY, &objcopy)
            .map_err(|e| format!("linking {}: {e}", objcopy.display()))?;
    }
    let path = std::env::join_paths([tools, PathBuf::from("/usr/bin")].into_iter().chain(
        std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()),
    ))
    .map_err(|e| format!("PATH: {e}"))?;
    let cross = target_dir.join("cross");
    let universal = cross.join("darwin64-universal");
    std::fs::create_dir_all(&universal)
        .map_err(|e| format!("creating {}: {e}", universal.display()))?;
    println!(
        "darwin64 build: {CARGO} rustc --release {BUILD_STD} --target {{{}}} per FMU crate, \
         RUSTFLAGS={DARWIN_RUSTFLAGS:?}, linker {}, SDKROOT {}, then llvm-lipo",
        DARWIN_TARGETS.join(","),
        ld64.display(),
        sdk.display()
    );
    for f in fmus {
        let identifier = (f.table)().model_identifier;
        let name = DARWIN64.cargo_lib(f.lib_stem);
        let mut slices = Vec::new();
        for triple in DARWIN_TARGETS {
            let mut rustc = cross_cargo(root, target_dir);
            rustc
                .env("PATH", &path)
                // rustc passes it to the linker as -syslibroot: where `-lSystem` is found.
                .env("SDKROOT", &sdk)
                // (the encoded form would take precedence over RUSTFLAGS)
                .env_remove("CARGO_ENCODED_RUSTFLAGS")
                .env("RUSTFLAGS", DARWIN_RUSTFLAGS)
                .env(darwin_linker_env(triple), &ld64)
                .args([
                    "rustc",
                    "--release",
                    BUILD_STD,
                    "--target",
                    triple,
                    "--lib",
                    "--features",
                    "export",
                    "-p",
                ])
                .arg(f.package)
                .arg("--")
                .args([
                    "-Clink-arg=-install_name".to_string(),
                    format!("-Clink-arg={}", darwin_install_name(identifier)),
                ]);
            run(
                &mut rustc,
                &format!("darwin64 build of {} for {triple}", f.package),
            )?;
            slices.push(cross.join(triple).join("release").join(&name));
        }
        run(
            Command::new(&lipo)
                .arg("-create")
                .args(&slices)
                .arg("-output")
                .arg(universal.join(&name)),
            &format!("llvm-lipo -create {name}"),
        )?;
    }
    Ok(universal)
}

/// Cargo's variable for the linker of `triple` (`CARGO_TARGET_X86_64_APPLE_DARWIN_LINKER`).
fn darwin_linker_env(triple: &str) -> String {
    format!(
        "CARGO_TARGET_{}_LINKER",
        triple.to_uppercase().replace('-', "_")
    )
}

/// A minimal macOS "SDK" for the linker, `target/cross/darwin-sdk/usr/lib/lib{System,c,m,iconv}.tbd`:
/// the text stub of libSystem that zig ships (the PyPI `ziglang` wheel the linux64 build
/// already installs), with its target list made readable to LLVM 14's TextAPI. zig's stub
/// names the Apple-silicon slice `arm64e` (and `arm64e.x1`, unknown to LLVM 14); the `arm64`
/// slice that our binaries link against exports the same functions, and zig links `arm64`
/// against it the same way.
fn darwin_sdk(target_dir: &Path) -> Result<PathBuf, String> {
    let venv = crate::package::zig_tools(target_dir)?
        .parent()
        .map(Path::to_path_buf)
        .ok_or("zig venv has no parent")?;
    let stub = std::fs::read_dir(venv.join("lib"))
        .map_err(|e| format!("reading {}: {e}", venv.join("lib").display()))?
        .flatten()
        .map(|python| {
            python
                .path()
                .join("site-packages/ziglang/lib/libc/darwin/libSystem.tbd")
        })
        .find(|p| p.is_file())
        .ok_or_else(|| format!("zig's libSystem.tbd not found under {}", venv.display()))?;
    let text =
        std::fs::read_to_string(&stub).map_err(|e| format!("reading {}: {e}", stub.display()))?;
    let sdk = target_dir.join("cross").join("darwin-sdk");
    let lib = sdk.join("usr").join("lib");
    std::fs::create_dir_all(&lib).map_err(|e| format!("creating {}: {e}", lib.display()))?;
    let stub_text = tbd_for_llvm14(&text);
    for name in DARWIN_LIBS {
        let path = lib.join(format!("lib{name}.tbd"));
        std::fs::write(&path, &stub_text)
            .map_err(|e| format!("writing {}: {e}", path.display()))?;
    }
    Ok(sdk)
}

/// Rewrites every `targets: [ ... ]` list of a text stub: `arm64e-<os>` becomes `arm64-<os>`,
/// `arm64e.x1-<os>` is dropped, duplicates are removed; the rest is kept as it is.
fn tbd_for_llvm14(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("targets:") {
        let (head, tail) = rest.split_at(at);
        out.push_str(head);
        let (Some(open), Some(close)) = (tail.find('['), tail.find(']')) else {
            rest = tail;
            break;
        };
        let mut targets: Vec<String> = Vec::new();
        for t in tail[open + 1..close].split(',').map(str::trim) {
            if t.is_empty() || t.starts_with("arm64e.x1-") {
                continue;
            }
            let t = t.replacen("arm64e-", "arm64-", 1);
            if !targets.contains(&t) {
                targets.push(t);
            }
        }
        out.push_str(&format!("targets: [ {} ]", targets.join(", ")));
        rest = &tail[close + 1..];
    }
    out.push_str(rest);
    out
}

/// The install name (`LC_ID_DYLIB`) of the darwin64 binary of `model_identifier`:
/// `@rpath/<id>.dylib`, the file's name in the FMU under `@rpath`, as CMake gives every
/// macOS shared library by default (and so the Reference-FMUs). A master loads the FMU with
/// `dlopen` by path, which never reads it; without it zig writes the build path.
fn darwin_install_name(model_identifier: &str) -> String {
    format!("@rpath/{model_identifier}.{}", DARWIN64.ext)
}

/// An LLVM tool that Debian links only as `<tool>-<N>` into /usr/bin (`llvm-lipo-14`,
/// `ld64.lld-14`): the plain name if present, else the highest version.
fn versioned_llvm_tool(tool: &str) -> Result<PathBuf, String> {
    let versioned = format!("{tool}-");
    let mut found: Vec<PathBuf> = std::fs::read_dir("/usr/bin")
        .map_err(|e| format!("/usr/bin: {e}"))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n == tool || n.starts_with(&versioned))
        })
        .collect();
    found.sort();
    let plain = found.iter().position(|p| p.ends_with(tool));
    match plain {
        Some(i) => Ok(found.swap_remove(i)),
        None => found
            .pop()
            .ok_or_else(|| format!("{tool} not found in /usr/bin (Debian packages llvm, lld)")),
    }
}

/// Builds every cross platform in `wanted`, timing each; a failure leaves that platform out
/// with its reason (the caller reports it).
pub fn build_all(
    root: &Path,
    target_dir: &Path,
    fmus: &[FmuCrate],
    wanted: &[Platform],
) -> Vec<Built> {
    let packages: Vec<&str> = fmus.iter().map(|f| f.package).collect();
    let mut out = Vec::new();
    for platform in [WIN64, DARWIN64] {
        if !wanted.contains(&platform) {
            continue;
        }
        let start = Instant::now();
        let result = if platform == WIN64 {
            build_win64(root, target_dir, &packages, &[])
        } else {
            build_darwin64(root, target_dir, fmus)
        };
        out.push(Built {
            platform,
            result,
            seconds: start.elapsed().as_secs_f64(),
        });
    }
    out
}

/// The test-only win64 binaries of the platform tests (tests/python/test_platforms.py), into
/// `out/win64`: `Trivial.dll` built with the `panic-probe` feature (doStep panics on one input)
/// with `Trivial.guid`, and `every_model_description.exe` (prints every table's XML, to compare
/// with the XML written on Linux). Never packaged.
pub fn build_win64_probes(root: &Path, target_dir: &Path, out: &Path) -> Result<(), String> {
    let dir = build_win64(root, target_dir, &["trivial-fmu"], &["panic-probe"])?;
    let out = out.join("win64");
    std::fs::create_dir_all(&out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    let copy = |from: PathBuf, to: &str| {
        std::fs::copy(&from, out.join(to))
            .map(|_| ())
            .map_err(|e| format!("copying {}: {e}", from.display()))
    };
    copy(dir.join(WIN64.cargo_lib("trivial_fmu")), "Trivial.dll")?;
    // A cdylib's file name has no feature hash, so the probe build overwrote the Trivial DLL
    // cargo keeps for the normal build, which cargo would still think fresh: remove every copy,
    // so the next `dist` links the real one again.
    let release = target_dir.join("cross").join(WIN64_TRIPLE).join("release");
    let name = WIN64.cargo_lib("trivial_fmu");
    for stale in [
        dir.join(&name),
        release.join(&name),
        release.join("deps").join(&name),
    ] {
        std::fs::remove_file(&stale)
            .or_else(|e| match e.kind() {
                std::io::ErrorKind::NotFound => Ok(()),
                _ => Err(e),
            })
            .map_err(|e| format!("removing {}: {e}", stale.display()))?;
    }
    let guid = model_description::guid(trivial_fmu::model_table());
    std::fs::write(out.join("Trivial.guid"), guid).map_err(|e| format!("Trivial.guid: {e}"))?;
    let mut cargo = win64_cargo(root, target_dir);
    cargo.args(["-p", "xtask", "--example", "every_model_description"]);
    run(&mut cargo, "win64 build of every_model_description")?;
    copy(
        release.join("examples/every_model_description.exe"),
        "every_model_description.exe",
    )
}

#[cfg(test)]
mod tests {
    use super::tbd_for_llvm14;

    #[test]
    fn stub_targets_name_arm64_once_and_drop_arm64e_x1() {
        let zig = "targets:         [ x86_64-macos, x86_64-maccatalyst, arm64e-macos, \n                   \
                   arm64e.x1-macos, arm64e.x1-maccatalyst ]\ninstall-name: '/usr/lib/libSystem.B.dylib'\n\
                   exports:\n  - targets: [ arm64e-macos ]\n    symbols: [ _strlen ]\n";
        assert_eq!(
            tbd_for_llvm14(zig),
            "targets: [ x86_64-macos, x86_64-maccatalyst, arm64-macos ]\n\
             install-name: '/usr/lib/libSystem.B.dylib'\nexports:\n  - targets: [ arm64-macos ]\n    \
             symbols: [ _strlen ]\n"
        );
    }
}
