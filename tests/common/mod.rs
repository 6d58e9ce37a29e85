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

/// What an unattended flight without trouble reports, in order.
pub const UNATTENDED_FLIGHT: [&str; 7] = [
    "navdata_flowing",
    "link_ready",
    "takeoff_commanded",
    "mission_started",
    "mission_complete",
    "landing_commanded",
    "landed",
];
