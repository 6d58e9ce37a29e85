//! The viewer layout of the paper's figures, carried by every recording.

use rerun::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial2DView, Spatial3DView, Tabs, TextLogView,
    TimeSeriesView, Vertical,
};

use super::columns::{SCALARS, SPATIAL_SCALARS, component_of};
use super::schema::{self, Entity};
use super::writer::{COMMAND_ENTITIES, SAMPLE_ENTITIES};
use super::{TelemetryError, rr};

/// Series colours, in the order of a plot's signals.
const PALETTE: [u32; 8] = [
    0x1F77B4FF, 0xFF7F0EFF, 0x2CA02CFF, 0xD62728FF, 0x9467BDFF, 0x8C564BFF, 0xE377C2FF, 0x17BECFFF,
];

/// The stream entities that hold signal `e` ([`schema::STREAMS`]).
fn streams_of(e: Entity) -> Vec<&'static str> {
    let ticks = SCALARS.iter().chain(SPATIAL_SCALARS).any(|(s, _)| *s == e)
        || e == schema::ENERGY_ENERGY_WH
        || schema::LINK_EXTRAS.contains(&e)
        || schema::TRUTH.contains(&e);
    let mut out = Vec::new();
    if ticks {
        out.push(schema::TICKS);
    }
    if SAMPLE_ENTITIES.contains(&e) {
        out.push(schema::PACKETS);
    }
    if COMMAND_ENTITIES.contains(&e) {
        out.push(schema::COMMANDS);
    }
    out
}

/// A time-series plot of `signals`: each a line named after the signal, read from its component in the
/// stream entities that hold it (the component mapped onto the line's scalars), and from an entity of its
/// own name where one exists (the window's manual inputs).
fn plot(name: &str, signals: &[Entity]) -> TimeSeriesView {
    use rerun::blueprint::VisualizableArchetype as _;
    let mut streams: Vec<&'static str> = Vec::new();
    for e in signals {
        for s in streams_of(*e) {
            if !streams.contains(&s) {
                streams.push(s);
            }
        }
    }
    let mut view = TimeSeriesView::new(name).with_contents(
        streams
            .iter()
            .copied()
            .chain(signals.iter().map(|e| e.path))
            .map(str::to_owned),
    );
    for stream in streams {
        let lines = signals
            .iter()
            .enumerate()
            .filter(|(_, e)| streams_of(**e).contains(&stream))
            .map(|(k, e)| {
                rerun::SeriesLines::new()
                    .with_names([e.path])
                    .with_colors([PALETTE[k % PALETTE.len()]])
                    .visualizer()
                    .with_mappings([rerun::blueprint::components::VisualizerComponentMapping(
                        rerun::blueprint::VisualizerComponentMapping::new_source_component(
                            rerun::Scalars::descriptor_scalars().component.as_str(),
                            component_of(e.path),
                        ),
                    )])
            });
        view = view.with_overrides(stream, lines.collect::<Vec<_>>());
    }
    view
}

/// Which views a recording's blueprint has: those of every flight, or also those of a drone's navdata,
/// commands and link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// The ideal model: no navdata, no real inputs, no link.
    Ideal,
    /// A flight through the link (the emulator or a drone), on the link's timeline.
    Drone,
    /// The window's flights: a drone's views, the whole flight on `link_time` (the window's session clock).
    Window,
}

/// The viewer layout of the paper's figures: x, z and theta each against its reference (Fig. 3(a, c)); the
/// abstract and rotor forces; the designed control signals (Fig. 3(d)); the Lyapunov functions; the XZ plane
/// flat, with the vehicle every 10 s (Fig. 3(f)), and in 3-D; the events. A drone's flight adds the real
/// inputs (Fig. 3(e)), battery and link health, and the commands. Every flight has y, psi and phi against
/// their references (Fig. 3(b)'s uncontrolled variables, controlled since 3-D), the supervisor's mode and
/// the switching certificate's W, a 3-D view and a top view.
///
/// Returns the blueprint and the paths of its time-series views (for [`send`] to give each its time axis).
/// A 3-D mission's opens on its 3-D view and top view.
///
/// Under the full-state law the control signals are its world-frame eta_x, eta_y, eta_z and the desired
/// tilts, the guidance view says there is no supervisor, and the Lyapunov tab holds
/// its six channels' V (V_phi too) and their sum W.
pub fn blueprint(
    layout: Layout,
    three_d: bool,
    camera: Option<crate::params::Camera>,
    law: crate::params::ControlLaw,
) -> (Blueprint, Vec<rerun::EntityPath>) {
    let full_state = law == crate::params::ControlLaw::FullState;
    use schema::*;
    let mut plots = Vec::new();
    let mut ts = |name: &str, signals: &[Entity]| {
        let view = ContainerLike::from(plot(name, signals));
        if let ContainerLike::View(v) = &view {
            plots.push(v.blueprint_path());
        }
        view
    };
    let drone = layout != Layout::Ideal;
    let mut forces = vec![
        ContainerLike::from(Tabs::new(vec![
            ts(
                "abstract forces: u (N), tau_theta (N m)",
                &[FORCES_U, FORCES_TAU_THETA],
            ),
            ts("rotor forces f1..f4 (N)", &FORCES_F),
        ])),
        if full_state {
            // The translation's terms and the tilt they ask for (the attitude loops' eta, a hundred times
            // larger and noisier, would hide them).
            ts(
                "full-state law: eta_x, eta_y, eta_z in the world (m/s^2), theta_d, phi_d (rad)",
                &[
                    CONTROL_ETA_X,
                    CONTROL_ETA_Y,
                    CONTROL_ETA_Z,
                    REFERENCE_THETA,
                    REFERENCE_PHI,
                ],
            )
        } else {
            ts(
                "control signals: eta (m/s^2, rad/s^2), theta_d eq. 18 and filtered (rad)",
                &[
                    CONTROL_ETA_Z,
                    CONTROL_ETA_X,
                    CONTROL_ETA_THETA,
                    REFERENCE_THETA_EQ18,
                    REFERENCE_THETA,
                ],
            )
        },
    ];
    if drone {
        forces.push(ts(
            "real inputs sent (PCMD, normalized)",
            &[INPUTS_ROLL, INPUTS_PITCH, INPUTS_YAW_RATE, INPUTS_VZ],
        ));
    }
    forces.push(ContainerLike::from(Tabs::new(vec![
        ts(
            "Lyapunov functions",
            &[
                LYAPUNOV_V_Z,
                LYAPUNOV_V_THETA,
                LYAPUNOV_V_Z_DOT,
                LYAPUNOV_V_THETA_DOT,
                LYAPUNOV_V_X,
            ],
        ),
        ts("electrical power (W)", &[ENERGY_POWER_W]),
        ts("energy drawn (Wh)", &[ENERGY_ENERGY_WH]),
    ])));
    let side = ContainerLike::from(Spatial2DView::new("XZ plane (x right, z up)").with_origin(XZ));
    let world =
        ContainerLike::from(Spatial3DView::new("3-D: path, set-points, drone").with_origin(WORLD));
    let top = ContainerLike::from(Spatial2DView::new("top view (x right, y up)").with_origin(XY));
    // A 3-D mission opens on its 3-D view (the first tab), a planar one on the XZ plane.
    let mut views = if three_d {
        vec![world, top, side]
    } else {
        vec![side, world, top]
    };
    if let Some(first) = camera {
        // The drone's cameras, the first tabs (the one the flight asked for shown when the recording opens),
        // the plane's views beside them.
        let view = |c: crate::params::Camera| {
            ContainerLike::from(
                Spatial2DView::new(format!("{} camera", c.name()))
                    .with_origin(crate::telemetry::writer::camera_entity(c.name())),
            )
        };
        let other = match first {
            crate::params::Camera::Front => crate::params::Camera::Bottom,
            crate::params::Camera::Bottom => crate::params::Camera::Front,
        };
        views.splice(0..0, [view(first), view(other)]);
    }
    let plane = ContainerLike::from(Tabs::new(views));
    let mut right = vec![plane];
    let (guidance, certificate) = if full_state {
        (
            ts(
                "full-state law, no supervisor: e_y (world, m), epsi (rad)",
                &[GUIDANCE_E_LAT, GUIDANCE_EPSI],
            ),
            ts(
                "full-state law's Lyapunov functions: W, V_y, V_psi, V_phi",
                &[LYAPUNOV_W, LYAPUNOV_V_Y, LYAPUNOV_V_PSI, LYAPUNOV_V_PHI],
            ),
        )
    } else {
        (
            ts(
                "guidance: ALIGN (1) / TRANSLATE (0), e_lat (m), epsi (rad)",
                &[GUIDANCE_ALIGN, GUIDANCE_E_LAT, GUIDANCE_EPSI],
            ),
            ts(
                "switching certificate: W, V_psi, V_y",
                &[LYAPUNOV_W, LYAPUNOV_V_PSI, LYAPUNOV_V_Y],
            ),
        )
    };
    right.push(ContainerLike::from(Tabs::new(vec![
        guidance,
        certificate,
        ContainerLike::from(TextLogView::new("mode").with_contents([GUIDANCE_MODE])),
    ])));
    if drone {
        right.push(ContainerLike::from(Tabs::new(vec![
            ts("battery (%)", &[NAVDATA_BATTERY]),
            ts(
                "link: navdata rate (Hz), loss, age (ms)",
                &[LINK_RATE_HZ, LINK_LOSS, LINK_AGE_MS],
            ),
            ts(
                "PCMD sent (flag, values)",
                &[
                    COMMANDS_FLAG,
                    COMMANDS_ROLL,
                    COMMANDS_PITCH,
                    COMMANDS_GAZ,
                    COMMANDS_YAW,
                ],
            ),
        ])));
    }
    let log = if drone {
        TextLogView::new("events and commands").with_contents([EVENTS, COMMANDS_AT])
    } else {
        TextLogView::new("events").with_contents([EVENTS])
    };
    right.push(ContainerLike::from(log));
    let timeline = if layout != Layout::Ideal {
        LINK_TIMELINE
    } else {
        TIMELINE
    };
    let left = ContainerLike::from(Vertical::new(vec![
        ts("x (m)", &[POSE_X, REFERENCE_X]),
        ts("z (m)", &[POSE_Z, REFERENCE_Z]),
        ts("theta (rad)", &[POSE_THETA, REFERENCE_THETA]),
        ContainerLike::from(Tabs::new(vec![
            ts("y (m)", &[POSE_Y, REFERENCE_Y]),
            ts("psi (rad)", &[POSE_PSI, REFERENCE_PSI]),
            ts("phi (rad)", &[POSE_PHI, REFERENCE_PHI]),
        ])),
    ]));
    let bp = Blueprint::new(Horizontal::new(vec![
        left,
        ContainerLike::from(Vertical::new(forces)),
        ContainerLike::from(Vertical::new(right)),
    ]))
    // Following the latest data: a saved flight opens at its end, with the whole path and every snapshot,
    // and a live stream keeps up.
    .with_time_panel(
        rerun::blueprint::TimePanel::new()
            .with_timeline(timeline)
            .with_play_state(rerun::blueprint::components::PlayState::Following),
    );
    (bp, plots)
}

/// Sends the blueprint of `layout` to `rec`, each time-series view showing the whole flight.
///
/// The stock viewer's default time range for a plot whose data spans more than a minute is the cursor
/// +-30 s (its `TimeAxis` fallback), so a saved 10-minute flight would open with most of every plot empty.
/// Rerun 0.36's Rust blueprint builder sets no time axis, so the blueprint's messages are captured, and a
/// `TimeAxis` with the whole range is logged at each plot's `TimeAxis` property path (where the Python
/// SDK's `axis_x` puts it) into the same blueprint store, before the activation command.
pub fn send(
    rec: &rerun::RecordingStream,
    layout: Layout,
    three_d: bool,
    camera: Option<crate::params::Camera>,
    law: crate::params::ControlLaw,
) -> Result<(), TelemetryError> {
    use rerun::log::LogMsg;
    let (bp, plots) = blueprint(layout, three_d, camera, law);
    // Batched on the flushes below only (not the wall clock), so the blueprint's chunks are always the same.
    let (capture, storage) = rerun::RecordingStreamBuilder::new("pvtol-station")
        .batcher_config(super::FILE_BATCHING)
        .memory()
        .map_err(rr)?;
    bp.send(&capture, Default::default()).map_err(rr)?;
    capture.flush_blocking().map_err(rr)?;
    let captured = storage.take();
    let Some(activation) = captured.iter().find_map(|m| match m {
        LogMsg::BlueprintActivationCommand(cmd) => Some(cmd.clone()),
        _ => None,
    }) else {
        // Nothing to amend: let the SDK send it as it is.
        return bp.send(rec, Default::default()).map_err(rr);
    };
    let id = activation.blueprint_id.clone();
    let mut msgs: Vec<LogMsg> = captured
        .into_iter()
        .filter(|m| m.store_id() == &id && !matches!(m, LogMsg::BlueprintActivationCommand(_)))
        .collect();
    let (axes, axes_storage) = rerun::RecordingStreamBuilder::new("pvtol-station")
        .blueprint()
        .batcher_config(super::FILE_BATCHING)
        .memory()
        .map_err(rr)?;
    axes.set_time_sequence("blueprint", 0);
    // The archetype is not re-exported by the `rerun` crate; its component, under the archetype's
    // descriptor, is what the viewer reads.
    use rerun::ComponentBatch as _;
    let descriptor = rerun::ComponentDescriptor {
        archetype: Some("rerun.blueprint.archetypes.TimeAxis".into()),
        component: "TimeAxis:view_range".into(),
        component_type: Some("rerun.blueprint.components.TimeRange".into()),
    };
    let whole = [rerun::blueprint::components::TimeRange(
        rerun::datatypes::TimeRange::EVERYTHING,
    )]
    .serialized(descriptor)
    .ok_or_else(|| rr("the plots' time range did not serialize"))?;
    for path in plots {
        axes.log_serialized_batches(format!("{path}/TimeAxis"), false, [whole.clone()])
            .map_err(rr)?;
    }
    axes.flush_blocking().map_err(rr)?;
    msgs.extend(
        axes_storage
            .take()
            .into_iter()
            .filter(|m| matches!(m, LogMsg::ArrowMsg(..)))
            .map(|mut m| {
                m.set_store_id(id.clone());
                m
            }),
    );
    rec.send_blueprint(msgs, activation);
    Ok(())
}
