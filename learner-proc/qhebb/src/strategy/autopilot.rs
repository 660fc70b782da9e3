//! The baseline: the auto-pilot drives, the model learns where it disagrees.

use crate::channel::Decoded;

use super::{predicted_value, Decision, DriverMode, Strategy, StrategyCounters};

/// `u = a`; train when `|p - a| > tau`.
#[derive(Debug, Clone)]
pub struct AutopilotStrategy {
    tau: f32,
    counters: StrategyCounters,
}

impl AutopilotStrategy {
    pub fn new(tau: f32) -> Self {
        Self { tau, counters: StrategyCounters::default() }
    }
}

impl Strategy for AutopilotStrategy {
    fn decide(&mut self, autopilot: f32, prediction: Option<Decoded>) -> Decision {
        let p = predicted_value(prediction);
        self.counters.record_thresholded(self.tau, p, autopilot, autopilot, DriverMode::Autopilot)
    }

    fn counters(&self) -> StrategyCounters {
        self.counters
    }

    fn describe(&self) -> String {
        format!("autopilot (tau {})", self.tau)
    }
}
