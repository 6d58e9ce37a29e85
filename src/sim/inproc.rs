//! A flight through the link against the emulated AR.Drone in the same process, in simulated time: the
//! same codecs and state machines as over UDP, datagrams carried by a seeded lossy [`Channel`], as fast as
//! the machine allows, deterministic.

use std::net::SocketAddr;
use std::time::Duration;

use super::ardrone::{EmulatedDrone, EmulatorConfig};
use super::network::{Channel, Faults};
use crate::link::client::{Dest, Transmit};
use crate::link::flight::{DroneFlight, DroneTick, Level, Phase};

/// The drone's navdata address as the client sees it (the AR.Drone's own address).
pub const DRONE_NAVDATA: &str = "192.168.1.1:5554";
/// The ground station's navdata address as the drone sees it.
pub const CLIENT_NAVDATA: &str = "192.168.1.2:5554";

/// Receives what a flight through the link produces.
pub trait DroneObserver {
    /// One control tick.
    fn tick(&mut self, t: &DroneTick);
    /// An event at mission time `t_s`.
    fn event(&mut self, t_s: f64, level: Level, text: &str);
}

/// The in-process rig: the flight, the emulator and the two directions of the simulated Wi-Fi.
pub struct InProcess {
    /// The flight state machine.
    pub flight: DroneFlight,
    /// The emulated drone.
    pub drone: EmulatedDrone,
    /// Ground station -> drone.
    pub uplink: Channel<Transmit>,
    /// Drone -> ground station.
    pub downlink: Channel<Vec<u8>>,
    /// Simulated time.
    pub now: Duration,
    /// Physics step of the emulator.
    pub step: Duration,
    /// Every datagram the ground station sent, with its time, if set (for tests).
    pub sent: Option<Vec<(Duration, Transmit)>>,
    drone_addr: SocketAddr,
    client_addr: SocketAddr,
}

impl InProcess {
    /// A rig with the given emulator and faults (the same faults both ways, different seeds).
    pub fn new(flight: DroneFlight, emulator: EmulatorConfig, faults: Faults, seed: u64) -> Self {
        Self {
            flight,
            drone: EmulatedDrone::new(emulator),
            uplink: Channel::new(faults, seed.wrapping_mul(3).wrapping_add(1)),
            downlink: Channel::new(faults, seed.wrapping_mul(7).wrapping_add(2)),
            now: Duration::ZERO,
            step: Duration::from_millis(1),
            sent: None,
            drone_addr: DRONE_NAVDATA
                .parse()
                .unwrap_or_else(|_| SocketAddr::from(([192, 168, 1, 1], 5554))),
            client_addr: CLIENT_NAVDATA
                .parse()
                .unwrap_or_else(|_| SocketAddr::from(([192, 168, 1, 2], 5554))),
        }
    }

    /// The address the flight must be told the drone's navdata comes from.
    pub fn drone_navdata_addr() -> SocketAddr {
        SocketAddr::from(([192, 168, 1, 1], 5554))
    }

    /// Advances one physics step, delivering and sending what is due.
    pub fn advance(&mut self, observer: &mut dyn DroneObserver) {
        self.now += self.step;
        let now = self.now;
        self.drone.step(now, self.step);
        for t in self.uplink.deliver(now) {
            match t.dest {
                Dest::At => {
                    let _ = self.drone.handle_at(now, &t.payload);
                }
                Dest::Navdata => {
                    self.drone
                        .handle_navdata_request(now, self.client_addr, &t.payload)
                }
            }
        }
        while let Some((_, bytes)) = self.drone.poll_transmit(now) {
            self.downlink.send(now, bytes);
        }
        for bytes in self.downlink.deliver(now) {
            self.flight.handle_datagram(now, self.drone_addr, &bytes);
        }
        if now >= self.flight.poll_timeout() {
            self.flight.handle_timeout(now);
        }
        while let Some(t) = self.flight.poll_transmit() {
            if let Some(log) = &mut self.sent {
                log.push((now, t.clone()));
            }
            self.uplink.send(now, t);
        }
        let truth = *self.drone.truth();
        while let Some(mut tick) = self.flight.poll_tick() {
            tick.truth = Some((truth.pos[0], truth.pos[2], truth.theta));
            observer.tick(&tick);
        }
        while let Some((_, level, text)) = self.flight.poll_event() {
            observer.event(self.flight.mission_time_s(now), level, &text);
        }
    }

    /// Runs until the flight is done or `limit` of simulated time has passed.
    pub fn run(&mut self, observer: &mut dyn DroneObserver, limit: Duration) -> Result<(), String> {
        while !self.flight.is_done() {
            if self.now > limit {
                return Err(format!(
                    "the flight did not finish within {:.0} s of simulated time (phase {:?})",
                    limit.as_secs_f64(),
                    self.flight.phase()
                ));
            }
            self.advance(observer);
        }
        // Let the last commands reach the drone.
        for _ in 0..100 {
            self.advance(observer);
        }
        match self.flight.error() {
            Some(e) => Err(e.to_owned()),
            None => Ok(()),
        }
    }

    /// Whether the flight has reached its mission phase.
    pub fn in_mission(&self) -> bool {
        matches!(self.flight.phase(), Phase::Mission(_))
    }
}
