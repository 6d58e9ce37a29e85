//! The mission editor: set-point waypoints and an optional ellipse, edited in a list and on the XZ canvas,
//! with undo and redo, loaded from and saved to the mission TOML of the foundation. Validation is the
//! foundation's: the editor writes TOML and compiles it with [`Mission::from_source`].

use std::path::Path;

use crate::files::{FileError, Source};
use crate::mission::{Mission, MissionSpec, SegmentSpec};

/// One set-point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// x, m.
    pub x: f64,
    /// z, m.
    pub z: f64,
    /// y, m (a 3-D mission's; 0 in the XZ plane, and then not written).
    pub y: f64,
    /// Hold time, s.
    pub hold_s: f64,
}

/// An ellipse segment flown after the waypoints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EllipseEdit {
    /// Centre (x, z), m.
    pub center: (f64, f64),
    /// Semi-axes (x, z), m.
    pub semi_axes: (f64, f64),
    /// Period, s.
    pub period_s: f64,
    /// Phase, degrees.
    pub phase_deg: f64,
    /// Laps.
    pub laps: f64,
}

impl Default for EllipseEdit {
    fn default() -> Self {
        // The paper's Fig. 3 lap.
        Self {
            center: (0.0, 1.5),
            semi_axes: (3.0, 1.0),
            period_s: 120.0,
            phase_deg: 0.0,
            laps: 1.0,
        }
    }
}

/// What the editor edits.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MissionDraft {
    /// Name.
    pub name: String,
    /// Set-points, flown in order (step changes, or smooth moves of `transition_s`).
    pub waypoints: Vec<Waypoint>,
    /// Transition time to each set-point, s (0: a step).
    pub transition_s: f64,
    /// The ellipse, if any.
    pub ellipse: Option<EllipseEdit>,
    /// Settle time of the metrics, s.
    pub settle_time_s: f64,
    /// The file the draft was loaded from, kept so that saving edits it in place.
    pub source: Option<Box<Loaded>>,
}

/// A mission file as loaded into a draft: its text and the draft it gave. Saving edits that text in place
/// (with `toml_edit`), changing only the values the operator changed, so that comments, ordering, formatting
/// and everything the editor does not edit (take-off and landing, `[start]`, `[params]`, `[control]`, a
/// second ellipse, ...) survive the save.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    /// The file's text.
    pub text: String,
    /// The draft as loaded (without a source).
    pub draft: MissionDraft,
}

/// The part of a draft that a validation error concerns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DraftField {
    /// The mission as a whole (name, settle time, or no segment at all).
    Mission,
    /// The waypoint segment (its transition time).
    Waypoints,
    /// One waypoint, by index.
    Waypoint(usize),
    /// The ellipse segment.
    Ellipse,
}

impl MissionDraft {
    /// The draft as mission TOML.
    pub fn to_toml(&self) -> String {
        self.to_toml_with_fields().0
    }

    /// The draft as mission TOML, and for each of its lines the field of the draft it comes from.
    pub fn to_toml_with_fields(&self) -> (String, Vec<DraftField>) {
        let mut out = String::new();
        let mut fields = Vec::new();
        let mut put = |text: String, field: DraftField| {
            for line in text.lines() {
                out.push_str(line);
                out.push('\n');
                fields.push(field);
            }
        };
        // A TOML string, escaped as TOML escapes (a control character in the name stays one).
        let name = toml_edit::Value::from(self.name.as_str());
        put(format!("name = {name}"), DraftField::Mission);
        put(
            format!("settle_time_s = {}", self.settle_time_s),
            DraftField::Mission,
        );
        if !self.waypoints.is_empty() {
            put(
                "\n[[segment]]\nkind = \"waypoints\"".into(),
                DraftField::Waypoints,
            );
            put(
                format!("transition_s = {:?}", self.transition_s),
                DraftField::Waypoints,
            );
            put("points = [".into(), DraftField::Waypoints);
            for (i, w) in self.waypoints.iter().enumerate() {
                // y only where it is not the plane's 0: a planar draft's text is as before 3-D.
                let y = if w.y != 0.0 {
                    format!(" y = {:?},", w.y)
                } else {
                    String::new()
                };
                put(
                    format!(
                        "  {{ x = {:?},{y} z = {:?}, hold_s = {:?} }},",
                        w.x, w.z, w.hold_s
                    ),
                    DraftField::Waypoint(i),
                );
            }
            put("]".into(), DraftField::Waypoints);
        }
        if let Some(e) = &self.ellipse {
            put(
                "\n[[segment]]\nkind = \"ellipse\"".into(),
                DraftField::Ellipse,
            );
            put(
                format!(
                    "center = {{ x = {:?}, z = {:?} }}\nsemi_axes = {{ x = {:?}, z = {:?} }}\nperiod_s = {:?}\nphase_deg = {:?}\nlaps = {:?}",
                    e.center.0,
                    e.center.1,
                    e.semi_axes.0,
                    e.semi_axes.1,
                    e.period_s,
                    e.phase_deg,
                    e.laps
                ),
                DraftField::Ellipse,
            );
        }
        (out, fields)
    }

    /// Compiles the draft with the foundation's validation; an error comes with the field it concerns, so
    /// that the editor can show it there.
    pub fn validate(&self, path: &Path) -> Result<Mission, (DraftField, FileError)> {
        let (text, fields) = self.to_toml_with_fields();
        Mission::from_source(&Source::from_text(path, text)).map_err(|e| {
            let field = e
                .location
                .and_then(|(line, _)| fields.get(line.wrapping_sub(1)).copied())
                .unwrap_or(DraftField::Mission);
            (field, e)
        })?;
        // The draft's own fields hold; the mission is the loaded file as edited, with everything the editor
        // does not edit (`[params]`, `[control]`, `[drone]`, take-off and landing).
        self.compile(path).map_err(|e| (DraftField::Mission, e))
    }

    /// Compiles the draft with the foundation's validation (the loaded file as edited, where there is one);
    /// `path` names it in errors.
    pub fn compile(&self, path: &Path) -> Result<Mission, FileError> {
        let text = match &self.source {
            Some(_) => self.to_file_text().map_err(|e| FileError::whole(path, e))?,
            None => self.to_toml(),
        };
        Mission::from_source(&Source::from_text(path, text))
    }

    /// A draft from a mission file: its waypoints (and hover points) and its first ellipse. Take-off and
    /// landing segments are flown by the drone itself and are not part of the draft.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let src = crate::mission::source(path)?;
        // Validate the whole file first, so that a malformed file is reported as the foundation reports it.
        Mission::from_source(&src)?;
        let spec: MissionSpec = src.parse()?;
        let mut d = MissionDraft {
            name: spec.name.unwrap_or_default(),
            settle_time_s: spec.settle_time_s.unwrap_or(5.0),
            ..Default::default()
        };
        let mut at = spec.start.map(|p| (p.x, p.z)).unwrap_or((0.0, 0.0));
        let mut at_y = spec.start.and_then(|p| p.y).unwrap_or(0.0);
        for seg in spec.segment {
            match seg {
                SegmentSpec::Hover(h) => {
                    at = (h.x.unwrap_or(at.0), h.z.unwrap_or(at.1));
                    d.waypoints.push(Waypoint {
                        x: at.0,
                        z: at.1,
                        y: at_y,
                        hold_s: h.duration_s,
                    });
                }
                SegmentSpec::Waypoints(w) => {
                    d.transition_s = w.transition_s.unwrap_or(0.0);
                    for p in w.points {
                        at_y = p.y.unwrap_or(0.0);
                        d.waypoints.push(Waypoint {
                            x: p.x,
                            z: p.z,
                            y: at_y,
                            hold_s: p.hold_s,
                        });
                        at = (p.x, p.z);
                    }
                }
                SegmentSpec::Ellipse(e) if d.ellipse.is_none() => {
                    d.ellipse = Some(EllipseEdit {
                        center: (e.center.x, e.center.z),
                        semi_axes: (e.semi_axes.x, e.semi_axes.z),
                        period_s: e.period_s,
                        phase_deg: e.phase_deg.unwrap_or(0.0),
                        laps: e.laps.unwrap_or(1.0),
                    });
                }
                // A second ellipse, and an orbit, stay in the file as they are (saving edits the file in
                // place).
                SegmentSpec::Ellipse(_) | SegmentSpec::Orbit(_) => {}
                SegmentSpec::Takeoff(t) => {
                    // The drone climbs where it stands: what follows starts at the take-off altitude.
                    at.1 = t.altitude_m;
                }
                SegmentSpec::Land(_) => at.1 = 0.0,
            }
        }
        d.source = Some(Box::new(Loaded {
            text: src.text,
            draft: d.clone(),
        }));
        Ok(d)
    }

    /// The draft was saved as `text`: later saves edit that text.
    pub fn saved_as(&mut self, text: String) {
        let mut draft = self.clone();
        draft.source = None;
        self.source = Some(Box::new(Loaded { text, draft }));
    }

    /// What saving the draft writes: the loaded file edited in place (only the values that changed, comments
    /// and everything else kept), or for a draft not loaded from a file its own TOML.
    pub fn to_file_text(&self) -> Result<String, String> {
        let Some(loaded) = &self.source else {
            return Ok(self.to_toml());
        };
        let mut doc: toml_edit::DocumentMut = loaded
            .text
            .parse()
            .map_err(|e| format!("the loaded file no longer parses: {e}"))?;
        let old = &loaded.draft;
        if self.name != old.name {
            set_value(doc.as_table_mut(), "name", self.name.as_str().into());
        }
        set_number(
            doc.as_table_mut(),
            "settle_time_s",
            old.settle_time_s,
            self.settle_time_s,
        );
        let segments = doc
            .get_mut("segment")
            .and_then(|i| i.as_array_of_tables_mut())
            .ok_or("the loaded file has no [[segment]] array")?;
        self.edit_waypoints(old, segments);
        self.edit_ellipse(old, segments);
        Ok(doc.to_string())
    }

    /// The waypoint segments: values changed in place while the count is the same (the k-th set-point of
    /// the file takes the k-th of the draft); otherwise they are replaced by one `waypoints` segment where
    /// the first of them was.
    fn edit_waypoints(&self, old: &MissionDraft, segments: &mut toml_edit::ArrayOfTables) {
        let owned: Vec<usize> = (0..segments.len())
            .filter(|&i| {
                matches!(
                    kind_of(segments, i).as_str(),
                    "hover" | "hold" | "waypoints"
                )
            })
            .collect();
        if self.waypoints.len() == old.waypoints.len() {
            let mut k = 0;
            for &i in &owned {
                let Some(t) = segments.get_mut(i) else {
                    continue;
                };
                if kind_of_table(t) == "waypoints" {
                    set_number(t, "transition_s", old.transition_s, self.transition_s);
                    let Some(points) = t.get_mut("points").and_then(|p| p.as_array_mut()) else {
                        continue;
                    };
                    for p in points.iter_mut() {
                        if let (Some(p), Some(new), Some(was)) = (
                            p.as_inline_table_mut(),
                            self.waypoints.get(k),
                            old.waypoints.get(k),
                        ) {
                            set_number(p, "x", was.x, new.x);
                            set_number(p, "y", was.y, new.y);
                            set_number(p, "z", was.z, new.z);
                            set_number(p, "hold_s", was.hold_s, new.hold_s);
                        }
                        k += 1;
                    }
                } else if let (Some(new), Some(was)) = (self.waypoints.get(k), old.waypoints.get(k))
                {
                    set_number(t, "x", was.x, new.x);
                    set_number(t, "z", was.z, new.z);
                    set_number(t, "duration_s", was.hold_s, new.hold_s);
                    k += 1;
                }
            }
            return;
        }
        // Where the new segment goes: where the first waypoint segment was, else after any leading take-off.
        let at = owned.first().copied().unwrap_or_else(|| {
            (0..segments.len())
                .take_while(|&i| kind_of(segments, i) == "takeoff")
                .count()
        });
        let position = segments.get(at).and_then(|t| t.position());
        for &i in owned.iter().rev() {
            segments.remove(i);
        }
        if !self.waypoints.is_empty() {
            let mut t = toml_edit::Table::new();
            t.insert("kind", toml_edit::value("waypoints"));
            t.insert("transition_s", toml_edit::value(self.transition_s));
            let mut points = toml_edit::Array::new();
            for w in &self.waypoints {
                let mut p = toml_edit::InlineTable::new();
                p.insert("x", w.x.into());
                if w.y != 0.0 {
                    p.insert("y", w.y.into());
                }
                p.insert("z", w.z.into());
                p.insert("hold_s", w.hold_s.into());
                points.push(p);
            }
            t.insert("points", toml_edit::value(points));
            t.set_position(position);
            segments.insert(at.min(segments.len()), t);
        }
    }

    /// The first ellipse segment: changed values in place, removed, or added after the waypoints.
    fn edit_ellipse(&self, old: &MissionDraft, segments: &mut toml_edit::ArrayOfTables) {
        let at = (0..segments.len()).find(|&i| kind_of(segments, i) == "ellipse");
        match (at, &self.ellipse, &old.ellipse) {
            (Some(i), None, _) => {
                segments.remove(i);
            }
            (Some(i), Some(new), Some(was)) => {
                let Some(t) = segments.get_mut(i) else { return };
                for (key, n, w) in [
                    ("center", new.center, was.center),
                    ("semi_axes", new.semi_axes, was.semi_axes),
                ] {
                    if let Some(p) = t.get_mut(key).and_then(|p| p.as_inline_table_mut()) {
                        set_number(p, "x", w.0, n.0);
                        set_number(p, "z", w.1, n.1);
                    }
                }
                set_number(t, "period_s", was.period_s, new.period_s);
                set_number(t, "phase_deg", was.phase_deg, new.phase_deg);
                set_number(t, "laps", was.laps, new.laps);
            }
            (None, Some(new), _) | (Some(_), Some(new), None) => {
                // Parse the draft's own ellipse segment and place it before any trailing landing.
                let text = MissionDraft {
                    ellipse: Some(*new),
                    ..Default::default()
                }
                .to_toml();
                let Ok(doc) = text.parse::<toml_edit::DocumentMut>() else {
                    return;
                };
                let Some(t) = doc
                    .get("segment")
                    .and_then(|s| s.as_array_of_tables())
                    .and_then(|a| a.get(0))
                    .cloned()
                else {
                    return;
                };
                if let Some(i) = at {
                    segments.remove(i);
                }
                let tail = (0..segments.len())
                    .rev()
                    .take_while(|&i| kind_of(segments, i) == "land")
                    .count();
                let mut t = t;
                t.set_position(None);
                segments.insert(segments.len() - tail, t);
            }
            (None, None, _) => {}
        }
    }
}

fn kind_of_table(t: &toml_edit::Table) -> String {
    t.get("kind")
        .and_then(|k| k.as_str())
        .unwrap_or_default()
        .to_owned()
}

fn kind_of(segments: &toml_edit::ArrayOfTables, i: usize) -> String {
    segments.get(i).map(kind_of_table).unwrap_or_default()
}

/// Sets `key` to `value`, keeping the old value's surrounding whitespace and trailing comment.
fn set_value(t: &mut dyn toml_edit::TableLike, key: &str, value: toml_edit::Value) {
    let mut value = value;
    match t.get_mut(key) {
        Some(toml_edit::Item::Value(old)) => {
            *value.decor_mut() = old.decor().clone();
            *old = value;
        }
        _ => {
            t.insert(key, toml_edit::Item::Value(value));
        }
    }
}

/// Sets the number `key` to `new` where it differs from what was loaded (`was`); an unchanged value keeps
/// its text as written (`1` stays `1`, `2.50` stays `2.50`).
fn set_number(t: &mut dyn toml_edit::TableLike, key: &str, was: f64, new: f64) {
    let written = t
        .get(key)
        .and_then(|i| i.as_float().or(i.as_integer().map(|v| v as f64)));
    if new == was && (written.is_none() || written == Some(new)) {
        return;
    }
    if written == Some(new) {
        return;
    }
    set_value(t, key, new.into());
}

/// Replaces `draft` with the last of `from`, keeping the replaced one on `to`; false when `from` is empty.
fn step_history(
    from: &mut Vec<MissionDraft>,
    to: &mut Vec<MissionDraft>,
    draft: &mut MissionDraft,
) -> bool {
    match from.pop() {
        Some(d) => {
            to.push(std::mem::replace(draft, d));
            true
        }
        None => false,
    }
}

/// The draft with its undo history and selection.
#[derive(Debug, Clone, Default)]
pub struct Editor {
    /// The draft being edited.
    pub draft: MissionDraft,
    /// Selected waypoint.
    pub selected: Option<usize>,
    undo: Vec<MissionDraft>,
    redo: Vec<MissionDraft>,
}

impl Editor {
    /// An editor of `draft`.
    pub fn new(draft: MissionDraft) -> Self {
        Self {
            draft,
            ..Default::default()
        }
    }

    /// Records `before` as the state to undo to (for edits made in place by widgets).
    pub fn push_undo(&mut self, before: MissionDraft) {
        let current = std::mem::replace(&mut self.draft, before);
        self.checkpoint();
        self.draft = current;
    }

    /// Records the current draft before a change (call once per user action).
    pub fn checkpoint(&mut self) {
        self.undo.push(self.draft.clone());
        if self.undo.len() > 200 {
            self.undo.remove(0);
        }
        self.redo.clear();
    }

    /// Undoes the last change.
    pub fn undo(&mut self) -> bool {
        let moved = step_history(&mut self.undo, &mut self.redo, &mut self.draft);
        self.clamp_selection();
        moved
    }

    /// Redoes the last undone change.
    pub fn redo(&mut self) -> bool {
        let moved = step_history(&mut self.redo, &mut self.undo, &mut self.draft);
        self.clamp_selection();
        moved
    }

    /// Whether there is something to undo / redo.
    pub fn can_undo(&self) -> (bool, bool) {
        (!self.undo.is_empty(), !self.redo.is_empty())
    }

    fn clamp_selection(&mut self) {
        if self
            .selected
            .is_some_and(|i| i >= self.draft.waypoints.len())
        {
            self.selected = None;
        }
    }

    /// Adds a waypoint in the XZ plane (20 s hold) and selects it; its y is the last waypoint's (the XZ
    /// canvas shows no y).
    pub fn add(&mut self, x: f64, z: f64) {
        let y = self.draft.waypoints.last().map_or(0.0, |w| w.y);
        self.add_xyz(x, y, z);
    }

    /// Adds a waypoint at `(x, y, z)` (20 s hold) after the last one and selects it (one undo step).
    pub fn add_xyz(&mut self, x: f64, y: f64, z: f64) {
        self.checkpoint();
        self.draft.waypoints.push(Waypoint {
            x,
            z: z.max(0.0),
            y,
            hold_s: 20.0,
        });
        self.selected = Some(self.draft.waypoints.len() - 1);
    }

    /// Moves waypoint `i` in the XZ plane (no checkpoint: call [`Self::checkpoint`] when the drag starts).
    pub fn move_to(&mut self, i: usize, x: f64, z: f64) {
        if let Some(w) = self.draft.waypoints.get_mut(i) {
            w.x = x;
            w.z = z.max(0.0);
        }
    }

    /// Moves waypoint `i` in z only (the side view of a 3-D mission: x and y are the top view's).
    pub fn move_z(&mut self, i: usize, z: f64) {
        if let Some(w) = self.draft.waypoints.get_mut(i) {
            w.z = z.max(0.0);
        }
    }

    /// Moves waypoint `i` horizontally, to (x, y) (the top view; no checkpoint, as [`Self::move_to`]).
    pub fn move_xy(&mut self, i: usize, x: f64, y: f64) {
        if let Some(w) = self.draft.waypoints.get_mut(i) {
            w.x = x;
            w.y = y;
        }
    }

    /// Deletes waypoint `i`.
    pub fn delete(&mut self, i: usize) {
        if i < self.draft.waypoints.len() {
            self.checkpoint();
            self.draft.waypoints.remove(i);
            self.selected = None;
        }
    }

    /// Swaps waypoint `i` with the next one.
    pub fn move_down(&mut self, i: usize) {
        if i + 1 < self.draft.waypoints.len() {
            self.checkpoint();
            self.draft.waypoints.swap(i, i + 1);
            self.selected = Some(i + 1);
        }
    }

    /// Moves waypoint `i` one place earlier (it stays selected).
    pub fn move_up(&mut self, i: usize) {
        if i > 0 && i < self.draft.waypoints.len() {
            self.checkpoint();
            self.draft.waypoints.swap(i - 1, i);
            self.selected = Some(i - 1);
        }
    }
}
