//! The ideal PVTOL plant of eqs. 1-3, its rotor mixing and a fixed-step RK4 integrator.

use nalgebra::Vector6;

use crate::params::{PhysicalParams, PowerParams};

/// Plant state `[x z theta xdot zdot thetadot]` (m, m, rad, m/s, m/s, rad/s), as in eq. 4.
pub type State = Vector6<f64>;

/// Index of x in [`State`].
pub const X: usize = 0;
/// Index of z in [`State`].
pub const Z: usize = 1;
/// Index of theta in [`State`].
pub const THETA: usize = 2;
/// Index of xdot in [`State`].
pub const XDOT: usize = 3;
/// Index of zdot in [`State`].
pub const ZDOT: usize = 4;
/// Index of thetadot in [`State`].
pub const THETADOT: usize = 5;

/// A state at rest at (x, z), level.
pub fn state_at_rest(x_m: f64, z_m: f64) -> State {
    State::new(x_m, z_m, 0.0, 0.0, 0.0, 0.0)
}

/// The four rotor forces f1..f4, N.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RotorForces(pub [f64; 4]);

impl RotorForces {
    /// Total thrust `u = f1 + f2 + f3 + f4`, N.
    pub fn thrust_n(&self) -> f64 {
        self.0.iter().sum()
    }

    /// Pitch torque `tau_theta = k1 (-f1 + f2 + f3 - f4)`, N m.
    pub fn tau_theta_nm(&self, k1_m: f64) -> f64 {
        let [f1, f2, f3, f4] = self.0;
        k1_m * (-f1 + f2 + f3 - f4)
    }
}

/// Induced power of one rotor of thrust `f_n` climbing at `v_c_mps` along its axis, by momentum theory:
/// `P = f (v_c / 2 + sqrt((v_c / 2)^2 + f / (2 rho A)))`, W. In descent (`v_c < 0`) the same expression is
/// used, an approximation (momentum theory does not hold in the vortex-ring state); it falls towards zero
/// in a fast descent and is never negative. A rotor without thrust draws nothing.
pub fn induced_power_w(p: &PowerParams, f_n: f64, v_c_mps: f64) -> f64 {
    if f_n <= 0.0 || !f_n.is_finite() || !v_c_mps.is_finite() {
        return 0.0;
    }
    let half = v_c_mps / 2.0;
    let v_h2 = f_n / (2.0 * p.air_density_kgm3 * p.disk_area_m2());
    f_n * (half + (half * half + v_h2).sqrt())
}

/// The speed along the thrust axis of a vehicle in state `s` (positive climbing), m/s: the velocity
/// projected on the body's up axis `(sin theta, cos theta)` in the XZ plane.
pub fn climb_speed_along_thrust_mps(s: &State) -> f64 {
    s[XDOT] * s[THETA].sin() + s[ZDOT] * s[THETA].cos()
}

/// Electrical power drawn by the vehicle with these rotor forces, climbing at `v_c_mps` along its thrust
/// axis: the rotors' induced power over the figure of merit and the motor efficiency, plus the avionics, W.
pub fn electrical_power_w(p: &PowerParams, rotors: &RotorForces, v_c_mps: f64) -> f64 {
    let induced: f64 = rotors
        .0
        .iter()
        .map(|&f| induced_power_w(p, f, v_c_mps))
        .sum();
    induced / (p.figure_of_merit * p.motor_efficiency) + p.avionics_w
}

/// Result of mixing the abstract forces into rotor forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mixed {
    /// Rotor forces after each was clamped to `[0, u_max / 4]`.
    pub rotors: RotorForces,
    /// Whether any rotor force was clamped.
    pub rotor_bound_active: bool,
}

/// Rotor forces from (u, tau_theta): `f1 = f4 = u/4 - tau/(4 k1)`, `f2 = f3 = u/4 + tau/(4 k1)`,
/// each clamped to `[0, u_max / 4]`.
pub fn mix(params: &PhysicalParams, u_n: f64, tau_theta_nm: f64) -> Mixed {
    let f_max = params.u_max_n() / 4.0;
    let front_back = u_n / 4.0 - tau_theta_nm / (4.0 * params.k1_m);
    let other = u_n / 4.0 + tau_theta_nm / (4.0 * params.k1_m);
    let raw = [front_back, other, other, front_back];
    let mut rotors = [0.0; 4];
    let mut active = false;
    for (out, f) in rotors.iter_mut().zip(raw) {
        let f = if f.is_finite() { f } else { 0.0 };
        *out = f.clamp(0.0, f_max);
        active |= *out != f;
    }
    Mixed {
        rotors: RotorForces(rotors),
        rotor_bound_active: active,
    }
}

/// Accelerations `(xddot, zddot, thetaddot)` of eqs. 1-3 for thrust u at pitch theta.
pub fn accelerations(
    params: &PhysicalParams,
    theta: f64,
    u_n: f64,
    tau_theta_nm: f64,
) -> (f64, f64, f64) {
    let m = params.mass_kg;
    (
        u_n * theta.sin() / m,                       // eq. 1
        u_n * theta.cos() / m - params.gravity_mps2, // eq. 2
        tau_theta_nm / params.iyy_kgm2,              // eq. 3
    )
}

/// Time derivative of the state under constant (u, tau_theta).
pub fn derivative(params: &PhysicalParams, s: &State, u_n: f64, tau_theta_nm: f64) -> State {
    let (xdd, zdd, tdd) = accelerations(params, s[THETA], u_n, tau_theta_nm);
    State::new(s[XDOT], s[ZDOT], s[THETADOT], xdd, zdd, tdd)
}

/// The ideal PVTOL plant: a rigid body in the XZ plane on flat ground at z = 0.
#[derive(Debug, Clone)]
pub struct Plant {
    /// Physical parameters.
    pub params: PhysicalParams,
    /// Current state.
    pub state: State,
}

impl Plant {
    /// A plant in the given state.
    pub fn new(params: PhysicalParams, state: State) -> Self {
        Self { params, state }
    }

    /// Whether the body rests on the ground.
    pub fn on_ground(&self) -> bool {
        self.state[Z] <= 0.0 && self.state[ZDOT] <= 0.0
    }

    /// One fixed RK4 step of length `h_s` with the rotor forces held constant, then ground contact:
    /// the ground stops any descent below z = 0 and holds the body level and still.
    pub fn step(&mut self, rotors: &RotorForces, h_s: f64) {
        let u = rotors.thrust_n();
        let tau = rotors.tau_theta_nm(self.params.k1_m);
        let p = &self.params;
        let s = self.state;
        let k1 = derivative(p, &s, u, tau);
        let k2 = derivative(p, &(s + k1 * (h_s / 2.0)), u, tau);
        let k3 = derivative(p, &(s + k2 * (h_s / 2.0)), u, tau);
        let k4 = derivative(p, &(s + k3 * h_s), u, tau);
        let mut next = s + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h_s / 6.0);
        if next[Z] < 0.0 {
            next[Z] = 0.0;
            next[ZDOT] = next[ZDOT].max(0.0);
            next[XDOT] = 0.0;
            next[THETA] = 0.0;
            next[THETADOT] = 0.0;
        }
        self.state = next;
    }
}

/// An angle wrapped to (-pi, pi], rad.
pub fn wrap_pi(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixing_inverts_to_u_and_tau_when_unclamped() {
        let p = PhysicalParams::default();
        let m = mix(&p, 4.0, 0.1);
        assert!(!m.rotor_bound_active);
        assert!((m.rotors.thrust_n() - 4.0).abs() < 1e-12);
        assert!((m.rotors.tau_theta_nm(p.k1_m) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn mixing_clamps_each_rotor() {
        let p = PhysicalParams::default();
        let m = mix(&p, 1.0, 2.0);
        assert!(m.rotor_bound_active);
        assert!(
            m.rotors
                .0
                .iter()
                .all(|f| (0.0..=p.u_max_n() / 4.0).contains(f))
        );
        assert_eq!(m.rotors.0[0], 0.0);
    }

    #[test]
    fn free_fall_matches_analytic_solution() {
        let p = PhysicalParams::default();
        let mut plant = Plant::new(p, state_at_rest(0.0, 10.0));
        for _ in 0..1000 {
            plant.step(&RotorForces::default(), 1e-3);
        }
        let expected = 10.0 - 0.5 * p.gravity_mps2;
        assert!(
            (plant.state[Z] - expected).abs() < 1e-9,
            "{}",
            plant.state[Z]
        );
    }
}
