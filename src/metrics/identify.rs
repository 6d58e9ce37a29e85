//! What a recorded flight with truth says of the vehicle, in the terms the emulator models: the horizontal
//! acceleration from tilt and the drag (TUM's form `dv/dt = c1 (c2 f - v)`, `f` the yaw-rotated tilt
//! direction), the take-off, and the sensors' noise. Fitted by least squares on a 20 ms grid of the
//! airborne part.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::estimate::{AIRBORNE_M, correlation, truth_at};
use crate::sim::replay::log::FlightLog;

/// The identified figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Identified {
    /// `c1 c2`: horizontal acceleration per unit of the tilt direction's sine, m/s^2 (g for a rigid thrust
    /// vector: 9.81).
    pub tilt_accel_mps2: f64,
    /// `c1`: the drag, 1/s.
    pub drag_per_s: f64,
    /// The fit's R^2.
    pub fit_r2: f64,
    /// Correlation of the tilt direction with the velocity along it: near +-1, the two regressors cannot be
    /// told apart and neither figure means much.
    pub tilt_velocity_r: f64,
    /// Fastest climb during the take-off, m/s (the truth).
    pub takeoff_climb_mps: f64,
    /// The altitude the take-off settles at (the truth's mean from 2 to 4 s after it left the ground), m.
    pub takeoff_altitude_m: f64,
    /// Sonar altitude minus the truth, airborne: mean, m.
    pub sonar_bias_m: f64,
    /// The sonar's white noise (successive distinct readings), m: what the emulator adds to each packet.
    pub sonar_noise_m: f64,
    /// The same of navdata's roll and pitch, deg (their mean).
    pub attitude_noise_deg: f64,
    /// The same of navdata's body velocities, m/s (their mean).
    pub velocity_noise_mps: f64,
}

/// The white part of a sensor's noise: the standard deviation of the differences between successive
/// distinct readings, over sqrt 2 (a reading repeated until the sensor updates is not a new sample).
fn step_noise(v: &[f64]) -> f64 {
    let d: Vec<f64> = v
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d != 0.0)
        .collect();
    if d.len() < 3 {
        return f64::NAN;
    }
    let m = d.iter().sum::<f64>() / d.len() as f64;
    (d.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / d.len() as f64).sqrt() / 2f64.sqrt()
}

/// Identifies what `log` says of the vehicle; None without truth or without an airborne part.
pub fn identify(log: &FlightLog) -> Option<Identified> {
    if !log.has_truth() {
        return None;
    }
    let t0 = log.samples.first()?.t_s;
    let nav_at = |t: f64| log.sample_at(t);
    let lifted = log
        .samples
        .iter()
        .find(|s| s.truth.is_some_and(|t| t.z_m > 0.1))?
        .t_s
        - t0;
    // Velocity and acceleration of the truth by central differences over +-0.1 s.
    let (h, grid) = (0.1, 0.02);
    let vel = |t: f64| -> Option<(f64, f64)> {
        let (a, b) = (truth_at(log, t - h)?, truth_at(log, t + h)?);
        Some(((b.x_m - a.x_m) / (2.0 * h), (b.y_m - a.y_m) / (2.0 * h)))
    };
    let mut rows: Vec<[f64; 4]> = Vec::new();
    let mut b = Vec::new();
    let (mut f_along, mut v_along) = (Vec::new(), Vec::new());
    let mut t = lifted + 2.0;
    while t + 2.0 * h < log.duration_s() {
        let (Some((vx, vy)), Some((vx0, vy0)), Some((vx1, vy1)), Some(tr), Some(nav)) =
            (vel(t), vel(t - h), vel(t + h), truth_at(log, t), nav_at(t))
        else {
            t += grid;
            continue;
        };
        t += grid;
        if tr.z_m < AIRBORNE_M {
            continue;
        }
        let (ax, ay) = ((vx1 - vx0) / (2.0 * h), (vy1 - vy0) / (2.0 * h));
        // The tilt direction in the body frame (forward, left) from navdata's angles: pitch + nose up, roll
        // + right side down; turned into the world by the truth's heading (counter-clockwise).
        let forward = (-nav.pitch_deg).to_radians().sin();
        let left = -nav.roll_deg.to_radians().sin();
        let psi = tr.yaw_deg.to_radians();
        let (fx, fy) = (
            forward * psi.cos() - left * psi.sin(),
            forward * psi.sin() + left * psi.cos(),
        );
        // dv/dt = c1 c2 f - c1 v + a wind bias per axis.
        rows.push([fx, -vx, 1.0, 0.0]);
        b.push(ax);
        rows.push([fy, -vy, 0.0, 1.0]);
        b.push(ay);
        f_along.push(fx);
        v_along.push(vx);
        f_along.push(fy);
        v_along.push(vy);
    }
    if rows.len() < 20 {
        return None;
    }
    let a = DMatrix::from_fn(rows.len(), 4, |i, j| rows[i][j]);
    let bv = DVector::from_vec(b);
    let sol = a.clone().svd(true, true).solve(&bv, 1e-12).ok()?;
    let res = &bv - &a * &sol;
    let mean = bv.mean();
    let var = bv.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>();
    let fit_r2 = 1.0 - res.norm_squared() / var;
    // The take-off, from the truth.
    let mut climb: f64 = 0.0;
    let mut settle = Vec::new();
    let mut t = (lifted - 1.0).max(0.0);
    while t < lifted + 4.0 {
        if let (Some(p), Some(q)) = (truth_at(log, t), truth_at(log, t + 0.05)) {
            if t < lifted + 1.5 {
                climb = climb.max((q.z_m - p.z_m) / 0.05);
            }
            if t >= lifted + 2.0 {
                settle.push(p.z_m);
            }
        }
        t += 0.05;
    }
    let airborne: Vec<_> = log
        .samples
        .iter()
        .filter(|s| s.t_s - t0 > lifted + 2.0 && s.truth.is_some_and(|t| t.z_m > AIRBORNE_M))
        .collect();
    let sonar: Vec<f64> = airborne.iter().map(|s| s.altitude_m).collect();
    let bias: Vec<f64> = airborne
        .iter()
        .filter_map(|s| Some(s.altitude_m - s.truth?.z_m))
        .collect();
    let roll: Vec<f64> = airborne.iter().map(|s| s.roll_deg).collect();
    let pitch: Vec<f64> = airborne.iter().map(|s| s.pitch_deg).collect();
    let vxs: Vec<f64> = airborne.iter().map(|s| s.vx_mps).collect();
    let vys: Vec<f64> = airborne.iter().map(|s| s.vy_mps).collect();
    Some(Identified {
        tilt_accel_mps2: sol[0],
        drag_per_s: sol[1],
        fit_r2,
        tilt_velocity_r: correlation(&f_along, &v_along),
        takeoff_climb_mps: climb,
        takeoff_altitude_m: settle.iter().sum::<f64>() / settle.len().max(1) as f64,
        sonar_bias_m: bias.iter().sum::<f64>() / bias.len().max(1) as f64,
        sonar_noise_m: step_noise(&sonar),
        attitude_noise_deg: 0.5 * (step_noise(&roll) + step_noise(&pitch)),
        velocity_noise_mps: 0.5 * (step_noise(&vxs) + step_noise(&vys)),
    })
}
