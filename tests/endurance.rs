//! A 30-minute flight behind the window, in accelerated time: the window's plot history and event log stay
//! within their bounds, and the process's memory stops growing once they are full. (A test binary of its own,
//! so that no other test shares the process whose memory it reads.)

// This binary uses three of the window helpers and one of the shared ones; the rest serve the real-time
// binary.
#[allow(dead_code)]
mod common;
#[allow(dead_code)]
#[path = "realtime/ui.rs"]
mod ui;
use ui::{app_on, harness, take_off_and_start};

use std::time::{Duration, Instant};

use pvtol_station::app::App;
use pvtol_station::app::panels::History;
use pvtol_station::sim::ardrone::EmulatorConfig;

/// Resident memory of this process, bytes (Linux).
fn rss_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm");
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|p| p.parse().ok())
        .expect("resident pages");
    pages * 4096
}

#[test]
fn a_30_minute_flight_keeps_the_window_s_memory_bounded() {
    let dir = common::scratch("endurance");
    let path = dir.join("fifteen-laps.toml");
    // Fifteen laps of the paper's ellipse: 1800 s.
    std::fs::write(
        &path,
        "name = \"fifteen laps\"\n\n[[segment]]\nkind = \"ellipse\"\ncenter = { x = 0.0, z = 1.5 }\n\
         semi_axes = { x = 3.0, z = 1.0 }\nperiod_s = 120.0\nlaps = 15\n",
    )
    .unwrap();
    // The emulator at 12 times the wall clock (150 s for the 30 minutes: the window's history, 6000 snapshots
    // at 50 a second, fills up after 120 s), with a battery that lasts 50 minutes
    // (the default drains 6 % a minute, as an AR.Drone's does).
    let emulator = EmulatorConfig {
        // A battery that lasts the flight (the AR.Drone's 11.1 Wh lasts about 12 minutes in hover).
        power: pvtol_station::params::PowerParams {
            battery_wh: 60.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut h = harness(app_on(&path, 12.0, emulator));
    take_off_and_start(&mut h);
    let mission_time = |a: &App| a.snapshot.as_ref().map_or(0.0, |s| s.mission_time_s);
    let started = Instant::now();
    let (mut rss_600, mut max_rows, mut max_events) = (0, 0, 0);
    let mut peak_after_600 = 0;
    loop {
        h.step();
        std::thread::sleep(Duration::from_millis(5));
        let a = h.state();
        max_rows = max_rows.max(a.history.rows.len());
        max_events = max_events.max(a.log.lines.len());
        let t = mission_time(a);
        if t >= 600.0 {
            let rss = rss_bytes();
            if rss_600 == 0 {
                rss_600 = rss;
            }
            peak_after_600 = peak_after_600.max(rss);
        }
        if a.log.contains("mission complete") {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "the 30-minute mission did not complete: mission time {t:.0} s, phase {:?}, last events {:?}",
            a.snapshot.as_ref().map(|s| s.phase),
            a.log
                .lines
                .iter()
                .rev()
                .take(5)
                .map(ToString::to_string)
                .collect::<Vec<_>>()
        );
    }
    let growth = peak_after_600.saturating_sub(rss_600);
    println!(
        "our panels (App::show, debug build): {}",
        h.state().frames.report()
    );
    println!(
        "30-minute flight at 12x in {:.0} s: history {max_rows} rows (cap {}), event log {max_events} lines, \
         memory {:.1} MiB at 10 min, peak {:.1} MiB after (growth {:.2} MiB)",
        started.elapsed().as_secs_f64(),
        History::CAPACITY,
        rss_600 as f64 / 1048576.0,
        peak_after_600 as f64 / 1048576.0,
        growth as f64 / 1048576.0
    );
    assert_eq!(
        max_rows,
        History::CAPACITY,
        "the history filled up and stayed at its cap"
    );
    assert!(max_events <= pvtol_station::app::panels::LogPanel::LINES);
    assert!(
        growth < 16 * 1024 * 1024,
        "memory grew {growth} bytes between minute 10 and the end of the flight"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
