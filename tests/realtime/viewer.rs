//! The stock Rerun viewer opens a recording with the camera and shows a frame of it: a hover flown against
//! `sim-drone` with its camera, saved; then `rerun` (rerun-sdk 0.36.3, which decodes H.264 through an `ffmpeg`
//! 5.1 or newer on the PATH) renders it under Xvfb to a PNG, in which the recording's blueprint puts the front
//! camera first: its sky must be there. `.ci/run` installs the three tools where they are missing.

use std::time::{Duration, Instant};

use crate::common::{RunExt as _, bin};
use crate::sim_drone::SimDroneProcess;

fn on_path(tool: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(tool).is_file()))
}

#[test]
fn the_stock_viewer_decodes_and_shows_a_recorded_camera_frame() {
    for tool in ["rerun", "xvfb-run", "ffmpeg"] {
        assert!(
            on_path(tool),
            "{tool} is not on the PATH: this test opens a recording in the stock viewer (pip install \
             rerun-sdk==0.36.3; apt-get install xvfb mesa-vulkan-drivers ffmpeg; .ci/run installs them)"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("hover.rrd");
    let sim = SimDroneProcess::start(&[]);
    bin()
        .args(["fly", "hover", "--drone", "127.0.0.1"])
        .args(["--at-port", &sim.at_port.to_string()])
        .args(["--navdata-port", &sim.navdata_port.to_string()])
        .args(["--config-port", &sim.config_port.to_string()])
        .args(["--video-port", &sim.video_port.to_string()])
        .arg("--save")
        .arg(&rrd)
        .run_ok();
    drop(sim);
    // The viewer shoots its screenshot ten frames after it starts, while it decodes the video through ffmpeg
    // in the background: with a window test drawing on the other core, the shot came before the first frame
    // three times out of three. The windows under test wait while the viewer has the machine to itself (the
    // lock of `ui::harness`); three attempts all the same, each said.
    let _alone = crate::ui::MACHINE
        .write()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let mut counts = Vec::new();
    for attempt in 1..=3 {
        let shot = dir.path().join(format!("shot-{attempt}.png"));
        let (sky, total) = screenshot_sky(&rrd, &shot, dir.path());
        counts.push(sky);
        if sky > total / 200 {
            return;
        }
        eprintln!("viewer attempt {attempt}: {sky} sky pixels of {total}");
    }
    panic!("sky pixels {counts:?}: the camera's frame was not shown in three attempts");
}

/// The stock viewer's screenshot of `rrd` to `shot` under Xvfb: the sky-coloured pixels in it, and all of them.
fn screenshot_sky(
    rrd: &std::path::Path,
    shot: &std::path::Path,
    runtime_dir: &std::path::Path,
) -> (usize, usize) {
    let mut viewer = std::process::Command::new("xvfb-run")
        .args([
            "-a",
            "-s",
            "-screen 0 1400x900x24",
            "rerun",
            "--port",
            "auto",
        ])
        .args(["--window-size", "1400x900", "--screenshot-to"])
        .arg(shot)
        .arg(rrd)
        .env("XDG_RUNTIME_DIR", runtime_dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // The viewer may panic on its way out after saving: the PNG is what counts.
    let t0 = Instant::now();
    while viewer.try_wait().unwrap().is_none() && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(200));
    }
    let _ = viewer.kill();
    let _ = viewer.wait();
    let d = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(shot).unwrap_or_else(|e| panic!("no screenshot from the viewer: {e}")),
    ));
    let mut r = d.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    // The emulated sky (light blue) appears only in a decoded camera frame: the viewer's own colours are
    // dark greys and saturated accents.
    let sky = buf[..info.buffer_size()]
        .chunks(channels)
        .filter(|p| {
            let (r, g, b) = (i32::from(p[0]), i32::from(p[1]), i32::from(p[2]));
            b > r + 25 && b > 200 && g > 170
        })
        .count();
    (sky, (info.width * info.height) as usize)
}
