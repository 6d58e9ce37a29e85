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

/// Which of the drone's two cameras films: the front one (84 deg across) or the bottom one, looking straight
/// down through the hull (64 deg diagonal on the AR.Drone 2.0, Parrot's specification: 57 deg across a 16:9
/// picture), the top of its picture toward the nose. `video:video_channel` chooses (0 front, 1 bottom).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Lens {
    /// The front camera.
    #[default]
    Front,
    /// The bottom camera.
    Bottom,
}

impl Lens {
    /// Its field of view across the picture, rad.
    pub fn hfov_rad(self) -> f64 {
        match self {
            Lens::Front => HFOV_RAD,
            Lens::Bottom => BOTTOM_HFOV_RAD,
        }
    }
}

/// The bottom camera's field of view across a 16:9 picture: 57 deg (64 deg diagonal).
pub const BOTTOM_HFOV_RAD: f64 = 57.2 * std::f64::consts::PI / 180.0;

/// Where the camera is and how it is turned: position (m, z up), heading psi (rad, counter-clockwise from
/// +x), pitch theta (rad, + nose down), roll phi (rad, + right side down); and which camera films.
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
    /// The camera.
    pub lens: Lens,
}

/// The radius of a waypoint's post, m.
pub const POST_RADIUS_M: f64 = 0.06;

/// Posts nearer than this across are not drawn: the drone is at that waypoint, over its post, m.
pub const POST_CLEARANCE_M: f64 = 0.4;

/// The camera's axes in the world: (forward along its optical axis, right, up in its picture).
fn camera_axes(pose: &CameraPose) -> ([f64; 3], [f64; 3], [f64; 3]) {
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
    match pose.lens {
        Lens::Front => (fwd, right, up),
        // Looking down the body's -up axis, the nose at the top of the picture.
        Lens::Bottom => ([-up[0], -up[1], -up[2]], right, fwd),
    }
}

/// Renders the picture of `pose`'s camera into `yuv` (I420, [`WIDTH`] x [`HEIGHT`]): the ground's 1 m squares
/// and lines, the sky, and a post at each of `posts` (x, y, top z: the mission's waypoints).
pub fn render(pose: &CameraPose, posts: &[[f64; 3]], yuv: &mut [u8]) {
    let (w, h) = (WIDTH, HEIGHT);
    let (y_plane, chroma) = yuv.split_at_mut(w * h);
    let (u_plane, v_plane) = chroma.split_at_mut(w * h / 4);
    let (fwd, right, up) = camera_axes(pose);
    let focal = (w as f64 / 2.0) / (pose.lens.hfov_rad() / 2.0).tan();
    let height = pose.pos[2].max(0.05);
    let eye = [pose.pos[0], pose.pos[1], height];
    // Each post's box on the picture (posts behind the camera are not drawn; one crossing its plane is
    // looked for everywhere).
    let project = |p: [f64; 3]| -> Option<(f64, f64)> {
        let d = [p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]];
        let z = d[0] * fwd[0] + d[1] * fwd[1] + d[2] * fwd[2];
        (z > 0.05).then(|| {
            let u = (d[0] * right[0] + d[1] * right[1] + d[2] * right[2]) / z;
            let v = (d[0] * up[0] + d[1] * up[1] + d[2] * up[2]) / z;
            (w as f64 / 2.0 + u * focal, h as f64 / 2.0 - v * focal)
        })
    };
    let boxes: Vec<([f64; 3], [f64; 4])> = posts
        .iter()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        // The post the drone is at is under it, out of the camera's sight.
        .filter(|p| (p[0] - eye[0]).hypot(p[1] - eye[1]) > POST_CLEARANCE_M)
        .filter_map(|&p| {
            let ends = [
                project([p[0], p[1], 0.0]),
                project([p[0], p[1], p[2].max(0.0)]),
            ];
            let everywhere = [0.0, 0.0, w as f64, h as f64];
            let b = match ends {
                [None, None] => return None,
                [Some(a), Some(b)] => {
                    let dist = ((p[0] - eye[0]).hypot(p[1] - eye[1])).max(0.1);
                    let m = 2.0 + POST_RADIUS_M / dist * focal;
                    [
                        a.0.min(b.0) - m,
                        a.1.min(b.1) - m,
                        a.0.max(b.0) + m,
                        a.1.max(b.1) + m,
                    ]
                }
                _ => everywhere,
            };
            Some((p, b))
        })
        .collect();
    // Row by row: each pixel's ray is its row's (forward - up dv) plus right du, so that the inner loop is a
    // few multiplications (the renderer runs unoptimised in debug builds, beside the window).
    let rh_min = 1e-12;
    for row in 0..h {
        let dv = (row as f64 + 0.5 - h as f64 / 2.0) / focal;
        let base = [
            fwd[0] - up[0] * dv,
            fwd[1] - up[1] * dv,
            fwd[2] - up[2] * dv,
        ];
        let cy = row as f64;
        // The posts whose boxes this row crosses.
        let row_posts: Vec<&([f64; 3], [f64; 4])> = boxes
            .iter()
            .filter(|(_, b)| cy >= b[1] && cy <= b[3])
            .collect();
        let even = row % 2 == 0;
        let y_row = &mut y_plane[row * w..(row + 1) * w];
        let (ex, ey) = (eye[0], eye[1]);
        let (rxx, rxy, rxz) = (right[0] / focal, right[1] / focal, right[2] / focal);
        let du0 = 0.5 - w as f64 / 2.0;
        let (mut rx, mut ry, mut rz) = (
            base[0] + right[0] * du0 / focal,
            base[1] + right[1] * du0 / focal,
            base[2] + right[2] * du0 / focal,
        );
        for (col, y_out) in y_row.iter_mut().enumerate() {
            if col > 0 {
                // The next pixel's ray: one pixel's step along the picture's right.
                rx += rxx;
                ry += rxy;
                rz += rxz;
            }
            let ray = [rx, ry, rz];
            let ground_t = if rz < -1e-6 {
                height / -rz
            } else {
                f64::INFINITY
            };
            // The nearest post the ray meets before the ground.
            let mut post_t = f64::INFINITY;
            if !row_posts.is_empty() {
                let cx = col as f64;
                let rh2 = ray[0] * ray[0] + ray[1] * ray[1];
                for (p, b) in &row_posts {
                    if cx < b[0] || cx > b[2] || rh2 < rh_min {
                        continue;
                    }
                    let t = ((p[0] - eye[0]) * ray[0] + (p[1] - eye[1]) * ray[1]) / rh2;
                    let (qx, qy) = (eye[0] + t * ray[0] - p[0], eye[1] + t * ray[1] - p[1]);
                    let z = eye[2] + t * ray[2];
                    if t > 0.0
                        && t < post_t
                        && qx * qx + qy * qy < POST_RADIUS_M * POST_RADIUS_M
                        && z >= 0.0
                        && z <= p[2]
                    {
                        post_t = t;
                    }
                }
            }
            let (y, u, v) = if post_t < ground_t {
                // Orange.
                (150, 70, 190)
            } else if ground_t == f64::INFINITY {
                // The sky, lighter toward the horizon (the ray's slope standing in for its elevation).
                let horiz = (rx * rx + ry * ry).sqrt() + 1e-9;
                let slope = rz / horiz;
                let slope = if slope > 1.2 { 1.2 } else { slope };
                ((215.0 - 60.0 * slope) as u8, 150, 112)
            } else {
                let t = ground_t;
                let gx = ex + t * rx;
                let gy = ey + t * ry;
                let dist = t * (rx * rx + ry * ry).sqrt();
                // floor() without the call: the ground is within +-2^53 m.
                let (ix, iy) = (
                    gx as i64 - i64::from(gx < 0.0),
                    gy as i64 - i64::from(gy < 0.0),
                );
                let (fx, fy) = (gx - ix as f64, gy - iy as f64);
                let line_w = 0.03 + 0.002 * dist;
                let on_line = fx < line_w || fx > 1.0 - line_w || fy < line_w || fy > 1.0 - line_w;
                let base = if on_line {
                    40.0
                } else if (ix + iy) & 1 == 0 {
                    125.0
                } else {
                    95.0
                };
                // Haze toward the horizon.
                let haze = if dist > 40.0 { 1.0 } else { dist / 40.0 };
                ((base * (1.0 - haze) + 180.0 * haze) as u8, 115, 122)
            };
            *y_out = y;
            if even && col % 2 == 0 {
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
    /// The posts filmed (the mission's waypoints: x, y, top z, m).
    pub posts: Vec<[f64; 3]>,
    /// The codec the PaVE headers name (H.264).
    pub codec: crate::link::video::PaveCodec,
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
            posts: Vec::new(),
            codec: crate::link::video::PaveCodec::H264,
        })
    }

    /// The next frame seen from `pose` at `t_ms` (the drone's clock), as the PaVE bytes the drone sends;
    /// None if the encoder skipped it.
    pub fn frame(&mut self, pose: &CameraPose, t_ms: u32) -> Result<Option<Vec<u8>>, String> {
        render(pose, &self.posts, &mut self.yuv);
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
        h.codec = self.codec;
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

/// Faults the camera server stages (`sim-drone`'s `--video-*` flags), as real streams show them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StreamFaults {
    /// PaVE headers of 68 bytes (newer firmware) instead of 64.
    pub header_68: bool,
    /// A station that connects joins the film where it is, in the middle of a frame and of its GOP (the
    /// film does not start again at an IDR for it).
    pub join_mid_frame: bool,
    /// Every this many seconds of a connection, the server closes it (a dropped connection), s.
    pub drop_every_s: Option<f64>,
    /// This long into each connection, the server stops writing for `stall_for_s` (a stall), s.
    pub stall_after_s: Option<f64>,
    /// How long a stall lasts, s.
    pub stall_for_s: f64,
}

/// Serves the film on TCP to every station that connects, from a thread of its own.
#[derive(Debug)]
pub struct CameraServer {
    /// Where it listens.
    pub addr: SocketAddr,
    /// The pose it films, updated by the emulator.
    pub pose: SharedPose,
    posts: Arc<Mutex<Vec<[f64; 3]>>>,
    stream: Arc<Mutex<Stream>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

/// What the drone's configuration asks of the stream: `video:codec_fps`, `video:bitrate` (kbit/s) and
/// `video:video_codec` (0x80 is sent with PaVE's MPEG-4 codec byte; the station names it and shows nothing).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stream {
    /// Frames per second.
    pub fps: u32,
    /// kbit/s.
    pub bitrate_kbps: u32,
    /// `video:video_codec`.
    pub codec: u32,
}

impl CameraServer {
    /// Listens on `addr` and films at `fps`.
    pub fn start(addr: SocketAddr, fps: f32) -> std::io::Result<Self> {
        Self::start_with(addr, fps, StreamFaults::default())
    }

    /// Listens on `addr` and films at `fps`, staging `faults`.
    pub fn start_with(addr: SocketAddr, fps: f32, faults: StreamFaults) -> std::io::Result<Self> {
        let stream = Stream {
            fps: fps.round().clamp(1.0, 30.0) as u32,
            bitrate_kbps: 1000,
            codec: 0x81,
        };
        let listener = TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let pose: SharedPose = Arc::new(Mutex::new((CameraPose::default(), 0)));
        let posts = Arc::new(Mutex::new(Vec::new()));
        let stream = Arc::new(Mutex::new(stream));
        let stop = Arc::new(AtomicBool::new(false));
        let shared = Shared {
            pose: pose.clone(),
            posts: posts.clone(),
            stream: stream.clone(),
            stop: stop.clone(),
        };
        let thread = std::thread::Builder::new()
            .name("camera".into())
            .spawn(move || serve(listener, &shared, faults))?;
        Ok(Self {
            addr,
            pose,
            posts,
            stream,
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

    /// The stream as the drone's configuration now asks (a change starts the film again at an IDR).
    pub fn set_stream(&self, stream: Stream) {
        if let Ok(mut s) = self.stream.lock() {
            *s = stream;
        }
    }

    /// Films the emulated drone `d` at its clock's `t_ms`: its true pose, through the camera its
    /// `video:video_channel` chooses, as its `video:*` settings ask.
    pub fn film(&self, d: &crate::sim::ardrone::EmulatedDrone, t_ms: u32) {
        let tr = d.truth();
        self.set_pose(
            CameraPose {
                pos: tr.pos,
                psi: tr.psi,
                theta: tr.theta,
                phi: tr.phi,
                lens: d.lens(),
            },
            t_ms,
        );
        self.follow(&d.video);
    }

    /// The stream as the drone's settings `v` ask.
    pub fn follow(&self, v: &crate::sim::ardrone::video::VideoSettings) {
        self.set_stream(Stream {
            fps: v.fps,
            bitrate_kbps: v.bitrate_kbps,
            codec: v.codec,
        });
    }

    /// The posts filmed: the mission's waypoints (x, y, top z, m).
    pub fn set_posts(&self, posts: Vec<[f64; 3]>) {
        if let Ok(mut p) = self.posts.lock() {
            *p = posts;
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

/// What the server's thread shares with its handle.
struct Shared {
    pose: SharedPose,
    posts: Arc<Mutex<Vec<[f64; 3]>>>,
    stream: Arc<Mutex<Stream>>,
    stop: Arc<AtomicBool>,
}

/// A station being served: its socket, when it connected, and whether it still waits for its first bytes.
struct Client {
    socket: TcpStream,
    since: Instant,
    joined: bool,
}

fn serve(listener: TcpListener, shared: &Shared, faults: StreamFaults) {
    let mut clients: Vec<Client> = Vec::new();
    let mut film: Option<CameraFilm> = None;
    let mut filmed: Option<Stream> = None;
    let mut lens = Lens::Front;
    let mut next = Instant::now();
    while !shared.stop.load(Ordering::Relaxed) {
        let stream = shared.stream.lock().map(|g| *g).ok().or(filmed);
        let Some(stream) = stream else { return };
        if filmed != Some(stream) {
            // New settings: the film starts again (at an IDR) with them.
            film = None;
            filmed = Some(stream);
        }
        let period = Duration::from_secs_f64(1.0 / f64::from(stream.fps.clamp(1, 30)));
        while let Ok((s, _)) = listener.accept() {
            let _ = s.set_nodelay(true);
            let _ = s.set_write_timeout(Some(Duration::from_millis(500)));
            let _ = s.set_nonblocking(false);
            // A new viewer starts at an IDR (the film starts again for everyone), unless it is to join
            // mid-frame.
            if !faults.join_mid_frame {
                film = None;
            }
            clients.push(Client {
                socket: s,
                since: Instant::now(),
                joined: false,
            });
        }
        // Dropped connections: closed after `drop_every_s`.
        if let Some(every) = faults.drop_every_s {
            clients.retain(|c| c.since.elapsed().as_secs_f64() < every);
        }
        if clients.is_empty() {
            std::thread::sleep(Duration::from_millis(20));
            next = Instant::now();
            continue;
        }
        if film.is_none() {
            match CameraFilm::new(stream.fps as f32, stream.bitrate_kbps.saturating_mul(1000)) {
                Ok(mut f) => {
                    f.header_size = if faults.header_68 { 68 } else { 64 };
                    if stream.codec == 0x80 {
                        // MPEG-4 asked for: PaVE's codec byte says so (the emulator has no MPEG-4
                        // encoder: the payload is not decodable as such, and the station shows none).
                        f.codec = crate::link::video::PaveCodec::Mpeg4Visual;
                    }
                    film = Some(f);
                }
                Err(_) => return,
            }
        }
        let (p, t_ms) = shared.pose.lock().map(|g| *g).unwrap_or_default();
        if p.lens != lens {
            // The other camera: its stream starts at an IDR, as the drone's does.
            lens = p.lens;
            film = None;
            continue;
        }
        if let (Some(f), Ok(posts)) = (film.as_mut(), shared.posts.lock()) {
            f.posts.clone_from(&posts);
        }
        if let Some(Ok(Some(bytes))) = film.as_mut().map(|f| f.frame(&p, t_ms)) {
            clients.retain_mut(|c| {
                let age = c.since.elapsed().as_secs_f64();
                let stalled = faults
                    .stall_after_s
                    .is_some_and(|a| age >= a && age < a + faults.stall_for_s);
                if stalled {
                    return true;
                }
                // Joining mid-frame: the first bytes are the second half of a frame.
                let from = if faults.join_mid_frame && !c.joined {
                    bytes.len() / 2
                } else {
                    0
                };
                c.joined = true;
                // A station that does not take the frame within the write time-out is let go.
                c.socket.write_all(&bytes[from..]).is_ok()
            });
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

#[cfg(test)]
mod tests {
    use super::*;

    fn picture(pose: &CameraPose, posts: &[[f64; 3]]) -> Vec<u8> {
        let mut yuv = vec![0; WIDTH * HEIGHT * 3 / 2];
        render(pose, posts, &mut yuv);
        yuv
    }

    /// (U, V) at pixel (x, y).
    fn chroma(yuv: &[u8], x: usize, y: usize) -> (u8, u8) {
        let k = (y / 2) * (WIDTH / 2) + x / 2;
        let u0 = WIDTH * HEIGHT;
        (yuv[u0 + k], yuv[u0 + WIDTH * HEIGHT / 4 + k])
    }

    #[test]
    fn a_waypoint_ahead_stands_as_an_orange_post_and_the_one_underneath_is_not_drawn() {
        let pose = CameraPose {
            pos: [0.0, 0.0, 1.0],
            ..Default::default()
        };
        // 3 m ahead, 1.5 m tall: the picture's centre column, from below the horizon to above it.
        let with = picture(&pose, &[[3.0, 0.0, 1.5]]);
        let orange = (70, 190);
        assert_eq!(chroma(&with, 320, 180), orange);
        assert_eq!(
            chroma(&with, 320, 250),
            orange,
            "below the horizon: its foot"
        );
        assert_ne!(chroma(&with, 360, 180), orange, "a post is thin");
        // Under the drone: out of sight, the picture as without it.
        let under = picture(&pose, &[[0.1, 0.0, 1.0]]);
        assert_eq!(under, picture(&pose, &[]));
    }

    #[test]
    fn the_bottom_camera_sees_only_ground_with_the_line_under_the_drone_across_its_middle() {
        let pose = CameraPose {
            pos: [0.5, 0.0, 1.0],
            lens: Lens::Bottom,
            ..Default::default()
        };
        let yuv = picture(&pose, &[]);
        // No sky anywhere (the sky's chroma is (150, 112)).
        for (x, y) in [(0, 0), (639, 0), (320, 180), (0, 359), (639, 359)] {
            assert_eq!(chroma(&yuv, x, y), (115, 122), "ground at ({x}, {y})");
        }
        // The line y = 0 runs along the body's x: straight up the picture's middle, dark.
        assert_eq!(yuv[100 * WIDTH + 320], 40);
        assert!(yuv[100 * WIDTH + 200] > 40);
    }
}
