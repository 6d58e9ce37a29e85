//! The command line, one file per command (as Rerun's CLI keeps them): [`fly`], [`gains`], [`check`], [`export`],
//! [`sim_drone`], [`replay`] and [`window`] (the operator's window, the default, or `--headless`). The flights themselves
//! are run by the library ([`crate::runner`]); this module parses, prints and chooses exit codes.
//!
//! Exit codes ([`ExitCode`]): 0 success; 1 a check or the flight failed; 2 bad input (a file, a flag, an
//! existing file that is never overwritten); 3 the operating system refused (a socket, a write, the display
//! for a screenshot, the recording's I/O).

pub mod check;
pub mod compare;
pub mod export;
pub mod fly;
pub mod gains;
pub mod missions;
pub mod replay;
pub mod sim_drone;
pub mod window;

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use crate::files::FileError;
use crate::runner::RunError;
use crate::telemetry::TelemetryError;

pub use self::fly::{FlyArgs, Model};
pub use self::window::WindowSize;

/// pvtol-station: fly a Parrot AR.Drone through XZ missions under the paper's Lyapunov-based controller.
#[derive(Debug, Parser)]
#[command(name = "pvtol-station", version, about)]
pub struct Cli {
    /// What to do; without a command, opens the operator's window on missions/ellipse.toml.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// The window's options (without a command).
    #[command(flatten)]
    pub window: window::WindowArgs,
}

/// Where an AR.Drone is on the network.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct DroneArgs {
    /// Fly the AR.Drone at this IP over UDP (192.168.1.1 on its own Wi-Fi, or where `sim-drone` runs).
    #[arg(long)]
    pub drone: Option<std::net::IpAddr>,
    /// The drone's AT port (with --drone; default 5556).
    #[arg(long)]
    pub at_port: Option<u16>,
    /// The drone's navdata port (with --drone; default 5554).
    #[arg(long)]
    pub navdata_port: Option<u16>,
    /// The drone's configuration port, TCP (with --drone; default 5559).
    #[arg(long)]
    pub config_port: Option<u16>,
    /// The drone's video port, TCP (with --drone; default 5555): the camera is recorded with the flight.
    #[arg(long)]
    pub video_port: Option<u16>,
    /// No video from the drone (with --drone).
    #[arg(long)]
    pub no_video: bool,
}

impl DroneArgs {
    /// The drone's address, when `--drone` was given.
    pub fn address(&self) -> Option<crate::link::udp::DroneAddress> {
        self.drone.map(|ip| crate::link::udp::DroneAddress {
            ip,
            at_port: self.at_port.unwrap_or(5556),
            navdata_port: self.navdata_port.unwrap_or(5554),
            config_port: self.config_port.unwrap_or(5559),
        })
    }

    /// The drone's video port (5555 unless given), or None with `--no-video` or without `--drone`.
    pub fn video_port(&self) -> Option<u16> {
        (self.drone.is_some() && !self.no_video).then(|| self.video_port.unwrap_or(5555))
    }

    /// The port flags given without `--drone`, which they do not apply to.
    pub fn ports_without_drone(&self) -> Option<&'static str> {
        if self.drone.is_some() {
            return None;
        }
        [
            ("--at-port", self.at_port),
            ("--navdata-port", self.navdata_port),
            ("--config-port", self.config_port),
            ("--video-port", self.video_port),
        ]
        .into_iter()
        .find_map(|(flag, v)| v.map(|_| flag))
    }
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Fly a mission on the ideal model and print a summary.
    Fly(FlyArgs),
    /// Design or check gain sets (section 3.4).
    #[command(subcommand)]
    Gains(gains::GainsCommand),
    /// Recompute a saved flight's metrics from its recording and check them against bounds.
    Check(check::CheckArgs),
    /// Fly a mission under both 3-D laws (the switch and the full-state law) and print one table.
    Compare(compare::CompareArgs),
    /// Export a recording to CSV tables (a column per signal, units in the headers) for Matlab, pandas
    /// or Polars.
    Export(export::ExportArgs),
    /// Run the emulated AR.Drone on UDP (AT commands in, navdata out) until Ctrl-C.
    SimDrone(sim_drone::SimDroneArgs),
    /// List the missions built into the program.
    Missions,
    /// Replay a recorded flight's navdata (a CSV log) through the station's link and estimator, open loop,
    /// and hold the estimate against the log's truth.
    Replay(replay::ReplayArgs),
}

/// The process exit codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExitCode {
    /// 1: a check of `check` or `gains check` failed, or the flight failed.
    Failed = 1,
    /// 2: bad input: the message names the file, line and column, or the flag, and what was expected.
    BadInput = 2,
    /// 3: the operating system refused: a socket, a write, the display, the recording's I/O.
    System = 3,
}

/// A failure of a command: exit code and message.
#[derive(Debug)]
pub struct Failure {
    /// Process exit code.
    pub code: ExitCode,
    /// What to print on stderr.
    pub message: String,
}

impl Failure {
    /// A failure with `code`.
    pub fn new(code: ExitCode, message: impl Into<String>) -> Self {
        Self {
            code,
            message: message.into(),
        }
    }
}

impl From<FileError> for Failure {
    fn from(e: FileError) -> Self {
        Self::new(ExitCode::BadInput, e.to_string())
    }
}

impl From<RunError> for Failure {
    fn from(e: RunError) -> Self {
        let code = match &e {
            RunError::Open(TelemetryError::Exists(_) | TelemetryError::BadUrl(_))
            | RunError::File(_)
            | RunError::Uncertified(_) => ExitCode::BadInput,
            RunError::Open(TelemetryError::Rerun(_) | TelemetryError::NoViewer(_))
            | RunError::Recording(_)
            | RunError::Io(_) => ExitCode::System,
            RunError::Flight(_)
            | RunError::SimTimeout { .. }
            | RunError::Overran { .. }
            | RunError::NoEstimate { .. }
            | RunError::Stopped { .. } => ExitCode::Failed,
        };
        Self::new(code, e.to_string())
    }
}

/// A flag's number, `what` in `unit` (for the messages), within `[lo, hi]`.
pub(crate) fn number_in(s: &str, what: &str, unit: &str, lo: f64, hi: f64) -> Result<f64, String> {
    let in_unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" in {unit}")
    };
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    let v: f64 = s
        .parse()
        .map_err(|_| format!("expected {what}{in_unit}, got `{}`", crate::text::clip(s)))?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        // Through the one formatter: never a 309-digit number.
        Err(format!(
            "expected {what} from {} to {}{unit}, got {}",
            crate::text::number(lo),
            crate::text::number(hi),
            crate::text::number(v)
        ))
    }
}

pub(crate) fn bad_input(message: impl Into<String>) -> Failure {
    Failure::new(ExitCode::BadInput, message)
}

/// Runs the command line; returns the exit code.
pub fn main_with(cli: Cli) -> i32 {
    let result = match cli.command {
        None if cli.window.headless => window::headless(&cli.window),
        None => window::run(&cli.window),
        Some(Command::Fly(a)) => fly::run(&a).map(|_| ()),
        Some(Command::Gains(g)) => gains::run(&g),
        Some(Command::Check(a)) => check::run(&a),
        Some(Command::Compare(a)) => compare::run(&a),
        Some(Command::Export(a)) => export::run(&a),
        Some(Command::SimDrone(a)) => sim_drone::run(&a),
        Some(Command::Missions) => missions::run(),
        Some(Command::Replay(a)) => replay::run(&a),
    };
    match (result, crate::text::stdout_failure()) {
        (Err(f), _) => {
            crate::errln!("error: {}", f.message);
            f.code as i32
        }
        (Ok(()), None) => 0,
        // The reader went away (`| head`): quiet, with the status a shell gives `cat` killed by SIGPIPE.
        (Ok(()), Some(std::io::ErrorKind::BrokenPipe)) => STATUS_PIPE_CLOSED,
        (Ok(()), Some(kind)) => {
            crate::errln!(
                "error: cannot write to stdout ({}): the output above is incomplete",
                std::io::Error::from(kind)
            );
            ExitCode::System as i32
        }
    }
}

/// The exit status when stdout's reader went away before the output ended: 128 + SIGPIPE, what a shell
/// reports for `cat` in the same place.
pub const STATUS_PIPE_CLOSED: i32 = 141;

/// Writes a new file, atomically: refuses a path that exists (never overwritten), and writes through a
/// temporary file that is persisted without clobbering, so that a failed write leaves nothing behind and a
/// file created meanwhile is not replaced.
pub fn write_new(path: &Path, text: &str) -> Result<(), Failure> {
    match crate::files::write_new(path, text) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Err(bad_input(format!(
            "{}: already exists; not overwritten",
            path.display()
        ))),
        Err(e) => Err(Failure::new(
            ExitCode::System,
            format!("{}: cannot write: {e}", path.display()),
        )),
    }
}

/// The recording of `--headless`: `STEM.rrd` in the working directory (`ellipse.rrd` for the default
/// mission), or the next free name.
pub(crate) fn default_recording(stem: &str) -> PathBuf {
    crate::telemetry::fresh_path(Path::new("."), stem)
}
