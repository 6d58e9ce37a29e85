//! The top view of a 3-D mission (x right, y up, seen from above), beside the XZ canvas: the planned path,
//! each set-point with its acceptance circle and the heading it is flown with, the path flown and the drone
//! with its heading. Drag a waypoint to move it in x and y (the side view moves it in z), click one to
//! select it.

use egui::{Color32, Pos2};
use egui_plot::{Arrows, Line, Plot, PlotPoint, PlotPoints, Points};

use super::canvas::Grab;
use super::mission_editor::Editor;
use super::panels::History;
use crate::mission::{Mission, Piece};

/// The top view and its interaction state.
#[derive(Debug, Clone, Default)]
pub struct TopView {
    grab: Grab,
    /// Where each of the draft's waypoints was drawn last, on the screen (tests use it to place drags).
    pub waypoints_on_screen: Vec<Pos2>,
}

/// The selected waypoint's colour.
const SELECTED: Color32 = Color32::from_rgb(255, 255, 255);

/// The planned path's colour.
const PLAN: Color32 = Color32::from_rgb(136, 136, 255);
/// The set-points'.
const POINT: Color32 = Color32::from_rgb(255, 170, 0);
/// The flown path's and the drone's.
const FLOWN: Color32 = Color32::from_rgb(48, 192, 80);

impl TopView {
    /// Draws the view: `preview` the mission being edited (compiled), `drone` the estimate `(x, y, psi)`;
    /// drags and clicks edit `editor`'s draft.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        editor: &mut Editor,
        preview: Option<&Mission>,
        history: &History,
        drone: Option<(f64, f64, f64)>,
        height: f32,
    ) {
        let draft: Vec<[f64; 2]> = editor.draft.waypoints.iter().map(|w| [w.x, w.y]).collect();
        let selected = editor.selected.and_then(|i| draft.get(i).copied());
        let response = Plot::new("top view")
            .height(height)
            .data_aspect(1.0)
            .x_axis_label("x (m)")
            .y_axis_label("y (m)")
            .allow_scroll(false)
            // A drag moves a waypoint, not the view (a double click still resets it).
            .allow_drag(false)
            .show(ui, |p| {
                if let Some(s) = selected {
                    p.points(
                        Points::new("selected", PlotPoints::from(vec![s]))
                            .radius(6.0)
                            .color(SELECTED),
                    );
                }
                if let Some(m) = preview {
                    let path: Vec<[f64; 2]> =
                        m.path_3d(0.1).into_iter().map(|(x, y, _)| [x, y]).collect();
                    p.line(Line::new("plan", PlotPoints::from(path)).color(PLAN));
                    let r = m.acceptance_radius_m();
                    for (k, (&(x, _), &y)) in m.waypoints.iter().zip(&m.waypoints_y).enumerate() {
                        let circle: Vec<[f64; 2]> = (0..=32)
                            .map(|i| {
                                let a = i as f64 * std::f64::consts::TAU / 32.0;
                                [x + r * a.cos(), y + r * a.sin()]
                            })
                            .collect();
                        p.line(
                            Line::new(format!("point {}", k + 1), PlotPoints::from(circle))
                                .color(POINT),
                        );
                    }
                    let pts: Vec<[f64; 2]> = m
                        .waypoints
                        .iter()
                        .zip(&m.waypoints_y)
                        .map(|(&(x, _), &y)| [x, y])
                        .collect();
                    p.points(
                        Points::new("set-points", PlotPoints::from(pts))
                            .radius(3.0)
                            .color(POINT),
                    );
                    let (tails, tips) = headings(m);
                    p.arrows(
                        Arrows::new("heading", PlotPoints::from(tails), PlotPoints::from(tips))
                            .color(POINT),
                    );
                }
                let flown: Vec<[f64; 2]> = history
                    .rows
                    .iter()
                    .filter(|r| r[1].is_finite() && r[7].is_finite())
                    .map(|r| [r[1], r[7]])
                    .collect();
                p.line(Line::new("flown", PlotPoints::from(flown)).color(FLOWN));
                if let Some((x, y, psi)) = drone {
                    let tip = [x + 0.4 * psi.cos(), y + 0.4 * psi.sin()];
                    p.points(
                        Points::new("drone", PlotPoints::from(vec![[x, y]]))
                            .radius(5.0)
                            .color(FLOWN),
                    );
                    p.arrows(
                        Arrows::new(
                            "drone heading",
                            PlotPoints::from(vec![[x, y]]),
                            PlotPoints::from(vec![tip]),
                        )
                        .color(FLOWN),
                    );
                }
            });
        let t = response.transform;
        self.waypoints_on_screen = draft
            .iter()
            .map(|&[x, y]| t.position_from_point(&PlotPoint::new(x, y)))
            .collect();
        self.interact(ui, &response.response, &t, editor);
    }

    /// A drag grabs the waypoint under the point where the button went down and moves it in x and y; a click
    /// selects the waypoint under it.
    fn interact(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        t: &egui_plot::PlotTransform,
        editor: &mut Editor,
    ) {
        if let Some((i, pos)) = self
            .grab
            .drag(ui, response, &self.waypoints_on_screen, editor)
        {
            // To the centimetre, as the side view places points: the file gets 3.0, not 2.9999998.
            let p = t.value_from_position(pos);
            editor.move_xy(
                i,
                super::canvas::round_cm(p.x),
                super::canvas::round_cm(p.y),
            );
        }
        if response.clicked()
            && let Some(pos) = response.interact_pointer_pos()
            && let Some(i) = Grab::nearest(&self.waypoints_on_screen, pos)
        {
            editor.selected = Some(i);
        }
    }
}

/// Per set-point hold, an arrow of 0.3 m along the heading it is flown with: its fixed heading, or the line
/// of sight of the leg that reaches it (none where no leg moves horizontally to it).
fn headings(m: &Mission) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let (mut tails, mut tips) = (Vec::new(), Vec::new());
    let mut from = (m.start.0, m.start_y);
    let mut leg: Option<f64> = None;
    for p in &m.pieces {
        let (x, y) = match p.piece {
            Piece::Hold { x, y, .. } => (x, y),
            Piece::Move { to, y, .. } => (to.0, y.1),
            _ => continue,
        };
        if (x - from.0).hypot(y - from.1) > 1e-6 {
            leg = Some((y - from.1).atan2(x - from.0));
            from = (x, y);
        }
        if p.is_setpoint
            && let Some(h) = p.heading.or(leg)
        {
            tails.push([x, y]);
            tips.push([x + 0.3 * h.cos(), y + 0.3 * h.sin()]);
        }
    }
    (tails, tips)
}
