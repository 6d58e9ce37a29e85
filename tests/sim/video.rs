//! The drone's camera stream: real PaVE captures from public client libraries read through the receiver
//! where this machine has them (their figures as their sources give them), in pieces of every size.

use pvtol_station::link::video::{AccessUnit, VideoEvent, VideoItem, VideoReceiver, VideoStats};

use crate::common;
use pvtol_station::readback;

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
        (
            "video/python-ardrone_ardrone2_video_example.capture",
            56,
            Some(4),
        ),
    ] {
        let Some(p) = common::fixture(rel) else {
            continue;
        };
        let bytes = std::fs::read(p).unwrap();
        let (frames, _, stats, pave) = read(&bytes, 1000);
        eprintln!(
            "{rel}: {stats:?}, first {}x{}",
            frames[0].width, frames[0].height
        );
        assert_eq!(pave, want_frames, "{rel}: {stats:?}");
        assert!(frames[0].keyframe, "{rel} starts at an IDR");
        // Every header_size skipped whole: nothing is skipped between frames (python-ardrone's capture ends
        // with one stray byte after its last frame).
        let trailing = usize::from(rel.ends_with(".capture"));
        assert_eq!(stats.skipped_bytes as usize, trailing, "{rel}");
        if let Some(n) = want_idr {
            assert_eq!(stats.keyframes, n);
            assert_eq!((frames[0].width, frames[0].height), (640, 360));
            assert_eq!(
                &frames[0].data[4..8],
                &[0x67, 0x42, 0x80, 0x1e],
                "Baseline 3.0"
            );
        }
    }
}

/// A stream shaped as the drone's (64-byte headers, an IDR every 15 frames, Annex B payloads), for machines
/// without the captures.
fn synthetic_stream(n: u32) -> Vec<u8> {
    use pvtol_station::link::video::{h264_header, pave_frame};
    let mut out = Vec::new();
    for k in 0..n {
        let idr = k % 15 == 0;
        let mut p = vec![0, 0, 0, 1, if idr { 0x65 } else { 0x41 }];
        p.extend(std::iter::repeat_n(
            (k % 250) as u8 | 1,
            900 + k as usize % 40,
        ));
        out.extend(pave_frame(&h264_header(1000 + k, k * 33, idr, 64), &p));
    }
    out
}

#[test]
fn a_flight_with_video_records_it_and_check_and_export_read_it_back() {
    use common::RunExt as _;
    use pvtol_station::control::default_gains;
    use pvtol_station::link::flight::{DroneFlight, FlightConfig};
    use pvtol_station::sim::inproc::InProcess;
    use pvtol_station::telemetry::{self, DroneRecorder, Targets, Telemetry};
    let dir = common::scratch("video-recording");
    // The real capture where this machine has it (56 frames, 4 IDR), else a stream of its shape.
    let bytes = common::fixture("video/python-ardrone_ardrone2_video_example.capture")
        .map(|p| std::fs::read(p).unwrap())
        .unwrap_or_else(|| synthetic_stream(56));
    let (frames, _, stats, _) = read(&bytes, 4096);
    let m = common::mission("hover.toml");
    let rrd = dir.join("hover-video.rrd");
    let stream = telemetry::open_stream(
        &Targets {
            save: Some(rrd.clone()),
            connect: None,
        },
        &m.name,
    )
    .unwrap();
    let tel = Telemetry::new(stream, &m, &crate::support::test_info(&m)).unwrap();
    let mut rec = DroneRecorder::new(m.settle_time_s, Some(tel));
    let flight = DroneFlight::new(
        &m,
        default_gains(),
        FlightConfig::default(),
        InProcess::drone_navdata_addr(),
    );
    let mut rig = InProcess::new(flight, Default::default(), Default::default(), 1);
    rig.run(&mut rec, std::time::Duration::from_secs(60))
        .unwrap();
    // The frames as they would have arrived, at 30 fps from 2 s on the link's clock.
    let t = rec.telemetry.as_mut().unwrap();
    for (k, au) in frames.iter().enumerate() {
        t.video_frame(2_000_000_000 + k as i64 * 33_333_333, "front", au);
    }
    rec.finish();
    let back = readback::read(&rrd).unwrap();
    let track = &back.video["camera/front"];
    let v = track.facts();
    assert_eq!(v.frames, frames.len());
    assert_eq!(v.keyframes as u64, stats.keyframes);
    assert!((v.fps - 30.0).abs() < 0.01, "{v:?}");
    assert_eq!(v.gaps, 0);
    assert_eq!(v.bytes as u64, stats.bytes);
    // Sample for sample the access units, a keyframe first.
    assert!(track.samples[0].1, "the first sample is a keyframe");
    for (s, au) in track.samples.iter().zip(&frames) {
        assert_eq!((s.1, &s.2), (au.keyframe, &au.data));
    }
    // `check` reports it; `export` writes it as raw H.264, the access units one after the other.
    let out = common::bin().arg("check").arg(&rrd).run_ok();
    let text = String::from_utf8_lossy(&out.stdout);
    let line = format!(
        "video camera/front: {} frames ({} keyframes) over {:.1} s, 30.0 fps, 0 gaps",
        frames.len(),
        stats.keyframes,
        v.duration_s
    );
    assert!(text.contains(&line), "{text}");
    let csv = dir.join("csv");
    common::bin()
        .arg("export")
        .arg(&rrd)
        .arg("--csv")
        .arg(&csv)
        .run_ok();
    let h264 = std::fs::read(csv.join("camera-front.h264")).unwrap();
    let want: Vec<u8> = frames.iter().flat_map(|a| a.data.iter().copied()).collect();
    assert_eq!(h264, want);
}

#[test]
fn the_emulated_camera_films_its_world_in_h264_that_decodes_to_sky_over_ground() {
    use pvtol_station::sim::camera::{CameraFilm, CameraPose, HEIGHT, WIDTH};
    let mut film = CameraFilm::new(15.0, 1_000_000).unwrap();
    film.header_size = 68;
    let mut bytes = Vec::new();
    // Hovering at 1 m, level, then rolled 10 deg right: the horizon tilts.
    for k in 0..30u32 {
        let pose = CameraPose {
            pos: [0.0, 0.0, 1.0],
            phi: if k < 20 { 0.0 } else { 10f64.to_radians() },
            ..Default::default()
        };
        bytes.extend(film.frame(&pose, k * 66).unwrap().unwrap_or_default());
    }
    let (frames, _, stats, _) = read(&bytes, 1460);
    assert_eq!(frames.len(), 30, "{stats:?}");
    assert_eq!(stats.keyframes, 2, "an IDR every 15 frames: {stats:?}");
    assert!(frames[0].keyframe && frames[15].keyframe);
    let mut decoder = openh264::decoder::Decoder::new().unwrap();
    let mut rgb = vec![0u8; WIDTH * HEIGHT * 3];
    let mut level = None;
    let mut rolled = None;
    for (k, au) in frames.iter().enumerate() {
        let Some(pic) = decoder.decode(&au.data).unwrap() else {
            continue;
        };
        use openh264::formats::YUVSource as _;
        assert_eq!(pic.dimensions(), (WIDTH, HEIGHT));
        pic.write_rgb8(&mut rgb);
        let luma = |x: usize, y: usize| {
            let i = (y * WIDTH + x) * 3;
            (u32::from(rgb[i]) + u32::from(rgb[i + 1]) + u32::from(rgb[i + 2])) / 3
        };
        // Columns at a fifth and four fifths across: where the picture turns from sky (blue over red) to
        // ground (the haze makes the far ground as bright as the sky: told apart by hue).
        let sky_at = |x: usize, y: usize| {
            let i = (y * WIDTH + x) * 3;
            u32::from(rgb[i + 2]) > u32::from(rgb[i]) + 20
        };
        let edge = |x: usize| (0..HEIGHT).find(|&y| !sky_at(x, y)).unwrap_or(HEIGHT);
        if k == 10 {
            level = Some((
                edge(WIDTH / 5),
                edge(4 * WIDTH / 5),
                luma(WIDTH / 2, 10),
                luma(WIDTH / 2, HEIGHT - 10),
            ));
        }
        if k == 29 {
            rolled = Some((edge(WIDTH / 5), edge(4 * WIDTH / 5)));
        }
    }
    let (l, r, sky, ground) = level.expect("frame 10 decoded");
    eprintln!("level: horizon at rows {l} and {r}, sky {sky}, ground {ground}; rolled: {rolled:?}");
    // Level at 1 m: the horizon across the middle, sky bright above and the ground darker below.
    assert!(
        l.abs_diff(HEIGHT / 2) < 12 && r.abs_diff(HEIGHT / 2) < 12,
        "{l} {r}"
    );
    assert!(sky > 150 && ground < 140, "sky {sky}, ground {ground}");
    // Rolled right side down: the camera's right looks lower, so the horizon stands higher on the right of
    // the picture than on its left (as an attitude indicator's turns counter-clockwise in a right bank):
    // tan 10 deg across the 384 px between the two columns: about 68 rows.
    let (rl, rr) = rolled.expect("frame 29 decoded");
    assert!(rr + 50 < rl && rr + 90 > rl, "rolled: {rl} {rr}");
}
