//! `fly`: a mission on the ideal model, the in-process emulated AR.Drone, or a drone over UDP; prints a
//! summary (or one JSON object).

use std::path::PathBuf;
use std::time::Duration;

use clap::Args;

use super::{DroneArgs, Failure, bad_input};
use crate::metrics::Summary;
use crate::mission::Mission;
use crate::runner::{self, FlyReport, IdealOptions, LinkOptions};
use crate::telemetry::{self, Targets};

/// Which vehicle `fly` flies without `--drone`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Model {
    /// The ideal PVTOL model of eqs. 1-3.
    Ideal,
    /// The emulated AR.Drone in this process, through the real codecs and link state machine, without sockets.
    Ardrone,
}

/// `fly` arguments.
#[derive(Debug, Args)]
pub struct FlyArgs {
    /// Mission TOML file, or the name of a built-in mission (`pvtol-station missions` lists them).
    pub mission: PathBuf,
    /// Gains TOML file (overrides the mission's).
    #[arg(long)]
    pub gains: Option<PathBuf>,
    /// Save the flight to this .rrd file (never overwritten).
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// Stream to a running Rerun viewer (default URL rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, num_args = 0..=1, default_missing_value = telemetry::DEFAULT_CONNECT_URL)]
    pub connect: Option<String>,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Vehicle to fly when no `--drone` is given.
    #[arg(long, value_enum, default_value_t = Model::Ideal)]
    pub model: Model,
    /// The control law, instead of the mission's `[control] law`: `switching` (turn, then the XZ law) or
    /// `full-state` (x, y, z and psi at once).
    #[arg(long, value_enum)]
    pub law: Option<crate::params::ControlLaw>,
    /// The full-state law's drag compensation, 1/s, instead of the mission's (0.58: the AR.Drone 2.0's
    /// identified drag).
    #[arg(long, value_name = "PER_S", value_parser = drag_per_s)]
    pub drag_compensation: Option<f64>,
    /// The drone to fly over UDP, if any.
    #[command(flatten)]
    pub link: DroneArgs,
    /// Ask for the full ~200 Hz navdata stream instead of the 15 Hz demo stream.
    #[arg(long)]
    pub full_navdata: bool,
    /// Seconds the drone has to reach flight after the take-off command (default 10).
    #[arg(long, value_parser = positive_seconds)]
    pub takeoff_timeout_s: Option<f64>,
    /// A drone profile: a `[drone]` table to set on the drone instead of the mission's.
    #[arg(long)]
    pub drone_config: Option<PathBuf>,
    /// A drone found in emergency on the ground is reset first (REF bit 8 until state bit 31 clears), then
    /// the pre-flight checks run again.
    #[arg(long)]
    pub reset_emergency: bool,
    /// A drone found in the air when the station connects flies the mission from its hover (through the
    /// usual smooth move into it); without this flag it is landed and the flight fails (exit 1).
    #[arg(long)]
    pub take_over: bool,
    /// `--model ardrone`: the seed of the simulated Wi-Fi's faults and of the emulator's noise (default 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// `--model ardrone`: the probability that a datagram is lost, each way (0 to 0.9; default 0).
    #[arg(long, value_parser = loss_fraction)]
    pub loss: Option<f64>,
    /// `--model ardrone`: the emulated drone's motors do not start (state bit 12), so it never takes off.
    #[arg(long)]
    pub motor_fault: bool,
    /// `--model ardrone`: a steady wind along +y (to the left of the take-off heading), m/s (-10 to 10).
    #[arg(long, value_name = "M_S", value_parser = wind_mps)]
    pub crosswind: Option<f64>,
    /// `--model ardrone`: the emulated yaw gyro's bias, deg/s (-20 to 20): with no yaw command the drone
    /// turns at minus this, and a seeded random walk rides on it.
    #[arg(long, value_name = "DEG_S", value_parser = yaw_drift)]
    pub yaw_drift: Option<f64>,
    /// `--model ardrone`: the air, by name: `calm` (the default) or `gusty` (a 0.3 m/s^2 gust), the
    /// conditions `gains tune` scores its candidates over.
    #[arg(long, value_parser = crate::sim::ardrone::Conditions::named)]
    pub conditions: Option<crate::sim::ardrone::Conditions>,
}

/// A wind speed, m/s, within +-10.
pub fn wind_mps(s: &str) -> Result<f64, String> {
    super::number_in(s, "a wind speed", "m/s", -10.0, 10.0)
}

/// A yaw-gyro bias, deg/s, within +-20.
pub fn yaw_drift(s: &str) -> Result<f64, String> {
    super::number_in(s, "a yaw drift", "deg/s", -20.0, 20.0)
}

fn drag_per_s(s: &str) -> Result<f64, String> {
    super::number_in(s, "a drag", "1/s", 0.0, 5.0)
}

fn loss_fraction(s: &str) -> Result<f64, String> {
    super::number_in(s, "a loss probability", "", 0.0, 0.9)
}

impl FlyArgs {
    /// `fly MISSION` with every other option at its default.
    pub fn new(mission: PathBuf) -> Self {
        Self {
            mission,
            gains: None,
            save: None,
            connect: None,
            json: false,
            model: Model::Ideal,
            law: None,
            drag_compensation: None,
            link: DroneArgs::default(),
            full_navdata: false,
            takeoff_timeout_s: None,
            drone_config: None,
            reset_emergency: false,
            take_over: false,
            seed: None,
            loss: None,
            motor_fault: false,
            crosswind: None,
            yaw_drift: None,
            conditions: None,
        }
    }
}

fn positive_seconds(s: &str) -> Result<f64, String> {
    let v = super::number_in(s, "a number of seconds", "s", 0.0, 3600.0)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err("expected a positive number of seconds up to 3600, got 0".into())
    }
}

/// A drone profile (`--drone-config`) loaded and cross-checked against the mission it will fly.
pub fn drone_profile_for(
    p: &std::path::Path,
    m: &Mission,
) -> Result<crate::params::DroneConfig, Failure> {
    let d = crate::mission::load_drone_profile(p)?;
    m.check_drone(&d).map_err(|(key, msg)| {
        bad_input(format!(
            "{}: [drone] {key}: {msg} (for the mission {})",
            p.display(),
            m.path.display()
        ))
    })?;
    Ok(d)
}

/// The flags given that do not apply to the vehicle chosen, each with the reason.
fn flags_that_do_not_apply(a: &FlyArgs) -> Vec<String> {
    let link = "it applies to a flight through the link (--model ardrone or --drone)";
    let emulator = "it applies to the emulated drone (--model ardrone), not to one over UDP";
    let mut out = Vec::new();
    let mut refuse = |given: bool, flag: &str, why: &str| {
        if given {
            out.push(format!("{flag}: {why}"));
        }
    };
    if let Some(flag) = a.link.ports_without_drone() {
        refuse(
            true,
            flag,
            "it applies to a drone over UDP (--drone); the emulated drone (--model ardrone) and the ideal model have no ports",
        );
    }
    if a.link.drone.is_none() && a.model == Model::Ideal {
        refuse(a.drone_config.is_some(), "--drone-config", link);
        refuse(a.full_navdata, "--full-navdata", link);
        refuse(a.takeoff_timeout_s.is_some(), "--takeoff-timeout-s", link);
        refuse(a.reset_emergency, "--reset-emergency", link);
        refuse(a.take_over, "--take-over", link);
        refuse(a.seed.is_some(), "--seed", link);
        refuse(a.loss.is_some(), "--loss", link);
        refuse(a.motor_fault, "--motor-fault", link);
        refuse(a.crosswind.is_some(), "--crosswind", link);
        refuse(a.yaw_drift.is_some(), "--yaw-drift", link);
        refuse(a.conditions.is_some(), "--conditions", link);
    }
    if a.link.drone.is_some() {
        refuse(
            a.model == Model::Ardrone,
            "--model ardrone",
            "--drone flies the drone at that address",
        );
        refuse(a.seed.is_some(), "--seed", emulator);
        refuse(a.loss.is_some(), "--loss", emulator);
        refuse(a.motor_fault, "--motor-fault", emulator);
        refuse(a.crosswind.is_some(), "--crosswind", emulator);
        refuse(a.yaw_drift.is_some(), "--yaw-drift", emulator);
        refuse(a.conditions.is_some(), "--conditions", emulator);
    }
    out
}

/// Flies the mission of `a` and prints its report; returns it.
pub fn run(a: &FlyArgs) -> Result<FlyReport, Failure> {
    match flown(a) {
        Ok(report) => {
            print(a.json, &report);
            Ok(report)
        }
        Err((error, report)) => {
            if let Some(r) = &report {
                print(a.json, r);
            }
            Err(error)
        }
    }
}

/// Flies as `a` says, printing nothing: the report, or the failure with the report of a flight that failed.
pub fn flown(a: &FlyArgs) -> Result<FlyReport, (Failure, Option<Box<FlyReport>>)> {
    let fail = |f: Failure| (f, None);
    if let Some(why) = flags_that_do_not_apply(a).first() {
        return Err(fail(bad_input(format!("{why}; not flown"))));
    }
    let mut m = Mission::load(&a.mission).map_err(|e| fail(e.into()))?;
    if let Some(law) = a.law {
        m.control.law = law;
    }
    if let Some(kv) = a.drag_compensation {
        m.control.drag_compensation_per_s = kv;
    }
    flown_mission(a, m)
}

fn flown_mission(a: &FlyArgs, m: Mission) -> Result<FlyReport, (Failure, Option<Box<FlyReport>>)> {
    let fail = |f: Failure| (f, None);
    let gains = runner::resolve_gains(&m, a.gains.as_deref()).map_err(|e| fail(e.into()))?;
    // A gain set that breaks a bound is legal to fly but must be flagged (section 3.4; profiles, which
    // the README calls certified, are refused instead).
    if let Err(why) = crate::control::heading::certify_for_mission(&gains, &m) {
        crate::errln!(
            "warning: the gains ({}) are not certified for this mission's vehicle: {why}; flown as asked",
            runner::gains_source(&m, a.gains.as_deref())
        );
    }
    let targets = Targets {
        save: a.save.clone(),
        connect: a.connect.clone(),
    };
    let recording = targets.save.is_some() || targets.connect.is_some();
    if a.link.drone.is_none() {
        // Over UDP, Ctrl-C lands the drone (the link listens itself); here it stops the simulated flight.
        runner::stop_on_ctrl_c();
    }
    let targets = recording.then_some(&targets);
    let through_link = a.link.drone.is_some() || a.model == Model::Ardrone;
    if through_link {
        use crate::params::PowerParams;
        // What a full battery gives in hover: the drone's own failsafe lands it at the end of it.
        let endurance_s = PowerParams::BATTERY_WH / PowerParams::HOVER_W * 3600.0;
        if m.duration_s() > endurance_s {
            crate::errln!(
                "warning: the mission lasts {} s; a full battery lasts about {} s in hover ({} Wh at {} W), so \
                 the drone's battery failsafe will land it before the end",
                crate::text::number(m.duration_s()),
                endurance_s.round(),
                PowerParams::BATTERY_WH,
                PowerParams::HOVER_W
            );
        }
    }
    let result = if through_link {
        let mut opts = LinkOptions {
            drone: a.link.address(),
            video_port: a.link.video_port(),
            link_seed: a.seed.unwrap_or(1),
            gains_source: Some(runner::gains_source(&m, a.gains.as_deref())),
            ..Default::default()
        };
        opts.faults.loss = a.loss.unwrap_or(0.0);
        opts.emulator.seed = a.seed.unwrap_or(1);
        opts.emulator.motor_fault = a.motor_fault;
        opts.emulator.crosswind_mps = a.crosswind.unwrap_or(0.0);
        opts.emulator.yaw_drift_deg_s = a.yaw_drift.unwrap_or(0.0);
        opts.emulator.gust_mps2 = a
            .conditions
            .unwrap_or(crate::sim::ardrone::Conditions::CALM)
            .gust_mps2;
        opts.flight.link.full_navdata = a.full_navdata;
        opts.flight.takeoff_timeout = Duration::from_secs_f64(a.takeoff_timeout_s.unwrap_or(10.0));
        opts.flight.reset_emergency = a.reset_emergency;
        opts.flight.take_over = a.take_over;
        if let Some(p) = &a.drone_config {
            opts.flight.drone = Some(drone_profile_for(p, &m).map_err(fail)?);
        }
        runner::fly_link(&m, gains, &opts, targets).map_err(|f| (f.error, f.report))
    } else {
        let source = runner::gains_source(&m, a.gains.as_deref());
        runner::fly_ideal(
            &m,
            gains,
            &IdealOptions::from_source(&source),
            targets,
            &mut (),
        )
        .map_err(|e| (e, None))
    };
    result.map_err(|(e, r)| (e.into(), r.map(Box::new)))
}

fn print(json: bool, r: &FlyReport) {
    if json {
        match serde_json::to_string(r) {
            Ok(line) => crate::outln!("{line}"),
            Err(e) => crate::errln!("error: the report cannot be written as JSON: {e}"),
        }
    } else {
        print_report(r);
    }
}

/// Prints a summary as the terminal shows it (a metric without ticks to compute it from as `n/a`).
pub fn print_summary(s: &Summary) {
    crate::outln!("  ticks                         {}", s.ticks);
    if s.ticks == 0 {
        crate::outln!("  metrics                       n/a: no control tick was flown");
        return;
    }
    crate::outln!("  mission time                  {:.3} s", s.mission_time_s);
    if s.rms_position_error_m.is_nan() {
        crate::outln!(
            "  position error (t >= {:.1} s)  n/a: the flight ends at {:.3} s, before the settle time",
            s.settle_time_s,
            s.mission_time_s
        );
    } else {
        crate::outln!(
            "  RMS position error (t >= {:.1} s) {:.6} m",
            s.settle_time_s,
            s.rms_position_error_m
        );
        crate::outln!(
            "  max position error (t >= {:.1} s) {:.6} m",
            s.settle_time_s,
            s.max_position_error_m
        );
    }
    crate::outln!(
        "  RMS / max position error (all) {:.6} / {:.6} m",
        s.rms_position_error_all_m,
        s.max_position_error_all_m
    );
    crate::outln!(
        "  final position error          {:.6} m",
        s.final_position_error_m
    );
    crate::outln!(
        "  max |theta|                   {:.3} deg",
        s.max_abs_theta_deg
    );
    crate::outln!("  max u                         {:.4} N", s.max_u_n);
    crate::outln!(
        "  ticks with a bound active     {:.2} % (thrust {:.2} %, pitch {:.2} %)",
        100.0 * s.saturation_fraction,
        100.0 * s.thrust_saturation_fraction,
        100.0 * s.pitch_saturation_fraction
    );
    crate::outln!(
        "  thrust impulse (int u dt)     {:.3} N s",
        s.thrust_impulse_ns
    );
    crate::outln!(
        "  energy (power model)          {:.4} Wh over {:.1} s: mean {:.1} W, peak {:.1} W",
        s.energy_wh,
        s.mission_time_s,
        s.mean_power_w,
        s.peak_power_w
    );
}

fn print_report(r: &FlyReport) {
    crate::outln!("mission: {}", crate::text::clip(&r.mission));
    for e in &r.events {
        if e.t_s.is_finite() {
            crate::outln!("  event {:8.3} s {} {}", e.t_s, e.level, e.text);
        } else {
            // Before the mission clock: the link's time.
            crate::outln!("  event  link {:.3} s {} {}", e.link_s, e.level, e.text);
        }
    }
    print_summary(&r.summary);
    if let Some(t) = &r.truth {
        crate::outln!("  true pose (emulator):");
        print_summary(t);
    }
    crate::outln!("  wall time                     {:.3} s", r.wall_time_s);
    if let Some(p) = &r.recording {
        crate::outln!("  recording                     {}", p.display());
    }
    if let Some(e) = &r.error {
        crate::outln!("  failed                        {e}");
    }
}
