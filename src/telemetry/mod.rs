//! Telemetry to Rerun: every tick of a flight as scalars and 3-D entities on the `time` timeline, a
//! blueprint laid out like the paper's figures, and the gains at the start and at every change.
//!
//! Samples are buffered and sent as columns (`send_columns`) every [`Telemetry::FLUSH_TICKS`] ticks:
//! one sample per control tick without one log call per scalar.

use std::path::{Path, PathBuf};

use rerun::RecordingStream;
use rerun::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial3DView, TextLogView, TimeSeriesView, Vertical,
};

use crate::control::Gains;
use crate::link::events::FlightEvent;
use crate::link::flight::{DroneObserver, DroneTick};
use crate::metrics::{MetricSample, MetricsAccumulator};
use crate::mission::Mission;
use crate::model;
use crate::record::{FlightObserver, Level, TickRecord};

pub mod schema;

use schema::Entity;
pub use schema::TIMELINE;

/// Application id of recordings.
pub const APP_ID: &str = "pvtol-station";

/// Default address of a running viewer's gRPC proxy.
pub const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// AR.Drone 2.0 with its indoor hull: length, width, height, m.
pub const DRONE_SIZE_M: [f32; 3] = [0.517, 0.451, 0.127];

/// Extractor of one scalar of a tick.
pub type ScalarFn = fn(&TickRecord) -> f64;

fn flag(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// Every per-tick scalar entity and how it is read from a tick.
pub const SCALARS: &[(Entity, ScalarFn)] = &[
    (schema::POSE_X, |r| r.state[model::X]),
    (schema::POSE_Z, |r| r.state[model::Z]),
    (schema::POSE_THETA, |r| r.state[model::THETA]),
    (schema::REFERENCE_X, |r| r.reference.x),
    (schema::REFERENCE_Z, |r| r.reference.z),
    (schema::REFERENCE_THETA, |r| r.control.theta_d),
    (schema::REFERENCE_THETA_EQ18, |r| r.control.theta_d_raw),
    (schema::FORCES_U, |r| r.control.u_n),
    (schema::FORCES_TAU_THETA, |r| r.control.tau_theta_nm),
    (schema::FORCES_F[0], |r| r.rotors.0[0]),
    (schema::FORCES_F[1], |r| r.rotors.0[1]),
    (schema::FORCES_F[2], |r| r.rotors.0[2]),
    (schema::FORCES_F[3], |r| r.rotors.0[3]),
    (schema::LYAPUNOV_V_Z, |r| r.lyapunov.v_z),
    (schema::LYAPUNOV_V_THETA, |r| r.lyapunov.v_theta),
    (schema::LYAPUNOV_V_Z_DOT, |r| r.lyapunov.v_z_dot),
    (schema::LYAPUNOV_V_THETA_DOT, |r| r.lyapunov.v_theta_dot),
    (schema::LYAPUNOV_V_X, |r| r.lyapunov.v_x),
    (schema::BOUNDS_THRUST, |r| {
        flag(r.control.thrust_bound_active)
    }),
    (schema::BOUNDS_PITCH, |r| flag(r.control.pitch_bound_active)),
    (schema::BOUNDS_ROTOR, |r| flag(r.rotor_bound_active)),
];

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

fn rr<E: std::fmt::Display>(e: E) -> TelemetryError {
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

/// The viewer layout of the paper's figures: x, z and theta each against its reference; the abstract and
/// rotor forces; the Lyapunov functions; the XZ view and the event log.
pub fn blueprint() -> Blueprint {
    use schema::*;
    let ts = |name: &str, contents: &[Entity]| {
        ContainerLike::from(
            TimeSeriesView::new(name).with_contents(contents.iter().map(|e| e.path)),
        )
    };
    Blueprint::new(Horizontal::new(vec![
        ContainerLike::from(Vertical::new(vec![
            ts("x (m)", &[POSE_X, REFERENCE_X]),
            ts("z (m)", &[POSE_Z, REFERENCE_Z]),
            ts("theta (rad)", &[POSE_THETA, REFERENCE_THETA]),
        ])),
        ContainerLike::from(Vertical::new(vec![
            ts(
                "abstract forces: u (N), tau_theta (N m)",
                &[FORCES_U, FORCES_TAU_THETA],
            ),
            ts("rotor forces f1..f4 (N)", &FORCES_F),
            ContainerLike::from(
                TimeSeriesView::new("Lyapunov functions").with_contents([LYAPUNOV_ALL]),
            ),
        ])),
        ContainerLike::from(Vertical::new(vec![
            ContainerLike::from(Spatial3DView::new("XZ plane").with_origin(WORLD)),
            ContainerLike::from(TextLogView::new("events").with_contents([EVENTS])),
        ])),
    ]))
}

/// Scalars buffered tick by tick and sent to Rerun as columns: one chunk per entity per flush, which keeps
/// recording cheap (logging row by row costs about a hundred times more).
#[derive(Debug, Clone, Default)]
pub struct ScalarColumns {
    names: Vec<&'static str>,
    times_ns: Vec<i64>,
    values: Vec<Vec<f64>>,
}

impl ScalarColumns {
    /// Columns for these entities.
    pub fn new(names: impl IntoIterator<Item = &'static str>) -> Self {
        let names: Vec<_> = names.into_iter().collect();
        Self {
            values: vec![Vec::new(); names.len()],
            names,
            times_ns: Vec::new(),
        }
    }

    /// The entities, in the order [`Self::push`] takes their values.
    pub fn names(&self) -> &[&'static str] {
        &self.names
    }

    /// Rows buffered.
    pub fn len(&self) -> usize {
        self.times_ns.len()
    }

    /// Whether nothing is buffered.
    pub fn is_empty(&self) -> bool {
        self.times_ns.is_empty()
    }

    /// One row at `t_ns`: a value per entity, in order (missing ones are NaN, extra ones ignored).
    pub fn push(&mut self, t_ns: i64, values: impl IntoIterator<Item = f64>) {
        self.times_ns.push(t_ns);
        let mut values = values.into_iter();
        for col in &mut self.values {
            col.push(values.next().unwrap_or(f64::NAN));
        }
    }

    /// Sends the buffered rows to `rec` and empties the buffer; the last error, if any.
    pub fn flush(&mut self, rec: &RecordingStream) -> Result<(), String> {
        if self.times_ns.is_empty() {
            return Ok(());
        }
        let times = std::mem::take(&mut self.times_ns);
        let mut result = Ok(());
        for (name, col) in self.names.iter().zip(&mut self.values) {
            let values = std::mem::take(col);
            let r = rerun::Scalars::new(values)
                .columns_of_unit_batches()
                .map_err(|e| e.to_string())
                .and_then(|cols| {
                    let time =
                        rerun::TimeColumn::new_duration_nanos(TIMELINE, times.iter().copied());
                    rec.send_columns(*name, [time], cols)
                        .map_err(|e| e.to_string())
                });
            if r.is_err() {
                result = r;
            }
        }
        result
    }
}

/// A [`FlightObserver`] that records a flight to Rerun.
pub struct Telemetry {
    rec: RecordingStream,
    times_ns: Vec<i64>,
    scalars: ScalarColumns,
    translations: Vec<[f32; 3]>,
    rotations: Vec<f32>,
    trail: Vec<[f32; 3]>,
    trail_minute: u64,
    trail_segment_ticks: u64,
    last_event_ns: Option<i64>,
    trail_points: u64,
    trail_rows: Vec<(i64, u64, Vec<[f32; 3]>)>,
    extra: ScalarColumns,
    flush_ticks: usize,
    ticks: u64,
    /// Last error from the SDK, if any (telemetry never stops a flight).
    pub last_error: Option<String>,
}

impl Telemetry {
    /// Ticks buffered before they are sent as columns, for flights that run as fast as the machine allows
    /// (10 s of flight per chunk: few large chunks keep recording cheap).
    pub const FLUSH_TICKS: usize = 2000;
    /// Ticks buffered for flights in real time (0.2 s: the viewer stays live).
    pub const LIVE_FLUSH_TICKS: usize = 40;
    /// One row of the trail (the current minute's segment so far) every this many ticks.
    pub const TRAIL_ROW_EVERY: u64 = 200;
    /// One trail point every this many ticks.
    pub const TRAIL_EVERY: u64 = 20;
    /// Ticks of one trail segment (a minute at 200 Hz): each segment is an entity of its own, so that a
    /// row repeats at most a minute of points and the recording grows linearly with the flight.
    pub const TRAIL_SEGMENT_TICKS: u64 = 12_000;

    /// Starts a recording of `mission`: blueprint, world frame, planned path, waypoints, drone body.
    pub fn new(rec: RecordingStream, mission: &Mission) -> Result<Self, TelemetryError> {
        rec.send_blueprint_opts(&rerun::blueprint::BlueprintOpts {
            blueprint: blueprint(),
            activation: Default::default(),
        })
        .map_err(rr)?;
        rec.log_static(schema::WORLD, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(rr)?;
        let path: Vec<[f32; 3]> = mission
            .path(0.05)
            .into_iter()
            .map(|(x, z)| [x as f32, 0.0, z as f32])
            .collect();
        rec.log_static(
            schema::WORLD_REFERENCE,
            &rerun::LineStrips3D::new([path])
                .with_colors([0x8888FFFF])
                .with_radii([0.01]),
        )
        .map_err(rr)?;
        let wps: Vec<[f32; 3]> = mission
            .waypoints
            .iter()
            .map(|&(x, z)| [x as f32, 0.0, z as f32])
            .collect();
        rec.log_static(
            schema::WORLD_WAYPOINTS,
            &rerun::Points3D::new(wps)
                .with_colors([0xFFAA00FF])
                .with_radii([0.05]),
        )
        .map_err(rr)?;
        let [l, w, h] = DRONE_SIZE_M;
        rec.log_static(
            schema::WORLD_DRONE,
            &rerun::Boxes3D::from_half_sizes([(l / 2.0, w / 2.0, h / 2.0)])
                .with_colors([0x30C050FF])
                .with_fill_mode(rerun::FillMode::Solid),
        )
        .map_err(rr)?;
        rec.log_static(
            schema::MISSION_SETTLE_TIME_S.path,
            &rerun::Scalars::single(mission.settle_time_s),
        )
        .map_err(rr)?;
        rec.log_static(
            schema::MISSION_FILE,
            &rerun::TextDocument::new(mission.path.display().to_string()),
        )
        .map_err(rr)?;
        Ok(Self {
            rec,
            times_ns: Vec::with_capacity(Self::FLUSH_TICKS),
            scalars: ScalarColumns::new(SCALARS.iter().map(|(e, _)| e.path)),
            translations: Vec::with_capacity(Self::FLUSH_TICKS),
            rotations: Vec::with_capacity(Self::FLUSH_TICKS),
            trail: Vec::new(),
            trail_minute: 0,
            trail_segment_ticks: Self::TRAIL_SEGMENT_TICKS,
            last_event_ns: None,
            trail_points: 0,
            trail_rows: Vec::new(),
            extra: ScalarColumns::default(),
            flush_ticks: Self::FLUSH_TICKS,
            ticks: 0,
            last_error: None,
        })
    }

    /// Sets the ticks of one trail segment ([`Self::TRAIL_SEGMENT_TICKS`] by default; `u64::MAX` logs the
    /// whole path so far every second on one entity, as recordings did before the trail was segmented).
    pub fn with_trail_segment_ticks(mut self, ticks: u64) -> Self {
        self.trail_segment_ticks = ticks.max(Self::TRAIL_ROW_EVERY);
        self
    }

    /// Sets how many ticks are buffered before they are sent.
    pub fn with_flush_ticks(mut self, ticks: usize) -> Self {
        self.flush_ticks = ticks.max(1);
        self
    }

    /// Trail points sent so far, over all rows (each row repeats its segment so far).
    pub fn trail_points_sent(&self) -> u64 {
        self.trail_points
    }

    /// The underlying stream.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    fn note<E: std::fmt::Display>(&mut self, r: Result<(), E>) {
        if let Err(e) = r {
            self.last_error = Some(e.to_string());
        }
    }

    /// Sends the buffered ticks as columns.
    pub fn flush_columns(&mut self) {
        if self.times_ns.is_empty() {
            return;
        }
        let r = self.scalars.flush(&self.rec);
        self.note(r);
        let r = self.extra.flush(&self.rec);
        self.note(r);
        let times = std::mem::take(&mut self.times_ns);
        let time_col = || rerun::TimeColumn::new_duration_nanos(TIMELINE, times.iter().copied());
        let translations = std::mem::take(&mut self.translations);
        let rotations = std::mem::take(&mut self.rotations);
        let r = rerun::Transform3D::default()
            .with_many_translation(translations)
            .with_many_rotation_axis_angle(rotations.into_iter().map(|th| {
                rerun::RotationAxisAngle::new([0.0, 1.0, 0.0], rerun::Angle::from_radians(th))
            }))
            .columns_of_unit_batches()
            .map_err(|e| e.to_string())
            .and_then(|cols| {
                self.rec
                    .send_columns(schema::WORLD_DRONE, [time_col()], cols)
                    .map_err(|e| e.to_string())
            });
        self.note(r);
        // The trail: one row per second, each the current minute's segment so far, on that minute's entity.
        for (t_ns, minute, strip) in std::mem::take(&mut self.trail_rows) {
            self.trail_points += strip.len() as u64;
            self.rec
                .set_time(TIMELINE, rerun::TimeCell::from_duration_nanos(t_ns));
            let r = self.rec.log(
                schema::trail_segment(minute),
                &rerun::LineStrips3D::new([strip])
                    .with_colors([0x30C050FF])
                    .with_radii([0.008]),
            );
            self.note(r);
        }
    }
}

impl Telemetry {
    /// One tick with extra scalars (the same names, in the same order, at every tick).
    pub fn tick_with(&mut self, r: &TickRecord, extra: &[(&'static str, f64)]) {
        if !self.extra.names().iter().eq(extra.iter().map(|(n, _)| n)) {
            self.flush_columns();
            self.extra = ScalarColumns::new(extra.iter().map(|(n, _)| *n));
        }
        self.extra.push(r.t_ns, extra.iter().map(|(_, v)| *v));
        self.push_tick(r);
    }

    /// A text event at `t_ns` on the timeline. Events at the same instant are recorded a nanosecond apart,
    /// so that each is a row of its own (a query returns one row per time).
    pub fn event(&mut self, t_ns: i64, level: Level, text: &str) {
        let t_ns = self.last_event_ns.map_or(t_ns, |last| t_ns.max(last + 1));
        self.last_event_ns = Some(t_ns);
        self.rec
            .set_time(TIMELINE, rerun::TimeCell::from_duration_nanos(t_ns));
        let r = self.rec.log(
            schema::EVENTS,
            &rerun::TextLog::new(text).with_level(level.as_str()),
        );
        self.note(r);
    }

    /// Manual control at `t_ns`: the mode (`control/mode`) and the operator's command as the PCMD values
    /// sent (`inputs/*`), recorded as they change.
    pub fn manual(&mut self, t_ns: i64, manual: bool, input: [f64; 4]) {
        self.flush_columns();
        self.rec
            .set_time(TIMELINE, rerun::TimeCell::from_duration_nanos(t_ns));
        let r = self.rec.log(
            schema::CONTROL_MODE.path,
            &rerun::Scalars::single(if manual { 1.0 } else { 0.0 }),
        );
        self.note(r);
        for (entity, v) in [
            schema::INPUTS_ROLL,
            schema::INPUTS_PITCH,
            schema::INPUTS_VZ,
            schema::INPUTS_YAW_RATE,
        ]
        .iter()
        .zip(input)
        {
            let r = self.rec.log(entity.path, &rerun::Scalars::single(v));
            self.note(r);
        }
    }

    fn push_tick(&mut self, r: &TickRecord) {
        self.times_ns.push(r.t_ns);
        self.scalars.push(r.t_ns, SCALARS.iter().map(|(_, f)| f(r)));
        let (x, z, th) = (
            r.state[model::X] as f32,
            r.state[model::Z] as f32,
            r.state[model::THETA] as f32,
        );
        self.translations.push([x, 0.0, z]);
        // Positive theta tilts the thrust towards +x: a right-handed rotation about +y.
        self.rotations.push(th);
        let minute = self.ticks / self.trail_segment_ticks;
        if minute != self.trail_minute {
            // A new segment starts where the last one ended, so that the trail has no gap.
            self.trail_minute = minute;
            let last = self.trail.last().copied();
            self.trail.clear();
            self.trail.extend(last);
        }
        if self.ticks.is_multiple_of(Self::TRAIL_EVERY) {
            self.trail.push([x, 0.0, z]);
        }
        if self.ticks.is_multiple_of(Self::TRAIL_ROW_EVERY) {
            self.trail_rows
                .push((r.t_ns, self.trail_minute, self.trail.clone()));
        }
        self.ticks += 1;
        if self.times_ns.len() >= self.flush_ticks {
            self.flush_columns();
        }
    }
}

impl FlightObserver for Telemetry {
    fn tick(&mut self, r: &TickRecord) {
        if !self.extra.names().is_empty() {
            self.flush_columns();
            self.extra = ScalarColumns::default();
        }
        self.push_tick(r);
    }

    fn gains_changed(&mut self, t_ns: i64, gains: &Gains, why: &str) {
        self.flush_columns();
        self.rec
            .set_time(TIMELINE, rerun::TimeCell::from_duration_nanos(t_ns));
        let mut text = format!("gains ({why}):");
        for (l, i, v) in gains.iter() {
            let r = self.rec.log(schema::gain(l, i), &rerun::Scalars::single(v));
            self.note(r);
            text.push_str(&format!(" K{l}{i}={v:.6}"));
        }
        // Through `event`, so that it cannot hide another event at the same instant.
        self.event(t_ns, Level::Info, &text);
    }

    fn finish(&mut self) {
        self.flush_columns();
        let r = self.rec.flush_blocking();
        self.note(r);
    }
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

/// The per-tick entities of a flight through the link, beyond those of the ideal runs.
pub fn drone_extras(t: &DroneTick) -> Vec<(&'static str, f64)> {
    use schema::*;
    let mut extra: Vec<(&'static str, f64)> = vec![
        (INPUTS_ROLL.path, t.sent.roll as f64),
        (INPUTS_PITCH.path, t.sent.pitch as f64),
        (INPUTS_YAW_RATE.path, t.sent.yaw as f64),
        (INPUTS_VZ.path, t.sent.gaz as f64),
        (NAVDATA_BATTERY.path, t.battery_percent),
        (NAVDATA_ALTITUDE.path, t.altitude_m),
        (NAVDATA_STATE.path, t.state_bits as f64),
        (LINK_RATE_HZ.path, t.health.rate_hz),
        (LINK_LOSS.path, t.health.loss),
        (LINK_AGE_MS.path, t.health.age_ms),
        (LINK_DROPPED.path, t.health.dropped as f64),
        (UNCONTROLLED_Y.path, t.uncontrolled.y),
        (UNCONTROLLED_PHI.path, t.uncontrolled.phi),
        (UNCONTROLLED_PSI.path, t.uncontrolled.psi),
    ];
    if let Some((x, z, theta)) = t.truth {
        extra.extend([
            (TRUTH_X.path, x),
            (TRUTH_Z.path, z),
            (TRUTH_THETA.path, theta),
        ]);
    }
    extra
}

/// Records a flight through the link: metrics of the estimate and of the truth, and the telemetry of the
/// ideal runs plus the real inputs sent, navdata, link health, the uncontrolled variables and the truth.
pub struct DroneRecorder {
    /// Metrics from the estimated pose (what the recording's `pose/*` holds).
    pub metrics: MetricsAccumulator,
    /// Metrics from the true pose, where the emulator runs in the same process.
    pub truth_metrics: MetricsAccumulator,
    /// The recording, if any.
    pub telemetry: Option<Telemetry>,
    /// Every event, with its mission time, s.
    pub events: Vec<(f64, FlightEvent)>,
    /// The link's time of each of [`Self::events`] (since the flight began).
    pub event_link_times: Vec<std::time::Duration>,
    /// Every tick, if kept (tests).
    pub ticks: Option<Vec<DroneTick>>,
}

impl DroneRecorder {
    /// A recorder with the mission's settle time.
    pub fn new(settle_time_s: f64, telemetry: Option<Telemetry>) -> Self {
        Self {
            metrics: MetricsAccumulator::new(settle_time_s),
            truth_metrics: MetricsAccumulator::new(settle_time_s),
            telemetry,
            events: Vec::new(),
            event_link_times: Vec::new(),
            ticks: None,
        }
    }

    /// Flushes the recording.
    pub fn finish(&mut self) {
        if let Some(t) = &mut self.telemetry {
            t.finish();
        }
    }
}

impl DroneObserver for DroneRecorder {
    fn tick(&mut self, t: &DroneTick) {
        let r = &t.record;
        self.metrics.add(MetricSample::from_tick(r));
        if let Some((x, z, theta)) = t.truth {
            let mut s = MetricSample::from_tick(r);
            (s.x, s.z, s.theta) = (x, z, theta);
            self.truth_metrics.add(s);
        }
        if let Some(tel) = &mut self.telemetry {
            let extra = drone_extras(t);
            tel.tick_with(r, &extra);
        }
        if let Some(ticks) = &mut self.ticks {
            ticks.push(*t);
        }
    }

    fn event(&mut self, now: std::time::Duration, t_s: f64, event: &FlightEvent) {
        if let Some(tel) = &mut self.telemetry {
            tel.event((t_s * 1e9) as i64, event.level(), &event.to_string());
        }
        self.events.push((t_s, event.clone()));
        self.event_link_times.push(now);
    }
}

/// Records the emulated drone's own true state (`sim-drone --save`), at 200 Hz on the `time` timeline
/// (seconds since the emulator started).
pub struct TruthRecorder {
    rec: Option<RecordingStream>,
    columns: ScalarColumns,
    last_ns: i64,
}

impl TruthRecorder {
    const NAMES: [&'static str; 7] = [
        schema::TRUTH_X.path,
        schema::TRUTH_Z.path,
        schema::TRUTH_THETA.path,
        schema::UNCONTROLLED_Y.path,
        schema::UNCONTROLLED_PHI.path,
        schema::UNCONTROLLED_PSI.path,
        schema::NAVDATA_BATTERY.path,
    ];

    /// A recorder to `rec` (or none).
    pub fn new(rec: Option<RecordingStream>) -> Self {
        Self {
            rec,
            columns: ScalarColumns::new(Self::NAMES),
            last_ns: i64::MIN,
        }
    }

    /// After a physics step at `t`.
    pub fn step(&mut self, t: std::time::Duration, d: &crate::sim::ardrone::EmulatedDrone) {
        let t_ns = t.as_nanos() as i64;
        if self.rec.is_none() || t_ns.saturating_sub(self.last_ns) < 5_000_000 {
            return;
        }
        self.last_ns = t_ns;
        let tr = d.truth();
        let v = [
            tr.pos[0],
            tr.pos[2],
            tr.theta,
            tr.pos[1],
            tr.phi,
            tr.psi,
            d.battery_percent(),
        ];
        self.columns.push(t_ns, v);
        if self.columns.len() >= 200 {
            self.flush();
        }
    }

    fn flush(&mut self) {
        if let Some(rec) = &self.rec {
            // The emulator's own record: an error here must not stop it serving the drone.
            let _ = self.columns.flush(rec);
        }
    }

    /// Flushes and closes the recording.
    pub fn finish(&mut self) {
        self.flush();
        if let Some(rec) = &self.rec {
            let _ = rec.flush_blocking();
        }
    }
}
