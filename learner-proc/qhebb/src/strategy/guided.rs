//! Guided learning: the control blends the model's prediction with the
//! auto-pilot's steering, equally or by a logistic trust weight.

use crate::channel::Decoded;

use super::{predicted_value, Decision, DriverMode, Strategy, StrategyCounters};

/// `u = 0.5 p + 0.5 a`; train when `|p - a| > tau`.
#[derive(Debug, Clone)]
pub struct GuidedEqual {
    tau: f32,
    counters: StrategyCounters,
}

impl GuidedEqual {
    pub fn new(tau: f32) -> Self {
        Self { tau, counters: StrategyCounters::default() }
    }
}

impl Strategy for GuidedEqual {
    fn decide(&mut self, autopilot: f32, prediction: Option<Decoded>) -> Decision {
        let p = predicted_value(prediction);
        self.counters.record_thresholded(self.tau, p, autopilot, 0.5 * p + 0.5 * autopilot, DriverMode::Blend)
    }

    fn counters(&self) -> StrategyCounters {
        self.counters
    }

    fn describe(&self) -> String {
        format!("guided-equal (tau {})", self.tau)
    }
}

/// `u = w p + (1 - w) a` with `w = 1 / (1 + exp(k (|p - a| - e0)))`: the
/// model is trusted while it agrees with the auto-pilot.
#[derive(Debug, Clone)]
pub struct GuidedLogistic {
    tau: f32,
    k: f32,
    e0: f32,
    counters: StrategyCounters,
}

impl GuidedLogistic {
    /// Thesis defaults: `k = 20`, `e0 = 0.2`.
    pub const DEFAULT_K: f32 = 20.0;
    pub const DEFAULT_E0: f32 = 0.2;

    pub fn new(tau: f32, k: f32, e0: f32) -> Self {
        Self { tau, k, e0, counters: StrategyCounters::default() }
    }

    /// The model's weight for a disagreement `|p - a|`.
    pub fn weight(&self, disagreement: f32) -> f32 {
        1.0 / (1.0 + (self.k * (disagreement - self.e0)).exp())
    }
}

impl Strategy for GuidedLogistic {
    fn decide(&mut self, autopilot: f32, prediction: Option<Decoded>) -> Decision {
        let p = predicted_value(prediction);
        let w = self.weight((p - autopilot).abs());
        self.counters.record_thresholded(self.tau, p, autopilot, w * p + (1.0 - w) * autopilot, DriverMode::Blend)
    }

    fn counters(&self) -> StrategyCounters {
        self.counters
    }

    fn describe(&self) -> String {
        format!("guided-logistic:{},{} (tau {})", self.k, self.e0, self.tau)
    }
}
