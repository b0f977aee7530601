//! Smoke check and demo of a packaged FMU: load it, run its default experiment, say what the
//! run shows and plot it.
//!
//! Two masters: fmpy from the workspace's `.venv` (created from requirements-test.txt if
//! missing), which runs `demo/demo.py`: the run in words and a PNG per FMU in `dist/demo/`
//! (track, depth, attitude, fins); or, when Python cannot be had, a minimal FMI 2.0 master in
//! Rust that `dlopen`s the FMU's shared library (extracted from the `.fmu`) and calls the C
//! `fmi2*` functions: Co-Simulation with fixed communication steps, and Model Exchange with
//! Heun's method, each over the default experiment (no plot).

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

use model_description::{Causality, Kind, ModelTable};

use crate::package::PLATFORM;

/// Runs the default experiment of `fmu` (built from `table`) and returns what it showed: a
/// paragraph and the path of its plot (fmpy), or a one-line summary (native master).
pub fn smoke_check(root: &Path, table: &ModelTable, fmu: &Path) -> Result<String, String> {
    match demo_python(root) {
        Some(python) => smoke_fmpy(&python, table, fmu),
        None => smoke_native(root, table, fmu),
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
                    println!("demo: no fmpy; the native master runs the FMUs, without plots");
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

// ---- the native master -------------------------------------------------------------------

type Component = *mut c_void;
type Status = c_int;
const OK: Status = 0;
const WARNING: Status = 1;
const MODEL_EXCHANGE: c_int = 0;
const CO_SIMULATION: c_int = 1;

/// `fmi2CallbackLogger` is variadic in C. Rust cannot define a variadic function on stable,
/// so this takes only the fixed arguments: on x86-64 System V (the only platform packaged,
/// linux64) a variadic caller passes them exactly as for a non-variadic function. The message
/// is printed unformatted (it may contain `%` directives).
unsafe extern "C" fn logger(
    _env: *mut c_void,
    instance: *const c_char,
    status: Status,
    category: *const c_char,
    message: *const c_char,
) {
    if status > WARNING {
        let s = |p: *const c_char| {
            if p.is_null() {
                String::new()
            } else {
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        eprintln!(
            "  [{}] status {status} {}: {}",
            s(instance),
            s(category),
            s(message)
        );
    }
}

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    unsafe { calloc(n, size) }
}

unsafe extern "C" fn release(p: *mut c_void) {
    unsafe { free(p) }
}

#[repr(C)]
struct Callbacks {
    logger: unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char),
    allocate_memory: unsafe extern "C" fn(usize, usize) -> *mut c_void,
    free_memory: unsafe extern "C" fn(*mut c_void),
    step_finished: *const c_void,
    component_environment: *mut c_void,
}

#[repr(C)]
#[derive(Default)]
struct EventInfo {
    new_discrete_states_needed: c_int,
    terminate_simulation: c_int,
    nominals_changed: c_int,
    values_changed: c_int,
    next_event_time_defined: c_int,
    next_event_time: f64,
}

/// Percent-encodes a local path into a `file:///` URI.
fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for b in path.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

/// Extracts `binaries/linux64/<id>.so` of the FMU into a scratch directory.
fn extract_so(root: &Path, table: &ModelTable, fmu: &Path) -> Result<(PathBuf, PathBuf), String> {
    let id = table.model_identifier;
    let file = std::fs::File::open(fmu).map_err(|e| format!("opening {}: {e}", fmu.display()))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let entry = format!("binaries/{PLATFORM}/{id}.so");
    let mut data = Vec::new();
    zip.by_name(&entry)
        .map_err(|e| format!("{}: {entry}: {e}", fmu.display()))?
        .read_to_end(&mut data)
        .map_err(|e| format!("{}: {entry}: {e}", fmu.display()))?;
    let dir = root.join("target/xtask-smoke").join(id);
    let bin = dir.join("binaries").join(PLATFORM);
    let resources = dir.join("resources");
    for d in [&bin, &resources] {
        std::fs::create_dir_all(d).map_err(|e| format!("creating {}: {e}", d.display()))?;
    }
    // A fresh file name per run: dlopen of a path already loaded returns the old library.
    let so = bin.join(format!("{id}-{}.so", std::process::id()));
    std::fs::write(&so, data).map_err(|e| format!("writing {}: {e}", so.display()))?;
    Ok((so, resources))
}

struct Fmi<'l> {
    lib: &'l libloading::Library,
}

impl<'l> Fmi<'l> {
    fn sym<T: Copy>(&self, name: &str) -> Result<T, String> {
        let cname = format!("{name}\0");
        // SAFETY: the caller names the FMI 2.0 function whose C signature T is.
        unsafe { self.lib.get::<T>(cname.as_bytes()) }
            .map(|s| *s)
            .map_err(|e| format!("symbol {name}: {e}"))
    }
}

fn check(name: &str, status: Status) -> Result<(), String> {
    if status == OK || status == WARNING {
        Ok(())
    } else {
        Err(format!("{name} returned status {status}"))
    }
}

/// Which master ran and how far it got.
struct Run {
    time: f64,
    steps: u64,
    outputs: Vec<(String, f64)>,
}

fn run(fmi: &Fmi, table: &ModelTable, resources: &Path, fmu_type: c_int) -> Result<Run, String> {
    type Instantiate = unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const Callbacks,
        c_int,
        c_int,
    ) -> Component;
    type Setup = unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> Status;
    type Simple = unsafe extern "C" fn(Component) -> Status;
    type GetReal = unsafe extern "C" fn(Component, *const u32, usize, *mut f64) -> Status;
    type Free = unsafe extern "C" fn(Component);
    type DoStep = unsafe extern "C" fn(Component, f64, f64, c_int) -> Status;
    type NewDiscrete = unsafe extern "C" fn(Component, *mut EventInfo) -> Status;
    type SetTime = unsafe extern "C" fn(Component, f64) -> Status;
    type States = unsafe extern "C" fn(Component, *mut f64, usize) -> Status;
    type SetStates = unsafe extern "C" fn(Component, *const f64, usize) -> Status;
    type Completed = unsafe extern "C" fn(Component, c_int, *mut c_int, *mut c_int) -> Status;

    let instantiate: Instantiate = fmi.sym("fmi2Instantiate")?;
    let free_instance: Free = fmi.sym("fmi2FreeInstance")?;
    let guid = CString::new(model_description::guid(table)).unwrap();
    let name = CString::new(format!("{}-smoke", table.model_identifier)).unwrap();
    let uri = CString::new(file_uri(resources)).map_err(|e| e.to_string())?;
    let callbacks = Callbacks {
        logger,
        allocate_memory: allocate,
        free_memory: release,
        step_finished: std::ptr::null(),
        component_environment: std::ptr::null_mut(),
    };
    // SAFETY: FMI 2.0 calls with the signatures of fmi2Functions.h; the strings and the
    // callbacks outlive the instance, which is freed before returning.
    let c = unsafe {
        instantiate(
            name.as_ptr(),
            fmu_type,
            guid.as_ptr(),
            uri.as_ptr(),
            &callbacks,
            0,
            0,
        )
    };
    if c.is_null() {
        return Err("fmi2Instantiate returned NULL".into());
    }
    let result = (|| -> Result<Run, String> {
        let d = table.default_experiment;
        let setup: Setup = fmi.sym("fmi2SetupExperiment")?;
        let enter_init: Simple = fmi.sym("fmi2EnterInitializationMode")?;
        let exit_init: Simple = fmi.sym("fmi2ExitInitializationMode")?;
        let terminate: Simple = fmi.sym("fmi2Terminate")?;
        let get_real: GetReal = fmi.sym("fmi2GetReal")?;
        let steps = ((d.stop_time - d.start_time) / d.step_size)
            .round()
            .max(1.0) as u64;
        let h = (d.stop_time - d.start_time) / steps as f64;
        unsafe {
            check(
                "fmi2SetupExperiment",
                setup(c, 1, d.tolerance, d.start_time, 1, d.stop_time),
            )?;
            check("fmi2EnterInitializationMode", enter_init(c))?;
            check("fmi2ExitInitializationMode", exit_init(c))?;
        }
        let mut t = d.start_time;
        if fmu_type == CO_SIMULATION {
            let do_step: DoStep = fmi.sym("fmi2DoStep")?;
            for i in 0..steps {
                let step = unsafe { do_step(c, t, h, 1) };
                check(&format!("fmi2DoStep at t={t}"), step)?;
                t = d.start_time + (i + 1) as f64 * h;
            }
        } else {
            let new_discrete: NewDiscrete = fmi.sym("fmi2NewDiscreteStates")?;
            let enter_ct: Simple = fmi.sym("fmi2EnterContinuousTimeMode")?;
            let set_time: SetTime = fmi.sym("fmi2SetTime")?;
            let get_x: States = fmi.sym("fmi2GetContinuousStates")?;
            let get_dx: States = fmi.sym("fmi2GetDerivatives")?;
            let set_x: SetStates = fmi.sym("fmi2SetContinuousStates")?;
            let completed: Completed = fmi.sym("fmi2CompletedIntegratorStep")?;
            let nx = table.states().len();
            let (mut x, mut dx) = (vec![0.0; nx], vec![0.0; nx]);
            unsafe {
                let mut info = EventInfo {
                    new_discrete_states_needed: 1,
                    ..Default::default()
                };
                while info.new_discrete_states_needed != 0 {
                    info = EventInfo::default();
                    check("fmi2NewDiscreteStates", new_discrete(c, &mut info))?;
                    if info.terminate_simulation != 0 {
                        return Err("the FMU terminated the simulation at initialisation".into());
                    }
                }
                check("fmi2EnterContinuousTimeMode", enter_ct(c))?;
                for i in 0..steps {
                    check("fmi2GetContinuousStates", get_x(c, x.as_mut_ptr(), nx))?;
                    check("fmi2GetDerivatives", get_dx(c, dx.as_mut_ptr(), nx))?;
                    t = d.start_time + (i + 1) as f64 * h;
                    // Heun's method (explicit trapezoid): explicit Euler is unstable on
                    // lightly damped oscillators such as the AUV's roll mode.
                    let predicted: Vec<f64> =
                        x.iter().zip(&dx).map(|(xi, dxi)| xi + h * dxi).collect();
                    check("fmi2SetTime", set_time(c, t))?;
                    check("fmi2SetContinuousStates", set_x(c, predicted.as_ptr(), nx))?;
                    let mut dx_end = vec![0.0; nx];
                    check("fmi2GetDerivatives", get_dx(c, dx_end.as_mut_ptr(), nx))?;
                    for ((xi, d0), d1) in x.iter_mut().zip(&dx).zip(&dx_end) {
                        *xi += 0.5 * h * (d0 + d1);
                    }
                    check("fmi2SetContinuousStates", set_x(c, x.as_ptr(), nx))?;
                    let (mut enter_event, mut stop) = (0, 0);
                    check(
                        "fmi2CompletedIntegratorStep",
                        completed(c, 1, &mut enter_event, &mut stop),
                    )?;
                    if stop != 0 {
                        return Err(format!("the FMU terminated the simulation at t={t}"));
                    }
                }
            }
        }
        let outputs: Vec<(&str, u32)> = table
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output && matches!(v.kind, Kind::Real { .. }))
            .map(|v| (v.name, v.vr))
            .take(4)
            .collect();
        let vrs: Vec<u32> = outputs.iter().map(|o| o.1).collect();
        let mut values = vec![0.0; vrs.len()];
        unsafe {
            check(
                "fmi2GetReal",
                get_real(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()),
            )?;
            check("fmi2Terminate", terminate(c))?;
        }
        if let Some((n, v)) = outputs.iter().zip(&values).find(|(_, v)| !v.is_finite()) {
            return Err(format!("output {} is {v} at the end", n.0));
        }
        Ok(Run {
            time: t,
            steps,
            outputs: outputs
                .iter()
                .zip(values)
                .map(|(o, v)| (o.0.to_string(), v))
                .collect(),
        })
    })();
    unsafe { free_instance(c) };
    result
}

fn smoke_native(root: &Path, table: &ModelTable, fmu: &Path) -> Result<String, String> {
    let (so, resources) = extract_so(root, table, fmu)?;
    // SAFETY: loading the FMU's library runs its initialisers; it is our own build.
    let lib = unsafe { libloading::Library::new(&so) }
        .map_err(|e| format!("loading {}: {e}", so.display()))?;
    let fmi = Fmi { lib: &lib };
    let version: unsafe extern "C" fn() -> *const c_char = fmi.sym("fmi2GetVersion")?;
    let version = unsafe { CStr::from_ptr(version()) }
        .to_string_lossy()
        .into_owned();
    if version != "2.0" {
        return Err(format!("fmi2GetVersion returned {version:?}"));
    }
    let mut parts = Vec::new();
    let caps = table.capabilities;
    for (present, kind, label) in [
        (caps.co_simulation, CO_SIMULATION, "CS"),
        (caps.model_exchange, MODEL_EXCHANGE, "ME (Heun)"),
    ] {
        if !present {
            continue;
        }
        let r = run(&fmi, table, &resources, kind).map_err(|e| {
            format!(
                "{} smoke check of {} failed: {e}",
                label, table.model_identifier
            )
        })?;
        let values: Vec<String> = r
            .outputs
            .iter()
            .map(|(n, v)| format!("{n}={v:.6}"))
            .collect();
        parts.push(format!(
            "{label} t={} steps={} {}",
            r.time,
            r.steps,
            values.join(" ")
        ));
    }
    drop(lib);
    let _ = std::fs::remove_file(&so);
    Ok(format!("native: {}", parts.join("; ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_are_percent_encoded() {
        assert_eq!(
            file_uri(Path::new("/a b/ü/res")),
            "file:///a%20b/%C3%BC/res"
        );
    }
}
