//! One drone, one voice: the signs that a second sender answers on the drone's navdata port (the AR.Drone's
//! Wi-Fi is open, and anyone on it can send the station packets from the drone's address). Three signs, each
//! a thing one drone cannot do: a run of packets counting on far behind the accepted run, two different
//! packets under one sequence number, and consecutive poses no airframe can fly between.

use std::collections::VecDeque;
use std::hash::{DefaultHasher, Hash, Hasher};
use std::time::Duration;

use super::navdata::{ControlState, NavdataDemo};

/// What showed a second navdata stream.
#[derive(Debug, Clone, PartialEq)]
pub enum SecondVoice {
    /// Packets counting on by themselves far behind the accepted run, interleaved with it.
    Behind {
        /// Such packets in the last second.
        behind: usize,
        /// Packets accepted in the last second.
        accepted: usize,
        /// How far behind the last one was.
        by: u32,
    },
    /// Different packets under one sequence number (a drone numbers each packet once; the Wi-Fi's own
    /// duplicates are byte for byte the same).
    SameSequence {
        /// Such packets in the last second.
        count: usize,
        /// The last sequence number seen twice.
        sequence: u32,
    },
    /// Consecutive poses further apart than the airframe can move in the time between them.
    Jumps {
        /// Such jumps in the last second.
        count: usize,
        /// The last one, in words.
        last: String,
    },
}

impl std::fmt::Display for SecondVoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SecondVoice::Behind {
                behind,
                accepted,
                by,
            } => write!(
                f,
                "{behind} packets in the last second came {by} sequence numbers behind the {accepted} accepted"
            ),
            SecondVoice::SameSequence { count, sequence } => write!(
                f,
                "{count} packets in the last second repeated a sequence number with different contents (the last {sequence})"
            ),
            SecondVoice::Jumps { count, last } => write!(
                f,
                "{count} consecutive poses in the last second were further apart than a drone can move (the last: {last})"
            ),
        }
    }
}

/// Largest sonar altitude change between two packets that is not a jump: 1 m (an edge under the sonar) plus
/// 5 m/s, above the AR.Drone's fastest climb (`control_vz_max` up to 2 m/s) and a fall from its 3 m ceiling.
const ALTITUDE_STEP_MM: f64 = 1000.0;
const ALTITUDE_RATE_MMPS: f64 = 5000.0;
/// Largest attitude change between two packets that is not a jump: 30 degrees plus 720 deg/s (twice the
/// largest `control_yaw`, 6.11 rad/s; flips are excepted by their control state).
const ANGLE_STEP_MDEG: f64 = 30_000.0;
const ANGLE_RATE_MDEG_S: f64 = 720_000.0;

/// How a pose moved from `prev` to `next` in `dt` where no drone could: in words, or `None`.
pub fn impossible_jump(prev: &NavdataDemo, next: &NavdataDemo, dt: Duration) -> Option<String> {
    let looping = |d: &NavdataDemo| {
        ControlState::from_major((d.ctrl_state >> 16) as u16) == Some(ControlState::Looping)
    };
    if looping(prev) || looping(next) {
        return None;
    }
    let dt_s = dt.as_secs_f64();
    let dz = f64::from(next.altitude_mm - prev.altitude_mm).abs();
    let dz_max = ALTITUDE_STEP_MM + ALTITUDE_RATE_MMPS * dt_s;
    if dz > dz_max {
        return Some(format!(
            "altitude {} mm -> {} mm in {:.0} ms",
            prev.altitude_mm,
            next.altitude_mm,
            dt_s * 1e3
        ));
    }
    let wrap = |d: f64| {
        let d = d.rem_euclid(360_000.0);
        d.min(360_000.0 - d)
    };
    let angle_max = ANGLE_STEP_MDEG + ANGLE_RATE_MDEG_S * dt_s;
    for (name, a, b) in [
        ("pitch", prev.theta_mdeg, next.theta_mdeg),
        ("roll", prev.phi_mdeg, next.phi_mdeg),
        ("yaw", prev.psi_mdeg, next.psi_mdeg),
    ] {
        if wrap(f64::from(b) - f64::from(a)) > angle_max {
            return Some(format!(
                "{name} {:.1} deg -> {:.1} deg in {:.0} ms",
                a / 1e3,
                b / 1e3,
                dt_s * 1e3
            ));
        }
    }
    None
}

/// Watches the stream for a second voice: told of each packet accepted, each stale one and each pose, it
/// names the first sign once.
#[derive(Debug, Clone, Default)]
pub struct VoiceWatch {
    /// Packets of the accepted run in the last second.
    accepted: VecDeque<Duration>,
    /// The last accepted packets: (sequence, hash of the bytes).
    recent: VecDeque<(u32, u64)>,
    /// The last packet of a run far behind the accepted one.
    behind_run: Option<u32>,
    far_behind: VecDeque<Duration>,
    same_sequence: VecDeque<Duration>,
    jumps: VecDeque<Duration>,
    /// The last pose and when it came.
    last_pose: Option<(Duration, NavdataDemo)>,
    found: bool,
}

impl VoiceWatch {
    /// How far behind the last accepted sequence a packet may arrive by reordering alone (0.1 s of the full
    /// stream).
    pub const REORDER_SLACK: u32 = 20;
    /// Signs within one second that make a second voice.
    const SIGNS: usize = 5;
    /// Jumps within one second that make a second voice (a sonar over an edge makes one now and then).
    const JUMPS: usize = 3;
    /// Accepted packets remembered for [`SecondVoice::SameSequence`].
    const RECENT: usize = 64;

    /// Whether a second voice was found.
    pub fn found(&self) -> bool {
        self.found
    }

    fn hash(bytes: &[u8]) -> u64 {
        let mut h = DefaultHasher::new();
        bytes.hash(&mut h);
        h.finish()
    }

    fn within_a_second(q: &mut VecDeque<Duration>, now: Duration) -> usize {
        while q
            .front()
            .is_some_and(|t| now.saturating_sub(*t) > Duration::from_secs(1))
        {
            q.pop_front();
        }
        q.len()
    }

    fn report(&mut self, sign: SecondVoice) -> Option<SecondVoice> {
        (!std::mem::replace(&mut self.found, true)).then_some(sign)
    }

    /// A packet of the accepted run.
    pub fn accepted(&mut self, now: Duration, sequence: u32, bytes: &[u8]) {
        self.accepted.push_back(now);
        Self::within_a_second(&mut self.accepted, now);
        self.recent.push_back((sequence, Self::hash(bytes)));
        if self.recent.len() > Self::RECENT {
            self.recent.pop_front();
        }
    }

    /// A packet not newer than the last accepted (`last`).
    pub fn stale(
        &mut self,
        now: Duration,
        sequence: u32,
        last: u32,
        bytes: &[u8],
    ) -> Option<SecondVoice> {
        let accepted = Self::within_a_second(&mut self.accepted, now);
        let hash = Self::hash(bytes);
        if self
            .recent
            .iter()
            .any(|(s, h)| *s == sequence && *h != hash)
        {
            self.same_sequence.push_back(now);
            let count = Self::within_a_second(&mut self.same_sequence, now);
            if count >= Self::SIGNS {
                return self.report(SecondVoice::SameSequence { count, sequence });
            }
        }
        let by = last.saturating_sub(sequence);
        if by <= Self::REORDER_SLACK || self.behind_run.is_some_and(|b| sequence <= b) {
            // Reordering, or a replay of a packet already seen: not a second drone counting on.
            return None;
        }
        self.behind_run = Some(sequence);
        self.far_behind.push_back(now);
        let behind = Self::within_a_second(&mut self.far_behind, now);
        (behind >= Self::SIGNS && 3 * behind >= accepted)
            .then_some(SecondVoice::Behind {
                behind,
                accepted,
                by,
            })
            .and_then(|s| self.report(s))
    }

    /// A pose accepted: compared with the one before.
    pub fn pose(&mut self, now: Duration, demo: &NavdataDemo) -> Option<SecondVoice> {
        let prev = self.last_pose.replace((now, *demo));
        let (t, p) = prev?;
        let last = impossible_jump(&p, demo, now.saturating_sub(t))?;
        self.jumps.push_back(now);
        let count = Self::within_a_second(&mut self.jumps, now);
        (count >= Self::JUMPS)
            .then_some(SecondVoice::Jumps { count, last })
            .and_then(|s| self.report(s))
    }

    /// The link started over (a reboot): the next pose is not compared with the last.
    pub fn restart(&mut self) {
        self.last_pose = None;
        self.recent.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(altitude_mm: i32, theta_deg: f32) -> NavdataDemo {
        NavdataDemo {
            ctrl_state: ControlState::Flying.ctrl_state(),
            altitude_mm,
            theta_mdeg: theta_deg * 1e3,
            ..NavdataDemo::default()
        }
    }

    #[test]
    fn a_drone_moving_fast_is_not_a_jump_but_two_drones_interleaved_are() {
        let dt = Duration::from_millis(66);
        // A 2 m/s climb and a 300 deg/s pitch change are a drone's.
        assert_eq!(
            impossible_jump(&pose(1000, 0.0), &pose(1132, 20.0), dt),
            None
        );
        // A sonar edge of 0.9 m once is a drone's.
        assert_eq!(
            impossible_jump(&pose(1000, 0.0), &pose(1900, 0.0), dt),
            None
        );
        let j = impossible_jump(&pose(1000, 0.0), &pose(2500, 0.0), dt).unwrap();
        assert_eq!(j, "altitude 1000 mm -> 2500 mm in 66 ms");
        assert!(impossible_jump(&pose(1000, -10.0), &pose(1000, 80.0), dt).is_some());
        // Yaw wraps at 180 degrees.
        let yaw = |d: f32| NavdataDemo {
            psi_mdeg: d * 1e3,
            ..pose(1000, 0.0)
        };
        assert_eq!(impossible_jump(&yaw(179.0), &yaw(-179.0), dt), None);
        let mut w = VoiceWatch::default();
        let ms = Duration::from_millis;
        let mut found = None;
        for k in 0..20u64 {
            let alt = if k % 2 == 0 { 1000 } else { 2500 };
            if let Some(s) = w.pose(ms(k * 33), &pose(alt, 0.0)) {
                found = Some((k, s));
                break;
            }
        }
        let (k, s) = found.expect("found");
        assert_eq!(k, 3, "three jumps: {s}");
        assert!(matches!(s, SecondVoice::Jumps { count: 3, .. }));
        assert!(w.found());
        assert_eq!(w.pose(ms(2000), &pose(1000, 0.0)), None, "reported once");
    }

    #[test]
    fn different_packets_under_one_number_are_a_second_voice_and_duplicates_are_not() {
        let ms = Duration::from_millis;
        let mut w = VoiceWatch::default();
        for k in 0..10u32 {
            let t = ms(u64::from(k) * 66);
            w.accepted(t, 100 + k, &[1, k as u8]);
            // The Wi-Fi's own duplicate: the same bytes.
            assert_eq!(w.stale(t, 100 + k, 100 + k, &[1, k as u8]), None);
        }
        assert!(!w.found());
        let mut found = None;
        for k in 10..20u32 {
            let t = ms(u64::from(k) * 66);
            w.accepted(t, 100 + k, &[1, k as u8]);
            if let Some(s) = w.stale(t, 100 + k, 100 + k, &[2, k as u8]) {
                found = Some((k, s));
                break;
            }
        }
        let (k, s) = found.expect("found");
        assert_eq!(k, 14);
        assert_eq!(
            s.to_string(),
            "5 packets in the last second repeated a sequence number with different contents (the last 114)"
        );
    }
}
