//! The emulated body in flight: the battery drained by the power drawn, what the onboard loops are asked for
//! by the control state and the last PCMD, the fall with the motors off, and one integration step of the body
//! under its loops (the identified models in the module above).

use std::time::Duration;

use super::{EmulatedDrone, LoopCommands, TAKEOFF_CLIMB_MPS};
use crate::link::at;
use crate::link::navdata::ControlState;

impl EmulatedDrone {
    /// The battery drains by the energy drawn: the rotors' power under the last step's thrust (each a
    /// quarter of it) climbing at the speed along the thrust axis, and the avionics' always. Empty, the drone
    /// lands.
    pub(super) fn drain_battery(&mut self, motors: bool, h: f64) {
        let rotor_n = if motors {
            self.cfg.params.mass_kg * self.thrust_per_kg / 4.0
        } else {
            0.0
        };
        let tr = &self.truth;
        let (cp, sp) = (tr.psi.cos(), tr.psi.sin());
        let v_fwd = tr.vel[0] * cp + tr.vel[1] * sp;
        let v_right = tr.vel[0] * sp - tr.vel[1] * cp;
        let v_c = v_fwd * tr.theta.sin()
            + v_right * tr.phi.sin()
            + tr.vel[2] * tr.theta.cos() * tr.phi.cos();
        self.power_w = crate::model::electrical_power_w(
            &self.cfg.power,
            &crate::model::RotorForces([rotor_n; 4]),
            v_c,
        );
        let drawn_wh = self.power_w * h / 3600.0;
        self.battery = (self.battery - 100.0 * drawn_wh / self.cfg.power.battery_wh).max(0.0);
        if motors && self.battery <= 0.0 {
            self.control = ControlState::Landing;
        }
    }

    /// What the onboard loops are asked for now by the control state and the last PCMD, with the ceiling
    /// `control:altitude_max` (no climb once the climb left to brake would pass it).
    pub(super) fn loop_commands(&mut self) -> LoopCommands {
        let mut cmd = LoopCommands::default();
        let t = &self.truth;
        let (c, s) = (t.psi.cos(), t.psi.sin());
        // Body-frame horizontal velocity: forward and left.
        let v_fwd = t.vel[0] * c + t.vel[1] * s;
        let v_left = -t.vel[0] * s + t.vel[1] * c;
        match self.control {
            ControlState::TakingOff => {
                // Climb, and stop climbing where the take-off's vertical loop, left to brake on its own
                // (first order: it travels v T further), comes to rest at the take-off altitude; hovering
                // once at rest there.
                let tau = self.cfg.takeoff_time_constant_s;
                cmd.vz = TAKEOFF_CLIMB_MPS;
                if t.pos[2] + t.vel[2] * tau >= self.cfg.takeoff_altitude_m - 1e-3 {
                    cmd.vz = 0.0;
                    if t.vel[2].abs() < 0.02 {
                        self.control = ControlState::Hovering;
                    }
                }
            }
            ControlState::Landing => {
                cmd.vz = -0.5;
            }
            ControlState::Flying | ControlState::Hovering => {
                let p = self.pcmd;
                if p.flag & at::PCMD_PROGRESSIVE != 0 {
                    self.control = ControlState::Flying;
                    cmd.theta = -(p.pitch as f64) * self.cfg.euler_angle_max_rad;
                    cmd.phi = p.roll as f64 * self.cfg.euler_angle_max_rad;
                    cmd.vz = p.gaz as f64 * self.cfg.control_vz_max_mmps * 1e-3;
                    // PCMD yaw + turns clockwise seen from above: psi (counter-clockwise) falls.
                    cmd.yaw_rate = crate::control::inputs::psi_from_drone_yaw(
                        p.yaw as f64 * self.cfg.control_yaw_rad_s,
                    );
                } else {
                    // Hover in place: the onboard loop brakes the horizontal velocity.
                    self.control = ControlState::Hovering;
                    let k = self.cfg.hover_brake_rad_per_mps;
                    let brake = |v: f64| {
                        (-k * v).clamp(-self.cfg.euler_angle_max_rad, self.cfg.euler_angle_max_rad)
                    };
                    cmd.theta = brake(v_fwd);
                    cmd.phi = -brake(v_left);
                }
            }
            _ => {}
        }
        let ceiling_m = self.cfg.altitude_max_mm * 1e-3;
        let t = &self.truth;
        if t.pos[2] + t.vel[2].max(0.0) * self.cfg.vz_time_constant_s >= ceiling_m {
            cmd.vz = cmd.vz.min(0.0);
        }
        cmd
    }

    /// Motors off: in the air the drone falls (drag-free), on the ground it rests.
    pub(super) fn fall(&mut self, h: f64) {
        let g = self.cfg.params.gravity_mps2;
        let t = &mut self.truth;
        if t.pos[2] > 0.0 {
            t.vel[2] -= g * h;
            for i in 0..3 {
                t.pos[i] += t.vel[i] * h;
            }
        }
        if t.pos[2] <= 0.0 {
            t.pos[2] = 0.0;
            t.vel = [0.0; 3];
            t.theta += (0.0 - t.theta) * (h / 0.05).min(1.0);
            t.phi += (0.0 - t.phi) * (h / 0.05).min(1.0);
        }
    }

    /// Motors on: the onboard loops (first order) answer `cmd`, and the body moves under its thrust, drag
    /// and the gust; the ceiling holds and the ground stops a descent (a landing ends there).
    pub(super) fn fly_body(&mut self, now: Duration, h: f64, cmd: LoopCommands) {
        let g = self.cfg.params.gravity_mps2;
        let ceiling_m = self.cfg.altitude_max_mm * 1e-3;
        let t = &mut self.truth;
        // The heading the commands were computed at.
        let (c, s) = (t.psi.cos(), t.psi.sin());
        let tau = self.cfg.tilt_time_constant_s;
        t.theta += (cmd.theta - t.theta) * h / tau;
        t.phi += (cmd.phi - t.phi) * h / tau;
        // The yaw command reaches the rate loop yaw_delay_s late; the loop regulates a biased gyro.
        self.yaw_queue.push_back((now, cmd.yaw_rate));
        let due = now.saturating_sub(Duration::from_secs_f64(self.cfg.yaw_delay_s.max(0.0)));
        while self.yaw_queue.len() > 1 && self.yaw_queue[1].0 <= due {
            self.yaw_queue.pop_front();
        }
        let yaw_rate_cmd = match self.yaw_queue.front() {
            Some(&(t_cmd, r)) if t_cmd <= due => r,
            _ => 0.0,
        };
        let yaw_bias = self.cfg.yaw_drift_deg_s.to_radians() + self.yaw_walk;
        let psi_acc = 10.0 * (yaw_rate_cmd - yaw_bias - t.psi_rate);
        t.psi_rate += psi_acc * h;
        // Yaw as the drone reports it: wrapped to (-180, 180] degrees.
        t.psi = crate::model::wrap_pi(t.psi + t.psi_rate * h);
        let tau_z = if self.control == ControlState::TakingOff {
            self.cfg.takeoff_time_constant_s
        } else {
            self.cfg.vz_time_constant_s
        };
        let zdd = (cmd.vz - t.vel[2]) / tau_z;
        // Thrust per unit mass that gives this vertical acceleration at this attitude.
        let thrust = (zdd + g) / (t.theta.cos() * t.phi.cos()).max(0.2);
        self.thrust_per_kg = thrust.max(0.0);
        let a_fwd = thrust * t.theta.sin();
        let a_right = thrust * t.phi.sin();
        let gust = if self.cfg.gust_mps2 > 0.0 {
            self.cfg.gust_mps2 * (0.7 * now.as_secs_f64()).sin() * (0.23 * now.as_secs_f64()).sin()
        } else {
            0.0
        };
        let ax = a_fwd * c + a_right * s - self.cfg.drag_per_s * t.vel[0] + gust;
        let ay =
            a_fwd * s - a_right * c - self.cfg.drag_per_s * (t.vel[1] - self.cfg.crosswind_mps);
        t.vel[0] += ax * h;
        t.vel[1] += ay * h;
        t.vel[2] += zdd * h;
        for i in 0..3 {
            t.pos[i] += t.vel[i] * h;
        }
        if t.pos[2] > ceiling_m {
            // The onboard altitude loop holds the ceiling.
            t.pos[2] = ceiling_m;
            t.vel[2] = t.vel[2].min(0.0);
        }
        if t.pos[2] <= 0.0 {
            t.pos[2] = 0.0;
            t.vel = [0.0; 3];
            if self.control == ControlState::Landing {
                self.control = ControlState::Landed;
                t.theta = 0.0;
                t.phi = 0.0;
            }
        }
    }
}
