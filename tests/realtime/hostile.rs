//! A drone that misbehaves on purpose, on real UDP loopback: the emulated drone (`SimDrone`) behind a proxy
//! that rewrites, injects or floods navdata on its way to `pvtol-station fly --drone`, and records every AT
//! command the station sends. Each scenario flies `missions/hover.toml` (the drone's take-off, a 10 s hold,
//! its landing), or a short 3-D mission (a quarter turn and a leg), in a process of its own; the scenarios
//! run side by side.

use crate::common;
use crate::sim_drone::SimDrone;
use common::*;

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use pvtol_station::link::at::{self, AtCommand};
use pvtol_station::link::navdata::{self, Navdata, StateBit};

/// Rewrites one navdata packet at `t` seconds after the first: the packets to send instead (none drops it).
type Mutator = Box<dyn FnMut(f64, Navdata) -> Vec<Navdata> + Send>;

/// What the proxy saw the station send, with the time since the first navdata, s.
#[derive(Default)]
struct Seen {
    at: Vec<(f64, AtCommand)>,
    station: Option<SocketAddr>,
}

/// The proxy between the station and the emulated drone.
struct Proxy {
    at_port: u16,
    navdata_port: u16,
    seen: Arc<Mutex<Seen>>,
    stop: Arc<AtomicBool>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

fn socket() -> UdpSocket {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
    s
}

impl Proxy {
    fn start(sim: &SimDrone, mut mutate: Mutator) -> Self {
        let (at_in, nav_in, nav_out) = (socket(), socket(), socket());
        let sim_at: SocketAddr = ([127, 0, 0, 1], sim.at_port).into();
        let sim_nav: SocketAddr = ([127, 0, 0, 1], sim.navdata_port).into();
        let seen = Arc::new(Mutex::new(Seen::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let first: Arc<Mutex<Option<Instant>>> = Arc::default();
        let since_first = {
            let first = first.clone();
            move || {
                first
                    .lock()
                    .unwrap()
                    .map_or(0.0, |f| f.elapsed().as_secs_f64())
            }
        };
        let (at_port, navdata_port) = (
            at_in.local_addr().unwrap().port(),
            nav_in.local_addr().unwrap().port(),
        );
        let mut threads = Vec::new();
        // AT: recorded, then forwarded to the drone.
        {
            let (seen, stop, since_first) = (seen.clone(), stop.clone(), since_first.clone());
            threads.push(std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                while !stop.load(Ordering::Relaxed) {
                    if let Ok((n, _)) = at_in.recv_from(&mut buf) {
                        let t = since_first();
                        let mut s = seen.lock().unwrap();
                        for c in at::decode_datagram(&buf[..n]).into_iter().flatten() {
                            s.at.push((t, c.1));
                        }
                        drop(s);
                        let _ = at_in.send_to(&buf[..n], sim_at);
                    }
                }
            }));
        }
        // Navdata requests from the station, forwarded to the drone.
        let nav_back = nav_in.try_clone().unwrap();
        {
            let (seen, stop, nav_out) = (seen.clone(), stop.clone(), nav_out.try_clone().unwrap());
            threads.push(std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                while !stop.load(Ordering::Relaxed) {
                    if let Ok((n, from)) = nav_in.recv_from(&mut buf) {
                        seen.lock().unwrap().station = Some(from);
                        let _ = nav_out.send_to(&buf[..n], sim_nav);
                    }
                }
            }));
        }
        // Navdata from the drone, rewritten on its way to the station.
        {
            let (seen, stop) = (seen.clone(), stop.clone());
            threads.push(std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                while !stop.load(Ordering::Relaxed) {
                    let Ok((n, _)) = nav_out.recv_from(&mut buf) else {
                        continue;
                    };
                    first.lock().unwrap().get_or_insert_with(Instant::now);
                    let Some(station) = seen.lock().unwrap().station else {
                        continue;
                    };
                    let Ok(nd) = navdata::parse(&buf[..n]) else {
                        let _ = nav_back.send_to(&buf[..n], station);
                        continue;
                    };
                    for p in mutate(since_first(), nd) {
                        let _ = nav_back.send_to(&navdata::encode(&p), station);
                    }
                }
            }));
        }
        Self {
            at_port,
            navdata_port,
            seen,
            stop,
            threads,
        }
    }

    /// The station's navdata address, once it has asked for navdata.
    fn station(&self) -> Option<SocketAddr> {
        self.seen.lock().unwrap().station
    }
}

impl Drop for Proxy {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// What a scenario's flight reported.
struct Outcome {
    exit: Option<i32>,
    report: serde_json::Value,
    stderr: String,
    at: Vec<(f64, AtCommand)>,
    rss_kib: Vec<(f64, u64)>,
}

impl Outcome {
    fn events(&self) -> Vec<(String, String)> {
        self.report["events"]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|e| {
                        (
                            e["event"].as_str().unwrap_or_default().to_owned(),
                            e["text"].as_str().unwrap_or_default().to_owned(),
                        )
                    })
                    .collect()
            })
            .unwrap_or_default()
    }

    /// PCMDs sent after `t` s, as (time, progressive?).
    fn pcmds_after(&self, t: f64) -> Vec<(f64, bool)> {
        self.at
            .iter()
            .filter(|(at, _)| *at > t)
            .filter_map(|(at, c)| match c {
                AtCommand::Pcmd(p) => Some((*at, p.flag == 1)),
                _ => None,
            })
            .collect()
    }

    fn describe(&self) -> String {
        format!(
            "exit {:?}\nstderr: {}\nevents: {:#?}",
            self.exit,
            self.stderr,
            self.events()
        )
    }
}

fn rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Flies hover.toml through a proxy applying `mutate`; `also` runs beside the flight with the proxy (for a
/// flood); the station's resident memory is sampled every half second.
fn fly(mutate: Mutator, also: impl FnOnce(&Proxy) + Send) -> Outcome {
    fly_mission("missions/hover.toml", mutate, also)
}

/// [`fly`] with the mission `mission`.
fn fly_mission(mission: &str, mutate: Mutator, also: impl FnOnce(&Proxy) + Send) -> Outcome {
    let sim = SimDrone::start();
    let proxy = Proxy::start(&sim, mutate);
    let mut child = bin()
        .args([
            "fly",
            mission,
            "--drone",
            "127.0.0.1",
            "--json",
            "--at-port",
            &proxy.at_port.to_string(),
            "--navdata-port",
            &proxy.navdata_port.to_string(),
            // The configuration channel (TCP) goes to the drone directly: the proxy handles datagrams.
            "--config-port",
            &sim.config_port.to_string(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let done = AtomicBool::new(false);
    let mut rss = Vec::new();
    std::thread::scope(|s| {
        s.spawn(|| also(&proxy));
        let started = Instant::now();
        while !done.load(Ordering::Relaxed) && started.elapsed() < Duration::from_secs(60) {
            match rss_kib(pid) {
                Some(k) => rss.push((started.elapsed().as_secs_f64(), k)),
                None => done.store(true, Ordering::Relaxed),
            }
            if child.try_wait().ok().flatten().is_some() {
                done.store(true, Ordering::Relaxed);
            }
            std::thread::sleep(Duration::from_millis(500));
        }
    });
    let out = child.wait_with_output().unwrap();
    let at = std::mem::take(&mut proxy.seen.lock().unwrap().at);
    Outcome {
        exit: out.status.code(),
        report: serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        at,
        rss_kib: rss,
    }
}

/// Rewrites the first packet at or after `at_s` with `f`, once.
fn once(at_s: f64, f: impl Fn(&mut Navdata) + Send + 'static) -> Mutator {
    let mut done = false;
    Box::new(move |t, mut nd| {
        if !done && t >= at_s && nd.demo.is_some() {
            done = true;
            f(&mut nd);
        }
        vec![nd]
    })
}

fn assert_flew_the_hold(o: &Outcome) {
    assert_eq!(o.exit, Some(0), "{}", o.describe());
    let ticks = o.report["ticks"].as_u64().unwrap_or(0);
    assert!(
        crate::support::ticks_match_json(ticks, 10.0, &o.report),
        "{ticks} ticks\n{}",
        o.describe()
    );
    let rms = o.report["rms_position_error_m"].as_f64();
    assert!(rms.is_some_and(|r| r.is_finite() && r < 0.05), "{rms:?}");
    assert_eq!(o.report["ticks_without_estimate"].as_u64(), Some(0));
}

/// Active PCMDs (flag 1) soon after `t` s: the next one goes out within a control period (5 ms) of the next
/// fresh packet, so within 100 ms at the demo stream's 15 Hz.
fn assert_active_after(o: &Outcome, t: f64) {
    let active = o.pcmds_after(t).into_iter().find(|(_, a)| *a);
    assert!(
        active.is_some_and(|(at, _)| at - t < 0.1),
        "first active PCMD after {t} s: {active:?}\n{}",
        o.describe()
    );
    // And the hold went on under the controller: not one hover command (flag 0) in the second around it.
    let around: Vec<_> = o
        .pcmds_after(t - 0.5)
        .into_iter()
        .filter(|(at, _)| *at < t + 1.0)
        .collect();
    assert!(
        around.len() > 30 && around.iter().all(|(_, a)| *a),
        "{} PCMDs, hover at {:?}",
        around.len(),
        around.iter().filter(|(_, a)| !*a).collect::<Vec<_>>()
    );
}

#[test]
fn misbehaving_navdata_never_takes_over_the_flight() {
    std::thread::scope(|s| {
        // One NaN body velocity, then one infinite pitch, mid-hold.
        let nan = s.spawn(|| {
            let mut m1 = once(6.0, |nd| {
                if let Some(d) = &mut nd.demo {
                    d.vx_mmps = f32::NAN;
                }
            });
            let mut m2 = once(7.0, |nd| {
                if let Some(d) = &mut nd.demo {
                    d.theta_mdeg = f32::INFINITY;
                }
            });
            fly(
                Box::new(move |t, nd| {
                    let nd = m1(t, nd).pop().unwrap();
                    m2(t, nd)
                }),
                |_| {},
            )
        });
        // Yaw NaN in the first packets.
        let psi = s.spawn(|| {
            fly(
                Box::new(|t, mut nd| {
                    if t < 0.3
                        && let Some(d) = &mut nd.demo
                    {
                        d.psi_mdeg = f32::NAN;
                    }
                    vec![nd]
                }),
                |_| {},
            )
        });
        // One packet far ahead in sequence.
        let ahead = s.spawn(|| {
            fly(
                Box::new({
                    let mut sent = false;
                    move |t, nd| {
                        let mut out = vec![nd.clone()];
                        if !sent && t >= 6.0 {
                            sent = true;
                            let mut far = nd;
                            far.sequence = u32::MAX;
                            out.push(far);
                        }
                        out
                    }
                }),
                |_| {},
            )
        });
        // Replays of a packet stamped sequence 1 that claims 3 m, at 15 Hz for 5 s.
        let replay = s.spawn(|| {
            fly(
                Box::new({
                    let mut last = 0.0;
                    move |t, nd| {
                        let mut out = vec![nd.clone()];
                        if (5.0..10.0).contains(&t) && t - last >= 1.0 / 15.0 {
                            last = t;
                            let mut fake = nd;
                            fake.sequence = 1;
                            if let Some(d) = &mut fake.demo {
                                d.altitude_mm = 3000;
                            }
                            out.push(fake);
                        }
                        out
                    }
                }),
                |_| {},
            )
        });
        let nan = nan.join().unwrap();
        assert_flew_the_hold(&nan);
        let t_nan = 6.0;
        assert_active_after(&nan, t_nan + 0.1);
        assert_active_after(&nan, 7.1);
        let events = nan.events();
        assert!(
            events.iter().any(|(k, t)| k == "dropped"
                && t.contains("implausible navdata")
                && t.contains("vx_mmps is not finite")),
            "{events:?}"
        );
        let psi = psi.join().unwrap();
        assert_flew_the_hold(&psi);
        assert!(
            psi.pcmds_after(0.0).iter().filter(|(_, a)| *a).count() > 200,
            "{}",
            psi.describe()
        );
        let ahead = ahead.join().unwrap();
        assert_flew_the_hold(&ahead);
        assert_active_after(&ahead, 6.5);
        let replay = replay.join().unwrap();
        assert_flew_the_hold(&replay);
        // Every replay was dropped: the estimate never saw 3 m. The largest error of the hold is within a
        // centimetre of the flight with one stray packet (which moved nothing).
        let max = replay.report["max_position_error_m"].as_f64().unwrap();
        let baseline = ahead.report["max_position_error_m"].as_f64().unwrap();
        assert!(
            max < baseline + 0.01,
            "max error {max} m vs {baseline} m\n{}",
            replay.describe()
        );
        let events = replay.events();
        assert!(
            events
                .iter()
                .any(|(k, t)| k == "dropped" && t.contains("not newer than the last")),
            "{events:?}"
        );
    });
}

#[test]
fn the_drones_emergency_ends_the_flight_and_floods_stay_bounded() {
    std::thread::scope(|s| {
        // The emergency bit from 6 s on, while the control state still says flying.
        let emergency = s.spawn(|| {
            fly(
                Box::new(|t, mut nd| {
                    if t >= 6.0 {
                        nd.state.set(StateBit::Emergency, true);
                    }
                    vec![nd]
                }),
                |_| {},
            )
        });
        // 5000 strangers' datagrams a second for 5 s, valid navdata from another port.
        let flood = s.spawn(|| {
            fly(Box::new(|_, nd| vec![nd]), |proxy| {
                let started = Instant::now();
                while proxy.station().is_none() && started.elapsed() < Duration::from_secs(10) {
                    std::thread::sleep(Duration::from_millis(10));
                }
                let Some(station) = proxy.station() else {
                    return;
                };
                std::thread::sleep(Duration::from_secs(4));
                let stranger = UdpSocket::bind("127.0.0.1:0").unwrap();
                let packet = navdata::encode(&Navdata {
                    header: navdata::HEADER,
                    sequence: 7,
                    demo: Some(Default::default()),
                    ..Default::default()
                });
                let t0 = Instant::now();
                let mut sent = 0u64;
                while t0.elapsed() < Duration::from_secs(5) {
                    let due = (t0.elapsed().as_secs_f64() * 5000.0) as u64;
                    while sent < due {
                        let _ = stranger.send_to(&packet, station);
                        sent += 1;
                    }
                    std::thread::sleep(Duration::from_millis(1));
                }
                eprintln!("flood: {sent} datagrams in 5 s");
            })
        });
        let emergency = emergency.join().unwrap();
        assert_eq!(emergency.exit, Some(1), "{}", emergency.describe());
        assert!(
            emergency
                .stderr
                .contains("the drone reported an emergency in flight (state bit 31: motors off)"),
            "{}",
            emergency.describe()
        );
        // No take-off REF once the emergency was seen (allowing 100 ms for packets in flight).
        let takeoffs_after: Vec<_> = emergency
            .at
            .iter()
            .filter(|(t, c)| *t > 6.1 && *c == AtCommand::takeoff())
            .collect();
        assert!(takeoffs_after.is_empty(), "{takeoffs_after:?}");
        assert!(
            emergency
                .at
                .iter()
                .any(|(t, c)| *t > 6.0 && *c == AtCommand::land())
        );
        let flood = flood.join().unwrap();
        assert_flew_the_hold(&flood);
        let events = flood.events();
        assert!(events.len() < 40, "{} events: {events:#?}", events.len());
        let reports: Vec<_> = events.iter().filter(|(k, _)| k == "dropped").collect();
        assert!(
            reports.iter().any(|(_, t)| t.contains("(not the drone)")),
            "{events:?}"
        );
        // Resident memory during the flood stays within 1 MB of what it was before it.
        let before = flood
            .rss_kib
            .iter()
            .filter(|(t, _)| (3.0..4.0).contains(t))
            .map(|(_, k)| *k)
            .max()
            .unwrap();
        let during = flood
            .rss_kib
            .iter()
            .filter(|(t, _)| (4.5..10.5).contains(t))
            .map(|(_, k)| *k)
            .max()
            .unwrap();
        eprintln!("flood: resident memory {before} KiB before, at most {during} KiB during");
        assert!(during <= before + 1024, "{before} -> {during} KiB");
    });
}

/// A short 3-D mission: a quarter turn towards +y (ALIGN), a 1 m leg along it (TRANSLATE), a hold.
const TURN_AND_LEG: &str = "name = \"turn and leg\"\n[switching]\n[[segment]]\nkind = \"waypoints\"\n\
    transition_s = 4.0\npoints = [{ x = 0.0, y = 0.0, z = 1.0, hold_s = 3.0 }, \
    { x = 0.0, y = 1.0, z = 1.0, hold_s = 3.0 }]\n";

#[test]
fn a_3d_flight_drops_heading_jumps_and_non_finite_headings_and_flies_its_leg_once() {
    let dir = common::scratch("hostile-3d");
    let mission = dir.join("turn.toml");
    std::fs::write(&mission, TURN_AND_LEG).unwrap();
    let mission = mission.display().to_string();
    std::thread::scope(|s| {
        // A single packet's heading 90 deg off, every 1.5 s from 3 s on (in the take-off, the turn, the leg
        // and the hold), alternately either way; one packet's heading NaN at 8 s.
        let spikes = s.spawn(|| {
            let (mut next, mut sign, mut nan_sent) = (3.0, 1.0f32, false);
            fly_mission(
                &mission,
                Box::new(move |t, mut nd| {
                    if let Some(d) = &mut nd.demo {
                        if t >= next {
                            next += 1.5;
                            sign = -sign;
                            d.psi_mdeg = (d.psi_mdeg + sign * 90_000.0 + 180_000.0)
                                .rem_euclid(360_000.0)
                                - 180_000.0;
                        } else if t >= 8.0 && !nan_sent {
                            nan_sent = true;
                            d.psi_mdeg = f32::NAN;
                        }
                    }
                    vec![nd]
                }),
                |_| {},
            )
        });
        let o = spikes.join().unwrap();
        assert_eq!(o.exit, Some(0), "{}", o.describe());
        let r = &o.report;
        // Every point reached; the leg aligned once and was never re-aligned by a packet's heading.
        assert_eq!(r["points_missed"].as_u64(), Some(0), "{}", o.describe());
        assert_eq!(r["realignments"].as_u64(), Some(0), "{}", o.describe());
        assert!(
            r["max_heading_error_deg"]
                .as_f64()
                .is_some_and(|e| e < 10.0),
            "{}",
            o.describe()
        );
        let events = o.events();
        let switches = events.iter().filter(|(k, _)| k == "mode_switched").count();
        assert!(switches <= 2, "{switches} mode switches\n{}", o.describe());
        assert!(
            events
                .iter()
                .any(|(k, t)| k == "dropped" && t.contains("psi jumped from")),
            "{events:?}"
        );
        assert!(
            events
                .iter()
                .any(|(k, t)| k == "dropped" && t.contains("psi_mdeg is not finite")),
            "{events:?}"
        );
        // No jump was taken for the drone's own: none lasted three packets.
        assert!(
            !events.iter().any(|(k, _)| k == "heading_jump"),
            "{events:?}"
        );
        assert_eq!(r["ticks_without_estimate"].as_u64(), Some(0));
    });
    let _ = std::fs::remove_dir_all(&dir);
}
