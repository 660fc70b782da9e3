//! Perception for the learner: the exact GIST descriptor of a camera frame
//! (docs/vision.md). An algorithm library: no IPC and no command line; the
//! `vision-proc` binary puts it on the pipeline's bus.

pub mod feature_stats;
pub mod gist;
pub mod image_io;
pub mod testimage;
