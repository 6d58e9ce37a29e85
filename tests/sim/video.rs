//! The drone's camera stream: real PaVE captures from public client libraries read through the receiver
//! where this machine has them (their figures as their sources give them), in pieces of every size.

use pvtol_station::link::video::{AccessUnit, VideoEvent, VideoItem, VideoReceiver, VideoStats};

use crate::common;

fn read(bytes: &[u8], piece: usize) -> (Vec<AccessUnit>, Vec<VideoEvent>, VideoStats, u64) {
    let mut r = VideoReceiver::new();
    let (mut frames, mut events) = (Vec::new(), Vec::new());
    for c in bytes.chunks(piece) {
        r.push(c);
        while let Some(i) = r.poll() {
            match i {
                VideoItem::Frame(f) => frames.push(f),
                VideoItem::Event(e) => events.push(e),
            }
        }
    }
    let pave = frames.len() as u64 + r.stats.dropped_before_keyframe;
    (frames, events, r.stats, pave)
}

#[test]
fn node_ar_drones_capture_joined_mid_gop_starts_at_its_first_idr() {
    let Some(p) = common::fixture("video/node-ar-drone_pave.bin") else {
        return;
    };
    let bytes = std::fs::read(p).unwrap();
    for piece in [1, 7, 1460, bytes.len()] {
        let (frames, events, stats, pave) = read(&bytes, piece);
        eprintln!("node-ar-drone pave.bin in {piece} B pieces: {stats:?}");
        // 20 PaVE frames with 64-byte headers, 2 IDR; three P frames before the first IDR are dropped.
        assert_eq!(pave, 20, "{stats:?}");
        assert_eq!(stats.dropped_before_keyframe, 3);
        assert_eq!(stats.keyframes, 2);
        assert!(frames[0].keyframe);
        assert!(events.contains(&VideoEvent::FirstKeyframe { dropped: 3 }));
        // An IDR payload: the SPS (14 B with its 4-byte start code, as the header's sps_size says) and the
        // PPS (10 B) before the IDR slice (NAL type 5).
        let idr = &frames[0].data;
        assert_eq!(&idr[..5], &[0, 0, 0, 1, 0x67]);
        assert_eq!(&idr[14..19], &[0, 0, 0, 1, 0x68]);
        assert_eq!(&idr[24..29], &[0, 0, 0, 1, 0x65]);
        assert!(stats.gaps >= 1, "the jump 17368 -> 17563: {stats:?}");
        assert_eq!(stats.skipped_bytes, 0);
    }
}

#[test]
fn captures_with_68_byte_headers_read_whole() {
    for (rel, want_frames, want_idr) in [
        ("video/node-ar-drone_pave-68.bin", 5, None),
        ("video/python-ardrone_ardrone2_video_example.capture", 56, Some(4)),
    ] {
        let Some(p) = common::fixture(rel) else {
            continue;
        };
        let bytes = std::fs::read(p).unwrap();
        let (frames, _, stats, pave) = read(&bytes, 1000);
        eprintln!("{rel}: {stats:?}, first {}x{}", frames[0].width, frames[0].height);
        assert_eq!(pave, want_frames, "{rel}: {stats:?}");
        assert!(frames[0].keyframe, "{rel} starts at an IDR");
        // Every header_size skipped whole: nothing is skipped between frames (python-ardrone's capture ends
        // with one stray byte after its last frame).
        let trailing = usize::from(rel.ends_with(".capture"));
        assert_eq!(stats.skipped_bytes as usize, trailing, "{rel}");
        if let Some(n) = want_idr {
            assert_eq!(stats.keyframes, n);
            assert_eq!((frames[0].width, frames[0].height), (640, 360));
            assert_eq!(&frames[0].data[4..8], &[0x67, 0x42, 0x80, 0x1e], "Baseline 3.0");
        }
    }
}
