//! Live gain tuning with the section-3.4 conditions for the vehicle flown, the design, save and load.

use std::path::PathBuf;

use egui::RichText;

use super::{AMBER, GREEN, RED, SaveGuard, Shared};
use crate::app::flight_loop::Command;
use crate::control::Gains;
use crate::control::design::{self, DesignInputs};
use crate::params::{ControlLaw, PhysicalParams};
use crate::record::Level;

mod law;

/// A gain edit held back for the operator's confirmation: it breaks a section-3.4 condition that held, and
/// the drone is in the air.
#[derive(Debug, Clone, PartialEq)]
pub struct PendingEdit {
    /// The gains it would apply.
    pub gains: Gains,
    /// What changed.
    pub why: String,
    /// The conditions it breaks, each with both sides: "Kz1 + Kz3 <= B_z: 344.3 vs 14.08".
    pub broken: Vec<String>,
}

/// Live gain tuning: the twelve K gains, the section-3.4 conditions beside them, design, save and load.
///
/// Each gain has a fixed range: a decade either side of the section-3.4 design for the vehicle flown (with
/// the default design inputs). Its slider spans that range on a logarithmic scale and never re-centres; its
/// field takes exactly what is typed, and refuses (with the reason) a value outside the range. An edit that
/// breaks a condition which held is applied at once on the ground (and flagged: a WARN line in the log), but
/// in the air only after the operator confirms it in a dialog naming each condition and both of its sides.
#[derive(Debug, Clone)]
pub struct GainsPanel {
    /// The gains in force (sent to the loop on every applied change).
    pub gains: Gains,
    /// The last saved or loaded set.
    pub saved: Gains,
    /// Inputs of the section-3.4 design.
    pub inputs: DesignInputs,
    /// Gains file path (the file field: where Save writes and Load reads).
    pub path: String,
    /// Where the gains in force came from: a file, the built-in defaults, the design.
    pub source: String,
    /// The last message (saved, loaded, refused, error).
    pub message: Option<(bool, String)>,
    /// Asks before replacing a file not loaded here.
    pub guard: SaveGuard,
    /// The vehicle the conditions are checked and the design is made for: the mission flown (its name and
    /// `[params]`), as the flight loop reports it.
    pub vehicle: (String, PhysicalParams),
    /// The conditions as last shown (for the vehicle above).
    pub conditions: Vec<design::Condition>,
    /// Each gain's range, `[loop][i - 1]` in the order z, theta, x, y, phi, psi: (lowest, highest).
    pub ranges: [[(f64, f64); 4]; 6],
    /// The 3-D loops' design inputs for the drone of the mission flown (its `control_yaw`), while the mission
    /// is a 3-D one (its `[switching]`): the panel then shows and edits `[y]`, `[phi]`, `[psi]` too.
    pub heading_inputs: Option<crate::control::heading::HeadingDesignInputs>,
    /// An edit waiting for the operator's confirmation.
    pub pending: Option<PendingEdit>,
    /// A gain being dragged, `(loop, i, value)`: shown on the panel, applied once at the release.
    pub draft: Option<(usize, usize, f64)>,
    /// What "in use:" names once the edit being proposed is applied (a file, the design, a tuned set).
    next_source: Option<String>,
    /// The Tune section.
    pub tune: super::tune::TuneSection,
    /// The control law of the mission flown: its conditions are the ones shown, its design the one made.
    pub law: ControlLaw,
}

/// The loops as the panel shows them: (file name, the letter in the gains' names); the last three only for a
/// 3-D mission.
const LOOP_NAMES: [(&str, &str); 6] = [
    ("z", "z"),
    ("theta", "t"),
    ("x", "x"),
    ("y", "y"),
    ("phi", "f"),
    ("psi", "p"),
];

impl GainsPanel {
    /// The width of each gain's number box, px (a six-decimal value fits).
    pub const NUMBER_WIDTH_PX: f32 = 76.0;

    /// How far each gain's range reaches either side of the designed value (a factor).
    pub const RANGE_FACTOR: f64 = 10.0;

    /// What "in use:" adds to its source once a gain is edited by hand.
    pub const EDITED: &str = ", edited in the window";

    /// What the file field names when the gains are the built-in defaults.
    pub const BUILT_IN: &str = "built-in defaults (assets/gains.toml, compiled in)";

    /// What it names when they are the full-state law's defaults.
    pub const FULL_STATE_DESIGN: &str = "the full-state law's design for this vehicle (built in)";

    /// A panel for `gains`, checked against the Table 1 vehicle until the flight loop names the mission's;
    /// `path` is the gains file they were loaded from (None: the built-in defaults).
    pub fn new(gains: Gains, path: Option<&std::path::Path>) -> Self {
        let vehicle = PhysicalParams::default();
        let shown = path.map(|p| p.display().to_string());
        let guard = SaveGuard {
            own: path.map(ToOwned::to_owned),
            ..Default::default()
        };
        Self {
            gains,
            saved: gains,
            inputs: DesignInputs::default(),
            source: shown.clone().unwrap_or_else(|| Self::BUILT_IN.into()),
            path: shown.unwrap_or_default(),
            message: None,
            guard,
            vehicle: (String::new(), vehicle),
            conditions: Vec::new(),
            ranges: ranges_for(&vehicle, &gains, None),
            heading_inputs: None,
            pending: None,
            draft: None,
            next_source: None,
            tune: super::tune::TuneSection::new(),
            law: ControlLaw::Switching,
        }
    }

    /// Follows the vehicle of the mission flown: a new one also sets the design's thrust-to-weight ratio a
    /// and the gains' ranges; a 3-D mission's drone also the 3-D loops' design (and the set in force shows
    /// the 3-D loops the flight flies: its own, else those designed for the drone).
    fn follow_vehicle(&mut self, sh: &Shared<'_>) {
        let Some(s) = sh.snap else { return };
        let heading_inputs = s.mission.switching.is_some().then(|| {
            crate::control::heading::HeadingDesignInputs::for_control_yaw(
                s.mission.drone.control_yaw,
            )
        });
        if self.vehicle.0 != s.mission_name
            || self.vehicle.1 != s.vehicle
            || self.heading_inputs != heading_inputs
        {
            if let (Some(old), None) = (self.heading_inputs, heading_inputs) {
                // Off a 3-D mission: the 3-D loops the panel designed for its drone go (a planar flight
                // designs its own for its drone); those a file or an edit set stay.
                let designed = crate::control::heading::heading_gains_for(
                    &self.vehicle.1,
                    old.yaw.b_rad_s,
                    self.inputs.theta_max_rad,
                );
                for g in [&mut self.gains, &mut self.saved] {
                    if g.heading() == Some(designed) {
                        *g = g.with_heading(None);
                    }
                }
            }
            self.vehicle = (s.mission_name.clone(), s.vehicle);
            self.inputs.a = s.vehicle.thrust_to_weight;
            self.heading_inputs = heading_inputs;
            self.ranges = ranges_for(&s.vehicle, &self.gains, heading_inputs.as_ref());
        }
        self.gains = self.with_flown_heading(self.gains);
        self.saved = self.with_flown_heading(self.saved);
    }

    /// `g` with the 3-D loops a flight of the mission flies when `g` sets none (designed for its drone's
    /// `control_yaw`); `g` itself on a planar mission.
    fn with_flown_heading(&self, g: Gains) -> Gains {
        match self.heading_inputs {
            Some(hd) => g.with_heading(Some(crate::control::heading::gains_for_flight(
                &g,
                &self.vehicle.1,
                hd.yaw.b_rad_s,
                self.inputs.theta_max_rad,
            ))),
            None => g,
        }
    }

    /// Every section-3.4 condition of `g` for the vehicle flown: the XZ loops', and the 3-D loops' where `g`
    /// sets them and the mission is a 3-D one.
    pub fn conditions_of(&self, g: &Gains) -> Vec<design::Condition> {
        if self.law == ControlLaw::FullState {
            return self.full_state_conditions(g);
        }
        let mut c = design::check(g, &self.vehicle.1, &self.inputs);
        if let (Some(hd), Some(h)) = (self.heading_inputs, g.heading()) {
            c.extend(crate::control::heading::check_heading(
                &h,
                &self.vehicle.1,
                &hd,
                self.inputs.theta_max_rad,
            ));
        }
        c
    }

    /// The range of gain `i` (1-based) of loop `l` (0 z, 1 theta, 2 x, 3 y, 4 phi, 5 psi).
    pub fn range(&self, l: usize, i: usize) -> (f64, f64) {
        self.ranges[l][i - 1]
    }

    /// Whether the drone is in the air (an edit that breaks a condition then needs confirmation).
    fn airborne(sh: &Shared<'_>) -> bool {
        sh.snap
            .is_some_and(|s| s.connection.is_some() && s.can_disconnect.is_err())
    }

    /// An edit from `self.gains` to `candidate`: applied, flagged, or held for confirmation (see the type).
    pub(crate) fn propose(&mut self, sh: &Shared<'_>, candidate: Gains, why: String) {
        // A new edit: what the last message reported (a refusal, a declined edit) no longer holds.
        self.message = None;
        // A set without 3-D loops flies the designed ones on a 3-D mission: the panel says which.
        let candidate = self.with_flown_heading(candidate);
        let after = self.conditions_of(&candidate);
        // Every edit that leaves a condition broken asks in the air, whether or not the set in force already
        // broke it: each is a deliberate change of its own.
        let broken: Vec<String> = after
            .iter()
            .filter(|a| !a.holds())
            .map(condition_line)
            .collect();
        if Self::airborne(sh) && !broken.is_empty() {
            self.pending = Some(PendingEdit {
                gains: candidate,
                why,
                broken,
            });
            return;
        }
        self.apply(sh, candidate, why, &after, false);
    }

    fn apply(
        &mut self,
        sh: &Shared<'_>,
        gains: Gains,
        why: String,
        conditions: &[design::Condition],
        confirmed: bool,
    ) {
        let broken: Vec<String> = conditions
            .iter()
            .filter(|c| !c.holds())
            .map(condition_line)
            .collect();
        let (why, level) = if broken.is_empty() {
            (why, Level::Info)
        } else {
            let how = if confirmed {
                "confirmed in flight"
            } else {
                "applied"
            };
            (
                format!("{why}; {how}, breaking {}", broken.join("; ")),
                Level::Warn,
            )
        };
        self.gains = gains;
        // "in use:" names what is flown now: the edit's own source, or the last one, edited.
        self.source = match self.next_source.take() {
            Some(s) => s,
            None if self.source.ends_with(Self::EDITED) => self.source.clone(),
            None => format!("{}{}", self.source, Self::EDITED),
        };
        sh.send(Command::SetGains { gains, why, level });
    }

    /// The confirmation dialog of a held-back edit.
    fn confirm_ui(&mut self, ctx: &egui::Context, sh: &Shared<'_>) {
        let Some(edit) = self.pending.clone() else {
            return;
        };
        let mut decided = None;
        let airborne = Self::airborne(sh);
        // Not modal: EMERGENCY, Land and Hover stay within reach while the question is open.
        egui::Window::new("Confirm the gain change")
            .id(egui::Id::new("confirm-gains"))
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
            .show(ctx, |ui| {
            ui.heading("This gain change breaks the section-3.4 design");
            ui.label(if airborne {
                format!("{}, with the drone in the air:", edit.why)
            } else {
                format!("{}, asked in the air (the drone is on the ground now):", edit.why)
            });
            for b in &edit.broken {
                ui.colored_label(RED, b);
            }
            ui.label(
                "The saturation-free Lyapunov argument no longer holds for the new set. Apply it in flight?",
            );
            ui.horizontal(|ui| {
                if ui.button("Apply in flight").clicked() {
                    decided = Some(true);
                }
                if ui.button("Keep the current gains").clicked() {
                    decided = Some(false);
                }
            });
        });
        match decided {
            Some(true) => {
                self.pending = None;
                let after = self.conditions_of(&edit.gains);
                self.apply(sh, edit.gains, edit.why, &after, true);
            }
            Some(false) => {
                self.pending = None;
                self.next_source = None;
                self.message = Some((true, format!("not applied: {}", edit.why)));
                let airborne = sh.snap.is_some_and(|s| {
                    use crate::link::flight::Phase;
                    matches!(
                        s.phase,
                        Phase::TakingOff(_)
                            | Phase::Mission(_)
                            | Phase::Paused(..)
                            | Phase::Holding
                            | Phase::Landing(_)
                    )
                });
                sh.send(Command::Note(
                    Level::Info,
                    format!(
                        "gains: {}: declined{}, the set in force kept",
                        edit.why,
                        if airborne { " in flight" } else { "" }
                    ),
                ));
            }
            None => {}
        }
    }

    /// Draws the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        ui.heading("Gains");
        self.follow_vehicle(sh);
        self.follow_law(sh);
        self.confirm_ui(ui.ctx(), sh);
        let p = self.vehicle.1;
        let table1 = p == PhysicalParams::default();
        ui.label(format!(
            "checked for the vehicle of \"{}\"{}: m = {} kg, Iyy = {} kg m², k1 = {} m, a = {}",
            self.vehicle.0,
            if table1 { " (Table 1)" } else { " ([params])" },
            p.mass_kg,
            p.iyy_kgm2,
            p.k1_m,
            p.thrust_to_weight
        ));
        let conditions = self.conditions_of(&self.gains);
        self.conditions.clone_from(&conditions);
        let mut edit: Option<(Gains, String)> = None;
        for (l, (loop_name, short)) in LOOP_NAMES.into_iter().enumerate() {
            if self.gains.loop_gains(loop_name).is_none() {
                continue;
            }
            if loop_name == "y" {
                self.three_d_heading_ui(ui);
            }
            ui.label(RichText::new(format!("[{loop_name}]")).strong());
            for i in 1..=4 {
                if let Some(e) = self.gain_row(ui, l, loop_name, short, i) {
                    edit = Some(e);
                }
            }
            for c in conditions.iter().filter(|c| c.loop_name == loop_name) {
                condition_ui(ui, c);
            }
        }
        // Conditions of more than one loop (the full-state law's x and y together) after the loops.
        let joint: Vec<&design::Condition> = conditions
            .iter()
            .filter(|c| !LOOP_NAMES.iter().any(|(n, _)| *n == c.loop_name))
            .collect();
        for c in joint {
            ui.label(RichText::new(format!("[{}]", c.loop_name)).strong());
            condition_ui(ui, c);
        }
        if let Some((g, why)) = edit
            && self.pending.is_none()
        {
            self.propose(sh, g, why);
        }
        ui.separator();
        self.design_ui(ui, sh, &p);
        self.file_ui(ui, sh);
        let mission = sh.snap.map(|s| &*s.mission);
        let action = egui::CollapsingHeader::new("Tune (certified gain sets)")
            .default_open(false)
            .show(ui, |ui| self.tune.ui(ui, mission))
            .body_returned
            .flatten();
        if let Some(super::tune::TuneAction::Apply(g, why)) = action {
            self.next_source = Some(format!(
                "{why}, tuned for \"{}\" in the window",
                crate::text::clip(&self.tune.for_mission)
            ));
            self.propose(sh, g, format!("{why} (window)"));
        }
    }

    /// The heading of the 3-D loops' rows: what they are and what they are designed for.
    fn three_d_heading_ui(&self, ui: &mut egui::Ui) {
        ui.separator();
        ui.label(RichText::new("3-D loops: cross-track, roll, yaw").strong());
        if let Some(hd) = self.heading_inputs {
            let (error, design, hd) = if self.law == ControlLaw::FullState {
                let hd = crate::control::full_state::design::default_inputs(
                    &self.vehicle.1,
                    &self.inputs,
                    &hd,
                )
                .1;
                ("the world's y error", "the full-state design", hd)
            } else {
                ("the cross-track error", "section 3.4", hd)
            };
            ui.label(format!(
                "[y] eq. 18's form on {error}, [phi] eq. 13's, [psi] eq. 9's on the yaw model psidd = {} ({} u \
                 - psid) (control_yaw = {} rad/s, 0.1 s delay); {design} designs them with Kf2 = {}, Kp2 = {}, \
                 Ky2 = {:.4}",
                hd.yaw.a_per_s, hd.yaw.b_rad_s, hd.yaw.b_rad_s, hd.kf2, hd.kp2, hd.ky2
            ));
        }
    }

    /// One gain's field and slider: the gain set it makes with the reason, when the operator changed it.
    fn gain_row(
        &mut self,
        ui: &mut egui::Ui,
        l: usize,
        loop_name: &'static str,
        short: &str,
        i: usize,
    ) -> Option<(Gains, String)> {
        let before = self
            .gains
            .loop_gains(loop_name)
            .map(|g| g.as_array()[i - 1])?;
        let mut edit = None;
        let (lo, hi) = self.range(l, i);
        let name = format!("K{short}{i}");
        // While a drag is under way the panel shows its value; the gain changes once, at the release.
        let shown = match self.draft {
            Some((dl, di, v)) if (dl, di) == (l, i) => v,
            _ => before,
        };
        ui.horizontal(|ui| {
            let label = ui.label(&name);
            let mut typed = shown;
            // A fixed width: the slider beside it never moves sideways as the number's digits change.
            let r = ui
                .add_sized(
                    [Self::NUMBER_WIDTH_PX, ui.spacing().interact_size.y],
                    egui::DragValue::new(&mut typed)
                        .speed(before.abs() * 0.005 + 1e-3)
                        .max_decimals(6)
                        .update_while_editing(false),
                )
                .labelled_by(label.id)
                .on_hover_text(format!("{name}: from {lo:.4} to {hi:.4}"));
            let mut slid = shown;
            let s = ui.add(
                egui::Slider::new(&mut slid, lo..=hi)
                    .show_value(false)
                    .logarithmic(true)
                    .clamping(egui::SliderClamping::Edits),
            );
            s.widget_info(|| {
                egui::WidgetInfo::slider(true, slid, format!("{name} slider"))
            });
            if !(lo..=hi).contains(&before) {
                ui.colored_label(AMBER, "outside its range")
                    .on_hover_text(format!("{name}: from {lo:.4} to {hi:.4}"));
            }
            let held = r.dragged()
                || s.dragged()
                || r.is_pointer_button_down_on()
                || s.is_pointer_button_down_on();
            let moved = if r.changed() {
                Some(typed)
            } else if s.changed() {
                Some(slid)
            } else {
                None
            };
            let released = (r.drag_stopped() || s.drag_stopped())
                .then_some(self.draft)
                .flatten()
                .filter(|(dl, di, _)| (*dl, *di) == (l, i))
                .map(|(_, _, v)| v);
            let after = match (moved, held) {
                (Some(v), true) => {
                    self.draft = Some((l, i, v));
                    return;
                }
                (Some(v), false) => v,
                (None, _) => match released {
                    Some(v) => v,
                    None => return,
                },
            };
            self.draft = None;
            if after == before {
                return;
            }
            if !(after.is_finite() && (lo..=hi).contains(&after)) {
                self.message = Some((
                    false,
                    format!(
                        "{name} = {after} refused: its range is {lo:.4} to {hi:.4} (a decade either side of the section-3.4 design for this vehicle)"
                    ),
                ));
                return;
            }
            let mut g = self.gains;
            if let Some(v) = g.loop_gains_mut(loop_name).and_then(|x| x.get_mut(i)) {
                *v = after;
            }
            edit = Some((
                g,
                format!(
                    "{name} {} -> {} (window)",
                    gain_text(before),
                    gain_text(after)
                ),
            ));
        });
        edit
    }

    /// The section-3.4 design's inputs and Design, and the reset to the last saved set.
    fn design_ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>, p: &PhysicalParams) {
        let title = match self.law {
            ControlLaw::Switching => "Design (section 3.4)",
            ControlLaw::FullState => "Design (the full-state law's bounds)",
        };
        ui.label(RichText::new(title).strong());
        let mut theta_deg = self.inputs.theta_max_rad.to_degrees();
        ui.add(egui::Slider::new(&mut self.inputs.a, 1.1..=4.0).text("a"));
        ui.add(egui::Slider::new(&mut theta_deg, 2.0..=45.0).text("theta_max (deg)"));
        self.inputs.theta_max_rad = theta_deg.to_radians();
        ui.add(egui::Slider::new(&mut self.inputs.kz2, 0.5..=50.0).text("Kz2"));
        ui.add(egui::Slider::new(&mut self.inputs.kt2, 0.5..=50.0).text("Kt2"));
        ui.add(egui::Slider::new(&mut self.inputs.kx2, 0.1..=10.0).text("Kx2"));
        ui.horizontal(|ui| {
            if ui.button("Design").clicked() {
                let designed = if self.law == ControlLaw::FullState {
                    self.full_state_design()
                } else {
                    design::design(p, &self.inputs).and_then(|g| match self.heading_inputs {
                        Some(hd) => crate::control::heading::design_heading(
                            p,
                            &hd,
                            self.inputs.theta_max_rad,
                        )
                        .map(|h| g.with_heading(Some(h))),
                        None => Ok(g),
                    })
                };
                match designed {
                    Ok(g) => {
                        self.next_source = Some("the section-3.4 design (window)".into());
                        self.propose(sh, g, "section-3.4 design (window)".into());
                        self.message = Some((true, "designed".into()));
                    }
                    Err(e) => self.message = Some((false, e)),
                }
            }
            if ui.button("Reset to last saved").clicked() {
                self.next_source = Some(self.source.trim_end_matches(Self::EDITED).to_owned());
                self.propose(
                    sh,
                    self.saved,
                    "reset to the last saved set (window)".into(),
                );
            }
        });
    }

    /// Where the gains came from, and saving and loading a gains file.
    fn file_ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        ui.label(format!("in use: {}", self.source));
        ui.horizontal(|ui| {
            let l = ui.label("Gains file");
            ui.add(egui::TextEdit::singleline(&mut self.path).hint_text("a .toml file to save to"))
                .labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            if ui.button("Save gains").clicked() {
                let p = PathBuf::from(&self.path);
                if self.path.trim().is_empty() {
                    self.message = Some((false, "type the gains file to save to first".into()));
                } else if self.guard.may_save(&p) {
                    self.save(&p);
                }
            }
            if ui.button("Load gains").clicked() {
                match crate::control::Gains::load(&PathBuf::from(&self.path)) {
                    Ok(g) => {
                        self.saved = g;
                        self.next_source = Some(self.path.clone());
                        self.guard.own = Some(PathBuf::from(&self.path));
                        self.propose(sh, g, format!("loaded {} (window)", self.path));
                        self.message = Some((true, format!("loaded {}", self.path)));
                    }
                    Err(e) => self.message = Some((false, e.to_string())),
                }
            }
        });
        if let Some(p) = self.guard.ui(ui) {
            self.save(&p);
        }
        if let Some((ok, m)) = &self.message {
            ui.colored_label(if *ok { GREEN } else { RED }, m);
        }
    }

    fn save(&mut self, p: &std::path::Path) {
        let (saved, message) = self.guard.write(p, &self.gains.to_toml());
        if saved {
            self.saved = self.gains;
            self.source = p.display().to_string();
        }
        self.message = Some((saved, message));
    }
}

/// A condition with both sides, as the log and the confirmation dialog show it: "Kz1 + Kz3 <= B_z: 344.3 vs 14.08".
/// A gain as people read it: six significant digits, no trailing zeros (5.76636, 20, 0.0417).
pub fn gain_text(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return v.to_string();
    }
    let digits = (5 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let t = format!("{v:.digits$}");
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        t
    }
}

fn condition_line(c: &design::Condition) -> String {
    format!("{}: {:.4} vs {:.4}", c.text, c.lhs, c.rhs)
}

/// The gains' ranges for vehicle `p`: a decade either side of its section-3.4 design with the default inputs
/// (its own thrust-to-weight ratio), or of `fallback` where the design fails for it; widened to every set
/// `gains tune` can propose for it (the corners of its box of free gains and bound fractions: each gain is
/// monotone in both), so that a tuned set is never "outside its range".
fn ranges_for(
    p: &PhysicalParams,
    fallback: &Gains,
    heading_inputs: Option<&crate::control::heading::HeadingDesignInputs>,
) -> [[(f64, f64); 4]; 6] {
    let inputs = DesignInputs {
        a: p.thrust_to_weight,
        ..DesignInputs::default()
    };
    let centre = design::design(p, &inputs).unwrap_or(*fallback);
    let k = GainsPanel::RANGE_FACTOR;
    let mut ranges = LOOP_NAMES.map(|(l, _)| {
        centre
            .loop_gains(l)
            .map_or([1.0; 4], |g| g.as_array())
            .map(|v| (v / k, v * k))
    });
    let r = crate::tune::RANGES;
    for k2 in [0, 1].map(|c| [r[0], r[1], r[2]].map(|(_, lo, hi)| if c == 0 { lo } else { hi })) {
        for f in [0, 1].map(|c| [r[3], r[4], r[5]].map(|(_, lo, hi)| if c == 0 { lo } else { hi }))
        {
            let d = DesignInputs {
                kz2: k2[0],
                kt2: k2[1],
                kx2: k2[2],
                ..inputs
            };
            let Ok(g) = design::design_within(p, &d, f) else {
                continue;
            };
            widen(&mut ranges, &g);
        }
    }
    if let Some(hd) = heading_inputs {
        heading_ranges(p, hd, &inputs, &mut ranges);
    }
    ranges
}

/// Widens `ranges` to take in every gain of `g`.
fn widen(ranges: &mut [[(f64, f64); 4]; 6], g: &Gains) {
    for (l, (name, _)) in LOOP_NAMES.iter().enumerate() {
        if let Some(v) = g.loop_gains(name) {
            widen_loop(&mut ranges[l], v);
        }
    }
}

/// Widens the 3-D loops' `ranges` to take in every gain of `h`.
fn widen_heading(ranges: &mut [[(f64, f64); 4]; 6], h: &crate::control::HeadingGains) {
    for (l, g) in [(3, &h.y), (4, &h.phi), (5, &h.psi)] {
        widen_loop(&mut ranges[l], g);
    }
}

fn widen_loop(range: &mut [(f64, f64); 4], g: &crate::control::gains::LoopGains) {
    for (i, v) in g.as_array().into_iter().enumerate() {
        let (lo, hi) = &mut range[i];
        *lo = lo.min(v);
        *hi = hi.max(v);
    }
}

/// The 3-D loops' ranges: a decade either side of their design for the drone (`hd`), widened to every set
/// `gains tune` can propose for them (the corners of [`crate::tune::RANGES_3D`] and of the pitch loop's
/// ranges, which the roll loop follows).
fn heading_ranges(
    p: &PhysicalParams,
    hd: &crate::control::heading::HeadingDesignInputs,
    inputs: &DesignInputs,
    ranges: &mut [[(f64, f64); 4]; 6],
) {
    use crate::control::heading;
    let tilt = inputs.theta_max_rad;
    let k = GainsPanel::RANGE_FACTOR;
    let Ok(centre) = heading::design_heading(p, hd, tilt) else {
        return;
    };
    for (l, g) in [(3, centre.y), (4, centre.phi), (5, centre.psi)] {
        ranges[l] = g.as_array().map(|v| (v / k, v * k));
    }
    let (r, r3) = (crate::tune::RANGES, crate::tune::RANGES_3D);
    let corner = |c: usize, (_, lo, hi): (&str, f64, f64)| if c == 0 { lo } else { hi };
    for c in 0..32usize {
        let bit = |b: usize| (c >> b) & 1;
        let d = heading::HeadingDesignInputs {
            ky2: corner(bit(0), r3[0]),
            kp2: corner(bit(1), r3[1]),
            kf2: corner(bit(2), r[1]),
            ..*hd
        };
        let f = [
            corner(bit(3), r3[2]),
            corner(bit(4), r[4]),
            corner(bit(3), r3[3]),
        ];
        if let Ok(h) = heading::design_heading_within(p, &d, tilt, f) {
            widen_heading(ranges, &h);
        }
    }
}

/// One condition's line, green where it holds and red where not, what it ensures on hover.
fn condition_ui(ui: &mut egui::Ui, c: &design::Condition) {
    let color = if c.holds() { GREEN } else { RED };
    ui.colored_label(color, format!("{}: {:.4} vs {:.4}", c.text, c.lhs, c.rhs))
        .on_hover_text(c.meaning);
}

#[cfg(test)]
mod tests {
    use super::gain_text;

    #[test]
    fn gains_read_in_six_significant_digits() {
        assert_eq!(gain_text(5.76635562100953), "5.76636");
        assert_eq!(gain_text(20.0), "20");
        assert_eq!(gain_text(0.041666666), "0.0416667");
        assert_eq!(gain_text(1234567.0), "1234567");
        assert_eq!(gain_text(f64::NAN), "NaN");
    }
}
