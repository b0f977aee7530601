//! The `fmi`-crate import tests of `tests/fmi-import`: a separate Cargo package (its own
//! `[workspace]`), because the `fmi` crate's `fmi-sys` runs bindgen, which needs libclang.
//! `cargo test --workspace` never builds it; `cargo xtask test` installs libclang where it is
//! missing (Debian's `libclang-dev`, as root) and runs it against `dist/`.

use std::path::Path;
use std::process::Command;

use crate::run;

/// The package's directory, relative to the workspace root.
pub const PACKAGE_DIR: &str = "tests/fmi-import";

/// What provides libclang here, or `None` if bindgen would not find it.
///
/// `LIBCLANG_PATH` (bindgen's own override) wins. On Debian and Ubuntu the test is the package
/// `libclang-dev`: the runtime library alone (`libclang1-N`) lacks clang's builtin headers
/// (`stddef.h`), without which bindgen fails on the FMI headers. Elsewhere, a `libclang` in the
/// linker cache counts.
fn libclang_found() -> Option<String> {
    if let Some(p) = std::env::var_os("LIBCLANG_PATH").filter(|p| !p.is_empty()) {
        return Some(format!("LIBCLANG_PATH={}", p.to_string_lossy()));
    }
    if let Ok(out) = Command::new("dpkg-query")
        .args(["-W", "-f=${Status} ${Version}", "libclang-dev"])
        .output()
    {
        let text = String::from_utf8_lossy(&out.stdout);
        return (out.status.success() && text.starts_with("install ok installed"))
            .then(|| format!("libclang-dev {}", text.rsplit(' ').next().unwrap_or("")));
    }
    let out = Command::new("ldconfig").arg("-p").output().ok()?;
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::trim)
        .find(|l| {
            // libclang.so*, libclang-14.so*; not libclang-cpp (the C++ library, no C API).
            l.strip_prefix("libclang").is_some_and(|rest| {
                rest.starts_with(".so")
                    || rest
                        .strip_prefix('-')
                        .is_some_and(|v| v.starts_with(|c: char| c.is_ascii_digit()))
            })
        })
        .map(|l| l.split(" => ").last().unwrap_or(l).to_string())
}

/// Installs `libclang-dev` with apt-get (root only).
fn install_libclang() -> Result<(), String> {
    let hint = "the fmi-import tests need libclang for bindgen: install Debian's libclang-dev \
                (apt-get install libclang-dev) or set LIBCLANG_PATH to the directory of libclang.so";
    crate::apt::apt_install(&["libclang-dev"], hint)?;
    libclang_found().map(|_| ()).ok_or_else(|| {
        format!("apt-get installed libclang-dev, yet libclang is still not found: {hint}")
    })
}

/// Makes sure libclang is there, then runs the package's tests (release) against `dist`.
pub fn run_tests(root: &Path, dist: &Path) -> Result<(), String> {
    match libclang_found() {
        Some(found) => println!("libclang: {found}"),
        None => {
            println!("libclang not found: installing libclang-dev");
            install_libclang()?;
        }
    }
    let mut t = crate::cargo();
    t.args(["test", "--release", "--manifest-path"])
        .arg(root.join(PACKAGE_DIR).join("Cargo.toml"))
        .env("AUV_FMU_DIST", dist);
    run(
        t,
        &format!("cargo test --manifest-path {PACKAGE_DIR}/Cargo.toml"),
    )
}
