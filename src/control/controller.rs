//! The controller for the XZ plane: the laws of [`super::laws`] composed as the paper does, altitude
//! (eqs. 7-8), desired pitch (eq. 18), pitch (eqs. 12-13), with the pitch reference filter between them.

use nalgebra::Matrix2;

use super::gains::Gains;
use super::heading::{self, HeadingGains, YawModel};
use super::{laws, lyapunov};
use crate::mission::Reference;
use crate::model::{self, Lateral, State};
use crate::params::{ControlLaw, ControlSettings, PhysicalParams};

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

    /// Whether the filter holds zero at rest (or nothing yet): fed zero, it gives zero.
    pub fn is_at_rest(&self) -> bool {
        self.state.is_none_or(|(th, om)| th == 0.0 && om == 0.0)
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

/// What the 3-D loops computed at one tick (all zero in a planar flight at the take-off heading).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LateralOutput {
    /// The world error's cross-track part in the heading frame, m (+ to the left of the heading; the
    /// along-track part is what the x law saw, `ControlOutput::error[0]`).
    pub e_lat: f64,
    /// Its rate, m/s.
    pub e_lat_dot: f64,
    /// eta_y of the cross-track law (eq. 18's form), m/s^2.
    pub eta_y: f64,
    /// Desired roll before the filter (the tilt of eq. 18 across the heading), rad.
    pub phi_d_raw: f64,
    /// Desired roll tracked, rad.
    pub phi_d: f64,
    /// Its rate, rad/s.
    pub phidot_d: f64,
    /// Its acceleration, rad/s^2.
    pub phiddot_d: f64,
    /// eta_phi of the roll loop (eq. 13's form), rad/s^2.
    pub eta_phi: f64,
    /// Roll torque on the ideal model, `Ixx eta_phi`, N m.
    pub tau_phi_nm: f64,
    /// Heading error `psi_d - psi` on the heading the commands on their way lead to, rad (the supervisor
    /// gives psi_d within half a turn of psi).
    pub epsi: f64,
    /// Its rate, rad/s.
    pub epsid: f64,
    /// eta_psi of the yaw law (eq. 9's form), rad/s^2.
    pub eta_psi: f64,
    /// Yaw torque on the ideal model, `Izz eta_psi`, N m.
    pub tau_psi_nm: f64,
    /// The yaw model's command `(eta_psi / a + psid) / b` (counter-clockwise, before the [-1, 1] bound).
    pub yaw_u: f64,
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
    /// `X^T P X` of section 3.3 (horizontal, along the heading).
    pub v_x: f64,
    /// The cross-track loop's `Y^T P_y Y` (section 3.3's form).
    pub v_y: f64,
    /// V_psi of the yaw loop (eq. 9's V).
    pub v_psi: f64,
    /// The full-state law's roll loop V_phi (eq. 13's form; 0 under the switch, whose roll loop is not in
    /// its certificate).
    pub v_phi: f64,
}

impl LyapunovSample {
    /// `W = V1 + V3 + V_x + V_y + V_psi` (`+ V_phi` under the full-state law): the sum a switched 3-D flight
    /// is certified with.
    pub fn w(&self) -> f64 {
        // V_phi last: under the switch it is +0, and the sum is the certificate's bit for bit.
        self.v_z + self.v_theta + self.v_x + self.v_y + self.v_psi + self.v_phi
    }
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
    /// The 3-D loops' gains.
    heading: HeadingGains,
    p_y: Matrix2<f64>,
    roll_filter: PitchReferenceFilter,
    /// The yaw model the yaw command inverts (its delay predicted over with the last commands).
    pub yaw: YawModel,
    /// The yaw commands of the last `yaw.delay_s`, oldest first (still on their way to the drone).
    yaw_pending: std::collections::VecDeque<f64>,
    /// Whether the cross-track loop flies (`lateral = "yz"`); without it the roll is held level, the paper's
    /// pure switch.
    pub cross_track: bool,
    /// The estimated bias of the drone's yaw-rate loop beta (`psidd = a (b u - beta - psid)`), rad/s: a
    /// disturbance observer, for a rate-commanded yaw (through the link).
    yaw_bias_rad_s: f64,
    prev_psid: Option<f64>,
}

/// Time constant of the yaw-bias observer, s.
pub const YAW_BIAS_TIME_CONSTANT_S: f64 = 2.0;

impl Controller {
    /// A controller with the given gains.
    pub fn new(gains: Gains, params: PhysicalParams, settings: ControlSettings) -> Self {
        let mut c = Self {
            gains,
            params,
            settings,
            filter: PitchReferenceFilter::new(&settings),
            p_x: Matrix2::identity(),
            heading: heading::default_heading_gains(),
            p_y: Matrix2::identity(),
            roll_filter: PitchReferenceFilter::new(&settings),
            yaw: YawModel {
                delay_s: 0.0,
                ..YawModel::default()
            },
            yaw_pending: Default::default(),
            cross_track: true,
            yaw_bias_rad_s: 0.0,
            prev_psid: None,
        };
        c.set_heading_gains(c.heading);
        c.set_gains(gains);
        c
    }

    /// The 3-D loops' gains in use.
    pub fn heading_gains(&self) -> &HeadingGains {
        &self.heading
    }

    /// Replaces the 3-D loops' gains.
    pub fn set_heading_gains(&mut self, g: HeadingGains) {
        self.heading = g;
        let a = lyapunov::x_error_matrix(&g.y);
        self.p_y = lyapunov::solve_lyapunov(&a).unwrap_or_else(Matrix2::identity);
    }

    /// The yaw model the flight's yaw commands are computed for (through the link: `b_psi` the drone's
    /// `control_yaw`, a 0.1 s delay; on the ideal model no delay).
    pub fn set_yaw_model(&mut self, m: YawModel) {
        self.yaw = m;
        self.yaw_pending.clear();
        self.yaw_bias_rad_s = 0.0;
        self.prev_psid = None;
    }

    /// The disturbance observer of a rate-commanded yaw: from the measured rate and its change, the bias
    /// `beta = b u - psid - psidd / a` the command being applied now (sent a delay ago) met, filtered.
    fn observe_yaw_bias(&mut self, psid: f64) {
        let h = self.period_s();
        let n = self.yaw_delay_ticks();
        if let Some(prev) = self.prev_psid.replace(psid)
            && n > 0
            && self.yaw_pending.len() == n
        {
            let u_applied = self.yaw_pending.front().copied().unwrap_or(0.0);
            let psidd = (psid - prev) / h;
            let beta = self.yaw.b_rad_s * u_applied - psid - psidd / self.yaw.a_per_s;
            if beta.is_finite() {
                self.yaw_bias_rad_s += h / YAW_BIAS_TIME_CONSTANT_S * (beta - self.yaw_bias_rad_s);
            }
        }
    }

    /// The gains in use.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// Replaces the gains, and the 3-D loops' where `gains` sets them; they take effect at the next tick.
    pub fn set_gains(&mut self, gains: Gains) {
        if let Some(h) = gains.heading() {
            self.set_heading_gains(h);
        }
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
        self.roll_filter.reset();
        self.yaw_pending.clear();
        self.prev_psid = None;
    }

    /// One control tick for the measured state `s` and the reference `r`, in the plane (no lateral motion,
    /// at the take-off heading).
    pub fn tick(&mut self, s: &State, r: &Reference) -> ControlOutput {
        self.tick_3d(s, &Lateral::zeros(), r).0
    }

    /// One control tick of a 3-D flight: the paper's XZ laws along the heading, the cross-track and yaw
    /// loops beside them.
    pub fn tick_3d(
        &mut self,
        s: &State,
        l: &Lateral,
        r: &Reference,
    ) -> (ControlOutput, LateralOutput) {
        let (out, lat) = self.compute(s, l, r);
        let finite = [lat.tau_phi_nm, lat.tau_psi_nm, lat.yaw_u, lat.phi_d]
            .iter()
            .all(|v| v.is_finite());
        if out.u_n.is_finite() && out.tau_theta_nm.is_finite() && !out.non_finite && finite {
            self.push_yaw_command(lat.yaw_u);
            return (out, lat);
        }
        // Hover command: weight compensation, no torque.
        self.reset();
        (
            ControlOutput {
                u_n: self.params.mass_kg * self.params.gravity_mps2,
                tau_theta_nm: 0.0,
                non_finite: true,
                ..Default::default()
            },
            LateralOutput::default(),
        )
    }

    /// Remembers a yaw command sent, for the delay's prediction (the bound the link applies, [-1, 1]).
    fn push_yaw_command(&mut self, u: f64) {
        let n = self.yaw_delay_ticks();
        if n == 0 {
            return;
        }
        self.yaw_pending.push_back(u.clamp(-1.0, 1.0));
        while self.yaw_pending.len() > n {
            self.yaw_pending.pop_front();
        }
    }

    /// The yaw command's delay in control ticks.
    fn yaw_delay_ticks(&self) -> usize {
        (self.yaw.delay_s / self.period_s()).round() as usize
    }

    /// `(psi, psid)` where the yaw model puts them once the commands still on their way have acted.
    fn predicted_yaw(&self, psi: f64, psid: f64) -> (f64, f64) {
        let h = self.period_s();
        let bias_u = self.yaw_bias_rad_s / self.yaw.b_rad_s;
        self.yaw_pending.iter().fold((psi, psid), |(p, r), u| {
            self.yaw.advance(p, r, *u - bias_u, h)
        })
    }

    fn compute(&mut self, s: &State, l: &Lateral, r: &Reference) -> (ControlOutput, LateralOutput) {
        if self.settings.law == ControlLaw::FullState {
            return self.compute_full_state(s, l, r);
        }
        let (g, p) = (self.gains, self.params);
        let grav = p.gravity_mps2;
        let non_finite =
            !(s.iter().all(|v| v.is_finite()) && l.iter().all(|v| v.is_finite()) && r.is_finite());
        let psi = l[model::PSI];
        // The errors in the heading frame (at psi = 0 the world's, bit for bit).
        let (ex, e_lat) = heading::heading_frame(psi, r.x - s[model::X], r.y - l[model::Y]);
        let (exdot, e_lat_dot) =
            heading::heading_frame(psi, r.xdot - s[model::XDOT], r.ydot - l[model::YDOT]);
        let (xddot_d, yddot_d) = heading::heading_frame(psi, r.xddot, r.yddot);
        let ez = r.z - s[model::Z];
        let ezdot = r.zdot - s[model::ZDOT];

        let eta_z = laws::tanh_loop(r.zddot, &g.z, ez, ezdot); // eq. 8
        let eta_x = laws::horizontal_law(xddot_d, &g.x, ex, exdot); // eq. 18
        let theta_max = self.settings.theta_max_rad();
        let (theta_d_raw, pitch_bound_active) = laws::desired_tilt(eta_x, eta_z, grav, theta_max); // eq. 18
        let (theta_d, thetadot_d, thetaddot_d) = self.filter.update(theta_d_raw, self.period_s());

        let etheta = theta_d - s[model::THETA];
        let ethetadot = thetadot_d - s[model::THETADOT];
        let eta_theta = laws::tanh_loop(thetaddot_d, &g.theta, etheta, ethetadot); // eq. 13
        let tau_theta_nm = p.iyy_kgm2 * eta_theta; // eq. 12

        // A planar flight on the ideal model has no lateral motion and asks for none: every 3-D output is
        // zero, without computing it.
        let still = *l == Lateral::zeros()
            && [r.y, r.ydot, r.yddot, r.psi, r.psidot] == [0.0; 5]
            && self.roll_filter.is_at_rest()
            && self.yaw.delay_s == 0.0;
        let lat = if still {
            // The roll filter sees the zero it would have been fed.
            self.roll_filter.update(0.0, self.period_s());
            LateralOutput::default()
        } else {
            self.lateral_loops(l, r, (e_lat, e_lat_dot, yddot_d), eta_z)
        };

        // eq. 7 with the thrust tilted by theta and phi, |theta|, |phi| < pi/2 enforced by flooring the
        // cosine at cos(80 deg).
        let tilt_cos = (s[model::THETA].cos() * l[model::PHI].cos()).max(80f64.to_radians().cos());
        let (u_n, thrust_bound_active) =
            laws::thrust(p.mass_kg, grav, eta_z, tilt_cos, p.u_max_n());
        let out = ControlOutput {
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
        };
        (out, lat)
    }

    /// The full-state law ([`super::full_state::law`]) on the world's errors, its outputs in the switch's
    /// shapes: `eta_x` and the errors the world's x (not the heading frame's), `e_lat` and `eta_y` the
    /// world's y; the yaw command for the yaw model on the heading the commands on their way lead to.
    fn compute_full_state(
        &mut self,
        s: &State,
        l: &Lateral,
        r: &Reference,
    ) -> (ControlOutput, LateralOutput) {
        let non_finite =
            !(s.iter().all(|v| v.is_finite()) && l.iter().all(|v| v.is_finite()) && r.is_finite());
        if self.yaw.delay_s > 0.0 && l[model::PSIDOT].is_finite() {
            self.observe_yaw_bias(l[model::PSIDOT]);
        }
        let (psi_p, psid_p) = self.predicted_yaw(l[model::PSI], l[model::PSIDOT]);
        let mut lp = *l;
        (lp[model::PSI], lp[model::PSIDOT]) = (psi_p, psid_p);
        let fr = super::full_state::FullStateReference {
            pos: [r.x, r.y, r.z],
            vel: [r.xdot, r.ydot, r.zdot],
            acc: [r.xddot, r.yddot, r.zddot],
            psi: r.psi,
            psidot: r.psidot,
            psiddot: 0.0,
        };
        let o = super::full_state::law(
            &self.params,
            &self.settings,
            &self.gains,
            &self.heading,
            (&mut self.filter, &mut self.roll_filter),
            s,
            &lp,
            &fr,
        );
        let [thetadot_d, thetaddot_d, phidot_d, phiddot_d] = o.att_ref_rates;
        let out = ControlOutput {
            u_n: o.u_n,
            tau_theta_nm: o.tau_theta_nm,
            eta_z: o.eta[2],
            eta_x: o.eta[0],
            eta_theta: o.eta_att[0],
            theta_d_raw: o.theta_d_raw,
            theta_d: o.theta_d,
            thetadot_d,
            thetaddot_d,
            error: [
                o.error[0],
                o.error[2],
                o.att_error[0],
                o.error_dot[0],
                o.error_dot[2],
                o.att_error_dot[0],
            ],
            thrust_bound_active: o.thrust_bounded,
            pitch_bound_active: o.tilt_bounded,
            non_finite,
        };
        let lat = LateralOutput {
            e_lat: o.error[1],
            e_lat_dot: o.error_dot[1],
            eta_y: o.eta[1],
            phi_d_raw: o.phi_d_raw,
            phi_d: o.phi_d,
            phidot_d,
            phiddot_d,
            eta_phi: o.eta_att[1],
            tau_phi_nm: o.tau_phi_nm,
            epsi: o.att_error[2],
            epsid: o.att_error_dot[2],
            eta_psi: o.eta_att[2],
            tau_psi_nm: o.tau_psi_nm,
            yaw_u: self.yaw.command(o.eta_att[2], psid_p + self.yaw_bias_rad_s),
        };
        (out, lat)
    }

    /// The 3-D loops: the cross-track law on `e_lat` (eq. 18's form), its tilt as the desired roll and the
    /// roll loop (eq. 13's form); the yaw law (eq. 9's form) on the heading the commands on their way lead to.
    fn lateral_loops(
        &mut self,
        l: &Lateral,
        r: &Reference,
        (e_lat, e_lat_dot, yddot_d): (f64, f64, f64),
        eta_z: f64,
    ) -> LateralOutput {
        // The cross-track loop: eq. 18 on e_lat, its tilt as the desired roll, the roll loop as eq. 13.
        let hg = self.heading;
        let (p, grav) = (self.params, self.params.gravity_mps2);
        let theta_max = self.settings.theta_max_rad();
        let psi = l[model::PSI];
        let eta_y = if self.cross_track {
            laws::horizontal_law(yddot_d, &hg.y, e_lat, e_lat_dot) // eq. 18's form
        } else {
            0.0
        };
        let (phi_d_raw, _) = laws::desired_tilt(eta_y, eta_z, grav, theta_max);
        let (phi_d, phidot_d, phiddot_d) = self.roll_filter.update(phi_d_raw, self.period_s());
        let eta_phi = laws::tanh_loop(
            phiddot_d,
            &hg.phi,
            phi_d - l[model::PHI],
            phidot_d - l[model::PHIDOT],
        ); // eq. 13's form
        // The yaw law on the heading where the commands on their way will have put it.
        if self.yaw.delay_s > 0.0 && l[model::PSIDOT].is_finite() {
            self.observe_yaw_bias(l[model::PSIDOT]);
        }
        let (psi_p, psid_p) = self.predicted_yaw(psi, l[model::PSIDOT]);
        // Not wrapped here: the reference's heading is within half a turn of psi (the supervisor chooses the
        // side a turn of about 180 degrees goes); a planar flight's is 0.
        let epsi = r.psi - psi_p;
        let epsid = r.psidot - psid_p;
        let eta_psi = heading::yaw_law(0.0, &hg.psi, epsi, epsid); // eq. 9's form
        LateralOutput {
            e_lat,
            e_lat_dot,
            eta_y,
            phi_d_raw,
            phi_d,
            phidot_d,
            phiddot_d,
            eta_phi,
            tau_phi_nm: p.ixx_kgm2 * eta_phi,
            epsi,
            epsid,
            eta_psi,
            tau_psi_nm: p.izz_kgm2 * eta_psi,
            // The bias the observer found is cancelled where it enters (a matched disturbance).
            yaw_u: self.yaw.command(eta_psi, psid_p + self.yaw_bias_rad_s),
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
            v_y: 0.0,
            v_psi: 0.0,
            v_phi: 0.0,
        }
    }

    /// [`Self::lyapunov`] with the 3-D loops' functions: the cross-track `Y^T P_y Y` and V_psi (under the
    /// full-state law, whose x and y errors are the world's, the roll loop's V_phi too, at the roll of `l`).
    #[allow(clippy::too_many_arguments)]
    pub fn lyapunov_3d(
        &self,
        s: &State,
        l: &Lateral,
        r: &Reference,
        out: &ControlOutput,
        lat: &LateralOutput,
        applied_u_n: f64,
        applied_tau_nm: f64,
    ) -> LyapunovSample {
        let v_phi = match self.settings.law {
            ControlLaw::Switching => 0.0,
            ControlLaw::FullState => lyapunov::v_tanh_loop(
                &self.heading.phi,
                lat.phi_d - l[model::PHI],
                lat.phidot_d - l[model::PHIDOT],
            ), // eq. 13's form
        };
        LyapunovSample {
            v_y: lyapunov::v_x(&self.p_y, lat.e_lat, lat.e_lat_dot),
            v_psi: heading::v_psi(&self.heading.psi, lat.epsi, lat.epsid),
            v_phi,
            ..self.lyapunov(s, r, out, applied_u_n, applied_tau_nm)
        }
    }
}
