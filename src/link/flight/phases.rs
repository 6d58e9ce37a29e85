//! The phase machine: connect (wake-up, handshake) -> take off (FTRIM, REF) -> the mission -> land (REF) ->
//! done, driven by [`DroneFlight::handle_timeout`] at the times [`DroneFlight::poll_timeout`] asks for.

use std::time::Duration;

use super::preflight::{Check, PreflightCheck};
use super::timeline::BridgeKind;
use super::{DroneFlight, Phase};
use crate::link::client::Setup;
use crate::link::events::{FlightError, FlightEvent};
use crate::link::navdata::{ControlState, StateBit};
use crate::mission::{Bridge, Reference};

impl DroneFlight {
    /// When [`Self::handle_timeout`] should next be called: the earliest of the link's timers and the
    /// flight's own (the next control tick, the answer, take-off and landing time-outs), or `None` when
    /// nothing is armed (a flight that is over).
    pub fn poll_timeout(&self) -> Option<Duration> {
        let started = self.started.unwrap_or(Duration::ZERO);
        let own = match self.phase {
            Phase::Connecting => Some(started + self.cfg.answer_timeout),
            Phase::TakingOff(since) => Some(since + self.cfg.takeoff_timeout),
            Phase::Mission(_) => Some(self.next_tick),
            Phase::Landing(since) => Some(since + self.cfg.landing_timeout),
            Phase::Idle | Phase::Holding | Phase::Paused(..) | Phase::Done => None,
        };
        [self.link.poll_timeout(), own].into_iter().flatten().min()
    }

    /// Drives the flight at `now`.
    pub fn handle_timeout(&mut self, now: Duration) {
        let started = *self.started.get_or_insert(now);
        match self.phase {
            Phase::Connecting => self.connecting(now, started),
            Phase::TakingOff(since) => self.taking_off(now, since),
            Phase::Mission(t0) => self.flying_mission(now, t0),
            Phase::Landing(since) => self.landing(now, since),
            Phase::Idle | Phase::Holding | Phase::Paused(..) => {
                if self.link.failsafe_landing() && !matches!(self.phase, Phase::Idle) {
                    self.phase = Phase::Landing(now);
                } else {
                    self.after_reboot(now);
                }
            }
            Phase::Done => {}
        }
        self.link.handle_timeout(now);
        self.drain_link(now);
    }

    /// Waiting for navdata and the mode handshake; then take off (unattended), hover or wait.
    pub(super) fn connecting(&mut self, now: Duration, started: Duration) {
        let settled = matches!(
            self.link.setup(),
            Setup::Off | Setup::Done(_) | Setup::Failed(_)
        );
        // Unattended, a drone on the ground that cannot fly is refused at once, from its first navdata,
        // without waiting for the configuration: an emergency (unless it is to be reset) or a flat battery.
        let landed = matches!(self.link.control_state(), Some(ControlState::Landed));
        if self.cfg.auto
            && landed
            && self.link.is_ready()
            && let Some(failed) = self.preflight().into_iter().find(|i| {
                i.check == Check::Fail
                    && (i.name == PreflightCheck::Battery
                        || (i.name == PreflightCheck::Emergency && !self.cfg.reset_emergency))
            })
        {
            return self.refuse_takeoff(now, &failed);
        }
        if self.link.is_ready() && self.est.has_data() && settled {
            if let Setup::Failed(e) = self.link.setup().clone()
                && self.cfg.auto
            {
                self.fail(now, FlightError::Config(e));
                self.finish();
                return;
            }
            if self.cfg.auto && self.cfg.reset_emergency && landed {
                match self.resetting_since {
                    None if self.drone_reports_emergency() => {
                        self.reset_emergency(now);
                        return;
                    }
                    Some(since) if self.drone_reports_emergency() => {
                        if now.saturating_sub(since) > self.cfg.reset_timeout {
                            let state =
                                self.link.latest_pose().map(|n| n.state).unwrap_or_default();
                            self.fail(
                                now,
                                FlightError::ResetFailed {
                                    within: self.cfg.reset_timeout,
                                    state,
                                },
                            );
                            self.finish();
                        }
                        return;
                    }
                    _ => {}
                }
            }
            if landed && !self.trimmed {
                self.link.flat_trim();
                self.trimmed = true;
                self.event(now, FlightEvent::FlatTrim);
            }
            let state = self.link.control_state();
            let airborne = matches!(state, Some(ControlState::Flying | ControlState::Hovering));
            // A drone landing (or taking off) when the station connects is left to finish first.
            if matches!(state, Some(ControlState::Landing | ControlState::TakingOff)) {
                if !self.left_to_land && state == Some(ControlState::Landing) {
                    self.left_to_land = true;
                    self.event(now, FlightEvent::LeftToLand);
                }
                if now.saturating_sub(started) > self.cfg.landing_timeout {
                    self.fail(
                        now,
                        FlightError::NoLanding {
                            within: self.cfg.landing_timeout,
                            last: state,
                        },
                    );
                    self.finish();
                }
                return;
            }
            if self.cfg.auto
                && !airborne
                && let Some(failed) = self
                    .preflight()
                    .into_iter()
                    .find(|i| i.check == Check::Fail)
            {
                return self.refuse_takeoff(now, &failed);
            }
            match (airborne, self.cfg.auto) {
                (true, true) => self.take_over(now),
                (true, false) => self.phase = Phase::Holding,
                (false, false) => self.phase = Phase::Idle,
                (false, true) => {
                    self.link.takeoff();
                    self.phase = Phase::TakingOff(now);
                    self.event(now, FlightEvent::TakeoffCommanded);
                }
            }
        } else if now.saturating_sub(started) > self.cfg.answer_timeout {
            let navdata_seen = self.link.latest().is_some();
            self.fail(
                now,
                FlightError::NoAnswer {
                    within: self.cfg.answer_timeout,
                    navdata_seen,
                },
            );
            self.finish();
        }
    }

    /// Unattended, with the drone found in the air: the mission from its hover with `--take-over` (after the
    /// checks that make sense in the air), else a landing and the flight's failure.
    pub(super) fn take_over(&mut self, now: Duration) {
        if !self.cfg.take_over {
            self.set_error(now, FlightError::FoundAirborne);
            self.link.land();
            self.event(now, FlightEvent::LandingCommanded);
            self.phase = Phase::Landing(now);
            return;
        }
        let in_air = [PreflightCheck::Battery, PreflightCheck::Emergency];
        if let Some(failed) = self
            .preflight()
            .into_iter()
            .find(|i| i.check == Check::Fail && in_air.contains(&i.name))
        {
            let reason = format!("{}: {}", failed.name, failed.text);
            return self.fail(now, FlightError::Preflight { reason });
        }
        self.start_mission(now);
    }

    /// Take-off commanded at `since`: on to the mission (unattended) or the hover once the drone flies.
    pub(super) fn taking_off(&mut self, now: Duration, since: Duration) {
        let state = self.link.control_state();
        if matches!(state, Some(ControlState::Flying | ControlState::Hovering)) {
            if self.cfg.auto {
                self.start_mission(now);
            } else {
                self.phase = Phase::Holding;
                self.event(now, FlightEvent::Airborne);
            }
        } else if now.saturating_sub(since) > self.cfg.takeoff_timeout {
            self.fail(
                now,
                FlightError::NoFlight {
                    within: self.cfg.takeoff_timeout,
                    last: state,
                },
            );
        }
    }

    /// The mission started at `t0`: every control tick due by `now`, the queued switch, the mission's end.
    pub(super) fn flying_mission(&mut self, now: Duration, t0: Duration) {
        if self.link.failsafe_landing() {
            self.phase = Phase::Landing(now);
            return;
        }
        let period = Duration::from_nanos(self.mission.control.control_period_ns() as u64);
        while now >= self.next_tick {
            let tick_s = self.next_tick.saturating_sub(t0).as_secs_f64();
            if self.queued.as_ref().is_some_and(|q| tick_s >= q.at_s) {
                self.take_queued(now);
                return;
            }
            if let Some(b) = self.bridge
                && tick_s > b.end_s() + 1e-9
            {
                self.bridge = None;
                match b.kind {
                    BridgeKind::Entry | BridgeKind::Resume => {}
                    BridgeKind::Pause => {
                        // Stopped: the drone's own hover holds it there.
                        self.link.hover();
                        self.phase = Phase::Paused(t0, self.next_tick);
                        self.event(now, FlightEvent::MissionPaused);
                        return;
                    }
                    BridgeKind::End => {
                        self.complete(now);
                        return;
                    }
                }
            }
            if self.bridge.is_none() && self.timeline_s(tick_s) > self.mission_end_s + 1e-9 {
                // Past the last piece: to a stop first if the mission ends in motion.
                let end_s = self.mission_end_s - self.mission_begin_s + self.offset_s;
                let from =
                    self.with_flown_heading(self.mission.reference_ending_at(self.mission_end_s));
                let rest = Reference {
                    y: from.y,
                    psi: from.psi,
                    ..Reference::hold(from.x, from.z)
                };
                if Bridge::needless(&from, &rest) {
                    self.complete(now);
                    return;
                }
                self.begin_bridge(now, BridgeKind::End, end_s, Bridge::to_rest(from));
            }
            self.control_tick(self.next_tick, t0);
            self.next_tick += period;
        }
    }

    /// The mission's last piece (and the stop after it) is flown: land (unattended) or hover.
    pub(super) fn complete(&mut self, now: Duration) {
        self.event(now, FlightEvent::MissionComplete);
        if self.cfg.auto {
            self.land(now);
        } else {
            self.link.hover();
            self.phase = Phase::Holding;
        }
    }

    /// Landing commanded at `since`: landed (or in emergency), or the landing time-out.
    pub(super) fn landing(&mut self, now: Duration, since: Duration) {
        let state = self.link.control_state();
        let pose = self.link.latest_pose();
        let emergency = pose.is_some_and(|n| n.state.get(StateBit::Emergency));
        // Down by what the drone reports besides its control state: state bit 0 clear and the sonar near
        // the ground (a drone whose control state is undefined still says so).
        let down = pose.is_some_and(|n| {
            !n.state.get(StateBit::Flying) && n.demo.is_some_and(|d| d.altitude_mm < 100)
        });
        if matches!(state, Some(ControlState::Landed)) || emergency || down {
            self.event(now, FlightEvent::Landed);
            if self.cfg.auto {
                self.finish();
            } else {
                self.phase = Phase::Idle;
            }
        } else if now.saturating_sub(since) > self.cfg.landing_timeout {
            self.set_error(
                now,
                FlightError::NoLanding {
                    within: self.cfg.landing_timeout,
                    last: state,
                },
            );
            // The drone may still be in the air: the link keeps repeating the landing command.
            self.phase = Phase::Done;
        }
    }

    /// The flight is over with the drone down (or never reached): the link stops sending.
    pub(super) fn finish(&mut self) {
        self.phase = Phase::Done;
        self.link.close();
    }

    /// The mission starts where the drone is: its estimate is never reset (x and y are measured from where
    /// its first packet found it, home), so nothing jumps under the operator's eyes, and the smooth move
    /// into the mission's first reference starts from the drone's real place.
    pub(super) fn start_mission(&mut self, now: Duration) {
        self.controller.reset();
        self.phase = Phase::Mission(now);
        self.mission_t0 = Some(now);
        self.next_tick = now;
        self.bridge = None;
        self.offset_s = 0.0;
        self.mt.restart();
        self.paused_at_s = self.mission_begin_s;
        self.event(now, FlightEvent::MissionStarted);
        // From where the drone is (its horizontal origin, its altitude) into the mission's first reference.
        let from = self.estimate_as_reference(now);
        let to = self.mission.reference(self.mission_begin_s);
        // A 3-D mission keeps the drone's heading into the mission (its supervisor turns it, in ALIGN): the
        // heading flown so far is the drone's own.
        self.flown_psi = Some(from.psi);
        let to = self.with_flown_heading(to);
        if !Bridge::needless(&from, &to) {
            let b = Bridge::between(from, to);
            self.offset_s = b.duration_s;
            self.begin_bridge(now, BridgeKind::Entry, 0.0, b);
        }
    }
}
