//! `sim-drone`: the emulated AR.Drone on UDP until Ctrl-C, with Wi-Fi faults, optionally recording its own
//! true state.

use std::path::PathBuf;
use std::time::Duration;

use clap::Args;

use super::{ExitCode, Failure};
use crate::sim::ardrone::{EmulatedDrone, EmulatorConfig};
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
}

fn fraction(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("expected a fraction in [0, 1], got `{s}`")),
    }
}

fn milliseconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && (0.0..=10_000.0).contains(&v) => Ok(v),
        _ => Err(format!("expected milliseconds in [0, 10000], got `{s}`")),
    }
}

fn system(message: String) -> Failure {
    Failure::new(ExitCode::System, message)
}

/// Serves the emulated drone until Ctrl-C.
pub fn run(a: &SimDroneArgs) -> Result<(), Failure> {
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
                TelemetryError::Exists(_) => super::bad_input(e.to_string()),
                TelemetryError::Rerun(_) => system(e.to_string()),
            })?,
        ),
        None => None,
    };
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| system(format!("cannot start the UDP runtime: {e}")))?;
    rt.block_on(async {
        let drone = EmulatedDrone::new(EmulatorConfig {
            seed: a.seed,
            ..Default::default()
        });
        let server = SimDroneServer::bind(opts, drone).await.map_err(|e| {
            system(format!(
                "cannot bind {} (AT {}, navdata {}): {e}",
                a.bind, a.at_port, a.navdata_port
            ))
        })?;
        let (at, nav) = server.local_addrs().map_err(|e| system(e.to_string()))?;
        println!("sim-drone: AT commands on {at}, navdata on {nav}");
        use std::io::Write as _;
        let _ = std::io::stdout().flush();
        let mut truth = telemetry::TruthRecorder::new(rec);
        let r = server
            .run(
                async {
                    let _ = tokio::signal::ctrl_c().await;
                },
                |t, d| truth.step(t, d),
            )
            .await;
        truth.finish();
        r.map_err(|e| system(format!("sim-drone: {e}")))
    })
}
