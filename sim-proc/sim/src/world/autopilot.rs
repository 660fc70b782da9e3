//! CARLA 0.9.8 LocalPlanner-style controllers: a lateral PID on the signed
//! angle between the heading and the direction to a waypoint ahead, the
//! waypoint queue that picks it, and a longitudinal PID on the speed error.

use std::collections::VecDeque;

use super::config::{PidForm, PidGains};
use crate::town::Polyline;

/// A PID with CARLA's discrete form: the integral is the sum of the last
/// `window` errors times dt, the derivative a one-step difference; `form`
/// says whether the gains then see them once more scaled by dt (CARLA 0.9.8).
#[derive(Debug, Clone)]
pub struct Pid {
    gains: PidGains,
    dt: f32,
    window: usize,
    form: PidForm,
    errors: VecDeque<f32>,
}

impl Pid {
    pub fn new(gains: PidGains, dt: f32, window: usize, form: PidForm) -> Self {
        Self { gains, dt, window, form, errors: VecDeque::with_capacity(window + 1) }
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
        let (de, ie) = match self.form {
            PidForm::Textbook => (de, ie),
            // CARLA 0.9.8 `_pid_control`: `K_D * _de / dt + K_I * _ie * dt`.
            PidForm::Carla098 => (de / self.dt, ie * self.dt),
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
    pub fn new(gains: PidGains, dt: f32, form: PidForm) -> Self {
        Self { pid: Pid::new(gains, dt, 10, form) }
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
    pub fn new(gains: PidGains, dt: f32, form: PidForm) -> Self {
        Self { pid: Pid::new(gains, dt, 30, form) }
    }

    pub fn control(&mut self, target_kmh: f32, speed_kmh: f32) -> f32 {
        self.pid.update(target_kmh - speed_kmh, -1.0, 1.0)
    }

    pub fn reset(&mut self) {
        self.pid.reset();
    }
}

/// CARLA 0.9.8's waypoint queue: waypoints every `spacing` metres along the
/// route (CARLA's sampling radius, one second at the target speed); the
/// target is the first one not yet passed, and after each control every
/// waypoint of the next five up to the last one closer than
/// `purge_ratio * spacing` to the car is dropped (MIN_DISTANCE_PERCENTAGE
/// 0.9). The target jumps one spacing ahead each time: in turns those jumps
/// are the auto-pilot's bursts of near-maximum steering (thesis 4.3).
#[derive(Debug, Clone)]
pub struct WaypointQueue {
    points: Vec<[f32; 2]>,
    next: usize,
    min_distance: f32,
}

impl WaypointQueue {
    /// CARLA looks at five buffered waypoints when it purges.
    const BUFFER: usize = 5;
    /// CARLA 0.9.8's `MIN_DISTANCE_PERCENTAGE`.
    pub const PURGE_RATIO: f32 = 0.9;

    /// Waypoints from `spacing` past the start to a few beyond the route's
    /// end, continued straight along its last heading so the target never
    /// runs out before the segment completes.
    pub fn new(route: &Polyline, spacing: f32) -> Self {
        let spacing = spacing.max(0.5);
        let len = route.length();
        let end = route.point_at(len);
        let yaw = route.heading_at(len);
        let points = (1..)
            .map(|k| k as f32 * spacing)
            .take_while(|&s| s <= len + 3.0 * spacing)
            .map(|s| if s <= len { route.point_at(s) } else { [end[0] + (s - len) * yaw.cos(), end[1] + (s - len) * yaw.sin()] })
            .collect();
        Self { points, next: 0, min_distance: Self::PURGE_RATIO * spacing }
    }

    /// The current target waypoint.
    pub fn target(&self) -> [f32; 2] {
        self.points[self.next.min(self.points.len() - 1)]
    }

    /// Drops the passed waypoints, as CARLA does after computing a control.
    pub fn purge(&mut self, pos: [f32; 2]) {
        let to = (self.next + Self::BUFFER).min(self.points.len());
        let last = (self.next..to).rev().find(|&i| {
            let p = self.points[i];
            ((p[0] - pos[0]).powi(2) + (p[1] - pos[1]).powi(2)).sqrt() < self.min_distance
        });
        if let Some(i) = last {
            self.next = (i + 1).min(self.points.len() - 1);
        }
    }
}

/// UE4's vehicle input rate (`FVehicleInputRate::InterpInputValue`), which
/// CARLA's cars apply to the steering command: the wheel's normalised angle
/// moves towards the command at `rise` per second while its magnitude grows
/// and at `fall` per second while it shrinks.
pub fn rate_limit(current: f32, command: f32, rise: f32, fall: f32, dt: f32) -> f32 {
    let delta = command - current;
    let rising = ((delta > 0.0) == (current > 0.0)) || (delta != 0.0 && current == 0.0);
    let max = dt * if rising { rise } else { fall };
    current + delta.clamp(-max, max)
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
        let mut c = LateralController::new(PidGains { kp: 1.95, kd: 0.2, ki: 0.07 }, 0.05, PidForm::Carla098);
        assert_eq!(c.steer([0.0, 0.0], 0.0, [-1.0, 5.0]), 1.0);
    }

    /// CARLA 0.9.8 divides the derivative by dt once more: a step of the
    /// error by 0.01 rad gives K_D 0.2 x 0.01 / 0.05² = 0.8 on top of K_P.
    #[test]
    fn carla_form_scales_derivative_and_integral_by_dt_again() {
        let g = PidGains { kp: 0.0, kd: 0.2, ki: 0.0 };
        let mut carla = Pid::new(g, 0.05, 10, PidForm::Carla098);
        let mut text = Pid::new(g, 0.05, 10, PidForm::Textbook);
        carla.update(0.0, -10.0, 10.0);
        text.update(0.0, -10.0, 10.0);
        assert!((carla.update(0.01, -10.0, 10.0) - 0.8).abs() < 1e-4);
        assert!((text.update(0.01, -10.0, 10.0) - 0.04).abs() < 1e-4);
        let g = PidGains { kp: 0.0, kd: 0.0, ki: 1.0 };
        let mut carla = Pid::new(g, 0.05, 10, PidForm::Carla098);
        carla.update(1.0, -10.0, 10.0);
        assert!((carla.update(1.0, -10.0, 10.0) - 2.0 * 0.05 * 0.05).abs() < 1e-6);
    }

    #[test]
    fn waypoint_target_jumps_one_spacing_when_passed() {
        let route = Polyline::new((0..=40).map(|i| [i as f32, 0.0]).collect());
        let mut q = WaypointQueue::new(&route, 5.0);
        assert_eq!(q.target(), [5.0, 0.0]);
        q.purge([0.4, 0.0]);
        assert_eq!(q.target(), [5.0, 0.0], "4.6 m away is not yet within 0.9 x 5 m");
        q.purge([0.6, 0.0]);
        assert_eq!(q.target(), [10.0, 0.0]);
        // Only the next five waypoints are looked at (CARLA's buffer): a
        // car far ahead of its queue catches up step by step.
        q.purge([40.0, 0.0]);
        assert_eq!(q.target(), [10.0, 0.0]);
        // Past the end the queue goes on straight ahead.
        for x in 1..=44 {
            q.purge([x as f32, 0.0]);
        }
        assert!(q.target()[0] > 44.0, "{:?}", q.target());
    }

    #[test]
    fn steering_input_rises_slower_than_it_falls() {
        let mut s = 0.0;
        for _ in 0..3 {
            s = rate_limit(s, 1.0, 2.5, 5.0, 0.05);
        }
        assert!((s - 0.375).abs() < 1e-6);
        let back = rate_limit(s, 0.0, 2.5, 5.0, 0.05);
        assert!((back - 0.125).abs() < 1e-6);
        assert_eq!(rate_limit(0.1, 0.12, 2.5, 5.0, 0.05), 0.12);
    }
}
