//! A recorded flight replayed through the station's link and estimator, in process: the synthetic flight of
//! the real one's shape (always), and the real AR.Drone 2.0 flight with motion-capture truth where this
//! machine has it. At the demo and the full rate, with and without losses; the take-off heading jump
//! recognised as the drone's reference moving, a real turn as fast as a drone turns followed.

use std::path::Path;

use crate::common::{self, RunExt as _};

use pvtol_station::metrics::estimate::{self, EstimateReport};
use pvtol_station::sim::replay::log::{Columns, FlightLog};
use pvtol_station::sim::replay::{self, ReplayOptions};

/// The rates and losses every log is replayed at: (full stream, loss, seed).
const CASES: [(bool, f64, u64); 8] = [
    (false, 0.0, 1),
    (false, 0.1, 1),
    (false, 0.1, 2),
    (false, 0.1, 3),
    (true, 0.0, 1),
    (true, 0.1, 1),
    (true, 0.1, 2),
    (true, 0.1, 3),
];

fn synthetic() -> FlightLog {
    let dir = common::scratch("synthetic-flight");
    let p = dir.join("flight.csv");
    std::fs::write(&p, common::synthetic_flight_csv()).unwrap();
    FlightLog::read(&p, &Columns::default()).unwrap()
}

fn replayed(log: &FlightLog, full: bool, loss: f64, seed: u64) -> (replay::Replay, EstimateReport) {
    let opts = ReplayOptions { full, loss, seed };
    let r = replay::replay_in_process(log, &opts);
    let e = estimate::compare(log, &r).expect("a log with truth");
    (r, e)
}

#[test]
fn the_take_off_heading_jump_is_the_reference_moving_and_a_fast_real_turn_is_followed() {
    let log = synthetic();
    let (jump_s, jump_deg) = common::SYNTHETIC_JUMP;
    for (full, loss, seed) in CASES {
        let case = format!("full {full}, loss {loss}, seed {seed}");
        let (r, e) = replayed(&log, full, loss, seed);
        // One jump, the take-off's, confirmed within 0.35 s (three packets at 15 Hz, a loss or two).
        assert_eq!(r.heading_jumps.len(), 1, "{case}: {:?}", r.heading_jumps);
        let (t, from, to) = r.heading_jumps[0];
        assert!((jump_s..jump_s + 0.35).contains(&t), "{case}: at {t} s");
        let moved = (to - from + 180.0).rem_euclid(360.0) - 180.0;
        assert!((moved - jump_deg).abs() < 3.0, "{case}: {from} -> {to}");
        // The fast turn dropped nothing: what was dropped is the jump's packets before they confirmed it.
        assert!(r.dropped <= 2, "{case}: {} dropped", r.dropped);
        // The estimate's heading carries on through the jump and follows the turn; the dead reckoning with it.
        assert!(e.heading_max_deg < 3.0, "{case}: {e:?}");
        assert!(e.horizontal_max_m < 0.1, "{case}: {e:?}");
        assert!(e.horizontal_rms_m < 0.05, "{case}: {e:?}");
    }
    // The turn happened: the truth's heading moved by 175 deg in a second.
    let at = |t: f64| estimate::truth_at(&log, t).unwrap().yaw_deg;
    let turned = at(common::SYNTHETIC_TURN_S + 1.0) - at(common::SYNTHETIC_TURN_S);
    assert!((-180.0..-170.0).contains(&turned), "{turned}");
}

#[test]
fn navdata_counts_yaw_clockwise_and_the_synthetic_velocities_read_true() {
    let facts = estimate::log_facts(&synthetic()).unwrap();
    assert!(facts.yaw_rate_r_clockwise > 0.99, "{facts:?}");
    assert!((facts.vy_gain - 1.0).abs() < 0.02, "{facts:?}");
}

#[test]
fn the_real_flight_estimate_stays_within_0_30_m_rms_and_0_5_m_at_every_rate() {
    let Some(p) = common::real_flight() else {
        return;
    };
    let log = FlightLog::read(&p, &Columns::default()).unwrap();
    assert!(log.has_truth());
    for (full, loss, seed) in CASES {
        let case = format!("full {full}, loss {loss}, seed {seed}");
        let (r, e) = replayed(&log, full, loss, seed);
        eprintln!("real flight, {case}: {e:?}");
        assert_eq!(r.heading_jumps.len(), 1, "{case}: {:?}", r.heading_jumps);
        let (t, from, to) = r.heading_jumps[0];
        assert!((4.56..5.0).contains(&t), "{case}: jump confirmed at {t} s");
        assert!(from < 0.0 && to > 130.0, "{case}: {from} -> {to}");
        assert!(e.horizontal_rms_m <= 0.30, "{case}: {e:?}");
        assert!(e.horizontal_max_m <= 0.5, "{case}: {e:?}");
        assert!(e.heading_rms_deg < 8.0, "{case}: {e:?}");
    }
    // The drone's yaw counts clockwise (the station reads it so): its rate against the truth's clockwise rate.
    let facts = estimate::log_facts(&log).unwrap();
    eprintln!("real flight: {facts:?}");
    assert!(facts.yaw_rate_r_clockwise > 0.9, "{facts:?}");
    // Navdata's velocities under-read the truth here; reported, not fitted.
    assert!((0.7..0.97).contains(&facts.vy_gain), "{facts:?}");
    // The drone's own hover loop against its drift: the figures the emulator's brake is checked against.
    // From 12 s: the log's README has the drone pushed 1.9 m by a wind from 6.5 to 10 s.
    let b = estimate::log_hover_brake(&log, 12.0).unwrap();
    eprintln!("real flight's hover brake: {b:?}");
    let (pitch, roll) = crate::emulator::REAL_HOVER_BRAKE_DEG_PER_MPS;
    assert!((b.pitch_deg_per_mps - pitch).abs() < 0.3, "{b:?}");
    assert!((b.roll_deg_per_mps - roll).abs() < 0.3, "{b:?}");
    assert!(b.pitch_r > 0.7 && b.roll_r < -0.7, "{b:?}");
}

#[test]
fn replay_is_a_command_with_json_bounds_and_clear_errors() {
    let dir = common::scratch("replay-command");
    let p = dir.join("flight.csv");
    std::fs::write(&p, common::synthetic_flight_csv()).unwrap();
    let out = common::bin()
        .args(["replay", p.to_str().unwrap(), "--loss", "0.1", "--json"])
        .run_ok();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["heading_jumps"].as_array().unwrap().len(), 1, "{v}");
    assert!(
        v["estimate"]["horizontal_rms_m"].as_f64().unwrap() < 0.05,
        "{v}"
    );
    assert!(
        v["facts"]["yaw_rate_r_clockwise"].as_f64().unwrap() > 0.99,
        "{v}"
    );
    let text = common::bin()
        .args(["replay", p.to_str().unwrap(), "--full"])
        .run_ok();
    let text = String::from_utf8_lossy(&text.stdout).into_owned();
    assert!(text.contains("heading jump confirmed at"), "{text}");
    assert!(text.contains("navdata counts yaw clockwise"), "{text}");
    // A bound the estimate misses fails the command.
    let o = common::bin()
        .args(["replay", p.to_str().unwrap(), "--max-rms-m", "0.000001"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    // A flag that does not apply, a bad cell, a missing column: exit 2, the file and line named.
    let o = common::bin()
        .args(["replay", p.to_str().unwrap(), "--speed", "4"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--udp"),
        "{o:?}"
    );
    let bad = dir.join("bad.csv");
    // The second sample's altitude is not a number.
    let mut lines: Vec<String> = common::synthetic_flight_csv()
        .lines()
        .map(str::to_owned)
        .collect();
    let cells: Vec<&str> = lines[2].split(',').collect();
    lines[2] = format!("{},oops,{}", cells[0], cells[2..].join(","));
    std::fs::write(&bad, lines.join("\n")).unwrap();
    let o = common::bin()
        .args(["replay", bad.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(err.contains("bad.csv:3:2: column nav_altitude_m"), "{err}");
    let o = common::bin()
        .args(["replay", p.to_str().unwrap(), "--column", "yaw=heading"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("no column \"heading\" (the yaw)"),
        "{o:?}"
    );
    assert!(Path::new(&p).is_file());
}
