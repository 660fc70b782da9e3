//! Adapter selection. Headless machines have no GPU: Mesa's software
//! rasterisers serve instead (lavapipe for Vulkan, llvmpipe through EGL for
//! GL). Backends are tried in a fixed order so the choice is reproducible.

use super::RenderError;

/// Environment variable to force one backend: `vulkan`, `gl` (or `auto`).
pub const BACKEND_ENV: &str = "SIM_PROC_WGPU_BACKEND";

/// What to install when nothing is found.
pub const INSTALL_HINT: &str = "install Mesa's software drivers: `apt-get install -y libegl1 libgl1-mesa-dri` (GL via EGL/llvmpipe) \
or `apt-get install -y mesa-vulkan-drivers libvulkan1` (Vulkan via lavapipe)";

/// The backends to try, in order, honouring [`BACKEND_ENV`].
pub fn backend_order() -> Result<Vec<wgpu::Backends>, RenderError> {
    let choice = std::env::var(BACKEND_ENV).unwrap_or_default();
    match choice.trim().to_ascii_lowercase().as_str() {
        "" | "auto" => Ok(vec![wgpu::Backends::VULKAN, wgpu::Backends::GL]),
        "vulkan" | "vk" => Ok(vec![wgpu::Backends::VULKAN]),
        "gl" | "gles" | "opengl" => Ok(vec![wgpu::Backends::GL]),
        other => Err(RenderError::BadBackend(other.to_string())),
    }
}

/// A device and queue on the first backend that offers an adapter.
pub fn open_device() -> Result<(wgpu::Device, wgpu::Queue, wgpu::AdapterInfo), RenderError> {
    let mut tried = Vec::new();
    for backends in backend_order()? {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        desc.flags = wgpu::InstanceFlags::empty().with_env();
        let instance = wgpu::Instance::new(desc);
        let opts = wgpu::RequestAdapterOptions { power_preference: wgpu::PowerPreference::HighPerformance, ..Default::default() };
        let adapter = match pollster::block_on(instance.request_adapter(&opts)) {
            Ok(a) => a,
            Err(e) => {
                tracing::debug!(?backends, error = %e, "no adapter");
                tried.push(format!("{backends:?}: {e}"));
                continue;
            }
        };
        let info = adapter.get_info();
        let desc = wgpu::DeviceDescriptor {
            label: Some("hood-camera"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_webgl2_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        };
        match pollster::block_on(adapter.request_device(&desc)) {
            Ok((device, queue)) => {
                tracing::info!(name = %info.name, backend = ?info.backend, driver = %info.driver, "render adapter");
                return Ok((device, queue, info));
            }
            Err(e) => tried.push(format!("{backends:?} ({}): {e}", info.name)),
        }
    }
    Err(RenderError::NoAdapter { tried: tried.join("; ") })
}
