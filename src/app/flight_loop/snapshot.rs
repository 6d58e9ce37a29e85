//! What the flight loop publishes for the window: a snapshot of the connection, the flight, the link's health
//! and what can act now (the last connection's figures while disconnected).

use super::*;

impl Loop {
    /// The snapshot of the connected drone `d`.
    pub(super) fn connected_snapshot(&self, d: &Drone) -> Snapshot {
        let now = d.now();
        let flight = d.flight();
        let link = flight.link();
        Snapshot {
            connection: Some(d.connection()),
            can_disconnect: d.can_disconnect(),
            time_s: now.as_secs_f64(),
            session_s: self.obs.clock.peek(now).as_secs_f64(),
            progress: flight.progress(now),
            drone_emergency: flight.drone_reports_emergency(),
            failsafe: if link.failsafe_landing() {
                Some(FailsafeInForce::Landing)
            } else if link.failsafe_active() {
                Some(FailsafeInForce::Hover)
            } else {
                None
            },
            phase: flight.phase(),
            mission_time_s: flight.mission_time_s(now),
            estimate: flight.estimate(now),
            lateral: flight.lateral_estimate(now),
            tick: self.obs.last_tick,
            control_state: link.control_state(),
            battery_percent: link
                .latest_pose()
                .and_then(|n| n.demo)
                .map(|d| d.battery_percent as f64),
            health: link.health(now),
            gains: *flight.controller().gains(),
            can: ACTIONS.map(|a| flight.can(a)),
            preflight: flight.preflight(),
            manual: flight.is_manual(),
            pcmd: flight.outgoing_pcmd(),
            events: Vec::new(),
            recording: self.recording.clone(),
            error: None,
            mission_name: flight.mission().name.clone(),
            mission: self.flown.clone(),
            vehicle: flight.mission().params,
            queued: flight.queued().map(|(n, t)| (n.to_owned(), t)),
            landed_by: match flight.error() {
                Some(crate::link::events::FlightError::LandedElsewhere { by }) => Some(by),
                _ => None,
            },
        }
    }

    pub(super) fn snapshot(&mut self) -> Snapshot {
        if *self.flown != *self.mission() {
            self.flown = std::sync::Arc::new(self.mission().clone());
        }
        let mut s = match &self.drone {
            Some(d) => self.connected_snapshot(d),
            // Disconnected: the last connection's figures (kept when it ended), and nothing can act.
            None => {
                let mut s = self.last.clone().unwrap_or_else(|| Snapshot {
                    connection: None,
                    can_disconnect: Err(""),
                    time_s: 0.0,
                    session_s: 0.0,
                    progress: None,
                    drone_emergency: false,
                    failsafe: None,
                    phase: Phase::Done,
                    mission_time_s: 0.0,
                    estimate: State::zeros(),
                    lateral: crate::model::Lateral::zeros(),
                    tick: None,
                    control_state: None,
                    battery_percent: None,
                    health: LinkHealth::default(),
                    gains: self.gains,
                    can: ACTIONS.map(|_| Err("")),
                    preflight: Vec::new(),
                    manual: false,
                    pcmd: crate::link::at::Pcmd::HOVER,
                    events: Vec::new(),
                    recording: None,
                    error: None,
                    mission_name: String::new(),
                    mission: self.flown.clone(),
                    vehicle: self.mission.params,
                    queued: None,
                    landed_by: None,
                });
                s.connection = None;
                s.can_disconnect = Err("not connected");
                s.health = LinkHealth::default();
                s.can = ACTIONS.map(|_| Err("not connected: connect to a drone first"));
                s.preflight.clear();
                s.manual = false;
                s.gains = self.gains;
                s.mission_name = self.mission.name.clone();
                s.mission = self.flown.clone();
                s.vehicle = self.mission.params;
                s.queued = None;
                s.progress = None;
                s.failsafe = None;
                s.session_s = self.obs.clock.now_ns() as f64 * 1e-9;
                s.recording = self.recording.clone();
                s
            }
        };
        s.events = std::mem::take(&mut self.obs.events);
        s.error = self.error.take();
        s
    }
}
