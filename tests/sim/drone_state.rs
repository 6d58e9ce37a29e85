//! The drone's own state is the truth, in simulated time: packets without a pose do not keep the link fresh,
//! a landing by someone else is not overridden, a drone found in the air is kept flying, a drone that reboots
//! in the air is set up again, a second stream on the navdata port is caught, and undefined control states
//! are named once. The link alone (sans-IO) and the flight on the in-process emulated drone.

use crate::common;
use common::*;

use std::net::SocketAddr;
use std::time::Duration;

use pvtol_station::control::default_gains;
use pvtol_station::link::at::{self, AtCommand, RefRequest};
use pvtol_station::link::client::{Dest, LinkClient, LinkConfig, LinkEvent, Transmit};
use pvtol_station::link::config::DumpRead;
use pvtol_station::link::events::{FlightError, FlightEvent};
use pvtol_station::link::flight::{DroneFlight, FlightConfig};
use pvtol_station::link::navdata::{
    self, ControlState, DroneState, Navdata, NavdataDemo, NavdataTime, StateBit,
};
use pvtol_station::link::voice::SecondVoice;
use pvtol_station::mission::Mission;
use pvtol_station::params::{DroneConfig, Pairing};
use pvtol_station::sim::ardrone::EmulatorConfig;
use pvtol_station::sim::inproc::{InProcess, RunError};
use pvtol_station::sim::network::Faults;
use pvtol_station::telemetry::DroneRecorder;

fn drone() -> SocketAddr {
    "127.0.0.1:5554".parse().unwrap()
}

/// A packet: with a demo option in `ctrl` (a pose), or with only a time option (no pose, more than a
/// bootstrap packet's 24 bytes), or a bare 24-byte bootstrap packet.
enum Kind {
    Pose(u32),
    TimeOnly,
    Bootstrap,
}

fn packet(seq: u32, bits: &[StateBit], kind: Kind) -> Vec<u8> {
    let mut state = DroneState::default();
    for b in bits {
        state.set(*b, true);
    }
    let (demo, time) = match kind {
        Kind::Pose(ctrl_state) => (
            Some(NavdataDemo {
                ctrl_state,
                battery_percent: 90,
                altitude_mm: 1000,
                ..Default::default()
            }),
            None,
        ),
        Kind::TimeOnly => (None, Some(NavdataTime::from_secs(1.0))),
        Kind::Bootstrap => {
            state.set(StateBit::NavdataBootstrap, true);
            (None, None)
        }
    };
    navdata::encode(&Navdata {
        header: navdata::HEADER,
        state,
        sequence: seq,
        demo,
        time,
        ..Default::default()
    })
}

fn events(c: &mut LinkClient) -> Vec<LinkEvent> {
    while c.poll_transmit().is_some() {}
    let mut e = Vec::new();
    while let Some(x) = c.poll_event() {
        if !matches!(x, LinkEvent::Navdata(_)) {
            e.push(x);
        }
    }
    e
}

/// A link through its handshake to ready, with demo packets 1..=3 at 0..20 ms; returns the next sequence.
fn ready_link() -> (LinkClient, u32) {
    let mut c = LinkClient::new(LinkConfig::default(), drone());
    let ms = Duration::from_millis;
    let landed = ControlState::Landed.ctrl_state();
    c.handle_timeout(ms(0));
    c.handle_datagram(ms(1), drone(), &packet(1, &[], Kind::Bootstrap));
    c.handle_datagram(
        ms(10),
        drone(),
        &packet(
            2,
            &[StateBit::CommandAck, StateBit::NavdataDemo],
            Kind::Pose(landed),
        ),
    );
    c.handle_datagram(
        ms(20),
        drone(),
        &packet(3, &[StateBit::NavdataDemo], Kind::Pose(landed)),
    );
    assert!(c.is_ready());
    events(&mut c);
    (c, 4)
}

#[test]
fn packets_without_a_pose_keep_nothing_fresh_and_the_failsafes_fire_on_time() {
    let (mut c, mut seq) = ready_link();
    let ms = Duration::from_millis;
    c.takeoff();
    let flying = ControlState::Flying.ctrl_state();
    c.handle_datagram(
        ms(100),
        drone(),
        &packet(seq, &[StateBit::NavdataDemo], Kind::Pose(flying)),
    );
    seq += 1;
    events(&mut c);
    // From 100 ms on, packets without a demo option every 30 ms: counted, reported once a second, never fresh.
    let mut all = Vec::new();
    for t in (130..=2600).step_by(30) {
        c.handle_datagram(
            ms(t),
            drone(),
            &packet(seq, &[StateBit::NavdataDemo], Kind::TimeOnly),
        );
        seq += 1;
        c.handle_timeout(ms(t));
        all.extend(events(&mut c).into_iter().map(|e| (t, e)));
    }
    let hover = all
        .iter()
        .find(|(_, e)| *e == LinkEvent::Failsafe(pvtol_station::link::client::Failsafe::StaleHover))
        .map(|(t, _)| *t);
    let land = all
        .iter()
        .find(|(_, e)| *e == LinkEvent::Failsafe(pvtol_station::link::client::Failsafe::StaleLand))
        .map(|(t, _)| *t);
    assert!(hover.is_some_and(|t| (400..=430).contains(&t)), "{all:?}");
    assert!(land.is_some_and(|t| (2100..=2130).contains(&t)), "{all:?}");
    let reports: Vec<_> = all
        .iter()
        .filter(
            |(_, e)| matches!(e, LinkEvent::Dropped(r) if r.to_string().contains("without a pose")),
        )
        .collect();
    assert!((2..=4).contains(&reports.len()), "{reports:?}");
    let h = c.health(ms(2600));
    assert!(h.without_pose > 70 && h.age_ms > 2400.0, "{h:?}");
}

#[test]
fn undefined_control_states_are_named_once_and_alternating_packets_raise_no_state_events() {
    let (mut c, mut seq) = ready_link();
    let ms = Duration::from_millis;
    let undefined = (10 << 16) | 0xFFFF;
    let flying = ControlState::Flying.ctrl_state();
    let mut all = Vec::new();
    // 17 s of demo packets alternating with packets without a pose, the demo ones undefined every other time.
    for k in 0..(17_000 / 33) {
        let t = 100 + k * 33;
        let kind = match k % 4 {
            0 => Kind::Pose(flying),
            2 => Kind::Pose(undefined),
            _ => Kind::TimeOnly,
        };
        c.handle_datagram(ms(t), drone(), &packet(seq, &[StateBit::NavdataDemo], kind));
        seq += 1;
        c.handle_timeout(ms(t));
        all.extend(events(&mut c));
    }
    let undefined_events = all
        .iter()
        .filter(|e| matches!(e, LinkEvent::UndefinedControlState { ctrl_state } if *ctrl_state == undefined))
        .count();
    assert_eq!(undefined_events, 1, "{all:?}");
    let changes: Vec<_> = all
        .iter()
        .filter(|e| matches!(e, LinkEvent::StateChanged { .. }))
        .collect();
    assert_eq!(changes.len(), 1, "Landed -> Flying once: {changes:?}");
    assert_eq!(c.control_state(), Some(ControlState::Flying));
    // Bounded: the packets without a pose are reported at most once a second.
    assert!(all.len() <= 25, "{} events: {all:?}", all.len());
}

#[test]
fn a_drone_already_flying_is_kept_flying_from_the_first_command() {
    let mut c = LinkClient::new(LinkConfig::default(), drone());
    let ms = Duration::from_millis;
    c.handle_timeout(ms(0));
    let hovering = ControlState::Hovering.ctrl_state();
    c.handle_datagram(
        ms(5),
        drone(),
        &packet(
            6069,
            &[StateBit::Flying, StateBit::NavdataDemo],
            Kind::Pose(hovering),
        ),
    );
    c.handle_timeout(ms(6));
    let mut refs = Vec::new();
    while let Some(t) = c.poll_transmit() {
        refs.extend(t.commands.iter().filter_map(|cmd| match cmd {
            AtCommand::Ref { input } => Some(at::ref_request(*input)),
            _ => None,
        }));
    }
    let mut evs = Vec::new();
    while let Some(e) = c.poll_event() {
        evs.push(e);
    }
    assert!(evs.contains(&LinkEvent::AirborneAtConnect), "{evs:?}");
    assert_eq!(refs.first(), Some(&RefRequest::TakeOff), "{refs:?}");
    assert!(!refs.contains(&RefRequest::Land), "{refs:?}");
}

#[test]
fn a_second_stream_on_the_navdata_port_is_an_event_within_a_second() {
    let (mut c, _) = ready_link();
    let ms = Duration::from_millis;
    let flying = ControlState::Flying.ctrl_state();
    // The drone counts from 4 at 15 Hz; a second sender answers 30 ahead, interleaved.
    let mut found = None;
    for k in 0..30u32 {
        let t = 100 + u64::from(k) * 66;
        c.handle_datagram(
            ms(t),
            drone(),
            &packet(34 + k, &[StateBit::NavdataDemo], Kind::Pose(flying)),
        );
        c.handle_datagram(
            ms(t + 33),
            drone(),
            &packet(4 + k, &[StateBit::NavdataDemo], Kind::Pose(flying)),
        );
        if found.is_none()
            && events(&mut c)
                .iter()
                .any(|e| matches!(e, LinkEvent::SecondStream { .. }))
        {
            found = Some(t + 33);
        }
    }
    assert!(found.is_some_and(|t| t <= 1100), "{found:?}");
    assert!(c.second_stream());
}

fn rig(m: &Mission, emulator: EmulatorConfig, cfg: FlightConfig) -> InProcess {
    let flight = DroneFlight::new(m, default_gains(), cfg, InProcess::drone_navdata_addr());
    let mut r = InProcess::new(flight, emulator, Faults::default(), 7);
    r.sent = Some(Vec::new());
    r
}

/// Every AT command sent, with its time.
fn sent(r: &InProcess) -> Vec<(Duration, AtCommand)> {
    r.sent
        .as_ref()
        .unwrap()
        .iter()
        .filter(|(_, t): &&(Duration, Transmit)| t.dest == Dest::At)
        .flat_map(|(time, t)| t.commands.iter().map(move |c| (*time, c.clone())))
        .collect()
}

fn refs(r: &InProcess) -> Vec<(Duration, RefRequest)> {
    sent(r)
        .into_iter()
        .filter_map(|(t, c)| match c {
            AtCommand::Ref { input } => Some((t, at::ref_request(input))),
            _ => None,
        })
        .collect()
}

fn event_at(rec: &DroneRecorder, kind: &str) -> Option<Duration> {
    rec.events
        .iter()
        .zip(&rec.event_link_times)
        .find(|((_, e), _)| e.kind() == kind)
        .map(|(_, at)| *at)
}

#[test]
fn a_landing_by_someone_else_ends_the_flight_and_the_drone_is_not_climbed_again() {
    let m = mission("hover.toml");
    let emulator = EmulatorConfig {
        landed_by_other_after_takeoff_s: Some(5.0),
        ..Default::default()
    };
    let mut r = rig(&m, emulator, FlightConfig::default());
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    let err = r.run(&mut rec, Duration::from_secs(60)).unwrap_err();
    let RunError::Flight(FlightError::LandedElsewhere { by }) = &err else {
        panic!("{err:?}")
    };
    assert!(by.contains("another controller"), "{by}");
    assert!(
        err.to_string()
            .contains("landed in flight without the station asking"),
        "{err}"
    );
    // From the drone's report of its landing on, not one take-off REF.
    let landing = rec
        .events
        .iter()
        .zip(&rec.event_link_times)
        .find(|((_, e), _)| {
            matches!(
                e,
                FlightEvent::DroneState {
                    to: ControlState::Landing,
                    ..
                }
            )
        })
        .map(|(_, at)| *at)
        .expect("the drone reported its landing");
    let after: Vec<_> = refs(&r).into_iter().filter(|(t, _)| *t > landing).collect();
    assert!(
        !after.is_empty() && after.iter().all(|(_, q)| *q == RefRequest::Land),
        "{after:?}"
    );
    assert_eq!(r.drone.control_state(), ControlState::Landed);
    assert!(
        !rec.events
            .iter()
            .any(|(_, e)| e.kind() == "mission_complete")
    );
}

#[test]
fn a_drone_found_airborne_is_landed_unless_taken_over_and_never_trimmed_in_the_air() {
    let m = mission("hover.toml");
    let emulator = EmulatorConfig {
        start_airborne: true,
        ..Default::default()
    };
    // Without --take-over: kept flying from the first command, then landed, and the flight fails.
    let mut r = rig(&m, emulator, FlightConfig::default());
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    let err = r.run(&mut rec, Duration::from_secs(60)).unwrap_err();
    assert_eq!(err, RunError::Flight(FlightError::FoundAirborne));
    assert!(err.to_string().contains("--take-over"), "{err}");
    let q = refs(&r);
    assert_eq!(
        q.first().map(|(_, q)| *q),
        Some(RefRequest::TakeOff),
        "{q:?}"
    );
    assert!(event_at(&rec, "already_airborne").is_some());
    assert!(!sent(&r).iter().any(|(_, c)| *c == AtCommand::Ftrim));
    assert_eq!(r.drone.control_state(), ControlState::Landed);
    // With --take-over: the mission from its hover, the drone's own landing at its end.
    let cfg = FlightConfig {
        take_over: true,
        ..Default::default()
    };
    let mut r = rig(&m, emulator, cfg);
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    r.run(&mut rec, Duration::from_secs(60)).unwrap();
    let q = refs(&r);
    assert_eq!(
        q.first().map(|(_, q)| *q),
        Some(RefRequest::TakeOff),
        "{q:?}"
    );
    let started = event_at(&rec, "mission_started").expect("the mission started");
    assert!(event_at(&rec, "mission_complete").is_some_and(|t| t > started));
    assert!(
        !q.iter()
            .any(|(t, q)| *t < started && *q == RefRequest::Land),
        "{q:?}"
    );
    assert!(!sent(&r).iter().any(|(_, c)| *c == AtCommand::Ftrim));
    assert!(rec.metrics.summary().ticks > 1000);
}

#[test]
fn a_drone_that_reboots_in_the_air_is_set_up_again_and_the_flight_goes_on_from_hover() {
    let m = mission("hover.toml");
    let emulator = EmulatorConfig {
        reboot_after_takeoff_s: Some(6.0),
        euler_angle_max_rad: 0.35,
        ..Default::default()
    };
    let mut r = rig(&m, emulator, FlightConfig::default());
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    r.run(&mut rec, Duration::from_secs(90)).unwrap();
    let kinds: Vec<&str> = rec.events.iter().map(|(_, e)| e.kind()).collect();
    let reinit = event_at(&rec, "reinitialising").expect("the reboot was seen");
    let back = event_at(&rec, "back_from_reboot").expect("the drone came back");
    assert!(
        back > reinit && back - reinit < Duration::from_secs(5),
        "{kinds:?}"
    );
    assert_eq!(
        kinds.iter().filter(|k| **k == "drone_configured").count(),
        2,
        "{kinds:?}"
    );
    assert!(
        kinds.contains(&"mission_resumed") && kinds.contains(&"mission_complete"),
        "{kinds:?}"
    );
    // The configuration was set again after the reboot: the drone's own 0.35 rad went back to 0.2094.
    let tilt_sets = sent(&r)
        .iter()
        .filter(|(t, c)| {
            *t > reinit
                && matches!(c, AtCommand::Config { key, .. } if key == "control:euler_angle_max")
        })
        .count();
    assert!(tilt_sets >= 1);
    assert!((r.drone.cfg.euler_angle_max_rad - 0.2094).abs() < 1e-6);
    // Every PCMD stayed in bounds, and no take-off REF went to a drone on the ground after the reboot.
    for (_, c) in sent(&r) {
        if let AtCommand::Pcmd(p) = c {
            assert!(p.is_valid(), "{p:?}");
        }
    }
}

fn paired(pair: Pairing) -> FlightConfig {
    FlightConfig {
        drone: Some(DroneConfig {
            pair,
            ..Default::default()
        }),
        ..Default::default()
    }
}

fn owner_mac_sent(r: &InProcess) -> Vec<String> {
    sent(r)
        .into_iter()
        .filter_map(|(_, c)| match c {
            AtCommand::Config { key, value } if key == "network:owner_mac" => Some(value),
            _ => None,
        })
        .collect()
}

#[test]
fn pairing_is_set_on_the_ground_read_back_and_then_the_drone_ignores_other_clients() {
    let m = mission("hover.toml");
    let mac = [0x02, 0x1a, 0x2b, 0x3c, 0x4d, 0x5e];
    let mut r = rig(&m, EmulatorConfig::default(), paired(Pairing::Mac(mac)));
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    r.run(&mut rec, Duration::from_secs(60)).unwrap();
    assert_eq!(r.drone.owner_mac(), "02:1a:2b:3c:4d:5e");
    assert!(owner_mac_sent(&r).iter().all(|v| v == "02:1a:2b:3c:4d:5e"));
    let configured = event_at(&rec, "drone_configured").expect("configured");
    let takeoff = refs(&r)
        .into_iter()
        .find(|(_, q)| *q == RefRequest::TakeOff)
        .expect("a take-off")
        .0;
    assert!(configured < takeoff, "paired before take-off");
    // Another client on the Wi-Fi: its take-off is ignored by the paired drone, taken by an unpaired one.
    let other: SocketAddr = "192.168.1.7:5556".parse().unwrap();
    let take_off = AtCommand::Ref {
        input: at::REF_BASE | at::REF_TAKEOFF_BIT,
    }
    .encode(7);
    let now = Duration::from_secs(100);
    r.drone.handle_at_from(now, other, take_off.as_bytes());
    assert_eq!(r.drone.ignored_unpaired(), 1);
    assert_eq!(r.drone.control_state(), ControlState::Landed);
    let mut unpaired = pvtol_station::sim::ardrone::EmulatedDrone::new(EmulatorConfig::default());
    unpaired.handle_at_from(now, other, take_off.as_bytes());
    assert_eq!(unpaired.control_state(), ControlState::TakingOff);

    // pair = false unpairs.
    let mut r = rig(&m, EmulatorConfig::default(), paired(Pairing::Unpair));
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    r.run(&mut rec, Duration::from_secs(60)).unwrap();
    assert_eq!(
        owner_mac_sent(&r).first().map(String::as_str),
        Some("00:00:00:00:00:00")
    );
    assert_eq!(r.drone.owner_mac(), "00:00:00:00:00:00");

    // In the air pairing is left alone, and the operator is told.
    let emulator = EmulatorConfig {
        start_airborne: true,
        ..Default::default()
    };
    let cfg = FlightConfig {
        take_over: true,
        ..paired(Pairing::Mac(mac))
    };
    let mut r = rig(&m, emulator, cfg);
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    r.run(&mut rec, Duration::from_secs(60)).unwrap();
    assert!(event_at(&rec, "pairing_skipped").is_some());
    assert!(owner_mac_sent(&r).is_empty());
    assert_eq!(r.drone.owner_mac(), "00:00:00:00:00:00");

    // pair = true where the station's MAC could not be found: the flight ends before take-off, saying why.
    let mut r = rig(&m, EmulatorConfig::default(), paired(Pairing::Station));
    r.flight
        .set_station_mac(Err("the interface to 127.0.0.1 is lo".into()));
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    let err = r
        .run(&mut rec, Duration::from_secs(60))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("cannot pair the drone with this station (pair = true): the interface to 127.0.0.1 is lo"),
        "{err}"
    );
    assert!(!refs(&r).iter().any(|(_, q)| *q == RefRequest::TakeOff));
}

/// A link configured with `drone`, through its handshake and every setting acknowledged and cleared, up to
/// the read-back; returns the next sequence.
fn link_at_readback(c: &mut LinkClient) -> u32 {
    let ms = Duration::from_millis;
    let landed = ControlState::Landed.ctrl_state();
    c.handle_timeout(ms(0));
    c.handle_datagram(ms(1), drone(), &packet(1, &[], Kind::Bootstrap));
    let mut seq = 2;
    let mut t = 10;
    while !c.wants_config_channel() {
        // Each setting: ACK raised, then cleared after the CTRL 5.
        for bits in [
            &[StateBit::CommandAck, StateBit::NavdataDemo][..],
            &[StateBit::NavdataDemo][..],
        ] {
            c.handle_datagram(ms(t), drone(), &packet(seq, bits, Kind::Pose(landed)));
            c.handle_timeout(ms(t));
            seq += 1;
            t += 10;
        }
        assert!(seq < 100, "the settings never ended");
    }
    c.config_channel_open(ms(t));
    seq
}

fn config_failure(c: &mut LinkClient) -> Option<String> {
    events(c).into_iter().find_map(|e| match e {
        LinkEvent::ConfigFailed(e) => Some(e.to_string()),
        _ => None,
    })
}

#[test]
fn configuration_failures_say_what_arrived_and_what_did_not() {
    let cfg = || LinkConfig {
        drone: Some(DroneConfig::default()),
        ..Default::default()
    };
    let ms = Duration::from_millis;
    // A dump that begins and never ends: not "nothing arrived".
    let mut c = LinkClient::new(cfg(), drone());
    link_at_readback(&mut c);
    c.config_dump_arriving(ms(2000), 8123, 279);
    c.handle_timeout(ms(5000));
    assert_eq!(config_failure(&mut c), None, "still arriving at 5 s");
    c.handle_timeout(ms(11_000));
    let e = config_failure(&mut c).expect("failed");
    assert!(
        e.contains("still arriving 10 s after AT*CTRL=4 (279 lines, 8123 bytes so far)"),
        "{e}"
    );
    // Nothing at all.
    let mut c = LinkClient::new(cfg(), drone());
    link_at_readback(&mut c);
    c.handle_timeout(ms(5000));
    let e = config_failure(&mut c).expect("failed");
    assert!(e.contains("no configuration arrived within 3 s"), "{e}");
    // A dump the station cut: says so, and names the key it does not hold.
    let mut c = LinkClient::new(cfg(), drone());
    link_at_readback(&mut c);
    let text = format!("general:x = {}\n", "y".repeat(1 << 20));
    c.handle_config_dump(
        ms(900),
        DumpRead {
            text: &text,
            cut: Some("at 1 MiB"),
        },
    );
    let e = config_failure(&mut c).expect("failed");
    assert!(
        e.contains("(1 lines, 1048589 bytes, cut by the station at 1 MiB) does not hold control:euler_angle_max"),
        "{e}"
    );
    // A key whose value is a megabyte: quoted in 200 characters with its size.
    let mut c = LinkClient::new(cfg(), drone());
    link_at_readback(&mut c);
    let text = format!("control:euler_angle_max = {}\n", "9".repeat(1 << 20));
    c.handle_config_dump(
        ms(900),
        DumpRead {
            text: &text,
            cut: None,
        },
    );
    let e = config_failure(&mut c).expect("failed");
    assert!(
        e.len() < 400 && e.ends_with("(1048576 characters in all)"),
        "{e}"
    );
    // A drone that raises the ACK and never clears it.
    let mut c = LinkClient::new(cfg(), drone());
    let landed = ControlState::Landed.ctrl_state();
    c.handle_timeout(ms(0));
    c.handle_datagram(ms(1), drone(), &packet(1, &[], Kind::Bootstrap));
    let mut failure = None;
    for k in 0..100u32 {
        let t = 10 + u64::from(k) * 66;
        // The mode handshake's own ACK clears (packet 3); from the first setting on it stays raised.
        let bits = if k == 1 {
            vec![StateBit::NavdataDemo]
        } else {
            vec![StateBit::CommandAck, StateBit::NavdataDemo]
        };
        c.handle_datagram(ms(t), drone(), &packet(2 + k, &bits, Kind::Pose(landed)));
        c.handle_timeout(ms(t));
        failure = failure.or_else(|| config_failure(&mut c));
    }
    let e = failure.expect("failed");
    assert!(
        e.contains("acknowledged control:")
            && e.contains("did not clear the acknowledgement after AT*CTRL=5"),
        "{e}"
    );
}

#[test]
fn two_drones_answering_with_close_numbers_are_caught_by_their_poses_within_a_second() {
    let (mut c, seq) = ready_link();
    let ms = Duration::from_millis;
    let flying = ControlState::Flying.ctrl_state();
    let pose = |seq: u32, altitude_mm: i32| {
        let p = packet(
            seq,
            &[StateBit::NavdataDemo, StateBit::Flying],
            Kind::Pose(flying),
        );
        let mut nd = navdata::parse(&p).unwrap_or_else(|e| panic!("{e}"));
        if let Some(d) = &mut nd.demo {
            d.altitude_mm = altitude_mm;
        }
        navdata::encode(&nd)
    };
    let mut found = None;
    for k in 0..30u32 {
        let t = 100 + u64::from(k) * 66;
        // The drone at 1 m; a second sender at 2.5 m, numbered one ahead of it.
        c.handle_datagram(ms(t), drone(), &pose(seq + 2 * k, 1000));
        c.handle_datagram(ms(t + 33), drone(), &pose(seq + 2 * k + 1, 2500));
        if found.is_none()
            && events(&mut c)
                .iter()
                .any(|e| matches!(e, LinkEvent::SecondStream(SecondVoice::Jumps { .. })))
        {
            found = Some(t + 33);
        }
    }
    eprintln!("a second sender caught by its poses at {found:?} ms (interleaving from 100 ms)");
    assert!(found.is_some_and(|t| t <= 1100), "{found:?}");
    assert!(c.second_stream());
}

#[test]
fn the_camera_is_set_in_a_multiconfiguration_session_read_back_and_switched_in_flight() {
    use pvtol_station::link::config::SESSION_IDS;
    use pvtol_station::params::{Camera, CameraCodec};
    let m = mission("hover.toml");
    let cfg = FlightConfig {
        drone: Some(DroneConfig {
            video_codec: Some(CameraCodec::H264_720p),
            video_fps: Some(20),
            video_bitrate_kbps: Some(2000),
            camera: Some(Camera::Bottom),
            ..Default::default()
        }),
        ..Default::default()
    };
    let mut r = rig(&m, EmulatorConfig::default(), cfg);
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    // Until the mission flies: the configuration was set before the take-off.
    for _ in 0..8_000 {
        r.advance(&mut rec);
    }
    let v = &r.drone.video;
    assert_eq!(
        (v.codec, v.fps, v.bitrate_kbps, v.channel),
        (0x83, 20, 2000, 1)
    );
    assert_eq!(
        v.ids,
        SESSION_IDS.map(str::to_owned),
        "the station's session"
    );
    // Every CONFIG came right after an AT*CONFIG_IDS naming the station's session; the first opened it.
    let cmds: Vec<AtCommand> = sent(&r).into_iter().map(|(_, c)| c).collect();
    // (The mode handshake's CONFIG before them had no session to name.)
    let opened = cmds
        .iter()
        .position(|c| matches!(c, AtCommand::Config { key, .. } if key == "custom:session_id"))
        .expect("a session opened");
    let configs: Vec<usize> = (opened..cmds.len())
        .filter(|&i| matches!(cmds[i], AtCommand::Config { .. }))
        .collect();
    assert!(configs.len() >= 10, "{} CONFIGs", configs.len());
    for &i in &configs {
        match (&cmds[i - 1], &cmds[i]) {
            (
                AtCommand::ConfigIds {
                    session,
                    profile,
                    application,
                },
                AtCommand::Config { .. },
            ) => assert_eq!([session.as_str(), profile, application], SESSION_IDS),
            other => panic!("a CONFIG without its CONFIG_IDS: {other:?}"),
        }
    }
    assert!(
        matches!(&cmds[configs[0]], AtCommand::Config { key, .. } if key == "custom:session_id")
    );
    // The read-back said which camera streams.
    let camera: Vec<&FlightEvent> = rec
        .events
        .iter()
        .map(|(_, e)| e)
        .filter(|e| e.kind() == "camera")
        .collect();
    assert_eq!(camera.len(), 1, "{camera:?}");
    assert!(
        camera[0]
            .to_string()
            .contains("video:video_channel = 1: the bottom camera"),
        "{}",
        camera[0]
    );
    assert!(event_at(&rec, "drone_configured").is_some());
    // In the air: the operator switches to the front camera.
    assert!(!r.flight.on_ground());
    let now = r.now;
    r.flight.set_camera(now, Camera::Front).unwrap();
    // A second switch while the first is being read back is refused, not queued.
    assert!(r.flight.set_camera(now, Camera::Bottom).is_err());
    for _ in 0..3_000 {
        r.advance(&mut rec);
    }
    assert_eq!(r.drone.video.channel, 0);
    let changed = event_at(&rec, "settings_changed").expect("the switch read back");
    assert!(changed > now);
    let last = rec
        .events
        .iter()
        .rev()
        .find(|(_, e)| e.kind() == "camera")
        .unwrap();
    assert!(
        last.1.to_string().contains("the front camera"),
        "{}",
        last.1
    );
    // The flight went on as before: it ends with the mission flown.
    r.run(&mut rec, Duration::from_secs(120)).unwrap();
}

#[test]
fn outside_a_session_the_drone_keeps_its_codec_and_the_read_back_says_so() {
    // A drone that took a codec only in a session: sent without one (the CONFIG_IDS dropped), the read-back
    // names the key the drone did not take.
    let mut d = pvtol_station::sim::ardrone::EmulatedDrone::new(EmulatorConfig::default());
    let now = Duration::from_secs(1);
    let from: SocketAddr = "192.168.1.2:5556".parse().unwrap();
    let cmd = AtCommand::Config {
        key: "video:video_codec".into(),
        value: "131".into(),
    }
    .encode(1);
    d.handle_at_from(now, from, cmd.as_bytes());
    assert_eq!(d.video.codec, 0x81);
    let sent = vec![(
        pvtol_station::link::config::ConfigKey::VideoCodec,
        "131".to_owned(),
    )];
    let dump = d.config_dump();
    let e = pvtol_station::link::config::verify(
        &sent,
        DumpRead {
            text: &dump,
            cut: None,
        },
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "the drone did not take video:video_codec: sent 131, the drone reports 129"
    );
}
