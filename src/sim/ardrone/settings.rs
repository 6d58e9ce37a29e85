//! The emulated AR.Drone's settings: its vehicle, inner-loop limits, noise, and the faults it plays on
//! request (`sim-drone`'s flags), with the emergency causes it can report.

use crate::link::config::ConfigKey;
use crate::link::navdata::StateBit;
use crate::params::PhysicalParams;

/// Settings of the emulated drone.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EmulatorConfig {
    /// Mass and inertia (Table 1).
    pub params: PhysicalParams,
    /// `control:euler_angle_max`, rad.
    pub euler_angle_max_rad: f64,
    /// `control:control_vz_max`, mm/s.
    pub control_vz_max_mmps: f64,
    /// `control:control_yaw`, rad/s.
    pub control_yaw_rad_s: f64,
    /// `control:altitude_max`, mm.
    pub altitude_max_mm: f64,
    /// Tilt time constant of the onboard attitude loop, s.
    pub tilt_time_constant_s: f64,
    /// Time constant of the onboard vertical-speed loop, s.
    pub vz_time_constant_s: f64,
    /// Time constant of the vertical speed during the automatic take-off, s: faster than the vertical-speed
    /// loop flown after it (a real AR.Drone 2.0 rose from 10 to 90 % of its take-off altitude in 0.78 s,
    /// climbing at up to 0.98 m/s).
    #[serde(default = "default_takeoff_time_constant_s")]
    pub takeoff_time_constant_s: f64,
    /// Linear horizontal drag, 1/s.
    pub drag_per_s: f64,
    /// Altitude the take-off climbs to, m (0.77: a real AR.Drone 2.0's, `docs/real-flight.md`).
    pub takeoff_altitude_m: f64,
    /// Battery at start, percent.
    pub battery_start_percent: f64,
    /// The power model and the battery: the battery drains by the electrical energy drawn (the rotors'
    /// power under the thrust flown, and the avionics' on the ground too).
    pub power: crate::params::PowerParams,
    /// Sonar noise (1 sigma), m (1.5 mm: a real AR.Drone 2.0's white part).
    pub sonar_noise_m: f64,
    /// Body-velocity noise (1 sigma), m/s (3 mm/s: a real AR.Drone 2.0's white part).
    pub velocity_noise_mps: f64,
    /// Random walk of the body-velocity bias (IMU drift), m/s per sqrt(s).
    pub velocity_bias_walk: f64,
    /// Pitch/roll measurement noise (1 sigma), rad.
    pub attitude_noise_rad: f64,
    /// Horizontal wind gust acceleration amplitude, m/s^2 (0: calm).
    pub gust_mps2: f64,
    /// Fault: the motors do not start (state bit 12), so the drone never takes off.
    pub motor_fault: bool,
    /// `control:outdoor`.
    pub outdoor: bool,
    /// `control:flight_without_shell`.
    pub flight_without_shell: bool,
    /// Fault: the drone boots in emergency with this cause.
    pub boot_emergency: Option<EmergencyCause>,
    /// Fault: a motor cuts out this long after take-off (emergency, state bit 22; the drone falls).
    pub cutout_after_takeoff_s: Option<f64>,
    /// Fault: the sonar goes deaf this long after boot (altitude frozen, state bit 21).
    pub sonar_deaf_at_s: Option<f64>,
    /// Emergency (state bit 19) when |pitch| or |roll| exceeds this, rad (a gust, a crash).
    pub angle_limit_rad: f64,
    /// Fault: the drone acknowledges this key's CONFIG but keeps its own value.
    pub refuse_config: Option<ConfigKey>,
    /// Where navdata goes when a second host writes to the navdata port.
    pub navdata_client: NavdataClient,
    /// Seed of all noise.
    pub seed: u64,
    /// The yaw-rate gyro's bias, deg/s: with no yaw command the drone turns at minus this (its navdata
    /// heading, magnetometer-aided, shows the turn); a seeded random walk of 0.05 deg/s per sqrt(s) rides on it
    /// when it is not zero.
    #[serde(default)]
    pub yaw_drift_deg_s: f64,
    /// A steady wind along world +y (to the left of the take-off heading), m/s: the drag acts on the
    /// air-relative velocity.
    #[serde(default)]
    pub crosswind_mps: f64,
    /// The delay of a yaw command, s (TUM's estimator: about 0.1).
    #[serde(default = "default_yaw_delay_s")]
    pub yaw_delay_s: f64,
    /// Fault: the drone is already hovering at its take-off altitude when the station connects (in demo
    /// mode, as a previous station left it).
    #[serde(default)]
    pub start_airborne: bool,
    /// Fault: this long after take-off another controller lands the drone (as a phone's app would, with
    /// its own REF): it lands, and a take-off REF after that takes it off again.
    #[serde(default)]
    pub landed_by_other_after_takeoff_s: Option<f64>,
    /// Fault: this long after take-off the drone's software reboots in the air: bootstrap navdata from
    /// sequence 1, its configuration back to the boot values, the motors still running (it hovers).
    #[serde(default)]
    pub reboot_after_takeoff_s: Option<f64>,
    /// The hover loop's brake (PCMD flag 0: hover in place): the tilt commanded against each m/s of body
    /// velocity, rad/(m/s). 0.31 (17.8 deg per m/s): a real AR.Drone 2.0 hovering in the TU Delft flight
    /// pitched 17.6 deg per m/s forward and rolled 16.6 deg per m/s rightward, 0.2 s later (r = 0.77 and
    /// 0.73; `metrics::estimate::hover_brake`). Until 2026-12-20 it was 0.5 (29 deg per m/s): a key released
    /// at 30 % authority braked at the full 12 deg.
    #[serde(default = "default_hover_brake_rad_per_mps")]
    pub hover_brake_rad_per_mps: f64,
}

fn default_yaw_delay_s() -> f64 {
    0.1
}

fn default_hover_brake_rad_per_mps() -> f64 {
    0.31
}

fn default_takeoff_time_constant_s() -> f64 {
    0.25
}

impl Default for EmulatorConfig {
    fn default() -> Self {
        Self {
            params: PhysicalParams::default(),
            euler_angle_max_rad: 0.2094,
            control_vz_max_mmps: 700.0,
            control_yaw_rad_s: 1.745,
            altitude_max_mm: 3000.0,
            tilt_time_constant_s: 0.1,
            vz_time_constant_s: 1.0 / 1.4,
            takeoff_time_constant_s: default_takeoff_time_constant_s(),
            drag_per_s: crate::params::DRAG_PER_S,
            takeoff_altitude_m: 0.77,
            battery_start_percent: 100.0,
            power: crate::params::PowerParams::default(),
            sonar_noise_m: 0.0015,
            velocity_noise_mps: 0.003,
            velocity_bias_walk: 0.00003,
            attitude_noise_rad: 0.001,
            gust_mps2: Conditions::CALM.gust_mps2,
            motor_fault: false,
            outdoor: false,
            flight_without_shell: false,
            boot_emergency: None,
            cutout_after_takeoff_s: None,
            sonar_deaf_at_s: None,
            angle_limit_rad: 60f64.to_radians(),
            refuse_config: None,
            navdata_client: NavdataClient::Latest,
            seed: 1,
            yaw_drift_deg_s: 0.0,
            crosswind_mps: 0.0,
            yaw_delay_s: default_yaw_delay_s(),
            hover_brake_rad_per_mps: default_hover_brake_rad_per_mps(),
            start_airborne: false,
            landed_by_other_after_takeoff_s: None,
            reboot_after_takeoff_s: None,
        }
    }
}

/// Why the emulated drone is in emergency: the state bit it raises with bit 31.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum EmergencyCause {
    /// User emergency landing (bit 16).
    User,
    /// Motor cutout detected (bit 22).
    Cutout,
    /// Motors problem (bit 12).
    Motors,
    /// Angles out of range (bit 19).
    Angles,
    /// Too much wind (bit 20).
    Wind,
    /// Ultrasound deaf (bit 21).
    Ultrasound,
}

impl EmergencyCause {
    /// Every cause, as `sim-drone --boot-emergency` names them.
    pub const ALL: [(&'static str, EmergencyCause); 6] = [
        ("user", EmergencyCause::User),
        ("cutout", EmergencyCause::Cutout),
        ("motors", EmergencyCause::Motors),
        ("angles", EmergencyCause::Angles),
        ("wind", EmergencyCause::Wind),
        ("ultrasound", EmergencyCause::Ultrasound),
    ];

    /// Its name, as `sim-drone --boot-emergency` takes it.
    pub fn name(self) -> &'static str {
        EmergencyCause::ALL
            .iter()
            .find(|(_, c)| *c == self)
            .map_or("?", |(n, _)| n)
    }

    /// Its state bit.
    pub fn bit(self) -> StateBit {
        match self {
            EmergencyCause::User => StateBit::UserEmergencyLanding,
            EmergencyCause::Cutout => StateBit::CutoutDetected,
            EmergencyCause::Motors => StateBit::MotorsProblem,
            EmergencyCause::Angles => StateBit::AnglesOutOfRange,
            EmergencyCause::Wind => StateBit::TooMuchWind,
            EmergencyCause::Ultrasound => StateBit::UltrasoundDeaf,
        }
    }
}

impl std::str::FromStr for EmergencyCause {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        EmergencyCause::ALL
            .iter()
            .find(|(n, _)| *n == s.trim())
            .map(|(_, c)| *c)
            .ok_or_else(|| {
                format!(
                    "expected one of {}, got {s:?}",
                    EmergencyCause::ALL.map(|(n, _)| n).join(", ")
                )
            })
    }
}

/// Who the emulated drone streams navdata to.
///
/// The protocol notes say only that the drone answers to the address and port the request came from; the SDK
/// and node-ar-drone each send one request per session and say nothing of a second client. The emulator
/// follows the latest request by default, so that a station that restarts on a new port gets its stream
/// back; a station never relies on it, since it ignores every datagram that is not from the drone's own
/// navdata address.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum NavdataClient {
    /// The host that wrote to the navdata port last (the default).
    #[default]
    Latest,
    /// The first host that wrote to it; later requests from others are ignored.
    First,
}

/// The air an emulated flight meets, by name: what `fly --model ardrone` flies by default ([`Self::CALM`],
/// `--conditions`) and what `gains tune` scores every candidate over ([`Self::TUNED`]), one named thing for
/// both.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Conditions {
    /// Its name: `calm`, `gusty`.
    pub name: &'static str,
    /// The horizontal wind gust's amplitude, m/s^2 ([`EmulatorConfig::gust_mps2`]).
    pub gust_mps2: f64,
}

impl Conditions {
    /// Still air: `fly`'s default.
    pub const CALM: Conditions = Conditions {
        name: "calm",
        gust_mps2: 0.0,
    };
    /// A gust of 0.3 m/s^2 (about a tenth of what the tilt bound can hold), the tuner's only conditions before
    /// it tuned over both.
    pub const GUSTY: Conditions = Conditions {
        name: "gusty",
        gust_mps2: 0.3,
    };
    /// Every named one, as `--conditions` takes them.
    pub const ALL: [Conditions; 2] = [Self::CALM, Self::GUSTY];
    /// What `gains tune` scores a candidate over: each, the mean of all its flights the score.
    pub const TUNED: [Conditions; 2] = [Self::CALM, Self::GUSTY];

    /// The conditions named `name`, or what the names are.
    pub fn named(name: &str) -> Result<Conditions, String> {
        Self::ALL
            .into_iter()
            .find(|c| c.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|c| c.name).collect();
                format!(
                    "unknown conditions `{name}`, expected one of {}",
                    names.join(", ")
                )
            })
    }

    /// These conditions with the gust `factor` times as strong (held-out flights: calm stays calm).
    pub fn with_gust_factor(self, factor: f64) -> Conditions {
        Conditions {
            gust_mps2: self.gust_mps2 * factor,
            ..self
        }
    }
}
