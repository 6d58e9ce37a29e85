//! Gain selection of section 3.4, solved in closed form (see docs/controller.md), and the check of a
//! gain set against the section's conditions.
//!
//! Each loop has the structure `e'' + K1 tanh(.) + K3 tanh(.) = 0`. The paper asks for a critically damped
//! response in the linear zone, the same in the saturated zone, and no actuator saturation:
//! - saturated zone: `K3 = K1^2 / 4`;
//! - the bound `K1 + K3 <= B` holds with equality, so `K1 = 2 (sqrt(1 + B) - 1)`;
//! - linear zone: `K4 = K2^2 / 4` for z and theta, `Kx4 = (Kx2 (Kx1 + Kx3))^2 / (4 Kx3)` for x;
//!   `K2` is free and sets the speed of the linear zone.

use serde::{Deserialize, Serialize};

use super::gains::{Gains, LoopGains};
use crate::params::PhysicalParams;

/// Inputs of the section-3.4 design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DesignInputs {
    /// Thrust-to-weight ratio a (`u_max = a m g`).
    pub a: f64,
    /// Bound on the pitch, rad.
    pub theta_max_rad: f64,
    /// Largest |zddot_d| of the references to be flown, m/s^2.
    pub zddot_d_max: f64,
    /// Largest |xddot_d| of the references to be flown, m/s^2.
    pub xddot_d_max: f64,
    /// Largest |thetaddot_d|, rad/s^2.
    pub thetaddot_d_max: f64,
    /// Free gain Kz2.
    pub kz2: f64,
    /// Free gain Kt2.
    pub kt2: f64,
    /// Free gain Kx2.
    pub kx2: f64,
}

/// Default pitch bound of the design, degrees: the AR.Drone's default `control:euler_angle_max`.
pub const DEFAULT_THETA_MAX_DEG: f64 = 12.0;

impl Default for DesignInputs {
    fn default() -> Self {
        Self {
            a: 2.5,
            theta_max_rad: DEFAULT_THETA_MAX_DEG.to_radians(),
            // The paper's two references: the ellipse peaks at 3 (pi/60)^2 = 0.008 m/s^2 in x;
            // 0.1 m/s^2 leaves room for smoothed set-point transitions.
            zddot_d_max: 0.1,
            xddot_d_max: 0.1,
            thetaddot_d_max: 0.0,
            // Linear-zone natural frequencies: altitude Kz1^2 / (2 Kz2) = 2.1 rad/s,
            // pitch Kt1^2 / (2 Kt2) = 11 rad/s, horizontal Kx2 (Kx1 + Kx3) / 2 = 1.1 rad/s.
            kz2: 8.0,
            kt2: 6.0,
            kx2: 1.0,
        }
    }
}

impl DesignInputs {
    /// Checks that every input is finite, positive where it must be, and that theta_max is below 90 degrees.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("a", self.a),
            ("theta_max", self.theta_max_rad),
            ("kz2", self.kz2),
            ("kt2", self.kt2),
            ("kx2", self.kx2),
        ];
        for (n, v) in positive {
            if !v.is_finite() || v <= 0.0 {
                return Err(format!(
                    "{n}: expected a finite number > 0, got {}",
                    crate::text::number(v)
                ));
            }
        }
        for (n, v) in [
            ("zddot-max", self.zddot_d_max),
            ("xddot-max", self.xddot_d_max),
            ("thetaddot-max", self.thetaddot_d_max),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(format!(
                    "{n}: expected a finite number >= 0, got {}",
                    crate::text::number(v)
                ));
            }
        }
        if self.theta_max_rad >= std::f64::consts::FRAC_PI_2 {
            return Err(format!(
                "theta_max: expected below 90 degrees, got {} deg",
                self.theta_max_rad.to_degrees()
            ));
        }
        Ok(())
    }
}

/// The saturated-zone bounds B_z, B_t, B_x of section 3.4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// `B_z = (a cos(theta_max) - 1) g - |zddot_d,max|`.
    pub b_z: f64,
    /// `B_t = tau_max / Iyy + |thetaddot_d,max|` with `tau_max = 2 k1 u_max / 4`.
    pub b_t: f64,
    /// `B_x = |xddot_d,max + (eta_z + g) tan(theta_max)|`, with eta_z = 0 (hover).
    pub b_x: f64,
}

/// The bounds for a vehicle and design inputs.
pub fn bounds(p: &PhysicalParams, d: &DesignInputs) -> Bounds {
    let g = p.gravity_mps2;
    let u_max = d.a * p.mass_kg * g;
    let tau_max = 2.0 * p.k1_m * u_max / 4.0;
    Bounds {
        b_z: (d.a * d.theta_max_rad.cos() - 1.0) * g - d.zddot_d_max.abs(),
        b_t: tau_max / p.iyy_kgm2 + d.thetaddot_d_max.abs(),
        b_x: (d.xddot_d_max + g * d.theta_max_rad.tan()).abs(),
    }
}

/// The K1 that puts `K1 + K1^2 / 4` exactly on the bound B.
fn k1_at_bound(b: f64) -> f64 {
    2.0 * ((1.0 + b).sqrt() - 1.0)
}

/// The form of a loop's law, which decides how its K4 follows from the others in the linear zone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopForm {
    /// `K1 tanh(K1/K2 edot) + K3 tanh(K3/K4 e)` (eqs. 8 and 13): `K4 = K2^2 / 4`.
    Tanh,
    /// `K1 tanh(K2 edot) + K3 tanh(K2 edot + K4 e)` (eq. 18): `K4 = (K2 (K1 + K3))^2 / (4 K3)`.
    Horizontal,
}

/// One loop of section 3.4: `K1 + K1^2 / 4` exactly on `bound` (the saturated zone critically damped with
/// `K3 = K1^2 / 4`), `K2` free, and `K4` from the linear zone's critical damping for the loop's `form`.
pub fn design_loop(bound: f64, k2: f64, form: LoopForm) -> LoopGains {
    let k1 = k1_at_bound(bound);
    let k3 = k1 * k1 / 4.0;
    let k4 = match form {
        LoopForm::Tanh => k2 * k2 / 4.0,
        LoopForm::Horizontal => (k2 * (k1 + k3)).powi(2) / (4.0 * k3),
    };
    LoopGains { k1, k2, k3, k4 }
}

/// Section 3.4 in closed form. Fails if a bound is not positive (e.g. `a cos(theta_max) <= 1`).
pub fn design(p: &PhysicalParams, d: &DesignInputs) -> Result<Gains, String> {
    design_within(p, d, [1.0; 3])
}

/// Section 3.4 with each loop's `K1 + K3` at a fraction of its bound instead of on it (z, theta, x; each in
/// (0, 1]): `K1 + K1^2 / 4 = f B`, the rest from the critical-damping equalities. Every such set satisfies
/// every condition of [`check`] for the same inputs (the bound holds with room `(1 - f) B`).
pub fn design_within(
    p: &PhysicalParams,
    d: &DesignInputs,
    fractions: [f64; 3],
) -> Result<Gains, String> {
    d.validate()?;
    check_fractions(&fractions)?;
    let [fz, ft, fx] = fractions;
    let b = bounds(p, d);
    for (name, v) in [("B_z", b.b_z), ("B_t", b.b_t), ("B_x", b.b_x)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!(
                "{name} = {} is not positive: no gains can avoid saturation (raise a, lower theta_max or the reference accelerations)",
                crate::text::number(v)
            ));
        }
    }
    let z = design_loop(fz * b.b_z, d.kz2, LoopForm::Tanh);
    let theta = design_loop(ft * b.b_t, d.kt2, LoopForm::Tanh);
    let x = design_loop(fx * b.b_x, d.kx2, LoopForm::Horizontal);
    let g = Gains::planar(z, theta, x);
    // Inputs at the edge of the floats (a bound of 1e308) overflow the closed form.
    g.validate().map_err(|(k, why)| {
        format!(
            "the design overflows for these inputs ({k}: {why}; B_z = {}, B_t = {}, B_x = {}): choose reference \
             accelerations and gains of physical size",
            crate::text::number(b.b_z),
            crate::text::number(b.b_t),
            crate::text::number(b.b_x)
        )
    })?;
    Ok(g)
}

/// Each bound fraction of [`design_within`] (and of the 3-D loops' design) must be in (0, 1].
pub(crate) fn check_fractions(fractions: &[f64]) -> Result<(), String> {
    match fractions
        .iter()
        .find(|f| !(f.is_finite() && **f > 0.0 && **f <= 1.0))
    {
        Some(f) => Err(format!(
            "a bound fraction must be in (0, 1], got {}",
            crate::text::number(*f)
        )),
        None => Ok(()),
    }
}

/// Whether a condition is an equality (a design choice: damping) or a bound (no actuator saturation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Relation {
    /// `lhs = rhs`, held to a relative tolerance of 1e-9.
    Equal,
    /// `lhs <= rhs`.
    AtMost,
}

/// One section-3.4 condition evaluated on a gain set.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    /// Loop: `z`, `theta`, `x`, the 3-D loops `y`, `phi`, `psi`, or `xy` (the full-state law's x and y together).
    pub loop_name: &'static str,
    /// The condition as written, e.g. `Kz3 = Kz1^2 / 4`.
    pub text: &'static str,
    /// What it ensures.
    pub meaning: &'static str,
    /// Left side.
    pub lhs: f64,
    /// Right side.
    pub rhs: f64,
    /// Equality or bound.
    pub relation: Relation,
}

impl Condition {
    /// Relative tolerance of the equalities.
    pub const EQ_TOL: f64 = 1e-9;

    /// Whether the condition holds: both sides finite (an infinite side holds nothing), and the relation.
    pub fn holds(&self) -> bool {
        if !(self.lhs.is_finite() && self.rhs.is_finite()) {
            return false;
        }
        match self.relation {
            Relation::Equal => {
                (self.lhs - self.rhs).abs()
                    <= Self::EQ_TOL * self.lhs.abs().max(self.rhs.abs()).max(1.0)
            }
            Relation::AtMost => self.lhs <= self.rhs * (1.0 + Self::EQ_TOL),
        }
    }

    /// Whether this is a bound (violations make `gains check` exit 1).
    pub fn is_bound(&self) -> bool {
        self.relation == Relation::AtMost
    }

    /// The first bound of `conditions` that does not hold.
    pub fn first_broken_bound(conditions: Vec<Condition>) -> Option<Condition> {
        conditions.into_iter().find(|c| c.is_bound() && !c.holds())
    }

    /// A broken bound in words, both sides through the one formatter: `Kz1 + Kz3 <= B_z does not hold
    /// (15 > 14.08: no actuator saturation)`.
    pub fn broken(&self) -> String {
        format!(
            "{} does not hold ({} > {}: {})",
            self.text,
            crate::text::number(self.lhs),
            crate::text::number(self.rhs),
            self.meaning
        )
    }

    /// One line: loop, condition, both sides, held/violated.
    pub fn describe(&self) -> String {
        let op = match self.relation {
            Relation::Equal => "=",
            Relation::AtMost => "<=",
        };
        // Nine decimals where they mean something; a huge or infinite side in the one formatter (never a
        // 309-digit decimal).
        let side = |v: f64| {
            if v.is_finite() && v.abs() < 1e6 {
                format!("{v:.9}")
            } else {
                crate::text::number(v)
            }
        };
        format!(
            "[{}] {:<34} {:>14} {op:<2} {:<14} {:<8} ({})",
            self.loop_name,
            self.text,
            side(self.lhs),
            side(self.rhs),
            if self.holds() { "held" } else { "VIOLATED" },
            self.meaning
        )
    }
}

/// The three section-3.4 conditions of one loop: both critical-damping equalities and the bound; `texts` are
/// the conditions as written with the loop's own gain names.
pub fn check_loop(
    name: &'static str,
    l: &LoopGains,
    form: LoopForm,
    bound: f64,
    texts: [&'static str; 3],
) -> [Condition; 3] {
    let linear = match form {
        LoopForm::Tanh => (l.k3 * l.k3 / l.k4, (l.k1 * l.k1 / l.k2).powi(2) / 4.0),
        LoopForm::Horizontal => (l.k1 + l.k3, (4.0 * l.k3 * l.k4).sqrt() / l.k2),
    };
    [
        Condition {
            loop_name: name,
            text: texts[0],
            meaning: "critically damped, saturated zone",
            lhs: l.k3,
            rhs: l.k1 * l.k1 / 4.0,
            relation: Relation::Equal,
        },
        Condition {
            loop_name: name,
            text: texts[1],
            meaning: "critically damped, linear zone",
            lhs: linear.0,
            rhs: linear.1,
            relation: Relation::Equal,
        },
        Condition {
            loop_name: name,
            text: texts[2],
            meaning: "no actuator saturation",
            lhs: l.k1 + l.k3,
            rhs: bound,
            relation: Relation::AtMost,
        },
    ]
}

/// Every section-3.4 condition on `g`, for the vehicle `p` and design inputs `d`.
pub fn check(g: &Gains, p: &PhysicalParams, d: &DesignInputs) -> Vec<Condition> {
    let b = bounds(p, d);
    let mut out = Vec::with_capacity(9);
    out.extend(check_loop(
        "z",
        &g.z,
        LoopForm::Tanh,
        b.b_z,
        [
            "Kz3 = Kz1^2 / 4",
            "Kz3^2 / Kz4 = (Kz1^2 / Kz2)^2 / 4",
            "Kz1 + Kz3 <= B_z",
        ],
    ));
    out.extend(check_loop(
        "theta",
        &g.theta,
        LoopForm::Tanh,
        b.b_t,
        [
            "Kt3 = Kt1^2 / 4",
            "Kt3^2 / Kt4 = (Kt1^2 / Kt2)^2 / 4",
            "Kt1 + Kt3 <= B_t",
        ],
    ));
    out.extend(check_loop(
        "x",
        &g.x,
        LoopForm::Horizontal,
        b.b_x,
        [
            "Kx3 = Kx1^2 / 4",
            "Kx1 + Kx3 = sqrt(4 Kx3 Kx4) / Kx2",
            "Kx1 + Kx3 <= B_x",
        ],
    ));
    out
}

/// The design inputs of the flight a mission makes: its vehicle's thrust-to-weight ratio and its
/// controller's theta_max, the references' default bounds otherwise (what the window and `gains tune` use).
pub fn inputs_for(m: &crate::mission::Mission) -> DesignInputs {
    DesignInputs {
        a: m.params.thrust_to_weight,
        theta_max_rad: m.control.theta_max_rad(),
        ..DesignInputs::default()
    }
}

/// Whether `g` is certified for the vehicle `p` and design inputs `d`: every gain finite and > 0 (the
/// Lyapunov functions of eq. 5 need it) and every section-3.4 bound held (no actuator saturation). The
/// critical-damping equalities are the design's choice, not a condition of stability, and are not asked.
/// The error names the first gain or condition that fails, with both sides.
pub fn certify(g: &Gains, p: &PhysicalParams, d: &DesignInputs) -> Result<(), String> {
    g.validate().map_err(|(k, why)| format!("{k}: {why}"))?;
    match Condition::first_broken_bound(check(g, p, d)) {
        None => Ok(()),
        Some(c) => Err(format!(
            "{} for a = {}, theta_max = {} deg",
            c.broken(),
            crate::text::number(d.a),
            crate::text::number(d.theta_max_rad.to_degrees()),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn design_meets_its_own_conditions() {
        let p = PhysicalParams::default();
        let d = DesignInputs::default();
        let g = design(&p, &d).unwrap();
        for c in check(&g, &p, &d) {
            assert!(c.holds(), "{}", c.describe());
        }
    }

    #[test]
    fn impossible_bound_is_an_error() {
        let p = PhysicalParams::default();
        let d = DesignInputs {
            a: 1.0,
            ..Default::default()
        };
        assert!(design(&p, &d).unwrap_err().contains("B_z"));
    }
}
