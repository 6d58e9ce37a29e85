//! The loops a 3-D flight adds to the paper's XZ controller (its section 5's next step): the heading frame
//! the XZ laws act in, the yaw law in eq. 9's form on the identified yaw model, and the lateral loop (eq. 18 on
//! the cross-track error, with roll), with their section-3.4 design and conditions.
//!
//! Frames: world x, y, z with z up; psi counter-clockwise from +x seen from above; the heading frame turns
//! with psi, its x axis along the heading (along-track, where the paper's x law acts) and its y axis to the
//! left (cross-track, the lateral loop). phi in the paper's sense: + tilts the thrust towards the heading
//! frame's +y (the drone's own roll, + right, is its negative).

use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};

use super::design::{Condition, LoopForm, check_loop, design_loop};
use super::gains::{Gains, LoopGains};
use super::{laws, lyapunov};
use crate::params::PhysicalParams;

/// `(e_long, e_lat)`: the world-frame error `(ex, ey)` in the heading frame at `psi_rad`.
pub fn heading_frame(psi_rad: f64, ex: f64, ey: f64) -> (f64, f64) {
    let (s, c) = sin_cos(psi_rad);
    (c * ex + s * ey, -s * ex + c * ey)
}

/// `sin_cos`, without the trigonometry at 0 (a planar flight's heading): exactly (0, 1) there either way.
fn sin_cos(a: f64) -> (f64, f64) {
    if a == 0.0 { (0.0, 1.0) } else { a.sin_cos() }
}

/// The identified yaw model `psidd = a_psi (b_psi u - psid)` of a rate-commanded yaw: `u` the normalised
/// command in [-1, 1] (counter-clockwise here), `b_psi` the rate of a full command (the drone's
/// `control:control_yaw`), `a_psi` the inverse time constant of its rate loop; the command reaches the drone
/// `delay_s` late.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct YawModel {
    /// a_psi, 1/s (TUM's estimator: 10, i.e. a 0.1 s rate loop).
    pub a_per_s: f64,
    /// b_psi, rad/s per unit command: `control:control_yaw` (the AR.Drone's default 1.745, 100 deg/s).
    pub b_rad_s: f64,
    /// Command delay, s (TUM: about 0.1).
    pub delay_s: f64,
}

impl Default for YawModel {
    fn default() -> Self {
        Self {
            a_per_s: 10.0,
            b_rad_s: 1.745,
            delay_s: 0.1,
        }
    }
}

impl YawModel {
    /// The command `u = (eta_psi / a + psid) / b` that makes the model's `psidd` equal `eta_psi`.
    pub fn command(&self, eta_psi: f64, psid_rad_s: f64) -> f64 {
        (eta_psi / self.a_per_s + psid_rad_s) / self.b_rad_s
    }

    /// The model's `(psi, psid)` after `h_s` under the command `u` (exact for a held command).
    pub fn advance(&self, psi: f64, psid: f64, u: f64, h_s: f64) -> (f64, f64) {
        let target = self.b_rad_s * u;
        let decay = (-self.a_per_s * h_s).exp();
        let psid_next = target + (psid - target) * decay;
        let psi_next = psi + target * h_s + (psid - target) * (1.0 - decay) / self.a_per_s;
        (psi_next, psid_next)
    }
}

/// The yaw law in eq. 9's form: `eta_psi = psidd_d + Kp1 tanh(Kp1/Kp2 epsid) + Kp3 tanh(Kp3/Kp4 epsi)`.
pub fn yaw_law(psidd_d: f64, g: &LoopGains, epsi: f64, epsid: f64) -> f64 {
    laws::tanh_loop(psidd_d, g, epsi, epsid) // eq. 9's form
}

/// The gains a 3-D flight adds: the cross-track loop (eq. 18's form), the roll loop (eq. 13's form) and the
/// yaw loop (eq. 9's form).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadingGains {
    /// Cross-track loop, eq. 18's form on `e_lat`.
    pub y: LoopGains,
    /// Roll loop, eq. 13's form (the ideal model's roll torque).
    pub phi: LoopGains,
    /// Yaw loop, eq. 9's form.
    pub psi: LoopGains,
}

/// Inputs of the 3-D loops' section-3.4 design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeadingDesignInputs {
    /// The yaw model (its `b_psi` from the drone's `control_yaw`).
    pub yaw: YawModel,
    /// Largest |psid| the yaw loop may ask for, rad/s (half a full command by default).
    pub psid_max_rad_s: f64,
    /// Largest |psidd_d| of the references, rad/s^2.
    pub psidd_d_max: f64,
    /// Free gain Kp2 (the yaw loop's linear-zone speed).
    pub kp2: f64,
    /// Free gain Ky2.
    pub ky2: f64,
    /// Free gain Kf2 (roll).
    pub kf2: f64,
    /// Largest |yddot_d|, m/s^2.
    pub yddot_d_max: f64,
}

impl HeadingDesignInputs {
    /// The defaults for a drone whose full yaw command turns at `control_yaw_rad_s`.
    pub fn for_control_yaw(control_yaw_rad_s: f64) -> Self {
        Self {
            yaw: YawModel {
                b_rad_s: control_yaw_rad_s,
                ..YawModel::default()
            },
            psid_max_rad_s: 0.5 * control_yaw_rad_s,
            psidd_d_max: 0.0,
            kp2: 4.0,
            ky2: 1.0,
            kf2: 6.0,
            yddot_d_max: 0.1,
        }
    }
}

impl Default for HeadingDesignInputs {
    fn default() -> Self {
        Self::for_control_yaw(YawModel::default().b_rad_s)
    }
}

/// The saturated-zone bounds of the 3-D loops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingBounds {
    /// `B_y = |yddot_d,max + g tan(phi_max)|`.
    pub b_y: f64,
    /// `B_phi = tau_max / Ixx` (the roll torque of two rotors at full thrust and two at none).
    pub b_phi: f64,
    /// `B_psi = a_psi (b_psi - |psid|max) - |psidd_d|max`: the yaw acceleration a command within [-1, 1]
    /// can give at the largest rate.
    pub b_psi: f64,
}

/// The bounds for a vehicle whose tilt is bounded by `tilt_max_rad`.
pub fn heading_bounds(
    p: &PhysicalParams,
    d: &HeadingDesignInputs,
    tilt_max_rad: f64,
) -> HeadingBounds {
    HeadingBounds {
        b_y: (d.yddot_d_max + p.gravity_mps2 * tilt_max_rad.tan()).abs(),
        b_phi: p.tau_max_nm() / p.ixx_kgm2,
        b_psi: d.yaw.a_per_s * (d.yaw.b_rad_s - d.psid_max_rad_s.abs()) - d.psidd_d_max.abs(),
    }
}

/// Section 3.4 for the 3-D loops, in closed form as for the XZ loops.
pub fn design_heading(
    p: &PhysicalParams,
    d: &HeadingDesignInputs,
    tilt_max_rad: f64,
) -> Result<HeadingGains, String> {
    design_heading_within(p, d, tilt_max_rad, [1.0; 3])
}

/// Section 3.4 for the 3-D loops with each loop's `K1 + K3` at a fraction of its bound (y, phi, psi; each in
/// (0, 1]), as [`super::design::design_within`] for the XZ loops: every such set meets [`check_heading`].
pub fn design_heading_within(
    p: &PhysicalParams,
    d: &HeadingDesignInputs,
    tilt_max_rad: f64,
    fractions: [f64; 3],
) -> Result<HeadingGains, String> {
    let b = heading_bounds(p, d, tilt_max_rad);
    for (name, v) in [("B_y", b.b_y), ("B_phi", b.b_phi), ("B_psi", b.b_psi)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!(
                "{name} = {} is not positive: no yaw or lateral gains can avoid saturation (raise \
                 control_yaw, lower psid_max)",
                crate::text::number(v)
            ));
        }
    }
    for (name, v) in [("kp2", d.kp2), ("ky2", d.ky2), ("kf2", d.kf2)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!(
                "{name}: expected a finite number > 0, got {}",
                crate::text::number(v)
            ));
        }
    }
    super::design::check_fractions(&fractions)?;
    let [fy, fphi, fpsi] = fractions;
    // The roll loop is designed on the pitch loop's bound where that is the smaller (Ixx < Iyy on the
    // AR.Drone): it then asks the drone's symmetric attitude loops for what the pitch loop asks, and its own
    // bound B_phi holds with room.
    let b_t = p.tau_max_nm() / p.iyy_kgm2;
    Ok(HeadingGains {
        y: design_loop(fy * b.b_y, d.ky2, LoopForm::Horizontal),
        phi: design_loop(fphi * b.b_phi.min(b_t), d.kf2, LoopForm::Tanh),
        psi: design_loop(fpsi * b.b_psi, d.kp2, LoopForm::Tanh),
    })
}

/// The default 3-D gains: [`design_heading`] with the defaults for the AR.Drone's default `control_yaw`
/// and the default 12 degree tilt.
pub fn default_heading_gains() -> HeadingGains {
    let tilt = super::design::DEFAULT_THETA_MAX_DEG.to_radians();
    design_heading(
        &PhysicalParams::default(),
        &HeadingDesignInputs::default(),
        tilt,
    )
    .unwrap_or_else(|e| panic!("the default 3-D design is impossible: {e}"))
}

/// The 3-D gains a flight flies: [`design_heading`] for the drone's `control_yaw` and the flight's tilt
/// bound, else (a design that cannot be, which `gains check` reports) the defaults.
pub fn heading_gains_for(
    p: &PhysicalParams,
    control_yaw_rad_s: f64,
    tilt_max_rad: f64,
) -> HeadingGains {
    design_heading(
        p,
        &HeadingDesignInputs::for_control_yaw(control_yaw_rad_s),
        tilt_max_rad,
    )
    .unwrap_or_else(|_| default_heading_gains())
}

/// The 3-D gains a flight with `gains` flies on a drone whose full yaw command turns at `control_yaw_rad_s`:
/// the gains file's `[y]`, `[phi]`, `[psi]` where it sets them, else [`heading_gains_for`] the vehicle, that
/// `control_yaw` and the tilt bound.
pub fn gains_for_flight(
    gains: &Gains,
    p: &PhysicalParams,
    control_yaw_rad_s: f64,
    tilt_max_rad: f64,
) -> HeadingGains {
    gains
        .heading()
        .unwrap_or_else(|| heading_gains_for(p, control_yaw_rad_s, tilt_max_rad))
}

/// The 3-D gains a flight of mission `m` with `gains` flies: [`gains_for_flight`] for its vehicle, its
/// `[drone]`'s `control_yaw` and its tilt bound (the one place the ideal flights, the metrics' certificate and
/// the window's panel take them from; a link flight with another drone profile designs for that profile's).
pub fn gains_for_mission(m: &crate::mission::Mission, gains: &Gains) -> HeadingGains {
    gains_for_flight(
        gains,
        &m.params,
        m.drone.control_yaw,
        m.control.theta_max_rad(),
    )
}

/// Whether `g` is certified for mission `m`: its XZ loops ([`super::design::certify`]) and, where the set
/// carries its own 3-D loops, those too, for the mission's vehicle, its drone's `control_yaw` and its tilt
/// bound (loops it does not carry are designed for the drone, certified by construction). The error names
/// the first condition that fails, with both sides.
///
/// Under the full-state law, its own conditions ([`super::full_state::design::certify`]) on the set with the
/// 3-D loops the flight flies.
pub fn certify_for_mission(g: &Gains, m: &crate::mission::Mission) -> Result<(), String> {
    if m.control.law == crate::params::ControlLaw::FullState {
        use super::full_state::design as fs;
        let (d, hd) = fs::inputs_for(m);
        return fs::certify(g, &gains_for_mission(m, g), &m.params, &d, &hd);
    }
    super::design::certify(g, &m.params, &super::design::inputs_for(m))?;
    let Some(h) = g.heading() else {
        return Ok(());
    };
    match broken_heading_bound(
        &h,
        &m.params,
        m.drone.control_yaw,
        m.control.theta_max_rad(),
    ) {
        None => Ok(()),
        Some(c) => Err(format!(
            "{} for the drone's control_yaw of {} rad/s",
            c.broken(),
            crate::text::number(m.drone.control_yaw),
        )),
    }
}

/// The first section-3.4 bound the 3-D loops `g` break on vehicle `p` for a drone whose full yaw command
/// turns at `control_yaw_rad_s`, with tilt bound `tilt_max_rad`; what a flight's certificate and the
/// pre-flight check both ask.
pub fn broken_heading_bound(
    g: &HeadingGains,
    p: &PhysicalParams,
    control_yaw_rad_s: f64,
    tilt_max_rad: f64,
) -> Option<Condition> {
    let d = HeadingDesignInputs::for_control_yaw(control_yaw_rad_s);
    Condition::first_broken_bound(check_heading(g, p, &d, tilt_max_rad))
}

/// Every section-3.4 condition on the 3-D loops.
pub fn check_heading(
    g: &HeadingGains,
    p: &PhysicalParams,
    d: &HeadingDesignInputs,
    tilt_max_rad: f64,
) -> Vec<Condition> {
    let b = heading_bounds(p, d, tilt_max_rad);
    let mut out = Vec::with_capacity(9);
    out.extend(check_loop(
        "y",
        &g.y,
        LoopForm::Horizontal,
        b.b_y,
        [
            "Ky3 = Ky1^2 / 4",
            "Ky1 + Ky3 = sqrt(4 Ky3 Ky4) / Ky2",
            "Ky1 + Ky3 <= B_y",
        ],
    ));
    out.extend(check_loop(
        "phi",
        &g.phi,
        LoopForm::Tanh,
        b.b_phi,
        [
            "Kf3 = Kf1^2 / 4",
            "Kf3^2 / Kf4 = (Kf1^2 / Kf2)^2 / 4",
            "Kf1 + Kf3 <= B_phi",
        ],
    ));
    out.extend(check_loop(
        "psi",
        &g.psi,
        LoopForm::Tanh,
        b.b_psi,
        [
            "Kp3 = Kp1^2 / 4",
            "Kp3^2 / Kp4 = (Kp1^2 / Kp2)^2 / 4",
            "Kp1 + Kp3 <= B_psi",
        ],
    ));
    out
}

/// The linearised error dynamics of a tanh loop (eqs. 8, 9, 13): `A = [[0, 1], [-K3^2/K4, -K1^2/K2]]`.
pub fn tanh_error_matrix(g: &LoopGains) -> Matrix2<f64> {
    Matrix2::new(0.0, 1.0, -g.k3 * g.k3 / g.k4, -g.k1 * g.k1 / g.k2)
}

/// `V_psi = Kp4 ln cosh(Kp3/Kp4 epsi) + epsid^2 / 2` (eq. 9's V).
pub fn v_psi(g: &LoopGains, epsi: f64, epsid: f64) -> f64 {
    lyapunov::v_tanh_loop(g, epsi, epsid)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::design;

    #[test]
    fn the_heading_frame_rotates_with_psi_and_back() {
        let (l, t) = heading_frame(std::f64::consts::FRAC_PI_2, 1.0, 0.0);
        // Heading +y: a point ahead on +x is to the right (negative cross-track).
        assert!(l.abs() < 1e-12 && (t + 1.0).abs() < 1e-12);
        // A rotation: lengths kept, and turning back by -psi undoes it.
        let (l, t) = heading_frame(0.7, 0.3, -2.0);
        assert!((l.hypot(t) - 0.3f64.hypot(2.0)).abs() < 1e-12);
        let (ax, ay) = heading_frame(-0.7, l, t);
        assert!((ax - 0.3).abs() < 1e-12 && (ay + 2.0).abs() < 1e-12);
        // At psi = 0 the identity, bit for bit.
        assert_eq!(heading_frame(0.0, 1.25, -0.5), (1.25, -0.5));
    }

    #[test]
    fn the_yaw_command_gives_the_asked_acceleration_on_the_model() {
        let m = YawModel::default();
        let (eta, psid) = (0.8, 0.3);
        let u = m.command(eta, psid);
        let psidd = m.a_per_s * (m.b_rad_s * u - psid);
        assert!((psidd - eta).abs() < 1e-12);
        // The exact advance matches a fine Euler integration.
        let (mut p, mut r) = (0.0, psid);
        for _ in 0..100_000 {
            r += m.a_per_s * (m.b_rad_s * u - r) * 1e-6;
            p += r * 1e-6;
        }
        let (p2, r2) = m.advance(0.0, psid, u, 0.1);
        assert!(
            (p - p2).abs() < 1e-6 && (r - r2).abs() < 1e-6,
            "{p} {p2} {r} {r2}"
        );
    }

    #[test]
    fn the_3d_design_meets_its_conditions_and_the_yaw_bound_keeps_the_command_within_one() {
        let p = PhysicalParams::default();
        let d = HeadingDesignInputs::default();
        let tilt = design::DEFAULT_THETA_MAX_DEG.to_radians();
        let g = design_heading(&p, &d, tilt).unwrap();
        for c in check_heading(&g, &p, &d, tilt) {
            assert!(c.holds(), "{}", c.describe());
        }
        // B_psi = 10 (1.745 - 0.8725) = 8.725; Kp1 = 2 (sqrt(9.725) - 1).
        assert!((g.psi.k1 - 2.0 * (9.725f64.sqrt() - 1.0)).abs() < 1e-12);
        // At the largest rate and the largest eta_psi the command is exactly one.
        let u = d.yaw.command(g.psi.k1 + g.psi.k3, d.psid_max_rad_s);
        assert!((u - 1.0).abs() < 1e-12, "{u}");
        // A control_yaw too small for the rate bound is refused.
        let slow = HeadingDesignInputs {
            psid_max_rad_s: 2.0,
            ..d
        };
        assert!(
            design_heading(&p, &slow, tilt)
                .unwrap_err()
                .contains("B_psi")
        );
    }

    #[test]
    fn the_linear_zone_matrices_are_hurwitz_with_positive_p() {
        let g = default_heading_gains();
        for a in [
            tanh_error_matrix(&g.psi),
            tanh_error_matrix(&g.phi),
            lyapunov::x_error_matrix(&g.y),
        ] {
            let p = lyapunov::solve_lyapunov(&a).unwrap();
            let e = p.symmetric_eigen().eigenvalues;
            assert!(e.iter().all(|v| *v > 0.0), "{p}");
            let r = a.transpose() * p + p * a + Matrix2::identity();
            assert!(r.norm() < 1e-9);
        }
    }
}
