//! The drone's own state is the truth: what it reports of itself overrides what the station believed. An
//! emergency in flight ends the flight; a landing the station did not ask for ends the mission and the asking
//! for flight; a reboot in the air (bootstrap navdata) pauses the mission while the link sets the drone up
//! again, and the flight goes on from hover or ends, as the drone comes back.

use std::time::Duration;

use super::{Action, DroneFlight, Phase};
use crate::link::client::Setup;
use crate::link::events::{FlightError, FlightEvent};
use crate::link::navdata::{ControlState, DroneState, StateBit};

impl DroneFlight {
    /// The drone's control state changed to `to`: a landing the station did not ask for, in flight, ends the
    /// mission and the asking for flight (an emergency is [`Self::drone_emergency`]'s).
    pub(super) fn state_changed(&mut self, now: Duration, to: ControlState) {
        let in_flight = matches!(
            self.phase,
            Phase::Mission(_) | Phase::Paused(..) | Phase::Holding
        );
        let state = self.link.latest_pose().map(|n| n.state).unwrap_or_default();
        if !in_flight
            || !matches!(to, ControlState::Landed | ControlState::Landing)
            || state.get(StateBit::Emergency)
        {
            return;
        }
        let by = crate::link::events::who_landed(state);
        self.queued = None;
        self.bridge = None;
        self.manual = false;
        self.rebooted = false;
        // Stop asking for flight (REF without bit 9): the drone is not climbed again.
        self.link.land();
        self.set_error(now, FlightError::LandedElsewhere { by });
        self.phase = Phase::Landing(now);
    }

    /// An error in flight that ends it: a landing (in the air), or the end of the flight (on the ground).
    pub(super) fn fail_in_flight(&mut self, now: Duration, error: FlightError) {
        if matches!(
            self.phase,
            Phase::TakingOff(_) | Phase::Mission(_) | Phase::Paused(..) | Phase::Holding
        ) {
            self.fail(now, error);
        } else {
            self.set_error(now, error);
            if self.cfg.auto {
                self.land(now);
                self.finish();
            }
        }
    }

    /// The drone fell back to bootstrap navdata (it rebooted): the mission pauses where it is and the drone
    /// hovers while the link sets its navdata mode and configuration again (see [`Self::after_reboot`]).
    pub(super) fn reinitialising(&mut self, now: Duration) {
        self.link.hover();
        self.rebooted = true;
        self.pause_at_once(now);
    }

    /// After a reboot, once the link is ready and the configuration confirmed again: back in the air, the
    /// flight goes on from hover (unattended: the mission resumes); back landed, it is over.
    pub(super) fn after_reboot(&mut self, now: Duration) {
        if !self.rebooted || !self.link.is_ready() {
            return;
        }
        match self.link.setup().clone() {
            Setup::Off | Setup::Done(_) => {}
            Setup::Failed(e) => {
                self.rebooted = false;
                return self.fail_in_flight(now, FlightError::Config(e));
            }
            _ => return,
        }
        self.rebooted = false;
        match self.link.control_state() {
            Some(ControlState::Flying | ControlState::Hovering) => {
                self.event(now, FlightEvent::BackFromReboot);
                if self.cfg.auto && matches!(self.phase, Phase::Paused(..)) {
                    let _ = self.act(now, Action::Resume);
                }
            }
            _ => {
                self.set_error(now, FlightError::CameBackLanded);
                if self.cfg.auto {
                    self.finish();
                } else {
                    self.phase = Phase::Idle;
                }
            }
        }
    }

    /// The drone reports its emergency state (bit 31): in flight (and not at our own emergency command) the
    /// mission ends at once with an error, whatever the control state says; no take-off REF follows.
    pub(super) fn drone_emergency(&mut self, now: Duration, state: DroneState) {
        if !matches!(
            self.phase,
            Phase::TakingOff(_) | Phase::Mission(_) | Phase::Paused(..) | Phase::Holding
        ) {
            return;
        }
        self.queued = None;
        self.link.land();
        self.set_error(now, FlightError::DroneEmergency { state });
        if self.cfg.auto {
            self.finish();
        } else {
            self.phase = Phase::Idle;
        }
    }
}
