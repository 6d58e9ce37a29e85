//! A flight saved to `.rrd` through the Rerun SDK and read back, and what it costs on disk.

use crate::common;
use common::RunExt;
use common::*;

use std::path::Path;

use pvtol_station::readback;
use pvtol_station::telemetry::SCALARS;

fn json(out: &std::process::Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim()).unwrap_or_else(|e| {
        panic!(
            "not JSON ({e}): {text}\nstderr: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

#[test]
fn saved_flight_holds_every_entity_per_tick_and_check_recomputes_the_rms() {
    let dir = scratch("ellipse");
    let rrd = dir.join("ellipse.rrd");
    let out = bin()
        .args(["fly", "missions/ellipse.toml", "--json", "--save"])
        .arg(&rrd)
        .run_ok();
    let fly = json(&out);
    let ticks = fly["ticks"].as_u64().unwrap();
    assert_eq!(ticks, 24_001);
    // The bytes it needs: at most 3 MB a minute on the ideal model (5.97 MB for the 2-minute lap
    // when measured; 15.1 MB in layout 2), in 264 chunks (898 in layout 2; 147 of them the blueprint's):
    // ticks in chunks of 2000 rows, what is logged row by row flushed with them.
    let l = readback::layout(&rrd).unwrap();
    assert!(l.bytes <= 6_000_000, "{l:?}");
    assert!(l.chunks <= 300, "{l:?}");
    // The layout is the flight's, not the machine's: the same lap flown with the SDK told to flush every
    // millisecond of wall time (as a slow machine's 200 ms ticks would, many times over; this CI once saw
    // 252 chunks where a quiet machine wrote 246) is laid out in the very same chunks.
    let slow = dir.join("ellipse-1ms.rrd");
    bin()
        .args(["fly", "missions/ellipse.toml", "--save"])
        .arg(&slow)
        .env("RERUN_FLUSH_TICK_SECS", "0.001")
        .run_ok();
    let s = readback::layout(&slow).unwrap();
    assert_eq!(s.chunks, l.chunks, "{s:?} against {l:?}");
    assert!(
        s.bytes.abs_diff(l.bytes) < l.bytes / 100,
        "{s:?} against {l:?}"
    );

    let rec = readback::read(&rrd).unwrap();
    for (entity, _) in SCALARS {
        let name = entity.path;
        let s = rec
            .temporal
            .get(name)
            .unwrap_or_else(|| panic!("no {name} in the recording"));
        assert_eq!(s.t_ns.len() as u64, ticks, "{name}: samples");
        assert_eq!(s.values.len() as u64, ticks, "{name}: values");
        assert_eq!(
            s.t_ns[1] - s.t_ns[0],
            5_000_000,
            "{name}: one sample per 5 ms tick"
        );
    }
    assert_eq!(
        rec.temporal["world/drone"].t_ns.len() as u64,
        ticks.div_ceil(pvtol_station::telemetry::Telemetry::POSE_EVERY),
        "the drawn pose every 8th tick (25 Hz)"
    );
    // The trail: one entity per minute of the two-minute lap (and the tick at 120 s starting a third), each
    // segment starting where the last one ended.
    let segments: Vec<&String> = rec
        .temporal
        .keys()
        .filter(|k| k.starts_with("world/trail/"))
        .collect();
    assert_eq!(
        segments,
        ["world/trail/0000", "world/trail/0001", "world/trail/0002"],
        "{:?}",
        rec.temporal.keys().collect::<Vec<_>>()
    );
    assert!(rec.temporal.contains_key("gains/z/k1") && rec.temporal.contains_key("events"));
    for s in ["world/reference", "world/waypoints"] {
        assert!(
            rec.static_entities.iter().any(|e| e == s),
            "{s} missing: {:?}",
            rec.static_entities
        );
    }
    // Decoded values are the flight's: the reference at t = 30 s is the paper's ellipse.
    let k = 6000;
    let t = rec.temporal["reference/x"].t_ns[k] as f64 * 1e-9;
    assert!((t - 30.0).abs() < 1e-12);
    assert!(
        (rec.temporal["reference/x"].values[k] - 3.0 * (std::f64::consts::PI * t / 60.0).sin())
            .abs()
            < 1e-12
    );
    assert!(
        (rec.temporal["reference/z"].values[k] - (1.5 - (std::f64::consts::PI * t / 60.0).cos()))
            .abs()
            < 1e-12
    );
    assert_eq!(rec.static_scalars.get("mission/settle_time_s"), Some(&5.0));

    let out = bin().args(["check", "--json"]).arg(&rrd).run_ok();
    let check = json(&out);
    for field in [
        "rms_position_error_m",
        "max_position_error_m",
        "max_abs_theta_deg",
        "max_u_n",
        "thrust_impulse_ns",
    ] {
        let (a, b) = (fly[field].as_f64().unwrap(), check[field].as_f64().unwrap());
        assert!(
            (a - b).abs() <= 1e-9 * a.abs(),
            "{field}: fly {a} vs check {b}"
        );
    }

    // Bounds: a tight bound fails with exit 1 and names the metric.
    let out = bin()
        .args(["check", "--max-rms-m", "1e-6"])
        .arg(&rrd)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("RMS position error"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    bin()
        .args([
            "check",
            "--max-rms-m",
            "0.01",
            "--max-theta-deg",
            "12",
            "--max-saturation",
            "0",
        ])
        .arg(&rrd)
        .run_ok();

    // A recording is never overwritten.
    let before = std::fs::metadata(&rrd).unwrap().len();
    let out = bin()
        .args(["fly", "missions/hover.toml", "--save"])
        .arg(&rrd)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("already exists"));
    assert_eq!(std::fs::metadata(&rrd).unwrap().len(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_rejects_files_that_are_not_recordings() {
    let dir = scratch("bad-rrd");
    let bad = dir.join("bad.rrd");
    std::fs::write(&bad, b"this is not an rrd file").unwrap();
    let out = bin().arg("check").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.rrd") && err.contains("not a readable Rerun recording"),
        "{err}"
    );
    let missing = readback::read(Path::new("/nonexistent/x.rrd")).unwrap_err();
    assert!(missing.to_string().contains("no such recording"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Flies `laps` two-minute laps of the ellipse on the in-process emulated AR.Drone, recorded to an `.rrd`
/// whose trail segments are `segment_ticks` long; returns the file's size in bytes and the trail points sent.
fn recording_bytes(dir: &Path, laps: u32, segment_ticks: u64) -> (u64, u64) {
    use pvtol_station::control::default_gains;
    use pvtol_station::link::flight::{DroneFlight, FlightConfig};
    use pvtol_station::mission::Mission;
    use pvtol_station::sim::ardrone::EmulatorConfig;
    use pvtol_station::sim::inproc::InProcess;
    use pvtol_station::telemetry::{self, DroneRecorder, Targets, Telemetry};
    let path = dir.join(format!("laps-{laps}-{segment_ticks}.toml"));
    std::fs::write(
        &path,
        format!(
            "name = \"{laps} laps\"\n[[segment]]\nkind = \"ellipse\"\ncenter = {{ x = 0.0, z = 1.5 }}\n\
             semi_axes = {{ x = 3.0, z = 1.0 }}\nperiod_s = 120.0\nlaps = {laps}\n"
        ),
    )
    .unwrap();
    let m = Mission::load(&path).unwrap();
    let rrd = dir.join(format!("laps-{laps}-{segment_ticks}.rrd"));
    let targets = Targets {
        save: Some(rrd.clone()),
        connect: None,
    };
    let stream = telemetry::open_stream(&targets, &m.name).unwrap();
    let tel = Telemetry::new(stream, &m, &crate::support::test_info(&m))
        .unwrap()
        .with_trail_segment_ticks(segment_ticks);
    let mut rec = DroneRecorder::new(m.settle_time_s, Some(tel));
    let flight = DroneFlight::new(
        &m,
        default_gains(),
        FlightConfig::default(),
        InProcess::drone_navdata_addr(),
    );
    let emulator = EmulatorConfig {
        // A battery that lasts the flight (the AR.Drone's 11.1 Wh lasts about 12 minutes in hover).
        power: pvtol_station::params::PowerParams {
            battery_wh: 60.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut rig = InProcess::new(flight, emulator, Default::default(), 1);
    rig.run(
        &mut rec,
        std::time::Duration::from_secs(u64::from(laps) * 120 + 120),
    )
    .unwrap();
    rec.finish();
    let points = rec.telemetry.as_ref().unwrap().trail_points_sent();
    let back = readback::read(&rrd).unwrap();
    // Every tick recorded: the laps and the smooth moves into and out of them.
    crate::support::assert_ticks(
        back.temporal["pose/x"].values.len() as u64,
        f64::from(laps) * 120.0,
        &rec,
    );
    (std::fs::metadata(&rrd).unwrap().len(), points)
}

#[test]
fn a_recording_grows_linearly_with_the_flight() {
    let dir = scratch("linear");
    let per_min = |laps: u32, segment_ticks: u64| {
        let (bytes, points) = recording_bytes(&dir, laps, segment_ticks);
        let minutes = 2.0 * f64::from(laps);
        (bytes as f64 / minutes, points as f64 / minutes)
    };
    let minute = pvtol_station::telemetry::Telemetry::TRAIL_SEGMENT_TICKS;
    // The three flights at once (one per core; the unsegmented one only counts trail points).
    let ((short, short_points), (long, long_points), (_, old_points)) = std::thread::scope(|s| {
        let a = s.spawn(|| per_min(1, minute));
        let b = s.spawn(|| per_min(5, minute));
        let c = s.spawn(|| per_min(5, u64::MAX / 2));
        (a.join().unwrap(), b.join().unwrap(), c.join().unwrap())
    });
    eprintln!(
        "recording of the emulated drone: {short:.0} bytes per minute over 2 minutes, {long:.0} over 10 minutes; \
         trail points sent per minute {short_points:.0} and {long_points:.0}"
    );
    // The trail's cost per minute does not grow with the flight (a segment per minute; with the whole trail
    // re-logged every second, as before the segments, it grows with the flight's length).
    assert!(
        long_points <= short_points * 1.02,
        "{long_points} vs {short_points} trail points per minute"
    );
    assert!(
        old_points > long_points * 4.0,
        "{old_points} trail points per minute unsegmented"
    );
    // And the file: a minute of a long flight costs no more than a minute of a short one. (Unsegmented, a minute cost 9.09 MB over 2 minutes
    // and 13.74 MB over 30, but only 4 % more at 10 minutes than at 2: the trail points tell the two apart.)
    assert!(long <= short * 1.05, "{long} vs {short} bytes per minute");
    // And at most 5 MB a minute for a flight through the link (4.94 and 4.61 MB when measured, with the
    // yaw and lateral loops' signals; 3.8 and 3.5 MB before them; 14.5 MB in layout 2).
    assert!(
        short <= 5.0e6 && long <= 5.0e6,
        "{short} and {long} bytes per minute"
    );
    // The viewer sees the whole 10-minute flight: every plot's time axis spans the recording (the
    // stock viewer's default for data longer than a minute is the cursor +-30 s), and the take-off's and
    // landing's packets are not joined by a line across the mission.
    let v = viewer_facts(&dir.join(format!("laps-5-{minute}.rrd")));
    assert!(v.time_series_views >= 10, "{v:?}");
    assert_eq!(v.whole_time_axes, v.time_series_views, "{v:?}");
    let (tick_chunks, tick_rows) = v.chunks["ticks"];
    assert!(
        tick_rows >= 1000 * tick_chunks,
        "{tick_rows} rows in {tick_chunks} chunks"
    );
    let back = readback::read(&dir.join(format!("laps-5-{minute}.rrd"))).unwrap();
    let first_tick_ns = back.link["forces/u"].t_ns[0];
    let last_tick_ns = *back.link["forces/u"].t_ns.last().unwrap();
    let packets = &back.link["navdata/battery"].t_ns;
    assert!(
        packets[0] < first_tick_ns && *packets.last().unwrap() > last_tick_ns,
        "packets before and after the ticks"
    );
    assert_eq!(
        v.clears,
        vec![
            ("packets".to_owned(), Some(first_tick_ns)),
            (
                "ticks".to_owned(),
                packets.iter().copied().find(|&t| t > last_tick_ns)
            ),
        ],
        "{v:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_gain_change_keeps_its_level_in_the_recording() {
    use pvtol_station::record::{FlightObserver, Level};
    let dir = scratch("gain-level");
    let path = dir.join("gains.rrd");
    let m = common::mission("hover.toml");
    let targets = pvtol_station::telemetry::Targets {
        save: Some(path.clone()),
        connect: None,
    };
    let rec = pvtol_station::telemetry::open_stream(&targets, "gain level").unwrap();
    let mut t =
        pvtol_station::telemetry::Telemetry::new(rec, &m, &crate::support::test_info(&m)).unwrap();
    let g = pvtol_station::control::default_gains();
    t.gains_changed(0, &g, "initial gains", Level::Info);
    t.gains_changed(
        1_000_000_000,
        &g,
        "Kz1 5.766 -> 20 (window), breaking Kz1 + Kz3 <= B_z",
        Level::Warn,
    );
    t.finish();
    t.stream().flush_blocking().unwrap();
    drop(t);
    let events = pvtol_station::readback::read(&path).unwrap().events();
    let level_of = |what: &str| {
        events
            .iter()
            .find(|e| e.text.contains(what))
            .map(|e| e.level.clone())
    };
    assert_eq!(
        level_of("initial gains").as_deref(),
        Some("INFO"),
        "{events:?}"
    );
    assert_eq!(level_of("breaking").as_deref(), Some("WARN"), "{events:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_real_time_recording_has_each_event_on_disk_when_it_happens() {
    use pvtol_station::control::default_gains;
    use pvtol_station::files::Source;
    use pvtol_station::mission::Mission;
    use pvtol_station::record::Level;
    use pvtol_station::telemetry::info::{FlightInfo, ModelInfo};
    use pvtol_station::telemetry::{Targets, Telemetry, open_stream};
    use std::time::{Duration, Instant};
    let dir = scratch("events-at-once");
    let m = Mission::from_source(&Source::from_text(
        "hover.toml",
        "[[segment]]\nkind = \"hover\"\nz = 1.0\nduration_s = 5.0\n",
    ))
    .unwrap();
    let size = |p: &Path| std::fs::metadata(p).map_or(0, |m| m.len());
    // Until `deadline`, whether the file grew past `from` bytes.
    let grows = |p: &Path, from: u64, deadline: Duration| {
        let t0 = Instant::now();
        while t0.elapsed() < deadline {
            if size(p) > from {
                return true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        false
    };
    for real_time in [false, true] {
        let path = dir.join(format!("events-{real_time}.rrd"));
        let targets = Targets {
            save: Some(path.clone()),
            connect: None,
        };
        let rec = open_stream(&targets, "events").unwrap();
        let info = FlightInfo::new(&m, &default_gains(), "the test", ModelInfo::Ideal);
        let mut t = Telemetry::new(rec, &m, &info).unwrap();
        if real_time {
            t = t.flushing_each_event();
        }
        // The recording's info is on disk before anything is flown.
        assert!(grows(&path, 0, Duration::from_secs(5)), "no info written");
        std::thread::sleep(Duration::from_millis(200));
        let before = size(&path);
        t.event(1_000_000, Level::Warn, "link lost");
        // A flight in real time has the event on disk at once; one as fast as the machine goes sends it with
        // its next 10 s of ticks (its layout the flight's, not the wall clock's).
        let grew = grows(
            &path,
            before,
            Duration::from_secs(if real_time { 5 } else { 1 }),
        );
        assert_eq!(
            grew,
            real_time,
            "real time {real_time}: {before} -> {} bytes",
            size(&path)
        );
        pvtol_station::record::FlightObserver::finish(&mut t);
    }
}
