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
