//! AT commands (UDP 5556): typed commands, an encoder with one increasing sequence counter that packs several
//! commands per datagram (never over 1024 bytes), and a decoder for the emulated drone that accepts CR or LF
//! terminators and both REF styles, and rejects malformed commands with a reason.

use std::fmt::Write as _;

/// Largest datagram the drone accepts; longer ones are rejected whole.
pub const MAX_DATAGRAM: usize = 1024;

/// REF bits 18, 20, 22, 24 and 28, which the developer guide asks to be always set.
pub const REF_BASE: u32 = 0x1154_0000;
/// REF bit 9: take off (1) / land (0).
pub const REF_TAKEOFF_BIT: u32 = 1 << 9;
/// REF bit 8: emergency toggle.
pub const REF_EMERGENCY_BIT: u32 = 1 << 8;

/// PCMD flag bit 0: use the values (0: ignore them and hover in place).
pub const PCMD_PROGRESSIVE: u32 = 1;

/// An AT command without its sequence number.
#[derive(Debug, Clone, PartialEq)]
pub enum AtCommand {
    /// `AT*REF=seq,input`: take-off, land, emergency.
    Ref {
        /// Input bit field.
        input: u32,
    },
    /// `AT*PCMD=seq,flag,roll,pitch,gaz,yaw`: the four normalized commands in [-1, 1].
    Pcmd(Pcmd),
    /// `AT*PCMD_MAG=seq,flag,roll,pitch,gaz,yaw,psi,psi_accuracy`.
    PcmdMag {
        /// The PCMD part.
        pcmd: Pcmd,
        /// Magnetometer heading, [-1, 1].
        psi: f32,
        /// Its accuracy, [-1, 1].
        psi_accuracy: f32,
    },
    /// `AT*FTRIM=seq`: flat trim (only while landed).
    Ftrim,
    /// `AT*CALIB=seq,device`: calibrate a device (0 = magnetometer).
    Calib {
        /// Device number.
        device: i32,
    },
    /// `AT*CONFIG=seq,"key","value"`.
    Config {
        /// Key, e.g. `general:navdata_demo`.
        key: String,
        /// Value as the SDK prints it.
        value: String,
    },
    /// `AT*CONFIG_IDS=seq,"session","profile","application"`.
    ConfigIds {
        /// Session id, 8 hex digits.
        session: String,
        /// Profile id.
        profile: String,
        /// Application id.
        application: String,
    },
    /// `AT*CTRL=seq,mode,0`: 5 acknowledges a command, 4 asks for the config on 5559.
    Ctrl {
        /// Mode.
        mode: u32,
        /// Second argument (0).
        arg: u32,
    },
    /// `AT*COMWDG=seq`: resets the communication watchdog.
    Comwdg,
}

/// The progressive command: flag and the four normalized values (roll, pitch, gaz, yaw).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pcmd {
    /// Flag bits (bit 0: use the values; bit 1: combined yaw).
    pub flag: u32,
    /// Roll, [-1, 1]; + tilts right.
    pub roll: f32,
    /// Pitch, [-1, 1]; - lowers the nose and flies forward.
    pub pitch: f32,
    /// Vertical speed, [-1, 1]; + climbs.
    pub gaz: f32,
    /// Yaw rate, [-1, 1]; + turns clockwise seen from above.
    pub yaw: f32,
}

impl Pcmd {
    /// Hover in place: flag 0, all values zero.
    pub const HOVER: Self = Self {
        flag: 0,
        roll: 0.0,
        pitch: 0.0,
        gaz: 0.0,
        yaw: 0.0,
    };

    /// A progressive command from four values; any non-finite value makes it the hover command, and finite
    /// values are clamped to [-1, 1].
    pub fn progressive(roll: f64, pitch: f64, gaz: f64, yaw: f64) -> Self {
        Self {
            flag: PCMD_PROGRESSIVE,
            roll: roll as f32,
            pitch: pitch as f32,
            gaz: gaz as f32,
            yaw: yaw as f32,
        }
        .sanitized()
    }

    /// Whether every value is finite and within [-1, 1].
    pub fn is_valid(&self) -> bool {
        [self.roll, self.pitch, self.gaz, self.yaw]
            .iter()
            .all(|v| v.is_finite() && (-1.0..=1.0).contains(v))
    }

    /// The hover command if a value is not finite, else the values clamped to [-1, 1].
    pub fn sanitized(self) -> Self {
        if [self.roll, self.pitch, self.gaz, self.yaw]
            .iter()
            .any(|v| !v.is_finite())
        {
            return Self::HOVER;
        }
        let c = |v: f32| v.clamp(-1.0, 1.0);
        Self {
            flag: self.flag,
            roll: c(self.roll),
            pitch: c(self.pitch),
            gaz: c(self.gaz),
            yaw: c(self.yaw),
        }
    }
}

impl AtCommand {
    /// The command as [`Self::encode`] puts it on the wire, so that decoding the wire gives it back: PCMD
    /// values sanitized (hover if one is not finite, else each clamped to [-1, 1]), the magnetometer's
    /// heading clamped, quotes and line ends left out of CONFIG strings.
    pub fn as_sent(&self) -> Self {
        let c = |v: f32| {
            if v.is_finite() {
                v.clamp(-1.0, 1.0)
            } else {
                0.0
            }
        };
        match self {
            Self::Pcmd(p) => Self::Pcmd(p.sanitized()),
            Self::PcmdMag {
                pcmd,
                psi,
                psi_accuracy,
            } => Self::PcmdMag {
                pcmd: pcmd.sanitized(),
                psi: c(*psi),
                psi_accuracy: c(*psi_accuracy),
            },
            Self::Config { key, value } => Self::Config {
                key: strip_quotes(key),
                value: strip_quotes(value),
            },
            other => other.clone(),
        }
    }

    /// `AT*REF` to take off.
    pub fn takeoff() -> Self {
        Self::Ref {
            input: REF_BASE | REF_TAKEOFF_BIT,
        }
    }

    /// `AT*REF` to land.
    pub fn land() -> Self {
        Self::Ref { input: REF_BASE }
    }

    /// `AT*REF` with the emergency bit (cuts the motors when flying; clears an emergency when landed).
    pub fn emergency() -> Self {
        Self::Ref {
            input: REF_BASE | REF_EMERGENCY_BIT,
        }
    }

    /// The command's name after `AT*`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Ref { .. } => "REF",
            Self::Pcmd(_) => "PCMD",
            Self::PcmdMag { .. } => "PCMD_MAG",
            Self::Ftrim => "FTRIM",
            Self::Calib { .. } => "CALIB",
            Self::Config { .. } => "CONFIG",
            Self::ConfigIds { .. } => "CONFIG_IDS",
            Self::Ctrl { .. } => "CTRL",
            Self::Comwdg => "COMWDG",
        }
    }

    /// The command text with sequence number `seq`, terminated by CR. PCMD values are sanitized first, so
    /// nothing non-finite or outside [-1, 1] is ever written.
    pub fn encode(&self, seq: u32) -> String {
        let mut s = format!("AT*{}={seq}", self.name());
        let pcmd = |s: &mut String, p: &Pcmd| {
            let p = p.sanitized();
            let _ = write!(
                s,
                ",{},{},{},{},{}",
                p.flag,
                float_arg(p.roll),
                float_arg(p.pitch),
                float_arg(p.gaz),
                float_arg(p.yaw)
            );
        };
        match self {
            Self::Ref { input } => {
                let _ = write!(s, ",{input}");
            }
            Self::Pcmd(p) => pcmd(&mut s, p),
            Self::PcmdMag {
                pcmd: p,
                psi,
                psi_accuracy,
            } => {
                pcmd(&mut s, p);
                let c = |v: f32| {
                    if v.is_finite() {
                        v.clamp(-1.0, 1.0)
                    } else {
                        0.0
                    }
                };
                let _ = write!(s, ",{},{}", float_arg(c(*psi)), float_arg(c(*psi_accuracy)));
            }
            Self::Ftrim | Self::Comwdg => {}
            Self::Calib { device } => {
                let _ = write!(s, ",{device}");
            }
            Self::Config { key, value } => {
                let _ = write!(s, ",\"{}\",\"{}\"", strip_quotes(key), strip_quotes(value));
            }
            Self::ConfigIds {
                session,
                profile,
                application,
            } => {
                let _ = write!(
                    s,
                    ",\"{}\",\"{}\",\"{}\"",
                    strip_quotes(session),
                    strip_quotes(profile),
                    strip_quotes(application)
                );
            }
            Self::Ctrl { mode, arg } => {
                let _ = write!(s, ",{mode},{arg}");
            }
        }
        s.push('\r');
        s
    }
}

fn strip_quotes(s: &str) -> String {
    s.chars()
        .filter(|&c| c != '"' && c != '\r' && c != '\n')
        .collect()
}

/// A float argument: the decimal signed 32-bit integer whose bits are the IEEE-754 single.
pub fn float_arg(v: f32) -> i32 {
    v.to_bits() as i32
}

/// The float whose bits a decimal integer argument carries.
pub fn float_from_arg(i: i32) -> f32 {
    f32::from_bits(i as u32)
}

/// Encodes commands with one increasing sequence counter (the first command carries 1).
#[derive(Debug, Clone)]
pub struct AtEncoder {
    next_seq: u32,
}

impl Default for AtEncoder {
    fn default() -> Self {
        Self { next_seq: 1 }
    }
}

impl AtEncoder {
    /// The sequence number the next command will carry.
    pub fn next_seq(&self) -> u32 {
        self.next_seq
    }

    /// Encodes `commands` in order into as few datagrams as fit, each at most [`MAX_DATAGRAM`] bytes;
    /// a command is never split across datagrams.
    pub fn encode(&mut self, commands: &[AtCommand]) -> Vec<Vec<u8>> {
        self.encode_datagrams(commands)
            .into_iter()
            .map(|(bytes, _)| bytes)
            .collect()
    }

    /// As [`Self::encode`], each datagram with the commands it carries, as sent ([`AtCommand::as_sent`]).
    pub fn encode_datagrams(&mut self, commands: &[AtCommand]) -> Vec<(Vec<u8>, Vec<AtCommand>)> {
        let mut out = Vec::new();
        let mut current = (Vec::new(), Vec::new());
        for c in commands {
            let text = c.encode(self.next_seq);
            self.next_seq = self.next_seq.wrapping_add(1).max(1);
            if current.0.len() + text.len() > MAX_DATAGRAM && !current.0.is_empty() {
                out.push(std::mem::take(&mut current));
            }
            // A single command is far below the limit (CONFIG strings are bounded by the caller's keys).
            current.0.extend_from_slice(text.as_bytes());
            current.1.push(c.as_sent());
        }
        if !current.0.is_empty() {
            out.push(current);
        }
        out
    }
}

/// Why a command was rejected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AtError {
    /// The datagram is over [`MAX_DATAGRAM`] bytes.
    #[error("datagram of {0} bytes is over the 1024-byte limit")]
    TooLong(usize),
    /// Not UTF-8 text.
    #[error("not text: {0}")]
    NotText(String),
    /// Does not start with `AT*`.
    #[error("expected `AT*NAME=seq,...`, got `{0}`")]
    NoPrefix(String),
    /// No `=` after the name.
    #[error("`{0}`: expected `=` after the command name")]
    NoEquals(String),
    /// Unknown command name.
    #[error("unknown command `AT*{0}`")]
    Unknown(String),
    /// The sequence number is not a decimal u32.
    #[error("AT*{name}: sequence number `{got}` is not a decimal unsigned integer")]
    BadSeq {
        /// Command name.
        name: String,
        /// What was found.
        got: String,
    },
    /// Wrong number of arguments.
    #[error("AT*{name}: expected {expected} arguments after the sequence number, got {got}")]
    ArgCount {
        /// Command name.
        name: String,
        /// Expected count.
        expected: usize,
        /// Found count.
        got: usize,
    },
    /// An argument has the wrong form.
    #[error("AT*{name}: argument {index} `{got}`: expected {expected}")]
    BadArg {
        /// Command name.
        name: String,
        /// 1-based index after the sequence number.
        index: usize,
        /// What was found.
        got: String,
        /// What was expected.
        expected: &'static str,
    },
    /// A quoted string was not closed.
    #[error("AT*{0}: unterminated string")]
    Unterminated(String),
}

/// Splits a datagram into commands (CR or LF terminated; a missing last terminator is accepted) and
/// decodes each: `(seq, command)` or the reason it was rejected.
pub fn decode_datagram(bytes: &[u8]) -> Vec<Result<(u32, AtCommand), AtError>> {
    if bytes.len() > MAX_DATAGRAM {
        return vec![Err(AtError::TooLong(bytes.len()))];
    }
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => return vec![Err(AtError::NotText(e.to_string()))],
    };
    text.split(['\r', '\n'])
        .filter(|l| !l.trim().is_empty())
        .map(decode_command)
        .collect()
}

fn split_args(name: &str, s: &str) -> Result<Vec<String>, AtError> {
    let mut args = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    for c in s.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => args.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    if quoted {
        return Err(AtError::Unterminated(name.to_owned()));
    }
    args.push(cur);
    Ok(args)
}

/// Decodes one command line (without its terminator).
pub fn decode_command(line: &str) -> Result<(u32, AtCommand), AtError> {
    let line = line.trim();
    let rest = line
        .strip_prefix("AT*")
        .ok_or_else(|| AtError::NoPrefix(line.chars().take(40).collect()))?;
    let (name, args) = rest
        .split_once('=')
        .ok_or_else(|| AtError::NoEquals(rest.chars().take(40).collect()))?;
    let known = [
        "REF",
        "PCMD",
        "PCMD_MAG",
        "FTRIM",
        "CALIB",
        "CONFIG",
        "CONFIG_IDS",
        "CTRL",
        "COMWDG",
    ];
    if !known.contains(&name) {
        return Err(AtError::Unknown(name.chars().take(20).collect()));
    }
    let args = split_args(name, args)?;
    let seq = args[0].trim().parse::<u32>().map_err(|_| AtError::BadSeq {
        name: name.into(),
        got: args[0].clone(),
    })?;
    let a = &args[1..];
    let count = |expected: usize| {
        if a.len() == expected {
            Ok(())
        } else {
            Err(AtError::ArgCount {
                name: name.into(),
                expected,
                got: a.len(),
            })
        }
    };
    let int = |i: usize| -> Result<i64, AtError> {
        a[i].trim()
            .parse::<i64>()
            .ok()
            .filter(|v| *v >= i32::MIN as i64 && *v <= u32::MAX as i64)
            .ok_or_else(|| AtError::BadArg {
                name: name.into(),
                index: i + 1,
                got: a[i].clone(),
                expected: "a decimal 32-bit integer",
            })
    };
    let float = |i: usize| -> Result<f32, AtError> {
        let v = a[i]
            .trim()
            .parse::<i32>()
            .map(float_from_arg)
            .map_err(|_| AtError::BadArg {
                name: name.into(),
                index: i + 1,
                got: a[i].clone(),
                expected: "a float as its signed 32-bit integer bits",
            })?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(AtError::BadArg {
                name: name.into(),
                index: i + 1,
                got: a[i].clone(),
                expected: "a finite float",
            })
        }
    };
    let pcmd = |a0: usize| -> Result<Pcmd, AtError> {
        Ok(Pcmd {
            flag: int(a0)? as u32,
            roll: float(a0 + 1)?,
            pitch: float(a0 + 2)?,
            gaz: float(a0 + 3)?,
            yaw: float(a0 + 4)?,
        })
    };
    let cmd = match name {
        "REF" => {
            count(1)?;
            AtCommand::Ref {
                input: int(0)? as u32,
            }
        }
        "PCMD" => {
            count(5)?;
            AtCommand::Pcmd(pcmd(0)?)
        }
        "PCMD_MAG" => {
            count(7)?;
            AtCommand::PcmdMag {
                pcmd: pcmd(0)?,
                psi: float(5)?,
                psi_accuracy: float(6)?,
            }
        }
        "FTRIM" => {
            // Some clients send `AT*FTRIM=seq,`: one empty argument is accepted.
            if !(a.len() == 1 && a[0].is_empty()) {
                count(0)?;
            }
            AtCommand::Ftrim
        }
        "COMWDG" => {
            count(0)?;
            AtCommand::Comwdg
        }
        "CALIB" => {
            count(1)?;
            AtCommand::Calib {
                device: int(0)? as i32,
            }
        }
        "CONFIG" => {
            count(2)?;
            AtCommand::Config {
                key: a[0].clone(),
                value: a[1].clone(),
            }
        }
        "CONFIG_IDS" => {
            count(3)?;
            AtCommand::ConfigIds {
                session: a[0].clone(),
                profile: a[1].clone(),
                application: a[2].clone(),
            }
        }
        "CTRL" => {
            count(2)?;
            AtCommand::Ctrl {
                mode: int(0)? as u32,
                arg: int(1)? as u32,
            }
        }
        _ => unreachable!("checked against the known names"),
    };
    Ok((seq, cmd))
}

/// What a REF input asks for, accepting both the guide's style (base bits set) and bare 0 / 512 / 256.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefRequest {
    /// Take off (bit 9 set).
    TakeOff,
    /// Land (bit 9 clear).
    Land,
    /// Emergency toggle (bit 8 set).
    Emergency,
}

/// Interprets a REF input.
pub fn ref_request(input: u32) -> RefRequest {
    if input & REF_EMERGENCY_BIT != 0 {
        RefRequest::Emergency
    } else if input & REF_TAKEOFF_BIT != 0 {
        RefRequest::TakeOff
    } else {
        RefRequest::Land
    }
}

/// An AT command as a person reads it: the wire form without its sequence number, and what it asks.
pub fn command_text(cmd: &AtCommand) -> String {
    let wire = cmd.encode(0);
    let wire = wire.trim_end_matches('\r');
    // `AT*NAME=0,args` -> `AT*NAME=args`.
    let bare = match wire.split_once('=') {
        Some((name, rest)) => match rest.split_once(',') {
            Some((_, args)) => format!("{name}={args}"),
            None => name.to_owned(),
        },
        None => wire.to_owned(),
    };
    let gloss = match cmd {
        AtCommand::Ref { input } => match ref_request(*input) {
            RefRequest::TakeOff => "take off",
            RefRequest::Land => "land / stay landed",
            RefRequest::Emergency => "emergency (motors off, or its reset)",
        }
        .to_owned(),
        AtCommand::Pcmd(p) | AtCommand::PcmdMag { pcmd: p, .. } => {
            if p.flag & PCMD_PROGRESSIVE != 0 {
                "progressive: the values are flown".to_owned()
            } else {
                "hover in place: values ignored".to_owned()
            }
        }
        AtCommand::Ftrim => "flat trim".to_owned(),
        AtCommand::Config { .. } => "set a configuration key".to_owned(),
        AtCommand::ConfigIds { .. } => "configuration ids".to_owned(),
        AtCommand::Ctrl { mode: 4, .. } => "send the configuration on TCP 5559".to_owned(),
        AtCommand::Ctrl { mode: 5, .. } => "acknowledge".to_owned(),
        AtCommand::Ctrl { .. } => "control mode".to_owned(),
        AtCommand::Comwdg => "reset the watchdog".to_owned(),
        AtCommand::Calib { .. } => "calibrate".to_owned(),
    };
    if matches!(cmd, AtCommand::Pcmd(_) | AtCommand::PcmdMag { .. }) {
        // Only the mode: the values are `commands/*`.
        let name = bare.split('=').next().unwrap_or("AT*PCMD");
        return format!("{name} ({gloss})");
    }
    format!("{bare} ({gloss})")
}
