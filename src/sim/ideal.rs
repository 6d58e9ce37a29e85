//! A mission flown on the ideal model: RK4 physics at a fixed step, the controller at its own rate with a
//! zero-order hold between ticks, in simulated time.

use crate::control::{Controller, Gains};
use crate::link::events::FlightEvent;
use crate::link::flight::MissionTick;
use crate::mission::{Advance, Mission};
use crate::model::{self, Plant, State};
use crate::record::{FlightObserver, Level, TickRecord};

/// A flight of a mission on the ideal PVTOL plant.
#[derive(Debug, Clone)]
pub struct IdealFlight {
    mission: Mission,
    /// The controller (its gains may be changed between ticks).
    pub controller: Controller,
    /// The plant.
    pub plant: Plant,
    tick: u64,
    last_tick: u64,
    /// The tick every flight shares: the gain profile in force and the set-points flown "on arrival".
    mt: MissionTick,
    /// A set-point timed out with `on_timeout = "abort"`: the mission ended there.
    aborted: bool,
    /// Stopped at `limit_ns` of flying before the mission's end.
    overran: bool,
    /// [`Mission::flight_time_limit_s`], ns.
    limit_ns: i64,
    events: Vec<(i64, FlightEvent)>,
}

impl IdealFlight {
    /// A flight starting at rest at the mission's start point.
    pub fn new(mission: &Mission, gains: Gains) -> Self {
        Self::with_state(
            mission,
            gains,
            model::state_at_rest(mission.start.0, mission.start.1),
        )
    }

    /// A flight starting from a given state.
    pub fn with_state(mission: &Mission, gains: Gains, state: State) -> Self {
        let mut controller = Controller::new(gains, mission.params, mission.control);
        controller.set_heading_gains(crate::control::heading::gains_for_mission(mission, &gains));
        let period_ns = mission.control.control_period_ns();
        let last_tick = ((mission.duration_s() * 1e9) / period_ns as f64).round() as u64;
        Self {
            mission: mission.clone(),
            controller,
            plant: {
                let mut p = Plant::new(mission.params, state);
                p.lateral[model::Y] = mission.start_y;
                p
            },
            tick: 0,
            last_tick,
            mt: MissionTick::default(),
            aborted: false,
            overran: false,
            limit_ns: (mission.flight_time_limit_s() * 1e9).round() as i64,
            events: Vec::new(),
        }
    }

    /// Whether the flight was stopped at [`Mission::flight_time_limit_s`] of flying before its mission's end
    /// (ALIGN waiting on a turn that does not end).
    pub fn overran(&self) -> bool {
        self.overran
    }

    /// The gains of the mission's `[profiles]`, in its order (the flight switches at segment boundaries).
    pub fn with_profiles(mut self, profiles: Vec<Gains>) -> Self {
        self.mt = MissionTick::new(profiles);
        self
    }

    /// The mission being flown.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// Number of control ticks in the whole flight (ticks at 0, T, ..., the mission's end).
    pub fn total_ticks(&self) -> u64 {
        self.last_tick + 1
    }

    /// The time of the next tick [`Self::step`] computes, s.
    pub fn next_tick_s(&self) -> f64 {
        (self.tick as i64 * self.mission.control.control_period_ns()) as f64 * 1e-9
    }

    /// Replaces the gains from the next tick on.
    pub fn set_gains(&mut self, gains: Gains) {
        self.controller.set_gains(gains);
    }

    /// Runs one control tick and integrates the plant to the next one; `None` once the mission is over.
    pub fn step(&mut self) -> Option<TickRecord> {
        let period_ns = self.mission.control.control_period_ns();
        let t_ns = self.tick as i64 * period_ns;
        // The mission's timeline runs ahead of its clock by what arrivals skipped.
        let skip_ns = (self.mt.seq.skip_s * 1e9).round() as i64;
        let tau_ns = t_ns + skip_ns;
        if self.aborted || tau_ns > self.last_tick as i64 * period_ns {
            return None;
        }
        // Every second flown counts, ALIGN's waits included: no flight runs past its mission's limit.
        if t_ns > self.limit_ns {
            self.overran = true;
            return None;
        }
        let tau_s = tau_ns as f64 * 1e-9;
        let reference = self.mission.reference(tau_s);
        let out = self.mt.step(
            &self.mission,
            &mut self.controller,
            self.tick,
            t_ns,
            Some(tau_s),
            (self.plant.state, self.plant.lateral),
            reference,
        );
        let record = out.record;
        // Zero-order hold until the next tick, in physics steps (the last one shortened if needed).
        let h_ns = self.mission.control.physics_step_ns();
        let mut done = 0;
        while done < period_ns {
            let h = h_ns.min(period_ns - done);
            self.plant
                .step_3d(&record.rotors, &record.lateral_torques(), h as f64 * 1e-9);
            done += h;
        }
        self.tick += 1;
        self.aborted = matches!(out.advance, Some(Advance::TimedOut { abort: true, .. }));
        self.events
            .extend(out.events.into_iter().map(|e| (t_ns, e)));
        Some(record)
    }

    /// The events since the last call (set-points reached or timed out), with their mission time, ns.
    pub fn take_events(&mut self) -> Vec<(i64, FlightEvent)> {
        std::mem::take(&mut self.events)
    }

    /// Flies the whole mission, as fast as the machine allows.
    pub fn run(&mut self, observer: &mut dyn FlightObserver) {
        observer.gains_changed(0, self.controller.gains(), "initial gains", Level::Info);
        while let Some(r) = self.step() {
            observer.tick(&r);
            for (t_ns, e) in self.take_events() {
                observer.event(t_ns, e.level(), &e.to_string());
            }
        }
        observer.finish();
    }
}
