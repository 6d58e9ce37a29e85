//! The station's estimate held against a recorded flight's truth ([`compare`]), and what the log itself
//! says of navdata's signs and scales ([`log_facts`]).
//!
//! The comparison fixes the estimate's frame once, at its first packet, and fits nothing: the estimator's x
//! axis is the drone's heading at its first packet and its origin is where that packet found it, so the
//! estimate is turned by the truth's heading there and moved to the truth's position there. Every error
//! after that is the estimate's own (its dead reckoning's drift, its heading's).

use serde::Serialize;

use crate::sim::replay::Replay;
use crate::sim::replay::log::{FlightLog, Truth};

/// Altitude above which the truth counts as airborne, m.
pub const AIRBORNE_M: f64 = 0.2;

/// The estimate against the truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EstimateReport {
    /// Packets the drone sent.
    pub sent: usize,
    /// Packets that arrived.
    pub arrived: usize,
    /// Packets the link dropped.
    pub dropped: u64,
    /// Packets the estimate took.
    pub accepted: usize,
    /// Confirmed heading jumps.
    pub heading_jumps: usize,
    /// Horizontal error |(x, y) - truth|: RMS over the accepted packets, m.
    pub horizontal_rms_m: f64,
    /// Its largest, m.
    pub horizontal_max_m: f64,
    /// At the last packet, m.
    pub horizontal_final_m: f64,
    /// Heading error: RMS, deg.
    pub heading_rms_deg: f64,
    /// Its largest |.|, deg.
    pub heading_max_deg: f64,
    /// At the last packet, deg.
    pub heading_final_deg: f64,
    /// Altitude error while airborne: RMS, m.
    pub altitude_rms_m: f64,
    /// The estimate's lag behind the truth: the delay of the truth's horizontal velocity that the
    /// estimate's fits best, s.
    pub velocity_lag_s: f64,
    /// The same for the altitude, s.
    pub altitude_lag_s: f64,
}

/// The truth at `t_s` from the log's start, interpolated between samples (None before or after the log,
/// or where it has no truth).
pub fn truth_at(log: &FlightLog, t_s: f64) -> Option<Truth> {
    let t0 = log.samples.first()?.t_s;
    let t = t0 + t_s;
    let k = log.samples.partition_point(|s| s.t_s <= t);
    if k == 0 {
        return None;
    }
    let a = log.samples.get(k - 1)?;
    let ta = a.truth?;
    let Some(b) = log.samples.get(k) else {
        return (t - a.t_s < 0.05).then_some(ta);
    };
    let tb = b.truth?;
    let w = if b.t_s > a.t_s {
        (t - a.t_s) / (b.t_s - a.t_s)
    } else {
        0.0
    };
    let lerp = |p: f64, q: f64| p + w * (q - p);
    Some(Truth {
        x_m: lerp(ta.x_m, tb.x_m),
        y_m: lerp(ta.y_m, tb.y_m),
        z_m: lerp(ta.z_m, tb.z_m),
        yaw_deg: ta.yaw_deg + w * wrap_deg(tb.yaw_deg - ta.yaw_deg),
        roll_deg: None,
        pitch_deg: None,
    })
}

/// An angle in degrees wrapped to [-180, 180).
pub fn wrap_deg(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
}

/// The estimate of `replay` against the truth of `log`; None where the log has no truth or nothing was
/// accepted.
pub fn compare(log: &FlightLog, replay: &Replay) -> Option<EstimateReport> {
    if !log.has_truth() {
        return None;
    }
    let first = replay.track.first()?;
    let origin = truth_at(log, first.t_s)?;
    let th = origin.yaw_deg.to_radians();
    let (c, s) = (th.cos(), th.sin());
    let world = |x: f64, y: f64| (origin.x_m + c * x - s * y, origin.y_m + s * x + c * y);
    let mut horizontal = Vec::new();
    let mut heading = Vec::new();
    let mut altitude = Vec::new();
    for p in &replay.track {
        let Some(t) = truth_at(log, p.t_s) else {
            continue;
        };
        let (x, y) = world(p.x, p.y);
        horizontal.push((x - t.x_m).hypot(y - t.y_m));
        heading.push(wrap_deg(p.psi.to_degrees() + origin.yaw_deg - t.yaw_deg));
        if t.z_m > AIRBORNE_M {
            altitude.push(p.z - t.z_m);
        }
    }
    let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    // The lag: the estimate at t against the truth at t - lag, lags of 0 to 300 ms.
    let lag_of = |residual: &dyn Fn(f64, &crate::sim::replay::EstimatePoint) -> Option<f64>| {
        (0..=60)
            .map(|k| k as f64 * 0.005)
            .map(|lag| {
                let e: Vec<f64> = replay
                    .track
                    .iter()
                    .filter_map(|p| residual(lag, p))
                    .collect();
                (lag, rms(&e))
            })
            .filter(|(_, r)| r.is_finite())
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(f64::NAN, |(lag, _)| lag)
    };
    let velocity_lag_s = lag_of(&|lag, p| {
        let (a, b) = (
            truth_at(log, p.t_s - lag - 0.05)?,
            truth_at(log, p.t_s - lag + 0.05)?,
        );
        if a.z_m < AIRBORNE_M {
            return None;
        }
        let (vx, vy) = ((b.x_m - a.x_m) / 0.1, (b.y_m - a.y_m) / 0.1);
        let (ex, ey) = (c * p.xdot - s * p.ydot, s * p.xdot + c * p.ydot);
        Some((ex - vx).hypot(ey - vy))
    });
    let altitude_lag_s = lag_of(&|lag, p| {
        let t = truth_at(log, p.t_s - lag)?;
        (t.z_m > AIRBORNE_M).then_some(p.z - t.z_m)
    });
    Some(EstimateReport {
        sent: replay.sent,
        arrived: replay.arrived,
        dropped: replay.dropped,
        accepted: replay.track.len(),
        heading_jumps: replay.heading_jumps.len(),
        horizontal_rms_m: rms(&horizontal),
        horizontal_max_m: max_abs(&horizontal),
        horizontal_final_m: horizontal.last().copied().unwrap_or(f64::NAN),
        heading_rms_deg: rms(&heading),
        heading_max_deg: max_abs(&heading),
        heading_final_deg: heading.last().copied().unwrap_or(f64::NAN),
        altitude_rms_m: rms(&altitude),
        velocity_lag_s,
        altitude_lag_s,
    })
}

/// What a log with truth says of navdata's signs and scales (airborne, on a 0.1 s grid).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LogFacts {
    /// Correlation of navdata's yaw rate with the truth's clockwise yaw rate: near +1 when navdata counts yaw
    /// clockwise, near -1 were it counter-clockwise.
    pub yaw_rate_r_clockwise: f64,
    /// Navdata's forward velocity against the truth's (least squares through zero): 1 where it reads true.
    pub vx_gain: f64,
    /// Navdata's rightward velocity against the truth's.
    pub vy_gain: f64,
    /// Correlation of navdata's rightward velocity with the truth's.
    pub vy_r: f64,
}

/// Pearson's correlation of two series (NaN under two points).
pub(crate) fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()) as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// The signs and scales of `log`'s navdata against its truth; None without truth.
pub fn log_facts(log: &FlightLog) -> Option<LogFacts> {
    if !log.has_truth() {
        return None;
    }
    let nav_at = |t: f64| log.sample_at(t);
    let dt = 0.1;
    let (mut nav_rate, mut true_rate_cw) = (Vec::new(), Vec::new());
    let (mut nav_f, mut true_f, mut nav_r, mut true_r) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut t = 0.0;
    while t + dt <= log.duration_s() {
        let (Some(a), Some(b), Some(ta), Some(tb)) = (
            nav_at(t),
            nav_at(t + dt),
            truth_at(log, t),
            truth_at(log, t + dt),
        ) else {
            break;
        };
        t += dt;
        if ta.z_m < AIRBORNE_M || tb.z_m < AIRBORNE_M {
            continue;
        }
        let turned = wrap_deg(b.yaw_deg - a.yaw_deg);
        // A reference jump is no rate.
        if turned.abs() < 30.0 {
            nav_rate.push(turned / dt);
            true_rate_cw.push(-wrap_deg(tb.yaw_deg - ta.yaw_deg) / dt);
        }
        // The truth's velocity in the body frame (x forward, y right).
        let (vx, vy) = ((tb.x_m - ta.x_m) / dt, (tb.y_m - ta.y_m) / dt);
        let psi = (0.5 * (ta.yaw_deg + tb.yaw_deg)).to_radians();
        let forward = vx * psi.cos() + vy * psi.sin();
        let right = vx * psi.sin() - vy * psi.cos();
        nav_f.push(0.5 * (a.vx_mps + b.vx_mps));
        true_f.push(forward);
        nav_r.push(0.5 * (a.vy_mps + b.vy_mps));
        true_r.push(right);
    }
    let gain = |nav: &[f64], truth: &[f64]| {
        nav.iter().zip(truth).map(|(n, t)| n * t).sum::<f64>()
            / truth.iter().map(|t| t * t).sum::<f64>()
    };
    Some(LogFacts {
        yaw_rate_r_clockwise: correlation(&nav_rate, &true_rate_cw),
        vx_gain: gain(&nav_f, &true_f),
        vy_gain: gain(&nav_r, &true_r),
        vy_r: correlation(&nav_r, &true_r),
    })
}

/// How the drone's own hover loop answers a drift: the tilt it commands against a body velocity
/// ([`HOVER_BRAKE_LAG_S`] later, through its attitude loop), fitted by least squares with an offset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HoverBrake {
    /// Pitch (+ nose up) per m/s forward, deg/(m/s): positive, it brakes.
    pub pitch_deg_per_mps: f64,
    /// Correlation of the pitch with the forward velocity.
    pub pitch_r: f64,
    /// Roll (+ right side down) per m/s rightward, deg/(m/s): negative, it brakes.
    pub roll_deg_per_mps: f64,
    /// Correlation of the roll with the rightward velocity.
    pub roll_r: f64,
}

/// The delay at which a hover loop's tilt is compared with the velocity it answers: 0.2 s, where the real
/// AR.Drone 2.0's fit is best (of 0, 0.05, 0.1, 0.2, 0.3 and 0.5 s).
pub const HOVER_BRAKE_LAG_S: f64 = 0.2;

/// One hover sample: time (s), body velocity forward and right (m/s), pitch (+ nose up) and roll
/// (+ right side down), deg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoverSample {
    /// s.
    pub t_s: f64,
    /// m/s forward.
    pub forward_mps: f64,
    /// m/s right.
    pub right_mps: f64,
    /// deg, + nose up.
    pub pitch_deg: f64,
    /// deg, + right side down.
    pub roll_deg: f64,
}

/// The hover loop's answer in `samples` (in time order, all in hover): None under 50 samples.
pub fn hover_brake(samples: &[HoverSample]) -> Option<HoverBrake> {
    let (mut f, mut r, mut pitch, mut roll) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut j = 0;
    for s in samples {
        let at = s.t_s + HOVER_BRAKE_LAG_S;
        while j < samples.len() && samples[j].t_s < at {
            j += 1;
        }
        let Some(later) = samples.get(j) else { break };
        f.push(s.forward_mps);
        r.push(s.right_mps);
        pitch.push(later.pitch_deg);
        roll.push(later.roll_deg);
    }
    if f.len() < 50 {
        return None;
    }
    // Least squares with an offset: the slope is cov / var.
    let slope = |x: &[f64], y: &[f64]| {
        let n = x.len() as f64;
        let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
        let cov: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
        let var: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
        cov / var
    };
    Some(HoverBrake {
        pitch_deg_per_mps: slope(&f, &pitch),
        pitch_r: correlation(&f, &pitch),
        roll_deg_per_mps: slope(&r, &roll),
        roll_r: correlation(&r, &roll),
    })
}

/// The hover loop's answer in a flight log: its airborne navdata from `from_s` on, and at least 2 s after
/// the altitude first reads airborne (the take-off's climb over). A stretch where something else pushes the
/// drone (a wind it leans into) is left before `from_s`: there the tilt answers the push, not the drift.
pub fn log_hover_brake(log: &FlightLog, from_s: f64) -> Option<HoverBrake> {
    let airborne = log.samples.iter().find(|s| s.altitude_m > AIRBORNE_M)?.t_s;
    let from_s = from_s.max(airborne + 2.0);
    let samples: Vec<HoverSample> = log
        .samples
        .iter()
        .filter(|s| s.t_s >= from_s && s.altitude_m > AIRBORNE_M)
        .map(|s| HoverSample {
            t_s: s.t_s,
            forward_mps: s.vx_mps,
            right_mps: s.vy_mps,
            pitch_deg: s.pitch_deg,
            roll_deg: s.roll_deg,
        })
        .collect();
    hover_brake(&samples)
}
