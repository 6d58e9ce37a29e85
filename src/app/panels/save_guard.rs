//! Asking before a save replaces a file the panel did not load.

use std::path::PathBuf;

use super::AMBER;

/// Saving over files: the file a panel loaded or saved may be replaced at once (a mission is edited in place,
/// so nothing of it is lost), and a new name is written at once; any other existing file only after the
/// operator says so.
#[derive(Debug, Clone, Default)]
pub struct SaveGuard {
    /// The file loaded or saved here last.
    pub own: Option<PathBuf>,
    /// The save waiting for an answer: the file and the question.
    pub asking: Option<(PathBuf, String)>,
    /// Whether the question has been scrolled into view (once, when it is put).
    pub shown: bool,
}

impl SaveGuard {
    /// Whether `path` may be written now; if not, the question is put (see [`Self::ui`]).
    pub fn may_save(&mut self, path: &std::path::Path) -> bool {
        self.asking = None;
        if !path.exists() || self.own.as_deref() == Some(path) {
            return true;
        }
        let question = format!(
            "{} exists and was not loaded here. Replace it?",
            path.display()
        );
        self.asking = Some((path.to_owned(), question));
        self.shown = false;
        false
    }

    /// Replaces `path` with `text` (atomically: a failed save leaves the file as it was); on success the file
    /// is this panel's own from now on. The outcome as the panel says it: (saved, message).
    pub fn write(&mut self, path: &std::path::Path, text: &str) -> (bool, String) {
        match crate::files::replace(path, text) {
            Ok(()) => {
                self.own = Some(path.to_owned());
                (true, format!("saved {}", path.display()))
            }
            Err(e) => (
                false,
                format!(
                    "{}: cannot save: {e} (the file on disk is unchanged)",
                    path.display()
                ),
            ),
        }
    }

    /// Draws the pending question; the file to write when the operator confirms.
    pub fn ui(&mut self, ui: &mut egui::Ui) -> Option<PathBuf> {
        let (path, question) = self.asking.clone()?;
        ui.colored_label(AMBER, question);
        let mut confirmed = None;
        let answers = ui.horizontal(|ui| {
            if ui.button("Replace it").clicked() {
                confirmed = Some(path.clone());
                self.asking = None;
            }
            if ui.button("Keep it").clicked() {
                self.asking = None;
            }
        });
        // Put under a button at the foot of a panel, the question would open out of sight: it is brought
        // into view when it is put.
        if !self.shown {
            answers.response.scroll_to_me(Some(egui::Align::BOTTOM));
            self.shown = true;
        }
        confirmed
    }
}
