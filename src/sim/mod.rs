//! Simulated flights: [`ideal`] flies a mission on the ideal PVTOL model of eqs. 1-3; [`ardrone`] is the
//! emulated AR.Drone, which [`inproc`] flies through the link in simulated time and [`udp`] serves on UDP
//! sockets (`sim-drone`); [`network`] is the simulated Wi-Fi between them; [`replay`] replays a recorded
//! real flight through the link.

pub mod ardrone;
pub mod camera;
pub mod ideal;
pub mod inproc;
pub mod network;
pub mod replay;
pub mod rng;
pub mod udp;
