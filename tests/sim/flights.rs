//! Flights of the shipped missions on the ideal model with the default gains.

use crate::common;
use common::*;

use pvtol_station::control::default_gains;
use pvtol_station::metrics::MetricsAccumulator;
use pvtol_station::mission::Mission;
use pvtol_station::model;
use pvtol_station::record::{FlightObserver, TickRecord};
use pvtol_station::sim::ideal::IdealFlight;

#[derive(Default)]
struct Log(Vec<TickRecord>);

impl FlightObserver for Log {
    fn tick(&mut self, r: &TickRecord) {
        self.0.push(*r);
    }
}

fn fly(m: &Mission) -> Vec<TickRecord> {
    let mut log = Log::default();
    IdealFlight::new(m, default_gains()).run(&mut log);
    log.0
}

fn position_error(r: &TickRecord) -> f64 {
    (r.reference.x - r.state[model::X]).hypot(r.reference.z - r.state[model::Z])
}

#[test]
fn ellipse_rms_error_after_settling_is_below_one_centimetre() {
    let m = mission("ellipse.toml");
    let mut acc = MetricsAccumulator::new(m.settle_time_s);
    IdealFlight::new(&m, default_gains()).run(&mut acc);
    let s = acc.summary();
    assert_eq!(s.ticks, 24_001, "120 s at 200 Hz, both ends included");
    assert!(
        s.rms_position_error_m < 0.01,
        "RMS after 5 s = {} m",
        s.rms_position_error_m
    );
    // Bounded everywhere, within the design's envelope.
    assert!(s.max_abs_theta_deg < 12.0, "{}", s.max_abs_theta_deg);
    assert!(s.max_u_n < pvtol_station::params::PhysicalParams::default().u_max_n());
}

#[test]
fn positioning_reaches_every_setpoint_before_the_next_one() {
    let m = mission("positioning.toml");
    let ticks = fly(&m);
    let windows = m.setpoint_windows();
    assert_eq!(windows.len(), 6, "the paper's six set-points");
    for (t0, t1, x, z) in windows {
        // The last tick before the next set-point arrives.
        let last = ticks
            .iter()
            .rev()
            .find(|r| r.t_s() < t1 - 1e-9 && r.t_s() >= t0)
            .unwrap();
        let err = (x - last.state[model::X]).hypot(z - last.state[model::Z]);
        assert!(
            err < 0.05,
            "set-point ({x}, {z}) held from {t0} s: error {err} m at {} s",
            last.t_s()
        );
    }
}

#[test]
fn hover_lands_within_five_centimetres_of_its_landing_point() {
    let m = mission("hover.toml");
    let ticks = fly(&m);
    let last = ticks.last().unwrap();
    let (x, z) = *m.waypoints.last().unwrap();
    assert_eq!((x, z), (0.0, 0.0));
    let err = (x - last.state[model::X]).hypot(z - last.state[model::Z]);
    assert!(err < 0.05, "ended {err} m from the landing point");
    // It did fly: the hold was at 1 m.
    let peak = ticks.iter().map(|r| r.state[model::Z]).fold(0.0, f64::max);
    assert!((peak - 1.0).abs() < 0.05, "peak altitude {peak}");
    assert!(ticks.iter().all(|r| position_error(r) < 0.05));
}
