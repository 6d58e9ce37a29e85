//! One control tick: the part every flight shares ([`MissionTick`]: the gain profile in force, the paper's
//! laws, the arrival of a set-point), flown by the ideal model (`sim::ideal`) and through the link, and the
//! link's own tick around it (the estimate, the abstract-to-real input conversion, the PCMD).

use std::time::Duration;

use super::{DroneFlight, DroneTick};
use crate::control::inputs;
use crate::control::{Controller, Gains};
use crate::guidance::Supervisor;
use crate::link::events::FlightEvent;
use crate::mission::{Advance, LateralMode, Mission, Reference, Sequencer};
use crate::model::{self, Lateral, State};
use crate::record::TickRecord;

/// The part of a control tick that every flight shares, on the ideal model and through the link alike: the
/// gain profile in force where the mission's timeline is, the paper's laws on the (true or estimated) state,
/// and the arrival of a set-point flown "on arrival".
#[derive(Debug, Clone, Default)]
pub struct MissionTick {
    /// The set-points flown "on arrival": what their arrivals skipped of the timeline.
    pub seq: Sequencer,
    /// The gains of the mission's `[profiles]`, in its order.
    profiles: Vec<Gains>,
    /// The profile in force.
    profile: Option<usize>,
    /// A 3-D mission's supervisor.
    pub supervisor: Supervisor,
    /// The switching record of the flight so far.
    pub switching: SwitchLog,
    /// W at the last tick.
    last_w: Option<f64>,
    /// The heading the full-state law faces (the last path heading).
    full_state_psi: Option<f64>,
}

/// What the online dwell-time check needs of the switches so far (the flight's scores keep the rest:
/// [`crate::metrics::SwitchScores`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchLog {
    /// The last switch's mission time, s.
    pub last_s: Option<f64>,
    /// The largest `r_k = W_new / W_old` of the switches within a leg (1 without any: the design's mu).
    pub mu: f64,
}

impl Default for SwitchLog {
    fn default() -> Self {
        Self {
            last_s: None,
            mu: 1.0,
        }
    }
}

/// What one [`MissionTick::step`] computed, and what happened at it.
#[derive(Debug, Clone, PartialEq)]
pub struct TickOutcome {
    /// The tick's record.
    pub record: TickRecord,
    /// A switch of gain profile, then a set-point reached or timed out, in that order.
    pub events: Vec<FlightEvent>,
    /// The set-point's advance, if one came.
    pub advance: Option<Advance>,
}

impl MissionTick {
    /// A mission tick with the gains of the mission's `[profiles]`, in its order (the flight switches at
    /// segment boundaries).
    pub fn new(profiles: Vec<Gains>) -> Self {
        Self {
            profiles,
            ..Self::default()
        }
    }

    /// From the mission's start again: no arrival yet, no profile in force.
    pub fn restart(&mut self) {
        self.seq = Sequencer::default();
        self.profile = None;
        self.supervisor = Supervisor::default();
        self.switching = SwitchLog::default();
        self.last_w = None;
        self.full_state_psi = None;
    }

    /// Tick number `tick` at mission time `t_ns` on `state` toward `reference`. `tau_s` is where on the
    /// mission's timeline the tick falls, or `None` while a smooth move outside the timeline is flown (no
    /// profile switches and no arrivals then).
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        mission: &Mission,
        controller: &mut Controller,
        tick: u64,
        t_ns: i64,
        tau_s: Option<f64>,
        (state, lateral): (State, Lateral),
        reference: Reference,
    ) -> TickOutcome {
        let switched = tau_s.and_then(|tau| {
            switch_profile(mission, &self.profiles, &mut self.profile, tau, controller)
        });
        // A 3-D mission: the supervisor decides the mode, the heading and (in ALIGN) the hold; under the
        // full-state law the mission's reference is flown as it is, its heading turned to while it moves.
        let full_state = controller.settings.law == crate::params::ControlLaw::FullState;
        let (reference, mode, mode_switch, leg) = match (mission.switching, tau_s) {
            (Some(_), Some(tau)) if full_state => {
                // Facing the way the path goes, turned to while it is flown: a move's direction, an orbit's
                // tangent, else the last heading held.
                let psi = match mission.path_heading(tau) {
                    Some(h) => h,
                    None if reference.psidot != 0.0 => reference.psi,
                    None => self.full_state_psi.unwrap_or(reference.psi),
                };
                self.full_state_psi = Some(psi);
                let reference = Reference { psi, ..reference };
                (reference, crate::guidance::Mode::Translate, None, 0)
            }
            (Some(sw), Some(tau)) => {
                controller.cross_track = sw.lateral == LateralMode::Yz;
                let g = self.supervisor.step(
                    mission,
                    &sw,
                    tau,
                    t_ns as f64 * 1e-9,
                    reference,
                    (state[model::X], lateral[model::Y]),
                    lateral[model::PSI],
                    lateral[model::PSIDOT],
                );
                if g.holds_timeline() {
                    // The timeline waits while the heading turns.
                    self.seq.skip_s -= controller.period_s();
                }
                (g.reference, g.mode, g.switched, g.leg as u32)
            }
            _ => (reference, self.supervisor.mode(), None, 0),
        };
        let mut record =
            TickRecord::compute_3d(controller, tick, t_ns, (state, lateral), reference, mode);
        record.leg = leg;
        let mut events = Vec::new();
        if let Some(sw) = switched {
            events.push(profile_event(mission, sw, self.profiles[sw.0], &record));
        }
        let w = record.lyapunov.w();
        if let Some(ms) = mode_switch {
            let w_old = self.last_w.unwrap_or(w);
            let t_s = record.t_s();
            let last = self.switching.last_s.replace(t_s);
            if let Some(prev_s) = last.filter(|_| !ms.leg_start) {
                // Within a leg: the bound with the jumps measured so far (mu = 1 by design, see
                // control::certificate).
                if (w / w_old).is_finite() {
                    self.switching.mu = self.switching.mu.max(w / w_old);
                }
                let lambda0 = crate::control::certificate::lambda0(
                    controller.gains(),
                    controller.heading_gains(),
                );
                let bound_s =
                    crate::control::certificate::dwell_time_bound_s(self.switching.mu, lambda0);
                let interval_s = t_s - prev_s;
                if interval_s < bound_s {
                    events.push(FlightEvent::DwellTimeShort {
                        interval_s,
                        bound_s,
                    });
                }
            }
            events.push(FlightEvent::ModeSwitched {
                from: ms.from.as_str(),
                to: ms.to.as_str(),
                realignment: ms.realignment,
                leg_start: ms.leg_start,
                w_old,
                w_new: w,
            });
        }
        self.last_w = Some(w);
        let (x, z) = (record.state[model::X], record.state[model::Z]);
        // A planar mission's set-points are points of the XZ plane (its y held by the cross-track loop,
        // dead-reckoned, is not part of reaching them).
        let y = match mission.switching {
            Some(_) => record.lateral[model::Y],
            None => record.reference.y,
        };
        let advance = tau_s.and_then(|tau| self.seq.update(mission, tau, x, y, z));
        if let Some(a) = advance {
            events.push(FlightEvent::of_advance(a));
        }
        TickOutcome {
            record,
            events,
            advance,
        }
    }
}

/// Switches `controller` to the gain profile in force at timeline `tau_s` if it changed: the new profile
/// and the segment (from 1) that switched to it.
fn switch_profile(
    m: &Mission,
    profiles: &[Gains],
    current: &mut Option<usize>,
    tau_s: f64,
    controller: &mut Controller,
) -> Option<(usize, usize)> {
    let k = m.profile_at(tau_s).filter(|k| *k < profiles.len())?;
    if *current == Some(k) {
        return None;
    }
    *current = Some(k);
    controller.set_gains(profiles[k]);
    let idx = m.pieces.partition_point(|p| p.t1_s() <= tau_s);
    let segment = m
        .pieces
        .get(idx)
        .or(m.pieces.last())
        .map_or(0, |p| p.segment + 1);
    Some((k, segment))
}

/// The event of a switch to profile `k` by `segment`, with V of the new gain set at the tick `r` it took
/// effect.
fn profile_event(
    m: &Mission,
    (k, segment): (usize, usize),
    gains: Gains,
    r: &TickRecord,
) -> FlightEvent {
    FlightEvent::ProfileSwitched {
        name: m.profiles[k].0.clone(),
        segment,
        gains: Box::new(gains),
        v: [r.lyapunov.v_z, r.lyapunov.v_theta, r.lyapunov.v_x],
    }
}

impl DroneFlight {
    pub(super) fn control_tick(&mut self, now: Duration, t0: Duration) {
        let t_ns = now.saturating_sub(t0).as_nanos() as i64;
        let t_s = t_ns as f64 * 1e-9;
        let reference = self.reference_at(t_s);
        let estimate = self.est.state(now);
        let lateral = self.est.lateral(now);
        if !estimate.iter().all(|v| v.is_finite()) {
            // Never reached through the plausibility checks; if it is, the tick hovers and says so.
            self.ticks_without_estimate += 1;
            self.link.hover();
            if self.ticks_without_estimate == 1
                || self
                    .last_no_estimate_event
                    .is_none_or(|t| now.saturating_sub(t) >= Duration::from_secs(1))
            {
                self.last_no_estimate_event = Some(now);
                let ticks = self.ticks_without_estimate;
                self.event(now, FlightEvent::NoEstimate { ticks });
            }
            return;
        }
        let tau_s = self.bridge.is_none().then(|| self.timeline_s(t_s));
        let out = self.mt.step(
            &self.mission,
            &mut self.controller,
            self.tick,
            t_ns,
            tau_s,
            (estimate, lateral),
            reference,
        );
        if let (Some(tau), Some(Advance::TimedOut { abort: true, .. })) = (tau_s, out.advance) {
            // The mission ends here: on to its end (a stop, then "mission complete").
            self.mt.seq.skip_s += (self.mission_end_s - tau).max(0.0) + 1e-6;
        }
        for e in out.events {
            self.event(now, e);
        }
        let record = out.record;
        self.flown_psi = Some(record.reference.psi);
        let (state, control) = (record.state, record.control);
        let p = self.mission.params;
        let inp = inputs::real_inputs_3d(
            &p,
            &self.cfg.inner,
            (&state, &record.lateral),
            control.u_n,
            control.tau_theta_nm,
            Some(&record.lateral_control),
        );
        if self.link.failsafe_active() {
            // The link is sending the hover command; keep the loop's output out of it.
        } else if inp.finite {
            self.link
                .set_command(inp.roll, inp.pitch, inp.vz, inp.yaw_rate);
        } else {
            self.link.set_command(f64::NAN, 0.0, 0.0, 0.0);
        }
        let nd = self.link.latest();
        let demo = self.link.latest_pose().and_then(|n| n.demo);
        self.tick += 1;
        self.ticks.push_back(DroneTick {
            record,
            inputs: inp,
            sent: self.link.outgoing_pcmd(),
            battery_percent: demo.map_or(f64::NAN, |d| d.battery_percent as f64),
            altitude_m: demo.map_or(f64::NAN, |d| d.altitude_mm as f64 * 1e-3),
            state_bits: nd.map_or(0, |n| n.state.0),
            health: self.link.health(now),
            uncontrolled: self.est.uncontrolled(),
            truth: None,
            truth_lateral: None,
            at: now,
        });
    }
}
