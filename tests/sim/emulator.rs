//! The emulated AR.Drone against the drone's own documented behaviour: its automatic take-off comes to rest
//! at the take-off altitude, `control:altitude_max` is a ceiling, yaw is reported wrapped, and its choice of
//! navdata client is the documented one.

use crate::support::{airborne_with, fly, fly_while, woken};

use std::net::SocketAddr;
use std::time::Duration;

use pvtol_station::link::at::{AtCommand, AtEncoder, Pcmd};
use pvtol_station::link::navdata::{self, ControlState};
use pvtol_station::sim::ardrone::{Drive, EmulatedDrone, EmulatorConfig, NavdataClient};

fn airborne() -> (EmulatedDrone, Drive, AtEncoder) {
    airborne_with(EmulatorConfig::default())
}

#[test]
fn the_take_off_comes_to_rest_at_the_take_off_altitude() {
    let (d, ..) = airborne();
    assert_eq!(d.control_state(), ControlState::Hovering);
    let z = d.truth().pos[2];
    let target = EmulatorConfig::default().takeoff_altitude_m;
    assert!(
        (z - target).abs() < 0.03,
        "settled at {z} m, expected {target} m"
    );
    assert!(
        d.truth().vel[2].abs() < 0.01,
        "at rest: {} m/s",
        d.truth().vel[2]
    );
}

/// The take-off as a real AR.Drone 2.0 flew it (`docs/real-flight.md`): up to 0.98 m/s, from 10 to 90 % of
/// its 0.77 m in 0.78 s; the emulator within 20 % of each, hovering reported once at rest.
#[test]
fn the_take_off_climbs_and_settles_as_a_real_ar_drone_2_did() {
    let (mut d, mut drive, mut enc) = woken(EmulatorConfig::default());
    let cmds = [
        AtCommand::Config {
            key: "general:navdata_demo".into(),
            value: "TRUE".into(),
        },
        AtCommand::takeoff(),
        AtCommand::Pcmd(Pcmd::HOVER),
    ];
    let h = EmulatorConfig::default().takeoff_altitude_m;
    let (mut climb, mut t10, mut t90, mut hovering_at) = (0.0f64, None, None, None);
    let mut peak = 0.0f64;
    fly_while(&mut d, &mut drive, &mut enc, &cmds, 6.0, |d, now, _| {
        let t = d.truth();
        climb = climb.max(t.vel[2]);
        peak = peak.max(t.pos[2]);
        let s = now.as_secs_f64();
        if t.pos[2] >= 0.1 * h && t10.is_none() {
            t10 = Some(s);
        }
        if t.pos[2] >= 0.9 * h && t90.is_none() {
            t90 = Some(s);
        }
        if d.control_state() == ControlState::Hovering && hovering_at.is_none() {
            hovering_at = Some((s, t.pos[2], t.vel[2]));
        }
        true
    });
    assert!((0.77 * 0.8..=0.77 * 1.2).contains(&h), "{h}");
    assert!(
        (0.98 * 0.8..=0.98 * 1.2).contains(&climb),
        "climbed at up to {climb} m/s"
    );
    let rise = t90.unwrap() - t10.unwrap();
    assert!(
        (0.78 * 0.8..=0.78 * 1.2).contains(&rise),
        "10-90 % in {rise} s"
    );
    assert!(peak < h + 0.02, "overshot to {peak} m");
    let (_, z, vz) = hovering_at.expect("hovering");
    assert!(
        (z - h).abs() < 0.02 && vz.abs() < 0.02,
        "hovering reported at {z} m, {vz} m/s"
    );
}

#[test]
fn altitude_max_is_a_ceiling_and_yaw_is_reported_wrapped() {
    let (mut d, mut drive, mut enc) = airborne();
    let ceiling = EmulatorConfig::default().altitude_max_mm * 1e-3;
    let (mut highest, mut psi_range) = (0.0f64, (f32::MAX, f32::MIN));
    // Full climb and full yaw rate for 7 s: 0.7 m/s would climb 4.9 m, and the yaw turns 700 degrees.
    fly(
        &mut d,
        &mut drive,
        &mut enc,
        &[
            AtCommand::takeoff(),
            AtCommand::Pcmd(Pcmd::progressive(0.0, 0.0, 1.0, 1.0)),
        ],
        7.0,
        |d, bytes| {
            highest = highest.max(d.truth().pos[2]);
            if let Ok(nd) = navdata::parse(bytes)
                && let Some(demo) = nd.demo
            {
                psi_range = (
                    psi_range.0.min(demo.psi_mdeg),
                    psi_range.1.max(demo.psi_mdeg),
                );
            }
        },
    );
    assert!(
        highest <= ceiling + 1e-9,
        "climbed to {highest} m past {ceiling} m"
    );
    assert!(highest > ceiling - 0.05, "reached the ceiling: {highest} m");
    assert!(
        psi_range.0 >= -180_000.0 && psi_range.1 <= 180_000.0,
        "psi reported in {psi_range:?} mdeg"
    );
    assert!(
        psi_range.1 - psi_range.0 > 300_000.0,
        "the yaw went round: {psi_range:?}"
    );
}

#[test]
fn navdata_follows_the_latest_request_by_default_or_the_first_when_configured() {
    let (a, b): (SocketAddr, SocketAddr) = (
        "192.168.1.2:5554".parse().unwrap(),
        "192.168.1.3:40000".parse().unwrap(),
    );
    for (policy, expected) in [(NavdataClient::Latest, b), (NavdataClient::First, a)] {
        let mut d = EmulatedDrone::new(EmulatorConfig {
            navdata_client: policy,
            ..Default::default()
        });
        d.handle_navdata_request(Duration::ZERO, a, &[1, 0, 0, 0]);
        d.handle_navdata_request(Duration::from_millis(1), b, &[1]);
        assert_eq!(d.client(), Some(expected), "{policy:?}");
    }
}

#[test]
fn a_deaf_sonar_freezes_the_altitude_and_raises_bit_21() {
    use pvtol_station::link::navdata::StateBit;
    let (mut d, mut drive, mut enc) = airborne_with(EmulatorConfig {
        sonar_deaf_at_s: Some(8.5),
        ..Default::default()
    });
    let climb = Pcmd::progressive(0.0, 0.0, 0.5, 0.0);
    let mut seen = Vec::new();
    fly(
        &mut d,
        &mut drive,
        &mut enc,
        &[AtCommand::takeoff(), AtCommand::Pcmd(climb)],
        3.0,
        |_, b| seen.push(navdata::parse(b).unwrap()),
    );
    let last = seen.last().unwrap();
    assert!(last.state.get(StateBit::UltrasoundDeaf));
    assert!(
        !last.state.get(StateBit::Emergency),
        "deaf, not in emergency"
    );
    let reported = last.demo.unwrap().altitude_mm as f64 * 1e-3;
    let truth = d.truth().pos[2];
    assert!(
        truth > reported + 0.5,
        "the drone climbed to {truth} m; the sonar says {reported} m"
    );
}

#[test]
fn angles_out_of_range_cut_the_motors_with_bit_19_and_the_drone_falls() {
    use pvtol_station::link::navdata::StateBit;
    let (mut d, mut drive, mut enc) = airborne_with(EmulatorConfig {
        angle_limit_rad: 5f64.to_radians(),
        ..Default::default()
    });
    let z0 = d.truth().pos[2];
    // Full forward pitch: 12 degrees of tilt, past the 5 degree limit.
    let forward = Pcmd::progressive(0.0, -1.0, 0.0, 0.0);
    let mut seen = Vec::new();
    fly(
        &mut d,
        &mut drive,
        &mut enc,
        &[AtCommand::takeoff(), AtCommand::Pcmd(forward)],
        2.0,
        |_, b| seen.push(navdata::parse(b).unwrap()),
    );
    assert!(d.in_emergency());
    let last = seen.last().unwrap();
    assert!(last.state.get(StateBit::Emergency) && last.state.get(StateBit::AnglesOutOfRange));
    assert_eq!(d.control_state(), ControlState::Landed);
    let h = EmulatorConfig::default().takeoff_altitude_m;
    assert!(
        (z0 - h).abs() < 0.03 && d.truth().pos[2] == 0.0,
        "fell from {z0} m to the ground"
    );
}

#[test]
fn the_battery_drains_on_the_ground_and_is_changed_only_with_the_motors_stopped() {
    let cfg = EmulatorConfig {
        battery_start_percent: 60.0,
        ..EmulatorConfig::default()
    };
    let (mut d, mut drive, mut enc) = woken(cfg);
    // On the ground the avionics (5 W of an 11.1 Wh battery, `params.rs`) drain it: 60 s takes 0.75 %.
    fly(&mut d, &mut drive, &mut enc, &[], 60.0, |_, _| {});
    let drained = 60.0 - d.battery_percent();
    assert!((drained - 0.75).abs() < 0.05, "drained {drained} % in 60 s");
    assert_eq!(d.swap_battery(101.0), Err("a battery is 0 to 100 % full"));
    d.swap_battery(100.0).unwrap();
    assert_eq!(d.battery_percent(), 100.0);
    let (mut d, ..) = airborne_with(cfg);
    assert!(d.swap_battery(100.0).is_err(), "not in the air");
    assert!(d.battery_percent() < 60.0);
}

/// The real AR.Drone 2.0's hover loop as the TU Delft flight shows it (`metrics::estimate::hover_brake` on
/// its navdata, `tests/sim/real_flight.rs` where this machine has the log): pitch 17.6 deg per m/s forward,
/// roll -16.6 deg per m/s rightward, 0.2 s later.
pub const REAL_HOVER_BRAKE_DEG_PER_MPS: (f64, f64) = (17.6, -16.6);

#[test]
fn the_hover_loop_brakes_a_drift_as_the_real_drone_did() {
    use pvtol_station::metrics::estimate::{HoverSample, hover_brake};
    // Gusts push the hovering drone about (PCMD flag 0 throughout); its tilt answers the drift. The gusts
    // blow along one world axis: a drifting gyro turns the drone through them, so that both body axes drift.
    let cfg = EmulatorConfig {
        gust_mps2: 0.6,
        yaw_drift_deg_s: 6.0,
        ..EmulatorConfig::default()
    };
    let (mut d, mut drive, mut enc) = airborne_with(cfg);
    let mut samples = Vec::new();
    let hover = [AtCommand::takeoff(), AtCommand::Pcmd(Pcmd::HOVER)];
    fly_while(&mut d, &mut drive, &mut enc, &hover, 60.0, |d, now, _| {
        let tr = d.truth();
        let (c, s) = (tr.psi.cos(), tr.psi.sin());
        samples.push(HoverSample {
            t_s: now.as_secs_f64(),
            forward_mps: tr.vel[0] * c + tr.vel[1] * s,
            right_mps: tr.vel[0] * s - tr.vel[1] * c,
            // The emulator's theta is + nose down, phi + right side down.
            pitch_deg: -tr.theta.to_degrees(),
            roll_deg: tr.phi.to_degrees(),
        });
        true
    });
    assert_eq!(d.control_state(), ControlState::Hovering);
    let b = hover_brake(&samples).unwrap();
    eprintln!("emulated hover brake: {b:?}");
    let (pitch, roll) = REAL_HOVER_BRAKE_DEG_PER_MPS;
    assert!(
        (b.pitch_deg_per_mps / pitch - 1.0).abs() < 0.2,
        "pitch {:.1} deg per m/s against the real {pitch}: {b:?}",
        b.pitch_deg_per_mps
    );
    assert!(
        (b.roll_deg_per_mps / roll - 1.0).abs() < 0.2,
        "roll {:.1} deg per m/s against the real {roll}: {b:?}",
        b.roll_deg_per_mps
    );
    assert!(b.pitch_r > 0.7 && b.roll_r < -0.7, "{b:?}");
}
