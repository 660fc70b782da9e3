//! Spatial tiles of the static scene, so a frame submits only what the
//! camera can see. On llvmpipe the cost of a frame is mostly per-triangle
//! set-up of the whole town; the camera sees a 90° wedge of it.
//!
//! The mesh's triangles are bucketed by centroid into square tiles of the
//! ground plane; each tile is one contiguous index range with the bounding
//! box of its triangles. Triangles much larger than a tile (the ground
//! around the town, big fields) go to a separate range that is always
//! drawn, last, so the depth test rejects most of their fragments.
//!
//! Within a range, triangles are ordered by [`ShadingGroup`], so the
//! renderer can draw each group with a pipeline compiled for just what its
//! materials need.

use nalgebra::{Matrix4, Vector4};

use crate::scene::{Material, SceneMesh, Vertex};

/// Tile edge in metres: a few hundred tiles per town, tens in view.
pub const TILE_SIZE: f32 = 32.0;

/// A triangle whose footprint exceeds this many tiles per axis is "large"
/// (more than the scene's ground cells, which are culled like the rest).
const LARGE_TILES: f32 = 10.0;

/// Which optional parts of the scene shader a material's coefficients use
/// (`detail` in shader.wgsl); the draw order within a tile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ShadingGroup {
    /// Buildings: windows and their reflection, no surface noise.
    Building = 0,
    /// Markings, concrete, foliage: the fine noise octave only.
    FineNoise = 1,
    /// Asphalt, grass, fields and the rest: both noise octaves.
    Full = 2,
}

impl ShadingGroup {
    pub const ALL: [ShadingGroup; 3] = [Self::Building, Self::FineNoise, Self::Full];

    pub fn of(material: u32) -> Self {
        const BUILDING: u32 = Material::Building as u32;
        const FINE: [u32; 3] = [Material::Marking as u32, Material::Concrete as u32, Material::Foliage as u32];
        match material {
            BUILDING => Self::Building,
            m if FINE.contains(&m) => Self::FineNoise,
            _ => Self::Full,
        }
    }

    /// A triangle's group (materials are per prop: the first vertex tells).
    fn of_triangle(v: &[Vertex], tri: &[u32]) -> Self {
        Self::of(v[tri[0] as usize].material)
    }
}

/// One tile: its index range and bounding box.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tile {
    pub first: u32,
    /// Indices per [`ShadingGroup`], which follow each other in that order
    /// from `first`.
    pub groups: [u32; 3],
    pub min: [f32; 3],
    pub max: [f32; 3],
}

impl Tile {
    /// Indices in the whole range.
    pub fn count(&self) -> u32 {
        self.groups.iter().sum()
    }

    /// Indices of one shading group's triangles.
    pub fn group(&self, g: ShadingGroup) -> std::ops::Range<u32> {
        let start = self.first + self.groups[..g as usize].iter().sum::<u32>();
        start..start + self.groups[g as usize]
    }
}

/// The scene's indices regrouped by tile.
#[derive(Debug, Clone, Default)]
pub struct TiledIndices {
    /// Tile ranges first (in tile order), then the large triangles.
    pub indices: Vec<u32>,
    pub tiles: Vec<Tile>,
    /// The large triangles (always drawn; the bounds are unused).
    pub large: Tile,
}

fn tri_bounds(v: &[Vertex], tri: &[u32]) -> ([f32; 3], [f32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for &i in tri {
        let p = v[i as usize].pos;
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    (lo, hi)
}

impl TiledIndices {
    /// Groups `mesh`'s triangles by tile; the vertex buffer is unchanged.
    /// Within a tile, triangles in [`ShadingGroup`] order, each group in the
    /// original order.
    pub fn build(mesh: &SceneMesh) -> Self {
        let v = &mesh.vertices;
        let large_extent = LARGE_TILES * TILE_SIZE;
        // (tile key, group, triangle index); large triangles apart.
        let mut keyed: Vec<((i32, i32), ShadingGroup, usize)> = Vec::with_capacity(mesh.indices.len() / 3);
        let mut large = Vec::new();
        for (t, tri) in mesh.indices.chunks_exact(3).enumerate() {
            let (lo, hi) = tri_bounds(v, tri);
            if hi[0] - lo[0] > large_extent || hi[1] - lo[1] > large_extent {
                large.push((ShadingGroup::of_triangle(v, tri), t));
                continue;
            }
            let cx = (lo[0] + hi[0]) * 0.5;
            let cy = (lo[1] + hi[1]) * 0.5;
            keyed.push((((cy / TILE_SIZE).floor() as i32, (cx / TILE_SIZE).floor() as i32), ShadingGroup::of_triangle(v, tri), t));
        }
        // Stable: original order within a tile's group.
        keyed.sort_by_key(|&(key, group, _)| (key, group));
        large.sort_by_key(|&(group, _)| group);
        let mut out = Self { indices: Vec::with_capacity(mesh.indices.len()), ..Self::default() };
        let mut k = 0;
        while k < keyed.len() {
            let key = keyed[k].0;
            let end = k + keyed[k..].iter().take_while(|e| e.0 == key).count();
            let tris: Vec<(ShadingGroup, usize)> = keyed[k..end].iter().map(|&(_, group, t)| (group, t)).collect();
            let tile = out.push_range(mesh, &tris);
            out.tiles.push(tile);
            k = end;
        }
        out.large = out.push_range(mesh, &large);
        out
    }

    /// Appends triangles (group, triangle index; sorted by group) as one range.
    fn push_range(&mut self, mesh: &SceneMesh, tris: &[(ShadingGroup, usize)]) -> Tile {
        let first = self.indices.len() as u32;
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for &(_, t) in tris {
            let tri = &mesh.indices[t * 3..t * 3 + 3];
            let (a, b) = tri_bounds(&mesh.vertices, tri);
            for ax in 0..3 {
                lo[ax] = lo[ax].min(a[ax]);
                hi[ax] = hi[ax].max(b[ax]);
            }
            self.indices.extend_from_slice(tri);
        }
        let mut groups = [0; 3];
        for &(g, _) in tris {
            groups[g as usize] += 3;
        }
        Tile { first, groups, min: lo, max: hi }
    }
}

/// Whether a box can be seen by a camera with clip matrix `view_proj`
/// within `max_dist` of `eye`: false only if it is farther than that or
/// entirely outside one side of the view frustum (or behind the camera).
pub fn visible(tile: &Tile, view_proj: &Matrix4<f32>, eye: [f32; 3], max_dist: f32) -> bool {
    let mut d2 = 0.0;
    for ((lo, hi), e) in tile.min.iter().zip(&tile.max).zip(eye) {
        let d = (lo - e).max(e - hi).max(0.0);
        d2 += d * d;
    }
    if d2 > max_dist * max_dist {
        return false;
    }
    // Bit per frustum side: set while every corner so far is outside it.
    let mut outside = 0b11111u8;
    for c in 0..8 {
        let p = Vector4::new(
            if c & 1 == 0 { tile.min[0] } else { tile.max[0] },
            if c & 2 == 0 { tile.min[1] } else { tile.max[1] },
            if c & 4 == 0 { tile.min[2] } else { tile.max[2] },
            1.0,
        );
        let q = view_proj * p;
        let mut bits = 0u8;
        bits |= u8::from(q.x < -q.w);
        bits |= u8::from(q.x > q.w) << 1;
        bits |= u8::from(q.y < -q.w) << 2;
        bits |= u8::from(q.y > q.w) << 3;
        bits |= u8::from(q.w <= 0.0) << 4;
        outside &= bits;
        if outside == 0 {
            return true;
        }
    }
    outside == 0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{colors, Material, MeshBuilder};

    fn two_props() -> SceneMesh {
        let mut b = MeshBuilder::new();
        let z = -0.03;
        b.quad([-1e3, -1e3, z], [1e3, -1e3, z], [1e3, 1e3, z], [-1e3, 1e3, z], colors::GRASS, Material::Grass);
        b.block([50.0, 16.0], [2.0, 2.0], 0.0, 0.0, 5.0, colors::CONCRETE, Material::Building);
        b.block([-50.0, 16.0], [2.0, 2.0], 0.0, 0.0, 5.0, colors::CONCRETE, Material::Building);
        b.finish()
    }

    #[test]
    fn every_triangle_lands_in_exactly_one_range() {
        let mesh = two_props();
        let t = TiledIndices::build(&mesh);
        assert_eq!(t.indices.len(), mesh.indices.len());
        assert_eq!(t.tiles.len(), 2);
        assert_eq!(t.large.count(), 6, "the ground quad is large");
        assert_eq!(t.large.groups, [0, 0, 6], "grass is fully shaded");
        // Each tile holds one building block, all of it in the building group.
        assert!(t.tiles.iter().all(|tile| tile.group(ShadingGroup::Building) == (tile.first..tile.first + tile.count())));
        let mut a: Vec<[u32; 3]> = mesh.indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let mut b: Vec<[u32; 3]> = t.indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b);
    }

    #[test]
    fn tiles_behind_or_beyond_the_far_distance_are_culled() {
        use crate::render::{Camera, CameraParams, VehiclePose};
        let t = TiledIndices::build(&two_props());
        // Facing +x from the origin: the box at x = 50 is ahead, x = -50 behind.
        let cam = Camera::hood(&VehiclePose::new(0.0, 0.0, 0.0), &CameraParams::default(), 500, 350);
        let vp = cam.view_proj().cast::<f32>();
        let eye = [cam.eye.x as f32, cam.eye.y as f32, cam.eye.z as f32];
        let ahead: Vec<bool> = t.tiles.iter().map(|tile| tile.min[0] > 0.0).collect();
        let seen: Vec<bool> = t.tiles.iter().map(|tile| visible(tile, &vp, eye, 1000.0)).collect();
        assert_eq!(seen, ahead);
        assert!(t.tiles.iter().all(|tile| !visible(tile, &vp, eye, 10.0)), "beyond the far distance");
    }
}
