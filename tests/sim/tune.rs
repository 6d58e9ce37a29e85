//! Certified auto-tuning: every candidate and every profile passes the section-3.4 check, the same seed
//! gives the same front, and the profiles sit where their names say on the front.

use crate::common;
use common::RunExt;

use pvtol_station::control::design::{self, DesignInputs};
use pvtol_station::tune::{self, TuneModel, TuneSettings};

fn inputs_of(m: &pvtol_station::mission::Mission, c: &tune::Candidate) -> DesignInputs {
    DesignInputs {
        a: m.params.thrust_to_weight,
        theta_max_rad: m.control.theta_max_rad(),
        kz2: c.inputs[0],
        kt2: c.inputs[1],
        kx2: c.inputs[2],
        ..DesignInputs::default()
    }
}

#[test]
fn every_candidate_is_certified_and_the_profiles_sit_on_the_front() {
    // The arrival mission on the ideal model; the emulator (two seeds each) on the short hover.
    for (name, model, budget) in [
        ("positioning-arrival.toml", TuneModel::Ideal, 60),
        ("hover.toml", TuneModel::Emulator, 20),
    ] {
        let m = common::mission(name);
        let s = TuneSettings {
            model,
            seeds: 2,
            budget,
            seed: 4,
            jobs: 2,
            ..Default::default()
        };
        let r = tune::tune(&m, &s, &|_| {}).unwrap();
        // Whole generations within the budget.
        let n = r.candidates.len();
        assert!(
            n <= budget && n >= budget / 2,
            "{n} candidates for a budget of {budget}"
        );
        for c in &r.candidates {
            let d = inputs_of(&m, c);
            for cond in design::check(&c.gains, &m.params, &d) {
                assert!(cond.holds(), "{:?}: {}", c.inputs, cond.describe());
            }
            // The fractions keep K1 + K3 inside each bound.
            assert!(
                c.inputs[3..].iter().all(|f| (0.2..=1.0).contains(f)),
                "{:?}",
                c.inputs
            );
        }
        let front: Vec<&tune::Candidate> = r.front.iter().map(|&i| &r.candidates[i]).collect();
        assert!(!front.is_empty());
        // The objectives by the mission's kind: set-points (both missions are).
        use tune::Objective::*;
        assert_eq!(r.objectives, [Arrival, Overshoot, Energy], "{name}");
        let profile = |n: &str| &r.candidates[r.profile(n).unwrap_or_else(|| panic!("{n}")).index];
        let (fast, precise, eco) = (profile("fast"), profile("precise"), profile("eco"));
        assert!(fast.mean.overshoot_m <= s.overshoot_cap_m);
        for c in &front {
            assert!(eco.mean.energy_wh <= c.mean.energy_wh);
            assert!(precise.mean.overshoot_m <= c.mean.overshoot_m);
            if c.mean.overshoot_m <= s.overshoot_cap_m {
                assert!(fast.mean.arrival_s <= c.mean.arrival_s);
            }
        }
        // Nothing off the front dominates a front member.
        for f in &front {
            let o = f.mean.values(&r.objectives);
            assert!(!r.candidates.iter().any(|c| {
                c.failed.is_none() && tune::front::dominates(&c.mean.values(&r.objectives), &o)
            }));
        }
        // Held out on the emulator: the front and the profiles flown again, and each profile judged there.
        let held = model == TuneModel::Emulator;
        assert_eq!(r.baseline.heldout.is_some(), held, "{name}");
        for p in &r.profiles {
            let c = &r.candidates[p.index];
            assert_eq!(c.heldout.is_some(), held, "{}", p.name);
            assert!(
                p.verdict
                    .contains(if held { "held-out" } else { "training" }),
                "{}",
                p.verdict
            );
            if !held {
                continue;
            }
            // Held out in calm air and in the gust (twice the training one), each judged on its own: a profile
            // kept beats the shipped gains on its claim in both.
            let names: Vec<&str> = c
                .heldout_by_condition
                .iter()
                .map(|h| h.conditions.name)
                .collect();
            assert_eq!(names, ["calm", "gusty"], "{}", p.name);
            assert_eq!(c.heldout_by_condition[1].conditions.gust_mps2, 0.6);
            assert!(
                p.verdict.contains("in calm air") && p.verdict.contains("in gusty air"),
                "{}",
                p.verdict
            );
            if p.kept && p.name == "eco" {
                for (mine, shipped) in c
                    .heldout_by_condition
                    .iter()
                    .zip(&r.baseline.heldout_by_condition)
                {
                    assert!(
                        mine.scores.energy_wh < shipped.scores.energy_wh,
                        "{}: {:?} against {:?}",
                        mine.conditions.name,
                        mine.scores,
                        shipped.scores
                    );
                }
            }
        }
        assert!(r.hypervolume_random.is_some());
    }
}

#[test]
fn the_command_writes_certified_profiles_and_the_same_seed_gives_the_same_front() {
    let dir = common::scratch("tune-cli");
    let run = |out: &str, seed: &str, jobs: &str| {
        let o = common::bin()
            .current_dir(&dir)
            .args([
                "gains",
                "tune",
                "hover",
                "--budget",
                "30",
                "--jobs",
                jobs,
                "--seed",
                seed,
                "--out-dir",
                out,
            ])
            .run_ok();
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let stdout = run("a", "7", "2");
    assert!(
        stdout.contains("candidates flown") && stdout.contains("hypervolume"),
        "{stdout}"
    );
    // Each profile is written if it beats the shipped gains on what it claims, and said so otherwise.
    let mut written = Vec::new();
    for p in ["fast", "precise", "eco", "balanced"] {
        let file = dir.join("a").join(format!("{p}.toml"));
        if file.exists() {
            let o = common::bin().args(["gains", "check"]).arg(&file).run_ok();
            assert!(String::from_utf8_lossy(&o.stdout).contains("all bounds hold"));
            let text = std::fs::read_to_string(&file).unwrap();
            assert!(
                text.contains("# Chosen for: ") && text.contains("Kept"),
                "{text}"
            );
            written.push(p);
        } else {
            assert!(
                stdout.contains(&format!("  {p}: not written")),
                "{p}: {stdout}"
            );
        }
    }
    assert!(!written.is_empty(), "{stdout}");
    let rec = pvtol_station::readback::read(&dir.join("a/tune.rrd")).unwrap();
    assert!(
        rec.static_entities.iter().any(|e| e == "tune/front"),
        "{:?}",
        rec.static_entities
    );
    // The measure and the profiles' scores are in tune.rrd too.
    assert!(rec.static_scalars["tune/hypervolume"] >= 0.0);
    assert!(rec.static_scalars.contains_key("tune/hypervolume_random"));
    let summary = &rec.static_texts["tune/summary"];
    assert!(
        summary.contains("Hypervolume") && summary.contains("| balanced |"),
        "{summary}"
    );
    run("b", "7", "2");
    run("c", "7", "1");
    let read = |d: &str, f: &str| std::fs::read_to_string(dir.join(d).join(f)).unwrap();
    for f in
        std::iter::once("front.csv".to_owned()).chain(written.iter().map(|p| format!("{p}.toml")))
    {
        let f = f.as_str();
        assert_eq!(read("a", f), read("b", f), "{f} differs for the same seed");
        assert_eq!(read("a", f), read("c", f), "{f} differs with one thread");
    }
    // `check` names tune.rrd for what it is, not as an older program's flight.
    let o = common::bin()
        .current_dir(&dir)
        .args(["check", "a/tune.rrd"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("this is `gains tune`'s candidates for mission `hover`"),
        "{err}"
    );
    let front = read("a", "front.csv");
    assert!(front.lines().count() >= 3, "{front}");
    // Nothing is overwritten.
    let o = common::bin()
        .current_dir(&dir)
        .args(["gains", "tune", "hover", "--budget", "20", "--out-dir", "a"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("already exists; not overwritten"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cma_es_finds_a_larger_hypervolume_than_random_search_at_the_same_budget() {
    // One mission and seed on the ideal model (deterministic): the front's hypervolume on the ellipse's
    // objectives (tracking RMS and energy), normalised by the shipped gains', for CMA-ES and for uniform
    // random search over the same certified space with as many candidates. (Measured with the release
    // build: 1.44e-6 against 1.34e-6 at this budget and seed, 60 candidates each; the energies differ by
    // fractions of a mWh of 1.83 Wh, hence the small volume.)
    let m = common::mission("ellipse.toml");
    let s = TuneSettings {
        model: TuneModel::Ideal,
        budget: 60,
        seed: 3,
        jobs: 2,
        ..Default::default()
    };
    let r = tune::tune(&m, &s, &|_| {}).unwrap();
    let random = r.hypervolume_random.unwrap();
    eprintln!(
        "hypervolume: CMA-ES {:.4}, random {random:.4} ({} candidates, {} on the front)",
        r.hypervolume,
        r.candidates.len(),
        r.front.len()
    );
    assert!(
        r.hypervolume > 0.0,
        "something beats the shipped gains everywhere"
    );
    assert!(r.hypervolume > random, "{} <= {random}", r.hypervolume);
}

#[test]
fn a_3d_tune_searches_the_yaw_and_lateral_loops_and_its_profiles_fly_what_was_scored() {
    use pvtol_station::control::Gains;
    use pvtol_station::control::heading::{self, HeadingDesignInputs};
    use pvtol_station::files::Source;
    let m = pvtol_station::mission::Mission::load(std::path::Path::new("square3d")).unwrap();
    let s = TuneSettings {
        model: TuneModel::Ideal,
        budget: 40,
        seed: 2,
        jobs: 2,
        random_baseline: false,
        ..Default::default()
    };
    let r = tune::tune(&m, &s, &|_| {}).unwrap();
    let names: Vec<&str> = r.ranges.iter().map(|(n, _, _)| *n).collect();
    assert_eq!(&names[6..], ["ky2", "kp2", "fraction_y", "fraction_psi"]);
    use tune::Objective::*;
    assert_eq!(r.objectives, [Arrival, Overshoot, CrossTrack, Energy]);
    let tilt = m.control.theta_max_rad();
    for c in &r.candidates {
        let h = c
            .gains
            .heading()
            .expect("a 3-D candidate carries its 3-D loops");
        let hd = HeadingDesignInputs {
            ky2: c.inputs[6],
            kp2: c.inputs[7],
            kf2: c.inputs[1],
            ..HeadingDesignInputs::for_control_yaw(m.drone.control_yaw)
        };
        for cond in design::check(&c.gains, &m.params, &inputs_of(&m, c))
            .into_iter()
            .chain(heading::check_heading(&h, &m.params, &hd, tilt))
        {
            assert!(cond.holds(), "{:?}: {}", c.inputs, cond.describe());
        }
        assert_eq!(h.psi.k2, c.inputs[7]);
    }
    // The search moves the yaw loop, and the yaw loop moves the arrival time (the turn before each leg
    // counts in the next corner's arrival).
    let spread = |f: &dyn Fn(&tune::Candidate) -> f64| {
        let v = r.candidates.iter().map(f);
        v.clone().fold(f64::MIN, f64::max) - v.fold(f64::MAX, f64::min)
    };
    assert!(spread(&|c| c.inputs[7].ln()) > 0.3, "Kp2 hardly searched");
    assert!(
        spread(&|c| c.mean.arrival_s) > 0.5,
        "the arrival time does not depend on the gains searched"
    );
    // A profile's file carries the 3-D loops, and flying it gives the scores it was chosen on.
    let p = r.profile("balanced").unwrap();
    let c = &r.candidates[p.index];
    let text = tune::profile_toml(p, &r, &m, &s);
    let g = Gains::from_source(&Source::from_text("balanced.toml", &text)).unwrap();
    assert_eq!(g.heading(), c.gains.heading());
    let (mean, _) = tune::score(&m, g, &s).unwrap();
    assert_eq!(mean, c.mean);
    // The cross-track objective on a planar mission is refused, saying why.
    let planar = common::mission("hover.toml");
    let e = tune::tune(
        &planar,
        &TuneSettings {
            objectives: tune::Objectives::new(&[Arrival, CrossTrack]),
            ..s
        },
        &|_| {},
    )
    .unwrap_err();
    assert!(e.contains("needs a 3-D mission"), "{e}");
}

#[test]
fn fly_flies_the_tuners_named_air_calm_by_default() {
    let fly = |extra: &[&str]| {
        let o = common::bin()
            .args(["fly", "hover", "--model", "ardrone", "--json"])
            .args(extra)
            .run_ok();
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["truth"]["rms_position_error_m"].as_f64().unwrap()
    };
    let (default, calm, gusty) = (
        fly(&[]),
        fly(&["--conditions", "calm"]),
        fly(&["--conditions", "gusty"]),
    );
    assert_eq!(default, calm);
    assert!(gusty > 1.5 * calm, "gusty {gusty} m against calm {calm} m");
    let o = common::bin()
        .args([
            "fly",
            "hover",
            "--model",
            "ardrone",
            "--conditions",
            "windy",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("unknown conditions `windy`, expected one of calm, gusty"),
        "{err}"
    );
}
