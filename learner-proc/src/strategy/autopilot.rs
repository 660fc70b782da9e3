//! The baseline: the auto-pilot drives, the model learns where it disagrees.

use vision_proc::channel::Decoded;

use super::{exceeds, predicted_value, Decision, DriverMode, Strategy, StrategyCounters};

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
        let d = Decision {
            applied: autopilot.clamp(-1.0, 1.0),
            train: exceeds(p, autopilot, self.tau),
            mode: DriverMode::Autopilot,
        };
        self.counters.record(&d);
        d
    }

    fn counters(&self) -> StrategyCounters {
        self.counters
    }

    fn describe(&self) -> String {
        format!("autopilot (tau {})", self.tau)
    }
}
