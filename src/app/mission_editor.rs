//! The mission editor: set-point waypoints and an optional ellipse, edited in a list and on the XZ canvas,
//! with undo and redo, loaded from and saved to the mission TOML of the foundation. Validation is the
//! foundation's: the editor writes TOML and compiles it with [`Mission::from_source`].

use std::path::{Path, PathBuf};

use crate::files::{FileError, Source};
use crate::mission::{Mission, MissionSpec, SegmentSpec};

/// One set-point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// x, m.
    pub x: f64,
    /// z, m.
    pub z: f64,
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
    /// What the file it was loaded from holds that the draft does not edit (and a save would drop).
    pub omitted: Vec<String>,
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
        put(format!("name = {:?}", self.name), DraftField::Mission);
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
                put(
                    format!(
                        "  {{ x = {:?}, z = {:?}, hold_s = {:?} }},",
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
        })
    }

    /// Compiles the draft with the foundation's validation; `path` names it in errors.
    pub fn compile(&self, path: &Path) -> Result<Mission, FileError> {
        Mission::from_source(&Source::from_text(path, self.to_toml()))
    }

    /// A draft from a mission file: its waypoints (and hover points) and its first ellipse. Take-off and
    /// landing segments are flown by the drone itself and are not part of the draft.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let src = Source::read(path)?;
        // Validate the whole file first, so that a malformed file is reported as the foundation reports it.
        Mission::from_source(&src)?;
        let spec: MissionSpec = src.parse()?;
        let mut d = MissionDraft {
            name: spec.name.unwrap_or_default(),
            settle_time_s: spec.settle_time_s.unwrap_or(5.0),
            ..Default::default()
        };
        let mut omitted = Vec::new();
        for (present, what) in [
            (spec.description.is_some(), "description"),
            (spec.gains.is_some(), "gains file"),
            (spec.start.is_some(), "[start]"),
            (spec.params.is_some(), "[params]"),
            (spec.control.is_some(), "[control]"),
        ] {
            if present {
                omitted.push(what.to_owned());
            }
        }
        let mut at = spec.start.map(|p| (p.x, p.z)).unwrap_or((0.0, 0.0));
        let mut waypoint_segments = 0;
        for (i, seg) in spec.segment.into_iter().enumerate() {
            let n = i + 1;
            if d.ellipse.is_some() && !matches!(seg, SegmentSpec::Takeoff(_) | SegmentSpec::Land(_))
            {
                omitted.push(format!(
                    "segment {n} after the ellipse (the editor flies the ellipse last)"
                ));
            }
            match seg {
                SegmentSpec::Hover(h) => {
                    at = (h.x.unwrap_or(at.0), h.z.unwrap_or(at.1));
                    d.waypoints.push(Waypoint {
                        x: at.0,
                        z: at.1,
                        hold_s: h.duration_s,
                    });
                }
                SegmentSpec::Waypoints(w) => {
                    waypoint_segments += 1;
                    if waypoint_segments > 1 && w.transition_s.unwrap_or(0.0) != d.transition_s {
                        omitted.push(format!("segment {n}'s own transition_s"));
                    }
                    d.transition_s = w.transition_s.unwrap_or(0.0);
                    for p in w.points {
                        d.waypoints.push(Waypoint {
                            x: p.x,
                            z: p.z,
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
                SegmentSpec::Ellipse(_) => omitted.push(format!("segment {n} (a second ellipse)")),
                SegmentSpec::Takeoff(t) => {
                    // The drone climbs where it stands: what follows starts at the take-off altitude.
                    at.1 = t.altitude_m;
                    omitted.push(format!("segment {n} (takeoff)"));
                }
                SegmentSpec::Land(_) => {
                    at.1 = 0.0;
                    omitted.push(format!("segment {n} (land)"));
                }
            }
        }
        omitted.dedup();
        d.omitted = omitted;
        Ok(d)
    }
}

/// Saves mission TOML to `path` through a temporary file and a rename, so that a failed save leaves the
/// file on disk as it was.
pub fn save_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    let tmp: PathBuf = path.with_extension("toml.saving");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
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

    /// Adds a waypoint (20 s hold) and selects it.
    pub fn add(&mut self, x: f64, z: f64) {
        self.checkpoint();
        self.draft.waypoints.push(Waypoint {
            x,
            z: z.max(0.0),
            hold_s: 20.0,
        });
        self.selected = Some(self.draft.waypoints.len() - 1);
    }

    /// Moves waypoint `i` (no checkpoint: call [`Self::checkpoint`] when the drag starts).
    pub fn move_to(&mut self, i: usize, x: f64, z: f64) {
        if let Some(w) = self.draft.waypoints.get_mut(i) {
            w.x = x;
            w.z = z.max(0.0);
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
