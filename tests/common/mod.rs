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

/// Entities a flight through the link records beyond those of the ideal runs (the list the link adds).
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

/// What an unattended ellipse without trouble reports, in order: the drone's configuration set and read back
/// (the read-back saying which camera streams first),
/// the flat trim, the smooth move into the lap (from where the drone's take-off left it) and the one out of it
/// (the lap ends in motion) included.
pub const UNATTENDED_FLIGHT: [&str; 12] = [
    "navdata_flowing",
    "link_ready",
    "camera",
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

/// What the stock viewer is told by a recording: its time-series views, how many of them have a time axis
/// spanning the whole recording, the `Clear`s of the recording's entities (entity, link time), and how the
/// recording's rows are chunked.
#[derive(Debug)]
pub struct ViewerFacts {
    pub time_series_views: usize,
    pub whole_time_axes: usize,
    pub clears: Vec<(String, Option<i64>)>,
    /// Per entity of the recording (not the blueprint): its chunks and rows.
    pub chunks: std::collections::BTreeMap<String, (usize, usize)>,
}

pub fn viewer_facts(rrd: &Path) -> ViewerFacts {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    let mut views = std::collections::BTreeSet::new();
    let mut axes = std::collections::BTreeSet::new();
    let mut clears = Vec::new();
    let mut chunks = std::collections::BTreeMap::new();
    let file = std::io::BufReader::new(std::fs::File::open(rrd).unwrap());
    for msg in DecoderApp::decode_lazy(file) {
        let LogMsg::ArrowMsg(store, arrow) = msg.unwrap() else {
            continue;
        };
        let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
        let path = chunk.entity_path().to_string();
        let path = path.trim_start_matches('/');
        if store.is_recording() {
            let c = chunks.entry(path.to_owned()).or_insert((0, 0));
            c.0 += 1;
            c.1 += chunk.num_rows();
            if chunk
                .components()
                .0
                .contains_key(&rerun::Clear::descriptor_is_recursive().component)
            {
                let link = chunk
                    .timelines()
                    .get(&"link_time".into())
                    .map(|c| c.times_raw()[0]);
                clears.push((path.to_owned(), link));
            }
            continue;
        }
        let class = chunk
            .iter_component::<rerun::blueprint::components::ViewClass>(
                "ViewBlueprint:class_identifier".into(),
            )
            .any(|row| row.iter().any(|c| c.as_str() == "TimeSeries"));
        if class {
            views.insert(path.to_owned());
        }
        let whole = chunk
            .iter_component::<rerun::blueprint::components::TimeRange>("TimeAxis:view_range".into())
            .any(|row| {
                row.iter()
                    .any(|r| r.0 == rerun::datatypes::TimeRange::EVERYTHING)
            });
        if whole && let Some(view) = path.strip_suffix("/TimeAxis") {
            axes.insert(view.to_owned());
        }
    }
    ViewerFacts {
        time_series_views: views.len(),
        whole_time_axes: axes.intersection(&views).count(),
        clears,
        chunks,
    }
}

/// The real AR.Drone 2.0 flight with motion-capture truth, where this machine has it (`PVTOL_REAL_FLIGHT`, or
/// the shared fixtures beside the repository); None elsewhere, and the tests that read it say they skipped.
pub fn real_flight() -> Option<PathBuf> {
    let p = std::env::var_os("PVTOL_REAL_FLIGHT")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../shared/fixtures/flights/tud-cor_expData10_29_25.csv")
        });
    if p.is_file() {
        Some(p)
    } else {
        eprintln!(
            "skipped: no real flight at {} (set PVTOL_REAL_FLIGHT to a log of its shape)",
            p.display()
        );
        None
    }
}

/// When the synthetic flight's take-off heading jump happens, s, and by how much, deg: the AR.Drone's own
/// (its heading reference moves by +143.5 deg as it leaves the ground, without the drone turning).
pub const SYNTHETIC_JUMP: (f64, f64) = (4.57, 143.5);

/// When the synthetic flight's fast real turn starts, s: the yaw rate runs up to 350 deg/s (the largest
/// `control:control_yaw`, 6.11 rad/s) through the yaw-rate loop (`a` = 10 1/s) for 0.5 s, about 175 deg in all.
pub const SYNTHETIC_TURN_S: f64 = 20.0;

/// A flight log of the real one's shape, written by the test: 40 s of navdata at about 192 Hz with Wi-Fi
/// bunching (a stall every 50 packets, then a burst), in the drone's conventions, with the truth: on the
/// ground, a take-off to 0.78 m with the heading reference's jump, a push of 1.5 m to -y, a wander, and a
/// real turn as fast as an AR.Drone turns. Navdata reads the truth exactly (no noise, no scale), so what the
/// estimate gets wrong is the estimate's.
pub fn synthetic_flight_csv() -> String {
    use std::fmt::Write as _;
    fn smooth(t: f64, t0: f64, t1: f64) -> f64 {
        let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        s * s * (3.0 - 2.0 * s)
    }
    fn turn_deg(t: f64) -> f64 {
        let (r, a, len) = (350.0, 10.0, 0.5);
        let tau = t - SYNTHETIC_TURN_S;
        if tau <= 0.0 {
            0.0
        } else if tau <= len {
            r * (tau - (1.0 - (-a * tau).exp()) / a)
        } else {
            let at_end = r * (len - (1.0 - (-a * len).exp()) / a);
            let r_end = r * (1.0 - (-a * len).exp());
            at_end + r_end * (1.0 - (-a * (tau - len)).exp()) / a
        }
    }
    // The truth: position (z up) and heading counter-clockwise, deg.
    let pose = |t: f64| -> (f64, f64, f64, f64) {
        let z = 0.78 * smooth(t, 4.3, 5.3);
        let w = (t - 10.0).max(0.0);
        let x = 0.3 * (0.4 * w).sin() * smooth(t, 10.0, 12.0);
        let y = -1.5 * smooth(t, 6.5, 10.0) + 0.3 * (0.27 * w).sin() * smooth(t, 10.0, 12.0);
        let yaw = 0.7 + 5.0 * (0.2 * t).sin() * smooth(t, 5.0, 6.0) - turn_deg(t);
        (x, y, z, yaw)
    };
    let mut out = String::from(
        "t_s,nav_altitude_m,nav_vx_mps,nav_vy_mps,nav_vz_mps,nav_roll_deg,nav_pitch_deg,nav_yaw_deg,\
         mocap_x_m,mocap_y_m,mocap_z_m,mocap_yaw_deg\n",
    );
    let (mut t, mut k) = (0.0f64, 0u64);
    while t < 40.0 {
        let (x, y, z, yaw) = pose(t);
        let h = 1e-4;
        let (xa, ya, _, _) = pose(t - h);
        let (xb, yb, _, _) = pose(t + h);
        let (vx, vy) = ((xb - xa) / (2.0 * h), (yb - ya) / (2.0 * h));
        let psi = yaw.to_radians();
        let forward = vx * psi.cos() + vy * psi.sin();
        let right = vx * psi.sin() - vy * psi.cos();
        let reference = if t < SYNTHETIC_JUMP.0 {
            -1.76
        } else {
            -1.76 + SYNTHETIC_JUMP.1
        };
        let nav_yaw = (reference - yaw + 180.0).rem_euclid(360.0) - 180.0;
        let altitude = if z > 0.1 { z - 0.03 } else { 0.0 };
        let _ = writeln!(
            out,
            "{t:.5},{altitude:.3},{forward:.4},{right:.4},0,0,0,{nav_yaw:.3},{x:.4},{y:.4},{z:.4},{yaw:.3}"
        );
        k += 1;
        // About 192 Hz, with a 30 ms stall every 50 packets and the burst after it.
        t += match k % 50 {
            0 => 0.030,
            1..=4 => 0.0001,
            _ => 0.0052,
        };
    }
    out
}

/// A real capture among the fixtures (`../shared/fixtures/REL`, or under `PVTOL_FIXTURES`), where this
/// machine has it: they are not committed, so a test of their figures runs only where they are.
#[allow(dead_code)] // the sim tests read them; the realtime ones need none
pub fn fixture(rel: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("PVTOL_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/fixtures"));
    let p = dir.join(rel);
    if p.is_file() {
        Some(p)
    } else {
        eprintln!(
            "skipped: no fixture at {} (set PVTOL_FIXTURES)",
            p.display()
        );
        None
    }
}
