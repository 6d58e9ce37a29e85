//! The AR.Drone link: AT commands out on UDP 5556, navdata in on UDP 5554 (see `ardrone-protocol.md`).
//! The codecs and the client are sans-IO; [`udp`] moves their bytes through tokio sockets.

pub mod at;
pub mod client;
pub mod estimate;
pub mod flight;
pub mod navdata;
pub mod udp;
