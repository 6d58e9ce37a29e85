//! The twelve K gains of the controller, one table per loop, and their TOML form; a 3-D flight's gains file
//! may add the three 3-D loops (`[y]`, `[phi]`, `[psi]`: cross-track, roll and yaw, all three or none),
//! which otherwise are designed for the drone's `control_yaw` at take-off.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::heading::HeadingGains;
use crate::files::{FileError, Source};
use crate::params::ControlLaw;

/// The default gain set: the output of `gains design` with its defaults (the suite checks that it still is).
pub const DEFAULT_GAINS_TOML: &str = include_str!("../../assets/gains.toml");

/// The default gains, parsed from [`DEFAULT_GAINS_TOML`].
pub fn default_gains() -> Gains {
    Gains::from_source(&Source::from_text("assets/gains.toml", DEFAULT_GAINS_TOML)).unwrap_or_else(
        |e| {
            // The asset is checked by the tests; a broken build should say so loudly.
            panic!("the built-in default gains are invalid: {e}")
        },
    )
}

/// The four gains of one loop, numbered as in the paper (`Kz1 .. Kz4`, `Kt1 .. Kt4`, `Kx1 .. Kx4`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table of k1, k2, k3, k4")]
pub struct LoopGains {
    /// K1.
    pub k1: f64,
    /// K2.
    pub k2: f64,
    /// K3.
    pub k3: f64,
    /// K4.
    pub k4: f64,
}

impl LoopGains {
    /// The gains as an array `[k1, k2, k3, k4]`.
    pub fn as_array(&self) -> [f64; 4] {
        [self.k1, self.k2, self.k3, self.k4]
    }

    /// Mutable access to gain `i` (1-based, as the paper numbers them).
    pub fn get_mut(&mut self, i: usize) -> Option<&mut f64> {
        match i {
            1 => Some(&mut self.k1),
            2 => Some(&mut self.k2),
            3 => Some(&mut self.k3),
            4 => Some(&mut self.k4),
            _ => None,
        }
    }
}

/// The controller's gains: `[z]` (eqs. 7-8), `[theta]` (eqs. 12-13) and `[x]` (eq. 18), and optionally a
/// 3-D flight's `[y]`, `[phi]` and `[psi]` ([`HeadingGains`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// The control law the table is for, if it says (`law = "full-state"`, as `gains design --law` and `gains
    /// tune` write it): a flight under the other law refuses it. A table without one flies either law,
    /// certified against the law it flies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub law: Option<ControlLaw>,
    /// Altitude loop, eqs. 7-8.
    pub z: LoopGains,
    /// Pitch loop, eqs. 12-13.
    pub theta: LoopGains,
    /// Horizontal loop, eq. 18.
    pub x: LoopGains,
    /// Cross-track loop (eq. 18's form), if the file sets the 3-D loops.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<LoopGains>,
    /// Roll loop (eq. 13's form), if the file sets the 3-D loops.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi: Option<LoopGains>,
    /// Yaw loop (eq. 9's form), if the file sets the 3-D loops.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psi: Option<LoopGains>,
}

/// The three XZ loops, in file order.
pub const LOOPS: [&str; 3] = ["z", "theta", "x"];

/// The 3-D loops a gains file may add, in file order.
pub const HEADING_LOOPS: [&str; 3] = ["y", "phi", "psi"];

impl Gains {
    /// The XZ gains `z`, `theta`, `x`, without 3-D loops.
    pub fn planar(z: LoopGains, theta: LoopGains, x: LoopGains) -> Self {
        Self {
            law: None,
            z,
            theta,
            x,
            y: None,
            phi: None,
            psi: None,
        }
    }

    /// The 3-D loops' gains, if all three are set.
    pub fn heading(&self) -> Option<HeadingGains> {
        Some(HeadingGains {
            y: self.y?,
            phi: self.phi?,
            psi: self.psi?,
        })
    }

    /// These gains with the 3-D loops `h` (or without any).
    pub fn with_heading(mut self, h: Option<HeadingGains>) -> Self {
        self.y = h.map(|h| h.y);
        self.phi = h.map(|h| h.phi);
        self.psi = h.map(|h| h.psi);
        self
    }

    /// The gains of the loop named `z`, `theta`, `x`, or (when set) `y`, `phi`, `psi`.
    pub fn loop_gains(&self, name: &str) -> Option<&LoopGains> {
        match name {
            "z" => Some(&self.z),
            "theta" => Some(&self.theta),
            "x" => Some(&self.x),
            "y" => self.y.as_ref(),
            "phi" => self.phi.as_ref(),
            "psi" => self.psi.as_ref(),
            _ => None,
        }
    }

    /// Mutable gains of the loop named as in [`Self::loop_gains`].
    pub fn loop_gains_mut(&mut self, name: &str) -> Option<&mut LoopGains> {
        match name {
            "z" => Some(&mut self.z),
            "theta" => Some(&mut self.theta),
            "x" => Some(&mut self.x),
            "y" => self.y.as_mut(),
            "phi" => self.phi.as_mut(),
            "psi" => self.psi.as_mut(),
            _ => None,
        }
    }

    /// The loops set, in file order: the three XZ loops, then the 3-D loops that are set.
    pub fn loops(&self) -> impl Iterator<Item = &'static str> + '_ {
        LOOPS
            .into_iter()
            .chain(HEADING_LOOPS)
            .filter(move |l| self.loop_gains(l).is_some())
    }

    /// Every gain set as `(loop, index, value)`, e.g. `("z", 1, Kz1)`: twelve, or 24 with the 3-D loops.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, usize, f64)> + '_ {
        self.loops().flat_map(move |l| {
            let g = self
                .loop_gains(l)
                .map(LoopGains::as_array)
                .unwrap_or_default();
            (1..=4).map(move |i| (l, i, g[i - 1]))
        })
    }

    /// Every gain must be finite and positive (the Lyapunov proofs of section 3 need it).
    pub fn validate(&self) -> Result<(), (String, String)> {
        for (l, i, v) in self.iter() {
            if !v.is_finite() || v <= 0.0 {
                return Err((
                    format!("[{l}] k{i}"),
                    format!("expected a finite gain > 0, got {}", crate::text::number(v)),
                ));
            }
        }
        Ok(())
    }

    /// The gains as a TOML document with one table per loop.
    pub fn to_toml(&self) -> String {
        // Serialising plain structs of finite floats cannot fail.
        toml::to_string(self).unwrap_or_default()
    }
}

impl Gains {
    /// Loads and validates a gains file (`[z]`, `[theta]`, `[x]`, each with `k1` .. `k4`).
    pub fn load(path: &Path) -> Result<Self, FileError> {
        Self::from_source(&Source::read(path)?)
    }

    /// Loads a gains file for a flight under `law`: [`Self::load`], and a table that names another law is
    /// refused at its `law` line.
    pub fn load_for(path: &Path, law: ControlLaw) -> Result<Self, FileError> {
        let src = Source::read(path)?;
        let g = Self::from_source(&src)?;
        match g.law {
            Some(own) if own != law => Err(src.error(
                src.locate_key(None, "law"),
                format!(
                    "law = \"{}\": a gains table of the {} law, given to a flight under the {} law: expected \
                     law = \"{}\" or no law key (design one with `gains design --law {}`)",
                    own.name(),
                    own.name(),
                    law.name(),
                    law.name(),
                    law.name()
                ),
            )),
            _ => Ok(g),
        }
    }

    /// Parses and validates gains from TOML text; a gain that is not finite and positive is an error at its
    /// line, and so are 3-D loops set only in part.
    pub fn from_source(src: &Source) -> Result<Self, FileError> {
        let g: Gains = src.parse()?;
        let set: Vec<&str> = HEADING_LOOPS
            .into_iter()
            .filter(|l| g.loop_gains(l).is_some())
            .collect();
        if !set.is_empty() && set.len() < HEADING_LOOPS.len() {
            let missing: Vec<String> = HEADING_LOOPS
                .into_iter()
                .filter(|l| !set.contains(l))
                .map(|l| format!("[{l}]"))
                .collect();
            return Err(src.error(
                src.locate_key(None, set[0]),
                format!(
                    "[{}] sets a 3-D loop, but {} missing: expected all three of [y], [phi], [psi] \
                     (cross-track, roll, yaw) or none (then they are designed for the drone's control_yaw)",
                    set[0],
                    if missing.len() == 1 {
                        format!("{} is", missing[0])
                    } else {
                        format!("{} are", missing.join(" and "))
                    }
                ),
            ));
        }
        for (l, i, v) in g.iter() {
            if !v.is_finite() || v <= 0.0 {
                let key = format!("k{i}");
                return Err(src.error(
                    src.locate_key(Some(l), &key),
                    format!(
                        "[{l}] {key}: expected a finite gain > 0, got {}",
                        crate::text::number(v)
                    ),
                ));
            }
        }
        Ok(g)
    }
}
