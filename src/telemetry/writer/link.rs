//! What a flight through the link adds to its recording: the navdata packets outside the mission's ticks,
//! the commands sent (PCMD values, and every other AT command as text when it changes) and the operator's
//! manual inputs.

use super::Telemetry;
use crate::link::at::{self, AtCommand};
use crate::link::client::{Dest, Transmit};
use crate::telemetry::columns::{ScalarColumns, Stamp};
use crate::telemetry::schema::{self, Entity};

/// What a navdata packet outside the mission's ticks records, in the order [`Telemetry::sample`] gives it.
pub const SAMPLE_ENTITIES: [Entity; 14] = [
    schema::POSE_X,
    schema::POSE_Z,
    schema::POSE_THETA,
    schema::NAVDATA_BATTERY,
    schema::NAVDATA_ALTITUDE,
    schema::NAVDATA_STATE,
    schema::NAVDATA_CTRL_STATE,
    schema::LINK_RATE_HZ,
    schema::LINK_LOSS,
    schema::LINK_AGE_MS,
    schema::LINK_DROPPED,
    schema::UNCONTROLLED_Y,
    schema::UNCONTROLLED_PHI,
    schema::UNCONTROLLED_PSI,
];

/// The PCMD values of every PCMD sent.
pub const COMMAND_ENTITIES: [Entity; 5] = [
    schema::COMMANDS_FLAG,
    schema::COMMANDS_ROLL,
    schema::COMMANDS_PITCH,
    schema::COMMANDS_GAZ,
    schema::COMMANDS_YAW,
];

impl Telemetry {
    /// A navdata packet outside the mission's ticks, at `stamp` (its timeline: the link's, or the window's
    /// session clock on `time`).
    pub fn sample(&mut self, time_ns: Option<i64>, s: &crate::link::flight::LinkSample) {
        let values = [
            s.pose.0,
            s.pose.1,
            s.pose.2,
            s.battery_percent,
            s.altitude_m,
            s.state_bits as f64,
            s.ctrl_state,
            s.health.rate_hz,
            s.health.loss,
            // Infinite before the first packet: recorded as NaN, which a plot leaves out.
            if s.health.age_ms.is_finite() {
                s.health.age_ms
            } else {
                f64::NAN
            },
            s.health.dropped as f64,
            s.uncontrolled.y,
            s.uncontrolled.phi,
            s.uncontrolled.psi,
        ];
        let link_ns = s.at.as_nanos() as i64;
        self.switch_stream(
            schema::PACKETS,
            match time_ns {
                Some(t) => Stamp::time(t),
                None => Stamp {
                    time_ns: None,
                    link_ns: Some(link_ns),
                },
            },
        );
        match time_ns {
            // The window: on its session clock (`time`) only, and without the pose: on `time`, `pose/*` is the
            // control ticks' (what `check` recomputes the metrics from).
            Some(t) => {
                if self.samples.timeline.is_some() {
                    self.flush_columns();
                    self.samples = ScalarColumns::new(SAMPLE_ENTITIES[3..].iter().map(|e| e.path))
                        .into_stream(schema::PACKETS);
                }
                self.samples.push(t, values[3..].iter().copied());
            }
            None => self.samples.push(link_ns, values),
        }
        if self.samples.len() >= 200 {
            let r = self.samples.flush(&self.rec);
            self.note(r);
            let r = self.rec.flush_async();
            self.note(r);
        }
    }

    /// A datagram sent at `stamp`: each PCMD's values (`commands/*`), and every other AT command as text
    /// (`commands/at`) when it differs from the last one of its kind (REF, CONFIG, CTRL, FTRIM, COMWDG, the
    /// PCMD's mode). `stamp` is the link's time (`time_ns` None) or the window's session clock.
    pub fn sent(&mut self, time_ns: Option<i64>, now: std::time::Duration, t: &Transmit) {
        let at_ns = time_ns.unwrap_or(now.as_nanos() as i64);
        let stamp = match time_ns {
            Some(t) => Stamp::time(t),
            None => Stamp::link(now),
        };
        let mut texts = Vec::new();
        match t.dest {
            Dest::Navdata => {
                if !self.last_command.contains_key("navdata") {
                    self.last_command.insert("navdata", String::new());
                    texts.push(format!(
                        "navdata port <- {:?} (wake-up)",
                        t.payload.as_slice()
                    ));
                }
            }
            Dest::At => {
                for cmd in &t.commands {
                    let pcmd = match cmd {
                        AtCommand::Pcmd(p) => Some(*p),
                        AtCommand::PcmdMag { pcmd, .. } => Some(*pcmd),
                        _ => None,
                    };
                    let text = at::command_text(cmd);
                    if let Some(p) = pcmd {
                        if self.commands.timeline.is_none() != time_ns.is_some() {
                            self.flush_columns();
                            self.commands = match time_ns {
                                Some(_) => ScalarColumns::new(COMMAND_ENTITIES.map(|e| e.path)),
                                None => ScalarColumns::on(
                                    schema::LINK_TIMELINE,
                                    COMMAND_ENTITIES.map(|e| e.path),
                                ),
                            }
                            .into_stream(schema::COMMANDS);
                        }
                        self.commands.push(
                            at_ns,
                            [
                                p.flag as f64,
                                p.roll as f64,
                                p.pitch as f64,
                                p.gaz as f64,
                                p.yaw as f64,
                            ],
                        );
                    }
                    let kind = cmd.name();
                    if self.last_command.get(kind) != Some(&text) {
                        self.last_command.insert(kind, text.clone());
                        texts.push(text);
                    }
                }
            }
        }
        for text in texts {
            // Each its own row, a nanosecond apart, as events are (a query returns one row per time).
            let key = stamp.link_ns.or(stamp.time_ns).unwrap_or(0);
            let bumped = self.last_command_ns.map_or(key, |last| key.max(last + 1));
            self.last_command_ns = Some(bumped);
            let shift = bumped - key;
            let stamp = Stamp {
                time_ns: stamp.time_ns.map(|t| t + shift),
                link_ns: stamp.link_ns.map(|t| t + shift),
            };
            self.set_stamp(stamp);
            let r = self.rec.log(
                schema::COMMANDS_AT,
                &rerun::TextLog::new(text).with_level("DEBUG"),
            );
            self.note(r);
        }
        if self.commands.len() >= 200 {
            let r = self.commands.flush(&self.rec);
            self.note(r);
        }
    }

    /// Manual control at `stamp`: the mode (`control/mode`) and the operator's command as the PCMD values
    /// sent (`inputs/*`), recorded as they change.
    pub fn manual(&mut self, stamp: Stamp, manual: bool, input: [f64; 4]) {
        self.flush_columns();
        self.set_stamp(stamp);
        let r = self.rec.log(
            schema::CONTROL_MODE.path,
            &rerun::Scalars::single(if manual { 1.0 } else { 0.0 }),
        );
        self.note(r);
        for (entity, v) in [
            schema::INPUTS_ROLL,
            schema::INPUTS_PITCH,
            schema::INPUTS_VZ,
            schema::INPUTS_YAW_RATE,
        ]
        .iter()
        .zip(input)
        {
            let r = self.rec.log(entity.path, &rerun::Scalars::single(v));
            self.note(r);
        }
    }
}
