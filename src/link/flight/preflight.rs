//! The pre-flight checklist: each item ([`PreflightCheck`]) from the latest navdata and the link's setup, and
//! the refusal of a take-off while one fails.

use std::time::Duration;

use super::DroneFlight;
use crate::link::client::Setup;
use crate::link::events::FlightError;
use crate::link::navdata::StateBit;

/// How a pre-flight item stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Check {
    /// Fine.
    Pass,
    /// Not yet, or worth a look; take-off is allowed.
    Wait,
    /// Take-off is refused.
    Fail,
}

/// What a pre-flight item checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PreflightCheck {
    /// Navdata flows, in the mode asked for.
    Navdata,
    /// The drone's configuration was set and read back.
    Configuration,
    /// The drone reports no emergency (state bit 31).
    Emergency,
    /// The battery holds enough for a take-off.
    Battery,
    /// The flat trim was sent on the ground.
    FlatTrim,
}

impl PreflightCheck {
    /// Every item, in the checklist's order.
    pub const ALL: [PreflightCheck; 5] = [
        PreflightCheck::Navdata,
        PreflightCheck::Configuration,
        PreflightCheck::Emergency,
        PreflightCheck::Battery,
        PreflightCheck::FlatTrim,
    ];

    /// Its name on the checklist and in messages.
    pub fn name(self) -> &'static str {
        match self {
            PreflightCheck::Navdata => "navdata",
            PreflightCheck::Configuration => "configuration",
            PreflightCheck::Emergency => "emergency",
            PreflightCheck::Battery => "battery",
            PreflightCheck::FlatTrim => "flat trim",
        }
    }
}

impl std::fmt::Display for PreflightCheck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An item of the checklist.
fn item(name: PreflightCheck, check: Check, text: String) -> PreflightItem {
    PreflightItem { name, check, text }
}

/// One item of the pre-flight checklist.
#[derive(Debug, Clone, PartialEq)]
pub struct PreflightItem {
    /// What is checked.
    pub name: PreflightCheck,
    /// How it stands.
    pub check: Check,
    /// Why, and what to do about it.
    pub text: String,
}

impl DroneFlight {
    /// The pre-flight checklist from the latest navdata and the link's setup: a take-off is refused while an
    /// item fails. Alarm bits and values come only from packets past initialisation (with a pose): a bootstrap
    /// packet's bits mean nothing yet.
    pub fn preflight(&self) -> Vec<PreflightItem> {
        vec![
            self.navdata_item(),
            self.configuration_item(),
            self.emergency_item(),
            self.battery_item(),
            self.flat_trim_item(),
        ]
    }

    fn navdata_item(&self) -> PreflightItem {
        let mode = if self.cfg.link.full_navdata {
            "full (~200 Hz)"
        } else {
            "demo (15 Hz)"
        };
        match (self.link.latest(), self.link.is_ready()) {
            (None, _) => item(
                PreflightCheck::Navdata,
                Check::Fail,
                "no navdata yet: is the drone on and this computer on its Wi-Fi?".into(),
            ),
            (Some(_), false) => item(
                PreflightCheck::Navdata,
                Check::Wait,
                format!("flowing; switching to the {mode} mode"),
            ),
            (Some(_), true) => item(
                PreflightCheck::Navdata,
                Check::Pass,
                format!("flowing in the {mode} mode"),
            ),
        }
    }

    fn configuration_item(&self) -> PreflightItem {
        match self.link.setup() {
            Setup::Off => item(
                PreflightCheck::Configuration,
                Check::Wait,
                "not set by the station (skipped): the input conversion assumes the defaults"
                    .into(),
            ),
            Setup::Done(c) => {
                let set = format!(
                    "set and read back: tilt {:.1} deg, climb {} mm/s, ceiling {} mm",
                    c.euler_angle_max.to_degrees(),
                    c.control_vz_max,
                    c.altitude_max
                );
                match self.heading_bound_broken(c.control_yaw) {
                    Some(why) => item(
                        PreflightCheck::Configuration,
                        Check::Fail,
                        format!("{set}; but {why}"),
                    ),
                    None => item(PreflightCheck::Configuration, Check::Pass, set),
                }
            }
            Setup::Failed(e) => item(PreflightCheck::Configuration, Check::Fail, e.to_string()),
            Setup::Sending { key, .. } => item(
                PreflightCheck::Configuration,
                Check::Wait,
                format!("setting {key}"),
            ),
            _ => item(
                PreflightCheck::Configuration,
                Check::Wait,
                format!(
                    "reading back the drone's configuration (TCP {})",
                    self.link.config().config_port
                ),
            ),
        }
    }

    /// On a 3-D mission, the first section-3.4 bound the 3-D loops in force break for the drone's confirmed
    /// `control_yaw` (rad/s), said with both sides (gains from a file designed for another drone can; those
    /// designed at take-off cannot).
    fn heading_bound_broken(&self, control_yaw_rad_s: f64) -> Option<String> {
        self.mission.switching?;
        crate::control::heading::broken_heading_bound(
            self.controller.heading_gains(),
            &self.mission.params,
            control_yaw_rad_s,
            self.mission.control.theta_max_rad(),
        )
        .map(|c| {
            format!(
                "the 3-D loops break {} ({:.4} against {:.4}) for the drone's control_yaw of {} rad/s: \
                 design them for it (gains design --with-3d --mission ...)",
                c.text, c.lhs, c.rhs, control_yaw_rad_s
            )
        })
    }

    fn emergency_item(&self) -> PreflightItem {
        match self.link.latest_pose() {
            Some(n) if n.state.get(StateBit::Emergency) => {
                let causes = crate::link::events::emergency_causes(n.state);
                item(
                    PreflightCheck::Emergency,
                    Check::Fail,
                    format!(
                        "the drone reports emergency (bit 31){}: reset it on the ground (Reset emergency, fly --reset-emergency)",
                        if causes.is_empty() {
                            String::new()
                        } else {
                            format!(": {}", causes.join(", "))
                        }
                    ),
                )
            }
            Some(_) => item(
                PreflightCheck::Emergency,
                Check::Pass,
                "clear (bit 31)".into(),
            ),
            None => item(
                PreflightCheck::Emergency,
                Check::Wait,
                "no navdata past initialisation yet".into(),
            ),
        }
    }

    fn battery_item(&self) -> PreflightItem {
        let min = self.cfg.battery_takeoff_min_percent;
        match self.link.latest_pose().and_then(|n| n.demo) {
            Some(d) if d.battery_percent < min => item(
                PreflightCheck::Battery,
                Check::Fail,
                format!(
                    "{} % is under the take-off minimum of {min} %: charge or change it",
                    d.battery_percent
                ),
            ),
            Some(d) if d.battery_percent < min + 15 => item(
                PreflightCheck::Battery,
                Check::Wait,
                format!(
                    "{} %: a short flight only (the station lands at {} %)",
                    d.battery_percent, self.cfg.link.battery_land_percent
                ),
            ),
            Some(d) => item(
                PreflightCheck::Battery,
                Check::Pass,
                format!("{} %", d.battery_percent),
            ),
            None => item(
                PreflightCheck::Battery,
                Check::Wait,
                "no demo navdata yet".into(),
            ),
        }
    }

    fn flat_trim_item(&self) -> PreflightItem {
        if self.trimmed {
            item(
                PreflightCheck::FlatTrim,
                Check::Pass,
                "sent on the ground: keep the drone on level ground until take-off".into(),
            )
        } else {
            item(
                PreflightCheck::FlatTrim,
                Check::Wait,
                "sent once landed and configured (and again at take-off)".into(),
            )
        }
    }

    /// Unattended: a failed pre-flight item ends the flight before any take-off REF.
    pub(super) fn refuse_takeoff(&mut self, now: Duration, failed: &PreflightItem) {
        let reason = format!("{}: {}", failed.name, failed.text);
        self.fail(now, FlightError::Preflight { reason });
        self.finish();
    }
}
