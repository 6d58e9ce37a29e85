//! The gamepad: which pads are attached, what each stick commands now, and the mapping, edited in place and
//! saved to its file (QGroundControl's joystick settings, in one section).

use std::path::PathBuf;

use egui::RichText;

use super::{AMBER, GREEN, RED, SaveGuard};
use crate::app::gamepad::{AXES, AxisBinding, BUTTONS, GamepadInput, GamepadMapping, PadNews};
use crate::link::flight::ManualInput;

/// The gamepad section.
#[derive(Debug)]
pub struct GamepadPanel {
    /// gilrs and the pads it reports.
    pub input: GamepadInput,
    /// The mapping being edited.
    pub draft: GamepadMapping,
    /// The mapping in use: the draft whenever it is valid (an invalid draft leaves the last valid one).
    pub active: GamepadMapping,
    /// The file the mapping is saved to.
    pub path: String,
    /// Asking before replacing a file not loaded here.
    pub guard: SaveGuard,
    /// The last save's outcome.
    pub message: Option<(bool, String)>,
}

impl GamepadPanel {
    /// The panel with `mapping`, loaded from `path` (or the defaults, to be saved there).
    pub fn new(mapping: GamepadMapping, path: PathBuf, loaded: bool) -> Self {
        Self {
            input: GamepadInput::open(),
            draft: mapping,
            active: mapping,
            path: path.display().to_string(),
            guard: SaveGuard {
                own: loaded.then_some(path),
                ..SaveGuard::default()
            },
            message: None,
        }
    }

    /// Follows the pads' events; the news among them.
    pub fn poll(&mut self) -> Vec<PadNews> {
        if self.draft.check().is_ok() {
            self.active = self.draft;
        }
        self.input.poll(&self.active)
    }

    /// Follows the pads' events at session time `t`: a mapped button sends its action to the flight loop,
    /// and the log says what a pad did (unplugged while its sticks commanded: the drone hovers).
    pub fn follow(
        &mut self,
        tx: &std::sync::mpsc::Sender<crate::app::flight_loop::Command>,
        log: &mut super::LogPanel,
        t: f64,
        commanding: bool,
    ) {
        use crate::record::Level;
        for news in self.poll() {
            match news {
                PadNews::Pressed(a) => {
                    let _ = tx.send(crate::app::flight_loop::Command::Act(a));
                    log.push(t, Level::Info, format!("gamepad: {a} pressed"));
                }
                PadNews::Connected(name) => {
                    log.push(t, Level::Info, format!("gamepad attached: {name}"));
                }
                PadNews::Unplugged(name) => {
                    let hover = if commanding {
                        ": its sticks no longer command, the drone hovers"
                    } else {
                        ""
                    };
                    log.push(t, Level::Warn, format!("gamepad unplugged: {name}{hover}"));
                }
            }
        }
    }

    /// The pads' manual command at `fraction` of the drone's limits.
    pub fn command(&self, fraction: f64) -> ManualInput {
        self.input.pads.input(&self.active, fraction)
    }

    /// One line: the pads attached and the buttons that act, or why pads cannot be read.
    pub fn status(&self) -> (egui::Color32, String) {
        let b = &self.active.buttons;
        let names: Vec<&str> = self
            .input
            .pads
            .pads
            .values()
            .map(|p| p.name.as_str())
            .collect();
        match (&self.input.unavailable, names.is_empty()) {
            (Some(why), _) => (AMBER, format!("gamepad: {why}")),
            (None, true) => (egui::Color32::GRAY, "gamepad: none attached".to_owned()),
            (None, false) => (
                GREEN,
                format!(
                    "gamepad: {} · EMERGENCY {:?} · land {:?}",
                    names.join(", "),
                    b.emergency,
                    b.land
                ),
            ),
        }
    }

    /// Draws the section: the status line, then (opened) the mapping.
    pub fn ui(&mut self, ui: &mut egui::Ui, fraction: f64) {
        let (colour, line) = self.status();
        ui.colored_label(colour, line);
        egui::CollapsingHeader::new("Gamepad mapping")
            .id_salt("gamepad")
            .show(ui, |ui| self.mapping_ui(ui, fraction));
    }

    fn mapping_ui(&mut self, ui: &mut egui::Ui, fraction: f64) {
        let now = self.command(fraction);
        let sent = [now.roll, now.pitch, now.gaz, now.yaw];
        egui::Grid::new("gamepad axes")
            .num_columns(4)
            .striped(true)
            .show(ui, |ui| {
                ui.label(RichText::new("command").strong());
                ui.label(RichText::new("axis").strong());
                ui.label(RichText::new("invert").strong());
                ui.label(RichText::new("now").strong());
                ui.end_row();
                let a = &mut self.draft.axes;
                let rows: [(&str, &mut AxisBinding); 4] = [
                    ("roll", &mut a.roll),
                    ("pitch", &mut a.pitch),
                    ("gaz", &mut a.gaz),
                    ("yaw", &mut a.yaw),
                ];
                for ((name, bind), value) in rows.into_iter().zip(sent) {
                    ui.label(name);
                    egui::ComboBox::from_id_salt(("gamepad axis", name))
                        .width(110.0)
                        .selected_text(format!("{:?}", bind.axis))
                        .show_ui(ui, |ui| {
                            for axis in AXES {
                                ui.selectable_value(&mut bind.axis, axis, format!("{axis:?}"));
                            }
                        });
                    let invert = bind.invert;
                    ui.checkbox(&mut bind.invert, "")
                        .on_hover_text(format!("turn {name}'s sign round"))
                        .widget_info(|| {
                            egui::WidgetInfo::selected(
                                egui::WidgetType::Checkbox,
                                true,
                                invert,
                                format!("invert {name}"),
                            )
                        });
                    // Fixed width: the grid does not move as the numbers change.
                    ui.add_sized(
                        [44.0, 18.0],
                        egui::Label::new(RichText::new(format!("{value:+.2}")).monospace()),
                    );
                    ui.end_row();
                }
            });
        ui.horizontal(|ui| {
            let l = ui.label("dead zone");
            ui.add(
                egui::Slider::new(
                    &mut self.draft.dead_zone,
                    0.0..=GamepadMapping::MAX_DEAD_ZONE,
                )
                .fixed_decimals(2),
            )
            .labelled_by(l.id);
        });
        let b = &mut self.draft.buttons;
        for (name, button) in [("EMERGENCY", &mut b.emergency), ("land", &mut b.land)] {
            ui.horizontal(|ui| {
                ui.label(format!("{name} button"));
                egui::ComboBox::from_id_salt(("gamepad button", name))
                    .width(110.0)
                    .selected_text(format!("{button:?}"))
                    .show_ui(ui, |ui| {
                        for b in BUTTONS {
                            ui.selectable_value(button, b, format!("{b:?}"));
                        }
                    });
            });
        }
        if let Err((_, why)) = self.draft.check() {
            ui.colored_label(RED, format!("{why} (the last valid mapping stays in use)"));
        }
        ui.horizontal(|ui| {
            let l = ui.label("file");
            ui.add(egui::TextEdit::singleline(&mut self.path).desired_width(180.0))
                .labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            if ui.button("Save mapping").clicked() {
                let p = PathBuf::from(&self.path);
                if let Err((_, why)) = self.draft.check() {
                    self.message = Some((false, format!("not saved: {why}")));
                } else if self.path.trim().is_empty() {
                    self.message = Some((false, "type the file to save to first".into()));
                } else if self.guard.may_save(&p) {
                    self.save(&p);
                }
            }
            if ui.button("Defaults").clicked() {
                self.draft = GamepadMapping::default();
            }
        });
        if let Some(p) = self.guard.ui(ui) {
            self.save(&p);
        }
        if let Some((ok, m)) = &self.message {
            ui.colored_label(if *ok { GREEN } else { RED }, m);
        }
    }

    fn save(&mut self, p: &std::path::Path) {
        self.message = Some(self.guard.write(p, &self.draft.to_toml()));
    }
}
