//! Flight records: complete from the first packet, self-contained, re-flown exactly, compared, and flown
//! from any directory with the built-in missions. Every test drives the real binary on real `.rrd` files.

use crate::common;
use common::RunExt;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{bin, scratch};
use pvtol_station::readback;

fn run(dir: &Path, args: &[&str]) -> Output {
    let mut c = bin();
    c.current_dir(dir).args(args);
    c.output().unwrap()
}

/// [`run`], asserting success with what the program printed.
fn run_ok(dir: &Path, args: &[&str]) -> Output {
    bin().current_dir(dir).args(args).run_ok()
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A copy of a shipped mission under another name in `dir`, so that the built-in copy cannot stand in for
/// it once it is deleted.
fn copied_mission(dir: &Path, name: &str) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("missions")
        .join(format!("{name}.toml"));
    let dst = dir.join(format!("copy-of-{name}.toml"));
    std::fs::copy(src, &dst).unwrap();
    dst
}

/// A gains file: the shipped defaults with Kz1 = 3.
fn changed_gains(dir: &Path) -> PathBuf {
    let text = pvtol_station::control::gains::DEFAULT_GAINS_TOML;
    let (head, tail) = text.split_once("[z]\n").unwrap();
    let tail = tail.replacen(tail.lines().next().unwrap(), "k1 = 3.0", 1);
    let p = dir.join("kz1-3.toml");
    std::fs::write(&p, format!("{head}[z]\n{tail}")).unwrap();
    p
}

#[test]
fn a_drone_that_never_takes_off_leaves_a_complete_record_and_null_metrics() {
    let dir = scratch("records-no-takeoff");
    let out = run(
        &dir,
        &[
            "fly",
            "hover",
            "--model",
            "ardrone",
            "--motor-fault",
            "--save",
            "stuck.rrd",
            "--json",
        ],
    );
    let (stdout, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(1), "{stdout}\n{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["ticks"].as_u64(), Some(0));
    for metric in [
        "rms_position_error_m",
        "max_position_error_m",
        "final_position_error_m",
        "max_abs_theta_deg",
        "thrust_impulse_ns",
        "saturation_fraction",
    ] {
        assert!(report[metric].is_null(), "{metric}: {}", report[metric]);
    }
    let error = report["error"].as_str().unwrap();
    assert!(
        error.contains("did not reach flight within 10.0 s"),
        "{error}"
    );
    // Events at their real (link) times, not all at 0: the give-up 10 s after the take-off command.
    let events = report["events"].as_array().unwrap();
    let at = |kind: &str| {
        events
            .iter()
            .find(|e| e["event"] == kind)
            .and_then(|e| e["link_s"].as_f64())
            .unwrap_or_else(|| panic!("no {kind} in {events:?}"))
    };
    let (takeoff, failed) = (at("takeoff_commanded"), at("failed"));
    assert!(
        takeoff > 0.1 && (failed - takeoff - 10.0).abs() < 0.1,
        "{takeoff} {failed}"
    );
    assert!(
        events.iter().all(|e| e["t_s"].is_null()),
        "no mission clock ran"
    );

    // The recording holds the battery, the state bits and the commands up to the give-up.
    let rec = readback::read(&dir.join("stuck.rrd")).unwrap();
    assert!(!rec.temporal.contains_key("pose/x"), "no control tick");
    for e in [
        "navdata/battery",
        "navdata/state",
        "navdata/ctrl_state",
        "pose/z",
        "link/rate_hz",
    ] {
        let s = &rec.link[e];
        assert!(
            s.t_ns.first().is_some_and(|t| *t < 200_000_000)
                && s.t_ns
                    .last()
                    .is_some_and(|t| *t as f64 * 1e-9 > failed - 0.5),
            "{e}: {:?}..{:?}",
            s.t_ns.first(),
            s.t_ns.last()
        );
    }
    // NaN where a packet has no demo option (the boot-strap packets before the navdata mode is set).
    let battery = &rec.link["navdata/battery"].values;
    let known: Vec<f64> = battery.iter().copied().filter(|b| !b.is_nan()).collect();
    assert!(known.len() + 5 >= battery.len(), "{battery:?}");
    assert!(
        known.iter().all(|b| *b > 90.0 && *b <= 100.0),
        "{battery:?}"
    );
    // State bit 12 (motors) is what kept it down.
    let states = &rec.link["navdata/state"].values;
    assert!(states.iter().any(|s| (*s as u32) & (1 << 12) != 0));
    let pcmd = &rec.link["commands/flag"];
    assert!(pcmd.t_ns.len() > 200, "{} PCMDs", pcmd.t_ns.len());
    let at_texts = &rec.link["commands/at"].texts;
    for want in [
        "AT*CONFIG=\"control:euler_angle_max\"",
        "AT*CTRL=4,0",
        "AT*FTRIM",
        "(take off)",
        "(land / stay landed)",
    ] {
        assert!(
            at_texts.iter().any(|t| t.contains(want)),
            "{want} not in {at_texts:?}"
        );
    }
    let ev = rec.events();
    let last_error = ev.iter().rev().find(|e| e.level == "ERROR").unwrap();
    assert!(
        last_error.link_s.is_some_and(|t| (t - failed).abs() < 0.01) && last_error.t_s.is_none(),
        "{last_error:?}"
    );

    let out = run(&dir, &["check", "stuck.rrd"]);
    let (_, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(
            "stuck.rrd: the mission never started: flight failed: the drone did not reach flight"
        ),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_shipped_mission_is_reflown_from_its_recording_alone_with_zero_deviation() {
    let dir = scratch("records-refly");
    let gains = changed_gains(&dir);
    let cases: [(&str, &[&str]); 5] = [
        ("hover", &[]),
        ("ellipse", &[]),
        ("positioning", &[]),
        (
            "hover",
            &["--model", "ardrone", "--loss", "0.1", "--seed", "5"],
        ),
        (
            "positioning",
            &["--model", "ardrone", "--loss", "0.1", "--seed", "9"],
        ),
    ];
    for (k, (name, model)) in cases.iter().enumerate() {
        let mission = copied_mission(&dir, name);
        let rrd = format!("{k}-{name}.rrd");
        let mut args = vec!["fly", mission.to_str().unwrap(), "--save", &rrd];
        args.extend(*model);
        run_ok(&dir, &args);
        // From the recording alone.
        std::fs::remove_file(&mission).unwrap();
        let out = run_ok(&dir, &["check", &rrd, "--refly", "--tol-m", "0"]);
        let (stdout, _) = text(&out);
        // On the ideal model the planar signals; through the link also the inputs and the 3-D signals
        // every link flight records (y, psi, their references, the yaw command).
        let want = if model.is_empty() { 16 } else { 24 };
        assert!(
            stdout.contains(&format!("all {want} signals within 0 of the recording")),
            "{stdout}"
        );
        let ticks_line = stdout.lines().find(|l| l.contains("ticks:")).unwrap();
        let counts: Vec<u64> = ticks_line
            .split(|c: char| !c.is_ascii_digit())
            .filter_map(|w| w.parse().ok())
            .collect();
        assert!(
            counts.len() == 2 && counts[0] == counts[1] && counts[0] > 2000,
            "{ticks_line}"
        );
        // A changed gain is caught and named (the thrust departs first).
        if k == 0 || k == 3 {
            let out = run(
                &dir,
                &["check", &rrd, "--refly", "--gains", gains.to_str().unwrap()],
            );
            let (stdout, stderr) = text(&out);
            assert_eq!(out.status.code(), Some(1), "{stdout}\n{stderr}");
            assert!(
                stderr.contains(
                    "the re-flown flight departs from the recording: first `forces/u` at 0.005 s"
                ),
                "{stderr}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn against_puts_two_flights_side_by_side_with_correct_deltas() {
    let dir = scratch("records-against");
    let gains = changed_gains(&dir);
    let fly = |rrd: &str, extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["fly", "positioning", "--json", "--save", rrd];
        args.extend(extra);
        let out = run_ok(&dir, &args);
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let a = fly("a.rrd", &[]);
    let b = fly("b.rrd", &["--gains", gains.to_str().unwrap()]);
    let out = run_ok(&dir, &["check", "a.rrd", "--against", "b.rrd"]);
    let (stdout, _) = text(&out);
    let row = |name: &str| -> Vec<f64> {
        let line = stdout
            .lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap_or_else(|| panic!("no {name} in {stdout}"));
        line[name.len() + 2..]
            .split_whitespace()
            .filter_map(|w| w.parse().ok())
            .collect()
    };
    for (name, key) in [
        ("RMS error after settle", "rms_position_error_m"),
        ("RMS error (all)", "rms_position_error_all_m"),
        ("thrust impulse", "thrust_impulse_ns"),
    ] {
        let v = row(name);
        let (x, y) = (a[key].as_f64().unwrap(), b[key].as_f64().unwrap());
        assert_eq!(v.len(), 3, "{name}: {v:?}");
        assert!(
            (v[0] - x).abs() < 1e-6 && (v[1] - y).abs() < 1e-6,
            "{name}: {v:?} vs {x} {y}"
        );
        assert!(
            (v[2] - (y - x)).abs() < 2e-6,
            "{name}: delta {} vs {}",
            v[2],
            y - x
        );
        assert!(y != x, "{name}: the two flights must differ");
    }
    assert!(
        stdout.contains("gains at the start that differ: Kz1 5.76635562100953 -> 3"),
        "{stdout}"
    );
    assert!(!stdout.contains("Ktheta1"), "only Kz1 differs: {stdout}");
    // The largest deviation is listed first, and it is a real one.
    let first = stdout
        .lines()
        .skip_while(|l| !l.contains("largest signal deviations"))
        .nth(2)
        .unwrap();
    let max: f64 = first.split_whitespace().nth(2).unwrap().parse().unwrap();
    assert!(max > 1e-4, "{first}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn against_says_when_the_missions_differ_and_honours_json_and_bounds() {
    let dir = scratch("records-against-differ");
    run_ok(&dir, &["fly", "hover", "--save", "hover.rrd"]);
    run_ok(&dir, &["fly", "square3d", "--save", "square.rrd"]);
    let out = run_ok(&dir, &["check", "square.rrd", "--against", "hover.rrd"]);
    let (stdout, _) = text(&out);
    assert!(
        stdout.contains("A: square.rrd: `square3d` (3-D)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("B: hover.rrd: `hover` (planar)"),
        "{stdout}"
    );
    assert!(stdout.contains("the missions differ"), "{stdout}");
    // The ideal model's planar hover records no 3-D signals: said, not silently left out.
    assert!(
        stdout.contains("signals only A holds (not compared):") && stdout.contains("pose/psi"),
        "{stdout}"
    );
    // --json: one JSON object, nothing else on stdout.
    let out = run_ok(
        &dir,
        &["check", "square.rrd", "--against", "hover.rrd", "--json"],
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["same_mission"], false, "{v}");
    assert_eq!(v["mission_a"], "square3d", "{v}");
    assert!(
        v["deviations"].as_array().is_some_and(|d| !d.is_empty()),
        "{v}"
    );
    // The same mission twice is the same mission.
    run_ok(&dir, &["fly", "hover", "--save", "hover2.rrd"]);
    let out = run_ok(
        &dir,
        &["check", "hover.rrd", "--against", "hover2.rrd", "--json"],
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["same_mission"], true, "{v}");
    // Bounds hold for both flights, each named when it fails.
    let out = crate::common::bin()
        .current_dir(&dir)
        .args([
            "check",
            "square.rrd",
            "--against",
            "hover.rrd",
            "--max-rms-m",
            "0.000001",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("A: RMS position error") && err.contains("B: RMS position error"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Writes a recording with the Rerun SDK directly: the pose and, if given, `recording/info` and
/// `mission/text`.
fn partial_recording(path: &Path, info: Option<&str>, mission: Option<&str>) {
    let rec = rerun::RecordingStreamBuilder::new("pvtol-station")
        .save(path)
        .unwrap();
    for k in 0..10 {
        rec.set_time("time", rerun::TimeCell::from_duration_nanos(k * 5_000_000));
        for e in pvtol_station::telemetry::schema::METRIC_INPUTS {
            rec.log(e.path, &rerun::Scalars::single(0.0)).unwrap();
        }
    }
    if let Some(i) = info {
        rec.log_static("recording/info", &rerun::TextDocument::new(i))
            .unwrap();
    }
    if let Some(m) = mission {
        rec.log_static("mission/text", &rerun::TextDocument::new(m))
            .unwrap();
    }
    // Ended as this program ends its recordings: only the parts named are missing.
    rec.log_static("recording/end", &rerun::TextDocument::new("complete"))
        .unwrap();
    rec.flush_blocking().unwrap();
}

#[test]
fn recordings_lacking_a_part_are_refused_by_name() {
    let dir = scratch("records-partial");
    // A complete one, to take its parts from.
    run_ok(&dir, &["fly", "hover", "--save", "full.rrd"]);
    let full = readback::read(&dir.join("full.rrd")).unwrap();
    let info = full.static_texts["recording/info"].clone();
    let mission = full.static_texts["mission/text"].clone();
    assert!(
        info.contains(&format!(
            "layout = {}",
            pvtol_station::telemetry::info::LAYOUT
        )) && info.contains("rerun_sdk = \"0.36.3\""),
        "{info}"
    );
    assert!(mission.contains("name = \"hover\""), "{mission}");

    // A recording that says it carries a digest and has its end, but lacks the digest, is not read at all.
    assert!(info.contains("digested = true"), "{info}");
    partial_recording(&dir.join("undigested.rrd"), Some(&info), Some(&mission));
    let out = run(&dir, &["check", "undigested.rrd"]);
    let (_, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("undigested.rrd: changed after it was written")
            && stderr.contains("recording/digest is missing"),
        "{stderr}"
    );
    // The other parts as a recording made before digests has them.
    let info = info.replace("digested = true\n", "");
    let layout = pvtol_station::telemetry::info::LAYOUT;
    let newer = info.replace(&format!("layout = {layout}"), "layout = 99");
    let newer_msg = format!("layout 99 is newer than this program's ({layout})");
    let cases: [(&str, Option<&str>, Option<&str>, &str); 4] = [
        ("old.rrd", None, None, "has no `recording/info`"),
        ("newer.rrd", Some(&newer), Some(&mission), &newer_msg),
        ("nomission.rrd", Some(&info), None, "has no `mission/text`"),
        (
            "garbled.rrd",
            Some("layout = 2\nprogram = 7"),
            Some(&mission),
            "recording/info",
        ),
    ];
    for (file, i, m, want) in cases {
        partial_recording(&dir.join(file), i, m);
        // The metrics still come from the pose...
        run_ok(&dir, &["check", file]);
        // ...but it cannot be re-flown, and says why.
        let out = run(&dir, &["check", file, "--refly"]);
        let (_, stderr) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{file}: {stderr}");
        assert!(
            stderr.contains(file) && stderr.contains(want),
            "{file}: {stderr}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_golden_recording_reflies_exactly() {
    // Re-record deliberately (README, "Saved flights as tests"): a change in the controller's behaviour
    // fails here first.
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/hover.rrd");
    let size = std::fs::metadata(&golden).unwrap().len();
    assert!(size <= 2 * 1024 * 1024, "{size} bytes");
    let dir = scratch("records-golden");
    let out = run_ok(
        &dir,
        &["check", golden.to_str().unwrap(), "--refly", "--tol-m", "0"],
    );
    let (stdout, _) = text(&out);
    assert!(
        stdout.contains("all 16 signals within 0 of the recording"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_built_in_missions_fly_from_any_directory() {
    let dir = scratch("records-anywhere");
    let out = run_ok(&dir, &["fly", "ellipse", "--json"]);
    let (stdout, _) = text(&out);
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["ticks"].as_u64(), Some(24_001));
    assert!(report["rms_position_error_m"].as_f64().unwrap() < 0.01);
    // The repository's path works too, outside the repository.
    run_ok(&dir, &["fly", "missions/positioning.toml"]);
    // The window's editor reads missions the same way: a built-in name loads where no file exists.
    let draft =
        pvtol_station::app::mission_editor::MissionDraft::load(Path::new("positioning-arrival"));
    assert_eq!(draft.map(|d| d.waypoints.len()).ok(), Some(6));
    let out = run(&dir, &["missions"]);
    let (stdout, _) = text(&out);
    for name in ["ellipse", "hover", "positioning"] {
        assert!(
            stdout.lines().any(|l| l.trim_start().starts_with(name)),
            "{stdout}"
        );
    }
    let out = run(&dir, &["fly", "elipse"]);
    let (_, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr.contains("elipse: cannot read: no such file, and not a built-in mission (built in: climb-turn, ellipse, ellipse45, hover, orbit, positioning, positioning-arrival, square3d)"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
