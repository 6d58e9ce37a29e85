//! The emulated AR.Drone: a rigid body with Table 1's mass and inertia under the drone's own inner loops,
//! answering the real protocol. Sans-IO like the link client: it is handed AT datagrams, navdata-port
//! requests and time, and hands back navdata datagrams. `sim-drone` puts it behind UDP sockets; in-process
//! flights drive it directly in simulated time.
//!
//! Inner loops (identified models: docs/protocol.md): tilt follows its command with a 0.1 s time
//! constant (`dphi/dt = (phi_cmd - phi) / 0.1`, `phi_cmd = roll x euler_angle_max`); the vertical speed follows
//! `gaz x control_vz_max` with 0.7 s (`d2z/dt2 = 1.4 (vz_cmd - dz/dt)`); yaw `d2psi/dt2 = 10 (yaw x
//! control_yaw - dpsi/dt)`; horizontally the thrust tilted by the attitude accelerates the body against a
//! linear drag of 0.58 1/s. Take-off climbs at 1 m/s under its own vertical loop (0.25 s) and comes to rest at
//! `takeoff_altitude_m` (0.77 m, as a real AR.Drone 2.0 did; a mission's first reference is reached by a
//! smooth move from there), reporting hovering once at rest;
//! `control:altitude_max` is a ceiling; yaw is reported wrapped to
//! (-180, 180] degrees; landing descends at 0.5 m/s. Pitch in navdata follows the
//! drone's convention (+ nose up, so that a negative pitch command flies forward).

use std::net::SocketAddr;
use std::time::Duration;

use super::rng::Rng;
use crate::link::at::{self, AtCommand, Pcmd, RefRequest};
use crate::link::navdata::{
    self, ControlState, DroneState, Navdata, NavdataDemo, NavdataTime, StateBit,
};

mod physics;
mod settings;
pub mod video;
pub use settings::{Conditions, EmergencyCause, EmulatorConfig, NavdataClient};

/// How fast the automatic take-off climbs, m/s (a real AR.Drone 2.0 climbed at 0.98: `docs/real-flight.md`).
pub const TAKEOFF_CLIMB_MPS: f64 = 1.0;

/// The true state of the emulated body (world frame: x forward at take-off heading, z up).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Truth {
    /// Position, m.
    pub pos: [f64; 3],
    /// Velocity, m/s.
    pub vel: [f64; 3],
    /// Roll phi, rad.
    pub phi: f64,
    /// Pitch in the paper's convention (+ tilts the thrust towards +x), rad.
    pub theta: f64,
    /// Yaw psi, rad.
    pub psi: f64,
    /// Yaw rate, rad/s.
    pub psi_rate: f64,
}

/// The emulated drone.
#[derive(Debug, Clone)]
pub struct EmulatedDrone {
    /// Settings (some change through AT*CONFIG).
    pub cfg: EmulatorConfig,
    truth: Truth,
    control: ControlState,
    emergency: bool,
    battery: f64,
    /// Thrust per unit mass of the last step, m/s^2 (for the power drawn).
    thrust_per_kg: f64,
    /// Electrical power drawn in the last step, W.
    power_w: f64,
    rng: Rng,
    bias: [f64; 2],
    /// The random walk on the yaw gyro's bias, rad/s, and its own noise source (so that the other noise
    /// stays as it was).
    yaw_walk: f64,
    yaw_rng: Rng,
    /// Yaw-rate commands on their way to the rate loop: (time, rad/s).
    yaw_queue: std::collections::VecDeque<(Duration, f64)>,
    last_seq: u32,
    last_at: Option<Duration>,
    com_lost: bool,
    client: Option<SocketAddr>,
    bootstrap: bool,
    demo: bool,
    ack: bool,
    sequence: u32,
    next_navdata: Duration,
    pcmd: Pcmd,
    last_ref_emergency: bool,
    /// When false the drone sends nothing (fault injection: the drone stops answering).
    pub answering: bool,
    trimmed: bool,
    time: Duration,
    /// Why it is in emergency (the bit raised with 31).
    cause: Option<EmergencyCause>,
    /// `AT*CTRL=4` arrived: the configuration dump is due on the configuration channel.
    dump_requested: bool,
    /// When the take-off began.
    took_off_at: Option<Duration>,
    /// The sonar's frozen reading, once deaf.
    deaf_altitude_m: Option<f64>,
    /// The settings it booted with (a reboot returns to them).
    boot: EmulatorConfig,
    /// The landing by another controller happened.
    landed_by_other: bool,
    /// The reboot in the air happened.
    rebooted: bool,
    /// `network:owner_mac` as set (`00:00:00:00:00:00`: unpaired).
    owner_mac: String,
    /// Paired: the address whose AT commands it takes (the emulator's stand-in for the owner's MAC: the
    /// source of the CONFIG that paired it). Navdata then stays with its client.
    owner: Option<SocketAddr>,
    /// AT datagrams ignored because they came from another address than the owner's.
    ignored_unpaired: u64,
    /// The source of the AT datagram being applied.
    at_from: Option<SocketAddr>,
    /// The camera's settings and the multiconfiguration session.
    pub video: video::VideoSettings,
}

/// What the onboard loops are asked for at one step: pitch and roll (rad), vertical speed (m/s), yaw rate
/// (rad/s).
#[derive(Debug, Clone, Copy, Default)]
struct LoopCommands {
    theta: f64,
    phi: f64,
    vz: f64,
    yaw_rate: f64,
}

impl EmulatedDrone {
    /// A drone on the ground at the origin, booted (bootstrap navdata), battery full.
    pub fn new(cfg: EmulatorConfig) -> Self {
        Self {
            cfg,
            truth: Truth::default(),
            control: ControlState::Landed,
            emergency: false,
            battery: cfg.battery_start_percent,
            thrust_per_kg: 0.0,
            power_w: 0.0,
            rng: Rng::new(cfg.seed),
            bias: [0.0; 2],
            yaw_walk: 0.0,
            yaw_rng: Rng::new(cfg.seed ^ 0x9e37_79b9_7f4a_7c15),
            yaw_queue: Default::default(),
            last_seq: 0,
            last_at: None,
            com_lost: false,
            client: None,
            owner_mac: crate::params::Pairing::UNPAIRED.to_owned(),
            owner: None,
            ignored_unpaired: 0,
            at_from: None,
            video: video::VideoSettings::new(30),
            bootstrap: true,
            demo: false,
            ack: false,
            sequence: 0,
            next_navdata: Duration::ZERO,
            pcmd: Pcmd::HOVER,
            last_ref_emergency: false,
            answering: true,
            trimmed: false,
            time: Duration::ZERO,
            cause: cfg.boot_emergency,
            dump_requested: false,
            took_off_at: None,
            deaf_altitude_m: None,
            boot: cfg,
            landed_by_other: false,
            rebooted: false,
        }
        .booted()
    }

    fn booted(mut self) -> Self {
        self.emergency = self.cause.is_some();
        if self.cfg.start_airborne && !self.emergency {
            // As a previous station left it: hovering at the take-off altitude, in demo mode.
            self.control = ControlState::Hovering;
            self.truth.pos[2] = self.cfg.takeoff_altitude_m;
            self.thrust_per_kg = self.cfg.params.gravity_mps2;
            self.took_off_at = Some(Duration::ZERO);
            self.bootstrap = false;
            self.demo = true;
        }
        self
    }

    /// The software reboots in the air (the motors keep running under the onboard hover): bootstrap navdata
    /// from sequence 1, the configuration back to the boot values, the AT sequence reset.
    fn reboot(&mut self) {
        let boot = self.boot;
        self.cfg.euler_angle_max_rad = boot.euler_angle_max_rad;
        self.cfg.control_vz_max_mmps = boot.control_vz_max_mmps;
        self.cfg.control_yaw_rad_s = boot.control_yaw_rad_s;
        self.cfg.altitude_max_mm = boot.altitude_max_mm;
        self.cfg.outdoor = boot.outdoor;
        self.cfg.flight_without_shell = boot.flight_without_shell;
        // The default configuration again: no session, the camera's boot values.
        self.video = video::VideoSettings::new(self.video.boot_fps);
        self.bootstrap = true;
        self.demo = false;
        self.ack = false;
        self.sequence = 0;
        self.last_seq = 0;
        self.pcmd = Pcmd::HOVER;
    }

    /// Emergency now with `cause`: motors off (the drone falls if it was flying).
    fn cut(&mut self, cause: EmergencyCause) {
        self.emergency = true;
        self.cause = Some(cause);
        self.control = ControlState::Landed;
    }

    /// The configuration dump the drone writes on TCP 5559 after `AT*CTRL=4`: `section:key = value` lines,
    /// floats in `%e` form, integers as `%d`, booleans `TRUE`/`FALSE`.
    pub fn config_dump(&self) -> String {
        let b = |v: bool| if v { "TRUE" } else { "FALSE" };
        let c = &self.cfg;
        format!(
            "general:num_version_config = 1
general:num_version_soft = 2.4.8
general:navdata_demo = {}
             control:altitude_max = {}
control:altitude_min = 50
control:control_level = 0
             control:euler_angle_max = {:.7e}
control:control_vz_max = {}
control:control_yaw = {:.7e}
             control:outdoor = {}
control:flight_without_shell = {}
control:flying_mode = 0
network:owner_mac = {}
{}",
            b(self.demo),
            c.altitude_max_mm.round() as i64,
            c.euler_angle_max_rad,
            c.control_vz_max_mmps.round() as i64,
            c.control_yaw_rad_s,
            b(c.outdoor),
            b(c.flight_without_shell),
            self.owner_mac,
            self.video.dump_lines(),
        )
    }

    /// The camera that streams now (`video:video_channel`).
    pub fn lens(&self) -> crate::sim::camera::Lens {
        match self.video.camera() {
            crate::params::Camera::Front => crate::sim::camera::Lens::Front,
            crate::params::Camera::Bottom => crate::sim::camera::Lens::Bottom,
        }
    }

    /// `network:owner_mac` as set.
    pub fn owner_mac(&self) -> &str {
        &self.owner_mac
    }

    /// AT datagrams ignored because the drone is paired with another client.
    pub fn ignored_unpaired(&self) -> u64 {
        self.ignored_unpaired
    }

    /// The configuration dump, once `AT*CTRL=4` has asked for it.
    pub fn take_config_dump(&mut self) -> Option<String> {
        std::mem::take(&mut self.dump_requested).then(|| self.config_dump())
    }

    /// The true state.
    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    /// The major control state.
    pub fn control_state(&self) -> ControlState {
        self.control
    }

    /// Battery, percent.
    pub fn battery_percent(&self) -> f64 {
        self.battery
    }

    /// A charged battery put in, `percent` full (0 to 100): only with the motors stopped (landed, or
    /// booting), as a battery is changed by hand.
    pub fn swap_battery(&mut self, percent: f64) -> Result<(), &'static str> {
        if !matches!(self.control, ControlState::Landed | ControlState::Default) {
            return Err("a battery is changed with the drone landed, motors stopped");
        }
        if !(0.0..=100.0).contains(&percent) {
            return Err("a battery is 0 to 100 % full");
        }
        self.battery = percent;
        Ok(())
    }

    /// The electrical power drawn in the last step, W.
    pub fn power_w(&self) -> f64 {
        self.power_w
    }

    /// Whether FTRIM was received while landed.
    pub fn trimmed(&self) -> bool {
        self.trimmed
    }

    /// Whether the emergency state is on.
    pub fn in_emergency(&self) -> bool {
        self.emergency
    }

    /// The address navdata goes to (learned from the last request on the navdata port).
    pub fn client(&self) -> Option<SocketAddr> {
        self.client
    }

    /// A datagram arrived on the navdata port from `from`: the client asks for navdata there. Where the
    /// stream goes then is [`EmulatorConfig::navdata_client`]'s choice.
    pub fn handle_navdata_request(&mut self, _now: Duration, from: SocketAddr, _bytes: &[u8]) {
        match (self.cfg.navdata_client, self.client) {
            (NavdataClient::First, Some(_)) => {}
            // Paired: the stream stays with the owner's station.
            (_, Some(_)) if self.owner.is_some() => {}
            _ => self.client = Some(from),
        }
    }

    /// A datagram arrived on the AT port from `from`: ignored whole when the drone is paired with another
    /// client, else handled as [`Self::handle_at`] does.
    pub fn handle_at_from(
        &mut self,
        now: Duration,
        from: SocketAddr,
        bytes: &[u8],
    ) -> Vec<at::AtError> {
        if self.owner.is_some_and(|o| o != from) {
            self.ignored_unpaired += 1;
            return Vec::new();
        }
        self.at_from = Some(from);
        let errors = self.handle_at(now, bytes);
        self.at_from = None;
        errors
    }

    /// A datagram arrived on the AT port. Malformed commands are rejected (and returned with their reason);
    /// commands whose sequence number is not above the last accepted one are ignored (seq 1 resets).
    pub fn handle_at(&mut self, now: Duration, bytes: &[u8]) -> Vec<at::AtError> {
        let mut errors = Vec::new();
        for r in at::decode_datagram(bytes) {
            match r {
                Ok((seq, cmd)) => {
                    if seq <= self.last_seq && seq != 1 {
                        continue;
                    }
                    self.last_seq = seq;
                    self.last_at = Some(now);
                    self.com_lost = false;
                    self.apply(cmd);
                }
                Err(e) => errors.push(e),
            }
        }
        errors
    }

    fn apply(&mut self, cmd: AtCommand) {
        match cmd {
            AtCommand::Ref { input } => {
                let req = at::ref_request(input);
                let emergency_bit = req == RefRequest::Emergency;
                if emergency_bit && !self.last_ref_emergency {
                    // The emergency bit toggles: cut the motors, or clear a past emergency.
                    if self.emergency {
                        // A reset clears the emergency and its cause, on the ground only.
                        if self.truth.pos[2] <= 0.0 {
                            self.emergency = false;
                            self.cause = None;
                        }
                    } else {
                        self.cut(EmergencyCause::User);
                    }
                }
                self.last_ref_emergency = emergency_bit;
                if self.emergency || emergency_bit {
                    return;
                }
                match (req, self.control) {
                    (RefRequest::TakeOff, ControlState::Landed)
                        if self.battery >= Self::BATTERY_LOW_PERCENT && !self.cfg.motor_fault =>
                    {
                        self.control = ControlState::TakingOff;
                        self.took_off_at = Some(self.time);
                    }
                    (
                        RefRequest::Land,
                        ControlState::Flying | ControlState::Hovering | ControlState::TakingOff,
                    ) => self.control = ControlState::Landing,
                    _ => {}
                }
            }
            AtCommand::Pcmd(p) | AtCommand::PcmdMag { pcmd: p, .. } => self.pcmd = p.sanitized(),
            AtCommand::Ftrim => {
                if self.control == ControlState::Landed {
                    self.trimmed = true;
                }
            }
            AtCommand::Config { key, value } => {
                // The camera's keys and the session's ids; other keys are applied under the session's ids
                // only (acknowledged either way).
                let (handled, own) = self.video.config(&key, &value);
                if handled || !own {
                    self.ack = true;
                    return;
                }
                let v = value.trim();
                let num = v.parse::<f64>().ok().filter(|x| x.is_finite());
                let flag = v.eq_ignore_ascii_case("TRUE");
                let refused = self
                    .cfg
                    .refuse_config
                    .is_some_and(|k| k.drone_key() == key.as_str());
                match (key.as_str(), num) {
                    // Acknowledged, but the drone keeps its own value (fault injection).
                    _ if refused => {}
                    ("general:navdata_demo", _) => {
                        self.demo = v.eq_ignore_ascii_case("TRUE");
                        self.bootstrap = false;
                    }
                    ("control:euler_angle_max", Some(x)) => {
                        self.cfg.euler_angle_max_rad = x.clamp(0.0, 0.52)
                    }
                    ("control:control_vz_max", Some(x)) => {
                        self.cfg.control_vz_max_mmps = x.clamp(200.0, 2000.0)
                    }
                    ("control:control_yaw", Some(x)) => {
                        self.cfg.control_yaw_rad_s = x.clamp(0.7, 6.11)
                    }
                    ("control:altitude_max", Some(x)) => {
                        self.cfg.altitude_max_mm = x.clamp(500.0, 100_000.0)
                    }
                    ("control:outdoor", _) => self.cfg.outdoor = flag,
                    ("network:owner_mac", _) => {
                        self.owner_mac = v.to_owned();
                        self.owner = self
                            .at_from
                            .filter(|_| v != crate::params::Pairing::UNPAIRED);
                    }
                    ("control:flight_without_shell", _) => self.cfg.flight_without_shell = flag,
                    _ => {}
                }
                self.ack = true;
            }
            AtCommand::Ctrl { mode: 5, .. } => self.ack = false,
            AtCommand::Ctrl { mode: 4, .. } => self.dump_requested = true,
            AtCommand::ConfigIds {
                session,
                profile,
                application,
            } => self.video.config_ids(&session, &profile, &application),
            AtCommand::Ctrl { .. } | AtCommand::Calib { .. } | AtCommand::Comwdg => {}
        }
    }

    fn state_bits(&self) -> DroneState {
        let mut s = DroneState::default();
        let airborne = matches!(
            self.control,
            ControlState::Flying
                | ControlState::Hovering
                | ControlState::TakingOff
                | ControlState::Landing
        );
        s.set(StateBit::Flying, airborne);
        s.set(StateBit::ControlAlgorithm, true);
        s.set(StateBit::AltitudeControl, true);
        s.set(StateBit::CommandAck, self.ack);
        s.set(StateBit::NavdataDemo, self.demo);
        s.set(StateBit::NavdataBootstrap, self.bootstrap);
        s.set(
            StateBit::BatteryLow,
            self.battery < Self::BATTERY_LOW_PERCENT,
        );
        if let Some(c) = self.cause {
            s.set(c.bit(), true);
        }
        if self.deaf_altitude_m.is_some() {
            s.set(StateBit::UltrasoundDeaf, true);
        }
        s.set(StateBit::MotorsProblem, self.cfg.motor_fault);
        s.set(StateBit::CommunicationLost, self.com_lost);
        s.set(StateBit::PicVersionOk, true);
        s.set(StateBit::AtCodecThreadOn, true);
        s.set(StateBit::NavdataThreadOn, true);
        s.set(StateBit::AcquisitionThreadOn, true);
        let silent = self
            .last_at
            .is_none_or(|t| self.time.saturating_sub(t) > Duration::from_millis(50));
        s.set(StateBit::ComWatchdog, silent && self.last_at.is_some());
        s.set(StateBit::Emergency, self.emergency);
        s
    }

    /// Under this charge the drone raises state bit 15 and refuses to take off, percent.
    pub const BATTERY_LOW_PERCENT: f64 = 20.0;

    /// Advances the body and the onboard state machine by `dt` (call at 1 ms or finer).
    pub fn step(&mut self, now: Duration, dt: Duration) {
        self.time = now;
        let h = dt.as_secs_f64();
        self.inject_faults(now);
        self.watchdog(now);
        let motors = matches!(
            self.control,
            ControlState::Flying
                | ControlState::Hovering
                | ControlState::TakingOff
                | ControlState::Landing
        );
        self.drain_battery(motors, h);
        let cmd = self.loop_commands();
        if !motors {
            self.fall(h);
            return;
        }
        self.fly_body(now, h, cmd);
        // IMU drift: a random walk of the body-velocity bias.
        let walk = self.cfg.velocity_bias_walk * h.sqrt();
        self.bias[0] += walk * self.rng.normal();
        self.bias[1] += walk * self.rng.normal();
        if self.cfg.yaw_drift_deg_s != 0.0 {
            self.yaw_walk += 0.05f64.to_radians() * h.sqrt() * self.yaw_rng.normal();
        }
    }

    /// Injected faults: a motor cutout after take-off, a deaf sonar, angles out of range, a landing by
    /// another controller, a reboot in the air.
    fn inject_faults(&mut self, now: Duration) {
        let since_takeoff = self
            .took_off_at
            .map(|t0| now.saturating_sub(t0).as_secs_f64());
        if let (Some(after), Some(t)) = (self.cfg.landed_by_other_after_takeoff_s, since_takeoff)
            && t >= after
            && !self.landed_by_other
            && matches!(self.control, ControlState::Flying | ControlState::Hovering)
        {
            self.landed_by_other = true;
            self.control = ControlState::Landing;
        }
        if let (Some(after), Some(t)) = (self.cfg.reboot_after_takeoff_s, since_takeoff)
            && t >= after
            && !self.rebooted
        {
            self.rebooted = true;
            self.reboot();
        }
        if let (Some(after), Some(t0)) = (self.cfg.cutout_after_takeoff_s, self.took_off_at)
            && now.saturating_sub(t0).as_secs_f64() >= after
            && !self.emergency
        {
            self.took_off_at = None;
            self.cut(EmergencyCause::Cutout);
        }
        if let Some(at) = self.cfg.sonar_deaf_at_s
            && now.as_secs_f64() >= at
            && self.deaf_altitude_m.is_none()
        {
            self.deaf_altitude_m = Some(self.truth.pos[2]);
        }
        let limit = self.cfg.angle_limit_rad;
        if (self.truth.theta.abs() > limit || self.truth.phi.abs() > limit) && !self.emergency {
            self.cut(EmergencyCause::Angles);
        }
    }

    /// The 2 s watchdog: no command for 2 s while airborne -> communication lost, land.
    fn watchdog(&mut self, now: Duration) {
        if let Some(t) = self.last_at
            && now.saturating_sub(t) > Duration::from_secs(2)
            && matches!(
                self.control,
                ControlState::Flying | ControlState::Hovering | ControlState::TakingOff
            )
        {
            self.com_lost = true;
            self.control = ControlState::Landing;
        }
    }

    /// The navdata packet the drone sends now.
    pub fn navdata(&mut self, now: Duration) -> Navdata {
        self.time = now;
        self.sequence += 1;
        let state = self.state_bits();
        if self.bootstrap {
            return Navdata {
                header: navdata::HEADER,
                state,
                sequence: self.sequence,
                ..Default::default()
            };
        }
        let t = self.truth;
        let (c, s) = (t.psi.cos(), t.psi.sin());
        let n = |rng: &mut Rng, sigma: f64| sigma * rng.normal();
        let v_fwd = t.vel[0] * c
            + t.vel[1] * s
            + self.bias[0]
            + n(&mut self.rng, self.cfg.velocity_noise_mps);
        let v_right = t.vel[0] * s - t.vel[1] * c
            + self.bias[1]
            + n(&mut self.rng, self.cfg.velocity_noise_mps);
        let theta_drone = -(t.theta + n(&mut self.rng, self.cfg.attitude_noise_rad));
        let phi = t.phi + n(&mut self.rng, self.cfg.attitude_noise_rad);
        let sonar = if let Some(frozen) = self.deaf_altitude_m {
            frozen
        } else if t.pos[2] > 0.0 {
            (t.pos[2] + n(&mut self.rng, self.cfg.sonar_noise_m)).max(0.0)
        } else {
            0.0
        };
        let demo = NavdataDemo {
            ctrl_state: self.control.ctrl_state(),
            battery_percent: self.battery.ceil() as u32,
            theta_mdeg: (theta_drone.to_degrees() * 1e3) as f32,
            phi_mdeg: (phi.to_degrees() * 1e3) as f32,
            psi_mdeg: (crate::control::inputs::drone_yaw_from_psi(t.psi).to_degrees() * 1e3) as f32,
            altitude_mm: (sonar * 1e3).round() as i32,
            vx_mmps: (v_fwd * 1e3) as f32,
            vy_mmps: (v_right * 1e3) as f32,
            vz_mmps: (t.vel[2] * 1e3) as f32,
            ..Default::default()
        };
        Navdata {
            header: navdata::HEADER,
            state,
            sequence: self.sequence,
            vision_defined: 0,
            demo: Some(demo),
            time: Some(NavdataTime::from_secs(now.as_secs_f64())),
            unknown: Vec::new(),
        }
    }

    /// Navdata period in the current mode: 15 Hz demo (and bootstrap), 200 Hz full.
    pub fn navdata_period(&self) -> Duration {
        if self.demo || self.bootstrap {
            Duration::from_micros(66_667)
        } else {
            Duration::from_millis(5)
        }
    }

    /// The next navdata datagram if one is due at `now`: `(destination, bytes)`.
    pub fn poll_transmit(&mut self, now: Duration) -> Option<(SocketAddr, Vec<u8>)> {
        let client = self.client?;
        if !self.answering || now < self.next_navdata {
            return None;
        }
        self.next_navdata = now + self.navdata_period();
        let nd = self.navdata(now);
        Some((client, navdata::encode(&nd)))
    }

    /// When the next navdata is due.
    pub fn next_navdata_at(&self) -> Duration {
        self.next_navdata
    }
}

/// A datagram that reached one of the emulated drone's ports.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ToDrone {
    /// On the AT port (5556), from this address.
    At(SocketAddr, Vec<u8>),
    /// On the navdata port (5554), from this address.
    Navdata(SocketAddr, Vec<u8>),
}

/// How the emulated drone is driven on a network, the same for the in-process rig and for `sim-drone`:
/// physics in fixed steps up to the time, then the datagrams that arrived, then the navdata that is due.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// Physics step.
    pub step: Duration,
    /// Time the physics has reached.
    pub sim_time: Duration,
}

impl Drive {
    /// Starting at zero with physics steps of `step`.
    pub fn new(step: Duration) -> Self {
        Self {
            step,
            sim_time: Duration::ZERO,
        }
    }

    /// One round at `now`: steps the physics up to `now` (`on_step` sees the drone after each step), hands
    /// the drone what `arrived`, and passes each navdata datagram it sends to `send` (destination, bytes).
    pub fn round(
        &mut self,
        drone: &mut EmulatedDrone,
        now: Duration,
        arrived: impl IntoIterator<Item = ToDrone>,
        on_step: &mut dyn FnMut(Duration, &EmulatedDrone),
        send: &mut dyn FnMut(SocketAddr, Vec<u8>),
    ) {
        while self.sim_time + self.step <= now {
            self.sim_time += self.step;
            drone.step(self.sim_time, self.step);
            on_step(self.sim_time, drone);
        }
        for datagram in arrived {
            match datagram {
                ToDrone::At(from, bytes) => {
                    // Malformed commands are the drone's to ignore, as the real one does.
                    let _ = drone.handle_at_from(now, from, &bytes);
                }
                ToDrone::Navdata(from, bytes) => drone.handle_navdata_request(now, from, &bytes),
            }
        }
        while let Some((to, bytes)) = drone.poll_transmit(now) {
            send(to, bytes);
        }
    }
}
