//! A recording out to other tools: one CSV table per timeline (a column per signal, its unit in the header:
//! `pose/x [m]`), the events as a table of their own, and the mission and `recording/info` as the TOML they
//! are. Tables are what Matlab's `readtable` and pandas' `read_csv` take as they are; every f64 is written
//! in the shortest decimal that reads back to the same bits, so an export holds exactly what `check` reads.

use std::collections::{BTreeMap, BTreeSet};

use crate::readback::{Recording, Series};
use crate::telemetry::schema;

/// One file of an export: its name in the export's directory and its bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportFile {
    /// File name (`time.csv`, `link_time.csv`, `events.csv`, `mission.toml`, `recording-info.toml`,
    /// `camera-front.h264`).
    pub name: String,
    /// Its contents.
    pub bytes: Vec<u8>,
}

/// A value as the CSV holds it: the shortest decimal that parses back to the same f64 (scientific outside
/// 1e-4..1e15, so that no number runs to hundreds of digits), `Inf`/`-Inf`, and NaN as an empty cell (what
/// both `readtable` and `read_csv` read as missing).
pub fn exact(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else if v.is_infinite() {
        if v > 0.0 { "Inf".into() } else { "-Inf".into() }
    } else if v == 0.0 || (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A column's header: the signal's name and, where it has one, its unit (`pose/x [m]`).
pub fn header(name: &str) -> String {
    match schema::unit_of(name) {
        Some(u) if !u.is_empty() => format!("{name} [{u}]"),
        _ => name.to_owned(),
    }
}

/// Seconds from nanoseconds, as the CSV writes a time.
fn seconds(t_ns: i64) -> String {
    exact(t_ns as f64 * 1e-9)
}

fn csv_error(e: csv::Error) -> String {
    format!("the CSV cannot be written: {e}")
}

/// One timeline's scalar signals as columns: a row per instant any of them has a sample, on the link's
/// timeline also the mission's time where the row has one; a cell is None where its signal has no sample.
struct TimelineTable<'a> {
    timeline: &'a str,
    times_ns: Vec<i64>,
    /// On the link's timeline only.
    mission_ns: Option<Vec<Option<i64>>>,
    signals: Vec<(&'a str, Vec<Option<f64>>)>,
}

impl<'a> TimelineTable<'a> {
    fn new(timeline: &'a str, signals: &'a BTreeMap<String, Series>) -> Self {
        let scalars: Vec<(&String, &Series)> = signals
            .iter()
            .filter(|(_, s)| !s.values.is_empty())
            .collect();
        let mut rows: BTreeMap<i64, usize> = BTreeMap::new();
        for (_, s) in &scalars {
            for &t in &s.t_ns {
                rows.insert(t, 0);
            }
        }
        for (k, v) in rows.values_mut().enumerate() {
            *v = k;
        }
        let linked = timeline != schema::TIMELINE;
        let mut mission_t: Vec<Option<i64>> = vec![None; if linked { rows.len() } else { 0 }];
        let mut cells: Vec<Vec<Option<f64>>> = vec![vec![None; rows.len()]; scalars.len()];
        for (c, (_, s)) in scalars.iter().enumerate() {
            for (k, (&t, &v)) in s.t_ns.iter().zip(&s.values).enumerate() {
                let r = rows[&t];
                cells[c][r] = Some(v);
                if linked && let Some(Some(m)) = s.mission_t_ns.get(k) {
                    mission_t[r] = Some(*m);
                }
            }
        }
        Self {
            timeline,
            times_ns: rows.into_keys().collect(),
            mission_ns: linked.then_some(mission_t),
            signals: scalars
                .into_iter()
                .map(|(name, _)| name.as_str())
                .zip(cells)
                .collect(),
        }
    }

    /// The headers: the time in seconds and in nanoseconds (exact), the mission's time on the link's
    /// timeline, then a column per signal with its unit.
    fn headers(&self) -> Vec<String> {
        let mut head = vec![
            format!("{} [s]", self.timeline),
            format!("{} [ns]", self.timeline),
        ];
        if self.mission_ns.is_some() {
            head.push(format!("{} [s]", schema::TIMELINE));
        }
        head.extend(self.signals.iter().map(|(name, _)| header(name)));
        head
    }

    /// As CSV: a missing cell and a NaN are both empty.
    fn csv(&self) -> Result<Vec<u8>, String> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let head = self.headers();
        w.write_record(&head).map_err(csv_error)?;
        let mut record = Vec::with_capacity(head.len());
        for (r, &t) in self.times_ns.iter().enumerate() {
            record.clear();
            record.push(seconds(t));
            record.push(t.to_string());
            if let Some(m) = &self.mission_ns {
                record.push(m[r].map(seconds).unwrap_or_default());
            }
            record.extend(
                self.signals
                    .iter()
                    .map(|(_, col)| col[r].map(exact).unwrap_or_default()),
            );
            w.write_record(&record).map_err(csv_error)?;
        }
        w.into_inner().map_err(|e| csv_error(e.into_error().into()))
    }

    /// As Parquet: the same columns, f64 signals null where they have no sample (a NaN stays a NaN), the
    /// times in nanoseconds as i64, each signal's unit also in its field's metadata (`unit`).
    fn parquet(&self) -> Result<Vec<u8>, String> {
        use arrow::array::{ArrayRef, Float64Array, Int64Array};
        let head = self.headers();
        let secs = |t: &[i64]| Float64Array::from_iter_values(t.iter().map(|&t| t as f64 * 1e-9));
        let mut cols: Vec<(String, ArrayRef, Option<&str>)> = vec![
            (head[0].clone(), Arc::new(secs(&self.times_ns)), Some("s")),
            (
                head[1].clone(),
                Arc::new(Int64Array::from(self.times_ns.clone())),
                Some("ns"),
            ),
        ];
        if let Some(m) = &self.mission_ns {
            let m: Float64Array = m.iter().map(|t| t.map(|t| t as f64 * 1e-9)).collect();
            cols.push((head[2].clone(), Arc::new(m), Some("s")));
        }
        let first = head.len() - self.signals.len();
        for (k, (name, col)) in self.signals.iter().enumerate() {
            let a: Float64Array = col.iter().copied().collect();
            cols.push((head[first + k].clone(), Arc::new(a), schema::unit_of(name)));
        }
        parquet_table(cols)
    }
}

use std::sync::Arc;

use rerun::external::arrow;

/// A Parquet file of these columns (name, values, unit), compressed with zstd.
fn parquet_table(
    cols: Vec<(String, arrow::array::ArrayRef, Option<&str>)>,
) -> Result<Vec<u8>, String> {
    use arrow::datatypes::{Field, Schema};
    let fields: Vec<Field> = cols
        .iter()
        .map(|(name, a, unit)| {
            let f = Field::new(
                name,
                a.data_type().clone(),
                a.null_count() > 0 || a.is_empty(),
            );
            match unit {
                Some(u) if !u.is_empty() => {
                    f.with_metadata([("unit".to_owned(), (*u).to_owned())].into())
                }
                _ => f,
            }
        })
        .collect();
    let schema = Arc::new(Schema::new(fields));
    let batch = arrow::record_batch::RecordBatch::try_new(
        schema.clone(),
        cols.into_iter().map(|(_, a, _)| a).collect(),
    )
    .map_err(|e| format!("the Parquet table cannot be built: {e}"))?;
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::ZSTD(Default::default()))
        .build();
    let pq = |e: parquet::errors::ParquetError| format!("the Parquet file cannot be written: {e}");
    let mut w =
        parquet::arrow::ArrowWriter::try_new(Vec::new(), schema, Some(props)).map_err(pq)?;
    w.write(&batch).map_err(pq)?;
    w.into_inner().map_err(pq)
}

/// The events and commands as text (`events`, `commands/at`): the entity, the link's time and the mission's
/// (each where the event has one), the level and the text, in the order they happened. An event on both
/// timelines is one row.
type EventRow<'a> = (&'a str, Option<i64>, Option<i64>, &'a str, &'a str);

fn event_rows(rec: &Recording) -> Vec<EventRow<'_>> {
    // (sort key, row)
    let mut rows: Vec<(i64, EventRow)> = Vec::new();
    let mut on_link: BTreeSet<(&str, i64, &str)> = BTreeSet::new();
    for (name, s) in rec.link.iter().filter(|(_, s)| !s.texts.is_empty()) {
        for (k, (&t, text)) in s.t_ns.iter().zip(&s.texts).enumerate() {
            let mission = s.mission_t_ns.get(k).copied().flatten();
            if let Some(m) = mission {
                on_link.insert((name.as_str(), m, text.as_str()));
            }
            let level = s.levels.get(k).map_or("", String::as_str);
            rows.push((t, (name, Some(t), mission, level, text)));
        }
    }
    for (name, s) in rec.temporal.iter().filter(|(_, s)| !s.texts.is_empty()) {
        for (k, (&t, text)) in s.t_ns.iter().zip(&s.texts).enumerate() {
            if on_link.contains(&(name.as_str(), t, text.as_str())) {
                continue;
            }
            let level = s.levels.get(k).map_or("", String::as_str);
            rows.push((t, (name, None, Some(t), level, text)));
        }
    }
    rows.sort_by_key(|r| r.0);
    rows.into_iter().map(|(_, r)| r).collect()
}

const EVENT_HEADERS: [&str; 5] = ["entity", "link_time [s]", "time [s]", "level", "text"];

fn events_csv(rec: &Recording) -> Result<Vec<u8>, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(EVENT_HEADERS).map_err(csv_error)?;
    for (name, link, mission, level, text) in event_rows(rec) {
        w.write_record([
            name,
            &link.map(seconds).unwrap_or_default(),
            &mission.map(seconds).unwrap_or_default(),
            level,
            text,
        ])
        .map_err(csv_error)?;
    }
    w.into_inner().map_err(|e| csv_error(e.into_error().into()))
}

fn events_parquet(rec: &Recording) -> Result<Vec<u8>, String> {
    use arrow::array::{ArrayRef, Float64Array, StringArray};
    let rows = event_rows(rec);
    let text = |f: for<'r> fn(&'r EventRow<'_>) -> &'r str| -> ArrayRef {
        Arc::new(StringArray::from_iter_values(rows.iter().map(f)))
    };
    let time = |f: fn(&EventRow) -> Option<i64>| -> ArrayRef {
        Arc::new(
            rows.iter()
                .map(|r| f(r).map(|t| t as f64 * 1e-9))
                .collect::<Float64Array>(),
        )
    };
    let [e, l, t, v, x] = EVENT_HEADERS.map(str::to_owned);
    parquet_table(vec![
        (e, text(|r| r.0), None),
        (l, time(|r| r.1), Some("s")),
        (t, time(|r| r.2), Some("s")),
        (v, text(|r| r.3), None),
        (x, text(|r| r.4), None),
    ])
}

/// A table format of the export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// CSV: text, a missing sample an empty cell.
    Csv,
    /// Parquet: typed columns (f64 and i64, null where no sample), zstd-compressed.
    Parquet,
}

/// The files of a recording's export in `format`: `time.*` (the mission's ticks; the window's session
/// clock), `link_time.*` (a flight through the link: every packet and command), `events.*`, and the mission's
/// text and `recording/info` as TOML where the recording carries them.
pub fn files(rec: &Recording, format: Format) -> Result<Vec<ExportFile>, String> {
    let names = match format {
        Format::Csv => ["time.csv", "link_time.csv", "events.csv"],
        Format::Parquet => ["time.parquet", "link_time.parquet", "events.parquet"],
    };
    let table = |t: &TimelineTable| match format {
        Format::Csv => t.csv(),
        Format::Parquet => t.parquet(),
    };
    let events = |rec: &Recording| match format {
        Format::Csv => events_csv(rec),
        Format::Parquet => events_parquet(rec),
    };
    let mut out = vec![ExportFile {
        name: names[0].into(),
        bytes: table(&TimelineTable::new(schema::TIMELINE, &rec.temporal))?,
    }];
    if rec.link.values().any(|s| !s.values.is_empty()) {
        out.push(ExportFile {
            name: names[1].into(),
            bytes: table(&TimelineTable::new(schema::LINK_TIMELINE, &rec.link))?,
        });
    }
    out.push(ExportFile {
        name: names[2].into(),
        bytes: events(rec)?,
    });
    for (entity, name) in [
        (schema::MISSION_TEXT, "mission.toml"),
        (schema::RECORDING_INFO, "recording-info.toml"),
    ] {
        if let Some(text) = rec.static_texts.get(entity) {
            out.push(ExportFile {
                name: name.into(),
                bytes: text.clone().into_bytes(),
            });
        }
    }
    // Each camera as raw H.264 (Annex B), which ffmpeg and VLC play: `camera/front` as `camera-front.h264`.
    for (entity, track) in &rec.video {
        if !track.samples.is_empty() {
            out.push(ExportFile {
                name: format!("{}.h264", entity.replace('/', "-")),
                bytes: track.annex_b(),
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_f64_is_written_as_a_decimal_that_reads_back_to_its_bits() {
        for v in [
            0.1 + 0.2,
            -1.0 / 3.0,
            1e-300,
            f64::MIN_POSITIVE / 3.0,
            6.02214076e23,
            f64::MAX,
            -0.0,
            12.5,
        ] {
            let s = exact(v);
            assert!(s.len() < 30, "{s}");
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v} -> {s}");
        }
        assert_eq!(exact(f64::NAN), "");
        assert_eq!(exact(f64::NEG_INFINITY), "-Inf");
    }

    #[test]
    fn headers_carry_units() {
        assert_eq!(header("pose/x"), "pose/x [m]");
        assert_eq!(header("forces/tau_theta"), "forces/tau_theta [N m]");
        assert_eq!(header("lyapunov/v_z"), "lyapunov/v_z");
        assert_eq!(header("gains/z/k1"), "gains/z/k1");
    }
}
