//! The mission's timeline on a drone: the part flown under the controller, the mission clock against it,
//! the smooth moves (bridges) into, out of and around a paused mission, the operator's mission clock
//! ([`Progress`]) and a mission queued to take over at the end of a piece.

use std::time::Duration;

use super::{DroneFlight, Phase};
use crate::link::events::FlightEvent;
use crate::mission::{Bridge, Mission, Piece, Reference, TimedPiece};

/// Why a bridge is flown, and what follows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum BridgeKind {
    /// From where the drone is into the mission's first reference: the mission follows.
    Entry,
    /// To a stop at a pause: the drone's hover follows.
    Pause,
    /// From the paused drone back to the reference where the mission paused: the mission follows.
    Resume,
    /// To a stop after the mission's last piece: the mission is complete.
    End,
}

impl BridgeKind {
    pub(super) fn why(self) -> &'static str {
        match self {
            BridgeKind::Entry => "into the mission",
            BridgeKind::Pause => "to a stop for the pause",
            BridgeKind::Resume => "back to the mission",
            BridgeKind::End => "to a stop at the end",
        }
    }
}

/// A bridge and where it starts on the mission clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ActiveBridge {
    pub(super) kind: BridgeKind,
    pub(super) start_s: f64,
    pub(super) bridge: Bridge,
}

impl ActiveBridge {
    pub(super) fn end_s(&self) -> f64 {
        self.start_s + self.bridge.duration_s
    }
}

/// Where a running mission is, for the operator's mission clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Seconds flown of the mission's own timeline (without the drone's take-off), s.
    pub done_s: f64,
    /// Its length, s.
    pub span_s: f64,
    /// The piece flown: its index, and how many there are.
    pub piece: (usize, usize),
    /// Seconds into that piece, and its duration.
    pub in_piece_s: (f64, f64),
    /// What it is: "lap", "move", "set-point" or "hold".
    pub what: &'static str,
    /// Its number among the pieces of its kind (from 1), and how many there are: "set-point 3 of 6".
    pub of_kind: (usize, usize),
    /// The bridge flown now, if any: why.
    pub bridge: Option<&'static str>,
}

/// A mission the operator confirmed for the end of the current piece of the running one.
#[derive(Debug, Clone)]
pub(super) struct Queued {
    pub(super) mission: Mission,
    /// When it takes over, on the mission clock, s.
    pub(super) at_s: f64,
}

/// The part of `mission` flown under the controller on a drone, (begin, end) in mission seconds: without the
/// leading take-off and trailing landing segments, which the drone flies itself.
pub(super) fn drone_window(mission: &Mission) -> (f64, f64) {
    let lead: f64 = mission
        .pieces
        .iter()
        .take_while(|p| is_vertical_move(p, true))
        .map(|p| p.duration_s)
        .sum();
    let tail: f64 = mission
        .pieces
        .iter()
        .rev()
        .take_while(|p| is_vertical_move(p, false))
        .map(|p| p.duration_s)
        .sum();
    (lead, (mission.duration_s() - tail).max(lead))
}

fn is_vertical_move(p: &TimedPiece, up: bool) -> bool {
    match p.piece {
        Piece::Move { from, to, y } => {
            from.0 == to.0 && y.0 == y.1 && if up { to.1 > from.1 } else { to.1 < from.1 }
        }
        Piece::Hold { z, .. } => !up && z == 0.0,
        _ => false,
    }
}

impl DroneFlight {
    /// A running mission pauses where it is, at once (no smooth stop): the drone's own hover holds it.
    pub(super) fn pause_at_once(&mut self, now: Duration) {
        if let Phase::Mission(t0) = self.phase {
            if self.bridge.is_none() {
                self.paused_at_s = self.timeline_s(self.mission_time_s(now));
            }
            self.bridge = None;
            self.phase = Phase::Paused(t0, now);
            self.event(now, FlightEvent::MissionPaused);
        }
    }

    /// Replaces the mission (when no mission is running).
    pub fn set_mission(&mut self, mission: &Mission) -> Result<(), &'static str> {
        if matches!(self.phase, Phase::Mission(_) | Phase::Paused(..)) {
            return Err("a mission is running: abort it first");
        }
        self.load_mission(mission.clone());
        Ok(())
    }

    /// Makes `mission` the one flown next, keeping the gains in use.
    pub(super) fn load_mission(&mut self, mission: Mission) {
        let gains = *self.controller.gains();
        (self.mission_begin_s, self.mission_end_s) = drone_window(&mission);
        self.controller =
            super::link_controller(gains, &mission, self.cfg.drone.unwrap_or(mission.drone));
        self.mission = mission;
    }

    /// Queues `mission` to replace the running one at the end of the piece being flown (the current move,
    /// hold or lap), where the drone then hovers until the operator starts the new mission. Returns that time
    /// on the mission clock, s. Only while a mission runs or is paused (otherwise use [`Self::set_mission`]).
    pub fn queue_mission(&mut self, now: Duration, mission: &Mission) -> Result<f64, &'static str> {
        if !matches!(self.phase, Phase::Mission(_) | Phase::Paused(..)) {
            return Err("no mission is running: use the mission directly");
        }
        let t_s = self.mission_time_s(now);
        let end = self.mission.piece_end_after(self.timeline_s(t_s));
        let at_s = (end.min(self.mission_end_s) - self.mission_begin_s + self.offset_s).max(t_s);
        self.queued = Some(Queued {
            mission: mission.clone(),
            at_s,
        });
        self.event(
            now,
            FlightEvent::MissionQueued {
                name: mission.name.clone(),
                at_s,
            },
        );
        Ok(at_s)
    }

    /// Drops the queued mission; whether there was one.
    pub fn cancel_queued(&mut self, now: Duration) -> bool {
        let had = self.queued.take().is_some();
        if had {
            self.event(now, FlightEvent::QueuedCancelled);
        }
        had
    }

    /// The queued mission's name and when it takes over (mission clock, s).
    pub fn queued(&self) -> Option<(&str, f64)> {
        self.queued
            .as_ref()
            .map(|q| (q.mission.name.as_str(), q.at_s))
    }

    /// Mission time (the recording's timeline) at `now`, s; negative before the mission.
    pub fn mission_time_s(&self, now: Duration) -> f64 {
        self.mission_t0
            .map_or(0.0, |t0| now.saturating_sub(t0).as_secs_f64())
    }

    /// The mission time of an event at `now`, s: NaN before the mission clock starts (such an event has only
    /// the link's time).
    pub fn event_time_s(&self, now: Duration) -> f64 {
        match self.mission_t0 {
            Some(t0) => now.saturating_sub(t0).as_secs_f64(),
            None => f64::NAN,
        }
    }

    /// The duration of the mission's timeline flown on the drone (without its take-off and landing segments,
    /// and without the bridges into and out of it), s.
    pub fn mission_span_s(&self) -> f64 {
        self.mission_end_s - self.mission_begin_s
    }

    /// Where the mission's timeline is at mission time `t_s`, s.
    pub(super) fn timeline_s(&self, t_s: f64) -> f64 {
        self.mt
            .seq
            .timeline(self.mission_begin_s + t_s - self.offset_s)
    }

    /// The reference at mission time `t_s`: the bridge's while one is flown, else the mission's.
    pub(super) fn reference_at(&self, t_s: f64) -> Reference {
        match self.bridge {
            Some(b) => b.bridge.reference(t_s - b.start_s),
            None => self.mission.reference(self.timeline_s(t_s)),
        }
    }

    /// `r` with the heading last flown, on a 3-D mission (its supervisor chose it: the timeline's own is 0 on
    /// a leg flown along its line of sight), at rest in yaw; `r` itself on a planar mission.
    pub(super) fn with_flown_heading(&self, r: Reference) -> Reference {
        match (self.mission.switching, self.flown_psi) {
            (Some(_), Some(psi)) => Reference {
                psi,
                psidot: 0.0,
                ..r
            },
            _ => r,
        }
    }

    /// The drone's position and velocity, estimated at `now`, as a reference at rest in acceleration.
    pub(super) fn estimate_as_reference(&self, now: Duration) -> Reference {
        let s = self.est.state(now);
        let l = self.est.lateral(now);
        Reference {
            x: s[0],
            z: s[1],
            xdot: s[3],
            zdot: s[4],
            y: l[crate::model::Y],
            ydot: l[crate::model::YDOT],
            psi: l[crate::model::PSI],
            ..Reference::default()
        }
    }

    pub(super) fn begin_bridge(
        &mut self,
        now: Duration,
        kind: BridgeKind,
        start_s: f64,
        bridge: Bridge,
    ) {
        let distance_m = bridge.from.distance_m(&bridge.to);
        self.event(
            now,
            FlightEvent::SmoothMove {
                why: kind.why(),
                distance_m,
                duration_s: bridge.duration_s,
            },
        );
        self.bridge = Some(ActiveBridge {
            kind,
            start_s,
            bridge,
        });
    }

    /// Where the running (or paused) mission is at `now`, for the operator's mission clock.
    pub fn progress(&self, now: Duration) -> Option<Progress> {
        if !matches!(self.phase, Phase::Mission(_) | Phase::Paused(..)) {
            return None;
        }
        let tau = match self.phase {
            Phase::Paused(..) => self.paused_at_s,
            _ => self.timeline_s(self.mission_time_s(now)),
        }
        .clamp(self.mission_begin_s, self.mission_end_s);
        let flown: Vec<&TimedPiece> = self
            .mission
            .pieces
            .iter()
            .filter(|p| {
                p.t1_s() > self.mission_begin_s + 1e-9 && p.t0_s < self.mission_end_s - 1e-9
            })
            .collect();
        let idx = flown
            .iter()
            .position(|p| tau < p.t1_s())
            .unwrap_or(flown.len().saturating_sub(1));
        let piece = flown.get(idx)?;
        let kind = |p: &TimedPiece| match p.piece {
            Piece::Ellipse { .. } | Piece::Orbit { .. } => "lap",
            Piece::Move { .. } => "move",
            Piece::Hold { .. } if p.is_setpoint => "set-point",
            Piece::Hold { .. } => "hold",
        };
        let what = kind(piece);
        let same: Vec<usize> = (0..flown.len())
            .filter(|i| kind(flown[*i]) == what)
            .collect();
        let of_kind = (
            same.iter().position(|i| *i == idx).unwrap_or(0) + 1,
            same.len(),
        );
        Some(Progress {
            done_s: tau - self.mission_begin_s,
            span_s: self.mission_span_s(),
            piece: (idx + 1, flown.len()),
            in_piece_s: ((tau - piece.t0_s).max(0.0), piece.duration_s),
            what,
            of_kind,
            bridge: self.bridge.map(|b| b.kind.why()),
        })
    }

    /// The queued mission takes over at the end of a piece: hover there, with the new mission loaded.
    pub(super) fn take_queued(&mut self, now: Duration) {
        let Some(q) = self.queued.take() else { return };
        self.link.hover();
        self.phase = Phase::Holding;
        self.event(
            now,
            FlightEvent::QueuedTookOver {
                name: q.mission.name.clone(),
                at_s: q.at_s,
            },
        );
        self.load_mission(q.mission);
    }
}
