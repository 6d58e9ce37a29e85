//! `export`: a recording out to CSV and Parquet. The numbers of an export equal what `check` reads, to the
//! last bit, on both timelines; headers carry units; events are one row each; nothing is overwritten.

use crate::common::{RunExt, bin, scratch};

use std::collections::BTreeMap;
use std::path::Path;

/// A CSV table: its header and, per column, its cells as text.
fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let head: Vec<String> = r.headers().unwrap().iter().map(str::to_owned).collect();
    let mut cols = vec![Vec::new(); head.len()];
    for rec in r.records() {
        let rec = rec.unwrap();
        assert_eq!(rec.len(), head.len());
        for (c, cell) in rec.iter().enumerate() {
            cols[c].push(cell.to_owned());
        }
    }
    (head, cols)
}

/// Asserts that every scalar series of `signals` is in the table, at its times, bit for bit.
fn holds_every_sample(
    dir: &Path,
    file: &str,
    timeline: &str,
    signals: &BTreeMap<String, pvtol_station::readback::Series>,
) -> usize {
    let (head, cols) = table(&dir.join(file));
    assert_eq!(head[0], format!("{timeline} [s]"));
    assert_eq!(head[1], format!("{timeline} [ns]"));
    let times: Vec<i64> = cols[1].iter().map(|c| c.parse().unwrap()).collect();
    assert!(times.windows(2).all(|w| w[0] < w[1]), "rows in time order");
    let mut checked = 0;
    for (name, s) in signals.iter().filter(|(_, s)| !s.values.is_empty()) {
        let want = pvtol_station::export::header(name);
        let c = head
            .iter()
            .position(|h| *h == want)
            .unwrap_or_else(|| panic!("{file}: no column `{want}` in {head:?}"));
        let mut cells = BTreeMap::new();
        for (t, cell) in times.iter().zip(&cols[c]) {
            if !cell.is_empty() {
                cells.insert(*t, cell.as_str());
            }
        }
        let finite = s.values.iter().filter(|v| !v.is_nan()).count();
        assert_eq!(cells.len(), finite, "{file} {name}: one cell per sample");
        for (t, v) in s.t_ns.iter().zip(&s.values) {
            if v.is_nan() {
                continue;
            }
            let back: f64 = cells[t].parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{file} {name} at {t} ns");
            checked += 1;
        }
    }
    checked
}

/// A Parquet table's columns: their names (with units), values (f64 or i64 as f64; None for a null) and
/// units in the fields' metadata.
fn parquet_table(path: &Path) -> Vec<(String, Vec<Option<f64>>, Option<String>)> {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    use rerun::external::arrow::array::{Array, Float64Array, Int64Array};
    let file = std::fs::File::open(path).unwrap();
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .unwrap()
        .build()
        .unwrap();
    let mut out: Vec<(String, Vec<Option<f64>>, Option<String>)> = Vec::new();
    for batch in reader {
        let batch = batch.unwrap();
        for (k, field) in batch.schema().fields().iter().enumerate() {
            if out.len() <= k {
                out.push((
                    field.name().clone(),
                    Vec::new(),
                    field.metadata().get("unit").cloned(),
                ));
            }
            let col = batch.column(k);
            let cells = &mut out[k].1;
            if let Some(a) = col.as_any().downcast_ref::<Float64Array>() {
                cells.extend((0..a.len()).map(|i| a.is_valid(i).then(|| a.value(i))));
            } else if let Some(a) = col.as_any().downcast_ref::<Int64Array>() {
                cells.extend((0..a.len()).map(|i| a.is_valid(i).then(|| a.value(i) as f64)));
            }
        }
    }
    out
}

/// Asserts that every scalar series of `signals` is in the Parquet table, at its times, bit for bit (a NaN
/// a NaN, a missing sample a null).
fn parquet_holds_every_sample(
    path: &Path,
    timeline: &str,
    signals: &BTreeMap<String, pvtol_station::readback::Series>,
) -> usize {
    use rerun::external::arrow::array::{Array, Int64Array};
    let cols = parquet_table(path);
    assert_eq!(cols[0].0, format!("{timeline} [s]"));
    assert_eq!(cols[1].0, format!("{timeline} [ns]"));
    assert_eq!(cols[1].2.as_deref(), Some("ns"));
    // The times exact, as i64.
    let file = std::fs::File::open(path).unwrap();
    let mut times: Vec<i64> = Vec::new();
    for b in parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .unwrap()
        .build()
        .unwrap()
    {
        let b = b.unwrap();
        let a = b.column(1).as_any().downcast_ref::<Int64Array>().unwrap();
        times.extend((0..a.len()).map(|i| a.value(i)));
    }
    assert!(times.windows(2).all(|w| w[0] < w[1]), "rows in time order");
    let mut checked = 0;
    for (name, s) in signals.iter().filter(|(_, s)| !s.values.is_empty()) {
        let want = pvtol_station::export::header(name);
        let (_, cells, unit) = cols
            .iter()
            .find(|(h, _, _)| *h == want)
            .unwrap_or_else(|| panic!("{}: no column `{want}`", path.display()));
        assert_eq!(
            unit.as_deref(),
            pvtol_station::telemetry::schema::unit_of(name).filter(|u| !u.is_empty()),
            "{want}"
        );
        let mut at = BTreeMap::new();
        for (t, c) in times.iter().zip(cells) {
            if let Some(v) = c {
                at.insert(*t, *v);
            }
        }
        assert_eq!(
            at.len(),
            s.values.len(),
            "{want}: one cell per sample, the rest null"
        );
        for (t, v) in s.t_ns.iter().zip(&s.values) {
            assert_eq!(at[t].to_bits(), v.to_bits(), "{want} at {t} ns");
            checked += 1;
        }
    }
    checked
}

#[test]
fn an_export_holds_what_check_reads_to_the_last_bit_on_both_timelines() {
    let dir = scratch("export");
    for (rrd, model) in [("ideal.rrd", "ideal"), ("drone.rrd", "ardrone")] {
        bin()
            .current_dir(&dir)
            .args(["fly", "hover", "--model", model, "--save", rrd])
            .run_ok();
    }
    for (rrd, linked) in [("ideal.rrd", false), ("drone.rrd", true)] {
        let out = dir.join(format!("{rrd}.csv"));
        let pq = dir.join(format!("{rrd}.parquet"));
        let o = bin()
            .current_dir(&dir)
            .args(["export", rrd, "--csv", out.to_str().unwrap()])
            .args(["--parquet", pq.to_str().unwrap()])
            .run_ok();
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            stdout.contains("time.csv") && stdout.contains("time.parquet"),
            "{stdout}"
        );
        let rec = pvtol_station::readback::read(&dir.join(rrd)).unwrap();
        // The Parquet tables hold the same, typed.
        let n = parquet_holds_every_sample(&pq.join("time.parquet"), "time", &rec.temporal);
        assert!(n > 3000 * 19, "{rrd}: {n} samples checked in Parquet");
        assert_eq!(pq.join("link_time.parquet").exists(), linked, "{rrd}");
        if linked {
            parquet_holds_every_sample(&pq.join("link_time.parquet"), "link_time", &rec.link);
        }
        let events = parquet_table(&pq.join("events.parquet"));
        let names: Vec<&str> = events.iter().map(|c| c.0.as_str()).collect();
        assert_eq!(
            names,
            ["entity", "link_time [s]", "time [s]", "level", "text"]
        );
        assert_eq!(
            std::fs::read_to_string(pq.join("mission.toml")).unwrap(),
            rec.static_texts["mission/text"]
        );
        let n = holds_every_sample(&out, "time.csv", "time", &rec.temporal);
        assert!(n > 3000 * 19, "{rrd}: {n} samples checked");
        assert_eq!(out.join("link_time.csv").exists(), linked, "{rrd}");
        if linked {
            let n = holds_every_sample(&out, "link_time.csv", "link_time", &rec.link);
            assert!(n > 3000 * 19, "{rrd}: {n} samples on the link's timeline");
        }
        // Units in the headers, as the schema gives them.
        let (head, _) = table(&out.join("time.csv"));
        for h in ["pose/x [m]", "forces/tau_theta [N m]", "energy/power_w [W]"] {
            assert!(head.iter().any(|c| c == h), "{h} in {head:?}");
        }
        // The events, each once, with the text the recording holds.
        let (head, cols) = table(&out.join("events.csv"));
        assert_eq!(
            head,
            ["entity", "link_time [s]", "time [s]", "level", "text"]
        );
        let recorded = rec.events();
        let exported = cols[0].iter().filter(|e| *e == "events").count();
        assert_eq!(exported, recorded.len(), "{rrd}: {:?}", cols[4]);
        let mission = std::fs::read_to_string(out.join("mission.toml")).unwrap();
        assert_eq!(mission, rec.static_texts["mission/text"]);
        assert!(out.join("recording-info.toml").exists());
        // Never over what is there.
        let o = bin()
            .current_dir(&dir)
            .args(["export", rrd, "--csv", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains("already exists"));
    }
    let o = bin()
        .current_dir(&dir)
        .args(["export", "none.rrd", "--csv", "x"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("none.rrd: no such recording"));
    assert!(
        !dir.join("x").exists(),
        "nothing made for a recording that is not there"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
