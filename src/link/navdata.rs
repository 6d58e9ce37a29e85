//! Navdata (UDP 5554): header, the 32 named state bits, sequence, vision flag and options (the demo option in
//! full, the time option, unknown options kept as raw bytes), checksum verified. Errors, never panics, for
//! any malformed packet. The encoder writes what the emulated drone sends.

/// Navdata header magic.
pub const HEADER: u32 = 0x5566_7788;
/// Header some drones and clients use too; accepted.
pub const HEADER_ALT: u32 = 0x5566_7789;
/// Largest navdata packet.
pub const MAX_PACKET: usize = 4096;
/// Demo option tag.
pub const TAG_DEMO: u16 = 0;
/// Time option tag.
pub const TAG_TIME: u16 = 1;
/// Checksum option tag.
pub const TAG_CHECKSUM: u16 = 0xFFFF;
/// Size of the demo option, including its tag and size.
pub const DEMO_SIZE: usize = 148;

/// Declares [`StateBit`] and [`STATE_BIT_NAMES`] from one list, so that they cannot disagree.
macro_rules! state_bits {
    ($($variant:ident = $bit:literal, $name:literal;)*) => {
        /// Named drone state bits (the discriminant is the bit number).
        #[allow(missing_docs)]
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[repr(u8)]
        pub enum StateBit {
            $($variant = $bit,)*
        }

        /// The 32 drone state bits' names, by bit number.
        pub const STATE_BIT_NAMES: [&str; 32] = [$($name,)*];

        impl StateBit {
            /// Every bit, by bit number.
            pub const ALL: [StateBit; 32] = [$(StateBit::$variant,)*];
        }
    };
}

state_bits! {
    Flying = 0, "flying";
    Video = 1, "video";
    Vision = 2, "vision";
    ControlAlgorithm = 3, "control_algorithm";
    AltitudeControl = 4, "altitude_control";
    UserFeedback = 5, "user_feedback";
    CommandAck = 6, "command_ack";
    CameraReady = 7, "camera_ready";
    Travelling = 8, "travelling";
    UsbReady = 9, "usb_ready";
    NavdataDemo = 10, "navdata_demo";
    NavdataBootstrap = 11, "navdata_bootstrap";
    MotorsProblem = 12, "motors_problem";
    CommunicationLost = 13, "communication_lost";
    SoftwareFault = 14, "software_fault";
    BatteryLow = 15, "battery_low";
    UserEmergencyLanding = 16, "user_emergency_landing";
    TimerElapsed = 17, "timer_elapsed";
    MagnetometerNeedsCalibration = 18, "magnetometer_needs_calibration";
    AnglesOutOfRange = 19, "angles_out_of_range";
    TooMuchWind = 20, "too_much_wind";
    UltrasoundDeaf = 21, "ultrasound_deaf";
    CutoutDetected = 22, "cutout_detected";
    PicVersionOk = 23, "pic_version_ok";
    AtCodecThreadOn = 24, "at_codec_thread_on";
    NavdataThreadOn = 25, "navdata_thread_on";
    VideoThreadOn = 26, "video_thread_on";
    AcquisitionThreadOn = 27, "acquisition_thread_on";
    ControlWatchdog = 28, "control_watchdog";
    AdcWatchdog = 29, "adc_watchdog";
    ComWatchdog = 30, "com_watchdog";
    Emergency = 31, "emergency";
}

impl StateBit {
    /// The bit's name (as in the protocol's `ARDRONE_*_MASK`, in snake case).
    pub fn name(self) -> &'static str {
        STATE_BIT_NAMES[self as usize]
    }
}

/// The 32-bit drone state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DroneState(pub u32);

impl DroneState {
    /// Whether a bit is set.
    pub fn get(self, bit: StateBit) -> bool {
        self.0 & (1 << bit as u8) != 0
    }

    /// Sets or clears a bit.
    pub fn set(&mut self, bit: StateBit, on: bool) {
        if on {
            self.0 |= 1 << bit as u8;
        } else {
            self.0 &= !(1 << bit as u8);
        }
    }

    /// The names of the set bits.
    pub fn names(self) -> Vec<&'static str> {
        (0..32)
            .filter(|i| self.0 & (1 << i) != 0)
            .map(|i| STATE_BIT_NAMES[i])
            .collect()
    }
}

/// Major control states (high 16 bits of `ctrl_state`).
#[allow(missing_docs)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u16)]
pub enum ControlState {
    Default = 0,
    Init = 1,
    Landed = 2,
    Flying = 3,
    Hovering = 4,
    Test = 5,
    TakingOff = 6,
    GoingToFixPoint = 7,
    Landing = 8,
    Looping = 9,
}

impl ControlState {
    /// From the major state number.
    pub fn from_major(v: u16) -> Option<Self> {
        use ControlState::*;
        [
            Default,
            Init,
            Landed,
            Flying,
            Hovering,
            Test,
            TakingOff,
            GoingToFixPoint,
            Landing,
            Looping,
        ]
        .get(v as usize)
        .copied()
    }

    /// As a `ctrl_state` word with minor state 0.
    pub fn ctrl_state(self) -> u32 {
        (self as u32) << 16
    }

    /// The state in words, as the operator reads it: `landed`, `taking off`, ...
    pub fn name(self) -> &'static str {
        use ControlState::*;
        match self {
            Default => "default",
            Init => "initialising",
            Landed => "landed",
            Flying => "flying",
            Hovering => "hovering",
            Test => "test",
            TakingOff => "taking off",
            GoingToFixPoint => "going to a fix point",
            Landing => "landing",
            Looping => "looping",
        }
    }
}

impl std::fmt::Display for ControlState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The demo option (tag 0, 148 bytes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavdataDemo {
    /// High 16 bits major control state, low 16 bits minor.
    pub ctrl_state: u32,
    /// Battery, percent.
    pub battery_percent: u32,
    /// Pitch, millidegrees (drone convention: + nose up).
    pub theta_mdeg: f32,
    /// Roll, millidegrees.
    pub phi_mdeg: f32,
    /// Yaw, millidegrees.
    pub psi_mdeg: f32,
    /// Altitude, mm.
    pub altitude_mm: i32,
    /// Body-frame velocity x (forward), mm/s.
    pub vx_mmps: f32,
    /// Body-frame velocity y, mm/s.
    pub vy_mmps: f32,
    /// Vertical velocity, mm/s.
    pub vz_mmps: f32,
    /// Video frame counter.
    pub num_frames: u32,
    /// Detection and camera matrices (bytes 44..148 of the option), kept as they came.
    pub detection: [u8; DEMO_SIZE - 44],
}

impl Default for NavdataDemo {
    fn default() -> Self {
        Self {
            ctrl_state: 0,
            battery_percent: 0,
            theta_mdeg: 0.0,
            phi_mdeg: 0.0,
            psi_mdeg: 0.0,
            altitude_mm: 0,
            vx_mmps: 0.0,
            vy_mmps: 0.0,
            vz_mmps: 0.0,
            num_frames: 0,
            detection: [0; DEMO_SIZE - 44],
        }
    }
}

impl NavdataDemo {
    /// The major control state, if known.
    pub fn control_state(&self) -> Option<ControlState> {
        ControlState::from_major((self.ctrl_state >> 16) as u16)
    }
}

/// The time option (tag 1): top 11 bits seconds, low 21 bits microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NavdataTime(pub u32);

impl NavdataTime {
    /// From seconds.
    pub fn from_secs(t: f64) -> Self {
        let s = (t.max(0.0).floor() as u32) & 0x7FF;
        let us = (((t.max(0.0) - t.max(0.0).floor()) * 1e6) as u32).min(999_999);
        Self((s << 21) | us)
    }

    /// As seconds.
    pub fn secs(self) -> f64 {
        (self.0 >> 21) as f64 + (self.0 & 0x1F_FFFF) as f64 * 1e-6
    }
}

/// An option this codec does not decode, kept whole.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawOption {
    /// Tag.
    pub tag: u16,
    /// Payload (after tag and size).
    pub payload: Vec<u8>,
}

/// A navdata packet.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Navdata {
    /// Header magic as received.
    pub header: u32,
    /// Drone state bits.
    pub state: DroneState,
    /// Sequence number.
    pub sequence: u32,
    /// Vision flag.
    pub vision_defined: u32,
    /// Demo option.
    pub demo: Option<NavdataDemo>,
    /// Time option.
    pub time: Option<NavdataTime>,
    /// Other options, in order.
    pub unknown: Vec<RawOption>,
}

/// Why a packet was rejected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NavdataError {
    /// Shorter than header + state + sequence + vision + checksum.
    #[error("packet of {0} bytes is shorter than the 24-byte minimum")]
    TooShort(usize),
    /// Over [`MAX_PACKET`].
    #[error("packet of {0} bytes is over the 4096-byte maximum")]
    TooLong(usize),
    /// Wrong magic.
    #[error("bad header 0x{0:08x}, expected 0x55667788")]
    BadHeader(u32),
    /// An option's size is under 4.
    #[error("option at byte {offset} (tag {tag}) has size {size}, under the minimum of 4")]
    OptionTooSmall {
        /// Offset of the option.
        offset: usize,
        /// Its tag.
        tag: u16,
        /// Its size.
        size: u16,
    },
    /// An option runs past the end.
    #[error(
        "option at byte {offset} (tag {tag}) of size {size} runs past the end of the {len}-byte packet"
    )]
    OptionPastEnd {
        /// Offset.
        offset: usize,
        /// Tag.
        tag: u16,
        /// Size.
        size: u16,
        /// Packet length.
        len: usize,
    },
    /// The demo option is not 148 bytes.
    #[error("demo option of size {0}, expected 148")]
    BadDemoSize(u16),
    /// The time option is not 8 bytes.
    #[error("time option of size {0}, expected 8")]
    BadTimeSize(u16),
    /// No checksum option.
    #[error("no checksum option")]
    MissingChecksum,
    /// The checksum option's size is not 8.
    #[error("checksum option of size {0}, expected 8")]
    BadChecksumSize(u16),
    /// Checksum mismatch.
    #[error("checksum 0x{got:08x} does not match the computed 0x{computed:08x}")]
    Checksum {
        /// In the packet.
        got: u32,
        /// Computed.
        computed: u32,
    },
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}

fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}

fn f32_at(b: &[u8], i: usize) -> f32 {
    f32::from_bits(u32_at(b, i))
}

/// Sum of all bytes, the navdata checksum.
pub fn checksum(bytes: &[u8]) -> u32 {
    bytes.iter().fold(0u32, |s, &b| s.wrapping_add(b as u32))
}

/// Parses a navdata packet.
pub fn parse(b: &[u8]) -> Result<Navdata, NavdataError> {
    if b.len() > MAX_PACKET {
        return Err(NavdataError::TooLong(b.len()));
    }
    if b.len() < 24 {
        return Err(NavdataError::TooShort(b.len()));
    }
    let header = u32_at(b, 0);
    if header != HEADER && header != HEADER_ALT {
        return Err(NavdataError::BadHeader(header));
    }
    let mut nd = Navdata {
        header,
        state: DroneState(u32_at(b, 4)),
        sequence: u32_at(b, 8),
        vision_defined: u32_at(b, 12),
        ..Default::default()
    };
    let mut off = 16;
    loop {
        if off + 4 > b.len() {
            return Err(NavdataError::MissingChecksum);
        }
        let tag = u16_at(b, off);
        let size = u16_at(b, off + 2);
        if size < 4 {
            return Err(NavdataError::OptionTooSmall {
                offset: off,
                tag,
                size,
            });
        }
        if off + size as usize > b.len() {
            return Err(NavdataError::OptionPastEnd {
                offset: off,
                tag,
                size,
                len: b.len(),
            });
        }
        let opt = &b[off..off + size as usize];
        match tag {
            TAG_CHECKSUM => {
                if size != 8 {
                    return Err(NavdataError::BadChecksumSize(size));
                }
                let got = u32_at(opt, 4);
                let computed = checksum(&b[..off]);
                if got != computed {
                    return Err(NavdataError::Checksum { got, computed });
                }
                return Ok(nd);
            }
            TAG_DEMO => {
                if size as usize != DEMO_SIZE {
                    return Err(NavdataError::BadDemoSize(size));
                }
                let mut detection = [0u8; DEMO_SIZE - 44];
                detection.copy_from_slice(&opt[44..DEMO_SIZE]);
                nd.demo = Some(NavdataDemo {
                    ctrl_state: u32_at(opt, 4),
                    battery_percent: u32_at(opt, 8),
                    theta_mdeg: f32_at(opt, 12),
                    phi_mdeg: f32_at(opt, 16),
                    psi_mdeg: f32_at(opt, 20),
                    altitude_mm: u32_at(opt, 24) as i32,
                    vx_mmps: f32_at(opt, 28),
                    vy_mmps: f32_at(opt, 32),
                    vz_mmps: f32_at(opt, 36),
                    num_frames: u32_at(opt, 40),
                    detection,
                });
            }
            TAG_TIME => {
                if size != 8 {
                    return Err(NavdataError::BadTimeSize(size));
                }
                nd.time = Some(NavdataTime(u32_at(opt, 4)));
            }
            _ => nd.unknown.push(RawOption {
                tag,
                payload: opt[4..].to_vec(),
            }),
        }
        off += size as usize;
    }
}

fn put_option(out: &mut Vec<u8>, tag: u16, payload: &[u8]) {
    out.extend_from_slice(&tag.to_le_bytes());
    out.extend_from_slice(&((payload.len() + 4) as u16).to_le_bytes());
    out.extend_from_slice(payload);
}

/// Encodes a packet: header, state, sequence, vision flag, demo, time and other options, checksum.
pub fn encode(nd: &Navdata) -> Vec<u8> {
    let mut out = Vec::with_capacity(24 + DEMO_SIZE + 8);
    out.extend_from_slice(&nd.header.to_le_bytes());
    out.extend_from_slice(&nd.state.0.to_le_bytes());
    out.extend_from_slice(&nd.sequence.to_le_bytes());
    out.extend_from_slice(&nd.vision_defined.to_le_bytes());
    if let Some(d) = &nd.demo {
        let mut p = Vec::with_capacity(DEMO_SIZE - 4);
        for w in [
            d.ctrl_state,
            d.battery_percent,
            d.theta_mdeg.to_bits(),
            d.phi_mdeg.to_bits(),
            d.psi_mdeg.to_bits(),
            d.altitude_mm as u32,
        ] {
            p.extend_from_slice(&w.to_le_bytes());
        }
        for w in [
            d.vx_mmps.to_bits(),
            d.vy_mmps.to_bits(),
            d.vz_mmps.to_bits(),
            d.num_frames,
        ] {
            p.extend_from_slice(&w.to_le_bytes());
        }
        p.extend_from_slice(&d.detection);
        put_option(&mut out, TAG_DEMO, &p);
    }
    if let Some(t) = nd.time {
        put_option(&mut out, TAG_TIME, &t.0.to_le_bytes());
    }
    for o in &nd.unknown {
        put_option(&mut out, o.tag, &o.payload);
    }
    let sum = checksum(&out);
    put_option(&mut out, TAG_CHECKSUM, &sum.to_le_bytes());
    out
}

/// A bootstrap packet: header, state, sequence, vision flag and checksum only (24 bytes).
pub fn encode_bootstrap(state: DroneState, sequence: u32) -> Vec<u8> {
    encode(&Navdata {
        header: HEADER,
        state,
        sequence,
        ..Default::default()
    })
}
