//! Helpers shared by the simulated-time and the real-time test binaries (each binary's own helpers live
//! beside its tests: `tests/sim/support.rs`, `tests/realtime/support.rs`).

use std::path::{Path, PathBuf};
use std::process::Command;

use pvtol_station::mission::Mission;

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

/// Running a command in a test: its output once it ended, and the success asserted with what it printed.
pub trait RunExt {
    /// Runs the command to its end and asserts that it succeeded, showing its stdout and stderr if it did
    /// not.
    fn run_ok(&mut self) -> std::process::Output;
}

impl RunExt for Command {
    fn run_ok(&mut self) -> std::process::Output {
        let out = self
            .output()
            .unwrap_or_else(|e| panic!("{self:?} did not start: {e}"));
        assert!(
            out.status.success(),
            "{self:?} ended with {}\n--- stdout\n{}\n--- stderr\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        out
    }
}
