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
        let (eco, aggressive) = (&r.candidates[r.eco], &r.candidates[r.aggressive]);
        for c in &front {
            assert!(eco.mean.energy_wh <= c.mean.energy_wh);
            assert!(aggressive.mean.error_m <= c.mean.error_m);
        }
        // Nothing off the front dominates a front member.
        for f in &front {
            let o = f.mean.objectives();
            assert!(!r.candidates.iter().any(|c| {
                let p = c.mean.objectives();
                c.failed.is_none() && p.iter().zip(&o).all(|(p, o)| p <= o) && p != o
            }));
        }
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
        stdout.contains("candidates flown") && stdout.contains("eco"),
        "{stdout}"
    );
    for p in ["eco", "balanced", "aggressive"] {
        let file = dir.join("a").join(format!("{p}.toml"));
        let o = common::bin().args(["gains", "check"]).arg(&file).run_ok();
        assert!(String::from_utf8_lossy(&o.stdout).contains("all bounds hold"));
    }
    let rec = pvtol_station::readback::read(&dir.join("a/tune.rrd")).unwrap();
    assert!(
        rec.static_entities.iter().any(|e| e == "tune/front"),
        "{:?}",
        rec.static_entities
    );
    run("b", "7", "2");
    run("c", "7", "1");
    let read = |d: &str, f: &str| std::fs::read_to_string(dir.join(d).join(f)).unwrap();
    for f in ["front.csv", "eco.toml", "balanced.toml", "aggressive.toml"] {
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
