//! The tuner's search space: the free gains and bound fractions a candidate is ([`RANGES`], [`RANGES_3D`]),
//! the gains each point designs (the switch's section 3.4, or the full-state law's own design), and the
//! shipped gains the candidates are measured against.

use crate::control::design::{self, DesignInputs};
use crate::control::{Gains, default_gains};
use crate::mission::Mission;
use crate::params::ControlLaw;

/// The ranges searched: Kz2, Kt2, Kx2 (log scale), then the three bound fractions.
pub const RANGES: [(&str, f64, f64); 6] = [
    ("kz2", 1.0, 24.0),
    ("kt2", 1.0, 24.0),
    ("kx2", 0.2, 4.0),
    ("fraction_z", 0.2, 1.0),
    ("fraction_theta", 0.2, 1.0),
    ("fraction_x", 0.2, 1.0),
];

/// The 3-D loops' ranges searched on a 3-D mission, after [`RANGES`]: Ky2, Kp2 (log scale), then the
/// cross-track and yaw loops' bound fractions.
pub const RANGES_3D: [(&str, f64, f64); 4] = [
    ("ky2", 0.2, 4.0),
    ("kp2", 0.5, 16.0),
    ("fraction_y", 0.2, 1.0),
    ("fraction_psi", 0.2, 1.0),
];

/// Whether a tune of mission `m` searches the 3-D loops too (a mission with `[switching]`, or one the
/// full-state law flies: it flies all six loops at once).
pub fn searches_3d(m: &Mission) -> bool {
    m.switching.is_some() || m.control.law == ControlLaw::FullState
}

/// The ranges searched for mission `m`: [`RANGES`], and [`RANGES_3D`] on a 3-D mission.
pub fn ranges(m: &Mission) -> Vec<(&'static str, f64, f64)> {
    let mut r = RANGES.to_vec();
    if searches_3d(m) {
        r.extend(RANGES_3D);
    }
    r
}

/// The gains a tune of mission `m` measures the candidates against: the shipped gains, with the 3-D loops a
/// flight of `m` designs for itself written out on a 3-D mission (so that every row carries the same gains).
///
/// Under the full-state law, its own default: the full-state design for the mission's vehicle and drone.
pub fn shipped_gains(m: &Mission) -> Gains {
    if m.control.law == ControlLaw::FullState {
        return crate::control::full_state::design::default_gains_for(m);
    }
    let g = default_gains();
    if searches_3d(m) {
        g.with_heading(Some(crate::control::heading::gains_for_mission(m, &g)))
    } else {
        g
    }
}

/// The design inputs and gains of a point of the unit cube (of [`ranges`]'s dimension for `m`).
pub fn candidate_gains(m: &Mission, x: &[f64]) -> Result<(DesignInputs, Vec<f64>, Gains), String> {
    let v: Vec<f64> = ranges(m)
        .iter()
        .enumerate()
        .map(|(k, (name, lo, hi))| {
            let u = x.get(k).copied().unwrap_or(0.5).clamp(0.0, 1.0);
            // The free gains on a log scale, the fractions linear.
            if name.starts_with('k') {
                (lo.ln() + u * (hi.ln() - lo.ln())).exp()
            } else {
                lo + u * (hi - lo)
            }
        })
        .collect();
    let d = DesignInputs {
        a: m.params.thrust_to_weight,
        theta_max_rad: m.control.theta_max_rad(),
        kz2: v[0],
        kt2: v[1],
        kx2: v[2],
        ..DesignInputs::default()
    };
    if m.control.law == ControlLaw::FullState {
        return full_state_candidate(m, d, v);
    }
    let mut g = design::design_within(&m.params, &d, [v[3], v[4], v[5]])?;
    // Certified by construction; checked all the same.
    if let Some(c) = design::check(&g, &m.params, &d)
        .into_iter()
        .find(|c| !c.holds())
    {
        return Err(format!("candidate fails section 3.4: {}", c.describe()));
    }
    if searches_3d(m) {
        use crate::control::heading;
        let hd = heading::HeadingDesignInputs {
            ky2: v[6],
            kp2: v[7],
            kf2: d.kt2,
            ..heading::HeadingDesignInputs::for_control_yaw(m.drone.control_yaw)
        };
        let tilt = m.control.theta_max_rad();
        let h = heading::design_heading_within(&m.params, &hd, tilt, [v[8], v[4], v[9]])?;
        if let Some(c) = heading::check_heading(&h, &m.params, &hd, tilt)
            .into_iter()
            .find(|c| !c.holds())
        {
            return Err(format!(
                "candidate fails section 3.4 (3-D loops): {}",
                c.describe()
            ));
        }
        g = g.with_heading(Some(h));
    }
    Ok((d, v, g))
}

/// A candidate of the full-state law's own space: the same free gains and fractions, designed by
/// [`crate::control::full_state::design::design_within`] (x and y share the one horizontal bound; the roll
/// loop takes the pitch loop's fraction and Kt2), checked against its conditions.
fn full_state_candidate(
    m: &Mission,
    d: DesignInputs,
    v: Vec<f64>,
) -> Result<(DesignInputs, Vec<f64>, Gains), String> {
    use crate::control::full_state::design as fs;
    let hd = crate::control::heading::HeadingDesignInputs {
        ky2: v[6],
        kp2: v[7],
        kf2: d.kt2,
        ..crate::control::heading::HeadingDesignInputs::for_control_yaw(m.drone.control_yaw)
    };
    let g = fs::design_within(&m.params, &d, &hd, [v[3], v[4], v[5]], [v[8], v[4], v[9]])?;
    let h = g
        .heading()
        .ok_or_else(|| "the full-state design gave no 3-D loops".to_string())?;
    if let Some(c) = fs::check(&g, &h, &m.params, &d, &hd)
        .into_iter()
        .find(|c| !c.holds())
    {
        return Err(format!(
            "candidate fails the full-state conditions: {}",
            c.describe()
        ));
    }
    Ok((d, v, g))
}
