//! What an operator can ask of a flight ([`Action`], [`ManualInput`]): whether it can act now, and what it
//! does to the phase, the bridges and the link.

use std::time::Duration;

use super::preflight::Check;
use super::timeline::BridgeKind;
use super::{DroneFlight, Phase};
use crate::link::at::Pcmd;
use crate::link::events::FlightEvent;
use crate::link::navdata::{ControlState, StateBit};
use crate::mission::Bridge;

/// What an operator can ask of a flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Take off.
    TakeOff,
    /// Start the mission from its beginning.
    Start,
    /// Stop the mission clock and hover.
    Pause,
    /// Resume a paused mission.
    Resume,
    /// End the mission and hover.
    Abort,
    /// Hover in place now.
    Hover,
    /// Land.
    Land,
    /// Motors off.
    Emergency,
    /// Reset the drone's emergency state (on the ground only).
    ResetEmergency,
    /// Hand the drone back from manual control: to the paused mission (a smooth move back to where it
    /// paused) or to hover.
    ResumeAutopilot,
}

impl Action {
    /// The action as its button says it: `Take off`, `Reset emergency`, ...
    pub fn name(self) -> &'static str {
        use Action::*;
        match self {
            TakeOff => "Take off",
            Start => "Start mission",
            Pause => "Pause",
            Resume => "Resume",
            Abort => "Abort",
            Hover => "Hover",
            Land => "Land",
            Emergency => "EMERGENCY",
            ResetEmergency => "Reset emergency",
            ResumeAutopilot => "Resume autopilot",
        }
    }
}

impl std::fmt::Display for Action {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The operator's manual command, normalized as PCMD's values (the drone's convention: pitch - flies
/// forward, roll + right, gaz + climbs, yaw + turns clockwise seen from above), each in [-1, 1].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ManualInput {
    /// Roll.
    pub roll: f64,
    /// Pitch.
    pub pitch: f64,
    /// Vertical speed.
    pub gaz: f64,
    /// Yaw rate.
    pub yaw: f64,
}

impl DroneFlight {
    /// Whether `action` can act now, or why not.
    pub fn can(&self, action: Action) -> Result<(), &'static str> {
        let p = self.phase;
        if action == Action::TakeOff && matches!(p, Phase::Idle) && self.drone_reports_emergency() {
            return Err(
                "the drone reports emergency (state bit 31) and ignores take-off until its emergency is reset",
            );
        }
        if action == Action::TakeOff
            && matches!(p, Phase::Idle)
            && self.preflight().iter().any(|i| i.check == Check::Fail)
        {
            return Err("a pre-flight check failed (see the pre-flight checklist)");
        }
        if action == Action::ResumeAutopilot {
            return if self.manual {
                Ok(())
            } else {
                Err("not in manual control")
            };
        }
        if self.manual && matches!(action, Action::Resume | Action::Start | Action::Pause) {
            return Err("in manual control: Resume autopilot first");
        }
        if action == Action::ResetEmergency {
            return if !self.on_ground() {
                Err(
                    "the drone is in the air: a reset is only for a drone on the ground (EMERGENCY cuts the motors)",
                )
            } else if self.phase == Phase::Connecting {
                Err("not connected: waiting for navdata and the mode handshake")
            } else if !self.drone_reports_emergency() {
                Err("the drone reports no emergency")
            } else if self.resetting_since.is_some() {
                Err("the reset is being sent")
            } else {
                Ok(())
            };
        }
        let stopping = self
            .bridge
            .is_some_and(|b| matches!(b.kind, BridgeKind::Pause | BridgeKind::End));
        if action == Action::Pause && matches!(p, Phase::Mission(_)) && stopping {
            return Err("the drone is already coming to a stop");
        }
        let ok = match action {
            Action::TakeOff => matches!(p, Phase::Idle),
            Action::Start => matches!(p, Phase::Holding),
            Action::Pause => matches!(p, Phase::Mission(_)),
            Action::Resume => matches!(p, Phase::Paused(..)),
            Action::Abort => matches!(p, Phase::Mission(_) | Phase::Paused(..)),
            Action::Hover => matches!(p, Phase::Mission(_) | Phase::Holding | Phase::TakingOff(_)),
            Action::Land => matches!(
                p,
                Phase::Mission(_) | Phase::Paused(..) | Phase::Holding | Phase::TakingOff(_)
            ),
            Action::Emergency => true,
            Action::ResetEmergency | Action::ResumeAutopilot => false,
        };
        if ok {
            return Ok(());
        }
        Err(match (action, p) {
            (_, Phase::Connecting) => "not connected: waiting for navdata and the mode handshake",
            (_, Phase::Done) => "the flight is over",
            (Action::TakeOff, _) => "only when landed",
            (Action::Start, Phase::Idle) => "take off first",
            (Action::Start, _) => "only while hovering with no mission running",
            (Action::Pause, _) | (Action::Abort, _) => "no mission is running",
            (Action::Resume, _) => "the mission is not paused",
            (Action::Hover, _) | (Action::Land, _) => "not airborne",
            (Action::Emergency, _) | (Action::ResetEmergency, _) | (Action::ResumeAutopilot, _) => {
                ""
            }
        })
    }

    /// Whether the latest navdata has the emergency bit (31) set.
    pub fn drone_reports_emergency(&self) -> bool {
        self.link
            .latest_pose()
            .is_some_and(|n| n.state.get(StateBit::Emergency))
    }

    /// Carries out an operator's action at `now`; an action that cannot act is refused with the reason.
    pub fn act(&mut self, now: Duration, action: Action) -> Result<(), &'static str> {
        self.can(action)?;
        match action {
            Action::TakeOff => {
                self.link.takeoff();
                self.phase = Phase::TakingOff(now);
                self.event(now, FlightEvent::TakeoffCommanded);
            }
            Action::Start => self.start_mission(now),
            Action::Pause if matches!(self.phase, Phase::Mission(_)) => {
                // The reference comes to a stop smoothly from where the mission is; the drone's own hover
                // takes over once it has stopped (see `flying_mission`).
                let t_s = self.mission_time_s(now);
                let r = self.reference_at(t_s);
                let from = match self.mission.switching {
                    // A 3-D mission's heading stops where the drone has turned to (the yaw law brakes it),
                    // not at the supervisor's target: a pause in ALIGN leaves the rest of the turn to the
                    // resume.
                    Some(_) => crate::mission::Reference {
                        psi: self.est.lateral(now)[crate::model::PSI],
                        psidot: 0.0,
                        ..r
                    },
                    None => r,
                };
                if self.bridge.is_none() {
                    self.paused_at_s = self.timeline_s(t_s);
                }
                self.bridge = None;
                self.begin_bridge(now, BridgeKind::Pause, t_s, Bridge::to_rest(from));
            }
            Action::Hover if matches!(self.phase, Phase::Mission(_)) => {
                if let Phase::Mission(t0) = self.phase {
                    // At once, as the operator asked: the drone's own hover brakes.
                    match self.bridge.map(|b| b.kind) {
                        None => self.paused_at_s = self.timeline_s(self.mission_time_s(now)),
                        Some(BridgeKind::End) => self.paused_at_s = self.mission_end_s,
                        Some(_) => {}
                    }
                    self.bridge = None;
                    self.link.hover();
                    self.phase = Phase::Paused(t0, now);
                    self.event(now, FlightEvent::MissionPaused);
                }
            }
            Action::Pause | Action::Hover => {
                self.link.hover();
                self.event(now, FlightEvent::HoverCommanded);
            }
            Action::Resume => {
                if let Phase::Paused(t0, since) = self.phase {
                    let t0 = t0 + now.saturating_sub(since);
                    self.phase = Phase::Mission(t0);
                    self.mission_t0 = Some(t0);
                    self.next_tick = now;
                    self.event(now, FlightEvent::MissionResumed);
                    // Back from where the drone hovers to the reference where the mission paused.
                    let t_s = self.mission_time_s(now);
                    let to = self.with_flown_heading(self.mission.reference(self.paused_at_s));
                    let from = self.estimate_as_reference(now);
                    // The timeline counts the sequencer's skips (set-points reached early, a 3-D
                    // mission's turns) on top of the clock: the clock resumes where the pause left it
                    // before them, or they would count twice.
                    let paused_clock_s = self.paused_at_s - self.mt.seq.skip_s;
                    if !Bridge::needless(&from, &to) {
                        let b = Bridge::between(from, to);
                        self.offset_s = self.mission_begin_s + t_s + b.duration_s - paused_clock_s;
                        self.begin_bridge(now, BridgeKind::Resume, t_s, b);
                    } else {
                        self.offset_s = self.mission_begin_s + t_s - paused_clock_s;
                    }
                }
            }
            Action::Abort => {
                self.bridge = None;
                self.cancel_queued(now);
                self.link.hover();
                self.phase = Phase::Holding;
                self.event(now, FlightEvent::MissionAborted);
            }
            Action::Land => self.land(now),
            Action::Emergency => self.emergency(now),
            Action::ResetEmergency => self.reset_emergency(now),
            Action::ResumeAutopilot => {
                self.manual = false;
                self.link.hover();
                self.event(now, FlightEvent::ManualMode { on: false });
                if matches!(self.phase, Phase::Paused(..)) {
                    // Back to the mission where it paused, through the resume bridge.
                    return self.act(now, Action::Resume);
                }
            }
        }
        Ok(())
    }

    /// "Go here" (QGroundControl's "Go to location"): the drone, in the air under the station, flies to
    /// (x, y, z) under the same controller, by the smooth move a mission starts with, and holds it for
    /// [`Self::GO_HERE_HOLD_S`] before its own hover takes over. The mission flown (and any queued one) is
    /// replaced by that hold; the event is recorded. Refused, with the reason, by hand, on the ground, in
    /// an emergency, or for a point [`crate::mission::Mission::go_here`] refuses.
    pub fn go_here(&mut self, now: Duration, x: f64, y: f64, z: f64) -> Result<(), String> {
        if self.manual {
            return Err("go here: flying by hand; resume the autopilot first".into());
        }
        if self.drone_reports_emergency() {
            return Err("go here: the drone reports an emergency".into());
        }
        if !matches!(
            self.phase,
            Phase::Holding | Phase::Mission(_) | Phase::Paused(..)
        ) {
            return Err(format!(
                "go here: the drone is {}; it goes to a point in the air, hovering or flying a mission",
                self.phase.name()
            ));
        }
        let m = self.mission.go_here(x, y, z, Self::GO_HERE_HOLD_S)?;
        self.bridge = None;
        self.cancel_queued(now);
        self.event(now, FlightEvent::GoHere { x, y, z });
        self.load_mission(m);
        self.start_mission(now);
        Ok(())
    }

    /// How long a go-here point is held under the controller, s.
    pub const GO_HERE_HOLD_S: f64 = 3.0;

    /// Whether the operator flies the drone by hand.
    pub fn is_manual(&self) -> bool {
        self.manual
    }

    /// The operator's manual command (None: every key released, hover in place). The first one takes the
    /// drone from the autopilot at once: a running mission pauses where it is (no smooth stop: the operator
    /// has the drone) and its control ticks stop. Only in the air.
    pub fn manual(
        &mut self,
        now: Duration,
        input: Option<ManualInput>,
    ) -> Result<(), &'static str> {
        if !matches!(
            self.phase,
            Phase::Mission(_) | Phase::Paused(..) | Phase::Holding
        ) {
            return Err("manual control is for a drone in the air");
        }
        if !self.manual {
            self.manual = true;
            self.pause_at_once(now);
            self.event(now, FlightEvent::ManualMode { on: true });
        }
        let i = input.unwrap_or_default();
        match input {
            Some(i) => self.link.set_command(i.roll, i.pitch, i.gaz, i.yaw),
            None => self.link.hover(),
        }
        self.event(
            now,
            FlightEvent::ManualInput {
                roll: i.roll,
                pitch: i.pitch,
                gaz: i.gaz,
                yaw: i.yaw,
                hover: input.is_none(),
            },
        );
        Ok(())
    }

    /// The PCMD the link sends next (after failsafes).
    pub fn outgoing_pcmd(&self) -> Pcmd {
        self.link.outgoing_pcmd()
    }

    /// Sends the reset of the drone's emergency state (REF bit 8 until bit 31 clears).
    pub(super) fn reset_emergency(&mut self, now: Duration) {
        self.link.reset_emergency();
        self.resetting_since = Some(now);
        self.event(now, FlightEvent::ResettingEmergency);
    }

    /// Commands a landing now (operator, Ctrl-C, end of mission or failure).
    pub fn land(&mut self, now: Duration) {
        self.cancel_queued(now);
        self.bridge = None;
        self.manual = false;
        self.link.land();
        if !matches!(self.phase, Phase::Landing(_) | Phase::Done) {
            let airborne = matches!(
                self.phase,
                Phase::TakingOff(_) | Phase::Mission(_) | Phase::Paused(..) | Phase::Holding
            );
            self.event(now, FlightEvent::LandingCommanded);
            if airborne {
                self.phase = Phase::Landing(now);
            } else if self.cfg.auto {
                // Unattended and not in the air: the flight is over. A drone that reports flight (one that
                // was flying when we connected) still hears the landing command.
                if matches!(self.link.control_state(), Some(ControlState::Landed)) {
                    self.finish();
                } else {
                    self.phase = Phase::Done;
                }
            }
        }
    }

    /// Emergency: motors off now.
    pub fn emergency(&mut self, now: Duration) {
        self.link.emergency();
        self.bridge = None;
        self.manual = false;
        self.event(now, FlightEvent::EmergencyCommanded);
        self.queued = None;
        self.phase = Phase::Landing(now);
    }
}
