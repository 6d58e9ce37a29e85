//! `sim-drone`: the emulated AR.Drone behind two tokio UDP sockets (AT commands in on 5556, navdata out from
//! 5554), with the simulated Wi-Fi's faults both ways. It is driven by the same [`Drive`] round as the
//! in-process rig ([`super::inproc`]).

use std::future::Future;
use std::net::{IpAddr, SocketAddr};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::net::UdpSocket;
use tokio::time::Instant;

use super::ardrone::{Drive, EmulatedDrone, ToDrone};
use super::network::{Channel, Faults};

/// Options of `sim-drone`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimDroneOptions {
    /// Address to bind (127.0.0.1 by default).
    pub bind: IpAddr,
    /// AT port (0: ephemeral).
    pub at_port: u16,
    /// Navdata port (0: ephemeral).
    pub navdata_port: u16,
    /// Configuration port, TCP (0: ephemeral; 5559 on a drone).
    pub config_port: u16,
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
            config_port: 5559,
            faults: Faults::default(),
            seed: 1,
        }
    }
}

/// The emulated drone behind UDP sockets.
pub struct SimDroneServer {
    at: UdpSocket,
    nav: UdpSocket,
    config: tokio::net::TcpListener,
    opts: SimDroneOptions,
    /// The drone (shared: tests read its truth and can make it stop answering).
    pub drone: Arc<Mutex<EmulatedDrone>>,
}

impl SimDroneServer {
    /// Binds the two ports.
    pub async fn bind(opts: SimDroneOptions, drone: EmulatedDrone) -> std::io::Result<Self> {
        let at = UdpSocket::bind((opts.bind, opts.at_port)).await?;
        let nav = UdpSocket::bind((opts.bind, opts.navdata_port)).await?;
        let config = tokio::net::TcpListener::bind((opts.bind, opts.config_port)).await?;
        Ok(Self {
            at,
            nav,
            config,
            opts,
            drone: Arc::new(Mutex::new(drone)),
        })
    }

    /// The bound AT and navdata addresses.
    pub fn local_addrs(&self) -> std::io::Result<(SocketAddr, SocketAddr)> {
        Ok((self.at.local_addr()?, self.nav.local_addr()?))
    }

    /// The bound configuration address (TCP).
    pub fn config_addr(&self) -> std::io::Result<SocketAddr> {
        self.config.local_addr()
    }

    /// Serves until `stop` completes; `on_step` sees the drone after every physics step (for recording).
    pub async fn run(
        self,
        stop: impl Future<Output = ()>,
        mut on_step: impl FnMut(Duration, &EmulatedDrone),
    ) -> std::io::Result<()> {
        let mut drive = Drive::new(Duration::from_millis(1));
        let mut up: Channel<ToDrone> = Channel::new(
            self.opts.faults,
            self.opts.seed.wrapping_mul(3).wrapping_add(1),
        );
        let mut down: Channel<(SocketAddr, Vec<u8>)> = Channel::new(
            self.opts.faults,
            self.opts.seed.wrapping_mul(7).wrapping_add(2),
        );
        let t0 = Instant::now();
        let mut ticker = tokio::time::interval(drive.step);
        ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        let mut stop = std::pin::pin!(stop);
        let (mut b1, mut b2) = (vec![0u8; 8192], vec![0u8; 8192]);
        // The configuration channel: clients connected, and a dump asked for before any was.
        let mut clients: Vec<tokio::net::TcpStream> = Vec::new();
        let mut pending: Option<String> = None;
        loop {
            if !clients.is_empty()
                && let Some(text) = pending.take()
            {
                use tokio::io::AsyncWriteExt;
                for mut c in clients.drain(..) {
                    let _ = c.write_all(text.as_bytes()).await;
                    let _ = c.shutdown().await;
                }
            }
            tokio::select! {
                r = self.config.accept() => {
                    if let Ok((c, _)) = r {
                        clients.push(c);
                    }
                }
                r = self.at.recv_from(&mut b1) => {
                    if let Ok((n, from)) = r {
                        up.send(t0.elapsed(), ToDrone::At(from, b1[..n].to_vec()));
                    }
                }
                r = self.nav.recv_from(&mut b2) => {
                    if let Ok((n, from)) = r {
                        up.send(t0.elapsed(), ToDrone::Navdata(from, b2[..n].to_vec()));
                    }
                }
                _ = ticker.tick() => {
                    let now = t0.elapsed();
                    let out = {
                        let mut d = self.drone.lock().unwrap_or_else(|p| p.into_inner());
                        let arrived = up.deliver(now);
                        drive.round(&mut d, now, arrived, &mut on_step, &mut |to, bytes| {
                            down.send(now, (to, bytes))
                        });
                        if let Some(text) = d.take_config_dump() {
                            pending = Some(text);
                        }
                        down.deliver(now)
                    };
                    for (to, bytes) in out {
                        let _ = self.nav.send_to(&bytes, to).await;
                    }
                }
                _ = &mut stop => return Ok(()),
            }
        }
    }
}
