//! `replay`: a recorded flight's navdata (a CSV log) through the station's own link and estimator, open
//! loop, as the drone sent it, at the demo or the full rate, with losses, in process or over real UDP; the
//! estimate held against the log's truth where it has one, and what the log shows of navdata's signs and
//! scales and of the vehicle beside the emulator's model.

use std::path::PathBuf;

use serde::Serialize;

use super::{Failure, bad_input, number_in};
use crate::metrics::estimate::{self, EstimateReport, LogFacts};
use crate::metrics::identify::{self, Identified};
use crate::sim::ardrone::EmulatorConfig;
use crate::sim::replay::log::{Columns, FlightLog};
use crate::sim::replay::{self, Replay, ReplayOptions};
use crate::text::number;

/// Arguments of `replay`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReplayArgs {
    /// The log: a CSV file with a header, a row per navdata sample in the drone's conventions (t_s,
    /// nav_altitude_m, nav_vx_mps, nav_vy_mps, nav_roll_deg, nav_pitch_deg, nav_yaw_deg) and, where the
    /// flight was motion-captured, the truth (mocap_x_m, mocap_y_m, mocap_z_m, mocap_yaw_deg; z up, yaw
    /// counter-clockwise).
    pub log: PathBuf,
    /// Send every sample, as the full ~200 Hz stream, rather than the 15 Hz demo stream.
    #[arg(long)]
    pub full: bool,
    /// Lose this fraction of the packets (0 to 0.9), seeded by --seed.
    #[arg(long, default_value = "0", value_parser = loss)]
    pub loss: f64,
    /// Seed of the losses.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Send the packets over real UDP sockets on loopback (in real time, or --speed times faster).
    #[arg(long)]
    pub udp: bool,
    /// With --udp: replay this many times faster than flown (0.1 to 50).
    #[arg(long, value_parser = speed)]
    pub speed: Option<f64>,
    /// Read a value from another column: ROLE=NAME (roles: time, altitude, vx, vy, vz, roll, pitch, yaw,
    /// truth_x, truth_y, truth_z, truth_yaw, truth_roll, truth_pitch). Repeatable.
    #[arg(long = "column", value_name = "ROLE=NAME")]
    pub columns: Vec<String>,
    /// Also identify the vehicle from the log's truth, beside the emulator's model and tum_ardrone's.
    #[arg(long)]
    pub identify: bool,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// Fail (exit 1) when the estimate's horizontal RMS error is above this, m.
    #[arg(long, value_parser = metres)]
    pub max_rms_m: Option<f64>,
}

fn loss(s: &str) -> Result<f64, String> {
    number_in(s, "a fraction of packets lost", "", 0.0, 0.9)
}

fn speed(s: &str) -> Result<f64, String> {
    number_in(s, "a speed-up", "times", 0.1, 50.0)
}

fn metres(s: &str) -> Result<f64, String> {
    number_in(s, "an error bound", "m", 0.0, 1000.0)
}

/// What `replay --json` prints.
#[derive(Debug, Serialize)]
struct Output<'a> {
    log: String,
    duration_s: f64,
    samples: usize,
    full: bool,
    loss: f64,
    seed: u64,
    udp: bool,
    speed: f64,
    heading_jumps: &'a [(f64, f64, f64)],
    estimate: Option<EstimateReport>,
    facts: Option<LogFacts>,
    identified: Option<Identified>,
    final_estimate_m: (f64, f64, f64),
}

/// Runs `replay`.
pub fn run(a: &ReplayArgs) -> Result<(), Failure> {
    if a.speed.is_some() && !a.udp {
        return Err(bad_input(
            "--speed applies to a replay over UDP (--udp); in process the replay runs in the log's time",
        ));
    }
    let mut columns = Columns::default();
    for c in &a.columns {
        let Some((role, name)) = c.split_once('=') else {
            return Err(bad_input(format!(
                "--column {}: expected ROLE=NAME",
                crate::text::clip(c)
            )));
        };
        columns
            .set(role.trim(), name.trim())
            .map_err(|e| bad_input(format!("--column: {e}")))?;
    }
    let log = FlightLog::read(&a.log, &columns)?;
    if a.max_rms_m.is_some() && !log.has_truth() {
        return Err(bad_input(format!(
            "{}: --max-rms-m needs a log with truth",
            crate::text::clip(&a.log.display().to_string())
        )));
    }
    let opts = ReplayOptions {
        full: a.full,
        loss: a.loss,
        seed: a.seed,
    };
    let speed = a.speed.unwrap_or(1.0);
    let result = if a.udp {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| Failure::new(super::ExitCode::System, format!("tokio: {e}")))?;
        rt.block_on(replay::udp::replay_udp(&log, &opts, speed))
            .map_err(|e| Failure::new(super::ExitCode::System, format!("UDP replay: {e}")))?
    } else {
        replay::replay_in_process(&log, &opts)
    };
    let report = estimate::compare(&log, &result);
    let facts = estimate::log_facts(&log);
    let identified = if a.identify {
        Some(identify::identify(&log).ok_or_else(|| {
            bad_input(format!(
                "{}: --identify needs a log with truth and an airborne part",
                a.log.display()
            ))
        })?)
    } else {
        None
    };
    let last = result.track.last().copied().unwrap_or_default();
    if a.json {
        let out = Output {
            log: a.log.display().to_string(),
            duration_s: log.duration_s(),
            samples: log.samples.len(),
            full: a.full,
            loss: a.loss,
            seed: a.seed,
            udp: a.udp,
            speed,
            heading_jumps: &result.heading_jumps,
            estimate: report,
            facts,
            identified,
            final_estimate_m: (last.x, last.y, last.z),
        };
        let text = serde_json::to_string_pretty(&out)
            .map_err(|e| Failure::new(super::ExitCode::System, e.to_string()))?;
        crate::outln!("{text}");
    } else {
        print_text(a, &log, &result, report, facts, identified);
    }
    if let (Some(bound), Some(r)) = (a.max_rms_m, report)
        && (r.horizontal_rms_m.is_nan() || r.horizontal_rms_m > bound)
    {
        return Err(Failure::new(
            super::ExitCode::Failed,
            format!(
                "the estimate's horizontal RMS error {} m is over --max-rms-m {} m",
                number(r.horizontal_rms_m),
                number(bound)
            ),
        ));
    }
    Ok(())
}

fn print_text(
    a: &ReplayArgs,
    log: &FlightLog,
    r: &Replay,
    report: Option<EstimateReport>,
    facts: Option<LogFacts>,
    identified: Option<Identified>,
) {
    crate::outln!(
        "replay of {}: {} s, {} samples, {}",
        crate::text::clip(&a.log.display().to_string()),
        number(log.duration_s()),
        log.samples.len(),
        if log.has_truth() {
            "with truth"
        } else {
            "no truth"
        }
    );
    crate::outln!(
        "  link: {}, loss {} % (seed {}), {}",
        if a.full {
            "full stream (every sample)"
        } else {
            "demo stream, 15 Hz"
        },
        number(a.loss * 100.0),
        a.seed,
        if a.udp {
            format!("over UDP at {}x", number(a.speed.unwrap_or(1.0)))
        } else {
            "in process".to_owned()
        }
    );
    crate::outln!(
        "  packets: {} sent, {} arrived, {} dropped by the link, {} taken by the estimate",
        r.sent,
        r.arrived,
        number(r.dropped as f64),
        r.track.len()
    );
    for (t, from, to) in &r.heading_jumps {
        crate::outln!(
            "  heading jump confirmed at {} s: {} -> {} deg (the drone's reference moved; the estimate's heading carries on)",
            number(*t),
            number(*from),
            number(*to)
        );
    }
    match report {
        Some(e) => {
            crate::outln!("the estimate against the truth:");
            crate::outln!(
                "  horizontal: RMS {} m, max {} m, final {} m",
                number(e.horizontal_rms_m),
                number(e.horizontal_max_m),
                number(e.horizontal_final_m)
            );
            crate::outln!(
                "  heading: RMS {} deg, max {} deg, final {} deg",
                number(e.heading_rms_deg),
                number(e.heading_max_deg),
                number(e.heading_final_deg)
            );
            crate::outln!("  altitude (airborne): RMS {} m", number(e.altitude_rms_m));
            crate::outln!(
                "  lag behind the truth: velocity {} ms, altitude {} ms",
                number(e.velocity_lag_s * 1e3),
                number(e.altitude_lag_s * 1e3)
            );
        }
        None => {
            let p = r.track.last().copied().unwrap_or_default();
            crate::outln!(
                "the estimate at the end (no truth to hold it against): x {} m, y {} m, z {} m",
                number(p.x),
                number(p.y),
                number(p.z)
            );
        }
    }
    if let Some(f) = facts {
        crate::outln!("navdata against the truth:");
        crate::outln!(
            "  yaw rate against the truth's clockwise rate: r = {} ({})",
            number(f.yaw_rate_r_clockwise),
            if f.yaw_rate_r_clockwise > 0.5 {
                "navdata counts yaw clockwise, as the station reads it"
            } else if f.yaw_rate_r_clockwise < -0.5 {
                "navdata counts yaw counter-clockwise here: not as the station reads it"
            } else {
                "too little turning to tell"
            }
        );
        crate::outln!(
            "  body velocity against the truth's: forward gain {}, right gain {} (r = {})",
            number(f.vx_gain),
            number(f.vy_gain),
            number(f.vy_r)
        );
    }
    if let Some(i) = identified {
        print_identified(&i);
    }
}

fn print_identified(i: &Identified) {
    let e = EmulatorConfig::default();
    let g = e.params.gravity_mps2;
    crate::outln!("the vehicle, as the emulator models it (emulator | tum_ardrone | this flight):");
    let row = |what: &str, emu: String, tum: &str, flight: f64| {
        crate::outln!("  {what:<38} {emu:>8} | {tum:>8} | {:>8}", number(flight))
    };
    row(
        "tilt to acceleration c1 c2, m/s^2",
        number(g),
        "10.32",
        i.tilt_accel_mps2,
    );
    row("drag c1, 1/s", number(e.drag_per_s), "0.58", i.drag_per_s);
    crate::outln!(
        "  {:<38} (fit R^2 {}, tilt against velocity r = {}){}",
        "",
        number(i.fit_r2),
        number(i.tilt_velocity_r),
        if i.drag_per_s <= 0.0 {
            "\n  a drag <= 0 is no drag: a force the model leaves out (a wind) moved the drone; \
             the emulator keeps tum_ardrone's"
        } else {
            ""
        }
    );
    row(
        "take-off climb, m/s",
        number(crate::sim::ardrone::TAKEOFF_CLIMB_MPS),
        "-",
        i.takeoff_climb_mps,
    );
    row(
        "take-off altitude, m",
        number(e.takeoff_altitude_m),
        "-",
        i.takeoff_altitude_m,
    );
    row(
        "sonar: bias against the truth, m",
        "0".into(),
        "-",
        i.sonar_bias_m,
    );
    row(
        "sonar noise, m",
        number(e.sonar_noise_m),
        "-",
        i.sonar_noise_m,
    );
    row(
        "attitude noise, deg",
        number(e.attitude_noise_rad.to_degrees()),
        "-",
        i.attitude_noise_deg,
    );
    row(
        "body velocity noise, m/s",
        number(e.velocity_noise_mps),
        "-",
        i.velocity_noise_mps,
    );
}
