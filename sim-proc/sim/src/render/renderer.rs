//! The off-screen renderer: static scene uploaded once, one render pass per
//! frame (scene, then sky into the uncovered pixels), a copy into a reused
//! staging buffer, and a read-back into the caller's RGB buffer.

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Mutex};

use bytemuck::{Pod, Zeroable};
use nalgebra::Matrix4;
use wgpu::util::DeviceExt;

use super::camera::{Camera, CameraParams, VehiclePose};
use super::gpu;
use super::sky_cells;
use super::tiles::{visible, ShadingGroup, Tile, TiledIndices};
use super::weather::Weather;
use super::RenderError;
use crate::scene::{GroundRect, SceneMesh, Vertex};

/// UNORM, the shader encodes sRGB itself: llvmpipe's sRGB store is not the
/// same bits on every CPU (shader.wgsl, `encode_srgb`).
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Per-frame uniforms; layout mirrors `Frame` in shader.wgsl.
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
#[repr(C)]
struct FrameUniforms {
    view_proj: [[f32; 4]; 4],
    inv_view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    sun_dir: [f32; 4],
    sun_color: [f32; 4],
    ambient: [f32; 4],
    sky_zenith: [f32; 4],
    sky_horizon: [f32; 4],
    fog: [f32; 4],
    params: [f32; 4],
}

fn mat_cols(m: &Matrix4<f64>) -> [[f32; 4]; 4] {
    let mut out = [[0.0; 4]; 4];
    for (c, col) in out.iter_mut().enumerate() {
        for (r, v) in col.iter_mut().enumerate() {
            *v = m[(r, c)] as f32;
        }
    }
    out
}

fn v4(a: [f32; 3], w: f32) -> [f32; 4] {
    [a[0], a[1], a[2], w]
}

/// Fraction of a surface's own colour below which fog hides it: tiles
/// farther than that are not drawn (0.2 %, under half a grey level).
const FOG_CUT: f32 = 0.002;

/// Distance beyond which fog leaves less than [`FOG_CUT`]: nothing farther is drawn.
fn draw_distance(fog_density: f32) -> f32 {
    if fog_density > 0.0 {
        -FOG_CUT.ln() / fog_density
    } else {
        f32::INFINITY
    }
}

/// Columns and rows of the screen grid the sky is evaluated on (cells of
/// 20 x 19 pixels at 500x350); passed to the shader in the uniforms.
const SKY_GRID: [u32; 2] = [25, 18];

// Map states shared with the map_async callback.
const MAP_PENDING: u8 = 0;
const MAP_OK: u8 = 1;
const MAP_FAILED: u8 = 2;

/// The scene shader compiled per [`ShadingGroup`] and weather (override
/// constants in shader.wgsl), besides the `general` one that evaluates
/// every surface effect: each variant leaves out what its group's
/// materials do not use (windows, a noise octave) and, dry, the wet-surface
/// terms. Where they apply their pixels are the general shader's, byte for
/// byte (tested); on llvmpipe, which runs every instruction of a shader for
/// every pixel block, leaving dead terms out is what saves time.
struct ScenePipelines {
    general: wgpu::RenderPipeline,
    /// `[group][wet]`.
    variants: [[wgpu::RenderPipeline; 2]; 3],
}

/// Override constants of one specialised scene pipeline.
fn shading_constants(group: ShadingGroup, wet: bool) -> Vec<(&'static str, f64)> {
    let flag = |on: bool| if on { 1.0 } else { 0.0 };
    let (windows, hi, lo) = match group {
        ShadingGroup::Building => (true, false, false),
        ShadingGroup::FineNoise => (false, true, false),
        ShadingGroup::Full => (false, true, true),
    };
    vec![("WINDOWS", flag(windows)), ("WET", flag(wet)), ("NOISE_HI", flag(hi)), ("NOISE_LO", flag(lo))]
}

/// Renders the hood camera of one town into RGB frames.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    scene_pipelines: ScenePipelines,
    sky_pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    uniforms: wgpu::Buffer,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    tiles: Vec<Tile>,
    large: Tile,
    /// Whether tiles out of view are skipped (off only for comparisons).
    culling: bool,
    /// Ground the mesh covers (for skipping sky cells, see `sky_cells`).
    grounds: Vec<GroundRect>,
    /// Whether sky cells that only ground can show are skipped and the
    /// specialised scene shaders used (off only to prove they change no pixel).
    shortcuts: bool,
    /// Vertex range of this frame's sky cells.
    sky: std::ops::Range<u32>,
    /// This frame's draws per shading group (index ranges, nearest tile
    /// first); reused.
    draws: [Vec<std::ops::Range<u32>>; 3],
    /// Whether this frame's weather wets surfaces.
    wet: bool,
    /// Tile order of this frame (distance, tile); reused.
    order: Vec<(f32, u32)>,
    color_view: wgpu::TextureView,
    color: wgpu::Texture,
    depth_view: wgpu::TextureView,
    staging: wgpu::Buffer,
    padded_row: u32,
    width: u32,
    height: u32,
    camera: CameraParams,
    map_state: Arc<AtomicU8>,
    lost: Arc<Mutex<Option<String>>>,
}

impl Renderer {
    /// Opens a device (see [`gpu::open_device`]) and uploads the town's
    /// static geometry once.
    pub fn new(width: u32, height: u32, town: &crate::town::Town) -> Result<Self, RenderError> {
        Self::from_mesh(width, height, &crate::scene::build_town(town))
    }

    /// Opens a device and uploads an already built scene.
    pub fn from_mesh(width: u32, height: u32, mesh: &SceneMesh) -> Result<Self, RenderError> {
        if width == 0 || height == 0 {
            return Err(RenderError::BadSize { width, height });
        }
        if mesh.indices.is_empty() {
            return Err(RenderError::EmptyScene);
        }
        let (device, queue, info) = gpu::open_device()?;
        let max = device.limits().max_texture_dimension_2d;
        if width > max || height > max {
            return Err(RenderError::BadSize { width, height });
        }
        let lost = Arc::new(Mutex::new(None));
        {
            let lost = lost.clone();
            device.set_device_lost_callback(move |reason, msg| {
                if let Ok(mut l) = lost.lock() {
                    *l = Some(format!("{reason:?}: {msg}"));
                }
            });
        }
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);

        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("hood-camera"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame-uniforms"),
            size: std::mem::size_of::<FrameUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame"),
            layout: &bgl,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() }],
        });
        let layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some("hood-camera"), bind_group_layouts: &[Some(&bgl)], immediate_size: 0 });
        let vertex_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3, 3 => Uint32],
        };
        let target = [Some(wgpu::ColorTargetState { format: COLOR_FORMAT, blend: None, write_mask: wgpu::ColorWrites::ALL })];
        let pipeline = |label, vs, fs, buffers: &[Option<wgpu::VertexBufferLayout>], depth_write, compare, constants: &[(&str, f64)]| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState { module: &shader, entry_point: Some(vs), compilation_options: Default::default(), buffers },
                primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(depth_write),
                    depth_compare: Some(compare),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
                    targets: &target,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        // Reversed-Z: nearer is greater; the sky (depth 0) fills only what the
        // scene left at the cleared value 0.
        let scene = |label, constants| pipeline(label, "vs_scene", "fs_scene", &[Some(vertex_layout.clone())], true, wgpu::CompareFunction::Greater, constants);
        let constants = ShadingGroup::ALL.map(|g| [false, true].map(|wet| shading_constants(g, wet)));
        let scene_pipelines = ScenePipelines {
            general: scene("scene", &[]),
            variants: std::array::from_fn(|g| std::array::from_fn(|w| scene("scene-variant", &constants[g][w]))),
        };
        let sky_pipeline = pipeline("sky", "vs_sky", "fs_sky", &[], false, wgpu::CompareFunction::GreaterEqual, &[]);

        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene-vertices"),
            contents: bytemuck::cast_slice(&mesh.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let tiled = TiledIndices::build(mesh);
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene-indices"),
            contents: bytemuck::cast_slice(&tiled.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        let size = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
        let texture = |label, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = texture("color", COLOR_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
        let depth = texture("depth", DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
        let color_view = color.create_view(&Default::default());
        let depth_view = depth.create_view(&Default::default());
        // Rows of a texture copy must be 256-byte aligned.
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded_row = (width * 4).div_ceil(align) * align;
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: padded_row as u64 * height as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Validation(e.to_string()));
        }
        Ok(Self {
            device,
            queue,
            info,
            scene_pipelines,
            sky_pipeline,
            bind_group,
            uniforms,
            vertices,
            indices,
            culling: true,
            grounds: mesh.grounds.clone(),
            shortcuts: true,
            sky: 0..SKY_GRID[0] * SKY_GRID[1] * 6,
            draws: std::array::from_fn(|_| Vec::with_capacity(tiled.tiles.len() + 1)),
            wet: false,
            order: Vec::with_capacity(tiled.tiles.len()),
            tiles: tiled.tiles,
            large: tiled.large,
            color_view,
            color,
            depth_view,
            staging,
            padded_row,
            width,
            height,
            camera: CameraParams::default(),
            map_state: Arc::new(AtomicU8::new(MAP_PENDING)),
            lost,
        })
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// Bytes of one RGB frame.
    pub fn frame_len(&self) -> usize {
        self.width as usize * self.height as usize * 3
    }

    /// Adapter in use (name, backend, driver), for logs and reports.
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    pub fn camera_params(&self) -> &CameraParams {
        &self.camera
    }

    pub fn set_camera_params(&mut self, params: CameraParams) {
        self.camera = params;
    }

    /// The camera a frame at `pose` is rendered with (for projecting points).
    pub fn camera(&self, pose: &VehiclePose) -> Camera {
        Camera::hood(pose, &self.camera, self.width, self.height)
    }

    /// Renders the hood camera at `pose` under `weather` into `out`
    /// (`width * height * 3` bytes, RGB, rows from the top).
    pub fn render(&mut self, pose: &VehiclePose, weather: Weather, out: &mut [u8]) -> Result<(), RenderError> {
        self.check_out(out)?;
        let cam = self.camera(pose);
        let vp = cam.view_proj();
        let inv = vp.try_inverse().ok_or(RenderError::BadCamera)?;
        let w = weather.params();
        let u = FrameUniforms {
            view_proj: mat_cols(&vp),
            inv_view_proj: mat_cols(&inv),
            eye: [cam.eye.x as f32, cam.eye.y as f32, cam.eye.z as f32, 1.0],
            sun_dir: v4(w.sun_dir, 0.0),
            sun_color: v4(w.sun_color, 0.0),
            ambient: v4(w.ambient, 0.0),
            sky_zenith: v4(w.sky_zenith, 0.0),
            sky_horizon: v4(w.sky_horizon, 0.0),
            fog: v4(w.fog_color, w.fog_density),
            params: [w.wetness, w.clouds, SKY_GRID[0] as f32, SKY_GRID[1] as f32],
        };
        self.queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&u));
        let max_dist = draw_distance(w.fog_density);
        self.cull(&vp.cast::<f32>(), u.eye, max_dist);
        self.wet = w.wetness > 0.0;
        let skipped = if self.shortcuts { sky_cells::covered_rows(&inv, &cam.eye, &self.grounds, f64::from(max_dist), SKY_GRID[1]) } else { 0 };
        self.sky = skipped * SKY_GRID[0] * 6..SKY_GRID[0] * SKY_GRID[1] * 6;
        self.draw(true);
        self.read_back(out)
    }

    /// Clears the frame and reads it back without drawing anything: the
    /// fixed cost of a frame, the baseline of the benchmark.
    pub fn clear_only(&mut self, out: &mut [u8]) -> Result<(), RenderError> {
        self.check_out(out)?;
        self.draw(false);
        self.read_back(out)
    }

    /// Turns tile culling off (every tile drawn, nearest first) or on; for
    /// measuring what culling saves.
    pub fn set_culling(&mut self, on: bool) {
        self.culling = on;
    }

    /// Turns off (`false`) or on (the default) the shortcuts that must not
    /// change a pixel: skipping sky cells below the horizon, and scene shaders
    /// specialised per shading group and for dry weather. Off,
    /// every triangle uses the general shader and the whole sky grid is drawn;
    /// for the tests and the benchmark.
    pub fn set_shortcuts(&mut self, on: bool) {
        self.shortcuts = on;
    }

    /// Triangles submitted by the last [`Renderer::render`] and the scene's
    /// total (the rest was culled).
    pub fn last_triangles(&self) -> (u32, u32) {
        let total = self.tiles.iter().map(Tile::count).sum::<u32>() + self.large.count();
        let drawn = self.draws.iter().flatten().map(|d| d.len() as u32).sum::<u32>();
        (drawn / 3, total / 3)
    }

    /// This frame's draws: the tiles in view, nearest first (the depth test
    /// then rejects what they hide), then the large triangles. Tiles so far
    /// that fog leaves less than [`FOG_CUT`] of their colour are dropped.
    fn cull(&mut self, view_proj: &nalgebra::Matrix4<f32>, eye: [f32; 4], max_dist: f32) {
        let eye = [eye[0], eye[1], eye[2]];
        self.order.clear();
        for (k, t) in self.tiles.iter().enumerate() {
            if !self.culling || visible(t, view_proj, eye, max_dist) {
                let c = [(t.min[0] + t.max[0]) * 0.5 - eye[0], (t.min[1] + t.max[1]) * 0.5 - eye[1]];
                self.order.push((c[0] * c[0] + c[1] * c[1], k as u32));
            }
        }
        self.order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        self.draws.iter_mut().for_each(Vec::clear);
        for t in self.order.iter().map(|&(_, k)| &self.tiles[k as usize]).chain(std::iter::once(&self.large)) {
            for (list, g) in self.draws.iter_mut().zip(ShadingGroup::ALL) {
                let range = t.group(g);
                if !range.is_empty() {
                    list.push(range);
                }
            }
        }
    }

    fn check_out(&self, out: &[u8]) -> Result<(), RenderError> {
        if out.len() != self.frame_len() {
            return Err(RenderError::BufferSize { expected: self.frame_len(), got: out.len() });
        }
        if let Some(msg) = self.lost.lock().ok().and_then(|l| l.clone()) {
            return Err(RenderError::DeviceLost(msg));
        }
        Ok(())
    }

    fn draw(&mut self, scene: bool) {
        let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("hood-camera"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if scene {
                pass.set_bind_group(0, &self.bind_group, &[]);
                pass.set_vertex_buffer(0, self.vertices.slice(..));
                pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
                // Buildings first: they hide much of what is behind them.
                let p = &self.scene_pipelines;
                for (g, draws) in self.draws.iter().enumerate() {
                    pass.set_pipeline(if self.shortcuts { &p.variants[g][usize::from(self.wet)] } else { &p.general });
                    for d in draws {
                        pass.draw_indexed(d.clone(), 0, 0..1);
                    }
                }
                pass.set_pipeline(&self.sky_pipeline);
                pass.draw(self.sky.clone(), 0..1);
            }
        }
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo { texture: &self.color, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.staging,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(self.padded_row), rows_per_image: Some(self.height) },
            },
            wgpu::Extent3d { width: self.width, height: self.height, depth_or_array_layers: 1 },
        );
        self.queue.submit([enc.finish()]);
    }

    fn read_back(&mut self, out: &mut [u8]) -> Result<(), RenderError> {
        self.map_state.store(MAP_PENDING, Ordering::Release);
        let state = self.map_state.clone();
        let slice = self.staging.slice(..);
        slice.map_async(wgpu::MapMode::Read, move |r| {
            state.store(if r.is_ok() { MAP_OK } else { MAP_FAILED }, Ordering::Release);
        });
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| RenderError::DeviceLost(e.to_string()))?;
        match self.map_state.load(Ordering::Acquire) {
            MAP_OK => {}
            MAP_FAILED => return Err(RenderError::Map("map_async failed".into())),
            _ => return Err(RenderError::Map("read-back did not complete".into())),
        }
        {
            let data = slice.get_mapped_range().map_err(|e| RenderError::Map(e.to_string()))?;
            let row_px = self.width as usize;
            for (src, dst) in data.chunks_exact(self.padded_row as usize).zip(out.chunks_exact_mut(row_px * 3)) {
                for (s, d) in src[..row_px * 4].chunks_exact(4).zip(dst.chunks_exact_mut(3)) {
                    d.copy_from_slice(&s[..3]);
                }
            }
        }
        self.staging.unmap();
        Ok(())
    }
}
