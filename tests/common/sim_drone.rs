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
    /// The emulated drone (tests read its truth).
    pub drone: std::sync::Arc<std::sync::Mutex<pvtol_station::sim::ardrone::EmulatedDrone>>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl SimDrone {
    /// Binds and starts serving.
    pub fn start() -> Self {
        use pvtol_station::sim::ardrone::{EmulatedDrone, EmulatorConfig};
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
                    ..Default::default()
                };
                let server =
                    SimDroneServer::bind(opts, EmulatedDrone::new(EmulatorConfig::default()))
                        .await
                        .unwrap();
                let (at, nav) = server.local_addrs().unwrap();
                tx.send((at.port(), nav.port(), server.drone.clone()))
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
        let (at_port, navdata_port, drone) = rx.recv().unwrap();
        Self {
            at_port,
            navdata_port,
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
