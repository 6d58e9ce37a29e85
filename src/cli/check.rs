//! `check`: a saved flight's metrics recomputed from its recording, against bounds.

use std::path::PathBuf;

use clap::Args;

use super::fly::print_summary;
use super::{ExitCode, Failure};
use crate::readback;

/// `check` arguments.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// A recording saved by `fly --save`.
    pub file: PathBuf,
    /// Fail if the RMS position error after the settle time exceeds this, m.
    #[arg(long)]
    pub max_rms_m: Option<f64>,
    /// Fail if |theta| ever exceeds this, degrees.
    #[arg(long)]
    pub max_theta_deg: Option<f64>,
    /// Fail if the fraction of ticks with a bound active exceeds this.
    #[arg(long)]
    pub max_saturation: Option<f64>,
    /// Settle time, s (default: the one recorded with the mission).
    #[arg(long)]
    pub settle_s: Option<f64>,
    /// Print the metrics as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Reads the recording, prints its metrics and checks the bounds.
pub fn run(a: &CheckArgs) -> Result<(), Failure> {
    let rec = readback::read(&a.file)?;
    let s = rec.summary(&a.file, a.settle_s)?;
    if a.json {
        match serde_json::to_string(&s) {
            Ok(line) => println!("{line}"),
            Err(e) => eprintln!("error: the metrics cannot be written as JSON: {e}"),
        }
    } else {
        println!("recording: {}", a.file.display());
        print_summary(&s);
    }
    let mut failed = Vec::new();
    if let Some(max) = a.max_rms_m
        && s.rms_position_error_m > max
    {
        failed.push(format!(
            "RMS position error {:.6} m > {max} m",
            s.rms_position_error_m
        ));
    }
    if let Some(max) = a.max_theta_deg
        && s.max_abs_theta_deg > max
    {
        failed.push(format!(
            "max |theta| {:.3} deg > {max} deg",
            s.max_abs_theta_deg
        ));
    }
    if let Some(max) = a.max_saturation
        && s.saturation_fraction > max
    {
        failed.push(format!(
            "saturation fraction {:.4} > {max}",
            s.saturation_fraction
        ));
    }
    if failed.is_empty() {
        if !a.json {
            println!("all bounds hold");
        }
        Ok(())
    } else {
        Err(Failure::new(
            ExitCode::Failed,
            format!("{}: {}", a.file.display(), failed.join("; ")),
        ))
    }
}
