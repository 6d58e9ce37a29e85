//! Saved flights as regression tests: a recording re-flown from what it carries (its mission, gains, gain
//! changes, parameters and model), and two flights compared signal by signal.

use std::path::Path;

use crate::control::Gains;
use crate::files::FileError;
use crate::link::flight::DroneTick;
use crate::metrics::Summary;
use crate::mission::Mission;
use crate::readback::Recording;
use crate::record::TickRecord;
use crate::runner::{self, FlyReport, IdealOptions, LinkOptions, RunError};
use crate::telemetry;
use crate::telemetry::info::{FlightInfo, ModelInfo};
use crate::telemetry::schema::{self, Entity};

/// The signals compared: pose, reference, forces, the designed control signals, the power and the real
/// inputs.
pub const COMPARED: [Entity; 24] = [
    schema::POSE_X,
    schema::POSE_Z,
    schema::POSE_THETA,
    schema::REFERENCE_X,
    schema::REFERENCE_Z,
    schema::REFERENCE_THETA,
    schema::FORCES_U,
    schema::FORCES_TAU_THETA,
    schema::FORCES_F[0],
    schema::FORCES_F[1],
    schema::FORCES_F[2],
    schema::FORCES_F[3],
    schema::CONTROL_ETA_Z,
    schema::CONTROL_ETA_X,
    schema::CONTROL_ETA_THETA,
    schema::ENERGY_POWER_W,
    schema::INPUTS_ROLL,
    schema::INPUTS_PITCH,
    schema::INPUTS_VZ,
    // A 3-D flight's (absent from planar recordings on the ideal model, and from those before 3-D).
    schema::POSE_Y,
    schema::POSE_PSI,
    schema::REFERENCE_Y,
    schema::REFERENCE_PSI,
    schema::INPUTS_YAW_RATE,
];

/// A flight's compared signals, tick by tick on the mission's time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Signals {
    /// Mission time of each tick, ns.
    pub t_ns: Vec<i64>,
    /// Per entity of [`COMPARED`] that the flight has, its values.
    pub values: Vec<(Entity, Vec<f64>)>,
}

impl Signals {
    /// The signals of a recording (those of [`COMPARED`] it has, on `time`).
    pub fn of_recording(rec: &Recording) -> Self {
        let t_ns = rec
            .temporal
            .get(schema::POSE_X.path)
            .map(|s| s.t_ns.clone())
            .unwrap_or_default();
        let values = COMPARED
            .iter()
            .filter_map(|e| rec.temporal.get(e.path).map(|s| (*e, s.values.clone())))
            .collect();
        Self { t_ns, values }
    }

    /// The signals of ticks on the ideal model.
    pub fn of_ticks(ticks: &[TickRecord]) -> Self {
        let values = COMPARED
            .iter()
            .filter_map(|e| {
                let f = telemetry::scalar_fn(e)?;
                Some((*e, ticks.iter().map(f).collect()))
            })
            .collect();
        Self {
            t_ns: ticks.iter().map(|r| r.t_ns).collect(),
            values,
        }
    }

    /// The signals of ticks through the link (with the real inputs sent).
    pub fn of_drone_ticks(ticks: &[DroneTick]) -> Self {
        let records: Vec<TickRecord> = ticks.iter().map(|t| t.record).collect();
        let mut s = Self::of_ticks(&records);
        // Once per tick, then a column per signal the ideal ticks lack.
        let extras: Vec<Vec<(&'static str, f64)>> =
            ticks.iter().map(telemetry::drone_extras).collect();
        for e in &COMPARED {
            if s.values.iter().any(|(have, _)| have == e) {
                continue;
            }
            let column: Vec<f64> = extras
                .iter()
                .filter_map(|x| x.iter().find(|(name, _)| *name == e.path).map(|(_, v)| *v))
                .collect();
            if column.len() == ticks.len() && !ticks.is_empty() {
                s.values.push((*e, column));
            }
        }
        s
    }

    /// The values of entity `e`, if the flight has it.
    pub fn get(&self, e: &Entity) -> Option<&[f64]> {
        self.values
            .iter()
            .find(|(have, _)| have == e)
            .map(|(_, v)| v.as_slice())
    }
}

/// How far one signal of a flight is from another's.
#[derive(Debug, Clone, PartialEq)]
pub struct Deviation {
    /// The signal.
    pub entity: Entity,
    /// Samples compared.
    pub samples: usize,
    /// The largest |difference| (infinite where one flight has a sample the other lacks, or only one is
    /// finite).
    pub max_abs: f64,
    /// Mission time of the largest, s.
    pub at_max_s: f64,
    /// Mission time of the first difference beyond the tolerance, s.
    pub first_beyond_s: Option<f64>,
}

fn difference(a: f64, b: f64) -> f64 {
    match (a.is_nan(), b.is_nan()) {
        (true, true) => 0.0,
        (false, false) if a == b => 0.0,
        (false, false) => (a - b).abs(),
        _ => f64::INFINITY,
    }
}

/// Compares `b` with `a` signal by signal, sample by sample on `a`'s ticks. Where the two flights' ticks
/// are at different times, `b` is interpolated linearly at `a`'s times inside its span; a tick of either
/// outside the other's span is a difference (infinite).
pub fn compare(a: &Signals, b: &Signals, tol: f64) -> Vec<Deviation> {
    let same_grid = a.t_ns == b.t_ns;
    let mut out = Vec::new();
    for e in &COMPARED {
        let (Some(va), Some(vb)) = (a.get(e), b.get(e)) else {
            continue;
        };
        let mut d = Deviation {
            entity: *e,
            samples: 0,
            max_abs: 0.0,
            at_max_s: 0.0,
            first_beyond_s: None,
        };
        let mut note = |t_ns: i64, diff: f64| {
            let t_s = t_ns as f64 * 1e-9;
            d.samples += 1;
            if diff > d.max_abs {
                d.max_abs = diff;
                d.at_max_s = t_s;
            }
            if diff > tol && d.first_beyond_s.is_none() {
                d.first_beyond_s = Some(t_s);
            }
        };
        if same_grid {
            for (k, &t) in a.t_ns.iter().enumerate() {
                let (x, y) = (va.get(k), vb.get(k));
                note(
                    t,
                    match (x, y) {
                        (Some(x), Some(y)) => difference(*x, *y),
                        _ => f64::INFINITY,
                    },
                );
            }
        } else {
            for (k, &t) in a.t_ns.iter().enumerate() {
                let x = va.get(k).copied().unwrap_or(f64::NAN);
                note(
                    t,
                    match interpolate(&b.t_ns, vb, t) {
                        Some(y) => difference(x, y),
                        None => f64::INFINITY,
                    },
                );
            }
            // Ticks of `b` beyond `a`'s span.
            if let (Some(&a_end), Some(&b_end)) = (a.t_ns.last(), b.t_ns.last())
                && b_end > a_end
            {
                let extra = b
                    .t_ns
                    .iter()
                    .find(|&&t| t > a_end)
                    .copied()
                    .unwrap_or(b_end);
                note(extra, f64::INFINITY);
            }
        }
        out.push(d);
    }
    out
}

fn interpolate(t: &[i64], v: &[f64], at: i64) -> Option<f64> {
    let k = t.partition_point(|&x| x < at);
    if k < t.len() && t[k] == at {
        return v.get(k).copied();
    }
    if k == 0 || k >= t.len() {
        return None;
    }
    let (t0, t1) = (t[k - 1] as f64, t[k] as f64);
    let (v0, v1) = (*v.get(k - 1)?, *v.get(k)?);
    let w = (at as f64 - t0) / (t1 - t0);
    Some(v0 + w * (v1 - v0))
}

/// The signal that departs first (the earliest time beyond the tolerance; the order of [`COMPARED`] on a
/// tie), if any does.
pub fn first_departure(devs: &[Deviation]) -> Option<&Deviation> {
    devs.iter()
        .filter(|d| d.first_beyond_s.is_some())
        .min_by(|x, y| {
            x.first_beyond_s
                .partial_cmp(&y.first_beyond_s)
                .unwrap_or(std::cmp::Ordering::Equal)
        })
}

/// Why a recording cannot be re-flown, or the re-flight failed.
#[derive(Debug, thiserror::Error)]
pub enum ReflyError {
    /// The recording lacks a part, or is of another layout.
    #[error(transparent)]
    File(#[from] FileError),
    /// It was not flown reproducibly (a drone over UDP, the window).
    #[error(
        "{file}: it was flown on {model}, which cannot be re-flown exactly; `--refly --on ardrone` (or \
         `--on ideal`) flies the same mission on the emulator (or the ideal model) and compares the metrics"
    )]
    NotReproducible {
        /// The recording.
        file: String,
        /// Its model, described.
        model: String,
    },
    /// The mission never started in the recording: there is nothing to compare.
    #[error("{file}: the mission never started: {reason}")]
    NeverStarted {
        /// The recording.
        file: String,
        /// Its last error.
        reason: String,
    },
    /// The re-flight itself failed to run.
    #[error("re-flying failed: {0}")]
    Run(#[from] RunError),
}

/// A recording re-flown.
#[derive(Debug, Clone)]
pub struct Reflown {
    /// What the recording says about its flight.
    pub info: FlightInfo,
    /// The embedded mission.
    pub mission: Mission,
    /// The gains flown at the start (the recording's, or the override).
    pub gains: Gains,
    /// The gain changes applied (mission time, s).
    pub changes: Vec<(f64, Gains)>,
    /// The re-flight's report.
    pub report: FlyReport,
    /// The re-flight's signals.
    pub signals: Signals,
}

/// Re-flies the recording at `path` from what it carries, on its own model; `gains` overrides the gains at
/// the start (a what-if; the recorded changes still apply).
pub fn refly(rec: &Recording, path: &Path, gains: Option<Gains>) -> Result<Reflown, ReflyError> {
    let info = rec.info(path)?;
    let mission = rec.mission(path)?;
    let file = path.display().to_string();
    if let Some(reason) = rec.never_started() {
        return Err(ReflyError::NeverStarted { file, reason });
    }
    let start = gains.unwrap_or(info.gains);
    let changes = rec.gain_changes(&info.gains);
    let source = format!("re-flown from {file}");
    // The profiles as recorded (their files may be gone), in the mission's order.
    let profiles = mission
        .profiles
        .iter()
        .map(|(name, _)| {
            info.profiles.get(name).copied().ok_or_else(|| {
                ReflyError::File(FileError::whole(
                    path,
                    format!("recording/info carries no gains for the mission's profile `{name}`"),
                ))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let (report, signals) = match &info.model {
        ModelInfo::Ideal => {
            let mut ticks: Vec<TickRecord> = Vec::new();
            let opts = IdealOptions {
                gains_source: Some(source),
                gain_changes: changes.clone(),
                profiles: Some(profiles),
            };
            let report = runner::fly_ideal(&mission, start, &opts, None, &mut ticks)?;
            (report, Signals::of_ticks(&ticks))
        }
        ModelInfo::Emulator {
            link_seed,
            faults,
            emulator,
            flight,
        } => {
            let opts = LinkOptions {
                drone: None,
                video_port: None,
                flight: *flight,
                emulator: *emulator,
                faults: *faults,
                link_seed: *link_seed,
                gains_source: Some(source),
                gain_changes: changes.clone(),
                keep_ticks: true,
                profiles: Some(profiles),
            };
            // A flight that failed as recorded fails again: its ticks are still compared.
            let report = match runner::fly_link(&mission, start, &opts, None) {
                Ok(r) => r,
                Err(f) => match f.report {
                    Some(r) => r,
                    None => return Err(ReflyError::Run(f.error)),
                },
            };
            let signals = Signals::of_drone_ticks(&report.drone_ticks);
            (report, signals)
        }
        other => {
            return Err(ReflyError::NotReproducible {
                file,
                model: other.describe(),
            });
        }
    };
    Ok(Reflown {
        info,
        mission,
        gains: start,
        changes,
        report,
        signals,
    })
}

/// Flies the recording's mission with its gains on the in-process emulator (`on_emulator`) or the ideal
/// model (`--refly --on`): for flights that cannot be re-flown exactly. Returns the recording's metrics and
/// the new flight's report.
pub fn fly_on(
    rec: &Recording,
    path: &Path,
    on_emulator: bool,
) -> Result<(Summary, FlyReport), ReflyError> {
    let info = rec.info(path)?;
    let mission = rec.mission(path)?;
    if let Some(reason) = rec.never_started() {
        return Err(ReflyError::NeverStarted {
            file: path.display().to_string(),
            reason,
        });
    }
    let recorded = rec.summary(path, None)?;
    let source = format!("the gains of {}", path.display());
    let report = match on_emulator {
        false => runner::fly_ideal(
            &mission,
            info.gains,
            &IdealOptions::from_source(&source),
            None,
            &mut (),
        )?,
        true => {
            let opts = LinkOptions {
                gains_source: Some(source),
                ..Default::default()
            };
            match runner::fly_link(&mission, info.gains, &opts, None) {
                Ok(r) => r,
                Err(f) => f.report.ok_or(ReflyError::Run(f.error))?,
            }
        }
    };
    Ok((recorded, report))
}
