//! Exploration strategies (docs/learning-impl.md, strategies table): each frame, from
//! the auto-pilot's steering `a` and the model's prediction `p`, decide the
//! applied control `u` and whether the frame is trained.

mod autopilot;
mod config;
mod guided;
mod manual;
mod noisy;
mod siphon;

pub use autopilot::AutopilotStrategy;
pub use config::{build, NoiseKind, SiphonLearning, StrategyConfig, StrategyError};
pub use guided::{GuidedEqual, GuidedLogistic};
pub use manual::{Driver, ManualStrategy, Person};
pub use noisy::NoisyStrategy;
pub use siphon::SiphonStrategy;

use crate::channel::Decoded;
use serde::Serialize;

/// Who steers the car this frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
#[repr(u8)]
pub enum DriverMode {
    Autopilot,
    Model,
    Blend,
    /// A person at the wheel (teach).
    Person,
}

impl DriverMode {
    const ALL: [DriverMode; 4] = [DriverMode::Autopilot, DriverMode::Model, DriverMode::Blend, DriverMode::Person];

    /// The mode's number in the control message and the write-ahead log.
    pub fn code(self) -> u8 {
        self as u8
    }

    pub fn from_code(c: u8) -> Option<Self> {
        Self::ALL.get(c as usize).copied()
    }
}

/// One frame's decision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// Control applied to the car, in `[-1, 1]`.
    pub applied: f32,
    /// Whether the frame `(x, a)` is trained.
    pub train: bool,
    pub mode: DriverMode,
}

/// Per-strategy frame counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct StrategyCounters {
    pub frames: u64,
    /// Hand-overs from the model to the auto-pilot (siphon).
    pub takeovers: u64,
    pub frames_autopilot: u64,
    pub frames_model: u64,
    pub frames_blend: u64,
    /// Frames a person steered (teach); absent from reports of other strategies.
    #[serde(skip_serializing_if = "is_zero")]
    pub frames_person: u64,
    /// Frames the strategy decided to train.
    pub frames_train: u64,
}

impl StrategyCounters {
    /// The decision of a strategy that trains when `|p - a| > tau` (all but
    /// siphon): `applied` clamped into `[-1, 1]`, recorded.
    pub(crate) fn record_thresholded(&mut self, tau: f32, p: f32, a: f32, applied: f32, mode: DriverMode) -> Decision {
        let d = Decision { applied: applied.clamp(-1.0, 1.0), train: exceeds(p, a, tau), mode };
        self.record(&d);
        d
    }

    /// Records one decision.
    pub fn record(&mut self, d: &Decision) {
        self.frames += 1;
        match d.mode {
            DriverMode::Autopilot => self.frames_autopilot += 1,
            DriverMode::Model => self.frames_model += 1,
            DriverMode::Blend => self.frames_blend += 1,
            DriverMode::Person => self.frames_person += 1,
        }
        self.frames_train += u64::from(d.train);
    }
}

/// A per-frame exploration policy.
pub trait Strategy: Send + std::fmt::Debug {
    /// Decides the control and the training flag. `autopilot` is finite;
    /// `prediction` is `None` when the model has no valid mode (treated as
    /// `p = 0` with certainty 0).
    fn decide(&mut self, autopilot: f32, prediction: Option<Decoded>) -> Decision;

    fn counters(&self) -> StrategyCounters;

    /// The label of a frame with this person at the wheel (or none). Every
    /// strategy but manual ignores the person: the label is the
    /// auto-pilot's steering.
    fn label(&self, _person: Option<Person>, autopilot: f32) -> f32 {
        autopilot
    }

    /// Sees the person at the wheel of this frame, if any, and returns the
    /// frame's [`Strategy::label`].
    fn take_person(&mut self, person: Option<Person>, autopilot: f32) -> f32 {
        self.label(person, autopilot)
    }

    /// Replays a logged frame (durability.md): by default decides again from
    /// the same inputs, which repeats the decision of a deterministic strategy.
    fn replay(&mut self, label: f32, prediction: Option<Decoded>, _logged: Decision) -> Decision {
        self.decide(label, prediction)
    }

    /// A short name with the parameters, e.g. `siphon:0.05,0.4`.
    fn describe(&self) -> String;
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// The prediction as a value, `None` meaning `p = 0`.
#[inline]
pub(crate) fn predicted_value(prediction: Option<Decoded>) -> f32 {
    prediction.map_or(0.0, |d| d.value)
}

/// The training rule shared by all strategies but siphon's: `|p - a| > tau`.
#[inline]
pub(crate) fn exceeds(p: f32, a: f32, tau: f32) -> bool {
    (p - a).abs() > tau
}
