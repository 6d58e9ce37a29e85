//! PaVE, the Parrot Video Encapsulation the AR.Drone 2.0 wraps its camera's frames in on TCP 5555: a header
//! (little-endian, packed; the SDK's `video_encapsulation.h`) before each frame's payload. [`PaveParser`] is
//! sans-IO: bytes are pushed in any pieces and whole frames polled out; it resynchronises on the next
//! "PaVE" after anything it cannot read, and never allocates more than [`MAX_PAYLOAD_BYTES`] for a frame.

use std::collections::VecDeque;

/// The signature every header starts with.
pub const SIGNATURE: &[u8; 4] = b"PaVE";

/// The header's fields up to `advertised_size` (the SDK's 64-byte layout; newer firmware sends 68 bytes,
/// the last 4 undocumented, so a parser always skips `header_size`).
pub const MIN_HEADER_BYTES: usize = 64;

/// The largest header accepted: more is a damaged field, and the parser resynchronises.
pub const MAX_HEADER_BYTES: usize = 256;

/// The largest payload accepted, bytes: 2 MiB, far beyond a 1280x720 IDR frame (the 720p codec's are
/// around 100 kB). A larger claim (a damaged field, 4 GB) resynchronises, and nothing is allocated for it.
pub const MAX_PAYLOAD_BYTES: usize = 2 << 20;

/// `codec` of the header (`video_encapsulation.h`'s `parrot_video_encapsulation_codecs_t`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PaveCodec {
    /// 4: H.264 (MPEG-4 AVC), what the AR.Drone 2.0 sends for `video:video_codec` 0x81 and 0x83.
    H264,
    /// 3: MPEG-4 Visual (part 2), for `video:video_codec` 0x80.
    Mpeg4Visual,
    /// 2: Parrot's P264.
    P264,
    /// 1: Parrot's VLIB (the AR.Drone 1.0's).
    Vlib,
    /// Anything else.
    Other(u8),
}

impl PaveCodec {
    /// The header's value.
    pub fn from_byte(b: u8) -> Self {
        match b {
            4 => Self::H264,
            3 => Self::Mpeg4Visual,
            2 => Self::P264,
            1 => Self::Vlib,
            other => Self::Other(other),
        }
    }

    /// The codec's name, for events.
    pub fn name(self) -> String {
        match self {
            Self::H264 => "H.264".into(),
            Self::Mpeg4Visual => "MPEG-4 Visual".into(),
            Self::P264 => "P264".into(),
            Self::Vlib => "VLIB".into(),
            Self::Other(b) => format!("unknown codec {b}"),
        }
    }
}

/// `frame_type` of the header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameType {
    /// 1: an IDR frame (decoding can start here; its payload carries the SPS and PPS first).
    Idr,
    /// 2: an I frame.
    I,
    /// 3: a P frame.
    P,
    /// 4: headers only.
    Headers,
    /// 0 or anything else.
    Unknown(u8),
}

impl FrameType {
    /// The header's value.
    pub fn from_byte(b: u8) -> Self {
        match b {
            1 => Self::Idr,
            2 => Self::I,
            3 => Self::P,
            4 => Self::Headers,
            other => Self::Unknown(other),
        }
    }
}

/// `control` bit 0: the frame is advertised, its data not included.
pub const CONTROL_ADVERTISEMENT: u8 = 1 << 0;
/// `control` bit 1: the last frame of the stream.
pub const CONTROL_LAST_FRAME: u8 = 1 << 1;

/// A PaVE header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PaveHeader {
    /// Offset 4.
    pub version: u8,
    /// Offset 5.
    pub codec: PaveCodec,
    /// Offset 6: the header's own size (64, or 68 on newer firmware).
    pub header_size: u16,
    /// Offset 8: the payload's size, bytes.
    pub payload_size: u32,
    /// Offsets 12, 14: the coded size (640x368 for the 360p stream: whole macroblocks).
    pub encoded_width: u16,
    /// Coded height.
    pub encoded_height: u16,
    /// Offsets 16, 18: the size shown (640x360).
    pub display_width: u16,
    /// Display height.
    pub display_height: u16,
    /// Offset 20: the frame's number (its slices share it).
    pub frame_number: u32,
    /// Offset 24: the drone's timestamp, ms.
    pub timestamp_ms: u32,
    /// Offset 28: chunks of this frame.
    pub total_chunks: u8,
    /// Offset 29: this chunk's index.
    pub chunk_index: u8,
    /// Offset 30.
    pub frame_type: FrameType,
    /// Offset 31 (see [`CONTROL_ADVERTISEMENT`]).
    pub control: u8,
    /// Offset 40: 0 front camera... as the drone numbers its streams.
    pub stream_id: u16,
    /// Offset 42: slices of this frame.
    pub total_slices: u8,
    /// Offset 43: this slice's index.
    pub slice_index: u8,
    /// Offsets 44, 45: the SPS's and the PPS's sizes in an IDR payload.
    pub sps_size: u8,
    /// PPS size.
    pub pps_size: u8,
}

impl PaveHeader {
    /// Reads a header from `b` (at least [`MIN_HEADER_BYTES`], starting with [`SIGNATURE`]).
    pub fn read(b: &[u8]) -> Option<Self> {
        if b.len() < MIN_HEADER_BYTES || &b[..4] != SIGNATURE {
            return None;
        }
        let u16_at = |i: usize| u16::from_le_bytes([b[i], b[i + 1]]);
        let u32_at = |i: usize| u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        Some(Self {
            version: b[4],
            codec: PaveCodec::from_byte(b[5]),
            header_size: u16_at(6),
            payload_size: u32_at(8),
            encoded_width: u16_at(12),
            encoded_height: u16_at(14),
            display_width: u16_at(16),
            display_height: u16_at(18),
            frame_number: u32_at(20),
            timestamp_ms: u32_at(24),
            total_chunks: b[28],
            chunk_index: b[29],
            frame_type: FrameType::from_byte(b[30]),
            control: b[31],
            stream_id: u16_at(40),
            total_slices: b[42],
            slice_index: b[43],
            sps_size: b[44],
            pps_size: b[45],
        })
    }

    /// The header as bytes, `header_size` long (64 or more; what the drone's firmware or the emulator sends).
    pub fn write(&self) -> Vec<u8> {
        let n = usize::from(self.header_size).max(MIN_HEADER_BYTES);
        let mut b = vec![0u8; n];
        b[..4].copy_from_slice(SIGNATURE);
        b[4] = self.version;
        b[5] = match self.codec {
            PaveCodec::H264 => 4,
            PaveCodec::Mpeg4Visual => 3,
            PaveCodec::P264 => 2,
            PaveCodec::Vlib => 1,
            PaveCodec::Other(x) => x,
        };
        b[6..8].copy_from_slice(&(n as u16).to_le_bytes());
        b[8..12].copy_from_slice(&self.payload_size.to_le_bytes());
        b[12..14].copy_from_slice(&self.encoded_width.to_le_bytes());
        b[14..16].copy_from_slice(&self.encoded_height.to_le_bytes());
        b[16..18].copy_from_slice(&self.display_width.to_le_bytes());
        b[18..20].copy_from_slice(&self.display_height.to_le_bytes());
        b[20..24].copy_from_slice(&self.frame_number.to_le_bytes());
        b[24..28].copy_from_slice(&self.timestamp_ms.to_le_bytes());
        b[28] = self.total_chunks;
        b[29] = self.chunk_index;
        b[30] = match self.frame_type {
            FrameType::Idr => 1,
            FrameType::I => 2,
            FrameType::P => 3,
            FrameType::Headers => 4,
            FrameType::Unknown(x) => x,
        };
        b[31] = self.control;
        b[40..42].copy_from_slice(&self.stream_id.to_le_bytes());
        b[42] = self.total_slices;
        b[43] = self.slice_index;
        b[44] = self.sps_size;
        b[45] = self.pps_size;
        b[48..52].copy_from_slice(&self.payload_size.to_le_bytes());
        b
    }

    /// Whether the frame is only advertised (no payload follows).
    pub fn is_advertisement(&self) -> bool {
        self.control & CONTROL_ADVERTISEMENT != 0
    }
}

/// One PaVE frame: its header and payload (a slice, or the whole frame).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PaveFrame {
    /// The header.
    pub header: PaveHeader,
    /// The payload (empty for an advertisement).
    pub payload: Vec<u8>,
}

/// What the parser noticed besides frames.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PaveEvent {
    /// Bytes skipped to the next "PaVE": a stream joined mid-frame, or damaged bytes.
    Skipped {
        /// How many.
        bytes: usize,
    },
    /// A header that could not be read: what was wrong (the parser moved past its signature).
    BadHeader(String),
}

/// What [`PaveParser::poll`] hands out.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PaveItem {
    /// A frame.
    Frame(PaveFrame),
    /// Something else seen.
    Event(PaveEvent),
}

/// The PaVE parser: bytes in ([`Self::push`]), frames and events out ([`Self::poll`]).
#[derive(Debug, Default)]
pub struct PaveParser {
    buf: VecDeque<u8>,
    skipped: usize,
    /// Frames read.
    pub frames: u64,
    /// Bytes taken in.
    pub bytes: u64,
}

impl PaveParser {
    /// A parser waiting for the first "PaVE".
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes bytes as they came off the socket (any piece: a header split over reads is joined).
    pub fn push(&mut self, bytes: &[u8]) {
        self.bytes += bytes.len() as u64;
        self.buf.extend(bytes);
    }

    /// Bytes held, waiting for the rest of a frame (at most a header and [`MAX_PAYLOAD_BYTES`], plus what
    /// was pushed since).
    pub fn buffered(&self) -> usize {
        self.buf.len()
    }

    /// The next frame or event, if the bytes held make one.
    pub fn poll(&mut self) -> Option<PaveItem> {
        {
            // To the signature: anything before it is skipped.
            let at = self.find_signature();
            if at > 0 {
                self.buf.drain(..at);
                self.skipped += at;
            }
            if self.buf.len() < MIN_HEADER_BYTES {
                return self.take_skipped();
            }
            if self.skipped > 0 {
                return self.take_skipped();
            }
            let head: Vec<u8> = self.buf.range(..MIN_HEADER_BYTES).copied().collect();
            let h = PaveHeader::read(&head)?;
            let header_size = usize::from(h.header_size);
            let payload = if h.is_advertisement() {
                0
            } else {
                h.payload_size as usize
            };
            let bad = if !(MIN_HEADER_BYTES..=MAX_HEADER_BYTES).contains(&header_size) {
                Some(format!(
                    "header_size {header_size} outside {MIN_HEADER_BYTES} to {MAX_HEADER_BYTES}"
                ))
            } else if payload > MAX_PAYLOAD_BYTES {
                Some(format!(
                    "payload_size {} beyond {MAX_PAYLOAD_BYTES} bytes",
                    h.payload_size
                ))
            } else {
                None
            };
            if let Some(why) = bad {
                // Past this signature; the next one is searched for.
                self.buf.drain(..SIGNATURE.len());
                self.skipped += SIGNATURE.len();
                return Some(PaveItem::Event(PaveEvent::BadHeader(why)));
            }
            if self.buf.len() < header_size + payload {
                return None;
            }
            self.buf.drain(..header_size);
            let payload: Vec<u8> = self.buf.drain(..payload).collect();
            self.frames += 1;
            Some(PaveItem::Frame(PaveFrame { header: h, payload }))
        }
    }

    fn take_skipped(&mut self) -> Option<PaveItem> {
        // Skipped bytes are reported once the next signature is in view (or the buffer holds no more).
        if self.skipped > 0 && (self.buf.len() >= SIGNATURE.len() || self.buf.is_empty()) {
            let bytes = std::mem::take(&mut self.skipped);
            return Some(PaveItem::Event(PaveEvent::Skipped { bytes }));
        }
        None
    }

    /// Where the next signature starts in the buffer; the buffer's length less the bytes that could still
    /// begin one when there is none.
    fn find_signature(&self) -> usize {
        let n = self.buf.len();
        let mut i = 0;
        while i + SIGNATURE.len() <= n {
            if self.buf[i] == SIGNATURE[0]
                && self.buf[i + 1] == SIGNATURE[1]
                && self.buf[i + 2] == SIGNATURE[2]
                && self.buf[i + 3] == SIGNATURE[3]
            {
                return i;
            }
            i += 1;
        }
        // Keep a tail that may be the start of a signature split over pushes.
        let keep = (1..SIGNATURE.len())
            .rev()
            .find(|&k| {
                k <= n
                    && self
                        .buf
                        .range(n - k..)
                        .copied()
                        .eq(SIGNATURE[..k].iter().copied())
            })
            .unwrap_or(0);
        n - keep
    }
}
