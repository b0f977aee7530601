//! `auv-fmu`: trim, linearise and simulate the AUV from the command line.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use auv_fmu::cli::{linearize_report, simulate, trim_json, trim_report, OpenLoopRun, SpeedArg};
use auv_fmu::{CurrentParams, VehicleParams};

#[derive(Parser)]
#[command(
    name = "auv-fmu",
    version,
    about = "REMUS-class AUV model: trim, linearisation, open-loop runs"
)]
struct Cli {
    /// Vehicle parameter file (TOML, as written by `auv-fmu params --dump`); defaults otherwise.
    #[arg(long, global = true)]
    params: Option<PathBuf>,
    /// Named parameter profile: `paper` (the default set) or `remus100` (MODEL.md 12: mean fin
    /// pairs, fin roll damping, X_qq = -1.93, open-water propeller curves;
    /// profiles/remus100.toml).
    #[arg(long, global = true, conflicts_with = "params")]
    profile: Option<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Args, Clone, Copy)]
#[group(required = false, multiple = false)]
struct Speed {
    /// Speed through water in knots.
    #[arg(long)]
    knots: Option<f64>,
    /// Speed through water in m/s.
    #[arg(long)]
    speed: Option<f64>,
}

impl Speed {
    fn arg(self) -> SpeedArg {
        match (self.knots, self.speed) {
            (_, Some(mps)) => SpeedArg::Mps(mps),
            (Some(kn), None) => SpeedArg::Knots(kn),
            (None, None) => SpeedArg::Knots(4.0),
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Level-flight trim, printed beside the paper's table `ttrim`.
    Trim {
        #[command(flatten)]
        speed: Speed,
        /// One JSON object instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// A and B at the trim and the three subsystem transfer functions beside the paper's.
    Linearize {
        #[command(flatten)]
        speed: Speed,
        #[arg(long)]
        json: bool,
    },
    /// Open-loop run with step inputs; writes a CSV (columns with units).
    Simulate(SimulateArgs),
    /// Writes or checks a parameter file.
    Params {
        /// Print every parameter as TOML.
        #[arg(long)]
        dump: bool,
    },
}

#[derive(Args)]
struct SimulateArgs {
    /// Start at the level-flight trim (otherwise at rest, fins neutral).
    #[arg(long)]
    from_trim: bool,
    /// Start depth of the centre of buoyancy, m. Default: 50 m from trim (deep water), and
    /// from rest floating at the surface (the float equilibrium).
    #[arg(long)]
    depth: Option<f64>,
    #[command(flatten)]
    speed: Speed,
    /// Simulated time, s.
    #[arg(long, default_value_t = 60.0)]
    duration: f64,
    /// Step on both stern planes, deg (added to the trim value).
    #[arg(long, default_value_t = 0.0)]
    stern: f64,
    /// Step on both rudders, deg.
    #[arg(long, default_value_t = 0.0)]
    rudder: f64,
    /// Differential stern step, deg: +d on delta_s1, -d on delta_s2.
    #[arg(long, default_value_t = 0.0)]
    diff_stern: f64,
    /// Step on propeller speed, rpm.
    #[arg(long, default_value_t = 0.0)]
    rpm: f64,
    /// Time of the step, s.
    #[arg(long, default_value_t = 0.0)]
    at: f64,
    /// Constant current speed, m/s.
    #[arg(long, default_value_t = 0.0)]
    current: f64,
    /// Current direction from north towards east, deg.
    #[arg(long, default_value_t = 0.0)]
    current_dir: f64,
    /// Output interval, s.
    #[arg(long, default_value_t = 0.1)]
    dt: f64,
    /// Internal RK4 step, s.
    #[arg(long, default_value_t = 0.01)]
    h: f64,
    /// CSV file ("-" for standard output).
    #[arg(long, default_value = "-")]
    out: String,
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("auv-fmu: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), Box<dyn std::error::Error>> {
    let params = match &cli.params {
        Some(path) => {
            let text =
                std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
            VehicleParams::from_toml(&text)?
        }
        None => match &cli.profile {
            Some(name) => auv_fmu::profile::named(name)?,
            None => VehicleParams::default(),
        },
    };
    match cli.command {
        Command::Trim { speed, json } => {
            let text = if json {
                trim_json(&params, speed.arg())?
            } else {
                trim_report(&params, speed.arg())?
            };
            println!("{text}");
        }
        Command::Linearize { speed, json } => {
            println!("{}", linearize_report(&params, speed.arg(), json)?)
        }
        Command::Simulate(a) => {
            let run = OpenLoopRun {
                from_trim: a.from_trim,
                speed: a.speed.arg(),
                duration: a.duration,
                stern_deg: a.stern,
                rudder_deg: a.rudder,
                diff_stern_deg: a.diff_stern,
                rpm_step: a.rpm,
                step_at: a.at,
                current: CurrentParams {
                    U_c0: a.current,
                    beta_c: a.current_dir.to_radians(),
                    ..CurrentParams::default()
                },
                output_dt: a.dt,
                h: a.h,
                depth: a.depth,
            };
            let csv = simulate(&params, &run)?;
            if a.out == "-" {
                std::io::stdout().write_all(csv.as_bytes())?;
            } else {
                std::fs::write(&a.out, csv).map_err(|e| format!("{}: {e}", a.out))?;
            }
        }
        Command::Params { dump } => {
            if dump {
                print!("{}", params.to_toml());
            } else {
                params.validate()?;
                println!("parameters valid");
            }
        }
    }
    Ok(())
}
