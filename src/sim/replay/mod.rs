//! A recorded real flight ([`log::FlightLog`]) replayed through the station's own link and estimator, open
//! loop, as the drone sent it: each sample becomes the navdata packet the drone would have sent (at the demo
//! rate of 15 Hz, or every sample of a full ~200 Hz stream), some lost on a seeded lossy link, handed to the
//! sans-IO [`LinkClient`] at its time; the [`Estimator`] follows what the link reports, as in a flight. In
//! process ([`replay_in_process`]) or over real UDP sockets ([`udp::replay_udp`]). What comes out is the
//! estimate at each accepted packet ([`Replay`]), which `metrics::estimate` holds against the log's truth.

pub mod log;
pub mod udp;

use std::net::SocketAddr;
use std::time::Duration;

use self::log::FlightLog;
use super::rng::Rng;
use crate::link::client::{LinkClient, LinkConfig, LinkEvent};
use crate::link::estimate::Estimator;
use crate::link::navdata::{self, ControlState, DroneState, Navdata, NavdataDemo, StateBit};

/// The demo stream's rate, Hz (`navdata_demo`: 15 packets a second).
pub const DEMO_RATE_HZ: f64 = 15.0;

/// How a log is replayed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplayOptions {
    /// The full stream (every sample of the log) rather than the 15 Hz demo stream.
    pub full: bool,
    /// Probability that a packet is lost on the way.
    pub loss: f64,
    /// Seed of the losses.
    pub seed: u64,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            full: false,
            loss: 0.0,
            seed: 1,
        }
    }
}

/// The packets a replayed drone sends: each with its time and bytes, and whether the link lost it.
#[derive(Debug, Clone, Default)]
pub struct Schedule {
    /// (time, bytes, lost).
    pub packets: Vec<(Duration, Vec<u8>, bool)>,
}

impl Schedule {
    /// The packets of `log` as the drone sends them under `opts`.
    pub fn of(log: &FlightLog, opts: &ReplayOptions) -> Self {
        let period = 1.0 / DEMO_RATE_HZ;
        let t0 = log.samples.first().map_or(0.0, |s| s.t_s);
        let mut next_slot = t0;
        let mut rng = Rng::new(opts.seed);
        let mut packets = Vec::new();
        let mut sequence = 0u32;
        for s in &log.samples {
            if !opts.full {
                // The demo stream: the first sample at or after each 1/15 s slot.
                if s.t_s < next_slot {
                    continue;
                }
                next_slot += period * ((s.t_s - next_slot) / period).floor().max(0.0) + period;
            }
            sequence += 1;
            let bytes = navdata::encode(&packet(s, sequence, opts.full));
            let lost = rng.chance(opts.loss);
            packets.push((Duration::from_secs_f64(s.t_s - t0), bytes, lost));
        }
        Self { packets }
    }

    /// The packets that arrive.
    pub fn delivered(&self) -> impl Iterator<Item = (Duration, &[u8])> {
        self.packets
            .iter()
            .filter(|p| !p.2)
            .map(|(t, b, _)| (*t, b.as_slice()))
    }
}

/// The navdata packet the drone sent for sample `s`: its state bits say flying once the sonar reads.
fn packet(s: &log::LogSample, sequence: u32, full: bool) -> Navdata {
    let flying = s.altitude_m > 0.0;
    let mut state = DroneState::default();
    state.set(StateBit::NavdataDemo, !full);
    state.set(StateBit::Flying, flying);
    let control = if flying {
        ControlState::Hovering
    } else {
        ControlState::Landed
    };
    let mdeg = |deg: f64| (deg * 1e3) as f32;
    Navdata {
        header: navdata::HEADER,
        state,
        sequence,
        demo: Some(NavdataDemo {
            ctrl_state: control.ctrl_state(),
            battery_percent: 100,
            theta_mdeg: mdeg(s.pitch_deg),
            phi_mdeg: mdeg(s.roll_deg),
            psi_mdeg: mdeg(s.yaw_deg),
            altitude_mm: (s.altitude_m * 1e3).round() as i32,
            vx_mmps: (s.vx_mps * 1e3) as f32,
            vy_mmps: (s.vy_mps * 1e3) as f32,
            vz_mmps: (s.vz_mps * 1e3) as f32,
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// The estimate at one accepted packet, in the estimator's frame (x along the first packet's heading, y to
/// its left, psi counter-clockwise from it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EstimatePoint {
    /// When the packet arrived, s from the log's start.
    pub t_s: f64,
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Altitude, m.
    pub z: f64,
    /// Heading, rad counter-clockwise.
    pub psi: f64,
    /// World velocity x, m/s.
    pub xdot: f64,
    /// World velocity y, m/s.
    pub ydot: f64,
}

/// What a replay gave: the estimate at each packet the link accepted, and what the link reported.
#[derive(Debug, Clone, Default)]
pub struct Replay {
    /// The estimate, one point per accepted packet.
    pub track: Vec<EstimatePoint>,
    /// Packets the drone sent.
    pub sent: usize,
    /// Packets that arrived.
    pub arrived: usize,
    /// Of those, dropped by the link (implausible values, an unconfirmed heading jump, stale).
    pub dropped: u64,
    /// Confirmed heading jumps: (time s, from deg, to deg), the drone's own clockwise degrees.
    pub heading_jumps: Vec<(f64, f64, f64)>,
}

/// The station's side of a replay: the sans-IO link client and the estimator, as a flight holds them.
pub struct Station {
    link: LinkClient,
    est: Estimator,
    drone: SocketAddr,
    replay: Replay,
}

impl Station {
    /// A station listening to a drone at `drone` (the navdata source address).
    pub fn new(full: bool, drone: SocketAddr) -> Self {
        let cfg = LinkConfig {
            full_navdata: full,
            ..LinkConfig::default()
        };
        Self {
            link: LinkClient::new(cfg, drone),
            est: Estimator::default(),
            drone,
            replay: Replay::default(),
        }
    }

    /// A datagram arrived at `now`.
    pub fn handle(&mut self, now: Duration, from: SocketAddr, bytes: &[u8]) {
        self.replay.arrived += 1;
        self.link.handle_datagram(now, from, bytes);
        while let Some(e) = self.link.poll_event() {
            self.est.follow(now, &e);
            match &e {
                LinkEvent::Navdata(_) if self.est.has_data() => {
                    let s = self.est.state(now);
                    let l = self.est.lateral(now);
                    self.replay.track.push(EstimatePoint {
                        t_s: now.as_secs_f64(),
                        x: s[crate::model::X],
                        y: l[crate::model::Y],
                        z: s[crate::model::Z],
                        psi: l[crate::model::PSI],
                        xdot: s[crate::model::XDOT],
                        ydot: l[crate::model::YDOT],
                    });
                }
                LinkEvent::HeadingJump { from_deg, to_deg } => {
                    self.replay
                        .heading_jumps
                        .push((now.as_secs_f64(), *from_deg, *to_deg))
                }
                _ => {}
            }
        }
        // Open loop: what the station would answer goes nowhere.
        while self.link.poll_transmit().is_some() {}
    }

    /// The drone's navdata address this station listens to.
    pub fn drone(&self) -> SocketAddr {
        self.drone
    }

    /// What the replay gave, with `sent` packets sent by the drone.
    pub fn finish(mut self, sent: usize) -> Replay {
        self.replay.sent = sent;
        self.replay.dropped = self.link.health(Duration::ZERO).dropped;
        self.replay
    }
}

/// Replays `log` in process, in the log's own time: deterministic.
pub fn replay_in_process(log: &FlightLog, opts: &ReplayOptions) -> Replay {
    let schedule = Schedule::of(log, opts);
    let drone = SocketAddr::from(([192, 168, 1, 1], 5554));
    let mut station = Station::new(opts.full, drone);
    for (t, bytes) in schedule.delivered() {
        station.handle(t, drone, bytes);
    }
    station.finish(schedule.packets.len())
}
