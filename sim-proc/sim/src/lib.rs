//! The simulated world: procedural towns, rapier car physics, the PID
//! auto-pilot and the wgpu hood camera. An algorithm library: no IPC and no
//! command line; the `sim-proc` binary puts it on the pipeline's bus.
/// Auto-pilot drives over segments (physics only).
pub mod drive;
/// Planar polylines: routes (f32) and meshes (f64).
pub mod geometry;
/// Bird's-eye town maps.
pub mod map;
/// Canvas, thick lines and a 5x7 font for bird's-eye maps and report plots
/// (the map and the lab's plots both draw with it).
pub mod raster;
pub mod render;
pub mod scene;
pub mod text;
pub mod town;
/// The structured search of the auto-pilot's controller on training towns.
pub mod tuning;
/// The per-frame simulation API (physics, auto-pilot, events).
pub mod world;
