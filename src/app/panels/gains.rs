//! Live gain tuning with the section-3.4 conditions for the vehicle flown, the design, save and load.

use std::path::PathBuf;

use egui::RichText;

use super::{GREEN, RED, SaveGuard, Shared};
use crate::app::flight_loop::Command;
use crate::control::Gains;
use crate::control::design::{self, DesignInputs};
use crate::params::PhysicalParams;

/// Live gain tuning: the twelve K gains, the section-3.4 conditions beside them, design, save and load.
#[derive(Debug, Clone)]
pub struct GainsPanel {
    /// The gains being edited (sent to the loop on every change).
    pub gains: Gains,
    /// The last saved or loaded set.
    pub saved: Gains,
    /// Inputs of the section-3.4 design.
    pub inputs: DesignInputs,
    /// Gains file path.
    pub path: String,
    /// The last message (saved, loaded, error).
    pub message: Option<(bool, String)>,
    /// Asks before replacing a file not loaded here.
    pub guard: SaveGuard,
    /// The vehicle the conditions are checked and the design is made for: the mission flown (its name and
    /// `[params]`), as the flight loop reports it.
    pub vehicle: (String, PhysicalParams),
    /// The conditions as last shown (for the vehicle above).
    pub conditions: Vec<design::Condition>,
}

impl GainsPanel {
    /// A panel for `gains`, checked against the Table 1 vehicle until the flight loop names the mission's.
    pub fn new(gains: Gains) -> Self {
        Self {
            gains,
            saved: gains,
            inputs: DesignInputs::default(),
            path: "gains.toml".into(),
            message: None,
            guard: SaveGuard::default(),
            vehicle: (String::new(), PhysicalParams::default()),
            conditions: Vec::new(),
        }
    }

    /// Follows the vehicle of the mission flown: a new one also sets the design's thrust-to-weight ratio a.
    fn follow_vehicle(&mut self, sh: &Shared<'_>) {
        let Some(s) = sh.snap else { return };
        if self.vehicle.0 != s.mission_name || self.vehicle.1 != s.vehicle {
            self.vehicle = (s.mission_name.clone(), s.vehicle);
            self.inputs.a = s.vehicle.thrust_to_weight;
        }
    }

    fn apply(&mut self, sh: &Shared<'_>, why: String) {
        sh.send(Command::SetGains(self.gains, why));
    }

    /// Draws the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        ui.heading("Gains");
        self.follow_vehicle(sh);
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
        let conditions = design::check(&self.gains, &p, &self.inputs);
        self.conditions.clone_from(&conditions);
        for (loop_name, short) in [("z", "z"), ("theta", "t"), ("x", "x")] {
            ui.label(RichText::new(format!("[{loop_name}]")).strong());
            for i in 1..=4 {
                ui.horizontal(|ui| {
                    let label = ui.label(format!("K{short}{i}"));
                    let Some(v) = self
                        .gains
                        .loop_gains_mut(loop_name)
                        .and_then(|g| g.get_mut(i))
                    else {
                        return;
                    };
                    let before = *v;
                    let r = ui
                        .add(
                            egui::DragValue::new(v)
                                .speed(before.abs() * 0.005 + 1e-3)
                                .range(1e-6..=1e6)
                                .max_decimals(6),
                        )
                        .labelled_by(label.id);
                    ui.add(
                        egui::Slider::new(v, (before * 0.5).max(1e-6)..=(before * 2.0).max(1e-3))
                            .show_value(false)
                            .logarithmic(true),
                    );
                    let after = *v;
                    if r.changed() || after != before {
                        self.apply(
                            sh,
                            format!("K{short}{i} {before:.6} -> {after:.6} (window)"),
                        );
                    }
                });
            }
            for c in conditions.iter().filter(|c| c.loop_name == loop_name) {
                let color = if c.holds() { GREEN } else { RED };
                ui.colored_label(color, format!("{}: {:.4} vs {:.4}", c.text, c.lhs, c.rhs))
                    .on_hover_text(c.meaning);
            }
        }
        ui.separator();
        ui.label(RichText::new("Design (section 3.4)").strong());
        let mut theta_deg = self.inputs.theta_max_rad.to_degrees();
        ui.add(egui::Slider::new(&mut self.inputs.a, 1.1..=4.0).text("a"));
        ui.add(egui::Slider::new(&mut theta_deg, 2.0..=45.0).text("theta_max (deg)"));
        self.inputs.theta_max_rad = theta_deg.to_radians();
        ui.add(egui::Slider::new(&mut self.inputs.kz2, 0.5..=50.0).text("Kz2"));
        ui.add(egui::Slider::new(&mut self.inputs.kt2, 0.5..=50.0).text("Kt2"));
        ui.add(egui::Slider::new(&mut self.inputs.kx2, 0.1..=10.0).text("Kx2"));
        ui.horizontal(|ui| {
            if ui.button("Design").clicked() {
                match design::design(&p, &self.inputs) {
                    Ok(g) => {
                        self.gains = g;
                        self.apply(sh, "section-3.4 design (window)".into());
                        self.message = Some((true, "designed".into()));
                    }
                    Err(e) => self.message = Some((false, e)),
                }
            }
            if ui.button("Reset to last saved").clicked() {
                self.gains = self.saved;
                self.apply(sh, "reset to the last saved set (window)".into());
            }
        });
        ui.horizontal(|ui| {
            let l = ui.label("Gains file");
            ui.text_edit_singleline(&mut self.path).labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            if ui.button("Save gains").clicked() {
                let p = PathBuf::from(&self.path);
                if self.guard.may_save(&p) {
                    self.save(&p);
                }
            }
            if ui.button("Load gains").clicked() {
                match crate::control::Gains::load(&PathBuf::from(&self.path)) {
                    Ok(g) => {
                        self.gains = g;
                        self.saved = g;
                        self.guard.own = Some(PathBuf::from(&self.path));
                        self.apply(sh, format!("loaded {} (window)", self.path));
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
        self.message = Some(match crate::files::replace(p, &self.gains.to_toml()) {
            Ok(()) => {
                self.saved = self.gains;
                self.guard.own = Some(p.to_owned());
                (true, format!("saved {}", p.display()))
            }
            Err(e) => (
                false,
                format!(
                    "{}: cannot save: {e} (the file on disk is unchanged)",
                    p.display()
                ),
            ),
        });
    }
}
