//! The flight loop's camera: the in-process emulator's served on a loopback TCP port (as a drone's is on
//! 5555), the feed that reads and decodes the camera of the drone flown, and its items taken into the
//! recordings and the log.

use std::time::Duration;

use super::{Drone, Loop};
use crate::record::Level;
use crate::sim::camera::CameraServer;
use crate::sim::inproc::InProcess;

/// The camera of the drone flown: its pictures decoded into `slot` for the window, its frames recorded.
#[derive(Debug, Clone)]
pub struct CameraOptions {
    /// Where the decoder puts the newest picture.
    pub slot: crate::app::camera_feed::CameraSlot,
    /// The video port of a drone over UDP (TCP 5555 on an AR.Drone).
    pub video_port: u16,
    /// The in-process emulator's camera: frames per second at boot.
    pub emulator_fps: f32,
}

impl Loop {
    /// The in-process emulator's camera, if the window has one: its boot frame rate set on `rig`'s drone,
    /// filming the mission's waypoints as posts (a camera that cannot start is a warning, not a failure).
    pub(super) fn emulator_camera(&mut self, rig: &mut InProcess) -> Option<CameraServer> {
        let c = self.cfg.camera.as_ref()?;
        rig.drone.video =
            crate::sim::ardrone::video::VideoSettings::new(c.emulator_fps.round() as u32);
        let any = std::net::SocketAddr::from(([127, 0, 0, 1], 0));
        match CameraServer::start(any, c.emulator_fps) {
            Ok(server) => {
                server.set_posts(self.mission.posts());
                Some(server)
            }
            Err(e) => {
                self.obs.note(
                    Duration::ZERO,
                    Level::Warn,
                    format!("video: the emulator's camera did not start: {e}"),
                );
                None
            }
        }
    }

    /// Starts the camera's feed from `addr` (None: no camera).
    pub(super) fn start_feed(&mut self, addr: Option<std::net::SocketAddr>) {
        let (Some(addr), Some(c)) = (addr, self.cfg.camera.as_ref()) else {
            return;
        };
        match crate::app::camera_feed::CameraFeed::start(addr, c.slot.clone()) {
            Ok(f) => self.feed = Some(f),
            Err(e) => self.obs.note(
                Duration::ZERO,
                Level::Warn,
                format!("video: cannot start the camera's feed from {addr}: {e}"),
            ),
        }
    }

    /// What the camera's feed has handed over: frames to the recordings, news to the log.
    pub(super) fn take_video(&mut self) {
        let Some(feed) = &self.feed else { return };
        let now = self.drone.as_ref().map_or(Duration::ZERO, Drone::now);
        while let Ok(item) = feed.items.try_recv() {
            self.obs.video_item(now, &item);
        }
    }
}
