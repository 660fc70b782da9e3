//! Siphon learning: the model drives until it strays more than `t_high`
//! from the auto-pilot; then the auto-pilot takes over, like a human
//! correcting the car, until the model agrees again within `t_low`.
//! [`SiphonLearning::Corrections`] trains only on those corrections.

use crate::channel::Decoded;

use super::{exceeds, predicted_value, Decision, DriverMode, SiphonLearning, Strategy, StrategyCounters};

/// Two thresholds with hysteresis; trains when `|p - a| > t_low` (tau = t_low),
/// with [`SiphonLearning::Corrections`] only while the auto-pilot drives.
#[derive(Debug, Clone)]
pub struct SiphonStrategy {
    t_low: f32,
    t_high: f32,
    learning: SiphonLearning,
    autopilot_in_control: bool,
    counters: StrategyCounters,
}

impl SiphonStrategy {
    /// `0 <= t_low <= t_high` is checked by [`super::build`]. The model starts in control.
    pub fn new(t_low: f32, t_high: f32, learning: SiphonLearning) -> Self {
        Self { t_low, t_high, learning, autopilot_in_control: false, counters: StrategyCounters::default() }
    }

    /// Whether the auto-pilot holds control after the last frame.
    pub fn autopilot_in_control(&self) -> bool {
        self.autopilot_in_control
    }
}

impl Strategy for SiphonStrategy {
    fn decide(&mut self, autopilot: f32, prediction: Option<Decoded>) -> Decision {
        let p = predicted_value(prediction);
        let e = (p - autopilot).abs();
        if self.autopilot_in_control {
            if e < self.t_low {
                self.autopilot_in_control = false;
            }
        } else if e > self.t_high {
            self.autopilot_in_control = true;
            self.counters.takeovers += 1;
        }
        let (applied, mode) = if self.autopilot_in_control { (autopilot, DriverMode::Autopilot) } else { (p, DriverMode::Model) };
        let d = Decision {
            applied: applied.clamp(-1.0, 1.0),
            train: exceeds(p, autopilot, self.t_low) && (self.learning == SiphonLearning::Always || self.autopilot_in_control),
            mode,
        };
        self.counters.record(&d);
        d
    }

    fn counters(&self) -> StrategyCounters {
        self.counters
    }

    fn describe(&self) -> String {
        format!("{}:{},{}", self.learning.spec_name(), self.t_low, self.t_high)
    }
}
