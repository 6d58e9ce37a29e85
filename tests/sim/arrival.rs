//! Waypoints that advance on arrival: a set-point is done when the drone has stayed within the acceptance
//! radius for its hold time, or times out (then the next follows, or the mission ends).

use crate::common;

use pvtol_station::control::default_gains;
use pvtol_station::files::Source;
use pvtol_station::mission::Mission;
use pvtol_station::record::TickRecord;
use pvtol_station::runner::{self, LinkOptions};

fn mission(text: &str) -> Mission {
    Mission::from_source(&Source::from_text("arrival.toml", text)).unwrap()
}

fn fly_ideal(m: &Mission) -> (runner::FlyReport, Vec<TickRecord>) {
    let mut ticks = Vec::new();
    let r = runner::fly_ideal(
        m,
        default_gains(),
        &runner::IdealOptions::from_source("test"),
        None,
        &mut ticks,
    )
    .unwrap();
    (r, ticks)
}

#[test]
fn each_set_point_ends_when_the_drone_has_held_it_within_the_radius() {
    let m = common::mission("positioning-arrival.toml");
    let (report, ticks) = fly_ideal(&m);
    let reached: Vec<_> = report
        .events
        .iter()
        .filter(|e| e.event == "waypoint_reached")
        .collect();
    assert_eq!(reached.len(), 6, "{:?}", report.events);
    let points = &m.waypoints;
    for (k, e) in reached.iter().enumerate() {
        assert!(
            e.text.starts_with(&format!("set-point {} reached", k + 1)),
            "{}",
            e.text
        );
        // The 2 s before the event: every tick within 5 cm of that point.
        let (px, pz) = points[k];
        let window: Vec<&TickRecord> = ticks
            .iter()
            .filter(|r| r.t_s() > e.t_s - 2.0 + 1e-9 && r.t_s() <= e.t_s + 1e-9)
            .collect();
        assert!(
            window.len() >= 399,
            "{} ticks before {}",
            window.len(),
            e.t_s
        );
        for r in window {
            let d = (r.state[0] - px).hypot(r.state[1] - pz);
            assert!(d <= 0.05, "point {} at {}: {d} m", k + 1, r.t_s());
        }
        // And the reference moved on right after it.
        if k + 1 < points.len() {
            let next = ticks.iter().find(|r| r.t_s() > e.t_s + 1e-9).unwrap();
            assert_eq!((next.reference.x, next.reference.z), points[k + 1]);
        }
    }
    // Done when the last point is held: well before the 120 s of the clocked mission.
    let end = report.summary.mission_time_s;
    assert!((end - reached[5].t_s).abs() < 0.01 && end < 70.0, "{end} s");
}

const UNREACHABLE: &str = r#"
name = "a point too far for its time-out"
[[segment]]
kind = "waypoints"
advance = "on_arrival"
acceptance_radius_m = 0.05
on_timeout = "ON_TIMEOUT"
points = [
  { x = 3.0, z = 1.0, hold_s = 1.0, timeout_s = 0.5 },
  { x = 0.0, z = 1.0, hold_s = 1.0, timeout_s = 20.0 },
]
[start]
x = 0.0
z = 1.0
"#;

#[test]
fn a_set_point_not_reached_in_time_is_an_event_and_the_next_follows() {
    let m = mission(&UNREACHABLE.replace("ON_TIMEOUT", "next"));
    let (report, ticks) = fly_ideal(&m);
    let kinds: Vec<&str> = report.events.iter().map(|e| e.event).collect();
    assert_eq!(
        kinds,
        ["waypoint_timed_out", "waypoint_reached"],
        "{:?}",
        report.events
    );
    let timeout = &report.events[0];
    assert!(
        (timeout.t_s - 0.5).abs() < 0.006
            && timeout.level.as_str() == "WARN"
            && timeout
                .text
                .contains("set-point 1 not reached within 0.5 s: on to the next"),
        "{timeout:?}"
    );
    // The second point (where the drone started) is then the target: the drone comes back from its
    // excursion towards the first and holds it for 1 s, well within its 20 s.
    let second = report.events[1].t_s - timeout.t_s;
    assert!((1.0..20.0).contains(&second), "{:?}", report.events);
    assert_eq!(
        ticks.last().map(|r| (r.reference.x, r.reference.z)),
        Some((0.0, 1.0))
    );
}

#[test]
fn a_set_point_not_reached_in_time_can_abort_the_mission() {
    let m = mission(&UNREACHABLE.replace("ON_TIMEOUT", "abort"));
    let (report, _) = fly_ideal(&m);
    assert_eq!(report.events.len(), 1, "{:?}", report.events);
    assert!(
        report.events[0]
            .text
            .contains("the mission ends (on_timeout = \"abort\")")
    );
    assert!(
        report.summary.mission_time_s <= 0.51,
        "{}",
        report.summary.mission_time_s
    );
    // A bad value names its key.
    let e = Mission::from_source(&Source::from_text(
        "arrival.toml",
        UNREACHABLE.replace("ON_TIMEOUT", "wait"),
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("on_timeout: expected \"next\" or \"abort\", got \"wait\""),
        "{e}"
    );
}

#[test]
fn the_emulated_drone_flies_the_arrival_mission_through_the_link() {
    let m = common::mission("positioning-arrival.toml");
    let report = runner::fly_link(&m, default_gains(), &LinkOptions::default(), None).unwrap();
    let reached = report
        .events
        .iter()
        .filter(|e| e.event == "waypoint_reached")
        .count();
    assert_eq!(reached, 6, "{:?}", report.events);
    let complete = report
        .events
        .iter()
        .position(|e| e.event == "mission_complete")
        .unwrap();
    assert_eq!(report.events[complete - 1].event, "waypoint_reached");
    assert!(
        report.summary.mission_time_s < 110.0,
        "{}",
        report.summary.mission_time_s
    );
}
