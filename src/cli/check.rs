//! `check`: a saved flight's metrics recomputed from its recording, against bounds; `--refly` flies it again
//! from what it carries and compares signal by signal; `--against` compares two flights.

use std::path::{Path, PathBuf};

use clap::Args;

use super::fly::print_summary;
use super::{ExitCode, Failure, Model};
use crate::control::Gains;
use crate::metrics::Summary;
use crate::readback::{self, Recording};
use crate::refly::{self, Deviation, ReflyError, Signals};

/// `check` arguments.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// A recording saved by `fly --save` (or by the window).
    pub file: PathBuf,
    /// Fail if the RMS position error after the settle time exceeds this, m.
    #[arg(long, value_parser = bound)]
    pub max_rms_m: Option<f64>,
    /// Fail if |theta| ever exceeds this, degrees.
    #[arg(long, value_parser = bound)]
    pub max_theta_deg: Option<f64>,
    /// Fail if the fraction of ticks with a bound active exceeds this.
    #[arg(long, value_parser = bound)]
    pub max_saturation: Option<f64>,
    /// Settle time, s (default: the one recorded with the mission).
    #[arg(long, value_parser = bound)]
    pub settle_s: Option<f64>,
    /// Print the metrics as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Fly the recording again from what it carries (mission, gains and their changes, parameters, model
    /// with its seed and faults) and compare it signal by signal; exit 1 if any departs beyond `--tol-m`.
    #[arg(long)]
    pub refly: bool,
    /// With `--refly`: the largest deviation allowed, in each signal's own unit (m for positions).
    #[arg(long, value_parser = bound, requires = "refly")]
    pub tol_m: Option<f64>,
    /// With `--refly`, for a flight that cannot be re-flown exactly (a drone over UDP, the window): fly the
    /// same mission with the same gains on this model and compare the metrics side by side.
    #[arg(long, value_enum, requires = "refly")]
    pub on: Option<Model>,
    /// With `--refly`: start with these gains instead of the recorded ones (what would have happened).
    #[arg(long, requires = "refly")]
    pub gains: Option<PathBuf>,
    /// Compare with a second recording: both metric tables with the deltas, the gains that differ and the
    /// largest signal deviations.
    #[arg(long, conflicts_with = "refly")]
    pub against: Option<PathBuf>,
}

/// A bound, a time or a tolerance: a finite number >= 0 (NaN would make every comparison pass).
fn bound(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("expected a number, got `{s}`"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!(
            "expected a finite number >= 0, got {}",
            crate::text::number(v)
        ))
    }
}

/// `--tol-m` when none is given: bit-for-bit up to rounding.
const DEFAULT_TOL_M: f64 = 1e-9;

/// Reads the recording, prints its metrics and checks the bounds (or re-flies it, or compares two).
pub fn run(a: &CheckArgs) -> Result<(), Failure> {
    let rec = readback::read(&a.file)?;
    if let Some(kind) = rec
        .static_texts
        .get(crate::telemetry::schema::RECORDING_KIND)
    {
        return Err(super::bad_input(format!(
            "{}: this is {}: `check` reads flights saved by `fly --save` or the window",
            a.file.display(),
            crate::text::clip(kind)
        )));
    }
    if let Some(reason) = never_started(&rec, &a.file) {
        return Err(Failure::new(
            ExitCode::Failed,
            format!("{}: the mission never started: {reason}", a.file.display()),
        ));
    }
    if let Some(why) = unfinished(&rec, &a.file) {
        return Err(Failure::new(
            ExitCode::Failed,
            format!("{}: {why}", a.file.display()),
        ));
    }
    if a.refly {
        return match a.on {
            Some(m) => fly_on(a, &rec, m),
            None => refly(a, &rec),
        };
    }
    if let Some(b) = &a.against {
        return against(a, &rec, b);
    }
    let s = rec.summary(&a.file, a.settle_s)?;
    if a.json {
        match serde_json::to_string(&s) {
            Ok(line) => crate::outln!("{line}"),
            Err(e) => crate::errln!("error: the metrics cannot be written as JSON: {e}"),
        }
    } else {
        let l = rec.layout;
        crate::outln!(
            "recording: {} ({} chunks, {:.1} MB, unpacking to {:.1} MB)",
            a.file.display(),
            l.chunks,
            l.bytes as f64 / 1e6,
            l.unpacked_bytes as f64 / 1e6
        );
        print_summary(&s);
        for (entity, track) in &rec.video {
            let v = track.facts();
            crate::outln!(
                "video {entity}: {} frames ({} keyframes) over {:.1} s, {:.1} fps, {} gaps, {:.2} MB",
                v.frames,
                v.keyframes,
                v.duration_s,
                v.fps,
                v.gaps,
                v.bytes as f64 / 1e6
            );
        }
    }
    let failed = bounds_failed(a, &s);
    if failed.is_empty() {
        if !a.json {
            crate::outln!("all bounds hold");
        }
        Ok(())
    } else {
        Err(Failure::new(
            ExitCode::Failed,
            format!("{}: {}", a.file.display(), failed.join("; ")),
        ))
    }
}

/// Whether a recording was cut off: its writer promised an end mark (this layout) and there is none.
pub(crate) fn cut_off(rec: &Recording, path: &Path) -> bool {
    rec.info(path).is_ok_and(|i| i.end_marked)
        && !rec
            .static_texts
            .contains_key(crate::telemetry::schema::RECORDING_END)
}

/// Why a recording does not hold a whole flight, if it does not: cut off (no `recording/end` where its
/// writer promised one), stopped by the operator, or failed. Recordings made before the end mark are
/// taken as they are.
pub(crate) fn unfinished(rec: &Recording, path: &Path) -> Option<String> {
    use crate::telemetry::schema;
    let info = rec.info(path).ok()?;
    if !info.end_marked {
        return None;
    }
    match rec
        .static_texts
        .get(schema::RECORDING_END)
        .map(String::as_str)
    {
        Some(schema::END_COMPLETE | schema::END_ENDED) => None,
        Some(how) => Some(format!(
            "the flight did not run to its end: {}; its metrics would describe part of a flight",
            crate::text::clip(how)
        )),
        None => {
            let last_s = rec
                .temporal
                .values()
                .filter_map(|s| s.t_ns.last())
                .max()
                .map_or(0.0, |t| *t as f64 * 1e-9);
            let of = rec
                .mission(path)
                .map(|m| {
                    format!(
                        " of the mission's {} s",
                        crate::text::number(m.duration_s())
                    )
                })
                .unwrap_or_default();
            Some(format!(
                "incomplete: the recording ends at {} s{of} without its end mark (the program writing it \
                 crashed, was killed or ran out of disk)",
                crate::text::number(last_s)
            ))
        }
    }
}

/// A recording of this layout whose mission never ran: why (its last error). Older recordings, which only
/// hold missions that ran, are never "never started"; nor is a file whose messages end before its last byte
/// (cut or damaged there: nothing after that is read, so what it holds is not what was flown, and its
/// metrics say where it ends).
fn never_started(rec: &Recording, path: &Path) -> Option<String> {
    rec.info(path).ok()?;
    if rec.layout.framed_bytes.is_some() {
        return None;
    }
    rec.never_started()
}

fn refly_failure(e: ReflyError) -> Failure {
    let code = match &e {
        ReflyError::File(_) => ExitCode::BadInput,
        ReflyError::Run(crate::runner::RunError::Io(_)) => ExitCode::System,
        ReflyError::NotReproducible { .. }
        | ReflyError::NeverStarted { .. }
        | ReflyError::Run(_) => ExitCode::Failed,
    };
    Failure::new(code, e.to_string())
}

fn refly(a: &CheckArgs, rec: &Recording) -> Result<(), Failure> {
    let gains = a.gains.as_deref().map(Gains::load).transpose()?;
    let r = refly::refly(rec, &a.file, gains).map_err(refly_failure)?;
    let recorded = Signals::of_recording(rec);
    let devs = refly::compare(&recorded, &r.signals, a.tol_m.unwrap_or(DEFAULT_TOL_M));
    crate::outln!(
        "re-flew {}: mission `{}` ({}) on {}, {} gains, {} gain change(s)",
        crate::text::clip(&a.file.display().to_string()),
        crate::text::clip(&r.info.mission_name),
        crate::text::clip(&r.info.mission_path),
        r.info.model.describe(),
        if a.gains.is_some() {
            "other"
        } else {
            "the recorded"
        },
        r.changes.len()
    );
    crate::outln!(
        "  ticks: {} recorded, {} re-flown",
        recorded.t_ns.len(),
        r.signals.t_ns.len()
    );
    print_deviations(&devs);
    match refly::first_departure(&devs) {
        None => {
            crate::outln!(
                "all {} signals within {} of the recording",
                devs.len(),
                a.tol_m.unwrap_or(DEFAULT_TOL_M)
            );
            Ok(())
        }
        Some(d) => Err(Failure::new(
            ExitCode::Failed,
            format!(
                "{}: the re-flown flight departs from the recording: first `{}` at {:.3} s (largest {} {} at {:.3} s)",
                a.file.display(),
                d.entity.path,
                d.first_beyond_s.unwrap_or(f64::NAN),
                fmt_dev(d.max_abs),
                d.entity.unit,
                d.at_max_s
            ),
        )),
    }
}

fn fmt_dev(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.is_infinite() {
        "missing".into()
    } else {
        format!("{v:.3e}")
    }
}

fn print_deviations(devs: &[Deviation]) {
    crate::outln!(
        "  {:<22} {:>8} {:>8} {:>12} {:>9} {:>14}",
        "signal",
        "unit",
        "samples",
        "max |diff|",
        "at (s)",
        "beyond tol (s)"
    );
    for d in devs {
        crate::outln!(
            "  {:<22} {:>8} {:>8} {:>12} {:>9} {:>14}",
            d.entity.path,
            d.entity.unit,
            d.samples,
            fmt_dev(d.max_abs),
            if d.max_abs > 0.0 {
                format!("{:.3}", d.at_max_s)
            } else {
                "-".into()
            },
            d.first_beyond_s
                .map_or("-".to_owned(), |t| format!("{t:.3}")),
        );
    }
}

fn fly_on(a: &CheckArgs, rec: &Recording, m: Model) -> Result<(), Failure> {
    let (recorded, report) =
        refly::fly_on(rec, &a.file, m == Model::Ardrone).map_err(refly_failure)?;
    let info = rec.info(&a.file)?;
    crate::outln!(
        "{} was flown on {}; the same mission and gains flown on {}:",
        a.file.display(),
        info.model.describe(),
        match m {
            Model::Ideal => "the ideal model",
            Model::Ardrone => "the in-process emulated AR.Drone",
        }
    );
    print_table(("recorded", &recorded), ("re-flown", &report.summary));
    if let Some(e) = &report.error {
        crate::outln!("  the new flight failed: {e}");
    }
    Ok(())
}

fn metric_rows(s: &Summary) -> [(&'static str, &'static str, f64); 11] {
    [
        ("ticks", "", s.ticks as f64),
        ("mission time", "s", s.mission_time_s),
        ("RMS error after settle", "m", s.rms_position_error_m),
        ("max error after settle", "m", s.max_position_error_m),
        ("RMS error (all)", "m", s.rms_position_error_all_m),
        ("final error", "m", s.final_position_error_m),
        ("max |theta|", "deg", s.max_abs_theta_deg),
        ("max u", "N", s.max_u_n),
        ("saturation fraction", "", s.saturation_fraction),
        ("thrust impulse", "N s", s.thrust_impulse_ns),
        ("pitch saturation", "", s.pitch_saturation_fraction),
    ]
}

/// Two metric tables side by side, with B - A.
fn print_table(a: (&str, &Summary), b: (&str, &Summary)) {
    crate::outln!(
        "  {:<24} {:>5} {:>14} {:>14} {:>14}",
        "metric",
        "unit",
        a.0,
        b.0,
        "delta"
    );
    for ((name, unit, x), (_, _, y)) in metric_rows(a.1).into_iter().zip(metric_rows(b.1)) {
        crate::outln!(
            "  {:<24} {:>5} {:>14.6} {:>14.6} {:>+14.6}",
            name,
            unit,
            x,
            y,
            y - x
        );
    }
}

/// The bounds of `a` that summary `s` breaks, in words (NaN, no tick to compute it from, breaks them too).
fn bounds_failed(a: &CheckArgs, s: &crate::metrics::Summary) -> Vec<String> {
    let bounds = [
        (
            a.max_rms_m,
            s.rms_position_error_m,
            "RMS position error",
            " m",
        ),
        (a.max_theta_deg, s.max_abs_theta_deg, "max |theta|", " deg"),
        (
            a.max_saturation,
            s.saturation_fraction,
            "saturation fraction",
            "",
        ),
    ];
    bounds
        .into_iter()
        // NaN (no tick to compute it from) fails too.
        .filter_map(|(max, v, what, unit)| {
            let max = max?;
            (v.is_nan() || v > max).then(|| {
                format!(
                    "{what} {}{unit} > {}{unit}",
                    crate::text::number(v),
                    crate::text::number(max)
                )
            })
        })
        .collect()
}

fn against(a: &CheckArgs, ra: &Recording, b: &Path) -> Result<(), Failure> {
    let rb = readback::read(b)?;
    if let Some(reason) = never_started(&rb, b) {
        return Err(Failure::new(
            ExitCode::Failed,
            format!("{}: the mission never started: {reason}", b.display()),
        ));
    }
    if let Some(why) = unfinished(&rb, b) {
        return Err(Failure::new(
            ExitCode::Failed,
            format!("{}: {why}", b.display()),
        ));
    }
    let sa = ra.summary(&a.file, a.settle_s)?;
    let sb = rb.summary(b, a.settle_s)?;
    let (name_a, name_b) = (
        crate::text::clip(&a.file.display().to_string()),
        crate::text::clip(&b.display().to_string()),
    );
    // What each flew: the same mission, or two that make the comparison one of different tasks.
    let mission_of = |r: &Recording, p: &Path| r.mission(p).ok();
    let (ma, mb) = (mission_of(ra, &a.file), mission_of(&rb, b));
    let describe = |m: &Option<crate::mission::Mission>| {
        m.as_ref().map_or("an unknown mission".to_owned(), |m| {
            format!(
                "`{}` ({})",
                crate::text::clip(&m.name),
                if m.switching.is_some() {
                    "3-D"
                } else {
                    "planar"
                }
            )
        })
    };
    let same_mission = match (&ma, &mb) {
        (Some(x), Some(y)) => x.source == y.source,
        _ => false,
    };
    // The gains: from what each recording carries, else from its first `gains/*`; a 3-D mission's with the
    // 3-D loops it flew (its gains file's, else those designed at take-off for its drone), so that a set
    // whose file names them compares with one whose flight designed them.
    let gains_of = |r: &Recording, p: &Path| -> Option<Gains> {
        let g = r.info(p).ok()?.gains;
        Some(match r.mission(p) {
            Ok(m) if m.switching.is_some() => {
                g.with_heading(Some(crate::control::heading::gains_for_mission(&m, &g)))
            }
            _ => g,
        })
    };
    let gains_differ: Option<Vec<String>> = match (gains_of(ra, &a.file), gains_of(&rb, b)) {
        (Some(ga), Some(gb)) => Some(
            ga.iter()
                .zip(gb.iter())
                .filter(|((_, _, x), (_, _, y))| x != y)
                .map(|((l, i, x), (_, _, y))| format!("K{l}{i} {x} -> {y}"))
                .collect(),
        ),
        _ => None,
    };
    let (sig_a, sig_b) = (Signals::of_recording(ra), Signals::of_recording(&rb));
    let only = |x: &Signals, y: &Signals| -> Vec<&'static str> {
        x.values
            .iter()
            .filter(|(e, _)| y.get(e).is_none())
            .map(|(e, _)| e.path)
            .collect()
    };
    let (only_a, only_b) = (only(&sig_a, &sig_b), only(&sig_b, &sig_a));
    let devs = refly::compare(&sig_a, &sig_b, 0.0);
    let mut sorted: Vec<&Deviation> = devs.iter().collect();
    sorted.sort_by(|x, y| {
        y.max_abs
            .partial_cmp(&x.max_abs)
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut failed: Vec<String> = Vec::new();
    for (name, summary) in [("A", &sa), ("B", &sb)] {
        failed.extend(
            bounds_failed(a, summary)
                .into_iter()
                .map(|f| format!("{name}: {f}")),
        );
    }
    if a.json {
        let deviations: Vec<serde_json::Value> = sorted
            .iter()
            .map(|d| {
                serde_json::json!({
                    "signal": d.entity.path, "unit": d.entity.unit, "max_abs": d.max_abs,
                    "at_s": d.at_max_s, "first_differs_s": d.first_beyond_s,
                })
            })
            .collect();
        let json = serde_json::json!({
            "a": sa, "b": sb,
            "mission_a": ma.as_ref().map(|m| m.name.clone()),
            "mission_b": mb.as_ref().map(|m| m.name.clone()),
            "same_mission": same_mission,
            "gains_differ": gains_differ,
            "signals_only_in_a": only_a,
            "signals_only_in_b": only_b,
            "deviations": deviations,
            "bounds_failed": failed,
        });
        crate::outln!("{json}");
    } else {
        crate::outln!("A: {name_a}: {}", describe(&ma));
        crate::outln!("B: {name_b}: {}", describe(&mb));
        if !same_mission {
            crate::outln!(
                "  the missions differ: their metrics describe different tasks, their signals different paths"
            );
        }
        print_table(("A", &sa), ("B", &sb));
        match &gains_differ {
            Some(d) if d.is_empty() => crate::outln!("  gains at the start: the same"),
            Some(d) => crate::outln!("  gains at the start that differ: {}", d.join(", ")),
            None => crate::outln!("  gains: not carried by both recordings"),
        }
        for (name, list) in [("A", &only_a), ("B", &only_b)] {
            if !list.is_empty() {
                crate::outln!(
                    "  signals only {name} holds (not compared): {}",
                    list.join(", ")
                );
            }
        }
        crate::outln!("  largest signal deviations (B against A, on A's ticks):");
        crate::outln!(
            "  {:<22} {:>8} {:>12} {:>9} {:>16}",
            "signal",
            "unit",
            "max |diff|",
            "at (s)",
            "first differs (s)"
        );
        for d in sorted.iter().take(8) {
            crate::outln!(
                "  {:<22} {:>8} {:>12} {:>9.3} {:>16}",
                d.entity.path,
                d.entity.unit,
                fmt_dev(d.max_abs),
                d.at_max_s,
                d.first_beyond_s
                    .map_or("-".to_owned(), |t| format!("{t:.3}")),
            );
        }
    }
    if !failed.is_empty() {
        return Err(Failure::new(
            ExitCode::Failed,
            format!("bound violated: {}", failed.join("; ")),
        ));
    }
    Ok(())
}
