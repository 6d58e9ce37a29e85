//! A log replayed over real UDP sockets: the recorded drone sends each packet of its [`Schedule`] from its
//! navdata socket at the packet's time once a station has woken it (as an AR.Drone streams to whoever sent
//! the wake-up), and the station's socket hands what arrives to its [`Station`] with the arrival time. Both
//! ends run on the tokio runtime of the caller, over loopback.
//!
//! `speed` runs the log faster than it was flown: the drone sends at `t / speed` of wall time, and the
//! station's clock is its wall time times `speed`, so the link sees the log's own time scale (with the
//! sockets' jitter scaled up by as much).

use std::net::SocketAddr;
use std::time::Duration;

use tokio::net::UdpSocket;
use tokio::time::Instant;

use super::log::FlightLog;
use super::{Replay, ReplayOptions, Schedule, Station};
use crate::link::client::WAKE_UP;

/// How long the station listens after the last packet was due before the replay ends, wall time.
pub const TAIL: Duration = Duration::from_millis(500);

/// How long the drone waits for a station's wake-up, wall time.
pub const WAKE_TIMEOUT: Duration = Duration::from_secs(5);

/// Serves `schedule` from `sock` to the first address that sends it a datagram; returns the packets sent.
async fn serve(sock: UdpSocket, schedule: Schedule, speed: f64) -> std::io::Result<usize> {
    let mut buf = [0u8; 64];
    let (_, station) = tokio::time::timeout(WAKE_TIMEOUT, sock.recv_from(&mut buf))
        .await
        .map_err(|_| {
            std::io::Error::new(
                std::io::ErrorKind::TimedOut,
                "no station woke the replayed drone",
            )
        })??;
    let start = Instant::now();
    for (t, bytes, lost) in &schedule.packets {
        tokio::time::sleep_until(start + t.div_f64(speed)).await;
        if !lost {
            // A send error is a lost datagram, as on Wi-Fi.
            let _ = sock.send_to(bytes, station).await;
        }
    }
    Ok(schedule.packets.len())
}

/// Replays `log` over UDP on loopback, `speed` times faster than it was flown (1: in real time).
pub async fn replay_udp(
    log: &FlightLog,
    opts: &ReplayOptions,
    speed: f64,
) -> std::io::Result<Replay> {
    let speed = if speed.is_finite() && speed > 0.0 {
        speed
    } else {
        1.0
    };
    let schedule = Schedule::of(log, opts);
    let end = schedule
        .packets
        .last()
        .map_or(Duration::ZERO, |p| p.0)
        .div_f64(speed);
    let drone_sock = UdpSocket::bind((std::net::Ipv4Addr::LOCALHOST, 0)).await?;
    let drone: SocketAddr = drone_sock.local_addr()?;
    let sock = UdpSocket::bind((std::net::Ipv4Addr::LOCALHOST, 0)).await?;
    let server = tokio::spawn(serve(drone_sock, schedule, speed));
    let mut station = Station::new(opts.full, drone);
    sock.send_to(&WAKE_UP, drone).await?;
    let t0 = Instant::now();
    let mut buf = vec![0u8; 8192];
    loop {
        let deadline = t0 + end + TAIL;
        let got = tokio::select! {
            r = sock.recv_from(&mut buf) => Some(r),
            _ = tokio::time::sleep_until(deadline) => None,
        };
        match got {
            Some(Ok((n, from))) => {
                let now = t0.elapsed().mul_f64(speed);
                station.handle(now, from, &buf[..n]);
            }
            // An ICMP error surfaces as a receive error on some systems: as good as silence.
            Some(Err(_)) => {}
            None => break,
        }
    }
    let sent = match server.await {
        Ok(r) => r?,
        Err(e) => return Err(std::io::Error::other(e.to_string())),
    };
    Ok(station.finish(sent))
}
