//! The `sim` library's integration tests, one binary (see Cargo.toml).
mod autopilot;
mod render;
mod render_town;
mod towns;
