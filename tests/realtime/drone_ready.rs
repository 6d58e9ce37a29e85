//! Readiness for a real AR.Drone, on loopback with the emulated drone: its configuration set and read back,
//! the pre-flight checks with their reasons, the reset of an emergency, and a motor cutout in flight.

use crate::common;
use crate::sim_drone::{SimDrone, SimDroneProcess};
use common::*;

use pvtol_station::control::default_gains;
use pvtol_station::control::inputs::drone_pitch_from_paper_theta;
use pvtol_station::link::events::FlightEvent;
use pvtol_station::link::flight::{DroneFlight, FlightConfig};
use pvtol_station::link::udp;
use pvtol_station::mission::Mission;
use pvtol_station::sim::ardrone::EmulatorConfig;
use pvtol_station::telemetry::DroneRecorder;

/// A short mission that pitches: up to 1 m, a metre forward in 2 s, back down.
fn forward_and_back(dir: &std::path::Path) -> Mission {
    let path = dir.join("forward.toml");
    std::fs::write(
        &path,
        "name = \"forward\"\n[[segment]]\nkind = \"takeoff\"\naltitude_m = 1.0\n\
         [[segment]]\nkind = \"waypoints\"\ntransition_s = 2.0\n\
         points = [{ x = 0.0, z = 1.0, hold_s = 1.0 }, { x = 1.0, z = 1.0, hold_s = 1.0 }]\n\
         [[segment]]\nkind = \"land\"\n",
    )
    .unwrap();
    Mission::load(&path).unwrap()
}

#[test]
fn a_drone_whose_owner_raised_its_tilt_limit_takes_the_stations_and_pitches_as_the_controller_asks()
{
    // The phone app allows a tilt limit up to 0.52 rad; the mission asks for the default 0.2094.
    let sim = SimDrone::start_with(EmulatorConfig {
        euler_angle_max_rad: 0.52,
        ..Default::default()
    });
    let dir = scratch("ready-tilt");
    let m = forward_and_back(&dir);
    let mut flight = DroneFlight::new(
        &m,
        default_gains(),
        FlightConfig::default(),
        sim.address().navdata(),
    );
    let mut rec = DroneRecorder::new(m.settle_time_s, None);
    rec.ticks = Some(Vec::new());
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
        .block_on(udp::fly(
            &mut flight,
            sim.address(),
            &mut rec,
            None,
            std::future::pending(),
        ))
        .unwrap();
    assert!(flight.error().is_none(), "{:?}", flight.error());
    // The drone now has the station's limit, and says so in its dump; the conversion divides by it.
    let tilt = sim.drone.lock().unwrap().cfg.euler_angle_max_rad;
    assert!(
        (tilt - 0.2094).abs() < 1e-6,
        "the drone's tilt limit is {tilt}"
    );
    assert!(rec.events.iter().any(|(_, e)| matches!(
        e,
        FlightEvent::DroneConfigured(c) if c.euler_angle_max == 0.2094
    )));
    assert_eq!(flight.inner_loop_model().euler_angle_max_rad, 0.2094);
    // Every PCMD the drone flew: its pitch (the command times the drone's own limit) is what the controller
    // asked for, to 0.1 degree.
    let ticks = rec.ticks.unwrap();
    let mut worst: f64 = 0.0;
    let mut largest: f64 = 0.0;
    for t in ticks
        .iter()
        .filter(|t| t.sent.flag != 0 && t.inputs.pitch.abs() < 0.999)
    {
        let commanded = (f64::from(t.sent.pitch) * tilt).to_degrees();
        let asked = drone_pitch_from_paper_theta(t.inputs.theta_cmd_rad).to_degrees();
        worst = worst.max((commanded - asked).abs());
        largest = largest.max(asked.abs());
    }
    eprintln!(
        "commanded vs asked pitch: worst {worst:.2e} deg over pitches up to {largest:.2} deg"
    );
    assert!(
        worst < 0.1,
        "commanded and asked pitch differ by {worst} deg"
    );
    assert!(largest > 1.0, "the mission pitched: at most {largest} deg");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `fly missions/hover.toml` at `sim` with `extra` arguments: the exit code and the JSON report.
fn fly_hover(sim: &SimDroneProcess, extra: &[&str]) -> (Option<i32>, serde_json::Value, String) {
    let out = bin()
        .args(["fly", "missions/hover.toml", "--json"])
        .args(sim.drone_args())
        .args(extra)
        .output()
        .unwrap();
    (
        out.status.code(),
        serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn events(report: &serde_json::Value) -> Vec<(String, f64, String)> {
    report["events"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|e| {
            (
                e["event"].as_str().unwrap_or_default().to_owned(),
                e["link_s"].as_f64().unwrap_or(f64::NAN),
                e["text"].as_str().unwrap_or_default().to_owned(),
            )
        })
        .collect()
}

#[test]
fn a_drone_that_keeps_its_own_value_is_not_flown_and_the_key_is_named() {
    let sim = SimDroneProcess::start(&[
        "--euler-angle-max",
        "0.52",
        "--refuse-config",
        "euler_angle_max",
    ]);
    let (code, report, stderr) = fly_hover(&sim, &[]);
    assert_eq!(code, Some(1), "{report}\n{stderr}");
    let ev = events(&report);
    assert!(
        ev.iter().all(|(k, _, _)| k != "takeoff_commanded"),
        "{ev:?}"
    );
    let (_, _, text) = ev.iter().find(|(k, _, _)| k == "failed").unwrap();
    assert!(
        text.contains(
            "the drone did not take control:euler_angle_max: sent 0.209400, the drone reports 5.2000000e-1"
        ),
        "{text}"
    );
}

#[test]
fn a_drone_booted_in_emergency_is_refused_at_once_then_reset_and_flown() {
    let sim = SimDroneProcess::start(&["--boot-emergency", "cutout"]);
    let (code, report, stderr) = fly_hover(&sim, &[]);
    assert_eq!(code, Some(1), "{report}\n{stderr}");
    let ev = events(&report);
    let first = ev
        .iter()
        .find(|(k, _, _)| k == "navdata_flowing")
        .unwrap()
        .1;
    let (_, at, text) = ev.iter().find(|(k, _, _)| k == "failed").unwrap();
    assert!(
        text.contains("take-off refused: emergency") && text.contains("motor cutout (22)"),
        "{text}"
    );
    assert!(
        at - first < 1.0,
        "refused {} s after the first navdata",
        at - first
    );
    assert!(ev.iter().all(|(k, _, _)| k != "takeoff_commanded"));
    // The same drone, reset first: then it flies the hover mission.
    let (code, report, stderr) = fly_hover(&sim, &["--reset-emergency"]);
    assert_eq!(code, Some(0), "{report}\n{stderr}");
    let kinds: Vec<String> = events(&report).into_iter().map(|(k, _, _)| k).collect();
    for k in [
        "resetting_emergency",
        "emergency_cleared",
        "takeoff_commanded",
        "landed",
    ] {
        assert!(kinds.iter().any(|x| x == k), "{k} missing: {kinds:?}");
    }
    assert!(crate::support::ticks_match_json(
        report["ticks"].as_u64().unwrap(),
        10.0,
        &report
    ));
}

#[test]
fn a_battery_under_the_take_off_minimum_is_refused_with_the_figure() {
    let sim = SimDroneProcess::start(&["--battery", "25"]);
    let (code, report, stderr) = fly_hover(&sim, &[]);
    assert_eq!(code, Some(1), "{report}\n{stderr}");
    let ev = events(&report);
    let (_, _, text) = ev.iter().find(|(k, _, _)| k == "failed").unwrap();
    assert!(
        text.contains("battery: 25 % is under the take-off minimum of 30 %"),
        "{text}"
    );
    assert!(ev.iter().all(|(k, _, _)| k != "takeoff_commanded"));
}

#[test]
fn a_motor_cutout_in_flight_ends_in_emergency_with_a_recording_that_shows_it() {
    let sim = SimDroneProcess::start(&["--cutout-at-s", "3"]);
    let dir = scratch("ready-cutout");
    let rrd = dir.join("cutout.rrd");
    let rrd_arg = rrd.display().to_string();
    let (code, report, stderr) = fly_hover(&sim, &["--save", &rrd_arg]);
    assert_eq!(code, Some(1), "{report}\n{stderr}");
    let (_, _, text) = events(&report)
        .into_iter()
        .find(|(k, _, _)| k == "failed")
        .unwrap();
    assert!(
        text.contains("emergency in flight") && text.contains("motor cutout (22)"),
        "{text}"
    );
    let back = pvtol_station::readback::read(&rrd).unwrap();
    assert!(
        back.temporal["events"]
            .texts
            .iter()
            .any(|t| t.contains("motor cutout (22)")),
        "the recording's events say why"
    );
    // Up to the cutout the mission's ticks were recorded, the drone flying (state bit 0).
    let state = &back.temporal["navdata/state"].values;
    assert!(
        !state.is_empty() && state.iter().all(|s| (*s as u64) & 1 != 0),
        "{} state samples",
        state.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
