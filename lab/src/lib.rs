//! The lab above the runtime: the thesis' experiments and their metrics,
//! reports and figures, recorded datasets and offline tuning, soak and
//! latency-profile drivers, and cluster grids (docs/experiments.md).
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
pub mod slurm;
pub mod soak;
pub mod soak_report;
pub mod teach;
pub mod tune;
