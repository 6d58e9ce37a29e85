//! The supervisor of a 3-D mission, between the mission and the control laws: the paper's section 5 plan
//! ("the UAV should orientate itself to a desired yaw angle, and then execute a PVTOL maneuver to perform a
//! longitudinal displacement (considering its own reference frame)") as a pure state machine.
//!
//! - **ALIGN**: the heading turns toward the line of sight to the point the piece goes to; the horizontal
//!   position is held where ALIGN began and the mission's timeline waits (the altitude follows it).
//! - **TRANSLATE**: the paper's PVTOL law along the heading, the timeline running, the heading still
//!   following the line of sight until the drone is within `freeze_radius_m` of the point.
//!
//! ALIGN -> TRANSLATE once `|epsi| < yaw_in` with `|psid|` small for `dwell_s`; TRANSLATE -> ALIGN when
//! `|epsi| > yaw_out` farther than `freeze_radius_m` from the point (the band between the two is the
//! hysteresis; PX4's "yaw first" mode has none). Each new leg whose point is farther than the freeze radius
//! begins in ALIGN. A point straight above or below needs no turn; one straight behind turns one way, chosen
//! when the turn begins (no flip-flop at +-180 deg).

use crate::mission::{Mission, Piece, Reference, Switching};
use crate::model::wrap_pi;

/// How far before a piece's start the timeline may be and still be in it, s: rounding of the waits that
/// ALIGN adds tick by tick (far under one 5 ms tick).
pub const TIMELINE_ROUNDING_S: f64 = 1e-6;

/// A yaw rate below this counts as "small" for the dwell before translating, rad/s (5 deg/s).
pub const PSID_SMALL_RAD_S: f64 = 0.0873;

/// The supervisor's mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Mode {
    /// Heading toward the line of sight, horizontal position held.
    Align,
    /// The PVTOL law along the heading.
    #[default]
    Translate,
}

impl Mode {
    /// The name recorded as `guidance/mode`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Mode::Align => "ALIGN",
            Mode::Translate => "TRANSLATE",
        }
    }
}

/// What the transition table looks at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchInputs {
    /// |epsi|, rad.
    pub epsi_abs: f64,
    /// |psid|, rad/s.
    pub psid_abs: f64,
    /// Horizontal distance to the point, m.
    pub distance_h_m: f64,
    /// How long the heading has been within `yaw_in` at a small rate, s.
    pub aligned_for_s: f64,
}

/// The transition table: the mode after `mode` for these inputs.
pub fn next_mode(mode: Mode, i: &SwitchInputs, sw: &Switching) -> Mode {
    let inside = i.distance_h_m <= sw.freeze_radius_m;
    match mode {
        Mode::Align if inside => Mode::Translate,
        Mode::Align if i.aligned_for_s >= sw.dwell_s => Mode::Translate,
        Mode::Align => Mode::Align,
        Mode::Translate if !inside && i.epsi_abs > sw.yaw_out_rad => Mode::Align,
        Mode::Translate => Mode::Translate,
    }
}

/// A switch between modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeSwitch {
    /// From.
    pub from: Mode,
    /// To.
    pub to: Mode,
    /// Whether it is a re-alignment: TRANSLATE -> ALIGN within a leg (not at a new leg's start).
    pub realignment: bool,
    /// Whether a new leg began with it (a new point to reach: the Lyapunov functions' equilibrium moves, so
    /// `W_new / W_old` there is not a jump of the switched system's).
    pub leg_start: bool,
}

/// What the supervisor decided at a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guidance {
    /// The mode flown at this tick.
    pub mode: Mode,
    /// The reference to fly: the mission's, with the heading to fly and, in ALIGN, the horizontal hold.
    pub reference: Reference,
    /// A switch at this tick.
    pub switched: Option<ModeSwitch>,
    /// The heading error the switch looked at, rad.
    pub epsi: f64,
    /// The leg flown: the index of the mission's piece the supervisor steers for.
    pub leg: usize,
}

impl Guidance {
    /// Whether the mission's timeline waits at this tick (ALIGN).
    pub fn holds_timeline(&self) -> bool {
        self.mode == Mode::Align
    }
}

/// The supervisor's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Supervisor {
    mode: Mode,
    piece: Option<usize>,
    aligned_since_s: Option<f64>,
    hold_xy: (f64, f64),
    /// The heading flown, rad (wrapped).
    psi_ref: Option<f64>,
    /// The way a turn of about 180 degrees goes (+1 counter-clockwise), chosen when it begins.
    turn: Option<f64>,
    last: Option<Reference>,
}

impl Supervisor {
    /// The mode in force.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// One tick at mission time `t_s` on timeline `tau_s` with the mission's reference `r` there, the drone
    /// at `(x, y)` with heading `psi` turning at `psid`.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        m: &Mission,
        sw: &Switching,
        tau_s: f64,
        t_s: f64,
        r: Reference,
        (x, y): (f64, f64),
        psi: f64,
        psid: f64,
    ) -> Guidance {
        let mut idx = m.pieces.partition_point(|p| p.t1_s() <= tau_s);
        // While ALIGN holds the timeline at a piece's start, rounding can leave it a hair before that start:
        // the piece begun stays (else the previous piece would begin again, and this one after it).
        if let Some(cur) = self.piece
            && idx + 1 == cur
            && m.pieces
                .get(cur)
                .is_some_and(|p| tau_s > p.t0_s - TIMELINE_ROUNDING_S)
        {
            idx = cur;
        }
        let piece = m.pieces.get(idx).or(m.pieces.last());
        // Where the piece goes: a move's end, a hold's point; a lap flies its own heading.
        let target = piece.and_then(|p| match p.piece {
            Piece::Move { to, y, .. } => Some((to.0, y.1)),
            Piece::Hold { x, y, .. } => Some((x, y)),
            Piece::Ellipse { .. } | Piece::Orbit { .. } => None,
        });
        let fixed = piece.and_then(|p| p.heading);
        let distance_h_m = target.map_or(0.0, |(tx, ty)| (tx - x).hypot(ty - y));
        let psi_ref = match (target, fixed) {
            (None, _) => r.psi,
            (Some(_), Some(h)) => h,
            (Some((tx, ty)), None) if distance_h_m > sw.freeze_radius_m => (ty - y).atan2(tx - x),
            // Inside the freeze radius (a point straight above or below, or reached): keep the heading.
            (Some(_), None) => self.psi_ref.unwrap_or(psi),
        };
        let mut switched = None;
        if self.piece != Some(idx) {
            let first = self.piece.is_none();
            self.piece = Some(idx);
            if target.is_some() && distance_h_m > sw.freeze_radius_m {
                let prev = self.last.unwrap_or(r);
                self.enter_align(prev.x, prev.y, psi, psi_ref);
                if !first || self.mode != Mode::Align {
                    switched = Some(ModeSwitch {
                        from: Mode::Translate,
                        to: Mode::Align,
                        realignment: false,
                        leg_start: true,
                    });
                }
                self.mode = Mode::Align;
            } else {
                if self.mode == Mode::Align {
                    switched = Some(ModeSwitch {
                        from: Mode::Align,
                        to: Mode::Translate,
                        realignment: false,
                        leg_start: true,
                    });
                }
                self.mode = Mode::Translate;
            }
        }
        self.psi_ref = Some(psi_ref);
        let epsi = self.heading_error(psi_ref, psi);
        let small = epsi.abs() < sw.yaw_in_rad && psid.abs() < PSID_SMALL_RAD_S;
        if !small {
            self.aligned_since_s = None;
        } else if self.aligned_since_s.is_none() {
            self.aligned_since_s = Some(t_s);
        }
        let inputs = SwitchInputs {
            epsi_abs: epsi.abs(),
            psid_abs: psid.abs(),
            distance_h_m,
            aligned_for_s: self.aligned_since_s.map_or(0.0, |t0| t_s - t0),
        };
        let next = if target.is_some() {
            next_mode(self.mode, &inputs, sw)
        } else {
            Mode::Translate
        };
        if next != self.mode && switched.is_none() {
            if next == Mode::Align {
                let at = self.last.unwrap_or(r);
                self.enter_align(at.x, at.y, psi, psi_ref);
            }
            switched = Some(ModeSwitch {
                from: self.mode,
                to: next,
                realignment: next == Mode::Align,
                leg_start: false,
            });
            self.mode = next;
        }
        let epsi = self.heading_error(psi_ref, psi);
        let mut out = Reference {
            psi: psi + epsi,
            psidot: if target.is_none() { r.psidot } else { 0.0 },
            ..r
        };
        if self.mode == Mode::Align {
            out.x = self.hold_xy.0;
            out.y = self.hold_xy.1;
            out.xdot = 0.0;
            out.ydot = 0.0;
            out.xddot = 0.0;
            out.yddot = 0.0;
        }
        self.last = Some(out);
        Guidance {
            mode: self.mode,
            reference: out,
            switched,
            epsi,
            leg: idx,
        }
    }

    fn enter_align(&mut self, hx: f64, hy: f64, psi: f64, psi_ref: f64) {
        self.hold_xy = (hx, hy);
        self.aligned_since_s = None;
        let e = wrap_pi(psi_ref - psi);
        // A turn of more than 150 degrees goes the way it starts, whatever the noise says later.
        self.turn = (e.abs() > 150f64.to_radians()).then(|| if e >= 0.0 { 1.0 } else { -1.0 });
    }

    /// `psi_ref - psi` wrapped to (-pi, pi], kept on the side a large turn began on.
    fn heading_error(&mut self, psi_ref: f64, psi: f64) -> f64 {
        let e = wrap_pi(psi_ref - psi);
        match self.turn {
            Some(sg) if e * sg < 0.0 && e.abs() > std::f64::consts::FRAC_PI_2 => {
                e + sg * std::f64::consts::TAU
            }
            Some(_) if e.abs() < std::f64::consts::FRAC_PI_2 => {
                self.turn = None;
                e
            }
            _ => e,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(epsi_deg: f64, psid: f64, d: f64, aligned: f64) -> SwitchInputs {
        SwitchInputs {
            epsi_abs: epsi_deg.to_radians(),
            psid_abs: psid,
            distance_h_m: d,
            aligned_for_s: aligned,
        }
    }

    #[test]
    fn the_transition_table() {
        use Mode::{Align as A, Translate as T};
        let sw = Switching::default();
        // (mode, |epsi| deg, |psid|, distance, aligned for) -> next
        let table = [
            (A, 30.0, 0.0, 3.0, 0.0, A),  // still turning
            (A, 3.0, 0.0, 3.0, 0.5, A),   // aligned, dwell not over
            (A, 3.0, 0.0, 3.0, 1.0, T),   // dwell over
            (A, 90.0, 0.0, 0.2, 0.0, T),  // inside the freeze radius: no turn needed
            (T, 10.0, 0.0, 3.0, 0.0, T),  // inside the hysteresis band
            (T, 25.0, 0.0, 3.0, 0.0, A),  // beyond yaw_out: re-align
            (T, 25.0, 0.0, 0.25, 0.0, T), // near the point the heading is frozen
            (T, 179.0, 1.0, 0.1, 0.0, T), // straight behind but reached
        ];
        for (mode, e, r, d, a, want) in table {
            assert_eq!(
                next_mode(mode, &inputs(e, r, d, a), &sw),
                want,
                "{mode:?} {e} {r} {d} {a}"
            );
        }
    }

    fn mission(text: &str) -> Mission {
        Mission::from_source(&crate::files::Source::from_text("t.toml", text)).unwrap()
    }

    #[test]
    fn a_leg_begins_in_align_holds_the_timeline_and_translates_after_the_dwell() {
        let m = mission(
            "[[segment]]\nkind = \"waypoints\"\ntransition_s = 10.0\npoints = [{ x = 0.0, z = 1.0, hold_s = 1.0 }, \
             { x = 0.0, y = 3.0, z = 1.0, hold_s = 1.0 }]\n",
        );
        let sw = m.switching.unwrap();
        let mut s = Supervisor::default();
        // On the first point's hold: no turn.
        let g = s.step(&m, &sw, 0.5, 0.5, m.reference(0.5), (0.0, 0.0), 0.0, 0.0);
        assert_eq!(g.mode, Mode::Translate);
        // The leg to (0, 3): the line of sight is +90 deg; ALIGN holds (0, 0) and the timeline.
        let g = s.step(&m, &sw, 11.5, 11.5, m.reference(11.5), (0.0, 0.0), 0.0, 0.0);
        assert_eq!(g.mode, Mode::Align);
        assert!(g.holds_timeline() && g.switched.is_some_and(|w| !w.realignment));
        assert!((g.reference.psi - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(
            (g.reference.x, g.reference.y, g.reference.ydot),
            (0.0, 0.0, 0.0)
        );
        // Aligned at rest: TRANSLATE after dwell_s (1 s), not before.
        let psi = std::f64::consts::FRAC_PI_2 - 0.01;
        let g = s.step(&m, &sw, 11.5, 12.0, m.reference(11.5), (0.0, 0.0), psi, 0.0);
        assert_eq!(g.mode, Mode::Align);
        let g = s.step(&m, &sw, 11.5, 12.9, m.reference(11.5), (0.0, 0.0), psi, 0.0);
        assert_eq!(g.mode, Mode::Align);
        let g = s.step(&m, &sw, 11.5, 13.0, m.reference(11.5), (0.0, 0.0), psi, 0.0);
        assert_eq!(g.mode, Mode::Translate);
        assert!(!g.holds_timeline() && g.switched.is_some());
    }

    #[test]
    fn a_point_straight_above_needs_no_turn_and_one_behind_turns_one_way() {
        let m = mission(
            "[[segment]]\nkind = \"waypoints\"\ntransition_s = 5.0\npoints = [{ x = 0.0, z = 1.0, hold_s = 1.0 }, \
             { x = 0.0, z = 2.0, hold_s = 1.0 }, { x = -3.0, z = 2.0, hold_s = 1.0 }]\n",
        );
        let sw = m.switching.unwrap_or_default();
        let mut s = Supervisor::default();
        s.step(&m, &sw, 0.5, 0.5, m.reference(0.5), (0.0, 0.0), 0.0, 0.0);
        let g = s.step(&m, &sw, 8.0, 8.0, m.reference(8.0), (0.0, 0.0), 0.0, 0.0);
        assert_eq!(g.mode, Mode::Translate, "straight up");
        assert_eq!(g.reference.psi, 0.0);
        // Straight behind: the turn starts one way (+pi) and stays so as noise moves psi either side.
        let t = 13.0;
        let g = s.step(&m, &sw, t, t, m.reference(t), (0.0, 0.0), 0.0, 0.0);
        assert_eq!(g.mode, Mode::Align);
        let way = g.epsi.signum();
        for psi in [-0.02, 0.01, -0.3, 0.4, 1.0, 2.0] {
            let g = s.step(&m, &sw, t, t, m.reference(t), (0.0, 0.0), psi, 0.0);
            assert_eq!(g.epsi.signum(), way, "psi {psi}: epsi {}", g.epsi);
        }
    }

    #[test]
    fn a_timeline_held_a_hair_before_the_legs_start_keeps_the_leg() {
        let m = mission(
            "[[segment]]\nkind = \"waypoints\"\ntransition_s = 4.0\npoints = [{ x = 0.0, z = 1.0, hold_s = 3.0 }, \
             { x = 0.0, y = 1.0, z = 1.0, hold_s = 3.0 }]\n",
        );
        let sw = m.switching.unwrap();
        let leg = m
            .pieces
            .iter()
            .position(|p| matches!(p.piece, Piece::Move { y, .. } if y.1 == 1.0))
            .unwrap();
        let start = m.pieces[leg].t0_s;
        let mut s = Supervisor::default();
        s.step(&m, &sw, 1.0, 1.0, m.reference(1.0), (0.0, 0.0), 0.0, 0.0);
        let g = s.step(
            &m,
            &sw,
            start,
            start,
            m.reference(start),
            (0.0, 0.0),
            0.0,
            0.0,
        );
        assert_eq!(g.mode, Mode::Align);
        // ALIGN's waits leave the timeline 1e-12 s before the leg: still the leg, no switch back and forth.
        let tau = start - 1e-12;
        let g = s.step(
            &m,
            &sw,
            tau,
            start + 0.005,
            m.reference(tau),
            (0.0, 0.0),
            0.0,
            0.0,
        );
        assert_eq!(g.mode, Mode::Align);
        assert!(g.switched.is_none(), "{:?}", g.switched);
        // A timeline really back on the hold (a restart) is the hold.
        let g = s.step(&m, &sw, 1.0, 1.0, m.reference(1.0), (0.0, 0.0), 0.0, 0.0);
        assert_eq!(g.mode, Mode::Translate);
    }
}
