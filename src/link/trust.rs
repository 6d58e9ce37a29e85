//! What the link trusts of a navdata packet before anything acts on it: values within physical ranges
//! ([`check_demo`]), a sequence number within a window of the last one ([`SequenceWindow`]), a heading that
//! turned no faster than a drone turns ([`YawContinuity`]), and for what is
//! dropped, counts reported at most once a second per kind ([`DropReports`]), so that a flood of datagrams
//! can neither take over the flight nor grow the event log.

use std::net::SocketAddr;
use std::time::Duration;

use super::navdata::{NavdataDemo, NavdataError};

/// Largest |pitch| and |roll| accepted, millidegrees: the drone cannot report beyond a half turn.
pub const MAX_TILT_MDEG: f32 = 180_000.0;
/// Largest |yaw| accepted, millidegrees: the drone reports yaw in (-180, 180] degrees (one degree of slack).
pub const MAX_YAW_MDEG: f32 = 181_000.0;
/// Largest sonar altitude accepted, mm: `control:altitude_max` goes up to 100 000 mm (no limit).
pub const MAX_ALTITUDE_MM: i32 = 100_000;
/// Largest |body velocity| accepted on each axis, mm/s: 15 m/s, above the AR.Drone's top speed.
pub const MAX_SPEED_MMPS: f32 = 15_000.0;

/// A navdata value outside what a drone can report.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Implausible {
    /// A value that is NaN or infinite.
    #[error("{field} is not finite ({value})")]
    NotFinite {
        /// The demo field.
        field: &'static str,
        /// What it held.
        value: f32,
    },
    /// A heading that moved faster than a drone turns since the last accepted packet.
    #[error(
        "psi jumped from {from_deg:.1} to {to_deg:.1} deg in {dt_ms:.0} ms, faster than a drone turns \
         (unconfirmed)"
    )]
    YawJump {
        /// The last accepted heading, degrees (the drone's, clockwise).
        from_deg: f64,
        /// This packet's, degrees.
        to_deg: f64,
        /// Since the last accepted packet, ms.
        dt_ms: f64,
    },
    /// A value outside its range.
    #[error("{field} = {value} is outside [{min}, {max}]")]
    OutOfRange {
        /// The demo field.
        field: &'static str,
        /// What it held.
        value: f64,
        /// Smallest accepted.
        min: f64,
        /// Largest accepted.
        max: f64,
    },
}

/// Checks every value of a demo option that the estimator and the failsafes use.
pub fn check_demo(d: &NavdataDemo) -> Result<(), Implausible> {
    let floats = [
        ("theta_mdeg", d.theta_mdeg, MAX_TILT_MDEG),
        ("phi_mdeg", d.phi_mdeg, MAX_TILT_MDEG),
        ("psi_mdeg", d.psi_mdeg, MAX_YAW_MDEG),
        ("vx_mmps", d.vx_mmps, MAX_SPEED_MMPS),
        ("vy_mmps", d.vy_mmps, MAX_SPEED_MMPS),
        ("vz_mmps", d.vz_mmps, MAX_SPEED_MMPS),
    ];
    for (field, value, max) in floats {
        if !value.is_finite() {
            return Err(Implausible::NotFinite { field, value });
        }
        if value.abs() > max {
            return Err(Implausible::OutOfRange {
                field,
                value: value as f64,
                min: -(max as f64),
                max: max as f64,
            });
        }
    }
    if !(0..=MAX_ALTITUDE_MM).contains(&d.altitude_mm) {
        return Err(Implausible::OutOfRange {
            field: "altitude_mm",
            value: d.altitude_mm as f64,
            min: 0.0,
            max: MAX_ALTITUDE_MM as f64,
        });
    }
    if d.battery_percent > 100 {
        return Err(Implausible::OutOfRange {
            field: "battery_percent",
            value: d.battery_percent as f64,
            min: 0.0,
            max: 100.0,
        });
    }
    Ok(())
}

/// What [`YawContinuity::accept`] decides of a packet's heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum YawVerdict {
    /// Within what a drone can turn since the last accepted heading.
    Continuous,
    /// Too far from the last accepted heading: dropped unless the next packets confirm it.
    Jump(Implausible),
    /// The new heading was confirmed by consecutive packets (the drone's heading reference moved, or it was
    /// turned faster than it flies): accepted from here on.
    Confirmed {
        /// The last accepted heading before, degrees.
        from_deg: f64,
        /// The new one, degrees.
        to_deg: f64,
    },
}

/// The heading navdata reports, held to what a drone can turn.
///
/// A packet's psi is compared with the last accepted one: it may have moved by at most what a drone can turn
/// in the time between them ([`Self::allowed_deg`]) plus [`Self::SLACK_DEG`] of arrival jitter. How far a drone
/// can turn depends on how fast it was turning: its yaw rate cannot change faster than the yaw-rate loop
/// allows (`psidd = a (r - psid)`, TUM's `a` = 10 1/s), nor exceed [`Self::MAX_RATE_DEG_S`]. So a drone at
/// rest turns (with the slack) at most 95 deg in 200 ms, one already turning at 300 deg/s up to 120 deg;
/// the real AR.Drone turns at most 350 deg/s, half the rate believed.
///
/// A packet beyond that is a jump, dropped (a single bad packet would otherwise re-align a 3-D flight and
/// turn its dead reckoning); [`Self::CONFIRMATIONS`] consecutive packets consistent with one another confirm
/// the new heading (the drone's heading reference moved: the AR.Drone's jumps by about 143 deg at take-off
/// without the drone turning). While a jump is being confirmed, a packet that follows on from it counts for
/// it even once enough time has passed since the last accepted packet for a turn to explain it: time spent
/// dropping packets is no evidence of a turn.
///
/// A real turn is told apart by its path: it moves the heading a little at each packet, within what the
/// drone's yaw rate and acceleration allow, and is followed packet by packet; a reference jump moves it at
/// once by more than that, and then holds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct YawContinuity {
    last: Option<(Duration, f64)>,
    candidate: Option<(Duration, f64, u32)>,
    /// The accepted heading the yaw rate is measured from (at least [`Self::RATE_BASELINE`] back).
    anchor: Option<(Duration, f64)>,
    /// The heading's rate over the last baseline, deg/s (unknown at first and after a confirmed jump).
    rate_deg_s: Option<f64>,
}

impl YawContinuity {
    /// The fastest turn believed, deg/s: twice the largest `control:control_yaw` (6.11 rad/s, 350 deg/s).
    pub const MAX_RATE_DEG_S: f64 = 700.0;
    /// How fast the yaw rate follows its command, 1/s: the identified yaw-rate loop (TUM: `a` = 10 1/s).
    pub const RATE_RESPONSE_PER_S: f64 = 10.0;
    /// Allowed on top, deg: arrival jitter (packets bunched after a Wi-Fi stall).
    pub const SLACK_DEG: f64 = 15.0;
    /// Consecutive packets that confirm a new heading.
    pub const CONFIRMATIONS: u32 = 3;
    /// The shortest time the yaw rate is measured over (packets bunch within a millisecond).
    pub const RATE_BASELINE: Duration = Duration::from_millis(40);

    /// The most a drone turning at `rate_deg_s` (unknown: at any rate up to the fastest) can turn in `dt`,
    /// plus the slack: its rate moving toward [`Self::MAX_RATE_DEG_S`] at the yaw-rate loop's speed.
    pub fn allowed_deg(dt: Duration, rate_deg_s: Option<f64>) -> f64 {
        let dt = dt.as_secs_f64();
        let r_max = Self::MAX_RATE_DEG_S;
        let r0 = rate_deg_s.map_or(r_max, |r| r.abs().min(r_max));
        let a = Self::RATE_RESPONSE_PER_S;
        // The integral of r(t) = r_max - (r_max - r0) e^(-a t) over dt.
        r_max * dt - (r_max - r0) * (1.0 - (-a * dt).exp()) / a + Self::SLACK_DEG
    }

    /// The heading's rate as last measured, deg/s (clockwise, as navdata counts it).
    pub fn rate_deg_s(&self) -> Option<f64> {
        self.rate_deg_s
    }

    /// Judges the heading `psi_deg` of a packet that arrived at `now`.
    pub fn accept(&mut self, now: Duration, psi_deg: f64) -> YawVerdict {
        let turned = |from: f64| ((psi_deg - from + 180.0).rem_euclid(360.0) - 180.0).abs();
        let Some((t0, p0)) = self.last else {
            self.last = Some((now, psi_deg));
            self.anchor = Some((now, psi_deg));
            return YawVerdict::Continuous;
        };
        let from_last = turned(p0);
        let near_last = from_last <= Self::allowed_deg(now.saturating_sub(t0), self.rate_deg_s);
        // A jump being confirmed: does this packet follow on from it (at any rate a drone turns), and from
        // it rather than from the last accepted heading?
        let follows_candidate = self
            .candidate
            .filter(|(tc, pc, _)| turned(*pc) <= Self::allowed_deg(now.saturating_sub(*tc), None))
            .filter(|(_, pc, _)| !near_last || turned(*pc) < from_last);
        if near_last && follows_candidate.is_none() {
            self.last = Some((now, psi_deg));
            self.candidate = None;
            self.measure_rate(now, psi_deg);
            return YawVerdict::Continuous;
        }
        let n = follows_candidate.map_or(1, |(_, _, n)| n + 1);
        if n >= Self::CONFIRMATIONS {
            self.last = Some((now, psi_deg));
            self.candidate = None;
            self.anchor = Some((now, psi_deg));
            self.rate_deg_s = None;
            return YawVerdict::Confirmed {
                from_deg: p0,
                to_deg: psi_deg,
            };
        }
        self.candidate = Some((now, psi_deg, n));
        YawVerdict::Jump(Implausible::YawJump {
            from_deg: p0,
            to_deg: psi_deg,
            dt_ms: now.saturating_sub(t0).as_secs_f64() * 1e3,
        })
    }

    fn measure_rate(&mut self, now: Duration, psi_deg: f64) {
        let Some((ta, pa)) = self.anchor else {
            self.anchor = Some((now, psi_deg));
            return;
        };
        let dt = now.saturating_sub(ta);
        if dt >= Self::RATE_BASELINE {
            let turned = (psi_deg - pa + 180.0).rem_euclid(360.0) - 180.0;
            self.rate_deg_s = Some(turned / dt.as_secs_f64());
            self.anchor = Some((now, psi_deg));
        }
    }

    /// Forgets the last heading (the drone rebooted: its heading reference is new).
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

/// What [`SequenceWindow::accept`] decides of a sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SequenceVerdict {
    /// Newer, within the window: fresh (`gap` packets were lost in between).
    Fresh {
        /// Packets missing between the last one and this.
        gap: u32,
    },
    /// Not newer than the last accepted (a repeat or a replay): dropped.
    Stale,
    /// Far ahead of, or behind, the last one: dropped unless the next packets confirm the new origin.
    Unconfirmed,
    /// The new origin was confirmed by consecutive packets (a drone that restarted): fresh from here on.
    NewOrigin {
        /// The last accepted before.
        from: u32,
        /// The new one.
        to: u32,
    },
}

/// Sequence numbers with a window: a packet is fresh if it is newer than the last accepted by at most
/// [`Self::WINDOW`]; a jump beyond that, or back to a lower number (the drone restarted), is trusted only after
/// [`Self::CONFIRMATIONS`] consecutive packets follow on from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SequenceWindow {
    last: Option<u32>,
    /// A new origin being confirmed: its latest sequence and how many packets followed on from it.
    candidate: Option<(u32, u32)>,
}

impl SequenceWindow {
    /// How far ahead a fresh packet may be: 10 s of the ~200 Hz full stream (numbers are compared as plain
    /// integers: the drone counts up from 1 and does not wrap in a flight).
    pub const WINDOW: u32 = 2000;
    /// Consecutive packets that confirm a new origin.
    pub const CONFIRMATIONS: u32 = 5;

    /// The last accepted sequence number.
    pub fn last(&self) -> Option<u32> {
        self.last
    }

    /// Decides on `seq`, and remembers it when it is fresh.
    pub fn accept(&mut self, seq: u32) -> SequenceVerdict {
        let Some(last) = self.last else {
            self.last = Some(seq);
            return SequenceVerdict::Fresh { gap: 0 };
        };
        if seq > last && seq - last <= Self::WINDOW {
            self.last = Some(seq);
            self.candidate = None;
            return SequenceVerdict::Fresh {
                gap: seq - last - 1,
            };
        }
        let stale = seq <= last && last - seq <= Self::WINDOW;
        // Not fresh: follow it as a possible new origin (a drone that restarted counts up from 1 again).
        self.candidate = match self.candidate {
            Some((c, n)) if seq > c && seq - c <= Self::WINDOW => Some((seq, n + 1)),
            _ => Some((seq, 1)),
        };
        match self.candidate {
            Some((_, n)) if n >= Self::CONFIRMATIONS => {
                self.last = Some(seq);
                self.candidate = None;
                SequenceVerdict::NewOrigin {
                    from: last,
                    to: seq,
                }
            }
            _ if stale => SequenceVerdict::Stale,
            _ => SequenceVerdict::Unconfirmed,
        }
    }
}

/// Why a datagram was dropped.
#[derive(Debug, Clone, PartialEq)]
pub enum Dropped {
    /// It came from another address than the drone's navdata port.
    Foreign(SocketAddr),
    /// It did not parse as navdata.
    Malformed(NavdataError),
    /// Its sequence was not newer than the last (a repeat or a replay).
    Stale {
        /// Its sequence number.
        sequence: u32,
    },
    /// Its sequence jumped far from the last and nothing confirmed the jump.
    Unconfirmed {
        /// Its sequence number.
        sequence: u32,
    },
    /// A value was outside what a drone reports.
    Implausible(Implausible),
    /// A packet without a pose (no demo option: a bootstrap packet, or a drone that stopped sending it)
    /// after the link was ready: its state bits are read, but it refreshes nothing of the estimate.
    Blind {
        /// Its sequence number.
        sequence: u32,
        /// Its size, bytes.
        bytes: usize,
    },
}

impl Dropped {
    /// The kind, as an index into the counters.
    fn kind(&self) -> usize {
        match self {
            Dropped::Foreign(_) => 0,
            Dropped::Malformed(_) => 1,
            Dropped::Stale { .. } => 2,
            Dropped::Unconfirmed { .. } => 3,
            Dropped::Implausible(_) => 4,
            Dropped::Blind { .. } => 5,
        }
    }
}

impl std::fmt::Display for Dropped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Dropped::Foreign(a) => write!(f, "from {a} (not the drone)"),
            Dropped::Malformed(e) => write!(f, "of malformed navdata (last: {e})"),
            Dropped::Stale { sequence } => {
                write!(
                    f,
                    "of navdata not newer than the last (last: sequence {sequence})"
                )
            }
            Dropped::Unconfirmed { sequence } => write!(
                f,
                "of navdata with an unconfirmed sequence jump (last: sequence {sequence})"
            ),
            Dropped::Implausible(e) => write!(f, "of implausible navdata (last: {e})"),
            Dropped::Blind { sequence, bytes } => write!(
                f,
                "of navdata without a pose (no demo option; last: sequence {sequence}, {bytes} bytes): the estimate is not refreshed"
            ),
        }
    }
}

/// A report of dropped datagrams of one kind: how many since the last report, the latest one, over how long.
#[derive(Debug, Clone, PartialEq)]
pub struct DropReport {
    /// The latest dropped datagram of the kind.
    pub latest: Dropped,
    /// How many since the last report of the kind.
    pub count: u64,
    /// Since the last report of the kind (or the first drop).
    pub over: Duration,
}

impl std::fmt::Display for DropReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = if self.count == 1 { "" } else { "s" };
        write!(
            f,
            "ignored {} datagram{s} {} in the last {:.1} s",
            self.count,
            self.latest,
            self.over.as_secs_f64()
        )
    }
}

#[derive(Debug, Clone, Default)]
struct Counter {
    pending: u64,
    latest: Option<Dropped>,
    since: Option<Duration>,
    last_report: Option<Duration>,
    total: u64,
}

/// Counts dropped datagrams per kind and reports each kind at most once per [`Self::PERIOD`].
#[derive(Debug, Clone, Default)]
pub struct DropReports {
    counters: [Counter; 6],
}

impl DropReports {
    /// At most one report per kind in this time.
    pub const PERIOD: Duration = Duration::from_secs(1);

    /// Counts `d` at `now`; returns a report when its kind is due one (the first drop at once).
    pub fn drop(&mut self, now: Duration, d: Dropped) -> Option<DropReport> {
        let c = &mut self.counters[d.kind()];
        c.pending += 1;
        c.total += 1;
        c.since.get_or_insert(now);
        c.latest = Some(d);
        Self::due(c, now)
    }

    /// Reports that have come due by `now` (kinds with drops left unreported for a period).
    pub fn poll(&mut self, now: Duration) -> Vec<DropReport> {
        self.counters
            .iter_mut()
            .filter_map(|c| Self::due(c, now))
            .collect()
    }

    fn due(c: &mut Counter, now: Duration) -> Option<DropReport> {
        if c.pending == 0
            || c.last_report
                .is_some_and(|t| now.saturating_sub(t) < Self::PERIOD)
        {
            return None;
        }
        let report = DropReport {
            latest: c.latest.take()?,
            count: std::mem::take(&mut c.pending),
            over: now.saturating_sub(c.since.take().unwrap_or(now)),
        };
        c.last_report = Some(now);
        Some(report)
    }

    /// When the next report is due, if any drop is waiting for one.
    pub fn next_due(&self) -> Option<Duration> {
        self.counters
            .iter()
            .filter(|c| c.pending > 0)
            .map(|c| c.last_report.map_or(Duration::ZERO, |t| t + Self::PERIOD))
            .min()
    }

    /// Datagrams dropped in all, per kind: foreign, malformed, stale, unconfirmed, implausible, and packets
    /// without a pose.
    pub fn totals(&self) -> [u64; 6] {
        self.counters.each_ref().map(|c| c.total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_heading_that_jumps_is_dropped_until_three_packets_confirm_it() {
        let ms = |k: u64| Duration::from_millis(k);
        let mut y = YawContinuity::default();
        // A fast turn (300 deg/s at 15 Hz, through +-180) is continuous.
        let mut psi = 150.0;
        for k in 0..20 {
            assert_eq!(y.accept(ms(67 * k), psi), YawVerdict::Continuous, "{psi}");
            psi = (psi + 20.0 + 180.0f64).rem_euclid(360.0) - 180.0;
        }
        let t = 67 * 20;
        let last = (psi - 20.0 + 180.0f64).rem_euclid(360.0) - 180.0;
        // One packet 90 deg off: dropped, and the stream goes on from the last good heading.
        let YawVerdict::Jump(e) = y.accept(ms(t), last + 90.0) else {
            panic!("a 90 deg jump in 67 ms was taken")
        };
        assert!(e.to_string().contains("faster than a drone turns"), "{e}");
        assert_eq!(y.accept(ms(t + 67), last), YawVerdict::Continuous);
        // Packets bunched after a stall: 5 deg apart within a millisecond is jitter, not a jump.
        assert_eq!(y.accept(ms(t + 68), last + 5.0), YawVerdict::Continuous);
        // A new heading held for three packets: the third confirms it.
        let new = last + 170.0;
        assert!(matches!(y.accept(ms(t + 135), new), YawVerdict::Jump(_)));
        assert!(matches!(
            y.accept(ms(t + 202), new + 1.0),
            YawVerdict::Jump(_)
        ));
        assert!(matches!(
            y.accept(ms(t + 269), new + 2.0),
            YawVerdict::Confirmed { .. }
        ));
        assert_eq!(y.accept(ms(t + 336), new + 3.0), YawVerdict::Continuous);
        // Two bad packets that disagree with each other confirm nothing.
        let mut y = YawContinuity::default();
        y.accept(ms(0), 0.0);
        for (k, p) in [120.0, -120.0].into_iter().enumerate() {
            assert!(matches!(
                y.accept(ms(67 * (k as u64 + 1)), p),
                YawVerdict::Jump(_)
            ));
        }
    }

    /// The heading of a drone that turns as fast as an AR.Drone turns: from rest, after the command's 0.1 s
    /// delay, its rate runs up to 350 deg/s (the largest `control:control_yaw`) through the yaw-rate loop.
    fn fastest_turn_deg(t: f64) -> f64 {
        let tau = (t - 0.1).max(0.0);
        350.0 * (tau - (1.0 - (-10.0 * tau).exp()) / 10.0)
    }

    #[test]
    fn a_turn_as_fast_as_a_drone_turns_is_followed_at_15_and_200_hz_with_losses() {
        for (period_ms, lose_every) in [(67u64, 3u64), (67, 0), (5, 4), (5, 0)] {
            let mut y = YawContinuity::default();
            for k in 0..(1500 / period_ms) {
                if lose_every > 0 && k % lose_every == 1 {
                    continue;
                }
                let t = Duration::from_millis(k * period_ms);
                let psi = (fastest_turn_deg(t.as_secs_f64()) + 180.0).rem_euclid(360.0) - 180.0;
                assert_eq!(
                    y.accept(t, psi),
                    YawVerdict::Continuous,
                    "{period_ms} ms, losing every {lose_every}th: at {t:?}, {psi} deg"
                );
            }
            let rate = y.rate_deg_s().unwrap();
            assert!((300.0..=360.0).contains(&rate), "{rate}");
        }
    }

    #[test]
    fn the_take_off_jump_is_confirmed_at_15_hz_even_after_lost_packets() {
        // The AR.Drone's take-off: -2.8 -> +140.7 deg from one packet to the next, the drone at rest.
        for lost in 0..=3u64 {
            let mut y = YawContinuity::default();
            let ms = |k: u64| Duration::from_millis(67 * k);
            for k in 0..10 {
                assert_eq!(y.accept(ms(k), -2.8), YawVerdict::Continuous);
            }
            // `lost` packets after the jump never arrive: the first to arrive is 67 (lost + 1) ms late.
            let first = 10 + lost;
            assert!(
                matches!(y.accept(ms(first), 140.7), YawVerdict::Jump(_)),
                "{lost} lost: taken as a turn"
            );
            assert!(matches!(
                y.accept(ms(first + 1), 140.8),
                YawVerdict::Jump(_)
            ));
            assert_eq!(
                y.accept(ms(first + 2), 140.6),
                YawVerdict::Confirmed {
                    from_deg: -2.8,
                    to_deg: 140.6
                },
                "{lost} lost"
            );
            assert_eq!(y.accept(ms(first + 3), 140.5), YawVerdict::Continuous);
        }
        // Time spent confirming is no evidence of a turn: long after the last accepted packet, a packet
        // that follows on from the jump still counts for it.
        let mut y = YawContinuity::default();
        let ms = Duration::from_millis;
        y.accept(ms(0), 0.0);
        y.accept(ms(67), 0.0);
        assert!(matches!(y.accept(ms(134), 150.0), YawVerdict::Jump(_)));
        assert!(matches!(y.accept(ms(600), 150.0), YawVerdict::Jump(_)));
        assert!(matches!(
            y.accept(ms(667), 150.0),
            YawVerdict::Confirmed { .. }
        ));
        // From rest a drone turns at most 95 deg in 200 ms (with the slack); at 300 deg/s up to 120.
        let a = YawContinuity::allowed_deg(ms(200), Some(0.0));
        let b = YawContinuity::allowed_deg(ms(200), Some(300.0));
        assert!(
            (94.0..95.0).contains(&a) && (120.0..121.0).contains(&b),
            "{a} {b}"
        );
    }

    #[test]
    fn a_far_jump_needs_confirmations_and_replays_are_stale() {
        let mut w = SequenceWindow::default();
        assert_eq!(w.accept(100), SequenceVerdict::Fresh { gap: 0 });
        assert_eq!(w.accept(103), SequenceVerdict::Fresh { gap: 2 });
        assert_eq!(w.accept(103), SequenceVerdict::Stale);
        assert_eq!(
            w.accept(1),
            SequenceVerdict::Stale,
            "a replay of an old packet"
        );
        assert_eq!(w.accept(u32::MAX), SequenceVerdict::Unconfirmed);
        assert_eq!(
            w.accept(104),
            SequenceVerdict::Fresh { gap: 0 },
            "the real stream goes on"
        );
        // A restart: the drone counts from 1 again; five consecutive packets confirm it.
        let mut w = SequenceWindow::default();
        w.accept(50_000);
        for s in 1..SequenceWindow::CONFIRMATIONS {
            assert_eq!(w.accept(s), SequenceVerdict::Unconfirmed);
        }
        assert_eq!(
            w.accept(SequenceWindow::CONFIRMATIONS),
            SequenceVerdict::NewOrigin {
                from: 50_000,
                to: SequenceWindow::CONFIRMATIONS
            }
        );
        assert_eq!(w.accept(6), SequenceVerdict::Fresh { gap: 0 });
        // Repeating one number never confirms anything, far from the last or near it.
        let mut w = SequenceWindow::default();
        w.accept(50_000);
        for _ in 0..100 {
            assert_eq!(w.accept(1), SequenceVerdict::Unconfirmed);
        }
        let mut w = SequenceWindow::default();
        w.accept(80);
        for _ in 0..100 {
            assert_eq!(w.accept(1), SequenceVerdict::Stale);
        }
        // An early restart (near the last number) is confirmed the same way.
        for s in 2..=SequenceWindow::CONFIRMATIONS {
            let v = w.accept(s);
            assert!(
                v == SequenceVerdict::Stale || matches!(v, SequenceVerdict::NewOrigin { .. }),
                "{v:?}"
            );
        }
        assert_eq!(w.last(), Some(SequenceWindow::CONFIRMATIONS));
    }

    #[test]
    fn drops_are_reported_at_most_once_a_second_per_kind() {
        let mut r = DropReports::default();
        let from: SocketAddr = "127.0.0.1:40412".parse().unwrap();
        let ms = Duration::from_millis;
        let first = r.drop(ms(0), Dropped::Foreign(from)).unwrap();
        assert_eq!(first.count, 1);
        let mut reports = 0;
        for i in 1..5000u64 {
            reports += usize::from(r.drop(ms(i / 5), Dropped::Foreign(from)).is_some());
        }
        assert_eq!(reports, 0, "within the first second");
        let late = r.drop(ms(1000), Dropped::Foreign(from)).unwrap();
        assert_eq!(late.count, 5000);
        assert_eq!(
            late.to_string(),
            "ignored 5000 datagrams from 127.0.0.1:40412 (not the drone) in the last 1.0 s"
        );
        // Another kind is reported on its own.
        assert!(r.drop(ms(1001), Dropped::Stale { sequence: 3 }).is_some());
        // What is left unreported comes out once the period has passed.
        r.drop(ms(1500), Dropped::Foreign(from));
        assert_eq!(r.next_due(), Some(ms(2000)));
        assert!(r.poll(ms(1999)).is_empty());
        assert_eq!(r.poll(ms(2000)).len(), 1);
        assert_eq!(r.totals()[0], 5002);
    }
}
