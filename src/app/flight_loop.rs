//! The flight loop of the window: a thread that flies the emulated AR.Drone (through the real codecs and
//! link state machine) in real time, takes the operator's commands from a channel and publishes snapshots on
//! another. It never waits for the window: snapshots are offered with `try_send` and dropped when the window
//! is behind; the recording (and a live viewer) gets every tick.

use std::sync::mpsc::{self, Receiver, Sender, SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::control::Gains;
use crate::link::client::LinkHealth;
use crate::link::flight::{Action, DroneFlight, DroneTick, FlightConfig, Level, Phase};
use crate::link::navdata::ControlState;
use crate::mission::{Mission, Reference};
use crate::model::State;
use crate::sim::ardrone::EmulatorConfig;
use crate::sim::inproc::{DroneObserver, InProcess};
use crate::sim::network::Faults;
use crate::telemetry::{self, Targets, Telemetry};

/// Every action, for availability reports.
pub const ACTIONS: [Action; 8] = [
    Action::TakeOff,
    Action::Start,
    Action::Pause,
    Action::Resume,
    Action::Abort,
    Action::Hover,
    Action::Land,
    Action::Emergency,
];

/// What the window asks of the loop.
#[derive(Debug, Clone)]
pub enum Command {
    /// An operator action.
    Act(Action),
    /// New gains, from the next control tick on; the text says what changed.
    SetGains(Gains, String),
    /// A new mission (refused while one runs).
    SetMission(Box<Mission>),
    /// Emulator fault knobs.
    Faults {
        /// Datagram loss, each way.
        loss: f64,
        /// One-way latency, ms.
        latency_ms: f64,
        /// Horizontal gust amplitude, m/s^2.
        gust_mps2: f64,
        /// Sensor-noise multiplier (1 = the emulator's defaults).
        noise: f64,
    },
    /// Start recording to this new `.rrd` file, or stop (None).
    Record(Option<std::path::PathBuf>),
    /// End the loop.
    Quit,
}

/// What the loop tells the window, about 50 times a second.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Time since the loop started, s.
    pub time_s: f64,
    /// Flight phase.
    pub phase: Phase,
    /// Mission time, s.
    pub mission_time_s: f64,
    /// State estimate.
    pub estimate: State,
    /// True pose of the emulator (x, z, theta).
    pub truth: (f64, f64, f64),
    /// The latest control tick (during a mission).
    pub tick: Option<DroneTick>,
    /// Reference at the latest tick.
    pub reference: Option<Reference>,
    /// Drone control state.
    pub control_state: Option<ControlState>,
    /// Battery, percent.
    pub battery_percent: Option<f64>,
    /// Link health.
    pub health: LinkHealth,
    /// Gains in use.
    pub gains: Gains,
    /// Whether each of [`ACTIONS`] can act now, or why not.
    pub can: [Result<(), &'static str>; 8],
    /// Events since the last snapshot: (mission time, warning, text).
    pub events: Vec<(f64, bool, String)>,
    /// The recording in progress.
    pub recording: Option<std::path::PathBuf>,
    /// The last refusal or error, if any.
    pub error: Option<String>,
}

/// The window's end of the loop.
pub struct FlightHandle {
    /// Commands to the loop.
    pub commands: Sender<Command>,
    /// Snapshots from the loop.
    pub snapshots: Receiver<Snapshot>,
    thread: Option<JoinHandle<()>>,
}

impl FlightHandle {
    /// Sends a command (a loop that has ended ignores it).
    pub fn send(&self, c: Command) {
        let _ = self.commands.send(c);
    }

    /// Ends the loop and waits for it.
    pub fn quit(&mut self) {
        self.send(Command::Quit);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for FlightHandle {
    fn drop(&mut self) {
        self.quit();
    }
}

/// How the loop runs.
#[derive(Debug, Clone)]
pub struct LoopConfig {
    /// The mission loaded at start.
    pub mission: Mission,
    /// The gains at start.
    pub gains: Gains,
    /// Stream live to this recording stream (a viewer), if any.
    pub live: Option<rerun::RecordingStream>,
    /// Simulated seconds per wall second (1 = real time; tests run faster).
    pub speed: f64,
}

struct Observer {
    telemetry: Option<Telemetry>,
    live: Option<Telemetry>,
    last_tick: Option<DroneTick>,
    events: Vec<(f64, bool, String)>,
}

impl DroneObserver for Observer {
    fn tick(&mut self, t: &DroneTick) {
        let extra = telemetry::drone_extras(t);
        for tel in [&mut self.telemetry, &mut self.live].into_iter().flatten() {
            tel.tick_with(&t.record, &extra);
        }
        self.last_tick = Some(*t);
    }

    fn event(&mut self, t_s: f64, level: Level, text: &str) {
        for tel in [&mut self.telemetry, &mut self.live].into_iter().flatten() {
            tel.event(
                (t_s * 1e9) as i64,
                if level == Level::Warn { "WARN" } else { "INFO" },
                text,
            );
        }
        self.events
            .push((t_s, level == Level::Warn, text.to_owned()));
    }
}

/// Starts the loop thread.
pub fn spawn(cfg: LoopConfig) -> FlightHandle {
    let (cmd_tx, cmd_rx) = mpsc::channel();
    let (snap_tx, snap_rx) = mpsc::sync_channel(64);
    let thread = std::thread::Builder::new()
        .name("flight-loop".into())
        .spawn(move || run(cfg, cmd_rx, snap_tx))
        .ok();
    FlightHandle {
        commands: cmd_tx,
        snapshots: snap_rx,
        thread,
    }
}

fn open_live(cfg: &LoopConfig) -> Option<Telemetry> {
    let rec = cfg.live.clone()?;
    Telemetry::new(rec, &cfg.mission)
        .ok()
        .map(|t| t.with_flush_ticks(Telemetry::LIVE_FLUSH_TICKS))
}

fn run(cfg: LoopConfig, commands: Receiver<Command>, snapshots: SyncSender<Snapshot>) {
    let flight_cfg = FlightConfig {
        auto: false,
        ..Default::default()
    };
    let flight = DroneFlight::new(
        &cfg.mission,
        cfg.gains,
        flight_cfg,
        InProcess::drone_navdata_addr(),
    );
    let base = EmulatorConfig::default();
    let mut rig = InProcess::new(flight, base, Faults::default(), 11);
    let mut obs = Observer {
        telemetry: None,
        live: open_live(&cfg),
        last_tick: None,
        events: Vec::new(),
    };
    if let Some(l) = &mut obs.live {
        crate::sim::FlightObserver::gains_changed(l, 0, &cfg.gains, "initial gains");
    }
    let mut recording: Option<std::path::PathBuf> = None;
    let mut mission = cfg.mission.clone();
    let mut error: Option<String> = None;
    let start = Instant::now();
    let mut last_snapshot = Instant::now() - Duration::from_secs(1);
    loop {
        while let Ok(c) = commands.try_recv() {
            let now = rig.now;
            match c {
                Command::Quit => {
                    for t in [&mut obs.telemetry, &mut obs.live].into_iter().flatten() {
                        crate::sim::FlightObserver::finish(t);
                    }
                    return;
                }
                Command::Act(a) => {
                    if let Err(why) = rig.flight.act(now, a) {
                        error = Some(format!("{a:?}: {why}"));
                    }
                }
                Command::SetGains(g, why) => {
                    rig.flight.controller_mut().set_gains(g);
                    let t_ns = (rig.flight.mission_time_s(now) * 1e9) as i64;
                    for t in [&mut obs.telemetry, &mut obs.live].into_iter().flatten() {
                        crate::sim::FlightObserver::gains_changed(t, t_ns, &g, &why);
                    }
                }
                Command::SetMission(m) => match rig.flight.set_mission(&m) {
                    Ok(()) => mission = *m,
                    Err(why) => error = Some(why.to_owned()),
                },
                Command::Faults {
                    loss,
                    latency_ms,
                    gust_mps2,
                    noise,
                } => {
                    let f = Faults {
                        loss: loss.clamp(0.0, 1.0),
                        latency: Duration::from_secs_f64(latency_ms.clamp(0.0, 5000.0) / 1e3),
                        ..Default::default()
                    };
                    rig.uplink.faults = f;
                    rig.downlink.faults = f;
                    let k = noise.clamp(0.0, 100.0);
                    let d = &mut rig.drone.cfg;
                    d.gust_mps2 = gust_mps2.max(0.0);
                    d.sonar_noise_m = base.sonar_noise_m * k;
                    d.velocity_noise_mps = base.velocity_noise_mps * k;
                    d.attitude_noise_rad = base.attitude_noise_rad * k;
                }
                Command::Record(path) => {
                    if let Some(t) = &mut obs.telemetry {
                        crate::sim::FlightObserver::finish(t);
                    }
                    obs.telemetry = None;
                    recording = None;
                    if let Some(p) = path {
                        match telemetry::open_stream(
                            &Targets {
                                save: Some(p.clone()),
                                connect: None,
                            },
                            &mission.name,
                        )
                        .and_then(|rec| Telemetry::new(rec, &mission))
                        {
                            Ok(mut t) => {
                                crate::sim::FlightObserver::gains_changed(
                                    &mut t,
                                    0,
                                    rig.flight.controller_mut().gains(),
                                    "gains at the start of the recording",
                                );
                                obs.telemetry =
                                    Some(t.with_flush_ticks(Telemetry::LIVE_FLUSH_TICKS));
                                recording = Some(p);
                            }
                            Err(e) => error = Some(e.to_string()),
                        }
                    }
                }
            }
        }
        // Advance simulated time to the wall clock (scaled), one physics step at a time.
        let target = Duration::from_secs_f64(start.elapsed().as_secs_f64() * cfg.speed);
        let mut steps = 0;
        while rig.now < target && steps < 200 {
            rig.advance(&mut obs);
            steps += 1;
        }
        if last_snapshot.elapsed() >= Duration::from_millis(20) {
            last_snapshot = Instant::now();
            let now = rig.now;
            let link = rig.flight.link();
            let t = rig.drone.truth();
            let snap = Snapshot {
                time_s: now.as_secs_f64(),
                phase: rig.flight.phase(),
                mission_time_s: rig.flight.mission_time_s(now),
                estimate: rig.flight.estimate(now),
                truth: (t.pos[0], t.pos[2], t.theta),
                tick: obs.last_tick,
                reference: obs.last_tick.map(|t| t.record.reference),
                control_state: link.control_state(),
                battery_percent: link
                    .latest()
                    .and_then(|n| n.demo)
                    .map(|d| d.battery_percent as f64),
                health: link.health(now),
                gains: *rig.flight.controller_mut().gains(),
                can: ACTIONS.map(|a| rig.flight.can(a)),
                events: std::mem::take(&mut obs.events),
                recording: recording.clone(),
                error: error.take(),
            };
            match snapshots.try_send(snap) {
                Ok(()) => {}
                Err(TrySendError::Full(s)) => obs.events = s.events,
                Err(TrySendError::Disconnected(_)) => return,
            }
        }
        if steps == 0 {
            std::thread::sleep(Duration::from_micros(500));
        }
    }
}
