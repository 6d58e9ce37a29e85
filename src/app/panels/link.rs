//! The link panel: which drone, connect and disconnect, its health at a glance, the emulator's faults.

use egui::RichText;

use super::{AMBER, GREEN, RED, Shared, gated_button, level, phase_name};
use crate::app::flight_loop::{Command, Connection, FaultKnobs, Snapshot};
use crate::link::config::ConfigKey;
use crate::link::flight::Check;
use crate::link::udp::DroneAddress;
use crate::sim::ardrone::EmergencyCause;

/// The link: which drone (the emulator or an address), connect and disconnect, its state and link health at
/// a glance, and the emulator's fault knobs.
#[derive(Debug, Clone)]
pub struct LinkPanel {
    /// Fly a drone over UDP (true) or the emulator in this process (false) at the next connect.
    pub use_udp: bool,
    /// The drone's IP address, as typed.
    pub address: String,
    /// The drone's AT port.
    pub at_port: u16,
    /// The drone's navdata port.
    pub navdata_port: u16,
    /// The drone's configuration port (TCP).
    pub config_port: u16,
    /// Ask for the full ~200 Hz navdata stream at the next connect (the demo stream is 15 Hz).
    pub full_navdata: bool,
    /// Fault knobs of the emulator.
    pub knobs: FaultKnobs,
    /// What is wrong with the address, if anything.
    pub address_error: Option<String>,
}

impl Default for LinkPanel {
    fn default() -> Self {
        Self {
            use_udp: false,
            address: "192.168.1.1".into(),
            at_port: 5556,
            navdata_port: 5554,
            config_port: 5559,
            full_navdata: false,
            knobs: FaultKnobs::default(),
            address_error: None,
        }
    }
}

impl LinkPanel {
    /// The connection the fields describe, or what is wrong with the address.
    pub fn connection(&self) -> Result<Connection, String> {
        if !self.use_udp {
            return Ok(Connection::Emulated);
        }
        let text = self.address.trim();
        let ip: std::net::IpAddr = text.parse().map_err(|_| {
            format!(
                "drone address: expected an IP address such as 192.168.1.1 (the AR.Drone's own), got {text:?}"
            )
        })?;
        if self.at_port == 0 || self.navdata_port == 0 || self.config_port == 0 {
            return Err(
                "drone ports: expected 1-65535 (the AR.Drone uses AT 5556, navdata 5554, configuration 5559)"
                    .into(),
            );
        }
        Ok(Connection::Drone(DroneAddress {
            ip,
            at_port: self.at_port,
            navdata_port: self.navdata_port,
            config_port: self.config_port,
        }))
    }

    /// Draws the panel.
    pub fn ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>) {
        ui.heading("Link");
        let connection = sh.snap.and_then(|s| s.connection);
        match connection {
            Some(c) => ui.label(RichText::new(format!("Connected: {c}")).strong()),
            None if sh.snap.is_some() => ui.colored_label(AMBER, "Disconnected"),
            None => ui.colored_label(AMBER, "flight loop starting"),
        };
        ui.horizontal(|ui| {
            ui.radio_value(&mut self.use_udp, false, "Emulated AR.Drone");
            ui.radio_value(&mut self.use_udp, true, "AR.Drone over UDP");
        });
        if self.use_udp {
            self.address_ui(ui);
        }
        self.connect_ui(ui, sh, connection);
        if let Some(s) = sh.snap.filter(|s| s.connection.is_some()) {
            status_ui(ui, s);
        }
        self.faults_ui(ui, sh, connection);
    }

    /// The drone's address and ports.
    fn address_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let l = ui.label("Drone address");
            ui.add(egui::TextEdit::singleline(&mut self.address).desired_width(120.0))
                .labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            let l = ui.label("AT port");
            ui.add(egui::DragValue::new(&mut self.at_port).range(1..=65535))
                .labelled_by(l.id);
            let l = ui.label("Navdata port");
            ui.add(egui::DragValue::new(&mut self.navdata_port).range(1..=65535))
                .labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            let l = ui.label("Configuration port (TCP)");
            ui.add(egui::DragValue::new(&mut self.config_port).range(1..=65535))
                .labelled_by(l.id);
        });
    }

    /// Full navdata, Connect and Disconnect, and an address that did not parse.
    fn connect_ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>, connection: Option<Connection>) {
        ui.checkbox(&mut self.full_navdata, "Full navdata (200 Hz)")
            .on_hover_text("at the next connect; the demo stream is 15 Hz");
        ui.horizontal(|ui| {
            let can_connect = match (sh.snap, connection) {
                (None, _) => Err("waiting for the flight loop"),
                (Some(_), Some(_)) => Err("connected: disconnect first"),
                (Some(_), None) => Ok(()),
            };
            let r = gated_button(ui, "Connect", can_connect);
            if r.clicked() {
                match self.connection() {
                    Ok(c) => {
                        self.address_error = None;
                        sh.send(Command::Connect {
                            to: c,
                            full_navdata: self.full_navdata,
                        });
                    }
                    Err(e) => self.address_error = Some(e),
                }
            }
            let can_disconnect = sh
                .snap
                .map_or(Err("waiting for the flight loop"), |s| s.can_disconnect);
            let r = gated_button(ui, "Disconnect", can_disconnect);
            if r.clicked() {
                sh.send(Command::Disconnect);
            }
        });
        if let Some(e) = &self.address_error {
            ui.colored_label(RED, e);
        }
    }

    /// The emulator's fault knobs: at the next connection, and now.
    fn faults_ui(&mut self, ui: &mut egui::Ui, sh: &Shared<'_>, connection: Option<Connection>) {
        ui.separator();
        ui.label(RichText::new("Emulator faults").strong());
        // Only for the emulated drone: enabled while it is flown, or chosen for the next connection.
        let udp_flown = connection.is_some_and(|c| c != Connection::Emulated);
        let emulator = !udp_flown && (connection.is_some() || !self.use_udp);
        if !emulator {
            ui.label("(for the emulated drone only: a drone over UDP is flown)");
        }
        let k = &mut self.knobs;
        let mut changed = false;
        ui.add_enabled_ui(emulator, |ui| {
            ui.label("at the next connection:");
            // One row for the staged faults, so that the controls below keep their place.
            let current = Staged::of(k);
            egui::ComboBox::from_label("staged fault")
                .selected_text(current.name())
                .show_ui(ui, |ui| {
                    for option in Staged::all() {
                        if ui
                            .selectable_label(option == current, option.name())
                            .clicked()
                            && option != current
                        {
                            option.set(k);
                            changed = true;
                        }
                    }
                });
            let mut battery = k.battery_percent.unwrap_or(100.0);
            let r =
                ui.add(egui::Slider::new(&mut battery, 0.0..=100.0).text("battery at start (%)"));
            if r.changed() {
                k.battery_percent = Some(battery);
            }
            changed |= released(&r);
            // The emulated battery drains on the ground too (the avionics' 5 W): changed by hand, landed, as
            // on the real drone, without reconnecting.
            let landed = sh.snap.is_some_and(|s| {
                connection == Some(Connection::Emulated) && s.can_disconnect.is_ok()
            });
            let swap = ui.add_enabled(landed, egui::Button::new("Change the battery now"));
            let swap = if landed {
                swap.on_hover_text(format!("put in a battery {battery:.0} % full"))
            } else {
                swap.on_disabled_hover_text("with the emulated drone connected and landed")
            };
            if swap.clicked() {
                sh.send(Command::SwapBattery(battery));
            }
            let mut cutout = k.cutout_after_s.is_some();
            ui.horizontal(|ui| {
                changed |= ui
                    .checkbox(&mut cutout, "motor cutout after take-off (s)")
                    .changed();
                let mut s = k.cutout_after_s.unwrap_or(5.0);
                changed |= ui
                    .add_enabled(cutout, egui::DragValue::new(&mut s).range(0.0..=600.0))
                    .changed();
                k.cutout_after_s = cutout.then_some(s);
            });
            ui.label("The drone acknowledges but keeps its own value of:");
            egui::ComboBox::from_label("refused key")
                .selected_text(k.refuse_config.map_or("none", ConfigKey::name))
                .show_ui(ui, |ui| {
                    changed |= ui
                        .selectable_value(&mut k.refuse_config, None, "none")
                        .changed();
                    for c in ConfigKey::ALL {
                        changed |= ui
                            .selectable_value(&mut k.refuse_config, Some(c), c.name())
                            .changed();
                    }
                });
            ui.label("Applied at once, to the flight in progress:");
            // A slider's change is sent at its release: one change, one line in the log.
            let done = |r: egui::Response| released(&r);
            changed |= done(ui.add(egui::Slider::new(&mut k.loss, 0.0..=0.5).text("loss")));
            changed |= done(
                ui.add(egui::Slider::new(&mut k.latency_ms, 0.0..=300.0).text("latency (ms)")),
            );
            changed |= done(
                ui.add(egui::Slider::new(&mut k.gust_mps2, 0.0..=2.0).text("wind gust (m/s²)")),
            );
            changed |= done(
                ui.add(
                    egui::Slider::new(&mut k.crosswind_mps, -1.0..=1.0)
                        .text("crosswind along +y (m/s)"),
                ),
            );
            changed |= done(ui.add(
                egui::Slider::new(&mut k.yaw_drift_deg_s, -5.0..=5.0).text("yaw drift (deg/s)"),
            ));
            changed |=
                done(ui.add(egui::Slider::new(&mut k.noise, 0.0..=10.0).text("sensor noise (x)")));
        });
        if changed {
            sh.send(Command::Faults(*k));
        }
    }
}

/// The connected drone's state, battery and link health, and the pre-flight checklist.
fn status_ui(ui: &mut egui::Ui, s: &Snapshot) {
    let state = s
        .control_state
        .map_or("unknown".to_owned(), |c| c.to_string());
    ui.label(format!("State: {state}   phase: {}", phase_name(s.phase)));
    let b = s.battery_percent.unwrap_or(f64::NAN);
    ui.colored_label(level(b, 30.0, 15.0, false), format!("Battery: {b:.0} %"));
    let h = s.health;
    ui.colored_label(
        level(h.rate_hz, 10.0, 5.0, false),
        format!("Navdata rate: {:.1} Hz", h.rate_hz),
    );
    ui.colored_label(
        level(h.loss * 100.0, 5.0, 20.0, true),
        format!("Loss: {:.1} %", h.loss * 100.0),
    );
    ui.colored_label(
        level(h.age_ms, 150.0, 300.0, true),
        format!("Last packet: {:.0} ms ago", h.age_ms),
    );
    ui.label(RichText::new("Pre-flight checklist").strong());
    for i in &s.preflight {
        let (color, mark) = match i.check {
            Check::Pass => (GREEN, "ok"),
            Check::Wait => (AMBER, "wait"),
            Check::Fail => (RED, "FAIL"),
        };
        ui.colored_label(color, format!("[{mark}] {}: {}", i.name, i.text));
    }
}

/// The faults the emulated drone can stage at the next connection, one at a time: a boot in emergency, or
/// what it reports of itself in flight (found hovering, landed by another controller or rebooted 10 s after
/// its take-off).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Staged {
    None,
    Emergency(EmergencyCause),
    Airborne,
    LandedByOther,
    Reboot,
}

impl Staged {
    /// Seconds after take-off at which a staged landing or reboot happens.
    const AFTER_S: f64 = 10.0;

    fn all() -> Vec<Staged> {
        let mut v = vec![Staged::None];
        v.extend(
            EmergencyCause::ALL
                .iter()
                .map(|(_, c)| Staged::Emergency(*c)),
        );
        v.extend([Staged::Airborne, Staged::LandedByOther, Staged::Reboot]);
        v
    }

    fn of(k: &FaultKnobs) -> Self {
        match k.boot_emergency {
            Some(c) => Staged::Emergency(c),
            None if k.start_airborne => Staged::Airborne,
            None if k.landed_by_other_after_s.is_some() => Staged::LandedByOther,
            None if k.reboot_after_s.is_some() => Staged::Reboot,
            None => Staged::None,
        }
    }

    fn name(self) -> String {
        match self {
            Staged::None => "none".into(),
            Staged::Emergency(c) => {
                let n = EmergencyCause::ALL
                    .iter()
                    .find(|(_, x)| *x == c)
                    .map_or("?", |(n, _)| n);
                format!("boots in emergency: {n}")
            }
            Staged::Airborne => "already hovering when connected".into(),
            Staged::LandedByOther => format!(
                "landed by another controller {:.0} s after take-off",
                Self::AFTER_S
            ),
            Staged::Reboot => format!("reboots in the air {:.0} s after take-off", Self::AFTER_S),
        }
    }

    fn set(self, k: &mut FaultKnobs) {
        k.boot_emergency = None;
        k.start_airborne = false;
        k.landed_by_other_after_s = None;
        k.reboot_after_s = None;
        match self {
            Staged::None => {}
            Staged::Emergency(c) => k.boot_emergency = Some(c),
            Staged::Airborne => k.start_airborne = true,
            Staged::LandedByOther => k.landed_by_other_after_s = Some(Self::AFTER_S),
            Staged::Reboot => k.reboot_after_s = Some(Self::AFTER_S),
        }
    }
}

/// Whether a slider's edit is over: released after a drag, or changed without one (a click, a key).
fn released(r: &egui::Response) -> bool {
    r.drag_stopped() || (r.changed() && !r.dragged() && !r.is_pointer_button_down_on())
}
