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
use crate::record::FlightObserver;
use crate::record::Level;
use crate::sim::ardrone::EmulatorConfig;
use crate::sim::ideal::IdealFlight;
use crate::sim::inproc::{self, InProcess};
use crate::sim::network::Faults;
use crate::telemetry::info::{FlightInfo, ModelInfo};
use crate::telemetry::{self, DroneRecorder, Targets, Telemetry, TelemetryError};

/// Loads the gains for a mission: `gains` (a file), else the one the mission names, else its law's default
/// set (the shipped gains for the switch, the full-state design for the mission's vehicle and drone for the
/// full-state law). A file whose `law` is not the mission's is refused at that line.
///
/// A file that says `law = "full-state"` is a set of that law and must meet its conditions
/// ([`crate::control::full_state::design::check`]) for the mission's vehicle: one that breaks a bound is
/// refused at the first gain of the loop that breaks it, nothing flown (a table without a `law` is flown as
/// asked, flagged, as under the switch).
pub fn resolve_gains(m: &Mission, gains: Option<&Path>) -> Result<Gains, FileError> {
    match gains.or(m.gains_path.as_deref()) {
        Some(p) => {
            let g = Gains::load_for(p, m.control.law)?;
            if g.law == Some(crate::params::ControlLaw::FullState) {
                use crate::control::full_state::design as fs;
                let (d, hd) = fs::inputs_for(m);
                let h = crate::control::heading::gains_for_mission(m, &g);
                let broken = crate::control::design::Condition::first_broken_bound(fs::check(
                    &g, &h, &m.params, &d, &hd,
                ));
                if let Some(c) = broken {
                    let src = crate::files::Source::read(p)?;
                    // The x and y loops' joint bound is named at [x].
                    let table = if c.loop_name == "xy" {
                        "x"
                    } else {
                        c.loop_name
                    };
                    return Err(src.error(
                        src.locate_key(Some(table), "k1"),
                        format!(
                            "law = \"full-state\", but {} for this mission's vehicle: a full-state set must meet \
                             the law's conditions (`gains check --law full-state`); nothing flown",
                            c.broken()
                        ),
                    ));
                }
            }
            Ok(g)
        }
        None => Ok(default_gains_for_law(m)),
    }
}

/// The gains a flight of mission `m` flies without a gains file: its law's default set.
pub fn default_gains_for_law(m: &Mission) -> Gains {
    match m.control.law {
        crate::params::ControlLaw::Switching => default_gains(),
        crate::params::ControlLaw::FullState => {
            crate::control::full_state::design::default_gains_for(m)
        }
    }
}

/// One event of a flight through the link, as `fly --json` prints it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EventRecord {
    /// Mission time, s (NaN, `null` in JSON, before the mission clock starts).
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
    /// Why the flight failed, if it did (its metrics are then those of the ticks flown, `null` without any).
    pub error: Option<String>,
    /// Every control tick of a flight through the link, when asked for ([`LinkOptions::keep_ticks`]).
    #[serde(skip)]
    pub drone_ticks: Vec<crate::link::flight::DroneTick>,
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
        "flight failed: it did not finish within {:.0} s of simulated time (phase: {})",
        limit.as_secs_f64(),
        phase.name()
    )]
    SimTimeout {
        /// The limit.
        limit: Duration,
        /// Where the flight was.
        phase: Phase,
    },
    /// The ideal flight flew for the hour a mission may last without reaching its end (ALIGN waiting on a
    /// turn that does not end: a yaw loop outside its certificate).
    #[error(
        "flight failed: it flew {} s of mission time without reaching the end of its {} s mission (ALIGN's \
         waits for the heading included): a turn that does not end (a yaw loop outside its conditions: gains \
         check) or more turns than the limit holds",
        crate::text::number(*flown_s),
        crate::text::number(*mission_s)
    )]
    Overran {
        /// Flown, s.
        flown_s: f64,
        /// The mission's length, s.
        mission_s: f64,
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
    /// A file the flight needs (a gain profile) could not be read.
    #[error(transparent)]
    File(#[from] FileError),
    /// A gain set given to the flight is not certified (a recording's profile).
    #[error("{0}")]
    Uncertified(String),
    /// The operator stopped the flight (Ctrl-C) before the mission's end; it landed (through the link) or
    /// stopped (the ideal model), and its recording says so.
    #[error("{}", stopped_text(*at_s, *of_s))]
    Stopped {
        /// Mission time at the stop, s.
        at_s: f64,
        /// The mission's length, s.
        of_s: f64,
    },
}

/// "stopped by the operator at 940 s of 3018 s", as the error and `recording/end` say it.
pub fn stopped_text(at_s: f64, of_s: f64) -> String {
    format!(
        "stopped by the operator at {} s of {} s",
        crate::text::number(at_s.max(0.0)),
        crate::text::number(of_s)
    )
}

/// Set by Ctrl-C once [`stop_on_ctrl_c`] listens: a flight in simulated time lands (or, on the ideal model,
/// ends) at its next step, as a flight over UDP does.
static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether the operator asked the flights of this process to stop.
pub fn stop_requested() -> bool {
    STOP.load(std::sync::atomic::Ordering::Relaxed)
}

/// Listens for Ctrl-C on a thread of its own: the first asks the flight to stop ([`stop_requested`]), which
/// finishes its recording marked as stopped; a second ends the process at once (status 130).
pub fn stop_on_ctrl_c() {
    let _ = on_ctrl_c(|| {
        STOP.store(true, std::sync::atomic::Ordering::Relaxed);
        crate::errln!(
            "Ctrl-C: stopping the flight; its recording is finished and marked as stopped (Ctrl-C again ends at once)"
        );
    });
}

/// Calls `first` at the first Ctrl-C, on a thread of its own; a second Ctrl-C ends the process at once
/// (status 130, as a shell reports an interrupted program). An error if the thread cannot start.
pub fn on_ctrl_c(first: impl Fn() + Send + 'static) -> std::io::Result<()> {
    std::thread::Builder::new()
        .name("ctrl-c".into())
        .spawn(move || {
            let Ok(rt) = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
            else {
                return;
            };
            rt.block_on(async {
                if tokio::signal::ctrl_c().await.is_err() {
                    return;
                }
                first();
                if tokio::signal::ctrl_c().await.is_ok() {
                    crate::errln!("interrupted twice: exiting now");
                    std::process::exit(130);
                }
            });
        })
        .map(|_| ())
}

/// The error of a recording that failed while flying (the flight went on): what the SDK said, and, for a
/// file, how much of it is on disk and what became of it.
fn recording_failed(targets: Option<&Targets>, sdk: String) -> RunError {
    match targets.and_then(|t| t.save.as_deref()) {
        Some(path) => {
            let bytes = std::fs::metadata(path).map_or(0, |m| m.len());
            RunError::Recording(format!(
                "{}: writing stopped after {bytes} bytes ({sdk}; a full disk, or the file became \
                 unwritable): the file is kept as far as it got, and `check` reports it incomplete",
                path.display()
            ))
        }
        None => RunError::Recording(sdk),
    }
}

/// What `recording/end` says of a flight that ended with `result` at mission time `at_s`.
fn end_text(result: &Result<(), RunError>) -> String {
    match result {
        Ok(()) => crate::telemetry::schema::END_COMPLETE.into(),
        Err(e @ RunError::Stopped { .. }) => e.to_string(),
        Err(e) => format!("failed: {e}"),
    }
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
    info: &FlightInfo,
) -> Result<Option<Telemetry>, RunError> {
    let Some(t) = targets else { return Ok(None) };
    let rec = telemetry::open_stream(t, &m.name)?;
    Ok(Some(
        Telemetry::new(rec, m, info)?.with_flush_ticks(flush_ticks),
    ))
}

/// Where the gains of a flight came from, as its recording says: the file, or the built-in defaults.
pub fn gains_source(m: &Mission, gains: Option<&Path>) -> String {
    match gains.or(m.gains_path.as_deref()) {
        Some(p) => p.display().to_string(),
        None => "the built-in default gains (assets/gains.toml)".into(),
    }
}

/// How a flight on the ideal model is flown, beyond its mission and gains.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IdealOptions {
    /// Where the gains came from, for the recording ("given by the caller" when None).
    pub gains_source: Option<String>,
    /// Gain changes at mission times, s (a re-flown recording's), each from the first tick at or after it.
    pub gain_changes: Vec<(f64, Gains)>,
    /// The gains of the mission's profiles (a re-flown recording's); None: loaded from its files.
    pub profiles: Option<Vec<Gains>>,
}

impl IdealOptions {
    /// Options naming where the gains came from.
    pub fn from_source(gains_source: &str) -> Self {
        Self {
            gains_source: Some(gains_source.to_owned()),
            ..Self::default()
        }
    }
}

/// Gain changes at mission times, handed out at the first tick at or after each.
struct GainSchedule<'a> {
    pending: std::iter::Peekable<std::slice::Iter<'a, (f64, Gains)>>,
}

impl<'a> GainSchedule<'a> {
    fn new(changes: &'a [(f64, Gains)]) -> Self {
        Self {
            pending: changes.iter().peekable(),
        }
    }

    /// The next change due by mission time `t_s`, if any.
    fn due(&mut self, t_s: f64) -> Option<&'a (f64, Gains)> {
        self.pending.next_if(|(at_s, _)| t_s >= *at_s)
    }
}

/// Loads the gains of the mission's `[profiles]`, in its order, each certified on its own for the
/// mission's vehicle and theta_max ([`design::certify`]): a profile that is not is refused, named.
pub fn load_profiles(m: &Mission) -> Result<Vec<Gains>, FileError> {
    m.profiles
        .iter()
        .map(|(name, p)| {
            let g = Gains::load_for(p, m.control.law)?;
            certify_profile(m, name, &g).map_err(|why| FileError::whole(p, why))?;
            Ok(g)
        })
        .collect()
}

/// Whether the profile `name` of `m` (its gains `g`) is certified for the flight: else why, in words.
pub fn certify_profile(m: &Mission, name: &str, g: &Gains) -> Result<(), String> {
    crate::control::heading::certify_for_mission(g, m).map_err(|why| {
        format!(
            "gain profile `{}` of mission `{}` is not certified for its vehicle: {why}",
            crate::text::clip(name),
            crate::text::clip(&m.name)
        )
    })
}

/// Checks profiles carried by a recording (re-flown without their files) as [`load_profiles`] checks files.
pub fn certify_profiles(m: &Mission, profiles: &[Gains]) -> Result<(), String> {
    m.profiles
        .iter()
        .zip(profiles)
        .try_for_each(|((name, _), g)| certify_profile(m, name, g))
}

/// The profiles' gains by name, for the recording.
fn profile_table(m: &Mission, profiles: &[Gains]) -> std::collections::BTreeMap<String, Gains> {
    m.profiles
        .iter()
        .map(|(n, _)| n.clone())
        .zip(profiles.iter().copied())
        .collect()
}

/// Flies `m` with `gains` on the ideal model as `opts` says, recording to `targets` if given and handing
/// every tick to `extra` as well.
pub fn fly_ideal(
    m: &Mission,
    gains: Gains,
    opts: &IdealOptions,
    targets: Option<&Targets>,
    extra: &mut dyn FlightObserver,
) -> Result<FlyReport, RunError> {
    let start = Instant::now();
    let profiles = match &opts.profiles {
        Some(p) => {
            certify_profiles(m, p).map_err(RunError::Uncertified)?;
            p.clone()
        }
        None => load_profiles(m)?,
    };
    let source = opts
        .gains_source
        .as_deref()
        .unwrap_or("given by the caller");
    let mut info = FlightInfo::new(m, &gains, source, ModelInfo::Ideal);
    info.profiles = profile_table(m, &profiles);
    let telemetry = open_telemetry(m, targets, Telemetry::FLUSH_TICKS, &info)?;
    let mut observers = (
        (MetricsAccumulator::for_mission(m, &gains), telemetry),
        Dyn(extra),
    );
    let mut flight = IdealFlight::new(m, gains).with_profiles(profiles);
    let mut events = Vec::new();
    observers.gains_changed(0, &gains, "initial gains", Level::Info);
    let mut schedule = GainSchedule::new(&opts.gain_changes);
    let mut result = Ok(());
    while let Some(r) = {
        while let Some((at_s, g)) = schedule.due(flight.next_tick_s()) {
            let t_ns = (at_s * 1e9).round() as i64;
            observers.gains_changed(t_ns, g, "re-flown gain change", Level::Info);
            flight.set_gains(*g);
        }
        if stop_requested() {
            let at_s = flight.next_tick_s();
            let e = RunError::Stopped {
                at_s,
                of_s: m.duration_s(),
            };
            let t_ns = (at_s * 1e9).round() as i64;
            observers.event(t_ns, Level::Warn, &e.to_string());
            result = Err(e);
            None
        } else {
            flight.step()
        }
    } {
        observers.tick(&r);
        for (t_ns, e) in flight.take_events() {
            if let FlightEvent::ProfileSwitched { name, gains, .. } = &e {
                observers.gains_changed(t_ns, gains, &format!("profile {name}"), Level::Info);
            }
            observers.event(t_ns, e.level(), &e.to_string());
            events.push(EventRecord::new(t_ns as f64 * 1e-9, f64::NAN, &e));
        }
    }
    if result.is_ok() && flight.overran() {
        let e = RunError::Overran {
            flown_s: flight.next_tick_s(),
            mission_s: m.duration_s(),
        };
        let t_ns = (flight.next_tick_s() * 1e9).round() as i64;
        observers.event(t_ns, Level::Error, &e.to_string());
        result = Err(e);
    }
    if let Some(t) = &mut (observers.0).1 {
        t.set_end(end_text(&result));
    }
    observers.finish();
    let ((metrics, telemetry), _) = observers;
    if let Some(e) = telemetry.as_ref().and_then(|t| t.last_error.clone()) {
        return Err(recording_failed(targets, e));
    }
    result?;
    Ok(FlyReport {
        mission: m.name.clone(),
        summary: metrics.summary(),
        drone_ticks: Vec::new(),
        wall_time_s: start.elapsed().as_secs_f64(),
        recording: targets.and_then(|t| t.save.clone()),
        truth: None,
        events,
        ticks_without_estimate: 0,
        error: None,
    })
}

/// A `dyn FlightObserver` as a sized observer.
struct Dyn<'a>(&'a mut dyn FlightObserver);

impl FlightObserver for Dyn<'_> {
    fn tick(&mut self, r: &crate::record::TickRecord) {
        self.0.tick(r);
    }
    fn gains_changed(&mut self, t_ns: i64, g: &Gains, why: &str, level: Level) {
        self.0.gains_changed(t_ns, g, why, level);
    }
    fn event(&mut self, t_ns: i64, level: Level, text: &str) {
        self.0.event(t_ns, level, text);
    }
    fn finish(&mut self) {
        self.0.finish();
    }
}

/// How a flight through the link is flown.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinkOptions {
    /// The drone over UDP, or None for the emulated AR.Drone in this process.
    pub drone: Option<DroneAddress>,
    /// The drone's video port (TCP 5555 on an AR.Drone 2.0), read and recorded during a flight over UDP;
    /// None: no video.
    pub video_port: Option<u16>,
    /// The flight's settings (time-outs, full navdata, the inner-loop model).
    pub flight: FlightConfig,
    /// The in-process emulator.
    pub emulator: EmulatorConfig,
    /// Faults of each direction of the in-process emulator's simulated Wi-Fi.
    pub faults: Faults,
    /// Seed of those faults.
    pub link_seed: u64,
    /// Where the gains came from, for the recording.
    pub gains_source: Option<String>,
    /// Gain changes at mission times, s (a re-flown recording's).
    pub gain_changes: Vec<(f64, Gains)>,
    /// Keep every control tick in the report ([`FlyReport::drone_ticks`]).
    pub keep_ticks: bool,
    /// The gains of the mission's profiles (a re-flown recording's); None: loaded from its files.
    pub profiles: Option<Vec<Gains>>,
}

/// What a recording says of the model a flight through the link flew on.
fn link_model(opts: &LinkOptions) -> ModelInfo {
    match opts.drone {
        Some(d) => ModelInfo::Udp {
            ip: d.ip.to_string(),
            at_port: d.at_port,
            navdata_port: d.navdata_port,
            config_port: d.config_port,
            video_port: opts.video_port,
            flight: opts.flight,
        },
        None => ModelInfo::Emulator {
            link_seed: opts.link_seed,
            faults: opts.faults,
            emulator: opts.emulator,
            flight: opts.flight,
        },
    }
}

/// Flies `flight` over UDP to `drone` until it is over (Ctrl-C lands first): the flight's error, if any, and
/// its control ticks that found no estimate.
fn fly_over_udp(
    mut flight: DroneFlight,
    drone: DroneAddress,
    video_port: Option<u16>,
    recorder: &mut DroneRecorder,
) -> (Result<(), RunError>, u64) {
    let rt = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => return (Err(RunError::Io(e)), 0),
    };
    let interrupted = std::cell::Cell::new(false);
    let io = rt.block_on(crate::link::udp::fly_with_video(
        &mut flight,
        drone,
        recorder,
        None,
        video_port.map(|p| std::net::SocketAddr::new(drone.ip, p)),
        async {
            let _ = tokio::signal::ctrl_c().await;
            interrupted.set(true);
        },
    ));
    // The mission time of the stop: the Interrupted event's (0 before the mission started).
    let stopped_at = interrupted.get().then(|| {
        recorder
            .events
            .iter()
            .rfind(|(_, e)| matches!(e, FlightEvent::Interrupted))
            .map_or(0.0, |(t, _)| if t.is_finite() { *t } else { 0.0 })
    });
    let result = match (io, flight.error(), stopped_at) {
        (Err(e), _, _) => Err(RunError::Io(e)),
        (Ok(()), Some(e), _) => Err(RunError::Flight(e.clone())),
        (Ok(()), None, Some(at_s)) => Err(RunError::Stopped {
            at_s,
            of_s: flight.mission().duration_s(),
        }),
        (Ok(()), None, None) => Ok(()),
    };
    (result, flight.ticks_without_estimate())
}

/// Flies `flight` on the in-process emulator in simulated time, with the gain changes of `opts`.
fn fly_in_process(
    m: &Mission,
    flight: DroneFlight,
    opts: &LinkOptions,
    recorder: &mut DroneRecorder,
) -> (Result<(), RunError>, u64) {
    let mut rig = InProcess::new(flight, opts.emulator, opts.faults, opts.link_seed);
    let limit = Duration::from_secs_f64(m.duration_s() + 120.0);
    let mut schedule = GainSchedule::new(&opts.gain_changes);
    let mut stopped_at = None;
    let r = rig.run_with(recorder, limit, |flight, now, obs| {
        let t_s = flight.event_time_s(now);
        while let Some((at_s, g)) = schedule.due(t_s) {
            let why = format!("re-flown gain change of {at_s:.3} s");
            obs.gains_changed(now, t_s, g, &why, Level::Info);
            flight.controller_mut().set_gains(*g);
        }
        // Ctrl-C: land, as a flight over UDP does.
        if stopped_at.is_none() && stop_requested() {
            stopped_at = Some(if t_s.is_finite() { t_s } else { 0.0 });
            obs.event(now, t_s, &FlightEvent::Interrupted);
            flight.land(now);
        }
    });
    let result = match (r, stopped_at) {
        (Err(inproc::RunError::Flight(e)), _) => Err(RunError::Flight(e)),
        (Err(inproc::RunError::TimedOut { limit, phase }), _) => {
            Err(RunError::SimTimeout { limit, phase })
        }
        (Ok(()), Some(at_s)) => Err(RunError::Stopped {
            at_s,
            of_s: m.duration_s(),
        }),
        (Ok(()), None) => Ok(()),
    };
    (result, rig.flight.ticks_without_estimate())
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
    let source = opts
        .gains_source
        .as_deref()
        .unwrap_or("given by the caller");
    let profiles = match &opts.profiles {
        Some(p) => {
            certify_profiles(m, p).map_err(RunError::Uncertified)?;
            p.clone()
        }
        None => load_profiles(m).map_err(RunError::File)?,
    };
    let mut info = FlightInfo::new(m, &gains, source, link_model(opts));
    info.profiles = profile_table(m, &profiles);
    let telemetry = open_telemetry(m, targets, flush, &info)?;
    let mut recorder = DroneRecorder::new(m.settle_time_s, telemetry).for_mission(m, &gains);
    if opts.keep_ticks {
        recorder.ticks = Some(Vec::new());
    }
    crate::link::flight::DroneObserver::gains_changed(
        &mut recorder,
        Duration::ZERO,
        f64::NAN,
        &gains,
        "initial gains",
        Level::Info,
    );
    let (result, ticks_without_estimate) = match opts.drone {
        Some(drone) => {
            let flight =
                DroneFlight::new(m, gains, opts.flight, drone.navdata()).with_profiles(profiles);
            fly_over_udp(flight, drone, opts.video_port, &mut recorder)
        }
        None => {
            let flight = DroneFlight::new(m, gains, opts.flight, InProcess::drone_navdata_addr())
                .with_profiles(profiles);
            fly_in_process(m, flight, opts, &mut recorder)
        }
    };
    if let Some(t) = &mut recorder.telemetry {
        t.set_end(end_text(&result));
    }
    recorder.finish();
    link_report(
        m,
        opts,
        targets,
        start,
        recorder,
        result,
        ticks_without_estimate,
    )
}

/// The report of a flight through the link, and its error if it failed.
fn link_report(
    m: &Mission,
    opts: &LinkOptions,
    targets: Option<&Targets>,
    start: Instant,
    mut recorder: DroneRecorder,
    result: Result<(), RunError>,
    ticks_without_estimate: u64,
) -> Result<FlyReport, Box<FailedRun>> {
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
        error: None,
        drone_ticks: recorder.ticks.take().unwrap_or_default(),
    };
    let recording_error = recorder
        .telemetry
        .as_ref()
        .and_then(|t| t.last_error.clone());
    let error = match (recording_error, result) {
        (Some(e), _) => recording_failed(targets, e),
        (None, Err(e)) => e,
        (None, Ok(())) if ticks_without_estimate > 0 => RunError::NoEstimate {
            ticks: ticks_without_estimate,
        },
        (None, Ok(())) => return Ok(report),
    };
    let mut report = report;
    report.error = Some(error.to_string());
    Err(Box::new(FailedRun {
        error,
        report: Some(report),
    }))
}
