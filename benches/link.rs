//! Speed of the link: codec throughput, the in-process `--model ardrone` ellipse, the camera (PaVE parsing,
//! a frame rendered and encoded, decoded), and the latency from a navdata datagram sent by the drone to the
//! PCMD that answers it, over UDP loopback with recording on.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput};
use pvtol_station::control::default_gains;
use pvtol_station::link::at::{AtCommand, AtEncoder, Pcmd};
use pvtol_station::link::flight::{DroneFlight, FlightConfig};
use pvtol_station::link::navdata::{self, ControlState, DroneState, Navdata, NavdataDemo};
use pvtol_station::link::udp::{self, DroneAddress};
use pvtol_station::sim::ardrone::{EmulatedDrone, EmulatorConfig};
use pvtol_station::sim::inproc::InProcess;
use pvtol_station::telemetry::{self, DroneRecorder, Targets, Telemetry};

fn codecs(c: &mut Criterion) {
    let nd = Navdata {
        header: navdata::HEADER,
        state: DroneState(0x0F80_0411),
        sequence: 1234,
        vision_defined: 0,
        demo: Some(NavdataDemo {
            ctrl_state: ControlState::Flying.ctrl_state(),
            battery_percent: 80,
            altitude_mm: 1200,
            ..Default::default()
        }),
        time: Some(navdata::NavdataTime::from_secs(3.5)),
        unknown: vec![],
    };
    let bytes = navdata::encode(&nd);
    let mut g = c.benchmark_group("codecs");
    g.throughput(Throughput::Elements(1));
    g.bench_function("navdata parse (demo + time)", |b| {
        b.iter(|| black_box(navdata::parse(black_box(&bytes)).unwrap()))
    });
    g.bench_function("navdata encode (demo + time)", |b| {
        b.iter(|| black_box(navdata::encode(black_box(&nd))))
    });
    let mut enc = AtEncoder::default();
    let cmds = [
        AtCommand::takeoff(),
        AtCommand::Pcmd(Pcmd::progressive(0.0, -0.3, 0.1, 0.0)),
    ];
    g.bench_function("AT encode REF + PCMD datagram", |b| {
        b.iter(|| black_box(enc.encode(black_box(&cmds))))
    });
    let dgram = AtEncoder::default().encode(&cmds).remove(0);
    g.bench_function("AT decode REF + PCMD datagram", |b| {
        b.iter(|| black_box(pvtol_station::link::at::decode_datagram(black_box(&dgram))))
    });
    g.finish();
}

fn in_process(c: &mut Criterion) {
    let m = mission("ellipse.toml");
    let mut g = c.benchmark_group("ellipse mission 120 s");
    g.sample_size(10);
    g.bench_function("--model ardrone (in-process emulator, no recording)", |b| {
        b.iter(|| {
            let flight = DroneFlight::new(
                &m,
                default_gains(),
                FlightConfig::default(),
                InProcess::drone_navdata_addr(),
            );
            let mut rig = InProcess::new(flight, EmulatorConfig::default(), Default::default(), 1);
            let mut rec = DroneRecorder::new(m.settle_time_s, None);
            rig.run(&mut rec, Duration::from_secs(300)).unwrap();
            black_box(rec.truth_metrics.summary())
        })
    });
    g.finish();
}

/// The harness plays the drone (the emulator, sans-IO) on two loopback sockets and times each navdata
/// datagram it sends until the next AT datagram carrying a PCMD arrives.
/// The camera beside the loopback flight: none, a 10 Mbit/s stream (30 fps of 40 kB frames, recorded), or
/// a connection that never sends a byte.
#[derive(Debug, Clone, Copy, PartialEq)]
enum VideoLoad {
    None,
    TenMbits,
    Stalled,
}

/// A camera on loopback serving `load`; its address.
async fn camera(load: VideoLoad) -> Option<std::net::SocketAddr> {
    use pvtol_station::link::video::{h264_header, pave_frame};
    use tokio::io::AsyncWriteExt as _;
    if load == VideoLoad::None {
        return None;
    }
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move {
        let Ok((mut s, _)) = listener.accept().await else {
            return;
        };
        if load == VideoLoad::Stalled {
            std::future::pending::<()>().await;
        }
        let mut tick = tokio::time::interval(Duration::from_micros(33_333));
        for n in 0u32.. {
            tick.tick().await;
            let idr = n % 15 == 0;
            let mut p = vec![0, 0, 0, 1, if idr { 0x65 } else { 0x41 }];
            p.resize(40_000, (n % 200) as u8 | 1);
            if s.write_all(&pave_frame(&h264_header(n, n * 33, idr, 68), &p))
                .await
                .is_err()
            {
                return;
            }
        }
    });
    Some(addr)
}

fn loopback_latency(load: VideoLoad) -> Vec<Duration> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let video = camera(load).await;
        let at = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
        let nav = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
        let drone = DroneAddress { ip: [127, 0, 0, 1].into(), at_port: at.local_addr().unwrap().port(), navdata_port: nav.local_addr().unwrap().port(), config_port: 0 };
        let m = mission("hover.toml");
        let dir = std::env::temp_dir().join(format!("pvtol-station-latency-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let rrd = dir.join("latency.rrd");
        let _ = std::fs::remove_file(&rrd);
        let stream = telemetry::open_stream(&Targets { save: Some(rrd), connect: None }, "latency").unwrap();
        let tel = Telemetry::new(stream, &m, &pvtol_station::telemetry::info::FlightInfo::new(&m, &pvtol_station::control::default_gains(), "bench", pvtol_station::telemetry::info::ModelInfo::Window { vehicle: "bench rig".into(), video: false })).unwrap().with_flush_ticks(Telemetry::LIVE_FLUSH_TICKS);
        let flying = tokio::spawn(async move {
            // The harness serves no configuration port: the drone's configuration is not set here.
            let cfg = FlightConfig { configure: false, ..Default::default() };
            let mut flight = DroneFlight::new(&m, default_gains(), cfg, drone.navdata());
            let mut rec = DroneRecorder::new(m.settle_time_s, Some(tel));
            udp::fly_with_video(&mut flight, drone, &mut rec, None, video, std::future::pending()).await.unwrap();
            rec.finish();
        });
        let mut emu = EmulatedDrone::new(EmulatorConfig::default());
        let t0 = Instant::now();
        let mut sim = Duration::ZERO;
        let mut ticker = tokio::time::interval(Duration::from_millis(1));
        let mut pending: Option<Instant> = None;
        let mut latencies = Vec::new();
        let (mut b1, mut b2) = (vec![0u8; 4096], vec![0u8; 4096]);
        while !flying.is_finished() {
            tokio::select! {
                r = at.recv_from(&mut b1) => {
                    let (n, _) = r.unwrap();
                    let arrived = Instant::now();
                    let _ = emu.handle_at(t0.elapsed(), &b1[..n]);
                    let has_pcmd = b1[..n].windows(7).any(|w| w == b"AT*PCMD");
                    if has_pcmd && emu.control_state() == ControlState::Flying && let Some(sent) = pending.take() {
                        latencies.push(arrived - sent);
                    }
                }
                r = nav.recv_from(&mut b2) => {
                    let (n, from) = r.unwrap();
                    emu.handle_navdata_request(t0.elapsed(), from, &b2[..n]);
                }
                _ = ticker.tick() => {
                    let now = t0.elapsed();
                    while sim + Duration::from_millis(1) <= now {
                        sim += Duration::from_millis(1);
                        emu.step(sim, Duration::from_millis(1));
                    }
                    if let Some((to, bytes)) = emu.poll_transmit(now) {
                        pending = Some(Instant::now());
                        nav.send_to(&bytes, to).await.unwrap();
                    }
                }
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
        latencies
    })
}

/// The camera: PaVE parsing throughput over 20 s of the emulator's film, and one 640x360 frame rendered
/// and encoded, and decoded.
fn video(c: &mut Criterion) {
    use pvtol_station::link::video::{VideoItem, VideoReceiver};
    use pvtol_station::sim::camera::{CameraFilm, CameraPose};
    let mut film = CameraFilm::new(15.0, 1_000_000).unwrap();
    let pose = |k: u32| CameraPose {
        pos: [0.02 * f64::from(k), 0.0, 1.0],
        phi: 0.05 * (f64::from(k) * 0.1).sin(),
        ..Default::default()
    };
    let stream: Vec<u8> = (0..300u32)
        .flat_map(|k| film.frame(&pose(k), k * 66).unwrap().unwrap_or_default())
        .collect();
    let mut g = c.benchmark_group("video");
    g.throughput(Throughput::Bytes(stream.len() as u64));
    g.bench_function("PaVE parse, 20 s of 15 fps film in 64 KiB reads", |b| {
        b.iter(|| {
            let mut r = VideoReceiver::new();
            let mut n = 0;
            for piece in stream.chunks(64 * 1024) {
                r.push(piece);
                while let Some(i) = r.poll() {
                    n += usize::from(matches!(i, VideoItem::Frame(_)));
                }
            }
            black_box(n)
        })
    });
    g.throughput(Throughput::Elements(1));
    let mut k = 0;
    let mut yuv = vec![0u8; 640 * 360 * 3 / 2];
    let posts = [[3.0, 0.0, 1.5], [3.0, 3.0, 2.0], [0.0, 3.0, 1.5]];
    g.bench_function("camera frame rendered (640x360, three posts)", |b| {
        b.iter(|| {
            k += 1;
            pvtol_station::sim::camera::render(&pose(k), &posts, &mut yuv);
            black_box(yuv[1000])
        })
    });
    g.bench_function("camera frame rendered and encoded (640x360)", |b| {
        b.iter(|| {
            k += 1;
            black_box(film.frame(&pose(k), k * 66).unwrap())
        })
    });
    // Decoding: the film's frames in order, from its first IDR (a decoder follows the chain).
    let mut r = VideoReceiver::new();
    r.push(&stream);
    let frames: Vec<Vec<u8>> = std::iter::from_fn(|| r.poll())
        .filter_map(|i| match i {
            VideoItem::Frame(au) => Some(au.data),
            VideoItem::Event(_) => None,
        })
        .collect();
    let mut decoder = openh264::decoder::Decoder::new().unwrap();
    let mut i = 0;
    g.bench_function("camera frame decoded (640x360)", |b| {
        b.iter(|| {
            if i == frames.len() {
                decoder = openh264::decoder::Decoder::new().unwrap();
                i = 0;
            }
            let ok = decoder.decode(&frames[i]).unwrap().is_some();
            i += 1;
            black_box(ok)
        })
    });
    g.finish();
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    codecs(&mut c);
    in_process(&mut c);
    video(&mut c);
    c.final_summary();
    // `cargo bench` passes --bench; under `cargo test` the benchmarks above ran once as tests, and the
    // real-time latency flight is skipped.
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    for load in [VideoLoad::None, VideoLoad::TenMbits, VideoLoad::Stalled] {
        let mut l = loopback_latency(load);
        l.sort();
        if l.is_empty() {
            eprintln!("loopback latency ({load:?} video): no samples");
            continue;
        }
        let p = |q: f64| l[((l.len() - 1) as f64 * q).round() as usize];
        println!(
            "loopback navdata -> PCMD with recording on, video {load:?}: {} samples, p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms",
            l.len(),
            p(0.5).as_secs_f64() * 1e3,
            p(0.99).as_secs_f64() * 1e3,
            l[l.len() - 1].as_secs_f64() * 1e3
        );
    }
}

/// A shipped mission (built into the program), by its file name.
fn mission(file: &str) -> pvtol_station::mission::Mission {
    let name = file.trim_end_matches(".toml");
    pvtol_station::mission::Mission::load(std::path::Path::new(name)).expect("a built-in mission")
}
