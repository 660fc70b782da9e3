//! Recordings of what the pipeline sees (datasets.md): camera frames, GIST
//! features, the auto-pilot's steering and the vehicle state, in MCAP with
//! one schema per channel (Foxglove opens them). `record` drives the
//! auto-pilot through the pipeline with a record node ([`node`]) that
//! writes every n-th frame; `replay`
//! feeds a recording back through vision and learner; `tune` trains on it.

pub mod node;
pub mod record;
pub mod replay;

pub use recording::{
    concatenate, proto, read, reader, recording_path, schema, writer, Damage, RecordedFrame, Recording, RecordingMeta, RecordingWriter, RECORDING, SIM_HZ,
};

use std::path::PathBuf;

use qhebb::offline::Sample;

/// The offline training samples of a recording: features and the
/// auto-pilot's steering of each frame.
pub fn samples(rec: &Recording) -> Vec<Sample> {
    rec.frames.iter().map(|f| Sample { features: f.gist.clone(), steering: f.steering.autopilot }).collect()
}

/// Why a recording cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error(transparent)]
    Recording(#[from] recording::RecordingError),
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("starting the pipeline: {0}")]
    Start(#[from] runtime::StartError),
    #[error("driving: {0}")]
    Drive(#[from] runtime::SuperviseError),
    #[error("the model to score: {0}")]
    Model(#[source] qhebb::persist::PersistError),
    #[error("--hz {hz}: the pipeline runs at {SIM_HZ} Hz simulated; use a rate that divides it (20, 10, 5, 4, 2, 1)")]
    Rate { hz: f64 },
    #[error("no weather given")]
    NoWeather,
    #[error(transparent)]
    Weather(#[from] sim::render::UnknownWeather),
    #[error(transparent)]
    Town(#[from] sim::town::TownError),
    #[error("record-node did not finish {out} (its error is above)")]
    RecorderFailed { out: PathBuf },
    #[error("the learner configuration: {0}")]
    LearnerConfig(#[from] toml::ser::Error),
}
