//! The drone's own state is the truth, over real UDP: `pvtol-station fly` against `sim-drone` staging a
//! landing by someone else, a drone already in the air (with and without `--take-over`) and a reboot in the
//! air. What the station sent is read back from the flight's own recording (`commands/at`, every AT command
//! as text when it changes), its events from `fly --json`.

use crate::common;
use crate::sim_drone::SimDroneProcess;
use common::*;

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
            e["event"] == "drone_state" && e["text"].as_str().unwrap_or("").ends_with("Landing")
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
