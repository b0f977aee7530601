//! Debian packages that a build or test step needs: installed with apt-get when missing and
//! running as root; otherwise the step says which `apt-get install` line to run.

use std::path::Path;
use std::process::Command;

/// Whether this process runs as root (`id -u` is 0): only root may install packages.
pub fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| o.status.success() && String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// Whether dpkg lists `package` as installed.
fn installed(package: &str) -> bool {
    Command::new("dpkg-query")
        .args(["-W", "-f=${Status}", package])
        .output()
        .is_ok_and(|o| {
            o.status.success() && String::from_utf8_lossy(&o.stdout) == "install ok installed"
        })
}

/// Installs the Debian `packages` that are missing (root only), printing each command.
pub fn apt_install(packages: &[&str], why: &str) -> Result<(), String> {
    let missing: Vec<&str> = packages.iter().copied().filter(|p| !installed(p)).collect();
    if missing.is_empty() {
        return Ok(());
    }
    let hint = format!("{why}: apt-get install {}", missing.join(" "));
    if !Path::new("/usr/bin/apt-get").exists() {
        return Err(format!("not a Debian system (no apt-get); {hint}"));
    }
    if !is_root() {
        return Err(format!("not root, so not installing; {hint}"));
    }
    let mut install = vec!["install", "-y", "-q", "--no-install-recommends"];
    install.extend(&missing);
    for args in [&["update", "-q"][..], &install[..]] {
        println!("$ apt-get {}", args.join(" "));
        let status = Command::new("apt-get")
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()
            .map_err(|e| format!("apt-get: {e}; {hint}"))?;
        if !status.success() {
            return Err(format!("apt-get {} failed ({status}); {hint}", args[0]));
        }
    }
    Ok(())
}
