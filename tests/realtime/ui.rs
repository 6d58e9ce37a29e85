//! The operator's window under egui_kittest: building it, stepping it until the flight behind it gets somewhere.

use std::path::Path;
use std::time::{Duration, Instant};

use egui_kittest::Harness;
use pvtol_station::app::flight_loop::Connection;
use pvtol_station::app::{App, AppConfig};
use pvtol_station::control::default_gains;
use pvtol_station::link::flight::Phase;
use pvtol_station::sim::ardrone::EmulatorConfig;

/// The window on `missions/NAME`, the emulator running `speed` times faster than the wall clock.
pub fn app_with(name: &str, speed: f64) -> App {
    app_at(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("missions")
            .join(name),
        speed,
    )
}

/// The window on the mission file at `path`.
pub fn app_at(path: &Path, speed: f64) -> App {
    app_on(path, speed, EmulatorConfig::default())
}

/// The window on the mission file at `path`, with this emulated drone.
pub fn app_on(path: &Path, speed: f64, emulator: EmulatorConfig) -> App {
    App::new(config(path, speed, emulator)).unwrap()
}

/// The window on the built-in mission `name` with the emulator's camera at `fps`, snapshots to `snapshots`.
pub fn app_with_camera(name: &str, snapshots: &Path, fps: f32) -> App {
    let mut c = config(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("missions")
            .join(name),
        1.0,
        EmulatorConfig::default(),
    );
    c.video_port = Some(5555);
    c.emulator_fps = fps;
    c.snapshot_dir = snapshots.to_owned();
    App::new(c).unwrap()
}

/// The window's configuration on the mission file at `path`: no viewer, no camera.
pub fn config(path: &Path, speed: f64, emulator: EmulatorConfig) -> AppConfig {
    AppConfig {
        mission_path: path.to_owned(),
        gains: default_gains(),
        gains_path: None,
        drone: None,
        live: None,
        viewer: "none".into(),
        web_url: None,
        speed,
        connect: Connection::Emulated,
        emulator,
        gamepad_path: std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-gamepad.toml"),
        video_port: None,
        emulator_fps: 15.0,
        snapshot_dir: std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("snapshots"),
    }
}

/// Shared by every window under test, taken alone by the stock viewer's test (`viewer.rs`), whose screenshot
/// must not race a window drawing on the other core.
pub static MACHINE: std::sync::RwLock<()> = std::sync::RwLock::new(());

/// A window under test: the harness, and its share of [`MACHINE`] for as long as it lives.
pub struct Ui {
    h: Harness<'static, App>,
    _shared: std::sync::RwLockReadGuard<'static, ()>,
}

impl std::ops::Deref for Ui {
    type Target = Harness<'static, App>;
    fn deref(&self) -> &Self::Target {
        &self.h
    }
}

impl std::ops::DerefMut for Ui {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.h
    }
}

pub fn harness(app: App) -> Ui {
    harness_sized(app, egui::Vec2::new(1600.0, 1000.0))
}

/// [`harness`] in a window of `size` points.
pub fn harness_sized(app: App, size: egui::Vec2) -> Ui {
    let shared = MACHINE
        .read()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    Ui {
        h: Harness::builder()
            .with_size(size)
            .build_ui_state(|ui, app: &mut App| app.show(ui), app),
        _shared: shared,
    }
}

/// Scrolls the widget labelled `label` into view and clicks it (a widget scrolled out of a panel takes no
/// click).
pub fn click_in_view(h: &mut Harness<'_, App>, label: &str) {
    use egui_kittest::kittest::Queryable;
    h.get_by_label(label).scroll_to_me();
    settle(h);
    h.get_by_label(label).click();
    h.step();
    h.step();
}

/// Steps the window through half a second of frames: a scroll egui animates has ended.
pub fn settle(h: &mut Harness<'_, App>) {
    for _ in 0..30 {
        h.step();
    }
}

/// Types `text` into the field labelled `label` and presses Enter.
pub fn type_into(h: &mut Harness<'_, App>, label: &str, text: &str) {
    use egui_kittest::kittest::Queryable;
    h.get_by_label(label).click();
    h.step();
    h.get_by_label(label).type_text(text);
    h.step();
    h.key_press(egui::Key::Enter);
    h.step();
    h.step();
}

/// Drags the pointer from `from` to `to` in ten steps, a frame each, and drops it there.
pub fn drag(h: &mut Harness<'_, App>, from: egui::Pos2, to: egui::Pos2) {
    h.hover_at(from);
    h.drag_at(from);
    h.step();
    for k in 1..=10 {
        h.hover_at(from + (to - from) * (k as f32 / 10.0));
        h.step();
    }
    h.drop_at(to);
    h.step();
}

/// Steps the window until `done` holds of the app (the flight runs in real time behind it).
pub fn wait_for(
    h: &mut Harness<'_, App>,
    what: &str,
    timeout: Duration,
    done: impl Fn(&App) -> bool,
) {
    let start = Instant::now();
    while !done(h.state()) {
        assert!(
            start.elapsed() < timeout,
            "timed out waiting for {what}; last snapshot: {:?}",
            h.state()
                .snapshot
                .as_ref()
                .map(|s| (s.phase, s.control_state))
        );
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
}

pub fn phase(a: &App) -> Option<Phase> {
    a.snapshot.as_ref().map(|s| s.phase)
}

/// Waits for a connection on the ground, clicks "Take off" and waits until the drone hovers.
pub fn take_off(h: &mut Harness<'_, App>) {
    use egui_kittest::kittest::Queryable;
    wait_for(h, "the link", Duration::from_secs(10), |a| {
        a.snapshot
            .as_ref()
            .is_some_and(|s| s.connection.is_some() && s.phase == Phase::Idle)
    });
    h.get_by_label("Take off").click();
    h.step();
    wait_for(h, "hovering", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Holding)
    });
}

/// [`take_off`], then "Start mission", until the mission runs.
pub fn take_off_and_start(h: &mut Harness<'_, App>) {
    use egui_kittest::kittest::Queryable;
    take_off(h);
    h.get_by_label("Start mission").click();
    h.step();
    wait_for(h, "the mission", Duration::from_secs(5), |a| {
        matches!(phase(a), Some(Phase::Mission(_)))
    });
}
