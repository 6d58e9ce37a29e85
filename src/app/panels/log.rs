//! The window's event log: every event of the flights, the link and the operator's edits on the session
//! clock, WARN in amber and ERROR in red, filtered by level, in a panel the operator can resize.

use std::collections::VecDeque;

use egui::RichText;

use super::{AMBER, RED};
use crate::record::Level;

/// One line of the log.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    /// Session time, s.
    pub t_s: f64,
    /// Its level.
    pub level: Level,
    /// What happened.
    pub text: String,
}

impl std::fmt::Display for LogLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:9.2} s  {:<5}  {}",
            self.t_s,
            self.level.as_str(),
            self.text
        )
    }
}

/// The lowest level shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Filter {
    /// Everything.
    #[default]
    All,
    /// WARN and ERROR.
    Warnings,
    /// ERROR only.
    Errors,
}

impl Filter {
    fn shows(self, l: Level) -> bool {
        match self {
            Filter::All => true,
            Filter::Warnings => l != Level::Info,
            Filter::Errors => l == Level::Error,
        }
    }
}

/// The event log.
#[derive(Debug, Clone, Default)]
pub struct LogPanel {
    /// The latest lines (at most [`Self::LINES`]), oldest first.
    pub lines: VecDeque<LogLine>,
    /// What is shown.
    pub filter: Filter,
}

impl LogPanel {
    /// Lines kept.
    pub const LINES: usize = 500;

    /// Adds a line.
    pub fn push(&mut self, t_s: f64, level: Level, text: impl Into<String>) {
        if self.lines.len() == Self::LINES {
            self.lines.pop_front();
        }
        self.lines.push_back(LogLine {
            t_s,
            level,
            text: text.into(),
        });
    }

    /// Whether a line's text contains `s`.
    pub fn contains(&self, s: &str) -> bool {
        self.lines.iter().any(|l| l.text.contains(s))
    }

    /// Draws the log.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.label(RichText::new("Event log").strong());
            ui.label("(session clock)");
            ui.separator();
            ui.label("show");
            for (f, name) in [
                (Filter::All, "all"),
                (Filter::Warnings, "WARN and ERROR"),
                (Filter::Errors, "ERROR"),
            ] {
                ui.selectable_value(&mut self.filter, f, name);
            }
            let (w, e) = self.lines.iter().fold((0, 0), |(w, e), l| match l.level {
                Level::Warn => (w + 1, e),
                Level::Error => (w, e + 1),
                Level::Info => (w, e),
            });
            ui.separator();
            ui.colored_label(AMBER, format!("{w} WARN"));
            ui.colored_label(RED, format!("{e} ERROR"));
        });
        // A rule under the header: the scrolled lines start below it, never half under it.
        ui.separator();
        egui::ScrollArea::vertical()
            .auto_shrink([false, false])
            .stick_to_bottom(true)
            .show(ui, |ui| {
                for l in self.lines.iter().filter(|l| self.filter.shows(l.level)) {
                    let text = RichText::new(l.to_string()).monospace();
                    ui.label(match l.level {
                        Level::Info => text,
                        Level::Warn => text.color(AMBER),
                        Level::Error => text.color(RED).strong(),
                    });
                }
            });
    }
}
