//! What a flight through the link reports: typed events ([`FlightEvent`]) with a [`Level`], and the error that
//! ended a flight ([`FlightError`]). Each has a `Display` for people; the figures in the texts (failsafe delays,
//! time-outs, battery threshold) are those of the flight's configuration, carried in the variants.

use std::fmt;
use std::time::Duration;

use super::navdata::{ControlState, DroneState, StateBit};
use super::trust::DropReport;
use crate::record::Level;

mod error;
pub use error::FlightError;

/// A duration for people: `300 ms` under a second, else `2 s`, `2.5 s`.
pub fn human_duration(d: Duration) -> String {
    if d < Duration::from_secs(1) {
        format!("{} ms", d.as_millis())
    } else {
        format!("{} s", (d.as_secs_f64() * 1000.0).round() / 1000.0)
    }
}

/// A control state for people: its name, or `none` before the first.
pub fn state_name(s: Option<ControlState>) -> String {
    s.map_or("none".to_owned(), |c| c.name().to_owned())
}

/// Who landed a drone that landed in flight without the station asking, as far as its state bits tell.
pub fn who_landed(state: DroneState) -> &'static str {
    if state.get(StateBit::UserEmergencyLanding) {
        "a user emergency landing, state bit 16"
    } else if state.get(StateBit::BatteryLow) {
        "the drone itself, on its low battery: state bit 15"
    } else if state.get(StateBit::CommunicationLost) {
        "the drone itself, having lost the station: state bit 13"
    } else {
        "another controller, such as a phone's app or a second station on the drone's Wi-Fi, or the drone itself: its state bits name no cause"
    }
}

/// The causes of an emergency that the drone's state bits name (docs/protocol.md).
pub fn emergency_causes(state: DroneState) -> Vec<&'static str> {
    [
        (
            StateBit::UserEmergencyLanding,
            "user emergency landing (16)",
        ),
        (StateBit::CutoutDetected, "motor cutout (22)"),
        (StateBit::MotorsProblem, "motors problem (12)"),
        (StateBit::AnglesOutOfRange, "angles out of range (19)"),
        (StateBit::TooMuchWind, "too much wind (20)"),
        (StateBit::UltrasoundDeaf, "ultrasound deaf (21)"),
        (StateBit::BatteryLow, "battery low (15)"),
        (StateBit::SoftwareFault, "software fault (14)"),
        (StateBit::CommunicationLost, "communication lost (13)"),
    ]
    .into_iter()
    .filter(|(b, _)| state.get(*b))
    .map(|(_, name)| name)
    .collect()
}

/// Something that happened in a flight through the link.
#[derive(Debug, Clone, PartialEq)]
pub enum FlightEvent {
    /// The first navdata arrived.
    NavdataFlowing,
    /// The drone streams in the requested mode.
    LinkReady {
        /// Full (~200 Hz) rather than demo (15 Hz) navdata.
        full: bool,
    },
    /// The drone's major control state changed.
    DroneState {
        /// Before (None at the first packet).
        from: Option<ControlState>,
        /// After.
        to: ControlState,
    },
    /// Take-off commanded.
    TakeoffCommanded,
    /// The drone reports flight and hovers, waiting for the operator.
    Airborne,
    /// The mission clock started.
    MissionStarted,
    /// The mission clock stopped; the drone hovers.
    MissionPaused,
    /// The reference bridges smoothly into or out of the mission (see `mission::Bridge`).
    SmoothMove {
        /// Why: "into the mission", "to a stop for the pause", "back to the mission", "to a stop at the end".
        why: &'static str,
        /// Distance bridged, m.
        distance_m: f64,
        /// Duration, s.
        duration_s: f64,
    },
    /// A set-point flown "on arrival" was reached and held: the mission moves on.
    WaypointReached {
        /// The set-point's number (from 1).
        point: usize,
        /// Seconds from the start of its hold to its end.
        after_s: f64,
    },
    /// A set-point flown "on arrival" was not reached within its time-out.
    WaypointTimedOut {
        /// The set-point's number (from 1).
        point: usize,
        /// The time-out, s.
        timeout_s: f64,
        /// The mission ends there (else it moves on to the next point).
        abort: bool,
    },
    /// A segment switched the gains to a profile of the mission's `[profiles]` (at the segment's start).
    ProfileSwitched {
        /// The profile's name.
        name: String,
        /// The segment (from 1).
        segment: usize,
        /// The gains now in force.
        gains: Box<crate::control::Gains>,
        /// V1, V3 and X^T P X of the new gain set at the switch.
        v: [f64; 3],
    },
    /// A 3-D mission's supervisor switched mode (ALIGN, TRANSLATE).
    ModeSwitched {
        /// The mode left.
        from: &'static str,
        /// The mode entered.
        to: &'static str,
        /// TRANSLATE -> ALIGN within a leg (the heading error passed `yaw_out_deg`).
        realignment: bool,
        /// A new leg began (a new point: its ratio is not a jump of the switched system's).
        leg_start: bool,
        /// W = V1 + V3 + V_x + V_y + V_psi at the tick before the switch.
        w_old: f64,
        /// W at the switch, on the new mode's reference.
        w_new: f64,
    },
    /// Two switches came closer than the average-dwell-time bound allows.
    DwellTimeShort {
        /// The time since the previous switch, s.
        interval_s: f64,
        /// The bound `ln(mu) / lambda0`, s.
        bound_s: f64,
    },
    /// The mission clock runs again.
    MissionResumed,
    /// The mission was ended by the operator; the drone hovers.
    MissionAborted,
    /// The mission's last piece ended.
    MissionComplete,
    /// Hover commanded by the operator.
    HoverCommanded,
    /// A mission was queued for the end of the current piece.
    MissionQueued {
        /// Its name.
        name: String,
        /// When it takes over, mission clock, s.
        at_s: f64,
    },
    /// The queued mission was dropped.
    QueuedCancelled,
    /// The operator sent the drone to a point ("go here"): the mission flown is now a hold there.
    GoHere {
        /// The point, m.
        x: f64,
        /// Its y, m.
        y: f64,
        /// Its altitude, m.
        z: f64,
    },
    /// The queued mission took over at the end of a piece; the drone hovers.
    QueuedTookOver {
        /// Its name.
        name: String,
        /// Where it took over, mission clock, s.
        at_s: f64,
    },
    /// Landing commanded.
    LandingCommanded,
    /// The drone reports landed.
    Landed,
    /// Motors off commanded.
    EmergencyCommanded,
    /// Failsafe: no fresh navdata for `after`; the hover command is sent.
    StaleHover {
        /// The configured delay.
        after: Duration,
    },
    /// Failsafe: no fresh navdata for `after`; landing.
    StaleLand {
        /// The configured delay.
        after: Duration,
    },
    /// Failsafe: battery at or under the threshold; landing.
    BatteryLand {
        /// The battery reported, percent.
        percent: Option<u32>,
        /// The configured threshold, percent.
        threshold: u32,
    },
    /// Failsafe: a non-finite command was replaced by the hover command.
    NonFiniteCommand,
    /// Fresh navdata again after the stale-hover failsafe.
    Recovered,
    /// Datagrams were dropped: from strangers, malformed, stale or replayed, with an unconfirmed sequence
    /// jump, or with implausible values (at most one report per kind a second).
    Dropped(DropReport),
    /// The drone's heading jumped, confirmed by consecutive packets (faster than a drone turns: its heading
    /// reference moved): the estimate's heading carries on where it was.
    HeadingJump {
        /// The last accepted heading before, degrees (the drone's, clockwise).
        from_deg: f64,
        /// The new one, degrees.
        to_deg: f64,
    },
    /// The drone's sequence numbers restarted (confirmed by consecutive packets).
    SequenceRestart {
        /// The last accepted before.
        from: u32,
        /// The new origin.
        to: u32,
    },
    /// Control ticks were flown without a finite estimate (the hover command was sent instead).
    NoEstimate {
        /// Such ticks so far.
        ticks: u64,
    },
    /// The drone took the station's configuration, as its read-back confirms.
    DroneConfigured(crate::params::DroneConfig),
    /// Which camera the drone's configuration dump says streams (`video:video_channel`).
    Camera {
        /// The value as the drone wrote it.
        value: String,
        /// The camera and the words for it (None: a value no client sends).
        meaning: Option<(crate::params::Camera, &'static str)>,
    },
    /// A change of the connected drone's settings (the operator's camera switch), read back.
    SettingsChanged(Vec<(crate::link::config::ConfigKey, String)>),
    /// A change of the connected drone's settings that the drone did not take.
    ChangeFailed(crate::link::config::ConfigError),
    /// Resetting the drone's emergency state (REF bit 8 until bit 31 clears).
    ResettingEmergency,
    /// The drone's emergency state is clear.
    EmergencyCleared,
    /// Flat trim (FTRIM) sent with the drone landed.
    FlatTrim,
    /// The operator took the drone by hand (`on`), or gave it back to the autopilot.
    ManualMode {
        /// Manual now.
        on: bool,
    },
    /// The operator's manual command changed (normalized PCMD values; `hover` when every key is released).
    ManualInput {
        /// Roll.
        roll: f64,
        /// Pitch.
        pitch: f64,
        /// Vertical speed.
        gaz: f64,
        /// Yaw rate.
        yaw: f64,
        /// Every key released: PCMD flag 0.
        hover: bool,
    },
    /// The drone was already in the air when the station connected: hovering.
    AlreadyAirborne,
    /// The drone was landing when the station connected: it is left to land.
    LeftToLand,
    /// The drone fell back to bootstrap navdata in flight (it rebooted): hovering, the mode handshake and its
    /// configuration again.
    Reinitialising {
        /// The size of its packets, bytes.
        bytes: usize,
    },
    /// The drone is back after a reboot, in the air: the flight goes on from hover.
    BackFromReboot,
    /// The drone reported a control state the protocol does not define (once per link).
    UndefinedState {
        /// The `ctrl_state` word.
        ctrl_state: u32,
    },
    /// `[drone] pair` was not applied: the drone was in the air.
    PairingSkipped,
    /// Ctrl-C: landing first.
    Interrupted,
    /// The ground station is closing with the drone in the air: landing first.
    StationClosing,
    /// The flight failed (it lands first where it can).
    Failed(FlightError),
}

impl FlightEvent {
    /// The event of a [`crate::mission::Advance`].
    pub fn of_advance(a: crate::mission::Advance) -> Self {
        match a {
            crate::mission::Advance::Arrived { point, after_s } => Self::WaypointReached {
                point: point + 1,
                after_s,
            },
            crate::mission::Advance::TimedOut {
                point,
                timeout_s,
                abort,
            } => Self::WaypointTimedOut {
                point: point + 1,
                timeout_s,
                abort,
            },
        }
    }

    /// How serious it is.
    pub fn level(&self) -> Level {
        use FlightEvent::*;
        match self {
            Failed(_) => Level::Error,
            EmergencyCommanded
            | StaleHover { .. }
            | StaleLand { .. }
            | BatteryLand { .. }
            | NonFiniteCommand
            | Dropped(_)
            | SequenceRestart { .. }
            | HeadingJump { .. }
            | NoEstimate { .. }
            | Interrupted
            | StationClosing
            | WaypointTimedOut { .. }
            | DwellTimeShort { .. }
            | AlreadyAirborne
            | Reinitialising { .. }
            | BackFromReboot
            | UndefinedState { .. }
            | PairingSkipped
            | ChangeFailed(_)
            | Camera { meaning: None, .. }
            | ManualMode { on: true } => Level::Warn,
            _ => Level::Info,
        }
    }

    /// A short stable name of the kind of event, for machines (`fly --json`): `landed`, `stale_hover`, ...
    pub fn kind(&self) -> &'static str {
        use FlightEvent::*;
        match self {
            NavdataFlowing => "navdata_flowing",
            LinkReady { .. } => "link_ready",
            DroneState { .. } => "drone_state",
            TakeoffCommanded => "takeoff_commanded",
            Airborne => "airborne",
            MissionStarted => "mission_started",
            MissionPaused => "mission_paused",
            SmoothMove { .. } => "smooth_move",
            WaypointReached { .. } => "waypoint_reached",
            ProfileSwitched { .. } => "profile_switched",
            ModeSwitched { .. } => "mode_switched",
            DwellTimeShort { .. } => "dwell_time_short",
            WaypointTimedOut { .. } => "waypoint_timed_out",
            MissionResumed => "mission_resumed",
            MissionAborted => "mission_aborted",
            MissionComplete => "mission_complete",
            HoverCommanded => "hover_commanded",
            MissionQueued { .. } => "mission_queued",
            QueuedCancelled => "queued_cancelled",
            GoHere { .. } => "go_here",
            QueuedTookOver { .. } => "queued_took_over",
            LandingCommanded => "landing_commanded",
            Landed => "landed",
            EmergencyCommanded => "emergency_commanded",
            StaleHover { .. } => "stale_hover",
            StaleLand { .. } => "stale_land",
            BatteryLand { .. } => "battery_land",
            NonFiniteCommand => "non_finite_command",
            Recovered => "recovered",
            Dropped(_) => "dropped",
            SequenceRestart { .. } => "sequence_restart",
            HeadingJump { .. } => "heading_jump",
            NoEstimate { .. } => "no_estimate",
            DroneConfigured(_) => "drone_configured",
            Camera { .. } => "camera",
            SettingsChanged(_) => "settings_changed",
            ChangeFailed(_) => "change_failed",
            ResettingEmergency => "resetting_emergency",
            EmergencyCleared => "emergency_cleared",
            FlatTrim => "flat_trim",
            ManualMode { .. } => "manual_mode",
            ManualInput { .. } => "manual_input",
            AlreadyAirborne => "already_airborne",
            LeftToLand => "left_to_land",
            Reinitialising { .. } => "reinitialising",
            BackFromReboot => "back_from_reboot",
            UndefinedState { .. } => "undefined_state",
            PairingSkipped => "pairing_skipped",
            Interrupted => "interrupted",
            StationClosing => "station_closing",
            Failed(_) => "failed",
        }
    }
}

impl fmt::Display for FlightEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use FlightEvent::*;
        match self {
            NavdataFlowing => f.write_str("navdata flowing"),
            LinkReady { full } => write!(
                f,
                "link ready ({} navdata)",
                if *full { "full" } else { "demo" }
            ),
            DroneState { from, to } => match from {
                Some(from) => write!(f, "drone state {from} -> {to}"),
                None => write!(f, "drone state unknown -> {to}"),
            },
            TakeoffCommanded => f.write_str("take-off commanded"),
            Airborne => f.write_str("airborne: hovering"),
            MissionStarted => f.write_str("mission started"),
            MissionPaused => f.write_str("mission paused: hovering"),
            SmoothMove {
                why,
                distance_m,
                duration_s,
            } => write!(
                f,
                "smooth move {why}: {distance_m:.2} m over {duration_s:.1} s"
            ),
            WaypointReached { point, after_s } => {
                write!(
                    f,
                    "set-point {point} reached and held, {after_s:.2} s after it became the target"
                )
            }
            WaypointTimedOut {
                point,
                timeout_s,
                abort,
            } => write!(
                f,
                "set-point {point} not reached within {timeout_s:.1} s: {}",
                if *abort {
                    "the mission ends (on_timeout = \"abort\")"
                } else {
                    "on to the next"
                }
            ),
            ProfileSwitched {
                name, segment, v, ..
            } => write!(
                f,
                "gains profile `{name}` in force from segment {segment}: V1 {:.4}, V3 {:.4}, V_x {:.4} with its gains",
                v[0], v[1], v[2]
            ),
            ModeSwitched {
                from,
                to,
                realignment,
                leg_start,
                w_old,
                w_new,
            } => write!(
                f,
                "{from} -> {to}{}: W {w_old:.4} -> {w_new:.4}{}",
                if *realignment {
                    " (re-alignment)"
                } else if *leg_start {
                    " (new leg)"
                } else {
                    ""
                },
                if *leg_start {
                    String::new()
                } else {
                    format!(" (r = {:.3})", w_new / w_old)
                }
            ),
            DwellTimeShort {
                interval_s,
                bound_s,
            } => write!(
                f,
                "mode switches {interval_s:.2} s apart: faster than the average-dwell-time bound of {bound_s:.2} s"
            ),
            MissionResumed => f.write_str("mission resumed"),
            MissionAborted => f.write_str("mission aborted: hovering"),
            MissionComplete => f.write_str("mission complete"),
            HoverCommanded => f.write_str("hover commanded"),
            MissionQueued { name, at_s } => write!(
                f,
                "mission \"{name}\" queued: it replaces this one at t = {at_s:.1} s (the end of the current piece), then the drone hovers"
            ),
            QueuedCancelled => f.write_str("queued mission cancelled"),
            GoHere { x, y, z } => write!(
                f,
                "go here: to x {x:.2} m, y {y:.2} m, z {z:.2} m, by a smooth move from where the drone is, then hold"
            ),
            QueuedTookOver { name, at_s } => write!(
                f,
                "end of the piece at t = {at_s:.1} s: mission \"{name}\" loaded, hovering; start it when ready"
            ),
            LandingCommanded => f.write_str("landing commanded"),
            Landed => f.write_str("landed"),
            EmergencyCommanded => f.write_str("EMERGENCY commanded"),
            StaleHover { after } => write!(
                f,
                "failsafe: no fresh navdata for {}, hover command sent",
                human_duration(*after)
            ),
            StaleLand { after } => write!(
                f,
                "failsafe: no fresh navdata for {}, landing",
                human_duration(*after)
            ),
            BatteryLand { percent, threshold } => match percent {
                Some(p) => write!(
                    f,
                    "failsafe: battery at {p} % (at or under {threshold} %), landing"
                ),
                None => write!(f, "failsafe: battery at or under {threshold} %, landing"),
            },
            NonFiniteCommand => {
                f.write_str("failsafe: non-finite command replaced by the hover command")
            }
            Recovered => f.write_str("navdata fresh again, resuming"),
            Dropped(r) => write!(f, "{r}"),
            SequenceRestart { from, to } => write!(
                f,
                "navdata sequence restarted: {from} -> {to}, confirmed by consecutive packets"
            ),
            HeadingJump { from_deg, to_deg } => write!(
                f,
                "the drone's heading jumped from {from_deg:.1} to {to_deg:.1} deg, confirmed by consecutive \
                 packets: taken as its heading reference moving, the estimate's heading carries on"
            ),
            NoEstimate { ticks } => write!(
                f,
                "no finite estimate at {ticks} control tick(s): hover command sent instead"
            ),
            DroneConfigured(c) => write!(
                f,
                "drone configured and read back: euler_angle_max {} rad, control_vz_max {} mm/s, control_yaw {} rad/s, altitude_max {} mm, outdoor {}, flight_without_shell {}",
                c.euler_angle_max,
                c.control_vz_max,
                c.control_yaw,
                c.altitude_max,
                c.outdoor,
                c.flight_without_shell
            ),
            Camera {
                value,
                meaning: Some((_, words)),
            } => write!(f, "video: the drone reports video:video_channel = {value}: {words}"),
            Camera {
                value,
                meaning: None,
            } => write!(
                f,
                "video: the drone reports video:video_channel = {value}, which names no camera (0 front, 1 bottom)"
            ),
            SettingsChanged(kv) => write!(
                f,
                "drone setting changed and read back: {}",
                kv.iter()
                    .map(|(k, v)| format!("{k} = {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            ChangeFailed(e) => write!(f, "drone setting not changed: {e}"),
            ResettingEmergency => {
                f.write_str("resetting the drone's emergency (REF bit 8 until state bit 31 clears)")
            }
            EmergencyCleared => f.write_str("the drone's emergency is clear (state bit 31)"),
            FlatTrim => f.write_str("flat trim sent (the drone must stand on level ground)"),
            ManualMode { on: true } => {
                f.write_str("MANUAL: the operator flies the drone, the autopilot is paused")
            }
            ManualMode { on: false } => f.write_str("autopilot resumed"),
            ManualInput { hover: true, .. } => f.write_str("manual: every key released, hover"),
            ManualInput {
                roll,
                pitch,
                gaz,
                yaw,
                ..
            } => write!(
                f,
                "manual: roll {roll:+.2}, pitch {pitch:+.2}, gaz {gaz:+.2}, yaw {yaw:+.2}"
            ),
            AlreadyAirborne => f.write_str(
                "already airborne when the station connected: hovering (no flat trim in the air)",
            ),
            LeftToLand => f.write_str("the drone was landing when the station connected: left to land"),
            Reinitialising { bytes } => write!(
                f,
                "the drone fell back to bootstrap navdata ({bytes}-byte packets: it rebooted): hovering; the navdata mode and its configuration are set again"
            ),
            BackFromReboot => f.write_str(
                "the drone is back after its reboot, in the air and configured: the flight goes on from hover",
            ),
            UndefinedState { ctrl_state } => write!(
                f,
                "the drone reported a control state the protocol does not define (major {}, minor {}); the last defined state stands",
                ctrl_state >> 16,
                ctrl_state & 0xFFFF
            ),
            PairingSkipped => f.write_str(
                "pairing not changed: the drone is in the air, and network:owner_mac is set on the ground only",
            ),
            Interrupted => f.write_str("interrupted: landing first"),
            StationClosing => f.write_str("the ground station is closing: landing first"),
            Failed(e) => write!(f, "flight failed: {e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failsafe_texts_carry_the_configured_delays() {
        let e = FlightEvent::StaleHover {
            after: Duration::from_millis(450),
        };
        assert_eq!(
            e.to_string(),
            "failsafe: no fresh navdata for 450 ms, hover command sent"
        );
        let e = FlightEvent::StaleLand {
            after: Duration::from_millis(3500),
        };
        assert_eq!(
            e.to_string(),
            "failsafe: no fresh navdata for 3.5 s, landing"
        );
        assert_eq!(e.level(), Level::Warn);
        assert_eq!(
            FlightEvent::Failed(FlightError::StaleNavdata {
                after: Duration::from_secs(2)
            })
            .level(),
            Level::Error
        );
    }
}
