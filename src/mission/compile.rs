//! A mission file compiled into its timeline: the settings checked, then one function per segment kind
//! appending its pieces, then the gain profiles the segments name with their dwell times. Every error names
//! the file, the line and what was expected.

use std::f64::consts::TAU;
use std::path::PathBuf;

use super::checks::{Compiler, altitude_error, heading_words, reach_error, reach_error_on};
use super::spec::{
    EllipseSpec, HeadingSpec, HoverSpec, LandSpec, MissionSpec, OrbitSpec, PointSpec as PointSpecY,
    SegmentSpec, SwitchingSpec, TakeoffSpec, WaypointSpec, WaypointsSpec,
};
use super::{Arrival, LateralMode, Mission, Piece, Switching, TimedPiece};
use crate::files::{FileError, Source, relative_to};
use crate::params::{ControlSettings, DroneConfig, PhysicalParams};

/// Least time between two switches of gain profile, s: each gain set is certified on its own, and a dwell
/// time between switches keeps the switched system from chattering between Lyapunov functions.
pub const PROFILE_MIN_DWELL_S: f64 = 2.0;

/// The timeline as it is built, segment by segment.
struct Timeline {
    pieces: Vec<TimedPiece>,
    waypoints: Vec<(f64, f64)>,
    /// Where the timeline has got to, s.
    t: f64,
    /// Where the reference is there, (x, z).
    at: (f64, f64),
    /// And its y, m.
    at_y: f64,
    /// The y of the set-points placed.
    waypoints_y: Vec<f64>,
    /// The heading the next pieces fly (`None`: the line of sight in a 3-D mission, 0 in the plane).
    heading: Option<f64>,
    /// Whether a segment placed something off the XZ plane (a y, a heading, an orbit).
    spatial: bool,
}

impl Timeline {
    fn push(
        &mut self,
        segment: usize,
        duration_s: f64,
        piece: Piece,
        is_setpoint: bool,
        arrival: Option<Arrival>,
    ) {
        self.pieces.push(TimedPiece {
            t0_s: self.t,
            duration_s,
            piece,
            segment,
            is_setpoint,
            arrival,
            heading: self.heading,
        });
        self.t += duration_s;
    }

    /// A set-point placed, for display.
    fn place(&mut self, at: (f64, f64), y: f64) {
        self.waypoints.push(at);
        self.waypoints_y.push(y);
    }
}

/// Where a segment starts when the mission has no `[start]`.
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
        SegmentSpec::Orbit(OrbitSpec {
            center,
            radius_m,
            altitude_m,
            phase_deg,
            ..
        }) => (
            center.x + radius_m * phase_deg.unwrap_or(0.0).to_radians().cos(),
            *altitude_m,
        ),
        SegmentSpec::Takeoff(_) | SegmentSpec::Land(_) => (0.0, 0.0),
    }
}

/// The mission-wide settings of a file, checked.
struct Settings {
    settle_time_s: f64,
    params: PhysicalParams,
    control: ControlSettings,
    drone: DroneConfig,
    start: (f64, f64),
    start_y: f64,
}

fn settings(src: &Source, spec: &MissionSpec) -> Result<Settings, FileError> {
    let table = |table: &str, key: &str, msg: String| {
        src.error(
            src.locate_key(Some(table), key),
            format!("[{table}] {key}: {msg}"),
        )
    };
    let settle_time_s = spec.settle_time_s.unwrap_or(5.0);
    if !settle_time_s.is_finite() || settle_time_s < 0.0 {
        return Err(src.error(
            src.locate_key(None, "settle_time_s"),
            format!(
                "settle_time_s: expected a finite time >= 0 s, got {}",
                crate::text::number(settle_time_s)
            ),
        ));
    }
    let params = spec.params.unwrap_or_default();
    params
        .validate()
        .map_err(|(key, msg)| table("params", key, msg))?;
    let control = spec.control.unwrap_or_default();
    control
        .validate()
        .map_err(|(key, msg)| table("control", key, msg))?;
    let drone = spec.drone.unwrap_or_default();
    drone
        .validate()
        .map_err(|(key, msg)| table("drone", key, msg))?;
    let start = match spec.start {
        Some(p) => {
            for (k, v) in [("x", p.x), ("z", p.z)] {
                if !v.is_finite() {
                    return Err(table(
                        "start",
                        k,
                        format!("expected a finite number, got {}", crate::text::number(v)),
                    ));
                }
            }
            if let Some(e) = reach_error(p.x) {
                return Err(table("start", "x", e));
            }
            if let Some(e) = altitude_error(p.z) {
                return Err(table("start", "z", e));
            }
            (p.x, p.z)
        }
        None => natural_start(&spec.segment[0]),
    };
    let start_y = match (spec.start, &spec.segment[0]) {
        (Some(PointSpecY { y: Some(y), .. }), _) => {
            if !y.is_finite() || reach_error(y).is_some() {
                return Err(table(
                    "start",
                    "y",
                    format!("expected a finite |y| <= {} m", Mission::MAX_REACH_M),
                ));
            }
            y
        }
        (Some(_), _) => 0.0,
        (None, SegmentSpec::Waypoints(w)) => w.points.first().and_then(|p| p.y).unwrap_or(0.0),
        (None, SegmentSpec::Orbit(o)) => {
            o.center.y + o.radius_m * o.phase_deg.unwrap_or(0.0).to_radians().sin()
        }
        (None, SegmentSpec::Ellipse(e)) => e.center.y.unwrap_or(0.0),
        (None, _) => 0.0,
    };
    let start_y = if start_y.is_finite() { start_y } else { 0.0 };
    Ok(Settings {
        settle_time_s,
        params,
        control,
        drone,
        start,
        start_y,
    })
}

/// `kind = "hover"`: one set-point held.
fn hover(c: &Compiler, tl: &mut Timeline, s: &HoverSpec) -> Result<(), FileError> {
    let x = c.reach("x", "x", s.x.unwrap_or(tl.at.0))?;
    let z = c.altitude("z", s.z.unwrap_or(tl.at.1))?;
    let d = c.positive("duration_s", s.duration_s)?;
    let y = tl.at_y;
    tl.push(c.segment, d, Piece::Hold { x, z, y }, true, None);
    tl.place((x, z), y);
    tl.at = (x, z);
    Ok(())
}

/// How the points of a waypoints segment advance.
struct Advancing {
    on_arrival: bool,
    abort_on_timeout: bool,
    radius_m: f64,
    transition_s: f64,
}

/// `kind = "waypoints"`: set-points one after the other, each behind an optional smooth move.
fn waypoints(c: &Compiler, tl: &mut Timeline, s: &WaypointsSpec) -> Result<(), FileError> {
    let adv = Advancing {
        on_arrival: c.choice("advance", s.advance.as_deref(), "on_clock", "on_arrival")?,
        abort_on_timeout: c.choice("on_timeout", s.on_timeout.as_deref(), "next", "abort")?,
        radius_m: c.positive(
            "acceptance_radius_m",
            s.acceptance_radius_m
                .unwrap_or(Mission::DEFAULT_ACCEPTANCE_RADIUS_M),
        )?,
        transition_s: 0.0,
    };
    if s.points.is_empty() {
        return Err(c.err(
            Some("points"),
            "expected at least one point { x = .., z = .., hold_s = .. }".into(),
        ));
    }
    let adv = Advancing {
        transition_s: c.non_negative("transition_s", s.transition_s.unwrap_or(0.0))?,
        ..adv
    };
    for (k, p) in s.points.iter().enumerate() {
        waypoint(c, tl, &adv, k, p)?;
    }
    Ok(())
}

/// Point `k` of a waypoints segment: checked, then its move and its hold.
fn waypoint(
    c: &Compiler,
    tl: &mut Timeline,
    adv: &Advancing,
    k: usize,
    p: &WaypointSpec,
) -> Result<(), FileError> {
    if !p.x.is_finite() || reach_error(p.x).is_some() {
        let expected = format!("a finite |x| <= {} m", Mission::MAX_REACH_M);
        return Err(c.point_err(k, "x", p.x, &expected));
    }
    if !p.z.is_finite() || p.z < 0.0 {
        return Err(c.point_err(k, "z", p.z, "a finite z >= 0 (the ground is at z = 0)"));
    }
    if p.z > Mission::MAX_ALTITUDE_M {
        let expected = format!(
            "z <= {} m (the highest altitude_max the drone takes)",
            Mission::MAX_ALTITUDE_M
        );
        return Err(c.point_err(k, "z", p.z, &expected));
    }
    if !p.hold_s.is_finite() || p.hold_s <= 0.0 {
        return Err(c.point_err(k, "hold_s", p.hold_s, "a finite hold time > 0 s"));
    }
    let y = p.y.unwrap_or(tl.at_y);
    if !y.is_finite() || reach_error(y).is_some() {
        let expected = format!("a finite |y| <= {} m", Mission::MAX_REACH_M);
        return Err(c.point_err(k, "y", y, &expected));
    }
    tl.spatial |= p.y.is_some() || p.heading.is_some();
    tl.heading = match &p.heading {
        None => None,
        Some(HeadingSpec::Word(w)) if w == "los" => None,
        Some(HeadingSpec::Degrees(d)) if d.is_finite() && d.abs() <= 360.0 => {
            Some(super::wrap_pi(d.to_radians()))
        }
        Some(h) => {
            let loc = c.src.locate_array_item("segment", c.segment, "points", k);
            return Err(c.src.error(
                loc,
                format!(
                    "segment {} (waypoints) points[{k}].heading: expected \"los\" or an angle from -360 to \
                     360 deg, got {}",
                    c.segment + 1,
                    heading_words(h)
                ),
            ));
        }
    };
    if adv.transition_s > 0.0 {
        let piece = Piece::Move {
            from: tl.at,
            to: (p.x, p.z),
            y: (tl.at_y, y),
        };
        tl.push(c.segment, adv.transition_s, piece, false, None);
    }
    let hold = Piece::Hold { x: p.x, z: p.z, y };
    if adv.on_arrival {
        let timeout_s = p.timeout_s.unwrap_or(30.0);
        if !timeout_s.is_finite() || timeout_s <= 0.0 {
            return Err(c.point_err(k, "timeout_s", timeout_s, "a finite time-out > 0 s"));
        }
        let arrival = Arrival {
            radius_m: adv.radius_m,
            hold_s: p.hold_s,
            timeout_s,
            abort_on_timeout: adv.abort_on_timeout,
            point: tl.waypoints.len(),
        };
        tl.push(c.segment, timeout_s + p.hold_s, hold, true, Some(arrival));
    } else {
        if p.timeout_s.is_some() {
            let loc = c.src.locate_array_item("segment", c.segment, "points", k);
            return Err(c.src.error(
                loc,
                format!(
                    "segment {} (waypoints) points[{k}].timeout_s: only with advance = \"on_arrival\"",
                    c.segment + 1
                ),
            ));
        }
        tl.push(c.segment, p.hold_s, hold, true, None);
    }
    tl.place((p.x, p.z), y);
    tl.at = (p.x, p.z);
    tl.at_y = y;
    Ok(())
}

/// `kind = "ellipse"`: laps of the paper's ellipse.
fn ellipse(c: &Compiler, tl: &mut Timeline, s: &EllipseSpec) -> Result<(), FileError> {
    let (center, semi_axes) = (s.center, s.semi_axes);
    c.reach("center", "x", center.x)?;
    c.altitude("center", center.z)?;
    c.positive("semi_axes", semi_axes.x)?;
    c.positive("semi_axes", semi_axes.z)?;
    let heading = c
        .turn_deg("heading_deg", s.heading_deg.unwrap_or(0.0))?
        .to_radians();
    let center_y = c.reach("center", "y", center.y.unwrap_or(0.0))?;
    // The plane turned by the heading: its horizontal extent on x and on y.
    let (extent_x, extent_y) = (
        semi_axes.x * heading.cos().abs(),
        semi_axes.x * heading.sin().abs(),
    );
    for (axis, v, extent) in [("x", center.x, extent_x), ("y", center_y, extent_y)] {
        for end in [v - extent, v + extent] {
            if let Some(e) = reach_error_on(axis, end) {
                return Err(c.err(
                    Some("semi_axes"),
                    format!("the ellipse reaches past its bound: {e}"),
                ));
            }
        }
    }
    if let Some(e) = altitude_error(center.z + semi_axes.z) {
        return Err(c.err(Some("semi_axes"), format!("the ellipse's top: {e}")));
    }
    let period = c.positive("period_s", s.period_s)?;
    c.lap(semi_axes.x, semi_axes.z, TAU / period, false)?;
    let phase = c
        .turn_deg("phase_deg", s.phase_deg.unwrap_or(0.0))?
        .to_radians();
    let laps = c.positive("laps", s.laps.unwrap_or(1.0))?;
    if center.z - semi_axes.z < 0.0 {
        return Err(c.err(
            Some("semi_axes"),
            format!(
                "the lowest point z = center.z - semi_axes.z = {} is below the ground (expected >= 0)",
                center.z - semi_axes.z
            ),
        ));
    }
    if semi_axes.y.is_some() {
        return Err(c.err(
            Some("semi_axes"),
            "expected { x = .., z = .. }: the ellipse's plane is set by heading_deg, not by a y"
                .into(),
        ));
    }
    tl.spatial |= heading != 0.0 || center_y != 0.0;
    // The plane's heading is flown (the drone faces along the plane).
    tl.heading = tl.spatial.then_some(heading);
    let piece = TimedPiece {
        t0_s: tl.t,
        duration_s: laps * period,
        piece: Piece::Ellipse {
            center: (center.x, center.z),
            semi_axes: (semi_axes.x, semi_axes.z),
            omega: TAU / period,
            phase,
            center_y,
            heading,
        },
        segment: c.segment,
        is_setpoint: false,
        arrival: None,
        heading: tl.heading,
    };
    let end = piece.reference(piece.duration_s);
    tl.push(c.segment, piece.duration_s, piece.piece, false, None);
    tl.at = (end.x, end.z);
    tl.at_y = end.y;
    Ok(())
}

/// `kind = "orbit"`: laps of a horizontal circle.
fn orbit(c: &Compiler, tl: &mut Timeline, s: &OrbitSpec) -> Result<(), FileError> {
    let (cx, cy) = (
        c.reach("center", "x", s.center.x)?,
        c.reach("center", "y", s.center.y)?,
    );
    let r = c.positive("radius_m", s.radius_m)?;
    for (axis, v) in [("x", cx - r), ("x", cx + r), ("y", cy - r), ("y", cy + r)] {
        if let Some(e) = reach_error_on(axis, v) {
            return Err(c.err(
                Some("radius_m"),
                format!("the orbit reaches past its bound: {e}"),
            ));
        }
    }
    let z = c.altitude("altitude_m", s.altitude_m)?;
    let period = c.positive("period_s", s.period_s)?;
    c.lap(r, 0.0, TAU / period, true)?;
    let phase = c
        .turn_deg("phase_deg", s.phase_deg.unwrap_or(0.0))?
        .to_radians();
    let laps = c.positive("laps", s.laps.unwrap_or(1.0))?;
    let heading = match &s.heading {
        None => None,
        Some(HeadingSpec::Word(w)) if w == "tangent" => None,
        Some(HeadingSpec::Degrees(d)) if d.is_finite() && d.abs() <= 360.0 => {
            Some(super::wrap_pi(d.to_radians()))
        }
        Some(h) => {
            return Err(c.err(
                Some("heading"),
                format!(
                    "expected \"tangent\" or an angle from -360 to 360 deg, got {}",
                    heading_words(h)
                ),
            ));
        }
    };
    tl.spatial = true;
    let piece = Piece::Orbit {
        center: (cx, cy),
        z,
        radius_m: r,
        omega: TAU / period,
        phase,
        heading,
    };
    let timed = TimedPiece {
        t0_s: tl.t,
        duration_s: laps * period,
        piece,
        segment: c.segment,
        is_setpoint: false,
        arrival: None,
        heading: None,
    };
    let (start, end) = (timed.reference(0.0), timed.reference(timed.duration_s));
    // The tangent heading is the piece's own (`TimedPiece::heading` stays the line of sight's None; the
    // supervisor follows the reference's psi on an orbit).
    tl.heading = Some(start.psi);
    tl.push(c.segment, timed.duration_s, piece, false, None);
    tl.at = (end.x, end.z);
    tl.at_y = end.y;
    tl.heading = Some(end.psi);
    Ok(())
}

/// `[switching]` checked, over its defaults.
fn switching(src: &Source, s: Option<&SwitchingSpec>) -> Result<Switching, FileError> {
    let d = Switching::default();
    let Some(s) = s else {
        return Ok(d);
    };
    let err = |key: &str, msg: String| {
        src.error(
            src.locate_key(Some("switching"), key),
            format!("[switching] {key}: {msg}"),
        )
    };
    let lateral = match s.lateral.as_deref() {
        None | Some("yz") => LateralMode::Yz,
        Some("none") => LateralMode::None,
        Some(o) => {
            return Err(err(
                "lateral",
                format!("expected \"yz\" or \"none\", got \"{o}\""),
            ));
        }
    };
    let angle = |key: &str, v: Option<f64>, default_rad: f64| -> Result<f64, FileError> {
        match v {
            None => Ok(default_rad),
            Some(d) if d.is_finite() && d > 0.0 && d < 180.0 => Ok(d.to_radians()),
            Some(d) => Err(err(
                key,
                format!(
                    "expected degrees in (0, 180), got {}",
                    crate::text::number(d)
                ),
            )),
        }
    };
    let yaw_in_rad = angle("yaw_in_deg", s.yaw_in_deg, d.yaw_in_rad)?;
    let yaw_out_rad = angle("yaw_out_deg", s.yaw_out_deg, d.yaw_out_rad)?;
    if yaw_out_rad <= yaw_in_rad {
        return Err(err(
            "yaw_out_deg",
            format!(
                "expected more than yaw_in_deg = {} (the band between them is the hysteresis)",
                crate::text::number(yaw_in_rad.to_degrees())
            ),
        ));
    }
    let non_negative = |key: &str, v: Option<f64>, default: f64| -> Result<f64, FileError> {
        match v {
            None => Ok(default),
            Some(x) if (0.0..=60.0).contains(&x) => Ok(x),
            Some(x) => Err(err(
                key,
                format!(
                    "expected a finite number in [0, 60], got {}",
                    crate::text::number(x)
                ),
            )),
        }
    };
    Ok(Switching {
        lateral,
        yaw_in_rad,
        yaw_out_rad,
        dwell_s: non_negative("dwell_s", s.dwell_s, d.dwell_s)?,
        freeze_radius_m: non_negative("freeze_radius_m", s.freeze_radius_m, d.freeze_radius_m)?,
    })
}

/// `kind = "takeoff"`: a vertical minimum-jerk climb.
fn takeoff(c: &Compiler, tl: &mut Timeline, s: &TakeoffSpec) -> Result<(), FileError> {
    let alt = c.positive("altitude_m", s.altitude_m)?;
    c.altitude("altitude_m", alt)?;
    let d = c.positive(
        "duration_s",
        s.duration_s
            .unwrap_or((2.0 * (alt - tl.at.1).abs()).max(2.0)),
    )?;
    tl.place(tl.at, tl.at_y);
    let to = (tl.at.0, alt);
    let piece = Piece::Move {
        from: tl.at,
        to,
        y: (tl.at_y, tl.at_y),
    };
    tl.push(c.segment, d, piece, false, None);
    tl.at = to;
    Ok(())
}

/// `kind = "land"`: a vertical minimum-jerk descent to the ground, then a hold there.
fn land(c: &Compiler, tl: &mut Timeline, s: &LandSpec) -> Result<(), FileError> {
    let d = c.positive(
        "duration_s",
        s.duration_s.unwrap_or((2.0 * tl.at.1).max(2.0)),
    )?;
    let hold = c.non_negative("hold_s", s.hold_s.unwrap_or(2.0))?;
    let to = (tl.at.0, 0.0);
    let y = tl.at_y;
    let piece = Piece::Move {
        from: tl.at,
        to,
        y: (y, y),
    };
    tl.push(c.segment, d, piece, false, None);
    tl.at = to;
    if hold > 0.0 {
        tl.push(
            c.segment,
            hold,
            Piece::Hold { x: to.0, z: 0.0, y },
            false,
            None,
        );
    }
    tl.place(tl.at, y);
    Ok(())
}

/// The earliest time segment `segment` can start, s: every piece before it as short as it can be (an
/// on-arrival point ends once the drone has held within its radius for `hold_s`, which can be at once).
fn earliest_start(pieces: &[TimedPiece], segment: usize) -> f64 {
    pieces
        .iter()
        .take_while(|p| p.segment < segment)
        .map(|p| {
            p.arrival
                .map_or(p.duration_s, |a| a.hold_s.min(p.duration_s))
        })
        .sum()
}

/// The `[profiles]` of a mission and the profile each segment names, with the dwell time between switches
/// checked on the timeline.
type Profiles = (Vec<(String, PathBuf)>, Vec<Option<usize>>);

fn profiles(
    src: &Source,
    spec: &MissionSpec,
    pieces: &[TimedPiece],
) -> Result<Profiles, FileError> {
    let profiles: Vec<(String, PathBuf)> = spec
        .profiles
        .iter()
        .flatten()
        .map(|(name, file)| (name.clone(), relative_to(&src.path, file)))
        .collect();
    let mut segment_profiles = Vec::with_capacity(spec.segment.len());
    // (earliest time, profile, segment) of the last switch.
    let mut last_switch: Option<(f64, usize, usize)> = None;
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
        let t0 = earliest_start(pieces, i);
        if let Some((t_prev, prev, prev_segment)) = last_switch
            && prev != k
            && t0 - t_prev < PROFILE_MIN_DWELL_S
        {
            // Rounded down: a dwell just short of the limit never reads as the limit.
            let dwell_ms = ((t0 - t_prev) * 1000.0).floor() / 1000.0;
            let on_arrival = pieces
                .iter()
                .any(|p| (prev_segment..i).contains(&p.segment) && p.arrival.is_some());
            let why = if on_arrival {
                " (an on-arrival point can end once its hold_s has passed)"
            } else {
                ""
            };
            return Err(at_err(format!(
                "switches to `{name}` as soon as {dwell_ms:.3} s after the last switch{why}: at least \
                 {PROFILE_MIN_DWELL_S} s between switches"
            )));
        }
        if last_switch.is_none_or(|(_, prev, _)| prev != k) {
            last_switch = Some((t0, k, i));
        }
        segment_profiles.push(Some(k));
    }
    Ok((profiles, segment_profiles))
}

/// Compiles a parsed mission file into its mission.
pub(super) fn compile(src: &Source, spec: MissionSpec) -> Result<Mission, FileError> {
    if spec.segment.is_empty() {
        return Err(src.error(None, "expected at least one [[segment]] (kind = \"hover\", \"waypoints\", \"ellipse\", \"takeoff\" or \"land\")"));
    }
    let set = settings(src, &spec)?;
    let mut tl = Timeline {
        pieces: Vec::new(),
        waypoints: Vec::new(),
        t: 0.0,
        at: set.start,
        at_y: set.start_y,
        waypoints_y: Vec::new(),
        heading: None,
        spatial: set.start_y != 0.0,
    };
    for (i, seg) in spec.segment.iter().enumerate() {
        let c = Compiler {
            src,
            segment: i,
            kind: seg.kind(),
            drone: set.drone,
            gravity_mps2: set.params.gravity_mps2,
        };
        let before = tl.pieces.len();
        match seg {
            SegmentSpec::Hover(s) => hover(&c, &mut tl, s)?,
            SegmentSpec::Waypoints(s) => waypoints(&c, &mut tl, s)?,
            SegmentSpec::Ellipse(s) => ellipse(&c, &mut tl, s)?,
            SegmentSpec::Orbit(s) => orbit(&c, &mut tl, s)?,
            SegmentSpec::Takeoff(s) => takeoff(&c, &mut tl, s)?,
            SegmentSpec::Land(s) => land(&c, &mut tl, s)?,
        }
        c.moves(&tl.pieces[before..])?;
    }
    let gains_path = spec.gains.as_deref().map(|g| relative_to(&src.path, g));
    if let Some(g) = &gains_path
        && !g.exists()
    {
        return Err(src.error(
            src.locate_key(None, "gains"),
            format!("gains: gains file {} does not exist", g.display()),
        ));
    }
    let (profiles, segment_profiles) = profiles(src, &spec, &tl.pieces)?;
    let total_s = tl.pieces.last().map_or(0.0, TimedPiece::t1_s);
    // NaN or beyond: refused.
    if total_s.is_nan() || total_s > Mission::MAX_DURATION_S {
        return Err(src.error(
            None,
            format!(
                "the mission lasts {} s: expected at most {} s (an hour, five batteries of 12 minutes; a run's \
                 memory and recording grow with its length)",
                crate::text::number(total_s),
                Mission::MAX_DURATION_S
            ),
        ));
    }
    let m = Mission {
        name: spec.name.unwrap_or_else(|| {
            src.path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        }),
        path: src.path.clone(),
        settle_time_s: set.settle_time_s,
        start: set.start,
        params: set.params,
        control: set.control,
        drone: set.drone,
        gains_path,
        source: src.text.clone(),
        profiles,
        segment_profiles,
        start_y: set.start_y,
        pieces: tl.pieces,
        waypoints: tl.waypoints,
        waypoints_y: tl.waypoints_y,
        switching: (tl.spatial || spec.switching.is_some())
            .then(|| switching(src, spec.switching.as_ref()))
            .transpose()?,
    };
    if let Some(sw) = &m.switching {
        // ALIGN's waits count: every leg that turns holds its point for `dwell_s` at least.
        let legs = m.turning_legs();
        let least_s = total_s + legs as f64 * sw.dwell_s;
        if least_s > Mission::MAX_DURATION_S {
            return Err(src.error(
                src.locate_key(Some("switching"), "dwell_s"),
                format!(
                    "the mission lasts {} s and its {legs} legs that turn each wait at least dwell_s = {} s in \
                     ALIGN before they move: at least {} s, expected at most {} s (an hour, five batteries of \
                     12 minutes)",
                    crate::text::number(total_s),
                    crate::text::number(sw.dwell_s),
                    crate::text::number(least_s),
                    Mission::MAX_DURATION_S
                ),
            ));
        }
    }
    m.check_drone(&m.drone).map_err(|(key, msg)| {
        src.error(
            src.locate_key(Some("drone"), key),
            format!("[drone] {key}: {msg}"),
        )
    })?;
    Ok(m)
}
