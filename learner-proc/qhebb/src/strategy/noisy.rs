//! Noisy learning: the auto-pilot drives with added noise, so the car
//! visits states the clean auto-pilot never shows the model.

use crate::channel::Decoded;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::{predicted_value, Decision, DriverMode, NoiseKind, Strategy, StrategyCounters};

/// `u = clip(a + e, -1, 1)`, `e` drawn from the noise (a fresh draw every
/// `hold` frames); trains when `|p - a| > tau` (the label stays `a`).
#[derive(Debug, Clone)]
pub struct NoisyStrategy {
    tau: f32,
    noise: NoiseKind,
    hold: u32,
    rng: ChaCha8Rng,
    current: f32,
    age: u32,
    counters: StrategyCounters,
}

impl NoisyStrategy {
    /// Widths `>= 0` and `hold >= 1` are checked by [`super::build`].
    pub fn new(tau: f32, noise: NoiseKind, hold: u32, seed: u64) -> Self {
        Self { tau, noise, hold: hold.max(1), rng: ChaCha8Rng::seed_from_u64(seed), current: 0.0, age: 0, counters: StrategyCounters::default() }
    }

    fn draw(&mut self) -> f32 {
        match self.noise {
            NoiseKind::Uniform { r } => r * (2.0 * self.rng.random::<f32>() - 1.0),
            NoiseKind::Gaussian { sigma } => sigma * self.rng.sample::<f32, _>(StandardNormal),
        }
    }

    /// The noise for this frame: a new draw when the held one has expired.
    fn noise_now(&mut self) -> f32 {
        if self.age == 0 {
            self.current = self.draw();
        }
        self.age = (self.age + 1) % self.hold;
        self.current
    }
}

impl Strategy for NoisyStrategy {
    fn decide(&mut self, autopilot: f32, prediction: Option<Decoded>) -> Decision {
        let p = predicted_value(prediction);
        let e = self.noise_now();
        self.counters.record_thresholded(self.tau, p, autopilot, autopilot + e, DriverMode::Autopilot)
    }

    fn counters(&self) -> StrategyCounters {
        self.counters
    }

    fn describe(&self) -> String {
        let noise = match self.noise {
            NoiseKind::Uniform { r } => format!("noisy-uniform:{r}"),
            NoiseKind::Gaussian { sigma } => format!("noisy-gauss:{sigma}"),
        };
        format!("{noise} (hold {}, tau {})", self.hold, self.tau)
    }
}
