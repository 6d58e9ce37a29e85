//! The tests that run in simulated time or drive the binary without waiting on a clock: the core (codecs,
//! laws, design, missions), the link and the emulated drone together in simulated time, recordings, re-flights
//! and tuning. One binary, so the crate and its dependencies are linked once for all of them.

#[path = "../common/mod.rs"]
mod common;
mod support;

mod arrival;
mod bad_input;
mod codecs;
mod docs;
mod drone_state;
mod emulator;
mod export;
mod flights;
mod gains;
mod laws;
mod layout;
mod link;
mod lyapunov;
mod power;
mod profiles;
mod promises;
mod real_flight;
mod recording;
mod records;
mod spatial;
mod tune;
mod video;
