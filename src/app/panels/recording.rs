//! The recording panel: an `.rrd` started and stopped while flying, never over an existing file.

use std::path::PathBuf;

use super::{AMBER, GREEN, Shared};
use crate::app::flight_loop::Command;

/// Recording to an `.rrd` while flying: a path, start and stop. An existing file is never overwritten: the
/// panel says so and offers the next free name beside it.
#[derive(Debug, Clone)]
pub struct RecordingPanel {
    /// The file to record to, as typed.
    pub path: String,
    /// Why the last start did not happen, if it did not.
    pub message: Option<String>,
    /// A free name offered instead of an existing file.
    pub instead: Option<PathBuf>,
}

impl Default for RecordingPanel {
    fn default() -> Self {
        Self {
            path: "flight.rrd".into(),
            message: None,
            instead: None,
        }
    }
}

impl RecordingPanel {
    fn start(&mut self, sh: &Shared<'_>, p: PathBuf) {
        if p.exists() {
            let dir = p.parent().unwrap_or(std::path::Path::new("."));
            let stem = p
                .file_stem()
                .map_or("flight".into(), |s| s.to_string_lossy().into_owned());
            self.message = Some(format!("{} exists: it is not overwritten", p.display()));
            self.instead = Some(crate::telemetry::fresh_path(dir, &stem));
        } else {
            sh.send(Command::Record(Some(p)));
            self.message = None;
            self.instead = None;
        }
    }

    /// Draws the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        ui.heading("Recording");
        ui.horizontal(|ui| {
            let l = ui.label("Recording file");
            ui.text_edit_singleline(&mut self.path).labelled_by(l.id);
        });
        let recording = sh.snap.and_then(|s| s.recording.clone());
        ui.horizontal(|ui| match &recording {
            None => {
                if ui.button("Start recording").clicked() {
                    self.start(sh, PathBuf::from(&self.path));
                }
            }
            Some(r) => {
                if ui.button("Stop recording").clicked() {
                    sh.send(Command::Record(None));
                }
                ui.colored_label(GREEN, format!("recording {}", r.display()));
            }
        });
        if recording.is_none() {
            if let Some(m) = &self.message {
                ui.colored_label(AMBER, m);
            }
            if let Some(p) = self.instead.clone() {
                let label = format!("Record to {} instead", p.display());
                if ui.button(label).clicked() {
                    self.path = p.display().to_string();
                    self.start(sh, p);
                }
            }
        }
    }
}
