//! "Go here": a mission of one hold at the point the operator chose in flight.

use super::{Mission, Piece, TimedPiece};

impl Mission {
    /// The lowest a go-here point may be, m: below it the operator lands instead.
    pub const GO_HERE_MIN_Z_M: f64 = 0.3;

    /// "Go here" (QGroundControl's "Go to location"): a mission of this one's vehicle, drone settings and
    /// 3-D switching that holds (x, y, z) for `hold_s`, flown from wherever the drone is by the same smooth
    /// move a mission's start is. Refused, in words, for a point out of reach, under
    /// [`Self::GO_HERE_MIN_Z_M`] or above the drone's ceiling (`altitude_max`).
    pub fn go_here(&self, x: f64, y: f64, z: f64, hold_s: f64) -> Result<Mission, String> {
        use super::checks::{altitude_error, reach_error_on};
        let errors = [
            reach_error_on("x", x),
            reach_error_on("y", y),
            altitude_error(z),
            (z.is_nan() || z < Self::GO_HERE_MIN_Z_M).then(|| {
                format!(
                    "expected z >= {} m in flight (land with Land), got {}",
                    Self::GO_HERE_MIN_Z_M,
                    crate::text::number(z)
                )
            }),
            (z * 1e3 > self.drone.altitude_max).then(|| {
                format!(
                    "expected z within the drone's ceiling (altitude_max {} m), got {}",
                    crate::text::number(self.drone.altitude_max * 1e-3),
                    crate::text::number(z)
                )
            }),
            (!x.is_finite() || !y.is_finite()).then(|| "expected a finite point".to_owned()),
        ];
        if let Some(e) = errors.into_iter().flatten().next() {
            return Err(format!("go here: {e}"));
        }
        let hold = TimedPiece {
            t0_s: 0.0,
            duration_s: hold_s,
            piece: Piece::Hold { x, z, y },
            segment: 0,
            is_setpoint: true,
            arrival: None,
            heading: None,
        };
        Ok(Mission {
            name: format!(
                "go here (x {}, y {}, z {})",
                crate::text::number(x),
                crate::text::number(y),
                crate::text::number(z)
            ),
            start: (x, z),
            start_y: y,
            profiles: Vec::new(),
            segment_profiles: vec![None],
            pieces: vec![hold],
            waypoints: vec![(x, z)],
            waypoints_y: vec![y],
            ..self.clone()
        })
    }
}
