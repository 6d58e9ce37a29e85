//! A gamepad for manual control, through `gilrs`: the mapping (four axes to roll, pitch, climb and yaw rate,
//! a dead zone, a button for EMERGENCY and one for landing), saved as TOML, and the pads attached, followed
//! from gilrs's own events ([`Gamepads::handle`]). The window adds the pads' command to the manual keys'
//! (see `App::manual_keys`), so a pad takes the drone by hand as a held key does, and a pad unplugged while it
//! commands leaves the sum at zero: the drone hovers.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use gilrs::{Axis, Button, Event, EventType};
use serde::{Deserialize, Serialize};

use crate::files::{FileError, Source};
use crate::link::flight::{Action, ManualInput};

/// One axis of the pad bound to one of the drone's commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisBinding {
    /// gilrs's name of the axis (sticks: up and right are +1).
    pub axis: Axis,
    /// Whether the axis's sign is turned round.
    #[serde(default)]
    pub invert: bool,
}

/// The axes bound to the four manual commands (PCMD's: see [`ManualInput`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axes {
    /// Roll (+ right).
    pub roll: AxisBinding,
    /// Pitch (- flies forward, so a stick pushed up is inverted).
    pub pitch: AxisBinding,
    /// Climb rate (+ climbs).
    pub gaz: AxisBinding,
    /// Yaw rate (+ clockwise seen from above).
    pub yaw: AxisBinding,
}

/// The buttons that act.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Buttons {
    /// Motors off, at once.
    pub emergency: Button,
    /// Land.
    pub land: Button,
}

/// A gamepad's mapping, as the operator edits it in the window and saves it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GamepadMapping {
    /// Deflections up to this (of 1) command nothing; beyond it the command grows from 0 to 1 at full
    /// deflection (so it does not jump at the edge). 0 to [`Self::MAX_DEAD_ZONE`].
    pub dead_zone: f64,
    /// The axes.
    pub axes: Axes,
    /// The buttons.
    pub buttons: Buttons,
}

impl Default for GamepadMapping {
    /// "Mode 2", QGroundControl's default for a pad: the left stick climbs (up) and yaws (sideways), the
    /// right one pitches (up flies forward) and rolls; Select (Back, Share) is EMERGENCY and East (B, circle)
    /// lands. A dead zone of 0.1 of the stick's travel, where a worn stick's rest point wanders.
    fn default() -> Self {
        let bind = |axis, invert| AxisBinding { axis, invert };
        Self {
            dead_zone: 0.1,
            axes: Axes {
                roll: bind(Axis::RightStickX, false),
                pitch: bind(Axis::RightStickY, true),
                gaz: bind(Axis::LeftStickY, false),
                yaw: bind(Axis::LeftStickX, false),
            },
            buttons: Buttons {
                emergency: Button::Select,
                land: Button::East,
            },
        }
    }
}

/// The axes an operator can bind, in the order the window lists them.
pub const AXES: [Axis; 8] = [
    Axis::LeftStickX,
    Axis::LeftStickY,
    Axis::RightStickX,
    Axis::RightStickY,
    Axis::LeftZ,
    Axis::RightZ,
    Axis::DPadX,
    Axis::DPadY,
];

/// The buttons an operator can bind, in the order the window lists them.
pub const BUTTONS: [Button; 17] = [
    Button::South,
    Button::East,
    Button::North,
    Button::West,
    Button::LeftTrigger,
    Button::LeftTrigger2,
    Button::RightTrigger,
    Button::RightTrigger2,
    Button::Select,
    Button::Start,
    Button::Mode,
    Button::LeftThumb,
    Button::RightThumb,
    Button::DPadUp,
    Button::DPadDown,
    Button::DPadLeft,
    Button::DPadRight,
];

impl GamepadMapping {
    /// The largest dead zone: half the stick's travel.
    pub const MAX_DEAD_ZONE: f64 = 0.5;

    /// The bindings as (command, binding).
    pub fn bindings(&self) -> [(&'static str, AxisBinding); 4] {
        let a = &self.axes;
        [
            ("roll", a.roll),
            ("pitch", a.pitch),
            ("gaz", a.gaz),
            ("yaw", a.yaw),
        ]
    }

    /// Why the mapping cannot be used, if it cannot: the key at fault (`["dead_zone"]`,
    /// `["axes", "yaw", "axis"]`, `["buttons", "land"]`) and what was expected.
    pub fn check(&self) -> Result<(), (Vec<&'static str>, String)> {
        if !(0.0..=Self::MAX_DEAD_ZONE).contains(&self.dead_zone) {
            return Err((
                vec!["dead_zone"],
                format!(
                    "dead_zone = {} is outside 0 to {} (of the stick's travel)",
                    self.dead_zone,
                    Self::MAX_DEAD_ZONE
                ),
            ));
        }
        let b = self.bindings();
        for (i, (name, bind)) in b.iter().enumerate() {
            if let Some((first, _)) = b[..i].iter().find(|(_, o)| o.axis == bind.axis) {
                return Err((
                    vec!["axes", name, "axis"],
                    format!(
                        "{first} and {name} are both on {:?}: one axis commands one thing",
                        bind.axis
                    ),
                ));
            }
        }
        if self.buttons.emergency == self.buttons.land {
            return Err((
                vec!["buttons", "land"],
                format!(
                    "emergency and land are both on {:?}: a button does one thing",
                    self.buttons.land
                ),
            ));
        }
        Ok(())
    }

    /// Reads a mapping file; errors name the file, line and column, and what was expected.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        Self::parse(&Source::read(path)?)
    }

    /// Parses and checks a mapping.
    pub fn parse(src: &Source) -> Result<Self, FileError> {
        let m: Self = src.parse()?;
        m.check()
            .map_err(|(key, why)| src.error(src.locate_path(&key), why))?;
        Ok(m)
    }

    /// The mapping as the file it is saved to.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).unwrap_or_default();
        format!(
            "# pvtol-station's gamepad mapping. Axes and buttons by gilrs's names (sticks: up and right are +1);\n\
             # the drone's convention: roll + right, pitch - forward, gaz + climbs, yaw + clockwise from above.\n\
             {body}"
        )
    }

    /// A deflection in [-1, 1] past the dead zone, as a command in [-1, 1]: 0 within it, then growing
    /// linearly to 1 at full deflection. Anything not finite is 0.
    pub fn shaped(&self, value: f32) -> f64 {
        let v = f64::from(value);
        if !v.is_finite() {
            return 0.0;
        }
        let a = v.abs().min(1.0);
        // In the stick's own precision (f32), so a reading of 0.1 is within a dead zone of 0.1.
        let dz = f64::from(self.dead_zone.clamp(0.0, Self::MAX_DEAD_ZONE) as f32);
        if a <= dz {
            0.0
        } else {
            v.signum() * (a - dz) / (1.0 - dz)
        }
    }
}

/// What a pad's event means to the operator.
#[derive(Debug, Clone, PartialEq)]
pub enum PadNews {
    /// A pad was attached (its name).
    Connected(String),
    /// A pad was unplugged (its name).
    Unplugged(String),
    /// A mapped button was pressed.
    Pressed(Action),
}

/// One pad attached.
#[derive(Debug, Clone, Default)]
pub struct Pad {
    /// Its name, as the system gives it.
    pub name: String,
    /// The latest value of each axis moved, in [-1, 1].
    pub axes: HashMap<Axis, f32>,
}

/// The pads attached, followed from gilrs's events.
#[derive(Debug, Clone, Default)]
pub struct Gamepads {
    /// By gilrs's id.
    pub pads: BTreeMap<usize, Pad>,
}

impl Gamepads {
    /// A pad attached (at start, or by a [`EventType::Connected`]).
    pub fn connect(&mut self, id: usize, name: &str) {
        self.pads.entry(id).or_default().name = name.to_owned();
    }

    /// Follows one of gilrs's events (`name`: the pad's, for one not seen before). Axes are kept per pad;
    /// a mapped button pressed is news, as is a pad attached or unplugged.
    pub fn handle(&mut self, ev: &Event, mapping: &GamepadMapping, name: &str) -> Option<PadNews> {
        let id = usize::from(ev.id);
        match ev.event {
            EventType::Connected => {
                self.connect(id, name);
                Some(PadNews::Connected(name.to_owned()))
            }
            EventType::Disconnected => self.pads.remove(&id).map(|p| PadNews::Unplugged(p.name)),
            EventType::AxisChanged(axis, value, _) => {
                self.pad(id, name).axes.insert(axis, value);
                None
            }
            EventType::ButtonPressed(pressed, _) => {
                self.pad(id, name);
                let b = &mapping.buttons;
                [(b.emergency, Action::Emergency), (b.land, Action::Land)]
                    .into_iter()
                    .find(|(button, _)| *button == pressed)
                    .map(|(_, a)| PadNews::Pressed(a))
            }
            _ => None,
        }
    }

    fn pad(&mut self, id: usize, name: &str) -> &mut Pad {
        self.pads.entry(id).or_insert_with(|| Pad {
            name: name.to_owned(),
            axes: HashMap::new(),
        })
    }

    /// The latest value of `axis` on any pad (the largest deflection), for display.
    pub fn axis(&self, axis: Axis) -> f32 {
        self.pads
            .values()
            .filter_map(|p| p.axes.get(&axis).copied())
            .filter(|v| v.is_finite())
            .fold(0.0, |m: f32, v| if v.abs() > m.abs() { v } else { m })
    }

    /// The pads' manual command: each axis through the dead zone, summed over the pads, each command
    /// within [-1, 1], times `fraction` (the manual authority, 0 to 1) and to 0.01 (a stick that trembles
    /// does not send a command every frame).
    pub fn input(&self, mapping: &GamepadMapping, fraction: f64) -> ManualInput {
        let f = if fraction.is_finite() {
            fraction.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let command = |b: AxisBinding| {
            let sum: f64 = self
                .pads
                .values()
                .filter_map(|p| p.axes.get(&b.axis))
                .map(|v| mapping.shaped(*v))
                .sum();
            let signed = if b.invert { -sum } else { sum };
            // `+ 0.0`: a centred stick inverted is 0, not -0.
            (signed.clamp(-1.0, 1.0) * f * 100.0).round() / 100.0 + 0.0
        };
        let a = &mapping.axes;
        ManualInput {
            roll: command(a.roll),
            pitch: command(a.pitch),
            gaz: command(a.gaz),
            yaw: command(a.yaw),
        }
    }
}

/// gilrs, when it can run here, and the pads it reports.
pub struct GamepadInput {
    gilrs: Option<gilrs::Gilrs>,
    /// The pads attached.
    pub pads: Gamepads,
    /// Why pads cannot be read here (None: they can).
    pub unavailable: Option<String>,
}

impl std::fmt::Debug for GamepadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GamepadInput")
            .field("pads", &self.pads)
            .field("unavailable", &self.unavailable)
            .finish()
    }
}

impl GamepadInput {
    /// Starts gilrs and takes the pads already
    /// attached. Without gamepad support on this system, gilrs's stand-in still takes events
    /// ([`Self::insert`]) and `unavailable` says why no pad will be read.
    pub fn open() -> Self {
        // Without gilrs's filters and state: the dead zone is ours, a trembling stick is rounded away in
        // [`Gamepads::input`], and the pads' state is what [`Gamepads`] keeps (gilrs's would index its pads by
        // the id of any event put on its queue).
        let built = gilrs::GilrsBuilder::new()
            .with_default_filters(false)
            .set_update_state(false)
            .build();
        let (gilrs, unavailable) = match built {
            Ok(g) => (Some(g), None),
            Err(gilrs::Error::NotImplemented(g)) => (
                Some(g),
                Some("gamepads are not supported on this system".to_owned()),
            ),
            Err(e) => (None, Some(format!("gamepads cannot be read: {e}"))),
        };
        let mut pads = Gamepads::default();
        if let Some(g) = &gilrs {
            for (id, pad) in g.gamepads() {
                pads.connect(usize::from(id), pad.name());
            }
        }
        Self {
            gilrs,
            pads,
            unavailable,
        }
    }

    /// Follows every event gilrs has queued; the news among them, in order.
    pub fn poll(&mut self, mapping: &GamepadMapping) -> Vec<PadNews> {
        let mut news = Vec::new();
        let Some(g) = self.gilrs.as_mut() else {
            return news;
        };
        while let Some(ev) = g.next_event() {
            let name = g
                .connected_gamepad(ev.id)
                .map_or_else(|| "gamepad".to_owned(), |p| p.name().to_owned());
            news.extend(self.pads.handle(&ev, mapping, &name));
        }
        news
    }

    /// Puts an event on gilrs's queue, as a pad would (the tests' way in, with no device attached).
    pub fn insert(&mut self, ev: Event) {
        if let Some(g) = self.gilrs.as_mut() {
            g.insert_event(ev);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pad's id and an event code, as gilrs would give them (they are made only by gilrs; its serde
    /// form is the way to one with no device attached).
    fn id(n: usize) -> gilrs::GamepadId {
        serde_json::from_value(serde_json::json!(n)).unwrap()
    }

    fn code() -> gilrs::ev::Code {
        serde_json::from_value(serde_json::json!({"kind": 3, "code": 0})).unwrap()
    }

    fn axis(pad: usize, a: Axis, v: f32) -> Event {
        Event::new(id(pad), EventType::AxisChanged(a, v, code()))
    }

    #[test]
    fn sticks_command_through_the_dead_zone_in_the_drones_convention() {
        let m = GamepadMapping::default();
        let mut g = Gamepads::default();
        // Within the dead zone: nothing.
        for a in AXES {
            assert_eq!(g.handle(&axis(0, a, 0.08), &m, "pad"), None);
        }
        assert_eq!(g.input(&m, 1.0), ManualInput::default());
        assert!(
            g.input(&m, 1.0).pitch.is_sign_positive(),
            "0, not -0, on the inverted axis"
        );
        // Right stick pushed up (+1): pitch - (forward); right: roll +; left stick up: climb; left: yaw -.
        g.handle(&axis(0, Axis::RightStickY, 1.0), &m, "pad");
        g.handle(&axis(0, Axis::RightStickX, 0.55), &m, "pad");
        g.handle(&axis(0, Axis::LeftStickY, -1.0), &m, "pad");
        g.handle(&axis(0, Axis::LeftStickX, -0.1 - 0.9 * 0.25), &m, "pad");
        let i = g.input(&m, 1.0);
        assert_eq!(
            (i.pitch, i.roll, i.gaz, i.yaw),
            (-1.0, 0.5, -1.0, -0.25),
            "{i:?}"
        );
        // The manual authority scales it, as it does the keys.
        let i = g.input(&m, 0.3);
        assert_eq!((i.pitch, i.roll), (-0.3, 0.15), "{i:?}");
    }

    #[test]
    fn the_command_grows_from_zero_at_the_edge_of_the_dead_zone() {
        let m = GamepadMapping::default();
        assert_eq!(m.shaped(0.1), 0.0);
        assert!(m.shaped(0.1001) > 0.0 && m.shaped(0.1001) < 1e-3);
        assert_eq!(m.shaped(-1.0), -1.0);
        assert_eq!(m.shaped(3.0), 1.0);
        assert_eq!(m.shaped(f32::NAN), 0.0);
        assert_eq!(m.shaped(f32::INFINITY), 0.0);
    }

    #[test]
    fn two_pads_add_within_the_limits_and_an_unplugged_one_stops_commanding() {
        let m = GamepadMapping::default();
        let mut g = Gamepads::default();
        g.handle(&axis(0, Axis::RightStickX, 0.9), &m, "one");
        g.handle(&axis(1, Axis::RightStickX, 0.9), &m, "two");
        assert_eq!(g.input(&m, 1.0).roll, 1.0);
        assert_eq!(
            g.handle(&Event::new(id(1), EventType::Disconnected), &m, ""),
            Some(PadNews::Unplugged("two".into()))
        );
        assert!((g.input(&m, 1.0).roll - 0.89).abs() < 1e-9);
        g.handle(&Event::new(id(0), EventType::Disconnected), &m, "");
        assert_eq!(g.input(&m, 1.0), ManualInput::default());
        // A pad unplugged twice is not news twice.
        assert_eq!(
            g.handle(&Event::new(id(0), EventType::Disconnected), &m, ""),
            None
        );
    }

    #[test]
    fn mapped_buttons_act_and_others_do_not() {
        let mut m = GamepadMapping::default();
        let mut g = Gamepads::default();
        let press = |b| Event::new(id(0), EventType::ButtonPressed(b, code()));
        assert_eq!(
            g.handle(&press(Button::Select), &m, "pad"),
            Some(PadNews::Pressed(Action::Emergency))
        );
        assert_eq!(
            g.handle(&press(Button::East), &m, "pad"),
            Some(PadNews::Pressed(Action::Land))
        );
        assert_eq!(g.handle(&press(Button::South), &m, "pad"), None);
        m.buttons.land = Button::South;
        assert_eq!(
            g.handle(&press(Button::South), &m, "pad"),
            Some(PadNews::Pressed(Action::Land))
        );
        let release = Event::new(id(0), EventType::ButtonReleased(Button::Select, code()));
        assert_eq!(g.handle(&release, &m, "pad"), None);
    }

    #[test]
    fn a_mapping_round_trips_and_bad_ones_name_their_line() {
        let m = GamepadMapping {
            dead_zone: 0.2,
            ..GamepadMapping::default()
        };
        let back = GamepadMapping::parse(&Source::from_text("pad.toml", m.to_toml())).unwrap();
        assert_eq!(back, m);
        let bad = |text: &str| {
            GamepadMapping::parse(&Source::from_text("pad.toml", text))
                .unwrap_err()
                .to_string()
        };
        let text = m.to_toml();
        let e = bad(&text.replace("dead_zone = 0.2", "dead_zone = 0.7"));
        assert!(
            e.starts_with("pad.toml:3:1: dead_zone = 0.7 is outside 0 to 0.5"),
            "{e}"
        );
        let e = bad(&text.replacen("\"LeftStickX\"", "\"RightStickX\"", 1));
        assert!(e.contains("roll and yaw are both on RightStickX"), "{e}");
        let line = text.lines().position(|l| l == "[axes.yaw]").unwrap() + 2;
        assert!(e.starts_with(&format!("pad.toml:{line}:")), "{e}");
        let e = bad(&text.replace("\"Select\"", "\"Selct\""));
        assert!(e.contains("unknown variant `Selct`"), "{e}");
        assert!(e.contains("expected one of"), "{e}");
        let e = bad(&text.replace("land = \"East\"", "land = \"Select\""));
        assert!(e.contains("emergency and land are both on Select"), "{e}");
    }

    #[test]
    fn events_go_through_gilrs_queue_with_no_pad_attached() {
        let m = GamepadMapping::default();
        let mut input = GamepadInput::open();
        let Some(_) = input.gilrs.as_ref() else {
            panic!("gilrs did not start: {:?}", input.unavailable);
        };
        input.insert(Event::new(id(0), EventType::Connected));
        input.insert(axis(0, Axis::LeftStickY, 0.6));
        let news = input.poll(&m);
        assert_eq!(news.len(), 1, "{news:?}");
        assert!(matches!(news[0], PadNews::Connected(_)));
        let gaz = input.pads.input(&m, 1.0).gaz;
        assert!((gaz - 0.56).abs() < 1e-9, "{gaz}");
    }
}
