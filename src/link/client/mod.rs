//! The link client as a sans-IO state machine (in the manner of quinn-proto): it is handed datagrams and the
//! current time, and hands back datagrams to send and events. Sockets live elsewhere ([`super::udp`]);
//! the in-process emulator drives the same machine in simulated time.
//!
//! What it does: wakes the navdata stream and repeats the wake-up until data flows; switches the drone to
//! demo mode (or full mode on request) with the CONFIG + ACK handshake; sends FTRIM when landed before a
//! take-off; REF for take-off, landing and emergency; PCMD every `pcmd_period` carrying the latest command;
//! COMWDG when the drone raises its com-watchdog bit; ignores datagrams from anywhere but the drone's navdata
//! address; drops navdata whose sequence is not newer; and runs the failsafes.

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::time::Duration;

use super::at::{AtCommand, AtEncoder, Pcmd};
use super::config::{ConfigError, ConfigKey};
use super::navdata::{ControlState, Navdata};
use super::trust::{self, DropReport, DropReports, SequenceWindow};
use super::voice::{SecondVoice, VoiceWatch};
use crate::params::DroneConfig;

mod receive;
mod setup;

pub use setup::Setup;

/// The wake-up the SDK sends to the navdata port: the int32 1.
pub const WAKE_UP: [u8; 4] = [1, 0, 0, 0];

/// Thresholds and periods of the link.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinkConfig {
    /// PCMD period (default 30 ms).
    pub pcmd_period: Duration,
    /// Least time between two REF + PCMD datagrams, however fast navdata arrives (default 5 ms: at most
    /// 200 a second, the rate of the full navdata stream).
    pub pcmd_min_spacing: Duration,
    /// Wake-up and handshake retry period.
    pub retry_period: Duration,
    /// No fresh navdata for this long: hover command and an event (default 300 ms).
    pub hover_after: Duration,
    /// No fresh navdata for this long: land (default 2 s).
    pub land_after: Duration,
    /// Battery at or under this percentage: land (default 15).
    pub battery_land_percent: u32,
    /// Ask for the full ~200 Hz navdata stream instead of the 15 Hz demo stream.
    pub full_navdata: bool,
    /// Also send REF + PCMD right after each fresh navdata packet (the command computed at the last control
    /// tick), so that the drone hears an answer to what it reported without waiting for the period.
    pub pcmd_on_navdata: bool,
    /// The configuration to set on the drone once navdata flows in the right mode, each key with the
    /// CONFIG + ACK handshake, then read back (`AT*CTRL=4`, TCP 5559) and compared; `None`: set nothing.
    pub drone: Option<DroneConfig>,
    /// How long one CONFIG may wait for its acknowledgement, and the dump for its first bytes (default 3 s).
    pub setup_timeout: Duration,
    /// The drone's configuration port (TCP; 5559 on an AR.Drone), for messages: the driver that opens the
    /// channel sets it.
    #[serde(default = "default_config_port")]
    pub config_port: u16,
}

fn default_config_port() -> u16 {
    5559
}

impl Default for LinkConfig {
    fn default() -> Self {
        Self {
            pcmd_period: Duration::from_millis(30),
            pcmd_min_spacing: Duration::from_millis(5),
            retry_period: Duration::from_millis(100),
            hover_after: Duration::from_millis(300),
            land_after: Duration::from_secs(2),
            battery_land_percent: 15,
            full_navdata: false,
            pcmd_on_navdata: true,
            drone: None,
            setup_timeout: Duration::from_secs(3),
            config_port: default_config_port(),
        }
    }
}

/// Where a datagram goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dest {
    /// The drone's AT port (5556).
    At,
    /// The drone's navdata port (5554).
    Navdata,
}

/// A datagram to send, with what it says.
#[derive(Debug, Clone, PartialEq)]
pub struct Transmit {
    /// Destination port.
    pub dest: Dest,
    /// Bytes.
    pub payload: Vec<u8>,
    /// The AT commands the payload carries, in order and as sent (none for the navdata wake-up), so that
    /// an observer need not decode what the link has just encoded.
    pub commands: Vec<AtCommand>,
}

/// A failsafe that fired.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Failsafe {
    /// Navdata went stale: the hover command is sent.
    StaleHover,
    /// Navdata stale for too long: landing.
    StaleLand,
    /// Battery low: landing.
    BatteryLand,
    /// A non-finite command was replaced by the hover command.
    NonFinite,
}

/// Something the owner of the link should know.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkEvent {
    /// The first navdata arrived.
    Connected,
    /// The drone streams in the requested mode.
    Ready {
        /// Full (~200 Hz) rather than demo mode.
        full: bool,
    },
    /// A fresh navdata packet.
    Navdata(Box<Navdata>),
    /// The major control state changed.
    StateChanged {
        /// Before (None at the first packet).
        from: Option<ControlState>,
        /// After.
        to: ControlState,
    },
    /// A failsafe fired.
    Failsafe(Failsafe),
    /// Fresh navdata again after a stale-hover failsafe.
    Recovered,
    /// Datagrams were dropped (from strangers, malformed, stale, with an unconfirmed sequence jump, or with
    /// implausible values): at most one report per kind a second.
    Dropped(DropReport),
    /// The drone's heading jumped, confirmed by consecutive packets (its heading reference moved).
    HeadingJump {
        /// The last accepted heading before, degrees (the drone's, clockwise).
        from_deg: f64,
        /// The new one, degrees.
        to_deg: f64,
    },
    /// The drone's sequence numbers restarted (or jumped), confirmed by consecutive packets.
    SequenceRestart {
        /// The last accepted before.
        from: u32,
        /// The new origin.
        to: u32,
    },
    /// The drone took every setting of [`LinkConfig::drone`], as its configuration dump confirms.
    Configured(DroneConfig),
    /// The drone's configuration is not the one asked for, or could not be read.
    ConfigFailed(ConfigError),
    /// The drone's configuration dump says which camera streams: `video:video_channel`'s value and what it
    /// means (None for a value no client sends).
    Camera {
        /// The value as the drone wrote it.
        value: String,
        /// The camera and the words for it.
        meaning: Option<(crate::params::Camera, &'static str)>,
    },
    /// A change of the connected drone's settings ([`LinkClient::change_settings`]) was read back.
    Changed(Vec<(ConfigKey, String)>),
    /// A change of the connected drone's settings failed (the drone's configuration is as it was).
    ChangeFailed(ConfigError),
    /// The drone's emergency state was reset (state bit 31 cleared after REF bit 8).
    EmergencyCleared,
    /// The drone was already in the air when its first packet arrived: the link keeps it flying (REF bit 9
    /// set from the first command) and hovering.
    AirborneAtConnect,
    /// The drone fell back to bootstrap navdata after the link was ready (state bit 11, or 24-byte packets:
    /// it rebooted): hovering, the mode handshake and the configuration again.
    Reinitialising {
        /// The packet's size, bytes.
        bytes: usize,
    },
    /// A control state the protocol does not define (reported once per link).
    UndefinedControlState {
        /// The `ctrl_state` word (major state in the high 16 bits).
        ctrl_state: u32,
    },
    /// `[drone] pair` was not applied: the drone is in the air, and pairing is set on the ground only.
    PairingSkipped,
    /// Two navdata streams answer on the drone's port (see [`SecondVoice`] for the signs): the navdata
    /// cannot be attributed to one drone.
    SecondStream(SecondVoice),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Waking,
    AwaitAck,
    AwaitAckClear,
    Ready,
}

/// What the pilot (the flight loop or the operator) asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Wish {
    Landed,
    Flying,
}

/// Link health at a glance.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkHealth {
    /// Fresh navdata packets per second over the last second.
    pub rate_hz: f64,
    /// Fraction lost (from sequence gaps) over the last second.
    pub loss: f64,
    /// Age of the last fresh packet, ms (infinite before the first).
    pub age_ms: f64,
    /// Datagrams dropped since the link started (strangers', malformed, stale, unconfirmed, implausible).
    pub dropped: u64,
    /// Of those, packets with implausible values.
    pub implausible: u64,
    /// Packets without a pose (no demo option) since the link was ready: read for their state bits, not
    /// counted as fresh.
    pub without_pose: u64,
}

/// A bootstrap packet's size: header, state, sequence, vision flag and the checksum option, nothing else.
pub const BOOTSTRAP_BYTES: usize = 24;

/// The sans-IO link client.
#[derive(Debug)]
pub struct LinkClient {
    cfg: LinkConfig,
    navdata_addr: SocketAddr,
    encoder: AtEncoder,
    phase: Phase,
    last_retry: Option<Duration>,
    last_pcmd: Option<Duration>,
    /// The last packet with a pose (a demo option): what "fresh" means for the failsafes and the health.
    last_fresh: Option<Duration>,
    /// The last packet of any kind.
    last_packet: Option<Duration>,
    /// The latest packet with a pose.
    latest_pose: Option<Navdata>,
    /// The last control state the drone reported that the protocol defines.
    control: Option<ControlState>,
    /// An undefined control state was reported (once per link).
    undefined_reported: bool,
    /// The signs of a second sender on the navdata port.
    voice: VoiceWatch,
    seq: SequenceWindow,
    yaw: trust::YawContinuity,
    drops: DropReports,
    arrivals: VecDeque<(Duration, u32)>,
    latest: Option<Navdata>,
    command: Pcmd,
    wish: Wish,
    emergency_pending: bool,
    ftrim_pending: bool,
    stale_hover: bool,
    stale_land: bool,
    battery_land: bool,
    non_finite: bool,
    pcmd_now: bool,
    queued: Vec<AtCommand>,
    transmits: VecDeque<Transmit>,
    events: VecDeque<LinkEvent>,
    now_seen: Duration,
    closed: bool,
    setup: Setup,
    setup_queue: VecDeque<(ConfigKey, String)>,
    /// Every setting of this round, for the read-back.
    sent_settings: Vec<(ConfigKey, String)>,
    /// This station's MAC address on its interface to the drone, for `[drone] pair = true`, or why there is
    /// none: the driver that owns the sockets finds it.
    station_mac: Option<Result<[u8; 6], String>>,
    last_setup_send: Option<Duration>,
    reset_pending: bool,
    /// Each CONFIG goes with `AT*CONFIG_IDS` (this station's multiconfiguration session is in use).
    multiconfig: bool,
    /// The settings in flight change the configuration of a connected drone (a camera switch), not the whole
    /// `[drone]` table: at the read-back the setup returns to this.
    change_from: Option<Box<Setup>>,
}

/// The link's timers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timer {
    /// Commands are queued (a handshake step, COMWDG, the answer to a fresh packet): send at once.
    Send,
    /// The periodic REF + PCMD (armed once navdata has arrived).
    Pcmd,
    /// The wake-up and handshake retry (while navdata is stale or the handshake is pending).
    Retry,
    /// The stale-navdata hover failsafe (armed while flying).
    StaleHover,
    /// The stale-navdata landing failsafe (armed while flying).
    StaleLand,
    /// A report of dropped datagrams that has come due.
    Report,
    /// The drone's configuration: the next CONFIG, CTRL 5 or CTRL 4 repeat, or its time-out.
    Setup,
}

/// One deadline per [`Timer`]; `None` where it is not armed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Timers([Option<Duration>; 7]);

impl Timers {
    /// The deadline of `t`.
    pub fn get(&self, t: Timer) -> Option<Duration> {
        self.0[t as usize]
    }

    /// Arms (`Some`) or disarms (`None`) `t`.
    pub fn set(&mut self, t: Timer, at: Option<Duration>) {
        self.0[t as usize] = at;
    }

    /// The earliest armed deadline.
    pub fn next(&self) -> Option<Duration> {
        self.0.iter().flatten().min().copied()
    }
}

impl LinkClient {
    /// A client for the drone whose navdata comes from `navdata_addr` (its IP and navdata port).
    pub fn new(cfg: LinkConfig, navdata_addr: SocketAddr) -> Self {
        Self {
            cfg,
            navdata_addr,
            encoder: AtEncoder::default(),
            phase: Phase::Waking,
            last_retry: None,
            last_pcmd: None,
            last_fresh: None,
            last_packet: None,
            latest_pose: None,
            control: None,
            undefined_reported: false,
            voice: VoiceWatch::default(),
            seq: SequenceWindow::default(),
            yaw: trust::YawContinuity::default(),
            drops: DropReports::default(),
            arrivals: VecDeque::new(),
            latest: None,
            command: Pcmd::HOVER,
            wish: Wish::Landed,
            emergency_pending: false,
            ftrim_pending: false,
            stale_hover: false,
            stale_land: false,
            battery_land: false,
            non_finite: false,
            pcmd_now: false,
            queued: Vec::new(),
            multiconfig: false,
            change_from: None,
            transmits: VecDeque::new(),
            events: VecDeque::new(),
            now_seen: Duration::ZERO,
            closed: false,
            setup: if cfg.drone.is_some() {
                Setup::Waiting
            } else {
                Setup::Off
            },
            setup_queue: VecDeque::new(),
            sent_settings: Vec::new(),
            station_mac: None,
            last_setup_send: None,
            reset_pending: false,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &LinkConfig {
        &self.cfg
    }

    /// Sends FTRIM (flat trim) with the next commands, if the drone reports landed.
    pub fn flat_trim(&mut self) {
        if matches!(self.control_state(), Some(ControlState::Landed)) {
            self.queued.push(AtCommand::Ftrim);
        }
    }

    /// Resets the drone's emergency state: REF with bit 8 set until the drone reports bit 31 clear (the
    /// drone toggles emergency on the bit's rising edge). Only for a drone on the ground in emergency; the
    /// caller checks.
    pub fn reset_emergency(&mut self) {
        self.reset_pending = true;
        self.emergency_pending = false;
        self.wish = Wish::Landed;
        self.command = Pcmd::HOVER;
    }

    /// Whether a reset of the emergency state is being sent.
    pub fn resetting_emergency(&self) -> bool {
        self.reset_pending
    }

    /// Whether the handshake is done and navdata flows in the requested mode.
    pub fn is_ready(&self) -> bool {
        self.phase == Phase::Ready
    }

    /// The latest fresh navdata.
    pub fn latest(&self) -> Option<&Navdata> {
        self.latest.as_ref()
    }

    /// The last control state the drone reported (from packets with a pose; one the protocol does not define
    /// leaves the last defined one).
    pub fn control_state(&self) -> Option<ControlState> {
        self.control
    }

    /// The latest packet with a pose (a demo option): battery, altitude, angles.
    pub fn latest_pose(&self) -> Option<&Navdata> {
        self.latest_pose.as_ref()
    }

    /// Whether a failsafe has taken the drone out of the flight loop's hands (stale navdata or battery).
    pub fn failsafe_active(&self) -> bool {
        self.stale_hover || self.stale_land || self.battery_land
    }

    /// Whether a failsafe landing was commanded.
    pub fn failsafe_landing(&self) -> bool {
        self.stale_land || self.battery_land
    }

    /// Asks for take-off (FTRIM first when landed).
    pub fn takeoff(&mut self) {
        if self.wish == Wish::Landed
            && matches!(self.control_state(), Some(ControlState::Landed) | None)
        {
            self.ftrim_pending = true;
        }
        self.wish = Wish::Flying;
        self.command = Pcmd::HOVER;
    }

    /// Asks for landing.
    pub fn land(&mut self) {
        self.wish = Wish::Landed;
        self.command = Pcmd::HOVER;
    }

    /// Emergency: cuts the motors (sent until the drone reports it).
    pub fn emergency(&mut self) {
        self.emergency_pending = true;
        self.wish = Wish::Landed;
        self.command = Pcmd::HOVER;
    }

    /// Hover in place now (PCMD flag 0) until the next command.
    pub fn hover(&mut self) {
        self.command = Pcmd::HOVER;
    }

    /// Sets the command carried by the next PCMDs. Any non-finite value makes it the hover command and
    /// raises a [`Failsafe::NonFinite`] event; finite values are clamped to [-1, 1].
    pub fn set_command(&mut self, roll: f64, pitch: f64, gaz: f64, yaw: f64) {
        if [roll, pitch, gaz, yaw].iter().any(|v| !v.is_finite()) {
            if !self.non_finite {
                self.events
                    .push_back(LinkEvent::Failsafe(Failsafe::NonFinite));
            }
            self.non_finite = true;
            self.command = Pcmd::HOVER;
            return;
        }
        self.non_finite = false;
        self.command = Pcmd::progressive(roll, pitch, gaz, yaw);
    }

    /// The command the next PCMD will carry (after failsafes).
    pub fn outgoing_pcmd(&self) -> Pcmd {
        if self.failsafe_active() || self.wish == Wish::Landed {
            Pcmd::HOVER
        } else {
            self.command
        }
    }

    /// Queues an arbitrary AT command (e.g. a CONFIG) for the next send.
    pub fn send(&mut self, cmd: AtCommand) {
        self.queued.push(cmd);
    }

    /// Link health at `now`.
    pub fn health(&self, now: Duration) -> LinkHealth {
        let window = Duration::from_secs(1);
        let recent: Vec<_> = self
            .arrivals
            .iter()
            .filter(|(t, _)| now.saturating_sub(*t) <= window)
            .collect();
        let received = recent.len() as f64;
        let gaps: f64 = recent.iter().map(|(_, g)| *g as f64).sum();
        LinkHealth {
            rate_hz: received / window.as_secs_f64(),
            loss: if received + gaps > 0.0 {
                gaps / (received + gaps)
            } else {
                0.0
            },
            age_ms: self
                .last_fresh
                .map_or(f64::INFINITY, |t| now.saturating_sub(t).as_secs_f64() * 1e3),
            dropped: self.drops.totals()[..5].iter().sum(),
            implausible: self.drops.totals()[4],
            without_pose: self.drops.totals()[5],
        }
    }

    /// The deadline of every timer at this moment; `None` for a timer that is not armed.
    pub fn timers(&self) -> Timers {
        let mut t = Timers::default();
        if self.closed {
            return t;
        }
        if !self.queued.is_empty() {
            t.set(Timer::Send, Some(self.now_seen));
        }
        if self.pcmd_now {
            let earliest = self
                .last_pcmd
                .map_or(self.now_seen, |p| p + self.cfg.pcmd_min_spacing);
            let send = [t.get(Timer::Send), Some(earliest)]
                .into_iter()
                .flatten()
                .min();
            t.set(Timer::Send, send);
        }
        t.set(Timer::Report, self.drops.next_due());
        t.set(Timer::Setup, self.setup_deadline());
        if self.last_packet.is_some() {
            t.set(
                Timer::Pcmd,
                Some(
                    self.last_pcmd
                        .map_or(self.now_seen, |p| p + self.cfg.pcmd_period),
                ),
            );
        }
        let retry = self
            .last_retry
            .map_or(Duration::ZERO, |r| r + self.cfg.retry_period);
        t.set(
            Timer::Retry,
            Some(match self.last_fresh {
                // Ready and fresh: the next wake-up is due when the stream goes stale.
                Some(f) if self.phase == Phase::Ready => retry.max(f + self.cfg.hover_after),
                _ => retry,
            }),
        );
        if let Some(f) = self.last_fresh
            && self.wish == Wish::Flying
        {
            if !self.stale_hover {
                t.set(Timer::StaleHover, Some(f + self.cfg.hover_after));
            }
            if !self.stale_land {
                t.set(Timer::StaleLand, Some(f + self.cfg.land_after));
            }
        }
        t
    }

    /// When [`Self::handle_timeout`] should next be called: the earliest armed timer (a time at or before
    /// the last one handed in means at once), or `None` when no timer is armed (after [`Self::close`]).
    pub fn poll_timeout(&self) -> Option<Duration> {
        self.timers().next()
    }

    /// Stops sending (a flight that is over, with the drone down or never reached): a last REF (landing, or
    /// the emergency still being asked for) and a hover PCMD go out at once, then no wake-up, PCMD or retry
    /// any more.
    pub fn close(&mut self) {
        if self.closed {
            return;
        }
        self.wish = Wish::Landed;
        self.queued.push(if self.emergency_pending {
            AtCommand::emergency()
        } else {
            AtCommand::land()
        });
        self.queued.push(AtCommand::Pcmd(Pcmd::HOVER));
        let cmds = std::mem::take(&mut self.queued);
        for (payload, commands) in self.encoder.encode_datagrams(&cmds) {
            self.transmits.push_back(Transmit {
                dest: Dest::At,
                payload,
                commands,
            });
        }
        self.closed = true;
        self.pcmd_now = false;
    }

    /// Drives timers: wake-ups and handshake retries, failsafes, and the periodic REF + PCMD.
    pub fn handle_timeout(&mut self, now: Duration) {
        self.now_seen = self.now_seen.max(now);
        if self.closed {
            // Whatever arrived since is not answered.
            self.queued.clear();
            self.pcmd_now = false;
            return;
        }
        let age = self.last_fresh.map(|t| now.saturating_sub(t));
        let retry_due = self
            .last_retry
            .is_none_or(|t| now.saturating_sub(t) >= self.cfg.retry_period);
        // Wake the navdata stream until data flows, and again whenever it went stale.
        let stale = age.is_none_or(|a| a >= self.cfg.hover_after);
        if stale && retry_due {
            self.transmits.push_back(Transmit {
                dest: Dest::Navdata,
                payload: WAKE_UP.to_vec(),
                commands: Vec::new(),
            });
            if self.phase == Phase::AwaitAck {
                self.send_config();
            }
            self.last_retry = Some(now);
        } else if retry_due && self.phase == Phase::AwaitAckClear {
            self.queued.push(AtCommand::Ctrl { mode: 5, arg: 0 });
            self.last_retry = Some(now);
        } else if retry_due && self.phase == Phase::AwaitAck {
            self.send_config();
            self.last_retry = Some(now);
        }
        if let Some(a) = age {
            let airborne = self.wish == Wish::Flying;
            if a >= self.cfg.hover_after && !self.stale_hover && airborne {
                self.stale_hover = true;
                self.events
                    .push_back(LinkEvent::Failsafe(Failsafe::StaleHover));
            }
            if a >= self.cfg.land_after && !self.stale_land && airborne {
                self.stale_land = true;
                self.wish = Wish::Landed;
                self.events
                    .push_back(LinkEvent::Failsafe(Failsafe::StaleLand));
            }
        }
        for r in self.drops.poll(now) {
            self.events.push_back(LinkEvent::Dropped(r));
        }
        self.setup_timeout(now);
        let since_pcmd = self.last_pcmd.map(|t| now.saturating_sub(t));
        let spaced = since_pcmd.is_none_or(|d| d >= self.cfg.pcmd_min_spacing);
        let pcmd_due =
            (self.pcmd_now && spaced) || since_pcmd.is_none_or(|d| d >= self.cfg.pcmd_period);
        if pcmd_due {
            self.pcmd_now = false;
        }
        if pcmd_due && self.last_packet.is_some() {
            self.last_pcmd = Some(now);
            let landed = matches!(self.control_state(), Some(ControlState::Landed));
            if self.ftrim_pending && landed {
                self.queued.push(AtCommand::Ftrim);
            }
            self.ftrim_pending = false;
            let r = match (self.emergency_pending || self.reset_pending, self.wish) {
                (true, _) => AtCommand::emergency(),
                (false, Wish::Flying) => AtCommand::takeoff(),
                (false, Wish::Landed) => AtCommand::land(),
            };
            self.queued.push(r);
            self.queued.push(AtCommand::Pcmd(self.outgoing_pcmd()));
        }
        if !self.queued.is_empty() {
            let cmds = std::mem::take(&mut self.queued);
            for (payload, commands) in self.encoder.encode_datagrams(&cmds) {
                self.transmits.push_back(Transmit {
                    dest: Dest::At,
                    payload,
                    commands,
                });
            }
        }
    }

    /// The next datagram to send.
    pub fn poll_transmit(&mut self) -> Option<Transmit> {
        self.transmits.pop_front()
    }

    /// The next event.
    pub fn poll_event(&mut self) -> Option<LinkEvent> {
        self.events.pop_front()
    }
}
