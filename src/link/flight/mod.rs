//! A mission flown through the link, sans-IO: the link client, the estimator, the paper's controller and the
//! abstract-to-real input conversion in one state machine that is handed navdata datagrams and the time, and
//! hands back AT datagrams, per-tick records and events. UDP sockets ([`super::udp`]) or the in-process
//! emulator (`sim::inproc`, above the link) drive it.
//!
//! Phases: connect (wake-up, handshake) -> take off (FTRIM, REF) -> the mission -> land (REF) -> done.
//! On a drone, a mission's leading `takeoff` and trailing `land` segments are flown by the drone's own
//! automatic take-off and landing; the mission clock starts when the drone reports flight.
//!
//! One job a file: this one holds the state machine's data, its queues and the link's events;
//! [`operator`] the operator's actions, [`preflight`] the checklist, [`timeline`] the mission clock, the
//! bridges and the queued mission, [`phases`] the phase machine, [`tick`] the control tick, [`truth`] what
//! the drone reports of itself overriding what the station believed (an emergency, a landing by someone
//! else, a reboot in the air).

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::time::Duration;

use super::at::Pcmd;
use super::client::{Failsafe, LinkClient, LinkConfig, LinkEvent, LinkHealth, Transmit};
use super::estimate::{Estimator, Uncontrolled};
use super::events::{FlightError, FlightEvent};
use super::navdata::{ControlState, StateBit};
use crate::control::inputs::{InnerLoopModel, RealInputs};
use crate::control::{Controller, Gains};
use crate::mission::Mission;
use crate::record::{Level, TickRecord};

mod operator;
mod phases;
mod preflight;
mod tick;
mod timeline;
mod truth;

pub use operator::{Action, ManualInput};
pub use preflight::{Check, PreflightCheck, PreflightItem};
pub use tick::{MissionTick, TickOutcome};
pub use timeline::Progress;
use timeline::{ActiveBridge, Queued, drone_window};

/// Settings of a flight through the link.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FlightConfig {
    /// Link thresholds.
    pub link: LinkConfig,
    /// The drone must report flight within this time of the take-off command (default 10 s).
    pub takeoff_timeout: Duration,
    /// The drone must answer (navdata) within this time of the first wake-up (default 5 s).
    pub answer_timeout: Duration,
    /// The drone must report landed within this time of the landing command (default 20 s).
    pub landing_timeout: Duration,
    /// Model of the onboard loops for the input conversion.
    pub inner: InnerLoopModel,
    /// Fly unattended: take off when connected, start the mission when airborne, land at its end and finish
    /// (the command line). Without it the operator takes off, starts, pauses and lands (the window).
    pub auto: bool,
    /// Set the drone's configuration on connect and confirm it (the mission's `[drone]` table, or this one).
    pub configure: bool,
    /// The configuration to set instead of the mission's (a drone profile, `--drone-config`).
    pub drone: Option<crate::params::DroneConfig>,
    /// Unattended: reset a drone found in emergency on the ground before the pre-flight checks
    /// (`fly --reset-emergency`).
    pub reset_emergency: bool,
    /// Take-off is refused under this battery charge, percent (default 30).
    pub battery_takeoff_min_percent: u32,
    /// How long a reset of the emergency state may take (default 5 s).
    pub reset_timeout: Duration,
    /// Unattended: a drone found in the air when the station connects flies the mission from its hover
    /// (`fly --take-over`); without it the drone is landed and the flight fails.
    #[serde(default)]
    pub take_over: bool,
}

impl Default for FlightConfig {
    fn default() -> Self {
        Self {
            link: LinkConfig::default(),
            takeoff_timeout: Duration::from_secs(10),
            answer_timeout: Duration::from_secs(5),
            landing_timeout: Duration::from_secs(20),
            inner: InnerLoopModel::default(),
            auto: true,
            configure: true,
            drone: None,
            reset_emergency: false,
            battery_takeoff_min_percent: 30,
            reset_timeout: Duration::from_secs(5),
            take_over: false,
        }
    }
}

/// Where the flight is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Waking the navdata stream and switching its mode.
    Connecting,
    /// Connected and landed, waiting for the operator.
    Idle,
    /// Airborne in the drone's own hover, waiting for the operator.
    Holding,
    /// The mission clock is stopped and the drone hovers: (mission start, pause start).
    Paused(Duration, Duration),
    /// Take-off commanded at the given time.
    TakingOff(Duration),
    /// The mission, started at the given time.
    Mission(Duration),
    /// Landing commanded at the given time.
    Landing(Duration),
    /// Landed; the flight is over.
    Done,
}

impl Phase {
    /// The phase in words, as the operator reads it: `landed`, `mission paused`, ...
    pub fn name(self) -> &'static str {
        match self {
            Phase::Connecting => "connecting",
            Phase::Idle => "landed",
            Phase::Holding => "hovering",
            Phase::Paused(..) => "mission paused",
            Phase::TakingOff(_) => "taking off",
            Phase::Mission(_) => "mission running",
            Phase::Landing(_) => "landing",
            Phase::Done => "done",
        }
    }
}

/// One control tick of a flight through the link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DroneTick {
    /// What the ideal runs record (the state is the estimate).
    pub record: TickRecord,
    /// The real inputs computed.
    pub inputs: RealInputs,
    /// The PCMD values actually sent (after failsafes).
    pub sent: Pcmd,
    /// Battery, percent.
    pub battery_percent: f64,
    /// Sonar altitude, m.
    pub altitude_m: f64,
    /// Drone state bits.
    pub state_bits: u32,
    /// Link health.
    pub health: LinkHealth,
    /// y, phi, psi.
    pub uncontrolled: Uncontrolled,
    /// True pose (x, z, theta), where the emulator runs in the same process.
    pub truth: Option<(f64, f64, f64)>,
    /// True y and psi (counter-clockwise), where the emulator runs in the same process.
    pub truth_lateral: Option<(f64, f64)>,
    /// The link's time of the tick (since the flight began).
    pub at: Duration,
}

/// What one fresh navdata packet told outside the mission's control ticks (connecting, on the ground, taking
/// off, paused, landing): the record of a flight from its first packet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkSample {
    /// The link's time of the packet (since the flight began).
    pub at: Duration,
    /// The state estimate (x, z, theta) after the packet.
    pub pose: (f64, f64, f64),
    /// Battery, percent (NaN without demo data).
    pub battery_percent: f64,
    /// Sonar altitude, m (NaN without demo data).
    pub altitude_m: f64,
    /// Drone state bits.
    pub state_bits: u32,
    /// The control state's number (`ControlState`; NaN without demo data).
    pub ctrl_state: f64,
    /// Link health.
    pub health: LinkHealth,
    /// y, phi, psi.
    pub uncontrolled: Uncontrolled,
}

/// Receives what a flight through the link produces (the recorder, the window's loop, tests).
pub trait DroneObserver {
    /// One control tick.
    fn tick(&mut self, t: &DroneTick);
    /// An event at the link's time `now` (since the flight began), mission time `t_s`.
    fn event(&mut self, now: Duration, t_s: f64, event: &FlightEvent);
    /// A fresh navdata packet outside the mission's control ticks.
    fn sample(&mut self, _s: &LinkSample) {}
    /// A datagram the station sent at the link's time `now`.
    fn sent(&mut self, _now: Duration, _t: &Transmit) {}
    /// What the video link reported at the link's time `now` (a camera frame, a connection, a loss).
    fn video(&mut self, _now: Duration, _item: &crate::link::video::tcp::VideoLinkItem) {}
    /// The gains in force from the link's time `now` (mission time `t_s`, NaN before the mission) on; `level`
    /// as for [`crate::record::FlightObserver::gains_changed`].
    fn gains_changed(
        &mut self,
        _now: Duration,
        _t_s: f64,
        _gains: &Gains,
        _why: &str,
        _level: Level,
    ) {
    }
}

/// The flight state machine.
#[derive(Debug)]
pub struct DroneFlight {
    cfg: FlightConfig,
    link: LinkClient,
    est: Estimator,
    controller: Controller,
    mission: Mission,
    mission_begin_s: f64,
    mission_end_s: f64,
    phase: Phase,
    started: Option<Duration>,
    next_tick: Duration,
    tick: u64,
    ticks: VecDeque<DroneTick>,
    samples: VecDeque<LinkSample>,
    events: VecDeque<(Duration, FlightEvent)>,
    error: Option<FlightError>,
    last_state: Option<ControlState>,
    mission_t0: Option<Duration>,
    queued: Option<Queued>,
    ticks_without_estimate: u64,
    last_no_estimate_event: Option<Duration>,
    /// When the reset of the drone's emergency began, while it runs.
    resetting_since: Option<Duration>,
    /// Flat trim sent on the ground since connecting.
    trimmed: bool,
    /// The operator flies the drone by hand (the autopilot is paused).
    manual: bool,
    /// The mission clock runs ahead of the mission's timeline by the bridges flown: timeline =
    /// `mission_begin_s + t - offset_s`.
    offset_s: f64,
    /// The bridge flown now, if any.
    bridge: Option<ActiveBridge>,
    /// Where on the mission's timeline the last pause began, s.
    paused_at_s: f64,
    /// The heading of the last reference flown (a 3-D mission's supervisor's), rad: where the smooth moves
    /// out of and back into the mission keep the heading, instead of the timeline's own (0 on a leg flown
    /// along its line of sight).
    flown_psi: Option<f64>,
    /// The tick every flight shares: the gain profile in force and the set-points flown "on arrival".
    mt: MissionTick,
    /// The drone fell back to bootstrap in flight and is being set up again.
    rebooted: bool,
    /// The drone was landing when the station connected: it is left to land first.
    left_to_land: bool,
}

impl DroneFlight {
    /// A flight of `mission` with `gains` to the drone whose navdata comes from `navdata_addr`.
    pub fn new(
        mission: &Mission,
        gains: Gains,
        cfg: FlightConfig,
        navdata_addr: SocketAddr,
    ) -> Self {
        let (lead, end) = drone_window(mission);
        let mut link_cfg = cfg.link;
        if cfg.configure {
            link_cfg.drone = Some(cfg.drone.unwrap_or(mission.drone));
        }
        Self {
            cfg,
            link: LinkClient::new(link_cfg, navdata_addr),
            est: Estimator::default(),
            controller: link_controller(gains, mission, cfg.drone.unwrap_or(mission.drone)),
            mission: mission.clone(),
            mission_begin_s: lead,
            mission_end_s: end,
            phase: Phase::Connecting,
            started: None,
            next_tick: Duration::ZERO,
            tick: 0,
            ticks: VecDeque::new(),
            samples: VecDeque::new(),
            events: VecDeque::new(),
            error: None,
            last_state: None,
            mission_t0: None,
            queued: None,
            ticks_without_estimate: 0,
            last_no_estimate_event: None,
            resetting_since: None,
            trimmed: false,
            manual: false,
            offset_s: 0.0,
            bridge: None,
            paused_at_s: 0.0,
            flown_psi: None,
            mt: MissionTick::default(),
            rebooted: false,
            left_to_land: false,
        }
    }

    /// The gains of the mission's `[profiles]`, in its order: the flight switches at segment boundaries.
    pub fn with_profiles(mut self, profiles: Vec<Gains>) -> Self {
        self.mt = MissionTick::new(profiles);
        self
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The link client.
    pub fn link(&self) -> &LinkClient {
        &self.link
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The controller (gains can be changed between ticks).
    pub fn controller_mut(&mut self) -> &mut Controller {
        &mut self.controller
    }

    /// Whether the drone is on the ground (or the flight over): not yet flying, landed, or done.
    pub fn on_ground(&self) -> bool {
        matches!(self.phase, Phase::Connecting | Phase::Idle | Phase::Done)
    }

    /// Control ticks that found no finite estimate (and hovered instead).
    pub fn ticks_without_estimate(&self) -> u64 {
        self.ticks_without_estimate
    }

    /// The mission.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// The current state estimate at `now`.
    pub fn estimate(&self, now: Duration) -> crate::model::State {
        self.est.state(now)
    }

    /// The 3-D part of the estimate at `now`: y, phi, psi and their rates.
    pub fn lateral_estimate(&self, now: Duration) -> crate::model::Lateral {
        self.est.lateral(now)
    }

    /// Whether the flight is over (landed, or failed).
    pub fn is_done(&self) -> bool {
        self.phase == Phase::Done
    }

    /// The error that ended the flight, if any.
    pub fn error(&self) -> Option<&FlightError> {
        self.error.as_ref()
    }

    fn event(&mut self, now: Duration, event: FlightEvent) {
        self.events.push_back((now, event));
    }

    /// Records the error that ends the flight (the first one is kept) with an event.
    fn set_error(&mut self, now: Duration, error: FlightError) {
        self.event(now, FlightEvent::Failed(error.clone()));
        self.error.get_or_insert(error);
    }

    fn fail(&mut self, now: Duration, error: FlightError) {
        self.set_error(now, error);
        self.land(now);
    }

    /// Whether the driver should open the drone's configuration channel (TCP 5559) now (see
    /// [`LinkClient::wants_config_channel`]).
    pub fn wants_config_channel(&mut self) -> bool {
        self.link.wants_config_channel()
    }

    /// Switches the drone's camera (`video:video_channel`, the SDK's values), in flight or on the ground:
    /// sent with the CONFIG + ACK handshake and read back; the log says which camera the drone then reports.
    pub fn set_camera(
        &mut self,
        now: Duration,
        camera: crate::params::Camera,
    ) -> Result<(), &'static str> {
        let r = self.link.change_settings(
            now,
            vec![(
                crate::link::config::ConfigKey::VideoChannel,
                camera.channel().to_string(),
            )],
        );
        self.drain_link(now);
        r
    }

    /// The drone's configuration port (TCP), as the driver that opens the channel knows it: for messages.
    pub fn set_config_port(&mut self, port: u16) {
        self.cfg.link.config_port = port;
        self.link.set_config_port(port);
    }

    /// This station's MAC address on its interface to the drone (or why there is none), for `[drone] pair =
    /// true`: the driver that owns the sockets finds it.
    pub fn set_station_mac(&mut self, mac: Result<[u8; 6], String>) {
        self.link.set_station_mac(mac);
    }

    /// The configuration channel is open.
    pub fn config_channel_open(&mut self, now: Duration) {
        self.link.config_channel_open(now);
        self.drain_link(now);
    }

    /// The configuration channel could not be opened or read.
    pub fn config_channel_failed(&mut self, now: Duration, port: u16, reason: String) {
        self.link.config_channel_failed(now, port, reason);
        self.drain_link(now);
    }

    /// Bytes of the configuration dump have arrived (see [`LinkClient::config_dump_arriving`]).
    pub fn config_dump_arriving(&mut self, now: Duration, bytes: usize, lines: usize) {
        self.link.config_dump_arriving(now, bytes, lines);
    }

    /// What the station read on the configuration channel.
    pub fn handle_config_dump(&mut self, now: Duration, dump: crate::link::config::DumpRead<'_>) {
        self.link.handle_config_dump(now, dump);
        self.drain_link(now);
    }

    /// The input conversion's model of the onboard loops (with the limits the drone confirmed).
    pub fn inner_loop_model(&self) -> &InnerLoopModel {
        &self.cfg.inner
    }

    /// A datagram arrived on the navdata socket.
    pub fn handle_datagram(&mut self, now: Duration, from: SocketAddr, bytes: &[u8]) {
        self.link.handle_datagram(now, from, bytes);
        self.drain_link(now);
    }

    fn drain_link(&mut self, now: Duration) {
        while let Some(e) = self.link.poll_event() {
            // The estimate follows the link first (a pose, a heading jump), as a replayed log's does.
            self.est.follow(now, &e);
            let event = match e {
                LinkEvent::Navdata(nd) => {
                    // Alarm bits only from packets past initialisation: a bootstrap packet's bits mean
                    // nothing yet.
                    let initialised = !nd.state.get(StateBit::NavdataBootstrap);
                    if nd.demo.is_some() && initialised && nd.state.get(StateBit::Emergency) {
                        self.drone_emergency(now, nd.state);
                    }
                    if !matches!(self.phase, Phase::Mission(_)) {
                        self.sample(now, &nd);
                    }
                    continue;
                }
                LinkEvent::Connected => FlightEvent::NavdataFlowing,
                LinkEvent::Ready { full } => FlightEvent::LinkReady { full },
                LinkEvent::StateChanged { from, to } => {
                    self.last_state = Some(to);
                    self.event(now, FlightEvent::DroneState { from, to });
                    self.state_changed(now, to);
                    continue;
                }
                LinkEvent::AirborneAtConnect => FlightEvent::AlreadyAirborne,
                LinkEvent::Reinitialising { bytes } => {
                    self.event(now, FlightEvent::Reinitialising { bytes });
                    self.reinitialising(now);
                    continue;
                }
                LinkEvent::UndefinedControlState { ctrl_state } => {
                    FlightEvent::UndefinedState { ctrl_state }
                }
                LinkEvent::PairingSkipped => FlightEvent::PairingSkipped,
                LinkEvent::SecondStream(sign) => {
                    self.link.hover();
                    let error = FlightError::SecondStream(sign);
                    self.fail_in_flight(now, error);
                    continue;
                }
                LinkEvent::Failsafe(f) => {
                    self.failsafe(now, f);
                    continue;
                }
                LinkEvent::Recovered => FlightEvent::Recovered,
                LinkEvent::Dropped(r) => FlightEvent::Dropped(r),
                LinkEvent::SequenceRestart { from, to } => {
                    FlightEvent::SequenceRestart { from, to }
                }
                LinkEvent::HeadingJump { from_deg, to_deg } => {
                    // The drone's reference moving, not a turn: the estimate (above) carries on.
                    FlightEvent::HeadingJump { from_deg, to_deg }
                }
                LinkEvent::Configured(c) => {
                    // The input conversion divides by what the drone confirmed.
                    self.cfg.inner.euler_angle_max_rad = c.euler_angle_max;
                    self.cfg.inner.control_vz_max_mps = c.control_vz_max * 1e-3;
                    FlightEvent::DroneConfigured(c)
                }
                LinkEvent::Camera { value, meaning } => FlightEvent::Camera { value, meaning },
                LinkEvent::Changed(kv) => FlightEvent::SettingsChanged(kv),
                LinkEvent::ChangeFailed(e) => FlightEvent::ChangeFailed(e),
                LinkEvent::ConfigFailed(e) => {
                    if self.cfg.auto {
                        // Reported with the failure of the flight (see `connecting`).
                        continue;
                    }
                    FlightEvent::Failed(FlightError::Config(e))
                }
                LinkEvent::EmergencyCleared => {
                    self.resetting_since = None;
                    FlightEvent::EmergencyCleared
                }
            };
            self.event(now, event);
        }
    }

    /// The record of a packet outside the control ticks.
    fn sample(&mut self, now: Duration, nd: &super::navdata::Navdata) {
        let est = self.est.state(now);
        let demo = nd.demo;
        self.samples.push_back(LinkSample {
            at: now,
            pose: (
                est[crate::model::X],
                est[crate::model::Z],
                est[crate::model::THETA],
            ),
            battery_percent: demo.map_or(f64::NAN, |d| d.battery_percent as f64),
            altitude_m: demo.map_or(f64::NAN, |d| d.altitude_mm as f64 * 1e-3),
            state_bits: nd.state.0,
            ctrl_state: demo.map_or(f64::NAN, |d| (d.ctrl_state >> 16) as f64),
            health: self.link.health(now),
            uncontrolled: self.est.uncontrolled(),
        });
    }

    /// The event of a failsafe the link fired; the landing ones end the flight with an error.
    fn failsafe(&mut self, now: Duration, f: Failsafe) {
        let cfg = *self.link.config();
        let percent = self
            .link
            .latest_pose()
            .and_then(|n| n.demo)
            .map(|d| d.battery_percent);
        let threshold = cfg.battery_land_percent;
        let (event, error) = match f {
            Failsafe::StaleHover => (
                FlightEvent::StaleHover {
                    after: cfg.hover_after,
                },
                None,
            ),
            Failsafe::NonFinite => (FlightEvent::NonFiniteCommand, None),
            Failsafe::StaleLand => (
                FlightEvent::StaleLand {
                    after: cfg.land_after,
                },
                Some(FlightError::StaleNavdata {
                    after: cfg.land_after,
                }),
            ),
            Failsafe::BatteryLand => (
                FlightEvent::BatteryLand { percent, threshold },
                Some(FlightError::BatteryLow { percent, threshold }),
            ),
        };
        self.event(now, event);
        if let Some(error) = error
            && matches!(
                self.phase,
                Phase::Mission(_) | Phase::TakingOff(_) | Phase::Paused(..) | Phase::Holding
            )
        {
            self.phase = Phase::Landing(now);
            self.set_error(now, error);
        }
    }

    /// The next datagram to send.
    pub fn poll_transmit(&mut self) -> Option<Transmit> {
        self.link.poll_transmit()
    }

    /// The next control tick record.
    pub fn poll_tick(&mut self) -> Option<DroneTick> {
        self.ticks.pop_front()
    }

    /// The next record of a packet outside the control ticks.
    pub fn poll_sample(&mut self) -> Option<LinkSample> {
        self.samples.pop_front()
    }

    /// The next event, with the time it happened.
    pub fn poll_event(&mut self) -> Option<(Duration, FlightEvent)> {
        self.events.pop_front()
    }
}

/// The controller of a flight through the link: its yaw commands for the drone's `control_yaw` (which the
/// station sets and reads back) with TUM's 10 1/s rate loop and 0.1 s command delay.
pub(crate) fn link_controller(
    gains: Gains,
    mission: &Mission,
    drone: crate::params::DroneConfig,
) -> Controller {
    let mut c = Controller::new(gains, mission.params, mission.control);
    c.set_yaw_model(crate::control::YawModel {
        b_rad_s: drone.control_yaw,
        ..crate::control::YawModel::default()
    });
    c.set_heading_gains(crate::control::heading::gains_for_flight(
        &gains,
        &mission.params,
        drone.control_yaw,
        mission.control.theta_max_rad(),
    ));
    c
}
