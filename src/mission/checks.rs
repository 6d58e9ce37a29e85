//! The checks a mission's fields pass as they are compiled: finite numbers, sizes and durations, altitudes,
//! positions within reach on each axis, angles within a turn, and laps and moves the drone can fly (its tilt
//! and climb limits), each error at the segment's line with what was expected.

use super::spec::HeadingSpec;
use super::{Mission, Piece, TimedPiece};
use crate::files::{FileError, Source};
use crate::params::DroneConfig;

/// The checks of one segment's fields, with errors at the segment's line.
pub(super) struct Compiler<'a> {
    pub(super) src: &'a Source,
    pub(super) segment: usize,
    pub(super) kind: &'static str,
    /// The drone the mission configures (its tilt and climb limits hold a lap).
    pub(super) drone: DroneConfig,
    /// Gravity, m/s^2 (the mission's `[params]`).
    pub(super) gravity_mps2: f64,
}

impl Compiler<'_> {
    pub(super) fn err(&self, key: Option<&str>, msg: String) -> FileError {
        let loc = self.src.locate_in_array_table("segment", self.segment, key);
        let field = key.map(|k| format!(" {k}")).unwrap_or_default();
        self.src.error(
            loc,
            format!("segment {} ({}){field}: {msg}", self.segment + 1, self.kind),
        )
    }

    pub(super) fn finite(&self, key: &str, v: f64) -> Result<f64, FileError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(
                Some(key),
                format!("expected a finite number, got {}", crate::text::number(v)),
            ))
        }
    }

    pub(super) fn positive(&self, key: &str, v: f64) -> Result<f64, FileError> {
        let v = self.finite(key, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(
                Some(key),
                format!(
                    "expected a duration or size > 0, got {}",
                    crate::text::number(v)
                ),
            ))
        }
    }

    pub(super) fn non_negative(&self, key: &str, v: f64) -> Result<f64, FileError> {
        let v = self.finite(key, v)?;
        if v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(
                Some(key),
                format!("expected a number >= 0, got {}", crate::text::number(v)),
            ))
        }
    }

    pub(super) fn altitude(&self, key: &str, v: f64) -> Result<f64, FileError> {
        let v = self.finite(key, v)?;
        altitude_error(v).map_or(Ok(v), |e| Err(self.err(Some(key), e)))
    }

    /// A horizontal position `axis` (x or y), within [`Mission::MAX_REACH_M`] of 0.
    pub(super) fn reach(&self, key: &str, axis: &str, v: f64) -> Result<f64, FileError> {
        let v = self.finite(key, v)?;
        reach_error_on(axis, v).map_or(Ok(v), |e| Err(self.err(Some(key), e)))
    }

    /// An angle in degrees within one turn either way (a heading of 1e308 degrees means nothing).
    pub(super) fn turn_deg(&self, key: &str, v: f64) -> Result<f64, FileError> {
        let v = self.finite(key, v)?;
        if v.abs() <= 360.0 {
            Ok(v)
        } else {
            Err(self.err(
                Some(key),
                format!(
                    "expected an angle from -360 to 360 deg, got {}",
                    crate::text::number(v)
                ),
            ))
        }
    }

    /// A lap at `omega` rad/s with `horizontal_m` of horizontal and `vertical_m` of vertical amplitude (a
    /// circle when `circle`), held to the drone: the tilt its acceleration and the drag at its speed need
    /// within `euler_angle_max`, its climb within `control_vz_max`.
    pub(super) fn lap(
        &self,
        horizontal_m: f64,
        vertical_m: f64,
        omega: f64,
        circle: bool,
    ) -> Result<(), FileError> {
        let g = self.gravity_mps2;
        let c = crate::params::DRAG_PER_S;
        let (speed, accel) = (omega * horizontal_m, omega * omega * horizontal_m);
        // The horizontal force per unit mass: on a circle the centripetal and the drag's at once; on an
        // ellipse the largest of the two (they peak a quarter lap apart).
        let force = if circle {
            accel.hypot(c * speed)
        } else {
            accel.max(c * speed)
        };
        let support = g - omega * omega * vertical_m;
        let tilt_max = self.drone.euler_angle_max;
        let key = Some("period_s");
        if support <= 0.0 {
            return Err(self.err(
                key,
                format!(
                    "the lap falls faster than gravity at its top ({} m/s^2 against {} m/s^2): expected a \
                     longer period",
                    crate::text::number(omega * omega * vertical_m),
                    crate::text::number(g)
                ),
            ));
        }
        let tilt = force.atan2(support);
        if tilt > tilt_max {
            return Err(self.err(
                key,
                format!(
                    "the lap flies at up to {} m/s with {} m/s^2 of acceleration, which needs {} deg of tilt: \
                     more than euler_angle_max allows ({} deg); expected a longer period or a smaller lap",
                    crate::text::number(speed),
                    crate::text::number(accel),
                    crate::text::number(tilt.to_degrees()),
                    crate::text::number(tilt_max.to_degrees())
                ),
            ));
        }
        let climb = omega * vertical_m;
        let vz_max = self.drone.control_vz_max * 1e-3;
        if climb > vz_max {
            return Err(self.err(
                key,
                format!(
                    "the lap climbs at up to {} m/s: faster than control_vz_max allows ({} m/s); expected a \
                     longer period or a smaller lap",
                    crate::text::number(climb),
                    crate::text::number(vz_max)
                ),
            ));
        }
        Ok(())
    }

    /// The segment's moves (`pieces`, what it added to the timeline), each long enough for a drone to cover
    /// at all: the fastest way over d metres at a steady acceleration a (full ahead half-way, full astern
    /// the rest) takes `2 sqrt(d / a)`, with a = g tan(euler_angle_max) across and g up or down (falling
    /// is the fastest descent). A move shorter than that is refused with both figures; one the drone
    /// follows late (the minimum-jerk profile peaks at 10/sqrt(3) d/T^2) is flown, the controller's bounds
    /// holding the tilt, and ends held at its point.
    pub(super) fn moves(&self, pieces: &[TimedPiece]) -> Result<(), FileError> {
        // What sets a move's duration: a waypoint's transition, a take-off's or a landing's duration.
        let key = if self.kind == "waypoints" {
            "transition_s"
        } else {
            "duration_s"
        };
        let g = self.gravity_mps2;
        let tilt = self.drone.euler_angle_max;
        for p in pieces {
            let Piece::Move { from, to, y } = p.piece else {
                continue;
            };
            let across_m = (to.0 - from.0).hypot(y.1 - y.0);
            let up_m = (to.1 - from.1).abs();
            let least = |d: f64, a: f64| 2.0 * (d / a).sqrt();
            let (across_s, up_s) = (least(across_m, g * tilt.tan()), least(up_m, g));
            let (need_s, how) = if across_s >= up_s {
                (
                    across_s,
                    format!(
                        "{} m across at the {} m/s^2 the {} deg of euler_angle_max give",
                        crate::text::number(across_m),
                        crate::text::number(g * tilt.tan()),
                        crate::text::number(tilt.to_degrees())
                    ),
                )
            } else {
                (
                    up_s,
                    format!(
                        "{} m up or down at gravity's {} m/s^2",
                        crate::text::number(up_m),
                        crate::text::number(g)
                    ),
                )
            };
            if p.duration_s < need_s {
                return Err(self.err(
                    Some(key),
                    format!(
                        "the move from (x {}, z {}) to (x {}, z {}) takes {} s, but a drone needs at least {} s \
                         for {how}; expected a {key} of at least {} s",
                        crate::text::number(from.0),
                        crate::text::number(from.1),
                        crate::text::number(to.0),
                        crate::text::number(to.1),
                        crate::text::number(p.duration_s),
                        crate::text::number(need_s),
                        crate::text::number(need_s),
                    ),
                ));
            }
        }
        Ok(())
    }

    /// One of the words a field takes: `Ok(true)` for `yes`, `Ok(false)` for `no` or nothing.
    pub(super) fn choice(
        &self,
        key: &str,
        v: Option<&str>,
        no: &str,
        yes: &str,
    ) -> Result<bool, FileError> {
        match v {
            None => Ok(false),
            Some(s) if s == no => Ok(false),
            Some(s) if s == yes => Ok(true),
            Some(other) => Err(self.err(
                Some(key),
                format!("expected \"{no}\" or \"{yes}\", got \"{other}\""),
            )),
        }
    }

    /// An error at point `k` of a waypoints segment.
    pub(super) fn point_err(&self, k: usize, what: &str, v: f64, expected: &str) -> FileError {
        let loc = self
            .src
            .locate_array_item("segment", self.segment, "points", k);
        self.src.error(
            loc,
            format!(
                "segment {} (waypoints) points[{k}].{what}: expected {expected}, got {}",
                self.segment + 1,
                crate::text::number(v)
            ),
        )
    }
}

/// Why altitude `z_m` is no place for a reference, if it is not.
pub(super) fn altitude_error(z_m: f64) -> Option<String> {
    if z_m < 0.0 {
        Some(format!(
            "expected z >= 0 (the ground is at z = 0), got {}",
            crate::text::number(z_m)
        ))
    } else if z_m > Mission::MAX_ALTITUDE_M {
        Some(format!(
            "expected z <= {} m (the highest altitude_max the drone takes), got {}",
            Mission::MAX_ALTITUDE_M,
            crate::text::number(z_m)
        ))
    } else {
        None
    }
}

/// A heading as the file gave it, in words (not Rust's `Degrees(NaN)`).
pub(super) fn heading_words(h: &HeadingSpec) -> String {
    match h {
        HeadingSpec::Degrees(d) => crate::text::number(*d),
        HeadingSpec::Word(w) => format!("\"{}\"", crate::text::clip(w)),
    }
}

/// Why horizontal position `x_m` is out of reach, if it is.
pub(super) fn reach_error(x_m: f64) -> Option<String> {
    reach_error_on("x", x_m)
}

/// Why horizontal position `v` on `axis` (x or y) is out of reach, if it is.
pub(super) fn reach_error_on(axis: &str, v: f64) -> Option<String> {
    (v.abs() > Mission::MAX_REACH_M).then(|| {
        format!(
            "expected |{axis}| <= {} m (a mission flown over the drone's own Wi-Fi), got {}",
            Mission::MAX_REACH_M,
            crate::text::number(v)
        )
    })
}
