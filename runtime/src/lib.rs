//! The 20 Hz runtime: starts a run's child processes, drives frames through
//! the iceoryx2 pipeline under hard deadlines, restarts dead or stopped
//! stages, sweeps what a run leaves behind and accounts for every frame's
//! latency (docs/runtime.md).
//!
//! It links the bus and nothing of the lab: no rendering, physics, linear
//! algebra or recording formats. The `supervisor` binary and the lab's
//! experiments, soaks and profiles drive it through [`Pipeline`].

pub mod children;
pub mod cleanup;
pub mod config;
pub mod error;
pub mod latency;
pub mod pipeline;
pub mod recorder;
pub mod report;
pub mod restart;
pub mod viewer;

pub use config::{Mode, RunSpec};
pub use error::{RuntimeError, SaveError, SpawnError, StartError, SuperviseError};
pub use pipeline::{Flow, FrameRecord, Outcome, PidBoard, Pipeline};
pub use recorder::RecorderSpec;
pub use report::RunReport;
pub use restart::RestartPolicy;
pub use viewer::ViewerSpec;
