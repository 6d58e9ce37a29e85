//! The recording's schema: every entity path a flight writes, with the unit of its values. The writer
//! ([`super::Telemetry`]), the blueprint ([`super::blueprint`]) and the reader (`readback`) all name
//! entities through these constants, so a rename is one edit and a mismatch cannot compile.

/// The mission's timeline: seconds since mission start (each control tick is one sample). The window's
/// recordings use its session clock here instead.
pub const TIMELINE: &str = "time";

/// The link's timeline: seconds since the flight's link started (its first wake-up), for flights through
/// the link. Everything is on it from the first packet; the mission's ticks are on both timelines.
pub const LINK_TIMELINE: &str = "link_time";

/// The stream entity of the control ticks: every per-tick signal of a flight (`pose/x`, ..., and a link
/// flight's inputs, navdata, link health and truth) is a component of it (`pose:x`), so that a tick's
/// signals share one row id and one time stamp (layout 3). The reader gives each back by its name.
pub const TICKS: &str = "ticks";
/// The stream entity of the navdata packets outside the mission's ticks (on `link_time`; the window's on
/// `time`), a component per signal as in [`TICKS`].
pub const PACKETS: &str = "packets";
/// The stream entity of the PCMD values sent (`commands:flag`, ...).
pub const COMMANDS: &str = "commands";
/// The stream entities, whose components are signals named `group:field` for signal `group/field`.
pub const STREAMS: [&str; 3] = [TICKS, PACKETS, COMMANDS];

/// One recorded entity: its path and the unit of its values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Entity {
    /// The entity path, e.g. `pose/x`.
    pub path: &'static str,
    /// SI unit of the values (`1` for flags and ratios, `%` for the battery, empty for text and geometry).
    pub unit: &'static str,
}

const fn e(path: &'static str, unit: &'static str) -> Entity {
    Entity { path, unit }
}

/// x of the vehicle (the estimate, on a drone).
pub const POSE_X: Entity = e("pose/x", "m");
/// z of the vehicle.
pub const POSE_Z: Entity = e("pose/z", "m");
/// theta of the vehicle.
pub const POSE_THETA: Entity = e("pose/theta", "rad");
/// y of the vehicle (a 3-D flight's; 0 in the plane on the ideal model).
pub const POSE_Y: Entity = e("pose/y", "m");
/// Its heading psi, counter-clockwise from +x seen from above.
pub const POSE_PSI: Entity = e("pose/psi", "rad");
/// Its roll phi in the paper's sense (+ tilts the thrust to the heading's left).
pub const POSE_PHI: Entity = e("pose/phi", "rad");
/// y_d.
pub const REFERENCE_Y: Entity = e("reference/y", "m");
/// psi_d, the heading flown.
pub const REFERENCE_PSI: Entity = e("reference/psi", "rad");
/// The phi_d the roll loop tracks (after its filter).
pub const REFERENCE_PHI: Entity = e("reference/phi", "rad");
/// The supervisor's mode (text, logged where it changes: `ALIGN`, `TRANSLATE`).
pub const GUIDANCE_MODE: &str = "guidance/mode";
/// The mode as a number per tick: 0 TRANSLATE, 1 ALIGN.
pub const GUIDANCE_ALIGN: Entity = e("guidance/align", "1");
/// The leg the supervisor steers for (the mission piece's index): a switch to ALIGN where it changes
/// begins a leg, one where it does not is a re-alignment.
pub const GUIDANCE_LEG: Entity = e("guidance/leg", "1");
/// Cross-track error e_lat (+ left of the heading).
pub const GUIDANCE_E_LAT: Entity = e("guidance/e_lat", "m");
/// Heading error epsi.
pub const GUIDANCE_EPSI: Entity = e("guidance/epsi", "rad");
/// x_d.
pub const REFERENCE_X: Entity = e("reference/x", "m");
/// z_d.
pub const REFERENCE_Z: Entity = e("reference/z", "m");
/// The theta_d the pitch loop tracks (after the filter).
pub const REFERENCE_THETA: Entity = e("reference/theta", "rad");
/// Eq. 18's theta_d after its bound, before the filter.
pub const REFERENCE_THETA_EQ18: Entity = e("reference/theta_eq18", "rad");
/// Abstract thrust u.
pub const FORCES_U: Entity = e("forces/u", "N");
/// Abstract pitch torque tau_theta.
pub const FORCES_TAU_THETA: Entity = e("forces/tau_theta", "N m");
/// Rotor forces f1 .. f4.
pub const FORCES_F: [Entity; 4] = [
    e("forces/f1", "N"),
    e("forces/f2", "N"),
    e("forces/f3", "N"),
    e("forces/f4", "N"),
];
/// V1 of eq. 5.
pub const LYAPUNOV_V_Z: Entity = e("lyapunov/v_z", "");
/// V3 of eq. 5.
pub const LYAPUNOV_V_THETA: Entity = e("lyapunov/v_theta", "");
/// dV1/dt along the motion.
pub const LYAPUNOV_V_Z_DOT: Entity = e("lyapunov/v_z_dot", "1/s");
/// dV3/dt along the motion.
pub const LYAPUNOV_V_THETA_DOT: Entity = e("lyapunov/v_theta_dot", "1/s");
/// X^T P X of section 3.3.
pub const LYAPUNOV_V_X: Entity = e("lyapunov/v_x", "");
/// The cross-track loop's Y^T P_y Y.
pub const LYAPUNOV_V_Y: Entity = e("lyapunov/v_y", "");
/// V_psi of the yaw loop (eq. 9's V).
pub const LYAPUNOV_V_PSI: Entity = e("lyapunov/v_psi", "");
/// The full-state law's roll channel V_phi (eq. 13's form; 0 under the switch, whose roll loop is not in W).
pub const LYAPUNOV_V_PHI: Entity = e("lyapunov/v_phi", "");
/// W = V1 + V3 + V_x + V_y + V_psi (+ V_phi under the full-state law), the sum a switched flight is certified
/// with.
pub const LYAPUNOV_W: Entity = e("lyapunov/w", "");
/// Roll torque tau_phi (the ideal model's).
pub const FORCES_TAU_PHI: Entity = e("forces/tau_phi", "N m");
/// Yaw torque tau_psi (the ideal model's).
pub const FORCES_TAU_PSI: Entity = e("forces/tau_psi", "N m");
/// eta_y of the cross-track law.
pub const CONTROL_ETA_Y: Entity = e("control/eta_y", "m/s^2");
/// eta_psi of the yaw law.
pub const CONTROL_ETA_PSI: Entity = e("control/eta_psi", "rad/s^2");
/// The Lyapunov entities, as a blueprint query.
pub const LYAPUNOV_ALL: &str = "lyapunov/**";
/// 1 when the thrust bound `[0, u_max]` was active.
pub const BOUNDS_THRUST: Entity = e("bounds/thrust", "1");
/// 1 when the pitch bound `+-theta_max` was active.
pub const BOUNDS_PITCH: Entity = e("bounds/pitch", "1");
/// 1 when a rotor force was clamped.
pub const BOUNDS_ROTOR: Entity = e("bounds/rotor", "1");

/// Normalized PCMD roll sent.
pub const INPUTS_ROLL: Entity = e("inputs/roll", "1");
/// Normalized PCMD pitch sent.
pub const INPUTS_PITCH: Entity = e("inputs/pitch", "1");
/// Normalized PCMD yaw rate sent.
pub const INPUTS_YAW_RATE: Entity = e("inputs/yaw_rate", "1");
/// Normalized PCMD vertical speed (gaz) sent.
pub const INPUTS_VZ: Entity = e("inputs/vz", "1");
/// Who flies: 0 the autopilot (the paper's controller), 1 the operator by hand.
pub const CONTROL_MODE: Entity = e("control/mode", "0 autopilot, 1 manual");
/// Battery from navdata.
pub const NAVDATA_BATTERY: Entity = e("navdata/battery", "%");
/// Sonar altitude from navdata.
pub const NAVDATA_ALTITUDE: Entity = e("navdata/altitude", "m");
/// The 32 state bits, as a number.
pub const NAVDATA_STATE: Entity = e("navdata/state", "");
/// Fresh navdata per second.
pub const LINK_RATE_HZ: Entity = e("link/rate_hz", "Hz");
/// Loss from sequence gaps.
pub const LINK_LOSS: Entity = e("link/loss", "1");
/// Age of the last fresh packet.
pub const LINK_AGE_MS: Entity = e("link/age_ms", "ms");
/// Datagrams dropped since the link started (strangers', malformed, stale, unconfirmed, implausible).
pub const LINK_DROPPED: Entity = e("link/dropped", "1");
/// The paper's uncontrolled y.
pub const UNCONTROLLED_Y: Entity = e("uncontrolled/y", "m");
/// The paper's uncontrolled phi.
pub const UNCONTROLLED_PHI: Entity = e("uncontrolled/phi", "rad");
/// The paper's uncontrolled psi.
pub const UNCONTROLLED_PSI: Entity = e("uncontrolled/psi", "rad");
/// Electrical power drawn (the power model), W.
pub const ENERGY_POWER_W: Entity = e("energy/power_w", "W");
/// Electrical energy drawn since the mission started, Wh.
pub const ENERGY_ENERGY_WH: Entity = e("energy/energy_wh", "Wh");
/// eta_z of eq. 8.
pub const CONTROL_ETA_Z: Entity = e("control/eta_z", "m/s^2");
/// eta_x of eq. 18.
pub const CONTROL_ETA_X: Entity = e("control/eta_x", "m/s^2");
/// eta_theta of eq. 13.
pub const CONTROL_ETA_THETA: Entity = e("control/eta_theta", "rad/s^2");
/// The drone's control state (major number: 2 landed, 3 flying, 4 hovering, 6 taking off, 8 landing).
pub const NAVDATA_CTRL_STATE: Entity = e("navdata/ctrl_state", "");
/// PCMD flag of each PCMD sent (0 hover, 1 progressive).
pub const COMMANDS_FLAG: Entity = e("commands/flag", "1");
/// PCMD roll of each PCMD sent.
pub const COMMANDS_ROLL: Entity = e("commands/roll", "1");
/// PCMD pitch of each PCMD sent.
pub const COMMANDS_PITCH: Entity = e("commands/pitch", "1");
/// PCMD gaz of each PCMD sent.
pub const COMMANDS_GAZ: Entity = e("commands/gaz", "1");
/// PCMD yaw of each PCMD sent.
pub const COMMANDS_YAW: Entity = e("commands/yaw", "1");
/// Every other AT command sent, as text, when it changes (REF, CONFIG, CTRL, FTRIM, the PCMD's mode).
pub const COMMANDS_AT: &str = "commands/at";
/// What the recording says about its flight (static TOML text: [`super::info::FlightInfo`]).
pub const RECORDING_INFO: &str = "recording/info";
/// What a recording that holds no flight of the station is (static text): `gains tune`'s candidates,
/// `sim-drone`'s truth. `check` names it instead of looking for a flight in it.
pub const RECORDING_KIND: &str = "recording/kind";
/// How the recording ended (static text, written last): [`END_COMPLETE`], or why not. A recording whose
/// `recording/info` says `end_marked` and that lacks it was cut off (a crash, a kill, a full disk).
pub const RECORDING_END: &str = "recording/end";
/// The recording's integrity check (static TOML text, written just before [`RECORDING_END`]): every tick
/// signal's rows and digest, and the digest of each text a re-flight reads ([`super::digest`]).
pub const RECORDING_DIGEST: &str = "recording/digest";
/// `recording/end` of a flight that ran to its end.
pub const END_COMPLETE: &str = "complete";
/// `recording/end` of a recording its writer ended without a word on the flight (the window's Stop
/// recording, a viewer's stream).
pub const END_ENDED: &str = "ended";
/// The mission file's full text (static).
pub const MISSION_TEXT: &str = "mission/text";
/// The top view, a flat 2-D view of the XY plane (x right, y up: points are logged as (x, -y)).
pub const XY: &str = "xy";
/// The planned path seen from above (static).
pub const XY_REFERENCE: &str = "xy/reference";
/// The set-points seen from above (static), drawn as their acceptance circles in a 3-D mission.
pub const XY_WAYPOINTS: &str = "xy/waypoints";
/// The path flown seen from above, one entity per minute.
pub const XY_TRAIL: &str = "xy/trail";

/// The entity of the `minute`-th trail segment of the top view.
pub fn xy_trail_segment(minute: u64) -> String {
    format!("{XY_TRAIL}/{minute:04}")
}

/// The XZ plane as a flat 2-D view (x right, z up: points are logged as (x, -z)).
pub const XZ: &str = "xz";
/// The planned path on the XZ plane (static).
pub const XZ_REFERENCE: &str = "xz/reference";
/// The set-points on the XZ plane (static).
pub const XZ_WAYPOINTS: &str = "xz/waypoints";
/// The vehicle on the XZ plane (its transform per tick; a body and a thrust axis, static).
pub const XZ_DRONE: &str = "xz/drone";
/// The path flown on the XZ plane, one entity per minute.
pub const XZ_TRAIL: &str = "xz/trail";
/// The vehicle drawn every 10 s (Fig. 3(f)).
pub const XZ_SNAPSHOTS: &str = "xz/vehicle";

/// The entity of the `minute`-th trail segment on the XZ plane.
pub fn xz_trail_segment(minute: u64) -> String {
    format!("{XZ_TRAIL}/{minute:04}")
}

/// The entity of the `k`-th snapshot of the vehicle (at `10 k` s).
pub fn xz_snapshot(k: u64) -> String {
    format!("{XZ_SNAPSHOTS}/{k:03}")
}

/// The emulator's true x.
pub const TRUTH_X: Entity = e("truth/x", "m");
/// The emulator's true z.
pub const TRUTH_Z: Entity = e("truth/z", "m");
/// The emulator's true theta.
pub const TRUTH_THETA: Entity = e("truth/theta", "rad");

/// The world frame of the XZ view.
pub const WORLD: &str = "world";
/// The planned path (static).
pub const WORLD_REFERENCE: &str = "world/reference";
/// The set-points (static).
pub const WORLD_WAYPOINTS: &str = "world/waypoints";
/// The path flown: one child entity per minute of flight (`world/trail/0000`, ...), each growing as it is
/// flown, so that a recording grows linearly with the flight's length.
pub const WORLD_TRAIL: &str = "world/trail";
/// The drone body (a box, pitched).
pub const WORLD_DRONE: &str = "world/drone";
/// The text event log.
pub const EVENTS: &str = "events";
/// The mission's settle time (static), s.
pub const MISSION_SETTLE_TIME_S: Entity = e("mission/settle_time_s", "s");
/// The acceptance radius the mission's set-points are scored with (static), m.
pub const MISSION_ACCEPTANCE_RADIUS_M: Entity = e("mission/acceptance_radius_m", "m");
/// The mission file (static text).
pub const MISSION_FILE: &str = "mission/file";

/// The entity of one trail segment: the `minute`-th minute of flight.
pub fn trail_segment(minute: u64) -> String {
    format!("{WORLD_TRAIL}/{minute:04}")
}

/// The entity of gain `k{i}` of loop `l` (`z`, `theta`, `x`).
pub fn gain(l: &str, i: usize) -> String {
    format!("gains/{l}/k{i}")
}

/// What `check` reads to recompute the metrics, in the order [`crate::metrics::MetricSample`] takes them.
pub const METRIC_INPUTS: [Entity; 8] = [
    POSE_X,
    POSE_Z,
    POSE_THETA,
    REFERENCE_X,
    REFERENCE_Z,
    FORCES_U,
    BOUNDS_THRUST,
    BOUNDS_PITCH,
];

/// Entities a flight through the link records every tick beyond those of the ideal runs.
pub const LINK_EXTRAS: [Entity; 14] = [
    INPUTS_ROLL,
    INPUTS_PITCH,
    INPUTS_YAW_RATE,
    INPUTS_VZ,
    NAVDATA_BATTERY,
    NAVDATA_ALTITUDE,
    NAVDATA_STATE,
    LINK_RATE_HZ,
    LINK_LOSS,
    LINK_AGE_MS,
    LINK_DROPPED,
    UNCONTROLLED_Y,
    UNCONTROLLED_PHI,
    UNCONTROLLED_PSI,
];

/// The emulator's truth, where it runs in the same process.
pub const TRUTH: [Entity; 3] = [TRUTH_X, TRUTH_Z, TRUTH_THETA];

/// Every scalar entity a recording can hold, with its unit (the gains, `gains/*`, are in the units of their
/// loop and have none here).
pub const SCALAR_ENTITIES: [Entity; 68] = [
    POSE_X,
    POSE_Z,
    POSE_THETA,
    POSE_Y,
    POSE_PSI,
    POSE_PHI,
    REFERENCE_Y,
    REFERENCE_PSI,
    REFERENCE_PHI,
    GUIDANCE_ALIGN,
    GUIDANCE_LEG,
    GUIDANCE_E_LAT,
    GUIDANCE_EPSI,
    LYAPUNOV_V_Y,
    LYAPUNOV_V_PSI,
    LYAPUNOV_V_PHI,
    LYAPUNOV_W,
    FORCES_TAU_PHI,
    FORCES_TAU_PSI,
    CONTROL_ETA_Y,
    CONTROL_ETA_PSI,
    REFERENCE_X,
    REFERENCE_Z,
    REFERENCE_THETA,
    REFERENCE_THETA_EQ18,
    FORCES_U,
    FORCES_TAU_THETA,
    FORCES_F[0],
    FORCES_F[1],
    FORCES_F[2],
    FORCES_F[3],
    LYAPUNOV_V_Z,
    LYAPUNOV_V_THETA,
    LYAPUNOV_V_Z_DOT,
    LYAPUNOV_V_THETA_DOT,
    LYAPUNOV_V_X,
    BOUNDS_THRUST,
    BOUNDS_PITCH,
    BOUNDS_ROTOR,
    INPUTS_ROLL,
    INPUTS_PITCH,
    INPUTS_YAW_RATE,
    INPUTS_VZ,
    CONTROL_MODE,
    NAVDATA_BATTERY,
    NAVDATA_ALTITUDE,
    NAVDATA_STATE,
    NAVDATA_CTRL_STATE,
    LINK_RATE_HZ,
    LINK_LOSS,
    LINK_AGE_MS,
    LINK_DROPPED,
    UNCONTROLLED_Y,
    UNCONTROLLED_PHI,
    UNCONTROLLED_PSI,
    ENERGY_POWER_W,
    ENERGY_ENERGY_WH,
    CONTROL_ETA_Z,
    CONTROL_ETA_X,
    CONTROL_ETA_THETA,
    COMMANDS_FLAG,
    COMMANDS_ROLL,
    COMMANDS_PITCH,
    COMMANDS_GAZ,
    COMMANDS_YAW,
    TRUTH_X,
    TRUTH_Z,
    TRUTH_THETA,
];

/// The unit of scalar entity `path`, if it is one of [`SCALAR_ENTITIES`].
pub fn unit_of(path: &str) -> Option<&'static str> {
    SCALAR_ENTITIES
        .iter()
        .find(|e| e.path == path)
        .map(|e| e.unit)
}
