//! The operator's window (eframe): link, flight controls, mission editor, live gain tuning, the XZ canvas
//! and compact plots. It holds no flight logic: the flight runs in [`flight_loop`], reached through a
//! command channel, and reports through snapshots; the loop never waits for the window.

pub mod camera_feed;
pub mod canvas;
pub mod fault_knobs;
pub mod flight_loop;
pub mod gamepad;
pub mod mission_editor;
pub mod panels;
mod png_image;
pub mod top_view;
pub mod viewer;
mod window;

pub use window::{Window, WindowError, WindowOptions, land_on_process_exit, run_window};

use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::Instant;

use egui::{Key, Modifiers, RichText};

use self::canvas::XzCanvas;
use self::flight_loop::{Command, FlightHandle, LoopConfig, Snapshot};
use self::mission_editor::MissionDraft;
use self::panels::{
    CameraPanel, ControlsPanel, GainsPanel, GamepadPanel, History, InstrumentsPanel, LinkPanel,
    LogPanel, MissionPanel, PlotsPanel, RecordingPanel, SHORTCUTS, Shared,
};
use crate::control::Gains;
use crate::link::flight::Action;
use crate::mission::Mission;

/// Frame-time statistics of our panels (the time spent in [`App::show`]).
#[derive(Debug, Clone, Default)]
pub struct FrameStats {
    /// Frames measured.
    pub frames: u64,
    /// Longest, ms.
    pub max_ms: f64,
    /// Sum, ms.
    pub total_ms: f64,
    /// The last 600 frame times, ms.
    pub recent: VecDeque<f64>,
}

impl FrameStats {
    fn add(&mut self, ms: f64) {
        self.frames += 1;
        self.max_ms = self.max_ms.max(ms);
        self.total_ms += ms;
        if self.recent.len() == 600 {
            self.recent.pop_front();
        }
        self.recent.push_back(ms);
    }

    /// One line: frames, average, p99 of the recent ones and the longest, ms.
    pub fn report(&self) -> String {
        format!(
            "{} frames, panels took {:.2} ms on average, p99 {:.2} ms, max {:.2} ms",
            self.frames,
            self.total_ms / self.frames.max(1) as f64,
            self.p99_ms(),
            self.max_ms
        )
    }

    /// The 99th percentile of the recent frames, ms.
    pub fn p99_ms(&self) -> f64 {
        let mut v: Vec<f64> = self.recent.iter().copied().collect();
        v.sort_by(f64::total_cmp);
        v.get(((v.len() as f64 - 1.0) * 0.99).round().max(0.0) as usize)
            .copied()
            .unwrap_or(0.0)
    }
}

/// Closing the window while the drone is in the air.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Closing {
    /// Not closing.
    #[default]
    No,
    /// The operator asked to close with the drone airborne: the window asks what to do.
    Asking,
    /// Landing, then closing.
    WhenLanded,
    /// Closing now.
    Now,
}

/// The application state.
pub struct App {
    /// The flight loop.
    pub flight: FlightHandle,
    /// The latest snapshot.
    pub snapshot: Option<Snapshot>,
    /// Bounded plot history.
    pub history: History,
    /// The event log.
    pub log: LogPanel,
    /// Link panel.
    pub link: LinkPanel,
    /// Flight controls.
    pub controls: ControlsPanel,
    /// Gains panel.
    pub gains: GainsPanel,
    /// The instruments (numbers, attitude, heading).
    pub instruments: InstrumentsPanel,
    /// Mission editor.
    pub mission: MissionPanel,
    /// The XZ canvas.
    pub canvas: XzCanvas,
    /// The top view of a 3-D mission.
    pub top_view: top_view::TopView,
    /// Plots.
    pub plots: PlotsPanel,
    /// Recording to an `.rrd`.
    pub recording: RecordingPanel,
    /// Frame times.
    pub frames: FrameStats,
    /// Where telemetry streams live, for display.
    pub viewer: String,
    /// The web viewer's address.
    pub web_url: Option<String>,
    /// Closing with the drone in the air.
    pub closing: Closing,
    /// Set when the process is interrupted (Ctrl-C): land if airborne, then close.
    pub interrupted: std::sync::Arc<std::sync::atomic::AtomicBool>,
    /// The manual command last sent (None: no key held, no stick out of its dead zone).
    pub manual_sent: Option<crate::link::flight::ManualInput>,
    /// The gamepad and its mapping.
    pub gamepad: GamepadPanel,
    /// The drone's camera.
    pub camera: CameraPanel,
    /// The control law chooser.
    pub law: panels::LawPanel,
}

/// How the window starts.
#[derive(Debug, Clone)]
pub struct AppConfig {
    /// The mission file loaded at start.
    pub mission_path: PathBuf,
    /// The gains at start.
    pub gains: Gains,
    /// The file they were loaded from (None: the built-in defaults).
    pub gains_path: Option<PathBuf>,
    /// The drone's configuration to set instead of the mission's `[drone]` (a drone profile).
    pub drone: Option<crate::params::DroneConfig>,
    /// Where telemetry streams live (see [`viewer::start`]).
    pub live: Option<rerun::RecordingStream>,
    /// What the viewer line says.
    pub viewer: String,
    /// The web viewer's address, for the "open in browser" button.
    pub web_url: Option<String>,
    /// Simulated seconds per wall second.
    pub speed: f64,
    /// The drone the window connects to at start.
    pub connect: flight_loop::Connection,
    /// The emulated drone (its defaults: [`crate::sim::ardrone::EmulatorConfig::default`]).
    pub emulator: crate::sim::ardrone::EmulatorConfig,
    /// The gamepad's mapping file: read if it exists (the defaults otherwise), and where "Save mapping"
    /// writes.
    pub gamepad_path: PathBuf,
    /// The camera: a drone's video port (TCP 5555 on an AR.Drone; the in-process emulator serves its own),
    /// or None for no video.
    pub video_port: Option<u16>,
    /// The in-process emulator's camera, frames per second.
    pub emulator_fps: f32,
    /// Where camera snapshots are saved (each under a new name).
    pub snapshot_dir: PathBuf,
}

impl App {
    /// Loads the mission and starts the flight loop.
    pub fn new(cfg: AppConfig) -> Result<Self, crate::files::FileError> {
        let mission = Mission::load(&cfg.mission_path)?;
        let draft = MissionDraft::load(&cfg.mission_path)?;
        let loaded = cfg.gamepad_path.exists();
        let mapping = if loaded {
            gamepad::GamepadMapping::load(&cfg.gamepad_path)?
        } else {
            gamepad::GamepadMapping::default()
        };
        let slot = camera_feed::CameraSlot::default();
        let flight = flight_loop::spawn(LoopConfig {
            mission,
            gains: cfg.gains,
            live: cfg.live.clone(),
            speed: cfg.speed,
            connect: cfg.connect,
            emulator: cfg.emulator,
            drone: cfg.drone,
            camera: cfg.video_port.map(|video_port| flight_loop::CameraOptions {
                slot: slot.clone(),
                video_port,
                emulator_fps: cfg.emulator_fps,
            }),
        });
        let mut link = LinkPanel::default();
        if let flight_loop::Connection::Drone(d) = cfg.connect {
            link.use_udp = true;
            link.address = d.ip.to_string();
            link.at_port = d.at_port;
            link.navdata_port = d.navdata_port;
            link.config_port = d.config_port;
        }
        Ok(Self {
            flight,
            snapshot: None,
            history: History::default(),
            log: LogPanel::default(),
            link,
            controls: ControlsPanel::default(),
            gains: GainsPanel::new(cfg.gains, cfg.gains_path.as_deref()),
            instruments: InstrumentsPanel::default(),
            mission: MissionPanel::new(draft, cfg.mission_path.display().to_string()),
            canvas: XzCanvas::default(),
            top_view: top_view::TopView::default(),
            plots: PlotsPanel,
            recording: RecordingPanel::default(),
            frames: FrameStats::default(),
            viewer: cfg.viewer,
            web_url: cfg.web_url,
            closing: Closing::No,
            interrupted: Default::default(),
            manual_sent: None,
            gamepad: GamepadPanel::new(mapping, cfg.gamepad_path, loaded),
            camera: CameraPanel::new(cfg.video_port.map(|_| slot), cfg.snapshot_dir),
            law: panels::LawPanel,
        })
    }

    /// Takes every snapshot the loop has sent.
    pub fn poll(&mut self) {
        while let Ok(s) = self.flight.snapshots.try_recv() {
            if s.connection.is_some() {
                self.history.push(&s);
            }
            for (t, level, e) in &s.events {
                self.log.push(*t, *level, e.as_str());
            }
            if let Some(e) = &s.error {
                self.log.push(
                    s.session_s,
                    crate::record::Level::Warn,
                    format!("refused: {e}"),
                );
            }
            self.snapshot = Some(s);
        }
    }

    /// The gamepad's news: its buttons act, the log says what a pad did (see [`GamepadPanel::follow`]).
    fn gamepad_events(&mut self) {
        let t = self.snapshot.as_ref().map_or(0.0, |s| s.session_s);
        let commanding = self.manual_sent.is_some();
        self.gamepad
            .follow(&self.flight.commands, &mut self.log, t, commanding);
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        let keys = [
            (Key::E, Action::Emergency),
            (Key::T, Action::TakeOff),
            (Key::L, Action::Land),
            (Key::H, Action::Hover),
        ];
        for (k, a) in keys {
            // Consumed before any widget sees it, so it works whatever has focus, text fields included.
            if ctx.input_mut(|i| i.consume_key(Modifiers::CTRL, k)) {
                self.flight.send(Command::Act(a));
            }
        }
    }

    /// The manual keys (held to act, released to stop: see [`panels::MANUAL_KEYS`]), read when no text field
    /// has the keyboard and Ctrl is not held (Ctrl+key are the shortcuts), and the gamepad's sticks, only with
    /// the drone in the air. A change of the command sends it; every key released and every stick in its dead
    /// zone (or its pad unplugged) sends hover.
    fn manual_keys(&mut self, ctx: &egui::Context) {
        let airborne = self
            .snapshot
            .as_ref()
            .is_some_and(|s| s.connection.is_some() && s.can_disconnect.is_err());
        let typing = ctx.egui_wants_keyboard_input() || ctx.input(|i| i.modifiers.command);
        let held = |k: Key| !typing && ctx.input(|i| i.key_down(k));
        let f = self.controls.manual_fraction.clamp(0.0, 1.0);
        let axis = |pos: Key, neg: Key| {
            (f64::from(u8::from(held(pos))) - f64::from(u8::from(held(neg)))) * f
        };
        // The keys and the gamepad's sticks add (each command within [-1, 1]).
        let pad = self.gamepad.command(f);
        let sum = |key: f64, stick: f64| (key + stick).clamp(-1.0, 1.0);
        let input = crate::link::flight::ManualInput {
            // The drone's convention: pitch - flies forward.
            pitch: sum(axis(Key::S, Key::W), pad.pitch),
            roll: sum(axis(Key::D, Key::A), pad.roll),
            gaz: sum(axis(Key::ArrowUp, Key::ArrowDown), pad.gaz),
            yaw: sum(axis(Key::ArrowRight, Key::ArrowLeft), pad.yaw),
        };
        let any = input != crate::link::flight::ManualInput::default();
        match self.manual_sent {
            Some(_) if !any => {
                self.manual_sent = None;
                self.flight.send(Command::Manual(None));
            }
            last if any && airborne && last != Some(input) => {
                self.manual_sent = Some(input);
                self.flight.send(Command::Manual(Some(input)));
            }
            _ => {}
        }
    }

    /// A close request with the drone in the air is held back: the window asks whether to land first (the
    /// drone would otherwise be left flying without a ground station).
    fn closing(&mut self, ctx: &egui::Context) {
        let airborne = self
            .snapshot
            .as_ref()
            .is_some_and(|s| s.connection.is_some() && s.can_disconnect.is_err());
        if self
            .interrupted
            .swap(false, std::sync::atomic::Ordering::SeqCst)
        {
            if airborne {
                self.flight.send(Command::Act(Action::Land));
                self.closing = Closing::WhenLanded;
            } else {
                self.closing = Closing::Now;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
        }
        if ctx.input(|i| i.viewport().close_requested()) && self.closing != Closing::Now {
            if airborne {
                ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
                if self.closing == Closing::No {
                    self.closing = Closing::Asking;
                }
            } else {
                self.closing = Closing::Now;
            }
        }
        match self.closing {
            Closing::Asking if airborne => {
                close_dialog(ctx, |ui| {
                    ui.heading("The drone is in the air");
                    ui.label("Closing now would leave it without a ground station.");
                    ui.horizontal(|ui| {
                        if ui.button("Land, then close").clicked() {
                            self.flight.send(Command::Act(Action::Land));
                            self.closing = Closing::WhenLanded;
                        }
                        if ui.button("Keep flying").clicked() {
                            self.closing = Closing::No;
                        }
                    });
                });
            }
            Closing::Asking => {
                // The drone came down while the question was open (an emergency, a failsafe landing).
                close_dialog(ctx, |ui| {
                    ui.heading("The drone is on the ground now");
                    ui.label("It landed (or stopped) while this question was open.");
                    ui.horizontal(|ui| {
                        if ui.button("Close the window").clicked() {
                            self.closing = Closing::Now;
                            ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                        }
                        if ui.button("Keep the window open").clicked() {
                            self.closing = Closing::No;
                        }
                    });
                });
            }
            Closing::WhenLanded if !airborne => {
                self.closing = Closing::Now;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            _ => {}
        }
    }

    /// The top bar: the program, the viewer, the frame time and the shortcuts (and, while the window waits to
    /// close, why).
    fn status_bar(&self, ui: &mut egui::Ui) {
        egui::Panel::top("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.label(RichText::new("pvtol-station").strong());
                ui.separator();
                if self.closing == Closing::WhenLanded {
                    ui.colored_label(
                        panels::AMBER,
                        "landing: the window closes once the drone is down",
                    );
                    ui.separator();
                }
                ui.label(format!("viewer: {}", self.viewer));
                if let Some(url) = &self.web_url
                    && ui.button("Open the viewer in the browser").clicked()
                {
                    ui.ctx().open_url(egui::OpenUrl::new_tab(url));
                }
                ui.separator();
                ui.label(format!(
                    "frame {:.1} ms (max {:.1})",
                    self.frames.recent.back().copied().unwrap_or(0.0),
                    self.frames.max_ms
                ));
                ui.separator();
                ui.label(format!(
                    "shortcuts: {}",
                    SHORTCUTS
                        .iter()
                        .map(|(k, a)| format!("{k} {a}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            });
        });
    }

    /// The whole window's contents.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let started = Instant::now();
        solid_scroll_bars(ui);
        self.shortcuts(ui.ctx());
        self.gamepad_events();
        self.manual_keys(ui.ctx());
        self.poll();
        self.closing(ui.ctx());
        let snap = self.snapshot.as_ref();
        let sh = Shared {
            snap,
            tx: &self.flight.commands,
        };
        self.status_bar(ui);
        egui::Panel::left("left")
            .default_size(300.0)
            .show(ui, |ui| {
                // The scroll bar always shown: its width is kept, so nothing moves when the panel overflows.
                egui::ScrollArea::vertical()
                    .scroll_bar_visibility(egui::scroll_area::ScrollBarVisibility::AlwaysVisible)
                    .show(ui, |ui| {
                        // The flight controls first: the EMERGENCY button stays in view at any height. The link
                        // panel last: it is the one that grows and shrinks (connected or not), and nothing below it
                        // moves when it does.
                        self.controls.ui(ui, &sh);
                        // The gamepad beside the manual keys it adds to (closed, one line and a header).
                        self.gamepad.ui(ui, self.controls.manual_fraction);
                        ui.separator();
                        self.recording.ui(ui, &sh);
                        ui.separator();
                        self.link.ui(ui, &sh);
                    });
            });
        egui::Panel::right("right")
            .default_size(330.0)
            .show(ui, |ui| {
                // The instruments above the scroll: always in view, at a fixed height.
                self.instruments.ui(ui, &sh);
                ui.separator();
                egui::ScrollArea::vertical()
                    .scroll_bar_visibility(egui::scroll_area::ScrollBarVisibility::AlwaysVisible)
                    .show(ui, |ui| {
                        self.law.ui(ui, &sh);
                        self.gains.ui(ui, &sh);
                    });
            });
        egui::Panel::bottom("events")
            .resizable(true)
            // Eight lines at the start (the operator resizes it by its top edge).
            .default_size(170.0)
            .min_size(70.0)
            .show(ui, |ui| self.log.ui(ui));
        egui::CentralPanel::default().show(ui, |ui| {
            self.mission.validate();
            self.canvas.can_go_here = snap.is_some_and(can_go_here);
            let drone = snap
                .filter(|s| s.connection.is_some())
                .map(|s| canvas::Drawn {
                    x: s.estimate[0],
                    y: s.lateral[crate::model::Y],
                    z: s.estimate[1],
                    theta: s.estimate[2],
                });
            // While the draft has an error, the last valid draft's path stays on the canvas, marked stale.
            let (preview, stale) = match self.mission.check.as_ref() {
                Ok(m) => (Some(m), false),
                Err(_) => (self.mission.last_valid.as_ref(), true),
            };
            let drone_top = snap.filter(|s| s.connection.is_some()).map(|s| {
                (
                    s.estimate[0],
                    s.lateral[crate::model::Y],
                    s.lateral[crate::model::PSI],
                )
            });
            self.camera.controls(ui, &sh);
            let readout = panels::Readout::of(&sh);
            if self.camera.enabled() && self.camera.swapped {
                // The camera large where the XZ view was, the XZ view in its corner.
                let w = ui.available_width();
                let size = egui::vec2(w, (w * 0.5).min(ui.available_height() - 200.0).max(160.0));
                let (rect, _) = ui.allocate_exact_size(size, egui::Sense::hover());
                self.camera.picture(ui, rect, readout, false);
                let inset = CameraPanel::inset(rect);
                // A child that does not move the layout's cursor: the mission editor follows the picture.
                let mut small = ui.new_child(egui::UiBuilder::new().max_rect(inset));
                self.canvas.ui(
                    &mut small,
                    &mut self.mission.editor,
                    preview,
                    stale,
                    &self.history,
                    drone,
                );
                let button = egui::Rect::from_min_size(
                    inset.left_top() + egui::vec2(4.0, 4.0),
                    egui::vec2(48.0, 20.0),
                );
                if small
                    .put(button, egui::Button::new("Swap").small())
                    .on_hover_text("Show the XZ view large")
                    .clicked()
                {
                    self.camera.swapped = false;
                }
            } else {
                if preview.is_some_and(|m| m.switching.is_some()) {
                    // A 3-D mission: the side view (the plane of the leg being edited) and the top view (XY)
                    // side by side.
                    ui.columns(2, |cols| {
                        self.canvas.ui(
                            &mut cols[0],
                            &mut self.mission.editor,
                            preview,
                            stale,
                            &self.history,
                            drone,
                        );
                        let h = self.canvas.rect.map_or(200.0, |r| r.height());
                        self.top_view.ui(
                            &mut cols[1],
                            &mut self.mission.editor,
                            preview,
                            &self.history,
                            drone_top,
                            h,
                        );
                    });
                } else {
                    self.canvas.ui(
                        ui,
                        &mut self.mission.editor,
                        preview,
                        stale,
                        &self.history,
                        drone,
                    );
                }
                if self.camera.enabled()
                    && let Some(big) = self.canvas.rect
                {
                    let inset = CameraPanel::inset(big);
                    if self.camera.picture(ui, inset, readout, true).clicked() {
                        self.camera.swapped = true;
                    }
                }
            }
            ui.columns(2, |cols| {
                // Both ways: a row wider than its column (a 3-D waypoint's x, y, z, hold and buttons at
                // 1280 px) scrolls inside it instead of drawing over the plots beside it.
                egui::ScrollArea::both()
                    .id_salt("mission")
                    .show(&mut cols[0], |ui| self.mission.ui(ui, &sh));
                self.plots.ui(&mut cols[1], &self.history);
            });
        });
        if let Some((x, y, z)) = self.canvas.go_here.take() {
            sh.send(Command::GoHere { x, y, z });
        }
        self.frames.add(started.elapsed().as_secs_f64() * 1e3);
        ui.ctx()
            .request_repaint_after(std::time::Duration::from_millis(20));
    }
}

/// Solid scroll bars, drawn whenever a panel overflows (the side panels' always, their width kept): the
/// operator sees there is more below, not only under the pointer.
fn solid_scroll_bars(ui: &egui::Ui) {
    if ui.style().spacing.scroll.floating {
        ui.ctx()
            .all_styles_mut(|s| s.spacing.scroll = egui::style::ScrollStyle::solid());
    }
}

/// Whether the canvas offers "go here": a drone in the air under the station (the flight refuses anything else
/// too).
fn can_go_here(s: &Snapshot) -> bool {
    use crate::link::flight::Phase;
    s.connection.is_some()
        && !s.manual
        && !s.drone_emergency
        && matches!(
            s.phase,
            Phase::Holding | Phase::Mission(_) | Phase::Paused(..)
        )
}

/// The question asked when the window is closed with the drone in the air: a window in the middle of the
/// screen, not modal, so that EMERGENCY, Land and Hover stay within reach while it is open.
fn close_dialog(ctx: &egui::Context, add: impl FnOnce(&mut egui::Ui)) {
    egui::Window::new("Close the ground station?")
        .id(egui::Id::new("close-while-flying"))
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
        .show(ctx, add);
}
