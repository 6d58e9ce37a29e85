//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use pvtol_station::mission::Mission;

pub mod sim_drone;
pub mod ui;

/// A shipped mission, by file name.
pub fn mission(name: &str) -> Mission {
    Mission::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("missions")
            .join(name),
    )
    .unwrap()
}

/// The `pvtol-station` binary, run from the repository's top.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_pvtol-station"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// A fresh, empty scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("pvtol-station-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Entities a flight through the link records beyond those of the ideal runs (the list).
pub const LINK_ENTITIES: [&str; 14] = [
    "inputs/roll",
    "inputs/pitch",
    "inputs/yaw_rate",
    "inputs/vz",
    "navdata/battery",
    "navdata/altitude",
    "navdata/state",
    "link/rate_hz",
    "link/loss",
    "link/age_ms",
    "link/dropped",
    "uncontrolled/y",
    "uncontrolled/phi",
    "uncontrolled/psi",
];

/// The kinds of the events of a flight, in order, without the drone's state changes.
pub fn kinds(rec: &pvtol_station::telemetry::DroneRecorder) -> Vec<&'static str> {
    rec.events
        .iter()
        .map(|(_, e)| e.kind())
        .filter(|k| *k != "drone_state")
        .collect()
}

/// What an unattended ellipse without trouble reports, in order: the drone's configuration set and read back,
/// the flat trim, the smooth move into the lap (from where the drone's take-off left it) and the one out of it
/// (the lap ends in motion) included.
pub const UNATTENDED_FLIGHT: [&str; 11] = [
    "navdata_flowing",
    "link_ready",
    "drone_configured",
    "flat_trim",
    "takeoff_commanded",
    "mission_started",
    "smooth_move",
    "smooth_move",
    "mission_complete",
    "landing_commanded",
    "landed",
];

/// The durations of the smooth moves (bridges into and out of the mission) a flight reported, s.
pub fn bridges_s(rec: &pvtol_station::telemetry::DroneRecorder) -> Vec<f64> {
    rec.events
        .iter()
        .filter_map(|(_, e)| match e {
            pvtol_station::link::events::FlightEvent::SmoothMove { duration_s, .. } => {
                Some(*duration_s)
            }
            _ => None,
        })
        .collect()
}

/// The control ticks at 200 Hz of a mission of `span_s` flown with the bridges `rec` reports, both ends
/// included, give or take the one a bridge's end may add.
pub fn assert_ticks(ticks: u64, span_s: f64, rec: &pvtol_station::telemetry::DroneRecorder) {
    let total = span_s + bridges_s(rec).iter().sum::<f64>();
    let expected = (total * 200.0).floor() as i64 + 1;
    assert!(
        (ticks as i64 - expected).abs() <= 1,
        "{ticks} ticks, expected {expected} for {total} s of mission and bridges"
    );
}

/// Whether `ticks` at 200 Hz match a mission of `span_s` plus the smooth moves a `fly --json` report's events
/// name (their durations are in the text, to 0.1 s: within 20 ticks).
pub fn ticks_match_json(ticks: u64, span_s: f64, report: &serde_json::Value) -> bool {
    let bridges_s: f64 = report["events"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|e| e["event"] == "smooth_move")
        .filter_map(|e| {
            e["text"]
                .as_str()?
                .rsplit(" over ")
                .next()?
                .trim_end_matches(" s")
                .parse::<f64>()
                .ok()
        })
        .sum();
    (ticks as f64 - (span_s + bridges_s) * 200.0).abs() <= 20.0
}

/// What a test's recording says about its flight (a test rig, not reproducible).
pub fn test_info(m: &Mission) -> pvtol_station::telemetry::info::FlightInfo {
    pvtol_station::telemetry::info::FlightInfo::new(
        m,
        &pvtol_station::control::default_gains(),
        "test",
        pvtol_station::telemetry::info::ModelInfo::Window {
            vehicle: "test rig".into(),
        },
    )
}
