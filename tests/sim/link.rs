//! The link client and the emulated drone together, in simulated time (sans-IO, deterministic).

use crate::common;
use common::*;

use std::net::SocketAddr;
use std::time::Duration;

use pvtol_station::control::default_gains;
use pvtol_station::link::at::{self, AtCommand};
use pvtol_station::link::client::{
    Dest, LinkClient, LinkConfig, LinkEvent, Timer, Transmit, WAKE_UP,
};
use pvtol_station::link::events::{FlightError, FlightEvent};
use pvtol_station::link::flight::{DroneFlight, DroneTick, FlightConfig};
use pvtol_station::link::navdata::{
    self, ControlState, DroneState, Navdata, NavdataDemo, StateBit,
};
use pvtol_station::link::trust::{DropReport, Dropped};
use pvtol_station::mission::Mission;
use pvtol_station::readback;
use pvtol_station::record::Level;
use pvtol_station::sim::ardrone::EmulatorConfig;
use pvtol_station::sim::inproc::{InProcess, RunError};
use pvtol_station::sim::network::Faults;
use pvtol_station::telemetry::{self, DroneRecorder, Targets, Telemetry};

fn drone() -> SocketAddr {
    "127.0.0.1:5554".parse().unwrap()
}

fn packet(seq: u32, bits: &[StateBit], demo: bool) -> Vec<u8> {
    let mut state = DroneState::default();
    for b in bits {
        state.set(*b, true);
    }
    let demo = demo.then(|| NavdataDemo {
        ctrl_state: ControlState::Landed.ctrl_state(),
        battery_percent: 90,
        ..Default::default()
    });
    navdata::encode(&Navdata {
        header: navdata::HEADER,
        state,
        sequence: seq,
        demo,
        ..Default::default()
    })
}

fn at_commands(t: &[Transmit]) -> Vec<AtCommand> {
    t.iter()
        .filter(|t| t.dest == Dest::At)
        .flat_map(|t| at::decode_datagram(&t.payload))
        .map(|r| r.unwrap().1)
        .collect()
}

fn drain(c: &mut LinkClient) -> (Vec<Transmit>, Vec<LinkEvent>) {
    let mut t = Vec::new();
    while let Some(x) = c.poll_transmit() {
        t.push(x);
    }
    let mut e = Vec::new();
    while let Some(x) = c.poll_event() {
        e.push(x);
    }
    (t, e)
}

#[test]
fn handshake_wakes_configures_acknowledges_and_answers_the_watchdog() {
    let mut c = LinkClient::new(LinkConfig::default(), drone());
    let ms = Duration::from_millis;
    // Wake-ups repeat every 100 ms while nothing comes back.
    let mut wakes = 0;
    for t in (0..=250).step_by(10) {
        c.handle_timeout(ms(t));
        wakes += drain(&mut c)
            .0
            .iter()
            .filter(|t| t.dest == Dest::Navdata && t.payload == WAKE_UP)
            .count();
    }
    assert_eq!(wakes, 3, "wake-ups at 0, 100 and 200 ms");
    // Bootstrap navdata -> CONFIG general:navdata_demo TRUE.
    c.handle_datagram(
        ms(260),
        drone(),
        &packet(1, &[StateBit::NavdataBootstrap], false),
    );
    c.handle_timeout(ms(261));
    let (t, e) = drain(&mut c);
    assert!(e.contains(&LinkEvent::Connected));
    assert!(at_commands(&t).contains(&AtCommand::Config {
        key: "general:navdata_demo".into(),
        value: "TRUE".into()
    }));
    // ACK set -> CTRL 5.
    c.handle_datagram(
        ms(300),
        drone(),
        &packet(2, &[StateBit::CommandAck, StateBit::NavdataDemo], true),
    );
    c.handle_timeout(ms(301));
    assert!(at_commands(&drain(&mut c).0).contains(&AtCommand::Ctrl { mode: 5, arg: 0 }));
    assert!(!c.is_ready());
    // ACK cleared, demo mode -> ready.
    c.handle_datagram(ms(340), drone(), &packet(3, &[StateBit::NavdataDemo], true));
    let (_, e) = drain(&mut c);
    assert!(e.contains(&LinkEvent::Ready { full: false }), "{e:?}");
    assert!(c.is_ready());
    // The com-watchdog bit is answered with COMWDG.
    c.handle_datagram(
        ms(400),
        drone(),
        &packet(4, &[StateBit::NavdataDemo, StateBit::ComWatchdog], true),
    );
    c.handle_timeout(ms(401));
    assert!(at_commands(&drain(&mut c).0).contains(&AtCommand::Comwdg));
    // Navdata whose sequence is not newer is dropped.
    c.handle_datagram(ms(410), drone(), &packet(4, &[StateBit::NavdataDemo], true));
    c.handle_datagram(ms(411), drone(), &packet(2, &[StateBit::NavdataDemo], true));
    assert!(
        !drain(&mut c)
            .1
            .iter()
            .any(|e| matches!(e, LinkEvent::Navdata(_)))
    );
    // A gap counts as loss: 5 then 8 loses 6 and 7.
    c.handle_datagram(ms(420), drone(), &packet(5, &[StateBit::NavdataDemo], true));
    c.handle_datagram(ms(430), drone(), &packet(8, &[StateBit::NavdataDemo], true));
    let h = c.health(ms(430));
    assert!(h.loss > 0.0 && h.age_ms == 0.0, "{h:?}");
}

#[test]
fn navdata_from_another_port_is_ignored() {
    let mut c = LinkClient::new(LinkConfig::default(), drone());
    c.handle_datagram(
        Duration::ZERO,
        drone(),
        &packet(1, &[StateBit::NavdataDemo], true),
    );
    drain(&mut c);
    let rogue: SocketAddr = "127.0.0.1:40000".parse().unwrap();
    // A rogue packet claiming an emergency and a newer sequence.
    c.handle_datagram(
        Duration::from_millis(5),
        rogue,
        &packet(99, &[StateBit::Emergency], true),
    );
    let (_, e) = drain(&mut c);
    assert_eq!(
        e,
        vec![LinkEvent::Dropped(DropReport {
            latest: Dropped::Foreign(rogue),
            count: 1,
            over: Duration::ZERO
        })]
    );
    assert_eq!(c.health(Duration::from_millis(5)).dropped, 1);
    assert_eq!(c.latest().unwrap().sequence, 1);
    assert!(!c.latest().unwrap().state.get(StateBit::Emergency));
}

fn rig(m: &Mission, emulator: EmulatorConfig, faults: Faults) -> InProcess {
    let flight = DroneFlight::new(
        m,
        default_gains(),
        FlightConfig::default(),
        InProcess::drone_navdata_addr(),
    );
    let mut r = InProcess::new(flight, emulator, faults, 7);
    r.sent = Some(Vec::new());
    r
}

fn pcmds(sent: &[(Duration, Transmit)]) -> Vec<(Duration, AtCommand)> {
    sent.iter()
        .filter(|(_, t)| t.dest == Dest::At)
        .flat_map(|(time, t)| {
            at::decode_datagram(&t.payload)
                .into_iter()
                .map(move |r| (*time, r.unwrap().1))
        })
        .collect()
}

fn assert_everything_sent_is_bounded(sent: &[(Duration, Transmit)]) {
    // What the link reports it sent is what its bytes say.
    for (when, t) in sent {
        match t.dest {
            Dest::At => {
                let decoded: Vec<AtCommand> = at::decode_datagram(&t.payload)
                    .into_iter()
                    .map(|r| r.unwrap().1)
                    .collect();
                assert_eq!(decoded, t.commands, "the datagram sent at {when:?}");
            }
            Dest::Navdata => assert!(t.commands.is_empty()),
        }
    }
    for (_, c) in pcmds(sent) {
        if let AtCommand::Pcmd(p) = c {
            assert!(p.is_valid(), "sent {p:?}");
        }
    }
}

#[test]
fn in_process_ellipse_through_the_link_tracks_the_truth_within_10_cm() {
    let m = mission("ellipse.toml");
    let mut r = rig(&m, EmulatorConfig::default(), Faults::default());
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    r.run(&mut rec, Duration::from_secs(300)).unwrap();
    let truth = rec.truth_metrics.summary();
    crate::support::assert_ticks(truth.ticks, 120.0, &rec);
    assert!(
        truth.rms_position_error_m < 0.10,
        "true RMS {} m",
        truth.rms_position_error_m
    );
    assert!(r.drone.trimmed(), "FTRIM was sent while landed");
    assert_eq!(r.drone.control_state(), ControlState::Landed);
    // The flight's story, in order, every event at the information level.
    assert_eq!(kinds(&rec), UNATTENDED_FLIGHT, "{:?}", rec.events);
    assert!(rec.events.iter().all(|(_, e)| e.level() == Level::Info));
    assert_everything_sent_is_bounded(r.sent.as_ref().unwrap());
}

#[test]
fn in_process_positioning_reaches_every_setpoint_within_15_cm_of_the_truth() {
    let m = mission("positioning.toml");
    let mut r = rig(&m, EmulatorConfig::default(), Faults::default());
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    rec.ticks = Some(Vec::new());
    r.run(&mut rec, Duration::from_secs(300)).unwrap();
    let ticks = rec.ticks.unwrap();
    for (t0, t1, x, z) in m.setpoint_windows() {
        let last = ticks
            .iter()
            .rev()
            .find(|t| t.record.t_s() < t1 - 1e-9 && t.record.t_s() >= t0)
            .unwrap();
        let (tx, tz, _) = last.truth.unwrap();
        let err = (x - tx).hypot(z - tz);
        assert!(
            err < 0.15,
            "set-point ({x}, {z}) at {t0} s: true error {err} m"
        );
    }
}

#[test]
fn ten_percent_loss_and_50_ms_latency_complete_the_ellipse_without_failsafe() {
    let m = mission("ellipse.toml");
    let faults = Faults {
        loss: 0.10,
        latency: Duration::from_millis(50),
        ..Default::default()
    };
    let mut r = rig(&m, EmulatorConfig::default(), faults);
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    r.run(&mut rec, Duration::from_secs(300)).unwrap();
    // Under loss the stream goes quiet now and then, never for 300 ms: the same story as without faults.
    assert_eq!(kinds(&rec), UNATTENDED_FLIGHT, "{:?}", rec.events);
    let truth = rec.truth_metrics.summary();
    crate::support::assert_ticks(truth.ticks, 120.0, &rec);
    assert!(
        truth.rms_position_error_m < 0.20,
        "true RMS {} m",
        truth.rms_position_error_m
    );
    let h = rec.metrics.summary();
    assert!(h.rms_position_error_m.is_finite());
    assert_everything_sent_is_bounded(r.sent.as_ref().unwrap());
}

#[test]
fn drone_that_stops_answering_gets_hover_within_300_ms_and_land_within_2_5_s() {
    let m = mission("ellipse.toml");
    let dir = std::env::temp_dir().join(format!("pvtol-station-link-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("silent.rrd");
    let _ = std::fs::remove_file(&rrd);
    let stream = telemetry::open_stream(
        &Targets {
            save: Some(rrd.clone()),
            connect: None,
        },
        "silent",
    )
    .unwrap();
    let mut rec = DroneRecorder::new(
        m.settle_time_s,
        Some(Telemetry::new(stream, &m, &crate::support::test_info(&m)).unwrap()),
    );
    let mut r = rig(&m, EmulatorConfig::default(), Faults::default());
    while !(r.in_mission() && r.flight.mission_time_s(r.now) > 20.0) {
        r.advance(&mut rec);
    }
    let stop = r.now;
    r.drone.answering = false;
    let end = r.run(&mut rec, stop + Duration::from_secs(60));
    rec.finish();
    let land_after = LinkConfig::default().land_after;
    assert_eq!(
        end,
        Err(RunError::Flight(FlightError::StaleNavdata {
            after: land_after
        }))
    );
    let hover_after = LinkConfig::default().hover_after;
    let stale: Vec<&FlightEvent> = rec
        .events
        .iter()
        .map(|(_, e)| e)
        .filter(|e| e.level() != Level::Info)
        .collect();
    assert_eq!(
        stale[..3],
        [
            &FlightEvent::StaleHover { after: hover_after },
            &FlightEvent::StaleLand { after: land_after },
            &FlightEvent::Failed(FlightError::StaleNavdata { after: land_after }),
        ],
        "{:?}",
        rec.events
    );
    // A drone that never answers again never reports landed either: the landing time-out says so.
    assert!(
        matches!(
            stale[3..],
            [FlightEvent::Failed(FlightError::NoLanding { within, .. })] if *within == Duration::from_secs(20)
        ),
        "{stale:?}"
    );
    let after: Vec<_> = pcmds(r.sent.as_ref().unwrap())
        .into_iter()
        .filter(|(t, _)| *t > stop)
        .collect();
    let hover = after
        .iter()
        .find(|(_, c)| matches!(c, AtCommand::Pcmd(p) if p.flag == 0))
        .expect("a hover PCMD")
        .0;
    let land = after
        .iter()
        .find(|(_, c)| *c == AtCommand::land())
        .expect("a land REF")
        .0;
    assert!(
        hover - stop <= Duration::from_millis(300),
        "hover after {:?}",
        hover - stop
    );
    assert!(
        land - stop <= Duration::from_millis(2500),
        "land after {:?}",
        land - stop
    );
    // Before the failsafe the loop's own commands were sent (flag 1).
    assert!(
        after
            .iter()
            .any(|(t, c)| *t < hover && matches!(c, AtCommand::Pcmd(p) if p.flag == 1))
    );
    // The recording shows both, as events and as the values sent.
    let back = readback::read(&rrd).unwrap();
    let texts = &back.temporal["events"].texts;
    for e in &stale {
        assert!(texts.contains(&e.to_string()), "{e} not in {texts:?}");
    }
    let pitch = &back.temporal["inputs/pitch"];
    let t_stop_ns = pitch
        .t_ns
        .iter()
        .zip(&back.temporal["link/age_ms"].values)
        .find(|(_, age)| **age > 300.0)
        .map(|(t, _)| *t)
        .unwrap();
    let k = pitch
        .t_ns
        .iter()
        .position(|t| *t > t_stop_ns + 50_000_000)
        .unwrap();
    assert!(
        pitch.values[k..].iter().all(|v| *v == 0.0),
        "hover command recorded after the failsafe"
    );
    for e in LINK_ENTITIES
        .into_iter()
        .chain(["truth/x", "truth/z", "truth/theta"])
    {
        assert!(back.temporal.contains_key(e), "{e} missing");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_drone_that_cannot_take_off_ends_the_flight_with_a_clear_error_after_a_landing() {
    let m = mission("hover.toml");
    let emulator = EmulatorConfig {
        motor_fault: true,
        ..Default::default()
    };
    let mut r = rig(&m, emulator, Faults::default());
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    let err = r.run(&mut rec, Duration::from_secs(60)).unwrap_err();
    assert_eq!(
        err,
        RunError::Flight(FlightError::NoFlight {
            within: Duration::from_secs(10),
            last: Some(ControlState::Landed)
        })
    );
    assert!(
        err.to_string().contains(
            "did not reach flight within 10.0 s of the take-off command: last control state landed, expected flying or hovering"
        ),
        "{err}"
    );
    let cmds = pcmds(r.sent.as_ref().unwrap());
    let takeoff = cmds
        .iter()
        .find(|(_, c)| *c == AtCommand::takeoff())
        .unwrap()
        .0;
    assert!(
        cmds.iter()
            .any(|(t, c)| *t > takeoff + Duration::from_secs(10) && *c == AtCommand::land())
    );
}

#[test]
fn non_finite_controller_output_sends_the_hover_command_and_an_event() {
    let mut c = LinkClient::new(LinkConfig::default(), drone());
    c.handle_datagram(
        Duration::ZERO,
        drone(),
        &packet(1, &[StateBit::NavdataDemo], true),
    );
    c.takeoff();
    c.set_command(0.1, f64::NAN, 0.0, 0.0);
    c.handle_timeout(Duration::from_millis(1));
    let (t, e) = drain(&mut c);
    assert!(e.iter().any(|e| matches!(
        e,
        LinkEvent::Failsafe(pvtol_station::link::client::Failsafe::NonFinite)
    )));
    let sent: Vec<_> = at_commands(&t)
        .into_iter()
        .filter_map(|c| {
            if let AtCommand::Pcmd(p) = c {
                Some(p)
            } else {
                None
            }
        })
        .collect();
    assert_eq!(sent, vec![pvtol_station::link::at::Pcmd::HOVER]);
}

/// A flight in operator mode (nothing happens until the operator acts) against the in-process emulator.
fn operator_rig(m: &Mission, seed: u64) -> (InProcess, DroneRecorder) {
    let cfg = FlightConfig {
        auto: false,
        ..Default::default()
    };
    let flight = DroneFlight::new(m, default_gains(), cfg, InProcess::drone_navdata_addr());
    let r = InProcess::new(flight, EmulatorConfig::default(), Faults::default(), seed);
    (r, DroneRecorder::new(m.settle_time_s, None))
}

/// Advances the rig by `s` simulated seconds.
fn run_for(r: &mut InProcess, rec: &mut DroneRecorder, s: f64) {
    let until = r.now + Duration::from_secs_f64(s);
    while r.now < until {
        r.advance(rec);
    }
}

#[test]
fn an_operator_takes_off_starts_pauses_resumes_aborts_and_lands() {
    use pvtol_station::link::flight::{Action, Phase};
    let m = mission("ellipse.toml");
    let (mut r, mut rec) = operator_rig(&m, 3);
    run_for(&mut r, &mut rec, 1.0);
    assert_eq!(
        r.flight.phase(),
        Phase::Idle,
        "connected and waiting for the operator"
    );
    assert_eq!(r.flight.can(Action::Start), Err("take off first"));
    assert_eq!(r.flight.act(r.now, Action::Land), Err("not airborne"));
    r.flight.act(r.now, Action::TakeOff).unwrap();
    run_for(&mut r, &mut rec, 3.0);
    assert_eq!(r.flight.phase(), Phase::Holding);
    assert_eq!(r.drone.control_state(), ControlState::Hovering);
    r.flight.act(r.now, Action::Start).unwrap();
    run_for(&mut r, &mut rec, 10.0);
    r.flight.act(r.now, Action::Pause).unwrap();
    // The reference comes to a stop over the bridge, then the drone's own hover holds it.
    assert_eq!(
        r.flight.can(Action::Pause),
        Err("the drone is already coming to a stop")
    );
    let stop_s = *crate::support::bridges_s(&rec).last().unwrap();
    run_for(&mut r, &mut rec, stop_s + 0.05);
    let Phase::Paused(t0, since) = r.flight.phase() else {
        panic!("paused once stopped: {:?}", r.flight.phase())
    };
    let t_before = (since - t0).as_secs_f64();
    run_for(&mut r, &mut rec, 2.0);
    assert_eq!(
        r.drone.control_state(),
        ControlState::Hovering,
        "a paused mission hovers (PCMD flag 0)"
    );
    r.flight.act(r.now, Action::Resume).unwrap();
    assert!(
        (r.flight.mission_time_s(r.now) - t_before).abs() < 0.01,
        "the mission clock stood still while paused"
    );
    run_for(&mut r, &mut rec, 2.0);
    assert_eq!(r.drone.control_state(), ControlState::Flying);
    r.flight.act(r.now, Action::Abort).unwrap();
    assert_eq!(r.flight.phase(), Phase::Holding);
    r.flight.act(r.now, Action::Land).unwrap();
    run_for(&mut r, &mut rec, 5.0);
    assert_eq!(
        r.flight.phase(),
        Phase::Idle,
        "landed, ready to take off again"
    );
    assert_eq!(r.drone.control_state(), ControlState::Landed);
    r.flight.act(r.now, Action::Emergency).unwrap();
}

#[test]
fn go_here_flies_the_drone_from_where_it_is_and_nothing_jumps_when_a_mission_starts_away_from_home()
{
    use pvtol_station::link::flight::{Action, Phase};
    let m = mission("positioning.toml");
    let (mut r, mut rec) = operator_rig(&m, 11);
    run_for(&mut r, &mut rec, 1.0);
    let on_ground = r.flight.go_here(r.now, 1.0, 0.0, 1.5).unwrap_err();
    assert!(on_ground.contains("the drone is landed"), "{on_ground}");
    r.flight.act(r.now, Action::TakeOff).unwrap();
    run_for(&mut r, &mut rec, 3.0);
    assert_eq!(r.flight.phase(), Phase::Holding);
    for (x, y, z, why) in [
        (150.0, 0.0, 1.0, "expected |x| <= 100 m"),
        (0.0, f64::NAN, 1.0, "expected a finite point"),
        (
            0.0,
            0.0,
            0.1,
            "expected z >= 0.3 m in flight (land with Land)",
        ),
        (0.0, 0.0, 3.5, "altitude_max 3 m"),
    ] {
        let e = r.flight.go_here(r.now, x, y, z).unwrap_err();
        assert!(e.contains(why), "{e}");
    }
    // From the hover, to a point 1 m along and 0.5 m up: the same controller, a smooth move, then the hold.
    r.flight.go_here(r.now, 1.0, 0.0, 1.5).unwrap();
    assert!(matches!(r.flight.phase(), Phase::Mission(_)));
    let mut t = 0.0;
    while r.flight.phase() != Phase::Holding {
        run_for(&mut r, &mut rec, 0.1);
        t += 0.1;
        assert!(t < 20.0, "still {:?} after 20 s", r.flight.phase());
    }
    assert!(
        rec.events
            .iter()
            .any(|(_, e)| matches!(e, FlightEvent::GoHere { x, .. } if *x == 1.0))
    );
    let truth = r.drone.truth().pos;
    assert!(
        (truth[0] - 1.0).hypot(truth[2] - 1.5) < 0.1,
        "held at {truth:?} after {t:.1} s"
    );
    // A mission started away from home: the estimate is not reset (x stays about 1 m, not 0), and the
    // smooth move into the mission starts from where the drone is.
    let before = r.flight.estimate(r.now)[0];
    r.flight.set_mission(&m).unwrap();
    r.flight.act(r.now, Action::Start).unwrap();
    run_for(&mut r, &mut rec, 0.05);
    let after = r.flight.estimate(r.now)[0];
    assert!(
        (before - 1.0).abs() < 0.1 && (after - before).abs() < 0.02,
        "x {before:.3} -> {after:.3} m at the mission's start"
    );
    // Mid-mission, go here replaces the mission flown.
    run_for(&mut r, &mut rec, 5.0);
    r.flight.go_here(r.now, 0.0, 0.0, 1.0).unwrap();
    assert!(
        r.flight
            .mission()
            .name
            .starts_with("go here (x 0, y 0, z 1)")
    );
}

#[test]
fn a_mission_queued_in_flight_takes_over_at_the_end_of_the_current_piece_and_not_before() {
    use pvtol_station::link::flight::{Action, Phase};
    let m = mission("positioning.toml");
    let next = mission("ellipse.toml");
    let (mut r, mut rec) = operator_rig(&m, 5);
    rec.ticks = Some(Vec::new());
    run_for(&mut r, &mut rec, 1.0);
    r.flight.act(r.now, Action::TakeOff).unwrap();
    run_for(&mut r, &mut rec, 3.0);
    assert_eq!(
        r.flight.queue_mission(r.now, &next),
        Err("no mission is running: use the mission directly")
    );
    r.flight.act(r.now, Action::Start).unwrap();
    run_for(&mut r, &mut rec, 5.0);
    // Into the first 20 s set-point (after the smooth move from where the take-off left the drone): the
    // switch point is that set-point's end.
    let entry_s = crate::support::bridges_s(&rec)
        .first()
        .copied()
        .unwrap_or(0.0);
    let at_s = r.flight.queue_mission(r.now, &next).unwrap();
    assert!((at_s - 20.0 - entry_s).abs() < 1e-9, "switch at {at_s} s");
    assert_eq!(r.flight.queued(), Some((next.name.as_str(), at_s)));
    // A cancelled queue changes nothing; queue again.
    assert!(r.flight.cancel_queued(r.now));
    assert_eq!(r.flight.queued(), None);
    r.flight.queue_mission(r.now, &next).unwrap();
    let to_switch = at_s - r.flight.mission_time_s(r.now);
    run_for(&mut r, &mut rec, to_switch - 0.2);
    assert!(matches!(r.flight.phase(), Phase::Mission(_)));
    assert_eq!(
        r.flight.mission().name,
        m.name,
        "not before the end of the piece"
    );
    run_for(&mut r, &mut rec, 0.4);
    assert_eq!(r.flight.phase(), Phase::Holding, "hovering at the switch");
    assert_eq!(r.flight.mission().name, next.name);
    assert_eq!(r.flight.queued(), None);
    // Every control tick before the switch followed the old mission's reference; none came after it.
    let ticks = rec.ticks.as_ref().unwrap();
    let last = ticks.last().unwrap().record;
    assert!(
        last.t_ns as f64 * 1e-9 < at_s && last.t_ns as f64 * 1e-9 > at_s - 0.01,
        "the last tick at {} s",
        last.t_ns as f64 * 1e-9
    );
    for t in ticks.iter().filter(|t| t.record.t_s() >= entry_s) {
        let expected = m.reference(t.record.t_s() - entry_s);
        assert_eq!(t.record.reference.x, expected.x);
        assert_eq!(t.record.reference.z, expected.z);
    }
    // The new mission flies from its start when the operator says so, through a smooth move from where the
    // drone hovers to the lap's first point.
    let n = ticks.len();
    r.flight.act(r.now, Action::Start).unwrap();
    let entry_s = *crate::support::bridges_s(&rec).last().unwrap();
    run_for(&mut r, &mut rec, entry_s + 2.0);
    let ticks = rec.ticks.as_ref().unwrap();
    let first = ticks[n];
    assert!(
        (first.record.reference.z - first.record.state[1]).abs() < 0.05,
        "the move starts where the drone is: {first:?}"
    );
    let t = ticks.last().unwrap().record;
    let expected = next.reference(t.t_s() - entry_s);
    assert_eq!((t.reference.x, t.reference.z), (expected.x, expected.z));
    assert!(
        rec.events.iter().any(|(_, e)| *e
            == FlightEvent::QueuedTookOver {
                name: next.name.clone(),
                at_s
            }),
        "{:?}",
        rec.events
    );
}

#[test]
fn poll_timeout_names_the_next_deadline_and_none_once_closed() {
    let cfg = LinkConfig::default();
    let ms = Duration::from_millis;
    let mut c = LinkClient::new(cfg, drone());
    // Before anything: the first wake-up is due at once.
    assert_eq!(c.poll_timeout(), Some(Duration::ZERO));
    c.handle_timeout(Duration::ZERO);
    drain(&mut c);
    // No navdata yet: only the wake-up retry is armed (no PCMD timer), so a loop sleeps until it.
    let t = c.timers();
    assert_eq!(t.get(Timer::Pcmd), None);
    assert_eq!(t.get(Timer::Send), None);
    assert_eq!(t.get(Timer::Retry), Some(cfg.retry_period));
    assert_eq!(c.poll_timeout(), Some(cfg.retry_period));
    // Navdata at 50 ms: the answer is due at once, then PCMD every period.
    c.handle_datagram(ms(50), drone(), &packet(1, &[StateBit::NavdataDemo], true));
    assert_eq!(c.timers().get(Timer::Send), Some(ms(50)));
    c.handle_timeout(ms(50));
    drain(&mut c);
    assert_eq!(c.timers().get(Timer::Send), None);
    assert_eq!(c.timers().get(Timer::Pcmd), Some(ms(50) + cfg.pcmd_period));
    // On the ground the stale-navdata failsafes are not armed; flying, they are, from the last fresh packet.
    assert_eq!(c.timers().get(Timer::StaleHover), None);
    c.takeoff();
    assert_eq!(
        c.timers().get(Timer::StaleHover),
        Some(ms(50) + cfg.hover_after)
    );
    assert_eq!(
        c.timers().get(Timer::StaleLand),
        Some(ms(50) + cfg.land_after)
    );
    // Every deadline handled moves on: the next one is always later than the time just handled.
    let mut now = ms(50);
    for _ in 0..200 {
        let next = c.poll_timeout().unwrap();
        assert!(next > now, "{next:?} after {now:?}");
        now = next;
        c.handle_timeout(now);
        drain(&mut c);
    }
    assert!(
        now > cfg.land_after,
        "the failsafes fired on the way: {now:?}"
    );
    // Closed: a last landing REF and hover PCMD go out at once; then nothing is armed and nothing goes out,
    // whatever arrives.
    c.close();
    let last = drain(&mut c).0;
    assert_eq!(
        at_commands(&last),
        [
            AtCommand::land(),
            AtCommand::Pcmd(pvtol_station::link::at::Pcmd::HOVER)
        ]
    );
    assert_eq!(c.poll_timeout(), None);
    c.handle_datagram(now, drone(), &packet(2, &[StateBit::ComWatchdog], true));
    c.handle_timeout(now + Duration::from_secs(5));
    assert!(drain(&mut c).0.is_empty());
}

#[test]
fn a_flight_over_in_the_window_stops_sending() {
    // The window's flight (operator mode) to a drone that never answers: after the answer time-out it is
    // over, and from then on no wake-up (nor anything else) goes out.
    let m = mission("hover.toml");
    let (mut r, mut rec) = operator_rig(&m, 9);
    r.sent = Some(Vec::new());
    r.drone.answering = false;
    run_for(&mut r, &mut rec, 6.0);
    assert!(r.flight.is_done());
    assert!(matches!(
        r.flight.error(),
        Some(FlightError::NoAnswer {
            navdata_seen: false,
            ..
        })
    ));
    assert_eq!(r.flight.poll_timeout(), None);
    let sent = r.sent.as_ref().unwrap().len();
    assert!(sent >= 40, "wake-ups while waiting: {sent}");
    run_for(&mut r, &mut rec, 5.0);
    assert_eq!(
        r.sent.as_ref().unwrap().len(),
        sent,
        "nothing after the end"
    );
}

#[test]
fn a_flood_of_fresh_navdata_gets_at_most_one_pcmd_per_5_ms() {
    let cfg = LinkConfig::default();
    let mut c = LinkClient::new(cfg, drone());
    let us = Duration::from_micros;
    c.handle_datagram(us(0), drone(), &packet(1, &[StateBit::NavdataDemo], true));
    c.takeoff();
    let mut pcmd_times = Vec::new();
    // 10 000 valid packets a second for a second (each newer than the last), the link serviced as a loop
    // would: at every deadline and after every datagram.
    for k in 1..=10_000u32 {
        let now = us(u64::from(k) * 100);
        c.handle_datagram(now, drone(), &packet(k + 1, &[StateBit::NavdataDemo], true));
        if c.poll_timeout().is_some_and(|t| t <= now) {
            c.handle_timeout(now);
        }
        for t in drain(&mut c).0 {
            if at_commands(&[t])
                .iter()
                .any(|a| matches!(a, AtCommand::Pcmd(_)))
            {
                pcmd_times.push(now);
            }
        }
    }
    assert!(
        pcmd_times
            .windows(2)
            .all(|w| w[1] - w[0] >= cfg.pcmd_min_spacing),
        "PCMDs closer than {:?}",
        cfg.pcmd_min_spacing
    );
    assert!(
        (190..=201).contains(&pcmd_times.len()),
        "{} PCMDs in a second",
        pcmd_times.len()
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// Whatever bit patterns the demo option carries, the estimate stays finite and every PCMD sent is
    /// finite and within [-1, 1].
    #[test]
    fn arbitrary_demo_values_never_give_a_non_finite_estimate_or_an_unbounded_pcmd(
        packets in proptest::collection::vec(
            (proptest::array::uniform6(proptest::num::u32::ANY), proptest::num::i32::ANY,
             proptest::num::u32::ANY, proptest::num::u32::ANY),
            1..60,
        )
    ) {
        let m = mission("hover.toml");
        // This drone answers no CONFIG: the station sets nothing here. It is already flying: the
        // unattended flight takes it over.
        let cfg = FlightConfig { configure: false, take_over: true, ..Default::default() };
        let mut flight = DroneFlight::new(&m, default_gains(), cfg, drone());
        let ms = Duration::from_millis;
        // A drone already flying: the unattended flight (with --take-over) starts its mission at once.
        let hovering = |seq: u32, demo: NavdataDemo, state: DroneState| {
            navdata::encode(&Navdata {
                header: navdata::HEADER,
                state,
                sequence: seq,
                demo: Some(demo),
                ..Default::default()
            })
        };
        let mut state = DroneState::default();
        state.set(StateBit::NavdataDemo, true);
        let calm = NavdataDemo {
            ctrl_state: ControlState::Hovering.ctrl_state(),
            battery_percent: 80,
            altitude_mm: 1000,
            ..Default::default()
        };
        flight.handle_datagram(ms(0), drone(), &hovering(1, calm, state));
        flight.handle_timeout(ms(0));
        let mut sent = Vec::new();
        let mut now = ms(0);
        let mut ticks = 0;
        // The drone's own emergency (bit 31) ends the flight: with it in the first packet nothing is flown.
        let first_emergency = DroneState(packets[0].3).get(StateBit::Emergency);
        for (k, (f, altitude_mm, battery_percent, bits)) in packets.into_iter().enumerate() {
            let demo = NavdataDemo {
                ctrl_state: ControlState::Flying.ctrl_state(),
                battery_percent,
                theta_mdeg: f32::from_bits(f[0]),
                phi_mdeg: f32::from_bits(f[1]),
                psi_mdeg: f32::from_bits(f[2]),
                altitude_mm,
                vx_mmps: f32::from_bits(f[3]),
                vy_mmps: f32::from_bits(f[4]),
                vz_mmps: f32::from_bits(f[5]),
                ..Default::default()
            };
            let mut st = DroneState(bits);
            st.set(StateBit::NavdataDemo, true);
            st.set(StateBit::NavdataBootstrap, false);
            flight.handle_datagram(now, drone(), &hovering(k as u32 + 2, demo, st));
            for _ in 0..14 {
                now += ms(5);
                if flight.poll_timeout().is_some_and(|t| t <= now) {
                    flight.handle_timeout(now);
                }
                while let Some(t) = flight.poll_transmit() {
                    sent.push(t);
                }
                let e = flight.estimate(now);
                proptest::prop_assert!(e.iter().all(|v| v.is_finite()), "estimate {e:?}");
                while let Some(t) = flight.poll_tick() {
                    ticks += 1;
                    proptest::prop_assert!(t.record.state.iter().all(|v| v.is_finite()));
                }
            }
        }
        for c in at_commands(&sent) {
            if let AtCommand::Pcmd(p) = c {
                for v in [p.roll, p.pitch, p.gaz, p.yaw] {
                    proptest::prop_assert!(v.is_finite() && (-1.0..=1.0).contains(&v), "{p:?}");
                }
            }
        }
        proptest::prop_assert_eq!(flight.ticks_without_estimate(), 0);
        proptest::prop_assert!(first_emergency || ticks > 0, "the mission was flown");
    }
}

/// Flies the ellipse as an operator does from a hover at `takeoff_altitude_m`: take off, start, pause at
/// 30 s (smoothly, or at once with "Hover now" when `at_once`), resume 3 s after the drone stopped, fly to the
/// end. Returns the ticks and the truth's largest |pitch| over the 3 s after the pause began, deg.
fn fly_with_a_pause(
    takeoff_altitude_m: f64,
    at_once: bool,
) -> (Vec<DroneTick>, f64, DroneRecorder) {
    use pvtol_station::link::flight::{Action, Phase};
    let m = mission("ellipse.toml");
    let cfg = FlightConfig {
        auto: false,
        ..Default::default()
    };
    let flight = DroneFlight::new(&m, default_gains(), cfg, InProcess::drone_navdata_addr());
    let emu = EmulatorConfig {
        takeoff_altitude_m,
        ..Default::default()
    };
    let mut r = InProcess::new(flight, emu, Faults::default(), 7);
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    rec.ticks = Some(Vec::new());
    run_for(&mut r, &mut rec, 1.0);
    r.flight.act(r.now, Action::TakeOff).unwrap();
    while r.flight.phase() != Phase::Holding {
        run_for(&mut r, &mut rec, 0.1);
        assert!(r.now < Duration::from_secs(15), "{:?}", r.flight.phase());
    }
    run_for(&mut r, &mut rec, 2.0);
    r.flight.act(r.now, Action::Start).unwrap();
    run_for(&mut r, &mut rec, 30.0);
    r.flight
        .act(
            r.now,
            if at_once {
                Action::Hover
            } else {
                Action::Pause
            },
        )
        .unwrap();
    let mut peak: f64 = 0.0;
    let until = r.now + Duration::from_secs(3);
    while r.now < until {
        r.advance(&mut rec);
        peak = peak.max(r.drone.truth().theta.abs().to_degrees());
    }
    while !matches!(r.flight.phase(), Phase::Paused(..)) {
        run_for(&mut r, &mut rec, 0.1);
    }
    run_for(&mut r, &mut rec, 3.0);
    r.flight.act(r.now, Action::Resume).unwrap();
    let until = r.now + Duration::from_secs(200);
    while r.flight.phase() != Phase::Holding {
        run_for(&mut r, &mut rec, 0.1);
        assert!(
            r.now < until,
            "the mission did not end: {:?}",
            r.flight.phase()
        );
    }
    (rec.ticks.take().unwrap(), peak, rec)
}

#[test]
fn the_reference_never_jumps_into_out_of_or_at_a_pause_of_a_mission() {
    let (ticks, peak_deg, rec) = fly_with_a_pause(1.45, false);
    // The first tick's reference is where the drone hovers (1.45 m), not the lap's first point (0.5 m).
    let first = ticks[0].record;
    assert!(
        (first.reference.z - first.state[1]).abs() < 0.05 && first.reference.z > 1.2,
        "the move starts where the drone is: {first:?}"
    );
    // Between control ticks (5 ms) the reference moves by millimetres; across the pause (where the drone's
    // own hover held it) by what the drone drifted, a few centimetres.
    let mut worst_step: f64 = 0.0;
    let mut worst_gap: f64 = 0.0;
    for w in ticks.windows(2) {
        let (a, b) = (w[0].record, w[1].record);
        assert!(b.t_ns > a.t_ns, "the mission clock only goes forward");
        let step = (b.reference.x - a.reference.x).hypot(b.reference.z - a.reference.z);
        if w[1].at - w[0].at <= Duration::from_micros(5001) {
            worst_step = worst_step.max(step);
        } else {
            worst_gap = worst_gap.max(step);
        }
    }
    assert!(
        worst_step < 0.005,
        "the reference stepped {worst_step} m in a tick"
    );
    assert!(
        worst_gap < 0.05,
        "the reference jumped {worst_gap} m across the pause"
    );
    // The pitch reference stays small throughout: into the lap, at the pause, back, and at the lap's end.
    let theta_d_max = ticks
        .iter()
        .map(|t| t.record.control.theta_d.abs().to_degrees())
        .fold(0.0, f64::max);
    assert!(theta_d_max < 2.0, "theta_d reached {theta_d_max} deg");
    // The story: into the lap, to a stop for the pause, back, to a stop at the end.
    let whys: Vec<&str> = rec
        .events
        .iter()
        .filter_map(|(_, e)| match e {
            FlightEvent::SmoothMove { why, .. } => Some(*why),
            _ => None,
        })
        .collect();
    assert_eq!(
        whys,
        [
            "into the mission",
            "to a stop for the pause",
            "back to the mission",
            "to a stop at the end"
        ]
    );
    // A smooth pause pitches the drone less than braking at once with the drone's own hover.
    let (_, at_once_deg, _) = fly_with_a_pause(1.45, true);
    println!(
        "peak |pitch| after the pause: smooth {peak_deg:.3} deg, at once {at_once_deg:.3} deg; theta_d max {theta_d_max:.3} deg; steps {worst_step:.4} m, across the pause {worst_gap:.4} m"
    );
    assert!(
        peak_deg < at_once_deg,
        "smooth {peak_deg} deg, at once {at_once_deg} deg"
    );
}
