//! The qHebb steering model (channel coding, linkage matrix, prediction,
//! update, persistence), the exploration strategies that decide each frame
//! what the car does and whether the model learns, and offline training.
//! An algorithm library: no IPC and no command line; the `learner-proc`
//! binary puts it on the pipeline's bus.

/// Channel coding of the features and the steering (docs/learning-impl.md).
pub mod channel;
#[cfg(feature = "baselines")]
pub mod dense_reference;
/// Write-ahead log and checkpoints: a killed learner loses no acknowledged update.
pub mod durability;
pub mod error;
/// The matrix as `.npy` and its coding as JSON, for Python.
pub mod export;
pub mod input;
pub mod learner;
pub mod model;
pub mod offline;
pub mod params;
pub mod persist;
mod power;
pub mod strategy;

pub use channel::{ChannelCoder, Decoded, SparseChannels};
pub use error::LearnError;
pub use input::{FeatureRange, InputCoder};
pub use learner::{FrameOutput, Learner, LearnerConfig};
pub use model::{MatrixStats, ModelCounters, QHebbModel, TrainOutcome};
pub use params::{ModelParams, ParamError, PredictionRule};
pub use persist::PersistError;
pub use strategy::{build as build_strategy, Decision, DriverMode, Strategy, StrategyConfig, StrategyCounters};
