//! The window's keys (docs/teach.md, "Keys") and the state they change:
//! who drives, the weather asked for, the help overlay, and the counts of
//! the keys that ask the supervisor for something.

use crate::wheel::SteeringWheel;

/// Who drives; the codes are `shm_schemas::driver`'s.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Driver {
    Person,
    Model,
    Autopilot,
    /// Nobody at the wheel: the window watches a run whose strategy decides
    /// (`supervisor drive --viewer`); Space and T do nothing.
    Watch,
}

impl Driver {
    pub fn code(self) -> u32 {
        match self {
            Driver::Person => 1,
            Driver::Model => 2,
            Driver::Autopilot => 3,
            Driver::Watch => 0,
        }
    }

    pub fn from_code(c: u32) -> Option<Self> {
        [Driver::Person, Driver::Model, Driver::Autopilot, Driver::Watch].into_iter().find(|d| d.code() == c)
    }

    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "person" => Some(Driver::Person),
            "model" => Some(Driver::Model),
            "autopilot" => Some(Driver::Autopilot),
            "watch" => Some(Driver::Watch),
            _ => None,
        }
    }
}

/// A key of the window, whatever the window system calls it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Key {
    Left,
    Right,
    /// Hands the wheel to the model, or takes it back.
    Space,
    /// Toggles the auto-pilot.
    T,
    /// Next segment.
    N,
    /// Previous segment.
    P,
    /// Restart the segment.
    R,
    /// Next weather.
    W,
    /// Save the model.
    S,
    /// Toggles the help.
    F1,
    /// Pause or resume.
    Pause,
    /// Save and quit.
    Escape,
}

/// What a key asks the supervisor for; [`Controls::presses`] counts each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    Next,
    Previous,
    Restart,
    Save,
    Quit,
    Pause,
}

impl Action {
    pub const ALL: [Action; 6] = [Action::Next, Action::Previous, Action::Restart, Action::Save, Action::Quit, Action::Pause];
}

/// The keys as the help overlay and README list them.
pub const HELP: &[(&str, &str)] = &[
    ("Left/Right, A/D", "steer (the wheel returns to centre)"),
    ("Space", "hand the wheel to the model / take it back"),
    ("T", "auto-pilot on / off"),
    ("N / P", "next / previous segment"),
    ("R", "restart the segment"),
    ("W", "next weather"),
    ("S", "save the model"),
    ("F2, Pause", "pause / resume"),
    ("F1", "this help"),
    ("Esc", "save and quit"),
];

/// Number of weather presets of the simulator (`sim::render::Weather::ALL`).
pub const WEATHERS: u32 = 7;

/// What the person's keys have set.
#[derive(Debug, Clone, PartialEq)]
pub struct Controls {
    pub wheel: SteeringWheel,
    pub driver: Driver,
    /// Weather code + 1 asked for (0: the simulator's own).
    pub weather: u32,
    pub help: bool,
    pub paused: bool,
    /// How often each [`Action`] was asked for, indexed by `Action as usize`.
    pub presses: [u32; Action::ALL.len()],
}

impl Controls {
    pub fn new(driver: Driver) -> Self {
        Self { wheel: SteeringWheel::default(), driver, weather: 0, help: false, paused: false, presses: [0; Action::ALL.len()] }
    }

    /// A key went down (`down`) or up; `shown_weather` is the weather code
    /// of the frame on screen (W moves on from it). Returns whether
    /// anything the supervisor reads changed.
    pub fn key(&mut self, key: Key, down: bool, shown_weather: u32) -> bool {
        match key {
            Key::Left => {
                self.wheel.set_left(down);
                return true;
            }
            Key::Right => {
                self.wheel.set_right(down);
                return true;
            }
            _ if !down => return false,
            Key::Space | Key::T if self.driver == Driver::Watch => return false,
            Key::Space => self.driver = if self.driver == Driver::Model { Driver::Person } else { Driver::Model },
            Key::T => self.driver = if self.driver == Driver::Autopilot { Driver::Person } else { Driver::Autopilot },
            Key::N => self.presses[Action::Next as usize] += 1,
            Key::P => self.presses[Action::Previous as usize] += 1,
            Key::R => self.presses[Action::Restart as usize] += 1,
            Key::W => self.weather = (shown_weather + 1) % WEATHERS + 1,
            Key::S => self.presses[Action::Save as usize] += 1,
            Key::Pause => {
                self.paused = !self.paused;
                self.presses[Action::Pause as usize] += 1;
            }
            Key::Escape => self.presses[Action::Quit as usize] += 1,
            Key::F1 => {
                self.help = !self.help;
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn space_and_t_switch_the_driver() {
        let mut c = Controls::new(Driver::Person);
        c.key(Key::Space, true, 0);
        assert_eq!(c.driver, Driver::Model);
        c.key(Key::Space, false, 0);
        c.key(Key::Space, true, 0);
        assert_eq!(c.driver, Driver::Person);
        c.key(Key::T, true, 0);
        assert_eq!(c.driver, Driver::Autopilot);
        c.key(Key::Space, true, 0);
        assert_eq!(c.driver, Driver::Model);
        c.key(Key::T, true, 0);
        c.key(Key::T, true, 0);
        assert_eq!(c.driver, Driver::Person);
    }

    #[test]
    fn presses_count_and_weather_cycles() {
        let mut c = Controls::new(Driver::Person);
        for _ in 0..3 {
            assert!(c.key(Key::N, true, 0));
        }
        assert!(!c.key(Key::N, false, 0));
        assert_eq!(c.presses[Action::Next as usize], 3);
        c.key(Key::W, true, 6);
        assert_eq!(c.weather, 1, "after the last preset (code 6) comes the first (code 0, sent as 1)");
        c.key(Key::W, true, 0);
        assert_eq!(c.weather, 2);
        assert!(!c.key(Key::F1, true, 0));
        assert!(c.help);
    }
}
