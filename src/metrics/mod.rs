//! Flight metrics: the summary that `fly` prints and that `check` recomputes from a recording (both feed
//! the same [`MetricsAccumulator`], so the two agree to rounding); [`estimate`] holds the station's estimate
//! against a recorded real flight's truth, and [`identify`] says what such a flight shows of the vehicle.

use serde::Serialize;

pub mod estimate;
pub mod identify;
mod setpoints;
mod switching;
pub use setpoints::{PointScore, SetPointTotals, SetPoints};
pub use switching::{SwitchSample, SwitchScores, SwitchingTotals};

use crate::record::{FlightObserver, TickRecord};

/// What the metrics need of one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MetricSample {
    /// Time since mission start, ns.
    pub t_ns: i64,
    /// x, z, theta of the vehicle.
    pub x: f64,
    /// z.
    pub z: f64,
    /// theta, rad.
    pub theta: f64,
    /// Reference x_d.
    pub x_d: f64,
    /// Reference z_d.
    pub z_d: f64,
    /// Commanded thrust, N.
    pub u_n: f64,
    /// Thrust bound active.
    pub thrust_bound: bool,
    /// Pitch bound active.
    pub pitch_bound: bool,
    /// Electrical power drawn, W (NaN where unknown: recordings made before the power model).
    pub power_w: f64,
    /// y of the vehicle and y_d (0 where not recorded: planar recordings before 3-D).
    pub y: f64,
    /// y_d.
    pub y_d: f64,
    /// The switching scores' part of the tick.
    pub switch: SwitchSample,
}

impl MetricSample {
    /// From a simulated tick.
    pub fn from_tick(r: &TickRecord) -> Self {
        use crate::model::{THETA, X, Z};
        Self {
            t_ns: r.t_ns,
            x: r.state[X],
            z: r.state[Z],
            theta: r.state[THETA],
            x_d: r.reference.x,
            z_d: r.reference.z,
            u_n: r.control.u_n,
            thrust_bound: r.control.thrust_bound_active,
            pitch_bound: r.control.pitch_bound_active,
            power_w: r.power_w,
            y: r.lateral[crate::model::Y],
            y_d: r.reference.y,
            switch: SwitchSample {
                t_ns: r.t_ns,
                align: r.mode == crate::guidance::Mode::Align,
                leg: r.leg,
                e_lat: r.lateral_control.e_lat,
                epsi: r.lateral_control.epsi,
                w: r.lyapunov.w(),
            },
        }
    }
}

/// Summary of a flight. Field names are the JSON of `fly --json` (see docs/cli.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Control ticks.
    pub ticks: u64,
    /// Metrics "after settle" count ticks at or after this time, s.
    pub settle_time_s: f64,
    /// RMS position error after the settle time, m.
    pub rms_position_error_m: f64,
    /// Largest position error after the settle time, m.
    pub max_position_error_m: f64,
    /// RMS position error over the whole flight, m.
    pub rms_position_error_all_m: f64,
    /// Largest position error over the whole flight, m.
    pub max_position_error_all_m: f64,
    /// Position error at the last tick, m.
    pub final_position_error_m: f64,
    /// Largest |theta|, degrees.
    pub max_abs_theta_deg: f64,
    /// Largest commanded thrust u, N.
    pub max_u_n: f64,
    /// Fraction of ticks with the thrust or the pitch bound active.
    pub saturation_fraction: f64,
    /// Fraction of ticks with the thrust bound active.
    pub thrust_saturation_fraction: f64,
    /// Fraction of ticks with the pitch bound active.
    pub pitch_saturation_fraction: f64,
    /// Integral of u dt (zero-order hold between ticks), N s.
    pub thrust_impulse_ns: f64,
    /// The mission's time from its first tick to its last, s (simulated or real, as the flight was; the one
    /// figure of a flight's length).
    pub mission_time_s: f64,
    /// Electrical energy drawn (zero-order hold between ticks), Wh.
    pub energy_wh: f64,
    /// Energy over the mission's time, W.
    pub mean_power_w: f64,
    /// Largest electrical power at a tick, W.
    pub peak_power_w: f64,
    /// The set-points' totals: arrival time, overshoot, hold error ([`SetPoints`]).
    #[serde(flatten)]
    pub set_point_totals: SetPointTotals,
    /// Every set-point's scores.
    pub points: Vec<PointScore>,
    /// A 3-D flight's switching scores and certificate (a planar flight has no switches).
    #[serde(flatten)]
    pub switching: SwitchingTotals,
}

/// The decay rate lambda0 of mission `m` flown with `gains` and its 3-D gains
/// ([`crate::control::heading::gains_for_mission`]), for the dwell-time bound.
pub fn lambda0_for(m: &crate::mission::Mission, gains: &crate::control::Gains) -> f64 {
    crate::control::certificate::lambda0(
        gains,
        &crate::control::heading::gains_for_mission(m, gains),
    )
}

/// Accumulates [`MetricSample`]s into a [`Summary`].
#[derive(Debug, Clone, Default)]
pub struct MetricsAccumulator {
    settle_time_ns: i64,
    ticks: u64,
    sum_sq_all: f64,
    max_all: f64,
    sum_sq_settled: f64,
    settled: u64,
    max_settled: f64,
    last_error: f64,
    max_theta: f64,
    max_u: f64,
    any_bound: u64,
    thrust_bound: u64,
    pitch_bound: u64,
    impulse: f64,
    energy_j: f64,
    peak_power: f64,
    first_t_ns: Option<i64>,
    prev: Option<MetricSample>,
    set_points: SetPoints,
    switching: SwitchScores,
    spatial: bool,
}

impl MetricsAccumulator {
    /// Metrics with the given settle time.
    pub fn new(settle_time_s: f64) -> Self {
        let settle_time_ns = (settle_time_s * 1e9).round() as i64;
        Self {
            settle_time_ns,
            switching: SwitchScores::new(settle_time_ns, None),
            ..Default::default()
        }
    }

    /// The metrics of mission `m` flown with `gains`: its settle time and acceptance radius, and for a 3-D
    /// mission the error in 3-D and the dwell-time bound of its gains.
    pub fn for_mission(m: &crate::mission::Mission, gains: &crate::control::Gains) -> Self {
        let acc = Self::new(m.settle_time_s).with_acceptance_radius(m.acceptance_radius_m());
        match m.switching {
            Some(_) => acc.spatial(true, lambda0_for(m, gains)),
            None => acc,
        }
    }

    /// A 3-D mission's metrics: set-points are scored in 3-D, and the dwell-time bound is computed with
    /// the flight's decay rate `lambda0` (1/s, [`crate::control::certificate::lambda0`]).
    pub fn spatial(mut self, spatial: bool, lambda0: f64) -> Self {
        self.spatial = spatial;
        self.switching = SwitchScores::new(self.settle_time_ns, Some(lambda0));
        self
    }

    /// Set-points scored with acceptance radius `radius_m` (else [`SetPoints::DEFAULT_RADIUS_M`]).
    pub fn with_acceptance_radius(mut self, radius_m: f64) -> Self {
        self.set_points = SetPoints::new(radius_m);
        self
    }

    /// Adds one tick.
    pub fn add(&mut self, s: MetricSample) {
        if self.spatial {
            self.set_points.add_3d(
                s.t_ns,
                (s.x_d, s.z_d, s.y_d),
                (s.x, s.z, s.y),
                s.switch.align,
            );
        } else {
            self.set_points.add(s.t_ns, (s.x_d, s.z_d), (s.x, s.z));
        }
        self.switching.add(s.switch);
        // The error counts y on every mission: a planar one holds y = 0 (a crosswind that blows the drone off
        // its plane is an error, not nothing); recordings from before 3-D carry y = y_d = 0.
        let e = (s.x_d - s.x).hypot(s.z_d - s.z).hypot(s.y_d - s.y);
        self.ticks += 1;
        self.sum_sq_all += e * e;
        self.max_all = self.max_all.max(e);
        if s.t_ns >= self.settle_time_ns {
            self.settled += 1;
            self.sum_sq_settled += e * e;
            self.max_settled = self.max_settled.max(e);
        }
        self.last_error = e;
        self.max_theta = self.max_theta.max(s.theta.abs());
        self.max_u = self.max_u.max(s.u_n);
        self.any_bound += u64::from(s.thrust_bound || s.pitch_bound);
        self.thrust_bound += u64::from(s.thrust_bound);
        self.pitch_bound += u64::from(s.pitch_bound);
        if let Some(p) = self.prev {
            let dt = (s.t_ns - p.t_ns) as f64 * 1e-9;
            self.impulse += p.u_n * dt;
            self.energy_j += p.power_w * dt;
        }
        // NaN (power unknown) propagates to the energy; the peak keeps it too.
        self.peak_power = if s.power_w.is_nan() || self.peak_power.is_nan() {
            f64::NAN
        } else {
            self.peak_power.max(s.power_w)
        };
        self.first_t_ns.get_or_insert(s.t_ns);
        self.prev = Some(s);
    }

    /// The summary so far.
    pub fn summary(&self) -> Summary {
        // A metric that has no tick to be computed from is NaN (`null` in JSON), never a perfect 0.
        let none = self.ticks == 0;
        let n = self.ticks as f64;
        let or_nan = |v: f64| if none { f64::NAN } else { v };
        let rms = |sum: f64, count: u64| {
            if count == 0 {
                f64::NAN
            } else {
                (sum / count as f64).sqrt()
            }
        };
        let points = self.set_points.points();
        let span_ns = match (self.first_t_ns, self.prev) {
            (Some(a), Some(b)) => b.t_ns - a,
            _ => 0,
        };
        Summary {
            ticks: self.ticks,
            settle_time_s: self.settle_time_ns as f64 / 1e9,
            rms_position_error_m: rms(self.sum_sq_settled, self.settled),
            max_position_error_m: if self.settled == 0 {
                f64::NAN
            } else {
                self.max_settled
            },
            rms_position_error_all_m: rms(self.sum_sq_all, self.ticks),
            max_position_error_all_m: or_nan(self.max_all),
            final_position_error_m: or_nan(self.last_error),
            max_abs_theta_deg: or_nan(self.max_theta.to_degrees()),
            max_u_n: or_nan(self.max_u),
            saturation_fraction: self.any_bound as f64 / n,
            thrust_saturation_fraction: self.thrust_bound as f64 / n,
            pitch_saturation_fraction: self.pitch_bound as f64 / n,
            thrust_impulse_ns: or_nan(self.impulse),
            mission_time_s: or_nan(span_ns as f64 / 1e9),
            energy_wh: or_nan(self.energy_j / 3600.0),
            mean_power_w: if span_ns > 0 {
                self.energy_j / (span_ns as f64 * 1e-9)
            } else {
                f64::NAN
            },
            peak_power_w: or_nan(self.peak_power),
            set_point_totals: SetPointTotals::of(&points),
            points,
            switching: self.switching.totals(),
        }
    }
}

impl FlightObserver for MetricsAccumulator {
    fn tick(&mut self, r: &TickRecord) {
        self.add(MetricSample::from_tick(r));
    }
}
