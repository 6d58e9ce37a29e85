//! A recording's integrity check (`recording/digest`): what the writer sent of every tick's signals and of
//! the texts a re-flight reads (`mission/text`, `recording/info`), digested as it was sent and written at the
//! end; a reader digests what it finds the same way and compares. A changed byte in a value, a time or a
//! text changes its signal's digest, and the reader names the signal.
//!
//! A signal's digest is the count of its rows and the sum (mod 2^64) of an XXH64 hash of each row's time
//! and value: a sum, so that it does not depend on how the rows were cut into chunks or in what order the
//! reader meets them. It finds accidents and careless edits, not a forger (who could rewrite it too).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// The seed of every row's hash (any fixed number; changing it changes every digest).
const SEED: u64 = 0x7076_746f_6c5f_6467; // "pvtol_dg"

/// The digest of one signal: its rows and the sum of their hashes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Lane {
    /// Rows digested.
    pub rows: u64,
    /// The sum of the rows' hashes, mod 2^64.
    pub sum: u64,
}

impl Lane {
    /// Adds the row at `t_ns` holding `value` (its bits: NaN, -0.0 and every payload count as written).
    pub fn add(&mut self, t_ns: i64, value: f64) {
        let mut bytes = [0u8; 16];
        bytes[..8].copy_from_slice(&t_ns.to_le_bytes());
        bytes[8..].copy_from_slice(&value.to_bits().to_le_bytes());
        self.rows += 1;
        self.sum = self
            .sum
            .wrapping_add(xxhash_rust::xxh64::xxh64(&bytes, SEED));
    }

    /// Adds another lane's rows (the same signal, sent in another buffer).
    pub fn merge(&mut self, other: Lane) {
        self.rows += other.rows;
        self.sum = self.sum.wrapping_add(other.sum);
    }
}

/// The digest of a recording: a lane per tick signal, a hash per text.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Digest {
    /// By signal path (`pose/x`).
    pub signals: BTreeMap<String, Lane>,
    /// By entity path (`mission/text`).
    pub texts: BTreeMap<String, u64>,
}

/// The digest as `recording/digest` holds it (TOML).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Written {
    /// What the sums are: [`ALGORITHM`].
    algorithm: String,
    /// Per signal: `[rows, "sum in hex"]`.
    signals: BTreeMap<String, (u64, String)>,
    /// Per text: its hash in hex.
    texts: BTreeMap<String, String>,
}

/// The name of this digest's construction, written with it.
pub const ALGORITHM: &str = "xxh64-row-sum";

/// The texts a digest covers: what a re-flight reads.
pub const TEXTS: [&str; 2] = [super::schema::MISSION_TEXT, super::schema::RECORDING_INFO];

impl Digest {
    /// Adds the row of `signal` at `t_ns` holding `value`.
    pub fn add(&mut self, signal: &str, t_ns: i64, value: f64) {
        self.lane(signal).add(t_ns, value);
    }

    /// The lane of `signal`, added empty if it has none yet.
    pub fn lane(&mut self, signal: &str) -> &mut Lane {
        self.signals.entry(signal.to_owned()).or_default()
    }

    /// Adds text entity `entity` holding `text`.
    pub fn add_text(&mut self, entity: &str, text: &str) {
        self.texts.insert(
            entity.to_owned(),
            xxhash_rust::xxh64::xxh64(text.as_bytes(), SEED),
        );
    }

    /// The text written as `recording/digest`.
    pub fn to_toml(&self) -> String {
        let w = Written {
            algorithm: ALGORITHM.into(),
            signals: self
                .signals
                .iter()
                .filter(|(_, l)| l.rows > 0)
                .map(|(k, l)| (k.clone(), (l.rows, format!("{:016x}", l.sum))))
                .collect(),
            texts: self
                .texts
                .iter()
                .map(|(k, h)| (k.clone(), format!("{h:016x}")))
                .collect(),
        };
        toml::to_string(&w).unwrap_or_default()
    }

    /// Parses a written `recording/digest`.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let w: Written = toml::from_str(text).map_err(|e| e.message().trim().to_owned())?;
        if w.algorithm != ALGORITHM {
            return Err(format!(
                "its algorithm is `{}`, expected `{ALGORITHM}`",
                crate::text::clip(&w.algorithm)
            ));
        }
        let hex = |what: &str, s: &str| {
            u64::from_str_radix(s, 16).map_err(|_| {
                format!(
                    "{}: expected 16 hex digits, found `{}`",
                    crate::text::clip(what),
                    crate::text::clip(s)
                )
            })
        };
        let mut d = Digest::default();
        for (k, (rows, sum)) in &w.signals {
            d.signals.insert(
                k.clone(),
                Lane {
                    rows: *rows,
                    sum: hex(k, sum)?,
                },
            );
        }
        for (k, h) in &w.texts {
            d.texts.insert(k.clone(), hex(k, h)?);
        }
        Ok(d)
    }

    /// What in `found` (a reader's digest of the file) differs from `self` (what was written), in words, one
    /// entry per signal or text: empty when they agree.
    pub fn differences(&self, found: &Digest) -> Vec<String> {
        let mut out = Vec::new();
        let names: std::collections::BTreeSet<&String> =
            self.signals.keys().chain(found.signals.keys()).collect();
        for name in names {
            let name_out = crate::text::clip(name);
            let rows = |l: &&Lane| l.rows > 0;
            match (
                self.signals.get(name).filter(rows),
                found.signals.get(name).filter(rows),
            ) {
                (Some(w), Some(f)) if w == f => {}
                (Some(w), Some(f)) if w.rows != f.rows => out.push(format!(
                    "{name_out}: {} rows written, {} found",
                    w.rows, f.rows
                )),
                (Some(_), Some(_)) => out.push(format!("{name_out}: values or times changed")),
                (Some(w), None) => {
                    out.push(format!("{name_out}: {} rows written, none found", w.rows))
                }
                (None, Some(f)) => {
                    out.push(format!("{name_out}: {} rows found, none written", f.rows))
                }
                (None, None) => {}
            }
        }
        for (name, h) in &self.texts {
            if found.texts.get(name) != Some(h) {
                out.push(format!("{}: its text changed", crate::text::clip(name)));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_order_and_cut_of_rows_do_not_matter_a_changed_bit_does() {
        let rows: Vec<(i64, f64)> = (0..50).map(|k| (k * 5_000_000, (k as f64).sin())).collect();
        let mut a = Lane::default();
        rows.iter().for_each(|&(t, v)| a.add(t, v));
        let (mut b1, mut b2) = (Lane::default(), Lane::default());
        rows.iter().rev().take(20).for_each(|&(t, v)| b1.add(t, v));
        rows.iter().take(30).for_each(|&(t, v)| b2.add(t, v));
        b1.merge(b2);
        assert_eq!(a, b1);
        let mut c = Lane::default();
        for (k, &(t, v)) in rows.iter().enumerate() {
            let v = if k == 17 {
                f64::from_bits(v.to_bits() ^ 1)
            } else {
                v
            };
            c.add(t, v);
        }
        assert_eq!(c.rows, a.rows);
        assert_ne!(c.sum, a.sum, "one bit of one value");
        let mut d = Lane::default();
        rows.iter().for_each(|&(t, v)| d.add(t + 1, v));
        assert_ne!(d.sum, a.sum, "the times count");
    }

    #[test]
    fn written_and_read_back_it_names_what_differs() {
        let mut w = Digest::default();
        w.add("pose/x", 0, 1.0);
        w.add("pose/x", 5, 2.0);
        w.add("pose/z", 0, 3.0);
        w.add_text("mission/text", "name = \"a\"");
        let back = Digest::from_toml(&w.to_toml()).unwrap();
        assert_eq!(back, w);
        assert!(w.differences(&back).is_empty());
        let mut f = back.clone();
        f.add("pose/x", 10, 0.0);
        f.lane("pose/z").sum ^= 4;
        f.add_text("mission/text", "name = \"b\"");
        let d = w.differences(&f);
        assert_eq!(
            d,
            [
                "pose/x: 2 rows written, 3 found",
                "pose/z: values or times changed",
                "mission/text: its text changed"
            ]
        );
        assert!(Digest::from_toml("algorithm = \"md5\"\n[signals]\n[texts]\n").is_err());
        let bad = "algorithm = \"xxh64-row-sum\"\n[signals]\n\"pose/x\" = [1, \"zz\"]\n[texts]\n";
        assert_eq!(
            Digest::from_toml(bad).unwrap_err(),
            "pose/x: expected 16 hex digits, found `zz`"
        );
    }
}
