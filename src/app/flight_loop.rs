//! The flight loop of the window: a thread that flies the emulated AR.Drone in this process (through the real
//! codecs and link state machine, in real time) or a drone over UDP (a real AR.Drone, or `sim-drone`), takes
//! the operator's commands from a channel and publishes snapshots on another. It never waits for the window:
//! snapshots are offered with `try_send` and dropped when the window is behind; the recording (and a live
//! viewer) gets every tick. Tokio appears only where the UDP sockets need it ([`UdpLink`]).

use std::sync::mpsc::{self, Receiver, Sender, SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::control::Gains;
use crate::link::client::LinkHealth;
use crate::link::events::FlightEvent;
use crate::link::flight::{Action, DroneFlight, DroneObserver, DroneTick, FlightConfig, Phase};
use crate::link::navdata::ControlState;
use crate::link::udp::{DroneAddress, UdpLink};
use crate::mission::Mission;
use crate::model::State;
use crate::params::PhysicalParams;
use crate::record::Level;
use crate::sim::ardrone::EmulatorConfig;
use crate::sim::inproc::InProcess;
use crate::sim::network::Faults;
use crate::telemetry::Telemetry;
use crate::telemetry::info::{FlightInfo, ModelInfo};

pub use super::fault_knobs::FaultKnobs;

mod camera;
mod law;
mod observer;
mod recording;
mod snapshot;
pub use camera::CameraOptions;
use observer::{Observer, SessionClock};

/// Every action, for availability reports.
pub const ACTIONS: [Action; 10] = [
    Action::TakeOff,
    Action::Start,
    Action::Pause,
    Action::Resume,
    Action::Abort,
    Action::Hover,
    Action::Land,
    Action::Emergency,
    Action::ResetEmergency,
    Action::ResumeAutopilot,
];

/// Which drone the loop flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Connection {
    /// The emulated AR.Drone, in this process.
    Emulated,
    /// A drone over UDP: a real AR.Drone (192.168.1.1, ports 5556 and 5554) or `sim-drone`.
    Drone(DroneAddress),
}

impl std::fmt::Display for Connection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Connection::Emulated => write!(f, "emulated AR.Drone (in process)"),
            Connection::Drone(d) => write!(
                f,
                "AR.Drone at {} (AT {}, navdata {})",
                d.ip, d.at_port, d.navdata_port
            ),
        }
    }
}

/// Why the link cannot be dropped while the drone is in the air.
pub const AIRBORNE: &str = "the drone is in the air: land it first (or use the emergency stop)";

/// What the window asks of the loop.
#[derive(Debug, Clone)]
pub enum Command {
    /// Connect to this drone (refused while connected); `full_navdata` asks for the ~200 Hz navdata stream
    /// instead of the 15 Hz demo stream.
    Connect {
        /// The drone.
        to: Connection,
        /// Full navdata.
        full_navdata: bool,
    },
    /// Drop the link (refused while the drone is airborne).
    Disconnect,
    /// Send the drone in the air to a point ("go here", confirmed by the operator): x, y, z in m.
    GoHere {
        /// x, m.
        x: f64,
        /// y, m.
        y: f64,
        /// Altitude, m.
        z: f64,
    },
    /// An operator action.
    Act(Action),
    /// The in-process emulator's battery changed for one this full (percent), on the ground.
    SwapBattery(f64),
    /// The operator's manual command (None: every key released); the first takes the drone by hand.
    Manual(Option<crate::link::flight::ManualInput>),
    /// New gains, from the next control tick on.
    SetGains {
        /// The gains.
        gains: Gains,
        /// What changed, for the log and the recording ("Kz1 5.77 -> 20 (window)").
        why: String,
        /// The log line's level: WARN for a set that breaks a section-3.4 condition.
        level: Level,
    },
    /// A new mission (refused while one runs).
    SetMission(Box<Mission>),
    /// A mission to replace the running one at the end of its current piece (confirmed by the operator).
    QueueMission(Box<Mission>),
    /// Drop the queued mission.
    CancelQueued,
    /// Emulator fault knobs (kept for the next emulated connection).
    Faults(FaultKnobs),
    /// Switch the drone's camera (`video:video_channel`).
    Camera(crate::params::Camera),
    /// Fly this 3-D control law from now on (on the ground only): every mission flown takes it.
    SetLaw(crate::params::ControlLaw),
    /// Start recording to this new `.rrd` file, or stop (None).
    Record(Option<std::path::PathBuf>),
    /// An operator's action of the window's own (a declined gain edit, a knob), for the log and the
    /// recording, with its values.
    Note(Level, String),
    /// End the loop.
    Quit,
}

/// A failsafe of the link that has taken the drone out of the flight loop's hands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailsafeInForce {
    /// Stale navdata: the hover command is sent.
    Hover,
    /// Stale navdata for longer, or a low battery: the landing command is sent.
    Landing,
}

/// What the loop tells the window, about 50 times a second.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The drone flown, or None while disconnected (the other fields then describe the last connection).
    pub connection: Option<Connection>,
    /// Whether the link can be dropped now, or why not.
    pub can_disconnect: Result<(), &'static str>,
    /// Time since the connection, s.
    pub time_s: f64,
    /// The session clock, s: one timeline for the plots, the log and the recordings, through every
    /// connection of this window (each starts a second after the last one's latest time).
    pub session_s: f64,
    /// Where the running or paused mission is (the mission clock), if one is.
    pub progress: Option<crate::link::flight::Progress>,
    /// The drone reports emergency (state bit 31) in its latest navdata.
    pub drone_emergency: bool,
    /// The link's failsafe in force, if any.
    pub failsafe: Option<FailsafeInForce>,
    /// Flight phase.
    pub phase: Phase,
    /// Mission time, s.
    pub mission_time_s: f64,
    /// State estimate.
    pub estimate: State,
    /// Its 3-D part: y, phi, psi and their rates.
    pub lateral: crate::model::Lateral,
    /// The latest control tick (during a mission).
    pub tick: Option<DroneTick>,
    /// Drone control state.
    pub control_state: Option<ControlState>,
    /// Battery, percent.
    pub battery_percent: Option<f64>,
    /// Link health.
    pub health: LinkHealth,
    /// Gains in use.
    pub gains: Gains,
    /// Whether each of [`ACTIONS`] can act now, or why not.
    pub can: [Result<(), &'static str>; 10],
    /// The operator flies the drone by hand.
    pub manual: bool,
    /// The PCMD the link sends next.
    pub pcmd: crate::link::at::Pcmd,
    /// The pre-flight checklist (see [`DroneFlight::preflight`]).
    pub preflight: Vec<crate::link::flight::PreflightItem>,
    /// Events since the last snapshot: (session time s, level, text).
    pub events: Vec<(f64, Level, String)>,
    /// The recording in progress.
    pub recording: Option<std::path::PathBuf>,
    /// The last refusal or error, if any.
    pub error: Option<String>,
    /// The mission flown (its name).
    pub mission_name: String,
    /// The mission flown (the next connection's while disconnected).
    pub mission: std::sync::Arc<Mission>,
    /// The vehicle of the mission flown (its `[params]`): what the gains are checked and designed for.
    pub vehicle: PhysicalParams,
    /// The queued mission's name and when it takes over (mission clock, s).
    pub queued: Option<(String, f64)>,
    /// Who landed the drone, if it landed in flight without the station asking (the state bits' words).
    pub landed_by: Option<&'static str>,
}

/// The window's end of the loop.
pub struct FlightHandle {
    /// Commands to the loop.
    pub commands: Sender<Command>,
    /// Snapshots from the loop.
    pub snapshots: Receiver<Snapshot>,
    thread: Option<JoinHandle<()>>,
    /// Signalled when the loop has ended (taken by [`Self::land_at_exit`]).
    done: Option<Receiver<()>>,
}

/// The loop of the window, for a process that ends without the window being dropped: Xlib ends the process
/// with `exit(1)` when the display connection breaks (`xdotool windowkill`, a display server gone), and
/// [`land_at_exit`] then lands the drone before the process goes.
static AT_EXIT: std::sync::Mutex<Option<(Sender<Command>, Receiver<()>)>> =
    std::sync::Mutex::new(None);

/// Run by the C library's `exit`: if the window's loop is still running, it is told to quit (landing a drone
/// over UDP in the air first, as a close does) and waited for, at most 30 s.
pub extern "C" fn land_at_exit() {
    let Some((commands, done)) = AT_EXIT.lock().ok().and_then(|mut g| g.take()) else {
        return;
    };
    // Not eprintln!, which panics when stderr is gone: nothing here may unwind into the C library.
    crate::errln!(
        "the station is ending with its flight loop still running (the display connection was lost?): landing a drone in the air first"
    );
    if commands.send(Command::Quit).is_ok() {
        let _ = done.recv_timeout(Duration::from_secs(30));
    }
}

impl FlightHandle {
    /// Makes [`land_at_exit`] act on this loop if the process ends before the handle is dropped (the
    /// window's; [`crate::app::run_window`] registers the hook with the C library).
    pub fn land_at_exit(&mut self) {
        if let (Some(done), Ok(mut g)) = (self.done.take(), AT_EXIT.lock()) {
            *g = Some((self.commands.clone(), done));
        }
    }

    /// Sends a command (a loop that has ended ignores it).
    pub fn send(&self, c: Command) {
        let _ = self.commands.send(c);
    }

    /// Ends the loop and waits for it.
    pub fn quit(&mut self) {
        if let Ok(mut g) = AT_EXIT.lock() {
            *g = None;
        }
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
    /// The drone to connect to at start.
    pub connect: Connection,
    /// The emulated drone (before the fault knobs).
    pub emulator: EmulatorConfig,
    /// The drone's configuration to set instead of the mission's `[drone]` (a drone profile).
    pub drone: Option<crate::params::DroneConfig>,
    /// The camera: where its pictures go and how it is reached (None: no video).
    pub camera: Option<CameraOptions>,
}

/// Starts the loop thread.
pub fn spawn(cfg: LoopConfig) -> FlightHandle {
    let (cmd_tx, cmd_rx) = mpsc::channel();
    let (snap_tx, snap_rx) = mpsc::sync_channel(64);
    let (done_tx, done_rx) = mpsc::channel();
    let thread = std::thread::Builder::new()
        .name("flight-loop".into())
        .spawn(move || {
            run(cfg, cmd_rx, snap_tx);
            let _ = done_tx.send(());
        })
        .ok();
    FlightHandle {
        commands: cmd_tx,
        snapshots: snap_rx,
        thread,
        done: Some(done_rx),
    }
}

fn open_live(cfg: &LoopConfig) -> Option<Telemetry> {
    let rec = cfg.live.clone()?;
    let info = FlightInfo::new(
        &cfg.mission,
        &cfg.gains,
        "the window",
        ModelInfo::Window {
            vehicle: "the window's live stream".into(),
            video: cfg.camera.is_some(),
        },
    );
    Telemetry::new(rec, &cfg.mission, &info)
        .ok()
        .map(|t| t.with_flush_ticks(Telemetry::LIVE_FLUSH_TICKS))
}

/// The drone being flown.
enum Drone {
    /// The emulator in this process, advanced to the wall clock (scaled) from `since`, and its camera (served
    /// on a loopback TCP port, as a drone's is on 5555).
    Emulated {
        rig: Box<InProcess>,
        since: Instant,
        camera: Option<crate::sim::camera::CameraServer>,
    },
    /// A drone over UDP.
    Udp {
        flight: Box<DroneFlight>,
        link: UdpLink,
    },
}

impl Drone {
    fn flight(&self) -> &DroneFlight {
        match self {
            Drone::Emulated { rig, .. } => &rig.flight,
            Drone::Udp { flight, .. } => flight,
        }
    }

    fn flight_mut(&mut self) -> &mut DroneFlight {
        match self {
            Drone::Emulated { rig, .. } => &mut rig.flight,
            Drone::Udp { flight, .. } => flight,
        }
    }

    fn now(&self) -> Duration {
        match self {
            Drone::Emulated { rig, .. } => rig.now,
            Drone::Udp { link, .. } => link.now(),
        }
    }

    fn connection(&self) -> Connection {
        match self {
            Drone::Emulated { .. } => Connection::Emulated,
            Drone::Udp { link, .. } => Connection::Drone(link.drone()),
        }
    }

    /// Whether the link may be dropped: only with the drone on the ground (or the flight over).
    fn can_disconnect(&self) -> Result<(), &'static str> {
        if self.flight().on_ground() {
            Ok(())
        } else {
            Err(AIRBORNE)
        }
    }
}

/// The loop's state between commands.
struct Loop {
    cfg: LoopConfig,
    base: EmulatorConfig,
    knobs: FaultKnobs,
    drone: Option<Drone>,
    obs: Observer,
    mission: Mission,
    gains: Gains,
    recording: Option<std::path::PathBuf>,
    error: Option<String>,
    last: Option<Snapshot>,
    rt: Option<tokio::runtime::Runtime>,
    /// The mission flown, shared with the snapshots.
    flown: std::sync::Arc<Mission>,
    /// The camera's feed while connected.
    feed: Option<super::camera_feed::CameraFeed>,
    /// The control law the operator chose, over the missions' `[control] law`.
    law: Option<crate::params::ControlLaw>,
}

impl Loop {
    /// The mission flown now (the flight's, while connected).
    fn mission(&self) -> &Mission {
        self.drone
            .as_ref()
            .map_or(&self.mission, |d| d.flight().mission())
    }

    fn connect(&mut self, to: Connection, full_navdata: bool) {
        if let Some(d) = &self.drone {
            self.error = Some(format!(
                "connect: already connected to {}; disconnect first",
                d.connection()
            ));
            return;
        }
        let mut flight_cfg = FlightConfig {
            auto: false,
            ..Default::default()
        };
        flight_cfg.link.full_navdata = full_navdata;
        flight_cfg.drone = self.cfg.drone;
        // The mission's gain profiles, switched at its segment boundaries.
        let profiles = match crate::runner::load_profiles(&self.mission) {
            Ok(p) => p,
            Err(e) => {
                self.error = Some(format!("connect: {e}"));
                return;
            }
        };
        match to {
            Connection::Emulated => {
                let flight = DroneFlight::new(
                    &self.mission,
                    self.gains,
                    flight_cfg,
                    InProcess::drone_navdata_addr(),
                )
                .with_profiles(profiles);
                let boot = self.knobs.boot(&self.base);
                let mut rig = Box::new(InProcess::new(flight, boot, Faults::default(), 11));
                self.knobs.apply(&mut rig, &self.base);
                let camera = self.emulator_camera(&mut rig);
                let video = camera.as_ref().map(|c| c.addr);
                self.drone = Some(Drone::Emulated {
                    rig,
                    since: Instant::now(),
                    camera,
                });
                self.start_feed(video);
            }
            Connection::Drone(addr) => {
                let rt = match &self.rt {
                    Some(rt) => rt,
                    None => match tokio::runtime::Builder::new_current_thread()
                        .enable_all()
                        .build()
                    {
                        Ok(rt) => self.rt.insert(rt),
                        Err(e) => {
                            self.error =
                                Some(format!("connect: cannot start the UDP runtime: {e}"));
                            return;
                        }
                    },
                };
                match rt.block_on(UdpLink::bind(addr)) {
                    Ok(link) => {
                        let flight =
                            DroneFlight::new(&self.mission, self.gains, flight_cfg, addr.navdata())
                                .with_profiles(profiles);
                        self.drone = Some(Drone::Udp {
                            flight: Box::new(flight),
                            link,
                        });
                        let video = self
                            .cfg
                            .camera
                            .as_ref()
                            .map(|c| std::net::SocketAddr::new(addr.ip, c.video_port));
                        self.start_feed(video);
                    }
                    Err(e) => {
                        self.error = Some(format!("connect to {}: {e}", to));
                        return;
                    }
                }
            }
        }
        self.obs.last_tick = None;
        self.obs.video_connected = None;
        self.obs.camera = crate::params::Camera::Front;
        self.obs.clock.connect();
        self.obs
            .note(Duration::ZERO, Level::Info, format!("connected to {to}"));
    }

    fn disconnect(&mut self) {
        let Some(d) = &self.drone else {
            self.error = Some("disconnect: not connected".into());
            return;
        };
        if let Err(why) = d.can_disconnect() {
            self.error = Some(format!("disconnect: {why}"));
            return;
        }
        let t = d.now();
        let text = format!("disconnected from {}", d.connection());
        self.last = Some(self.connected_snapshot(d));
        self.feed = None;
        // The flight's mission (a queued one may have taken over) is the one the next connection flies.
        self.mission = d.flight().mission().clone();
        self.drone = None;
        self.obs.note(t, Level::Info, text);
    }

    /// A drone over UDP still in the air when the loop must end is landed first (for at most 20 s): left
    /// alone it would hover on its own until its battery ran out. The in-process emulator ends with the loop.
    fn land_before_quitting(&mut self) {
        let Some(Drone::Udp { flight, link }) = &mut self.drone else {
            return;
        };
        if flight.on_ground() {
            return;
        }
        let now = link.now();
        self.obs.event(
            now,
            flight.mission_time_s(now),
            &FlightEvent::StationClosing,
        );
        flight.land(now);
        // The window may be gone already: the terminal hears what happens (if it is gone too, the landing
        // goes on: `errln!` never panics).
        let drone = Connection::Drone(link.drone());
        crate::errln!("{drone}: {}", FlightEvent::StationClosing);
        let until = now + Duration::from_secs(20);
        while !flight.on_ground() && link.now() < until {
            if let Some(rt) = &self.rt {
                rt.block_on(link.step(flight, &mut self.obs, Duration::from_millis(5)));
            } else {
                break;
            }
        }
        if flight.on_ground() {
            crate::errln!("{drone}: landed");
        } else {
            crate::errln!(
                "{drone}: still airborne 20 s after the landing command: land it by hand"
            );
        }
    }

    /// The link's time of the connection, or where the session clock stands while disconnected.
    fn link_now(&self) -> Duration {
        self.drone.as_ref().map_or_else(
            || self.obs.clock.last.saturating_sub(self.obs.clock.offset),
            Drone::now,
        )
    }

    /// An event of the window's own, now.
    fn note_now(&mut self, level: Level, text: String) {
        let now = self.link_now();
        self.obs.note(now, level, text);
    }

    /// Serves one command; false when the loop must end.
    fn command(&mut self, c: Command) -> bool {
        match c {
            Command::Quit => {
                self.land_before_quitting();
                self.finish_recordings();
                return false;
            }
            Command::Connect { to, full_navdata } => self.connect(to, full_navdata),
            Command::Disconnect => self.disconnect(),
            Command::Manual(input) => match &mut self.drone {
                Some(d) => {
                    let now = d.now();
                    if let Err(why) = d.flight_mut().manual(now, input) {
                        self.error = Some(format!("manual: {why}"));
                    }
                }
                None => self.error = Some("manual: not connected".into()),
            },
            Command::GoHere { x, y, z } => match &mut self.drone {
                Some(d) => {
                    let now = d.now();
                    if let Err(why) = d.flight_mut().go_here(now, x, y, z) {
                        self.error = Some(why);
                    }
                }
                None => self.error = Some("go here: not connected".into()),
            },
            Command::Act(a) => match &mut self.drone {
                Some(d) => {
                    let now = d.now();
                    if let Err(why) = d.flight_mut().act(now, a) {
                        self.error = Some(format!("{a}: {why}"));
                    }
                }
                None => self.error = Some(format!("{a}: not connected")),
            },
            Command::SetGains { gains, why, level } => {
                self.gains = gains;
                let mut now = self.obs.clock.last.saturating_sub(self.obs.clock.offset);
                if let Some(d) = &mut self.drone {
                    now = d.now();
                    d.flight_mut().controller_mut().set_gains(gains);
                }
                let at = self.obs.clock.at(now);
                for t in [&mut self.obs.telemetry, &mut self.obs.live]
                    .into_iter()
                    .flatten()
                {
                    t.gains_changed_at(Observer::both(at), &gains, &why, level);
                }
                // The same line in the window's log (the recording has it as a gains change, above).
                // With the values: a line that says what was set, not only why.
                let values: Vec<String> = gains
                    .iter()
                    .map(|(l, i, v)| format!("K{l}{i} {}", crate::text::number(v)))
                    .collect();
                self.obs.events.push((
                    at.as_secs_f64(),
                    level,
                    format!("gains: {why}: {}", values.join(", ")),
                ));
            }
            Command::SetLaw(law) => self.set_law(law),
            Command::SetMission(mut m) => {
                self.operators_law(&mut m);
                match &mut self.drone {
                    Some(d) => {
                        if let Err(why) = d.flight_mut().set_mission(&m) {
                            self.error = Some(why.to_owned());
                        }
                    }
                    None => self.mission = *m,
                }
            }
            Command::QueueMission(mut m) => {
                self.operators_law(&mut m);
                match &mut self.drone {
                    Some(d) => {
                        let now = d.now();
                        if let Err(why) = d.flight_mut().queue_mission(now, &m) {
                            self.error = Some(format!("queue the mission: {why}"));
                        }
                    }
                    None => self.error = Some("queue the mission: not connected".into()),
                }
            }
            Command::CancelQueued => {
                if let Some(d) = &mut self.drone {
                    let now = d.now();
                    d.flight_mut().cancel_queued(now);
                }
            }
            Command::Faults(k) => {
                let changes = k.changes(&self.knobs);
                if !changes.is_empty() {
                    self.note_now(
                        Level::Info,
                        format!("emulator fault knobs: {}", changes.join(", ")),
                    );
                }
                self.knobs = k;
                if let Some(Drone::Emulated { rig, .. }) = &mut self.drone {
                    k.apply(rig, &self.base);
                }
            }
            Command::SwapBattery(percent) => {
                match &mut self.drone {
                    Some(Drone::Emulated { rig, .. }) => match rig.drone.swap_battery(percent) {
                        Ok(()) => self.note_now(
                            Level::Info,
                            format!("emulator: battery changed, {percent:.0} % full"),
                        ),
                        Err(why) => self.error = Some(format!("change the battery: {why}")),
                    },
                    _ => self.error = Some(
                        "change the battery: only the in-process emulator's (connect to it first)"
                            .into(),
                    ),
                }
            }
            Command::Camera(camera) => match &mut self.drone {
                Some(d) => {
                    let now = d.now();
                    if let Err(why) = d.flight_mut().set_camera(now, camera) {
                        self.error = Some(format!("the {} camera: {why}", camera.name()));
                    }
                }
                None => self.error = Some(format!("the {} camera: not connected", camera.name())),
            },
            Command::Record(path) => self.record(path),
            Command::Note(level, text) => self.note_now(level, text),
        }
        true
    }

    /// Advances the drone: the emulator up to the (scaled) wall clock, at most 200 physics steps; a drone
    /// over UDP by one round of its link, waiting at most 2 ms for navdata. False when nothing was due.
    fn advance(&mut self) -> bool {
        match &mut self.drone {
            None => false,
            Some(Drone::Emulated { rig, since, camera }) => {
                let target =
                    Duration::from_secs_f64(since.elapsed().as_secs_f64() * self.cfg.speed);
                let mut steps = 0;
                while rig.now < target && steps < 200 {
                    rig.advance(&mut self.obs);
                    steps += 1;
                }
                if let Some(c) = camera
                    && steps > 0
                {
                    // The camera films the true pose, on the drone's clock, as its configuration asks.
                    c.film(&rig.drone, rig.now.as_millis() as u32);
                }
                steps > 0
            }
            Some(Drone::Udp { flight, link }) => {
                if let Some(rt) = &self.rt {
                    rt.block_on(link.step(flight, &mut self.obs, Duration::from_millis(2)));
                }
                true
            }
        }
    }
}

fn run(cfg: LoopConfig, commands: Receiver<Command>, snapshots: SyncSender<Snapshot>) {
    let mut obs = Observer {
        video_connected: None,
        camera: crate::params::Camera::Front,
        telemetry: None,
        live: open_live(&cfg),
        last_tick: None,
        events: Vec::new(),
        clock: SessionClock::default(),
    };
    if let Some(l) = &mut obs.live {
        crate::record::FlightObserver::gains_changed(
            l,
            0,
            &cfg.gains,
            "initial gains",
            crate::record::Level::Info,
        );
    }
    let lp_mission = cfg.mission.clone();
    let mut lp = Loop {
        mission: cfg.mission.clone(),
        gains: cfg.gains,
        base: cfg.emulator,
        cfg,
        knobs: FaultKnobs::default(),
        drone: None,
        obs,
        recording: None,
        error: None,
        last: None,
        rt: None,
        flown: std::sync::Arc::new(lp_mission),
        feed: None,
        law: None,
    };
    let first = lp.cfg.connect;
    lp.connect(first, false);
    let mut last_snapshot = Instant::now() - Duration::from_secs(1);
    loop {
        while let Ok(c) = commands.try_recv() {
            if !lp.command(c) {
                return;
            }
        }
        let busy = lp.advance();
        lp.take_video();
        if last_snapshot.elapsed() >= Duration::from_millis(20) {
            last_snapshot = Instant::now();
            match snapshots.try_send(lp.snapshot()) {
                Ok(()) => {}
                Err(TrySendError::Full(s)) => lp.obs.events = s.events,
                Err(TrySendError::Disconnected(_)) => return,
            }
        }
        if !busy {
            std::thread::sleep(Duration::from_micros(500));
        }
    }
}
