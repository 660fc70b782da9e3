//! The `qhebb` library's integration tests, one binary (see Cargo.toml).
mod channel_props;
mod common;
mod equivalence;
mod model;
mod strategies;
