//! Compact live plots of x, z and theta against their references, from a bounded history.

use std::collections::VecDeque;

use crate::app::flight_loop::Snapshot;
use crate::link::flight::Phase;

/// A bounded history of what the window plots (the viewer and the `.rrd` keep everything).
#[derive(Debug, Clone, Default)]
pub struct History {
    /// (time s, x, z, theta, x_d, z_d, theta_d).
    pub rows: VecDeque<[f64; 7]>,
}

impl History {
    /// Rows kept: 2 minutes at 50 Hz.
    pub const CAPACITY: usize = 6000;

    /// Adds a snapshot.
    pub fn push(&mut self, s: &Snapshot) {
        let (x, z, th) = (s.estimate[0], s.estimate[1], s.estimate[2]);
        let (xd, zd, thd) = match s.tick {
            Some(t) if matches!(s.phase, Phase::Mission(_)) => (
                t.record.reference.x,
                t.record.reference.z,
                t.record.control.theta_d,
            ),
            _ => (f64::NAN, f64::NAN, f64::NAN),
        };
        if self.rows.len() == Self::CAPACITY {
            self.rows.pop_front();
        }
        self.rows.push_back([s.time_s, x, z, th, xd, zd, thd]);
    }
}

/// Compact live plots of x, z and theta against their references.
#[derive(Debug, Clone, Default)]
pub struct PlotsPanel;

impl PlotsPanel {
    /// Draws the plots.
    pub fn ui(&mut self, ui: &mut egui::Ui, history: &History) {
        let h = ((ui.available_height() - 20.0) / 3.0).max(60.0);
        for (name, i, j) in [("x (m)", 1, 4), ("z (m)", 2, 5), ("theta (rad)", 3, 6)] {
            let actual: Vec<[f64; 2]> = history.rows.iter().map(|r| [r[0], r[i]]).collect();
            let reference: Vec<[f64; 2]> = history
                .rows
                .iter()
                .filter(|r| r[j].is_finite())
                .map(|r| [r[0], r[j]])
                .collect();
            egui_plot::Plot::new(name)
                .height(h)
                .legend(egui_plot::Legend::default())
                .show(ui, |p| {
                    p.line(egui_plot::Line::new(
                        name,
                        egui_plot::PlotPoints::from(actual),
                    ));
                    p.line(egui_plot::Line::new(
                        "reference",
                        egui_plot::PlotPoints::from(reference),
                    ));
                });
        }
    }
}
