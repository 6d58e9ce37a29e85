//! The flight loop's observer: the window's session clock (one timeline through every connection) and what
//! the flight reports, passed on to the recording, the live stream and the window's log.

use std::time::Duration;

use crate::link::events::FlightEvent;
use crate::link::flight::{DroneObserver, DroneTick};
use crate::record::Level;
use crate::telemetry::{self, Telemetry};

/// The window's session clock: one timeline for the plots, the log and the recordings through several
/// connections. Each connection's link clock starts at zero; it is placed a second after the latest time of
/// the session so far, so that flights follow one another in the viewer and in the log.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct SessionClock {
    pub(super) offset: Duration,
    pub(super) last: Duration,
}

impl SessionClock {
    /// A new connection: its link time zero comes a second after the latest time seen (zero for the first).
    pub(super) fn connect(&mut self) {
        if self.last > Duration::ZERO {
            self.offset = self.last + Duration::from_secs(1);
            self.last = self.offset;
        }
    }

    /// Session time of the connection's link time `now`.
    pub(super) fn at(&mut self, now: Duration) -> Duration {
        let t = self.offset + now;
        self.last = self.last.max(t);
        t
    }

    /// Session time of link time `now`, without moving the clock.
    pub(super) fn peek(&self, now: Duration) -> Duration {
        self.offset + now
    }

    /// The latest session time, ns.
    pub(super) fn now_ns(&self) -> i64 {
        self.last.as_nanos() as i64
    }
}

/// What the loop's flight reports, passed on to the recording, the live stream and the window's log on the
/// session clock.
pub(super) struct Observer {
    /// Whether the camera is connected, as its log lines last said (a camera that cannot be reached is
    /// said once).
    pub(super) video_connected: Option<bool>,
    /// The camera streaming, as the drone's configuration last said.
    pub(super) camera: crate::params::Camera,
    pub(super) telemetry: Option<Telemetry>,
    pub(super) live: Option<Telemetry>,
    pub(super) last_tick: Option<DroneTick>,
    pub(super) events: Vec<(f64, Level, String)>,
    pub(super) clock: SessionClock,
}

impl Observer {
    /// An event of the window's own (connect, gains, disconnect) or of the flight, at link time `now`.
    pub(super) fn note(&mut self, now: Duration, level: Level, text: String) {
        let t = self.clock.at(now);
        for tel in [&mut self.telemetry, &mut self.live].into_iter().flatten() {
            tel.event_at(Self::both(t), level, &text);
        }
        self.events.push((t.as_secs_f64(), level, text));
    }
}

impl Observer {
    /// What the camera's feed handed over at link time `now`: a frame to the recording and the live stream
    /// (on `link_time`, the session clock's), news to the log.
    pub(super) fn video_item(
        &mut self,
        now: Duration,
        item: &crate::link::video::tcp::VideoLinkItem,
    ) {
        use crate::link::video::VideoItem;
        use crate::link::video::tcp::VideoLinkItem;
        if let VideoLinkItem::Video(VideoItem::Frame(au)) = item {
            let t = self.clock.peek(now).as_nanos() as i64;
            for tel in [&mut self.telemetry, &mut self.live].into_iter().flatten() {
                tel.video_frame(t, self.camera.name(), au);
            }
            return;
        }
        if let Some((level, text)) =
            crate::telemetry::recorders::video_line(item, &mut self.video_connected)
        {
            self.note(now, level, text);
        }
    }

    /// The session clock's `t` on both timelines: `time` (the ticks, what `check` measures) and `link_time`
    /// (the whole flight, from the first packet to the landing, as `fly --drone` records it).
    pub(super) fn both(t: Duration) -> telemetry::Stamp {
        telemetry::Stamp {
            time_ns: Some(t.as_nanos() as i64),
            link_ns: Some(t.as_nanos() as i64),
        }
    }
}

// The window records a whole flight as a flight through the link is recorded, on the session clock: the
// packets (pose included) and commands on `link_time`, the control ticks on it and on `time`.
impl DroneObserver for Observer {
    fn sample(&mut self, s: &crate::link::flight::LinkSample) {
        let at = self.clock.at(s.at);
        for tel in [&mut self.telemetry, &mut self.live].into_iter().flatten() {
            tel.sample(None, &crate::link::flight::LinkSample { at, ..*s });
        }
    }

    fn sent(&mut self, now: Duration, t: &crate::link::client::Transmit) {
        let at = self.clock.at(now);
        for tel in [&mut self.telemetry, &mut self.live].into_iter().flatten() {
            tel.sent(None, at, t);
        }
    }

    fn tick(&mut self, t: &DroneTick) {
        let extra = telemetry::drone_extras(t);
        let mut record = t.record;
        let at = self.clock.at(t.at);
        record.t_ns = at.as_nanos() as i64;
        for tel in [&mut self.telemetry, &mut self.live].into_iter().flatten() {
            tel.tick_linked(&record, &extra, Some(at));
        }
        self.last_tick = Some(*t);
    }

    fn event(&mut self, now: Duration, _t_s: f64, event: &FlightEvent) {
        if let FlightEvent::Camera {
            meaning: Some((camera, _)),
            ..
        } = event
        {
            self.camera = *camera;
        }
        // Manual control goes to the recording as it changes: the mode and the operator's command.
        let manual = match *event {
            FlightEvent::ManualMode { on } => Some((on, [0.0; 4])),
            FlightEvent::ManualInput {
                roll,
                pitch,
                gaz,
                yaw,
                ..
            } => Some((true, [roll, pitch, gaz, yaw])),
            _ => None,
        };
        if let Some((on, input)) = manual {
            let stamp = Self::both(self.clock.at(now));
            for tel in [&mut self.telemetry, &mut self.live].into_iter().flatten() {
                tel.manual(stamp, on, input);
            }
        }
        self.note(now, event.level(), event.to_string());
    }
}

#[cfg(test)]
mod tests {
    use super::SessionClock;
    use std::time::Duration;

    #[test]
    fn the_session_clock_places_each_connection_after_the_last() {
        let mut c = SessionClock::default();
        let s = Duration::from_secs;
        c.connect();
        assert_eq!(c.at(s(0)), s(0));
        assert_eq!(c.at(s(120)), s(120));
        // An event a little before the latest tick keeps its own time.
        assert_eq!(
            c.at(Duration::from_millis(119_900)),
            Duration::from_millis(119_900)
        );
        assert_eq!(c.now_ns(), 120_000_000_000);
        // A new connection: its zero is a second after the latest time seen.
        c.connect();
        assert_eq!(c.at(s(0)), s(121));
        assert_eq!(c.peek(s(5)), s(126));
        assert_eq!(c.at(s(5)), s(126));
        assert_eq!(c.now_ns(), 126_000_000_000);
    }
}
