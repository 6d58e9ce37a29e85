//! The emulated drone behind real UDP sockets on loopback, as `sim-drone` runs it, for tests.

use pvtol_station::link::navdata::ControlState;
use pvtol_station::link::udp::DroneAddress;

/// The emulated drone behind UDP sockets on ephemeral loopback ports (what `sim-drone` runs), served from a
/// thread of its own until dropped.
pub struct SimDrone {
    /// Its AT port.
    pub at_port: u16,
    /// Its navdata port.
    pub navdata_port: u16,
    /// Its configuration port (TCP).
    pub config_port: u16,
    /// The emulated drone (tests read its truth).
    pub drone: std::sync::Arc<std::sync::Mutex<pvtol_station::sim::ardrone::EmulatedDrone>>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl SimDrone {
    /// Binds and starts serving.
    pub fn start() -> Self {
        Self::start_with(pvtol_station::sim::ardrone::EmulatorConfig::default())
    }

    /// Binds and starts serving this emulated drone.
    pub fn start_with(emulator: pvtol_station::sim::ardrone::EmulatorConfig) -> Self {
        use pvtol_station::sim::ardrone::EmulatedDrone;
        use pvtol_station::sim::udp::{SimDroneOptions, SimDroneServer};
        let (tx, rx) = std::sync::mpsc::channel();
        let (stop, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .unwrap();
            rt.block_on(async {
                let opts = SimDroneOptions {
                    at_port: 0,
                    navdata_port: 0,
                    config_port: 0,
                    ..Default::default()
                };
                let server = SimDroneServer::bind(opts, EmulatedDrone::new(emulator))
                    .await
                    .unwrap();
                let (at, nav) = server.local_addrs().unwrap();
                let config = server.config_addr().unwrap();
                tx.send((at.port(), nav.port(), config.port(), server.drone.clone()))
                    .unwrap();
                server
                    .run(
                        async {
                            let _ = stop_rx.await;
                        },
                        |_, _| {},
                    )
                    .await
                    .unwrap();
            });
        });
        let (at_port, navdata_port, config_port, drone) = rx.recv().unwrap();
        Self {
            at_port,
            navdata_port,
            config_port,
            drone,
            stop: Some(stop),
            thread: Some(thread),
        }
    }

    /// Its address on loopback.
    pub fn address(&self) -> DroneAddress {
        DroneAddress {
            ip: [127, 0, 0, 1].into(),
            at_port: self.at_port,
            navdata_port: self.navdata_port,
            config_port: self.config_port,
        }
    }

    /// Its control state.
    pub fn control_state(&self) -> ControlState {
        self.drone.lock().unwrap().control_state()
    }
}

impl Drop for SimDrone {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// `sim-drone` as a process of its own on ephemeral loopback ports (AT, navdata and configuration), with
/// `extra` arguments (faults). Interrupted (Ctrl-C) by [`Self::interrupt`], killed when dropped.
pub struct SimDroneProcess {
    child: Option<std::process::Child>,
    /// Its AT port.
    pub at_port: u16,
    /// Its navdata port.
    pub navdata_port: u16,
    /// Its configuration port (TCP).
    pub config_port: u16,
    /// Its camera's port (TCP).
    pub video_port: u16,
}

impl SimDroneProcess {
    /// Starts it and reads the ports from its first line.
    pub fn start(extra: &[&str]) -> Self {
        let mut child = crate::common::bin()
            .args([
                "sim-drone",
                "--at-port",
                "0",
                "--navdata-port",
                "0",
                "--config-port",
                "0",
                "--video-port",
                "0",
            ])
            .args(extra)
            .stdout(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut line = String::new();
        std::io::BufRead::read_line(
            &mut std::io::BufReader::new(child.stdout.take().unwrap()),
            &mut line,
        )
        .unwrap();
        let ports: Vec<u16> = line
            .split_whitespace()
            .filter_map(|w| w.trim_end_matches(',').strip_prefix("127.0.0.1:"))
            .map(|p| p.parse().unwrap())
            .collect();
        assert_eq!(ports.len(), 4, "{line}");
        Self {
            child: Some(child),
            at_port: ports[0],
            navdata_port: ports[1],
            config_port: ports[2],
            video_port: ports[3],
        }
    }

    /// The arguments that point `fly` (or the window) at it.
    pub fn drone_args(&self) -> Vec<String> {
        [
            "--drone".to_owned(),
            "127.0.0.1".into(),
            "--at-port".into(),
            self.at_port.to_string(),
            "--navdata-port".into(),
            self.navdata_port.to_string(),
            "--config-port".into(),
            self.config_port.to_string(),
            "--video-port".into(),
            self.video_port.to_string(),
        ]
        .into()
    }

    /// Ctrl-C: it finishes its recording and exits; its status.
    pub fn interrupt(mut self) -> std::process::ExitStatus {
        let mut child = self.child.take().unwrap();
        let sent = std::process::Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .is_ok_and(|s| s.success());
        if !sent {
            let _ = child.kill();
        }
        child.wait().unwrap()
    }
}

impl Drop for SimDroneProcess {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}
