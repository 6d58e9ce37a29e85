//! Frame time of the operator's window with its plot history full (6000 rows, two minutes of snapshots) while
//! the flight loop flies the emulated drone behind it: one whole frame through egui_kittest (layout, the
//! panels, the plots and the canvas, without a GPU), and the time our panels take of it (`App::show`).

// The window helpers of the real-time tests, of which this benchmark uses three.
#[allow(dead_code)]
#[path = "../tests/realtime/ui.rs"]
mod ui;

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use pvtol_station::app::panels::History;

fn full_history_frame(c: &mut Criterion) {
    frames(
        c,
        "window frame, full history",
        ui::app_with("ellipse.toml", 1.0),
    );
    // The same with the emulator's camera at 30 fps: each new picture uploaded, the inset drawn.
    let snaps = tempfile::tempdir().unwrap();
    let mut app = ui::app_with_camera("ellipse.toml", snaps.path(), 30.0);
    app.camera.overlay = true;
    frames(c, "window frame, full history, 30 fps camera", app);
}

fn frames(c: &mut Criterion, name: &str, app: pvtol_station::app::App) {
    let mut h = ui::harness(app);
    ui::wait_for(&mut h, "a snapshot", Duration::from_secs(10), |a| {
        a.snapshot.is_some()
    });
    let s = h.state().snapshot.clone().expect("a snapshot");
    for i in 0..History::CAPACITY {
        let mut row = s.clone();
        let t = i as f64 * 0.02;
        row.time_s = t;
        row.estimate[0] = 3.0 * (t * std::f64::consts::PI / 60.0).sin();
        row.estimate[1] = 1.5 - (t * std::f64::consts::PI / 60.0).cos();
        h.state_mut().history.push(&row);
    }
    h.state_mut().frames = Default::default();
    c.bench_function(name, |b| b.iter(|| h.step()));
    let camera = h.state().camera.status();
    println!(
        "{name}: our panels (App::show): {}; camera {:.1} fps, {} frames undecoded",
        h.state().frames.report(),
        camera.fps,
        camera.undecoded
    );
}

criterion_group! {
    name = window;
    config = Criterion::default().sample_size(30).measurement_time(Duration::from_secs(10));
    targets = full_history_frame
}
criterion_main!(window);
