//! A recording's camera streams: the `VideoStream` samples of `camera/*` read back, their figures for
//! `check`, and the raw H.264 `export` writes.

use crate::telemetry::schema;

/// One camera sample as recorded: its link time (ns), whether it is a keyframe, its bytes (Annex B).
pub type VideoSample = (i64, bool, Vec<u8>);

/// A camera's stream in a recording (`camera/front`): its H.264 samples on the link's timeline.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VideoTrack {
    /// The samples, in time order.
    pub samples: Vec<VideoSample>,
    /// The frame numbers recorded beside the samples (`<entity>/frame_number`), in time order.
    pub frame_numbers: Vec<u32>,
}

/// What `check` says of a camera stream.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct VideoFacts {
    /// Samples.
    pub frames: usize,
    /// Of which keyframes.
    pub keyframes: usize,
    /// Frames per second between the first and the last sample.
    pub fps: f64,
    /// Times the frame numbers jump (frames the drone sent that are not in the recording).
    pub gaps: usize,
    /// Bytes of the samples.
    pub bytes: usize,
    /// Seconds between the first and the last sample.
    pub duration_s: f64,
}

impl VideoTrack {
    /// Its figures.
    pub fn facts(&self) -> VideoFacts {
        let n = self.samples.len();
        let duration_s = match (self.samples.first(), self.samples.last()) {
            (Some(a), Some(b)) => (b.0 - a.0) as f64 * 1e-9,
            _ => 0.0,
        };
        VideoFacts {
            frames: n,
            keyframes: self.samples.iter().filter(|s| s.1).count(),
            fps: if duration_s > 0.0 {
                (n - 1) as f64 / duration_s
            } else {
                0.0
            },
            gaps: self
                .frame_numbers
                .windows(2)
                .filter(|w| w[1] != w[0].wrapping_add(1))
                .count(),
            bytes: self.samples.iter().map(|s| s.2.len()).sum(),
            duration_s,
        }
    }

    /// The stream as raw H.264 (Annex B, the samples one after the other), as ffmpeg and VLC play it.
    pub fn annex_b(&self) -> Vec<u8> {
        self.samples
            .iter()
            .flat_map(|s| s.2.iter().copied())
            .collect()
    }
}

/// A camera chunk's samples (the `VideoStream` sample and keyframe columns on the link's timeline); None
/// for a chunk without samples.
pub(super) fn video_rows(chunk: &rerun::log::Chunk) -> Result<Option<Vec<VideoSample>>, String> {
    use rerun::external::arrow::array::{Array as _, AsArray as _};
    use rerun::external::arrow::datatypes::UInt8Type;
    let components = chunk.components();
    let sample = rerun::VideoStream::descriptor_sample().component;
    let keyframe = rerun::VideoStream::descriptor_is_keyframe().component;
    let Some(samples) = components.0.get(&sample) else {
        return Ok(None);
    };
    let times = chunk
        .timelines()
        .get(&rerun::external::re_log_types::TimelineName::from(
            schema::LINK_TIMELINE,
        ))
        .map(|c| c.times_raw().to_vec())
        .ok_or("camera samples off the link's timeline")?;
    let keys = components.0.get(&keyframe).map(|c| &c.list_array);
    let mut out = Vec::with_capacity(samples.list_array.len());
    for (k, &t) in times.iter().enumerate().take(samples.list_array.len()) {
        if samples.list_array.is_null(k) {
            continue;
        }
        let blobs = samples.list_array.value(k);
        let blobs = blobs
            .as_list_opt::<i32>()
            .ok_or("a camera sample that is not a blob")?;
        if blobs.is_empty() {
            continue;
        }
        let bytes = blobs.value(0);
        let bytes = bytes
            .as_primitive_opt::<UInt8Type>()
            .ok_or("a camera sample that is not bytes")?;
        let key = keys
            .filter(|l| !l.is_null(k))
            .map(|l| l.value(k))
            .and_then(|a| a.as_boolean_opt().map(|b| !b.is_empty() && b.value(0)))
            .unwrap_or(false);
        out.push((t, key, bytes.values().to_vec()));
    }
    Ok(Some(out))
}
