//! The instruments: the drone's state as numbers (position from home, speeds, heading, tilt, battery), an
//! attitude indicator (artificial horizon) and a heading dial, as QGroundControl's instrument panel and
//! tum_ardrone's state readout give them. Fixed size: nothing around it moves when a value changes.

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2, pos2, vec2};

use super::Shared;
use crate::model;

/// The instruments' figures, read from a snapshot's estimate (None while disconnected).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Readout {
    /// Position from home (where the first packet found the drone), m.
    pub x_m: f64,
    /// Lateral position from home, m.
    pub y_m: f64,
    /// Altitude, m.
    pub z_m: f64,
    /// Horizontal speed, m/s.
    pub ground_speed_mps: f64,
    /// Climb rate, m/s (+ up).
    pub climb_mps: f64,
    /// Heading, degrees from +x counter-clockwise, in [-180, 180) (as the plots draw it).
    pub heading_deg: f64,
    /// Nose-up pitch, degrees (the model's theta tilts the thrust towards +x: nose down is +theta).
    pub pitch_deg: f64,
    /// Roll, degrees (the model's phi).
    pub roll_deg: f64,
    /// Battery, percent, where the drone reports it.
    pub battery_percent: Option<f64>,
}

impl Readout {
    /// The figures of the latest snapshot, if a drone is connected.
    pub fn of(sh: &Shared<'_>) -> Option<Self> {
        let s = sh.snap.filter(|s| s.connection.is_some())?;
        Some(Self::from_estimate(
            &s.estimate,
            &s.lateral,
            s.battery_percent,
        ))
    }

    /// The figures of an estimate: its planar state, its 3-D part and the battery.
    pub fn from_estimate(e: &model::State, l: &model::Lateral, battery: Option<f64>) -> Self {
        Self {
            x_m: e[model::X],
            y_m: l[model::Y],
            z_m: e[model::Z],
            ground_speed_mps: e[model::XDOT].hypot(l[model::YDOT]),
            climb_mps: e[model::ZDOT],
            // As the plots draw it: [-180, 180).
            heading_deg: (l[model::PSI].to_degrees() + 180.0).rem_euclid(360.0) - 180.0,
            pitch_deg: -e[model::THETA].to_degrees(),
            roll_deg: l[model::PHI].to_degrees(),
            battery_percent: battery.filter(|b| b.is_finite()),
        }
    }

    /// The numbers as the panel shows them: (label, value with unit).
    pub fn rows(&self) -> [(&'static str, String); 9] {
        [
            ("x from home", format!("{:+.2} m", self.x_m)),
            ("y from home", format!("{:+.2} m", self.y_m)),
            ("altitude", format!("{:.2} m", self.z_m)),
            ("speed", format!("{:.2} m/s", self.ground_speed_mps)),
            ("climb", format!("{:+.2} m/s", self.climb_mps)),
            ("heading", format!("{:.0} deg", self.heading_deg)),
            ("pitch", format!("{:+.1} deg", self.pitch_deg)),
            ("roll", format!("{:+.1} deg", self.roll_deg)),
            (
                "battery",
                self.battery_percent
                    .map_or("-".into(), |b| format!("{b:.0} %")),
            ),
        ]
    }
}

/// The instruments panel.
#[derive(Debug, Clone, Default)]
pub struct InstrumentsPanel {
    /// What was drawn last (for tests and screenshots).
    pub shown: Option<Readout>,
}

/// The side of each dial, px.
const DIAL_PX: f32 = 96.0;

impl InstrumentsPanel {
    /// Draws the dials and the numbers.
    pub fn ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        let r = Readout::of(sh);
        self.shown = r;
        ui.strong("Instruments");
        ui.horizontal(|ui| {
            attitude(ui, r.map(|r| (r.pitch_deg, r.roll_deg)));
            heading_dial(ui, r.map(|r| r.heading_deg));
        });
        egui::Grid::new("instruments")
            .num_columns(4)
            .spacing([8.0, 2.0])
            .show(ui, |ui| {
                let rows = r.map(|r| r.rows());
                // Not "x" or "y" alone: those name the editor's fields.
                let labels = [
                    "x from home",
                    "y from home",
                    "altitude",
                    "speed",
                    "climb",
                    "heading",
                    "pitch",
                    "roll",
                    "battery",
                ];
                for (k, label) in labels.iter().enumerate() {
                    ui.label(*label);
                    let value = rows.as_ref().map_or("-".into(), |r| r[k].1.clone());
                    // Fixed width: a value that grows a digit moves nothing.
                    ui.add_sized(
                        [72.0, 14.0],
                        egui::Label::new(egui::RichText::new(value).monospace()),
                    );
                    if k % 2 == 1 {
                        ui.end_row();
                    }
                }
                ui.end_row();
            });
    }
}

/// A square dial's rect, allocated.
fn dial(ui: &mut egui::Ui) -> (Rect, egui::Painter) {
    let (rect, _) = ui.allocate_exact_size(Vec2::splat(DIAL_PX), Sense::hover());
    (rect, ui.painter_at(rect))
}

/// The artificial horizon: sky above, ground below, the line tilted by the roll and moved by the pitch
/// (2 px per degree), the aircraft's symbol fixed at the centre.
fn attitude(ui: &mut egui::Ui, pitch_roll_deg: Option<(f64, f64)>) {
    let (rect, painter) = dial(ui);
    let c = rect.center();
    let radius = DIAL_PX / 2.0 - 2.0;
    painter.circle_filled(c, radius, Color32::from_gray(40));
    if let Some((pitch, roll)) = pitch_roll_deg {
        let (s, co) = (roll as f32).to_radians().sin_cos();
        // The horizon's direction (across) and its normal (up), turned by the roll.
        let across = vec2(co, s);
        let up = vec2(s, -co);
        let offset = (pitch as f32 * 2.0).clamp(-radius, radius);
        let mid = c - up * offset;
        // The ground: the half-disc below the horizon, drawn as a fan of points on the circle.
        let mut ground = Vec::new();
        let steps = 48;
        for k in 0..=steps {
            let a = k as f32 / steps as f32 * std::f32::consts::TAU;
            let p = c + vec2(a.cos(), a.sin()) * radius;
            if (p - mid).dot(up) <= 0.0 {
                ground.push(p);
            }
        }
        let sky = Color32::from_rgb(70, 130, 200);
        let earth = Color32::from_rgb(140, 100, 60);
        painter.circle_filled(c, radius, sky);
        if ground.len() >= 2 {
            // The chord where the horizon meets the circle closes the ground's shape.
            let d = (radius * radius - offset * offset).max(0.0).sqrt();
            let (a, b) = (mid - across * d, mid + across * d);
            let mut shape = vec![a];
            shape.extend(sorted_around(&ground, c, a));
            shape.push(b);
            painter.add(egui::Shape::convex_polygon(shape, earth, Stroke::NONE));
        }
        painter.line_segment(
            [mid - across * radius, mid + across * radius],
            Stroke::new(1.5, Color32::WHITE),
        );
    }
    // The aircraft: a fixed W at the centre.
    let w = Stroke::new(2.5, Color32::YELLOW);
    painter.line_segment([c + vec2(-28.0, 0.0), c + vec2(-10.0, 0.0)], w);
    painter.line_segment([c + vec2(10.0, 0.0), c + vec2(28.0, 0.0)], w);
    painter.circle_filled(c, 2.5, Color32::YELLOW);
    painter.circle_stroke(c, radius, Stroke::new(1.0, Color32::GRAY));
}

/// `points` on a circle about `c`, ordered going round from `start` the way that passes under the horizon
/// first (decreasing screen angle: from the chord's left end down to its right end), so that the chord and
/// the arc make one convex shape.
fn sorted_around(points: &[Pos2], c: Pos2, start: Pos2) -> Vec<Pos2> {
    let a0 = (start - c).angle();
    let mut v: Vec<(f32, Pos2)> = points
        .iter()
        .map(|p| {
            (
                (a0 - (*p - c).angle()).rem_euclid(std::f32::consts::TAU),
                *p,
            )
        })
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v.into_iter().map(|(_, p)| p).collect()
}

/// The heading dial: the world's +x to the right and +y up (as the top view draws them), the nose's
/// direction as an arrow, the figure in degrees beneath.
fn heading_dial(ui: &mut egui::Ui, heading_deg: Option<f64>) {
    let (rect, painter) = dial(ui);
    let c = rect.center();
    let radius = DIAL_PX / 2.0 - 2.0;
    painter.circle_filled(c, radius, Color32::from_gray(30));
    painter.circle_stroke(c, radius, Stroke::new(1.0, Color32::GRAY));
    let font = egui::FontId::proportional(10.0);
    for (label, a_deg) in [("+x", 0.0f32), ("+y", 90.0), ("-x", 180.0), ("-y", 270.0)] {
        let a = a_deg.to_radians();
        let p = c + vec2(a.cos(), -a.sin()) * (radius - 9.0);
        painter.text(
            p,
            egui::Align2::CENTER_CENTER,
            label,
            font.clone(),
            Color32::LIGHT_GRAY,
        );
    }
    for k in 0..36 {
        let a = (k as f32 * 10.0).to_radians();
        let dir = vec2(a.cos(), -a.sin());
        let inner = if k % 9 == 0 {
            radius - 18.0
        } else {
            radius - 4.0
        };
        if k % 9 != 0 {
            painter.line_segment(
                [c + dir * inner, c + dir * radius],
                Stroke::new(1.0, Color32::DARK_GRAY),
            );
        }
    }
    if let Some(h) = heading_deg {
        let a = (h as f32).to_radians();
        let dir = vec2(a.cos(), -a.sin());
        let tip = c + dir * (radius - 20.0);
        painter.arrow(
            c - dir * 14.0,
            tip - (c - dir * 14.0),
            Stroke::new(2.5, Color32::YELLOW),
        );
        // The figure on the side the arrow does not point to.
        let side = if dir.y > 0.0 { -1.0 } else { 1.0 };
        painter.text(
            pos2(c.x, c.y + side * 16.0),
            egui::Align2::CENTER_CENTER,
            format!("{h:.0} deg"),
            font,
            Color32::WHITE,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_readout_turns_the_models_angles_into_an_operators() {
        let e = model::State::new(1.0, 1.2, 0.1, 0.3, -0.1, 0.0);
        let mut l = model::Lateral::zeros();
        (l[model::Y], l[model::YDOT]) = (-0.5, 0.4);
        // 270 deg as the estimate may carry it: read as -90, as the plots draw it.
        (l[model::PSI], l[model::PHI]) = (1.5 * std::f64::consts::PI, 2f64.to_radians());
        let r = Readout::from_estimate(&e, &l, Some(f64::NAN));
        let rows = r.rows().map(|(_, v)| v);
        assert_eq!(
            rows,
            [
                "+1.00 m",
                "-0.50 m",
                "1.20 m",
                "0.50 m/s",
                "-0.10 m/s",
                "-90 deg",
                "-5.7 deg",
                "+2.0 deg",
                "-"
            ]
            .map(String::from)
        );
    }
}
