//! vision-proc: camera frame -> GIST descriptor -> channel-coded perception.
//!
//! The library holds the algorithms; the `vision-proc` binary is a thin CLI.

pub mod gist;
pub mod image_io;
