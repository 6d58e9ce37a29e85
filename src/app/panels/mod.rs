//! The window's panels, one struct with a `ui` method per file, as in egui's demo app. They hold what the
//! operator is editing; the flight loop is reached only through [`Command`]s, and what it reports arrives as
//! [`Snapshot`]s.

mod camera;
mod controls;
mod gains;
mod gamepad;
mod instruments;
mod law;
mod link;
mod log;
mod mission;
mod plots;
mod recording;
mod save_guard;
mod tune;

use std::sync::mpsc::Sender;

use egui::Color32;

pub use self::camera::CameraPanel;
pub use self::controls::{Alarm, Banner, ControlsPanel, MANUAL_KEYS, mission_clock};
pub use self::gains::GainsPanel;
pub use self::gamepad::GamepadPanel;
pub use self::instruments::{InstrumentsPanel, Readout};
pub use self::law::LawPanel;
pub use self::link::LinkPanel;
pub use self::log::{Filter, LogLine, LogPanel};
pub use self::mission::{MissionPanel, RowAction};
pub use self::plots::{History, PlotsPanel};
pub use self::recording::RecordingPanel;
pub use self::save_guard::SaveGuard;
pub use self::tune::{TuneAction, TuneSection};
use super::flight_loop::{ACTIONS, Command, Snapshot};
use crate::link::flight::{Action, Phase};

/// Green, amber and red of the status displays.
pub const GREEN: Color32 = Color32::from_rgb(80, 200, 120);
/// Amber.
pub const AMBER: Color32 = Color32::from_rgb(240, 180, 40);
/// Red.
pub const RED: Color32 = Color32::from_rgb(230, 70, 60);

/// What every panel may read and send.
pub struct Shared<'a> {
    /// The latest snapshot of the flight loop.
    pub snap: Option<&'a Snapshot>,
    /// Commands to the flight loop.
    pub tx: &'a Sender<Command>,
}

impl Shared<'_> {
    pub(crate) fn send(&self, c: Command) {
        let _ = self.tx.send(c);
    }

    /// Whether `a` can act now, or why not.
    pub fn can(&self, a: Action) -> Result<(), &'static str> {
        match self.snap {
            None => Err("waiting for the flight loop"),
            Some(s) => ACTIONS
                .iter()
                .position(|x| *x == a)
                .map_or(Err("unknown"), |i| s.can[i]),
        }
    }
}

/// A button enabled when `can` is Ok; disabled, it says why on hover.
pub(crate) fn gated_button(
    ui: &mut egui::Ui,
    label: &str,
    can: Result<(), &str>,
) -> egui::Response {
    let r = ui.add_enabled(can.is_ok(), egui::Button::new(label));
    match can {
        Err(why) => r.on_disabled_hover_text(why),
        Ok(()) => r,
    }
}

/// The next step's button: like [`gated_button`], filled and bold while it can act, so that the first
/// action stands out from the disabled buttons around it.
pub(crate) fn primary_button(
    ui: &mut egui::Ui,
    label: &str,
    can: Result<(), &str>,
) -> egui::Response {
    let button = match can {
        Ok(()) => {
            egui::Button::new(egui::RichText::new(label).strong().color(Color32::BLACK)).fill(GREEN)
        }
        Err(_) => egui::Button::new(label),
    };
    let r = ui.add_enabled(can.is_ok(), button);
    match can {
        Err(why) => r.on_disabled_hover_text(why),
        Ok(()) => r,
    }
}

pub(crate) fn level(v: f64, amber: f64, red: f64, higher_is_worse: bool) -> Color32 {
    let (a, r) = if higher_is_worse {
        (v >= amber, v >= red)
    } else {
        (v <= amber, v <= red)
    };
    if r {
        RED
    } else if a {
        AMBER
    } else {
        GREEN
    }
}

/// Name of a phase for the operator.
pub fn phase_name(p: Phase) -> &'static str {
    p.name()
}

/// The keyboard shortcuts (they work whatever has focus).
pub const SHORTCUTS: [(&str, Action); 4] = [
    ("Ctrl+E", Action::Emergency),
    ("Ctrl+T", Action::TakeOff),
    ("Ctrl+L", Action::Land),
    ("Ctrl+H", Action::Hover),
];
