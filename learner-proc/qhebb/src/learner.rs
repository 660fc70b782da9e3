//! One frame of online learning: code the features, predict, let the
//! strategy decide the control and the training flag, update the model.

use crate::channel::{Decoded, SparseChannels};
use serde::{Deserialize, Serialize};

use crate::error::LearnError;
use crate::input::{FeatureRange, InputCoder, InputError};
use crate::model::QHebbModel;
use crate::params::{Decoder, ModelParams, ParamError};
use crate::strategy::{self, Decision, DriverMode, Person, Strategy, StrategyConfig, StrategyCounters, StrategyError};

/// Everything a learner is built from (one TOML file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct LearnerConfig {
    pub model: ModelParams,
    pub strategy: StrategyConfig,
    /// Coding range of the features (thesis 4.2.1).
    pub feature_range: FeatureRange,
    /// Seed of every random draw (noise).
    pub seed: u64,
    /// Decoder of the frozen (test) model; training always decodes the
    /// strongest mode.
    pub decoder: Decoder,
}

/// Why a learner cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("model parameters: {0}")]
    Model(#[from] ParamError),
    #[error("strategy: {0}")]
    Strategy(#[from] StrategyError),
    #[error("input coding: {0}")]
    Input(#[from] InputError),
    #[error("could not parse learner configuration: {0}")]
    Toml(String),
    #[error("model has K_in = {model_k_in} and {model_features} features, the configuration {k_in} and {features}")]
    Mismatch { model_k_in: usize, model_features: usize, k_in: usize, features: usize },
}

impl LearnerConfig {
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let c: Self = toml::from_str(text).map_err(|e| ConfigError::Toml(e.to_string()))?;
        c.validate()?;
        Ok(c)
    }

    /// Everything a learner built from this configuration would refuse:
    /// model, strategy, decoder and the feature coding range, checked
    /// without allocating the model (a caller checks before it starts).
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.model.validate()?;
        self.strategy.validate()?;
        self.decoder.validate()?;
        InputCoder::new(self.model.k_in, self.model.features, &self.feature_range)?;
        Ok(())
    }
}

/// What the learner did with one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameOutput {
    /// Control applied to the car.
    pub applied: f32,
    /// Decoded prediction (`None`: no valid mode).
    pub predicted: Option<f32>,
    /// Certainty of the prediction (0 without one).
    pub certainty: f32,
    pub trained: bool,
    pub mode: DriverMode,
}

enum Mode {
    Training(Box<dyn Strategy>),
    /// Test mode: the model drives alone (`u = p`, no prediction -> 0), no training.
    Frozen,
}

/// Model + strategy + input coder.
pub struct Learner {
    model: QHebbModel,
    coder: InputCoder,
    mode: Mode,
    /// Used while frozen.
    decoder: Decoder,
    coded: Vec<SparseChannels>,
    /// When the last frame's prediction was made, on `clock` (latency profile).
    predicted_ns: u64,
    clock: fn() -> u64,
}

/// The default clock: ns since the first call in this process. A node sets
/// the pipeline's `CLOCK_MONOTONIC` with [`Learner::set_clock`] so the stamp
/// subtracts from other processes' stamps; the library itself needs no IPC.
fn process_ns() -> u64 {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    START.get_or_init(std::time::Instant::now).elapsed().as_nanos() as u64
}

impl std::fmt::Debug for Learner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mode = match &self.mode {
            Mode::Training(s) => s.describe(),
            Mode::Frozen => "frozen".to_string(),
        };
        f.debug_struct("Learner").field("params", self.model.params()).field("mode", &mode).finish()
    }
}

fn check_coder(model: &QHebbModel, coder: &InputCoder, k_in: usize) -> Result<(), ConfigError> {
    let p = model.params();
    if p.k_in != k_in || p.features != coder.features() {
        return Err(ConfigError::Mismatch { model_k_in: p.k_in, model_features: p.features, k_in, features: coder.features() });
    }
    Ok(())
}

impl Learner {
    /// A fresh (zero) model with the configured strategy.
    pub fn from_config(config: &LearnerConfig) -> Result<Self, ConfigError> {
        let model = QHebbModel::new(config.model)?;
        Self::with_model(model, config)
    }

    /// An existing (e.g. loaded) model with the configured strategy and coding.
    pub fn with_model(model: QHebbModel, config: &LearnerConfig) -> Result<Self, ConfigError> {
        let p = *model.params();
        let coder = InputCoder::new(p.k_in, p.features, &config.feature_range)?;
        check_coder(&model, &coder, config.model.k_in)?;
        let strategy = strategy::build(&config.strategy, p.tau, config.seed)?;
        config.decoder.validate()?;
        Ok(Self {
            model,
            coder,
            mode: Mode::Training(strategy),
            decoder: config.decoder,
            coded: Vec::with_capacity(p.features),
            predicted_ns: 0,
            clock: process_ns,
        })
    }

    /// A learner in test mode: the model drives, nothing is trained.
    pub fn frozen(model: QHebbModel, range: &FeatureRange) -> Result<Self, ConfigError> {
        let p = *model.params();
        let coder = InputCoder::new(p.k_in, p.features, range)?;
        Ok(Self { model, coder, mode: Mode::Frozen, decoder: Decoder::Strongest, coded: Vec::with_capacity(p.features), predicted_ns: 0, clock: process_ns })
    }

    /// Switches to test mode (keeps the model).
    pub fn freeze(&mut self) {
        self.mode = Mode::Frozen;
    }

    /// The label a frame with this person at the wheel is (or was) trained
    /// on, without stepping: what a re-acknowledged frame's control carries.
    pub fn label(&self, person: Option<Person>, autopilot: f32) -> f32 {
        match &self.mode {
            Mode::Frozen => autopilot,
            Mode::Training(s) => s.label(person, autopilot),
        }
    }

    pub fn is_frozen(&self) -> bool {
        matches!(self.mode, Mode::Frozen)
    }

    pub fn model(&self) -> &QHebbModel {
        &self.model
    }

    pub fn into_model(self) -> QHebbModel {
        self.model
    }

    /// The coded input of the last frame [`Learner::step`] accepted (what an
    /// update applied; the write-ahead log stores it).
    pub fn last_coded(&self) -> &[SparseChannels] {
        &self.coded
    }

    /// When the last frame's prediction was made, in ns on the learner's clock.
    pub fn predicted_ns(&self) -> u64 {
        self.predicted_ns
    }

    /// The clock of [`Learner::predicted_ns`].
    pub fn set_clock(&mut self, clock: fn() -> u64) {
        self.clock = clock;
    }

    /// Replays one logged decision through the strategy alone (its state --
    /// RNG, driver mode, counters -- advances as it did); `None` when frozen.
    pub fn replay_strategy(&mut self, autopilot: f32, prediction: Option<Decoded>) -> Option<Decision> {
        match &mut self.mode {
            Mode::Training(s) => Some(s.decide(autopilot, prediction)),
            Mode::Frozen => None,
        }
    }

    /// Replays one logged frame through the strategy ([`Strategy::replay`]);
    /// `None` when frozen.
    pub fn replay_logged(&mut self, label: f32, prediction: Option<Decoded>, logged: Decision) -> Option<Decision> {
        match &mut self.mode {
            Mode::Training(s) => Some(s.replay(label, prediction, logged)),
            Mode::Frozen => None,
        }
    }

    /// The model, for replaying logged updates (durability).
    pub(crate) fn model_mut(&mut self) -> &mut QHebbModel {
        &mut self.model
    }

    /// The strategy's counters (`None` when frozen).
    pub fn strategy_counters(&self) -> Option<StrategyCounters> {
        match &self.mode {
            Mode::Training(s) => Some(s.counters()),
            Mode::Frozen => None,
        }
    }

    /// One frame. A non-finite feature or auto-pilot steering is refused
    /// (counted as rejected; the matrix is untouched). When frozen the
    /// auto-pilot value is ignored.
    pub fn step(&mut self, features: &[f32], autopilot: f32) -> Result<FrameOutput, LearnError> {
        self.step_taught(features, autopilot, None).map(|(out, _)| out)
    }

    /// One frame with a person at the wheel (teach): the strategy picks the
    /// label from the person and the auto-pilot ([`Strategy::take_person`]).
    /// Returns the output and the label the frame was trained with.
    pub fn step_taught(&mut self, features: &[f32], autopilot: f32, person: Option<Person>) -> Result<(FrameOutput, f32), LearnError> {
        if let Err(e) = self.coder.encode_into(features, &mut self.coded) {
            self.model.count_rejected();
            return Err(e);
        }
        match &mut self.mode {
            Mode::Frozen => {
                self.model.count_seen();
                let p = self.model.predict_with(&self.coded, self.decoder);
                self.predicted_ns = (self.clock)();
                let out = FrameOutput {
                    applied: p.map_or(0.0, |d| d.value),
                    predicted: p.map(|d| d.value),
                    certainty: p.map_or(0.0, |d| d.certainty),
                    trained: false,
                    mode: DriverMode::Model,
                };
                Ok((out, autopilot))
            }
            Mode::Training(strategy) => {
                if !autopilot.is_finite() {
                    self.model.count_rejected();
                    return Err(LearnError::NonFiniteAutopilot(autopilot));
                }
                let label = strategy.take_person(person, autopilot);
                if !label.is_finite() {
                    self.model.count_rejected();
                    return Err(LearnError::NonFiniteAutopilot(label));
                }
                let autopilot = label;
                let mut decision: Option<Decision> = None;
                let (predicted_ns, clock) = (&mut self.predicted_ns, self.clock);
                let outcome = self.model.train_decided(&self.coded, autopilot, |p| {
                    *predicted_ns = clock();
                    let d = strategy.decide(autopilot, p);
                    decision = Some(d);
                    d.train
                })?;
                let d = decision.unwrap_or(Decision { applied: autopilot, train: false, mode: DriverMode::Autopilot });
                let out = FrameOutput {
                    applied: d.applied,
                    predicted: outcome.prediction.map(|p| p.value),
                    certainty: outcome.prediction.map_or(0.0, |p| p.certainty),
                    trained: outcome.trained,
                    mode: d.mode,
                };
                Ok((out, label))
            }
        }
    }
}
