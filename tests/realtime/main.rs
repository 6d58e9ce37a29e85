//! The tests that run on the wall clock: real UDP on loopback to the emulated drone (`sim-drone` and the
//! in-process server), a misbehaving drone behind a proxy, the web viewer's server, and the operator's window
//! with its flight loop. One binary, so the crate is linked once for all of them; their waits overlap.

#[path = "../common/mod.rs"]
mod common;
mod sim_drone;
mod support;
mod ui;
mod video;
mod viewer;

mod camera;
mod display_lost;
mod drone_ready;
mod drone_state;
mod gamepad;
mod hostile;
mod loopback;
mod web_viewer;
mod window;
mod window3d;
