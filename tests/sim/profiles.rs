//! Gain profiles in missions: a segment names a profile of `[profiles]`, the switch happens at its start,
//! is an event with V of the new set and a `gains/*` change in the recording, and a re-flight from the
//! recording alone switches the same way.

use crate::common;
use common::RunExt;

use common::{bin, scratch};

fn design(dir: &std::path::Path, name: &str, kz2: &str) {
    bin()
        .args(["gains", "design", "--kz2", kz2, "--out"])
        .arg(dir.join(name))
        .run_ok();
}

const MISSION: &str = r#"
name = "two profiles"
[profiles]
soft = "soft.toml"
stiff = "stiff.toml"
[start]
x = 0.0
z = 1.0
[[segment]]
kind = "waypoints"
gains = "soft"
points = [ { x = 1.0, z = 1.0, hold_s = 10.0 } ]
[[segment]]
kind = "hover"
gains = "stiff"
x = 0.0
z = 1.5
duration_s = DURATION
"#;

#[test]
fn a_mission_switches_profiles_at_segment_boundaries_and_the_recording_shows_it() {
    let dir = scratch("profiles");
    design(&dir, "soft.toml", "4");
    design(&dir, "stiff.toml", "16");
    std::fs::write(dir.join("m.toml"), MISSION.replace("DURATION", "10.0")).unwrap();
    let out = bin()
        .current_dir(&dir)
        .args(["fly", "m.toml", "--save", "m.rrd", "--json"])
        .run_ok();
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let switches: Vec<&serde_json::Value> = report["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["event"] == "profile_switched")
        .collect();
    assert_eq!(switches.len(), 2, "{switches:?}");
    assert_eq!(switches[0]["t_s"].as_f64(), Some(0.0));
    assert!(
        (switches[1]["t_s"].as_f64().unwrap() - 10.0).abs() < 0.006,
        "{switches:?}"
    );
    let text = switches[1]["text"].as_str().unwrap();
    assert!(
        text.starts_with("gains profile `stiff` in force from segment 2: V1 ")
            && text.contains("V3"),
        "{text}"
    );
    // The recording: Kz2 as designed for each profile, changed at each switch.
    let rec = pvtol_station::readback::read(&dir.join("m.rrd")).unwrap();
    let kz2 = &rec.temporal["gains/z/k2"];
    let last_at = |t_s: f64| {
        kz2.t_ns
            .iter()
            .zip(&kz2.values)
            .rfind(|(t, _)| (**t as f64) * 1e-9 <= t_s + 1e-6)
            .map(|(_, v)| *v)
    };
    assert_eq!(last_at(5.0), Some(4.0), "{kz2:?}");
    assert_eq!(last_at(15.0), Some(16.0), "{kz2:?}");
    // The recording carries the profiles: re-flown without their files, exactly.
    std::fs::remove_file(dir.join("soft.toml")).unwrap();
    std::fs::remove_file(dir.join("stiff.toml")).unwrap();
    std::fs::remove_file(dir.join("m.toml")).unwrap();
    let out = bin()
        .current_dir(&dir)
        .args(["check", "m.rrd", "--refly", "--tol-m", "0"])
        .run_ok();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("signals within 0 of the recording"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn profile_switches_keep_their_dwell_time_and_name_known_profiles() {
    let dir = scratch("profiles-bad");
    design(&dir, "soft.toml", "4");
    design(&dir, "stiff.toml", "16");
    let check = |text: &str, want: &str| {
        std::fs::write(dir.join("bad.toml"), text).unwrap();
        let out = bin()
            .current_dir(&dir)
            .args(["fly", "bad.toml"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(want), "{err}");
    };
    // The second switch 1 s after the first: under the 2 s dwell time. The hold is 1 s here.
    check(
        &MISSION
            .replace("DURATION", "10.0")
            .replace("hold_s = 10.0", "hold_s = 1.0"),
        "segment 2 (hover) gains: switches to `stiff` as soon as 1.000 s after the last switch",
    );
    check(
        &MISSION
            .replace("DURATION", "10.0")
            .replace("gains = \"stiff\"", "gains = \"fast\""),
        "segment 2 (hover) gains: no profile `fast` in [profiles] (it has: soft, stiff)",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The profiles' switches get the same certificate as the supervisor's: mu between each
/// pair of gain sets, the average-dwell-time bound `ln(mu) / lambda0`, against the mission's 2 s dwell.
#[test]
fn gains_check_gives_the_dwell_time_bound_of_a_missions_profile_switches() {
    let dir = scratch("profiles-certificate");
    design(&dir, "soft.toml", "4");
    design(&dir, "stiff.toml", "16");
    design(&dir, "base.toml", "8");
    std::fs::write(dir.join("m.toml"), MISSION.replace("DURATION", "10.0")).unwrap();
    let out = bin()
        .current_dir(&dir)
        .args(["gains", "check", "base.toml", "--mission", "m.toml"])
        .run_ok();
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.contains("profiles soft <-> stiff"))
        .unwrap_or_else(|| panic!("{text}"));
    // Different Kz2: the altitude loop's P differs, so mu > 1 and the bound is positive.
    let mu: f64 = line
        .split("mu = ")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(mu > 1.0, "{line}");
    let tau: f64 = line
        .split("tau_a > ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(tau > 0.0, "{line}");
    let verdict = if tau <= 2.0 { "held by" } else { "NOT held by" };
    assert!(line.contains(verdict), "{line}");
    assert!(
        text.contains("ALIGN <-> TRANSLATE: the same gains, mu = 1"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
