//! The paper's control laws (eqs. 7, 8, 12, 13, 18), their gains, the gain design of section 3.4
//! and the Lyapunov functions of section 3.

pub mod certificate;
pub mod design;
pub mod full_state;
pub mod gains;
pub mod heading;
pub mod inputs;
pub mod laws;
pub mod lyapunov;

mod controller;

pub use controller::{
    ControlOutput, Controller, LateralOutput, LyapunovSample, PitchReferenceFilter,
};
pub use gains::{Gains, LoopGains, default_gains};
pub use heading::{HeadingGains, YawModel, default_heading_gains};
