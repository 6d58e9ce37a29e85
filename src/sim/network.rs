//! A seeded model of a lossy Wi-Fi link: loss, latency, jitter, duplication and reordering of datagrams.
//! Used between the link client and the emulated drone in simulated time, and by `sim-drone` over UDP.

use std::time::Duration;

use super::rng::Rng;

/// Fault settings of one direction of a link.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Faults {
    /// Probability that a datagram is lost.
    pub loss: f64,
    /// Fixed one-way latency.
    pub latency: Duration,
    /// Uniform extra latency in [0, jitter].
    pub jitter: Duration,
    /// Probability that a datagram is delivered twice.
    pub duplicate: f64,
    /// Probability that a datagram is held back by an extra 1..2 latencies (and so reordered).
    pub reorder: f64,
}

/// Datagrams in flight, delivered at their due time.
#[derive(Debug, Clone)]
pub struct Channel<T> {
    /// The faults applied.
    pub faults: Faults,
    rng: Rng,
    in_flight: Vec<(Duration, u64, T)>,
    counter: u64,
}

impl<T: Clone> Channel<T> {
    /// A channel with the given faults and seed.
    pub fn new(faults: Faults, seed: u64) -> Self {
        Self {
            faults,
            rng: Rng::new(seed),
            in_flight: Vec::new(),
            counter: 0,
        }
    }

    /// Sends a datagram at `now`.
    pub fn send(&mut self, now: Duration, item: T) {
        if self.rng.chance(self.faults.loss) {
            return;
        }
        let copies = if self.rng.chance(self.faults.duplicate) {
            2
        } else {
            1
        };
        for _ in 0..copies {
            let mut delay = self.faults.latency + self.faults.jitter.mul_f64(self.rng.uniform());
            if self.rng.chance(self.faults.reorder) {
                delay += self
                    .faults
                    .latency
                    .max(Duration::from_millis(5))
                    .mul_f64(1.0 + self.rng.uniform());
            }
            self.counter += 1;
            self.in_flight
                .push((now + delay, self.counter, item.clone()));
        }
    }

    /// Removes and returns every datagram due at `now`, in delivery order.
    pub fn deliver(&mut self, now: Duration) -> Vec<T> {
        if self.in_flight.iter().all(|(t, _, _)| *t > now) {
            return Vec::new();
        }
        self.in_flight.sort_by_key(|(t, c, _)| (*t, *c));
        let n = self.in_flight.partition_point(|(t, _, _)| *t <= now);
        self.in_flight.drain(..n).map(|(_, _, x)| x).collect()
    }

    /// When the next datagram is due.
    pub fn next_due(&self) -> Option<Duration> {
        self.in_flight.iter().map(|(t, _, _)| *t).min()
    }
}
