//! Malformed and invalid mission and gains files: each gets an error naming the file, the line (and column)
//! and what was expected; the program exits 2 and never panics.

use std::path::PathBuf;
use std::process::Command;

fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pvtol-station-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const SEG: &str = "[[segment]]\nkind = \"hover\"\nduration_s = 5.0\n";

const GAINS_OK: &str = "[z]\nk1 = 5.0\nk2 = 8.0\nk3 = 6.25\nk4 = 16.0\n[theta]\nk1 = 11.0\nk2 = 6.0\nk3 = 30.25\nk4 = 9.0\n[x]\nk1 = 1.5\nk2 = 1.0\nk3 = 0.5625\nk4 = 1.9\n";

/// A valid ellipse (the paper's), to be broken one field at a time.
const ELLIPSE: &str = "[[segment]]\nkind = \"ellipse\"\ncenter = { x = 0, z = 1.5 }\nsemi_axes = { x = 3, z = 1 }\nperiod_s = 120\n";

/// A valid orbit (the built-in's), to be broken one field at a time.
const ORBIT: &str = "[[segment]]\nkind = \"orbit\"\ncenter = { x = 0, y = 0 }\nradius_m = 1.5\naltitude_m = 1.5\nperiod_s = 30\n";

/// One loop's valid gains, for the 3-D loops' tables.
const LOOP_OK: &str = "k1 = 1.5\nk2 = 1.0\nk3 = 0.5625\nk4 = 1.9\n";

/// (file name, contents, command, expected fragments of stderr).
fn cases() -> Vec<(&'static str, String, &'static str, Vec<&'static str>)> {
    vec![
        ("syntax.toml", "name = \"x\"\n[[segment]\nkind = \"hover\"\n".into(), "fly", vec!["syntax.toml:2:11", "unclosed array table, expected `]`"]),
        ("no_segments.toml", "name = \"empty\"\n".into(), "fly", vec!["no_segments.toml", "expected at least one [[segment]]"]),
        (
            "unknown_kind.toml",
            "[[segment]]\nkind = \"elipse\"\nduration_s = 3\n".into(),
            "fly",
            vec!["unknown_kind.toml:2:8", "unknown variant `elipse`", "expected one of"],
        ),
        (
            "negative_duration.toml",
            format!("{SEG}\n[[segment]]\nkind = \"hover\"\nduration_s = -2.0\n"),
            "fly",
            vec!["negative_duration.toml:7:1", "segment 2 (hover) duration_s", "expected a duration or size > 0, got -2"],
        ),
        (
            "below_ground.toml",
            "[[segment]]\nkind = \"waypoints\"\npoints = [\n  { x = 0.0, z = 1.0, hold_s = 5 },\n  { x = 1.0, z = -0.5, hold_s = 5 },\n]\n".into(),
            "fly",
            vec!["below_ground.toml:5:3", "points[1].z", "z >= 0", "got -0.5"],
        ),
        (
            "nan.toml",
            "[[segment]]\nkind = \"hover\"\nx = nan\nz = 1.0\nduration_s = 1\n".into(),
            "fly",
            vec!["nan.toml:3:1", "segment 1 (hover) x", "expected a finite number, got NaN"],
        ),
        (
            "ellipse_ground.toml",
            "[[segment]]\nkind = \"ellipse\"\ncenter = { x = 0, z = 0.5 }\nsemi_axes = { x = 3, z = 1 }\nperiod_s = 120\n".into(),
            "fly",
            vec!["ellipse_ground.toml:4:1", "below the ground"],
        ),
        (
            "zero_period.toml",
            "[[segment]]\nkind = \"ellipse\"\ncenter = { x = 0, z = 1.5 }\nsemi_axes = { x = 3, z = 1 }\nperiod_s = 0\n".into(),
            "fly",
            vec!["zero_period.toml:5:1", "period_s", "expected a duration or size > 0, got 0"],
        ),
        (
            "wrong_type.toml",
            "[[segment]]\nkind = \"hover\"\nduration_s = \"ten\"\n".into(),
            "fly",
            vec!["wrong_type.toml:3:14", "segment 1 (hover)", "invalid type: string \"ten\", expected f64"],
        ),
        (
            "typo_field.toml",
            "[[segment]]\nkind = \"hover\"\nduraton_s = 4\n".into(),
            "fly",
            vec!["typo_field.toml:", "unknown field `duraton_s`", "duration_s"],
        ),
        (
            "bad_params.toml",
            format!("[params]\nmass_kg = 0.38\niyy_kgm2 = -1.0\n\n{SEG}"),
            "fly",
            vec!["bad_params.toml:3:1", "[params] iyy_kgm2", "expected a finite number > 0"],
        ),
        (
            "missing_gains.toml",
            format!("gains = \"nowhere/gains.toml\"\n{SEG}"),
            "fly",
            vec!["missing_gains.toml:1:1", "gains file", "does not exist"],
        ),
        ("negative_gain.toml", GAINS_OK.replace("k3 = 30.25", "k3 = -30.25"), "gains check", vec!["negative_gain.toml:9:1", "[theta] k3", "expected a finite gain > 0, got -30.25"]),
        ("missing_gain.toml", GAINS_OK.replace("k4 = 1.9\n", ""), "gains check", vec!["missing_gain.toml:", "missing field `k4`"]),
        ("partial_3d.toml", format!("{GAINS_OK}[psi]\nk1 = 4.2\nk2 = 4.0\nk3 = 4.41\nk4 = 4.0\n"), "gains check", vec!["partial_3d.toml:16:2", "[psi] sets a 3-D loop, but [y] and [phi] are missing", "all three of [y], [phi], [psi]"]),
        ("negative_3d_gain.toml", format!("{GAINS_OK}[y]\n{LOOP_OK}[phi]\n{LOOP_OK}[psi]\n{}", LOOP_OK.replace("k3 = 0.5625", "k3 = -0.5")), "gains check", vec!["negative_3d_gain.toml:29:1", "[psi] k3", "expected a finite gain > 0, got -0.5"]),
        ("missing_loop.toml", GAINS_OK.split("[x]").next().unwrap().to_owned(), "gains check", vec!["missing_loop.toml", "missing field `x`"]),
        ("gains_unknown_key.toml", GAINS_OK.replace("k2 = 8.0", "k5 = 8.0"), "gains check", vec!["gains_unknown_key.toml:3:1", "unknown field `k5`", "expected one of `k1`, `k2`, `k3`, `k4`"]),
        // The 3-D surfaces: every centre within reach on both axes, every heading and phase within a turn,
        // every lap within the drone's tilt and climb.
        ("ellipse_far_y.toml", ELLIPSE.replace("center = { x = 0, z = 1.5 }", "center = { x = 0, y = 1e308, z = 1.5 }"), "fly", vec!["ellipse_far_y.toml:3:1", "segment 1 (ellipse) center", "expected |y| <= 100 m", "got 1.000e308"]),
        ("ellipse_150_y.toml", ELLIPSE.replace("center = { x = 0, z = 1.5 }", "center = { x = 0, y = 150, z = 1.5 }"), "fly", vec!["ellipse_150_y.toml:3:1", "expected |y| <= 100 m", "got 150"]),
        ("ellipse_turned_out.toml", ELLIPSE.replace("center = { x = 0, z = 1.5 }", "center = { x = 0, y = 99, z = 1.5 }") + "heading_deg = 90\n", "fly", vec!["ellipse_turned_out.toml:4:1", "the ellipse reaches past its bound", "|y| <= 100 m"]),
        ("ellipse_heading_huge.toml", ELLIPSE.to_owned() + "heading_deg = 1e308\n", "fly", vec!["ellipse_heading_huge.toml:6:1", "heading_deg", "expected an angle from -360 to 360 deg, got 1.000e308"]),
        ("ellipse_climbs.toml", ELLIPSE.replace("semi_axes = { x = 3, z = 1 }", "semi_axes = { x = 0.1, z = 1 }").replace("period_s = 120", "period_s = 5"), "fly", vec!["ellipse_climbs.toml:5:1", "period_s", "climbs at up to 1.257 m/s", "control_vz_max allows (0.7 m/s)"]),
        ("orbit_too_fast.toml", ORBIT.replace("radius_m = 1.5", "radius_m = 99"), "fly", vec!["orbit_too_fast.toml:6:1", "segment 1 (orbit) period_s", "20.73 m/s with 4.343 m/s^2", "52.5 deg of tilt", "euler_angle_max allows (12 deg)"]),
        ("orbit_tick.toml", ORBIT.replace("period_s = 30", "period_s = 1e-9"), "fly", vec!["orbit_tick.toml:6:1", "deg of tilt", "expected a longer period"]),
        ("orbit_far_y.toml", ORBIT.replace("center = { x = 0, y = 0 }", "center = { x = 0, y = 150 }"), "fly", vec!["orbit_far_y.toml:3:1", "expected |y| <= 100 m", "got 150"]),
        ("orbit_heading.toml", ORBIT.to_owned() + "heading = -1e9\n", "fly", vec!["orbit_heading.toml:", "expected \"tangent\" or an angle from -360 to 360 deg, got -1.000e9"]),
        ("waypoint_heading.toml", "[[segment]]\nkind = \"waypoints\"\npoints = [{ x = 0, z = 1, hold_s = 1, heading = 1e308 }]\n".into(), "fly", vec!["waypoint_heading.toml:3:", "points[0].heading", "expected \"los\" or an angle from -360 to 360 deg, got 1.000e308"]),
        ("waypoint_heading_word.toml", "[[segment]]\nkind = \"waypoints\"\npoints = [{ x = 0, z = 1, hold_s = 1, heading = \"north\" }]\n".into(), "fly", vec!["waypoint_heading_word.toml:3:", "got \"north\""]),
        // Moves as the laps: a waypoint's transition within the drone's tilt and climb, and a 3-D mission's
        // turns counted in its length (each leg that turns holds dwell_s in ALIGN).
        ("move_too_fast.toml", "[[segment]]\nkind = \"waypoints\"\ntransition_s = 0.5\npoints = [{ x = 0, z = 1, hold_s = 1 }, { x = 10, z = 1, hold_s = 1 }]\n".into(), "fly", vec!["move_too_fast.toml:", "segment 1 (waypoints) transition_s", "the move from (x 0, z 1) to (x 10, z 1) takes 0.5 s, but a drone needs at least 4.38 s for 10 m across at the 2.085 m/s^2 the 12 deg of euler_angle_max give", "expected a transition_s of at least 4.38 s"]),
        ("move_falls.toml", "[[segment]]\nkind = \"takeoff\"\naltitude_m = 3\nduration_s = 2\n[[segment]]\nkind = \"land\"\nduration_s = 0.5\n".into(), "fly", vec!["move_falls.toml:7:1", "segment 2 (land) duration_s", "the move from (x 0, z 3) to (x 0, z 0) takes 0.5 s, but a drone needs at least 1.106 s for 3 m up or down at gravity's 9.81 m/s^2"]),
        ("many_turns.toml", format!("[switching]\ndwell_s = 2.0\n[[segment]]\nkind = \"waypoints\"\ntransition_s = 2\npoints = [{}]\n", (0..1000).map(|k| format!("{{ x = {}, y = {}, z = 1, hold_s = 0.01 }}", [0.0, 0.4, 0.4, 0.0][k % 4], [0.0, 0.0, 0.4, 0.4][k % 4])).collect::<Vec<_>>().join(", ")), "fly", vec!["many_turns.toml:2:1", "its 999 legs that turn each wait at least dwell_s = 2 s in ALIGN", "at least 4008 s, expected at most 3600 s"]),
        ("not_utf8.toml", String::from_utf8_lossy(b"name = \"a\"\n").into_owned() + "\u{0}", "fly", vec!["not_utf8.toml"]),
    ]
}

#[test]
fn every_malformed_file_gets_a_located_error_and_exit_code_2() {
    let dir = scratch();
    let cases = cases();
    assert!(cases.len() >= 10);
    for (name, text, cmd, expected) in cases {
        let path = dir.join(name);
        std::fs::write(&path, &text).unwrap();
        let mut c = Command::new(env!("CARGO_BIN_EXE_pvtol-station"));
        c.args(cmd.split(' ')).arg(&path);
        let out = c.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{name}: exit {:?}, stderr: {err}",
            out.status.code()
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
        for e in expected {
            assert!(err.contains(e), "{name}: expected `{e}` in:\n{err}");
        }
    }
    // A file that does not exist is bad input too.
    let out = Command::new(env!("CARGO_BIN_EXE_pvtol-station"))
        .args(["fly", "/nonexistent/m.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/m.toml: cannot read"));
}

#[test]
fn a_screenshot_run_never_flies_a_real_drone() {
    let png = std::env::temp_dir().join(format!("pvtol-never-{}.png", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_pvtol-station"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["--drone", "192.168.1.1", "--screenshot-to"])
        .arg(&png)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--screenshot-to takes off and flies by itself")
            && err.contains("not the one at --drone 192.168.1.1"),
        "{err}"
    );
    assert!(!png.exists());
}

#[test]
fn bad_flags_are_exit_2_and_what_the_system_refuses_is_exit_3() {
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_pvtol-station"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(args)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    for (args, expected) in [
        (
            &["fly", "hover", "--model", "ardrone", "--crosswind", "1e308"][..],
            "expected a wind speed from -10 to 10 m/s, got 1.000e308",
        ),
        (
            &[
                "fly",
                "hover",
                "--drone",
                "127.0.0.1",
                "--takeoff-timeout-s",
                "1e308",
            ],
            "got 1.000e308",
        ),
        (&["sim-drone", "--yaw-drift", "1e308"], "got 1.000e308"),
        (&["--speed", "1e308"], "got 1.000e308"),
        (
            &["fly", "hover", "--at-port", "6000"],
            "--at-port: it applies to a drone over UDP (--drone)",
        ),
        (
            &[
                "fly",
                "hover",
                "--model",
                "ardrone",
                "--navdata-port",
                "6000",
            ],
            "--navdata-port: it applies to a drone over UDP (--drone)",
        ),
        (
            &["gains", "tune", "hover", "--seeds", "2"],
            "--seeds: the ideal model has no noise to seed",
        ),
        (
            &["--window-size", "10x10"][..],
            "expected WIDTHxHEIGHT in pixels like 1600x1000",
        ),
        (
            &["--viewer", "bogus"],
            "expected spawn, web, connect=URL or none, got `bogus`",
        ),
        (
            &["sim-drone", "--loss", "2"],
            "expected a fraction in [0, 1], got `2`",
        ),
        (
            &["fly", "missions/hover.toml", "--takeoff-timeout-s=-1"],
            "expected a number of seconds from 0 to 3600 s, got -1",
        ),
    ] {
        let (code, err) = run(args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
    }
    // A port already taken: the operating system refuses, exit 3.
    let taken = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let (code, err) = run(&["sim-drone", "--at-port", &port, "--navdata-port", "0"]);
    assert_eq!(code, Some(3), "{err}");
    assert!(
        err.contains(&format!("cannot bind 127.0.0.1 (AT {port}")),
        "{err}"
    );
    // A file that cannot be written (its directory does not exist): exit 3, and nothing is left behind.
    let (code, err) = run(&["gains", "design", "--out", "/nonexistent-dir/g.toml"]);
    assert_eq!(code, Some(3), "{err}");
    assert!(
        err.contains("/nonexistent-dir/g.toml: cannot write"),
        "{err}"
    );
}

#[test]
fn messages_are_in_the_files_words_and_nothing_from_outside_reaches_the_terminal_raw() {
    let dir = scratch().join("words");
    std::fs::create_dir_all(&dir).unwrap();
    let seg = "[[segment]]\nkind = \"waypoints\"\npoints = [{ x = 0, z = 1, hold_s = 1 }]\n";
    for (name, text, expected, not) in [
        ("twice.toml", format!("[[switching]]\nlateral = \"yz\"\n{seg}"), "twice.toml:1:1: [switching] is one table: expected [switching], not [[switching]]", "invalid type: map"),
        ("heading_bool.toml", "[[segment]]\nkind = \"waypoints\"\npoints = [{ x = 0, z = 1, hold_s = 1, heading = true }]\n".into(), "expected a heading: a number of degrees, or \"los\"", "HeadingSpec"),
        ("switching_int.toml", format!("switching = 3\n{seg}"), "expected the table [switching]", "SwitchingSpec"),
        ("center_int.toml", "[[segment]]\nkind = \"orbit\"\ncenter = 5\nradius_m = 1\naltitude_m = 1\nperiod_s = 30\n".into(), "expected a centre { x = .., y = .. }", "CenterSpec"),
        ("point_int.toml", "[[segment]]\nkind = \"ellipse\"\ncenter = 5\nsemi_axes = { x = 1, z = 1 }\nperiod_s = 60\n".into(), "expected a point { x = .., z = .. }", "PointSpec"),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_pvtol-station")).arg("fly").arg(&path).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(expected) && !err.contains(not), "{name}: {err}");
    }
    // A file name with a terminal's escape codes and a newline is written escaped; so is a symlink loop's.
    let evil = dir.join("evil\u{1b}]0;pwned\u{7}\u{1b}[31mred\nline.toml");
    std::fs::write(&evil, "[[segment]]\nkind = \"hover\"\nduration_s = -1\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_pvtol-station"))
        .arg("fly")
        .arg(&evil)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(!err.contains('\u{1b}') && !err.contains('\u{7}'), "{err:?}");
    assert!(
        err.contains("evil\\u{1b}]0;pwned") && err.contains("red\\nline.toml:3:1"),
        "{err:?}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
    #[cfg(unix)]
    {
        let (a, b) = (dir.join("loop-a.toml"), dir.join("loop-b.toml"));
        let _ = std::fs::remove_file(&a);
        let _ = std::fs::remove_file(&b);
        std::os::unix::fs::symlink(&b, &a).unwrap();
        std::os::unix::fs::symlink(&a, &b).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_pvtol-station"))
            .arg("fly")
            .arg(&a)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains("symbolic links") && !err.contains("no such file"),
            "{err}"
        );
    }
}
