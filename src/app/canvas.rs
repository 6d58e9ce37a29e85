//! The XZ canvas: the planned path, the waypoints, the drone and its trail, drawn with egui's painter.
//! Click to add a waypoint, drag one to move it, click one to select it.

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};

use super::mission_editor::Editor;
use super::panels::History;
use crate::mission::Mission;

/// The world window the canvas shows, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// x range.
    pub x: (f64, f64),
    /// z range.
    pub z: (f64, f64),
}

impl Default for View {
    fn default() -> Self {
        Self {
            x: (-4.0, 4.0),
            z: (-0.3, 3.0),
        }
    }
}

impl View {
    /// Screen position of a world point in `rect` (equal scale on both axes, centred).
    pub fn to_screen(&self, rect: Rect, x: f64, z: f64) -> Pos2 {
        let (s, o) = self.scale(rect);
        Pos2::new(
            o.x + ((x - self.x.0) * s) as f32,
            o.y - ((z - self.z.0) * s) as f32,
        )
    }

    /// World point of a screen position.
    pub fn to_world(&self, rect: Rect, p: Pos2) -> (f64, f64) {
        let (s, o) = self.scale(rect);
        (
            self.x.0 + (p.x - o.x) as f64 / s,
            self.z.0 + (o.y - p.y) as f64 / s,
        )
    }

    fn scale(&self, rect: Rect) -> (f64, Pos2) {
        let w = self.x.1 - self.x.0;
        let h = self.z.1 - self.z.0;
        let s = (rect.width() as f64 / w).min(rect.height() as f64 / h);
        let used = Vec2::new((w * s) as f32, (h * s) as f32);
        let left_bottom = Pos2::new(
            rect.center().x - used.x / 2.0,
            rect.center().y + used.y / 2.0,
        );
        (s, left_bottom)
    }
}

/// The canvas and its interaction state.
#[derive(Debug, Clone, Default)]
pub struct XzCanvas {
    /// What it shows.
    pub view: View,
    /// The rectangle it last drew in (tests use it to place clicks).
    pub rect: Option<Rect>,
    grab: Grab,
}

/// A waypoint grabbed by a drag, in a view that draws the draft's waypoints (the side view, the top view).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Grab {
    dragging: Option<usize>,
}

impl Grab {
    /// The waypoint drawn nearest `pos`, within [`XzCanvas::GRAB`]; `on_screen` is where each was drawn.
    pub(crate) fn nearest(on_screen: &[Pos2], pos: Pos2) -> Option<usize> {
        on_screen
            .iter()
            .enumerate()
            .map(|(i, p)| (i, p.distance(pos)))
            .filter(|(_, d)| *d <= XzCanvas::GRAB)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// A drag grabs the waypoint under the point where the button went down (one undo step, the waypoint
    /// selected): while it lasts, the waypoint and where the pointer is.
    pub(crate) fn drag(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        on_screen: &[Pos2],
        editor: &mut Editor,
    ) -> Option<(usize, Pos2)> {
        let press_origin = ui.input(|i| i.pointer.press_origin());
        if response.drag_started()
            && let Some(pos) = press_origin.or(response.interact_pointer_pos())
            && let Some(i) = Self::nearest(on_screen, pos)
        {
            editor.checkpoint();
            editor.selected = Some(i);
            self.dragging = Some(i);
        }
        let moved = match (self.dragging, response.interact_pointer_pos()) {
            (Some(i), Some(pos)) if response.dragged() => Some((i, pos)),
            _ => None,
        };
        if response.drag_stopped() {
            self.dragging = None;
        }
        moved
    }
}

impl XzCanvas {
    /// Grab radius of a waypoint, points.
    pub const GRAB: f32 = 10.0;

    /// Draws the canvas: `preview` is the editor's draft compiled (if valid), `drone` the pose.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        editor: &mut Editor,
        preview: Option<&Mission>,
        stale: bool,
        history: &History,
        drone: Option<(f64, f64, f64)>,
    ) {
        let size = Vec2::new(
            ui.available_width(),
            (ui.available_width() * 0.42)
                .min(ui.available_height())
                .max(120.0),
        );
        let (response, painter) = ui.allocate_painter(size, Sense::click_and_drag());
        let rect = response.rect;
        self.rect = Some(rect);
        let v = self.view;
        painter.rect_filled(rect, 4.0, Color32::from_gray(24));
        draw_grid(&painter, v, rect);
        if let Some(m) = preview {
            draw_plan(&painter, v, rect, m, stale);
        }
        draw_flown(&painter, v, rect, editor, history, drone);
        let three_d = preview.is_some_and(|m| m.switching.is_some());
        self.interact(ui, &response, editor, three_d);
    }

    /// Clicks and drags: a drag grabs the waypoint under the point where the button went down and moves it
    /// (in a 3-D mission only in z: x and y are the top view's); a click selects the waypoint under it, or
    /// adds one there (to the decimetre).
    fn interact(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        editor: &mut Editor,
        three_d: bool,
    ) {
        let (v, rect) = (self.view, response.rect);
        let on_screen: Vec<Pos2> = editor
            .draft
            .waypoints
            .iter()
            .map(|w| v.to_screen(rect, w.x, w.z))
            .collect();
        if let Some((i, pos)) = self.grab.drag(ui, response, &on_screen, editor) {
            let (x, z) = v.to_world(rect, pos);
            if three_d {
                editor.move_z(i, z);
            } else {
                editor.move_to(i, x, z);
            }
        }
        if response.clicked()
            && let Some(pos) = response.interact_pointer_pos()
        {
            match Grab::nearest(&on_screen, pos) {
                Some(i) => editor.selected = Some(i),
                None => {
                    let (x, z) = v.to_world(rect, pos);
                    editor.add((x * 10.0).round() / 10.0, (z * 10.0).round() / 10.0);
                }
            }
        }
    }
}

/// The ground and a 1 m grid with its labels.
fn draw_grid(painter: &egui::Painter, v: View, rect: Rect) {
    // Ground and a 1 m grid.
    for xi in (v.x.0.ceil() as i32)..=(v.x.1.floor() as i32) {
        painter.line_segment(
            [
                v.to_screen(rect, xi as f64, v.z.0),
                v.to_screen(rect, xi as f64, v.z.1),
            ],
            Stroke::new(0.5, Color32::from_gray(50)),
        );
        painter.text(
            v.to_screen(rect, xi as f64, v.z.0) + Vec2::new(3.0, -2.0),
            egui::Align2::LEFT_BOTTOM,
            if xi == 0 {
                "x 0 m".to_owned()
            } else {
                format!("{xi}")
            },
            egui::FontId::proportional(10.0),
            Color32::from_gray(120),
        );
    }
    for zi in 1..=(v.z.1.floor() as i32) {
        painter.text(
            v.to_screen(rect, v.x.0, zi as f64) + Vec2::new(3.0, -2.0),
            egui::Align2::LEFT_BOTTOM,
            format!("z {zi} m"),
            egui::FontId::proportional(10.0),
            Color32::from_gray(120),
        );
    }
    for zi in 0..=(v.z.1.floor() as i32) {
        let c = if zi == 0 {
            Color32::from_rgb(120, 90, 60)
        } else {
            Color32::from_gray(50)
        };
        painter.line_segment(
            [
                v.to_screen(rect, v.x.0, zi as f64),
                v.to_screen(rect, v.x.1, zi as f64),
            ],
            Stroke::new(if zi == 0 { 2.0 } else { 0.5 }, c),
        );
    }
}

/// The planned path of the draft and the acceptance circle of each set-point flown "on arrival".
///
/// `stale`: the draft has an error, and the path is the last valid draft's, drawn dimmed and dashed and said so.
fn draw_plan(painter: &egui::Painter, v: View, rect: Rect, m: &Mission, stale: bool) {
    let path: Vec<Pos2> = m
        .path(0.25)
        .into_iter()
        .map(|(x, z)| v.to_screen(rect, x, z))
        .collect();
    if stale {
        painter.extend(egui::Shape::dashed_line(
            &path,
            Stroke::new(1.0, Color32::from_rgb(90, 90, 150)),
            6.0,
            4.0,
        ));
        painter.text(
            rect.left_top() + Vec2::new(8.0, 6.0),
            egui::Align2::LEFT_TOP,
            "the path of the last valid draft: the draft has an error (see the mission panel)",
            egui::FontId::proportional(12.0),
            Color32::from_rgb(255, 170, 0),
        );
    } else {
        painter.add(egui::Shape::line(
            path,
            Stroke::new(1.5, Color32::from_rgb(130, 130, 255)),
        ));
    }
    // The acceptance circle of each set-point flown "on arrival", with its radius (drawn at least just
    // outside the set-point's dot, so that a 5 cm circle stays visible).
    for p in &m.pieces {
        if let (Some(a), crate::mission::Piece::Hold { x, z, .. }) = (p.arrival, p.piece) {
            let r = (a.radius_m * v.scale(rect).0) as f32;
            let c = v.to_screen(rect, x, z);
            let stroke = Stroke::new(1.0, Color32::from_rgb(255, 220, 120));
            painter.circle_stroke(c, r.max(9.0), stroke);
            painter.text(
                c + Vec2::new(8.0, 4.0),
                egui::Align2::LEFT_TOP,
                format!("{:.0} cm, {:.0} s", a.radius_m * 100.0, a.hold_s),
                egui::FontId::proportional(10.0),
                stroke.color,
            );
        }
    }
}

/// The trail flown, the draft's waypoints (numbered, the selected one highlighted) and the drone.
fn draw_flown(
    painter: &egui::Painter,
    v: View,
    rect: Rect,
    editor: &Editor,
    history: &History,
    drone: Option<(f64, f64, f64)>,
) {
    let trail: Vec<Pos2> = history
        .rows
        .iter()
        .map(|r| v.to_screen(rect, r[1], r[2]))
        .collect();
    if trail.len() > 1 {
        painter.add(egui::Shape::line(
            trail,
            Stroke::new(1.5, Color32::from_rgb(60, 200, 90)),
        ));
    }
    let mut labels: Vec<Rect> = Vec::new();
    for (i, w) in editor.draft.waypoints.iter().enumerate() {
        let p = v.to_screen(rect, w.x, w.z);
        let selected = editor.selected == Some(i);
        painter.circle(
            p,
            6.0,
            if selected {
                Color32::from_rgb(255, 200, 0)
            } else {
                Color32::from_rgb(255, 140, 0)
            },
            Stroke::new(1.0, Color32::BLACK),
        );
        // The number beside its dot, moved round it until it overlaps no number drawn before.
        let galley = painter.layout_no_wrap(
            format!("{}", i + 1),
            egui::FontId::proportional(12.0),
            Color32::WHITE,
        );
        let size = galley.size();
        let spot = [
            Vec2::new(8.0, -8.0 - size.y),
            Vec2::new(8.0, 8.0),
            Vec2::new(-8.0 - size.x, -8.0 - size.y),
            Vec2::new(-8.0 - size.x, 8.0),
        ]
        .into_iter()
        .map(|o| Rect::from_min_size(p + o, size))
        .find(|r| !labels.iter().any(|l: &Rect| l.intersects(*r)))
        .unwrap_or_else(|| Rect::from_min_size(p + Vec2::new(8.0, -8.0 - size.y), size));
        labels.push(spot);
        painter.galley(spot.min, galley, Color32::WHITE);
    }
    if let Some((x, z, th)) = drone {
        // The body, 0.52 m long, pitched by theta (positive theta tilts the thrust towards +x).
        let c = v.to_screen(rect, x, z);
        let half = (0.26 * v.scale(rect).0) as f32;
        let d = Vec2::new(half * th.cos() as f32, half * th.sin() as f32);
        painter.line_segment(
            [c - d, c + d],
            Stroke::new(4.0, Color32::from_rgb(40, 220, 80)),
        );
        let up = Vec2::new(th.sin() as f32, -(th.cos() as f32)) * 12.0;
        painter.arrow(c, up, Stroke::new(1.5, Color32::WHITE));
    }
}
