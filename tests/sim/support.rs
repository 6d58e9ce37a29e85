//! Helpers of the simulated-time tests: the emulated AR.Drone driven directly in simulated time, as a
//! station would (woken by the station's navdata request, then sent a list of AT commands every 30 ms), and
//! what a flight through the link reported.

use std::net::SocketAddr;
use std::time::Duration;

use pvtol_station::link::at::{AtCommand, AtEncoder, Pcmd};
use pvtol_station::mission::Mission;
use pvtol_station::sim::ardrone::{Drive, EmulatedDrone, EmulatorConfig, ToDrone};

/// The station's navdata address the emulator answers.
pub const STATION: &str = "192.168.1.2:5554";

/// The emulator `cfg`, after the station's navdata wake-up reached it (1 ms steps).
pub fn woken(cfg: EmulatorConfig) -> (EmulatedDrone, Drive, AtEncoder) {
    let mut d = EmulatedDrone::new(cfg);
    let mut drive = Drive::new(Duration::from_millis(1));
    let station: SocketAddr = STATION.parse().unwrap();
    drive.round(
        &mut d,
        drive.step,
        [ToDrone::Navdata(station, vec![1, 0, 0, 0])],
        &mut |_, _| {},
        &mut |_, _| {},
    );
    (d, drive, AtEncoder::default())
}

/// Flies the emulator for up to `s` seconds, sending `cmds` every 30 ms; `round` sees the drone and the
/// time and navdata datagrams of every step and stops the flight early by returning false.
pub fn fly_while(
    d: &mut EmulatedDrone,
    drive: &mut Drive,
    enc: &mut AtEncoder,
    cmds: &[AtCommand],
    s: f64,
    mut round: impl FnMut(&EmulatedDrone, Duration, &[Vec<u8>]) -> bool,
) {
    let end = drive.sim_time + Duration::from_secs_f64(s);
    let mut next_cmd = drive.sim_time;
    while drive.sim_time < end {
        let now = drive.sim_time + drive.step;
        let arrived: Vec<ToDrone> = if now >= next_cmd {
            next_cmd = now + Duration::from_millis(30);
            enc.encode(cmds)
                .into_iter()
                .map(|d| ToDrone::At("192.168.1.2:5556".parse().unwrap(), d))
                .collect()
        } else {
            Vec::new()
        };
        let mut out = Vec::new();
        drive.round(d, now, arrived, &mut |_, _| {}, &mut |_, b| out.push(b));
        if !round(d, now, &out) {
            return;
        }
    }
}

/// Flies the emulator for `s` seconds, sending `cmds` every 30 ms; `each` sees every navdata datagram.
pub fn fly(
    d: &mut EmulatedDrone,
    drive: &mut Drive,
    enc: &mut AtEncoder,
    cmds: &[AtCommand],
    s: f64,
    mut each: impl FnMut(&EmulatedDrone, &[u8]),
) {
    fly_while(d, drive, enc, cmds, s, |d, _, out| {
        for b in out {
            each(d, b);
        }
        true
    });
}

/// The emulator `cfg`, taken off (demo navdata asked for) and hovering after 8 s.
pub fn airborne_with(cfg: EmulatorConfig) -> (EmulatedDrone, Drive, AtEncoder) {
    let (mut d, mut drive, mut enc) = woken(cfg);
    fly(
        &mut d,
        &mut drive,
        &mut enc,
        &[
            AtCommand::Config {
                key: "general:navdata_demo".into(),
                value: "TRUE".into(),
            },
            AtCommand::takeoff(),
            AtCommand::Pcmd(Pcmd::HOVER),
        ],
        8.0,
        |_, _| {},
    );
    (d, drive, enc)
}

/// The durations of the smooth moves (bridges into and out of the mission) a flight reported, s.
pub fn bridges_s(rec: &pvtol_station::telemetry::DroneRecorder) -> Vec<f64> {
    rec.events
        .iter()
        .filter_map(|(_, e)| match e {
            pvtol_station::link::events::FlightEvent::SmoothMove { duration_s, .. } => {
                Some(*duration_s)
            }
            _ => None,
        })
        .collect()
}

/// The control ticks at 200 Hz of a mission of `span_s` flown with the bridges `rec` reports, both ends
/// included, give or take the one a bridge's end may add.
pub fn assert_ticks(ticks: u64, span_s: f64, rec: &pvtol_station::telemetry::DroneRecorder) {
    let total = span_s + bridges_s(rec).iter().sum::<f64>();
    let expected = (total * 200.0).floor() as i64 + 1;
    assert!(
        (ticks as i64 - expected).abs() <= 1,
        "{ticks} ticks, expected {expected} for {total} s of mission and bridges"
    );
}

/// What a test's recording says about its flight (a test rig, not reproducible).
pub fn test_info(m: &Mission) -> pvtol_station::telemetry::info::FlightInfo {
    pvtol_station::telemetry::info::FlightInfo::new(
        m,
        &pvtol_station::control::default_gains(),
        "test",
        pvtol_station::telemetry::info::ModelInfo::Window {
            vehicle: "test rig".into(),
            video: false,
        },
    )
}
