//! What a tune writes: `front.csv`, the profiles' gains files and `tune.rrd`.

use super::{Candidate, Profile, Scores, TuneModel, TuneResult, TuneSettings};
use crate::mission::Mission;
use crate::runner::{self, IdealOptions};

/// A score of `front.csv`: its column and how it is read off the scores.
type ScoreColumn = (&'static str, fn(&Scores) -> f64);

/// The scores in `front.csv`, in order.
const SCORE_COLUMNS: [ScoreColumn; 11] = [
    ("arrival_s", |s| s.arrival_s),
    ("overshoot_m", |s| s.overshoot_m),
    ("hold_m", |s| s.hold_m),
    ("missed", |s| s.missed),
    ("tracking_rms_m", |s| s.error_m),
    ("tracking_max_m", |s| s.tracking_max_m),
    ("time_s", |s| s.time_s),
    ("energy_wh", |s| s.energy_wh),
    ("peak_w", |s| s.peak_w),
    ("saturation", |s| s.saturation),
    ("cross_track_rms_m", |s| s.cross_track_m),
];

/// The Pareto front as CSV: the shipped gains, every front member and, where run, random search's front;
/// per row the profile it is (if any) and whether it was kept, the training scores (mean over the seeds),
/// the worst over them, the held-out scores, the design inputs and the gains.
pub fn front_csv(r: &TuneResult) -> String {
    let mut out = String::from("row,profile,kept");
    for prefix in ["", "worst_", "heldout_"] {
        for (c, _) in SCORE_COLUMNS {
            out.push_str(&format!(",{prefix}{c}"));
        }
    }
    for (name, _, _) in &r.ranges {
        out.push_str(&format!(",{name}"));
    }
    for (l, i, _) in r.baseline.gains.iter() {
        out.push_str(&format!(",k{l}{i}"));
    }
    out.push('\n');
    let scores = |line: &mut String, s: Option<&Scores>| {
        for (_, f) in SCORE_COLUMNS {
            match s {
                Some(s) => line.push_str(&format!(",{}", f(s))),
                None => line.push(','),
            }
        }
    };
    let row = |kind: &str, profile: &str, kept: &str, c: &Candidate| {
        let mut line = format!("{kind},{profile},{kept}");
        scores(&mut line, Some(&c.mean));
        scores(&mut line, Some(&c.worst));
        scores(&mut line, c.heldout.as_ref());
        for v in &c.inputs {
            line.push_str(&format!(",{v}"));
        }
        for (_, _, v) in c.gains.iter() {
            line.push_str(&format!(",{v}"));
        }
        line + "\n"
    };
    out.push_str(&row("shipped", "", "", &r.baseline));
    for &i in &r.front {
        let names: Vec<&str> = r
            .profiles
            .iter()
            .filter(|p| p.index == i)
            .map(|p| p.name)
            .collect();
        let kept: Vec<&str> = r
            .profiles
            .iter()
            .filter(|p| p.index == i)
            .map(|p| if p.kept { "yes" } else { "no" })
            .collect();
        out.push_str(&row(
            "front",
            &names.join("+"),
            &kept.join("+"),
            &r.candidates[i],
        ));
    }
    for s in &r.random_front {
        let mut line = String::from("random_front,,");
        scores(&mut line, Some(s));
        scores(&mut line, None);
        scores(&mut line, None);
        line.push_str(&",".repeat(r.baseline.inputs.len() + r.baseline.gains.iter().count()));
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// A profile's gains file: what it was chosen for, its scores on the training and held-out flights and how
/// it was designed, as comments, then the gains.
pub fn profile_toml(p: &Profile, r: &TuneResult, m: &Mission, s: &TuneSettings) -> String {
    let c = &r.candidates[p.index];
    let (kz2, kt2, kx2) = (c.inputs[0], c.inputs[1], c.inputs[2]);
    let (fz, ft, fx) = (c.inputs[3], c.inputs[4], c.inputs[5]);
    let line = |what: &str, sc: &Scores| {
        let mut out = format!("# {what}:");
        for o in &r.objectives {
            out.push_str(&format!(" {} {:.4} {},", o.name(), o.of(sc), o.unit()));
        }
        out.push_str(&format!(
            " mission time {:.2} s, peak power {:.1} W.\n",
            sc.time_s, sc.peak_w
        ));
        out
    };
    let mut text = format!(
        "# The `{}` profile of `pvtol-station gains tune` for mission `{}` ({} model{}, search seed {}, the {} law).\n\
         # Chosen for: {}. {}: {}.\n",
        p.name,
        // A comment holds one line: the name's control characters (a newline) are escaped.
        crate::text::clip(&m.name),
        match s.model {
            TuneModel::Ideal => "ideal",
            TuneModel::Emulator => "emulated AR.Drone",
        },
        match s.model {
            TuneModel::Ideal => String::new(),
            TuneModel::Emulator => format!(
                ", {} seeds in {}",
                s.seeds,
                super::conditions_text(s.conditions)
            ),
        },
        s.seed,
        m.control.law.name(),
        p.claim,
        if p.kept {
            "Kept, better than the shipped gains"
        } else {
            "NOT better than the shipped gains"
        },
        p.verdict
    );
    text.push_str(&line("Scores on the training seeds (mean)", &c.mean));
    for h in &c.heldout_by_condition {
        text.push_str(&line(
            &format!(
                "On held-out seeds (from {} on) in {} air (gust {} m/s^2, x{})",
                s.seed.wrapping_add(super::HELDOUT_SEED_OFFSET),
                h.conditions.name,
                h.conditions.gust_mps2,
                super::HELDOUT_GUST_FACTOR
            ),
            &h.scores,
        ));
    }
    text.push_str(&format!(
        "# Section 3.4 with a = {}, theta_max = {} deg and the design's default reference accelerations: \
         Kz2 = {kz2}, Kt2 = {kt2}, Kx2 = {kx2}, K1 + K3 at {fz:.4} B_z, {ft:.4} B_t, {fx:.4} B_x.\n\
         {}# Certified: `pvtol-station gains check` passes (every bound holds with room, every equality holds).\n{}",
        m.params.thrust_to_weight,
        m.control.theta_max_deg,
        match c.inputs.get(6..10) {
            Some(&[ky2, kp2, fy, fpsi]) => format!(
                "# 3-D loops for control_yaw = {} rad/s: Ky2 = {ky2}, Kp2 = {kp2}, Kf2 = Kt2, K1 + K3 at {fy:.4} B_y, \
                 {ft:.4} of the roll bound, {fpsi:.4} B_psi.\n",
                m.drone.control_yaw
            ),
            _ => String::new(),
        },
        c.gains.to_toml()
    ));
    text
}

/// Writes `tune.rrd`: every candidate as a point of energy (x) against RMS error (y, down), the front and
/// the profiles highlighted, and the XZ path of the profiles' and the shipped gains' flights (ideal model).
pub fn record(r: &TuneResult, m: &Mission, path: &std::path::Path) -> Result<(), String> {
    use crate::telemetry::{self, Targets};
    let targets = Targets {
        save: Some(path.to_owned()),
        connect: None,
    };
    let rec =
        telemetry::open_stream(&targets, &format!("tune {}", m.name)).map_err(|e| e.to_string())?;
    // The first two objectives, each divided by the shipped gains' (the shipped gains at (1, 1)).
    let (ox, oy) = (r.objectives[0], r.objectives[1]);
    let norm = |o: super::Objective| o.scale(&r.baseline.mean);
    let (nx, ny) = (norm(ox), norm(oy));
    let point_of = |s: &Scores| [(ox.of(s) / nx) as f32, (oy.of(s) / ny) as f32];
    let point = |c: &Candidate| point_of(&c.mean);
    let ok: Vec<&Candidate> = r.candidates.iter().filter(|c| c.failed.is_none()).collect();
    let e = |x: rerun::RecordingStreamResult<()>| x.map_err(|e| e.to_string());
    e(rec.log_static(
        crate::telemetry::schema::RECORDING_KIND,
        &rerun::TextDocument::new(format!(
            "`gains tune`'s candidates for mission `{}` (scores, not a flight)",
            crate::text::clip(&m.name)
        )),
    ))?;
    e(rec.log_static(
        "tune/candidates",
        &rerun::Points2D::new(ok.iter().map(|c| point(c)))
            .with_colors([0x8080A0FF])
            .with_radii([0.004]),
    ))?;
    e(rec.log_static(
        "tune/front",
        &rerun::Points2D::new(r.front.iter().map(|&i| point(&r.candidates[i])))
            .with_colors([0xFFAA00FF])
            .with_radii([0.008]),
    ))?;
    if !r.random_front.is_empty() {
        e(rec.log_static(
            "tune/random_front",
            &rerun::Points2D::new(r.random_front.iter().map(point_of))
                .with_colors([0x40C0C0FF])
                .with_radii([0.006]),
        ))?;
    }
    e(rec.log_static("tune/hypervolume", &rerun::Scalars::single(r.hypervolume)))?;
    if let Some(h) = r.hypervolume_random {
        e(rec.log_static("tune/hypervolume_random", &rerun::Scalars::single(h)))?;
    }
    e(rec.log_static(
        "tune/summary",
        &rerun::TextDocument::from_markdown(summary_markdown(r)),
    ))?;
    let color = |name: &str| match name {
        "fast" => 0xE05046FFu32,
        "precise" => 0xC878FFFF,
        "eco" => 0x50C878FF,
        "balanced" => 0x5AA0FFFF,
        _ => 0xFFFFFFFF,
    };
    let profiles = r
        .profiles
        .iter()
        .map(|p| (p.name, &r.candidates[p.index]))
        .chain([("shipped", &r.baseline)]);
    for (name, c) in profiles {
        let color = color(name);
        e(rec.log_static(
            format!("tune/profiles/{name}"),
            &rerun::Points2D::new([point(c)])
                .with_colors([color])
                .with_radii([0.015])
                .with_labels([name]),
        ))?;
        let mut ticks: Vec<crate::record::TickRecord> = Vec::new();
        runner::fly_ideal(
            m,
            c.gains,
            &IdealOptions::from_source(name),
            None,
            &mut ticks,
        )
        .map_err(|e| e.to_string())?;
        let path: Vec<[f32; 2]> = ticks
            .iter()
            .step_by(20)
            .map(|t| {
                [
                    t.state[crate::model::X] as f32,
                    -t.state[crate::model::Z] as f32,
                ]
            })
            .collect();
        e(rec.log_static(
            format!("flights/{name}"),
            &rerun::LineStrips2D::new([path])
                .with_colors([color])
                .with_radii([0.01])
                .with_labels([name]),
        ))?;
    }
    let bp = rerun::blueprint::Blueprint::new(rerun::blueprint::Horizontal::new(vec![
        rerun::blueprint::ContainerLike::from(
            rerun::blueprint::Spatial2DView::new(format!(
                "candidates: {} right, {} down, each / the shipped gains' (1, 1); random search's front in cyan",
                ox.name(),
                oy.name()
            ))
            .with_origin("tune"),
        ),
        rerun::blueprint::ContainerLike::from(
            rerun::blueprint::TextDocumentView::new("scores, profiles, hypervolume")
                .with_origin("tune/summary"),
        ),
        rerun::blueprint::ContainerLike::from(
            rerun::blueprint::Spatial2DView::new(
                "the profiles' flights, ideal model (x right, z up)",
            )
            .with_origin("flights"),
        ),
    ]));
    rec.send_blueprint_opts(&rerun::blueprint::BlueprintOpts {
        blueprint: bp,
        activation: Default::default(),
    })
    .map_err(|e| e.to_string())?;
    rec.flush_blocking().map_err(|e| e.to_string())
}

/// The tune in words: the objectives, the hypervolumes, each profile's scores and verdict.
fn summary_markdown(r: &TuneResult) -> String {
    let mut out = String::from("| gains |");
    for o in &r.objectives {
        out.push_str(&format!(" {} ({}) |", o.name(), o.unit()));
    }
    out.push_str(" held out | verdict |\n|---|");
    for _ in &r.objectives {
        out.push_str("---|");
    }
    out.push_str("---|---|\n");
    let row = |name: &str, c: &Candidate, verdict: &str| {
        let mut line = format!("| {name} |");
        for o in &r.objectives {
            line.push_str(&format!(" {:.6} |", o.of(&c.mean)));
        }
        let held = c.heldout.as_ref().map_or("-".to_owned(), |h| {
            r.objectives
                .iter()
                .map(|o| format!("{} {:.6}", o.name(), o.of(h)))
                .collect::<Vec<_>>()
                .join(", ")
        });
        line + &format!(" {held} | {verdict} |\n")
    };
    out.push_str(&row("shipped", &r.baseline, ""));
    for p in &r.profiles {
        let verdict = format!(
            "{}: {}",
            if p.kept { "kept" } else { "not kept" },
            p.verdict
        );
        out.push_str(&row(p.name, &r.candidates[p.index], &verdict));
    }
    out.push_str(&format!(
        "\nHypervolume of the front (objectives / the shipped gains', reference 1): {:.6}",
        r.hypervolume
    ));
    if let Some(h) = r.hypervolume_random {
        out.push_str(&format!(
            "; uniform random search at the same budget: {h:.6}"
        ));
    }
    out.push('\n');
    out
}
