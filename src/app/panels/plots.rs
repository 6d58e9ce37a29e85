//! Compact live plots of x, z and theta against their references (and, in a 3-D mission, y and psi), on the
//! session clock, from a bounded history.

use std::collections::VecDeque;

use egui::Color32;

use crate::app::flight_loop::Snapshot;

/// A bounded history of what the window plots (the viewer and the `.rrd` keep everything).
#[derive(Debug, Clone, Default)]
pub struct History {
    /// (session time s, x, z, theta, x_d, z_d, theta_d, y, psi, y_d, psi_d); references are NaN outside a
    /// mission's ticks.
    pub rows: VecDeque<[f64; 11]>,
    /// Whether the latest snapshot flew a 3-D mission (its y and psi are plotted too).
    pub three_d: bool,
}

impl History {
    /// Rows kept: 2 minutes at 50 Hz.
    pub const CAPACITY: usize = 6000;

    /// Adds a snapshot.
    pub fn push(&mut self, s: &Snapshot) {
        let (x, z, th) = (s.estimate[0], s.estimate[1], s.estimate[2]);
        let (xd, zd, thd, yd, psi_d) = match s.tick {
            Some(t) if s.progress.is_some() => (
                t.record.reference.x,
                t.record.reference.z,
                t.record.control.theta_d,
                t.record.reference.y,
                crate::model::wrap_pi(t.record.reference.psi),
            ),
            _ => (f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN),
        };
        let (y, psi) = (s.lateral[crate::model::Y], s.lateral[crate::model::PSI]);
        self.three_d = s.mission.switching.is_some();
        if self.rows.back().is_some_and(|r| s.session_s < r[0]) {
            return;
        }
        if self.rows.len() == Self::CAPACITY {
            self.rows.pop_front();
        }
        self.rows
            .push_back([s.session_s, x, z, th, xd, zd, thd, y, psi, yd, psi_d]);
    }
}

/// The colour of the measured (estimated) signal.
pub const ACTUAL: Color32 = Color32::from_rgb(90, 170, 255);
/// The colour of the reference.
pub const REFERENCE: Color32 = Color32::from_rgb(255, 150, 60);

/// Compact live plots of x, z and theta against their references.
#[derive(Debug, Clone, Default)]
pub struct PlotsPanel;

impl PlotsPanel {
    /// Seconds shown: the latest minute.
    pub const WINDOW_S: f64 = 60.0;

    /// Draws the plots.
    pub fn ui(&mut self, ui: &mut egui::Ui, history: &History) {
        // The legend sits above the plots, off the data.
        ui.horizontal(|ui| {
            ui.colored_label(ACTUAL, "— estimate");
            ui.colored_label(REFERENCE, "— reference (theta: theta_d)");
        });
        let deg = 180.0 / std::f64::consts::PI;
        let mut plots = vec![
            ("x (m)", 1, 4, 1.0, 0.5),
            ("z (m)", 2, 5, 1.0, 0.5),
            ("theta (deg)", 3, 6, deg, 3.0),
        ];
        if history.three_d {
            plots.extend([("y (m)", 7, 9, 1.0, 0.5), ("psi (deg)", 8, 10, deg, 10.0)]);
        }
        let h = ((ui.available_height() - 10.0) / plots.len() as f32).max(90.0);
        let latest = history.rows.back().map_or(0.0, |r| r[0]);
        let earliest = history
            .rows
            .front()
            .map_or(0.0, |r| r[0])
            .max(latest - Self::WINDOW_S);
        for (name, i, j, scale, span) in plots {
            let rows = history.rows.iter().filter(|r| r[0] >= earliest);
            let mut actual: Vec<[f64; 2]> = rows.clone().map(|r| [r[0], r[i] * scale]).collect();
            let mut reference: Vec<[f64; 2]> = rows
                .filter(|r| r[j].is_finite())
                .map(|r| [r[0], r[j] * scale])
                .collect();
            if name.starts_with("psi") {
                // Headings unwrapped, so that a turn through +-180 deg draws as one curve.
                unwrap_deg(&mut actual);
                unwrap_deg(&mut reference);
            }
            let centre = actual.last().map_or(0.0, |p| p[1]);
            egui_plot::Plot::new(name)
                .height(h)
                .x_axis_label("session time (s)")
                .y_axis_label(name)
                .y_axis_min_width(44.0)
                .x_grid_spacer(egui_plot::uniform_grid_spacer(|g| steps(g, 70.0)))
                .y_grid_spacer(egui_plot::uniform_grid_spacer(|g| steps(g, 21.0)))
                .x_axis_formatter(|m, _| trim(m.value))
                .y_axis_formatter(|m, _| trim(m.value))
                .include_x(earliest)
                .include_x(latest.max(earliest + 10.0))
                .include_y(centre - span)
                .include_y(centre + span)
                .link_axis("plots", [true, false])
                .allow_scroll(false)
                .show(ui, |p| {
                    p.line(
                        egui_plot::Line::new("estimate", egui_plot::PlotPoints::from(actual))
                            .color(ACTUAL),
                    );
                    p.line(
                        egui_plot::Line::new("reference", egui_plot::PlotPoints::from(reference))
                            .color(REFERENCE),
                    );
                });
        }
    }
}

/// Unwraps a series of angles in degrees: each point within 180 deg of the one before it.
fn unwrap_deg(points: &mut [[f64; 2]]) {
    for k in 1..points.len() {
        let (prev, cur) = (points[k - 1][1], points[k][1]);
        if prev.is_finite() && cur.is_finite() {
            points[k][1] = prev + (cur - prev + 180.0).rem_euclid(360.0) - 180.0;
        }
    }
    // Shifted by whole turns so that the latest heading reads in [-180, 180) as the instruments say it,
    // whatever heading the visible minute began at (-90 deg, never 270 in flight and -90 after).
    if let Some(last) = points.iter().rev().map(|p| p[1]).find(|v| v.is_finite()) {
        let shift = (last + 180.0).rem_euclid(360.0) - 180.0 - last;
        points.iter_mut().for_each(|p| p[1] += shift);
    }
}

/// A tick label with as many decimals as it needs (at most 3).
fn trim(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// Grid steps whose finest still leaves `label_px` between tick labels (egui_plot hides labels closer than
/// 20 px on y and 60 px on x, which left theta's axis with a lone "0"): 1, 2 or 5 times a power of ten.
fn steps(g: egui_plot::GridInput, label_px: f64) -> [f64; 3] {
    // The base step is the value of the plot's minimal grid spacing, 8 px.
    let want = g.base_step_size * label_px / 8.0;
    let p = 10f64.powf(want.log10().floor());
    let fine = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= want)
        .unwrap_or(10.0 * p);
    [fine, fine * 5.0, fine * 10.0]
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_heading_through_180_is_one_curve_ending_where_the_instruments_read() {
        let mut p = [[0.0, 170.0], [1.0, -170.0], [2.0, -90.0]];
        super::unwrap_deg(&mut p);
        assert_eq!(p.map(|q| q[1]), [-190.0, -170.0, -90.0]);
    }
}
