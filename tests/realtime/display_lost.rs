//! The window's process ending under it while a drone over UDP is in the air, as Xlib ends it when the display
//! connection breaks (`exit(1)` from inside the C library, past every Rust frame): the exit hook lands the
//! drone before the process goes.
//!
//! The test runs itself twice: as the parent it serves `sim-drone` on loopback and starts this same test
//! binary as a child on this test alone; the child opens the window (egui_kittest, no display needed) on that
//! drone, takes off from the button and then calls `exit(1)` as Xlib does.

use crate::sim_drone::SimDrone;
use crate::ui::{harness, take_off};

use std::io::Read;
use std::time::{Duration, Instant};

use pvtol_station::app::flight_loop::Connection;
use pvtol_station::app::{App, AppConfig};
use pvtol_station::link::navdata::ControlState;
use pvtol_station::link::udp::DroneAddress;

/// The child's instructions: the drone's ports, "AT,NAVDATA,CONFIG".
const CHILD: &str = "PVTOL_TEST_DISPLAY_LOST_DRONE";
const HOVERING: &str = "child: the drone hovers; ending the process as Xlib does";

#[test]
fn a_process_ending_in_flight_lands_the_drone_over_udp_first() {
    match std::env::var(CHILD) {
        Ok(ports) => child(&ports),
        Err(_) => parent(),
    }
}

fn parent() {
    let sim = SimDrone::start();
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "display_lost::a_process_ending_in_flight_lands_the_drone_over_udp_first",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(
            CHILD,
            format!("{},{},{}", sim.at_port, sim.navdata_port, sim.config_port),
        )
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(90) {
            let _ = child.kill();
            panic!("the child did not end within 90 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    // Read at the moment the process has gone: the landing came before the end, not after.
    let state = sim.control_state();
    let stderr = reader.join().unwrap();
    assert!(
        stderr.contains(HOVERING),
        "the child flew before it ended: {stderr}"
    );
    assert_eq!(status.code(), Some(1), "exit(1) as Xlib's: {stderr}");
    assert!(
        stderr.contains("landing a drone in the air first")
            && stderr.contains("AR.Drone at 127.0.0.1")
            && stderr.contains(": landed"),
        "the terminal hears of the landing: {stderr}"
    );
    assert_eq!(
        state,
        ControlState::Landed,
        "the drone is down when the process is gone: {stderr}"
    );
}

fn child(ports: &str) {
    let p: Vec<u16> = ports.split(',').map(|p| p.parse().unwrap()).collect();
    let drone = DroneAddress {
        ip: [127, 0, 0, 1].into(),
        at_port: p[0],
        navdata_port: p[1],
        config_port: p[2],
    };
    let mut app = App::new(AppConfig {
        mission_path: std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("missions/ellipse.toml"),
        gains: pvtol_station::control::default_gains(),
        gains_path: None,
        drone: None,
        live: None,
        viewer: "none".into(),
        web_url: None,
        speed: 1.0,
        connect: Connection::Drone(drone),
        emulator: Default::default(),
        gamepad_path: std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-gamepad.toml"),
        video_port: None,
        emulator_fps: 15.0,
        snapshot_dir: std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("snapshots"),
    })
    .unwrap();
    // What `run_window` does before it opens the window.
    pvtol_station::app::land_on_process_exit(&mut app);
    let mut h = harness(app);
    take_off(&mut h);
    eprintln!("{HOVERING}");
    // SAFETY: exit runs the C library's exit hooks, then ends the process, as Xlib's I/O error handler does.
    unsafe { libc::exit(1) }
}
