//! `export`: a recording out to other tools (see [`crate::export`]).

use std::path::{Path, PathBuf};

use super::{ExitCode, Failure};
use crate::export::ExportFile;
use crate::readback;

/// `export` arguments.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("to").required(true).multiple(true).args(["csv", "parquet"])))]
pub struct ExportArgs {
    /// The recording (`.rrd`) to export.
    pub file: PathBuf,
    /// Write CSV tables into this directory, which must not exist yet (it is created; nothing is
    /// overwritten): `time.csv`, `link_time.csv` (flights through the link), `events.csv`, and the
    /// mission and `recording/info` as TOML.
    #[arg(long, value_name = "DIR")]
    pub csv: Option<PathBuf>,
    /// Write Parquet tables into this directory, which must not exist yet: `time.parquet`,
    /// `link_time.parquet` (flights through the link), `events.parquet` (the CSV tables' columns, typed:
    /// f64 signals null where they have no sample, times also as i64 ns), and the mission and
    /// `recording/info` as TOML.
    #[arg(long, value_name = "DIR")]
    pub parquet: Option<PathBuf>,
    /// Export a recording that was cut off (no end mark: the program writing it crashed, was killed or ran out
    /// of disk) with what it holds; without it such a recording is refused, as `check` calls it incomplete.
    #[arg(long)]
    pub partial: bool,
}

/// Reads the recording and writes its tables; a failure part-way removes what it wrote.
pub fn run(a: &ExportArgs) -> Result<(), Failure> {
    let dirs: Vec<&PathBuf> = a.csv.iter().chain(&a.parquet).collect();
    if a.csv.is_some() && a.csv == a.parquet {
        return Err(super::bad_input(
            "--csv and --parquet name the same directory; give each its own".to_owned(),
        ));
    }
    for dir in &dirs {
        if dir.exists() {
            return Err(super::bad_input(format!(
                "{}: already exists; give a directory that does not (an export never writes into or over \
                 what is there)",
                dir.display()
            )));
        }
    }
    let rec = readback::read(&a.file)?;
    // A recording cut off is not the flight: refused unless asked for as it is; one that ended early
    // (stopped, failed) is a whole record of what happened, exported with a note.
    let unfinished = super::check::unfinished(&rec, &a.file);
    if super::check::cut_off(&rec, &a.file) && !a.partial {
        return Err(Failure::new(
            ExitCode::Failed,
            format!(
                "{}: {}; nothing exported (`export --partial` writes what it holds)",
                crate::text::clip(&a.file.display().to_string()),
                unfinished.unwrap_or_default()
            ),
        ));
    }
    if rec.temporal.is_empty() && rec.link.is_empty() {
        return Err(Failure::new(
            ExitCode::Failed,
            format!(
                "{}: the recording holds no timed data to export",
                a.file.display()
            ),
        ));
    }
    let system = |e: String| Failure::new(ExitCode::System, format!("{}: {e}", a.file.display()));
    let mut exports: Vec<(&Path, Vec<ExportFile>)> = Vec::new();
    for (dir, format) in [
        (&a.csv, crate::export::Format::Csv),
        (&a.parquet, crate::export::Format::Parquet),
    ] {
        if let Some(dir) = dir {
            exports.push((dir, crate::export::files(&rec, format).map_err(system)?));
        }
    }
    let mut written: Vec<&Path> = Vec::new();
    for (dir, files) in &exports {
        if let Err(f) = write_all(dir, files) {
            // Nothing half-written stays: the directories are ours, made here.
            for d in written {
                let _ = std::fs::remove_dir_all(d);
            }
            return Err(f);
        }
        written.push(dir);
    }
    if let Some(why) = &unfinished {
        crate::errln!(
            "note: {}: {why}; exported as it is",
            crate::text::clip(&a.file.display().to_string())
        );
    }
    for (dir, files) in &exports {
        crate::outln!("exported {} to {}:", a.file.display(), dir.display());
        for f in files {
            crate::outln!("  {:<20} {:>9} bytes", f.name, f.bytes.len());
        }
    }
    Ok(())
}

/// Creates `dir` and writes `files` into it; on a failure removes it.
fn write_all(dir: &Path, files: &[ExportFile]) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|e| {
        Failure::new(
            ExitCode::System,
            format!("{}: cannot create: {e}", dir.display()),
        )
    })?;
    for f in files {
        let path = dir.join(&f.name);
        if let Err(e) = crate::files::write_new_bytes(&path, &f.bytes) {
            let _ = std::fs::remove_dir_all(dir);
            return Err(Failure::new(
                ExitCode::System,
                format!(
                    "{}: cannot write: {e} (the export was removed)",
                    path.display()
                ),
            ));
        }
    }
    Ok(())
}
