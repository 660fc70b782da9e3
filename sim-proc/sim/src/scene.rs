//! Town -> triangle meshes for the hood camera. Everything is static: built
//! once, uploaded once. Geometry is in world metres (x east, y north, z up);
//! each vertex carries a colour and a material id the shader uses for the
//! procedural details (asphalt grain, wet reflections, windows, foliage).

use bytemuck::{Pod, Zeroable};

use crate::geometry::mesh::{drop_collinear, length, offset_mitred, point_at, sub_polyline};

/// What a surface is made of; selects the shader's procedural detail.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Material {
    Grass = 0,
    Asphalt = 1,
    Marking = 2,
    Concrete = 3,
    Building = 4,
    Foliage = 5,
    Plain = 6,
    Field = 7,
}

/// One vertex as uploaded to the GPU (48 bytes).
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
#[repr(C)]
pub struct Vertex {
    pub pos: [f32; 3],
    pub normal: [f32; 3],
    pub color: [f32; 3],
    pub material: u32,
    pub _pad: [u32; 2],
}

/// Indexed triangle list of the whole static scene.
#[derive(Debug, Clone, Default)]
pub struct SceneMesh {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    /// Flat rectangles the mesh covers completely (from [`MeshBuilder::ground`]):
    /// the renderer skips sky cells whose pixels all see one of them.
    pub grounds: Vec<GroundRect>,
}

/// An axis-aligned rectangle of the ground plane at height `z` that the
/// mesh's triangles cover without gaps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundRect {
    pub min: [f64; 2],
    pub max: [f64; 2],
    pub z: f64,
}

/// Surface heights: markings float above asphalt; the reversed-Z depth buffer
/// resolves these few centimetres at any distance.
pub const GROUND_Z: f64 = -0.03;
pub const ROAD_Z: f64 = 0.0;
pub const MARKING_Z: f64 = 0.012;

/// Largest ground cell edge in metres (see [`MeshBuilder::ground`]): a
/// few hundred triangles for the 4 km ground of a town.
pub const GROUND_CELL: f64 = 256.0;

/// Colours (linear RGB).
pub mod colors {
    pub const ASPHALT: [f32; 3] = [0.12, 0.12, 0.125];
    pub const WHITE: [f32; 3] = [0.85, 0.85, 0.83];
    pub const YELLOW: [f32; 3] = [0.85, 0.62, 0.10];
    pub const CONCRETE: [f32; 3] = [0.52, 0.51, 0.49];
    pub const CURB: [f32; 3] = [0.62, 0.61, 0.59];
    pub const GRASS: [f32; 3] = [0.16, 0.32, 0.09];
    pub const BARK: [f32; 3] = [0.25, 0.16, 0.09];
    pub const LEAVES: [f32; 3] = [0.10, 0.30, 0.07];
    pub const POLE: [f32; 3] = [0.35, 0.35, 0.36];
    pub const WOOD: [f32; 3] = [0.42, 0.30, 0.18];
    pub const BARN: [f32; 3] = [0.50, 0.12, 0.08];
    pub const ROOF: [f32; 3] = [0.22, 0.20, 0.20];
}

/// Kind of painted line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LineStyle {
    Solid,
    /// Dash and gap lengths in metres.
    Dashed {
        dash: f64,
        gap: f64,
    },
}

/// A painted line at a lateral offset (metres, left positive) from a centreline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marking {
    pub offset: f64,
    pub width: f64,
    pub color: [f32; 3],
    pub style: LineStyle,
}

/// Standard marking widths and dash pattern (CARLA-like towns use 3 m dashes).
pub const LINE_WIDTH: f64 = 0.15;
pub const DASHED: LineStyle = LineStyle::Dashed { dash: 3.0, gap: 5.0 };

/// Cross-section of a road along a centreline: carriageway between `right`
/// and `left` (lateral offsets, left positive), its markings, and optional
/// raised sidewalks beyond it.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadSection {
    pub left: f64,
    pub right: f64,
    pub markings: Vec<Marking>,
    /// Sidewalk width and curb height; `None` for a rural road with a verge.
    pub sidewalk: Option<(f64, f64)>,
}

impl RoadSection {
    /// A road of `lanes_left` lanes left of the centreline and `lanes_right`
    /// right of it: yellow centre line (dashed if `pass_centre`) when there are
    /// lanes both ways, white dashed lane dividers, solid white edge lines.
    pub fn lanes(lanes_left: u32, lanes_right: u32, lane_width: f64, pass_centre: bool) -> Self {
        let left = lanes_left as f64 * lane_width;
        let right = -(lanes_right as f64) * lane_width;
        let edge_inset = LINE_WIDTH;
        let mut markings = vec![
            Marking { offset: left - edge_inset, width: LINE_WIDTH, color: colors::WHITE, style: LineStyle::Solid },
            Marking { offset: right + edge_inset, width: LINE_WIDTH, color: colors::WHITE, style: LineStyle::Solid },
        ];
        if lanes_left > 0 && lanes_right > 0 {
            let style = if pass_centre { DASHED } else { LineStyle::Solid };
            markings.push(Marking { offset: 0.0, width: LINE_WIDTH, color: colors::YELLOW, style });
        }
        for i in 1..lanes_left {
            markings.push(Marking { offset: i as f64 * lane_width, width: LINE_WIDTH, color: colors::WHITE, style: DASHED });
        }
        for i in 1..lanes_right {
            markings.push(Marking { offset: -(i as f64) * lane_width, width: LINE_WIDTH, color: colors::WHITE, style: DASHED });
        }
        Self { left, right, markings, sidewalk: None }
    }

    pub fn with_sidewalk(mut self, width: f64, curb_height: f64) -> Self {
        self.sidewalk = Some((width, curb_height));
        self
    }
}

/// Incremental mesh builder with the primitives a town is made of.
#[derive(Debug, Default)]
pub struct MeshBuilder {
    mesh: SceneMesh,
}

type P3 = [f64; 3];

fn f32x3(p: P3) -> [f32; 3] {
    [p[0] as f32, p[1] as f32, p[2] as f32]
}

fn sub(a: P3, b: P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: P3, b: P3) -> P3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn normalize(a: P3) -> P3 {
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt().max(1e-12);
    [a[0] / n, a[1] / n, a[2] / n]
}

impl MeshBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn finish(self) -> SceneMesh {
        self.mesh
    }

    fn vertex(&mut self, p: P3, n: P3, color: [f32; 3], material: Material) -> u32 {
        let i = self.mesh.vertices.len() as u32;
        self.mesh.vertices.push(Vertex { pos: f32x3(p), normal: f32x3(n), color, material: material as u32, _pad: [0; 2] });
        i
    }

    /// A flat quad a-b-c-d (counter-clockwise seen from the front); the normal
    /// comes from the winding. Culling is off, so winding only sets shading.
    pub fn quad(&mut self, a: P3, b: P3, c: P3, d: P3, color: [f32; 3], material: Material) {
        let n = normalize(cross(sub(b, a), sub(d, a)));
        let i = [a, b, c, d].map(|p| self.vertex(p, n, color, material));
        self.mesh.indices.extend_from_slice(&[i[0], i[1], i[2], i[0], i[2], i[3]]);
    }

    pub fn triangle(&mut self, a: P3, b: P3, c: P3, color: [f32; 3], material: Material) {
        let n = normalize(cross(sub(b, a), sub(c, a)));
        let i = [a, b, c].map(|p| self.vertex(p, n, color, material));
        self.mesh.indices.extend_from_slice(&i);
    }

    /// A horizontal band between two lateral offsets of a 2-D polyline, at
    /// height `z`, facing up.
    pub fn band(&mut self, line: &[[f64; 2]], from: f64, to: f64, z: f64, color: [f32; 3], material: Material) {
        if line.len() < 2 {
            return;
        }
        let a = offset_mitred(line, from);
        let b = offset_mitred(line, to);
        let base = self.mesh.vertices.len() as u32;
        for (p, q) in a.iter().zip(&b) {
            self.vertex([p[0], p[1], z], [0.0, 0.0, 1.0], color, material);
            self.vertex([q[0], q[1], z], [0.0, 0.0, 1.0], color, material);
        }
        for k in 0..line.len() as u32 - 1 {
            let (i, j) = (base + 2 * k, base + 2 * k + 2);
            self.mesh.indices.extend_from_slice(&[i, i + 1, j + 1, i, j + 1, j]);
        }
    }

    /// A vertical wall along a lateral offset of a polyline, from `z0` to `z1`.
    pub fn wall(&mut self, line: &[[f64; 2]], offset: f64, z0: f64, z1: f64, color: [f32; 3], material: Material) {
        let pts = offset_mitred(line, offset);
        for w in pts.windows(2) {
            let (p, q) = (w[0], w[1]);
            self.quad([p[0], p[1], z0], [q[0], q[1], z0], [q[0], q[1], z1], [p[0], p[1], z1], color, material);
        }
    }

    /// A painted line along a centreline.
    pub fn marking(&mut self, line: &[[f64; 2]], m: &Marking) {
        let (lo, hi) = (m.offset - m.width / 2.0, m.offset + m.width / 2.0);
        match m.style {
            LineStyle::Solid => self.band(line, lo, hi, MARKING_Z, m.color, Material::Marking),
            LineStyle::Dashed { dash, gap } => {
                let len = length(line);
                let mut s = gap / 2.0;
                while s < len {
                    let piece = sub_polyline(line, s, (s + dash).min(len));
                    self.band(&piece, lo, hi, MARKING_Z, m.color, Material::Marking);
                    s += dash + gap;
                }
            }
        }
    }

    /// Carriageway, markings and sidewalks of a road along `line`.
    pub fn road(&mut self, line: &[[f64; 2]], section: &RoadSection) {
        let line = &drop_collinear(line, STRAIGHT_TOLERANCE);
        self.band(line, section.right, section.left, ROAD_Z, colors::ASPHALT, Material::Asphalt);
        for m in &section.markings {
            self.marking(line, m);
        }
        if let Some((width, h)) = section.sidewalk {
            for (edge, outer) in [(section.left, section.left + width), (section.right, section.right - width)] {
                self.band(line, edge, outer, h, colors::CONCRETE, Material::Concrete);
                self.wall(line, edge, ROAD_Z, h, colors::CURB, Material::Concrete);
            }
        }
    }

    /// An axis box rotated by `yaw` about z, standing on `z0`.
    #[expect(clippy::too_many_arguments, reason = "a primitive's placement, size and look, named as the scene builder reads them")]
    pub fn block(&mut self, center: [f64; 2], half: [f64; 2], yaw: f64, z0: f64, height: f64, color: [f32; 3], material: Material) {
        let (s, c) = yaw.sin_cos();
        let corner = |u: f64, v: f64| [center[0] + c * u - s * v, center[1] + s * u + c * v];
        let ring = [corner(-half[0], -half[1]), corner(half[0], -half[1]), corner(half[0], half[1]), corner(-half[0], half[1])];
        let z1 = z0 + height;
        for k in 0..4 {
            let (p, q) = (ring[k], ring[(k + 1) % 4]);
            self.quad([p[0], p[1], z0], [q[0], q[1], z0], [q[0], q[1], z1], [p[0], p[1], z1], color, material);
        }
        let [a, b, cc, d] = ring;
        self.quad([a[0], a[1], z1], [b[0], b[1], z1], [cc[0], cc[1], z1], [d[0], d[1], z1], color, material);
    }

    /// A gable roof over a box footprint (ridge along the box's local x).
    pub fn gable_roof(&mut self, center: [f64; 2], half: [f64; 2], yaw: f64, z0: f64, rise: f64, color: [f32; 3]) {
        let (s, c) = yaw.sin_cos();
        let at = |u: f64, v: f64, z: f64| [center[0] + c * u - s * v, center[1] + s * u + c * v, z];
        let (hx, hy, z1) = (half[0], half[1], z0 + rise);
        let (r0, r1) = (at(-hx, 0.0, z1), at(hx, 0.0, z1));
        self.quad(at(-hx, -hy, z0), at(hx, -hy, z0), r1, r0, color, Material::Plain);
        self.quad(at(hx, hy, z0), at(-hx, hy, z0), r0, r1, color, Material::Plain);
        self.triangle(at(hx, -hy, z0), at(hx, hy, z0), r1, color, Material::Plain);
        self.triangle(at(-hx, hy, z0), at(-hx, -hy, z0), r0, color, Material::Plain);
    }

    /// A vertical prism (cylinder approximation) with `sides` faces, or a cone
    /// when `top_radius` is 0.
    #[expect(clippy::too_many_arguments, reason = "a primitive's placement, size and look, named as the scene builder reads them")]
    pub fn prism(&mut self, center: [f64; 2], radius: f64, top_radius: f64, z0: f64, z1: f64, sides: u32, color: [f32; 3], material: Material) {
        let pt = |k: u32, r: f64, z: f64| {
            let a = k as f64 / sides as f64 * std::f64::consts::TAU;
            [center[0] + r * a.cos(), center[1] + r * a.sin(), z]
        };
        for k in 0..sides {
            if top_radius > 0.0 {
                self.quad(pt(k, radius, z0), pt(k + 1, radius, z0), pt(k + 1, top_radius, z1), pt(k, top_radius, z1), color, material);
            } else {
                self.triangle(pt(k, radius, z0), pt(k + 1, radius, z0), [center[0], center[1], z1], color, material);
            }
        }
    }

    /// A tree: trunk and a two-tier canopy of radius `crown`.
    pub fn tree(&mut self, at: [f64; 2], height: f64, crown: f64) {
        let trunk = height * 0.35;
        self.prism(at, 0.18, 0.14, ROAD_Z, trunk + 0.3, 5, colors::BARK, Material::Plain);
        let tier = trunk + (height - trunk) * 0.45;
        self.prism(at, crown, crown * 0.85, trunk, tier, 7, colors::LEAVES, Material::Foliage);
        self.prism(at, crown * 0.85, 0.0, tier, height, 7, colors::LEAVES, Material::Foliage);
    }

    /// A street-light or utility pole.
    pub fn pole(&mut self, at: [f64; 2], height: f64) {
        self.prism(at, 0.09, 0.07, ROAD_Z, height, 6, colors::POLE, Material::Plain);
    }

    /// A barn: red walls and a dark gable roof.
    pub fn barn(&mut self, center: [f64; 2], half: [f64; 2], yaw: f64, wall_height: f64) {
        self.block(center, half, yaw, ROAD_Z, wall_height, colors::BARN, Material::Plain);
        self.gable_roof(center, [half[0] * 1.04, half[1] * 1.08], yaw, wall_height, half[1] * 0.8, colors::ROOF);
    }

    /// A wooden fence along a polyline: posts every few metres and two rails.
    pub fn fence(&mut self, line: &[[f64; 2]], height: f64) {
        let len = length(line);
        let mut s = 0.0;
        while s <= len {
            let p = point_at(line, s);
            self.block(p, [0.06, 0.06], 0.0, ROAD_Z, height, colors::WOOD, Material::Plain);
            s += 3.0;
        }
        for z in [height * 0.45, height * 0.85] {
            self.band(line, -0.03, 0.03, z, colors::WOOD, Material::Plain);
            self.wall(line, 0.0, z - 0.1, z, colors::WOOD, Material::Plain);
        }
    }

    /// A flat ground rectangle (grass, a field) at `z`, as a grid of cells
    /// of at most [`GROUND_CELL`] metres, so the renderer can cull the
    /// ground out of view or lost in fog like any other tile.
    pub fn ground(&mut self, min: [f64; 2], max: [f64; 2], z: f64, color: [f32; 3], material: Material) {
        let n = |a: f64, b: f64| (((b - a) / GROUND_CELL).ceil() as u32).max(1);
        let (nx, ny) = (n(min[0], max[0]), n(min[1], max[1]));
        self.mesh.grounds.push(GroundRect { min, max, z });
        let base = self.mesh.vertices.len() as u32;
        for j in 0..=ny {
            let y = min[1] + (max[1] - min[1]) * f64::from(j) / f64::from(ny);
            for i in 0..=nx {
                let x = min[0] + (max[0] - min[0]) * f64::from(i) / f64::from(nx);
                self.vertex([x, y, z], [0.0, 0.0, 1.0], color, material);
            }
        }
        let at = |i: u32, j: u32| base + j * (nx + 1) + i;
        for j in 0..ny {
            for i in 0..nx {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                self.mesh.indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
    }

    /// A flat convex polygon at `z` facing up (junction areas).
    pub fn polygon(&mut self, pts: &[[f64; 2]], z: f64, color: [f32; 3], material: Material) {
        if pts.len() < 3 {
            return;
        }
        let base = self.mesh.vertices.len() as u32;
        for p in pts {
            self.vertex([p[0], p[1], z], [0.0, 0.0, 1.0], color, material);
        }
        for k in 1..pts.len() as u32 - 1 {
            self.mesh.indices.extend_from_slice(&[base, base + k, base + k + 1]);
        }
    }
}

/// How far (metres) a centreline point may lie off the chord of its
/// neighbours and still be dropped from a road's mesh: straight stretches
/// (waypoints every 2 m) become one long quad per band instead of one per
/// waypoint, which cuts town1's triangles by three quarters (docs/rendering.md).
pub const STRAIGHT_TOLERANCE: f64 = 1e-4;

/// A small self-contained scene: a straight two-lane urban street with
/// sidewalks, buildings, trees and poles, then a rural curve with fields,
/// a barn and a fence. Used by the render tests and the benchmark so they do
/// not depend on the town generator's layouts.
pub fn demo_scene() -> (SceneMesh, Vec<[f64; 2]>, RoadSection) {
    let mut b = MeshBuilder::new();
    b.ground([-200.0, -200.0], [400.0, 300.0], GROUND_Z, colors::GRASS, Material::Grass);
    let mut line: Vec<[f64; 2]> = (0..=30).map(|i| [-50.0 + 5.0 * i as f64, 0.0]).collect();
    // A gentle left bend after x = 100.
    for i in 1..=24 {
        let a = i as f64 * 0.05;
        line.push([100.0 + 60.0 * a.sin(), 60.0 - 60.0 * a.cos()]);
    }
    let section = RoadSection::lanes(1, 1, 3.5, true).with_sidewalk(2.5, 0.15);
    b.road(&line, &section);
    for i in 0..12 {
        let x = -40.0 + 12.0 * i as f64;
        let h = 8.0 + (i * 7 % 5) as f64 * 3.0;
        let tint = 0.35 + 0.05 * (i % 4) as f32;
        b.block([x, 14.0], [5.0, 4.0], 0.0, ROAD_Z, h, [tint, tint * 0.9, tint * 0.8], Material::Building);
        b.block([x + 3.0, -15.0], [4.5, 5.0], 0.0, ROAD_Z, h * 0.8, [tint * 0.8, tint * 0.8, tint], Material::Building);
        b.pole([x + 6.0, 5.0], 7.0);
        b.tree([x + 2.0, -8.0], 6.0, 1.8);
    }
    b.ground([120.0, -40.0], [200.0, 20.0], GROUND_Z + 0.01, [0.45, 0.38, 0.15], Material::Field);
    b.barn([160.0, -20.0], [8.0, 5.0], 0.3, 5.0);
    b.fence(&[[110.0, -8.0], [200.0, -8.0]], 1.2);
    (b.finish(), line, section)
}

/// Deterministic pseudo-random value in [0, 1) from a position, so prop
/// colours vary without a random generator and never change between runs.
fn tint(p: [f32; 2], salt: u32) -> f32 {
    let mut h = (p[0].to_bits()).wrapping_mul(0x9E37_79B1) ^ (p[1].to_bits()).wrapping_mul(0x85EB_CA77) ^ salt;
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    (h & 0xFFFF) as f32 / 65536.0
}

fn f64x2(p: [f32; 2]) -> [f64; 2] {
    [f64::from(p[0]), f64::from(p[1])]
}

/// Cross-section of a town road: carriageway (with shoulder), yellow centre
/// line, white dashed lane dividers, white edge lines, optional sidewalks.
pub fn road_section(road: &crate::town::Road) -> RoadSection {
    let half = f64::from(road.half_width());
    let paved = f64::from(road.paved_half_width());
    let edge = if road.shoulder > 0.05 { half } else { half - LINE_WIDTH };
    let line = |offset, color, style| Marking { offset, width: LINE_WIDTH, color, style };
    let center = if road.dashed_center { DASHED } else { LineStyle::Solid };
    let mut markings = vec![line(0.0, colors::YELLOW, center), line(edge, colors::WHITE, LineStyle::Solid), line(-edge, colors::WHITE, LineStyle::Solid)];
    markings.extend(road.lane_divider_offsets().into_iter().map(|o| line(f64::from(o), colors::WHITE, DASHED)));
    RoadSection { left: paved, right: -paved, markings, sidewalk: road.sidewalk.map(|s| (f64::from(s.width), f64::from(s.curb_height))) }
}

/// All static geometry of a town: ground, roads, junctions, props.
pub fn build_town(town: &crate::town::Town) -> SceneMesh {
    use crate::town::PropKind;
    let mut b = MeshBuilder::new();
    // Ground far beyond the town so the horizon is ground, not sky.
    let (lo, hi) = (town.bounds.min, town.bounds.max);
    let margin = 2000.0;
    b.ground(
        [f64::from(lo[0]) - margin, f64::from(lo[1]) - margin],
        [f64::from(hi[0]) + margin, f64::from(hi[1]) + margin],
        GROUND_Z,
        colors::GRASS,
        Material::Grass,
    );
    for road in &town.roads {
        let line: Vec<[f64; 2]> = road.centerline.iter().map(|&p| f64x2(p)).collect();
        b.road(&line, &road_section(road));
    }
    for j in &town.junctions {
        let outline: Vec<[f64; 2]> = j.outline.iter().map(|&p| f64x2(p)).collect();
        b.polygon(&outline, ROAD_Z, colors::ASPHALT, Material::Asphalt);
        if let Some(s) = j.sidewalk {
            // Each curb carries its sidewalk on the left (positive offset).
            for curb in &j.curbs {
                let line: Vec<[f64; 2]> = curb.iter().map(|&p| f64x2(p)).collect();
                let (width, h) = (f64::from(s.width), f64::from(s.curb_height));
                b.band(&line, 0.0, width, h, colors::CONCRETE, Material::Concrete);
                b.wall(&line, 0.0, ROAD_Z, h, colors::CURB, Material::Concrete);
            }
        }
    }
    for prop in &town.props {
        let at = f64x2(prop.position);
        let yaw = f64::from(prop.yaw);
        let t = tint(prop.position, 1);
        match prop.kind {
            PropKind::Building { w, d, h } => {
                let palette = [[0.55, 0.50, 0.44], [0.45, 0.36, 0.30], [0.60, 0.60, 0.62], [0.50, 0.44, 0.36], [0.35, 0.37, 0.42]];
                let base = palette[(t * palette.len() as f32) as usize % palette.len()];
                let k = 0.85 + 0.3 * tint(prop.position, 2);
                let color = base.map(|c| c * k);
                b.block(at, [f64::from(w) / 2.0, f64::from(d) / 2.0], yaw, ROAD_Z, f64::from(h), color, Material::Building);
            }
            PropKind::Tree { height, crown_radius } => b.tree(at, f64::from(height), f64::from(crown_radius)),
            PropKind::Pole { height } => b.pole(at, f64::from(height)),
            PropKind::Barn { w, d, h } => b.barn(at, [f64::from(w) / 2.0, f64::from(d) / 2.0], yaw, f64::from(h)),
            PropKind::Fence { length, height } => {
                let (s, c) = yaw.sin_cos();
                let hl = f64::from(length) / 2.0;
                b.fence(&[[at[0] - c * hl, at[1] - s * hl], [at[0] + c * hl, at[1] + s * hl]], f64::from(height));
            }
            PropKind::Field { w, d } => {
                let palette = [[0.50, 0.42, 0.16], [0.22, 0.36, 0.10], [0.33, 0.24, 0.14], [0.42, 0.45, 0.15]];
                let color = palette[(t * palette.len() as f32) as usize % palette.len()];
                let (s, c) = yaw.sin_cos();
                let (hw, hd) = (f64::from(w) / 2.0, f64::from(d) / 2.0);
                let corner = |u: f64, v: f64| [at[0] + c * u - s * v, at[1] + s * u + c * v];
                let pts = [corner(-hw, -hd), corner(hw, -hd), corner(hw, hd), corner(-hw, hd)];
                b.polygon(&pts, GROUND_Z + 0.01, color, Material::Field);
            }
        }
    }
    b.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashes_cover_about_dash_over_period_of_the_length() {
        let line = [[0.0, 0.0], [80.0, 0.0]];
        let mut b = MeshBuilder::new();
        b.marking(&line, &Marking { offset: 0.0, width: 0.2, color: colors::WHITE, style: DASHED });
        let m = b.finish();
        assert_eq!(m.indices.len() / 6, 10, "80 m / (3 + 5) m = 10 dashes");
        assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()));
    }
}
