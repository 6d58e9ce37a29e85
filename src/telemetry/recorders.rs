//! Observers of flights through the link: [`DroneRecorder`] (metrics and the recording of a link flight)
//! and [`TruthRecorder`] (the emulator's own true state, for `sim-drone --save`).

use rerun::RecordingStream;

use super::columns::{ScalarColumns, Stamp};
use super::schema;
use super::writer::Telemetry;
use crate::control::Gains;
use crate::link::client::Transmit;
use crate::link::events::FlightEvent;
use crate::link::flight::{DroneObserver, DroneTick};
use crate::metrics::{MetricSample, MetricsAccumulator};
use crate::record::{FlightObserver, Level};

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
    /// The camera's link: None before it reported, then whether it is connected.
    pub video_connected: Option<bool>,
    /// The camera's counts, as its link last reported them.
    pub video_stats: Option<crate::link::video::VideoStats>,
    /// The camera streaming, as the drone's configuration last reported it (front until it says).
    pub camera: crate::params::Camera,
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
            video_connected: None,
            video_stats: None,
            camera: crate::params::Camera::Front,
        }
    }

    /// What the camera's link reported at the link's time `now`: frames to the recording, a connection, its
    /// loss and the stream's events to its log (see [`video_line`]).
    fn video_item(
        &mut self,
        now: std::time::Duration,
        item: &crate::link::video::tcp::VideoLinkItem,
    ) {
        use crate::link::video::VideoItem;
        use crate::link::video::tcp::VideoLinkItem;
        let link_ns = now.as_nanos() as i64;
        match item {
            VideoLinkItem::Video(VideoItem::Frame(au)) => {
                if let Some(t) = self.telemetry.as_mut() {
                    t.video_frame(link_ns, self.camera.name(), au);
                }
            }
            VideoLinkItem::Stats(s) => self.video_stats = Some(*s),
            _ => {
                if let (Some((level, text)), Some(t)) = (
                    video_line(item, &mut self.video_connected),
                    self.telemetry.as_mut(),
                ) {
                    t.event_at(
                        crate::telemetry::columns::Stamp {
                            time_ns: None,
                            link_ns: Some(link_ns),
                        },
                        level,
                        &text,
                    );
                }
            }
        }
    }

    /// Scores set-points with acceptance radius `radius_m` (the mission's).
    pub fn with_acceptance_radius(mut self, radius_m: f64) -> Self {
        self.metrics = self.metrics.with_acceptance_radius(radius_m);
        self.truth_metrics = self.truth_metrics.with_acceptance_radius(radius_m);
        self
    }

    /// The metrics of mission `m` flown with `gains` ([`MetricsAccumulator::for_mission`]).
    pub fn for_mission(
        mut self,
        m: &crate::mission::Mission,
        gains: &crate::control::Gains,
    ) -> Self {
        self.metrics = MetricsAccumulator::for_mission(m, gains);
        self.truth_metrics = MetricsAccumulator::for_mission(m, gains);
        self
    }

    /// Flushes the recording.
    pub fn finish(&mut self) {
        if let Some(t) = &mut self.telemetry {
            t.finish();
        }
    }
}

impl DroneObserver for DroneRecorder {
    fn video(&mut self, now: std::time::Duration, item: &crate::link::video::tcp::VideoLinkItem) {
        self.video_item(now, item);
    }

    fn tick(&mut self, t: &DroneTick) {
        let r = &t.record;
        self.metrics.add(MetricSample::from_tick(r));
        if let Some((x, z, theta)) = t.truth {
            let mut s = MetricSample::from_tick(r);
            (s.x, s.z, s.theta) = (x, z, theta);
            // A 3-D mission's error counts y: the true one too.
            if let Some((y, _)) = t.truth_lateral {
                s.y = y;
            }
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
        if let FlightEvent::Camera {
            meaning: Some((camera, _)),
            ..
        } = event
        {
            self.camera = *camera;
        }
        if let Some(tel) = &mut self.telemetry {
            let stamp = Stamp {
                time_ns: t_s.is_finite().then(|| (t_s * 1e9).round() as i64),
                link_ns: Some(now.as_nanos() as i64),
            };
            if let FlightEvent::ProfileSwitched { name, gains, .. } = event {
                tel.gains_changed_at(stamp, gains, &format!("profile {name}"), Level::Info);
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

    fn gains_changed(
        &mut self,
        now: std::time::Duration,
        t_s: f64,
        gains: &Gains,
        why: &str,
        level: Level,
    ) {
        if let Some(tel) = &mut self.telemetry {
            let stamp = Stamp {
                time_ns: t_s.is_finite().then(|| (t_s * 1e9).round() as i64),
                link_ns: Some(now.as_nanos() as i64),
            };
            tel.gains_changed_at(stamp, gains, why, level);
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

/// The log line of a camera link's item, if it makes one: a connection, its loss (said once while the camera
/// stays unreachable: `connected` remembers), a stall, the stream's events. Frames and counts make none.
pub fn video_line(
    item: &crate::link::video::tcp::VideoLinkItem,
    connected: &mut Option<bool>,
) -> Option<(Level, String)> {
    use crate::link::video::tcp::VideoLinkItem;
    use crate::link::video::{VideoEvent, VideoItem};
    let text = match item {
        VideoLinkItem::Video(VideoItem::Frame(_)) | VideoLinkItem::Stats(_) => return None,
        VideoLinkItem::Connected => {
            *connected = Some(true);
            "video: connected to the camera".to_owned()
        }
        VideoLinkItem::Lost(why) => {
            if *connected == Some(false) {
                return None;
            }
            *connected = Some(false);
            format!("video: {why} (trying again every second)")
        }
        VideoLinkItem::Stalled => "video: no byte from the camera for 2 s".to_owned(),
        VideoLinkItem::Video(VideoItem::Event(e)) => match e {
            VideoEvent::Codec(name) => {
                format!("video: the camera sends {name}, not H.264: not shown")
            }
            VideoEvent::FirstKeyframe { dropped } => {
                format!("video: the first IDR frame, {dropped} frames before it dropped")
            }
            VideoEvent::Resolution { width, height } => format!("video: {width}x{height}"),
            VideoEvent::BadHeader(why) => format!("video: a PaVE header skipped: {why}"),
            VideoEvent::Skipped(_) => return None,
        },
    };
    let level = if matches!(item, VideoLinkItem::Connected | VideoLinkItem::Video(_)) {
        Level::Info
    } else {
        Level::Warn
    };
    Some((level, text))
}
