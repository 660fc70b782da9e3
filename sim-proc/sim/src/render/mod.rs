//! The hood camera: off-screen wgpu rendering of a town into RGB frames.
//!
//! See docs/rendering.md for the backend choice, camera parameters, weather
//! presets and measured times.

mod camera;
mod gpu;
mod renderer;
mod sky_cells;
pub mod tiles;
mod weather;

pub use camera::{Camera, CameraParams, VehiclePose};
pub use gpu::{BACKEND_ENV, INSTALL_HINT};
pub use renderer::Renderer;
pub use weather::{UnknownWeather, Weather, WeatherParams};

/// Default frame size, as in the thesis (section 3.4).
pub const FRAME_WIDTH: u32 = 500;
pub const FRAME_HEIGHT: u32 = 350;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("no usable graphics adapter ({tried}); {hint}", hint = INSTALL_HINT)]
    NoAdapter { tried: String },
    #[error("unknown {env} `{0}`; valid: auto, vulkan, gl", env = BACKEND_ENV)]
    BadBackend(String),
    #[error("bad frame size {width}x{height}")]
    BadSize { width: u32, height: u32 },
    #[error("scene has no triangles")]
    EmptyScene,
    #[error("output buffer is {got} bytes, a frame needs {expected} (width * height * 3)")]
    BufferSize { expected: usize, got: usize },
    #[error("camera matrix is singular")]
    BadCamera,
    #[error("graphics device lost: {0}")]
    DeviceLost(String),
    #[error("frame read-back failed: {0}")]
    Map(String),
    #[error("GPU validation error: {0}")]
    Validation(String),
}
