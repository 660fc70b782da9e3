//! CARLA 0.9.8 LocalPlanner-style controllers: a lateral PID on the signed
//! angle between the heading and the direction to a look-ahead waypoint,
//! and a longitudinal PID on the speed error.

use std::collections::VecDeque;

use super::config::PidGains;

/// A PID with CARLA's discrete form: the integral is the sum of the last
/// `window` errors times dt, the derivative a one-step difference.
#[derive(Debug, Clone)]
pub struct Pid {
    gains: PidGains,
    dt: f32,
    window: usize,
    errors: VecDeque<f32>,
}

impl Pid {
    pub fn new(gains: PidGains, dt: f32, window: usize) -> Self {
        Self { gains, dt, window, errors: VecDeque::with_capacity(window + 1) }
    }

    /// Feeds one error and returns the clipped output in [lo, hi].
    pub fn update(&mut self, error: f32, lo: f32, hi: f32) -> f32 {
        self.errors.push_back(error);
        if self.errors.len() > self.window {
            self.errors.pop_front();
        }
        let (de, ie) = if self.errors.len() >= 2 {
            let n = self.errors.len();
            ((self.errors[n - 1] - self.errors[n - 2]) / self.dt, self.errors.iter().sum::<f32>() * self.dt)
        } else {
            (0.0, 0.0)
        };
        (self.gains.kp * error + self.gains.kd * de + self.gains.ki * ie).clamp(lo, hi)
    }

    pub fn reset(&mut self) {
        self.errors.clear();
    }
}

/// Signed angle (radians, left positive) from the heading `yaw` at `pos` to
/// the direction towards `target`, as CARLA computes it (acos of the dot
/// product, sign of the cross product).
pub fn heading_error(pos: [f32; 2], yaw: f32, target: [f32; 2]) -> f32 {
    let v = [yaw.cos(), yaw.sin()];
    let w = [target[0] - pos[0], target[1] - pos[1]];
    let wn = (w[0] * w[0] + w[1] * w[1]).sqrt();
    if wn < 1e-6 {
        return 0.0;
    }
    let dot = ((v[0] * w[0] + v[1] * w[1]) / wn).clamp(-1.0, 1.0);
    let angle = dot.acos();
    let cross = v[0] * w[1] - v[1] * w[0];
    if cross < 0.0 {
        -angle
    } else {
        angle
    }
}

/// The lateral controller: steering in [-1, 1], positive = left.
#[derive(Debug, Clone)]
pub struct LateralController {
    pid: Pid,
}

impl LateralController {
    /// CARLA keeps the last 10 errors for the integral.
    pub fn new(gains: PidGains, dt: f32) -> Self {
        Self { pid: Pid::new(gains, dt, 10) }
    }

    pub fn steer(&mut self, pos: [f32; 2], yaw: f32, target: [f32; 2]) -> f32 {
        self.pid.update(heading_error(pos, yaw, target), -1.0, 1.0)
    }

    pub fn reset(&mut self) {
        self.pid.reset();
    }
}

/// The longitudinal controller: output in [-1, 1], positive = throttle,
/// negative = brake.
#[derive(Debug, Clone)]
pub struct LongitudinalController {
    pid: Pid,
}

impl LongitudinalController {
    /// CARLA keeps the last 30 errors for the integral.
    pub fn new(gains: PidGains, dt: f32) -> Self {
        Self { pid: Pid::new(gains, dt, 30) }
    }

    pub fn control(&mut self, target_kmh: f32, speed_kmh: f32) -> f32 {
        self.pid.update(target_kmh - speed_kmh, -1.0, 1.0)
    }

    pub fn reset(&mut self) {
        self.pid.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_error_sign_is_left_positive() {
        assert!(heading_error([0.0, 0.0], 0.0, [5.0, 1.0]) > 0.0);
        assert!(heading_error([0.0, 0.0], 0.0, [5.0, -1.0]) < 0.0);
        assert!((heading_error([0.0, 0.0], 0.0, [0.0, 5.0]) - std::f32::consts::FRAC_PI_2).abs() < 1e-5);
    }

    #[test]
    fn pid_output_is_clipped() {
        let mut c = LateralController::new(PidGains { kp: 1.95, kd: 0.2, ki: 0.07 }, 0.05);
        assert_eq!(c.steer([0.0, 0.0], 0.0, [-1.0, 5.0]), 1.0);
    }
}
