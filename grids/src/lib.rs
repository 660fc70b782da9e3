//! Grids of experiments above the lab: the thesis' comparison as a suite
//! of train-and-test runs with variations ([`suite`]), the offline tuning
//! of the model on recordings ([`tune`]), and Slurm arrays that run either
//! on a cluster ([`slurm`]). Each is resumable: what finished is not run
//! again (docs/experiments.md, docs/tuning.md, docs/cluster.md).

pub mod slurm;
pub mod suite;
pub mod tune;
