//! The camera panel: the drone's picture (decoded off the GUI thread, see [`crate::app::camera_feed`]) in a
//! corner of the XZ view or swapped with it, as QGroundControl's picture-in-picture; its frame rate, bit rate
//! and latency on it; an optional overlay (the horizon from pitch and roll, heading, altitude); a PNG
//! snapshot that never replaces a file; the front/bottom camera switch.

use std::path::{Path, PathBuf};

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2, pos2, vec2};

use super::{AMBER, GREEN, Readout, Shared};
use crate::app::camera_feed::{CameraSlot, CameraStatus, Picture};
use crate::app::flight_loop::Command;
use crate::params::Camera;

/// The camera panel.
pub struct CameraPanel {
    slot: Option<CameraSlot>,
    texture: Option<egui::TextureHandle>,
    /// The picture shown (its `seq`).
    shown_seq: u64,
    /// The picture drawn last, for a snapshot.
    shown: Option<Picture>,
    /// The camera is the large view and the XZ view the small one.
    pub swapped: bool,
    /// The horizon, heading and altitude drawn over the picture.
    pub overlay: bool,
    /// Where snapshots go.
    pub snapshot_dir: PathBuf,
    /// What the last snapshot did: (saved, the words).
    pub message: Option<(bool, String)>,
    /// The camera asked for last.
    pub asked: Camera,
}

impl std::fmt::Debug for CameraPanel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraPanel")
            .field("swapped", &self.swapped)
            .field("overlay", &self.overlay)
            .field("shown_seq", &self.shown_seq)
            .finish_non_exhaustive()
    }
}

/// The bottom-right corner's share of the large view the small view takes (width).
pub const INSET_WIDTH: f32 = 0.28;

impl CameraPanel {
    /// A panel on `slot` (None: the window runs without a camera and shows none).
    pub fn new(slot: Option<CameraSlot>, snapshot_dir: PathBuf) -> Self {
        Self {
            slot,
            texture: None,
            shown_seq: 0,
            shown: None,
            swapped: false,
            overlay: true,
            snapshot_dir,
            message: None,
            asked: Camera::Front,
        }
    }

    /// Whether the window has a camera.
    pub fn enabled(&self) -> bool {
        self.slot.is_some()
    }

    /// The picture drawn last, if any.
    pub fn shown(&self) -> Option<&Picture> {
        self.shown.as_ref()
    }

    /// The status of the stream now.
    pub fn status(&self) -> CameraStatus {
        self.slot.as_ref().map(|s| s.get().1).unwrap_or_default()
    }

    /// The small view's rectangle in the corner of `big`: 16:9, [`INSET_WIDTH`] of its width.
    pub fn inset(big: Rect) -> Rect {
        let w = (big.width() * INSET_WIDTH).max(160.0);
        let h = w * 9.0 / 16.0;
        Rect::from_min_size(big.right_bottom() - vec2(w + 6.0, h + 6.0), vec2(w, h))
    }

    /// Draws the newest picture in `rect` (letterboxed), the overlay from `readout`, and its figures; the
    /// response senses a click (the small view swaps on it).
    pub fn picture(
        &mut self,
        ui: &mut egui::Ui,
        rect: Rect,
        readout: Option<Readout>,
        small: bool,
    ) -> egui::Response {
        let response = ui.interact(rect, ui.id().with("camera-picture"), Sense::click());
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 4.0, Color32::from_gray(12));
        let Some(slot) = &self.slot else {
            return response;
        };
        let (pic, status) = slot.get();
        if let Some(p) = &pic
            && p.seq != self.shown_seq
        {
            self.shown_seq = p.seq;
            match &mut self.texture {
                Some(t) => t.set(p.image.clone(), egui::TextureOptions::LINEAR),
                None => {
                    self.texture = Some(ui.ctx().load_texture(
                        "camera",
                        p.image.clone(),
                        egui::TextureOptions::LINEAR,
                    ));
                }
            }
        }
        if pic.is_none() {
            self.shown = None;
        }
        let drawn = match (&pic, &self.texture) {
            (Some(p), Some(t)) => {
                let [w, h] = p.image.size;
                let area = fit(rect.shrink(2.0), w as f32 / h.max(1) as f32);
                painter.image(
                    t.id(),
                    area,
                    Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0)),
                    Color32::WHITE,
                );
                self.shown = Some(p.clone());
                Some(area)
            }
            _ => {
                painter.text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    format!("camera: {}", status.news),
                    egui::FontId::proportional(if small { 11.0 } else { 14.0 }),
                    Color32::from_gray(180),
                );
                None
            }
        };
        if let (Some(area), Some(r), true) = (drawn, readout, self.overlay) {
            draw_overlay(&painter, area, r, self.asked, small);
        }
        // The figures, along the bottom edge.
        let font = egui::FontId::monospace(if small { 10.0 } else { 12.0 });
        painter.text(
            rect.left_bottom() + vec2(6.0, -4.0),
            egui::Align2::LEFT_BOTTOM,
            figures(&status, self.asked, small),
            font,
            if status.connected { GREEN } else { AMBER },
        );
        if small {
            painter.rect_stroke(
                rect,
                4.0,
                Stroke::new(1.0, Color32::from_gray(120)),
                egui::StrokeKind::Inside,
            );
        }
        response.on_hover_text(if small {
            "Click to swap the camera and the XZ view"
        } else {
            "The drone's camera"
        })
    }

    /// The camera's buttons: swap, overlay, snapshot, front/bottom.
    pub fn controls(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        if !self.enabled() {
            return;
        }
        ui.horizontal_wrapped(|ui| {
            ui.label("Camera:");
            let swap = if self.swapped {
                "Show the XZ view large"
            } else {
                "Show the camera large"
            };
            if ui.button(swap).clicked() {
                self.swapped = !self.swapped;
            }
            ui.checkbox(&mut self.overlay, "Overlay");
            if ui.button("Snapshot").clicked() {
                self.message = Some(match self.snapshot() {
                    Ok(p) => (true, format!("snapshot saved: {}", p.display())),
                    Err(e) => (false, format!("snapshot not saved: {e}")),
                });
            }
            for cam in [Camera::Front, Camera::Bottom] {
                let label = match cam {
                    Camera::Front => "Front camera",
                    Camera::Bottom => "Bottom camera",
                };
                if ui.selectable_label(self.asked == cam, label).clicked() && self.asked != cam {
                    self.asked = cam;
                    sh.send(Command::Camera(cam));
                }
            }
            if let Some((ok, m)) = &self.message {
                ui.colored_label(if *ok { GREEN } else { AMBER }, m);
            }
        });
    }

    /// Saves the picture shown as a PNG under a new name in the snapshot directory (never over a file).
    pub fn snapshot(&mut self) -> Result<PathBuf, String> {
        let Some(p) = &self.shown else {
            return Err("no picture from the camera yet".into());
        };
        save_png(&self.snapshot_dir, p)
    }
}

/// The largest rectangle of aspect `aspect` (w / h) centred in `r`.
fn fit(r: Rect, aspect: f32) -> Rect {
    let (w, h) = if r.width() / r.height().max(1.0) > aspect {
        (r.height() * aspect, r.height())
    } else {
        (r.width(), r.width() / aspect)
    };
    Rect::from_center_size(r.center(), vec2(w, h))
}

/// The figures line: camera, fps, bit rate, latency and decoding time.
fn figures(s: &CameraStatus, camera: Camera, small: bool) -> String {
    if !s.connected || s.fps == 0.0 {
        return format!("{} camera: {}", camera.name(), s.news);
    }
    if small {
        return format!(
            "{:.0} fps {:.1} Mbit/s {:.0} ms",
            s.fps,
            s.bitrate_bps / 1e6,
            s.latency_ms
        );
    }
    format!(
        "{} {:.1} fps  {:.2} Mbit/s  latency {:.0} ms  decode {:.1} ms",
        camera.name(),
        s.fps,
        s.bitrate_bps / 1e6,
        s.latency_ms,
        s.decode_ms
    )
}

/// The horizon from pitch and roll (front camera: where the true horizon lies in its 84 deg picture), the
/// heading and the altitude.
fn draw_overlay(painter: &egui::Painter, area: Rect, r: Readout, camera: Camera, small: bool) {
    let c = area.center();
    let white = Color32::from_rgba_unmultiplied(255, 255, 255, 200);
    let stroke = Stroke::new(if small { 1.0 } else { 1.5 }, white);
    if camera == Camera::Front {
        // The picture's focal length in points: half its width over tan(HFOV / 2).
        let focal = area.width() / 2.0 / (crate::sim::camera::HFOV_RAD as f32 / 2.0).tan();
        let (pitch, roll) = (
            r.pitch_deg.to_radians() as f32,
            r.roll_deg.to_radians() as f32,
        );
        // Nose up moves the horizon down the picture; a roll to the right raises its right end.
        let dir = vec2(roll.cos(), -roll.sin());
        let normal = vec2(roll.sin(), roll.cos());
        let mid: Pos2 = c + normal * focal * pitch.tan().clamp(-3.0, 3.0);
        let half = area.width() * 0.35;
        painter.line_segment([mid - dir * half, mid + dir * half], stroke);
        // The reticle: where the nose points.
        let k = if small { 5.0 } else { 10.0 };
        painter.line_segment([c - vec2(3.0 * k, 0.0), c - vec2(k, 0.0)], stroke);
        painter.line_segment([c + vec2(k, 0.0), c + vec2(3.0 * k, 0.0)], stroke);
        painter.circle_stroke(c, 2.0, stroke);
    }
    let font = egui::FontId::monospace(if small { 10.0 } else { 13.0 });
    painter.text(
        area.left_top() + Vec2::new(6.0, 4.0),
        egui::Align2::LEFT_TOP,
        // Rounded first, so that -0.3 reads 0, not -0.
        format!("HDG {:.0} deg", r.heading_deg.round() + 0.0),
        font.clone(),
        white,
    );
    painter.text(
        area.right_top() + Vec2::new(-6.0, 4.0),
        egui::Align2::RIGHT_TOP,
        format!("ALT {:.2} m", r.z_m),
        font,
        white,
    );
}

/// Writes `p` as `camera-<frame number>.png` in `dir` (created if need be), or with `-2`, `-3`, ... after it
/// when that name is taken: each written as a new file ([`crate::files::write_new_bytes`]), so no file is ever
/// replaced and none is left half written.
pub fn save_png(dir: &Path, p: &Picture) -> Result<PathBuf, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let png_bytes = crate::app::png_image::encode(&p.image)?;
    for k in 1..10_000 {
        let name = if k == 1 {
            format!("camera-{}.png", p.frame_number)
        } else {
            format!("camera-{}-{k}.png", p.frame_number)
        };
        let path = dir.join(name);
        match crate::files::write_new_bytes(&path, &png_bytes) {
            Ok(()) => return Ok(path),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(format!("{}: {e}", path.display())),
        }
    }
    Err(format!(
        "{}: 10 000 snapshots of frame {} already",
        dir.display(),
        p.frame_number
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn picture(frame_number: u32, grey: u8) -> Picture {
        Picture {
            image: std::sync::Arc::new(egui::ColorImage::new(
                [4, 3],
                vec![Color32::from_gray(grey); 12],
            )),
            frame_number,
            seq: 1,
        }
    }

    #[test]
    fn a_snapshot_never_replaces_a_file() {
        let dir = tempfile::tempdir().unwrap();
        let first = save_png(dir.path(), &picture(7, 10)).unwrap();
        let before = std::fs::read(&first).unwrap();
        let second = save_png(dir.path(), &picture(7, 200)).unwrap();
        assert_ne!(first, second);
        assert_eq!(second.file_name().unwrap(), "camera-7-2.png");
        // The first is as it was; the second holds the new picture.
        assert_eq!(std::fs::read(&first).unwrap(), before);
        let d = png::Decoder::new(std::io::Cursor::new(std::fs::read(&second).unwrap()));
        let mut r = d.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        r.next_frame(&mut buf).unwrap();
        assert_eq!(&buf[..4], &[200, 200, 200, 255]);
    }

    #[test]
    fn the_picture_is_letterboxed_at_its_aspect() {
        let r = fit(
            Rect::from_min_size(pos2(0.0, 0.0), vec2(800.0, 300.0)),
            16.0 / 9.0,
        );
        assert!((r.width() / r.height() - 16.0 / 9.0).abs() < 1e-3);
        assert_eq!(r.height(), 300.0);
        assert_eq!(r.center(), pos2(400.0, 150.0));
    }
}
