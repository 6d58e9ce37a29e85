//! The flight controls: take off, land, hover, the mission's start, pause, resume and abort, emergency; the
//! latched alarm banners and the mission clock.

use egui::{Color32, RichText};

use super::{AMBER, RED, SHORTCUTS, Shared, gated_button, primary_button};
use crate::app::flight_loop::{Command, FailsafeInForce, Snapshot};
use crate::link::flight::{Action, Check, Progress};

/// What a banner reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Alarm {
    /// The drone reports emergency (state bit 31).
    Emergency,
    /// The link's stale-navdata hover failsafe.
    FailsafeHover,
    /// A failsafe landing (stale navdata or a low battery).
    FailsafeLanding,
    /// The drone landed in flight without the station asking (its own battery safety, another controller).
    LandedElsewhere,
}

impl Alarm {
    /// The banner's headline.
    pub fn title(self) -> &'static str {
        match self {
            Alarm::Emergency => "EMERGENCY",
            Alarm::FailsafeHover => "FAILSAFE HOVER",
            Alarm::FailsafeLanding => "FAILSAFE LANDING",
            Alarm::LandedElsewhere => "LANDED BY ANOTHER",
        }
    }

    /// What the operator can do, while the condition is reported and once it is over.
    pub fn what_to_do(self, over: bool) -> &'static str {
        match (self, over) {
            (Alarm::Emergency, false) => {
                "clear its cause (propellers free, drone upright), then Reset emergency; it ignores take-off until then"
            }
            (Alarm::Emergency, true) => "the emergency is reset: take off when ready",
            (Alarm::FailsafeHover, false) => "wait for navdata to come back, or Land",
            (Alarm::FailsafeHover, true) => "navdata is back: the station flies again",
            (Alarm::FailsafeLanding, false) => {
                "let it land; change the battery or restore the link"
            }
            (Alarm::FailsafeLanding, true) => "landed: take off again when the cause is gone",
            (Alarm::LandedElsewhere, false) => {
                "the station stopped asking it to fly: take off again to carry on"
            }
            (Alarm::LandedElsewhere, true) => "taken off again",
        }
    }

    /// What it means for the operator.
    pub fn meaning(self) -> &'static str {
        match self {
            Alarm::Emergency => {
                "the drone reports emergency (state bit 31): motors off; it ignores take-off until its emergency is reset"
            }
            Alarm::FailsafeHover => {
                "navdata went stale: the station sends hover and the drone holds on its own"
            }
            Alarm::FailsafeLanding => {
                "stale navdata or a low battery: the station commanded a landing"
            }
            Alarm::LandedElsewhere => "the drone landed in flight without the station asking",
        }
    }

    fn active(self, s: &Snapshot) -> bool {
        match self {
            Alarm::Emergency => s.drone_emergency,
            Alarm::FailsafeHover => s.failsafe == Some(FailsafeInForce::Hover),
            Alarm::FailsafeLanding => s.failsafe == Some(FailsafeInForce::Landing),
            Alarm::LandedElsewhere => {
                s.landed_by.is_some()
                    && matches!(
                        s.phase,
                        crate::link::flight::Phase::Landing(_) | crate::link::flight::Phase::Idle
                    )
            }
        }
    }
}

/// A latched banner: shown from the first frame its condition is reported until the operator clears it, which
/// they can only once the condition is over.
#[derive(Debug, Clone, PartialEq)]
pub struct Banner {
    /// What it reports.
    pub alarm: Alarm,
    /// Session time it began, s.
    pub since_s: f64,
    /// Session time it ended, s, if it has.
    pub ended_s: Option<f64>,
}

/// Flight controls: take off, start / pause / resume / abort, hover, land, emergency; the latched banners and
/// the mission clock.
#[derive(Debug, Clone)]
pub struct ControlsPanel {
    /// The latched banners, oldest first.
    pub banners: Vec<Banner>,
    /// The manual keys' authority: the fraction of the drone's limits (tilt, climb rate, yaw rate) a held
    /// key commands.
    pub manual_fraction: f64,
}

impl Default for ControlsPanel {
    fn default() -> Self {
        Self {
            banners: Vec::new(),
            manual_fraction: Self::MANUAL_FRACTION,
        }
    }
}

/// The manual keys: (key, what it does), held to act, released to stop.
pub const MANUAL_KEYS: [(&str, &str); 8] = [
    ("W", "pitch forward"),
    ("S", "pitch back"),
    ("A", "roll left"),
    ("D", "roll right"),
    ("Up", "climb"),
    ("Down", "descend"),
    ("Left", "yaw left"),
    ("Right", "yaw right"),
];

impl ControlsPanel {
    /// The default authority of the manual keys (30 % of the drone's limits: 3.6 deg of tilt at the
    /// default 12 deg, 0.21 m/s of climb).
    pub const MANUAL_FRACTION: f64 = 0.3;

    /// The height of the banners' area, px.
    pub const BANNER_AREA_PX: f32 = 72.0;

    /// Latches the banners of `s`: a condition reported opens one (if none of its kind is open), one whose
    /// condition is over is marked ended (and stays until cleared).
    pub fn follow(&mut self, s: &Snapshot) {
        if s.connection.is_none() {
            for b in &mut self.banners {
                b.ended_s.get_or_insert(s.session_s);
            }
            return;
        }
        for alarm in [
            Alarm::Emergency,
            Alarm::FailsafeHover,
            Alarm::FailsafeLanding,
            Alarm::LandedElsewhere,
        ] {
            let open = self
                .banners
                .iter_mut()
                .find(|b| b.alarm == alarm && b.ended_s.is_none());
            match (alarm.active(s), open) {
                (true, None) => self.banners.push(Banner {
                    alarm,
                    since_s: s.session_s,
                    ended_s: None,
                }),
                (false, Some(b)) => b.ended_s = Some(s.session_s),
                _ => {}
            }
        }
    }

    /// The banners' area: a fixed height whatever it holds (nothing below it moves), the newest first,
    /// scrolled when more are open than fit; each says what happened, since when, and what the operator
    /// can do.
    fn banners_ui(&mut self, ui: &mut egui::Ui, landed_by: Option<&str>) {
        let mut clear = None;
        let width = ui.available_width();
        egui::ScrollArea::vertical()
            .id_salt("banners")
            .max_height(Self::BANNER_AREA_PX)
            .min_scrolled_height(Self::BANNER_AREA_PX)
            .show(ui, |ui| {
                ui.set_min_height(Self::BANNER_AREA_PX);
                ui.set_width(width - 14.0);
                if self.banners.is_empty() {
                    ui.weak("no alarms");
                }
                for (i, b) in self.banners.iter().enumerate().rev() {
                    let over = b.ended_s.is_some();
                    let (fill, state) = match b.ended_s {
                        None => (RED, format!("since {:.1} s", b.since_s)),
                        Some(t) => (AMBER, format!("{:.1} s to {t:.1} s, over", b.since_s)),
                    };
                    let meaning = match (b.alarm, landed_by) {
                        (Alarm::LandedElsewhere, Some(by)) => {
                            format!("{}: {by}", b.alarm.meaning())
                        }
                        _ => b.alarm.meaning().to_owned(),
                    };
                    egui::Frame::new()
                        .fill(fill)
                        .inner_margin(4.0)
                        .corner_radius(4.0)
                        .show(ui, |ui| {
                            ui.set_width(ui.available_width());
                            // Wrapped: "LANDED BY ANOTHER (since 9.0 s)" and its Clear button on one row
                            // were wider than the panel, and widened it for good.
                            ui.horizontal_wrapped(|ui| {
                                ui.label(
                                    RichText::new(format!("{}  ({state})", b.alarm.title()))
                                        .strong()
                                        .color(Color32::BLACK),
                                );
                                let can = if over {
                                    Ok(())
                                } else {
                                    Err("the condition is still reported")
                                };
                                if gated_button(ui, &format!("Clear {}", b.alarm.title()), can)
                                    .clicked()
                                {
                                    clear = Some(i);
                                }
                            });
                            if !over {
                                ui.label(RichText::new(meaning).color(Color32::BLACK));
                            }
                            ui.label(
                                RichText::new(b.alarm.what_to_do(over))
                                    .italics()
                                    .color(Color32::BLACK),
                            );
                        });
                }
            });
        if let Some(i) = clear {
            self.banners.remove(i);
        }
    }

    /// Draws the panel. EMERGENCY, Land and Hover come first, under nothing that wraps, appears or goes: they
    /// keep their place whatever the flight does (banners, the mission clock and manual mode come after).
    pub fn ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        ui.heading("Flight");
        if let Some(s) = sh.snap {
            self.follow(s);
        }
        let e = ui.add_sized(
            [ui.available_width(), 44.0],
            egui::Button::new(
                RichText::new("EMERGENCY")
                    .size(22.0)
                    .strong()
                    .color(Color32::WHITE),
            )
            .fill(RED),
        );
        if e.clicked() {
            sh.send(Command::Act(Action::Emergency));
        }
        ui.add(
            egui::Label::new(
                // "Ctrl + E: EMERGENCY  T: Take off  L: Land  H: Hover": short enough for the panel's width.
                RichText::new(format!(
                    "Ctrl + {}",
                    SHORTCUTS
                        .iter()
                        .map(|(k, a)| format!("{}: {a}", k.trim_start_matches("Ctrl+")))
                        .collect::<Vec<_>>()
                        .join("  ")
                ))
                .size(13.0),
            )
            .truncate(),
        );
        let button = |ui: &mut egui::Ui, label: &str, a: Action| {
            let r = gated_button(ui, label, sh.can(a));
            if r.clicked() {
                sh.send(Command::Act(a));
            }
        };
        ui.horizontal(|ui| {
            // Take off says which pre-flight check fails, if one does.
            let failed = sh.snap.and_then(|s| {
                s.preflight
                    .iter()
                    .find(|i| i.check == Check::Fail)
                    .map(|i| format!("pre-flight: {}: {}", i.name, i.text))
            });
            let can = match (&failed, sh.can(Action::TakeOff)) {
                (Some(why), Err(_)) => Err(why.as_str()),
                (_, c) => c,
            };
            if primary_button(ui, "Take off", can).clicked() {
                sh.send(Command::Act(Action::TakeOff));
            }
            button(ui, "Land", Action::Land);
            button(ui, "Hover now", Action::Hover);
        });
        ui.horizontal(|ui| {
            button(ui, "Start mission", Action::Start);
            button(ui, "Pause", Action::Pause);
            button(ui, "Resume", Action::Resume);
            button(ui, "Abort mission", Action::Abort);
        });
        // The mission clock: always one line and one bar, so that nothing below moves when it starts.
        let (clock, done) = match (sh.snap.and_then(|s| s.progress), sh.snap) {
            (Some(p), Some(s)) => {
                let paused = matches!(s.phase, crate::link::flight::Phase::Paused(..));
                // A 3-D mission's supervisor mode beside the clock.
                let mode = match (s.mission.switching, s.tick) {
                    (Some(_), Some(t)) => format!(" · {}", t.record.mode.as_str()),
                    _ => String::new(),
                };
                (
                    format!(
                        "{}{}{mode}",
                        if paused { "paused · " } else { "" },
                        mission_clock(&p)
                    ),
                    Some(p),
                )
            }
            (None, Some(s)) if s.connection.is_some() => {
                (format!("mission clock: stopped ({})", s.mission_name), None)
            }
            _ => ("mission clock: not connected".to_owned(), None),
        };
        ui.add(egui::Label::new(RichText::new(clock).strong()).truncate());
        let flown_s = sh.snap.map_or(0.0, |s| s.mission_time_s.max(0.0));
        let (fraction, text) = done.map_or((0.0, String::new()), |p| {
            (
                (p.done_s / p.span_s.max(1e-9)).clamp(0.0, 1.0) as f32,
                progress_text(&p, flown_s),
            )
        });
        ui.add(egui::ProgressBar::new(fraction).text(text));
        self.banners_ui(ui, sh.snap.and_then(|s| s.landed_by));
        let manual = sh.snap.is_some_and(|s| s.manual);
        if manual {
            ui.label(RichText::new("MANUAL").size(30.0).strong().color(AMBER));
            ui.label("the operator flies; release every key to hover");
        }
        ui.horizontal(|ui| {
            button(ui, "Resume autopilot", Action::ResumeAutopilot);
            button(ui, "Reset emergency", Action::ResetEmergency);
        });
        ui.add(
            egui::Slider::new(&mut self.manual_fraction, 0.05..=1.0)
                .text("manual authority")
                .fixed_decimals(2),
        )
        .on_hover_text(
            "the fraction of the drone's limits (tilt, climb rate, yaw rate) a held key commands",
        );
        ui.label(
            RichText::new(format!(
                "manual keys (held; the first pauses the mission): {}",
                MANUAL_KEYS
                    .iter()
                    .map(|(k, w)| format!("{k} {w}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
            .size(13.0),
        );
    }
}

/// The mission bar's text: where the plan is, and, when that is not the time flown (set-points reached early
/// move the plan ahead, a 3-D mission's turns and the smooth moves hold it back), the time flown beside it
/// ("130 / 160 s of the plan · 66 s flown", where "130 / 160 s" alone read as a clock that ran fast).
pub fn progress_text(p: &Progress, flown_s: f64) -> String {
    if (p.done_s - flown_s).abs() < 1.0 {
        format!("{:.0} / {:.0} s", p.done_s, p.span_s)
    } else {
        format!(
            "{:.0} / {:.0} s of the plan · {flown_s:.0} s flown",
            p.done_s, p.span_s
        )
    }
}

/// The mission clock in words: "lap 1 of 1: 40.0 / 120.0 s", "set-point 3 of 6: 4.0 / 20.0 s", with the
/// bridge flown, if any.
pub fn mission_clock(p: &Progress) -> String {
    let (done, total) = p.in_piece_s;
    let what = format!("{} {} of {}", p.what, p.of_kind.0, p.of_kind.1);
    let lead = format!("{what}: {done:.1} / {total:.1} s");
    match p.bridge {
        Some(why) => format!("smooth move {why} · then {lead}"),
        None => lead,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bar_says_the_time_flown_where_the_plan_ran_ahead() {
        let p = Progress {
            done_s: 130.0,
            span_s: 160.0,
            piece: (9, 10),
            in_piece_s: (1.0, 2.0),
            what: "set-point",
            of_kind: (4, 5),
            bridge: None,
        };
        assert_eq!(
            progress_text(&p, 66.0),
            "130 / 160 s of the plan · 66 s flown"
        );
        assert_eq!(progress_text(&p, 129.6), "130 / 160 s");
    }
}
