//! The control law flown: the switch (turn, then the XZ PVTOL law) or the full-state law, chosen on the
//! ground for every mission flown after it.

use super::Shared;
use crate::app::flight_loop::Command;
use crate::params::ControlLaw;

/// The law chooser, above the gains.
#[derive(Debug, Clone, Default)]
pub struct LawPanel;

impl LawPanel {
    /// Draws the chooser: the law of the mission flown, the other one to click.
    pub fn ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        let flown = sh.snap.map(|s| s.mission.control.law);
        ui.horizontal_wrapped(|ui| {
            ui.label("Control law:");
            for law in [ControlLaw::Switching, ControlLaw::FullState] {
                let hover = match law {
                    ControlLaw::Switching => {
                        "Turn to the leg (ALIGN), then the paper's XZ law along it (TRANSLATE), with its dwell-time certificate"
                    }
                    ControlLaw::FullState => {
                        "x, y, z and the heading at once: turns while it flies, no stop at the corners"
                    }
                };
                if ui
                    .selectable_label(flown == Some(law), law.name())
                    .on_hover_text(hover)
                    .clicked()
                    && flown != Some(law)
                {
                    sh.send(Command::SetLaw(law));
                }
            }
        });
    }
}
