//! Telemetry to Rerun: every tick of a flight as scalars and 3-D entities on the `time` timeline (and, for
//! a flight through the link, `link_time`), a blueprint laid out like the paper's figures, and the gains at
//! the start and at every change.
//!
//! One job a file: [`schema`] names every entity with its unit; [`columns`] buffers scalars and sends them as
//! columns; [`blueprint`] lays out the viewer; [`writer`] is the recording of one flight ([`Telemetry`]);
//! [`recorders`] observe flights through the link and the emulator's truth; [`info`] is what a recording
//! says about its flight. This file opens the stream.

use std::path::{Path, PathBuf};

use rerun::RecordingStream;

pub mod blueprint;
pub mod columns;
pub mod info;
pub mod recorders;
pub mod schema;
pub mod writer;

pub use blueprint::{Layout, blueprint};
pub use columns::{SCALARS, ScalarColumns, ScalarFn, Stamp};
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
}

pub(crate) fn rr<E: std::fmt::Display>(e: E) -> TelemetryError {
    TelemetryError::Rerun(e.to_string())
}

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
    let rec = match (&targets.save, &targets.connect) {
        (Some(path), None) => builder.save(path).map_err(rr)?,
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
