//! Reading recordings back chunk by chunk through the Rerun SDK's decoder (one pass, no store), and recomputing a flight's metrics from
//! the recorded pose and reference: saved flights as headless regression tests.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rerun::external::arrow::array::{Array, AsArray};
use rerun::external::arrow::compute::cast;
use rerun::external::arrow::datatypes::{DataType, Float64Type};

mod framing;
mod video;

use video::video_rows;
pub use video::{VideoFacts, VideoSample, VideoTrack};

use crate::control::Gains;
use crate::files::{FileError, Source};
use crate::metrics::{MetricSample, MetricsAccumulator, Summary};
use crate::mission::Mission;
use crate::telemetry::digest::{self, Digest};
use crate::telemetry::info::{self, FlightInfo};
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
    /// The level of each text-log sample (`INFO`, `WARN`, `ERROR`, ...), where it has one.
    pub levels: Vec<String>,
    /// For a series on the link's timeline, the same sample's time on the mission's (`time`), ns, where it
    /// has one: an event of the mission is one row on both timelines.
    pub mission_t_ns: Vec<Option<i64>>,
}

/// What a recording holds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    /// Every entity with data on the `time` timeline.
    pub temporal: BTreeMap<String, Series>,
    /// Every entity with data on the link's timeline (`link_time`: flights through the link).
    pub link: BTreeMap<String, Series>,
    /// Static scalars (e.g. `mission/settle_time_s`).
    pub static_scalars: BTreeMap<String, f64>,
    /// Static texts (`mission/text`, `recording/info`, `mission/file`).
    pub static_texts: BTreeMap<String, String>,
    /// Entities with static data only.
    pub static_entities: Vec<String>,
    /// How the file is laid out (read before anything was unpacked).
    pub layout: FileLayout,
    /// The digest of what the file holds, as [`crate::telemetry::digest`] makes it (compared with the
    /// one written at its end, `recording/digest`, by [`read`]).
    pub digest: Digest,
    /// The camera streams (`camera/front`, ...), if the flight had video.
    pub video: BTreeMap<String, VideoTrack>,
}

fn err(path: &Path, msg: impl Into<String>) -> FileError {
    FileError::whole(path, msg)
}

/// Opens an `.rrd` file and reads the first recording in it, if it unpacks to at most
/// [`MAX_UNPACKED_BYTES`].
pub fn read(path: &Path) -> Result<Recording, FileError> {
    read_within(path, MAX_UNPACKED_BYTES)
}

/// [`read`] with a bound of its own on what the file may unpack to, bytes: a file declaring more is
/// refused before anything is unpacked.
pub fn read_within(path: &Path, max_unpacked_bytes: u64) -> Result<Recording, FileError> {
    match std::fs::metadata(path) {
        Err(_) => return Err(err(path, "no such recording")),
        Ok(m) if !m.is_file() => {
            return Err(err(
                path,
                "expected a regular file (a recording), found something else (a FIFO, a device or a directory)",
            ));
        }
        Ok(_) => {}
    }
    let l = layout(path)?;
    if l.unpacked_bytes > max_unpacked_bytes {
        return Err(err(
            path,
            format!(
                "the recording unpacks to {} MB ({} chunks in {} MB on disk): more than the {} MB \
                 this program reads (an hour on the emulated AR.Drone, the longest flight it makes, unpacks \
                 to about 470 MB)",
                crate::text::number(l.unpacked_bytes as f64 / 1e6),
                l.chunks,
                crate::text::number(l.bytes as f64 / 1e6),
                crate::text::number(max_unpacked_bytes as f64 / 1e6)
            ),
        ));
    }
    let rec = Recording {
        layout: l,
        ..read_chunks(path)?
    };
    rec.verify(path)?;
    Ok(rec)
}

impl Recording {
    /// Compares what the file holds with the digest written at its end (`recording/digest`): an error
    /// naming what changed if they differ, or if a recording that says it carries one and has its end
    /// lacks it. A recording cut off before its end, or written before digests, has nothing to compare.
    pub fn verify(&self, path: &Path) -> Result<(), FileError> {
        let Some(text) = self.static_texts.get(schema::RECORDING_DIGEST) else {
            let ended = self.static_texts.contains_key(schema::RECORDING_END);
            if ended && self.info(path).is_ok_and(|i| i.digested) {
                return Err(err(
                    path,
                    format!(
                        "changed after it was written: it has its end ({}) and its recording/info says it \
                         carries a digest, but {} is missing; its figures cannot be trusted",
                        schema::RECORDING_END,
                        schema::RECORDING_DIGEST
                    ),
                ));
            }
            return Ok(());
        };
        let written = Digest::from_toml(text)
            .map_err(|e| err(path, format!("{}: {e}", schema::RECORDING_DIGEST)))?;
        let mut found = self.digest.clone();
        for t in digest::TEXTS {
            if let Some(s) = self.static_texts.get(t) {
                found.add_text(t, s);
            }
        }
        let diff = written.differences(&found);
        if diff.is_empty() {
            return Ok(());
        }
        const SHOWN: usize = 6;
        let more = match diff.len().saturating_sub(SHOWN) {
            0 => String::new(),
            n => format!("; and {n} more"),
        };
        Err(err(
            path,
            format!(
                "changed after it was written: what it holds does not match the digest written at its end \
                 ({}): {}{more}; its figures cannot be trusted",
                schema::RECORDING_DIGEST,
                diff[..diff.len().min(SHOWN)].join("; ")
            ),
        ))
    }
}

/// The rows of one signal on one timeline, as the chunks give them, column by column (a flight has
/// millions of them), before they are put in order. Texts and levels are kept only for signals that
/// have them.
#[derive(Default)]
struct Rows {
    t_ns: Vec<i64>,
    row_id: Vec<rerun::log::RowId>,
    mission_t_ns: Vec<Option<i64>>,
    value: Vec<Option<f64>>,
    text: Option<Vec<Option<String>>>,
    level: Option<Vec<Option<String>>>,
}

impl Rows {
    /// Appends rows `keep` of a chunk: their times, row ids, mission times, and values, texts and levels
    /// by row (None where the source has none).
    #[allow(clippy::too_many_arguments)]
    fn extend(
        &mut self,
        keep: &[usize],
        t_ns: impl Fn(usize) -> i64,
        row_id: &[rerun::log::RowId],
        mission: Option<&[i64]>,
        value: Option<&[Option<f64>]>,
        text: Option<&[Option<String>]>,
        level: Option<&[Option<String>]>,
    ) {
        let before = self.t_ns.len();
        self.t_ns.extend(keep.iter().map(|&k| t_ns(k)));
        self.row_id.extend(keep.iter().map(|&k| row_id[k]));
        self.mission_t_ns
            .extend(keep.iter().map(|&k| mission.map(|m| m[k])));
        self.value
            .extend(keep.iter().map(|&k| value.and_then(|v| v[k])));
        for (into, from) in [(&mut self.text, text), (&mut self.level, level)] {
            if from.is_some() && into.is_none() {
                *into = Some(vec![None; before]);
            }
            if let Some(into) = into {
                into.extend(keep.iter().map(|&k| from.and_then(|f| f[k].clone())));
            }
        }
    }
}

/// The rows of every signal: per timeline (0 `time`, 1 `link_time`), and the static rows.
#[derive(Default)]
struct AllRows {
    timed: [BTreeMap<String, Rows>; 2],
    statics: BTreeMap<String, Rows>,
    /// The digest of every row of the tick stream, as met.
    digest: Digest,
    /// The camera streams: each one's samples as met.
    video: BTreeMap<String, VideoTrack>,
}

/// The file's bytes that frame whole messages ([`framing`]), for the SDK's decoder.
fn framed(path: &Path) -> Result<(std::io::Take<std::fs::File>, Option<u64>), FileError> {
    use std::io::{Read, Seek};
    let cannot = |e: std::io::Error| err(path, format!("cannot read: {e}"));
    let mut file = std::fs::File::open(path).map_err(|e| err(path, format!("cannot open: {e}")))?;
    let size = file.metadata().map_err(cannot)?.len();
    let n = framing::framed_len(&mut file, size).map_err(cannot)?;
    file.rewind().map_err(cannot)?;
    Ok((file.take(n), (n < size).then_some(n)))
}

/// Reads the file's first recording chunk by chunk, as it was written: no store, no query, one pass.
/// Within an entity and timeline, rows are put in time order and one row is kept per instant (the last
/// written, as a query of the store returns it).
fn read_chunks(path: &Path) -> Result<Recording, FileError> {
    use re_protos::common::v1alpha1::StoreKind;
    use re_protos::log_msg::v1alpha1::log_msg::Msg;
    use rerun::external::re_log_encoding::{DecoderTransport, ToApplication};
    use rerun::log::Chunk;
    let (file, _) = framed(path)?;
    let mut recording = None;
    let mut rows = AllRows::default();
    let unreadable =
        |e: &dyn std::fmt::Display| err(path, format!("not a readable Rerun recording: {e}"));
    // In the transport form, so that each chunk's Arrow frames are checked before Arrow reads them
    // ([`framing::check_arrow_msg`]): a damaged length there would make it allocate without bound.
    for (k, msg) in DecoderTransport::decode_lazy(std::io::BufReader::new(file)).enumerate() {
        let msg = msg.map_err(|e| unreadable(&e))?;
        let Msg::ArrowMsg(a) = msg else {
            continue;
        };
        let Some(store) = a.store_id.as_ref() else {
            continue;
        };
        if store.kind != StoreKind::Recording as i32
            || recording.get_or_insert_with(|| store.clone()) != store
        {
            continue;
        }
        framing::check_arrow_msg(&a).map_err(|e| unreadable(&format!("message {}: {e}", k + 1)))?;
        let arrow = a.to_application(()).map_err(|e| unreadable(&e))?;
        let chunk = Chunk::from_arrow_msg(&arrow).map_err(|e| unreadable(&e))?;
        add_chunk(&chunk, &mut rows).map_err(|m| {
            let entity = chunk.entity_path().to_string();
            err(path, format!("{}: {m}", entity.trim_start_matches('/')))
        })?;
    }
    if recording.is_none() {
        return Err(err(
            path,
            "the file holds no recording (only blueprints or nothing)",
        ));
    }
    let [time, link] = rows.timed;
    let mut out = Recording {
        digest: rows.digest,
        video: rows.video,
        temporal: time
            .into_iter()
            .map(|(k, r)| (k, series(r, false)))
            .collect(),
        link: link
            .into_iter()
            .map(|(k, r)| (k, series(r, true)))
            .collect(),
        ..Default::default()
    };
    for (name, r) in rows.statics {
        if out.temporal.contains_key(&name) || out.link.contains_key(&name) {
            continue;
        }
        let s = series(r, false);
        if let Some(&v) = s.values.last() {
            out.static_scalars.insert(name.clone(), v);
        }
        if let Some(t) = s.texts.last() {
            out.static_texts.insert(name.clone(), t.clone());
        }
        out.static_entities.push(name);
    }
    for (name, track) in &mut out.video {
        track.samples.sort_by_key(|s| s.0);
        if let Some(numbers) = out.link.get(&format!("{name}/frame_number")) {
            track.frame_numbers = numbers.values.iter().map(|v| *v as u32).collect();
        }
    }
    Ok(out)
}

/// The rows of one chunk, added to those of its entity.
fn add_chunk(chunk: &rerun::log::Chunk, rows: &mut AllRows) -> Result<(), String> {
    let name = chunk
        .entity_path()
        .to_string()
        .trim_start_matches('/')
        .to_owned();
    // Rerun's own entities (`__properties`: the recording's properties) are not the flight's.
    if name.starts_with("__") {
        return Ok(());
    }
    if name.starts_with("camera/") && !name.ends_with("/frame_number") {
        // A camera stream: its codec (static) or its samples.
        let track = rows.video.entry(name).or_default();
        if let Some(mut samples) = video_rows(chunk)? {
            track.samples.append(&mut samples);
        }
        return Ok(());
    }
    let components = chunk.components();
    // What the chunk holds, per signal: its values, texts and levels by row.
    type Source = (
        String,
        Option<Vec<Option<f64>>>,
        Option<Vec<Option<String>>>,
        Option<Vec<Option<String>>>,
    );
    let stream = schema::STREAMS.contains(&name.as_str());
    let ticks = name == schema::TICKS;
    let sources: Vec<Source> = if stream {
        // A stream entity (layout 3): each component is a signal, `pose:x` for `pose/x`.
        let mut v = Vec::with_capacity(components.0.len());
        // Where one stream stops and another begins, the writer clears the one that stops (a break in its
        // plots): no signal.
        let clear = rerun::Clear::descriptor_is_recursive().component;
        for (id, col) in components.0.iter().filter(|(id, _)| **id != clear) {
            let values = first_f64(&col.list_array).map_err(|e| format!("{}: {e}", id.as_str()))?;
            v.push((
                crate::telemetry::columns::signal_of(id.as_str()),
                Some(values),
                None,
                None,
            ));
        }
        v
    } else {
        let scalars = rerun::Scalars::descriptor_scalars().component;
        let texts = [
            rerun::TextLog::descriptor_text().component,
            rerun::TextDocument::descriptor_text().component,
        ];
        let levels = rerun::TextLog::descriptor_level().component;
        let column = |c| components.0.get(&c).map(|col| &col.list_array);
        let values = column(scalars).map(first_f64).transpose()?;
        let text = texts
            .into_iter()
            .find_map(column)
            .map(first_str)
            .transpose()?;
        let level = column(levels).map(first_str).transpose()?;
        vec![(name, values, text, level)]
    };
    let n = chunk.num_rows();
    let row_ids = chunk.row_ids_slice();
    let timelines = chunk.timelines();
    let time =
        |t: &'static str| timelines.get(&rerun::external::re_log_types::TimelineName::from(t));
    let mission = time(TIMELINE).map(|c| c.times_raw());
    if ticks && !chunk.is_static() {
        for (signal, values, _, _) in &sources {
            let lane = rows.digest.lane(signal);
            for (k, v) in values.iter().flatten().enumerate() {
                if let (Some(v), Some(t)) = (v, mission) {
                    lane.add(t[k], *v);
                }
            }
        }
    }
    for (signal, values, text, level) in sources {
        // A stream's row without a value is no sample of that signal.
        let keep: Vec<usize> = (0..n)
            .filter(|&k| !stream || values.as_ref().is_some_and(|v| v[k].is_some()))
            .collect();
        let (values, text, level) = (values.as_deref(), text.as_deref(), level.as_deref());
        if chunk.is_static() {
            let out = rows.statics.entry(signal).or_default();
            out.extend(&keep, |_| 0, row_ids, None, values, text, level);
            continue;
        }
        for (i, timeline) in [TIMELINE, schema::LINK_TIMELINE].into_iter().enumerate() {
            let Some(col) = time(timeline) else { continue };
            let linked = (i == 1).then_some(mission).flatten();
            let t = col.times_raw();
            let out = rows.timed[i].entry(signal.clone()).or_default();
            out.extend(&keep, |k| t[k], row_ids, linked, values, text, level);
        }
    }
    Ok(())
}

/// A signal's rows as a series: in time order, one per instant (the last written).
fn series(rows: Rows, linked: bool) -> Series {
    let key = |k: usize| (rows.t_ns[k], rows.row_id[k]);
    let mut order: Vec<usize> = (0..rows.t_ns.len()).collect();
    // Chunks come in the order they were written: usually sorted already, which the sort sees at once.
    order.sort_by_key(|&k| key(k));
    let mut s = Series::default();
    for (j, &k) in order.iter().enumerate() {
        if order
            .get(j + 1)
            .is_some_and(|&next| rows.t_ns[next] == rows.t_ns[k])
        {
            continue;
        }
        s.t_ns.push(rows.t_ns[k]);
        if linked {
            s.mission_t_ns.push(rows.mission_t_ns[k]);
        }
        s.values.extend(rows.value[k]);
        if let Some(t) = &rows.text {
            s.texts.extend(t[k].clone());
        }
        if let Some(l) = &rows.level {
            s.levels.extend(l[k].clone());
        }
    }
    s
}

/// Where the first value of each row of a list column is in its values (None where the row is null or
/// empty).
fn first_indices(
    list: &rerun::external::arrow::array::ListArray,
) -> impl Iterator<Item = Option<usize>> {
    let offsets = list.value_offsets();
    (0..list.len()).map(move |k| {
        let (start, end) = (offsets[k] as usize, offsets[k + 1] as usize);
        (list.is_valid(k) && end > start).then_some(start)
    })
}

/// The first f64 of each row of a list column (None where the row is null or empty).
fn first_f64(list: &rerun::external::arrow::array::ListArray) -> Result<Vec<Option<f64>>, String> {
    let values = cast(list.values(), &DataType::Float64).map_err(|e| e.to_string())?;
    let values = values.as_primitive::<Float64Type>();
    Ok(first_indices(list)
        .map(|i| i.map(|i| values.value(i)))
        .collect())
}

/// The first string of each row of a list column (None where the row is null or empty).
fn first_str(
    list: &rerun::external::arrow::array::ListArray,
) -> Result<Vec<Option<String>>, String> {
    let values = cast(list.values(), &DataType::Utf8).map_err(|e| e.to_string())?;
    let values = values.as_string::<i32>();
    Ok(first_indices(list)
        .map(|i| i.map(|i| values.value(i).to_owned()))
        .collect())
}

/// The most a recording may unpack to, bytes (4 GiB): what a reader lets a file make it allocate. A
/// flight of the longest mission accepted ([`Mission::MAX_DURATION_S`]) on the emulated AR.Drone unpacks
/// to about 470 MB (the 125 s ellipse: 16.2 MB; 1.6 GB in layout 2).
pub const MAX_UNPACKED_BYTES: u64 = 4 << 30;

/// How the file is laid out as written: the data chunks it holds, its size and what they unpack to (before
/// a store or viewer compacts anything). Few large chunks are what the stock viewer plays whole.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FileLayout {
    /// Arrow messages (one chunk each).
    pub chunks: usize,
    /// Bytes on disk.
    pub bytes: u64,
    /// Bytes the chunks unpack to, as their headers declare (what reading them allocates).
    pub unpacked_bytes: u64,
    /// Where the whole messages end, if before the end of the file: a message there declares more bytes
    /// than follow it (the file was cut there, or its length is damaged), and nothing from it on is read.
    pub framed_bytes: Option<u64>,
}

/// Reads the layout of an `.rrd` file message by message, in its transport form: nothing is unpacked, so
/// a file cannot make this allocate more than its largest message.
pub fn layout(path: &Path) -> Result<FileLayout, FileError> {
    use re_protos::log_msg::v1alpha1::log_msg::Msg;
    use rerun::external::re_log_encoding::DecoderTransport;
    let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    let (file, framed_bytes) = framed(path)?;
    let mut out = FileLayout {
        chunks: 0,
        bytes,
        unpacked_bytes: 0,
        framed_bytes,
    };
    for msg in DecoderTransport::decode_lazy(std::io::BufReader::new(file)) {
        let msg = msg.map_err(|e| err(path, format!("not a readable Rerun recording: {e}")))?;
        if let Msg::ArrowMsg(a) = msg {
            out.chunks += 1;
            // An uncompressed payload declares no size of its own.
            let unpacked = a.uncompressed_size.max(a.payload.len() as u64);
            out.unpacked_bytes = out.unpacked_bytes.saturating_add(unpacked);
        }
    }
    Ok(out)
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
                    match self.layout.framed_bytes {
                        Some(n) => format!(
                            "the recording has no `{name}`: its messages end at byte {n} of {} (a message \
                             there declares more bytes than follow it: the file is cut or damaged there)",
                            self.layout.bytes
                        ),
                        None => format!("the recording has no `{name}` (is it a pvtol-station flight?)"),
                    },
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
        // The power, where recorded on the same ticks (recordings before the power model have none).
        let power = self
            .temporal
            .get(schema::ENERGY_POWER_W.path)
            .filter(|s| s.t_ns == *times)
            .map(|s| &s.values);
        // Recordings before the set-point scores carry no radius: the waypoints' default.
        let radius = self
            .static_scalars
            .get(schema::MISSION_ACCEPTANCE_RADIUS_M.path)
            .copied()
            .unwrap_or(crate::metrics::SetPoints::DEFAULT_RADIUS_M);
        let mut acc = MetricsAccumulator::new(settle).with_acceptance_radius(radius);
        // A 3-D mission's metrics (its y, the switching scores), as the flight computed them.
        if let (Ok(m), Ok(info)) = (self.mission(path), self.info(path))
            && m.switching.is_some()
        {
            acc = acc.spatial(true, crate::metrics::lambda0_for(&m, &info.gains));
        }
        // The 3-D signals where recorded on the same ticks (planar recordings before 3-D have none: 0).
        let same = |e: schema::Entity| {
            self.temporal
                .get(e.path)
                .filter(|s| s.t_ns == *times)
                .map(|s| &s.values)
        };
        let (y, y_d, align, leg, e_lat, epsi, w) = (
            same(schema::POSE_Y),
            same(schema::REFERENCE_Y),
            same(schema::GUIDANCE_ALIGN),
            same(schema::GUIDANCE_LEG),
            same(schema::GUIDANCE_E_LAT),
            same(schema::GUIDANCE_EPSI),
            same(schema::LYAPUNOV_W),
        );
        for (k, &t_ns) in times.iter().enumerate() {
            let v = |i: usize| cols[i].values[k];
            let at = |c: Option<&Vec<f64>>| c.and_then(|c| c.get(k)).copied().unwrap_or(0.0);
            acc.add(MetricSample {
                y: at(y),
                y_d: at(y_d),
                switch: crate::metrics::SwitchSample {
                    t_ns,
                    align: at(align) != 0.0,
                    leg: at(leg) as u32,
                    e_lat: at(e_lat),
                    epsi: at(epsi),
                    w: at(w),
                },
                t_ns,
                x: v(0),
                z: v(1),
                theta: v(2),
                x_d: v(3),
                z_d: v(4),
                u_n: v(5),
                thrust_bound: v(6) != 0.0,
                pitch_bound: v(7) != 0.0,
                power_w: power.and_then(|p| p.get(k)).copied().unwrap_or(f64::NAN),
            });
        }
        Ok(acc.summary())
    }
}

/// A recorded event: when (the mission's time if it had started, else none), the link's time where
/// recorded, its level and text.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedEvent {
    /// Mission time, s, if the mission clock ran.
    pub t_s: Option<f64>,
    /// The link's time, s, for flights through the link.
    pub link_s: Option<f64>,
    /// `INFO`, `WARN`, `ERROR`.
    pub level: String,
    /// What happened.
    pub text: String,
}

impl Recording {
    /// What the recording says about its flight (`recording/info`); a recording without it, or of another
    /// layout, is an error that says so.
    pub fn info(&self, path: &Path) -> Result<FlightInfo, FileError> {
        let text = self.static_texts.get(schema::RECORDING_INFO).ok_or_else(|| {
            err(
                path,
                format!(
                    "the recording has no `{}`: it was written by a pvtol-station older than recording layout {} \
                     (or by another program), so it does not say how it was flown",
                    schema::RECORDING_INFO,
                    info::LAYOUT
                ),
            )
        })?;
        FlightInfo::from_toml(text).map_err(|m| err(path, m))
    }

    /// The mission the recording carries (`mission/text`), compiled as when it was flown. A gains file the
    /// mission names is not needed: the recording carries the gains.
    pub fn mission(&self, path: &Path) -> Result<Mission, FileError> {
        let info = self.info(path)?;
        let text = self.static_texts.get(schema::MISSION_TEXT).ok_or_else(|| {
            err(
                path,
                format!(
                    "the recording has no `{}`: it does not carry its mission",
                    schema::MISSION_TEXT
                ),
            )
        })?;
        let mut doc: toml_edit::DocumentMut = text
            .parse()
            .map_err(|e| err(path, format!("{}: {e}", schema::MISSION_TEXT)))?;
        doc.remove("gains");
        let name = format!("{} ({}, as recorded)", info.mission_path, path.display());
        let mut m = Mission::from_source(&Source::from_text(name, doc.to_string()))?;
        m.path = PathBuf::from(&info.mission_path);
        m.source = text.clone();
        // The law flown (`fly --law` may have chosen another than the file's).
        m.control.law = info.control.law;
        Ok(m)
    }

    /// The gain changes after the start, from `gains/*` on the mission's timeline: (time, s; gains).
    pub fn gain_changes(&self, start: &Gains) -> Vec<(f64, Gains)> {
        let key = schema::gain("z", 1);
        let Some(times) = self.temporal.get(&key).map(|s| s.t_ns.clone()) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for (k, &t_ns) in times.iter().enumerate() {
            if t_ns <= 0 {
                continue;
            }
            let mut g = *start;
            for (l, i, _) in start.iter() {
                if let Some(v) = self
                    .temporal
                    .get(&schema::gain(l, i))
                    .and_then(|s| s.values.get(k))
                    && let Some(slot) = g.loop_gains_mut(l).and_then(|lg| lg.get_mut(i))
                {
                    *slot = *v;
                }
            }
            out.push((t_ns as f64 * 1e-9, g));
        }
        out
    }

    /// Every event, in the order of the link's time (or of the mission's, for flights without a link).
    pub fn events(&self) -> Vec<RecordedEvent> {
        let on = |m: &BTreeMap<String, Series>| m.get(schema::EVENTS).cloned().unwrap_or_default();
        let (time, link) = (on(&self.temporal), on(&self.link));
        let level = |s: &Series, k: usize| s.levels.get(k).cloned().unwrap_or_default();
        if link.texts.is_empty() {
            return (0..time.texts.len())
                .map(|k| RecordedEvent {
                    t_s: time.t_ns.get(k).map(|t| *t as f64 * 1e-9),
                    link_s: None,
                    level: level(&time, k),
                    text: time.texts[k].clone(),
                })
                .collect();
        }
        // An event of the mission is one row on both timelines: its mission time is the row's.
        (0..link.texts.len())
            .map(|k| RecordedEvent {
                t_s: link
                    .mission_t_ns
                    .get(k)
                    .copied()
                    .flatten()
                    .map(|t| t as f64 * 1e-9),
                link_s: link.t_ns.get(k).map(|t| *t as f64 * 1e-9),
                level: level(&link, k),
                text: link.texts[k].clone(),
            })
            .collect()
    }

    /// Whether the mission's clock never ran (no control tick was recorded), and why: the last error-level
    /// event, or what the recording ends with.
    pub fn never_started(&self) -> Option<String> {
        if self.temporal.contains_key(schema::POSE_X.path) {
            return None;
        }
        let events = self.events();
        let reason = events
            .iter()
            .rev()
            .find(|e| e.level == "ERROR")
            .or(events.last())
            .map(|e| e.text.clone())
            .unwrap_or_else(|| "the recording holds no event".into());
        Some(reason)
    }
}
