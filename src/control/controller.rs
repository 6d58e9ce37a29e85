//! The controller for the XZ plane: the laws of [`super::laws`] composed as the paper does, altitude
//! (eqs. 7-8), desired pitch (eq. 18), pitch (eqs. 12-13), with the pitch reference filter between them.

use nalgebra::Matrix2;

use super::gains::Gains;
use super::{laws, lyapunov};
use crate::mission::Reference;
use crate::model::{self, State};
use crate::params::{ControlSettings, PhysicalParams};

/// The desired pitch and its first two derivatives from a critically damped second-order filter of the
/// eq.-18 pitch, with bounded rate and acceleration.
///
/// The paper leaves `thetadot_d` and `thetaddot_d` open and notes that its measured reference pitch was not
/// smooth; differentiating eq. 18 analytically would need the jerk of the plant. The filter
/// `thetaddot_f = w^2 (theta_d - theta_f) - 2 w thetadot_f` gives `(theta_f, thetadot_f, thetaddot_f)`
/// that are mutually consistent, so the pitch loop tracks `theta_f` exactly as eq. 15 says, and all three
/// stay bounded: `|theta_f| <= theta_max`, `|thetadot_f| <= thetadot_max`, `|thetaddot_f| <= thetaddot_max`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PitchReferenceFilter {
    /// Filter natural frequency w, rad/s.
    pub omega_rad_s: f64,
    /// Rate bound, rad/s.
    pub rate_max: f64,
    /// Acceleration bound, rad/s^2.
    pub accel_max: f64,
    state: Option<(f64, f64)>,
}

impl PitchReferenceFilter {
    /// A filter that initialises itself on its first input.
    pub fn new(settings: &ControlSettings) -> Self {
        Self {
            omega_rad_s: settings.pitch_filter_rad_s,
            rate_max: settings.thetadot_d_max_rad_s,
            accel_max: settings.thetaddot_d_max_rad_s2,
            state: None,
        }
    }

    /// Feeds the raw desired pitch of this tick; returns `(theta_d, thetadot_d, thetaddot_d)` for this tick
    /// and advances the filter by `dt_s` with that acceleration held.
    pub fn update(&mut self, theta_raw: f64, dt_s: f64) -> (f64, f64, f64) {
        let (th, om) = *self.state.get_or_insert((theta_raw, 0.0));
        let w = self.omega_rad_s;
        let alpha =
            (w * w * (theta_raw - th) - 2.0 * w * om).clamp(-self.accel_max, self.accel_max);
        let om_next = (om + alpha * dt_s).clamp(-self.rate_max, self.rate_max);
        // Trapezoidal position update is exact for the held acceleration when the rate is not clamped.
        let th_next = th + 0.5 * (om + om_next) * dt_s;
        self.state = Some((th_next, om_next));
        (th, om, alpha)
    }

    /// Forgets the filter state (the next input initialises it).
    pub fn reset(&mut self) {
        self.state = None;
    }
}

/// Everything the controller computed at one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// Total thrust u after the bound `[0, u_max]`, N (eq. 7).
    pub u_n: f64,
    /// Pitch torque tau_theta, N m (eq. 12).
    pub tau_theta_nm: f64,
    /// eta_z of eq. 8, m/s^2.
    pub eta_z: f64,
    /// eta_x of eq. 18, m/s^2.
    pub eta_x: f64,
    /// eta_theta of eq. 13, rad/s^2.
    pub eta_theta: f64,
    /// Desired pitch from eq. 18 after the bound +-theta_max, before the filter, rad.
    pub theta_d_raw: f64,
    /// Desired pitch tracked by the pitch loop, rad.
    pub theta_d: f64,
    /// Its rate, rad/s.
    pub thetadot_d: f64,
    /// Its acceleration, rad/s^2.
    pub thetaddot_d: f64,
    /// Errors, desired minus actual: `[ex, ez, etheta, exdot, ezdot, ethetadot]`.
    pub error: [f64; 6],
    /// The thrust bound `[0, u_max]` was active.
    pub thrust_bound_active: bool,
    /// The pitch bound `|theta_d| <= theta_max` was active.
    pub pitch_bound_active: bool,
    /// A non-finite input or intermediate value was replaced by the hover command.
    pub non_finite: bool,
}

/// The Lyapunov functions at one tick, with derivatives along the actual motion.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LyapunovSample {
    /// V1 of eq. 5 (altitude).
    pub v_z: f64,
    /// dV1/dt.
    pub v_z_dot: f64,
    /// V3 of eq. 5 (pitch).
    pub v_theta: f64,
    /// dV3/dt.
    pub v_theta_dot: f64,
    /// `X^T P X` of section 3.3 (horizontal).
    pub v_x: f64,
}

/// The paper's controller for the XZ plane.
#[derive(Debug, Clone)]
pub struct Controller {
    gains: Gains,
    /// Vehicle parameters the laws use (m, g, Iyy, u_max).
    pub params: PhysicalParams,
    /// Rate and bounds.
    pub settings: ControlSettings,
    filter: PitchReferenceFilter,
    p_x: Matrix2<f64>,
}

impl Controller {
    /// A controller with the given gains.
    pub fn new(gains: Gains, params: PhysicalParams, settings: ControlSettings) -> Self {
        let mut c = Self {
            gains,
            params,
            settings,
            filter: PitchReferenceFilter::new(&settings),
            p_x: Matrix2::identity(),
        };
        c.set_gains(gains);
        c
    }

    /// The gains in use.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// Replaces the gains; they take effect at the next tick.
    pub fn set_gains(&mut self, gains: Gains) {
        self.gains = gains;
        let a = lyapunov::x_error_matrix(&gains.x);
        self.p_x = lyapunov::solve_lyapunov(&a).unwrap_or_else(Matrix2::identity);
    }

    /// P of `A^T P + P A = -I` for the current x gains.
    pub fn p_x(&self) -> &Matrix2<f64> {
        &self.p_x
    }

    /// Control period, s.
    pub fn period_s(&self) -> f64 {
        self.settings.control_period_ns() as f64 * 1e-9
    }

    /// Forgets the pitch-filter state (before a new flight).
    pub fn reset(&mut self) {
        self.filter.reset();
    }

    /// One control tick for the measured state `s` and the reference `r`.
    pub fn tick(&mut self, s: &State, r: &Reference) -> ControlOutput {
        let out = self.compute(s, r);
        if out.u_n.is_finite() && out.tau_theta_nm.is_finite() && !out.non_finite {
            return out;
        }
        // Hover command: weight compensation, no torque.
        self.filter.reset();
        ControlOutput {
            u_n: self.params.mass_kg * self.params.gravity_mps2,
            tau_theta_nm: 0.0,
            non_finite: true,
            ..Default::default()
        }
    }

    fn compute(&mut self, s: &State, r: &Reference) -> ControlOutput {
        let (g, p) = (self.gains, self.params);
        let grav = p.gravity_mps2;
        let non_finite = !(s.iter().all(|v| v.is_finite()) && r.is_finite());
        let ex = r.x - s[model::X];
        let ez = r.z - s[model::Z];
        let exdot = r.xdot - s[model::XDOT];
        let ezdot = r.zdot - s[model::ZDOT];

        let eta_z = laws::tanh_loop(r.zddot, &g.z, ez, ezdot); // eq. 8
        let eta_x = laws::horizontal_law(r.xddot, &g.x, ex, exdot); // eq. 18
        let theta_max = self.settings.theta_max_rad();
        let (theta_d_raw, pitch_bound_active) = laws::desired_tilt(eta_x, eta_z, grav, theta_max); // eq. 18
        let (theta_d, thetadot_d, thetaddot_d) = self.filter.update(theta_d_raw, self.period_s());

        let etheta = theta_d - s[model::THETA];
        let ethetadot = thetadot_d - s[model::THETADOT];
        let eta_theta = laws::tanh_loop(thetaddot_d, &g.theta, etheta, ethetadot); // eq. 13
        let tau_theta_nm = p.iyy_kgm2 * eta_theta; // eq. 12
        // eq. 7, with |theta| < pi/2 enforced by flooring cos(theta) at cos(80 deg).
        let cos_theta = s[model::THETA].cos().max(80f64.to_radians().cos());
        let (u_n, thrust_bound_active) =
            laws::thrust(p.mass_kg, grav, eta_z, cos_theta, p.u_max_n());
        ControlOutput {
            u_n,
            tau_theta_nm,
            eta_z,
            eta_x,
            eta_theta,
            theta_d_raw,
            theta_d,
            thetadot_d,
            thetaddot_d,
            error: [ex, ez, etheta, exdot, ezdot, ethetadot],
            thrust_bound_active,
            pitch_bound_active,
            non_finite,
        }
    }

    /// The Lyapunov functions for the tick `out` at state `s`, given the thrust and torque that the rotors
    /// actually apply (after every bound). Derivatives use the actual error accelerations of eqs. 1-3.
    pub fn lyapunov(
        &self,
        s: &State,
        r: &Reference,
        out: &ControlOutput,
        applied_u_n: f64,
        applied_tau_nm: f64,
    ) -> LyapunovSample {
        let g = &self.gains;
        let [ex, ez, etheta, exdot, ezdot, ethetadot] = out.error;
        let (_, zddot, thetaddot) =
            model::accelerations(&self.params, s[model::THETA], applied_u_n, applied_tau_nm);
        LyapunovSample {
            v_z: lyapunov::v_tanh_loop(&g.z, ez, ezdot),
            v_z_dot: lyapunov::v_tanh_loop_dot(&g.z, ez, ezdot, r.zddot - zddot),
            v_theta: lyapunov::v_tanh_loop(&g.theta, etheta, ethetadot),
            v_theta_dot: lyapunov::v_tanh_loop_dot(
                &g.theta,
                etheta,
                ethetadot,
                out.thetaddot_d - thetaddot,
            ),
            v_x: lyapunov::v_x(&self.p_x, ex, exdot),
        }
    }
}
