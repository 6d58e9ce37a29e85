//! Section 3.4 for the full-state law: its conditions on a gain set, and a design that meets them in closed
//! form, as [`crate::control::design`] does for the switch (docs/controller.md, "The full-state law's
//! design").
//!
//! The loops are the switch's (z and theta as eqs. 8 and 13, x and y of eq. 18's form, roll and yaw as the
//! 3-D loops), each with its two critical-damping equalities. Flying them at once changes three bounds:
//! - **Thrust within `u_max`.** Eq. 7 over both tilts, `u = m (eta_z + g) / (cos(theta) cos(phi))`, at the
//!   tilt bound on both axes: `Kz1 + Kz3 <= B_zu = (a cos^2(theta_max) - 1) g - |zddot_d|max`.
//! - **Thrust positive.** The law floors the lift `eta_z + g` at [`LIFT_FLOOR`] `g`; never reaching it needs
//!   `Kz1 + Kz3 <= B_zl = (1 - LIFT_FLOOR) g - |zddot_d|max`.
//! - **Tilt within `euler_angle_max`, whatever the heading.** Pitch and roll point the heading-rotated
//!   `(eta_x, eta_y)`: `|theta_d| <= atan(|eta_h| / (eta_z + g))` and so is `|phi_d|`, so at hover both stay
//!   within `theta_max` when `|eta_h| <= B_h = g tan(theta_max)`:
//!   `sqrt((Kx1 + Kx3 + |xddot_d|max)^2 + (Ky1 + Ky3 + |yddot_d|max)^2) <= B_h` (the switch's B_x is the same
//!   bound for one axis at a time). The design splits it evenly: each axis `B_h / sqrt(2)` less its
//!   reference acceleration.
//!
//! Every drone input is then within [-1, 1] by construction: pitch and roll are `theta_d / theta_max`, the
//! yaw command is the yaw loop's within `B_psi`, the vertical speed follows the thrust within its bound.

use super::super::design::{
    self, Condition, DesignInputs, LoopForm, Relation, check_fractions, check_loop, design_loop,
};
use super::super::gains::{Gains, LoopGains};
use super::super::heading::{self, HeadingDesignInputs, HeadingGains};
use crate::params::{ControlLaw, PhysicalParams};

/// The fraction of `g` the full-state law keeps as its least lift `eta_z + g` (so that the tilt it asks
/// for is always defined and the thrust positive).
pub const LIFT_FLOOR: f64 = 0.1;

/// The full-state law's saturated-zone bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullStateBounds {
    /// `B_zu = (a cos^2(theta_max) - 1) g - |zddot_d|max`: the thrust within `u_max` at both tilt bounds.
    pub b_z_thrust: f64,
    /// `B_zl = (1 - LIFT_FLOOR) g - |zddot_d|max`: the lift never under its floor.
    pub b_z_lift: f64,
    /// `B_t = tau_max / Iyy + |thetaddot_d|max`, as the switch's.
    pub b_t: f64,
    /// `B_h = g tan(theta_max)`: the horizontal acceleration both tilts give at hover.
    pub b_h: f64,
    /// `B_phi = tau_max / Ixx`, as the switch's roll loop.
    pub b_phi: f64,
    /// `B_psi`, as the switch's yaw loop.
    pub b_psi: f64,
}

impl FullStateBounds {
    /// The altitude loop's bound: the smaller of the thrust's two.
    pub fn b_z(&self) -> f64 {
        self.b_z_thrust.min(self.b_z_lift)
    }
}

/// The bounds for vehicle `p`, the XZ design inputs `d` (thrust-to-weight, tilt bound, reference
/// accelerations) and the 3-D ones `hd` (yaw model, |yddot_d|max).
pub fn bounds(p: &PhysicalParams, d: &DesignInputs, hd: &HeadingDesignInputs) -> FullStateBounds {
    let g = p.gravity_mps2;
    let xz = design::bounds(p, d);
    let three_d = heading::heading_bounds(p, hd, d.theta_max_rad);
    FullStateBounds {
        b_z_thrust: (d.a * d.theta_max_rad.cos().powi(2) - 1.0) * g - d.zddot_d_max.abs(),
        b_z_lift: (1.0 - LIFT_FLOOR) * g - d.zddot_d_max.abs(),
        b_t: xz.b_t,
        b_h: g * d.theta_max_rad.tan(),
        b_phi: three_d.b_phi,
        b_psi: three_d.b_psi,
    }
}

/// The natural frequency the full-state law's default design gives the three translation loops' linear
/// zones, rad/s: they are flown at once and respond alike (the switch's defaults: altitude 2.1, horizontal
/// 1.1 rad/s; on the ideal model the orbit is tracked at 0.34 mm RMS at 2 rad/s, 1.37 mm at 1.1 rad/s and
/// 7.8 mm with the switch's free gains on the smaller horizontal bound).
pub const LINEAR_ZONE_RAD_S: f64 = 2.0;

/// `d` and `hd` with the free gains Kz2, Kx2 and Ky2 that put each translation loop's linear zone at
/// [`LINEAR_ZONE_RAD_S`] with its `K1 + K3` on its full-state bound: `Kz1^2 / (2 Kz2)` for z (eq. 8's
/// form), `K2 (K1 + K3) / 2` for x and y (eq. 18's); the rest as given. Where a bound is not positive the
/// inputs are returned as given (the design then says why).
pub fn default_inputs(
    p: &PhysicalParams,
    d: &DesignInputs,
    hd: &HeadingDesignInputs,
) -> (DesignInputs, HeadingDesignInputs) {
    let b = bounds(p, d, hd);
    let w = LINEAR_ZONE_RAD_S;
    let (mut d, mut hd) = (*d, *hd);
    let kz1 = design_loop(b.b_z(), 1.0, LoopForm::Tanh).k1;
    let b_x = b.b_h / std::f64::consts::SQRT_2 - d.xddot_d_max.abs();
    let b_y = b.b_h / std::f64::consts::SQRT_2 - hd.yddot_d_max.abs();
    if kz1.is_finite() && kz1 > 0.0 {
        d.kz2 = kz1 * kz1 / (2.0 * w);
    }
    if b_x.is_finite() && b_x > 0.0 {
        d.kx2 = 2.0 * w / b_x;
    }
    if b_y.is_finite() && b_y > 0.0 {
        hd.ky2 = 2.0 * w / b_y;
    }
    (d, hd)
}

/// The full-state design with every loop's `K1 + K3` on its bound.
pub fn design(
    p: &PhysicalParams,
    d: &DesignInputs,
    hd: &HeadingDesignInputs,
) -> Result<Gains, String> {
    design_within(p, d, hd, [1.0; 3], [1.0; 3])
}

/// The full-state design with each loop's `K1 + K3` at a fraction of its bound: `xz` for z, theta, x and
/// `three_d` for y, phi, psi, each in (0, 1]; x and y each take their fraction of `B_h / sqrt(2)` less their
/// reference acceleration. Every such set meets every condition of [`check`] for the same inputs. The
/// result carries all six loops and says its law (`law = "full-state"`).
pub fn design_within(
    p: &PhysicalParams,
    d: &DesignInputs,
    hd: &HeadingDesignInputs,
    xz: [f64; 3],
    three_d: [f64; 3],
) -> Result<Gains, String> {
    d.validate()?;
    check_fractions(&xz)?;
    check_fractions(&three_d)?;
    let b = bounds(p, d, hd);
    let b_x = b.b_h / std::f64::consts::SQRT_2 - d.xddot_d_max.abs();
    let b_y = b.b_h / std::f64::consts::SQRT_2 - hd.yddot_d_max.abs();
    for (name, v) in [
        ("B_z (the smaller of B_zu and B_zl)", b.b_z()),
        ("B_t", b.b_t),
        ("B_h / sqrt(2) - |xddot_d|max", b_x),
        ("B_h / sqrt(2) - |yddot_d|max", b_y),
        ("B_phi", b.b_phi),
        ("B_psi", b.b_psi),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!(
                "{name} = {} is not positive: no full-state gains can avoid saturation (raise a, or lower \
                 the reference accelerations or the yaw rate asked for)",
                crate::text::number(v)
            ));
        }
    }
    let [fz, ft, fx] = xz;
    let [fy, fphi, fpsi] = three_d;
    let mut g = Gains::planar(
        design_loop(fz * b.b_z(), d.kz2, LoopForm::Tanh),
        design_loop(ft * b.b_t, d.kt2, LoopForm::Tanh),
        design_loop(fx * b_x, d.kx2, LoopForm::Horizontal),
    )
    .with_heading(Some(HeadingGains {
        y: design_loop(fy * b_y, hd.ky2, LoopForm::Horizontal),
        // As the switch's roll loop: on the pitch loop's bound where that is the smaller (Ixx < Iyy on the
        // AR.Drone), so that it asks the drone's symmetric attitude loops for what the pitch loop asks (on
        // its own bound the emulator's roll command chattered at +-1 through the link's inversion).
        phi: design_loop(
            fphi * b.b_phi.min(p.tau_max_nm() / p.iyy_kgm2),
            hd.kf2,
            LoopForm::Tanh,
        ),
        psi: design_loop(fpsi * b.b_psi, hd.kp2, LoopForm::Tanh),
    }));
    g.law = Some(ControlLaw::FullState);
    g.validate().map_err(|(k, why)| {
        format!(
            "the full-state design overflows for these inputs ({k}: {why}): choose reference accelerations and \
             gains of physical size"
        )
    })?;
    Ok(g)
}

/// Every full-state condition on the XZ gains `g` and the 3-D loops `h`: each loop's critical-damping
/// equalities, the altitude loop's two thrust bounds, the pitch, roll and yaw loops' bounds, and the one
/// horizontal bound of x and y together.
pub fn check(
    g: &Gains,
    h: &HeadingGains,
    p: &PhysicalParams,
    d: &DesignInputs,
    hd: &HeadingDesignInputs,
) -> Vec<Condition> {
    let b = bounds(p, d, hd);
    let z_texts = [
        "Kz3 = Kz1^2 / 4",
        "Kz3^2 / Kz4 = (Kz1^2 / Kz2)^2 / 4",
        "Kz1 + Kz3 <= B_zu",
    ];
    let mut out: Vec<Condition> = check_loop("z", &g.z, LoopForm::Tanh, b.b_z_thrust, z_texts)
        .into_iter()
        .map(|mut c| {
            if c.relation == Relation::AtMost {
                c.meaning = "thrust within u_max at both tilt bounds";
            }
            c
        })
        .collect();
    out.push(Condition {
        loop_name: "z",
        text: "Kz1 + Kz3 <= B_zl",
        meaning: "thrust positive: the lift never at its floor",
        lhs: g.z.k1 + g.z.k3,
        rhs: b.b_z_lift,
        relation: Relation::AtMost,
    });
    // The pitch loop's conditions are the switch's (the same bound B_t).
    out.extend(
        design::check(g, p, d)
            .into_iter()
            .filter(|c| c.loop_name == "theta"),
    );
    // x and y: their equalities as the switch's; their bound is the one below, together.
    let equalities = |name: &'static str, l: &LoopGains, texts: [&'static str; 3]| {
        check_loop(name, l, LoopForm::Horizontal, f64::INFINITY, texts)
            .into_iter()
            .filter(|c| c.relation == Relation::Equal)
    };
    out.extend(equalities(
        "x",
        &g.x,
        ["Kx3 = Kx1^2 / 4", "Kx1 + Kx3 = sqrt(4 Kx3 Kx4) / Kx2", ""],
    ));
    out.extend(equalities(
        "y",
        &h.y,
        ["Ky3 = Ky1^2 / 4", "Ky1 + Ky3 = sqrt(4 Ky3 Ky4) / Ky2", ""],
    ));
    out.push(Condition {
        loop_name: "xy",
        text: "|eta_h|max <= B_h",
        meaning: "pitch and roll within theta_max at any heading; |eta_h|max = |(Kx1 + Kx3 + |xddot_d|max, \
                  Ky1 + Ky3 + |yddot_d|max)|",
        lhs: (g.x.k1 + g.x.k3 + d.xddot_d_max.abs())
            .hypot(h.y.k1 + h.y.k3 + hd.yddot_d_max.abs()),
        rhs: b.b_h,
        relation: Relation::AtMost,
    });
    // The roll and yaw loops' are the switch's 3-D loops' (the same B_phi and B_psi).
    out.extend(
        heading::check_heading(h, p, hd, d.theta_max_rad)
            .into_iter()
            .filter(|c| c.loop_name == "phi" || c.loop_name == "psi"),
    );
    out
}

/// The 3-D loops a full-state flight of `g` flies: `g`'s own, else those of the full-state design for `p`,
/// `d` and `hd` (or why it cannot be made).
pub fn heading_of(
    g: &Gains,
    p: &PhysicalParams,
    d: &DesignInputs,
    hd: &HeadingDesignInputs,
) -> Result<HeadingGains, String> {
    match g.heading() {
        Some(h) => Ok(h),
        None => design(p, d, hd)?
            .heading()
            .ok_or_else(|| "the full-state design gave no 3-D loops".to_owned()),
    }
}

/// Whether the gains `g` with the 3-D loops `h` are certified for the full-state law: every gain finite and
/// > 0 and every bound of [`check`] held; the error names the first that is not, with both sides.
pub fn certify(
    g: &Gains,
    h: &HeadingGains,
    p: &PhysicalParams,
    d: &DesignInputs,
    hd: &HeadingDesignInputs,
) -> Result<(), String> {
    g.validate().map_err(|(k, why)| format!("{k}: {why}"))?;
    g.with_heading(Some(*h))
        .validate()
        .map_err(|(k, why)| format!("{k}: {why}"))?;
    match Condition::first_broken_bound(check(g, h, p, d, hd)) {
        None => Ok(()),
        Some(c) => Err(format!(
            "{} for the full-state law, a = {}, theta_max = {} deg",
            c.broken(),
            crate::text::number(d.a),
            crate::text::number(d.theta_max_rad.to_degrees()),
        )),
    }
}

/// The inputs of mission `m`'s flight for the full-state design: its vehicle's, its tilt bound and its
/// drone's `control_yaw`, the references' default bounds otherwise.
pub fn inputs_for(m: &crate::mission::Mission) -> (DesignInputs, HeadingDesignInputs) {
    (
        design::inputs_for(m),
        HeadingDesignInputs::for_control_yaw(m.drone.control_yaw),
    )
}

/// The gains a full-state flight of mission `m` flies when no gains file is given: [`design`] for its
/// vehicle, tilt bound and drone with the [`default_inputs`] free gains (the defaults' design where that one
/// cannot be, which `gains check` says).
pub fn default_gains_for(m: &crate::mission::Mission) -> Gains {
    let (d, hd) = inputs_for(m);
    let (d, hd) = default_inputs(&m.params, &d, &hd);
    design(&m.params, &d, &hd).unwrap_or_else(|_| default_gains())
}

/// The full-state design for the AR.Drone with every design input at its default and the
/// [`default_inputs`] free gains (`gains design --law full-state`).
pub fn default_gains() -> Gains {
    let p = PhysicalParams::default();
    let (d, hd) = default_inputs(
        &p,
        &DesignInputs::default(),
        &HeadingDesignInputs::default(),
    );
    design(&p, &d, &hd)
        .unwrap_or_else(|e| panic!("the default full-state design is impossible: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_design_meets_its_own_conditions_at_any_fraction() {
        let p = PhysicalParams::default();
        let (d, hd) = (DesignInputs::default(), HeadingDesignInputs::default());
        for f in [1.0, 0.6, 0.2] {
            let g = design_within(&p, &d, &hd, [f, 1.0, f], [1.0, f, f]).unwrap();
            let h = g.heading().unwrap();
            for c in check(&g, &h, &p, &d, &hd) {
                assert!(c.holds(), "fraction {f}: {}", c.describe());
            }
        }
        // On the bound: the horizontal condition holds with equality.
        let g = design(&p, &d, &hd).unwrap();
        let h = g.heading().unwrap();
        let c = check(&g, &h, &p, &d, &hd)
            .into_iter()
            .find(|c| c.loop_name == "xy")
            .unwrap();
        assert!((c.lhs - c.rhs).abs() < 1e-9 * c.rhs, "{}", c.describe());
    }

    #[test]
    fn the_switchs_gains_break_the_full_state_laws_tilt_and_lift_bounds() {
        // The switch's x and y loops each take a whole B_x: flown together at 45 degrees of heading they ask
        // for sqrt(2) of the tilt. Its altitude loop may ask for more than g downward.
        let p = PhysicalParams::default();
        let (d, hd) = (DesignInputs::default(), HeadingDesignInputs::default());
        let g = crate::control::default_gains();
        let h = heading::default_heading_gains();
        let broken: Vec<_> = check(&g, &h, &p, &d, &hd)
            .into_iter()
            .filter(|c| c.is_bound() && !c.holds())
            .map(|c| c.text)
            .collect();
        assert!(broken.contains(&"Kz1 + Kz3 <= B_zl"), "{broken:?}");
        assert!(broken.contains(&"|eta_h|max <= B_h"), "{broken:?}");
        let why = certify(&g, &h, &p, &d, &hd).unwrap_err();
        assert!(why.contains("full-state"), "{why}");
    }

    #[test]
    fn the_default_free_gains_put_each_translation_loop_at_the_same_linear_zone() {
        let g = default_gains();
        let h = g.heading().unwrap();
        let w_z = g.z.k1 * g.z.k1 / (2.0 * g.z.k2);
        let w_x = g.x.k2 * (g.x.k1 + g.x.k3) / 2.0;
        let w_y = h.y.k2 * (h.y.k1 + h.y.k3) / 2.0;
        for w in [w_z, w_x, w_y] {
            assert!((w - LINEAR_ZONE_RAD_S).abs() < 1e-9, "{w_z} {w_x} {w_y}");
        }
        // Its own conditions hold.
        let (p, d, hd) = (
            PhysicalParams::default(),
            DesignInputs::default(),
            HeadingDesignInputs::default(),
        );
        assert_eq!(certify(&g, &h, &p, &d, &hd), Ok(()));
    }

    #[test]
    fn an_impossible_vehicle_is_refused_with_the_bound_named() {
        let p = PhysicalParams::default();
        let d = DesignInputs {
            a: 1.0,
            ..DesignInputs::default()
        };
        let why = design(&p, &d, &HeadingDesignInputs::default()).unwrap_err();
        assert!(why.contains("B_z"), "{why}");
    }

    #[test]
    fn a_design_keeps_its_bounds_on_the_desired_tilt_when_flown_through_the_law() {
        // The designed x and y loops, saturated at 45 degrees of heading with the lift at hover: the tilt
        // the law asks for is within theta_max on both axes.
        let p = PhysicalParams::default();
        let (d, hd) = (DesignInputs::default(), HeadingDesignInputs::default());
        let g = design(&p, &d, &hd).unwrap();
        let h = g.heading().unwrap();
        let eta_x = g.x.k1 + g.x.k3 + d.xddot_d_max;
        let eta_y = h.y.k1 + h.y.k3 + hd.yddot_d_max;
        for psi in [0.0, 0.3, std::f64::consts::FRAC_PI_4, 2.0] {
            let (s, c) = f64::sin_cos(psi);
            let a_long = eta_x * c + eta_y * s;
            let a_lat = -eta_x * s + eta_y * c;
            let theta_d = a_long.atan2(p.gravity_mps2);
            let phi_d = (a_lat * theta_d.cos()).atan2(p.gravity_mps2);
            let tol = 1e-12;
            assert!(
                theta_d.abs() <= d.theta_max_rad + tol,
                "psi {psi}: theta_d {theta_d}"
            );
            assert!(
                phi_d.abs() <= d.theta_max_rad + tol,
                "psi {psi}: phi_d {phi_d}"
            );
        }
    }
}
