//! The mission file as written: one struct per table and segment kind, deserialised by serde with unknown
//! fields refused; a segment's type error re-parsed alone for its line and column. Also the drone profile file
//! (`--drone-config`), a `[drone]` table alone.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::files::{FileError, Source};
use crate::params::{ControlSettings, DroneConfig, PhysicalParams};

/// A point of the XZ plane in a mission file, m (with a `y` where a 3-D mission places it off the plane).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a point { x = .., z = .. } (y where the mission is 3-D)"
)]
pub struct PointSpec {
    /// x, m.
    pub x: f64,
    /// z (up), m.
    pub z: f64,
    /// y (to the left of +x), m: a 3-D mission's; absent, the XZ plane's 0.
    pub y: Option<f64>,
}

/// A heading as written: `"los"` (the line of sight to where the drone goes) or degrees, counter-clockwise
/// from +x seen from above.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(
    untagged,
    // An untagged enum says only this, so it says "expected" itself.
    expecting = "expected a heading: a number of degrees, or \"los\" (a waypoint) or \"tangent\" (an orbit)"
)]
pub enum HeadingSpec {
    /// Degrees.
    Degrees(f64),
    /// A word: `"los"` (waypoints) or `"tangent"` (orbit).
    Word(String),
}

/// `[switching]`: how a 3-D mission switches between aligning its heading and flying the paper's PVTOL law
/// along it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "the table [switching]")]
pub struct SwitchingSpec {
    /// `"yz"` (default): the cross-track loop flies beside the PVTOL law; `"none"`: the paper's pure switch,
    /// where only re-aligning removes a lateral error.
    pub lateral: Option<String>,
    /// ALIGN -> TRANSLATE below this heading error, degrees (default 5).
    pub yaw_in_deg: Option<f64>,
    /// TRANSLATE -> ALIGN above this heading error, degrees (default 20).
    pub yaw_out_deg: Option<f64>,
    /// Time the heading must stay aligned before translating, s (default 1).
    pub dwell_s: Option<f64>,
    /// Inside this horizontal distance of the point the heading stops following the line of sight, m
    /// (default 0.3).
    pub freeze_radius_m: Option<f64>,
}

/// One set-point of a `waypoints` segment.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a waypoint { x = .., z = .., hold_s = .. }"
)]
pub struct WaypointSpec {
    /// x, m.
    pub x: f64,
    /// z, m.
    pub z: f64,
    /// y, m (a 3-D mission's; absent: 0, or the previous point's in a 3-D mission).
    pub y: Option<f64>,
    /// The heading flown to and at the point: `"los"` (the default for 3-D legs) or degrees.
    pub heading: Option<HeadingSpec>,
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
    /// The heading of the vertical plane it is flown in, degrees (default 0: the XZ plane).
    pub heading_deg: Option<f64>,
    /// The gain profile flown from this segment on (a name of the mission's `[profiles]`).
    pub gains: Option<String>,
}

/// A horizontal centre, m.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a centre { x = .., y = .. }")]
pub struct CenterSpec {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
}

/// `kind = "orbit"`: a horizontal circle, `x = cx + r cos(w t + phase)`, `y = cy + r sin(w t + phase)`,
/// counter-clockwise seen from above, `w = 2 pi / period`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrbitSpec {
    /// Centre, m.
    pub center: CenterSpec,
    /// Radius, m.
    pub radius_m: f64,
    /// Altitude, m.
    pub altitude_m: f64,
    /// Period of one lap, s.
    pub period_s: f64,
    /// Phase at the start, degrees (0: on +x of the centre).
    pub phase_deg: Option<f64>,
    /// Number of laps (default 1).
    pub laps: Option<f64>,
    /// `"tangent"` (default) or a fixed heading in degrees.
    pub heading: Option<HeadingSpec>,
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
    /// Horizontal circle.
    Orbit(OrbitSpec),
    /// Take-off.
    Takeoff(TakeoffSpec),
    /// Landing.
    Land(LandSpec),
}

/// Re-parses segment `n` alone as its kind's struct, so that a type error gets the line and column of the
/// field (the tagged enum loses them). Returns that error, if any.
pub(super) fn segment_error(src: &Source, n: usize) -> Option<FileError> {
    let (text, kind) = src.isolate_array_table("segment", n, "kind")?;
    let result = match kind.as_str() {
        "hover" | "hold" => toml::from_str::<HoverSpec>(&text).err(),
        "waypoints" => toml::from_str::<WaypointsSpec>(&text).err(),
        "ellipse" => toml::from_str::<EllipseSpec>(&text).err(),
        "orbit" => toml::from_str::<OrbitSpec>(&text).err(),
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
    pub(super) fn profile(&self) -> Option<&str> {
        match self {
            Self::Hover(s) => s.gains.as_deref(),
            Self::Waypoints(s) => s.gains.as_deref(),
            Self::Ellipse(s) => s.gains.as_deref(),
            Self::Orbit(s) => s.gains.as_deref(),
            Self::Takeoff(s) => s.gains.as_deref(),
            Self::Land(s) => s.gains.as_deref(),
        }
    }

    pub(super) fn kind(&self) -> &'static str {
        match self {
            Self::Hover(_) => "hover",
            Self::Waypoints(_) => "waypoints",
            Self::Ellipse(_) => "ellipse",
            Self::Orbit(_) => "orbit",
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
    /// How a 3-D mission switches between aligning and translating (its presence makes the mission 3-D).
    pub switching: Option<SwitchingSpec>,
    /// Gain profiles a segment may name (`gains = "eco"`): name -> gains file, relative to the mission file.
    pub profiles: Option<std::collections::BTreeMap<String, PathBuf>>,
    /// The segments, flown in order.
    #[serde(default)]
    pub segment: Vec<SegmentSpec>,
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
