//! The paper's control laws as small functions, each one equation, composed by [`super::Controller`]: the
//! tanh loop of eqs. 8 and 13, the horizontal law of eq. 18 with its desired tilt, and the conversion of the
//! vertical law into thrust (eq. 7). A 3-D flight applies the same loops per axis.

use super::gains::LoopGains;

/// The tanh loop of eqs. 8 and 13: `ff + K1 tanh(K1/K2 edot) + K3 tanh(K3/K4 e)` for the error `e` (desired
/// minus actual), its rate `edot` and the reference's acceleration `ff`.
pub fn tanh_loop(ff: f64, g: &LoopGains, e: f64, edot: f64) -> f64 {
    ff + g.k1 * (g.k1 / g.k2 * edot).tanh() + g.k3 * (g.k3 / g.k4 * e).tanh() // eqs. 8, 13
}

/// The horizontal law of eq. 18: `eta_x = ff + K1 tanh(K2 edot) + K3 tanh(K2 edot + K4 e)`.
pub fn horizontal_law(ff: f64, g: &LoopGains, e: f64, edot: f64) -> f64 {
    ff + g.k1 * (g.k2 * edot).tanh() + g.k3 * (g.k2 * edot + g.k4 * e).tanh() // eq. 18
}

/// The desired tilt of eq. 18, `atan(eta_h / (eta_z + g))`, bounded to `+-tilt_max_rad`: the tilt and whether
/// the bound was active. The denominator is floored at 0.1 g, so that the tilt keeps its sign when the
/// altitude loop asks for (near) free fall.
pub fn desired_tilt(eta_h: f64, eta_z: f64, gravity_mps2: f64, tilt_max_rad: f64) -> (f64, bool) {
    let tilt = (eta_h / (eta_z + gravity_mps2).max(0.1 * gravity_mps2)).atan(); // eq. 18
    let bounded = tilt.clamp(-tilt_max_rad, tilt_max_rad);
    (bounded, bounded != tilt)
}

/// The thrust of eq. 7, `u = m (eta_z + g) / tilt_cos`, bounded to `[0, u_max]`: the thrust and whether the
/// bound was active. `tilt_cos` is `cos(theta)` in the plane (`cos(theta) cos(phi)` in 3-D), floored by the
/// caller away from zero.
pub fn thrust(
    mass_kg: f64,
    gravity_mps2: f64,
    eta_z: f64,
    tilt_cos: f64,
    u_max_n: f64,
) -> (f64, bool) {
    let u_raw = mass_kg * (eta_z + gravity_mps2) / tilt_cos; // eq. 7
    let u = u_raw.clamp(0.0, u_max_n);
    (u, u != u_raw)
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: LoopGains = LoopGains {
        k1: 2.0,
        k2: 4.0,
        k3: 1.0,
        k4: 4.0,
    };

    #[test]
    fn the_loops_vanish_at_zero_error_and_saturate_at_k1_plus_k3() {
        assert_eq!(tanh_loop(0.3, &G, 0.0, 0.0), 0.3);
        assert_eq!(horizontal_law(-0.2, &G, 0.0, 0.0), -0.2);
        assert!((tanh_loop(0.0, &G, 1e6, 1e6) - 3.0).abs() < 1e-12);
        assert!((horizontal_law(0.0, &G, -1e6, -1e6) + 3.0).abs() < 1e-12);
        // Odd in the errors.
        assert_eq!(
            tanh_loop(0.0, &G, 0.4, -0.1),
            -tanh_loop(0.0, &G, -0.4, 0.1)
        );
    }

    #[test]
    fn the_tilt_is_bounded_and_keeps_its_sign_in_free_fall() {
        let g = 9.81;
        let (t, active) = desired_tilt(g, 0.0, g, 1.0);
        assert!((t - std::f64::consts::FRAC_PI_4).abs() < 1e-12 && !active);
        let (t, active) = desired_tilt(g, 0.0, g, 0.2);
        assert!(t == 0.2 && active);
        let (t, _) = desired_tilt(1.0, -g, g, 1.5);
        assert!(t > 0.0);
    }

    #[test]
    fn thrust_is_weight_in_hover_and_bounded() {
        let (u, active) = thrust(0.38, 9.81, 0.0, 1.0, 10.0);
        assert!((u - 0.38 * 9.81).abs() < 1e-12 && !active);
        assert_eq!(thrust(0.38, 9.81, 100.0, 1.0, 10.0), (10.0, true));
        assert_eq!(thrust(0.38, 9.81, -20.0, 1.0, 10.0), (0.0, true));
    }
}
