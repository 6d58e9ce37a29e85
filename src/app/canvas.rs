//! The side view: the planned path, the waypoints, the drone and its trail, drawn with egui's painter in a
//! vertical plane (the XZ plane for a planar mission; for a 3-D mission the plane of the leg being edited).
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

/// The vertical plane the side view shows: a world point `(x, y)` is drawn at `s = x cos(h) + y sin(h)`
/// across (the view's "x"), its z up. A planar mission's is the XZ plane (`h = 0`, `s = x`); a 3-D
/// mission's is the plane of the leg being edited, so that a leg along y is not seen end-on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// The plane's heading, rad counter-clockwise from +x (the direction in which `s` grows).
    pub heading_rad: f64,
    /// Its signed distance from the world's origin along the normal `(-sin h, cos h)`, m.
    pub offset_m: f64,
    /// The waypoint whose leg it is (the leg that reaches it), or `None`.
    pub leg_to: Option<usize>,
}

impl Default for Plane {
    fn default() -> Self {
        Self::XZ
    }
}

impl Plane {
    /// The XZ plane.
    pub const XZ: Self = Self {
        heading_rad: 0.0,
        offset_m: 0.0,
        leg_to: None,
    };

    /// The plane through `(x, y)` at `heading_rad`.
    pub fn through(x: f64, y: f64, heading_rad: f64, leg_to: Option<usize>) -> Self {
        let (s, c) = heading_rad.sin_cos();
        Self {
            heading_rad,
            offset_m: -x * s + y * c,
            leg_to,
        }
    }

    /// Where `(x, y)` is drawn across the view (its projection on the plane), m. `y` does not count in the
    /// XZ plane (where a planar flight's y may be unknown).
    pub fn s(&self, x: f64, y: f64) -> f64 {
        if self.heading_rad == 0.0 {
            return x;
        }
        let (sn, c) = self.heading_rad.sin_cos();
        x * c + y * sn
    }

    /// The world point `(x, y)` in the plane at `s` across.
    pub fn xy(&self, s: f64) -> (f64, f64) {
        let (sn, c) = self.heading_rad.sin_cos();
        (s * c - self.offset_m * sn, s * sn + self.offset_m * c)
    }

    /// A 3-D mission's side-view plane: that of the horizontal leg that reaches the selected waypoint (from
    /// the one before it, or from the start), else the leg that leaves it; with nothing selected the first
    /// ellipse's plane, else the draft's first horizontal leg; the XZ plane where there is none.
    pub fn of_leg(editor: &Editor, preview: Option<&Mission>) -> Self {
        let start = preview.map_or((0.0, 0.0), |m| (m.start.0, m.start_y));
        let mut vertices = vec![start];
        vertices.extend(editor.draft.waypoints.iter().map(|w| (w.x, w.y)));
        // Leg k reaches waypoint k: from vertex k to vertex k + 1.
        let leg = |k: usize| -> Option<Self> {
            let (a, b) = (*vertices.get(k)?, *vertices.get(k + 1)?);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            (dx.hypot(dy) > 1e-3).then(|| Self::through(a.0, a.1, dy.atan2(dx), Some(k)))
        };
        if let Some(i) = editor.selected
            && let Some(p) = leg(i).or_else(|| leg(i + 1))
        {
            return p;
        }
        let ellipse = preview.and_then(|m| {
            m.pieces.iter().find_map(|p| match p.piece {
                crate::mission::Piece::Ellipse {
                    center,
                    center_y,
                    heading,
                    ..
                } => Some(Self::through(center.0, center_y, heading, None)),
                _ => None,
            })
        });
        ellipse
            .or_else(|| (0..vertices.len()).find_map(leg))
            .unwrap_or(Self::XZ)
    }

    /// What the view's horizontal axis is, for its caption.
    pub fn caption(&self) -> String {
        let deg = self.heading_rad.to_degrees();
        match self.leg_to {
            Some(k) => format!("side view along the leg to point {} ({deg:.0} deg)", k + 1),
            None => format!("side view in the plane at {deg:.0} deg"),
        }
    }
}

/// The drone as the side view draws it: its estimated position and pitch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drawn {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// z, m.
    pub z: f64,
    /// Pitch, rad.
    pub theta: f64,
}

/// The canvas and its interaction state.
#[derive(Debug, Clone, Default)]
pub struct XzCanvas {
    /// What it shows.
    pub view: View,
    /// The vertical plane it last showed (tests use it to place drags).
    pub plane: Plane,
    /// The rectangle it last drew in (tests use it to place clicks).
    pub rect: Option<Rect>,
    grab: Grab,
    /// Whether a drone in the air can be sent to a point (the window sets it each frame).
    pub can_go_here: bool,
    /// Where the last right-click was, in the world (x, y, z), while its menu is open.
    go_here_menu: Option<(f64, f64, f64)>,
    /// A point the operator confirmed in the menu, for the window to send (taken once).
    pub go_here: Option<(f64, f64, f64)>,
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

    /// Draws the canvas: `preview` is the editor's draft compiled (if valid), `drone` the estimate.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        editor: &mut Editor,
        preview: Option<&Mission>,
        stale: bool,
        history: &History,
        drone: Option<Drawn>,
    ) {
        let three_d = preview.is_some_and(|m| m.switching.is_some());
        // A 3-D mission's side view shares the width with the top view: taller for its width, so that its
        // points' labels do not crowd (170 px tall at 1280 x 800 before).
        let aspect = if three_d { 0.62 } else { 0.42 };
        let size = Vec2::new(
            ui.available_width(),
            (ui.available_width() * aspect)
                .min(ui.available_height())
                .max(120.0),
        );
        let (response, painter) = ui.allocate_painter(size, Sense::click_and_drag());
        let rect = response.rect;
        self.rect = Some(rect);
        self.plane = if three_d {
            Plane::of_leg(editor, preview)
        } else {
            Plane::XZ
        };
        let (v, plane) = (self.view, self.plane);
        painter.rect_filled(rect, 4.0, Color32::from_gray(24));
        draw_grid(&painter, v, rect, three_d);
        if three_d {
            painter.text(
                rect.right_top() + Vec2::new(-8.0, 6.0),
                egui::Align2::RIGHT_TOP,
                plane.caption(),
                egui::FontId::proportional(11.0),
                Color32::from_gray(170),
            );
        }
        if let Some(m) = preview {
            draw_plan(&painter, v, plane, rect, m, stale);
        }
        draw_flown(&painter, v, plane, rect, editor, history, drone);
        self.interact(ui, &response, editor, three_d);
        self.go_here_menu(&response, drone, three_d);
    }

    /// A right-click in flight opens a menu naming the point under it; its button, the operator's
    /// confirmation, hands the point to the window ([`Self::go_here`]). In the XZ plane the drone keeps its
    /// y; in a leg's plane the point is on that plane. Altitudes to the decimetre, positions to the
    /// centimetre.
    fn go_here_menu(&mut self, response: &egui::Response, drone: Option<Drawn>, three_d: bool) {
        if !self.can_go_here {
            self.go_here_menu = None;
            return;
        }
        if response.secondary_clicked()
            && let Some(pos) = response.interact_pointer_pos()
        {
            let (across, z) = self.view.to_world(response.rect, pos);
            let (x, y) = if three_d {
                self.plane.xy(across)
            } else {
                (across, drone.map_or(0.0, |d| d.y))
            };
            // `+ 0.0`: a drone's y of -0.001 m reads 0.00, not -0.00.
            self.go_here_menu = Some((
                round_cm(x) + 0.0,
                round_cm(y) + 0.0,
                (z * 10.0).round() / 10.0 + 0.0,
            ));
        }
        let Some((x, y, z)) = self.go_here_menu else {
            return;
        };
        response.context_menu(|ui| {
            ui.label(format!("x {x:.2} m, y {y:.2} m, z {z:.1} m"));
            if ui
                .button("Go here")
                .on_hover_text(
                    "The drone flies there from where it is, by a smooth move under the controller, and \
                     holds it; the mission flown is replaced",
                )
                .clicked()
            {
                self.go_here = Some((x, y, z));
                ui.close();
            }
            if ui.button("Cancel").clicked() {
                ui.close();
            }
        });
    }

    /// Clicks and drags: a drag grabs the waypoint under the point where the button went down and moves it
    /// (in a 3-D mission only in z: x and y are the top view's); a click selects the waypoint under it, or
    /// adds one there (to the decimetre; in a 3-D mission on the line of the leg shown, after the last point).
    fn interact(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        editor: &mut Editor,
        three_d: bool,
    ) {
        let (v, rect, plane) = (self.view, response.rect, self.plane);
        let on_screen: Vec<Pos2> = editor
            .draft
            .waypoints
            .iter()
            .map(|w| v.to_screen(rect, plane.s(w.x, w.y), w.z))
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
                    let (across, z) = v.to_world(rect, pos);
                    let z = (z * 10.0).round() / 10.0;
                    if three_d {
                        let (x, y) = plane.xy(across);
                        editor.add_xyz(round_cm(x), round_cm(y), z);
                    } else {
                        editor.add((across * 10.0).round() / 10.0, z);
                    }
                }
            }
        }
    }
}

/// To the centimetre (a point placed on a leg's line keeps it within a centimetre).
pub(crate) fn round_cm(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

/// The ground and a 1 m grid with its labels (`x` across in the XZ plane, `s` in a leg's plane).
fn draw_grid(painter: &egui::Painter, v: View, rect: Rect, three_d: bool) {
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
                if three_d { "s 0 m" } else { "x 0 m" }.to_owned()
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
fn draw_plan(painter: &egui::Painter, v: View, plane: Plane, rect: Rect, m: &Mission, stale: bool) {
    let path: Vec<Pos2> = m
        .path_3d(0.25)
        .into_iter()
        .map(|(x, y, z)| v.to_screen(rect, plane.s(x, y), z))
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
        if let (Some(a), crate::mission::Piece::Hold { x, z, y }) = (p.arrival, p.piece) {
            let r = (a.radius_m * v.scale(rect).0) as f32;
            let c = v.to_screen(rect, plane.s(x, y), z);
            let stroke = Stroke::new(1.0, Color32::from_rgb(255, 220, 120));
            painter.circle_stroke(c, r.max(9.0), stroke);
            // Right of the point, or left of it near the canvas's right edge (a label was cut there).
            let (offset, align) = if c.x > rect.right() - 70.0 {
                (Vec2::new(-8.0, 4.0), egui::Align2::RIGHT_TOP)
            } else {
                (Vec2::new(8.0, 4.0), egui::Align2::LEFT_TOP)
            };
            painter.text(
                c + offset,
                align,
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
    plane: Plane,
    rect: Rect,
    editor: &Editor,
    history: &History,
    drone: Option<Drawn>,
) {
    let trail: Vec<Pos2> = history
        .rows
        .iter()
        .map(|r| (plane.s(r[1], r[7]), r[2]))
        .filter(|(across, z)| across.is_finite() && z.is_finite())
        .map(|(across, z)| v.to_screen(rect, across, z))
        .collect();
    if trail.len() > 1 {
        painter.add(egui::Shape::line(
            trail,
            Stroke::new(1.5, Color32::from_rgb(60, 200, 90)),
        ));
    }
    let mut labels: Vec<Rect> = Vec::new();
    for (i, w) in editor.draft.waypoints.iter().enumerate() {
        let p = v.to_screen(rect, plane.s(w.x, w.y), w.z);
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
    if let Some(Drawn { x, y, z, theta: th }) = drone {
        // The body, 0.52 m long, pitched by theta (positive theta tilts the thrust towards +x, or along the
        // leg the drone flies in a leg's plane).
        let c = v.to_screen(rect, plane.s(x, y), z);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::mission_editor::MissionDraft;
    use std::f64::consts::FRAC_PI_2;
    use std::path::Path;

    fn editor(file: &str) -> (Editor, Mission) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("missions")
            .join(file);
        let draft = MissionDraft::load(&path).unwrap();
        let m = draft.compile(&path).unwrap();
        (Editor::new(draft), m)
    }

    #[test]
    fn a_point_is_drawn_at_its_projection_on_the_plane_and_back() {
        // The XZ plane ignores y, which a planar flight may not know.
        assert_eq!(Plane::XZ.s(1.25, f64::NAN), 1.25);
        // The plane of the leg (3, 0) -> (3, 3): s is y, and s maps back onto the leg's line.
        let p = Plane::through(3.0, 0.0, FRAC_PI_2, Some(2));
        assert!((p.s(3.0, 2.0) - 2.0).abs() < 1e-12);
        assert!(
            (p.s(5.0, 2.0) - 2.0).abs() < 1e-12,
            "off the plane: projected"
        );
        let (x, y) = p.xy(2.0);
        assert!(
            (x - 3.0).abs() < 1e-12 && (y - 2.0).abs() < 1e-12,
            "({x}, {y})"
        );
        // A plane at 45 deg through (1, 0).
        let q = Plane::through(1.0, 0.0, FRAC_PI_2 / 2.0, None);
        let (x, y) = q.xy(q.s(2.0, 1.0));
        assert!(
            (x - 2.0).abs() < 1e-12 && (y - 1.0).abs() < 1e-12,
            "({x}, {y})"
        );
    }

    #[test]
    fn the_side_view_shows_the_leg_being_edited() {
        let (mut e, m) = editor("square3d.toml");
        // Corner 3, (3, 3), reached along +y from corner 2, (3, 0).
        e.selected = Some(2);
        let p = Plane::of_leg(&e, Some(&m));
        assert!((p.heading_rad - FRAC_PI_2).abs() < 1e-12, "{p:?}");
        assert_eq!(p.leg_to, Some(2));
        assert!((p.xy(1.0).0 - 3.0).abs() < 1e-12, "the plane holds x = 3");
        // Corner 4, (0, 3), reached along -x: s grows towards -x.
        e.selected = Some(3);
        let p = Plane::of_leg(&e, Some(&m));
        assert!((p.s(0.0, 3.0) - p.s(3.0, 3.0) - 3.0).abs() < 1e-12, "{p:?}");
        // Corner 1 is the start: no leg reaches it, the one leaving it is shown.
        e.selected = Some(0);
        let p = Plane::of_leg(&e, Some(&m));
        assert_eq!((p.heading_rad, p.leg_to), (0.0, Some(1)));
        // The ellipse's own plane when nothing is selected.
        let (e, m) = editor("ellipse45.toml");
        let p = Plane::of_leg(&e, Some(&m));
        assert!((p.heading_rad.to_degrees() - 45.0).abs() < 1e-9, "{p:?}");
        assert!(p.caption().contains("45 deg"), "{}", p.caption());
    }
}
