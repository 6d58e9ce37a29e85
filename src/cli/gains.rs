//! `gains design` and `gains check`: the section-3.4 design in closed form, and every condition of a gain set
//! with both sides, for the paper's Table 1 vehicle or the one a mission's `[params]` describe.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use super::{ExitCode, Failure, bad_input, write_new};
use crate::control::Gains;
use crate::control::design::{self, DesignInputs};
use crate::mission::Mission;
use crate::params::{ControlLaw, PhysicalParams};

/// `gains` subcommands.
#[derive(Debug, Subcommand)]
pub enum GainsCommand {
    /// Print the gains of the section-3.4 design as TOML.
    Design {
        /// Design inputs.
        #[command(flatten)]
        inputs: DesignArgs,
        /// Also write them to this file (never overwritten).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Search certified gain sets for a mission: the Pareto front of the objectives (by default arrival
    /// time, overshoot and energy for set-points; tracking error and energy for trajectories) and profiles
    /// named after what they are best at (fast, precise, eco, balanced), each passing `gains check` and
    /// checked on held-out seeds.
    Tune(TuneArgs),
    /// Print every section-3.4 condition for a gains file; exit 1 if a bound is violated.
    Check {
        /// Gains TOML file.
        file: PathBuf,
        /// Design inputs the bounds depend on.
        #[command(flatten)]
        inputs: DesignArgs,
    },
}

/// `gains tune` arguments.
#[derive(Debug, Clone, Args)]
pub struct TuneArgs {
    /// The mission to tune for (a file or a built-in name).
    pub mission: PathBuf,
    /// Where candidates fly.
    #[arg(long, value_enum, default_value_t = super::Model::Ideal)]
    pub model: super::Model,
    /// With `--model ardrone`: emulator seeds per candidate (scored by the mean; the worst is kept; default 3).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub seeds: Option<u32>,
    /// Candidates to fly, at most (at least 20: five weightings of the objectives, each a population of 4).
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(20..=100_000))]
    pub budget: u64,
    /// Seed of the search (the same seed and job count give the same result).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Threads (default: one per core; more than the cores are capped at the cores).
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// What to minimise, comma-separated, 2 to 4 of: arrival, overshoot, hold, tracking, tracking_max,
    /// energy, peak_power, time, cross_track (default: arrival,overshoot,energy for set-point missions,
    /// tracking,energy for missions with a trajectory; a 3-D mission adds cross_track before energy).
    #[arg(long, value_parser = parse_objectives)]
    pub objectives: Option<ObjectiveList>,
    /// The largest overshoot the `fast` profile may have, m.
    #[arg(long, default_value_t = crate::tune::DEFAULT_OVERSHOOT_CAP_M)]
    pub overshoot_cap_m: f64,
    /// Skip uniform random search (the baseline the front's hypervolume is compared with).
    #[arg(long)]
    pub no_baseline: bool,
    /// Directory for front.csv, tune.rrd and the profiles fast.toml, precise.toml, eco.toml and
    /// balanced.toml (created if missing; none of them may exist).
    #[arg(long, default_value = "tune")]
    pub out_dir: PathBuf,
    /// Print the front and the profiles' scores as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// The control law the candidates fly, instead of the mission's `[control] law` (the profiles' headers
    /// say which).
    #[arg(long, value_enum)]
    pub law: Option<crate::params::ControlLaw>,
}

/// `--objectives`, parsed.
#[derive(Debug, Clone)]
pub struct ObjectiveList(pub Vec<crate::tune::Objective>);

fn parse_objectives(text: &str) -> Result<ObjectiveList, String> {
    crate::tune::Objective::parse_list(text).map(ObjectiveList)
}

/// Inputs of the section-3.4 design.
#[derive(Debug, Clone, Args)]
pub struct DesignArgs {
    /// Thrust-to-weight ratio a (u_max = a m g); default: the vehicle's.
    #[arg(long)]
    pub a: Option<f64>,
    /// Pitch bound theta_max, degrees.
    #[arg(long, default_value_t = design::DEFAULT_THETA_MAX_DEG)]
    pub theta_max_deg: f64,
    /// Largest |zddot_d| of the reference, m/s^2.
    #[arg(long, default_value_t = DesignInputs::default().zddot_d_max)]
    pub zddot_max: f64,
    /// Largest |xddot_d| of the reference, m/s^2.
    #[arg(long, default_value_t = DesignInputs::default().xddot_d_max)]
    pub xddot_max: f64,
    /// Largest |thetaddot_d|, rad/s^2.
    #[arg(long, default_value_t = DesignInputs::default().thetaddot_d_max)]
    pub thetaddot_max: f64,
    /// Free gain Kz2 (altitude linear zone; default 8, or under `--law full-state` the one that puts the
    /// linear zone at 2 rad/s).
    #[arg(long)]
    pub kz2: Option<f64>,
    /// Free gain Kt2 (pitch linear zone).
    #[arg(long, default_value_t = DesignInputs::default().kt2)]
    pub kt2: f64,
    /// Free gain Kx2 (horizontal linear zone; default 1, or under `--law full-state` the one that puts the
    /// linear zone at 2 rad/s).
    #[arg(long)]
    pub kx2: Option<f64>,
    /// Design for (or check against) the vehicle of this mission's `[params]` instead of Table 1's (and, for
    /// the 3-D loops, its `[drone]`'s `control_yaw`).
    #[arg(long)]
    pub mission: Option<PathBuf>,
    /// `gains design`: also design the 3-D loops `[y]`, `[phi]`, `[psi]` (cross-track, roll, yaw) for the
    /// mission's `control_yaw` (else the AR.Drone's default), so that the file flies them as written.
    #[arg(long)]
    pub with_3d: bool,
    /// Free gain Kp2 of the yaw loop (its linear-zone speed; with `--with-3d`; default 4).
    #[arg(long)]
    pub kp2: Option<f64>,
    /// Free gain Ky2 of the cross-track loop (with `--with-3d`; default 1).
    #[arg(long)]
    pub ky2: Option<f64>,
    /// Free gain Kf2 of the roll loop (with `--with-3d`; default 6).
    #[arg(long)]
    pub kf2: Option<f64>,
    /// The control law to design for or check against: `switching` (section 3.4, the default) or
    /// `full-state` (its own bounds, all six loops; `gains check` takes the file's `law` otherwise).
    #[arg(long, value_enum)]
    pub law: Option<crate::params::ControlLaw>,
}

impl DesignArgs {
    /// The vehicle: the mission's parameters, or Table 1's; and its name for the output.
    pub fn vehicle(&self) -> Result<(PhysicalParams, String), Failure> {
        match &self.mission {
            Some(p) => {
                let m = Mission::load(p)?;
                Ok((m.params, format!("the vehicle of {}", p.display())))
            }
            None => Ok((
                PhysicalParams::default(),
                "the paper's Table 1 vehicle".into(),
            )),
        }
    }

    /// As [`DesignInputs`] for the vehicle `p` (whose thrust-to-weight ratio is the default `a`).
    pub fn inputs(&self, p: &PhysicalParams) -> DesignInputs {
        DesignInputs {
            a: self.a.unwrap_or(p.thrust_to_weight),
            theta_max_rad: self.theta_max_deg.to_radians(),
            zddot_d_max: self.zddot_max,
            xddot_d_max: self.xddot_max,
            thetaddot_d_max: self.thetaddot_max,
            kz2: self.kz2.unwrap_or(DesignInputs::default().kz2),
            kt2: self.kt2,
            kx2: self.kx2.unwrap_or(DesignInputs::default().kx2),
        }
    }
}

impl DesignArgs {
    /// The 3-D loops' design inputs: the mission's `control_yaw` (else the AR.Drone's default) and the free
    /// gains given.
    pub fn heading_inputs(
        &self,
        mission: Option<&Mission>,
    ) -> crate::control::heading::HeadingDesignInputs {
        let d =
            crate::control::heading::HeadingDesignInputs::for_control_yaw(control_yaw_of(mission));
        crate::control::heading::HeadingDesignInputs {
            kp2: self.kp2.unwrap_or(d.kp2),
            ky2: self.ky2.unwrap_or(d.ky2),
            kf2: self.kf2.unwrap_or(d.kf2),
            ..d
        }
    }
}

/// Runs a `gains` subcommand.
pub fn run(c: &GainsCommand) -> Result<(), Failure> {
    match c {
        GainsCommand::Design { inputs, out } => design_gains(inputs, out.as_deref()),
        GainsCommand::Check { file, inputs } => check_gains(file, inputs),
        GainsCommand::Tune(a) => tune_gains(a),
    }
}

/// `--jobs`, capped at the machine's cores (0: one per core), said when capped.
fn jobs(asked: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if asked > cores {
        crate::errln!("--jobs {asked}: capped at this machine's {cores} cores");
        cores
    } else {
        asked
    }
}

fn tune_gains(a: &TuneArgs) -> Result<(), Failure> {
    use crate::tune::{self, Objectives, TuneModel, TuneSettings};
    if a.seeds.is_some() && a.model == super::Model::Ideal {
        return Err(bad_input(
            "--seeds: the ideal model has no noise to seed; it applies with --model ardrone",
        ));
    }
    let mut m = Mission::load(&a.mission)?;
    if let Some(law) = a.law {
        m.control.law = law;
    }
    if !(a.overshoot_cap_m.is_finite() && a.overshoot_cap_m >= 0.0) {
        return Err(bad_input(format!(
            "--overshoot-cap-m: expected a finite cap >= 0 m, got {}",
            crate::text::number(a.overshoot_cap_m)
        )));
    }
    let names = [
        "front.csv",
        "tune.rrd",
        "fast.toml",
        "precise.toml",
        "eco.toml",
        "balanced.toml",
    ];
    if let Some(n) = names.iter().find(|n| a.out_dir.join(n).exists()) {
        return Err(bad_input(format!(
            "{}: already exists; not overwritten (choose another --out-dir)",
            a.out_dir.join(n).display()
        )));
    }
    let created = !a.out_dir.exists();
    std::fs::create_dir_all(&a.out_dir).map_err(|e| {
        Failure::new(
            ExitCode::System,
            format!("{}: cannot create: {e}", a.out_dir.display()),
        )
    })?;
    let s = TuneSettings {
        model: match a.model {
            super::Model::Ideal => TuneModel::Ideal,
            super::Model::Ardrone => TuneModel::Emulator,
        },
        seeds: a.seeds.unwrap_or(3),
        budget: a.budget as usize,
        seed: a.seed,
        jobs: jobs(a.jobs),
        objectives: a
            .objectives
            .as_ref()
            .map(|o| Objectives::new(&o.0))
            .unwrap_or_default(),
        overshoot_cap_m: a.overshoot_cap_m,
        random_baseline: !a.no_baseline,
        ..Default::default()
    };
    let bar = indicatif::ProgressBar::new(a.budget);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:30}] {pos}/{len} candidates, {elapsed} elapsed, ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(format!("tuning {}", crate::text::clip(&m.name)));
    let started = std::time::Instant::now();
    let r = tune::tune(&m, &s, &|n| bar.set_position(n as u64)).map_err(|e| {
        bar.finish_and_clear();
        // Nothing was written: an out-dir made for this run goes again (remove_dir leaves a non-empty one).
        if created {
            let _ = std::fs::remove_dir(&a.out_dir);
        }
        Failure::new(ExitCode::Failed, format!("gains tune: {e}"))
    })?;
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();
    write_new(&a.out_dir.join("front.csv"), &tune::front_csv(&r))?;
    // A profile is written only if it still beats the shipped gains on what it claims (held out).
    for p in r.profiles.iter().filter(|p| p.kept) {
        let text = tune::profile_toml(p, &r, &m, &s);
        write_new(&a.out_dir.join(format!("{}.toml", p.name)), &text)?;
    }
    tune::record(&r, &m, &a.out_dir.join("tune.rrd"))
        .map_err(|e| Failure::new(ExitCode::System, format!("tune.rrd: {e}")))?;
    let failed = r.candidates.iter().filter(|c| c.failed.is_some()).count();
    // Why the first of them failed: a failed candidate is scored as worse than any, and the operator should
    // know why it could not fly.
    let first_failure = r.candidates.iter().find_map(|c| c.failed.clone());
    let objectives: Vec<&str> = r.objectives.iter().map(|o| o.name()).collect();
    let report = TuneReport {
        m: &m,
        conditions: (s.model == TuneModel::Emulator).then_some(s.conditions),
        failed,
        first_failure: first_failure.as_deref(),
        objectives: &objectives,
    };
    if a.json {
        report.json(&r, wall_s);
    } else {
        report.text(&r, &a.out_dir);
    }
    Ok(())
}

/// What `gains tune` prints of a finished tune.
struct TuneReport<'a> {
    m: &'a Mission,
    /// The air the emulator's candidates flew in (None on the ideal model).
    conditions: Option<&'static [crate::sim::ardrone::Conditions]>,
    /// How many candidates failed to fly.
    failed: usize,
    /// Why the first of them failed.
    first_failure: Option<&'a str>,
    objectives: &'a [&'a str],
}

impl TuneReport<'_> {
    /// One JSON object on stdout (`--json`).
    fn json(&self, r: &crate::tune::TuneResult, wall_s: f64) {
        let (m, failed, first_failure, objectives) =
            (self.m, self.failed, self.first_failure, self.objectives);
        let profiles: serde_json::Map<String, serde_json::Value> = r
            .profiles
            .iter()
            .map(|p| {
                let c = &r.candidates[p.index];
                (
                    p.name.to_owned(),
                    serde_json::json!({
                        "claim": p.claim,
                        "kept": p.kept,
                        "verdict": p.verdict,
                        "scores": c.mean,
                        "heldout": c.heldout,
                        "heldout_by_condition": c.heldout_by_condition,
                    }),
                )
            })
            .collect();
        let json = serde_json::json!({
            "mission": m.name,
            "objectives": objectives,
            "candidates": r.candidates.len(),
            "failed": failed,
            "first_failure": first_failure,
            "wall_time_s": wall_s,
            "search_s": r.search_s,
            "heldout_s": r.heldout_s,
            "random_s": r.random_s,
            "hypervolume": r.hypervolume,
            "hypervolume_random": r.hypervolume_random,
            "shipped": r.baseline.mean,
            "conditions": self.conditions,
            "shipped_heldout": r.baseline.heldout,
            "shipped_heldout_by_condition": r.baseline.heldout_by_condition,
            "profiles": profiles,
            "front": r.front.iter().map(|&i| &r.candidates[i]).collect::<Vec<_>>(),
        });
        crate::outln!("{json}");
    }

    /// The report for a terminal: the tune, its hypervolume, the profiles' scores and what was written.
    fn text(&self, r: &crate::tune::TuneResult, out_dir: &Path) {
        use crate::tune;
        let (m, failed, first_failure, objectives) =
            (self.m, self.failed, self.first_failure, self.objectives);
        crate::outln!(
            "tuned {} on {}: {} candidates flown in {:.1} s ({failed} failed), {} on the front; written to {}",
            crate::text::clip(&m.name),
            objectives.join(", "),
            r.candidates.len(),
            r.search_s,
            r.front.len(),
            out_dir.display()
        );
        if let Some(why) = &first_failure {
            crate::outln!("  the first failed candidate: {why}");
        }
        if let Some(c) = self.conditions {
            crate::outln!(
                "  every candidate flown in {}, each on every seed; a profile is kept only where it beats the \
                 shipped gains in each",
                tune::conditions_text(c)
            );
        }
        if r.baseline.heldout.is_some() {
            crate::outln!(
                "  the front and the profiles flown again on held-out seeds in each condition (gust x{}): {:.1} s",
                tune::HELDOUT_GUST_FACTOR,
                r.heldout_s
            );
        }
        match r.hypervolume_random {
            Some(hr) => crate::outln!(
                "  hypervolume (objectives / the shipped gains', reference 1): {:.4}; uniform random search at the \
                 same budget: {hr:.4} ({:.1} s)",
                r.hypervolume,
                r.random_s
            ),
            None => crate::outln!(
                "  hypervolume (objectives / the shipped gains', reference 1): {:.4}",
                r.hypervolume
            ),
        }
        let mut head = format!("  {:<9}", "profile");
        for o in &r.objectives {
            head.push_str(&format!(" {:>16}", format!("{} ({})", o.name(), o.unit())));
        }
        crate::outln!("{head}");
        let row = |name: &str, sc: &tune::Scores| {
            let mut line = format!("  {name:<9}");
            for o in &r.objectives {
                line.push_str(&format!(" {:>16.6}", o.of(sc)));
            }
            line
        };
        crate::outln!("{}", row("shipped", &r.baseline.mean));
        for p in &r.profiles {
            crate::outln!("{}", row(p.name, &r.candidates[p.index].mean));
        }
        if r.profile("fast").is_none() {
            crate::outln!(
                "  no fast profile: {}",
                if r.objectives.contains(&tune::Objective::Arrival) {
                    "no front member keeps its overshoot under --overshoot-cap-m"
                } else {
                    "arrival time is not an objective of this tune (a trajectory's time is its mission's)"
                }
            );
        }
        for p in &r.profiles {
            if p.kept {
                crate::outln!("  {}.toml: {}; {}", p.name, p.claim, p.verdict);
            } else {
                crate::outln!(
                    "  {}: not written, not better than the shipped gains on what it claims ({}): {}",
                    p.name,
                    p.claim,
                    p.verdict
                );
            }
        }
    }
}

fn design_gains(args: &DesignArgs, out: Option<&Path>) -> Result<(), Failure> {
    let free_3d = [
        ("--kp2", args.kp2),
        ("--ky2", args.ky2),
        ("--kf2", args.kf2),
    ];
    if let Some((flag, _)) = free_3d.iter().find(|(_, v)| v.is_some())
        && !args.with_3d
        && args.law != Some(ControlLaw::FullState)
    {
        return Err(bad_input(format!(
            "{flag} is a free gain of the 3-D loops: it applies with --with-3d (or --law full-state); nothing written"
        )));
    }
    let (p, vehicle) = args.vehicle()?;
    let d = args.inputs(&p);
    if args.law == Some(ControlLaw::FullState) {
        return design_full_state(args, &p, &vehicle, &d, out);
    }
    let mut g = design::design(&p, &d).map_err(bad_input)?;
    let b = design::bounds(&p, &d);
    let mut three_d = String::new();
    if args.with_3d {
        let mission = args.mission.as_deref().map(Mission::load).transpose()?;
        let hd = args.heading_inputs(mission.as_ref());
        let h =
            crate::control::heading::design_heading(&p, &hd, d.theta_max_rad).map_err(bad_input)?;
        let hb = crate::control::heading::heading_bounds(&p, &hd, d.theta_max_rad);
        g = g.with_heading(Some(h));
        three_d = format!(
            "# 3-D loops: yaw model psidd = {} ({} u - psid) (control_yaw = {} rad/s), |psid|max = {} rad/s,\n\
             # Kp2 = {}, Ky2 = {}, Kf2 = {}; bounds: B_y = {}, B_phi = {}, B_psi = {}.\n",
            hd.yaw.a_per_s,
            hd.yaw.b_rad_s,
            hd.yaw.b_rad_s,
            hd.psid_max_rad_s,
            hd.kp2,
            hd.ky2,
            hd.kf2,
            hb.b_y,
            hb.b_phi,
            hb.b_psi
        );
    }
    // What is written is a gain set that flies: every gain finite and > 0 (a free gain of 1e308 makes an
    // infinite k4, one of 1e-320 a zero).
    g.validate().map_err(|(k, why)| {
        bad_input(format!(
            "the design gives {k}: {why}: expected free gains that give finite gains > 0; nothing written"
        ))
    })?;
    let text = format!(
        "# Gains of the section-3.4 design (pvtol-station gains design), for {vehicle}.\n\
         # Inputs: a = {}, theta_max = {} deg, |zddot_d|max = {} m/s^2, |xddot_d|max = {} m/s^2,\n\
         # |thetaddot_d|max = {} rad/s^2, Kz2 = {}, Kt2 = {}, Kx2 = {}.\n\
         # Bounds: B_z = {}, B_t = {}, B_x = {}.\n{three_d}{}",
        d.a,
        args.theta_max_deg,
        d.zddot_d_max,
        d.xddot_d_max,
        d.thetaddot_d_max,
        d.kz2,
        d.kt2,
        d.kx2,
        b.b_z,
        b.b_t,
        b.b_x,
        g.to_toml()
    );
    crate::outln!("{}", text.trim_end_matches('\n'));
    if let Some(path) = out {
        write_new(path, &text)?;
    }
    Ok(())
}

/// `gains design --law full-state`: every loop on its full-state bound (`control::full_state::design`).
fn design_full_state(
    args: &DesignArgs,
    p: &PhysicalParams,
    vehicle: &str,
    d: &DesignInputs,
    out: Option<&Path>,
) -> Result<(), Failure> {
    use crate::control::full_state::design as fs;
    let mission = args.mission.as_deref().map(Mission::load).transpose()?;
    // The law's own free gains where none is given: the translation's linear zones at 2 rad/s.
    let (mut d, mut hd) = fs::default_inputs(p, d, &args.heading_inputs(mission.as_ref()));
    d.kz2 = args.kz2.unwrap_or(d.kz2);
    d.kx2 = args.kx2.unwrap_or(d.kx2);
    hd.ky2 = args.ky2.unwrap_or(hd.ky2);
    let (d, hd) = (&d, hd);
    let g = fs::design(p, d, &hd).map_err(bad_input)?;
    let b = fs::bounds(p, d, &hd);
    let text = format!(
        "# Gains of the full-state law's design (pvtol-station gains design --law full-state), for {vehicle}.\n\
         # Inputs: a = {}, theta_max = {} deg, |zddot_d|max = {} m/s^2, |xddot_d|max = {} m/s^2,\n\
         # |yddot_d|max = {} m/s^2, |thetaddot_d|max = {} rad/s^2, Kz2 = {:.4}, Kt2 = {:.4}, Kx2 = {:.4},\n\
         # Ky2 = {:.4}, Kf2 = {:.4}, Kp2 = {:.4}; yaw model psidd = {} ({} u - psid), |psid|max = {} rad/s.\n\
         # Bounds: B_zu = {:.4}, B_zl = {:.4} (z takes the smaller), B_t = {:.4}, B_h = {:.4} (x and y each\n\
         # B_h / sqrt(2) less their reference acceleration), B_phi = {:.4}, B_psi = {:.4}.\n{}",
        d.a,
        args.theta_max_deg,
        d.zddot_d_max,
        d.xddot_d_max,
        hd.yddot_d_max,
        d.thetaddot_d_max,
        d.kz2,
        d.kt2,
        d.kx2,
        hd.ky2,
        hd.kf2,
        hd.kp2,
        hd.yaw.a_per_s,
        hd.yaw.b_rad_s,
        hd.psid_max_rad_s,
        b.b_z_thrust,
        b.b_z_lift,
        b.b_t,
        b.b_h,
        b.b_phi,
        b.b_psi,
        g.to_toml()
    );
    crate::outln!("{}", text.trim_end_matches('\n'));
    if let Some(path) = out {
        write_new(path, &text)?;
    }
    Ok(())
}

/// `gains check --law full-state` (or a file that says `law = "full-state"`): the full-state conditions on
/// the file's six loops (its 3-D loops, else the full-state design's for the vehicle and drone).
fn check_full_state(
    file: &Path,
    g: &Gains,
    args: &DesignArgs,
    p: &PhysicalParams,
    vehicle: &str,
    d: &DesignInputs,
) -> Result<(), Failure> {
    use crate::control::full_state::design as fs;
    let mission = args.mission.as_deref().map(Mission::load).transpose()?;
    let hd = args.heading_inputs(mission.as_ref());
    let from = if g.heading().is_some() {
        "the file's [y], [phi], [psi]"
    } else {
        "not in the file: the full-state design's"
    };
    let h = fs::heading_of(g, p, d, &hd).map_err(|why| {
        bad_input(format!(
            "{}: no [y], [phi], [psi] in the file, and the full-state design cannot give them: {why}",
            file.display()
        ))
    })?;
    let b = fs::bounds(p, d, &hd);
    crate::outln!(
        "full-state conditions for {}, {vehicle} (3-D loops: {from}; B_zu = {:.4}, B_zl = {:.4}, B_t = {:.4}, \
         B_h = {:.4}, B_phi = {:.4}, B_psi = {:.4}):",
        file.display(),
        b.b_z_thrust,
        b.b_z_lift,
        b.b_t,
        b.b_h,
        b.b_phi,
        b.b_psi
    );
    let conditions = fs::check(g, &h, p, d, &hd);
    for c in &conditions {
        crate::outln!("  {}", c.describe());
    }
    crate::outln!(
        "no supervisor, no switching: no dwell-time certificate to hold (the LaSalle argument, docs/controller.md)"
    );
    verdict(file, &conditions)
}

/// `all bounds hold`, or exit 1 naming each bound broken.
fn verdict(file: &Path, conditions: &[design::Condition]) -> Result<(), Failure> {
    let violated: Vec<_> = conditions
        .iter()
        .filter(|c| c.is_bound() && !c.holds())
        .map(|c| c.text)
        .collect();
    if violated.is_empty() {
        crate::outln!("all bounds hold");
        Ok(())
    } else {
        Err(Failure::new(
            ExitCode::Failed,
            format!(
                "{}: bound violated: {}",
                file.display(),
                violated.join(", ")
            ),
        ))
    }
}

fn check_gains(file: &Path, args: &DesignArgs) -> Result<(), Failure> {
    // The law asked for, else the file's own, else the switch; a file of the other law is refused at its line.
    let g = match args.law {
        Some(law) => Gains::load_for(file, law)?,
        None => Gains::load(file)?,
    };
    let law = args.law.or(g.law).unwrap_or_default();
    let (p, vehicle) = args.vehicle()?;
    let d = args.inputs(&p);
    d.validate().map_err(bad_input)?;
    if law == ControlLaw::FullState {
        return check_full_state(file, &g, args, &p, &vehicle, &d);
    }
    let conditions = design::check(&g, &p, &d);
    crate::outln!("section-3.4 conditions for {}, {vehicle}:", file.display());
    for c in &conditions {
        crate::outln!("  {}", c.describe());
    }
    let mission = args.mission.as_deref().map(Mission::load).transpose()?;
    // The file's 3-D gains, else those designed for this vehicle, tilt and the mission's `control_yaw`.
    let h = crate::control::heading::gains_for_flight(
        &g,
        &p,
        control_yaw_of(mission.as_ref()),
        d.theta_max_rad,
    );
    let conditions: Vec<design::Condition> = conditions
        .into_iter()
        .chain(print_3d_loops(
            &p,
            &d,
            mission.as_ref(),
            &h,
            g.heading().is_some(),
        ))
        .collect();
    print_certificate(&g, &h, mission.as_ref())?;
    verdict(file, &conditions)
}

/// The 3-D loops' section-3.4 conditions (yaw, cross-track, roll) for the drone's `control_yaw` (the
/// mission's `[drone]`, else the AR.Drone's default), printed; returned to be judged with the rest.
/// The `control_yaw` the 3-D loops are designed for: the mission's `[drone]`, else the AR.Drone's default.
fn control_yaw_of(mission: Option<&Mission>) -> f64 {
    mission.map_or(crate::params::DroneConfig::default().control_yaw, |m| {
        m.drone.control_yaw
    })
}

fn print_3d_loops(
    p: &PhysicalParams,
    d: &DesignInputs,
    mission: Option<&Mission>,
    h: &crate::control::HeadingGains,
    from_file: bool,
) -> Vec<design::Condition> {
    use crate::control::heading;
    let control_yaw = control_yaw_of(mission);
    let hd = heading::HeadingDesignInputs::for_control_yaw(control_yaw);
    let b = heading::heading_bounds(p, &hd, d.theta_max_rad);
    crate::outln!(
        "3-D loops ({}; yaw model psidd = {} ({} u - psid), control_yaw = {} rad/s, |psid|max = {} \
         rad/s; B_y = {:.4}, B_phi = {:.4}, B_psi = {:.4}):",
        if from_file {
            "the file's [y], [phi], [psi]"
        } else {
            "not in the file: designed for the drone at take-off"
        },
        hd.yaw.a_per_s,
        hd.yaw.b_rad_s,
        control_yaw,
        hd.psid_max_rad_s,
        b.b_y,
        b.b_phi,
        b.b_psi
    );
    let conditions = heading::check_heading(h, p, &hd, d.theta_max_rad);
    for c in &conditions {
        crate::outln!("  {}", c.describe());
    }
    conditions
}

/// The switching certificate of the gains: the decay rate lambda0 of their slowest loop in its linear zone,
/// the jump bound mu of a 3-D mission's supervisor (the same gains in ALIGN and TRANSLATE: 1) and of the
/// mission's gain profiles, and the average-dwell-time bound `ln(mu) / lambda0` against the dwell the mission
/// keeps.
fn print_certificate(
    g: &Gains,
    h: &crate::control::HeadingGains,
    mission: Option<&Mission>,
) -> Result<(), Failure> {
    use crate::control::certificate::{dwell_time_bound_s, lambda0, mu_between};
    let l0 = lambda0(g, h);
    crate::outln!(
        "switching certificate (multiple Lyapunov functions, average dwell time tau_a > ln(mu) / lambda0):"
    );
    crate::outln!(
        "  lambda0 = {l0:.4} 1/s (the slowest loop's 1 / lambda_max(P), A' P + P A = -I in its linear zone)"
    );
    crate::outln!(
        "  ALIGN <-> TRANSLATE: the same gains, mu = 1: no dwell needed (a flight reports the jumps it measured)"
    );
    let Some(m) = mission else {
        return Ok(());
    };
    let profiles = crate::runner::load_profiles(m).map_err(|e| bad_input(e.to_string()))?;
    // Each set with its own 3-D loops where its file sets them, else this file's (a profile switch changes
    // only what the profile's file sets).
    let mut sets: Vec<(String, Gains, crate::control::HeadingGains)> =
        vec![("these gains".into(), *g, *h)];
    sets.extend(
        m.profiles
            .iter()
            .map(|(n, _)| n.clone())
            .zip(profiles)
            .map(|(n, p)| (n, p, p.heading().unwrap_or(*h))),
    );
    for (i, (na, a, ha)) in sets.iter().enumerate() {
        for (nb, b, hb) in sets.iter().skip(i + 1) {
            let mu = mu_between((a, ha), (b, hb)).max(mu_between((b, hb), (a, ha)));
            let l = l0.min(lambda0(a, ha)).min(lambda0(b, hb));
            let tau = dwell_time_bound_s(mu, l);
            let verdict = if tau <= crate::mission::PROFILE_MIN_DWELL_S {
                "held by"
            } else {
                "NOT held by"
            };
            crate::outln!(
                "  profiles {na} <-> {nb}: mu = {mu:.4}, tau_a > {tau:.3} s: {verdict} the mission's {} s between \
                 switches",
                crate::mission::PROFILE_MIN_DWELL_S
            );
        }
    }
    Ok(())
}
