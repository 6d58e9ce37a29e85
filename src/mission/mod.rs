//! Missions: what should happen. TOML files of segments (hover, set-point waypoints, ellipses, take-off and
//! landing), compiled into a timeline whose reference gives position, velocity and acceleration analytically.
//!
//! One job a file: [`spec`] is the file format as written, [`compile`] turns it into the timeline (one
//! function per segment kind), [`sequencer`] runs set-points flown on arrival, [`bridge`] the smooth moves
//! into, out of and around a mission; this file holds the timeline, its reference and the mission itself.

use std::path::{Path, PathBuf};

use crate::files::{FileError, Source};
use crate::params::{ControlSettings, DroneConfig, PhysicalParams};

mod bridge;
mod builtin;
mod checks;
mod compile;
mod go_here;
mod sequencer;
mod spec;

pub use builtin::{BUILTIN, builtin, source};

pub use bridge::Bridge;
pub use compile::PROFILE_MIN_DWELL_S;
pub use sequencer::{Advance, Arrival, Sequencer};
pub use spec::{
    CenterSpec, EllipseSpec, HeadingSpec, HoverSpec, LandSpec, MissionSpec, OrbitSpec, PointSpec,
    SegmentSpec, SwitchingSpec, TakeoffSpec, WaypointSpec, WaypointsSpec, load_drone_profile,
};

/// An angle wrapped to (-pi, pi], rad.
pub fn wrap_pi(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

/// The reference at one instant: position, velocity and acceleration in the XZ plane.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference {
    /// x_d, m.
    pub x: f64,
    /// z_d, m.
    pub z: f64,
    /// xdot_d, m/s.
    pub xdot: f64,
    /// zdot_d, m/s.
    pub zdot: f64,
    /// xddot_d, m/s^2.
    pub xddot: f64,
    /// zddot_d, m/s^2.
    pub zddot: f64,
    /// y_d, m (a 3-D flight's; zero in the plane).
    pub y: f64,
    /// ydot_d, m/s.
    pub ydot: f64,
    /// yddot_d, m/s^2.
    pub yddot: f64,
    /// psi_d, the heading to fly, rad (counter-clockwise from +x; zero in the plane: the take-off heading).
    pub psi: f64,
    /// psidot_d, rad/s.
    pub psidot: f64,
}

impl Reference {
    /// A reference holding still at (x, z).
    pub fn hold(x: f64, z: f64) -> Self {
        Self {
            x,
            z,
            ..Default::default()
        }
    }

    /// The reference's position and heading, at rest.
    pub fn at_rest(&self) -> Self {
        Self {
            y: self.y,
            psi: self.psi,
            ..Self::hold(self.x, self.z)
        }
    }

    /// Distance between the two references' positions, m.
    pub fn distance_m(&self, other: &Reference) -> f64 {
        (other.x - self.x)
            .hypot(other.z - self.z)
            .hypot(other.y - self.y)
    }

    /// The reference's speed, m/s.
    pub fn speed_mps(&self) -> f64 {
        self.xdot.hypot(self.zdot).hypot(self.ydot)
    }

    /// Whether every field is finite.
    pub fn is_finite(&self) -> bool {
        [
            self.x,
            self.z,
            self.xdot,
            self.zdot,
            self.xddot,
            self.zddot,
            self.y,
            self.ydot,
            self.yddot,
            self.psi,
            self.psidot,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

/// One compiled piece of the reference timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    /// Hold still at (x, y, z).
    Hold {
        /// x, m.
        x: f64,
        /// z, m.
        z: f64,
        /// y, m (0 in the plane).
        y: f64,
    },
    /// Minimum-jerk move from one point to another.
    Move {
        /// Start (x, z), m.
        from: (f64, f64),
        /// End (x, z), m.
        to: (f64, f64),
        /// y at the start and at the end, m.
        y: (f64, f64),
    },
    /// Ellipse in the vertical plane through its centre at `heading` (0: the XZ plane).
    Ellipse {
        /// Centre (x, z), m.
        center: (f64, f64),
        /// Semi-axes (along the plane, z), m.
        semi_axes: (f64, f64),
        /// Angular rate, rad/s.
        omega: f64,
        /// Phase at the piece's start, rad.
        phase: f64,
        /// y of the centre, m.
        center_y: f64,
        /// The plane's heading, rad (counter-clockwise from +x).
        heading: f64,
    },
    /// Horizontal circle (`kind = "orbit"`): `x = cx + r cos(w t + phase)`, `y = cy + r sin(w t + phase)`.
    Orbit {
        /// Centre (x, y), m.
        center: (f64, f64),
        /// Altitude, m.
        z: f64,
        /// Radius, m.
        radius_m: f64,
        /// Angular rate, rad/s (+ counter-clockwise).
        omega: f64,
        /// Phase at the piece's start, rad.
        phase: f64,
        /// Fixed heading, rad, or `None`: tangent to the circle.
        heading: Option<f64>,
    },
}

/// A piece with its place on the timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedPiece {
    /// Start, s since mission start.
    pub t0_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// What the reference does.
    pub piece: Piece,
    /// Index of the `[[segment]]` it came from.
    pub segment: usize,
    /// Whether it is a set-point hold of a `waypoints` or `hover` segment.
    pub is_setpoint: bool,
    /// For a set-point of a waypoints segment with `advance = "on_arrival"`: when it is done.
    pub arrival: Option<Arrival>,
    /// The heading to fly through this piece, rad: fixed, or `None` for the line of sight to where it goes
    /// (in a 3-D mission; a planar mission flies 0, the take-off heading).
    pub heading: Option<f64>,
}

impl TimedPiece {
    /// The reference at `tau_s` seconds into the piece.
    pub fn reference(&self, tau_s: f64) -> Reference {
        let psi = self.heading.unwrap_or(0.0);
        match self.piece {
            Piece::Hold { x, z, y } => Reference {
                y,
                psi,
                ..Reference::hold(x, z)
            },
            Piece::Move { from, to, y } => {
                let (s, sd, sdd) = min_jerk(tau_s / self.duration_s);
                let (dx, dz, dy) = (to.0 - from.0, to.1 - from.1, y.1 - y.0);
                let (t, t2) = (self.duration_s, self.duration_s * self.duration_s);
                Reference {
                    x: from.0 + dx * s,
                    z: from.1 + dz * s,
                    xdot: dx * sd / t,
                    zdot: dz * sd / t,
                    xddot: dx * sdd / t2,
                    zddot: dz * sdd / t2,
                    y: y.0 + dy * s,
                    ydot: dy * sd / t,
                    yddot: dy * sdd / t2,
                    psi,
                    psidot: 0.0,
                }
            }
            Piece::Ellipse {
                center,
                semi_axes,
                omega,
                phase,
                center_y,
                heading,
            } => {
                let a = omega * tau_s + phase;
                let (s, c) = a.sin_cos();
                let w2 = omega * omega;
                // Along the plane: `h = ax sin(a)`, then turned into x and y by the plane's heading (at
                // heading 0 the paper's ellipse in XZ, bit for bit).
                let (h, hdot, hddot) = (
                    semi_axes.0 * s,
                    semi_axes.0 * omega * c,
                    -semi_axes.0 * w2 * s,
                );
                // At heading 0: (1, 0) exactly, and 1 * h = h.
                let (sh, ch) = heading.sin_cos();
                Reference {
                    x: center.0 + ch * h,
                    z: center.1 - semi_axes.1 * c,
                    xdot: ch * hdot,
                    zdot: semi_axes.1 * omega * s,
                    xddot: ch * hddot,
                    zddot: semi_axes.1 * w2 * c,
                    y: center_y + sh * h,
                    ydot: sh * hdot,
                    yddot: sh * hddot,
                    psi: self.heading.unwrap_or(heading),
                    psidot: 0.0,
                }
            }
            Piece::Orbit {
                center,
                z,
                radius_m,
                omega,
                phase,
                heading,
            } => {
                let a = omega * tau_s + phase;
                let (s, c) = a.sin_cos();
                let (r, w2) = (radius_m, omega * omega);
                // Tangent: the direction of travel, a quarter turn ahead of the radius.
                let tangent = wrap_pi(a + std::f64::consts::FRAC_PI_2 * omega.signum());
                Reference {
                    x: center.0 + r * c,
                    z,
                    xdot: -r * omega * s,
                    zdot: 0.0,
                    xddot: -r * w2 * c,
                    zddot: 0.0,
                    y: center.1 + r * s,
                    ydot: r * omega * c,
                    yddot: -r * w2 * s,
                    psi: heading.unwrap_or(tangent),
                    psidot: if heading.is_some() { 0.0 } else { omega },
                }
            }
        }
    }

    /// End time, s.
    pub fn t1_s(&self) -> f64 {
        self.t0_s + self.duration_s
    }
}

/// Minimum-jerk profile `s = 10 t^3 - 15 t^4 + 6 t^5` on [0, 1] and its derivatives with respect to t.
fn min_jerk(t: f64) -> (f64, f64, f64) {
    let t = t.clamp(0.0, 1.0);
    let (t2, t3) = (t * t, t * t * t);
    (
        10.0 * t3 - 15.0 * t3 * t + 6.0 * t3 * t2,
        30.0 * t2 - 60.0 * t3 + 30.0 * t3 * t,
        60.0 * t - 180.0 * t2 + 120.0 * t3,
    )
}

/// The cross-track loop of a 3-D mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LateralMode {
    /// The cross-track loop (eq. 18 with roll) flies beside the PVTOL law.
    Yz,
    /// The paper's pure switch: no roll command; only re-aligning removes a lateral error.
    None,
}

/// How a 3-D mission switches between ALIGN (heading toward the line of sight, horizontal position held) and
/// TRANSLATE (the paper's PVTOL law along the heading).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Switching {
    /// The cross-track loop.
    pub lateral: LateralMode,
    /// ALIGN -> TRANSLATE once |epsi| is below this (and the yaw rate small) for `dwell_s`, rad.
    pub yaw_in_rad: f64,
    /// TRANSLATE -> ALIGN when |epsi| exceeds this farther than `freeze_radius_m` from the point, rad.
    pub yaw_out_rad: f64,
    /// Dwell before translating, s.
    pub dwell_s: f64,
    /// Inside this horizontal distance of the point the heading stops following the line of sight, m.
    pub freeze_radius_m: f64,
}

impl Default for Switching {
    fn default() -> Self {
        Self {
            lateral: LateralMode::Yz,
            yaw_in_rad: 5f64.to_radians(),
            yaw_out_rad: 20f64.to_radians(),
            dwell_s: 1.0,
            freeze_radius_m: 0.3,
        }
    }
}

/// A validated mission, ready to fly.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    /// Display name.
    pub name: String,
    /// The file it came from.
    pub path: PathBuf,
    /// Metrics "after settle" start at this time, s.
    pub settle_time_s: f64,
    /// Start position (x, z), at rest.
    pub start: (f64, f64),
    /// Its y, m (0 in a planar mission).
    pub start_y: f64,
    /// Physical parameters (defaults with the file's overrides).
    pub params: PhysicalParams,
    /// Control settings (defaults with the file's overrides).
    pub control: ControlSettings,
    /// What the station sets on the drone (the `[drone]` table; the AR.Drone's defaults without one).
    pub drone: DroneConfig,
    /// Gains file named by the mission, resolved against the mission's directory.
    pub gains_path: Option<PathBuf>,
    /// The TOML text the mission was compiled from (recorded with every flight, so that it can be re-flown).
    pub source: String,
    /// The gain profiles of `[profiles]`: (name, gains file resolved against the mission's directory). The
    /// flights load them (the mission is below the controller's gains).
    pub profiles: Vec<(String, PathBuf)>,
    /// Per segment, the profile it switches to at its start, if it names one (an index of `profiles`).
    pub segment_profiles: Vec<Option<usize>>,
    /// The timeline.
    pub pieces: Vec<TimedPiece>,
    /// The set-points a user placed (hover points, waypoints, take-off and landing points), for display.
    pub waypoints: Vec<(f64, f64)>,
    /// Their y, m (all 0 in a planar mission).
    pub waypoints_y: Vec<f64>,
    /// A 3-D mission's switching between ALIGN and TRANSLATE; `None`: a planar mission (flown at the take-off
    /// heading with the cross-track loop holding y = 0).
    pub switching: Option<Switching>,
}

impl Mission {
    /// Its set-points as points (x, y, altitude; y 0 in a planar mission): what the emulator's camera films
    /// as posts.
    pub fn posts(&self) -> Vec<[f64; 3]> {
        self.waypoints
            .iter()
            .enumerate()
            .map(|(i, &(x, z))| [x, self.waypoints_y.get(i).copied().unwrap_or(0.0), z])
            .collect()
    }

    /// The acceptance radius of a waypoints segment that names none, m.
    pub const DEFAULT_ACCEPTANCE_RADIUS_M: f64 = 0.05;

    /// The acceptance radius its set-points are scored with (arrival time, hold error): the smallest of its
    /// on-arrival points', else [`Self::DEFAULT_ACCEPTANCE_RADIUS_M`].
    pub fn acceptance_radius_m(&self) -> f64 {
        self.pieces
            .iter()
            .filter_map(|p| p.arrival.map(|a| a.radius_m))
            .reduce(f64::min)
            .unwrap_or(Self::DEFAULT_ACCEPTANCE_RADIUS_M)
    }

    /// Whether it flies a trajectory (an ellipse) rather than set-points alone.
    pub fn has_trajectory(&self) -> bool {
        self.pieces
            .iter()
            .any(|p| matches!(p.piece, Piece::Ellipse { .. } | Piece::Orbit { .. }))
    }

    /// Loads and validates a mission file; a path that is not a file but names a built-in mission
    /// (`ellipse`, or `missions/ellipse.toml` outside the repository) loads the copy built into the program.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        Self::from_source(&source(path)?)
    }

    /// Parses and validates a mission from its source text.
    pub fn from_source(src: &Source) -> Result<Self, FileError> {
        let spec: MissionSpec = src.parse().map_err(|e| {
            // `[[switching]]` parses as TOML but is an array of tables where one table belongs.
            let table: Option<toml::Table> = toml::from_str(&src.text).ok();
            if table.is_some_and(|t| t.get("switching").is_some_and(toml::Value::is_array)) {
                return src.error(
                    src.text
                        .find("[[switching]]")
                        .map(|at| crate::files::line_col(&src.text, at)),
                    "[switching] is one table: expected [switching], not [[switching]]",
                );
            }
            (0..)
                .map_while(|n| src.isolate_array_table("segment", n, "kind").map(|_| n))
                .find_map(|n| spec::segment_error(src, n))
                .unwrap_or(e)
        })?;
        compile::compile(src, spec)
    }

    /// The gain profile in force at timeline time `t_s`: the last one a segment up to the one flown named.
    pub fn profile_at(&self, t_s: f64) -> Option<usize> {
        let idx = self.pieces.partition_point(|p| p.t1_s() <= t_s);
        let seg = self.pieces.get(idx).or(self.pieces.last())?.segment;
        self.segment_profiles[..=seg.min(self.segment_profiles.len().saturating_sub(1))]
            .iter()
            .rev()
            .find_map(|p| *p)
    }

    /// The longest mission accepted, s: an hour (five of the AR.Drone's 12-minute batteries), which keeps a
    /// run's memory and its recording (about 7 MB a minute) finite.
    pub const MAX_DURATION_S: f64 = 3600.0;

    /// The highest reference altitude accepted, m: the firmware's largest `control:altitude_max`, 100000 mm
    /// (docs/protocol.md, configuration), which it reads as no limit at all.
    pub const MAX_ALTITUDE_M: f64 = 100.0;

    /// The farthest a reference may be from x = 0, m: a planar mission flown in sight, over the drone's own
    /// Wi-Fi hotspot, stays within a hundred metres of where it started; past that a typo (x = 1e308) is
    /// more likely than a plan.
    pub const MAX_REACH_M: f64 = 100.0;

    /// The highest altitude the reference asks, m (an ellipse counted at its top).
    pub fn highest_z_m(&self) -> f64 {
        self.pieces
            .iter()
            .map(|p| match p.piece {
                Piece::Hold { z, .. } => z,
                Piece::Move { from, to, .. } => from.1.max(to.1),
                Piece::Ellipse {
                    center, semi_axes, ..
                } => center.1 + semi_axes.1.abs(),
                Piece::Orbit { z, .. } => z,
            })
            .fold(self.start.1, f64::max)
    }

    /// Cross-checks of the drone's settings `d` against this mission: the tilt limit must let the
    /// controller's theta_max through, and the ceiling must be above the highest reference. On failure, the
    /// `[drone]` key and why.
    pub fn check_drone(&self, d: &DroneConfig) -> Result<(), (&'static str, String)> {
        let theta_max_rad = self.control.theta_max_rad();
        // To 0.1 %: the drone's own default, 0.2094 rad, is its 12 degrees rounded.
        if d.euler_angle_max < theta_max_rad * (1.0 - 1e-3) {
            return Err((
                "euler_angle_max",
                format!(
                    "{} rad ({} deg) is below the controller's theta_max ([control] theta_max_deg = {}): the \
                     drone would cap every pitch the controller asks beyond it; expected at least {} rad",
                    crate::text::number(d.euler_angle_max),
                    crate::text::number(d.euler_angle_max.to_degrees()),
                    crate::text::number(self.control.theta_max_deg),
                    crate::text::number(theta_max_rad),
                ),
            ));
        }
        let top_mm = self.highest_z_m() * 1000.0;
        if d.altitude_max <= top_mm {
            return Err((
                "altitude_max",
                format!(
                    "{} mm is not above the mission's highest reference, z = {} m: the drone would stop \
                     climbing under it; expected more than {} mm",
                    crate::text::number(d.altitude_max),
                    crate::text::number(top_mm / 1000.0),
                    crate::text::number(top_mm),
                ),
            ));
        }
        Ok(())
    }

    /// Total duration, s.
    pub fn duration_s(&self) -> f64 {
        self.pieces.last().map_or(0.0, TimedPiece::t1_s)
    }

    /// What ALIGN may add to a flight per piece that goes somewhere, s: a half turn at the slowest
    /// `control:control_yaw` (0.7 rad/s: 4.5 s) and the dwell many times over.
    pub const ALIGN_ALLOWANCE_S: f64 = 60.0;

    /// The longest a flight of this mission may fly, s, every second counted (ALIGN's waits for the heading
    /// included): its length, and for a 3-D mission [`Self::ALIGN_ALLOWANCE_S`] per move or hold, never more
    /// than [`Self::MAX_DURATION_S`].
    pub fn flight_time_limit_s(&self) -> f64 {
        let turns = if self.switching.is_some() {
            self.pieces
                .iter()
                .filter(|p| matches!(p.piece, Piece::Move { .. } | Piece::Hold { .. }))
                .count()
        } else {
            0
        };
        (self.duration_s() + Self::ALIGN_ALLOWANCE_S * turns as f64).min(Self::MAX_DURATION_S)
    }

    /// The moves of a 3-D mission that begin in ALIGN (longer across than its freeze radius, so that the
    /// heading turns to the line of sight first): each waits at least `dwell_s` before it moves. None on a
    /// planar mission.
    pub fn turning_legs(&self) -> usize {
        let Some(sw) = &self.switching else { return 0 };
        self.pieces
            .iter()
            .filter(|p| match p.piece {
                Piece::Move { from, to, y } => {
                    (to.0 - from.0).hypot(y.1 - y.0) > sw.freeze_radius_m
                }
                _ => false,
            })
            .count()
    }

    /// The end of the piece (a move, a hold, a lap) that is flown at `t_s`, s since the start: the next point
    /// where a new plan can take over without cutting a piece short. The mission's end after its last piece.
    pub fn piece_end_after(&self, t_s: f64) -> f64 {
        let idx = self.pieces.partition_point(|p| p.t1_s() <= t_s);
        self.pieces
            .get(idx)
            .map_or(self.duration_s(), TimedPiece::t1_s)
    }

    /// The reference at `t_s` seconds since the start (holds the first point before 0 and the last after the end).
    pub fn reference(&self, t_s: f64) -> Reference {
        let idx = self.pieces.partition_point(|p| p.t1_s() <= t_s);
        match self.pieces.get(idx) {
            Some(p) => p.reference((t_s - p.t0_s).max(0.0)),
            None => match self.pieces.last() {
                Some(p) => p.reference(p.duration_s).at_rest(),
                None => Reference::hold(self.start.0, self.start.1),
            },
        }
    }

    /// The heading a flight that turns while it flies (the full-state law) faces at `t_s`: the piece's own
    /// heading where it sets one, the direction of a move at least 10 cm across, else None (the reference's
    /// own, an orbit's tangent, or the last one).
    pub fn path_heading(&self, t_s: f64) -> Option<f64> {
        let idx = self.pieces.partition_point(|p| p.t1_s() <= t_s);
        let p = self.pieces.get(idx)?;
        if p.heading.is_some() {
            return p.heading;
        }
        match p.piece {
            Piece::Move { from, to, y } => {
                let (dx, dy) = (to.0 - from.0, y.1 - y.0);
                (dx.hypot(dy) >= 0.1).then(|| dy.atan2(dx))
            }
            _ => None,
        }
    }

    /// The reference as the piece ending at `t_s` leaves it (the left limit: at the end of a lap, the drone is
    /// still in motion, where [`Self::reference`] holds it still after the mission's end).
    pub fn reference_ending_at(&self, t_s: f64) -> Reference {
        let idx = self.pieces.partition_point(|p| p.t1_s() < t_s);
        match self.pieces.get(idx) {
            Some(p) => p.reference((t_s - p.t0_s).clamp(0.0, p.duration_s)),
            None => self.reference(t_s),
        }
    }

    /// The set-point holds: `(t_start, t_end, x, z)` for every hold of a `hover` or `waypoints` segment.
    pub fn setpoint_windows(&self) -> Vec<(f64, f64, f64, f64)> {
        self.pieces
            .iter()
            .filter(|p| p.is_setpoint)
            .filter_map(|p| match p.piece {
                Piece::Hold { x, z, .. } => Some((p.t0_s, p.t1_s(), x, z)),
                _ => None,
            })
            .collect()
    }

    /// The planned path sampled every `dt_s` seconds, as (x, z) points.
    pub fn path(&self, dt_s: f64) -> Vec<(f64, f64)> {
        self.path_3d(dt_s)
            .into_iter()
            .map(|(x, _, z)| (x, z))
            .collect()
    }

    /// [`Self::path`] in 3-D: `(x, y, z)`.
    pub fn path_3d(&self, dt_s: f64) -> Vec<(f64, f64, f64)> {
        let n = (self.duration_s() / dt_s).ceil() as usize;
        (0..=n)
            .map(|i| {
                let r = self.reference((i as f64 * dt_s).min(self.duration_s()));
                (r.x, r.y, r.z)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_named_after_a_built_in_mission_says_how_the_built_in_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let e = source(&dir.path().join("missions/hover"))
            .unwrap_err()
            .to_string();
        assert!(
            e.ends_with("; the built-in mission hover is named `hover` or `missions/hover.toml`, not by this path"),
            "{e}"
        );
        let e = source(&dir.path().join("elipse")).unwrap_err().to_string();
        assert!(
            e.ends_with("square3d)"),
            "no hint for a name that is none: {e}"
        );
        assert!(source(Path::new("missions/hover.toml")).is_ok());
    }

    #[test]
    fn ellipse_matches_the_paper_and_its_derivatives() {
        let src = Source::from_text(
            "e.toml",
            "[[segment]]\nkind = \"ellipse\"\ncenter = { x = 0, z = 1.5 }\nsemi_axes = { x = 3, z = 1 }\nperiod_s = 120\n",
        );
        let m = Mission::from_source(&src).unwrap();
        assert_eq!(m.duration_s(), 120.0);
        for t in [0.0, 13.0, 47.5, 90.0] {
            let r = m.reference(t);
            let w = std::f64::consts::PI / 60.0;
            assert!((r.x - 3.0 * (w * t).sin()).abs() < 1e-12);
            assert!((r.z - (1.5 - (w * t).cos())).abs() < 1e-12);
            // Central differences of position give the analytic velocity.
            let h = 1e-4;
            let (a, b) = (m.reference(t + h), m.reference((t - h).max(0.0)));
            let span = t + h - (t - h).max(0.0);
            assert!(((a.x - b.x) / span - r.xdot).abs() < 1e-6);
            assert!(((a.zdot - b.zdot) / span - r.zddot).abs() < 1e-6);
        }
    }

    #[test]
    fn bridges_match_both_ends_and_stay_smooth() {
        let from = Reference {
            x: 0.3,
            z: 1.45,
            xdot: 0.15,
            zdot: -0.05,
            xddot: 0.01,
            zddot: 0.0,
            ..Default::default()
        };
        let to = Reference {
            x: 0.0,
            z: 0.5,
            xdot: 0.157,
            zdot: 0.0,
            xddot: 0.0,
            zddot: 0.0082,
            ..Default::default()
        };
        let b = Bridge::between(from, to);
        assert!(
            b.duration_s >= 0.95 / Bridge::MEAN_SPEED_MPS,
            "{}",
            b.duration_s
        );
        let close = |a: Reference, b: Reference| {
            [
                a.x - b.x,
                a.z - b.z,
                a.xdot - b.xdot,
                a.zdot - b.zdot,
                a.xddot - b.xddot,
                a.zddot - b.zddot,
            ]
            .iter()
            .all(|d| d.abs() < 1e-9)
        };
        assert!(close(b.reference(0.0), from), "{:?}", b.reference(0.0));
        assert!(
            close(b.reference(b.duration_s), to),
            "{:?}",
            b.reference(b.duration_s)
        );
        // Velocity is the derivative of position: finite differences agree, and no step is large.
        let dt = 0.02;
        let mut last = b.reference(0.0);
        for i in 1..=(b.duration_s / dt) as usize {
            let r = b.reference(i as f64 * dt);
            let step = (r.x - last.x).hypot(r.z - last.z);
            assert!(step < 0.02, "step {step} at {}", i as f64 * dt);
            assert!(((r.z - last.z) / dt - (r.zdot + last.zdot) / 2.0).abs() < 1e-3);
            assert!(r.xddot.hypot(r.zddot) < 1.0, "{r:?}");
            last = r;
        }
        let stop = Bridge::to_rest(to);
        let end = stop.reference(stop.duration_s);
        assert_eq!(
            (end.xdot, end.zdot, end.xddot, end.zddot),
            (0.0, 0.0, 0.0, 0.0)
        );
        assert!((end.x - (to.x + to.xdot * stop.duration_s / 2.0)).abs() < 1e-9);
        assert!(Bridge::needless(&to, &to) && !Bridge::needless(&from, &to));
    }

    #[test]
    fn min_jerk_moves_end_at_rest() {
        let (s, sd, sdd) = min_jerk(1.0);
        assert!((s - 1.0).abs() < 1e-12 && sd.abs() < 1e-12 && sdd.abs() < 1e-12);
    }
}
