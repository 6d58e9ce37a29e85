//! The operator's window (the default command), its screenshot mode, and `--headless`: the default mission
//! flown without a window.

use std::path::PathBuf;

use clap::Args;

use super::{DroneArgs, ExitCode, Failure, FlyArgs, bad_input, default_recording};
use crate::app::viewer::{ViewerChoice, ViewerError};
use crate::app::{WindowError, WindowOptions};
use crate::mission::Mission;
use crate::runner;

/// A window size in pixels, `WIDTHxHEIGHT`, each 200 to 10000.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowSize {
    /// Width, px.
    pub width: f32,
    /// Height, px.
    pub height: f32,
}

impl std::str::FromStr for WindowSize {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!("expected WIDTHxHEIGHT in pixels like 1600x1000, each 200 to 10000, got `{s}`")
        };
        let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
        let (width, height) = (
            w.trim().parse::<f32>().map_err(|_| bad())?,
            h.trim().parse::<f32>().map_err(|_| bad())?,
        );
        if !(200.0..=10_000.0).contains(&width) || !(200.0..=10_000.0).contains(&height) {
            return Err(bad());
        }
        Ok(Self { width, height })
    }
}

/// The window's options (the command line without a subcommand).
#[derive(Debug, Args)]
pub struct WindowArgs {
    /// Fly the mission (--mission) headless on the ideal model and save it to a new .rrd named after it
    /// instead of opening the window.
    #[arg(long)]
    pub headless: bool,
    /// Open the window, fly for a few seconds, save a screenshot here and close.
    #[arg(long)]
    pub screenshot_to: Option<PathBuf>,
    /// With --screenshot-to: seconds of flight before the screenshot (1 to 600).
    #[arg(long, default_value_t = 9.0, value_parser = screenshot_seconds)]
    pub screenshot_after_s: f64,
    /// The emulated drone's clock, times real time (1 to 16; the window's emulator only).
    #[arg(long, default_value_t = 1.0, value_parser = speed_factor)]
    pub speed: f64,
    /// Window size, WxH.
    #[arg(long, default_value = "1600x1000")]
    pub window_size: WindowSize,
    /// Where the window streams telemetry: spawn (a `rerun` viewer on the PATH), web, connect=URL, none.
    #[arg(long)]
    pub viewer: Option<ViewerChoice>,
    /// Mission the window opens.
    #[arg(long, default_value = "missions/ellipse.toml")]
    pub mission: PathBuf,
    /// The drone the window connects to instead of the emulator.
    #[command(flatten)]
    pub link: DroneArgs,
    /// A drone profile: a `[drone]` table to set on the drone instead of the mission's.
    #[arg(long)]
    pub drone_config: Option<PathBuf>,
    /// The gamepad's mapping: read if it exists (the defaults otherwise), and where the window saves it.
    #[arg(long, default_value = "gamepad.toml")]
    pub gamepad: PathBuf,
    /// Where the camera's snapshots are saved (each under a new name, never over a file).
    #[arg(long, default_value = "snapshots")]
    pub snapshots: PathBuf,
    /// The in-process emulator's camera, frames per second at boot (1 to 30).
    #[arg(long, default_value_t = 15.0, value_parser = super::sim_drone::camera_fps)]
    pub camera_fps: f32,
}

/// Opens the window; without a display (and without a screenshot or a drone to fly) it flies headless.
pub fn run(w: &WindowArgs) -> Result<(), Failure> {
    if let Some(flag) = w.link.ports_without_drone() {
        return Err(bad_input(format!(
            "{flag}: it applies to a drone over UDP (--drone); the window's emulated drone has no ports"
        )));
    }
    if let (Some(_), Some(ip)) = (&w.screenshot_to, w.link.drone)
        && !ip.is_loopback()
    {
        // The screenshot run takes off and flies by itself: never with a real aircraft.
        return Err(bad_input(format!(
            "--screenshot-to takes off and flies by itself, so it flies only the emulator or a drone on loopback \
             (sim-drone), not the one at --drone {ip}"
        )));
    }
    if let Some(p) = &w.screenshot_to
        && p.exists()
    {
        return Err(bad_input(format!(
            "{}: already exists; not overwritten (--screenshot-to writes a new file)",
            p.display()
        )));
    }
    let m = Mission::load(&w.mission)?;
    let gains = runner::resolve_gains(&m, None)?;
    if w.gamepad.exists() {
        // Refused before a window opens: the file, the line and what was expected.
        crate::app::gamepad::GamepadMapping::load(&w.gamepad)?;
    }
    // A screenshot is for the docs: no viewer unless one is asked for.
    let choice = w
        .viewer
        .clone()
        .or(w.screenshot_to.is_some().then_some(ViewerChoice::None));
    let live = crate::app::viewer::start(choice, &m.name).map_err(|e| match e {
        ViewerError::WrongVersion(m) => bad_input(m),
        ViewerError::Failed(m) => Failure::new(ExitCode::System, m),
    })?;
    if let Some(web) = &live.web {
        crate::outln!("web viewer: {}", web.url);
    }
    let opts = WindowOptions {
        app: crate::app::AppConfig {
            mission_path: w.mission.clone(),
            gains,
            gains_path: m.gains_path.clone(),
            drone: match &w.drone_config {
                Some(p) => Some(super::fly::drone_profile_for(p, &m)?),
                None => None,
            },
            live: live.stream.clone(),
            viewer: live.description.clone(),
            web_url: live.web.as_ref().map(|web| web.url.clone()),
            speed: if w.link.drone.is_some() { 1.0 } else { w.speed },
            connect: w.link.address().map_or(
                crate::app::flight_loop::Connection::Emulated,
                crate::app::flight_loop::Connection::Drone,
            ),
            emulator: Default::default(),
            gamepad_path: w.gamepad.clone(),
            // The in-process emulator serves its own camera; a drone's is on its video port.
            video_port: (!w.link.no_video).then(|| w.link.video_port.unwrap_or(5555)),
            emulator_fps: w.camera_fps,
            snapshot_dir: w.snapshots.clone(),
        },
        screenshot: w.screenshot_to.clone(),
        screenshot_after_s: w.screenshot_after_s,
        size: (w.window_size.width, w.window_size.height),
    };
    let result = crate::app::run_window(opts);
    drop(live);
    match result {
        Ok(()) => Ok(()),
        Err(WindowError::NoDisplay(e)) if w.screenshot_to.is_none() && w.link.drone.is_none() => {
            crate::errln!(
                "cannot open the window: {e}\n(no display? flying headless instead; `--headless` skips the window)"
            );
            fly_headless(&w.mission)
        }
        Err(e @ WindowError::Mission(_)) => Err(bad_input(e.to_string())),
        Err(e @ WindowError::Destroyed) => {
            crate::errln!("{e}");
            Ok(())
        }
        Err(e) => Err(Failure::new(ExitCode::System, e.to_string())),
    }
}

/// `--headless` from the command line: the window's flags that mean nothing without a window are refused.
pub fn headless(w: &WindowArgs) -> Result<(), Failure> {
    let unused = [
        (
            w.screenshot_to.is_some(),
            "--screenshot-to (a screenshot of the window)",
        ),
        (w.viewer.is_some(), "--viewer (the window's live viewer)"),
        (
            w.link.drone.is_some(),
            "--drone (--headless flies the ideal model)",
        ),
        (
            w.drone_config.is_some(),
            "--drone-config (--headless flies the ideal model)",
        ),
        (
            w.link.ports_without_drone().is_some(),
            "a drone's port (--headless flies the ideal model)",
        ),
    ];
    if let Some((_, flag)) = unused.iter().find(|(given, _)| *given) {
        return Err(bad_input(format!(
            "--headless opens no window, so it does not take {flag}; `fly` has the options of a headless flight"
        )));
    }
    fly_headless(&w.mission)
}

/// `--headless`: flies `mission` on the ideal model, saves it to a new `.rrd` named after the mission file
/// and says how to open and check it.
pub fn fly_headless(mission: &std::path::Path) -> Result<(), Failure> {
    let stem = mission
        .file_stem()
        .map_or("flight".into(), |s| s.to_string_lossy().into_owned());
    let save = default_recording(&stem);
    let mut args = FlyArgs::new(mission.to_owned());
    args.save = Some(save.clone());
    super::fly::run(&args)?;
    crate::outln!();
    crate::outln!("Open the recording in the Rerun viewer of the matching version:");
    crate::outln!(
        "  pip install rerun-sdk==0.36.3 && rerun {}",
        save.display()
    );
    crate::outln!("Check it as a regression test:");
    crate::outln!(
        "  cargo run --release -- check {} --max-rms-m 0.01",
        save.display()
    );
    Ok(())
}

fn screenshot_seconds(s: &str) -> Result<f64, String> {
    super::number_in(s, "a time", "s", 1.0, 600.0)
}

fn speed_factor(s: &str) -> Result<f64, String> {
    super::number_in(s, "a speed", "times real time", 1.0, 16.0)
}
