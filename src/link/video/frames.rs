//! From PaVE frames to H.264 access units: the slices of one `frame_number` joined, nothing handed out before
//! the first IDR (a stream joined mid-GOP cannot be decoded before one), frame-number gaps counted, a codec
//! other than H.264 named once; and [`LatestQueue`], which keeps a lagging consumer on the newest frames a
//! decoder can start from.

use std::collections::VecDeque;

use super::pave::{FrameType, PaveCodec, PaveEvent, PaveFrame, PaveItem, PaveParser};

/// One decodable frame: H.264 Annex B (start codes), an IDR one beginning with its SPS and PPS.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AccessUnit {
    /// The drone's frame number.
    pub frame_number: u32,
    /// The drone's timestamp, ms.
    pub timestamp_ms: u32,
    /// An IDR frame: decoding can start here.
    pub keyframe: bool,
    /// Shown width and height, px (640x360).
    pub width: u16,
    /// Shown height.
    pub height: u16,
    /// The drone's stream id (its camera channel as it numbers them).
    pub stream_id: u16,
    /// The bytes.
    pub data: Vec<u8>,
}

/// What the video stream reports besides frames.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum VideoEvent {
    /// The stream's codec is not H.264: its frames are not shown (named once per change).
    Codec(String),
    /// Bytes skipped to the next PaVE header.
    Skipped(usize),
    /// A header that could not be read.
    BadHeader(String),
    /// The first IDR frame after a (re)start, and how many frames were dropped before it.
    FirstKeyframe {
        /// Frames dropped waiting for it.
        dropped: u64,
    },
    /// The shown size changed (a new stream: a recording starts a new video entity).
    Resolution {
        /// px.
        width: u16,
        /// px.
        height: u16,
    },
}

/// Counts over the stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VideoStats {
    /// Access units handed out.
    pub frames: u64,
    /// Of which IDR.
    pub keyframes: u64,
    /// Frames the frame numbers say were never received.
    pub missed: u64,
    /// Times the numbering jumped.
    pub gaps: u64,
    /// Frames dropped before the first IDR (or after a gap until the next IDR).
    pub dropped_before_keyframe: u64,
    /// Bytes of the access units.
    pub bytes: u64,
    /// Bytes skipped resynchronising.
    pub skipped_bytes: u64,
}

/// What [`VideoReceiver::poll`] hands out.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum VideoItem {
    /// A frame to decode.
    Frame(AccessUnit),
    /// An event.
    Event(VideoEvent),
}

/// The receiving side of the drone's video, sans-IO: TCP bytes in, access units and events out.
#[derive(Debug, Default)]
pub struct VideoReceiver {
    parser: PaveParser,
    /// The frame being put together from its slices.
    partial: Option<AccessUnit>,
    /// Waiting for an IDR (at the start, and after a gap breaks the chain of P frames).
    waiting_for_keyframe: bool,
    dropped_waiting: u64,
    last_number: Option<u32>,
    codec: Option<PaveCodec>,
    size: Option<(u16, u16)>,
    out: VecDeque<VideoItem>,
    /// The counts.
    pub stats: VideoStats,
}

impl VideoReceiver {
    /// A receiver waiting for its first IDR.
    pub fn new() -> Self {
        Self {
            waiting_for_keyframe: true,
            ..Self::default()
        }
    }

    /// Starts over after a reconnection: bytes held and the frame in progress are dropped and the next
    /// frame shown is an IDR; the counts go on.
    pub fn restart(&mut self) {
        let stats = self.stats;
        *self = Self::new();
        self.stats = stats;
    }

    /// Takes bytes off the socket.
    pub fn push(&mut self, bytes: &[u8]) {
        self.parser.push(bytes);
        while let Some(item) = self.parser.poll() {
            match item {
                PaveItem::Frame(f) => self.frame(f),
                PaveItem::Event(PaveEvent::Skipped { bytes }) => {
                    self.stats.skipped_bytes += bytes as u64;
                    self.out
                        .push_back(VideoItem::Event(VideoEvent::Skipped(bytes)));
                }
                PaveItem::Event(PaveEvent::BadHeader(why)) => {
                    self.out
                        .push_back(VideoItem::Event(VideoEvent::BadHeader(why)));
                }
            }
        }
    }

    /// The next frame or event.
    pub fn poll(&mut self) -> Option<VideoItem> {
        self.out.pop_front()
    }

    /// Bytes held by the parser (bounded: see [`super::pave::MAX_PAYLOAD_BYTES`]).
    pub fn buffered(&self) -> usize {
        self.parser.buffered()
    }

    fn frame(&mut self, f: PaveFrame) {
        let h = f.header;
        if self.codec != Some(h.codec) {
            self.codec = Some(h.codec);
            if h.codec != PaveCodec::H264 {
                self.out
                    .push_back(VideoItem::Event(VideoEvent::Codec(h.codec.name())));
            }
        }
        if h.codec != PaveCodec::H264 || h.is_advertisement() {
            return;
        }
        // A new frame number: the one in progress is whole (its slices are in).
        if self
            .partial
            .as_ref()
            .is_some_and(|p| p.frame_number != h.frame_number)
        {
            self.finish();
        }
        if let Some(last) = self.last_number
            && h.frame_number != last
            && self.partial.is_none()
        {
            let step = h.frame_number.wrapping_sub(last);
            if step != 1 {
                self.stats.gaps += 1;
                // A jump backwards (a restarted encoder) counts as one gap, no frames missed.
                if step < u32::MAX / 2 {
                    self.stats.missed += u64::from(step - 1);
                }
                // The P frames that follow refer to frames never received.
                if h.frame_type != FrameType::Idr {
                    self.waiting_for_keyframe = true;
                }
            }
        }
        self.last_number = Some(h.frame_number);
        match &mut self.partial {
            Some(p) => p.data.extend_from_slice(&f.payload),
            None => {
                self.partial = Some(AccessUnit {
                    frame_number: h.frame_number,
                    timestamp_ms: h.timestamp_ms,
                    keyframe: h.frame_type == FrameType::Idr,
                    width: h.display_width,
                    height: h.display_height,
                    stream_id: h.stream_id,
                    data: f.payload,
                })
            }
        }
        // The last slice of the frame: whole now.
        if h.total_slices <= 1 || h.slice_index + 1 >= h.total_slices {
            self.finish();
        }
    }

    fn finish(&mut self) {
        let Some(au) = self.partial.take() else {
            return;
        };
        if self.waiting_for_keyframe {
            if !au.keyframe {
                self.dropped_waiting += 1;
                self.stats.dropped_before_keyframe += 1;
                return;
            }
            self.waiting_for_keyframe = false;
            self.out
                .push_back(VideoItem::Event(VideoEvent::FirstKeyframe {
                    dropped: std::mem::take(&mut self.dropped_waiting),
                }));
        }
        if self.size != Some((au.width, au.height)) {
            self.size = Some((au.width, au.height));
            self.out.push_back(VideoItem::Event(VideoEvent::Resolution {
                width: au.width,
                height: au.height,
            }));
        }
        self.stats.frames += 1;
        self.stats.keyframes += u64::from(au.keyframe);
        self.stats.bytes += au.data.len() as u64;
        self.out.push_back(VideoItem::Frame(au));
    }
}

/// A bounded queue of access units for a consumer that may lag (a decoder, a recording's writer): past
/// its capacity the oldest are dropped back to the newest IDR, or, with none queued, every queued frame
/// goes and P frames are dropped until the next IDR, so what it hands out always decodes. Latest wins.
#[derive(Debug)]
pub struct LatestQueue {
    queue: VecDeque<AccessUnit>,
    capacity: usize,
    waiting_for_keyframe: bool,
    /// Frames dropped for the consumer's lag.
    pub dropped: u64,
}

impl LatestQueue {
    /// A queue of at most `capacity` frames (at least 1).
    pub fn new(capacity: usize) -> Self {
        Self {
            queue: VecDeque::new(),
            capacity: capacity.max(1),
            waiting_for_keyframe: false,
            dropped: 0,
        }
    }

    /// Adds a frame, dropping stale ones past the capacity.
    pub fn push(&mut self, au: AccessUnit) {
        if self.waiting_for_keyframe {
            if !au.keyframe {
                self.dropped += 1;
                return;
            }
            self.waiting_for_keyframe = false;
        }
        self.queue.push_back(au);
        if self.queue.len() <= self.capacity {
            return;
        }
        match self.queue.iter().rposition(|a| a.keyframe) {
            Some(i) if i > 0 => {
                self.dropped += i as u64;
                self.queue.drain(..i);
            }
            _ => {
                self.dropped += self.queue.len() as u64;
                self.queue.clear();
                self.waiting_for_keyframe = true;
            }
        }
    }

    /// The oldest frame queued.
    pub fn pop(&mut self) -> Option<AccessUnit> {
        self.queue.pop_front()
    }

    /// Frames queued.
    pub fn len(&self) -> usize {
        self.queue.len()
    }

    /// Whether none is queued.
    pub fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }
}
