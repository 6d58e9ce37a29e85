//! The Tune section of the gains panel: `gains tune` in the background for the mission flown, its front
//! as a scatter of energy against error, a candidate's scores on hover, and the chosen one applied live
//! (through the panel's usual gain change, logged like any other) or saved as a profile.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::thread::JoinHandle;

use egui_plot::{Legend, MarkerShape, Plot, PlotPoints, Points};

use crate::control::Gains;
use crate::mission::Mission;
use crate::tune::{self, TuneModel, TuneResult, TuneSettings};

/// A tune running in the background.
#[derive(Debug)]
struct Job {
    progress: Arc<AtomicUsize>,
    cancel: Arc<AtomicBool>,
    budget: usize,
    handle: Option<JoinHandle<Result<TuneResult, String>>>,
}

/// What the section asks the gains panel to do.
#[derive(Debug, Clone, PartialEq)]
pub enum TuneAction {
    /// Apply these gains (the panel's usual change, with its checks and log line).
    Apply(Gains, String),
}

/// The Tune section (a clone keeps the settings and the result, not a running tune).
#[derive(Debug, Default)]
pub struct TuneSection {
    /// Candidates to fly.
    pub budget: usize,
    /// Fly the candidates on the emulated AR.Drone (else the ideal model).
    pub emulator: bool,
    job: Option<Job>,
    /// The last result, and the name of the mission it was tuned for.
    pub result: Option<Arc<TuneResult>>,
    /// The mission the result (or the running tune) is for.
    pub for_mission: String,
    /// The candidate picked on the plot.
    pub selected: Option<usize>,
    /// Where "Save as profile" writes.
    pub profile_path: String,
    /// The last message: (is an error, text).
    pub message: Option<(bool, String)>,
}

impl Clone for TuneSection {
    fn clone(&self) -> Self {
        Self {
            budget: self.budget,
            emulator: self.emulator,
            job: None,
            result: self.result.clone(),
            for_mission: self.for_mission.clone(),
            selected: self.selected,
            profile_path: self.profile_path.clone(),
            message: self.message.clone(),
        }
    }
}

impl TuneSection {
    /// A section with a budget of 100 candidates on the ideal model.
    pub fn new() -> Self {
        Self {
            budget: 100,
            profile_path: "profile.toml".into(),
            ..Default::default()
        }
    }

    /// Whether a tune is running.
    pub fn running(&self) -> bool {
        self.job.is_some()
    }

    fn start(&mut self, mission: &Mission) {
        let progress = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let s = TuneSettings {
            model: if self.emulator {
                TuneModel::Emulator
            } else {
                TuneModel::Ideal
            },
            budget: self.budget,
            // One core for the flight loop and the window, the rest for the tune.
            jobs: std::thread::available_parallelism()
                .map_or(1, |n| n.get().saturating_sub(1).max(1)),
            // The window's tune is for flying: the random baseline measures the search, not the gains.
            random_baseline: false,
            ..Default::default()
        };
        let (m, p, c) = (mission.clone(), progress.clone(), cancel.clone());
        let handle = std::thread::Builder::new()
            .name("tune".into())
            .spawn(move || tune::tune_cancellable(&m, &s, &|n| p.store(n, Ordering::Relaxed), &c))
            .ok();
        self.message = None;
        self.selected = None;
        self.for_mission.clone_from(&mission.name);
        self.job = Some(Job {
            progress,
            cancel,
            budget: self.budget,
            handle,
        });
    }

    fn poll(&mut self) {
        let done = self
            .job
            .as_ref()
            .is_some_and(|j| j.handle.as_ref().is_none_or(|h| h.is_finished()));
        if !done {
            return;
        }
        let Some(job) = self.job.take() else { return };
        match job.handle.map(|h| h.join()) {
            Some(Ok(Ok(r))) => {
                self.message = Some((
                    false,
                    format!(
                        "{} candidates, {} on the front",
                        r.candidates.len(),
                        r.front.len()
                    ),
                ));
                self.result = Some(Arc::new(r));
            }
            Some(Ok(Err(e))) => self.message = Some((true, format!("tune: {e}"))),
            Some(Err(_)) | None => self.message = Some((true, "tune: the tune stopped".into())),
        }
    }

    /// Draws the section for `mission`; what the gains panel should do.
    pub fn ui(&mut self, ui: &mut egui::Ui, mission: Option<&Mission>) -> Option<TuneAction> {
        self.poll();
        let mut action = None;
        // Wrapped: the panel's width is the operator's, not this row's.
        ui.horizontal_wrapped(|ui| {
            let label = ui.label("budget");
            ui.add(egui::DragValue::new(&mut self.budget).range(10..=5000))
                .labelled_by(label.id);
            ui.checkbox(&mut self.emulator, "on the emulator (3 seeds, a gust)");
        });
        ui.horizontal(|ui| match &self.job {
            Some(job) => {
                let n = job.progress.load(Ordering::Relaxed);
                ui.add(
                    egui::ProgressBar::new(n as f32 / job.budget.max(1) as f32)
                        .text(format!("{n} / {} candidates", job.budget))
                        .desired_width(220.0),
                );
                if ui.button("Cancel tune").clicked() {
                    job.cancel.store(true, Ordering::Relaxed);
                }
                ui.ctx().request_repaint();
            }
            None => {
                let start = ui.add_enabled(mission.is_some(), egui::Button::new("Start tune"));
                if start.clicked()
                    && let Some(m) = mission
                {
                    self.start(m);
                }
            }
        });
        if let Some((err, text)) = &self.message {
            let color = if *err {
                egui::Color32::from_rgb(230, 80, 70)
            } else {
                ui.visuals().text_color()
            };
            ui.colored_label(color, text);
        }
        let Some(r) = self.result.clone() else {
            return action;
        };
        // A result belongs to the mission it was tuned for: for another, it is shown but not applied.
        let current = mission.is_none_or(|m| m.name == self.for_mission);
        if current {
            ui.label(format!(
                "tuned for \"{}\"",
                crate::text::clip(&self.for_mission)
            ));
        } else {
            ui.colored_label(
                super::AMBER,
                format!(
                    "tuned for \"{}\", not the mission loaded: start a tune for this one to apply a set",
                    crate::text::clip(&self.for_mission)
                ),
            );
        }
        self.front_ui(ui, &r);
        ui.add_enabled_ui(current, |ui| {
            ui.horizontal_wrapped(|ui| {
                for p in &r.profiles {
                    let (name, i) = (p.name, p.index);
                    // A profile no better than the shipped gains on held-out flights is not offered.
                    let button = ui.add_enabled(p.kept, egui::Button::new(format!("Apply {name}")));
                    let button = if p.kept {
                        button.on_hover_text(format!("{}: {}", p.claim, p.verdict))
                    } else {
                        button.on_disabled_hover_text(format!(
                            "{}; not better than the shipped gains on held-out flights: {}",
                            p.claim, p.verdict
                        ))
                    };
                    if button.clicked() {
                        action = Some(TuneAction::Apply(
                            r.candidates[i].gains,
                            format!("tuned: {name}"),
                        ));
                    }
                }
                if let Some(i) = self.selected
                    && ui.button("Apply selected").clicked()
                {
                    action = Some(TuneAction::Apply(
                        r.candidates[i].gains,
                        "tuned: picked on the front".into(),
                    ));
                }
            })
        });
        if let Some(i) = self.selected {
            // The file field on a row of its own and the button under it: nothing is cut at the panel's edge.
            ui.horizontal(|ui| {
                let label = ui.label("profile file");
                ui.add(
                    egui::TextEdit::singleline(&mut self.profile_path)
                        .desired_width(ui.available_width()),
                )
                .labelled_by(label.id);
            });
            ui.horizontal(|ui| {
                if ui.button("Save as profile").clicked() {
                    let c = &r.candidates[i];
                    let text = format!(
                        "# A profile picked on the front of the window's tune: RMS error {:.4} m, time {:.1} s, energy {:.4} Wh.\n{}",
                        c.mean.error_m,
                        c.mean.time_s,
                        c.mean.energy_wh,
                        c.gains.to_toml()
                    );
                    let path = std::path::PathBuf::from(&self.profile_path);
                    self.message = Some(match crate::files::write_new(&path, &text) {
                        Ok(()) => (false, format!("saved {}", path.display())),
                        Err(e) => (true, format!("{}: not saved: {e}", path.display())),
                    });
                }
            });
        }
        action
    }

    /// The front as a scatter of energy against RMS error where they spread: the energy above the shipped
    /// gains' own on the same flights (mWh), against the RMS error on a logarithmic scale (mm); the shipped set
    /// (at 0 mWh) and the three profiles marked and named in the legend. The front member nearest the pointer
    /// shows its scores on hover and is picked on a click.
    fn front_ui(&mut self, ui: &mut egui::Ui, r: &tune::TuneResult) {
        let e0 = r.baseline.mean.energy_wh;
        let point = |c: &tune::Candidate| {
            [
                1e3 * (c.mean.energy_wh - e0),
                (1e3 * c.mean.error_m).max(1e-6).log10(),
            ]
        };
        let all: Vec<[f64; 2]> = r
            .candidates
            .iter()
            .filter(|c| c.failed.is_none())
            .map(point)
            .collect();
        let front: Vec<[f64; 2]> = r.front.iter().map(|&i| point(&r.candidates[i])).collect();
        // Headroom above the data for the legend, so that it covers none of it.
        let (lo, hi) = all
            .iter()
            .chain(std::iter::once(&point(&r.baseline)))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[1]), hi.max(p[1]))
            });
        let headroom = hi + 0.9 * (hi - lo).max(0.2);
        let plot = Plot::new("tune-front")
            .height(190.0)
            .include_y(headroom)
            // Room for the axis's title and its labels (the title was clipped).
            .y_axis_min_width(38.0)
            .x_axis_label("energy above the shipped gains' (mWh)")
            .y_axis_label("RMS error (mm, log scale)")
            .y_axis_formatter(|mark, _| {
                let mm = 10f64.powf(mark.value);
                if mm >= 1.0 {
                    format!("{mm:.0}")
                } else {
                    format!("{mm:.2}")
                }
            })
            .legend(
                Legend::default()
                    .position(egui_plot::Corner::LeftTop)
                    .background_alpha(0.6),
            )
            .allow_scroll(false)
            .show(ui, |p| {
                // Grey: no profile's colour (the "fast" red was nearly the default's).
                p.points(
                    Points::new("candidates", PlotPoints::from(all))
                        .radius(1.5)
                        .color(egui::Color32::from_gray(150)),
                );
                p.points(
                    Points::new("Pareto front", PlotPoints::from(front))
                        .radius(3.5)
                        .color(egui::Color32::from_rgb(255, 170, 0)),
                );
                p.points(
                    Points::new("shipped gains", PlotPoints::from(vec![point(&r.baseline)]))
                        .shape(MarkerShape::Cross)
                        .radius(6.0)
                        .color(egui::Color32::WHITE),
                );
                for (name, i, color) in r
                    .profiles
                    .iter()
                    .map(|p| (p.name, p.index, profile_color(p.name)))
                {
                    p.points(
                        Points::new(name, PlotPoints::from(vec![point(&r.candidates[i])]))
                            .shape(MarkerShape::Diamond)
                            .radius(5.0)
                            .color(color),
                    );
                }
                if let Some(i) = self.selected {
                    p.points(
                        Points::new("selected", PlotPoints::from(vec![point(&r.candidates[i])]))
                            .shape(MarkerShape::Circle)
                            .filled(false)
                            .radius(7.0)
                            .color(egui::Color32::from_rgb(60, 200, 90)),
                    );
                }
                p.pointer_coordinate()
            });
        let x0_mm = 1e3 * r.baseline.mean.error_m;
        ui.label(
            egui::RichText::new(format!(
                "the shipped gains (x = 0): {e0:.4} Wh, RMS error {x0_mm:.2} mm"
            ))
            .size(12.0),
        );
        // The front member nearest the pointer: its scores on hover, picked on a click.
        let nearest = plot.inner.and_then(|at| {
            let bounds = plot.transform.bounds();
            let (w, h) = (bounds.width().max(1e-12), bounds.height().max(1e-12));
            r.front.iter().copied().min_by(|&a, &b| {
                let d = |i: usize| {
                    let [x, y] = point(&r.candidates[i]);
                    ((x - at.x) / w).powi(2) + ((y - at.y) / h).powi(2)
                };
                d(a).total_cmp(&d(b))
            })
        });
        if let Some(i) = nearest {
            let c = &r.candidates[i];
            plot.response.clone().on_hover_text(format!(
                "RMS error {:.4} m, time {:.1} s, energy {:.4} Wh, peak {:.0} W",
                c.mean.error_m, c.mean.time_s, c.mean.energy_wh, c.mean.peak_w
            ));
            if plot.response.clicked() {
                self.selected = Some(i);
            }
        }
    }
}

/// A profile's colour on the front (the same in `tune.rrd`).
fn profile_color(name: &str) -> egui::Color32 {
    match name {
        "fast" => egui::Color32::from_rgb(230, 80, 70),
        "precise" => egui::Color32::from_rgb(200, 120, 255),
        "eco" => egui::Color32::from_rgb(80, 200, 120),
        _ => egui::Color32::from_rgb(90, 160, 255),
    }
}
