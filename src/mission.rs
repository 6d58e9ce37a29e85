//! Missions: what should happen. TOML files of segments (hover, set-point waypoints, ellipses, take-off and
//! landing), compiled into a timeline whose reference gives position, velocity and acceleration analytically.

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::files::{FileError, Source, relative_to};
use crate::params::{ControlSettings, DroneConfig, PhysicalParams};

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

    /// Whether every field is finite.
    pub fn is_finite(&self) -> bool {
        [self.x, self.z, self.xdot, self.zdot, self.xddot, self.zddot]
            .iter()
            .all(|v| v.is_finite())
    }
}

/// A point of the XZ plane in a mission file, m.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointSpec {
    /// x, m.
    pub x: f64,
    /// z (up), m.
    pub z: f64,
}

/// One set-point of a `waypoints` segment.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointSpec {
    /// x, m.
    pub x: f64,
    /// z, m.
    pub z: f64,
    /// How long the set-point is held after it is reached by the reference, s; with `advance =
    /// "on_arrival"`, how long the drone must stay within the acceptance radius.
    pub hold_s: f64,
    /// With `advance = "on_arrival"`: how long the drone has to reach the point (from the end of the
    /// transition to it), s (default 30).
    pub timeout_s: Option<f64>,
}

/// `kind = "hover"` (or `"hold"`): hold a point (default: where the previous segment ended) for a time.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoverSpec {
    /// x, m.
    pub x: Option<f64>,
    /// z, m.
    pub z: Option<f64>,
    /// s.
    pub duration_s: f64,
    /// The gain profile flown from this segment on (a name of the mission's `[profiles]`).
    pub gains: Option<String>,
}

/// `kind = "waypoints"`: set-points flown one after the other: a step change of the reference (as in the
/// paper), or a smooth minimum-jerk transition of `transition_s` seconds, then a hold.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointsSpec {
    /// The set-points.
    pub points: Vec<WaypointSpec>,
    /// Transition time to each set-point, s (0 or absent: a step).
    pub transition_s: Option<f64>,
    /// When a set-point is done: `"on_clock"` (default: after `hold_s`) or `"on_arrival"` (after the drone
    /// has been within `acceptance_radius_m` of it for `hold_s`, as QGroundControl and Mission Planner do).
    pub advance: Option<String>,
    /// With `"on_arrival"`: the acceptance radius, m (default 0.05).
    pub acceptance_radius_m: Option<f64>,
    /// With `"on_arrival"`: what a point not reached within its `timeout_s` does: `"next"` (default: on to
    /// the next point) or `"abort"` (the mission ends there).
    pub on_timeout: Option<String>,
    /// The gain profile flown from this segment on (a name of the mission's `[profiles]`).
    pub gains: Option<String>,
}

/// `kind = "ellipse"`: `x = cx + ax sin(w t + phase)`, `z = cz - az cos(w t + phase)`, `w = 2 pi / period`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EllipseSpec {
    /// Centre, m.
    pub center: PointSpec,
    /// Semi-axes along x and z, m.
    pub semi_axes: PointSpec,
    /// Period of one lap, s.
    pub period_s: f64,
    /// Phase at the start of the segment, degrees.
    pub phase_deg: Option<f64>,
    /// Number of laps (may be fractional).
    pub laps: Option<f64>,
    /// The gain profile flown from this segment on (a name of the mission's `[profiles]`).
    pub gains: Option<String>,
}

/// `kind = "takeoff"`: climb vertically to `altitude_m` over `duration_s` (smoothly).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TakeoffSpec {
    /// Target altitude, m.
    pub altitude_m: f64,
    /// Climb time, s (default 2 s per metre, at least 2 s).
    pub duration_s: Option<f64>,
    /// The gain profile flown from this segment on (a name of the mission's `[profiles]`).
    pub gains: Option<String>,
}

/// `kind = "land"`: descend vertically to the ground over `duration_s`, then stay there for `hold_s`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandSpec {
    /// Descent time, s (default 2 s per metre, at least 2 s).
    pub duration_s: Option<f64>,
    /// Time on the ground at the end, s (default 2).
    pub hold_s: Option<f64>,
    /// The gain profile flown from this segment on (a name of the mission's `[profiles]`).
    pub gains: Option<String>,
}

/// A segment as written in a mission file (`[[segment]]` with a `kind`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum SegmentSpec {
    /// Hold a point.
    #[serde(alias = "hold")]
    Hover(HoverSpec),
    /// Set-points.
    Waypoints(WaypointsSpec),
    /// Ellipse.
    Ellipse(EllipseSpec),
    /// Take-off.
    Takeoff(TakeoffSpec),
    /// Landing.
    Land(LandSpec),
}

/// Re-parses segment `n` alone as its kind's struct, so that a type error gets the line and column of the
/// field (the tagged enum loses them). Returns that error, if any.
fn segment_error(src: &Source, n: usize) -> Option<FileError> {
    let (text, kind) = src.isolate_array_table("segment", n, "kind")?;
    let result = match kind.as_str() {
        "hover" | "hold" => toml::from_str::<HoverSpec>(&text).err(),
        "waypoints" => toml::from_str::<WaypointsSpec>(&text).err(),
        "ellipse" => toml::from_str::<EllipseSpec>(&text).err(),
        "takeoff" => toml::from_str::<TakeoffSpec>(&text).err(),
        "land" => toml::from_str::<LandSpec>(&text).err(),
        _ => None,
    }?;
    let location = result
        .span()
        .map(|s| crate::files::line_col(&src.text, s.start));
    Some(src.error(
        location,
        format!("segment {} ({kind}): {}", n + 1, result.message().trim()),
    ))
}

impl SegmentSpec {
    fn profile(&self) -> Option<&str> {
        match self {
            Self::Hover(s) => s.gains.as_deref(),
            Self::Waypoints(s) => s.gains.as_deref(),
            Self::Ellipse(s) => s.gains.as_deref(),
            Self::Takeoff(s) => s.gains.as_deref(),
            Self::Land(s) => s.gains.as_deref(),
        }
    }

    fn kind(&self) -> &'static str {
        match self {
            Self::Hover(_) => "hover",
            Self::Waypoints(_) => "waypoints",
            Self::Ellipse(_) => "ellipse",
            Self::Takeoff(_) => "takeoff",
            Self::Land(_) => "land",
        }
    }
}

/// A mission file as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSpec {
    /// Display name.
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// Gains file, relative to the mission file.
    pub gains: Option<PathBuf>,
    /// Metrics "after settle" start at this time, s (default 5).
    pub settle_time_s: Option<f64>,
    /// Where the drone starts, at rest (default: where the first segment starts).
    pub start: Option<PointSpec>,
    /// Overrides of the physical parameters.
    pub params: Option<PhysicalParams>,
    /// Overrides of the control and simulation settings.
    pub control: Option<ControlSettings>,
    /// What the station sets on the drone before flight (defaults: the AR.Drone's own).
    pub drone: Option<DroneConfig>,
    /// Gain profiles a segment may name (`gains = "eco"`): name -> gains file, relative to the mission file.
    pub profiles: Option<std::collections::BTreeMap<String, PathBuf>>,
    /// The segments, flown in order.
    #[serde(default)]
    pub segment: Vec<SegmentSpec>,
}

/// One compiled piece of the reference timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    /// Hold still at (x, z).
    Hold {
        /// x, m.
        x: f64,
        /// z, m.
        z: f64,
    },
    /// Minimum-jerk move from one point to another.
    Move {
        /// Start (x, z), m.
        from: (f64, f64),
        /// End (x, z), m.
        to: (f64, f64),
    },
    /// Ellipse.
    Ellipse {
        /// Centre (x, z), m.
        center: (f64, f64),
        /// Semi-axes (x, z), m.
        semi_axes: (f64, f64),
        /// Angular rate, rad/s.
        omega: f64,
        /// Phase at the piece's start, rad.
        phase: f64,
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
}

/// When a set-point flown "on arrival" is done. Its hold piece lasts `timeout_s + hold_s` on the mission's
/// timeline; the [`Sequencer`] cuts it short when the drone has been within `radius_m` for `hold_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrival {
    /// Acceptance radius, m.
    pub radius_m: f64,
    /// Time within the radius that completes the point, s.
    pub hold_s: f64,
    /// Time to reach the radius, from the piece's start, s.
    pub timeout_s: f64,
    /// A point not reached in time ends the mission (else the next point follows).
    pub abort_on_timeout: bool,
    /// The point's number in the mission's set-points (from 0).
    pub point: usize,
}

/// What the [`Sequencer`] decided at a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Advance {
    /// The drone stayed within the radius of set-point `point` for its hold time, `after_s` seconds into it.
    Arrived {
        /// The set-point's number (from 0).
        point: usize,
        /// Seconds from the piece's start to the end of the hold.
        after_s: f64,
    },
    /// Set-point `point` was not reached within its time-out.
    TimedOut {
        /// The set-point's number (from 0).
        point: usize,
        /// The time-out, s.
        timeout_s: f64,
        /// The mission ends (else the next point follows).
        abort: bool,
    },
}

/// Runs a mission's "on arrival" set-points: maps the mission clock to the mission's timeline, skipping the
/// rest of a set-point's hold piece once the drone has arrived (or timed out). Plain state, driven by the
/// flights tick by tick with the vehicle's position.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sequencer {
    /// Seconds of the timeline skipped so far.
    pub skip_s: f64,
    /// Since when (seconds into the current piece) the drone has been within the radius.
    inside_since: Option<f64>,
    /// The piece the state belongs to.
    piece: Option<usize>,
}

impl Sequencer {
    /// The timeline time at timeline-before-skips `tau_s`.
    pub fn timeline(&self, tau_s: f64) -> f64 {
        tau_s + self.skip_s
    }

    /// One tick at timeline `tau_s` (after skips) with the vehicle at (x, z): whether the set-point flown is
    /// done. On [`Advance::Arrived`] and a time-out that goes on, the timeline jumps to the piece's end.
    pub fn update(&mut self, m: &Mission, tau_s: f64, x: f64, z: f64) -> Option<Advance> {
        let idx = m.pieces.partition_point(|p| p.t1_s() <= tau_s);
        let p = m.pieces.get(idx)?;
        let a = p.arrival?;
        let Piece::Hold { x: px, z: pz } = p.piece else {
            return None;
        };
        if self.piece != Some(idx) {
            self.piece = Some(idx);
            self.inside_since = None;
        }
        let into = tau_s - p.t0_s;
        let inside = (x - px).hypot(z - pz) <= a.radius_m;
        if !inside {
            self.inside_since = None;
            if into >= a.timeout_s {
                if !a.abort_on_timeout {
                    self.skip_s += p.t1_s() - tau_s;
                }
                self.piece = None;
                return Some(Advance::TimedOut {
                    point: a.point,
                    timeout_s: a.timeout_s,
                    abort: a.abort_on_timeout,
                });
            }
            return None;
        }
        let since = *self.inside_since.get_or_insert(into);
        if into - since >= a.hold_s - 1e-9 {
            self.skip_s += p.t1_s() - tau_s;
            self.piece = None;
            return Some(Advance::Arrived {
                point: a.point,
                after_s: into,
            });
        }
        None
    }
}

impl TimedPiece {
    /// The reference at `tau_s` seconds into the piece.
    pub fn reference(&self, tau_s: f64) -> Reference {
        match self.piece {
            Piece::Hold { x, z } => Reference::hold(x, z),
            Piece::Move { from, to } => {
                let (s, sd, sdd) = min_jerk(tau_s / self.duration_s);
                let (dx, dz) = (to.0 - from.0, to.1 - from.1);
                let (t, t2) = (self.duration_s, self.duration_s * self.duration_s);
                Reference {
                    x: from.0 + dx * s,
                    z: from.1 + dz * s,
                    xdot: dx * sd / t,
                    zdot: dz * sd / t,
                    xddot: dx * sdd / t2,
                    zddot: dz * sdd / t2,
                }
            }
            Piece::Ellipse {
                center,
                semi_axes,
                omega,
                phase,
            } => {
                let a = omega * tau_s + phase;
                let (s, c) = a.sin_cos();
                let w2 = omega * omega;
                Reference {
                    x: center.0 + semi_axes.0 * s,
                    z: center.1 - semi_axes.1 * c,
                    xdot: semi_axes.0 * omega * c,
                    zdot: semi_axes.1 * omega * s,
                    xddot: -semi_axes.0 * w2 * s,
                    zddot: semi_axes.1 * w2 * c,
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

/// A smooth bridge between two reference states: per axis the quintic that matches position, velocity and
/// acceleration at both ends (the minimum-jerk move of [`Piece::Move`], generalised to ends in motion). The
/// flight flies one into a mission from where the drone is, out of it at a pause or at its end, and back in
/// at a resume, so that the reference never jumps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bridge {
    /// The reference at the start.
    pub from: Reference,
    /// The reference at the end.
    pub to: Reference,
    /// Duration, s.
    pub duration_s: f64,
}

impl Bridge {
    /// Shortest bridge, s.
    pub const MIN_DURATION_S: f64 = 2.0;
    /// Longest bridge, s.
    pub const MAX_DURATION_S: f64 = 30.0;
    /// Mean speed over the distance bridged, m/s (a minimum-jerk move peaks at 1.875 times its mean speed, and
    /// its acceleration at 5.77 d / T^2: 0.52 m/s^2, about 3 degrees of pitch, for a metre at this speed).
    pub const MEAN_SPEED_MPS: f64 = 0.3;

    /// A bridge from `from` to `to`, as long as the distance and the speeds at both ends ask: at least
    /// [`Self::MIN_DURATION_S`], the distance at [`Self::MEAN_SPEED_MPS`], and 4 s per m/s of speed to shed or
    /// gain; at most [`Self::MAX_DURATION_S`].
    pub fn between(from: Reference, to: Reference) -> Self {
        let d = (to.x - from.x).hypot(to.z - from.z);
        let speeds = from.xdot.hypot(from.zdot) + to.xdot.hypot(to.zdot);
        let t = (d / Self::MEAN_SPEED_MPS)
            .max(4.0 * speeds)
            .max(Self::MIN_DURATION_S);
        Self {
            from,
            to,
            duration_s: if t.is_finite() {
                t.min(Self::MAX_DURATION_S)
            } else {
                Self::MIN_DURATION_S
            },
        }
    }

    /// A bridge from `from` to rest: the drone stops where it would at an even deceleration, half the speed
    /// times the duration further on.
    pub fn to_rest(from: Reference) -> Self {
        let mut b = Self::between(from, Reference::hold(from.x, from.z));
        let half = b.duration_s / 2.0;
        b.to = Reference::hold(from.x + from.xdot * half, from.z + from.zdot * half);
        b
    }

    /// Whether `from` and `to` are so close (1 cm, 2 cm/s, 2 cm/s^2) that no bridge is needed.
    pub fn needless(from: &Reference, to: &Reference) -> bool {
        (to.x - from.x).hypot(to.z - from.z) < 0.01
            && (to.xdot - from.xdot).hypot(to.zdot - from.zdot) < 0.02
            && (to.xddot - from.xddot).hypot(to.zddot - from.zddot) < 0.02
    }

    /// The reference `tau_s` into the bridge (the end state after it).
    pub fn reference(&self, tau_s: f64) -> Reference {
        if tau_s >= self.duration_s {
            return self.to;
        }
        let t = tau_s.max(0.0);
        let x = quintic(
            (self.from.x, self.from.xdot, self.from.xddot),
            (self.to.x, self.to.xdot, self.to.xddot),
            self.duration_s,
            t,
        );
        let z = quintic(
            (self.from.z, self.from.zdot, self.from.zddot),
            (self.to.z, self.to.zdot, self.to.zddot),
            self.duration_s,
            t,
        );
        Reference {
            x: x.0,
            z: z.0,
            xdot: x.1,
            zdot: z.1,
            xddot: x.2,
            zddot: z.2,
        }
    }
}

/// The quintic through (position, velocity, acceleration) `a` at 0 and `b` at `t1`, evaluated at `t`:
/// (position, velocity, acceleration).
fn quintic(a: (f64, f64, f64), b: (f64, f64, f64), t1: f64, t: f64) -> (f64, f64, f64) {
    let (p0, v0, a0) = a;
    let (p1, v1, a1) = b;
    let (t2, t3) = (t1 * t1, t1 * t1 * t1);
    let c3 = (20.0 * (p1 - p0) - (8.0 * v1 + 12.0 * v0) * t1 - (3.0 * a0 - a1) * t2) / (2.0 * t3);
    let c4 = (30.0 * (p0 - p1) + (14.0 * v1 + 16.0 * v0) * t1 + (3.0 * a0 - 2.0 * a1) * t2)
        / (2.0 * t3 * t1);
    let c5 = (12.0 * (p1 - p0) - 6.0 * (v1 + v0) * t1 - (a0 - a1) * t2) / (2.0 * t3 * t2);
    let c2 = a0 / 2.0;
    let p = p0 + t * (v0 + t * (c2 + t * (c3 + t * (c4 + t * c5))));
    let v = v0 + t * (2.0 * c2 + t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5)));
    let acc = 2.0 * c2 + t * (6.0 * c3 + t * (12.0 * c4 + t * 20.0 * c5));
    (p, v, acc)
}

/// The missions shipped with the program, built into it: (name, TOML text). `Mission::load` finds them by
/// name (`ellipse`) or by their path in the repository (`missions/ellipse.toml`) where no such file exists.
pub const BUILTIN: [(&str, &str); 4] = [
    ("ellipse", include_str!("../missions/ellipse.toml")),
    ("hover", include_str!("../missions/hover.toml")),
    ("positioning", include_str!("../missions/positioning.toml")),
    (
        "positioning-arrival",
        include_str!("../missions/positioning-arrival.toml"),
    ),
];

/// The built-in mission `path` names: its bare name, or `missions/NAME.toml`.
pub fn builtin(path: &Path) -> Option<&'static (&'static str, &'static str)> {
    let s = path.to_str()?;
    let name = s
        .strip_prefix("missions/")
        .and_then(|r| r.strip_suffix(".toml"))
        .unwrap_or(s);
    BUILTIN.iter().find(|(n, _)| *n == name)
}

/// The text of the mission at `path`: the file, or where no such file exists the built-in mission it
/// names (`ellipse`, `missions/ellipse.toml`); what every reader of a mission file (the flights, the
/// window's editor) goes through.
pub fn source(path: &Path) -> Result<Source, FileError> {
    if path.exists() {
        return Source::read(path);
    }
    match builtin(path) {
        Some((_, text)) => Ok(Source::from_text(path, *text)),
        None => Err(FileError::whole(
            path,
            format!(
                "cannot read: no such file, and not a built-in mission (built in: {})",
                BUILTIN.map(|(n, _)| n).join(", ")
            ),
        )),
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
}

impl Mission {
    /// Loads and validates a mission file; a path that is not a file but names a built-in mission
    /// (`ellipse`, or `missions/ellipse.toml` outside the repository) loads the copy built into the program.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        Self::from_source(&source(path)?)
    }

    /// Parses and validates a mission from its source text.
    pub fn from_source(src: &Source) -> Result<Self, FileError> {
        let spec: MissionSpec = src.parse().map_err(|e| {
            (0..)
                .map_while(|n| src.isolate_array_table("segment", n, "kind").map(|_| n))
                .find_map(|n| segment_error(src, n))
                .unwrap_or(e)
        })?;
        compile(src, spec)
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

    /// Total duration, s.
    pub fn duration_s(&self) -> f64 {
        self.pieces.last().map_or(0.0, TimedPiece::t1_s)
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
                Some(p) => {
                    let end = p.reference(p.duration_s);
                    Reference::hold(end.x, end.z)
                }
                None => Reference::hold(self.start.0, self.start.1),
            },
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
                Piece::Hold { x, z } => Some((p.t0_s, p.t1_s(), x, z)),
                _ => None,
            })
            .collect()
    }

    /// The planned path sampled every `dt_s` seconds, as (x, z) points.
    pub fn path(&self, dt_s: f64) -> Vec<(f64, f64)> {
        let n = (self.duration_s() / dt_s).ceil() as usize;
        (0..=n)
            .map(|i| {
                let r = self.reference((i as f64 * dt_s).min(self.duration_s()));
                (r.x, r.z)
            })
            .collect()
    }
}

struct Compiler<'a> {
    src: &'a Source,
    segment: usize,
}

impl Compiler<'_> {
    fn err(&self, key: Option<&str>, kind: &str, msg: String) -> FileError {
        let loc = self.src.locate_in_array_table("segment", self.segment, key);
        let field = key.map(|k| format!(" {k}")).unwrap_or_default();
        self.src.error(
            loc,
            format!("segment {} ({kind}){field}: {msg}", self.segment + 1),
        )
    }

    fn finite(&self, kind: &str, key: &str, v: f64) -> Result<f64, FileError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(
                Some(key),
                kind,
                format!("expected a finite number, got {v}"),
            ))
        }
    }

    fn positive(&self, kind: &str, key: &str, v: f64) -> Result<f64, FileError> {
        let v = self.finite(kind, key, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(
                Some(key),
                kind,
                format!("expected a duration or size > 0, got {v}"),
            ))
        }
    }

    fn non_negative(&self, kind: &str, key: &str, v: f64) -> Result<f64, FileError> {
        let v = self.finite(kind, key, v)?;
        if v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(Some(key), kind, format!("expected a number >= 0, got {v}")))
        }
    }

    fn altitude(&self, kind: &str, key: &str, v: f64) -> Result<f64, FileError> {
        let v = self.finite(kind, key, v)?;
        if v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(
                Some(key),
                kind,
                format!("expected z >= 0 (the ground is at z = 0), got {v}"),
            ))
        }
    }
}

fn natural_start(spec: &SegmentSpec) -> (f64, f64) {
    match spec {
        SegmentSpec::Hover(HoverSpec { x, z, .. }) => (x.unwrap_or(0.0), z.unwrap_or(0.0)),
        SegmentSpec::Waypoints(WaypointsSpec { points, .. }) => {
            points.first().map_or((0.0, 0.0), |p| (p.x, p.z))
        }
        SegmentSpec::Ellipse(EllipseSpec {
            center,
            semi_axes,
            phase_deg,
            ..
        }) => {
            let (s, c) = phase_deg.unwrap_or(0.0).to_radians().sin_cos();
            (center.x + semi_axes.x * s, center.z - semi_axes.z * c)
        }
        SegmentSpec::Takeoff(_) | SegmentSpec::Land(_) => (0.0, 0.0),
    }
}

/// Least time between two switches of gain profile, s: each gain set is certified on its own, and a dwell
/// time between switches keeps the switched system from chattering between Lyapunov functions.
pub const PROFILE_MIN_DWELL_S: f64 = 2.0;

fn compile(src: &Source, spec: MissionSpec) -> Result<Mission, FileError> {
    let top =
        |key: &str, msg: String| src.error(src.locate_key(None, key), format!("{key}: {msg}"));
    if spec.segment.is_empty() {
        return Err(src.error(None, "expected at least one [[segment]] (kind = \"hover\", \"waypoints\", \"ellipse\", \"takeoff\" or \"land\")"));
    }
    let settle_time_s = spec.settle_time_s.unwrap_or(5.0);
    if !settle_time_s.is_finite() || settle_time_s < 0.0 {
        return Err(top(
            "settle_time_s",
            format!("expected a finite time >= 0 s, got {settle_time_s}"),
        ));
    }
    let params = spec.params.unwrap_or_default();
    if let Err((key, msg)) = params.validate() {
        return Err(src.error(
            src.locate_key(Some("params"), key),
            format!("[params] {key}: {msg}"),
        ));
    }
    let control = spec.control.unwrap_or_default();
    if let Err((key, msg)) = control.validate() {
        return Err(src.error(
            src.locate_key(Some("control"), key),
            format!("[control] {key}: {msg}"),
        ));
    }
    let drone = spec.drone.unwrap_or_default();
    if let Err((key, msg)) = drone.validate() {
        return Err(src.error(
            src.locate_key(Some("drone"), key),
            format!("[drone] {key}: {msg}"),
        ));
    }
    let start = match spec.start {
        Some(p) => {
            for (k, v) in [("x", p.x), ("z", p.z)] {
                if !v.is_finite() {
                    return Err(src.error(
                        src.locate_key(Some("start"), k),
                        format!("[start] {k}: expected a finite number, got {v}"),
                    ));
                }
            }
            if p.z < 0.0 {
                return Err(src.error(
                    src.locate_key(Some("start"), "z"),
                    format!(
                        "[start] z: expected z >= 0 (the ground is at z = 0), got {}",
                        p.z
                    ),
                ));
            }
            (p.x, p.z)
        }
        None => natural_start(&spec.segment[0]),
    };

    let mut pieces = Vec::new();
    let mut waypoints = Vec::new();
    let mut t = 0.0;
    let mut at = start;
    for (i, seg) in spec.segment.iter().enumerate() {
        let c = Compiler { src, segment: i };
        let kind = seg.kind();
        let mut push = |duration_s: f64,
                        piece: Piece,
                        is_setpoint: bool,
                        t: &mut f64,
                        arrival: Option<Arrival>| {
            pieces.push(TimedPiece {
                t0_s: *t,
                duration_s,
                piece,
                segment: i,
                is_setpoint,
                arrival,
            });
            *t += duration_s;
        };
        match *seg {
            SegmentSpec::Hover(HoverSpec {
                x, z, duration_s, ..
            }) => {
                let x = c.finite(kind, "x", x.unwrap_or(at.0))?;
                let z = c.altitude(kind, "z", z.unwrap_or(at.1))?;
                let d = c.positive(kind, "duration_s", duration_s)?;
                push(d, Piece::Hold { x, z }, true, &mut t, None);
                waypoints.push((x, z));
                at = (x, z);
            }
            SegmentSpec::Waypoints(WaypointsSpec {
                ref points,
                transition_s,
                ref advance,
                acceptance_radius_m,
                ref on_timeout,
                ..
            }) => {
                let on_arrival = match advance.as_deref() {
                    None | Some("on_clock") => false,
                    Some("on_arrival") => true,
                    Some(other) => {
                        return Err(c.err(
                            Some("advance"),
                            kind,
                            format!("expected \"on_clock\" or \"on_arrival\", got \"{other}\""),
                        ));
                    }
                };
                let abort_on_timeout = match on_timeout.as_deref() {
                    None | Some("next") => false,
                    Some("abort") => true,
                    Some(other) => {
                        return Err(c.err(
                            Some("on_timeout"),
                            kind,
                            format!("expected \"next\" or \"abort\", got \"{other}\""),
                        ));
                    }
                };
                let radius_m = c.positive(
                    kind,
                    "acceptance_radius_m",
                    acceptance_radius_m.unwrap_or(0.05),
                )?;
                if points.is_empty() {
                    return Err(c.err(
                        Some("points"),
                        kind,
                        "expected at least one point { x = .., z = .., hold_s = .. }".into(),
                    ));
                }
                let tr = c.non_negative(kind, "transition_s", transition_s.unwrap_or(0.0))?;
                for (k, p) in points.iter().enumerate() {
                    let item_err = |what: &str, v: f64, expected: &str| {
                        let loc = src.locate_array_item("segment", i, "points", k);
                        src.error(loc, format!("segment {} (waypoints) points[{k}].{what}: expected {expected}, got {v}", i + 1))
                    };
                    if !p.x.is_finite() {
                        return Err(item_err("x", p.x, "a finite number"));
                    }
                    if !p.z.is_finite() || p.z < 0.0 {
                        return Err(item_err(
                            "z",
                            p.z,
                            "a finite z >= 0 (the ground is at z = 0)",
                        ));
                    }
                    if !p.hold_s.is_finite() || p.hold_s <= 0.0 {
                        return Err(item_err("hold_s", p.hold_s, "a finite hold time > 0 s"));
                    }
                    if tr > 0.0 {
                        push(
                            tr,
                            Piece::Move {
                                from: at,
                                to: (p.x, p.z),
                            },
                            false,
                            &mut t,
                            None,
                        );
                    }
                    if on_arrival {
                        let timeout_s = p.timeout_s.unwrap_or(30.0);
                        if !timeout_s.is_finite() || timeout_s <= 0.0 {
                            return Err(item_err(
                                "timeout_s",
                                timeout_s,
                                "a finite time-out > 0 s",
                            ));
                        }
                        let arrival = Arrival {
                            radius_m,
                            hold_s: p.hold_s,
                            timeout_s,
                            abort_on_timeout,
                            point: waypoints.len(),
                        };
                        push(
                            timeout_s + p.hold_s,
                            Piece::Hold { x: p.x, z: p.z },
                            true,
                            &mut t,
                            Some(arrival),
                        );
                    } else {
                        if p.timeout_s.is_some() {
                            let loc = src.locate_array_item("segment", i, "points", k);
                            return Err(src.error(loc, format!("segment {} (waypoints) points[{k}].timeout_s: only with advance = \"on_arrival\"", i + 1)));
                        }
                        push(p.hold_s, Piece::Hold { x: p.x, z: p.z }, true, &mut t, None);
                    }
                    waypoints.push((p.x, p.z));
                    at = (p.x, p.z);
                }
            }
            SegmentSpec::Ellipse(EllipseSpec {
                center,
                semi_axes,
                period_s,
                phase_deg,
                laps,
                ..
            }) => {
                c.finite(kind, "center", center.x)?;
                c.finite(kind, "center", center.z)?;
                c.positive(kind, "semi_axes", semi_axes.x)?;
                c.positive(kind, "semi_axes", semi_axes.z)?;
                let period = c.positive(kind, "period_s", period_s)?;
                let phase = c
                    .finite(kind, "phase_deg", phase_deg.unwrap_or(0.0))?
                    .to_radians();
                let laps = c.positive(kind, "laps", laps.unwrap_or(1.0))?;
                if center.z - semi_axes.z < 0.0 {
                    return Err(c.err(
                        Some("semi_axes"),
                        kind,
                        format!(
                            "the lowest point z = center.z - semi_axes.z = {} is below the ground (expected >= 0)",
                            center.z - semi_axes.z
                        ),
                    ));
                }
                let piece = TimedPiece {
                    t0_s: t,
                    duration_s: laps * period,
                    piece: Piece::Ellipse {
                        center: (center.x, center.z),
                        semi_axes: (semi_axes.x, semi_axes.z),
                        omega: TAU / period,
                        phase,
                    },
                    segment: i,
                    is_setpoint: false,
                    arrival: None,
                };
                let end = piece.reference(piece.duration_s);
                push(piece.duration_s, piece.piece, false, &mut t, None);
                at = (end.x, end.z);
            }
            SegmentSpec::Takeoff(TakeoffSpec {
                altitude_m,
                duration_s,
                ..
            }) => {
                let alt = c.positive(kind, "altitude_m", altitude_m)?;
                let d = c.positive(
                    kind,
                    "duration_s",
                    duration_s.unwrap_or((2.0 * (alt - at.1).abs()).max(2.0)),
                )?;
                waypoints.push(at);
                push(
                    d,
                    Piece::Move {
                        from: at,
                        to: (at.0, alt),
                    },
                    false,
                    &mut t,
                    None,
                );
                at = (at.0, alt);
            }
            SegmentSpec::Land(LandSpec {
                duration_s, hold_s, ..
            }) => {
                let d = c.positive(
                    kind,
                    "duration_s",
                    duration_s.unwrap_or((2.0 * at.1).max(2.0)),
                )?;
                let hold = c.non_negative(kind, "hold_s", hold_s.unwrap_or(2.0))?;
                push(
                    d,
                    Piece::Move {
                        from: at,
                        to: (at.0, 0.0),
                    },
                    false,
                    &mut t,
                    None,
                );
                at = (at.0, 0.0);
                if hold > 0.0 {
                    push(hold, Piece::Hold { x: at.0, z: 0.0 }, false, &mut t, None);
                }
                waypoints.push(at);
            }
        }
    }

    let gains_path = spec.gains.as_deref().map(|g| relative_to(&src.path, g));
    if let Some(g) = &gains_path
        && !g.exists()
    {
        return Err(top(
            "gains",
            format!("gains file {} does not exist", g.display()),
        ));
    }
    let profiles: Vec<(String, PathBuf)> = spec
        .profiles
        .iter()
        .flatten()
        .map(|(name, file)| (name.clone(), relative_to(&src.path, file)))
        .collect();
    let mut segment_profiles = Vec::with_capacity(spec.segment.len());
    let mut last_switch: Option<(f64, usize)> = None;
    for (i, seg) in spec.segment.iter().enumerate() {
        let Some(name) = seg.profile() else {
            segment_profiles.push(None);
            continue;
        };
        let at_err = |msg: String| {
            src.error(
                src.locate_in_array_table("segment", i, Some("gains")),
                format!("segment {} ({}) gains: {msg}", i + 1, seg.kind()),
            )
        };
        let Some(k) = profiles.iter().position(|(n, _)| n == name) else {
            let known: Vec<&str> = profiles.iter().map(|(n, _)| n.as_str()).collect();
            return Err(at_err(format!(
                "no profile `{name}` in [profiles] (it has: {})",
                if known.is_empty() {
                    "none".into()
                } else {
                    known.join(", ")
                }
            )));
        };
        let t0 = pieces
            .iter()
            .find(|p: &&TimedPiece| p.segment == i)
            .map_or(0.0, |p| p.t0_s);
        if let Some((t_prev, prev)) = last_switch
            && prev != k
            && t0 - t_prev < PROFILE_MIN_DWELL_S
        {
            return Err(at_err(format!(
                "switches to `{name}` {:.2} s after the last switch: at least {PROFILE_MIN_DWELL_S} s between switches",
                t0 - t_prev
            )));
        }
        if last_switch.is_none_or(|(_, prev)| prev != k) {
            last_switch = Some((t0, k));
        }
        segment_profiles.push(Some(k));
    }
    Ok(Mission {
        name: spec.name.unwrap_or_else(|| {
            src.path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        }),
        path: src.path.clone(),
        settle_time_s,
        start,
        params,
        control,
        drone,
        gains_path,
        source: src.text.clone(),
        profiles,
        segment_profiles,
        pieces,
        waypoints,
    })
}

/// A drone profile (`--drone-config FILE`): a `[drone]` table as in a mission file, and nothing else.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DroneProfile {
    drone: DroneConfig,
}

/// Loads and validates a drone profile file.
pub fn load_drone_profile(path: &Path) -> Result<DroneConfig, FileError> {
    let src = Source::read(path)?;
    let p: DroneProfile = src.parse()?;
    p.drone.validate().map_err(|(key, msg)| {
        src.error(
            src.locate_key(Some("drone"), key),
            format!("[drone] {key}: {msg}"),
        )
    })?;
    Ok(p.drone)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        };
        let to = Reference {
            x: 0.0,
            z: 0.5,
            xdot: 0.157,
            zdot: 0.0,
            xddot: 0.0,
            zddot: 0.0082,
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
