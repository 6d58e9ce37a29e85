//! The twelve K gains of the controller, one table per loop, and their TOML form.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::files::{FileError, Source};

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
#[serde(deny_unknown_fields)]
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

/// The controller's gains: `[z]` (eqs. 7-8), `[theta]` (eqs. 12-13) and `[x]` (eq. 18).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// Altitude loop, eqs. 7-8.
    pub z: LoopGains,
    /// Pitch loop, eqs. 12-13.
    pub theta: LoopGains,
    /// Horizontal loop, eq. 18.
    pub x: LoopGains,
}

/// The three loops, in file order.
pub const LOOPS: [&str; 3] = ["z", "theta", "x"];

impl Gains {
    /// The gains of the loop named `z`, `theta` or `x`.
    pub fn loop_gains(&self, name: &str) -> Option<&LoopGains> {
        match name {
            "z" => Some(&self.z),
            "theta" => Some(&self.theta),
            "x" => Some(&self.x),
            _ => None,
        }
    }

    /// Mutable gains of the loop named `z`, `theta` or `x`.
    pub fn loop_gains_mut(&mut self, name: &str) -> Option<&mut LoopGains> {
        match name {
            "z" => Some(&mut self.z),
            "theta" => Some(&mut self.theta),
            "x" => Some(&mut self.x),
            _ => None,
        }
    }

    /// All twelve gains as `(loop, index, value)`, e.g. `("z", 1, Kz1)`.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, usize, f64)> + '_ {
        LOOPS.into_iter().flat_map(move |l| {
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

    /// Parses and validates gains from TOML text; a gain that is not finite and positive is an error at its
    /// line.
    pub fn from_source(src: &Source) -> Result<Self, FileError> {
        let g: Gains = src.parse()?;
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
