//! The drone's own state is the truth, over real UDP: `pvtol-station fly` against `sim-drone` staging a
//! landing by someone else, a drone already in the air (with and without `--take-over`) and a reboot in the
//! air. What the station sent is read back from the flight's own recording (`commands/at`, every AT command
//! as text when it changes), its events from `fly --json`.

use crate::common;
use crate::sim_drone::SimDroneProcess;
use common::*;

use pvtol_station::link::navdata::ControlState;
use pvtol_station::readback;

/// Flies the hover mission to a `sim-drone` started with `faults`, recording; the exit code, the report and
/// the recording.
fn fly(
    name: &str,
    faults: &[&str],
    extra: &[&str],
) -> (Option<i32>, serde_json::Value, readback::Recording) {
    let sim = SimDroneProcess::start(faults);
    let dir = scratch(&format!("drone-state-{name}"));
    let rrd = dir.join("flight.rrd");
    let out = bin()
        .args(["fly", "missions/hover.toml", "--json", "--save"])
        .arg(&rrd)
        .args(sim.drone_args())
        .args(extra)
        .output()
        .unwrap();
    drop(sim);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stderr)));
    let rec = readback::read(&rrd).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (out.status.code(), report, rec)
}

/// The REF texts the station sent, with their link times, s.
fn refs(rec: &readback::Recording) -> Vec<(f64, String)> {
    let at = &rec.link["commands/at"];
    at.texts
        .iter()
        .zip(&at.t_ns)
        .filter(|(t, _)| t.starts_with("AT*REF"))
        .map(|(t, ns)| (*ns as f64 * 1e-9, t.clone()))
        .collect()
}

fn event_s(report: &serde_json::Value, kind: &str) -> Option<f64> {
    report["events"]
        .as_array()?
        .iter()
        .find(|e| e["event"] == kind)
        .and_then(|e| e["link_s"].as_f64())
}

#[test]
fn a_landing_by_someone_else_over_udp_ends_the_flight_with_exit_1_and_no_take_off_after_it() {
    let (code, report, rec) = fly("landed", &["--landed-by-other-at-s", "5"], &[]);
    assert_eq!(code, Some(1), "{report}");
    let error = report["error"].as_str().unwrap_or_default();
    assert!(
        error.contains("landed in flight without the station asking"),
        "{error}"
    );
    let landing = report["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| {
            e["event"] == "drone_state" && e["text"].as_str().unwrap_or("").ends_with("landing")
        })
        .and_then(|e| e["link_s"].as_f64())
        .expect("the drone reported its landing");
    let after: Vec<_> = refs(&rec)
        .into_iter()
        .filter(|(t, _)| *t > landing)
        .collect();
    assert!(
        after.iter().all(|(_, t)| !t.contains("(take off)")),
        "a take-off REF after the landing: {after:?}"
    );
    let last = refs(&rec).last().cloned().unwrap();
    assert!(last.1.contains("(land"), "{last:?}");
}

#[test]
fn a_drone_already_flying_over_udp_is_landed_without_take_over_and_flown_with_it() {
    let (code, report, rec) = fly("airborne", &["--start-airborne"], &[]);
    assert_eq!(code, Some(1), "{report}");
    let error = report["error"].as_str().unwrap_or_default();
    assert!(
        error.contains("already in the air") && error.contains("--take-over"),
        "{error}"
    );
    let first = refs(&rec).first().cloned().unwrap();
    assert!(first.1.contains("(take off)"), "the first REF: {first:?}");
    assert!(event_s(&report, "already_airborne").is_some(), "{report}");
    let at = &rec.link["commands/at"];
    assert!(
        !at.texts.iter().any(|t| t.contains("AT*FTRIM")),
        "{:?}",
        at.texts
    );

    let (code, report, rec) = fly("take-over", &["--start-airborne"], &["--take-over"]);
    assert_eq!(code, Some(0), "{report}");
    let first = refs(&rec).first().cloned().unwrap();
    assert!(first.1.contains("(take off)"), "the first REF: {first:?}");
    let started = event_s(&report, "mission_started").expect("the mission started");
    assert!(
        event_s(&report, "mission_complete").is_some_and(|t| t > started + 9.0),
        "{report}"
    );
    assert!(report["ticks"].as_u64().unwrap() > 1000);
}

#[test]
fn a_drone_that_reboots_in_the_air_over_udp_is_set_up_again_and_the_mission_completes() {
    let (code, report, _) = fly("reboot", &["--reboot-at-s", "6"], &[]);
    assert_eq!(code, Some(0), "{report}");
    let reinit = event_s(&report, "reinitialising").expect("the reboot was seen");
    let back = event_s(&report, "back_from_reboot").expect("the drone came back");
    assert!(back > reinit && back - reinit < 5.0, "{report}");
    let configured = report["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["event"] == "drone_configured")
        .count();
    assert_eq!(configured, 2, "{report}");
    assert!(event_s(&report, "mission_complete").is_some(), "{report}");
}

/// `fly` of the hover mission with a drone profile `[drone] pair = PAIR` against `sim`: its output.
fn fly_paired(sim: &crate::sim_drone::SimDrone, name: &str, pair: &str) -> std::process::Output {
    let dir = scratch(&format!("drone-state-pair-{name}"));
    let profile = dir.join("paired.toml");
    std::fs::write(&profile, format!("[drone]\npair = {pair}\n")).unwrap();
    let a = sim.address();
    let out = bin()
        .args(["fly", "missions/hover.toml", "--json", "--drone-config"])
        .arg(&profile)
        .args(["--drone", "127.0.0.1", "--at-port"])
        .arg(a.at_port.to_string())
        .arg("--navdata-port")
        .arg(a.navdata_port.to_string())
        .arg("--config-port")
        .arg(a.config_port.to_string())
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    out
}

#[test]
fn a_paired_drone_over_udp_ignores_a_second_client_and_pair_true_on_loopback_is_refused_with_why() {
    use std::time::{Duration, Instant};
    let sim = crate::sim_drone::SimDrone::start();
    let at = sim.address().at();
    // A second client on the Wi-Fi keeps asking the drone to land (REF without bit 9), from its own socket.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let intruder = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let s = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
            let start = Instant::now();
            let mut seq = 1_000_000u32;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                if start.elapsed() > Duration::from_secs(5) {
                    seq += 1;
                    let _ = s.send_to(format!("AT*REF={seq},290717696\r").as_bytes(), at);
                }
                std::thread::sleep(Duration::from_millis(30));
            }
        })
    };
    let out = fly_paired(&sim, "mac", "\"02:1a:2b:3c:4d:5e\"");
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    intruder.join().unwrap();
    let report: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stderr)));
    assert_eq!(out.status.code(), Some(0), "{report}");
    assert!(
        event_s(&report, "mission_complete").is_some(),
        "the intruder's landings were ignored: {report}"
    );
    let d = sim.drone.lock().unwrap();
    assert_eq!(d.owner_mac(), "02:1a:2b:3c:4d:5e");
    eprintln!(
        "the paired drone ignored {} of the intruder's datagrams",
        d.ignored_unpaired()
    );
    assert!(d.ignored_unpaired() > 50, "{}", d.ignored_unpaired());
    drop(d);
    // Loopback has no MAC address: pair = true stops the flight before take-off and says why.
    let sim = crate::sim_drone::SimDrone::start();
    let out = fly_paired(&sim, "station", "true");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stderr)));
    assert_eq!(out.status.code(), Some(1), "{report}");
    let error = report["error"].as_str().unwrap_or_default();
    assert!(
        error.contains("cannot pair the drone with this station (pair = true): the interface to 127.0.0.1 is lo")
            && error.contains("00:00:00:00:00:00"),
        "{error}"
    );
    assert_eq!(sim.control_state(), ControlState::Landed);
}
