//! The supervisor: launches and watches the pipeline's processes, enforces
//! the 20 Hz deadlines, runs experiments and computes the thesis' metrics.

pub mod metrics;
