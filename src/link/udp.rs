//! The edge: tokio UDP sockets that move the bytes of the sans-IO link client ([`super::flight`]) and of the
//! emulated drone ([`crate::sim::ardrone`]). Nothing here decides anything.

use std::future::Future;
use std::net::{IpAddr, SocketAddr};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::net::UdpSocket;
use tokio::time::Instant;

use super::client::Dest;
use super::flight::{DroneFlight, Level};
use crate::sim::ardrone::EmulatedDrone;
use crate::sim::inproc::DroneObserver;
use crate::sim::network::{Channel, Faults};

/// Where the drone is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DroneAddress {
    /// Its IP (192.168.1.1 for a real AR.Drone).
    pub ip: IpAddr,
    /// AT port (5556).
    pub at_port: u16,
    /// Navdata port (5554).
    pub navdata_port: u16,
}

impl DroneAddress {
    /// The drone's navdata address.
    pub fn navdata(&self) -> SocketAddr {
        SocketAddr::new(self.ip, self.navdata_port)
    }

    /// The drone's AT address.
    pub fn at(&self) -> SocketAddr {
        SocketAddr::new(self.ip, self.at_port)
    }
}

/// A source of the true pose (x, z, theta), where the emulator runs in this process.
pub type TruthFn<'a> = &'a (dyn Fn() -> (f64, f64, f64) + Sync);

/// The ground station's two UDP sockets to one drone: AT commands out, navdata in. It moves the bytes of a
/// [`DroneFlight`] and nothing more; the flight decides.
pub struct UdpLink {
    at: UdpSocket,
    nav: UdpSocket,
    drone: DroneAddress,
    t0: Instant,
    buf: Vec<u8>,
}

impl UdpLink {
    /// Binds the two sockets on ephemeral ports (on loopback for a drone on loopback). Must run inside a
    /// tokio runtime.
    pub async fn bind(drone: DroneAddress) -> std::io::Result<Self> {
        let bind: IpAddr = if drone.ip.is_loopback() {
            [127, 0, 0, 1].into()
        } else {
            [0, 0, 0, 0].into()
        };
        Ok(Self {
            at: UdpSocket::bind((bind, 0)).await?,
            nav: UdpSocket::bind((bind, 0)).await?,
            drone,
            t0: Instant::now(),
            buf: vec![0u8; 8192],
        })
    }

    /// The drone this link talks to.
    pub fn drone(&self) -> DroneAddress {
        self.drone
    }

    /// The flight's clock: time since the link was bound.
    pub fn now(&self) -> Duration {
        self.t0.elapsed()
    }

    /// Hands the flight what is due (its timeout), sends its datagrams and passes its ticks and events to
    /// `observer`.
    pub async fn service(
        &mut self,
        flight: &mut DroneFlight,
        observer: &mut (dyn DroneObserver + Send),
        truth: Option<TruthFn<'_>>,
    ) {
        let now = self.now();
        if now >= flight.poll_timeout() {
            flight.handle_timeout(now);
        }
        while let Some(t) = flight.poll_transmit() {
            let (sock, dest) = match t.dest {
                Dest::At => (&self.at, self.drone.at()),
                Dest::Navdata => (&self.nav, self.drone.navdata()),
            };
            // A send error (e.g. no route yet) is a lost datagram; the failsafes handle silence.
            let _ = sock.send_to(&t.payload, dest).await;
        }
        while let Some(mut tick) = flight.poll_tick() {
            tick.truth = truth.map(|f| f());
            observer.tick(&tick);
        }
        while let Some((_, level, text)) = flight.poll_event() {
            observer.event(flight.mission_time_s(now), level, &text);
        }
    }

    /// Waits for one navdata datagram until `deadline` (on the flight's clock); returns its arrival time,
    /// source and bytes, or None when the deadline passed first.
    pub async fn recv_until(
        &mut self,
        deadline: Duration,
    ) -> Option<(Duration, SocketAddr, &[u8])> {
        let at = self.t0 + deadline.max(self.now());
        tokio::select! {
            r = self.nav.recv_from(&mut self.buf) => match r {
                Ok((n, from)) => Some((self.t0.elapsed(), from, &self.buf[..n])),
                // An ICMP "port unreachable" surfaces here on some systems: as good as silence.
                Err(_) => None,
            },
            _ = tokio::time::sleep_until(at) => None,
        }
    }

    /// One round of [`Self::service`] and [`Self::recv_until`] the flight's next timeout, waiting at most
    /// `at_most`: what a loop that also serves other work calls.
    pub async fn step(
        &mut self,
        flight: &mut DroneFlight,
        observer: &mut (dyn DroneObserver + Send),
        at_most: Duration,
    ) {
        self.service(flight, observer, None).await;
        let deadline = flight.poll_timeout().min(self.now() + at_most);
        if let Some((t, from, bytes)) = self.recv_until(deadline).await {
            flight.handle_datagram(t, from, bytes);
        }
    }
}

/// Flies `flight` over UDP until it is done. `stop` (Ctrl-C) commands a landing first; the loop ends when
/// the drone reports landed or the flight fails.
pub async fn fly(
    flight: &mut DroneFlight,
    drone: DroneAddress,
    observer: &mut (dyn DroneObserver + Send),
    truth: Option<TruthFn<'_>>,
    stop: impl Future<Output = ()>,
) -> std::io::Result<()> {
    let mut link = UdpLink::bind(drone).await?;
    let mut stop = std::pin::pin!(stop);
    let mut stopped = false;
    loop {
        link.service(flight, observer, truth).await;
        if flight.is_done() {
            return Ok(());
        }
        let deadline = flight.poll_timeout();
        tokio::select! {
            r = link.recv_until(deadline) => {
                if let Some((t, from, bytes)) = r {
                    flight.handle_datagram(t, from, bytes);
                }
            }
            _ = &mut stop, if !stopped => {
                stopped = true;
                let now = link.now();
                observer.event(flight.mission_time_s(now), Level::Warn, "interrupted: landing first");
                flight.land(now);
            }
        }
    }
}

/// Options of `sim-drone`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimDroneOptions {
    /// Address to bind (127.0.0.1 by default).
    pub bind: IpAddr,
    /// AT port (0: ephemeral).
    pub at_port: u16,
    /// Navdata port (0: ephemeral).
    pub navdata_port: u16,
    /// Faults applied to datagrams in both directions.
    pub faults: Faults,
    /// Seed of the faults.
    pub seed: u64,
}

impl Default for SimDroneOptions {
    fn default() -> Self {
        Self {
            bind: [127, 0, 0, 1].into(),
            at_port: 5556,
            navdata_port: 5554,
            faults: Faults::default(),
            seed: 1,
        }
    }
}

#[derive(Debug, Clone)]
enum Incoming {
    At(Vec<u8>),
    Navdata(SocketAddr, Vec<u8>),
}

/// The emulated drone behind UDP sockets.
pub struct SimDroneServer {
    at: UdpSocket,
    nav: UdpSocket,
    opts: SimDroneOptions,
    /// The drone (shared: tests read its truth and can make it stop answering).
    pub drone: Arc<Mutex<EmulatedDrone>>,
}

impl SimDroneServer {
    /// Binds the two ports.
    pub async fn bind(opts: SimDroneOptions, drone: EmulatedDrone) -> std::io::Result<Self> {
        let at = UdpSocket::bind((opts.bind, opts.at_port)).await?;
        let nav = UdpSocket::bind((opts.bind, opts.navdata_port)).await?;
        Ok(Self {
            at,
            nav,
            opts,
            drone: Arc::new(Mutex::new(drone)),
        })
    }

    /// The bound AT and navdata addresses.
    pub fn local_addrs(&self) -> std::io::Result<(SocketAddr, SocketAddr)> {
        Ok((self.at.local_addr()?, self.nav.local_addr()?))
    }

    /// Serves until `stop` completes; `on_step` sees the drone after every physics step (for recording).
    pub async fn run(
        self,
        stop: impl Future<Output = ()>,
        mut on_step: impl FnMut(Duration, &EmulatedDrone),
    ) -> std::io::Result<()> {
        let step = Duration::from_millis(1);
        let mut up: Channel<Incoming> = Channel::new(
            self.opts.faults,
            self.opts.seed.wrapping_mul(3).wrapping_add(1),
        );
        let mut down: Channel<(SocketAddr, Vec<u8>)> = Channel::new(
            self.opts.faults,
            self.opts.seed.wrapping_mul(7).wrapping_add(2),
        );
        let t0 = Instant::now();
        let mut sim_time = Duration::ZERO;
        let mut ticker = tokio::time::interval(step);
        ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        let mut stop = std::pin::pin!(stop);
        let (mut b1, mut b2) = (vec![0u8; 8192], vec![0u8; 8192]);
        loop {
            tokio::select! {
                r = self.at.recv_from(&mut b1) => {
                    if let Ok((n, _)) = r {
                        up.send(t0.elapsed(), Incoming::At(b1[..n].to_vec()));
                    }
                }
                r = self.nav.recv_from(&mut b2) => {
                    if let Ok((n, from)) = r {
                        up.send(t0.elapsed(), Incoming::Navdata(from, b2[..n].to_vec()));
                    }
                }
                _ = ticker.tick() => {
                    let now = t0.elapsed();
                    let mut out = Vec::new();
                    {
                        let mut d = self.drone.lock().unwrap_or_else(|p| p.into_inner());
                        while sim_time + step <= now {
                            sim_time += step;
                            d.step(sim_time, step);
                            on_step(sim_time, &d);
                        }
                        for i in up.deliver(now) {
                            match i {
                                Incoming::At(b) => {
                                    let _ = d.handle_at(now, &b);
                                }
                                Incoming::Navdata(from, b) => d.handle_navdata_request(now, from, &b),
                            }
                        }
                        while let Some(t) = d.poll_transmit(now) {
                            down.send(now, t);
                        }
                        out.extend(down.deliver(now));
                    }
                    for (to, bytes) in out {
                        let _ = self.nav.send_to(&bytes, to).await;
                    }
                }
                _ = &mut stop => return Ok(()),
            }
        }
    }
}
