//! The eframe window around the [`App`]: its timed screenshot (`--screenshot-to`), Ctrl-C, a display that goes
//! away, and landing a drone in the air when the process ends.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::flight_loop::{self, Command};
use super::{App, AppConfig, Closing, png_image};
use crate::link::flight::Action;

/// The window for eframe, with an optional timed screenshot.
pub struct Window {
    /// The app.
    pub app: App,
    /// Save a screenshot here after `screenshot_after_s`, then close.
    pub screenshot: Option<PathBuf>,
    /// Seconds before the screenshot.
    pub screenshot_after_s: f64,
    opened: Instant,
    requested: bool,
    took_off: bool,
    started: bool,
    /// Result of the screenshot.
    pub screenshot_result: std::sync::Arc<std::sync::Mutex<Option<Result<(), String>>>>,
}

impl eframe::App for Window {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.app.show(ui);
        if let Some(path) = self.screenshot.clone() {
            // Fly for the screenshot: take off as soon as the link is up, start the mission once airborne.
            match self.app.snapshot.as_ref().map(|s| s.phase) {
                Some(crate::link::flight::Phase::Idle) if !self.took_off => {
                    self.took_off = true;
                    self.app.flight.send(Command::Act(Action::TakeOff));
                }
                Some(crate::link::flight::Phase::Holding) if !self.started => {
                    self.started = true;
                    self.app.flight.send(Command::Act(Action::Start));
                }
                _ => {}
            }
            if !self.requested && self.opened.elapsed().as_secs_f64() >= self.screenshot_after_s {
                self.requested = true;
                ui.ctx()
                    .send_viewport_cmd(egui::ViewportCommand::Screenshot(Default::default()));
            }
            let shot = ui.input(|i| {
                i.raw.events.iter().find_map(|e| match e {
                    egui::Event::Screenshot { image, .. } => Some(image.clone()),
                    _ => None,
                })
            });
            if let Some(image) = shot {
                let r = save_png(&path, &image);
                *self
                    .screenshot_result
                    .lock()
                    .unwrap_or_else(|p| p.into_inner()) = Some(r);
                // The screenshot flies the in-process emulator: it may end in the air.
                self.app.closing = Closing::Now;
                ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            }
        }
    }
}

impl Drop for Window {
    fn drop(&mut self) {
        if self.app.frames.frames > 0 {
            crate::errln!("window: {}", self.app.frames.report());
        }
    }
}

/// Writes the screenshot as a new file: never over an existing one, and never a partial file (a full disk
/// leaves nothing behind).
fn save_png(path: &Path, image: &egui::ColorImage) -> Result<(), String> {
    let png_bytes = png_image::encode(image)?;
    crate::files::write_new_bytes(path, &png_bytes).map_err(|e| match e.kind() {
        std::io::ErrorKind::AlreadyExists => {
            format!("{}: already exists; not overwritten", path.display())
        }
        _ => format!("{}: cannot write the screenshot: {e}", path.display()),
    })
}

/// Ctrl-C in the terminal: the first asks the window to land (if airborne) and close, as "Land, then close"
/// does; a second one ends the process at once.
fn watch_interrupts(flag: std::sync::Arc<std::sync::atomic::AtomicBool>, ctx: egui::Context) {
    let spawned = crate::runner::on_ctrl_c(move || {
        flag.store(true, std::sync::atomic::Ordering::SeqCst);
        crate::errln!("interrupted: landing if airborne, then closing (Ctrl-C again to exit now)");
        ctx.request_repaint();
    });
    if let Err(e) = spawned {
        crate::errln!("Ctrl-C will end the window at once: {e}");
    }
}

/// Whether a panic message is winit's on an X11 window that no longer exists (destroyed by the window manager
/// or `xdotool windowclose`: X11 BadDrawable or BadWindow).
fn is_destroyed_window(msg: &str) -> bool {
    msg.contains("X11Error") && (msg.contains("Drawable") || msg.contains("Window"))
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_owned()))
        .unwrap_or_default()
}

/// Runs the event loop; a window destroyed under it (winit 0.30 unwraps the X11 error of the next geometry
/// request and panics) ends it as a close does: the app is dropped on the way out, so the flight loop lands a
/// drone over UDP first and finishes its recordings. Any other panic goes on as before.
fn survive_destroyed_window<T>(run: impl FnOnce() -> T) -> Result<T, WindowError> {
    let previous: std::sync::Arc<dyn Fn(&std::panic::PanicHookInfo<'_>) + Send + Sync> =
        std::sync::Arc::from(std::panic::take_hook());
    let chained = previous.clone();
    std::panic::set_hook(Box::new(move |info| {
        let text = panic_text(info.payload());
        if is_destroyed_window(&text) {
            crate::errln!("window: destroyed by the display server ({text}); closing as if closed");
        } else {
            chained(info);
        }
    }));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(run));
    let _ = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| previous(info)));
    match result {
        Ok(v) => Ok(v),
        Err(payload) if is_destroyed_window(&panic_text(payload.as_ref())) => {
            Err(WindowError::Destroyed)
        }
        Err(payload) => std::panic::resume_unwind(payload),
    }
}

/// Options of the window.
#[derive(Debug, Clone)]
pub struct WindowOptions {
    /// App configuration.
    pub app: AppConfig,
    /// Screenshot file, if any.
    pub screenshot: Option<PathBuf>,
    /// Seconds of flight before the screenshot.
    pub screenshot_after_s: f64,
    /// Window size.
    pub size: (f32, f32),
}

/// Why the window did not run to its end.
#[derive(Debug, thiserror::Error)]
pub enum WindowError {
    /// The mission (or its gains) could not be loaded.
    #[error(transparent)]
    Mission(#[from] crate::files::FileError),
    /// No window could be opened: no display, or no OpenGL.
    #[error("cannot open the window: {0}")]
    NoDisplay(String),
    /// The window closed before the screenshot it was opened for.
    #[error("{}: the window closed before the screenshot was taken", .0.display())]
    NoScreenshot(PathBuf),
    /// The screenshot could not be saved.
    #[error("{0}")]
    Screenshot(String),
    /// The window was destroyed under the program (not closed): it ended as a close does.
    #[error(
        "the window was destroyed by the display server; the station closed as if it had been closed"
    )]
    Destroyed,
}

/// Makes the end of the process, however it comes, land a drone in the air first: Xlib ends the process
/// with `exit(1)` when the display connection breaks, past every Rust frame, so the C library's exit hook
/// ends this window's flight loop (which lands) before the process goes. [`run_window`] calls it.
pub fn land_on_process_exit(app: &mut App) {
    app.flight.land_at_exit();
    #[cfg(unix)]
    // SAFETY: `land_at_exit` is a plain `extern "C" fn()` that never unwinds (it catches nothing and
    // panics on nothing: its lock and channel errors are ignored).
    unsafe {
        libc::atexit(flight_loop::land_at_exit);
    }
}

/// Opens the window and runs until it is closed.
pub fn run_window(opts: WindowOptions) -> Result<(), WindowError> {
    let mut app = App::new(opts.app)?;
    land_on_process_exit(&mut app);
    let result = std::sync::Arc::new(std::sync::Mutex::new(None));
    let window = Window {
        app,
        screenshot: opts.screenshot.clone(),
        screenshot_after_s: opts.screenshot_after_s,
        opened: Instant::now(),
        requested: false,
        took_off: false,
        started: false,
        screenshot_result: result.clone(),
    };
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([opts.size.0, opts.size.1])
            .with_title("pvtol-station"),
        renderer: eframe::Renderer::Glow,
        ..Default::default()
    };
    let mut window = Some(window);
    let run = || {
        eframe::run_native(
            "pvtol-station",
            native,
            Box::new(move |cc| {
                let w = window.take().ok_or("the window was created twice")?;
                watch_interrupts(w.app.interrupted.clone(), cc.egui_ctx.clone());
                Ok(Box::new(w))
            }),
        )
    };
    survive_destroyed_window(run)?.map_err(|e| WindowError::NoDisplay(e.to_string()))?;
    match (
        opts.screenshot,
        result.lock().unwrap_or_else(|p| p.into_inner()).take(),
    ) {
        (Some(p), None) => Err(WindowError::NoScreenshot(p)),
        (_, Some(Err(e))) => Err(WindowError::Screenshot(e)),
        _ => Ok(()),
    }
}
