//! What a recording carries about the flight it holds, as static data: the program that made it, the model
//! flown (with the seed and faults that make an emulated flight reproducible), the gains at the start and
//! the parameters in force. With the mission's text (`mission/text`) this makes a recording self-contained:
//! `check --refly` flies it again from the recording alone.

use serde::{Deserialize, Serialize};

use crate::control::Gains;
use crate::link::flight::FlightConfig;
use crate::mission::Mission;
use crate::params::{ControlSettings, PhysicalParams};
use crate::sim::ardrone::EmulatorConfig;
use crate::sim::network::Faults;

/// The layout of recordings this program writes and reads. 1: before `recording/info` (pose, reference and
/// forces on `time` only); 2: `recording/info`, `mission/text`, the `link_time` timeline; 3: the per-tick,
/// per-packet and per-command signals as components of three stream entities (`ticks`, `packets`,
/// `commands`: `ticks:pose:x` for `pose/x`), the pose's transforms at 25 Hz. Layout-2 files read as before.
pub const LAYOUT: u32 = 3;

/// The oldest layout whose `recording/info` this program reads and re-flies: 2 (layout 3 changed where
/// the signals are, not what `recording/info` says).
pub const OLDEST_LAYOUT: u32 = 2;

/// The program's version, as `--version` prints it.
pub const PROGRAM_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit the program was built from, where it was built from a git checkout.
pub const GIT_COMMIT: Option<&str> = option_env!("PVTOL_GIT_COMMIT");

/// The vehicle a flight flew on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(clippy::large_enum_variant)] // One per recording: its size does not matter, its TOML form does.
pub enum ModelInfo {
    /// The ideal PVTOL model of eqs. 1-3 (deterministic).
    Ideal,
    /// The emulated AR.Drone in this process, in simulated time (deterministic for its settings).
    Emulator {
        /// Seed of the simulated Wi-Fi's faults (the emulator's own noise has `emulator.seed`).
        link_seed: u64,
        /// Faults of each direction of the simulated Wi-Fi.
        faults: Faults,
        /// The emulator's settings, faults and noise seed.
        emulator: EmulatorConfig,
        /// The flight's settings.
        flight: FlightConfig,
    },
    /// A drone over UDP (a real AR.Drone or `sim-drone`): not reproducible.
    Udp {
        /// Its IP address.
        ip: String,
        /// AT commands, UDP.
        at_port: u16,
        /// Navdata, UDP.
        navdata_port: u16,
        /// Configuration, TCP.
        config_port: u16,
        /// The camera, TCP (None: no video was read).
        #[serde(default)]
        video_port: Option<u16>,
        /// The flight's settings.
        flight: FlightConfig,
    },
    /// The operator's window, in real time (the emulator on a clock, or a drone): not reproducible.
    Window {
        /// What the window flew: "emulator in real time" or the drone's address.
        vehicle: String,
        /// The window reads the drone's camera (its frames are in the recording).
        #[serde(default)]
        video: bool,
    },
}

impl ModelInfo {
    /// A short description for people: "ideal model", "in-process emulator (seed 7, loss 0.1)", ...
    pub fn describe(&self) -> String {
        match self {
            ModelInfo::Ideal => "the ideal model".into(),
            ModelInfo::Emulator {
                link_seed,
                faults,
                emulator,
                ..
            } => format!(
                "the in-process emulated AR.Drone (link seed {link_seed}, loss {}, noise seed {})",
                faults.loss, emulator.seed
            ),
            ModelInfo::Udp { ip, at_port, .. } => format!("a drone over UDP at {ip}:{at_port}"),
            ModelInfo::Window { vehicle, .. } => format!("the operator's window ({vehicle})"),
        }
    }
}

/// Everything a recording says about its flight beyond the time series (`recording/info`, TOML).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlightInfo {
    /// [`LAYOUT`] of the program that wrote it.
    pub layout: u32,
    /// `pvtol-station` and its version.
    pub program: String,
    /// The git commit it was built from, where known.
    #[serde(default)]
    pub git_commit: Option<String>,
    /// The Rerun SDK that wrote the file.
    pub rerun_sdk: String,
    /// The mission's name.
    pub mission_name: String,
    /// The mission file's path as given (its full text is `mission/text`).
    pub mission_path: String,
    /// Where the gains at the start came from.
    pub gains_source: String,
    /// The gains at the start (every change is on `gains/*` and in `events`).
    pub gains: Gains,
    /// The physical parameters in force.
    pub params: PhysicalParams,
    /// The control settings in force.
    pub control: ControlSettings,
    /// The vehicle flown.
    pub model: ModelInfo,
    /// The gains of the mission's `[profiles]`, by name (a segment switches to one at its start).
    #[serde(default)]
    pub profiles: std::collections::BTreeMap<String, Gains>,
    /// Whether the writer ends the recording with `recording/end` (false in recordings made before it
    /// did): one that says so and lacks it was cut off.
    #[serde(default)]
    pub end_marked: bool,
    /// Whether the writer ends the recording with its digest, `recording/digest` (false in recordings
    /// made before it did): one that says so, has its end and lacks it was changed.
    #[serde(default)]
    pub digested: bool,
}

impl FlightInfo {
    /// The record of a flight of `m` with `gains` (from `gains_source`) on `model`, by this program.
    pub fn new(m: &Mission, gains: &Gains, gains_source: &str, model: ModelInfo) -> Self {
        Self {
            layout: LAYOUT,
            program: format!("pvtol-station {PROGRAM_VERSION}"),
            git_commit: GIT_COMMIT.map(str::to_owned),
            rerun_sdk: rerun_sdk_version(),
            mission_name: m.name.clone(),
            mission_path: m.path.display().to_string(),
            gains_source: gains_source.to_owned(),
            gains: *gains,
            params: m.params,
            control: m.control,
            model,
            profiles: Default::default(),
            end_marked: true,
            digested: true,
        }
    }

    /// The TOML text recorded.
    pub fn to_toml(&self) -> Result<String, String> {
        toml::to_string(self).map_err(|e| e.to_string())
    }

    /// Parses a recorded `recording/info`; a layout newer than this program's is refused by name.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        #[derive(Deserialize)]
        struct Layout {
            layout: Option<u32>,
        }
        let l: Layout = toml::from_str(text).map_err(|e| format!("recording/info: {e}"))?;
        match l.layout {
            None => return Err("recording/info has no `layout`".into()),
            Some(v) if v > LAYOUT => {
                return Err(format!(
                    "recording/info: layout {v} is newer than this program's ({LAYOUT}); use a newer pvtol-station"
                ));
            }
            Some(v) if v < OLDEST_LAYOUT => {
                return Err(format!(
                    "recording/info: layout {v} is older than the oldest this program re-flies ({OLDEST_LAYOUT}) and cannot be re-flown"
                ));
            }
            Some(_) => {}
        }
        let info: Self =
            toml::from_str(text).map_err(|e| format!("recording/info: {}", e.message().trim()))?;
        // What a recording says is checked as a file from the user is: it may come from anywhere.
        let gains = std::iter::once(("gains".to_owned(), &info.gains)).chain(
            info.profiles
                .iter()
                .map(|(n, g)| (format!("profile `{}`", crate::text::clip(n)), g)),
        );
        for (what, g) in gains {
            g.validate()
                .map_err(|(k, why)| format!("recording/info: {what}: {k}: {why}"))?;
        }
        info.params
            .validate()
            .map_err(|(k, why)| format!("recording/info: [params] {k}: {why}"))?;
        info.control
            .validate()
            .map_err(|(k, why)| format!("recording/info: [control] {k}: {why}"))?;
        Ok(info)
    }
}

/// The Rerun SDK's version, as built in.
pub fn rerun_sdk_version() -> String {
    rerun::build_info().version.to_string()
}
