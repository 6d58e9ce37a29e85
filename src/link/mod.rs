//! The AR.Drone link: AT commands out on UDP 5556, navdata in on UDP 5554 (see docs/protocol.md).
//! The codecs, the client and the flight are sans-IO; [`udp`] moves their bytes through tokio sockets.
//! Nothing here knows of the simulators: they sit above the link and drive it.

pub mod at;
pub mod client;
pub mod config;
pub mod estimate;
pub mod events;
pub mod flight;
pub mod mac;
pub mod navdata;
pub mod trust;
pub mod udp;
pub mod video;
pub mod voice;
