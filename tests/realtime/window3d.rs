//! The window flies the 3-D square on the emulated AR.Drone from take-off to landing: the mission
//! clock shows the supervisor's mode, and the flight aligns once per leg and reaches every corner.

use crate::ui::{app_on, harness, take_off_and_start};

use std::path::Path;
use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable;
use pvtol_station::guidance::Mode;
use pvtol_station::sim::ardrone::EmulatorConfig;

#[test]
fn the_window_flies_square3d_from_take_off_to_landing_in_align_and_translate() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/square3d.toml");
    // 16 times real time: the 78 s square in about 5 s of wall time.
    let app = app_on(&path, 16.0, EmulatorConfig::default());
    let mut h = harness(app);
    take_off_and_start(&mut h);
    let (mut align_legs, mut translated) = (std::collections::BTreeSet::new(), false);
    let (mut clock_align, mut clock_translate) = (false, false);
    let landed = |h: &egui_kittest::Harness<'_, pvtol_station::app::App>| {
        let lines = &h.state().log.lines;
        let done = lines
            .iter()
            .position(|l| l.text.contains("mission complete"));
        done.is_some_and(|i| lines.iter().skip(i).any(|l| l.text == "landed"))
    };
    let start = Instant::now();
    let mut frame = 0u64;
    while !landed(&h) {
        frame += 1;
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the square did not end"
        );
        h.step();
        if let Some(t) = h.state().snapshot.as_ref().and_then(|s| s.tick) {
            match t.record.mode {
                Mode::Align => {
                    align_legs.insert(t.record.leg);
                }
                Mode::Translate => translated = true,
            }
        }
        // The mission clock says the mode (a label ending "· ALIGN" or "· TRANSLATE"), looked for every
        // fifth frame (a query walks the whole accessibility tree).
        if frame.is_multiple_of(5) {
            clock_align |= h.query_by_label_contains("· ALIGN").is_some();
            clock_translate |= h.query_by_label_contains("· TRANSLATE").is_some();
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(translated && clock_align && clock_translate);
    assert_eq!(
        align_legs.len(),
        4,
        "one alignment per leg with a turn: {align_legs:?}"
    );
    let texts: Vec<&str> = h
        .state()
        .log
        .lines
        .iter()
        .map(|l| l.text.as_str())
        .collect();
    for k in 1..=5 {
        let reached = format!("set-point {k} reached");
        assert!(texts.iter().any(|t| t.contains(&reached)), "{texts:?}");
    }
    assert_eq!(
        texts
            .iter()
            .filter(|t| t.contains("ALIGN -> TRANSLATE"))
            .count(),
        4,
        "{texts:?}"
    );
}

#[test]
fn the_gains_panel_edits_the_3d_loops_and_the_controller_flies_the_edit() {
    use crate::ui::wait_for;
    use pvtol_station::control::heading;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/square3d.toml");
    let m = pvtol_station::mission::Mission::load(&path).unwrap();
    let mut h = harness(app_on(&path, 1.0, EmulatorConfig::default()));
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        a.snapshot.as_ref().is_some_and(|s| s.connection.is_some())
    });
    h.step();
    // The panel shows the 3-D loops the flight flies: designed for the mission's control_yaw.
    let designed = heading::gains_for_mission(&m, &pvtol_station::control::default_gains());
    assert_eq!(h.state().gains.gains.heading(), Some(designed));
    assert!(
        h.query_by_label("Kp1 + Kp3 <= B_psi: 8.7250 vs 8.7250")
            .is_some()
    );
    // Below the XZ loops: scrolled to first.
    h.get_by_label("Kp2").scroll_to_me();
    for _ in 0..5 {
        h.step();
    }
    crate::ui::type_into(&mut h, "Kp2", "8");
    let edited = h.state().gains.gains;
    assert_eq!(
        edited.psi.map(|g| g.k2),
        Some(8.0),
        "{:?}",
        h.state().gains.message
    );
    wait_for(
        &mut h,
        "the loop's controller",
        Duration::from_secs(5),
        |a| {
            a.snapshot
                .as_ref()
                .is_some_and(|s| s.gains.heading() == edited.heading())
        },
    );
    // The linear-zone damping condition of the yaw loop no longer holds, and the panel says so with both
    // sides.
    let hd = heading::HeadingDesignInputs::for_control_yaw(m.drone.control_yaw);
    let broken = heading::check_heading(
        &edited.heading().unwrap(),
        &m.params,
        &hd,
        m.control.theta_max_rad(),
    )
    .into_iter()
    .find(|c| !c.holds())
    .expect("Kp2 = 8 breaks the design's damping");
    assert_eq!(broken.text, "Kp3^2 / Kp4 = (Kp1^2 / Kp2)^2 / 4");
    let line = format!("{}: {:.4} vs {:.4}", broken.text, broken.lhs, broken.rhs);
    assert!(h.query_by_label(&line).is_some(), "{line}");
}

#[test]
fn the_top_view_moves_a_waypoint_in_x_and_y_and_the_side_view_in_z_in_the_plane_of_its_leg() {
    use crate::ui::wait_for;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/square3d.toml");
    let mut h = harness(app_on(&path, 1.0, EmulatorConfig::default()));
    wait_for(&mut h, "the top view", Duration::from_secs(10), |a| {
        a.top_view.waypoints_on_screen.len() == 5
    });
    h.step();
    // Drag corner 2, (3, 0), a third of the way to corner 3, (3, 3): to (3, 1).
    let on = h.state().top_view.waypoints_on_screen.clone();
    let (from, to) = (on[1], on[1] + (on[2] - on[1]) / 3.0);
    crate::ui::drag(&mut h, from, to);
    let w = h.state().mission.editor.draft.waypoints[1];
    assert_eq!(h.state().mission.editor.selected, Some(1));
    assert!(
        (w.x - 3.0).abs() < 0.06 && (w.y - 1.0).abs() < 0.06 && w.z == 1.5,
        "dragged to {w:?}"
    );
    // The file as it would be saved: the point's y changed in place, its other fields as written.
    let text = h.state().mission.editor.draft.to_file_text().unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("z = 1.5") && l.contains("x = 3.0"))
        .unwrap_or_else(|| panic!("no corner 2 in:\n{text}"));
    assert!(
        line.contains("timeout_s = 20.0") && !line.contains("y = 0.0"),
        "{line}"
    );
    // The side view shows the vertical plane of the leg being edited: corner 1, (0, 0), to corner 2, now
    // (3, 1), at atan2(1, 3) = 18.4 deg, not the XZ projection.
    h.step();
    let plane = h.state().canvas.plane;
    let leg = (w.y).atan2(w.x);
    assert!(
        plane.leg_to == Some(1) && (plane.heading_rad - leg).abs() < 1e-9,
        "{plane:?} for the leg at {:.1} deg",
        leg.to_degrees()
    );
    // It moves the point in z only: x and y stay where the top view put them.
    let rect = h.state().canvas.rect.expect("the canvas was drawn");
    let view = h.state().canvas.view;
    let across = plane.s(w.x, w.y);
    let (a, b) = (
        view.to_screen(rect, across, w.z),
        view.to_screen(rect, across + 1.0, w.z + 0.5),
    );
    crate::ui::drag(&mut h, a, b);
    let moved = h.state().mission.editor.draft.waypoints[1];
    assert!(
        moved.x == w.x && moved.y == w.y && (moved.z - 2.0).abs() < 0.06,
        "{moved:?}"
    );
    // One undo step per drag.
    h.state_mut().mission.editor.undo();
    assert_eq!(h.state().mission.editor.draft.waypoints[1], w);
    // A click on an empty spot of the side view adds a point there, on the line of the leg shown: 0.8 m
    // beyond corner 2 at 1.2 m.
    h.step();
    let at = view.to_screen(rect, across + 0.8, 1.2);
    h.hover_at(at);
    h.drag_at(at);
    h.step();
    h.drop_at(at);
    h.step();
    let points = &h.state().mission.editor.draft.waypoints;
    assert_eq!(points.len(), 6, "{points:?}");
    let added = points[5];
    let off_line = (added.x * w.y - added.y * w.x) / w.x.hypot(w.y);
    let along = (added.x * w.x + added.y * w.y) / w.x.hypot(w.y);
    assert!(
        off_line.abs() < 0.02
            && (along - across - 0.8).abs() < 0.06
            && (added.z - 1.2).abs() < 0.06,
        "{added:?}: {off_line:.3} m off the leg's line, {along:.2} m along it"
    );
}

/// Loads `path` in the mission panel and flies it next ("Use this mission", on the ground), waiting until
/// the flight loop reports it.
fn use_mission(h: &mut egui_kittest::Harness<'_, pvtol_station::app::App>, path: &Path) {
    let name = pvtol_station::mission::Mission::load(path).unwrap().name;
    h.state_mut().mission.path = path.display().to_string();
    h.step();
    h.get_by_label("Load mission").click();
    h.step();
    crate::ui::click_in_view(h, "Use this mission");
    crate::ui::wait_for(h, "the mission", Duration::from_secs(5), |a| {
        a.snapshot.as_ref().is_some_and(|s| s.mission_name == name)
    });
    for _ in 0..3 {
        h.step();
    }
}

#[test]
fn a_planar_mission_after_a_3d_one_drops_the_designed_3d_loops_from_the_panel_but_keeps_an_edit() {
    use crate::ui::wait_for;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions");
    let (square, planar) = (dir.join("square3d.toml"), dir.join("positioning.toml"));
    let mut h = harness(app_on(&square, 1.0, EmulatorConfig::default()));
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        a.snapshot.as_ref().is_some_and(|s| s.connection.is_some())
    });
    h.step();
    assert!(h.state().gains.gains.heading().is_some());
    assert!(h.query_by_label("[y]").is_some(), "the 3-D loops are shown");
    // A planar mission: the loops the panel designed for square3d's drone are not the set in force any more.
    use_mission(&mut h, &planar);
    assert_eq!(h.state().gains.gains.heading(), None);
    assert_eq!(h.state().gains.saved.heading(), None);
    assert!(
        h.query_by_label("[y]").is_none(),
        "3-D rows on a planar mission"
    );
    // Back on square3d they are designed again; an edit of one is the operator's, and stays.
    use_mission(&mut h, &square);
    assert!(h.query_by_label("[y]").is_some());
    h.get_by_label("Kp2").scroll_to_me();
    for _ in 0..5 {
        h.step();
    }
    crate::ui::type_into(&mut h, "Kp2", "8");
    assert_eq!(h.state().gains.gains.psi.map(|g| g.k2), Some(8.0));
    use_mission(&mut h, &planar);
    assert_eq!(h.state().gains.gains.psi.map(|g| g.k2), Some(8.0));
    assert!(
        h.query_by_label("[y]").is_some(),
        "the edited 3-D loops are shown"
    );
}

#[test]
fn the_window_flies_square3d_under_the_full_state_law_chosen_on_the_ground() {
    use crate::ui::{click_in_view, wait_for};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/square3d.toml");
    let mut h = harness(app_on(&path, 16.0, EmulatorConfig::default()));
    wait_for(&mut h, "the link", Duration::from_secs(10), |a| {
        a.snapshot.as_ref().is_some_and(|s| s.connection.is_some())
    });
    click_in_view(&mut h, "full-state");
    wait_for(&mut h, "the law", Duration::from_secs(5), |a| {
        a.snapshot
            .as_ref()
            .is_some_and(|s| s.mission.control.law == pvtol_station::params::ControlLaw::FullState)
            && a.log
                .lines
                .iter()
                .any(|l| l.text == "control law: full-state")
    });
    // The gains in force were the switch's shipped set, unedited: they become the full-state law's own
    // design for the vehicle, in the panel and in the loop, and the panel checks the law's conditions.
    let mut m = pvtol_station::mission::Mission::load(&path).unwrap();
    m.control.law = pvtol_station::params::ControlLaw::FullState;
    let designed = pvtol_station::runner::default_gains_for_law(&m);
    wait_for(&mut h, "the law's gains", Duration::from_secs(5), |a| {
        a.gains.gains == designed && a.snapshot.as_ref().is_some_and(|s| s.gains == designed)
    });
    assert!(
        h.state()
            .gains
            .conditions
            .iter()
            .any(|c| c.text == "|eta_h|max <= B_h" && c.holds()),
        "{:?}",
        h.state().gains.conditions
    );
    take_off_and_start(&mut h);
    // In the air the law is not changed: refused, and said why.
    click_in_view(&mut h, "switching");
    wait_for(&mut h, "the refusal", Duration::from_secs(5), |a| {
        a.log.lines.iter().any(|l| {
            l.text
                .contains("refused: the switching law: the drone is in the air")
        })
    });
    // Every tick flies TRANSLATE (no stop to turn), and the mission completes on its 60 s timeline.
    let start = Instant::now();
    let mut aligned = false;
    while !h
        .state()
        .log
        .lines
        .iter()
        .any(|l| l.text.contains("mission complete"))
    {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the square did not end"
        );
        h.step();
        if let Some(t) = h.state().snapshot.as_ref().and_then(|s| s.tick) {
            aligned |= t.record.mode == Mode::Align;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(!aligned, "the full-state law never aligns");
    assert!(h.query_by_label("full-state").is_some());
}
