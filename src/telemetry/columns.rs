//! Scalars buffered tick by tick and sent to Rerun as columns, the per-tick scalars of every flight, and the
//! time stamps of a row on one or both timelines.

use rerun::RecordingStream;

use super::TIMELINE;
use super::digest::Lane;
use super::schema::{self, Entity};
use crate::model;
use crate::record::TickRecord;

/// Extractor of one scalar of a tick.
pub type ScalarFn = fn(&TickRecord) -> f64;

fn flag(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// Every per-tick scalar entity of a planar flight and how it is read from a tick.
pub const SCALARS: &[(Entity, ScalarFn)] = &[
    (schema::POSE_X, |r| r.state[model::X]),
    (schema::POSE_Z, |r| r.state[model::Z]),
    (schema::POSE_THETA, |r| r.state[model::THETA]),
    (schema::REFERENCE_X, |r| r.reference.x),
    (schema::REFERENCE_Z, |r| r.reference.z),
    (schema::REFERENCE_THETA, |r| r.control.theta_d),
    (schema::REFERENCE_THETA_EQ18, |r| r.control.theta_d_raw),
    (schema::ENERGY_POWER_W, |r| r.power_w),
    (schema::CONTROL_ETA_Z, |r| r.control.eta_z),
    (schema::CONTROL_ETA_X, |r| r.control.eta_x),
    (schema::CONTROL_ETA_THETA, |r| r.control.eta_theta),
    (schema::FORCES_U, |r| r.control.u_n),
    (schema::FORCES_TAU_THETA, |r| r.control.tau_theta_nm),
    (schema::FORCES_F[0], |r| r.rotors.0[0]),
    (schema::FORCES_F[1], |r| r.rotors.0[1]),
    (schema::FORCES_F[2], |r| r.rotors.0[2]),
    (schema::FORCES_F[3], |r| r.rotors.0[3]),
    (schema::LYAPUNOV_V_Z, |r| r.lyapunov.v_z),
    (schema::LYAPUNOV_V_THETA, |r| r.lyapunov.v_theta),
    (schema::LYAPUNOV_V_Z_DOT, |r| r.lyapunov.v_z_dot),
    (schema::LYAPUNOV_V_THETA_DOT, |r| r.lyapunov.v_theta_dot),
    (schema::LYAPUNOV_V_X, |r| r.lyapunov.v_x),
    (schema::BOUNDS_THRUST, |r| {
        flag(r.control.thrust_bound_active)
    }),
    (schema::BOUNDS_PITCH, |r| flag(r.control.pitch_bound_active)),
    (schema::BOUNDS_ROTOR, |r| flag(r.rotor_bound_active)),
];

/// The per-tick scalars a 3-D flight adds (y, heading and roll, the supervisor, the 3-D loops and the
/// switching certificate's W), recorded for 3-D missions and for every flight through the link (whose y and
/// psi are measured); a planar flight on the ideal model has them all zero and leaves them out.
pub const SPATIAL_SCALARS: &[(Entity, ScalarFn)] = &[
    (schema::POSE_Y, |r| r.lateral[model::Y]),
    (schema::POSE_PSI, |r| r.lateral[model::PSI]),
    (schema::POSE_PHI, |r| r.lateral[model::PHI]),
    (schema::REFERENCE_Y, |r| r.reference.y),
    (schema::REFERENCE_PSI, |r| {
        crate::model::wrap_pi(r.reference.psi)
    }),
    (schema::REFERENCE_PHI, |r| r.lateral_control.phi_d),
    (schema::GUIDANCE_ALIGN, |r| {
        flag(r.mode == crate::guidance::Mode::Align)
    }),
    (schema::GUIDANCE_LEG, |r| r.leg as f64),
    (schema::GUIDANCE_E_LAT, |r| r.lateral_control.e_lat),
    (schema::GUIDANCE_EPSI, |r| r.lateral_control.epsi),
    (schema::LYAPUNOV_V_Y, |r| r.lyapunov.v_y),
    (schema::LYAPUNOV_V_PSI, |r| r.lyapunov.v_psi),
    (schema::LYAPUNOV_V_PHI, |r| r.lyapunov.v_phi),
    (schema::LYAPUNOV_W, |r| r.lyapunov.w()),
    (schema::FORCES_TAU_PHI, |r| r.lateral_control.tau_phi_nm),
    (schema::FORCES_TAU_PSI, |r| r.lateral_control.tau_psi_nm),
    (schema::CONTROL_ETA_Y, |r| r.lateral_control.eta_y),
    (schema::CONTROL_ETA_PSI, |r| r.lateral_control.eta_psi),
];

/// The component that holds signal `path` in a stream entity ([`schema::STREAMS`]): `pose/x` -> `pose:x`.
pub fn component_of(path: &str) -> String {
    path.replacen('/', ":", 1)
}

/// The signal a stream entity's component holds: `pose:x` -> `pose/x` (the inverse of [`component_of`]).
pub fn signal_of(component: &str) -> String {
    component.replacen(':', "/", 1)
}

/// One f64 per row as a component column of a stream entity.
fn component_column(
    name: &str,
    values: Vec<f64>,
) -> Result<rerun::SerializedComponentColumn, String> {
    use rerun::external::arrow::array::{ArrayRef, Float64Array, ListArray};
    use rerun::external::arrow::buffer::OffsetBuffer;
    use rerun::external::arrow::datatypes::{DataType, Field};
    let n = values.len();
    let values: ArrayRef = std::sync::Arc::new(Float64Array::from(values));
    let field = std::sync::Arc::new(Field::new_list_field(DataType::Float64, false));
    let list = ListArray::try_new(
        field,
        OffsetBuffer::from_lengths(std::iter::repeat_n(1, n)),
        values,
        None,
    )
    .map_err(|e| e.to_string())?;
    let component = rerun::ComponentIdentifier::try_new(component_of(name))
        .map_err(|e| format!("{name}: {e}"))?;
    Ok(rerun::SerializedComponentColumn {
        list_array: list,
        descriptor: rerun::ComponentDescriptor::partial(component),
    })
}

/// Buffered rows taken out: their times, their link times and a component column per signal.
pub(super) type TakenRows = (Vec<i64>, Vec<i64>, Vec<rerun::SerializedComponentColumn>);

/// Scalars buffered tick by tick and sent to Rerun as columns. Into a stream entity ([`Self::into_stream`],
/// what flights do), every signal is a component of one chunk per flush, sharing its row ids and time
/// columns: a sample costs its 8 bytes and its offset. Otherwise one chunk per entity per flush (logging
/// row by row costs about a hundred times more).
#[derive(Debug, Clone, Default)]
pub struct ScalarColumns {
    pub(super) names: Vec<&'static str>,
    /// The stream entity the columns go to as components, if any ([`schema::STREAMS`]).
    pub(super) stream: Option<&'static str>,
    /// The timeline of `times_ns` ([`TIMELINE`] unless set).
    pub(super) timeline: Option<&'static str>,
    times_ns: Vec<i64>,
    /// The link's time of each row, where rows are on both timelines.
    link_ns: Vec<i64>,
    values: Vec<Vec<f64>>,
    /// Each signal's digest of the rows pushed so far ([`Self::digested`]).
    lanes: Option<Vec<Lane>>,
}

impl ScalarColumns {
    /// Columns for these entities, on the `time` timeline.
    pub fn new(names: impl IntoIterator<Item = &'static str>) -> Self {
        let names: Vec<_> = names.into_iter().collect();
        Self {
            values: vec![Vec::new(); names.len()],
            names,
            stream: None,
            timeline: None,
            times_ns: Vec::new(),
            link_ns: Vec::new(),
            lanes: None,
        }
    }

    /// The same columns, each row also digested as it is pushed ([`super::digest`]).
    pub fn digested(mut self) -> Self {
        self.lanes = Some(vec![Lane::default(); self.names.len()]);
        self
    }

    /// The digest of every signal's rows pushed since the last call (none unless [`Self::digested`]).
    pub fn take_lanes(&mut self) -> Vec<(&'static str, Lane)> {
        match &mut self.lanes {
            Some(lanes) => self
                .names
                .iter()
                .zip(lanes.iter_mut())
                .map(|(n, l)| (*n, std::mem::take(l)))
                .collect(),
            None => Vec::new(),
        }
    }

    /// The same columns sent as components of stream entity `entity` (one chunk per flush).
    pub fn into_stream(mut self, entity: &'static str) -> Self {
        self.stream = Some(entity);
        self
    }

    /// Takes the buffered rows: their times, their link times (where every row has one) and a component
    /// column per signal.
    pub(super) fn take_components(&mut self) -> Result<TakenRows, String> {
        let times = std::mem::take(&mut self.times_ns);
        let link = std::mem::take(&mut self.link_ns);
        let cols = self
            .names
            .iter()
            .zip(&mut self.values)
            .map(|(name, col)| component_column(name, std::mem::take(col)))
            .collect::<Result<_, _>>()?;
        Ok((times, link, cols))
    }

    /// Columns for these entities on another timeline.
    pub fn on(timeline: &'static str, names: impl IntoIterator<Item = &'static str>) -> Self {
        Self {
            timeline: Some(timeline),
            ..Self::new(names)
        }
    }

    /// One row at `t_ns` that is also at the link's time `link_ns` (on [`schema::LINK_TIMELINE`]).
    pub fn push_linked(&mut self, t_ns: i64, link_ns: i64, values: impl IntoIterator<Item = f64>) {
        self.link_ns.push(link_ns);
        self.push(t_ns, values);
    }

    /// The entities, in the order [`Self::push`] takes their values.
    pub fn names(&self) -> &[&'static str] {
        &self.names
    }

    /// Rows buffered.
    pub fn len(&self) -> usize {
        self.times_ns.len()
    }

    /// Whether nothing is buffered.
    pub fn is_empty(&self) -> bool {
        self.times_ns.is_empty()
    }

    /// One row at `t_ns`: a value per entity, in order (missing ones are NaN, extra ones ignored).
    pub fn push(&mut self, t_ns: i64, values: impl IntoIterator<Item = f64>) {
        self.times_ns.push(t_ns);
        let mut values = values.into_iter();
        for (k, col) in self.values.iter_mut().enumerate() {
            let v = values.next().unwrap_or(f64::NAN);
            col.push(v);
            if let Some(lanes) = &mut self.lanes {
                lanes[k].add(t_ns, v);
            }
        }
    }

    /// Sends the buffered rows to `rec` and empties the buffer; the last error, if any.
    pub fn flush(&mut self, rec: &RecordingStream) -> Result<(), String> {
        if self.times_ns.is_empty() {
            return Ok(());
        }
        let timeline = self.timeline.unwrap_or(TIMELINE);
        if let Some(entity) = self.stream {
            let (times, link, cols) = self.take_components()?;
            return rec
                .send_columns(entity, time_columns(timeline, &times, &link), cols)
                .map_err(|e| e.to_string());
        }
        let times = std::mem::take(&mut self.times_ns);
        let link = std::mem::take(&mut self.link_ns);
        let mut result = Ok(());
        for (name, col) in self.names.iter().zip(&mut self.values) {
            let values = std::mem::take(col);
            let r = rerun::Scalars::new(values)
                .columns_of_unit_batches()
                .map_err(|e| e.to_string())
                .and_then(|cols| {
                    rec.send_columns(*name, time_columns(timeline, &times, &link), cols)
                        .map_err(|e| e.to_string())
                });
            if r.is_err() {
                result = r;
            }
        }
        result
    }
}

/// The time columns of rows at `times` on `timeline`, and at `link` on the link's timeline where every row
/// has one.
pub(crate) fn time_columns(
    timeline: &'static str,
    times: &[i64],
    link: &[i64],
) -> Vec<rerun::TimeColumn> {
    let mut cols = vec![rerun::TimeColumn::new_duration_nanos(
        timeline,
        times.iter().copied(),
    )];
    if !link.is_empty() && link.len() == times.len() {
        cols.push(rerun::TimeColumn::new_duration_nanos(
            schema::LINK_TIMELINE,
            link.iter().copied(),
        ));
    }
    cols
}

/// When something is recorded: on the mission's `time`, on the link's `link_time`, or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stamp {
    /// Mission time, ns (the window: its session clock).
    pub time_ns: Option<i64>,
    /// The link's time since the flight began, ns.
    pub link_ns: Option<i64>,
}

impl Stamp {
    /// On the `time` timeline only.
    pub fn time(t_ns: i64) -> Self {
        Self {
            time_ns: Some(t_ns),
            link_ns: None,
        }
    }

    /// On the link's timeline only.
    pub fn link(now: std::time::Duration) -> Self {
        Self {
            time_ns: None,
            link_ns: Some(now.as_nanos() as i64),
        }
    }
}

/// How scalar `e` is read from a tick, if it is one of [`SCALARS`] or [`SPATIAL_SCALARS`].
pub fn scalar_fn(e: &Entity) -> Option<ScalarFn> {
    SCALARS
        .iter()
        .chain(SPATIAL_SCALARS)
        .find(|(s, _)| s == e)
        .map(|(_, f)| *f)
}
