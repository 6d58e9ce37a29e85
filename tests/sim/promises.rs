//! The input promises of the README held against careless and hostile use: certification that
//! holds, cross-checks between a mission's tables, output that cannot panic, readers that refuse what is cut
//! off or not a file, waits that end, and flags that mean what they say. Each case runs the binary.

use crate::common::{self, RunExt, bin, scratch};

use std::path::Path;

/// Runs the binary in `dir` with `args`: (exit code, stdout, stderr).
fn run_in(dir: &Path, args: &[&str]) -> (Option<i32>, String, String) {
    let out = bin().current_dir(dir).args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Asserts exit code 2 (bad input) and every fragment in stderr, and that nothing panicked.
fn refused(dir: &Path, args: &[&str], fragments: &[&str]) {
    let (code, _, err) = run_in(dir, args);
    assert_eq!(code, Some(2), "{args:?}: {err}");
    for f in fragments {
        assert!(err.contains(f), "{args:?}: expected `{f}` in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

const HOVER: &str = "[[segment]]\nkind = \"hover\"\nz = 1.0\nduration_s = 5.0\n";

#[test]
fn values_that_cannot_fly_together_are_refused_naming_both_tables() {
    let dir = scratch("promises-tables");
    let cases: [(&str, String, &[&str]); 16] = [
        (
            "fps.toml",
            format!("[drone]\nvideo_fps = 60\n{HOVER}"),
            &["fps.toml:2:1", "[drone] video_fps", "from 1 to 30, got 60"],
        ),
        (
            "codec.toml",
            format!("[drone]\nvideo_codec = \"h265\"\n{HOVER}"),
            &["codec.toml:2:15", "unknown variant `h265`", "`h264_360p`, `h264_720p`, `mpeg4_360p`"],
        ),
        (
            "camera.toml",
            format!("[drone]\ncamera = \"left\"\n{HOVER}"),
            &["camera.toml:2:10", "expected `front` or `bottom`"],
        ),
        (
            "tilt.toml",
            format!("[drone]\neuler_angle_max = 0.01\n{HOVER}"),
            &[
                "tilt.toml:2:1",
                "[drone] euler_angle_max",
                "below the controller's theta_max ([control] theta_max_deg = 12)",
                "at least 0.2094 rad",
            ],
        ),
        (
            "tiny.toml",
            format!("[drone]\neuler_angle_max = 1e-320\n{HOVER}"),
            &["[drone] euler_angle_max", "at least 0.001 rad", "six decimals"],
        ),
        (
            "ceiling.toml",
            format!(
                "{}\n[drone]\naltitude_max = 1000.0\n",
                std::fs::read_to_string(
                    Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/ellipse.toml")
                )
                .unwrap()
            ),
            &[
                "[drone] altitude_max",
                "1000 mm is not above the mission's highest reference, z = 2.5 m",
            ],
        ),
        (
            "slow.toml",
            format!("[control]\nrate_hz = 0.1\n{HOVER}"),
            &["[control] rate_hz", "from 20 to 1000 Hz, got 0.1"],
        ),
        (
            "subnormal.toml",
            format!("[control]\nrate_hz = 1e-320\n{HOVER}"),
            &["[control] rate_hz", "from 20 to 1000 Hz, got 1.000e-320"],
        ),
        (
            "gravity.toml",
            format!("[params]\ngravity_mps2 = 1e308\n{HOVER}"),
            &["[params] gravity_mps2", "from 0.1 to 100, got 1.000e308"],
        ),
        (
            "filter.toml",
            format!("[control]\npitch_filter_rad_s = 1e308\n{HOVER}"),
            &["[control] pitch_filter_rad_s", "at most 10000, got 1.000e308"],
        ),
        (
            "long.toml",
            "[[segment]]\nkind = \"hover\"\nz = 1.0\nduration_s = 1e6\n".into(),
            &[
                "long.toml",
                "the mission lasts 1.000e6 s: expected at most 3600 s",
            ],
        ),
        (
            "forever.toml",
            "[[segment]]\nkind = \"waypoints\"\nadvance = \"on_arrival\"\npoints = [ { x = 0.0, z = 1.0, hold_s = 1.0, timeout_s = 1e308 } ]\n".into(),
            &["forever.toml", "expected at most 3600 s"],
        ),
        (
            "far.toml",
            "[[segment]]\nkind = \"waypoints\"\npoints = [ { x = 1e308, z = 1.0, hold_s = 2.0 } ]\n".into(),
            &["far.toml:3:", "points[0].x: expected a finite |x| <= 100 m, got 1.000e308"],
        ),
        (
            "high.toml",
            "[[segment]]\nkind = \"hover\"\nz = 150.0\nduration_s = 5.0\n".into(),
            &["high.toml:", "segment 1 (hover) z: expected z <= 100 m", "got 150"],
        ),
        (
            "wide.toml",
            "[[segment]]\nkind = \"ellipse\"\ncenter = { x = 90.0, z = 2.0 }\nsemi_axes = { x = 20.0, z = 1.0 }\nperiod_s = 20.0\n".into(),
            &["wide.toml:", "segment 1 (ellipse) semi_axes", "expected |x| <= 100 m", "got 110"],
        ),
        (
            "start.toml",
            format!("[start]\nx = -1e9\nz = 0.0\n{HOVER}"),
            &["start.toml:", "[start] x: expected |x| <= 100 m", "got -1.000e9"],
        ),
    ];
    for (name, text, fragments) in cases {
        std::fs::write(dir.join(name), text).unwrap();
        refused(&dir, &["fly", name, "--save", "x.rrd"], fragments);
        assert!(
            !dir.join("x.rrd").exists(),
            "{name}: nothing is left behind"
        );
    }
    // A drone profile given on the command line is cross-checked against the mission it would fly.
    std::fs::write(dir.join("low.toml"), "[drone]\naltitude_max = 1500.0\n").unwrap();
    refused(
        &dir,
        &[
            "fly",
            &format!("{}/missions/ellipse.toml", env!("CARGO_MANIFEST_DIR")),
            "--model",
            "ardrone",
            "--drone-config",
            "low.toml",
        ],
        &[
            "low.toml: [drone] altitude_max",
            "z = 2.5 m",
            "ellipse.toml",
        ],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_profile_is_certified_on_its_own_and_switches_keep_their_dwell_even_on_arrival() {
    let dir = scratch("promises-profiles");
    bin()
        .current_dir(&dir)
        .args(["gains", "design", "--out", "soft.toml"])
        .run_ok();
    // Kz1 + Kz3 = 10 + 25 = 35, far above B_z for Table 1's vehicle and a = 2.5.
    std::fs::write(
        dir.join("hot.toml"),
        "[z]\nk1 = 10.0\nk2 = 8.0\nk3 = 25.0\nk4 = 16.0\n[theta]\nk1 = 11.0\nk2 = 6.0\nk3 = 30.25\nk4 = 9.0\n[x]\nk1 = 1.5\nk2 = 1.0\nk3 = 0.5625\nk4 = 1.9\n",
    )
    .unwrap();
    let mission = |first: &str, second: &str| {
        format!(
            "name = \"two\"\n[profiles]\nsoft = \"soft.toml\"\nhot = \"hot.toml\"\n\
             [[segment]]\nkind = \"hover\"\nz = 1.0\nduration_s = 5.0\ngains = \"{first}\"\n\
             [[segment]]\nkind = \"hover\"\nz = 1.2\nduration_s = 5.0\ngains = \"{second}\"\n"
        )
    };
    std::fs::write(dir.join("m.toml"), mission("soft", "hot")).unwrap();
    refused(
        &dir,
        &["fly", "m.toml"],
        &[
            "hot.toml",
            "gain profile `hot` of mission `two` is not certified for its vehicle",
            "Kz1 + Kz3 <= B_z does not hold (35 >",
        ],
    );
    refused(
        &dir,
        &["fly", "m.toml", "--model", "ardrone"],
        &["gain profile `hot`"],
    );
    // The same set as a mission's gains is legal to fly, flagged.
    let (code, _, err) = run_in(
        &dir,
        &[
            "fly",
            &format!("{}/missions/hover.toml", env!("CARGO_MANIFEST_DIR")),
            "--gains",
            "hot.toml",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("warning: the gains (hot.toml) are not certified for this mission's vehicle: Kz1 + Kz3 <= B_z"),
        "{err}"
    );
    // On arrival, a point can end as soon as its hold: the dwell counts that, not its time-out.
    std::fs::write(
        dir.join("arrive.toml"),
        "name = \"arrive\"\n[profiles]\nsoft = \"soft.toml\"\nsame = \"soft.toml\"\n\
         [[segment]]\nkind = \"waypoints\"\nadvance = \"on_arrival\"\ntransition_s = 0.0\ngains = \"soft\"\n\
         points = [ { x = 0.0, z = 1.0, hold_s = 0.5, timeout_s = 20.0 } ]\n\
         [[segment]]\nkind = \"hover\"\nz = 1.0\nduration_s = 5.0\ngains = \"same\"\n",
    )
    .unwrap();
    refused(
        &dir,
        &["fly", "arrive.toml"],
        &[
            "switches to `same` as soon as 0.500 s after the last switch (an on-arrival point can end once its \
             hold_s has passed): at least 2 s",
        ],
    );
    // A dwell just short of the limit is never printed as the limit.
    std::fs::write(
        dir.join("short.toml"),
        "name = \"short\"\n[profiles]\nsoft = \"soft.toml\"\nsame = \"soft.toml\"\n\
         [[segment]]\nkind = \"hover\"\nz = 1.0\nduration_s = 1.9995\ngains = \"soft\"\n\
         [[segment]]\nkind = \"hover\"\nz = 1.0\nduration_s = 5.0\ngains = \"same\"\n",
    )
    .unwrap();
    refused(&dir, &["fly", "short.toml"], &["as soon as 1.999 s after"]);
    // `gains tune` does not pretend to tune a mission whose segments fly their own profiles, and leaves no
    // out-dir behind.
    std::fs::write(dir.join("ok.toml"), mission("soft", "soft")).unwrap();
    let (code, _, err) = run_in(&dir, &["gains", "tune", "ok.toml", "--out-dir", "t"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("the mission's segments fly their own gain profiles (`soft`)"),
        "{err}"
    );
    assert!(
        !dir.join("t").exists(),
        "the out-dir made for the run is gone"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn output_to_a_full_disk_or_a_closed_pipe_never_panics() {
    for args in [&["missions"][..], &["gains", "design"]] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = bin().args(args).stdout(full).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(3), "{args:?}: {err}");
        assert!(
            err.contains("cannot write to stdout")
                && err.contains("the output above is incomplete"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        // A reader that has gone before the first line: quiet, with the status of `cat` in its place.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = bin().args(args).stdout(writer).output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(pvtol_station::cli::STATUS_PIPE_CLOSED),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            out.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn what_is_not_a_regular_file_or_would_be_overwritten_is_refused() {
    let dir = scratch("promises-files");
    let fifo = dir.join("pipe.toml");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    // Would block forever on open or read if it were read.
    refused(
        &dir,
        &["fly", "pipe.toml"],
        &[
            "pipe.toml",
            "expected a regular file, found a FIFO (named pipe)",
        ],
    );
    refused(
        &dir,
        &["fly", "/dev/zero"],
        &["/dev/zero", "found a device"],
    );
    refused(&dir, &["check", "pipe.toml"], &["expected a regular file"]);
    // The screenshot is a new file, as every output is: refused before any window opens.
    std::fs::write(dir.join("shot.png"), b"the operator's picture").unwrap();
    refused(
        &dir,
        &["--screenshot-to", "shot.png"],
        &["shot.png: already exists; not overwritten"],
    );
    assert_eq!(
        std::fs::read(dir.join("shot.png")).unwrap(),
        b"the operator's picture"
    );
    // Written files keep the user's umask (0600 would hide them from the group).
    bin()
        .current_dir(&dir)
        .args(["gains", "design", "--out", "g.toml"])
        .run_ok();
    use std::os::unix::fs::PermissionsExt as _;
    let mode = std::fs::metadata(dir.join("g.toml"))
        .unwrap()
        .permissions()
        .mode()
        & 0o777;
    // SAFETY: umask only reads and sets this process's mask (restored at once).
    let umask = unsafe {
        let m = libc::umask(0o022);
        libc::umask(m);
        m
    };
    assert_eq!(mode, 0o666 & !(umask as u32), "{mode:o}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn flags_mean_what_they_say_or_are_refused_with_the_reason() {
    let dir = scratch("promises-flags");
    let hover = format!("{}/missions/hover.toml", env!("CARGO_MANIFEST_DIR"));
    for (flag, value) in [
        ("--seed", Some("5")),
        ("--loss", Some("0.1")),
        ("--motor-fault", None),
        ("--drone-config", Some("d.toml")),
        ("--take-over", None),
    ] {
        let mut args = vec!["fly", hover.as_str(), flag];
        args.extend(value);
        refused(&dir, &args, &[flag, "applies to", "not flown"]);
    }
    refused(
        &dir,
        &["fly", &hover, "--drone", "127.0.0.1", "--loss", "0.1"],
        &["--loss: it applies to the emulated drone"],
    );
    // --headless flies the mission it is given, not the ellipse, and refuses the window's flags.
    std::fs::write(
        dir.join("bad.toml"),
        "[[segment]]\nkind = \"hover\"\nduration_s = -1\n",
    )
    .unwrap();
    refused(
        &dir,
        &["--headless", "--mission", "bad.toml"],
        &["bad.toml:3:1"],
    );
    refused(
        &dir,
        &["--headless", "--drone", "127.0.0.1"],
        &["--headless opens no window, so it does not take --drone"],
    );
    // Bounds that NaN would make pass, and --tol-m that means nothing without --refly.
    refused(
        &dir,
        &["check", "x.rrd", "--max-rms-m", "nan"],
        &["expected a finite number >= 0, got NaN"],
    );
    refused(
        &dir,
        &["check", "x.rrd", "--settle-s", "nan"],
        &["expected a finite number >= 0"],
    );
    refused(&dir, &["check", "x.rrd", "--tol-m", "0.1"], &["--refly"]);
    // A design at the edge of the floats is refused, never written with inf and NaN.
    refused(
        &dir,
        &["gains", "design", "--xddot-max", "1e308", "--out", "g.toml"],
        &["the design overflows for these inputs"],
    );
    assert!(!dir.join("g.toml").exists());
    // A malformed viewer URL is bad input; a viewer that does not answer is an error within seconds.
    refused(
        &dir,
        &["fly", &hover, "--connect", "foo"],
        &["--connect foo", "expected a viewer proxy URL"],
    );
    let closed = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = closed.local_addr().unwrap().port();
    drop(closed);
    let started = std::time::Instant::now();
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let (code, _, err) = run_in(&dir, &["fly", &hover, "--connect", &url]);
    assert_eq!(code, Some(3), "{err}");
    assert!(
        err.contains("no Rerun viewer answers at 127.0.0.1:"),
        "{err}"
    );
    assert!(started.elapsed() < std::time::Duration::from_secs(10));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A recording as another program (or a tamperer) could write it: these static texts, then ten ticks of
/// pose, so that it reads as a flight that started.
fn crafted_recording(path: &Path, statics: &[(&str, String)]) {
    let rec = rerun::RecordingStreamBuilder::new("pvtol-station")
        .save(path)
        .unwrap();
    for (entity, text) in statics {
        rec.log_static(*entity, &rerun::TextDocument::new(text.as_str()))
            .unwrap();
    }
    for k in 0..10 {
        rec.set_time("time", rerun::TimeCell::from_duration_nanos(k * 5_000_000));
        for e in pvtol_station::telemetry::schema::METRIC_INPUTS {
            rec.log(e.path, &rerun::Scalars::single(0.0)).unwrap();
        }
    }
    rec.flush_blocking().unwrap();
}

#[test]
fn check_refuses_a_recording_cut_off_stopped_or_carrying_bad_gains() {
    let dir = scratch("promises-check");
    let hover = format!("{}/missions/hover.toml", env!("CARGO_MANIFEST_DIR"));
    bin()
        .current_dir(&dir)
        .args(["fly", &hover, "--save", "whole.rrd"])
        .run_ok();
    let (code, out, err) = run_in(&dir, &["check", "whole.rrd"]);
    assert_eq!(code, Some(0), "{out}{err}");
    // The same flight cut at half its size, as a crash mid-flight leaves it.
    let bytes = std::fs::read(dir.join("whole.rrd")).unwrap();
    std::fs::write(dir.join("cut.rrd"), &bytes[..bytes.len() / 2]).unwrap();
    let (code, _, err) = run_in(&dir, &["check", "cut.rrd"]);
    assert_eq!(code, Some(1), "{err}");
    let of = format!(
        "of the mission's {} s without its end mark",
        pvtol_station::text::number(common::mission("hover.toml").duration_s())
    );
    assert!(
        err.contains("cut.rrd: incomplete: the recording ends at") && err.contains(&of),
        "{err}"
    );
    assert!(!err.contains("older"), "{err}");
    // A recording whose recording/info carries a NaN gain is not re-flown with it.
    let m = common::mission("hover.toml");
    let info = pvtol_station::telemetry::info::FlightInfo::new(
        &m,
        &pvtol_station::control::default_gains(),
        "a test",
        pvtol_station::telemetry::info::ModelInfo::Ideal,
    )
    .to_toml()
    .unwrap();
    // Crafted without a digest, as recordings made before digests were.
    let info = info.replace("digested = true\n", "");
    let k1 = info.find("k1 = ").unwrap();
    let mut nan_info = info.clone();
    nan_info.replace_range(k1..k1 + info[k1..].find('\n').unwrap(), "k1 = nan");
    crafted_recording(
        &dir.join("nan.rrd"),
        &[
            ("recording/info", nan_info),
            ("mission/text", m.source.clone()),
        ],
    );
    let (code, _, err) = run_in(&dir, &["check", "nan.rrd", "--refly"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("expected a finite gain > 0, got NaN"), "{err}");
    // A recording whose embedded mission would run for 30 million years is refused, never allocated for.
    crafted_recording(
        &dir.join("eon.rrd"),
        &[
            ("recording/info", info),
            (
                "mission/text",
                "[[segment]]\nkind = \"hover\"\nz = 1.0\nduration_s = 1e15\n".into(),
            ),
            ("recording/end", "complete".into()),
        ],
    );
    let (code, _, err) = run_in(&dir, &["check", "eon.rrd", "--refly"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("expected at most 3600 s"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ctrl_c_ends_a_simulated_flight_as_stopped_and_check_says_so() {
    let dir = scratch("promises-ctrl-c");
    // An hour on the emulated drone: long enough to be stopped.
    std::fs::write(
        dir.join("long.toml"),
        "name = \"long\"\n[[segment]]\nkind = \"hover\"\nz = 1.0\nduration_s = 3600.0\n",
    )
    .unwrap();
    let mut child = bin()
        .current_dir(&dir)
        .args([
            "fly",
            "long.toml",
            "--model",
            "ardrone",
            "--save",
            "long.rrd",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Until the recording has ticks of the mission on disk (1 MB: about 15 s of it, past the take-off).
    let started = std::time::Instant::now();
    while std::fs::metadata(dir.join("long.rrd")).map_or(0, |m| m.len()) < 1_000_000 {
        assert!(started.elapsed() < std::time::Duration::from_secs(60));
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(
        std::process::Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let status = child.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(1), "{err}");
    // Said before the flight: an hour is five batteries.
    assert!(
        err.contains(
            "warning: the mission lasts 3600 s; a full battery lasts about 727 s in hover"
        ),
        "{err}"
    );
    assert!(err.contains("stopped by the operator at"), "{err}");
    let (code, _, err) = run_in(&dir, &["check", "long.rrd"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("the flight did not run to its end: stopped by the operator at")
            && err.contains("of 3600 s"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_recording_is_bounded_by_what_it_unpacks_to_not_its_size_on_disk() {
    let dir = scratch("promises-unpacked");
    let path = dir.join("bomb.rrd");
    // 16 MB of one letter: a few tens of kB on disk once compressed.
    crafted_recording(&path, &[("notes/filler", "a".repeat(16 << 20))]);
    let l = pvtol_station::readback::layout(&path).unwrap();
    assert!(l.bytes < 1 << 20, "{l:?}");
    assert!(l.unpacked_bytes >= 16 << 20, "{l:?}");
    let e = pvtol_station::readback::read_within(&path, 8 << 20).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("bomb.rrd")
            && msg.contains("the recording unpacks to")
            && msg.contains("more than the 8.389 MB"),
        "{msg}"
    );
    // Under a bound it fits, the same file reads, the text whole.
    let rec = pvtol_station::readback::read_within(&path, 64 << 20).unwrap();
    assert_eq!(rec.static_texts["notes/filler"].len(), 16 << 20);
}

#[test]
fn the_editor_writes_a_name_with_control_characters_as_toml_reads_it_back() {
    use pvtol_station::app::mission_editor::MissionDraft;
    let mut draft = MissionDraft::load(Path::new("positioning")).unwrap();
    draft.name = "a\nb \u{1b}[31mred \"quoted\"".into();
    let text = draft.to_toml();
    let dir = scratch("promises-editor-name");
    let path = dir.join("named.toml");
    std::fs::write(&path, &text).unwrap();
    let back = MissionDraft::load(&path).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(back.name, draft.name);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_changed_recording_is_refused_by_every_reader_or_its_figures_are_unchanged() {
    // Eight bytes inverted at 48 places in turn: each copy is refused with the file named (damaged frames,
    // a chunk that does not decode, values that do not match the digest written at the end), or reads back
    // with exactly the figures of the original (the bytes were in the drawing: trail, transforms, layout).
    let dir = scratch("promises-digest");
    bin()
        .current_dir(&dir)
        .args(["fly", "hover", "--save", "whole.rrd"])
        .run_ok();
    let (code, original, err) = run_in(&dir, &["check", "whole.rrd", "--json"]);
    assert_eq!(code, Some(0), "{err}");
    let bytes = std::fs::read(dir.join("whole.rrd")).unwrap();
    let mut by_digest = None;
    let (mut refusals, mut unchanged) = (0, 0);
    for k in 0..48 {
        let mut copy = bytes.clone();
        let at = bytes.len() * (2 * k + 1) / 96;
        copy[at..at + 8].iter_mut().for_each(|b| *b = !*b);
        let name = format!("changed-{k}.rrd");
        std::fs::write(dir.join(&name), &copy).unwrap();
        let (code, out, err) = run_in(&dir, &["check", &name, "--json"]);
        assert!(!err.contains("panicked"), "byte {at}: {err}");
        if code == Some(0) {
            assert_eq!(out, original, "byte {at}: read back with other figures");
            unchanged += 1;
            continue;
        }
        assert_eq!(code, Some(2), "byte {at}: {err}");
        assert!(
            err.contains(&format!("error: {name}: ")),
            "byte {at}: {err}"
        );
        refusals += 1;
        if err.contains("changed after it was written") {
            by_digest.get_or_insert(name);
        }
    }
    assert!(
        refusals > 0 && unchanged > 0,
        "{refusals} refused, {unchanged} unchanged"
    );
    // One whose chunks decode but whose values differ from what was written: every reader refuses it,
    // naming a signal, and nothing is exported.
    let name = by_digest.expect("no change in 48 found by the digest");
    for args in [
        vec!["check", &name],
        vec!["check", &name, "--refly"],
        vec!["export", &name, "--csv", "out-csv"],
        vec!["export", &name, "--parquet", "out-pq"],
    ] {
        refused(
            &dir,
            &args,
            &[
                &format!("{name}: changed after it was written"),
                ": values or times changed",
            ],
        );
    }
    assert!(!dir.join("out-csv").exists() && !dir.join("out-pq").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_broken_input_is_never_reported_as_a_success() {
    let dir = scratch("promises-no-false-success");
    let hover = format!("{}/missions/hover.toml", env!("CARGO_MANIFEST_DIR"));
    bin()
        .current_dir(&dir)
        .args(["fly", &hover, "--save", "whole.rrd"])
        .run_ok();
    // A recording cut at half (check calls it incomplete) is not exported as if it were the flight.
    let bytes = std::fs::read(dir.join("whole.rrd")).unwrap();
    std::fs::write(dir.join("cut.rrd"), &bytes[..bytes.len() / 2]).unwrap();
    let (code, out, err) = run_in(&dir, &["export", "cut.rrd", "--csv", "cut-csv"]);
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(
        err.contains("cut.rrd: incomplete") && err.contains("nothing exported"),
        "{err}"
    );
    assert!(
        !out.contains("exported") && !dir.join("cut-csv").exists(),
        "{out}"
    );
    let (code, _, err) = run_in(&dir, &["export", "cut.rrd", "--parquet", "cut-pq"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(!dir.join("cut-pq").exists());
    // Asked for as it is, it is exported with what it holds, and says so.
    let (code, out, err) = run_in(
        &dir,
        &["export", "cut.rrd", "--csv", "cut-csv", "--partial"],
    );
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(err.contains("note: cut.rrd: incomplete"), "{err}");
    assert!(dir.join("cut-csv/time.csv").is_file());
    let (code, out, err) = run_in(&dir, &["export", "whole.rrd", "--csv", "whole-csv"]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(!err.contains("note:"), "{err}");
    // A crosswind that blows a planar hover off its plane is in its error: y counts on every mission.
    let (code, out, err) = run_in(
        &dir,
        &[
            "fly",
            "hover",
            "--model",
            "ardrone",
            "--crosswind",
            "10",
            "--json",
        ],
    );
    assert!(code.is_some(), "{err}");
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rms = r["rms_position_error_m"].as_f64().unwrap();
    let truth = r["truth"]["rms_position_error_m"].as_f64().unwrap();
    assert!(
        rms > 10.0 && truth > 10.0,
        "blown 100 m sideways, scored {rms} (true {truth}) m"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
