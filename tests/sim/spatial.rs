//! 3-D flight: the yaw law on the emulator, the 3-D square on the ideal model and on the emulator
//! in a crosswind with yaw drift (the cross-track loop and the paper's pure switch), the ellipse in a plane
//! at 45 degrees, a planar mission under yaw drift, and the switching certificate that `fly --json` reports.

use crate::common;
use common::RunExt;

use pvtol_station::control::default_gains;
use pvtol_station::files::Source;
use pvtol_station::guidance::Mode;
use pvtol_station::link::flight::DroneTick;
use pvtol_station::mission::Mission;
use pvtol_station::model::{PSI, Y, wrap_pi};
use pvtol_station::record::TickRecord;
use pvtol_station::runner::{self, FlyReport, LinkOptions};
use pvtol_station::sim::ardrone::EmulatorConfig;
use pvtol_station::sim::ideal::IdealFlight;

fn emulated(m: &Mission, emulator: EmulatorConfig) -> FlyReport {
    let opts = LinkOptions {
        keep_ticks: true,
        emulator,
        ..LinkOptions::default()
    };
    runner::fly_link(m, default_gains(), &opts, None)
        .map_err(|e| e.error.to_string())
        .unwrap()
}

fn ideal(m: &Mission) -> Vec<TickRecord> {
    let mut f = IdealFlight::new(m, default_gains());
    std::iter::from_fn(|| f.step()).collect()
}

/// The corners of the 3-D square: (x, y, z).
const CORNERS: [(f64, f64, f64); 5] = [
    (0.0, 0.0, 1.0),
    (3.0, 0.0, 1.5),
    (3.0, 3.0, 2.0),
    (0.0, 3.0, 1.5),
    (0.0, 0.0, 1.0),
];

/// Per corner, the closest the drone came while the reference held it: (distance m, heading error deg).
fn closest_at_corners<'a>(
    ticks: impl Iterator<Item = (&'a TickRecord, (f64, f64))>,
) -> Vec<(f64, f64)> {
    let mut best = vec![(f64::INFINITY, f64::INFINITY); CORNERS.len()];
    for (r, (y, psi)) in ticks {
        let rf = &r.reference;
        for (k, c) in CORNERS.iter().enumerate() {
            let held =
                (rf.x - c.0).abs() < 1e-9 && (rf.y - c.1).abs() < 1e-9 && (rf.z - c.2).abs() < 1e-9;
            if !held || r.mode != Mode::Translate {
                continue;
            }
            let d = (r.state[0] - c.0).hypot(y - c.1).hypot(r.state[1] - c.2);
            if d < best[k].0 {
                best[k] = (d, wrap_pi(rf.psi - psi).abs().to_degrees());
            }
        }
    }
    best
}

#[test]
fn square3d_on_the_ideal_model_reaches_every_corner_with_one_alignment_per_leg() {
    let m = common::mission("square3d.toml");
    let ticks = ideal(&m);
    let corners = closest_at_corners(ticks.iter().map(|r| (r, (r.lateral[Y], r.lateral[PSI]))));
    for (k, (d, e)) in corners.iter().enumerate() {
        assert!(*d < 0.05 && *e < 2.0, "corner {k}: {d} m, {e} deg");
    }
    // Mode changes: four legs with a turn, each ALIGN then TRANSLATE once; no re-alignment.
    let changes: Vec<(f64, Mode, u32, f64)> = ticks
        .windows(2)
        .filter(|w| w[0].mode != w[1].mode)
        .map(|w| (w[1].t_s(), w[1].mode, w[1].leg, w[1].lyapunov.w()))
        .collect();
    let to_translate = changes.iter().filter(|c| c.1 == Mode::Translate).count();
    assert_eq!(to_translate, 4, "{changes:?}");
    let legs: std::collections::BTreeSet<u32> = changes
        .iter()
        .filter(|c| c.1 == Mode::Align)
        .map(|c| c.2)
        .collect();
    assert_eq!(legs.len(), 4, "one ALIGN per leg: {changes:?}");
    // No two switches closer than dwell_s (1 s).
    for w in changes.windows(2) {
        assert!(w[1].0 - w[0].0 >= 1.0, "{w:?}");
    }
    // Each turn dissipates: W on the last tick of ALIGN is below W when ALIGN began (the first leg needs
    // no turn: its W stays at the rounding floor).
    let w_at = |t_s: f64| ticks.iter().find(|r| r.t_s() >= t_s).unwrap().lyapunov.w();
    for w in changes
        .windows(2)
        .filter(|w| w[0].1 == Mode::Align && w[0].3 > 1e-6)
    {
        let last = w_at(w[1].0 - 0.006);
        assert!(
            last < w[0].3,
            "W rose across an alignment: {w:?}, last {last}"
        );
    }
    // The cross-track loop keeps the drone on its legs.
    let worst = ticks
        .iter()
        .filter(|r| r.mode == Mode::Translate)
        .map(|r| r.lateral_control.e_lat.abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.10, "{worst} m");
}

fn square(lateral: &str) -> Mission {
    let m = common::mission("square3d.toml");
    let text = m
        .source
        .replace("lateral = \"yz\"", &format!("lateral = \"{lateral}\""));
    Mission::from_source(&Source::from_text("square3d.toml", text)).unwrap()
}

fn windy() -> EmulatorConfig {
    EmulatorConfig {
        crosswind_mps: 0.1,
        yaw_drift_deg_s: 1.0,
        ..EmulatorConfig::default()
    }
}

fn truth_at_corners(r: &FlyReport) -> Vec<(f64, f64)> {
    // The true pose where the emulator ran in this process; the link's x, y are its dead reckoning.
    let true_ticks: Vec<(TickRecord, (f64, f64))> = r
        .drone_ticks
        .iter()
        .map(|t: &DroneTick| {
            let mut rec = t.record;
            let (x, z, th) = t.truth.unwrap();
            (rec.state[0], rec.state[1], rec.state[2]) = (x, z, th);
            (rec, t.truth_lateral.unwrap())
        })
        .collect();
    closest_at_corners(true_ticks.iter().map(|(r, l)| (r, *l)))
}

#[test]
fn square3d_in_a_crosswind_with_yaw_drift_flies_with_and_without_the_cross_track_loop() {
    // The paper's pure switch: only re-aligning removes the lateral error the wind makes.
    let none = emulated(&square("none"), windy());
    assert!(none.error.is_none(), "{:?}", none.error);
    for (k, (d, _)) in truth_at_corners(&none).iter().enumerate() {
        assert!(*d < 0.2, "lateral = none, corner {k}: {d} m");
    }
    let mut per_leg = std::collections::BTreeMap::<u32, u32>::new();
    for w in none.drone_ticks.windows(2) {
        let (a, b) = (&w[0].record, &w[1].record);
        if a.mode == Mode::Translate && b.mode == Mode::Align && a.leg == b.leg {
            *per_leg.entry(b.leg).or_default() += 1;
        }
    }
    assert!(
        per_leg.values().all(|n| *n <= 3),
        "re-alignments per leg: {per_leg:?}"
    );
    let corners = |r: &_| {
        truth_at_corners(r)
            .iter()
            .map(|(d, _)| format!("{d:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    eprintln!(
        "square3d in wind, lateral none: corners {} m, re-alignments {per_leg:?}, mu {:.3}, bound {:?} s",
        corners(&none),
        none.summary.switching.switch_ratio_max,
        none.summary.switching.dwell_time_bound_s
    );
    assert_eq!(
        none.summary.switching.realignments,
        per_leg.values().sum::<u32>() as u64
    );
    // With the cross-track loop.
    let yz = emulated(&square("yz"), windy());
    assert!(yz.error.is_none(), "{:?}", yz.error);
    let rms = yz.summary.switching.cross_track_rms_m;
    assert!(rms < 0.10, "cross-track RMS {rms} m");
    assert!(yz.summary.switching.dwell_time_ok);
    let reached = yz
        .events
        .iter()
        .filter(|e| e.event == "waypoint_reached")
        .count();
    assert_eq!(reached, 5, "{:?}", yz.events);
    eprintln!(
        "square3d in wind, lateral yz: corners {} m, cross-track RMS {rms:.4} m, mu {:.3}, bound {:?} s",
        corners(&yz),
        yz.summary.switching.switch_ratio_max,
        yz.summary.switching.dwell_time_bound_s
    );
    // The emulator's truth is scored in 3-D too: its RMS error after the settle time is that of the true x,
    // y and z against the reference, as computed here from the ticks.
    let settle_s = square("yz").settle_time_s;
    let (mut sum, mut n) = (0.0, 0usize);
    for t in yz.drone_ticks.iter().filter(|t| t.record.t_s() >= settle_s) {
        let ((x, z, _), (y, _)) = (t.truth.unwrap(), t.truth_lateral.unwrap());
        let r = &t.record.reference;
        sum += (r.x - x).powi(2) + (r.z - z).powi(2) + (r.y - y).powi(2);
        n += 1;
    }
    let truth_rms = yz.truth.as_ref().unwrap().rms_position_error_m;
    assert!(
        ((sum / n as f64).sqrt() - truth_rms).abs() < 1e-3,
        "{} against {truth_rms}",
        (sum / n as f64).sqrt()
    );
}

#[test]
fn a_90_degree_yaw_step_on_the_emulator_settles_within_4_s_without_drifting() {
    let m = Mission::from_source(&Source::from_text(
        "yaw-step.toml",
        "[[segment]]\nkind = \"waypoints\"\npoints = [{ x = 0.0, z = 1.0, hold_s = 3.0 }, \
         { x = 0.0, z = 1.0, hold_s = 8.0, heading = 90.0 }]\n",
    ))
    .unwrap();
    let r = emulated(&m, EmulatorConfig::default());
    let step_at = r
        .drone_ticks
        .iter()
        .find(|t| t.record.reference.psi > 1.0)
        .expect("the step")
        .record
        .t_s();
    let target = std::f64::consts::FRAC_PI_2;
    let mut settled_at = None;
    let (mut overshoot, mut drift) = (0f64, 0f64);
    for t in r.drone_ticks.iter().filter(|t| t.record.t_s() >= step_at) {
        let (x, _, _) = t.truth.unwrap();
        let (y, psi) = t.truth_lateral.unwrap();
        let e = wrap_pi(target - psi).to_degrees();
        if e.abs() >= 2.0 {
            settled_at = None;
        } else if settled_at.is_none() {
            settled_at = Some(t.record.t_s());
        }
        overshoot = overshoot.max(-e);
        drift = drift.max(x.hypot(y));
        let i = t.inputs;
        for v in [i.roll, i.pitch, i.yaw_rate, i.vz] {
            assert!((-1.0..=1.0).contains(&v), "{i:?}");
        }
    }
    let settle = settled_at.expect("never within 2 deg") - step_at;
    eprintln!(
        "yaw step: within 2 deg after {settle:.2} s, overshoot {overshoot:.2} deg, drift {drift:.4} m"
    );
    assert!(settle < 4.0, "within 2 deg after {settle} s");
    assert!(overshoot < 3.0, "overshoot {overshoot} deg");
    assert!(drift < 0.05, "drift {drift} m");
}

#[test]
fn a_planar_mission_under_yaw_drift_holds_its_heading_and_its_plane() {
    let m = common::mission("positioning-arrival.toml");
    let r = emulated(
        &m,
        EmulatorConfig {
            yaw_drift_deg_s: 2.0,
            ..EmulatorConfig::default()
        },
    );
    assert!(r.error.is_none(), "{:?}", r.error);
    let (mut psi, mut y) = (0f64, 0f64);
    // The heading drifts during the take-off, before the station flies it (2.7 deg); once the yaw loop's
    // bias observer has converged (the settle time), it holds.
    for t in &r.drone_ticks {
        let (ty, tpsi) = t.truth_lateral.unwrap();
        if t.record.t_s() >= m.settle_time_s {
            psi = psi.max(wrap_pi(tpsi).abs().to_degrees());
        }
        y = y.max(ty.abs());
    }
    eprintln!(
        "yaw drift 2 deg/s: psi within {psi:.2} deg after the settle time, y within {y:.4} m"
    );
    assert!(psi < 1.0, "heading held within {psi} deg");
    assert!(y < 0.05, "y held within {y} m");
    let reached = r
        .events
        .iter()
        .filter(|e| e.event == "waypoint_reached")
        .count();
    assert_eq!(reached, 6, "{:?}", r.events);
}

#[test]
fn ellipse45_flies_the_papers_lap_in_its_plane() {
    let m = common::mission("ellipse45.toml");
    let r = emulated(&m, EmulatorConfig::default());
    assert!(r.error.is_none(), "{:?}", r.error);
    let h = 45f64.to_radians();
    let (mut in_plane, mut out_plane, mut n) = (0.0, 0.0, 0);
    for t in r
        .drone_ticks
        .iter()
        .filter(|t| t.record.t_s() >= m.settle_time_s)
    {
        let (x, z, _) = t.truth.unwrap();
        let (y, _) = t.truth_lateral.unwrap();
        let rf = &t.record.reference;
        let (dx, dy, dz) = (rf.x - x, rf.y - y, rf.z - z);
        let along = dx * h.cos() + dy * h.sin();
        let across = -dx * h.sin() + dy * h.cos();
        in_plane += along * along + dz * dz;
        out_plane += across * across;
        n += 1;
    }
    let (in_plane, out_plane) = ((in_plane / n as f64).sqrt(), (out_plane / n as f64).sqrt());
    eprintln!("ellipse45: {in_plane:.4} m RMS in the plane, {out_plane:.4} m out of it");
    assert!(in_plane < 0.10, "in the plane: {in_plane} m RMS");
    assert!(out_plane < 0.05, "out of the plane: {out_plane} m RMS");
}

#[test]
fn fly_json_reports_the_switching_certificate() {
    let out = common::bin().args(["fly", "square3d", "--json"]).run_ok();
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["switches"].as_u64(), Some(8), "{r}");
    assert_eq!(r["realignments"].as_u64(), Some(0));
    assert!(r["cross_track_rms_m"].as_f64().unwrap() < 0.01);
    assert!(r["max_heading_error_deg"].as_f64().unwrap() < 2.0);
    let bound = r["dwell_time_bound_s"].as_f64().unwrap();
    assert!((0.0..1.0).contains(&bound), "{bound}");
    assert_eq!(r["dwell_time_ok"].as_bool(), Some(true));
    // A bad [switching] value names its key and line.
    let m = common::mission("square3d.toml");
    let bad = m.source.replace("yaw_out_deg = 20.0", "yaw_out_deg = 3.0");
    let e = Mission::from_source(&Source::from_text("bad.toml", bad))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("[switching] yaw_out_deg: expected more than yaw_in_deg = 5"),
        "{e}"
    );
    assert!(e.contains("bad.toml:"), "{e}");
}

#[test]
fn check_recomputes_a_3d_recordings_certificate_and_refly_matches_it_at_zero_tolerance() {
    let dir = common::scratch("spatial-check");
    let rrd = dir.join("square3d.rrd");
    let fly = common::bin()
        .args(["fly", "square3d", "--json", "--save"])
        .arg(&rrd)
        .run_ok();
    let fly: serde_json::Value = serde_json::from_slice(&fly.stdout).unwrap();
    let check = common::bin().arg("check").arg(&rrd).arg("--json").run_ok();
    let check: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
    for k in [
        "switches",
        "realignments",
        "cross_track_rms_m",
        "max_heading_error_deg",
        "switch_ratio_max",
        "dwell_time_bound_s",
        "dwell_time_ok",
    ] {
        assert_eq!(fly[k], check[k], "{k}");
    }
    let refly = common::bin().arg("check").arg(&rrd).arg("--refly").run_ok();
    let text = String::from_utf8_lossy(&refly.stdout);
    // y, psi and their references are compared too.
    assert!(text.contains("all 20 signals within"), "{text}");
    assert!(text.contains("pose/psi"), "{text}");
    // A flight with the 3-D loops from a file (Kp2 = 6): re-flown from its recording at zero deviation, and
    // compared with the designed ones, the yaw gains that differ are named.
    common::bin()
        .current_dir(&dir)
        .args([
            "gains",
            "design",
            "--with-3d",
            "--kp2",
            "6",
            "--out",
            "g6.toml",
        ])
        .run_ok();
    let g6 = dir.join("g6.rrd");
    common::bin()
        .current_dir(&dir)
        .args(["fly", "square3d", "--gains", "g6.toml", "--save"])
        .arg(&g6)
        .run_ok();
    let refly = common::bin().arg("check").arg(&g6).arg("--refly").run_ok();
    let text = String::from_utf8_lossy(&refly.stdout);
    assert!(
        text.contains("all 20 signals within 0.000000001 of"),
        "{text}"
    );
    let o = common::bin()
        .arg("check")
        .arg(&g6)
        .arg("--against")
        .arg(&rrd)
        .run_ok();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("Kpsi2 6 -> 4") && text.contains("Kpsi4 9 -> 4"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A quarter turn towards +y (ALIGN), a 1 m leg along it (TRANSLATE), a hold.
const TURN_AND_LEG: &str = "name = \"turn and leg\"\n[switching]\n[[segment]]\nkind = \"waypoints\"\n\
    transition_s = 4.0\npoints = [{ x = 0.0, y = 0.0, z = 1.0, hold_s = 3.0 }, \
    { x = 0.0, y = 1.0, z = 1.0, hold_s = 3.0 }]\n";

/// [`TURN_AND_LEG`] through the link to the in-process emulated drone (seed 7), recorded tick by tick.
fn turn_and_leg_on_the_emulator() -> (
    pvtol_station::sim::inproc::InProcess,
    pvtol_station::telemetry::DroneRecorder,
) {
    use pvtol_station::link::flight::{DroneFlight, FlightConfig};
    use pvtol_station::sim::inproc::InProcess;
    let m = Mission::from_source(&Source::from_text("turn.toml", TURN_AND_LEG)).unwrap();
    let flight = DroneFlight::new(
        &m,
        default_gains(),
        FlightConfig::default(),
        InProcess::drone_navdata_addr(),
    );
    let r = InProcess::new(
        flight,
        EmulatorConfig::default(),
        pvtol_station::sim::network::Faults::default(),
        7,
    );
    let mut rec = pvtol_station::telemetry::DroneRecorder::new(m.settle_time_s, None);
    rec.ticks = Some(Vec::new());
    (r, rec)
}

/// The mission time of the first event of `kind`.
fn first_event_s(rec: &pvtol_station::telemetry::DroneRecorder, kind: &str) -> f64 {
    rec.events
        .iter()
        .find(|(_, e)| e.kind() == kind)
        .map(|(t, _)| *t)
        .unwrap_or_else(|| panic!("no {kind}"))
}

#[test]
fn the_smooth_moves_out_of_and_back_into_a_3d_mission_keep_the_heading_the_supervisor_chose() {
    use pvtol_station::link::flight::{Action, Phase};
    use std::time::Duration;
    let (mut r, mut rec) = turn_and_leg_on_the_emulator();
    // Paused 1 s into the last point's hold (a piece whose own heading is the line of sight, which a hold
    // does not have), resumed 3 s later: both smooth moves from and back to it.
    let (mut paused, mut resumed) = (false, false);
    r.run_with(&mut rec, Duration::from_secs(120), |f, now, _| {
        let holding_for_s = f
            .progress(now)
            .filter(|p| p.what == "set-point" && p.of_kind.0 == p.of_kind.1 && p.bridge.is_none())
            .map_or(0.0, |p| p.in_piece_s.0);
        match f.phase() {
            Phase::Mission(_) if !paused && holding_for_s > 1.0 => {
                paused = f.act(now, Action::Pause).is_ok();
            }
            Phase::Paused(_, since)
                if !resumed && now.saturating_sub(since).as_secs_f64() > 3.0 =>
            {
                resumed = f.act(now, Action::Resume).is_ok();
            }
            _ => {}
        }
    })
    .unwrap();
    assert!(paused && resumed);
    let kinds: Vec<&str> = rec.events.iter().map(|(_, e)| e.kind()).collect();
    assert!(kinds.contains(&"mission_resumed"), "{kinds:?}");
    // The mission ends at rest on its point, heading and all: no smooth move to a stop at the end.
    let texts: Vec<String> = rec.events.iter().map(|(_, e)| e.to_string()).collect();
    assert!(
        !texts.iter().any(|t| t.contains("to a stop at the end")),
        "{texts:#?}"
    );
    // One alignment: none after the pause or the resume.
    assert_eq!(
        texts.iter().filter(|t| t.contains("-> ALIGN")).count(),
        1,
        "{texts:#?}"
    );
    // From the end of the turn to the landing, the heading flown stays on the leg's (+y: 90 deg), through the
    // pause's stop, the hover, the way back and the end.
    let ticks = rec.ticks.as_ref().unwrap();
    let aligned = ticks
        .iter()
        .position(|t| t.record.mode == Mode::Align)
        .expect("the turn was flown");
    let turned = aligned
        + ticks[aligned..]
            .iter()
            .position(|t| t.record.mode == Mode::Translate)
            .expect("the leg was flown");
    let worst = ticks[turned..]
        .iter()
        .map(|t| wrap_pi(t.record.reference.psi - std::f64::consts::FRAC_PI_2).abs())
        .fold(0.0, f64::max);
    assert!(
        worst.to_degrees() < 3.0,
        "the reference turned {:.1} deg away",
        worst.to_degrees()
    );
    // The mission goes on where it paused: the point's hold, not a part of the leg again (the turn's wait
    // on the timeline counted once), and it ends 2 s of hold and the 2 s move back after the resume.
    let at = |kind: &str| first_event_s(&rec, kind);
    let (paused_s, resumed_s) = (at("mission_paused"), at("mission_resumed"));
    let after: Vec<_> = ticks.iter().filter(|t| t.record.t_s() > paused_s).collect();
    // (From where the drone hovered, a few centimetres off, back to the point.)
    assert!(
        after
            .iter()
            .all(|t| (t.record.reference.y - 1.0).abs() < 0.05),
        "the reference left the point after the pause"
    );
    let left_s = at("mission_complete") - resumed_s;
    assert!((3.9..4.2).contains(&left_s), "{left_s} s after the resume");
    let last = ticks.last().unwrap();
    assert!(
        wrap_pi(last.record.lateral[PSI] - std::f64::consts::FRAC_PI_2)
            .abs()
            .to_degrees()
            < 3.0,
        "ended at {:.1} deg",
        last.record.lateral[PSI].to_degrees()
    );
}

#[test]
fn the_3d_loops_of_a_gains_file_that_break_the_drones_control_yaw_refuse_the_take_off() {
    let dir = common::scratch("yaw-preflight");
    let run = |args: &[&str]| common::bin().current_dir(&dir).args(args).output().unwrap();
    // The 3-D loops designed for the AR.Drone's default control_yaw (1.745 rad/s), written out.
    common::bin()
        .current_dir(&dir)
        .args(["gains", "design", "--with-3d", "--out", "g3.toml"])
        .run_ok();
    // A 3-D mission for a drone set to turn at 0.9 rad/s: B_psi = 10 (0.9 - 0.45) = 4.5 < Kp1 + Kp3.
    let mission = format!("{TURN_AND_LEG}[drone]\ncontrol_yaw = 0.9\n");
    std::fs::write(dir.join("slow.toml"), mission).unwrap();
    let o = run(&[
        "fly",
        "slow.toml",
        "--gains",
        "g3.toml",
        "--model",
        "ardrone",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("take-off refused: configuration:")
            && err.contains("Kp1 + Kp3 <= B_psi (8.7250 against 4.5000)")
            && err.contains("control_yaw of 0.9 rad/s"),
        "{err}"
    );
    // `gains check` says the same before any flight.
    let o = run(&["gains", "check", "g3.toml", "--mission", "slow.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("Kp1 + Kp3 <= B_psi"));
    // Designed for that drone, they fly it.
    common::bin()
        .current_dir(&dir)
        .args(["gains", "design", "--with-3d", "--mission", "slow.toml"])
        .args(["--out", "slow-gains.toml"])
        .run_ok();
    common::bin()
        .current_dir(&dir)
        .args([
            "fly",
            "slow.toml",
            "--gains",
            "slow-gains.toml",
            "--model",
            "ardrone",
        ])
        .run_ok();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_pause_in_the_middle_of_a_turn_stops_it_where_it_is_and_the_resume_finishes_it_before_the_leg()
{
    use pvtol_station::link::flight::{Action, Phase};
    use std::f64::consts::FRAC_PI_2;
    use std::time::Duration;
    let (mut r, mut rec) = turn_and_leg_on_the_emulator();
    // Paused halfway through the 90 deg turn toward the leg (+y), resumed 3 s after the stop; what the drone
    // reports while it hovers, paused, kept as (psi, y).
    let (mut paused_at_deg, mut resumed, mut hovering) = (None, false, Vec::new());
    r.run_with(&mut rec, Duration::from_secs(120), |f, now, _| {
        let psi = f.lateral_estimate(now)[PSI];
        if matches!(f.phase(), Phase::Paused(..)) {
            hovering.push((psi, f.lateral_estimate(now)[pvtol_station::model::Y]));
        }
        match f.phase() {
            Phase::Mission(_)
                if paused_at_deg.is_none()
                    && psi.to_degrees() > 45.0
                    && f.act(now, Action::Pause).is_ok() =>
            {
                paused_at_deg = Some(psi.to_degrees());
            }
            Phase::Paused(_, since)
                if !resumed && now.saturating_sub(since).as_secs_f64() > 3.0 =>
            {
                resumed = f.act(now, Action::Resume).is_ok();
            }
            _ => {}
        }
    })
    .unwrap();
    let paused_at_deg = paused_at_deg.expect("paused in the turn");
    assert!(resumed);
    let at = |kind: &str| first_event_s(&rec, kind);
    let (paused_s, resumed_s) = (at("mission_paused"), at("mission_resumed"));
    let ticks = rec.ticks.as_ref().unwrap();
    let between = |a: f64, b: f64| {
        ticks
            .iter()
            .filter(move |t| t.record.t_s() > a && t.record.t_s() < b)
    };
    // The stop holds the heading the drone had when paused (the yaw law brakes the turn), not the turn's
    // target: the reference stays there and the drone is back on it when the stop ends.
    let stop: Vec<_> = between(paused_s - 2.0, paused_s).collect();
    assert!(stop.len() > 300, "{} ticks in the stop", stop.len());
    for t in &stop {
        let r = t.record.reference.psi.to_degrees();
        assert!(
            (r - paused_at_deg).abs() < 1.0,
            "reference {r:.1} deg in the stop"
        );
    }
    let overshoot = stop
        .iter()
        .map(|t| t.record.lateral[PSI].to_degrees() - paused_at_deg)
        .fold(0.0, f64::max);
    let end = stop.last().unwrap().record.lateral[PSI].to_degrees();
    assert!(
        (end - paused_at_deg).abs() < 3.0,
        "{end:.1} deg at the end of the stop, paused at {paused_at_deg:.1}"
    );
    eprintln!(
        "paused at {paused_at_deg:.1} deg: overshoot {overshoot:.1} deg, {end:.1} deg at the end of the stop"
    );
    // While it hovers, paused, the drone keeps that heading and its place at the corner: the leg is not
    // started.
    assert!(
        hovering.len() > 100,
        "{} packets while paused",
        hovering.len()
    );
    for &(psi, y) in &hovering {
        assert!(
            (psi.to_degrees() - paused_at_deg).abs() < 3.0 && y.abs() < 0.05,
            "{:.1} deg, y {y:.3} m while paused at {paused_at_deg:.1} deg",
            psi.to_degrees()
        );
    }
    // After the resume the turn is finished before the leg: the reference stays at the corner (y = 0) until
    // TRANSLATE, which comes within 5 deg of the leg's heading; then the leg once, to y = 1.
    let texts: Vec<String> = rec.events.iter().map(|(_, e)| e.to_string()).collect();
    let after: Vec<_> = between(resumed_s, f64::INFINITY).collect();
    let translate = after
        .iter()
        .position(|t| t.record.mode == Mode::Translate)
        .unwrap_or_else(|| panic!("never translated after the resume: {texts:#?}"));
    assert!(
        after[..translate]
            .iter()
            .all(|t| t.record.reference.y.abs() < 0.01),
        "the leg started before the turn was done"
    );
    let psi_at_translate = after[translate].record.lateral[PSI];
    assert!(
        wrap_pi(psi_at_translate - FRAC_PI_2).abs().to_degrees() < 5.0,
        "TRANSLATE at {:.1} deg",
        psi_at_translate.to_degrees()
    );
    assert!(
        after[translate..]
            .iter()
            .all(|t| t.record.mode == Mode::Translate),
        "no re-alignment after the turn: {texts:#?}"
    );
    // The reference moves along the leg once, never back.
    let ys: Vec<f64> = after[translate..]
        .iter()
        .map(|t| t.record.reference.y)
        .collect();
    assert!(
        ys.windows(2).all(|w| w[1] >= w[0] - 1e-9),
        "the reference went back along the leg"
    );
    let last = ticks.last().unwrap();
    assert!(
        (last.record.lateral[pvtol_station::model::Y] - 1.0).abs() < 0.05
            && wrap_pi(last.record.lateral[PSI] - FRAC_PI_2)
                .abs()
                .to_degrees()
                < 3.0,
        "ended at y {:.3} m, {:.1} deg",
        last.record.lateral[pvtol_station::model::Y],
        last.record.lateral[PSI].to_degrees()
    );
    let _ = at("mission_complete");
}
