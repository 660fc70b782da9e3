//! Perception for the learner: the exact GIST descriptor of a camera frame
//! (docs/vision.md) and the channel coding of its features (docs/learning-impl.md).
//!
//! The library holds the algorithms; the `vision-proc` binary is a thin CLI.

pub mod channel;
pub mod feature_stats;
pub mod gist;
pub mod image_io;
pub mod testimage;
/// The IPC node (`vision-proc serve`) of the supervised pipeline.
pub mod node;
