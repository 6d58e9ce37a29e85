//! `compare`: one mission flown under both 3-D laws, the switch and the full-state law, on the same model,
//! seed and conditions, and one table of what each did.

use std::path::PathBuf;

use clap::Args;

use super::fly::{FlyArgs, Model};
use super::{ExitCode, Failure};
use crate::params::ControlLaw;
use crate::runner::FlyReport;

/// `compare MISSION`: the mission under `switching` and `full-state`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The mission file, or a built-in mission's name.
    pub mission: PathBuf,
    /// The vehicle: the ideal model, or the emulated AR.Drone through the link.
    #[arg(long, value_enum, default_value_t = Model::Ideal)]
    pub model: Model,
    /// The emulator's seed (noise) and the link's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// A steady crosswind on the emulator, m/s.
    #[arg(long, value_name = "M_S", value_parser = super::fly::wind_mps)]
    pub crosswind: Option<f64>,
    /// The full-state law's drag compensation, 1/s (0.58: the AR.Drone 2.0's identified drag).
    #[arg(long, value_name = "PER_S")]
    pub drag_compensation: Option<f64>,
    /// One JSON object: the two reports, by law.
    #[arg(long)]
    pub json: bool,
}

/// One row of the table: its name and how a report gives its figure.
type Row = (&'static str, fn(&FlyReport) -> String);

/// The table's rows: the figures the two laws are compared on.
const ROWS: [Row; 9] = [
    ("mission time, s", |r| {
        format!("{:.2}", r.summary.mission_time_s)
    }),
    ("energy, Wh", |r| format!("{:.4}", r.summary.energy_wh)),
    ("RMS position error, m", |r| {
        format!("{:.4}", r.summary.rms_position_error_m)
    }),
    ("max position error, m", |r| {
        format!("{:.4}", r.summary.max_position_error_m)
    }),
    ("true RMS error, m", |r| {
        r.truth
            .as_ref()
            .map_or("-".into(), |t| format!("{:.4}", t.rms_position_error_m))
    }),
    ("true max error, m", |r| {
        r.truth
            .as_ref()
            .map_or("-".into(), |t| format!("{:.4}", t.max_position_error_m))
    }),
    ("cross-track RMS, m", |r| {
        format!("{:.4}", r.summary.switching.cross_track_rms_m)
    }),
    ("max |theta|, deg", |r| {
        format!("{:.2}", r.summary.max_abs_theta_deg)
    }),
    ("ticks with a bound active", |r| {
        format!("{:.2} %", 100.0 * r.summary.saturation_fraction)
    }),
];

/// Flies the mission under both laws and prints the table (or the JSON).
pub fn run(a: &CompareArgs) -> Result<(), Failure> {
    let mut reports = Vec::new();
    for law in [ControlLaw::Switching, ControlLaw::FullState] {
        let mut f = FlyArgs::new(a.mission.clone());
        f.model = a.model;
        f.seed = a.seed;
        f.crosswind = a.crosswind;
        f.law = Some(law);
        f.drag_compensation = a.drag_compensation;
        let report = super::fly::flown(&f).map_err(|(e, _)| {
            Failure::new(e.code, format!("the {} law: {}", law.name(), e.message))
        })?;
        reports.push((law, report));
    }
    if a.json {
        let v: serde_json::Map<String, serde_json::Value> = reports
            .iter()
            .map(|(law, r)| {
                (
                    law.name().to_owned(),
                    serde_json::to_value(r).unwrap_or_default(),
                )
            })
            .collect();
        let line = serde_json::to_string(&v)
            .map_err(|e| Failure::new(ExitCode::System, format!("the JSON report: {e}")))?;
        crate::outln!("{line}");
        return Ok(());
    }
    crate::outln!(
        "{} on the {}{}:",
        reports[0].1.mission,
        match a.model {
            Model::Ideal => "ideal model".to_owned(),
            Model::Ardrone => format!("emulated AR.Drone (seed {})", a.seed.unwrap_or(1)),
        },
        a.crosswind
            .map_or(String::new(), |w| format!(", crosswind {w} m/s"))
    );
    crate::outln!("  {:<28} {:>12} {:>12}", "", "switching", "full-state");
    for (name, figure) in ROWS {
        crate::outln!(
            "  {:<28} {:>12} {:>12}",
            name,
            figure(&reports[0].1),
            figure(&reports[1].1)
        );
    }
    if let Some(kv) = a.drag_compensation.filter(|k| *k > 0.0) {
        crate::outln!("  (drag compensation {kv} 1/s: the full-state law's only)");
    }
    Ok(())
}
