//! Telemetry to Rerun: every tick of a flight as scalars and 3-D entities on the `time` timeline, a
//! blueprint laid out like the paper's figures, and the gains at the start and at every change.
//!
//! Samples are buffered and sent as columns (`send_columns`) every [`Telemetry::FLUSH_TICKS`] ticks:
//! one sample per control tick without one log call per scalar.

use std::path::{Path, PathBuf};

use rerun::RecordingStream;
use rerun::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial2DView, Spatial3DView, Tabs, TextLogView,
    TimeSeriesView, Vertical,
};

use crate::control::Gains;
use crate::link::at::{self, AtCommand};
use crate::link::client::{Dest, Transmit};
use crate::link::events::FlightEvent;
use crate::link::flight::{DroneObserver, DroneTick};
use crate::metrics::{MetricSample, MetricsAccumulator};
use crate::mission::Mission;
use crate::model;
use crate::record::{FlightObserver, Level, TickRecord};

pub mod info;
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
    (schema::ENERGY_POWER_W, |r| r.power_w),
    (schema::CONTROL_ETA_Z, |r| r.control.eta_z),
    (schema::CONTROL_ETA_X, |r| r.control.eta_x),
    (schema::CONTROL_ETA_THETA, |r| r.control.eta_theta),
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

/// Which views a recording's blueprint has: those of every flight, or also those of a drone's navdata,
/// commands and link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// The ideal model: no navdata, no real inputs, no link.
    Ideal,
    /// A flight through the link (the emulator or a drone), on the link's timeline.
    Drone,
    /// The window's flights: a drone's views, on the session clock (`time`).
    Window,
}

/// The viewer layout of the paper's figures: x, z and theta each against its reference (Fig. 3(a, c)); the
/// abstract and rotor forces; the designed control signals (Fig. 3(d)); the Lyapunov functions; the XZ plane
/// flat, with the vehicle every 10 s (Fig. 3(f)), and in 3-D; the events. A drone's flight adds the real
/// inputs (Fig. 3(e)), the uncontrolled y, phi, psi (Fig. 3(b)), battery and link health, and the commands.
pub fn blueprint(layout: Layout) -> Blueprint {
    use schema::*;
    let ts = |name: &str, contents: &[Entity]| {
        ContainerLike::from(
            TimeSeriesView::new(name).with_contents(contents.iter().map(|e| e.path)),
        )
    };
    let drone = layout != Layout::Ideal;
    let mut forces = vec![
        ContainerLike::from(Tabs::new(vec![
            ts(
                "abstract forces: u (N), tau_theta (N m)",
                &[FORCES_U, FORCES_TAU_THETA],
            ),
            ts("rotor forces f1..f4 (N)", &FORCES_F),
        ])),
        ts(
            "control signals: eta (m/s^2, rad/s^2), theta_d eq. 18 and filtered (rad)",
            &[
                CONTROL_ETA_Z,
                CONTROL_ETA_X,
                CONTROL_ETA_THETA,
                REFERENCE_THETA_EQ18,
                REFERENCE_THETA,
            ],
        ),
    ];
    if drone {
        forces.push(ts(
            "real inputs sent (PCMD, normalized)",
            &[INPUTS_ROLL, INPUTS_PITCH, INPUTS_YAW_RATE, INPUTS_VZ],
        ));
    }
    forces.push(ContainerLike::from(Tabs::new(vec![
        ContainerLike::from(
            TimeSeriesView::new("Lyapunov functions").with_contents([LYAPUNOV_ALL]),
        ),
        ts("electrical power (W)", &[ENERGY_POWER_W]),
        ts("energy drawn (Wh)", &[ENERGY_ENERGY_WH]),
    ])));
    let plane = ContainerLike::from(Tabs::new(vec![
        ContainerLike::from(Spatial2DView::new("XZ plane (x right, z up)").with_origin(XZ)),
        ContainerLike::from(Spatial3DView::new("XZ plane, 3-D").with_origin(WORLD)),
    ]));
    let mut right = vec![plane];
    if drone {
        right.push(ts(
            "uncontrolled y (m), phi, psi (rad)",
            &[UNCONTROLLED_Y, UNCONTROLLED_PHI, UNCONTROLLED_PSI],
        ));
        right.push(ContainerLike::from(Tabs::new(vec![
            ts("battery (%)", &[NAVDATA_BATTERY]),
            ts(
                "link: navdata rate (Hz), loss, age (ms)",
                &[LINK_RATE_HZ, LINK_LOSS, LINK_AGE_MS],
            ),
            ts(
                "PCMD sent (flag, values)",
                &[
                    COMMANDS_FLAG,
                    COMMANDS_ROLL,
                    COMMANDS_PITCH,
                    COMMANDS_GAZ,
                    COMMANDS_YAW,
                ],
            ),
        ])));
    }
    let log = if drone {
        TextLogView::new("events and commands").with_contents([EVENTS, COMMANDS_AT])
    } else {
        TextLogView::new("events").with_contents([EVENTS])
    };
    right.push(ContainerLike::from(log));
    let timeline = if layout == Layout::Drone {
        LINK_TIMELINE
    } else {
        TIMELINE
    };
    Blueprint::new(Horizontal::new(vec![
        ContainerLike::from(Vertical::new(vec![
            ts("x (m)", &[POSE_X, REFERENCE_X]),
            ts("z (m)", &[POSE_Z, REFERENCE_Z]),
            ts("theta (rad)", &[POSE_THETA, REFERENCE_THETA]),
        ])),
        ContainerLike::from(Vertical::new(forces)),
        ContainerLike::from(Vertical::new(right)),
    ]))
    // Following the latest data: a saved flight opens at its end, with the whole path and every snapshot,
    // and a live stream keeps up.
    .with_time_panel(
        rerun::blueprint::TimePanel::new()
            .with_timeline(timeline)
            .with_play_state(rerun::blueprint::components::PlayState::Following),
    )
}

/// The static part of the XZ plane: the planned path, the set-points and the vehicle's shape.
fn log_xz_static(rec: &RecordingStream, mission: &Mission) -> Result<(), TelemetryError> {
    let flat = |(x, z): (f64, f64)| [x as f32, -z as f32];
    let path: Vec<[f32; 2]> = mission.path(0.05).into_iter().map(flat).collect();
    rec.log_static(
        schema::XZ_REFERENCE,
        &rerun::LineStrips2D::new([path])
            .with_colors([0x8888FFFF])
            .with_radii([0.01]),
    )
    .map_err(rr)?;
    let wps: Vec<[f32; 2]> = mission.waypoints.iter().copied().map(flat).collect();
    rec.log_static(
        schema::XZ_WAYPOINTS,
        &rerun::Points2D::new(wps)
            .with_colors([0xFFAA00FF])
            .with_radii([0.05]),
    )
    .map_err(rr)?;
    let half = DRONE_SIZE_M[0] / 2.0;
    rec.log_static(
        schema::XZ_DRONE,
        &rerun::LineStrips2D::new([
            vec![[-half, 0.0], [half, 0.0]],
            vec![[0.0, 0.0], [0.0, -0.25]],
        ])
        .with_colors([0x30C050FF, 0xE04040FF])
        .with_radii([0.025, 0.012]),
    )
    .map_err(rr)?;
    Ok(())
}

/// Scalars buffered tick by tick and sent to Rerun as columns: one chunk per entity per flush, which keeps
/// recording cheap (logging row by row costs about a hundred times more).
#[derive(Debug, Clone, Default)]
pub struct ScalarColumns {
    names: Vec<&'static str>,
    /// The timeline of `times_ns` ([`TIMELINE`] unless set).
    timeline: Option<&'static str>,
    times_ns: Vec<i64>,
    /// The link's time of each row, where rows are on both timelines.
    link_ns: Vec<i64>,
    values: Vec<Vec<f64>>,
}

impl ScalarColumns {
    /// Columns for these entities, on the `time` timeline.
    pub fn new(names: impl IntoIterator<Item = &'static str>) -> Self {
        let names: Vec<_> = names.into_iter().collect();
        Self {
            values: vec![Vec::new(); names.len()],
            names,
            timeline: None,
            times_ns: Vec::new(),
            link_ns: Vec::new(),
        }
    }

    /// Columns for these entities on another timeline.
    pub fn on(timeline: &'static str, names: impl IntoIterator<Item = &'static str>) -> Self {
        Self {
            timeline: Some(timeline),
            ..Self::new(names)
        }
    }

    /// One row at `t_ns` that is also at the link's time `link_ns` (on [`schema::LINK_TIMELINE`]).
    pub fn push_linked(&mut self, t_ns: i64, link_ns: i64, values: impl IntoIterator<Item = f64>) {
        self.link_ns.push(link_ns);
        self.push(t_ns, values);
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
        let link = std::mem::take(&mut self.link_ns);
        let timeline = self.timeline.unwrap_or(TIMELINE);
        let mut result = Ok(());
        for (name, col) in self.names.iter().zip(&mut self.values) {
            let values = std::mem::take(col);
            let r = rerun::Scalars::new(values)
                .columns_of_unit_batches()
                .map_err(|e| e.to_string())
                .and_then(|cols| {
                    rec.send_columns(*name, time_columns(timeline, &times, &link), cols)
                        .map_err(|e| e.to_string())
                });
            if r.is_err() {
                result = r;
            }
        }
        result
    }
}

/// The time columns of rows at `times` on `timeline`, and at `link` on the link's timeline where every row
/// has one.
fn time_columns(timeline: &'static str, times: &[i64], link: &[i64]) -> Vec<rerun::TimeColumn> {
    let mut cols = vec![rerun::TimeColumn::new_duration_nanos(
        timeline,
        times.iter().copied(),
    )];
    if !link.is_empty() && link.len() == times.len() {
        cols.push(rerun::TimeColumn::new_duration_nanos(
            schema::LINK_TIMELINE,
            link.iter().copied(),
        ));
    }
    cols
}

/// When something is recorded: on the mission's `time`, on the link's `link_time`, or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stamp {
    /// Mission time, ns (the window: its session clock).
    pub time_ns: Option<i64>,
    /// The link's time since the flight began, ns.
    pub link_ns: Option<i64>,
}

impl Stamp {
    /// On the `time` timeline only.
    pub fn time(t_ns: i64) -> Self {
        Self {
            time_ns: Some(t_ns),
            link_ns: None,
        }
    }

    /// On the link's timeline only.
    pub fn link(now: std::time::Duration) -> Self {
        Self {
            time_ns: None,
            link_ns: Some(now.as_nanos() as i64),
        }
    }
}

/// A [`FlightObserver`] that records a flight to Rerun.
pub struct Telemetry {
    rec: RecordingStream,
    times_ns: Vec<i64>,
    /// The link's time of each buffered tick, where the ticks have one.
    link_ns: Vec<i64>,
    /// Navdata packets outside the mission's ticks.
    samples: ScalarColumns,
    /// PCMD values sent.
    commands: ScalarColumns,
    /// The last text recorded of each kind of AT command (a repeat is not recorded again).
    last_command: std::collections::BTreeMap<&'static str, String>,
    /// When the last command text was recorded, ns.
    last_command_ns: Option<i64>,
    /// Energy drawn since the first tick, J (zero-order hold of the power between ticks).
    energy_j: f64,
    /// The last tick's time, ns, and power, W.
    last_power: Option<(i64, f64)>,
    /// Where the next snapshot of the vehicle on the XZ plane is due (one every 10 s, as in Fig. 3(f)), ns.
    next_snapshot_ns: i64,
    scalars: ScalarColumns,
    translations: Vec<[f32; 3]>,
    rotations: Vec<f32>,
    trail: Vec<[f32; 3]>,
    trail_minute: u64,
    trail_segment_ticks: u64,
    last_event_ns: Option<i64>,
    trail_points: u64,
    trail_rows: Vec<(Stamp, u64, Vec<[f32; 3]>)>,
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

    /// One snapshot of the vehicle on the XZ plane every this many seconds (Fig. 3(f)).
    pub const SNAPSHOT_EVERY_S: f64 = 10.0;

    /// Starts a recording of `mission` flown as `info` says: blueprint, what the recording carries about the
    /// flight (`recording/info`, `mission/text`), world frame, planned path, waypoints, drone body.
    pub fn new(
        rec: RecordingStream,
        mission: &Mission,
        info: &info::FlightInfo,
    ) -> Result<Self, TelemetryError> {
        let layout = match info.model {
            info::ModelInfo::Ideal => Layout::Ideal,
            info::ModelInfo::Window { .. } => Layout::Window,
            _ => Layout::Drone,
        };
        rec.send_blueprint_opts(&rerun::blueprint::BlueprintOpts {
            blueprint: blueprint(layout),
            activation: Default::default(),
        })
        .map_err(rr)?;
        rec.log_static(
            schema::RECORDING_INFO,
            &rerun::TextDocument::new(info.to_toml().map_err(TelemetryError::Rerun)?),
        )
        .map_err(rr)?;
        rec.log_static(
            schema::MISSION_TEXT,
            &rerun::TextDocument::new(mission.source.clone()),
        )
        .map_err(rr)?;
        log_xz_static(&rec, mission)?;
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
            link_ns: Vec::new(),
            samples: ScalarColumns::on(schema::LINK_TIMELINE, SAMPLE_ENTITIES.map(|e| e.path)),
            commands: ScalarColumns::on(schema::LINK_TIMELINE, COMMAND_ENTITIES.map(|e| e.path)),
            last_command: Default::default(),
            last_command_ns: None,
            next_snapshot_ns: 0,
            scalars: ScalarColumns::new(
                SCALARS
                    .iter()
                    .map(|(e, _)| e.path)
                    .chain([schema::ENERGY_ENERGY_WH.path]),
            ),
            energy_j: 0.0,
            last_power: None,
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
        let r = self.samples.flush(&self.rec);
        self.note(r);
        let r = self.commands.flush(&self.rec);
        self.note(r);
        if self.times_ns.is_empty() {
            return;
        }
        let r = self.scalars.flush(&self.rec);
        self.note(r);
        let r = self.extra.flush(&self.rec);
        self.note(r);
        let times = std::mem::take(&mut self.times_ns);
        let link = std::mem::take(&mut self.link_ns);
        let translations = std::mem::take(&mut self.translations);
        let rotations = std::mem::take(&mut self.rotations);
        let poses = translations.iter().zip(&rotations);
        let r = self.send_poses(
            schema::WORLD_DRONE,
            &times,
            &link,
            poses.clone().map(|(&p, &th)| (p, th)),
            [0.0, 1.0, 0.0],
        );
        self.note(r);
        // The XZ plane (x right, z up: the 2-D view's y is -z), the body pitched by theta about the view's
        // axis out of the screen.
        let r = self.send_poses(
            schema::XZ_DRONE,
            &times,
            &link,
            poses.map(|(&[x, _, z], &th)| ([x, -z, 0.0], th)),
            [0.0, 0.0, 1.0],
        );
        self.note(r);
        // The trail: one row per second, each the current minute's segment so far, on that minute's entity.
        for (stamp, minute, strip) in std::mem::take(&mut self.trail_rows) {
            self.trail_points += strip.len() as u64;
            self.set_stamp(stamp);
            let flat: Vec<[f32; 2]> = strip.iter().map(|&[x, _, z]| [x, -z]).collect();
            let r = self.rec.log(
                schema::trail_segment(minute),
                &rerun::LineStrips3D::new([strip])
                    .with_colors([0x30C050FF])
                    .with_radii([0.008]),
            );
            self.note(r);
            let r = self.rec.log(
                schema::xz_trail_segment(minute),
                &rerun::LineStrips2D::new([flat])
                    .with_colors([0x30C050FF])
                    .with_radii([0.01]),
            );
            self.note(r);
        }
    }

    /// A transform per tick: a translation and a rotation by theta about `axis`.
    fn send_poses(
        &self,
        entity: &str,
        times: &[i64],
        link: &[i64],
        poses: impl Iterator<Item = ([f32; 3], f32)>,
        axis: [f32; 3],
    ) -> Result<(), String> {
        let (translations, rotations): (Vec<[f32; 3]>, Vec<rerun::RotationAxisAngle>) = poses
            .map(|(p, th)| {
                (
                    p,
                    rerun::RotationAxisAngle::new(axis, rerun::Angle::from_radians(th)),
                )
            })
            .unzip();
        let cols = rerun::Transform3D::default()
            .with_many_translation(translations)
            .with_many_rotation_axis_angle(rotations)
            .columns_of_unit_batches()
            .map_err(|e| e.to_string())?;
        self.rec
            .send_columns(entity, time_columns(TIMELINE, times, link), cols)
            .map_err(|e| e.to_string())
    }

    /// Sets the stream's time to `stamp` (and clears the timelines it does not name).
    fn set_stamp(&self, stamp: Stamp) {
        self.rec.reset_time();
        if let Some(t) = stamp.time_ns {
            self.rec
                .set_time(TIMELINE, rerun::TimeCell::from_duration_nanos(t));
        }
        if let Some(t) = stamp.link_ns {
            self.rec.set_time(
                schema::LINK_TIMELINE,
                rerun::TimeCell::from_duration_nanos(t),
            );
        }
    }
}

impl Telemetry {
    /// One tick with extra scalars (the same names, in the same order, at every tick).
    pub fn tick_with(&mut self, r: &TickRecord, extra: &[(&'static str, f64)]) {
        self.tick_linked(r, extra, None);
    }

    /// One tick with extra scalars, also at the link's time `link` (on [`schema::LINK_TIMELINE`]) if given.
    pub fn tick_linked(
        &mut self,
        r: &TickRecord,
        extra: &[(&'static str, f64)],
        link: Option<std::time::Duration>,
    ) {
        if !self.extra.names().iter().eq(extra.iter().map(|(n, _)| n)) {
            self.flush_columns();
            self.extra = ScalarColumns::new(extra.iter().map(|(n, _)| *n));
        }
        let link_ns = link.map(|l| l.as_nanos() as i64);
        match link_ns {
            Some(l) => self
                .extra
                .push_linked(r.t_ns, l, extra.iter().map(|(_, v)| *v)),
            None => self.extra.push(r.t_ns, extra.iter().map(|(_, v)| *v)),
        }
        self.push_tick(r, link_ns);
    }

    /// A text event at `t_ns` on the timeline. Events at the same instant are recorded a nanosecond apart,
    /// so that each is a row of its own (a query returns one row per time).
    pub fn event(&mut self, t_ns: i64, level: Level, text: &str) {
        self.event_at(Stamp::time(t_ns), level, text);
    }

    /// A text event at `stamp` (on the link's timeline, and on the mission's once it runs).
    pub fn event_at(&mut self, mut stamp: Stamp, level: Level, text: &str) {
        // The later of the two clocks keeps the events apart.
        let key = stamp.link_ns.or(stamp.time_ns).unwrap_or(0);
        let bumped = self.last_event_ns.map_or(key, |last| key.max(last + 1));
        self.last_event_ns = Some(bumped);
        let shift = bumped - key;
        stamp.time_ns = stamp.time_ns.map(|t| t + shift);
        stamp.link_ns = stamp.link_ns.map(|t| t + shift);
        self.set_stamp(stamp);
        let r = self.rec.log(
            schema::EVENTS,
            &rerun::TextLog::new(text).with_level(level.as_str()),
        );
        self.note(r);
    }

    /// A navdata packet outside the mission's ticks, at `stamp` (its timeline: the link's, or the window's
    /// session clock on `time`).
    pub fn sample(&mut self, time_ns: Option<i64>, s: &crate::link::flight::LinkSample) {
        let values = [
            s.pose.0,
            s.pose.1,
            s.pose.2,
            s.battery_percent,
            s.altitude_m,
            s.state_bits as f64,
            s.ctrl_state,
            s.health.rate_hz,
            s.health.loss,
            // Infinite before the first packet: recorded as NaN, which a plot leaves out.
            if s.health.age_ms.is_finite() {
                s.health.age_ms
            } else {
                f64::NAN
            },
            s.health.dropped as f64,
            s.uncontrolled.y,
            s.uncontrolled.phi,
            s.uncontrolled.psi,
        ];
        let link_ns = s.at.as_nanos() as i64;
        match time_ns {
            // The window: on its session clock (`time`) only, and without the pose: on `time`, `pose/*` is the
            // control ticks' (what `check` recomputes the metrics from).
            Some(t) => {
                if self.samples.timeline.is_some() {
                    self.flush_columns();
                    self.samples = ScalarColumns::new(SAMPLE_ENTITIES[3..].iter().map(|e| e.path));
                }
                self.samples.push(t, values[3..].iter().copied());
            }
            None => self.samples.push(link_ns, values),
        }
        if self.samples.len() >= 200 {
            let r = self.samples.flush(&self.rec);
            self.note(r);
        }
    }

    /// A datagram sent at `stamp`: each PCMD's values (`commands/*`), and every other AT command as text
    /// (`commands/at`) when it differs from the last one of its kind (REF, CONFIG, CTRL, FTRIM, COMWDG, the
    /// PCMD's mode). `stamp` is the link's time (`time_ns` None) or the window's session clock.
    pub fn sent(&mut self, time_ns: Option<i64>, now: std::time::Duration, t: &Transmit) {
        let at_ns = time_ns.unwrap_or(now.as_nanos() as i64);
        let stamp = match time_ns {
            Some(t) => Stamp::time(t),
            None => Stamp::link(now),
        };
        let mut texts = Vec::new();
        match t.dest {
            Dest::Navdata => {
                if !self.last_command.contains_key("navdata") {
                    self.last_command.insert("navdata", String::new());
                    texts.push(format!(
                        "navdata port <- {:?} (wake-up)",
                        t.payload.as_slice()
                    ));
                }
            }
            Dest::At => {
                for cmd in at::decode_datagram(&t.payload).into_iter().flatten() {
                    let (_, cmd) = cmd;
                    let pcmd = match &cmd {
                        AtCommand::Pcmd(p) => Some(*p),
                        AtCommand::PcmdMag { pcmd, .. } => Some(*pcmd),
                        _ => None,
                    };
                    let text = command_text(&cmd);
                    if let Some(p) = pcmd {
                        if self.commands.timeline.is_none() != time_ns.is_some() {
                            self.flush_columns();
                            self.commands = match time_ns {
                                Some(_) => ScalarColumns::new(COMMAND_ENTITIES.map(|e| e.path)),
                                None => ScalarColumns::on(
                                    schema::LINK_TIMELINE,
                                    COMMAND_ENTITIES.map(|e| e.path),
                                ),
                            };
                        }
                        self.commands.push(
                            at_ns,
                            [
                                p.flag as f64,
                                p.roll as f64,
                                p.pitch as f64,
                                p.gaz as f64,
                                p.yaw as f64,
                            ],
                        );
                    }
                    let kind = cmd.name();
                    if self.last_command.get(kind) != Some(&text) {
                        self.last_command.insert(kind, text.clone());
                        texts.push(text);
                    }
                }
            }
        }
        for text in texts {
            // Each its own row, a nanosecond apart, as events are (a query returns one row per time).
            let key = stamp.link_ns.or(stamp.time_ns).unwrap_or(0);
            let bumped = self.last_command_ns.map_or(key, |last| key.max(last + 1));
            self.last_command_ns = Some(bumped);
            let shift = bumped - key;
            let stamp = Stamp {
                time_ns: stamp.time_ns.map(|t| t + shift),
                link_ns: stamp.link_ns.map(|t| t + shift),
            };
            self.set_stamp(stamp);
            let r = self.rec.log(
                schema::COMMANDS_AT,
                &rerun::TextLog::new(text).with_level("DEBUG"),
            );
            self.note(r);
        }
        if self.commands.len() >= 200 {
            let r = self.commands.flush(&self.rec);
            self.note(r);
        }
    }

    /// Manual control at `t_ns`: the mode (`control/mode`) and the operator's command as the PCMD values
    /// sent (`inputs/*`), recorded as they change.
    pub fn manual(&mut self, t_ns: i64, manual: bool, input: [f64; 4]) {
        self.flush_columns();
        self.set_stamp(Stamp::time(t_ns));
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

    fn push_tick(&mut self, r: &TickRecord, link_ns: Option<i64>) {
        self.times_ns.push(r.t_ns);
        if let Some((t, p)) = self.last_power
            && r.t_ns > t
        {
            self.energy_j += p * (r.t_ns - t) as f64 * 1e-9;
        }
        self.last_power = Some((r.t_ns, r.power_w));
        let energy_wh = self.energy_j / 3600.0;
        let values = SCALARS
            .iter()
            .map(|(_, f)| f(r))
            .chain(std::iter::once(energy_wh));
        match link_ns {
            Some(l) => {
                self.link_ns.push(l);
                self.scalars.push_linked(r.t_ns, l, values);
            }
            None => self.scalars.push(r.t_ns, values),
        }
        let stamp = Stamp {
            time_ns: Some(r.t_ns),
            link_ns,
        };
        if r.t_ns >= self.next_snapshot_ns {
            self.snapshot(stamp, &r.state);
        }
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
                .push((stamp, self.trail_minute, self.trail.clone()));
        }
        self.ticks += 1;
        if self.times_ns.len() >= self.flush_ticks {
            self.flush_columns();
        }
    }
}

impl Telemetry {
    /// The vehicle drawn on the XZ plane at `stamp`, as in Fig. 3(f): its body pitched by theta, with its
    /// thrust axis; it stays in view for the rest of the flight.
    fn snapshot(&mut self, stamp: Stamp, state: &model::State) {
        let k = (stamp.time_ns.unwrap_or(0) as f64 * 1e-9 / Self::SNAPSHOT_EVERY_S).round() as i64;
        self.next_snapshot_ns = ((k + 1) as f64 * Self::SNAPSHOT_EVERY_S * 1e9) as i64;
        let (x, z, th) = (state[model::X], state[model::Z], state[model::THETA]);
        let half = DRONE_SIZE_M[0] as f64 / 2.0;
        // In the view's coordinates (x, -z): the body along (cos th, sin th), the thrust along (sin th, -cos th).
        let p = |dx: f64, dz: f64| [(x + dx) as f32, -(z + dz) as f32];
        let (c, s) = (th.cos(), th.sin());
        let body = [p(-half * c, half * s), p(half * c, -half * s)];
        let thrust = [p(0.0, 0.0), p(0.25 * s, 0.25 * c)];
        self.set_stamp(stamp);
        let r = self.rec.log(
            schema::xz_snapshot(k.max(0) as u64),
            &rerun::LineStrips2D::new([body.to_vec(), thrust.to_vec()])
                .with_colors([0x404040FF, 0xE04040FF])
                .with_radii([0.02, 0.01]),
        );
        self.note(r);
    }
}

/// What a navdata packet outside the mission's ticks records, in the order [`Telemetry::sample`] gives it.
pub const SAMPLE_ENTITIES: [Entity; 14] = [
    schema::POSE_X,
    schema::POSE_Z,
    schema::POSE_THETA,
    schema::NAVDATA_BATTERY,
    schema::NAVDATA_ALTITUDE,
    schema::NAVDATA_STATE,
    schema::NAVDATA_CTRL_STATE,
    schema::LINK_RATE_HZ,
    schema::LINK_LOSS,
    schema::LINK_AGE_MS,
    schema::LINK_DROPPED,
    schema::UNCONTROLLED_Y,
    schema::UNCONTROLLED_PHI,
    schema::UNCONTROLLED_PSI,
];

/// The PCMD values of every PCMD sent.
pub const COMMAND_ENTITIES: [Entity; 5] = [
    schema::COMMANDS_FLAG,
    schema::COMMANDS_ROLL,
    schema::COMMANDS_PITCH,
    schema::COMMANDS_GAZ,
    schema::COMMANDS_YAW,
];

/// An AT command as a person reads it: the wire form without its sequence number, and what it asks.
pub fn command_text(cmd: &AtCommand) -> String {
    let wire = cmd.encode(0);
    let wire = wire.trim_end_matches('\r');
    // `AT*NAME=0,args` -> `AT*NAME=args`.
    let bare = match wire.split_once('=') {
        Some((name, rest)) => match rest.split_once(',') {
            Some((_, args)) => format!("{name}={args}"),
            None => name.to_owned(),
        },
        None => wire.to_owned(),
    };
    let gloss = match cmd {
        AtCommand::Ref { input } => match at::ref_request(*input) {
            at::RefRequest::TakeOff => "take off",
            at::RefRequest::Land => "land / stay landed",
            at::RefRequest::Emergency => "emergency (motors off, or its reset)",
        }
        .to_owned(),
        AtCommand::Pcmd(p) | AtCommand::PcmdMag { pcmd: p, .. } => {
            if p.flag & at::PCMD_PROGRESSIVE != 0 {
                "progressive: the values are flown".to_owned()
            } else {
                "hover in place: values ignored".to_owned()
            }
        }
        AtCommand::Ftrim => "flat trim".to_owned(),
        AtCommand::Config { .. } => "set a configuration key".to_owned(),
        AtCommand::ConfigIds { .. } => "configuration ids".to_owned(),
        AtCommand::Ctrl { mode: 4, .. } => "send the configuration on TCP 5559".to_owned(),
        AtCommand::Ctrl { mode: 5, .. } => "acknowledge".to_owned(),
        AtCommand::Ctrl { .. } => "control mode".to_owned(),
        AtCommand::Comwdg => "reset the watchdog".to_owned(),
        AtCommand::Calib { .. } => "calibrate".to_owned(),
    };
    if matches!(cmd, AtCommand::Pcmd(_) | AtCommand::PcmdMag { .. }) {
        // Only the mode: the values are `commands/*`.
        let name = bare.split('=').next().unwrap_or("AT*PCMD");
        return format!("{name} ({gloss})");
    }
    format!("{bare} ({gloss})")
}

impl Telemetry {
    /// The gains in force from `stamp` on (`gains/*`, and an event).
    pub fn gains_changed_at(&mut self, stamp: Stamp, gains: &Gains, why: &str) {
        self.flush_columns();
        self.set_stamp(stamp);
        let mut text = format!("gains ({why}):");
        for (l, i, v) in gains.iter() {
            let r = self.rec.log(schema::gain(l, i), &rerun::Scalars::single(v));
            self.note(r);
            text.push_str(&format!(" K{l}{i}={v:.6}"));
        }
        // Through `event_at`, so that it cannot hide another event at the same instant.
        self.event_at(stamp, Level::Info, &text);
    }
}

impl FlightObserver for Telemetry {
    fn tick(&mut self, r: &TickRecord) {
        if !self.extra.names().is_empty() {
            self.flush_columns();
            self.extra = ScalarColumns::default();
        }
        self.push_tick(r, None);
    }

    fn gains_changed(&mut self, t_ns: i64, gains: &Gains, why: &str) {
        self.gains_changed_at(Stamp::time(t_ns), gains, why);
    }

    fn event(&mut self, t_ns: i64, level: Level, text: &str) {
        Telemetry::event(self, t_ns, level, text);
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
            tel.tick_linked(r, &extra, Some(t.at));
        }
        if let Some(ticks) = &mut self.ticks {
            ticks.push(*t);
        }
    }

    fn event(&mut self, now: std::time::Duration, t_s: f64, event: &FlightEvent) {
        if let Some(tel) = &mut self.telemetry {
            let stamp = Stamp {
                time_ns: t_s.is_finite().then(|| (t_s * 1e9).round() as i64),
                link_ns: Some(now.as_nanos() as i64),
            };
            if let FlightEvent::ProfileSwitched { name, gains, .. } = event {
                tel.gains_changed_at(stamp, gains, &format!("profile {name}"));
            }
            tel.event_at(stamp, event.level(), &event.to_string());
        }
        self.events.push((t_s, event.clone()));
        self.event_link_times.push(now);
    }

    fn sample(&mut self, s: &crate::link::flight::LinkSample) {
        if let Some(tel) = &mut self.telemetry {
            tel.sample(None, s);
        }
    }

    fn gains_changed(&mut self, now: std::time::Duration, t_s: f64, gains: &Gains, why: &str) {
        if let Some(tel) = &mut self.telemetry {
            let stamp = Stamp {
                time_ns: t_s.is_finite().then(|| (t_s * 1e9).round() as i64),
                link_ns: Some(now.as_nanos() as i64),
            };
            tel.gains_changed_at(stamp, gains, why);
        }
    }

    fn sent(&mut self, now: std::time::Duration, t: &Transmit) {
        if let Some(tel) = &mut self.telemetry {
            tel.sent(None, now, t);
        }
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
