//! The mission editor panel: the waypoint list, the ellipse, the file, and sending the mission to the flight.

use std::path::PathBuf;

use super::{AMBER, GREEN, RED, SaveGuard, Shared};
use crate::app::flight_loop::Command;
use crate::app::mission_editor::{DraftField, Editor, EllipseEdit, MissionDraft};
use crate::link::flight::Phase;

/// The mission editor panel: list, ellipse, file, apply.
#[derive(Debug, Clone)]
pub struct MissionPanel {
    /// The editor.
    pub editor: Editor,
    /// Mission file path.
    pub path: String,
    /// Validation or file error to show.
    pub error: Option<String>,
    /// Last message.
    pub message: Option<String>,
    /// A mission waiting for the operator to confirm the switch point, while another runs.
    pub confirm: Option<crate::mission::Mission>,
    /// Asks before replacing a file not loaded here.
    pub guard: SaveGuard,
    /// The draft validated by the foundation's rules: the mission, or the field an error concerns and the
    /// error (refreshed by [`Self::validate`]).
    pub check: Result<crate::mission::Mission, (DraftField, String)>,
    /// The draft `check` was computed from.
    checked: Option<MissionDraft>,
    /// "Load mission" was pressed over unsaved edits: the question is open.
    pub confirm_load: bool,
    /// The last draft that passed, as a mission (the canvas keeps its path while the draft has an error).
    pub last_valid: Option<crate::mission::Mission>,
}

impl MissionPanel {
    /// A panel editing `draft`, from `path`.
    pub fn new(draft: MissionDraft, path: String) -> Self {
        Self {
            editor: Editor::new(draft),
            error: None,
            message: None,
            confirm: None,
            guard: SaveGuard {
                own: Some(PathBuf::from(&path)),
                ..SaveGuard::default()
            },
            path,
            check: Err((DraftField::Mission, "not validated yet".into())),
            checked: None,
            confirm_load: false,
            last_valid: None,
        }
    }

    fn save(&mut self, p: &std::path::Path) {
        // The loaded file edited in place, checked by the foundation's rules before it is written.
        let text = self.editor.draft.to_file_text().and_then(|text| {
            crate::mission::Mission::from_source(&crate::files::Source::from_text(p, text.clone()))
                .map(|_| text)
                .map_err(|e| e.to_string())
        });
        let text = match text {
            Ok(t) => t,
            Err(e) => {
                self.error = Some(format!("{}: not saved: {e}", p.display()));
                return;
            }
        };
        match crate::files::replace(p, &text) {
            Ok(()) => {
                self.error = None;
                self.message = Some(format!("saved {}", p.display()));
                self.guard.own = Some(p.to_owned());
                self.editor.draft.saved_as(text);
            }
            Err(e) => {
                self.error = Some(format!(
                    "{}: cannot save: {e} (the file on disk is unchanged)",
                    p.display()
                ))
            }
        }
    }

    /// Validates the draft when it changed (called every frame: the canvas previews it, the fields show its
    /// errors).
    pub fn validate(&mut self) {
        if self.checked.as_ref() == Some(&self.editor.draft) {
            return;
        }
        self.check = self
            .editor
            .draft
            .validate(std::path::Path::new(&self.path))
            .map_err(|(f, e)| (f, e.message));
        // The draft changed: an error about the one before (a Save's or "Use this mission"'s, with its file
        // and line) no longer describes it once the new one passes.
        if self.checked.is_some() && self.check.is_ok() {
            self.error = None;
        }
        if let Ok(m) = &self.check {
            self.last_valid = Some(m.clone());
        }
        self.checked = Some(self.editor.draft.clone());
    }

    /// The validation error about `field`, if any.
    fn field_error(&self, field: DraftField) -> Option<&str> {
        match &self.check {
            Err((f, e)) if *f == field => Some(e),
            _ => None,
        }
    }

    /// Draws the panel: the file, the apply row (and the confirmation while a mission runs), the waypoints,
    /// the ellipse.
    pub fn ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        ui.heading("Mission");
        let running = sh
            .snap
            .is_some_and(|s| matches!(s.phase, Phase::Mission(_) | Phase::Paused(..)));
        self.file_ui(ui);
        self.flown_ui(ui, sh);
        self.apply_ui(ui, sh, running);
        self.status_ui(ui);
        self.waypoints_ui(ui);
        ui.separator();
        self.ellipse_ui(ui);
    }

    /// One line of fixed height above the waypoints, whatever it says (the field being edited never moves
    /// when an error comes or goes): the last error or message, else the draft's validation error, named by
    /// the draft's part (`waypoint #2: ...`); its whole text on hover.
    fn status_ui(&self, ui: &mut egui::Ui) {
        let (color, text) = match (&self.error, &self.message, &self.check) {
            (Some(e), _, _) => (RED, e.clone()),
            (None, _, Err((f, e))) => (RED, format!("{}: {e}", Self::field_name(*f))),
            (None, Some(m), _) => (GREEN, m.clone()),
            (None, None, Ok(_)) => (GREEN, String::new()),
        };
        let line = ui.add(egui::Label::new(egui::RichText::new(&text).color(color)).truncate());
        if !text.is_empty() {
            line.on_hover_text(text);
        }
    }

    /// The part of the draft a validation error is about, as the operator finds it in the panel.
    fn field_name(f: DraftField) -> String {
        match f {
            DraftField::Mission => "mission".into(),
            DraftField::Waypoints => "waypoints".into(),
            DraftField::Waypoint(i) => format!("waypoint #{}", i + 1),
            DraftField::Ellipse => "ellipse".into(),
        }
    }

    /// Whether the draft is the mission the flight flies: a marker when it differs.
    pub fn draft_differs(&self, flown: &crate::mission::Mission) -> Option<bool> {
        let m = self.check.as_ref().ok()?;
        Some(
            m.pieces != flown.pieces
                || m.params != flown.params
                // The law is the operator's choice (the law panel), not the draft's.
                || crate::params::ControlSettings {
                    law: flown.control.law,
                    ..m.control
                } != flown.control
                || m.start != flown.start,
        )
    }

    /// One line (truncated, never wrapped: the rows below must not move when it changes), details on hover.
    fn flown_ui(&self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        let Some(s) = sh.snap else { return };
        let (color, text, hover) = match self.draft_differs(&s.mission) {
            Some(true) => (
                AMBER,
                "* draft differs from the mission flown",
                format!(
                    "\"{}\" is flown; \"Use this mission\" sends the draft to the flight",
                    s.mission.name
                ),
            ),
            Some(false) => (
                GREEN,
                "the draft is the mission flown",
                format!("\"{}\"", s.mission.name),
            ),
            None => (
                RED,
                "the draft is not a valid mission",
                "see the errors under its fields".to_owned(),
            ),
        };
        ui.add(egui::Label::new(egui::RichText::new(text).color(color)).truncate())
            .on_hover_text(hover);
    }

    /// The mission file: its path, load and save.
    fn file_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let l = ui.label("Mission file");
            ui.add(egui::TextEdit::singleline(&mut self.path).desired_width(f32::INFINITY))
                .labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            if ui.button("Load mission").clicked() {
                if self.unsaved() {
                    self.confirm_load = true;
                } else {
                    self.load();
                }
            }
            if ui.button("Save mission").clicked() {
                let p = PathBuf::from(&self.path);
                match self.editor.draft.compile(&p) {
                    Err(e) => self.error = Some(e.to_string()),
                    Ok(_) => {
                        if self.guard.may_save(&p) {
                            self.save(&p);
                        }
                    }
                }
            }
        });
        if self.confirm_load {
            ui.colored_label(
                AMBER,
                format!(
                    "The draft has edits that are not saved. Load {} over them? (Undo brings them back.)",
                    self.path
                ),
            );
            ui.horizontal(|ui| {
                if ui.button("Load, discarding the edits").clicked() {
                    self.confirm_load = false;
                    self.load();
                }
                if ui.button("Keep editing").clicked() {
                    self.confirm_load = false;
                }
            });
        }
        if let Some(p) = self.guard.ui(ui) {
            self.save(&p);
        }
    }

    /// Whether the draft differs from the file it was loaded from or last saved as.
    fn unsaved(&self) -> bool {
        let d = &self.editor.draft;
        d.source.as_ref().is_some_and(|l| {
            let mut bare = d.clone();
            bare.source = None;
            bare != l.draft
        })
    }

    /// Loads the mission file named in the field into the editor (undoable).
    fn load(&mut self) {
        match MissionDraft::load(&PathBuf::from(&self.path)) {
            Ok(d) => {
                self.editor.checkpoint();
                self.editor.draft = d;
                self.guard.own = Some(PathBuf::from(&self.path));
                self.error = None;
                self.message = Some(format!("loaded {}", self.path));
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Undo, redo, "Use this mission", and the switch-point confirmation while a mission runs.
    fn apply_ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>, running: bool) {
        ui.horizontal(|ui| {
            let (u, r) = self.editor.can_undo();
            if ui.add_enabled(u, egui::Button::new("Undo")).clicked() {
                self.editor.undo();
            }
            if ui.add_enabled(r, egui::Button::new("Redo")).clicked() {
                self.editor.redo();
            }
            let apply = ui.button("Use this mission").on_hover_text(if running {
                "a mission is running: you choose whether the new one takes over at the end of the current piece"
            } else {
                "send the edited mission to the flight"
            });
            if apply.clicked() {
                match self.editor.draft.compile(&PathBuf::from(&self.path)) {
                    Ok(m) if running => {
                        self.error = None;
                        self.confirm = Some(m);
                    }
                    Ok(m) => {
                        sh.send(Command::SetMission(Box::new(m)));
                        self.error = None;
                        self.message = Some("mission sent to the flight".into());
                    }
                    // An invalid draft is named by its part (the TOML's line would be the generated text's,
                    // not the file's).
                    Err(e) => {
                        self.error = Some(match &self.check {
                            Err((f, why)) => {
                                format!("not sent: {}: {why}", Self::field_name(*f))
                            }
                            Ok(_) => format!("not sent: {}", e.message),
                        })
                    }
                }
            }
        });
        if !running {
            self.confirm = None;
        }
        if let Some(m) = &self.confirm {
            ui.colored_label(
                AMBER,
                format!(
                    "A mission is running. Switch to \"{}\" at the end of the piece being flown (the current move, hold or lap)? The drone then hovers until you start it.",
                    m.name
                ),
            );
            ui.horizontal(|ui| {
                if ui.button("Switch at the end of the piece").clicked()
                    && let Some(m) = self.confirm.take()
                {
                    sh.send(Command::QueueMission(Box::new(m)));
                    self.message = Some("mission queued".into());
                }
                if ui.button("Keep the current mission").clicked() {
                    self.confirm = None;
                }
            });
        }
        // "mission queued" says what the flight's own line says below; once nothing is queued (it took over,
        // was cancelled, or the mission was aborted), it no longer holds.
        if sh.snap.is_some_and(|s| s.queued.is_none())
            && self.message.as_deref() == Some("mission queued")
        {
            self.message = None;
        }
        if let Some((name, at_s)) = sh.snap.and_then(|s| s.queued.as_ref()) {
            ui.horizontal(|ui| {
                ui.colored_label(
                    AMBER,
                    format!("queued: \"{name}\" takes over at t = {at_s:.1} s"),
                );
                if ui.button("Cancel the queued mission").clicked() {
                    sh.send(Command::CancelQueued);
                }
            });
        }
    }

    /// Whether the draft is a 3-D mission's (a y off the plane, or a compiled mission with a supervisor).
    pub fn three_d(&self) -> bool {
        self.editor.draft.waypoints.iter().any(|w| w.y != 0.0)
            || self
                .check
                .as_ref()
                .ok()
                .or(self.last_valid.as_ref())
                .is_some_and(|m| m.switching.is_some())
    }

    /// One waypoint's row: select, x, (y,) z, hold, up, down, delete; the action asked for, if any.
    fn waypoint_row(
        &mut self,
        ui: &mut egui::Ui,
        i: usize,
        n: usize,
        three_d: bool,
    ) -> Option<RowAction> {
        let mut action = None;
        ui.horizontal(|ui| {
            let selected = self.editor.selected == Some(i);
            // A row with an error has its number in red (the error is on the status line above and on
            // hover): no line appears or goes under it, so the rows below never move.
            let error = self.field_error(DraftField::Waypoint(i)).map(str::to_owned);
            let number = egui::RichText::new(format!("#{}", i + 1));
            let number = if error.is_some() {
                number.color(RED).strong()
            } else {
                number
            };
            let r = ui.selectable_label(selected, number);
            if r.clicked() {
                self.editor.selected = Some(i);
            }
            if let Some(e) = error {
                r.on_hover_text(e);
            }
            let before = self.editor.draft.clone();
            let w = &mut self.editor.draft.waypoints[i];
            let lx = ui.label("x");
            let c1 = ui
                .add(egui::DragValue::new(&mut w.x).speed(0.05))
                .labelled_by(lx.id);
            // A 3-D mission's y beside x (the top view drags both).
            let cy = three_d.then(|| {
                let ly = ui.label("y");
                ui.add(egui::DragValue::new(&mut w.y).speed(0.05))
                    .labelled_by(ly.id)
            });
            let lz = ui.label("z");
            let c2 = ui
                .add(egui::DragValue::new(&mut w.z).speed(0.05))
                .labelled_by(lz.id);
            let lh = ui.label("hold s");
            let c3 = ui
                .add(egui::DragValue::new(&mut w.hold_s).speed(0.5))
                .labelled_by(lh.id);
            let mut fields = vec![&c1, &c2, &c3];
            fields.extend(cy.as_ref());
            if fields
                .iter()
                .any(|r| r.drag_started() || (r.changed() && !r.dragged()))
            {
                // One undo step per edit: record the draft as it was before it.
                self.editor.push_undo(before);
            }
            if ui
                .add_enabled(i > 0, egui::Button::new("up").small())
                .clicked()
            {
                action = Some(RowAction::Up);
            }
            if ui
                .add_enabled(i + 1 < n, egui::Button::new("down").small())
                .clicked()
            {
                action = Some(RowAction::Down);
            }
            if ui.small_button("delete").clicked() {
                action = Some(RowAction::Delete);
            }
        });
        action
    }

    /// The waypoint list and its row actions.
    fn waypoints_ui(&mut self, ui: &mut egui::Ui) {
        let three_d = self.three_d();
        ui.label(if three_d {
            "Waypoints (click the side view to add; drag in the top view for x and y, in the side view for z):"
        } else {
            "Waypoints (click the canvas to add, drag to move):"
        });
        let mut action: Option<(usize, RowAction)> = None;
        let n = self.editor.draft.waypoints.len();
        egui::ScrollArea::vertical()
            .max_height(180.0)
            .show(ui, |ui| {
                for i in 0..n {
                    if let Some(a) = self.waypoint_row(ui, i, n, three_d) {
                        action = Some((i, a));
                    }
                }
            });
        match action {
            Some((i, RowAction::Up)) => self.editor.move_up(i),
            Some((i, RowAction::Down)) => self.editor.move_down(i),
            Some((i, RowAction::Delete)) => self.editor.delete(i),
            None => {}
        }
        if let Some(i) = self.editor.selected
            && ui.button("Delete selected waypoint").clicked()
        {
            self.editor.delete(i);
        }
    }

    /// The ellipse segment: on or off, and its labelled fields.
    fn ellipse_ui(&mut self, ui: &mut egui::Ui) {
        let mut has = self.editor.draft.ellipse.is_some();
        if ui
            .checkbox(&mut has, "Ellipse after the waypoints")
            .changed()
        {
            self.editor.checkpoint();
            self.editor.draft.ellipse = has.then(EllipseEdit::default);
        }
        let before = self.editor.draft.clone();
        let Some(e) = &mut self.editor.draft.ellipse else {
            return;
        };
        let mut responses = Vec::new();
        // No clamps: a value the mission rules refuse is shown with the rule, under the fields.
        let mut field = |ui: &mut egui::Ui, label: &str, v: &mut f64, speed: f64| {
            let l = ui.label(label);
            responses.push(
                ui.add(egui::DragValue::new(v).speed(speed))
                    .labelled_by(l.id),
            );
        };
        ui.horizontal(|ui| {
            field(ui, "centre x", &mut e.center.0, 0.05);
            field(ui, "centre z", &mut e.center.1, 0.05);
        });
        ui.horizontal(|ui| {
            field(ui, "semi-axis x", &mut e.semi_axes.0, 0.05);
            field(ui, "semi-axis z", &mut e.semi_axes.1, 0.05);
        });
        ui.horizontal(|ui| {
            field(ui, "period s", &mut e.period_s, 1.0);
            field(ui, "phase deg", &mut e.phase_deg, 1.0);
            field(ui, "laps", &mut e.laps, 0.1);
        });
        // One undo step per edit, as for the waypoints.
        if responses
            .iter()
            .any(|r| r.drag_started() || (r.changed() && !r.dragged()))
        {
            self.editor.push_undo(before);
        }
    }
}

/// What a waypoint row's buttons ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowAction {
    /// Move it one place earlier.
    Up,
    /// Move it one place later.
    Down,
    /// Delete it.
    Delete,
}
