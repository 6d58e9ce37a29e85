//! `sim-drone`: the emulated AR.Drone on UDP until Ctrl-C, with Wi-Fi faults, optionally recording its own
//! true state.

use std::path::PathBuf;
use std::time::Duration;

use clap::Args;

use super::{ExitCode, Failure};
use crate::link::config::ConfigKey;
use crate::sim::ardrone::{EmergencyCause, EmulatedDrone, EmulatorConfig};
use crate::sim::network::Faults;
use crate::sim::udp::{SimDroneOptions, SimDroneServer};
use crate::telemetry::{self, Targets, TelemetryError};

/// `sim-drone` arguments.
#[derive(Debug, Args)]
pub struct SimDroneArgs {
    /// Address to bind.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    /// AT command port (0: any free port).
    #[arg(long, default_value_t = 5556)]
    pub at_port: u16,
    /// Navdata port (0: any free port).
    #[arg(long, default_value_t = 5554)]
    pub navdata_port: u16,
    /// Configuration port, TCP (0: any free port).
    #[arg(long, default_value_t = 5559)]
    pub config_port: u16,
    /// Video port, TCP: the front camera's film, PaVE-framed H.264 at 640x360 (0: any free port).
    #[arg(long, default_value_t = 5555)]
    pub video_port: u16,
    /// No camera (no video port, no rendering).
    #[arg(long)]
    pub no_video: bool,
    /// The camera's frames per second at boot (`video:codec_fps`, 1 to 30; the station may set another).
    #[arg(long, default_value_t = 15.0, value_parser = camera_fps)]
    pub video_fps: f32,
    /// Fault: PaVE headers of 68 bytes (newer firmware) instead of 64.
    #[arg(long)]
    pub video_header_68: bool,
    /// Fault: a station that connects joins the film mid-frame and mid-GOP.
    #[arg(long)]
    pub video_join_mid_frame: bool,
    /// Fault: the camera drops each connection after this many seconds.
    #[arg(long, value_name = "S", value_parser = positive_seconds)]
    pub video_drop_every: Option<f64>,
    /// Fault: the camera stalls (sends nothing, the connection open) this long into each connection, s.
    #[arg(long, value_name = "S", value_parser = seconds)]
    pub video_stall_at: Option<f64>,
    /// How long a stall lasts, s.
    #[arg(long, value_name = "S", default_value_t = 3.0, value_parser = seconds)]
    pub video_stall_for: f64,
    /// Fraction of datagrams lost, each direction.
    #[arg(long, default_value_t = 0.0, value_parser = fraction)]
    pub loss: f64,
    /// One-way latency, ms.
    #[arg(long, default_value_t = 0.0, value_parser = milliseconds)]
    pub latency_ms: f64,
    /// Extra uniform latency up to this, ms.
    #[arg(long, default_value_t = 0.0, value_parser = milliseconds)]
    pub jitter_ms: f64,
    /// Fraction of datagrams delivered twice.
    #[arg(long, default_value_t = 0.0, value_parser = fraction)]
    pub duplicate: f64,
    /// Fraction of datagrams held back (reordered).
    #[arg(long, default_value_t = 0.0, value_parser = fraction)]
    pub reorder: f64,
    /// Seed of the faults and of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Record the emulator's own true state to this .rrd (never overwritten).
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// The camera films this mission's waypoints as posts (a file, or a built-in mission's name).
    #[arg(long, value_name = "FILE")]
    pub posts: Option<PathBuf>,
    /// Boot in emergency with this cause: user, cutout, motors, angles, wind, ultrasound.
    #[arg(long)]
    pub boot_emergency: Option<EmergencyCause>,
    /// Battery charge at start, percent (the drone refuses take-off under 20 %).
    #[arg(long, default_value_t = 100.0, value_parser = percent)]
    pub battery: f64,
    /// A motor cuts out this long after take-off: the drone falls, emergency with state bit 22.
    #[arg(long, value_parser = seconds)]
    pub cutout_at_s: Option<f64>,
    /// The drone is already hovering at its take-off altitude when the station connects.
    #[arg(long)]
    pub start_airborne: bool,
    /// Another controller lands the drone T seconds after its take-off.
    #[arg(long, value_name = "T", value_parser = seconds)]
    pub landed_by_other_at_s: Option<f64>,
    /// The drone's software reboots in the air T seconds after its take-off (bootstrap navdata, its
    /// configuration back to the boot values).
    #[arg(long, value_name = "T", value_parser = seconds)]
    pub reboot_at_s: Option<f64>,
    /// The sonar goes deaf this long after start: altitude frozen, state bit 21.
    #[arg(long, value_parser = seconds)]
    pub sonar_deaf_at_s: Option<f64>,
    /// Emergency (state bit 19) when |pitch| or |roll| exceeds this, degrees.
    #[arg(long, default_value_t = 60.0, value_parser = degrees)]
    pub angle_limit_deg: f64,
    /// Acknowledge this key's CONFIG but keep the drone's own value: euler_angle_max, control_vz_max,
    /// control_yaw, altitude_max, outdoor, flight_without_shell.
    #[arg(long)]
    pub refuse_config: Option<ConfigKey>,
    /// A steady wind along +y (to the left of the take-off heading), m/s (-10 to 10).
    #[arg(long, value_name = "M_S", default_value_t = 0.0, value_parser = crate::cli::fly::wind_mps)]
    pub crosswind: f64,
    /// The yaw gyro's bias, deg/s (-20 to 20): with no yaw command the drone turns at minus this.
    #[arg(long, value_name = "DEG_S", default_value_t = 0.0, value_parser = crate::cli::fly::yaw_drift)]
    pub yaw_drift: f64,
    /// The drone's own `control:euler_angle_max` at boot, rad (a real drone keeps what its owner set; the
    /// phone app allows up to 0.52).
    #[arg(long, default_value_t = 0.2094, value_parser = tilt)]
    pub euler_angle_max: f64,
}

/// A number in `lo..=hi` (above `lo` when `open_lo`), or an error naming what was expected.
fn number_in(s: &str, lo: f64, hi: f64, open_lo: bool, what: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && (v > lo || (!open_lo && v == lo)) && v <= hi => Ok(v),
        _ => {
            let open = if open_lo { '(' } else { '[' };
            Err(format!("expected {what} in {open}{lo}, {hi}], got `{s}`"))
        }
    }
}

fn percent(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, 100.0, false, "a percentage")
}

fn positive_seconds(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, f64::INFINITY, true, "seconds")
}

fn seconds(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, f64::INFINITY, false, "seconds")
}

fn degrees(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, 180.0, true, "degrees")
}

fn tilt(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, 0.52, true, "a tilt limit (rad)")
}

fn fraction(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, 1.0, false, "a fraction")
}

fn milliseconds(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, 10_000.0, false, "milliseconds")
}

fn system(message: String) -> Failure {
    Failure::new(ExitCode::System, message)
}

/// Serves the emulated drone until Ctrl-C.
pub fn run(a: &SimDroneArgs) -> Result<(), Failure> {
    let posts = match &a.posts {
        Some(p) => crate::mission::Mission::load(p)?.posts(),
        None => Vec::new(),
    };
    let faults = Faults {
        loss: a.loss,
        latency: Duration::from_secs_f64(a.latency_ms / 1e3),
        jitter: Duration::from_secs_f64(a.jitter_ms / 1e3),
        duplicate: a.duplicate,
        reorder: a.reorder,
    };
    let opts = SimDroneOptions {
        bind: a.bind,
        at_port: a.at_port,
        navdata_port: a.navdata_port,
        config_port: a.config_port,
        faults,
        seed: a.seed,
    };
    let rec = match &a.save {
        Some(p) => Some(
            telemetry::open_stream(
                &Targets {
                    save: Some(p.clone()),
                    connect: None,
                },
                "sim-drone",
            )
            .map_err(|e| match e {
                TelemetryError::Exists(_) | TelemetryError::BadUrl(_) => {
                    super::bad_input(e.to_string())
                }
                TelemetryError::Rerun(_) | TelemetryError::NoViewer(_) => system(e.to_string()),
            })?,
        ),
        None => None,
    };
    if let Some(r) = &rec {
        r.log_static(
            crate::telemetry::schema::RECORDING_KIND,
            &rerun::TextDocument::new(
                "`sim-drone --save`'s recording of the emulated drone's own truth (not the station's flight)",
            ),
        )
        .map_err(|e| system(format!("recording: {e}")))?;
        // On disk before the emulator serves (a file-only stream batches rows on flushes only).
        r.flush_blocking()
            .map_err(|e| system(format!("recording: {e}")))?;
    }
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| system(format!("cannot start the UDP runtime: {e}")))?;
    rt.block_on(async {
        let mut drone = EmulatedDrone::new(EmulatorConfig {
            seed: a.seed,
            battery_start_percent: a.battery,
            boot_emergency: a.boot_emergency,
            cutout_after_takeoff_s: a.cutout_at_s,
            sonar_deaf_at_s: a.sonar_deaf_at_s,
            angle_limit_rad: a.angle_limit_deg.to_radians(),
            refuse_config: a.refuse_config,
            euler_angle_max_rad: a.euler_angle_max,
            start_airborne: a.start_airborne,
            landed_by_other_after_takeoff_s: a.landed_by_other_at_s,
            reboot_after_takeoff_s: a.reboot_at_s,
            crosswind_mps: a.crosswind,
            yaw_drift_deg_s: a.yaw_drift,
            ..Default::default()
        });
        // The camera's boot frame rate, `video:codec_fps` in its dump.
        drone.video = crate::sim::ardrone::video::VideoSettings::new(a.video_fps.round() as u32);
        let server = SimDroneServer::bind(opts, drone).await.map_err(|e| {
            system(format!(
                "cannot bind {} (AT {}, navdata {}): {e}",
                a.bind, a.at_port, a.navdata_port
            ))
        })?;
        let (at, nav) = server.local_addrs().map_err(|e| system(e.to_string()))?;
        let config = server.config_addr().map_err(|e| system(e.to_string()))?;
        let camera = if a.no_video {
            None
        } else {
            let addr = std::net::SocketAddr::new(a.bind, a.video_port);
            Some(
                crate::sim::camera::CameraServer::start_with(
                    addr,
                    a.video_fps,
                    crate::sim::camera::StreamFaults {
                        header_68: a.video_header_68,
                        join_mid_frame: a.video_join_mid_frame,
                        drop_every_s: a.video_drop_every,
                        stall_after_s: a.video_stall_at,
                        stall_for_s: a.video_stall_for,
                    },
                )
                .map_err(|e| system(format!("cannot bind the video port {addr}: {e}")))?,
            )
        };
        if let Some(c) = &camera {
            c.set_posts(posts);
        }
        let video = camera
            .as_ref()
            .map_or_else(|| "no video".to_owned(), |c| format!("video on {}", c.addr));
        crate::outln!(
            "sim-drone: AT commands on {at}, navdata on {nav}, configuration on {config}, {video}"
        );
        use std::io::Write as _;
        let _ = std::io::stdout().flush();
        let mut truth = telemetry::TruthRecorder::new(rec);
        let r = server
            .run(
                async {
                    let _ = tokio::signal::ctrl_c().await;
                },
                |t, d| {
                    truth.step(t, d);
                    if let Some(c) = &camera {
                        c.film(d, t.as_millis() as u32);
                    }
                },
            )
            .await;
        truth.finish();
        r.map_err(|e| system(format!("sim-drone: {e}")))
    })
}

pub(crate) fn camera_fps(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if (1.0..=30.0).contains(&v) => Ok(v),
        _ => Err(format!(
            "expected frames per second from 1 to 30, got `{s}`"
        )),
    }
}
