//! Set-point scores: per point the time to arrive, the overshoot past it along the approach and the error
//! during the hold, found from the reference and the pose alone (so that `check` recomputes them from a
//! recording as `fly` computes them in flight).
//!
//! A set-point is a run of ticks over which the reference stays exactly the same for at least
//! [`SetPoints::MIN_HOLD_S`]. Its approach begins where the reference began heading for it: the first tick
//! of the stretch, just before the run, over which the reference's distance to the point never grows (a
//! step: the run's own first tick; a smooth move: the move's first tick). Then, with `r` the acceptance
//! radius and `e(t) = |p(t) - p_d|`:
//! - arrival time: from the approach's start to the first entry into `e <= r` after which the drone stays
//!   within `r` to the run's end (a point never reached counts the whole run, and is counted as missed);
//! - overshoot: the largest `(p(t) - p_d) . d` over the run, `d` the unit vector from the drone's position
//!   at the approach's start to the point (0 if the drone never passes the point; none for a point
//!   already under the drone, closer than 1 mm);
//! - hold error: the RMS of `e` from the arrival to the run's end.
//!
//! In a 3-D flight the ticks in ALIGN (the supervisor turning the drone towards the next point, the
//! reference's position held) are the next point's approach, not a set-point of their own: a corner's hold is
//! its hold, and the turn after it counts in the next corner's arrival time, as an operator waits for it.

use serde::Serialize;

/// The scores of one set-point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PointScore {
    /// The point, m.
    pub x: f64,
    /// The point, m.
    pub z: f64,
    /// The point's y, m (0 in a planar mission).
    pub y: f64,
    /// When its approach began, s (mission time).
    pub approach_start_s: f64,
    /// From the approach's start to the arrival, s (NaN if never reached: see [`Self::reached`]).
    pub arrival_s: f64,
    /// Whether the drone arrived and stayed.
    pub reached: bool,
    /// Largest distance past the point along the approach, m (>= 0).
    pub overshoot_m: f64,
    /// RMS position error from the arrival to the point's end, m (NaN if never reached).
    pub hold_rms_m: f64,
    /// How long the reference stayed on the point, s.
    pub held_s: f64,
    /// From the approach's start to the point's end, s (a missed point's arrival time in the totals).
    pub span_s: f64,
    /// How long the drone held within the radius at the end, s (0 if never reached).
    pub hold_s: f64,
}

#[derive(Debug, Clone, Copy)]
struct Tick {
    t_ns: i64,
    /// (x, z, y).
    reference: (f64, f64, f64),
    pos: (f64, f64, f64),
    /// In ALIGN: part of the next point's approach whatever the reference's distance.
    turning: bool,
}

#[derive(Debug, Clone)]
struct Run {
    target: (f64, f64, f64),
    approach_ns: i64,
    first_ns: i64,
    last_ns: i64,
    dir: Option<(f64, f64, f64)>,
    overshoot_m: f64,
    inside_since_ns: Option<i64>,
    hold_sum_sq: f64,
    hold_n: u64,
}

impl Run {
    fn add(&mut self, t: &Tick, radius_m: f64) {
        let (ex, ez, ey) = (
            t.pos.0 - self.target.0,
            t.pos.1 - self.target.1,
            t.pos.2 - self.target.2,
        );
        // In the plane (y = 0) the XZ values bit for bit.
        let e = ex.hypot(ez).hypot(ey);
        if let Some((dx, dz, dy)) = self.dir {
            self.overshoot_m = self.overshoot_m.max(ex * dx + ez * dz + ey * dy);
        }
        if e <= radius_m {
            if self.inside_since_ns.is_none() {
                self.inside_since_ns = Some(t.t_ns);
                self.hold_sum_sq = 0.0;
                self.hold_n = 0;
            }
            self.hold_sum_sq += e * e;
            self.hold_n += 1;
        } else {
            self.inside_since_ns = None;
        }
        self.last_ns = t.t_ns;
    }

    fn score(&self) -> PointScore {
        let s = |ns: i64| ns as f64 * 1e-9;
        let reached = self.inside_since_ns.is_some();
        PointScore {
            x: self.target.0,
            z: self.target.1,
            y: self.target.2,
            approach_start_s: s(self.approach_ns),
            arrival_s: self
                .inside_since_ns
                .map_or(f64::NAN, |t| s(t - self.approach_ns)),
            reached,
            overshoot_m: self.overshoot_m,
            hold_rms_m: if reached && self.hold_n > 0 {
                (self.hold_sum_sq / self.hold_n as f64).sqrt()
            } else {
                f64::NAN
            },
            held_s: s(self.last_ns - self.first_ns),
            span_s: s(self.last_ns - self.approach_ns),
            hold_s: self.inside_since_ns.map_or(0.0, |t| s(self.last_ns - t)),
        }
    }
}

/// Finds the set-points of a flight tick by tick and scores each.
#[derive(Debug, Clone)]
pub struct SetPoints {
    radius_m: f64,
    prev: Option<Tick>,
    /// The ticks since the last run ended (the reference moving), the last one the newest; at most
    /// [`Self::MAX_APPROACH_S`] of them (a trajectory moves the reference at every tick).
    stretch: std::collections::VecDeque<Tick>,
    run: Option<Run>,
    done: Vec<PointScore>,
}

impl SetPoints {
    /// A reference that stays put shorter than this is no set-point, s.
    pub const MIN_HOLD_S: f64 = 0.5;
    /// An approach is looked for at most this far back, s (a move longer than a minute is a trajectory's).
    pub const MAX_APPROACH_S: f64 = 60.0;
    /// The acceptance radius where a mission names none, m (the waypoints' default).
    pub const DEFAULT_RADIUS_M: f64 = crate::mission::Mission::DEFAULT_ACCEPTANCE_RADIUS_M;

    /// Scores with acceptance radius `radius_m`.
    pub fn new(radius_m: f64) -> Self {
        Self {
            radius_m,
            prev: None,
            stretch: std::collections::VecDeque::new(),
            run: None,
            done: Vec::new(),
        }
    }

    /// Adds one tick: the reference (x_d, z_d) and the position (x, z).
    pub fn add(&mut self, t_ns: i64, reference: (f64, f64), pos: (f64, f64)) {
        self.add_3d(
            t_ns,
            (reference.0, reference.1, 0.0),
            (pos.0, pos.1, 0.0),
            false,
        );
    }

    /// Adds one tick of a 3-D flight: the reference (x_d, z_d, y_d), the position (x, z, y) and whether the
    /// supervisor was turning (ALIGN: the tick belongs to the next point's approach).
    pub fn add_3d(
        &mut self,
        t_ns: i64,
        reference: (f64, f64, f64),
        pos: (f64, f64, f64),
        turning: bool,
    ) {
        let tick = Tick {
            t_ns,
            reference,
            pos,
            turning,
        };
        let same = !turning
            && self.prev.is_some_and(|p| {
                p.reference.0.to_bits() == reference.0.to_bits()
                    && p.reference.1.to_bits() == reference.1.to_bits()
                    && p.reference.2.to_bits() == reference.2.to_bits()
            });
        if same {
            if self.run.is_none() {
                self.open_run();
            }
            if let Some(run) = &mut self.run {
                run.add(&tick, self.radius_m);
            }
        } else {
            if let Some(run) = self.run.take() {
                self.close(run);
            }
            let oldest_ns = t_ns - (Self::MAX_APPROACH_S * 1e9) as i64;
            while self.stretch.front().is_some_and(|t| t.t_ns < oldest_ns) {
                self.stretch.pop_front();
            }
            self.stretch.push_back(tick);
        }
        self.prev = Some(tick);
    }

    /// A run starts at the stretch's newest tick (the reference's first tick on the point).
    fn open_run(&mut self) {
        let Some(first) = self.stretch.back().copied() else {
            return;
        };
        let target = first.reference;
        let dist = |t: &Tick| {
            (t.reference.0 - target.0)
                .hypot(t.reference.1 - target.1)
                .hypot(t.reference.2 - target.2)
        };
        // Back from the run while the reference's distance to the point does not shrink going back in time
        // (it never grew going forward), and through a turn (ALIGN) before the move.
        let mut k = self.stretch.len() - 1;
        while k > 0
            && (self.stretch[k - 1].turning || dist(&self.stretch[k - 1]) >= dist(&self.stretch[k]))
        {
            k -= 1;
        }
        let go = self.stretch[k];
        let (dx, dz, dy) = (
            target.0 - go.pos.0,
            target.1 - go.pos.1,
            target.2 - go.pos.2,
        );
        let len = dx.hypot(dz).hypot(dy);
        let mut run = Run {
            target,
            approach_ns: go.t_ns,
            first_ns: first.t_ns,
            last_ns: first.t_ns,
            dir: (len > 1e-3).then(|| (dx / len, dz / len, dy / len)),
            overshoot_m: 0.0,
            inside_since_ns: None,
            hold_sum_sq: 0.0,
            hold_n: 0,
        };
        run.add(&first, self.radius_m);
        self.stretch.clear();
        self.run = Some(run);
    }

    fn close(&mut self, run: Run) {
        if (run.last_ns - run.first_ns) as f64 * 1e-9 >= Self::MIN_HOLD_S {
            self.done.push(run.score());
        }
    }

    /// The scores of every set-point so far (the one the reference is on counts to now).
    pub fn points(&self) -> Vec<PointScore> {
        let mut out = self.done.clone();
        if let Some(run) = &self.run
            && (run.last_ns - run.first_ns) as f64 * 1e-9 >= Self::MIN_HOLD_S
        {
            out.push(run.score());
        }
        out
    }
}

impl Default for SetPoints {
    /// With [`SetPoints::DEFAULT_RADIUS_M`].
    fn default() -> Self {
        Self::new(Self::DEFAULT_RADIUS_M)
    }
}

/// What a flight's set-points sum to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SetPointTotals {
    /// Set-points scored.
    pub set_points: usize,
    /// Set-points never reached (or not stayed at).
    pub points_missed: usize,
    /// Sum over the set-points of the time to arrive, s (a point never reached counts how long the reference
    /// stayed on it).
    pub arrival_time_s: f64,
    /// Largest overshoot of any set-point, m.
    pub max_overshoot_m: f64,
    /// RMS position error over every set-point's hold, m.
    pub hold_rms_m: f64,
}

impl SetPointTotals {
    /// The totals of `points` (NaN where there is no point to score).
    pub fn of(points: &[PointScore]) -> Self {
        if points.is_empty() {
            return Self {
                set_points: 0,
                points_missed: 0,
                arrival_time_s: f64::NAN,
                max_overshoot_m: f64::NAN,
                hold_rms_m: f64::NAN,
            };
        }
        let arrival = points
            .iter()
            .map(|p| if p.reached { p.arrival_s } else { p.span_s })
            .sum();
        // The hold RMS over every point's hold, each weighed by the hold's length.
        let (mut sum, mut w) = (0.0, 0.0);
        for p in points.iter().filter(|p| p.reached && p.hold_s > 0.0) {
            sum += p.hold_rms_m * p.hold_rms_m * p.hold_s;
            w += p.hold_s;
        }
        Self {
            set_points: points.len(),
            points_missed: points.iter().filter(|p| !p.reached).count(),
            arrival_time_s: arrival,
            max_overshoot_m: points.iter().map(|p| p.overshoot_m).fold(0.0, f64::max),
            hold_rms_m: if w > 0.0 { (sum / w).sqrt() } else { f64::NAN },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A step from (0, 1) to (2, 1) at t = 1 s, the drone following a first-order lag of `tau_s` that
    /// passes the point by `over_m` before it settles.
    fn step(tau_s: f64, over_m: f64) -> Vec<PointScore> {
        let mut sp = SetPoints::new(0.05);
        let dt = 0.005;
        for k in 0..2400 {
            let t = k as f64 * dt;
            let (x_d, x) = if t < 1.0 {
                (0.0, 0.0)
            } else {
                let s = (t - 1.0) / tau_s;
                // Rises to 2, passing it by about over_m near s = 1 when over_m > 0, then settles at 2.
                (
                    2.0,
                    2.0 - 2.0 * (-3.0 * s).exp() + over_m * s * (1.0 - s).exp(),
                )
            };
            sp.add((t * 1e9).round() as i64, (x_d, 1.0), (x, 1.0));
        }
        sp.points()
    }

    #[test]
    fn a_step_is_scored_from_the_step_to_the_entry_that_stays() {
        let p = step(1.0, 0.0);
        assert_eq!(p.len(), 2, "{p:?}");
        let (first, second) = (p[0], p[1]);
        // The hold before the step: already there.
        assert!(
            first.reached && first.arrival_s == 0.0 && first.overshoot_m == 0.0,
            "{first:?}"
        );
        // e = 2 exp(-3 s) <= 0.05 at s = ln(40) / 3 = 1.230 s after the step.
        assert!((second.approach_start_s - 1.0).abs() < 1e-9, "{second:?}");
        assert!(
            (second.arrival_s - 40f64.ln() / 3.0).abs() < 0.01,
            "{second:?}"
        );
        assert!(second.overshoot_m.abs() < 1e-12);
        assert!(
            second.hold_rms_m < 0.05 && second.hold_s > 7.0,
            "{second:?}"
        );
        let t = SetPointTotals::of(&p);
        assert_eq!((t.set_points, t.points_missed), (2, 0));
        assert!((t.arrival_time_s - second.arrival_s).abs() < 1e-12);
    }

    #[test]
    fn an_overshoot_is_measured_along_the_approach_and_a_miss_counts_its_whole_span() {
        let p = step(1.0, 0.3);
        // Past the point by 0.3 s e^(1-s) - 2 e^(-3s) at its largest: about 0.2 m, at s just over 1.
        assert!((0.18..0.3).contains(&p[1].overshoot_m), "{:?}", p[1]);
        // Arrived (and stayed) only once back within 5 cm, later than without the overshoot.
        assert!(
            p[1].arrival_s > step(1.0, 0.0)[1].arrival_s + 1.0,
            "{:?}",
            p[1]
        );
        // A drone that never gets there.
        let mut sp = SetPoints::new(0.05);
        for k in 0..400 {
            let x_d = if k < 200 { 0.0 } else { 1.0 };
            sp.add(k * 5_000_000, (x_d, 1.0), (0.0, 1.0));
        }
        let p = sp.points();
        assert!(!p[1].reached && p[1].arrival_s.is_nan(), "{:?}", p[1]);
        let t = SetPointTotals::of(&p);
        assert_eq!(t.points_missed, 1);
        assert!((t.arrival_time_s - p[1].span_s).abs() < 1e-12, "{t:?}");
    }

    #[test]
    fn a_turn_in_align_is_the_next_points_approach_not_a_point_of_its_own() {
        // 0-2 s on (0, 1, 0); 2-5 s turning there (ALIGN); 5-6 s a move to (1, 1, 1); then 3 s held there.
        let mut sp = SetPoints::new(0.05);
        for k in 0..=1800 {
            let t = k as f64 * 0.005;
            let (reference, turning) = if t < 2.0 {
                ((0.0, 1.0, 0.0), false)
            } else if t < 5.0 {
                // The held position computed another way: a last-bit difference, as the supervisor's is.
                ((1e-12, 1.0, 0.0), true)
            } else if t < 6.0 {
                ((t - 5.0, 1.0, t - 5.0), false)
            } else {
                ((1.0, 1.0, 1.0), false)
            };
            sp.add_3d(k * 5_000_000, reference, reference, turning);
        }
        let p = sp.points();
        assert_eq!(p.len(), 2, "{p:?}");
        // The second point's approach starts when the turn starts: its arrival counts the turn and the move.
        assert!((p[1].approach_start_s - 2.0).abs() < 0.01, "{:?}", p[1]);
        assert!((p[1].arrival_s - 4.0).abs() < 0.01, "{:?}", p[1]);
        // The first point's hold ends where the turn begins.
        assert!((p[0].held_s - 2.0).abs() < 0.01, "{:?}", p[0]);
        // Not turning, the same ticks make the turn's hold a point of its own.
        let mut sp = SetPoints::new(0.05);
        for k in 0..=1800 {
            let t = k as f64 * 0.005;
            let r = if t < 2.0 {
                (0.0, 1.0, 0.0)
            } else if t < 5.0 {
                (1e-12, 1.0, 0.0)
            } else if t < 6.0 {
                (t - 5.0, 1.0, t - 5.0)
            } else {
                (1.0, 1.0, 1.0)
            };
            sp.add_3d(k * 5_000_000, r, r, false);
        }
        assert_eq!(sp.points().len(), 3);
    }
}
