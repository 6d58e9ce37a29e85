//! A recorded flight as a CSV file: one row per navdata sample as the drone sent it (time, altitude, body
//! velocities, angles, in the drone's own conventions: x forward, y right, pitch + nose up, yaw + clockwise),
//! and, where the flight was motion-captured, the truth on the same clock (a right-handed z-up world frame,
//! yaw + counter-clockwise). The column names are the defaults of [`Columns`]; a log with other names maps
//! them (`replay --column yaw=psi_deg`).

use std::path::Path;

use crate::files::{FileError, Source};

/// The largest log read, bytes: an hour of a 200 Hz stream with truth is about 100 MB.
pub const MAX_LOG_BYTES: u64 = 256 << 20;

/// Largest |value| of a column, in its unit (m, m/s, deg): beyond anything a drone reports.
pub const MAX_ABS_VALUE: f64 = 1.0e5;

/// One navdata sample of a log.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LogSample {
    /// When the station received it, s from the log's start.
    pub t_s: f64,
    /// Sonar altitude, m (0 on the ground).
    pub altitude_m: f64,
    /// Body velocity forward, m/s.
    pub vx_mps: f64,
    /// Body velocity right, m/s.
    pub vy_mps: f64,
    /// Vertical velocity, m/s (0 where the log has none).
    pub vz_mps: f64,
    /// Roll, deg (+ right side down).
    pub roll_deg: f64,
    /// Pitch, deg (+ nose up).
    pub pitch_deg: f64,
    /// Yaw, deg (+ clockwise seen from above).
    pub yaw_deg: f64,
    /// The truth at the same time, where the log has it.
    pub truth: Option<Truth>,
}

/// Motion-capture truth: position in a right-handed z-up world frame and the heading counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Truth {
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
    /// z (up), m.
    pub z_m: f64,
    /// Heading, deg counter-clockwise (unwrapped or not).
    pub yaw_deg: f64,
    /// Roll, deg (+ right side down), where the log has it.
    pub roll_deg: Option<f64>,
    /// Pitch, deg (+ nose down, the z-up frame's sense), where the log has it.
    pub pitch_deg: Option<f64>,
}

/// The column each value is read from.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    /// The roles and their column names, in the order of [`Self::ROLES`].
    pub names: Vec<(&'static str, String)>,
}

impl Columns {
    /// Every role: its name, its default column, and whether a log must have it (truth: all four of x, y, z
    /// and yaw, or none).
    pub const ROLES: [(&'static str, &'static str, bool); 14] = [
        ("time", "t_s", true),
        ("altitude", "nav_altitude_m", true),
        ("vx", "nav_vx_mps", true),
        ("vy", "nav_vy_mps", true),
        ("vz", "nav_vz_mps", false),
        ("roll", "nav_roll_deg", true),
        ("pitch", "nav_pitch_deg", true),
        ("yaw", "nav_yaw_deg", true),
        ("truth_x", "mocap_x_m", false),
        ("truth_y", "mocap_y_m", false),
        ("truth_z", "mocap_z_m", false),
        ("truth_yaw", "mocap_yaw_deg", false),
        ("truth_roll", "mocap_roll_deg", false),
        ("truth_pitch", "mocap_pitch_deg", false),
    ];

    /// Maps `role` to `column` (`time=stamp`); an unknown role is an error naming the roles.
    pub fn set(&mut self, role: &str, column: &str) -> Result<(), String> {
        match self.names.iter_mut().find(|(r, _)| *r == role) {
            Some((_, c)) => {
                *c = column.to_owned();
                Ok(())
            }
            None => Err(format!(
                "no column role \"{}\": expected one of {}",
                crate::text::clip(role),
                Self::ROLES.map(|r| r.0).join(", ")
            )),
        }
    }

    fn name(&self, role: &str) -> &str {
        self.names
            .iter()
            .find(|(r, _)| *r == role)
            .map_or("", |(_, c)| c.as_str())
    }
}

impl Default for Columns {
    fn default() -> Self {
        Self {
            names: Self::ROLES.map(|(r, c, _)| (r, c.to_owned())).to_vec(),
        }
    }
}

/// A recorded flight.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FlightLog {
    /// Its samples, in time order.
    pub samples: Vec<LogSample>,
}

impl FlightLog {
    /// Whether every sample carries the truth.
    pub fn has_truth(&self) -> bool {
        !self.samples.is_empty() && self.samples.iter().all(|s| s.truth.is_some())
    }

    /// Its length, s.
    pub fn duration_s(&self) -> f64 {
        match (self.samples.first(), self.samples.last()) {
            (Some(a), Some(b)) => b.t_s - a.t_s,
            _ => 0.0,
        }
    }

    /// The first sample at or after `t_s` from the log's start.
    pub fn sample_at(&self, t_s: f64) -> Option<&LogSample> {
        let t0 = self.samples.first()?.t_s;
        let k = self.samples.partition_point(|s| s.t_s - t0 < t_s);
        self.samples.get(k)
    }

    /// Reads a log from `path`.
    pub fn read(path: &Path, columns: &Columns) -> Result<Self, FileError> {
        let src = Source::read_at_most(path, MAX_LOG_BYTES)?;
        Self::parse(path, &src.text, columns)
    }

    /// Parses a log's text (named `path` in errors).
    pub fn parse(path: &Path, text: &str, columns: &Columns) -> Result<Self, FileError> {
        let mut rows = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header = rows
            .headers()
            .map_err(|e| FileError::at(path, Some((1, 1)), format!("unreadable header: {e}")))?
            .clone();
        let index = |role: &str| header.iter().position(|h| h == columns.name(role));
        let mut at = Vec::new();
        for (role, _, required) in Columns::ROLES {
            let i = index(role);
            if required && i.is_none() {
                return Err(FileError::at(
                    path,
                    Some((1, 1)),
                    format!(
                        "no column \"{}\" (the {role}): expected a header naming the columns {}",
                        crate::text::clip(columns.name(role)),
                        Columns::ROLES
                            .iter()
                            .filter(|r| r.2)
                            .map(|r| columns.name(r.0))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
            at.push(i);
        }
        let truth_cols = &at[8..12];
        if truth_cols.iter().any(Option::is_some) && truth_cols.iter().any(Option::is_none) {
            return Err(FileError::at(
                path,
                Some((1, 1)),
                format!(
                    "the truth needs all of the columns {}, {}, {} and {}, or none",
                    columns.name("truth_x"),
                    columns.name("truth_y"),
                    columns.name("truth_z"),
                    columns.name("truth_yaw")
                ),
            ));
        }
        let mut samples: Vec<LogSample> = Vec::new();
        for row in rows.records() {
            let row = row.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line() as usize);
                FileError::at(path, Some((line, 1)), format!("unreadable row: {e}"))
            })?;
            let line = row.position().map_or(0, |p| p.line() as usize);
            let value = |k: usize| -> Result<Option<f64>, FileError> {
                let Some(i) = at[k] else { return Ok(None) };
                let role = Columns::ROLES[k].0;
                let cell = row.get(i).unwrap_or("");
                let v: f64 = cell.parse().map_err(|_| {
                    FileError::at(
                        path,
                        Some((line, i + 1)),
                        format!(
                            "column {} (the {role}) holds \"{}\": expected a number",
                            columns.name(role),
                            crate::text::clip(cell)
                        ),
                    )
                })?;
                if !v.is_finite() || v.abs() > MAX_ABS_VALUE {
                    return Err(FileError::at(
                        path,
                        Some((line, i + 1)),
                        format!(
                            "column {} (the {role}) holds {}: expected a finite number within +-{}",
                            columns.name(role),
                            crate::text::number(v),
                            crate::text::number(MAX_ABS_VALUE)
                        ),
                    ));
                }
                Ok(Some(v))
            };
            let req = |k: usize| value(k).map(|v| v.unwrap_or(0.0));
            let t_s = req(0)?;
            if let Some(prev) = samples.last()
                && t_s < prev.t_s
            {
                return Err(FileError::at(
                    path,
                    Some((line, at[0].unwrap_or(0) + 1)),
                    format!(
                        "time {} s is before the row above's {} s: expected rows in time order",
                        crate::text::number(t_s),
                        crate::text::number(prev.t_s)
                    ),
                ));
            }
            let truth = match (value(8)?, value(9)?, value(10)?, value(11)?) {
                (Some(x_m), Some(y_m), Some(z_m), Some(yaw_deg)) => Some(Truth {
                    x_m,
                    y_m,
                    z_m,
                    yaw_deg,
                    roll_deg: value(12)?,
                    pitch_deg: value(13)?,
                }),
                _ => None,
            };
            samples.push(LogSample {
                t_s,
                altitude_m: req(1)?,
                vx_mps: req(2)?,
                vy_mps: req(3)?,
                vz_mps: req(4)?,
                roll_deg: req(5)?,
                pitch_deg: req(6)?,
                yaw_deg: req(7)?,
                truth,
            });
        }
        if samples.len() < 2 {
            return Err(FileError::whole(
                path,
                format!(
                    "{} rows: expected a flight of at least two samples",
                    samples.len()
                ),
            ));
        }
        Ok(Self { samples })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_is_read_by_its_header_and_bad_cells_name_their_line_and_column() {
        let p = Path::new("flight.csv");
        let head =
            "t_s,nav_altitude_m,nav_vx_mps,nav_vy_mps,nav_roll_deg,nav_pitch_deg,nav_yaw_deg";
        let log = FlightLog::parse(
            p,
            &format!("{head}\n0,0,0,0,0,0,10\n0.1,0.5,1,2,3,4,5\n"),
            &Columns::default(),
        )
        .unwrap();
        assert_eq!(log.samples.len(), 2);
        assert!(!log.has_truth());
        assert_eq!(log.samples[1].vy_mps, 2.0);
        assert_eq!(log.samples[1].yaw_deg, 5.0);
        let e = FlightLog::parse(
            p,
            &format!("{head}\n0,0,0,0,0,0,10\n0.1,0.5,x,2,3,4,5\n"),
            &Columns::default(),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "flight.csv:3:3: column nav_vx_mps (the vx) holds \"x\": expected a number"
        );
        let e = FlightLog::parse(
            p,
            &format!("{head}\n0,0,0,0,0,0,10\n0.1,0.5,1,2,3,4,NaN\n"),
            &Columns::default(),
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("flight.csv:3:7:"), "{e}");
        let e = FlightLog::parse(
            p,
            &format!("{head}\n1,0,0,0,0,0,10\n0.5,0.5,1,2,3,4,5\n"),
            &Columns::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("expected rows in time order"), "{e}");
        let e = FlightLog::parse(p, "a,b\n1,2\n", &Columns::default()).unwrap_err();
        assert!(e.to_string().contains("no column \"t_s\""), "{e}");
        // Other names, mapped.
        let mut cols = Columns::default();
        cols.set("yaw", "psi").unwrap();
        assert!(cols.set("heading", "psi").is_err());
        let log = FlightLog::parse(
            p,
            "t_s,nav_altitude_m,nav_vx_mps,nav_vy_mps,nav_roll_deg,nav_pitch_deg,psi\n0,0,0,0,0,0,7\n1,0,0,0,0,0,8\n",
            &cols,
        )
        .unwrap();
        assert_eq!(log.samples[0].yaw_deg, 7.0);
        // Truth in part is refused.
        let e = FlightLog::parse(
            p,
            &format!("{head},mocap_x_m\n0,0,0,0,0,0,10,1\n1,0,0,0,0,0,10,1\n"),
            &Columns::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("or none"), "{e}");
    }
}
