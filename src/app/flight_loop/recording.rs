//! The window's recordings: one started and stopped on the operator's word (never over a file), and every
//! recording finished when the loop ends.

use super::{Connection, Drone, Loop};
use crate::record::Level;
use crate::telemetry::info::{FlightInfo, ModelInfo};
use crate::telemetry::{self, Targets, Telemetry};

impl Loop {
    pub(super) fn finish_recordings(&mut self) {
        for t in [&mut self.obs.telemetry, &mut self.obs.live]
            .into_iter()
            .flatten()
        {
            crate::record::FlightObserver::finish(t);
        }
    }

    pub(super) fn record(&mut self, path: Option<std::path::PathBuf>) {
        let now = self.link_now();
        if let Some(old) = self.recording.take() {
            self.obs.note(
                now,
                Level::Info,
                format!("recording stopped: {}", old.display()),
            );
        }
        if let Some(t) = &mut self.obs.telemetry {
            crate::record::FlightObserver::finish(t);
        }
        self.obs.telemetry = None;
        let Some(p) = path else { return };
        match telemetry::open_stream(
            &Targets {
                save: Some(p.clone()),
                connect: None,
            },
            &self.mission().name,
        )
        .and_then(|rec| {
            let vehicle = match self.drone.as_ref().map(Drone::connection) {
                Some(Connection::Drone(a)) => format!("a drone over UDP at {}", a.at()),
                Some(_) => "the emulated AR.Drone in real time".into(),
                None => "not connected".into(),
            };
            let info = FlightInfo::new(
                self.mission(),
                &self.gains,
                "the window",
                ModelInfo::Window {
                    vehicle,
                    video: self.cfg.camera.is_some(),
                },
            );
            // Ticks in chunks of 10 s of flight, as `fly --save` writes them; events at once (real time).
            Telemetry::new(rec, self.mission(), &info).map(Telemetry::flushing_each_event)
        }) {
            Ok(mut t) => {
                crate::record::FlightObserver::gains_changed(
                    &mut t,
                    self.obs.clock.now_ns(),
                    &self.gains,
                    "gains at the start of the recording",
                    crate::record::Level::Info,
                );
                // A file is written in large chunks, as `fly --save` writes it (the live stream flushes often).
                self.obs.telemetry = Some(t);
                self.obs
                    .note(now, Level::Info, format!("recording to {}", p.display()));
                self.recording = Some(p);
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }
}
