//! The window's panels: structs with a `ui` method, as in egui's demo app. They hold what the operator is
//! editing; the flight loop is reached only through [`Command`]s, and what it reports arrives as
//! [`Snapshot`]s.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::mpsc::Sender;

use egui::{Color32, RichText};

use super::flight_loop::{ACTIONS, Command, Connection, FaultKnobs, Snapshot};
use super::mission_editor::{DraftField, Editor, EllipseEdit, MissionDraft, save_atomically};
use crate::control::Gains;
use crate::control::design::{self, DesignInputs};
use crate::link::flight::{Action, Phase};
use crate::link::udp::DroneAddress;
use crate::params::PhysicalParams;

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
    fn send(&self, c: Command) {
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
fn gated_button(ui: &mut egui::Ui, label: &str, can: Result<(), &str>) -> egui::Response {
    let r = ui.add_enabled(can.is_ok(), egui::Button::new(label));
    match can {
        Err(why) => r.on_disabled_hover_text(why),
        Ok(()) => r,
    }
}

fn level(v: f64, amber: f64, red: f64, higher_is_worse: bool) -> Color32 {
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

/// The link: which drone (the emulator or an address), connect and disconnect, its state and link health at
/// a glance, and the emulator's fault knobs.
#[derive(Debug, Clone)]
pub struct LinkPanel {
    /// Fly a drone over UDP (true) or the emulator in this process (false) at the next connect.
    pub use_udp: bool,
    /// The drone's IP address, as typed.
    pub address: String,
    /// The drone's AT port.
    pub at_port: u16,
    /// The drone's navdata port.
    pub navdata_port: u16,
    /// Ask for the full ~200 Hz navdata stream at the next connect (the demo stream is 15 Hz).
    pub full_navdata: bool,
    /// Fault knobs of the emulator.
    pub knobs: FaultKnobs,
    /// What is wrong with the address, if anything.
    pub address_error: Option<String>,
}

impl Default for LinkPanel {
    fn default() -> Self {
        Self {
            use_udp: false,
            address: "192.168.1.1".into(),
            at_port: 5556,
            navdata_port: 5554,
            full_navdata: false,
            knobs: FaultKnobs::default(),
            address_error: None,
        }
    }
}

impl LinkPanel {
    /// The connection the fields describe, or what is wrong with the address.
    pub fn connection(&self) -> Result<Connection, String> {
        if !self.use_udp {
            return Ok(Connection::Emulated);
        }
        let text = self.address.trim();
        let ip: std::net::IpAddr = text.parse().map_err(|_| {
            format!(
                "drone address: expected an IP address such as 192.168.1.1 (the AR.Drone's own), got {text:?}"
            )
        })?;
        if self.at_port == 0 || self.navdata_port == 0 {
            return Err(
                "drone ports: expected 1-65535 (the AR.Drone uses AT 5556, navdata 5554)".into(),
            );
        }
        Ok(Connection::Drone(DroneAddress {
            ip,
            at_port: self.at_port,
            navdata_port: self.navdata_port,
        }))
    }

    /// Draws the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        ui.heading("Link");
        let connection = sh.snap.and_then(|s| s.connection);
        match connection {
            Some(c) => ui.label(RichText::new(format!("Connected: {c}")).strong()),
            None if sh.snap.is_some() => ui.colored_label(AMBER, "Disconnected"),
            None => ui.colored_label(AMBER, "flight loop starting"),
        };
        ui.horizontal(|ui| {
            ui.radio_value(&mut self.use_udp, false, "Emulated AR.Drone");
            ui.radio_value(&mut self.use_udp, true, "AR.Drone over UDP");
        });
        if self.use_udp {
            ui.horizontal(|ui| {
                let l = ui.label("Drone address");
                ui.add(egui::TextEdit::singleline(&mut self.address).desired_width(120.0))
                    .labelled_by(l.id);
            });
            ui.horizontal(|ui| {
                let l = ui.label("AT port");
                ui.add(egui::DragValue::new(&mut self.at_port).range(1..=65535))
                    .labelled_by(l.id);
                let l = ui.label("Navdata port");
                ui.add(egui::DragValue::new(&mut self.navdata_port).range(1..=65535))
                    .labelled_by(l.id);
            });
        }
        ui.checkbox(&mut self.full_navdata, "Full navdata (200 Hz)")
            .on_hover_text("at the next connect; the demo stream is 15 Hz");
        ui.horizontal(|ui| {
            let can_connect = match (sh.snap, connection) {
                (None, _) => Err("waiting for the flight loop"),
                (Some(_), Some(_)) => Err("connected: disconnect first"),
                (Some(_), None) => Ok(()),
            };
            let r = gated_button(ui, "Connect", can_connect);
            if r.clicked() {
                match self.connection() {
                    Ok(c) => {
                        self.address_error = None;
                        sh.send(Command::Connect {
                            to: c,
                            full_navdata: self.full_navdata,
                        });
                    }
                    Err(e) => self.address_error = Some(e),
                }
            }
            let can_disconnect = sh
                .snap
                .map_or(Err("waiting for the flight loop"), |s| s.can_disconnect);
            let r = gated_button(ui, "Disconnect", can_disconnect);
            if r.clicked() {
                sh.send(Command::Disconnect);
            }
        });
        if let Some(e) = &self.address_error {
            ui.colored_label(RED, e);
        }
        if let Some(s) = sh.snap.filter(|s| s.connection.is_some()) {
            let state = s
                .control_state
                .map_or("unknown".to_owned(), |c| format!("{c:?}"));
            ui.label(format!("State: {state}   phase: {}", phase_name(s.phase)));
            let b = s.battery_percent.unwrap_or(f64::NAN);
            ui.colored_label(level(b, 30.0, 15.0, false), format!("Battery: {b:.0} %"));
            let h = s.health;
            ui.colored_label(
                level(h.rate_hz, 10.0, 5.0, false),
                format!("Navdata rate: {:.1} Hz", h.rate_hz),
            );
            ui.colored_label(
                level(h.loss * 100.0, 5.0, 20.0, true),
                format!("Loss: {:.1} %", h.loss * 100.0),
            );
            ui.colored_label(
                level(h.age_ms, 150.0, 300.0, true),
                format!("Last packet: {:.0} ms ago", h.age_ms),
            );
        }
        ui.separator();
        ui.label(RichText::new("Emulator faults").strong());
        if connection.is_some_and(|c| c != Connection::Emulated) {
            ui.label("(they apply to the emulated drone only)");
        }
        let k = &mut self.knobs;
        let mut changed = false;
        changed |= ui
            .add(egui::Slider::new(&mut k.loss, 0.0..=0.5).text("loss"))
            .changed();
        changed |= ui
            .add(egui::Slider::new(&mut k.latency_ms, 0.0..=300.0).text("latency (ms)"))
            .changed();
        changed |= ui
            .add(egui::Slider::new(&mut k.gust_mps2, 0.0..=2.0).text("wind gust (m/s²)"))
            .changed();
        changed |= ui
            .add(egui::Slider::new(&mut k.noise, 0.0..=10.0).text("sensor noise (x)"))
            .changed();
        if changed {
            sh.send(Command::Faults(*k));
        }
    }
}

/// Saving over files: the file a panel loaded or saved may be replaced at once, and a new name is written at
/// once; any other existing file, or the loaded one when the save would drop what the editor does not edit, only
/// after the operator says so.
#[derive(Debug, Clone, Default)]
pub struct SaveGuard {
    /// The file loaded or saved here last.
    pub own: Option<PathBuf>,
    /// The save waiting for an answer: the file and the question.
    pub asking: Option<(PathBuf, String)>,
}

impl SaveGuard {
    /// Whether `path` may be written now; if not, the question is put (see [`Self::ui`]). `losing` lists what
    /// replacing the loaded file would drop.
    pub fn may_save(&mut self, path: &std::path::Path, losing: &[String]) -> bool {
        self.asking = None;
        if !path.exists() {
            return true;
        }
        let own = self.own.as_deref() == Some(path);
        if own && losing.is_empty() {
            return true;
        }
        let question = if own {
            format!(
                "{} holds what the editor does not edit ({}): saving replaces it without them. Replace it?",
                path.display(),
                losing.join(", ")
            )
        } else {
            format!(
                "{} exists and was not loaded here. Replace it?",
                path.display()
            )
        };
        self.asking = Some((path.to_owned(), question));
        false
    }

    /// Draws the pending question; the file to write when the operator confirms.
    pub fn ui(&mut self, ui: &mut egui::Ui) -> Option<PathBuf> {
        let (path, question) = self.asking.clone()?;
        ui.colored_label(AMBER, question);
        let mut confirmed = None;
        ui.horizontal(|ui| {
            if ui.button("Replace it").clicked() {
                confirmed = Some(path.clone());
                self.asking = None;
            }
            if ui.button("Keep it").clicked() {
                self.asking = None;
            }
        });
        confirmed
    }
}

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

/// Name of a phase for the operator.
pub fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Connecting => "connecting",
        Phase::Idle => "landed",
        Phase::Holding => "hovering",
        Phase::Paused(..) => "mission paused",
        Phase::TakingOff(_) => "taking off",
        Phase::Mission(_) => "mission running",
        Phase::Landing(_) => "landing",
        Phase::Done => "done",
    }
}

/// The keyboard shortcuts (they work whatever has focus).
pub const SHORTCUTS: [(&str, Action); 4] = [
    ("Ctrl+E", Action::Emergency),
    ("Ctrl+T", Action::TakeOff),
    ("Ctrl+L", Action::Land),
    ("Ctrl+H", Action::Hover),
];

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

/// Live gain tuning: the twelve K gains, the section-3.4 conditions beside them, design, save and load.
#[derive(Debug, Clone)]
pub struct GainsPanel {
    /// The gains being edited (sent to the loop on every change).
    pub gains: Gains,
    /// The last saved or loaded set.
    pub saved: Gains,
    /// Inputs of the section-3.4 design.
    pub inputs: DesignInputs,
    /// Gains file path.
    pub path: String,
    /// The last message (saved, loaded, error).
    pub message: Option<(bool, String)>,
    /// Asks before replacing a file not loaded here.
    pub guard: SaveGuard,
}

impl GainsPanel {
    /// A panel for `gains`.
    pub fn new(gains: Gains) -> Self {
        Self {
            gains,
            saved: gains,
            inputs: DesignInputs::default(),
            path: "gains.toml".into(),
            message: None,
            guard: SaveGuard::default(),
        }
    }

    fn apply(&mut self, sh: &Shared<'_>, why: String) {
        sh.send(Command::SetGains(self.gains, why));
    }

    /// Draws the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        ui.heading("Gains");
        let conditions = design::check(&self.gains, &PhysicalParams::default(), &self.inputs);
        for (loop_name, short) in [("z", "z"), ("theta", "t"), ("x", "x")] {
            ui.label(RichText::new(format!("[{loop_name}]")).strong());
            for i in 1..=4 {
                ui.horizontal(|ui| {
                    let label = ui.label(format!("K{short}{i}"));
                    let Some(v) = self
                        .gains
                        .loop_gains_mut(loop_name)
                        .and_then(|g| g.get_mut(i))
                    else {
                        return;
                    };
                    let before = *v;
                    let r = ui
                        .add(
                            egui::DragValue::new(v)
                                .speed(before.abs() * 0.005 + 1e-3)
                                .range(1e-6..=1e6)
                                .max_decimals(6),
                        )
                        .labelled_by(label.id);
                    ui.add(
                        egui::Slider::new(v, (before * 0.5).max(1e-6)..=(before * 2.0).max(1e-3))
                            .show_value(false)
                            .logarithmic(true),
                    );
                    let after = *v;
                    if r.changed() || after != before {
                        self.apply(
                            sh,
                            format!("K{short}{i} {before:.6} -> {after:.6} (window)"),
                        );
                    }
                });
            }
            for c in conditions.iter().filter(|c| c.loop_name == loop_name) {
                let color = if c.holds() { GREEN } else { RED };
                ui.colored_label(color, format!("{}: {:.4} vs {:.4}", c.text, c.lhs, c.rhs))
                    .on_hover_text(c.meaning);
            }
        }
        ui.separator();
        ui.label(RichText::new("Design (section 3.4)").strong());
        let mut theta_deg = self.inputs.theta_max_rad.to_degrees();
        ui.add(egui::Slider::new(&mut self.inputs.a, 1.1..=4.0).text("a"));
        ui.add(egui::Slider::new(&mut theta_deg, 2.0..=45.0).text("theta_max (deg)"));
        self.inputs.theta_max_rad = theta_deg.to_radians();
        ui.add(egui::Slider::new(&mut self.inputs.kz2, 0.5..=50.0).text("Kz2"));
        ui.add(egui::Slider::new(&mut self.inputs.kt2, 0.5..=50.0).text("Kt2"));
        ui.add(egui::Slider::new(&mut self.inputs.kx2, 0.1..=10.0).text("Kx2"));
        ui.horizontal(|ui| {
            if ui.button("Design").clicked() {
                match design::design(&PhysicalParams::default(), &self.inputs) {
                    Ok(g) => {
                        self.gains = g;
                        self.apply(sh, "section-3.4 design (window)".into());
                        self.message = Some((true, "designed".into()));
                    }
                    Err(e) => self.message = Some((false, e)),
                }
            }
            if ui.button("Reset to last saved").clicked() {
                self.gains = self.saved;
                self.apply(sh, "reset to the last saved set (window)".into());
            }
        });
        ui.horizontal(|ui| {
            let l = ui.label("Gains file");
            ui.text_edit_singleline(&mut self.path).labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            if ui.button("Save gains").clicked() {
                let p = PathBuf::from(&self.path);
                if self.guard.may_save(&p, &[]) {
                    self.save(&p);
                }
            }
            if ui.button("Load gains").clicked() {
                match crate::mission::load_gains(&PathBuf::from(&self.path)) {
                    Ok(g) => {
                        self.gains = g;
                        self.saved = g;
                        self.guard.own = Some(PathBuf::from(&self.path));
                        self.apply(sh, format!("loaded {} (window)", self.path));
                        self.message = Some((true, format!("loaded {}", self.path)));
                    }
                    Err(e) => self.message = Some((false, e.to_string())),
                }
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
        self.message = Some(match save_atomically(p, &self.gains.to_toml()) {
            Ok(()) => {
                self.saved = self.gains;
                self.guard.own = Some(p.to_owned());
                (true, format!("saved {}", p.display()))
            }
            Err(e) => (
                false,
                format!(
                    "{}: cannot save: {e} (the file on disk is unchanged)",
                    p.display()
                ),
            ),
        });
    }
}

/// A bounded history of what the window plots (the viewer and the `.rrd` keep everything).
#[derive(Debug, Clone, Default)]
pub struct History {
    /// (time s, x, z, theta, x_d, z_d, theta_d).
    pub rows: VecDeque<[f64; 7]>,
}

impl History {
    /// Rows kept: 2 minutes at 50 Hz.
    pub const CAPACITY: usize = 6000;

    /// Adds a snapshot.
    pub fn push(&mut self, s: &Snapshot) {
        let (x, z, th) = (s.estimate[0], s.estimate[1], s.estimate[2]);
        let (xd, zd, thd) = match s.tick {
            Some(t) if matches!(s.phase, Phase::Mission(_)) => (
                t.record.reference.x,
                t.record.reference.z,
                t.record.control.theta_d,
            ),
            _ => (f64::NAN, f64::NAN, f64::NAN),
        };
        if self.rows.len() == Self::CAPACITY {
            self.rows.pop_front();
        }
        self.rows.push_back([s.time_s, x, z, th, xd, zd, thd]);
    }
}

/// Compact live plots of x, z and theta against their references.
#[derive(Debug, Clone, Default)]
pub struct PlotsPanel;

impl PlotsPanel {
    /// Draws the plots.
    pub fn ui(&mut self, ui: &mut egui::Ui, history: &History) {
        let h = ((ui.available_height() - 20.0) / 3.0).max(60.0);
        for (name, i, j) in [("x (m)", 1, 4), ("z (m)", 2, 5), ("theta (rad)", 3, 6)] {
            let actual: Vec<[f64; 2]> = history.rows.iter().map(|r| [r[0], r[i]]).collect();
            let reference: Vec<[f64; 2]> = history
                .rows
                .iter()
                .filter(|r| r[j].is_finite())
                .map(|r| [r[0], r[j]])
                .collect();
            egui_plot::Plot::new(name)
                .height(h)
                .legend(egui_plot::Legend::default())
                .show(ui, |p| {
                    p.line(egui_plot::Line::new(
                        name,
                        egui_plot::PlotPoints::from(actual),
                    ));
                    p.line(egui_plot::Line::new(
                        "reference",
                        egui_plot::PlotPoints::from(reference),
                    ));
                });
        }
    }
}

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
    /// Asks before replacing a file not loaded here, or the loaded one when saving would drop parts of it.
    pub guard: SaveGuard,
    /// The draft validated by the foundation's rules: the mission, or the field an error concerns and the
    /// error (refreshed by [`Self::validate`]).
    pub check: Result<crate::mission::Mission, (DraftField, String)>,
    /// The draft `check` was computed from.
    checked: Option<MissionDraft>,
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
                asking: None,
            },
            path,
            check: Err((DraftField::Mission, "not validated yet".into())),
            checked: None,
        }
    }

    fn save(&mut self, p: &std::path::Path) {
        match save_atomically(p, &self.editor.draft.to_toml()) {
            Ok(()) => {
                self.error = None;
                self.message = Some(format!("saved {}", p.display()));
                self.guard.own = Some(p.to_owned());
                // The file now holds exactly the draft.
                self.editor.draft.omitted.clear();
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
        self.checked = Some(self.editor.draft.clone());
    }

    /// The validation error about `field`, if any.
    fn field_error(&self, field: DraftField) -> Option<&str> {
        match &self.check {
            Err((f, e)) if *f == field => Some(e),
            _ => None,
        }
    }

    /// Draws the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        ui.heading("Mission");
        let running = sh
            .snap
            .is_some_and(|s| matches!(s.phase, Phase::Mission(_) | Phase::Paused(..)));
        ui.horizontal(|ui| {
            let l = ui.label("Mission file");
            ui.add(egui::TextEdit::singleline(&mut self.path).desired_width(f32::INFINITY))
                .labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            if ui.button("Load mission").clicked() {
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
            if ui.button("Save mission").clicked() {
                let p = PathBuf::from(&self.path);
                match self.editor.draft.compile(&p) {
                    Err(e) => self.error = Some(e.to_string()),
                    Ok(_) => {
                        if self.guard.may_save(&p, &self.editor.draft.omitted) {
                            self.save(&p);
                        }
                    }
                }
            }
        });
        if let Some(p) = self.guard.ui(ui) {
            self.save(&p);
        }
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
                    Err(e) => self.error = Some(e.to_string()),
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
        if let Some(e) = &self.error {
            ui.colored_label(RED, e);
        } else if let Some(m) = &self.message {
            ui.colored_label(GREEN, m);
        }
        if let Some(e) = self.field_error(DraftField::Mission) {
            ui.colored_label(RED, format!("mission: {e}"));
        }
        ui.label("Waypoints (click the canvas to add, drag to move):");
        let mut action: Option<(usize, &str)> = None;
        let n = self.editor.draft.waypoints.len();
        egui::ScrollArea::vertical()
            .max_height(180.0)
            .show(ui, |ui| {
                for i in 0..n {
                    ui.horizontal(|ui| {
                        let selected = self.editor.selected == Some(i);
                        if ui
                            .selectable_label(selected, format!("#{}", i + 1))
                            .clicked()
                        {
                            self.editor.selected = Some(i);
                        }
                        let before = self.editor.draft.clone();
                        let w = &mut self.editor.draft.waypoints[i];
                        let lx = ui.label("x");
                        let c1 = ui
                            .add(egui::DragValue::new(&mut w.x).speed(0.05))
                            .labelled_by(lx.id);
                        let lz = ui.label("z");
                        let c2 = ui
                            .add(
                                egui::DragValue::new(&mut w.z)
                                    .speed(0.05)
                                    .range(0.0..=100.0),
                            )
                            .labelled_by(lz.id);
                        let lh = ui.label("hold s");
                        let c3 = ui
                            .add(
                                egui::DragValue::new(&mut w.hold_s)
                                    .speed(0.5)
                                    .range(0.1..=3600.0),
                            )
                            .labelled_by(lh.id);
                        if c1.drag_started()
                            || c2.drag_started()
                            || c3.drag_started()
                            || ((c1.changed() || c2.changed() || c3.changed())
                                && !(c1.dragged() || c2.dragged() || c3.dragged()))
                        {
                            // One undo step per edit: record the draft as it was before it.
                            self.editor.push_undo(before);
                        }
                        if ui
                            .add_enabled(i > 0, egui::Button::new("up").small())
                            .clicked()
                        {
                            action = Some((i, "up"));
                        }
                        if ui
                            .add_enabled(i + 1 < n, egui::Button::new("down").small())
                            .clicked()
                        {
                            action = Some((i, "down"));
                        }
                        if ui.small_button("delete").clicked() {
                            action = Some((i, "delete"));
                        }
                    });
                    if let Some(e) = self.field_error(DraftField::Waypoint(i)) {
                        ui.colored_label(RED, format!("#{}: {e}", i + 1));
                    }
                }
            });
        if let Some(e) = self.field_error(DraftField::Waypoints) {
            ui.colored_label(RED, e);
        }
        match action {
            Some((i, "down")) => self.editor.move_down(i),
            Some((i, "up")) => self.editor.move_up(i),
            Some((i, _)) => self.editor.delete(i),
            None => {}
        }
        if let Some(i) = self.editor.selected
            && ui.button("Delete selected waypoint").clicked()
        {
            self.editor.delete(i);
        }
        ui.separator();
        let mut has = self.editor.draft.ellipse.is_some();
        if ui
            .checkbox(&mut has, "Ellipse after the waypoints")
            .changed()
        {
            self.editor.checkpoint();
            self.editor.draft.ellipse = has.then(EllipseEdit::default);
        }
        if self.editor.draft.ellipse.is_some() {
            let before = self.editor.draft.clone();
            let mut responses = Vec::new();
            if let Some(e) = &mut self.editor.draft.ellipse {
                let mut field = |ui: &mut egui::Ui,
                                 label: &str,
                                 v: &mut f64,
                                 speed: f64,
                                 range: Option<(f64, f64)>| {
                    let l = ui.label(label);
                    let mut d = egui::DragValue::new(v).speed(speed);
                    if let Some((lo, hi)) = range {
                        d = d.range(lo..=hi);
                    }
                    responses.push(ui.add(d).labelled_by(l.id));
                };
                ui.horizontal(|ui| {
                    field(ui, "centre x", &mut e.center.0, 0.05, None);
                    field(ui, "centre z", &mut e.center.1, 0.05, None);
                    field(
                        ui,
                        "semi-axis x",
                        &mut e.semi_axes.0,
                        0.05,
                        Some((0.01, 50.0)),
                    );
                    field(
                        ui,
                        "semi-axis z",
                        &mut e.semi_axes.1,
                        0.05,
                        Some((0.01, 50.0)),
                    );
                });
                ui.horizontal(|ui| {
                    field(ui, "period s", &mut e.period_s, 1.0, Some((1.0, 3600.0)));
                    field(ui, "phase deg", &mut e.phase_deg, 1.0, None);
                    field(ui, "laps", &mut e.laps, 0.1, Some((0.1, 100.0)));
                });
            }
            // One undo step per edit, as for the waypoints.
            if responses
                .iter()
                .any(|r| r.drag_started() || (r.changed() && !r.dragged()))
            {
                self.editor.push_undo(before);
            }
            if let Err((DraftField::Ellipse, e)) = &self.check {
                ui.colored_label(RED, format!("ellipse: {e}"));
            }
        }
    }
}

impl Editor {
    /// Records `before` as the state to undo to (for edits made in place by widgets).
    pub fn push_undo(&mut self, before: MissionDraft) {
        let current = std::mem::replace(&mut self.draft, before);
        self.checkpoint();
        self.draft = current;
    }
}
