//! Telemetry to Rerun: every tick of a flight as scalars and 3-D entities on the `time` timeline (and, for
//! a flight through the link, `link_time`), a blueprint laid out like the paper's figures, and the gains at
//! the start and at every change.
//!
//! One job a file: [`schema`] names every entity with its unit; [`columns`] buffers scalars and sends them as
//! columns; [`blueprint`] lays out the viewer; [`writer`] is the recording of one flight ([`Telemetry`]);
//! [`recorders`] observe flights through the link and the emulator's truth; [`info`] is what a recording
//! says about its flight; [`digest`] is its integrity check. This file opens the stream.

use std::path::{Path, PathBuf};

use rerun::RecordingStream;

pub mod blueprint;
pub mod columns;
pub mod digest;
pub mod info;
pub mod recorders;
pub mod schema;
pub mod writer;

pub use blueprint::{Layout, blueprint};
pub use columns::{SCALARS, SPATIAL_SCALARS, ScalarColumns, ScalarFn, Stamp, scalar_fn};
pub use recorders::{DroneRecorder, TruthRecorder, drone_extras};
pub use schema::TIMELINE;
pub use writer::{COMMAND_ENTITIES, SAMPLE_ENTITIES, Telemetry};

/// Application id of recordings.
pub const APP_ID: &str = "pvtol-station";

/// Default address of a running viewer's gRPC proxy.
pub const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// AR.Drone 2.0 with its indoor hull: length, width, height, m.
pub const DRONE_SIZE_M: [f32; 3] = [0.517, 0.451, 0.127];

/// Where a recording goes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Targets {
    /// Save to this `.rrd` file.
    pub save: Option<PathBuf>,
    /// Stream to a viewer at this gRPC URL.
    pub connect: Option<String>,
}

/// Errors of setting up a recording.
#[derive(Debug, thiserror::Error)]
pub enum TelemetryError {
    /// The `.rrd` exists; we never overwrite a user's file.
    #[error("{0}: already exists; choose another name (recordings are never overwritten)")]
    Exists(PathBuf),
    /// The Rerun SDK refused.
    #[error("recording: {0}")]
    Rerun(String),
    /// `--connect` found no viewer.
    #[error("{0}")]
    NoViewer(String),
    /// `--connect` was given something that is not a viewer's URL.
    #[error("{0}")]
    BadUrl(String),
}

pub(crate) fn rr<E: std::fmt::Display>(e: E) -> TelemetryError {
    TelemetryError::Rerun(e.to_string())
}

/// How a stream that only goes to a file batches what is logged row by row (the drawn trail, snapshots,
/// events): never on the wall clock, only when [`Telemetry`](crate::telemetry::Telemetry) flushes at its
/// flight-time cadence, at each event of a real-time flight, or when 2 MiB pile up. The SDK's default
/// flushes every 200 ms of wall time, so a recording's chunks depended on how fast the machine ran the
/// flight (a saved lap had 252 chunks on a loaded CI machine, 246 on a quiet one); with this its layout is a
/// function of the flight alone.
pub const FILE_BATCHING: rerun::log::ChunkBatcherConfig = rerun::log::ChunkBatcherConfig {
    flush_tick: std::time::Duration::MAX,
    ..rerun::log::ChunkBatcherConfig::DEFAULT
};

/// Opens a recording stream to the targets. Refuses to overwrite an existing file.
pub fn open_stream(
    targets: &Targets,
    recording_name: &str,
) -> Result<RecordingStream, TelemetryError> {
    let builder = rerun::RecordingStreamBuilder::new(APP_ID).recording_name(recording_name);
    if let Some(p) = &targets.save
        && p.exists()
    {
        return Err(TelemetryError::Exists(p.clone()));
    }
    if let Some(url) = &targets.connect {
        probe_viewer(url)?;
    }
    let rec = match (&targets.save, &targets.connect) {
        (Some(path), None) => builder
            .batcher_config(FILE_BATCHING)
            .save(path)
            .map_err(rr)?,
        (None, Some(url)) => builder.connect_grpc_opts(url.clone()).map_err(rr)?,
        (Some(path), Some(url)) => {
            let file = rerun::sink::FileSink::new(path).map_err(rr)?;
            let rerun::external::re_uri::RedapUri::Proxy(uri) = url.parse().map_err(rr)? else {
                return Err(TelemetryError::Rerun(format!(
                    "{url}: expected a viewer proxy URL like {DEFAULT_CONNECT_URL}"
                )));
            };
            builder
                .set_sinks((file, rerun::sink::GrpcSink::new(uri)))
                .map_err(rr)?
        }
        (None, None) => builder.buffered().map_err(rr)?,
    };
    Ok(rec)
}

/// How long a viewer has to accept the connection before `--connect` gives up.
pub const VIEWER_CONNECT_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(3);

/// Whether a viewer listens at `url` (a TCP connection to its host and port within
/// [`VIEWER_CONNECT_TIMEOUT`]): the SDK itself would buffer and retry without a word, and its last flush
/// would wait on a viewer that never comes.
fn probe_viewer(url: &str) -> Result<(), TelemetryError> {
    use std::net::ToSocketAddrs as _;
    let rerun::external::re_uri::RedapUri::Proxy(uri) = url.parse().map_err(|e| {
        TelemetryError::BadUrl(format!(
            "--connect {}: {e}; expected a viewer proxy URL like {DEFAULT_CONNECT_URL}",
            crate::text::clip(url)
        ))
    })?
    else {
        return Err(TelemetryError::BadUrl(format!(
            "--connect {}: expected a viewer proxy URL like {DEFAULT_CONNECT_URL}",
            crate::text::clip(url)
        )));
    };
    let host = uri.origin.format_host();
    let target = format!("{}:{}", host.trim_matches(['[', ']']), uri.origin.port);
    let addrs: Vec<_> = target
        .to_socket_addrs()
        .map_err(|e| {
            TelemetryError::Rerun(format!("--connect {url}: cannot resolve {target}: {e}"))
        })?
        .collect();
    let mut last = None;
    for a in &addrs {
        match std::net::TcpStream::connect_timeout(a, VIEWER_CONNECT_TIMEOUT) {
            Ok(_) => return Ok(()),
            Err(e) => last = Some(e),
        }
    }
    Err(TelemetryError::NoViewer(format!(
        "--connect {url}: no Rerun viewer answers at {target} within {} s ({}); start one (`rerun`, version \
         0.36.3) or fly without --connect",
        VIEWER_CONNECT_TIMEOUT.as_secs(),
        last.map_or("no address".into(), |e| e.to_string())
    )))
}

/// A file name that does not exist yet: `stem.rrd`, else `stem-2.rrd`, `stem-3.rrd`, ...
pub fn fresh_path(dir: &Path, stem: &str) -> PathBuf {
    let first = dir.join(format!("{stem}.rrd"));
    if !first.exists() {
        return first;
    }
    (2..)
        .map(|i| dir.join(format!("{stem}-{i}.rrd")))
        .find(|p| !p.exists())
        .unwrap_or(first)
}
