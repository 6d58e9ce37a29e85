//! The edge: tokio UDP sockets that move the bytes of the sans-IO flight ([`super::flight`]). Nothing here
//! decides anything. (The emulated drone's own sockets are in `sim::udp`.)

use std::future::Future;
use std::net::{IpAddr, SocketAddr};
use std::time::Duration;

use tokio::net::UdpSocket;
use tokio::time::Instant;

use super::client::Dest;
use super::config::DumpRead;
use super::events::FlightEvent;
use super::flight::{DroneFlight, DroneObserver};

/// Where the drone is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DroneAddress {
    /// Its IP (192.168.1.1 for a real AR.Drone).
    pub ip: IpAddr,
    /// AT port (5556).
    pub at_port: u16,
    /// Navdata port (5554).
    pub navdata_port: u16,
    /// Configuration port (TCP 5559): where the drone writes its configuration after `AT*CTRL=4`.
    pub config_port: u16,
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

    /// The drone's configuration address (TCP).
    pub fn config(&self) -> SocketAddr {
        SocketAddr::new(self.ip, self.config_port)
    }

    /// The AR.Drone on its own Wi-Fi: 192.168.1.1, AT 5556, navdata 5554, configuration 5559.
    pub const AR_DRONE: DroneAddress = DroneAddress {
        ip: IpAddr::V4(std::net::Ipv4Addr::new(192, 168, 1, 1)),
        at_port: 5556,
        navdata_port: 5554,
        config_port: 5559,
    };
}

/// What the configuration channel's task reports.
#[derive(Debug)]
enum ConfigChannel {
    /// Connected.
    Open,
    /// Bytes arrived: (bytes, lines) so far.
    Arriving(usize, usize),
    /// What the drone wrote, once it went quiet or closed the stream, and why the reading stopped short if
    /// the station stopped it.
    Dump(String, Option<&'static str>),
    /// It could not connect or read.
    Failed(String),
}

/// The most of a configuration dump the station reads (a real one is about 10 kB).
const DUMP_MAX_BYTES: usize = 1 << 20;

/// Connects to the drone's configuration port and reads what it writes until it goes quiet (300 ms after
/// the last bytes, or the end of the stream; at most 4 s for the first), as the protocol notes advise; at
/// most [`DUMP_MAX_BYTES`] and [`LinkClient::DUMP_LIMIT`](super::client::LinkClient::DUMP_LIMIT) in all.
async fn read_config(addr: SocketAddr, tx: tokio::sync::mpsc::UnboundedSender<ConfigChannel>) {
    use tokio::io::AsyncReadExt;
    let mut stream =
        match tokio::time::timeout(Duration::from_secs(2), tokio::net::TcpStream::connect(addr))
            .await
        {
            Ok(Ok(s)) => s,
            Ok(Err(e)) => {
                let _ = tx.send(ConfigChannel::Failed(format!(
                    "cannot connect to {addr}: {e}"
                )));
                return;
            }
            Err(_) => {
                let _ = tx.send(ConfigChannel::Failed(format!(
                    "{addr} did not accept within 2 s"
                )));
                return;
            }
        };
    let _ = tx.send(ConfigChannel::Open);
    let mut text = Vec::new();
    let mut buf = [0u8; 4096];
    let start = Instant::now();
    let mut cut = None;
    loop {
        let wait = if text.is_empty() {
            Duration::from_secs(4)
        } else {
            Duration::from_millis(300)
        };
        match tokio::time::timeout(wait, stream.read(&mut buf)).await {
            Ok(Ok(0)) | Err(_) => break,
            Ok(Ok(n)) => {
                text.extend_from_slice(&buf[..n]);
                let lines = text.iter().filter(|b| **b == b'\n').count();
                let _ = tx.send(ConfigChannel::Arriving(text.len(), lines));
            }
            Ok(Err(e)) => {
                let _ = tx.send(ConfigChannel::Failed(format!("reading {addr}: {e}")));
                return;
            }
        }
        if text.len() >= DUMP_MAX_BYTES {
            text.truncate(DUMP_MAX_BYTES);
            cut = Some("at 1 MiB");
            break;
        }
        if start.elapsed() >= super::client::LinkClient::DUMP_LIMIT {
            cut = Some("after 10 s");
            break;
        }
    }
    let _ = tx.send(if text.is_empty() {
        ConfigChannel::Failed(format!("{addr} wrote nothing"))
    } else {
        ConfigChannel::Dump(String::from_utf8_lossy(&text).into_owned(), cut)
    });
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
    config: Option<tokio::sync::mpsc::UnboundedReceiver<ConfigChannel>>,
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
            config: None,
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
        if flight.link().config().config_port != self.drone.config_port {
            flight.set_config_port(self.drone.config_port);
        }
        if flight.link().station_mac().is_none() {
            flight.set_station_mac(super::mac::station_mac(self.drone.ip));
        }
        if flight.wants_config_channel() {
            let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
            tokio::spawn(read_config(self.drone.config(), tx));
            self.config = Some(rx);
        }
        while let Some(msg) = self.config.as_mut().and_then(|rx| rx.try_recv().ok()) {
            match msg {
                ConfigChannel::Open => flight.config_channel_open(now),
                ConfigChannel::Arriving(bytes, lines) => {
                    flight.config_dump_arriving(now, bytes, lines)
                }
                ConfigChannel::Dump(text, cut) => {
                    flight.handle_config_dump(now, DumpRead { text: &text, cut })
                }
                ConfigChannel::Failed(reason) => {
                    flight.config_channel_failed(now, self.drone.config_port, reason)
                }
            }
        }
        if flight.poll_timeout().is_some_and(|t| now >= t) {
            flight.handle_timeout(now);
        }
        while let Some(t) = flight.poll_transmit() {
            let (sock, dest) = match t.dest {
                Dest::At => (&self.at, self.drone.at()),
                Dest::Navdata => (&self.nav, self.drone.navdata()),
            };
            // A send error (e.g. no route yet) is a lost datagram; the failsafes handle silence.
            let _ = sock.send_to(&t.payload, dest).await;
            observer.sent(now, &t);
        }
        while let Some(mut tick) = flight.poll_tick() {
            tick.truth = truth.map(|f| f());
            observer.tick(&tick);
        }
        while let Some(sample) = flight.poll_sample() {
            observer.sample(&sample);
        }
        while let Some((_, event)) = flight.poll_event() {
            observer.event(now, flight.event_time_s(now), &event);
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
        let latest = self.now() + at_most;
        let deadline = flight.poll_timeout().map_or(latest, |t| t.min(latest));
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
    fly_with_video(flight, drone, observer, truth, None, stop).await
}

/// [`fly`], with the drone's camera read from `video` (its TCP port) on a task of its own: what it reports
/// goes to the observer between datagrams, and a camera that is silent, endless or absent changes nothing
/// else (the task reconnects by itself; the flight never waits for it).
pub async fn fly_with_video(
    flight: &mut DroneFlight,
    drone: DroneAddress,
    observer: &mut (dyn DroneObserver + Send),
    truth: Option<TruthFn<'_>>,
    video: Option<SocketAddr>,
    stop: impl Future<Output = ()>,
) -> std::io::Result<()> {
    let mut link = UdpLink::bind(drone).await?;
    let mut stop = std::pin::pin!(stop);
    let mut stopped = false;
    let video_stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    // Ended with the flight: the task sees the flag or its channel closed.
    struct StopOnDrop(std::sync::Arc<std::sync::atomic::AtomicBool>);
    impl Drop for StopOnDrop {
        fn drop(&mut self) {
            self.0.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }
    let _video_guard = StopOnDrop(video_stop.clone());
    let mut frames = video.map(|addr| {
        let (tx, rx) = tokio::sync::mpsc::channel(64);
        tokio::spawn(crate::link::video::tcp::run(addr, tx, video_stop.clone()));
        rx
    });
    loop {
        link.service(flight, observer, truth).await;
        if flight.is_done() {
            return Ok(());
        }
        // A flight with no timer armed still listens (for at most a second at a time).
        let deadline = flight
            .poll_timeout()
            .unwrap_or_else(|| link.now() + Duration::from_secs(1));
        tokio::select! {
            r = link.recv_until(deadline) => {
                if let Some((t, from, bytes)) = r {
                    flight.handle_datagram(t, from, bytes);
                }
            }
            Some(item) = async {
                match frames.as_mut() {
                    Some(rx) => rx.recv().await,
                    None => std::future::pending().await,
                }
            } => {
                observer.video(link.now(), &item);
            }
            _ = &mut stop, if !stopped => {
                stopped = true;
                let now = link.now();
                observer.event(now, flight.event_time_s(now), &FlightEvent::Interrupted);
                flight.land(now);
            }
        }
    }
}
