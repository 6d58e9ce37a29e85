//! The paper's other 3-D proposal (section 5): one law over x, y, z and psi at once, with no stop to turn.
//! Per axis the saturated form of the paper's loops on the world-frame errors (x and y as eq. 18, z as eq. 8);
//! the desired tilt from the heading-rotated accelerations, so that the thrust points where the three ask;
//! attitude and yaw by the tanh loop of eqs. 9 and 13; and the thrust of eq. 7 over `cos(theta) cos(phi)`,
//! which cancels the underactuated model's vertical nonlinearity (partial feedback linearisation: z, phi,
//! theta and psi are actuated, x and y follow through the tilt).
//!
//! The model (`model::derivative_3d`): `a_long = u sin(theta) cos(phi) / m` along the heading, `a_lat = u
//! sin(phi) / m` across it, `zdd = u cos(theta) cos(phi) / m - g`. Asking for the world acceleration `eta`:
//! `a_long_d = eta_x cos(psi) + eta_y sin(psi)`, `a_lat_d = -eta_x sin(psi) + eta_y cos(psi)`, then
//! `theta_d = atan2(a_long_d, eta_z + g)`, `phi_d = atan2(a_lat_d cos(theta_d), eta_z + g)` and `u = m (eta_z
//! + g) / (cos(theta) cos(phi))` give exactly `eta` once the attitude has converged (docs/controller.md).

pub mod design;

use super::gains::Gains;
use super::heading::{self, HeadingGains};
use super::{PitchReferenceFilter, laws};
use crate::model::{self, Lateral, State};
use crate::params::{ControlSettings, PhysicalParams};

/// Where the drone should be at one tick: position, velocity and acceleration in the world (x, y, z; z up),
/// and the heading with its first two derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FullStateReference {
    /// m.
    pub pos: [f64; 3],
    /// m/s.
    pub vel: [f64; 3],
    /// m/s^2.
    pub acc: [f64; 3],
    /// rad.
    pub psi: f64,
    /// rad/s.
    pub psidot: f64,
    /// rad/s^2.
    pub psiddot: f64,
}

/// Everything the law computed at one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FullStateOutput {
    /// The world accelerations asked for, eta_x, eta_y (eq. 18's form) and eta_z (eq. 8), m/s^2.
    pub eta: [f64; 3],
    /// The desired pitch and roll before their bounds and filters, rad.
    pub theta_d_raw: f64,
    /// Roll.
    pub phi_d_raw: f64,
    /// The filtered desired pitch and roll, rad.
    pub theta_d: f64,
    /// Roll.
    pub phi_d: f64,
    /// The filtered references' rates and accelerations: thetadot_d, thetaddot_d, phidot_d, phiddot_d.
    pub att_ref_rates: [f64; 4],
    /// The position errors (desired minus actual) in the world, x, y, z, m, and their rates, m/s.
    pub error: [f64; 3],
    /// Their rates.
    pub error_dot: [f64; 3],
    /// The attitude and heading errors theta, phi, psi (the heading's the short way round), rad, and their
    /// rates.
    pub att_error: [f64; 3],
    /// Their rates, rad/s.
    pub att_error_dot: [f64; 3],
    /// The attitude loops' eta_theta, eta_phi and the yaw loop's eta_psi (eqs. 13, 9), rad/s^2.
    pub eta_att: [f64; 3],
    /// Thrust after its bound `[0, u_max]`, N (eq. 7).
    pub u_n: f64,
    /// Pitch, roll and yaw torques, N m.
    pub tau_theta_nm: f64,
    /// Roll torque.
    pub tau_phi_nm: f64,
    /// Yaw torque.
    pub tau_psi_nm: f64,
    /// The tilt bound (`theta_max`, the drone's `euler_angle_max`) was active on pitch or roll.
    pub tilt_bounded: bool,
    /// The thrust bound was active.
    pub thrust_bounded: bool,
}

/// The full-state law at one tick, at the planar state `s` and the 3-D part `l`, toward `r`, for the vehicle
/// `p` under `settings` (tilt bound, period) with the XZ `gains` (z, theta, x) and the 3-D `heading` gains
/// (y, phi, psi); `filters` are the pitch's and the roll's reference filters, advanced by one period.
#[allow(clippy::too_many_arguments)]
pub fn law(
    p: &PhysicalParams,
    settings: &ControlSettings,
    gains: &Gains,
    heading: &HeadingGains,
    filters: (&mut PitchReferenceFilter, &mut PitchReferenceFilter),
    s: &State,
    l: &Lateral,
    r: &FullStateReference,
) -> FullStateOutput {
    let grav = p.gravity_mps2;
    let tilt_max = settings.theta_max_rad();
    let pos = [s[model::X], l[model::Y], s[model::Z]];
    let vel = [s[model::XDOT], l[model::YDOT], s[model::ZDOT]];
    let e: [f64; 3] = std::array::from_fn(|i| r.pos[i] - pos[i]);
    let ed: [f64; 3] = std::array::from_fn(|i| r.vel[i] - vel[i]);
    let (gx, gy, gz) = (gains.x, heading.y, gains.z);
    // The drag's damping cancelled where asked: the identified model's `- K_v xd` added back.
    let kv = settings.drag_compensation_per_s;
    let eta = [
        laws::horizontal_law(r.acc[0], &gx, e[0], ed[0]) + kv * vel[0], // eq. 18's form on x
        laws::horizontal_law(r.acc[1], &gy, e[1], ed[1]) + kv * vel[1], // eq. 18's form on y
        laws::tanh_loop(r.acc[2], &gz, e[2], ed[2]),                    // eq. 8
    ];
    // The accelerations along and across the heading, and the tilt that points the thrust there.
    let psi = l[model::PSI];
    let (sn, c) = psi.sin_cos();
    let a_long = eta[0] * c + eta[1] * sn;
    let a_lat = -eta[0] * sn + eta[1] * c;
    let lift = (eta[2] + grav).max(design::LIFT_FLOOR * grav);
    let theta_d_raw = a_long.atan2(lift);
    let phi_d_raw = (a_lat * theta_d_raw.cos()).atan2(lift);
    let (theta_b, phi_b) = (
        theta_d_raw.clamp(-tilt_max, tilt_max),
        phi_d_raw.clamp(-tilt_max, tilt_max),
    );
    let tilt_bounded = theta_b != theta_d_raw || phi_b != phi_d_raw;
    let dt = settings.control_period_ns() as f64 * 1e-9;
    let (pitch_filter, roll_filter) = filters;
    let (theta_d, thetadot_d, thetaddot_d) = pitch_filter.update(theta_b, dt);
    let (phi_d, phidot_d, phiddot_d) = roll_filter.update(phi_b, dt);
    let (gt, gp, gpsi) = (gains.theta, heading.phi, heading.psi);
    let att_error = [
        theta_d - s[model::THETA],
        phi_d - l[model::PHI],
        // The heading error the short way round.
        model::wrap_pi(r.psi - psi),
    ];
    let att_error_dot = [
        thetadot_d - s[model::THETADOT],
        phidot_d - l[model::PHIDOT],
        r.psidot - l[model::PSIDOT],
    ];
    let eta_att = [
        laws::tanh_loop(thetaddot_d, &gt, att_error[0], att_error_dot[0]), // eq. 13
        laws::tanh_loop(phiddot_d, &gp, att_error[1], att_error_dot[1]),   // eq. 13's form
        heading::yaw_law(r.psiddot, &gpsi, att_error[2], att_error_dot[2]), // eq. 9's form
    ];
    // Eq. 7 over both tilts: the vertical channel linearised exactly.
    let tilt_cos = (s[model::THETA].cos() * l[model::PHI].cos()).max(tilt_cos_min());
    let (u_n, thrust_bounded) = laws::thrust(p.mass_kg, grav, eta[2], tilt_cos, p.u_max_n());
    FullStateOutput {
        eta,
        theta_d_raw,
        phi_d_raw,
        theta_d,
        phi_d,
        att_ref_rates: [thetadot_d, thetaddot_d, phidot_d, phiddot_d],
        error: e,
        error_dot: ed,
        att_error,
        att_error_dot,
        eta_att,
        u_n,
        tau_theta_nm: p.iyy_kgm2 * eta_att[0],
        tau_phi_nm: p.ixx_kgm2 * eta_att[1],
        tau_psi_nm: p.izz_kgm2 * eta_att[2],
        tilt_bounded,
        thrust_bounded,
    }
}

/// The smallest `cos(theta) cos(phi)` the thrust divides by (80 degrees of tilt), as the switch's.
fn tilt_cos_min() -> f64 {
    80f64.to_radians().cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::gains::LoopGains;
    use crate::control::lyapunov;

    /// The Lyapunov function of each channel at the tick `out`: x and y as section 3.3's `X^T P X` of eq. 18's
    /// form (`p_x`, `p_y` solve `A^T P + P A = -I` for the x and y gains), z, theta, phi and psi as eq. 5's
    /// `K4 ln cosh(K3/K4 e) + edot^2 / 2`.
    fn channel_v(
        out: &FullStateOutput,
        gains: &Gains,
        heading: &HeadingGains,
        p_x: &nalgebra::Matrix2<f64>,
        p_y: &nalgebra::Matrix2<f64>,
    ) -> [f64; 6] {
        let (e, ed, a, ad) = (out.error, out.error_dot, out.att_error, out.att_error_dot);
        [
            lyapunov::v_x(p_x, e[0], ed[0]),
            lyapunov::v_x(p_y, e[1], ed[1]),
            lyapunov::v_tanh_loop(&gains.z, e[2], ed[2]),
            lyapunov::v_tanh_loop(&gains.theta, a[0], ad[0]),
            lyapunov::v_tanh_loop(&heading.phi, a[1], ad[1]),
            heading::v_psi(&heading.psi, a[2], ad[2]),
        ]
    }

    /// The law on its own, as the tests fly it (the flights fly it inside [`super::super::Controller`]): its gains,
    /// the vehicle's, the attitude references' filters and the P of the x and y loops.
    #[derive(Debug, Clone)]
    struct FullStateController {
        params: PhysicalParams,
        settings: ControlSettings,
        gains: Gains,
        heading: HeadingGains,
        pitch_filter: PitchReferenceFilter,
        roll_filter: PitchReferenceFilter,
        p_x: nalgebra::Matrix2<f64>,
        p_y: nalgebra::Matrix2<f64>,
    }

    impl FullStateController {
        /// A controller for the vehicle `params` with the XZ `gains`, the 3-D `heading` gains (their `y` for the
        /// y axis, `phi` for roll, `psi` for yaw) and the control `settings` (tilt bound, period, filters).
        fn new(
            params: PhysicalParams,
            gains: Gains,
            heading: HeadingGains,
            settings: ControlSettings,
        ) -> Self {
            Self {
                params,
                settings,
                gains,
                heading,
                pitch_filter: PitchReferenceFilter::new(&settings),
                roll_filter: PitchReferenceFilter::new(&settings),
                p_x: p_of(&gains.x),
                p_y: p_of(&heading.y),
            }
        }

        /// Control period, s.
        fn period_s(&self) -> f64 {
            self.settings.control_period_ns() as f64 * 1e-9
        }

        /// One tick at the planar state `s` and the 3-D part `l`, toward `r`: the law's output and each
        /// channel's Lyapunov function ([`channel_v`]).
        fn update(
            &mut self,
            s: &State,
            l: &Lateral,
            r: &FullStateReference,
        ) -> (FullStateOutput, [f64; 6]) {
            let out = law(
                &self.params,
                &self.settings,
                &self.gains,
                &self.heading,
                (&mut self.pitch_filter, &mut self.roll_filter),
                s,
                l,
                r,
            );
            let v = channel_v(&out, &self.gains, &self.heading, &self.p_x, &self.p_y);
            (out, v)
        }
    }

    /// P of `A^T P + P A = -I` for an eq.-18 loop's gains (the identity where the equation is singular).
    fn p_of(g: &LoopGains) -> nalgebra::Matrix2<f64> {
        lyapunov::solve_lyapunov(&lyapunov::x_error_matrix(g))
            .unwrap_or_else(nalgebra::Matrix2::identity)
    }

    use crate::model::{LateralTorques, derivative_3d};

    /// Flies the ideal 3-D body from `s0` toward the fixed `r` for `t_s` seconds at the control rate (the
    /// body integrated by RK4 in 1 ms steps between ticks): the final state and the largest tilt and V sum
    /// seen after `settle_s`.
    fn fly(r: FullStateReference, t_s: f64) -> (State, Lateral, f64, Vec<f64>) {
        let p = PhysicalParams::default();
        let settings = ControlSettings::default();
        let gains = crate::control::default_gains();
        let heading = crate::control::default_heading_gains();
        let mut c = FullStateController::new(p, gains, heading, settings);
        let mut s = model::state_at_rest(0.0, 1.0);
        let mut l = Lateral::zeros();
        let dt = c.period_s();
        let steps = (dt / 1e-3).round().max(1.0) as usize;
        let h = dt / steps as f64;
        let mut tilt_max = 0.0f64;
        let mut w = Vec::new();
        for _ in 0..(t_s / dt) as usize {
            let (out, v) = c.update(&s, &l, &r);
            assert!(out.u_n.is_finite() && out.u_n >= 0.0 && out.u_n <= p.u_max_n());
            w.push(v.iter().sum());
            let torques = LateralTorques {
                tau_phi_nm: out.tau_phi_nm,
                tau_psi_nm: out.tau_psi_nm,
            };
            for _ in 0..steps {
                let f = |s: &State, l: &Lateral| {
                    derivative_3d(&p, s, l, out.u_n, out.tau_theta_nm, &torques)
                };
                let (k1s, k1l) = f(&s, &l);
                let (k2s, k2l) = f(&(s + k1s * (h / 2.0)), &(l + k1l * (h / 2.0)));
                let (k3s, k3l) = f(&(s + k2s * (h / 2.0)), &(l + k2l * (h / 2.0)));
                let (k4s, k4l) = f(&(s + k3s * h), &(l + k3l * h));
                s += (k1s + k2s * 2.0 + k3s * 2.0 + k4s) * (h / 6.0);
                l += (k1l + k2l * 2.0 + k3l * 2.0 + k4l) * (h / 6.0);
            }
            tilt_max = tilt_max.max(s[model::THETA].abs()).max(l[model::PHI].abs());
        }
        (s, l, tilt_max, w)
    }

    #[test]
    fn it_flies_x_y_z_and_heading_at_once_to_a_set_point_within_the_tilt_bound() {
        // 2 m ahead, 1.5 m to the left, 0.5 m up, and a quarter turn, all at once from a hover at 1 m.
        let r = FullStateReference {
            pos: [2.0, 1.5, 1.5],
            psi: std::f64::consts::FRAC_PI_2,
            ..Default::default()
        };
        let (s, l, tilt, w) = fly(r, 20.0);
        let err = (s[model::X] - 2.0)
            .hypot(l[model::Y] - 1.5)
            .hypot(s[model::Z] - 1.5);
        assert!(err < 0.01, "{err} m from the set-point");
        assert!((l[model::PSI] - std::f64::consts::FRAC_PI_2).abs() < 0.01);
        // The attitude loop follows its bounded reference: the tilt stays near the 12 degree bound.
        let bound = ControlSettings::default().theta_max_rad();
        assert!(tilt < bound * 1.1, "tilt {} deg", tilt.to_degrees());
        // The channels' Lyapunov sum goes to zero.
        assert!(
            w[w.len() - 1] < 1e-4 * w[0],
            "W {} -> {}",
            w[0],
            w[w.len() - 1]
        );
    }

    #[test]
    fn the_thrust_points_where_the_accelerations_ask_at_any_heading() {
        // With the attitude converged, the model's acceleration equals eta (the linearisation).
        let p = PhysicalParams::default();
        let settings = ControlSettings::default();
        for psi in [0.0, 0.7, -2.0, 3.0] {
            let mut c = FullStateController::new(
                p,
                crate::control::default_gains(),
                crate::control::default_heading_gains(),
                settings,
            );
            let mut s = model::state_at_rest(0.0, 1.0);
            let mut l = Lateral::zeros();
            l[model::PSI] = psi;
            let r = FullStateReference {
                pos: [0.3, -0.2, 1.1],
                psi,
                ..Default::default()
            };
            // Put the body at the tilt the law asks for, and compare.
            let (first, _) = c.update(&s, &l, &r);
            s[model::THETA] = first.theta_d_raw;
            l[model::PHI] = first.phi_d_raw;
            let out = FullStateController::new(
                p,
                crate::control::default_gains(),
                crate::control::default_heading_gains(),
                settings,
            )
            .update(&s, &l, &r)
            .0;
            let (ds, dl) = derivative_3d(&p, &s, &l, out.u_n, 0.0, &LateralTorques::default());
            let acc = [ds[model::XDOT], dl[model::YDOT], ds[model::ZDOT]];
            for (i, (a, e)) in acc.iter().zip(out.eta).enumerate() {
                assert!((a - e).abs() < 1e-9, "psi {psi}: axis {i}: {a} vs {e}");
            }
        }
    }
}
