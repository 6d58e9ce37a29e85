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
    /// Fly missions/ellipse.toml headless and save ellipse.rrd instead of opening the window.
    #[arg(long)]
    pub headless: bool,
    /// Open the window, fly for a few seconds, save a screenshot here and close.
    #[arg(long)]
    pub screenshot_to: Option<PathBuf>,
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
}

/// Opens the window; without a display (and without a screenshot or a drone to fly) it flies headless.
pub fn run(w: &WindowArgs) -> Result<(), Failure> {
    if let (Some(_), Some(ip)) = (&w.screenshot_to, w.link.drone)
        && !ip.is_loopback()
    {
        // The screenshot run takes off and flies by itself: never with a real aircraft.
        return Err(bad_input(format!(
            "--screenshot-to takes off and flies by itself, so it flies only the emulator or a drone on loopback \
             (sim-drone), not the one at --drone {ip}"
        )));
    }
    let m = Mission::load(&w.mission)?;
    let gains = runner::resolve_gains(&m, None)?;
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
        println!("web viewer: {}", web.url);
    }
    let opts = WindowOptions {
        app: crate::app::AppConfig {
            mission_path: w.mission.clone(),
            gains,
            gains_path: m.gains_path.clone(),
            drone: match &w.drone_config {
                Some(p) => Some(crate::mission::load_drone_profile(p)?),
                None => None,
            },
            live: live.stream.clone(),
            viewer: live.description.clone(),
            web_url: live.web.as_ref().map(|web| web.url.clone()),
            speed: 1.0,
            connect: w.link.address().map_or(
                crate::app::flight_loop::Connection::Emulated,
                crate::app::flight_loop::Connection::Drone,
            ),
            emulator: Default::default(),
        },
        screenshot: w.screenshot_to.clone(),
        size: (w.window_size.width, w.window_size.height),
    };
    let result = crate::app::run_window(opts);
    drop(live);
    match result {
        Ok(()) => Ok(()),
        Err(WindowError::NoDisplay(e)) if w.screenshot_to.is_none() && w.link.drone.is_none() => {
            eprintln!(
                "cannot open the window: {e}\n(no display? flying headless instead; `--headless` skips the window)"
            );
            fly_default()
        }
        Err(e @ WindowError::Mission(_)) => Err(bad_input(e.to_string())),
        Err(e @ WindowError::Destroyed) => {
            eprintln!("{e}");
            Ok(())
        }
        Err(e) => Err(Failure::new(ExitCode::System, e.to_string())),
    }
}

/// `--headless`: flies missions/ellipse.toml on the ideal model, saves it to a new `.rrd` and says how to
/// open and check it.
pub fn fly_default() -> Result<(), Failure> {
    let save = default_recording();
    let mut args = FlyArgs::new(PathBuf::from("missions/ellipse.toml"));
    args.save = Some(save.clone());
    super::fly::run(&args)?;
    println!();
    println!("Open the recording in the Rerun viewer of the matching version:");
    println!(
        "  pip install rerun-sdk==0.36.3 && rerun {}",
        save.display()
    );
    println!("Check it as a regression test:");
    println!(
        "  cargo run --release -- check {} --max-rms-m 0.01",
        save.display()
    );
    Ok(())
}
