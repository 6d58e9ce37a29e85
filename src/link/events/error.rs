//! The error that ended a flight through the link, with its text for people.

use std::fmt;
use std::time::Duration;

use super::{emergency_causes, human_duration, state_name};
use crate::link::navdata::{ControlState, DroneState};
use crate::link::voice::SecondVoice;

/// Why a flight through the link ended in failure.
#[derive(Debug, Clone, PartialEq)]
pub enum FlightError {
    /// No navdata (or no completed mode handshake) within the answer time-out of the first wake-up.
    NoAnswer {
        /// The time-out.
        within: Duration,
        /// Whether any navdata arrived at all.
        navdata_seen: bool,
    },
    /// The drone did not report flight within the take-off time-out.
    NoFlight {
        /// The time-out.
        within: Duration,
        /// The last control state reported.
        last: Option<ControlState>,
    },
    /// The drone did not report landed within the landing time-out.
    NoLanding {
        /// The time-out.
        within: Duration,
        /// The last control state reported.
        last: Option<ControlState>,
    },
    /// The stale-navdata failsafe landed the drone.
    StaleNavdata {
        /// No fresh navdata for this long.
        after: Duration,
    },
    /// The drone reported its emergency state (state bit 31) in flight: its motors are off.
    DroneEmergency {
        /// The state bits it reported.
        state: DroneState,
    },
    /// The battery failsafe landed the drone.
    BatteryLow {
        /// The battery reported, percent (None if the packet carried none).
        percent: Option<u32>,
        /// The configured threshold, percent.
        threshold: u32,
    },
    /// The drone's configuration could not be set or confirmed: no take-off.
    Config(crate::link::config::ConfigError),
    /// A pre-flight check failed: no take-off.
    Preflight {
        /// The check and why.
        reason: String,
    },
    /// The drone landed (or began to land) in flight without the station asking: another controller, or the
    /// drone itself.
    LandedElsewhere {
        /// Who landed it, as far as the state bits tell.
        by: &'static str,
    },
    /// Unattended, the drone was already in the air when the station connected, and `--take-over` was not
    /// given: it is landed.
    FoundAirborne,
    /// The drone rebooted in flight and came back landed.
    CameBackLanded,
    /// Two navdata streams answer on the drone's navdata port: the navdata cannot be attributed.
    SecondStream(SecondVoice),
    /// The drone's emergency state did not clear after the reset.
    ResetFailed {
        /// How long the station sent the reset.
        within: Duration,
        /// The state bits it still reports.
        state: DroneState,
    },
}

impl fmt::Display for FlightError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoAnswer {
                within,
                navdata_seen,
            } => {
                let seen = if *navdata_seen {
                    "navdata arrived but the demo/full-mode handshake did not complete"
                } else {
                    "no navdata at all"
                };
                write!(
                    f,
                    "the drone did not answer within {:.1} s: {seen}; expected navdata from the drone's navdata port after the wake-up",
                    within.as_secs_f64()
                )
            }
            Self::NoFlight { within, last } => write!(
                f,
                "the drone did not reach flight within {:.1} s of the take-off command: last control state {}, expected flying or hovering",
                within.as_secs_f64(),
                state_name(*last)
            ),
            Self::NoLanding { within, last } => write!(
                f,
                "the drone did not report landed within {:.0} s of the landing command (last state {})",
                within.as_secs_f64(),
                state_name(*last)
            ),
            Self::LandedElsewhere { by } => write!(
                f,
                "the drone landed in flight without the station asking ({by}); the station stopped asking it to fly: take off again to carry on"
            ),
            Self::FoundAirborne => f.write_str(
                "the drone was already in the air when the station connected: landing it; `fly --take-over` flies the mission from its hover instead",
            ),
            Self::CameBackLanded => f.write_str(
                "the drone rebooted in flight (bootstrap navdata) and came back landed: the flight is over",
            ),
            Self::SecondStream(sign) => write!(
                f,
                "two navdata streams answer on the drone's navdata port: {sign}; another sender is on the drone's Wi-Fi and the navdata cannot be attributed to one drone: landing"
            ),
            Self::StaleNavdata { after } => write!(
                f,
                "mission aborted by the failsafe: no fresh navdata for {}, landing",
                human_duration(*after)
            ),
            Self::DroneEmergency { state } => {
                let causes = emergency_causes(*state);
                write!(
                    f,
                    "the drone reported an emergency in flight (state bit 31: motors off); {}",
                    if causes.is_empty() {
                        "no cause among its state bits".to_owned()
                    } else {
                        format!("its state bits say: {}", causes.join(", "))
                    }
                )
            }
            Self::BatteryLow { percent, threshold } => {
                let at = percent.map_or("low".to_owned(), |p| format!("at {p} %"));
                write!(
                    f,
                    "mission aborted by the failsafe: battery {at} (the station lands at or under {threshold} %)"
                )
            }
            Self::Config(e) => write!(f, "configuration: {e}; no take-off"),
            Self::Preflight { reason } => write!(f, "take-off refused: {reason}"),
            Self::ResetFailed { within, state } => {
                let causes = emergency_causes(*state);
                write!(
                    f,
                    "the drone still reports emergency {:.1} s after the reset (REF bit 8){}",
                    within.as_secs_f64(),
                    if causes.is_empty() {
                        String::new()
                    } else {
                        format!("; its state bits say: {}", causes.join(", "))
                    }
                )
            }
        }
    }
}

impl std::error::Error for FlightError {}
