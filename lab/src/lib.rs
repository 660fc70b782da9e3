//! The lab above the runtime: the thesis' experiments and their metrics,
//! reports and figures, recording and replay drives, soak, latency-profile
//! and teach drivers (docs/experiments.md). Grids of experiments (the
//! suite, offline tuning, Slurm arrays) are the `grids` crate above it.
//!
//! It drives the pipeline through the `runtime` crate and uses the process
//! libraries (`sim`, `vision`, `qhebb`) in-process for what is not a run:
//! maps, figures, offline training.

pub mod dataset;
pub mod experiment;
pub mod feature_range;
pub mod folder_lock;
pub mod metrics;
pub mod out_dir;
mod output;
pub mod plot;
pub mod procfs;
pub mod profile;
pub mod progress;
pub mod provenance;
pub mod soak;
pub mod soak_report;
pub mod teach;
