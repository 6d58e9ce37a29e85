//! The drone's configuration set by the link: each key with the CONFIG + ACK handshake, then the
//! configuration channel (TCP, `AT*CTRL=4`) read back and compared ([`Setup`] is where it stands).

use std::time::Duration;

use super::{LinkClient, LinkEvent};
use crate::link::at::AtCommand;
use crate::link::config::{self, ConfigError, ConfigKey, DumpRead};
use crate::link::navdata::{Navdata, StateBit};
use crate::params::{DroneConfig, Pairing};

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
    /// The channel is open: `AT*CTRL=4` sent (and repeated until bytes arrive), the dump awaited.
    Reading {
        /// Since the channel opened.
        since: Duration,
        /// What has arrived so far: (bytes, lines).
        arrived: Option<(usize, usize)>,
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

    /// This station's MAC address on its interface to the drone, or why there is none.
    pub fn set_station_mac(&mut self, mac: Result<[u8; 6], String>) {
        self.station_mac = Some(mac);
    }

    /// This station's MAC address as the driver found it, if it has looked.
    pub fn station_mac(&self) -> Option<&Result<[u8; 6], String>> {
        self.station_mac.as_ref()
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
            self.setup = Setup::Reading {
                since: now,
                arrived: None,
            };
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

    /// The first bytes of the dump have arrived, or more of them (`bytes` and `lines` so far): the dump is
    /// coming, so `AT*CTRL=4` is no longer repeated and the wait is for its end
    /// ([`Self::DUMP_LIMIT`]).
    pub fn config_dump_arriving(&mut self, now: Duration, bytes: usize, lines: usize) {
        self.now_seen = self.now_seen.max(now);
        if let Setup::Reading { arrived, .. } = &mut self.setup {
            *arrived = Some((bytes, lines));
        }
    }

    /// The drone's configuration dump (what the station read on the channel): compared with what was sent.
    pub fn handle_config_dump(&mut self, now: Duration, dump: DumpRead<'_>) {
        self.now_seen = self.now_seen.max(now);
        if !matches!(self.setup, Setup::Reading { .. } | Setup::WantDump { .. }) {
            return;
        }
        // Which camera streams, as the drone says (clients disagree on the values).
        if let Some((value, meaning)) = config::camera_in_dump(dump.text) {
            self.events.push_back(LinkEvent::Camera { value, meaning });
        }
        let verified = config::verify(&self.sent_settings, dump);
        if let Some(before) = self.change_from.take() {
            // A change of a connected drone's settings: confirmed (or not), the setup is as it was.
            self.setup = *before;
            match verified {
                Ok(()) => self
                    .events
                    .push_back(LinkEvent::Changed(self.sent_settings.clone())),
                Err(e) => self.events.push_back(LinkEvent::ChangeFailed(e)),
            }
            return;
        }
        let Some(c) = self.cfg.drone else { return };
        match verified {
            Ok(()) => {
                self.setup = Setup::Done(c);
                self.events.push_back(LinkEvent::Configured(c));
            }
            Err(e) => self.setup_failed(e),
        }
    }

    /// Changes settings of the connected drone (the operator's camera switch): each sent with the CONFIG +
    /// ACK handshake (in this station's multiconfiguration session if one is in use), then read back; the
    /// result is [`LinkEvent::Changed`] or [`LinkEvent::ChangeFailed`]. Refused while the configuration is
    /// being set or read.
    pub fn change_settings(
        &mut self,
        now: Duration,
        settings: Vec<(ConfigKey, String)>,
    ) -> Result<(), &'static str> {
        self.now_seen = self.now_seen.max(now);
        if !matches!(self.setup, Setup::Off | Setup::Done(_) | Setup::Failed(_)) {
            return Err("the drone's configuration is being set: try again when it is read back");
        }
        if self.latest.is_none() {
            return Err("no navdata from the drone yet");
        }
        if let Some(c) = &mut self.cfg.drone {
            for (k, v) in &settings {
                if *k == ConfigKey::VideoChannel {
                    c.camera = v
                        .parse::<u32>()
                        .ok()
                        .and_then(crate::params::Camera::of_channel)
                        .map(|(cam, _)| cam);
                }
            }
        }
        self.change_from = Some(Box::new(self.setup.clone()));
        self.sent_settings = settings.clone();
        self.setup_queue = settings.into();
        self.next_setting(now);
        Ok(())
    }

    /// A CONFIG, after its `AT*CONFIG_IDS` when this station's session is in use (the SDK's multiconfiguration:
    /// the drone ignores a CONFIG whose ids are not the session's).
    pub(super) fn push_config(&mut self, key: &str, value: String) {
        if self.multiconfig {
            let [session, profile, application] = config::SESSION_IDS.map(str::to_owned);
            self.queued.push(AtCommand::ConfigIds {
                session,
                profile,
                application,
            });
        }
        self.queued.push(AtCommand::Config {
            key: key.into(),
            value,
        });
    }

    /// The settings of this round: the `[drone]` table's, and `network:owner_mac` when it asks for pairing
    /// and the drone is on the ground (pairing is never changed in the air: the event says so).
    pub(super) fn queue_settings(&mut self, airborne: bool) {
        let Some(d) = self.cfg.drone else { return };
        let mut q = config::settings(&d);
        let mac = match (d.pair, airborne) {
            (Pairing::Leave, _) => None,
            (_, true) => {
                self.events.push_back(LinkEvent::PairingSkipped);
                None
            }
            (Pairing::Mac(m), false) => Some(Pairing::mac_text(m)),
            (Pairing::Unpair, false) => Some(Pairing::UNPAIRED.to_owned()),
            (Pairing::Station, false) => match &self.station_mac {
                Some(Ok(m)) => Some(Pairing::mac_text(*m)),
                Some(Err(why)) => return self.setup_failed(ConfigError::NoStationMac(why.clone())),
                None => {
                    return self.setup_failed(ConfigError::NoStationMac(
                        "the link was given no network interface to take it from".into(),
                    ));
                }
            },
        };
        q.extend(mac.map(|m| (ConfigKey::OwnerMac, m)));
        self.multiconfig = q.first().is_some_and(|(k, _)| *k == ConfigKey::SessionId);
        self.sent_settings = q.clone();
        self.setup_queue = q.into();
    }

    pub(super) fn setup_failed(&mut self, e: ConfigError) {
        if let Some(before) = self.change_from.take() {
            // A change that failed leaves the configuration as it was read before.
            self.setup = *before;
            self.events.push_back(LinkEvent::ChangeFailed(e));
            return;
        }
        self.setup = Setup::Failed(e.clone());
        self.events.push_back(LinkEvent::ConfigFailed(e));
    }

    /// The next setting, or the read-back once every one is acknowledged.
    pub(super) fn next_setting(&mut self, now: Duration) {
        match self.setup_queue.pop_front() {
            Some((key, value)) => {
                self.push_config(key.drone_key(), value.clone());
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
                key,
                value,
                since,
                acked,
            } if now.saturating_sub(since) > limit => {
                let within_s = limit.as_secs_f64();
                self.setup_failed(if acked {
                    ConfigError::AckNotCleared {
                        key,
                        value,
                        within_s,
                    }
                } else {
                    ConfigError::NoAck {
                        key,
                        value,
                        within_s,
                    }
                })
            }
            Setup::Sending {
                key, value, acked, ..
            } if due => {
                if acked {
                    self.queued.push(AtCommand::Ctrl { mode: 5, arg: 0 });
                } else {
                    self.push_config(key.drone_key(), value);
                }
                self.last_setup_send = Some(now);
            }
            Setup::WantDump { since, .. }
            | Setup::Reading {
                since,
                arrived: None,
            } if now.saturating_sub(since) > limit => self.setup_failed(ConfigError::Unreadable {
                port: self.cfg.config_port,
                reason: format!(
                    "no configuration arrived within {} s of AT*CTRL=4",
                    limit.as_secs_f64()
                ),
            }),
            Setup::Reading {
                since,
                arrived: Some((bytes, lines)),
            } if now.saturating_sub(since) > Self::DUMP_LIMIT => {
                self.setup_failed(ConfigError::Unreadable {
                    port: self.cfg.config_port,
                    reason: format!(
                        "the dump was still arriving {} s after AT*CTRL=4 ({lines} lines, {bytes} bytes \
                         so far)",
                        Self::DUMP_LIMIT.as_secs_f64()
                    ),
                })
            }
            Setup::Reading { arrived: None, .. }
                if now.saturating_sub(self.last_setup_send.unwrap_or(now)) >= Self::DUMP_REPEAT =>
            {
                self.queued.push(AtCommand::Ctrl { mode: 4, arg: 0 });
                self.last_setup_send = Some(now);
            }
            _ => {}
        }
    }

    /// How long a dump that has begun to arrive may take to end, from `AT*CTRL=4` (a real drone writes its
    /// few hundred lines in well under a second).
    pub const DUMP_LIMIT: Duration = Duration::from_secs(10);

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
            Setup::Reading {
                since,
                arrived: None,
            } => Some((last + Self::DUMP_REPEAT).min(*since + limit)),
            Setup::Reading { since, .. } => Some(*since + Self::DUMP_LIMIT),
            _ => None,
        }
    }
}
