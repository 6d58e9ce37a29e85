//! The drone's configuration in the protocol's forms: the CONFIG settings the station sends (one at a time,
//! each acknowledged), and the configuration dump the drone writes on TCP 5559 after `AT*CTRL=4`, read back
//! and compared with what was sent.

use std::collections::BTreeMap;
use std::fmt;

use crate::params::{DroneConfig, Pairing};

/// One of the settings the station makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum ConfigKey {
    /// `control:euler_angle_max`.
    EulerAngleMax,
    /// `control:control_vz_max`.
    ControlVzMax,
    /// `control:control_yaw`.
    ControlYaw,
    /// `control:altitude_max`.
    AltitudeMax,
    /// `control:outdoor`.
    Outdoor,
    /// `control:flight_without_shell`.
    FlightWithoutShell,
    /// `network:owner_mac`: the MAC address the drone takes commands from (`[drone] pair`).
    OwnerMac,
    /// `custom:session_id`: the multiconfiguration session the settings after it go to.
    SessionId,
    /// `custom:profile_id`: the session's user profile.
    ProfileId,
    /// `custom:application_id`: the session's application.
    ApplicationId,
    /// `video:video_codec` (`[drone] video_codec`).
    VideoCodec,
    /// `video:codec_fps` (`[drone] video_fps`).
    VideoFps,
    /// `video:bitrate` (`[drone] video_bitrate_kbps`).
    VideoBitrate,
    /// `video:video_channel` (`[drone] camera`).
    VideoChannel,
}

/// This station's multiconfiguration ids, 8 hex digits each as `AT*CONFIG_IDS` sends them: as the SDK names
/// an application and a profile by the CRC-32 of their names, these are the CRC-32 of "pvtol-station
/// session", "pvtol-station operator" and "pvtol-station". One session for every flight of this station: the
/// drone keeps it between flights (a drone holds a few sessions, and the SDK's clients that make a new
/// random one at each start fill them).
pub const SESSION_IDS: [&str; 3] = ["61f34f65", "6b719301", "ca914266"];

impl ConfigKey {
    /// Every `control:` key, in the order they are sent (`network:owner_mac` follows them when pairing is
    /// asked for).
    pub const ALL: [ConfigKey; 6] = [
        ConfigKey::EulerAngleMax,
        ConfigKey::ControlVzMax,
        ConfigKey::ControlYaw,
        ConfigKey::AltitudeMax,
        ConfigKey::Outdoor,
        ConfigKey::FlightWithoutShell,
    ];

    /// The drone's name of the key: `control:euler_angle_max`, ...
    pub fn drone_key(self) -> &'static str {
        match self {
            ConfigKey::EulerAngleMax => "control:euler_angle_max",
            ConfigKey::ControlVzMax => "control:control_vz_max",
            ConfigKey::ControlYaw => "control:control_yaw",
            ConfigKey::AltitudeMax => "control:altitude_max",
            ConfigKey::Outdoor => "control:outdoor",
            ConfigKey::FlightWithoutShell => "control:flight_without_shell",
            ConfigKey::OwnerMac => "network:owner_mac",
            ConfigKey::SessionId => "custom:session_id",
            ConfigKey::ProfileId => "custom:profile_id",
            ConfigKey::ApplicationId => "custom:application_id",
            ConfigKey::VideoCodec => "video:video_codec",
            ConfigKey::VideoFps => "video:codec_fps",
            ConfigKey::VideoBitrate => "video:bitrate",
            ConfigKey::VideoChannel => "video:video_channel",
        }
    }

    /// Whether the drone takes this key only inside a multiconfiguration session.
    pub fn session_only(self) -> bool {
        matches!(
            self,
            ConfigKey::VideoCodec | ConfigKey::VideoFps | ConfigKey::VideoBitrate
        )
    }

    /// The key as the `[drone]` table names it: `euler_angle_max`, ..., `pair`.
    pub fn name(self) -> &'static str {
        match self {
            ConfigKey::OwnerMac => "pair",
            ConfigKey::SessionId => "session",
            ConfigKey::ProfileId => "profile",
            ConfigKey::ApplicationId => "application",
            ConfigKey::VideoCodec => "video_codec",
            ConfigKey::VideoFps => "video_fps",
            ConfigKey::VideoBitrate => "video_bitrate_kbps",
            ConfigKey::VideoChannel => "camera",
            k => &k.drone_key()["control:".len()..],
        }
    }

    /// The value of this key in `c`, as the SDK prints it: floats `%f`, integers `%d`, `TRUE`/`FALSE`.
    pub fn value(self, c: &DroneConfig) -> String {
        let b = |v: bool| if v { "TRUE" } else { "FALSE" }.to_owned();
        match self {
            ConfigKey::EulerAngleMax => format!("{:.6}", c.euler_angle_max),
            ConfigKey::ControlVzMax => format!("{}", c.control_vz_max.round() as i64),
            ConfigKey::ControlYaw => format!("{:.6}", c.control_yaw),
            ConfigKey::AltitudeMax => format!("{}", c.altitude_max.round() as i64),
            ConfigKey::Outdoor => b(c.outdoor),
            ConfigKey::FlightWithoutShell => b(c.flight_without_shell),
            ConfigKey::OwnerMac => match c.pair {
                Pairing::Mac(m) => Pairing::mac_text(m),
                Pairing::Unpair => Pairing::UNPAIRED.to_owned(),
                // This station's address is the link's to find (see `LinkConfig::station_mac`).
                Pairing::Station | Pairing::Leave => String::new(),
            },
            ConfigKey::SessionId => SESSION_IDS[0].to_owned(),
            ConfigKey::ProfileId => SESSION_IDS[1].to_owned(),
            ConfigKey::ApplicationId => SESSION_IDS[2].to_owned(),
            ConfigKey::VideoCodec => c
                .video_codec
                .map_or_else(String::new, |v| v.value().to_string()),
            ConfigKey::VideoFps => c.video_fps.map_or_else(String::new, |v| v.to_string()),
            ConfigKey::VideoBitrate => c
                .video_bitrate_kbps
                .map_or_else(String::new, |v| v.to_string()),
            ConfigKey::VideoChannel => c
                .camera
                .map_or_else(String::new, |v| v.channel().to_string()),
        }
    }

    /// Whether the value the drone reports means the value sent: numbers equal to the drone's float
    /// precision (a relative 1e-5), booleans exactly.
    pub fn agrees(self, sent: &str, reported: &str) -> bool {
        match self {
            ConfigKey::Outdoor
            | ConfigKey::FlightWithoutShell
            | ConfigKey::OwnerMac
            | ConfigKey::SessionId
            | ConfigKey::ProfileId
            | ConfigKey::ApplicationId => sent.eq_ignore_ascii_case(reported.trim()),
            _ => match (sent.parse::<f64>(), reported.trim().parse::<f64>()) {
                (Ok(a), Ok(b)) if a.is_finite() && b.is_finite() => {
                    (a - b).abs() <= 1e-5 * a.abs().max(b.abs()).max(1e-3)
                }
                _ => false,
            },
        }
    }
}

impl fmt::Display for ConfigKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.drone_key())
    }
}

impl std::str::FromStr for ConfigKey {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.trim().trim_start_matches("control:");
        ConfigKey::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                format!(
                    "expected one of {}, got {s:?}",
                    ConfigKey::ALL.map(ConfigKey::name).join(", ")
                )
            })
    }
}

/// The settings of `c` in the order they are sent: (key, value). The `control:` keys, then the camera's
/// that are set: when the codec, its frame rate or its bitrate is, a multiconfiguration session first (its
/// session, profile and application ids), since the drone takes those only in one.
pub fn settings(c: &DroneConfig) -> Vec<(ConfigKey, String)> {
    let mut out: Vec<(ConfigKey, String)> = Vec::new();
    if c.needs_session() {
        out.extend(
            [
                ConfigKey::SessionId,
                ConfigKey::ProfileId,
                ConfigKey::ApplicationId,
            ]
            .map(|k| (k, k.value(c))),
        );
    }
    out.extend(ConfigKey::ALL.iter().map(|k| (*k, k.value(c))));
    let video = [
        (ConfigKey::VideoCodec, c.video_codec.is_some()),
        (ConfigKey::VideoFps, c.video_fps.is_some()),
        (ConfigKey::VideoBitrate, c.video_bitrate_kbps.is_some()),
        (ConfigKey::VideoChannel, c.camera.is_some()),
    ];
    out.extend(
        video
            .into_iter()
            .filter(|(_, set)| *set)
            .map(|(k, _)| (k, k.value(c))),
    );
    out
}

/// The camera the drone's configuration dump reports (`video:video_channel`): its value, and what it means
/// (None for a value no client sends), if the dump holds the key.
pub fn camera_in_dump(
    text: &str,
) -> Option<(String, Option<(crate::params::Camera, &'static str)>)> {
    let v = parse_dump(text).remove(ConfigKey::VideoChannel.drone_key())?;
    let meaning = v
        .trim()
        .parse::<u32>()
        .ok()
        .and_then(crate::params::Camera::of_channel);
    Some((crate::text::clip(&v), meaning))
}

/// The drone's configuration dump: lines `section:key = value`; anything else is skipped.
pub fn parse_dump(text: &str) -> BTreeMap<String, String> {
    text.lines()
        .filter_map(|l| {
            let (k, v) = l.split_once('=')?;
            let k = k.trim();
            (k.contains(':') && !k.contains(char::is_whitespace))
                .then(|| (k.to_owned(), v.trim().to_owned()))
        })
        .collect()
}

/// Why the drone's configuration is not the one the station asked for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The drone did not acknowledge a CONFIG (state bit 6) in time.
    #[error(
        "the drone did not acknowledge {key} = {value} (command ACK, state bit 6) within {within_s} s"
    )]
    NoAck {
        /// The key.
        key: ConfigKey,
        /// The value sent.
        value: String,
        /// How long the station waited, s.
        within_s: f64,
    },
    /// The drone acknowledged a CONFIG but kept state bit 6 set after the `AT*CTRL=5` that clears it.
    #[error(
        "the drone acknowledged {key} = {value} (state bit 6) but did not clear the acknowledgement after \
         AT*CTRL=5 within {within_s} s, so the next setting cannot be told apart from this one"
    )]
    AckNotCleared {
        /// The key.
        key: ConfigKey,
        /// The value sent.
        value: String,
        /// How long the station waited, s.
        within_s: f64,
    },
    /// The configuration port could not be reached or read.
    #[error("cannot read the drone's configuration on TCP port {port}: {reason}")]
    Unreadable {
        /// The port (5559 on a drone).
        port: u16,
        /// What failed.
        reason: String,
    },
    /// A value the drone did not take.
    #[error("the drone did not take {key}: sent {sent}, the drone reports {reported}")]
    Refused {
        /// The key.
        key: ConfigKey,
        /// What was sent.
        sent: String,
        /// What the drone reports (cut to a readable length, [`crate::text::clip`]).
        reported: String,
    },
    /// `pair = true`, and this station's MAC address could not be found.
    #[error(
        "cannot pair the drone with this station (pair = true): {0}; give the MAC address instead, pair = \"aa:bb:cc:dd:ee:ff\""
    )]
    NoStationMac(String),
    /// The key is not in the dump the station read.
    #[error("the drone's configuration dump ({read}) does not hold {key} (sent {sent})")]
    Missing {
        /// The key.
        key: ConfigKey,
        /// What was sent.
        sent: String,
        /// What was read: "279 lines, 8123 bytes", and whether the station cut it.
        read: String,
    },
}

/// What the station read of the drone's configuration dump: its text, and why the reading stopped short
/// when it did (the size limit, the time limit), else `None`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DumpRead<'a> {
    /// The text as read.
    pub text: &'a str,
    /// Why the station stopped reading before the drone had finished, if it did.
    pub cut: Option<&'a str>,
}

impl DumpRead<'_> {
    /// The dump as a message names it: "279 lines, 8123 bytes" (and ", cut by the station at 1 MiB").
    pub fn describe(&self) -> String {
        let mut d = format!(
            "{} lines, {} bytes",
            self.text.lines().count(),
            self.text.len()
        );
        if let Some(why) = self.cut {
            d.push_str(&format!(", cut by the station {why}"));
        }
        d
    }
}

/// Compares the dump with the settings sent: the first key the drone did not take, if any.
pub fn verify(sent: &[(ConfigKey, String)], dump: DumpRead<'_>) -> Result<(), ConfigError> {
    let values = parse_dump(dump.text);
    for (key, value) in sent.iter().cloned() {
        match values.get(key.drone_key()) {
            Some(r) if key.agrees(&value, r) => {}
            Some(r) => {
                return Err(ConfigError::Refused {
                    key,
                    sent: value,
                    reported: crate::text::clip(r),
                });
            }
            None => {
                return Err(ConfigError::Missing {
                    key,
                    sent: value,
                    read: dump.describe(),
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dump_in_the_drones_format_confirms_what_was_sent_or_names_the_key_it_did_not_take() {
        let c = DroneConfig::default();
        let dump = "general:num_version_soft = 2.4.8\n\
                    control:euler_angle_max = 2.0940000e-01\n\
                    control:control_vz_max = 700\n\
                    control:control_yaw = 1.7450000e+00\n\
                    control:altitude_max = 3000\n\
                    control:outdoor = FALSE\n\
                    control:flight_without_shell = FALSE\n\
                    garbage line\n";
        let read = |text| DumpRead { text, cut: None };
        let c = settings(&c);
        assert_eq!(verify(&c, read(dump)), Ok(()));
        let kept = dump.replace("2.0940000e-01", "5.2000000e-01");
        assert_eq!(
            verify(&c, read(&kept)),
            Err(ConfigError::Refused {
                key: ConfigKey::EulerAngleMax,
                sent: "0.209400".into(),
                reported: "5.2000000e-01".into(),
            })
        );
        let missing = dump.replace("control:outdoor = FALSE\n", "");
        let e = verify(&c, read(&missing)).unwrap_err();
        assert!(
            matches!(
                e,
                ConfigError::Missing {
                    key: ConfigKey::Outdoor,
                    ..
                }
            ),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "the drone's configuration dump (7 lines, 216 bytes) does not hold control:outdoor (sent FALSE)"
        );
        let cut = DumpRead {
            text: &missing,
            cut: Some("at 1 MiB"),
        };
        assert!(
            verify(&c, cut)
                .unwrap_err()
                .to_string()
                .contains("cut by the station at 1 MiB")
        );
        let huge = dump.replace("5.2000000e-01", "").replace(
            "control:outdoor = FALSE",
            &format!("control:outdoor = {}", "Y".repeat(1 << 20)),
        );
        let e = verify(&c, read(&huge)).unwrap_err().to_string();
        assert!(
            e.len() < 400 && e.ends_with("(1048576 characters in all)"),
            "{e}"
        );
        assert_eq!("outdoor".parse::<ConfigKey>(), Ok(ConfigKey::Outdoor));
        assert_eq!(
            "control:euler_angle_max".parse::<ConfigKey>(),
            Ok(ConfigKey::EulerAngleMax)
        );
        assert!(
            "speed"
                .parse::<ConfigKey>()
                .unwrap_err()
                .contains("expected one of")
        );
    }
}
