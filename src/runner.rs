//! Flying a mission from start to end and reporting on it, as `fly` does: on the ideal model, on the
//! in-process emulated AR.Drone, or over UDP to a drone. The command line and the tests call these; they
//! print nothing.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::control::{Gains, default_gains};
use crate::files::FileError;
use crate::link::events::{FlightError, FlightEvent};
use crate::link::flight::{DroneFlight, FlightConfig, Phase};
use crate::link::udp::DroneAddress;
use crate::metrics::{MetricsAccumulator, Summary};
use crate::mission::Mission;
use crate::record::Level;
use crate::sim::ardrone::EmulatorConfig;
use crate::sim::ideal::IdealFlight;
use crate::sim::inproc::{self, InProcess};
use crate::telemetry::{self, DroneRecorder, Targets, Telemetry, TelemetryError};

/// Loads the gains for a mission: `gains` (a file), else the one the mission names, else the default set.
pub fn resolve_gains(m: &Mission, gains: Option<&Path>) -> Result<Gains, FileError> {
    match gains.or(m.gains_path.as_deref()) {
        Some(p) => Gains::load(p),
        None => Ok(default_gains()),
    }
}

/// One event of a flight through the link, as `fly --json` prints it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EventRecord {
    /// Mission time, s (negative before the mission clock starts: 0 there).
    pub t_s: f64,
    /// The link's time, s since the flight began (its first wake-up).
    pub link_s: f64,
    /// `INFO`, `WARN` or `ERROR`.
    pub level: Level,
    /// The kind of event ([`FlightEvent::kind`]): `landed`, `stale_hover`, ...
    pub event: &'static str,
    /// What happened, for people.
    pub text: String,
}

impl EventRecord {
    /// The record of `event` at mission time `t_s` and link time `link_s`.
    pub fn new(t_s: f64, link_s: f64, event: &FlightEvent) -> Self {
        Self {
            t_s,
            link_s,
            level: event.level(),
            event: event.kind(),
            text: event.to_string(),
        }
    }
}

/// What `fly` reports (and prints with `--json`).
#[derive(Debug, Clone, Serialize)]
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
    pub events: Vec<EventRecord>,
    /// Control ticks of a flight through the link that found no finite estimate and hovered instead (a flight
    /// with any fails, exit 1).
    pub ticks_without_estimate: u64,
}

/// Why a flight run did not succeed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The recording could not be opened (an existing file, or the SDK refused).
    #[error(transparent)]
    Open(#[from] TelemetryError),
    /// The recording failed while flying (the flight itself went on).
    #[error("recording failed: {0}")]
    Recording(String),
    /// The flight failed.
    #[error("flight failed: {0}")]
    Flight(FlightError),
    /// The in-process flight had not finished when its simulated time ran out.
    #[error(
        "flight failed: it did not finish within {:.0} s of simulated time (phase {phase:?})",
        limit.as_secs_f64()
    )]
    SimTimeout {
        /// The limit.
        limit: Duration,
        /// Where the flight was.
        phase: Phase,
    },
    /// Control ticks found no finite estimate (they hovered instead).
    #[error("flight failed: {ticks} control tick(s) found no finite estimate and hovered instead")]
    NoEstimate {
        /// How many.
        ticks: u64,
    },
    /// The operating system refused (a socket, the runtime).
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

/// A run that failed, with the report of the flight where there was one (a failed flight still lands and
/// reports).
#[derive(Debug)]
pub struct FailedRun {
    /// What went wrong.
    pub error: RunError,
    /// The flight's report, if it flew.
    pub report: Option<FlyReport>,
}

impl From<RunError> for Box<FailedRun> {
    fn from(error: RunError) -> Self {
        Box::new(FailedRun {
            error,
            report: None,
        })
    }
}

fn open_telemetry(
    m: &Mission,
    targets: Option<&Targets>,
    flush_ticks: usize,
) -> Result<Option<Telemetry>, RunError> {
    let Some(t) = targets else { return Ok(None) };
    let rec = telemetry::open_stream(t, &m.name)?;
    Ok(Some(Telemetry::new(rec, m)?.with_flush_ticks(flush_ticks)))
}

/// Flies `m` with `gains` on the ideal model, recording to `targets` if given.
pub fn fly_ideal(
    m: &Mission,
    gains: Gains,
    targets: Option<&Targets>,
) -> Result<FlyReport, RunError> {
    let start = Instant::now();
    let telemetry = open_telemetry(m, targets, Telemetry::FLUSH_TICKS)?;
    let mut observers = (MetricsAccumulator::new(m.settle_time_s), telemetry);
    IdealFlight::new(m, gains).run(&mut observers);
    if let Some(e) = observers.1.as_ref().and_then(|t| t.last_error.clone()) {
        return Err(RunError::Recording(e));
    }
    Ok(FlyReport {
        mission: m.name.clone(),
        summary: observers.0.summary(),
        wall_time_s: start.elapsed().as_secs_f64(),
        recording: targets.and_then(|t| t.save.clone()),
        truth: None,
        events: Vec::new(),
        ticks_without_estimate: 0,
    })
}

/// How a flight through the link is flown.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkOptions {
    /// The drone over UDP, or None for the emulated AR.Drone in this process.
    pub drone: Option<DroneAddress>,
    /// The flight's settings (time-outs, full navdata, the inner-loop model).
    pub flight: FlightConfig,
    /// The in-process emulator.
    pub emulator: EmulatorConfig,
}

/// Flies `m` through the link: over UDP to `opts.drone` (Ctrl-C lands first), or to the in-process emulator.
/// A failed flight still returns its report (after the landing), with the error.
pub fn fly_link(
    m: &Mission,
    gains: Gains,
    opts: &LinkOptions,
    targets: Option<&Targets>,
) -> Result<FlyReport, Box<FailedRun>> {
    let start = Instant::now();
    let flush = if opts.drone.is_some() {
        Telemetry::LIVE_FLUSH_TICKS
    } else {
        Telemetry::FLUSH_TICKS
    };
    let telemetry = open_telemetry(m, targets, flush)?;
    let mut recorder = DroneRecorder::new(m.settle_time_s, telemetry);
    let ticks_without_estimate;
    let result = match opts.drone {
        Some(drone) => {
            let mut flight = DroneFlight::new(m, gains, opts.flight, drone.navdata());
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .map_err(RunError::Io)?;
            let io = rt.block_on(crate::link::udp::fly(
                &mut flight,
                drone,
                &mut recorder,
                None,
                async {
                    let _ = tokio::signal::ctrl_c().await;
                },
            ));
            ticks_without_estimate = flight.ticks_without_estimate();
            match (io, flight.error()) {
                (Err(e), _) => Err(RunError::Io(e)),
                (Ok(()), Some(e)) => Err(RunError::Flight(e.clone())),
                (Ok(()), None) => Ok(()),
            }
        }
        None => {
            let flight = DroneFlight::new(m, gains, opts.flight, InProcess::drone_navdata_addr());
            let mut rig = InProcess::new(flight, opts.emulator, Default::default(), 1);
            let limit = Duration::from_secs_f64(m.duration_s() + 120.0);
            let r = rig.run(&mut recorder, limit);
            ticks_without_estimate = rig.flight.ticks_without_estimate();
            r.map_err(|e| match e {
                inproc::RunError::Flight(e) => RunError::Flight(e),
                inproc::RunError::TimedOut { limit, phase } => {
                    RunError::SimTimeout { limit, phase }
                }
            })
        }
    };
    recorder.finish();
    let report = FlyReport {
        mission: m.name.clone(),
        summary: recorder.metrics.summary(),
        wall_time_s: start.elapsed().as_secs_f64(),
        recording: targets.and_then(|t| t.save.clone()),
        truth: opts
            .drone
            .is_none()
            .then(|| recorder.truth_metrics.summary()),
        events: recorder
            .events
            .iter()
            .zip(&recorder.event_link_times)
            .map(|((t, e), at)| EventRecord::new(*t, at.as_secs_f64(), e))
            .collect(),
        ticks_without_estimate,
    };
    let recording_error = recorder
        .telemetry
        .as_ref()
        .and_then(|t| t.last_error.clone());
    let error = match (recording_error, result) {
        (Some(e), _) => RunError::Recording(e),
        (None, Err(e)) => e,
        (None, Ok(())) if ticks_without_estimate > 0 => RunError::NoEstimate {
            ticks: ticks_without_estimate,
        },
        (None, Ok(())) => return Ok(report),
    };
    Err(Box::new(FailedRun {
        error,
        report: Some(report),
    }))
}
