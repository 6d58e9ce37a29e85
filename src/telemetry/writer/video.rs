//! The drone's camera in a recording: one Rerun `VideoStream` per camera (H.264, Annex B, one access unit per
//! sample, IDR samples marked as keyframes and carrying their SPS and PPS), on the link's timeline at the
//! frame's arrival; a resolution change starts a new entity (a stream's samples share one size). Each
//! frame's number goes beside it (`<entity>/frame_number`), so that `check` counts the gaps.

use std::collections::BTreeMap;

use super::Telemetry;
use crate::link::video::AccessUnit;
use crate::telemetry::columns::Stamp;

/// The camera entities written: by camera, its current size and entity.
#[derive(Debug, Default)]
pub struct VideoEntities {
    by_camera: BTreeMap<String, ((u16, u16), String)>,
    /// Entities whose first IDR frame has been written: before it, a frame could not be decoded (a recording
    /// started mid-GOP), and is left out.
    keyed: std::collections::BTreeSet<String>,
}

/// The entity of camera `camera`'s video (`front`, `bottom`).
pub fn camera_entity(camera: &str) -> String {
    format!("camera/{camera}")
}

impl Telemetry {
    /// One frame of camera `camera`, arrived at the link's time `link_ns`. Each entity starts at an IDR
    /// frame: those before its first are left out.
    pub fn video_frame(&mut self, link_ns: i64, camera: &str, au: &AccessUnit) {
        let size = (au.width, au.height);
        let entity = match self.video.by_camera.get(camera) {
            Some((s, e)) if *s == size => e.clone(),
            before => {
                let e = match before {
                    None => camera_entity(camera),
                    Some(_) => format!("{}-{}x{}", camera_entity(camera), size.0, size.1),
                };
                let r = self.rec.log_static(
                    e.as_str(),
                    &rerun::VideoStream::new(rerun::components::VideoCodec::H264),
                );
                self.note(r);
                self.video
                    .by_camera
                    .insert(camera.to_owned(), (size, e.clone()));
                e
            }
        };
        if !au.keyframe && !self.video.keyed.contains(&entity) {
            return;
        }
        self.video.keyed.insert(entity.clone());
        self.set_stamp(Stamp {
            time_ns: None,
            link_ns: Some(link_ns),
        });
        let r = self.rec.log(
            entity.as_str(),
            &rerun::VideoStream::update_fields()
                .with_sample(au.data.clone())
                .with_is_keyframe(au.keyframe),
        );
        self.note(r);
        let r = self.rec.log(
            format!("{entity}/frame_number"),
            &rerun::Scalars::single(f64::from(au.frame_number)),
        );
        self.note(r);
    }
}
