// Hood-camera shading: sun + sky light, procedural surface detail, wet-road
// sky reflections, exponential fog. All colours are linear until `finish`
// encodes them to sRGB for the UNORM colour target.
//
// llvmpipe runs fragment shaders as SIMD over pixel blocks and executes
// every branch a block's pixels could take, so the fragment shaders are
// branch-free: the vertex shader turns the material into flat detail
// coefficients, each fragment evaluates two noise octaves for any material,
// and the sky is evaluated per vertex of a coarse screen grid.

struct Frame {
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    sun_dir: vec4<f32>,
    sun_color: vec4<f32>,
    ambient: vec4<f32>,
    sky_zenith: vec4<f32>,
    sky_horizon: vec4<f32>,
    fog: vec4<f32>,     // rgb, density per metre
    params: vec4<f32>,  // wetness, clouds, sky grid columns, sky grid rows
};

@group(0) @binding(0) var<uniform> frame: Frame;

// Pipeline constants: which optional surface effects this pipeline
// evaluates. Besides the general form (all on), the renderer compiles
// fs_scene per shading group of materials (`tiles::ShadingGroup`: windows
// and no noise for buildings, the fine noise octave only for markings,
// concrete and foliage, both octaves for the rest) and weather (no wet terms
// when dry). A term left out is one whose coefficient is 0 for those
// triangles, so the pixels are the same (tested) and llvmpipe skips the work.
override WINDOWS: bool = true;
override WET: bool = true;
override NOISE_HI: bool = true;
override NOISE_LO: bool = true;

const GRASS: u32 = 0u;
const ASPHALT: u32 = 1u;
const MARKING: u32 = 2u;
const CONCRETE: u32 = 3u;
const BUILDING: u32 = 4u;
const FOLIAGE: u32 = 5u;
const FIELD: u32 = 7u;

fn hash(p: vec2<i32>) -> f32 {
    var h = bitcast<u32>(p.x) * 374761393u + bitcast<u32>(p.y) * 668265263u;
    h = (h ^ (h >> 13u)) * 1274126177u;
    h = h ^ (h >> 16u);
    return f32(h & 0xffffu) / 65535.0;
}

fn noise(p: vec2<f32>) -> f32 {
    let i = vec2<i32>(floor(p));
    let f = fract(p);
    let u = f * f * (3.0 - 2.0 * f);
    let a = hash(i);
    let b = hash(i + vec2<i32>(1, 0));
    let c = hash(i + vec2<i32>(0, 1));
    let d = hash(i + vec2<i32>(1, 1));
    return mix(mix(a, b, u.x), mix(c, d, u.x), u.y);
}

struct VsIn {
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
    @location(3) material: u32,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
    // Detail coefficients (see `detail`), constant per material.
    @location(3) @interpolate(flat) d0: vec4<f32>,
    @location(4) @interpolate(flat) d1: vec4<f32>,
    @location(5) @interpolate(flat) d2: vec4<f32>,
};

struct Detail {
    // hi-octave scale, lo-octave scale, factor = k0 + k_hi n_hi + ...
    d0: vec4<f32>,  // hi scale, lo scale, k0, k_hi
    d1: vec4<f32>,  // k_lo, k_hilo (n_hi * n_lo), wet darkening, furrows
    d2: vec4<f32>,  // wet reflection, wet reflection in puddles, slabs, windows
};

// Per-material surface detail: brightness factor
// `k0 + k_hi n_hi + k_lo n_lo + k_hilo n_hi n_lo` of two noise octaves,
// darkening and sky reflection when wet, and pattern switches.
fn detail(m: u32) -> Detail {
    var d: Detail;
    d.d0 = vec4<f32>(1.0, 1.0, 1.0, 0.0);
    d.d1 = vec4<f32>(0.0);
    d.d2 = vec4<f32>(0.0);
    switch m {
        case ASPHALT: {
            d.d0 = vec4<f32>(6.0, 0.15, 0.8, 0.225);
            d.d1 = vec4<f32>(0.225, 0.0, 0.5, 0.0);
            d.d2 = vec4<f32>(0.35, 0.65, 0.0, 0.0);
        }
        case MARKING: {
            d.d0 = vec4<f32>(3.0, 1.0, 0.92, 0.08);
            d.d2 = vec4<f32>(0.25, 0.0, 0.0, 0.0);
        }
        case CONCRETE: {
            d.d0 = vec4<f32>(4.0, 1.0, 0.9, 0.2);
            d.d1 = vec4<f32>(0.0, 0.0, 0.3, 0.0);
            d.d2 = vec4<f32>(0.15, 0.0, 1.0, 0.0);
        }
        case GRASS: {
            d.d0 = vec4<f32>(3.0, 0.2, 0.75, 0.0);
            d.d1 = vec4<f32>(0.4, 0.1, 0.0, 0.0);
        }
        case FIELD: {
            d.d0 = vec4<f32>(1.0, 0.1, 0.85, 0.0);
            d.d1 = vec4<f32>(0.15, 0.0, 0.0, 0.25);
        }
        case FOLIAGE: {
            d.d0 = vec4<f32>(1.5, 1.0, 0.7, 0.6);
        }
        case BUILDING: {
            d.d2 = vec4<f32>(0.0, 0.0, 0.0, 1.0);
        }
        default: {}
    }
    return d;
}

@vertex
fn vs_scene(v: VsIn) -> VsOut {
    var o: VsOut;
    o.clip = frame.view_proj * vec4<f32>(v.pos, 1.0);
    o.world = v.pos;
    o.normal = v.normal;
    o.color = v.color;
    let d = detail(v.material);
    o.d0 = d.d0;
    o.d1 = d.d1;
    o.d2 = d.d2;
    return o;
}

// Linear to sRGB with square roots, products and sums only, which every
// x86-64 CPU computes to the same bits. llvmpipe's own sRGB store uses an
// approximate reciprocal square root (`rsqrtps`) whose bits differ between
// CPU vendors, so an sRGB target made the frames, and so every learning
// result, depend on the CPU (docs/rendering.md). Within 0.4 of a level of
// the exact curve: a fit in c^(1/2), c^(1/4), c^(1/8), and the linear
// segment below 0.0031308.
fn encode_srgb(c: vec3<f32>) -> vec3<f32> {
    let s1 = sqrt(c);
    let s2 = sqrt(s1);
    let s3 = sqrt(s2);
    let fit = 0.585122381 * s1 + 0.783140355 * s2 - 0.368262736 * s3;
    return select(fit, 12.92 * c, c <= vec3<f32>(0.0031308));
}

fn clamp_linear(c: vec3<f32>) -> vec3<f32> {
    return clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
}

// The pixel as stored: clamped, sRGB-encoded (the UNORM store saturates
// the fit's rounding above 1).
fn finish(c: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(encode_srgb(clamp_linear(c)), 1.0);
}

// Sky gradient and haze without clouds or sun: what wet surfaces mirror.
fn sky_gradient(dir: vec3<f32>) -> vec3<f32> {
    let t = clamp(dir.z, 0.0, 1.0);
    let c = mix(frame.sky_horizon.rgb, frame.sky_zenith.rgb, sqrt(t));
    let haze = clamp(frame.fog.w * 25.0, 0.0, 1.0);
    return mix(c, frame.fog.rgb, haze * (1.0 - 0.6 * t));
}

@fragment
fn fs_scene(i: VsOut) -> @location(0) vec4<f32> {
    let to_eye = frame.eye.xyz - i.world;
    let dist = length(to_eye);
    let v = to_eye / dist;
    var n = normalize(i.normal);
    n = select(n, -n, dot(n, v) < 0.0);
    let wet = frame.params.x;
    // Height shifts the noise so walls and crowns vary vertically too.
    let q = i.world.xy + vec2<f32>(i.world.z, -i.world.z);
    var n_hi = 0.0;
    if (NOISE_HI) {
        n_hi = noise(q * i.d0.x);
    }
    var n_lo = 0.0;
    if (NOISE_LO) {
        n_lo = noise(q * i.d0.y + vec2<f32>(17.0, 3.0));
    }
    var k = i.d0.z + i.d0.w * n_hi + i.d1.x * n_lo + i.d1.y * n_hi * n_lo;
    // Field furrows (a triangle wave across the rows).
    k += i.d1.w * (abs(fract((q.x + q.y) * 0.4) - 0.5) - 0.25);
    // Concrete slab joints every 2 m.
    let joint = fract(q * 0.5) < vec2<f32>(0.03);
    k *= 1.0 - 0.1 * i.d2.z * f32(joint.x || joint.y);
    var base = i.color * k;
    var reflect_k = 0.0;
    if (WET) {
        base = base * (1.0 - i.d1.z * wet);
        let puddle = smoothstep(0.35, 0.7, n_lo);
        reflect_k = wet * (i.d2.x + i.d2.y * puddle);
    }
    if (WINDOWS) {
        // Windows on building walls: a 3 m x 3.2 m grid above the ground floor.
        let fu = fract(dot(i.world.xy, vec2<f32>(-n.y, n.x)) / 3.0);
        let fv = fract(i.world.z / 3.2);
        let window = i.d2.w > 0.5 && abs(n.z) < 0.5 && i.world.z > 1.0 && fu > 0.2 && fu < 0.75 && fv > 0.3 && fv < 0.8;
        base = select(base, vec3<f32>(0.07, 0.09, 0.12), window);
        reflect_k = select(reflect_k, 0.3, window);
    }
    let sun = max(dot(n, frame.sun_dir.xyz), 0.0);
    let sky_light = frame.ambient.rgb * (0.75 + 0.25 * n.z);
    var c = base * (sky_light + frame.sun_color.rgb * sun);
    if (WET || WINDOWS) {
        let r = reflect(-v, n);
        let m = 1.0 - max(dot(n, v), 0.0);
        let m2 = m * m;
        let fresnel = 0.04 + 0.96 * m2 * m2 * m;
        c = mix(c, sky_gradient(r), clamp(reflect_k * (0.15 + fresnel), 0.0, 1.0));
    }
    let fog = 1.0 - exp(-dist * frame.fog.w);
    c = mix(c, frame.fog.rgb, fog);
    return finish(c);
}

fn sky(dir: vec3<f32>) -> vec3<f32> {
    let t = clamp(dir.z, 0.0, 1.0);
    var c = mix(frame.sky_horizon.rgb, frame.sky_zenith.rgb, sqrt(t));
    let clouds = frame.params.y;
    if (dir.z > 0.01) {
        let uv = dir.xy / dir.z * 2.0;
        let n = noise(uv) * 0.6 + noise(uv * 2.7) * 0.4;
        let cover = smoothstep(1.0 - clouds, 1.0 - clouds + 0.35, n);
        let cloud_col = mix(frame.sky_horizon.rgb, vec3<f32>(0.92, 0.92, 0.94), 0.5) * (0.7 + 0.3 * frame.sun_color.r);
        c = mix(c, cloud_col, cover * smoothstep(0.01, 0.15, dir.z));
    }
    let s = max(dot(dir, frame.sun_dir.xyz), 0.0);
    c += frame.sun_color.rgb * (pow(s, 800.0) * 3.0 + pow(s, 12.0) * 0.25) * (1.0 - 0.8 * clouds);
    let haze = clamp(frame.fog.w * 25.0, 0.0, 1.0);
    return mix(c, frame.fog.rgb, haze * (1.0 - 0.6 * t));
}

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

// The sky as a grid of `params.z x params.w` screen cells at depth 0 (the
// cleared far value of the reversed-Z buffer): drawn after the scene, it
// only fills uncovered pixels. Its colour is computed per grid vertex and
// interpolated (gradient, glow and clouds are smooth at that scale).
@vertex
fn vs_sky(@builtin(vertex_index) k: u32) -> SkyOut {
    let nx = u32(frame.params.z);
    let cell = k / 6u;
    // Two triangles per cell: corners (0,0) (1,0) (1,1), (0,0) (1,1) (0,1).
    let corner = array<vec2<u32>, 6>(vec2<u32>(0u, 0u), vec2<u32>(1u, 0u), vec2<u32>(1u, 1u), vec2<u32>(0u, 0u), vec2<u32>(1u, 1u), vec2<u32>(0u, 1u));
    let g = vec2<u32>(cell % nx, cell / nx) + corner[k % 6u];
    let xy = vec2<f32>(g) / frame.params.zw * 2.0 - 1.0;
    let h = frame.inv_view_proj * vec4<f32>(xy, 0.5, 1.0);
    let dir = normalize(h.xyz / h.w - frame.eye.xyz);
    var o: SkyOut;
    o.clip = vec4<f32>(xy, 0.0, 1.0);
    // Linear per vertex, encoded per pixel (as the scene).
    o.color = vec4<f32>(clamp_linear(sky(dir)), 1.0);
    return o;
}

@fragment
fn fs_sky(i: SkyOut) -> @location(0) vec4<f32> {
    return finish(i.color.rgb);
}
