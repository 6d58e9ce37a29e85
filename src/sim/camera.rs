//! The emulated drone's front camera: its world (a ground of 1 m squares with a line at every metre, the sky
//! above the horizon) rendered from the emulated pose, encoded as H.264 (OpenH264) and framed in PaVE as the
//! AR.Drone 2.0 sends it on TCP 5555 ([`CameraFilm`]); and [`CameraServer`], which serves it to every
//! station that connects, on a thread of its own so that rendering never delays the emulator's loop.

use std::io::Write as _;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use openh264::encoder::{Encoder, EncoderConfig, FrameType as H264FrameType, IntraFramePeriod};
use openh264::formats::YUVSlices;

use crate::link::video::{FrameType, h264_header, pave_frame};

/// The picture's size: the AR.Drone 2.0's 360p stream (`video:video_codec` 0x81), px.
pub const WIDTH: usize = 640;
/// Height, px.
pub const HEIGHT: usize = 360;

/// The camera's horizontal field of view: 84 deg, the 92 deg diagonal of the AR.Drone 2.0's front camera
/// (Parrot's specification) across a 16:9 picture.
pub const HFOV_RAD: f64 = 84.1 * std::f64::consts::PI / 180.0;

/// Frames between IDR frames: 15, as the drone's own stream (node-ar-drone's and python-ardrone's captures).
pub const IDR_EVERY: u32 = 15;

/// Where the camera is and how it is turned: position (m, z up), heading psi (rad, counter-clockwise from
/// +x), pitch theta (rad, + nose down), roll phi (rad, + right side down).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CameraPose {
    /// m.
    pub pos: [f64; 3],
    /// rad.
    pub psi: f64,
    /// rad.
    pub theta: f64,
    /// rad.
    pub phi: f64,
}

/// Renders the front camera's picture from `pose` into `yuv` (I420, [`WIDTH`] x [`HEIGHT`]).
pub fn render(pose: &CameraPose, yuv: &mut [u8]) {
    let (w, h) = (WIDTH, HEIGHT);
    let (y_plane, chroma) = yuv.split_at_mut(w * h);
    let (u_plane, v_plane) = chroma.split_at_mut(w * h / 4);
    let (cp, sp) = (pose.psi.cos(), pose.psi.sin());
    let (ct, st) = (pose.theta.cos(), pose.theta.sin());
    let (cf, sf) = (pose.phi.cos(), pose.phi.sin());
    // The body's axes in the world: heading, then pitch (nose down), then roll (right side down).
    let fwd_h = [cp, sp, 0.0];
    let right_h = [sp, -cp, 0.0];
    let fwd = [fwd_h[0] * ct, fwd_h[1] * ct, -st];
    let up1 = [fwd_h[0] * st, fwd_h[1] * st, ct];
    let right = [
        right_h[0] * cf - up1[0] * sf,
        right_h[1] * cf - up1[1] * sf,
        -up1[2] * sf,
    ];
    let up = [
        up1[0] * cf + right_h[0] * sf,
        up1[1] * cf + right_h[1] * sf,
        up1[2] * cf,
    ];
    let focal = (w as f64 / 2.0) / (HFOV_RAD / 2.0).tan();
    let height = pose.pos[2].max(0.05);
    // One pixel's colour: (Y, U, V).
    let shade = |du: f64, dv: f64| -> (u8, u8, u8) {
        // The ray through the pixel: forward + right du - up dv.
        let ray = [
            fwd[0] + right[0] * du - up[0] * dv,
            fwd[1] + right[1] * du - up[1] * dv,
            fwd[2] + right[2] * du - up[2] * dv,
        ];
        if ray[2] >= -1e-6 {
            // The sky, lighter toward the horizon.
            let elev = (ray[2] / (ray[0].hypot(ray[1]) + 1e-9)).atan();
            let y = 215.0 - 60.0 * elev.min(1.2);
            return (y as u8, 150, 112);
        }
        let t = height / -ray[2];
        let gx = pose.pos[0] + t * ray[0];
        let gy = pose.pos[1] + t * ray[1];
        let dist = t * (ray[0].hypot(ray[1]));
        let (fx, fy) = (gx - gx.floor(), gy - gy.floor());
        let line_w = 0.03 + 0.002 * dist;
        let on_line = fx < line_w || fx > 1.0 - line_w || fy < line_w || fy > 1.0 - line_w;
        let checker = (gx.floor() as i64 + gy.floor() as i64).rem_euclid(2) == 0;
        let base = if on_line {
            40.0
        } else if checker {
            125.0
        } else {
            95.0
        };
        // Haze toward the horizon.
        let haze = (dist / 40.0).min(1.0);
        let y = base * (1.0 - haze) + 180.0 * haze;
        (y as u8, 115, 122)
    };
    for row in 0..h {
        let dv = (row as f64 + 0.5 - h as f64 / 2.0) / focal;
        for col in 0..w {
            let du = (col as f64 + 0.5 - w as f64 / 2.0) / focal;
            let (y, u, v) = shade(du, dv);
            y_plane[row * w + col] = y;
            if row % 2 == 0 && col % 2 == 0 {
                let k = (row / 2) * (w / 2) + col / 2;
                u_plane[k] = u;
                v_plane[k] = v;
            }
        }
    }
}

/// The camera's film: each picture rendered, encoded and framed in PaVE.
pub struct CameraFilm {
    encoder: Encoder,
    yuv: Vec<u8>,
    frame_number: u32,
    /// The PaVE header's size: 64, or 68 as newer firmware sends.
    pub header_size: u16,
}

impl std::fmt::Debug for CameraFilm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraFilm")
            .field("frame_number", &self.frame_number)
            .field("header_size", &self.header_size)
            .finish()
    }
}

impl CameraFilm {
    /// A film at `fps` frames per second and about `bitrate_bps` (the drone's `video:bitrate`).
    pub fn new(fps: f32, bitrate_bps: u32) -> Result<Self, String> {
        let config = EncoderConfig::new()
            .max_frame_rate(openh264::encoder::FrameRate::from_hz(fps))
            .bitrate(openh264::encoder::BitRate::from_bps(bitrate_bps))
            .intra_frame_period(IntraFramePeriod::from_num_frames(IDR_EVERY));
        let encoder = Encoder::with_api_config(openh264::OpenH264API::from_source(), config)
            .map_err(|e| format!("the H.264 encoder did not start: {e}"))?;
        Ok(Self {
            encoder,
            yuv: vec![0; WIDTH * HEIGHT * 3 / 2],
            frame_number: 0,
            header_size: 64,
        })
    }

    /// The next frame seen from `pose` at `t_ms` (the drone's clock), as the PaVE bytes the drone sends;
    /// None if the encoder skipped it.
    pub fn frame(&mut self, pose: &CameraPose, t_ms: u32) -> Result<Option<Vec<u8>>, String> {
        render(pose, &mut self.yuv);
        let (y, uv) = self.yuv.split_at(WIDTH * HEIGHT);
        let (u, v) = uv.split_at(WIDTH * HEIGHT / 4);
        let planes = YUVSlices::new((y, u, v), (WIDTH, HEIGHT), (WIDTH, WIDTH / 2, WIDTH / 2));
        let bits = self
            .encoder
            .encode(&planes)
            .map_err(|e| format!("H.264 encoding: {e}"))?;
        let kind = bits.frame_type();
        let payload = bits.to_vec();
        if payload.is_empty() || matches!(kind, H264FrameType::Skip | H264FrameType::Invalid) {
            return Ok(None);
        }
        self.frame_number = self.frame_number.wrapping_add(1);
        let mut h = h264_header(
            self.frame_number,
            t_ms,
            kind == H264FrameType::IDR,
            self.header_size,
        );
        h.frame_type = match kind {
            H264FrameType::IDR => FrameType::Idr,
            H264FrameType::I => FrameType::I,
            _ => FrameType::P,
        };
        Ok(Some(pave_frame(&h, &payload)))
    }
}

/// What the camera server is told of the drone: its pose now and the drone's clock, ms.
pub type SharedPose = Arc<Mutex<(CameraPose, u32)>>;

/// Serves the film on TCP to every station that connects, from a thread of its own.
#[derive(Debug)]
pub struct CameraServer {
    /// Where it listens.
    pub addr: SocketAddr,
    /// The pose it films, updated by the emulator.
    pub pose: SharedPose,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl CameraServer {
    /// Listens on `addr` and films at `fps`.
    pub fn start(addr: SocketAddr, fps: f32) -> std::io::Result<Self> {
        let listener = TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let pose: SharedPose = Arc::new(Mutex::new((CameraPose::default(), 0)));
        let stop = Arc::new(AtomicBool::new(false));
        let (p, s) = (pose.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name("camera".into())
            .spawn(move || serve(listener, &p, &s, fps))?;
        Ok(Self {
            addr,
            pose,
            stop,
            thread: Some(thread),
        })
    }

    /// Updates the pose filmed.
    pub fn set_pose(&self, pose: CameraPose, t_ms: u32) {
        if let Ok(mut p) = self.pose.lock() {
            *p = (pose, t_ms);
        }
    }
}

impl Drop for CameraServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn serve(listener: TcpListener, pose: &SharedPose, stop: &AtomicBool, fps: f32) {
    let mut clients: Vec<TcpStream> = Vec::new();
    let mut film = None;
    let period = Duration::from_secs_f32(1.0 / fps.clamp(1.0, 60.0));
    let mut next = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        while let Ok((s, _)) = listener.accept() {
            let _ = s.set_nodelay(true);
            let _ = s.set_write_timeout(Some(Duration::from_millis(500)));
            let _ = s.set_nonblocking(false);
            // A new viewer starts at an IDR: the film starts again for everyone.
            film = None;
            clients.push(s);
        }
        if clients.is_empty() {
            std::thread::sleep(Duration::from_millis(20));
            next = Instant::now();
            continue;
        }
        if film.is_none() {
            match CameraFilm::new(fps, 1_000_000) {
                Ok(f) => film = Some(f),
                Err(_) => return,
            }
        }
        let (p, t_ms) = pose.lock().map(|g| *g).unwrap_or_default();
        if let Some(Ok(Some(bytes))) = film.as_mut().map(|f| f.frame(&p, t_ms)) {
            // A station that does not take the frame within the write time-out is let go.
            clients.retain_mut(|c| c.write_all(&bytes).is_ok());
        }
        next += period;
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else {
            next = now;
        }
    }
}
