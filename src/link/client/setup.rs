//! The drone's configuration set by the link: each key with the CONFIG + ACK handshake, then the
//! configuration channel (TCP, `AT*CTRL=4`) read back and compared ([`Setup`] is where it stands).

use std::time::Duration;

use super::{LinkClient, LinkEvent};
use crate::link::at::AtCommand;
use crate::link::config::{self, ConfigError, ConfigKey};
use crate::link::navdata::{Navdata, StateBit};
use crate::params::DroneConfig;

/// Where the setting of the drone's configuration is.
#[derive(Debug, Clone, PartialEq)]
pub enum Setup {
    /// Nothing to set ([`LinkConfig::drone`] is `None`).
    Off,
    /// Waiting for navdata in the right mode.
    Waiting,
    /// Sending one setting: its key and value, whether the drone has acknowledged it (then the CTRL 5 that
    /// clears the acknowledgement is sent), and when it was first sent.
    Sending {
        /// The key.
        key: ConfigKey,
        /// The value.
        value: String,
        /// Acknowledged (state bit 6 seen).
        acked: bool,
        /// First sent.
        since: Duration,
    },
    /// Every setting acknowledged: the configuration channel (TCP 5559) is wanted; `asked` once the driver
    /// was told.
    WantDump {
        /// The driver was told.
        asked: bool,
        /// Since.
        since: Duration,
    },
    /// The channel is open: `AT*CTRL=4` sent (and repeated), the dump awaited.
    Reading {
        /// Since the channel opened.
        since: Duration,
    },
    /// Confirmed by the drone's dump.
    Done(DroneConfig),
    /// Failed.
    Failed(ConfigError),
}

impl LinkClient {
    /// The drone's configuration port, for messages (the driver that opens the channel knows it).
    pub fn set_config_port(&mut self, port: u16) {
        self.cfg.config_port = port;
    }

    /// Where the setting of the drone's configuration is.
    pub fn setup(&self) -> &Setup {
        &self.setup
    }

    /// Whether the driver should open the configuration channel (TCP 5559) now: true once, when every
    /// setting has been acknowledged. The driver then calls [`Self::config_channel_open`] (or
    /// [`Self::config_channel_failed`]), and hands what the drone writes to [`Self::handle_config_dump`].
    pub fn wants_config_channel(&mut self) -> bool {
        match &mut self.setup {
            Setup::WantDump { asked, .. } if !*asked => {
                *asked = true;
                true
            }
            _ => false,
        }
    }

    /// The configuration channel is open: `AT*CTRL=4` asks the drone for its dump.
    pub fn config_channel_open(&mut self, now: Duration) {
        self.now_seen = self.now_seen.max(now);
        if matches!(self.setup, Setup::WantDump { .. }) {
            self.setup = Setup::Reading { since: now };
            self.queued.push(AtCommand::Ctrl { mode: 4, arg: 0 });
            self.last_setup_send = Some(now);
        }
    }

    /// The configuration channel could not be opened or read.
    pub fn config_channel_failed(&mut self, now: Duration, port: u16, reason: String) {
        self.now_seen = self.now_seen.max(now);
        if matches!(self.setup, Setup::WantDump { .. } | Setup::Reading { .. }) {
            self.setup_failed(ConfigError::Unreadable { port, reason });
        }
    }

    /// The drone's configuration dump (the text it wrote on the channel): compared with what was sent.
    pub fn handle_config_dump(&mut self, now: Duration, text: &str) {
        self.now_seen = self.now_seen.max(now);
        let (Setup::Reading { .. } | Setup::WantDump { .. }, Some(sent)) =
            (&self.setup, self.cfg.drone)
        else {
            return;
        };
        match config::verify(&sent, &config::parse_dump(text)) {
            Ok(c) => {
                self.setup = Setup::Done(c);
                self.events.push_back(LinkEvent::Configured(c));
            }
            Err(e) => self.setup_failed(e),
        }
    }

    pub(super) fn setup_failed(&mut self, e: ConfigError) {
        self.setup = Setup::Failed(e.clone());
        self.events.push_back(LinkEvent::ConfigFailed(e));
    }

    /// The next setting, or the read-back once every one is acknowledged.
    pub(super) fn next_setting(&mut self, now: Duration) {
        match self.setup_queue.pop_front() {
            Some((key, value)) => {
                self.queued.push(AtCommand::Config {
                    key: key.drone_key().into(),
                    value: value.clone(),
                });
                self.setup = Setup::Sending {
                    key,
                    value,
                    acked: false,
                    since: now,
                };
                self.last_setup_send = Some(now);
            }
            None => {
                self.setup = Setup::WantDump {
                    asked: false,
                    since: now,
                }
            }
        }
    }

    /// The handshake of the setting in flight: ACK seen -> CTRL 5; ACK cleared -> the next setting.
    pub(super) fn advance_setup(&mut self, now: Duration, nd: &Navdata) {
        let ack = nd.state.get(StateBit::CommandAck);
        match &mut self.setup {
            Setup::Sending { acked, .. } if !*acked && ack => {
                *acked = true;
                self.queued.push(AtCommand::Ctrl { mode: 5, arg: 0 });
                self.last_setup_send = Some(now);
            }
            Setup::Sending { acked: true, .. } if !ack => self.next_setting(now),
            _ => {}
        }
    }

    /// Repeats what the drone has not answered yet, and gives up after [`LinkConfig::setup_timeout`].
    pub(super) fn setup_timeout(&mut self, now: Duration) {
        let due = self
            .last_setup_send
            .is_none_or(|t| now.saturating_sub(t) >= self.cfg.retry_period);
        let limit = self.cfg.setup_timeout;
        match self.setup.clone() {
            Setup::Sending {
                key, value, since, ..
            } if now.saturating_sub(since) > limit => self.setup_failed(ConfigError::NoAck {
                key,
                value,
                within_s: limit.as_secs_f64(),
            }),
            Setup::Sending {
                key, value, acked, ..
            } if due => {
                self.queued.push(if acked {
                    AtCommand::Ctrl { mode: 5, arg: 0 }
                } else {
                    AtCommand::Config {
                        key: key.drone_key().into(),
                        value,
                    }
                });
                self.last_setup_send = Some(now);
            }
            Setup::WantDump { since, .. } | Setup::Reading { since }
                if now.saturating_sub(since) > limit =>
            {
                self.setup_failed(ConfigError::Unreadable {
                    port: self.cfg.config_port,
                    reason: format!(
                        "no configuration arrived within {} s of AT*CTRL=4",
                        limit.as_secs_f64()
                    ),
                })
            }
            Setup::Reading { .. }
                if now.saturating_sub(self.last_setup_send.unwrap_or(now)) >= Self::DUMP_REPEAT =>
            {
                self.queued.push(AtCommand::Ctrl { mode: 4, arg: 0 });
                self.last_setup_send = Some(now);
            }
            _ => {}
        }
    }

    /// How often `AT*CTRL=4` is repeated while the configuration dump is awaited.
    pub(super) const DUMP_REPEAT: Duration = Duration::from_millis(500);

    /// The setup's next deadline.
    pub(super) fn setup_deadline(&self) -> Option<Duration> {
        let last = self.last_setup_send.unwrap_or(self.now_seen);
        let limit = self.cfg.setup_timeout;
        match &self.setup {
            Setup::Sending { since, .. } => {
                Some((last + self.cfg.retry_period).min(*since + limit))
            }
            Setup::WantDump { since, .. } => Some(*since + limit),
            Setup::Reading { since } => Some((last + Self::DUMP_REPEAT).min(*since + limit)),
            _ => None,
        }
    }
}
