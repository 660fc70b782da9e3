//! Recordings of what the pipeline sees (datasets.md): camera frames, GIST
//! features, the auto-pilot's steering and the vehicle state, in MCAP with
//! one JSON schema per channel (Foxglove opens them). `record` drives the
//! auto-pilot through the pipeline and writes every n-th frame; `replay`
//! feeds a recording back through vision and learner; `tune` trains on it.

pub mod record;
pub mod replay;
pub mod tap;
pub mod teach_record;

pub use recording::{proto, read, reader, recording_path, schema, writer, Damage, RecordedFrame, Recording, RecordingMeta, RecordingWriter, RECORDING, SIM_HZ};

use std::path::PathBuf;

use qhebb::offline::Sample;

/// The offline training samples of a recording: features and the
/// auto-pilot's steering of each frame.
pub fn samples(rec: &Recording) -> Vec<Sample> {
    rec.frames.iter().map(|f| Sample { features: f.gist.clone(), steering: f.steering.autopilot }).collect()
}

/// A recorded frame from what a [`tap::Tap`] took of the run.
pub fn from_tap(index: u64, pass: u32, weather: &str, frame: tap::CameraFrameCopy, gist: Vec<f32>) -> RecordedFrame {
    RecordedFrame::new(index, pass, weather, frame.sim_time_ns, &frame.info, frame.pixels, gist)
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
    #[error("the recorder's subscriptions: {0}")]
    Tap(#[from] shm_schemas::TransportError),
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
    #[error("the recording's writer thread panicked")]
    WriterPanicked,
    #[error("the recording's writer stopped")]
    WriterStopped,
    #[error("the learner configuration: {0}")]
    LearnerConfig(#[from] toml::ser::Error),
}
