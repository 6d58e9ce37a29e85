//! The two 3-D laws side by side: the switch (turn, then the XZ PVTOL law) and the full-state law (x, y, z
//! and psi at once), chosen by `[control] law` or `fly --law`, kept by the recording and re-flown from it.

use crate::common;
use common::RunExt;

use pvtol_station::control::default_gains;
use pvtol_station::mission::Mission;
use pvtol_station::params::ControlLaw;
use pvtol_station::record::TickRecord;
use pvtol_station::sim::ideal::IdealFlight;

/// Mission `name` flown on the ideal model under `law` with the law's own default gains.
fn flown(name: &str, law: ControlLaw) -> Vec<TickRecord> {
    let mut m = Mission::load(std::path::Path::new(name)).unwrap();
    m.control.law = law;
    let g = pvtol_station::runner::default_gains_for_law(&m);
    flown_with(&m, g)
}

fn flown_with(m: &Mission, g: pvtol_station::control::Gains) -> Vec<TickRecord> {
    let mut f = IdealFlight::new(m, g);
    std::iter::from_fn(|| f.step()).collect()
}

#[test]
fn the_full_state_law_flies_square3d_without_stopping_to_turn_and_as_closely() {
    let switching = flown("square3d", ControlLaw::Switching);
    let full = flown("square3d", ControlLaw::FullState);
    let end = |r: &[TickRecord]| r.last().unwrap().t_s();
    // The switch waits at each corner while it turns (three turns of 90 degrees); the full-state law turns
    // while it flies the leg: it finishes on the mission's own timeline.
    assert!(
        end(&full) + 9.0 < end(&switching),
        "{} s against {} s",
        end(&full),
        end(&switching)
    );
    assert!((end(&full) - 60.0).abs() < 0.01, "{}", end(&full));
    let rms = |r: &[TickRecord]| {
        let e: Vec<f64> = r
            .iter()
            .filter(|t| t.t_s() >= 5.0)
            .map(|t| {
                (t.reference.x - t.state[0])
                    .hypot(t.reference.y - t.lateral[0])
                    .hypot(t.reference.z - t.state[1])
            })
            .collect();
        (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt()
    };
    assert!(rms(&full) < 0.006, "full-state RMS {} m", rms(&full));
    // Every tick flies TRANSLATE: no supervisor, no switch.
    assert!(
        full.iter()
            .all(|t| t.mode == pvtol_station::guidance::Mode::Translate)
    );
    // The heading turns while the drone moves: on the second leg (toward +y) it is mid-turn with the drone
    // already flying along the leg.
    let mid_turn = full.iter().any(|t| {
        let psi = t.lateral[pvtol_station::model::PSI];
        psi > 0.3 && psi < 1.2 && t.lateral[pvtol_station::model::YDOT] > 0.02
    });
    assert!(mid_turn, "no tick turning and moving at once");
    // Within the tilt bound, the thrust within [0, u_max], W going to zero at the end.
    let bound = Mission::load(std::path::Path::new("square3d"))
        .unwrap()
        .control
        .theta_max_rad();
    for t in &full {
        assert!(
            t.state[2].abs() <= bound * 1.05,
            "theta {} at {} s",
            t.state[2],
            t.t_s()
        );
        assert!(
            t.lateral[1].abs() <= bound * 1.05,
            "phi {} at {} s",
            t.lateral[1],
            t.t_s()
        );
        assert!(t.control.u_n >= 0.0 && t.control.u_n.is_finite());
    }
    assert!(full.last().unwrap().lyapunov.w() < 1e-3);
}

#[test]
fn a_planar_mission_flies_the_same_under_both_laws() {
    // In the plane (no [switching]) the full-state law's y and psi are held at zero and its x, z and theta
    // loops are the paper's: with the same gains the lap's error is the switch's within a millimetre.
    let mut m = Mission::load(std::path::Path::new("ellipse")).unwrap();
    let a = flown_with(&m, default_gains());
    m.control.law = ControlLaw::FullState;
    let b = flown_with(&m, default_gains());
    assert_eq!(a.len(), b.len());
    let worst = a
        .iter()
        .zip(&b)
        .map(|(p, q)| (p.state[0] - q.state[0]).hypot(p.state[1] - q.state[1]))
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "{worst} m apart");
}

#[test]
fn the_law_is_chosen_in_the_mission_or_on_the_command_line_and_a_recording_refiles_it() {
    let dir = common::scratch("laws-refly");
    let rrd = dir.join("square3d-full.rrd");
    let fly = common::bin()
        .args(["fly", "square3d", "--law", "full-state", "--json", "--save"])
        .arg(&rrd)
        .run_ok();
    let fly: serde_json::Value = serde_json::from_slice(&fly.stdout).unwrap();
    let t = fly["mission_time_s"].as_f64().unwrap();
    assert!((t - 60.0).abs() < 0.01, "{fly}");
    // Re-flown from the recording: the same law (the file says switching), at zero deviation.
    let refly = common::bin().arg("check").arg(&rrd).arg("--refly").run_ok();
    let text = String::from_utf8_lossy(&refly.stdout);
    assert!(text.contains("within 0.000000001 of"), "{text}");
    // In the mission's [control] table; a law that does not exist is refused with its line.
    let src = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/square3d.toml"),
    )
    .unwrap();
    let with = dir.join("full.toml");
    std::fs::write(&with, format!("{src}\n[control]\nlaw = \"full-state\"\n")).unwrap();
    let o = common::bin().arg("fly").arg(&with).arg("--json").run_ok();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["mission_time_s"], fly["mission_time_s"]);
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, format!("{src}\n[control]\nlaw = \"pid\"\n")).unwrap();
    let o = common::bin().arg("fly").arg(&bad).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("bad.toml:")
            && err.contains("unknown variant `pid`, expected `switching` or `full-state`"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn compare_flies_both_laws_on_the_emulator_and_the_drag_compensation_tracks_the_orbit_within_5_cm()
{
    // square3d on the emulator: the full-state law with the identified drag compensated finishes sooner
    // and tracks the truth closer than the switch.
    let o = common::bin()
        .args([
            "compare",
            "square3d",
            "--model",
            "ardrone",
            "--drag-compensation",
            "0.58",
            "--json",
        ])
        .run_ok();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (s, f) = (&v["switching"], &v["full-state"]);
    let t = |r: &serde_json::Value| r["mission_time_s"].as_f64().unwrap();
    let true_rms = |r: &serde_json::Value| r["truth"]["rms_position_error_m"].as_f64().unwrap();
    assert!(t(f) + 10.0 < t(s), "{} s against {} s", t(f), t(s));
    assert!(
        true_rms(f) < 0.03 && true_rms(f) < true_rms(s) / 3.0,
        "{} against {}",
        true_rms(f),
        true_rms(s)
    );
    // The orbit on the emulator: the drag left to the tracking error (the paper's law) against it cancelled.
    let orbit = |kv: &str| {
        let o = common::bin()
            .args([
                "fly",
                "orbit",
                "--model",
                "ardrone",
                "--law",
                "full-state",
                "--json",
            ])
            .args(["--drag-compensation", kv])
            .run_ok();
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        true_rms(&v)
    };
    let (without, with) = (orbit("0"), orbit("0.58"));
    assert!(
        with < 0.05 && with < 0.6 * without,
        "{with} m with it, {without} m without"
    );
    // The table as the terminal shows it.
    let o = common::bin().args(["compare", "square3d"]).run_ok();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("switching   full-state"), "{text}");
    assert!(
        text.contains("mission time, s                     71.22        60.00"),
        "{text}"
    );
}

#[test]
fn gains_tune_flies_its_candidates_under_the_law_asked_for() {
    let dir = common::scratch("laws-tune");
    let run = |law: &str, out: &str| {
        let o = common::bin()
            .args([
                "gains", "tune", "square3d", "--budget", "20", "--json", "--law", law,
            ])
            .arg("--out-dir")
            .arg(dir.join(out))
            .run_ok();
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["shipped"]["time_s"].as_f64().unwrap()
    };
    // The shipped gains scored as each law flies them: the full-state law does not stop to turn.
    let (switching, full) = (run("switching", "s"), run("full-state", "f"));
    assert!(
        (full - 60.0).abs() < 0.01 && switching > full + 9.0,
        "{switching} s, {full} s"
    );
    // A profile written says its law.
    for f in std::fs::read_dir(dir.join("f")).unwrap() {
        let p = f.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(&p).unwrap();
            assert!(
                text.lines().next().unwrap().contains("the full-state law"),
                "{text}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_full_state_law_has_its_own_design_check_and_defaults_and_a_table_of_one_law_is_refused_by_the_other()
 {
    let dir = common::scratch("laws-design");
    // Its design passes its own check (the file says its law) and gives every bound with room or on it.
    let fs = dir.join("full-state.toml");
    common::bin()
        .args(["gains", "design", "--law", "full-state", "--out"])
        .arg(&fs)
        .run_ok();
    let text = std::fs::read_to_string(&fs).unwrap();
    let check = common::bin().args(["gains", "check"]).arg(&fs).run_ok();
    let out = String::from_utf8_lossy(&check.stdout);
    assert!(
        out.contains("full-state conditions for") && out.contains("all bounds hold"),
        "{out}"
    );
    assert!(out.contains("[xy] |eta_h|max <= B_h"), "{out}");
    // The switch's shipped gains ask for more tilt than the bound at 45 degrees of heading, and more than
    // g downward: the full-state check says so and exits 1.
    let o = common::bin()
        .args(["gains", "check", "assets/gains.toml", "--law", "full-state"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("Kz1 + Kz3 <= B_zl") && err.contains("|eta_h|max <= B_h"),
        "{err}"
    );
    // A full-state table given to the switch is refused at its `law` line, nothing flown.
    let line = 1 + text.lines().position(|l| l.starts_with("law = ")).unwrap();
    let o = common::bin()
        .args(["fly", "square3d", "--law", "switching", "--gains"])
        .arg(&fs)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("full-state.toml:{line}:"))
            && err.contains(
                "a gains table of the full-state law, given to a flight under the switching law"
            ),
        "{err}"
    );
    assert!(
        o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    // A full-state table that breaks its own tilt bound (x's K1 raised) is refused at that loop, nothing flown.
    let broken = dir.join("broken.toml");
    let x_at = text.find("[x]\nk1 = ").unwrap() + "[x]\nk1 = ".len();
    let k1_end = x_at + text[x_at..].find('\n').unwrap();
    std::fs::write(
        &broken,
        format!("{}{}{}", &text[..x_at], "3.0", &text[k1_end..]),
    )
    .unwrap();
    let k1_line = text[..x_at].lines().count();
    let o = common::bin()
        .args(["fly", "square3d", "--law", "full-state", "--gains"])
        .arg(&broken)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("broken.toml:{k1_line}:"))
            && err.contains("|eta_h|max <= B_h does not hold")
            && err.contains("nothing flown"),
        "{err}"
    );
    assert!(o.stdout.is_empty());
    // Flown without a gains file, the full-state law flies its own design: certified, no warning; the
    // switch's table under it is flown as asked, with the broken bound named.
    let o = common::bin()
        .args(["fly", "square3d", "--law", "full-state", "--json"])
        .run_ok();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("not certified"), "{err}");
    let o = common::bin()
        .args([
            "fly",
            "square3d",
            "--law",
            "full-state",
            "--json",
            "--gains",
        ])
        .arg(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/gains.toml"))
        .run_ok();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("not certified") && err.contains("for the full-state law"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_full_state_laws_roll_command_through_the_link_does_not_chatter() {
    // Its roll loop on its own bound B_phi (twice the pitch loop's on the AR.Drone) made the emulator's roll
    // command swing between -1 and +1 every few ticks through the link's inversion of the drone's attitude
    // loop; on the pitch loop's bound, as the switch's, it asks what the pitch command asks.
    let dir = common::scratch("laws-roll");
    let rrd = dir.join("square3d.rrd");
    common::bin()
        .args([
            "fly",
            "square3d",
            "--law",
            "full-state",
            "--model",
            "ardrone",
            "--save",
        ])
        .arg(&rrd)
        .run_ok();
    let rec = pvtol_station::readback::read(&rrd).unwrap();
    let rms = |name: &str| {
        let v = &rec.temporal[name].values;
        (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
    };
    let (roll, pitch) = (rms("inputs/roll"), rms("inputs/pitch"));
    assert!(
        roll < 0.1 && roll < 2.0 * pitch,
        "roll command RMS {roll}, pitch {pitch}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
