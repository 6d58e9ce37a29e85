//! The record of a flight, below the link and the simulators that produce it and the metrics, telemetry and
//! window that consume it: one control tick ([`TickRecord`]), the observer of a flight ([`FlightObserver`])
//! and the severity of an event ([`Level`]).

use crate::control::{ControlOutput, Controller, Gains, LateralOutput, LyapunovSample};
use crate::guidance::Mode;
use crate::mission::Reference;
use crate::model::{self, Lateral, LateralTorques, RotorForces, State};

/// Everything known about one control tick of a flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickRecord {
    /// Tick number, from 0.
    pub tick: u64,
    /// Time since mission start, ns.
    pub t_ns: i64,
    /// Plant state at the tick.
    pub state: State,
    /// Reference at the tick.
    pub reference: Reference,
    /// What the controller computed.
    pub control: ControlOutput,
    /// Rotor forces applied until the next tick.
    pub rotors: RotorForces,
    /// Whether a rotor force was clamped to `[0, u_max / 4]`.
    pub rotor_bound_active: bool,
    /// Lyapunov functions at the tick.
    pub lyapunov: LyapunovSample,
    /// Electrical power drawn under these rotor forces at this climb speed, W (the power model of
    /// `model::electrical_power_w`, AR.Drone 2.0 calibration).
    pub power_w: f64,
    /// The 3-D state at the tick: y, roll, heading and their rates (zero in a planar flight on the ideal
    /// model).
    pub lateral: Lateral,
    /// What the 3-D loops computed.
    pub lateral_control: LateralOutput,
    /// The supervisor's mode (TRANSLATE throughout a planar flight).
    pub mode: Mode,
    /// The leg the supervisor steers for (the mission piece's index; 0 in a planar flight): a switch to
    /// ALIGN where it changes begins a new leg, one where it does not is a re-alignment.
    pub leg: u32,
}

impl TickRecord {
    /// One control tick at `t_ns` on the (measured or estimated) `state`: the controller's output, the rotor
    /// forces it maps to, and the Lyapunov functions under those forces.
    pub fn compute(
        controller: &mut Controller,
        tick: u64,
        t_ns: i64,
        state: State,
        reference: Reference,
    ) -> Self {
        Self::compute_3d(
            controller,
            tick,
            t_ns,
            (state, Lateral::zeros()),
            reference,
            Mode::Translate,
        )
    }

    /// [`Self::compute`] for a 3-D flight: the state with its lateral part, and the supervisor's mode.
    pub fn compute_3d(
        controller: &mut Controller,
        tick: u64,
        t_ns: i64,
        (state, lateral): (State, Lateral),
        reference: Reference,
        mode: Mode,
    ) -> Self {
        let (control, lateral_control) = controller.tick_3d(&state, &lateral, &reference);
        let p = controller.params;
        let mixed = model::mix(&p, control.u_n, control.tau_theta_nm);
        let (u, tau) = (mixed.rotors.thrust_n(), mixed.rotors.tau_theta_nm(p.k1_m));
        let lyapunov = controller.lyapunov_3d(
            &state,
            &lateral,
            &reference,
            &control,
            &lateral_control,
            u,
            tau,
        );
        Self {
            tick,
            t_ns,
            state,
            reference,
            control,
            rotors: mixed.rotors,
            rotor_bound_active: mixed.rotor_bound_active,
            lyapunov,
            power_w: model::electrical_power_w(
                &crate::params::PowerParams::default(),
                &mixed.rotors,
                model::climb_speed_along_thrust_mps(&state, &lateral),
            ),
            lateral,
            lateral_control,
            mode,
            leg: 0,
        }
    }

    /// The roll and yaw torques the ideal model applies until the next tick.
    pub fn lateral_torques(&self) -> LateralTorques {
        LateralTorques {
            tau_phi_nm: self.lateral_control.tau_phi_nm,
            tau_psi_nm: self.lateral_control.tau_psi_nm,
        }
    }

    /// Time since mission start, s.
    pub fn t_s(&self) -> f64 {
        self.t_ns as f64 * 1e-9
    }
}

/// Receives a flight as it happens (metrics, telemetry, the window).
pub trait FlightObserver {
    /// One control tick.
    fn tick(&mut self, record: &TickRecord);
    /// The gains changed (or were set at the start); `why` says by whom, `level` how the change stands
    /// (WARN when it breaks a section-3.4 condition).
    fn gains_changed(&mut self, _t_ns: i64, _gains: &Gains, _why: &str, _level: Level) {}
    /// An event at mission time `t_ns` (a set-point reached or timed out).
    fn event(&mut self, _t_ns: i64, _level: Level, _text: &str) {}
    /// The flight ended.
    fn finish(&mut self) {}
}

impl<A: FlightObserver, B: FlightObserver> FlightObserver for (A, B) {
    fn tick(&mut self, r: &TickRecord) {
        self.0.tick(r);
        self.1.tick(r);
    }
    fn gains_changed(&mut self, t_ns: i64, g: &Gains, why: &str, level: Level) {
        self.0.gains_changed(t_ns, g, why, level);
        self.1.gains_changed(t_ns, g, why, level);
    }
    fn event(&mut self, t_ns: i64, level: Level, text: &str) {
        self.0.event(t_ns, level, text);
        self.1.event(t_ns, level, text);
    }
    fn finish(&mut self) {
        self.0.finish();
        self.1.finish();
    }
}

/// Observes nothing.
impl FlightObserver for () {
    fn tick(&mut self, _r: &TickRecord) {}
}

/// Keeps every tick (re-flying a recording, tests).
impl FlightObserver for Vec<TickRecord> {
    fn tick(&mut self, r: &TickRecord) {
        self.push(*r);
    }
}

impl<T: FlightObserver> FlightObserver for Option<T> {
    fn tick(&mut self, r: &TickRecord) {
        if let Some(o) = self {
            o.tick(r);
        }
    }
    fn gains_changed(&mut self, t_ns: i64, g: &Gains, why: &str, level: Level) {
        if let Some(o) = self {
            o.gains_changed(t_ns, g, why, level);
        }
    }
    fn event(&mut self, t_ns: i64, level: Level, text: &str) {
        if let Some(o) = self {
            o.event(t_ns, level, text);
        }
    }
    fn finish(&mut self) {
        if let Some(o) = self {
            o.finish();
        }
    }
}

/// Severity of an event, kept as this enum from the flight to the window, the JSON and the recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum Level {
    /// Normal progress.
    Info,
    /// A failsafe fired, or something was ignored.
    Warn,
    /// The flight failed.
    Error,
}

impl Level {
    /// The level as Rerun's text log names it (`INFO`, `WARN`, `ERROR`).
    pub fn as_str(self) -> &'static str {
        match self {
            Level::Info => "INFO",
            Level::Warn => "WARN",
            Level::Error => "ERROR",
        }
    }
}

impl std::fmt::Display for Level {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
