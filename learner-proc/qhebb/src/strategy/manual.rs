//! Teaching by hand (docs/teach.md): a person at the wheel is the label.
//! While the person drives, their steering is applied and learned; while
//! the model drives (person-siphon), it steers until the person touches the
//! wheel, and what the person then steers is applied and learned until they
//! let go; while the auto-pilot drives, it is the label as in the baseline.

use crate::channel::Decoded;

use super::{exceeds, predicted_value, Decision, DriverMode, Strategy, StrategyCounters};

/// Who drives while a person teaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Driver {
    Person,
    Model,
    Autopilot,
}

/// The person at the wheel in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Person {
    /// The person's steering, in `[-1, 1]`.
    pub steer: f32,
    /// Whether the person's hands are on the wheel (a steering key held).
    pub touched: bool,
    pub driver: Driver,
}

impl Person {
    /// Whether the person's steering is applied (and so is the label) this frame.
    pub fn steers(&self) -> bool {
        self.driver == Driver::Person || (self.driver == Driver::Model && self.touched)
    }
}

/// `u` and the label from the person (or the auto-pilot, or the model, as
/// the person chose); trains when `|p - label| > tau` whenever a person or
/// the auto-pilot steers, never while the model drives unaided.
#[derive(Debug, Clone)]
pub struct ManualStrategy {
    tau: f32,
    person: Option<Person>,
    counters: StrategyCounters,
}

impl ManualStrategy {
    pub fn new(tau: f32) -> Self {
        Self { tau, person: None, counters: StrategyCounters::default() }
    }
}

impl Strategy for ManualStrategy {
    fn label(&self, person: Option<Person>, autopilot: f32) -> f32 {
        match person {
            Some(p) if p.steers() => p.steer,
            _ => autopilot,
        }
    }

    fn take_person(&mut self, person: Option<Person>, autopilot: f32) -> f32 {
        self.person = person;
        self.label(person, autopilot)
    }

    /// `label` is what [`Strategy::take_person`] returned. Without a person
    /// (no viewer) the auto-pilot drives.
    fn decide(&mut self, label: f32, prediction: Option<Decoded>) -> Decision {
        let p = predicted_value(prediction);
        let driver = self.person.map_or(Driver::Autopilot, |x| x.driver);
        let steers = self.person.is_some_and(|x| x.steers());
        let d = match driver {
            _ if steers => Decision { applied: label, train: exceeds(p, label, self.tau), mode: DriverMode::Person },
            Driver::Model => Decision { applied: p, train: false, mode: DriverMode::Model },
            _ => Decision { applied: label, train: exceeds(p, label, self.tau), mode: DriverMode::Autopilot },
        };
        let d = Decision { applied: d.applied.clamp(-1.0, 1.0), ..d };
        self.counters.record(&d);
        d
    }

    /// A person cannot be replayed: the logged decision is the truth.
    fn replay(&mut self, _label: f32, _prediction: Option<Decoded>, logged: Decision) -> Decision {
        self.counters.record(&logged);
        logged
    }

    fn counters(&self) -> StrategyCounters {
        self.counters
    }

    fn describe(&self) -> String {
        format!("manual (tau {})", self.tau)
    }
}
