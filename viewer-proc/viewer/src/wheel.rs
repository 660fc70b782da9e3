//! The person's steering wheel from two keys, smoothed as in CARLA's
//! `manual_control.py`: holding a key turns the wheel steadily towards full
//! lock, letting go returns it to the centre (faster than it turned).

/// Turn per second while a key is held (full lock in 0.67 s).
pub const TURN_RATE: f32 = 1.5;
/// Return to the centre per second once both keys are released.
pub const RETURN_RATE: f32 = 4.0;

/// A wheel steered by a left and a right key; left is positive, as in the simulator.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SteeringWheel {
    steer: f32,
    left: bool,
    right: bool,
}

impl SteeringWheel {
    /// A key went down (`down`) or up.
    pub fn set_left(&mut self, down: bool) {
        self.left = down;
    }

    pub fn set_right(&mut self, down: bool) {
        self.right = down;
    }

    /// Advances the wheel by `dt` seconds.
    pub fn update(&mut self, dt: f32) {
        let dt = dt.clamp(0.0, 0.25);
        match (self.left, self.right) {
            (true, false) => self.steer = (self.steer + TURN_RATE * dt).min(1.0),
            (false, true) => self.steer = (self.steer - TURN_RATE * dt).max(-1.0),
            // Both keys: the hands hold the wheel where it is.
            (true, true) => {}
            (false, false) => {
                let step = RETURN_RATE * dt;
                self.steer = if self.steer.abs() <= step { 0.0 } else { self.steer - step * self.steer.signum() };
            }
        }
    }

    /// The steering, in `[-1, 1]`.
    pub fn steer(&self) -> f32 {
        self.steer
    }

    /// Whether the person's hands are on the wheel: a steering key is held.
    pub fn touched(&self) -> bool {
        self.left || self.right
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holding_turns_and_letting_go_centres() {
        let mut w = SteeringWheel::default();
        w.set_left(true);
        for _ in 0..10 {
            w.update(0.05);
        }
        assert!((w.steer() - 0.75).abs() < 1e-5 && w.touched(), "{w:?}");
        for _ in 0..10 {
            w.update(0.05);
        }
        assert_eq!(w.steer(), 1.0);
        w.set_left(false);
        w.update(0.1);
        assert!((w.steer() - 0.6).abs() < 1e-5 && !w.touched());
        w.update(0.2);
        assert_eq!(w.steer(), 0.0);
        w.set_right(true);
        w.update(0.2);
        assert!((w.steer() + 0.3).abs() < 1e-5);
    }
}
