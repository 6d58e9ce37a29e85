//! The recording of one flight ([`Telemetry`]): the ticks as columns, the pose's transforms, the trail in
//! minute segments, the XZ plane's snapshots, events and gains; `writer/link.rs` adds what a flight through the link
//! records (navdata samples, the commands sent, manual inputs).
//!
//! Samples are buffered and sent as columns (`send_columns`) every [`Telemetry::FLUSH_TICKS`] ticks:
//! one sample per control tick without one log call per scalar.

use rerun::RecordingStream;

mod link;
mod video;
pub use link::{COMMAND_ENTITIES, SAMPLE_ENTITIES};
pub use video::camera_entity;

use super::blueprint::{self, Layout};
use super::columns::{SCALARS, SPATIAL_SCALARS, ScalarColumns, Stamp, time_columns};
use super::digest::Digest;
use super::schema;
use super::{DRONE_SIZE_M, TIMELINE, TelemetryError, info, rr};
use crate::control::Gains;
use crate::mission::Mission;
use crate::model;
use crate::record::{FlightObserver, Level, TickRecord};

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
    if mission.switching.is_some() {
        log_xy_static(rec, mission)?;
    }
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

/// A 3-D mission's top view (x right, y up: logged as (x, -y)), the set-points as their acceptance circles.
fn log_xy_static(rec: &RecordingStream, mission: &Mission) -> Result<(), TelemetryError> {
    let top: Vec<[f32; 2]> = mission
        .path_3d(0.05)
        .into_iter()
        .map(|(x, y, _)| [x as f32, -y as f32])
        .collect();
    rec.log_static(
        schema::XY_REFERENCE,
        &rerun::LineStrips2D::new([top])
            .with_colors([0x8888FFFF])
            .with_radii([0.01]),
    )
    .map_err(rr)?;
    let top_wps: Vec<[f32; 2]> = mission
        .waypoints
        .iter()
        .zip(mission.waypoints_y.iter())
        .map(|(&(x, _), &y)| [x as f32, -y as f32])
        .collect();
    rec.log_static(
        schema::XY_WAYPOINTS,
        &rerun::Points2D::new(top_wps)
            .with_colors([0xFFAA0080])
            .with_radii([mission.acceptance_radius_m() as f32]),
    )
    .map_err(rr)?;
    Ok(())
}

/// A [`FlightObserver`] that records a flight to Rerun.
pub struct Telemetry {
    rec: RecordingStream,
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
    /// The ticks whose pose is drawn ([`Self::POSE_EVERY`]): their times and link times.
    pose_ns: Vec<i64>,
    pose_link_ns: Vec<i64>,
    translations: Vec<[f32; 3]>,
    rotations: Vec<f32>,
    /// The body's attitude in 3-D (heading, pitch, roll) as quaternions `[x, y, z, w]`.
    attitudes: Vec<[f32; 4]>,
    /// The mode last logged to `guidance/mode`.
    last_mode: Option<crate::guidance::Mode>,
    /// Whether the 3-D signals ([`SPATIAL_SCALARS`]) are recorded.
    spatial: bool,
    /// Whether the mission is 3-D (its mode, its top-view trail).
    three_d: bool,
    trail: Vec<[f32; 3]>,
    trail_minute: u64,
    trail_segment_ticks: u64,
    last_event_ns: Option<i64>,
    trail_points: u64,
    trail_rows: Vec<(Stamp, u64, Vec<[f32; 3]>)>,
    extra: ScalarColumns,
    flush_ticks: usize,
    /// Whether each event is sent at once ([`Self::flushing_each_event`]).
    flush_each_event: bool,
    /// The camera entities written so far.
    video: video::VideoEntities,
    ticks: u64,
    /// The stream entity of the last row recorded, [`schema::TICKS`] or [`schema::PACKETS`]: where one stops
    /// and the other begins, the one that stops gets a `Clear`, so that the viewer breaks its line there
    /// instead of joining the take-off's last packet to the landing's first across the mission.
    last_stream: Option<&'static str>,
    /// Last error from the SDK, if any (telemetry never stops a flight).
    pub last_error: Option<String>,
    /// What `recording/end` will say ([`schema::END_ENDED`] unless told otherwise).
    end: Option<String>,
    /// The digest of the texts and of the ticks sent so far (the buffers' own lanes hold the rest).
    digest: Digest,
}

impl Telemetry {
    /// Ticks buffered before they are sent as columns, for flights that run as fast as the machine allows
    /// (10 s of flight per chunk: few large chunks keep recording cheap).
    pub const FLUSH_TICKS: usize = 2000;
    /// Ticks buffered for flights in real time (0.2 s: the viewer stays live).
    pub const LIVE_FLUSH_TICKS: usize = 40;
    /// One row of the trail (the current minute's segment so far) every this many ticks.
    pub const TRAIL_ROW_EVERY: u64 = 200;
    /// The drawn vehicle's transform every this many ticks (25 Hz at 200 Hz: smooth to the eye; the
    /// signals keep every tick).
    pub const POSE_EVERY: u64 = 8;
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
        // The camera views beside the XZ plane where the flight reads the drone's camera: the one the mission's
        // `[drone]` asks for first.
        let camera = matches!(
            info.model,
            info::ModelInfo::Udp {
                video_port: Some(_),
                ..
            } | info::ModelInfo::Window { video: true, .. }
        )
        .then(|| mission.drone.camera.unwrap_or_default());
        blueprint::send(
            &rec,
            layout,
            mission.switching.is_some(),
            camera,
            mission.control.law,
        )?;
        // The 3-D signals: a 3-D mission's, and every flight's through the link (y and psi measured).
        let spatial = mission.switching.is_some() || layout != Layout::Ideal;
        let info_text = info.to_toml().map_err(TelemetryError::Rerun)?;
        let mut digest = Digest::default();
        digest.add_text(schema::RECORDING_INFO, &info_text);
        digest.add_text(schema::MISSION_TEXT, &mission.source);
        rec.log_static(schema::RECORDING_INFO, &rerun::TextDocument::new(info_text))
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
            .path_3d(0.05)
            .into_iter()
            .map(|(x, y, z)| [x as f32, y as f32, z as f32])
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
            .zip(mission.waypoints_y.iter().chain(std::iter::repeat(&0.0)))
            .map(|(&(x, z), &y)| [x as f32, y as f32, z as f32])
            .collect();
        rec.log_static(
            schema::WORLD_WAYPOINTS,
            &rerun::Points3D::new(wps)
                .with_colors([0xFFAA00FF])
                // A 3-D mission's points drawn as their acceptance spheres.
                .with_radii([if mission.switching.is_some() {
                    mission.acceptance_radius_m() as f32
                } else {
                    0.05
                }]),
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
            schema::MISSION_ACCEPTANCE_RADIUS_M.path,
            &rerun::Scalars::single(mission.acceptance_radius_m()),
        )
        .map_err(rr)?;
        rec.log_static(
            schema::MISSION_FILE,
            &rerun::TextDocument::new(mission.path.display().to_string()),
        )
        .map_err(rr)?;
        // On disk before the first tick: a recording cut off later (a crash, a kill, a full disk) still
        // says what it holds, and `check` can tell it is incomplete.
        match rec.flush_with_timeout(std::time::Duration::from_secs(5)) {
            Ok(()) | Err(rerun::sink::SinkFlushError::Timeout) => {}
            Err(e) => return Err(rr(e)),
        }
        Ok(Self {
            rec,
            samples: ScalarColumns::on(schema::LINK_TIMELINE, SAMPLE_ENTITIES.map(|e| e.path))
                .into_stream(schema::PACKETS),
            commands: ScalarColumns::on(schema::LINK_TIMELINE, COMMAND_ENTITIES.map(|e| e.path))
                .into_stream(schema::COMMANDS),
            last_command: Default::default(),
            last_command_ns: None,
            next_snapshot_ns: 0,
            scalars: ScalarColumns::new(
                SCALARS
                    .iter()
                    .chain(if spatial { SPATIAL_SCALARS } else { &[] })
                    .map(|(e, _)| e.path)
                    .chain([schema::ENERGY_ENERGY_WH.path]),
            )
            .into_stream(schema::TICKS)
            .digested(),
            digest,
            spatial,
            three_d: mission.switching.is_some(),
            energy_j: 0.0,
            last_power: None,
            pose_ns: Vec::new(),
            pose_link_ns: Vec::new(),
            translations: Vec::with_capacity(Self::FLUSH_TICKS),
            rotations: Vec::with_capacity(Self::FLUSH_TICKS),
            attitudes: Vec::with_capacity(Self::FLUSH_TICKS),
            last_mode: None,
            trail: Vec::new(),
            trail_minute: 0,
            trail_segment_ticks: Self::TRAIL_SEGMENT_TICKS,
            last_event_ns: None,
            trail_points: 0,
            trail_rows: Vec::new(),
            extra: ScalarColumns::default(),
            flush_ticks: Self::FLUSH_TICKS,
            flush_each_event: false,
            video: video::VideoEntities::default(),
            ticks: 0,
            last_stream: None,
            last_error: None,
            end: None,
        })
    }

    /// Sets the ticks of one trail segment ([`Self::TRAIL_SEGMENT_TICKS`] by default; `u64::MAX` logs the
    /// whole path so far every second on one entity, as recordings did before the trail was segmented).
    pub fn with_trail_segment_ticks(mut self, ticks: u64) -> Self {
        self.trail_segment_ticks = ticks.max(Self::TRAIL_ROW_EVERY);
        self
    }

    /// Sets how many ticks are buffered before they are sent (fewer than [`Self::FLUSH_TICKS`]: a flight in
    /// real time, whose events are sent as they happen, see [`Self::flushing_each_event`]).
    pub fn with_flush_ticks(mut self, ticks: usize) -> Self {
        self.flush_ticks = ticks.max(1);
        self.flush_each_event |= self.flush_ticks < Self::FLUSH_TICKS;
        self
    }

    /// Sends each event as it is recorded, not with the next ticks: a flight in real time (its record on
    /// disk, or in the viewer, when something happens, whatever comes after).
    pub fn flushing_each_event(mut self) -> Self {
        self.flush_each_event = true;
        self
    }

    /// Trail points sent so far, over all rows (each row repeats its segment so far).
    pub fn trail_points_sent(&self) -> u64 {
        self.trail_points
    }

    /// Says how the flight ended, for `recording/end` (written by [`FlightObserver::finish`]):
    /// [`schema::END_COMPLETE`], "failed: ...", "stopped by the operator at ...".
    pub fn set_end(&mut self, how: impl Into<String>) {
        self.end = Some(how.into());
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

    /// Sends the buffered ticks as columns, and what was logged row by row since the last flush as
    /// chunks (a file-only stream batches on nothing else: [`super::FILE_BATCHING`]).
    pub fn flush_columns(&mut self) {
        self.send_columns();
        let r = self.rec.flush_async();
        self.note(r);
    }

    fn send_columns(&mut self) {
        let r = self.samples.flush(&self.rec);
        self.note(r);
        let r = self.commands.flush(&self.rec);
        self.note(r);
        if self.scalars.is_empty() {
            return;
        }
        let r = self.send_ticks();
        self.note(r);
        let times = std::mem::take(&mut self.pose_ns);
        let link = std::mem::take(&mut self.pose_link_ns);
        let translations = std::mem::take(&mut self.translations);
        let rotations = std::mem::take(&mut self.rotations);
        let attitudes = std::mem::take(&mut self.attitudes);
        if !times.is_empty() {
            let poses = translations.iter().zip(&rotations);
            let r = self.send_world_poses(&times, &link, &translations, &attitudes);
            self.note(r);
            // The XZ plane (x right, z up: the 2-D view's y is -z), the body pitched by theta about the
            // view's axis out of the screen.
            let r = self.send_poses(
                schema::XZ_DRONE,
                &times,
                &link,
                poses.map(|(&[x, _, z], &th)| ([x, -z, 0.0], th)),
                [0.0, 0.0, 1.0],
            );
            self.note(r);
        }
        // The trail: one row per second, each the current minute's segment so far, on that minute's entity.
        for (stamp, minute, strip) in std::mem::take(&mut self.trail_rows) {
            self.trail_points += strip.len() as u64;
            self.set_stamp(stamp);
            let flat: Vec<[f32; 2]> = strip.iter().map(|&[x, _, z]| [x, -z]).collect();
            let top: Vec<[f32; 2]> = strip.iter().map(|&[x, y, _]| [x, -y]).collect();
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
            if self.three_d {
                let r = self.rec.log(
                    schema::xy_trail_segment(minute),
                    &rerun::LineStrips2D::new([top])
                        .with_colors([0x30C050FF])
                        .with_radii([0.01]),
                );
                self.note(r);
            }
        }
    }

    /// The buffered ticks' signals as one chunk of [`schema::TICKS`]: the flight's scalars and the extras
    /// of the same ticks side by side, sharing their row ids and times.
    fn send_ticks(&mut self) -> Result<(), String> {
        let (times, link, mut cols) = self.scalars.take_components()?;
        if self.extra.len() == times.len() {
            cols.extend(self.extra.take_components()?.2);
        } else {
            self.extra.flush(&self.rec)?;
        }
        self.rec
            .send_columns(schema::TICKS, time_columns(TIMELINE, &times, &link), cols)
            .map_err(|e| e.to_string())
    }

    /// The drone in the 3-D world: a translation and its attitude per tick.
    fn send_world_poses(
        &self,
        times: &[i64],
        link: &[i64],
        translations: &[[f32; 3]],
        attitudes: &[[f32; 4]],
    ) -> Result<(), String> {
        let cols = rerun::Transform3D::default()
            .with_many_translation(translations.iter().copied())
            .with_many_quaternion(attitudes.iter().map(|q| {
                rerun::components::RotationQuat(rerun::datatypes::Quaternion::from_xyzw(*q))
            }))
            .columns_of_unit_batches()
            .map_err(|e| e.to_string())?;
        self.rec
            .send_columns(
                schema::WORLD_DRONE,
                time_columns(TIMELINE, times, link),
                cols,
            )
            .map_err(|e| e.to_string())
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
            self.take_lanes();
            self.extra = ScalarColumns::new(extra.iter().map(|(n, _)| *n))
                .into_stream(schema::TICKS)
                .digested();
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
        if self.flush_each_event {
            // In real time, an event is on disk (or in the viewer) when it happens, not at the next flush.
            let r = self.rec.flush_async();
            self.note(r);
        }
    }

    /// Notes that `stream` records next, from `stamp` on: if the other stream recorded last, its rows are
    /// sent and it is cleared at `stamp` (a discontinuity in its plots; readers skip the `Clear`).
    fn switch_stream(&mut self, stream: &'static str, stamp: Stamp) {
        match self.last_stream.replace(stream) {
            Some(last) if last != stream => {
                self.flush_columns();
                self.set_stamp(stamp);
                let r = self.rec.log(last, &rerun::Clear::flat());
                self.note(r);
            }
            _ => {}
        }
    }

    fn push_tick(&mut self, r: &TickRecord, link_ns: Option<i64>) {
        if let Some((t, p)) = self.last_power
            && r.t_ns > t
        {
            self.energy_j += p * (r.t_ns - t) as f64 * 1e-9;
        }
        self.last_power = Some((r.t_ns, r.power_w));
        let energy_wh = self.energy_j / 3600.0;
        let values = SCALARS
            .iter()
            .chain(if self.spatial { SPATIAL_SCALARS } else { &[] })
            .map(|(_, f)| f(r))
            .chain(std::iter::once(energy_wh));
        match link_ns {
            Some(l) => self.scalars.push_linked(r.t_ns, l, values),
            None => self.scalars.push(r.t_ns, values),
        }
        let stamp = Stamp {
            time_ns: Some(r.t_ns),
            link_ns,
        };
        self.switch_stream(schema::TICKS, stamp);
        if self.three_d && self.last_mode != Some(r.mode) {
            // The supervisor's mode, as text where it changes.
            self.last_mode = Some(r.mode);
            self.set_stamp(stamp);
            let res = self.rec.log(
                schema::GUIDANCE_MODE,
                &rerun::TextLog::new(r.mode.as_str()).with_level("INFO"),
            );
            self.note(res);
        }
        if r.t_ns >= self.next_snapshot_ns {
            self.snapshot(stamp, &r.state);
        }
        let (x, z, th) = (
            r.state[model::X] as f32,
            r.state[model::Z] as f32,
            r.state[model::THETA] as f32,
        );
        if self.ticks.is_multiple_of(Self::POSE_EVERY) {
            self.pose_ns.push(r.t_ns);
            self.pose_link_ns.extend(link_ns);
            let l = &r.lateral;
            self.translations.push([x, l[model::Y] as f32, z]);
            // Positive theta tilts the thrust towards +x: a right-handed rotation about +y.
            self.rotations.push(th);
            // In 3-D: turned by psi about +z, pitched by theta about the body's +y, rolled by phi (+ tilts
            // the thrust to the left: a rotation by -phi about the body's +x).
            let q = nalgebra::UnitQuaternion::from_euler_angles(
                -l[model::PHI],
                r.state[model::THETA],
                l[model::PSI],
            );
            self.attitudes
                .push([q.i as f32, q.j as f32, q.k as f32, q.w as f32]);
        }
        let minute = self.ticks / self.trail_segment_ticks;
        if minute != self.trail_minute {
            // A new segment starts where the last one ended, so that the trail has no gap.
            self.trail_minute = minute;
            let last = self.trail.last().copied();
            self.trail.clear();
            self.trail.extend(last);
        }
        if self.ticks.is_multiple_of(Self::TRAIL_EVERY) {
            self.trail.push([x, r.lateral[model::Y] as f32, z]);
        }
        if self.ticks.is_multiple_of(Self::TRAIL_ROW_EVERY) {
            self.trail_rows
                .push((stamp, self.trail_minute, self.trail.clone()));
        }
        self.ticks += 1;
        if self.scalars.len() >= self.flush_ticks {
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

impl Telemetry {
    /// The gains in force from `stamp` on (`gains/*`, and an event).
    pub fn gains_changed_at(&mut self, stamp: Stamp, gains: &Gains, why: &str, level: Level) {
        self.flush_columns();
        self.set_stamp(stamp);
        let mut text = format!("gains ({why}):");
        for (l, i, v) in gains.iter() {
            let r = self.rec.log(schema::gain(l, i), &rerun::Scalars::single(v));
            self.note(r);
            text.push_str(&format!(" K{l}{i}={v:.6}"));
        }
        // Through `event_at`, so that it cannot hide another event at the same instant.
        self.event_at(stamp, level, &text);
    }
}

impl Telemetry {
    /// Moves the buffers' digests of the rows pushed so far into the recording's.
    fn take_lanes(&mut self) {
        for (name, lane) in self
            .scalars
            .take_lanes()
            .into_iter()
            .chain(self.extra.take_lanes())
        {
            self.digest.lane(name).merge(lane);
        }
    }
}

impl FlightObserver for Telemetry {
    fn tick(&mut self, r: &TickRecord) {
        if !self.extra.names().is_empty() {
            self.flush_columns();
            self.take_lanes();
            self.extra = ScalarColumns::default();
        }
        self.push_tick(r, None);
    }

    fn gains_changed(&mut self, t_ns: i64, gains: &Gains, why: &str, level: Level) {
        self.gains_changed_at(Stamp::time(t_ns), gains, why, level);
    }

    fn event(&mut self, t_ns: i64, level: Level, text: &str) {
        Telemetry::event(self, t_ns, level, text);
    }

    fn finish(&mut self) {
        self.flush_columns();
        self.take_lanes();
        let r = self.rec.log_static(
            schema::RECORDING_DIGEST,
            &rerun::TextDocument::new(self.digest.to_toml()),
        );
        self.note(r);
        // Last, so that a recording that has it holds everything before it.
        let end = self.end.take().unwrap_or_else(|| schema::END_ENDED.into());
        let r = self
            .rec
            .log_static(schema::RECORDING_END, &rerun::TextDocument::new(end));
        self.note(r);
        let r = self.rec.flush_blocking();
        self.note(r);
    }
}
