//! Certified auto-tuning: a search over gain sets that satisfy every section-3.4 condition by construction,
//! scored by flying a mission on the objectives an operator picks (arrival time, overshoot, tracking error,
//! energy, ...: [`Objective`]), with the Pareto front, profiles named after what they are best at, a check of
//! the front on held-out seeds, and the front's hypervolume against uniform random search's.
//!
//! A candidate is six numbers in [0, 1]: the design's free gains Kz2, Kt2, Kx2 (log-scaled over their
//! ranges) and, per loop, the fraction of its saturation bound that `K1 + K3` takes (`design_within`); the
//! other gains follow the critical-damping equalities, so every candidate passes `gains check` (each is
//! checked, and a failure is an error, not a score). The pitch bound theta_max stays the mission's: a gains
//! file cannot carry it, and the bounds are certified for the theta_max flown. On a 3-D mission (one with
//! `[switching]`) a candidate has four numbers more, the 3-D loops' ([`RANGES_3D`]): the free gains Ky2
//! (cross-track) and Kp2 (yaw) and their bound fractions, designed by section 3.4 for the mission's
//! `control_yaw`; the roll loop follows the pitch loop's choices (Kf2 = Kt2, the same fraction), as the
//! drone's attitude loops are symmetric. The candidate's gains file then carries `[y]`, `[phi]`, `[psi]`.
//!
//! The search is CMA-ES (the `cmaes` crate) on weighted sums of the objectives, each normalized by the
//! shipped gains' score: one run per weight vector (each objective alone, then all together), every
//! evaluation kept, the front taken over all of them.
//! Candidates of a generation fly in parallel (rayon); a run is deterministic for its seed, whatever the
//! number of threads.

use std::collections::BTreeMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::control::Gains;
use crate::metrics::Summary;
use crate::mission::Mission;
use crate::runner::{self, IdealOptions, LinkOptions};
use crate::sim::ardrone::Conditions;

pub mod front;
mod objectives;
mod output;
mod space;

pub use objectives::{MAX_OBJECTIVES, Objective, Objectives, Scores};
pub use output::{front_csv, profile_toml, record};
pub use space::{RANGES, RANGES_3D, candidate_gains, ranges, searches_3d, shipped_gains};

/// Where candidates fly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TuneModel {
    /// The ideal model (deterministic, one flight per candidate).
    Ideal,
    /// The in-process emulated AR.Drone, over several seeds of its sensor noise, with a wind gust.
    Emulator,
}

/// How a tune runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TuneSettings {
    /// Where candidates fly.
    pub model: TuneModel,
    /// Emulator seeds per candidate (scored by their mean and their worst).
    pub seeds: u32,
    /// Candidates flown in all.
    pub budget: usize,
    /// Seed of the search.
    pub seed: u64,
    /// Threads (0: one per core).
    pub jobs: usize,
    /// The air the emulator's flights meet: every candidate flies each of these on each seed, and its score
    /// is the mean of all those flights (its worst, the worst of them); a profile is kept only where it beats
    /// the shipped gains in each, held out.
    pub conditions: &'static [Conditions],
    /// What to minimise (none given: the mission's defaults, [`Objective::defaults`]).
    pub objectives: Objectives,
    /// The largest overshoot the `fast` profile may have, m.
    pub overshoot_cap_m: f64,
    /// Fly the front and the profiles again on held-out seeds (the emulator only).
    pub heldout: bool,
    /// Also run uniform random search at the same budget and seeds, for its hypervolume.
    pub random_baseline: bool,
}

impl Default for TuneSettings {
    fn default() -> Self {
        Self {
            model: TuneModel::Ideal,
            seeds: 3,
            budget: 200,
            seed: 1,
            jobs: 0,
            conditions: &Conditions::TUNED,
            objectives: Objectives::default(),
            overshoot_cap_m: DEFAULT_OVERSHOOT_CAP_M,
            heldout: true,
            random_baseline: true,
        }
    }
}

/// The `fast` profile's overshoot cap unless told otherwise, m: twice the waypoints' default acceptance
/// radius (a point passed by more than that leaves its acceptance circle on the far side by a radius).
pub const DEFAULT_OVERSHOOT_CAP_M: f64 = 0.10;

/// Held-out seeds start this far from the training seeds.
pub const HELDOUT_SEED_OFFSET: u64 = 1000;

/// The held-out flights' gust, as a multiple of the training gust.
pub const HELDOUT_GUST_FACTOR: f64 = 2.0;

/// One candidate gain set and how it flew.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Candidate {
    /// The design inputs searched, in the order of [`ranges`]: Kz2, Kt2, Kx2 and the three bound fractions,
    /// then on a 3-D mission Ky2, Kp2 and their fractions.
    pub inputs: Vec<f64>,
    /// The gains.
    #[serde(skip)]
    pub gains: Gains,
    /// The mean scores over the seeds.
    pub mean: Scores,
    /// The worst of each score over the seeds.
    pub worst: Scores,
    /// The mean scores on the held-out seeds (front members, profiles and the shipped gains; the emulator),
    /// over every held-out condition.
    pub heldout: Option<Scores>,
    /// The same, condition by condition, in the order of [`TuneSettings::conditions`].
    pub heldout_by_condition: Vec<ConditionScores>,
    /// Why it could not be scored, if it failed (a flight that failed).
    pub failed: Option<String>,
}

/// A profile: a front member chosen for what it is best at.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Profile {
    /// `fast`, `precise`, `eco` or `balanced`.
    pub name: &'static str,
    /// The candidate.
    pub index: usize,
    /// What it was chosen for.
    pub claim: String,
    /// Whether it is still better than the shipped gains on what it claims, on the held-out seeds (on the
    /// training flights where there are none).
    pub kept: bool,
    /// The figures behind `kept`.
    pub verdict: String,
}

/// What a tune found.
#[derive(Debug, Clone)]
pub struct TuneResult {
    /// The design inputs searched, as [`ranges`] for the mission (name, low, high).
    pub ranges: Vec<(&'static str, f64, f64)>,
    /// The objectives minimised.
    pub objectives: Vec<Objective>,
    /// The shipped gains, flown the same way.
    pub baseline: Candidate,
    /// Every candidate flown, in a deterministic order.
    pub candidates: Vec<Candidate>,
    /// Indices of the Pareto front of the objectives among the candidates.
    pub front: Vec<usize>,
    /// The profiles (`fast` only where arrival time is an objective).
    pub profiles: Vec<Profile>,
    /// The front's hypervolume on the objectives normalised by the shipped gains' (the reference point 1).
    pub hypervolume: f64,
    /// The same for uniform random search at the same budget and seeds (if run).
    pub hypervolume_random: Option<f64>,
    /// Random search's front, its scores (if run).
    pub random_front: Vec<Scores>,
    /// Wall time of the search, of the held-out flights and of the random baseline, s.
    pub search_s: f64,
    /// See [`Self::search_s`].
    pub heldout_s: f64,
    /// See [`Self::search_s`].
    pub random_s: f64,
}

impl TuneResult {
    /// The profile named `name`, if chosen.
    pub fn profile(&self, name: &str) -> Option<&Profile> {
        self.profiles.iter().find(|p| p.name == name)
    }
}

/// The conditions in words: `calm (gust 0 m/s^2) and gusty (gust 0.3 m/s^2) air`.
pub fn conditions_text(conditions: &[Conditions]) -> String {
    let each: Vec<String> = conditions
        .iter()
        .map(|c| format!("{} (gust {} m/s^2)", c.name, c.gust_mps2))
        .collect();
    format!("{} air", each.join(" and "))
}

/// One held-out condition's scores.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ConditionScores {
    /// The conditions, as flown (the held-out gust twice the training one).
    pub conditions: Conditions,
    /// The mean scores over the held-out seeds.
    pub scores: Scores,
}

/// Flies `gains` on the settings' model; the mean and worst scores, or why it failed.
pub fn score(m: &Mission, gains: Gains, s: &TuneSettings) -> Result<(Scores, Scores), String> {
    score_on(m, gains, s, s.seed, s.conditions)
}

/// Flies `gains` on the settings' model from emulator seed `seed` on (`s.seeds` of them) in each of
/// `conditions` (the ideal model has no air: one flight).
fn score_on(
    m: &Mission,
    gains: Gains,
    s: &TuneSettings,
    seed: u64,
    conditions: &[Conditions],
) -> Result<(Scores, Scores), String> {
    let summaries: Vec<Summary> = match s.model {
        TuneModel::Ideal => vec![
            runner::fly_ideal(m, gains, &IdealOptions::from_source("tune"), None, &mut ())
                .map_err(|e| e.to_string())?
                .summary,
        ],
        TuneModel::Emulator => conditions
            .iter()
            .flat_map(|c| (0..s.seeds.max(1)).map(move |k| (c, k)))
            .map(|(c, k)| {
                let mut opts = LinkOptions {
                    link_seed: seed.wrapping_add(u64::from(k)),
                    ..Default::default()
                };
                opts.emulator.seed = seed.wrapping_add(u64::from(k));
                opts.emulator.gust_mps2 = c.gust_mps2;
                runner::fly_link(m, gains, &opts, None)
                    .map(|r| r.summary)
                    .map_err(|f| format!("{} air: {}", c.name, f.error))
            })
            .collect::<Result<_, _>>()?,
    };
    let all: Vec<Scores> = summaries.iter().map(Scores::of).collect();
    if let Some(bad) = all.iter().find(|s| !s.finite()) {
        use crate::text::number;
        return Err(format!(
            "a flight gave scores that are not numbers: RMS error {} m, time {} s, energy {} Wh, peak {} W \
             (no control tick after the settle time?)",
            number(bad.error_m),
            number(bad.time_s),
            number(bad.energy_wh),
            number(bad.peak_w)
        ));
    }
    let n = all.len() as f64;
    let mean = Scores::fold(&all, |v| v.sum::<f64>() / n);
    let worst = Scores::fold(&all, |v| v.fold(f64::MIN, f64::max));
    Ok((mean, worst))
}

fn evaluate(m: &Mission, x: &[f64], s: &TuneSettings) -> Result<Candidate, String> {
    let (_, inputs, gains) = candidate_gains(m, x)?;
    Ok(match score(m, gains, s) {
        Ok((mean, worst)) => Candidate {
            inputs,
            gains,
            mean,
            worst,
            heldout: None,
            heldout_by_condition: Vec::new(),
            failed: None,
        },
        Err(e) => Candidate {
            inputs,
            gains,
            mean: Scores::failed(),
            worst: Scores::failed(),
            heldout: None,
            heldout_by_condition: Vec::new(),
            failed: Some(e),
        },
    })
}

/// The weight vectors of the CMA-ES runs for `n` objectives: each alone, then all together.
pub fn weights(n: usize) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = (0..n)
        .map(|k| (0..n).map(|i| if i == k { 1.0 } else { 0.0 }).collect())
        .collect();
    out.push(vec![1.0; n]);
    out
}

/// Indices of the non-dominated candidates on `objectives` (failed ones never are).
pub fn pareto_front(c: &[Candidate], objectives: &[Objective]) -> Vec<usize> {
    let points: Vec<Option<Vec<f64>>> = c
        .iter()
        .map(|c| c.failed.is_none().then(|| c.mean.values(objectives)))
        .collect();
    front::non_dominated(&points)
}

/// Runs the search on mission `m`; `progress` is told how many candidates have flown.
pub fn tune(
    m: &Mission,
    s: &TuneSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<TuneResult, String> {
    tune_cancellable(m, s, progress, &AtomicBool::new(false))
}

/// [`tune`], stopped early (with an error) once `cancel` is set (the window's Cancel).
pub fn tune_cancellable(
    m: &Mission,
    s: &TuneSettings,
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
) -> Result<TuneResult, String> {
    // A tuned set replaces the mission's base gains; segments that name profiles would fly those instead,
    // and every candidate would score the same.
    if m.segment_profiles.iter().any(Option::is_some) {
        let mut flown: Vec<usize> = m.segment_profiles.iter().flatten().copied().collect();
        flown.sort_unstable();
        flown.dedup();
        let names: Vec<String> = flown
            .iter()
            .filter_map(|&k| m.profiles.get(k))
            .map(|(n, _)| format!("`{}`", crate::text::clip(n)))
            .collect();
        return Err(format!(
            "the mission's segments fly their own gain profiles ({}), which a tuned set would not change: \
             tune a copy of the mission without the segments' `gains = ...`",
            names.join(", ")
        ));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(s.jobs)
        .build()
        .map_err(|e| e.to_string())?;
    pool.install(|| run(m, s, progress, cancel))
}

fn run(
    m: &Mission,
    s: &TuneSettings,
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
) -> Result<TuneResult, String> {
    let objectives = s.objectives.for_mission(m);
    if objectives.contains(&Objective::CrossTrack) && !searches_3d(m) {
        return Err(
            "objective `cross_track` needs a 3-D mission (one with `[switching]`): a planar flight has no \
             cross-track error"
                .into(),
        );
    }
    let shipped = shipped_gains(m);
    let (mean, worst) = score(m, shipped, s).map_err(|e| format!("the shipped gains: {e}"))?;
    if let Some(o) = objectives.iter().find(|o| !o.of(&mean).is_finite()) {
        return Err(format!(
            "objective `{}` has no value on this mission (no set-point to score?); its objectives could be {}",
            o.name(),
            Objective::defaults(m)
                .iter()
                .map(|o| o.name())
                .collect::<Vec<_>>()
                .join(",")
        ));
    }
    let baseline = Candidate {
        inputs: vec![f64::NAN; ranges(m).len()],
        gains: shipped,
        mean,
        worst,
        heldout: None,
        heldout_by_condition: Vec::new(),
        failed: None,
    };
    // Objectives normalized by the shipped gains' (each with a floor: a shipped overshoot of 0 stays finite).
    let norm: Vec<f64> = objectives.iter().map(|o| o.scale(&mean)).collect();
    let started = std::time::Instant::now();
    let candidates = search(m, s, &objectives, &norm, progress, cancel)?;
    let search_s = started.elapsed().as_secs_f64();
    let mut r = choose_profiles(baseline.clone(), candidates, &objectives, s.overshoot_cap_m)?;
    r.ranges = ranges(m);
    r.search_s = search_s;
    r.hypervolume = normalised_hypervolume(
        r.front.iter().map(|&i| &r.candidates[i].mean),
        &objectives,
        &norm,
    );
    // The front and the profiles on flights they never saw: other seeds, each condition with its gust twice
    // as strong, each condition on its own.
    if s.heldout && s.model == TuneModel::Emulator {
        let started = std::time::Instant::now();
        let seed = s.seed.wrapping_add(HELDOUT_SEED_OFFSET);
        let held: Vec<Conditions> = s
            .conditions
            .iter()
            .map(|c| c.with_gust_factor(HELDOUT_GUST_FACTOR))
            .collect();
        let by_condition = |g: Gains| -> Result<Vec<ConditionScores>, String> {
            held.iter()
                .map(|c| {
                    score_on(m, g, s, seed, std::slice::from_ref(c)).map(|(mean, _)| {
                        ConditionScores {
                            conditions: *c,
                            scores: mean,
                        }
                    })
                })
                .collect()
        };
        r.baseline.heldout_by_condition = by_condition(shipped)
            .map_err(|e| format!("the shipped gains on the held-out seeds: {e}"))?;
        r.baseline.heldout = Some(mean_of(&r.baseline.heldout_by_condition));
        let mut members: Vec<usize> = r.front.clone();
        members.extend(r.profiles.iter().map(|p| p.index));
        members.sort_unstable();
        members.dedup();
        use rayon::prelude::*;
        let scored: Vec<(usize, Vec<ConditionScores>)> = members
            .par_iter()
            .map(|&i| {
                let h = by_condition(r.candidates[i].gains).unwrap_or_else(|_| {
                    held.iter()
                        .map(|c| ConditionScores {
                            conditions: *c,
                            scores: Scores::failed(),
                        })
                        .collect()
                });
                (i, h)
            })
            .collect();
        for (i, h) in scored {
            r.candidates[i].heldout = Some(mean_of(&h));
            r.candidates[i].heldout_by_condition = h;
        }
        r.heldout_s = started.elapsed().as_secs_f64();
    }
    judge_profiles(&mut r, &objectives, s.overshoot_cap_m);
    // Uniform random search over the same certified space, at the same budget and seeds.
    if s.random_baseline {
        let started = std::time::Instant::now();
        let mut rng = crate::sim::rng::Rng::new(s.seed.wrapping_mul(0x5851_F42D_4C95_7F2D));
        let points: Vec<Vec<f64>> = (0..r.candidates.len().max(1))
            .map(|_| (0..ranges(m).len()).map(|_| rng.uniform()).collect())
            .collect();
        use rayon::prelude::*;
        let random: Vec<Candidate> = points
            .par_iter()
            .map(|x| evaluate(m, x, s))
            .collect::<Result<_, _>>()?;
        let front = pareto_front(&random, &objectives);
        r.random_front = front.iter().map(|&i| random[i].mean).collect();
        r.hypervolume_random = Some(normalised_hypervolume(
            r.random_front.iter(),
            &objectives,
            &norm,
        ));
        r.random_s = started.elapsed().as_secs_f64();
    }
    Ok(r)
}

/// The hypervolume of `scores` on `objectives` divided by `norm` (the shipped gains' scores), against the
/// reference point 1 (the shipped gains): 0 when nothing beats the shipped gains in every objective at once.
pub fn normalised_hypervolume<'a>(
    scores: impl Iterator<Item = &'a Scores>,
    objectives: &[Objective],
    norm: &[f64],
) -> f64 {
    let points: Vec<Vec<f64>> = scores
        .map(|c| {
            c.values(objectives)
                .iter()
                .zip(norm)
                .map(|(v, n)| v / n)
                .collect()
        })
        .collect();
    front::hypervolume(&points, &vec![1.0; objectives.len()])
}

/// The CMA-ES runs: every candidate flown, in a deterministic order.
fn search(
    m: &Mission,
    s: &TuneSettings,
    objectives: &[Objective],
    norm: &[f64],
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<Candidate>, String> {
    let archive: Mutex<BTreeMap<Vec<u64>, Candidate>> = Mutex::new(BTreeMap::new());
    let defect: Mutex<Option<String>> = Mutex::new(None);
    let flown = AtomicUsize::new(0);
    let weights = weights(objectives.len());
    // Whole generations within the budget: each run gets its share as `generations x population`.
    let per_run = (s.budget / weights.len()).max(4);
    let population = per_run.clamp(4, 10);
    let generations = (per_run / population).max(1);
    for (r, w) in weights.iter().enumerate() {
        let objective = |x: &cmaes::DVector<f64>| -> f64 {
            if cancel.load(Ordering::Relaxed) {
                return 1e9;
            }
            let c = match evaluate(m, x.as_slice(), s) {
                Ok(c) => c,
                // A candidate that fails section 3.4 is a defect of the construction: the tune fails.
                Err(e) => {
                    if let Ok(mut d) = defect.lock() {
                        d.get_or_insert(e);
                    }
                    return 1e9;
                }
            };
            // Outside the unit cube the point is clamped; the distance is penalized so that the search
            // comes back.
            let outside: f64 = x.iter().map(|v| (v - v.clamp(0.0, 1.0)).powi(2)).sum();
            let o = c.mean.values(objectives);
            let j = if c.failed.is_some() || o.iter().any(|v| !v.is_finite()) {
                1e6
            } else {
                (0..o.len()).map(|i| w[i] * o[i] / norm[i]).sum::<f64>() / w.iter().sum::<f64>()
            };
            let key = x.iter().map(|v| v.to_bits()).collect();
            if let Ok(mut a) = archive.lock() {
                a.insert(key, c);
            }
            progress(flown.fetch_add(1, Ordering::Relaxed) + 1);
            j + 10.0 * outside
        };
        let mut state = cmaes::CMAESOptions::new(vec![0.5; ranges(m).len()], 0.25)
            .population_size(population)
            .max_generations(generations)
            .seed(s.seed.wrapping_mul(31).wrapping_add(r as u64))
            .build(objective)
            .map_err(|e| {
                let why = match e {
                    cmaes::options::InvalidOptionsError::Dimensions => "no dimension to search",
                    cmaes::options::InvalidOptionsError::PopulationSize => "a population under 2",
                    cmaes::options::InvalidOptionsError::InitialStepSize => {
                        "a step size that is not > 0"
                    }
                    cmaes::options::InvalidOptionsError::Cm => "a learning rate outside 0-1",
                };
                format!("the search (CMA-ES) cannot start: {why}")
            })?;
        state.run_parallel();
        if let Some(e) = defect.lock().ok().and_then(|d| d.clone()) {
            return Err(e);
        }
        if cancel.load(Ordering::Relaxed) {
            return Err("cancelled".into());
        }
    }
    Ok(archive
        .into_inner()
        .map_err(|e| e.to_string())?
        .into_values()
        .collect())
}

/// The front of `candidates` on `objectives` and the profiles on it: `fast` (least arrival time with an
/// overshoot within `cap_m`, where arrival is an objective), `precise` (least overshoot, or least tracking
/// error), `eco` (least energy, where energy is an objective) and `balanced` (the knee: least largest
/// normalised distance from the best of each objective).
fn choose_profiles(
    baseline: Candidate,
    candidates: Vec<Candidate>,
    objectives: &[Objective],
    cap_m: f64,
) -> Result<TuneResult, String> {
    let front = pareto_front(&candidates, objectives);
    if front.is_empty() {
        return Err("no candidate flew: see the failures in front.csv".into());
    }
    let value = |i: usize, o: Objective| o.of(&candidates[i].mean);
    let best_of = |o: Objective, ok: &dyn Fn(usize) -> bool| {
        front
            .iter()
            .copied()
            .filter(|&i| ok(i))
            .min_by(|&a, &b| value(a, o).total_cmp(&value(b, o)))
    };
    let mut profiles = Vec::new();
    let has = |o: Objective| objectives.contains(&o);
    if has(Objective::Arrival)
        && let Some(i) = best_of(Objective::Arrival, &|i| {
            candidates[i].mean.overshoot_m <= cap_m
        })
    {
        profiles.push(Profile {
            name: "fast",
            index: i,
            claim: format!("least arrival time with an overshoot under {cap_m} m"),
            kept: true,
            verdict: String::new(),
        });
    }
    let precise = Objective::precise_among(objectives);
    if let Some(o) = precise
        && let Some(i) = best_of(o, &|_| true)
    {
        profiles.push(Profile {
            name: "precise",
            index: i,
            claim: format!("least {}", o.name()),
            kept: true,
            verdict: String::new(),
        });
    }
    if has(Objective::Energy)
        && let Some(i) = best_of(Objective::Energy, &|_| true)
    {
        profiles.push(Profile {
            name: "eco",
            index: i,
            claim: "least energy".into(),
            kept: true,
            verdict: String::new(),
        });
    }
    let (lo, hi): (Vec<f64>, Vec<f64>) = objectives
        .iter()
        .map(|&o| {
            let v = front.iter().map(|&i| value(i, o));
            (
                v.clone().fold(f64::INFINITY, f64::min),
                v.fold(f64::NEG_INFINITY, f64::max),
            )
        })
        .unzip();
    let knee = |i: usize| {
        objectives
            .iter()
            .enumerate()
            .map(|(k, &o)| {
                if hi[k] > lo[k] {
                    (value(i, o) - lo[k]) / (hi[k] - lo[k])
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max)
    };
    let balanced = front
        .iter()
        .copied()
        .min_by(|&a, &b| knee(a).total_cmp(&knee(b)))
        .unwrap_or(front[0]);
    profiles.push(Profile {
        name: "balanced",
        index: balanced,
        claim:
            "the front's knee (least largest normalised distance from the best of each objective)"
                .into(),
        kept: true,
        verdict: String::new(),
    });
    Ok(TuneResult {
        ranges: Vec::new(),
        objectives: objectives.to_vec(),
        baseline,
        candidates,
        front,
        profiles,
        hypervolume: 0.0,
        hypervolume_random: None,
        random_front: Vec::new(),
        search_s: 0.0,
        heldout_s: 0.0,
        random_s: 0.0,
    })
}

/// `v` to four significant digits (0.0004172, 12.35, 4172), the way a verdict compares two figures.
fn significant(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    format!("{v:.digits$}")
}

/// Keeps a profile only if it still beats the shipped gains on what it claims, on the held-out flights
/// where there are some (else on the training flights): `fast` arrives sooner (and within the overshoot
/// cap), `precise` has less of its objective, `eco` less energy, `balanced` a lower sum of the objectives
/// normalised by the shipped gains'.
/// The mean of held-out scores over their conditions.
fn mean_of(by: &[ConditionScores]) -> Scores {
    let all: Vec<Scores> = by.iter().map(|c| c.scores).collect();
    let n = all.len().max(1) as f64;
    Scores::fold(&all, |v| v.sum::<f64>() / n)
}

fn judge_profiles(r: &mut TuneResult, objectives: &[Objective], cap_m: f64) {
    // Held out: each condition on its own, kept only where it wins in every one; else the training means.
    let each = |c: &Candidate| -> Vec<(String, Scores)> {
        if c.heldout_by_condition.is_empty() {
            vec![(String::new(), c.mean)]
        } else {
            c.heldout_by_condition
                .iter()
                .map(|h| (h.conditions.name.to_owned(), h.scores))
                .collect()
        }
    };
    let base = each(&r.baseline);
    let held = !r.baseline.heldout_by_condition.is_empty();
    for p in &mut r.profiles {
        let mine = each(&r.candidates[p.index]);
        let mut kept = true;
        let mut verdicts = Vec::new();
        for ((name, c), (_, b)) in mine.iter().zip(&base) {
            let where_ = if held {
                format!("on the held-out seeds in {name} air")
            } else {
                "on the training flights (the ideal model has no seeds to hold out)".to_owned()
            };
            let (k, v) = judge(p.name, c, b, objectives, cap_m, &where_);
            kept &= k;
            verdicts.push(v);
        }
        p.kept = kept && mine.len() == base.len();
        p.verdict = verdicts.join("; ");
    }
}

/// Whether profile `name` with scores `c` beats the shipped gains' `base` on what it claims, and the figures.
fn judge(
    name: &str,
    c: &Scores,
    base: &Scores,
    objectives: &[Objective],
    cap_m: f64,
    where_: &str,
) -> (bool, String) {
    let (c, base) = (*c, *base);
    match name {
        "fast" => (
            c.arrival_s < base.arrival_s && c.overshoot_m <= cap_m,
            format!(
                "arrives in {:.2} s against the shipped {:.2} s, overshoot {:.3} m (cap {cap_m} m), {where_}",
                c.arrival_s, base.arrival_s, c.overshoot_m
            ),
        ),
        "precise" | "eco" => {
            let o = if name == "eco" {
                Objective::Energy
            } else {
                Objective::precise_among(objectives).unwrap_or(Objective::Tracking)
            };
            let (mine, shipped) = (o.of(&c), o.of(&base));
            let verdict = if shipped == 0.0 && mine == 0.0 {
                // Nothing to beat: "overshoot 0.000000 against 0.000000" said it badly.
                format!(
                    "{} 0 {}, as the shipped gains' already is: nothing to improve, {where_}",
                    o.name(),
                    o.unit()
                )
            } else {
                format!(
                    "{} {} {} against the shipped {} {}, {where_}",
                    o.name(),
                    significant(mine),
                    o.unit(),
                    significant(shipped),
                    o.unit()
                )
            };
            (mine < shipped, verdict)
        }
        _ => {
            let sum = |s: &Scores| {
                objectives
                    .iter()
                    .map(|o| o.of(s) / o.scale(&base))
                    .sum::<f64>()
            };
            (
                sum(&c) < sum(&base),
                format!(
                    "the objectives' sum, normalised by the shipped gains', {:.3} against {:.3}, {where_}",
                    sum(&c),
                    sum(&base)
                ),
            )
        }
    }
}
