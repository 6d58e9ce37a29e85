//! State estimation from navdata: theta from the drone's pitch (opposite sign), altitude from the sonar,
//! x by dead reckoning (body velocity rotated by psi, integrated), rates by filtered differentiation where
//! navdata has none (thetadot, zdot, phidot, psidot). y, phi (the paper's sense) and psi (counter-clockwise,
//! from the first packet's heading) are what a 3-D flight controls; a planar flight holds them.
//! Between packets the estimate is extrapolated to the controller's tick.

use std::time::Duration;

use super::client::LinkEvent;
use super::navdata::{NavdataDemo, StateBit};
use crate::control::inputs::{
    paper_phi_from_drone_roll, paper_theta_from_drone_pitch, psi_from_drone_yaw,
};
use crate::model::{Lateral, State};

/// Time constant of the first-order filters on differentiated signals, s.
pub const RATE_FILTER_S: f64 = 0.1;

/// The estimate.
#[derive(Debug, Clone, Default)]
pub struct Estimator {
    t: Option<Duration>,
    x: f64,
    y: f64,
    z: f64,
    theta: f64,
    xdot: f64,
    ydot: f64,
    zdot: f64,
    thetadot: f64,
    phi: f64,
    psi: f64,
    phidot: f64,
    psidot: f64,
    psi0: Option<f64>,
    drone_t: Option<f64>,
}

/// The paper's uncontrolled variables.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Uncontrolled {
    /// y by dead reckoning, m.
    pub y: f64,
    /// The drone's own roll (+ right), rad, as recorded before 3-D (the loops use the paper's phi, its
    /// negative: [`Estimator::lateral`]).
    pub phi: f64,
    /// The drone's own yaw (+ clockwise, as navdata counts it) relative to the first packet's heading, rad,
    /// as recorded before 3-D (the loops use psi counter-clockwise, its negative).
    pub psi: f64,
}

impl Estimator {
    /// Updates with a demo packet received at `now`.
    pub fn update(&mut self, now: Duration, d: &NavdataDemo) {
        self.update_timed(now, d, None);
    }

    /// Updates with a demo packet received at `now` and stamped `drone_time_s` by the drone (its time
    /// option). Integration and differentiation use the drone's own time step when it is plausible, so that
    /// jitter in the arrival times does not enter the dead reckoning.
    pub fn update_timed(&mut self, now: Duration, d: &NavdataDemo, drone_time_s: Option<f64>) {
        let theta = paper_theta_from_drone_pitch((d.theta_mdeg as f64 * 1e-3).to_radians());
        let z = d.altitude_mm as f64 * 1e-3;
        let psi_abs = psi_from_drone_yaw((d.psi_mdeg as f64 * 1e-3).to_radians());
        let phi = paper_phi_from_drone_roll((d.phi_mdeg as f64 * 1e-3).to_radians());
        let psi0 = *self.psi0.get_or_insert(psi_abs);
        let psi = crate::model::wrap_pi(psi_abs - psi0);
        // Body velocity (forward, right) into the world frame of the first heading (x forward, y left).
        let (vf, vr) = (d.vx_mmps as f64 * 1e-3, d.vy_mmps as f64 * 1e-3);
        let (c, s) = (psi.cos(), psi.sin());
        let (vx, vy) = (vf * c + vr * s, vf * s - vr * c);
        match self.t {
            None => {
                *self = Self {
                    t: Some(now),
                    z,
                    theta,
                    xdot: vx,
                    ydot: vy,
                    phi,
                    psi,
                    psi0: self.psi0,
                    drone_t: drone_time_s,
                    ..Default::default()
                };
            }
            Some(t0) => {
                let arrival_dt = now.saturating_sub(t0).as_secs_f64();
                let stamped_dt = match (self.drone_t, drone_time_s) {
                    (Some(a), Some(b)) => Some(b - a).filter(|dt| *dt > 0.0 && *dt < 1.0),
                    _ => None,
                };
                let dt = stamped_dt.unwrap_or(arrival_dt);
                if dt <= 0.0 {
                    return;
                }
                self.drone_t = drone_time_s;
                // Dead reckoning: trapezoid of the world velocity.
                self.x += 0.5 * (self.xdot + vx) * dt;
                self.y += 0.5 * (self.ydot + vy) * dt;
                let a = dt / (RATE_FILTER_S + dt);
                self.zdot += a * ((z - self.z) / dt - self.zdot);
                self.thetadot += a * ((theta - self.theta) / dt - self.thetadot);
                self.phidot += a * ((phi - self.phi) / dt - self.phidot);
                let turn = crate::model::wrap_pi(psi - self.psi);
                self.psidot += a * (turn / dt - self.psidot);
                self.z = z;
                self.theta = theta;
                self.xdot = vx;
                self.ydot = vy;
                self.t = Some(now);
            }
        }
        self.phi = phi;
        self.psi = psi;
    }

    /// Follows what the link reports, as every user of the estimate does (a flight, a replayed log): a
    /// fresh pose past the drone's initialisation updates it, a confirmed heading jump moves its heading
    /// origin; other events leave it.
    pub fn follow(&mut self, now: Duration, event: &LinkEvent) {
        match event {
            LinkEvent::Navdata(nd) => {
                // A bootstrap packet's values mean nothing yet.
                if let Some(d) = nd
                    .demo
                    .filter(|_| !nd.state.get(StateBit::NavdataBootstrap))
                {
                    self.update_timed(now, &d, nd.time.map(|t| t.secs()));
                }
            }
            LinkEvent::HeadingJump { from_deg, to_deg } => self.heading_jumped(*from_deg, *to_deg),
            _ => {}
        }
    }

    /// The drone's heading reference jumped from `from_deg` to `to_deg` (navdata's degrees; confirmed by the
    /// link: faster than a drone turns): the heading's origin moves with it, so that the estimate's heading
    /// (and the dead reckoning it turns) carries on where it was.
    pub fn heading_jumped(&mut self, from_deg: f64, to_deg: f64) {
        if let Some(psi0) = &mut self.psi0 {
            *psi0 += psi_from_drone_yaw((to_deg - from_deg).to_radians());
        }
    }

    /// Whether a packet has been seen.
    pub fn has_data(&self) -> bool {
        self.t.is_some()
    }

    /// The state `[x z theta xdot zdot thetadot]` extrapolated to `now`.
    pub fn state(&self, now: Duration) -> State {
        let dt = self
            .t
            .map_or(0.0, |t| now.saturating_sub(t).as_secs_f64().min(0.2));
        State::new(
            self.x + self.xdot * dt,
            (self.z + self.zdot * dt).max(0.0),
            self.theta + self.thetadot * dt,
            self.xdot,
            self.zdot,
            self.thetadot,
        )
    }

    /// y, and the roll and yaw in the drone's own signs.
    pub fn uncontrolled(&self) -> Uncontrolled {
        Uncontrolled {
            y: self.y,
            phi: crate::control::inputs::drone_roll_from_paper_phi(self.phi),
            psi: crate::control::inputs::drone_yaw_from_psi(self.psi),
        }
    }

    /// The 3-D state `[y phi psi ydot phidot psidot]` extrapolated to `now` (psi wrapped to (-pi, pi]).
    pub fn lateral(&self, now: Duration) -> Lateral {
        let dt = self
            .t
            .map_or(0.0, |t| now.saturating_sub(t).as_secs_f64().min(0.2));
        Lateral::new(
            self.y + self.ydot * dt,
            self.phi + self.phidot * dt,
            crate::model::wrap_pi(self.psi + self.psidot * dt),
            self.ydot,
            self.phidot,
            self.psidot,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_confirmed_heading_jump_moves_the_origin_and_the_estimate_carries_on() {
        let ms = Duration::from_millis;
        let demo = |psi_deg: f32| NavdataDemo {
            psi_mdeg: psi_deg * 1e3,
            vx_mmps: 500.0,
            altitude_mm: 1000,
            ..Default::default()
        };
        let mut e = Estimator::default();
        for k in 0..10 {
            e.update(ms(67 * k), &demo(10.0));
        }
        let (before, y_before) = (
            e.lateral(ms(603))[crate::model::PSI],
            e.lateral(ms(603))[crate::model::Y],
        );
        // The drone's reference jumps by 90 deg (the drone did not turn).
        e.heading_jumped(10.0, 100.0);
        for k in 10..20 {
            e.update(ms(67 * k), &demo(100.0));
        }
        let after = e.lateral(ms(1273));
        assert!(
            (after[crate::model::PSI] - before).abs() < 1e-9,
            "{after:?}"
        );
        // The dead reckoning goes on along the same heading: 0.5 m/s forward, no sideways drift.
        assert!(
            (after[crate::model::Y] - y_before).abs() < 1e-9,
            "{after:?}"
        );
        assert!(after[crate::model::PSIDOT].abs() < 1e-9);
    }
}
