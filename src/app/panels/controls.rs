//! The flight controls: take off, land, hover, the mission's start, pause, resume and abort, emergency.

use egui::{Color32, RichText};

use super::{RED, SHORTCUTS, Shared, gated_button};
use crate::app::flight_loop::Command;
use crate::link::flight::Action;

/// Flight controls: take off, start / pause / resume / abort, hover, land, emergency.
#[derive(Debug, Clone, Default)]
pub struct ControlsPanel;

impl ControlsPanel {
    /// Draws the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        ui.heading("Flight");
        let button = |ui: &mut egui::Ui, label: &str, a: Action| {
            let r = gated_button(ui, label, sh.can(a));
            if r.clicked() {
                sh.send(Command::Act(a));
            }
        };
        ui.horizontal(|ui| {
            button(ui, "Take off", Action::TakeOff);
            button(ui, "Land", Action::Land);
            button(ui, "Hover now", Action::Hover);
        });
        ui.horizontal(|ui| {
            button(ui, "Start mission", Action::Start);
            button(ui, "Pause", Action::Pause);
            button(ui, "Resume", Action::Resume);
            button(ui, "Abort mission", Action::Abort);
        });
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
        ui.label(
            RichText::new(
                SHORTCUTS
                    .iter()
                    .map(|(k, a)| format!("{k}: {a:?}"))
                    .collect::<Vec<_>>()
                    .join("   "),
            )
            .small(),
        );
    }
}
