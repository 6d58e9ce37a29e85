//! The operator's window, driven through its accessibility labels with egui_kittest (no display needed).
//! The flight loop behind it flies the emulated AR.Drone in real time.

use crate::common;
use crate::sim_drone::SimDrone;
use crate::ui::{
    app_with, harness, harness_sized, phase, take_off, take_off_and_start, type_into, wait_for,
};

use std::path::Path;
use std::time::{Duration, Instant};

use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use pvtol_station::app::App;
use pvtol_station::app::flight_loop::Connection;
use pvtol_station::link::flight::Phase;
use pvtol_station::link::navdata::ControlState;

fn app() -> App {
    app_with("ellipse.toml", 1.0)
}

#[test]
fn take_off_from_the_window_and_the_emulator_reports_flying() {
    let mut h = harness(app());
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Idle)
    });
    h.get_by_label("Take off").click();
    h.step();
    wait_for(&mut h, "flight", Duration::from_secs(10), |a| {
        a.snapshot.as_ref().is_some_and(|s| {
            matches!(
                s.control_state,
                Some(ControlState::Hovering | ControlState::Flying)
            )
        })
    });
    assert_eq!(phase(h.state()), Some(Phase::Holding));
    // A button that cannot act is disabled: take off again while airborne.
    assert!(h.get_by_label("Take off").accesskit_node().is_disabled());
}

#[test]
fn a_gain_changed_in_the_window_is_used_by_the_controller_at_the_next_tick() {
    let mut h = harness(app());
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Idle)
    });
    type_into(&mut h, "Kz1", "4.25");
    assert_eq!(h.state().gains.gains.z.k1, 4.25, "the field took the value");
    wait_for(
        &mut h,
        "the loop's controller",
        Duration::from_secs(5),
        |a| a.snapshot.as_ref().is_some_and(|s| s.gains.z.k1 == 4.25),
    );
    // The section-3.4 conditions beside the gains follow the edit: Kz3 = Kz1^2/4 no longer holds.
    assert!(
        h.query_by_label("Kz3 = Kz1^2 / 4: 8.3127 vs 4.5156")
            .is_some()
    );
}

#[test]
fn add_drag_and_delete_a_waypoint_then_undo() {
    let mut h = harness(app());
    h.step();
    h.step();
    let before = h.state().mission.editor.draft.waypoints.len();
    let rect = h.state().canvas.rect.expect("the canvas was drawn");
    let view = h.state().canvas.view;
    // Click an empty spot of the canvas: a waypoint at (1, 2).
    let p = view.to_screen(rect, 1.0, 2.0);
    h.hover_at(p);
    h.drag_at(p);
    h.step();
    h.drop_at(p);
    h.step();
    let wps = &h.state().mission.editor.draft.waypoints;
    assert_eq!(wps.len(), before + 1);
    let w = wps[before];
    assert!(
        (w.x - 1.0).abs() < 0.06 && (w.z - 2.0).abs() < 0.06,
        "{w:?}"
    );
    // Drag it to (-1.5, 1).
    let to = view.to_screen(rect, -1.5, 1.0);
    crate::ui::drag(&mut h, p, to);
    let w = h.state().mission.editor.draft.waypoints[before];
    assert!(
        (w.x + 1.5).abs() < 0.06 && (w.z - 1.0).abs() < 0.06,
        "dragged to {w:?}"
    );
    // Delete the selected waypoint, then undo the deletion.
    h.get_by_label("Delete selected waypoint").click();
    h.step();
    assert_eq!(h.state().mission.editor.draft.waypoints.len(), before);
    h.get_by_label("Undo").click();
    h.step();
    let w = h.state().mission.editor.draft.waypoints[before];
    assert!((w.x + 1.5).abs() < 0.06, "the deletion was undone: {w:?}");
    h.get_by_label("Undo").click();
    h.step();
    let w = h.state().mission.editor.draft.waypoints[before];
    assert!((w.x - 1.0).abs() < 0.06, "the drag was undone: {w:?}");
}

#[test]
fn loading_missions_shows_errors_next_to_the_file_and_never_crashes() {
    let dir = common::scratch("window-load");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[[segment]]\nkind = \"hover\"\nduration_s = -3\n").unwrap();
    let mut h = harness(app());
    h.step();
    h.state_mut().mission.path = bad.display().to_string();
    h.step();
    h.get_by_label("Load mission").click();
    h.step();
    h.step();
    let err = h.state().mission.error.clone().expect("an error is shown");
    assert!(
        err.contains("bad.toml:3:1") && err.contains("duration_s"),
        "{err}"
    );
    assert!(
        h.query_by_label_contains("expected a duration or size > 0")
            .is_some(),
        "the error is on screen"
    );
    // A good file loads: the paper's positioning set-points.
    h.state_mut().mission.path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("missions/positioning.toml")
        .display()
        .to_string();
    h.step();
    h.get_by_label("Load mission").click();
    h.step();
    assert_eq!(h.state().mission.editor.draft.waypoints.len(), 6);
    assert!(h.state().mission.error.is_none());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn emergency_from_the_keyboard_even_while_typing_in_a_field() {
    let mut h = harness(app());
    take_off(&mut h);
    // Focus a text field, then press the shortcut.
    h.get_by_label("Recording file").click();
    h.step();
    assert!(h.get_by_label("Recording file").is_focused());
    h.key_press_modifiers(egui::Modifiers::CTRL, egui::Key::E);
    h.step();
    wait_for(&mut h, "the emergency event", Duration::from_secs(5), |a| {
        a.log.contains("EMERGENCY commanded")
    });
    wait_for(&mut h, "motors off", Duration::from_secs(5), |a| {
        a.snapshot
            .as_ref()
            .is_some_and(|s| s.control_state == Some(ControlState::Landed))
    });
    // The text field kept its text: the shortcut did not type into it.
    assert_eq!(h.state().recording.path, "flight.rrd");
}

/// Fills the link panel with the loopback drone's address and ports.
fn point_at(h: &mut Harness<'_, App>, sim: &SimDrone) {
    let link = &mut h.state_mut().link;
    link.address = "127.0.0.1".into();
    link.at_port = sim.at_port;
    link.navdata_port = sim.navdata_port;
    link.config_port = sim.config_port;
    h.step();
}

fn connected(a: &App) -> Option<Connection> {
    a.snapshot.as_ref().and_then(|s| s.connection)
}

/// Leaves the emulator the window starts with and picks "AR.Drone over UDP".
fn disconnect_and_choose_udp(h: &mut Harness<'_, App>) {
    wait_for(h, "the emulator's link", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Idle)
    });
    assert!(
        h.get_by_label("Connect").accesskit_node().is_disabled(),
        "connected already: Connect is disabled"
    );
    h.get_by_label("Disconnect").click();
    h.step();
    wait_for(h, "the disconnection", Duration::from_secs(5), |a| {
        connected(a).is_none()
    });
    assert!(
        h.get_by_label("Take off").accesskit_node().is_disabled(),
        "nothing to take off while disconnected"
    );
    // Nothing is plotted while disconnected.
    let rows = h.state().history.rows.len();
    for _ in 0..20 {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(h.state().history.rows.len(), rows);
    h.get_by_label("AR.Drone over UDP").click();
    h.step();
}

#[test]
fn fly_a_drone_over_udp_from_the_window_connect_take_off_land_disconnect() {
    let sim = SimDrone::start();
    let mut h = harness(app());
    disconnect_and_choose_udp(&mut h);
    // A malformed address is refused with a message, and nothing is sent.
    h.get_by_label("Drone address").click();
    h.step();
    h.get_by_label("Drone address").type_text("x");
    h.step();
    h.get_by_label("Connect").click();
    h.step();
    assert!(
        h.query_by_label_contains("expected an IP address such as 192.168.1.1")
            .is_some(),
        "the address error is on screen"
    );
    assert!(connected(h.state()).is_none());
    // The drone on loopback.
    point_at(&mut h, &sim);
    h.get_by_label("Full navdata (200 Hz)").click();
    h.step();
    h.get_by_label("Connect").click();
    h.step();
    wait_for(&mut h, "the UDP link", Duration::from_secs(10), |a| {
        matches!(connected(a), Some(Connection::Drone(_))) && phase(a) == Some(Phase::Idle)
    });
    wait_for(
        &mut h,
        "the full navdata stream",
        Duration::from_secs(5),
        |a| {
            a.snapshot
                .as_ref()
                .is_some_and(|s| s.health.rate_hz > 150.0)
        },
    );
    assert!(h.state().link.address_error.is_none());
    assert!(
        h.query_by_label_contains("Connected: AR.Drone at 127.0.0.1")
            .is_some()
    );
    // The emulator's fault knobs do not apply to a drone over UDP: disabled, with the reason.
    let sliders: Vec<_> = h
        .get_all_by_label("loss")
        .filter(|n| n.accesskit_node().role() == egui::accesskit::Role::Slider)
        .collect();
    assert_eq!(sliders.len(), 1);
    assert!(sliders[0].accesskit_node().is_disabled());
    assert!(
        h.query_by_label_contains("for the emulated drone only")
            .is_some()
    );
    // The plots start afresh with the new connection's clock: no row goes back in time.
    let rows = &h.state().history.rows;
    assert!(!rows.is_empty());
    assert!(
        rows.iter()
            .zip(rows.iter().skip(1))
            .all(|(a, b)| b[0] >= a[0]),
        "history times: {:?}",
        rows.iter().map(|r| r[0]).collect::<Vec<_>>()
    );
    h.get_by_label("Take off").click();
    h.step();
    let start = Instant::now();
    while !matches!(
        sim.control_state(),
        ControlState::Flying | ControlState::Hovering
    ) {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "the drone over UDP did not take off: {:?}",
            sim.control_state()
        );
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    wait_for(&mut h, "hovering", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Holding)
    });
    // The link cannot be dropped with the drone in the air.
    assert!(h.get_by_label("Disconnect").accesskit_node().is_disabled());
    // The estimate follows the drone's climb (dead reckoning on its navdata).
    let z = h.state().snapshot.as_ref().unwrap().estimate[1];
    let truth_z = sim.drone.lock().unwrap().truth().pos[2];
    assert!(
        (z - truth_z).abs() < 0.15,
        "estimate z {z:.3} m vs the drone's {truth_z:.3} m"
    );
    h.get_by_label("Land").click();
    h.step();
    wait_for(&mut h, "landed", Duration::from_secs(15), |a| {
        phase(a) == Some(Phase::Idle)
    });
    assert_eq!(sim.control_state(), ControlState::Landed);
    h.get_by_label("Disconnect").click();
    h.step();
    wait_for(&mut h, "the disconnection", Duration::from_secs(5), |a| {
        connected(a).is_none()
    });
    assert!(
        h.state()
            .log
            .contains("disconnected from AR.Drone at 127.0.0.1"),
        "{:?}",
        h.state().log.lines
    );
}

#[test]
fn a_drone_that_does_not_answer_is_reported_and_the_link_can_be_dropped() {
    // A port that nothing listens on: bind one, learn its number, close it.
    let silent = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = silent.local_addr().unwrap().port();
    drop(silent);
    let mut h = harness(app());
    disconnect_and_choose_udp(&mut h);
    {
        let link = &mut h.state_mut().link;
        link.address = "127.0.0.1".into();
        link.at_port = port;
        link.navdata_port = port;
    }
    h.step();
    h.get_by_label("Connect").click();
    h.step();
    wait_for(&mut h, "the answer timeout", Duration::from_secs(15), |a| {
        a.log.contains("did not answer")
    });
    assert_eq!(phase(h.state()), Some(Phase::Done));
    assert!(h.get_by_label("Take off").accesskit_node().is_disabled());
    assert!(!h.get_by_label("Disconnect").accesskit_node().is_disabled());
    h.get_by_label("Disconnect").click();
    h.step();
    wait_for(&mut h, "the disconnection", Duration::from_secs(5), |a| {
        connected(a).is_none()
    });
}

#[test]
fn an_edit_during_a_mission_takes_over_only_where_the_operator_confirms() {
    // The emulator at 4x: the positioning mission's 20 s set-points last 5 s of wall time.
    let mut h = harness(app_with("positioning.toml", 4.0));
    take_off_and_start(&mut h);
    // The edit: a shorter mission under a new name.
    {
        let d = &mut h.state_mut().mission.editor.draft;
        d.waypoints.truncate(2);
        d.name = "two set-points".into();
    }
    h.step();
    h.get_by_label("Use this mission").click();
    h.step();
    assert!(
        h.query_by_label_contains("Switch to \"two set-points\" at the end of the piece")
            .is_some(),
        "the window asks first"
    );
    // Declining keeps the running mission.
    h.get_by_label("Keep the current mission").click();
    h.step();
    h.step();
    assert!(h.state().mission.confirm.is_none());
    assert_eq!(
        h.state().snapshot.as_ref().unwrap().queued,
        None,
        "nothing was queued"
    );
    h.get_by_label("Use this mission").click();
    h.step();
    h.get_by_label("Switch at the end of the piece").click();
    h.step();
    wait_for(&mut h, "the queue", Duration::from_secs(2), |a| {
        a.snapshot.as_ref().is_some_and(|s| s.queued.is_some())
    });
    let s = h.state().snapshot.as_ref().unwrap();
    let (name, at_s) = s.queued.clone().unwrap();
    assert_eq!(name, "two set-points");
    // After the smooth move into the mission (the log says how long it took), the first 20 s set-point.
    let entry_s: f64 = h
        .state()
        .log
        .lines
        .iter()
        .find_map(|l| {
            l.text
                .strip_prefix("smooth move into the mission: ")
                .and_then(|t| t.split(" over ").nth(1))
                .and_then(|t| t.trim_end_matches(" s").parse().ok())
        })
        .expect("the smooth move into the mission is in the log");
    assert!(
        (at_s - 20.0 - entry_s).abs() < 0.06,
        "at the end of the first set-point: {at_s} (entry {entry_s} s)"
    );
    assert!(
        s.mission_time_s < at_s,
        "queued before the switch point ({} s)",
        s.mission_time_s
    );
    assert_eq!(s.mission_name, "positioning (paper Fig. 4)");
    assert!(
        h.query_by_label_contains(&format!(
            "queued: \"two set-points\" takes over at t = {at_s:.1} s"
        ))
        .is_some()
    );
    wait_for(&mut h, "the switch", Duration::from_secs(10), |a| {
        a.snapshot
            .as_ref()
            .is_some_and(|s| s.mission_name == "two set-points")
    });
    let s = h.state().snapshot.as_ref().unwrap();
    assert_eq!(s.phase, Phase::Holding, "hovering at the switch point");
    assert!(
        h.state()
            .log
            .contains(&format!("end of the piece at t = {at_s:.1} s")),
        "{:?}",
        h.state().log.lines
    );
}

#[test]
fn recording_while_flying_never_overwrites_and_reads_back() {
    let dir = common::scratch("window-record");
    let existing = dir.join("flight.rrd");
    std::fs::write(&existing, b"the operator's earlier flight").unwrap();
    // At 16 times real time: eight seconds of wall time record the whole two-minute lap.
    let mut h = harness(app_with("ellipse.toml", 16.0));
    take_off_and_start(&mut h);
    h.state_mut().recording.path = existing.display().to_string();
    h.step();
    h.get_by_label("Start recording").click();
    h.step();
    assert!(
        h.query_by_label_contains("flight.rrd exists: it is not overwritten")
            .is_some()
    );
    assert_eq!(
        std::fs::read(&existing).unwrap(),
        b"the operator's earlier flight"
    );
    let fresh = dir.join("flight-2.rrd");
    h.get_by_label(&format!("Record to {} instead", fresh.display()))
        .click();
    h.step();
    wait_for(&mut h, "the recording", Duration::from_secs(5), |a| {
        a.snapshot
            .as_ref()
            .is_some_and(|s| s.recording.as_deref() == Some(fresh.as_path()))
    });
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(8) {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    h.get_by_label("Stop recording").click();
    h.step();
    wait_for(
        &mut h,
        "the end of the recording",
        Duration::from_secs(5),
        |a| a.snapshot.as_ref().is_some_and(|s| s.recording.is_none()),
    );
    let log = &h.state().log;
    assert!(
        log.contains(&format!("recording to {}", fresh.display()))
            && log.contains(&format!("recording stopped: {}", fresh.display())),
        "the recording's start and stop are in the log"
    );
    drop(h);
    assert_eq!(
        std::fs::read(&existing).unwrap(),
        b"the operator's earlier flight",
        "the earlier file is untouched"
    );
    let rec = pvtol_station::readback::read(&fresh).unwrap();
    let x = &rec.temporal["pose/x"];
    let span_s = (x.t_ns.last().unwrap() - x.t_ns[0]) as f64 * 1e-9;
    assert!(
        x.t_ns.len() > 200 && span_s > 1.0,
        "{} samples over {span_s:.2} s",
        x.t_ns.len()
    );
    assert!(rec.temporal.contains_key("gains/z/k1"));
    // Written as `fly --save` writes a flight through the link: at most 5 MB a minute (4.86 when
    // measured: 9.98 MB for 123.2 s; 3.7 before the yaw and lateral loops; 27 MB a minute in layout 2), the ticks in chunks of thousands of rows
    // (8 147 chunks for 32 s in layout 2), and every plot showing the whole flight in the stock viewer.
    let layout = pvtol_station::readback::layout(&fresh).unwrap();
    let v = common::viewer_facts(&fresh);
    let (tick_chunks, tick_rows) = v.chunks["ticks"];
    eprintln!(
        "window recording: {} chunks, {} bytes, {span_s:.1} s of flight; ticks {tick_rows} rows in {tick_chunks} chunks",
        layout.chunks, layout.bytes
    );
    assert!(span_s > 100.0, "{span_s} s recorded");
    let per_min = layout.bytes as f64 / (span_s / 60.0);
    assert!(per_min <= 5.0e6, "{per_min:.0} bytes a minute");
    assert!(
        tick_rows >= 1000 * tick_chunks,
        "{tick_rows} rows in {tick_chunks} chunks"
    );
    assert!(
        v.time_series_views >= 10 && v.whole_time_axes == v.time_series_views,
        "{v:?}"
    );
    // The mission's ticks are not joined by a line to what follows them (the recording starts in the
    // mission; its end hands over to the navdata packets).
    assert!(v.clears.iter().any(|(e, _)| e == "ticks"), "{:?}", v.clears);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn validation_errors_show_next_to_the_field_they_concern_and_undo_clears_them() {
    let mut h = harness(app_with("positioning.toml", 1.0));
    h.step();
    h.step();
    assert!(
        h.state().mission.check.is_ok(),
        "the shipped mission is valid"
    );
    // An infinite x typed into the third waypoint.
    let x3 = h.get_all_by_label("x").nth(2).expect("a third waypoint");
    x3.click();
    h.step();
    h.get_all_by_label("x").nth(2).unwrap().type_text("inf");
    h.step();
    h.key_press(egui::Key::Enter);
    h.step();
    h.step();
    assert_eq!(h.state().mission.editor.draft.waypoints[2].x, f64::INFINITY);
    assert!(
        h.query_by_label_contains(
            "waypoint #3: segment 1 (waypoints) points[2].x: expected a finite |x| <= 100 m, got inf"
        )
        .is_some(),
        "{:?}",
        h.state().mission.check.as_ref().err()
    );
    // The canvas keeps the last valid draft's path meanwhile (marked stale), with the three waypoints.
    let kept = h
        .state()
        .mission
        .last_valid
        .as_ref()
        .expect("the last valid draft");
    assert!(
        !kept.waypoints.is_empty()
            && kept
                .waypoints
                .iter()
                .all(|(x, z)| x.is_finite() && z.is_finite()),
        "{:?}",
        kept.waypoints
    );
    // "Use this mission" on it: refused, naming the draft's row (not a line of the generated TOML).
    h.get_by_label("Use this mission").click();
    h.step();
    let refused = h.state().mission.error.clone().unwrap_or_default();
    assert!(
        refused.starts_with("not sent: waypoint #3: ") && !refused.contains(".toml:"),
        "{refused}"
    );
    // Typed key by key into the invalid field, 1.5 stays 1.5: the first key makes the draft valid and the
    // error goes, but nothing moves and the field keeps its focus.
    let before = h.get_all_by_label("x").nth(2).unwrap().rect();
    h.get_all_by_label("x").nth(2).unwrap().click();
    h.step();
    for key in ["1", ".", "5"] {
        h.get_all_by_label("x").nth(2).unwrap().type_text(key);
        h.step();
        h.step();
    }
    h.key_press(egui::Key::Enter);
    h.step();
    h.step();
    assert_eq!(h.state().mission.editor.draft.waypoints[2].x, 1.5);
    assert_eq!(
        h.get_all_by_label("x").nth(2).unwrap().rect(),
        before,
        "the row did not move"
    );
    assert!(h.state().mission.check.is_ok());
    // Undo walks back through the edits to the shipped x.
    for _ in 0..6 {
        if h.state().mission.editor.draft.waypoints[2].x == -2.0 {
            break;
        }
        h.get_by_label("Undo").click();
        h.step();
        h.step();
    }
    assert_eq!(h.state().mission.editor.draft.waypoints[2].x, -2.0);
    assert!(h.state().mission.check.is_ok());
    assert_eq!(
        h.state().mission.error,
        None,
        "the refusal of the draft before is gone with it"
    );
    // An ellipse that dips below the ground: its error shows under the ellipse's fields.
    h.get_by_label("Ellipse after the waypoints").click();
    h.step();
    type_into(&mut h, "centre z", "0.5");
    assert!(
        h.query_by_label_contains("ellipse: ").is_some_and(|n| {
            let t = format!("{:?}", n.accesskit_node());
            t.contains("below the ground")
        }),
        "{:?}",
        h.state().mission.check.as_ref().err()
    );
    h.get_by_label("Undo").click();
    h.step();
    h.step();
    assert_eq!(
        h.state().mission.editor.draft.ellipse.unwrap().center.1,
        1.5
    );
    assert!(h.state().mission.check.is_ok());
}

#[test]
fn saving_over_a_file_not_loaded_here_asks_first_and_the_loaded_one_is_edited_in_place() {
    let dir = common::scratch("window-save");
    let mut h = harness(app());
    h.step();
    // Gains: an existing file of the operator's.
    let gains = dir.join("mine.toml");
    std::fs::write(&gains, "# keep me\n").unwrap();
    h.state_mut().gains.path = gains.display().to_string();
    h.step();
    crate::ui::click_in_view(&mut h, "Save gains");
    // The question opens under the button, at the foot of the panel: it is scrolled into view.
    crate::ui::settle(&mut h);
    assert!(
        h.query_by_label_contains("mine.toml exists and was not loaded here. Replace it?")
            .is_some()
    );
    crate::ui::click_in_view(&mut h, "Keep it");
    h.step();
    assert_eq!(std::fs::read_to_string(&gains).unwrap(), "# keep me\n");
    assert!(
        h.query_by_label("Keep it").is_none(),
        "the question is gone"
    );
    crate::ui::click_in_view(&mut h, "Save gains");
    crate::ui::click_in_view(&mut h, "Replace it");
    let saved = pvtol_station::control::Gains::load(&gains).unwrap();
    assert_eq!(
        saved,
        h.state().gains.gains,
        "the file holds the panel's gains"
    );
    // Now the file is the panel's own: saving again does not ask.
    crate::ui::click_in_view(&mut h, "Save gains");
    h.step();
    assert!(h.query_by_label("Replace it").is_none());
    // A mission whose take-off and landing segments the editor does not edit.
    let hover = dir.join("hover.toml");
    let original =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/hover.toml"))
            .unwrap();
    std::fs::write(&hover, &original).unwrap();
    h.state_mut().mission.path = hover.display().to_string();
    h.step();
    h.get_by_label("Load mission").click();
    h.step();
    let w = &h.state().mission.editor.draft.waypoints;
    assert_eq!(w.len(), 1);
    assert_eq!(
        (w[0].x, w[0].z, w[0].hold_s),
        (0.0, 1.0, 10.0),
        "the hover, at the take-off altitude"
    );
    // The loaded file is the editor's own: saving edits it in place and asks nothing; moving the hover up
    // half a metre changes that value alone, and the comment, [start], take-off and landing all survive.
    h.state_mut().mission.editor.draft.waypoints[0].z = 1.5;
    h.step();
    h.get_by_label("Save mission").click();
    h.step();
    h.step();
    assert!(h.query_by_label("Replace it").is_none(), "no question");
    let saved = std::fs::read_to_string(&hover).unwrap();
    assert_eq!(
        saved,
        original.replace("duration_s = 10.0\n", "duration_s = 10.0\nz = 1.5\n"),
        "only the edit changed the file"
    );
    let m = pvtol_station::mission::Mission::load(&hover).unwrap();
    assert_eq!(m.name, "hover");
    assert_eq!(m.start, (0.0, 0.0));
    assert_eq!(m.pieces.len(), 4, "take-off, hover, landing and its hold");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn saving_an_edited_mission_keeps_its_comments_and_what_the_editor_does_not_edit() {
    let dir = common::scratch("window-save-comments");
    let path = dir.join("commented.toml");
    let original = "# Two set-points, written by hand.\nname = \"two\" # the name\nsettle_time_s = 5.0\n\n[params]\nmass_kg = 0.40 # a heavier hull\n\n# The climb is the drone's own.\n[[segment]]\nkind = \"takeoff\"\naltitude_m = 1.0\n\n[[segment]]\nkind = \"waypoints\" # the plan\ntransition_s = 2.0\npoints = [\n  { x = 0.0, z = 1.0, hold_s = 10.0 }, # first\n  { x = 1.0, z = 1.5, hold_s = 10.0 }, # second\n]\n\n[[segment]]\nkind = \"land\"\n";
    std::fs::write(&path, original).unwrap();
    let mut h = harness(crate::ui::app_at(&path, 1.0));
    h.step();
    // Move the second waypoint, as a drag on the canvas does.
    h.state_mut().mission.editor.checkpoint();
    h.state_mut().mission.editor.move_to(1, 2.0, 1.25);
    h.step();
    h.get_by_label("Save mission").click();
    h.step();
    h.step();
    let saved = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        saved,
        original.replace(
            "{ x = 1.0, z = 1.5, hold_s = 10.0 }, # second",
            "{ x = 2.0, z = 1.25, hold_s = 10.0 }, # second"
        ),
        "the comments, [params], take-off and landing survive; only the moved point changed"
    );
    // Adding a waypoint rewrites the waypoint segment alone; the rest of the file is still as written.
    h.state_mut().mission.editor.add(3.0, 1.0);
    h.step();
    h.get_by_label("Save mission").click();
    h.step();
    h.step();
    let saved = std::fs::read_to_string(&path).unwrap();
    for kept in [
        "# Two set-points, written by hand.",
        "name = \"two\" # the name",
        "mass_kg = 0.40 # a heavier hull",
        "# The climb is the drone's own.",
        "kind = \"takeoff\"",
        "kind = \"land\"",
    ] {
        assert!(saved.contains(kept), "{kept:?} lost:\n{saved}");
    }
    let m = pvtol_station::mission::Mission::load(&path).unwrap();
    assert_eq!(m.params.mass_kg, 0.40);
    assert_eq!(
        m.waypoints,
        [(0.0, 0.0), (0.0, 1.0), (2.0, 1.25), (3.0, 1.0), (3.0, 0.0)],
        "take-off point, the three set-points, landing point"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Asks the window to close, as the window manager's close button does.
fn request_close(h: &mut Harness<'_, App>) {
    h.input_mut()
        .viewports
        .entry(egui::ViewportId::ROOT)
        .or_default()
        .events
        .push(egui::ViewportEvent::Close);
    h.step();
    h.step();
}

#[test]
fn closing_the_window_with_the_drone_in_the_air_asks_and_lands_first() {
    use pvtol_station::app::Closing;
    let mut h = harness(app());
    // On the ground the window just closes.
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Idle)
    });
    request_close(&mut h);
    assert_eq!(h.state().closing, Closing::Now);
    h.state_mut().closing = Closing::No;
    take_off(&mut h);
    request_close(&mut h);
    assert_eq!(h.state().closing, Closing::Asking);
    assert!(h.query_by_label("The drone is in the air").is_some());
    h.get_by_label("Keep flying").click();
    h.step();
    h.step();
    assert_eq!(h.state().closing, Closing::No);
    assert_eq!(phase(h.state()), Some(Phase::Holding), "still flying");
    request_close(&mut h);
    h.get_by_label("Land, then close").click();
    h.step();
    assert_eq!(h.state().closing, Closing::WhenLanded);
    wait_for(
        &mut h,
        "landed, then closing",
        Duration::from_secs(15),
        |a| a.closing == Closing::Now,
    );
    assert_eq!(
        h.state().snapshot.as_ref().unwrap().control_state,
        Some(ControlState::Landed)
    );
    // Ctrl-C in the terminal does what "Land, then close" does.
    h.state_mut().closing = Closing::No;
    take_off(&mut h);
    h.state()
        .interrupted
        .store(true, std::sync::atomic::Ordering::SeqCst);
    h.step();
    assert_eq!(h.state().closing, Closing::WhenLanded);
    wait_for(
        &mut h,
        "landed after Ctrl-C",
        Duration::from_secs(15),
        |a| a.closing == Closing::Now,
    );
}

#[test]
fn a_ground_station_that_quits_with_a_udp_drone_in_the_air_lands_it_first() {
    let sim = SimDrone::start();
    let mut h = harness(app());
    disconnect_and_choose_udp(&mut h);
    point_at(&mut h, &sim);
    h.get_by_label("Connect").click();
    h.step();
    take_off(&mut h);
    assert!(matches!(
        sim.control_state(),
        ControlState::Flying | ControlState::Hovering
    ));
    // The window goes away (as when the process is told to end): the loop lands the drone before it stops.
    drop(h);
    assert_eq!(sim.control_state(), ControlState::Landed);
}

#[test]
fn waypoints_reorder_up_and_down_and_undo_restores_the_order() {
    let mut h = harness(app_with("positioning.toml", 1.0));
    h.step();
    h.step();
    let order = |h: &Harness<'_, App>| {
        h.state()
            .mission
            .editor
            .draft
            .waypoints
            .iter()
            .map(|w| (w.x, w.z))
            .collect::<Vec<_>>()
    };
    let before = order(&h);
    assert_eq!(before[..3], [(0.0, 1.0), (2.0, 2.0), (-2.0, 0.5)]);
    // The first row cannot move up, the last cannot move down.
    assert!(
        h.get_all_by_label("up")
            .next()
            .unwrap()
            .accesskit_node()
            .is_disabled()
    );
    assert!(
        h.get_all_by_label("down")
            .last()
            .unwrap()
            .accesskit_node()
            .is_disabled()
    );
    h.get_all_by_label("up").nth(2).unwrap().click();
    h.step();
    h.step();
    assert_eq!(order(&h)[..3], [(0.0, 1.0), (-2.0, 0.5), (2.0, 2.0)]);
    assert_eq!(h.state().mission.editor.selected, Some(1));
    h.get_all_by_label("down").next().unwrap().click();
    h.step();
    h.step();
    assert_eq!(order(&h)[..3], [(-2.0, 0.5), (0.0, 1.0), (2.0, 2.0)]);
    h.get_by_label("Undo").click();
    h.step();
    h.get_by_label("Undo").click();
    h.step();
    h.step();
    assert_eq!(order(&h), before);
}

#[test]
fn two_missions_in_one_session_follow_one_another_on_the_live_timeline() {
    use pvtol_station::app::AppConfig;
    use pvtol_station::telemetry::{self, Targets};
    let dir = common::scratch("window-session");
    let rrd = dir.join("live.rrd");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/ellipse.toml");
    let live = telemetry::open_stream(
        &Targets {
            save: Some(rrd.clone()),
            connect: None,
        },
        "session",
    )
    .unwrap();
    let app = App::new(AppConfig {
        mission_path: path,
        gains: pvtol_station::control::default_gains(),
        gains_path: None,
        drone: None,
        live: Some(live),
        viewer: "a file".into(),
        web_url: None,
        speed: 4.0,
        connect: Connection::Emulated,
        emulator: Default::default(),
        gamepad_path: std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("no-gamepad.toml"),
        video_port: None,
        emulator_fps: 15.0,
        snapshot_dir: std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("snapshots"),
    })
    .unwrap();
    let mut h = harness(app);
    take_off_and_start(&mut h);
    let fly = |h: &mut Harness<'_, App>, s: f64| {
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs_f64(s) {
            h.step();
            std::thread::sleep(Duration::from_millis(10));
        }
    };
    fly(&mut h, 1.5);
    h.get_by_label("Abort mission").click();
    h.step();
    wait_for(&mut h, "hovering", Duration::from_secs(5), |a| {
        phase(a) == Some(Phase::Holding)
    });
    h.get_by_label("Start mission").click();
    h.step();
    fly(&mut h, 1.5);
    drop(h);
    let rec = pvtol_station::readback::read(&rrd).unwrap();
    // `check` recomputes the metrics of a window recording: `pose/*` on `time` holds the control ticks only
    // (the navdata between the missions is recorded on `link_time`).
    let summary = rec.summary(&rrd, None).unwrap();
    assert!(summary.ticks > 800, "{summary:?}");
    // The whole session on the link's timeline: every packet (more than the ticks), the pose included.
    assert!(rec.link["navdata/battery"].t_ns.len() > rec.temporal["pose/x"].t_ns.len());
    assert!(rec.link["pose/x"].t_ns.len() > rec.temporal["pose/x"].t_ns.len());
    let t = &rec.temporal["pose/x"].t_ns;
    // One session clock: the second mission follows the first (after the hover between them), never
    // overlaying it, with a mission's worth of ticks on either side (each ran about 6 s of mission time).
    let events = &rec.temporal["events"];
    let starts: Vec<i64> = events
        .texts
        .iter()
        .zip(&events.t_ns)
        .filter(|(e, _)| e.contains("mission started"))
        .map(|(_, t)| *t)
        .collect();
    assert_eq!(starts.len(), 2);
    assert!(
        t.windows(2).all(|w| w[1] > w[0]),
        "the session clock only goes forward"
    );
    let before = t.iter().filter(|x| **x < starts[1]).count();
    assert!(
        before > 400 && t.len() - before > 400,
        "{before} ticks before the second start, {} after",
        t.len() - before
    );
    assert!(starts[1] > starts[0] + 1_000_000_000);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_gains_are_checked_for_the_vehicle_of_the_mission_flown() {
    use pvtol_station::control::design;
    use pvtol_station::params::PhysicalParams;
    let dir = common::scratch("window-vehicle");
    let light = dir.join("light.toml");
    // A lighter vehicle than Table 1's: tau_max = 2 k1 a m g / 4 shrinks with the mass, and so does B_t.
    std::fs::write(
        &light,
        "name = \"light\"\n[params]\nmass_kg = 0.25\n[[segment]]\nkind = \"hover\"\nz = 1.0\nduration_s = 5.0\n",
    )
    .unwrap();
    let mut h = harness(crate::ui::app_at(&light, 1.0));
    wait_for(&mut h, "the vehicle", Duration::from_secs(10), |a| {
        a.gains.vehicle.0 == "light"
    });
    h.step();
    let bound = |c: &[design::Condition]| {
        c.iter()
            .find(|c| c.text == "Kt1 + Kt3 <= B_t")
            .cloned()
            .unwrap()
    };
    let shown = bound(&h.state().gains.conditions);
    // The default gains hold for the Table 1 vehicle and break the bound for this one.
    let g = pvtol_station::control::default_gains();
    let table1 = bound(&design::check(
        &g,
        &PhysicalParams::default(),
        &design::DesignInputs::default(),
    ));
    assert!(table1.holds(), "{}", table1.describe());
    assert!(!shown.holds(), "{}", shown.describe());
    assert!(
        shown.rhs < table1.rhs * 0.7,
        "B_t {} vs {}",
        shown.rhs,
        table1.rhs
    );
    assert!(
        h.query_by_label_contains(&format!(
            "Kt1 + Kt3 <= B_t: {:.4} vs {:.4}",
            shown.lhs, shown.rhs
        ))
        .is_some()
    );
    assert!(
        h.query_by_label_contains("checked for the vehicle of \"light\" ([params]): m = 0.25 kg")
            .is_some()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Drags the pointer from the centre of the node labelled `label` by `dx` pixels.
fn drag_by(h: &mut Harness<'_, App>, label: &str, dx: f32) {
    let c = h.get_by_label(label).rect().center();
    let input = &mut h.input_mut().events;
    input.push(egui::Event::PointerMoved(c));
    input.push(egui::Event::PointerButton {
        pos: c,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    for k in 1..=10 {
        let p = c + egui::vec2(dx * k as f32 / 10.0, 0.0);
        h.input_mut().events.push(egui::Event::PointerMoved(p));
        h.step();
    }
    let end = c + egui::vec2(dx, 0.0);
    h.input_mut().events.push(egui::Event::PointerButton {
        pos: end,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    h.step();
}

#[test]
fn gain_fields_take_what_is_typed_or_refuse_it_and_sliders_keep_to_their_range() {
    let mut h = harness(app());
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Idle)
    });
    let designed = pvtol_station::control::default_gains().z.k1;
    let (lo, hi) = h.state().gains.range(0, 1);
    assert!(
        (lo * 10.0 - designed).abs() < 1e-9 && (hi / 10.0 - designed).abs() < 1e-9,
        "a decade either side: {lo} to {hi}"
    );
    // Typed: exactly that, not half or double the value before.
    type_into(&mut h, "Kz1", "20");
    assert_eq!(h.state().gains.gains.z.k1, 20.0);
    // On the ground a set that breaks a bound is applied and flagged: a WARN line naming both sides.
    wait_for(&mut h, "the log line", Duration::from_secs(5), |a| {
        a.log.lines.iter().any(|l| {
            l.level == pvtol_station::record::Level::Warn
                && l.text.contains("gains: Kz1 5.76636 -> 20 (window)")
                && l.text.contains("Kz1 + Kz3 <= B_z: 28.3127 vs 14.0791")
        })
    });
    // Outside the range: refused with the range, the gain unchanged.
    type_into(&mut h, "Kz1", "600");
    assert_eq!(h.state().gains.gains.z.k1, 20.0, "refused, not clamped");
    assert!(
        h.query_by_label_contains("Kz1 = 600 refused: its range is 0.5766 to 57.6636")
            .is_some()
    );
    // A drag far past the slider's end stops at the range's end; a second one does not go further (the
    // slider never re-centres).
    drag_by(&mut h, "Kz1 slider", 3000.0);
    assert_eq!(h.state().gains.gains.z.k1, hi);
    drag_by(&mut h, "Kz1 slider", 3000.0);
    assert_eq!(h.state().gains.gains.z.k1, hi);
    drag_by(&mut h, "Kz1 slider", -6000.0);
    assert_eq!(h.state().gains.gains.z.k1, lo);
    wait_for(&mut h, "the loop's gains", Duration::from_secs(5), |a| {
        a.snapshot.as_ref().is_some_and(|s| s.gains.z.k1 == lo)
    });
    // The file field names what is in use: the built-in defaults here.
    assert!(
        h.query_by_label_contains("in use: built-in defaults (assets/gains.toml")
            .is_some()
    );
}

#[test]
fn a_gain_edit_that_breaks_a_bound_in_the_air_waits_for_confirmation() {
    let mut h = harness(app());
    take_off(&mut h);
    let designed = pvtol_station::control::default_gains().z.k1;
    type_into(&mut h, "Kz1", "50");
    assert!(h.state().gains.pending.is_some(), "held back");
    assert!(
        h.query_by_label_contains("Kz1 + Kz3 <= B_z: 58.3127 vs 14.0791")
            .is_some(),
        "the dialog names the condition and both sides"
    );
    for _ in 0..20 {
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    let flown = |a: &App| a.snapshot.as_ref().map(|s| s.gains.z.k1);
    assert_eq!(
        flown(h.state()),
        Some(designed),
        "not applied before confirmation"
    );
    // Declined: nothing changes.
    h.get_by_label("Keep the current gains").click();
    h.step();
    h.step();
    assert!(h.state().gains.pending.is_none());
    assert_eq!(h.state().gains.gains.z.k1, designed);
    // Asked again and confirmed: applied, with a WARN line in the log.
    type_into(&mut h, "Kz1", "50");
    h.get_by_label("Apply in flight").click();
    h.step();
    wait_for(&mut h, "the confirmed gains", Duration::from_secs(5), |a| {
        flown(a) == Some(50.0)
    });
    wait_for(&mut h, "the log line", Duration::from_secs(5), |a| {
        a.log.lines.iter().any(|l| {
            l.level == pvtol_station::record::Level::Warn
                && l.text.contains("gains: Kz1 5.76636 -> 50 (window)")
                && l.text.contains("confirmed in flight")
        })
    });
    // A change that keeps every condition needs no question, even in the air.
    h.get_by_label("Design").click();
    h.step();
    wait_for(&mut h, "the designed set", Duration::from_secs(5), |a| {
        flown(a) == Some(designed)
    });
    assert!(h.state().gains.pending.is_none());
}

#[test]
fn emergency_and_failsafe_banners_latch_and_take_off_says_why_it_cannot() {
    use pvtol_station::app::flight_loop::{Command, FaultKnobs};
    use pvtol_station::app::panels::Alarm;
    let mut h = harness(app());
    take_off(&mut h);
    // Every navdata packet lost: the stale-navdata hover comes within 300 ms; the banner with it.
    h.state().flight.send(Command::Faults(FaultKnobs {
        loss: 1.0,
        ..Default::default()
    }));
    wait_for(&mut h, "the failsafe hover", Duration::from_secs(3), |a| {
        a.snapshot.as_ref().is_some_and(|s| {
            s.failsafe == Some(pvtol_station::app::flight_loop::FailsafeInForce::Hover)
        })
    });
    assert!(
        h.query_by_label_contains("FAILSAFE HOVER  (since")
            .is_some()
    );
    h.state()
        .flight
        .send(Command::Faults(FaultKnobs::default()));
    wait_for(&mut h, "the recovery", Duration::from_secs(3), |a| {
        a.snapshot.as_ref().is_some_and(|s| s.failsafe.is_none())
    });
    h.step();
    // Latched: still shown, now as over, until cleared.
    assert!(h.query_by_label_contains("FAILSAFE HOVER  (").is_some());
    assert!(h.query_by_label_contains(", over)").is_some());
    h.get_by_label("Clear FAILSAFE HOVER").click();
    h.step();
    h.step();
    assert!(
        h.state()
            .controls
            .banners
            .iter()
            .all(|b| b.alarm != Alarm::FailsafeHover)
    );
    // Emergency: the banner in the very frame that brings the drone's report.
    h.get_by_label("EMERGENCY").click();
    h.step();
    let start = Instant::now();
    loop {
        h.step();
        if h.state()
            .snapshot
            .as_ref()
            .is_some_and(|s| s.drone_emergency)
        {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(3),
            "no emergency reported"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(h.query_by_label_contains("EMERGENCY  (since").is_some());
    assert!(
        h.get_by_label("Clear EMERGENCY")
            .accesskit_node()
            .is_disabled()
    );
    wait_for(&mut h, "landed", Duration::from_secs(5), |a| {
        phase(a) == Some(Phase::Idle)
    });
    assert!(h.get_by_label("Take off").accesskit_node().is_disabled());
    let why = h.state().snapshot.as_ref().unwrap().can[0];
    assert!(
        why.is_err_and(|w| w.contains("reports emergency (state bit 31)")),
        "{why:?}"
    );
}

#[test]
fn a_mission_started_from_a_high_hover_moves_there_smoothly_and_the_clock_says_so() {
    let emu = pvtol_station::sim::ardrone::EmulatorConfig {
        takeoff_altitude_m: 1.45,
        ..Default::default()
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/ellipse.toml");
    let mut h = harness(crate::ui::app_on(&path, 1.0, emu));
    take_off(&mut h);
    wait_for(
        &mut h,
        "the hover at 1.45 m",
        Duration::from_secs(10),
        |a| {
            a.snapshot
                .as_ref()
                .is_some_and(|s| s.estimate[1] > 1.35 && s.estimate[4].abs() < 0.05)
        },
    );
    h.get_by_label("Start mission").click();
    h.step();
    wait_for(&mut h, "a control tick", Duration::from_secs(5), |a| {
        a.snapshot.as_ref().is_some_and(|s| s.tick.is_some())
    });
    let s = h.state().snapshot.as_ref().unwrap();
    let r = s.tick.unwrap().record;
    assert!(
        (r.reference.z - s.estimate[1]).abs() < 0.05 && r.reference.z > 1.2,
        "the reference starts where the drone hovers, not at the lap's z = 0.5: {:?} vs {}",
        r.reference,
        s.estimate[1]
    );
    h.step();
    assert!(
        h.query_by_label_contains("smooth move into the mission · then lap 1 of 1")
            .is_some()
    );
    assert!(h.state().log.contains("smooth move into the mission: 0.9"));
}

#[test]
fn the_editor_refuses_what_the_rules_refuse_and_marks_a_draft_that_differs() {
    let mut h = harness(app_with("positioning.toml", 1.0));
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Idle)
    });
    h.step();
    assert!(h.query_by_label("the draft is the mission flown").is_some());
    let z = h.get_all_by_label("z").next().unwrap();
    z.click();
    h.step();
    h.get_all_by_label("z").next().unwrap().type_text("-1");
    h.step();
    h.key_press(egui::Key::Enter);
    h.step();
    h.step();
    assert_eq!(
        h.state().mission.editor.draft.waypoints[0].z,
        -1.0,
        "taken as typed, not clamped to the ground"
    );
    assert!(
        h.query_by_label_contains("points[0].z: expected a finite z >= 0")
            .is_some()
    );
    h.get_by_label("Undo").click();
    h.step();
    h.step();
    // Another edit, valid: marked as differing from the mission flown until it is sent.
    let hold = h.get_all_by_label("hold s").next().unwrap();
    hold.click();
    h.step();
    h.get_all_by_label("hold s").next().unwrap().type_text("12");
    h.step();
    h.key_press(egui::Key::Enter);
    h.step();
    h.step();
    assert!(
        h.query_by_label_contains("draft differs from the mission flown")
            .is_some()
    );
    h.get_by_label("Use this mission").click();
    h.step();
    wait_for(&mut h, "the mission flown", Duration::from_secs(5), |a| {
        a.mission
            .draft_differs(&a.snapshot.as_ref().unwrap().mission)
            == Some(false)
    });
}

#[test]
fn the_close_prompt_follows_the_drone_down() {
    use pvtol_station::app::Closing;
    let mut h = harness(app());
    take_off(&mut h);
    request_close(&mut h);
    assert!(h.query_by_label("The drone is in the air").is_some());
    h.key_press_modifiers(egui::Modifiers::CTRL, egui::Key::E);
    h.step();
    wait_for(&mut h, "the drone down", Duration::from_secs(5), |a| {
        a.snapshot
            .as_ref()
            .is_some_and(|s| s.can_disconnect.is_ok())
    });
    h.step();
    assert!(h.query_by_label("The drone is in the air").is_none());
    assert!(h.query_by_label("The drone is on the ground now").is_some());
    h.get_by_label("Close the window").click();
    h.step();
    assert_eq!(h.state().closing, Closing::Now);
}

#[test]
fn nothing_overlaps_at_1400x900_or_1280x800() {
    for (w, hgt) in [(1400.0, 900.0), (1280.0, 800.0)] {
        let mut h = harness_sized(app(), egui::Vec2::new(w, hgt));
        for _ in 0..5 {
            h.step();
        }
        // The plots' column starts where its legend does; the mission column's fields end before it.
        let plots_left = h.get_by_label("— estimate").rect().left();
        for label in [
            "semi-axis x",
            "semi-axis z",
            "laps",
            "phase deg",
            "Use this mission",
        ] {
            let right = h
                .get_all_by_label(label)
                .map(|n| n.rect().right())
                .fold(0.0, f32::max);
            assert!(
                right <= plots_left,
                "{w}x{hgt}: \"{label}\" ends at {right}, the plots start at {plots_left}"
            );
        }
    }
}

#[test]
fn a_draft_sent_to_the_flight_keeps_what_the_editor_does_not_edit() {
    use pvtol_station::app::mission_editor::MissionDraft;
    let dir = common::scratch("window-draft-keeps");
    let path = dir.join("light.toml");
    std::fs::write(
        &path,
        "name = \"light\"\n[params]\nmass_kg = 0.25\n[drone]\neuler_angle_max = 0.3\n\
         [[segment]]\nkind = \"waypoints\"\npoints = [{ x = 0.0, z = 1.0, hold_s = 5.0 }]\n",
    )
    .unwrap();
    let mut draft = MissionDraft::load(&path).unwrap();
    draft.waypoints[0].z = 1.5;
    for m in [
        draft.compile(&path).unwrap(),
        draft.validate(&path).unwrap(),
    ] {
        assert_eq!(m.params.mass_kg, 0.25, "[params] kept");
        assert_eq!(m.drone.euler_angle_max, 0.3, "[drone] kept");
        assert_eq!(m.waypoints, [(0.0, 1.5)], "the edit applied");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_checklist_names_an_emergency_take_off_says_why_and_a_reset_on_the_ground_clears_it() {
    use pvtol_station::link::flight::{Check, PreflightCheck};
    let emu = pvtol_station::sim::ardrone::EmulatorConfig {
        boot_emergency: Some(pvtol_station::sim::ardrone::EmergencyCause::Cutout),
        ..Default::default()
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/ellipse.toml");
    let mut h = harness(crate::ui::app_on(&path, 1.0, emu));
    wait_for(
        &mut h,
        "the configured link",
        Duration::from_secs(10),
        |a| {
            a.snapshot.as_ref().is_some_and(|s| {
                s.phase == Phase::Idle
                    && s.preflight
                        .iter()
                        .any(|i| i.name == PreflightCheck::Configuration && i.check == Check::Pass)
            })
        },
    );
    h.step();
    assert!(
        h.query_by_label_contains(
            "[FAIL] emergency: the drone reports emergency (bit 31): motor cutout (22)"
        )
        .is_some()
    );
    assert!(
        h.query_by_label_contains("[ok] configuration: set and read back")
            .is_some()
    );
    assert!(h.get_by_label("Take off").accesskit_node().is_disabled());
    let take_off = h.get_by_label("Take off");
    take_off.hover();
    // Past the tooltip's delay.
    for _ in 0..60 {
        h.step();
    }
    assert!(
        h.query_by_label_contains("pre-flight: emergency: the drone reports emergency")
            .is_some(),
        "Take off says why on hover"
    );
    // The reset is for the ground, where the drone is: REF bit 8 until bit 31 clears.
    h.get_by_label("Reset emergency").click();
    h.step();
    wait_for(
        &mut h,
        "the cleared emergency",
        Duration::from_secs(5),
        |a| {
            a.log.contains("the drone's emergency is clear")
                && a.snapshot
                    .as_ref()
                    .is_some_and(|s| s.can[0].is_ok() && !s.drone_emergency)
        },
    );
    assert!(
        h.get_by_label("Reset emergency")
            .accesskit_node()
            .is_disabled(),
        "nothing left to reset"
    );
    h.get_by_label("Take off").click();
    h.step();
    wait_for(&mut h, "hovering", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Holding)
    });
    // In the air a reset is refused, with the reason; EMERGENCY stays the cut-off.
    let why = h.state().snapshot.as_ref().unwrap().can[8];
    assert!(
        why.is_err_and(|w| w.contains("the drone is in the air")),
        "{why:?}"
    );
}

#[test]
fn a_held_manual_key_takes_the_drone_release_hovers_resume_returns_and_emergency_still_works() {
    use pvtol_station::link::at::Pcmd;
    let mut h = harness(app());
    take_off_and_start(&mut h);
    for _ in 0..20 {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    let pcmd = |a: &App| a.snapshot.as_ref().map(|s| s.pcmd);
    // W held: pitch forward at 30 % of the limit, at once; the mission pauses.
    h.key_down(egui::Key::W);
    let held = Instant::now();
    wait_for(&mut h, "the manual command", Duration::from_secs(2), |a| {
        pcmd(a).is_some_and(|p| p.flag != 0 && (f64::from(p.pitch) + 0.3).abs() < 1e-6)
    });
    assert!(
        held.elapsed() < Duration::from_millis(200),
        "the PCMD changed {:?} after the key",
        held.elapsed()
    );
    let s = h.state().snapshot.as_ref().unwrap();
    assert!(
        s.manual && matches!(s.phase, Phase::Paused(..)),
        "{:?}",
        s.phase
    );
    assert!(h.query_by_label("MANUAL").is_some());
    // Held half a second more: the drone moves off the paused reference, so that the way back is a smooth
    // move (a drone still on it needs none, and a loaded machine could release the key within a frame).
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(500) {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    // Released: hover (PCMD flag 0).
    h.key_up(egui::Key::W);
    wait_for(&mut h, "hover", Duration::from_secs(2), |a| {
        pcmd(a) == Some(Pcmd::HOVER)
    });
    wait_for(&mut h, "the release's event", Duration::from_secs(2), |a| {
        a.log.contains("manual: every key released, hover")
    });
    // Back to the mission, through a smooth move to where it paused.
    h.get_by_label("Resume autopilot").click();
    h.step();
    wait_for(&mut h, "the mission", Duration::from_secs(2), |a| {
        a.snapshot
            .as_ref()
            .is_some_and(|s| !s.manual && matches!(s.phase, Phase::Mission(_)))
    });
    // The event comes with a later snapshot than the phase may (the loop publishes at its own pace).
    wait_for(
        &mut h,
        "the smooth move's event",
        Duration::from_secs(2),
        |a| a.log.contains("smooth move back to the mission"),
    );
    // Manual again, then the emergency shortcut: it still cuts the motors.
    h.key_down(egui::Key::ArrowUp);
    wait_for(&mut h, "manual climb", Duration::from_secs(2), |a| {
        pcmd(a).is_some_and(|p| (f64::from(p.gaz) - 0.3).abs() < 1e-6)
    });
    h.key_up(egui::Key::ArrowUp);
    h.key_press_modifiers(egui::Modifiers::CTRL, egui::Key::E);
    h.step();
    wait_for(&mut h, "the emergency", Duration::from_secs(3), |a| {
        a.log.contains("EMERGENCY commanded") && a.snapshot.as_ref().is_some_and(|s| !s.manual)
    });
}

#[test]
fn a_tune_runs_in_the_background_and_its_profile_is_applied_live() {
    // A tall window: the whole gains panel with the open Tune section and its front fits.
    let mut h = harness_sized(app(), egui::Vec2::new(1600.0, 1600.0));
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Idle)
    });
    h.get_by_label("Tune (certified gain sets)").click();
    h.step();
    h.state_mut().gains.tune.budget = 20;
    let right_px = |h: &Harness<'_, App>| {
        egui::containers::panel::PanelState::load(&h.ctx, egui::Id::new("right"))
            .map(|p| p.outer_rect.width())
    };
    let before = right_px(&h);
    assert!(before.is_some(), "the right panel's state");
    let start = h.get_by_label("Start tune");
    assert!(
        !start.accesskit_node().is_disabled(),
        "Start tune is enabled"
    );
    start.scroll_to_me();
    h.step();
    h.get_by_label("Start tune").click();
    h.step();
    assert!(
        h.state().gains.tune.running(),
        "the tune started: {:?}",
        h.state().gains.tune.message
    );
    // The window keeps drawing while the tune flies its candidates on another thread: frames come at the
    // harness's pace, and the progress bar moves.
    wait_for(&mut h, "the tune", Duration::from_secs(120), |a| {
        a.gains.tune.result.is_some() || a.gains.tune.message.is_some()
    });
    assert!(
        h.state().gains.tune.result.is_some(),
        "{:?}",
        h.state().gains.tune.message
    );
    let r = h.state().gains.tune.result.clone().unwrap();
    h.step();
    h.step();
    assert_eq!(
        right_px(&h),
        before,
        "the panel keeps its width when the results appear"
    );
    // The ellipse is a trajectory: its profiles are precise (least tracking error), eco and balanced. One no
    // better than the shipped gains on held-out flights is not offered; the first that is, is applied.
    for p in &r.profiles {
        let label = format!("Apply {}", p.name);
        let button = h.get_by_label(&label);
        assert_eq!(button.accesskit_node().is_disabled(), !p.kept, "{}", p.name);
    }
    let precise = r
        .profiles
        .iter()
        .find(|p| p.kept)
        .expect("a profile better than the shipped gains on held-out flights");
    let name = precise.name;
    let want = r.candidates[precise.index].gains;
    assert_ne!(
        want,
        h.state().gains.gains,
        "the tuned set differs from the shipped one"
    );
    h.step();
    crate::ui::click_in_view(&mut h, &format!("Apply {name}"));
    assert_eq!(
        h.state().gains.gains,
        want,
        "the panel took it: {:?}",
        h.state().gains.message
    );
    wait_for(
        &mut h,
        "the loop's controller",
        Duration::from_secs(5),
        |a| a.snapshot.as_ref().is_some_and(|s| s.gains == want),
    );
    assert!(h.state().log.contains(&format!("tuned: {name} (window)")));
    h.step();
    // "in use:" names the tuned set; every tuned set of the front is inside the panel's ranges.
    assert!(
        h.query_by_label_contains(&format!("in use: tuned: {name}, tuned for \"ellipse"))
            .is_some(),
        "in use: {}",
        h.state().gains.source
    );
    assert!(h.query_by_label("outside its range").is_none());
    for &i in &r.front {
        for (l, name) in pvtol_station::control::gains::LOOPS.iter().enumerate() {
            let g = r.candidates[i].gains.loop_gains(name).unwrap().as_array();
            for (k, v) in g.into_iter().enumerate() {
                let (lo, hi) = h.state().gains.range(l, k + 1);
                assert!(
                    (lo..=hi).contains(&v),
                    "K{name}{} = {v} outside {lo}..{hi}",
                    k + 1
                );
            }
        }
    }
    assert!(
        h.query_by_label_contains("the shipped gains (x = 0):")
            .is_some()
    );
    assert!(
        h.query_by_label("tuned for \"ellipse (paper Fig. 3)\"")
            .is_some()
    );
    // Another mission loaded: the result says whom it was tuned for and is not applied.
    let other =
        pvtol_station::mission::Mission::load(std::path::Path::new("missions/hover.toml")).unwrap();
    h.state()
        .flight
        .send(pvtol_station::app::flight_loop::Command::SetMission(
            Box::new(other),
        ));
    wait_for(&mut h, "the other mission", Duration::from_secs(5), |a| {
        a.snapshot
            .as_ref()
            .is_some_and(|s| !s.mission_name.starts_with("ellipse"))
    });
    h.step();
    assert!(
        h.query_by_label_contains("not the mission loaded")
            .is_some()
    );
    assert!(h.get_by_label("Apply eco").accesskit_node().is_disabled());
}

#[test]
fn emergency_is_one_click_away_whatever_dialog_is_open() {
    use pvtol_station::app::Closing;
    // The gain dialog in the air.
    let mut h = harness(app());
    take_off(&mut h);
    type_into(&mut h, "Kz1", "50");
    assert!(h.state().gains.pending.is_some(), "the dialog is open");
    assert!(h.query_by_label("Apply in flight").is_some());
    h.get_by_label("EMERGENCY").click();
    h.step();
    wait_for(&mut h, "the emergency", Duration::from_secs(5), |a| {
        a.log.contains("EMERGENCY commanded")
    });
    wait_for(&mut h, "motors off", Duration::from_secs(5), |a| {
        a.snapshot
            .as_ref()
            .is_some_and(|s| s.control_state == Some(ControlState::Landed))
    });
    drop(h);
    // The close question in the air; Land works through it as well.
    let mut h = harness(app());
    take_off(&mut h);
    request_close(&mut h);
    assert_eq!(h.state().closing, Closing::Asking);
    assert!(h.query_by_label("Land, then close").is_some());
    h.get_by_label("Land").click();
    h.step();
    wait_for(&mut h, "landing", Duration::from_secs(5), |a| {
        matches!(phase(a), Some(Phase::Landing(_) | Phase::Idle))
    });
    take_off(&mut h);
    request_close(&mut h);
    h.get_by_label("EMERGENCY").click();
    h.step();
    wait_for(&mut h, "the emergency", Duration::from_secs(5), |a| {
        a.log.contains("EMERGENCY commanded")
    });
}

#[test]
fn a_gain_edit_applies_once_on_enter_or_release_and_each_broken_edit_in_the_air_asks() {
    let mut h = harness(app());
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Idle)
    });
    let gain_lines = |a: &App| {
        a.log
            .lines
            .iter()
            .filter(|l| l.text.contains("gains: Kz1"))
            .count()
    };
    // On the ground one slider drag is one change and one line, whatever it passed on the way.
    drag_by(&mut h, "Kz1 slider", 120.0);
    let dragged = h.state().gains.gains.z.k1;
    assert_ne!(dragged, pvtol_station::control::default_gains().z.k1);
    wait_for(&mut h, "the log line", Duration::from_secs(5), |a| {
        gain_lines(a) >= 1
    });
    for _ in 0..10 {
        h.step();
    }
    assert_eq!(gain_lines(h.state()), 1, "one drag, one line");
    // Typed keys change nothing until Enter.
    h.get_by_label("Kz1").click();
    h.step();
    h.get_by_label("Kz1").type_text("3");
    for _ in 0..5 {
        h.step();
    }
    assert_eq!(
        h.state().gains.gains.z.k1,
        dragged,
        "not applied per keystroke"
    );
    h.key_press(egui::Key::Enter);
    h.step();
    h.step();
    assert_eq!(h.state().gains.gains.z.k1, 3.0);
    // In the air: an edit that breaks a condition asks, and so does the next one on the broken set.
    take_off(&mut h);
    type_into(&mut h, "Kz1", "50");
    assert!(h.state().gains.pending.is_some());
    h.get_by_label("Apply in flight").click();
    h.step();
    h.step();
    assert_eq!(h.state().gains.gains.z.k1, 50.0);
    type_into(&mut h, "Kz1", "40");
    let pending = h.state().gains.pending.clone().expect("asked again");
    assert_eq!(pending.gains.z.k1, 40.0);
    h.get_by_label("Keep the current gains").click();
    h.step();
    assert_eq!(h.state().gains.gains.z.k1, 50.0);
    wait_for(
        &mut h,
        "the declined edit in the log",
        Duration::from_secs(5),
        |a| {
            a.log
                .contains("gains: Kz1 50 -> 40 (window): declined in flight")
        },
    );
    // A slider dragged in the air asks once, at the release, with the value it was released at.
    drag_by(&mut h, "Kz1 slider", -80.0);
    let pending = h
        .state()
        .gains
        .pending
        .clone()
        .expect("asked at the release");
    assert!(pending.gains.z.k1 < 50.0, "{}", pending.gains.z.k1);
    assert!(h.state().gains.draft.is_none());
}

#[test]
fn emergency_land_and_hover_keep_their_place_whatever_the_flight_does() {
    let mut h = harness(app());
    let rects =
        |h: &Harness<'_, App>| ["EMERGENCY", "Land", "Hover now"].map(|l| h.get_by_label(l).rect());
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Idle)
    });
    let landed = rects(&h);
    take_off(&mut h);
    assert_eq!(rects(&h), landed, "flying");
    h.get_by_label("Start mission").click();
    h.step();
    wait_for(&mut h, "the mission", Duration::from_secs(5), |a| {
        matches!(phase(a), Some(Phase::Mission(_)))
    });
    for _ in 0..10 {
        h.step();
    }
    assert_eq!(rects(&h), landed, "in the mission, its clock running");
    h.key_down(egui::Key::W);
    wait_for(&mut h, "manual", Duration::from_secs(2), |a| {
        a.snapshot.as_ref().is_some_and(|s| s.manual)
    });
    h.step();
    assert!(h.query_by_label("MANUAL").is_some());
    assert_eq!(rects(&h), landed, "manual");
    assert!(
        h.query_by_label_contains("paused · ").is_some(),
        "the mission clock says paused"
    );
    h.key_up(egui::Key::W);
    h.get_by_label("EMERGENCY").click();
    h.step();
    wait_for(&mut h, "the banner", Duration::from_secs(5), |a| {
        !a.controls.banners.is_empty()
    });
    h.step();
    assert!(h.query_by_label_contains("EMERGENCY  (since").is_some());
    assert_eq!(rects(&h), landed, "with a banner");
}

#[test]
fn loading_a_mission_over_unsaved_edits_asks_first() {
    let dir = common::scratch("window-load-over-edits");
    let path = dir.join("two.toml");
    std::fs::write(
        &path,
        "name = \"two\"\n[[segment]]\nkind = \"takeoff\"\naltitude_m = 1.0\n\n[[segment]]\nkind = \"waypoints\"\ntransition_s = 2.0\npoints = [ { x = 0.0, z = 1.0, hold_s = 5.0 }, { x = 1.0, z = 1.5, hold_s = 5.0 } ]\n\n[[segment]]\nkind = \"land\"\n",
    )
    .unwrap();
    let mut h = harness(crate::ui::app_at(&path, 1.0));
    h.step();
    // No edits: Load just loads.
    h.get_by_label("Load mission").click();
    h.step();
    assert!(!h.state().mission.confirm_load);
    // An edit, then Load: asked, and "Keep editing" keeps the edit.
    h.state_mut().mission.editor.checkpoint();
    h.state_mut().mission.editor.move_to(1, 2.0, 1.25);
    h.step();
    h.get_by_label("Load mission").click();
    h.step();
    assert!(h.state().mission.confirm_load);
    assert!(
        h.query_by_label_contains("edits that are not saved")
            .is_some()
    );
    h.get_by_label("Keep editing").click();
    h.step();
    assert_eq!(h.state().mission.editor.draft.waypoints[1].x, 2.0);
    // Asked again and confirmed: the file's draft, and Undo brings the edit back.
    h.get_by_label("Load mission").click();
    h.step();
    h.get_by_label("Load, discarding the edits").click();
    h.step();
    assert_eq!(h.state().mission.editor.draft.waypoints[1].x, 1.0);
    // One frame for the panel to settle after the load's message.
    h.step();
    h.get_by_label("Undo").click();
    h.step();
    assert_eq!(h.state().mission.editor.draft.waypoints[1].x, 2.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_window_recording_holds_the_whole_flight_and_go_here_flies_where_the_operator_confirms() {
    let dir = common::scratch("window-whole-flight");
    // The emulator at 4x: the hover mission's take-off, a go-here and the landing in a few seconds.
    let mut h = harness(app_with("hover.toml", 4.0));
    h.state_mut().recording.path = dir.join("whole.rrd").display().to_string();
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        a.snapshot.as_ref().is_some_and(|s| s.connection.is_some())
    });
    h.get_by_label("Start recording").click();
    h.step();
    wait_for(&mut h, "the recording", Duration::from_secs(5), |a| {
        a.snapshot.as_ref().is_some_and(|s| s.recording.is_some())
    });
    // On the ground the canvas offers no go-here: a right-click opens nothing.
    let rect = h.state().canvas.rect.expect("the canvas was drawn");
    let view = h.state().canvas.view;
    assert!(!h.state().canvas.can_go_here);
    take_off(&mut h);
    assert!(h.state().canvas.can_go_here);
    // A right-click at (1, 1.5) opens the menu naming the point; "Go here" sends the drone there.
    let p = view.to_screen(rect, 1.0, 1.5);
    h.hover_at(p);
    h.step();
    h.event(egui::Event::PointerButton {
        pos: p,
        button: egui::PointerButton::Secondary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    h.event(egui::Event::PointerButton {
        pos: p,
        button: egui::PointerButton::Secondary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.step();
    h.step();
    assert!(
        h.query_by_label_contains("x 1.00 m, y 0.00 m, z 1.5 m")
            .is_some(),
        "the menu names the point"
    );
    h.get_by_label("Go here").click();
    h.step();
    wait_for(&mut h, "the go-here event", Duration::from_secs(5), |a| {
        a.log.contains("go here: to x 1.00 m, y 0.00 m, z 1.50 m")
    });
    wait_for(&mut h, "the point held", Duration::from_secs(20), |a| {
        a.snapshot.as_ref().is_some_and(|s| {
            s.phase == Phase::Holding && (s.estimate[0] - 1.0).hypot(s.estimate[1] - 1.5) < 0.1
        })
    });
    h.get_by_label("Land").click();
    h.step();
    wait_for(&mut h, "landed", Duration::from_secs(20), |a| {
        phase(a) == Some(Phase::Idle)
    });
    h.get_by_label("Stop recording").click();
    h.step();
    wait_for(&mut h, "the recording's end", Duration::from_secs(5), |a| {
        a.snapshot.as_ref().is_some_and(|s| s.recording.is_none())
    });
    // The recording holds the whole flight on the link's timeline: the pose from before the take-off to
    // after the landing (the packets around the control ticks), and it verifies against its digest.
    let rec = pvtol_station::readback::read(&dir.join("whole.rrd")).unwrap();
    let ticks = &rec.temporal["pose/x"];
    let whole = &rec.link["pose/z"];
    let (first_tick, last_tick) = (ticks.t_ns[0], *ticks.t_ns.last().unwrap());
    let before = whole.t_ns.iter().filter(|&&t| t < first_tick).count();
    let after = whole.t_ns.iter().filter(|&&t| t > last_tick).count();
    assert!(
        before > 10 && after > 10,
        "{before} packets before the first tick, {after} after the last"
    );
    let z_max = whole.values.iter().copied().fold(0.0f64, f64::max);
    let z_last = *whole.values.last().unwrap();
    assert!(
        z_max > 1.3 && z_last < 0.2,
        "z up to {z_max}, last {z_last}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_emulated_battery_is_changed_from_the_window_on_the_ground_without_reconnecting() {
    let emulator = pvtol_station::sim::ardrone::EmulatorConfig {
        battery_start_percent: 35.0,
        ..Default::default()
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/ellipse.toml");
    let mut h = harness(crate::ui::app_on(&path, 1.0, emulator));
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        phase(a) == Some(Phase::Idle)
            && a.snapshot.as_ref().and_then(|s| s.battery_percent) == Some(35.0)
    });
    crate::ui::click_in_view(&mut h, "Change the battery now");
    wait_for(&mut h, "the new battery", Duration::from_secs(3), |a| {
        a.snapshot.as_ref().and_then(|s| s.battery_percent) == Some(100.0)
            && a.log.contains("emulator: battery changed, 100 % full")
    });
}
