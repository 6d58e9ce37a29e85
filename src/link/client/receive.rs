//! What the link does with a datagram from the drone: navdata checked (source, sequence, plausibility)
//! before it is believed, the first packet's setup, the mode handshake, and the configuration sent key by
//! key.

use std::net::SocketAddr;
use std::time::Duration;

use super::*;
use crate::link::at::AtCommand;
use crate::link::navdata::{self, ControlState, Navdata, StateBit};
use crate::link::trust::{self, Dropped, SequenceVerdict};

impl LinkClient {
    /// A datagram arrived on the navdata socket from `from`.
    pub fn handle_datagram(&mut self, now: Duration, from: SocketAddr, bytes: &[u8]) {
        self.now_seen = self.now_seen.max(now);
        if from != self.navdata_addr {
            return self.dropped(now, Dropped::Foreign(from));
        }
        let nd = match navdata::parse(bytes) {
            Ok(nd) => nd,
            Err(e) => return self.dropped(now, Dropped::Malformed(e)),
        };
        // Values first: a packet that fails is dropped whole and moves nothing, not even the sequence.
        if let Some(Err(e)) = nd.demo.as_ref().map(trust::check_demo) {
            return self.dropped(now, Dropped::Implausible(e));
        }
        let gap = match self.seq.accept(nd.sequence) {
            SequenceVerdict::Fresh { gap } => gap,
            SequenceVerdict::NewOrigin { from, to } => {
                self.events
                    .push_back(LinkEvent::SequenceRestart { from, to });
                0
            }
            SequenceVerdict::Stale => {
                let sequence = nd.sequence;
                let last = self.seq.last().unwrap_or(0);
                if let Some(sign) = self.voice.stale(now, sequence, last, bytes) {
                    self.events.push_back(LinkEvent::SecondStream(sign));
                }
                return self.dropped(now, Dropped::Stale { sequence });
            }
            SequenceVerdict::Unconfirmed => {
                let sequence = nd.sequence;
                return self.dropped(now, Dropped::Unconfirmed { sequence });
            }
        };
        // The heading held to what a drone can turn (a pose only: bootstrap packets carry none).
        if let Some(d) = nd.demo.as_ref()
            && bytes.len() > BOOTSTRAP_BYTES
        {
            match self.yaw.accept(now, d.psi_mdeg as f64 * 1e-3) {
                trust::YawVerdict::Continuous => {}
                trust::YawVerdict::Jump(e) => return self.dropped(now, Dropped::Implausible(e)),
                trust::YawVerdict::Confirmed { from_deg, to_deg } => self
                    .events
                    .push_back(LinkEvent::HeadingJump { from_deg, to_deg }),
            }
        }
        self.voice.accepted(now, nd.sequence, bytes);
        self.arrivals.push_back((now, gap.min(1000)));
        while self
            .arrivals
            .front()
            .is_some_and(|(t, _)| now.saturating_sub(*t) > Duration::from_secs(2))
        {
            self.arrivals.pop_front();
        }
        let state = nd.state;
        let bootstrap = state.get(StateBit::NavdataBootstrap) || bytes.len() <= BOOTSTRAP_BYTES;
        if self.last_packet.is_none() {
            self.events.push_back(LinkEvent::Connected);
            self.first_packet(&nd, bootstrap);
        }
        self.last_packet = Some(now);
        if self.phase == Phase::Ready && (bootstrap || nd.demo.is_none()) {
            // Read for its state bits; the estimate's freshness needs a pose.
            let sequence = nd.sequence;
            self.dropped(
                now,
                Dropped::Blind {
                    sequence,
                    bytes: bytes.len(),
                },
            );
            if bootstrap {
                self.reinitialise(now, bytes.len());
            }
        }
        let pose = nd.demo.filter(|_| !bootstrap);
        if let Some(d) = pose {
            if let Some(sign) = self.voice.pose(now, &d) {
                self.events.push_back(LinkEvent::SecondStream(sign));
            }
            self.fresh_pose(now, &nd, d.ctrl_state);
        }
        self.latest = Some(nd.clone());
        if state.get(StateBit::ComWatchdog) && !self.queued.contains(&AtCommand::Comwdg) {
            self.queued.push(AtCommand::Comwdg);
        }
        if state.get(StateBit::Emergency) && self.emergency_pending && self.wish == Wish::Landed {
            self.emergency_pending = false;
        }
        if self.reset_pending && !state.get(StateBit::Emergency) && !bootstrap {
            self.reset_pending = false;
            self.events.push_back(LinkEvent::EmergencyCleared);
        }
        if let Some(d) = nd.demo
            && d.battery_percent <= self.cfg.battery_land_percent
            && !self.battery_land
            && self.wish == Wish::Flying
        {
            self.battery_land = true;
            self.wish = Wish::Landed;
            self.events
                .push_back(LinkEvent::Failsafe(Failsafe::BatteryLand));
        }
        self.advance_handshake(now, &nd);
        if self.phase == Phase::Ready {
            if self.setup == Setup::Waiting {
                self.next_setting(now);
            } else {
                self.advance_setup(now, &nd);
            }
        }
        // The answer to a fresh pose goes out at once (once the handshake is done).
        self.pcmd_now |= pose.is_some() && self.cfg.pcmd_on_navdata && self.phase == Phase::Ready;
        self.events.push_back(LinkEvent::Navdata(Box::new(nd)));
    }

    /// The first packet: a drone already in the air (state bit 0, or a flying control state, outside
    /// bootstrap) is kept flying from the first command on.
    pub(super) fn first_packet(&mut self, nd: &Navdata, bootstrap: bool) {
        let flying_state = nd.demo.and_then(|d| d.control_state()).is_some_and(|c| {
            matches!(
                c,
                ControlState::Flying
                    | ControlState::Hovering
                    | ControlState::GoingToFixPoint
                    | ControlState::TakingOff
            )
        });
        let airborne = !bootstrap && (nd.state.get(StateBit::Flying) || flying_state);
        if airborne && self.last_pcmd.is_none() && self.wish == Wish::Landed {
            self.wish = Wish::Flying;
            self.command = Pcmd::HOVER;
            self.events.push_back(LinkEvent::AirborneAtConnect);
        }
        self.queue_settings(airborne);
    }

    /// A packet with a pose: fresh navdata for the failsafes, the control state, the PCMD that answers it.
    pub(super) fn fresh_pose(&mut self, now: Duration, nd: &Navdata, ctrl_state: u32) {
        self.last_fresh = Some(now);
        if self.stale_hover && !self.stale_land {
            self.stale_hover = false;
            self.events.push_back(LinkEvent::Recovered);
        }
        match ControlState::from_major((ctrl_state >> 16) as u16) {
            Some(to) if Some(to) != self.control => {
                let from = self.control.replace(to);
                self.events.push_back(LinkEvent::StateChanged { from, to });
            }
            Some(_) => {}
            None if !self.undefined_reported => {
                self.undefined_reported = true;
                self.events
                    .push_back(LinkEvent::UndefinedControlState { ctrl_state });
            }
            None => {}
        }
        self.latest_pose = Some(nd.clone());
    }

    /// The drone fell back to bootstrap after the link was ready: hover, and the mode handshake and the
    /// configuration from the start.
    pub(super) fn reinitialise(&mut self, now: Duration, bytes: usize) {
        self.events.push_back(LinkEvent::Reinitialising { bytes });
        self.voice.restart();
        self.yaw.reset();
        self.command = Pcmd::HOVER;
        self.phase = Phase::AwaitAck;
        self.send_config();
        self.last_retry = Some(now);
        if self.cfg.drone.is_some() {
            self.setup = Setup::Waiting;
            self.last_setup_send = None;
            self.queue_settings(self.wish == Wish::Flying);
        }
    }

    /// Whether a second navdata stream was detected.
    pub fn second_stream(&self) -> bool {
        self.voice.found()
    }

    /// Counts a dropped datagram; its kind's report goes out now if one is due.
    pub(super) fn dropped(&mut self, now: Duration, d: Dropped) {
        if let Some(r) = self.drops.drop(now, d) {
            self.events.push_back(LinkEvent::Dropped(r));
        }
    }

    pub(super) fn advance_handshake(&mut self, now: Duration, nd: &Navdata) {
        let ack = nd.state.get(StateBit::CommandAck);
        let bootstrap = nd.state.get(StateBit::NavdataBootstrap);
        let demo_bit = nd.state.get(StateBit::NavdataDemo);
        let in_mode = !bootstrap && nd.demo.is_some() && demo_bit != self.cfg.full_navdata;
        match self.phase {
            Phase::Waking => {
                if in_mode {
                    self.enter_ready();
                } else {
                    self.phase = Phase::AwaitAck;
                    self.send_config();
                    self.last_retry = Some(now);
                }
            }
            Phase::AwaitAck if ack => {
                self.phase = Phase::AwaitAckClear;
                self.queued.push(AtCommand::Ctrl { mode: 5, arg: 0 });
                self.last_retry = Some(now);
            }
            Phase::AwaitAckClear if !ack => {
                if in_mode {
                    self.enter_ready();
                } else {
                    self.phase = Phase::AwaitAck;
                    self.send_config();
                }
            }
            _ => {}
        }
    }

    pub(super) fn enter_ready(&mut self) {
        self.phase = Phase::Ready;
        self.events.push_back(LinkEvent::Ready {
            full: self.cfg.full_navdata,
        });
    }

    pub(super) fn send_config(&mut self) {
        let value = if self.cfg.full_navdata {
            "FALSE"
        } else {
            "TRUE"
        };
        // Inside this station's session, with its ids (a drone in a session ignores a CONFIG without them).
        self.push_config("general:navdata_demo", value.into());
    }
}
