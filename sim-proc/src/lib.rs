//! sim-proc
pub mod render;
pub mod scene;
pub mod town;
/// Canvas, thick lines and a 5x7 font for bird's-eye maps and report plots
/// (the map and the supervisor's plots both draw with it).
pub mod raster;
/// The per-frame simulation API (physics, auto-pilot, events).
pub mod world;
/// Bird's-eye town maps.
pub mod map;
/// Auto-pilot drives over segments (physics only).
pub mod drive;
/// Command-line subcommands (thin wrappers over the library).
pub mod cli;
/// The IPC node (`sim-proc serve`) of the supervised pipeline.
pub mod node;
