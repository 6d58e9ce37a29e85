//! Reading recordings back through the Rerun SDK's dataframe API, and recomputing a flight's metrics from
//! the recorded pose and reference: saved flights as headless regression tests.

use std::collections::BTreeMap;
use std::path::Path;

use rerun::dataframe::external::re_chunk_store::ColumnDescriptor;
use rerun::dataframe::{QueryEngine, QueryExpression, SparseFillStrategy};
use rerun::external::arrow::array::{Array, AsArray};
use rerun::external::arrow::compute::cast;
use rerun::external::arrow::datatypes::{DataType, Float64Type, Int64Type};

use crate::files::FileError;
use crate::metrics::{MetricSample, MetricsAccumulator, Summary};
use crate::telemetry::schema::{self, TIMELINE};

/// One recorded temporal entity: its times and, for scalars, its values.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Time of each sample, ns since mission start.
    pub t_ns: Vec<i64>,
    /// The value of each sample for scalar entities (empty for others).
    pub values: Vec<f64>,
    /// The text of each sample for text-log entities (empty for others).
    pub texts: Vec<String>,
}

/// What a recording holds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    /// Every entity with data on the `time` timeline.
    pub temporal: BTreeMap<String, Series>,
    /// Static scalars (e.g. `mission/settle_time_s`).
    pub static_scalars: BTreeMap<String, f64>,
    /// Entities with static data only.
    pub static_entities: Vec<String>,
}

fn err(path: &Path, msg: impl Into<String>) -> FileError {
    FileError::whole(path, msg)
}

/// Opens an `.rrd` file and reads the first recording in it.
pub fn read(path: &Path) -> Result<Recording, FileError> {
    if !path.exists() {
        return Err(err(path, "no such recording"));
    }
    let engines = QueryEngine::from_rrd_filepath(&rerun::ChunkStoreConfig::DEFAULT, path)
        .map_err(|e| err(path, format!("not a readable Rerun recording: {e:#}")))?;
    let Some(engine) = engines
        .into_iter()
        .find(|(id, _)| id.is_recording())
        .map(|(_, e)| e)
    else {
        return Err(err(
            path,
            "the file holds no recording (only blueprints or nothing)",
        ));
    };
    let all: rerun::dataframe::EntityPathFilter =
        "/**".parse().map_err(|e| err(path, format!("{e}")))?;
    let mut out = Recording::default();
    for entity in engine.iter_entity_paths_sorted(&all) {
        let name = entity.to_string().trim_start_matches('/').to_owned();
        let contents = std::iter::once((entity.clone(), None)).collect();
        let temporal = QueryExpression {
            view_contents: Some(contents),
            filtered_index: Some(TIMELINE.into()),
            sparse_fill_strategy: SparseFillStrategy::None,
            ..Default::default()
        };
        let series =
            read_series(&engine, temporal).map_err(|m| err(path, format!("{name}: {m}")))?;
        if !series.t_ns.is_empty() {
            out.temporal.insert(name, series);
            continue;
        }
        let contents = std::iter::once((entity, None)).collect();
        let stat = QueryExpression {
            view_contents: Some(contents),
            ..Default::default()
        };
        let s = read_series(&engine, stat).map_err(|m| err(path, format!("{name}: {m}")))?;
        if let Some(&v) = s.values.first() {
            out.static_scalars.insert(name.clone(), v);
        }
        out.static_entities.push(name);
    }
    Ok(out)
}

fn read_series(
    engine: &QueryEngine<rerun::dataframe::StorageEngine>,
    query: QueryExpression,
) -> Result<Series, String> {
    let mut handle = engine.query(query);
    let selected = handle.selected_contents().to_vec();
    // Columns are found by name: the timeline, the scalar and the text-log components.
    let scalars = rerun::Scalars::descriptor_scalars().component;
    let texts = rerun::TextLog::descriptor_text().component;
    let column =
        |want: &dyn Fn(&ColumnDescriptor) -> bool| selected.iter().position(|(_, d)| want(d));
    let time_idx = column(
        &|d| matches!(d, ColumnDescriptor::Time(t) if t.timeline_name().as_str() == TIMELINE),
    );
    let scalar_idx =
        column(&|d| matches!(d, ColumnDescriptor::Component(c) if c.component == scalars));
    let text_idx = column(&|d| matches!(d, ColumnDescriptor::Component(c) if c.component == texts));
    let mut series = Series::default();
    while let Some(row) = handle.next_row() {
        if let Some(i) = time_idx {
            let col = cast(&row[i], &DataType::Int64).map_err(|e| e.to_string())?;
            let col = col.as_primitive::<Int64Type>();
            for k in 0..col.len() {
                if col.is_valid(k) {
                    series.t_ns.push(col.value(k));
                }
            }
        }
        if let Some(i) = text_idx
            && let Some(list) = row[i].as_list_opt::<i32>()
        {
            for k in 0..list.len() {
                if list.is_valid(k) {
                    let v = cast(&list.value(k), &DataType::Utf8).map_err(|e| e.to_string())?;
                    let v = v.as_string::<i32>();
                    if !v.is_empty() {
                        series.texts.push(v.value(0).to_owned());
                    }
                }
            }
        }
        if let Some(i) = scalar_idx {
            let Some(list) = row[i].as_list_opt::<i32>() else {
                return Err(format!(
                    "expected a list column of scalars, got {}",
                    row[i].data_type()
                ));
            };
            for k in 0..list.len() {
                if list.is_valid(k) {
                    let v = cast(&list.value(k), &DataType::Float64).map_err(|e| e.to_string())?;
                    let v = v.as_primitive::<Float64Type>();
                    if !v.is_empty() {
                        series.values.push(v.value(0));
                    }
                }
            }
        }
    }
    Ok(series)
}

impl Recording {
    /// Recomputes the flight metrics from the recorded pose, reference, thrust and bound flags.
    /// `settle_time_s` overrides the one the recording holds.
    pub fn summary(&self, path: &Path, settle_time_s: Option<f64>) -> Result<Summary, FileError> {
        let mut cols = Vec::with_capacity(schema::METRIC_INPUTS.len());
        for name in schema::METRIC_INPUTS.map(|e| e.path) {
            let s = self.temporal.get(name).ok_or_else(|| {
                err(
                    path,
                    format!("the recording has no `{name}` (is it a pvtol-station flight?)"),
                )
            })?;
            cols.push(s);
        }
        let times = &cols[0].t_ns;
        for (name, s) in schema::METRIC_INPUTS.iter().map(|e| e.path).zip(&cols) {
            if s.t_ns != *times || s.values.len() != times.len() {
                return Err(err(
                    path,
                    format!(
                        "`{name}` has {} samples where `{}` has {}: the recording is incomplete",
                        s.values.len(),
                        schema::POSE_X.path,
                        times.len()
                    ),
                ));
            }
        }
        let settle = settle_time_s
            .or_else(|| {
                self.static_scalars
                    .get(schema::MISSION_SETTLE_TIME_S.path)
                    .copied()
            })
            .unwrap_or(5.0);
        let mut acc = MetricsAccumulator::new(settle);
        for (k, &t_ns) in times.iter().enumerate() {
            let v = |i: usize| cols[i].values[k];
            acc.add(MetricSample {
                t_ns,
                x: v(0),
                z: v(1),
                theta: v(2),
                x_d: v(3),
                z_d: v(4),
                u_n: v(5),
                thrust_bound: v(6) != 0.0,
                pitch_bound: v(7) != 0.0,
            });
        }
        Ok(acc.summary())
    }
}
