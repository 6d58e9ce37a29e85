//! The video link's tokio edge against a real TCP server on loopback: a stream served in odd pieces, a
//! connection dropped mid-frame and taken up again a second later from an IDR, a stall reported, and a
//! consumer that never reads dropping frames instead of growing.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use pvtol_station::link::video::tcp::{self, VideoLinkItem};
use pvtol_station::link::video::{VideoItem, h264_header, pave_frame};
use tokio::io::AsyncWriteExt as _;

/// Frames `from..to`, an IDR every 15, 600-byte payloads.
fn frames(from: u32, to: u32) -> Vec<u8> {
    let mut out = Vec::new();
    for n in from..to {
        let idr = n % 15 == 0;
        let mut p = vec![0, 0, 0, 1, if idr { 0x65 } else { 0x41 }];
        p.extend(std::iter::repeat_n((n % 200) as u8 | 1, 600));
        out.extend(pave_frame(&h264_header(n, n * 33, idr, 68), &p));
    }
    out
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap()
}

#[test]
fn the_video_link_reads_reconnects_from_an_idr_and_reports_a_stall() {
    runtime().block_on(async {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        let server = tokio::spawn(async move {
            // First connection: frames 0..40 in 1000-byte pieces, then cut in the middle of frame 40.
            let (mut s, _) = listener.accept().await.unwrap();
            let bytes = frames(0, 41);
            let cut = bytes.len() - 300;
            for piece in bytes[..cut].chunks(1000) {
                s.write_all(piece).await.unwrap();
            }
            drop(s);
            // Second: joined mid-GOP (frames 50..80: P frames to the IDR at 60), then silence.
            let (mut s, _) = listener.accept().await.unwrap();
            s.write_all(&frames(50, 80)).await.unwrap();
            tokio::time::sleep(Duration::from_secs(4)).await;
        });
        let (tx, mut rx) = tokio::sync::mpsc::channel(256);
        let stop = Arc::new(AtomicBool::new(false));
        let link = tokio::spawn(tcp::run(addr, tx, stop.clone()));
        let t0 = Instant::now();
        let (mut numbers, mut log) = (Vec::new(), Vec::new());
        let mut lost_at = None;
        let mut reconnected_at = None;
        while t0.elapsed() < Duration::from_secs(8) {
            let Ok(Some(item)) = tokio::time::timeout(Duration::from_secs(3), rx.recv()).await
            else {
                break;
            };
            match item {
                VideoLinkItem::Video(VideoItem::Frame(au)) => numbers.push(au.frame_number),
                VideoLinkItem::Lost(why) => {
                    lost_at.get_or_insert(Instant::now());
                    log.push(format!("lost: {why}"));
                }
                VideoLinkItem::Connected => {
                    if lost_at.is_some() {
                        reconnected_at.get_or_insert(Instant::now());
                    }
                    log.push("connected".into());
                }
                VideoLinkItem::Stalled => {
                    log.push("stalled".into());
                    break;
                }
                _ => {}
            }
        }
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        link.abort();
        server.abort();
        // 0..40 whole (40 was cut), then from the IDR at 60 after the reconnection.
        let want: Vec<u32> = (0..40).chain(60..80).collect();
        assert_eq!(numbers, want, "{log:?}");
        assert!(
            log[0] == "connected" && log.iter().any(|l| l.contains("closed the connection")),
            "{log:?}"
        );
        let pause = reconnected_at.unwrap() - lost_at.unwrap();
        assert!(
            (Duration::from_millis(900)..Duration::from_millis(2500)).contains(&pause),
            "reconnected {pause:?} after the drop"
        );
        assert_eq!(log.last().map(String::as_str), Some("stalled"), "{log:?}");
    });
}

#[test]
fn a_consumer_that_does_not_read_costs_dropped_frames_not_memory() {
    runtime().block_on(async {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        // 3000 frames (about 2 MB) as fast as loopback takes them.
        let server = tokio::spawn(async move {
            let (mut s, _) = listener.accept().await.unwrap();
            s.write_all(&frames(0, 3000)).await.unwrap();
            tokio::time::sleep(Duration::from_secs(5)).await;
        });
        let (tx, mut rx) = tokio::sync::mpsc::channel(8);
        let stop = Arc::new(AtomicBool::new(false));
        let link = tokio::spawn(tcp::run(addr, tx, stop.clone()));
        // Not read for a second: the channel holds at most its 8.
        tokio::time::sleep(Duration::from_secs(1)).await;
        let mut frames_seen = Vec::new();
        let mut last_stats = None;
        // Read until the stall after the last byte (the counts come with it).
        while let Ok(Some(item)) = tokio::time::timeout(Duration::from_secs(4), rx.recv()).await {
            match item {
                VideoLinkItem::Video(VideoItem::Frame(au)) => frames_seen.push(au),
                VideoLinkItem::Stats(s) => last_stats = Some(s),
                VideoLinkItem::Stalled => break,
                _ => {}
            }
        }
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        link.abort();
        server.abort();
        let stats = last_stats.expect("the counts");
        assert_eq!(
            stats.frames, 3000,
            "the receiver read every frame: {stats:?}"
        );
        assert!(
            frames_seen.len() < 3000,
            "frames were dropped, not queued: {}",
            frames_seen.len()
        );
        // What arrived after a drop starts at an IDR: every chain handed out decodes.
        for w in frames_seen.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            assert!(
                b.frame_number == a.frame_number + 1 || b.keyframe,
                "{} then {}",
                a.frame_number,
                b.frame_number
            );
        }
    });
}

/// `sim-drone`'s staged camera faults, read by the station's video link: 68-byte headers, a station joining
/// mid-frame and mid-GOP, a stall, a dropped connection taken up again; every frame handed out decodes.
#[test]
fn sim_drone_stages_the_cameras_faults_and_the_link_rides_them_out() {
    let sim = crate::sim_drone::SimDroneProcess::start(&[
        "--video-header-68",
        "--video-join-mid-frame",
        "--video-stall-at",
        "1.5",
        "--video-stall-for",
        "2.5",
        "--video-drop-every",
        "5",
    ]);
    let addr: std::net::SocketAddr = ([127, 0, 0, 1], sim.video_port).into();
    let items = runtime().block_on(async {
        let (tx, mut rx) = tokio::sync::mpsc::channel(512);
        let stop = Arc::new(AtomicBool::new(false));
        let link = tokio::spawn(tcp::run(addr, tx, stop.clone()));
        let mut items = Vec::new();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(8) {
            if let Ok(Some(item)) = tokio::time::timeout(Duration::from_secs(1), rx.recv()).await {
                items.push((t0.elapsed(), item));
            }
        }
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        drop(rx);
        let _ = link.await;
        items
    });
    let at = |f: &dyn Fn(&VideoLinkItem) -> bool| -> Vec<Duration> {
        items
            .iter()
            .filter(|(_, i)| f(i))
            .map(|(t, _)| *t)
            .collect()
    };
    let connected = at(&|i| matches!(i, VideoLinkItem::Connected));
    let lost = at(&|i| matches!(i, VideoLinkItem::Lost(_)));
    let stalled = at(&|i| matches!(i, VideoLinkItem::Stalled));
    assert_eq!(
        connected.len(),
        2,
        "connected once, and again after the drop: {items:?}"
    );
    assert_eq!(lost.len(), 1, "{lost:?}");
    assert!(
        lost[0] < connected[1],
        "the second connection follows the loss"
    );
    assert_eq!(stalled.len(), 1, "the stall reported once: {stalled:?}");
    // Joined mid-frame: bytes skipped to the next header, and nothing shown before an IDR.
    let skipped: usize = items
        .iter()
        .filter_map(|(_, i)| match i {
            VideoLinkItem::Video(VideoItem::Event(
                pvtol_station::link::video::VideoEvent::Skipped(n),
            )) => Some(*n),
            _ => None,
        })
        .sum();
    assert!(skipped > 0, "the half frame a join starts with is skipped");
    let frames: Vec<&pvtol_station::link::video::AccessUnit> = items
        .iter()
        .filter_map(|(_, i)| match i {
            VideoLinkItem::Video(VideoItem::Frame(au)) => Some(au),
            _ => None,
        })
        .collect();
    assert!(frames.len() > 20, "{} frames", frames.len());
    // After each connection, the first frame is an IDR, and all of them decode.
    let mut decoder = openh264::decoder::Decoder::new().unwrap();
    let mut expect_idr = true;
    let mut decoded = 0;
    for (_, i) in &items {
        match i {
            VideoLinkItem::Connected => {
                expect_idr = true;
                decoder = openh264::decoder::Decoder::new().unwrap();
            }
            VideoLinkItem::Video(VideoItem::Frame(au)) => {
                if expect_idr {
                    assert!(au.keyframe, "frame {} after a connection", au.frame_number);
                    expect_idr = false;
                }
                if decoder.decode(&au.data).unwrap().is_some() {
                    decoded += 1;
                }
            }
            _ => {}
        }
    }
    assert!(
        decoded >= frames.len() - 2,
        "{decoded} of {} decoded",
        frames.len()
    );
}
