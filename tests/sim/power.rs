//! The power model against hand-computed values, its calibration to the AR.Drone 2.0's hover, the emulated
//! drone's battery draining by the energy drawn, and the energy in `fly --json`.

use crate::common;
use crate::support::{fly_while, woken};
use common::RunExt;

use pvtol_station::link::at::{AtCommand, Pcmd};
use pvtol_station::link::navdata::ControlState;
use pvtol_station::model::{self, RotorForces};
use pvtol_station::params::{PhysicalParams, PowerParams};
use pvtol_station::sim::ardrone::EmulatorConfig;

#[test]
fn induced_power_follows_momentum_theory_in_hover_climb_and_descent() {
    let p = PowerParams::default();
    // 1 N on a 0.1 m rotor at sea level: v_h^2 = 1 / (2 * 1.225 * pi * 0.01) = 12.992240 m^2/s^2.
    let cases = [
        (0.0, 3.604475),   // sqrt(12.992240)
        (2.0, 4.740620),   // 1 + sqrt(1 + 12.992240)
        (-2.0, 2.740620),  // -1 + sqrt(1 + 12.992240), momentum theory carried into descent
        (-20.0, 0.629781), // -10 + sqrt(100 + 12.992240): small, never negative
    ];
    for (v_c, want) in cases {
        let got = model::induced_power_w(&p, 1.0, v_c);
        assert!(
            (got - want).abs() < 1e-5,
            "v_c {v_c}: {got} W, expected {want} W"
        );
    }
    assert_eq!(model::induced_power_w(&p, 0.0, 1.0), 0.0);
    assert_eq!(model::induced_power_w(&p, -1.0, 0.0), 0.0);
    // Climbing costs more than hovering, descending less.
    let hover = RotorForces([0.932; 4]);
    let at = |v| model::electrical_power_w(&p, &hover, v);
    assert!(at(1.0) > at(0.0) && at(0.0) > at(-1.0) && at(-1.0) > p.avionics_w);
}

#[test]
fn the_model_is_calibrated_to_55_w_in_hover_and_12_minutes_of_battery() {
    let p = PowerParams::default();
    let t1 = PhysicalParams::default();
    let f = t1.mass_kg * t1.gravity_mps2 / 4.0;
    let hover = model::electrical_power_w(&p, &RotorForces([f; 4]), 0.0);
    assert!((hover - 55.0).abs() < 1e-9, "{hover} W");
    // The calibration's assumption stays physical: motor and ESC efficiency between 0.3 and 0.9.
    assert!(
        p.motor_efficiency > 0.3 && p.motor_efficiency < 0.9,
        "{}",
        p.motor_efficiency
    );
    // 11.1 Wh at 55 W: 12.1 minutes, the rated "about 12 minutes".
    let minutes = p.battery_wh / hover * 60.0;
    assert!((minutes - 12.109).abs() < 0.01, "{minutes} min");
}

#[test]
fn the_emulated_battery_lasts_a_hover_as_long_as_the_calibration_says() {
    let (mut d, mut drive, mut enc) = woken(EmulatorConfig::default());
    let cmds = [AtCommand::takeoff(), AtCommand::Pcmd(Pcmd::HOVER)];
    let mut hover_power = Vec::new();
    let mut landing_at = None;
    fly_while(
        &mut d,
        &mut drive,
        &mut enc,
        &cmds,
        20.0 * 60.0,
        |d, now, _| {
            let t = now.as_secs_f64();
            if (60.0..70.0).contains(&t) {
                hover_power.push(d.power_w());
            }
            if d.control_state() == ControlState::Landing {
                landing_at = Some(t);
                return false;
            }
            true
        },
    );
    let mean = hover_power.iter().sum::<f64>() / hover_power.len() as f64;
    assert!((mean - 55.0).abs() < 0.5, "hover draws {mean} W");
    // From full, the battery empties after about 11.1 Wh / 55 W = 12.1 minutes of flight (the drone
    // then lands by itself).
    let minutes = landing_at.expect("the battery never emptied") / 60.0;
    let calibrated = PowerParams::BATTERY_WH / PowerParams::HOVER_W * 60.0;
    assert!(
        (minutes - calibrated).abs() < 0.1 * calibrated,
        "{minutes} min against {calibrated} min"
    );
    assert!(d.battery_percent() <= 0.0);
}

#[test]
fn fly_reports_the_energy_of_a_mission() {
    let out = common::bin()
        .args(["fly", "missions/hover.toml", "--json"])
        .run_ok();
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (energy, mean, peak, time) = (
        r["energy_wh"].as_f64().unwrap(),
        r["mean_power_w"].as_f64().unwrap(),
        r["peak_power_w"].as_f64().unwrap(),
        r["mission_time_s"].as_f64().unwrap(),
    );
    assert_eq!(time, 18.0);
    assert!((energy - mean * time / 3600.0).abs() < 1e-9);
    // 18 s mostly in hover (55 W), with a climb (more) and a descent (less): a little over 0.27 Wh.
    assert!(mean > 50.0 && mean < 60.0, "{mean} W");
    assert!(peak > 55.0 && peak < 80.0, "{peak} W");
}

/// The power model against a figure from outside. Parrot rates the AR.Drone 2.0's 1500 mAh HD
/// battery (16.65 Wh) for about 18 minutes (macobserver, "Parrot AR Drone 2.0 Is Close, but No Cigar"); the
/// model is calibrated to the 1000 mAh battery's 12 minutes, so the HD battery's rating is the check. The
/// emulated drone flies 3 m/s forward (its 0.58 1/s drag asks for a 10.06 deg tilt) and hovers, each drawing
/// what the model says, and the README reports how far each endurance is from the rating.
#[test]
fn the_energy_model_against_the_hd_batterys_rated_18_minutes_in_hover_and_at_3_m_s() {
    let cfg = EmulatorConfig::default();
    let g = cfg.params.gravity_mps2;
    // The tilt whose thrust balances the drag at 3 m/s, as a PCMD pitch (- flies forward).
    let theta = (cfg.drag_per_s * 3.0 / g).atan();
    let pitch = -(theta / cfg.euler_angle_max_rad) as f32;
    assert!(pitch > -1.0, "{pitch}");
    let forward = Pcmd {
        flag: 1,
        pitch,
        ..Pcmd::HOVER
    };
    let steady = |pcmd: Pcmd| {
        let (mut d, mut drive, mut enc) = woken(cfg);
        let (mut speed, mut power) = (Vec::new(), Vec::new());
        fly_while(
            &mut d,
            &mut drive,
            &mut enc,
            &[AtCommand::takeoff()],
            8.0,
            |_, _, _| true,
        );
        fly_while(
            &mut d,
            &mut drive,
            &mut enc,
            &[AtCommand::takeoff(), AtCommand::Pcmd(pcmd)],
            20.0,
            |d, now, _| {
                if now.as_secs_f64() > 23.0 {
                    let v = d.truth().vel;
                    speed.push(v[0].hypot(v[1]));
                    power.push(d.power_w());
                }
                true
            },
        );
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        (mean(&speed), mean(&power))
    };
    let (hover_speed, hover_w) = steady(Pcmd::HOVER);
    let (fwd_speed, fwd_w) = steady(forward);
    assert!(hover_speed < 0.05, "{hover_speed} m/s in hover");
    assert!((fwd_speed - 3.0).abs() < 0.05, "{fwd_speed} m/s");
    // By hand: four rotors of m g / (4 cos theta) = 0.9465 N climbing through their disks at
    // 3 sin theta = 0.524 m/s: 60.14 W (momentum theory along the thrust axis; the model has no
    // forward-flight inflow).
    assert!((hover_w - 55.0).abs() < 0.3, "{hover_w} W in hover");
    assert!((fwd_w - 60.14).abs() < 0.3, "{fwd_w} W at 3 m/s");
    let hd_wh = 1.5 * 11.1;
    let (hover_min, fwd_min) = (hd_wh / hover_w * 60.0, hd_wh / fwd_w * 60.0);
    // Rated 18 minutes: the hover 18.2 minutes (+1 %), the whole battery at 3 m/s 16.6 minutes (-8 %).
    assert!((hover_min - 18.0).abs() < 0.05 * 18.0, "{hover_min} min");
    assert!(
        fwd_min < hover_min && (fwd_min - 18.0).abs() < 0.1 * 18.0,
        "{fwd_min} min"
    );
}
