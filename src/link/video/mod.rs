//! The AR.Drone 2.0's camera on TCP 5555, sans-IO: PaVE frames parsed from bytes in any pieces
//! ([`pave`]), joined into H.264 access units from the first IDR on ([`frames`]), and a latest-wins queue
//! for a consumer that lags. The tokio edge that connects, reads and reconnects is [`tcp`].

pub mod frames;
pub mod pave;
pub mod tcp;

pub use frames::{AccessUnit, LatestQueue, VideoEvent, VideoItem, VideoReceiver, VideoStats};
pub use pave::{FrameType, PaveCodec, PaveHeader, PaveParser};

/// The drone's video port (TCP).
pub const VIDEO_PORT: u16 = 5555;

/// A PaVE frame as the drone sends it: `header` (its `payload_size` set to the payload's) and the payload.
pub fn pave_frame(header: &PaveHeader, payload: &[u8]) -> Vec<u8> {
    let mut h = *header;
    h.payload_size = payload.len() as u32;
    let mut out = h.write();
    out.extend_from_slice(payload);
    out
}

/// A header for a 640x360 H.264 frame (coded 640x368) as the AR.Drone 2.0 sends it, `header_size` 64 or 68.
pub fn h264_header(
    frame_number: u32,
    timestamp_ms: u32,
    idr: bool,
    header_size: u16,
) -> PaveHeader {
    PaveHeader {
        version: 3,
        codec: PaveCodec::H264,
        header_size,
        payload_size: 0,
        encoded_width: 640,
        encoded_height: 368,
        display_width: 640,
        display_height: 360,
        frame_number,
        timestamp_ms,
        total_chunks: 1,
        chunk_index: 0,
        frame_type: if idr { FrameType::Idr } else { FrameType::P },
        control: 0,
        stream_id: 0,
        total_slices: 1,
        slice_index: 0,
        sps_size: 0,
        pps_size: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A payload shaped as the drone's: Annex B, 4-byte start codes; an IDR's SPS (14 B) and PPS (10 B) first.
    fn payload(idr: bool, n: usize) -> Vec<u8> {
        let mut p = Vec::new();
        if idr {
            p.extend_from_slice(&[0, 0, 0, 1, 0x67, 0x42, 0x80, 0x1e]);
            p.extend_from_slice(&[0xaa; 6]);
            p.extend_from_slice(&[0, 0, 0, 1, 0x68]);
            p.extend_from_slice(&[0xbb; 5]);
            p.extend_from_slice(&[0, 0, 0, 1, 0x65]);
        } else {
            p.extend_from_slice(&[0, 0, 0, 1, 0x41]);
        }
        p.extend((0..n).map(|i| (i * 7 % 251) as u8 | 1));
        p
    }

    /// A stream: (frame number, IDR) each, 64- or 68-byte headers.
    fn stream(frames: &[(u32, bool)], header_size: u16) -> Vec<u8> {
        let mut out = Vec::new();
        for &(n, idr) in frames {
            out.extend(pave_frame(
                &h264_header(n, n * 33, idr, header_size),
                &payload(idr, 300 + n as usize % 50),
            ));
        }
        out
    }

    fn receive(bytes: &[u8], piece: usize) -> (Vec<AccessUnit>, Vec<VideoEvent>, VideoStats) {
        let mut r = VideoReceiver::new();
        let (mut frames, mut events) = (Vec::new(), Vec::new());
        for chunk in bytes.chunks(piece.max(1)) {
            r.push(chunk);
            while let Some(item) = r.poll() {
                match item {
                    VideoItem::Frame(f) => frames.push(f),
                    VideoItem::Event(e) => events.push(e),
                }
            }
        }
        (frames, events, r.stats)
    }

    #[test]
    fn frames_come_out_whole_whatever_the_pieces_and_header_size() {
        let frames: Vec<(u32, bool)> = (1..=30).map(|n| (n, n % 15 == 1)).collect();
        for header_size in [64, 68] {
            let bytes = stream(&frames, header_size);
            for piece in [1, 3, 64, 67, 1000, bytes.len()] {
                let (out, events, stats) = receive(&bytes, piece);
                assert_eq!(out.len(), 30, "{header_size} B headers, {piece} B pieces");
                assert_eq!(stats.keyframes, 2);
                assert!(out[0].keyframe && out[0].data.starts_with(&[0, 0, 0, 1, 0x67]));
                assert_eq!(
                    out.iter().map(|a| a.frame_number).collect::<Vec<_>>(),
                    (1..=30).collect::<Vec<_>>()
                );
                // Frame 5 (index 4): a P frame of 305 bytes of body.
                assert_eq!(out[4].data, payload(false, 305));
                assert!(
                    events.iter().all(|e| matches!(
                        e,
                        VideoEvent::FirstKeyframe { dropped: 0 } | VideoEvent::Resolution { .. }
                    )),
                    "{events:?}"
                );
            }
        }
    }

    #[test]
    fn a_stream_joined_mid_frame_and_mid_gop_resynchronises_and_starts_at_an_idr() {
        let frames: Vec<(u32, bool)> = (1..=40).map(|n| (n, n % 15 == 1)).collect();
        let bytes = stream(&frames, 68);
        // Joined 100 bytes into frame 3: the rest of it is skipped, frames 4 to 15 are P frames.
        let start = (0..3)
            .map(|i| 68 + payload(i == 0, 300 + (i as usize + 1) % 50).len())
            .sum::<usize>()
            - 100;
        let (out, events, stats) = receive(&bytes[start..], 500);
        assert_eq!(out[0].frame_number, 16, "the first IDR after the join");
        assert!(out[0].keyframe);
        assert_eq!(out.len(), 25);
        assert_eq!(stats.dropped_before_keyframe, 12);
        assert!(events.contains(&VideoEvent::Skipped(100)), "{events:?}");
        assert!(events.contains(&VideoEvent::FirstKeyframe { dropped: 12 }));
    }

    #[test]
    fn slices_of_one_frame_make_one_access_unit_and_gaps_are_counted() {
        let mut bytes = Vec::new();
        for (n, idr) in [
            (10u32, true),
            (11, false),
            (15, false),
            (16, false),
            (30, true),
        ] {
            for slice in 0..3u8 {
                let mut h = h264_header(n, n, idr, 64);
                h.total_slices = 3;
                h.slice_index = slice;
                bytes.extend(pave_frame(&h, &[slice + 1; 10]));
            }
        }
        let (out, _, stats) = receive(&bytes, 17);
        // 15 and 16 follow a gap without an IDR: they refer to frames never received and are dropped.
        assert_eq!(
            out.iter().map(|a| a.frame_number).collect::<Vec<_>>(),
            vec![10, 11, 30]
        );
        assert_eq!(out[0].data.len(), 30);
        assert_eq!(&out[0].data[10..20], &[2; 10]);
        assert_eq!((stats.gaps, stats.missed), (2, 3 + 13));
        assert_eq!(stats.dropped_before_keyframe, 2);
    }

    #[test]
    fn advertisements_other_codecs_and_huge_claims_are_events_not_frames() {
        let mut bytes = Vec::new();
        let mut ad = h264_header(1, 0, true, 64);
        ad.control = pave::CONTROL_ADVERTISEMENT;
        bytes.extend(ad.write());
        let mut mpeg4 = h264_header(2, 0, true, 64);
        mpeg4.codec = PaveCodec::Mpeg4Visual;
        bytes.extend(pave_frame(&mpeg4, &[9; 40]));
        // A 4 GB claim: resynchronised, nothing allocated for it.
        let mut huge = h264_header(3, 0, true, 64);
        huge.payload_size = u32::MAX;
        let mut w = huge.write();
        w[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
        bytes.extend(w);
        let mut odd = h264_header(4, 0, true, 64);
        odd.header_size = 64;
        let mut w = odd.write();
        w[6..8].copy_from_slice(&9000u16.to_le_bytes());
        bytes.extend(w);
        bytes.extend(stream(&[(5, true), (6, false)], 64));
        let (out, events, _) = receive(&bytes, 50);
        assert_eq!(
            out.iter().map(|a| a.frame_number).collect::<Vec<_>>(),
            vec![5, 6]
        );
        assert!(
            events.contains(&VideoEvent::Codec("MPEG-4 Visual".into())),
            "{events:?}"
        );
        assert!(events.iter().any(
            |e| matches!(e, VideoEvent::BadHeader(w) if w.contains("payload_size 4294967295"))
        ));
        assert!(
            events
                .iter()
                .any(|e| matches!(e, VideoEvent::BadHeader(w) if w.contains("header_size 9000")))
        );
    }

    #[test]
    fn garbage_keeps_the_buffer_bounded() {
        let mut r = VideoReceiver::new();
        let junk: Vec<u8> = (0..1_000_000u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8)
            .collect();
        for c in junk.chunks(4096) {
            r.push(c);
            while r.poll().is_some() {}
            assert!(r.buffered() < 4096 + pave::MAX_HEADER_BYTES);
        }
        assert_eq!(r.stats.frames, 0);
    }

    #[test]
    fn the_latest_queue_drops_back_to_the_newest_idr_and_never_hands_out_a_broken_chain() {
        let au = |n: u32, keyframe: bool| AccessUnit {
            frame_number: n,
            timestamp_ms: n,
            keyframe,
            width: 640,
            height: 360,
            stream_id: 0,
            data: vec![],
        };
        let mut q = LatestQueue::new(4);
        for n in 0..10 {
            q.push(au(n, n == 0 || n == 6));
        }
        // Over 4 at frame 4 with no IDR but the first: cleared, waiting; 5 dropped; 6 (IDR) on.
        let got: Vec<u32> = std::iter::from_fn(|| q.pop())
            .map(|a| a.frame_number)
            .collect();
        assert_eq!(got, vec![6, 7, 8, 9]);
        assert_eq!(q.dropped, 6);
        let mut q = LatestQueue::new(3);
        for (n, k) in [(0, true), (1, false), (2, true), (3, false)] {
            q.push(au(n, k));
        }
        let got: Vec<u32> = std::iter::from_fn(|| q.pop())
            .map(|a| a.frame_number)
            .collect();
        assert_eq!(got, vec![2, 3]);
    }
}
