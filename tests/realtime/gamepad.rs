//! The gamepad in the window: gilrs's own events put on its queue (no device is attached here), read by the
//! window as a pad's would be.

use std::time::Duration;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use gilrs::{Axis, Button, Event, EventType};
use pvtol_station::app::App;
use pvtol_station::app::gamepad::GamepadMapping;
use pvtol_station::link::at::Pcmd;
use pvtol_station::link::flight::Phase;

use crate::ui::{app_with, click_in_view, harness, take_off_and_start, wait_for};

/// A pad's id and an event code as gilrs gives them: only gilrs makes them, and its serde form is the way to
/// one with no device attached.
fn id() -> gilrs::GamepadId {
    serde_json::from_value(serde_json::json!(0)).unwrap()
}

fn event(e: EventType) -> Event {
    Event::new(id(), e)
}

fn code() -> gilrs::ev::Code {
    serde_json::from_value(serde_json::json!({"kind": 3, "code": 4})).unwrap()
}

fn put(h: &mut Harness<'_, App>, e: EventType) {
    h.state_mut().gamepad.input.insert(event(e));
    h.step();
}

fn pcmd(a: &App) -> Option<Pcmd> {
    a.snapshot.as_ref().map(|s| s.pcmd)
}

#[test]
fn a_gamepad_flies_by_hand_its_dead_zone_holds_unplugged_it_hovers_and_its_button_lands() {
    let mut h = harness(app_with("ellipse.toml", 1.0));
    take_off_and_start(&mut h);
    put(&mut h, EventType::Connected);
    wait_for(&mut h, "the pad attached", Duration::from_secs(2), |a| {
        a.log.contains("gamepad attached: gamepad")
    });
    // A stick resting within the dead zone (0.1) takes nothing.
    put(
        &mut h,
        EventType::AxisChanged(Axis::RightStickY, 0.08, code()),
    );
    for _ in 0..20 {
        h.step();
        std::thread::sleep(Duration::from_millis(10));
    }
    let s = h.state().snapshot.as_ref().unwrap();
    assert!(
        !s.manual && matches!(s.phase, Phase::Mission(_)),
        "{:?}",
        s.phase
    );
    // Right stick full up: pitch forward at the manual authority (30 % of the limit); the mission pauses.
    put(
        &mut h,
        EventType::AxisChanged(Axis::RightStickY, 1.0, code()),
    );
    wait_for(&mut h, "the stick's command", Duration::from_secs(2), |a| {
        pcmd(a).is_some_and(|p| p.flag != 0 && (f64::from(p.pitch) + 0.3).abs() < 1e-6)
    });
    assert!(h.state().snapshot.as_ref().unwrap().manual);
    assert!(h.query_by_label("MANUAL").is_some());
    // Left stick half left too: yaw at (0.5 - 0.1) / 0.9 of the authority, the pitch kept.
    put(
        &mut h,
        EventType::AxisChanged(Axis::LeftStickX, -0.5, code()),
    );
    wait_for(&mut h, "the yaw", Duration::from_secs(2), |a| {
        pcmd(a).is_some_and(|p| {
            (f64::from(p.yaw) + 0.13).abs() < 1e-6 && (f64::from(p.pitch) + 0.3).abs() < 1e-6
        })
    });
    // The pad unplugged with its sticks out: the drone hovers, and the log says why.
    put(&mut h, EventType::Disconnected);
    wait_for(&mut h, "hover", Duration::from_secs(2), |a| {
        pcmd(a) == Some(Pcmd::HOVER)
    });
    wait_for(&mut h, "the unplug's line", Duration::from_secs(2), |a| {
        a.log
            .contains("gamepad unplugged: gamepad: its sticks no longer command, the drone hovers")
    });
    assert!(
        h.state().snapshot.as_ref().unwrap().manual,
        "still by hand, hovering"
    );
    // Attached again: its land button (East) lands.
    put(&mut h, EventType::Connected);
    put(&mut h, EventType::ButtonPressed(Button::East, code()));
    wait_for(&mut h, "the landing", Duration::from_secs(3), |a| {
        a.log.contains("gamepad: Land pressed")
            && a.snapshot
                .as_ref()
                .is_some_and(|s| matches!(s.phase, Phase::Landing { .. }))
    });
}

#[test]
fn the_mapping_is_edited_in_the_window_used_at_once_and_saved() {
    let mut h = harness(app_with("ellipse.toml", 1.0));
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("pad.toml");
    h.state_mut().gamepad.path = file.display().to_string();
    click_in_view(&mut h, "Gamepad mapping");
    // Two commands on one axis: refused where it is edited, the last valid mapping kept.
    h.state_mut().gamepad.draft.axes.yaw.axis = Axis::RightStickX;
    h.step();
    h.step();
    assert!(
        h.query_by_label_contains("roll and yaw are both on RightStickX")
            .is_some(),
        "the error is shown"
    );
    assert_eq!(h.state().gamepad.active, GamepadMapping::default());
    click_in_view(&mut h, "Save mapping");
    assert!(!file.exists(), "an invalid mapping is not saved");
    // Mended; then roll's sign turned round by its box in the window: used at once.
    h.state_mut().gamepad.draft.axes.yaw.axis = Axis::LeftStickX;
    h.step();
    click_in_view(&mut h, "invert roll");
    h.step();
    assert!(h.state().gamepad.active.axes.roll.invert);
    h.state_mut().gamepad.input.insert(Event::new(
        id(),
        EventType::AxisChanged(Axis::RightStickX, 1.0, code()),
    ));
    h.step();
    assert_eq!(
        h.state().gamepad.command(1.0).roll,
        -1.0,
        "the stick right rolls left now"
    );
    click_in_view(&mut h, "Save mapping");
    let back = GamepadMapping::load(&file).unwrap();
    assert_eq!(back, h.state().gamepad.draft);
    assert!(h.query_by_label_contains("saved ").is_some());
}
