//! Physical parameters of the vehicle (the paper's Table 1) and the simulation / control settings.

use serde::{Deserialize, Serialize};

/// The AR.Drone's horizontal drag, 1/s: tum_ardrone's identified `c1` (its model `dv/dt = c1 (c2 f - v)`), what
/// the emulator flies and what a lap's planned speed is held to (a real flight in a wind cannot identify it:
/// `docs/real-flight.md`).
pub const DRAG_PER_S: f64 = 0.58;

/// Physical parameters of the PVTOL plant, eqs. 1-3 and the rotor geometry.
///
/// Defaults are the paper's Table 1 for the Parrot AR.Drone, with the thrust bound of section 3.4
/// read as a thrust-to-weight ratio: `u_max = a m g`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicalParams {
    /// Mass m, kg.
    pub mass_kg: f64,
    /// Gravity g, m/s^2.
    pub gravity_mps2: f64,
    /// Rotor lever arm k1 of `tau_theta = k1 (-f1 + f2 + f3 - f4)`, m.
    pub k1_m: f64,
    /// Drag-torque coefficient k2 (yaw; unused in the XZ plane), m.
    pub k2_m: f64,
    /// Moment of inertia about the body x axis (roll), kg m^2.
    pub ixx_kgm2: f64,
    /// Moment of inertia about the body y axis (pitch, eq. 3), kg m^2.
    pub iyy_kgm2: f64,
    /// Moment of inertia about the body z axis (yaw), kg m^2.
    pub izz_kgm2: f64,
    /// Thrust-to-weight ratio a of section 3.4: `u_max = a m g`.
    pub thrust_to_weight: f64,
}

impl Default for PhysicalParams {
    fn default() -> Self {
        // Table 1.
        Self {
            mass_kg: 0.380,
            gravity_mps2: 9.81,
            k1_m: 0.1782,
            k2_m: 0.0290,
            ixx_kgm2: 9.57e-3,
            iyy_kgm2: 18.57e-3,
            izz_kgm2: 25.55e-3,
            thrust_to_weight: 2.5,
        }
    }
}

impl PhysicalParams {
    /// Maximum total thrust `u_max = a m g`, N.
    pub fn u_max_n(&self) -> f64 {
        self.thrust_to_weight * self.mass_kg * self.gravity_mps2
    }

    /// Maximum pitch torque with two rotors at full thrust and two at none: `2 k1 u_max / 4`, N m.
    pub fn tau_max_nm(&self) -> f64 {
        2.0 * self.k1_m * self.u_max_n() / 4.0
    }

    /// Every field with its name, for validation and display.
    pub fn fields(&self) -> [(&'static str, f64); 8] {
        [
            ("mass_kg", self.mass_kg),
            ("gravity_mps2", self.gravity_mps2),
            ("k1_m", self.k1_m),
            ("k2_m", self.k2_m),
            ("ixx_kgm2", self.ixx_kgm2),
            ("iyy_kgm2", self.iyy_kgm2),
            ("izz_kgm2", self.izz_kgm2),
            ("thrust_to_weight", self.thrust_to_weight),
        ]
    }

    /// The range each field may take, as `fields` orders them: rotorcraft from a 10 g toy to a 100 kg
    /// lifter, gravity from a small moon's to beyond Jupiter's (24.8 m/s^2), thrust up to 20 weights.
    pub const RANGES: [(f64, f64); 8] = [
        (0.01, 100.0),
        (0.1, 100.0),
        (1e-3, 10.0),
        (1e-3, 10.0),
        (1e-7, 100.0),
        (1e-7, 100.0),
        (1e-7, 100.0),
        (1.0, 20.0),
    ];

    /// Checks that every parameter is finite and within [`Self::RANGES`], and that the thrust bound exceeds
    /// the weight.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        for ((name, v), (lo, hi)) in self.fields().into_iter().zip(Self::RANGES) {
            if !v.is_finite() || v <= 0.0 {
                return Err((
                    name,
                    format!(
                        "expected a finite number > 0, got {}",
                        crate::text::number(v)
                    ),
                ));
            }
            if v < lo || v > hi {
                return Err((
                    name,
                    format!(
                        "expected a number from {} to {}, got {}",
                        crate::text::number(lo),
                        crate::text::number(hi),
                        crate::text::number(v)
                    ),
                ));
            }
        }
        if self.thrust_to_weight <= 1.0 {
            return Err((
                "thrust_to_weight",
                format!(
                    "expected a thrust-to-weight ratio above 1 (the drone must be able to lift itself), got {}",
                    self.thrust_to_weight
                ),
            ));
        }
        Ok(())
    }
}

/// Rates and limits of the simulation and of the controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlSettings {
    /// Controller rate, Hz (the plant input is held constant between ticks).
    pub rate_hz: f64,
    /// Fixed RK4 physics step, s.
    pub physics_step_s: f64,
    /// Bound on the desired pitch theta_d, degrees.
    pub theta_max_deg: f64,
    /// Natural frequency of the critically damped filter that yields theta_d and its two derivatives, rad/s.
    pub pitch_filter_rad_s: f64,
    /// Bound on the filtered thetadot_d, rad/s.
    pub thetadot_d_max_rad_s: f64,
    /// Bound on the filtered thetaddot_d, rad/s^2.
    pub thetaddot_d_max_rad_s2: f64,
    /// The control law of a 3-D flight: the switch (turn, then the XZ PVTOL law) or the full-state law.
    #[serde(skip_serializing_if = "ControlLaw::is_switching")]
    pub law: ControlLaw,
    /// The full-state law's drag compensation, 1/s: `eta_x, eta_y += K_v v`, cancelling the identified
    /// model's damping `xdd = F(psi) K_u u - K_v xd` (a dynamic compensator). 0 (the default): none, as the
    /// paper's law; the AR.Drone 2.0's identified drag is 0.58 ([`DRAG_PER_S`]).
    #[serde(skip_serializing_if = "is_zero")]
    pub drag_compensation_per_s: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The control law that flies a mission (the paper's section 5 names both for 3-D).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ControlLaw {
    /// Yaw, then the XZ PVTOL law along the heading (ALIGN / TRANSLATE), with its dwell-time certificate.
    #[default]
    Switching,
    /// One law over x, y, z and psi at once (`control::full_state`): no stop to turn.
    FullState,
}

impl ControlLaw {
    /// Its name, as `[control] law` and `--law` take it.
    pub fn name(self) -> &'static str {
        match self {
            ControlLaw::Switching => "switching",
            ControlLaw::FullState => "full-state",
        }
    }

    /// Whether it is the switch (the default).
    pub fn is_switching(&self) -> bool {
        *self == ControlLaw::Switching
    }
}

impl Default for ControlSettings {
    fn default() -> Self {
        Self {
            rate_hz: 200.0,
            physics_step_s: 1e-3,
            // The AR.Drone's default `control:euler_angle_max` (12 degrees).
            theta_max_deg: 12.0,
            pitch_filter_rad_s: 20.0,
            thetadot_d_max_rad_s: 2.0,
            thetaddot_d_max_rad_s2: 20.0,
            law: ControlLaw::Switching,
            drag_compensation_per_s: 0.0,
        }
    }
}

impl ControlSettings {
    /// The control rates a mission may ask, Hz: from 20 (the drone's own attitude loop needs commands at
    /// least this often; navdata demo comes at 15 Hz, full at 200 Hz) to 1000 (five times the navdata rate:
    /// beyond it a tick has no new measurement and the recording grows for nothing).
    pub const RATE_HZ: (f64, f64) = (20.0, 1000.0);

    /// Bound on theta_d, rad.
    pub fn theta_max_rad(&self) -> f64 {
        self.theta_max_deg.to_radians()
    }

    /// Control period in integer nanoseconds (the simulation clock).
    pub fn control_period_ns(&self) -> i64 {
        (1e9 / self.rate_hz).round() as i64
    }

    /// Physics step in integer nanoseconds.
    pub fn physics_step_ns(&self) -> i64 {
        (self.physics_step_s * 1e9).round() as i64
    }

    /// Checks ranges: positive finite rates, a physics step no longer than the control period,
    /// and theta_max inside (0, 90) degrees.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let all = [
            ("rate_hz", self.rate_hz),
            ("physics_step_s", self.physics_step_s),
            ("theta_max_deg", self.theta_max_deg),
            ("pitch_filter_rad_s", self.pitch_filter_rad_s),
            ("thetadot_d_max_rad_s", self.thetadot_d_max_rad_s),
            ("thetaddot_d_max_rad_s2", self.thetaddot_d_max_rad_s2),
        ];
        for (name, v) in all {
            if !v.is_finite() || v <= 0.0 {
                return Err((
                    name,
                    format!(
                        "expected a finite number > 0, got {}",
                        crate::text::number(v)
                    ),
                ));
            }
        }
        let kv = self.drag_compensation_per_s;
        if !kv.is_finite() || !(0.0..=5.0).contains(&kv) {
            return Err((
                "drag_compensation_per_s",
                format!(
                    "expected a drag from 0 to 5 1/s (the AR.Drone 2.0's identified one is {DRAG_PER_S}), got {}",
                    crate::text::number(kv)
                ),
            ));
        }
        if self.theta_max_deg >= 90.0 {
            return Err((
                "theta_max_deg",
                format!(
                    "expected less than 90 degrees (eq. 7 divides by cos theta), got {}",
                    self.theta_max_deg
                ),
            ));
        }
        if !(Self::RATE_HZ.0..=Self::RATE_HZ.1).contains(&self.rate_hz) {
            return Err((
                "rate_hz",
                format!(
                    "expected a control rate from {} to {} Hz, got {}",
                    Self::RATE_HZ.0,
                    Self::RATE_HZ.1,
                    crate::text::number(self.rate_hz)
                ),
            ));
        }
        // Each rate below caps what the filtered reference pitch can ask; a bound beyond the physical is a
        // typo that would make the filter and its limits mean nothing.
        for (name, v, hi) in [
            ("pitch_filter_rad_s", self.pitch_filter_rad_s, 1e4),
            ("thetadot_d_max_rad_s", self.thetadot_d_max_rad_s, 1e4),
            ("thetaddot_d_max_rad_s2", self.thetaddot_d_max_rad_s2, 1e6),
        ] {
            if v > hi {
                return Err((
                    name,
                    format!(
                        "expected at most {}, got {}",
                        crate::text::number(hi),
                        crate::text::number(v)
                    ),
                ));
            }
        }
        if self.physics_step_ns() < 1_000 || self.physics_step_ns() > self.control_period_ns() {
            return Err((
                "physics_step_s",
                format!(
                    "expected between 1 us and the control period ({} s), got {}",
                    1.0 / self.rate_hz,
                    self.physics_step_s
                ),
            ));
        }
        Ok(())
    }
}

/// What the station sets on the drone before flight (the mission's `[drone]` table, or a drone profile given
/// with `--drone-config`), in the drone's own units and under its own key names (`control:<key>`). Defaults
/// and ranges are the AR.Drone's (docs/protocol.md); the input conversion divides by the values the drone
/// confirms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DroneConfig {
    /// `control:euler_angle_max`, rad: the tilt of a full pitch or roll command (default 0.2094, 12 deg;
    /// the drone takes 0 to 0.52).
    pub euler_angle_max: f64,
    /// `control:control_vz_max`, mm/s: the climb rate of a full gaz command (default 700; 200 to 2000).
    pub control_vz_max: f64,
    /// `control:control_yaw`, rad/s: the yaw rate of a full yaw command (default 1.745; 0.7 to 6.11).
    pub control_yaw: f64,
    /// `control:altitude_max`, mm: the drone's ceiling (default 3000; 500 to 100000, which means none).
    pub altitude_max: f64,
    /// `control:outdoor`: the drone's own loops tuned for wind (default false).
    pub outdoor: bool,
    /// `control:flight_without_shell`: the hull is off (default false).
    pub flight_without_shell: bool,
    /// `network:owner_mac`, set on the ground only: `pair = true` pairs the drone with this station's network
    /// interface, `pair = "aa:bb:cc:dd:ee:ff"` with that MAC address, `pair = false` unpairs it (sends
    /// `00:00:00:00:00:00`); absent, the station leaves it as it is.
    #[serde(skip_serializing_if = "Pairing::is_leave")]
    pub pair: Pairing,
    /// `video:video_codec`: what the camera streams (`"h264_360p"`, 0x81, the default of an AR.Drone 2.0;
    /// `"h264_720p"`, 0x83; `"mpeg4_360p"`, 0x80, which the station does not show); absent, left as it is.
    /// Set in a multiconfiguration session, as the drone takes it only there.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub video_codec: Option<CameraCodec>,
    /// `video:codec_fps`: the camera's frames per second (1 to 30; the drone's default 30); absent, left as it
    /// is. Set in a multiconfiguration session.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub video_fps: Option<u32>,
    /// `video:bitrate`, kbit/s (250 to 4000); absent, left as it is. Set in a multiconfiguration session.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub video_bitrate_kbps: Option<u32>,
    /// `video:video_channel`: which camera streams, `"front"` (0) or `"bottom"` (1, the SDK's values);
    /// absent, left as it is. The read-back says which camera the drone reports.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera: Option<Camera>,
}

/// The drone's two cameras, as `video:video_channel` chooses them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Camera {
    /// The front camera (HD, 92 deg diagonal).
    #[default]
    Front,
    /// The bottom camera (QVGA, 64 deg diagonal), looking down.
    Bottom,
}

impl Camera {
    /// The value the station sends: the SDK's `ZAP_CHANNEL_HORI` 0 and `ZAP_CHANNEL_VERT` 1.
    pub fn channel(self) -> u32 {
        match self {
            Camera::Front => 0,
            Camera::Bottom => 1,
        }
    }

    /// Its name: "front", "bottom".
    pub fn name(self) -> &'static str {
        match self {
            Camera::Front => "front",
            Camera::Bottom => "bottom",
        }
    }

    /// What a `video:video_channel` value means: the camera streamed and the words for it. Clients
    /// disagree: the SDK sends 0 and 1; node-ar-drone's documentation uses 3 for the bottom camera (the
    /// AR.Drone 1.0's "large bottom picture, small front inset", which the 2.0 shows as the bottom camera); 2
    /// is the 1.0's front picture with a bottom inset; 4 asks for the next channel and is never reported.
    pub fn of_channel(value: u32) -> Option<(Camera, &'static str)> {
        match value {
            0 => Some((Camera::Front, "the front camera")),
            1 => Some((Camera::Bottom, "the bottom camera")),
            2 => Some((
                Camera::Front,
                "the front camera (channel 2: the AR.Drone 1.0's front picture with a bottom inset)",
            )),
            3 => Some((
                Camera::Bottom,
                "the bottom camera (channel 3, node-ar-drone's value: the AR.Drone 1.0's bottom picture \
                 with a front inset)",
            )),
            _ => None,
        }
    }
}

/// The camera's codec, as `video:video_codec` names it (the SDK's `codec_type_t`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CameraCodec {
    /// `H264_360P_CODEC`, 0x81: 640x360 H.264, the AR.Drone 2.0's default.
    #[serde(rename = "h264_360p")]
    H264_360p,
    /// `H264_720P_CODEC`, 0x83: 1280x720 H.264.
    #[serde(rename = "h264_720p")]
    H264_720p,
    /// `MP4_360P_CODEC`, 0x80: 640x360 MPEG-4 part 2 (not shown by the station).
    #[serde(rename = "mpeg4_360p")]
    Mpeg4_360p,
}

impl CameraCodec {
    /// The value sent.
    pub fn value(self) -> u32 {
        match self {
            CameraCodec::H264_360p => 0x81,
            CameraCodec::H264_720p => 0x83,
            CameraCodec::Mpeg4_360p => 0x80,
        }
    }
}

/// What the station does with the drone's `network:owner_mac`, the AR.Drone's own protection against a second
/// client: a paired drone takes commands from that MAC address only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pairing {
    /// Leave it as it is (the default).
    #[default]
    Leave,
    /// Pair with this station's interface to the drone.
    Station,
    /// Pair with this MAC address.
    Mac([u8; 6]),
    /// Unpair: `00:00:00:00:00:00`.
    Unpair,
}

impl Pairing {
    /// The value that means unpaired.
    pub const UNPAIRED: &'static str = "00:00:00:00:00:00";

    /// Whether the station leaves `network:owner_mac` alone.
    pub fn is_leave(&self) -> bool {
        *self == Pairing::Leave
    }

    /// A MAC address as the drone writes it: six lower-case hex pairs with colons.
    pub fn mac_text(mac: [u8; 6]) -> String {
        mac.map(|b| format!("{b:02x}")).join(":")
    }

    /// Reads `aa:bb:cc:dd:ee:ff` (or with dashes): a unicast address that is not all zeros.
    pub fn parse_mac(text: &str) -> Result<[u8; 6], String> {
        let expected = || {
            format!(
                "expected a MAC address such as \"02:1a:2b:3c:4d:5e\", true (this station's) or false (unpair), got \"{}\"",
                crate::text::clip(text)
            )
        };
        let parts: Vec<&str> = text.trim().split([':', '-']).collect();
        let mut mac = [0u8; 6];
        if parts.len() != 6 {
            return Err(expected());
        }
        for (m, p) in mac.iter_mut().zip(&parts) {
            if p.len() != 2 {
                return Err(expected());
            }
            *m = u8::from_str_radix(p, 16).map_err(|_| expected())?;
        }
        if mac == [0; 6] {
            return Err(format!(
                "{} means unpaired to the drone: write pair = false to unpair",
                Self::UNPAIRED
            ));
        }
        if mac[0] & 1 == 1 {
            return Err(format!(
                "{} is a multicast address, not a station's: expected the MAC of a network interface",
                Self::mac_text(mac)
            ));
        }
        Ok(mac)
    }
}

impl Serialize for Pairing {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Pairing::Leave => s.serialize_none(),
            Pairing::Station => s.serialize_bool(true),
            Pairing::Unpair => s.serialize_bool(false),
            Pairing::Mac(m) => s.serialize_str(&Self::mac_text(*m)),
        }
    }
}

impl<'de> Deserialize<'de> for Pairing {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Pairing;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("true (pair with this station), false (unpair) or a MAC address such as \"02:1a:2b:3c:4d:5e\"")
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<Pairing, E> {
                Ok(if v { Pairing::Station } else { Pairing::Unpair })
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Pairing, E> {
                Pairing::parse_mac(v).map(Pairing::Mac).map_err(E::custom)
            }
            fn visit_unit<E: serde::de::Error>(self) -> Result<Pairing, E> {
                Ok(Pairing::Leave)
            }
            fn visit_none<E: serde::de::Error>(self) -> Result<Pairing, E> {
                Ok(Pairing::Leave)
            }
        }
        d.deserialize_any(V)
    }
}

impl Default for DroneConfig {
    fn default() -> Self {
        Self {
            euler_angle_max: 0.2094,
            control_vz_max: 700.0,
            control_yaw: 1.745,
            altitude_max: 3000.0,
            outdoor: false,
            flight_without_shell: false,
            pair: Pairing::Leave,
            video_codec: None,
            video_fps: None,
            video_bitrate_kbps: None,
            camera: None,
        }
    }
}

impl DroneConfig {
    /// Whether a multiconfiguration session is needed: the codec, its frame rate and its bitrate are taken
    /// only in one.
    pub fn needs_session(&self) -> bool {
        self.video_codec.is_some() || self.video_fps.is_some() || self.video_bitrate_kbps.is_some()
    }

    /// The least `control:euler_angle_max` accepted, rad: 0.001 (0.06 deg) is the smallest that its
    /// six-decimal text carries to 0.1 %.
    pub const EULER_ANGLE_MIN_RAD: f64 = 0.001;

    /// The numeric settings with the ranges the drone accepts: (key, value, lowest, highest).
    pub fn ranges(&self) -> [(&'static str, f64, f64, f64); 4] {
        [
            ("euler_angle_max", self.euler_angle_max, 0.0, 0.52),
            ("control_vz_max", self.control_vz_max, 200.0, 2000.0),
            ("control_yaw", self.control_yaw, 0.7, 6.11),
            ("altitude_max", self.altitude_max, 500.0, 100_000.0),
        ]
    }

    /// Checks every value is finite and within what the drone accepts (a drone clamps what it does not
    /// accept, which the station would then find only at the read-back).
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        for (key, v, lo, hi) in self.ranges() {
            if !v.is_finite() || v < lo || v > hi {
                return Err((
                    key,
                    format!(
                        "expected a number from {lo} to {hi}, got {}",
                        crate::text::number(v)
                    ),
                ));
            }
        }
        let video = [
            ("video_fps", self.video_fps, 1, 30),
            ("video_bitrate_kbps", self.video_bitrate_kbps, 250, 4000),
        ];
        for (key, v, lo, hi) in video {
            if let Some(v) = v
                && !(lo..=hi).contains(&v)
            {
                return Err((
                    key,
                    format!("expected a whole number from {lo} to {hi}, got {v}"),
                ));
            }
        }
        if self.euler_angle_max < Self::EULER_ANGLE_MIN_RAD {
            return Err((
                "euler_angle_max",
                format!(
                    "expected a tilt limit of at least {} rad (the input conversion divides by it, and it is \
                     sent with six decimals), got {}",
                    Self::EULER_ANGLE_MIN_RAD,
                    crate::text::number(self.euler_angle_max)
                ),
            ));
        }
        Ok(())
    }
}

/// The electrical power model of the AR.Drone 2.0 and its battery (see `model::electrical_power_w`).
///
/// Published figures: a 1000 mAh, 11.1 V three-cell battery (11.1 Wh) rated for about 12 minutes of flight,
/// i.e. about 55 W in hover. Assumed: sea-level air, 0.1 m rotor radius (the 8-inch propellers), a figure of
/// merit of 0.5 (small rotors: 0.4 to 0.6) and 5 W for the avionics (computer, Wi-Fi, cameras, sensors).
/// The motor and ESC efficiency is what makes the hover of Table 1's mass draw [`Self::HOVER_W`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PowerParams {
    /// Air density rho, kg/m^3.
    pub air_density_kgm3: f64,
    /// Rotor radius, m (disk area `A = pi r^2`).
    pub rotor_radius_m: f64,
    /// Rotor figure of merit: ideal induced power over shaft power in hover.
    pub figure_of_merit: f64,
    /// Motor and ESC efficiency: shaft power over electrical power.
    pub motor_efficiency: f64,
    /// Constant electrical load of the avionics, W.
    pub avionics_w: f64,
    /// Battery energy when full, Wh.
    pub battery_wh: f64,
}

impl PowerParams {
    /// The AR.Drone 2.0's hover power the model is calibrated to, W (11.1 Wh over about 12 minutes).
    pub const HOVER_W: f64 = 55.0;
    /// Its battery: 1000 mAh at 11.1 V, Wh.
    pub const BATTERY_WH: f64 = 11.1;

    /// Disk area of one rotor, m^2.
    pub fn disk_area_m2(&self) -> f64 {
        std::f64::consts::PI * self.rotor_radius_m * self.rotor_radius_m
    }
}

impl Default for PowerParams {
    fn default() -> Self {
        let mut p = Self {
            air_density_kgm3: 1.225,
            rotor_radius_m: 0.1,
            figure_of_merit: 0.5,
            motor_efficiency: 1.0,
            avionics_w: 5.0,
            battery_wh: Self::BATTERY_WH,
        };
        // Calibration: Table 1's mass in hover draws HOVER_W. Ideal induced power per rotor in hover,
        // f sqrt(f / (2 rho A)), with f = m g / 4.
        let table1 = PhysicalParams::default();
        let f = table1.mass_kg * table1.gravity_mps2 / 4.0;
        let induced = 4.0 * f * (f / (2.0 * p.air_density_kgm3 * p.disk_area_m2())).sqrt();
        p.motor_efficiency = induced / (p.figure_of_merit * (Self::HOVER_W - p.avionics_w));
        p
    }
}
