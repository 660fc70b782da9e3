// Hood-camera shading: sun + sky light, procedural surface detail, wet-road
// sky reflections, exponential fog. All colours are linear until the final
// gamma step.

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
    params: vec4<f32>,  // wetness, clouds, -, -
};

@group(0) @binding(0) var<uniform> frame: Frame;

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
    @location(3) @interpolate(flat) material: u32,
};

@vertex
fn vs_scene(v: VsIn) -> VsOut {
    var o: VsOut;
    o.clip = frame.view_proj * vec4<f32>(v.pos, 1.0);
    o.world = v.pos;
    o.normal = v.normal;
    o.color = v.color;
    o.material = v.material;
    return o;
}

fn finish(c: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(pow(clamp(c, vec3<f32>(0.0), vec3<f32>(1.0)), vec3<f32>(1.0 / 2.2)), 1.0);
}

@fragment
fn fs_scene(i: VsOut) -> @location(0) vec4<f32> {
    let to_eye = frame.eye.xyz - i.world;
    let dist = length(to_eye);
    let v = to_eye / dist;
    var n = normalize(i.normal);
    if (dot(n, v) < 0.0) { n = -n; }
    var base = i.color;
    var reflect_k = 0.0;
    let wet = frame.params.x;
    let p = i.world.xy;
    switch i.material {
        case ASPHALT: {
            let grain = noise(p * 6.0) * 0.5 + noise(p * 0.35) * 0.5;
            base *= 0.8 + 0.45 * grain;
            let puddle = smoothstep(0.35, 0.7, noise(p * 0.15 + vec2<f32>(17.0, 3.0)));
            base *= 1.0 - 0.5 * wet;
            reflect_k = wet * (0.35 + 0.65 * puddle);
        }
        case MARKING: {
            base *= 0.92 + 0.08 * noise(p * 3.0);
            reflect_k = wet * 0.25;
        }
        case CONCRETE: {
            let slab = select(1.0, 0.9, fract(p.x * 0.5) < 0.03 || fract(p.y * 0.5) < 0.03);
            base *= slab * (0.9 + 0.2 * noise(p * 4.0)) * (1.0 - 0.3 * wet);
            reflect_k = wet * 0.15;
        }
        case GRASS: {
            base *= 0.75 + 0.5 * noise(p * 0.2) * (0.8 + 0.2 * noise(p * 3.0));
        }
        case FIELD: {
            base *= 0.85 + 0.25 * sin((p.x + p.y) * 2.5) * 0.5 + 0.15 * noise(p * 0.1);
        }
        case FOLIAGE: {
            base *= 0.7 + 0.6 * noise(i.world.xz * 1.5 + i.world.yy);
        }
        case BUILDING: {
            if (abs(n.z) < 0.5) {
                let along = dot(i.world.xy, vec2<f32>(-n.y, n.x));
                let fu = fract(along / 3.0);
                let fv = fract(i.world.z / 3.2);
                if (i.world.z > 1.0 && fu > 0.2 && fu < 0.75 && fv > 0.3 && fv < 0.8) {
                    base = vec3<f32>(0.07, 0.09, 0.12);
                    reflect_k = 0.3;
                }
            }
        }
        default: {}
    }
    let sun = max(dot(n, frame.sun_dir.xyz), 0.0);
    let sky_light = frame.ambient.rgb * (0.75 + 0.25 * n.z);
    var c = base * (sky_light + frame.sun_color.rgb * sun);
    if (reflect_k > 0.0) {
        let r = reflect(-v, n);
        let cos_v = max(dot(n, v), 0.0);
        let fresnel = 0.04 + 0.96 * pow(1.0 - cos_v, 5.0);
        c = mix(c, sky(r), clamp(reflect_k * (0.25 + fresnel), 0.0, 1.0));
    }
    let fog = 1.0 - exp(-dist * frame.fog.w);
    c = mix(c, frame.fog.rgb, fog);
    return finish(c);
}

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) ndc: vec2<f32>,
};

// One full-screen triangle at depth 0 (the cleared far value of the
// reversed-Z buffer): drawn after the scene, it only fills uncovered pixels.
@vertex
fn vs_sky(@builtin(vertex_index) k: u32) -> SkyOut {
    let xy = vec2<f32>(f32((k << 1u) & 2u), f32(k & 2u)) * 2.0 - 1.0;
    var o: SkyOut;
    o.clip = vec4<f32>(xy, 0.0, 1.0);
    o.ndc = xy;
    return o;
}

@fragment
fn fs_sky(i: SkyOut) -> @location(0) vec4<f32> {
    let h = frame.inv_view_proj * vec4<f32>(i.ndc, 0.5, 1.0);
    let dir = normalize(h.xyz / h.w - frame.eye.xyz);
    return finish(sky(dir));
}
