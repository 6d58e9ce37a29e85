//! A mission flown through the link, sans-IO: the link client, the estimator, the paper's controller and the
//! abstract-to-real input conversion in one state machine that is handed navdata datagrams and the time, and
//! hands back AT datagrams, per-tick records and events. UDP sockets ([`super::udp`]) or the in-process
//! emulator (`sim::inproc`, above the link) drive it.
//!
//! Phases: connect (wake-up, handshake) -> take off (FTRIM, REF) -> the mission -> land (REF) -> done.
//! On a drone, a mission's leading `takeoff` and trailing `land` segments are flown by the drone's own
//! automatic take-off and landing; the mission clock starts when the drone reports flight.

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::time::Duration;

use super::at::Pcmd;
use super::client::{Failsafe, LinkClient, LinkConfig, LinkEvent, LinkHealth, Setup, Transmit};
use super::estimate::{Estimator, Uncontrolled};
use super::events::{FlightError, FlightEvent};
use super::navdata::{ControlState, StateBit};
use crate::control::inputs::{self, InnerLoopModel, RealInputs};
use crate::control::{Controller, Gains};
use crate::mission::{Bridge, Mission, Piece, Reference, TimedPiece};
use crate::record::TickRecord;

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

/// What an operator can ask of a flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Take off.
    TakeOff,
    /// Start the mission from its beginning.
    Start,
    /// Stop the mission clock and hover.
    Pause,
    /// Resume a paused mission.
    Resume,
    /// End the mission and hover.
    Abort,
    /// Hover in place now.
    Hover,
    /// Land.
    Land,
    /// Motors off.
    Emergency,
    /// Reset the drone's emergency state (on the ground only).
    ResetEmergency,
    /// Hand the drone back from manual control: to the paused mission (a smooth move back to where it
    /// paused) or to hover.
    ResumeAutopilot,
}

/// The operator's manual command, normalized as PCMD's values (the drone's convention: pitch - flies
/// forward, roll + right, gaz + climbs, yaw + turns clockwise seen from above), each in [-1, 1].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ManualInput {
    /// Roll.
    pub roll: f64,
    /// Pitch.
    pub pitch: f64,
    /// Vertical speed.
    pub gaz: f64,
    /// Yaw rate.
    pub yaw: f64,
}

/// How a pre-flight item stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Check {
    /// Fine.
    Pass,
    /// Not yet, or worth a look; take-off is allowed.
    Wait,
    /// Take-off is refused.
    Fail,
}

/// One item of the pre-flight checklist.
#[derive(Debug, Clone, PartialEq)]
pub struct PreflightItem {
    /// What is checked: "navdata", "configuration", "emergency", "battery", "flat trim".
    pub name: &'static str,
    /// How it stands.
    pub check: Check,
    /// Why, and what to do about it.
    pub text: String,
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
    /// The gains in force from the link's time `now` (mission time `t_s`, NaN before the mission) on.
    fn gains_changed(&mut self, _now: Duration, _t_s: f64, _gains: &Gains, _why: &str) {}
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
    /// The mission's set-points flown "on arrival": what their arrivals skipped of the timeline.
    seq: crate::mission::Sequencer,
    /// The gains of the mission's profiles, in its order, and the one in force.
    profiles: Vec<Gains>,
    profile: Option<usize>,
}

/// Why a bridge is flown, and what follows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BridgeKind {
    /// From where the drone is into the mission's first reference: the mission follows.
    Entry,
    /// To a stop at a pause: the drone's hover follows.
    Pause,
    /// From the paused drone back to the reference where the mission paused: the mission follows.
    Resume,
    /// To a stop after the mission's last piece: the mission is complete.
    End,
}

impl BridgeKind {
    fn why(self) -> &'static str {
        match self {
            BridgeKind::Entry => "into the mission",
            BridgeKind::Pause => "to a stop for the pause",
            BridgeKind::Resume => "back to the mission",
            BridgeKind::End => "to a stop at the end",
        }
    }
}

/// A bridge and where it starts on the mission clock.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ActiveBridge {
    kind: BridgeKind,
    start_s: f64,
    bridge: Bridge,
}

impl ActiveBridge {
    fn end_s(&self) -> f64 {
        self.start_s + self.bridge.duration_s
    }
}

/// Where a running mission is, for the operator's mission clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Seconds flown of the mission's own timeline (without the drone's take-off), s.
    pub done_s: f64,
    /// Its length, s.
    pub span_s: f64,
    /// The piece flown: its index, and how many there are.
    pub piece: (usize, usize),
    /// Seconds into that piece, and its duration.
    pub in_piece_s: (f64, f64),
    /// What it is: "lap", "move", "set-point" or "hold".
    pub what: &'static str,
    /// Its number among the pieces of its kind (from 1), and how many there are: "set-point 3 of 6".
    pub of_kind: (usize, usize),
    /// The bridge flown now, if any: why.
    pub bridge: Option<&'static str>,
}

/// A mission the operator confirmed for the end of the current piece of the running one.
#[derive(Debug, Clone)]
struct Queued {
    mission: Mission,
    /// When it takes over, on the mission clock, s.
    at_s: f64,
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
            controller: Controller::new(gains, mission.params, mission.control),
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
            seq: Default::default(),
            profiles: Vec::new(),
            profile: None,
        }
    }

    /// The gains of the mission's `[profiles]`, in its order: the flight switches at segment boundaries.
    pub fn with_profiles(mut self, profiles: Vec<Gains>) -> Self {
        self.profiles = profiles;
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

    /// Whether `action` can act now, or why not.
    pub fn can(&self, action: Action) -> Result<(), &'static str> {
        let p = self.phase;
        if action == Action::TakeOff && matches!(p, Phase::Idle) && self.drone_reports_emergency() {
            return Err(
                "the drone reports emergency (state bit 31) and ignores take-off until its emergency is reset",
            );
        }
        if action == Action::TakeOff
            && matches!(p, Phase::Idle)
            && self.preflight().iter().any(|i| i.check == Check::Fail)
        {
            return Err("a pre-flight check failed (see the pre-flight checklist)");
        }
        if action == Action::ResumeAutopilot {
            return if self.manual {
                Ok(())
            } else {
                Err("not in manual control")
            };
        }
        if self.manual && matches!(action, Action::Resume | Action::Start | Action::Pause) {
            return Err("in manual control: Resume autopilot first");
        }
        if action == Action::ResetEmergency {
            return if !self.on_ground() {
                Err(
                    "the drone is in the air: a reset is only for a drone on the ground (EMERGENCY cuts the motors)",
                )
            } else if self.phase == Phase::Connecting {
                Err("not connected: waiting for navdata and the mode handshake")
            } else if !self.drone_reports_emergency() {
                Err("the drone reports no emergency")
            } else if self.resetting_since.is_some() {
                Err("the reset is being sent")
            } else {
                Ok(())
            };
        }
        let stopping = self
            .bridge
            .is_some_and(|b| matches!(b.kind, BridgeKind::Pause | BridgeKind::End));
        if action == Action::Pause && matches!(p, Phase::Mission(_)) && stopping {
            return Err("the drone is already coming to a stop");
        }
        let ok = match action {
            Action::TakeOff => matches!(p, Phase::Idle),
            Action::Start => matches!(p, Phase::Holding),
            Action::Pause => matches!(p, Phase::Mission(_)),
            Action::Resume => matches!(p, Phase::Paused(..)),
            Action::Abort => matches!(p, Phase::Mission(_) | Phase::Paused(..)),
            Action::Hover => matches!(p, Phase::Mission(_) | Phase::Holding | Phase::TakingOff(_)),
            Action::Land => matches!(
                p,
                Phase::Mission(_) | Phase::Paused(..) | Phase::Holding | Phase::TakingOff(_)
            ),
            Action::Emergency => true,
            Action::ResetEmergency | Action::ResumeAutopilot => false,
        };
        if ok {
            return Ok(());
        }
        Err(match (action, p) {
            (_, Phase::Connecting) => "not connected: waiting for navdata and the mode handshake",
            (_, Phase::Done) => "the flight is over",
            (Action::TakeOff, _) => "only when landed",
            (Action::Start, Phase::Idle) => "take off first",
            (Action::Start, _) => "only while hovering with no mission running",
            (Action::Pause, _) | (Action::Abort, _) => "no mission is running",
            (Action::Resume, _) => "the mission is not paused",
            (Action::Hover, _) | (Action::Land, _) => "not airborne",
            (Action::Emergency, _) | (Action::ResetEmergency, _) | (Action::ResumeAutopilot, _) => {
                ""
            }
        })
    }

    /// Whether the latest navdata has the emergency bit (31) set.
    pub fn drone_reports_emergency(&self) -> bool {
        self.link
            .latest()
            .is_some_and(|n| n.state.get(StateBit::Emergency))
    }

    /// Carries out an operator's action at `now`; an action that cannot act is refused with the reason.
    pub fn act(&mut self, now: Duration, action: Action) -> Result<(), &'static str> {
        self.can(action)?;
        match action {
            Action::TakeOff => {
                self.link.takeoff();
                self.phase = Phase::TakingOff(now);
                self.event(now, FlightEvent::TakeoffCommanded);
            }
            Action::Start => self.start_mission(now),
            Action::Pause if matches!(self.phase, Phase::Mission(_)) => {
                // The reference comes to a stop smoothly from where the mission is; the drone's own hover
                // takes over once it has stopped (see `flying_mission`).
                let t_s = self.mission_time_s(now);
                let from = self.reference_at(t_s);
                if self.bridge.is_none() {
                    self.paused_at_s = self.timeline_s(t_s);
                }
                self.bridge = None;
                self.begin_bridge(now, BridgeKind::Pause, t_s, Bridge::to_rest(from));
            }
            Action::Hover if matches!(self.phase, Phase::Mission(_)) => {
                if let Phase::Mission(t0) = self.phase {
                    // At once, as the operator asked: the drone's own hover brakes.
                    match self.bridge.map(|b| b.kind) {
                        None => self.paused_at_s = self.timeline_s(self.mission_time_s(now)),
                        Some(BridgeKind::End) => self.paused_at_s = self.mission_end_s,
                        Some(_) => {}
                    }
                    self.bridge = None;
                    self.link.hover();
                    self.phase = Phase::Paused(t0, now);
                    self.event(now, FlightEvent::MissionPaused);
                }
            }
            Action::Pause | Action::Hover => {
                self.link.hover();
                self.event(now, FlightEvent::HoverCommanded);
            }
            Action::Resume => {
                if let Phase::Paused(t0, since) = self.phase {
                    let t0 = t0 + now.saturating_sub(since);
                    self.phase = Phase::Mission(t0);
                    self.mission_t0 = Some(t0);
                    self.next_tick = now;
                    self.event(now, FlightEvent::MissionResumed);
                    // Back from where the drone hovers to the reference where the mission paused.
                    let t_s = self.mission_time_s(now);
                    let to = self.mission.reference(self.paused_at_s);
                    let from = self.estimate_as_reference(now);
                    if !Bridge::needless(&from, &to) {
                        let b = Bridge::between(from, to);
                        self.offset_s =
                            self.mission_begin_s + t_s + b.duration_s - self.paused_at_s;
                        self.begin_bridge(now, BridgeKind::Resume, t_s, b);
                    } else {
                        self.offset_s = self.mission_begin_s + t_s - self.paused_at_s;
                    }
                }
            }
            Action::Abort => {
                self.bridge = None;
                self.cancel_queued(now);
                self.link.hover();
                self.phase = Phase::Holding;
                self.event(now, FlightEvent::MissionAborted);
            }
            Action::Land => self.land(now),
            Action::Emergency => self.emergency(now),
            Action::ResetEmergency => self.reset_emergency(now),
            Action::ResumeAutopilot => {
                self.manual = false;
                self.link.hover();
                self.event(now, FlightEvent::ManualMode { on: false });
                if matches!(self.phase, Phase::Paused(..)) {
                    // Back to the mission where it paused, through the resume bridge.
                    return self.act(now, Action::Resume);
                }
            }
        }
        Ok(())
    }

    /// Whether the operator flies the drone by hand.
    pub fn is_manual(&self) -> bool {
        self.manual
    }

    /// The operator's manual command (None: every key released, hover in place). The first one takes the
    /// drone from the autopilot at once: a running mission pauses where it is (no smooth stop: the operator
    /// has the drone) and its control ticks stop. Only in the air.
    pub fn manual(
        &mut self,
        now: Duration,
        input: Option<ManualInput>,
    ) -> Result<(), &'static str> {
        if !matches!(
            self.phase,
            Phase::Mission(_) | Phase::Paused(..) | Phase::Holding
        ) {
            return Err("manual control is for a drone in the air");
        }
        if !self.manual {
            self.manual = true;
            if let Phase::Mission(t0) = self.phase {
                if self.bridge.is_none() {
                    self.paused_at_s = self.timeline_s(self.mission_time_s(now));
                }
                self.bridge = None;
                self.phase = Phase::Paused(t0, now);
                self.event(now, FlightEvent::MissionPaused);
            }
            self.event(now, FlightEvent::ManualMode { on: true });
        }
        let i = input.unwrap_or_default();
        match input {
            Some(i) => self.link.set_command(i.roll, i.pitch, i.gaz, i.yaw),
            None => self.link.hover(),
        }
        self.event(
            now,
            FlightEvent::ManualInput {
                roll: i.roll,
                pitch: i.pitch,
                gaz: i.gaz,
                yaw: i.yaw,
                hover: input.is_none(),
            },
        );
        Ok(())
    }

    /// The PCMD the link sends next (after failsafes).
    pub fn outgoing_pcmd(&self) -> super::at::Pcmd {
        self.link.outgoing_pcmd()
    }

    /// Sends the reset of the drone's emergency state (REF bit 8 until bit 31 clears).
    fn reset_emergency(&mut self, now: Duration) {
        self.link.reset_emergency();
        self.resetting_since = Some(now);
        self.event(now, FlightEvent::ResettingEmergency);
    }

    /// The pre-flight checklist from the latest navdata and the link's setup: a take-off is refused while an
    /// item fails.
    pub fn preflight(&self) -> Vec<PreflightItem> {
        let nd = self.link.latest();
        let item = |name, check, text: String| PreflightItem { name, check, text };
        let mode = if self.cfg.link.full_navdata {
            "full (~200 Hz)"
        } else {
            "demo (15 Hz)"
        };
        let mut items = vec![match (nd, self.link.is_ready()) {
            (None, _) => item(
                "navdata",
                Check::Fail,
                "no navdata yet: is the drone on and this computer on its Wi-Fi?".into(),
            ),
            (Some(_), false) => item(
                "navdata",
                Check::Wait,
                format!("flowing; switching to the {mode} mode"),
            ),
            (Some(_), true) => item(
                "navdata",
                Check::Pass,
                format!("flowing in the {mode} mode"),
            ),
        }];
        items.push(match self.link.setup() {
            Setup::Off => item(
                "configuration",
                Check::Wait,
                "not set by the station (skipped): the input conversion assumes the defaults"
                    .into(),
            ),
            Setup::Done(c) => item(
                "configuration",
                Check::Pass,
                format!(
                    "set and read back: tilt {:.1} deg, climb {} mm/s, ceiling {} mm",
                    c.euler_angle_max.to_degrees(),
                    c.control_vz_max,
                    c.altitude_max
                ),
            ),
            Setup::Failed(e) => item("configuration", Check::Fail, e.to_string()),
            Setup::Sending { key, .. } => {
                item("configuration", Check::Wait, format!("setting {key}"))
            }
            _ => item(
                "configuration",
                Check::Wait,
                "reading back the drone's configuration (TCP 5559)".into(),
            ),
        });
        items.push(match nd {
            Some(n) if n.state.get(StateBit::Emergency) => {
                let causes = super::events::emergency_causes(n.state);
                item(
                    "emergency",
                    Check::Fail,
                    format!(
                        "the drone reports emergency (bit 31){}: reset it on the ground (Reset emergency, fly --reset-emergency)",
                        if causes.is_empty() {
                            String::new()
                        } else {
                            format!(": {}", causes.join(", "))
                        }
                    ),
                )
            }
            Some(_) => item("emergency", Check::Pass, "clear (bit 31)".into()),
            None => item("emergency", Check::Wait, "no navdata yet".into()),
        });
        let min = self.cfg.battery_takeoff_min_percent;
        items.push(match nd.and_then(|n| n.demo) {
            Some(d) if d.battery_percent < min => item(
                "battery",
                Check::Fail,
                format!(
                    "{} % is under the take-off minimum of {min} %: charge or change it",
                    d.battery_percent
                ),
            ),
            Some(d) if d.battery_percent < min + 15 => item(
                "battery",
                Check::Wait,
                format!(
                    "{} %: a short flight only (the station lands at {} %)",
                    d.battery_percent, self.cfg.link.battery_land_percent
                ),
            ),
            Some(d) => item("battery", Check::Pass, format!("{} %", d.battery_percent)),
            None => item("battery", Check::Wait, "no demo navdata yet".into()),
        });
        items.push(if self.trimmed {
            item(
                "flat trim",
                Check::Pass,
                "sent on the ground: keep the drone on level ground until take-off".into(),
            )
        } else {
            item(
                "flat trim",
                Check::Wait,
                "sent once landed and configured (and again at take-off)".into(),
            )
        });
        items
    }

    /// Replaces the mission (when no mission is running).
    pub fn set_mission(&mut self, mission: &Mission) -> Result<(), &'static str> {
        if matches!(self.phase, Phase::Mission(_) | Phase::Paused(..)) {
            return Err("a mission is running: abort it first");
        }
        self.load_mission(mission.clone());
        Ok(())
    }

    /// Makes `mission` the one flown next, keeping the gains in use.
    fn load_mission(&mut self, mission: Mission) {
        let gains = *self.controller.gains();
        (self.mission_begin_s, self.mission_end_s) = drone_window(&mission);
        self.controller = Controller::new(gains, mission.params, mission.control);
        self.mission = mission;
    }

    /// Whether the drone is on the ground (or the flight over): not yet flying, landed, or done.
    pub fn on_ground(&self) -> bool {
        matches!(self.phase, Phase::Connecting | Phase::Idle | Phase::Done)
    }

    /// Queues `mission` to replace the running one at the end of the piece being flown (the current move,
    /// hold or lap), where the drone then hovers until the operator starts the new mission. Returns that time
    /// on the mission clock, s. Only while a mission runs or is paused (otherwise use [`Self::set_mission`]).
    pub fn queue_mission(&mut self, now: Duration, mission: &Mission) -> Result<f64, &'static str> {
        if !matches!(self.phase, Phase::Mission(_) | Phase::Paused(..)) {
            return Err("no mission is running: use the mission directly");
        }
        let t_s = self.mission_time_s(now);
        let end = self.mission.piece_end_after(self.timeline_s(t_s));
        let at_s = (end.min(self.mission_end_s) - self.mission_begin_s + self.offset_s).max(t_s);
        self.queued = Some(Queued {
            mission: mission.clone(),
            at_s,
        });
        self.event(
            now,
            FlightEvent::MissionQueued {
                name: mission.name.clone(),
                at_s,
            },
        );
        Ok(at_s)
    }

    /// Drops the queued mission; whether there was one.
    pub fn cancel_queued(&mut self, now: Duration) -> bool {
        let had = self.queued.take().is_some();
        if had {
            self.event(now, FlightEvent::QueuedCancelled);
        }
        had
    }

    /// The queued mission's name and when it takes over (mission clock, s).
    pub fn queued(&self) -> Option<(&str, f64)> {
        self.queued
            .as_ref()
            .map(|q| (q.mission.name.as_str(), q.at_s))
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

    /// Whether the flight is over (landed, or failed).
    pub fn is_done(&self) -> bool {
        self.phase == Phase::Done
    }

    /// The error that ended the flight, if any.
    pub fn error(&self) -> Option<&FlightError> {
        self.error.as_ref()
    }

    /// Mission time (the recording's timeline) at `now`, s; negative before the mission.
    pub fn mission_time_s(&self, now: Duration) -> f64 {
        self.mission_t0
            .map_or(0.0, |t0| now.saturating_sub(t0).as_secs_f64())
    }

    /// The mission time of an event at `now`, s: NaN before the mission clock starts (such an event has only
    /// the link's time).
    pub fn event_time_s(&self, now: Duration) -> f64 {
        match self.mission_t0 {
            Some(t0) => now.saturating_sub(t0).as_secs_f64(),
            None => f64::NAN,
        }
    }

    /// The duration of the mission's timeline flown on the drone (without its take-off and landing segments,
    /// and without the bridges into and out of it), s.
    pub fn mission_span_s(&self) -> f64 {
        self.mission_end_s - self.mission_begin_s
    }

    /// Where the mission's timeline is at mission time `t_s`, s.
    fn timeline_s(&self, t_s: f64) -> f64 {
        self.seq
            .timeline(self.mission_begin_s + t_s - self.offset_s)
    }

    /// The reference at mission time `t_s`: the bridge's while one is flown, else the mission's.
    fn reference_at(&self, t_s: f64) -> Reference {
        match self.bridge {
            Some(b) => b.bridge.reference(t_s - b.start_s),
            None => self.mission.reference(self.timeline_s(t_s)),
        }
    }

    /// The drone's position and velocity, estimated at `now`, as a reference at rest in acceleration.
    fn estimate_as_reference(&self, now: Duration) -> Reference {
        let s = self.est.state(now);
        Reference {
            x: s[0],
            z: s[1],
            xdot: s[3],
            zdot: s[4],
            xddot: 0.0,
            zddot: 0.0,
        }
    }

    fn begin_bridge(&mut self, now: Duration, kind: BridgeKind, start_s: f64, bridge: Bridge) {
        let distance_m = (bridge.to.x - bridge.from.x).hypot(bridge.to.z - bridge.from.z);
        self.event(
            now,
            FlightEvent::SmoothMove {
                why: kind.why(),
                distance_m,
                duration_s: bridge.duration_s,
            },
        );
        self.bridge = Some(ActiveBridge {
            kind,
            start_s,
            bridge,
        });
    }

    /// Where the running (or paused) mission is at `now`, for the operator's mission clock.
    pub fn progress(&self, now: Duration) -> Option<Progress> {
        if !matches!(self.phase, Phase::Mission(_) | Phase::Paused(..)) {
            return None;
        }
        let tau = match self.phase {
            Phase::Paused(..) => self.paused_at_s,
            _ => self.timeline_s(self.mission_time_s(now)),
        }
        .clamp(self.mission_begin_s, self.mission_end_s);
        let flown: Vec<&TimedPiece> = self
            .mission
            .pieces
            .iter()
            .filter(|p| {
                p.t1_s() > self.mission_begin_s + 1e-9 && p.t0_s < self.mission_end_s - 1e-9
            })
            .collect();
        let idx = flown
            .iter()
            .position(|p| tau < p.t1_s())
            .unwrap_or(flown.len().saturating_sub(1));
        let piece = flown.get(idx)?;
        let kind = |p: &TimedPiece| match p.piece {
            Piece::Ellipse { .. } => "lap",
            Piece::Move { .. } => "move",
            Piece::Hold { .. } if p.is_setpoint => "set-point",
            Piece::Hold { .. } => "hold",
        };
        let what = kind(piece);
        let same: Vec<usize> = (0..flown.len())
            .filter(|i| kind(flown[*i]) == what)
            .collect();
        let of_kind = (
            same.iter().position(|i| *i == idx).unwrap_or(0) + 1,
            same.len(),
        );
        Some(Progress {
            done_s: tau - self.mission_begin_s,
            span_s: self.mission_span_s(),
            piece: (idx + 1, flown.len()),
            in_piece_s: ((tau - piece.t0_s).max(0.0), piece.duration_s),
            what,
            of_kind,
            bridge: self.bridge.map(|b| b.kind.why()),
        })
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

    /// Commands a landing now (operator, Ctrl-C, end of mission or failure).
    pub fn land(&mut self, now: Duration) {
        self.cancel_queued(now);
        self.bridge = None;
        self.manual = false;
        self.link.land();
        if !matches!(self.phase, Phase::Landing(_) | Phase::Done) {
            let airborne = matches!(
                self.phase,
                Phase::TakingOff(_) | Phase::Mission(_) | Phase::Paused(..) | Phase::Holding
            );
            self.event(now, FlightEvent::LandingCommanded);
            if airborne {
                self.phase = Phase::Landing(now);
            } else if self.cfg.auto {
                // Unattended and not in the air: the flight is over. A drone that reports flight (one that
                // was flying when we connected) still hears the landing command.
                if matches!(self.link.control_state(), Some(ControlState::Landed)) {
                    self.finish();
                } else {
                    self.phase = Phase::Done;
                }
            }
        }
    }

    /// Emergency: motors off now.
    pub fn emergency(&mut self, now: Duration) {
        self.link.emergency();
        self.bridge = None;
        self.manual = false;
        self.event(now, FlightEvent::EmergencyCommanded);
        self.queued = None;
        self.phase = Phase::Landing(now);
    }

    /// Whether the driver should open the drone's configuration channel (TCP 5559) now (see
    /// [`LinkClient::wants_config_channel`]).
    pub fn wants_config_channel(&mut self) -> bool {
        self.link.wants_config_channel()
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

    /// What the drone wrote on the configuration channel.
    pub fn handle_config_dump(&mut self, now: Duration, text: &str) {
        self.link.handle_config_dump(now, text);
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
            let event = match e {
                LinkEvent::Navdata(nd) => {
                    if let Some(d) = nd.demo {
                        self.est.update_timed(now, &d, nd.time.map(|t| t.secs()));
                    }
                    if nd.state.get(StateBit::Emergency) {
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
                    FlightEvent::DroneState { from, to }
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
                LinkEvent::Configured(c) => {
                    // The input conversion divides by what the drone confirmed.
                    self.cfg.inner.euler_angle_max_rad = c.euler_angle_max;
                    self.cfg.inner.control_vz_max_mps = c.control_vz_max * 1e-3;
                    FlightEvent::DroneConfigured(c)
                }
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

    /// The drone reports its emergency state (bit 31): in flight (and not at our own emergency command) the
    /// mission ends at once with an error, whatever the control state says; no take-off REF follows.
    fn drone_emergency(&mut self, now: Duration, state: super::navdata::DroneState) {
        if !matches!(
            self.phase,
            Phase::TakingOff(_) | Phase::Mission(_) | Phase::Paused(..) | Phase::Holding
        ) {
            return;
        }
        self.queued = None;
        self.link.land();
        self.set_error(now, FlightError::DroneEmergency { state });
        if self.cfg.auto {
            self.finish();
        } else {
            self.phase = Phase::Idle;
        }
    }

    /// The event of a failsafe the link fired; the landing ones end the flight with an error.
    fn failsafe(&mut self, now: Duration, f: Failsafe) {
        let cfg = *self.link.config();
        let percent = self
            .link
            .latest()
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

    /// When [`Self::handle_timeout`] should next be called: the earliest of the link's timers and the
    /// flight's own (the next control tick, the answer, take-off and landing time-outs), or `None` when
    /// nothing is armed (a flight that is over).
    pub fn poll_timeout(&self) -> Option<Duration> {
        let started = self.started.unwrap_or(Duration::ZERO);
        let own = match self.phase {
            Phase::Connecting => Some(started + self.cfg.answer_timeout),
            Phase::TakingOff(since) => Some(since + self.cfg.takeoff_timeout),
            Phase::Mission(_) => Some(self.next_tick),
            Phase::Landing(since) => Some(since + self.cfg.landing_timeout),
            Phase::Idle | Phase::Holding | Phase::Paused(..) | Phase::Done => None,
        };
        [self.link.poll_timeout(), own].into_iter().flatten().min()
    }

    /// Drives the flight at `now`.
    pub fn handle_timeout(&mut self, now: Duration) {
        let started = *self.started.get_or_insert(now);
        match self.phase {
            Phase::Connecting => self.connecting(now, started),
            Phase::TakingOff(since) => self.taking_off(now, since),
            Phase::Mission(t0) => self.flying_mission(now, t0),
            Phase::Landing(since) => self.landing(now, since),
            Phase::Idle | Phase::Holding | Phase::Paused(..) => {
                if self.link.failsafe_landing() && !matches!(self.phase, Phase::Idle) {
                    self.phase = Phase::Landing(now);
                }
            }
            Phase::Done => {}
        }
        self.link.handle_timeout(now);
        self.drain_link(now);
    }

    /// Unattended: a failed pre-flight item ends the flight before any take-off REF.
    fn refuse_takeoff(&mut self, now: Duration, failed: &PreflightItem) {
        let reason = format!("{}: {}", failed.name, failed.text);
        self.fail(now, FlightError::Preflight { reason });
        self.finish();
    }

    /// Waiting for navdata and the mode handshake; then take off (unattended), hover or wait.
    fn connecting(&mut self, now: Duration, started: Duration) {
        let settled = matches!(
            self.link.setup(),
            Setup::Off | Setup::Done(_) | Setup::Failed(_)
        );
        // Unattended, a drone on the ground that cannot fly is refused at once, from its first navdata,
        // without waiting for the configuration: an emergency (unless it is to be reset) or a flat battery.
        let landed = matches!(self.link.control_state(), Some(ControlState::Landed));
        if self.cfg.auto
            && landed
            && self.link.is_ready()
            && let Some(failed) = self.preflight().into_iter().find(|i| {
                i.check == Check::Fail
                    && (i.name == "battery" || (i.name == "emergency" && !self.cfg.reset_emergency))
            })
        {
            return self.refuse_takeoff(now, &failed);
        }
        if self.link.is_ready() && self.est.has_data() && settled {
            if let Setup::Failed(e) = self.link.setup().clone()
                && self.cfg.auto
            {
                self.fail(now, FlightError::Config(e));
                self.finish();
                return;
            }
            if self.cfg.auto && self.cfg.reset_emergency && landed {
                match self.resetting_since {
                    None if self.drone_reports_emergency() => {
                        self.reset_emergency(now);
                        return;
                    }
                    Some(since) if self.drone_reports_emergency() => {
                        if now.saturating_sub(since) > self.cfg.reset_timeout {
                            let state = self.link.latest().map(|n| n.state).unwrap_or_default();
                            self.fail(
                                now,
                                FlightError::ResetFailed {
                                    within: self.cfg.reset_timeout,
                                    state,
                                },
                            );
                            self.finish();
                        }
                        return;
                    }
                    _ => {}
                }
            }
            if landed && !self.trimmed {
                self.link.flat_trim();
                self.trimmed = true;
                self.event(now, FlightEvent::FlatTrim);
            }
            let airborne = matches!(
                self.link.control_state(),
                Some(ControlState::Flying | ControlState::Hovering)
            );
            if self.cfg.auto
                && !airborne
                && let Some(failed) = self
                    .preflight()
                    .into_iter()
                    .find(|i| i.check == Check::Fail)
            {
                return self.refuse_takeoff(now, &failed);
            }
            match (airborne, self.cfg.auto) {
                (true, true) => self.start_mission(now),
                (true, false) => self.phase = Phase::Holding,
                (false, false) => self.phase = Phase::Idle,
                (false, true) => {
                    self.link.takeoff();
                    self.phase = Phase::TakingOff(now);
                    self.event(now, FlightEvent::TakeoffCommanded);
                }
            }
        } else if now.saturating_sub(started) > self.cfg.answer_timeout {
            let navdata_seen = self.link.latest().is_some();
            self.fail(
                now,
                FlightError::NoAnswer {
                    within: self.cfg.answer_timeout,
                    navdata_seen,
                },
            );
            self.finish();
        }
    }

    /// Take-off commanded at `since`: on to the mission (unattended) or the hover once the drone flies.
    fn taking_off(&mut self, now: Duration, since: Duration) {
        let state = self.link.control_state();
        if matches!(state, Some(ControlState::Flying | ControlState::Hovering)) {
            if self.cfg.auto {
                self.start_mission(now);
            } else {
                self.phase = Phase::Holding;
                self.event(now, FlightEvent::Airborne);
            }
        } else if now.saturating_sub(since) > self.cfg.takeoff_timeout {
            self.fail(
                now,
                FlightError::NoFlight {
                    within: self.cfg.takeoff_timeout,
                    last: state,
                },
            );
        }
    }

    /// The mission started at `t0`: every control tick due by `now`, the queued switch, the mission's end.
    fn flying_mission(&mut self, now: Duration, t0: Duration) {
        if self.link.failsafe_landing() {
            self.phase = Phase::Landing(now);
            return;
        }
        let period = Duration::from_nanos(self.mission.control.control_period_ns() as u64);
        while now >= self.next_tick {
            let tick_s = self.next_tick.saturating_sub(t0).as_secs_f64();
            if self.queued.as_ref().is_some_and(|q| tick_s >= q.at_s) {
                self.take_queued(now);
                return;
            }
            if let Some(b) = self.bridge
                && tick_s > b.end_s() + 1e-9
            {
                self.bridge = None;
                match b.kind {
                    BridgeKind::Entry | BridgeKind::Resume => {}
                    BridgeKind::Pause => {
                        // Stopped: the drone's own hover holds it there.
                        self.link.hover();
                        self.phase = Phase::Paused(t0, self.next_tick);
                        self.event(now, FlightEvent::MissionPaused);
                        return;
                    }
                    BridgeKind::End => {
                        self.complete(now);
                        return;
                    }
                }
            }
            if self.bridge.is_none() && self.timeline_s(tick_s) > self.mission_end_s + 1e-9 {
                // Past the last piece: to a stop first if the mission ends in motion.
                let end_s = self.mission_end_s - self.mission_begin_s + self.offset_s;
                let from = self.mission.reference_ending_at(self.mission_end_s);
                let rest = Reference::hold(from.x, from.z);
                if Bridge::needless(&from, &rest) {
                    self.complete(now);
                    return;
                }
                self.begin_bridge(now, BridgeKind::End, end_s, Bridge::to_rest(from));
            }
            self.control_tick(self.next_tick, t0);
            self.next_tick += period;
        }
    }

    /// The mission's last piece (and the stop after it) is flown: land (unattended) or hover.
    fn complete(&mut self, now: Duration) {
        self.event(now, FlightEvent::MissionComplete);
        if self.cfg.auto {
            self.land(now);
        } else {
            self.link.hover();
            self.phase = Phase::Holding;
        }
    }

    /// Landing commanded at `since`: landed (or in emergency), or the landing time-out.
    fn landing(&mut self, now: Duration, since: Duration) {
        let state = self.link.control_state();
        let emergency = self
            .link
            .latest()
            .is_some_and(|n| n.state.get(StateBit::Emergency));
        if matches!(state, Some(ControlState::Landed)) || emergency {
            self.event(now, FlightEvent::Landed);
            if self.cfg.auto {
                self.finish();
            } else {
                self.phase = Phase::Idle;
            }
        } else if now.saturating_sub(since) > self.cfg.landing_timeout {
            self.set_error(
                now,
                FlightError::NoLanding {
                    within: self.cfg.landing_timeout,
                    last: state,
                },
            );
            // The drone may still be in the air: the link keeps repeating the landing command.
            self.phase = Phase::Done;
        }
    }

    /// The flight is over with the drone down (or never reached): the link stops sending.
    fn finish(&mut self) {
        self.phase = Phase::Done;
        self.link.close();
    }

    /// The queued mission takes over at the end of a piece: hover there, with the new mission loaded.
    fn take_queued(&mut self, now: Duration) {
        let Some(q) = self.queued.take() else { return };
        self.link.hover();
        self.phase = Phase::Holding;
        self.event(
            now,
            FlightEvent::QueuedTookOver {
                name: q.mission.name.clone(),
                at_s: q.at_s,
            },
        );
        self.load_mission(q.mission);
    }

    fn start_mission(&mut self, now: Duration) {
        self.est.zero_horizontal();
        self.controller.reset();
        self.phase = Phase::Mission(now);
        self.mission_t0 = Some(now);
        self.next_tick = now;
        self.bridge = None;
        self.offset_s = 0.0;
        self.seq = Default::default();
        self.profile = None;
        self.paused_at_s = self.mission_begin_s;
        self.event(now, FlightEvent::MissionStarted);
        // From where the drone is (its horizontal origin, its altitude) into the mission's first reference.
        let from = self.estimate_as_reference(now);
        let to = self.mission.reference(self.mission_begin_s);
        if !Bridge::needless(&from, &to) {
            let b = Bridge::between(from, to);
            self.offset_s = b.duration_s;
            self.begin_bridge(now, BridgeKind::Entry, 0.0, b);
        }
    }

    fn control_tick(&mut self, now: Duration, t0: Duration) {
        let t_ns = now.saturating_sub(t0).as_nanos() as i64;
        let t_s = t_ns as f64 * 1e-9;
        let reference = self.reference_at(t_s);
        let estimate = self.est.state(now);
        if !estimate.iter().all(|v| v.is_finite()) {
            // Never reached through the plausibility checks; if it is, the tick hovers and says so.
            self.ticks_without_estimate += 1;
            self.link.hover();
            if self.ticks_without_estimate == 1
                || self
                    .last_no_estimate_event
                    .is_none_or(|t| now.saturating_sub(t) >= Duration::from_secs(1))
            {
                self.last_no_estimate_event = Some(now);
                let ticks = self.ticks_without_estimate;
                self.event(now, FlightEvent::NoEstimate { ticks });
            }
            return;
        }
        let switched = if self.bridge.is_none() {
            let tau = self.timeline_s(t_s);
            switch_profile(
                &self.mission,
                &self.profiles,
                &mut self.profile,
                tau,
                &mut self.controller,
            )
        } else {
            None
        };
        let record =
            TickRecord::compute(&mut self.controller, self.tick, t_ns, estimate, reference);
        if let Some(sw) = switched {
            let e = profile_event(&self.mission, sw, self.profiles[sw.0], &record);
            self.event(now, e);
        }
        let (state, control) = (record.state, record.control);
        // A set-point flown "on arrival" is done when the drone has held it (or timed out).
        if self.bridge.is_none() {
            let tau = self.timeline_s(t_s);
            let (x, z) = (state[crate::model::X], state[crate::model::Z]);
            if let Some(a) = self.seq.update(&self.mission, tau, x, z) {
                if let crate::mission::Advance::TimedOut { abort: true, .. } = a {
                    // The mission ends here: on to its end (a stop, then "mission complete").
                    self.seq.skip_s += (self.mission_end_s - tau).max(0.0) + 1e-6;
                }
                self.event(now, FlightEvent::of_advance(a));
            }
        }
        let p = self.mission.params;
        let inp = inputs::real_inputs(
            &p,
            &self.cfg.inner,
            &state,
            control.u_n,
            control.tau_theta_nm,
        );
        if self.link.failsafe_active() {
            // The link is sending the hover command; keep the loop's output out of it.
        } else if inp.finite {
            self.link
                .set_command(inp.roll, inp.pitch, inp.vz, inp.yaw_rate);
        } else {
            self.link.set_command(f64::NAN, 0.0, 0.0, 0.0);
        }
        let nd = self.link.latest();
        let demo = nd.and_then(|n| n.demo);
        self.tick += 1;
        self.ticks.push_back(DroneTick {
            record,
            inputs: inp,
            sent: self.link.outgoing_pcmd(),
            battery_percent: demo.map_or(f64::NAN, |d| d.battery_percent as f64),
            altitude_m: demo.map_or(f64::NAN, |d| d.altitude_mm as f64 * 1e-3),
            state_bits: nd.map_or(0, |n| n.state.0),
            health: self.link.health(now),
            uncontrolled: self.est.uncontrolled(),
            truth: None,
            at: now,
        });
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

/// The part of `mission` flown under the controller on a drone, (begin, end) in mission seconds: without the
/// leading take-off and trailing landing segments, which the drone flies itself.
fn drone_window(mission: &Mission) -> (f64, f64) {
    let lead: f64 = mission
        .pieces
        .iter()
        .take_while(|p| is_vertical_move(p, true))
        .map(|p| p.duration_s)
        .sum();
    let tail: f64 = mission
        .pieces
        .iter()
        .rev()
        .take_while(|p| is_vertical_move(p, false))
        .map(|p| p.duration_s)
        .sum();
    (lead, (mission.duration_s() - tail).max(lead))
}

fn is_vertical_move(p: &TimedPiece, up: bool) -> bool {
    match p.piece {
        Piece::Move { from, to } => {
            from.0 == to.0 && if up { to.1 > from.1 } else { to.1 < from.1 }
        }
        Piece::Hold { z, .. } => !up && z == 0.0,
        _ => false,
    }
}

/// Switches `controller` to the gain profile in force at timeline `tau_s` if it changed: the new profile
/// and the segment (from 1) that switched to it.
pub fn switch_profile(
    m: &Mission,
    profiles: &[Gains],
    current: &mut Option<usize>,
    tau_s: f64,
    controller: &mut Controller,
) -> Option<(usize, usize)> {
    let k = m.profile_at(tau_s).filter(|k| *k < profiles.len())?;
    if *current == Some(k) {
        return None;
    }
    *current = Some(k);
    controller.set_gains(profiles[k]);
    let idx = m.pieces.partition_point(|p| p.t1_s() <= tau_s);
    let segment = m
        .pieces
        .get(idx)
        .or(m.pieces.last())
        .map_or(0, |p| p.segment + 1);
    Some((k, segment))
}

/// The event of a switch to profile `k` by `segment`, with V of the new gain set at the tick `r` it took
/// effect.
pub fn profile_event(
    m: &Mission,
    (k, segment): (usize, usize),
    gains: Gains,
    r: &TickRecord,
) -> FlightEvent {
    FlightEvent::ProfileSwitched {
        name: m.profiles[k].0.clone(),
        segment,
        gains,
        v: [r.lyapunov.v_z, r.lyapunov.v_theta, r.lyapunov.v_x],
    }
}
