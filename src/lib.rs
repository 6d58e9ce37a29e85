//! pvtol-station: a ground station for flying a Parrot AR.Drone through planar (XZ) missions under the
//! nonlinear Lyapunov-based controller of the paper "PVTOL maneuvers guided by a high-level nonlinear
//! controller applied to a rotorcraft machine".
//!
//! The modules follow the data: [`mission`] (what should happen) -> [`control`] (the paper's laws and
//! gains) -> [`model`] / [`sim`] (the vehicle) -> [`telemetry`] (Rerun) -> [`readback`] (recordings as
//! regression tests) and [`cli`].

pub mod app;
pub mod cli;
pub mod control;
pub mod files;
pub mod link;
pub mod metrics;
pub mod mission;
pub mod model;
pub mod params;
pub mod readback;
pub mod sim;
pub mod telemetry;
