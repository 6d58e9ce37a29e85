//! The Tune section of the gains panel: `gains tune` in the background for the mission flown, its front
//! as a scatter of energy against error, a candidate's scores on hover, and the chosen one applied live
//! (through the panel's usual gain change, logged like any other) or saved as a profile.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::thread::JoinHandle;

use egui_plot::{MarkerShape, Plot, PlotPoints, Points};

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
            ui.checkbox(
                &mut self.emulator,
                "on the emulator (3 seeds, calm and gusty air)",
            );
        });
        ui.horizontal(|ui| match &self.job {
            Some(job) => {
                let n = job.progress.load(Ordering::Relaxed);
                // The bar takes what the Cancel button leaves (a fixed 220 px widened a 330 px panel by 16 px,
                // for good: a side panel keeps the width its content once took).
                let cancel_px = 100.0;
                ui.add(
                    egui::ProgressBar::new(n as f32 / job.budget.max(1) as f32)
                        .text(format!("{n} / {} candidates", job.budget))
                        .desired_width((ui.available_width() - cancel_px).max(60.0)),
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
    /// (at 0 mWh) and the profiles marked and named beside their markers, the view on the front's range. The front member nearest the pointer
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
        // The view is the front's range (with the shipped gains and the profiles): a few candidates far off
        // in energy piled the whole front up at x = 0. Those outside are counted below the plot.
        let marked: Vec<[f64; 2]> = front
            .iter()
            .copied()
            .chain(std::iter::once(point(&r.baseline)))
            .chain(r.profiles.iter().map(|p| point(&r.candidates[p.index])))
            .collect();
        let span = |k: usize, min_width: f64, margin: f64| {
            let (lo, hi) = marked
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p[k]), hi.max(p[k]))
                });
            let mid = 0.5 * (lo + hi);
            let half = (0.5 * (hi - lo)).max(0.5 * min_width) * (1.0 + margin);
            (mid - half, mid + half)
        };
        let (x0, x1) = span(0, 1e-3, 0.12);
        // Room below the lowest point and above the highest for the names beside the markers.
        let (y0, y1) = span(1, 0.1, 0.25);
        let off_view = all
            .iter()
            .filter(|p| p[0] < x0 || p[0] > x1 || p[1] < y0 || p[1] > y1)
            .count();
        // A new result is a new plot: its view starts on its own front.
        let plot = Plot::new(("tune-front", std::ptr::from_ref(r) as usize))
            .height(190.0)
            .default_x_bounds(x0, x1)
            .default_y_bounds(y0, y1)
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
                // Each profile named beside its marker; profiles on top of each other (several near x = 0,
                // the shipped gains' energy) have their names stacked downward, so that each can be read.
                let b = p.plot_bounds();
                let (w, h) = (b.width().max(1e-12), b.height().max(1e-12));
                let mut placed: Vec<[f64; 2]> = Vec::new();
                for (name, i, color) in r
                    .profiles
                    .iter()
                    .map(|p| (p.name, p.index, profile_color(p.name)))
                {
                    let at = point(&r.candidates[i]);
                    p.points(
                        Points::new(name, PlotPoints::from(vec![at]))
                            .shape(MarkerShape::Diamond)
                            .radius(5.0)
                            .color(color),
                    );
                    let near = placed
                        .iter()
                        .filter(|q| {
                            ((q[0] - at[0]) / w).abs() < 0.15 && ((q[1] - at[1]) / h).abs() < 0.08
                        })
                        .count();
                    placed.push(at);
                    // Right of the marker, or left of it in the view's right third (it was cut at the edge).
                    let left = at[0] > b.min()[0] + 0.66 * w;
                    let (dx, anchor) = if left {
                        (-0.02 * w, egui::Align2::RIGHT_CENTER)
                    } else {
                        (0.02 * w, egui::Align2::LEFT_CENTER)
                    };
                    p.text(
                        egui_plot::Text::new(
                            name,
                            egui_plot::PlotPoint::new(at[0] + dx, at[1] - 0.08 * h * near as f64),
                            egui::RichText::new(name).size(11.0),
                        )
                        .color(color)
                        .anchor(anchor),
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
        // The key, under the plot (a legend inside covered its data): the profiles are named beside their
        // markers.
        ui.horizontal_wrapped(|ui| {
            let key = |ui: &mut egui::Ui, text: &str, color: egui::Color32| {
                ui.label(egui::RichText::new(text).size(11.0).color(color));
            };
            key(ui, "• Pareto front", egui::Color32::from_rgb(255, 170, 0));
            key(ui, "• candidates", egui::Color32::from_gray(150));
            key(ui, "× shipped gains", egui::Color32::WHITE);
            if self.selected.is_some() {
                key(
                    ui,
                    "• selected (ringed)",
                    egui::Color32::from_rgb(60, 200, 90),
                );
            }
            if off_view > 0 {
                key(
                    ui,
                    &format!("{off_view} candidates beyond the front's range (drag to see them)"),
                    egui::Color32::from_gray(150),
                );
            }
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
