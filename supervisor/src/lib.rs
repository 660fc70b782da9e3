//! The supervisor: launches and watches the pipeline's processes, enforces
//! the 20 Hz deadlines, runs experiments and computes the thesis' metrics.
//!
//! The runtime (runtime.md) is a library: [`Pipeline`] starts a run's
//! children and drives frames; the binary is a thin CLI over it.

pub mod children;
pub mod cleanup;
pub mod config;
pub mod dataset;
pub mod error;
pub mod experiment;
pub mod feature_range;
pub mod folder_lock;
pub mod latency;
pub mod metrics;
mod output;
pub mod pipeline;
pub mod plot;
pub mod procfs;
pub mod progress;
pub mod profile;
pub mod report;
pub mod restart;
pub mod slurm;
pub mod tune;
pub mod soak;

pub use config::{Mode, RunSpec};
pub use error::RuntimeError;
pub use pipeline::{Flow, FrameRecord, Outcome, PidBoard, Pipeline};
pub use report::RunReport;
pub use restart::RestartPolicy;
