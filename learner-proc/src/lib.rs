//! learner-proc: the qHebb steering model (linkage matrix, prediction,
//! update, persistence), the exploration strategies that decide each frame
//! what the car does and whether the model learns, and offline training.

pub mod dense_reference;
/// Write-ahead log and checkpoints: a killed learner loses no acknowledged update.
pub mod durability;
pub mod error;
pub mod input;
pub mod learner;
pub mod model;
/// The IPC node (`learner-proc serve`) of the supervised pipeline.
pub mod node;
pub mod offline;
pub mod params;
pub mod persist;
mod power;
pub mod strategy;

pub use error::LearnError;
pub use input::{FeatureRange, InputCoder};
pub use learner::{FrameOutput, Learner, LearnerConfig};
pub use model::{MatrixStats, ModelCounters, QHebbModel, TrainOutcome};
pub use params::{ModelParams, ParamError, PredictionRule};
pub use persist::PersistError;
pub use strategy::{build as build_strategy, Decision, DriverMode, Strategy, StrategyConfig, StrategyCounters};
pub use vision_proc::channel::{ChannelCoder, Decoded, SparseChannels};
