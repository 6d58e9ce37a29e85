//! Along a constant-reference step on the ideal model, V1 and V3 of eq. 5 never increase beyond
//! integration tolerance, and their derivatives along the actual motion are <= 0.

use pvtol_station::control::default_gains;
use pvtol_station::files::Source;
use pvtol_station::mission::Mission;
use pvtol_station::model::State;
use pvtol_station::sim::ideal::IdealFlight;

#[test]
fn v1_and_v3_decrease_through_an_altitude_step_with_pitch_settling() {
    // z from 0.5 m to 2 m, x held; the vehicle starts pitched 0.15 rad so the pitch loop settles too.
    let src = Source::from_text(
        "step.toml",
        "[start]\nx = 0.0\nz = 0.5\n\n[[segment]]\nkind = \"hover\"\nx = 0.0\nz = 2.0\nduration_s = 15.0\n",
    );
    let m = Mission::from_source(&src).unwrap();
    let mut flight = IdealFlight::with_state(
        &m,
        default_gains(),
        State::new(0.0, 0.5, 0.15, 0.0, 0.0, 0.0),
    );
    let mut prev: Option<(f64, f64)> = None;
    let mut ticks = 0;
    let (mut v1_0, mut v3_0) = (0.0, 0.0);
    let mut worst_rise: f64 = 0.0;
    while let Some(r) = flight.step() {
        let l = r.lyapunov;
        assert!(
            !r.control.thrust_bound_active && !r.rotor_bound_active,
            "a bound was active at {} s",
            r.t_s()
        );
        assert!(
            l.v_z_dot <= 1e-12,
            "dV1/dt = {} > 0 at {} s",
            l.v_z_dot,
            r.t_s()
        );
        assert!(
            l.v_theta_dot <= 1e-12,
            "dV3/dt = {} > 0 at {} s",
            l.v_theta_dot,
            r.t_s()
        );
        match prev {
            None => (v1_0, v3_0) = (l.v_z, l.v_theta),
            Some((v1, v3)) => {
                // Between ticks the input is held (zero-order hold), so V may rise by O(dt^2).
                let tol = 1e-5;
                assert!(
                    l.v_z <= v1 + tol * v1_0,
                    "V1 rose from {v1} to {} at {} s",
                    l.v_z,
                    r.t_s()
                );
                assert!(
                    l.v_theta <= v3 + tol * v3_0,
                    "V3 rose from {v3} to {} at {} s",
                    l.v_theta,
                    r.t_s()
                );
                worst_rise = worst_rise.max(l.v_z - v1).max(l.v_theta - v3);
            }
        }
        prev = Some((l.v_z, l.v_theta));
        ticks += 1;
    }
    assert_eq!(ticks, 3001);
    let (v1, v3) = prev.unwrap();
    assert!(v1_0 > 1.0 && v1 < 1e-4 * v1_0, "V1 from {v1_0} to {v1}");
    assert!(v3_0 > 1e-3 && v3 < 1e-6, "V3 from {v3_0} to {v3}");
    eprintln!("V1 {v1_0} -> {v1}, V3 {v3_0} -> {v3}, largest rise between ticks {worst_rise:e}");
}
