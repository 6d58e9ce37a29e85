//! The drone's camera for the window, off the GUI thread: the video link's tokio edge on a thread of its own
//! ([`crate::link::video::tcp::run`]), and a decoder thread that hands every item on to the flight loop (which
//! records the frames and logs the events) and decodes the frames with OpenH264 into the newest picture of a
//! [`CameraSlot`], with the stream's figures. Neither waits for the window: it takes the newest picture when it
//! draws, and one it has not drawn is replaced.

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::link::video::tcp::{self, VideoLinkItem};
use crate::link::video::{AccessUnit, VideoEvent, VideoItem, VideoStats};

/// One decoded picture.
#[derive(Clone)]
pub struct Picture {
    /// The pixels.
    pub image: Arc<egui::ColorImage>,
    /// The drone's frame number.
    pub frame_number: u32,
    /// Pictures decoded since the feed started (tells a new picture from the last one drawn).
    pub seq: u64,
}

impl std::fmt::Debug for Picture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Picture")
            .field("size", &self.image.size)
            .field("frame_number", &self.frame_number)
            .field("seq", &self.seq)
            .finish()
    }
}

/// What the camera panel shows besides the picture.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CameraStatus {
    /// Where the feed connects (None: no camera).
    pub addr: Option<SocketAddr>,
    /// Connected to the camera's port.
    pub connected: bool,
    /// The latest news of the stream ("connecting", "no byte for 2 s", "MPEG-4 Visual: not shown").
    pub news: String,
    /// Frames per second over the last second.
    pub fps: f64,
    /// Bit rate over the last second, bit/s.
    pub bitrate_bps: f64,
    /// Latency: a frame's arrival against its timestamp (the drone's clock), over the quickest frame of
    /// this connection (the two clocks' offset is not known), ms; the latest frame's.
    pub latency_ms: f64,
    /// The latest frame's decoding time, ms.
    pub decode_ms: f64,
    /// The link's counts.
    pub stats: VideoStats,
    /// Frames that did not decode.
    pub undecoded: u64,
}

/// The newest picture and the stream's figures, shared by the decoder (which writes them) and the camera
/// panel (which reads them).
#[derive(Debug, Clone, Default)]
pub struct CameraSlot(Arc<Mutex<(Option<Picture>, CameraStatus)>>);

impl CameraSlot {
    /// The newest picture and the status now.
    pub fn get(&self) -> (Option<Picture>, CameraStatus) {
        self.0
            .lock()
            .map(|g| g.clone())
            .unwrap_or_else(|e| e.into_inner().clone())
    }

    fn update(&self, f: impl FnOnce(&mut Option<Picture>, &mut CameraStatus)) {
        let mut g = self.0.lock().unwrap_or_else(|e| e.into_inner());
        let (p, s) = &mut *g;
        f(p, s);
    }

    /// No camera: the picture and the figures cleared, the news said.
    pub fn clear(&self, news: &str) {
        self.update(|p, s| {
            *p = None;
            *s = CameraStatus {
                news: news.to_owned(),
                ..CameraStatus::default()
            };
        });
    }
}

/// The camera's feed while connected: its two threads, and what they hand the flight loop.
pub struct CameraFeed {
    /// Every item of the video link, for the recording and the log (frames too; bounded: a loop that
    /// lagged 256 items behind would lose frames from its recording, never stall the decoder).
    pub items: Receiver<VideoLinkItem>,
    stop: Arc<AtomicBool>,
    edge: Option<JoinHandle<()>>,
    decoder: Option<JoinHandle<()>>,
    slot: CameraSlot,
}

impl std::fmt::Debug for CameraFeed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraFeed").finish_non_exhaustive()
    }
}

/// How often the edge looks at its stop flag while a connection is silent.
const STOP_POLL: Duration = Duration::from_millis(50);

impl CameraFeed {
    /// Connects to the camera at `addr` (and again after each drop), decoding into `slot`.
    pub fn start(addr: SocketAddr, slot: CameraSlot) -> std::io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, rx) = tokio::sync::mpsc::channel(64);
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()?;
        let s = stop.clone();
        let edge = std::thread::Builder::new()
            .name("video-link".into())
            .spawn(move || {
                rt.block_on(async {
                    let run = tcp::run(addr, tx, s.clone());
                    // Ended at once when told, even with the connection silent.
                    let stopped = async {
                        while !s.load(Ordering::Relaxed) {
                            tokio::time::sleep(STOP_POLL).await;
                        }
                    };
                    tokio::select! {
                        () = run => {}
                        () = stopped => {}
                    }
                });
            })?;
        let (items_tx, items) = std::sync::mpsc::sync_channel(256);
        slot.clear("connecting to the camera");
        slot.update(|_, st| st.addr = Some(addr));
        let sl = slot.clone();
        let decoder = std::thread::Builder::new()
            .name("video-decoder".into())
            .spawn(move || decode(rx, &items_tx, &sl))?;
        Ok(Self {
            items,
            stop,
            edge: Some(edge),
            decoder: Some(decoder),
            slot,
        })
    }
}

impl Drop for CameraFeed {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in [self.edge.take(), self.decoder.take()]
            .into_iter()
            .flatten()
        {
            let _ = t.join();
        }
        self.slot.clear("no camera: not connected");
    }
}

/// The stream's figures over the last second: (arrival, bytes) of each frame.
#[derive(Debug, Default)]
struct Rate {
    recent: VecDeque<(Instant, usize)>,
}

impl Rate {
    fn add(&mut self, at: Instant, bytes: usize) -> (f64, f64) {
        self.recent.push_back((at, bytes));
        while self
            .recent
            .front()
            .is_some_and(|(t, _)| at.duration_since(*t) > Duration::from_secs(1))
        {
            self.recent.pop_front();
        }
        let n = self.recent.len();
        let bits: usize = self.recent.iter().map(|(_, b)| b * 8).sum();
        // Over the span the frames cover (one frame's period more than the first to the last).
        let span = self
            .recent
            .front()
            .map_or(0.0, |(t, _)| at.duration_since(*t).as_secs_f64());
        if n < 2 || span <= 0.0 {
            return (0.0, 0.0);
        }
        let per = span / (n - 1) as f64;
        (n as f64 / (span + per), bits as f64 / (span + per))
    }
}

/// The decoder thread: every item to the loop, each frame decoded into the slot.
fn decode(
    mut rx: tokio::sync::mpsc::Receiver<VideoLinkItem>,
    items: &SyncSender<VideoLinkItem>,
    slot: &CameraSlot,
) {
    let mut decoder = openh264::decoder::Decoder::new().ok();
    let started = Instant::now();
    let mut rate = Rate::default();
    let mut least_offset_ms: Option<f64> = None;
    let mut seq = 0u64;
    let mut rgba = Vec::new();
    while let Some(item) = rx.blocking_recv() {
        let frame = match &item {
            VideoLinkItem::Video(VideoItem::Frame(au)) => Some(au.clone()),
            _ => None,
        };
        news(slot, &item, &mut least_offset_ms);
        match items.try_send(item) {
            Ok(()) | Err(TrySendError::Full(_)) => {}
            Err(TrySendError::Disconnected(_)) => return,
        }
        let Some(au) = frame else { continue };
        let arrived = Instant::now();
        let (fps, bitrate_bps) = rate.add(arrived, au.data.len());
        // Arrival against the drone's timestamp, over the quickest frame seen.
        let offset =
            arrived.duration_since(started).as_secs_f64() * 1e3 - f64::from(au.timestamp_ms);
        let least = *least_offset_ms.get_or_insert(offset);
        least_offset_ms = Some(least.min(offset));
        let latency_ms = offset - least.min(offset);
        let t0 = Instant::now();
        let picture = decoder.as_mut().and_then(|d| picture(d, &au, &mut rgba));
        let decode_ms = t0.elapsed().as_secs_f64() * 1e3;
        slot.update(|p, s| {
            s.fps = fps;
            s.bitrate_bps = bitrate_bps;
            s.latency_ms = latency_ms;
            s.decode_ms = decode_ms;
            match picture {
                Some(image) => {
                    seq += 1;
                    *p = Some(Picture {
                        image: Arc::new(image),
                        frame_number: au.frame_number,
                        seq,
                    });
                }
                None => s.undecoded += 1,
            }
        });
    }
}

/// One access unit decoded to a picture (None if it did not decode, or gave no picture yet).
fn picture(
    d: &mut openh264::decoder::Decoder,
    au: &AccessUnit,
    rgba: &mut Vec<u8>,
) -> Option<egui::ColorImage> {
    use openh264::formats::YUVSource as _;
    let yuv = d.decode(&au.data).ok()??;
    let (w, h) = yuv.dimensions();
    if w == 0 || h == 0 || w > 4096 || h > 4096 {
        return None;
    }
    rgba.resize(w * h * 4, 0);
    yuv.write_rgba8(rgba);
    Some(egui::ColorImage::from_rgba_unmultiplied([w, h], rgba))
}

/// What an item changes of the status: connected or not, the news.
fn news(slot: &CameraSlot, item: &VideoLinkItem, least_offset_ms: &mut Option<f64>) {
    slot.update(|p, s| match item {
        VideoLinkItem::Connected => {
            s.connected = true;
            s.news = "connected: waiting for the first IDR frame".into();
            // A new connection: a new clock offset.
            *least_offset_ms = None;
        }
        VideoLinkItem::Lost(why) => {
            s.connected = false;
            s.news = format!("{why} (trying again every second)");
            *p = None;
            s.fps = 0.0;
            s.bitrate_bps = 0.0;
        }
        VideoLinkItem::Stalled => {
            s.news = "no byte from the camera for 2 s".into();
            s.fps = 0.0;
            s.bitrate_bps = 0.0;
        }
        VideoLinkItem::Stats(st) => s.stats = *st,
        VideoLinkItem::Video(VideoItem::Event(e)) => match e {
            VideoEvent::Codec(name) => {
                s.news = format!("the camera sends {name}, not H.264: not shown");
                *p = None;
            }
            VideoEvent::FirstKeyframe { .. } => s.news = "streaming".into(),
            VideoEvent::Resolution { width, height } => {
                s.news = format!("streaming {width}x{height}");
            }
            VideoEvent::BadHeader(_) | VideoEvent::Skipped(_) => {}
        },
        VideoLinkItem::Video(VideoItem::Frame(_)) => {}
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_counts_the_last_second_of_frames() {
        let mut r = Rate::default();
        let t0 = Instant::now();
        let mut last = (0.0, 0.0);
        // 30 frames a second of 4000 bytes for 2 s: 30 fps, 960 kbit/s.
        for k in 0..60 {
            last = r.add(t0 + Duration::from_secs_f64(f64::from(k) / 30.0), 4000);
        }
        assert!((last.0 - 30.0).abs() < 0.6, "{last:?}");
        assert!((last.1 - 960_000.0).abs() < 20_000.0, "{last:?}");
    }
}
