//! The window's camera against the in-process emulator's, which serves PaVE-framed H.264 on a loopback TCP
//! port as a drone does on 5555: the picture decoded and drawn, its figures, the front/bottom switch through
//! the drone's configuration, a snapshot, the swap, and the frames in the window's recording.

use std::time::Duration;

use egui_kittest::kittest::Queryable;

use crate::ui::{self, wait_for};
use pvtol_station::app::flight_loop::Command;

#[test]
fn the_window_shows_switches_snapshots_and_records_the_emulators_camera() {
    let dir = tempfile::tempdir().unwrap();
    let snaps = dir.path().join("snaps");
    let mut h = ui::harness(ui::app_with_camera("square3d.toml", &snaps, 15.0));
    wait_for(&mut h, "a picture", Duration::from_secs(20), |a| {
        a.camera.shown().is_some() && a.camera.status().fps > 0.0
    });
    let rrd = dir.path().join("flight.rrd");
    h.state().flight.send(Command::Record(Some(rrd.clone())));
    ui::take_off(&mut h);
    // About 15 frames a second (the emulator's), a bit rate, a latency within a frame period or two.
    wait_for(&mut h, "a second of frames", Duration::from_secs(10), |a| {
        a.camera.status().fps > 10.0
    });
    let s = h.state().camera.status();
    assert!(s.fps < 17.0, "{s:?}");
    assert!(s.bitrate_bps > 1e3 && s.bitrate_bps < 4e6, "{s:?}");
    assert!(s.latency_ms >= 0.0 && s.latency_ms < 500.0, "{s:?}");
    assert_eq!(s.undecoded, 0, "{s:?}");
    let pic = h.state().camera.shown().unwrap().clone();
    assert_eq!(pic.image.size, [640, 360]);
    // In the air the front camera sees sky over ground: the top row bluer than the bottom one.
    let px = |x: usize, y: usize| pic.image.pixels[y * 640 + x];
    assert!(
        px(320, 5).b() > px(320, 5).r() + 20,
        "sky at the top: {:?}",
        px(320, 5)
    );
    assert!(
        px(320, 354).b() < px(320, 354).g(),
        "ground at the bottom: {:?}",
        px(320, 354)
    );
    // The bottom camera, through the drone's configuration: read back, and the picture is all ground.
    ui::click_in_view(&mut h, "Bottom camera");
    wait_for(
        &mut h,
        "the bottom camera read back",
        Duration::from_secs(10),
        |a| {
            a.log.lines.iter().any(|l| {
                l.text
                    .contains("video:video_channel = 1: the bottom camera")
            })
        },
    );
    let switched = h.state().camera.shown().unwrap().seq;
    wait_for(
        &mut h,
        "the bottom camera's picture",
        Duration::from_secs(10),
        |a| {
            a.camera.shown().is_some_and(|p| {
                p.seq > switched + 20 && {
                    let c = p.image.pixels[5 * 640 + 320];
                    c.b() < c.g()
                }
            })
        },
    );
    // A snapshot: a PNG of the picture shown, and a second one beside it, not over it.
    ui::click_in_view(&mut h, "Snapshot");
    ui::click_in_view(&mut h, "Snapshot");
    h.step();
    let mut files: Vec<_> = std::fs::read_dir(&snaps)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert_eq!(files.len(), 2, "{files:?}");
    let d = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&files[0]).unwrap(),
    ));
    let info = d.read_info().unwrap();
    assert_eq!((info.info().width, info.info().height), (640, 360));
    assert!(
        h.query_by_label_contains("snapshot saved:").is_some(),
        "the panel says where"
    );
    // The camera large, the XZ view in its corner, and back.
    ui::click_in_view(&mut h, "Show the camera large");
    assert!(h.state().camera.swapped);
    assert!(h.query_by_label("Swap").is_some());
    h.get_by_label("Swap").click();
    h.step();
    h.step();
    assert!(!h.state().camera.swapped);
    // The recording holds both cameras' frames, IDR first in each.
    h.state().flight.send(Command::Record(None));
    h.step();
    std::thread::sleep(Duration::from_millis(300));
    h.step();
    let r = pvtol_station::readback::read(&rrd).unwrap();
    for cam in ["camera/front", "camera/bottom"] {
        let t = r
            .video
            .get(cam)
            .unwrap_or_else(|| panic!("{cam}: {:?}", r.video.keys()));
        let f = t.facts();
        assert!(f.frames > 10 && f.keyframes >= 1, "{cam}: {f:?}");
        assert!(t.samples[0].1, "{cam} starts at an IDR");
    }
}
