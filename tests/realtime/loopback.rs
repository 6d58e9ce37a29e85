//! End to end over real UDP on loopback: the emulated drone behind tokio sockets on ephemeral ports, the
//! ground station flying missions to it in real time.

use crate::common;
use common::*;

use crate::sim_drone::SimDrone;

use std::time::Duration;

use pvtol_station::control::default_gains;
use pvtol_station::link::flight::{DroneFlight, FlightConfig};
use pvtol_station::link::udp;
use pvtol_station::mission::Mission;
use pvtol_station::telemetry::DroneRecorder;

/// Flies `m` over UDP loopback against an emulated drone in this process; returns the recorder.
fn fly_over_loopback(m: &Mission) -> DroneRecorder {
    let sim = SimDrone::start();
    let drone = sim.address();
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let mut flight = DroneFlight::new(m, default_gains(), FlightConfig::default(), drone.navdata());
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    rec.ticks = Some(Vec::new());
    let shared = sim.drone.clone();
    let truth = move || {
        let d = shared.lock().unwrap();
        let t = d.truth();
        (t.pos[0], t.pos[2], t.theta)
    };
    rt.block_on(udp::fly(
        &mut flight,
        drone,
        &mut rec,
        Some(&truth),
        std::future::pending(),
    ))
    .unwrap();
    assert_eq!(flight.error(), None, "{:?}", rec.events);
    rec
}

#[test]
fn ellipse_over_udp_takes_off_flies_the_lap_and_lands_within_10_cm_of_the_truth() {
    let m = mission("ellipse.toml");
    let rec = fly_over_loopback(&m);
    let s = rec.truth_metrics.summary();
    eprintln!(
        "ellipse over UDP: true RMS after settling {:.4} m (estimate {:.4} m)",
        s.rms_position_error_m,
        rec.metrics.summary().rms_position_error_m
    );
    assert!(
        s.ticks >= 23_900,
        "the whole lap was flown: {} ticks",
        s.ticks
    );
    assert!(
        s.rms_position_error_m < 0.10,
        "true RMS after settling {} m",
        s.rms_position_error_m
    );
    // The whole story, in order, every event at the information level: no failsafe, nothing ignored.
    assert_eq!(kinds(&rec), UNATTENDED_FLIGHT, "{:?}", rec.events);
    assert!(
        rec.events
            .iter()
            .all(|(_, e)| e.level() == pvtol_station::record::Level::Info)
    );
}

#[test]
fn positioning_over_udp_reaches_every_setpoint_within_15_cm_of_the_truth() {
    let m = mission("positioning.toml");
    let rec = fly_over_loopback(&m);
    let ticks = rec.ticks.unwrap();
    for (t0, t1, x, z) in m.setpoint_windows() {
        let last = ticks
            .iter()
            .rev()
            .find(|t| t.record.t_s() < t1 - 0.01 && t.record.t_s() >= t0)
            .unwrap();
        let (tx, tz, _) = last.truth.unwrap();
        let err = (x - tx).hypot(z - tz);
        eprintln!("positioning over UDP: set-point ({x}, {z}) from {t0} s: true error {err:.4} m");
        assert!(
            err < 0.15,
            "set-point ({x}, {z}) at {t0} s: true error {err} m"
        );
    }
}

#[test]
fn the_binaries_fly_hover_through_sim_drone_and_record_the_link() {
    let dir = scratch("loopback-hover");
    let truth_rrd = dir.join("truth.rrd");
    let truth_arg = truth_rrd.display().to_string();
    let sim = crate::sim_drone::SimDroneProcess::start(&["--seed", "3", "--save", &truth_arg]);
    let rrd = dir.join("hover.rrd");
    let out = bin()
        .args(["fly", "missions/hover.toml"])
        .args(sim.drone_args())
        .args(["--json", "--save"])
        .arg(&rrd)
        .output()
        .unwrap();
    // Ctrl-C ends sim-drone and finishes its own recording of the truth.
    let sim_status = sim.interrupt();
    assert!(sim_status.success(), "sim-drone: {sim_status:?}");
    let truth = pvtol_station::readback::read(&truth_rrd).unwrap();
    let z = &truth.temporal["truth/z"].values;
    let peak = z.iter().copied().fold(0.0, f64::max);
    assert!(z.len() > 2000, "{} truth samples", z.len());
    assert!(
        peak > 0.8 && z.last().is_some_and(|z| *z < 0.05),
        "climbed to {peak} m, ended at {:?}",
        z.last()
    );
    // `check` names what the truth recording is instead of looking for a flight in it.
    let o = crate::common::bin()
        .arg("check")
        .arg(&truth_rrd)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("this is `sim-drone --save`'s recording"),
        "{err}"
    );
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The hover mission's take-off and landing are the drone's own; the 10 s hold is the mission.
    let ticks = report["ticks"].as_u64().unwrap();
    assert!(
        crate::support::ticks_match_json(ticks, 10.0, &report),
        "{ticks}"
    );
    let events = report["events"].as_array().unwrap();
    let last = events.last().unwrap();
    assert_eq!(
        (
            last["event"].as_str(),
            last["level"].as_str(),
            last["text"].as_str()
        ),
        (Some("landed"), Some("INFO"), Some("landed")),
        "{events:?}"
    );
    assert!(report["rms_position_error_m"].as_f64().unwrap() < 0.05);
    let back = pvtol_station::readback::read(&rrd).unwrap();
    for e in LINK_ENTITIES.into_iter().chain(["pose/x", "forces/u"]) {
        assert_eq!(back.temporal[e].values.len() as u64, ticks, "{e}");
    }
    let rate = &back.temporal["link/rate_hz"].values;
    assert!(
        rate[rate.len() / 2] > 12.0 && rate[rate.len() / 2] < 18.0,
        "demo navdata at about 15 Hz: {}",
        rate[rate.len() / 2]
    );
    let battery = &back.temporal["navdata/battery"].values;
    assert!(battery.iter().all(|b| *b > 90.0 && *b <= 100.0));
    // From the first packet, on the link's timeline: the navdata before the take-off and the commands.
    let link_pose = &back.link["pose/x"];
    assert!(
        link_pose.t_ns[0] < 1_000_000_000 && link_pose.t_ns.len() as u64 > ticks + 30,
        "{} samples on link_time from {} ns, {ticks} ticks",
        link_pose.t_ns.len(),
        link_pose.t_ns[0]
    );
    let at = &back.link["commands/at"].texts;
    assert!(at.iter().any(|t| t.contains("(take off)")), "{at:?}");
    // The camera: sim-drone films its world at 15 fps on its video port and the flight records it, from an
    // IDR on, every frame in order; the frames decode (OpenH264) to the emulator's 640x360 picture.
    let video = &back.video["camera/front"];
    let v = video.facts();
    let flown_s = (back.link["pose/x"].t_ns.last().unwrap() - link_pose.t_ns[0]) as f64 * 1e-9;
    eprintln!("the camera over {flown_s:.1} s of flight: {v:?}");
    assert!(
        v.duration_s > 0.8 * flown_s && (12.0..18.0).contains(&v.fps),
        "{v:?} over a flight of {flown_s:.1} s"
    );
    assert!(video.samples[0].1, "the first frame is an IDR");
    assert_eq!(v.gaps, 0, "{v:?}");
    assert!(
        v.keyframes * 15 >= v.frames - 15,
        "an IDR every 15 frames: {v:?}"
    );
    let mut decoder = openh264::decoder::Decoder::new().unwrap();
    let mut pictures = 0;
    for (_, _, au) in &video.samples {
        if let Some(pic) = decoder.decode(au).unwrap() {
            use openh264::formats::YUVSource as _;
            assert_eq!(pic.dimensions(), (640, 360));
            pictures += 1;
        }
    }
    assert_eq!(pictures, v.frames, "every frame decodes");
    let events = back.events();
    assert!(
        events
            .iter()
            .any(|e| e.text == "video: connected to the camera"),
        "{events:?}"
    );
    // A drone over UDP cannot be re-flown exactly, and `check --refly` says so...
    let out = bin()
        .args(["check", rrd.to_str().unwrap(), "--refly"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("it was flown on a drone over UDP at 127.0.0.1:")
            && err.contains("cannot be re-flown exactly; `--refly --on ardrone`"),
        "{err}"
    );
    // ...and offers the same mission and gains on the emulator, the metrics side by side.
    let out = bin()
        .args(["check", rrd.to_str().unwrap(), "--refly", "--on", "ardrone"])
        .run_ok();
    let text = String::from_utf8_lossy(&out.stdout);
    let rms = text
        .lines()
        .find(|l| l.trim_start().starts_with("RMS error after settle"))
        .unwrap();
    let v: Vec<f64> = rms
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    let recorded = report["rms_position_error_m"].as_f64().unwrap();
    assert!(
        v.len() == 3 && (v[0] - recorded).abs() < 1e-6 && v[1] > 0.0 && v[1] < 0.05,
        "{rms}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_drone_that_does_not_answer_is_a_clear_error() {
    // Bind a socket and never answer on it.
    let silent = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = silent.local_addr().unwrap().port().to_string();
    let started = std::time::Instant::now();
    let dir = scratch("loopback-silent");
    let rrd = dir.join("silent.rrd");
    let out = bin()
        .args([
            "fly",
            "missions/hover.toml",
            "--drone",
            "127.0.0.1",
            "--at-port",
            &port,
            "--navdata-port",
            &port,
            "--save",
        ])
        .arg(&rrd)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("the drone did not answer within 5.0 s: no navdata at all"),
        "{err}"
    );
    // The recording of a flight that never heard the drone: its wake-ups and the error, at their times.
    let back = pvtol_station::readback::read(&rrd).unwrap();
    let events = back.events();
    let last = events.iter().rev().find(|e| e.level == "ERROR").unwrap();
    assert!(
        last.text.contains("did not answer within 5.0 s") && last.link_s.is_some_and(|t| t > 5.0),
        "{events:?}"
    );
    let at = &back.link["commands/at"].texts;
    assert!(at.iter().any(|t| t.contains("(wake-up)")), "{at:?}");
    let out = bin()
        .args(["check", rrd.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("the mission never started: flight failed: the drone did not answer"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
    assert!(started.elapsed() < Duration::from_secs(30));
    // It did try: wake-ups arrived on the navdata port.
    silent
        .set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let mut buf = [0u8; 64];
    let mut wakes = 0;
    while let Ok(n) = silent.recv(&mut buf) {
        wakes += usize::from(buf[..n] == [1, 0, 0, 0]);
    }
    assert!(wakes >= 10, "{wakes} wake-ups");
}

/// A recorded flight replayed over real UDP sockets (the drone's packets sent at their times, four (the
/// synthetic flight) or eight (the real one) times faster than flown): the same verdicts as in process. The synthetic flight always, the real one where this
/// machine has it.
#[test]
fn a_recorded_flight_replayed_over_udp_keeps_its_heading_across_the_take_off_jump() {
    use pvtol_station::metrics::estimate;
    use pvtol_station::sim::replay::log::{Columns, FlightLog};
    use pvtol_station::sim::replay::{ReplayOptions, udp::replay_udp};
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let dir = common::scratch("replay-udp");
    let synthetic = dir.join("flight.csv");
    std::fs::write(&synthetic, common::synthetic_flight_csv()).unwrap();
    let mut logs = vec![(synthetic, 4.0, 0.05, 0.1)];
    if let Some(real) = common::real_flight() {
        logs.push((real, 8.0, 0.30, 0.5));
    }
    for (path, speed, rms_m, max_m) in logs {
        let log = FlightLog::read(&path, &Columns::default()).unwrap();
        for full in [false, true] {
            let opts = ReplayOptions {
                full,
                loss: 0.1,
                seed: 7,
            };
            let r = rt.block_on(replay_udp(&log, &opts, speed)).unwrap();
            let e = estimate::compare(&log, &r).unwrap();
            let case = format!("{}, full {full}", path.display());
            eprintln!("over UDP, {case}: {e:?}");
            assert!(
                r.arrived * 10 >= r.sent * 8,
                "{case}: {} of {}",
                r.arrived,
                r.sent
            );
            assert_eq!(r.heading_jumps.len(), 1, "{case}: {:?}", r.heading_jumps);
            assert!(e.horizontal_rms_m <= rms_m, "{case}: {e:?}");
            assert!(e.horizontal_max_m <= max_m, "{case}: {e:?}");
        }
    }
}
