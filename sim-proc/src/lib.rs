//! sim-proc
pub mod render;
pub mod scene;
