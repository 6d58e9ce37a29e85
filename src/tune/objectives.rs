//! What a tune minimises: the scores an operator means, per mission kind.

use crate::metrics::Summary;
use crate::mission::Mission;

/// A flight's scores (the same figures as `fly --json` and `check --json`; see [`Summary`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Scores {
    /// Tracking: RMS position error after the settle time, m.
    pub error_m: f64,
    /// Tracking: largest position error after the settle time, m.
    pub tracking_max_m: f64,
    /// Mission time, s.
    pub time_s: f64,
    /// Energy, Wh.
    pub energy_wh: f64,
    /// Peak electrical power, W.
    pub peak_w: f64,
    /// Fraction of ticks with a bound active.
    pub saturation: f64,
    /// Set-points: the sum of the times to arrive, s.
    pub arrival_s: f64,
    /// Set-points: the largest overshoot, m.
    pub overshoot_m: f64,
    /// Set-points: the RMS error during the holds, m.
    pub hold_m: f64,
    /// Set-points never reached.
    pub missed: f64,
    /// A 3-D flight: the RMS cross-track error after the settle time, m (0 on a planar flight).
    pub cross_track_m: f64,
}

impl Scores {
    /// The scores of a flight's summary.
    pub fn of(s: &Summary) -> Self {
        let t = &s.set_point_totals;
        Self {
            error_m: s.rms_position_error_m,
            tracking_max_m: s.max_position_error_m,
            time_s: s.mission_time_s,
            energy_wh: s.energy_wh,
            peak_w: s.peak_power_w,
            saturation: s.saturation_fraction,
            arrival_s: t.arrival_time_s,
            overshoot_m: t.max_overshoot_m,
            hold_m: t.hold_rms_m,
            missed: t.points_missed as f64,
            cross_track_m: s.switching.cross_track_rms_m,
        }
    }

    /// The scores every flight has (the set-point ones are NaN on a mission without set-points).
    pub fn finite(&self) -> bool {
        [self.error_m, self.time_s, self.energy_wh, self.peak_w]
            .iter()
            .all(|v| v.is_finite())
    }

    /// Each score folded over several flights by `f` (the mean, the worst).
    pub fn fold(all: &[Scores], f: impl Fn(&mut dyn Iterator<Item = f64>) -> f64) -> Self {
        let get = |g: fn(&Scores) -> f64| f(&mut all.iter().map(g));
        Self {
            error_m: get(|s| s.error_m),
            tracking_max_m: get(|s| s.tracking_max_m),
            time_s: get(|s| s.time_s),
            energy_wh: get(|s| s.energy_wh),
            peak_w: get(|s| s.peak_w),
            saturation: get(|s| s.saturation),
            arrival_s: get(|s| s.arrival_s),
            overshoot_m: get(|s| s.overshoot_m),
            hold_m: get(|s| s.hold_m),
            missed: get(|s| s.missed),
            cross_track_m: get(|s| s.cross_track_m),
        }
    }

    /// A failed flight's scores: worse than any.
    pub fn failed() -> Self {
        Self {
            error_m: f64::INFINITY,
            tracking_max_m: f64::INFINITY,
            time_s: f64::INFINITY,
            energy_wh: f64::INFINITY,
            peak_w: f64::INFINITY,
            saturation: 1.0,
            arrival_s: f64::INFINITY,
            overshoot_m: f64::INFINITY,
            hold_m: f64::INFINITY,
            missed: f64::INFINITY,
            cross_track_m: f64::INFINITY,
        }
    }

    /// The values of `objectives`.
    pub fn values(&self, objectives: &[Objective]) -> Vec<f64> {
        objectives.iter().map(|o| o.of(self)).collect()
    }
}

/// A score to minimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// Set-points: the sum of the times to arrive.
    Arrival,
    /// Set-points: the largest overshoot past a point along its approach.
    Overshoot,
    /// Set-points: the RMS error during the holds.
    Hold,
    /// Trajectories: the RMS position error after the settle time.
    Tracking,
    /// Trajectories: the largest position error after the settle time.
    TrackingMax,
    /// Energy drawn.
    Energy,
    /// Peak electrical power.
    PeakPower,
    /// Mission time.
    Time,
    /// 3-D missions: the RMS cross-track error after the settle time.
    CrossTrack,
}

impl Objective {
    /// Every objective.
    pub const ALL: [Objective; 9] = [
        Self::Arrival,
        Self::Overshoot,
        Self::Hold,
        Self::Tracking,
        Self::TrackingMax,
        Self::Energy,
        Self::PeakPower,
        Self::Time,
        Self::CrossTrack,
    ];

    /// Its name on the command line and in `front.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Arrival => "arrival",
            Self::Overshoot => "overshoot",
            Self::Hold => "hold",
            Self::Tracking => "tracking",
            Self::TrackingMax => "tracking_max",
            Self::Energy => "energy",
            Self::PeakPower => "peak_power",
            Self::Time => "time",
            Self::CrossTrack => "cross_track",
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Arrival | Self::Time => "s",
            Self::Overshoot
            | Self::Hold
            | Self::Tracking
            | Self::TrackingMax
            | Self::CrossTrack => "m",
            Self::Energy => "Wh",
            Self::PeakPower => "W",
        }
    }

    /// Its value in `s`.
    pub fn of(self, s: &Scores) -> f64 {
        match self {
            Self::Arrival => s.arrival_s,
            Self::Overshoot => s.overshoot_m,
            Self::Hold => s.hold_m,
            Self::Tracking => s.error_m,
            Self::TrackingMax => s.tracking_max_m,
            Self::Energy => s.energy_wh,
            Self::PeakPower => s.peak_w,
            Self::Time => s.time_s,
            Self::CrossTrack => s.cross_track_m,
        }
    }

    /// The smallest scale it is normalised by (a shipped score of 0, as an overshoot can be, would make
    /// every candidate infinitely worse).
    pub fn floor(self) -> f64 {
        match self {
            Self::Arrival | Self::Time => 0.1,
            Self::Overshoot => 0.01,
            Self::Hold | Self::Tracking | Self::TrackingMax | Self::CrossTrack => 1e-3,
            Self::Energy => 1e-6,
            Self::PeakPower => 1.0,
        }
    }

    /// What it is normalised by: the shipped gains' score `shipped`, at least [`Self::floor`].
    pub fn scale(self, shipped: &Scores) -> f64 {
        self.of(shipped).abs().max(self.floor())
    }

    /// The objective `precise` is chosen on among `objectives`: the overshoot, else the tracking error, else
    /// the hold error.
    pub fn precise_among(objectives: &[Objective]) -> Option<Objective> {
        [Self::Overshoot, Self::Tracking, Self::Hold]
            .into_iter()
            .find(|o| objectives.contains(o))
    }

    /// A comma-separated list (`arrival,overshoot,energy`).
    pub fn parse_list(text: &str) -> Result<Vec<Objective>, String> {
        let mut out: Vec<Objective> = Vec::new();
        for word in text.split(',').map(str::trim) {
            let o = Self::ALL
                .into_iter()
                .find(|o| o.name() == word)
                .ok_or_else(|| {
                    let names: Vec<&str> = Self::ALL.iter().map(|o| o.name()).collect();
                    format!(
                        "`{}` is no objective: expected some of {}",
                        crate::text::clip(word),
                        names.join(", ")
                    )
                })?;
            if out.contains(&o) {
                return Err(format!("`{word}` is named twice"));
            }
            out.push(o);
        }
        if !(2..=MAX_OBJECTIVES).contains(&out.len()) {
            return Err(format!(
                "expected 2 to {MAX_OBJECTIVES} objectives, got {}",
                out.len()
            ));
        }
        Ok(out)
    }

    /// The objectives of a mission by its kind: arrival time, overshoot and energy for set-points;
    /// tracking RMS and energy for a mission with a trajectory (an ellipse); a 3-D mission adds the
    /// cross-track RMS (what its lateral and yaw loops are for).
    pub fn defaults(m: &Mission) -> Vec<Objective> {
        let mut o = if m.has_trajectory() {
            vec![Self::Tracking, Self::Energy]
        } else {
            vec![Self::Arrival, Self::Overshoot, Self::Energy]
        };
        if m.switching.is_some() {
            o.insert(o.len() - 1, Self::CrossTrack);
        }
        o
    }
}

/// At most this many objectives (the front and its hypervolume stay cheap and legible).
pub const MAX_OBJECTIVES: usize = 4;

/// A list of objectives that is `Copy` (for [`super::TuneSettings`]); empty means the mission's defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Objectives {
    list: [Option<Objective>; MAX_OBJECTIVES],
}

impl Objectives {
    /// These objectives (at most [`MAX_OBJECTIVES`]; more are dropped).
    pub fn new(list: &[Objective]) -> Self {
        let mut out = Self::default();
        for (slot, o) in out.list.iter_mut().zip(list) {
            *slot = Some(*o);
        }
        out
    }

    /// The objectives for mission `m`: these, or its defaults if none were given.
    pub fn for_mission(&self, m: &Mission) -> Vec<Objective> {
        let given: Vec<Objective> = self.list.iter().flatten().copied().collect();
        if given.is_empty() {
            Objective::defaults(m)
        } else {
            given
        }
    }
}
