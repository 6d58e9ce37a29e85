//! The command line: `fly`, `gains design`, `gains check` and `check`.
//!
//! Exit codes: 0 success, 1 a check failed (a bound of `check` or `gains check`), 2 bad input.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, Parser, Subcommand};
use serde::Serialize;

use crate::control::Gains;
use crate::control::design::{self, DesignInputs};
use crate::files::{FileError, Source};
use crate::metrics::{MetricsAccumulator, Summary};
use crate::mission::{self, Mission};
use crate::params::PhysicalParams;
use crate::readback;
use crate::sim::ideal::IdealFlight;
use crate::telemetry::{self, Targets, Telemetry};

/// The default gain set: the output of `gains design` with its defaults.
pub const DEFAULT_GAINS_TOML: &str = include_str!("../assets/gains.toml");

/// The default gains, parsed from [`DEFAULT_GAINS_TOML`].
pub fn default_gains() -> Gains {
    mission::gains_from_source(&Source::from_text("assets/gains.toml", DEFAULT_GAINS_TOML))
        .unwrap_or_else(|e| {
            // The asset is checked by the tests; a broken build should say so loudly.
            panic!("the built-in default gains are invalid: {e}")
        })
}

/// pvtol-station: fly a Parrot AR.Drone through XZ missions under the paper's Lyapunov-based controller.
#[derive(Debug, Parser)]
#[command(name = "pvtol-station", version, about)]
pub struct Cli {
    /// What to do; without a command, opens the operator's window on missions/ellipse.toml.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Without a command: fly missions/ellipse.toml headless and save ellipse.rrd instead of opening the window.
    #[arg(long)]
    pub headless: bool,
    /// Open the window, fly for a few seconds, save a screenshot here and close.
    #[arg(long)]
    pub screenshot_to: Option<PathBuf>,
    /// Window size, WxH.
    #[arg(long, default_value = "1600x1000")]
    pub window_size: String,
    /// Where the window streams telemetry: spawn (a `rerun` viewer on the PATH), web, connect=URL, none.
    #[arg(long)]
    pub viewer: Option<String>,
    /// Mission the window opens.
    #[arg(long, default_value = "missions/ellipse.toml")]
    pub mission: PathBuf,
    /// The drone the window connects to instead of the emulator.
    #[command(flatten)]
    pub link: DroneArgs,
}

/// Where an AR.Drone is on the network.
#[derive(Debug, Clone, clap::Args)]
pub struct DroneArgs {
    /// Fly the AR.Drone at this IP over UDP (192.168.1.1 on its own Wi-Fi, or where `sim-drone` runs).
    #[arg(long)]
    pub drone: Option<std::net::IpAddr>,
    /// The drone's AT port (with --drone).
    #[arg(long, default_value_t = 5556)]
    pub at_port: u16,
    /// The drone's navdata port (with --drone).
    #[arg(long, default_value_t = 5554)]
    pub navdata_port: u16,
}

impl Default for DroneArgs {
    fn default() -> Self {
        Self {
            drone: None,
            at_port: 5556,
            navdata_port: 5554,
        }
    }
}

impl DroneArgs {
    /// The drone's address, when `--drone` was given.
    pub fn address(&self) -> Option<crate::link::udp::DroneAddress> {
        self.drone.map(|ip| crate::link::udp::DroneAddress {
            ip,
            at_port: self.at_port,
            navdata_port: self.navdata_port,
        })
    }
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Fly a mission on the ideal model and print a summary.
    Fly(FlyArgs),
    /// Design or check gain sets (section 3.4).
    #[command(subcommand)]
    Gains(GainsCommand),
    /// Recompute a saved flight's metrics from its recording and check them against bounds.
    Check(CheckArgs),
    /// Run the emulated AR.Drone on UDP (AT commands in, navdata out) until Ctrl-C.
    SimDrone(SimDroneArgs),
}

/// Which vehicle `fly` flies without `--drone`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Model {
    /// The ideal PVTOL model of eqs. 1-3.
    Ideal,
    /// The emulated AR.Drone in this process, through the real codecs and link state machine, without sockets.
    Ardrone,
}

/// `sim-drone` arguments.
#[derive(Debug, Args)]
pub struct SimDroneArgs {
    /// Address to bind.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    /// AT command port (0: any free port).
    #[arg(long, default_value_t = 5556)]
    pub at_port: u16,
    /// Navdata port (0: any free port).
    #[arg(long, default_value_t = 5554)]
    pub navdata_port: u16,
    /// Fraction of datagrams lost, each direction.
    #[arg(long, default_value_t = 0.0)]
    pub loss: f64,
    /// One-way latency, ms.
    #[arg(long, default_value_t = 0.0)]
    pub latency_ms: f64,
    /// Extra uniform latency up to this, ms.
    #[arg(long, default_value_t = 0.0)]
    pub jitter_ms: f64,
    /// Fraction of datagrams delivered twice.
    #[arg(long, default_value_t = 0.0)]
    pub duplicate: f64,
    /// Fraction of datagrams held back (reordered).
    #[arg(long, default_value_t = 0.0)]
    pub reorder: f64,
    /// Seed of the faults and of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Record the emulator's own true state to this .rrd (never overwritten).
    #[arg(long)]
    pub save: Option<PathBuf>,
}

/// `fly` arguments.
#[derive(Debug, Args)]
pub struct FlyArgs {
    /// Mission TOML file.
    pub mission: PathBuf,
    /// Gains TOML file (overrides the mission's).
    #[arg(long)]
    pub gains: Option<PathBuf>,
    /// Save the flight to this .rrd file (never overwritten).
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// Stream to a running Rerun viewer (default URL rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, num_args = 0..=1, default_missing_value = telemetry::DEFAULT_CONNECT_URL)]
    pub connect: Option<String>,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Vehicle to fly when no `--drone` is given.
    #[arg(long, value_enum, default_value_t = Model::Ideal)]
    pub model: Model,
    /// The drone to fly over UDP, if any.
    #[command(flatten)]
    pub link: DroneArgs,
    /// Ask for the full ~200 Hz navdata stream instead of the 15 Hz demo stream.
    #[arg(long)]
    pub full_navdata: bool,
    /// Seconds the drone has to reach flight after the take-off command.
    #[arg(long, default_value_t = 10.0)]
    pub takeoff_timeout_s: f64,
}

/// `gains` subcommands.
#[derive(Debug, Subcommand)]
pub enum GainsCommand {
    /// Print the gains of the section-3.4 design as TOML.
    Design {
        /// Design inputs.
        #[command(flatten)]
        inputs: DesignArgs,
        /// Also write them to this file (never overwritten).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print every section-3.4 condition for a gains file; exit 1 if a bound is violated.
    Check {
        /// Gains TOML file.
        file: PathBuf,
        /// Design inputs the bounds depend on.
        #[command(flatten)]
        inputs: DesignArgs,
    },
}

/// Inputs of the section-3.4 design.
#[derive(Debug, Clone, Args)]
pub struct DesignArgs {
    /// Thrust-to-weight ratio a (u_max = a m g).
    #[arg(long, default_value_t = DesignInputs::default().a)]
    pub a: f64,
    /// Pitch bound theta_max, degrees.
    #[arg(long, default_value_t = design::DEFAULT_THETA_MAX_DEG)]
    pub theta_max_deg: f64,
    /// Largest |zddot_d| of the reference, m/s^2.
    #[arg(long, default_value_t = DesignInputs::default().zddot_d_max)]
    pub zddot_max: f64,
    /// Largest |xddot_d| of the reference, m/s^2.
    #[arg(long, default_value_t = DesignInputs::default().xddot_d_max)]
    pub xddot_max: f64,
    /// Largest |thetaddot_d|, rad/s^2.
    #[arg(long, default_value_t = DesignInputs::default().thetaddot_d_max)]
    pub thetaddot_max: f64,
    /// Free gain Kz2 (altitude linear zone).
    #[arg(long, default_value_t = DesignInputs::default().kz2)]
    pub kz2: f64,
    /// Free gain Kt2 (pitch linear zone).
    #[arg(long, default_value_t = DesignInputs::default().kt2)]
    pub kt2: f64,
    /// Free gain Kx2 (horizontal linear zone).
    #[arg(long, default_value_t = DesignInputs::default().kx2)]
    pub kx2: f64,
}

impl DesignArgs {
    /// As [`DesignInputs`].
    pub fn inputs(&self) -> DesignInputs {
        DesignInputs {
            a: self.a,
            theta_max_rad: self.theta_max_deg.to_radians(),
            zddot_d_max: self.zddot_max,
            xddot_d_max: self.xddot_max,
            thetaddot_d_max: self.thetaddot_max,
            kz2: self.kz2,
            kt2: self.kt2,
            kx2: self.kx2,
        }
    }
}

/// `check` arguments.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// A recording saved by `fly --save`.
    pub file: PathBuf,
    /// Fail if the RMS position error after the settle time exceeds this, m.
    #[arg(long)]
    pub max_rms_m: Option<f64>,
    /// Fail if |theta| ever exceeds this, degrees.
    #[arg(long)]
    pub max_theta_deg: Option<f64>,
    /// Fail if the fraction of ticks with a bound active exceeds this.
    #[arg(long)]
    pub max_saturation: Option<f64>,
    /// Settle time, s (default: the one recorded with the mission).
    #[arg(long)]
    pub settle_s: Option<f64>,
    /// Print the metrics as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// What `fly --json` prints.
#[derive(Debug, Serialize)]
pub struct FlyReport {
    /// Mission name.
    pub mission: String,
    /// Metrics.
    #[serde(flatten)]
    pub summary: Summary,
    /// Wall-clock time of the flight, s.
    pub wall_time_s: f64,
    /// The recording written, if any.
    pub recording: Option<PathBuf>,
    /// Metrics of the true pose, where the emulated drone ran in this process (`--model ardrone`).
    pub truth: Option<Summary>,
    /// Events of a flight through the link (failsafes, state changes), with their mission time.
    pub events: Vec<String>,
}

/// A failure of a command: exit code and message.
#[derive(Debug)]
pub struct Failure {
    /// Process exit code.
    pub code: i32,
    /// What to print on stderr.
    pub message: String,
}

impl From<FileError> for Failure {
    fn from(e: FileError) -> Self {
        Self {
            code: 2,
            message: e.to_string(),
        }
    }
}

fn bad_input(message: impl Into<String>) -> Failure {
    Failure {
        code: 2,
        message: message.into(),
    }
}

/// Runs the command line; returns the exit code.
pub fn main_with(cli: Cli) -> i32 {
    let result = match cli.command {
        None if cli.headless => fly_default(),
        None => window(&cli),
        Some(Command::Fly(a)) => fly(&a).map(|_| ()),
        Some(Command::Gains(GainsCommand::Design { inputs, out })) => {
            gains_design(&inputs, out.as_deref())
        }
        Some(Command::Gains(GainsCommand::Check { file, inputs })) => gains_check(&file, &inputs),
        Some(Command::Check(a)) => check(&a),
        Some(Command::SimDrone(a)) => sim_drone(&a),
    };
    match result {
        Ok(()) => 0,
        Err(f) => {
            eprintln!("error: {}", f.message);
            f.code
        }
    }
}

/// Loads the gains for a mission: `--gains`, else the mission's, else the built-in default.
pub fn resolve_gains(m: &Mission, gains: Option<&Path>) -> Result<Gains, FileError> {
    match gains {
        Some(p) => mission::load_gains(p),
        None => Ok(m.gains()?.unwrap_or_else(default_gains)),
    }
}

/// Flies a mission on the ideal model with optional recording; returns the report.
pub fn fly(a: &FlyArgs) -> Result<FlyReport, Failure> {
    let m = Mission::load(&a.mission)?;
    let gains = resolve_gains(&m, a.gains.as_deref())?;
    let targets = Targets {
        save: a.save.clone(),
        connect: a.connect.clone(),
    };
    let recording = targets.save.is_some() || targets.connect.is_some();
    let targets = recording.then_some(&targets);
    let report = if a.link.drone.is_some() || a.model == Model::Ardrone {
        fly_link(a, &m, gains, targets)
    } else {
        fly_mission(&m, gains, targets).map_err(|f| (f, None))
    };
    let report = match report {
        Ok(r) => r,
        Err((f, r)) => {
            if let Some(r) = r {
                if a.json {
                    println!("{}", serde_json::to_string(&r).unwrap_or_default());
                } else {
                    print_report(&r);
                }
            }
            return Err(f);
        }
    };
    if a.json {
        println!("{}", serde_json::to_string(&report).unwrap_or_default());
    } else {
        print_report(&report);
    }
    Ok(report)
}

/// Flies `m` with `gains`, recording to `targets` if given.
pub fn fly_mission(
    m: &Mission,
    gains: Gains,
    targets: Option<&Targets>,
) -> Result<FlyReport, Failure> {
    let start = Instant::now();
    let telemetry = match targets {
        Some(t) => {
            let rec = telemetry::open_stream(t, &m.name).map_err(|e| bad_input(e.to_string()))?;
            Some(Telemetry::new(rec, m).map_err(|e| bad_input(e.to_string()))?)
        }
        None => None,
    };
    let mut observers = (MetricsAccumulator::new(m.settle_time_s), telemetry);
    IdealFlight::new(m, gains).run(&mut observers);
    if let Some(e) = observers.1.as_ref().and_then(|t| t.last_error.clone()) {
        return Err(Failure {
            code: 1,
            message: format!("recording failed: {e}"),
        });
    }
    Ok(FlyReport {
        mission: m.name.clone(),
        summary: observers.0.summary(),
        wall_time_s: start.elapsed().as_secs_f64(),
        recording: targets.and_then(|t| t.save.clone()),
        truth: None,
        events: Vec::new(),
    })
}

/// Flies `m` through the link: over UDP to `--drone`, or to the in-process emulator (`--model ardrone`).
/// A failed flight still returns its report (after the landing), with the error.
// The error carries the report of the failed flight; it is returned once per run, so its size is no cost.
#[allow(clippy::result_large_err)]
pub fn fly_link(
    a: &FlyArgs,
    m: &Mission,
    gains: Gains,
    targets: Option<&Targets>,
) -> Result<FlyReport, (Failure, Option<FlyReport>)> {
    use crate::link::flight::{DroneFlight, FlightConfig};
    use crate::sim::inproc::InProcess;
    let start = Instant::now();
    if !(a.takeoff_timeout_s.is_finite() && a.takeoff_timeout_s > 0.0) {
        return Err((
            bad_input(format!(
                "--takeoff-timeout-s: expected a positive number of seconds, got {}",
                a.takeoff_timeout_s
            )),
            None,
        ));
    }
    let mut cfg = FlightConfig::default();
    cfg.link.full_navdata = a.full_navdata;
    cfg.takeoff_timeout = std::time::Duration::from_secs_f64(a.takeoff_timeout_s);
    let telemetry = match targets {
        Some(t) => {
            let rec =
                telemetry::open_stream(t, &m.name).map_err(|e| (bad_input(e.to_string()), None))?;
            let live = if a.link.drone.is_some() {
                Telemetry::LIVE_FLUSH_TICKS
            } else {
                Telemetry::FLUSH_TICKS
            };
            Some(
                Telemetry::new(rec, m)
                    .map_err(|e| (bad_input(e.to_string()), None))?
                    .with_flush_ticks(live),
            )
        }
        None => None,
    };
    let mut recorder = telemetry::DroneRecorder::new(m.settle_time_s, telemetry);
    let result = match a.link.address() {
        Some(drone) => {
            let mut flight = DroneFlight::new(m, gains, cfg, drone.navdata());
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .map_err(|e| (bad_input(e.to_string()), None))?;
            let io = rt.block_on(crate::link::udp::fly(
                &mut flight,
                drone,
                &mut recorder,
                None,
                async {
                    let _ = tokio::signal::ctrl_c().await;
                },
            ));
            match (io, flight.error()) {
                (Err(e), _) => Err(format!("UDP: {e}")),
                (Ok(()), Some(e)) => Err(e.to_owned()),
                (Ok(()), None) => Ok(()),
            }
        }
        None => {
            let flight = DroneFlight::new(m, gains, cfg, InProcess::drone_navdata_addr());
            let mut rig = InProcess::new(
                flight,
                crate::sim::ardrone::EmulatorConfig::default(),
                Default::default(),
                1,
            );
            let limit = std::time::Duration::from_secs_f64(m.duration_s() + 120.0);
            rig.run(&mut recorder, limit)
        }
    };
    recorder.finish();
    let in_process = a.link.drone.is_none();
    let report = FlyReport {
        mission: m.name.clone(),
        summary: recorder.metrics.summary(),
        wall_time_s: start.elapsed().as_secs_f64(),
        recording: targets.and_then(|t| t.save.clone()),
        truth: in_process.then(|| recorder.truth_metrics.summary()),
        events: recorder
            .events
            .iter()
            .map(|(t, w, e)| format!("{t:.3} s {}{e}", if *w { "WARN " } else { "" }))
            .collect(),
    };
    if let Some(e) = recorder
        .telemetry
        .as_ref()
        .and_then(|t| t.last_error.clone())
    {
        return Err((
            Failure {
                code: 1,
                message: format!("recording failed: {e}"),
            },
            Some(report),
        ));
    }
    match result {
        Ok(()) => Ok(report),
        Err(e) => Err((
            Failure {
                code: 1,
                message: format!("flight failed: {e}"),
            },
            Some(report),
        )),
    }
}

fn sim_drone(a: &SimDroneArgs) -> Result<(), Failure> {
    use crate::link::udp::{SimDroneOptions, SimDroneServer};
    use crate::sim::ardrone::{EmulatedDrone, EmulatorConfig};
    use crate::sim::network::Faults;
    for (name, v) in [
        ("--loss", a.loss),
        ("--duplicate", a.duplicate),
        ("--reorder", a.reorder),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return Err(bad_input(format!(
                "{name}: expected a fraction in [0, 1], got {v}"
            )));
        }
    }
    for (name, v) in [("--latency-ms", a.latency_ms), ("--jitter-ms", a.jitter_ms)] {
        if !(v.is_finite() && (0.0..=10_000.0).contains(&v)) {
            return Err(bad_input(format!(
                "{name}: expected milliseconds in [0, 10000], got {v}"
            )));
        }
    }
    let faults = Faults {
        loss: a.loss,
        latency: std::time::Duration::from_secs_f64(a.latency_ms / 1e3),
        jitter: std::time::Duration::from_secs_f64(a.jitter_ms / 1e3),
        duplicate: a.duplicate,
        reorder: a.reorder,
    };
    let opts = SimDroneOptions {
        bind: a.bind,
        at_port: a.at_port,
        navdata_port: a.navdata_port,
        faults,
        seed: a.seed,
    };
    let rec = match &a.save {
        Some(p) => Some(
            telemetry::open_stream(
                &Targets {
                    save: Some(p.clone()),
                    connect: None,
                },
                "sim-drone",
            )
            .map_err(|e| bad_input(e.to_string()))?,
        ),
        None => None,
    };
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| bad_input(e.to_string()))?;
    rt.block_on(async {
        let drone = EmulatedDrone::new(EmulatorConfig {
            seed: a.seed,
            ..Default::default()
        });
        let server = SimDroneServer::bind(opts, drone)
            .await
            .map_err(|e| bad_input(format!("cannot bind {}: {e}", a.bind)))?;
        let (at, nav) = server.local_addrs().map_err(|e| bad_input(e.to_string()))?;
        println!("sim-drone: AT commands on {at}, navdata on {nav}");
        use std::io::Write as _;
        let _ = std::io::stdout().flush();
        let mut truth = telemetry::TruthRecorder::new(rec);
        let r = server
            .run(
                async {
                    let _ = tokio::signal::ctrl_c().await;
                },
                |t, d| truth.step(t, d),
            )
            .await;
        truth.finish();
        r.map_err(|e| Failure {
            code: 1,
            message: format!("sim-drone: {e}"),
        })
    })
}

fn print_summary(s: &Summary) {
    println!("  ticks                         {}", s.ticks);
    println!("  simulated time                {:.3} s", s.sim_time_s);
    println!(
        "  RMS position error (t >= {:.1} s) {:.6} m",
        s.settle_time_s, s.rms_position_error_m
    );
    println!(
        "  max position error (t >= {:.1} s) {:.6} m",
        s.settle_time_s, s.max_position_error_m
    );
    println!(
        "  RMS / max position error (all) {:.6} / {:.6} m",
        s.rms_position_error_all_m, s.max_position_error_all_m
    );
    println!(
        "  final position error          {:.6} m",
        s.final_position_error_m
    );
    println!(
        "  max |theta|                   {:.3} deg",
        s.max_abs_theta_deg
    );
    println!("  max u                         {:.4} N", s.max_u_n);
    println!(
        "  ticks with a bound active     {:.2} % (thrust {:.2} %, pitch {:.2} %)",
        100.0 * s.saturation_fraction,
        100.0 * s.thrust_saturation_fraction,
        100.0 * s.pitch_saturation_fraction
    );
    println!(
        "  thrust impulse (int u dt)     {:.3} N s",
        s.thrust_impulse_ns
    );
}

fn print_report(r: &FlyReport) {
    println!("mission: {}", r.mission);
    for e in &r.events {
        println!("  event {e}");
    }
    print_summary(&r.summary);
    if let Some(t) = &r.truth {
        println!("  true pose (emulator):");
        print_summary(t);
    }
    println!("  wall time                     {:.3} s", r.wall_time_s);
    if let Some(p) = &r.recording {
        println!("  recording                     {}", p.display());
    }
}

fn parse_size(s: &str) -> Result<(f32, f32), Failure> {
    let bad = || {
        bad_input(format!(
            "--window-size: expected WIDTHxHEIGHT in pixels like 1600x1000, got `{s}`"
        ))
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h) = (
        w.trim().parse::<f32>().map_err(|_| bad())?,
        h.trim().parse::<f32>().map_err(|_| bad())?,
    );
    if !(200.0..=10_000.0).contains(&w) || !(200.0..=10_000.0).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

fn window(cli: &Cli) -> Result<(), Failure> {
    let size = parse_size(&cli.window_size)?;
    if let (Some(_), Some(ip)) = (&cli.screenshot_to, cli.link.drone)
        && !ip.is_loopback()
    {
        // The screenshot run takes off and flies by itself: never with a real aircraft.
        return Err(bad_input(format!(
            "--screenshot-to takes off and flies by itself, so it flies only the emulator or a drone on loopback \
             (sim-drone), not the one at --drone {ip}"
        )));
    }
    let m = Mission::load(&cli.mission)?;
    let gains = resolve_gains(&m, None)?;
    // A screenshot is for the docs: no viewer unless one is asked for.
    let choice = cli
        .viewer
        .as_deref()
        .or(cli.screenshot_to.is_some().then_some("none"));
    let live = crate::app::viewer::start(choice, &m.name).map_err(bad_input)?;
    if let Some(w) = &live.web {
        println!("web viewer: {}", w.url);
    }
    let opts = crate::app::WindowOptions {
        app: crate::app::AppConfig {
            mission_path: cli.mission.clone(),
            gains,
            live: live.stream.clone(),
            viewer: live.description.clone(),
            web_url: live.web.as_ref().map(|w| w.url.clone()),
            speed: 1.0,
            connect: cli.link.address().map_or(
                crate::app::flight_loop::Connection::Emulated,
                crate::app::flight_loop::Connection::Drone,
            ),
            emulator: Default::default(),
        },
        screenshot: cli.screenshot_to.clone(),
        size,
    };
    let result = crate::app::run_window(opts);
    drop(live);
    match result {
        Ok(()) => Ok(()),
        Err(e)
            if cli.screenshot_to.is_none()
                && cli.link.drone.is_none()
                && e.starts_with("cannot open the window") =>
        {
            eprintln!("{e}\n(no display? flying headless instead; `--headless` skips the window)");
            fly_default()
        }
        Err(e) => Err(Failure {
            code: 1,
            message: e,
        }),
    }
}

fn fly_default() -> Result<(), Failure> {
    let mission = PathBuf::from("missions/ellipse.toml");
    let save = telemetry::fresh_path(Path::new("."), "ellipse");
    fly(&FlyArgs {
        mission,
        gains: None,
        save: Some(save.clone()),
        connect: None,
        json: false,
        model: Model::Ideal,
        link: DroneArgs::default(),
        full_navdata: false,
        takeoff_timeout_s: 10.0,
    })?;
    println!();
    println!("Open the recording in the Rerun viewer of the matching version:");
    println!(
        "  pip install rerun-sdk==0.36.3 && rerun {}",
        save.display()
    );
    println!("Check it as a regression test:");
    println!(
        "  cargo run --release -- check {} --max-rms-m 0.01",
        save.display()
    );
    Ok(())
}

fn gains_design(args: &DesignArgs, out: Option<&Path>) -> Result<(), Failure> {
    let d = args.inputs();
    let p = PhysicalParams::default();
    let g = design::design(&p, &d).map_err(bad_input)?;
    let b = design::bounds(&p, &d);
    let text = format!(
        "# Gains of the section-3.4 design (pvtol-station gains design), for the paper's Table 1 vehicle.\n\
         # Inputs: a = {}, theta_max = {} deg, |zddot_d|max = {} m/s^2, |xddot_d|max = {} m/s^2,\n\
         # |thetaddot_d|max = {} rad/s^2, Kz2 = {}, Kt2 = {}, Kx2 = {}.\n\
         # Bounds: B_z = {}, B_t = {}, B_x = {}.\n{}",
        d.a,
        args.theta_max_deg,
        d.zddot_d_max,
        d.xddot_d_max,
        d.thetaddot_d_max,
        d.kz2,
        d.kt2,
        d.kx2,
        b.b_z,
        b.b_t,
        b.b_x,
        g.to_toml()
    );
    print!("{text}");
    if let Some(path) = out {
        write_new(path, &text)?;
    }
    Ok(())
}

/// Writes a new file; refuses to overwrite one that exists, and writes through a temporary file so
/// that a failed write leaves nothing half-written.
pub fn write_new(path: &Path, text: &str) -> Result<(), Failure> {
    if path.exists() {
        return Err(bad_input(format!(
            "{}: already exists; not overwritten",
            path.display()
        )));
    }
    let tmp = path.with_extension("tmp-write");
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            bad_input(format!("{}: cannot write: {e}", path.display()))
        })
}

fn gains_check(file: &Path, args: &DesignArgs) -> Result<(), Failure> {
    let g = mission::load_gains(file)?;
    let d = args.inputs();
    d.validate().map_err(bad_input)?;
    let conditions = design::check(&g, &PhysicalParams::default(), &d);
    println!("section-3.4 conditions for {}:", file.display());
    for c in &conditions {
        println!("  {}", c.describe());
    }
    let violated: Vec<_> = conditions
        .iter()
        .filter(|c| c.is_bound() && !c.holds())
        .map(|c| c.text)
        .collect();
    if violated.is_empty() {
        println!("all bounds hold");
        Ok(())
    } else {
        Err(Failure {
            code: 1,
            message: format!(
                "{}: bound violated: {}",
                file.display(),
                violated.join(", ")
            ),
        })
    }
}

fn check(a: &CheckArgs) -> Result<(), Failure> {
    let rec = readback::read(&a.file)?;
    let s = rec.summary(&a.file, a.settle_s)?;
    if a.json {
        println!("{}", serde_json::to_string(&s).unwrap_or_default());
    } else {
        println!("recording: {}", a.file.display());
        print_summary(&s);
    }
    let mut failed = Vec::new();
    if let Some(max) = a.max_rms_m
        && s.rms_position_error_m > max
    {
        failed.push(format!(
            "RMS position error {:.6} m > {max} m",
            s.rms_position_error_m
        ));
    }
    if let Some(max) = a.max_theta_deg
        && s.max_abs_theta_deg > max
    {
        failed.push(format!(
            "max |theta| {:.3} deg > {max} deg",
            s.max_abs_theta_deg
        ));
    }
    if let Some(max) = a.max_saturation
        && s.saturation_fraction > max
    {
        failed.push(format!(
            "saturation fraction {:.4} > {max}",
            s.saturation_fraction
        ));
    }
    if failed.is_empty() {
        if !a.json {
            println!("all bounds hold");
        }
        Ok(())
    } else {
        Err(Failure {
            code: 1,
            message: format!("{}: {}", a.file.display(), failed.join("; ")),
        })
    }
}
